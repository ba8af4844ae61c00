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
use crate::geom::triangle_intersection::triangles_intersect;
use crate::geom::{triangle, Aabb, FastWindingNumber, Label, SurfaceIndex, TriMesh};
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
    /// For an open sheet (a surface with a border), the thickness it was given (mm).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub thickened_mm: Option<f64>,
}

/// The thickness an open sheet is given (mm): an aponeurosis is 1-2 mm thick.
pub const OPEN_SHEET_THICKNESS: f64 = 1.5;

/// An open surface (manifold, consistently oriented, with a border) made into the closed
/// surface of a slab `thickness` thick: each vertex moved half the thickness along its
/// area-weighted normal to either side, the two copies joined by a wall along every border
/// edge; oriented outward. O(n log n).
pub fn thicken(open: &TriMesh, thickness: f64) -> TriMesh {
    let n = open.vertices.len();
    let mut normals = vec![DVec3::ZERO; n];
    for tri in &open.triangles {
        let [a, b, c] = tri.map(|v| open.vertices[v as usize]);
        let w = (b - a).cross(c - a);
        for &v in tri {
            normals[v as usize] += w;
        }
    }
    let half = 0.5 * thickness;
    let mut vertices: Vec<DVec3> = Vec::with_capacity(2 * n);
    vertices.extend((0..n).map(|v| open.vertices[v] + half * normals[v].normalize_or_zero()));
    vertices.extend((0..n).map(|v| open.vertices[v] - half * normals[v].normalize_or_zero()));
    let below = |v: u32| v + n as u32;
    let mut triangles = open.triangles.clone();
    triangles.extend(
        open.triangles
            .iter()
            .map(|&[a, b, c]| [below(a), below(c), below(b)]),
    );
    // A border edge a -> b (as its triangle runs it) gets the wall b, a, a' and b, a', b'.
    let edges = EdgeMap::new(&open.triangles);
    for e in 0..edges.len() {
        let [h] = edges.edge(e) else { continue };
        let tri = open.triangles[h.triangle as usize];
        let (a, b) = (tri[h.corner as usize], tri[(h.corner as usize + 1) % 3]);
        triangles.push([b, a, below(a)]);
        triangles.push([b, below(a), below(b)]);
    }
    let mut out = TriMesh::new(vertices, triangles);
    if out.signed_volume() < 0.0 {
        out.flip();
    }
    out
}

/// A sheet read and checked, ready to append.
pub struct Sheet {
    /// The sheet, oriented outward.
    pub mesh: TriMesh,
    pub label: Label,
    pub report: SheetReport,
}

