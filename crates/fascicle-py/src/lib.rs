//! The native half of the Python package `fascicle` (`fascicle._native`): thin PyO3 bindings
//! that convert arrays and options and call the library's stages. No algorithm lives here.
//!
//! - Arrays cross as little-endian bytes (float64 points, int64 indices); the Python half
//!   (`python/fascicle/__init__.py`) turns them into numpy arrays, so the wheel needs numpy only
//!   at run time and one abi3 wheel serves every CPython from 3.9.
//! - Options are the library's settings ([`fascicle::settings`]): the Python half passes its
//!   keyword arguments as a JSON object, deserialised into the settings of the stage, so the
//!   names and defaults are those of the command line's flags and TOML keys, and errors name
//!   the keyword ([`fascicle::settings::keyword`]).
//! - Long work runs on a worker thread while the calling thread, without the GIL, waits in
//!   short slices: between them it checks for signals (Ctrl-C raises `KeyboardInterrupt` and
//!   cancels the work) and calls the progress callback. Errors become `FascicleError` (a
//!   `ValueError`) with the library's message, options named as Python's keywords.

mod arrays;
mod work;

use arrays::*;
use work::interruptible;

use std::collections::HashMap;
use std::fmt::Display;
use std::path::PathBuf;

use fascicle::field::solve as solve_field;
use fascicle::pipeline::{self, Computed, InputInfo};
use fascicle::settings::tendon_options;
use fascicle::settings::{
    from_json_object, keyword, name_options, AttachSettings, MeshSettings, RepairSettings,
    RunSettings, SolveSettings, TraceSettings,
};
use fascicle::surface::attach::AttachmentSpec;
use fascicle::surface::label_surface_with;
use fascicle::surface::phantom::{phantom as make_phantom, PhantomKind, PhantomOptions};
use fascicle::surface::Label;
use fascicle::surface::{inspect_with_auto as inspect_surface, prepare_surface};
use fascicle::trace::metrics::{fascicle_metrics_with_belly, MetricsOptions};
use fascicle::trace::tendon::tendon_and_belly;
use fascicle::trace::trace as trace_field;
use fascicle::volume::mesh as volume_mesh;
use fascicle::volume::msh::{read_msh_file, relabel};
use fascicle::volume::topology::boundary_faces;
use fascicle::{Fascicles, Field, TetMesh, TriMesh};
use glam::DVec3;
use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyBytes;
use serde::{Deserialize, Serialize};

create_exception!(
    _native,
    FascicleError,
    PyValueError,
    "An error of fascicle, with the message the command line prints."
);

/// An error the bindings word themselves as a `FascicleError`.
fn fail(e: impl Display) -> PyErr {
    FascicleError::new_err(format!("{e:#}"))
}

/// A library error as a `FascicleError`: its message with every option named as the Python
/// keyword that sets it.
fn lib_fail(e: fascicle::Error) -> PyErr {
    let text = name_options(&e.to_string(), |o| {
        keyword(o)
            .or_else(|| compare_keyword(o))
            .map(str::to_string)
    });
    FascicleError::new_err(text)
}

/// The keyword of `fascicle.compare` that sets `option`, if one does.
fn compare_keyword(option: fascicle::options::OptionName) -> Option<&'static str> {
    use fascicle::options::OptionName as O;
    match option {
        O::DtiConvention => Some("dti_convention"),
        O::DtiFrame => Some("dti_frame"),
        O::MinFa => Some("min_fa"),
        _ => None,
    }
}

/// The settings `T` from the keyword arguments the Python half passed as a JSON object.
fn settings<T>(options: &str) -> PyResult<T>
where
    T: Default + Serialize + for<'de> Deserialize<'de>,
{
    from_json_object(options).map_err(lib_fail)
}

// ---------------------------------------------------------------------------------------------
// Surfaces

/// A triangle surface held by the library (the Python `Surface` wraps it).
#[pyclass(module = "fascicle._native", frozen)]
struct NativeSurface {
    mesh: TriMesh,
    /// Where it came from (a path, `phantom:NAME` or `arrays`).
    source: String,
    format: String,
}

