//! Stanford PLY surfaces: ASCII, binary little-endian and binary big-endian.
//!
//! Read: any scalar property types (`char uchar short ushort int uint float double` and the
//! aliases `int8 uint8 int16 uint16 int32 uint32 float32 float64`), a `vertex` element with
//! `x y z` (other properties skipped), a `face` element with a `vertex_indices` or
//! `vertex_index` list of any count and index types (polygons triangulated, see
//! `polygon.rs`), and an optional integer face property named one of
//! [`LABEL_PROPERTIES`], which becomes the face groups. Groups are named by the header's
//! `comment group N NAME` lines (fascicle writes them), otherwise by the label number.
//! Other elements and properties are skipped, in binary by their sizes. Element counts are
//! checked against the bytes left before anything is allocated. O(n).
//!
//! Write: `x y z` as `double` (exact round trip), faces as `list uchar int vertex_indices`,
//! and, when the mesh has named groups, a per-face `int label` (the group index) with a
//! `comment group N NAME` line per group.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::io::Write;
use std::path::Path;

use glam::DVec3;

use super::polygon::triangulate_polygon;
use super::tokens::{parse_f64, parse_i64, show, BinaryScalar as Scalar, Endian, Tokens};
use super::{describe_foreign, finish_mesh, write_formatted};
use crate::error::{Error, Result};
use crate::io::write_atomic;
use crate::surface::{TriMesh, UNNAMED_GROUP};

/// Face property names read as a per-face group label (integer types only).
pub const LABEL_PROPERTIES: [&str; 7] = [
    "label",
    "group",
    "region",
    "face_group",
    "group_id",
    "region_id",
    "tag",
];

/// Names of the face list property, in order of preference.
const INDEX_PROPERTIES: [&str; 2] = ["vertex_indices", "vertex_index"];

/// How a PLY body is encoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlyEncoding {
    /// `format ascii 1.0`: text, shortest round-trip decimal coordinates.
    Ascii,
    /// `format binary_little_endian 1.0` (what [`super::write_surface`] writes).
    BinaryLittleEndian,
    /// `format binary_big_endian 1.0`.
    BinaryBigEndian,
}

impl PlyEncoding {
    fn keyword(self) -> &'static str {
        match self {
            PlyEncoding::Ascii => "ascii",
            PlyEncoding::BinaryLittleEndian => "binary_little_endian",
            PlyEncoding::BinaryBigEndian => "binary_big_endian",
        }
    }

    fn endian(self) -> Option<Endian> {
        match self {
            PlyEncoding::Ascii => None,
            PlyEncoding::BinaryLittleEndian => Some(Endian::Little),
            PlyEncoding::BinaryBigEndian => Some(Endian::Big),
        }
    }
}

/// A PLY scalar type.
const TYPE_NAMES: &str =
    "char, uchar, short, ushort, int, uint, float, double, int8, uint8, int16, uint16, int32, \
     uint32, float32, float64";

/// The scalar type of a PLY type name.
fn ply_scalar(name: &[u8]) -> Option<Scalar> {
    Some(match name {
        b"char" | b"int8" => Scalar::I8,
        b"uchar" | b"uint8" => Scalar::U8,
        b"short" | b"int16" => Scalar::I16,
        b"ushort" | b"uint16" => Scalar::U16,
        b"int" | b"int32" => Scalar::I32,
        b"uint" | b"uint32" => Scalar::U32,
        b"float" | b"float32" => Scalar::F32,
        b"double" | b"float64" => Scalar::F64,
        _ => return None,
    })
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Scalar(Scalar),
    List { count: Scalar, item: Scalar },
}

#[derive(Debug, Clone)]
struct Property {
    name: String,
    kind: Kind,
}

#[derive(Debug, Clone)]
struct Element {
    name: String,
    count: u64,
    properties: Vec<Property>,
    /// Header line of the `element` statement.
    line: usize,
}

impl Element {
    fn scalar_index(&self, name: &str) -> Option<usize> {
        self.properties
            .iter()
            .position(|p| p.name == name && matches!(p.kind, Kind::Scalar(_)))
    }
}

#[derive(Debug)]
struct Header {
    encoding: PlyEncoding,
    elements: Vec<Element>,
    /// From `comment group N NAME` lines.
    group_names: BTreeMap<i64, String>,
    /// Offset and line of the first body byte.
    body_start: usize,
    body_line: usize,
}

