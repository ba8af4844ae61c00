//! Filling holes, after Liepa 2003 ("Filling holes in meshes"): every boundary loop of a
//! manifold, consistently oriented surface is closed by a patch that is
//!
//! 1. triangulated with least weight ([`super::mwt`]; a centroid fan for loops longer than
//!    [`HoleOptions::max_mwt_vertices`], with a warning),
//! 2. refined to the density of the surrounding surface ([`super::refine_patch`]),
//! 3. faired to its curvature ([`super::fair_patch`]),
//!
//! and appended to the surface in the face group [`FILLED_GROUP`]. A loop is refused when its
//! patch would be larger than [`HoleOptions::max_area_fraction`] of the surface around it:
//! that is not a hole but the rim of an open sheet (or of a single triangle). Loops are
//! independent and are filled in parallel; results are appended in loop order
//! (deterministic). O(Σ n³) for the loop lengths n, plus O(n log n) for the surface.

use std::collections::{HashMap, HashSet};

use glam::DVec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::fair_patch::{fair_patch, Fairing, Neighbour};
use super::mwt::{fan_triangulation, minimum_weight_triangulation};
use super::patch::Patch;
use super::refine_patch::refine_patch;
use crate::error::{Error, Result};
use crate::options::OptionName;
use crate::progress::{check_cancelled, Progress};
use crate::surface::topology::{boundary_loops, connected_components, BoundaryLoop, EdgeMap};
use crate::surface::TriMesh;

/// The face group of the patches.
pub const FILLED_GROUP: &str = "filled";

/// The largest accepted [`HoleOptions::max_mwt_vertices`] (its tables take 20 bytes × n²).
pub const MAX_MWT_VERTICES: usize = 2000;

/// No patch gets more vertices than this, whatever its loop length.
pub const MAX_PATCH_VERTICES: usize = 5_000_000;

/// How holes are filled.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct HoleOptions {
    /// Refuse a hole whose patch area exceeds this fraction of the area of its component
    /// (before filling).
    pub max_area_fraction: f64,
    /// Loops with more vertices are triangulated by a fan instead of the O(n³) minimum-weight
    /// triangulation.
    pub max_mwt_vertices: usize,
    /// Refine patches to the surrounding density.
    pub refine: bool,
    /// How patches are faired.
    pub fairing: Fairing,
    /// At most this many vertices per patch, as a multiple of its loop length (caps the
    /// refinement of huge holes).
    pub max_vertices_per_loop_vertex: usize,
}

impl Default for HoleOptions {
    fn default() -> Self {
        HoleOptions {
            max_area_fraction: 0.4,
            max_mwt_vertices: 300,
            refine: true,
            fairing: Fairing::Biharmonic,
            max_vertices_per_loop_vertex: 200,
        }
    }
}

/// How a patch was triangulated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FillMethod {
    /// Liepa's minimum-weight triangulation.
    MinimumWeight,
    /// A fan around a new centre vertex (long loops).
    Fan,
}

/// One filled hole.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HoleReport {
    /// Vertices on the loop.
    pub vertices: usize,
    /// Length of the loop.
    pub perimeter: f64,
    /// Mean position of the loop vertices.
    pub centroid: [f64; 3],
    /// Triangles of the patch.
    pub patch_triangles: usize,
    /// Vertices added inside the loop.
    pub patch_vertices: usize,
    /// Area of the patch.
    pub patch_area: f64,
    /// The triangulation used.
    pub method: FillMethod,
}

/// What [`fill_holes`] did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FillOutcome {
    /// One report per hole, in loop order.
    pub holes: Vec<HoleReport>,
    /// Notes for the user (fans used, fairing failures).
    pub warnings: Vec<String>,
}

/// Fills every boundary loop of `mesh` (manifold and consistently oriented). Fails with
/// [`Error::Input`] naming the loops (centroid, perimeter, why) that cannot be closed.
pub fn fill_holes(
    mesh: &mut TriMesh,
    options: &HoleOptions,
    progress: &dyn Progress,
) -> Result<FillOutcome> {
    let edges = EdgeMap::new(&mesh.triangles);
    let loops = boundary_loops(&edges);
    if loops.is_empty() {
        return Ok(FillOutcome::default());
    }
    let context = SurfaceContext::new(mesh, &edges);
    progress.begin("repair: filling holes", loops.len() as u64);
    let results: Vec<std::result::Result<Filled, String>> = loops
        .par_iter()
        .map(|l| {
            let r = if progress.is_cancelled() {
                Err(String::from("cancelled"))
            } else {
                fill_one(mesh, &context, l, options)
            };
            progress.advance(1);
            r
        })
        .collect();
    progress.end();
    check_cancelled(progress)?;
    let failures: Vec<&String> = results.iter().filter_map(|r| r.as_ref().err()).collect();
    if !failures.is_empty() {
        let listed: Vec<&str> = failures.iter().take(5).map(|s| s.as_str()).collect();
        let more = if failures.len() > 5 {
            format!(" (and {} more)", failures.len() - 5)
        } else {
            String::new()
        };
        return Err(Error::input(format!(
            "cannot close the surface: {}{more}",
            listed.join("; ")
        )));
    }
    let group = mesh.group_index_or_insert(FILLED_GROUP);
    let mut outcome = FillOutcome::default();
    for filled in results.into_iter().flatten() {
        append_patch(mesh, &filled.patch, &filled.loop_vertices, group);
        if let Some(w) = filled.warning {
            outcome.warnings.push(w);
        }
        outcome.holes.push(filled.report);
    }
    Ok(outcome)
}

