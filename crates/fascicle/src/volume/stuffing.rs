//! Isosurface stuffing: a tetrahedral mesh of the inside of a surface with bounded dihedral
//! angles (Labelle & Shewchuk, "Isosurface stuffing: fast tetrahedral meshes with good
//! dihedral angles", SIGGRAPH 2007).
//!
//! 1. A BCC lattice ([`super::bcc`]) of cell size `h` covers the surface with a margin.
//! 2. Every lattice vertex gets a sign, inside (+) or outside (−), from the generalized winding
//!    number (`w >= 0.5`), so holes, soups and small self-intersections do not break it. Only
//!    vertices of cubes near a triangle are evaluated; the rest of the lattice takes the sign of
//!    its flood-filled component (evaluated exactly where its neighbours disagree, as across a
//!    hole), which keeps the cost proportional to the surface.
//! 3. Every edge with a sign change gets a *cut point*: its intersection with the input
//!    triangles nearest the inside end, or, where no triangle crosses it (a hole), the winding
//!    number's 0.5 crossing by bisection, snapped to the surface when that is close.
//! 4. *Warping*: a vertex closer to a cut point on one of its edges than `α` of the edge
//!    length (`α_long = 0.24999`, `α_short = 0.41189`) moves onto the nearest such cut point
//!    and becomes zero; cut points on its edges disappear.
//! 5. *Stencils*: every BCC tet becomes 0–3 tets from its vertex signs; quadrilateral faces
//!    are split by the paper's rules (the cut point on a long edge joins the inside vertex of
//!    the short edge; the parity rule where both cut edges are short), so neighbours agree and
//!    the dihedral angles stay within 10.7°–164.8°.
//! 6. Only the face-connected part grown from the largest inside component of the lattice is
//!    kept; the boundary is the set of faces whose corners all lie on the surface that only
//!    one tet has.
//!
//! Complexity: O(cells) for signs and stencils (cheap per cell), plus O(s log s) for the
//! cut points and boundary, `s` the number of cells near the surface. Deterministic for any
//! thread count: parallel steps collect in index order, warping runs in vertex order.

use std::sync::atomic::{AtomicBool, Ordering};

use glam::DVec3;
use rayon::prelude::*;
use serde::Serialize;

use super::bcc::BccLattice;
use super::improve::{
    quality_at, quality_below, smooth_poor_tets, Freedom, Projection, SmoothReport,
};
use super::lattice::Lattice;
use super::tet_signed_volume;
use crate::error::{Error, Result};
use crate::geom::segment_triangle::segment_triangle;
use crate::geom::{triangle, Aabb, FastWindingNumber};
use crate::options::OptionName;
use crate::progress::{check_cancelled, Progress};
use crate::surface::weld::canonical_vertices;
use crate::union_find::UnionFind;

/// `α_long` of the paper's first parameter set (dihedral angles 10.7°–164.8°).
pub const ALPHA_LONG: f64 = 0.24999;
/// `α_short` of the paper's first parameter set.
pub const ALPHA_SHORT: f64 = 0.41189;

/// Vertex sign: inside.
const PLUS: i8 = 1;
/// Vertex sign: outside.
const MINUS: i8 = -1;
/// Vertex sign: on the surface (warped).
const ZERO: i8 = 0;

/// The output of [`stuff`]: nodes, positively oriented tets and the outward boundary faces.
#[derive(Debug, Clone, Default)]
pub struct Stuffed {
    pub nodes: Vec<DVec3>,
    pub tets: Vec<[u32; 4]>,
    pub faces: Vec<[u32; 3]>,
    pub stats: StuffingStats,
}

/// Counts from the stuffing run, for the mesh report.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct StuffingStats {
    /// The (finest) cell size.
    pub cell_size: f64,
    /// Cells of the uniform lattice along x, y, z; the top-level cells of the graded one.
    pub lattice_cells: [usize; 3],
    /// Vertices of the lattice.
    pub lattice_vertices: usize,
    /// Lattice vertices whose winding number was evaluated.
    pub evaluated_vertices: usize,
    pub cut_points: usize,
    /// Cut points found by bisection on the winding number (no triangle crossed the edge).
    pub bisected_cut_points: usize,
    pub warped_vertices: usize,
    /// Vertices left unwarped because their warp inverted a tet that smoothing could not
    /// repair (graded lattices only).
    pub unwarped_vertices: usize,
    /// The smoothing of poor tets (of the last round).
    pub smoothing: SmoothReport,
    /// Inside lattice components dropped because they are not the largest.
    pub dropped_components: usize,
    pub dropped_tets: usize,
    /// Output tets with non-positive volume (0 unless something is badly wrong).
    pub inverted_tets: usize,
    /// Tets removed so that every boundary edge has exactly two boundary faces (where a
    /// feature thinner than the cells made tets touch along an edge only).
    pub removed_for_manifold: usize,
    /// Seconds per step (band, winding, flood, cuts, warp, components, stencils, boundary,
    /// compact): for benchmarks; not deterministic.
    pub phase_seconds: Vec<(String, f64)>,
}

/// A cut point on a lattice edge.
#[derive(Debug, Clone, Copy)]
struct Cut {
    key: u64,
    /// The edge's first endpoint (see [`super::lattice::LatticeEdge`]) and the other one.
    first: u32,
    second: u32,
    /// The edge's warp threshold.
    alpha: f64,
    /// Parameter from `first` in `[0, 1]`.
    t: f64,
    /// Position on the surface.
    position: DVec3,
    /// Position on the edge (the reference configuration that orients output tets).
    on_edge: DVec3,
}

/// Meshes the inside of the surface behind `fwn` with the uniform BCC lattice of cell size
/// `h` (same units as the surface), two cells of lattice around the surface's bounding box.
pub fn stuff(fwn: &FastWindingNumber, h: f64, progress: &dyn Progress) -> Result<Stuffed> {
    let mesh = fwn.index.mesh;
    if mesh.is_empty() {
        return Err(Error::input(
            "the surface has no triangles: nothing to mesh",
        ));
    }
    if !(h.is_finite() && h > 0.0) {
        return Err(Error::input(format!(
            "cell size must be a positive number, got {h}"
        )));
    }
    let lattice = make_lattice(mesh.bounding_box(), h)?;
    let mut stuffed = stuff_lattice(fwn, &lattice, progress)?;
    stuffed.stats.cell_size = h;
    stuffed.stats.lattice_cells = lattice.n;
    Ok(stuffed)
}