#[pymethods]
impl NativeSurface {
    /// A surface from little-endian float64 vertices (3 per vertex), int64 triangles (3 each)
    /// and optionally int64 face groups (one per triangle) with their names.
    #[new]
    #[pyo3(signature = (vertices, triangles, face_groups=None, groups=None))]
    fn new(
        vertices: &[u8],
        triangles: &[u8],
        face_groups: Option<&[u8]>,
        groups: Option<Vec<String>>,
    ) -> PyResult<Self> {
        let coords = f64s(vertices);
        let vertex_count = coords.len() / 3;
        let vertices: Vec<DVec3> = coords
            .chunks_exact(3)
            .map(|c| DVec3::new(c[0], c[1], c[2]))
            .collect();
        let indices = i64s(triangles);
        let mut tris = Vec::with_capacity(indices.len() / 3);
        for (i, t) in indices.chunks_exact(3).enumerate() {
            let mut tri = [0u32; 3];
            for (k, &v) in t.iter().enumerate() {
                if v < 0 || v as u64 >= vertex_count as u64 {
                    return Err(fail(format!(
                        "surface: triangle {i} refers to vertex {v} but there are {vertex_count} vertices"
                    )));
                }
                tri[k] = v as u32;
            }
            tris.push(tri);
        }
        let mut mesh = TriMesh::new(vertices, tris);
        if let Some(fg) = face_groups {
            let names = groups.unwrap_or_default();
            let fg: Vec<i64> = i64s(fg);
            if fg.len() != mesh.len() {
                return Err(fail(format!(
                    "surface: {} face groups for {} triangles",
                    fg.len(),
                    mesh.len()
                )));
            }
            if let Some(g) = fg.iter().find(|&&g| g < 0 || g as usize >= names.len()) {
                return Err(fail(format!(
                    "surface: face group {g} has no name ({} names)",
                    names.len()
                )));
            }
            mesh.face_groups = fg.iter().map(|&g| g as u32).collect();
            mesh.groups = names;
        }
        mesh.validate().map_err(|e| fail(format!("surface: {e}")))?;
        Ok(NativeSurface {
            mesh,
            source: "arrays".to_string(),
            format: "arrays".to_string(),
        })
    }

    /// Vertices as little-endian float64 bytes, 3 per vertex.
    fn vertices<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        points_bytes(py, &self.mesh.vertices)
    }

    /// Triangles as little-endian int64 bytes, 3 per triangle.
    fn triangles<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        index_bytes(
            py,
            self.mesh.triangles.iter().flatten().map(|&v| u64::from(v)),
        )
    }

    /// Face groups as little-endian int64 bytes, one per triangle.
    fn face_groups<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        index_bytes(py, self.mesh.face_groups.iter().map(|&g| u64::from(g)))
    }

    /// The face groups' names.
    fn group_names(&self) -> Vec<String> {
        self.mesh.groups.clone()
    }

    #[getter]
    fn source(&self) -> String {
        self.source.clone()
    }

    /// The `inspect --json` report as JSON text.
    fn inspect_json(&self, py: Python<'_>) -> PyResult<String> {
        let mesh = &self.mesh;
        let report = interruptible(py, None, |p| inspect_surface(mesh, p))?;
        serde_json::to_string(&report).map_err(fail)
    }

    /// The repaired surface (the repair settings as a JSON object) and the repair report as
    /// JSON.
    fn repair(&self, py: Python<'_>, options: &str) -> PyResult<(NativeSurface, String)> {
        let (options, cuts) = settings::<RepairSettings>(options)?
            .options()
            .map_err(lib_fail)?;
        let mesh = &self.mesh;
        let (repaired, report) = interruptible(py, None, |p| {
            prepare_surface(mesh, Some(&options), &cuts, p)
        })?;
        let json = serde_json::to_string(&report).map_err(fail)?;
        Ok((
            NativeSurface {
                mesh: repaired,
                source: self.source.clone(),
                format: self.format.clone(),
            },
            json,
        ))
    }
}

/// Reads a surface file (STL, OBJ, PLY, VTK, VTP or a Gmsh MSH triangle surface).
#[pyfunction]
fn read_surface(py: Python<'_>, path: PathBuf) -> PyResult<NativeSurface> {
    let p = path.clone();
    let mesh = interruptible(py, None, move |_| fascicle::surface::read_surface(&p))?;
    Ok(NativeSurface {
        mesh,
        source: path.display().to_string(),
        format: "file".to_string(),
    })
}

