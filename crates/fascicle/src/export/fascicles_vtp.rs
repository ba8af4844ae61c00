//! `fascicles.vtp`: the fascicles as VTK PolyData polylines, and reading them back (the tube
//! and picture stages start from this file).
//!
//! One polyline cell per fascicle, in order, over points numbered consecutively. Point data:
//! `potential`, `arc_length`. Cell data: `length` (mm), `muscle_length` (mm, the part in the
//! belly, when the run told tendon from belly: [`write_fascicles_vtp_with`]), `termination`
//! (UInt8, [`Termination::code`]), `seed` (Int32, the fascicle's seed index, which is its
//! position).
//! Field data: `fascicle_version`. Written through [`crate::io::vtk_xml`] (appended, raw or
//! zlib), straight from the fascicles without a copy of the points ([`write_fascicles_vtp_to`]).
//! Points and point and cell values are Float32 by default ([`VtpOptions`]): a
//! 300 mm muscle's coordinates keep about 2e-5 mm, the file is 40% smaller and writes that much
//! faster; with [`Precision::F64`] reading the file back gives exactly the same [`Fascicles`].
//!
//! The reader also takes polylines written by other tools: a missing `arc_length` is
//! computed from the points, a missing `potential` is NaN (unknown), a missing `termination`
//! counts every line as complete. O(points) both ways.

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

use glam::DVec3;

use crate::error::{Error, Result};
use crate::geom::polyline::arc_lengths;
use serde::Serialize;

use crate::io::vtk_xml::{
    polydata_piece, read_dataset_file, write_layout_with, Block, Cells, Compression, DataArray,
    Dataset, DatasetKind, Layout, Values, WriteBytes,
};
use crate::trace::{Fascicle, Fascicles, Termination};

/// The floating-point type of the stored points and values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Precision {
    /// Float32: ample for fibre directions and lengths (relative 6e-8), 40% smaller.
    #[default]
    F32,
    /// Float64: the traced values exactly.
    F64,
}

crate::named_choices!(Precision, "precision", [
    F32 => "f32": "Float32 points and values: about 2e-5 mm on a 300 mm muscle, 40% smaller",
    F64 => "f64": "Float64: the traced values exactly",
]);

impl Precision {
    fn type_name(self) -> &'static str {
        match self {
            Precision::F32 => "Float32",
            Precision::F64 => "Float64",
        }
    }

    fn width(self) -> usize {
        match self {
            Precision::F32 => 4,
            Precision::F64 => 8,
        }
    }

    /// Appends `v` little endian in this precision.
    #[inline]
    fn push(self, buf: &mut Vec<u8>, v: f64) {
        match self {
            Precision::F32 => buf.extend_from_slice(&(v as f32).to_le_bytes()),
            Precision::F64 => buf.extend_from_slice(&v.to_le_bytes()),
        }
    }
}

/// How fascicles.vtp is written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct VtpOptions {
    pub precision: Precision,
    /// zlib-compressed blocks (smaller, slower to write); raw by default.
    pub compress: bool,
}

impl VtpOptions {
    fn compression(&self) -> Compression {
        if self.compress {
            Compression::Zlib
        } else {
            Compression::None
        }
    }
}

/// The PolyData dataset of `fascicles` (see the module documentation), in Float64.
pub fn fascicles_dataset(fascicles: &Fascicles) -> Dataset {
    let total: usize = fascicles.lines.iter().map(|l| l.points.len()).sum();
    let mut d = Dataset::new(DatasetKind::PolyData);
    d.points.reserve(total);
    let mut potential = Vec::with_capacity(total);
    let mut arc = Vec::with_capacity(total);
    let mut lines = Cells::default();
    lines.connectivity.reserve(total);
    for l in &fascicles.lines {
        let base = d.points.len() as i64;
        d.points.extend_from_slice(&l.points);
        potential.extend_from_slice(&l.potential);
        arc.extend_from_slice(&l.arc_length);
        lines
            .connectivity
            .extend((0..l.points.len() as i64).map(|i| base + i));
        lines.offsets.push(lines.connectivity.len() as i64);
    }
    d.lines = lines;
    d.point_data = vec![
        DataArray::scalars("potential", potential),
        DataArray::scalars("arc_length", arc),
    ];
    d.cell_data = cell_data(fascicles);
    d.field_data = field_data();
    d
}

