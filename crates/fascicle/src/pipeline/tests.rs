use std::collections::BTreeMap;
use std::fs;
use std::path::Path;

use glam::DVec3;

use super::*;
use crate::export::read_fascicles_vtp;
use crate::field::solve::solve;
use crate::field::vtu::read_field_vtu;
use crate::surface::cut::HalfSpace;
use crate::surface::phantom::{phantom, PhantomKind, PhantomOptions};
use crate::surface::{inspect, read_surface, AttachmentSpec, Label};
use crate::trace::fascicle_metrics;
use crate::trace::trace;
use crate::volume::msh::read_msh_file;
use crate::Silent;

fn small_config(seeds: usize) -> RunConfig {
    let mut config = RunConfig::default();
    config.mesh.resolution = Some(12);
    config.trace.seeds = seeds;
    config.metrics.coverage_samples = 256;
    config.outputs.render = Some(crate::render::RenderOptions {
        size: Some([160, 120]),
        ..Default::default()
    });
    config
}

fn input_of(kind: PhantomKind, resolution: usize) -> (TriMesh, InputInfo) {
    let surface = phantom(
        kind,
        &PhantomOptions {
            resolution,
            ..PhantomOptions::default()
        },
    )
    .unwrap();
    let info = InputInfo::of(
        &surface,
        format!("phantom:{kind:?}"),
        "phantom",
        1.0,
        vec!["test".into()],
    );
    (surface, info)
}

fn folder_bytes(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in fs::read_dir(&d).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
            } else {
                let name = path.strip_prefix(dir).unwrap().display().to_string();
                out.insert(name, fs::read(&path).unwrap());
            }
        }
    }
    out
}

#[test]
fn cylinder_run_writes_every_output_and_they_read_back() {
    let (surface, info) = input_of(PhantomKind::Cylinder, 10);
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let (report, target) = run(&surface, info, &small_config(50), &out, false, &Silent).unwrap();
    assert_eq!(target, out);
    let files = folder_bytes(&out);
    for name in
        outputs::CORE_FILES
            .iter()
            .chain(&["fibers.stl", "render.png", "fibers.glb", "report.json"])
    {
        assert!(files.contains_key(*name), "{name} missing");
    }
    assert_eq!(files.len(), report.outputs.len());

    // The prepared surface is the phantom: closed, 100 mm long, volume pi r^2 L.
    let prepared = read_surface(&out.join("surface.stl")).unwrap();
    assert_eq!(prepared.len(), report.surface.triangles);
    assert!(report.surface.watertight);
    let exact = std::f64::consts::PI * 400.0 * 100.0;
    assert!((report.surface.volume - exact).abs() < 0.03 * exact);

    // Mesh and field agree with the report; both attachments are present.
    let (mesh, _) = read_msh_file(&out.join("mesh.msh")).unwrap();
    assert_eq!(mesh.tets.len(), report.mesh.tets);
    assert!(mesh.face_label.contains(&Label::Origin));
    assert!(mesh.face_label.contains(&Label::Insertion));
    let field = read_field_vtu(&out.join("field.vtu")).unwrap();
    assert_eq!(field.potential.len(), report.mesh.nodes);
    assert!(field
        .potential
        .iter()
        .all(|&u| (-1e-9..=1.0 + 1e-9).contains(&u)));
    assert!(report.solve.residual < 1e-6);

    // Every fascicle reaches the insertion and is about 100 mm long.
    let lines = read_fascicles_vtp(&out.join("fascicles.vtp")).unwrap();
    assert_eq!(lines.lines.len(), 50);
    assert_eq!(report.fascicles.seeded, 50);
    assert_eq!(report.fascicles.reached_insertion, 50, "{:?}", report.trace);
    let length = report.fascicles.length_mm.unwrap();
    assert!((length.mean - 100.0).abs() < 1.0, "{length:?}");
    assert!(report.tubes.as_ref().unwrap().tubes > 0);

    // report.json carries the keys the README promises.
    let json: serde_json::Value = serde_json::from_slice(&files["report.json"]).unwrap();
    for key in [
        "input",
        "surface",
        "mesh",
        "solve",
        "fascicles",
        "timings_s",
    ] {
        assert!(json.get(key).is_some(), "report.json lacks {key}");
    }
    assert_eq!(json["mesh"]["tets"], report.mesh.tets);
    assert!(json["fascicles"]["length_mm"]["mean"].is_number());
    assert!(json["timings_s"]["solve"].is_number());
    assert_eq!(json["parameters"]["origin"], serde_json::json!([]));

    // Read back as a run folder, the digest holds the report's numbers.
    let digest = super::RunFolder::open(&out).unwrap().report().unwrap();
    assert_eq!(digest.input.source, report.input.source);
    assert_eq!(digest.input.command_line, report.input.command_line);
    assert_eq!(digest.mesh.tets, Some(report.mesh.tets as u64));
    assert_eq!(digest.mesh.nodes, Some(report.mesh.nodes as u64));
    assert_eq!(digest.fascicles.seeded, Some(50));
    assert_eq!(digest.fascicles.reached_insertion, Some(50));
    assert_eq!(digest.fascicles.length_mm.unwrap().mean, Some(length.mean));
    assert_eq!(digest.fascicles.pcsa_mm2, report.fascicles.pcsa_mm2);
    assert_eq!(
        digest.attach.origin_faces,
        Some(report.attach.origin_faces as u64)
    );
    let specs: Vec<(&str, &str)> = digest
        .attach
        .specs
        .iter()
        .map(|s| (s.side.as_str(), s.spec.as_str()))
        .collect();
    let given: Vec<(&str, &str)> = report
        .attach
        .specs
        .iter()
        .map(|s| (s.side.as_str(), s.spec.as_str()))
        .collect();
    assert_eq!(specs, given);
    assert_eq!(digest.warnings, report.warnings);
}

