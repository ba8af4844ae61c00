//! STL (stereolithography) surfaces, binary and ASCII.
//!
//! Binary STL: an 80-byte header, a little-endian `u32` triangle count, then 50 bytes per
//! triangle (normal, three corners as `f32`, a 2-byte attribute). ASCII STL: `solid NAME`,
//! `facet normal nx ny nz` / `outer loop` / three `vertex x y z` / `endloop` / `endfacet`,
//! `endsolid NAME`. The variant is told by content: a file is binary when its size is exactly
//! 84 + 50 × count and its header is not text (many binary writers start the header with
//! `solid`, but the count and coordinates hold control bytes), and ASCII when it begins with
//! `solid` and reads as text.
//!
//! STL stores a triangle soup; [`read_stl`] welds exactly equal corners while decoding (binary:
//! in parallel over chunks of triangles), so the soup is never held as vertices, and stored
//! normals are ignored (orientation comes from the
//! corner order). Several `solid` blocks of an ASCII file become face groups named after them
//! (a `solid` without a name is the unnamed group); binary STL has no groups. Reading is O(n) expected time.

use std::io::Write;
use std::path::Path;

use glam::DVec3;
use rayon::prelude::*;

use super::tokens::{f32_le, parse_f64, show, u32_le, Tokens};
use super::{
    describe_foreign, finish_mesh, first_binary_byte, skip_bom_and_whitespace,
    starts_with_ignore_case, SNIFF_LEN,
};
use crate::error::{Error, Result};
use crate::geom::triangle;
use crate::io::write_atomic;
use crate::surface::weld::{weld_exact_parallel, ExactWelder};
use crate::surface::TriMesh;

const HEADER_LEN: usize = 80;
const PREFIX_LEN: usize = 84;
const RECORD_LEN: usize = 50;

/// Reads a binary or ASCII STL file and welds it exactly (see the module documentation).
pub fn read_stl(bytes: &[u8]) -> Result<TriMesh> {
    if bytes.is_empty() {
        return Err(Error::format(None, "not an STL file: the file is empty"));
    }
    if looks_like_ascii_stl(bytes) {
        read_ascii(bytes)
    } else {
        read_binary(bytes)
    }
}

/// True when the size is exactly that of a binary STL with the triangle count of its header.
pub fn has_binary_stl_size(bytes: &[u8]) -> bool {
    binary_size_from_header(bytes) == Some(bytes.len() as u64)
}

/// 84 + 50 × the header's triangle count, when there is a header.
fn binary_size_from_header(bytes: &[u8]) -> Option<u64> {
    let count = u32_le(bytes, HEADER_LEN)?;
    Some(PREFIX_LEN as u64 + RECORD_LEN as u64 * u64::from(count))
}

/// True when the file begins with the word `solid` and its first kilobyte is text: an ASCII
/// STL. A binary STL whose header starts with `solid` fails the text test, because its
/// triangle count holds control bytes (all four count bytes are printable only for counts
/// above 539 million, which would need a 27 GB file) and so do its coordinates.
pub fn looks_like_ascii_stl(bytes: &[u8]) -> bool {
    let head = bytes.get(..bytes.len().min(SNIFF_LEN)).unwrap_or(bytes);
    let text = skip_bom_and_whitespace(head);
    starts_with_ignore_case(text, b"solid")
        && text.get(5).is_none_or(|b| b.is_ascii_whitespace())
        && first_binary_byte(head).is_none()
}

fn read_binary(bytes: &[u8]) -> Result<TriMesh> {
    let len = bytes.len() as u64;
    let Some(expected) = binary_size_from_header(bytes) else {
        let why = match describe_foreign(bytes) {
            Some(kind) => format!("it looks like {kind}"),
            None => format!(
                "{len} bytes are too few for a binary STL (80-byte header and 4-byte triangle \
                 count) and the file does not begin with 'solid'"
            ),
        };
        return Err(Error::format(None, format!("not an STL file: {why}")));
    };
    let count = (expected - PREFIX_LEN as u64) / RECORD_LEN as u64;
    if expected != len {
        return Err(size_mismatch(bytes, count, expected));
    }
    decode_binary(bytes, count as usize)
}

