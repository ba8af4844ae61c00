//! Parsing Gmsh MSH files, 2.2 and 4.1, ASCII or binary: the nodes, the linear triangles and
//! tetrahedra with their physical tags, and the physical names, as they are in the file.
//!
//! Follows the file format chapter of the Gmsh reference manual. Two stages build on it: the
//! volume stage assembles a tet mesh ([`crate::volume::msh`]), the surface stage a triangle
//! surface whose physical surfaces are face groups ([`crate::surface::io`]). Sizes read from the
//! file are capped by the file's length before anything is allocated; problems are
//! [`Error::Format`] naming the line or byte and what was expected.

use std::collections::BTreeMap;

use glam::DVec3;

use crate::error::{Error, Location, Result};

/// Gmsh element type of a 3-node triangle.
pub const MSH_TRIANGLE: i32 = 2;
/// Gmsh element type of a 4-node tetrahedron.
pub const MSH_TETRA: i32 = 4;

/// Number of nodes of the Gmsh element types up to 31 (0 = unknown).
fn nodes_per_element(t: i32) -> usize {
    const N: [usize; 32] = [
        0, 2, 3, 4, 4, 8, 6, 5, 3, 6, 9, 10, 27, 18, 14, 1, 8, 20, 15, 13, 9, 10, 12, 15, 15, 21,
        4, 5, 6, 20, 35, 56,
    ];
    usize::try_from(t)
        .ok()
        .and_then(|i| N.get(i).copied())
        .unwrap_or(0)
}

/// One element as read: tag, type, physical tag (0 = none), entity (dim, tag), node tags.
pub(crate) struct RawElement {
    pub tag: u64,
    pub physical: i32,
    pub nodes: [u64; 4],
}

#[derive(Default)]
pub(crate) struct Raw {
    pub format: String,
    pub names: Vec<(u8, i32, String)>,
    /// Physical tags of entities `(dim, tag)` (4.1).
    pub entity_physicals: BTreeMap<(u8, i32), Vec<i32>>,
    pub node_tags: Vec<u64>,
    pub nodes: Vec<DVec3>,
    pub tets: Vec<RawElement>,
    pub triangles: Vec<RawElement>,
    pub skipped: BTreeMap<i32, usize>,
    pub higher_order_tets: usize,
    pub notes: Vec<String>,
}

/// A cursor over MSH bytes that reads ASCII tokens and little- or big-endian binary values.
struct Cursor<'a> {
    bytes: &'a [u8],
    pos: usize,
    swap: bool,
}

impl<'a> Cursor<'a> {
    fn line_error(&self, message: impl Into<String>) -> Error {
        let line = 1 + self.bytes[..self.pos.min(self.bytes.len())]
            .iter()
            .filter(|&&b| b == b'\n')
            .count();
        Error::format(Some(Location::Line(line)), message)
    }

    fn byte_error(&self, message: impl Into<String>) -> Error {
        Error::format(Some(Location::Byte(self.pos as u64)), message)
    }

    fn remaining(&self) -> usize {
        self.bytes.len().saturating_sub(self.pos)
    }

    fn skip_space(&mut self) {
        while self.pos < self.bytes.len() && self.bytes[self.pos].is_ascii_whitespace() {
            self.pos += 1;
        }
    }