/// Meshes the inside of the surface behind `fwn` by stuffing `lattice` (steps 2 to 6 of the
/// module doc), which must cover the surface with a margin.
pub fn stuff_lattice<L: Lattice>(
    fwn: &FastWindingNumber,
    lattice: &L,
    progress: &dyn Progress,
) -> Result<Stuffed> {
    let nv = lattice.vertex_count();
    let mut stats = StuffingStats {
        cell_size: lattice.scale(),
        lattice_vertices: nv,
        ..Default::default()
    };

    let mut clock = std::time::Instant::now();
    let mut phase = |name: &str, stats: &mut StuffingStats| {
        stats
            .phase_seconds
            .push((name.to_string(), clock.elapsed().as_secs_f64()));
        clock = std::time::Instant::now();
    };
    progress.begin("inside test", nv as u64);
    let (state, evaluated) = vertex_signs(fwn, lattice, progress, &mut stats)?;
    stats.evaluated_vertices = evaluated.iter().filter(|&&e| e).count();
    progress.end();
    check_cancelled(progress)?;

    progress.begin("cut points", 0);
    phase("signs", &mut stats);
    let cuts = cut_points(fwn, lattice, &state, &evaluated, &mut stats);
    drop(evaluated);
    stats.cut_points = cuts.len();
    progress.end();
    check_cancelled(progress)?;
    phase("cuts", &mut stats);

    // Warping, components and stencils; where a warp inverts a tet (which the BCC lattice's
    // warp thresholds rule out, but the bisected tets of a graded lattice do not), the warped
    // vertices of the inverted tets stay in place and the three steps run again.
    let signs = state;
    let mut still = vec![false; nv];
    let mut round = 0;
    let (nodes, tets, faces) = loop {
        let mut state = signs.clone();
        let warped = warp(&cuts, &mut state, &still);
        let main = largest_inside_component(lattice, &state, &mut stats);
        check_cancelled(progress)?;
        progress.begin("stencils", lattice.tet_groups() as u64);
        let ctx = Stencils {
            lattice,
            state: &state,
            cuts: &cuts,
            main: &main,
            nv: nv as u32,
        };
        let (mut tets, dropped, failures) = ctx.all_tets(progress);
        progress.end();
        check_cancelled(progress)?;
        if failures > 0 {
            return Err(Error::input(format!(
                "isosurface stuffing found {failures} inconsistent lattice tetrahedra (a cut \
                 point missing on a sign change); this is a bug: please report it with the \
                 input file"
            )));
        }
        stats.dropped_tets = dropped;
        drop(main);
        phase("stencils", &mut stats);
        let mut faces = boundary_faces(&tets, &state, nv as u32);
        stats.removed_for_manifold = make_boundary_manifold(&mut tets, &mut faces);
        phase("boundary", &mut stats);
        let (mut nodes, tets, faces, source) =
            compact(lattice, &state, &warped, &cuts, tets, faces);
        let freedom: Vec<Freedom> = source
            .iter()
            .map(|&s| {
                if (s as usize) < nv && state[s as usize] == PLUS {
                    Freedom::Free
                } else {
                    Freedom::OnSurface
                }
            })
            .collect();
        stats.smoothing = smooth_poor_tets(
            &mut nodes,
            &tets,
            &freedom,
            Some(fwn.index as &dyn Projection),
            SMOOTH_BELOW_DEG,
        );
        phase("smoothing", &mut stats);
        stats.warped_vertices = warped.len();
        // Warped vertices of tets still inverted or nearly flat.
        let floor = quality_at(UNWARP_BELOW_DEG);
        let mut culprits: Vec<u32> = tets
            .par_iter()
            .with_min_len(4096)
            .filter(|t| {
                let [a, b, c, d] = t.map(|n| nodes[n as usize]);
                quality_below(a, b, c, d, floor)
            })
            .flat_map_iter(|t| t.map(|n| source[n as usize]))
            .filter(|&s| (s as usize) < nv && state[s as usize] == ZERO)
            .collect();
        culprits.par_sort_unstable();
        culprits.dedup();
        if culprits.is_empty() || round == MAX_UNWARP_ROUNDS {
            break (nodes, tets, faces);
        }
        for v in culprits {
            still[v as usize] = true;
        }
        round += 1;
    };
    stats.unwarped_vertices = still.iter().filter(|&&s| s).count();
    stats.inverted_tets = tets
        .par_iter()
        .filter(|t| {
            let v = tet_signed_volume(
                nodes[t[0] as usize],
                nodes[t[1] as usize],
                nodes[t[2] as usize],
                nodes[t[3] as usize],
            );
            v.is_nan() || v <= 0.0
        })
        .count();
    Ok(Stuffed {
        nodes,
        tets,
        faces,
        stats,
    })
}

/// The lattice over the box with two cells of margin, its origin shifted by an irrational-ish
/// fraction of a cell so that axis-aligned flat caps rarely pass exactly through vertices.
pub(super) fn make_lattice(bbox: Aabb, h: f64) -> Result<BccLattice> {
    let margin = 2.0 * h;
    let shift = DVec3::new(0.1234567, 0.2345678, 0.3456789) * h;
    let origin = bbox.min - DVec3::splat(margin) - shift;
    let extent = bbox.max + DVec3::splat(margin) - origin;
    let n = [extent.x, extent.y, extent.z].map(|e| (e / h).ceil().max(1.0));
    let cells = n[0] * n[1] * n[2];
    // Vertex ids and cut ids must fit in u32.
    if !(cells.is_finite() && cells * 2.0 < 1.5e9) {
        return Err(Error::Limit(format!(
            "a lattice of {:.0} x {:.0} x {:.0} cells of size {h} is too large; use a larger \
             {} or a lower {}",
            n[0],
            n[1],
            n[2],
            OptionName::CellSize,
            OptionName::Resolution
        )));
    }
    Ok(BccLattice {
        origin,
        h,
        n: n.map(|x| x as usize),
    })
}

