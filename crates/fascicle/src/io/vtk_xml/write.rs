//! Writing VTK XML datasets in appended raw encoding.

use std::io::{self, Write};
use std::path::Path;

use super::{Cells, DataArray, Dataset, DatasetKind, Values};
use crate::error::Result;
use crate::io::write_atomic;

/// One binary block of the appended section: the array's XML attributes and its bytes.
pub(crate) struct Block<'a> {
    name: Option<&'a str>,
    type_name: &'static str,
    components: usize,
    values: BlockValues<'a>,
}

/// A writer of a block's bytes, for data that is not held as one array.
pub(crate) type WriteBytes<'a> = &'a (dyn Fn(&mut dyn Write) -> io::Result<()> + Sync + 'a);

enum BlockValues<'a> {
    Values(&'a Values),
    /// `bytes` bytes that the function writes.
    Lazy {
        bytes: usize,
        write: WriteBytes<'a>,
    },
    Points(&'a [glam::DVec3]),
    Indices(&'a [i64]),
    Types(&'a [u8]),
}

impl BlockValues<'_> {
    fn byte_len(&self) -> usize {
        match self {
            BlockValues::Values(v) => match v {
                Values::F64(x) => 8 * x.len(),
                Values::F32(x) => 4 * x.len(),
                Values::I64(x) => 8 * x.len(),
                Values::I32(x) => 4 * x.len(),
                Values::U64(x) => 8 * x.len(),
                Values::U8(x) => x.len(),
            },
            BlockValues::Points(p) => 24 * p.len(),
            BlockValues::Indices(i) => 8 * i.len(),
            BlockValues::Types(t) => t.len(),
            BlockValues::Lazy { bytes, .. } => *bytes,
        }
    }

    fn write_bytes(&self, w: &mut dyn Write) -> io::Result<()> {
        match self {
            BlockValues::Values(v) => match v {
                Values::F64(x) => write_le(w, x, |v| v.to_le_bytes()),
                Values::F32(x) => write_le(w, x, |v| v.to_le_bytes()),
                Values::I64(x) => write_le(w, x, |v| v.to_le_bytes()),
                Values::I32(x) => write_le(w, x, |v| v.to_le_bytes()),
                Values::U64(x) => write_le(w, x, |v| v.to_le_bytes()),
                Values::U8(x) => w.write_all(x),
            },
            BlockValues::Points(p) => {
                // Through a modest buffer, not a flat copy of every coordinate.
                let mut buf = Vec::with_capacity(24 * p.len().min(1 << 16));
                for chunk in p.chunks(1 << 16) {
                    buf.clear();
                    for q in chunk {
                        for v in q.to_array() {
                            buf.extend_from_slice(&v.to_le_bytes());
                        }
                    }
                    w.write_all(&buf)?;
                }
                Ok(())
            }
            BlockValues::Indices(i) => write_le(w, i, |v| v.to_le_bytes()),
            BlockValues::Types(t) => w.write_all(t),
            BlockValues::Lazy { write, .. } => write(w),
        }
    }
}

impl<'a> Block<'a> {
    /// The block of a data array.
    pub(crate) fn of_array(a: &'a DataArray) -> Self {
        array_block(a)
    }

    /// A block of `bytes` bytes written by `write`: `count` values of VTK type `type_name`
    /// with `components` components each.
    pub(crate) fn lazy(
        name: &'a str,
        type_name: &'static str,
        components: usize,
        bytes: usize,
        write: WriteBytes<'a>,
    ) -> Self {
        Block {
            name: Some(name),
            type_name,
            components,
            values: BlockValues::Lazy { bytes, write },
        }
    }
}

/// Writes numbers little endian through a modest buffer.
fn write_le<T: Copy, const N: usize>(
    w: &mut dyn Write,
    values: &[T],
    to_bytes: impl Fn(T) -> [u8; N],
) -> io::Result<()> {
    let mut buf = Vec::with_capacity(N * values.len().min(1 << 16));
    for chunk in values.chunks(1 << 16) {
        buf.clear();
        for &v in chunk {
            buf.extend_from_slice(&to_bytes(v));
        }
        w.write_all(&buf)?;
    }
    Ok(())
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn array_block(a: &DataArray) -> Block<'_> {
    Block {
        name: Some(&a.name),
        type_name: a.values.type_name(),
        components: a.components,
        values: BlockValues::Values(&a.values),
    }
}

fn index_blocks(cells: &Cells) -> [Block<'_>; 2] {
    [
        Block {
            name: Some("connectivity"),
            type_name: "Int64",
            components: 1,
            values: BlockValues::Indices(&cells.connectivity),
        },
        Block {
            name: Some("offsets"),
            type_name: "Int64",
            components: 1,
            values: BlockValues::Indices(&cells.offsets),
        },
    ]
}

/// How the appended blocks are encoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Compression {
    /// Raw bytes after a UInt64 byte count: fastest to write and to read.
    #[default]
    None,
    /// zlib (`vtkZLibDataCompressor`) in blocks of [`ZLIB_BLOCK`] bytes, compressed in
    /// parallel; ParaView, VTK and meshio read it. Every block's bytes are held until the
    /// file is written (their sizes come first).
    Zlib,
}

/// Uncompressed bytes per zlib block (VTK's default).
pub const ZLIB_BLOCK: usize = 1 << 15;

/// The bytes of a block as VTK's zlib encoding stores them: a UInt64 header `[blocks,
/// block size, last block's size, compressed size of each block]` and the compressed blocks.
/// Deterministic for any thread count (each block is compressed on its own).
fn zlib_encoded(block: &Block) -> io::Result<Vec<u8>> {
    use rayon::prelude::*;
    let mut raw = Vec::with_capacity(block.values.byte_len());
    block.values.write_bytes(&mut raw)?;
    let compressed: Vec<Vec<u8>> = raw
        .par_chunks(ZLIB_BLOCK)
        .map(|chunk| {
            let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::default());
            z.write_all(chunk)?;
            z.finish()
        })
        .collect::<io::Result<_>>()?;
    let last = raw.len() % ZLIB_BLOCK;
    let header = [compressed.len() as u64, ZLIB_BLOCK as u64, last as u64];
    let sizes = compressed.iter().map(|c| c.len() as u64);
    let mut out = Vec::with_capacity(
        8 * (3 + compressed.len()) + compressed.iter().map(Vec::len).sum::<usize>(),
    );
    for v in header.into_iter().chain(sizes) {
        out.extend_from_slice(&v.to_le_bytes());
    }
    for c in &compressed {
        out.extend_from_slice(c);
    }
    Ok(out)
}

/// Writes the XML of `blocks` (each as an appended DataArray), advancing `offset` by each
/// block's stored size (`stored(i)` for the `i`-th block overall, counted by `next`).
fn write_array_tags(
    w: &mut dyn Write,
    indent: &str,
    blocks: &[Block],
    offset: &mut u64,
    stored: &dyn Fn(&Block) -> u64,
) -> io::Result<()> {
    for b in blocks {
        write!(w, "{indent}<DataArray type=\"{}\"", b.type_name)?;
        if let Some(n) = b.name {
            write!(w, " Name=\"{}\"", escape(n))?;
        }
        if b.components != 1 {
            write!(w, " NumberOfComponents=\"{}\"", b.components)?;
        }
        writeln!(w, " format=\"appended\" offset=\"{offset}\"/>")?;
        *offset += stored(b);
    }
    Ok(())
}

/// What a VTK XML file holds, as blocks in file order: the piece's attributes, the field,
/// point and cell data, the points, and the topology sections (`Cells`, or `Verts`, `Lines`,
/// ...), each a tag and its blocks.
pub(crate) struct Layout<'a> {
    pub kind: DatasetKind,
    /// The attributes of `<Piece ...>`, e.g. `NumberOfPoints="4" NumberOfCells="1"`.
    pub piece: String,
    pub field: Vec<Block<'a>>,
    pub point: Vec<Block<'a>>,
    pub cell: Vec<Block<'a>>,
    pub points: Block<'a>,
    pub topology: Vec<(&'static str, Vec<Block<'a>>)>,
}

