use glam::DVec3;

use super::scene::{csv_muscle_lengths, labels_from_boundary, region_codes};
use super::*;
use crate::geom::{Label, TriMesh};
use crate::surface::attach::AttachmentSpec;
use crate::surface::{label_surface_with, prepare_surface, AttachOptions, RepairOptions};
use crate::test_support::{cap_labels, capped_cylinder, fascicle, straight, two_heads};
use crate::trace::{Fascicles, Termination};

/// The capped cylinder's caps painted: top origin 1, bottom the insertion.
fn painted_cylinder() -> (TriMesh, Vec<u8>) {
    let mesh = capped_cylinder(5.0, 30.0, 24, 6);
    let codes = region_codes(&mesh, &cap_labels(&mesh, Label::Origin, Label::Insertion));
    (mesh, codes)
}

#[test]
fn caps_become_origin_one_and_the_insertion() {
    let (mesh, codes) = painted_cylinder();
    let labels = cap_labels(&mesh, Label::Origin, Label::Insertion);
    for (t, &c) in codes.iter().enumerate() {
        let want = match labels[t] {
            Label::Origin => 1,
            Label::Insertion => INSERTION,
            Label::Free => FREE,
        };
        assert_eq!(c, want, "face {t}");
    }
}

#[test]
fn origin_patches_are_heads_by_area() {
    let (a, labels) = two_heads();
    let a_faces = a.len() / 2;
    let codes = region_codes(&a, &labels);
    let top_a = (0..a_faces).find(|&t| labels[t] == Label::Origin).unwrap();
    let top_b = (a_faces..a.len())
        .find(|&t| labels[t] == Label::Origin)
        .unwrap();
    // The larger cap is head 1, the smaller head 2; both bottoms are the insertion.
    assert_eq!((codes[top_a], codes[top_b]), (1, 2));
    assert!(codes
        .iter()
        .zip(&labels)
        .all(|(&c, &l)| (l == Label::Insertion) == (c == INSERTION)));
}

#[test]
fn a_painted_surface_selects_exactly_the_painted_faces() {
    let (mesh, codes) = painted_cylinder();
    let (painted, regions) = painted_surface(&mesh, &codes).unwrap();
    assert_eq!(painted.vertices, mesh.vertices);
    assert_eq!(painted.triangles, mesh.triangles);
    assert_eq!(regions, region_areas(&mesh, &codes).unwrap());
    let (origins, insertions) = (regions.origin_specs, regions.insertion_specs);
    assert_eq!(origins, ["group:origin-1"]);
    assert_eq!(insertions, ["group:insertion"]);
    let parse =
        |s: &[String]| -> Vec<AttachmentSpec> { s.iter().map(|x| x.parse().unwrap()).collect() };
    // Through a file and the run's repair, as `fascicle run painted.obj` sees it.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("painted.obj");
    crate::surface::io::write_surface(&path, &painted).unwrap();
    let read = crate::surface::io::read_surface(&path).unwrap();
    let (prepared, _) = prepare_surface(
        &read,
        Some(&RepairOptions::default()),
        &[],
        &crate::progress::Silent,
    )
    .unwrap();
    assert_eq!(
        prepared.vertices, mesh.vertices,
        "repair keeps the vertices"
    );
    assert_eq!(prepared.triangles, mesh.triangles, "repair keeps the faces");
    let (labelled, _) = label_surface_with(
        &prepared,
        &parse(&origins),
        &parse(&insertions),
        &AttachOptions::default(),
    )
    .unwrap();
    assert_eq!(
        labelled.labels,
        cap_labels(&mesh, Label::Origin, Label::Insertion)
    );
}

#[test]
fn region_areas_add_up_to_the_caps() {
    let (mesh, codes) = painted_cylinder();
    let r = region_areas(&mesh, &codes).unwrap();
    let cap = std::f64::consts::PI * 25.0;
    assert_eq!(r.regions.len(), 2);
    for region in &r.regions {
        // A 24-gon inscribed in the circle: area 12 r^2 sin(15 deg).
        let polygon = 12.0 * 25.0 * (15f64).to_radians().sin();
        assert!((region.area - polygon).abs() < 1e-9, "{}", region.area);
        assert!(region.area < cap);
        assert_eq!(region.faces, 24);
    }
}

#[test]
fn bad_paintings_are_refused_with_what_is_wrong() {
    let (mesh, codes) = painted_cylinder();
    let short = &codes[..codes.len() - 1];
    let e = painted_surface(&mesh, short).unwrap_err().to_string();
    assert!(
        e.contains("face codes") && e.contains(&mesh.len().to_string()),
        "{e}"
    );
    let mut bad = codes.clone();
    bad[3] = 9;
    let e = painted_surface(&mesh, &bad).unwrap_err().to_string();
    assert!(e.contains("face 3") && e.contains("code 9"), "{e}");
    let no_insertion: Vec<u8> = codes
        .iter()
        .map(|&c| if c == INSERTION { FREE } else { c })
        .collect();
    let e = painted_surface(&mesh, &no_insertion)
        .unwrap_err()
        .to_string();
    assert!(e.contains("insertion") && e.contains("origin-1"), "{e}");
}