/// Signs of every lattice vertex and which vertices were evaluated exactly.
fn vertex_signs<L: Lattice>(
    fwn: &FastWindingNumber,
    lattice: &L,
    progress: &dyn Progress,
    stats: &mut StuffingStats,
) -> Result<(Vec<i8>, Vec<bool>)> {
    let nv = lattice.vertex_count();
    let clock = std::time::Instant::now();
    let band = lattice.band(fwn);
    stats
        .phase_seconds
        .push(("band".into(), clock.elapsed().as_secs_f64()));
    let mut state = vec![ZERO; nv];
    let mut evaluated = band;
    evaluate(fwn, lattice, &mut state, &evaluated, progress);
    stats
        .phase_seconds
        .push(("winding".into(), clock.elapsed().as_secs_f64()));
    check_cancelled(progress)?;
    let fallback = flood_fill_signs(lattice, &mut state, &evaluated);
    stats
        .phase_seconds
        .push(("flood".into(), clock.elapsed().as_secs_f64()));
    if !fallback.is_empty() {
        for &v in &fallback {
            evaluated[v as usize] = true;
        }
        let sub: Vec<i8> = fallback
            .par_iter()
            .with_min_len(64)
            .map(|&v| sign_of(fwn.winding_number(lattice.position(v))))
            .collect();
        for (&v, s) in fallback.iter().zip(sub) {
            state[v as usize] = s;
        }
    }
    Ok((state, evaluated))
}

#[inline]
fn sign_of(w: f64) -> i8 {
    if w >= 0.5 {
        PLUS
    } else {
        MINUS
    }
}

/// The vertices whose incident lattice edges may cross the surface: the corners and centre of
/// every cube that touches a triangle, and the centres of its six face neighbours (for the red
/// edges that leave the cube). Around every hole of the input (loop of open edges) all cubes
/// in the loop's box, grown by a cell, are added, so that the winding number's 0.5 level set
/// spanning the hole stays inside the evaluated band and never joins the inside and outside
/// components of the flood fill. O(n + marked cubes), in parallel.
pub(super) fn bcc_band(fwn: &FastWindingNumber, lattice: &BccLattice) -> Vec<bool> {
    let mesh = fwn.index.mesh;
    let h = lattice.h;
    let [nx, ny, nz] = lattice.n;
    let marked: Vec<AtomicBool> = (0..lattice.red_count())
        .map(|_| AtomicBool::new(false))
        .collect();
    let cube_range = |bbox: &Aabb| {
        let lo = ((bbox.min - lattice.origin) / h).floor();
        let hi = ((bbox.max - lattice.origin) / h).floor();
        let clamp = |x: f64, n: usize| x.clamp(0.0, (n - 1) as f64) as usize;
        (
            [clamp(lo.x, nx), clamp(lo.y, ny), clamp(lo.z, nz)],
            [clamp(hi.x, nx), clamp(hi.y, ny), clamp(hi.z, nz)],
        )
    };
    let mark = |i: usize, j: usize, k: usize| {
        marked[lattice.red(i, j, k) as usize - lattice.black_count()]
            .store(true, Ordering::Relaxed);
    };
    let half_diagonal = 0.5 * 3f64.sqrt() * h * (1.0 + 1e-9);
    (0..mesh.len()).into_par_iter().for_each(|t| {
        let [a, b, c] = mesh.corners(t);
        let bbox = Aabb::from_points(&[a, b, c]).expanded(1e-9 * h);
        let (lo, hi) = cube_range(&bbox);
        let small = (hi[0] - lo[0] + 1) * (hi[1] - lo[1] + 1) * (hi[2] - lo[2] + 1) <= 8;
        for k in lo[2]..=hi[2] {
            for j in lo[1]..=hi[1] {
                for i in lo[0]..=hi[0] {
                    if !small {
                        let centre = lattice.position(lattice.red(i, j, k));
                        let (q, _) = triangle::closest_point(centre, a, b, c);
                        if (q - centre).length() > half_diagonal {
                            continue;
                        }
                    }
                    mark(i, j, k);
                }
            }
        }
    });
    for loop_box in open_loop_boxes(mesh) {
        let (lo, hi) = cube_range(&loop_box.expanded(h));
        (lo[2]..=hi[2]).into_par_iter().for_each(|k| {
            for j in lo[1]..=hi[1] {
                for i in lo[0]..=hi[0] {
                    mark(i, j, k);
                }
            }
        });
    }
    let mut band = vec![false; lattice.vertex_count()];
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let red = lattice.red(i, j, k);
                if !marked[red as usize - lattice.black_count()].load(Ordering::Relaxed) {
                    continue;
                }
                band[red as usize] = true;
                for c in 0..8 {
                    band[lattice.black(i + (c & 1), j + ((c >> 1) & 1), k + ((c >> 2) & 1))
                        as usize] = true;
                }
                for axis in 0..3 {
                    let mut cell = [i, j, k];
                    if cell[axis] > 0 {
                        cell[axis] -= 1;
                        band[lattice.red(cell[0], cell[1], cell[2]) as usize] = true;
                    }
                    cell = [i, j, k];
                    if cell[axis] + 1 < lattice.n[axis] {
                        cell[axis] += 1;
                        band[lattice.red(cell[0], cell[1], cell[2]) as usize] = true;
                    }
                }
            }
        }
    }
    band
}

/// Bounding boxes of the loops of open edges (edges of one triangle, matched by vertex
/// position so soups count as closed where they are): the holes of the input. O(n log n).
pub(super) fn open_loop_boxes(mesh: &crate::surface::TriMesh) -> Vec<Aabb> {
    let canon = canonical_vertices(&mesh.vertices);
    let mut edges: Vec<(u32, u32)> = mesh
        .triangles
        .iter()
        .flat_map(|t| {
            [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])].map(|(a, b)| {
                let (a, b) = (canon[a as usize], canon[b as usize]);
                (a.min(b), a.max(b))
            })
        })
        .filter(|(a, b)| a != b)
        .collect();
    edges.par_sort_unstable();
    let mut open = Vec::new();
    let mut i = 0;
    while i < edges.len() {
        let mut j = i + 1;
        while j < edges.len() && edges[j] == edges[i] {
            j += 1;
        }
        if (j - i) % 2 == 1 {
            open.push(edges[i]);
        }
        i = j;
    }
    if open.is_empty() {
        return Vec::new();
    }
    // Union-find over the open edges' vertices.
    let mut loops = UnionFind::new(mesh.vertices.len());
    for &(a, b) in &open {
        loops.union(a, b);
    }
    let mut boxes: std::collections::BTreeMap<u32, Aabb> = std::collections::BTreeMap::new();
    for &(a, b) in &open {
        let r = loops.find(a);
        let e = boxes.entry(r).or_insert_with(Aabb::empty);
        *e = e
            .include_point(mesh.vertices[a as usize])
            .include_point(mesh.vertices[b as usize]);
    }
    boxes.into_values().collect()
}

