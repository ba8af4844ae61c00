//! Tests of isosurface stuffing (and `assert_valid`, the check of a tet mesh other modules'
//! tests use).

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
