//! The optional external mesher: the `gmsh` program (GPL, installed with `pip install gmsh`),
//! run as a subprocess and never linked.
//!
//! The prepared surface is written as binary STL into a private temporary folder, beside a
//! `.geo` script that merges it, classifies its patches (40° feature angle), creates a
//! geometry and a volume from it, meshes in 3D (Delaunay) at the requested size and saves MSH
//! 4.1; fascicle reads the result back with [`super::msh::read_msh`]. Labels are applied by the
//! caller from the input surface, exactly as for the built-in mesher.

use std::io::Write;
use std::path::PathBuf;
use std::process::Command;

use glam::DVec3;

use super::msh::read_msh_file;
use crate::error::{Error, Result};
use crate::geom::triangle;
use crate::io::write_atomic;
use crate::progress::{check_cancelled, Progress};
use crate::surface::TriMesh;

/// The program name looked up on `PATH` (override with the `FASCICLE_GMSH` environment
/// variable).
pub fn gmsh_program() -> PathBuf {
    std::env::var_os("FASCICLE_GMSH")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("gmsh"))
}

/// The version gmsh reports, or the clear error when it cannot be run.
pub fn gmsh_version() -> Result<String> {
    version_of(&gmsh_program())
}

fn version_of(program: &std::path::Path) -> Result<String> {
    let out = Command::new(program)
        .arg("--version")
        .output()
        .map_err(|_| not_found())?;
    let text =
        String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    Ok(text.trim().to_string())
}

fn not_found() -> Error {
    Error::External(
        "gmsh not found on PATH; install it with `pip install gmsh` or use the built-in mesher"
            .into(),
    )
}

/// Nodes, positively oriented tets and outward boundary faces from gmsh.
#[derive(Debug, Clone, Default)]
pub struct ExternalMesh {
    pub nodes: Vec<DVec3>,
    pub tets: Vec<[u32; 4]>,
    pub faces: Vec<[u32; 3]>,
    pub gmsh_version: String,
}

/// Meshes the inside of `surface` with gmsh at element size `h`.
pub fn mesh_with_gmsh(surface: &TriMesh, h: f64, progress: &dyn Progress) -> Result<ExternalMesh> {
    let version = gmsh_version()?;
    let dir = TempDir::new()?;
    let stl = dir.path.join("surface.stl");
    let geo = dir.path.join("mesh.geo");
    let msh = dir.path.join("mesh.msh");
    write_atomic(&stl, |w| write_binary_stl(w, surface))?;
    write_atomic(&geo, |w| w.write_all(geo_script(h).as_bytes()))?;
    progress.begin("gmsh", 0);
    let out = Command::new(gmsh_program())
        .arg(&geo)
        .arg("-3")
        .arg("-nopopup")
        .arg("-format")
        .arg("msh41")
        .arg("-o")
        .arg(&msh)
        .current_dir(&dir.path)
        .output()
        .map_err(|_| not_found())?;
    progress.end();
    check_cancelled(progress)?;
    if !out.status.success() || !msh.exists() {
        let log = String::from_utf8_lossy(&out.stdout).to_string()
            + &String::from_utf8_lossy(&out.stderr);
        let tail: Vec<&str> = log.lines().rev().take(8).collect();
        return Err(Error::External(format!(
            "gmsh ({version}) failed to mesh the surface ({}); its last messages:\n{}",
            out.status,
            tail.into_iter().rev().collect::<Vec<_>>().join("\n")
        )));
    }
    let (m, _) = read_msh_file(&msh)?;
    Ok(ExternalMesh {
        nodes: m.nodes,
        tets: m.tets,
        faces: m.faces,
        gmsh_version: version,
    })
}

/// The `.geo` script: merge, classify, create a volume, size `h`.
fn geo_script(h: f64) -> String {
    format!(
        "// written by fascicle\n\
         Merge \"surface.stl\";\n\
         ClassifySurfaces{{40 * Pi / 180, 1, 1, Pi}};\n\
         CreateGeometry;\n\
         Surface Loop(1) = Surface{{:}};\n\
         Volume(1) = {{1}};\n\
         Mesh.MeshSizeMin = {min:?};\n\
         Mesh.MeshSizeMax = {h:?};\n\
         Mesh.Algorithm3D = 1;\n\
         Mesh.ElementOrder = 1;\n\
         Mesh.MshFileVersion = 4.1;\n",
        min = 0.5 * h
    )
}

/// Binary STL (80-byte header, count, 50 bytes per triangle).
fn write_binary_stl(w: &mut dyn Write, m: &TriMesh) -> std::io::Result<()> {
    let mut header = [0u8; 80];
    header[..18].copy_from_slice(b"fascicle for gmsh ");
    w.write_all(&header)?;
    w.write_all(&(m.len() as u32).to_le_bytes())?;
    for t in 0..m.len() {
        let [a, b, c] = m.corners(t);
        let n = triangle::unit_normal(a, b, c);
        for p in [n, a, b, c] {
            for x in [p.x, p.y, p.z] {
                w.write_all(&(x as f32).to_le_bytes())?;
            }
        }
        w.write_all(&[0, 0])?;
    }
    Ok(())
}