/// A built-in phantom muscle surface.
#[pyfunction]
#[pyo3(signature = (name, resolution=None))]
fn phantom(name: &str, resolution: Option<usize>) -> PyResult<NativeSurface> {
    let kind: PhantomKind = name.parse().map_err(fail)?;
    let mut options = PhantomOptions::default();
    if let Some(r) = resolution {
        options.resolution = r;
    }
    let mesh = make_phantom(kind, &options).map_err(fail)?;
    Ok(NativeSurface {
        mesh,
        source: format!("phantom:{}", kind.name()),
        format: "phantom".to_string(),
    })
}

// ---------------------------------------------------------------------------------------------
// The stages one by one

/// The settings of `mesh`: where the attachments are, and the mesh size.
#[derive(Debug, Default, Serialize, Deserialize)]
#[serde(default)]
struct MeshCall {
    #[serde(flatten)]
    attach: AttachSettings,
    #[serde(flatten)]
    mesh: MeshSettings,
}

/// A tetrahedral mesh with labelled boundary faces (the Python `Mesh` of the stages).
#[pyclass(module = "fascicle._native", frozen)]
struct NativeMesh {
    mesh: TetMesh,
    /// The mesher's report as JSON (null for a mesh read or given).
    report: String,
}

#[pymethods]
impl NativeMesh {
    fn mesh_arrays<'py>(&self, py: Python<'py>) -> Arrays<'py, 4> {
        mesh_arrays(py, &self.mesh)
    }

    fn report_json(&self) -> String {
        self.report.clone()
    }
}

/// Meshes a surface between its attachments (attachment and mesh settings as a JSON object).
#[pyfunction]
#[pyo3(signature = (surface, options, progress=None))]
fn mesh(
    py: Python<'_>,
    surface: &NativeSurface,
    options: &str,
    progress: Option<&Bound<'_, PyAny>>,
) -> PyResult<NativeMesh> {
    let call = settings::<MeshCall>(options)?;
    let (origin, insertion) = call.attach.specs().map_err(lib_fail)?;
    let attach_options = call.attach.options().map_err(lib_fail)?;
    let options = call.mesh.options().map_err(lib_fail)?;
    let surface = &surface.mesh;
    let (mesh, report) = interruptible(py, progress, |p| {
        let (labelled, _) = label_surface_with(surface, &origin, &insertion, &attach_options)?;
        volume_mesh(&labelled, &options, p)
    })?;
    Ok(NativeMesh {
        mesh,
        report: serde_json::to_string(&report).map_err(fail)?,
    })
}

/// Reads a Gmsh MSH tetrahedral mesh (physical surfaces named Origin and Insertion, or
/// relabelled by `group:` specs).
#[pyfunction]
#[pyo3(signature = (path, origin, insertion))]
fn read_mesh(
    py: Python<'_>,
    path: PathBuf,
    origin: Vec<String>,
    insertion: Vec<String>,
) -> PyResult<NativeMesh> {
    let specs = |v: &[String]| -> PyResult<Vec<AttachmentSpec>> {
        v.iter()
            .map(|s| s.parse::<AttachmentSpec>().map_err(fail))
            .collect()
    };
    let (origin, insertion) = (specs(&origin)?, specs(&insertion)?);
    let mesh = interruptible(py, None, move |_| {
        let (mut mesh, _) = read_msh_file(&path)?;
        if !origin.is_empty() || !insertion.is_empty() {
            relabel(&mut mesh, &origin, &insertion)?;
        }
        Ok(mesh)
    })?;
    Ok(NativeMesh {
        mesh,
        report: "null".to_string(),
    })
}

