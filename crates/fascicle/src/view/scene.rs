//! A run folder or a surface as the page draws it: the prepared surface with one region code
//! per face, a spread subset of the fascicles (as render.png picks them) with each line's
//! measures, and the run's numbers. Only what is drawn is kept, so a run of 250,000 fascicles
//! gives a scene as small as a run of 1,000.

use std::path::Path;

use glam::DVec3;
use serde::Serialize;

use super::{FREE, INSERTION, MAX_ORIGINS};
use crate::error::Result;
use crate::export::fascicles_vtp::DatasetLines;
use crate::geom::polyline::simplified;
use crate::geom::{Label, SurfaceIndex, TriMesh};
use crate::io::vtk_xml::read_dataset_file;
use crate::pipeline::run_folder::{ReportDigest, RunFolder, StatDigest};
use crate::render::regions::Regions;
use crate::render::{drawn_lines, RenderOptions};
use crate::surface::io::read_surface;
use crate::surface::{label_surface_with, prepare_surface, AttachOptions, RepairOptions};
use crate::trace::metrics::{estimated_line_of_action, line_of_action, line_pennations_deg};
use crate::trace::{Fascicle, Fascicles};

/// A fascicles.csv larger than this is not read for the muscle lengths (the scene goes without
/// them rather than parse gigabytes).
pub const MAX_CSV_BYTES: u64 = 256 << 20;

/// The drawn lines stay within this fraction of the surface's diagonal of the traced ones
/// (0.15 mm on a 300 mm muscle: under a pixel of a full-screen view).
pub const DRAWN_TOLERANCE: f64 = 5e-4;

/// The surface as drawn and painted: flat arrays, ready for a WebGL buffer.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SceneSurface {
    /// x, y, z per vertex.
    pub positions: Vec<f32>,
    /// Three vertex indices per face.
    pub triangles: Vec<u32>,
    /// One region code per face ([`super::FREE`], origins `1..`, [`super::INSERTION`]).
    pub regions: Vec<u8>,
    /// Per face, 1 where it bounds the tendon (the run's Tendon tets), when the run has one.
    pub tendon: Option<Vec<u8>>,
}

/// Measured DTI tracts as `compare` scored them (its compare_points.csv): polylines and, per
/// point, the angle between the tract and the run's fibre field.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct SceneTracts {
    /// The tracts in the file (the drawn ones are every k-th, at most the line budget).
    pub total: usize,
    /// Tract `k`'s points are `offsets[k]..offsets[k + 1]`.
    pub offsets: Vec<u32>,
    pub points: Vec<f32>,
    /// Per point, the angle to the field in degrees (NaN outside the muscle).
    pub angle_deg: Vec<f32>,
}

/// The drawn fascicles: polylines in flat arrays and one measure per line.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct SceneLines {
    /// The fascicles of the run (the drawn ones are a spread subset).
    pub total: usize,
    /// Line `k`'s points are `offsets[k]..offsets[k + 1]` (points, not floats).
    pub offsets: Vec<u32>,
    /// x, y, z per point.
    pub points: Vec<f32>,
    /// The potential at each point.
    pub potential: Vec<f32>,
    /// Per line, its number in the run's fascicles.vtp and fascicles.csv.
    pub index: Vec<u32>,
    pub length_mm: Vec<f32>,
    /// The part inside the belly (from fascicles.csv), when the run has it.
    pub muscle_length_mm: Option<Vec<f32>>,
    /// The chord's angle to the line of action.
    pub pennation_deg: Vec<f32>,
    /// [`crate::trace::Termination::code`] per line.
    pub termination: Vec<u8>,
    /// The origin region (head) each line starts from, 0 for none.
    pub head: Vec<u8>,
}

/// Everything the page draws.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Scene {
    /// The muscle's name (the input's file name).
    pub title: String,
    pub surface: SceneSurface,
    pub lines: SceneLines,
    /// The tracts of the run's `compare`, when it was run.
    pub tracts: Option<SceneTracts>,
    /// The attachment faces of the run's mesh inside the muscle (internal sheets), when it
    /// has any: `regions` holds the origin as 1 and the insertion as [`INSERTION`].
    pub sheets: Option<SceneSurface>,
    /// The run's numbers, as label and value.
    pub numbers: Vec<[String; 2]>,
    /// What was guessed or left out while reading (shown on the page).
    pub notes: Vec<String>,
}

