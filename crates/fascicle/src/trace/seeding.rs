//! Seed points of the fascicles: on the origin faces (by area, by flux, on the paper's grid)
//! or through the volume.
//!
//! - [`area_seeds`]: exactly `n` seeds, area-uniform, stratified along a Hilbert order of the
//!   origin faces ([`super::stratified`]): evenly spread, close to blue noise.
//! - [`flux_seeds`]: exactly `n` seeds with density proportional to the normal flux `g·n`
//!   through each origin face (the exact P1 flux of its tet), so every fascicle carries the
//!   same share of the flux: equal physiological cross-section per fascicle.
//! - [`grid_seeds`]: the regular `nx x ny` grid of the paper's pipeline over the bounding box
//!   of the origin in its mean plane (cell centres), keeping only the grid points whose
//!   projection along the plane normal falls on an origin face; the paper kept every grid
//!   point and let the ones outside the muscle fail.
//! - [`volume_seeds`]: exactly `n` points stratified in the tets by volume, each to be traced
//!   both ways (even coverage of the volume rather than of the origin).
//!
//! Surface seeds keep [`RIM_INSET`] mean edges from the border of the origin (where it meets
//! the free surface; never more than half the face's height over that edge: the border faces
//! are shrunk towards their inner corner), so that no
//! fascicle starts on the lateral wall: the mesh's wall is a chordal approximation of the
//! surface, and a line started at the rim meets its chords and slides inward along them
//! (0.03 mm on the cylinder phantom, with a kink). Surface seeds start just inside the
//! volume: moved along the inward face normal by 1e-4 of the height of the face's tet. All
//! seeding is deterministic: hashed jitter streams
//! ([`super::random`]), Hilbert orders with index tie-breaks.

use glam::DVec3;
use rayon::prelude::*;

use super::hilbert::hilbert_order;
use super::locate::Locator;
use super::stratified::{
    point_in_tet, point_in_triangle, stratified_allocation, tet_coordinates, triangle_coordinates,
};
use crate::error::{Error, Result};
use crate::field::Field;
use crate::geom::Label;
use crate::geom::{Aabb, Bvh};
use crate::options::OptionName;
use crate::volume::TetMesh;

/// Where a fascicle starts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Seed {
    /// The seed: on an origin face (surface seeds) or inside a tet (volume seeds). It is the
    /// first point of the fascicle for surface seeds.
    pub point: DVec3,
    /// Where the integration starts: `point` moved just inside (surface seeds) or `point`.
    pub start: DVec3,
    /// The tet containing `start`.
    pub tet: u32,
    /// True for a volume seed (traced upstream and downstream).
    pub interior: bool,
    /// Outward unit normal of the origin face of a surface seed (zero for volume seeds).
    pub normal: DVec3,
}

/// Fraction of the tet height over an origin face by which surface seeds move inward.
const INWARD_FRACTION: f64 = 1e-4;

/// Distance, in mean edge lengths, that surface seeds keep from the origin's border.
pub const RIM_INSET: f64 = 0.1;

/// An origin face ready for seeding.
#[derive(Debug, Clone, Copy)]
struct OriginFace {
    /// The face's nodes, in the order of `corners`.
    nodes: [u32; 3],
    corners: [DVec3; 3],
    tet: u32,
    /// Outward unit normal (away from the tet).
    normal: DVec3,
    area: f64,
    /// Height of the tet over the face.
    height: f64,
    /// Edge `k` (corners `k`, `k + 1`) lies on the origin's border: no other origin face
    /// shares it.
    border: [bool; 3],
}

impl OriginFace {
    /// `p` (in the face) moved away from each border edge by the homothety towards the
    /// opposite corner that takes the edge `inset` inside (at most half the face's height
    /// over it): the face maps into itself, stratified points stay apart and in their face,
    /// and every point ends at least that far from the edge (with two border edges, the
    /// second map keeps at least half of the first one's inset).
    fn inset_from_border(&self, mut p: DVec3, inset: f64) -> DVec3 {
        for k in (0..3).filter(|&k| self.border[k]) {
            let (a, b, o) = (
                self.corners[k],
                self.corners[(k + 1) % 3],
                self.corners[(k + 2) % 3],
            );
            let e = (b - a).normalize_or_zero();
            let height = ((o - a) - e * (o - a).dot(e)).length();
            if height <= 0.0 || !height.is_finite() {
                continue;
            }
            let shrink = 1.0 - inset.min(0.5 * height) / height;
            p = o + (p - o) * shrink;
        }
        p
    }
}

