//! Acceptance tests of the phantoms (closed, outward, the stated volumes), checked with `inspect`.

use std::collections::HashMap;

use glam::DVec3;

use super::*;
use crate::progress::Silent;
use crate::surface::inspect::{inspect, InspectReport};

/// Small resolution for tests; the implicit shapes are capped at their `max_edge_length`.
const TEST_RESOLUTION: usize = 8;

fn options(resolution: usize) -> PhantomOptions {
    PhantomOptions {
        resolution,
        ..PhantomOptions::default()
    }
}

fn build(kind: PhantomKind, o: &PhantomOptions) -> TriMesh {
    phantom(kind, o).unwrap_or_else(|e| panic!("{kind}: {e}"))
}

fn report(m: &TriMesh) -> InspectReport {
    inspect(m, &Silent).unwrap()
}

/// Exact weld by bitwise position (the test's own, independent of `surface::weld`).
fn weld_exact(m: &TriMesh) -> TriMesh {
    let mut index: HashMap<[u64; 3], u32> = HashMap::new();
    let mut vertices = Vec::new();
    let remap: Vec<u32> = m
        .vertices
        .iter()
        .map(|p| {
            *index
                .entry(p.to_array().map(f64::to_bits))
                .or_insert_with(|| {
                    vertices.push(*p);
                    (vertices.len() - 1) as u32
                })
        })
        .collect();
    TriMesh {
        vertices,
        triangles: m
            .triangles
            .iter()
            .map(|t| t.map(|v| remap[v as usize]))
            .collect(),
        face_groups: m.face_groups.clone(),
        groups: m.groups.clone(),
    }
}

/// Triangles of group `name`.
fn group_triangles<'a>(m: &'a TriMesh, name: &str) -> Vec<&'a [u32; 3]> {
    let g = m.group_index(name).unwrap();
    m.triangles
        .iter()
        .zip(&m.face_groups)
        .filter(|(_, &x)| x == g)
        .map(|(t, _)| t)
        .collect()
}

fn positions(m: &TriMesh, tris: &[&[u32; 3]]) -> Vec<DVec3> {
    tris.iter()
        .flat_map(|t| t.map(|v| m.vertices[v as usize]))
        .collect()
}

/// Number of vertex-connected pieces among some triangles.
fn pieces(m: &TriMesh, tris: &[&[u32; 3]]) -> usize {
    let sub: Vec<[u32; 3]> = tris.iter().map(|t| **t).collect();
    crate::surface::topology::connected_components(&sub, m.vertices.len()).count
}

fn assert_sound(kind: PhantomKind, r: &InspectReport) {
    assert!(r.watertight, "{kind} not watertight:\n{r:#?}");
    assert_eq!(r.components, 1, "{kind}");
    assert_eq!(r.boundary_loops, 0, "{kind}");
    assert_eq!(r.inconsistent_edges, 0, "{kind}");
    assert_eq!(r.non_manifold_edges, 0, "{kind}");
    assert_eq!(r.non_manifold_vertices, 0, "{kind}");
    assert_eq!(r.self_intersections, 0, "{kind}");
    assert_eq!(r.degenerate_triangles, 0, "{kind}");
    assert_eq!(r.duplicate_triangles, 0, "{kind}");
    assert_eq!(r.unreferenced_vertices, 0, "{kind}");
    assert!(r.volume > 0.0 && r.outward, "{kind}");
}

#[test]
fn every_phantom_is_watertight_with_one_component_and_positive_volume() {
    for kind in PhantomKind::ALL {
        for resolution in [MIN_RESOLUTION, TEST_RESOLUTION, 12] {
            let m = build(kind, &options(resolution));
            assert_sound(kind, &report(&m));
        }
    }
}