fn surface_scene(surface: &TriMesh, regions: Vec<u8>, tendon: Option<Vec<u8>>) -> SceneSurface {
    SceneSurface {
        tendon,
        positions: surface
            .vertices
            .iter()
            .flat_map(|v| [v.x as f32, v.y as f32, v.z as f32])
            .collect(),
        triangles: surface.triangles.iter().flatten().copied().collect(),
        regions,
    }
}

/// One region code per face of `surface` from attachment `labels`: each origin patch (by
/// area, largest first) its own head `1..=MAX_ORIGINS` (further patches join the last),
/// every insertion face [`INSERTION`].
pub fn region_codes(surface: &TriMesh, labels: &[Label]) -> Vec<u8> {
    let regions = Regions::of_surface(surface, labels);
    regions
        .of_triangle
        .iter()
        .map(|&r| region_code(&regions, r))
        .collect()
}

/// The code of region `r` of `regions`: an origin patch its head by rank (capped at
/// [`MAX_ORIGINS`]), every insertion patch [`INSERTION`], no region [`FREE`].
fn region_code(regions: &Regions, r: Option<u32>) -> u8 {
    match r.map(|r| &regions.regions[r as usize]) {
        Some(r) if r.label == Label::Origin => r.rank.min(MAX_ORIGINS as usize - 1) as u8 + 1,
        Some(r) if r.label == Label::Insertion => INSERTION,
        _ => FREE,
    }
}

/// Per face of `surface`, the face of `boundary` (a run's mesh boundary, whose faces differ
/// from the surface's) nearest its centroid. O(T log B).
pub fn nearest_boundary_faces(surface: &TriMesh, boundary: &TriMesh) -> Vec<Option<u32>> {
    use rayon::prelude::*;
    let index = SurfaceIndex::new(boundary);
    (0..surface.len())
        .into_par_iter()
        .map(|t| {
            let [a, b, c] = surface.corners(t);
            index
                .closest_point((a + b + c) / 3.0)
                .map(|hit| hit.triangle)
        })
        .collect()
}

/// The labels of `surface`'s faces taken from a labelled `boundary`: each face takes the label
/// of the boundary face nearest its centroid ([`nearest_boundary_faces`]).
pub fn labels_from_boundary(
    surface: &TriMesh,
    boundary: &TriMesh,
    boundary_labels: &[Label],
) -> Vec<Label> {
    nearest_boundary_faces(surface, boundary)
        .into_iter()
        .map(|f| {
            f.and_then(|f| boundary_labels.get(f as usize).copied())
                .unwrap_or(Label::Free)
        })
        .collect()
}

/// Per face of a run's mesh `boundary`, whether it lies inside the muscle rather than on its
/// outer `surface`: its centroid farther than 0.2% of the surface's diagonal from it (the mesh
/// boundary follows the surface far closer; a sheet 1 mm thick in a 100 mm muscle lies 5 times
/// farther). O(B log T).
pub fn inner_faces(surface: &TriMesh, boundary: &TriMesh) -> Vec<bool> {
    use rayon::prelude::*;
    let reach = 0.002 * surface.bounding_box().diagonal();
    let index = SurfaceIndex::new(surface);
    (0..boundary.len())
        .into_par_iter()
        .map(|f| {
            let [a, b, c] = boundary.corners(f);
            index
                .closest_point_within((a + b + c) / 3.0, reach)
                .is_none()
        })
        .collect()
}

