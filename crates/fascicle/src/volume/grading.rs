//! Grading: which cell size each part of the muscle needs, and the octree that gives it.
//!
//! The size field comes from the local thickness of the muscle, estimated per surface
//! triangle as its *shape diameter* (Shapira, Shamir & Cohen-Or 2008): rays shot inward from
//! the triangle's centroid, one along the inward normal and six on a cone of 30 degrees
//! around it, the median of their lengths each capped at the normal ray's (exact for a slab
//! and for a cylinder's diameter, 0.87 of a sphere's). A
//! triangle of thickness `t` asks for cells of size at most `t / cells_across` on every cube
//! within `t / 2` of it, so that a tendon is filled across with fine cells; sizes are
//! bounded by the finest and coarsest sizes of the options, and the octree is then 2:1
//! balanced ([`Octree::balance`]).
//!
//! O(n log n) for `n` triangles (seven ray casts each), plus O(k log k) for the octree.

use rayon::prelude::*;
use serde::Serialize;

use super::octree::{Cube, Octree};
use crate::geom::{triangle, Aabb, DVec3, SurfaceIndex};

/// Rays per triangle in the thickness estimate (one along the inward normal, the rest on a
/// cone around it).
const RAYS: usize = 7;
/// Half-angle of the cone of rays, degrees.
const CONE_DEGREES: f64 = 30.0;

/// The grading of one mesh: the sizes used and where the muscle is thinnest.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct GradingReport {
    /// The coarsest cell size (the top cubes).
    pub coarsest_cell: f64,
    /// The finest cell size allowed.
    pub finest_cell: f64,
    /// The finest cell size used by some leaf.
    pub finest_cell_used: f64,
    /// Octree leaves per cell size, coarsest first: `[size, leaves]`.
    pub leaves_per_size: Vec<(f64, usize)>,
    /// Tets of the final mesh per cell size, coarsest first: `[size, tets]`, each tet counted
    /// at the size its longest edge is nearest to (on a log scale; the longest edge of a
    /// lattice tet of a cell of size `s` is `s` or `√3/2 s`).
    pub tets_per_size: Vec<(f64, usize)>,
    /// Cells across the thinnest part that the size field asks for.
    pub cells_across: f64,
    /// The thinnest local thickness found on the surface (a low percentile, so that one
    /// degenerate triangle does not decide it).
    pub thinnest: f64,
    /// Where it is (a triangle centroid).
    pub thinnest_at: [f64; 3],
    /// Surface area in parts fewer than two cells across even at the finest size.
    pub under_resolved_area: f64,
    /// The fraction of the surface area that is.
    pub under_resolved_fraction: f64,
}

/// The local thickness of the surface at every triangle (see the module doc), `INFINITY`
/// where too few rays hit (a hole, or a cap at the end of a long muscle seen along it).
pub fn local_thickness(index: &SurfaceIndex) -> Vec<f64> {
    let mesh = index.mesh;
    let reach = 2.0 * mesh.bounding_box().diagonal().max(f64::MIN_POSITIVE);
    (0..mesh.len())
        .into_par_iter()
        .with_min_len(64)
        .map(|t| {
            let [a, b, c] = mesh.corners(t);
            let n = triangle::unit_normal(a, b, c);
            if !n.is_finite() || n == DVec3::ZERO {
                return f64::INFINITY;
            }
            let centre = (a + b + c) / 3.0;
            let size = (b - a).length().max((c - a).length()).max(1e-300);
            let inward = shape_diameter(index, centre, -n, 1e-6 * size, reach);
            match inward {
                Some(d) => d,
                None => {
                    shape_diameter(index, centre, n, 1e-6 * size, reach).unwrap_or(f64::INFINITY)
                }
            }
        })
        .collect()
}

