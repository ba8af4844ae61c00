//! Attachment regions: which input triangles are the origin and which the insertion.
//!
//! A spec is one of `auto`, `top`, `bottom` (optionally `top:x`, `bottom:y`, …), `plane:z>=240`,
//! `plane:x<=10`, `group:NAME`, `file:PATH` (the faces within a tolerance of another surface,
//! such as a tendon or bone model), `cut:N` (the cap made by the N-th `--cut`, the face group
//! `cut:N`). Several specs for one side are united (the two heads of the biceps are two
//! origins). [`label_surface`] turns the specs into a [`LabelledSurface`] and an
//! [`AttachReport`]; it is an error when a spec selects nothing, when the two sides overlap, or
//! when a connected component of the surface lacks an origin or an insertion (its potential
//! would be undetermined).
//!
//! `auto` takes the groups named origin/insertion when the file has them, else the two ends
//! along the principal axis ([`super::auto_attach`]); when only one side is `auto`, each
//! component's ends are assigned so that the auto side stays clear of the other side's faces.
//!
//! `top`/`bottom` follow the paper's rule (the faces at max z / min z): the flat region at the
//! extreme along the axis, i.e. faces whose normal is within [`FLAT_DEGREES`] of the axis and
//! whose centroid lies within a small tolerance of the extreme plane, grown across flat
//! edge-neighbours. Everything is O(n log n).

use std::fmt;
use std::path::PathBuf;
use std::str::FromStr;

use glam::DVec3;
use serde::Serialize;

use super::adjacency::edge_adjacency;
use super::auto_attach::{
    auto_attachments, face_components, AutoMethod, AutoOptions, AutoSelection,
};
use super::tract_attach::{
    tract_regions, FaceGraph, TractAttachOptions, TractAttachReport, TractRegions,
};
use super::{Label, LabelledSurface, TriMesh};
use crate::error::{Error, Result};
use crate::geom::{triangle, SurfaceIndex};
use crate::options::OptionName;

/// Faces whose normal is within this many degrees of the axis count as flat caps.
pub const FLAT_DEGREES: f64 = 5.0;

/// One attachment spec, as given on the command line or in a config file.
#[derive(Debug, Clone, PartialEq)]
pub enum AttachmentSpec {
    /// Recorded groups named origin/insertion (any case; also electrode/ground) when present,
    /// else the two ends along the principal axis of each component
    /// ([`super::auto_attach::auto_attachments`]).
    Auto,
    /// The flat cap at the maximum along `axis` (0 = x, 1 = y, 2 = z).
    Top { axis: usize },
    /// The flat cap at the minimum along `axis`.
    Bottom { axis: usize },
    /// Faces whose centroid satisfies `coordinate >= value` (`at_least`) or `<= value`.
    Plane {
        axis: usize,
        at_least: bool,
        value: f64,
    },
    /// The faces of a named face group (case-insensitive).
    Group(String),
    /// The faces whose corners and centroid lie within [`AttachOptions::file_tolerance`] of
    /// the surface in a file (a tendon or bone model, any format `read_surface` reads).
    File(PathBuf),
    /// The cap made by the N-th cut (1-based): the face group `cut:N`.
    Cut(usize),
    /// The N-th end `auto` finds (1-based, as `inspect` lists them): a cap or a tendon tip.
    Tip(usize),
    /// Where the DTI tracts of a file end ([`super::tract_attach`]): their proximal ends for
    /// the origin, their distal ends for the insertion.
    Tracts(PathBuf),
    /// A closed surface inside the muscle (an aponeurosis, [`super::sheet`]): the volume
    /// excludes its inside and its whole surface is the attachment.
    Inside(PathBuf),
}

fn axis_of(s: &str) -> Option<usize> {
    match s.trim().to_ascii_lowercase().as_str() {
        "x" => Some(0),
        "y" => Some(1),
        "z" => Some(2),
        _ => None,
    }
}

fn axis_name(axis: usize) -> char {
    ['x', 'y', 'z'].get(axis).copied().unwrap_or('?')
}

const SPEC_HELP: &str = "expected auto, top, bottom, top:AXIS, bottom:AXIS, plane:z>=VALUE, \
                         plane:x<=VALUE, group:NAME, file:PATH, cut:N, tip:N or tracts:PATH";

impl FromStr for AttachmentSpec {
    type Err = Error;

