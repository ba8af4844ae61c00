//! `auto` on the phantoms after random rigid motions (the automatic attachments' acceptance), and the attachment
//! specs built on it.

use glam::{DQuat, DVec3};

use super::*;
use crate::random::SplitMix64;
use crate::surface::attach::{label_surface, label_surface_with, AttachOptions, AttachmentSpec};
use crate::surface::phantom::{
    phantom, PhantomKind, PhantomOptions, INSERTION_GROUP, ORIGIN_GROUP,
};
use crate::surface::{Label, UNNAMED_GROUP};

fn clean(kind: PhantomKind) -> TriMesh {
    phantom(
        kind,
        &PhantomOptions {
            resolution: 8,
            ..PhantomOptions::default()
        },
    )
    .unwrap()
}

/// The phantom moved by a random rotation and translation, its groups removed (as an STL
/// would be); returns the moved mesh and, per face, its original group name.
fn moved(mesh: &TriMesh, seed: u64) -> (TriMesh, Vec<String>) {
    let mut rng = SplitMix64::new(seed);
    let q = DQuat::from_xyzw(
        rng.next_signed(),
        rng.next_signed(),
        rng.next_signed(),
        rng.next_signed(),
    )
    .normalize();
    let shift = 200.0 * DVec3::new(rng.next_signed(), rng.next_signed(), rng.next_signed());
    let names = mesh
        .face_groups
        .iter()
        .map(|&g| mesh.groups[g as usize].clone())
        .collect();
    let mut m = mesh.clone();
    for p in &mut m.vertices {
        *p = q * *p + shift;
    }
    m.face_groups = vec![0; m.len()];
    m.groups = vec![UNNAMED_GROUP.to_string()];
    (m, names)
}

fn faces_of(names: &[String], group: &str) -> Vec<bool> {
    names.iter().map(|n| n == group).collect()
}

#[test]
fn auto_finds_the_caps_of_every_phantom_after_random_rigid_motions() {
    for kind in PhantomKind::ALL {
        if kind.info().attachments.is_empty() {
            continue; // the whole biceps has tendon tips, not caps
        }
        let mesh = clean(kind);
        for seed in 1..=4 {
            let (m, names) = moved(&mesh, 1000 * seed + kind as u64);
            let s = auto_attachments(&m, &AutoOptions::default())
                .unwrap_or_else(|e| panic!("{kind} seed {seed}: {e}"));
            let (o, i) = (
                faces_of(&names, ORIGIN_GROUP),
                faces_of(&names, INSERTION_GROUP),
            );
            let straight = s.origin == o && s.insertion == i;
            let swapped = s.origin == i && s.insertion == o;
            assert!(straight || swapped, "{kind} seed {seed}: {:#?}", s.choices);
            assert_eq!(s.choices.len(), 1);
            let c = &s.choices[0];
            assert_eq!(c.method, AutoMethod::FlatCaps, "{kind}");
            // Equal ends (a cylinder's caps) are an uncertain choice, and the warning says how
            // to swap it; any other rule decides without a warning.
            if c.rule.contains("equal attachment areas") {
                assert!(
                    s.warnings.len() == 1 && s.warnings[0].contains("tip:"),
                    "{kind}: {:?}",
                    s.warnings
                );
            } else {
                assert!(s.warnings.is_empty(), "{kind}: {:?}", s.warnings);
            }
            // The rule: the larger attachment is the origin, equal ones go by +axis.
            match kind {
                // The wide origin of the fan, the two heads of the biceps, and the central
                // strip between the bipennate's two flanking insertions.
                PhantomKind::Fan | PhantomKind::Biceps | PhantomKind::Bipennate => {
                    assert!(straight, "{kind}: {c:#?}")
                }
                _ => assert!(
                    c.rule.contains("equal attachment areas"),
                    "{kind}: {}",
                    c.rule
                ),
            }
            let caps = match kind {
                PhantomKind::Biceps => 3,
                PhantomKind::Bipennate => 3,
                _ => 2,
            };
            assert_eq!(c.origin.caps + c.insertion.caps, caps, "{kind}");
            // The reported normals are the caps' outward normals: they point away from each
            // other's side, and the centroids are far apart.
            let (no, ni) = (
                DVec3::from_array(c.origin.normal),
                DVec3::from_array(c.insertion.normal),
            );
            let d = DVec3::from_array(c.origin.centroid) - DVec3::from_array(c.insertion.centroid);
            if kind != PhantomKind::Bipennate {
                assert!(no.dot(d) > 0.0 && ni.dot(d) < 0.0, "{kind}: {c:#?}");
            }
            assert!(d.length() > 30.0);
        }
    }
}