/// A writer of bytes that `f` appends per fascicle, through a modest buffer.
fn per_point<'a>(
    lines: &'a [Fascicle],
    f: impl Fn(&Fascicle, &mut Vec<u8>) + Sync + 'a,
) -> impl Fn(&mut dyn Write) -> io::Result<()> + Sync + 'a {
    move |w: &mut dyn Write| {
        let mut buf = Vec::with_capacity(1 << 16);
        for l in lines {
            f(l, &mut buf);
            if buf.len() >= 1 << 16 {
                w.write_all(&buf)?;
                buf.clear();
            }
        }
        w.write_all(&buf)
    }
}

/// The cell data: per fascicle its length, termination and seed index.
fn cell_data(fascicles: &Fascicles) -> Vec<DataArray> {
    vec![
        DataArray::scalars(
            "length",
            fascicles.lines.iter().map(|l| l.length()).collect(),
        ),
        DataArray {
            name: "termination".into(),
            components: 1,
            values: Values::U8(
                fascicles
                    .lines
                    .iter()
                    .map(|l| l.termination.code())
                    .collect(),
            ),
        },
        DataArray {
            name: "seed".into(),
            components: 1,
            values: Values::I32((0..fascicles.lines.len() as i32).collect()),
        },
    ]
}

/// The field data: the version that wrote the file.
fn field_data() -> Vec<DataArray> {
    vec![DataArray {
        name: "fascicle_version".into(),
        components: 1,
        values: Values::U8(crate::VERSION.as_bytes().to_vec()),
    }]
}

/// Writes `fascicles.vtp` to `path` atomically.
pub fn write_fascicles_vtp(path: &Path, fascicles: &Fascicles, options: &VtpOptions) -> Result<()> {
    write_fascicles_vtp_with(path, fascicles, None, options)
}

/// [`write_fascicles_vtp`] with each line's muscle length (`muscle`, one per line) as the
/// cell array `muscle_length` after `length`. Errors: `muscle` of another length than the
/// lines.
pub fn write_fascicles_vtp_with(
    path: &Path,
    fascicles: &Fascicles,
    muscle: Option<Vec<f64>>,
    options: &VtpOptions,
) -> Result<()> {
    if let Some(m) = &muscle {
        if m.len() != fascicles.lines.len() {
            return Err(Error::input(format!(
                "{} muscle lengths for {} fascicles",
                m.len(),
                fascicles.lines.len()
            )));
        }
    }
    let mut muscle = muscle;
    crate::io::write_atomic(path, |w| write_lines(w, fascicles, muscle.take(), options))
}

/// Writes the fascicles as VTK PolyData to `w` straight from the fascicles, without a
/// dataset's copy of every point (which doubled the memory of a 250,000-fascicle trace); with
/// [`Precision::F64`] and no compression, the bytes of `fascicles_dataset(fascicles)`.
/// O(points) time; O(1) extra memory but for the per-fascicle cell data when raw, the
/// compressed file when compressed.
pub fn write_fascicles_vtp_to(
    w: &mut dyn Write,
    fascicles: &Fascicles,
    options: &VtpOptions,
) -> io::Result<()> {
    write_lines(w, fascicles, None, options)
}

/// [`write_fascicles_vtp_to`] with the muscle lengths when given.
fn write_lines(
    w: &mut dyn Write,
    fascicles: &Fascicles,
    muscle_lengths: Option<Vec<f64>>,
    options: &VtpOptions,
) -> io::Result<()> {
    let lines = &fascicles.lines;
    let precision = options.precision;
    let potential = per_point(lines, |l: &Fascicle, buf: &mut Vec<u8>| {
        for &v in &l.potential {
            precision.push(buf, v);
        }
    });
    let arc = per_point(lines, |l: &Fascicle, buf: &mut Vec<u8>| {
        for &v in &l.arc_length {
            precision.push(buf, v);
        }
    });
    let points = per_point(lines, |l: &Fascicle, buf: &mut Vec<u8>| {
        for p in &l.points {
            for v in p.to_array() {
                precision.push(buf, v);
            }
        }
    });
    let counts: Vec<usize> = lines.iter().map(|l| l.points.len()).collect();
    let per_line = PerLine {
        counts: &counts,
        lengths: lines.iter().map(|l| l.length()).collect(),
        muscle_lengths,
        terminations: lines.iter().map(|l| l.termination.code()).collect(),
    };
    write_polylines(w, options, per_line, [&potential, &arc, &points])
}

