//! VTK legacy `.vtk` files with `DATASET POLYDATA`, ASCII or BINARY (big-endian).
//!
//! Read: `POINTS n float|double` (any numeric type), `POLYGONS` (triangulated, see
//! `polygon.rs`) and `TRIANGLE_STRIPS` (split with alternating winding), in both the
//! classic layout (`POLYGONS cells size` then `n i j k ...`) and the layout of file version 5.1
//! (`POLYGONS offsets connectivity` then `OFFSETS type` and `CONNECTIVITY type` arrays).
//! `VERTICES` and `LINES` are read past for surfaces ([`read_vtk_legacy_lines`] gives the
//! lines, for tracts). In `CELL_DATA`, a one-component integer `SCALARS` or
//! `FIELD` array becomes the face groups, named by value (an array named like one of
//! [`super::ply::LABEL_PROPERTIES`] is preferred). Other attributes and `METADATA` blocks are
//! skipped by their sizes. Other datasets are refused with what to do (an `UNSTRUCTURED_GRID`
//! is a volume mesh). Every array length is checked against the bytes left before
//! allocation. Errors give the line (ASCII) or byte (BINARY). O(n).

use glam::DVec3;

use super::ply::{label_groups, LABEL_PROPERTIES};
use super::polygon::triangulate_polygon;
use super::tokens::{parse_f64, parse_i64, show, BinaryScalar as VtkType, Endian, Tokens};
use super::{finish_mesh, starts_with_ignore_case};
use crate::error::{Error, Result};
use crate::surface::{TriMesh, UNNAMED_GROUP};

/// Reads a VTK legacy POLYDATA file (see the module documentation).
pub fn read_vtk_legacy(bytes: &[u8]) -> Result<TriMesh> {
    read_polydata(bytes)?.into_mesh()
}

/// The points and `LINES` cells (polylines, as lists of point indices, each checked against
/// the points) of a VTK legacy POLYDATA file: tractography saved from VTK tools.
pub fn read_vtk_legacy_lines(bytes: &[u8]) -> Result<(Vec<DVec3>, Vec<Vec<u32>>)> {
    let data = read_polydata(bytes)?;
    let n = data.points.len();
    let lines: Vec<Vec<u32>> = data.lines.iter().map(<[u32]>::to_vec).collect();
    if let Some(v) = lines.iter().flatten().find(|&&v| v as usize >= n) {
        return Err(Error::format(
            None,
            format!("LINES refers to point {v} but there are {n} points"),
        ));
    }
    Ok((data.points, lines))
}

fn read_polydata(bytes: &[u8]) -> Result<PolyData> {
    let mut tokens = Tokens::new(bytes, 0, 1);
    let first = tokens.rest_of_line();
    if !starts_with_ignore_case(first, b"# vtk DataFile Version") {
        return Err(Error::at_line(
            1,
            format!(
                "not a VTK legacy file: expected '# vtk DataFile Version X.Y', found '{}'",
                show(first)
            ),
        ));
    }
    let _title = tokens.rest_of_line();
    let binary = match tokens.next_token() {
        Some(t) if t.eq_ignore_ascii_case(b"ASCII") => false,
        Some(t) if t.eq_ignore_ascii_case(b"BINARY") => true,
        other => {
            return Err(Error::at_line(
                3,
                format!(
                    "expected ASCII or BINARY on line 3, found '{}'",
                    show(other.unwrap_or(b""))
                ),
            ))
        }
    };
    let mut reader = VtkReader { tokens, binary };
    reader.expect_keyword("DATASET")?;
    let dataset = reader.word("a dataset type")?;
    if !dataset.eq_ignore_ascii_case(b"POLYDATA") {
        return Err(reader.error(dataset_advice(dataset)));
    }
    reader.polydata()
}

fn dataset_advice(dataset: &[u8]) -> String {
    if dataset.eq_ignore_ascii_case(b"UNSTRUCTURED_GRID") {
        "this VTK file is an UNSTRUCTURED_GRID (a volume mesh), not a surface: extract its \
         boundary first (ParaView: Filters > Extract Surface, then save as .vtk POLYDATA, .vtp \
         or .stl)"
            .to_string()
    } else {
        format!(
            "VTK dataset {} is not a surface; expected DATASET POLYDATA",
            show(dataset)
        )
    }
}