/// A mesh from arrays: nodes (3 floats each), tets (4 indices each; either orientation), and
/// the boundary triangles of the origin and of the insertion (3 indices each, any order).
#[pyfunction]
fn mesh_from_arrays(
    nodes: &[u8],
    tets: &[u8],
    origin_faces: &[u8],
    insertion_faces: &[u8],
) -> PyResult<NativeMesh> {
    let nodes: Vec<DVec3> = f64s(nodes)
        .chunks_exact(3)
        .map(|c| DVec3::new(c[0], c[1], c[2]))
        .collect();
    if let Some(i) = nodes.iter().position(|p| !p.is_finite()) {
        return Err(fail(format!("mesh: node {i} has a non-finite coordinate")));
    }
    let index = |what: &str, i: usize, v: i64| -> PyResult<u32> {
        if v < 0 || v as u64 >= nodes.len() as u64 {
            Err(fail(format!(
                "mesh: {what} {i} refers to node {v} but there are {} nodes",
                nodes.len()
            )))
        } else {
            Ok(v as u32)
        }
    };
    let mut tet_list = Vec::new();
    for (i, t) in i64s(tets).chunks_exact(4).enumerate() {
        let mut tet = [0u32; 4];
        for k in 0..4 {
            tet[k] = index("tet", i, t[k])?;
        }
        let [a, b, c, d] = tet.map(|v| nodes[v as usize]);
        let volume = (b - a).cross(c - a).dot(d - a);
        if volume.is_nan() || volume == 0.0 {
            return Err(fail(format!("mesh: tet {i} has zero volume")));
        }
        if volume < 0.0 {
            tet.swap(2, 3);
        }
        tet_list.push(tet);
    }
    if tet_list.is_empty() {
        return Err(fail("mesh: no tets"));
    }
    let key = |f: [u32; 3]| {
        let mut k = f;
        k.sort_unstable();
        k
    };
    let mut labels: HashMap<[u32; 3], Label> = HashMap::new();
    for (what, bytes, label) in [
        ("origin face", origin_faces, Label::Origin),
        ("insertion face", insertion_faces, Label::Insertion),
    ] {
        for (i, f) in i64s(bytes).chunks_exact(3).enumerate() {
            let face = [
                index(what, i, f[0])?,
                index(what, i, f[1])?,
                index(what, i, f[2])?,
            ];
            labels.insert(key(face), label);
        }
    }
    let boundary = boundary_faces(&tet_list);
    let (faces, face_label): (Vec<[u32; 3]>, Vec<Label>) = boundary
        .iter()
        .map(|&(f, _)| (f, labels.get(&key(f)).copied().unwrap_or(Label::Free)))
        .unzip();
    for (side, label) in [("origin", Label::Origin), ("insertion", Label::Insertion)] {
        let given = labels.values().filter(|&&l| l == label).count();
        let found = face_label.iter().filter(|&&l| l == label).count();
        if found < given {
            return Err(fail(format!(
                "mesh: {} of the {given} {side} faces are not boundary faces of the tets",
                given - found
            )));
        }
    }
    let mesh = TetMesh::with_labels(nodes, tet_list, faces, face_label);
    mesh.validate().map_err(|e| fail(format!("mesh: {e}")))?;
    Ok(NativeMesh {
        mesh,
        report: "null".to_string(),
    })
}

/// A solved field (the Python `Field`).
#[pyclass(module = "fascicle._native", frozen)]
struct NativeField {
    field: Field,
    report: String,
}

#[pymethods]
impl NativeField {
    fn mesh_arrays<'py>(&self, py: Python<'py>) -> Arrays<'py, 4> {
        mesh_arrays(py, &self.field.mesh)
    }

    fn field_arrays<'py>(&self, py: Python<'py>) -> Arrays<'py, 4> {
        field_arrays(py, &self.field)
    }

    fn report_json(&self) -> String {
        self.report.clone()
    }
}

/// Solves Laplace's equation on a mesh (solve settings as a JSON object).
#[pyfunction]
#[pyo3(signature = (mesh, options, progress=None))]
fn solve(
    py: Python<'_>,
    mesh: &NativeMesh,
    options: &str,
    progress: Option<&Bound<'_, PyAny>>,
) -> PyResult<NativeField> {
    let options = settings::<SolveSettings>(options)?
        .options()
        .map_err(lib_fail)?;
    let tets = mesh.mesh.clone();
    let (field, report) = interruptible(py, progress, move |p| solve_field(tets, &options, p))?;
    Ok(NativeField {
        field,
        report: serde_json::to_string(&report).map_err(fail)?,
    })
}

/// Traced fascicles and their metrics (the Python `Traced`).
#[pyclass(module = "fascicle._native", frozen)]
struct NativeTraced {
    fascicles: Fascicles,
    metrics: String,
    report: String,
    /// What tendon and belly were found (`null` with `tendon="off"`).
    tendon: String,
}

#[pymethods]
impl NativeTraced {
    fn fascicle_arrays<'py>(&self, py: Python<'py>) -> FascicleArrays<'py> {
        fascicle_arrays(py, &self.fascicles)
    }

    fn metrics_json(&self) -> String {
        self.metrics.clone()
    }

    fn report_json(&self) -> String {
        self.report.clone()
    }

    fn tendon_json(&self) -> String {
        self.tendon.clone()
    }
}