#[test]
fn caps_are_flat_known_and_recoverable_by_geometry() {
    for kind in PhantomKind::ALL {
        let info = kind.info();
        let m = build(kind, &options(TEST_RESOLUTION));
        assert_eq!(m.groups, vec!["surface", "origin", "insertion"], "{kind}");
        if info.attachments.is_empty() {
            continue; // no caps: see whole_biceps_attachments_are_its_tendon_tips
        }
        let bbox = m.bounding_box();
        let mut cap_triangles = 0;
        for plane in &info.attachments {
            // The plane is an extreme of the surface along its axis.
            let extreme = if plane.outward > 0.0 {
                bbox.max[plane.axis]
            } else {
                bbox.min[plane.axis]
            };
            assert_eq!(extreme, plane.coordinate, "{kind}");
            // Exactly the triangles lying in the plane form the caps there, all of the
            // plane's group, with normals exactly along the outward normal.
            let group = m.group_index(plane.group()).unwrap();
            for (t, &g) in m.triangles.iter().zip(&m.face_groups) {
                let [a, b, c] = t.map(|v| m.vertices[v as usize]);
                let in_plane = [a, b, c].iter().all(|p| p[plane.axis] == plane.coordinate);
                if in_plane {
                    cap_triangles += 1;
                    assert_eq!(g, group, "{kind}: in-plane triangle of another group");
                    let n = crate::geom::triangle::area_vector(a, b, c);
                    assert!(
                        n[plane.axis] * plane.outward > 0.0,
                        "{kind}: cap faces inward"
                    );
                    for k in (0..3).filter(|&k| k != plane.axis) {
                        assert_eq!(n[k], 0.0, "{kind}");
                    }
                }
            }
        }
        let grouped = m.face_groups.iter().filter(|&&g| g != 0).count();
        assert_eq!(
            cap_triangles, grouped,
            "{kind}: a cap triangle off its plane"
        );
        assert!(!group_triangles(&m, ORIGIN_GROUP).is_empty(), "{kind}");
        assert!(!group_triangles(&m, INSERTION_GROUP).is_empty(), "{kind}");
    }
}

#[test]
fn cylinder_volume_within_one_percent() {
    let m = build(PhantomKind::Cylinder, &PhantomOptions::default());
    let r = report(&m);
    let exact = std::f64::consts::PI * 20.0 * 20.0 * 100.0;
    assert_eq!(
        PhantomKind::Cylinder.info().reference_volume.unwrap().value,
        exact
    );
    assert!((r.volume - exact).abs() < 0.01 * exact, "{}", r.volume);
    // Inscribed rings: slightly less than the smooth cylinder.
    assert!(r.volume < exact);
    let b = m.bounding_box();
    assert_eq!((b.min.z, b.max.z), (0.0, 100.0));
    assert!((b.max.x - 20.0).abs() < 1e-9 && (b.min.x + 20.0).abs() < 1e-9);
    assert_eq!(r.principal_axis, [0.0, 0.0, 1.0]);
    assert!((r.extent_along_axis - 100.0).abs() < 1e-9);
    // Origin on top.
    assert!(positions(&m, &group_triangles(&m, ORIGIN_GROUP))
        .iter()
        .all(|p| p.z == 100.0));
    assert!(positions(&m, &group_triangles(&m, INSERTION_GROUP))
        .iter()
        .all(|p| p.z == 0.0));
}

#[test]
fn swept_phantoms_match_their_reference_volumes() {
    for kind in [PhantomKind::Spindle, PhantomKind::Lbend, PhantomKind::Fan] {
        let reference = kind.info().reference_volume.unwrap().value;
        let v = report(&build(kind, &PhantomOptions::default())).volume;
        assert!(
            (v - reference).abs() < 0.01 * reference,
            "{kind}: {v} vs {reference}"
        );
        // Finer tessellation gets closer.
        let finer = report(&build(kind, &options(24))).volume;
        assert!((finer - reference).abs() < (v - reference).abs(), "{kind}");
    }
}

#[test]
fn implicit_phantom_volumes_converge_with_resolution() {
    for kind in [PhantomKind::Biceps, PhantomKind::Bipennate] {
        let coarse = report(&build(kind, &options(14))).volume;
        let fine = report(&build(kind, &options(20))).volume;
        assert!(
            (coarse - fine).abs() < 0.01 * fine,
            "{kind}: {coarse} vs {fine}"
        );
    }
}

#[test]
fn default_biceps_has_tens_of_thousands_of_triangles_at_most() {
    let m = build(PhantomKind::Biceps, &PhantomOptions::default());
    assert!((5_000..50_000).contains(&m.len()), "{}", m.len());
    let b = m.bounding_box();
    assert_eq!((b.min.z, b.max.z), (0.0, 250.0));
    // Belly about 40 mm wide.
    let belly: Vec<f64> = m
        .vertices
        .iter()
        .filter(|p| (p.z - 120.0).abs() < 3.0)
        .map(|p| p.x)
        .collect();
    let width = belly.iter().cloned().fold(f64::MIN, f64::max)
        - belly.iter().cloned().fold(f64::MAX, f64::min);
    assert!((width - 40.0).abs() < 2.0, "belly width {width}");
}