/// The scalar type of a legacy VTK type name (any case).
fn vtk_type(name: &[u8]) -> Option<VtkType> {
    let lower = name.to_ascii_lowercase();
    Some(match lower.as_slice() {
        b"char" | b"signed_char" | b"vtktypeint8" => VtkType::I8,
        b"unsigned_char" | b"vtktypeuint8" => VtkType::U8,
        b"short" | b"vtktypeint16" => VtkType::I16,
        b"unsigned_short" | b"vtktypeuint16" => VtkType::U16,
        // vtkDataWriter writes vtkIdType arrays as 32-bit int.
        b"int" | b"vtktypeint32" | b"vtkidtype" => VtkType::I32,
        b"unsigned_int" | b"vtktypeuint32" => VtkType::U32,
        b"long" | b"vtktypeint64" => VtkType::I64,
        b"unsigned_long" | b"vtktypeuint64" => VtkType::U64,
        b"float" | b"vtktypefloat32" => VtkType::F32,
        b"double" | b"vtktypefloat64" => VtkType::F64,
        _ => return None,
    })
}

/// Cells of one section: connectivity back to back and each cell's end offset.
#[derive(Debug, Default)]
struct Cells {
    connectivity: Vec<u32>,
    ends: Vec<usize>,
}

impl Cells {
    fn iter(&self) -> impl Iterator<Item = &[u32]> {
        let starts = std::iter::once(0).chain(self.ends.iter().copied());
        starts
            .zip(self.ends.iter().copied())
            .map(|(s, e)| self.connectivity.get(s..e).unwrap_or(&[]))
    }
}

/// The POLYDATA content fascicle uses.
#[derive(Debug, Default)]
struct PolyData {
    points: Vec<DVec3>,
    /// Number of VERTICES and LINES cells (they precede polygons in cell numbering).
    leading_cells: usize,
    lines: Cells,
    polygons: Cells,
    strips: Cells,
    /// One-component integer CELL_DATA arrays: (name, values).
    cell_labels: Vec<(String, Vec<i64>)>,
}

struct VtkReader<'a> {
    tokens: Tokens<'a>,
    binary: bool,
}

impl<'a> VtkReader<'a> {
    /// An error at the last token: a byte offset in BINARY files (whose line count is lost in
    /// the binary blocks), a line in ASCII ones.
    fn error(&self, message: impl Into<String>) -> Error {
        if self.binary {
            Error::at_byte(self.tokens.token_offset() as u64, message)
        } else {
            Error::at_line(self.tokens.line(), message)
        }
    }

