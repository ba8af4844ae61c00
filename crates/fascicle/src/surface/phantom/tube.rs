//! Swept tubes: closed surfaces made of elliptical sections along a centreline, with flat caps
//! at both ends.
//!
//! Each station is a ring of points spaced evenly by arc length around its ellipse, with about
//! one point per target edge length; consecutive rings are joined by a "zipper" that advances on
//! whichever ring's next point comes first in the normalised arc-length parameter, so rings of
//! different sizes join with well-shaped triangles. Alternate rings are staggered by half a step
//! so the strips are close to equilateral ([`Rings::Staggered`]), or aligned so that rings of
//! one size join in planar quads ([`Rings::Aligned`]: a cylinder becomes an exact prism). The end
//! rings are filled by [`super::cap`].
//! O(n) for n triangles.

use glam::DVec3;

use super::cap::fill_planar_loops;
use super::{empty_phantom_mesh, push, AttachmentPlane};
use crate::error::Result;
use crate::surface::{Label, TriMesh};

/// A planar elliptical section: the points `center + a cos(phi) e1 + b sin(phi) e2`. The tube
/// direction is `e1 x e2`; rings run counter-clockwise about it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Section {
    /// Centre of the ellipse (on the centreline).
    pub center: DVec3,
    /// Unit direction of the first semi-axis.
    pub e1: DVec3,
    /// Unit direction of the second semi-axis, perpendicular to `e1`.
    pub e2: DVec3,
    /// Semi-axis along `e1`, mm.
    pub a: f64,
    /// Semi-axis along `e2`, mm.
    pub b: f64,
}

/// How consecutive rings' points sit against each other.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rings {
    /// Alternate rings turned by half a step: near-equilateral strips, whose triangles lean
    /// in and out by the sagitta of a step over the station spacing.
    Staggered,
    /// Every ring starts at the same angle: equal rings join in planar quads (split in two
    /// coplanar triangles), so a constant section sweeps an exact prism.
    Aligned,
}

/// Samples per ellipse used to space ring points by arc length.
const ARC_SAMPLES: usize = 720;

impl Section {
    /// The point at angle `phi`.
    pub fn point(&self, phi: f64) -> DVec3 {
        self.center + self.a * phi.cos() * self.e1 + self.b * phi.sin() * self.e2
    }

    /// `n` points evenly spaced by arc length, the first at arc-length fraction `offset / n`,
    /// with their fractions in `[0, 1)`.
    fn ring(&self, n: usize, offset: f64) -> (Vec<DVec3>, Vec<f64>) {
        let fractions: Vec<f64> = (0..n).map(|i| (i as f64 + offset) / n as f64).collect();
        if self.a == self.b {
            let points = fractions
                .iter()
                .map(|f| self.point(std::f64::consts::TAU * f))
                .collect();
            return (points, fractions);
        }
        // Cumulative arc length at ARC_SAMPLES angles, inverted by linear interpolation.
        let angle = |k: usize| std::f64::consts::TAU * k as f64 / ARC_SAMPLES as f64;
        let mut cumulative = vec![0.0; ARC_SAMPLES + 1];
        for k in 1..=ARC_SAMPLES {
            cumulative[k] =
                cumulative[k - 1] + self.point(angle(k)).distance(self.point(angle(k - 1)));
        }
        let total = cumulative[ARC_SAMPLES];
        let points = fractions
            .iter()
            .map(|f| {
                let target = f * total;
                let k = cumulative
                    .partition_point(|&c| c <= target)
                    .clamp(1, ARC_SAMPLES);
                let span = cumulative[k] - cumulative[k - 1];
                let w = if span > 0.0 {
                    (target - cumulative[k - 1]) / span
                } else {
                    0.0
                };
                self.point(angle(k - 1) + w * (angle(k) - angle(k - 1)))
            })
            .collect();
        (points, fractions)
    }

    /// Perimeter (Ramanujan's second approximation; exact for circles).
    pub fn perimeter(&self) -> f64 {
        let (a, b) = (self.a, self.b);
        let h = ((a - b) / (a + b)).powi(2);
        std::f64::consts::PI * (a + b) * (1.0 + 3.0 * h / (10.0 + (4.0 - 3.0 * h).sqrt()))
    }
}

/// A straight tube along z from `z = 0` to `z = length`: at `z = s length` the ellipse of
/// half-axes `half_axes(s) = (a, b)` along x and y, stations about `0.87 h` apart, closed by the
/// caps of [`AttachmentPlane::z_caps`] (origin on top), with `rings` placed as given. The
/// cylinder, spindle and fan phantoms.
pub fn z_tube(
    length: f64,
    half_axes: impl Fn(f64) -> (f64, f64),
    h: f64,
    rings: Rings,
) -> Result<TriMesh> {
    let section = |s: f64| {
        let (a, b) = half_axes(s);
        Section {
            center: DVec3::new(0.0, 0.0, s * length),
            e1: DVec3::X,
            e2: DVec3::Y,
            a,
            b,
        }
    };
    let [origin, insertion] = AttachmentPlane::z_caps(length);
    let st = stations(&section, h * 0.87);
    swept_tube(section, &st, &insertion, &origin, h, rings)
}

