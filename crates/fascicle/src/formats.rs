//! The formats registry: every file format fascicle reads or writes, by kind of data, with its
//! extensions and what it can do. One list feeds `fascicle formats`, the help lines that
//! name formats, the errors for an unknown extension and the README's format table (a test
//! keeps the README equal to [`markdown_table`]).
//!
//! The readers and writers themselves live with the stage that owns their data (surfaces in
//! `surface::io`, tet meshes in `volume::msh` and `volume::vtu`, fields in `field::vtu`,
//! fascicles and finite-element models in `export`, tracts in `tracts`, DTI volumes in
//! `dti::nifti`); each entry names its module. A new format is a new entry here plus its
//! reader or writer there; the stage's own dispatch (such as [`crate::surface::io::SurfaceFormat`])
//! is checked against this list by the tests below.

use std::fmt::Write as _;
use std::path::Path;

use serde::Serialize;

/// The kinds of data fascicle reads or writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum DataKind {
    /// A triangle surface: the muscle, a sheet, a painted surface.
    Surface,
    /// A tetrahedral mesh with labelled boundary faces.
    TetMesh,
    /// A solved field: the potential and its gradient on a tet mesh.
    Field,
    /// Fascicles (streamlines) as polylines with values per point.
    Fascicles,
    /// Measured DTI tracts.
    Tracts,
    /// A DTI volume image (tensor or principal eigenvector).
    Volume,
    /// A finite-element model with per-element fibre directions.
    FeModel,
    /// Tubes around the fascicles, and print packages.
    Print,
    /// A picture.
    Picture,
    /// A run's report, summary tables and options.
    Table,
}

impl DataKind {
    /// The kind's name in tables and messages.
    pub fn name(self) -> &'static str {
        match self {
            DataKind::Surface => "surface",
            DataKind::TetMesh => "tet mesh",
            DataKind::Field => "field",
            DataKind::Fascicles => "fascicles",
            DataKind::Tracts => "tracts",
            DataKind::Volume => "DTI volume",
            DataKind::FeModel => "FE model",
            DataKind::Print => "tubes / print",
            DataKind::Picture => "picture",
            DataKind::Table => "report / table",
        }
    }
}

/// What a format entry can do.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Capability {
    Read,
    Write,
}

/// One file format of one kind of data.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Format {
    /// Its name ("STL", "Gmsh MSH", ...).
    pub name: &'static str,
    pub kind: DataKind,
    /// Its extensions, lower case without the dot, the usual one first.
    pub extensions: &'static [&'static str],
    /// What is read (empty: not read).
    pub reads: &'static str,
    /// What is written (empty: not written).
    pub writes: &'static str,
    /// The library module that holds the reader and writer.
    pub module: &'static str,
}

impl Format {
    pub fn can(&self, capability: Capability) -> bool {
        match capability {
            Capability::Read => !self.reads.is_empty(),
            Capability::Write => !self.writes.is_empty(),
        }
    }

    /// Whether `path` ends with one of the extensions (case-insensitive; an extension may have
    /// two parts, such as `nii.gz`).
    pub fn matches(&self, path: &Path) -> bool {
        let Some(name) = path.file_name().and_then(|n| n.to_str()) else {
            return false;
        };
        let name = name.to_ascii_lowercase();
        self.extensions.iter().any(|e| {
            name.len() > e.len() + 1
                && name.ends_with(e)
                && name.as_bytes()[name.len() - e.len() - 1] == b'.'
        })
    }
}