/// The error for a file whose size disagrees with its binary triangle count.
fn size_mismatch(bytes: &[u8], count: u64, expected: u64) -> Error {
    let len = bytes.len() as u64;
    if let Some(kind) = describe_foreign(bytes) {
        return Error::format(None, format!("not an STL file: it looks like {kind}"));
    }
    let claim = format!(
        "the header announces {count} triangles ({expected} bytes) but the file has {len} bytes"
    );
    if len > expected {
        return Error::format(
            None,
            format!(
                "binary STL triangle count disagrees with the file size: {claim} ({} bytes \
                 too many)",
                len - expected
            ),
        );
    }
    if len.saturating_mul(2) < expected {
        return Error::format(
            None,
            format!(
                "not an STL file: it does not begin with 'solid' (ASCII STL) and, read as \
                 binary STL, {claim}"
            ),
        );
    }
    let complete = (len - PREFIX_LEN as u64) / RECORD_LEN as u64;
    let at = PREFIX_LEN as u64 + complete * RECORD_LEN as u64;
    Error::at_byte(
        at,
        format!(
            "truncated binary STL (its triangle count disagrees with the file size): {claim}; \
             triangle {complete} (0-based) is incomplete, {} of {count} triangles are missing",
            count - complete
        ),
    )
}

/// Decodes `count` binary records (the size was checked) and welds their corners exactly, in
/// parallel (see [`weld_exact_parallel`]).
fn decode_binary(bytes: &[u8], count: usize) -> Result<TriMesh> {
    let end = PREFIX_LEN + count * RECORD_LEN;
    let body = bytes.get(PREFIX_LEN..end).unwrap_or(&[]);
    if let Some(t) = body
        .par_chunks_exact(RECORD_LEN)
        .position_first(|r| (0..3).any(|k| !corner(r, k).is_finite()))
    {
        return Err(non_finite_corner(body, t));
    }
    let (vertices, ids) = weld_exact_parallel(3 * count, |i| {
        let start = (i / 3) * RECORD_LEN;
        corner(body.get(start..start + RECORD_LEN).unwrap_or(&[]), i % 3)
    });
    if u32::try_from(vertices.len()).is_err() {
        return Err(too_many_vertices());
    }
    let triangles = ids.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
    finish_mesh(TriMesh::new(vertices, triangles), true)
}

/// Corner `k` (0..3) of a 50-byte record.
#[inline]
fn corner(record: &[u8], k: usize) -> DVec3 {
    let at = 12 + 12 * k;
    let x = |o: usize| f64::from(f32_le(record, at + o).unwrap_or(0.0));
    DVec3::new(x(0), x(4), x(8))
}

/// The error for triangle `t`, which has a non-finite corner.
fn non_finite_corner(body: &[u8], t: usize) -> Error {
    let record = body.get(t * RECORD_LEN..).unwrap_or(&[]);
    let k = (0..3)
        .find(|&k| !corner(record, k).is_finite())
        .unwrap_or(0);
    let p = corner(record, k);
    let offset = PREFIX_LEN + t * RECORD_LEN + 12 + 12 * k;
    Error::at_byte(
        offset as u64,
        format!(
            "triangle {t}, corner {}: non-finite coordinate ({}, {}, {}); expected finite \
             numbers",
            k + 1,
            p.x,
            p.y,
            p.z
        ),
    )
}

fn too_many_vertices() -> Error {
    Error::format(None, "more than 4294967295 distinct vertices")
}

