//! Wavefront OBJ surfaces.
//!
//! Read: `v x y z [w | r g b]`, `f` with three or more corners in any of the forms `v`,
//! `v/vt`, `v//vn`, `v/vt/vn`, with 1-based or negative (relative) indices, polygons
//! triangulated (ear clipping for non-convex ones, see `polygon.rs`), `o`/`g` names
//! kept as face groups (the whole rest of the line is the name; `g` alone returns to the
//! unnamed group), `#` comments and `\` line continuations. Texture coordinates, normals,
//! materials (`vt`, `vn`, `usemtl`, `mtllib`), smoothing groups (`s`), lines and points are
//! ignored. Errors give the line. O(n) for files of triangles and quads.
//!
//! Write: `v` lines with Rust's shortest round-trip formatting of `f64` (reading gives back
//! the exact coordinates), a `g NAME` line wherever the group changes (none for leading
//! unnamed faces; a bare `g` to return to the unnamed group), and `f` lines in triangle order.

use std::fmt::Write as _;
use std::io::Write;
use std::path::Path;

use glam::DVec3;

use super::polygon::triangulate_polygon;
use super::tokens::{parse_f64, show};
use super::{
    describe_foreign, finish_mesh, first_binary_byte, skip_bom_and_whitespace, write_formatted,
};
use crate::error::{Error, Result};
use crate::io::write_atomic;
use crate::surface::{TriMesh, UNNAMED_GROUP};

/// OBJ statements that may begin a file (content detection).
const STATEMENTS: [&[u8]; 14] = [
    b"v", b"vt", b"vn", b"vp", b"f", b"o", b"g", b"s", b"l", b"p", b"mtllib", b"usemtl", b"cstype",
    b"deg",
];

/// True when `head` (the beginning of a file) is text whose first statement, after comments
/// and blank lines, is an OBJ statement.
pub fn looks_like_obj(head: &[u8]) -> bool {
    if first_binary_byte(head).is_some() {
        return false;
    }
    let text = skip_bom_and_whitespace(head);
    for line in text.split(|&b| b == b'\n') {
        let line = line.trim_ascii();
        if line.is_empty() || line.starts_with(b"#") {
            continue;
        }
        let keyword = line
            .split(|b| b.is_ascii_whitespace())
            .next()
            .unwrap_or(b"");
        return STATEMENTS.contains(&keyword) && line.len() > keyword.len();
    }
    false
}

/// Reads an OBJ file (see the module documentation).
pub fn read_obj(bytes: &[u8]) -> Result<TriMesh> {
    if let Some(at) = first_binary_byte(bytes) {
        let kind = describe_foreign(bytes)
            .map(|k| format!(" (it looks like {k})"))
            .unwrap_or_default();
        return Err(Error::at_byte(
            at as u64,
            format!("not an OBJ file: binary data where text was expected{kind}"),
        ));
    }
    let mut reader = ObjReader::new();
    for_each_logical_line(bytes, |line_no, line| reader.statement(line_no, line))?;
    reader.finish()
}

/// Calls `f(line_number, line)` for every line, joining lines that end with `\` to the next
/// (the number is that of the first). Carriage returns are removed.
fn for_each_logical_line(
    bytes: &[u8],
    mut f: impl FnMut(usize, &[u8]) -> Result<()>,
) -> Result<()> {
    let mut joined: Vec<u8> = Vec::new();
    let mut joined_from = 0;
    for (i, raw) in bytes.split(|&b| b == b'\n').enumerate() {
        let line = raw.strip_suffix(b"\r").unwrap_or(raw);
        let continued = line.trim_ascii_end().strip_suffix(b"\\");
        match (continued, joined.is_empty()) {
            (Some(part), first) => {
                if first {
                    joined_from = i + 1;
                }
                joined.extend_from_slice(part);
                joined.push(b' ');
            }
            (None, true) => f(i + 1, line)?,
            (None, false) => {
                joined.extend_from_slice(line);
                f(joined_from, &joined)?;
                joined.clear();
            }
        }
    }
    if !joined.is_empty() {
        f(joined_from, &joined)?;
    }
    Ok(())
}

/// Vertices and polygons as read; polygons are triangulated at the end, when every vertex
/// (faces may refer forward) is known.
struct ObjReader {
    vertices: Vec<DVec3>,
    /// Corner indices (0-based) of all polygons, back to back.
    corners: Vec<u32>,
    /// Per polygon: end offset into `corners`, source line, group.
    polygons: Vec<(usize, usize, u32)>,
    /// Group names; index 0 is the unnamed group of faces before any `o`/`g` line.
    groups: Vec<String>,
    group: u32,
}

