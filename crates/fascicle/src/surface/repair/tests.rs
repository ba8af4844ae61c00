//! Acceptance tests of repair (welding, hole filling, orientation), checked with `inspect`.

use glam::DVec3;

use super::*;
use crate::progress::Silent;
use crate::random::SplitMix64;
use crate::surface::inspect::{inspect, InspectReport};
use crate::surface::phantom::fe_export::{
    element_faces, fan_tetrahedra, voxel_tetrahedra, FaceExport,
};
use crate::surface::phantom::{defects, phantom, PhantomKind, PhantomOptions};

const RESOLUTION: usize = 8;

fn clean(kind: PhantomKind) -> TriMesh {
    phantom(
        kind,
        &PhantomOptions {
            resolution: RESOLUTION,
            ..PhantomOptions::default()
        },
    )
    .unwrap()
}

fn run(m: &TriMesh, options: &RepairOptions) -> (TriMesh, RepairReport) {
    repair(m, options, &Silent).unwrap_or_else(|e| panic!("repair failed: {e}"))
}

fn check(m: &TriMesh) -> InspectReport {
    let r = inspect(m, &Silent).unwrap();
    assert!(r.watertight, "not watertight: {r:#?}");
    assert!(r.outward && r.components == 1, "{r:#?}");
    r
}

/// Shuffles the triangles (a soup's order says nothing).
fn shuffled(mut m: TriMesh, seed: u64) -> TriMesh {
    let mut order: Vec<usize> = (0..m.len()).collect();
    SplitMix64::new(seed).shuffle(&mut order);
    m.triangles = order.iter().map(|&t| m.triangles[t]).collect();
    m.face_groups = order.iter().map(|&t| m.face_groups[t]).collect();
    m
}

#[test]
fn fe_export_of_the_cylinder_repairs_to_the_clean_volume() {
    let cyl = clean(PhantomKind::Cylinder);
    let (nodes, tets) = fan_tetrahedra(&cyl, DVec3::new(0.0, 0.0, 50.0));
    for export in [FaceExport::PerElementInward, FaceExport::UniqueInward] {
        let faces = element_faces(&nodes, &tets, export);
        let soup = shuffled(defects::unweld(&faces), 5);
        let (m, r) = run(&soup, &RepairOptions::default());
        check(&m);
        let v = cyl.signed_volume();
        assert!((m.signed_volume() - v).abs() <= 0.005 * v, "{export:?}");
        assert_eq!(m.len(), cyl.len(), "{export:?}: the skin is the phantom");
        assert_eq!(r.interior_faces_removed, 3 * cyl.len() / 2, "{export:?}");
        assert!(r.inverted && r.inverted_components == 1);
        assert_eq!((r.holes_filled, r.triangles_flipped), (0, 0));
        assert!(r.watertight && r.warnings.is_empty(), "{:?}", r.warnings);
        if export == FaceExport::PerElementInward {
            assert_eq!(r.duplicate_triangles_dropped, 3 * cyl.len() / 2);
        }
    }
}

#[test]
fn fe_export_of_the_spindle_repairs_to_the_clean_volume() {
    let spindle = clean(PhantomKind::Spindle);
    let centre = spindle.bounding_box().center();
    let (nodes, tets) = fan_tetrahedra(&spindle, centre);
    let faces = element_faces(&nodes, &tets, FaceExport::PerElementInward);
    let (m, _) = run(&faces, &RepairOptions::default());
    check(&m);
    let v = spindle.signed_volume();
    assert!((m.signed_volume() - v).abs() <= 0.005 * v);
}

