//! Triangle rasterisation with depth: the semi-transparent, shaded muscle surface.
//!
//! Pixel centres at half-integers; a pixel is covered when its centre lies inside the triangle
//! or on an edge under the top-left rule, so triangles sharing an edge never blend a pixel
//! twice (no seams in a transparent surface). Depth is interpolated linearly in screen space,
//! exact for the orthographic camera. Surface fragments behind an opaque fascicle are hidden;
//! the others are blended in the order given (back to front).

use super::canvas::Band;

/// A projected triangle with a flat colour.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScreenTriangle {
    /// Corners: pixel x, pixel y, depth.
    pub corners: [[f64; 3]; 3],
    pub color: [f32; 3],
    /// Opacity in [0, 1].
    pub alpha: f32,
}

impl ScreenTriangle {
    /// Pixel-space bounding box `[xmin, ymin, xmax, ymax]`.
    pub fn bounds(&self) -> [f64; 4] {
        let c = &self.corners;
        [
            c[0][0].min(c[1][0]).min(c[2][0]),
            c[0][1].min(c[1][1]).min(c[2][1]),
            c[0][0].max(c[1][0]).max(c[2][0]),
            c[0][1].max(c[1][1]).max(c[2][1]),
        ]
    }

    /// Mean depth, the back-to-front sort key.
    pub fn mean_depth(&self) -> f64 {
        (self.corners[0][2] + self.corners[1][2] + self.corners[2][2]) / 3.0
    }
}

/// True for an edge that owns its boundary pixels: the top edge (horizontal, the triangle
/// below it) or a left edge, for a triangle with positive (clockwise on screen, y down) area.
#[inline]
fn top_left(a: [f64; 3], b: [f64; 3]) -> bool {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    (dy == 0.0 && dx > 0.0) || dy < 0.0
}

/// Blends `t` into the band where it is nearer than the opaque depth.
pub fn blend_triangle(band: &mut Band, t: &ScreenTriangle) {
    let [mut a, mut b, c] = t.corners;
    let mut area = edge(a, b, c);
    if area == 0.0 || !area.is_finite() {
        return;
    }
    if area < 0.0 {
        std::mem::swap(&mut a, &mut b);
        area = -area;
    }
    let [xmin, ymin, xmax, ymax] = t.bounds();
    let Some([x0, y0, x1, y1]) = band.clip(xmin, ymin, xmax, ymax) else {
        return;
    };
    let owns = [top_left(b, c), top_left(c, a), top_left(a, b)];
    let alpha = t.alpha.clamp(0.0, 1.0);
    for y in y0..y1 {
        let py = y as f64 + 0.5;
        for x in x0..x1 {
            let p = [x as f64 + 0.5, py, 0.0];
            let w = [edge(b, c, p), edge(c, a, p), edge(a, b, p)];
            let inside = (0..3).all(|k| w[k] > 0.0 || (w[k] == 0.0 && owns[k]));
            if !inside {
                continue;
            }
            let depth = ((w[0] * a[2] + w[1] * b[2] + w[2] * c[2]) / area) as f32;
            let i = band.at(x, y);
            if depth < band.depth[i] {
                for (d, c) in band.color[i].iter_mut().zip(t.color) {
                    *d += alpha * (c - *d);
                }
            }
        }
    }
}

/// Twice the signed area of `(a, b, p)` in pixel space (positive clockwise on screen),
/// exactly antisymmetric in `a` and `b`: it is evaluated from the lexicographically smaller
/// endpoint, so the two triangles that share an edge see one value with opposite signs, and a
/// pixel on that edge is covered once (the top-left rule decides exact zeros), never by
/// neither through rounding.
#[inline]
fn edge(a: [f64; 3], b: [f64; 3], p: [f64; 3]) -> f64 {
    let raw =
        |a: [f64; 3], b: [f64; 3]| (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]);
    if (a[0], a[1]) <= (b[0], b[1]) {
        raw(a, b)
    } else {
        -raw(b, a)
    }
}

#[cfg(test)]
mod tests {
    use super::super::canvas::Canvas;
    use super::*;

    fn draw(c: &mut Canvas, tris: &[ScreenTriangle]) {
        c.for_each_band(|band| {
            for t in tris {
                blend_triangle(band, t);
            }
        });
    }

    #[test]
    fn a_square_of_two_triangles_covers_each_pixel_once() {
        let mut c = Canvas::new(64, 48, [0.0; 3]);
        let q = |p: [[f64; 3]; 3]| ScreenTriangle {
            corners: p,
            color: [1.0; 3],
            alpha: 0.5,
        };
        // Corners on pixel centres and a diagonal through 10 of them: the top-left rule decides.
        let (a, b, cc, d) = (
            [10.5, 10.5, 0.0],
            [40.5, 10.5, 0.0],
            [40.5, 40.5, 0.0],
            [10.5, 40.5, 0.0],
        );
        draw(&mut c, &[q([a, b, cc]), q([a, d, cc])]);
        let covered = c.color.iter().filter(|p| p[0] > 0.0).count();
        assert_eq!(covered, 30 * 30);
        assert!(
            c.color.iter().all(|p| p[0] == 0.0 || p[0] == 0.5),
            "no pixel blended twice"
        );
    }

    #[test]
    fn a_fan_of_triangles_leaves_no_crack_along_its_shared_edges() {
        // 48 triangles around an off-grid centre: edges at every angle, some through pixel
        // centres; every pixel well inside the polygon is blended exactly once.
        let mut c = Canvas::new(200, 200, [0.0; 3]);
        let centre = [100.0, 100.0, 0.0];
        let corner = |k: usize| {
            let a = std::f64::consts::TAU * k as f64 / 48.0;
            [100.0 + 80.0 * a.cos(), 100.0 + 80.0 * a.sin(), 0.0]
        };
        let fan: Vec<ScreenTriangle> = (0..48)
            .map(|k| ScreenTriangle {
                corners: [centre, corner(k), corner(k + 1)],
                color: [1.0; 3],
                alpha: 0.5,
            })
            .collect();
        draw(&mut c, &fan);
        for y in 0..200 {
            for x in 0..200 {
                let d =
                    ((x as f64 + 0.5 - 100.0).powi(2) + (y as f64 + 0.5 - 100.0).powi(2)).sqrt();
                let v = c.color[y * 200 + x][0];
                if d < 78.0 {
                    assert_eq!(v, 0.5, "pixel ({x}, {y})");
                } else {
                    assert!(v == 0.0 || v == 0.5, "pixel ({x}, {y}) blended twice");
                }
            }
        }
    }

    #[test]
    fn opaque_depth_hides_fragments_behind_it() {
        let mut c = Canvas::new(20, 20, [0.0; 3]);
        for d in c.depth.iter_mut().take(200) {
            *d = 1.0;
        }
        let t = ScreenTriangle {
            corners: [[-5.0, -5.0, 2.0], [60.0, -5.0, 2.0], [-5.0, 60.0, 2.0]],
            color: [1.0; 3],
            alpha: 1.0,
        };
        draw(&mut c, &[t]);
        assert!(c.color[..200].iter().all(|p| p[0] == 0.0));
        assert!(c.color[200..].iter().all(|p| p[0] == 1.0));
    }
}