/// The settings of `trace`: the trace stage's, and how tendon is told from belly (`tendon`:
/// `auto`, `off` or the tendon's regions; `None` is the default, `auto`).
#[derive(Debug, Default, Serialize, Deserialize)]
#[serde(default)]
struct TraceCall {
    #[serde(flatten)]
    trace: TraceSettings,
    tendon: Option<String>,
    tendon_fraction: Option<f64>,
}

/// Traces the fascicles of a field and measures them (trace settings and `tendon`,
/// `tendon_fraction` as a JSON object): tendon and belly as `fascicle trace` tells them.
#[pyfunction]
#[pyo3(signature = (field, options, progress=None))]
fn trace(
    py: Python<'_>,
    field: &NativeField,
    options: &str,
    progress: Option<&Bound<'_, PyAny>>,
) -> PyResult<NativeTraced> {
    let call = settings::<TraceCall>(options)?;
    let (tendon_options, given) =
        tendon_options(call.tendon.as_deref(), call.tendon_fraction).map_err(lib_fail)?;
    let options = call.trace.options().map_err(lib_fail)?;
    let field = &field.field;
    let (fascicles, report, metrics, tendon) = interruptible(py, progress, |p| {
        let (fascicles, mut report) = trace_field(field, &options, p)?;
        let (tendon, belly) = match &tendon_options {
            Some(o) => {
                let (t, belly, notes) = tendon_and_belly(field, &fascicles, o, &given)?;
                // A given tendon's notes (none of its tets in the muscle) are the trace's.
                report.warnings.extend(notes);
                (Some(t.report), Some(belly))
            }
            None => (None, None),
        };
        let measured = belly
            .as_ref()
            .zip(tendon.as_ref().map(|t| t.belly_volume_mm3));
        let metrics =
            fascicle_metrics_with_belly(&fascicles, field, &MetricsOptions::default(), measured)?;
        Ok((fascicles, report, metrics, tendon))
    })?;
    Ok(NativeTraced {
        fascicles,
        metrics: serde_json::to_string(&metrics).map_err(fail)?,
        report: serde_json::to_string(&report).map_err(fail)?,
        tendon: serde_json::to_string(&tendon).map_err(fail)?,
    })
}

// ---------------------------------------------------------------------------------------------
// Runs

/// Everything a run computed (the Python `Result` wraps it).
#[pyclass(module = "fascicle._native", frozen)]
struct NativeResult {
    computed: Computed,
}

#[pymethods]
impl NativeResult {
    /// The report (report.json without the outputs) as JSON text.
    fn report_json(&self) -> String {
        self.computed.report.to_json()
    }

    /// The metrics as JSON text.
    fn metrics_json(&self) -> PyResult<String> {
        serde_json::to_string(&self.computed.report.fascicles).map_err(fail)
    }

    /// The mesh's nodes, tets, boundary faces and labels as bytes ([`mesh_arrays`]).
    fn mesh_arrays<'py>(&self, py: Python<'py>) -> Arrays<'py, 4> {
        mesh_arrays(py, &self.computed.field.mesh)
    }

    /// Potential, gradient, cell gradient and fiber as bytes ([`field_arrays`]).
    fn field_arrays<'py>(&self, py: Python<'py>) -> Arrays<'py, 4> {
        field_arrays(py, &self.computed.field)
    }

    /// The fascicles as bytes ([`fascicle_arrays`]).
    fn fascicle_arrays<'py>(&self, py: Python<'py>) -> FascicleArrays<'py> {
        fascicle_arrays(py, &self.computed.fascicles)
    }

    /// Writes the run's outputs into `outdir` (complete or not at all); returns report.json's
    /// text.
    #[pyo3(signature = (outdir, force=false))]
    fn write(&self, py: Python<'_>, outdir: PathBuf, force: bool) -> PyResult<String> {
        let computed = &self.computed;
        let (report, _) =
            interruptible(py, None, |p| pipeline::write(computed, &outdir, force, p))?;
        Ok(report.to_json())
    }
}