#[test]
fn voxel_export_of_the_biceps_repairs_to_the_voxel_volume() {
    // 6 mm cubes whose centres are inside the biceps: a staircase with the two heads.
    let field = crate::surface::phantom::biceps::field;
    let inside = |c: DVec3| field(c) < 0.0 && c.z > 0.0 && c.z < 250.0;
    let (nodes, tets, volume) = voxel_tetrahedra(
        DVec3::new(-36.0, -30.0, 0.0),
        DVec3::new(36.0, 30.0, 252.0),
        [12, 10, 42],
        inside,
    );
    let faces = element_faces(&nodes, &tets, FaceExport::PerElementInward);
    let (m, r) = run(
        &faces,
        &RepairOptions {
            components: ComponentPolicy::All,
            ..RepairOptions::default()
        },
    );
    let report = inspect(&m, &Silent).unwrap();
    assert!(report.watertight && report.outward, "{report:#?}");
    // Exact but for the hair by which the copies of pinched corners moved apart.
    let error = (m.signed_volume() - volume).abs() / volume;
    assert!(error <= 1e-6, "{error:e}");
    assert!(r.interior_faces_removed > 0 && r.holes_filled == 0);
}

#[test]
fn voxels_touching_along_an_edge_and_at_a_corner_come_apart_as_closed_cubes() {
    // Cubes at (0,0,0), (1,1,0) (sharing an edge) and (2,2,1) (sharing a corner with the
    // second), as element faces.
    let cubes = [[0, 0, 0], [1, 1, 0], [2, 2, 1]];
    let inside = |c: DVec3| {
        cubes.iter().any(|k| {
            (c - DVec3::new(k[0] as f64 + 0.5, k[1] as f64 + 0.5, k[2] as f64 + 0.5)).length() < 0.1
        })
    };
    let (nodes, tets, volume) = voxel_tetrahedra(DVec3::ZERO, DVec3::splat(3.0), [3, 3, 3], inside);
    assert_eq!(volume, 3.0);
    let faces = element_faces(&nodes, &tets, FaceExport::UniqueInward);
    let options = RepairOptions {
        components: ComponentPolicy::All,
        ..RepairOptions::default()
    };
    let (m, r) = run(&faces, &options);
    let i = inspect(&m, &Silent).unwrap();
    assert_eq!(i.components, 3);
    assert!(i.watertight && i.outward, "{i:#?}");
    // The split copies moved a hair into their own cube (so that STL keeps them apart): the
    // volume is 3 to within that.
    assert!(
        (m.signed_volume() - 3.0).abs() < 1e-4,
        "{}",
        m.signed_volume()
    );
    assert_eq!(r.non_manifold_edges, 1);
    assert_eq!(r.non_manifold_edges_resolved, 1);
    // The edge's two vertices and the corner are each split once.
    assert_eq!(r.vertices_split, 3);
    assert_eq!(r.pinched_vertices_split, 1);
    // STL keeps only positions: the copies stay apart when the file is read back.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("cubes.stl");
    crate::surface::io::write_surface(&path, &m).unwrap();
    let back = inspect(&crate::surface::io::read_surface(&path).unwrap(), &Silent).unwrap();
    assert!(back.watertight, "{back:#?}");
    assert_eq!(back.duplicate_triangles, 0);
    assert_eq!(back.triangles, m.triangles.len());
    // Keeping the largest keeps one cube and names the two others.
    let (one, r1) = run(&faces, &RepairOptions::default());
    assert!((one.signed_volume() - 1.0).abs() < 1e-12);
    assert_eq!(r1.components_dropped.len(), 2);
    assert!(r1.warnings.iter().any(|w| w.contains("dropped 2 others")));
}