impl ObjReader {
    fn new() -> Self {
        ObjReader {
            vertices: Vec::new(),
            corners: Vec::new(),
            polygons: Vec::new(),
            groups: vec![UNNAMED_GROUP.to_string()],
            group: 0,
        }
    }

    fn statement(&mut self, line_no: usize, line: &[u8]) -> Result<()> {
        let mut words = line
            .split(|b| b.is_ascii_whitespace())
            .filter(|w| !w.is_empty());
        let Some(keyword) = words.next() else {
            return Ok(());
        };
        match keyword {
            b"v" => self.vertex(line_no, words),
            b"f" | b"fo" => self.face(line_no, words),
            b"o" | b"g" => {
                let name: Vec<String> = words
                    .map(|w| String::from_utf8_lossy(w).into_owned())
                    .collect();
                self.set_group(&name.join(" "));
                Ok(())
            }
            _ => Ok(()), // comments, vt, vn, usemtl, mtllib, s, l, p, ...: not needed
        }
    }

    fn vertex<'a>(&mut self, line_no: usize, words: impl Iterator<Item = &'a [u8]>) -> Result<()> {
        let mut xyz = [0.0; 3];
        let mut words = words.take_while(|w| !w.starts_with(b"#"));
        for (k, slot) in xyz.iter_mut().enumerate() {
            let word = words.next().ok_or_else(|| {
                Error::at_line(
                    line_no,
                    format!("vertex has {k} coordinates; expected 'v x y z'"),
                )
            })?;
            *slot = parse_f64(word).ok_or_else(|| {
                Error::at_line(
                    line_no,
                    format!(
                        "expected a number as vertex coordinate, found '{}'",
                        show(word)
                    ),
                )
            })?;
        }
        let p = DVec3::from_array(xyz);
        if !p.is_finite() {
            return Err(Error::at_line(
                line_no,
                format!(
                    "non-finite vertex coordinate ({}, {}, {}); expected finite numbers",
                    p.x, p.y, p.z
                ),
            ));
        }
        self.vertices.push(p);
        Ok(())
    }

    fn face<'a>(&mut self, line_no: usize, words: impl Iterator<Item = &'a [u8]>) -> Result<()> {
        let start = self.corners.len();
        for word in words.take_while(|w| !w.starts_with(b"#")) {
            let index = self.corner_index(line_no, word)?;
            self.corners.push(index);
        }
        let n = self.corners.len() - start;
        if n < 3 {
            return Err(Error::at_line(
                line_no,
                format!("face has {n} vertices; a face needs at least 3"),
            ));
        }
        self.polygons
            .push((self.corners.len(), line_no, self.group));
        Ok(())
    }

    /// The 0-based vertex of a corner `v`, `v/vt`, `v//vn` or `v/vt/vn`.
    fn corner_index(&self, line_no: usize, word: &[u8]) -> Result<u32> {
        let first = word.split(|&b| b == b'/').next().unwrap_or(b"");
        let bad = |what: String| Error::at_line(line_no, what);
        let value: i64 = std::str::from_utf8(first)
            .ok()
            .and_then(|s| s.parse().ok())
            .ok_or_else(|| {
                bad(format!(
                    "expected a vertex index in face corner '{}'",
                    show(word)
                ))
            })?;
        let count = self.vertices.len() as i64;
        let index = match value {
            0 => return Err(bad("vertex index 0: OBJ indices start at 1".into())),
            v if v > 0 => v - 1,
            v => {
                let i = count + v;
                if i < 0 {
                    return Err(bad(format!(
                        "relative vertex index {v} reaches before the first vertex \
                         ({count} vertices so far)"
                    )));
                }
                i
            }
        };
        u32::try_from(index)
            .ok()
            .filter(|&i| i < u32::MAX)
            .ok_or_else(|| bad(format!("vertex index {value} is too large")))
    }

    fn set_group(&mut self, name: &str) {
        let index = match self.groups.iter().position(|g| g == name) {
            Some(i) => i,
            None => {
                self.groups.push(name.to_string());
                self.groups.len() - 1
            }
        };
        self.group = index as u32;
    }

    fn finish(self) -> Result<TriMesh> {
        let mut triangles = Vec::with_capacity(self.polygons.len());
        let mut face_groups = Vec::with_capacity(self.polygons.len());
        let n = self.vertices.len();
        let mut start = 0;
        for &(end, line_no, group) in &self.polygons {
            let polygon = self.corners.get(start..end).unwrap_or(&[]);
            if let Some(&v) = polygon.iter().find(|&&v| v as usize >= n) {
                return Err(Error::at_line(
                    line_no,
                    format!(
                        "face refers to vertex {} but the file has {n} vertices",
                        u64::from(v) + 1
                    ),
                ));
            }
            let before = triangles.len();
            triangulate_polygon(polygon, &self.vertices, &mut triangles);
            face_groups.resize(face_groups.len() + triangles.len() - before, group);
            start = end;
        }
        let (groups, face_groups) = drop_unused_groups(self.groups, face_groups);
        let mesh = TriMesh {
            vertices: self.vertices,
            triangles,
            face_groups,
            groups,
        };
        finish_mesh(mesh, false)
    }
}

