//! The meshing stage: a labelled surface to a labelled tet mesh, with its quality report.
//!
//! [`mesh`] chooses the cell size (explicit, from a resolution, or from a target tet count),
//! refuses absurd sizes before allocating, runs isosurface stuffing (or Gmsh, when asked) on a
//! lattice graded by the muscle's thickness ([`super::grading`], [`super::graded_lattice`]) or
//! on the uniform one, makes the boundary conform to the attachment borders and labels its
//! faces ([`super::conform`]), optionally refines, and measures the result: node and tet
//! counts, dihedral range, volume against the surface's enclosed volume,
//! and the largest distance of a boundary node from the input surface.

use std::collections::BTreeMap;
use std::time::Instant;

use serde::Serialize;

use super::boundary_labels::{drop_stray_patches, ensure_labels_present, max_boundary_distance};
use super::conform::{conform_boundary, ConformReport};
use super::graded_lattice::GradedLattice;
use super::grading::{
    grading_report, kept_leaves, local_thickness, refine_by_thickness, touching_leaves,
    GradingReport,
};
use super::octree::Octree;
use super::quality::{summarize, QualitySummary};
use super::refine::{refine, RefineReport};
use super::stuffing::{make_lattice, open_loop_boxes, stuff, stuff_lattice, StuffingStats};
use super::TetMesh;
use crate::error::{Error, Result};
use crate::geom::Label;
use crate::geom::{winding_number::DEFAULT_BETA, FastWindingNumber, SurfaceIndex};
use crate::options::OptionName::{self, CellSize, CellsAcross, MinCellSize, Refine, Resolution};
use crate::progress::Progress;
use crate::surface::LabelledSurface;

/// Cells a graded lattice puts across the thinnest part by default: at least two keep every
/// part in the mesh; three would double the tets of a 1.5 mm tendon (the finest level halves
/// past it) for a volume already within a few percent.
pub const DEFAULT_CELLS_ACROSS: f64 = 2.5;

/// Warn when more than this fraction of the surface is thinner than two finest cells (the
/// last fraction of a millimetre of every tapering tip always is).
pub const UNDER_RESOLVED_WARNING: f64 = 0.005;

/// Which volume mesher to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum MesherKind {
    /// Built-in isosurface stuffing (bounded dihedral angles, robust to holes and soups).
    #[default]
    Stuffing,
    /// The external `gmsh` program (surface-conforming Delaunay), run as a subprocess.
    Gmsh,
}

/// Whether the lattice is graded by the muscle's thickness.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Grading {
    /// An octree lattice: cells as fine as thin parts need, coarse where the muscle is thick.
    #[default]
    On,
    /// The uniform BCC lattice of the cell size.
    Off,
}

/// Options of the meshing stage. Sizes are in the surface's units.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MeshOptions {
    /// Lattice cell size (edge of the BCC cube), the coarsest when graded. Wins over
    /// `resolution`.
    pub cell_size: Option<f64>,
    /// Graded (octree) or uniform lattice.
    pub grading: Grading,
    /// The finest cell size of a graded lattice (default: an eighth of the cell size).
    pub min_cell_size: Option<f64>,
    /// A graded lattice puts at least this many cells across the thinnest part of the
    /// muscle (down to `min_cell_size`).
    pub cells_across: f64,
    /// Lattice cells along the longest bounding-box extent.
    pub resolution: Option<usize>,
    /// Without `cell_size` or `resolution`: the cell size that gives about this many tets
    /// before refinement (the default, 200 000, gives the biceps phantom about 200k tets).
    pub target_tets: usize,
    /// Levels of 1-to-8 refinement after meshing.
    pub refine: usize,
    /// Refuse meshes estimated above this many tets (after refinement).
    pub max_tets: usize,
    /// Fast winding number accuracy (see [`crate::geom::winding_number::DEFAULT_BETA`]).
    pub beta: f64,
    pub mesher: MesherKind,
}

impl Default for MeshOptions {
    fn default() -> Self {
        MeshOptions {
            cell_size: None,
            grading: Grading::On,
            min_cell_size: None,
            cells_across: DEFAULT_CELLS_ACROSS,
            resolution: None,
            target_tets: 200_000,
            refine: 0,
            max_tets: 50_000_000,
            beta: DEFAULT_BETA,
            mesher: MesherKind::Stuffing,
        }
    }
}

impl MeshOptions {
    /// Checks the option values: `cell_size` positive and finite, `resolution` at least 1.
    pub fn validate(&self) -> Result<()> {
        if let Some(h) = self.cell_size {
            if !(h.is_finite() && h > 0.0) {
                let problem = format!("must be a positive length, not {h}");
                return Err(Error::option(OptionName::CellSize, problem));
            }
        }
        if self.resolution == Some(0) {
            return Err(Error::option(OptionName::Resolution, "must be at least 1"));
        }
        if let Some(h) = self.min_cell_size {
            if !(h.is_finite() && h > 0.0) {
                let problem = format!("must be a positive length, not {h}");
                return Err(Error::option(OptionName::MinCellSize, problem));
            }
        }
        if !(self.cells_across.is_finite() && self.cells_across > 0.0) {
            let problem = format!("must be a positive number, not {}", self.cells_across);
            return Err(Error::option(OptionName::CellsAcross, problem));
        }
        Ok(())
    }
}