/// A private temporary folder removed on drop.
struct TempDir {
    path: PathBuf,
}

impl TempDir {
    fn new() -> Result<Self> {
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos());
        let path =
            std::env::temp_dir().join(format!("fascicle-gmsh-{}-{nanos}", std::process::id()));
        std::fs::create_dir(&path).map_err(|e| Error::io(&path, "create", e))?;
        Ok(TempDir { path })
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.path);
    }
}

/// True when the gmsh program runs.
pub fn gmsh_available() -> bool {
    gmsh_version().is_ok()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::Label;
    use crate::progress::Silent;
    use crate::surface::label_surface;
    use crate::test_support::capped_cylinder;
    use crate::volume::{mesh, MeshOptions, MesherKind};

    #[test]
    fn missing_gmsh_is_a_clear_external_error() {
        let e =
            version_of(std::path::Path::new("/nonexistent/gmsh-for-fascicle-tests")).unwrap_err();
        assert!(matches!(e, Error::External(_)));
        assert!(e.to_string().contains("pip install gmsh"), "{e}");
    }

    #[test]
    fn gmsh_meshes_and_labels_a_cylinder_when_installed() {
        if !gmsh_available() {
            eprintln!("skipped: gmsh not found on PATH (pip install gmsh to run this test)");
            return;
        }
        let c = capped_cylinder(5.0, 20.0, 48, 12);
        let (s, _) =
            label_surface(&c, &["top".parse().unwrap()], &["bottom".parse().unwrap()]).unwrap();
        let o = MeshOptions {
            cell_size: Some(1.0),
            mesher: MesherKind::Gmsh,
            ..Default::default()
        };
        let (m, r) = mesh(&s, &o, &Silent).unwrap();
        m.validate().unwrap();
        crate::volume::stuffing::tests::assert_valid(&m.nodes, &m.tets, &m.faces);
        assert!(m.count_label(Label::Origin) > 0 && m.count_label(Label::Insertion) > 0);
        let rel = (r.volume - c.signed_volume()).abs() / c.signed_volume();
        // Gmsh remeshes the curved side with chords of about the cell size.
        assert!(rel < 0.02, "{rel}");
        assert_eq!(r.mesher, "gmsh");
    }
}

#[cfg(test)]
mod gmsh_files {
    use super::*;
    use crate::geom::Label;
    use crate::volume::msh::read_msh_file;

    /// Files written by Gmsh itself (2.2 ASCII and 4.1 binary, physical surfaces on two faces of
    /// a box only) read, with the untagged faces free.
    #[test]
    fn files_written_by_gmsh_read() {
        if !gmsh_available() {
            eprintln!("skipped: gmsh not found on PATH (pip install gmsh to run this test)");
            return;
        }
        let dir = TempDir::new().unwrap();
        let geo = dir.path.join("box.geo");
        std::fs::write(
            &geo,
            "SetFactory(\"OpenCASCADE\");\nBox(1) = {0, 0, 0, 1, 2, 3};\n\
             Physical Volume(\"Body\", 1) = {1};\nPhysical Surface(\"Electrode\", 2) = {6};\n\
             Physical Surface(\"Ground\", 3) = {5};\nMesh.MeshSizeMax = 0.5;\n",
        )
        .unwrap();
        for (name, args) in [
            ("a.msh", vec!["-format", "msh22"]),
            ("b.msh", vec!["-format", "msh41", "-bin"]),
            ("c.msh", vec!["-format", "msh41"]),
        ] {
            let out = dir.path.join(name);
            let status = Command::new(gmsh_program())
                .arg(&geo)
                .arg("-3")
                .arg("-v")
                .arg("0")
                .args(&args)
                .arg("-o")
                .arg(&out)
                .status()
                .unwrap();
            assert!(status.success());
            let (m, report) = read_msh_file(&out).unwrap();
            m.validate().unwrap();
            assert!((m.volume() - 6.0).abs() < 1e-9, "{name}: {}", m.volume());
            assert!(m.count_label(Label::Origin) > 0, "{name}");
            assert!(m.count_label(Label::Insertion) > 0, "{name}");
            for (f, l) in m.faces.iter().zip(&m.face_label) {
                let z: f64 = f.iter().map(|&n| m.nodes[n as usize].z).sum::<f64>() / 3.0;
                match l {
                    Label::Origin => assert!((z - 3.0).abs() < 1e-9),
                    Label::Insertion => assert!(z.abs() < 1e-9),
                    Label::Free => {}
                }
            }
            assert!(report
                .format
                .starts_with(if name == "a.msh" { "2.2" } else { "4.1" }));
        }
    }
}
