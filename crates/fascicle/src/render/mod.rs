//! Headless pictures of a surface and its fascicles (`render.png`), with no GPU and no
//! display: an own z-buffer rasteriser.
//!
//! The paper's figures show the muscle surface with the streamlines coloured by the potential.
//! [`render`] draws, in one panel per view (front and side by default), the fascicles first,
//! opaque, into colour and depth ([`lines`]), darker the farther they are (depth cueing, so
//! crossing layers separate), then blends the shaded surface triangles (Lambert plus ambient,
//! two-sided) back to front over them ([`raster`]), so the surface is a veil through which the
//! fibers show. The origin is painted orange and the insertion blue, each connected patch (a
//! head's tendon) in its own shade ([`regions`]); lines that did not reach the insertion end
//! in a red dot. Colours come from the viridis colormap ([`colormap`]) or, for `head` and
//! `termination`, one colour per category; the legend, the key, a scale bar and a caption with
//! the run's numbers go beside and under the muscle ([`annotate`], [`layout`]). The picture is
//! split into row bands drawn in parallel, each band taking every primitive in the same
//! order: the same input gives the same pixels for any thread count.
//!
//! Cost: O(P + F) for P primitives and F covered pixel fragments, plus the O(T log T) depth
//! sort of the T surface triangles.

pub mod annotate;
pub mod camera;
pub mod canvas;
pub mod colormap;
pub mod layout;
pub mod lines;
pub mod raster;
pub mod regions;
pub mod text;

use std::path::Path;

use glam::DVec3;
use rayon::prelude::*;
use serde::Serialize;

use annotate::{Colours, Entry, Legend};
pub use camera::{Camera, View};
use canvas::{Canvas, BAND_ROWS};
use colormap::ColorScale;
pub use layout::{Caption, Layout};
use lines::{draw_segment, simplify, LineStyle, ScreenSegment, Tolerance};
use raster::{blend_triangle, ScreenTriangle};
use regions::Regions;

use crate::error::{Error, Result};
use crate::geom::farthest_point::farthest_point_selection;
use crate::geom::Label;
use crate::geom::{triangle, Aabb};
use crate::io::write_bytes_atomic;
use crate::options::OptionName;
use crate::surface::TriMesh;
use crate::trace::{Fascicles, Termination};

/// What the lines are coloured by.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ColorBy {
    /// The potential at each point (1 at the origin, 0 at the insertion).
    #[default]
    Potential,
    /// Each line's length (from [`Scene::line_values`] when given, else its arc length).
    Length,
    /// Each line's pennation angle (from [`Scene::line_values`], required).
    Pennation,
    /// The origin region (head) each line starts from, in that region's shade.
    Head,
    /// How each line ended: reached the insertion, left the volume, stalled, too long.
    Termination,
}

crate::named_choices!(ColorBy, "colouring", [
    Potential => "potential": "The potential along each line (1 at the origin, 0 at the insertion)",
    Length => "length": "Each line's length",
    Pennation => "pennation": "Each line's pennation: the angle of its chord to the line of action",
    Head => "head": "The head each line starts from (the origin patch it leaves), in that patch's shade",
    Termination => "termination": "How each line ended: reached the insertion, left the volume, stalled or too long",
]);

impl ColorBy {
    /// The legend's name of the quantity.
    pub fn label(self) -> &'static str {
        match self {
            ColorBy::Potential => "potential",
            ColorBy::Length => "length",
            ColorBy::Pennation => "pennation (deg)",
            ColorBy::Head => "head",
            ColorBy::Termination => "termination",
        }
    }

    /// Whether lines take one colour per category rather than the colormap.
    pub fn is_categorical(self) -> bool {
        matches!(self, ColorBy::Head | ColorBy::Termination)
    }
}

/// Picture background.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Background {
    #[default]
    White,
    Dark,
}

impl Background {
    /// Background colour (sRGB, 0..1) and the text colour on it.
    pub fn colors(self) -> ([f32; 3], [u8; 3]) {
        match self {
            Background::White => ([1.0, 1.0, 1.0], [20, 20, 20]),
            Background::Dark => ([0.07, 0.07, 0.09], [235, 235, 235]),
        }
    }
}

/// What to draw.
#[derive(Debug, Clone, Copy)]
pub struct Scene<'a> {
    pub surface: Option<&'a TriMesh>,
    pub fascicles: &'a Fascicles,
    /// One value per line for [`ColorBy::Length`] and [`ColorBy::Pennation`].
    pub line_values: Option<&'a [f64]>,
    /// Per surface triangle, its label: the origin and the insertion are painted in shades of
    /// [`ORIGIN_COLOR`] and [`INSERTION_COLOR`] (one per connected patch) and named in a key
    /// under the legend (ignored when it does not have one label per triangle).
    pub labels: Option<&'a [Label]>,
    /// Per surface triangle, whether it bounds tendon: free faces that do are tinted
    /// [`TENDON_COLOR`] and the key names it (ignored unless one per triangle).
    pub tendon: Option<&'a [bool]>,
    /// The run's numbers, written under the muscle.
    pub caption: Option<&'a Caption>,
}

impl<'a> Scene<'a> {
    /// A scene of a surface (or none) and its fascicles, without values, labels, tendon or
    /// caption (set those with struct update syntax).
    pub fn new(surface: Option<&'a TriMesh>, fascicles: &'a Fascicles) -> Self {
        Self {
            surface,
            fascicles,
            line_values: None,
            labels: None,
            tendon: None,
            caption: None,
        }
    }
}

/// The colour of the origin's faces (orange).
pub const ORIGIN_COLOR: [f32; 3] = [0.95, 0.45, 0.05];
/// The colour of the insertion's faces (blue).
pub const INSERTION_COLOR: [f32; 3] = [0.15, 0.40, 0.90];
/// The opacity of attachment faces: they show through the fascicles' ends but stand out from
/// the veil of the free surface.
pub const ATTACHMENT_ALPHA: f32 = 0.75;
/// The colour of free faces over tendon (a pale straw, as the viewer shows it).
pub const TENDON_COLOR: [f32; 3] = [0.80, 0.72, 0.52];
/// Their opacity: more than the veil's, less than an attachment's.
pub const TENDON_ALPHA: f32 = 0.5;
/// The warning colour: the dot where a line that did not reach the insertion ended.
pub const WARNING_COLOR: [f32; 3] = [0.90, 0.0, 0.0];

/// The colours of [`ColorBy::Termination`], by [`Termination::code`].
pub const TERMINATION_COLORS: [[f32; 3]; 4] = [
    [0.13, 0.60, 0.33],
    WARNING_COLOR,
    [0.58, 0.25, 0.72],
    [0.55, 0.36, 0.16],
];

/// The labels of `scene`'s surface when there is one per triangle.
/// The tendon flags of the scene when there is one per surface triangle and some are set.
fn surface_tendon<'a>(scene: &Scene<'a>) -> Option<&'a [bool]> {
    match (scene.surface, scene.tendon) {
        (Some(s), Some(t)) if t.len() == s.len() && t.contains(&true) => Some(t),
        _ => None,
    }
}

