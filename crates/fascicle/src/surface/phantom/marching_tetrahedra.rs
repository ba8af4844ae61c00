//! Watertight polygonisation of an implicit solid clipped by a box whose faces carry the caps.
//!
//! The solid is `{f < 0} ∩ box`. The box is divided into a grid of near-cubic cells whose outer
//! planes are exactly the box faces, each cell into the six tetrahedra of its Kuhn (Freudenthal)
//! subdivision, which is conforming across cells. Marching tetrahedra (Doi & Koide 1991) has no
//! ambiguous case: in every tetrahedron the linear interpolant of `f` vanishes on one planar
//! triangle or quadrilateral, and neighbouring tetrahedra share the crossing points of their
//! common edges, so the lateral surface is a manifold whose only boundary is the set of
//! contour loops on the box faces. Those loops are then filled flat by [`super::cap`].
//!
//! Steps, all deterministic:
//! 1. Grid values are pushed away from zero by at least `SNAP * h`, so no crossing point lands
//!    within a fraction of a cell of a grid vertex (which would create needle triangles); the
//!    surface moves by at most that much and is restored by step 3.
//! 2. Marching tetrahedra, layer by layer in z (memory O(cells of one layer + output)).
//! 3. Every vertex is projected onto `f = 0` by Newton steps along the gradient; rim vertices
//!    (on a box face) move only within their face.
//! 4. Tangential relaxation: a few Jacobi sweeps move each vertex towards the mean of its
//!    neighbours within the surface (along the rim for rim vertices), each followed by a
//!    projection; this evens out the triangle shapes of the Kuhn pattern.
//! 5. The rim loops are filled as caps.
//! 6. Safety net: the result is checked exactly (folded triangles, intersecting pairs, crossed
//!    rims) and offending vertices return to their marching positions, for which the surface
//!    is embedded by construction (see `repair`).
//!
//! O(N) for N grid cells, plus O(n log n) for the n output triangles (the exact check); steps
//! 1, 3, 4 and 6 run in parallel.

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

use glam::DVec3;
use rayon::prelude::*;

use super::cap::fill_planar_loops;
use super::implicit::{gradient, Field};
use super::{empty_phantom_mesh, push, AttachmentPlane};
use crate::error::{Error, Result};
use crate::geom::kuhn::KUHN;
use crate::surface::inspect::self_intersecting_pairs;
use crate::surface::topology::{boundary_loops, EdgeMap};
use crate::surface::{Label, TriMesh};

/// Grid cell size per target edge length: marching tetrahedra cut a cell into several
/// triangles, so cells this much larger than the target edge give edges of about that length.
pub const CELL_PER_EDGE: f64 = 1.8;
/// Grid values closer to zero than `SNAP` cells are pushed to `±SNAP` cells.
const SNAP: f64 = 0.2;
/// Newton steps of each projection.
const NEWTON_STEPS: usize = 6;
/// Sweeps of tangential relaxation.
const RELAX_SWEEPS: usize = 4;
/// Fraction of the way to the neighbours' mean moved per sweep.
const RELAX_STEP: f64 = 0.5;

/// An implicit solid clipped by an axis-aligned box; every cap plane is a face of the box, and
/// the solid must not reach the other faces.
pub struct ClippedSolid<'a> {
    /// Negative inside, about the signed distance near the surface (mm).
    pub field: &'a dyn Field,
    /// Lower corner of the clipping box.
    pub min: DVec3,
    /// Upper corner of the clipping box.
    pub max: DVec3,
    /// The attachment planes; each must be a face of the box.
    pub caps: &'a [AttachmentPlane],
}

/// Polygonises the solid with target edge length `h` (mm): a closed, outward surface whose
/// cap triangles carry their planes' labels and lie exactly in them. The grid cells measure
/// [`CELL_PER_EDGE`]` * h`.
pub fn polygonise(solid: &ClippedSolid, h: f64) -> Result<TriMesh> {
    polygonise_graded(solid, h, &[])
}