    /// The next whitespace-separated token, or None at the end.
    fn token(&mut self) -> Option<&'a str> {
        self.skip_space();
        let start = self.pos;
        while self.pos < self.bytes.len() && !self.bytes[self.pos].is_ascii_whitespace() {
            self.pos += 1;
        }
        if start == self.pos {
            None
        } else {
            std::str::from_utf8(&self.bytes[start..self.pos]).ok()
        }
    }

    fn parse_token<T: std::str::FromStr>(&mut self, what: &str) -> Result<T> {
        let at = self.pos;
        match self.token() {
            Some(t) => t.parse().map_err(|_| {
                self.pos = at;
                self.skip_space();
                self.line_error(format!("expected {what}, found '{t}'"))
            }),
            None => Err(self.line_error(format!("expected {what}, found the end of the file"))),
        }
    }

    /// The rest of the current line (after the current position), trimmed.
    fn rest_of_line(&mut self) -> &'a str {
        let start = self.pos;
        while self.pos < self.bytes.len() && self.bytes[self.pos] != b'\n' {
            self.pos += 1;
        }
        let s = std::str::from_utf8(&self.bytes[start..self.pos]).unwrap_or("");
        if self.pos < self.bytes.len() {
            self.pos += 1;
        }
        s.trim()
    }

    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8]> {
        if self.remaining() < n {
            return Err(self.byte_error(format!("file ends inside {what}")));
        }
        let s = &self.bytes[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }

    fn bin_i32(&mut self, what: &str) -> Result<i32> {
        let b: [u8; 4] = self.take(4, what)?.try_into().unwrap_or([0; 4]);
        Ok(if self.swap {
            i32::from_be_bytes(b)
        } else {
            i32::from_le_bytes(b)
        })
    }

    fn bin_u64(&mut self, what: &str) -> Result<u64> {
        let b: [u8; 8] = self.take(8, what)?.try_into().unwrap_or([0; 8]);
        Ok(if self.swap {
            u64::from_be_bytes(b)
        } else {
            u64::from_le_bytes(b)
        })
    }

    fn bin_f64(&mut self, what: &str) -> Result<f64> {
        let b: [u8; 8] = self.take(8, what)?.try_into().unwrap_or([0; 8]);
        Ok(if self.swap {
            f64::from_be_bytes(b)
        } else {
            f64::from_le_bytes(b)
        })
    }

    /// Moves past the line `$End<name>`.
    fn expect_end(&mut self, name: &str) -> Result<()> {
        let want = format!("$End{name}");
        match self.token() {
            Some(t) if t == want => Ok(()),
            Some(t) => Err(self.line_error(format!("expected {want}, found '{t}'"))),
            None => Err(self.line_error(format!("expected {want}, found the end of the file"))),
        }
    }

    /// Skips an unknown section up to its end marker.
    fn skip_section(&mut self, name: &str) -> Result<()> {
        let want = format!("$End{name}");
        let hay = &self.bytes[self.pos..];
        match hay.windows(want.len()).position(|w| w == want.as_bytes()) {
            Some(i) => {
                self.pos += i + want.len();
                Ok(())
            }
            None => Err(self.line_error(format!("section ${name} has no {want}"))),
        }
    }
}

/// Caps a count read from the file by what the remaining bytes can hold (`min_bytes` per item).
fn capped(count: u64, cur: &Cursor, min_bytes: usize, what: &str) -> Result<usize> {
    let limit = cur.remaining() / min_bytes.max(1);
    if count as u128 > limit as u128 {
        return Err(cur.line_error(format!(
            "{what} count {count} is more than the rest of the file can hold"
        )));
    }
    Ok(count as usize)
}

/// The (version, binary) of the file and the byte order of binary data.
#[derive(Clone, Copy, PartialEq)]
enum Version {
    V2,
    V4,
}

/// Parses MSH bytes: every section it knows, the others skipped with a note.
pub(crate) fn parse(bytes: &[u8]) -> Result<Raw> {
    let mut cur = Cursor {
        bytes,
        pos: 0,
        swap: false,
    };
    let mut raw = Raw::default();
    let mut format: Option<(Version, bool)> = None;
    while let Some(tok) = cur.token() {
        let Some(name) = tok.strip_prefix('$') else {
            if format.is_none() {
                return Err(
                    cur.line_error("not a Gmsh MSH file: it does not start with $MeshFormat")
                );
            }
            return Err(cur.line_error(format!("expected a $Section, found '{tok}'")));
        };
        let name = name.to_string();
        if name == "MeshFormat" {
            format = Some(mesh_format(&mut cur, &mut raw)?);
            cur.expect_end("MeshFormat")?;
            continue;
        }
        let Some((version, binary)) = format else {
            return Err(cur.line_error("not a Gmsh MSH file: it does not start with $MeshFormat"));
        };
        if binary {
            // Binary data starts right after the section line.
            cur.skip_space_to_binary();
        }
        match name.as_str() {
            "PhysicalNames" => {
                physical_names(&mut cur, &mut raw)?;
                cur.expect_end("PhysicalNames")?;
            }
            "Entities" if version == Version::V4 => {
                entities(&mut cur, &mut raw, binary)?;
                cur.expect_end("Entities")?;
            }
            "Nodes" => {
                match version {
                    Version::V2 => nodes_v2(&mut cur, &mut raw, binary)?,
                    Version::V4 => nodes_v4(&mut cur, &mut raw, binary)?,
                }
                cur.expect_end("Nodes")?;
            }
            "Elements" => {
                match version {
                    Version::V2 => elements_v2(&mut cur, &mut raw, binary)?,
                    Version::V4 => elements_v4(&mut cur, &mut raw, binary)?,
                }
                cur.expect_end("Elements")?;
            }
            other if other.starts_with("End") => {
                return Err(cur.line_error(format!("unexpected ${other}")));
            }
            other => {
                raw.notes.push(format!("skipped section ${other}"));
                cur.skip_section(other)?;
            }
        }
    }
    if format.is_none() {
        return Err(Error::format(
            None,
            "not a Gmsh MSH file: no $MeshFormat section",
        ));
    }
    Ok(raw)
}