/// Marks the edges of `faces` that no other face of `faces` shares. O(n log n).
fn mark_border_edges(faces: &mut [OriginFace]) {
    let key = crate::geom::edges::undirected;
    let mut edges: Vec<((u32, u32), usize, usize)> = faces
        .iter()
        .enumerate()
        .flat_map(|(f, face)| {
            (0..3).map(move |k| (key(face.nodes[k], face.nodes[(k + 1) % 3]), f, k))
        })
        .collect();
    edges.sort_unstable();
    for run in edges.chunk_by(|x, y| x.0 == y.0) {
        if let [(_, f, k)] = run {
            faces[*f].border[*k] = true;
        }
    }
}

/// The origin faces that bound a tet, with outward normals checked against the tet.
fn origin_faces(locator: &Locator) -> Result<Vec<OriginFace>> {
    let mesh = locator.mesh;
    let mut out = Vec::new();
    for (f, &label) in mesh.face_label.iter().enumerate() {
        if label != Label::Origin {
            continue;
        }
        let Some(tet) = locator.face_tet(f) else {
            continue;
        };
        let corners = mesh.faces[f].map(|v| mesh.nodes[v as usize]);
        let [a, b, c] = corners;
        let cross = (b - a).cross(c - a);
        let area = 0.5 * cross.length();
        if area.is_nan() || area <= 0.0 {
            continue;
        }
        let tet_centroid = mesh.corners(tet as usize).iter().sum::<DVec3>() / 4.0;
        let mut normal = cross / (2.0 * area);
        if normal.dot(a - tet_centroid) < 0.0 {
            normal = -normal;
        }
        let height = 3.0 * mesh.tet_volume(tet as usize).abs() / area;
        out.push(OriginFace {
            nodes: mesh.faces[f],
            border: [false; 3],
            corners,
            tet,
            normal,
            area,
            height,
        });
    }
    mark_border_edges(&mut out);
    if out.is_empty() {
        return Err(Error::input(format!(
            "the mesh has no origin faces to seed fascicles on: label the origin attachment \
             when meshing ({} such as top)",
            OptionName::Origin
        )));
    }
    Ok(out)
}

/// The surface seed at `point` on `face`: its start just inside, located from the face's tet.
fn surface_seed(locator: &Locator, face: &OriginFace, point: DVec3) -> Seed {
    let inward = face.normal * (-INWARD_FRACTION * face.height);
    let centroid = face.corners.iter().sum::<DVec3>() / 3.0;
    for towards_centre in [0.0, 0.01, 0.5, 1.0] {
        let start = point.lerp(centroid, towards_centre) + inward;
        let hit = locator.locate(start, face.tet);
        if hit.inside {
            return Seed {
                point,
                start,
                tet: hit.tet,
                interior: false,
                normal: face.normal,
            };
        }
    }
    Seed {
        point,
        start: point,
        tet: face.tet,
        interior: false,
        normal: face.normal,
    }
}

/// Exactly `n` stratified seeds over `faces` with the given weights (see the module docs).
fn weighted_surface_seeds(
    locator: &Locator,
    faces: &[OriginFace],
    weights: &[f64],
    n: usize,
    stream: u64,
) -> Vec<Seed> {
    let centroids: Vec<DVec3> = faces
        .iter()
        .map(|f| f.corners.iter().sum::<DVec3>() / 3.0)
        .collect();
    let order = hilbert_order(&centroids);
    let inset = RIM_INSET * locator.edge_length();
    stratified_allocation(weights, &order, n, stream)
        .iter()
        .enumerate()
        .map(|(i, sample)| {
            let face = &faces[sample.element as usize];
            let (r, v) = triangle_coordinates(sample, i as u64);
            let [a, b, c] = face.corners;
            let point = face.inset_from_border(point_in_triangle(a, b, c, r, v), inset);
            surface_seed(locator, face, point)
        })
        .collect()
}