/// What the file keeps of each line: its point count, length, muscle length (when measured)
/// and termination code.
struct PerLine<'a> {
    counts: &'a [usize],
    lengths: Vec<f64>,
    muscle_lengths: Option<Vec<f64>>,
    terminations: Vec<u8>,
}

/// Writes the PolyData file of lines with `per_line`, their point values and points written
/// by `writers` (potential, arc length, points: in `options.precision`, in line order).
fn write_polylines(
    w: &mut dyn Write,
    options: &VtpOptions,
    per_line: PerLine,
    writers: [WriteBytes; 3],
) -> io::Result<()> {
    let n = per_line.counts.len();
    let total: usize = per_line.counts.iter().sum();
    let precision = options.precision;
    let (float, width) = (precision.type_name(), precision.width());
    let field = field_data();
    let floats = |v: Vec<f64>| match precision {
        Precision::F64 => Values::F64(v),
        Precision::F32 => Values::F32(v.iter().map(|&x| x as f32).collect()),
    };
    let mut cell = vec![DataArray {
        name: "length".into(),
        components: 1,
        values: floats(per_line.lengths),
    }];
    if let Some(m) = per_line.muscle_lengths {
        cell.push(DataArray {
            name: "muscle_length".into(),
            components: 1,
            values: floats(m),
        });
    }
    cell.extend([
        DataArray {
            name: "termination".into(),
            components: 1,
            values: Values::U8(per_line.terminations),
        },
        DataArray {
            name: "seed".into(),
            components: 1,
            values: Values::I32((0..n as i32).collect()),
        },
    ]);
    let connectivity = |w: &mut dyn Write| -> io::Result<()> {
        let mut buf = Vec::with_capacity(1 << 16);
        for i in 0..total as i64 {
            buf.extend_from_slice(&i.to_le_bytes());
            if buf.len() >= 1 << 16 {
                w.write_all(&buf)?;
                buf.clear();
            }
        }
        w.write_all(&buf)
    };
    let offsets = |w: &mut dyn Write| -> io::Result<()> {
        let mut end = 0i64;
        let mut buf = Vec::with_capacity(8 * n);
        for &c in per_line.counts {
            end += c as i64;
            buf.extend_from_slice(&end.to_le_bytes());
        }
        w.write_all(&buf)
    };
    let [potential, arc, points] = writers;
    let mut layout = Layout {
        kind: DatasetKind::PolyData,
        piece: polydata_piece(total, 0, n, 0, 0),
        field: field.iter().map(Block::of_array).collect(),
        point: vec![
            Block::lazy("potential", float, 1, width * total, potential),
            Block::lazy("arc_length", float, 1, width * total, arc),
        ],
        cell: cell.iter().map(Block::of_array).collect(),
        points: Block::lazy("Points", float, 3, 3 * width * total, points),
        topology: vec![(
            "Lines",
            vec![
                Block::lazy("connectivity", "Int64", 1, 8 * total, &connectivity),
                Block::lazy("offsets", "Int64", 1, 8 * n, &offsets),
            ],
        )],
    };
    if n == 0 {
        // As the dataset writer does, an empty section is left out.
        layout.topology.clear();
    }
    write_layout_with(w, &layout, options.compression())
}

