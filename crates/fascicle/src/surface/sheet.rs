//! Internal attachments (`inside:PATH`): an aponeurosis inside the muscle, given as its own
//! closed surface, on which fascicles end from both sides.
//!
//! The muscle's volume is the muscle minus each sheet's inside. The sheet is read and
//! repaired (welded, oriented outward; holes are not filled), checked against the muscle
//! (most of it must lie inside), then turned inside out and appended to the muscle's surface:
//! the generalized winding number of the union is 1 in the muscle outside the sheets and 0
//! inside a sheet, outside the muscle, and where a sheet pierces the muscle's surface (−1
//! there, outside too), so the mesher's inside test, cut points and boundary follow the sheet
//! without a surface boolean, and where a sheet reaches out of the muscle it is clipped to it.
//! The sheet's faces carry the side's label and a face group `inside:NAME`, by which the
//! mesher grades its cells to the sheet's thickness ([`is_sheet_group`]).
//!
//! Cost: O((m + s) log(m + s)) for a muscle of `m` and sheets of `s` triangles.

use std::path::Path;

use glam::DVec3;
use rayon::prelude::*;
use serde::Serialize;

use crate::error::{Error, Result};
use crate::geom::{triangle, FastWindingNumber, Label, SurfaceIndex, TriMesh};
use crate::progress::Silent;
use crate::surface::repair::{repair, ComponentPolicy, RepairOptions};
use crate::surface::topology::EdgeMap;

/// The prefix of a sheet's face group in the combined surface.
pub const SHEET_GROUP_PREFIX: &str = "inside:";

/// True for the name of a sheet's face group.
pub fn is_sheet_group(name: &str) -> bool {
    name.starts_with(SHEET_GROUP_PREFIX)
}

/// A sheet inside the muscle has at least this share of its vertices inside it.
const MIN_INSIDE_SHARE: f64 = 0.5;

/// What one sheet gave.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SheetReport {
    /// `origin` or `insertion`.
    pub side: String,
    pub path: String,
    /// The sheet's triangles and area (mm²) as read and repaired.
    pub faces: usize,
    pub area: f64,
    /// Its enclosed volume (mm³) and its mean thickness (twice the volume over the area).
    pub volume: f64,
    pub thickness: f64,
    /// The share of its vertices inside the muscle.
    pub inside_share: f64,
    /// True when part of it lies outside the muscle (it pierces or touches the surface; the
    /// mesh is clipped to the muscle there).
    pub reaches_surface: bool,
}

/// A sheet read and checked, ready to append.
pub struct Sheet {
    /// The sheet, oriented outward.
    pub mesh: TriMesh,
    pub label: Label,
    pub report: SheetReport,
}

/// Reads the sheet at `path` for `label`'s side and checks it against `muscle`: a closed
/// surface, most of it inside the muscle. Errors: an unreadable file, an empty or open
/// sheet (a surface with a border: give the aponeurosis as the closed surface of its
/// thickness), a sheet with no volume, a sheet mostly outside the muscle.
pub fn read_sheet(path: &Path, label: Label, muscle: &FastWindingNumber) -> Result<Sheet> {
    let named = |m: String| Error::input(format!("inside:{}: {m}", path.display()));
    let raw = crate::surface::io::read_surface(path)?;
    if raw.is_empty() {
        return Err(named("the file has no triangles".into()));
    }
    let options = RepairOptions {
        fill_holes: false,
        require_closed: false,
        components: ComponentPolicy::All,
        ..RepairOptions::default()
    };
    let (mesh, _) = repair(&raw, &options, &Silent).map_err(|e| named(e.to_string()))?;
    let counts = EdgeMap::new(&mesh.triangles).counts();
    if counts.boundary > 0 || counts.non_manifold > 0 {
        return Err(named(format!(
            "the sheet is not a closed surface ({} border edges, {} non-manifold): give the \
             aponeurosis as the closed surface around its thickness (1-2 mm), as segmentation \
             tools export a label",
            counts.boundary, counts.non_manifold
        )));
    }
    let volume = mesh.signed_volume();
    let area = mesh.area();
    if !(volume > 0.0 && area > 0.0) {
        return Err(named(format!(
            "the sheet encloses no volume ({volume:.3} mm³)"
        )));
    }
    let inside = mesh
        .vertices
        .par_iter()
        .filter(|&&p| muscle.is_inside(p))
        .count();
    let inside_share = inside as f64 / mesh.vertices.len() as f64;
    if inside_share < MIN_INSIDE_SHARE {
        let c = mesh.vertices.iter().sum::<DVec3>() / mesh.vertices.len() as f64;
        return Err(named(format!(
            "the sheet lies outside the muscle: {:.0}% of its vertices are inside it (at least \
             {:.0}% must be); its centre is at ({:.1}, {:.1}, {:.1}); check that both surfaces \
             share one frame and unit",
            100.0 * inside_share,
            100.0 * MIN_INSIDE_SHARE,
            c.x,
            c.y,
            c.z
        )));
    }
    let report = SheetReport {
        side: match label {
            Label::Origin => "origin",
            _ => "insertion",
        }
        .to_string(),
        path: path.display().to_string(),
        faces: mesh.len(),
        area,
        volume,
        thickness: 2.0 * volume / area,
        inside_share,
        reaches_surface: inside < mesh.vertices.len(),
    };
    Ok(Sheet {
        mesh,
        label,
        report,
    })
}

