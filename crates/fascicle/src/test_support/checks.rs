//! Checks shared by the tests of the stages that build closed surfaces (cut, tubes, printing,
//! rendering): closed, manifold, outward, as `inspect` and a direct edge count see it.

use std::collections::HashMap;

use crate::surface::TriMesh;

/// Panics unless `mesh` is closed, edge-manifold, consistently and outward oriented, with a
/// positive volume and no unreferenced or degenerate triangles.
pub(crate) fn assert_closed_outward(mesh: &TriMesh, what: &str) {
    assert!(mesh.validate().is_ok(), "{what}: {:?}", mesh.validate());
    assert!(!mesh.is_empty(), "{what}: no triangles");
    let mut directed: HashMap<(u32, u32), u32> = HashMap::new();
    for (i, t) in mesh.triangles.iter().enumerate() {
        assert!(
            t[0] != t[1] && t[1] != t[2] && t[0] != t[2],
            "{what}: triangle {i} repeats a vertex: {t:?}"
        );
        for k in 0..3 {
            *directed.entry((t[k], t[(k + 1) % 3])).or_default() += 1;
        }
    }
    for (&(a, b), &n) in &directed {
        assert_eq!(n, 1, "{what}: directed edge {a}->{b} used {n} times");
        assert_eq!(
            directed.get(&(b, a)).copied(),
            Some(1),
            "{what}: edge {a}->{b} has no opposite ({} at {:?})",
            directed.get(&(b, a)).copied().unwrap_or(0),
            mesh.vertices[a as usize]
        );
    }
    let v = mesh.signed_volume();
    assert!(v > 0.0, "{what}: signed volume {v} is not positive");
    // And the project's own inspection agrees.
    let r = crate::surface::inspect(mesh, &crate::Silent).expect("inspect");
    assert!(
        r.watertight && r.outward && r.closed && r.volume > 0.0,
        "{what}: inspect says watertight {} outward {} closed {} volume {} (non-manifold edges {}, vertices {}, inconsistent {}, self-intersections {})",
        r.watertight,
        r.outward,
        r.closed,
        r.volume,
        r.non_manifold_edges,
        r.non_manifold_vertices,
        r.inconsistent_edges,
        r.self_intersections
    );
    assert_eq!(
        r.non_manifold_edges + r.inconsistent_edges + r.boundary_edges,
        0,
        "{what}"
    );
}

/// Number of connected components (by shared vertices).
pub(crate) fn components(mesh: &TriMesh) -> usize {
    crate::surface::topology::connected_components(&mesh.triangles, mesh.vertices.len()).count
}