/// Removes groups no face uses (an `o` line directly followed by a `g` line names nothing),
/// keeping the order of the others. An all-empty mesh keeps the unnamed group.
fn drop_unused_groups(groups: Vec<String>, face_groups: Vec<u32>) -> (Vec<String>, Vec<u32>) {
    let mut used = vec![false; groups.len()];
    for &g in &face_groups {
        if let Some(u) = used.get_mut(g as usize) {
            *u = true;
        }
    }
    if !used.iter().any(|&u| u) {
        return (vec![UNNAMED_GROUP.to_string()], face_groups);
    }
    let mut remap = vec![0u32; groups.len()];
    let mut kept = Vec::new();
    for (i, name) in groups.into_iter().enumerate() {
        if used[i] {
            remap[i] = kept.len() as u32;
            kept.push(name);
        }
    }
    let face_groups = face_groups
        .into_iter()
        .map(|g| remap.get(g as usize).copied().unwrap_or(0))
        .collect();
    (kept, face_groups)
}

/// A group name as an OBJ `g` line can carry it: whitespace runs become one space, control
/// characters become `_`. Names that are already in that form read back unchanged.
fn group_line_name(name: &str) -> String {
    name.split_whitespace()
        .collect::<Vec<_>>()
        .join(" ")
        .chars()
        .map(|c| if c.is_control() { '_' } else { c })
        .collect()
}

/// Writes `mesh` as OBJ to `path`, atomically (see the module documentation). Reading the file
/// gives back the same vertices, triangles and groups when the groups are numbered with the
/// unnamed group (if used) first and the others in order of first use, as the reader numbers
/// them, and their names are single-spaced. Deterministic. O(n).
pub fn write_obj(path: &Path, mesh: &TriMesh) -> Result<()> {
    write_atomic(path, |w| write_obj_to(w, mesh))
}

