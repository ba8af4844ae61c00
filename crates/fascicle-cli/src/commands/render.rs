//! `fascicle render OUTDIR -o PICTURE.png`: the muscle surface as a veil over its fascicles,
//! coloured with viridis, drawn headless.

use std::path::PathBuf;

use anyhow::{bail, Result};
use clap::Args;
use fascicle::export::read_fascicles_vtp;
use fascicle::field::vtu::read_field_vtu;
use fascicle::geom::DVec3;
use fascicle::render::{
    drawn_lines, render, write_png, Caption, ColorBy, RenderOptions, Scene, View, DEFAULT_MAX_LINES,
};
use fascicle::settings::RenderSettings;
use fascicle::surface::io::read_surface;
use fascicle::trace::metrics::{estimated_line_of_action, line_of_action, line_pennations_deg};
use fascicle::Fascicles;
use serde::Serialize;

use super::{choice, in_file, Context, RunFolderInput};

/// Picture options, shared by `render` and `run`.
#[derive(Debug, Args, Clone)]
pub struct RenderArgs {
    /// The camera directions, one panel each, side by side (default: front,side); one view
    /// for a single panel, e.g. --view iso.
    #[arg(long, value_parser = choice::<View>(), value_delimiter = ',', value_name = "VIEW[,VIEW]")]
    pub view: Vec<View>,
    /// Picture size in pixels, WIDTHxHEIGHT (default: 1200 pixels high, as wide as the
    /// muscle's views: portrait for a long muscle).
    #[arg(long, value_name = "WxH")]
    pub size: Option<String>,
    /// The colour of the fascicles.
    #[arg(long, value_parser = choice::<ColorBy>(), default_value = "potential")]
    pub color_by: ColorBy,
    /// Draw at most N fascicles, well spread over their seeds (0: every one); those that did
    /// not reach the insertion come first, up to a quarter of N. More lines read as a flat
    /// band.
    #[arg(long, value_name = "N", default_value_t = DEFAULT_MAX_LINES)]
    pub max_lines: usize,
}

impl Default for RenderArgs {
    fn default() -> Self {
        RenderArgs {
            view: Vec::new(),
            size: None,
            color_by: ColorBy::Potential,
            max_lines: DEFAULT_MAX_LINES,
        }
    }
}

impl RenderArgs {
    /// The flags as the library's settings.
    pub fn settings(&self) -> RenderSettings {
        RenderSettings {
            view: self.view.clone(),
            size: self.size.clone(),
            color_by: self.color_by,
            max_lines: self.max_lines,
        }
    }

    /// The library's options, checked ([`RenderOptions::validate`]).
    pub fn options(&self) -> Result<RenderOptions> {
        Ok(self.settings().options()?)
    }
}

/// The line of action the pennation colours use: the metrics' line of action of the run
/// folder's field (`OUTDIR/field.vtu`, as `fascicle run` colours render.png), else, for
/// fascicles given without their field, the metrics' estimate from the lines themselves.
pub fn pennation_axis(input: &RunFolderInput, fascicles: &Fascicles) -> Result<DVec3> {
    if let Some(field) = input.outdir.as_ref().map(|d| d.join("field.vtu")) {
        if field.exists() {
            let f = read_field_vtu(&field)?;
            return line_of_action(&f.mesh).map_err(in_file(&field));
        }
    }
    Ok(estimated_line_of_action(fascicles).unwrap_or(DVec3::ZERO))
}

/// The caption: a run folder's numbers from its report.json (as run's render.png states
/// them), else the surface's file name and what the fascicles themselves give (no tets).
fn caption_of(
    input: &RunFolderInput,
    surface_path: &std::path::Path,
    fascicles: &Fascicles,
    from_mesh: bool,
) -> Caption {
    let report = input
        .outdir
        .as_ref()
        .and_then(|d| fascicle::pipeline::RunFolder::open(d).ok())
        .and_then(|folder| folder.report().ok());
    if let (Some(r), true) = (&report, from_mesh) {
        let f = &r.fascicles;
        let count = |v: Option<u64>| v.map(|n| n as usize);
        if let (Some(seeded), Some(reached)) = (count(f.seeded), count(f.reached_insertion)) {
            return Caption {
                input: Caption::input_name(&r.input.source),
                tets: count(r.mesh.tets),
                seeded,
                reached,
                mean_length_mm: f.length_mm.and_then(|s| s.mean),
                mean_pennation_deg: f.pennation_deg.and_then(|s| s.mean),
            };
        }
    }
    let lines = &fascicles.lines;
    let reached = lines
        .iter()
        .filter(|l| l.termination == fascicle::trace::Termination::ReachedInsertion)
        .count();
    let mean_length = (!lines.is_empty())
        .then(|| lines.iter().map(|l| l.length()).sum::<f64>() / lines.len() as f64);
    Caption {
        input: Caption::input_name(&surface_path.display().to_string()),
        tets: None,
        seeded: lines.len(),
        reached,
        mean_length_mm: mean_length,
        mean_pennation_deg: None,
    }
}