    /// Parses a spec; the error names the spec and lists the accepted forms.
    fn from_str(text: &str) -> Result<Self> {
        let s = text.trim();
        let bad = |why: &str| Error::input(format!("attachment spec '{text}': {why}; {SPEC_HELP}"));
        let (head, rest) = match s.split_once(':') {
            Some((h, r)) => (h.trim().to_ascii_lowercase(), Some(r)),
            None => (s.to_ascii_lowercase(), None),
        };
        match (head.as_str(), rest) {
            ("auto", None) => Ok(AttachmentSpec::Auto),
            ("top", None) => Ok(AttachmentSpec::Top { axis: 2 }),
            ("bottom", None) => Ok(AttachmentSpec::Bottom { axis: 2 }),
            ("top", Some(a)) => axis_of(a)
                .map(|axis| AttachmentSpec::Top { axis })
                .ok_or_else(|| bad("unknown axis")),
            ("bottom", Some(a)) => axis_of(a)
                .map(|axis| AttachmentSpec::Bottom { axis })
                .ok_or_else(|| bad("unknown axis")),
            ("plane", Some(cond)) => parse_plane(cond).ok_or_else(|| bad("bad plane condition")),
            ("group", Some(name)) if !name.trim().is_empty() => {
                Ok(AttachmentSpec::Group(name.trim().to_string()))
            }
            ("file", Some(path)) if !path.trim().is_empty() => {
                Ok(AttachmentSpec::File(PathBuf::from(path.trim())))
            }
            ("tracts", Some(path)) if !path.trim().is_empty() => {
                Ok(AttachmentSpec::Tracts(PathBuf::from(path.trim())))
            }
            ("inside", Some(path)) if !path.trim().is_empty() => {
                Ok(AttachmentSpec::Inside(PathBuf::from(path.trim())))
            }
            ("cut", Some(n)) => n
                .trim()
                .parse()
                .map(AttachmentSpec::Cut)
                .map_err(|_| bad("cut needs a whole number")),
            ("tip", Some(n)) => match n.trim().parse() {
                Ok(n) if n >= 1 => Ok(AttachmentSpec::Tip(n)),
                _ => Err(bad(
                    "tip needs a whole number from 1 (as inspect lists the tips)",
                )),
            },
            _ => Err(bad("not understood")),
        }
    }
}

fn parse_plane(cond: &str) -> Option<AttachmentSpec> {
    let (at_least, (a, v)) = if let Some(parts) = cond.split_once(">=") {
        (true, parts)
    } else {
        (false, cond.split_once("<=")?)
    };
    let value: f64 = v.trim().parse().ok()?;
    value.is_finite().then_some(AttachmentSpec::Plane {
        axis: axis_of(a)?,
        at_least,
        value,
    })
}

impl fmt::Display for AttachmentSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            AttachmentSpec::Auto => write!(f, "auto"),
            AttachmentSpec::Top { axis } => write!(f, "top:{}", axis_name(*axis)),
            AttachmentSpec::Bottom { axis } => write!(f, "bottom:{}", axis_name(*axis)),
            AttachmentSpec::Plane {
                axis,
                at_least,
                value,
            } => write!(
                f,
                "plane:{}{}{value}",
                axis_name(*axis),
                if *at_least { ">=" } else { "<=" }
            ),
            AttachmentSpec::Group(n) => write!(f, "group:{n}"),
            AttachmentSpec::File(p) => write!(f, "file:{}", p.display()),
            AttachmentSpec::Cut(n) => write!(f, "cut:{n}"),
            AttachmentSpec::Tip(n) => write!(f, "tip:{n}"),
            AttachmentSpec::Tracts(p) => write!(f, "tracts:{}", p.display()),
            AttachmentSpec::Inside(p) => write!(f, "inside:{}", p.display()),
        }
    }
}

/// What [`label_surface`] selected.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct AttachReport {
    pub origin_faces: usize,
    pub insertion_faces: usize,
    pub origin_area: f64,
    pub insertion_area: f64,
    /// For every spec, as written, what it resolved to and how many faces it selected.
    pub specs: Vec<SpecReport>,
    /// What `auto` chose per component when it used the ends along the principal axis.
    pub auto: Vec<super::auto_attach::AutoChoice>,
    /// What each `tracts:` file gave.
    pub tracts: Vec<TractAttachReport>,
    /// What each `inside:` sheet gave (its faces are counted in its side's faces and area).
    pub sheets: Vec<super::sheet::SheetReport>,
    pub warnings: Vec<String>,
}

/// One resolved spec.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpecReport {
    pub side: String,
    pub spec: String,
    pub resolved: String,
    pub faces: usize,
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Side {
    Origin,
    Insertion,
}

impl Side {
    fn name(self) -> &'static str {
        match self {
            Side::Origin => "origin",
            Side::Insertion => "insertion",
        }
    }
}

/// Options of [`label_surface_with`].
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct AttachOptions {
    /// How `auto` finds the ends.
    pub auto: AutoOptions,
    /// Distance from a `file:` surface within which faces are selected; `None` is 1% of the
    /// muscle's bounding-box diagonal.
    pub file_tolerance: Option<f64>,
    /// How `tracts:` specs turn tract ends into regions.
    pub tracts: TractAttachOptions,
}