/// Every format, by kind in [`DataKind`]'s order.
pub const FORMATS: &[Format] = &[
    Format {
        name: "STL",
        kind: DataKind::Surface,
        extensions: &["stl"],
        reads: "binary and ASCII, told apart by content (a binary header starting with `solid` does not fool it); soups welded exactly",
        writes: "binary",
        module: "surface::io::stl",
    },
    Format {
        name: "OBJ",
        kind: DataKind::Surface,
        extensions: &["obj"],
        reads: "`v`/`f`, polygons (ear-clipped), `o`/`g` groups, negative indices, `v/vt/vn` forms",
        writes: "with `g` groups",
        module: "surface::io::obj",
    },
    Format {
        name: "PLY",
        kind: DataKind::Surface,
        extensions: &["ply"],
        reads: "ASCII (one element per line; extra values warned), binary little and big endian, any property types, a per-face `label` property as groups",
        writes: "binary little endian with labels",
        module: "surface::io::ply",
    },
    Format {
        name: "VTK legacy",
        kind: DataKind::Surface,
        extensions: &["vtk"],
        reads: "POLYDATA, ASCII and binary, classic and 5.1 layouts",
        writes: "",
        module: "surface::io::vtk_legacy",
    },
    Format {
        name: "VTP",
        kind: DataKind::Surface,
        extensions: &["vtp"],
        reads: "VTK XML PolyData (OpenSim geometry): ascii, base64, appended, zlib",
        writes: "",
        module: "surface::io::vtp",
    },
    Format {
        name: "Gmsh MSH",
        kind: DataKind::Surface,
        extensions: &["msh"],
        reads: "2.2 and 4.1, ASCII and binary, triangles only (a surface mesh such as the paper's reclassified one); physical surfaces become face groups named by `$PhysicalNames` (else `physical_N`), so `group:NAME` attachment specs work. A file with tetrahedra is a volume mesh: give it to `fascicle solve`",
        writes: "",
        module: "surface::io::msh",
    },
    Format {
        name: "Gmsh MSH",
        kind: DataKind::TetMesh,
        extensions: &["msh"],
        reads: "2.2 and 4.1, ASCII and binary: linear tetrahedra with triangles on physical surfaces (`Origin`, `Insertion`, or relabelled by attachment specs when solving)",
        writes: "4.1, ASCII or binary: physical groups Body (3D), Origin, Insertion, Surface (2D), each sheet's `inside:NAME`; Muscle and Tendon where tendon was found (mesh.msh)",
        module: "volume::msh",
    },
    Format {
        name: "VTU",
        kind: DataKind::TetMesh,
        extensions: &["vtu"],
        reads: "",
        writes: "VTK XML UnstructuredGrid with per-cell quality and boundary labels (from the mesh stage, beside or instead of MSH)",
        module: "volume::vtu",
    },
    Format {
        name: "VTU",
        kind: DataKind::Field,
        extensions: &["vtu"],
        reads: "as written (any VTU of linear tets with point data `potential` and `gradient`)",
        writes: "the mesh with point data `potential`, `gradient`; cell data `fiber`, `quality`, `region`, `tendon`; the boundary faces with their labels (field.vtu)",
        module: "field::vtu",
    },
    Format {
        name: "Gmsh POS",
        kind: DataKind::Field,
        extensions: &["pos"],
        reads: "",
        writes: "the potential as a post-processing view on the surface, or on every tet (potential.pos)",
        module: "export::potential_pos",
    },
    Format {
        name: "VTP",
        kind: DataKind::Fascicles,
        extensions: &["vtp"],
        reads: "as written (the input of `tubes`, `render`, `view`)",
        writes: "polylines; point data `potential`, `arc_length`; cell data `length`, `muscle_length`, `termination`, `seed`; float32 or float64, raw or zlib-compressed (fascicles.vtp)",
        module: "export::fascicles_vtp",
    },
    Format {
        name: "CSV",
        kind: DataKind::Fascicles,
        extensions: &["csv"],
        reads: "",
        writes: "one row per point: fascicle, point, x, y, z, potential, arc length, muscle arc length (fascicles.csv)",
        module: "export::fascicles_csv",
    },
    Format {
        name: "Gmsh GEO",
        kind: DataKind::Fascicles,
        extensions: &["geo"],
        reads: "",
        writes: "one `Spline` per fascicle, as the paper's pipeline wrote them (streamlines.geo)",
        module: "export::streamlines_geo",
    },
    Format {
        name: "Gmsh POS",
        kind: DataKind::Fascicles,
        extensions: &["pos"],
        reads: "",
        writes: "line elements with the potential (streamlines.pos)",
        module: "export::streamlines_pos",
    },
    Format {
        name: "MRtrix TCK",
        kind: DataKind::Tracts,
        extensions: &["tck"],
        reads: "Float32 and Float64, little and big endian, in world millimetres",
        writes: "",
        module: "tracts::tck",
    },
    Format {
        name: "TrackVis TRK",
        kind: DataKind::Tracts,
        extensions: &["trk"],
        reads: "little and big endian; voxel millimetres to world as nibabel computes them (`vox_to_ras`, else the identity); scalars and properties skipped",
        writes: "",
        module: "tracts::trk",
    },
    Format {
        name: "MATLAB MAT",
        kind: DataKind::Tracts,
        extensions: &["mat"],
        reads: "v5, compressed or not: `tracts_xyz` and `fibindex` (the MATLAB DTI toolbox of Bolsterlee et al.)",
        writes: "",
        module: "tracts::mat",
    },
    Format {
        name: "VTK legacy",
        kind: DataKind::Tracts,
        extensions: &["vtk"],
        reads: "POLYDATA `LINES` (3D Slicer, DSI Studio)",
        writes: "",
        module: "tracts::vtk",
    },
    Format {
        name: "VTP",
        kind: DataKind::Tracts,
        extensions: &["vtp"],
        reads: "VTK XML PolyData `<Lines>` (also a run's fascicles.vtp)",
        writes: "",
        module: "tracts::vtk",
    },
    Format {
        name: "NIfTI-1",
        kind: DataKind::Volume,
        extensions: &["nii", "nii.gz"],
        reads: "per voxel a principal eigenvector (3 values), a symmetric tensor (6, its order found from the data or given by the tool's convention) or a 3 x 3 matrix (9); sform, else qform",
        writes: "",
        module: "dti::nifti",
    },
    Format {
        name: "CalculiX",
        kind: DataKind::FeModel,
        extensions: &["inp"],
        reads: "",
        writes: "nodes, C3D4 or C3D10 elements, node sets, per-element orientations in CalculiX's dialect; or a complete job that `ccx` runs",
        module: "export::calculix",
    },
    Format {
        name: "FEBio",
        kind: DataKind::FeModel,
        extensions: &["feb"],
        reads: "",
        writes: "nodes, tet4 elements, per-element `mat_axis` (FEBio 3); or a complete FEBio 4 job",
        module: "export::febio",
    },
    Format {
        name: "Abaqus",
        kind: DataKind::FeModel,
        extensions: &["inp"],
        reads: "",
        writes: "nodes, C3D4 elements, a distribution table and orientation whose first axis is the fibre",
        module: "export::abaqus",
    },
    Format {
        name: "CSV",
        kind: DataKind::FeModel,
        extensions: &["csv"],
        reads: "",
        writes: "per element (centroid, fibre, potential) or per node, keyed by the mesh file's numbers",
        module: "export::fiber_csv",
    },
    Format {
        name: "STL",
        kind: DataKind::Print,
        extensions: &["stl"],
        reads: "",
        writes: "closed tubes around the fascicles, optionally fitted inside the surface (fibers.stl)",
        module: "export::tubes",
    },
    Format {
        name: "3MF",
        kind: DataKind::Print,
        extensions: &["3mf"],
        reads: "",
        writes: "the muscle and its fibres as two materials, for PrusaSlicer and Cura (print/)",
        module: "export::threemf",
    },
    Format {
        name: "glTF binary",
        kind: DataKind::Print,
        extensions: &["glb"],
        reads: "",
        writes: "the surface and coloured fascicles for a web viewer or Blender (fibers.glb)",
        module: "export::gltf",
    },
    Format {
        name: "PNG",
        kind: DataKind::Picture,
        extensions: &["png"],
        reads: "",
        writes: "the rendered muscle, fascicles and legend (render.png, compare.png)",
        module: "render, compare::picture",
    },
    Format {
        name: "JSON",
        kind: DataKind::Table,
        extensions: &["json"],
        reads: "a run's report.json (`render`, `summarize`, `view`)",
        writes: "report.json: inputs, options, every stage's report, metrics, timings; compare.json: the scores against tracts or a DTI volume",
        module: "pipeline::report, compare",
    },
    Format {
        name: "CSV",
        kind: DataKind::Table,
        extensions: &["csv"],
        reads: "",
        writes: "`summarize`'s table, one row per run (the command line's); compare_points.csv and compare_voxels.csv, one row per tract point or voxel",
        module: "compare; the CLI's summarize",
    },
    Format {
        name: "TOML",
        kind: DataKind::Table,
        extensions: &["toml"],
        reads: "a configuration file: every option by its name as a flat key, a table per subcommand",
        writes: "",
        module: "settings",
    },
];