/// What the loops need from the surface around them.
struct SurfaceContext {
    /// Directed boundary edge `(from, to)` -> the third corner of its triangle.
    apex: HashMap<(u32, u32), u32>,
    /// Vertex adjacency (CSR).
    starts: Vec<u32>,
    adjacent: Vec<u32>,
    /// Per vertex, its component; per component, its area.
    component_of_vertex: Vec<u32>,
    component_area: Vec<f64>,
}

impl SurfaceContext {
    fn new(mesh: &TriMesh, edges: &EdgeMap) -> Self {
        let mut apex = HashMap::new();
        for e in 0..edges.len() {
            if let [h] = edges.edge(e) {
                let t = mesh.triangles[h.triangle as usize];
                apex.insert((h.from(), h.to()), t[(h.corner as usize + 2) % 3]);
            }
        }
        let (starts, adjacent) = edges.vertex_adjacency(mesh.vertices.len());
        let comps = connected_components(&mesh.triangles, mesh.vertices.len());
        let mut component_area = vec![0.0; comps.count];
        let mut component_of_vertex = vec![u32::MAX; mesh.vertices.len()];
        for (t, &c) in comps.of_triangle.iter().enumerate() {
            let p = mesh.corners(t);
            component_area[c as usize] += crate::geom::triangle::area(p[0], p[1], p[2]);
            for v in mesh.triangles[t] {
                component_of_vertex[v as usize] = c;
            }
        }
        SurfaceContext {
            apex,
            starts,
            adjacent,
            component_of_vertex,
            component_area,
        }
    }

    fn neighbours(&self, v: u32) -> &[u32] {
        &self.adjacent[self.starts[v as usize] as usize..self.starts[v as usize + 1] as usize]
    }
}

/// A filled loop before it is appended.
struct Filled {
    patch: Patch,
    /// The loop vertices in patch order (the loop, possibly reversed).
    loop_vertices: Vec<u32>,
    report: HoleReport,
    warning: Option<String>,
}

fn describe(l: &BoundaryLoop, positions: &[DVec3]) -> String {
    let c = l.centroid(positions);
    format!(
        "the boundary loop around ({:.3}, {:.3}, {:.3}) ({} vertices, perimeter {:.4})",
        c.x,
        c.y,
        c.z,
        l.vertices.len(),
        l.perimeter(positions)
    )
}

/// The vertices of a hole's loop in the order the surface traverses its edges, and the apex
/// (the third corner of the surface triangle) of each loop edge; an error when the loop is not
/// a simple closed chain of boundary edges or is inconsistently oriented.
fn oriented_loop(
    context: &SurfaceContext,
    l: &BoundaryLoop,
    positions: &[DVec3],
) -> std::result::Result<(Vec<u32>, Vec<DVec3>), String> {
    let mut vertices = l.vertices.clone();
    let distinct: HashSet<u32> = vertices.iter().copied().collect();
    if !l.closed || distinct.len() != vertices.len() || vertices.len() < 3 {
        return Err(format!(
            "{} is not a simple closed chain of boundary edges (the surface is not manifold \
             there)",
            describe(l, positions)
        ));
    }
    let n = vertices.len();
    // The loop must run the way the surface traverses its edges.
    if !context.apex.contains_key(&(vertices[0], vertices[1])) {
        vertices.reverse();
    }
    let mut apex = Vec::with_capacity(n);
    for i in 0..n {
        let key = (vertices[i], vertices[(i + 1) % n]);
        let Some(&w) = context.apex.get(&key) else {
            return Err(format!(
                "{} is inconsistently oriented",
                describe(l, positions)
            ));
        };
        apex.push(positions[w as usize]);
    }
    Ok((vertices, apex))
}