fn surface_labels<'a>(scene: &Scene<'a>) -> Option<&'a [Label]> {
    match (scene.surface, scene.labels) {
        (Some(s), Some(l)) if l.len() == s.len() => Some(l),
        _ => None,
    }
}

/// How to draw it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RenderOptions {
    /// One panel per view, side by side (at least one).
    pub views: Vec<View>,
    /// Picture size in pixels `[width, height]`; `None` fits the canvas to the muscle's
    /// projected shape ([`layout::AUTO_HEIGHT`] pixels high).
    pub size: Option<[u32; 2]>,
    pub color_by: ColorBy,
    pub background: Background,
    /// A title line at the top, if any.
    pub title: Option<String>,
    /// Opacity of the surface veil, 0..1.
    pub surface_alpha: f32,
    /// Line width in pixels.
    pub line_width: f64,
    pub antialias: bool,
    /// The legend, the key, the scale bar and the caption.
    pub legend: bool,
    /// Draw at most this many fascicles, well spread over their seeds (farthest-point
    /// selection, as the tubes choose theirs); `None` draws every one. A thousand lines read
    /// as one flat band and cost most of the picture's time.
    pub max_lines: Option<usize>,
    /// How much darker the farthest line is than the nearest (0: no depth cueing).
    pub depth_cue: f32,
    /// The legend's name of the values, when [`Scene::line_values`] hold something else than
    /// what `color_by` names (`compare` colours tracts by their angle to the field).
    pub value_label: Option<String>,
}

/// The views drawn by default: front and side.
pub const DEFAULT_VIEWS: [View; 2] = [View::Front, View::Side];

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            views: DEFAULT_VIEWS.to_vec(),
            size: None,
            color_by: ColorBy::Potential,
            background: Background::White,
            title: None,
            surface_alpha: 0.3,
            line_width: 1.6,
            antialias: true,
            legend: true,
            max_lines: Some(DEFAULT_MAX_LINES),
            depth_cue: 0.45,
            value_label: None,
        }
    }
}

/// The number of fascicles a picture draws by default.
pub const DEFAULT_MAX_LINES: usize = 300;

/// The indices of the fascicles `options` draws, in order: all of them, or at most
/// `max_lines` well spread over their seeds (lines without a finite first point are never
/// picked while others remain). The lines that did not reach the insertion are what a reader
/// must check, so they are drawn first, up to a quarter of the budget (spread over their
/// seeds when there are more), and the rest of it is spread over the other lines.
pub fn drawn_lines(fascicles: &Fascicles, options: &RenderOptions) -> Vec<usize> {
    let lines = &fascicles.lines;
    let n = lines.len();
    let k = match options.max_lines {
        Some(k) if k < n => k,
        _ => return (0..n).collect(),
    };
    let has_seed = |i: &usize| lines[*i].points.first().is_some_and(|p| p.is_finite());
    let failed: Vec<usize> = (0..n)
        .filter(|&i| has_seed(&i) && lines[i].termination != Termination::ReachedInsertion)
        .collect();
    let mut picked = spread(fascicles, &failed, (k / 4).min(failed.len()));
    // The rest of the budget goes to every other line, failures beyond the quarter included.
    let mut chosen = vec![false; n];
    picked.iter().for_each(|&i| chosen[i] = true);
    let rest: Vec<usize> = (0..n).filter(|&i| has_seed(&i) && !chosen[i]).collect();
    picked.extend(spread(fascicles, &rest, k - picked.len()));
    picked.sort_unstable();
    picked
}

/// `k` of the `candidates` (line indices) well spread over their seeds.
fn spread(fascicles: &Fascicles, candidates: &[usize], k: usize) -> Vec<usize> {
    let seeds: Vec<DVec3> = candidates
        .iter()
        .map(|&i| fascicles.lines[i].points[0])
        .collect();
    farthest_point_selection(&seeds, k)
        .into_iter()
        .map(|j| candidates[j])
        .collect()
}

/// Largest picture side accepted.
pub const MAX_SIDE: u32 = 16384;

/// The most views one picture takes.
pub const MAX_VIEWS: usize = 4;

impl RenderOptions {
    /// Checks the option values: a width and a height of 16 to [`MAX_SIDE`] pixels, and one
    /// to [`MAX_VIEWS`] views.
    pub fn validate(&self) -> Result<()> {
        if let Some([w, h]) = self.size {
            for (option, v) in [(OptionName::Width, w), (OptionName::Height, h)] {
                if !(16..=MAX_SIDE).contains(&v) {
                    let problem = format!("must be between 16 and {MAX_SIDE} pixels, not {v}");
                    return Err(Error::option(option, problem));
                }
            }
        }
        if !(1..=MAX_VIEWS).contains(&self.views.len()) {
            let problem = format!("must name 1 to {MAX_VIEWS} views, not {}", self.views.len());
            return Err(Error::option(OptionName::View, problem));
        }
        Ok(())
    }
}

/// What colours the drawn lines take and how the legend explains them.
struct LinePaint {
    /// Per drawn line, its flat colour (categorical colourings only).
    colors: Option<Vec<[f32; 3]>>,
    legend: Legend,
}

/// The categories of a categorical colouring: per drawn line, its category's colour, and the
/// categories present with their line counts.
fn categories(
    scene: &Scene,
    color_by: ColorBy,
    regions: Option<&Regions>,
    drawn: &[usize],
) -> (Vec<[f32; 3]>, Vec<Entry>) {
    let lines = &scene.fascicles.lines;
    match color_by {
        ColorBy::Termination => {
            let all = [
                Termination::ReachedInsertion,
                Termination::LeftVolume,
                Termination::Stalled,
                Termination::TooLong,
            ];
            let colors: Vec<[f32; 3]> = drawn
                .iter()
                .map(|&i| TERMINATION_COLORS[lines[i].termination.code() as usize])
                .collect();
            let entries = all
                .iter()
                .filter_map(|&t| {
                    let n = drawn.iter().filter(|&&i| lines[i].termination == t).count();
                    let name = t.name().replace('_', " ");
                    (n > 0).then(|| {
                        Entry::new(
                            format!("{name} ({n})"),
                            TERMINATION_COLORS[t.code() as usize],
                        )
                    })
                })
                .collect();
            (colors, entries)
        }
        _ => {
            const NO_HEAD: [f32; 3] = [0.55, 0.55, 0.55];
            let heads = match (regions, scene.surface) {
                (Some(r), Some(s)) => r.heads(s, scene.fascicles, drawn),
                _ => vec![None; drawn.len()],
            };
            let color = |h: Option<u32>| match (h, regions) {
                (Some(k), Some(r)) => r.regions[k as usize].color,
                _ => NO_HEAD,
            };
            let colors = heads.iter().map(|&h| color(h)).collect();
            let mut present: Vec<Option<u32>> = heads.clone();
            present.sort_unstable();
            present.dedup();
            let single = present.len() == 1;
            let entries = present
                .into_iter()
                .map(|h| {
                    let n = heads.iter().filter(|&&x| x == h).count();
                    let name = match (h, regions) {
                        (Some(k), Some(r)) if !single => {
                            format!("ORIGIN {} ({n})", r.regions[k as usize].rank + 1)
                        }
                        (Some(_), Some(_)) => format!("ORIGIN ({n})"),
                        _ => format!("NO ORIGIN ({n})"),
                    };
                    Entry::new(name, color(h))
                })
                .collect();
            (colors, entries)
        }
    }
}

