//! Uniform red refinement: every tet into 8 (Bey, "Tetrahedral grid refinement", Computing 55,
//! 1995): four corner tets, and the inner octahedron split along its shortest diagonal.
//!
//! New nodes are edge midpoints. Midpoints of boundary edges are projected onto the input
//! surface (closest point) so the refined boundary follows the surface instead of the coarse
//! facets; a projection that would invert a tet, or flatten it below
//! [`MIN_PROJECTED_VOLUME`] of its volume before projection, is undone for that midpoint
//! (counted in the report). Boundary faces split into four and keep their label and group; tets keep their
//! group. O(n log n) per level (edges by sorting), parallel.

use glam::DVec3;
use rayon::prelude::*;
use serde::Serialize;

use super::{tet_signed_volume, TetMesh};
use crate::error::{Error, Result};
use crate::geom::SurfaceIndex;
use crate::options::OptionName;
use crate::progress::{check_cancelled, Progress};

/// The smallest fraction of its unprojected volume a tet may keep when boundary midpoints are
/// projected onto the surface. A tet whose four nodes come to lie on one flat part of the
/// surface (a cut cap) is flattened to a sliver of positive but rounding-sized volume, and the
/// next level's children of such a sliver come out inverted (the biceps phantom read from STL,
/// `--resolution 16 --refine 3`: 8 tets); keeping a thousandth of the volume keeps the children
/// well clear of rounding.
pub const MIN_PROJECTED_VOLUME: f64 = 1e-3;

/// What refinement did.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct RefineReport {
    pub levels: usize,
    /// Boundary midpoints moved onto the surface, over all levels.
    pub projected_midpoints: usize,
    /// Boundary midpoints left unprojected because projecting would invert (or flatten) a tet.
    pub unprojected_midpoints: usize,
}

/// Refines `levels` times (tet count times `8^levels`), projecting boundary midpoints onto
/// `surface` when given. Errors when the result would exceed `max_tets`.
pub fn refine(
    mesh: &TetMesh,
    levels: usize,
    surface: Option<&SurfaceIndex>,
    max_tets: usize,
    progress: &dyn Progress,
) -> Result<(TetMesh, RefineReport)> {
    let estimate = (mesh.tets.len() as f64) * 8f64.powi(levels as i32);
    if estimate > max_tets as f64 {
        return Err(Error::Limit(format!(
            "refining {} tets {levels} times gives {estimate:.0} tets, above the limit of \
             {max_tets}; use a lower {} or a larger {}",
            mesh.tets.len(),
            OptionName::Refine,
            OptionName::CellSize
        )));
    }
    let mut report = RefineReport {
        levels,
        ..Default::default()
    };
    let mut current = mesh.clone();
    for level in 0..levels {
        progress.begin(&format!("refine {}/{levels}", level + 1), 0);
        let (next, projected, kept) = refine_once(&current, surface);
        progress.end();
        check_cancelled(progress)?;
        report.projected_midpoints += projected;
        report.unprojected_midpoints += kept;
        current = next;
    }
    Ok((current, report))
}

/// One level of red refinement: the refined mesh, the number of projected boundary midpoints
/// and the number left unprojected.
fn refine_once(mesh: &TetMesh, surface: Option<&SurfaceIndex>) -> (TetMesh, usize, usize) {
    let n = mesh.nodes.len() as u32;
    let edges = unique_edges(&mesh.tets);
    let edge_id = |a: u32, b: u32| -> u32 {
        let key = crate::geom::edges::undirected(a, b);
        // Every tet edge is in the list by construction.
        n + edges.binary_search(&key).unwrap_or(0) as u32
    };
    let reference: Vec<DVec3> = mesh
        .nodes
        .iter()
        .copied()
        .chain(
            edges
                .iter()
                .map(|&(a, b)| 0.5 * (mesh.nodes[a as usize] + mesh.nodes[b as usize])),
        )
        .collect();
    // Boundary midpoints and their projections.
    let mut boundary: Vec<u32> = mesh
        .faces
        .iter()
        .flat_map(|f| [(f[0], f[1]), (f[1], f[2]), (f[2], f[0])])
        .map(|(a, b)| edge_id(a, b))
        .collect();
    boundary.par_sort_unstable();
    boundary.dedup();
    let mut nodes = reference.clone();
    if let Some(index) = surface {
        let projected: Vec<DVec3> = boundary
            .par_iter()
            .map(|&m| {
                index
                    .closest_point(reference[m as usize])
                    .map_or(reference[m as usize], |c| c.point)
            })
            .collect();
        for (&m, p) in boundary.iter().zip(projected) {
            nodes[m as usize] = p;
        }
    }
    let tets: Vec<[u32; 4]> = mesh
        .tets
        .par_iter()
        .with_min_len(1024)
        .flat_map_iter(|&t| children(t, &edge_id, &reference))
        .collect();
    let kept = if surface.is_some() {
        undo_inverting_projections(&mut nodes, &reference, &tets, &boundary)
    } else {
        0
    };
    let projected = if surface.is_some() {
        boundary.len() - kept
    } else {
        0
    };
    let mut faces = Vec::with_capacity(4 * mesh.faces.len());
    let mut face_group = Vec::with_capacity(4 * mesh.faces.len());
    let mut face_label = Vec::with_capacity(4 * mesh.faces.len());
    for (i, &[a, b, c]) in mesh.faces.iter().enumerate() {
        let (ab, bc, ca) = (edge_id(a, b), edge_id(b, c), edge_id(c, a));
        faces.extend([[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]);
        face_group.extend([mesh.face_group[i]; 4]);
        face_label.extend([mesh.face_label[i]; 4]);
    }
    let tet_group = mesh
        .tet_group
        .iter()
        .flat_map(|&g| std::iter::repeat_n(g, 8))
        .collect();
    let out = TetMesh {
        node_tags: (1..=nodes.len() as u64).collect(),
        tet_tags: (1..=tets.len() as u64).collect(),
        nodes,
        tets,
        tet_group,
        faces,
        face_group,
        face_label,
        groups: mesh.groups.clone(),
    };
    (out, projected, kept)
}

/// Sorted unique edges `(min, max)` of the tets. O(n log n), parallel sort.
pub fn unique_edges(tets: &[[u32; 4]]) -> Vec<(u32, u32)> {
    let mut edges: Vec<(u32, u32)> = tets
        .par_iter()
        .flat_map_iter(|t| {
            let t = *t;
            [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)]
                .map(move |(i, j)| crate::geom::edges::undirected(t[i], t[j]))
        })
        .collect();
    edges.par_sort_unstable();
    edges.dedup();
    edges
}