/// Reads the sheet at `path` for `label`'s side and checks it against `muscle`: a closed
/// surface, most of it inside the muscle; an open one (a surface with a border, as some
/// segmentation tools export an aponeurosis) is thickened to [`OPEN_SHEET_THICKNESS`]
/// ([`thicken`]; `report.thickened_mm` says so). Errors: an unreadable file, an empty or
/// non-manifold sheet, a sheet with no volume, a sheet mostly outside the muscle.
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
    let (mut mesh, _) = repair(&raw, &options, &Silent).map_err(|e| named(e.to_string()))?;
    let counts = EdgeMap::new(&mesh.triangles).counts();
    if counts.non_manifold > 0 {
        return Err(named(format!(
            "the sheet is not a manifold surface ({} edges of three or more triangles): give \
             the aponeurosis as the closed surface around its thickness (1-2 mm), as \
             segmentation tools export a label",
            counts.non_manifold
        )));
    }
    let mut thickened_mm = None;
    if counts.boundary > 0 {
        mesh = thicken(&mesh, OPEN_SHEET_THICKNESS);
        thickened_mm = Some(OPEN_SHEET_THICKNESS);
        let closed = EdgeMap::new(&mesh.triangles).counts();
        if closed.boundary > 0 || closed.non_manifold > 0 {
            return Err(named(format!(
                "the sheet is open ({} border edges) and could not be thickened into a closed \
                 surface: give the aponeurosis as the closed surface around its thickness",
                counts.boundary
            )));
        }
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
        thickened_mm,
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

/// The volume the combined surface of [`append_sheets`] encloses (mm³): the muscle's volume
/// less each sheet's part inside it, which is what the mesher fills (a plain signed volume
/// would also subtract the parts of the sheets outside the muscle). Each sheet's part inside
/// is the volume of the intersection by the divergence theorem over its two pieces of
/// boundary, the sheet's faces inside the muscle and the muscle's faces inside the sheet,
/// each face split where the two cross ([`inside_pieces`]), about a point on the muscle's
/// faces inside the sheet, so that a flat crossing adds no error. Overlapping sheets are
/// counted twice. O((m + s) log(m + s)).
pub fn enclosed_volume(mesh: &TriMesh) -> f64 {
    let in_sheet = |t: usize| is_sheet_group(&mesh.groups[mesh.face_groups[t] as usize]);
    let faces = |keep: &dyn Fn(usize) -> bool| -> TriMesh {
        let triangles = (0..mesh.len())
            .filter(|&t| keep(t))
            .map(|t| mesh.triangles[t])
            .collect();
        TriMesh::new(mesh.vertices.clone(), triangles)
    };
    let muscle = faces(&|t| !in_sheet(t));
    if muscle.len() == mesh.len() {
        return mesh.signed_volume();
    }
    let muscle_index = SurfaceIndex::new(&muscle);
    let muscle_fwn = FastWindingNumber::new(&muscle_index, 2.0);
    let mut volume = muscle.signed_volume();
    for g in 0..mesh.groups.len() as u32 {
        if !is_sheet_group(&mesh.groups[g as usize]) {
            continue;
        }
        // Appended inside out: flipped back, it is the sheet's own outward surface.
        let mut sheet = faces(&|t| mesh.face_groups[t] == g);
        sheet.flip();
        let sheet_index = SurfaceIndex::new(&sheet);
        let sheet_fwn = FastWindingNumber::new(&sheet_index, 2.0);
        let of_muscle = inside_pieces(&muscle, &sheet_index, &sheet_fwn);
        let of_sheet = inside_pieces(&sheet, &muscle_index, &muscle_fwn);
        let area: f64 = of_muscle.iter().map(|(_, n)| n.length()).sum();
        let about = if area > 0.0 {
            of_muscle
                .iter()
                .map(|(c, n)| *c * n.length())
                .sum::<DVec3>()
                / area
        } else {
            DVec3::ZERO
        };
        let flux: f64 = of_muscle
            .iter()
            .chain(&of_sheet)
            .map(|(c, n)| (*c - about).dot(*n))
            .sum();
        volume -= flux / 3.0;
    }
    volume
}

/// How many times [`inside_pieces`] halves a face that crosses the other surface.
const CROSSING_DEPTH: u32 = 4;

/// The pieces of `mesh`'s faces inside the closed surface of `other` (its index and winding
/// number), each as its centroid and its area vector: a face that meets none of `other`'s
/// triangles is wholly in or out by its centroid; one that meets some is split into its
/// four quarters, and so on down [`CROSSING_DEPTH`] levels, so only a strip of 1/16 of a
/// face's size along the crossing is judged by the centroids of its pieces.
fn inside_pieces(
    mesh: &TriMesh,
    other: &SurfaceIndex,
    other_fwn: &FastWindingNumber,
) -> Vec<(DVec3, DVec3)> {
    fn crosses(t: [DVec3; 3], other: &SurfaceIndex) -> bool {
        let mut met = false;
        other.bvh.for_each_overlapping(&Aabb::from_points(&t), |u| {
            met = met || triangles_intersect(&t, &other.mesh.corners(u as usize));
        });
        met
    }
    fn pieces(
        t: [DVec3; 3],
        other: &SurfaceIndex,
        other_fwn: &FastWindingNumber,
        depth: u32,
        out: &mut Vec<(DVec3, DVec3)>,
    ) {
        let [a, b, c] = t;
        if depth > 0 && crosses(t, other) {
            let (ab, bc, ca) = ((a + b) / 2.0, (b + c) / 2.0, (c + a) / 2.0);
            for quarter in [[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]] {
                pieces(quarter, other, other_fwn, depth - 1, out);
            }
        } else if other_fwn.is_inside((a + b + c) / 3.0) {
            out.push(((a + b + c) / 3.0, 0.5 * (b - a).cross(c - a)));
        }
    }
    let other_box = faces_box(other.mesh);
    (0..mesh.len())
        .into_par_iter()
        .flat_map_iter(|t| {
            let corners = mesh.corners(t);
            let mut out = Vec::new();
            if Aabb::from_points(&corners).overlaps(&other_box) {
                pieces(corners, other, other_fwn, CROSSING_DEPTH, &mut out);
            }
            out
        })
        .collect()
}

/// The box of the corners of `mesh`'s faces (not of vertices no face uses).
fn faces_box(mesh: &TriMesh) -> Aabb {
    (0..mesh.len()).fold(Aabb::empty(), |b, t| {
        mesh.corners(t).iter().fold(b, |b, &p| b.include_point(p))
    })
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

    /// A flat `w` x `h` rectangle in the plane z = 20 centred on the axis, `n` x `n` cells.
    fn flat_square(w: f64, h: f64, n: usize) -> TriMesh {
        let p = |i: usize, j: usize| {
            DVec3::new(
                -w / 2.0 + w * i as f64 / n as f64,
                -h / 2.0 + h * j as f64 / n as f64,
                20.0,
            )
        };
        let mut vertices = Vec::new();
        for j in 0..=n {
            for i in 0..=n {
                vertices.push(p(i, j));
            }
        }
        let id = |i: usize, j: usize| (j * (n + 1) + i) as u32;
        let mut triangles = Vec::new();
        for j in 0..n {
            for i in 0..n {
                triangles.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                triangles.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
        TriMesh::new(vertices, triangles)
    }

    #[test]
    fn an_open_square_thickens_into_a_closed_slab_of_its_area_times_the_thickness() {
        let square = flat_square(10.0, 6.0, 5);
        let slab = thicken(&square, 2.0);
        let counts = EdgeMap::new(&slab.triangles).counts();
        assert_eq!((counts.boundary, counts.non_manifold), (0, 0));
        assert!(
            (slab.signed_volume() - 120.0).abs() < 1e-9,
            "{}",
            slab.signed_volume()
        );
        // Top, bottom and a wall of two triangles per border edge.
        assert_eq!(slab.len(), 2 * square.len() + 2 * 4 * 5);
        let mut flipped = square.clone();
        flipped.flip();
        assert!((thicken(&flipped, 2.0).signed_volume() - 120.0).abs() < 1e-9);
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
    fn the_enclosed_volume_leaves_out_only_the_sheets_part_inside_the_muscle() {
        // A muscle 40 long of radius 10; a sheet of radius 3 from z = 30 to 50, so half of it
        // pokes out through the top cap (at a ring of its side, z = 40).
        let muscle = capped_cylinder(10.0, 40.0, 48, 16);
        let sheet = shifted(
            capped_cylinder(3.0, 20.0, 24, 8),
            DVec3::new(0.0, 0.0, 30.0),
        );
        let section = sheet.signed_volume() / 20.0;
        let report = |mesh: &TriMesh| SheetReport {
            side: "insertion".into(),
            path: "poke.stl".into(),
            faces: mesh.len(),
            area: mesh.area(),
            volume: mesh.signed_volume(),
            thickness: 1.0,
            inside_share: 0.5,
            reaches_surface: true,
            thickened_mm: None,
        };
        let combined = |sheet: &TriMesh| {
            let s = Sheet {
                mesh: sheet.clone(),
                label: Label::Insertion,
                report: report(sheet),
            };
            append_sheets(&muscle, &vec![Label::Free; muscle.len()], &[s]).0
        };
        let want = muscle.signed_volume() - 10.0 * section;
        let got = enclosed_volume(&combined(&sheet));
        assert!((got - want).abs() < 1e-9 * want, "{got} vs {want}");
        // The plain signed volume subtracts the part outside too.
        let plain = combined(&sheet).signed_volume();
        assert!((plain - (muscle.signed_volume() - 20.0 * section)).abs() < 1e-6 * want);
        // Wholly inside: the plain difference; no sheet: the signed volume.
        let inner = shifted(
            capped_cylinder(3.0, 20.0, 24, 8),
            DVec3::new(0.0, 0.0, 10.0),
        );
        let got = enclosed_volume(&combined(&inner));
        assert!((got - (muscle.signed_volume() - 20.0 * section)).abs() < 1e-9 * want);
        assert_eq!(enclosed_volume(&muscle), muscle.signed_volume());
        // A crossing in the middle of the sheet's faces (rings 2.5 long, the cap at 1.25 into
        // one) is split down to a strip of 1/16 of it.
        let off = shifted(
            capped_cylinder(3.0, 20.0, 24, 8),
            DVec3::new(0.0, 0.0, 28.75),
        );
        let want = muscle.signed_volume() - 11.25 * section;
        let got = enclosed_volume(&combined(&off));
        assert!((got - want).abs() < 0.02 * section, "{got} vs {want}");
    }

    #[test]
    fn sheets_outside_or_empty_are_refused_and_open_ones_thickened() {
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
        // An open sheet (a flat 8 x 12 mm square inside the muscle, and a tube open at one end)
        // is thickened into a closed slab, with the thickness in its report.
        let square = flat_square(8.0, 12.0, 8);
        let p = write_stl(&square, dir.path(), "open.stl");
        let s = read_sheet(&p, Label::Insertion, &fwn).unwrap();
        assert_eq!(s.report.thickened_mm, Some(OPEN_SHEET_THICKNESS));
        assert_eq!(EdgeMap::new(&s.mesh.triangles).counts().boundary, 0);
        let slab = 8.0 * 12.0 * OPEN_SHEET_THICKNESS;
        assert!(
            (s.report.volume - slab).abs() < 1e-6 * slab,
            "{}",
            s.report.volume
        );
        assert!((s.report.thickness - 2.0 * slab / s.report.area).abs() < 1e-12);
        let mut tube = shifted(
            capped_cylinder(2.0, 10.0, 24, 8),
            DVec3::new(0.0, 0.0, 15.0),
        );
        tube.triangles.truncate(tube.len() - 24);
        tube.face_groups.truncate(tube.triangles.len());
        let p = write_stl(&tube, dir.path(), "tube.stl");
        let s = read_sheet(&p, Label::Insertion, &fwn).unwrap();
        assert_eq!(s.report.thickened_mm, Some(OPEN_SHEET_THICKNESS));
        assert!(s.report.volume > 0.0);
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