/// Boundary faces per label.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct LabelCounts {
    pub origin: usize,
    pub insertion: usize,
    pub free: usize,
}

impl LabelCounts {
    /// Counts the labels.
    pub fn of(labels: &[Label]) -> Self {
        let mut c = LabelCounts::default();
        for l in labels {
            match l {
                Label::Origin => c.origin += 1,
                Label::Insertion => c.insertion += 1,
                Label::Free => c.free += 1,
            }
        }
        c
    }
}

/// The mesh quality report (`mesh` in report.json and `fascicle mesh --json`).
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct MeshReport {
    pub nodes: usize,
    pub tets: usize,
    pub min_dihedral_deg: f64,
    pub max_dihedral_deg: f64,
    /// Total tet volume.
    pub volume: f64,
    /// Volume enclosed by the input surface (signed, from its triangles; with internal sheets
    /// the muscle's less their parts inside it, [`crate::surface::sheet::enclosed_volume`]).
    pub surface_volume: f64,
    /// Largest distance from a boundary node to the input surface.
    pub max_boundary_distance: f64,
    pub mesher: String,
    pub cell_size: f64,
    pub boundary_faces: usize,
    /// Boundary edges not shared by exactly two boundary faces (0 for a closed 2-manifold).
    pub non_manifold_boundary_edges: usize,
    /// Boundary faces per label.
    pub faces: LabelCounts,
    pub quality: QualitySummary,
    pub stuffing: Option<StuffingStats>,
    /// The size field of a graded lattice.
    pub grading: Option<GradingReport>,
    /// How the boundary was made to follow the attachment borders and creases.
    pub conform: ConformReport,
    pub refine: Option<RefineReport>,
    /// Seconds per phase.
    pub timings_s: BTreeMap<String, f64>,
    pub warnings: Vec<String>,
}

/// Meshes the inside of `surface` and labels the boundary faces from its labels.
///
/// Errors: an empty surface; a size whose estimated tet count exceeds `options.max_tets`
/// (the message gives the estimate and the options that change it); a surface that encloses
/// no volume at this size; an attachment label present on the surface that no boundary face
/// received; a missing or failing `gmsh` for [`MesherKind::Gmsh`].
pub fn mesh(
    surface: &LabelledSurface,
    options: &MeshOptions,
    progress: &dyn Progress,
) -> Result<(TetMesh, MeshReport)> {
    check_input(surface)?;
    let input = &surface.mesh;
    let mut timings = BTreeMap::new();
    let mut warnings = Vec::new();
    let surface_volume = crate::surface::sheet::enclosed_volume(input);
    let h = cell_size(surface, options)?;
    check_size(surface, options, h)?;

    let clock = Instant::now();
    let index = SurfaceIndex::new(input);
    let fwn = FastWindingNumber::new(&index, options.beta);
    timings.insert("index".to_string(), clock.elapsed().as_secs_f64());

    let clock = Instant::now();
    let Filled {
        nodes,
        tets,
        faces,
        stuffing,
        mut grading,
    } = fill(&fwn, h, options, progress, &mut timings, &mut warnings)?;
    timings.insert("tets".to_string(), clock.elapsed().as_secs_f64());
    if let Some(g) = &mut grading {
        let sizes: Vec<f64> = g.leaves_per_size.iter().map(|(s, _)| *s).collect();
        g.tets_per_size = super::grading::tets_per_size(&nodes, &tets, &sizes);
    }
    if tets.is_empty() {
        return Err(Error::input(format!(
            "the surface encloses no volume at cell size {h:.4}: it may be open (fill its \
             holes first) or thinner than a cell (use a smaller {CellSize})"
        )));
    }
    if let Some(s) = &stuffing {
        warnings.extend(stuffing_warnings(s, tets.len()));
    }

    let clock = Instant::now();
    let (tet_mesh, conform, stuffed_distance) =
        labelled_mesh((nodes, tets, faces), surface, &index, h, &mut warnings)?;
    timings.insert("labels".to_string(), clock.elapsed().as_secs_f64());
    let (tet_mesh, refine_report) = refine_if_asked(
        tet_mesh,
        options,
        &index,
        progress,
        &mut timings,
        &mut warnings,
    )?;

    let clock = Instant::now();
    let quality = summarize(&tet_mesh);
    let volume = tet_mesh.volume();
    let distance = if options.refine > 0 {
        max_boundary_distance(&tet_mesh.nodes, &tet_mesh.faces, &index)
    } else {
        stuffed_distance
    };
    timings.insert("quality".to_string(), clock.elapsed().as_secs_f64());
    if quality.inverted_tets > 0 {
        return Err(Error::input(format!(
            "the mesh has {} tets of non-positive volume; this is a bug: please report it with \
             the input file",
            quality.inverted_tets
        )));
    }
    if let Some(poor) = super::quality::poor_tets(
        &tet_mesh,
        super::quality::FE_MIN_DIHEDRAL_DEG,
        super::quality::FE_MAX_DIHEDRAL_DEG,
    ) {
        warnings.push(poor_tets_warning(&poor));
    }
    if surface_volume > 0.0 && ((volume - surface_volume) / surface_volume).abs() > 0.05 {
        warnings.push(format!(
            "mesh volume {volume:.6} differs from the surface's enclosed volume \
             {surface_volume:.6} by more than 5% (holes, soup orientation or a coarse cell size)"
        ));
    }
    let non_manifold = crate::geom::edges::edges_not_in_two_faces(&tet_mesh.faces).len();
    if non_manifold > 0 {
        warnings.push(format!(
            "{non_manifold} boundary edges are not shared by exactly two boundary faces (a \
             feature thinner than the cells); use a smaller {CellSize}"
        ));
    }
    let report = MeshReport {
        nodes: tet_mesh.nodes.len(),
        tets: tet_mesh.tets.len(),
        min_dihedral_deg: quality.min_dihedral_deg,
        max_dihedral_deg: quality.max_dihedral_deg,
        volume,
        surface_volume,
        max_boundary_distance: distance,
        mesher: match options.mesher {
            MesherKind::Stuffing => "stuffing".into(),
            MesherKind::Gmsh => "gmsh".into(),
        },
        cell_size: h,
        boundary_faces: tet_mesh.faces.len(),
        non_manifold_boundary_edges: non_manifold,
        faces: LabelCounts::of(&tet_mesh.face_label),
        quality,
        stuffing,
        grading,
        conform,
        refine: refine_report,
        timings_s: timings,
        warnings,
    };
    Ok((tet_mesh, report))
}