    fn word(&mut self, what: &str) -> Result<&'a [u8]> {
        match self.tokens.next_token() {
            Some(t) => Ok(t),
            None => Err(self.error(format!("the file ends where {what} was expected"))),
        }
    }

    fn expect_keyword(&mut self, keyword: &str) -> Result<()> {
        let t = self.word(&format!("'{keyword}'"))?;
        if t.eq_ignore_ascii_case(keyword.as_bytes()) {
            Ok(())
        } else {
            Err(self.error(format!("expected '{keyword}', found '{}'", show(t))))
        }
    }

    fn count(&mut self, what: &str) -> Result<u64> {
        let t = self.word(what)?;
        std::str::from_utf8(t)
            .ok()
            .and_then(|s| s.parse::<u64>().ok())
            .ok_or_else(|| self.error(format!("expected {what}, found '{}'", show(t))))
    }

    fn data_type(&mut self) -> Result<VtkType> {
        let t = self.word("a data type")?;
        vtk_type(t).ok_or_else(|| {
            self.error(format!(
                "unsupported VTK data type '{}'; expected unsigned_char, char, short, \
                 unsigned_short, int, unsigned_int, long, unsigned_long, float, double or \
                 vtktypeint64",
                show(t)
            ))
        })
    }

    /// The next token if it equals `keyword`, consumed; otherwise nothing is consumed.
    fn accept(&mut self, keyword: &str) -> bool {
        let mut peek = self.tokens.clone();
        match peek.next_token() {
            Some(t) if t.eq_ignore_ascii_case(keyword.as_bytes()) => {
                self.tokens = peek;
                true
            }
            _ => false,
        }
    }

    /// Reads `n` values of type `t` (ASCII tokens, or big-endian binary after the current
    /// line), refusing counts the rest of the file cannot hold.
    fn values(&mut self, n: u64, t: VtkType, what: &str) -> Result<Vec<f64>> {
        let n = self.checked_len(n, t, what)?;
        if self.binary {
            self.tokens.skip_line();
            let start = self.tokens.offset();
            let bytes = self.bytes();
            let out: Option<Vec<f64>> = (0..n)
                .map(|i| t.decode(bytes, start + i * t.size(), Endian::Big))
                .collect();
            self.tokens.seek(start + n * t.size());
            return out.ok_or_else(|| Error::at_byte(start as u64, format!("truncated {what}")));
        }
        let mut out = Vec::with_capacity(n);
        for _ in 0..n {
            let token = self.word(&format!("{what} values"))?;
            let v = if t.is_integer() {
                parse_i64(token).map(|v| v as f64)
            } else {
                parse_f64(token)
            };
            out.push(v.ok_or_else(|| {
                self.error(format!(
                    "expected a number in {what}, found '{}'",
                    show(token)
                ))
            })?);
        }
        Ok(out)
    }

    /// Skips `n` values of type `t`.
    fn skip_values(&mut self, n: u64, t: VtkType, what: &str) -> Result<()> {
        let n = self.checked_len(n, t, what)?;
        if self.binary {
            self.tokens.skip_line();
            let end = self.tokens.offset() + n * t.size();
            self.tokens.seek(end);
        } else {
            for _ in 0..n {
                self.word(&format!("{what} values"))?;
            }
        }
        Ok(())
    }

    fn checked_len(&self, n: u64, t: VtkType, what: &str) -> Result<usize> {
        let min = if self.binary { t.size() } else { 2 };
        let room = (self.tokens.remaining() as u64 + 1) / min as u64;
        if n > room {
            return Err(self.error(format!(
                "{what} claims {n} values but only {} bytes are left (truncated file?)",
                self.tokens.remaining()
            )));
        }
        Ok(n as usize)
    }

    fn bytes(&self) -> &'a [u8] {
        self.tokens.buffer()
    }

    fn polydata(&mut self) -> Result<PolyData> {
        let mut data = PolyData::default();
        let mut cell_data_seen = false;
        while let Some(keyword) = self.tokens.next_token() {
            let k = keyword.to_ascii_uppercase();
            match k.as_slice() {
                b"POINTS" => data.points = self.points()?,
                b"VERTICES" => {
                    data.leading_cells += self.cells("VERTICES")?.ends.len();
                }
                b"LINES" => {
                    let cells = self.cells("LINES")?;
                    data.leading_cells += cells.ends.len();
                    data.lines = cells;
                }
                b"POLYGONS" => data.polygons = self.cells("POLYGONS")?,
                b"TRIANGLE_STRIPS" => data.strips = self.cells("TRIANGLE_STRIPS")?,
                b"METADATA" => self.skip_metadata(),
                b"FIELD" => {
                    self.field(None)?;
                }
                b"POINT_DATA" => {
                    let n = self.count("a point count")?;
                    self.attributes(n, None)?;
                }
                b"CELL_DATA" if !cell_data_seen => {
                    cell_data_seen = true;
                    let n = self.count("a cell count")?;
                    let mut labels = Vec::new();
                    self.attributes(n, Some(&mut labels))?;
                    data.cell_labels = labels;
                }
                _ if !data.points.is_empty() => break, // trailing data fascicle does not use
                _ => {
                    return Err(self.error(format!(
                        "unexpected '{}'; expected POINTS, POLYGONS or TRIANGLE_STRIPS",
                        show(keyword)
                    )))
                }
            }
        }
        Ok(data)
    }

    fn points(&mut self) -> Result<Vec<DVec3>> {
        let n = self.count("a point count")?;
        if n > u64::from(u32::MAX) {
            return Err(self.error("more than 4294967295 points"));
        }
        let t = self.data_type()?;
        let xyz = self.values(n.saturating_mul(3), t, "POINTS")?;
        let points: Vec<DVec3> = xyz
            .chunks_exact(3)
            .map(|c| DVec3::new(c[0], c[1], c[2]))
            .collect();
        if let Some(i) = points.iter().position(|p| !p.is_finite()) {
            let p = points[i];
            return Err(self.error(format!(
                "point {i} has a non-finite coordinate ({}, {}, {})",
                p.x, p.y, p.z
            )));
        }
        Ok(points)
    }

    /// A cell section in either layout.
    fn cells(&mut self, section: &str) -> Result<Cells> {
        let a = self.count(&format!("a {section} cell count"))?;
        let b = self.count(&format!("a {section} size"))?;
        if self.accept("OFFSETS") {
            let t = self.data_type()?;
            let offsets = self.values(a, t, &format!("{section} OFFSETS"))?;
            self.expect_keyword("CONNECTIVITY")?;
            let t = self.data_type()?;
            let connectivity = self.values(b, t, &format!("{section} CONNECTIVITY"))?;
            self.cells_from_offsets(section, &offsets, &connectivity)
        } else {
            let data = self.values(b, VtkType::I32, section)?;
            self.cells_from_counts(section, a, &data)
        }
    }

    fn index(&self, section: &str, v: f64) -> Result<u32> {
        if v < 0.0 || v.fract() != 0.0 || v >= f64::from(u32::MAX) {
            return Err(self.error(format!("{section}: point index {v} is not a valid index")));
        }
        Ok(v as u32)
    }

    /// Classic layout: `n i j k ...` per cell, `cells` of them in `data`.
    fn cells_from_counts(&self, section: &str, cells: u64, data: &[f64]) -> Result<Cells> {
        let mut out = Cells::default();
        let mut i = 0;
        while i < data.len() {
            let n = data[i];
            let end = (i as f64 + 1.0 + n) as usize;
            if n < 0.0 || n.fract() != 0.0 || i as f64 + 1.0 + n > data.len() as f64 {
                return Err(self.error(format!(
                    "{section}: cell {} claims {n} points, more than the section holds",
                    out.ends.len()
                )));
            }
            for &v in data.get(i + 1..end).unwrap_or(&[]) {
                out.connectivity.push(self.index(section, v)?);
            }
            out.ends.push(out.connectivity.len());
            i = end;
        }
        if out.ends.len() as u64 != cells {
            return Err(self.error(format!(
                "{section}: the header announces {cells} cells but the data holds {}",
                out.ends.len()
            )));
        }
        Ok(out)
    }

    /// Version 5.1 layout: offsets (one more than the cells) into the connectivity.
    fn cells_from_offsets(&self, section: &str, offsets: &[f64], conn: &[f64]) -> Result<Cells> {
        let mut out = Cells::default();
        for &v in conn {
            out.connectivity.push(self.index(section, v)?);
        }
        let mut previous = 0.0;
        for (k, &o) in offsets.iter().enumerate() {
            let valid = o.fract() == 0.0 && o >= previous && o <= conn.len() as f64;
            if !valid || (k == 0 && o != 0.0) {
                return Err(self.error(format!(
                    "{section}: offset {k} ({o}) is not a non-decreasing index into the {} \
                     connectivity entries starting at 0",
                    conn.len()
                )));
            }
            if k > 0 {
                out.ends.push(o as usize);
            }
            previous = o;
        }
        if offsets.last().is_some_and(|&o| o as usize != conn.len()) {
            return Err(self.error(format!(
                "{section}: the last offset does not end the {} connectivity entries",
                conn.len()
            )));
        }
        Ok(out)
    }

    /// A METADATA block: text lines up to an empty line.
    fn skip_metadata(&mut self) {
        self.tokens.skip_line();
        loop {
            let at_end = self.tokens.remaining() == 0;
            if self.tokens.rest_of_line().is_empty() || at_end {
                break;
            }
        }
    }

    /// POINT_DATA or CELL_DATA attributes for `n` tuples; integer one-component arrays go to
    /// `labels` when given.
    fn attributes(
        &mut self,
        n: u64,
        mut labels: Option<&mut Vec<(String, Vec<i64>)>>,
    ) -> Result<()> {
        loop {
            let mut peek = self.tokens.clone();
            let Some(keyword) = peek.next_token() else {
                return Ok(());
            };
            let k = keyword.to_ascii_uppercase();
            match k.as_slice() {
                b"SCALARS" => {
                    self.tokens = peek;
                    let name = String::from_utf8_lossy(self.word("an array name")?).into_owned();
                    let t = self.data_type()?;
                    let components = match self.tokens.next_on_line() {
                        Some(c) => parse_i64(c)
                            .filter(|c| (1..=4).contains(c))
                            .ok_or_else(|| self.error("expected 1 to 4 scalar components"))?,
                        None => 1,
                    };
                    if self.accept("LOOKUP_TABLE") {
                        self.word("a lookup table name")?;
                    }
                    self.array(n, components as u64, t, &name, labels.as_deref_mut())?;
                }
                b"COLOR_SCALARS" => {
                    self.tokens = peek;
                    self.word("an array name")?;
                    let m = self.count("a component count")?;
                    let t = if self.binary {
                        VtkType::U8
                    } else {
                        VtkType::F32
                    };
                    self.skip_values(n.saturating_mul(m), t, "COLOR_SCALARS")?;
                }
                b"LOOKUP_TABLE" => {
                    self.tokens = peek;
                    self.word("a lookup table name")?;
                    let size = self.count("a table size")?;
                    let t = if self.binary {
                        VtkType::U8
                    } else {
                        VtkType::F32
                    };
                    self.skip_values(size.saturating_mul(4), t, "LOOKUP_TABLE")?;
                }
                b"VECTORS" | b"NORMALS" | b"TENSORS" | b"TENSORS6" => {
                    self.tokens = peek;
                    self.word("an array name")?;
                    let t = self.data_type()?;
                    let per = match k.as_slice() {
                        b"TENSORS" => 9,
                        b"TENSORS6" => 6,
                        _ => 3,
                    };
                    self.skip_values(n.saturating_mul(per), t, "attribute")?;
                }
                b"TEXTURE_COORDINATES" => {
                    self.tokens = peek;
                    self.word("an array name")?;
                    let dim = self.count("a dimension")?;
                    let t = self.data_type()?;
                    self.skip_values(n.saturating_mul(dim), t, "TEXTURE_COORDINATES")?;
                }
                b"GLOBAL_IDS" | b"PEDIGREE_IDS" => {
                    self.tokens = peek;
                    self.word("an array name")?;
                    let t = self.data_type()?;
                    self.skip_values(n, t, "ids")?;
                }
                b"FIELD" => {
                    self.tokens = peek;
                    self.field(labels.as_deref_mut())?;
                }
                b"METADATA" => {
                    self.tokens = peek;
                    self.skip_metadata();
                }
                _ => return Ok(()), // the next section (or data fascicle does not use)
            }
        }
    }

    /// A FIELD block: `FIELD name k`, then k arrays `name components tuples type` + data.
    fn field(&mut self, mut labels: Option<&mut Vec<(String, Vec<i64>)>>) -> Result<()> {
        self.word("a field name")?;
        let arrays = self.count("an array count")?;
        for _ in 0..arrays {
            if self.accept("METADATA") {
                self.skip_metadata();
            }
            let name = String::from_utf8_lossy(self.word("an array name")?).into_owned();
            let components = self.count("a component count")?;
            let tuples = self.count("a tuple count")?;
            let t = self.data_type()?;
            self.array(tuples, components, t, &name, labels.as_deref_mut())?;
        }
        Ok(())
    }

    /// An attribute array: kept as labels when it is a one-component integer array and
    /// labels are wanted, skipped otherwise.
    fn array(
        &mut self,
        tuples: u64,
        components: u64,
        t: VtkType,
        name: &str,
        labels: Option<&mut Vec<(String, Vec<i64>)>>,
    ) -> Result<()> {
        let total = tuples.saturating_mul(components);
        match labels {
            Some(labels) if components == 1 && t.is_integer() => {
                let values = self.values(total, t, name)?;
                labels.push((name.to_string(), values.iter().map(|&v| v as i64).collect()));
                Ok(())
            }
            _ => self.skip_values(total, t, name),
        }
    }
}