/// Reads ASCII STL; several `solid` blocks become face groups.
fn read_ascii(bytes: &[u8]) -> Result<TriMesh> {
    let start = bytes.len() - skip_bom_and_whitespace(bytes).len();
    let mut tokens = Tokens::new(bytes, start, 1 + count_newlines(&bytes[..start]));
    let mut parser = AsciiParser {
        tokens: &mut tokens,
        welder: ExactWelder::default(),
        triangles: Vec::new(),
    };
    // (name, first triangle) of every solid block.
    let mut blocks: Vec<(String, usize)> = Vec::new();
    while let Some(token) = parser.tokens.next_token() {
        if !token.eq_ignore_ascii_case(b"solid") {
            return Err(parser.expected("'solid'", token));
        }
        let line = parser.tokens.line();
        let name = String::from_utf8_lossy(parser.tokens.rest_of_line()).into_owned();
        blocks.push((name, parser.triangles.len()));
        parser.solid_body(line)?;
    }
    let AsciiParser {
        welder, triangles, ..
    } = parser;
    let mut mesh = TriMesh::new(welder.into_vertices(), triangles);
    if blocks.len() > 1 {
        assign_block_groups(&mut mesh, &blocks);
    }
    finish_mesh(mesh, true)
}

fn count_newlines(bytes: &[u8]) -> usize {
    bytes.iter().filter(|&&b| b == b'\n').count()
}

/// Puts the triangles of each solid block into a group named after the block (the unnamed
/// group for `solid` without a name); blocks with equal names share a group.
fn assign_block_groups(mesh: &mut TriMesh, blocks: &[(String, usize)]) {
    for (k, (name, first)) in blocks.iter().enumerate() {
        let end = blocks.get(k + 1).map_or(mesh.len(), |b| b.1);
        let g = mesh.group_index_or_insert(name);
        for slot in mesh.face_groups.get_mut(*first..end).unwrap_or(&mut []) {
            *slot = g;
        }
    }
}

struct AsciiParser<'t, 'a> {
    tokens: &'t mut Tokens<'a>,
    welder: ExactWelder,
    triangles: Vec<[u32; 3]>,
}

impl AsciiParser<'_, '_> {
    fn expected(&self, what: &str, found: &[u8]) -> Error {
        Error::at_line(
            self.tokens.line(),
            format!("expected {what}, found '{}'", show(found)),
        )
    }

    fn end_of_file(&self, what: &str) -> Error {
        Error::at_line(
            self.tokens.line(),
            format!("truncated ASCII STL: the file ends where {what} was expected"),
        )
    }

    /// The next token, which must be `keyword` (case-insensitive).
    fn keyword(&mut self, keyword: &str) -> Result<()> {
        match self.tokens.next_token() {
            Some(t) if t.eq_ignore_ascii_case(keyword.as_bytes()) => Ok(()),
            Some(t) => Err(self.expected(&format!("'{keyword}'"), t)),
            None => Err(self.end_of_file(&format!("'{keyword}'"))),
        }
    }

    fn number(&mut self, after: &str) -> Result<f64> {
        match self.tokens.next_token() {
            Some(t) => {
                parse_f64(t).ok_or_else(|| self.expected(&format!("a number after '{after}'"), t))
            }
            None => Err(self.end_of_file("a number")),
        }
    }

    /// Facets up to `endsolid` (whose name is skipped).
    fn solid_body(&mut self, solid_line: usize) -> Result<()> {
        loop {
            match self.tokens.next_token() {
                Some(t) if t.eq_ignore_ascii_case(b"facet") => self.facet()?,
                Some(t) if t.eq_ignore_ascii_case(b"endsolid") => {
                    self.tokens.skip_line();
                    return Ok(());
                }
                Some(t) => return Err(self.expected("'facet' or 'endsolid'", t)),
                None => {
                    return Err(Error::at_line(
                        self.tokens.line(),
                        format!(
                            "truncated ASCII STL: the solid of line {solid_line} has no \
                             'endsolid'"
                        ),
                    ))
                }
            }
        }
    }