#[test]
fn every_phantom_with_holes_soup_and_noise_repairs_watertight_and_outward() {
    for kind in PhantomKind::ALL {
        let options = PhantomOptions {
            resolution: RESOLUTION,
            holes: 5,
            soup: true,
            noise: 0.3,
            seed: 11,
        };
        let scan = phantom(kind, &options).unwrap();
        let (m, r) = run(&scan, &RepairOptions::default());
        let i = check(&m);
        assert_eq!(r.holes_filled, 5, "{kind}");
        assert!(r
            .holes
            .iter()
            .all(|h| h.method == FillMethod::MinimumWeight));
        assert_eq!(i.boundary_loops, 0);
        assert!(r.watertight, "{kind}: {:?}", r.warnings);
        // Groups kept, patches in `filled`.
        for g in ["surface", "origin", "insertion", FILLED_GROUP] {
            assert!(m.group_index(g).is_some(), "{kind}: group {g}");
        }
        let filled = m.group_index(FILLED_GROUP).unwrap();
        let patch_triangles = m.face_groups.iter().filter(|&&g| g == filled).count();
        assert_eq!(
            patch_triangles,
            r.holes.iter().map(|h| h.patch_triangles).sum::<usize>()
        );
        // The STL of it (positions only) reads back as the same watertight surface.
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("repaired.stl");
        crate::surface::io::write_surface(&path, &m).unwrap();
        let back = check(&crate::surface::io::read_surface(&path).unwrap());
        assert!(back.watertight, "{kind}: {back:#?}");
        assert_eq!(
            (back.triangles, back.duplicate_triangles),
            (m.len(), 0),
            "{kind}"
        );
    }
}

#[test]
fn cylinder_holes_are_filled_with_the_removed_area_and_the_clean_volume() {
    let whole = clean(PhantomKind::Cylinder);
    let holed = phantom(
        PhantomKind::Cylinder,
        &PhantomOptions {
            resolution: RESOLUTION,
            holes: 5,
            seed: 4,
            ..PhantomOptions::default()
        },
    )
    .unwrap();
    let removed = whole.area() - holed.area();
    assert!(removed > 0.0);
    let (m, r) = run(&holed, &RepairOptions::default());
    check(&m);
    assert!(
        (r.filled_area - removed).abs() <= 0.02 * removed,
        "filled {} vs removed {removed}",
        r.filled_area
    );
    let v = whole.signed_volume();
    assert!((m.signed_volume() - v).abs() <= 0.005 * v);
    for h in &r.holes {
        assert!(h.vertices >= 5 && h.perimeter > 0.0 && h.patch_area > 0.0);
        let c = DVec3::from_array(h.centroid);
        assert!(
            (c.truncate().length() - 20.0).abs() < 1.0,
            "hole on the side"
        );
    }
}

#[test]
fn a_missing_cap_is_filled_flat_by_a_membrane_and_domed_by_a_thin_plate() {
    // The cylinder without its top cap: a hole of the whole rim (8% of the area).
    let whole = clean(PhantomKind::Cylinder);
    let mut open = whole.clone();
    let top = open.group_index("origin").unwrap();
    let keep: Vec<bool> = open.face_groups.iter().map(|&g| g != top).collect();
    edit::retain_triangles(&mut open, &keep);
    let disk = whole.area() - open.area();
    let with = |fairing: Fairing| {
        let mut o = RepairOptions::default();
        o.holes.fairing = fairing;
        let (m, r) = run(&open, &o);
        check(&m);
        assert_eq!(r.holes_filled, 1);
        assert!(r.holes[0].patch_vertices > 20, "refined: {:?}", r.holes[0]);
        r.filled_area
    };
    // A planar rim: the membrane is the flat cap that was removed.
    let flat = with(Fairing::Harmonic);
    assert!((flat - disk).abs() < 1e-6 * disk, "{flat} vs {disk}");
    // The thin plate meets the vertical wall with its slope: a dome, less than a hemisphere.
    let dome = with(Fairing::Biharmonic);
    assert!(dome > 1.05 * disk && dome < 2.0 * disk, "{dome}");
}