fn paint(
    scene: &Scene,
    options: &RenderOptions,
    regions: Option<&Regions>,
    drawn: &[usize],
    values: &[Vec<f64>],
) -> LinePaint {
    // Coloured by head, the legend itself names the origins.
    let mut key: Vec<Entry> = regions
        .map(|r| r.key().into_iter().map(|(n, c)| Entry::new(n, c)).collect())
        .unwrap_or_default();
    if options.color_by == ColorBy::Head {
        key.retain(|e| !e.name.starts_with("ORIGIN"));
    }
    if surface_tendon(scene).is_some() {
        key.push(Entry::new("TENDON", TENDON_COLOR));
    }
    let lines = &scene.fascicles.lines;
    let not_reached = |i: &usize| lines[*i].termination != Termination::ReachedInsertion;
    let failed = drawn.iter().filter(|i| not_reached(i)).count();
    let all_failed = (0..lines.len()).filter(not_reached).count();
    if failed > 0 {
        let count = if failed < all_failed {
            format!("{failed} OF {all_failed}")
        } else {
            failed.to_string()
        };
        key.push(Entry::new(format!("NOT REACHED ({count})"), WARNING_COLOR));
    }
    let name = options
        .value_label
        .clone()
        .unwrap_or_else(|| options.color_by.label().to_string());
    if options.color_by.is_categorical() {
        let (colors, entries) = categories(scene, options.color_by, regions, drawn);
        LinePaint {
            colors: Some(colors),
            legend: Legend {
                name,
                colours: Colours::Categories(entries),
                key,
            },
        }
    } else {
        let scale = ColorScale::spanning(drawn.iter().flat_map(|&i| values[i].iter().copied()));
        LinePaint {
            colors: None,
            legend: Legend {
                name,
                colours: Colours::Bar(scale),
                key,
            },
        }
    }
}

/// Draws `scene` headlessly. Errors: a picture size outside 16..=16384, no view or more than
/// [`MAX_VIEWS`], `Pennation` without line values, or line values of the wrong count.
pub fn render(scene: &Scene, options: &RenderOptions) -> Result<image::RgbaImage> {
    let Plan {
        values,
        regions,
        drawn,
        paint,
        caption,
        layout,
    } = Plan::new(scene, options)?;
    let (bg, fg) = options.background.colors();
    let (w, h) = (layout.width as usize, layout.height as usize);
    let mut canvas = Canvas::new(w, h, bg);
    let bounds = scene_bounds(scene);
    let rims = match (scene.surface, &regions) {
        (Some(s), Some(r)) => r.rims(s),
        _ => Vec::new(),
    };
    let (mut segments, mut marks, mut outlines, mut triangles) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for camera in &layout.panels {
        let cue = DepthCue::new(camera, &bounds, options.depth_cue);
        let project = Projection {
            camera,
            cue,
            values: &values,
            colors: paint.colors.as_deref(),
        };
        segments.extend(project.segments(scene, &drawn));
        marks.extend(project.failed_ends(scene, &drawn));
        outlines.extend(rims.iter().map(|&(a, b, color)| ScreenSegment {
            a: project.project(a),
            b: project.project(b),
            value_a: 0.0,
            value_b: 0.0,
            color: Some(color),
            shade: [1.0; 2],
        }));
        if let Some(s) = scene.surface {
            let tendon = surface_tendon(scene);
            triangles.extend(shade_surface(s, regions.as_ref(), tendon, camera, options));
        }
    }
    let bands = h.div_ceil(BAND_ROWS);
    let style = LineStyle {
        width: options.line_width,
        antialias: options.antialias,
    };
    let mark_style = LineStyle {
        width: (3.5 * options.line_width).max(5.0),
        antialias: options.antialias,
    };
    let rim_style = LineStyle {
        width: rim_width(options.line_width),
        antialias: options.antialias,
    };
    let seg_bins = bin_by_band(
        segments.iter().map(|s| s.bounds(0.5 * style.width + 1.0)),
        bands,
    );
    let mark_bins = bin_by_band(
        marks.iter().map(|s| s.bounds(0.5 * mark_style.width + 1.0)),
        bands,
    );
    let rim_bins = bin_by_band(
        outlines
            .iter()
            .map(|s| s.bounds(0.5 * rim_style.width + 1.0)),
        bands,
    );
    let tri_bins = bin_by_band(triangles.iter().map(|t| t.bounds()), bands);
    let scale = layout.scale;
    canvas.for_each_band(|band| {
        let b = band.y0 / BAND_ROWS;
        for &i in &seg_bins[b] {
            draw_segment(band, &segments[i as usize], style, &scale);
        }
        for &i in &rim_bins[b] {
            draw_segment(band, &outlines[i as usize], rim_style, &scale);
        }
        for &i in &mark_bins[b] {
            draw_segment(band, &marks[i as usize], mark_style, &scale);
        }
        for &i in &tri_bins[b] {
            blend_triangle(band, &triangles[i as usize]);
        }
    });
    let mut img = canvas.to_rgba();
    if options.legend {
        paint.legend.draw(&mut img, &layout, fg);
        let panel_h = layout.panels.first().map_or(0.0, |c| {
            let [_, y0, _, y1] = c.projected_box(&bounds);
            y1 - y0
        });
        annotate::draw_scale_bar(&mut img, &layout, panel_h, fg);
        annotate::draw_caption(&mut img, &layout, &caption, fg);
    }
    if let Some(t) = &options.title {
        let s = layout.text_scale as i64;
        text::draw_text(&mut img, 3 * s, 3 * s, t, layout.text_scale, fg);
    }
    Ok(img)
}

/// The width of the attachments' outlines for lines `line_width` pixels wide.
pub fn rim_width(line_width: f64) -> f64 {
    (2.5 * line_width).max(4.0)
}

/// Writes `image` as PNG atomically.
pub fn write_png(path: &Path, image: &image::RgbaImage) -> Result<()> {
    let mut bytes = Vec::new();
    image
        .write_to(
            &mut std::io::Cursor::new(&mut bytes),
            image::ImageFormat::Png,
        )
        .map_err(|e| Error::io(path, "encode PNG", std::io::Error::other(e.to_string())))?;
    write_bytes_atomic(path, &bytes)
}

/// What a picture draws, worked out before drawing: the lines' values, the attachment
/// regions, the lines drawn, their colours and legend, the caption's lines and the layout.
struct Plan {
    values: Vec<Vec<f64>>,
    regions: Option<Regions>,
    drawn: Vec<usize>,
    paint: LinePaint,
    caption: Vec<String>,
    layout: Layout,
}