/// Reads a PLY file (see the module documentation).
pub fn read_ply(bytes: &[u8]) -> Result<TriMesh> {
    read_ply_noted(bytes).map(|(mesh, _)| mesh)
}

/// [`read_ply`] and its warnings: ASCII records (one per line) that carry more values than
/// the header declares, which are ignored (VCGLIB writes texture coordinates so).
pub fn read_ply_noted(bytes: &[u8]) -> Result<(TriMesh, Vec<String>)> {
    let header = parse_header(bytes)?;
    let body = match header.encoding.endian() {
        None => read_body(
            &header,
            &mut AsciiValues {
                tokens: Tokens::new(bytes, header.body_start, header.body_line),
            },
        )?,
        Some(endian) => read_body(
            &header,
            &mut BinaryValues {
                bytes,
                pos: header.body_start,
                endian,
            },
        )?,
    };
    let warnings = body.extra.warning().into_iter().collect();
    Ok((body.into_mesh(&header.group_names)?, warnings))
}

fn parse_header(bytes: &[u8]) -> Result<Header> {
    if !bytes.starts_with(b"ply") || !matches!(bytes.get(3), Some(b'\n' | b'\r')) {
        let why = describe_foreign(bytes)
            .map(|k| format!("it looks like {k}"))
            .unwrap_or_else(|| "the first line is not 'ply'".to_string());
        return Err(Error::at_line(1, format!("not a PLY file: {why}")));
    }
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    let mut group_names = BTreeMap::new();
    let mut offset = 0;
    let mut line_no = 0;
    loop {
        line_no += 1;
        let rest = bytes.get(offset..).unwrap_or(&[]);
        let Some(len) = rest.iter().position(|&b| b == b'\n') else {
            return Err(Error::at_line(
                line_no,
                "PLY header without 'end_header' (the file ends inside the header)",
            ));
        };
        let line = rest.get(..len).unwrap_or(&[]).trim_ascii();
        offset += len + 1;
        let words: Vec<&[u8]> = line
            .split(|b| b.is_ascii_whitespace())
            .filter(|w| !w.is_empty())
            .collect();
        let bad = |m: String| Error::at_line(line_no, m);
        match words.as_slice() {
            [b"ply"] if line_no == 1 => {}
            [b"end_header"] => break,
            [b"format", kind, _version] => {
                encoding = Some(match *kind {
                    b"ascii" => PlyEncoding::Ascii,
                    b"binary_little_endian" => PlyEncoding::BinaryLittleEndian,
                    b"binary_big_endian" => PlyEncoding::BinaryBigEndian,
                    other => {
                        return Err(bad(format!(
                            "unknown PLY format '{}'; expected ascii, binary_little_endian or \
                             binary_big_endian",
                            show(other)
                        )))
                    }
                })
            }
            [b"comment", b"group", n, ..] => {
                if let Some(n) = parse_i64(n) {
                    let name = group_comment_name(line);
                    group_names.insert(n, name);
                }
            }
            [b"comment", ..] | [b"obj_info", ..] => {}
            [b"element", name, count] => {
                let count = std::str::from_utf8(count)
                    .ok()
                    .and_then(|c| c.parse::<u64>().ok())
                    .ok_or_else(|| {
                        bad(format!(
                            "expected an element count, found '{}'",
                            show(count)
                        ))
                    })?;
                elements.push(Element {
                    name: String::from_utf8_lossy(name).into_owned(),
                    count,
                    properties: Vec::new(),
                    line: line_no,
                });
            }
            [b"property", ..] => {
                let property = parse_property(&words).map_err(bad)?;
                let element = elements
                    .last_mut()
                    .ok_or_else(|| bad("'property' before any 'element'".to_string()))?;
                element.properties.push(property);
            }
            _ => return Err(bad(format!("unexpected PLY header line '{}'", show(line)))),
        }
    }
    let encoding =
        encoding.ok_or_else(|| Error::at_line(2, "PLY header without a 'format' line"))?;
    Ok(Header {
        encoding,
        elements,
        group_names,
        body_start: offset,
        body_line: line_no + 1,
    })
}

/// The NAME of a `comment group N NAME` line (trimmed; empty for the unnamed group).
fn group_comment_name(line: &[u8]) -> String {
    let mut tokens = Tokens::new(line, 0, 1);
    for _ in 0..3 {
        let _ = tokens.next_token();
    }
    String::from_utf8_lossy(tokens.rest_of_line()).into_owned()
}

