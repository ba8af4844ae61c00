//! A `fascicle run` started from the page: the same binary in a child process, its progress
//! and summary lines collected for the page to poll.

use std::io::{BufRead, BufReader, Read};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};

use anyhow::{Context as _, Result};
use serde::Serialize;

/// How many of the run's last output lines the page gets.
const TAIL_LINES: usize = 40;

/// A run in a child process.
pub struct Job {
    pub outdir: PathBuf,
    /// The command as shown on the page.
    pub command: String,
    child: Child,
    log: Arc<Mutex<Vec<String>>>,
    exit: Option<i32>,
}

/// What the page shows of a job.
#[derive(Debug, Serialize)]
pub struct JobStatus {
    pub running: bool,
    /// The exit code once it ended (0: the run folder is complete).
    pub exit_code: Option<i32>,
    pub outdir: String,
    pub command: String,
    /// Its last output lines: progress (`progress STAGE N%`), the summary, or the error.
    pub lines: Vec<String>,
}

/// Collects `stream`'s lines into `log` on a thread of its own.
fn collect(stream: impl Read + Send + 'static, log: Arc<Mutex<Vec<String>>>) {
    std::thread::spawn(move || {
        for line in BufReader::new(stream)
            .lines()
            .map_while(std::result::Result::ok)
        {
            if let Ok(mut l) = log.lock() {
                l.push(line);
            }
        }
    });
}

impl Job {
    /// Starts `fascicle ARGS` (this binary) writing into `outdir`, with progress as lines.
    pub fn start(args: &[String], outdir: PathBuf, command: String) -> Result<Job> {
        let exe = std::env::current_exe().context("cannot find the fascicle binary to run")?;
        let mut child = Command::new(exe)
            .args(args)
            .env(crate::progress::LINES_ENV, "1")
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .context("cannot start fascicle run")?;
        let log = Arc::new(Mutex::new(vec![format!("$ {command}")]));
        if let Some(out) = child.stdout.take() {
            collect(out, log.clone());
        }
        if let Some(err) = child.stderr.take() {
            collect(err, log.clone());
        }
        Ok(Job {
            outdir,
            command,
            child,
            log,
            exit: None,
        })
    }

    /// Whether it still runs (reaping it once it ended).
    pub fn running(&mut self) -> bool {
        if self.exit.is_none() {
            if let Ok(Some(status)) = self.child.try_wait() {
                self.exit = Some(status.code().unwrap_or(-1));
            }
        }
        self.exit.is_none()
    }

    /// The page's view of it.
    pub fn status(&mut self) -> JobStatus {
        let running = self.running();
        let lines = self.log.lock().map_or_else(
            |_| Vec::new(),
            |l| l[l.len().saturating_sub(TAIL_LINES)..].to_vec(),
        );
        JobStatus {
            running,
            exit_code: self.exit,
            outdir: self.outdir.display().to_string(),
            command: self.command.clone(),
            lines,
        }
    }

    /// Stops it (the viewer is closing).
    pub fn stop(&mut self) {
        if self.running() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}