/// Runs the chain on a surface (or, when `surface` is None, on the surface file at `path`) with
/// the run settings given as a JSON object; `call` is the Python call, as report.json's
/// command line.
#[pyfunction]
#[pyo3(signature = (surface, path, options, call, progress=None))]
fn run(
    py: Python<'_>,
    surface: Option<&NativeSurface>,
    path: Option<PathBuf>,
    options: &str,
    call: String,
    progress: Option<&Bound<'_, PyAny>>,
) -> PyResult<NativeResult> {
    let run_settings = settings::<RunSettings>(options)?;
    let config = run_settings.config().map_err(lib_fail)?;
    let scale = run_settings.scale().map_err(lib_fail)?;
    let command_line = vec![call];
    let (mesh, info) = match (surface, path) {
        (Some(s), _) => {
            let mut mesh = s.mesh.clone();
            if scale != 1.0 {
                mesh.scale(scale);
            }
            let info = InputInfo::of(
                &mesh,
                s.source.clone(),
                s.format.clone(),
                scale,
                command_line,
            );
            (mesh, info)
        }
        (None, Some(path)) => interruptible(py, None, move |_| {
            pipeline::read_input(&path, scale, command_line)
        })?,
        (None, None) => return Err(fail("run: give a surface or a path")),
    };
    let computed = interruptible(py, progress, |p| pipeline::compute(&mesh, info, &config, p))?;
    Ok(NativeResult { computed })
}

/// The default settings of `run` as a JSON object (what each keyword means when not given).
#[pyfunction]
fn run_defaults() -> PyResult<String> {
    serde_json::to_string(&RunSettings::default()).map_err(fail)
}

/// The library's version.
#[pyfunction]
fn version() -> &'static str {
    fascicle::VERSION
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("FascicleError", m.py().get_type::<FascicleError>())?;
    m.add_class::<NativeSurface>()?;
    m.add_class::<NativeResult>()?;
    m.add_function(wrap_pyfunction!(read_surface, m)?)?;
    m.add_function(wrap_pyfunction!(phantom, m)?)?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(run_defaults, m)?)?;
    m.add_class::<NativeMesh>()?;
    m.add_class::<NativeField>()?;
    m.add_class::<NativeTraced>()?;
    m.add_function(wrap_pyfunction!(mesh, m)?)?;
    m.add_function(wrap_pyfunction!(read_mesh, m)?)?;
    m.add_function(wrap_pyfunction!(mesh_from_arrays, m)?)?;
    m.add_function(wrap_pyfunction!(solve, m)?)?;
    m.add_function(wrap_pyfunction!(trace, m)?)?;
    m.add_function(wrap_pyfunction!(version, m)?)?;
    m.add_function(wrap_pyfunction!(read_tracts, m)?)?;
    m.add_function(wrap_pyfunction!(compare, m)?)?;
    m.add_function(wrap_pyfunction!(compare_volume, m)?)?;
    m.add_function(wrap_pyfunction!(is_dti_volume, m)?)?;
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Tracts and comparison

/// Reads a tract file (.tck, .trk, .mat, .vtk, .vtp): (points as f64 bytes, each tract's end
/// index as u64 bytes).
#[pyfunction]
fn read_tracts<'py>(
    py: Python<'py>,
    path: PathBuf,
) -> PyResult<(Bound<'py, PyBytes>, Bound<'py, PyBytes>)> {
    let tracts = fascicle::tracts::read_tracts(&path).map_err(lib_fail)?;
    Ok((
        points_bytes(py, &tracts.points),
        index_bytes(py, tracts.ends.iter().map(|&e| e as u64)),
    ))
}

/// The field (and fascicles, when there are) of what `compare` is given: a run's result, a
/// solved field, a run folder or a field.vtu.
fn compared_source(source: &Bound<'_, PyAny>) -> PyResult<(Field, Option<Fascicles>)> {
    if let Ok(r) = source.cast::<NativeResult>() {
        let c = &r.get().computed;
        return Ok((c.field.clone(), Some(c.fascicles.clone())));
    }
    if let Ok(f) = source.cast::<NativeField>() {
        return Ok((f.get().field.clone(), None));
    }
    let path: PathBuf = source.extract().map_err(|_| {
        fail("compare takes a Result, a Field, a run folder or the path of a field.vtu")
    })?;
    if path.is_dir() {
        let field = fascicle::field::read_field_vtu(&path.join("field.vtu")).map_err(lib_fail)?;
        let lines = path.join("fascicles.vtp");
        let fascicles = lines
            .is_file()
            .then(|| fascicle::export::read_fascicles_vtp(&lines))
            .transpose()
            .map_err(lib_fail)?;
        Ok((field, fascicles))
    } else {
        Ok((
            fascicle::field::read_field_vtu(&path).map_err(lib_fail)?,
            None,
        ))
    }
}

