//! Where a picture's parts go: one panel per view side by side, the legend beside the
//! muscle, a title band on top and, at the bottom, a scale bar and the caption.
//!
//! Without a requested size the canvas follows the muscle: a fixed height (1200 pixels) and
//! panels as wide as the muscle's projected shape in each view, so a long muscle gives a
//! portrait picture rather than a narrow strip on a landscape canvas. With a size, the panels
//! share the width left of the legend in proportion to their shapes.

use glam::DVec3;

use super::annotate::Legend;
use super::camera::{Camera, View};
use super::colormap::ColorScale;
use super::text::{self, GLYPH_HEIGHT};
use super::{RenderOptions, Scene, MAX_SIDE};
use crate::error::Result;
use crate::geom::Aabb;

/// The canvas height when no size is asked for.
pub const AUTO_HEIGHT: u32 = 1200;

/// Margin around the muscle in a panel (fraction of the panel's smaller side).
const PANEL_MARGIN: f64 = 0.04;

/// Most elongated panel shape kept (width over height, and its inverse).
const MAX_PANEL_ASPECT: f64 = 4.0;

/// The numbers a caption states, as the run's report.json gives them.
#[derive(Debug, Clone, PartialEq)]
pub struct Caption {
    /// The input's name (a file name or `phantom:NAME`).
    pub input: String,
    /// Tets of the mesh, when known.
    pub tets: Option<usize>,
    pub seeded: usize,
    pub reached: usize,
    /// Mean fascicle length, mm.
    pub mean_length_mm: Option<f64>,
    /// Mean pennation angle, degrees.
    pub mean_pennation_deg: Option<f64>,
}

impl Caption {
    /// The name a caption shows for an input `source` (report.json's `input.source`): a
    /// file's name without its folders, or `phantom:NAME` as it is.
    pub fn input_name(source: &str) -> String {
        if source.starts_with("phantom:") {
            return source.to_string();
        }
        std::path::Path::new(source)
            .file_name()
            .map_or_else(|| source.to_string(), |n| n.to_string_lossy().into_owned())
    }

    /// The caption's lines: the input, the mesh and how many fascicles reached the insertion,
    /// their mean length and pennation (one decimal).
    pub fn lines(&self) -> Vec<String> {
        let mut out = vec![self.input.clone()];
        let reached = format!(
            "{} OF {} FASCICLES REACH THE INSERTION",
            self.reached, self.seeded
        );
        out.push(match self.tets {
            Some(t) => format!("{t} TETS, {reached}"),
            None => reached,
        });
        let mut means = Vec::new();
        if let Some(l) = self.mean_length_mm.filter(|l| l.is_finite()) {
            means.push(format!("MEAN LENGTH {l:.1} MM"));
        }
        if let Some(p) = self.mean_pennation_deg.filter(|p| p.is_finite()) {
            means.push(format!("PENNATION {p:.1} DEG"));
        }
        if !means.is_empty() {
            out.push(means.join(", "));
        }
        out
    }
}

/// The layout of a picture.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    pub width: u32,
    pub height: u32,
    /// One camera per view, left to right.
    pub panels: Vec<Camera>,
    /// The legend rectangle `[x, y, w, h]` (zero width without a legend); the key of the
    /// attachments goes under it.
    pub legend: [i64; 4],
    /// Height of the title band at the top.
    pub title_height: u32,
    /// The bottom band `[x, y, w, h]`: the scale bar, then the caption's lines.
    pub footer: [i64; 4],
    pub text_scale: u32,
    pub scale: ColorScale,
}

/// Width over height of `bounds` projected in `view` (1 for an empty box).
fn projected_aspect(view: View, bounds: &Aabb) -> f64 {
    if bounds.is_empty() {
        return 1.0;
    }
    let (direction, up) = view.direction_and_up();
    let right = direction.cross(up);
    let extent = |axis: DVec3| -> f64 {
        let d = bounds.max - bounds.min;
        (d.x * axis.x).abs() + (d.y * axis.y).abs() + (d.z * axis.z).abs()
    };
    let (w, h) = (extent(right), extent(up));
    if !(w > 0.0 && h > 0.0) {
        return 1.0;
    }
    (w / h).clamp(1.0 / MAX_PANEL_ASPECT, MAX_PANEL_ASPECT)
}

/// The height of one text line at `s` pixels per font pixel.
pub fn line_height(s: u32) -> u32 {
    (GLYPH_HEIGHT + 4) * s
}