fn parse_property(words: &[&[u8]]) -> std::result::Result<Property, String> {
    let scalar = |w: &[u8]| {
        ply_scalar(w).ok_or_else(|| {
            format!(
                "unknown PLY property type '{}'; expected one of {TYPE_NAMES}",
                show(w)
            )
        })
    };
    match words {
        [_, b"list", count, item, name] => Ok(Property {
            name: String::from_utf8_lossy(name).into_owned(),
            kind: Kind::List {
                count: scalar(count)?,
                item: scalar(item)?,
            },
        }),
        [_, b"list", ..] => Err("expected 'property list COUNT_TYPE ITEM_TYPE NAME'".into()),
        [_, ty, name] => Ok(Property {
            name: String::from_utf8_lossy(name).into_owned(),
            kind: Kind::Scalar(scalar(ty)?),
        }),
        _ => Err("expected 'property TYPE NAME'".into()),
    }
}

/// A source of body values: ASCII tokens or binary numbers.
trait Values {
    /// The next value of type `t`, or what went wrong.
    fn next(&mut self, t: Scalar) -> std::result::Result<f64, String>;
    /// An error at the current position.
    fn error(&self, message: String) -> Error;
    /// The fewest bytes a value of type `t` takes.
    fn min_bytes(&self, t: Scalar) -> usize;
    /// Bytes left (plus one for ASCII, whose last value needs no separator).
    fn available(&self) -> usize;
    /// Skips `n` bytes if the encoding allows it; false otherwise.
    fn skip_bytes(&mut self, n: usize) -> bool;
    /// Ends a record: ASCII skips the values left on its line and returns how many there
    /// were with the line; binary has nothing to skip.
    fn end_record(&mut self) -> Option<(usize, usize)>;
}

struct BinaryValues<'a> {
    bytes: &'a [u8],
    pos: usize,
    endian: Endian,
}

impl Values for BinaryValues<'_> {
    fn next(&mut self, t: Scalar) -> std::result::Result<f64, String> {
        let v = t
            .decode(self.bytes, self.pos, self.endian)
            .ok_or_else(|| "truncated body: the file ends inside the record".to_string())?;
        self.pos += t.size();
        Ok(v)
    }

    fn error(&self, message: String) -> Error {
        Error::at_byte(self.pos as u64, message)
    }

    fn min_bytes(&self, t: Scalar) -> usize {
        t.size()
    }

    fn available(&self) -> usize {
        self.bytes.len().saturating_sub(self.pos)
    }

    fn skip_bytes(&mut self, n: usize) -> bool {
        if n <= self.available() {
            self.pos += n;
            true
        } else {
            false
        }
    }

    fn end_record(&mut self) -> Option<(usize, usize)> {
        None
    }
}

struct AsciiValues<'a> {
    tokens: Tokens<'a>,
}

impl Values for AsciiValues<'_> {
    fn next(&mut self, t: Scalar) -> std::result::Result<f64, String> {
        let token = self
            .tokens
            .next_token()
            .ok_or_else(|| "truncated body: the file ends inside the record".to_string())?;
        let value = if t.is_integer() {
            parse_i64(token).map(|v| v as f64)
        } else {
            parse_f64(token)
        };
        value.ok_or_else(|| {
            let what = if t.is_integer() {
                "an integer"
            } else {
                "a number"
            };
            format!("expected {what}, found '{}'", show(token))
        })
    }

    fn error(&self, message: String) -> Error {
        Error::at_line(self.tokens.line(), message)
    }

    fn min_bytes(&self, _t: Scalar) -> usize {
        2
    }

    fn available(&self) -> usize {
        self.tokens.remaining() + 1
    }

    fn skip_bytes(&mut self, _n: usize) -> bool {
        false
    }

    fn end_record(&mut self) -> Option<(usize, usize)> {
        let line = self.tokens.line();
        let mut extra = 0;
        while self.tokens.next_on_line().is_some() {
            extra += 1;
        }
        (extra > 0).then_some((extra, line))
    }
}

/// The ASCII records that carried values beyond their element's properties.
#[derive(Default)]
struct ExtraValues {
    records: usize,
    values: usize,
    /// The element, line and count of the first such record.
    first: Option<(String, usize, usize)>,
}

impl ExtraValues {
    fn note(&mut self, element: &Element, found: Option<(usize, usize)>) {
        if let Some((n, line)) = found {
            self.records += 1;
            self.values += n;
            self.first
                .get_or_insert_with(|| (element.name.clone(), line, n));
        }
    }