/// The median length of the rays along and around `dir` that hit the surface, each capped at
/// the length along `dir`, or `None` when fewer than half of them hit.
fn shape_diameter(
    index: &SurfaceIndex,
    origin: DVec3,
    dir: DVec3,
    min_t: f64,
    reach: f64,
) -> Option<f64> {
    let (u, v) = dir.any_orthonormal_pair();
    let (sin, cos) = CONE_DEGREES.to_radians().sin_cos();
    let central = index.first_hit(origin, dir, min_t, reach).map(|(_, t)| t);
    let mut lengths: Vec<f64> = (1..RAYS)
        .filter_map(|k| {
            let phi = std::f64::consts::TAU * (k - 1) as f64 / (RAYS - 1) as f64;
            let ray = cos * dir + sin * (phi.cos() * u + phi.sin() * v);
            let t = index.first_hit(origin, ray, min_t, reach)?.1;
            Some(central.map_or(t, |c| t.min(c)))
        })
        .chain(central)
        .collect();
    if 2 * lengths.len() < RAYS {
        return None;
    }
    lengths.sort_unstable_by(f64::total_cmp);
    Some(lengths[lengths.len() / 2])
}

/// The octree level (0 the coarsest) whose cells are at most `wanted` across.
fn level_for(octree: &Octree, wanted: f64) -> u32 {
    if !(wanted.is_finite() && wanted > 0.0) {
        return if wanted.is_finite() { octree.levels } else { 0 };
    }
    let ratio = octree.top_size / wanted;
    if ratio <= 1.0 {
        return 0;
    }
    (ratio.log2() - 1e-9)
        .ceil()
        .clamp(0.0, octree.levels as f64) as u32
}

/// Splits the cubes of `octree` as the thickness of each triangle asks (see the module doc),
/// then balances it.
pub fn refine_by_thickness(
    octree: &mut Octree,
    index: &SurfaceIndex,
    thickness: &[f64],
    cells_across: f64,
) {
    let mesh = index.mesh;
    let marks: Vec<Vec<Cube>> = (0..mesh.len())
        .into_par_iter()
        .with_min_len(64)
        .map(|t| {
            let level = level_for(octree, thickness[t] / cells_across);
            if level == 0 {
                return Vec::new();
            }
            let radius = 0.5 * thickness[t];
            octree
                .cubes_near_triangle(level - 1, mesh.corners(t), radius)
                .into_iter()
                .map(|c| Cube {
                    level: level - 1,
                    c,
                })
                .collect()
        })
        .collect();
    for cube in marks.into_iter().flatten() {
        octree.split_cube(cube);
    }
    octree.balance();
}

/// Per leaf (of the sorted `leaves`): whether it touches a triangle of the surface, or lies
/// in one of the `hole_boxes` (where the winding number's level set spans a hole).
pub fn touching_leaves(
    octree: &Octree,
    leaves: &[Cube],
    index: &SurfaceIndex,
    hole_boxes: &[Aabb],
) -> Vec<bool> {
    let mesh = index.mesh;
    let hits: Vec<Vec<Cube>> = (0..mesh.len())
        .into_par_iter()
        .with_min_len(64)
        .map(|t| octree.leaves_near_triangle(mesh.corners(t)))
        .collect();
    let mut touching = vec![false; leaves.len()];
    let mut mark = |cube: &Cube| {
        if let Ok(i) = leaves.binary_search(cube) {
            touching[i] = true;
        }
    };
    hits.iter().flatten().for_each(&mut mark);
    for b in hole_boxes {
        octree
            .leaves_overlapping(&b.expanded(octree.top_size))
            .iter()
            .for_each(&mut mark);
    }
    touching
}

