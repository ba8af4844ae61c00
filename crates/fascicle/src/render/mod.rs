//! Headless pictures of a surface and its fascicles (`render.png`), with no GPU and no
//! display: an own z-buffer rasteriser.
//!
//! The paper's figures show the muscle surface with the streamlines coloured by the potential.
//! [`render`] draws the fascicles first, opaque, into colour and depth ([`lines`]), then blends
//! the shaded surface triangles (Lambert plus ambient, two-sided) back to front over them
//! ([`raster`]), so the surface is a veil through which the fibers show. Colours come from the
//! viridis colormap ([`colormap`]); a legend gives the quantity and its range ([`text`]). The
//! picture is split into row bands drawn in parallel, each band taking every primitive in the
//! same order: the same input gives the same pixels for any thread count.
//!
//! Cost: O(P + F) for P primitives and F covered pixel fragments, plus the O(T log T) depth
//! sort of the T surface triangles.

pub mod camera;
pub mod canvas;
pub mod colormap;
pub mod lines;
pub mod raster;
pub mod text;

use std::path::Path;

use glam::DVec3;
use rayon::prelude::*;
use serde::Serialize;

pub use camera::{Camera, View};
use canvas::{Canvas, BAND_ROWS};
use colormap::ColorScale;
use lines::{draw_segment, simplify, LineStyle, ScreenSegment, Tolerance};
use raster::{blend_triangle, ScreenTriangle};

use crate::error::{Error, Result};
use crate::geom::farthest_point::farthest_point_selection;
use crate::geom::{triangle, Aabb};
use crate::io::write_bytes_atomic;
use crate::options::OptionName;
use crate::surface::{Label, TriMesh};
use crate::trace::Fascicles;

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
}

crate::named_choices!(ColorBy, "colouring", [
    Potential => "potential": "The potential along each line (1 at the origin, 0 at the insertion)",
    Length => "length": "Each line's length",
    Pennation => "pennation": "Each line's pennation: the angle of its chord to the line of action",
]);

impl ColorBy {
    /// The legend's name of the quantity.
    pub fn label(self) -> &'static str {
        match self {
            ColorBy::Potential => "potential",
            ColorBy::Length => "length",
            ColorBy::Pennation => "pennation (deg)",
        }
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
    /// Per surface triangle, its label: the origin and the insertion are painted in
    /// [`ORIGIN_COLOR`] and [`INSERTION_COLOR`] and named in a key under the legend (ignored
    /// when it does not have one label per triangle).
    pub labels: Option<&'a [Label]>,
}

/// The colour of the origin's faces (orange).
pub const ORIGIN_COLOR: [f32; 3] = [0.95, 0.45, 0.05];
/// The colour of the insertion's faces (blue).
pub const INSERTION_COLOR: [f32; 3] = [0.15, 0.40, 0.90];
/// The opacity of attachment faces: they show through the fascicles' ends but stand out from
/// the veil of the free surface.
pub const ATTACHMENT_ALPHA: f32 = 0.75;

/// The labels of `scene`'s surface when there is one per triangle.
fn surface_labels<'a>(scene: &Scene<'a>) -> Option<&'a [Label]> {
    match (scene.surface, scene.labels) {
        (Some(s), Some(l)) if l.len() == s.len() => Some(l),
        _ => None,
    }
}

/// How to draw it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RenderOptions {
    pub view: View,
    /// Picture size in pixels.
    pub width: u32,
    pub height: u32,
    pub color_by: ColorBy,
    pub background: Background,
    /// A title line at the top, if any.
    pub title: Option<String>,
    /// Opacity of the surface veil, 0..1.
    pub surface_alpha: f32,
    /// Line width in pixels.
    pub line_width: f64,
    pub antialias: bool,
    pub legend: bool,
    /// Draw at most this many fascicles, well spread over their seeds (farthest-point
    /// selection, as the tubes choose theirs); `None` draws every one. A thousand lines read
    /// as one flat band and cost most of the picture's time.
    pub max_lines: Option<usize>,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            view: View::Front,
            width: 1600,
            height: 1200,
            color_by: ColorBy::Potential,
            background: Background::White,
            title: None,
            surface_alpha: 0.3,
            line_width: 1.6,
            antialias: true,
            legend: true,
            max_lines: Some(DEFAULT_MAX_LINES),
        }
    }
}

/// The number of fascicles a picture draws by default.
pub const DEFAULT_MAX_LINES: usize = 300;