    fn warning(&self) -> Option<String> {
        let (element, line, n) = self.first.as_ref()?;
        Some(format!(
            "{} ASCII records carry {} values beyond the properties the header declares \
             (the first, a {element} at line {line}, {n} more); they were ignored",
            self.records, self.values
        ))
    }
}

/// What the body held, before triangulation.
#[derive(Default)]
struct Body {
    vertices: Vec<DVec3>,
    /// Corners of all faces back to back, and each face's end offset into them.
    corners: Vec<u32>,
    face_ends: Vec<usize>,
    /// Per face, when the face element has a label property.
    labels: Option<Vec<i64>>,
    saw_vertex_element: bool,
    extra: ExtraValues,
}

fn read_body(header: &Header, values: &mut dyn Values) -> Result<Body> {
    let mut body = Body::default();
    for element in &header.elements {
        check_capacity(element, values)?;
        if element.name == "vertex" && !body.saw_vertex_element {
            body.saw_vertex_element = true;
            read_vertices(element, values, &mut body)?;
        } else if element.name == "face" && body.face_ends.is_empty() {
            read_faces(element, values, &mut body)?;
        } else {
            skip_element(element, values)?;
        }
    }
    if !body.saw_vertex_element {
        return Err(Error::format(
            None,
            "PLY header has no 'vertex' element; expected 'element vertex N' with x, y, z",
        ));
    }
    Ok(body)
}

/// Refuses element counts the remaining bytes cannot hold, before any allocation.
fn check_capacity(element: &Element, values: &dyn Values) -> Result<()> {
    let min_record: usize = element
        .properties
        .iter()
        .map(|p| match p.kind {
            Kind::Scalar(t) => values.min_bytes(t),
            Kind::List { count, .. } => values.min_bytes(count),
        })
        .sum();
    if min_record == 0 {
        return Ok(());
    }
    let fits = (values.available() / min_record) as u64;
    if element.count > fits {
        return Err(Error::at_line(
            element.line,
            format!(
                "truncated body: element '{}' claims {} records of at least {min_record} \
                 bytes, but only {} bytes follow the header position",
                element.name,
                element.count,
                values.available()
            ),
        ));
    }
    Ok(())
}

fn record_error(values: &dyn Values, element: &Element, record: u64, problem: String) -> Error {
    values.error(format!("{} {record}: {problem}", element.name))
}

fn read_vertices(element: &Element, values: &mut dyn Values, body: &mut Body) -> Result<()> {
    let xyz = ["x", "y", "z"].map(|n| element.scalar_index(n));
    let [Some(ix), Some(iy), Some(iz)] = xyz else {
        return Err(Error::at_line(
            element.line,
            "PLY vertex element lacks scalar properties x, y and z",
        ));
    };
    if element.count > u64::from(u32::MAX) {
        return Err(Error::at_line(
            element.line,
            "more than 4294967295 vertices",
        ));
    }
    body.vertices.reserve(element.count as usize);
    let mut p = [0.0; 3];
    for record in 0..element.count {
        for (i, property) in element.properties.iter().enumerate() {
            let v = read_property(property, values)
                .map_err(|m| record_error(values, element, record, m))?;
            if let Some(k) = [ix, iy, iz].iter().position(|&j| j == i) {
                p[k] = v;
            }
        }
        body.extra.note(element, values.end_record());
        let q = DVec3::from_array(p);
        if !q.is_finite() {
            return Err(record_error(
                values,
                element,
                record,
                format!("non-finite coordinate ({}, {}, {})", q.x, q.y, q.z),
            ));
        }
        body.vertices.push(q);
    }
    Ok(())
}

/// Reads a property and returns its value (a list's values are discarded; 0 is returned).
fn read_property(property: &Property, values: &mut dyn Values) -> std::result::Result<f64, String> {
    match property.kind {
        Kind::Scalar(t) => values.next(t),
        Kind::List { count, item } => {
            let n = list_len(values, count, item)?;
            for _ in 0..n {
                values.next(item)?;
            }
            Ok(0.0)
        }
    }
}

/// Reads a list's length and checks that the bytes left can hold it.
fn list_len(
    values: &mut dyn Values,
    count: Scalar,
    item: Scalar,
) -> std::result::Result<usize, String> {
    let n = values.next(count)?;
    if n < 0.0 || n.fract() != 0.0 {
        return Err(format!("list length {n} is not a non-negative integer"));
    }
    if n * values.min_bytes(item) as f64 > values.available() as f64 {
        return Err(format!(
            "truncated body: a list of {n} values does not fit in the {} bytes left",
            values.available()
        ));
    }
    Ok(n as usize)
}