/// Which leaves the lattice keeps: every leaf touching the surface, and the others whose centre
/// is inside (`inside`, the winding-number test). With `closed` (the surface is closed and
/// consistently oriented, so its winding number is constant off it), a leaf that touches
/// nothing lies wholly on one side, as does every leaf face-connected to it through such
/// leaves: one test per connected set, at its first leaf's centre, answers for all of it.
/// Otherwise every such leaf is tested. O(leaves log leaves).
pub fn kept_leaves(
    octree: &Octree,
    leaves: &[Cube],
    touching: &[bool],
    closed: bool,
    inside: impl Fn(DVec3) -> bool + Sync,
) -> Vec<bool> {
    if !closed {
        return leaves
            .par_iter()
            .zip(touching)
            .map(|(&leaf, &touches)| touches || inside(octree.centre(leaf)))
            .collect();
    }
    let pairs: Vec<(u32, u32)> = (0..leaves.len())
        .into_par_iter()
        .with_min_len(1024)
        .filter(|&i| !touching[i])
        .flat_map_iter(|i| {
            free_neighbours(octree, leaves, leaves[i])
                .filter(|&j| !touching[j])
                .map(move |j| (i as u32, j as u32))
        })
        .collect();
    let mut sets = crate::union_find::UnionFind::new(leaves.len());
    for (a, b) in pairs {
        sets.union(a, b);
    }
    // The root of a set is its smallest leaf: test the roots, then answer for the rest.
    let root: Vec<u32> = (0..leaves.len() as u32).map(|i| sets.find(i)).collect();
    let roots: Vec<u32> = (0..leaves.len() as u32)
        .filter(|&i| !touching[i as usize] && root[i as usize] == i)
        .collect();
    let root_inside: Vec<bool> = roots
        .par_iter()
        .map(|&r| inside(octree.centre(leaves[r as usize])))
        .collect();
    let mut inside_root = vec![false; leaves.len()];
    for (&r, &i) in roots.iter().zip(&root_inside) {
        inside_root[r as usize] = i;
    }
    (0..leaves.len())
        .map(|i| touching[i] || inside_root[root[i] as usize])
        .collect()
}

/// The leaves sharing a face with `leaf` that are as large or larger (a smaller neighbour
/// finds `leaf` from its side), as indices into the sorted `leaves`.
fn free_neighbours<'a>(
    octree: &'a Octree,
    leaves: &'a [Cube],
    leaf: Cube,
) -> impl Iterator<Item = usize> + 'a {
    (0..3).flat_map(move |axis| {
        [-1i64, 1].into_iter().filter_map(move |side| {
            let (mut level, mut c) = (leaf.level, leaf.c.map(|x| x as i64));
            c[axis] += side;
            loop {
                match octree.node(level, c) {
                    super::octree::Node::Leaf => break,
                    super::octree::Node::Coarser if level > 0 => {
                        level -= 1;
                        c = c.map(|x| x >> 1);
                    }
                    _ => return None,
                }
            }
            let cube = Cube {
                level,
                c: c.map(|x| x as u32),
            };
            leaves.binary_search(&cube).ok()
        })
    })
}

/// The report of a grading: sizes, leaves per size, the thinnest part and the area left
/// under-resolved (thinner than two of the finest cells).
pub fn grading_report(
    octree: &Octree,
    leaves: &[Cube],
    index: &SurfaceIndex,
    thickness: &[f64],
    cells_across: f64,
) -> GradingReport {
    let mesh = index.mesh;
    let mut per_level = vec![0usize; octree.levels as usize + 1];
    for l in leaves {
        per_level[l.level as usize] += 1;
    }
    let finest_used = per_level
        .iter()
        .rposition(|&n| n > 0)
        .map_or(octree.top_size, |l| octree.size(l as u32));
    let finest = octree.size(octree.levels);
    let areas: Vec<f64> = (0..mesh.len())
        .map(|t| {
            let [a, b, c] = mesh.corners(t);
            triangle::area(a, b, c)
        })
        .collect();
    let total: f64 = areas.iter().sum();
    // The thinnest part: the thickness below which 0.5% of the area lies.
    let mut order: Vec<usize> = (0..mesh.len())
        .filter(|&t| thickness[t].is_finite())
        .collect();
    order.sort_by(|&a, &b| thickness[a].total_cmp(&thickness[b]).then(a.cmp(&b)));
    let mut acc = 0.0;
    let mut thinnest = None;
    for &t in &order {
        acc += areas[t];
        if acc >= 0.005 * total {
            thinnest = Some(t);
            break;
        }
    }
    let thinnest = thinnest.or(order.last().copied());
    let under: f64 = (0..mesh.len())
        .filter(|&t| thickness[t] < 2.0 * finest)
        .map(|t| areas[t])
        .sum();
    GradingReport {
        coarsest_cell: octree.top_size,
        finest_cell: finest,
        finest_cell_used: finest_used,
        leaves_per_size: per_level
            .iter()
            .enumerate()
            .map(|(l, &n)| (octree.size(l as u32), n))
            .collect(),
        tets_per_size: Vec::new(),
        cells_across,
        thinnest: thinnest.map_or(f64::INFINITY, |t| thickness[t]),
        thinnest_at: thinnest.map_or([0.0; 3], |t| {
            let [a, b, c] = mesh.corners(t);
            ((a + b + c) / 3.0).to_array()
        }),
        under_resolved_area: under,
        under_resolved_fraction: if total > 0.0 { under / total } else { 0.0 },
    }
}