/// The inner attachment faces of a mesh boundary as one drawn surface (`None` without any).
fn sheet_scene(boundary: &TriMesh, labels: &[Label], inner: &[bool]) -> Option<SceneSurface> {
    let faces: Vec<usize> = (0..boundary.len())
        .filter(|&f| inner[f] && labels[f] != Label::Free)
        .collect();
    if faces.is_empty() {
        return None;
    }
    let mut positions = Vec::with_capacity(9 * faces.len());
    let mut regions = Vec::with_capacity(faces.len());
    for &f in &faces {
        for v in boundary.corners(f) {
            positions.extend([v.x as f32, v.y as f32, v.z as f32]);
        }
        regions.push(if labels[f] == Label::Origin {
            1
        } else {
            INSERTION
        });
    }
    Some(SceneSurface {
        positions,
        triangles: (0..3 * faces.len() as u32).collect(),
        regions,
        tendon: None,
    })
}

/// The tracts of a compare_points.csv (columns `tract,point,x,y,z,inside,field_angle_deg,
/// ...`), every k-th so that at most `max_tracts` are drawn (0: all); `None` when the file is
/// missing, unreadable or over [`MAX_CSV_BYTES`].
pub fn compare_tracts(path: &Path, max_tracts: usize) -> Option<SceneTracts> {
    if std::fs::metadata(path).ok()?.len() > MAX_CSV_BYTES {
        return None;
    }
    let text = std::fs::read_to_string(path).ok()?;
    let mut rows = text.lines();
    let header: Vec<&str> = rows.next()?.split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name);
    let (tract, x, angle) = (col("tract")?, col("x")?, col("field_angle_deg")?);
    let mut parsed: Vec<(u64, [f32; 3], f32)> = Vec::new();
    for row in rows {
        let f: Vec<&str> = row.split(',').collect();
        let num = |i: usize| f.get(i).and_then(|v| v.parse::<f32>().ok());
        let p = [num(x)?, num(x + 1)?, num(x + 2)?];
        let a = num(angle).unwrap_or(f32::NAN);
        parsed.push((f.get(tract)?.parse().ok()?, p, a));
    }
    let mut ids: Vec<u64> = parsed.iter().map(|r| r.0).collect();
    ids.dedup();
    let total = ids.len();
    let stride = if max_tracts == 0 {
        1
    } else {
        total.div_ceil(max_tracts).max(1)
    };
    let mut out = SceneTracts {
        total,
        offsets: vec![0],
        ..SceneTracts::default()
    };
    let mut k = 0usize;
    let mut i = 0usize;
    while i < parsed.len() {
        let id = parsed[i].0;
        let end = (i..parsed.len())
            .find(|&j| parsed[j].0 != id)
            .unwrap_or(parsed.len());
        if k % stride == 0 {
            for (_, p, a) in &parsed[i..end] {
                out.points.extend(p);
                out.angle_deg.push(*a);
            }
            out.offsets.push((out.points.len() / 3) as u32);
        }
        k += 1;
        i = end;
    }
    Some(out)
}

/// The drawn lines of `fascicles` (`picked`, in drawing order; `whole[k]` is line
/// `picked[k]` with all its points, `fascicles` may hold only the lines' ends) with their
/// measures: pennation against `axis`, heads as region codes, muscle lengths when given (one
/// per fascicle). Each line keeps the points that hold it within `tolerance`
/// ([`simplified`]): what a screen shows, at a fraction of the points to draw.
#[allow(clippy::too_many_arguments)]
pub fn lines_scene(
    fascicles: &Fascicles,
    picked: &[usize],
    whole: &[Fascicle],
    tolerance: f64,
    axis: DVec3,
    heads: &[u8],
    muscle_lengths: Option<&[f64]>,
) -> SceneLines {
    let pennation = line_pennations_deg(fascicles, axis);
    let mut out = SceneLines {
        total: fascicles.lines.len(),
        offsets: vec![0],
        ..SceneLines::default()
    };
    for (k, (&i, line)) in picked.iter().zip(whole).enumerate() {
        let finite: Vec<DVec3> = line
            .points
            .iter()
            .copied()
            .filter(|p| p.is_finite())
            .collect();
        let index: Vec<usize> = (0..line.points.len())
            .filter(|&p| line.points[p].is_finite())
            .collect();
        for p in simplified(&finite, tolerance).into_iter().map(|k| index[k]) {
            let v = line.points[p];
            out.points.extend([v.x as f32, v.y as f32, v.z as f32]);
            out.potential
                .push(line.potential.get(p).copied().unwrap_or(f64::NAN) as f32);
        }
        out.offsets.push((out.points.len() / 3) as u32);
        out.index.push(i as u32);
        out.length_mm.push(fascicles.lines[i].length() as f32);
        out.pennation_deg
            .push(pennation.get(i).copied().unwrap_or(f64::NAN) as f32);
        out.termination.push(fascicles.lines[i].termination.code());
        out.head.push(heads.get(k).copied().unwrap_or(0));
    }
    out.muscle_length_mm = muscle_lengths.map(|m| {
        picked
            .iter()
            .map(|&i| m.get(i).copied().unwrap_or(f64::NAN) as f32)
            .collect()
    });
    out
}