#[test]
fn biceps_has_two_separate_origin_caps_merging_into_one_insertion() {
    let m = build(PhantomKind::Biceps, &options(TEST_RESOLUTION));
    let origin = group_triangles(&m, ORIGIN_GROUP);
    let insertion = group_triangles(&m, INSERTION_GROUP);
    assert_eq!(pieces(&m, &origin), 2);
    assert_eq!(pieces(&m, &insertion), 1);
    assert!(positions(&m, &origin).iter().all(|p| p.z == 250.0));
    // One head on each side of the midline.
    let xs: Vec<f64> = positions(&m, &origin).iter().map(|p| p.x).collect();
    assert!(xs.iter().any(|&x| x < -8.0) && xs.iter().any(|&x| x > 8.0));
    assert!(
        xs.iter().all(|&x| x.abs() > 3.0),
        "the heads are apart at the caps"
    );
}

#[test]
fn bipennate_origin_is_a_central_strip_and_insertions_are_lateral_and_distal() {
    let m = build(PhantomKind::Bipennate, &options(TEST_RESOLUTION));
    let origin = positions(&m, &group_triangles(&m, ORIGIN_GROUP));
    let insertion_tris = group_triangles(&m, INSERTION_GROUP);
    let insertion = positions(&m, &insertion_tris);
    assert!(origin
        .iter()
        .all(|p| p.y == bipennate::ORIGIN_Y && p.x.abs() < 8.0));
    assert!(insertion
        .iter()
        .all(|p| p.x.abs() == bipennate::INSERTION_X));
    assert_eq!(pieces(&m, &insertion_tris), 2);
    let span = |ps: &[DVec3]| {
        let zs = ps.iter().map(|p| p.z);
        (
            zs.clone().fold(f64::MAX, f64::min),
            zs.fold(f64::MIN, f64::max),
        )
    };
    let (o0, o1) = span(&origin);
    let (i0, i1) = span(&insertion);
    assert!(o1 - o0 > 50.0, "origin strip runs along the length");
    assert!(i1 - i0 > 40.0);
    // Origin proximal, insertions distal: the fibres between them run obliquely.
    assert!(o0 > i0 + 30.0 && o1 > i1 + 30.0, "{o0} {o1} {i0} {i1}");
}

#[test]
fn fan_origin_is_wide_and_insertion_narrow() {
    let m = build(PhantomKind::Fan, &options(TEST_RESOLUTION));
    let width = |name: &str| {
        let xs: Vec<f64> = positions(&m, &group_triangles(&m, name))
            .iter()
            .map(|p| p.x)
            .collect();
        xs.iter().cloned().fold(f64::MIN, f64::max) - xs.iter().cloned().fold(f64::MAX, f64::min)
    };
    assert!(width(ORIGIN_GROUP) > 130.0);
    assert!(width(INSERTION_GROUP) < 17.0);
}

#[test]
fn lbend_caps_face_up_the_leg_and_along_the_run() {
    let m = build(PhantomKind::Lbend, &options(TEST_RESOLUTION));
    assert!(positions(&m, &group_triangles(&m, ORIGIN_GROUP))
        .iter()
        .all(|p| p.x == 100.0));
    assert!(positions(&m, &group_triangles(&m, INSERTION_GROUP))
        .iter()
        .all(|p| p.z == 0.0));
    let b = m.bounding_box();
    assert!((b.max.z - 110.0).abs() < 1e-9 && (b.min.x + 10.0).abs() < 1e-9);
}

#[test]
fn phantom_triangles_are_well_shaped() {
    for kind in PhantomKind::ALL {
        let m = build(kind, &PhantomOptions::default());
        let mut worst: f64 = 180.0;
        for t in 0..m.len() {
            let [a, b, c] = m.corners(t);
            for (p, q, r) in [(a, b, c), (b, c, a), (c, a, b)] {
                worst = worst.min((q - p).angle_between(r - p).to_degrees());
            }
        }
        // The whole biceps and the curved fan are polygonised on a rectilinear grid that is
        // fine in slabs around their tendons; where a slab crosses the coarse cells of the
        // belly the cells are long and so are some triangles (3.5 and 9.5 degrees at the
        // default resolution).
        let floor = if matches!(kind, PhantomKind::BicepsWhole | PhantomKind::CurvedFan) {
            3.0
        } else {
            10.0
        };
        assert!(worst > floor, "{kind}: smallest angle {worst:.1} degrees");
    }
}