/// fascicles.vtp written as the fascicles arrive in batches ([`crate::trace::trace_in_batches`]):
/// each batch's point values go to three part files beside the output (the names start with
/// `.` and end in `.part`), and [`VtpStream::finish`] writes the file (atomically) from them
/// and removes them; memory holds three numbers per line. The bytes are those of
/// [`write_fascicles_vtp`] for the same fascicles and options. Dropped without `finish` (an
/// error or Ctrl-C midway), it removes its parts and leaves no output.
pub struct VtpStream {
    path: PathBuf,
    options: VtpOptions,
    /// Part files of potential, arc length and points, with their writers.
    parts: Vec<(PathBuf, BufWriter<File>)>,
    counts: Vec<usize>,
    lengths: Vec<f64>,
    terminations: Vec<u8>,
    buf: Vec<u8>,
}

impl VtpStream {
    /// Starts the file `path`. Errors: the part files cannot be created.
    pub fn create(path: &Path, options: VtpOptions) -> Result<Self> {
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "fascicles.vtp".into());
        let dir = path.parent().filter(|d| !d.as_os_str().is_empty());
        let mut stream = VtpStream {
            path: path.to_path_buf(),
            options,
            parts: Vec::new(),
            counts: Vec::new(),
            lengths: Vec::new(),
            terminations: Vec::new(),
            buf: Vec::new(),
        };
        for part in ["potential", "arc_length", "points"] {
            let file = format!(".{name}.{}.{part}.part", std::process::id());
            let p = dir.map_or_else(|| PathBuf::from(&file), |d| d.join(&file));
            let f = File::create(&p).map_err(|e| Error::io(&p, "create", e))?;
            stream.parts.push((p, BufWriter::with_capacity(1 << 20, f)));
        }
        Ok(stream)
    }

    /// Appends the next `lines`. Errors: a part file cannot be written.
    pub fn push(&mut self, lines: &[Fascicle]) -> Result<()> {
        let precision = self.options.precision;
        for (k, part) in self.parts.iter_mut().enumerate() {
            self.buf.clear();
            for l in lines {
                match k {
                    0 => l
                        .potential
                        .iter()
                        .for_each(|&v| precision.push(&mut self.buf, v)),
                    1 => l
                        .arc_length
                        .iter()
                        .for_each(|&v| precision.push(&mut self.buf, v)),
                    _ => l
                        .points
                        .iter()
                        .flat_map(|p| p.to_array())
                        .for_each(|v| precision.push(&mut self.buf, v)),
                }
            }
            part.1
                .write_all(&self.buf)
                .map_err(|e| Error::io(&part.0, "write", e))?;
        }
        for l in lines {
            self.counts.push(l.points.len());
            self.lengths.push(l.length());
            self.terminations.push(l.termination.code());
        }
        Ok(())
    }

    /// Writes the file from the parts and removes them. Errors: reading the parts or writing
    /// the file (nothing is left at `path` then).
    pub fn finish(mut self) -> Result<()> {
        let mut paths = Vec::new();
        for (p, w) in std::mem::take(&mut self.parts) {
            w.into_inner()
                .map_err(|e| Error::io(&p, "write", e.into_error()))?;
            paths.push(p);
        }
        let copy = |i: usize| {
            let p = paths[i].clone();
            move |w: &mut dyn Write| -> io::Result<()> {
                io::copy(&mut File::open(&p)?, w).map(|_| ())
            }
        };
        let (potential, arc, points) = (copy(0), copy(1), copy(2));
        let per_line = PerLine {
            counts: &self.counts,
            lengths: std::mem::take(&mut self.lengths),
            muscle_lengths: None,
            terminations: std::mem::take(&mut self.terminations),
        };
        let options = self.options;
        let result = crate::io::write_atomic(&self.path, |w| {
            write_polylines(w, &options, per_line, [&potential, &arc, &points])
        });
        for p in &paths {
            let _ = std::fs::remove_file(p);
        }
        result
    }
}

impl Drop for VtpStream {
    fn drop(&mut self) {
        for (p, _) in &self.parts {
            let _ = std::fs::remove_file(p);
        }
    }
}