#[test]
fn a_large_hole_in_the_side_is_faired_onto_the_cylinder() {
    // Remove every triangle within 7 mm of a point on the side: a hole about 14 mm across.
    let whole = clean(PhantomKind::Cylinder);
    let centre = DVec3::new(20.0, 0.0, 50.0);
    let mut holed = whole.clone();
    let keep: Vec<bool> = (0..holed.len())
        .map(|t| {
            let [a, b, c] = holed.corners(t);
            ((a + b + c) / 3.0).distance(centre) > 7.0
        })
        .collect();
    edit::retain_triangles(&mut holed, &keep);
    let removed = whole.area() - holed.area();
    let (m, r) = run(&holed, &RepairOptions::default());
    check(&m);
    assert_eq!(r.holes_filled, 1);
    let filled = m.group_index(FILLED_GROUP).unwrap();
    let mut worst = 0.0f64;
    for (t, &g) in m.triangles.iter().zip(&m.face_groups) {
        if g == filled {
            for v in t {
                let p = m.vertices[*v as usize];
                worst = worst.max((p.truncate().length() - 20.0).abs());
            }
        }
    }
    // The chord of a 14 mm wide hole on a radius-20 cylinder sags by about 1.2 mm.
    assert!(
        worst < 0.3,
        "patch vertices within {worst} mm of the cylinder"
    );
    assert!(
        (r.filled_area - removed).abs() < 0.02 * removed,
        "{} vs {removed}",
        r.filled_area
    );
}

#[test]
fn unrepairable_inputs_are_input_errors_saying_why() {
    let single = TriMesh::new(vec![DVec3::ZERO, DVec3::X, DVec3::Y], vec![[0, 1, 2]]);
    // An open, gently curved sheet: a 6 x 6 grid.
    let mut v = Vec::new();
    let mut t = Vec::new();
    for j in 0..7u32 {
        for i in 0..7u32 {
            let (x, y) = (i as f64, j as f64);
            v.push(DVec3::new(x, y, 0.05 * (x * x + y * y)));
        }
    }
    for j in 0..6u32 {
        for i in 0..6u32 {
            let a = i + 7 * j;
            t.push([a, a + 1, a + 8]);
            t.push([a, a + 8, a + 7]);
        }
    }
    let sheet = TriMesh::new(v, t);
    for (name, m) in [("single triangle", &single), ("open sheet", &sheet)] {
        let e = repair(m, &RepairOptions::default(), &Silent).unwrap_err();
        let text = e.to_string();
        assert!(matches!(e, Error::Input(_)), "{name}: {e:?}");
        assert!(
            text.contains("cannot close the surface")
                && text.contains("rim of an open surface")
                && text.contains("perimeter")
                && text.contains("around ("),
            "{name}: {text}"
        );
    }
    let empty = TriMesh::new(Vec::new(), Vec::new());
    let e = repair(&empty, &RepairOptions::default(), &Silent).unwrap_err();
    assert!(e.to_string().contains("no triangles"));
    let bad = TriMesh::new(vec![DVec3::ZERO], vec![[0, 0, 7]]);
    assert!(matches!(
        repair(&bad, &RepairOptions::default(), &Silent),
        Err(Error::Input(_))
    ));
    let nan = TriMesh::new(vec![DVec3::NAN, DVec3::X, DVec3::Y], vec![[0, 1, 2]]);
    assert!(matches!(
        repair(&nan, &RepairOptions::default(), &Silent),
        Err(Error::Input(_))
    ));
    // Without hole filling, the rims are named.
    let holed = phantom(
        PhantomKind::Cylinder,
        &PhantomOptions {
            resolution: RESOLUTION,
            holes: 2,
            ..PhantomOptions::default()
        },
    )
    .unwrap();
    let o = RepairOptions {
        fill_holes: false,
        ..RepairOptions::default()
    };
    let e = repair(&holed, &o, &Silent).unwrap_err().to_string();
    assert!(
        e.contains("not closed") && e.contains("hole filling is off"),
        "{e}"
    );
}

#[test]
fn nearly_coincident_corners_are_welded_within_the_tolerance() {
    let cyl = clean(PhantomKind::Cylinder);
    let mut soup = defects::unweld(&cyl);
    let mut rng = SplitMix64::new(9);
    for p in &mut soup.vertices {
        *p += 1e-8 * DVec3::new(rng.next_signed(), rng.next_signed(), rng.next_signed());
    }
    let (m, r) = run(&soup, &RepairOptions::default());
    check(&m);
    assert!(r.weld.boundary_edges_exact > 0 && r.weld.boundary_edges == 0);
    assert_eq!(m.vertices.len(), cyl.vertices.len());
    assert_eq!(r.holes_filled, 0);
    assert_eq!(r.vertices_welded, soup.vertices.len() - cyl.vertices.len());
}