/// The piece attributes of a PolyData file.
pub(crate) fn polydata_piece(
    points: usize,
    verts: usize,
    lines: usize,
    strips: usize,
    polys: usize,
) -> String {
    format!(
        "NumberOfPoints=\"{points}\" NumberOfVerts=\"{verts}\" NumberOfLines=\"{lines}\" NumberOfStrips=\"{strips}\" NumberOfPolys=\"{polys}\""
    )
}

fn blocks(arrays: &[DataArray]) -> Vec<Block<'_>> {
    arrays.iter().map(array_block).collect()
}

/// The layout of `dataset`.
fn layout_of(dataset: &Dataset) -> Layout<'_> {
    let (piece, topology) = match dataset.kind {
        DatasetKind::UnstructuredGrid => {
            let [c, o] = index_blocks(&dataset.cells);
            let t = Block {
                name: Some("types"),
                type_name: "UInt8",
                components: 1,
                values: BlockValues::Types(&dataset.cell_types),
            };
            (
                format!(
                    "NumberOfPoints=\"{}\" NumberOfCells=\"{}\"",
                    dataset.points.len(),
                    dataset.cells.len()
                ),
                vec![("Cells", vec![c, o, t])],
            )
        }
        DatasetKind::PolyData => (
            polydata_piece(
                dataset.points.len(),
                dataset.verts.len(),
                dataset.lines.len(),
                dataset.strips.len(),
                dataset.polys.len(),
            ),
            [
                ("Verts", &dataset.verts),
                ("Lines", &dataset.lines),
                ("Strips", &dataset.strips),
                ("Polys", &dataset.polys),
            ]
            .into_iter()
            .filter(|(_, cells)| !cells.is_empty())
            .map(|(tag, cells)| (tag, index_blocks(cells).into()))
            .collect(),
        ),
    };
    Layout {
        kind: dataset.kind,
        piece,
        field: blocks(&dataset.field_data),
        point: blocks(&dataset.point_data),
        cell: blocks(&dataset.cell_data),
        points: Block {
            name: Some("Points"),
            type_name: "Float64",
            components: 3,
            values: BlockValues::Points(&dataset.points),
        },
        topology,
    }
}