#[test]
fn without_flat_caps_the_ends_are_the_tips() {
    let sphere = crate::test_support::icosphere(DVec3::ZERO, 1.0, 3);
    // Stretch it into an ellipsoid along (1, 1, 0).
    let axis = DVec3::new(1.0, 1.0, 0.0).normalize();
    let mut m = sphere.clone();
    for p in &mut m.vertices {
        *p += 2.0 * p.dot(axis) * axis;
    }
    let s = auto_attachments(&m, &AutoOptions::default()).unwrap();
    let c = &s.choices[0];
    assert_eq!(c.method, AutoMethod::Tips);
    assert_eq!(c.tips.len(), 2);
    assert!(DVec3::from_array(c.axis).dot(axis) > 0.999);
    for region in [&c.origin, &c.insertion] {
        let centre = DVec3::from_array(region.centroid);
        assert!(centre.dot(axis).abs() > 2.8, "{region:?}");
        assert!(region.faces > 0);
    }
    // A larger tendon fraction takes more faces.
    let wide = auto_attachments(
        &m,
        &AutoOptions {
            tendon_fraction: 0.5,
            ..AutoOptions::default()
        },
    )
    .unwrap();
    assert!(wide.choices[0].origin.faces > c.origin.faces);
}

#[test]
fn two_muscles_get_their_own_ends_and_one_spec_for_both_is_an_error() {
    let a = clean(PhantomKind::Cylinder);
    let mut b = clean(PhantomKind::Spindle);
    for p in &mut b.vertices {
        *p += DVec3::new(100.0, 0.0, 0.0);
    }
    let mut two = a.clone();
    two.append(&b);
    two.face_groups = vec![0; two.len()];
    two.groups = vec![UNNAMED_GROUP.to_string()];
    let s = auto_attachments(&two, &AutoOptions::default()).unwrap();
    assert_eq!(s.choices.len(), 2);
    let (l, r) = label_surface(&two, &[], &[]).unwrap();
    assert_eq!(
        r.origin_faces + r.insertion_faces,
        l.count(Label::Origin) + l.count(Label::Insertion)
    );
    // One origin spec that touches only the cylinder: the spindle would have no origin.
    let e = label_surface(
        &two,
        &["plane:x<=50".parse().unwrap()],
        &["bottom".parse().unwrap()],
    )
    .unwrap_err();
    let text = e.to_string();
    assert!(matches!(e, Error::Input(_)));
    assert!(
        text.contains("separate pieces")
            && text.contains("has no origin")
            && text.contains("component 1"),
        "{text}"
    );
}