/// Counts `tets` per cell size of `sizes` (coarsest first), by the size nearest (log scale) to
/// `1.07` times each tet's longest edge (between the two lattice edge lengths `s` and `√3/2 s`).
pub fn tets_per_size(nodes: &[DVec3], tets: &[[u32; 4]], sizes: &[f64]) -> Vec<(f64, usize)> {
    if sizes.is_empty() {
        return Vec::new();
    }
    let log_sizes: Vec<f64> = sizes.iter().map(|s| s.ln()).collect();
    let nearest = |t: &[u32; 4]| {
        let p = t.map(|n| nodes[n as usize]);
        let mut longest: f64 = 0.0;
        for i in 0..4 {
            for j in i + 1..4 {
                longest = longest.max(p[i].distance(p[j]));
            }
        }
        let log_size = (1.07 * longest).ln();
        (0..sizes.len())
            .min_by(|&a, &b| {
                let da = (log_size - log_sizes[a]).abs();
                let db = (log_size - log_sizes[b]).abs();
                da.total_cmp(&db)
            })
            .unwrap_or(0)
    };
    let counts = tets
        .par_iter()
        .fold(
            || vec![0usize; sizes.len()],
            |mut counts, t| {
                counts[nearest(t)] += 1;
                counts
            },
        )
        .reduce(
            || vec![0usize; sizes.len()],
            |a, b| a.iter().zip(&b).map(|(x, y)| x + y).collect(),
        );
    sizes.iter().copied().zip(counts).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tets_are_counted_at_the_cell_size_of_their_longest_edge() {
        // A BCC tet of a cell of size 2: an axis edge (2) and diagonals (√3); one of size 1.
        let nodes = [
            DVec3::ZERO,
            DVec3::new(2.0, 0.0, 0.0),
            DVec3::new(1.0, 1.0, 1.0),
            DVec3::new(1.0, 1.0, -1.0),
        ];
        let small: Vec<DVec3> = nodes.iter().map(|p| *p * 0.5).collect();
        let all: Vec<DVec3> = nodes.iter().chain(&small).copied().collect();
        let tets = [[0, 1, 2, 3], [4, 5, 6, 7], [4, 5, 6, 7]];
        assert_eq!(
            tets_per_size(&all, &tets, &[4.0, 2.0, 1.0]),
            vec![(4.0, 0), (2.0, 1), (1.0, 2)]
        );
    }
    use crate::test_shapes::{capped_cylinder, icosphere};

    #[test]
    fn thickness_of_a_sphere_is_its_diameter_and_of_a_slab_its_width() {
        let s = icosphere(DVec3::ZERO, 5.0, 3);
        let index = SurfaceIndex::new(&s);
        let t = local_thickness(&index);
        for x in &t {
            // Chords of 10 cos(30) on the cone, 10 along the normal.
            assert!(*x > 8.0 && *x <= 10.0 + 1e-9, "{x}");
        }
        let c = capped_cylinder(3.0, 40.0, 48, 20);
        let index = SurfaceIndex::new(&c);
        let t = local_thickness(&index);
        let side: Vec<f64> = (0..c.len())
            .filter(|&i| {
                let [a, b, cc] = c.corners(i);
                let n = triangle::unit_normal(a, b, cc);
                n.z.abs() < 0.1 && (a.z + b.z + cc.z) / 3.0 > 5.0 && (a.z + b.z + cc.z) / 3.0 < 35.0
            })
            .map(|i| t[i])
            .collect();
        assert!(!side.is_empty());
        for x in side {
            assert!((x - 6.0).abs() < 0.5, "{x}");
        }
    }

    #[test]
    fn a_thin_part_gets_fine_cells_and_a_thick_one_coarse() {
        // A thin disc (1 thick, 20 across) meshed with top cells of 4: cells near it are split
        // to 1/3 of its thickness or finer, down to the finest level allowed.
        let c = capped_cylinder(10.0, 1.0, 48, 2);
        let index = SurfaceIndex::new(&c);
        let t = local_thickness(&index);
        let mut tree = Octree::new(DVec3::splat(-12.0), 4.0, [6, 6, 6], 4).unwrap();
        refine_by_thickness(&mut tree, &index, &t, 3.0);
        let leaves = tree.leaves();
        let touching = touching_leaves(&tree, &leaves, &index, &[]);
        let finest_touching = leaves
            .iter()
            .zip(&touching)
            .filter(|(_, &t)| t)
            .map(|(l, _)| tree.size(l.level))
            .fold(f64::INFINITY, f64::min);
        assert!(finest_touching <= 1.0 / 3.0, "{finest_touching}");
        let report = grading_report(&tree, &leaves, &index, &t, 3.0);
        assert!((report.thinnest - 1.0).abs() < 0.05, "{report:?}");
        assert_eq!(report.under_resolved_area, 0.0);
        assert!(report.leaves_per_size[0].1 > 0);
        // Far from the disc the cells stay coarse.
        let far = leaves
            .iter()
            .filter(|l| (tree.centre(**l) - DVec3::ZERO).length() > 11.0)
            .map(|l| l.level)
            .min();
        assert_eq!(far, Some(0));
    }

    #[test]
    fn kept_leaves_of_a_closed_surface_take_one_test_per_connected_set() {
        // A graded cylinder (thin and thick parts): the tests per set give what a test per
        // leaf gives, with far fewer tests.
        use crate::geom::winding_number::FastWindingNumber;
        use std::sync::atomic::{AtomicUsize, Ordering};
        let c = capped_cylinder(6.0, 30.0, 48, 12);
        let index = SurfaceIndex::new(&c);
        let fwn = FastWindingNumber::new(&index, 2.0);
        let t = local_thickness(&index);
        let mut tree = Octree::new(DVec3::new(-8.0, -8.0, -2.0), 2.0, [8, 8, 17], 3).unwrap();
        refine_by_thickness(&mut tree, &index, &t, 4.0);
        let leaves = tree.leaves();
        let touching = touching_leaves(&tree, &leaves, &index, &[]);
        let tests = AtomicUsize::new(0);
        let inside = |p: DVec3| {
            tests.fetch_add(1, Ordering::Relaxed);
            fwn.is_inside(p)
        };
        let each = kept_leaves(&tree, &leaves, &touching, false, inside);
        let per_leaf = tests.swap(0, Ordering::Relaxed);
        let sets = kept_leaves(&tree, &leaves, &touching, true, inside);
        let per_set = tests.load(Ordering::Relaxed);
        assert_eq!(each, sets);
        assert_eq!(per_leaf, touching.iter().filter(|&&t| !t).count());
        assert!(
            per_set >= 2 && per_set * 20 < per_leaf,
            "{per_set} of {per_leaf}"
        );
        let kept_inside = (0..leaves.len())
            .filter(|&i| sets[i] && !touching[i])
            .count();
        assert!(kept_inside > 0);
    }
}
