//! Small edits of a [`TriMesh`] shared by the repair steps: keeping some triangles, dropping
//! vertices no triangle uses. Both keep the order of what remains, so results are
//! deterministic.

use crate::surface::TriMesh;

/// Keeps the triangles whose flag is true (with their face groups), in order. Vertices are
/// untouched. O(n).
pub fn retain_triangles(mesh: &mut TriMesh, keep: &[bool]) {
    let mut k = keep.iter();
    mesh.triangles.retain(|_| k.next().copied().unwrap_or(true));
    let mut k = keep.iter();
    mesh.face_groups
        .retain(|_| k.next().copied().unwrap_or(true));
}

/// Removes vertices that no triangle uses and renumbers the rest in their old order. Returns
/// the number removed. O(n).
pub fn remove_unreferenced_vertices(mesh: &mut TriMesh) -> usize {
    let mut used = vec![false; mesh.vertices.len()];
    for &v in mesh.triangles.iter().flatten() {
        used[v as usize] = true;
    }
    let mut new_index = vec![u32::MAX; mesh.vertices.len()];
    let mut kept = 0u32;
    for (v, &u) in used.iter().enumerate() {
        if u {
            new_index[v] = kept;
            kept += 1;
        }
    }
    let removed = mesh.vertices.len() - kept as usize;
    if removed == 0 {
        return 0;
    }
    let mut u = used.iter();
    mesh.vertices.retain(|_| *u.next().unwrap_or(&false));
    for t in &mut mesh.triangles {
        *t = t.map(|v| new_index[v as usize]);
    }
    removed
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    #[test]
    fn retain_and_compact_renumber_in_order() {
        let mut m = TriMesh::new(
            (0..6).map(|i| DVec3::splat(i as f64)).collect(),
            vec![[0, 1, 2], [3, 4, 5], [1, 4, 5]],
        );
        retain_triangles(&mut m, &[false, true, true]);
        assert_eq!(m.triangles, vec![[3, 4, 5], [1, 4, 5]]);
        assert_eq!(m.face_groups.len(), 2);
        assert_eq!(remove_unreferenced_vertices(&mut m), 2);
        assert_eq!(m.triangles, vec![[1, 2, 3], [0, 2, 3]]);
        assert_eq!(m.vertices[0], DVec3::splat(1.0));
        assert!(m.validate().is_ok());
    }
}
