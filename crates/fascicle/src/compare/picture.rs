//! compare.png: the tracts over the muscle's surface, each coloured by its mean angle to the
//! field, the attachments painted.

use super::Compared;
use crate::error::Result;
use crate::field::Field;
use crate::render::{render, ColorBy, RenderOptions, Scene};
use crate::trace::{Fascicle, Fascicles, Termination};

/// The mean angle to the field of each tract's points inside the mesh (NaN for a tract with
/// none).
pub fn tract_mean_angles(compared: &Compared) -> Vec<f64> {
    let mut sum = vec![(0.0, 0usize); compared.tracts.len()];
    for s in compared.scores.iter().filter(|s| !s.field_deg.is_nan()) {
        sum[s.tract].0 += s.field_deg;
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
    let (surface, labels) = field.mesh.boundary_surface();
    let fascicles = tract_lines(compared);
    let angles = tract_mean_angles(compared);
    let c = &compared.comparison;
    let options = RenderOptions {
        color_by: ColorBy::Length,
        value_label: Some("angle to field (deg)".to_string()),
        title: Some(format!(
            "{} tracts: {:.1} deg to the field, {:.0}% within 20; long axis {:.1}",
            compared.tracts.len(),
            c.field.mean_deg,
            100.0 * c.field.within_20,
            c.long_axis.mean_deg
        )),
        max_lines: None,
        ..RenderOptions::default()
    };
    let scene = Scene {
        surface: Some(&surface),
        fascicles: &fascicles,
        line_values: Some(&angles),
        labels: Some(&labels),
        caption: None,
    };
    render(&scene, &options)
}
