//! Surface mesh files: reading STL, OBJ, PLY, VTK legacy, VTP and Gmsh MSH triangle surfaces
//! into a [`TriMesh`], and writing STL, OBJ and PLY.
//!
//! [`read_surface`] recognises the format by content first (an STL's size relation or `solid`
//! text, the `ply` magic, `# vtk`, `<VTKFile`, `$MeshFormat`, OBJ statements) and by extension second, so a
//! mislabelled file still reads and a renamed picture is refused with a clear message. Every
//! reader keeps the file's units and face groups, welds soups exactly (STL), checks every
//! index and coordinate, caps its allocations by what the file can hold, and reports problems
//! as [`Error::Format`] naming the file, the line or byte, and what was expected.

pub mod msh;
pub mod obj;
pub mod ply;
mod polygon;
pub mod stl;
mod tokens;
pub mod vtk_legacy;
pub mod vtp;

use std::path::Path;

pub use polygon::EAR_CLIPPING_LIMIT;

use crate::error::{Error, Result};
use crate::formats::{self, Capability, DataKind};
use crate::io::read_file;
use crate::surface::{TriMesh, UNNAMED_GROUP};

/// The surface file formats fascicle reads (all) and writes (STL, OBJ, PLY).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SurfaceFormat {
    /// STL, binary or ASCII (told apart by content).
    Stl,
    /// Wavefront OBJ.
    Obj,
    /// Stanford PLY, ASCII or binary.
    Ply,
    /// VTK legacy `.vtk` POLYDATA, ASCII or binary.
    VtkLegacy,
    /// VTK XML PolyData `.vtp` (OpenSim geometry).
    Vtp,
    /// Gmsh MSH 2.2 or 4.1 of triangles (physical surfaces become face groups).
    Msh,
}

impl SurfaceFormat {
    /// Every format, in the order messages list them.
    pub const ALL: [SurfaceFormat; 6] = [
        SurfaceFormat::Stl,
        SurfaceFormat::Obj,
        SurfaceFormat::Ply,
        SurfaceFormat::VtkLegacy,
        SurfaceFormat::Vtp,
        SurfaceFormat::Msh,
    ];

    /// A short human name ("STL", "OBJ", ...).
    pub fn name(self) -> &'static str {
        match self {
            SurfaceFormat::Stl => "STL",
            SurfaceFormat::Obj => "OBJ",
            SurfaceFormat::Ply => "PLY",
            SurfaceFormat::VtkLegacy => "VTK legacy",
            SurfaceFormat::Vtp => "VTP",
            SurfaceFormat::Msh => "Gmsh MSH",
        }
    }

    /// The usual file extension, without the dot.
    pub fn extension(self) -> &'static str {
        match self {
            SurfaceFormat::Stl => "stl",
            SurfaceFormat::Obj => "obj",
            SurfaceFormat::Ply => "ply",
            SurfaceFormat::VtkLegacy => "vtk",
            SurfaceFormat::Vtp => "vtp",
            SurfaceFormat::Msh => "msh",
        }
    }

    /// The format an extension names (case-insensitive), if any.
    pub fn from_extension(path: &Path) -> Option<SurfaceFormat> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        Self::ALL.into_iter().find(|f| f.extension() == ext)
    }

    /// True for the formats [`write_surface`] writes.
    pub fn is_writable(self) -> bool {
        matches!(
            self,
            SurfaceFormat::Stl | SurfaceFormat::Obj | SurfaceFormat::Ply
        )
    }
}

/// Bytes of the beginning of a file that content detection looks at.
const SNIFF_LEN: usize = 1024;

/// The format of a surface file: by content first, then by the extension of `path`.
/// An unrecognised file is an error naming `path`. O(1): only the first kilobyte is examined
/// (and the size, for binary STL).
pub fn detect_format(bytes: &[u8], path: &Path) -> Result<SurfaceFormat> {
    if let Some(format) = detect_by_content(bytes) {
        return Ok(format);
    }
    if let Some(format) = SurfaceFormat::from_extension(path) {
        return Ok(format);
    }
    let content = match describe_foreign(bytes) {
        Some(kind) => format!("it looks like {kind}"),
        None => "its content is not recognised".to_string(),
    };
    Err(Error::format(
        None,
        format!(
            "not a surface mesh file: {content} and its extension is not one of {}",
            formats::extension_list(DataKind::Surface, Capability::Read)
        ),
    )
    .with_path(path))
}

