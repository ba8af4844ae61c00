//! Checks of the tet mesh's boundary against the labelled input surface: attachments too small
//! for the cells, stray pieces of an attachment, and the distance of the boundary from the
//! surface. (The labels themselves come from [`super::conform`].)

use glam::DVec3;
use rayon::prelude::*;

use crate::geom::Label;
use crate::geom::SurfaceIndex;

/// Where the input asks for an attachment label that no boundary face received (a cap smaller
/// than the cells), gives it to the boundary faces nearest to that label's input triangles
/// (those still free). Returns a warning per label so assigned. O(f log f + n log f).
pub fn ensure_labels_present(
    nodes: &[DVec3],
    faces: &[[u32; 3]],
    face_labels: &mut [Label],
    surface: &crate::surface::LabelledSurface,
) -> Vec<String> {
    let mut warnings = Vec::new();
    for (label, name) in [(Label::Origin, "origin"), (Label::Insertion, "insertion")] {
        let asked: Vec<usize> = (0..surface.labels.len())
            .filter(|&t| surface.labels[t] == label)
            .collect();
        if asked.is_empty() || face_labels.contains(&label) || faces.is_empty() {
            continue;
        }
        let boundary = crate::surface::TriMesh::new(nodes.to_vec(), faces.to_vec());
        let index = SurfaceIndex::new(&boundary);
        let nearest: Vec<u32> = asked
            .par_iter()
            .filter_map(|&t| {
                let [a, b, c] = surface.mesh.corners(t);
                index.closest_point((a + b + c) / 3.0).map(|cp| cp.triangle)
            })
            .collect();
        let mut given = 0;
        for f in nearest {
            if face_labels[f as usize] == Label::Free {
                face_labels[f as usize] = label;
                given += 1;
            }
        }
        warnings.push(format!(
            "the {name} attachment is smaller than the cells: labelled the {given} boundary \
             faces nearest to it"
        ));
    }
    warnings
}

/// The largest share of an attachment's area [`drop_stray_patches`] may set free.
pub const MAX_STRAY_AREA: f64 = 0.1;

/// Sets free the stray pieces of the attachments: for each attachment label, the boundary
/// faces that carry it form edge-connected patches; beyond as many patches as the input
/// surface's faces of that label form, the smaller ones are pieces the conforming left beside
/// a patch's rim (the raw triceps: an insertion of 1,975 faces and pieces of 5, 2 and 1), and
/// are set free when together they hold at most [`MAX_STRAY_AREA`] of the label's area.
/// Returns the number of faces set free. O(f log f).
pub fn drop_stray_patches(
    nodes: &[DVec3],
    faces: &[[u32; 3]],
    face_labels: &mut [Label],
    surface: &crate::surface::LabelledSurface,
) -> usize {
    let area = |f: &[u32; 3]| {
        let [a, b, c] = f.map(|v| nodes[v as usize]);
        0.5 * (b - a).cross(c - a).length()
    };
    let mut freed = 0;
    for label in [Label::Origin, Label::Insertion] {
        let wanted = patches(&surface.mesh.triangles, |t| surface.labels[t] == label).len();
        let mut found = patches(faces, |f| face_labels[f] == label);
        if wanted == 0 || found.len() <= wanted {
            continue;
        }
        let patch_area = |p: &Vec<usize>| p.iter().map(|&f| area(&faces[f])).sum::<f64>();
        found.sort_by(|a, b| {
            patch_area(b)
                .total_cmp(&patch_area(a))
                .then(a[0].cmp(&b[0]))
        });
        let total: f64 = found.iter().map(patch_area).sum();
        let strays = &found[wanted..];
        if strays.iter().map(patch_area).sum::<f64>() > MAX_STRAY_AREA * total {
            continue;
        }
        for &f in strays.iter().flatten() {
            face_labels[f] = Label::Free;
            freed += 1;
        }
    }
    freed
}