impl Plan {
    fn new(scene: &Scene, options: &RenderOptions) -> Result<Plan> {
        options.validate()?;
        let values = line_point_values(scene, options.color_by)?;
        let regions = match (scene.surface, surface_labels(scene)) {
            (Some(s), Some(l)) => Some(Regions::of_surface(s, l)),
            _ => None,
        };
        let drawn = drawn_lines(scene.fascicles, options);
        let paint = paint(scene, options, regions.as_ref(), &drawn, &values);
        let caption = scene.caption.map(Caption::lines).unwrap_or_default();
        let layout = layout::layout(scene, options, &paint.legend, &caption)?;
        Ok(Plan {
            values,
            regions,
            drawn,
            paint,
            caption,
            layout,
        })
    }
}

/// The picture layout for `scene` (panels, legend, title, footer), as [`render`] uses it.
pub fn layout(scene: &Scene, options: &RenderOptions) -> Result<Layout> {
    Ok(Plan::new(scene, options)?.layout)
}

/// The box the cameras frame: the surface's (finite vertices), which holds the fascicles, or
/// without a surface the fascicles' points. Framing by the surface alone makes the picture of
/// a run folder, whose fascicles are read back in single precision, the run's own.
pub fn scene_bounds(scene: &Scene) -> Aabb {
    if let Some(s) = scene.surface.filter(|s| !s.is_empty()) {
        let b = Aabb::from_points(s.vertices.iter().filter(|p| p.is_finite()));
        if !b.is_empty() {
            return b;
        }
    }
    let mut b = Aabb::empty();
    for l in &scene.fascicles.lines {
        b = b.union(Aabb::from_points(l.points.iter().filter(|p| p.is_finite())));
    }
    b
}

/// Per line, the value at each point for `color_by` (zeros for the categorical colourings,
/// whose colours are per line).
pub fn line_point_values(scene: &Scene, color_by: ColorBy) -> Result<Vec<Vec<f64>>> {
    let lines = &scene.fascicles.lines;
    if let Some(v) = scene.line_values {
        if v.len() != lines.len() {
            return Err(Error::input(format!(
                "{} line values for {} fascicles",
                v.len(),
                lines.len()
            )));
        }
    }
    Ok(match color_by {
        // At single precision, as fascicles.vtp keeps it (see `Projection::project`).
        ColorBy::Potential => lines
            .iter()
            .map(|l| {
                (0..l.points.len())
                    .map(|i| l.potential.get(i).map_or(f64::NAN, |&u| u as f32 as f64))
                    .collect()
            })
            .collect(),
        ColorBy::Head | ColorBy::Termination => {
            lines.iter().map(|l| vec![0.0; l.points.len()]).collect()
        }
        ColorBy::Length | ColorBy::Pennation => {
            let per_line: Vec<f64> = match (scene.line_values, color_by) {
                (Some(v), _) => v.to_vec(),
                (None, ColorBy::Length) => lines.iter().map(|l| l.length()).collect(),
                _ => {
                    return Err(Error::input(
                        "colouring by pennation needs the pennation angle of every fascicle",
                    ))
                }
            };
            lines
                .iter()
                .zip(per_line)
                .map(|(l, v)| vec![v; l.points.len()])
                .collect()
        }
    })
}

/// Depth cueing of one panel: brightness 1 at the scene's nearest depth, `1 - cue` at its
/// farthest.
#[derive(Debug, Clone, Copy)]
struct DepthCue {
    near: f64,
    span: f64,
    cue: f32,
}

impl DepthCue {
    fn new(camera: &Camera, bounds: &Aabb, cue: f32) -> Self {
        let (mut near, mut far) = (f64::INFINITY, f64::NEG_INFINITY);
        if !bounds.is_empty() {
            for i in 0..8 {
                let pick = |bit: usize, lo: f64, hi: f64| if i & bit == 0 { lo } else { hi };
                let c = DVec3::new(
                    pick(1, bounds.min.x, bounds.max.x),
                    pick(2, bounds.min.y, bounds.max.y),
                    pick(4, bounds.min.z, bounds.max.z),
                );
                let d = camera.project(c).depth;
                near = near.min(d);
                far = far.max(d);
            }
        }
        let span = far - near;
        DepthCue {
            near,
            span,
            cue: if span > 0.0 && span.is_finite() {
                cue.clamp(0.0, 1.0)
            } else {
                0.0
            },
        }
    }

    fn shade(&self, depth: f64) -> f32 {
        if self.cue == 0.0 || !depth.is_finite() {
            return 1.0;
        }
        let f = ((depth - self.near) / self.span).clamp(0.0, 1.0) as f32;
        1.0 - self.cue * f
    }
}

/// How one panel projects the lines.
struct Projection<'a> {
    camera: &'a Camera,
    cue: DepthCue,
    values: &'a [Vec<f64>],
    /// Per drawn line, its flat colour.
    colors: Option<&'a [[f32; 3]]>,
}

impl Projection<'_> {
    /// The pixel position and depth of `q`, taken at single precision (2e-5 mm on a 300 mm
    /// muscle, far below a pixel): a run's picture and the picture of its folder, whose
    /// fascicles.vtp keeps single precision, are then drawn from the same numbers.
    fn project(&self, q: DVec3) -> [f64; 3] {
        let s = self.camera.project(q.as_vec3().as_dvec3());
        [s.x, s.y, s.depth]
    }

    /// The fascicles as screen segments, each polyline simplified to within a fifth of a
    /// pixel (and as little in depth and colour) of its drawn shape.
    fn segments(&self, scene: &Scene, drawn: &[usize]) -> Vec<ScreenSegment> {
        let values = self.values;
        let (lo, hi) = drawn
            .iter()
            .flat_map(|&i| &values[i])
            .filter(|x| x.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                (a.min(x), b.max(x))
            });
        let tolerance = Tolerance {
            pixels: 0.2,
            depth: 0.2 / self.camera.scale.max(f64::MIN_POSITIVE),
            value: if hi > lo { 1e-3 * (hi - lo) } else { 0.0 },
        };
        let mut out = Vec::new();
        for (k, &i) in drawn.iter().enumerate() {
            let (l, v) = (&scene.fascicles.lines[i], &values[i]);
            let p: Vec<[f64; 3]> = l.points.iter().map(|&q| self.project(q)).collect();
            let keep = simplify(&p, v, tolerance);
            let color = self.colors.map(|c| c[k]);
            for w in keep.windows(2) {
                let (i, j) = (w[0], w[1]);
                if p[i].iter().chain(&p[j]).all(|c| c.is_finite()) {
                    out.push(ScreenSegment {
                        a: p[i],
                        b: p[j],
                        value_a: v[i],
                        value_b: v[j],
                        color,
                        shade: [self.cue.shade(p[i][2]), self.cue.shade(p[j][2])],
                    });
                }
            }
        }
        out
    }

    /// A dot in the warning colour where each drawn line that did not reach the insertion
    /// ended.
    fn failed_ends(&self, scene: &Scene, drawn: &[usize]) -> Vec<ScreenSegment> {
        drawn
            .iter()
            .filter_map(|&i| {
                let l = &scene.fascicles.lines[i];
                if l.termination == Termination::ReachedInsertion {
                    return None;
                }
                let end = self.project(*l.points.iter().rev().find(|p| p.is_finite())?);
                Some(ScreenSegment {
                    a: end,
                    b: end,
                    value_a: 0.0,
                    value_b: 0.0,
                    color: Some(WARNING_COLOR),
                    shade: [1.0; 2],
                })
            })
            .collect()
    }
}