#[test]
fn holes_leave_exactly_that_many_boundary_loops_away_from_the_caps() {
    for kind in PhantomKind::ALL {
        let whole = build(kind, &options(TEST_RESOLUTION));
        for holes in [3, 5] {
            let o = PhantomOptions {
                holes,
                ..options(TEST_RESOLUTION)
            };
            let m = build(kind, &o);
            let r = report(&m);
            assert_eq!(r.boundary_loops, holes, "{kind}");
            assert!(r.loops.iter().all(|l| l.closed && l.vertices >= 3));
            assert_eq!((r.components, r.non_manifold_edges), (1, 0), "{kind}");
            assert_eq!((r.inconsistent_edges, r.self_intersections), (0, 0));
            assert_eq!(r.unreferenced_vertices, 0);
            assert!(!r.watertight);
            // Caps untouched.
            for name in [ORIGIN_GROUP, INSERTION_GROUP] {
                assert_eq!(
                    group_triangles(&m, name).len(),
                    group_triangles(&whole, name).len()
                );
            }
            assert_eq!(m.vertices.len(), whole.vertices.len() - holes);
        }
    }
}

#[test]
fn too_many_holes_is_an_error_naming_the_limit() {
    let o = PhantomOptions {
        holes: usize::MAX,
        ..options(MIN_RESOLUTION)
    };
    let e = phantom(PhantomKind::Cylinder, &o).unwrap_err().to_string();
    assert!(
        e.contains("holes fit") && e.contains("`phantom.resolution`"),
        "{e}"
    );
}

#[test]
fn two_appended_phantoms_are_two_components() {
    let mut a = build(PhantomKind::Cylinder, &options(TEST_RESOLUTION));
    let mut b = build(PhantomKind::Spindle, &options(TEST_RESOLUTION));
    for p in &mut b.vertices {
        *p += DVec3::new(100.0, 0.0, 0.0);
    }
    a.append(&b);
    let r = report(&a);
    assert_eq!(r.components, 2);
    assert!(r.watertight);
    assert_eq!(a.groups.len(), 3, "groups merged by name");
}

#[test]
fn soup_has_three_vertices_per_triangle_and_welds_back_exactly() {
    for kind in PhantomKind::ALL {
        let welded = build(kind, &options(TEST_RESOLUTION));
        let o = PhantomOptions {
            soup: true,
            ..options(TEST_RESOLUTION)
        };
        let soup = build(kind, &o);
        assert_eq!(soup.vertices.len(), 3 * soup.len(), "{kind}");
        assert_eq!(soup.len(), welded.len());
        assert_eq!(soup.face_groups, welded.face_groups);
        let r = report(&soup);
        assert_eq!(r.components, soup.len());
        assert_eq!(
            r.self_intersections, 0,
            "{kind}: a soup touches only at shared corners"
        );
        let rewelded = weld_exact(&soup);
        assert_eq!(rewelded.vertices.len(), welded.vertices.len(), "{kind}");
        let rr = report(&rewelded);
        assert!(rr.watertight, "{kind}");
        assert_eq!(rr.volume, report(&welded).volume);
    }
}

#[test]
fn noise_keeps_caps_flat_and_the_mesh_watertight() {
    for kind in PhantomKind::ALL {
        let clean = build(kind, &options(TEST_RESOLUTION));
        let amplitude = 0.4;
        let o = PhantomOptions {
            noise: amplitude,
            seed: 7,
            ..options(TEST_RESOLUTION)
        };
        let noisy = build(kind, &o);
        assert_sound(kind, &report(&noisy));
        let mut on_cap = vec![false; clean.vertices.len()];
        for (t, &g) in clean.triangles.iter().zip(&clean.face_groups) {
            if g != 0 {
                for &v in t {
                    on_cap[v as usize] = true;
                }
            }
        }
        let mut moved = 0;
        for (v, (p, q)) in clean.vertices.iter().zip(&noisy.vertices).enumerate() {
            let d = p.distance(*q);
            if on_cap[v] {
                assert_eq!(p, q, "{kind}: cap vertex moved");
            } else {
                assert!(d <= amplitude * (1.0 + 1e-12), "{kind}: moved {d}");
                moved += (d > 0.0) as usize;
            }
        }
        assert!(moved > clean.vertices.len() / 2, "{kind}");
    }
}