#[test]
fn scrambled_orientation_is_made_consistent_and_outward() {
    let fan = clean(PhantomKind::Fan);
    let mut m = fan.clone();
    m.flip();
    let mut rng = SplitMix64::new(2);
    let mut flipped = 0;
    for t in &mut m.triangles {
        if rng.next_f64() < 0.2 {
            t.swap(1, 2);
            flipped += 1;
        }
    }
    let (out, r) = run(&m, &RepairOptions::default());
    check(&out);
    assert_eq!(r.triangles_flipped, flipped);
    assert!(r.inverted);
    assert_eq!(out.triangles, fan.triangles);
}

#[test]
fn smoothing_in_repair_keeps_the_volume() {
    let noisy = phantom(
        PhantomKind::Cylinder,
        &PhantomOptions {
            resolution: RESOLUTION,
            noise: 0.5,
            holes: 2,
            seed: 8,
            ..PhantomOptions::default()
        },
    )
    .unwrap();
    let options = RepairOptions {
        smooth: SmoothOptions {
            iterations: 5,
            ..SmoothOptions::default()
        },
        ..RepairOptions::default()
    };
    let (m, r) = run(&noisy, &options);
    check(&m);
    let s = r.smoothing.as_ref().unwrap();
    assert_eq!(s.iterations, 5);
    assert!(r.relative_volume_change.abs() <= 0.005, "{s:?}");
    assert!(s.max_displacement > 0.0);
}

#[test]
fn repair_is_identical_for_any_thread_count() {
    let scan = phantom(
        PhantomKind::Biceps,
        &PhantomOptions {
            resolution: RESOLUTION,
            holes: 3,
            soup: true,
            noise: 0.2,
            seed: 6,
        },
    )
    .unwrap();
    let with = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| run(&scan, &RepairOptions::default()))
    };
    let (a, ra) = with(1);
    let (b, rb) = with(3);
    assert_eq!(a, b);
    assert_eq!(ra, rb);
    let json = serde_json::to_string(&ra).unwrap();
    for key in ["holes_filled", "watertight", "triangles", "components_kept"] {
        assert!(json.contains(key), "{key}");
    }
}