#[test]
fn an_existing_folder_survives_without_force_and_a_failed_forced_run() {
    let (surface, info) = input_of(PhantomKind::Cylinder, 10);
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let mut config = small_config(10);
    config.outputs.render = None;
    config.outputs.glb = false;
    config.outputs.tubes = None;
    run(&surface, info.clone(), &config, &out, false, &Silent).unwrap();
    let before = folder_bytes(&out);

    let again = run(&surface, info.clone(), &config, &out, false, &Silent).unwrap_err();
    assert!(again.to_string().contains("`force`"), "{again}");
    // A forced run that fails at the attachment stage: the old folder is untouched.
    let mut bad = config.clone();
    bad.origin = vec![AttachmentSpec::Group("tendon".into())];
    let failed = run(&surface, info, &bad, &out, true, &Silent).unwrap_err();
    assert!(failed.to_string().contains("tendon"), "{failed}");
    assert_eq!(folder_bytes(&out), before);
    let leftovers: Vec<_> = fs::read_dir(tmp.path()).unwrap().collect();
    assert_eq!(leftovers.len(), 1, "staging folders left behind");
}

#[test]
fn outputs_are_byte_identical_for_one_and_two_threads() {
    let (surface, info) = input_of(PhantomKind::Spindle, 10);
    let tmp = tempfile::tempdir().unwrap();
    let config = small_config(40);
    let mut folders = Vec::new();
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let out = tmp.path().join(format!("t{threads}"));
        pool.install(|| run(&surface, info.clone(), &config, &out, false, &Silent))
            .unwrap();
        folders.push(folder_bytes(&out));
    }
    let [one, two] = [&folders[0], &folders[1]];
    assert_eq!(
        one.keys().collect::<Vec<_>>(),
        two.keys().collect::<Vec<_>>()
    );
    for (name, bytes) in one {
        if name == "report.json" {
            assert_eq!(without_timings(bytes), without_timings(&two[name]));
        } else {
            assert!(
                bytes == &two[name],
                "{name} differs between 1 and 2 threads"
            );
        }
    }
}

/// report.json with every timing removed (keys `timings_s` and `*_seconds`).
fn without_timings(bytes: &[u8]) -> serde_json::Value {
    fn strip(v: &mut serde_json::Value) {
        match v {
            serde_json::Value::Object(map) => {
                map.retain(|k, _| k != "timings_s" && !k.ends_with("seconds"));
                map.values_mut().for_each(strip);
            }
            serde_json::Value::Array(items) => items.iter_mut().for_each(strip),
            _ => {}
        }
    }
    let mut v: serde_json::Value = serde_json::from_slice(bytes).unwrap();
    strip(&mut v);
    v
}

#[test]
fn cuts_become_attachments_and_the_printing_set_is_closed() {
    let (surface, info) = input_of(PhantomKind::Cylinder, 10);
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let mut config = small_config(30);
    config.cuts = vec![HalfSpace::parse("z<=80").unwrap()];
    config.origin = vec![AttachmentSpec::Cut(1)];
    config.insertion = vec![AttachmentSpec::Bottom { axis: 2 }];
    config.outputs.print = Some(default_print_tubes());
    let (report, _) = run(&surface, info, &config, &out, false, &Silent).unwrap();
    assert_eq!(report.surface.cuts.len(), 1);
    assert_eq!(report.fascicles.reached_insertion, 30);
    let length = report.fascicles.length_mm.unwrap();
    assert!((length.mean - 80.0).abs() < 1.0, "{length:?}");
    let print = report.print.unwrap();
    for half in [
        "muscle_a.stl",
        "muscle_b.stl",
        "fibers_a.stl",
        "fibers_b.stl",
    ] {
        let mesh = read_surface(&out.join("print").join(half)).unwrap();
        let check = inspect(&mesh, &Silent).unwrap();
        assert!(check.watertight, "{half} is not watertight");
        assert!(mesh.signed_volume() > 0.0, "{half}");
    }
    let v = print.set.volumes;
    assert!((v.muscle_volume + v.fibers_volume - v.surface_volume).abs() < 0.01 * v.surface_volume);
    assert!(out.join("print/muscle_fibers.3mf").is_file());
}