/// Shaded, projected surface triangles sorted back to front (farthest first; ties in input
/// order).
fn shade_surface(
    s: &TriMesh,
    regions: Option<&Regions>,
    tendon: Option<&[bool]>,
    camera: &Camera,
    options: &RenderOptions,
) -> Vec<ScreenTriangle> {
    let light = (-camera.direction + 0.35 * camera.up + 0.25 * camera.right).normalize();
    let base: [f32; 3] = match options.background {
        Background::White => [0.80, 0.62, 0.56],
        Background::Dark => [0.88, 0.80, 0.76],
    };
    let projected: Vec<[f64; 3]> = s
        .vertices
        .par_iter()
        .map(|&p| {
            let q = camera.project(p);
            [q.x, q.y, q.depth]
        })
        .collect();
    let mut tris: Vec<(f64, ScreenTriangle)> = (0..s.len())
        .into_par_iter()
        .filter_map(|t| {
            let [a, b, c] = s.corners(t);
            let n = triangle::unit_normal(a, b, c);
            if n == DVec3::ZERO || !n.is_finite() {
                return None;
            }
            let intensity = (0.35 + 0.65 * n.dot(light).abs()) as f32;
            let [i, j, k] = s.triangles[t];
            let corners = [
                projected[i as usize],
                projected[j as usize],
                projected[k as usize],
            ];
            let region = regions.and_then(|r| {
                r.of_triangle
                    .get(t)
                    .copied()
                    .flatten()
                    .map(|k| &r.regions[k as usize])
            });
            let over_tendon = tendon.is_some_and(|f| f[t]);
            let (color, alpha) = match region {
                Some(r) => (r.color, ATTACHMENT_ALPHA),
                None if over_tendon => (TENDON_COLOR, TENDON_ALPHA.max(options.surface_alpha)),
                None => (base, options.surface_alpha),
            };
            let tri = ScreenTriangle {
                corners,
                color: color.map(|x| (x * intensity).min(1.0)),
                alpha,
            };
            Some((tri.mean_depth(), tri))
        })
        .collect();
    tris.sort_by(|a, b| b.0.total_cmp(&a.0));
    tris.into_iter().map(|(_, t)| t).collect()
}

/// For every band of rows, the primitives (in input order) whose box reaches it.
fn bin_by_band(boxes: impl Iterator<Item = [f64; 4]>, bands: usize) -> Vec<Vec<u32>> {
    let mut bins = vec![Vec::new(); bands];
    let rows = BAND_ROWS as f64;
    for (i, [_, ymin, _, ymax]) in boxes.enumerate() {
        if !(ymin.is_finite() && ymax.is_finite()) {
            continue;
        }
        let b0 = ((ymin - 1.0) / rows).floor().max(0.0) as usize;
        let b1 = (((ymax + 1.0) / rows).floor().max(0.0) as usize).min(bands.saturating_sub(1));
        for bin in bins.iter_mut().take(b1 + 1).skip(b0) {
            bin.push(i as u32);
        }
    }
    bins
}

#[cfg(test)]
mod tests {
    use super::colormap::distance_to_colormap;
    use super::*;
    use crate::test_support::{cap_labels, capped_cylinder, fascicle};
    use crate::trace::Termination;
    use std::f64::consts::PI;

    /// A cylinder with helical fascicles around its axis.
    fn scene_parts() -> (TriMesh, Fascicles) {
        let surface = capped_cylinder(5.0, 30.0, 32, 6);
        let lines = (0..24)
            .map(|k| {
                let a0 = k as f64 * std::f64::consts::TAU / 24.0;
                let r = 1.0 + 3.0 * (k % 4) as f64 / 3.0;
                let pts = (0..40)
                    .map(|i| {
                        let f = i as f64 / 39.0;
                        let a = a0 + f;
                        DVec3::new(r * a.cos(), r * a.sin(), 30.0 * f)
                    })
                    .collect();
                fascicle(pts, Termination::ReachedInsertion)
            })
            .collect();
        (surface, Fascicles { lines })
    }

    fn small(view: View) -> RenderOptions {
        RenderOptions {
            views: vec![view],
            size: Some([320, 240]),
            depth_cue: 0.0,
            ..RenderOptions::default()
        }
    }

    fn is_background(p: &image::Rgba<u8>) -> bool {
        p.0 == [255, 255, 255, 255]
    }

    #[test]
    fn lines_that_did_not_reach_are_drawn_first_up_to_a_quarter_of_the_budget() {
        let (_, mut f) = scene_parts();
        let with = |max_lines| RenderOptions {
            max_lines: Some(max_lines),
            ..small(View::Front)
        };
        let failed = |f: &Fascicles, drawn: &[usize]| {
            drawn
                .iter()
                .filter(|&&i| f.lines[i].termination != Termination::ReachedInsertion)
                .count()
        };
        // Three neighbouring seeds fail: spreading alone would draw at most one of them.
        for i in [5, 6, 7] {
            f.lines[i].termination = Termination::LeftVolume;
        }
        let drawn = drawn_lines(&f, &with(12));
        assert_eq!(drawn.len(), 12);
        assert!(drawn.windows(2).all(|w| w[0] < w[1]));
        assert!([5, 6, 7].iter().all(|i| drawn.contains(i)), "{drawn:?}");
        // More failures than a quarter of the budget: a quarter of it, the rest spread.
        for line in &mut f.lines[..12] {
            line.termination = Termination::Stalled;
        }
        let drawn = drawn_lines(&f, &with(8));
        assert_eq!(drawn.len(), 8);
        let n = failed(&f, &drawn);
        assert!(
            (2..8).contains(&n),
            "{n} failed of {drawn:?}: not only failures"
        );
        // All failed: the budget is still filled.
        for line in &mut f.lines {
            line.termination = Termination::TooLong;
        }
        let drawn = drawn_lines(&f, &with(8));
        assert_eq!((drawn.len(), failed(&f, &drawn)), (8, 8));
    }

    #[test]
    fn max_lines_draws_that_many_well_spread_lines() {
        let (_, f) = scene_parts();
        let scene = Scene::new(None, &f);
        let with = |max_lines| RenderOptions {
            max_lines,
            legend: false,
            ..small(View::Front)
        };
        // Four lines: sorted, distinct, spread over the seeds (not the first four).
        let four = drawn_lines(&f, &with(Some(4)));
        assert_eq!(four.len(), 4);
        assert!(four.windows(2).all(|w| w[0] < w[1]));
        assert_ne!(four, vec![0, 1, 2, 3]);
        assert_eq!(drawn_lines(&f, &with(None)).len(), 24);
        assert_eq!(drawn_lines(&f, &with(Some(100))).len(), 24);
        // Fewer lines, fewer line pixels (no surface: every non-background pixel is a line's).
        let picked = render(&scene, &with(Some(4))).unwrap();
        let drawn = picked.pixels().filter(|p| !is_background(p)).count();
        let all = render(&scene, &with(None)).unwrap();
        let every = all.pixels().filter(|p| !is_background(p)).count();
        assert!(drawn > 0 && 3 * drawn < every, "{drawn} of {every}");
    }

