//! The local web server of `fascicle view`: the page, the scene of a run folder or surface,
//! the run folder's files, saving a painting and running fascicle on it.
//!
//! Safe by default: it listens on 127.0.0.1 only; every address starts with a random token
//! (`/TOKEN/...`; without it: 403), a request whose Host or Origin header is not this server's
//! is refused (403, against DNS rebinding and foreign pages), files are served only by plain
//! name from the run folder (anything else: 404), and it writes only into the save folder.

pub mod job;
pub mod page;

use std::io::Read;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context as _, Result};
use fascicle::view::{open_run, open_surface, painted_surface, Scene};
use fascicle::TriMesh;
use serde::Serialize;
use tiny_http::{Header, Method, Request, Response, Server};

use job::Job;

/// The largest request body the server reads (a painting is one byte per face).
const MAX_BODY_BYTES: u64 = 64 << 20;

/// The file Save writes: the painted surface with one face group per region.
pub const PAINTED_SURFACE: &str = "painted.obj";
/// The file Save writes beside it: the regions, their areas and the command that runs them.
pub const PAINTING_JSON: &str = "painting.json";

/// What the viewer shows.
#[derive(Debug, Clone)]
pub enum Source {
    /// A run folder (from `fascicle run`).
    Run(PathBuf),
    /// A surface with no run yet.
    Surface(PathBuf),
}

/// The server's state: what it shows, where it may write, the run it started.
pub struct Viewer {
    token: String,
    port: u16,
    source: Source,
    save_dir: PathBuf,
    max_lines: usize,
    /// The scene and painted surface of `source` (for `max_lines`), built on first request.
    loaded: Option<(usize, Vec<u8>, TriMesh)>,
    job: Option<Job>,
}

/// A random token of 32 hex digits from the operating system's generator.
pub fn random_token() -> Result<String> {
    let mut bytes = [0u8; 16];
    std::fs::File::open("/dev/urandom")
        .and_then(|mut f| f.read_exact(&mut bytes))
        .or_else(|_| {
            // No /dev/urandom (not unix): std's hasher keys come from the OS generator.
            use std::hash::{BuildHasher, Hasher};
            for chunk in bytes.chunks_mut(8) {
                let mut h = std::collections::hash_map::RandomState::new().build_hasher();
                h.write_u64(std::process::id() as u64);
                chunk.copy_from_slice(&h.finish().to_le_bytes());
            }
            Ok::<(), std::io::Error>(())
        })
        .context("cannot draw a random token")?;
    Ok(bytes.iter().map(|b| format!("{b:02x}")).collect())
}

/// A response with a body and its content type.
fn reply(status: u16, content_type: &str, body: Vec<u8>) -> Response<std::io::Cursor<Vec<u8>>> {
    let mut r = Response::from_data(body).with_status_code(status);
    for (k, v) in [
        ("Content-Type", content_type),
        ("Cache-Control", "no-store"),
        ("X-Content-Type-Options", "nosniff"),
    ] {
        if let Ok(h) = Header::from_bytes(k, v) {
            r.add_header(h);
        }
    }
    r
}

fn text(status: u16, message: &str) -> Response<std::io::Cursor<Vec<u8>>> {
    reply(
        status,
        "text/plain; charset=utf-8",
        message.as_bytes().to_vec(),
    )
}

fn json(value: &impl Serialize) -> Response<std::io::Cursor<Vec<u8>>> {
    match serde_json::to_vec(value) {
        Ok(body) => reply(200, "application/json", body),
        Err(e) => text(500, &format!("cannot encode the answer: {e}")),
    }
}

/// The content type of a run folder's file, by extension.
fn content_type(name: &str) -> &'static str {
    match Path::new(name).extension().and_then(|e| e.to_str()) {
        Some("png") => "image/png",
        Some("json") => "application/json",
        Some("csv") | Some("txt") | Some("geo") | Some("pos") | Some("msh") => {
            "text/plain; charset=utf-8"
        }
        Some("glb") => "model/gltf-binary",
        _ => "application/octet-stream",
    }
}