/// Per loop vertex, its surface neighbours (other loop vertices by loop index, the rest fixed
/// positions) and its mean distance to them; and the pairs of loop vertices that the surface
/// already joins (bridges a patch must not duplicate).
#[allow(clippy::type_complexity)]
fn loop_neighbourhood(
    context: &SurfaceContext,
    vertices: &[u32],
    positions: &[DVec3],
) -> (Vec<Vec<Neighbour>>, Vec<f64>, HashSet<(u32, u32)>) {
    let n = vertices.len();
    let local: HashMap<u32, u32> = vertices
        .iter()
        .enumerate()
        .map(|(i, &v)| (v, i as u32))
        .collect();
    let mut bridges: HashSet<(u32, u32)> = HashSet::new();
    let mut surface: Vec<Vec<Neighbour>> = Vec::with_capacity(n);
    let mut sigma = Vec::with_capacity(n);
    for (i, &v) in vertices.iter().enumerate() {
        let p = positions[v as usize];
        let around = context.neighbours(v);
        sigma.push(
            around
                .iter()
                .map(|&u| positions[u as usize].distance(p))
                .sum::<f64>()
                / around.len().max(1) as f64,
        );
        surface.push(
            around
                .iter()
                .map(|&u| match local.get(&u) {
                    Some(&j) => {
                        bridges.insert(((i as u32).min(j), (i as u32).max(j)));
                        Neighbour::Loop(j)
                    }
                    None => Neighbour::Fixed(positions[u as usize]),
                })
                .collect(),
        );
    }
    (surface, sigma, bridges)
}

/// Builds the patch of one loop, or says why it cannot be closed.
fn fill_one(
    mesh: &TriMesh,
    context: &SurfaceContext,
    l: &BoundaryLoop,
    options: &HoleOptions,
) -> std::result::Result<Filled, String> {
    let positions = &mesh.vertices;
    let (vertices, apex) = oriented_loop(context, l, positions)?;
    let n = vertices.len();
    let (surface, sigma, bridges) = loop_neighbourhood(context, &vertices, positions);
    let forbidden = |a: u32, b: u32| bridges.contains(&crate::geom::edges::undirected(a, b));
    let loop_points: Vec<DVec3> = vertices.iter().map(|&v| positions[v as usize]).collect();
    let (mut patch, method) = if n <= options.max_mwt_vertices {
        match minimum_weight_triangulation(&loop_points, &apex, |i, k| {
            forbidden(i as u32, k as u32)
        }) {
            Some(p) => (p, FillMethod::MinimumWeight),
            None => (fan(&loop_points)?, FillMethod::Fan),
        }
    } else {
        (fan(&loop_points)?, FillMethod::Fan)
    };
    let component = context.component_of_vertex[vertices[0] as usize];
    let around = context
        .component_area
        .get(component as usize)
        .copied()
        .unwrap_or(0.0);
    let area = patch.area();
    if area.is_nan() || area > options.max_area_fraction * around {
        return Err(format!(
            "{} would need a patch of area {:.4}, {:.0}% of the {:.4} of the surface around it \
             (the limit is {:.0}%): this is the rim of an open surface, not a hole; close it \
             in a modelling tool, or raise {}",
            describe(l, positions),
            area,
            100.0 * area / around.max(f64::MIN_POSITIVE),
            around,
            100.0 * options.max_area_fraction,
            OptionName::MaxHoleArea
        ));
    }
    if options.refine {
        let cap = n
            .saturating_mul(options.max_vertices_per_loop_vertex.max(1))
            .min(MAX_PATCH_VERTICES);
        refine_patch(&mut patch, &sigma, forbidden, cap);
    }
    let mut warning = (method == FillMethod::Fan).then(|| {
        format!(
            "{} was closed by a fan instead of a minimum-weight triangulation (longer than \
             {} vertices, or no triangulation avoids the surface's edges)",
            describe(l, positions),
            options.max_mwt_vertices
        )
    });
    if let Err(e) = fair_patch(&mut patch, &surface, options.fairing) {
        warning = Some(format!(
            "{}: {e}; the patch was left unfaired",
            describe(l, positions)
        ));
    }
    let report = HoleReport {
        vertices: n,
        perimeter: l.perimeter(positions),
        centroid: l.centroid(positions).to_array(),
        patch_triangles: patch.triangles.len(),
        patch_vertices: patch.interior_vertices(),
        patch_area: patch.area(),
        method,
    };
    Ok(Filled {
        patch,
        loop_vertices: vertices,
        report,
        warning,
    })
}

fn fan(points: &[DVec3]) -> std::result::Result<Patch, String> {
    fan_triangulation(points).ok_or_else(|| String::from("a loop of fewer than 3 vertices"))
}

/// Appends a patch: local loop vertex `i` is `loop_vertices[i]`, new vertices are appended.
fn append_patch(mesh: &mut TriMesh, patch: &Patch, loop_vertices: &[u32], group: u32) {
    let base = mesh.vertices.len() as u32;
    let nb = patch.boundary as u32;
    mesh.vertices
        .extend_from_slice(&patch.positions[patch.boundary..]);
    for t in &patch.triangles {
        let g = t.map(|v| {
            if v < nb {
                loop_vertices[v as usize]
            } else {
                base + (v - nb)
            }
        });
        mesh.triangles.push(g);
        mesh.face_groups.push(group);
    }
}