impl PolyData {
    fn into_mesh(self) -> Result<TriMesh> {
        let n = self.points.len();
        let total_cells = self.leading_cells + self.polygons.ends.len() + self.strips.ends.len();
        // Labels of the polygon and strip cells only (vertex and line cells come first).
        let labels = self
            .pick_labels(total_cells)
            .map(|l| l.get(self.leading_cells..).unwrap_or(&[]));
        let (groups, cell_group) = match labels {
            Some(l) => label_groups(l, &Default::default()),
            None => (vec![UNNAMED_GROUP.to_string()], Vec::new()),
        };
        let mut triangles = Vec::new();
        let mut face_groups = Vec::new();
        let mut cell = 0;
        for (is_strip, cells) in [(false, &self.polygons), (true, &self.strips)] {
            for corners in cells.iter() {
                if let Some(&v) = corners.iter().find(|&&v| v as usize >= n) {
                    return Err(Error::at_record(
                        format!("cell {}", self.leading_cells + cell),
                        format!("refers to point {v} but there are {n} points"),
                    ));
                }
                let before = triangles.len();
                if is_strip {
                    strip_triangles(corners, &mut triangles);
                } else {
                    triangulate_polygon(corners, &self.points, &mut triangles);
                }
                let g = cell_group.get(cell).copied().unwrap_or(0);
                face_groups.resize(face_groups.len() + triangles.len() - before, g);
                cell += 1;
            }
        }
        let mesh = TriMesh {
            vertices: self.points,
            triangles,
            face_groups,
            groups,
        };
        finish_mesh(mesh, false)
    }