/// The share of the lattice's tets beyond which dropped pieces are a part of the muscle, not
/// specks: [`stuffing_warnings`] says so.
const LARGE_DROP_SHARE: f64 = 0.1;

/// What the stuffing dropped or removed, as warnings; `kept` is the tets it kept.
fn stuffing_warnings(s: &StuffingStats, kept: usize) -> Vec<String> {
    let mut warnings = Vec::new();
    let share = s.dropped_tets as f64 / (s.dropped_tets + kept).max(1) as f64;
    if s.dropped_components > 0 && share > LARGE_DROP_SHARE {
        warnings.push(format!(
            "dropped {} disconnected pieces of the volume ({} lattice tets, {:.0}% of all): a \
             part of the muscle thinner than the cells (a web, a thin bridge) joined them to \
             the rest; use a smaller {MinCellSize} to keep them",
            s.dropped_components,
            s.dropped_tets,
            100.0 * share
        ));
    } else if s.dropped_components > 0 {
        warnings.push(format!(
            "dropped {} small disconnected pieces ({} lattice tets) outside the main volume",
            s.dropped_components, s.dropped_tets
        ));
    }
    if s.removed_for_manifold > 0 {
        warnings.push(format!(
            "removed {} tets where a feature thinner than the cells made tets touch along an \
             edge only; use a smaller {CellSize} to keep it",
            s.removed_for_manifold
        ));
    }
    if s.bisected_cut_points > 0 {
        warnings.push(format!(
            "{} cut points lie across holes of the surface (no triangle there)",
            s.bisected_cut_points
        ));
    }
    warnings
}

/// Refuses a surface the mesher cannot take: no triangles, invalid indices or coordinates, or
/// a label count that is not the triangle count.
fn check_input(surface: &LabelledSurface) -> Result<()> {
    let input = &surface.mesh;
    if input.is_empty() {
        return Err(Error::input(
            "the surface has no triangles: nothing to mesh",
        ));
    }
    input
        .validate()
        .map_err(|e| Error::input(format!("invalid surface: {e}")))?;
    if surface.labels.len() != input.len() {
        return Err(Error::input(format!(
            "{} labels for {} triangles",
            surface.labels.len(),
            input.len()
        )));
    }
    Ok(())
}

