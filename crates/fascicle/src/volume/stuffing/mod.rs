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

mod boundary;
mod cuts;
mod signs;
mod stencils;

use boundary::*;
use cuts::*;
use signs::*;
pub(super) use signs::{bcc_band, open_loop_boxes};
use stencils::*;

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
        let freedom = node_freedom(&source, &state);
        stats.smoothing = smooth_poor_tets(
            &mut nodes,
            &tets,
            &freedom,
            Some(fwn.index as &dyn Projection),
            SMOOTH_BELOW_DEG,
        );
        phase("smoothing", &mut stats);
        stats.warped_vertices = warped.len();
        let culprits = warped_culprits(&nodes, &tets, &source, &state);
        if culprits.is_empty() || round == MAX_UNWARP_ROUNDS {
            break (nodes, tets, faces);
        }
        for v in culprits {
            still[v as usize] = true;
        }
        round += 1;
    };
    stats.unwarped_vertices = still.iter().filter(|&&s| s).count();
    stats.inverted_tets = inverted_tets(&nodes, &tets);
    Ok(Stuffed {
        nodes,
        tets,
        faces,
        stats,
    })
}

/// Which output nodes smoothing may move: inside lattice vertices freely, the rest (warped
/// vertices and cut points, `source` at or past the lattice's vertex count) on the surface.
fn node_freedom(source: &[u32], state: &[i8]) -> Vec<Freedom> {
    source
        .iter()
        .map(|&s| {
            if state.get(s as usize) == Some(&PLUS) {
                Freedom::Free
            } else {
                Freedom::OnSurface
            }
        })
        .collect()
}

/// The warped lattice vertices (sorted, distinct) of the output tets still inverted or nearly
/// flat (quality below [`UNWARP_BELOW_DEG`]).
fn warped_culprits(nodes: &[DVec3], tets: &[[u32; 4]], source: &[u32], state: &[i8]) -> Vec<u32> {
    let floor = quality_at(UNWARP_BELOW_DEG);
    let mut culprits: Vec<u32> = tets
        .par_iter()
        .with_min_len(4096)
        .filter(|t| {
            let [a, b, c, d] = t.map(|n| nodes[n as usize]);
            quality_below(a, b, c, d, floor)
        })
        .flat_map_iter(|t| t.map(|n| source[n as usize]))
        .filter(|&s| state.get(s as usize) == Some(&ZERO))
        .collect();
    culprits.par_sort_unstable();
    culprits.dedup();
    culprits
}

/// The tets of non-positive (or NaN) volume.
fn inverted_tets(nodes: &[DVec3], tets: &[[u32; 4]]) -> usize {
    tets.par_iter()
        .filter(|t| {
            let [a, b, c, d] = t.map(|n| nodes[n as usize]);
            let v = tet_signed_volume(a, b, c, d);
            v.is_nan() || v <= 0.0
        })
        .count()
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

/// Tets whose smallest dihedral angle is below this (or largest above 180 minus this) have
/// their inside vertices smoothed ([`super::improve`]).
pub const SMOOTH_BELOW_DEG: f64 = 15.0;

/// Tets still below this after smoothing have their warped vertices left in place in the
/// next round (see [`stuff_lattice`]).
pub const UNWARP_BELOW_DEG: f64 = 0.0;

/// Rounds of un-warping vertices whose warp inverted a tet (see [`stuff_lattice`]).
const MAX_UNWARP_ROUNDS: usize = 8;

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
pub(crate) mod tests;