#[test]
fn an_explicit_side_makes_auto_take_the_other_end() {
    let (m, names) = moved(&clean(PhantomKind::Cylinder), 77);
    let top = faces_of(&names, ORIGIN_GROUP);
    let bottom = faces_of(&names, INSERTION_GROUP);
    // Write the top cap as a tendon file: `file:` selects it, auto takes the bottom, on
    // whichever side the file is given.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("tendon.obj");
    let mut cap = m.clone();
    crate::surface::repair::edit::retain_triangles(&mut cap, &top);
    crate::surface::io::write_surface(&path, &cap).unwrap();
    let spec: AttachmentSpec = format!("file:{}", path.display()).parse().unwrap();
    let label = |l: &crate::surface::LabelledSurface, which: Label| -> Vec<bool> {
        l.labels.iter().map(|&x| x == which).collect()
    };
    let (l, r) = label_surface(&m, std::slice::from_ref(&spec), &[]).unwrap();
    assert_eq!(label(&l, Label::Origin), top);
    assert_eq!(label(&l, Label::Insertion), bottom);
    assert!(r.specs[0].resolved.contains("within"), "{:?}", r.specs);
    let (l, _) = label_surface(&m, &[], std::slice::from_ref(&spec)).unwrap();
    assert_eq!(label(&l, Label::Insertion), top);
    assert_eq!(label(&l, Label::Origin), bottom);
    // A tolerance of zero still finds the faces lying on the file's surface.
    let (l, _) = label_surface_with(
        &m,
        &[spec],
        &[],
        &AttachOptions {
            file_tolerance: Some(0.0),
            ..AttachOptions::default()
        },
    )
    .unwrap();
    assert_eq!(label(&l, Label::Origin), top);
}

#[test]
fn cut_specs_take_the_cut_caps_and_name_the_missing_ones() {
    let mut m = clean(PhantomKind::Cylinder);
    let top = m.group_index(ORIGIN_GROUP).unwrap() as usize;
    m.groups[top] = "cut:1".into();
    let (l, r) = label_surface(&m, &["cut:1".parse().unwrap()], &[]).unwrap();
    assert_eq!(r.specs[0].resolved, "group:cut:1");
    assert!(l.count(Label::Origin) > 0 && l.count(Label::Insertion) > 0);
    let e = label_surface(&m, &["cut:2".parse().unwrap()], &[])
        .unwrap_err()
        .to_string();
    assert!(e.contains("no cap of cut 2") && e.contains("cut:1"), "{e}");
}

#[test]
fn inspect_shows_what_auto_would_choose_or_why_it_fails() {
    let (m, names) = moved(&clean(PhantomKind::Cylinder), 5);
    let r = crate::surface::inspect_with_auto(&m, &crate::progress::Silent).unwrap();
    let a = &r.auto_attachment;
    assert!(a.error.is_none(), "{a:?}");
    let (o, i) = (a.origin.as_ref().unwrap(), a.insertion.as_ref().unwrap());
    let count = |g: &str| names.iter().filter(|n| *n == g).count();
    // Equal caps: the origin is toward +axis, whichever group that is.
    assert_eq!(
        o.faces + i.faces,
        count(ORIGIN_GROUP) + count(INSERTION_GROUP)
    );
    let cap = std::f64::consts::PI * 20.0 * 20.0;
    assert!((o.area - cap).abs() < 0.05 * cap && (i.area - cap).abs() < 0.05 * cap);
    let d = DVec3::from_array(o.centroid) - DVec3::from_array(i.centroid);
    assert!((d.length() - 100.0).abs() < 1e-6, "{d}");
    assert_eq!(a.components.len(), 1);
    assert!(DVec3::from_array(a.components[0].axis).dot(d) > 0.0);
    assert!(
        a.resolved
            .first()
            .is_some_and(|r| r.contains("principal axis")),
        "{:?}",
        a.resolved
    );
    // With groups, auto takes them.
    let g = clean(PhantomKind::Cylinder);
    let r = crate::surface::inspect_with_auto(&g, &crate::progress::Silent).unwrap();
    assert_eq!(
        r.auto_attachment.resolved,
        ["group:origin", "group:insertion"]
    );
    // A single triangle has no two ends: the reason is shown.
    let mut one = g.clone();
    one.triangles.truncate(1);
    one.face_groups.truncate(1);
    let r = crate::surface::inspect_with_auto(&one, &crate::progress::Silent).unwrap();
    let e = r.auto_attachment.error.as_deref().unwrap_or("");
    assert!(!e.is_empty() && r.auto_attachment.origin.is_none(), "{e}");
}

/// The ends `auto` found, by role, as (position, faces) pairs.
fn ends_by_role(c: &AutoChoice, role: &str) -> Vec<DVec3> {
    c.tips
        .iter()
        .filter(|t| t.role == role)
        .map(|t| DVec3::from_array(t.position))
        .collect()
}

