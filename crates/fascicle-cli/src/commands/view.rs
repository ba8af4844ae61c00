//! `fascicle view OUTDIR|SURFACE`: the run (or surface) in the browser, served from
//! 127.0.0.1 with a token; paint the attachments, save them, run fascicle on them.

use std::path::PathBuf;

use anyhow::{bail, Context as _, Result};
use clap::Args;
use serde::Serialize;

use super::Context;
use crate::view::{page, random_token, Source, Viewer, PAINTED_SURFACE, PAINTING_JSON};

/// The port tried first when `--port` is not given (then any free one).
pub const DEFAULT_PORT: u16 = 8765;
/// The fascicles sent to the page (a spread subset, as render.png picks them).
pub const DEFAULT_VIEW_LINES: usize = 1000;

/// Arguments of `fascicle view`.
#[derive(Debug, Args)]
#[command(after_help = "\
Serves a page on this machine (127.0.0.1 only) and prints its address, which holds a random
token: open it in a browser. The page shows the muscle surface (see-through) with the
attachments in their colours (origin heads orange, amber, brown, ...; insertion blue), a
spread subset of the fascicles (--lines; the page asks for more or fewer) coloured by
potential, length, muscle length, pennation, termination or head, with a legend, the ends of
lines that stopped short marked red, and the run's numbers; the tendon's faces are tinted, and
the DTI tracts of a `compare` run in the folder are drawn coloured by their angle to the field. Drag to orbit, right-drag to pan,
wheel to zoom; buttons look along the axes, clip the muscle with a plane and save a
screenshot; a click on a fascicle gives its length and pennation.

Painting: pick a region (origin 1-4, insertion, free) and a tool: the brush paints under the
mouse, the lasso paints the faces facing you inside the loop you draw, fill paints the patch
around the click bounded by creases (a flat cap is one click). Grow and shrink move the
region's rim by a ring of faces; undo takes back the last stroke; the regions' areas are
listed. Save writes painted.obj (the surface as `run` prepares it, one face group per region:
origin-1, ..., insertion) and painting.json into the run folder (or --save-to), and shows the
command that runs it; Run runs that command into the next run-N folder there, shows its
progress, and then shows the new run.

Given a surface with no run yet, the page shows it as `run` repairs it, painted with auto's
attachments; Save and Run write into --save-to (default: NAME-view in the current folder).

--html FILE writes one self-contained page instead (data and libraries inside, no network)
to send to a colleague or open offline; it views and paints but cannot save or run.

From a laptop, reach a viewer on a remote machine through an SSH tunnel:
  ssh -L 8765:127.0.0.1:8765 HOST     then open the printed address on the laptop.

Examples:
  fascicle view out
  fascicle view scan.stl --save-to painted
  fascicle view out --html out/view.html")]
pub struct ViewArgs {
    /// A run folder (from `fascicle run`) or a surface file (STL, OBJ, PLY, VTK, VTP).
    #[arg(value_name = "OUTDIR|SURFACE")]
    pub target: PathBuf,
    /// The port on 127.0.0.1 (default: 8765, or any free port when that one is taken).
    #[arg(long, value_name = "PORT")]
    pub port: Option<u16>,
    /// Where Save and Run write (default: the run folder; for a surface, NAME-view here).
    #[arg(long, value_name = "DIR")]
    pub save_to: Option<PathBuf>,
    /// Fascicles sent to the page at first, well spread (0: every one).
    #[arg(long, value_name = "N", default_value_t = DEFAULT_VIEW_LINES)]
    pub lines: usize,
    /// Write one self-contained page to this file and exit (no server).
    #[arg(long, value_name = "FILE.html")]
    pub html: Option<PathBuf>,
}

#[derive(Serialize)]
struct Summary {
    address: Option<String>,
    html: Option<String>,
    source: String,
    save_to: String,
}

/// The source and the folder Save writes into.
fn source_of(args: &ViewArgs) -> Result<(Source, PathBuf)> {
    let t = &args.target;
    if t.is_dir() {
        if !t.join("surface.stl").is_file() {
            bail!(
                "{}: not a run folder (it has no surface.stl); give a run folder from \
                 `fascicle run` or a surface file",
                t.display()
            );
        }
        let save = args.save_to.clone().unwrap_or_else(|| t.clone());
        return Ok((Source::Run(t.clone()), save));
    }
    if !t.is_file() {
        bail!("{}: no such run folder or surface file", t.display());
    }
    let stem = t
        .file_stem()
        .map_or("surface".into(), |s| s.to_string_lossy().into_owned());
    let save = args
        .save_to
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("{stem}-view")));
    Ok((Source::Surface(t.clone()), save))
}

/// Binds 127.0.0.1 on the port asked for, else the default one, else any free port.
fn bind(port: Option<u16>) -> Result<tiny_http::Server> {
    let at = |p: u16| tiny_http::Server::http(("127.0.0.1", p));
    match port {
        Some(p) => at(p).map_err(|e| anyhow::anyhow!("cannot listen on 127.0.0.1:{p}: {e}")),
        None => at(DEFAULT_PORT)
            .or_else(|_| at(0))
            .map_err(|e| anyhow::anyhow!("cannot listen on 127.0.0.1: {e}")),
    }
}

/// Runs `fascicle view`.
pub fn run(args: ViewArgs, ctx: &Context) -> Result<()> {
    let (source, save_dir) = source_of(&args)?;
    let token = random_token()?;
    if let Some(html) = &args.html {
        ctx.check_output(html)?;
        let mut viewer = Viewer::new(source.clone(), save_dir.clone(), 0, token, args.lines);
        let (scene, _) = viewer.scene(args.lines)?;
        let scene = std::str::from_utf8(scene).context("the scene is not UTF-8")?;
        fascicle::io::write_bytes_atomic(html, page::standalone_html(scene).as_bytes())?;
        return ctx.print_summary(
            &Summary {
                address: None,
                html: Some(html.display().to_string()),
                source: args.target.display().to_string(),
                save_to: save_dir.display().to_string(),
            },
            || format!("page    {}\n", html.display()),
        );
    }
    let server = bind(args.port)?;
    let port = server
        .server_addr()
        .to_ip()
        .map(|a| a.port())
        .context("the server has no TCP port")?;
    let mut viewer = Viewer::new(source, save_dir.clone(), port, token, args.lines);
    // Read everything before the address goes out: a file that cannot be shown is an error
    // here, not a broken page.
    viewer.scene(args.lines)?;
    let address = viewer.address();
    ctx.print_summary(
        &Summary {
            address: Some(address.clone()),
            html: None,
            source: args.target.display().to_string(),
            save_to: save_dir.display().to_string(),
        },
        || {
            format!(
                "view      {address}\n\
                 showing   {}\n\
                 saves to  {} ({PAINTED_SURFACE}, {PAINTING_JSON}, run-N/)\n\
                 remote    ssh -L {port}:127.0.0.1:{port} HOST, then open the address here\n\
                 stop      Ctrl-C\n",
                args.target.display(),
                save_dir.display(),
            )
        },
    )?;
    // The summary goes out before serving: a script reading stdout learns the address.
    use std::io::Write;
    let _ = std::io::stdout().flush();
    viewer.serve(&server, &|| fascicle::Progress::is_cancelled(&ctx.progress));
    Ok(())
}