    fn facet(&mut self) -> Result<()> {
        self.keyword("normal")?;
        for _ in 0..3 {
            self.number("normal")?;
        }
        self.keyword("outer")?;
        self.keyword("loop")?;
        let mut tri = [0u32; 3];
        for slot in &mut tri {
            self.keyword("vertex")?;
            let p = DVec3::new(
                self.number("vertex")?,
                self.number("vertex")?,
                self.number("vertex")?,
            );
            if !p.is_finite() {
                return Err(Error::at_line(
                    self.tokens.line(),
                    format!(
                        "non-finite vertex coordinate ({}, {}, {}); expected finite numbers",
                        p.x, p.y, p.z
                    ),
                ));
            }
            *slot = self.welder.insert(p).ok_or_else(too_many_vertices)?;
        }
        self.keyword("endloop")?;
        self.keyword("endfacet")?;
        self.triangles.push(tri);
        Ok(())
    }
}

/// The 80 header bytes fascicle writes; they do not begin with `solid`, so no reader takes
/// the file for ASCII.
fn header() -> [u8; HEADER_LEN] {
    let mut h = [0u8; HEADER_LEN];
    let text = b"binary STL written by fascicle";
    h[..text.len()].copy_from_slice(text);
    h
}

/// Writes `mesh` as binary STL to `path`, atomically.
///
/// Binary STL holds `f32` corners and no groups: face groups are lost, and `read_stl` gives
/// back the same vertices and triangles only when every coordinate is representable as `f32`
/// (otherwise they are rounded to nearest, and vertices that round to the same point merge),
/// and when the vertices are numbered in order of first use by the triangles and every
/// vertex is used (the reader numbers welded corners that way). Normals are the unit normals
/// of the corners (zero for degenerate triangles). Deterministic. O(n).
pub fn write_stl(path: &Path, mesh: &TriMesh) -> Result<()> {
    write_atomic(path, |w| write_stl_to(w, mesh))
}