#[test]
fn the_whole_biceps_has_two_origins_at_its_heads_and_its_insertion_at_the_distal_tip() {
    use crate::surface::phantom::biceps_whole::{DISTAL_TIP_Z, PROXIMAL_TIP_Z, TENDON_LENGTH};
    let mesh = clean(PhantomKind::BicepsWhole);
    let (m, names) = moved(&mesh, 3);
    let s = auto_attachments(&m, &AutoOptions::default()).unwrap();
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    let c = &s.choices[0];
    assert_eq!(c.method, AutoMethod::Tips, "{c:#?}");
    assert_eq!(c.tips.len(), 3, "{c:#?}");
    assert!(c.rule.contains("more"), "{}", c.rule);
    // Back in the phantom's frame: the faces are the same, so compare through them.
    let z_of = |t: usize| mesh.corners(t).iter().map(|p| p.z).sum::<f64>() / 3.0;
    let origin: Vec<usize> = (0..m.len()).filter(|&t| s.origin[t]).collect();
    let insertion: Vec<usize> = (0..m.len()).filter(|&t| s.insertion[t]).collect();
    // Both heads: origin faces near both proximal tips (x < 0 and x > 0).
    let x_of = |t: usize| mesh.corners(t).iter().map(|p| p.x).sum::<f64>() / 3.0;
    assert!(origin.iter().any(|&t| x_of(t) < -5.0) && origin.iter().any(|&t| x_of(t) > 5.0));
    // Every attachment lies where the muscle is thin, and covers the tip group of the
    // phantom. The heads taper to a radius of 2.5 mm where their tendons begin, so their
    // perimeter falls below the tendon fraction (15% of the belly's) some mm before that;
    // the belly tapers likewise into its round tendon.
    for &t in &origin {
        assert!(
            z_of(t) > PROXIMAL_TIP_Z - TENDON_LENGTH - 12.0,
            "origin face at z {}",
            z_of(t)
        );
    }
    for &t in &insertion {
        assert!(
            z_of(t) < DISTAL_TIP_Z + TENDON_LENGTH + 12.0,
            "insertion face at z {}",
            z_of(t)
        );
    }
    for (group, side) in [(ORIGIN_GROUP, &s.origin), (INSERTION_GROUP, &s.insertion)] {
        let tip = faces_of(&names, group);
        let covered = (0..m.len()).filter(|&t| tip[t] && side[t]).count();
        let total = tip.iter().filter(|&&x| x).count();
        assert!(
            covered as f64 >= 0.95 * total as f64,
            "{group}: {covered} of {total}"
        );
    }
    // The tendon ends' cross-sections are those of the tendons, not of the belly.
    for t in &c.tips {
        assert!(t.cross_section < 8.0 && t.kind == EndKind::Tendon, "{t:?}");
    }
    assert_eq!(ends_by_role(c, "origin").len(), 2);
}

/// A muscle with three heads: three capsule heads fanning out of a tapering belly, all ends
/// rounded (no caps).
fn three_headed() -> TriMesh {
    use crate::surface::phantom::implicit::{smooth_min, RoundCone};
    use crate::surface::phantom::marching_tetrahedra::{polygonise, ClippedSolid};
    let belly = RoundCone {
        a: DVec3::new(0.0, 0.0, 0.0),
        b: DVec3::new(0.0, 0.0, 100.0),
        ra: 3.0,
        rb: 15.0,
    };
    let heads = [
        DVec3::new(-25.0, 0.0, 190.0),
        DVec3::new(22.0, -12.0, 185.0),
        DVec3::new(4.0, 24.0, 170.0),
    ]
    .map(|tip| RoundCone {
        a: DVec3::new(0.0, 0.0, 95.0),
        b: tip,
        ra: 10.0,
        rb: 3.0,
    });
    let field = move |p: DVec3| {
        let h = heads
            .iter()
            .map(|c| c.distance(p))
            .fold(f64::INFINITY, f64::min);
        smooth_min(belly.distance(p), h, 6.0)
    };
    polygonise(
        &ClippedSolid {
            field: &field,
            min: DVec3::new(-40.0, -30.0, -8.0),
            max: DVec3::new(35.0, 35.0, 200.0),
            caps: &[],
        },
        2.0,
    )
    .unwrap()
}