/// A point-data array of one component per point, as f64, if present.
fn point_scalars(d: &Dataset, name: &str) -> Result<Option<Vec<f64>>> {
    let Some(a) = d.point_array(name) else {
        return Ok(None);
    };
    if a.components != 1 || a.values.len() != d.points.len() {
        return Err(Error::format(
            None,
            format!(
                "point data '{name}' has {} values in {} components for {} points; expected one \
                 value per point",
                a.values.len(),
                a.components,
                d.points.len()
            ),
        ));
    }
    Ok(Some(a.values.to_f64()))
}

/// The termination of every line from the cell data, if present (cell data runs over
/// verts first, then lines).
fn terminations(d: &Dataset) -> Result<Option<Vec<Termination>>> {
    let Some(a) = d.cell_array("termination") else {
        return Ok(None);
    };
    if a.components != 1 || a.values.len() != d.cell_count() {
        return Err(Error::format(
            None,
            format!(
                "cell data 'termination' has {} values for {} cells",
                a.values.len(),
                d.cell_count()
            ),
        ));
    }
    let codes = a
        .values
        .to_i64()
        .ok_or_else(|| Error::format(None, "cell data 'termination' is not integer"))?;
    let first = d.verts.len();
    codes[first..first + d.lines.len()]
        .iter()
        .enumerate()
        .map(|(i, &c)| {
            u8::try_from(c)
                .ok()
                .and_then(Termination::from_code)
                .ok_or_else(|| {
                    Error::at_record(
                        format!("fascicle {i}"),
                        format!("termination code {c} is not one of 0 (reached insertion), 1 (left volume), 2 (stalled), 3 (too long)"),
                    )
                })
        })
        .collect::<Result<Vec<_>>>()
        .map(Some)
}

/// The fascicles of a PolyData dataset's polylines (see the module documentation).
pub fn fascicles_from_dataset(d: &Dataset) -> Result<Fascicles> {
    Ok(DatasetLines::new(d)?.collect(false))
}

/// A dataset's polylines and their arrays, checked once ([`fascicles_from_dataset`]'s checks):
/// the lines whole, or only their ends for the cost of two points each.
pub struct DatasetLines<'a> {
    d: &'a Dataset,
    potential: Option<Vec<f64>>,
    arc: Option<Vec<f64>>,
    terminations: Option<Vec<Termination>>,
}

impl<'a> DatasetLines<'a> {
    /// Checks `d` and reads its point arrays.
    pub fn new(d: &'a Dataset) -> Result<Self> {
        if d.kind != DatasetKind::PolyData {
            return Err(Error::format(
                None,
                "the file holds an UnstructuredGrid; fascicles are PolyData polylines (.vtp)",
            ));
        }
        if let Some(i) = d.points.iter().position(|p| !p.is_finite()) {
            return Err(Error::at_record(
                format!("point {i}"),
                "coordinates are not finite",
            ));
        }
        check_lines(&d.lines, d.points.len())?;
        Ok(DatasetLines {
            d,
            potential: point_scalars(d, "potential")?,
            arc: point_scalars(d, "arc_length")?,
            terminations: terminations(d)?,
        })
    }

    /// Line `i`, whole or only its ends.
    fn line(&self, i: usize, ends_only: bool) -> Fascicle {
        let cell = self.d.lines.cell(i);
        let ids: Vec<usize> = if ends_only && cell.len() > 2 {
            vec![cell[0] as usize, cell[cell.len() - 1] as usize]
        } else {
            cell.iter().map(|&v| v as usize).collect()
        };
        let points: Vec<DVec3> = ids.iter().map(|&v| self.d.points[v]).collect();
        let potential = match &self.potential {
            Some(u) => ids.iter().map(|&v| u[v]).collect(),
            None => vec![f64::NAN; ids.len()],
        };
        let arc_length = match (&self.arc, ends_only) {
            (Some(s), _) => ids.iter().map(|&v| s[v]).collect(),
            (None, false) => arc_lengths(&points),
            (None, true) => {
                let whole: Vec<DVec3> = cell.iter().map(|&v| self.d.points[v as usize]).collect();
                let total = arc_lengths(&whole).last().copied().unwrap_or(0.0);
                if ids.len() == 2 {
                    vec![0.0, total]
                } else {
                    vec![0.0; ids.len()]
                }
            }
        };
        let termination = self
            .terminations
            .as_ref()
            .map_or(Termination::ReachedInsertion, |t| t[i]);
        Fascicle {
            points,
            potential,
            arc_length,
            termination,
        }
    }