fn mesh_format(cur: &mut Cursor, raw: &mut Raw) -> Result<(Version, bool)> {
    let version: String = cur.parse_token("the MSH version")?;
    let file_type: i32 = cur.parse_token("the file type (0 ASCII, 1 binary)")?;
    let size: i32 = cur.parse_token("the data size")?;
    let v = match version.as_str() {
        "2.2" | "2.1" | "2" | "2.0" => Version::V2,
        "4.1" => Version::V4,
        other => {
            return Err(cur.line_error(format!(
                "MSH version {other} is not supported; fascicle reads versions 2.2 and 4.1 \
                 (save from Gmsh with Mesh.MshFileVersion = 4.1 or 2.2)"
            )))
        }
    };
    if size != 8 {
        return Err(cur.line_error(format!("data size {size} is not supported (expected 8)")));
    }
    let binary = match file_type {
        0 => false,
        1 => true,
        other => return Err(cur.line_error(format!("file type {other} is neither 0 nor 1"))),
    };
    if binary {
        // One newline, then the integer 1 in the writer's byte order.
        if cur.pos < cur.bytes.len() && cur.bytes[cur.pos] == b'\r' {
            cur.pos += 1;
        }
        if cur.pos < cur.bytes.len() && cur.bytes[cur.pos] == b'\n' {
            cur.pos += 1;
        }
        let one = cur.take(4, "the byte-order mark")?;
        cur.swap = match one {
            [1, 0, 0, 0] => false,
            [0, 0, 0, 1] => true,
            _ => return Err(cur.byte_error("binary MSH without the integer 1 after the header")),
        };
    }
    raw.format = format!("{version} {}", if binary { "binary" } else { "ascii" });
    Ok((v, binary))
}

fn physical_names(cur: &mut Cursor, raw: &mut Raw) -> Result<()> {
    let n: u64 = cur.parse_token("the number of physical names")?;
    let n = capped(n, cur, 6, "physical name")?;
    for _ in 0..n {
        let dim: u8 = cur.parse_token("a physical dimension")?;
        let tag: i32 = cur.parse_token("a physical tag")?;
        let rest = cur.rest_of_line();
        let name = rest.trim_matches('"').to_string();
        raw.names.push((dim, tag, name));
    }
    Ok(())
}

/// Reads a value in ASCII or binary as a size_t.
fn size_of(cur: &mut Cursor, binary: bool, what: &str) -> Result<u64> {
    if binary {
        cur.bin_u64(what)
    } else {
        cur.parse_token(what)
    }
}

fn int_of(cur: &mut Cursor, binary: bool, what: &str) -> Result<i32> {
    if binary {
        cur.bin_i32(what)
    } else {
        cur.parse_token(what)
    }
}

fn real_of(cur: &mut Cursor, binary: bool, what: &str) -> Result<f64> {
    if binary {
        cur.bin_f64(what)
    } else {
        cur.parse_token(what)
    }
}

fn entities(cur: &mut Cursor, raw: &mut Raw, binary: bool) -> Result<()> {
    let mut counts = [0usize; 4];
    for c in &mut counts {
        let n = size_of(cur, binary, "an entity count")?;
        *c = capped(n, cur, 4, "entity")?;
    }
    for (dim, &count) in counts.iter().enumerate() {
        for _ in 0..count {
            let tag = int_of(cur, binary, "an entity tag")?;
            let coords = if dim == 0 { 3 } else { 6 };
            for _ in 0..coords {
                real_of(cur, binary, "an entity coordinate")?;
            }
            let np = size_of(cur, binary, "a number of physical tags")?;
            let np = capped(np, cur, 1, "physical tag")?;
            let mut physicals = Vec::with_capacity(np);
            for _ in 0..np {
                physicals.push(int_of(cur, binary, "a physical tag")?);
            }
            if dim > 0 {
                let nb = size_of(cur, binary, "a number of bounding entities")?;
                let nb = capped(nb, cur, 1, "bounding entity")?;
                for _ in 0..nb {
                    int_of(cur, binary, "a bounding entity tag")?;
                }
            }
            raw.entity_physicals.insert((dim as u8, tag), physicals);
        }
    }
    Ok(())
}