    /// The CELL_DATA array used as face groups: one value per cell, a label-like name first.
    fn pick_labels(&self, total_cells: usize) -> Option<&[i64]> {
        let fitting = || {
            self.cell_labels
                .iter()
                .filter(|(_, v)| v.len() == total_cells)
        };
        fitting()
            .find(|(name, _)| {
                LABEL_PROPERTIES
                    .iter()
                    .any(|l| name.eq_ignore_ascii_case(l))
            })
            .or_else(|| fitting().next())
            .map(|(_, v)| v.as_slice())
    }
}

/// Triangles of a strip `v0 v1 v2 v3 ...`: (v0 v1 v2), (v2 v1 v3), (v2 v3 v4), ... so that all
/// share the winding of the first.
fn strip_triangles(strip: &[u32], out: &mut Vec<[u32; 3]>) {
    for (i, w) in strip.windows(3).enumerate() {
        if i % 2 == 0 {
            out.push([w[0], w[1], w[2]]);
        } else {
            out.push([w[1], w[0], w[2]]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::{capped_box, vtk_binary_5_1, vtk_classic_ascii};

    #[test]
    fn classic_ascii_with_cell_labels() {
        let m = capped_box();
        let r = read_vtk_legacy(vtk_classic_ascii(&m).as_bytes()).unwrap();
        assert_eq!(r.vertices, m.vertices);
        assert_eq!(r.triangles, m.triangles);
        assert_eq!(r.groups, vec!["0", "10", "20"]);
        assert_eq!(r.face_groups, m.face_groups);
    }

    #[test]
    fn binary_version_5_1_layout_with_metadata_and_field_labels() {
        let m = capped_box();
        let r = read_vtk_legacy(&vtk_binary_5_1(&m)).unwrap();
        assert_eq!(r.vertices, m.vertices);
        assert_eq!(r.triangles, m.triangles);
        assert_eq!(r.face_groups, m.face_groups);
        assert_eq!(r.groups, vec!["0", "1", "2"]);
    }

    #[test]
    fn binary_classic_layout_with_quads_and_a_strip() {
        let mut b =
            b"# vtk DataFile Version 2.0\nquads\nBINARY\nDATASET POLYDATA\nPOINTS 6 double\n"
                .to_vec();
        for p in [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
            [1.0, 0.0, 1.0],
        ] {
            for x in p {
                b.extend(f64::to_be_bytes(x));
            }
        }
        b.extend(b"\nLINES 1 3\n");
        for v in [2i32, 0, 1] {
            b.extend(v.to_be_bytes());
        }
        b.extend(b"\nPOLYGONS 1 5\n");
        for v in [4i32, 0, 1, 2, 3] {
            b.extend(v.to_be_bytes());
        }
        b.extend(b"\nTRIANGLE_STRIPS 1 5\n");
        for v in [4i32, 0, 1, 4, 5] {
            b.extend(v.to_be_bytes());
        }
        b.extend(b"\nCELL_DATA 3\nSCALARS group short\nLOOKUP_TABLE default\n");
        for v in [9i16, 1, 2] {
            b.extend(v.to_be_bytes());
        }
        let m = read_vtk_legacy(&b).unwrap();
        assert_eq!(m.vertices.len(), 6);
        assert_eq!(
            m.triangles,
            vec![[0, 1, 2], [0, 2, 3], [0, 1, 4], [4, 1, 5]]
        );
        assert_eq!(m.groups, vec!["1", "2"]);
        assert_eq!(m.face_groups, vec![0, 0, 1, 1]);
    }

    #[test]
    fn ascii_version_5_1_layout() {
        let text = b"# vtk DataFile Version 5.1\nt\nASCII\nDATASET POLYDATA\n\
            POINTS 4 float\n0 0 0 1 0 0 1 1 0 0 1 0\n\
            POLYGONS 3 7\nOFFSETS vtktypeint64\n0 3 7\nCONNECTIVITY vtktypeint64\n0 1 2 0 1 2 3\n";
        let m = read_vtk_legacy(text).unwrap();
        assert_eq!(m.triangles, vec![[0, 1, 2], [0, 1, 2], [0, 2, 3]]);
        assert_eq!(m.groups, vec![""]);
    }

    #[test]
    fn malformed_files_give_clear_errors() {
        let head = "# vtk DataFile Version 3.0\nx\nASCII\nDATASET POLYDATA\nPOINTS 3 float\n0 0 0 1 0 0 0 1 0\n";
        let cases: Vec<(String, Vec<&str>)> = vec![
            (
                "# vtk DataFile Version 3.0\nx\nASCII\nDATASET UNSTRUCTURED_GRID\n".into(),
                vec!["UNSTRUCTURED_GRID", "Extract Surface"],
            ),
            (format!("{head}POLYGONS 1 4\n3 0 1 7\n"), vec!["cell 0", "point 7", "3 points"]),
            (format!("{head}POLYGONS 1 4\n5 0 1 2\n"), vec!["line 8", "claims 5 points"]),
            (format!("{head}POLYGONS 2 4\n3 0 1 2\n"), vec!["announces 2 cells"]),
            ("# vtk DataFile Version 3.0\nx\nASCII\nDATASET POLYDATA\nPOINTS 4000000000 float\n0 0 0\n".into(), vec!["line 5", "claims 12000000000 values"]),
            ("# vtk DataFile Version 3.0\nx\nASCII\nDATASET POLYDATA\nPOINTS 1 float\n0 nan 0\n".into(), vec!["point 0", "non-finite"]),
            ("# vtk DataFile Version 3.0\nx\nASCII\nDATASET POLYDATA\nPOINTS 1 bit\n0 1 0\n".into(), vec!["unsupported VTK data type 'bit'"]),
            ("# vtk DataFile Version 3.0\nx\nUTF8\n".into(), vec!["expected ASCII or BINARY"]),
            (format!("{head}POLYGONS 2 6\nOFFSETS int\n0 4\nCONNECTIVITY int\n0 1 2 0 1 2\n"), vec!["last offset"]),
        ];
        for (text, expected) in cases {
            let e = read_vtk_legacy(text.as_bytes()).unwrap_err().to_string();
            for x in expected {
                assert!(e.contains(x), "{e:?} should contain {x:?}");
            }
        }
        let b = vtk_binary_5_1(&capped_box());
        let e = read_vtk_legacy(&b[..200]).unwrap_err().to_string();
        assert!(e.contains("byte"), "{e}");
    }
}