/// Station parameters in `[0, 1]` (first exactly 0, last exactly 1) spaced so that the
/// surface's generators advance by about `spacing` between stations.
pub fn stations(section: &impl Fn(f64) -> Section, spacing: f64) -> Vec<f64> {
    const SAMPLES: usize = 2000;
    let generators = |s: f64| {
        let q = section(s);
        [0.0, 0.25, 0.5, 0.75].map(|f| q.point(std::f64::consts::TAU * f))
    };
    let mut cumulative = vec![0.0; SAMPLES + 1];
    let mut prev = generators(0.0);
    for k in 1..=SAMPLES {
        let cur = generators(k as f64 / SAMPLES as f64);
        let step = (0..4).map(|g| cur[g].distance(prev[g])).fold(0.0, f64::max);
        cumulative[k] = cumulative[k - 1] + step;
        prev = cur;
    }
    let total = cumulative[SAMPLES];
    let m = ((total / spacing).ceil() as usize).max(1);
    let mut out: Vec<f64> = (0..=m)
        .map(|i| {
            let target = total * i as f64 / m as f64;
            let k = cumulative
                .partition_point(|&c| c <= target)
                .clamp(1, SAMPLES);
            let span = cumulative[k] - cumulative[k - 1];
            let w = if span > 0.0 {
                (target - cumulative[k - 1]) / span
            } else {
                0.0
            };
            (k as f64 - 1.0 + w) / SAMPLES as f64
        })
        .collect();
    out[0] = 0.0;
    out[m] = 1.0;
    out
}

/// Joins ring `a` (fractions `fa`) to the next ring `b` (fractions `fb`) with `|a| + |b|`
/// triangles, oriented outward when both rings run counter-clockwise about the direction from
/// `a` to `b`.
fn zip(a: &[u32], fa: &[f64], b: &[u32], fb: &[f64], out: &mut Vec<[u32; 3]>) {
    let (na, nb) = (a.len(), b.len());
    let unwrapped = |f: &[f64], i: usize| f[i % f.len()] + (i / f.len()) as f64;
    let (mut i, mut j) = (0, 0);
    while i < na || j < nb {
        let advance_a = j == nb || (i < na && unwrapped(fa, i + 1) <= unwrapped(fb, j + 1));
        if advance_a {
            out.push([a[i % na], a[(i + 1) % na], b[j % nb]]);
            i += 1;
        } else {
            out.push([a[i % na], b[(j + 1) % nb], b[j % nb]]);
            j += 1;
        }
    }
}

/// Builds the closed tube through `section(s)` at the given stations, with the first ring
/// filled as the `start` cap and the last as the `end` cap (their points are put exactly on the
/// caps' planes). `h` is the target edge length (mm); `rings` staggered or aligned.
pub fn swept_tube(
    section: impl Fn(f64) -> Section,
    stations: &[f64],
    start: &AttachmentPlane,
    end: &AttachmentPlane,
    h: f64,
    rings_placed: Rings,
) -> Result<TriMesh> {
    let mut mesh = empty_phantom_mesh();
    let mut rings: Vec<(Vec<u32>, Vec<f64>)> = Vec::with_capacity(stations.len());
    for (j, &s) in stations.iter().enumerate() {
        let q = section(s);
        let n = ((q.perimeter() / h).round() as usize).max(8);
        let offset = if j % 2 == 1 && rings_placed == Rings::Staggered {
            0.5
        } else {
            0.0
        };
        let (mut points, fractions) = q.ring(n, offset);
        let plane = if j == 0 {
            Some(start)
        } else if j + 1 == stations.len() {
            Some(end)
        } else {
            None
        };
        if let Some(p) = plane {
            for x in &mut points {
                x[p.axis] = p.coordinate;
            }
        }
        let first = mesh.vertices.len() as u32;
        mesh.vertices.extend(points);
        rings.push(((first..first + n as u32).collect(), fractions));
    }
    let mut lateral = Vec::new();
    for w in rings.windows(2) {
        zip(&w[0].0, &w[0].1, &w[1].0, &w[1].1, &mut lateral);
    }
    push(&mut mesh, &lateral, Label::Free);
    for (plane, ring) in [(start, &rings[0].0), (end, &rings[rings.len() - 1].0)] {
        let tris = fill_planar_loops(&mut mesh.vertices, std::slice::from_ref(ring), plane, h)?;
        push(&mut mesh, &tris, plane.label);
    }
    Ok(mesh)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn elliptical_ring_is_evenly_spaced_by_arc_length() {
        let q = Section {
            center: DVec3::ZERO,
            e1: DVec3::X,
            e2: DVec3::Y,
            a: 30.0,
            b: 3.0,
        };
        let (p, f) = q.ring(50, 0.0);
        assert_eq!(f.len(), 50);
        let d: Vec<f64> = (0..50).map(|i| p[i].distance(p[(i + 1) % 50])).collect();
        let mean = d.iter().sum::<f64>() / 50.0;
        assert!(d.iter().all(|x| (x - mean).abs() < 0.05 * mean), "{d:?}");
        assert!((q.perimeter() - 50.0 * mean).abs() < 0.01 * q.perimeter());
    }

    #[test]
    fn zipper_makes_one_triangle_per_ring_point() {
        let a: Vec<u32> = (0..5).collect();
        let b: Vec<u32> = (5..13).collect();
        let fa: Vec<f64> = (0..5).map(|i| i as f64 / 5.0).collect();
        let fb: Vec<f64> = (0..8).map(|i| (i as f64 + 0.5) / 8.0).collect();
        let mut out = Vec::new();
        zip(&a, &fa, &b, &fb, &mut out);
        assert_eq!(out.len(), 13);
        // Every ring edge is used exactly once.
        let edges: Vec<(u32, u32)> = out
            .iter()
            .flat_map(|t| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])])
            .collect();
        for i in 0..5u32 {
            assert_eq!(edges.iter().filter(|&&e| e == (i, (i + 1) % 5)).count(), 1);
        }
        for j in 0..8u32 {
            let e = (5 + (j + 1) % 8, 5 + j);
            assert_eq!(edges.iter().filter(|&&x| x == e).count(), 1);
        }
    }
}