/// Exactly `n` area-uniform stratified seeds on the origin faces, jittered by `stream`.
/// Errors when the mesh has no origin faces. O(n + faces log faces).
pub fn area_seeds(locator: &Locator, n: usize, stream: u64) -> Result<Vec<Seed>> {
    let faces = origin_faces(locator)?;
    let weights: Vec<f64> = faces.iter().map(|f| f.area).collect();
    Ok(weighted_surface_seeds(locator, &faces, &weights, n, stream))
}

/// The flux `g·n` (per unit area, outward) through an origin face: the exact P1 gradient of
/// its tet when the field has cell gradients, else the mean recovered gradient of its tet's
/// corners.
fn face_flux_density(field: &Field, face: &OriginFace) -> f64 {
    let t = face.tet as usize;
    let g = match field.cell_gradient.get(t) {
        Some(&g) if field.cell_gradient.len() == field.mesh.tets.len() => g,
        _ => {
            field.mesh.tets[t]
                .iter()
                .map(|&v| field.gradient[v as usize])
                .sum::<DVec3>()
                / 4.0
        }
    };
    g.dot(face.normal)
}

/// Exactly `n` seeds on the origin faces with density proportional to the flux through each
/// face, jittered by `stream`. Errors when there are no origin faces or no flux enters
/// through them. O(n + faces log faces).
pub fn flux_seeds(field: &Field, locator: &Locator, n: usize, stream: u64) -> Result<Vec<Seed>> {
    if field.gradient.len() != field.mesh.nodes.len()
        || locator.mesh.tets.len() != field.mesh.tets.len()
    {
        return Err(Error::input(
            "flux seeding needs one gradient per node of the field's own mesh",
        ));
    }
    let faces = origin_faces(locator)?;
    let weights: Vec<f64> = faces
        .iter()
        .map(|f| f.area * face_flux_density(field, f).max(0.0))
        .collect();
    let total: f64 = weights.iter().sum();
    if total.is_nan() || total <= 0.0 || !total.is_finite() {
        return Err(Error::input(format!(
            "no flux enters the volume through the origin faces (the potential does not fall \
             away from the origin): flux seeding is impossible; use {} area",
            OptionName::Seeding
        )));
    }
    Ok(weighted_surface_seeds(locator, &faces, &weights, n, stream))
}

/// Unit vectors `(e1, e2, n)` of the origin's mean plane: `n` the area-weighted mean outward
/// normal, `e1` the projection of the x axis (of the y axis when `n` is close to x).
fn origin_frame(faces: &[OriginFace]) -> (DVec3, DVec3, DVec3) {
    let mean: DVec3 = faces.iter().map(|f| f.normal * f.area).sum();
    let n = if mean.length() > 1e-12 * faces.iter().map(|f| f.area).sum::<f64>() {
        mean.normalize()
    } else {
        DVec3::Z
    };
    let axis = if n.x.abs() > 0.9 { DVec3::Y } else { DVec3::X };
    let e1 = (axis - n * axis.dot(n)).normalize();
    (e1, n.cross(e1), n)
}

/// The paper's grid: `nx x ny` cell-centred points over the bounding box of the origin in
/// its mean plane, projected along the plane normal onto the origin faces; points whose
/// projection misses the origin are dropped. Returns the kept seeds in grid order (x
/// fastest). A folded origin (two faces over one grid point) takes the lower face index.
/// O(nx ny log faces).
pub fn grid_seeds(locator: &Locator, nx: usize, ny: usize) -> Result<Vec<Seed>> {
    let faces = origin_faces(locator)?;
    let (e1, e2, _) = origin_frame(&faces);
    let flat = |p: DVec3| DVec3::new(p.dot(e1), p.dot(e2), 0.0);
    let projected: Vec<[DVec3; 3]> = faces.iter().map(|f| f.corners.map(flat)).collect();
    let boxes: Vec<Aabb> = projected.iter().map(Aabb::from_points).collect();
    let bounds = boxes.iter().fold(Aabb::empty(), |a, b| a.union(*b));
    let bvh = Bvh::build(&boxes);
    let ext = bounds.extent();
    let mut seeds = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            let q = bounds.min
                + DVec3::new(
                    ext.x * (i as f64 + 0.5) / nx as f64,
                    ext.y * (j as f64 + 0.5) / ny as f64,
                    0.0,
                );
            let mut hit: Option<(u32, [f64; 3])> = None;
            bvh.for_each_overlapping(&Aabb { min: q, max: q }, |f| {
                if hit.is_some_and(|(g, _)| g < f) {
                    return;
                }
                if let Some(b) = barycentric_2d(&projected[f as usize], q) {
                    hit = Some((f, b));
                }
            });
            if let Some((f, b)) = hit {
                let face = &faces[f as usize];
                let [a, bb, c] = face.corners;
                let point = a * b[0] + bb * b[1] + c * b[2];
                seeds.push(surface_seed(locator, face, point));
            }
        }
    }
    Ok(seeds)
}