fn detect_by_content(bytes: &[u8]) -> Option<SurfaceFormat> {
    let head = bytes.get(..bytes.len().min(SNIFF_LEN)).unwrap_or(bytes);
    let text = skip_bom_and_whitespace(head);
    if text.starts_with(b"ply") && matches!(text.get(3), Some(b'\n' | b'\r')) {
        return Some(SurfaceFormat::Ply);
    }
    if starts_with_ignore_case(text, b"# vtk") {
        return Some(SurfaceFormat::VtkLegacy);
    }
    if text.starts_with(b"<") && contains(head, b"<VTKFile") {
        return Some(SurfaceFormat::Vtp);
    }
    if text.starts_with(b"$MeshFormat") {
        return Some(SurfaceFormat::Msh);
    }
    if stl::looks_like_ascii_stl(bytes) || stl::has_binary_stl_size(bytes) {
        return Some(SurfaceFormat::Stl);
    }
    if obj::looks_like_obj(head) {
        return Some(SurfaceFormat::Obj);
    }
    None
}

/// Reads a surface file of any supported format (see [`detect_format`]). Errors name `path`.
pub fn read_surface(path: &Path) -> Result<TriMesh> {
    let bytes = read_file(path)?;
    read_surface_bytes(&bytes, path)
}

/// Reads a surface from in-memory `bytes`; `path` names it in messages and its extension is
/// the fallback for format detection. A file without triangles is an error.
pub fn read_surface_bytes(bytes: &[u8], path: &Path) -> Result<TriMesh> {
    read_surface_bytes_noted(bytes, path).map(|(mesh, _)| mesh)
}

/// [`read_surface`] and the reader's warnings (what it read past or ignored).
pub fn read_surface_noted(path: &Path) -> Result<(TriMesh, Vec<String>)> {
    let bytes = read_file(path)?;
    read_surface_bytes_noted(&bytes, path)
}

/// [`read_surface_bytes`] and the reader's warnings.
pub fn read_surface_bytes_noted(bytes: &[u8], path: &Path) -> Result<(TriMesh, Vec<String>)> {
    read_any(bytes, path).map_err(|e| e.with_path(path))
}

fn read_any(bytes: &[u8], path: &Path) -> Result<(TriMesh, Vec<String>)> {
    if bytes.is_empty() {
        return Err(Error::format(
            None,
            "the file is empty (0 bytes); expected a surface mesh (STL, OBJ, PLY, VTK, VTP or MSH)",
        ));
    }
    let format = detect_format(bytes, path)?;
    let mut warnings = Vec::new();
    let mesh = match format {
        SurfaceFormat::Stl => stl::read_stl(bytes)?,
        SurfaceFormat::Obj => obj::read_obj(bytes)?,
        SurfaceFormat::Ply => {
            let (mesh, noted) = ply::read_ply_noted(bytes)?;
            warnings = noted;
            mesh
        }
        SurfaceFormat::VtkLegacy => vtk_legacy::read_vtk_legacy(bytes)?,
        SurfaceFormat::Vtp => vtp::read_vtp(bytes)?,
        SurfaceFormat::Msh => msh::read_msh_surface(bytes)?,
    };
    if mesh.is_empty() {
        return Err(Error::format(
            None,
            format!(
                "no triangles: the {} file holds {} vertices but no faces (a point cloud?)",
                format.name(),
                mesh.vertices.len()
            ),
        ));
    }
    Ok((mesh, warnings))
}

/// Writes `mesh` in the format of the extension of `path` (`.stl` binary STL, `.obj`, `.ply`
/// binary little-endian), atomically. Output is byte-for-byte deterministic.
pub fn write_surface(path: &Path, mesh: &TriMesh) -> Result<()> {
    match SurfaceFormat::from_extension(path) {
        Some(SurfaceFormat::Stl) => stl::write_stl(path, mesh),
        Some(SurfaceFormat::Obj) => obj::write_obj(path, mesh),
        Some(SurfaceFormat::Ply) => {
            ply::write_ply(path, mesh, ply::PlyEncoding::BinaryLittleEndian)
        }
        _ => Err(Error::input(format!(
            "{}: cannot write this surface format; the extension must be one of {}",
            path.display(),
            formats::extension_list(DataKind::Surface, Capability::Write)
        ))),
    }
}

/// Checks a mesh a writer is given, as an I/O error (writers run inside
/// [`crate::io::write_atomic`], whose closure returns `std::io::Result`).
pub(crate) fn check_writable(mesh: &TriMesh) -> std::io::Result<()> {
    mesh.validate().map_err(|m| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!("invalid mesh: {m}"),
        )
    })
}