/// The indices of the fascicles `options` draws, in order: all of them, or at most
/// `max_lines` well spread over their seeds (lines without a finite first point are never
/// picked while others remain).
pub fn drawn_lines(fascicles: &Fascicles, options: &RenderOptions) -> Vec<usize> {
    let n = fascicles.lines.len();
    match options.max_lines {
        Some(k) if k < n => {
            let candidates: Vec<usize> = (0..n)
                .filter(|&i| {
                    fascicles.lines[i]
                        .points
                        .first()
                        .is_some_and(|p| p.is_finite())
                })
                .collect();
            let seeds: Vec<DVec3> = candidates
                .iter()
                .map(|&i| fascicles.lines[i].points[0])
                .collect();
            let mut picked: Vec<usize> = farthest_point_selection(&seeds, k)
                .into_iter()
                .map(|j| candidates[j])
                .collect();
            picked.sort_unstable();
            picked
        }
        _ => (0..n).collect(),
    }
}

/// Largest picture side accepted.
pub const MAX_SIDE: u32 = 16384;

impl RenderOptions {
    /// Checks the option values: a width and a height of 16 to [`MAX_SIDE`] pixels.
    pub fn validate(&self) -> Result<()> {
        for (option, v) in [
            (OptionName::Width, self.width),
            (OptionName::Height, self.height),
        ] {
            if !(16..=MAX_SIDE).contains(&v) {
                let problem = format!("must be between 16 and {MAX_SIDE} pixels, not {v}");
                return Err(Error::option(option, problem));
            }
        }
        Ok(())
    }
}

/// The layout of a picture: where the scene, the legend and the title go.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Layout {
    pub camera: Camera,
    /// The legend rectangle `[x, y, w, h]` (zero width without a legend).
    pub legend: [i64; 4],
    /// Height of the title band at the top.
    pub title_height: u32,
    pub text_scale: u32,
    pub scale: ColorScale,
}

/// Draws `scene` headlessly. Errors: a picture size outside 16..=16384, `Pennation` without
/// line values, or line values of the wrong count.
pub fn render(scene: &Scene, options: &RenderOptions) -> Result<image::RgbaImage> {
    let values = line_point_values(scene, options.color_by)?;
    let layout = layout(scene, options, &values)?;
    let (bg, fg) = options.background.colors();
    let (w, h) = (options.width as usize, options.height as usize);
    let mut canvas = Canvas::new(w, h, bg);
    let drawn = drawn_lines(scene.fascicles, options);
    let segments = project_segments(scene, &drawn, &values, &layout.camera);
    let labels = surface_labels(scene);
    let triangles = match scene.surface {
        Some(s) => shade_surface(s, labels, &layout.camera, options),
        None => Vec::new(),
    };
    let bands = h.div_ceil(BAND_ROWS);
    let pad = 0.5 * options.line_width + 1.0;
    let seg_bins = bin_by_band(segments.iter().map(|s| s.bounds(pad)), bands);
    let tri_bins = bin_by_band(triangles.iter().map(|t| t.bounds()), bands);
    let style = LineStyle {
        width: options.line_width,
        antialias: options.antialias,
    };
    canvas.for_each_band(|band| {
        let b = band.y0 / BAND_ROWS;
        for &i in &seg_bins[b] {
            draw_segment(band, &segments[i as usize], style, &layout.scale);
        }
        for &i in &tri_bins[b] {
            blend_triangle(band, &triangles[i as usize]);
        }
    });
    let mut img = canvas.to_rgba();
    if options.legend {
        text::draw_legend(
            &mut img,
            layout.legend,
            options.color_by.label(),
            &layout.scale,
            layout.text_scale,
            fg,
        );
    }
    if let (true, Some(labels)) = (options.legend, labels) {
        draw_attachment_key(&mut img, &layout, labels, fg);
    }
    if let Some(t) = &options.title {
        let s = layout.text_scale as i64;
        text::draw_text(&mut img, 3 * s, 3 * s, t, layout.text_scale, fg);
    }
    Ok(img)
}

/// The width of the attachment key: a margin, a swatch, a gap and the longer name.
fn attachment_key_width(text_scale: u32) -> u32 {
    (3 + text::GLYPH_HEIGHT + 3 + 3) * text_scale.max(1) + text::text_width("INSERTION", text_scale)
}