/// [`polygonise`] on a grid that is finer inside the `fine` boxes (their `h` a target edge
/// length too), for thin parts such as tendons.
pub fn polygonise_graded(solid: &ClippedSolid, h: f64, fine: &[FineBox]) -> Result<TriMesh> {
    let cells: Vec<FineBox> = fine
        .iter()
        .map(|b| FineBox {
            h: CELL_PER_EDGE * b.h,
            ..*b
        })
        .collect();
    let grid = Grid::graded(solid.min, solid.max, CELL_PER_EDGE * h, &cells)?;
    let h = cells.iter().map(|b| b.h / CELL_PER_EDGE).fold(h, f64::min);
    for cap in solid.caps {
        let face = if cap.outward > 0.0 {
            solid.max[cap.axis]
        } else {
            solid.min[cap.axis]
        };
        if face != cap.coordinate {
            return Err(Error::input(format!(
                "phantom cap plane {} = {} is not a face of its box",
                AXIS_NAMES[cap.axis], cap.coordinate
            )));
        }
    }
    let (raw, lateral) = march(solid.field, &grid);
    let caps = cap_loops(solid.caps, &raw, &lateral)?;
    let rim = rim_axes(&raw, &grid);
    let eps = 1e-4 * h;
    let mut smooth = raw.clone();
    project_all(solid.field, &mut smooth, &rim, &grid, eps);
    relax(solid.field, &mut smooth, &lateral, &rim, &grid, eps);
    repair(&raw, smooth, &lateral, &caps, h)
}

const AXIS_NAMES: [&str; 3] = ["x", "y", "z"];

/// The rim loops lying on one cap plane.
type CapLoops<'a> = (&'a AttachmentPlane, Vec<Vec<u32>>);

/// Rounds of [`repair`] before falling back to the marching positions everywhere.
const REPAIR_ROUNDS: usize = 8;

/// The rim loops of the lateral surface on each cap plane. Every loop must lie on a cap.
fn cap_loops<'a>(
    caps: &'a [AttachmentPlane],
    vertices: &[DVec3],
    lateral: &[[u32; 3]],
) -> Result<Vec<CapLoops<'a>>> {
    let loops = boundary_loops(&EdgeMap::new(lateral));
    let on = |cap: &AttachmentPlane, l: &[u32]| {
        l.iter()
            .all(|&v| vertices[v as usize][cap.axis] == cap.coordinate)
    };
    if loops
        .iter()
        .any(|l| !l.closed || !caps.iter().any(|c| on(c, &l.vertices)))
    {
        return Err(Error::input(
            "phantom: the solid reaches a face of its box that is not a cap",
        ));
    }
    caps.iter()
        .map(|cap| {
            let mine: Vec<Vec<u32>> = loops
                .iter()
                .filter(|l| on(cap, &l.vertices))
                .map(|l| l.vertices.clone())
                .collect();
            if mine.is_empty() {
                Err(Error::input(format!(
                    "phantom: the solid does not reach its cap plane {} = {}; raise the resolution",
                    AXIS_NAMES[cap.axis], cap.coordinate
                )))
            } else {
                Ok((cap, mine))
            }
        })
        .collect()
}

/// The lateral surface at `positions` with its caps filled.
fn assemble(
    positions: &[DVec3],
    lateral: &[[u32; 3]],
    caps: &[CapLoops],
    h: f64,
) -> std::result::Result<TriMesh, usize> {
    let mut mesh = empty_phantom_mesh();
    mesh.vertices = positions.to_vec();
    push(&mut mesh, lateral, Label::Free);
    for (i, (cap, loops)) in caps.iter().enumerate() {
        let tris = fill_planar_loops(&mut mesh.vertices, loops, cap, h).map_err(|_| i)?;
        push(&mut mesh, &tris, cap.label);
    }
    Ok(mesh)
}