    #[test]
    fn background_outside_and_foreground_inside_the_projected_box() {
        let (s, f) = scene_parts();
        let scene = Scene::new(Some(&s), &f);
        let opts = small(View::Front);
        let img = render(&scene, &opts).unwrap();
        let lay = layout(&scene, &opts).unwrap();
        let [x0, y0, x1, y1] = lay.panels[0].projected_box(&scene_bounds(&scene));
        let legend_x = lay.legend[0] as u32;
        let (mut inside, mut inside_fg, mut outside_fg) = (0, 0, 0);
        for (x, y, p) in img.enumerate_pixels() {
            if x >= legend_x || y as i64 >= lay.footer[1] {
                continue;
            }
            let (cx, cy) = (x as f64 + 0.5, y as f64 + 0.5);
            // Lines reach half their width plus the anti-aliasing pixel beyond their points.
            let pad = 0.5 * opts.line_width + 1.0;
            let within = cx >= x0 - pad && cx <= x1 + pad && cy >= y0 - pad && cy <= y1 + pad;
            if within {
                inside += 1;
                inside_fg += !is_background(p) as u32;
            } else {
                outside_fg += !is_background(p) as u32;
            }
        }
        assert_eq!(outside_fg, 0, "ink outside the scene's box");
        // The cylinder seen from the front fills its box.
        assert!(
            inside_fg as f64 > 0.9 * inside as f64,
            "{inside_fg} of {inside}"
        );
        // The legend shows: the bar holds colormap colours from one end to the other.
        let [bx, by, bw, bh] = text::draw_legend(
            &mut img.clone(),
            lay.legend,
            "potential",
            &lay.scale,
            lay.text_scale,
            [20, 20, 20],
        )
        .bar;
        let mid = (bx + bw / 2) as u32;
        let top = img.get_pixel(mid, by as u32).0;
        let bottom = img.get_pixel(mid, (by + bh - 1) as u32).0;
        assert_eq!([top[0], top[1], top[2]], colormap::VIRIDIS[255]);
        assert_eq!([bottom[0], bottom[1], bottom[2]], colormap::VIRIDIS[0]);
        let legend_ink = img
            .enumerate_pixels()
            .filter(|(x, _, p)| *x >= legend_x && p.0[0] < 60 && p.0[1] < 60 && p.0[2] < 60)
            .count();
        assert!(legend_ink > 50, "legend labels missing: {legend_ink}");
    }

    #[test]
    fn fascicle_pixels_take_colormap_colours() {
        let (_, f) = scene_parts();
        let scene = Scene::new(None, &f);
        let opts = RenderOptions {
            antialias: false,
            legend: false,
            line_width: 2.0,
            ..small(View::Iso)
        };
        let img = render(&scene, &opts).unwrap();
        let drawn: Vec<[u8; 3]> = img
            .pixels()
            .filter(|p| !is_background(p))
            .map(|p| [p.0[0], p.0[1], p.0[2]])
            .collect();
        assert!(drawn.len() > 500);
        assert!(drawn.iter().all(|&c| distance_to_colormap(c) == 0));
        // Both ends of the potential range are present.
        let lows = drawn.iter().filter(|&&c| c == colormap::VIRIDIS[0]).count();
        let highs = drawn
            .iter()
            .filter(|&&c| c == colormap::VIRIDIS[255])
            .count();
        assert!(lows > 0 && highs > 0);
        // A fully transparent surface changes no pixel (the same bounds through two corner
        // points that draw nothing).
        let (s, _) = scene_parts();
        let b = s.bounding_box();
        let mut framed = f.clone();
        for corner in [b.min, b.max] {
            framed
                .lines
                .push(fascicle(vec![corner], Termination::ReachedInsertion));
        }
        let framed_scene = Scene::new(None, &framed);
        let img = render(&framed_scene, &opts).unwrap();
        let veiled = render(
            &Scene {
                surface: Some(&s),
                ..scene
            },
            &RenderOptions {
                surface_alpha: 0.0,
                antialias: false,
                legend: false,
                line_width: 2.0,
                ..small(View::Iso)
            },
        )
        .unwrap();
        assert!(veiled == img, "a fully transparent surface changes nothing");
    }

    #[test]
    fn different_views_give_different_pictures() {
        let (s, f) = scene_parts();
        let scene = Scene::new(Some(&s), &f);
        let pics: Vec<image::RgbaImage> = [View::Front, View::Side, View::Top, View::Iso]
            .iter()
            .map(|&v| render(&scene, &small(v)).unwrap())
            .collect();
        for i in 0..4 {
            for j in i + 1..4 {
                let differing = pics[i]
                    .pixels()
                    .zip(pics[j].pixels())
                    .filter(|(a, b)| a != b)
                    .count();
                assert!(
                    differing > 1000,
                    "views {i} and {j} differ in {differing} pixels"
                );
            }
        }
        // The top view of an upright cylinder is a disc: its ink is about pi/4 of its box.
        let top = &pics[2];
        let ink = top.pixels().filter(|p| !is_background(p)).count() as f64;
        let lay = layout(&scene, &small(View::Top)).unwrap();
        let [x0, y0, x1, y1] = lay.panels[0].projected_box(&scene_bounds(&scene));
        let legend_ink = top
            .enumerate_pixels()
            .filter(|(x, y, p)| {
                (*x >= lay.legend[0] as u32 || *y as i64 >= lay.footer[1]) && !is_background(p)
            })
            .count() as f64;
        let ratio = (ink - legend_ink) / ((x1 - x0) * (y1 - y0));
        assert!(
            (ratio - std::f64::consts::FRAC_PI_4).abs() < 0.05,
            "{ratio}"
        );
    }

    #[test]
    fn per_line_values_and_options_are_checked() {
        let (s, f) = scene_parts();
        let pennation: Vec<f64> = (0..f.lines.len()).map(|k| k as f64).collect();
        let mut scene = Scene::new(Some(&s), &f);
        let penn = RenderOptions {
            color_by: ColorBy::Pennation,
            ..small(View::Front)
        };
        assert!(render(&scene, &penn)
            .unwrap_err()
            .to_string()
            .contains("pennation"));
        scene.line_values = Some(&pennation);
        let img = render(&scene, &penn).unwrap();
        assert_eq!(img.dimensions(), (320, 240));
        scene.line_values = Some(&pennation[1..]);
        assert!(render(&scene, &penn).is_err());
        scene.line_values = None;
        let by_length = render(
            &scene,
            &RenderOptions {
                color_by: ColorBy::Length,
                background: Background::Dark,
                title: Some("Cylinder phantom".into()),
                ..small(View::Front)
            },
        )
        .unwrap();
        // Dark background in the corner; title ink in the top band.
        assert!(by_length.get_pixel(319, 239).0[0] < 30);
        assert!(by_length
            .enumerate_pixels()
            .any(|(_, y, p)| y < 20 && p.0[0] > 200));
        for (w, h) in [(0, 100), (100, 8), (20000, 100)] {
            let o = RenderOptions {
                size: Some([w, h]),
                ..RenderOptions::default()
            };
            assert!(render(&scene, &o).is_err());
        }
        assert_eq!("length".parse::<ColorBy>().ok(), Some(ColorBy::Length));
    }