#[test]
fn phantom_fascicles_reach_the_insertion() {
    // Every fascicle reaches the insertion on spindle, lbend and fan, >= 99% on the biceps
    // (both heads origin).
    for (kind, percent) in [
        (PhantomKind::Spindle, 100),
        (PhantomKind::Lbend, 100),
        (PhantomKind::Fan, 100),
        (PhantomKind::Biceps, 99),
    ] {
        let (surface, _) = input_of(kind, 16);
        let mut config = RunConfig::default();
        config.mesh.resolution = Some(40);
        config.trace.seeds = 300;
        let (labelled, _) = label_surface_with(&surface, &[], &[], &config.attach).unwrap();
        let (tets, _) = mesh(&labelled, &config.mesh_options(), &Silent).unwrap();
        let (field, _) = solve(tets, &config.solve, &Silent).unwrap();
        let (_, report) = trace(&field, &config.trace_options(), &Silent).unwrap();
        let reached = report.terminations.reached_insertion;
        assert!(
            reached * 100 >= percent * 300,
            "{kind:?}: {reached} of 300 reached the insertion: {:?}",
            report.terminations
        );
    }
}

#[test]
fn cylinder_potential_is_linear_and_its_fascicles_straight_at_the_default_size() {
    // The exact solution is u = z / 100 and every fascicle an axial line 100 mm long. The
    // attachment-conforming boundary puts every Dirichlet node on its cap plane, and the
    // side's facets (the phantom is an exact prism) are planar facets the boundary follows:
    // every wall face lies in one facet's vertical plane, so P1 holds u = z / 100 exactly.
    let (surface, _) = input_of(PhantomKind::Cylinder, PhantomOptions::default().resolution);
    let config = RunConfig::default();
    let (labelled, _) = label_surface_with(&surface, &[], &[], &config.attach).unwrap();
    let (tets, mesh_report) = mesh(&labelled, &config.mesh_options(), &Silent).unwrap();
    assert_eq!(mesh_report.conform.unresolved_edges, 0);
    assert_eq!(mesh_report.conform.faces_by_centroid, 0);
    assert!(mesh_report.min_dihedral_deg > 10.0, "{mesh_report:?}");
    for (f, label) in tets.faces.iter().zip(&tets.face_label) {
        let plane = match label {
            Label::Origin => 100.0,
            Label::Insertion => 0.0,
            Label::Free => {
                let [a, b, c] = f.map(|n| tets.nodes[n as usize]);
                let normal = crate::geom::triangle::unit_normal(a, b, c);
                assert!(normal.z.abs() < 1e-9, "a wall face leans: {normal}");
                continue;
            }
        };
        for &n in f {
            let z = tets.nodes[n as usize].z;
            assert!((z - plane).abs() < 1e-9, "{label:?} node at z = {z}");
        }
    }
    let (field, _) = solve(tets, &config.solve, &Silent).unwrap();
    let worst = field
        .mesh
        .nodes
        .iter()
        .zip(&field.potential)
        .map(|(p, u)| (u - p.z / 100.0).abs())
        .fold(0.0, f64::max);
    // Measured 6e-10 (the solver's tolerance); 9e-5 with staggered facets and chords.
    assert!(worst < 1e-6, "max |u - z/100| = {worst}");
    let mut options = config.trace_options();
    options.seeds = 200;
    let (lines, report) = trace(&field, &options, &Silent).unwrap();
    assert_eq!(report.terminations.reached_insertion, 200);
    for line in &lines.lines {
        let length = *line.arc_length.last().unwrap();
        assert!((length - 100.0).abs() < 1e-6, "length {length}");
        let start = line.points[0];
        let drift = line
            .points
            .iter()
            .map(|p| (p.truncate() - start.truncate()).length())
            .fold(0.0, f64::max);
        // Measured 1.4e-7 mm at most over 1000 lines (0.0127 mm before the facets were
        // followed): the solver's tolerance.
        assert!(drift < 1e-5, "lateral drift {drift} from {start}");
    }
    let metrics = fascicle_metrics(&lines, &field, &config.metrics).unwrap();
    let curvature = metrics.curvature_per_mm.unwrap();
    // Measured 0 (0.0020 per mm before).
    assert!(curvature.max < 1e-6, "{curvature:?}");
}