/// Makes the smoothed surface safe. The marching surface (`raw`) is embedded by construction:
/// it is the zero set of the piecewise-linear interpolant, closed by that interpolant's
/// contours on the box faces. Projection and relaxation can fold or cross triangles where the
/// grid is coarse for the shape, so the smoothed mesh is checked exactly — lateral triangles
/// whose normal turned against the marching normal, pairs of intersecting triangles, caps
/// whose rim became self-crossing — and the vertices involved, with one ring of neighbours,
/// return to their marching positions; repeat until clean, or fall back to `raw` entirely.
fn repair(
    raw: &[DVec3],
    mut positions: Vec<DVec3>,
    lateral: &[[u32; 3]],
    caps: &[CapLoops],
    h: f64,
) -> Result<TriMesh> {
    let raw_normals: Vec<DVec3> = lateral.iter().map(|t| normal(raw, t)).collect();
    let neighbours = neighbour_lists(lateral, raw.len(), &vec![None; raw.len()]);
    for round in 0..=REPAIR_ROUNDS {
        if round == REPAIR_ROUNDS {
            positions = raw.to_vec();
        }
        let mut bad: Vec<u32> = Vec::new();
        match assemble(&positions, lateral, caps, h) {
            Err(cap) => bad.extend(caps[cap].1.iter().flatten()),
            Ok(mesh) => {
                for (t, tri) in lateral.iter().enumerate() {
                    if normal(&mesh.vertices, tri).dot(raw_normals[t]) <= 0.0 {
                        bad.extend(tri);
                    }
                }
                for (a, b) in self_intersecting_pairs(&mesh)? {
                    for t in [a, b] {
                        bad.extend(
                            mesh.triangles[t as usize]
                                .iter()
                                .filter(|&&v| (v as usize) < raw.len()),
                        );
                    }
                }
                if bad.is_empty() {
                    return Ok(mesh);
                }
            }
        }
        for &v in &bad {
            positions[v as usize] = raw[v as usize];
            for &u in &neighbours[v as usize] {
                positions[u as usize] = raw[u as usize];
            }
        }
    }
    Err(Error::input(
        "phantom: the polygonised surface is not embedded (internal error)",
    ))
}

fn normal(positions: &[DVec3], t: &[u32; 3]) -> DVec3 {
    let [a, b, c] = t.map(|v| positions[v as usize]);
    (b - a).cross(c - a)
}

/// The lattice: `n[k] + 1` planes per axis, the outer ones exactly on the box faces; evenly
/// spaced, or closer together inside [`FineBox`]es.
struct Grid {
    min: DVec3,
    max: DVec3,
    n: [usize; 3],
    /// The plane coordinates per axis, increasing, from `min` to `max` exactly.
    planes: [Vec<f64>; 3],
    /// The coarsest spacing.
    h: f64,
}

/// A box inside which the grid spacing is at most `h` (the planes grade back to the coarse
/// spacing outside, growing by [`GROWTH`] of the distance).
#[derive(Debug, Clone, Copy)]
pub struct FineBox {
    pub min: DVec3,
    pub max: DVec3,
    pub h: f64,
}

/// How fast the spacing of a graded grid grows with the distance from a fine box.
const GROWTH: f64 = 0.3;

impl Grid {
    fn graded(min: DVec3, max: DVec3, h: f64, fine: &[FineBox]) -> Result<Self> {
        let size = max - min;
        if !h.is_finite() || h <= 0.0 || !size.is_finite() || size.min_element() <= 0.0 {
            return Err(Error::input("phantom: empty box or edge length"));
        }
        if fine.iter().any(|b| !(b.h.is_finite() && b.h > 0.0)) {
            return Err(Error::input("phantom: a fine box without a spacing"));
        }
        let planes = [0, 1, 2].map(|k| {
            if fine.is_empty() {
                uniform_planes(min[k], max[k], h)
            } else {
                graded_planes(min[k], max[k], h, fine, k)
            }
        });
        let cells: f64 = planes.iter().map(|p| (p.len() - 1) as f64).product();
        if cells > (1u64 << 31) as f64 {
            return Err(Error::Limit(format!(
                "phantom grid of {cells} cells is too large; lower the resolution"
            )));
        }
        let n = [0, 1, 2].map(|k| planes[k].len() - 1);
        Ok(Grid {
            min,
            max,
            n,
            planes,
            h,
        })
    }