/// The tets that fill `fwn`'s surface at cell size `h`, before the boundary is labelled: the
/// uniform or graded lattice stuffed, or gmsh's mesh. A surface with open edge loops is meshed
/// on the uniform lattice (its thickness cannot be measured).
fn fill(
    fwn: &FastWindingNumber,
    h: f64,
    options: &MeshOptions,
    progress: &dyn Progress,
    timings: &mut BTreeMap<String, f64>,
    warnings: &mut Vec<String>,
) -> Result<Filled> {
    let index = fwn.index;
    let input = index.mesh;
    let mut grading = None;
    let mut grading_mode = options.grading;
    if grading_mode == Grading::On && options.mesher == MesherKind::Stuffing {
        // The thickness is measured by rays, which leave through holes: grade only a closed
        // surface.
        let holes = open_loop_boxes(index.mesh).len();
        if holes > 0 {
            warnings.push(format!(
                "the surface is not closed ({holes} open edge loops): meshed with a uniform \
                 lattice, as its thickness cannot be measured; repair it first for a graded one"
            ));
            grading_mode = Grading::Off;
        }
    }
    let (nodes, tets, faces, stuffing) = match (options.mesher, grading_mode) {
        (MesherKind::Stuffing, Grading::Off) => {
            let s = stuff(fwn, h, progress)?;
            (s.nodes, s.tets, s.faces, Some(s.stats))
        }
        (MesherKind::Stuffing, Grading::On) => {
            let h_min = options.min_cell_size.unwrap_or(h / 8.0);
            let (lattice, g) = graded_lattice(fwn, h, h_min, options, timings)?;
            let clock = Instant::now();
            let s = stuff_lattice(fwn, &lattice, progress)?;
            timings.insert("stuffing".to_string(), clock.elapsed().as_secs_f64());
            if g.under_resolved_fraction > UNDER_RESOLVED_WARNING {
                warnings.push(format!(
                    "{:.1}% of the surface ({:.4} square units) is thinner than two cells of the \
                     finest size {:.4} (the thinnest 0.5% is {:.4} across, at ({:.2}, {:.2}, \
                     {:.2})); use a smaller {MinCellSize} to resolve it",
                    100.0 * g.under_resolved_fraction,
                    g.under_resolved_area,
                    g.finest_cell,
                    g.thinnest,
                    g.thinnest_at[0],
                    g.thinnest_at[1],
                    g.thinnest_at[2]
                ));
            }
            grading = Some(g);
            (s.nodes, s.tets, s.faces, Some(s.stats))
        }
        (MesherKind::Gmsh, _) => {
            let m = super::gmsh_external::mesh_with_gmsh(input, h, progress)?;
            (m.nodes, m.tets, m.faces, None)
        }
    };
    Ok(Filled {
        nodes,
        tets,
        faces,
        stuffing,
        grading,
    })
}

/// The tets [`fill`] made, with the reports of the stuffing and grading that made them.
struct Filled {
    nodes: Vec<glam::DVec3>,
    tets: Vec<[u32; 4]>,
    faces: Vec<[u32; 3]>,
    stuffing: Option<StuffingStats>,
    grading: Option<GradingReport>,
}

/// The tet mesh of the filled volume with its boundary conformed to the attachment borders and
/// labelled from `surface`, the conforming's report and the boundary's largest distance from
/// the surface. Errors when an attachment asked for received no boundary face.
fn labelled_mesh(
    filled: (Vec<glam::DVec3>, Vec<[u32; 4]>, Vec<[u32; 3]>),
    surface: &LabelledSurface,
    index: &SurfaceIndex,
    h: f64,
    warnings: &mut Vec<String>,
) -> Result<(TetMesh, ConformReport, f64)> {
    let (mut nodes, mut tets, mut faces) = filled;
    let (mut labels, conform) = conform_boundary(&mut nodes, &mut tets, &mut faces, surface, index);
    let stuffed_distance = max_boundary_distance(&nodes, &faces, index);
    if conform.unresolved_edges > 0 {
        warnings.push(format!(
            "{} boundary edges still cross an attachment border or crease (their ends could not \
             move onto it without flattening a tet); use a smaller {CellSize}",
            conform.unresolved_edges
        ));
    }
    warnings.extend(ensure_labels_present(&nodes, &faces, &mut labels, surface));
    drop_stray_patches(&nodes, &faces, &mut labels, surface);
    check_labels(surface, &labels, h)?;
    let sheets = sheet_faces(&nodes, &faces, &labels, surface, index);
    let mut tet_mesh = TetMesh::with_labels(nodes, tets, faces, labels);
    for (name, of_sheet) in sheets {
        tet_mesh.set_face_group(&of_sheet, &name);
    }
    Ok((tet_mesh, conform, stuffed_distance))
}

/// The warning for tets outside the FE dihedral range.
fn poor_tets_warning(poor: &super::quality::PoorTets) -> String {
    let remedy = match poor.fold {
        // The surface's own angle, split among the tets that share the edge.
        Some(fold) if fold.angle_deg < 3.0 * super::quality::FE_MIN_DIHEDRAL_DEG => format!(
            "the worst sits on a fold of the surface of {:.1} degrees that {} tets share: the \
             surface's own angle, which no cell size widens (smooth or blunt it there)",
            fold.angle_deg, fold.tets
        ),
        _ => format!("a smaller {MinCellSize} or {CellSize} resolves the part they sit in"),
    };
    format!(
        "{} tets have a dihedral angle outside {}-{} degrees (the worst {:.2} degrees, at \
         ({:.2}, {:.2}, {:.2})): an FE solver may refuse them; {remedy}",
        poor.count,
        super::quality::FE_MIN_DIHEDRAL_DEG,
        super::quality::FE_MAX_DIHEDRAL_DEG,
        poor.worst_deg,
        poor.at.x,
        poor.at.y,
        poor.at.z
    )
}

