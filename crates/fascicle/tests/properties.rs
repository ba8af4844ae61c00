//! Property tests of the geometry core: the fast winding number on random closed
//! shapes, the tet walk on random points, hole filling of random holes, and round trips of the
//! surface writers.

use fascicle::geom::winding_number::{winding_number_exact, FastWindingNumber};
use fascicle::geom::SurfaceIndex;
use fascicle::surface::phantom::{phantom, PhantomKind, PhantomOptions};
use fascicle::surface::repair::{repair, RepairOptions};
use fascicle::surface::{inspect, read_surface, write_surface, Label, TriMesh};
use fascicle::trace::locate::Locator;
use fascicle::volume::structured::box_mesh;
use fascicle::Silent;
use glam::{DMat3, DVec3};
use proptest::prelude::*;

/// A random rotation (from three angles), anisotropic scale and shift.
fn affine() -> impl Strategy<Value = (DMat3, DVec3)> {
    (
        (-3.2f64..3.2, -1.6f64..1.6, -3.2f64..3.2),
        (0.2f64..5.0, 0.2f64..5.0, 0.2f64..5.0),
        (-50.0f64..50.0, -50.0f64..50.0, -50.0f64..50.0),
    )
        .prop_map(|((a, b, c), (sx, sy, sz), (tx, ty, tz))| {
            let r = DMat3::from_euler(glam::EulerRot::ZYX, a, b, c);
            (
                r * DMat3::from_diagonal(DVec3::new(sx, sy, sz)),
                DVec3::new(tx, ty, tz),
            )
        })
}

/// The closed, outward surface of the unit cube [0,1]^3 mapped by `m` and `t`.
fn cube_surface(m: DMat3, t: DVec3) -> TriMesh {
    let corners: Vec<DVec3> = (0..8)
        .map(|i| DVec3::new((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64))
        .map(|p| m * p + t)
        .collect();
    let quads = [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ];
    let mut tris = Vec::new();
    for [a, b, c, d] in quads {
        tris.push([a, b, c]);
        tris.push([a, c, d]);
    }
    let mut mesh = TriMesh::new(corners, tris);
    if m.determinant() < 0.0 {
        mesh.flip();
    }
    mesh
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn winding_number_is_one_inside_and_zero_outside_a_random_box(
        (m, t) in affine(),
        inside in (0.05f64..0.95, 0.05f64..0.95, 0.05f64..0.95),
        outside in (1.2f64..3.0, -2.0f64..3.0, -2.0f64..3.0),
    ) {
        let mesh = cube_surface(m, t);
        let index = SurfaceIndex::new(&mesh);
        let w = FastWindingNumber::new(&index, 2.0);
        let p_in = m * DVec3::new(inside.0, inside.1, inside.2) + t;
        let p_out = m * DVec3::new(outside.0, outside.1, outside.2) + t;
        // Exact: the solid angles sum to 4 pi inside, 0 outside.
        prop_assert!((winding_number_exact(&mesh, p_in) - 1.0).abs() < 1e-9);
        prop_assert!(winding_number_exact(&mesh, p_out).abs() < 1e-9);
        // Fast (dipole expansion of far clusters): close to it, and the same side.
        prop_assert!((w.winding_number(p_in) - 1.0).abs() < 1e-2, "{}", w.winding_number(p_in));
        prop_assert!(w.winding_number(p_out).abs() < 1e-2, "{}", w.winding_number(p_out));
        prop_assert!(w.is_inside(p_in) && !w.is_inside(p_out));
    }

    #[test]
    fn tet_walk_locates_random_points_with_their_barycentric_coordinates(
        (m, t) in affine(),
        n in (1usize..5, 1usize..5, 1usize..5),
        points in proptest::collection::vec((0.0f64..1.0, 0.0f64..1.0, 0.0f64..1.0), 1..20),
        hint in 0u32..1000,
    ) {
        let mut mesh = box_mesh(DVec3::ZERO, DVec3::ONE, [n.0, n.1, n.2], |_| Label::Free);
        for p in &mut mesh.nodes {
            *p = m * *p + t;
        }
        if m.determinant() < 0.0 {
            for tet in &mut mesh.tets {
                tet.swap(0, 1);
            }
        }
        let locator = Locator::new(&mesh).unwrap();
        for (x, y, z) in points {
            let p = m * DVec3::new(x, y, z) + t;
            let hit = locator.locate(p, hint % mesh.tets.len() as u32);
            prop_assert!(hit.inside, "{p} not found");
            let corners = mesh.corners(hit.tet as usize);
            let back: DVec3 = (0..4).map(|i| corners[i] * hit.bary[i]).sum();
            prop_assert!(back.distance(p) < 1e-9 * (1.0 + p.length()), "{back} vs {p}");
            prop_assert!(hit.bary.iter().all(|&b| b > -1e-9));
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, ..ProptestConfig::default() })]

    #[test]
    fn random_holes_are_filled_to_a_watertight_surface_of_the_same_volume(
        holes in 1usize..6,
        seed in 0u64..1_000_000,
        kind in prop_oneof![Just(PhantomKind::Cylinder), Just(PhantomKind::Spindle), Just(PhantomKind::Fan)],
    ) {
        let clean = phantom(kind, &PhantomOptions { resolution: 10, ..PhantomOptions::default() }).unwrap();
        let holed = phantom(kind, &PhantomOptions { resolution: 10, holes, seed, ..PhantomOptions::default() }).unwrap();
        prop_assert_eq!(inspect(&holed, &Silent).unwrap().boundary_loops, holes);
        let (fixed, report) = repair(&holed, &RepairOptions::default(), &Silent).unwrap();
        prop_assert_eq!(report.holes_filled, holes);
        let check = inspect(&fixed, &Silent).unwrap();
        prop_assert!(check.watertight);
        let (v0, v1) = (clean.signed_volume(), fixed.signed_volume());
        prop_assert!((v1 - v0).abs() < 0.01 * v0, "volume {v1} vs {v0}");
    }

    #[test]
    fn surface_writers_round_trip_random_meshes(
        points in proptest::collection::vec((-1e3f64..1e3, -1e3f64..1e3, -1e3f64..1e3), 3..40),
        faces in proptest::collection::vec((0u32..1000, 0u32..1000, 0u32..1000), 1..60),
    ) {
        let n = points.len() as u32;
        let vertices: Vec<DVec3> = points.iter().map(|&(x, y, z)| DVec3::new(x, y, z)).collect();
        let triangles: Vec<[u32; 3]> = faces
            .iter()
            .map(|&(a, b, c)| [a % n, b % n, c % n])
            .filter(|t| t[0] != t[1] && t[1] != t[2] && t[0] != t[2])
            .collect();
        prop_assume!(!triangles.is_empty());
        let mesh = TriMesh::new(vertices, triangles);
        let dir = tempfile::tempdir().unwrap();
        for ext in ["obj", "ply", "stl"] {
            let path = dir.path().join(format!("m.{ext}"));
            write_surface(&path, &mesh).unwrap();
            let back = read_surface(&path).unwrap();
            prop_assert_eq!(back.len(), mesh.len(), "{}", ext);
            // Corner positions per triangle, in order (STL stores f32 coordinates).
            let tol = if ext == "stl" { 1e-3 } else { 0.0 };
            for t in 0..mesh.len() {
                let (a, b) = (mesh.corners(t), back.corners(t));
                for k in 0..3 {
                    prop_assert!(a[k].distance(b[k]) <= tol, "{}: {} vs {}", ext, a[k], b[k]);
                }
            }
        }
    }
}