/// Winding-number signs of the flagged vertices, in parallel.
fn evaluate<L: Lattice>(
    fwn: &FastWindingNumber,
    lattice: &L,
    state: &mut [i8],
    flagged: &[bool],
    progress: &dyn Progress,
) {
    const CHUNK: usize = 1 << 14;
    state
        .par_chunks_mut(CHUNK)
        .enumerate()
        .for_each(|(c, chunk)| {
            let base = c * CHUNK;
            for (o, s) in chunk.iter_mut().enumerate() {
                if flagged[base + o] {
                    *s = sign_of(fwn.winding_number(lattice.position((base + o) as u32)));
                }
            }
            progress.advance(chunk.len() as u64);
        });
}

/// Gives every unevaluated vertex the sign of its connected component (through unevaluated
/// vertices) when all the evaluated vertices bordering the component agree; returns the
/// vertices of components whose borders disagree (or that have none), which need their own
/// evaluation.
fn flood_fill_signs<L: Lattice>(lattice: &L, state: &mut [i8], evaluated: &[bool]) -> Vec<u32> {
    let nv = lattice.vertex_count();
    let mut visited = vec![false; nv];
    let mut fallback = Vec::new();
    let mut component = Vec::new();
    let mut stack = Vec::new();
    let mut nb = Vec::with_capacity(14);
    for start in 0..nv {
        if evaluated[start] || visited[start] {
            continue;
        }
        component.clear();
        stack.push(start as u32);
        visited[start] = true;
        let (mut plus, mut minus) = (false, false);
        while let Some(v) = stack.pop() {
            component.push(v);
            lattice.neighbors(v, &mut nb);
            for &w in &nb {
                let wi = w as usize;
                if evaluated[wi] {
                    plus |= state[wi] == PLUS;
                    minus |= state[wi] == MINUS;
                } else if !visited[wi] {
                    visited[wi] = true;
                    stack.push(w);
                }
            }
        }
        if plus != minus {
            let s = if plus { PLUS } else { MINUS };
            for &v in &component {
                state[v as usize] = s;
            }
        } else {
            fallback.extend_from_slice(&component);
        }
    }
    fallback.sort_unstable();
    fallback
}

/// The cut point of every lattice edge whose (evaluated) endpoints have opposite signs,
/// sorted by edge key.
fn cut_points<L: Lattice>(
    fwn: &FastWindingNumber,
    lattice: &L,
    state: &[i8],
    evaluated: &[bool],
    stats: &mut StuffingStats,
) -> Vec<Cut> {
    // Candidate edges: from every evaluated vertex to its higher-numbered neighbours.
    const CHUNK: usize = 1 << 14;
    let nv = lattice.vertex_count();
    let edges: Vec<(u32, u32)> = (0..nv.div_ceil(CHUNK))
        .into_par_iter()
        .flat_map_iter(|c| {
            let mut out = Vec::new();
            let mut nb = Vec::with_capacity(16);
            for v in c * CHUNK..((c + 1) * CHUNK).min(nv) {
                if !evaluated[v] {
                    continue;
                }
                lattice.neighbors(v as u32, &mut nb);
                for &w in &nb {
                    if w as usize > v && evaluated[w as usize] && state[w as usize] != state[v] {
                        out.push((v as u32, w));
                    }
                }
            }
            out
        })
        .collect();
    let mut cuts: Vec<(Cut, bool)> = edges
        .par_iter()
        .with_min_len(64)
        .map(|&(u, v)| cut_on_edge(fwn, lattice, state, u, v))
        .collect();
    cuts.par_sort_unstable_by_key(|(c, _)| c.key);
    stats.bisected_cut_points = cuts.iter().filter(|(_, b)| *b).count();
    cuts.into_iter().map(|(c, _)| c).collect()
}

/// The cut point on edge `uv` (signs differ) and whether bisection found it.
fn cut_on_edge<L: Lattice>(
    fwn: &FastWindingNumber,
    lattice: &L,
    state: &[i8],
    u: u32,
    v: u32,
) -> (Cut, bool) {
    let key = lattice
        .edge(u, v)
        .expect("candidate edges join lattice neighbours");
    let (first, second) = if key.first == u { (u, v) } else { (v, u) };
    let (p, q) = (lattice.position(first), lattice.position(second));
    let first_inside = state[first as usize] == PLUS;
    // Triangle crossings, nearest the inside end.
    let mesh = fwn.index.mesh;
    let seg_box = Aabb::from_points(&[p, q]).expanded(1e-9 * lattice.scale());
    let mut best: Option<f64> = None;
    fwn.index.bvh.for_each_overlapping(&seg_box, |t| {
        let [a, b, c] = mesh.corners(t as usize);
        if let Some(s) = segment_triangle(p, q, a, b, c) {
            let from_inside = if first_inside { s } else { 1.0 - s };
            let better = match best {
                None => true,
                Some(bs) => {
                    let bi = if first_inside { bs } else { 1.0 - bs };
                    from_inside < bi || (from_inside == bi && s < bs)
                }
            };
            if better {
                best = Some(s);
            }
        }
    });
    let (t, bisected) = match best {
        Some(t) => (t, false),
        None => (bisect(fwn, p, q, first_inside), true),
    };
    let on_edge = p + t * (q - p);
    let mut position = on_edge;
    if bisected {
        if let Some(c) = fwn.index.closest_point(on_edge) {
            if c.distance < 0.05 * lattice.scale() {
                position = c.point;
            }
        }
    }
    (
        Cut {
            key: key.key,
            first,
            second,
            alpha: key.alpha,
            t,
            position,
            on_edge,
        },
        bisected,
    )
}