    /// The lines with only their two ends: first and last point, with their potential and
    /// arc length. Enough for the seeds, chords, lengths and terminations (what picking a
    /// spread subset and measuring it need) in a small fraction of the memory.
    pub fn ends(&self) -> Fascicles {
        self.collect(true)
    }

    /// Line `i` whole (`None` past the last line).
    pub fn whole(&self, i: usize) -> Option<Fascicle> {
        (i < self.d.lines.len()).then(|| self.line(i, false))
    }

    fn collect(&self, ends_only: bool) -> Fascicles {
        use rayon::prelude::*;
        let lines = (0..self.d.lines.len())
            .into_par_iter()
            .map(|i| self.line(i, ends_only))
            .collect();
        Fascicles { lines }
    }
}

/// Checks that the line offsets increase within the connectivity and that every index names
/// a point (datasets built in memory have not been through the reader's checks).
fn check_lines(lines: &Cells, n_points: usize) -> Result<()> {
    let mut previous = 0i64;
    for (i, &o) in lines.offsets.iter().enumerate() {
        if o < previous || o as u64 > lines.connectivity.len() as u64 {
            return Err(Error::at_record(
                format!("line {i}"),
                format!("offset {o} is out of order or past the connectivity"),
            ));
        }
        previous = o;
    }
    if let Some(i) = lines
        .connectivity
        .iter()
        .position(|&v| v < 0 || v as u64 >= n_points as u64)
    {
        return Err(Error::at_record(
            format!("connectivity entry {i}"),
            format!(
                "point {} does not exist ({n_points} points)",
                lines.connectivity[i]
            ),
        ));
    }
    Ok(())
}