/// Scores tracts (points as f64 bytes, end indices as u64 bytes) against a field: the
/// comparison as JSON, and per scored point nine f64 (tract, point, x, y, z, inside,
/// field angle, long-axis angle, depth).
#[pyfunction]
#[pyo3(signature = (source, points, ends, min_tract_length, max_tract_turn))]
fn compare<'py>(
    py: Python<'py>,
    source: &Bound<'py, PyAny>,
    points: &[u8],
    ends: &[u8],
    min_tract_length: f64,
    max_tract_turn: f64,
) -> PyResult<(String, Bound<'py, PyBytes>)> {
    let xyz = f64s(points);
    let ends: Vec<usize> = i64s(ends).iter().map(|&e| e.max(0) as usize).collect();
    if xyz.len() % 3 != 0
        || ends.windows(2).any(|w| w[1] < w[0])
        || ends.last() != Some(&(xyz.len() / 3))
    {
        return Err(fail("tracts: the points and the tract ends do not match"));
    }
    let tracts = fascicle::tracts::Tracts {
        points: xyz
            .chunks_exact(3)
            .map(|c| DVec3::new(c[0], c[1], c[2]))
            .collect(),
        ends,
    };
    tracts.check().map_err(lib_fail)?;
    let (field, fascicles) = compared_source(source)?;
    let options = fascicle::compare::CompareOptions {
        filter: fascicle::tracts::TractFilter {
            min_length_mm: min_tract_length,
            max_turn_deg_per_mm: max_tract_turn,
        },
        ..Default::default()
    };
    let compared = py
        .detach(|| fascicle::compare::compare(&field, &tracts, fascicles.as_ref(), &options))
        .map_err(lib_fail)?;
    let rows = compared.scores.iter().flat_map(|s| {
        [
            s.tract as f64,
            s.point as f64,
            s.score.position.x,
            s.score.position.y,
            s.score.position.z,
            f64::from(u8::from(s.score.inside)),
            s.score.field_deg,
            s.score.axis_deg,
            s.score.depth_mm,
        ]
    });
    Ok((
        serde_json::to_string(&compared.comparison).map_err(fail)?,
        float_bytes(py, rows),
    ))
}

/// True when the file at `path` is a NIfTI volume (what `compare_volume` reads).
#[pyfunction]
fn is_dti_volume(path: PathBuf) -> PyResult<bool> {
    let bytes = fascicle::io::read_file(&path).map_err(lib_fail)?;
    Ok(fascicle::dti::looks_like_nifti(&bytes))
}

/// Scores a DTI volume (a NIfTI file) against a field voxel by voxel: the comparison as JSON,
/// and per voxel inside the mesh ten f64 (i, j, k, fa, x, y, z, field angle, long-axis
/// angle, depth).
#[pyfunction]
#[pyo3(signature = (source, path, convention, frame, min_fa))]
fn compare_volume<'py>(
    py: Python<'py>,
    source: &Bound<'py, PyAny>,
    path: PathBuf,
    convention: Option<String>,
    frame: Option<String>,
    min_fa: f64,
) -> PyResult<(String, Bound<'py, PyBytes>)> {
    fn parse<T: std::str::FromStr<Err = fascicle::Error>>(
        what: &str,
        v: Option<String>,
    ) -> PyResult<Option<T>> {
        v.map(|s| s.parse().map_err(|e| fail(format!("{what}: {e}"))))
            .transpose()
    }
    let options = fascicle::dti::DtiOptions {
        convention: parse("dti_convention", convention)?,
        frame: parse("dti_frame", frame)?,
        min_fa,
    };
    let (field, _) = compared_source(source)?;
    let compared = py
        .detach(|| {
            let volume = fascicle::dti::read_dti_volume(&path, &options)?;
            fascicle::compare::voxels::compare_voxels(&field, &volume)
        })
        .map_err(lib_fail)?;
    let rows = compared.scores.iter().flat_map(|s| {
        [
            f64::from(s.index[0]),
            f64::from(s.index[1]),
            f64::from(s.index[2]),
            s.fa,
            s.score.position.x,
            s.score.position.y,
            s.score.position.z,
            s.score.field_deg,
            s.score.axis_deg,
            s.score.depth_mm,
        ]
    });
    Ok((
        serde_json::to_string(&compared.comparison).map_err(fail)?,
        float_bytes(py, rows),
    ))
}
