//! Lines with depth: the fascicles, drawn opaque into colour and depth before the surface.
//!
//! A segment is a capsule of `width` pixels around the projected segment. Each pixel near it
//! takes the value interpolated at its closest point on the segment, mapped through the
//! colormap (or the segment's flat colour), darkened by the interpolated depth cue (so with
//! no cue every fully covered pixel has a colormap entry's colour), and the interpolated
//! depth; it is drawn when nearer than what the pixel holds. Anti-aliasing blends by the
//! coverage `clamp(width/2 + 1/2 − distance, 0, 1)` and writes depth only where the line
//! covers at least half the pixel.

use super::canvas::Band;
use super::colormap::{ColorScale, VIRIDIS};

/// A projected segment: pixel x, y, depth and the value at both ends.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScreenSegment {
    pub a: [f64; 3],
    pub b: [f64; 3],
    pub value_a: f64,
    pub value_b: f64,
    /// A flat colour (a category's) instead of the colormap's colour of the value.
    pub color: Option<[f32; 3]>,
    /// Brightness at both ends (depth cueing: 1 at the nearest point of the scene).
    pub shade: [f32; 2],
}

impl ScreenSegment {
    /// Pixel-space bounding box grown by `pad`.
    pub fn bounds(&self, pad: f64) -> [f64; 4] {
        [
            self.a[0].min(self.b[0]) - pad,
            self.a[1].min(self.b[1]) - pad,
            self.a[0].max(self.b[0]) + pad,
            self.a[1].max(self.b[1]) + pad,
        ]
    }
}

/// The tolerances of [`simplify`]: how far a dropped point may lie from the segment that
/// replaces it, in pixels, depth units and value units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerance {
    pub pixels: f64,
    pub depth: f64,
    pub value: f64,
}

/// The longest run of points one segment may replace (bounds the work of [`simplify`]).
const MAX_RUN: usize = 64;

/// Indices of the projected points `p` (pixel x, y, depth) with values `v` to keep: the
/// first, the last, and every point needed so that each dropped point lies within `tol` of
/// the segment between the kept points around it (at the same fraction of that segment's
/// pixel length for depth and value). A traced fascicle has points a pixel or two apart on the
/// picture; drawing each as its own capsule visited every pixel of its joints several times.
/// Greedy, O(n · [`MAX_RUN`]).
pub fn simplify(p: &[[f64; 3]], v: &[f64], tol: Tolerance) -> Vec<usize> {
    let n = p.len();
    if n <= 2 {
        return (0..n).collect();
    }
    let mut keep = vec![0];
    let mut anchor = 0;
    let mut end = 1;
    while end < n - 1 {
        let next = end + 1;
        if next - anchor <= MAX_RUN && (anchor + 1..next).all(|k| near(p, v, anchor, next, k, tol))
        {
            end = next;
        } else {
            keep.push(end);
            anchor = end;
            end = anchor + 1;
        }
    }
    keep.push(n - 1);
    keep
}