/// Writes `dataset` as VTK XML (appended raw, little endian, UInt64 headers) to `w`.
/// Deterministic: the same dataset gives the same bytes.
pub fn write_dataset(w: &mut dyn Write, dataset: &Dataset) -> io::Result<()> {
    write_layout(w, &layout_of(dataset))
}

/// Writes `layout` as VTK XML (appended raw, little endian, UInt64 headers) to `w`.
pub(crate) fn write_layout(w: &mut dyn Write, layout: &Layout) -> io::Result<()> {
    write_layout_with(w, layout, Compression::None)
}

/// Every block of `layout` in file order.
fn blocks_in_order<'b>(layout: &'b Layout<'b>) -> Vec<&'b Block<'b>> {
    let mut order: Vec<&Block> = Vec::new();
    order.extend(&layout.field);
    order.extend(&layout.point);
    order.extend(&layout.cell);
    order.push(&layout.points);
    for (_, blocks) in &layout.topology {
        order.extend(blocks.iter());
    }
    order
}

/// Writes `layout` as VTK XML (appended, little endian, UInt64 headers) to `w`, its blocks
/// encoded as `compression` says.
pub(crate) fn write_layout_with(
    w: &mut dyn Write,
    layout: &Layout,
    compression: Compression,
) -> io::Result<()> {
    let order = blocks_in_order(layout);
    // zlib sizes are known only once compressed: every block is encoded before the XML.
    let encoded: Vec<Vec<u8>> = match compression {
        Compression::None => Vec::new(),
        Compression::Zlib => order
            .iter()
            .map(|b| zlib_encoded(b))
            .collect::<io::Result<_>>()?,
    };
    let position = |b: &Block| order.iter().position(|o| std::ptr::eq(*o, b));
    let stored = |b: &Block| -> u64 {
        match compression {
            Compression::None => 8 + b.values.byte_len() as u64,
            Compression::Zlib => position(b).map_or(0, |i| encoded[i].len() as u64),
        }
    };
    let kind = layout.kind.tag();
    let compressor = match compression {
        Compression::None => "",
        Compression::Zlib => " compressor=\"vtkZLibDataCompressor\"",
    };
    writeln!(w, "<?xml version=\"1.0\"?>")?;
    writeln!(
        w,
        "<VTKFile type=\"{kind}\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\"{compressor}>"
    )?;
    writeln!(w, "  <{kind}>")?;
    let mut offset = 0u64;
    if !layout.field.is_empty() {
        writeln!(w, "    <FieldData>")?;
        write_array_tags(w, "      ", &layout.field, &mut offset, &stored)?;
        writeln!(w, "    </FieldData>")?;
    }
    writeln!(w, "    <Piece {}>", layout.piece)?;
    for (tag, blocks) in [("PointData", &layout.point), ("CellData", &layout.cell)] {
        if !blocks.is_empty() {
            writeln!(w, "      <{tag}>")?;
            write_array_tags(w, "        ", blocks, &mut offset, &stored)?;
            writeln!(w, "      </{tag}>")?;
        }
    }
    writeln!(w, "      <Points>")?;
    write_array_tags(
        w,
        "        ",
        std::slice::from_ref(&layout.points),
        &mut offset,
        &stored,
    )?;
    writeln!(w, "      </Points>")?;
    for (tag, blocks) in &layout.topology {
        writeln!(w, "      <{tag}>")?;
        write_array_tags(w, "        ", blocks, &mut offset, &stored)?;
        writeln!(w, "      </{tag}>")?;
    }
    writeln!(w, "    </Piece>")?;
    writeln!(w, "  </{kind}>")?;
    write!(w, "  <AppendedData encoding=\"raw\">\n   _")?;
    match compression {
        Compression::None => {
            for b in &order {
                w.write_all(&(b.values.byte_len() as u64).to_le_bytes())?;
                b.values.write_bytes(w)?;
            }
        }
        Compression::Zlib => {
            for e in &encoded {
                w.write_all(e)?;
            }
        }
    }
    writeln!(w, "\n  </AppendedData>")?;
    writeln!(w, "</VTKFile>")
}

/// Writes `dataset` to `path` atomically.
pub fn write_dataset_file(path: &Path, dataset: &Dataset) -> Result<()> {
    write_atomic(path, |w| write_dataset(w, dataset))
}
