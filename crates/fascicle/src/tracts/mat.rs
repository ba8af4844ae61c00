//! MATLAB v5 `.mat` files: a 128-byte header, then data elements (tag: type and size, or
//! the small-element form with both in four bytes), each padded to 8 bytes. `miCOMPRESSED`
//! elements hold one zlib-compressed element; `miMATRIX` elements hold the array flags, the
//! dimensions, the name and the real part (stored in any numeric type, whatever the class,
//! as MATLAB does to save space). Numeric arrays are read as f64, column-major; other
//! classes (cells, structs, sparse, complex) are skipped.
//!
//! Tracts are read from `tracts_xyz` (3 x N or N x 3 points, mm) and `fibindex` (M x 2: the
//! first and last point of each tract, 1-based), the layout of the MATLAB DTI toolbox of
//! Bolsterlee et al. O(n).

use std::io::Read;

use flate2::read::ZlibDecoder;
use glam::DVec3;

use super::Tracts;
use crate::error::{Error, Result};

const MI_MATRIX: u32 = 14;
const MI_COMPRESSED: u32 = 15;
/// Inflated elements larger than this are refused (a corrupt or hostile size).
const MAX_INFLATED: u64 = 4 << 30;

/// One numeric variable of a `.mat` file.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    pub name: String,
    pub dims: Vec<usize>,
    /// Column-major values.
    pub values: Vec<f64>,
}

struct Cursor<'a> {
    bytes: &'a [u8],
    at: usize,
    big_endian: bool,
    /// Where `bytes` begins in the file (for error positions; inflated data report the
    /// compressed element's offset).
    base: u64,
}

impl<'a> Cursor<'a> {
    fn error(&self, message: impl Into<String>) -> Error {
        Error::at_byte(self.base + self.at as u64, message.into())
    }

    fn u32(&self, at: usize) -> Option<u32> {
        let b: [u8; 4] = self.bytes.get(at..at + 4)?.try_into().ok()?;
        Some(if self.big_endian {
            u32::from_be_bytes(b)
        } else {
            u32::from_le_bytes(b)
        })
    }

    /// The next element's type and data, moving past its padding.
    fn element(&mut self) -> Result<Option<(u32, &'a [u8])>> {
        if self.at >= self.bytes.len() {
            return Ok(None);
        }
        let first = self
            .u32(self.at)
            .ok_or_else(|| self.error("the file ends inside an element tag (truncated)"))?;
        if first >> 16 != 0 {
            // Small element: size and type in one word, data in the next four bytes.
            let (size, kind) = ((first >> 16) as usize, first & 0xffff);
            let data = self
                .bytes
                .get(self.at + 4..self.at + 4 + size.min(4))
                .ok_or_else(|| self.error("the file ends inside a small element (truncated)"))?;
            self.at += 8;
            return Ok(Some((kind, data)));
        }
        let size = self
            .u32(self.at + 4)
            .ok_or_else(|| self.error("the file ends inside an element tag (truncated)"))?
            as usize;
        let start = self.at + 8;
        let data = self
            .bytes
            .get(start..start.saturating_add(size))
            .ok_or_else(|| {
                self.error(format!(
                    "an element announces {size} bytes, more than the file holds (truncated)"
                ))
            })?;
        let padded = if first == MI_COMPRESSED {
            size
        } else {
            size.div_ceil(8) * 8
        };
        self.at = start + padded;
        Ok(Some((first, data)))
    }
}

/// Numbers of MATLAB data type `kind` in `data`.
fn numbers(kind: u32, data: &[u8], big_endian: bool) -> Option<Vec<f64>> {
    macro_rules! read {
        ($t:ty) => {{
            const N: usize = std::mem::size_of::<$t>();
            data.chunks_exact(N)
                .map(|c| {
                    let b: [u8; N] = c.try_into().unwrap_or([0; N]);
                    (if big_endian {
                        <$t>::from_be_bytes(b)
                    } else {
                        <$t>::from_le_bytes(b)
                    }) as f64
                })
                .collect()
        }};
    }
    Some(match kind {
        1 => read!(i8),
        2 => read!(u8),
        3 => read!(i16),
        4 => read!(u16),
        5 => read!(i32),
        6 => read!(u32),
        7 => read!(f32),
        9 => read!(f64),
        12 => read!(i64),
        13 => read!(u64),
        _ => return None,
    })
}