/// Writes `mesh` as OBJ to a writer (see [`write_obj`]).
pub fn write_obj_to(w: &mut dyn Write, mesh: &TriMesh) -> std::io::Result<()> {
    super::check_writable(mesh)?;
    writeln!(w, "# written by fascicle")?;
    writeln!(
        w,
        "# {} vertices, {} triangles",
        mesh.vertices.len(),
        mesh.len()
    )?;
    write_formatted(w, mesh.vertices.len(), |out, i| {
        let v = mesh.vertices[i];
        let _ = writeln!(out, "v {} {} {}", v.x, v.y, v.z);
    })?;
    let names: Vec<String> = mesh.groups.iter().map(|g| group_line_name(g)).collect();
    let name_of = |t: usize| {
        mesh.face_groups
            .get(t)
            .and_then(|&g| names.get(g as usize))
            .map_or(UNNAMED_GROUP, String::as_str)
    };
    write_formatted(w, mesh.len(), |out, t| {
        let name = name_of(t);
        let previous = if t == 0 {
            UNNAMED_GROUP
        } else {
            name_of(t - 1)
        };
        if name != previous {
            let _ = if name.is_empty() {
                writeln!(out, "g")
            } else {
                writeln!(out, "g {name}")
            };
        }
        let [a, b, c] = mesh.triangles[t];
        let _ = writeln!(out, "f {} {} {}", a + 1, b + 1, c + 1);
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::{capped_box, capped_box_f64};

    fn write_to_vec(mesh: &TriMesh) -> Vec<u8> {
        let mut out = Vec::new();
        write_obj_to(&mut out, mesh).unwrap();
        out
    }

    #[test]
    fn round_trip_is_exact_with_groups() {
        for m in [capped_box(), capped_box_f64()] {
            let bytes = write_to_vec(&m);
            let r = read_obj(&bytes).unwrap();
            assert_eq!(r, m);
            assert_eq!(write_to_vec(&m), bytes, "deterministic");
        }
        let text = String::from_utf8(write_to_vec(&capped_box())).unwrap();
        assert!(!text.contains("g \n") && text.contains("g origin\n"));
    }

    #[test]
    fn unnamed_faces_after_a_group_round_trip() {
        let mut m = capped_box();
        m.face_groups.swap(0, 11); // last face unnamed, first one insertion
        m.groups = vec![String::new(), "insertion".into(), "origin".into()];
        for g in &mut m.face_groups {
            *g = match *g {
                1 => 2,
                2 => 1,
                x => x,
            };
        }
        let r = read_obj(&write_to_vec(&m)).unwrap();
        assert_eq!(r, m);
    }

    #[test]
    fn quads_negative_indices_slashes_groups_and_continuations() {
        let text = b"# a cube made of quads\r\n\
            mtllib cube.mtl\n\
            v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n\
            v 0 0 1 1.0\nv 1 0 1 0.5 0.5 0.5\nv 1 1 1\nv 0 1 1\n\
            vt 0 0\nvn 0 0 1\n\
            o cube\n\
            g bottom\nusemtl red\ns off\n\
            f 1/1/1 4/1/1 3/1/1 2/1/1\n\
            g top\n\
            f -4//1 -3//1 \\\n -2//1 -1//1\n\
            g\n\
            f 1/1 2/1 6/1 5/1\nf 2 3 7 6 # right\nf 3 4 8 7\nf 4 1 5 8\n";
        let m = read_obj(text).unwrap();
        assert_eq!(m.vertices.len(), 8);
        assert_eq!(m.len(), 12);
        assert_eq!(m.groups, vec!["", "bottom", "top"]);
        assert_eq!(m.face_groups[..4], [1, 1, 2, 2]);
        assert!(m.face_groups[4..].iter().all(|&g| g == 0));
        assert_eq!(
            m.triangles[2],
            [4, 5, 6],
            "relative indices of the top face"
        );
        assert!((m.signed_volume() - 1.0).abs() < 1e-12, "outward quads");
    }

    #[test]
    fn non_convex_face_is_ear_clipped() {
        let text = b"v 1 1 0\nv 1 2 0\nv 0 2 0\nv 0 0 0\nv 2 0 0\nv 2 1 0\nf 1 2 3 4 5 6\n";
        let m = read_obj(text).unwrap();
        assert_eq!(m.len(), 4);
        assert!((m.area() - 3.0).abs() < 1e-12, "no triangle outside the L");
    }

    #[test]
    fn faces_may_refer_forward_and_object_names_are_groups() {
        let text = b"o first part\nf 1 2 3\nv 0 0 0\nv 1 0 0\nv 0 1 0\n";
        let m = read_obj(text).unwrap();
        assert_eq!(m.groups, vec!["first part"]);
        assert_eq!(m.face_groups, vec![0]);
    }

    #[test]
    fn errors_name_the_line() {
        let cases: [(&[u8], &[&str]); 7] = [
            (b"v 0 0 0\nv 1 0 0\nf 1 2\n", &["line 3", "2 vertices"]),
            (
                b"v 0 0 0\nv 1 0 0\nv 0 1 0\n\nf 1 2 4\n",
                &["line 5", "vertex 4", "3 vertices"],
            ),
            (
                b"v 0 0 0\nf 1 -2 1\n",
                &["line 2", "-2", "before the first vertex"],
            ),
            (b"v 0 0\n", &["line 1", "2 coordinates"]),
            (b"v 0 0 inf\n", &["line 1", "non-finite"]),
            (b"v 0 0 0\nf 0 1 1\n", &["line 2", "start at 1"]),
            (b"v 0 0 0\nf 1 a 1\n", &["line 2", "'a'"]),
        ];
        for (text, expected) in cases {
            let e = read_obj(text).unwrap_err().to_string();
            for x in expected {
                assert!(e.contains(x), "{e} should contain {x}");
            }
        }
        let e = read_obj(b"\x89PNG\r\n\x1a\n\0\0").unwrap_err().to_string();
        assert!(e.contains("not an OBJ file") && e.contains("PNG"), "{e}");
    }

    #[test]
    fn detection_accepts_obj_statements_after_comments() {
        assert!(looks_like_obj(b"# exported\n\nmtllib a.mtl\nv 0 0 0\n"));
        assert!(looks_like_obj(b"v 1 2 3\n"));
        assert!(!looks_like_obj(b"# only a comment\n"));
        assert!(!looks_like_obj(b"hello world\n"));
        assert!(!looks_like_obj(b"v 1 2\0"));
    }
}