    /// Coordinate of lattice plane `i` on `axis`, exact at both ends.
    fn coordinate(&self, axis: usize, i: usize) -> f64 {
        self.planes[axis][i]
    }

    /// The smallest spacing next to plane `i` on `axis`.
    fn spacing_at(&self, axis: usize, i: usize) -> f64 {
        let p = &self.planes[axis];
        let before = if i > 0 {
            p[i] - p[i - 1]
        } else {
            f64::INFINITY
        };
        let after = if i + 1 < p.len() {
            p[i + 1] - p[i]
        } else {
            f64::INFINITY
        };
        before.min(after)
    }

    fn point(&self, i: usize, j: usize, k: usize) -> DVec3 {
        DVec3::new(
            self.coordinate(0, i),
            self.coordinate(1, j),
            self.coordinate(2, k),
        )
    }

    fn index(&self, i: usize, j: usize, k: usize) -> u64 {
        (i + (self.n[0] + 1) * (j + (self.n[1] + 1) * k)) as u64
    }

    /// The snapped field values on lattice plane `k`, row-major in (j, i); each is pushed away
    /// from zero by [`SNAP`] of the coarse cell, or where the grid is finer, of the smallest
    /// spacing at its vertex.
    fn layer(&self, field: &dyn Field, k: usize) -> Vec<f64> {
        let nx = self.n[0] + 1;
        let hz = self.spacing_at(2, k);
        let coarse = (0..3)
            .map(|a| {
                let p = &self.planes[a];
                p.windows(2).map(|w| w[1] - w[0]).fold(0.0, f64::max)
            })
            .fold(f64::INFINITY, f64::min);
        (0..(self.n[1] + 1) * nx)
            .into_par_iter()
            .map(|ji| {
                let (i, j) = (ji % nx, ji / nx);
                let local = hz.min(self.spacing_at(0, i)).min(self.spacing_at(1, j));
                let snap = SNAP
                    * if local >= 0.999 * coarse {
                        self.h
                    } else {
                        local
                    };
                let f = field.value(self.point(i, j, k));
                if f.abs() >= snap {
                    f
                } else if f < 0.0 {
                    -snap
                } else {
                    snap
                }
            })
            .collect()
    }
}

/// `ceil(size / h)` (at least 2) even planes from `lo` to `hi`, the last exactly `hi`.
fn uniform_planes(lo: f64, hi: f64, h: f64) -> Vec<f64> {
    let n = ((hi - lo) / h).ceil().max(2.0) as usize;
    let step = (hi - lo) / n as f64;
    (0..=n)
        .map(|i| if i == n { hi } else { lo + i as f64 * step })
        .collect()
}

/// Planes from `lo` to `hi` on `axis` whose spacing is the coarse `h`, or less near the fine
/// boxes: at `x` it is the smallest of `h` and `b.h + GROWTH * distance(x, b)` over the boxes
/// `b` (their extent on this axis); the last gap is merged when it would be under half a step.
fn graded_planes(lo: f64, hi: f64, h: f64, fine: &[FineBox], axis: usize) -> Vec<f64> {
    let spacing = |x: f64| {
        fine.iter()
            .map(|b| {
                let d = (b.min[axis] - x).max(x - b.max[axis]).max(0.0);
                b.h + GROWTH * d
            })
            .fold(h, f64::min)
    };
    let mut planes = vec![lo];
    let mut x = lo;
    loop {
        let step = spacing(x).min(spacing(x + 0.5 * spacing(x)));
        if hi - x <= 1.5 * step {
            if hi - x > step {
                planes.push(0.5 * (x + hi));
            }
            planes.push(hi);
            return planes;
        }
        x += step;
        planes.push(x);
    }
}