/// The boundary faces on each internal sheet (`inside:NAME` groups of `surface`): the
/// attachment faces whose nearest input triangle is the sheet's. Empty without sheets.
/// O(f log n).
fn sheet_faces(
    nodes: &[glam::DVec3],
    faces: &[[u32; 3]],
    labels: &[crate::geom::Label],
    surface: &LabelledSurface,
    index: &SurfaceIndex,
) -> Vec<(String, Vec<usize>)> {
    use rayon::prelude::*;
    let groups = &surface.mesh.groups;
    if !groups
        .iter()
        .any(|g| crate::surface::sheet::is_sheet_group(g))
    {
        return Vec::new();
    }
    let group_of: Vec<Option<u32>> = (0..faces.len())
        .into_par_iter()
        .map(|f| {
            if labels[f] == crate::geom::Label::Free {
                return None;
            }
            let c = faces[f]
                .iter()
                .map(|&v| nodes[v as usize])
                .sum::<glam::DVec3>()
                / 3.0;
            let t = index.closest_point(c)?.triangle as usize;
            let g = surface.mesh.face_groups[t];
            let on_sheet = crate::surface::sheet::is_sheet_group(&groups[g as usize])
                && surface.labels[t] == labels[f];
            on_sheet.then_some(g)
        })
        .collect();
    (0..groups.len() as u32)
        .filter(|&g| crate::surface::sheet::is_sheet_group(&groups[g as usize]))
        .map(|g| {
            let of: Vec<usize> = (0..faces.len())
                .filter(|&f| group_of[f] == Some(g))
                .collect();
            (groups[g as usize].clone(), of)
        })
        .filter(|(_, of)| !of.is_empty())
        .collect()
}

/// `tet_mesh` refined `options.refine` times, its boundary midpoints projected onto `index`'s
/// surface, and the refinement's report (`None` without refinement).
fn refine_if_asked(
    tet_mesh: TetMesh,
    options: &MeshOptions,
    index: &SurfaceIndex,
    progress: &dyn Progress,
    timings: &mut BTreeMap<String, f64>,
    warnings: &mut Vec<String>,
) -> Result<(TetMesh, Option<RefineReport>)> {
    let mut tet_mesh = tet_mesh;
    let mut refine_report = None;
    if options.refine > 0 {
        let clock = Instant::now();
        let (refined, r) = refine(
            &tet_mesh,
            options.refine,
            Some(index),
            options.max_tets,
            progress,
        )?;
        timings.insert("refine".to_string(), clock.elapsed().as_secs_f64());
        if r.unprojected_midpoints > 0 {
            warnings.push(format!(
                "{} boundary midpoints were left off the surface: projecting them would have \
                 inverted or flattened a tet",
                r.unprojected_midpoints
            ));
        }
        tet_mesh = refined;
        refine_report = Some(r);
    }

    Ok((tet_mesh, refine_report))
}

/// The graded lattice over `index`'s surface: top cells of size `h`, refined by the local
/// thickness down to about `h_min` (a power-of-two fraction of `h`). Refuses lattices whose
/// tets would exceed `options.max_tets` several times over before building them.
fn graded_lattice(
    fwn: &FastWindingNumber,
    h: f64,
    h_min: f64,
    options: &MeshOptions,
    timings: &mut BTreeMap<String, f64>,
) -> Result<(GradedLattice, GradingReport)> {
    let index = fwn.index;
    let clock = Instant::now();
    let top = make_lattice(index.mesh.bounding_box(), h)?;
    let levels = if h_min < h {
        (h / h_min).log2().ceil().min(12.0) as u32
    } else {
        0
    };
    let mut octree = Octree::new(top.origin, h, top.n.map(|x| x as u32), levels)?;
    // A sheet inside the muscle (a cavity) is resolved across its own thickness too.
    let thickness: Vec<f64> = local_thickness(index)
        .into_iter()
        .zip(crate::surface::sheet::sheet_gaps(index))
        .map(|(t, gap)| t.min(gap))
        .collect();
    timings.insert("thickness".to_string(), clock.elapsed().as_secs_f64());
    let clock = Instant::now();
    refine_by_thickness(&mut octree, index, &thickness, options.cells_across);
    let leaves = octree.leaves();
    let limit = 2 * options.max_tets.max(1_000_000);
    if leaves.len().saturating_mul(12) > limit {
        return Err(Error::Limit(format!(
            "the graded lattice has {} cells (about {} lattice tets), above the limit of {limit}; \
             use a larger {MinCellSize} or {CellSize}, or fewer {CellsAcross}",
            leaves.len(),
            leaves.len() * 12
        )));
    }
    timings.insert("octree".to_string(), clock.elapsed().as_secs_f64());
    let clock = Instant::now();
    let touching = touching_leaves(&octree, &leaves, index, &open_loop_boxes(index.mesh));
    let report = grading_report(&octree, &leaves, index, &thickness, options.cells_across);
    timings.insert("band".to_string(), clock.elapsed().as_secs_f64());
    let clock = Instant::now();
    let counts = crate::surface::topology::EdgeMap::new(&index.mesh.triangles).counts();
    let closed = counts.boundary == 0 && counts.non_manifold == 0 && counts.inconsistent == 0;
    let keep = kept_leaves(&octree, &leaves, &touching, closed, |p| fwn.is_inside(p));
    let lattice = GradedLattice::new(&octree, &leaves, &touching, &keep);
    timings.insert("lattice".to_string(), clock.elapsed().as_secs_f64());
    Ok((lattice, report))
}

