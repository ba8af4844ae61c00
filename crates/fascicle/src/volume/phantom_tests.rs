//! The mesher on every phantom, clean and with the defects of real scans (holes, soup,
//! noise): the acceptance tests of the meshing stage.

use crate::progress::Silent;
use crate::surface::phantom::{phantom, PhantomKind, PhantomOptions};
use crate::surface::{label_surface, AttachmentSpec, Label, TriMesh};
use crate::volume::stuffing::tests::assert_valid;
use crate::volume::{mesh, MeshOptions, MeshReport, TetMesh};

fn build(kind: PhantomKind, holes: usize, soup: bool, noise: f64) -> TriMesh {
    phantom(
        kind,
        &PhantomOptions {
            holes,
            soup,
            noise,
            ..Default::default()
        },
    )
    .unwrap()
}

fn mesh_phantom(surface: &TriMesh, target: usize) -> (TetMesh, MeshReport) {
    let (l, _) = label_surface(surface, &[AttachmentSpec::Auto], &[AttachmentSpec::Auto]).unwrap();
    let o = MeshOptions {
        target_tets: target,
        ..Default::default()
    };
    mesh(&l, &o, &Silent).unwrap()
}

/// Valid, both labels present, dihedral bounds, volume within `tol` of the clean surface's.
fn check(kind: PhantomKind, variant: &str, m: &TetMesh, r: &MeshReport, clean: f64, tol: f64) {
    m.validate().unwrap();
    assert_valid(&m.nodes, &m.tets, &m.faces);
    assert_eq!(r.non_manifold_boundary_edges, 0, "{kind} {variant}");
    assert!(
        m.count_label(Label::Origin) > 0,
        "{kind} {variant}: no origin"
    );
    assert!(
        m.count_label(Label::Insertion) > 0,
        "{kind} {variant}: no insertion"
    );
    assert!(
        r.min_dihedral_deg > 10.0 && r.max_dihedral_deg < 165.0,
        "{kind} {variant}: dihedrals {} – {}",
        r.min_dihedral_deg,
        r.max_dihedral_deg
    );
    let rel = (r.volume - clean).abs() / clean;
    assert!(
        rel < tol,
        "{kind} {variant}: volume {} vs {clean} ({rel})",
        r.volume
    );
}

fn phantom_case(kind: PhantomKind) {
    let clean = build(kind, 0, false, 0.0);
    let v = clean.signed_volume();
    let (m, r) = mesh_phantom(&clean, 40_000);
    check(kind, "clean", &m, &r, v, 0.01);
    for (variant, surface, tol) in [
        ("holes 5", build(kind, 5, false, 0.0), 0.01),
        ("soup", build(kind, 0, true, 0.0), 0.01),
        // The mesh's facets cut the noise's bumps: about 1% of volume at this size.
        ("noise 0.5", build(kind, 0, false, 0.5), 0.015),
    ] {
        let (m, r) = mesh_phantom(&surface, 40_000);
        check(kind, variant, &m, &r, v, tol);
    }
}

#[test]
fn cylinder_phantom_meshes_valid_clean_and_with_defects() {
    phantom_case(PhantomKind::Cylinder);
}

#[test]
fn spindle_phantom_meshes_valid_clean_and_with_defects() {
    phantom_case(PhantomKind::Spindle);
}

#[test]
fn lbend_phantom_meshes_valid_clean_and_with_defects() {
    phantom_case(PhantomKind::Lbend);
}

#[test]
fn biceps_phantom_meshes_valid_clean_and_with_defects() {
    phantom_case(PhantomKind::Biceps);
}

#[test]
fn bipennate_phantom_meshes_valid_clean_and_with_defects() {
    phantom_case(PhantomKind::Bipennate);
}

#[test]
fn fan_phantom_meshes_valid_clean_and_with_defects() {
    phantom_case(PhantomKind::Fan);
}

#[test]
fn default_size_gives_the_biceps_100k_to_300k_tets_within_the_dihedral_bounds() {
    let b = build(PhantomKind::Biceps, 0, false, 0.0);
    let (m, r) = mesh_phantom(&b, MeshOptions::default().target_tets);
    assert!(
        (100_000..=300_000).contains(&m.tets.len()),
        "{} tets",
        m.tets.len()
    );
    check(
        PhantomKind::Biceps,
        "default",
        &m,
        &r,
        b.signed_volume(),
        0.01,
    );
}

#[test]
fn biceps_at_resolution_16_refines_three_times() {
    // The coordinates as an STL file holds them (single precision), as `fascicle mesh
    // biceps.stl --resolution 16 --refine 3` reads them: the flat caps then flattened tets
    // to slivers whose children were inverted (8 tets).
    let mut b = build(PhantomKind::Biceps, 0, false, 0.0);
    for v in &mut b.vertices {
        *v = v.as_vec3().as_dvec3();
    }
    let (l, _) = label_surface(&b, &[AttachmentSpec::Auto], &[AttachmentSpec::Auto]).unwrap();
    let base = MeshOptions {
        resolution: Some(16),
        ..Default::default()
    };
    let (m0, _) = mesh(&l, &base, &Silent).unwrap();
    let (m3, r3) = mesh(&l, &MeshOptions { refine: 3, ..base }, &Silent).unwrap();
    assert_eq!(m3.tets.len(), 512 * m0.tets.len());
    assert_eq!(r3.quality.inverted_tets, 0);
    assert_valid(&m3.nodes, &m3.tets, &m3.faces);
    assert!(m3.count_label(Label::Origin) > 0 && m3.count_label(Label::Insertion) > 0);
}