/// A fast hasher for lattice-edge keys (SplitMix64's finaliser); lookups only, so iteration
/// order never matters.
#[derive(Default)]
struct EdgeKeyHasher(u64);

impl Hasher for EdgeKeyHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(self.0 ^ b as u64);
        }
    }
    fn write_u64(&mut self, x: u64) {
        let mut z = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        self.0 = z ^ (z >> 31);
    }
}

type EdgeVertices = HashMap<u64, u32, BuildHasherDefault<EdgeKeyHasher>>;

/// Marching tetrahedra over the whole grid: vertices (on lattice edges) and outward triangles.
fn march(field: &dyn Field, grid: &Grid) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let [nx, ny, nz] = grid.n;
    let mut vertices = Vec::new();
    let mut triangles = Vec::new();
    let mut edge_vertex = EdgeVertices::default();
    let mut below = grid.layer(field, 0);
    for k in 0..nz {
        let above = grid.layer(field, k + 1);
        for j in 0..ny {
            for i in 0..nx {
                let corner = |c: usize| (i + (c & 1), j + ((c >> 1) & 1), c >> 2);
                let value = |c: usize| {
                    let (ci, cj, dk) = corner(c);
                    let layer = if dk == 0 { &below } else { &above };
                    layer[ci + (nx + 1) * cj]
                };
                let values: [f64; 8] = std::array::from_fn(value);
                let inside = values.iter().filter(|&&f| f < 0.0).count();
                if inside == 0 || inside == 8 {
                    continue;
                }
                let position = |c: usize| {
                    let (ci, cj, dk) = corner(c);
                    grid.point(ci, cj, k + dk)
                };
                let key = |c: usize| {
                    let (ci, cj, dk) = corner(c);
                    grid.index(ci, cj, k + dk)
                };
                let mut cube = Cube {
                    values,
                    positions: std::array::from_fn(position),
                    keys: std::array::from_fn(key),
                    vertices: &mut vertices,
                    edge_vertex: &mut edge_vertex,
                    triangles: &mut triangles,
                };
                for tet in KUHN {
                    cube.tetrahedron(tet);
                }
            }
        }
        below = above;
    }
    (vertices, triangles)
}

/// One grid cell being polygonised.
struct Cube<'a> {
    values: [f64; 8],
    positions: [DVec3; 8],
    /// Lattice index of each corner.
    keys: [u64; 8],
    vertices: &'a mut Vec<DVec3>,
    edge_vertex: &'a mut EdgeVertices,
    triangles: &'a mut Vec<[u32; 3]>,
}

