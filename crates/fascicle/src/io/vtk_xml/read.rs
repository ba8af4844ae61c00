//! Reading VTK XML datasets (`.vtu`, `.vtp`) in every encoding VTK writers use.

use std::io::Read;
use std::path::Path;

use base64::Engine;
use glam::DVec3;

use super::xml_tree::{self, Element};
use super::{Cells, DataArray, Dataset, DatasetKind, Values};
use crate::error::{Error, Result};
use crate::io::read_file;

/// How the binary blocks of a file are laid out.
#[derive(Clone, Copy)]
struct Encoding {
    header_u64: bool,
    little_endian: bool,
    compressed: bool,
}

/// The appended section: its encoding and bytes (after the `_` marker).
struct Appended<'a> {
    base64: bool,
    data: &'a [u8],
}

/// Reads a VTK XML file.
pub fn read_dataset_file(path: &Path) -> Result<Dataset> {
    let bytes = read_file(path)?;
    read_dataset(&bytes).map_err(|e| e.with_path(path))
}

fn err(message: impl Into<String>) -> Error {
    Error::format(None, message)
}

fn element_err(e: &Element, message: impl std::fmt::Display) -> Error {
    Error::at_byte(e.position, format!("<{}>: {message}", e.name))
}

/// Splits the file into its XML part and the appended data section, if any.
fn split_appended(bytes: &[u8]) -> Result<(Vec<u8>, Option<Appended<'_>>)> {
    let Some(start) = find(bytes, b"<AppendedData") else {
        return Ok((bytes.to_vec(), None));
    };
    let tag_end = find(&bytes[start..], b">")
        .map(|i| start + i)
        .ok_or_else(|| Error::at_byte(start as u64, "unterminated <AppendedData> tag"))?;
    let tag = String::from_utf8_lossy(&bytes[start..tag_end]);
    let base64 = tag.contains("\"base64\"");
    let marker = find(&bytes[tag_end..], b"_")
        .map(|i| tag_end + i + 1)
        .ok_or_else(|| Error::at_byte(tag_end as u64, "appended data has no '_' marker"))?;
    let end = rfind(bytes, b"</AppendedData>").unwrap_or(bytes.len());
    let data = &bytes[marker..end.max(marker)];
    let mut xml = bytes[..start].to_vec();
    xml.extend_from_slice(b"</VTKFile>");
    Ok((xml, Some(Appended { base64, data })))
}

fn find(hay: &[u8], needle: &[u8]) -> Option<usize> {
    hay.windows(needle.len()).position(|w| w == needle)
}

fn rfind(hay: &[u8], needle: &[u8]) -> Option<usize> {
    hay.windows(needle.len()).rposition(|w| w == needle)
}

/// Parses VTK XML bytes (an UnstructuredGrid or PolyData file).
pub fn read_dataset(bytes: &[u8]) -> Result<Dataset> {
    if bytes.is_empty() {
        return Err(err("the file is empty"));
    }
    let (xml, appended) = split_appended(bytes)?;
    let root = xml_tree::parse(&xml).map_err(|(pos, m)| Error::at_byte(pos, m))?;
    if root.name != "VTKFile" {
        return Err(err(format!(
            "not a VTK XML file: the root element is <{}>, expected <VTKFile>",
            root.name
        )));
    }
    let kind = match root.attr("type") {
        Some("UnstructuredGrid") => DatasetKind::UnstructuredGrid,
        Some("PolyData") => DatasetKind::PolyData,
        other => {
            return Err(err(format!(
                "VTK XML type {:?} is not supported (expected UnstructuredGrid or PolyData)",
                other.unwrap_or("(missing)")
            )))
        }
    };
    let encoding = Encoding {
        header_u64: root.attr("header_type") == Some("UInt64"),
        little_endian: root.attr("byte_order") != Some("BigEndian"),
        compressed: root.attr("compressor").is_some(),
    };
    if let Some(c) = root.attr("compressor") {
        if c != "vtkZLibDataCompressor" {
            return Err(err(format!(
                "compressor {c} is not supported (only vtkZLibDataCompressor)"
            )));
        }
    }
    let ctx = Context {
        encoding,
        appended: appended.as_ref(),
    };
    let body = root
        .child(kind.tag())
        .ok_or_else(|| element_err(&root, format!("has no <{}> element", kind.tag())))?;
    let mut dataset = Dataset::new(kind);
    if let Some(fd) = body.child("FieldData") {
        dataset.field_data = read_arrays(&ctx, fd)?;
    }
    let pieces: Vec<&Element> = body.children_named("Piece").collect();
    if pieces.is_empty() {
        return Err(element_err(body, "has no <Piece>"));
    }
    for piece in pieces {
        let p = read_piece(&ctx, kind, piece)?;
        append_piece(&mut dataset, p).map_err(|m| element_err(piece, m))?;
    }
    Ok(dataset)
}