/// Items formatted per parallel task by [`write_formatted`].
const FORMAT_CHUNK: usize = 1 << 14;

/// Writes the text of items `0..n`, formatted by `format(out, i)` in parallel chunks and
/// written in order: the bytes are those of formatting sequentially. Memory is bounded by a
/// batch of chunks.
pub(crate) fn write_formatted(
    w: &mut dyn std::io::Write,
    n: usize,
    format: impl Fn(&mut String, usize) + Sync,
) -> std::io::Result<()> {
    use rayon::prelude::*;
    let batch = FORMAT_CHUNK * 4 * rayon::current_num_threads().max(1);
    for start in (0..n).step_by(batch) {
        let end = (start + batch).min(n);
        let parts: Vec<String> = (start..end)
            .into_par_iter()
            .step_by(FORMAT_CHUNK)
            .map(|from| {
                let mut out = String::new();
                for i in from..(from + FORMAT_CHUNK).min(end) {
                    format(&mut out, i);
                }
                out
            })
            .collect();
        for part in parts {
            w.write_all(part.as_bytes())?;
        }
    }
    Ok(())
}

/// The readers' last step: removes the implicit unnamed group when every face has a named one,
/// and checks the index invariants.
pub(crate) fn finish_mesh(mut mesh: TriMesh, drop_unused_unnamed: bool) -> Result<TriMesh> {
    if drop_unused_unnamed
        && mesh.groups.len() > 1
        && mesh.groups.first().map(String::as_str) == Some(UNNAMED_GROUP)
        && mesh.face_groups.iter().all(|&g| g != 0)
    {
        mesh.groups.remove(0);
        for g in &mut mesh.face_groups {
            *g -= 1;
        }
    }
    mesh.validate().map_err(|m| Error::format(None, m))?;
    Ok(mesh)
}

/// What a non-mesh file probably is, from its magic number: "a PNG image", ...
pub(crate) fn describe_foreign(bytes: &[u8]) -> Option<&'static str> {
    const MAGIC: &[(&[u8], &str)] = &[
        (b"\x89PNG\r\n\x1a\n", "a PNG image"),
        (b"\xff\xd8\xff", "a JPEG image"),
        (b"GIF87a", "a GIF image"),
        (b"GIF89a", "a GIF image"),
        (b"II*\0", "a TIFF image"),
        (b"MM\0*", "a TIFF image"),
        (b"%PDF", "a PDF document"),
        (b"PK\x03\x04", "a ZIP archive (3MF, DOCX, ...)"),
        (b"\x1f\x8b", "a gzip-compressed file (decompress it first)"),
        (b"\x7fELF", "an executable"),
        (b"BZh", "a bzip2-compressed file (decompress it first)"),
        (b"\xfd7zXZ\0", "an xz-compressed file (decompress it first)"),
    ];
    if let Some((_, kind)) = MAGIC.iter().find(|(m, _)| bytes.starts_with(m)) {
        return Some(kind);
    }
    let text = skip_bom_and_whitespace(bytes.get(..bytes.len().min(SNIFF_LEN)).unwrap_or(bytes));
    if starts_with_ignore_case(text, b"<!doctype html") || starts_with_ignore_case(text, b"<html") {
        return Some("an HTML page (a failed download?)");
    }
    None
}

/// Offset of the first byte that cannot occur in a text file (control characters other than
/// tab, line feed, form feed and carriage return).
pub(crate) fn first_binary_byte(bytes: &[u8]) -> Option<usize> {
    bytes
        .iter()
        .position(|&b| (b < 0x20 && !matches!(b, b'\t' | b'\n' | b'\r' | 0x0c)) || b == 0x7f)
}

pub(crate) fn skip_bom_and_whitespace(bytes: &[u8]) -> &[u8] {
    let b = bytes.strip_prefix(b"\xef\xbb\xbf").unwrap_or(bytes);
    let start = b
        .iter()
        .position(|c| !c.is_ascii_whitespace())
        .unwrap_or(b.len());
    b.get(start..).unwrap_or(&[])
}

pub(crate) fn starts_with_ignore_case(bytes: &[u8], prefix: &[u8]) -> bool {
    bytes
        .get(..prefix.len())
        .is_some_and(|b| b.eq_ignore_ascii_case(prefix))
}

pub(crate) fn contains(haystack: &[u8], needle: &[u8]) -> bool {
    !needle.is_empty() && haystack.windows(needle.len()).any(|w| w == needle)
}

#[cfg(test)]
mod tests;