impl Cube<'_> {
    /// The vertex where the lattice edge between corners `a` and `b` crosses zero. The corners
    /// of a Kuhn tetrahedron form a chain of bit subsets, so one contains the other; the edge is
    /// keyed and interpolated from its lower end, identically in every cell that shares it.
    fn crossing(&mut self, a: usize, b: usize) -> u32 {
        let (lo, hi) = if a & b == a { (a, b) } else { (b, a) };
        let key = self.keys[lo] * 8 + (lo ^ hi) as u64;
        let (fl, fh) = (self.values[lo], self.values[hi]);
        let (pl, ph) = (self.positions[lo], self.positions[hi]);
        let vertices = &mut *self.vertices;
        *self.edge_vertex.entry(key).or_insert_with(|| {
            let t = fl / (fl - fh);
            vertices.push(pl + t * (ph - pl));
            (vertices.len() - 1) as u32
        })
    }

    fn tetrahedron(&mut self, tet: [usize; 4]) {
        let (ins, outs): (Vec<usize>, Vec<usize>) =
            tet.iter().partition(|&&c| self.values[c] < 0.0);
        if ins.is_empty() || outs.is_empty() {
            return;
        }
        let mean =
            |cs: &[usize]| cs.iter().map(|&c| self.positions[c]).sum::<DVec3>() / cs.len() as f64;
        // The level set is planar in a tet and its normal is the interpolant's gradient, which
        // points from the inside corners' centroid towards the outside corners' one.
        let outward = mean(&outs) - mean(&ins);
        match (ins.len(), outs.len()) {
            (1, 3) => {
                let p = outs
                    .iter()
                    .map(|&o| self.crossing(ins[0], o))
                    .collect::<Vec<_>>();
                self.emit([p[0], p[1], p[2]], outward);
            }
            (3, 1) => {
                let p = ins
                    .iter()
                    .map(|&i| self.crossing(i, outs[0]))
                    .collect::<Vec<_>>();
                self.emit([p[0], p[1], p[2]], outward);
            }
            _ => {
                // Quad in cyclic order; split along the shorter diagonal.
                let q = [
                    self.crossing(ins[0], outs[0]),
                    self.crossing(ins[0], outs[1]),
                    self.crossing(ins[1], outs[1]),
                    self.crossing(ins[1], outs[0]),
                ];
                let p = |i: usize| self.vertices[q[i] as usize];
                if p(0).distance_squared(p(2)) <= p(1).distance_squared(p(3)) {
                    self.emit([q[0], q[1], q[2]], outward);
                    self.emit([q[0], q[2], q[3]], outward);
                } else {
                    self.emit([q[0], q[1], q[3]], outward);
                    self.emit([q[1], q[2], q[3]], outward);
                }
            }
        }
    }

    fn emit(&mut self, t: [u32; 3], outward: DVec3) {
        let [a, b, c] = t.map(|v| self.vertices[v as usize]);
        let n = (b - a).cross(c - a);
        self.triangles.push(if n.dot(outward) >= 0.0 {
            t
        } else {
            [t[0], t[2], t[1]]
        });
    }
}

/// Per vertex, the axis of the box face it lies on (a rim vertex), if any.
fn rim_axes(vertices: &[DVec3], grid: &Grid) -> Vec<Option<usize>> {
    vertices
        .iter()
        .map(|p| (0..3).find(|&k| p[k] == grid.min[k] || p[k] == grid.max[k]))
        .collect()
}

/// Newton projection of `p` onto `f = 0`; with `fixed = Some(axis)` the move stays in the
/// plane `p[axis] = const`. The result is clamped into the box.
fn project(field: &dyn Field, p: DVec3, fixed: Option<usize>, grid: &Grid, eps: f64) -> DVec3 {
    let mut x = p;
    for _ in 0..NEWTON_STEPS {
        let f = field.value(x);
        if f.abs() < 1e-9 * grid.h {
            break;
        }
        let mut g = gradient(field, x, eps);
        if let Some(axis) = fixed {
            g[axis] = 0.0;
        }
        let g2 = g.length_squared();
        if !g2.is_finite() || g2 <= 1e-12 {
            break;
        }
        // Never move more than a cell per step.
        let step = (f / g2 * g).clamp_length_max(grid.h);
        x -= step;
        x = x.clamp(grid.min, grid.max);
        if let Some(axis) = fixed {
            x[axis] = p[axis];
        }
    }
    x
}

fn project_all(
    field: &dyn Field,
    vertices: &mut [DVec3],
    rim: &[Option<usize>],
    grid: &Grid,
    eps: f64,
) {
    vertices
        .par_iter_mut()
        .zip(rim.par_iter())
        .for_each(|(p, &fixed)| *p = project(field, *p, fixed, grid, eps));
}