/// A plain file name (no separator, no `..`, no leading dot) decoded from a URL segment.
fn plain_name(segment: &str) -> Option<String> {
    let bytes = segment.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = std::str::from_utf8(bytes.get(i + 1..i + 3)?).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    let name = String::from_utf8(out).ok()?;
    let bad = name.is_empty()
        || name.starts_with('.')
        || name.contains(['/', '\\', '\0'])
        || name.contains("..");
    (!bad).then_some(name)
}

/// Quotes `s` for a POSIX shell when it needs it.
fn shell_quote(s: &str) -> String {
    let plain = !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./:=,+@".contains(c));
    if plain {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

/// `fascicle ARGS` as a shell takes it.
fn command_line(args: &[String]) -> String {
    std::iter::once("fascicle".to_string())
        .chain(args.iter().map(|a| shell_quote(a)))
        .collect::<Vec<_>>()
        .join(" ")
}

/// The painting's answer to Save.
#[derive(Serialize)]
struct Saved {
    surface: String,
    regions: fascicle::view::PaintedRegions,
    /// The command that runs fascicle on the painting, as the Run button does.
    command: String,
}

impl Viewer {
    /// A viewer of `source` that writes into `save_dir`, on `port`, with `token`.
    pub fn new(
        source: Source,
        save_dir: PathBuf,
        port: u16,
        token: String,
        max_lines: usize,
    ) -> Self {
        Viewer {
            token,
            port,
            source,
            save_dir,
            max_lines,
            loaded: None,
            job: None,
        }
    }

    /// The page's address.
    pub fn address(&self) -> String {
        format!("http://127.0.0.1:{}/{}/", self.port, self.token)
    }

    /// The scene of the source as JSON (built once per line budget) and its painted surface.
    pub fn scene(&mut self, max_lines: usize) -> Result<(&[u8], &TriMesh)> {
        let stale = self.loaded.as_ref().is_none_or(|(n, _, _)| *n != max_lines);
        if stale {
            let (scene, surface): (Scene, TriMesh) = match &self.source {
                Source::Run(dir) => open_run(dir, max_lines)?,
                Source::Surface(path) => open_surface(path)?,
            };
            let bytes = serde_json::to_vec(&scene)?;
            self.loaded = Some((max_lines, bytes, surface));
        }
        let Some((_, bytes, surface)) = self.loaded.as_ref() else {
            bail!("the scene was not loaded");
        };
        Ok((bytes, surface))
    }

    /// The run folder whose files the server gives.
    fn folder(&self) -> Option<&Path> {
        match &self.source {
            Source::Run(dir) => Some(dir),
            Source::Surface(_) => None,
        }
    }

    /// Whether a request's Host and Origin headers name this server.
    fn trusted(&self, request: &Request) -> bool {
        let hosts = [
            format!("127.0.0.1:{}", self.port),
            format!("localhost:{}", self.port),
        ];
        let mut host_ok = false;
        for h in request.headers() {
            let value = h.value.as_str();
            if h.field.equiv("Host") {
                host_ok = hosts.iter().any(|x| x == value);
            } else if h.field.equiv("Origin")
                && !hosts.iter().any(|x| value == format!("http://{x}"))
            {
                return false;
            }
        }
        host_ok
    }

    /// Answers one request.
    pub fn handle(&mut self, mut request: Request) {
        let response = if !self.trusted(&request) {
            text(403, "forbidden: not this viewer's address")
        } else {
            let url = request.url().to_string();
            let (path, query) = url.split_once('?').unwrap_or((&url, ""));
            let prefix = format!("/{}/", self.token);
            match path.strip_prefix(&prefix) {
                None if path == format!("/{}", self.token) => {
                    let mut r = text(303, "see the page");
                    if let Ok(h) = Header::from_bytes("Location", prefix.as_str()) {
                        r.add_header(h);
                    }
                    r
                }
                None => text(403, "forbidden: the address needs the viewer's token"),
                Some(route) => {
                    let method = request.method().clone();
                    self.route(&method, route, query, &mut request)
                }
            }
        };
        let _ = request.respond(response);
    }

    fn route(
        &mut self,
        method: &Method,
        route: &str,
        query: &str,
        request: &mut Request,
    ) -> Response<std::io::Cursor<Vec<u8>>> {
        let fail = |e: anyhow::Error| text(422, &format!("{e:#}"));
        match (method, route) {
            (Method::Get, "") => reply(
                200,
                "text/html; charset=utf-8",
                page::served_html().into_bytes(),
            ),
            (Method::Get, "scene.json") => {
                let lines = query
                    .split('&')
                    .find_map(|kv| kv.strip_prefix("lines="))
                    .and_then(|v| v.parse().ok())
                    .unwrap_or(self.max_lines);
                match self.scene(lines) {
                    Ok((bytes, _)) => reply(200, "application/json", bytes.to_vec()),
                    Err(e) => fail(e),
                }
            }
            (Method::Post, "save") => match self.save(request) {
                Ok(saved) => json(&saved),
                Err(e) => fail(e),
            },
            (Method::Post, "run") => match self.start_run() {
                Ok(()) => self.status(),
                Err(e) => fail(e),
            },
            (Method::Get, "status") => self.status(),
            (Method::Get, name) if page::asset(name).is_some() => {
                let (body, kind) = page::asset(name).unwrap_or(("", "text/plain"));
                reply(200, kind, body.as_bytes().to_vec())
            }
            (Method::Get, file) if file.starts_with("files/") => self.file(&file["files/".len()..]),
            _ => text(404, "not found"),
        }
    }

    /// A plain file of the run folder; anything else is not found.
    fn file(&self, segment: &str) -> Response<std::io::Cursor<Vec<u8>>> {
        let not_found = || text(404, "not found in the run folder");
        let (Some(dir), Some(name)) = (self.folder(), plain_name(segment)) else {
            return not_found();
        };
        let path = dir.join(&name);
        let inside = match (path.canonicalize(), dir.canonicalize()) {
            (Ok(p), Ok(d)) => p.parent() == Some(d.as_path()) && p.is_file(),
            _ => false,
        };
        match inside.then(|| std::fs::read(&path)) {
            Some(Ok(bytes)) => reply(200, content_type(&name), bytes),
            _ => not_found(),
        }
    }

    /// The painted surface and the arguments of the run on it.
    fn run_args(&self, outdir: &Path) -> Result<Vec<String>> {
        let surface = &self
            .loaded
            .as_ref()
            .context("open the page before running")?
            .2;
        let painted = self.save_dir.join(PAINTED_SURFACE);
        let read = fascicle::surface::io::read_surface(&painted).with_context(|| {
            format!("save the painting first ({} is missing)", painted.display())
        })?;
        if read.len() != surface.len() {
            bail!(
                "{} was saved from another surface: save again",
                painted.display()
            );
        }
        let regions = fascicle::view::region_areas(
            &read,
            &read
                .face_groups
                .iter()
                .map(|&g| group_code(&read.groups[g as usize]))
                .collect::<Vec<_>>(),
        )?;
        let mut args = vec!["run".to_string(), painted.display().to_string()];
        for s in &regions.origin_specs {
            args.extend(["--origin".to_string(), s.clone()]);
        }
        for s in &regions.insertion_specs {
            args.extend(["--insertion".to_string(), s.clone()]);
        }
        args.extend(["-o".to_string(), outdir.display().to_string()]);
        Ok(args)
    }

    /// The first `run-N` folder not taken in the save folder.
    fn next_outdir(&self) -> PathBuf {
        (1..)
            .map(|n| self.save_dir.join(format!("run-{n}")))
            .find(|p| !p.exists())
            .unwrap_or_else(|| self.save_dir.join("run"))
    }

    /// Save: the body holds one region code per face of the scene's surface.
    fn save(&mut self, request: &mut Request) -> Result<Saved> {
        let mut body = Vec::new();
        request
            .as_reader()
            .take(MAX_BODY_BYTES)
            .read_to_end(&mut body)
            .context("cannot read the painting")?;
        // The surface the page painted: the one loaded, whatever its line budget.
        let lines = self.loaded.as_ref().map_or(self.max_lines, |l| l.0);
        let (_, surface) = self.scene(lines)?;
        let (painted, regions) = painted_surface(surface, &body)?;
        std::fs::create_dir_all(&self.save_dir)
            .with_context(|| format!("cannot create {}", self.save_dir.display()))?;
        let path = self.save_dir.join(PAINTED_SURFACE);
        fascicle::surface::io::write_surface(&path, &painted)?;
        let args = self.run_args(&self.next_outdir())?;
        let command = command_line(&args);
        let saved = Saved {
            surface: path.display().to_string(),
            regions,
            command,
        };
        fascicle::io::write_atomic(&self.save_dir.join(PAINTING_JSON), |w| {
            serde_json::to_writer_pretty(&mut *w, &saved).map_err(std::io::Error::other)?;
            w.write_all(b"\n")
        })?;
        Ok(saved)
    }

    /// Run: fascicle on the saved painting, into the next `run-N` of the save folder.
    fn start_run(&mut self) -> Result<()> {
        if self.job.as_mut().is_some_and(Job::running) {
            bail!("a run is still going: wait for it to end");
        }
        let outdir = self.next_outdir();
        let args = self.run_args(&outdir)?;
        let command = command_line(&args);
        self.job = Some(Job::start(&args, outdir, command)?);
        Ok(())
    }

    /// The job's status; once it ended well, the viewer shows its run folder.
    fn status(&mut self) -> Response<std::io::Cursor<Vec<u8>>> {
        let Some(job) = self.job.as_mut() else {
            return json(&serde_json::json!({ "running": false, "lines": [] }));
        };
        let status = job.status();
        if status.exit_code == Some(0)
            && !matches!(&self.source, Source::Run(d) if *d == job.outdir)
        {
            self.source = Source::Run(job.outdir.clone());
            self.loaded = None;
        }
        json(&status)
    }

    /// Serves until `stop` says so (polled every 200 ms); a started run is stopped then.
    pub fn serve(&mut self, server: &Server, stop: &dyn Fn() -> bool) {
        while !stop() {
            match server.recv_timeout(std::time::Duration::from_millis(200)) {
                Ok(Some(request)) => self.handle(request),
                Ok(None) => {}
                Err(_) => break,
            }
        }
        if let Some(job) = self.job.as_mut() {
            job.stop();
        }
    }
}

/// The region code of a painted surface's face group (`origin-K`, `insertion`; else free).
fn group_code(group: &str) -> u8 {
    (1..=fascicle::view::INSERTION)
        .find(|&c| fascicle::view::region_group(c).is_some_and(|g| g == group))
        .unwrap_or(fascicle::view::FREE)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_plain_names_reach_the_run_folder() {
        assert_eq!(plain_name("report.json").as_deref(), Some("report.json"));
        assert_eq!(plain_name("my%20run.png").as_deref(), Some("my run.png"));
        for bad in [
            "",
            "..",
            "../x",
            "%2e%2e%2fetc",
            "a/b",
            "a%2Fb",
            ".hidden",
            "x%00",
            "%zz",
        ] {
            assert_eq!(plain_name(bad), None, "{bad}");
        }
    }

    #[test]
    fn commands_are_quoted_for_a_shell() {
        assert_eq!(shell_quote("group:origin-1"), "group:origin-1");
        assert_eq!(shell_quote("my run/x.obj"), "'my run/x.obj'");
        assert_eq!(shell_quote("it's"), "'it'\\''s'");
    }

    #[test]
    fn tokens_are_random_hex() {
        let (a, b) = (random_token().unwrap(), random_token().unwrap());
        assert_eq!(a.len(), 32);
        assert!(a.chars().all(|c| c.is_ascii_hexdigit()));
        assert_ne!(a, b);
    }

    #[test]
    fn painted_groups_map_back_to_codes() {
        assert_eq!(group_code("origin-1"), 1);
        assert_eq!(group_code("origin-4"), 4);
        assert_eq!(group_code("insertion"), fascicle::view::INSERTION);
        assert_eq!(group_code(""), fascicle::view::FREE);
        assert_eq!(group_code("side"), fascicle::view::FREE);
    }
}
