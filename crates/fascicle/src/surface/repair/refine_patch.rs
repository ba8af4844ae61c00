//! Refinement of a hole patch to the density of the surrounding surface, after Liepa 2003,
//! section 3.2.
//!
//! Every loop vertex gets a scale `σ`: the mean length of its surface edges. A patch triangle
//! with centroid `c` and scale `σ_c` (the mean of its corners') is split at `c` into three when
//! `√2 · |c − v| > σ_c` and `√2 · |c − v| > σ_v` for each corner `v` (it is too large for the
//! surroundings), the new vertex taking `σ_c`; the three edges opposite `c` are then relaxed,
//! i.e. flipped when not locally Delaunay (the two angles opposite the edge sum to more than π).
//! After each pass that split something every interior edge is relaxed until none flips. A
//! flip never creates an edge that exists already (in the patch or across the hole). The
//! patch ends up with triangles about the size of the surrounding ones. Each pass is linear in
//! the patch size; the number of vertices is capped.

use std::collections::HashMap;
use std::f64::consts::PI;

use glam::DVec3;

use super::patch::Patch;

/// Liepa's density factor.
const ALPHA: f64 = std::f64::consts::SQRT_2;

/// Relaxation sweeps over all edges after a splitting pass, at most.
const MAX_RELAX_SWEEPS: usize = 64;

/// A patch with its directed-edge index, for splits and flips.
struct Editor<'p, F> {
    patch: &'p mut Patch,
    /// Directed edge `(a, b)` -> the triangle traversing it.
    edges: HashMap<(u32, u32), u32>,
    /// True for a pair of loop vertices already joined by a surface edge.
    forbidden: F,
}

impl<F: Fn(u32, u32) -> bool> Editor<'_, F> {
    fn add_edges(&mut self, t: u32) {
        let tri = self.patch.triangles[t as usize];
        for r in 0..3 {
            self.edges.insert((tri[r], tri[(r + 1) % 3]), t);
        }
    }

    fn remove_edges(&mut self, t: u32) {
        let tri = self.patch.triangles[t as usize];
        for r in 0..3 {
            self.edges.remove(&(tri[r], tri[(r + 1) % 3]));
        }
    }

    fn set(&mut self, t: u32, tri: [u32; 3]) {
        self.remove_edges(t);
        self.patch.triangles[t as usize] = tri;
        self.add_edges(t);
    }

    fn push(&mut self, tri: [u32; 3]) {
        self.patch.triangles.push(tri);
        self.add_edges((self.patch.triangles.len() - 1) as u32);
    }

    fn position(&self, v: u32) -> DVec3 {
        self.patch.positions[v as usize]
    }

    /// The corner of triangle `t` after its directed edge `a -> b`.
    fn apex(&self, t: u32, a: u32, b: u32) -> Option<u32> {
        let tri = self.patch.triangles[t as usize];
        (0..3)
            .find(|&r| tri[r] == a && tri[(r + 1) % 3] == b)
            .map(|r| tri[(r + 2) % 3])
    }

    fn has_edge(&self, a: u32, b: u32) -> bool {
        self.edges.contains_key(&(a, b)) || self.edges.contains_key(&(b, a))
    }

    /// Flips the edge `{a, b}` when both its triangles are in the patch and it is not locally
    /// Delaunay. Returns true when it flipped.
    fn relax(&mut self, a: u32, b: u32) -> bool {
        if self.patch.is_loop_edge(a, b) {
            return false;
        }
        let (Some(&t1), Some(&t2)) = (self.edges.get(&(a, b)), self.edges.get(&(b, a))) else {
            return false;
        };
        let (Some(c), Some(d)) = (self.apex(t1, a, b), self.apex(t2, b, a)) else {
            return false;
        };
        let n = self.patch.boundary as u32;
        if c == d || self.has_edge(c, d) || (c < n && d < n && (self.forbidden)(c, d)) {
            return false;
        }
        let [pa, pb, pc, pd] = [a, b, c, d].map(|v| self.position(v));
        let opposite = angle(pa - pc, pb - pc) + angle(pa - pd, pb - pd);
        if opposite <= PI + 1e-9 {
            return false;
        }
        // The new triangles must keep facing the way the old pair did.
        let old = (pb - pa).cross(pc - pa) + (pa - pb).cross(pd - pb);
        let n1 = (pd - pa).cross(pc - pa);
        let n2 = (pb - pd).cross(pc - pd);
        if n1.dot(old) <= 0.0 || n2.dot(old) <= 0.0 {
            return false;
        }
        // Both old triangles leave the index before the new ones enter: they share edges.
        self.remove_edges(t1);
        self.remove_edges(t2);
        self.patch.triangles[t1 as usize] = [a, d, c];
        self.patch.triangles[t2 as usize] = [d, b, c];
        self.add_edges(t1);
        self.add_edges(t2);
        true
    }

    /// Relaxes every edge until none flips (bounded sweeps).
    fn relax_all(&mut self) {
        for _ in 0..MAX_RELAX_SWEEPS {
            let mut flipped = false;
            for t in 0..self.patch.triangles.len() {
                for r in 0..3 {
                    let tri = self.patch.triangles[t];
                    let (a, b) = (tri[r], tri[(r + 1) % 3]);
                    if a < b && self.relax(a, b) {
                        flipped = true;
                    }
                }
            }
            if !flipped {
                break;
            }
        }
    }
}

fn angle(u: DVec3, v: DVec3) -> f64 {
    u.cross(v).length().atan2(u.dot(v))
}