    #[test]
    fn pictures_are_identical_for_any_thread_count_and_png_round_trips() {
        let (s, f) = scene_parts();
        let scene = Scene::new(Some(&s), &f);
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let a = one.install(|| render(&scene, &small(View::Iso)).unwrap());
        let b = render(&scene, &small(View::Iso)).unwrap();
        assert!(a == b, "thread count changed the picture");
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("render.png");
        write_png(&path, &a).unwrap();
        let back = image::open(&path).unwrap().to_rgba8();
        assert!(back == a, "PNG round trip changed the picture");
    }

    /// The top cap of a cylinder labelled `label`, seen from the top: pixels of the
    /// attachment's colour (`is_colour`) cover the projected cap and lie nowhere else (but on
    /// the outline along its rim), and the
    /// legend's key shows the colour beside its name.
    fn check_painted_cap(label: Label, is_colour: fn(&image::Rgba<u8>) -> bool) {
        let surface = capped_cylinder(5.0, 30.0, 48, 6);
        let labels = cap_labels(&surface, label, Label::Free);
        let empty = Fascicles::default();
        let scene = Scene {
            labels: Some(&labels),
            ..Scene::new(Some(&surface), &empty)
        };
        let options = RenderOptions {
            legend: false,
            ..small(View::Top)
        };
        let camera = layout(&scene, &options).unwrap().panels[0];
        let centre = camera.project(DVec3::new(0.0, 0.0, 30.0));
        // The cap is a 48-gon: its inscribed circle is within 0.3% of the radius.
        let rim = camera.project(DVec3::new(5.0 * (PI / 48.0).cos(), 0.0, 30.0));
        let radius = ((rim.x - centre.x).powi(2) + (rim.y - centre.y).powi(2)).sqrt();
        assert!(radius > 50.0, "{radius}");
        let img = render(&scene, &options).unwrap();
        let (mut inside, mut inside_painted) = (0, 0);
        for (x, y, p) in img.enumerate_pixels() {
            let d =
                ((x as f64 + 0.5 - centre.x).powi(2) + (y as f64 + 0.5 - centre.y).powi(2)).sqrt();
            if d < radius - 1.5 {
                inside += 1;
                inside_painted += usize::from(is_colour(p));
            } else if d > radius / (PI / 48.0).cos() + 0.5 * rim_width(options.line_width) + 1.0 {
                // Beyond the outline drawn on the cap's rim.
                assert!(
                    !is_colour(p),
                    "{label:?} colour at ({x}, {y}), {d} px from the centre"
                );
            }
        }
        assert_eq!(inside_painted, inside, "{label:?}: the cap is not covered");
        // With the legend, its key shows the colour.
        let with_key = render(&scene, &small(View::Top)).unwrap();
        let key = layout(&scene, &small(View::Top)).unwrap().legend;
        let in_key = with_key
            .enumerate_pixels()
            .filter(|(x, y, p)| *x as i64 >= key[0] && *y as i64 >= key[1] + key[3] && is_colour(p))
            .count();
        assert!(in_key > 20, "{label:?}: no key ({in_key} pixels)");
    }

    #[test]
    fn attachments_are_painted_over_their_faces_and_nowhere_else() {
        // Orange: red well above blue; blue: blue well above red. The free surface's veil is
        // pink (red above blue by less than 60 on white).
        check_painted_cap(Label::Origin, |p| p.0[0] as i32 - p.0[2] as i32 > 100);
        check_painted_cap(Label::Insertion, |p| p.0[2] as i32 - p.0[0] as i32 > 80);
    }

    #[test]
    fn a_long_muscle_gets_a_portrait_canvas_with_a_panel_per_view() {
        let (s, f) = scene_parts();
        let scene = Scene::new(Some(&s), &f);
        let two = layout(&scene, &RenderOptions::default()).unwrap();
        assert_eq!(two.height, layout::AUTO_HEIGHT);
        assert!(two.width < two.height, "{} x {}", two.width, two.height);
        assert_eq!(two.panels.len(), 2);
        assert_ne!(two.panels[0].direction, two.panels[1].direction);
        // The panels sit side by side, each muscle inside its own, the legend right of both.
        let b = scene_bounds(&scene);
        let [_, _, right0, _] = two.panels[0].projected_box(&b);
        let [left1, _, right1, _] = two.panels[1].projected_box(&b);
        assert!(right0 < left1 && (right1 as i64) < two.legend[0]);
        let img = render(&scene, &RenderOptions::default()).unwrap();
        assert_eq!(img.dimensions(), (two.width, two.height));
        // One view: about half as wide; a requested size is kept.
        let one = RenderOptions {
            views: vec![View::Front],
            ..RenderOptions::default()
        };
        let w1 = layout(&scene, &one).unwrap().width;
        assert!(
            w1 < two.width && w1 > two.width / 3,
            "{w1} vs {}",
            two.width
        );
        let sized = RenderOptions {
            size: Some([800, 300]),
            ..RenderOptions::default()
        };
        assert_eq!(render(&scene, &sized).unwrap().dimensions(), (800, 300));
        let none = RenderOptions {
            views: vec![],
            ..RenderOptions::default()
        };
        assert!(render(&scene, &none)
            .unwrap_err()
            .to_string()
            .contains("views"));
    }

    /// Mean brightness (r + g + b) of the non-background pixels in columns `x0..x1`.
    fn ink_brightness(img: &image::RgbaImage, x0: u32, x1: u32) -> f64 {
        let ink: Vec<f64> = img
            .enumerate_pixels()
            .filter(|(x, _, p)| (x0..x1).contains(x) && !is_background(p))
            .map(|(_, _, p)| p.0[..3].iter().map(|&c| c as f64).sum())
            .collect();
        assert!(!ink.is_empty());
        ink.iter().sum::<f64>() / ink.len() as f64
    }

    #[test]
    fn farther_lines_are_darker_by_the_depth_cue() {
        // Two vertical lines of the same value, one near (y = -5) and one far (y = 5) in the
        // front view (looking along +y), at x = -5 and x = 5.
        let lines = [-5.0, 5.0]
            .iter()
            .map(|&c: &f64| {
                let pts = (0..10).map(|i| DVec3::new(c, c, i as f64)).collect();
                let mut l = fascicle(pts, Termination::ReachedInsertion);
                l.potential = vec![0.5; 10];
                l
            })
            .collect();
        let f = Fascicles { lines };
        let scene = Scene::new(None, &f);
        let cued = RenderOptions {
            depth_cue: 0.5,
            legend: false,
            antialias: false,
            ..small(View::Front)
        };
        let img = render(&scene, &cued).unwrap();
        let (near, far) = (ink_brightness(&img, 0, 160), ink_brightness(&img, 160, 320));
        assert!((far / near - 0.5).abs() < 0.02, "near {near}, far {far}");
        let flat = render(
            &scene,
            &RenderOptions {
                depth_cue: 0.0,
                ..cued
            },
        )
        .unwrap();
        let (near, far) = (
            ink_brightness(&flat, 0, 160),
            ink_brightness(&flat, 160, 320),
        );
        assert_eq!(near, far);
    }