/// Labels every triangle of `mesh` Origin, Insertion or Free from the specs of each side (an
/// empty list means `auto`), with default [`AttachOptions`].
///
/// Errors: a spec that selects nothing (naming the groups in the file), a `file:` surface that
/// cannot be read, overlapping sides, and a component without an origin or an insertion.
/// O(n log n).
pub fn label_surface(
    mesh: &TriMesh,
    origin: &[AttachmentSpec],
    insertion: &[AttachmentSpec],
) -> Result<(LabelledSurface, AttachReport)> {
    label_surface_with(mesh, origin, insertion, &AttachOptions::default())
}

/// [`label_surface`] with options.
pub fn label_surface_with(
    mesh: &TriMesh,
    origin: &[AttachmentSpec],
    insertion: &[AttachmentSpec],
    options: &AttachOptions,
) -> Result<(LabelledSurface, AttachReport)> {
    if mesh.is_empty() {
        return Err(Error::input("the surface has no triangles to attach to"));
    }
    let mut ctx = Context::new(mesh, options);
    let mut report = AttachReport::default();
    let sheets_of = |s: &[AttachmentSpec]| -> Vec<PathBuf> {
        s.iter()
            .filter_map(|x| match x {
                AttachmentSpec::Inside(p) => Some(p.clone()),
                _ => None,
            })
            .collect()
    };
    let sheet_paths = [sheets_of(origin), sheets_of(insertion)];
    let auto = [AttachmentSpec::Auto];
    // A side given only as sheets has no faces on the outer surface.
    let pick = |s: &'_ [AttachmentSpec]| -> Vec<AttachmentSpec> {
        let outer: Vec<AttachmentSpec> = s
            .iter()
            .filter(|x| !matches!(x, AttachmentSpec::Inside(_)))
            .cloned()
            .collect();
        if s.is_empty() {
            auto.to_vec()
        } else {
            outer
        }
    };
    let (origin, insertion) = (pick(origin), pick(insertion));
    let is_auto = |s: &[AttachmentSpec]| s.contains(&AttachmentSpec::Auto);
    // An auto side facing an explicit one is chosen after it, to stay clear of it.
    let shrink = [is_auto(&origin), is_auto(&insertion)];
    let (mut o, mut i) = if is_auto(&origin) && !is_auto(&insertion) {
        let i = ctx.select_side(Side::Insertion, &insertion, &mut report)?;
        ctx.avoid = Some(i.clone());
        let o = ctx.select_side(Side::Origin, &origin, &mut report)?;
        (o, i)
    } else {
        let o = ctx.select_side(Side::Origin, &origin, &mut report)?;
        if is_auto(&insertion) && !is_auto(&origin) {
            ctx.avoid = Some(o.clone());
        }
        let i = ctx.select_side(Side::Insertion, &insertion, &mut report)?;
        (o, i)
    };
    let has_sheets = [!sheet_paths[0].is_empty(), !sheet_paths[1].is_empty()];
    check_components(mesh, &o, &i, has_sheets)?;
    let overlap = o.iter().zip(&i).filter(|(a, b)| **a && **b).count();
    if overlap > 0 {
        return Err(Error::input(format!(
            "origin and insertion overlap in {overlap} faces; choose attachment specs that \
             select different regions"
        )));
    }
    // What auto chose must be valid as it is: a band of free faces between the sides.
    if shrink.iter().any(|&s| s) {
        if let Some(band) = super::attach_band::separate(mesh, &mut o, &mut i, shrink)? {
            report.warnings.push(band.warning());
            // The band may not take a component's whole side.
            check_components(mesh, &o, &i, has_sheets)?;
        }
    }
    let labels: Vec<Label> = o
        .iter()
        .zip(&i)
        .map(|(&a, &b)| {
            if a {
                Label::Origin
            } else if b {
                Label::Insertion
            } else {
                Label::Free
            }
        })
        .collect();
    for (t, l) in labels.iter().enumerate() {
        let [a, b, c] = mesh.corners(t);
        match l {
            Label::Origin => report.origin_area += triangle::area(a, b, c),
            Label::Insertion => report.insertion_area += triangle::area(a, b, c),
            Label::Free => {}
        }
    }
    report.origin_faces = o.iter().filter(|&&x| x).count();
    report.insertion_faces = i.iter().filter(|&&x| x).count();
    if sheet_paths.iter().all(|p| p.is_empty()) {
        return Ok((
            LabelledSurface {
                mesh: mesh.clone(),
                labels,
            },
            report,
        ));
    }
    let (mesh, labels) = with_sheets(mesh, labels, &sheet_paths, &mut report)?;
    Ok((LabelledSurface { mesh, labels }, report))
}