fn nodes_v2(cur: &mut Cursor, raw: &mut Raw, binary: bool) -> Result<()> {
    let n: u64 = cur.parse_token("the number of nodes")?;
    if binary {
        cur.skip_space_to_binary();
    }

    let n = capped(n, cur, if binary { 28 } else { 8 }, "node")?;
    raw.node_tags.reserve(n);
    raw.nodes.reserve(n);
    for _ in 0..n {
        let tag = if binary {
            let t = cur.bin_i32("a node tag")?;
            u64::try_from(t).map_err(|_| cur.byte_error(format!("negative node tag {t}")))?
        } else {
            cur.parse_token("a node tag")?
        };
        let p = read_point(cur, binary)?;
        raw.node_tags.push(tag);
        raw.nodes.push(p);
    }
    Ok(())
}

fn read_point(cur: &mut Cursor, binary: bool) -> Result<DVec3> {
    let x = real_of(cur, binary, "a coordinate")?;
    let y = real_of(cur, binary, "a coordinate")?;
    let z = real_of(cur, binary, "a coordinate")?;
    let p = DVec3::new(x, y, z);
    if !p.is_finite() {
        return Err(cur.line_error("a node has a non-finite coordinate"));
    }
    Ok(p)
}

fn nodes_v4(cur: &mut Cursor, raw: &mut Raw, binary: bool) -> Result<()> {
    let blocks = size_of(cur, binary, "the number of node blocks")?;
    let total = size_of(cur, binary, "the number of nodes")?;
    size_of(cur, binary, "the minimum node tag")?;
    size_of(cur, binary, "the maximum node tag")?;
    let blocks = capped(blocks, cur, 4, "node block")?;
    let total = capped(total, cur, if binary { 32 } else { 8 }, "node")?;
    raw.node_tags.reserve(total);
    raw.nodes.reserve(total);
    for _ in 0..blocks {
        int_of(cur, binary, "an entity dimension")?;
        int_of(cur, binary, "an entity tag")?;
        let parametric = int_of(cur, binary, "the parametric flag")?;
        if parametric != 0 {
            return Err(cur.line_error(
                "parametric node coordinates are not supported; save the mesh without \
                 Mesh.SaveParametric",
            ));
        }
        let n = size_of(cur, binary, "the number of nodes in a block")?;
        let n = capped(n, cur, if binary { 32 } else { 8 }, "node")?;
        let start = raw.node_tags.len();
        for _ in 0..n {
            raw.node_tags.push(size_of(cur, binary, "a node tag")?);
        }
        for _ in 0..n {
            let p = read_point(cur, binary)?;
            raw.nodes.push(p);
        }
        debug_assert_eq!(raw.nodes.len() - start, n);
    }
    Ok(())
}

impl Cursor<'_> {
    /// After an ASCII count line, binary data starts right after the newline.
    fn skip_space_to_binary(&mut self) {
        while self.pos < self.bytes.len() && self.bytes[self.pos] != b'\n' {
            self.pos += 1;
        }
        if self.pos < self.bytes.len() {
            self.pos += 1;
        }
    }
}

/// Records an element of type `kind` with its node tags.
fn keep_element(raw: &mut Raw, kind: i32, tag: u64, physical: i32, nodes: &[u64]) {
    match kind {
        MSH_TETRA => raw.tets.push(RawElement {
            tag,
            physical,
            nodes: [nodes[0], nodes[1], nodes[2], nodes[3]],
        }),
        MSH_TRIANGLE => raw.triangles.push(RawElement {
            tag,
            physical,
            nodes: [nodes[0], nodes[1], nodes[2], 0],
        }),
        11 | 29 | 30 | 31 => {
            raw.higher_order_tets += 1;
            *raw.skipped.entry(kind).or_default() += 1;
        }
        other => *raw.skipped.entry(other).or_default() += 1,
    }
}