/// The volume of `{inside a closed outward surface} ∩ {z >= z0 when up, z <= z0 otherwise} ∩
/// {sign * x >= 0}` (any sign when 0), by the divergence theorem with `F = (0, 0, z - z0)`, which
/// vanishes on the plane z = z0 and is tangent to the plane x = 0: the surface's triangles are
/// clipped to the region and `∫ (z - z0) n_z dA` summed.
fn volume_beyond(triangles: &[[DVec3; 3]], z0: f64, up: bool, sign: f64) -> f64 {
    let dz = if up { 1.0 } else { -1.0 };
    let keep = |p: DVec3| [dz * (p.z - z0), sign * p.x];
    let mut total = 0.0;
    for t in triangles {
        let mut poly: Vec<DVec3> = t.to_vec();
        for axis in 0..2 {
            if axis == 1 && sign == 0.0 {
                continue;
            }
            let mut out = Vec::new();
            for i in 0..poly.len() {
                let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
                let (fa, fb) = (keep(a)[axis], keep(b)[axis]);
                if fa >= 0.0 {
                    out.push(a);
                }
                if (fa >= 0.0) != (fb >= 0.0) {
                    out.push(a + (b - a) * (fa / (fa - fb)));
                }
            }
            poly = out;
            if poly.len() < 3 {
                break;
            }
        }
        for i in 1..poly.len().saturating_sub(1) {
            let (a, b, c) = (poly[0], poly[i], poly[i + 1]);
            let n_area = 0.5 * (b - a).cross(c - a);
            total += ((a.z + b.z + c.z) / 3.0 - z0) * n_area.z;
        }
    }
    total
}

#[test]
fn the_whole_biceps_keeps_its_tendons_and_its_fascicles_reach_the_insertion() {
    use crate::surface::phantom::biceps_whole::{DISTAL_TIP_Z, PROXIMAL_TIP_Z, TENDON_LENGTH};
    let (surface, _) = input_of(
        PhantomKind::BicepsWhole,
        PhantomOptions::default().resolution,
    );
    // As an STL would bring it: no groups, so `auto` finds the tendon tips.
    let mut surface = surface;
    surface.face_groups = vec![0; surface.len()];
    surface.groups = vec![crate::surface::UNNAMED_GROUP.to_string()];
    let mut config = RunConfig::default();
    config.trace.seeds = 400;
    let (labelled, attach) = label_surface_with(&surface, &[], &[], &config.attach).unwrap();
    assert!(attach.warnings.is_empty(), "{:?}", attach.warnings);
    let tips = &attach.auto[0].tips;
    let at = |role: &str| -> Vec<f64> {
        tips.iter()
            .filter(|t| t.role == role)
            .map(|t| t.position[2])
            .collect()
    };
    assert_eq!(at("origin").len(), 2, "{tips:#?}");
    assert!(
        at("origin").iter().all(|&z| z > PROXIMAL_TIP_Z - 1.0),
        "{tips:#?}"
    );
    assert!(at("insertion") == [at("insertion")[0]] && at("insertion")[0] < DISTAL_TIP_Z + 1.0);
    let (tets, report) = mesh(&labelled, &config.mesh_options(), &Silent).unwrap();
    assert!(report.warnings.is_empty(), "{:?}", report.warnings);
    assert_eq!(report.stuffing.as_ref().unwrap().dropped_components, 0);
    assert!(report.tets <= 400_000, "{} tets", report.tets);
    assert!(
        report.min_dihedral_deg >= 10.0,
        "{}",
        report.min_dihedral_deg
    );
    assert!(report.faces.origin > 0 && report.faces.insertion > 0);
    // The tet mesh's volume in each tendon's last 30 mm against the surface's.
    let surface_triangles: Vec<[DVec3; 3]> =
        (0..surface.len()).map(|t| surface.corners(t)).collect();
    let mesh_triangles: Vec<[DVec3; 3]> = tets
        .faces
        .iter()
        .map(|f| f.map(|n| tets.nodes[n as usize]))
        .collect();
    for (z0, up, sign, name) in [
        (
            PROXIMAL_TIP_Z - TENDON_LENGTH,
            true,
            -1.0,
            "long head tendon",
        ),
        (
            PROXIMAL_TIP_Z - TENDON_LENGTH,
            true,
            1.0,
            "short head tendon",
        ),
        (DISTAL_TIP_Z + TENDON_LENGTH, false, 0.0, "distal tendon"),
    ] {
        let want = volume_beyond(&surface_triangles, z0, up, sign);
        let got = volume_beyond(&mesh_triangles, z0, up, sign);
        eprintln!("{name}: mesh {got:.1} mm³ vs surface {want:.1} mm³");
        assert!(want > 100.0, "{name}: {want}");
        assert!(
            (got - want).abs() < 0.05 * want,
            "{name}: mesh {got} vs surface {want}"
        );
    }
    let (field, _) = solve(tets, &config.solve, &Silent).unwrap();
    let (_, trace_report) = trace(&field, &config.trace_options(), &Silent).unwrap();
    let reached = trace_report.terminations.reached_insertion;
    assert!(
        reached * 100 >= 99 * 400,
        "{reached} of 400: {:?}",
        trace_report.terminations
    );
}