/// Reads the fascicles of a `.vtp` file; errors name the file and what is wrong.
pub fn read_fascicles_vtp(path: &Path) -> Result<Fascicles> {
    let d = read_dataset_file(path)?;
    fascicles_from_dataset(&d).map_err(|e| e.with_path(path))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::export::streamlines_geo::tests::sample;
    use crate::io::vtk_xml::write_dataset;

    const EXACT: VtpOptions = VtpOptions {
        precision: Precision::F64,
        compress: false,
    };

    fn all_options() -> Vec<VtpOptions> {
        [Precision::F32, Precision::F64]
            .into_iter()
            .flat_map(|precision| {
                [false, true].map(|compress| VtpOptions {
                    precision,
                    compress,
                })
            })
            .collect()
    }

    #[test]
    fn float32_and_zlib_files_read_back_within_float32_rounding() {
        let mut many = sample();
        let one = many.lines[1].clone();
        // Enough points for several zlib blocks.
        many.lines.extend((0..4000).map(|_| one.clone()));
        let dir = tempfile::tempdir().unwrap();
        let mut sizes = Vec::new();
        for options in all_options() {
            let path = dir.path().join("f.vtp");
            write_fascicles_vtp(&path, &many, &options).unwrap();
            sizes.push(std::fs::metadata(&path).unwrap().len());
            let back = read_fascicles_vtp(&path).unwrap();
            assert_eq!(back.lines.len(), many.lines.len());
            for (a, b) in back.lines.iter().zip(&many.lines) {
                assert_eq!(a.termination, b.termination);
                assert_eq!(a.points.len(), b.points.len());
                for (p, q) in a.points.iter().zip(&b.points) {
                    let exact = options.precision == Precision::F64;
                    let tol = if exact {
                        0.0
                    } else {
                        1e-6 * q.abs().max_element().max(1.0)
                    };
                    assert!((*p - *q).abs().max_element() <= tol, "{p} {q} {options:?}");
                    assert!(exact || p.x == q.x as f32 as f64);
                }
                for (u, v) in a.potential.iter().zip(&b.potential) {
                    assert_eq!(
                        *u,
                        if options.precision == Precision::F64 {
                            *v
                        } else {
                            *v as f32 as f64
                        }
                    );
                }
            }
            let d = read_dataset_file(&path).unwrap();
            let float = d.point_array("potential").unwrap().values.type_name();
            assert_eq!(
                float,
                if options.precision == Precision::F64 {
                    "Float64"
                } else {
                    "Float32"
                }
            );
        }
        // f32 raw, f32 zlib, f64 raw, f64 zlib: float32 is smaller, zlib smaller still.
        assert!(
            sizes[0] < sizes[2] && sizes[1] < sizes[0] && sizes[3] < sizes[2],
            "{sizes:?}"
        );
    }

    #[test]
    fn ends_keep_what_picking_and_measuring_need_and_whole_lines_are_the_full_read() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("f.vtp");
        let f = sample();
        write_fascicles_vtp(&path, &f, &EXACT).unwrap();
        let d = read_dataset_file(&path).unwrap();
        let lines = DatasetLines::new(&d).unwrap();
        let full = fascicles_from_dataset(&d).unwrap();
        let ends = lines.ends();
        assert_eq!(ends.lines.len(), full.lines.len());
        for (i, (e, w)) in ends.lines.iter().zip(&full.lines).enumerate() {
            assert_eq!(e.points.first(), w.points.first());
            assert_eq!(e.points.last(), w.points.last());
            assert_eq!(e.length(), w.length());
            assert_eq!(e.termination, w.termination);
            assert!(e.points.len() <= 2);
            assert_eq!(lines.whole(i).as_ref(), Some(w));
        }
        assert_eq!(lines.whole(full.lines.len()), None);
    }

    #[test]
    fn muscle_lengths_are_a_cell_array_when_measured() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("f.vtp");
        let f = sample();
        let muscle: Vec<f64> = f.lines.iter().map(|l| 0.5 * l.length()).collect();
        write_fascicles_vtp_with(&path, &f, Some(muscle.clone()), &EXACT).unwrap();
        let d = read_dataset_file(&path).unwrap();
        assert_eq!(
            d.cell_array("muscle_length").unwrap().values.to_f64(),
            muscle
        );
        // The lines read back as without it; without a belly there is no such array.
        assert_eq!(fascicles_from_dataset(&d).unwrap(), f);
        write_fascicles_vtp(&path, &f, &EXACT).unwrap();
        assert!(read_dataset_file(&path)
            .unwrap()
            .cell_array("muscle_length")
            .is_none());
        // One muscle length per line, or an error and no file.
        let other = dir.path().join("g.vtp");
        assert!(write_fascicles_vtp_with(&other, &f, Some(vec![1.0]), &EXACT).is_err());
        assert!(!other.exists());
    }

    #[test]
    fn the_streamed_file_is_the_datasets_bytes() {
        let mut many = sample();
        let one = many.lines[0].clone();
        // Enough points that the buffers flush several times.
        many.lines = (0..3000).map(|_| one.clone()).collect();
        for f in [sample(), many, Fascicles { lines: Vec::new() }] {
            let mut streamed = Vec::new();
            write_fascicles_vtp_to(&mut streamed, &f, &EXACT).unwrap();
            let mut whole = Vec::new();
            write_dataset(&mut whole, &fascicles_dataset(&f)).unwrap();
            assert_eq!(streamed, whole);
        }
    }

    #[test]
    fn vtp_round_trip_is_exact() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("fascicles.vtp");
        let mut f = sample();
        f.lines[0].potential = vec![1.0, 0.1 + 0.2, 1e-300];
        write_fascicles_vtp(&path, &f, &EXACT).unwrap();
        let back = read_fascicles_vtp(&path).unwrap();
        assert_eq!(back, f);
        let d = read_dataset_file(&path).unwrap();
        assert_eq!(d.lines.len(), 4);
        assert_eq!(d.points.len(), 3 + 1 + 2 + 4);
        let lengths = d.cell_array("length").unwrap().values.to_f64();
        assert_eq!(lengths[0], f.lines[0].length());
        assert_eq!(
            d.cell_array("seed").unwrap().values,
            Values::I32(vec![0, 1, 2, 3])
        );
        assert_eq!(
            d.cell_array("termination").unwrap().values,
            Values::U8(vec![0, 2, 0, 1])
        );
    }

    #[test]
    fn empty_fascicles_round_trip() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("empty.vtp");
        for options in all_options() {
            write_fascicles_vtp(&path, &Fascicles::default(), &options).unwrap();
            assert_eq!(read_fascicles_vtp(&path).unwrap(), Fascicles::default());
        }
    }

    #[test]
    fn foreign_polylines_without_arrays_are_read() {
        let mut d = Dataset::new(DatasetKind::PolyData);
        d.points = vec![DVec3::ZERO, DVec3::X, DVec3::new(1.0, 2.0, 0.0)];
        d.lines = Cells::from_lists([&[0u32, 1, 2][..], &[2u32, 0][..]]);
        let f = fascicles_from_dataset(&d).unwrap();
        assert_eq!(f.lines.len(), 2);
        assert_eq!(f.lines[0].arc_length, vec![0.0, 1.0, 3.0]);
        assert!(f.lines[1].potential.iter().all(|u| u.is_nan()));
        assert_eq!(f.lines[1].termination, Termination::ReachedInsertion);
    }

    #[test]
    fn bad_files_are_reported_with_what_is_wrong() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("bad.vtp");
        let mut d = fascicles_dataset(&sample());
        d.cell_data[1].values = Values::U8(vec![0, 9, 0, 0]);
        let mut bytes = Vec::new();
        write_dataset(&mut bytes, &d).unwrap();
        std::fs::write(&path, &bytes).unwrap();
        let msg = read_fascicles_vtp(&path).unwrap_err().to_string();
        assert!(
            msg.contains("bad.vtp") && msg.contains("fascicle 1") && msg.contains("9"),
            "{msg}"
        );

        let mut d = fascicles_dataset(&sample());
        d.point_data[0].values = Values::F64(vec![0.0; 3]);
        let e = fascicles_from_dataset(&d).unwrap_err();
        assert!(e.to_string().contains("potential"), "{e}");
        let mut bytes = Vec::new();
        write_dataset(&mut bytes, &d).unwrap();
        std::fs::write(&path, &bytes).unwrap();
        let msg = read_fascicles_vtp(&path).unwrap_err().to_string();
        assert!(
            msg.contains("bad.vtp") && msg.contains("potential"),
            "{msg}"
        );
        let mut d = fascicles_dataset(&sample());
        d.cell_data[1].values = Values::F64(vec![0.5; 4]);
        assert!(fascicles_from_dataset(&d)
            .unwrap_err()
            .to_string()
            .contains("not integer"));
        let mut grid = fascicles_dataset(&sample());
        grid.kind = DatasetKind::UnstructuredGrid;
        assert!(fascicles_from_dataset(&grid)
            .unwrap_err()
            .to_string()
            .contains("PolyData"));

        let mut d = fascicles_dataset(&sample());
        d.lines.connectivity[4] = 99;
        assert!(fascicles_from_dataset(&d)
            .unwrap_err()
            .to_string()
            .contains("point 99"));
        d.lines.offsets[1] = 1000;
        assert!(fascicles_from_dataset(&d)
            .unwrap_err()
            .to_string()
            .contains("line 1"));

        let mut d = fascicles_dataset(&sample());
        d.points[2].x = f64::NAN;
        assert!(fascicles_from_dataset(&d)
            .unwrap_err()
            .to_string()
            .contains("point 2"));

        std::fs::write(&path, b"\x00\x01garbage").unwrap();
        assert!(read_fascicles_vtp(&path)
            .unwrap_err()
            .to_string()
            .contains("bad.vtp"));
        let mut good = Vec::new();
        write_dataset(&mut good, &fascicles_dataset(&sample())).unwrap();
        std::fs::write(&path, &good[..good.len() / 2]).unwrap();
        assert!(read_fascicles_vtp(&path).is_err());
        let missing = read_fascicles_vtp(&dir.path().join("none.vtp")).unwrap_err();
        assert!(missing.to_string().contains("none.vtp"));
    }
}