/// Each fascicle's muscle length from a fascicles.csv (the last `muscle_arc_length` of its
/// points), `None` when the file lacks the column or is over [`MAX_CSV_BYTES`].
pub fn csv_muscle_lengths(path: &Path, lines: usize) -> Option<Vec<f64>> {
    if std::fs::metadata(path).ok()?.len() > MAX_CSV_BYTES {
        return None;
    }
    let text = std::fs::read_to_string(path).ok()?;
    let mut rows = text.lines();
    let header: Vec<&str> = rows.next()?.split(',').collect();
    let column = header.iter().position(|h| *h == "muscle_arc_length")?;
    let mut out = vec![f64::NAN; lines];
    for row in rows {
        let mut fields = row.split(',');
        let line: usize = fields.next()?.parse().ok()?;
        let value: f64 = fields.nth(column - 1)?.parse().ok()?;
        if let Some(slot) = out.get_mut(line) {
            *slot = value;
        }
    }
    Some(out)
}

/// The numbers of a run's report.json worth a line on the page.
fn report_numbers(report: &ReportDigest) -> Vec<[String; 2]> {
    let mut out = Vec::new();
    let mut push = |k: &str, v: Option<String>| {
        if let Some(v) = v {
            out.push([k.to_string(), v]);
        }
    };
    let f = &report.fascicles;
    let stat = |v: Option<StatDigest>, unit: &str| {
        let v = v?;
        v.mean
            .map(|m| format!("{m:.1} {unit} (sd {:.1})", v.sd.unwrap_or(0.0)))
    };
    push("input", source_of(report).map(String::from));
    push("tets", report.mesh.tets.map(|n| n.to_string()));
    if let (Some(s), Some(r)) = (f.seeded, f.reached_insertion) {
        push("reached insertion", Some(format!("{r} of {s}")));
    }
    push("length", stat(f.length_mm, "mm"));
    push("muscle length", stat(f.muscle_length_mm, "mm"));
    push("pennation", stat(f.pennation_deg, "deg"));
    push("volume", f.volume_mm3.map(|v| format!("{v:.0} mm³")));
    push("PCSA", f.pcsa_mm2.map(|v| format!("{v:.1} mm²")));
    let warnings = report.warnings.len();
    push("warnings", (warnings > 0).then(|| warnings.to_string()));
    out
}

/// The report's input source, when it names one.
fn source_of(report: &ReportDigest) -> Option<&str> {
    Some(report.input.source.as_str()).filter(|s| !s.is_empty())
}

/// The name of `source` to show: its file name, or the phantom's name.
fn title_of(source: &str) -> String {
    Path::new(source)
        .file_name()
        .map_or(source.to_string(), |n| n.to_string_lossy().into_owned())
}