/// Refines `patch` (see the module doc). `sigma[i]` is the scale of loop vertex `i`;
/// `forbidden(a, b)` is true for loop vertices `a`, `b` already joined by a surface edge.
/// Stops adding vertices at `max_vertices` patch vertices in all.
pub fn refine_patch(
    patch: &mut Patch,
    sigma: &[f64],
    forbidden: impl Fn(u32, u32) -> bool,
    max_vertices: usize,
) {
    let mut scale: Vec<f64> = sigma.to_vec();
    scale.resize(patch.positions.len(), 0.0);
    // Vertices already inside (a fan centre) take the mean scale of the loop.
    let mean = sigma.iter().sum::<f64>() / sigma.len().max(1) as f64;
    for s in scale.iter_mut().skip(patch.boundary) {
        *s = mean;
    }
    let mut editor = Editor {
        patch,
        edges: HashMap::new(),
        forbidden,
    };
    for t in 0..editor.patch.triangles.len() {
        editor.add_edges(t as u32);
    }
    // A fan starts with long spokes: even them out before splitting.
    editor.relax_all();
    loop {
        let mut split = false;
        let count = editor.patch.triangles.len();
        for t in 0..count {
            if editor.patch.positions.len() >= max_vertices {
                break;
            }
            let tri = editor.patch.triangles[t];
            let p = tri.map(|v| editor.position(v));
            let centre = (p[0] + p[1] + p[2]) / 3.0;
            let s = tri.map(|v| scale[v as usize]);
            let sc = (s[0] + s[1] + s[2]) / 3.0;
            let too_big = (0..3).all(|r| {
                let d = ALPHA * centre.distance(p[r]);
                d > sc && d > s[r]
            });
            if !too_big {
                continue;
            }
            let c = editor.patch.positions.len() as u32;
            editor.patch.positions.push(centre);
            scale.push(sc);
            let [i, j, k] = tri;
            editor.set(t as u32, [i, j, c]);
            editor.push([j, k, c]);
            editor.push([k, i, c]);
            editor.relax(i, j);
            editor.relax(j, k);
            editor.relax(k, i);
            split = true;
        }
        if !split {
            break;
        }
        editor.relax_all();
    }
}

#[cfg(test)]
mod tests {
    use super::super::mwt::{fan_triangulation, minimum_weight_triangulation};
    use super::*;
    use crate::surface::topology::EdgeMap;

    /// A circle of `n` points of radius `r` in z = 0, clockwise from +z.
    fn circle(n: usize, r: f64) -> Vec<DVec3> {
        (0..n)
            .map(|i| {
                let a = -(i as f64) * std::f64::consts::TAU / n as f64;
                DVec3::new(r * a.cos(), r * a.sin(), 0.0)
            })
            .collect()
    }

    fn check_patch(patch: &Patch) {
        let e = EdgeMap::new(&patch.triangles);
        let c = e.counts();
        assert_eq!(c.boundary, patch.boundary, "only the loop is open");
        assert_eq!((c.non_manifold, c.inconsistent), (0, 0));
        for t in &patch.triangles {
            let [a, b, c] = t.map(|v| patch.positions[v as usize]);
            assert!((b - a).cross(c - a).z > 0.0, "every triangle faces +z");
        }
    }

    #[test]
    fn refined_disk_matches_the_loop_edge_length() {
        let n = 40;
        let r = 10.0;
        let points = circle(n, r);
        let apex: Vec<DVec3> = (0..n)
            .map(|i| 1.1 * 0.5 * (points[i] + points[(i + 1) % n]))
            .collect();
        let h = points[0].distance(points[1]);
        let mut patch = minimum_weight_triangulation(&points, &apex, |_, _| false).unwrap();
        refine_patch(&mut patch, &vec![h; n], |_, _| false, 100_000);
        check_patch(&patch);
        // A disk of radius 10 with edges ~1.57 has about (area / equilateral area) triangles.
        let area = std::f64::consts::PI * r * r;
        let ideal = area / (3f64.sqrt() / 4.0 * h * h);
        let count = patch.triangles.len() as f64;
        assert!(
            count > 0.4 * ideal && count < 2.0 * ideal,
            "{count} vs {ideal}"
        );
        assert!((patch.area() - patch_area_of_polygon(&points)).abs() < 1e-9);
        // No edge much longer than the loop's.
        let longest = patch
            .triangles
            .iter()
            .flat_map(|t| (0..3).map(move |r| (t[r], t[(r + 1) % 3])))
            .map(|(a, b)| patch.positions[a as usize].distance(patch.positions[b as usize]))
            .fold(0.0, f64::max);
        assert!(longest < 3.0 * h, "longest edge {longest} vs {h}");
    }

    fn patch_area_of_polygon(p: &[DVec3]) -> f64 {
        let n = p.len();
        0.5 * (0..n)
            .map(|i| p[i].cross(p[(i + 1) % n]).z)
            .sum::<f64>()
            .abs()
    }

    #[test]
    fn fan_refines_too_and_small_patches_stay_as_they_are() {
        let points = circle(30, 5.0);
        let h = points[0].distance(points[1]);
        let mut fan = fan_triangulation(&points).unwrap();
        refine_patch(&mut fan, &[h; 30], |_, _| false, 100_000);
        check_patch(&fan);
        assert!(fan.interior_vertices() > 10);
        let tri = circle(3, 1.0);
        let apex: Vec<DVec3> = tri.iter().map(|p| 2.0 * *p).collect();
        let mut small = minimum_weight_triangulation(&tri, &apex, |_, _| false).unwrap();
        refine_patch(&mut small, &[1.8; 3], |_, _| false, 100);
        assert_eq!(small.triangles.len(), 1);
    }
}
