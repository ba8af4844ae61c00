//! Lines with depth: the fascicles, drawn opaque into colour and depth before the surface.
//!
//! A segment is a capsule of `width` pixels around the projected segment. Each pixel near it
//! takes the value interpolated at its closest point on the segment, mapped through the
//! colormap (so every fully covered pixel has a colormap entry's colour), and the interpolated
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

/// How lines are drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineStyle {
    /// Width in pixels.
    pub width: f64,
    pub antialias: bool,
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
        for x in x0..x1 {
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
            let value = s.value_a + t * (s.value_b - s.value_a);
            let c = VIRIDIS[scale.index(value)].map(|v| v as f32 / 255.0);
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

    #[test]
    fn a_horizontal_line_is_width_pixels_thick_with_colormap_colours() {
        let mut c = Canvas::new(100, 40, [1.0; 3]);
        let s = ScreenSegment {
            a: [10.0, 20.5, 0.0],
            b: [90.0, 20.5, 0.0],
            value_a: 0.0,
            value_b: 1.0,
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
        };
        let far = ScreenSegment {
            a: [10.0, 0.0, 5.0],
            b: [10.0, 20.0, 5.0],
            value_a: 1.0,
            value_b: 1.0,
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