#[test]
fn labels_carry_over_from_a_finer_boundary_by_nearest_face() {
    let coarse = capped_cylinder(5.0, 30.0, 24, 6);
    let fine = capped_cylinder(5.0, 30.0, 48, 12);
    let fine_labels = cap_labels(&fine, Label::Origin, Label::Insertion);
    let labels = labels_from_boundary(&coarse, &fine, &fine_labels);
    assert_eq!(labels, cap_labels(&coarse, Label::Origin, Label::Insertion));
}

#[test]
fn drawn_lines_keep_their_points_measures_and_heads() {
    let mut bent = fascicle(
        vec![
            DVec3::ZERO,
            DVec3::new(f64::NAN, 0.0, 0.0),
            DVec3::new(3.0, 0.0, 4.0),
        ],
        Termination::LeftVolume,
    );
    bent.potential = vec![1.0, 0.5, 0.2];
    let fascicles = Fascicles {
        lines: vec![straight(DVec3::ZERO, DVec3::new(0.0, 0.0, 10.0), 5), bent],
    };
    let muscle = [8.0, 2.5];
    let whole = [fascicles.lines[1].clone(), fascicles.lines[0].clone()];
    let s = lines_scene(
        &fascicles,
        &[1, 0],
        &whole,
        1e-9,
        DVec3::Z,
        &[2, 1],
        Some(&muscle),
    );
    assert_eq!(s.total, 2);
    // The NaN point of the first drawn line is left out; the straight one keeps its ends.
    assert_eq!(s.offsets, [0, 2, 4]);
    assert_eq!(s.points.len(), 12);
    assert_eq!(s.potential[..2], [1.0, 0.2]);
    assert_eq!(s.index, [1, 0]);
    assert_eq!(s.termination, [Termination::LeftVolume.code(), 0]);
    assert_eq!(s.head, [2, 1]);
    assert_eq!(s.muscle_length_mm.as_deref(), Some(&[2.5f32, 8.0][..]));
    // Pennation of the chord (3, 0, 4) against z: atan(3/4).
    assert!(
        (s.pennation_deg[0] - 36.869_9).abs() < 1e-3,
        "{:?}",
        s.pennation_deg
    );
    assert_eq!(s.pennation_deg[1], 0.0);
    assert_eq!(s.length_mm[1], 10.0);
}

#[test]
fn muscle_lengths_are_each_lines_last_muscle_arc_length() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("fascicles.csv");
    std::fs::write(
        &path,
        "fascicle,point,x,y,z,potential,arc_length,muscle_arc_length\n\
         0,0,0,0,0,1,0,0\n0,1,0,0,1,0.5,1,0.75\n1,0,0,0,0,1,0,0\n1,1,0,0,2,0,2,1.5\n",
    )
    .unwrap();
    assert_eq!(csv_muscle_lengths(&path, 3).unwrap()[..2], [0.75, 1.5]);
    std::fs::write(&path, "fascicle,point,x\n0,0,1\n").unwrap();
    assert!(
        csv_muscle_lengths(&path, 1).is_none(),
        "no column, no lengths"
    );
}

#[test]
fn compare_points_become_tracts_with_their_angles() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("compare_points.csv");
    let mut text = String::from(
        "tract,point,x,y,z,inside,field_angle_deg,long_axis_angle_deg,depth_mm,along_axis\n",
    );
    for t in 1..=5 {
        for p in 0..3 {
            text.push_str(&format!("{t},{p},{t},0,{p},1,{},0,0,0\n", 10 * t));
        }
    }
    std::fs::write(&path, text).unwrap();
    let all = scene::compare_tracts(&path, 0).unwrap();
    assert_eq!((all.total, all.offsets.len()), (5, 6));
    assert_eq!(all.points[..6], [1.0, 0.0, 0.0, 1.0, 0.0, 1.0]);
    assert_eq!(all.angle_deg[3..6], [20.0, 20.0, 20.0]);
    // At most two drawn: every third tract.
    let some = scene::compare_tracts(&path, 2).unwrap();
    assert_eq!(some.offsets, [0, 3, 6]);
    assert_eq!(some.angle_deg, [10.0, 10.0, 10.0, 40.0, 40.0, 40.0]);
    assert!(scene::compare_tracts(&dir.path().join("none.csv"), 0).is_none());
}

#[test]
fn faces_away_from_the_outer_surface_are_inner_sheets() {
    let outer = capped_cylinder(5.0, 30.0, 24, 6);
    let mut boundary = capped_cylinder(5.0, 30.0, 48, 12);
    let outer_faces = boundary.len();
    let mut sheet = capped_cylinder(1.0, 10.0, 12, 2);
    for v in &mut sheet.vertices {
        v.z += 10.0;
    }
    boundary.append(&sheet);
    let inner = scene::inner_faces(&outer, &boundary);
    assert!(inner[..outer_faces].iter().all(|&i| !i), "the outer faces");
    assert!(inner[outer_faces..].iter().all(|&i| i), "the sheet's faces");
}