/// `mesh` and its `labels` with the sheets of `paths` (origin's, insertion's) appended as
/// cavities ([`super::sheet`]), their faces and areas counted in `report`. Errors: a sheet
/// [`super::sheet::read_sheet`] refuses, or one that crosses the other side's faces.
fn with_sheets(
    mesh: &TriMesh,
    labels: Vec<Label>,
    paths: &[Vec<PathBuf>; 2],
    report: &mut AttachReport,
) -> Result<(TriMesh, Vec<Label>)> {
    use super::sheet::{append_sheets, faces_inside, read_sheet};
    let index = crate::geom::SurfaceIndex::new(mesh);
    let fwn = crate::geom::FastWindingNumber::new(&index, 2.0);
    let mut sheets = Vec::new();
    for (side, label) in [Label::Origin, Label::Insertion].into_iter().enumerate() {
        for path in &paths[side] {
            let sheet = read_sheet(path, label, &fwn)?;
            let inside = faces_inside(mesh, &sheet.mesh);
            let crossed: Vec<usize> = (0..mesh.len())
                .filter(|&t| inside[t] && labels[t] != Label::Free && labels[t] != label)
                .collect();
            if let Some(&t) = crossed.first() {
                let [a, b, c] = mesh.corners(t);
                let p = (a + b + c) / 3.0;
                return Err(Error::input(format!(
                    "inside:{}: the sheet crosses the {}: {} of its faces lie inside the sheet,                      the first at ({:.1}, {:.1}, {:.1}); an aponeurosis must stay clear of the                      other attachment",
                    path.display(),
                    if label == Label::Origin { "insertion" } else { "origin" },
                    crossed.len(),
                    p.x,
                    p.y,
                    p.z
                )));
            }
            if label == Label::Origin {
                report.origin_faces += sheet.report.faces;
                report.origin_area += sheet.report.area;
            } else {
                report.insertion_faces += sheet.report.faces;
                report.insertion_area += sheet.report.area;
            }
            report.specs.push(SpecReport {
                side: sheet.report.side.clone(),
                spec: format!("inside:{}", path.display()),
                resolved: format!(
                    "a sheet of {:.0} mm² and {:.2} mm mean thickness{}",
                    sheet.report.area,
                    sheet.report.thickness,
                    if sheet.report.reaches_surface {
                        ", clipped where it reaches out of the muscle"
                    } else {
                        ""
                    }
                ),
                faces: sheet.report.faces,
            });
            if let Some(t) = sheet.report.thickened_mm {
                report.warnings.push(format!(
                    "inside:{}: the sheet is open (a surface with a border); it was thickened \
                     into a closed slab {t} mm thick about it",
                    path.display()
                ));
            }
            report.sheets.push(sheet.report.clone());
            sheets.push(sheet);
        }
    }
    Ok(append_sheets(mesh, &labels, &sheets))
}

/// Every connected component needs both an origin and an insertion face: otherwise its
/// potential is undetermined (no origin or insertion) and the solve would fail later. Checked
/// before the overlap of the sides, so that one spec covering a whole piece is reported as the
/// other pieces' missing side. O(n log n).
fn check_components(
    mesh: &TriMesh,
    origin: &[bool],
    insertion: &[bool],
    sheets: [bool; 2],
) -> Result<()> {
    let (component, count) = face_components(mesh);
    if count <= 1 {
        return Ok(());
    }
    let mut has = vec![[false; 2]; count];
    let mut faces = vec![0usize; count];
    let mut boxes = vec![crate::geom::Aabb::empty(); count];
    for (t, &c) in component.iter().enumerate() {
        let c = c as usize;
        faces[c] += 1;
        boxes[c] = boxes[c].union(crate::geom::Aabb::from_points(&mesh.corners(t)));
        has[c][0] |= sheets[0] || origin.get(t).copied().unwrap_or(false);
        has[c][1] |= sheets[1] || insertion.get(t).copied().unwrap_or(false);
    }
    let missing: Vec<String> = (0..count)
        .filter(|&c| !(has[c][0] && has[c][1]))
        .take(5)
        .map(|c| {
            let p = boxes[c].center();
            let what = match has[c] {
                [false, false] => "neither an origin nor an insertion",
                [false, true] => "no origin",
                _ => "no insertion",
            };
            format!(
                "component {c} ({} faces around ({:.3}, {:.3}, {:.3})) has {what}",
                faces[c], p.x, p.y, p.z
            )
        })
        .collect();
    if missing.is_empty() {
        return Ok(());
    }
    Err(Error::input(format!(
        "the surface has {count} separate pieces and every one needs its own origin and insertion: {}; give attachment specs that touch every piece (repeat {} and {}), or keep only the largest piece ({} largest)",
        missing.join("; "),
        OptionName::Origin,
        OptionName::Insertion,
        OptionName::Components
    )))
}