#[test]
fn the_curved_fan_runs_from_its_whole_border_to_its_tendon_with_defaults() {
    use crate::surface::phantom::curved_fan::{border, HALF_ANGLE, RADIUS};
    let (mut surface, _) = input_of(PhantomKind::CurvedFan, PhantomOptions::default().resolution);
    // As an STL would bring it: no groups, so `auto` decides.
    surface.face_groups = vec![0; surface.len()];
    surface.groups = vec![crate::surface::UNNAMED_GROUP.to_string()];
    let mut config = RunConfig::default();
    config.trace.seeds = 400;
    let (labelled, attach) = label_surface_with(&surface, &[], &[], &config.attach).unwrap();
    assert!(
        attach.auto[0].rule.contains("a fan"),
        "{}",
        attach.auto[0].rule
    );
    let (tets, report) = mesh(&labelled, &config.mesh_options(), &Silent).unwrap();
    assert!(
        report.min_dihedral_deg >= 10.0,
        "{}",
        report.min_dihedral_deg
    );
    let (field, _) = solve(tets, &config.solve, &Silent).unwrap();
    let (fascicles, trace_report) = trace(&field, &config.trace_options(), &Silent).unwrap();
    let reached = trace_report.terminations.reached_insertion;
    assert!(reached * 100 >= 99 * 400, "{reached} of 400");
    // Every fascicle starts at the border and ends on the tendon; together they start from
    // one corner to the other.
    let mut phis = Vec::new();
    for line in &fascicles.lines {
        let (first, last) = (line.points[0], *line.points.last().unwrap());
        let (theta, phi) = ((-first.z / first.length()).acos(), first.y.atan2(first.x));
        assert!(RADIUS * (border(phi) - theta) < 12.0, "starts at {first}");
        assert!(last.x < -8.0, "ends at {last}");
        phis.push(phi);
    }
    let spread = phis.iter().copied().fold(f64::NEG_INFINITY, f64::max)
        - phis.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(spread > 1.8 * (HALF_ANGLE - 5f64.to_radians()), "{spread}");
}

#[test]
fn lines_that_cannot_reach_the_insertion_fail_fast() {
    // The whole biceps with a poor choice: the distal tip as the origin and one head's tip as
    // the insertion, seeded by area so that lines start where the flux does not lead to it.
    let (surface, _) = input_of(PhantomKind::BicepsWhole, 24);
    let mut surface = surface;
    surface.face_groups = vec![0; surface.len()];
    surface.groups = vec![crate::surface::UNNAMED_GROUP.to_string()];
    let mut config = RunConfig::default();
    config.mesh.resolution = Some(40);
    config.trace.seeds = 300;
    config.trace.seeding = crate::trace::SeedingMethod::Area;
    let (_, attach) = label_surface_with(&surface, &[], &[], &config.attach).unwrap();
    let tips = &attach.auto[0].tips;
    let distal = tips.iter().find(|t| t.role == "insertion").unwrap().number;
    let head = tips.iter().find(|t| t.role == "origin").unwrap().number;
    let (labelled, _) = label_surface_with(
        &surface,
        &[AttachmentSpec::Tip(distal)],
        &[AttachmentSpec::Tip(head)],
        &config.attach,
    )
    .unwrap();
    let (tets, _) = mesh(&labelled, &config.mesh_options(), &Silent).unwrap();
    let (field, _) = solve(tets, &config.solve, &Silent).unwrap();
    let (_, report) = trace(&field, &config.trace_options(), &Silent).unwrap();
    let t = &report.terminations;
    let failed = t.stalled + t.left_volume + t.too_long;
    assert!(failed >= 50, "{t:?}");
    assert_eq!(t.too_long, 0, "{t:?}");
    // Every line, failing or not, costs some tens of steps, not the step budget (100,000).
    let attempts = report.steps.accepted + report.steps.rejected + report.steps.slides;
    assert!(attempts < 200 * 300, "{:?}", report.steps);
}

#[test]
fn biceps_metrics_converge_with_the_cell_size() {
    // Twice the default cell (about 31k tets) against the default (about 211k): the mean
    // pennations (to the line of action and to each attachment) within 1 degree and the mean
    // length within 0.5%. (The default against half its cell, 1.65M tets, measured closer still:
    // 0.6 degrees and 0.01%.)
    let (surface, _) = input_of(PhantomKind::Biceps, PhantomOptions::default().resolution);
    let config = RunConfig::default();
    let (labelled, _) = label_surface_with(&surface, &[], &[], &config.attach).unwrap();
    let metrics_at = |cell_size: Option<f64>| {
        let mut options = config.mesh_options();
        options.cell_size = cell_size;
        let (tets, report) = mesh(&labelled, &options, &Silent).unwrap();
        let (field, _) = solve(tets, &config.solve, &Silent).unwrap();
        let mut trace_options = config.trace_options();
        trace_options.seeds = 300;
        let (lines, _) = trace(&field, &trace_options, &Silent).unwrap();
        let m = crate::trace::metrics::fascicle_metrics(&lines, &field, &config.metrics).unwrap();
        (report.cell_size, m)
    };
    let (h, fine) = metrics_at(None);
    let (_, coarse) = metrics_at(Some(2.0 * h));
    let mean = |s: Option<crate::trace::metrics::Summary>| s.unwrap().mean;
    let pairs = [
        (
            "line of action",
            mean(coarse.pennation_deg),
            mean(fine.pennation_deg),
        ),
        (
            "insertion",
            mean(coarse.attachment_pennation_deg.insertion),
            mean(fine.attachment_pennation_deg.insertion),
        ),
        (
            "origin",
            mean(coarse.attachment_pennation_deg.origin),
            mean(fine.attachment_pennation_deg.origin),
        ),
    ];
    for (name, a, b) in pairs {
        assert!((a - b).abs() < 1.0, "pennation to the {name}: {a} vs {b}");
    }
    let (a, b) = (mean(coarse.length_mm), mean(fine.length_mm));
    assert!((a - b).abs() < 0.005 * b, "length {a} vs {b}");
}