/// Barycentric coordinates of `q` in the triangle `t` (x, y only) when it lies inside.
fn barycentric_2d(t: &[DVec3; 3], q: DVec3) -> Option<[f64; 3]> {
    let [a, b, c] = *t;
    let det = (b.x - a.x) * (c.y - a.y) - (c.x - a.x) * (b.y - a.y);
    let scale = (b - a).length_squared().max((c - a).length_squared());
    if det.is_nan() || det.abs() <= 1e-12 * scale {
        return None;
    }
    let l1 = ((q.x - a.x) * (c.y - a.y) - (c.x - a.x) * (q.y - a.y)) / det;
    let l2 = ((b.x - a.x) * (q.y - a.y) - (q.x - a.x) * (b.y - a.y)) / det;
    let l0 = 1.0 - l1 - l2;
    let tol = -1e-12;
    (l0 >= tol && l1 >= tol && l2 >= tol).then_some([l0, l1, l2])
}

/// Exactly `n` points stratified in the tets by volume, jittered by `stream`, each with its
/// tet. The mesh must be valid ([`TetMesh::validate`]). O(n + tets log tets).
pub fn volume_samples(mesh: &TetMesh, n: usize, stream: u64) -> Vec<(DVec3, u32)> {
    let centroids: Vec<DVec3> = (0..mesh.tets.len())
        .into_par_iter()
        .map(|t| mesh.corners(t).iter().sum::<DVec3>() / 4.0)
        .collect();
    let volumes: Vec<f64> = (0..mesh.tets.len())
        .into_par_iter()
        .map(|t| mesh.tet_volume(t))
        .collect();
    let order = hilbert_order(&centroids);
    stratified_allocation(&volumes, &order, n, stream)
        .iter()
        .enumerate()
        .map(|(i, sample)| {
            let t = sample.element;
            let (r, v, w) = tet_coordinates(sample, i as u64);
            (point_in_tet(mesh.corners(t as usize), r, v, w), t)
        })
        .collect()
}