#[test]
fn three_heads_are_three_origins() {
    let m = three_headed();
    let s = auto_attachments(&m, &AutoOptions::default()).unwrap();
    let c = &s.choices[0];
    assert_eq!(c.tips.len(), 4, "{c:#?}");
    let origins = ends_by_role(c, "origin");
    let insertions = ends_by_role(c, "insertion");
    assert_eq!(origins.len(), 3, "{c:#?}");
    assert!(origins.iter().all(|p| p.z > 160.0), "{origins:?}");
    assert!(
        insertions.len() == 1 && insertions[0].z < 0.0,
        "{insertions:?}"
    );
}

#[test]
fn an_uncertain_choice_names_the_tip_specs_that_swap_it() {
    // A cylinder without groups: equal caps.
    let (m, _) = moved(&clean(PhantomKind::Cylinder), 11);
    let (_, report) = label_surface(&m, &[], &[]).unwrap();
    let w = report.warnings.join("\n");
    assert!(
        w.contains("uncertain") && w.contains("tip:2") && w.contains("tip:1"),
        "{w}"
    );
    // The specs the warning names do swap the sides.
    let (before, _) = label_surface(&m, &[], &[]).unwrap();
    let origin_tip = report.auto[0]
        .tips
        .iter()
        .find(|t| t.role == "origin")
        .unwrap()
        .number;
    let insertion_tip = 3 - origin_tip;
    let (after, r) = label_surface(
        &m,
        &[format!("tip:{insertion_tip}").parse().unwrap()],
        &[format!("tip:{origin_tip}").parse().unwrap()],
    )
    .unwrap();
    for (a, b) in before.labels.iter().zip(&after.labels) {
        match a {
            Label::Origin => assert_eq!(*b, Label::Insertion),
            Label::Insertion => assert_eq!(*b, Label::Origin),
            Label::Free => assert_eq!(*b, Label::Free),
        }
    }
    assert!(r.specs[0].resolved.starts_with("tip:"), "{:?}", r.specs);
    // A tip that does not exist is a clear error.
    let e = label_surface(&m, &["tip:9".parse().unwrap()], &[])
        .unwrap_err()
        .to_string();
    assert!(e.contains("found 2 ends"), "{e}");
    assert!("tip:0".parse::<AttachmentSpec>().is_err());
}

/// A fan without caps: a rounded slab over a circular sector (apex at the origin, radius 120 mm,
/// half-angle 35 degrees, in the xz plane), 6 mm thick at its apex and 12 mm at its arc.
fn capless_fan() -> TriMesh {
    use crate::surface::phantom::marching_tetrahedra::{polygonise, ClippedSolid};
    let half = 35f64.to_radians();
    let radius = 120.0;
    let field = move |p: DVec3| {
        // Distance in the xz plane to the sector, then a slab whose thickness grows with z.
        let q = glam::DVec2::new(p.x, p.z);
        let r = q.length();
        let angle = p.x.atan2(p.z);
        let planar = if angle.abs() <= half && r <= radius {
            0.0
        } else if angle.abs() <= half {
            r - radius
        } else {
            // Distance to the nearer straight edge (a segment from the apex).
            let dir = glam::DVec2::new(half.sin() * angle.signum(), half.cos());
            let t = q.dot(dir).clamp(0.0, radius);
            (q - t * dir).length()
        };
        let thickness = 3.0 + 3.0 * (p.z / radius).clamp(0.0, 1.0);
        (planar * planar + p.y * p.y).sqrt() - thickness
    };
    polygonise(
        &ClippedSolid {
            field: &field,
            min: DVec3::new(-80.0, -10.0, -8.0),
            max: DVec3::new(80.0, 10.0, 130.0),
            caps: &[],
        },
        2.0,
    )
    .unwrap()
}