/// The sheet-pennate phantom run with its walls as origins and its sheet as an internal
/// insertion, flux condition.
fn sheet_run(angle: f64, dir: &Path) -> Computed {
    use crate::surface::phantom::sheet_pennate::{build, WALL_X};
    let (muscle, sheet) = build(angle, 1.0);
    let sheet_path = dir.join(format!("sheet-{angle}.stl"));
    crate::surface::write_surface(&sheet_path, &sheet).unwrap();
    let mut config = RunConfig::default();
    let x = WALL_X - 0.05;
    config.origin = vec![
        format!("plane:x>={x}").parse().unwrap(),
        format!("plane:x<=-{x}").parse().unwrap(),
    ];
    config.insertion = vec![AttachmentSpec::Inside(sheet_path)];
    config.solve.bc = crate::field::solve::BoundaryCondition::Flux;
    config.mesh.min_cell_size = Some(0.4);
    config.trace.seeds = 400;
    config.metrics.coverage_samples = 64;
    config.outputs.render = None;
    let info = InputInfo::of(&muscle, "sheet-pennate", "phantom", 1.0, vec![]);
    compute(&muscle, info, &config, &Silent).unwrap()
}

#[test]
fn fascicles_end_on_an_internal_sheet_from_both_sides_at_the_built_angle() {
    use crate::surface::phantom::sheet_pennate::{fibre_length, THICKNESS};
    let dir = tempfile::tempdir().unwrap();
    for angle in [20.0, 35.0] {
        let c = sheet_run(angle, dir.path());
        let m = &c.report.fascicles;
        let length = m.length_mm.unwrap();
        let at_sheet = m.attachment_pennation_deg.insertion.unwrap();
        eprintln!(
            "{angle} deg: reach {}/{}, length {:.2} (built {:.2}), at the sheet {:.2} deg, \
             mesh {} tets, dihedral {:.1}-{:.1}",
            m.reached_insertion,
            m.seeded,
            length.mean,
            fibre_length(angle),
            at_sheet.mean,
            c.report.mesh.tets,
            c.report.mesh.min_dihedral_deg,
            c.report.mesh.max_dihedral_deg
        );
        assert!(m.reached_insertion as f64 >= 0.99 * m.seeded as f64);
        assert!(
            (length.mean / fibre_length(angle) - 1.0).abs() < 0.02,
            "{length:?}"
        );
        assert!((at_sheet.mean - angle).abs() < 2.0, "{at_sheet:?}");
        // Fascicles end on both faces of the sheet.
        let ends = |sign: f64| {
            c.fascicles
                .lines
                .iter()
                .filter(|l| l.termination == crate::trace::Termination::ReachedInsertion)
                .filter(|l| {
                    let p = l.points.last().unwrap();
                    p.x * sign > 0.0 && p.x.abs() < THICKNESS
                })
                .count()
        };
        assert!(
            ends(1.0) > 150 && ends(-1.0) > 150,
            "{} {}",
            ends(1.0),
            ends(-1.0)
        );
        // One closed, valid mesh without the sheet's inside.
        c.field.mesh.validate().unwrap();
        assert!(
            c.report.mesh.min_dihedral_deg >= 9.5,
            "{}",
            c.report.mesh.min_dihedral_deg
        );
        assert_eq!(c.report.attach.sheets.len(), 1);
        assert!(c.report.attach.sheets[0].reaches_surface);
        // The sheet is its own 2D group, holding every insertion face (the walls are the
        // origin), and mesh.msh keeps the faces' attachment first: read back, the labels are
        // the same (the faces come back in the entities' order).
        let mesh = &c.field.mesh;
        let sheet = mesh
            .groups
            .iter()
            .position(|g| g.dim == 2 && g.name == format!("inside:sheet-{angle}"))
            .expect("the sheet's group");
        let on_sheet = (0..mesh.faces.len()).filter(|&f| mesh.face_group[f] as usize == sheet);
        assert!(on_sheet
            .clone()
            .all(|f| mesh.face_label[f] == Label::Insertion));
        assert_eq!(on_sheet.count(), mesh.count_label(Label::Insertion));
        let path = dir.path().join(format!("sheet-{angle}.msh"));
        crate::volume::msh::write_msh_file(&path, mesh, false).unwrap();
        let (back, _) = read_msh_file(&path).unwrap();
        for label in [Label::Origin, Label::Insertion, Label::Free] {
            assert_eq!(
                back.count_label(label),
                mesh.count_label(label),
                "{label:?}"
            );
        }
    }
}