/// The enclosed volume used for size estimates: the surface's signed volume when plausible,
/// else half its bounding box.
fn volume_estimate(surface: &LabelledSurface) -> f64 {
    let bbox = surface.mesh.bounding_box();
    let e = bbox.extent();
    let box_volume = e.x * e.y * e.z;
    let v = surface.mesh.signed_volume().abs();
    if v > 0.0 && v <= box_volume {
        v
    } else {
        0.5 * box_volume
    }
}

/// The cell size from the options (see [`MeshOptions`]).
pub fn cell_size(surface: &LabelledSurface, options: &MeshOptions) -> Result<f64> {
    let longest = {
        let e = surface.mesh.bounding_box().extent();
        e.x.max(e.y).max(e.z)
    };
    if !(longest.is_finite() && longest > 0.0) {
        return Err(Error::input(
            "the surface is flat or degenerate (zero extent): nothing to mesh",
        ));
    }
    options.validate()?;
    let h = if let Some(h) = options.cell_size {
        h
    } else if let Some(n) = options.resolution {
        longest / n as f64
    } else {
        let target = options.target_tets.max(1) as f64;
        (12.0 * volume_estimate(surface) / target).cbrt()
    };
    Ok(h)
}

/// Refuses sizes whose estimated tet count (12 per lattice cube inside, 8 per refinement)
/// or lattice exceeds the limit, before anything is allocated.
fn check_size(surface: &LabelledSurface, options: &MeshOptions, h: f64) -> Result<()> {
    let v = volume_estimate(surface);
    let estimate = 12.0 * v / (h * h * h) * 8f64.powi(options.refine.min(20) as i32);
    if estimate > options.max_tets as f64 {
        return Err(Error::Limit(format!(
            "cell size {h:.4} with {Refine} {} would give about {estimate:.3e} tets, above the \
             limit of {}; use a larger {CellSize}, a lower {Resolution} or {Refine}",
            options.refine, options.max_tets
        )));
    }
    let e = surface.mesh.bounding_box().extent();
    let cells = (e.x / h + 5.0) * (e.y / h + 5.0) * (e.z / h + 5.0);
    let max_cells = (options.max_tets as f64).max(1e6) * 2.0;
    if cells > max_cells {
        return Err(Error::Limit(format!(
            "cell size {h:.4} needs a lattice of about {cells:.3e} cells, above the limit of \
             {max_cells:.3e}; use a larger {CellSize} or a lower {Resolution}"
        )));
    }
    Ok(())
}