/// Per-face geometry and edge adjacency shared by the selectors.
struct Context<'a> {
    mesh: &'a TriMesh,
    options: &'a AttachOptions,
    /// `auto` along the principal axis, computed on first use.
    auto: Option<AutoSelection>,
    /// The other side's faces, which an `auto` side must stay clear of.
    avoid: Option<Vec<bool>>,
    /// The regions of each `tracts:` file read so far.
    tract_regions: Vec<(PathBuf, TractRegions)>,
    normals: Vec<DVec3>,
    centroids: Vec<DVec3>,
    /// Faces sharing an edge with each face (by welded positions), flattened with offsets.
    adjacency: Vec<u32>,
    offsets: Vec<usize>,
}

impl<'a> Context<'a> {
    fn new(mesh: &'a TriMesh, options: &'a AttachOptions) -> Self {
        let normals = (0..mesh.len())
            .map(|t| {
                let [a, b, c] = mesh.corners(t);
                triangle::unit_normal(a, b, c)
            })
            .collect();
        let centroids = (0..mesh.len())
            .map(|t| {
                let [a, b, c] = mesh.corners(t);
                (a + b + c) / 3.0
            })
            .collect();
        let (adjacency, offsets) = edge_adjacency(mesh);
        Context {
            mesh,
            options,
            auto: None,
            avoid: None,
            tract_regions: Vec::new(),
            normals,
            centroids,
            adjacency,
            offsets,
        }
    }

    fn group_names(&self) -> String {
        let names: Vec<&str> = self
            .mesh
            .groups
            .iter()
            .map(|g| {
                if g.is_empty() {
                    "(unnamed)"
                } else {
                    g.as_str()
                }
            })
            .collect();
        names.join(", ")
    }

    fn select_side(
        &mut self,
        side: Side,
        specs: &[AttachmentSpec],
        report: &mut AttachReport,
    ) -> Result<Vec<bool>> {
        let mut selected = vec![false; self.mesh.len()];
        for spec in specs {
            let (faces, resolved) = self.select(side, spec, report)?;
            if faces.is_empty() {
                return Err(Error::input(format!(
                    "{} spec '{spec}' matched no faces; groups in the file: {}",
                    side.name(),
                    self.group_names()
                )));
            }
            report.specs.push(SpecReport {
                side: side.name().into(),
                spec: spec.to_string(),
                resolved,
                faces: faces.len(),
            });
            for f in faces {
                selected[f as usize] = true;
            }
        }
        Ok(selected)
    }

    fn select(
        &mut self,
        side: Side,
        spec: &AttachmentSpec,
        report: &mut AttachReport,
    ) -> Result<(Vec<u32>, String)> {
        match spec {
            AttachmentSpec::Auto => {
                let names: &[&str] = match side {
                    Side::Origin => &["origin", "electrode"],
                    Side::Insertion => &["insertion", "ground"],
                };
                for name in names {
                    let faces = self.group_faces(name);
                    if !faces.is_empty() {
                        return Ok((faces, format!("group:{name}")));
                    }
                }
                let chosen = self.auto_side(side)?;
                self.record_auto(report);
                Ok(chosen)
            }
            AttachmentSpec::Tip(n) => {
                let auto = self.auto_selection()?;
                let Some(faces) = auto.ends.get(n - 1).cloned() else {
                    return Err(Error::input(format!(
                        "{} spec '{spec}': auto found {} ends (caps and tendon tips; inspect \
                         lists them)",
                        side.name(),
                        auto.ends.len()
                    )));
                };
                self.record_auto(report);
                Ok((faces, format!("{spec} (an end auto found)")))
            }
            AttachmentSpec::Top { axis } => Ok((self.cap(*axis, true, report), spec.to_string())),
            AttachmentSpec::Bottom { axis } => {
                Ok((self.cap(*axis, false, report), spec.to_string()))
            }
            AttachmentSpec::Plane {
                axis,
                at_least,
                value,
            } => {
                let faces = (0..self.mesh.len() as u32)
                    .filter(|&t| {
                        let c = self.centroids[t as usize][*axis];
                        if *at_least {
                            c >= *value
                        } else {
                            c <= *value
                        }
                    })
                    .collect();
                Ok((faces, spec.to_string()))
            }
            AttachmentSpec::Group(name) => Ok((self.group_faces(name), spec.to_string())),
            AttachmentSpec::File(path) => {
                let (faces, tolerance) = self.near_file(path)?;
                Ok((faces, format!("{spec} within {tolerance:.4}")))
            }
            AttachmentSpec::Tracts(path) => self.tract_side(side, path, report),
            // Sheets are not faces of the outer surface: `label_surface_with` appends them.
            AttachmentSpec::Inside(_) => Ok((Vec::new(), spec.to_string())),
            AttachmentSpec::Cut(n) => {
                let name = super::cut::cut_group(*n);
                let faces = self.group_faces(&name);
                if faces.is_empty() {
                    let cuts: Vec<&str> = self
                        .mesh
                        .groups
                        .iter()
                        .filter(|g| g.starts_with("cut:"))
                        .map(|g| g.as_str())
                        .collect();
                    return Err(Error::input(format!(
                        "{} spec '{spec}': the surface has no cap of cut {n} ({}); caps are \
                         made by {}, numbered from 1 in the order given",
                        side.name(),
                        if cuts.is_empty() {
                            "it has no cut caps".to_string()
                        } else {
                            format!("its cut caps are {}", cuts.join(", "))
                        },
                        OptionName::Cuts
                    )));
                }
                Ok((faces, format!("group:{name}")))
            }
        }
    }