/// The faces of `muscle` with a corner or the centroid inside `sheet`.
pub fn faces_inside(muscle: &TriMesh, sheet: &TriMesh) -> Vec<bool> {
    let index = SurfaceIndex::new(sheet);
    let fwn = FastWindingNumber::new(&index, 2.0);
    (0..muscle.len())
        .into_par_iter()
        .map(|t| {
            let [a, b, c] = muscle.corners(t);
            [a, b, c, (a + b + c) / 3.0]
                .into_iter()
                .any(|p| fwn.is_inside(p))
        })
        .collect()
}

/// `mesh` with each sheet turned inside out and appended (its faces in the group
/// `inside:NAME`, NAME the file's stem), and `labels` extended with the sheets' labels.
pub fn append_sheets(mesh: &TriMesh, labels: &[Label], sheets: &[Sheet]) -> (TriMesh, Vec<Label>) {
    let mut out = mesh.clone();
    let mut labels = labels.to_vec();
    for sheet in sheets {
        let mut inner = sheet.mesh.clone();
        inner.flip();
        let stem = Path::new(&sheet.report.path)
            .file_stem()
            .map_or_else(|| "sheet".into(), |s| s.to_string_lossy().to_string());
        inner.groups = vec![format!("{SHEET_GROUP_PREFIX}{stem}")];
        inner.face_groups = vec![0; inner.len()];
        out.append(&inner);
        labels.extend(std::iter::repeat_n(sheet.label, inner.len()));
    }
    (out, labels)
}