struct Context<'a> {
    encoding: Encoding,
    appended: Option<&'a Appended<'a>>,
}

fn read_piece(ctx: &Context, kind: DatasetKind, piece: &Element) -> Result<Dataset> {
    let count = |attr: &str| -> Result<usize> {
        match piece.attr(attr) {
            None => Ok(0),
            Some(s) => s
                .trim()
                .parse::<usize>()
                .map_err(|_| element_err(piece, format!("{attr}=\"{s}\" is not a count"))),
        }
    };
    let n_points = count("NumberOfPoints")?;
    let mut d = Dataset::new(kind);
    if let Some(points) = piece.child("Points") {
        let arr = points
            .child("DataArray")
            .ok_or_else(|| element_err(points, "has no <DataArray>"))?;
        let a = read_array(ctx, arr)?;
        if a.components != 3 || a.tuples() != n_points {
            return Err(element_err(
                arr,
                format!(
                    "points: expected {n_points} tuples of 3 components, found {} of {}",
                    a.tuples(),
                    a.components
                ),
            ));
        }
        let v = a.values.to_f64();
        d.points = v
            .chunks_exact(3)
            .map(|c| DVec3::new(c[0], c[1], c[2]))
            .collect();
        if let Some(i) = d.points.iter().position(|p| !p.is_finite()) {
            return Err(element_err(
                arr,
                format!("point {i} has a non-finite coordinate"),
            ));
        }
    } else if n_points > 0 {
        return Err(element_err(piece, "has points but no <Points>"));
    }
    match kind {
        DatasetKind::UnstructuredGrid => {
            let n_cells = count("NumberOfCells")?;
            if n_cells > 0 {
                let cells = piece
                    .child("Cells")
                    .ok_or_else(|| element_err(piece, "has cells but no <Cells>"))?;
                d.cells = read_cells(ctx, cells, n_cells, n_points)?;
                let types = named_array(ctx, cells, "types")?;
                d.cell_types = types
                    .values
                    .to_i64()
                    .and_then(|v| v.into_iter().map(|t| u8::try_from(t).ok()).collect())
                    .ok_or_else(|| element_err(cells, "cell types are not small integers"))?;
                if d.cell_types.len() != n_cells {
                    return Err(element_err(cells, "types do not match NumberOfCells"));
                }
            }
        }
        DatasetKind::PolyData => {
            for (tag, attr) in [
                ("Verts", "NumberOfVerts"),
                ("Lines", "NumberOfLines"),
                ("Strips", "NumberOfStrips"),
                ("Polys", "NumberOfPolys"),
            ] {
                let n = count(attr)?;
                if n == 0 {
                    continue;
                }
                let e = piece
                    .child(tag)
                    .ok_or_else(|| element_err(piece, format!("{attr}={n} but no <{tag}>")))?;
                let cells = read_cells(ctx, e, n, n_points)?;
                match tag {
                    "Verts" => d.verts = cells,
                    "Lines" => d.lines = cells,
                    "Strips" => d.strips = cells,
                    _ => d.polys = cells,
                }
            }
        }
    }
    let n_cells = d.cell_count();
    for (tag, n, target) in [
        ("PointData", n_points, &mut d.point_data),
        ("CellData", n_cells, &mut d.cell_data),
    ] {
        if let Some(e) = piece.child(tag) {
            let arrays = read_arrays(ctx, e)?;
            if let Some(bad) = arrays.iter().find(|a| a.tuples() != n) {
                return Err(element_err(
                    e,
                    format!(
                        "array {:?} has {} tuples, expected {n}",
                        bad.name,
                        bad.tuples()
                    ),
                ));
            }
            *target = arrays;
        }
    }
    Ok(d)
}