/// The formats of one kind of data.
pub fn of_kind(kind: DataKind) -> impl Iterator<Item = &'static Format> {
    FORMATS.iter().filter(move |f| f.kind == kind)
}

/// The format of `kind` that can do `capability` and whose extension `path` has.
pub fn by_extension(
    kind: DataKind,
    capability: Capability,
    path: &Path,
) -> Option<&'static Format> {
    of_kind(kind).find(|f| f.can(capability) && f.matches(path))
}

/// The extensions of the formats of `kind` that can do `capability`, as messages list them:
/// ".stl, .obj, .ply".
pub fn extension_list(kind: DataKind, capability: Capability) -> String {
    let mut out: Vec<String> = Vec::new();
    for f in of_kind(kind).filter(|f| f.can(capability)) {
        for e in f.extensions {
            let e = format!(".{e}");
            if !out.contains(&e) {
                out.push(e);
            }
        }
    }
    out.join(", ")
}

/// The README's table of formats: one row per format, by kind.
pub fn markdown_table() -> String {
    let mut out =
        String::from("| data | format | extensions | read | write |\n|---|---|---|---|---|\n");
    for f in FORMATS {
        let extensions: Vec<String> = f.extensions.iter().map(|e| format!("`.{e}`")).collect();
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {} |",
            f.kind.name(),
            f.name,
            extensions.join(" "),
            f.reads,
            f.writes
        );
    }
    out
}

