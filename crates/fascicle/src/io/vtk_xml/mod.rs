//! The VTK XML formats: `.vtu` (UnstructuredGrid) and `.vtp` (PolyData), as ParaView, meshio
//! and OpenSim (its geometry files) use them.
//!
//! [`write`] emits one piece in *appended raw* encoding (little endian, UInt64 headers): compact,
//! fast and byte-for-byte deterministic. [`read`] accepts what VTK writers produce: `ascii`,
//! inline `binary` (base64) and appended data (raw or base64), zlib-compressed or not, UInt32 or
//! UInt64 headers, either byte order, several pieces.

mod read;
mod write;
mod xml_tree;

use glam::DVec3;

pub use read::{read_dataset, read_dataset_file};
pub(crate) use write::{polydata_piece, write_layout_with, Block, Layout, WriteBytes};
pub use write::{write_dataset, write_dataset_file};
pub use write::{Compression, ZLIB_BLOCK};

/// VTK cell type of a linear tetrahedron.
pub const VTK_TETRA: u8 = 10;
/// VTK cell type of a triangle.
pub const VTK_TRIANGLE: u8 = 5;
/// VTK cell type of a polyline.
pub const VTK_POLY_LINE: u8 = 4;

/// The numbers of one data array.
#[derive(Debug, Clone, PartialEq)]
pub enum Values {
    F64(Vec<f64>),
    F32(Vec<f32>),
    I64(Vec<i64>),
    I32(Vec<i32>),
    U64(Vec<u64>),
    U8(Vec<u8>),
}

impl Values {
    /// Number of scalars (components times tuples).
    pub fn len(&self) -> usize {
        match self {
            Values::F64(v) => v.len(),
            Values::F32(v) => v.len(),
            Values::I64(v) => v.len(),
            Values::I32(v) => v.len(),
            Values::U64(v) => v.len(),
            Values::U8(v) => v.len(),
        }
    }

    /// True when there are no scalars.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The VTK type name (`Float64`, `Int32`, ...).
    pub fn type_name(&self) -> &'static str {
        match self {
            Values::F64(_) => "Float64",
            Values::F32(_) => "Float32",
            Values::I64(_) => "Int64",
            Values::I32(_) => "Int32",
            Values::U64(_) => "UInt64",
            Values::U8(_) => "UInt8",
        }
    }

    /// The values as `f64` (integers converted exactly where representable).
    pub fn to_f64(&self) -> Vec<f64> {
        match self {
            Values::F64(v) => v.clone(),
            Values::F32(v) => v.iter().map(|&x| x as f64).collect(),
            Values::I64(v) => v.iter().map(|&x| x as f64).collect(),
            Values::I32(v) => v.iter().map(|&x| x as f64).collect(),
            Values::U64(v) => v.iter().map(|&x| x as f64).collect(),
            Values::U8(v) => v.iter().map(|&x| x as f64).collect(),
        }
    }

    /// The values as `i64`; `None` when a float is not an integer or out of range.
    pub fn to_i64(&self) -> Option<Vec<i64>> {
        fn from_float(x: f64) -> Option<i64> {
            (x.fract() == 0.0 && x.abs() < 9.0e15).then_some(x as i64)
        }
        match self {
            Values::F64(v) => v.iter().map(|&x| from_float(x)).collect(),
            Values::F32(v) => v.iter().map(|&x| from_float(x as f64)).collect(),
            Values::I64(v) => Some(v.clone()),
            Values::I32(v) => Some(v.iter().map(|&x| x as i64).collect()),
            Values::U64(v) => v.iter().map(|&x| i64::try_from(x).ok()).collect(),
            Values::U8(v) => Some(v.iter().map(|&x| x as i64).collect()),
        }
    }
}

/// A named data array with `components` scalars per tuple.
#[derive(Debug, Clone, PartialEq)]
pub struct DataArray {
    pub name: String,
    pub components: usize,
    pub values: Values,
}

impl DataArray {
    /// A scalar `Float64` array.
    pub fn scalars(name: &str, values: Vec<f64>) -> Self {
        DataArray {
            name: name.into(),
            components: 1,
            values: Values::F64(values),
        }
    }

    /// A 3-component `Float64` array.
    pub fn vectors(name: &str, values: &[DVec3]) -> Self {
        DataArray {
            name: name.into(),
            components: 3,
            values: Values::F64(values.iter().flat_map(|v| v.to_array()).collect()),
        }
    }

    /// Number of tuples.
    pub fn tuples(&self) -> usize {
        self.values.len() / self.components.max(1)
    }