#[test]
fn a_fan_without_caps_has_its_insertion_at_the_apex_and_its_origin_along_the_arc() {
    let (m, _) = moved(&capless_fan(), 5);
    let unmoved = capless_fan();
    let s = auto_attachments(&m, &AutoOptions::default()).unwrap();
    let c = &s.choices[0];
    assert_eq!(c.method, AutoMethod::TipAndBorder, "{c:#?}");
    assert!(c.rule.contains("fan"), "{}", c.rule);
    // In the unmoved frame: the insertion around the apex, the origin along the whole arc.
    let centroid = |t: u32| unmoved.corners(t as usize).iter().sum::<DVec3>() / 3.0;
    let insertion: Vec<DVec3> = (0..m.len() as u32)
        .filter(|&t| s.insertion[t as usize])
        .map(centroid)
        .collect();
    assert!(insertion.iter().all(|p| p.length() < 25.0), "{insertion:?}");
    let origin: Vec<DVec3> = (0..m.len() as u32)
        .filter(|&t| s.origin[t as usize])
        .map(centroid)
        .collect();
    assert!(origin.iter().all(|p| p.length() > 100.0), "{origin:?}");
    let (lo, hi) = origin
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.x), b.max(p.x))
        });
    // The arc runs from x = -69 to 69 (120 sin 35 degrees).
    assert!(lo < -55.0 && hi > 55.0, "{lo} {hi}");
}

/// The faces of a selection, as their centroids in the unmoved frame.
fn centroids_of(unmoved: &TriMesh, selected: &[bool]) -> Vec<DVec3> {
    (0..unmoved.len())
        .filter(|&t| selected[t])
        .map(|t| unmoved.corners(t).iter().sum::<DVec3>() / 3.0)
        .collect()
}

#[test]
fn a_curved_fan_has_its_insertion_at_its_tendon_and_its_origin_along_its_whole_border() {
    use crate::surface::phantom::curved_fan::{border, HALF_ANGLE, RADIUS, TENDON_TIP};
    let unmoved = clean(PhantomKind::CurvedFan);
    for seed in [3, 4] {
        let (m, _) = moved(&unmoved, seed);
        let s = auto_attachments(&m, &AutoOptions::default()).unwrap();
        let c = &s.choices[0];
        assert_eq!(c.method, AutoMethod::TipAndBorder, "{c:#?}");
        assert!(c.rule.contains("faces it"), "{}", c.rule);
        assert!(s.warnings.is_empty(), "{:?}", s.warnings);
        // The insertion: on the tendon, away from the shell.
        let insertion = centroids_of(&unmoved, &s.insertion);
        assert!(!insertion.is_empty());
        assert!(
            insertion
                .iter()
                .all(|p| p.x < -8.0 && p.x >= -TENDON_TIP - 1e-9),
            "{insertion:?}"
        );
        // The origin: within 12 mm of the border along the sphere, from one corner to the
        // other (the corners are at 55 degrees either side).
        let origin = centroids_of(&unmoved, &s.origin);
        let polar = |p: &DVec3| {
            let r = p.length();
            ((-p.z / r).acos(), p.y.atan2(p.x))
        };
        for p in &origin {
            let (theta, phi) = polar(p);
            let off = RADIUS * (border(phi) - theta);
            assert!(off < 12.0 && phi.abs() <= HALF_ANGLE + 0.1, "{p} {off}");
        }
        let (lo, hi) = origin
            .iter()
            .map(|p| polar(p).1)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                (a.min(x), b.max(x))
            });
        let corner = HALF_ANGLE - 3f64.to_radians();
        assert!(lo < -corner && hi > corner, "{lo} {hi}");
        // One region along the border, not the corners apart.
        let faces = Faces::new(&m);
        let list: Vec<u32> = (0..m.len() as u32)
            .filter(|&t| s.origin[t as usize])
            .collect();
        assert!(ends::connected(&faces, &list));
    }
}