fn read_faces(element: &Element, values: &mut dyn Values, body: &mut Body) -> Result<()> {
    let list = INDEX_PROPERTIES
        .iter()
        .find_map(|name| {
            element
                .properties
                .iter()
                .position(|p| p.name == *name && matches!(p.kind, Kind::List { .. }))
        })
        .or_else(|| {
            let lists: Vec<usize> = (0..element.properties.len())
                .filter(|&i| matches!(element.properties[i].kind, Kind::List { .. }))
                .collect();
            (lists.len() == 1).then(|| lists[0])
        })
        .ok_or_else(|| {
            Error::at_line(
                element.line,
                "PLY face element has no 'vertex_indices' (or 'vertex_index') list property",
            )
        })?;
    let label = element.properties.iter().position(|p| {
        LABEL_PROPERTIES.contains(&p.name.as_str())
            && matches!(p.kind, Kind::Scalar(t) if t.is_integer())
    });
    let count = element.count as usize; // fits: checked against the bytes left
    body.face_ends.reserve(count);
    let mut labels = label.map(|_| Vec::with_capacity(count));
    for record in 0..element.count {
        for (i, property) in element.properties.iter().enumerate() {
            let result = if i == list {
                read_face_corners(property, values, &mut body.corners)
            } else {
                read_property(property, values).map(|v| {
                    if let (Some(l), true) = (labels.as_mut(), Some(i) == label) {
                        l.push(v as i64);
                    }
                })
            };
            result.map_err(|m| record_error(values, element, record, m))?;
        }
        body.extra.note(element, values.end_record());
        body.face_ends.push(body.corners.len());
    }
    body.labels = labels;
    Ok(())
}

fn read_face_corners(
    property: &Property,
    values: &mut dyn Values,
    corners: &mut Vec<u32>,
) -> std::result::Result<(), String> {
    let Kind::List { count, item } = property.kind else {
        return Err("the face index property is not a list".into());
    };
    let n = list_len(values, count, item)?;
    if n < 3 {
        return Err(format!("face has {n} vertices; a face needs at least 3"));
    }
    for _ in 0..n {
        let v = values.next(item)?;
        if v < 0.0 || v.fract() != 0.0 || v >= f64::from(u32::MAX) {
            return Err(format!("vertex index {v} is not a valid index"));
        }
        corners.push(v as u32);
    }
    Ok(())
}

fn skip_element(element: &Element, values: &mut dyn Values) -> Result<()> {
    let fixed: Option<usize> = element
        .properties
        .iter()
        .map(|p| match p.kind {
            Kind::Scalar(t) => Some(t.size()),
            Kind::List { .. } => None,
        })
        .sum();
    if let Some(size) = fixed {
        // The capacity check bounds count × size by the bytes left.
        if values.skip_bytes(size.saturating_mul(element.count as usize)) {
            return Ok(());
        }
    }
    if element.properties.is_empty() {
        return Ok(());
    }
    for record in 0..element.count {
        for property in &element.properties {
            read_property(property, values)
                .map_err(|m| record_error(values, element, record, m))?;
        }
        values.end_record();
    }
    Ok(())
}

impl Body {
    fn into_mesh(self, group_names: &BTreeMap<i64, String>) -> Result<TriMesh> {
        let n = self.vertices.len();
        let mut triangles = Vec::with_capacity(self.face_ends.len());
        let mut face_groups = Vec::with_capacity(self.face_ends.len());
        let (groups, face_group) = match &self.labels {
            Some(labels) => label_groups(labels, group_names),
            None => (vec![UNNAMED_GROUP.to_string()], Vec::new()),
        };
        let mut start = 0;
        for (face, &end) in self.face_ends.iter().enumerate() {
            let polygon = self.corners.get(start..end).unwrap_or(&[]);
            if let Some(&v) = polygon.iter().find(|&&v| v as usize >= n) {
                return Err(Error::at_record(
                    format!("face {face}"),
                    format!("refers to vertex {v} but there are {n} vertices"),
                ));
            }
            let before = triangles.len();
            triangulate_polygon(polygon, &self.vertices, &mut triangles);
            let g = face_group.get(face).copied().unwrap_or(0);
            face_groups.resize(face_groups.len() + triangles.len() - before, g);
            start = end;
        }
        let mesh = TriMesh {
            vertices: self.vertices,
            triangles,
            face_groups,
            groups,
        };
        finish_mesh(mesh, false)
    }
}

