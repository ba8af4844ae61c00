//! `fascicle phantom NAME -o FILE`: synthetic muscles, the project's test data.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use fascicle::surface::io::write_surface;
use fascicle::surface::phantom::{phantom, PhantomKind, PhantomOptions, DEFAULT_RESOLUTION};
use serde::Serialize;

use super::Context;

/// Arguments of `fascicle phantom`.
#[derive(Debug, Args)]
#[command(after_help = "\
Shapes (millimetres; caps flat, stored as face groups `origin` and `insertion` in OBJ and PLY):
  cylinder   radius 20, length 100 along z, an exact prism (planar side facets); origin the
             top cap, insertion the bottom: the potential is exactly linear
  spindle    a fusiform belly narrowing to two small caps
  lbend      an L-shaped bent tube (the paper's figure 3)
  biceps     two heads with separate proximal caps merging into one belly and a distal cap
  bipennate  a central origin strip and two lateral insertions: pennate fibers
  fan        a convergent muscle: wide origin, narrow insertion
Without caps (the attachments are face groups in OBJ and PLY; from an STL `auto` finds them):
  biceps-whole  the biceps uncut: two heads in flat tendons, the belly in a round one
  curved-fan    a fan curved over a sphere like a deltoid, 6-14 mm thick, a ragged broad
                border (origin) and a round tendon (insertion at its tip)

Examples:
  fascicle phantom biceps -o biceps.obj
  fascicle phantom cylinder --holes 3 --noise 0.3 --seed 7 -o scan.stl")]
pub struct PhantomArgs {
    /// The shape: cylinder, spindle, lbend, biceps, biceps-whole (uncut, with tendons),
    /// bipennate, fan or curved-fan (a deltoid-like fan over a sphere, with a tendon).
    #[arg(value_name = "NAME")]
    pub name: String,
    /// Output surface file (.stl, .obj or .ply; groups are kept in OBJ and PLY).
    #[arg(short, long, value_name = "FILE")]
    pub output: PathBuf,
    /// Tessellation density: about N edges across the muscle's belly.
    #[arg(long, value_name = "N", default_value_t = DEFAULT_RESOLUTION)]
    pub resolution: usize,
    /// Punch K small holes in the free surface, like the holes of a CT scan.
    #[arg(long, value_name = "K", default_value_t = 0)]
    pub holes: usize,
    /// Jitter the free-surface vertices by up to A millimetres (caps stay flat).
    #[arg(long, value_name = "A", default_value_t = 0.0)]
    pub noise: f64,
    /// Write unwelded triangles (a soup), as many scanners do.
    #[arg(long)]
    pub soup: bool,
    /// Seed of the randomness of --holes and --noise.
    #[arg(long, value_name = "S", default_value_t = 1)]
    pub seed: u64,
}

#[derive(Serialize)]
struct Summary<'a> {
    phantom: &'a str,
    output: String,
    vertices: usize,
    triangles: usize,
    groups: Vec<(String, usize)>,
    area: f64,
    volume: f64,
}

/// Runs `fascicle phantom`.
pub fn run(args: PhantomArgs, ctx: &Context) -> Result<()> {
    let kind: PhantomKind = args.name.parse()?;
    ctx.check_output(&args.output)?;
    let options = PhantomOptions {
        resolution: args.resolution,
        holes: args.holes,
        noise: args.noise,
        soup: args.soup,
        seed: args.seed,
    };
    let mesh = phantom(kind, &options)?;
    write_surface(&args.output, &mesh)?;
    let groups = mesh
        .groups
        .iter()
        .enumerate()
        .map(|(i, g)| {
            let n = mesh
                .face_groups
                .iter()
                .filter(|&&x| x as usize == i)
                .count();
            (g.clone(), n)
        })
        .collect();
    let summary = Summary {
        phantom: kind.name(),
        output: args.output.display().to_string(),
        vertices: mesh.vertices.len(),
        triangles: mesh.triangles.len(),
        groups,
        area: mesh.area(),
        volume: mesh.signed_volume(),
    };
    ctx.print_summary(&summary, || {
        let mut text = format!(
            "{}: {} phantom, {} vertices, {} triangles, area {:.1} mm², volume {:.1} mm³\n",
            summary.output,
            summary.phantom,
            summary.vertices,
            summary.triangles,
            summary.area,
            summary.volume
        );
        if ctx.verbose > 0 {
            for (name, n) in &summary.groups {
                text.push_str(&format!("  group {name:<10} {n} triangles\n"));
            }
        }
        text
    })
}