    /// The faces where the tracts of `path` end on `side` (computed once per file).
    fn tract_side(
        &mut self,
        side: Side,
        path: &std::path::Path,
        report: &mut AttachReport,
    ) -> Result<(Vec<u32>, String)> {
        if !self.tract_regions.iter().any(|(p, _)| p == path) {
            let tracts = crate::tracts::read_tracts(path)?;
            let graph = FaceGraph {
                adjacency: &self.adjacency,
                offsets: &self.offsets,
                centroids: &self.centroids,
                normals: &self.normals,
            };
            let regions = tract_regions(self.mesh, graph, &tracts, &self.options.tracts)
                .map_err(|e| e.with_path(path))?;
            report.tracts.push(regions.report.clone());
            self.tract_regions.push((path.to_path_buf(), regions));
        }
        let Some((_, r)) = self.tract_regions.iter().find(|(p, _)| p == path) else {
            return Err(Error::input("tract regions were lost"));
        };
        let (pick, end) = match side {
            Side::Origin => (&r.origin, "proximal"),
            Side::Insertion => (&r.insertion, "distal"),
        };
        let faces = (0..pick.len() as u32)
            .filter(|&f| pick[f as usize])
            .collect();
        let t = &r.report;
        Ok((
            faces,
            format!(
                "the {end} ends of {} of {} tracts, grown {:.1} mm over the surface",
                t.used, t.tracts, t.reach_mm
            ),
        ))
    }

    /// The faces `auto` gives `side` along the principal axis, per component swapped where the
    /// other side's explicit faces sit on this side's end.
    fn auto_side(&mut self, side: Side) -> Result<(Vec<u32>, String)> {
        self.auto_selection()?;
        let Some(auto) = self.auto.as_mut() else {
            return Err(Error::input("auto attachment failed"));
        };
        if let Some(avoid) = &self.avoid {
            let mut overlap = vec![[0usize; 2]; auto.choices.len()];
            for (t, &a) in avoid.iter().enumerate() {
                if a {
                    let c = auto.component[t] as usize;
                    overlap[c][0] += usize::from(auto.origin[t]);
                    overlap[c][1] += usize::from(auto.insertion[t]);
                }
            }
            // The auto side's end must not be where the other side is.
            let (mine, theirs) = match side {
                Side::Origin => (0, 1),
                Side::Insertion => (1, 0),
            };
            for (c, o) in overlap.iter().enumerate() {
                if o[mine] > o[theirs] {
                    auto.swap_component(c);
                }
            }
            self.avoid = None;
        }
        let chosen = match side {
            Side::Origin => &auto.origin,
            Side::Insertion => &auto.insertion,
        };
        let faces = (0..chosen.len() as u32)
            .filter(|&t| chosen[t as usize])
            .collect();
        let axes: Vec<String> = auto
            .choices
            .iter()
            .map(|c| {
                // No "-0.000" for a component that rounds to zero.
                let [x, y, z] = c.axis.map(|v| if v.abs() < 5e-4 { 0.0 } else { v });
                format!("({x:.3}, {y:.3}, {z:.3})")
            })
            .collect();
        let methods: Vec<&str> = auto
            .choices
            .iter()
            .map(|c| match c.method {
                AutoMethod::FlatCaps => "flat caps",
                AutoMethod::Tips => "tendon tips",
                AutoMethod::TipAndBorder => "a tendon tip and the border opposite",
            })
            .collect();
        Ok((
            faces,
            format!(
                "auto: {} along the principal axis {}",
                methods.join(", "),
                axes.join(", ")
            ),
        ))
    }

    /// What `auto` finds (computed on first use).
    fn auto_selection(&mut self) -> Result<&AutoSelection> {
        if self.auto.is_none() {
            self.auto = Some(auto_attachments(self.mesh, &self.options.auto)?);
        }
        self.auto
            .as_ref()
            .ok_or_else(|| Error::input("auto attachment failed"))
    }

    /// Puts what `auto` chose, and its warnings, into the report.
    fn record_auto(&self, report: &mut AttachReport) {
        if let Some(a) = &self.auto {
            report.auto = a.choices.clone();
            for w in &a.warnings {
                if !report.warnings.contains(w) {
                    report.warnings.push(w.clone());
                }
            }
        }
    }