/// The edge-connected patches of the faces `keep` selects (face indices, each patch in
/// ascending order, patches by their first face).
pub(crate) fn patches(faces: &[[u32; 3]], keep: impl Fn(usize) -> bool) -> Vec<Vec<usize>> {
    let selected: Vec<usize> = (0..faces.len()).filter(|&f| keep(f)).collect();
    let mut edges: Vec<((u32, u32), u32)> = selected
        .iter()
        .enumerate()
        .flat_map(|(i, &f)| {
            let [a, b, c] = faces[f];
            [(a, b), (b, c), (c, a)].map(|(x, y)| ((x.min(y), x.max(y)), i as u32))
        })
        .collect();
    edges.sort_unstable();
    let mut sets = crate::union_find::UnionFind::new(selected.len());
    for pair in edges.windows(2) {
        if pair[0].0 == pair[1].0 {
            sets.union(pair[0].1, pair[1].1);
        }
    }
    let mut by_root: std::collections::BTreeMap<u32, Vec<usize>> = Default::default();
    for (i, &f) in selected.iter().enumerate() {
        by_root.entry(sets.find(i as u32)).or_default().push(f);
    }
    let mut out: Vec<Vec<usize>> = by_root.into_values().collect();
    out.sort_by_key(|p| p[0]);
    out
}

/// The sorted distinct nodes of the faces.
fn boundary_nodes(faces: &[[u32; 3]]) -> Vec<u32> {
    let mut on_boundary: Vec<u32> = faces.iter().flatten().copied().collect();
    on_boundary.par_sort_unstable();
    on_boundary.dedup();
    on_boundary
}

/// The largest distance from a boundary node to the input surface.
pub fn max_boundary_distance(nodes: &[DVec3], faces: &[[u32; 3]], index: &SurfaceIndex) -> f64 {
    boundary_nodes(faces)
        .par_iter()
        .with_min_len(256)
        .map(|&n| {
            index
                .closest_point(nodes[n as usize])
                .map_or(0.0, |c| c.distance)
        })
        .reduce(|| 0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::surface::{LabelledSurface, TriMesh};

    /// A strip of unit squares along x in the plane z = 0, two triangles each.
    fn strip(squares: u32) -> (Vec<DVec3>, Vec<[u32; 3]>) {
        let nodes = (0..=squares)
            .flat_map(|i| {
                [
                    DVec3::new(i as f64, 0.0, 0.0),
                    DVec3::new(i as f64, 1.0, 0.0),
                ]
            })
            .collect();
        let faces = (0..squares)
            .flat_map(|i| {
                let (a, b, c, d) = (2 * i, 2 * i + 1, 2 * i + 2, 2 * i + 3);
                [[a, c, b], [b, c, d]]
            })
            .collect();
        (nodes, faces)
    }

    #[test]
    fn pieces_beyond_the_inputs_patches_are_set_free() {
        let (nodes, faces) = strip(40);
        // The input: one insertion patch (squares 0-9), two origin patches (20-24, 30-34).
        let of = |f: usize| match f / 2 {
            0..=9 => Label::Insertion,
            20..=24 | 30..=34 => Label::Origin,
            _ => Label::Free,
        };
        let surface = LabelledSurface {
            mesh: TriMesh::new(nodes.clone(), faces.clone()),
            labels: (0..faces.len()).map(of).collect(),
        };
        // The mesh's boundary: the same, and a stray insertion square at 12 (not
        // edge-connected), which goes; the second origin patch stays.
        let mut labels: Vec<Label> = (0..faces.len()).map(of).collect();
        labels[24] = Label::Insertion;
        labels[25] = Label::Insertion;
        assert_eq!(drop_stray_patches(&nodes, &faces, &mut labels, &surface), 2);
        assert_eq!(labels, surface.labels);
        // Pieces that hold more than a tenth of the label's area are kept.
        labels[24..30].fill(Label::Insertion);
        assert_eq!(drop_stray_patches(&nodes, &faces, &mut labels, &surface), 0);
        assert_eq!(patches(&faces, |f| labels[f] == Label::Insertion).len(), 2);
    }
}