fn elements_v2(cur: &mut Cursor, raw: &mut Raw, binary: bool) -> Result<()> {
    let n: u64 = cur.parse_token("the number of elements")?;
    let n = capped(n, cur, if binary { 12 } else { 6 }, "element")?;
    let mut nodes = Vec::with_capacity(64);
    if !binary {
        for _ in 0..n {
            let tag: u64 = cur.parse_token("an element tag")?;
            let kind: i32 = cur.parse_token("an element type")?;
            let ntags: usize = cur.parse_token("a number of element tags")?;
            if ntags > 64 {
                return Err(cur.line_error(format!("element {tag} has {ntags} tags")));
            }
            let mut physical = 0;
            for i in 0..ntags {
                let t: i64 = cur.parse_token("an element tag value")?;
                if i == 0 {
                    physical = i32::try_from(t).unwrap_or(0);
                }
            }
            let nn = nodes_per_element(kind);
            if nn == 0 {
                return Err(cur.line_error(format!(
                    "element {tag} has unknown type {kind}; cannot skip it in a 2.2 file"
                )));
            }
            nodes.clear();
            for _ in 0..nn {
                nodes.push(cur.parse_token::<u64>("an element node tag")?);
            }
            keep_element(raw, kind, tag, physical, &nodes);
        }
        return Ok(());
    }
    cur.skip_space_to_binary();
    let mut read = 0usize;
    while read < n {
        let kind = cur.bin_i32("an element block type")?;
        let count = cur.bin_i32("an element block size")?;
        let ntags = cur.bin_i32("an element block tag count")?;
        let nn = nodes_per_element(kind);
        let (Ok(count), Ok(ntags)) = (usize::try_from(count), usize::try_from(ntags)) else {
            return Err(cur.byte_error("negative element block size"));
        };
        if nn == 0 || count == 0 || ntags > 64 || read + count > n {
            return Err(cur.byte_error(format!(
                "bad binary element block (type {kind}, {count} elements, {ntags} tags)"
            )));
        }
        for _ in 0..count {
            let tag = cur.bin_i32("an element tag")?;
            let mut physical = 0;
            for i in 0..ntags {
                let t = cur.bin_i32("an element tag value")?;
                if i == 0 {
                    physical = t;
                }
            }
            nodes.clear();
            for _ in 0..nn {
                let t = cur.bin_i32("an element node tag")?;
                nodes.push(u64::try_from(t).map_err(|_| cur.byte_error("negative node tag"))?);
            }
            keep_element(raw, kind, u64::try_from(tag).unwrap_or(0), physical, &nodes);
        }
        read += count;
    }
    Ok(())
}

fn elements_v4(cur: &mut Cursor, raw: &mut Raw, binary: bool) -> Result<()> {
    let blocks = size_of(cur, binary, "the number of element blocks")?;
    size_of(cur, binary, "the number of elements")?;
    size_of(cur, binary, "the minimum element tag")?;
    size_of(cur, binary, "the maximum element tag")?;
    let blocks = capped(blocks, cur, 4, "element block")?;
    let mut nodes = Vec::with_capacity(64);
    for _ in 0..blocks {
        let dim = int_of(cur, binary, "an entity dimension")?;
        let entity = int_of(cur, binary, "an entity tag")?;
        let kind = int_of(cur, binary, "an element type")?;
        let n = size_of(cur, binary, "the number of elements in a block")?;
        let nn = nodes_per_element(kind);
        if nn == 0 {
            return Err(cur.line_error(format!("element type {kind} is unknown; cannot skip it")));
        }
        let n = capped(
            n,
            cur,
            if binary { 8 * (nn + 1) } else { 2 * (nn + 1) },
            "element",
        )?;
        let physical = u8::try_from(dim)
            .ok()
            .and_then(|d| raw.entity_physicals.get(&(d, entity)))
            .and_then(|p| p.first().copied())
            .unwrap_or(0);
        for _ in 0..n {
            let tag = size_of(cur, binary, "an element tag")?;
            nodes.clear();
            for _ in 0..nn {
                nodes.push(size_of(cur, binary, "an element node tag")?);
            }
            keep_element(raw, kind, tag, physical, &nodes);
        }
    }
    Ok(())
}

/// Node tags to indices into [`Raw::nodes`]: sorted once, O(log n) per look-up.
pub(crate) struct NodeIndex {
    by_tag: Vec<(u64, u32)>,
}

impl NodeIndex {
    /// The index of `tags` (the order of [`Raw::node_tags`]); a tag that appears twice is an
    /// error.
    pub fn new(tags: &[u64]) -> Result<Self> {
        let mut by_tag: Vec<(u64, u32)> = tags
            .iter()
            .enumerate()
            .map(|(i, &t)| (t, i as u32))
            .collect();
        by_tag.sort_unstable();
        if let Some(w) = by_tag.windows(2).find(|w| w[0].0 == w[1].0) {
            return Err(Error::format(
                None,
                format!("node tag {} appears twice", w[0].0),
            ));
        }
        Ok(NodeIndex { by_tag })
    }

    /// The index of node `tag`, which element `element` refers to (named in the error).
    pub fn index(&self, tag: u64, element: u64) -> Result<u32> {
        self.by_tag
            .binary_search_by_key(&tag, |x| x.0)
            .map(|i| self.by_tag[i].1)
            .map_err(|_| {
                Error::at_record(
                    format!("element {element}"),
                    format!("refers to node {tag}, which is not in $Nodes"),
                )
            })
    }
}