/// Arguments of `fascicle render`.
#[derive(Debug, Args)]
#[command(after_help = "\
Draws the muscle surface shaded and semi-transparent over the fascicles, coloured with the
viridis colormap, headless (no GPU, no display): by default the front and side views side by
side, on a canvas 1200 pixels high and as wide as the muscle's views (portrait for a long
muscle); --view for other panels (one, or a list: --view front,iso), --size for a fixed canvas.
Lines are darker the deeper they lie; a line that stopped short of the insertion ends in a red
dot, counted in the key. Beside the muscle: the legend and the key; under it: a scale bar in mm
and a caption (the input, tets, fascicles reaching the insertion, mean length and pennation).

The inputs are a run folder's surface.stl and fascicles.vtp, or the files given with --surface
and --fascicles. From a run folder it draws the boundary of OUTDIR/mesh.msh with the origin
painted orange (each patch, a head, its own shade) and the insertion blue, and the caption from
OUTDIR/report.json: the same picture as run's render.png, byte for byte. With --surface, or
without mesh.msh, the surface is drawn unpainted and the caption counts the fascicles alone.

--color-by pennation measures each line's chord against the line of action of the run's field
(OUTDIR/field.vtu), as run's render.png and the metrics do; fascicles given without their run
folder are measured against the mean direction from their seeds to their ends. --color-by head
gives each line the shade of the origin patch it starts from; --color-by termination colours
lines by how they ended.

Examples:
  fascicle render out -o render.png
  fascicle render out --view iso --size 800x600 --color-by length -o iso.png
  fascicle render out --color-by head --view front -o heads.png
  fascicle render --surface clean.stl --fascicles f.vtp -o picture.png")]
pub struct RenderCmdArgs {
    #[command(flatten)]
    pub input: RunFolderInput,
    /// Output picture (.png).
    #[arg(short, long, value_name = "PICTURE.png")]
    pub output: PathBuf,
    #[command(flatten)]
    pub render: RenderArgs,
}

#[derive(Serialize)]
struct Summary {
    output: String,
    width: u32,
    height: u32,
    views: Vec<View>,
    color_by: ColorBy,
    surface_triangles: usize,
    fascicles: usize,
    /// The fascicles drawn (at most `--max-lines`, well spread).
    drawn: usize,
    /// The caption under the muscle, line by line.
    caption: Vec<String>,
}

/// Runs `fascicle render`.
pub fn run(args: RenderCmdArgs, ctx: &Context) -> Result<()> {
    ctx.check_output(&args.output)?;
    let options = args.render.options()?;
    let (surface_path, fascicles_path) = args.input.paths()?;
    // A run folder's mesh.msh holds the boundary the run drew, attachments labelled; without
    // it (or with --surface) the surface is drawn unlabelled.
    let mesh_path = match (&args.input.outdir, &args.input.surface) {
        (Some(dir), None) => Some(dir.join("mesh.msh")).filter(|p| p.is_file()),
        _ => None,
    };
    let (surface, labels, tendon) = match &mesh_path {
        Some(p) => {
            let (tets, _) = fascicle::volume::msh::read_msh_file(p)?;
            let (boundary, labels) = tets.boundary_surface();
            (boundary, Some(labels), tets.tendon_faces())
        }
        None => (read_surface(&surface_path)?, None, None),
    };
    let fascicles = read_fascicles_vtp(&fascicles_path)?;
    if fascicles.lines.is_empty() && surface.is_empty() {
        bail!("{}: no fascicles to draw", fascicles_path.display());
    }
    let pennation = match options.color_by {
        ColorBy::Pennation => Some(line_pennations_deg(
            &fascicles,
            pennation_axis(&args.input, &fascicles)?,
        )),
        _ => None,
    };
    let caption = caption_of(&args.input, &surface_path, &fascicles, mesh_path.is_some());
    let scene = Scene {
        surface: Some(&surface),
        fascicles: &fascicles,
        line_values: pennation.as_deref(),
        labels: labels.as_deref(),
        tendon: tendon.as_deref(),
        caption: Some(&caption),
    };
    let image = render(&scene, &options).map_err(in_file(&fascicles_path))?;
    write_png(&args.output, &image)?;
    let summary = Summary {
        output: args.output.display().to_string(),
        width: image.width(),
        height: image.height(),
        views: options.views.clone(),
        color_by: options.color_by,
        surface_triangles: surface.len(),
        fascicles: fascicles.lines.len(),
        drawn: drawn_lines(&fascicles, &options).len(),
        caption: caption.lines(),
    };
    ctx.print_summary(&summary, || {
        format!(
            "{}: {}x{} pixels, {} view{}, {} of {} fascicles drawn, coloured by {}\n",
            summary.output,
            summary.width,
            summary.height,
            options
                .views
                .iter()
                .map(|v| v.to_string())
                .collect::<Vec<_>>()
                .join(" and "),
            if options.views.len() > 1 { "s" } else { "" },
            summary.drawn,
            summary.fascicles,
            options.color_by.label()
        )
    })
}