/// Holes with the defects a scan brings beside them (issue: a peer's test corpus): a hole
/// whose border passes a vertex twice (two quads touching at a corner), duplicated triangles
/// beside a hole's rim, a fin hanging off a rim edge and a triangle laid over a rim. Each
/// repairs to the clean cylinder's volume: the fill spans the hole, not the defect.
#[test]
fn holes_with_pinched_borders_duplicates_and_fins_repair_to_the_clean_volume() {
    let clean = crate::test_support::capped_cylinder(20.0, 80.0, 48, 32);
    let volume = clean.signed_volume();
    let side_quads = |m: &TriMesh| -> Vec<[usize; 2]> {
        // Pairs of side triangles that share an edge and form a flat quad (the cylinder's
        // triangles come in such pairs along its side).
        let edges = crate::surface::topology::EdgeMap::new(&m.triangles);
        let mut pairs = Vec::new();
        for e in 0..edges.len() {
            if let [a, b] = edges.edge(e) {
                let (s, t) = (a.triangle as usize, b.triangle as usize);
                let n = |k: usize| {
                    let [p, q, r] = m.corners(k);
                    crate::geom::triangle::area_vector(p, q, r).normalize()
                };
                let on_side = |k: usize| m.corners(k).iter().all(|p| p.z > 1.0 && p.z < 79.0);
                if on_side(s) && on_side(t) && n(s).dot(n(t)) > 1.0 - 1e-9 {
                    pairs.push([s.min(t), s.max(t)]);
                }
            }
        }
        pairs.sort_unstable();
        pairs
    };
    let quads = side_quads(&clean);
    assert!(quads.len() > 100);
    let without = |m: &TriMesh, drop: &[usize]| -> TriMesh {
        let keep: Vec<bool> = (0..m.len()).map(|t| !drop.contains(&t)).collect();
        let mut out = m.clone();
        edit::retain_triangles(&mut out, &keep);
        out
    };
    // Two quads that touch at one corner: a hole whose border passes that vertex twice.
    let vertices = |q: [usize; 2]| -> std::collections::BTreeSet<u32> {
        q.iter().flat_map(|&t| clean.triangles[t]).collect()
    };
    let corner_pair = quads
        .iter()
        .flat_map(|&a| quads.iter().map(move |&b| (a, b)))
        .find(|&(a, b)| vertices(a).intersection(&vertices(b)).count() == 1)
        .map(|(a, b)| [a[0], a[1], b[0], b[1]])
        .expect("two quads touching at a corner");
    let pinched = without(&clean, &corner_pair);
    // A hole with the triangles beside its rim listed twice.
    let mut duplicated = without(&clean, &quads[40]);
    for &t in &quads[41] {
        duplicated.triangles.push(clean.triangles[t]);
        duplicated.face_groups.push(0);
    }
    // A hole with a fin on its rim.
    let mut fin = without(&clean, &quads[70]);
    // A rim edge: an edge of the removed quad that a kept triangle also has.
    let removed = clean.triangles[quads[70][0]];
    let (a, b) = (0..3)
        .map(|k| (removed[k], removed[(k + 1) % 3]))
        .find(|&(a, b)| {
            fin.triangles
                .iter()
                .any(|t| t.contains(&a) && t.contains(&b))
        })
        .unwrap();
    // Folded away from the side (towards the axis at the rim's height), as a stray face is.
    let rim_z = 0.5 * (clean.vertices[a as usize].z + clean.vertices[b as usize].z);
    fin.vertices.push(DVec3::new(0.0, 0.0, rim_z));
    let x = fin.vertices.len() as u32 - 1;
    fin.triangles.push([a, b, x]);
    fin.face_groups.push(0);
    // A hole with a triangle laid over the surface from its rim (a scan's overlap, as on the
    // Stanford bunny): on the kept rim triangle's side of the rim edge ba, from b over the
    // next two triangles around b, running the surface's way. Its edges to the rim and to
    // the far vertex then have two and three triangles, and the hole's border is no simple
    // loop until the rim is peeled (before, repair stopped with "not a simple closed chain").
    let mut overlap = without(&clean, &quads[100]);
    let removed = clean.triangles[quads[100][0]];
    let kept_with = |m: &TriMesh, x: u32, y: u32, not: u32| -> Option<u32> {
        m.triangles
            .iter()
            .find(|t| t.contains(&x) && t.contains(&y) && !t.contains(&not))
            .and_then(|t| t.iter().copied().find(|&v| v != x && v != y))
    };
    let (a, b, c) = (0..3)
        .map(|k| (removed[k], removed[(k + 1) % 3]))
        .find_map(|(a, b)| {
            let third = removed.iter().copied().find(|&v| v != a && v != b).unwrap();
            kept_with(&overlap, a, b, third).map(|c| (a, b, c))
        })
        .unwrap();
    let q = kept_with(&overlap, b, c, a).unwrap();
    overlap.triangles.push([b, a, q]);
    overlap.face_groups.push(0);
    for (name, m, tolerance) in [
        ("pinched", pinched, 1e-9),
        ("duplicated", duplicated, 1e-9),
        ("fin", fin, 1e-9),
        // The peeled rings are filled over the curved side: within 0.1%, not exactly.
        ("overlap", overlap, 1e-3),
    ] {
        let (r, report) = run(&m, &RepairOptions::default());
        let i = inspect(&r, &Silent).unwrap();
        assert!(i.watertight, "{name}");
        assert!(
            (r.signed_volume() / volume - 1.0).abs() < tolerance,
            "{name}: {} vs {volume}",
            r.signed_volume()
        );
        if name == "fin" {
            assert_eq!(report.fins_dropped, 1);
        }
        if name == "overlap" {
            assert!(report.tangled_rim_triangles_dropped > 0);
        }
    }
}