#[test]
fn same_seed_gives_identical_meshes_and_different_seeds_differ() {
    for kind in [PhantomKind::Cylinder, PhantomKind::Biceps] {
        let o = |seed| PhantomOptions {
            holes: 2,
            noise: 0.2,
            seed,
            ..options(TEST_RESOLUTION)
        };
        let a = build(kind, &o(11));
        let b = build(kind, &o(11));
        let c = build(kind, &o(12));
        assert_eq!(a, b, "{kind}");
        assert_ne!(a.vertices, c.vertices, "{kind}");
    }
}

#[test]
fn phantoms_are_identical_for_any_thread_count() {
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    for kind in [
        PhantomKind::Biceps,
        PhantomKind::Bipennate,
        PhantomKind::Fan,
    ] {
        let o = PhantomOptions {
            holes: 1,
            noise: 0.1,
            ..options(TEST_RESOLUTION)
        };
        let a = one.install(|| build(kind, &o));
        let b = build(kind, &o);
        assert_eq!(a, b, "{kind}");
    }
}

#[test]
fn kind_names_parse_and_unknown_names_list_the_choices() {
    for kind in PhantomKind::ALL {
        assert_eq!(kind.name().parse::<PhantomKind>().unwrap(), kind);
        assert_eq!(kind.to_string(), kind.name());
        assert_eq!(kind.info().kind, kind);
    }
    assert_eq!(
        "Biceps".parse::<PhantomKind>().unwrap(),
        PhantomKind::Biceps
    );
    let e = "triceps".parse::<PhantomKind>().unwrap_err().to_string();
    assert!(e.contains("triceps") && e.contains("bipennate"), "{e}");
}

#[test]
fn out_of_range_options_are_errors() {
    use crate::error::Error;
    use crate::options::OptionName;
    let noise = |noise: f64| PhantomOptions {
        noise,
        ..PhantomOptions::default()
    };
    for (o, option) in [
        (options(0), OptionName::PhantomResolution),
        (options(MAX_RESOLUTION + 1), OptionName::PhantomResolution),
        (noise(f64::NAN), OptionName::Noise),
        (noise(-1.0), OptionName::Noise),
        (noise(1e6), OptionName::Noise),
    ] {
        let e = phantom(PhantomKind::Cylinder, &o).unwrap_err();
        assert!(
            matches!(&e, Error::Option { option: o, .. } if *o == option),
            "{e}"
        );
    }
}

#[test]
fn whole_biceps_attachments_are_its_tendon_tips() {
    use crate::surface::phantom::biceps_whole::{DISTAL_TIP_Z, PROXIMAL_TIP_Z, TIP_GROUP_LENGTH};
    let m = build(PhantomKind::BicepsWhole, &PhantomOptions::default());
    let bbox = m.bounding_box();
    assert!((bbox.max.z - PROXIMAL_TIP_Z).abs() < 0.01 && (bbox.min.z - DISTAL_TIP_Z).abs() < 0.01);
    for (group, near) in [
        (ORIGIN_GROUP, PROXIMAL_TIP_Z),
        (INSERTION_GROUP, DISTAL_TIP_Z),
    ] {
        let faces = group_triangles(&m, group);
        assert!(faces.len() > 100, "{group}: {} faces", faces.len());
        for p in positions(&m, &faces) {
            assert!(
                (p.z - near).abs() < TIP_GROUP_LENGTH + 1.0,
                "{group} vertex at {p}"
            );
        }
    }
    // Both heads' tips are origin: faces on either side of x = 0.
    let origin = positions(&m, &group_triangles(&m, ORIGIN_GROUP));
    assert!(origin.iter().any(|p| p.x < -10.0) && origin.iter().any(|p| p.x > 10.0));
    // No flat cap: no triangle has its normal along z within a degree.
    let flat = (0..m.len())
        .filter(|&t| {
            let [a, b, c] = m.corners(t);
            crate::geom::triangle::unit_normal(a, b, c).z.abs() > 1.0 - 1.5e-4
        })
        .count();
    assert!(flat < m.len() / 100, "{flat} flat triangles");
}
