//! Progress bars on a terminal, nothing otherwise; Ctrl-C sets a flag the library polls.

use std::io::IsTerminal;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// Set (to anything) in the environment, progress is printed as plain lines on stderr
/// (`progress STAGE`, then `progress STAGE N%` every tenth), for a caller reading a pipe:
/// `fascicle view` shows them on its page while a run it started works.
pub const LINES_ENV: &str = "FASCICLE_PROGRESS_LINES";

/// The stage being counted in line mode: name, total, done, tenths printed.
#[derive(Default)]
struct LineStage {
    name: String,
    total: u64,
    done: u64,
    tenths: u64,
}

/// The CLI's implementation of [`fascicle::Progress`].
pub struct Bars {
    visible: bool,
    current: Mutex<Option<ProgressBar>>,
    cancelled: Arc<AtomicBool>,
    /// Plain progress lines instead of bars ([`LINES_ENV`]).
    lines: Option<Mutex<LineStage>>,
}

impl Bars {
    /// Bars drawn on stderr when it is a terminal and `quiet` is off.
    pub fn new(quiet: bool, cancelled: Arc<AtomicBool>) -> Self {
        let lines = !quiet && std::env::var_os(LINES_ENV).is_some();
        Bars {
            visible: !quiet && !lines && std::io::stderr().is_terminal(),
            current: Mutex::new(None),
            cancelled,
            lines: lines.then(|| Mutex::new(LineStage::default())),
        }
    }

    fn finish_current(&self) {
        if let Ok(mut cur) = self.current.lock() {
            if let Some(bar) = cur.take() {
                bar.finish_and_clear();
            }
        }
    }
}

impl fascicle::Progress for Bars {
    fn begin(&self, stage: &str, total: u64) {
        self.finish_current();
        if let Some(Ok(mut line)) = self.lines.as_ref().map(Mutex::lock) {
            *line = LineStage {
                name: stage.to_string(),
                total,
                ..LineStage::default()
            };
            eprintln!("progress {stage}");
        }
        if !self.visible {
            return;
        }
        let bar = if total > 0 {
            let b = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr());
            b.set_style(
                ProgressStyle::with_template(
                    "{msg:>12} [{bar:30}] {percent:>3}% {elapsed} (eta {eta})",
                )
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> "),
            );
            b
        } else {
            let b = ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr());
            b.set_style(
                ProgressStyle::with_template("{msg:>12} {spinner} {elapsed}")
                    .unwrap_or_else(|_| ProgressStyle::default_spinner()),
            );
            b.enable_steady_tick(Duration::from_millis(120));
            b
        };
        bar.set_message(stage.to_string());
        if let Ok(mut cur) = self.current.lock() {
            *cur = Some(bar);
        }
    }

    fn advance(&self, units: u64) {
        if let Some(Ok(mut line)) = self.lines.as_ref().map(Mutex::lock) {
            line.done += units;
            let tenths = (line.done * 10)
                .checked_div(line.total)
                .unwrap_or(0)
                .min(10);
            if tenths > line.tenths {
                line.tenths = tenths;
                eprintln!("progress {} {}%", line.name, tenths * 10);
            }
        }
        if let Ok(cur) = self.current.lock() {
            if let Some(bar) = cur.as_ref() {
                bar.inc(units);
            }
        }
    }

    fn end(&self) {
        self.finish_current();
    }

    fn is_cancelled(&self) -> bool {
        self.cancelled.load(Ordering::Relaxed)
    }
}

impl Drop for Bars {
    fn drop(&mut self) {
        self.finish_current();
    }
}

/// Installs the Ctrl-C handler: the first Ctrl-C asks the work to stop cleanly, a second one
/// exits at once.
pub fn install_ctrlc() -> Arc<AtomicBool> {
    let flag = Arc::new(AtomicBool::new(false));
    let f = flag.clone();
    let _ = ctrlc::set_handler(move || {
        if f.swap(true, Ordering::SeqCst) {
            eprintln!("\ninterrupted twice: exiting now");
            std::process::exit(130);
        }
        eprintln!("\ninterrupt: stopping cleanly (press Ctrl-C again to exit at once)");
    });
    flag
}