/// Groups for per-face labels, and each face's group index.
///
/// With `comment group N NAME` lines covering labels 0..=max, groups are exactly those (so a
/// fascicle file reads back with its group order); other labels are added in ascending order,
/// named by their number.
pub(crate) fn label_groups(
    labels: &[i64],
    names: &BTreeMap<i64, String>,
) -> (Vec<String>, Vec<u32>) {
    let name_of = |l: i64| names.get(&l).cloned().unwrap_or_else(|| l.to_string());
    let mut groups: Vec<String> = Vec::new();
    let mut index: BTreeMap<i64, u32> = BTreeMap::new();
    let dense = names.first_key_value().is_some_and(|(&lo, _)| lo >= 0)
        && names
            .last_key_value()
            .is_some_and(|(&hi, _)| (hi as u64) < (names.len() as u64).saturating_mul(2) + 16);
    if dense {
        let hi = names.last_key_value().map_or(0, |(&hi, _)| hi);
        for l in 0..=hi {
            index.insert(l, groups.len() as u32);
            groups.push(name_of(l));
        }
    }
    let distinct: BTreeSet<i64> = labels.iter().copied().collect();
    for l in distinct {
        if let std::collections::btree_map::Entry::Vacant(e) = index.entry(l) {
            e.insert(groups.len() as u32);
            groups.push(name_of(l));
        }
    }
    let per_face = labels
        .iter()
        .map(|l| index.get(l).copied().unwrap_or(0))
        .collect();
    if groups.is_empty() {
        groups.push(UNNAMED_GROUP.to_string());
    }
    (groups, per_face)
}

/// A group name as a header comment can carry it (control characters become `_`).
fn comment_name(name: &str) -> String {
    name.chars()
        .map(|c| if c.is_control() { '_' } else { c })
        .collect()
}

/// Writes `mesh` as PLY to `path`, atomically (see the module documentation). Reading gives
/// back the same vertices, triangles and groups (group names lose leading and trailing
/// whitespace). Deterministic. O(n).
pub fn write_ply(path: &Path, mesh: &TriMesh, encoding: PlyEncoding) -> Result<()> {
    write_atomic(path, |w| write_ply_to(w, mesh, encoding))
}

/// Writes `mesh` as PLY to a writer (see [`write_ply`]).
pub fn write_ply_to(
    w: &mut dyn Write,
    mesh: &TriMesh,
    encoding: PlyEncoding,
) -> std::io::Result<()> {
    super::check_writable(mesh)?;
    if mesh.vertices.len() > i32::MAX as usize {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "more than 2147483647 vertices do not fit PLY int indices",
        ));
    }
    let labelled = mesh.has_named_groups();
    let mut header = String::new();
    header.push_str("ply\n");
    header.push_str(&format!("format {} 1.0\n", encoding.keyword()));
    header.push_str("comment written by fascicle\n");
    if labelled {
        for (i, g) in mesh.groups.iter().enumerate() {
            header.push_str(&format!("comment group {i} {}\n", comment_name(g)));
        }
    }
    header.push_str(&format!("element vertex {}\n", mesh.vertices.len()));
    for axis in ["x", "y", "z"] {
        header.push_str(&format!("property double {axis}\n"));
    }
    header.push_str(&format!("element face {}\n", mesh.len()));
    header.push_str("property list uchar int vertex_indices\n");
    if labelled {
        header.push_str("property int label\n");
    }
    header.push_str("end_header\n");
    w.write_all(header.as_bytes())?;
    match encoding.endian() {
        None => write_ascii_body(w, mesh, labelled),
        Some(endian) => write_binary_body(w, mesh, labelled, endian),
    }
}

fn write_ascii_body(w: &mut dyn Write, mesh: &TriMesh, labelled: bool) -> std::io::Result<()> {
    write_formatted(w, mesh.vertices.len(), |out, i| {
        let v = mesh.vertices[i];
        let _ = writeln!(out, "{} {} {}", v.x, v.y, v.z);
    })?;
    write_formatted(w, mesh.len(), |out, i| {
        let [a, b, c] = mesh.triangles[i];
        let _ = if labelled {
            writeln!(out, "3 {a} {b} {c} {}", mesh.face_groups[i])
        } else {
            writeln!(out, "3 {a} {b} {c}")
        };
    })
}