    #[test]
    fn lines_that_failed_end_in_a_warning_dot_named_in_the_key() {
        let (_, mut f) = scene_parts();
        let is_warning = |p: &image::Rgba<u8>| p.0[0] > 200 && p.0[1] < 40 && p.0[2] < 40;
        let count = |f: &Fascicles, legend: bool| {
            let scene = Scene::new(None, f);
            let o = RenderOptions {
                legend,
                ..small(View::Front)
            };
            render(&scene, &o)
                .unwrap()
                .pixels()
                .filter(|p| is_warning(p))
                .count()
        };
        assert_eq!(count(&f, true), 0);
        f.lines[3].termination = Termination::Stalled;
        let dot = count(&f, false);
        // A dot 5.6 px across (3.5 line widths): about 25 pixels, a dozen of them fully red.
        assert!((8..60).contains(&dot), "{dot}");
        assert!(count(&f, true) > dot, "the key shows the warning colour");
    }

    #[test]
    fn colour_by_head_and_termination_give_one_colour_per_category() {
        // Two cylinders side by side, origins on top; a line down each.
        let mut s = capped_cylinder(5.0, 30.0, 24, 4);
        let mut b = capped_cylinder(3.0, 30.0, 24, 4);
        for v in &mut b.vertices {
            v.x += 20.0;
        }
        s.append(&b);
        let labels = cap_labels(&s, Label::Origin, Label::Insertion);
        let line = |x: f64, t: Termination| {
            fascicle(
                (0..20)
                    .map(|i| DVec3::new(x, 0.0, 30.0 - 1.5 * i as f64))
                    .collect(),
                t,
            )
        };
        let f = Fascicles {
            lines: vec![
                line(0.0, Termination::ReachedInsertion),
                line(20.0, Termination::TooLong),
            ],
        };
        let scene = Scene {
            labels: Some(&labels),
            ..Scene::new(Some(&s), &f)
        };
        let options = |color_by| RenderOptions {
            color_by,
            surface_alpha: 0.0,
            antialias: false,
            line_width: 3.0,
            ..small(View::Front)
        };
        // Pixels of colour `c` in the middle third of the rows: the lines' own, away from the
        // caps' outlines (drawn in the same shades at the ends).
        let has = |img: &image::RgbaImage, c: [f32; 3]| {
            let rgb = c.map(|v| (v * 255.0).round() as u8);
            let rows = img.height() / 3..2 * img.height() / 3;
            img.enumerate_pixels()
                .filter(|(_, y, p)| rows.contains(y) && p.0[..3] == rgb)
                .count()
        };
        let by_head = render(&scene, &options(ColorBy::Head)).unwrap();
        assert!(has(&by_head, regions::ORIGIN_SHADES[0]) > 30);
        assert!(has(&by_head, regions::ORIGIN_SHADES[1]) > 30);
        let by_end = render(&scene, &options(ColorBy::Termination)).unwrap();
        assert!(has(&by_end, TERMINATION_COLORS[0]) > 30);
        assert!(has(&by_end, TERMINATION_COLORS[3]) > 30);
        assert_eq!(has(&by_end, TERMINATION_COLORS[2]), 0, "no line stalled");
        assert_eq!("head".parse::<ColorBy>().ok(), Some(ColorBy::Head));
    }

    #[test]
    fn caps_seen_edge_on_show_as_their_colours_along_the_ends_and_nowhere_else() {
        // The cylinder phantom's caps from the side: the origin on top, the insertion below.
        let surface = capped_cylinder(5.0, 30.0, 48, 6);
        let labels = cap_labels(&surface, Label::Origin, Label::Insertion);
        let empty = Fascicles::default();
        let scene = Scene {
            labels: Some(&labels),
            ..Scene::new(Some(&surface), &empty)
        };
        let options = RenderOptions {
            legend: false,
            ..small(View::Side)
        };
        let camera = layout(&scene, &options).unwrap().panels[0];
        let img = render(&scene, &options).unwrap();
        let reach = 0.5 * rim_width(options.line_width) + 1.0;
        let orange = |p: &image::Rgba<u8>| p.0[0] as i32 - p.0[2] as i32 > 100;
        let blue = |p: &image::Rgba<u8>| p.0[2] as i32 - p.0[0] as i32 > 80;
        for (z, is_colour) in [(30.0, orange as fn(&image::Rgba<u8>) -> bool), (0.0, blue)] {
            let left = camera.project(DVec3::new(0.0, -5.0, z));
            let right = camera.project(DVec3::new(0.0, 5.0, z));
            let (x0, x1) = (left.x.min(right.x), left.x.max(right.x));
            let mut covered = vec![false; img.width() as usize];
            for (x, y, _) in img.enumerate_pixels().filter(|(_, _, p)| is_colour(p)) {
                let (cx, cy) = (x as f64 + 0.5, y as f64 + 0.5);
                assert!(
                    (cy - left.y).abs() <= reach && cx >= x0 - reach && cx <= x1 + reach,
                    "cap colour at ({x}, {y}), the cap at y {} from x {x0} to {x1}",
                    left.y
                );
                covered[x as usize] = true;
            }
            let span = (x0.ceil() as usize + 1)..(x1.floor() as usize - 1);
            assert!(span.len() > 50, "{span:?}");
            assert!(
                span.clone().all(|x| covered[x]),
                "the cap at z {z} is not covered"
            );
        }
    }

    #[test]
    fn tendon_faces_are_tinted_and_named_in_the_key() {
        let s = capped_cylinder(5.0, 30.0, 24, 4);
        let labels = cap_labels(&s, Label::Origin, Label::Insertion);
        // The lower third of the side is tendon.
        let tendon: Vec<bool> = (0..s.len())
            .map(|t| s.corners(t).iter().map(|p| p.z).sum::<f64>() / 3.0 < 10.0)
            .collect();
        let f = Fascicles::default();
        let options = RenderOptions {
            antialias: false,
            ..small(View::Front)
        };
        // The key's swatch: pixels of the tendon's colour itself.
        let rgb = TENDON_COLOR.map(|v| (v * 255.0).round() as u8);
        let straw = |img: &image::RgbaImage| img.pixels().filter(|p| p.0[..3] == rgb).count();
        let draw = |tendon: Option<&[bool]>| {
            render(
                &Scene {
                    surface: Some(&s),
                    fascicles: &f,
                    line_values: None,
                    labels: Some(&labels),
                    tendon,
                    caption: None,
                },
                &options,
            )
            .unwrap()
        };
        let (with, without) = (draw(Some(&tendon)), draw(None));
        assert!(straw(&with) > 20 && straw(&without) == 0);
        // The tint: many pixels change.
        let changed: Vec<(u32, u32)> = with
            .enumerate_pixels()
            .filter(|(x, y, p)| without.get_pixel(*x, *y) != *p)
            .map(|(x, y, _)| (x, y))
            .collect();
        assert!(changed.len() > 300, "{}", changed.len());
        // Flags of the wrong count, or none set, change nothing.
        assert_eq!(draw(Some(&tendon[1..])), without);
        assert_eq!(draw(Some(&vec![false; s.len()])), without);
    }
}