    /// The faces whose corners and centroid all lie within the tolerance of the surface in
    /// `path` (a face merely touching it, such as a side face sharing the rim of a cap, is not
    /// taken). O(n log m) for m triangles in the file.
    fn near_file(&self, path: &std::path::Path) -> Result<(Vec<u32>, f64)> {
        use rayon::prelude::*;
        let other = super::io::read_surface(path)?;
        let tolerance = self
            .options
            .file_tolerance
            .unwrap_or_else(|| 0.01 * self.mesh.bounding_box().diagonal());
        if !(tolerance.is_finite() && tolerance >= 0.0) {
            return Err(Error::input(format!(
                "the file attachment tolerance must be a non-negative distance, got {tolerance}"
            )));
        }
        if other.is_empty() {
            return Err(Error::input(format!(
                "attachment file {} has no triangles",
                path.display()
            )));
        }
        // Rounding of coordinates written and read back: a tolerance of zero still takes the
        // faces lying on the other surface.
        let reach = tolerance.max(1e-9 * self.mesh.bounding_box().diagonal());
        let index = SurfaceIndex::new(&other);
        let near = |p: DVec3| index.closest_point_within(p, reach).is_some();
        let faces = (0..self.mesh.len() as u32)
            .into_par_iter()
            .filter(|&t| {
                near(self.centroids[t as usize])
                    && self.mesh.corners(t as usize).into_iter().all(near)
            })
            .collect();
        Ok((faces, tolerance))
    }

    fn group_faces(&self, name: &str) -> Vec<u32> {
        let groups: Vec<bool> = self
            .mesh
            .groups
            .iter()
            .map(|g| g.eq_ignore_ascii_case(name))
            .collect();
        (0..self.mesh.len() as u32)
            .filter(|&t| {
                groups
                    .get(self.mesh.face_groups[t as usize] as usize)
                    .copied()
                    .unwrap_or(false)
            })
            .collect()
    }