fn write_binary_body(
    w: &mut dyn Write,
    mesh: &TriMesh,
    labelled: bool,
    endian: Endian,
) -> std::io::Result<()> {
    let f64_bytes = |x: f64| match endian {
        Endian::Little => x.to_le_bytes(),
        Endian::Big => x.to_be_bytes(),
    };
    let i32_bytes = |x: i32| match endian {
        Endian::Little => x.to_le_bytes(),
        Endian::Big => x.to_be_bytes(),
    };
    let mut record = Vec::with_capacity(24);
    for v in &mesh.vertices {
        record.clear();
        for x in v.to_array() {
            record.extend_from_slice(&f64_bytes(x));
        }
        w.write_all(&record)?;
    }
    for (t, &g) in mesh.triangles.iter().zip(&mesh.face_groups) {
        record.clear();
        record.push(3u8);
        for &v in t {
            // Checked above: every index fits an i32.
            record.extend_from_slice(&i32_bytes(v as i32));
        }
        if labelled {
            record.extend_from_slice(&i32_bytes(i32::try_from(g).unwrap_or(i32::MAX)));
        }
        w.write_all(&record)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::{capped_box, capped_box_f64};

    fn write_to_vec(mesh: &TriMesh, encoding: PlyEncoding) -> Vec<u8> {
        let mut out = Vec::new();
        write_ply_to(&mut out, mesh, encoding).unwrap();
        out
    }

    const ENCODINGS: [PlyEncoding; 3] = [
        PlyEncoding::Ascii,
        PlyEncoding::BinaryLittleEndian,
        PlyEncoding::BinaryBigEndian,
    ];

    #[test]
    fn round_trip_is_exact_in_every_encoding() {
        for encoding in ENCODINGS {
            for m in [capped_box(), capped_box_f64()] {
                let bytes = write_to_vec(&m, encoding);
                assert_eq!(read_ply(&bytes).unwrap(), m, "{encoding:?}");
                assert_eq!(write_to_vec(&m, encoding), bytes, "deterministic");
            }
        }
        let header =
            String::from_utf8_lossy(&write_to_vec(&capped_box(), PlyEncoding::Ascii)).into_owned();
        assert!(
            header.contains("comment group 1 origin\n") && header.contains("property int label")
        );
    }

    #[test]
    fn unlabelled_mesh_has_no_label_property_and_keeps_unused_groups_when_labelled() {
        let mut m = capped_box();
        m.face_groups.iter_mut().for_each(|g| *g = 0);
        m.groups.truncate(1);
        let bytes = write_to_vec(&m, PlyEncoding::BinaryLittleEndian);
        assert!(!String::from_utf8_lossy(&bytes).contains("label"));
        assert_eq!(read_ply(&bytes).unwrap(), m);
        // Named but unused groups survive through the comments.
        let mut m = capped_box();
        m.groups.push("spare".into());
        assert_eq!(read_ply(&write_to_vec(&m, PlyEncoding::Ascii)).unwrap(), m);
    }

    /// A big-endian file with uchar/ushort/float vertex properties, an extra element before
    /// the faces, a `uint8 uint32` face list, a quad, extra face properties and a label.
    fn hand_written_big_endian() -> Vec<u8> {
        let mut b = b"ply\r\nformat binary_big_endian 1.0\r\ncomment hand written\r\n\
            element vertex 5\r\nproperty uchar red\r\nproperty float x\r\nproperty float y\r\n\
            property float z\r\nproperty ushort flags\r\n\
            element material 2\r\nproperty double shine\r\nproperty list uchar short codes\r\n\
            element face 2\r\nproperty list uint8 uint32 vertex_indices\r\n\
            property float quality\r\nproperty short region\r\nend_header\r\n"
            .to_vec();
        let pts = [
            [0.0f32, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.5, 0.5, 1.0],
        ];
        for p in pts {
            b.push(200);
            for x in p {
                b.extend(x.to_be_bytes());
            }
            b.extend(7u16.to_be_bytes());
        }
        for _ in 0..2 {
            b.extend(0.5f64.to_be_bytes());
            b.push(2);
            b.extend(1i16.to_be_bytes());
            b.extend(2i16.to_be_bytes());
        }
        b.push(4);
        for i in [0u32, 3, 2, 1] {
            b.extend(i.to_be_bytes());
        }
        b.extend(1.0f32.to_be_bytes());
        b.extend(7i16.to_be_bytes());
        b.push(3);
        for i in [0u32, 1, 4] {
            b.extend(i.to_be_bytes());
        }
        b.extend(1.0f32.to_be_bytes());
        b.extend((-2i16).to_be_bytes());
        b
    }

    #[test]
    fn big_endian_file_with_extra_elements_and_properties() {
        let m = read_ply(&hand_written_big_endian()).unwrap();
        assert_eq!(m.vertices.len(), 5);
        assert_eq!(m.vertices[4], DVec3::new(0.5, 0.5, 1.0));
        assert_eq!(m.len(), 3);
        assert_eq!(m.triangles[0], [0, 3, 2]);
        assert_eq!(m.triangles[2], [0, 1, 4]);
        // Labels without names: groups named by number, ascending.
        assert_eq!(m.groups, vec!["-2", "7"]);
        assert_eq!(m.face_groups, vec![1, 1, 0]);
    }

    #[test]
    fn little_endian_file_with_int_counts_and_double_coordinates() {
        let mut b = b"ply\nformat binary_little_endian 1.0\nelement vertex 3\n\
            property float64 x\nproperty float64 y\nproperty float64 z\nproperty int8 extra\n\
            element face 1\nproperty list int int vertex_index\nend_header\n"
            .to_vec();
        for p in [[0.1f64, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] {
            for x in p {
                b.extend(x.to_le_bytes());
            }
            b.push(0xff);
        }
        b.extend(3i32.to_le_bytes());
        for i in [0i32, 1, 2] {
            b.extend(i.to_le_bytes());
        }
        let m = read_ply(&b).unwrap();
        assert_eq!(m.vertices[0].x, 0.1);
        assert_eq!(m.triangles, vec![[0, 1, 2]]);
        assert_eq!(m.groups, vec![""]);
    }

    #[test]
    fn ascii_file_with_quads_labels_and_group_comments() {
        let text = b"ply\nformat ascii 1.0\ncomment group 0 side wall\ncomment group 1 cap\n\
            element vertex 4\nproperty float x\nproperty float y\nproperty float z\n\
            element face 2\nproperty list uchar int vertex_indices\nproperty uchar label\n\
            end_header\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3 1\n3 0 2 3 0\n";
        let m = read_ply(text).unwrap();
        assert_eq!(m.len(), 3);
        assert_eq!(m.groups, vec!["side wall", "cap"]);
        assert_eq!(m.face_groups, vec![1, 1, 0]);
    }

    #[test]
    fn malformed_files_give_clear_errors() {
        let head = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
        let cases: Vec<(Vec<u8>, Vec<&str>)> = vec![
            (
                b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float128 x\nend_header\n".to_vec(),
                vec!["line 4", "unknown PLY property type 'float128'"],
            ),
            (
                b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n".to_vec(),
                vec!["without 'end_header'"],
            ),
            (
                b"ply\nformat ascii 1.0\nelement face 0\nproperty list uchar int vertex_indices\nend_header\n".to_vec(),
                vec!["no 'vertex' element"],
            ),
            (format!("{head}0 0 0\n1 0 0\n0 1 0\n3 0 1\n").into_bytes(), vec!["truncated body", "face 0"]),
            (format!("{head}0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n").into_bytes(), vec!["face 0", "vertex 3", "3 vertices"]),
            (format!("{head}0 0 0\n1 0 0\n0 1 0\n2 0 1\n").into_bytes(), vec!["2 vertices"]),
            (format!("{head}0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n").into_bytes(), vec!["vertex 1", "non-finite"]),
            (format!("{head}0 0 0\n1 x 0\n0 1 0\n3 0 1 2\n").into_bytes(), vec!["line 11", "'x'"]),
            (
                head.replace("vertex 3", "vertex 4000000000").into_bytes(),
                vec!["line 3", "claims 4000000000 records"],
            ),
            (b"ply\nformat binary_middle_endian 1.0\nend_header\n".to_vec(), vec!["unknown PLY format"]),
        ];
        for (bytes, expected) in cases {
            let e = read_ply(&bytes).unwrap_err().to_string();
            for x in expected {
                assert!(e.contains(x), "{e:?} should contain {x:?}");
            }
        }
        // Truncated binary body: the error gives the byte.
        let bytes = write_to_vec(&capped_box(), PlyEncoding::BinaryLittleEndian);
        let e = read_ply(&bytes[..bytes.len() - 3]).unwrap_err().to_string();
        assert!(e.contains("truncated body") && e.contains("byte"), "{e}");
    }
}