/// Under the legend, a swatch and the name of each attachment the surface has.
fn draw_attachment_key(img: &mut image::RgbaImage, layout: &Layout, labels: &[Label], fg: [u8; 3]) {
    let s = layout.text_scale.max(1) as i64;
    let [x, y, _, h] = layout.legend;
    let line = (text::GLYPH_HEIGHT as i64 + 4) * s;
    let mut row = y + h + 2 * s;
    for (label, color, name) in [
        (Label::Origin, ORIGIN_COLOR, "ORIGIN"),
        (Label::Insertion, INSERTION_COLOR, "INSERTION"),
    ] {
        if !labels.contains(&label) {
            continue;
        }
        let rgb = color.map(|c| (c * 255.0).round() as u8);
        text::fill_rect(
            img,
            x + 3 * s,
            row,
            text::GLYPH_HEIGHT as i64 * s,
            text::GLYPH_HEIGHT as i64 * s,
            rgb,
        );
        let name_x = x + 3 * s + (text::GLYPH_HEIGHT as i64 + 3) * s;
        text::draw_text(img, name_x, row, name, layout.text_scale, fg);
        row += line;
    }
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

/// The picture layout for `scene` (camera, legend, title), as [`render`] uses it.
pub fn layout(scene: &Scene, options: &RenderOptions, values: &[Vec<f64>]) -> Result<Layout> {
    options.validate()?;
    let scale = ColorScale::spanning(values.iter().flatten().copied());
    let text_scale = ((options.height as f64 / 400.0).round() as u32).max(1);
    let title_height = if options.title.is_some() {
        (text::GLYPH_HEIGHT + 6) * text_scale
    } else {
        0
    };
    let legend_w = if options.legend {
        let key_w = if surface_labels(scene).is_some() {
            attachment_key_width(text_scale)
        } else {
            0
        };
        text::legend_width(options.color_by.label(), &scale, text_scale)
            .max(key_w)
            .min(options.width / 2)
    } else {
        0
    };
    let (w, h) = (options.width as f64, options.height as f64);
    let viewport = [
        0.0,
        title_height as f64,
        w - legend_w as f64,
        (h - title_height as f64).max(1.0),
    ];
    let camera = Camera::fit(options.view, &scene_bounds(scene), viewport, 0.04);
    let legend_h = (options.height as i64 * 3 / 4).max(1);
    let legend = [
        options.width as i64 - legend_w as i64,
        (options.height as i64 - legend_h) / 2,
        legend_w as i64,
        legend_h,
    ];
    Ok(Layout {
        camera,
        legend,
        title_height,
        text_scale,
        scale,
    })
}

/// The box of everything drawn (finite points only).
pub fn scene_bounds(scene: &Scene) -> Aabb {
    let mut b = Aabb::empty();
    if let Some(s) = scene.surface {
        b = b.union(Aabb::from_points(
            s.vertices.iter().filter(|p| p.is_finite()),
        ));
    }
    for l in &scene.fascicles.lines {
        b = b.union(Aabb::from_points(l.points.iter().filter(|p| p.is_finite())));
    }
    b
}

/// Per line, the value at each point for `color_by`.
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
        ColorBy::Potential => lines
            .iter()
            .map(|l| {
                (0..l.points.len())
                    .map(|i| l.potential.get(i).copied().unwrap_or(f64::NAN))
                    .collect()
            })
            .collect(),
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

/// The fascicles as screen segments, each polyline simplified to within a fifth of a pixel
/// (and as little in depth and colour) of its drawn shape.
fn project_segments(
    scene: &Scene,
    drawn: &[usize],
    values: &[Vec<f64>],
    camera: &Camera,
) -> Vec<ScreenSegment> {
    let (lo, hi) = drawn
        .iter()
        .flat_map(|&i| &values[i])
        .filter(|x| x.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    let tolerance = Tolerance {
        pixels: 0.2,
        depth: 0.2 / camera.scale.max(f64::MIN_POSITIVE),
        value: if hi > lo { 1e-3 * (hi - lo) } else { 0.0 },
    };
    let mut out = Vec::new();
    for &i in drawn {
        let (l, v) = (&scene.fascicles.lines[i], &values[i]);
        let p: Vec<[f64; 3]> = l
            .points
            .iter()
            .map(|&q| {
                let s = camera.project(q);
                [s.x, s.y, s.depth]
            })
            .collect();
        let keep = simplify(&p, v, tolerance);
        for w in keep.windows(2) {
            let (i, j) = (w[0], w[1]);
            if p[i].iter().chain(&p[j]).all(|c| c.is_finite()) {
                out.push(ScreenSegment {
                    a: p[i],
                    b: p[j],
                    value_a: v[i],
                    value_b: v[j],
                });
            }
        }
    }
    out
}

/// Shaded, projected surface triangles sorted back to front (farthest first; ties in input
/// order).
fn shade_surface(
    s: &TriMesh,
    labels: Option<&[Label]>,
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
            let (color, alpha) = match labels.map(|l| l[t]) {
                Some(Label::Origin) => (ORIGIN_COLOR, ATTACHMENT_ALPHA),
                Some(Label::Insertion) => (INSERTION_COLOR, ATTACHMENT_ALPHA),
                _ => (base, options.surface_alpha),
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
    use crate::test_support::{capped_cylinder, fascicle};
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
            view,
            width: 320,
            height: 240,
            ..RenderOptions::default()
        }
    }

    fn is_background(p: &image::Rgba<u8>) -> bool {
        p.0 == [255, 255, 255, 255]
    }

    #[test]
    fn max_lines_draws_that_many_well_spread_lines() {
        let (_, f) = scene_parts();
        let scene = Scene {
            surface: None,
            fascicles: &f,
            line_values: None,
            labels: None,
        };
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
        let scene = Scene {
            surface: Some(&s),
            fascicles: &f,
            line_values: None,
            labels: None,
        };
        let opts = small(View::Front);
        let img = render(&scene, &opts).unwrap();
        let values = line_point_values(&scene, opts.color_by).unwrap();
        let lay = layout(&scene, &opts, &values).unwrap();
        let [x0, y0, x1, y1] = lay.camera.projected_box(&scene_bounds(&scene));
        let legend_x = lay.legend[0] as u32;
        let (mut inside, mut inside_fg, mut outside_fg) = (0, 0, 0);
        for (x, y, p) in img.enumerate_pixels() {
            if x >= legend_x {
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
        let scene = Scene {
            surface: None,
            fascicles: &f,
            line_values: None,
            labels: None,
        };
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
        let framed_scene = Scene {
            surface: None,
            fascicles: &framed,
            line_values: None,
            labels: None,
        };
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
        let scene = Scene {
            surface: Some(&s),
            fascicles: &f,
            line_values: None,
            labels: None,
        };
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
        let values = line_point_values(&scene, ColorBy::Potential).unwrap();
        let lay = layout(&scene, &small(View::Top), &values).unwrap();
        let [x0, y0, x1, y1] = lay.camera.projected_box(&scene_bounds(&scene));
        let legend_ink = top
            .enumerate_pixels()
            .filter(|(x, _, p)| *x >= lay.legend[0] as u32 && !is_background(p))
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
        let mut scene = Scene {
            surface: Some(&s),
            fascicles: &f,
            line_values: None,
            labels: None,
        };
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
                width: w,
                height: h,
                ..RenderOptions::default()
            };
            assert!(render(&scene, &o).is_err());
        }
        assert_eq!("length".parse::<ColorBy>().ok(), Some(ColorBy::Length));
    }

    #[test]
    fn pictures_are_identical_for_any_thread_count_and_png_round_trips() {
        let (s, f) = scene_parts();
        let scene = Scene {
            surface: Some(&s),
            fascicles: &f,
            line_values: None,
            labels: None,
        };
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
    /// attachment's colour (`is_colour`) cover the projected cap and lie nowhere else, and the
    /// legend's key shows the colour beside its name.
    fn check_painted_cap(label: Label, is_colour: fn(&image::Rgba<u8>) -> bool) {
        let surface = capped_cylinder(5.0, 30.0, 48, 6);
        let labels: Vec<Label> = surface
            .face_groups
            .iter()
            .map(|&g| {
                if surface.groups[g as usize] == "top" {
                    label
                } else {
                    Label::Free
                }
            })
            .collect();
        let empty = Fascicles::default();
        let scene = Scene {
            surface: Some(&surface),
            fascicles: &empty,
            line_values: None,
            labels: Some(&labels),
        };
        let options = RenderOptions {
            legend: false,
            ..small(View::Top)
        };
        let values = line_point_values(&scene, options.color_by).unwrap();
        let camera = layout(&scene, &options, &values).unwrap().camera;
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
            } else if d > radius + 1.5 {
                assert!(
                    !is_colour(p),
                    "{label:?} colour at ({x}, {y}), {d} px from the centre"
                );
            }
        }
        assert_eq!(inside_painted, inside, "{label:?}: the cap is not covered");
        // With the legend, its key shows the colour.
        let with_key = render(&scene, &small(View::Top)).unwrap();
        let key = layout(&scene, &small(View::Top), &values).unwrap().legend;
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
}