    /// The tuples of a 3-component array as vectors (`None` for other component counts).
    pub fn to_vectors(&self) -> Option<Vec<DVec3>> {
        if self.components != 3 {
            return None;
        }
        let v = self.values.to_f64();
        Some(
            v.chunks_exact(3)
                .map(|c| DVec3::new(c[0], c[1], c[2]))
                .collect(),
        )
    }
}

/// Cells in VTK's layout: `connectivity` lists the points of every cell one after the other;
/// `offsets[i]` is the end (exclusive) of cell `i` in `connectivity`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Cells {
    pub connectivity: Vec<i64>,
    pub offsets: Vec<i64>,
}

impl Cells {
    /// Cells of equal size from fixed-size index arrays.
    pub fn from_fixed<const N: usize>(cells: &[[u32; N]]) -> Self {
        Cells {
            connectivity: cells.iter().flatten().map(|&i| i as i64).collect(),
            offsets: (1..=cells.len()).map(|i| (i * N) as i64).collect(),
        }
    }

    /// Cells of any sizes.
    pub fn from_lists<'a>(cells: impl IntoIterator<Item = &'a [u32]>) -> Self {
        let mut out = Cells::default();
        for c in cells {
            out.connectivity.extend(c.iter().map(|&i| i as i64));
            out.offsets.push(out.connectivity.len() as i64);
        }
        out
    }

    /// Number of cells.
    pub fn len(&self) -> usize {
        self.offsets.len()
    }

    /// True when there are no cells.
    pub fn is_empty(&self) -> bool {
        self.offsets.is_empty()
    }

    /// The point indices of cell `i` (valid after [`read_dataset`] checked the offsets).
    pub fn cell(&self, i: usize) -> &[i64] {
        let start = if i == 0 {
            0
        } else {
            self.offsets[i - 1] as usize
        };
        &self.connectivity[start..self.offsets[i] as usize]
    }
}

/// Which kind of VTK XML dataset.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DatasetKind {
    /// `.vtu`: cells of any type (`cell_types`).
    UnstructuredGrid,
    /// `.vtp`: vertices, lines, polygons and strips.
    PolyData,
}

impl DatasetKind {
    fn tag(self) -> &'static str {
        match self {
            DatasetKind::UnstructuredGrid => "UnstructuredGrid",
            DatasetKind::PolyData => "PolyData",
        }
    }
}

/// One VTK XML dataset. For an UnstructuredGrid only `cells` and `cell_types` are used; for
/// PolyData `verts`, `lines`, `polys` and `strips` (cell data then runs over verts, lines,
/// polys, strips in that order, as in VTK).
#[derive(Debug, Clone, PartialEq)]
pub struct Dataset {
    pub kind: DatasetKind,
    pub points: Vec<DVec3>,
    pub cells: Cells,
    pub cell_types: Vec<u8>,
    pub verts: Cells,
    pub lines: Cells,
    pub polys: Cells,
    pub strips: Cells,
    pub point_data: Vec<DataArray>,
    pub cell_data: Vec<DataArray>,
    /// Dataset-wide arrays (fascicle writes its version and units here).
    pub field_data: Vec<DataArray>,
}

impl Dataset {
    /// An empty dataset of the given kind.
    pub fn new(kind: DatasetKind) -> Self {
        Dataset {
            kind,
            points: Vec::new(),
            cells: Cells::default(),
            cell_types: Vec::new(),
            verts: Cells::default(),
            lines: Cells::default(),
            polys: Cells::default(),
            strips: Cells::default(),
            point_data: Vec::new(),
            cell_data: Vec::new(),
            field_data: Vec::new(),
        }
    }

    /// Number of cells (all cell blocks for PolyData).
    pub fn cell_count(&self) -> usize {
        match self.kind {
            DatasetKind::UnstructuredGrid => self.cells.len(),
            DatasetKind::PolyData => {
                self.verts.len() + self.lines.len() + self.polys.len() + self.strips.len()
            }
        }
    }

    /// The point-data array named `name`.
    pub fn point_array(&self, name: &str) -> Option<&DataArray> {
        self.point_data.iter().find(|a| a.name == name)
    }

    /// The cell-data array named `name`.
    pub fn cell_array(&self, name: &str) -> Option<&DataArray> {
        self.cell_data.iter().find(|a| a.name == name)
    }

    /// The field-data array named `name`.
    pub fn field_array(&self, name: &str) -> Option<&DataArray> {
        self.field_data.iter().find(|a| a.name == name)
    }
}

#[cfg(test)]
mod tests;