/// The winding number's 0.5 crossing on `pq` by bisection (48 halvings).
fn bisect(fwn: &FastWindingNumber, p: DVec3, q: DVec3, p_inside: bool) -> f64 {
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for _ in 0..48 {
        let mid = 0.5 * (lo + hi);
        let inside = fwn.is_inside(p + mid * (q - p));
        if inside == p_inside {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Tets whose smallest dihedral angle is below this (or largest above 180 minus this) have
/// their inside vertices smoothed ([`super::improve`]).
pub const SMOOTH_BELOW_DEG: f64 = 15.0;

/// Tets still below this after smoothing have their warped vertices left in place in the
/// next round (see [`stuff_lattice`]).
pub const UNWARP_BELOW_DEG: f64 = 0.0;

/// Rounds of un-warping vertices whose warp inverted a tet (see [`stuff_lattice`]).
const MAX_UNWARP_ROUNDS: usize = 8;

/// Warps violated vertices (but not those flagged `still`) onto their nearest violating cut
/// point (vertex order), setting them to zero. Returns the warped vertices with their new positions, sorted by vertex.
fn warp(cuts: &[Cut], state: &mut [i8], still: &[bool]) -> Vec<(u32, DVec3)> {
    let mut incident: Vec<(u32, u32)> = cuts
        .iter()
        .enumerate()
        .flat_map(|(i, c)| [(c.first, i as u32), (c.second, i as u32)])
        .collect();
    incident.par_sort_unstable();
    let mut warped = Vec::new();
    let mut i = 0;
    while i < incident.len() {
        let v = incident[i].0;
        let mut j = i;
        let mut nearest: Option<(f64, u32)> = None;
        if still[v as usize] {
            while j < incident.len() && incident[j].0 == v {
                j += 1;
            }
            i = j;
            continue;
        }
        while j < incident.len() && incident[j].0 == v {
            let c = &cuts[incident[j].1 as usize];
            j += 1;
            if state[c.first as usize] == ZERO || state[c.second as usize] == ZERO {
                continue; // this cut point vanished with an earlier warp
            }
            let distance = if c.first == v { c.t } else { 1.0 - c.t };
            if distance < c.alpha && nearest.is_none_or(|(d, _)| distance < d) {
                nearest = Some((distance, incident[j - 1].1));
            }
        }
        if let Some((_, ci)) = nearest {
            state[v as usize] = ZERO;
            warped.push((v, cuts[ci as usize].position));
        }
        i = j;
    }
    warped
}

/// Component ids of inside vertices, keeping only the largest (`true` for its vertices).
fn largest_inside_component<L: Lattice>(
    lattice: &L,
    state: &[i8],
    stats: &mut StuffingStats,
) -> Vec<bool> {
    let nv = lattice.vertex_count();
    let mut comp = vec![u32::MAX; nv];
    let mut sizes: Vec<usize> = Vec::new();
    let mut stack = Vec::new();
    let mut nb = Vec::with_capacity(14);
    for start in 0..nv {
        if state[start] != PLUS || comp[start] != u32::MAX {
            continue;
        }
        let id = sizes.len() as u32;
        let mut size = 0;
        comp[start] = id;
        stack.push(start as u32);
        while let Some(v) = stack.pop() {
            size += 1;
            lattice.neighbors(v, &mut nb);
            for &w in &nb {
                if state[w as usize] == PLUS && comp[w as usize] == u32::MAX {
                    comp[w as usize] = id;
                    stack.push(w);
                }
            }
        }
        sizes.push(size);
    }
    let best = sizes
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.cmp(b.1).then(b.0.cmp(&a.0)))
        .map(|(i, _)| i as u32);
    stats.dropped_components = sizes.len().saturating_sub(1);
    comp.into_iter().map(|c| Some(c) == best).collect()
}

/// The stencil stage: lattice signs and cut points to output tets.
struct Stencils<'a, L: Lattice> {
    lattice: &'a L,
    state: &'a [i8],
    cuts: &'a [Cut],
    /// Inside vertices of the kept component.
    main: &'a [bool],
    /// Number of lattice vertices: cut point `i` is node `nv + i`.
    nv: u32,
}

impl<L: Lattice> Stencils<'_, L> {
    /// Every output tet (node ids before compaction), positively oriented in the reference
    /// configuration; the number of dropped tets and of stencil failures.
    fn all_tets(&self, progress: &dyn Progress) -> (Vec<[u32; 4]>, usize, usize) {
        let slabs: Vec<(Vec<[u32; 4]>, usize, usize)> = (0..self.lattice.tet_groups())
            .into_par_iter()
            .map(|g| {
                let mut out = Vec::new();
                let mut background = Vec::new();
                let (mut dropped, mut failures) = (0, 0);
                self.lattice.group_tets(g, &mut background);
                for &tet in &background {
                    match self.stencil(tet, &mut out) {
                        Ok(true) => {}
                        Ok(false) => dropped += 1,
                        Err(()) => failures += 1,
                    }
                }
                progress.advance(1);
                (out, dropped, failures)
            })
            .collect();
        let total = slabs.iter().map(|s| s.0.len()).sum();
        let mut tets = Vec::with_capacity(total);
        let (mut dropped, mut failures) = (0, 0);
        for (t, d, f) in slabs {
            tets.extend(t);
            dropped += d;
            failures += f;
        }
        (tets, dropped, failures)
    }

    /// Appends the tets of one BCC tet; `Ok(false)` when they belong to a dropped component.
    fn stencil(&self, tet: [u32; 4], out: &mut Vec<[u32; 4]>) -> Result<bool, ()> {
        let s = tet.map(|v| self.state[v as usize]);
        let plus = s.iter().filter(|&&x| x == PLUS).count();
        if plus == 0 {
            return Ok(true);
        }
        let anchor = tet[s.iter().position(|&x| x == PLUS).unwrap_or(0)];
        if !self.main[anchor as usize] {
            return Ok(false);
        }
        let minus = s.iter().filter(|&&x| x == MINUS).count();
        let zero = 4 - plus - minus;
        let pick = |sign: i8| -> Vec<u32> {
            tet.iter()
                .zip(&s)
                .filter(|(_, &x)| x == sign)
                .map(|(&v, _)| v)
                .collect()
        };
        let start = out.len();
        match (plus, zero, minus) {
            (_, _, 0) => out.push(tet),
            (1, 0, 3) => {
                let p = pick(PLUS)[0];
                let n = pick(MINUS);
                out.push([
                    p,
                    self.cut(p, n[0])?,
                    self.cut(p, n[1])?,
                    self.cut(p, n[2])?,
                ]);
            }
            (1, 1, 2) => {
                let (p, z, n) = (pick(PLUS)[0], pick(ZERO)[0], pick(MINUS));
                out.push([p, z, self.cut(p, n[0])?, self.cut(p, n[1])?]);
            }
            (1, 2, 1) => {
                let (p, z, n) = (pick(PLUS)[0], pick(ZERO), pick(MINUS)[0]);
                out.push([p, z[0], z[1], self.cut(p, n)?]);
            }
            (2, 1, 1) => {
                let (pp, z, n) = (pick(PLUS), pick(ZERO)[0], pick(MINUS)[0]);
                let (x, y) = self.quad_diagonal(pp[0], pp[1], n);
                let (cx, cy) = (self.cut(x, n)?, self.cut(y, n)?);
                out.push([x, y, cy, z]);
                out.push([x, cy, cx, z]);
            }
            (3, 0, 1) => {
                let (pp, n) = (pick(PLUS), pick(MINUS)[0]);
                let top = [pp[0], pp[1], pp[2]];
                let bottom = [
                    self.cut(pp[0], n)?,
                    self.cut(pp[1], n)?,
                    self.cut(pp[2], n)?,
                ];
                let mut from = [[false; 3]; 3];
                for (a, b) in [(0, 1), (0, 2), (1, 2)] {
                    let (x, _) = self.quad_diagonal(top[a], top[b], n);
                    from[a][b] = x == top[a];
                    from[b][a] = !from[a][b];
                }
                split_prism(top, bottom, from, out)?;
            }
            (2, 0, 2) => {
                let (pp, nn) = (pick(PLUS), pick(MINUS));
                let (a, b, v, w) = (pp[0], pp[1], nn[0], nn[1]);
                let top = [a, self.cut(a, v)?, self.cut(a, w)?];
                let bottom = [b, self.cut(b, v)?, self.cut(b, w)?];
                let mut from = [[false; 3]; 3];
                let (xv, _) = self.quad_diagonal(a, b, v);
                let (xw, _) = self.quad_diagonal(a, b, w);
                from[0][1] = xv == a;
                from[1][0] = !from[0][1];
                from[0][2] = xw == a;
                from[2][0] = !from[0][2];
                // The inner quad (verticals 1 and 2) is free unless a cycle must be avoided.
                let one_to_two = if from[0][1] && !from[0][2] {
                    // 0→1 and 2→0: 1→2 would close the cycle 0→1→2→0.
                    false
                } else if !from[0][1] && from[0][2] {
                    true
                } else {
                    // Free: the shorter diagonal of the inner quad.
                    let p = |i: u32| self.reference(i);
                    (p(top[1]) - p(bottom[2])).length_squared()
                        <= (p(top[2]) - p(bottom[1])).length_squared()
                };
                from[1][2] = one_to_two;
                from[2][1] = !one_to_two;
                split_prism(top, bottom, from, out)?;
            }
            _ => return Err(()),
        }
        for t in &mut out[start..] {
            self.orient(t);
        }
        Ok(true)
    }

    /// The node of the cut point on edge `uv`.
    #[inline]
    fn cut(&self, u: u32, v: u32) -> Result<u32, ()> {
        let key = self.lattice.edge(u, v).ok_or(())?.key;
        let i = self
            .cuts
            .binary_search_by_key(&key, |c| c.key)
            .map_err(|_| ())?;
        Ok(self.nv + i as u32)
    }

    /// Which diagonal splits the quadrilateral left of face `(a, b, v)`: see
    /// [`Lattice::quad_diagonal`].
    #[inline]
    fn quad_diagonal(&self, a: u32, b: u32, v: u32) -> (u32, u32) {
        self.lattice.quad_diagonal(a, b, v)
    }

    /// Reference position of a node: its lattice position, or its cut point on the edge.
    #[inline]
    fn reference(&self, node: u32) -> DVec3 {
        if node < self.nv {
            self.lattice.position(node)
        } else {
            self.cuts[(node - self.nv) as usize].on_edge
        }
    }

    /// Orients a tet positively in the reference configuration.
    #[inline]
    fn orient(&self, t: &mut [u32; 4]) {
        let [a, b, c, d] = t.map(|n| self.reference(n));
        if tet_signed_volume(a, b, c, d) < 0.0 {
            t.swap(2, 3);
        }
    }
}