/// The table as plain text for `fascicle formats`: kind, format, extensions, read/write.
pub fn text_table() -> String {
    let rows: Vec<[String; 4]> = FORMATS
        .iter()
        .map(|f| {
            let extensions: Vec<String> = f.extensions.iter().map(|e| format!(".{e}")).collect();
            let can = match (f.can(Capability::Read), f.can(Capability::Write)) {
                (true, true) => "read, write",
                (true, false) => "read",
                (false, true) => "write",
                (false, false) => "",
            };
            [
                f.kind.name().to_string(),
                f.name.to_string(),
                extensions.join(" "),
                can.to_string(),
            ]
        })
        .collect();
    let header = ["data", "format", "extensions", "does"].map(String::from);
    let widths: Vec<usize> = (0..4)
        .map(|i| {
            std::iter::once(&header)
                .chain(&rows)
                .map(|r| r[i].chars().count())
                .max()
                .unwrap_or(0)
        })
        .collect();
    let mut out = String::new();
    for row in std::iter::once(&header).chain(&rows) {
        let cells: Vec<String> = (0..4)
            .map(|i| format!("{:<w$}", row[i], w = widths[i]))
            .collect();
        let _ = writeln!(out, "{}", cells.join("  ").trim_end());
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::surface::io::SurfaceFormat;
    use crate::tracts::TractFormat;

    #[test]
    fn the_surface_formats_agree_with_the_surface_reader() {
        let listed: Vec<&Format> = of_kind(DataKind::Surface).collect();
        assert_eq!(listed.len(), SurfaceFormat::ALL.len());
        for (f, s) in listed.iter().zip(SurfaceFormat::ALL) {
            assert_eq!(f.name, s.name());
            assert_eq!(f.extensions[0], s.extension());
            assert!(f.can(Capability::Read));
            assert_eq!(f.can(Capability::Write), s.is_writable(), "{}", f.name);
        }
    }

    #[test]
    fn the_tract_formats_agree_with_the_tract_reader() {
        let listed: Vec<&Format> = of_kind(DataKind::Tracts).collect();
        assert_eq!(listed.len(), TractFormat::ALL.len());
        for (f, t) in listed.iter().zip(TractFormat::ALL) {
            assert_eq!(f.extensions[0], t.extension());
            assert!(f.can(Capability::Read));
        }
    }

    #[test]
    fn extensions_match_whole_suffixes_in_any_case() {
        let nifti = of_kind(DataKind::Volume).next().unwrap();
        assert!(nifti.matches(Path::new("dir/DTI.NII.GZ")));
        assert!(nifti.matches(Path::new("v1.nii")));
        assert!(!nifti.matches(Path::new("v1.xnii")));
        assert!(!nifti.matches(Path::new("nii")));
        let f = by_extension(DataKind::TetMesh, Capability::Write, Path::new("m.VTU")).unwrap();
        assert_eq!(f.name, "VTU");
        assert!(by_extension(DataKind::TetMesh, Capability::Read, Path::new("m.vtu")).is_none());
        assert_eq!(
            extension_list(DataKind::Surface, Capability::Write),
            ".stl, .obj, .ply"
        );
    }

    #[test]
    fn every_entry_is_complete_and_the_tables_list_each_once() {
        for f in FORMATS {
            assert!(
                !f.extensions.is_empty() && (f.can(Capability::Read) || f.can(Capability::Write))
            );
            assert!(f
                .extensions
                .iter()
                .all(|e| *e == e.to_ascii_lowercase() && !e.starts_with('.')));
            assert!(
                !f.reads.contains('|') && !f.writes.contains('|'),
                "{}",
                f.name
            );
        }
        assert!(FORMATS.windows(2).all(|w| w[0].kind <= w[1].kind));
        assert_eq!(markdown_table().lines().count(), FORMATS.len() + 2);
        assert_eq!(text_table().lines().count(), FORMATS.len() + 1);
    }
}