/// The scene of a run folder (from `fascicle run`): its surface.stl with the attachments of
/// its mesh.msh (else `auto`'s), at most `max_lines` of its fascicles.vtp, and the numbers of
/// its report.json. Returns the scene and the surface it paints. Errors: a folder without
/// surface.stl, unreadable files.
pub fn open_run(dir: &Path, max_lines: usize) -> Result<(Scene, TriMesh)> {
    let surface = read_surface(&dir.join("surface.stl"))?;
    let mut notes = Vec::new();
    let report = RunFolder::open(dir).and_then(|f| f.report()).ok();
    let mesh_path = dir.join("mesh.msh");
    let (labels, axis, tendon, sheets) = if mesh_path.is_file() {
        let (tets, _) = crate::volume::msh::read_msh_file(&mesh_path)?;
        let (mut boundary, boundary_labels) = tets.boundary_surface();
        // Faces away from the outer surface are internal sheets: drawn apart, and never the
        // nearest face of an outer one.
        let inner = inner_faces(&surface, &boundary);
        let sheets = sheet_scene(&boundary, &boundary_labels, &inner);
        for (f, face) in boundary.triangles.iter_mut().enumerate() {
            if inner[f] {
                *face = [face[0]; 3];
            }
        }
        let nearest = nearest_boundary_faces(&surface, &boundary);
        let of = |f: &Option<u32>| f.map(|f| f as usize);
        let labels = nearest
            .iter()
            .map(|f| of(f).map_or(Label::Free, |f| boundary_labels[f]))
            .collect();
        let tendon = tets.tendon_faces().map(|t| {
            nearest
                .iter()
                .map(|f| u8::from(of(f).is_some_and(|f| t[f])))
                .collect()
        });
        (labels, line_of_action(&tets).ok(), tendon, sheets)
    } else {
        notes.push("the run folder has no mesh.msh: the attachments shown are auto's".into());
        (auto_labels(&surface, &mut notes), None, None, None)
    };
    // The run's own specs on its surface give its attachments exactly, where they need no
    // file or group that surface.stl does not keep (the face counts must agree).
    let labels = match report.as_ref().and_then(|r| reattach(&surface, r)) {
        Some(exact) => exact,
        None => {
            if mesh_path.is_file() {
                notes.push(
                    "the attachments shown are mesh.msh's, carried to the surface by nearest \
                     face (a face may differ at their rims)"
                        .into(),
                );
            }
            labels
        }
    };
    let codes = region_codes(&surface, &labels);
    let vtp = dir.join("fascicles.vtp");
    let lines = if vtp.is_file() {
        // Only the lines' ends for picking and measuring; the picked lines whole.
        let dataset = read_dataset_file(&vtp)?;
        let lines = DatasetLines::new(&dataset).map_err(|e| e.with_path(&vtp))?;
        let ends = lines.ends();
        let axis = axis
            .or_else(|| estimated_line_of_action(&ends))
            .unwrap_or(DVec3::Z);
        // fascicles.vtp's own muscle lengths (written since it has them), else the CSV's.
        let muscle = dataset
            .cell_array("muscle_length")
            .map(|a| a.values.to_f64())
            .filter(|m| m.len() == ends.lines.len())
            .or_else(|| csv_muscle_lengths(&dir.join("fascicles.csv"), ends.lines.len()));
        if muscle.is_none() {
            notes.push(
                "muscle lengths need fascicles.vtp's muscle_length or fascicles.csv (under \
                 256 MB)"
                    .into(),
            );
        }
        drawn_scene(&surface, &labels, &ends, max_lines, axis, muscle, |i| {
            Ok(lines.whole(i))
        })?
    } else {
        notes.push("the run folder has no fascicles.vtp".into());
        SceneLines::default()
    };
    let title = report
        .as_ref()
        .and_then(source_of)
        .map_or_else(|| dir.display().to_string(), title_of);
    let mut numbers = report.as_ref().map(report_numbers).unwrap_or_default();
    numbers.push([
        "shown".into(),
        format!(
            "{} of {} fascicles",
            lines.offsets.len().saturating_sub(1),
            lines.total
        ),
    ]);
    let scene = Scene {
        title,
        surface: surface_scene(&surface, codes, tendon),
        lines,
        tracts: compare_tracts(&dir.join("compare_points.csv"), max_lines),
        sheets,
        numbers,
        notes,
    };
    Ok((scene, surface))
}