/// Writes `mesh` as binary STL to a writer (see [`write_stl`]).
pub fn write_stl_to(w: &mut dyn Write, mesh: &TriMesh) -> std::io::Result<()> {
    super::check_writable(mesh)?;
    let count = u32::try_from(mesh.len()).map_err(|_| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "more than 4294967295 triangles do not fit a binary STL",
        )
    })?;
    w.write_all(&header())?;
    w.write_all(&count.to_le_bytes())?;
    let mut record = [0u8; RECORD_LEN];
    for t in 0..mesh.len() {
        let [a, b, c] = mesh.corners(t);
        let n = triangle::unit_normal(a, b, c);
        for (k, p) in [n, a, b, c].iter().enumerate() {
            for (j, x) in p.to_array().iter().enumerate() {
                let at = 12 * k + 4 * j;
                record[at..at + 4].copy_from_slice(&(*x as f32).to_le_bytes());
            }
        }
        w.write_all(&record)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::{capped_box, soup};

    fn write_to_vec(mesh: &TriMesh) -> Vec<u8> {
        let mut out = Vec::new();
        write_stl_to(&mut out, mesh).unwrap();
        out
    }

    /// A binary STL of the given corner triples, with the given header text.
    fn binary(header_text: &[u8], tris: &[[[f32; 3]; 3]]) -> Vec<u8> {
        let mut out = vec![b' '; 80];
        out[..header_text.len()].copy_from_slice(header_text);
        out.extend((tris.len() as u32).to_le_bytes());
        for t in tris {
            out.extend([0u8; 12]);
            for p in t {
                for x in p {
                    out.extend(x.to_le_bytes());
                }
            }
            out.extend([0u8; 2]);
        }
        out
    }

    #[test]
    fn binary_round_trip_gives_back_vertices_and_triangles() {
        let m = capped_box();
        let bytes = write_to_vec(&m);
        assert_eq!(bytes.len(), 84 + 50 * m.len());
        let r = read_stl(&bytes).unwrap();
        assert_eq!(r.vertices, m.vertices);
        assert_eq!(r.triangles, m.triangles);
        assert_eq!(r.groups, vec![String::new()], "binary STL has no groups");
        // Deterministic, byte for byte.
        assert_eq!(write_to_vec(&m), bytes);
    }

    #[test]
    fn soup_welds_back_to_the_closed_mesh() {
        let m = capped_box();
        let r = read_stl(&write_to_vec(&soup(&m, |_| false))).unwrap();
        assert_eq!(r.vertices.len(), m.vertices.len());
        assert_eq!(r.triangles, m.triangles);
        assert!((r.signed_volume() - m.signed_volume()).abs() < 1e-12);
    }

    #[test]
    fn binary_file_whose_header_begins_with_solid_is_read_as_binary() {
        let tri = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let tri2 = [[0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let bytes = binary(b"solid facet endsolid (a binary file)", &[tri, tri2]);
        assert!(!looks_like_ascii_stl(&bytes));
        let m = read_stl(&bytes).unwrap();
        assert_eq!(m.len(), 2);
        assert_eq!(m.vertices.len(), 4);
        assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3]]);
    }

    #[test]
    fn ascii_stl_reads_and_welds() {
        let text = b"solid cube part\n\
            facet normal 0 0 -1\n outer loop\n  vertex 0 0 0\n  vertex 0 1 0\n  vertex 1 0 0\n endloop\nendfacet\n\
            FACET NORMAL 0 0 -1\n OUTER LOOP\n  VERTEX 1 0 0\n  VERTEX 0 1 0\n  VERTEX 1 1 0\n ENDLOOP\nENDFACET\n\
            endsolid cube part\n";
        let m = read_stl(text).unwrap();
        assert_eq!(m.vertices.len(), 4);
        assert_eq!(m.triangles, vec![[0, 1, 2], [2, 1, 3]]);
        assert_eq!(m.vertices[3], DVec3::new(1.0, 1.0, 0.0));
        assert_eq!(
            m.groups,
            vec![String::new()],
            "a single solid is not a group"
        );
    }

    #[test]
    fn ascii_solids_become_groups() {
        let facet = |z: f64| {
            format!(
                "facet normal 0 0 1\nouter loop\nvertex 0 0 {z}\nvertex 1 0 {z}\nvertex 0 1 {z}\nendloop\nendfacet\n"
            )
        };
        let text = format!(
            "solid origin\n{}endsolid origin\nsolid\n{}endsolid\nsolid origin\n{}endsolid\n",
            facet(0.0),
            facet(1.0),
            facet(2.0)
        );
        let m = read_stl(text.as_bytes()).unwrap();
        assert_eq!(m.groups, vec!["", "origin"]);
        assert_eq!(m.face_groups, vec![1, 0, 1]);
        assert_eq!(m.vertices.len(), 9);
    }

    #[test]
    fn ascii_errors_name_the_line() {
        let text = b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 zero 0\n";
        let e = read_stl(text).unwrap_err().to_string();
        assert!(e.contains("line 5") && e.contains("'zero'"), "{e}");
        let text = b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 nan 0\nendloop\nendfacet\nendsolid\n";
        let e = read_stl(text).unwrap_err().to_string();
        assert!(e.contains("line 6") && e.contains("non-finite"), "{e}");
        let text = b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\n";
        let e = read_stl(text).unwrap_err().to_string();
        assert!(e.contains("no 'endsolid'"), "{e}");
    }

    #[test]
    fn binary_errors_give_byte_and_triangle() {
        let tri = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let mut bad = tri;
        bad[1][2] = f32::NAN;
        let bytes = binary(b"x", &[tri, bad]);
        let e = read_stl(&bytes).unwrap_err().to_string();
        assert!(
            e.contains("triangle 1, corner 2") && e.contains("byte 158"),
            "{e}"
        );
        bad[1][2] = f32::INFINITY;
        let e = read_stl(&binary(b"x", &[bad])).unwrap_err().to_string();
        assert!(e.contains("non-finite") && e.contains("inf"), "{e}");

        let bytes = binary(b"x", &[tri, tri, tri]);
        let e = read_stl(&bytes[..bytes.len() - 20])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("truncated binary STL") && e.contains("byte 184"),
            "{e}"
        );
        let mut long = bytes.clone();
        long.extend([0u8; 7]);
        let e = read_stl(&long).unwrap_err().to_string();
        assert!(
            e.contains("disagrees") && e.contains("7 bytes too many"),
            "{e}"
        );
    }
}