/// Splits the prism with triangles `top` and `bottom` (`top[i]` above `bottom[i]`) into three
/// tets; `from[i][j]` says the diagonal of quad `(i, j)` runs from `top[i]` to `bottom[j]`.
/// The diagonals must not form a cycle.
fn split_prism(
    top: [u32; 3],
    bottom: [u32; 3],
    from: [[bool; 3]; 3],
    out: &mut Vec<[u32; 4]>,
) -> Result<(), ()> {
    // A source has both of its diagonals leaving it, a sink none.
    let out_degree = |i: usize| (0..3).filter(|&j| j != i && from[i][j]).count();
    let s = (0..3).find(|&i| out_degree(i) == 2).ok_or(())?;
    let t = (0..3).find(|&i| out_degree(i) == 0).ok_or(())?;
    let m = 3 - s - t;
    out.push([top[s], top[m], top[t], bottom[t]]);
    out.push([top[s], top[m], bottom[m], bottom[t]]);
    out.push([top[s], bottom[s], bottom[m], bottom[t]]);
    Ok(())
}

/// Boundary faces: faces of output tets whose three nodes lie on the surface (zero lattice
/// vertices or cut points) and that no second tet shares, oriented outward.
fn boundary_faces(tets: &[[u32; 4]], state: &[i8], nv: u32) -> Vec<[u32; 3]> {
    let on_surface = |n: u32| n >= nv || state[n as usize] == ZERO;
    let mut candidates: Vec<([u32; 3], [u32; 3])> = tets
        .par_iter()
        .with_min_len(4096)
        .flat_map_iter(|&t| {
            (0..4).filter_map(move |i| {
                let f = super::topology::opposite_face(t, i);
                if f.iter().all(|&n| on_surface(n)) {
                    let mut key = f;
                    key.sort_unstable();
                    Some((key, f))
                } else {
                    None
                }
            })
        })
        .collect();
    candidates.par_sort_unstable();
    let mut faces = Vec::new();
    let mut i = 0;
    while i < candidates.len() {
        let mut j = i + 1;
        while j < candidates.len() && candidates[j].0 == candidates[i].0 {
            j += 1;
        }
        if j - i == 1 {
            faces.push(candidates[i].1);
        }
        i = j;
    }
    faces
}