/// Exactly `n` volume seeds (see [`volume_samples`]), jittered by `stream`.
pub fn volume_seeds(locator: &Locator, n: usize, stream: u64) -> Vec<Seed> {
    volume_samples(locator.mesh, n, stream)
        .into_iter()
        .map(|(point, tet)| Seed {
            point,
            start: point,
            tet,
            interior: true,
            normal: DVec3::ZERO,
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trace::analytic::{field_from_function, linear_box};
    use crate::volume::structured::box_mesh;

    fn on_origin(mesh: &TetMesh, p: DVec3) -> bool {
        mesh.faces.iter().zip(&mesh.face_label).any(|(f, &l)| {
            if l != Label::Origin {
                return false;
            }
            let [a, b, c] = f.map(|v| mesh.nodes[v as usize]);
            let (q, _) = crate::geom::triangle::closest_point(p, a, b, c);
            q.distance(p) < 1e-9
        })
    }

    #[test]
    fn area_seeding_gives_exactly_n_seeds_all_on_the_origin() {
        let f = linear_box(DVec3::new(20.0, 10.0, 30.0), [6, 3, 4]);
        let loc = Locator::new(&f.mesh).unwrap();
        for n in [1, 7, 100, 1000] {
            let seeds = area_seeds(&loc, n, 1).unwrap();
            assert_eq!(seeds.len(), n);
            for s in &seeds {
                assert!(on_origin(&f.mesh, s.point), "{:?}", s.point);
                assert!((s.point.z - 30.0).abs() < 1e-12);
                assert!(s.start.z < 30.0 && s.start.z > 30.0 - 1e-2);
                let b = loc.barycentric(s.tet, s.start);
                assert!(b.iter().all(|&x| x >= -1e-12));
            }
        }
    }

    #[test]
    fn area_seeds_are_evenly_spread() {
        // 400 seeds on a 20 x 10 top face: each of the 8 x 4 blocks of 2.5 x 2.5 expects 12.5.
        let f = linear_box(DVec3::new(20.0, 10.0, 30.0), [8, 4, 3]);
        let loc = Locator::new(&f.mesh).unwrap();
        let seeds = area_seeds(&loc, 400, 3).unwrap();
        let mut blocks = [0usize; 32];
        for s in &seeds {
            let i = ((s.point.x / 2.5) as usize).min(7);
            let j = ((s.point.y / 2.5) as usize).min(3);
            blocks[i + 8 * j] += 1;
        }
        assert!(blocks.iter().all(|&b| (11..=14).contains(&b)), "{blocks:?}");
        // Nearest-neighbour distances: no clumps (a random set would have many tiny ones).
        let min_d = seeds
            .iter()
            .enumerate()
            .map(|(i, a)| {
                seeds
                    .iter()
                    .enumerate()
                    .filter(|(j, _)| *j != i)
                    .map(|(_, b)| a.point.distance(b.point))
                    .fold(f64::INFINITY, f64::min)
            })
            .fold(f64::INFINITY, f64::min);
        assert!(min_d > 0.05, "{min_d}");
    }

    #[test]
    fn flux_seeding_density_follows_the_flux() {
        // u = z (1 + x / 20) / 30 on [0,20]x[0,10]x[0,30]: the flux through the top grows
        // linearly in x; the left half x < 10 carries 12.5 / 30 of it.
        let mesh = box_mesh(DVec3::ZERO, DVec3::new(20.0, 10.0, 30.0), [8, 4, 3], |c| {
            if c.z > 30.0 - 1e-9 {
                Label::Origin
            } else if c.z < 1e-9 {
                Label::Insertion
            } else {
                Label::Free
            }
        });
        let f = field_from_function(
            mesh,
            |p| p.z * (1.0 + p.x / 20.0) / 30.0,
            |p| DVec3::new(p.z / 600.0, 0.0, (1.0 + p.x / 20.0) / 30.0),
        );
        let loc = Locator::new(&f.mesh).unwrap();
        let n = 800;
        let seeds = flux_seeds(&f, &loc, n, 5).unwrap();
        assert_eq!(seeds.len(), n);
        assert!(seeds.iter().all(|s| on_origin(&f.mesh, s.point)));
        let left = seeds.iter().filter(|s| s.point.x < 10.0).count();
        assert!((left as f64 - 800.0 * 12.5 / 30.0).abs() <= 4.0, "{left}");
        // Per face: the count is within 2 of the face's share of the discrete P1 flux.
        let faces = origin_faces(&loc).unwrap();
        let flux: Vec<f64> = faces
            .iter()
            .map(|fc| fc.area * face_flux_density(&f, fc))
            .collect();
        let total: f64 = flux.iter().sum();
        let mut counts = vec![0usize; faces.len()];
        for s in &seeds {
            let k = faces
                .iter()
                .position(|fc| {
                    let [a, b, c] = fc.corners;
                    crate::geom::triangle::closest_point(s.point, a, b, c)
                        .0
                        .distance(s.point)
                        < 1e-9
                })
                .unwrap();
            counts[k] += 1;
        }
        for (c, w) in counts.iter().zip(&flux) {
            let expected = n as f64 * w / total;
            assert!((*c as f64 - expected).abs() < 2.0, "{c} vs {expected}");
        }
        let right_flux: f64 = faces
            .iter()
            .zip(&flux)
            .filter(|(fc, _)| fc.corners.iter().all(|p| p.x >= 10.0))
            .map(|(_, w)| w)
            .sum();
        assert!(right_flux > 1.3 * (total - right_flux));
    }

    /// The linear field `z / 30` on a box of height 30 from the origin to `size`: the origin
    /// the top faces whose centre passes `on_origin`, the insertion the bottom.
    fn part_origin_box(size: DVec3, cells: [usize; 3], on_origin: impl Fn(DVec3) -> bool) -> Field {
        let mesh = box_mesh(DVec3::ZERO, size, cells, |c| {
            if c.z > 30.0 - 1e-9 && on_origin(c) {
                Label::Origin
            } else if c.z < 1e-9 {
                Label::Insertion
            } else {
                Label::Free
            }
        });
        field_from_function(mesh, |p| p.z / 30.0, |_| DVec3::Z / 30.0)
    }

    #[test]
    fn grid_seeding_keeps_only_points_on_the_origin() {
        // Origin: only the top faces with x < 10 of a 20 x 10 top.
        let f = part_origin_box(DVec3::new(20.0, 10.0, 30.0), [8, 4, 3], |c| c.x < 10.0);
        let loc = Locator::new(&f.mesh).unwrap();
        let seeds = grid_seeds(&loc, 10, 5).unwrap();
        // The grid spans the origin's box [0,10]x[0,10]: all 50 points fall on it.
        assert_eq!(seeds.len(), 50);
        assert!(seeds.iter().all(|s| on_origin(&f.mesh, s.point)));
        assert!((seeds[0].point - DVec3::new(0.5, 1.0, 30.0)).length() < 1e-12);
        // An L-shaped origin: drop the quarter x > 5, y > 5 from the origin.
        let f = part_origin_box(DVec3::new(10.0, 10.0, 30.0), [4, 4, 3], |c| {
            !(c.x > 5.0 && c.y > 5.0)
        });
        let loc = Locator::new(&f.mesh).unwrap();
        let seeds = grid_seeds(&loc, 8, 8).unwrap();
        assert_eq!(seeds.len(), 48);
        assert!(seeds.iter().all(|s| on_origin(&f.mesh, s.point)));
        assert!(seeds.iter().all(|s| !(s.point.x > 5.0 && s.point.y > 5.0)));
    }

    #[test]
    fn volume_samples_are_inside_and_spread_by_volume() {
        let f = linear_box(DVec3::new(10.0, 10.0, 40.0), [2, 2, 8]);
        let loc = Locator::new(&f.mesh).unwrap();
        let seeds = volume_seeds(&loc, 1000, 2);
        assert_eq!(seeds.len(), 1000);
        let mut slabs = [0usize; 4];
        for s in &seeds {
            let b = loc.barycentric(s.tet, s.point);
            assert!(b.iter().all(|&x| x >= -1e-12));
            slabs[((s.point.z / 10.0) as usize).min(3)] += 1;
        }
        assert!(slabs.iter().all(|&c| (245..=255).contains(&c)), "{slabs:?}");
    }

    #[test]
    fn seeding_without_origin_or_flux_is_an_error() {
        let mesh = box_mesh(DVec3::ZERO, DVec3::ONE, [2, 2, 2], |_| Label::Free);
        let f = field_from_function(mesh, |p| p.z, |_| DVec3::Z);
        let loc = Locator::new(&f.mesh).unwrap();
        let msg = area_seeds(&loc, 10, 0).unwrap_err().to_string();
        assert!(msg.contains("no origin faces"), "{msg}");
        let f = linear_box(DVec3::ONE, [2, 2, 2]);
        let mut reversed = f.clone();
        for g in &mut reversed.cell_gradient {
            *g = -*g;
        }
        let loc = Locator::new(&reversed.mesh).unwrap();
        let msg = flux_seeds(&reversed, &loc, 10, 0).unwrap_err().to_string();
        assert!(msg.contains("no flux"), "{msg}");
    }

    #[test]
    fn seeding_is_deterministic() {
        let f = linear_box(DVec3::new(20.0, 10.0, 30.0), [6, 3, 4]);
        let loc = Locator::new(&f.mesh).unwrap();
        assert_eq!(
            area_seeds(&loc, 50, 4).unwrap(),
            area_seeds(&loc, 50, 4).unwrap()
        );
        assert_ne!(
            area_seeds(&loc, 50, 4).unwrap(),
            area_seeds(&loc, 50, 5).unwrap()
        );
    }
}