/// A numeric matrix element, or None for the classes fascicle does not read.
fn matrix(data: &[u8], big_endian: bool, base: u64) -> Result<Option<Variable>> {
    let mut c = Cursor {
        bytes: data,
        at: 0,
        big_endian,
        base,
    };
    let Some((_, flags)) = c.element()? else {
        return Ok(None);
    };
    let flags = numbers(6, flags, big_endian).unwrap_or_default();
    let class = flags.first().map_or(0, |&f| f as u32 & 0xff);
    let complex = flags.first().is_some_and(|&f| f as u32 & 0x800 != 0);
    if !(6..=15).contains(&class) || complex {
        return Ok(None);
    }
    let dims = match c.element()? {
        Some((5, d)) => numbers(5, d, big_endian).unwrap_or_default(),
        _ => return Err(c.error("a matrix has no dimensions")),
    };
    let name = match c.element()? {
        Some((_, n)) => String::from_utf8_lossy(n)
            .trim_end_matches('\0')
            .to_string(),
        None => return Err(c.error("a matrix has no name")),
    };
    let (kind, real) = c
        .element()?
        .ok_or_else(|| c.error(format!("matrix '{name}' has no data (truncated)")))?;
    let values = numbers(kind, real, big_endian)
        .ok_or_else(|| c.error(format!("matrix '{name}': unknown data type {kind}")))?;
    let dims: Vec<usize> = dims.iter().map(|&d| d.max(0.0) as usize).collect();
    if dims.iter().product::<usize>() != values.len() {
        return Err(c.error(format!(
            "matrix '{name}' is {dims:?} but holds {} values",
            values.len()
        )));
    }
    Ok(Some(Variable { name, dims, values }))
}

/// Every numeric variable of a MATLAB v5 file.
pub fn read_mat(bytes: &[u8]) -> Result<Vec<Variable>> {
    if bytes.len() < 128 || !bytes.starts_with(b"MATLAB 5.0 MAT-file") {
        return Err(Error::format(
            None,
            "not a MATLAB v5 .mat file (v7.3 files are HDF5: save with -v7 or -v6)",
        ));
    }
    let big_endian = match &bytes[126..128] {
        b"IM" => false,
        b"MI" => true,
        _ => {
            return Err(Error::at_byte(
                126,
                "the endian indicator is neither IM nor MI",
            ))
        }
    };
    let mut c = Cursor {
        bytes,
        at: 128,
        big_endian,
        base: 0,
    };
    let mut out = Vec::new();
    loop {
        let at = c.at as u64;
        let Some((kind, data)) = c.element()? else {
            break;
        };
        let inflated;
        let (kind, data) = if kind == MI_COMPRESSED {
            let mut buffer = Vec::new();
            ZlibDecoder::new(data)
                .take(MAX_INFLATED)
                .read_to_end(&mut buffer)
                .map_err(|e| Error::at_byte(at, format!("a compressed element: {e}")))?;
            inflated = buffer;
            let mut inner = Cursor {
                bytes: &inflated,
                at: 0,
                big_endian,
                base: at,
            };
            match inner.element()? {
                Some(e) => e,
                None => continue,
            }
        } else {
            (kind, data)
        };
        if kind == MI_MATRIX {
            out.extend(matrix(data, big_endian, at)?);
        }
    }
    Ok(out)
}

/// Tracts from `tracts_xyz` and `fibindex` (see the module documentation).
pub fn read_mat_tracts(bytes: &[u8]) -> Result<Tracts> {
    let variables = read_mat(bytes)?;
    let find = |name: &str| variables.iter().find(|v| v.name == name);
    let names: Vec<&str> = variables.iter().map(|v| v.name.as_str()).collect();
    let missing = |name: &str| {
        Error::input(format!(
            "the .mat file has no numeric variable '{name}' (it holds: {}); fascicle reads \
             tracts_xyz (3 x N points) with fibindex (M x 2, first and last point, 1-based)",
            if names.is_empty() {
                "none".to_string()
            } else {
                names.join(", ")
            }
        ))
    };
    let xyz = find("tracts_xyz").ok_or_else(|| missing("tracts_xyz"))?;
    let index = find("fibindex").ok_or_else(|| missing("fibindex"))?;
    let points = points_of(xyz)?;
    if index.dims.len() != 2 || index.dims[1] != 2 {
        return Err(Error::input(format!(
            "fibindex is {:?}; expected M x 2 (first and last point of each tract)",
            index.dims
        )));
    }
    let m = index.dims[0];
    let mut tracts = Tracts::default();
    for k in 0..m {
        let (first, last) = (index.values[k], index.values[m + k]);
        let valid = first >= 1.0 && last >= first && last <= points.len() as f64;
        if !valid || first.fract() != 0.0 || last.fract() != 0.0 {
            return Err(Error::input(format!(
                "fibindex row {}: points {first} to {last} do not lie within the {} points of \
                 tracts_xyz",
                k + 1,
                points.len()
            )));
        }
        tracts.push(&points[first as usize - 1..last as usize]);
    }
    Ok(tracts)
}

fn points_of(v: &Variable) -> Result<Vec<DVec3>> {
    match v.dims.as_slice() {
        [3, n] => Ok((0..*n)
            .map(|k| DVec3::new(v.values[3 * k], v.values[3 * k + 1], v.values[3 * k + 2]))
            .collect()),
        [n, 3] => Ok((0..*n)
            .map(|k| DVec3::new(v.values[k], v.values[n + k], v.values[2 * n + k]))
            .collect()),
        d => Err(Error::input(format!(
            "tracts_xyz is {d:?}; expected 3 x N or N x 3 points"
        ))),
    }
}
