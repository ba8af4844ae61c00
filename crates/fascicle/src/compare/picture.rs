//! compare.png: the tracts (or a DTI volume's voxel directions) over the muscle's surface,
//! each coloured by its (mean) angle to the field, the attachments painted.

use super::Compared;
use crate::error::Result;
use crate::field::Field;
use crate::render::{render, ColorBy, RenderOptions, Scene};
use crate::trace::{Fascicle, Fascicles, Termination};

/// The mean angle to the field of each tract's points inside the mesh (NaN for a tract with
/// none).
pub fn tract_mean_angles(compared: &Compared) -> Vec<f64> {
    let mut sum = vec![(0.0, 0usize); compared.tracts.len()];
    for s in compared
        .scores
        .iter()
        .filter(|s| !s.score.field_deg.is_nan())
    {
        sum[s.tract].0 += s.score.field_deg;
        sum[s.tract].1 += 1;
    }
    sum.iter()
        .map(|&(a, n)| if n > 0 { a / n as f64 } else { f64::NAN })
        .collect()
}

/// The tracts as lines to draw.
fn tract_lines(compared: &Compared) -> Fascicles {
    let lines = compared
        .tracts
        .iter()
        .map(|t| Fascicle {
            points: t.to_vec(),
            potential: vec![0.0; t.len()],
            arc_length: crate::geom::polyline::arc_lengths(t),
            termination: Termination::ReachedInsertion,
        })
        .collect();
    Fascicles { lines }
}

/// Draws compare.png (every tract, front and side views; the legend is the angle).
pub fn render_compare(field: &Field, compared: &Compared) -> Result<image::RgbaImage> {
    let c = &compared.comparison;
    let title = format!(
        "{} tracts: {:.1} deg to the field, {:.0}% within 20; long axis {:.1}",
        compared.tracts.len(),
        c.field.mean_deg,
        100.0 * c.field.within_20,
        c.long_axis.mean_deg
    );
    render_lines(
        field,
        &tract_lines(compared),
        &tract_mean_angles(compared),
        title,
    )
}

/// Draws compare.png of a voxel comparison: a short segment along each scored voxel's
/// direction (at most `MAX_GLYPHS`, spread evenly), coloured by its angle to the field.
pub fn render_voxel_compare(
    field: &Field,
    compared: &super::voxels::VoxelCompared,
) -> Result<image::RgbaImage> {
    const MAX_GLYPHS: usize = 20_000;
    let c = &compared.comparison;
    let size = c
        .volume
        .voxel_size_mm
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    let stride = compared.scores.len().div_ceil(MAX_GLYPHS).max(1);
    let chosen: Vec<_> = compared.scores.iter().step_by(stride).collect();
    let lines = chosen
        .iter()
        .map(|s| {
            let half = 0.4 * size * s.direction;
            let points = vec![s.score.position - half, s.score.position + half];
            Fascicle {
                arc_length: crate::geom::polyline::arc_lengths(&points),
                potential: vec![0.0; 2],
                points,
                termination: Termination::ReachedInsertion,
            }
        })
        .collect();
    let angles: Vec<f64> = chosen.iter().map(|s| s.score.field_deg).collect();
    let title = format!(
        "{} voxels: {:.1} deg to the field, {:.0}% within 20; long axis {:.1}",
        c.inside,
        c.field.mean_deg,
        100.0 * c.field.within_20,
        c.long_axis.mean_deg
    );
    render_lines(field, &Fascicles { lines }, &angles, title)
}

/// The measured lines over the muscle, coloured by `values` (degrees to the field).
fn render_lines(
    field: &Field,
    lines: &Fascicles,
    values: &[f64],
    title: String,
) -> Result<image::RgbaImage> {
    let (surface, labels) = field.mesh.boundary_surface();
    let options = RenderOptions {
        color_by: ColorBy::Length,
        value_label: Some("angle to field (deg)".to_string()),
        title: Some(title),
        max_lines: None,
        ..RenderOptions::default()
    };
    let scene = Scene {
        surface: Some(&surface),
        fascicles: lines,
        line_values: Some(values),
        labels: Some(&labels),
        tendon: None,
        caption: None,
    };
    render(&scene, &options)
}