/// The thickness across a sheet at each of its faces in the combined surface: the shape
/// diameter along the face's outward normal (into the sheet), `INFINITY` for other faces.
pub fn sheet_gaps(index: &SurfaceIndex) -> Vec<f64> {
    let mesh = index.mesh;
    let sheet: Vec<bool> = mesh.groups.iter().map(|g| is_sheet_group(g)).collect();
    if !sheet.iter().any(|&s| s) {
        return vec![f64::INFINITY; mesh.len()];
    }
    let reach = mesh.bounding_box().diagonal().max(f64::MIN_POSITIVE);
    (0..mesh.len())
        .into_par_iter()
        .map(|t| {
            if !sheet[mesh.face_groups[t] as usize] {
                return f64::INFINITY;
            }
            let [a, b, c] = mesh.corners(t);
            let n = triangle::unit_normal(a, b, c);
            let size = (b - a).length().max((c - a).length()).max(1e-300);
            index
                .first_hit((a + b + c) / 3.0, n, 1e-6 * size, reach)
                .map_or(f64::INFINITY, |(_, d)| d)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::capped_cylinder;

    fn write_stl(mesh: &TriMesh, dir: &Path, name: &str) -> std::path::PathBuf {
        let p = dir.join(name);
        crate::surface::write_surface(&p, mesh).unwrap();
        p
    }

    fn shifted(mut m: TriMesh, by: DVec3) -> TriMesh {
        for v in &mut m.vertices {
            *v += by;
        }
        m
    }

    #[test]
    fn a_sheet_inside_is_read_and_flipped_into_a_cavity() {
        let muscle = capped_cylinder(10.0, 40.0, 48, 16);
        let sheet = shifted(
            capped_cylinder(2.0, 10.0, 24, 8),
            DVec3::new(0.0, 0.0, 15.0),
        );
        let dir = tempfile::tempdir().unwrap();
        let p = write_stl(&sheet, dir.path(), "apo.stl");
        let index = SurfaceIndex::new(&muscle);
        let fwn = FastWindingNumber::new(&index, 2.0);
        let s = read_sheet(&p, Label::Insertion, &fwn).unwrap();
        assert!(!s.report.reaches_surface && s.report.inside_share == 1.0);
        assert!((s.report.volume - sheet.signed_volume()).abs() < 1e-6 * s.report.volume);
        let labels = vec![Label::Free; muscle.len()];
        let (both, l) = append_sheets(&muscle, &labels, &[s]);
        assert_eq!(l.len(), both.len());
        assert_eq!(
            l.iter().filter(|&&x| x == Label::Insertion).count(),
            sheet.len()
        );
        // The cavity: the union's volume is the muscle's less the sheet's.
        let expected = muscle.signed_volume() - sheet.signed_volume();
        assert!((both.signed_volume() - expected).abs() < 1e-9 * expected);
        let index = SurfaceIndex::new(&both);
        let w = FastWindingNumber::new(&index, 2.0);
        assert!(
            !w.is_inside(DVec3::new(0.0, 0.0, 20.0)),
            "inside the sheet is outside"
        );
        assert!(
            w.is_inside(DVec3::new(6.0, 0.0, 20.0)),
            "beside it is muscle"
        );
        // The gap across the sheet is its diameter on the sheet's faces only.
        let gaps = sheet_gaps(&index);
        assert!(gaps[..muscle.len()].iter().all(|g| g.is_infinite()));
        let side = gaps[muscle.len()..]
            .iter()
            .copied()
            .filter(|g| g.is_finite())
            .fold(f64::INFINITY, f64::min);
        assert!(side > 3.0 && side < 4.2, "{side}");
    }

    #[test]
    fn sheets_outside_open_or_empty_are_refused() {
        let muscle = capped_cylinder(10.0, 40.0, 48, 16);
        let index = SurfaceIndex::new(&muscle);
        let fwn = FastWindingNumber::new(&index, 2.0);
        let dir = tempfile::tempdir().unwrap();
        let away = shifted(
            capped_cylinder(2.0, 10.0, 24, 8),
            DVec3::new(50.0, 0.0, 0.0),
        );
        let p = write_stl(&away, dir.path(), "away.stl");
        let e = read_sheet(&p, Label::Insertion, &fwn)
            .err()
            .unwrap()
            .to_string();
        assert!(
            e.contains("lies outside the muscle") && e.contains("away.stl"),
            "{e}"
        );
        let mut open = capped_cylinder(2.0, 10.0, 24, 8);
        open.triangles.truncate(open.len() - 24);
        open.face_groups.truncate(open.triangles.len());
        let p = write_stl(&open, dir.path(), "open.stl");
        let e = read_sheet(&p, Label::Insertion, &fwn)
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("not a closed surface"), "{e}");
        let p = dir.path().join("empty.stl");
        std::fs::write(&p, b"").unwrap();
        assert!(read_sheet(&p, Label::Insertion, &fwn).is_err());
    }

    #[test]
    fn a_sheet_through_the_other_attachment_is_refused_and_one_inside_is_labelled() {
        use crate::surface::attach::{label_surface_with, AttachOptions, AttachmentSpec};
        let muscle = capped_cylinder(10.0, 40.0, 48, 16);
        let top = muscle.vertices.iter().map(|v| v.z).fold(f64::MIN, f64::max);
        let dir = tempfile::tempdir().unwrap();
        let through = shifted(
            capped_cylinder(2.0, 10.0, 24, 8),
            DVec3::new(0.0, 0.0, top - 5.0),
        );
        let p = write_stl(&through, dir.path(), "through.stl");
        let origin = ["top".parse::<AttachmentSpec>().unwrap()];
        let insertion = [AttachmentSpec::Inside(p)];
        let e = label_surface_with(&muscle, &origin, &insertion, &AttachOptions::default())
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("crosses the origin"), "{e}");
        let inner = shifted(
            capped_cylinder(2.0, 10.0, 24, 8),
            DVec3::new(0.0, 0.0, top / 2.0),
        );
        let p = write_stl(&inner, dir.path(), "inner.stl");
        let insertion = [AttachmentSpec::Inside(p)];
        let (l, r) =
            label_surface_with(&muscle, &origin, &insertion, &AttachOptions::default()).unwrap();
        assert_eq!(l.mesh.len(), muscle.len() + inner.len());
        assert_eq!(r.insertion_faces, inner.len());
        assert_eq!(l.count(Label::Insertion), inner.len());
        assert_eq!(r.sheets.len(), 1);
        assert!(l.mesh.groups.iter().any(|g| g == "inside:inner"));
    }
}