mod random_defects {
    //! For random cylinders with random defects of the kinds scans bring (holes, duplicated
    //! triangles, flipped ones, fins on rims, triangles laid over the surface), repair either closes the surface or fails with a
    //! message that says where; it never panics.
    use super::*;
    use proptest::prelude::*;

    #[derive(Debug, Clone)]
    enum Defect {
        Remove(usize),
        Duplicate(usize),
        Flip(usize),
        Fin(usize, bool),
        Overlap(usize),
    }

    fn defect() -> impl Strategy<Value = Defect> {
        prop_oneof![
            (0usize..10_000).prop_map(Defect::Remove),
            (0usize..10_000).prop_map(Defect::Duplicate),
            (0usize..10_000).prop_map(Defect::Flip),
            ((0usize..10_000), any::<bool>()).prop_map(|(k, f)| Defect::Fin(k, f)),
            (0usize..10_000).prop_map(Defect::Overlap),
        ]
    }

    fn damaged(m: &TriMesh, defects: &[Defect]) -> TriMesh {
        let mut out = m.clone();
        let mut removed = vec![false; m.len()];
        for d in defects {
            let n = out.len();
            match *d {
                Defect::Remove(k) => removed[k % m.len()] = true,
                Defect::Duplicate(k) => {
                    out.triangles.push(out.triangles[k % n]);
                    out.face_groups.push(0);
                }
                Defect::Flip(k) => out.triangles[k % n].swap(1, 2),
                Defect::Fin(k, folded) => {
                    let [a, b, c] = out.triangles[k % n];
                    let [pa, pb, pc] = [a, b, c].map(|v| out.vertices[v as usize]);
                    let mid = 0.5 * (pa + pb);
                    // Folded: towards the inside; else in the triangle's own plane beyond ab.
                    let tip = if folded {
                        mid - 0.5
                            * (pa - pb).length()
                            * crate::geom::triangle::unit_normal(pa, pb, pc)
                    } else {
                        mid + (mid - pc)
                    };
                    out.vertices.push(tip);
                    out.triangles.push([b, a, out.vertices.len() as u32 - 1]);
                    out.face_groups.push(0);
                }
                Defect::Overlap(k) => {
                    // From edge ab of triangle k to a third vertex of another triangle at a.
                    let [a, b, _] = out.triangles[k % n];
                    let q = out
                        .triangles
                        .iter()
                        .filter(|t| t.contains(&a) && !t.contains(&b))
                        .flat_map(|t| t.iter().copied())
                        .find(|&v| v != a && v != b);
                    if let Some(q) = q {
                        out.triangles.push([a, b, q]);
                        out.face_groups.push(0);
                    }
                }
            }
        }
        removed.resize(out.len(), false);
        let keep: Vec<bool> = removed.iter().map(|&r| !r).collect();
        edit::retain_triangles(&mut out, &keep);
        out
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

        #[test]
        fn repair_closes_the_surface_or_says_where_it_cannot(
            segments in 8usize..32,
            rings in 4usize..16,
            defects in proptest::collection::vec(defect(), 1..8),
        ) {
            let clean = crate::test_support::capped_cylinder(10.0, 40.0, segments, rings);
            let m = damaged(&clean, &defects);
            match repair(&m, &RepairOptions::default(), &Silent) {
                Ok((r, _)) => {
                    let c = crate::surface::topology::EdgeMap::new(&r.triangles).counts();
                    prop_assert_eq!((c.boundary, c.non_manifold), (0, 0));
                    prop_assert!(r.signed_volume() > 0.0);
                }
                Err(e) => {
                    let e = e.to_string();
                    prop_assert!(e.contains('(') || e.contains("no triangle"), "{}", e);
                }
            }
        }
    }
}