/// The eight children of a positively oriented tet, positively oriented in the reference
/// (unprojected) configuration.
fn children(t: [u32; 4], edge_id: &impl Fn(u32, u32) -> u32, reference: &[DVec3]) -> [[u32; 4]; 8] {
    let [x0, x1, x2, x3] = t;
    let m = |a, b| edge_id(a, b);
    let (x01, x02, x03) = (m(x0, x1), m(x0, x2), m(x0, x3));
    let (x12, x13, x23) = (m(x1, x2), m(x1, x3), m(x2, x3));
    let p = |i: u32| reference[i as usize];
    // Opposite pairs of the inner octahedron; split along the shortest.
    let pairs = [(x01, x23), (x02, x13), (x03, x12)];
    let shortest = (0..3)
        .min_by(|&a, &b| {
            let la = (p(pairs[a].0) - p(pairs[a].1)).length_squared();
            let lb = (p(pairs[b].0) - p(pairs[b].1)).length_squared();
            la.total_cmp(&lb).then(a.cmp(&b))
        })
        .unwrap_or(0);
    let (d0, d1) = pairs[shortest];
    let (a, a2) = pairs[(shortest + 1) % 3];
    let (b, b2) = pairs[(shortest + 2) % 3];
    let ring = [a, b, a2, b2];
    let mut out = [
        [x0, x01, x02, x03],
        [x01, x1, x12, x13],
        [x02, x12, x2, x23],
        [x03, x13, x23, x3],
        [d0, d1, ring[0], ring[1]],
        [d0, d1, ring[1], ring[2]],
        [d0, d1, ring[2], ring[3]],
        [d0, d1, ring[3], ring[0]],
    ];
    for c in &mut out[4..] {
        if tet_signed_volume(p(c[0]), p(c[1]), p(c[2]), p(c[3])) < 0.0 {
            c.swap(2, 3);
        }
    }
    out
}

/// Moves projected midpoints back to their reference position where a tet containing them
/// has a volume of at most [`MIN_PROJECTED_VOLUME`] of its reference volume, until no tet
/// has; returns how many were moved back.
fn undo_inverting_projections(
    nodes: &mut [DVec3],
    reference: &[DVec3],
    tets: &[[u32; 4]],
    boundary: &[u32],
) -> usize {
    let volume = |at: &[DVec3], t: &[u32; 4]| {
        tet_signed_volume(
            at[t[0] as usize],
            at[t[1] as usize],
            at[t[2] as usize],
            at[t[3] as usize],
        )
    };
    let mut undone = 0;
    loop {
        let bad: Vec<u32> = tets
            .par_iter()
            .filter(|t| {
                let v = volume(nodes, t);
                v.is_nan() || v <= MIN_PROJECTED_VOLUME * volume(reference, t).max(0.0)
            })
            .flat_map_iter(|t| t.iter().copied())
            .filter(|n| boundary.binary_search(n).is_ok())
            .collect();
        let mut changed = false;
        for n in bad {
            if nodes[n as usize] != reference[n as usize] {
                nodes[n as usize] = reference[n as usize];
                undone += 1;
                changed = true;
            }
        }
        if !changed {
            return undone;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::Label;
    use crate::progress::Silent;
    use crate::volume::structured::box_mesh;

    #[test]
    fn refinement_multiplies_tets_by_eight_and_keeps_the_volume() {
        let m = box_mesh(DVec3::ZERO, DVec3::new(1.0, 2.0, 1.0), [2, 3, 2], |c| {
            if c.z > 0.999 {
                Label::Origin
            } else {
                Label::Free
            }
        });
        let (r, report) = refine(&m, 2, None, usize::MAX, &Silent).unwrap();
        assert_eq!(r.tets.len(), m.tets.len() * 64);
        assert_eq!(r.faces.len(), m.faces.len() * 16);
        assert_eq!(
            r.count_label(Label::Origin),
            m.count_label(Label::Origin) * 16
        );
        r.validate().unwrap();
        assert!((r.volume() - 2.0).abs() < 1e-12);
        assert_eq!(report.levels, 2);
        crate::volume::stuffing::tests::assert_valid(&r.nodes, &r.tets, &r.faces);
    }

    #[test]
    fn refinement_beyond_the_limit_is_refused() {
        let m = box_mesh(DVec3::ZERO, DVec3::ONE, [1, 1, 1], |_| Label::Free);
        let e = refine(&m, 3, None, 1000, &Silent).unwrap_err();
        assert!(matches!(e, Error::Limit(_)));
        assert!(e.to_string().contains("3072"), "{e}");
    }
}