/// Every attachment label of the input must reach at least one boundary face.
fn check_labels(surface: &LabelledSurface, labels: &[Label], h: f64) -> Result<()> {
    for (label, name) in [(Label::Origin, "origin"), (Label::Insertion, "insertion")] {
        let asked = surface.count(label);
        if asked > 0 && !labels.contains(&label) {
            return Err(Error::input(format!(
                "the {name} attachment ({asked} surface triangles) received no boundary face of \
                 the tet mesh at cell size {h:.4}; use a smaller {CellSize} or a larger \
                 attachment"
            )));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_quality_warning_names_a_sharp_fold_of_the_surface_and_else_the_cell_size() {
        use crate::volume::quality::{Fold, PoorTets};
        let mut poor = PoorTets {
            count: 3,
            worst_deg: 9.95,
            at: glam::DVec3::new(1.0, 2.0, 3.0),
            fold: Some(Fold {
                angle_deg: 20.0,
                tets: 2,
            }),
        };
        let w = poor_tets_warning(&poor);
        assert!(w.starts_with("3 tets have a dihedral angle outside 10-170 degrees (the worst 9.95 degrees, at (1.00, 2.00, 3.00))"), "{w}");
        assert!(
            w.contains("a fold of the surface of 20.0 degrees that 2 tets share"),
            "{w}"
        );
        assert!(!w.contains("cell_size"), "{w}");
        // A blunt fold (or none) is the cell size's to mend.
        poor.fold = Some(Fold {
            angle_deg: 90.0,
            tets: 3,
        });
        assert!(poor_tets_warning(&poor).contains("a smaller"), "{w}");
        poor.fold = None;
        assert!(poor_tets_warning(&poor).contains("a smaller"), "{w}");
    }

    #[test]
    fn dropping_a_large_piece_is_said_to_be_part_of_the_muscle() {
        let s = StuffingStats {
            dropped_components: 2,
            dropped_tets: 255_096,
            ..StuffingStats::default()
        };
        let w = stuffing_warnings(&s, 257_627);
        assert!(
            w[0].contains("50% of all") && w[0].contains("`mesh.min_cell_size`"),
            "{w:?}"
        );
        let specks = StuffingStats {
            dropped_components: 7,
            dropped_tets: 428,
            ..StuffingStats::default()
        };
        assert_eq!(
            stuffing_warnings(&specks, 39_877),
            ["dropped 7 small disconnected pieces (428 lattice tets) outside the main volume"]
        );
    }
    use crate::progress::Silent;
    use crate::surface::{label_surface, AttachmentSpec, TriMesh};
    use crate::test_shapes::{capped_cylinder, icosphere, jitter, soup, spindle, torus};
    use crate::volume::stuffing::tests::assert_valid;
    use glam::DVec3;

    fn labelled(m: &TriMesh, origin: &str, insertion: &str) -> LabelledSurface {
        let o: AttachmentSpec = origin.parse().unwrap();
        let i: AttachmentSpec = insertion.parse().unwrap();
        label_surface(m, &[o], &[i]).unwrap().0
    }

    fn free(m: &TriMesh) -> LabelledSurface {
        LabelledSurface {
            mesh: m.clone(),
            labels: vec![Label::Free; m.len()],
        }
    }

    fn small(target: usize) -> MeshOptions {
        MeshOptions {
            target_tets: target,
            ..Default::default()
        }
    }

    /// Valid, bounded dihedrals, volume within `tol` of `reference`.
    fn check(m: &TetMesh, r: &MeshReport, reference: f64, tol: f64) {
        m.validate().unwrap();
        assert_eq!(r.non_manifold_boundary_edges, 0);
        assert_valid(&m.nodes, &m.tets, &m.faces);
        assert!(
            r.min_dihedral_deg > 10.0 && r.max_dihedral_deg < 165.0,
            "dihedrals {} – {} (smoothing {:?}, conform {:?})",
            r.min_dihedral_deg,
            r.max_dihedral_deg,
            r.stuffing.as_ref().map(|s| &s.smoothing),
            r.conform
        );
        let rel = (r.volume - reference).abs() / reference;
        assert!(rel < tol, "volume {} vs {reference}: {rel}", r.volume);
    }

    #[test]
    fn cylinder_mesh_is_valid_labelled_and_within_one_percent() {
        let c = capped_cylinder(10.0, 60.0, 96, 24);
        let s = labelled(&c, "top", "bottom");
        let (m, r) = mesh(&s, &small(40_000), &Silent).unwrap();
        check(&m, &r, c.signed_volume(), 0.01);
        assert!(r.faces.origin > 0 && r.faces.insertion > 0 && r.faces.free > 0);
        // Origin faces lie on the top cap, insertion faces on the bottom.
        for (f, l) in m.faces.iter().zip(&m.face_label) {
            let z = f.iter().map(|&n| m.nodes[n as usize].z).sum::<f64>() / 3.0;
            match l {
                Label::Origin => assert!(z > 59.0, "{z}"),
                Label::Insertion => assert!(z < 1.0, "{z}"),
                Label::Free => {}
            }
        }
        // The caps' areas are covered nearly completely.
        let area = |l: Label| -> f64 {
            m.faces
                .iter()
                .zip(&m.face_label)
                .filter(|(_, x)| **x == l)
                .map(|(f, _)| {
                    let [a, b, c] = f.map(|n| m.nodes[n as usize]);
                    crate::geom::triangle::area(a, b, c)
                })
                .sum()
        };
        let cap = std::f64::consts::PI * 100.0;
        assert!((area(Label::Origin) / cap - 1.0).abs() < 0.1);
        assert!(
            r.max_boundary_distance < 1e-6 * 60.0,
            "{}",
            r.max_boundary_distance
        );
        let json = serde_json::to_value(&r).unwrap();
        for key in [
            "nodes",
            "tets",
            "min_dihedral_deg",
            "max_dihedral_deg",
            "volume",
            "surface_volume",
            "max_boundary_distance",
        ] {
            assert!(json.get(key).is_some(), "{key}");
        }
    }

    #[test]
    fn torus_and_sphere_meshes_are_valid_within_one_percent() {
        let t = torus(20.0, 6.0, 96, 48);
        let (m, r) = mesh(&free(&t), &small(30_000), &Silent).unwrap();
        check(&m, &r, t.signed_volume(), 0.01);
        let s = icosphere(DVec3::new(3.0, 1.0, -2.0), 10.0, 4);
        let (m, r) = mesh(&free(&s), &small(20_000), &Silent).unwrap();
        check(&m, &r, s.signed_volume(), 0.01);
    }

    #[test]
    fn soup_with_small_holes_meshes_like_the_closed_surface() {
        let c = capped_cylinder(10.0, 60.0, 96, 24);
        let holes = soup(&c, |t| t % 211 == 17);
        assert!(holes.len() < c.len());
        let s = labelled(&holes, "top", "bottom");
        let (m, r) = mesh(&s, &small(30_000), &Silent).unwrap();
        check(&m, &r, c.signed_volume(), 0.01);
        assert!(r.faces.origin > 0 && r.faces.insertion > 0);
    }

    #[test]
    fn noisy_spindle_meshes_valid_within_one_percent_of_the_clean_volume() {
        let clean = spindle(250.0, 40.0, 64, 60);
        let noisy = jitter(&clean, 0.5, 9);
        let (m, r) = mesh(&labelled(&noisy, "auto", "auto"), &small(40_000), &Silent).unwrap();
        check(&m, &r, clean.signed_volume(), 0.01);
        assert!(r.faces.origin > 0 && r.faces.insertion > 0);
    }

    #[test]
    fn overlapping_soup_meshes_its_union() {
        // Two unwelded spheres overlapping: the winding number is 2 in the lens, still inside.
        let mut two = soup(&icosphere(DVec3::ZERO, 10.0, 4), |_| false);
        two.append(&soup(
            &icosphere(DVec3::new(10.0, 0.0, 0.0), 10.0, 4),
            |_| false,
        ));
        let (m, r) = mesh(&free(&two), &small(30_000), &Silent).unwrap();
        // Union of two unit-radius-10 balls at distance 10: 2V - lens, lens = 5π r³/12.
        let ball = 4.0 / 3.0 * std::f64::consts::PI * 1000.0;
        let union = 2.0 * ball - 5.0 * std::f64::consts::PI * 1000.0 / 12.0;
        check(&m, &r, union, 0.02);
        assert_eq!(r.stuffing.as_ref().unwrap().dropped_components, 0);
    }

    #[test]
    fn resolution_sets_the_cell_size_and_absurd_sizes_are_refused() {
        let c = capped_cylinder(10.0, 60.0, 48, 12);
        let s = free(&c);
        let o = MeshOptions {
            resolution: Some(30),
            ..Default::default()
        };
        assert!((cell_size(&s, &o).unwrap() - 2.0).abs() < 1e-12);
        let o = MeshOptions {
            cell_size: Some(0.001),
            ..Default::default()
        };
        let e = mesh(&s, &o, &Silent).unwrap_err();
        assert!(matches!(e, Error::Limit(_)), "{e}");
        assert!(e.to_string().contains("`mesh.cell_size`"), "{e}");
        let empty = free(&TriMesh::default());
        assert!(mesh(&empty, &MeshOptions::default(), &Silent).is_err());
    }

    #[test]
    fn coarse_spindle_refines_three_times_with_both_attachments() {
        let s = spindle(250.0, 40.0, 48, 40);
        let l = labelled(&s, "auto", "auto");
        let base = MeshOptions {
            resolution: Some(16),
            ..Default::default()
        };
        let (m0, r0) = mesh(&l, &base, &Silent).unwrap();
        let o = MeshOptions { refine: 3, ..base };
        let (m3, r3) = mesh(&l, &o, &Silent).unwrap();
        assert_eq!(m3.tets.len(), 512 * m0.tets.len());
        assert_valid(&m3.nodes, &m3.tets, &m3.faces);
        assert_eq!(r3.quality.inverted_tets, 0);
        assert!(
            r0.faces.origin > 0 && r0.faces.insertion > 0,
            "{:?}",
            r0.faces
        );
        assert_eq!(r3.faces.origin, 64 * r0.faces.origin);
        let refine = r3.refine.unwrap();
        assert!(refine.projected_midpoints > 0);
        // Refinement with projection brings the volume closer to the surface's.
        let err = |v: f64| (v - s.signed_volume()).abs();
        assert!(
            err(r3.volume) < err(r0.volume),
            "{} {}",
            r3.volume,
            r0.volume
        );
    }

    #[test]
    fn refinement_multiplies_tets_and_projects_onto_the_surface() {
        let s = icosphere(DVec3::ZERO, 10.0, 4);
        let base = MeshOptions {
            resolution: Some(8),
            ..Default::default()
        };
        let (m0, _) = mesh(&free(&s), &base, &Silent).unwrap();
        let o = MeshOptions { refine: 2, ..base };
        let (m2, r2) = mesh(&free(&s), &o, &Silent).unwrap();
        assert_eq!(m2.tets.len(), 64 * m0.tets.len());
        assert_valid(&m2.nodes, &m2.tets, &m2.faces);
        assert!(
            r2.max_boundary_distance < 1e-9,
            "{}",
            r2.max_boundary_distance
        );
        let rel = (r2.volume - s.signed_volume()).abs() / s.signed_volume();
        assert!(rel < 0.01, "{rel}");
    }
}