    /// The flat cap at the extreme of `axis` (`max` or min), grown across flat neighbours.
    /// Without a flat cap, the faces facing outward along the axis within 1% of the extent of
    /// the extreme (with a warning).
    fn cap(&self, axis: usize, max: bool, report: &mut AttachReport) -> Vec<u32> {
        let bbox = self.mesh.bounding_box();
        let dir = if max { 1.0 } else { -1.0 };
        let extreme = if max { bbox.max[axis] } else { bbox.min[axis] };
        let extent = bbox.extent()[axis].max(1e-300);
        let cos_flat = FLAT_DEGREES.to_radians().cos();
        let flat = |t: usize| dir * self.normals[t][axis] >= cos_flat;
        let depth = |t: usize| dir * (extreme - self.centroids[t][axis]);
        let seed_tol = 1e-3 * bbox.diagonal().max(1e-300);
        let grow_tol = 0.05 * extent;
        let mut selected = vec![false; self.mesh.len()];
        let mut stack: Vec<u32> = (0..self.mesh.len())
            .filter(|&t| flat(t) && depth(t) <= seed_tol)
            .map(|t| t as u32)
            .collect();
        for &t in &stack {
            selected[t as usize] = true;
        }
        while let Some(t) = stack.pop() {
            for &n in &self.adjacency[self.offsets[t as usize]..self.offsets[t as usize + 1]] {
                let ni = n as usize;
                if !selected[ni] && flat(ni) && depth(ni) <= grow_tol {
                    selected[ni] = true;
                    stack.push(n);
                }
            }
        }
        let mut faces: Vec<u32> = (0..self.mesh.len() as u32)
            .filter(|&t| selected[t as usize])
            .collect();
        if faces.is_empty() {
            faces = (0..self.mesh.len() as u32)
                .filter(|&t| {
                    dir * self.normals[t as usize][axis] > 0.5 && depth(t as usize) <= 0.01 * extent
                })
                .collect();
            if !faces.is_empty() {
                report.warnings.push(format!(
                    "no flat cap at the {} of the {} axis: took the {} faces facing {} within 1% \
                     of the extreme",
                    if max { "top" } else { "bottom" },
                    axis_name(axis),
                    faces.len(),
                    if max { "up" } else { "down" }
                ));
            }
        }
        faces
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::{capped_cylinder, icosphere, soup};

    fn parse(s: &str) -> AttachmentSpec {
        s.parse().unwrap()
    }

    #[test]
    fn specs_parse_and_print() {
        assert_eq!(parse("auto"), AttachmentSpec::Auto);
        assert_eq!(parse("TOP"), AttachmentSpec::Top { axis: 2 });
        assert_eq!(parse("bottom:y"), AttachmentSpec::Bottom { axis: 1 });
        assert_eq!(
            parse("plane:z>=240"),
            AttachmentSpec::Plane {
                axis: 2,
                at_least: true,
                value: 240.0
            }
        );
        assert_eq!(
            parse("plane:x<=-1.5"),
            AttachmentSpec::Plane {
                axis: 0,
                at_least: false,
                value: -1.5
            }
        );
        assert_eq!(
            parse("group:Origin"),
            AttachmentSpec::Group("Origin".into())
        );
        assert_eq!(
            parse("file:a/b.txt"),
            AttachmentSpec::File("a/b.txt".into())
        );
        assert_eq!(parse("cut:3"), AttachmentSpec::Cut(3));
        assert_eq!(parse("plane:z>=240").to_string(), "plane:z>=240");
        for bad in [
            "",
            "left",
            "top:w",
            "plane:z>>3",
            "plane:q>=1",
            "group:",
            "cut:x",
        ] {
            let e = bad.parse::<AttachmentSpec>().unwrap_err().to_string();
            assert!(e.contains("expected auto"), "{bad}: {e}");
        }
    }

    #[test]
    fn top_and_bottom_select_the_flat_caps_of_a_cylinder() {
        let c = capped_cylinder(1.0, 4.0, 32, 8);
        let (l, r) = label_surface(&c, &[parse("top")], &[parse("bottom")]).unwrap();
        assert_eq!(r.origin_faces, 32);
        assert_eq!(r.insertion_faces, 32);
        for (t, lab) in l.labels.iter().enumerate() {
            let expected = match c.face_groups[t] {
                1 => Label::Origin,
                2 => Label::Insertion,
                _ => Label::Free,
            };
            assert_eq!(*lab, expected);
        }
        let cap_area = 0.5 * 32.0 * (std::f64::consts::TAU / 32.0).sin();
        assert!((r.origin_area - cap_area).abs() < 1e-9);
    }

    #[test]
    fn auto_uses_groups_case_insensitively_else_the_principal_axis() {
        let mut c = capped_cylinder(1.0, 4.0, 16, 4);
        c.groups = vec!["surface".into(), "Origin".into(), "INSERTION".into()];
        let (_, r) = label_surface(&c, &[], &[]).unwrap();
        assert_eq!(r.specs[0].resolved, "group:origin");
        assert_eq!((r.origin_faces, r.insertion_faces), (16, 16));
        // Without groups: top/bottom along z, the longest axis.
        let c = capped_cylinder(1.0, 4.0, 16, 4);
        let (l, r) = label_surface(&c, &[AttachmentSpec::Auto], &[AttachmentSpec::Auto]).unwrap();
        assert!(
            r.specs[0]
                .resolved
                .starts_with("auto: flat caps along the principal axis (0.000, 0.000, 1.000)"),
            "{}",
            r.specs[0].resolved
        );
        assert_eq!(
            l.labels[c.face_groups.iter().position(|&g| g == 1).unwrap()],
            Label::Origin
        );
        assert_eq!((r.origin_faces, r.insertion_faces), (16, 16));
    }

    #[test]
    fn repeated_specs_unite_and_soups_grow_caps() {
        let c = soup(&capped_cylinder(1.0, 4.0, 16, 4), |_| false);
        let (_, r) = label_surface(
            &c,
            &[parse("group:top"), parse("plane:z>=3.5")],
            &[parse("bottom")],
        )
        .unwrap();
        // The top cap (in both specs) and the upper half of the last ring of the side.
        assert_eq!(r.origin_faces, 16 + 16);
        assert_eq!(r.insertion_faces, 16);
        let (_, r) = label_surface(&c, &[parse("top")], &[parse("bottom")]).unwrap();
        assert_eq!(r.origin_faces, 16);
    }

    #[test]
    fn empty_selection_overlap_and_unsupported_specs_are_errors() {
        let mut c = capped_cylinder(1.0, 4.0, 16, 4);
        c.groups = vec!["surface".into(), "origin".into(), "insertion".into()];
        let e = label_surface(&c, &[parse("group:foo")], &[])
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "origin spec 'group:foo' matched no faces; groups in the file: surface, origin, insertion"
        );
        let e = label_surface(&c, &[parse("top")], &[parse("plane:z>=3")])
            .unwrap_err()
            .to_string();
        assert!(e.contains("overlap in 16 faces"), "{e}");
        let e = label_surface(&c, &[parse("file:no/such/file.stl")], &[])
            .unwrap_err()
            .to_string();
        assert!(e.contains("no/such/file.stl"), "{e}");
        // A sphere has no flat cap, but `top` still finds the faces facing up at the pole.
        let s = icosphere(DVec3::ZERO, 1.0, 3);
        let (_, r) = label_surface(&s, &[parse("top")], &[parse("bottom")]).unwrap();
        assert!(r.origin_faces > 0 && !r.warnings.is_empty());
    }
}