fn named_array(ctx: &Context, parent: &Element, name: &str) -> Result<DataArray> {
    let e = parent
        .children_named("DataArray")
        .find(|a| a.attr("Name") == Some(name))
        .ok_or_else(|| element_err(parent, format!("has no DataArray named {name:?}")))?;
    read_array(ctx, e)
}

fn read_cells(ctx: &Context, e: &Element, n: usize, n_points: usize) -> Result<Cells> {
    let conn = named_array(ctx, e, "connectivity")?
        .values
        .to_i64()
        .ok_or_else(|| element_err(e, "connectivity is not integer"))?;
    let offsets = named_array(ctx, e, "offsets")?
        .values
        .to_i64()
        .ok_or_else(|| element_err(e, "offsets are not integer"))?;
    if offsets.len() != n {
        return Err(element_err(
            e,
            format!("{} offsets for {n} cells", offsets.len()),
        ));
    }
    let mut prev = 0i64;
    for (i, &o) in offsets.iter().enumerate() {
        if o < prev || o as usize > conn.len() {
            return Err(element_err(
                e,
                format!("offset {i} ({o}) is out of order or range"),
            ));
        }
        prev = o;
    }
    if let Some(i) = conn.iter().position(|&c| c < 0 || c as usize >= n_points) {
        return Err(element_err(
            e,
            format!(
                "connectivity entry {i} refers to point {} but there are {n_points} points",
                conn[i]
            ),
        ));
    }
    Ok(Cells {
        connectivity: conn,
        offsets,
    })
}

fn read_arrays(ctx: &Context, parent: &Element) -> Result<Vec<DataArray>> {
    parent
        .children_named("DataArray")
        .map(|e| read_array(ctx, e))
        .collect()
}

/// Scalar types of VTK data arrays and their byte sizes.
#[derive(Clone, Copy)]
enum Scalar {
    F64,
    F32,
    I64,
    I32,
    I16,
    I8,
    U64,
    U32,
    U16,
    U8,
}

