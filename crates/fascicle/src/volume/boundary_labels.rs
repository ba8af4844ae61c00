//! Checks of the tet mesh's boundary against the labelled input surface: attachments too small
//! for the cells, and the distance of the boundary from the surface. (The labels themselves
//! come from [`super::conform`].)

use glam::DVec3;
use rayon::prelude::*;

use crate::geom::SurfaceIndex;
use crate::surface::Label;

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