/// The `ccx` executable, or `None` (with a note) where CalculiX is not installed; CI sets
/// `FASCICLE_REQUIRE_CCX` so that a missing solver fails there instead of skipping.
fn calculix() -> Option<std::path::PathBuf> {
    let found = std::env::var_os("PATH").and_then(|paths| {
        std::env::split_paths(&paths)
            .map(|d| d.join("ccx"))
            .find(|p| p.is_file())
    });
    if found.is_none() {
        assert!(
            std::env::var_os("FASCICLE_REQUIRE_CCX").is_none(),
            "ccx (Debian's calculix-ccx) is required here"
        );
        eprintln!("ccx not found: the CalculiX runs are skipped");
    }
    found
}

/// Writes `model` with `options` as `NAME.inp` in `dir`, runs `ccx` on it and returns the
/// total reaction force of the insertion from its `.dat`; fails on any card the solver could
/// not read.
fn ccx_reaction(
    ccx: &Path,
    dir: &Path,
    name: &str,
    model: &crate::export::fe_model::FeModel,
    options: &crate::export::fe_model::ModelOptions,
) -> DVec3 {
    let mut text = Vec::new();
    crate::export::calculix::write_calculix(&mut text, model, Some(options)).unwrap();
    fs::write(dir.join(format!("{name}.inp")), &text).unwrap();
    let out = std::process::Command::new(ccx)
        .arg("-i")
        .arg(name)
        .current_dir(dir)
        .env("OMP_NUM_THREADS", "1")
        .output()
        .unwrap();
    let log = String::from_utf8_lossy(&out.stdout).to_lowercase()
        + &String::from_utf8_lossy(&out.stderr).to_lowercase();
    assert!(out.status.success(), "{log}");
    for bad in [
        "warning",
        "error",
        "not recognized",
        "cannot be interpreted",
    ] {
        assert!(!log.contains(bad), "ccx: {bad}:\n{log}");
    }
    let dat = fs::read_to_string(dir.join(format!("{name}.dat"))).unwrap();
    let mut lines = dat.lines();
    lines
        .by_ref()
        .find(|l| l.contains("total force") && l.contains("set INSERTION"))
        .expect("the insertion's total force");
    let values: Vec<f64> = lines
        .find(|l| !l.trim().is_empty())
        .unwrap()
        .split_whitespace()
        .map(|x| x.parse().unwrap())
        .collect();
    DVec3::from_slice(&values)
}

/// A transversely isotropic test material: E 10 along the fibre, 1 across, Poisson 0.3.
fn ten_to_one() -> crate::export::fe_model::TransverselyIsotropic {
    crate::export::fe_model::TransverselyIsotropic {
        e_fibre: 10.0,
        e_across: 1.0,
        nu_fibre_across: 0.3,
        nu_across: 0.3,
        g_fibre_across: None,
    }
}

#[test]
fn calculix_stretches_the_cylinder_by_its_fibre_and_its_cross_modulus() {
    use crate::export::fe_model::{Elements, FeModel, ModelOptions};
    let Some(ccx) = calculix() else { return };
    let dir = tempfile::tempdir().unwrap();
    let (surface, info) = input_of(PhantomKind::Cylinder, 24);
    let mut config = small_config(50);
    config.outputs.render = None;
    let c = compute(&surface, info, &config, &Silent).unwrap();
    let mesh = &c.field.mesh;
    // The mean section, volume / length: the conforming boundary's facets make the sections a
    // little smaller than the caps', so this, not the caps' area, gives a prism's stiffness.
    let volume: f64 = mesh
        .tets
        .iter()
        .map(|t| {
            let [a, b, c, d] = t.map(|v| mesh.nodes[v as usize]);
            crate::volume::tet_signed_volume(a, b, c, d)
        })
        .sum();
    let area = volume / 100.0;
    let circle = std::f64::consts::PI * 400.0;
    let options = ModelOptions {
        muscle: ten_to_one(),
        ..ModelOptions::default()
    };
    // Fibres across the axis: the same mesh with every tet's fibre along x.
    let mut across = c.field.clone();
    across.cell_gradient = vec![DVec3::NEG_X; across.cell_gradient.len()];
    for (name, field, modulus) in [("along", &c.field, 10.0), ("across", &across, 1.0)] {
        for elements in [Elements::Tet4, Elements::Tet10] {
            let model = FeModel::new(field, elements).unwrap();
            assert!((model.line.length - 100.0).abs() < 0.01, "{:?}", model.line);
            let f = ccx_reaction(
                &ccx,
                dir.path(),
                &format!("{name}-{elements}"),
                &model,
                &options,
            );
            let expected = modulus * area * 0.01;
            eprintln!(
                "{name} {elements}: {} nodes, reaction {:.4} N, E A strain {expected:.4} N \
                 (with pi r²: {:.4} N)",
                model.node_count(),
                f.length(),
                modulus * circle * 0.01
            );
            // Uniaxial stress is exact in linear and quadratic tets alike.
            assert!(
                (f.length() / expected - 1.0).abs() < 2e-3,
                "{f} vs {expected}"
            );
            assert!((f.length() / (modulus * circle * 0.01) - 1.0).abs() < 0.03);
            // The insertion is pulled along the line: the reaction points along it.
            assert!(f.normalize().dot(model.line.axis) > 0.9999, "{f}");
        }
    }
}