impl Scalar {
    fn parse(name: &str) -> Option<Self> {
        Some(match name {
            "Float64" => Scalar::F64,
            "Float32" => Scalar::F32,
            "Int64" => Scalar::I64,
            "Int32" => Scalar::I32,
            "Int16" => Scalar::I16,
            "Int8" => Scalar::I8,
            "UInt64" => Scalar::U64,
            "UInt32" => Scalar::U32,
            "UInt16" => Scalar::U16,
            "UInt8" => Scalar::U8,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Scalar::F64 | Scalar::I64 | Scalar::U64 => 8,
            Scalar::F32 | Scalar::I32 | Scalar::U32 => 4,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I8 | Scalar::U8 => 1,
        }
    }

    /// Decodes raw bytes into [`Values`].
    fn decode(self, bytes: &[u8], little: bool) -> Values {
        macro_rules! conv {
            ($t:ty, $n:expr) => {
                bytes
                    .chunks_exact($n)
                    .map(|c| {
                        let a: [u8; $n] = c.try_into().unwrap_or([0; $n]);
                        if little {
                            <$t>::from_le_bytes(a)
                        } else {
                            <$t>::from_be_bytes(a)
                        }
                    })
                    .collect::<Vec<$t>>()
            };
        }
        match self {
            Scalar::F64 => Values::F64(conv!(f64, 8)),
            Scalar::F32 => Values::F32(conv!(f32, 4)),
            Scalar::I64 => Values::I64(conv!(i64, 8)),
            Scalar::I32 => Values::I32(conv!(i32, 4)),
            Scalar::I16 => Values::I32(conv!(i16, 2).into_iter().map(i32::from).collect()),
            Scalar::I8 => Values::I32(bytes.iter().map(|&b| b as i8 as i32).collect()),
            Scalar::U64 => Values::U64(conv!(u64, 8)),
            Scalar::U32 => Values::I64(conv!(u32, 4).into_iter().map(i64::from).collect()),
            Scalar::U16 => Values::I32(conv!(u16, 2).into_iter().map(i32::from).collect()),
            Scalar::U8 => Values::U8(bytes.to_vec()),
        }
    }

    /// Parses ASCII numbers into [`Values`].
    fn parse_ascii(self, text: &str) -> std::result::Result<Values, String> {
        let words = text.split_ascii_whitespace();
        fn all<T: std::str::FromStr>(
            words: std::str::SplitAsciiWhitespace,
        ) -> std::result::Result<Vec<T>, String> {
            words
                .enumerate()
                .map(|(i, w)| {
                    w.parse::<T>().map_err(|_| {
                        format!("value {i} ({w:?}) is not a number of the array's type")
                    })
                })
                .collect()
        }
        Ok(match self {
            Scalar::F64 | Scalar::F32 => Values::F64(all::<f64>(words)?),
            Scalar::U64 => Values::U64(all::<u64>(words)?),
            Scalar::U8 => Values::U8(all::<u8>(words)?),
            _ => Values::I64(all::<i64>(words)?),
        })
    }
}

fn read_array(ctx: &Context, e: &Element) -> Result<DataArray> {
    let type_name = e
        .attr("type")
        .ok_or_else(|| element_err(e, "DataArray has no type"))?;
    let scalar = Scalar::parse(type_name)
        .ok_or_else(|| element_err(e, format!("data type {type_name} is not supported")))?;
    let components = match e.attr("NumberOfComponents") {
        None => 1,
        Some(s) => s
            .trim()
            .parse::<usize>()
            .ok()
            .filter(|&c| (1..=64).contains(&c))
            .ok_or_else(|| element_err(e, format!("NumberOfComponents=\"{s}\" is invalid")))?,
    };
    let name = e.attr("Name").unwrap_or("").to_string();
    let format = e.attr("format").unwrap_or("ascii");
    let values = match format {
        "ascii" => scalar.parse_ascii(&e.text).map_err(|m| element_err(e, m))?,
        "binary" => {
            let text: Vec<u8> = e
                .text
                .bytes()
                .filter(|b| !b.is_ascii_whitespace())
                .collect();
            let raw = decode_base64_block(&text, ctx.encoding).map_err(|m| element_err(e, m))?;
            decode_checked(scalar, &raw, ctx.encoding, e)?
        }
        "appended" => {
            let app = ctx.appended.ok_or_else(|| {
                element_err(e, "format=appended but the file has no <AppendedData>")
            })?;
            let offset: usize = e
                .attr("offset")
                .and_then(|s| s.trim().parse().ok())
                .ok_or_else(|| element_err(e, "appended DataArray without a valid offset"))?;
            let data = app.data.get(offset..).ok_or_else(|| {
                element_err(e, format!("offset {offset} is past the appended data"))
            })?;
            let raw = if app.base64 {
                decode_base64_block(data, ctx.encoding)
            } else {
                decode_raw_block(data, ctx.encoding)
            }
            .map_err(|m| element_err(e, m))?;
            decode_checked(scalar, &raw, ctx.encoding, e)?
        }
        other => return Err(element_err(e, format!("format {other:?} is not supported"))),
    };
    if values.len() % components != 0 {
        return Err(element_err(
            e,
            format!(
                "array {name:?} has {} values, not a multiple of {components} components",
                values.len()
            ),
        ));
    }
    Ok(DataArray {
        name,
        components,
        values,
    })
}

fn decode_checked(scalar: Scalar, raw: &[u8], enc: Encoding, e: &Element) -> Result<Values> {
    if raw.len() % scalar.size() != 0 {
        return Err(element_err(
            e,
            format!("{} bytes is not a whole number of values", raw.len()),
        ));
    }
    Ok(scalar.decode(raw, enc.little_endian))
}

fn header_width(enc: Encoding) -> usize {
    if enc.header_u64 {
        8
    } else {
        4
    }
}

fn read_uint(bytes: &[u8], enc: Encoding) -> Option<u64> {
    let w = header_width(enc);
    let b = bytes.get(..w)?;
    Some(match (w, enc.little_endian) {
        (8, true) => u64::from_le_bytes(b.try_into().ok()?),
        (8, false) => u64::from_be_bytes(b.try_into().ok()?),
        (_, true) => u32::from_le_bytes(b.try_into().ok()?) as u64,
        (_, false) => u32::from_be_bytes(b.try_into().ok()?) as u64,
    })
}

/// Upper bound on a decompressed array: more than this many bytes in one array is refused.
const MAX_ARRAY_BYTES: u64 = 1 << 36;

fn inflate(compressed: &[u8], expected: usize) -> std::result::Result<Vec<u8>, String> {
    let mut out = Vec::with_capacity(expected.min(1 << 26));
    flate2::read::ZlibDecoder::new(compressed)
        .take(expected as u64 + 1)
        .read_to_end(&mut out)
        .map_err(|e| format!("zlib data is corrupt: {e}"))?;
    if out.len() != expected {
        return Err(format!(
            "a compressed block inflates to {} bytes, expected {expected}",
            out.len()
        ));
    }
    Ok(out)
}

/// Compressed header: `[nblocks, block_size, last_size, csize_0 .. csize_{n-1}]`.
fn compressed_header(
    bytes: &[u8],
    enc: Encoding,
) -> std::result::Result<(Vec<u64>, u64, u64), String> {
    let w = header_width(enc);
    let n = read_uint(bytes, enc).ok_or("truncated compression header")?;
    if n > (bytes.len() / w) as u64 {
        return Err(format!("compression header claims {n} blocks"));
    }
    let field = |i: usize| read_uint(&bytes[(i * w).min(bytes.len())..], enc);
    let block = field(1).ok_or("truncated compression header")?;
    let last = field(2).ok_or("truncated compression header")?;
    let sizes: Option<Vec<u64>> = (0..n as usize).map(|i| field(3 + i)).collect();
    let sizes = sizes.ok_or("truncated compression header")?;
    let total = if n == 0 {
        0
    } else {
        block
            .saturating_mul(n - 1)
            .saturating_add(if last == 0 { block } else { last })
    };
    if total > MAX_ARRAY_BYTES {
        return Err(format!("array of {total} bytes is too large"));
    }
    Ok((sizes, block, last))
}

fn inflate_blocks(
    data: &[u8],
    sizes: &[u64],
    block: u64,
    last: u64,
) -> std::result::Result<Vec<u8>, String> {
    let mut out = Vec::new();
    let mut pos = 0usize;
    for (i, &cs) in sizes.iter().enumerate() {
        let end = pos
            .checked_add(cs as usize)
            .filter(|&e| e <= data.len())
            .ok_or("compressed data is truncated")?;
        let expect = if i + 1 == sizes.len() && last != 0 {
            last
        } else {
            block
        };
        out.extend(inflate(&data[pos..end], expect as usize)?);
        pos = end;
    }
    Ok(out)
}

fn decode_raw_block(data: &[u8], enc: Encoding) -> std::result::Result<Vec<u8>, String> {
    let w = header_width(enc);
    if enc.compressed {
        let (sizes, block, last) = compressed_header(data, enc)?;
        let start = w * (3 + sizes.len());
        inflate_blocks(
            data.get(start..).ok_or("truncated block")?,
            &sizes,
            block,
            last,
        )
    } else {
        let n = read_uint(data, enc).ok_or("truncated block header")?;
        data.get(w..)
            .and_then(|d| d.get(..usize::try_from(n).ok()?))
            .map(<[u8]>::to_vec)
            .ok_or_else(|| format!("block claims {n} bytes but the data is shorter"))
    }
}

fn b64(text: &[u8]) -> std::result::Result<Vec<u8>, String> {
    base64::engine::general_purpose::STANDARD
        .decode(text)
        .map_err(|e| format!("invalid base64 data: {e}"))
}

/// Length in base64 characters of `n` bytes.
fn b64_len(n: usize) -> usize {
    n.div_ceil(3) * 4
}

fn decode_base64_block(text: &[u8], enc: Encoding) -> std::result::Result<Vec<u8>, String> {
    let w = header_width(enc);
    if enc.compressed {
        // The header is its own base64 stream; its length depends on the block count.
        let first = b64(text.get(..b64_len(w)).ok_or("truncated base64 header")?)?;
        let n = read_uint(&first, enc).ok_or("truncated base64 header")? as usize;
        if n > text.len() {
            return Err(format!("compression header claims {n} blocks"));
        }
        let hlen = b64_len(w * (3 + n));
        let header = b64(text.get(..hlen).ok_or("truncated base64 header")?)?;
        let (sizes, block, last) = compressed_header(&header, enc)?;
        let total: usize = sizes.iter().map(|&s| s as usize).sum();
        let body = text
            .get(hlen..hlen + b64_len(total).min(text.len() - hlen))
            .ok_or("truncated base64 data")?;
        inflate_blocks(&b64(body)?, &sizes, block, last)
    } else {
        // Header and data form one base64 stream.
        let first = b64(text.get(..b64_len(w)).ok_or("truncated base64 header")?)?;
        let n = read_uint(&first, enc).ok_or("truncated base64 header")?;
        if n > MAX_ARRAY_BYTES || n as usize > text.len() {
            return Err(format!("block claims {n} bytes but the data is shorter"));
        }
        let len = b64_len(w + n as usize).min(text.len());
        let all = b64(&text[..len])?;
        all.get(w..w + n as usize)
            .map(<[u8]>::to_vec)
            .ok_or_else(|| format!("block claims {n} bytes but the data is shorter"))
    }
}

/// Appends piece `p` to `d`, offsetting indices.
fn append_piece(d: &mut Dataset, p: Dataset) -> std::result::Result<(), String> {
    if d.points.is_empty() && d.cell_count() == 0 {
        let field = std::mem::take(&mut d.field_data);
        *d = p;
        d.field_data = field;
        return Ok(());
    }
    let shift = d.points.len() as i64;
    let shift_cells = |target: &mut Cells, src: Cells| {
        let base = target.connectivity.len() as i64;
        target
            .connectivity
            .extend(src.connectivity.iter().map(|&c| c + shift));
        target.offsets.extend(src.offsets.iter().map(|&o| o + base));
    };
    d.points.extend(p.points);
    shift_cells(&mut d.cells, p.cells);
    d.cell_types.extend(p.cell_types);
    shift_cells(&mut d.verts, p.verts);
    shift_cells(&mut d.lines, p.lines);
    shift_cells(&mut d.polys, p.polys);
    shift_cells(&mut d.strips, p.strips);
    merge_arrays(&mut d.point_data, p.point_data)?;
    merge_arrays(&mut d.cell_data, p.cell_data)
}

fn merge_arrays(into: &mut [DataArray], from: Vec<DataArray>) -> std::result::Result<(), String> {
    if into.len() != from.len() {
        return Err("pieces carry different data arrays".into());
    }
    for (a, b) in into.iter_mut().zip(from) {
        if a.name != b.name || a.components != b.components {
            return Err(format!("pieces disagree on array {:?}", a.name));
        }
        let mut va = a.values.to_f64();
        va.extend(b.values.to_f64());
        a.values = Values::F64(va);
    }
    Ok(())
}