/// The labels the run's specs (report.json `attach.specs`) give `surface` again, when every
/// spec is one that needs only the surface (auto, top, bottom, plane, tip) and the face counts
/// equal the report's; `None` otherwise.
fn reattach(surface: &TriMesh, report: &ReportDigest) -> Option<Vec<Label>> {
    use crate::surface::attach::AttachmentSpec as S;
    let attach = &report.attach;
    let mut sides: [Vec<S>; 2] = [Vec::new(), Vec::new()];
    for spec in &attach.specs {
        let parsed: S = spec.spec.parse().ok()?;
        let local = matches!(
            parsed,
            S::Auto | S::Top { .. } | S::Bottom { .. } | S::Plane { .. } | S::Tip(_)
        );
        let side = match spec.side.as_str() {
            "origin" => 0,
            "insertion" => 1,
            _ => return None,
        };
        if !local {
            return None;
        }
        sides[side].push(parsed);
    }
    let (labelled, _) =
        label_surface_with(surface, &sides[0], &sides[1], &AttachOptions::default()).ok()?;
    let count = |l: Label| labelled.labels.iter().filter(|&&x| x == l).count() as u64;
    let agree = attach.origin_faces == Some(count(Label::Origin))
        && attach.insertion_faces == Some(count(Label::Insertion));
    agree.then_some(labelled.labels)
}

/// The spread subset of `fascicles` (at most `max_lines`; `whole(i)` gives line `i` with all
/// its points) as a [`SceneLines`].
fn drawn_scene(
    surface: &TriMesh,
    labels: &[Label],
    fascicles: &Fascicles,
    max_lines: usize,
    axis: DVec3,
    muscle: Option<Vec<f64>>,
    whole: impl Fn(usize) -> Result<Option<Fascicle>>,
) -> Result<SceneLines> {
    let options = RenderOptions {
        max_lines: (max_lines > 0).then_some(max_lines),
        ..RenderOptions::default()
    };
    let picked = drawn_lines(fascicles, &options);
    let regions = Regions::of_surface(surface, labels);
    let heads: Vec<u8> = regions
        .heads(surface, fascicles, &picked)
        .into_iter()
        .map(|r| match region_code(&regions, r) {
            INSERTION => FREE,
            head => head,
        })
        .collect();
    let mut lines = Vec::with_capacity(picked.len());
    for &i in &picked {
        lines.push(whole(i)?.unwrap_or_else(|| fascicles.lines[i].clone()));
    }
    Ok(lines_scene(
        fascicles,
        &picked,
        &lines,
        DRAWN_TOLERANCE * surface.bounding_box().diagonal(),
        axis,
        &heads,
        muscle.as_deref(),
    ))
}

/// `auto`'s labels of a prepared surface, all free (with a note) where it finds no ends.
fn auto_labels(surface: &TriMesh, notes: &mut Vec<String>) -> Vec<Label> {
    match label_surface_with(surface, &[], &[], &AttachOptions::default()) {
        Ok((labelled, _)) => labelled.labels,
        Err(e) => {
            notes.push(format!("auto found no attachments ({e}): paint them"));
            vec![Label::Free; surface.len()]
        }
    }
}

/// The scene of a surface file with no run yet: the surface as `run` prepares it (repaired
/// with the default options), painted with `auto`'s attachments, no fascicles. Returns the
/// scene and the prepared surface it paints.
pub fn open_surface(path: &Path) -> Result<(Scene, TriMesh)> {
    let raw = read_surface(path)?;
    let (surface, report) = prepare_surface(
        &raw,
        Some(&RepairOptions::default()),
        &[],
        &crate::progress::Silent,
    )
    .map_err(|e| e.with_path(path))?;
    let mut notes: Vec<String> = report
        .repair
        .as_ref()
        .map(|r| r.warnings.iter().map(|w| format!("repair: {w}")).collect())
        .unwrap_or_default();
    let labels = auto_labels(&surface, &mut notes);
    let codes = region_codes(&surface, &labels);
    let numbers = vec![
        ["input".to_string(), path.display().to_string()],
        [
            "faces".to_string(),
            format!("{} (as repaired)", surface.len()),
        ],
        ["faces in the file".to_string(), raw.len().to_string()],
    ];
    let scene = Scene {
        title: title_of(&path.display().to_string()),
        surface: surface_scene(&surface, codes, None),
        lines: SceneLines::default(),
        tracts: None,
        sheets: None,
        numbers,
        notes,
    };
    Ok((scene, surface))
}