#[test]
fn calculix_pulls_the_sheet_of_the_bipennate_phantom_between_the_isotropic_limits() {
    use crate::export::fe_model::{Elements, FeModel, Hold, ModelOptions, TransverselyIsotropic};
    let Some(ccx) = calculix() else { return };
    let dir = tempfile::tempdir().unwrap();
    let mut reactions = Vec::new();
    for angle in [20.0, 35.0] {
        let c = sheet_run(angle, dir.path());
        let model = FeModel::new(&c.field, Elements::Tet4).unwrap();
        // The walls run along the line of action: held in every direction.
        assert!(
            model.line.origin_facing < 0.1,
            "{}",
            model.line.origin_facing
        );
        assert_eq!(model.line.hold(Hold::Auto), Hold::Fixed);
        let run = |name: &str, muscle: TransverselyIsotropic| {
            let options = ModelOptions {
                muscle,
                ..ModelOptions::default()
            };
            ccx_reaction(
                &ccx,
                dir.path(),
                &format!("{name}-{angle}"),
                &model,
                &options,
            )
            .length()
        };
        let fibres = run("fibres", ten_to_one());
        // Isotropic with E 1: the material across the fibre everywhere; E 10 gives ten times
        // this (linear), the material along the fibre everywhere.
        let soft = run("soft", TransverselyIsotropic::isotropic(1.0, 0.3));
        eprintln!(
            "{angle} deg: {} tets, line {:.2} mm, reaction {fibres:.3} N between {soft:.3} and \
             {:.3}",
            c.field.mesh.tets.len(),
            model.line.length,
            10.0 * soft
        );
        assert!(soft < fibres && fibres < 10.0 * soft);
        reactions.push(fibres);
    }
    assert!(reactions[1] < reactions[0], "{reactions:?}");
}

#[test]
fn a_given_tendon_classifies_by_its_regions_and_cuts_the_muscle_length_there() {
    use crate::trace::tendon::given::parse_specs;
    let (surface, info) = input_of(PhantomKind::Cylinder, PhantomOptions::default().resolution);
    let mut config = RunConfig::default();
    config.trace.seeds = 200;
    config.outputs.render = None;
    // The cylinder's top 20 mm and bottom 10 mm are tendon: every straight fascicle (z from
    // 100 down to 0) has 70 mm of muscle, to the bisection's 1/1024 of a step.
    config.tendon_given = parse_specs("plane:z>=80,plane:z<=10").unwrap();
    let c = compute(&surface, info.clone(), &config, &Silent).unwrap();
    let m = c.report.fascicles.muscle_length_mm.unwrap();
    assert!(
        (m.mean - 70.0).abs() < 0.01 && m.max - m.min < 0.02,
        "{m:?}"
    );
    let lengths = c.report.fascicles.length_mm.unwrap();
    assert!((lengths.mean - 100.0).abs() < 1e-3, "{lengths:?}");
    // The tets by their centroids: about 30% of the volume, both ends tendon.
    let t = c.report.tendon.as_ref().unwrap();
    assert!(
        (t.tendon_volume_share - 0.3).abs() < 0.03,
        "{}",
        t.tendon_volume_share
    );
    assert!(t.origin.tendon && t.insertion.tendon, "{t:?}");
    let tendon = c.field.mesh.tendon_tets().unwrap();
    for (k, tet) in c.field.mesh.tets.iter().enumerate() {
        let z = tet
            .iter()
            .map(|&n| c.field.mesh.nodes[n as usize].z)
            .sum::<f64>()
            / 4.0;
        assert_eq!(tendon[k], z >= 80.0 || z <= 10.0, "tet {k} at z {z}");
    }
    // A tendon over the whole muscle is an error that names the option; one outside it a
    // warning, and every tet muscle.
    config.tendon_given = parse_specs("plane:z>=-1").unwrap();
    let Err(e) = compute(&surface, info.clone(), &config, &Silent) else {
        panic!("a tendon over the whole muscle ran");
    };
    let e = e.to_string();
    assert!(e.contains("`tendon`") && e.contains("whole muscle"), "{e}");
    config.tendon_given = parse_specs("plane:z>=1000").unwrap();
    let c = compute(&surface, info, &config, &Silent).unwrap();
    assert_eq!(c.report.tendon.as_ref().unwrap().tendon_tets, 0);
    assert!(
        c.report.warnings.iter().any(|w| w.contains("no tet")),
        "{:?}",
        c.report.warnings
    );
    let m = c.report.fascicles.muscle_length_mm.unwrap();
    assert!((m.mean - 100.0).abs() < 1e-3, "{m:?}");
}