/// Tangential relaxation (see the module notes): Jacobi sweeps, so the result does not depend
/// on the order of vertices or the thread count.
fn relax(
    field: &dyn Field,
    vertices: &mut Vec<DVec3>,
    triangles: &[[u32; 3]],
    rim: &[Option<usize>],
    grid: &Grid,
    eps: f64,
) {
    let neighbours = neighbour_lists(triangles, vertices.len(), rim);
    for _ in 0..RELAX_SWEEPS {
        let old = &*vertices;
        let new: Vec<DVec3> = (0..old.len())
            .into_par_iter()
            .map(|v| {
                let nb = &neighbours[v];
                if nb.is_empty() {
                    return old[v];
                }
                let p = old[v];
                let mean = nb.iter().map(|&u| old[u as usize]).sum::<DVec3>() / nb.len() as f64;
                let mut n = gradient(field, p, eps);
                if let Some(axis) = rim[v] {
                    // Along the rim curve: in the face plane, perpendicular to the in-plane
                    // gradient.
                    n[axis] = 0.0;
                }
                let n = n.normalize_or_zero();
                let mut d = mean - p;
                d -= d.dot(n) * n;
                if let Some(axis) = rim[v] {
                    d[axis] = 0.0;
                }
                project(field, p + RELAX_STEP * d, rim[v], grid, eps)
            })
            .collect();
        *vertices = new;
    }
}

/// For each vertex its neighbours along edges; a rim vertex only keeps its rim neighbours
/// (so it slides along the rim).
fn neighbour_lists(
    triangles: &[[u32; 3]],
    vertex_count: usize,
    rim: &[Option<usize>],
) -> Vec<Vec<u32>> {
    let mut lists: Vec<Vec<u32>> = vec![Vec::new(); vertex_count];
    for t in triangles {
        for c in 0..3 {
            let (a, b) = (t[c], t[(c + 1) % 3]);
            for (x, y) in [(a, b), (b, a)] {
                let keep = rim[x as usize].is_none() || rim[y as usize] == rim[x as usize];
                if keep && !lists[x as usize].contains(&y) {
                    lists[x as usize].push(y);
                }
            }
        }
    }
    for l in &mut lists {
        l.sort_unstable();
    }
    lists
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::progress::Silent;
    use crate::surface::inspect;

    #[test]
    fn clipped_sphere_is_a_closed_dome_with_a_flat_cap() {
        // A sphere of radius 10 cut at z = 4: a spherical cap solid.
        let sphere = |p: DVec3| p.length() - 10.0;
        let caps = [AttachmentPlane {
            label: Label::Origin,
            axis: 2,
            coordinate: 4.0,
            outward: 1.0,
        }];
        let solid = ClippedSolid {
            field: &sphere,
            min: DVec3::new(-12.0, -12.0, -12.0),
            max: DVec3::new(12.0, 12.0, 4.0),
            caps: &caps,
        };
        let m = polygonise(&solid, 1.5).unwrap();
        let r = inspect(&m, &Silent).unwrap();
        assert!(r.watertight, "{r:#?}");
        assert_eq!(r.components, 1);
        // Volume of a sphere minus the cap above z = 4: pi (R+c)² (2R-c) / 3 with c = 4.
        let exact = std::f64::consts::PI * 14.0f64.powi(2) * (20.0 - 4.0) / 3.0;
        assert!(
            (r.volume - exact).abs() < 0.02 * exact,
            "{} vs {exact}",
            r.volume
        );
        let origin = m.group_index("origin").unwrap();
        let cap_vertices: Vec<DVec3> = m
            .triangles
            .iter()
            .zip(&m.face_groups)
            .filter(|(_, &g)| g == origin)
            .flat_map(|(t, _)| t.map(|v| m.vertices[v as usize]))
            .collect();
        assert!(cap_vertices.iter().all(|p| p.z == 4.0));
        // Lateral vertices lie on the sphere.
        for (t, &g) in m.triangles.iter().zip(&m.face_groups) {
            if g == 0 {
                for v in t {
                    assert!(sphere(m.vertices[*v as usize]).abs() < 1e-6);
                }
            }
        }
    }

    #[test]
    fn solid_touching_a_non_cap_face_is_an_error() {
        let sphere = |p: DVec3| p.length() - 10.0;
        let solid = ClippedSolid {
            field: &sphere,
            min: DVec3::splat(-8.0),
            max: DVec3::splat(12.0),
            caps: &[],
        };
        assert!(polygonise(&solid, 2.0).is_err());
    }
}