/// Undirected boundary edges used by other than two faces, sorted.
fn bad_boundary_edges(faces: &[[u32; 3]]) -> Vec<(u32, u32)> {
    let mut edges: Vec<(u32, u32)> = faces
        .par_iter()
        .flat_map_iter(|f| {
            [(f[0], f[1]), (f[1], f[2]), (f[2], f[0])].map(|(a, b)| (a.min(b), a.max(b)))
        })
        .collect();
    edges.par_sort_unstable();
    let mut bad = Vec::new();
    let mut i = 0;
    while i < edges.len() {
        let mut j = i + 1;
        while j < edges.len() && edges[j] == edges[i] {
            j += 1;
        }
        if j - i != 2 {
            bad.push(edges[i]);
        }
        i = j;
    }
    bad
}

/// Where tets meet along an edge only (the boundary has four or more faces at that edge), keeps
/// the largest fan of face-connected tets around the edge and removes the others, until every
/// boundary edge has two faces (at most 8 rounds). Returns the number of removed tets. Runs
/// only on meshes with such edges: O(n log n) per round then, O(f log f) otherwise.
fn make_boundary_manifold(tets: &mut Vec<[u32; 4]>, faces: &mut Vec<[u32; 3]>) -> usize {
    let mut removed = 0;
    for _ in 0..8 {
        let bad = bad_boundary_edges(faces);
        if bad.is_empty() {
            break;
        }
        // (edge, tet) for every tet holding a bad edge.
        let mut incident: Vec<((u32, u32), u32)> = tets
            .par_iter()
            .enumerate()
            .flat_map_iter(|(ti, t)| {
                let t = *t;
                let bad = &bad;
                [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)]
                    .into_iter()
                    .filter_map(move |(i, j)| {
                        let e = (t[i].min(t[j]), t[i].max(t[j]));
                        bad.binary_search(&e).is_ok().then_some((e, ti as u32))
                    })
            })
            .collect();
        incident.sort_unstable();
        let mut drop = vec![false; tets.len()];
        let mut i = 0;
        while i < incident.len() {
            let mut j = i + 1;
            while j < incident.len() && incident[j].0 == incident[i].0 {
                j += 1;
            }
            let around: Vec<u32> = incident[i..j].iter().map(|x| x.1).collect();
            for t in smaller_fans(tets, &around) {
                drop[t as usize] = true;
            }
            i = j;
        }
        let before = tets.len();
        let mut k = 0;
        tets.retain(|_| {
            k += 1;
            !drop[k - 1]
        });
        removed += before - tets.len();
        *faces = super::topology::boundary_faces(tets)
            .into_iter()
            .map(|(f, _)| f)
            .collect();
    }
    removed
}

/// The tets of `around` (all holding one edge) outside its largest face-connected fan.
fn smaller_fans(tets: &[[u32; 4]], around: &[u32]) -> Vec<u32> {
    let n = around.len();
    let mut fans = UnionFind::new(n);
    for a in 0..n {
        for b in a + 1..n {
            let (ta, tb) = (tets[around[a] as usize], tets[around[b] as usize]);
            let shared = ta.iter().filter(|v| tb.contains(v)).count();
            if shared == 3 {
                fans.union(a as u32, b as u32);
            }
        }
    }
    let roots: Vec<usize> = (0..n).map(|i| fans.find(i as u32) as usize).collect();
    let size = |r: usize| roots.iter().filter(|&&x| x == r).count();
    let best = (0..n)
        .filter(|&i| roots[i] == i)
        .max_by(|&a, &b| size(a).cmp(&size(b)).then(b.cmp(&a)))
        .unwrap_or(0);
    (0..n)
        .filter(|&i| roots[i] != best)
        .map(|i| around[i])
        .collect()
}

/// Nodes, tets, faces and the number of each node before compaction.
type Compacted = (Vec<DVec3>, Vec<[u32; 4]>, Vec<[u32; 3]>, Vec<u32>);