/// The layout of `scene` under `options`, with room for `legend` (its colour bar or
/// categories and the key under it) and the `caption`'s lines. Errors: a size outside
/// 16..=16384 pixels.
pub fn layout(
    scene: &Scene,
    options: &RenderOptions,
    legend: &Legend,
    caption: &[String],
) -> Result<Layout> {
    options.validate()?;
    let scale = legend.scale();
    let height = options.size.map_or(AUTO_HEIGHT, |s| s[1]);
    let s = ((height as f64 / 400.0).round() as u32).max(1);
    let title_height = if options.title.is_some() {
        (GLYPH_HEIGHT + 6) * s
    } else {
        0
    };
    let footer_h = if options.legend {
        line_height(s) * (1 + caption.len() as u32) + 3 * s
    } else {
        0
    };
    let legend_w = if options.legend { legend.width(s) } else { 0 };
    let avail_h = (height as f64 - (title_height + footer_h) as f64).max(16.0);
    let bounds = super::scene_bounds(scene);
    let aspects: Vec<f64> = options
        .views
        .iter()
        .map(|&v| projected_aspect(v, &bounds))
        .collect();
    let (width, panel_w): (u32, Vec<f64>) = match options.size {
        Some([w, _]) => {
            let avail_w = (w as f64 - legend_w as f64).max(16.0);
            let total: f64 = aspects.iter().sum();
            (w, aspects.iter().map(|a| avail_w * a / total).collect())
        }
        None => {
            let panel_w: Vec<f64> = aspects.iter().map(|a| (avail_h * a).round()).collect();
            let caption_w = caption
                .iter()
                .map(|l| text::text_width(l, s) + 6 * s)
                .max()
                .unwrap_or(0);
            let w = (panel_w.iter().sum::<f64>() as u32 + legend_w)
                .max(caption_w)
                .clamp(16, MAX_SIDE);
            (w, panel_w)
        }
    };
    let mut x = 0.0;
    let panels: Vec<Camera> = options
        .views
        .iter()
        .zip(&panel_w)
        .map(|(&v, &w)| {
            let viewport = [x, title_height as f64, w, avail_h];
            x += w;
            Camera::fit(v, &bounds, viewport, PANEL_MARGIN)
        })
        .collect();
    // The legend beside the muscle: right of the last panel's drawing, within the canvas.
    let muscle_right = panels
        .last()
        .map_or(0.0, |c| c.projected_box(&bounds)[2])
        .max(0.0);
    let legend_x = (width as i64 - legend_w as i64).min(muscle_right.ceil() as i64 + 4 * s as i64);
    let legend_h = (avail_h * 0.6) as i64;
    let legend = [
        legend_x.max(0),
        title_height as i64 + (avail_h * 0.08) as i64,
        legend_w as i64,
        legend_h.max(1),
    ];
    let footer = [
        0,
        height as i64 - footer_h as i64,
        width as i64,
        footer_h as i64,
    ];
    Ok(Layout {
        width,
        height,
        panels,
        legend,
        title_height,
        footer,
        text_scale: s,
        scale,
    })
}

/// The longest 1, 2 or 5 times a power of ten that is at most `target` (`None` for a
/// non-positive or non-finite target).
pub fn nice_length(target: f64) -> Option<f64> {
    if !(target.is_finite() && target > 0.0) {
        return None;
    }
    let p = 10f64.powf(target.log10().floor());
    [5.0, 2.0, 1.0]
        .into_iter()
        .map(|m| m * p)
        .find(|&l| l <= target * (1.0 + 1e-12))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nice_lengths_are_one_two_or_five_times_a_power_of_ten() {
        assert_eq!(nice_length(37.0), Some(20.0));
        assert_eq!(nice_length(50.0), Some(50.0));
        assert_eq!(nice_length(9.99), Some(5.0));
        assert_eq!(nice_length(0.13), Some(0.1));
        assert_eq!(nice_length(0.0), None);
        assert_eq!(nice_length(f64::NAN), None);
    }

    #[test]
    fn caption_lines_state_the_run() {
        let c = Caption {
            input: "biceps-cut.stl".into(),
            tets: Some(325112),
            seeded: 1000,
            reached: 998,
            mean_length_mm: Some(152.345),
            mean_pennation_deg: Some(3.26),
        };
        assert_eq!(
            c.lines(),
            [
                "biceps-cut.stl",
                "325112 TETS, 998 OF 1000 FASCICLES REACH THE INSERTION",
                "MEAN LENGTH 152.3 MM, PENNATION 3.3 DEG"
            ]
        );
        let bare = Caption {
            tets: None,
            mean_length_mm: None,
            mean_pennation_deg: Some(f64::NAN),
            ..c
        };
        assert_eq!(bare.lines().len(), 2);
        assert_eq!(
            Caption::input_name("../shared/data/biceps-cut.stl"),
            "biceps-cut.stl"
        );
        assert_eq!(Caption::input_name("phantom:biceps"), "phantom:biceps");
    }

    #[test]
    fn a_box_twice_as_tall_as_wide_has_aspect_one_half() {
        let b = Aabb::from_points(&[DVec3::ZERO, DVec3::new(10.0, 40.0, 20.0)]);
        assert_eq!(projected_aspect(View::Front, &b), 0.5);
        assert_eq!(projected_aspect(View::Side, &b), 2.0);
        let needle = Aabb::from_points(&[DVec3::ZERO, DVec3::new(1.0, 1.0, 100.0)]);
        assert_eq!(
            projected_aspect(View::Front, &needle),
            1.0 / MAX_PANEL_ASPECT
        );
    }
}