/// True when point `k` lies within `tol` of the segment from point `a` to point `b`.
fn near(p: &[[f64; 3]], v: &[f64], a: usize, b: usize, k: usize, tol: Tolerance) -> bool {
    let (pa, pb, pk) = (p[a], p[b], p[k]);
    let (dx, dy) = (pb[0] - pa[0], pb[1] - pa[1]);
    let len2 = dx * dx + dy * dy;
    let t = if len2 > 0.0 {
        (((pk[0] - pa[0]) * dx + (pk[1] - pa[1]) * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let (cx, cy) = (pa[0] + t * dx, pa[1] + t * dy);
    let off = ((pk[0] - cx).powi(2) + (pk[1] - cy).powi(2)).sqrt();
    let depth = pa[2] + t * (pb[2] - pa[2]);
    let value = v[a] + t * (v[b] - v[a]);
    off <= tol.pixels
        && (pk[2] - depth).abs() <= tol.depth
        && ((v[k] - value).abs() <= tol.value || (v[k].is_nan() && value.is_nan()))
}

/// How lines are drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineStyle {
    /// Width in pixels.
    pub width: f64,
    pub antialias: bool,
}

/// The pixel-x interval (pixel centres at `x + 0.5`) that can lie within `pad` of the
/// segment on the row at height `py`: the x of the segment's points within `pad` vertically,
/// grown by `pad`. A superset of the capsule's row, so a long diagonal segment visits only its
/// own pixels rather than its whole bounding box.
fn row_span(s: &ScreenSegment, py: f64, pad: f64) -> (f64, f64) {
    let (ya, yb) = (s.a[1], s.b[1]);
    let dy = yb - ya;
    let (t0, t1) = if dy.abs() > 1e-12 {
        let u = (py - pad - ya) / dy;
        let v = (py + pad - ya) / dy;
        (u.min(v).clamp(0.0, 1.0), u.max(v).clamp(0.0, 1.0))
    } else {
        (0.0, 1.0)
    };
    let x_at = |t: f64| s.a[0] + t * (s.b[0] - s.a[0]);
    let (xa, xb) = (x_at(t0), x_at(t1));
    (xa.min(xb) - pad - 0.5, xa.max(xb) + pad - 0.5)
}

/// Draws `s` into the band.
pub fn draw_segment(band: &mut Band, s: &ScreenSegment, style: LineStyle, scale: &ColorScale) {
    let half = 0.5 * style.width.max(0.0);
    let pad = half + 1.0;
    let [xmin, ymin, xmax, ymax] = s.bounds(pad);
    let Some([x0, y0, x1, y1]) = band.clip(xmin, ymin, xmax, ymax) else {
        return;
    };
    let (dx, dy) = (s.b[0] - s.a[0], s.b[1] - s.a[1]);
    let len2 = dx * dx + dy * dy;
    for y in y0..y1 {
        let py = y as f64 + 0.5;
        let (xa, xb) = row_span(s, py, pad);
        let xa = (xa.floor().max(x0 as f64) as usize).max(x0);
        let xb = ((xb.ceil() + 1.0).clamp(x0 as f64, x1 as f64) as usize).min(x1);
        for x in xa..xb {
            let px = x as f64 + 0.5;
            let t = if len2 > 0.0 {
                (((px - s.a[0]) * dx + (py - s.a[1]) * dy) / len2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let (cx, cy) = (s.a[0] + t * dx, s.a[1] + t * dy);
            let dist = ((px - cx).powi(2) + (py - cy).powi(2)).sqrt();
            let coverage = if style.antialias {
                (half + 0.5 - dist).clamp(0.0, 1.0)
            } else if dist <= half {
                1.0
            } else {
                0.0
            };
            if coverage <= 0.0 {
                continue;
            }
            let depth = (s.a[2] + t * (s.b[2] - s.a[2])) as f32;
            let i = band.at(x, y);
            if depth >= band.depth[i] {
                continue;
            }
            let c = match s.color {
                Some(c) => c,
                None => {
                    let value = s.value_a + t * (s.value_b - s.value_a);
                    VIRIDIS[scale.index(value)].map(|v| v as f32 / 255.0)
                }
            };
            let shade = s.shade[0] + t as f32 * (s.shade[1] - s.shade[0]);
            let c = c.map(|v| v * shade);
            let dst = &mut band.color[i];
            if coverage >= 1.0 {
                *dst = c;
            } else {
                let f = coverage as f32;
                for (d, c) in dst.iter_mut().zip(c) {
                    *d += f * (c - *d);
                }
            }
            if coverage >= 0.5 {
                band.depth[i] = depth;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::canvas::Canvas;
    use super::super::colormap::distance_to_colormap;
    use super::*;

    const TOL: Tolerance = Tolerance {
        pixels: 0.2,
        depth: 0.1,
        value: 1e-3,
    };

    #[test]
    fn a_straight_run_becomes_one_segment_and_a_corner_stays() {
        let straight: Vec<[f64; 3]> = (0..10)
            .map(|i| [i as f64, 2.0 * i as f64, 0.5 * i as f64])
            .collect();
        let v: Vec<f64> = (0..10).map(|i| 0.1 * i as f64).collect();
        assert_eq!(simplify(&straight, &v, TOL), vec![0, 9]);
        let mut corner = straight.clone();
        for (i, q) in corner.iter_mut().enumerate().skip(5) {
            q[0] = 5.0 + (i - 5) as f64 * 3.0;
            q[1] = 10.0;
        }
        let keep = simplify(&corner, &v, TOL);
        assert!(keep.contains(&5) && keep.len() == 3, "{keep:?}");
        // A value that jumps, or a depth that bends, keeps its point.
        let mut jump = v.clone();
        jump[4] = 0.9;
        assert!(simplify(&straight, &jump, TOL).contains(&4));
        let mut bent = straight.clone();
        bent[6][2] += 1.0;
        assert!(simplify(&bent, &v, TOL).contains(&6));
        assert_eq!(simplify(&straight[..2], &v[..2], TOL), vec![0, 1]);
    }

    #[test]
    fn every_dropped_point_is_near_its_segment() {
        let p: Vec<[f64; 3]> = (0..300)
            .map(|i| {
                let t = i as f64 * 0.05;
                [40.0 * t.cos() + 3.0 * t, 40.0 * t.sin(), t]
            })
            .collect();
        let v: Vec<f64> = (0..300).map(|i| i as f64 / 299.0).collect();
        let keep = simplify(&p, &v, TOL);
        assert!(keep.len() < 150, "{}", keep.len());
        for w in keep.windows(2) {
            assert!(w[1] - w[0] <= MAX_RUN);
            for k in w[0] + 1..w[1] {
                assert!(near(&p, &v, w[0], w[1], k, TOL));
            }
        }
    }

    #[test]
    fn a_horizontal_line_is_width_pixels_thick_with_colormap_colours() {
        let mut c = Canvas::new(100, 40, [1.0; 3]);
        let s = ScreenSegment {
            a: [10.0, 20.5, 0.0],
            b: [90.0, 20.5, 0.0],
            value_a: 0.0,
            value_b: 1.0,
            color: None,
            shade: [1.0; 2],
        };
        let style = LineStyle {
            width: 3.0,
            antialias: false,
        };
        c.for_each_band(|band| draw_segment(band, &s, style, &ColorScale::new(0.0, 1.0)));
        let img = c.to_rgba();
        let col: Vec<_> = (0..40).map(|y| img.get_pixel(50, y).0).collect();
        let drawn = col.iter().filter(|p| p[0] != 255 || p[1] != 255).count();
        assert_eq!(drawn, 3);
        for p in img.pixels().filter(|p| p.0 != [255, 255, 255, 255]) {
            assert_eq!(distance_to_colormap([p[0], p[1], p[2]]), 0);
        }
        // Left end is the low end of the map, right end the high end.
        assert_eq!(
            img.get_pixel(11, 20).0[..3],
            VIRIDIS[ColorScale::new(0.0, 1.0).index(1.5 / 80.0)][..]
        );
        assert!(img.get_pixel(88, 20).0[1] > 200);
    }

    #[test]
    fn nearer_lines_win_whatever_the_order() {
        let near = ScreenSegment {
            a: [0.0, 10.0, 1.0],
            b: [20.0, 10.0, 1.0],
            value_a: 0.0,
            value_b: 0.0,
            color: None,
            shade: [1.0; 2],
        };
        let far = ScreenSegment {
            a: [10.0, 0.0, 5.0],
            b: [10.0, 20.0, 5.0],
            value_a: 1.0,
            value_b: 1.0,
            color: None,
            shade: [1.0; 2],
        };
        let style = LineStyle {
            width: 2.0,
            antialias: true,
        };
        let scale = ColorScale::new(0.0, 1.0);
        let mut one = Canvas::new(20, 20, [1.0; 3]);
        one.for_each_band(|b| {
            draw_segment(b, &near, style, &scale);
            draw_segment(b, &far, style, &scale);
        });
        let mut two = Canvas::new(20, 20, [1.0; 3]);
        two.for_each_band(|b| {
            draw_segment(b, &far, style, &scale);
            draw_segment(b, &near, style, &scale);
        });
        let i = 10 * 20 + 10;
        assert_eq!(one.color[i], two.color[i]);
        assert_eq!(one.to_rgba().get_pixel(10, 10).0[..3], VIRIDIS[0][..]);
    }
}