/// Renumbers the used nodes consecutively (in lattice-then-cut order) with their final
/// positions; also returns each node's number before (a lattice vertex, or `nv` plus a cut).
fn compact<L: Lattice>(
    lattice: &L,
    state: &[i8],
    warped: &[(u32, DVec3)],
    cuts: &[Cut],
    mut tets: Vec<[u32; 4]>,
    mut faces: Vec<[u32; 3]>,
) -> Compacted {
    let nv = lattice.vertex_count();
    let total = nv + cuts.len();
    let used: Vec<AtomicBool> = (0..total).map(|_| AtomicBool::new(false)).collect();
    tets.par_iter().with_min_len(4096).for_each(|t| {
        for &n in t {
            used[n as usize].store(true, Ordering::Relaxed);
        }
    });
    let mut remap = vec![u32::MAX; total];
    let mut nodes = Vec::new();
    let mut source = Vec::new();
    for (n, u) in used.iter().enumerate() {
        if !u.load(Ordering::Relaxed) {
            continue;
        }
        remap[n] = nodes.len() as u32;
        source.push(n as u32);
        let p = if n >= nv {
            cuts[n - nv].position
        } else if state[n] == ZERO {
            match warped.binary_search_by_key(&(n as u32), |w| w.0) {
                Ok(i) => warped[i].1,
                Err(_) => lattice.position(n as u32),
            }
        } else {
            lattice.position(n as u32)
        };
        nodes.push(p);
    }
    tets.par_iter_mut().with_min_len(4096).for_each(|t| {
        for n in t.iter_mut() {
            *n = remap[*n as usize];
        }
    });
    for f in &mut faces {
        for n in f.iter_mut() {
            *n = remap[*n as usize];
        }
    }
    (nodes, tets, faces, source)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::geom::SurfaceIndex;
    use crate::progress::Silent;
    use crate::test_shapes::icosphere;
    use crate::volume::quality::summarize;
    use crate::volume::topology::face_neighbors;
    use crate::volume::TetMesh;

    /// Checks validity: positive volumes, faces shared by at most two tets, the boundary equal
    /// to the recomputed one and a closed 2-manifold.
    pub(crate) fn assert_valid(nodes: &[DVec3], tets: &[[u32; 4]], faces: &[[u32; 3]]) {
        for (i, t) in tets.iter().enumerate() {
            let v = tet_signed_volume(
                nodes[t[0] as usize],
                nodes[t[1] as usize],
                nodes[t[2] as usize],
                nodes[t[3] as usize],
            );
            assert!(v > 0.0, "tet {i} has volume {v}");
        }
        face_neighbors(tets).expect("every face shared by at most two tets");
        let mut recomputed: Vec<[u32; 3]> = crate::volume::topology::boundary_faces(tets)
            .into_iter()
            .map(|(f, _)| f)
            .collect();
        let mut ours = faces.to_vec();
        let canon = |f: &mut [u32; 3]| {
            let m = (0..3).min_by_key(|&i| f[i]).unwrap();
            f.rotate_left(m);
        };
        recomputed.iter_mut().for_each(canon);
        ours.iter_mut().for_each(canon);
        recomputed.sort_unstable();
        ours.sort_unstable();
        assert_eq!(
            ours, recomputed,
            "boundary faces differ from the tets' boundary"
        );
        let mut edges: Vec<(u32, u32)> = faces
            .iter()
            .flat_map(|f| [(f[0], f[1]), (f[1], f[2]), (f[2], f[0])])
            .collect();
        // Each directed edge once, and its reverse once: closed and consistently oriented.
        edges.sort_unstable();
        for w in edges.windows(2) {
            assert_ne!(w[0], w[1], "directed boundary edge {:?} used twice", w[0]);
        }
        for &(a, b) in &edges {
            assert!(
                edges.binary_search(&(b, a)).is_ok(),
                "boundary edge ({a},{b}) has no twin: boundary not closed"
            );
        }
    }

    fn stuff_sphere(center: DVec3, r: f64, h: f64) -> (Stuffed, f64) {
        let s = icosphere(center, r, 4);
        let index = SurfaceIndex::new(&s);
        let fwn = FastWindingNumber::new(&index, 2.0);
        (stuff(&fwn, h, &Silent).unwrap(), s.signed_volume())
    }

    #[test]
    fn sphere_stuffing_is_valid_with_bounded_dihedrals() {
        for (i, offset) in [0.0, 0.37, 0.71].iter().enumerate() {
            let (m, volume) = stuff_sphere(DVec3::splat(*offset), 1.0, 0.12 + 0.01 * i as f64);
            assert_valid(&m.nodes, &m.tets, &m.faces);
            assert_eq!(m.stats.inverted_tets, 0);
            let mesh = TetMesh::with_labels(
                m.nodes.clone(),
                m.tets.clone(),
                m.faces.clone(),
                vec![crate::Label::Free; m.faces.len()],
            );
            let q = summarize(&mesh);
            assert!(
                q.min_dihedral_deg > 10.7 && q.max_dihedral_deg < 164.8,
                "dihedrals {} – {}",
                q.min_dihedral_deg,
                q.max_dihedral_deg
            );
            let rel = (mesh.volume() - volume).abs() / volume;
            eprintln!(
                "tets {} dihedral {:.2}-{:.2} volume error {rel:.5} stats {:?}",
                mesh.tets.len(),
                q.min_dihedral_deg,
                q.max_dihedral_deg,
                m.stats
            );
            assert!(rel < 0.01, "volume error {rel}");
        }
    }

    #[test]
    fn a_large_hole_stays_in_the_band_and_meshes_closed() {
        let full = icosphere(DVec3::ZERO, 1.0, 4);
        let keep: Vec<[u32; 3]> = full
            .triangles
            .iter()
            .filter(|t| t.iter().any(|&v| full.vertices[v as usize].z < 0.8))
            .copied()
            .collect();
        let holed = crate::TriMesh::new(full.vertices.clone(), keep);
        assert_eq!(open_loop_boxes(&holed).len(), 1);
        let index = SurfaceIndex::new(&holed);
        let fwn = FastWindingNumber::new(&index, 2.0);
        let m = stuff(&fwn, 0.12, &Silent).unwrap();
        assert_valid(&m.nodes, &m.tets, &m.faces);
        let nv = {
            let [a, b, c] = m.stats.lattice_cells;
            (a + 1) * (b + 1) * (c + 1) + a * b * c
        };
        assert!(
            m.stats.evaluated_vertices * 2 < nv,
            "{} of {nv} evaluated",
            m.stats.evaluated_vertices
        );
        let volume: f64 = m
            .tets
            .iter()
            .map(|t| {
                let [a, b, c, d] = t.map(|n| m.nodes[n as usize]);
                tet_signed_volume(a, b, c, d)
            })
            .sum();
        let rel = (volume - full.signed_volume()).abs() / full.signed_volume();
        assert!(rel < 0.03, "volume error {rel}");
        assert!(m.stats.bisected_cut_points > 0);
    }

    #[test]
    fn stuffing_is_deterministic_across_thread_counts() {
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let (a, _) = one.install(|| stuff_sphere(DVec3::ZERO, 1.0, 0.2));
        let (b, _) = stuff_sphere(DVec3::ZERO, 1.0, 0.2);
        assert_eq!(a.tets, b.tets);
        assert_eq!(a.nodes, b.nodes);
        assert_eq!(a.faces, b.faces);
    }

    #[test]
    fn empty_surface_and_bad_cell_size_are_errors() {
        let s = crate::TriMesh::default();
        let index = SurfaceIndex::new(&s);
        let fwn = FastWindingNumber::new(&index, 2.0);
        assert!(stuff(&fwn, 1.0, &Silent).is_err());
        let s = icosphere(DVec3::ZERO, 1.0, 1);
        let index = SurfaceIndex::new(&s);
        let fwn = FastWindingNumber::new(&index, 2.0);
        assert!(stuff(&fwn, -1.0, &Silent).is_err());
        assert!(stuff(&fwn, f64::NAN, &Silent).is_err());
        assert!(matches!(stuff(&fwn, 1e-6, &Silent), Err(Error::Limit(_))));
    }
}
