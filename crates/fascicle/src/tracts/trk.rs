//! TrackVis `.trk`: a 1000-byte header, then per tract an int32 point count, the points (three
//! float32 coordinates and the header's scalars per point) and the tract's properties.
//!
//! Points are stored in "voxel millimetres" (voxel index times voxel size, the origin at the
//! corner of the first voxel). World millimetres follow as nibabel computes them: divide by
//! the voxel size, subtract half a voxel, reorder the axes from the header's `voxel_order`
//! to the orientation of `vox_to_ras`, then apply `vox_to_ras`. A header without
//! `vox_to_ras` (version 1, or its last element 0) is read as the identity, as nibabel does.
//! Little- and big-endian files (told by `hdr_size` = 1000). O(n).

use glam::{DMat3, DMat4, DVec3, DVec4};

use super::Tracts;
use crate::error::{Error, Result};

const HEADER_SIZE: usize = 1000;

struct Reader<'a> {
    bytes: &'a [u8],
    big_endian: bool,
}

impl Reader<'_> {
    fn u32_at(&self, at: usize) -> Option<u32> {
        let b: [u8; 4] = self.bytes.get(at..at + 4)?.try_into().ok()?;
        Some(if self.big_endian {
            u32::from_be_bytes(b)
        } else {
            u32::from_le_bytes(b)
        })
    }
    fn i32_at(&self, at: usize) -> Option<i32> {
        self.u32_at(at).map(|v| v as i32)
    }
    fn f32_at(&self, at: usize) -> Option<f64> {
        self.u32_at(at).map(|v| f32::from_bits(v) as f64)
    }
    fn i16_at(&self, at: usize) -> Option<i16> {
        let b: [u8; 2] = self.bytes.get(at..at + 2)?.try_into().ok()?;
        Some(if self.big_endian {
            i16::from_be_bytes(b)
        } else {
            i16::from_le_bytes(b)
        })
    }
}

/// The header fields fascicle uses.
struct Header {
    dims: [f64; 3],
    voxel_size: DVec3,
    scalars: usize,
    properties: usize,
    vox_to_ras: DMat4,
    voxel_order: [u8; 3],
    count: usize,
}

fn header(r: &Reader) -> Result<Header> {
    let bad = |m: String| Error::format(None, m);
    let i16s =
        |at: usize| -> [i16; 3] { [0, 1, 2].map(|k| r.i16_at(at + 2 * k).unwrap_or_default()) };
    let dims = i16s(6).map(f64::from);
    let voxel_size = DVec3::from_array([0, 1, 2].map(|k| r.f32_at(12 + 4 * k).unwrap_or_default()));
    if voxel_size.min_element().is_nan()
        || voxel_size.min_element() <= 0.0
        || !voxel_size.is_finite()
    {
        return Err(bad(format!(
            "the header's voxel size ({}, {}, {}) is not positive",
            voxel_size.x, voxel_size.y, voxel_size.z
        )));
    }
    let scalars = r.i16_at(36).unwrap_or_default();
    let properties = r.i16_at(238).unwrap_or_default();
    if scalars < 0 || properties < 0 {
        return Err(bad(format!(
            "the header announces {scalars} scalars and {properties} properties per point"
        )));
    }
    let m: [f64; 16] = std::array::from_fn(|k| r.f32_at(440 + 4 * k).unwrap_or_default());
    // Stored row by row; glam is column-major.
    let mut vox_to_ras = DMat4::from_cols_array(&m).transpose();
    if m[15] == 0.0 {
        vox_to_ras = DMat4::IDENTITY;
    }
    if !vox_to_ras.is_finite() || DMat3::from_mat4(vox_to_ras).determinant().abs() < 1e-12 {
        return Err(bad("the header's vox_to_ras matrix is singular".to_string()));
    }
    let order = &r.bytes[948..951];
    let voxel_order = if order.iter().all(|b| b.is_ascii_alphabetic()) {
        [0, 1, 2].map(|k| order[k].to_ascii_uppercase())
    } else {
        axis_codes(&vox_to_ras)
    };
    let count = r.i32_at(988).unwrap_or_default().max(0) as usize;
    Ok(Header {
        dims,
        voxel_size,
        scalars: scalars as usize,
        properties: properties as usize,
        vox_to_ras,
        voxel_order,
        count,
    })
}

/// The world axis (0-2) and sign each voxel axis of `affine` points along most, chosen
/// greedily by the largest remaining component of the unit columns (nibabel's
/// `io_orientation` for affines that are not far from axis-aligned).
fn orientation(affine: &DMat4) -> [(usize, f64); 3] {
    let cols = [0, 1, 2].map(|c| affine.col(c).truncate().normalize_or_zero());
    let mut out = [(usize::MAX, 1.0); 3];
    let mut used = [false; 3];
    for _ in 0..3 {
        let mut best = (0.0, 0, 0);
        for (c, col) in cols.iter().enumerate() {
            if out[c].0 != usize::MAX {
                continue;
            }
            for (w, _) in used.iter().enumerate().filter(|(_, u)| !**u) {
                if col[w].abs() >= best.0 {
                    best = (col[w].abs(), c, w);
                }
            }
        }
        let (_, c, w) = best;
        out[c] = (w, cols[c][w].signum());
        used[w] = true;
    }
    out
}

/// The axis codes (RAS letters) of an affine's voxel axes.
fn axis_codes(affine: &DMat4) -> [u8; 3] {
    orientation(affine).map(|(w, s)| code(w, s))
}

fn code(world: usize, sign: f64) -> u8 {
    let (plus, minus) = [(b'R', b'L'), (b'A', b'P'), (b'S', b'I')][world];
    if sign > 0.0 {
        plus
    } else {
        minus
    }
}

/// The world axis and sign of one axis code.
fn axis_of_code(c: u8) -> Option<(usize, f64)> {
    match c {
        b'R' => Some((0, 1.0)),
        b'L' => Some((0, -1.0)),
        b'A' => Some((1, 1.0)),
        b'P' => Some((1, -1.0)),
        b'S' => Some((2, 1.0)),
        b'I' => Some((2, -1.0)),
        _ => None,
    }
}

/// The affine from the voxel coordinates of an array in the `voxel_order` orientation to
/// those of the same array in the orientation of `vox_to_ras` (nibabel: `inv_ornt_aff` of
/// `ornt_transform(voxel_order, aff2axcodes(vox_to_ras))`).
fn reorientation(h: &Header) -> Result<DMat4> {
    let target = orientation(&h.vox_to_ras);
    let mut m = DMat4::ZERO;
    m.w_axis = DVec4::W;
    for (i, &c) in h.voxel_order.iter().enumerate() {
        let (world, sign) = axis_of_code(c).ok_or_else(|| {
            Error::format(
                None,
                format!(
                    "voxel_order '{}' is not three of RLAPSI",
                    String::from_utf8_lossy(&h.voxel_order)
                ),
            )
        })?;
        let (j, target_sign) = target
            .iter()
            .enumerate()
            .find(|(_, (w, _))| *w == world)
            .map(|(j, &(_, s))| (j, s))
            .ok_or_else(|| Error::format(None, "voxel_order repeats an axis"))?;
        let flip = sign * target_sign;
        // Row i of the result reads coordinate j of the reoriented array.
        let centre = (h.dims[i] - 1.0) / 2.0;
        let mut row = DVec4::ZERO;
        row[j] = flip;
        row[3] = flip * -centre + centre;
        m.x_axis[i] = row[0];
        m.y_axis[i] = row[1];
        m.z_axis[i] = row[2];
        m.w_axis[i] = row[3];
    }
    Ok(m)
}

/// The affine from the file's voxel millimetres to world millimetres (see the module
/// documentation).
fn voxmm_to_world(h: &Header) -> Result<DMat4> {
    let scale = DMat4::from_scale(h.voxel_size.recip());
    let half = DMat4::from_translation(DVec3::splat(-0.5));
    Ok(h.vox_to_ras * reorientation(h)? * half * scale)
}

/// Reads a `.trk` file (see the module documentation).
pub fn read_trk(bytes: &[u8]) -> Result<Tracts> {
    if bytes.len() < HEADER_SIZE || &bytes[..5] != b"TRACK" {
        return Err(Error::format(
            None,
            format!(
                "not a TrackVis .trk file: expected 'TRACK' and a 1000-byte header, found {} bytes",
                bytes.len().min(HEADER_SIZE)
            ),
        ));
    }
    let little = Reader {
        bytes,
        big_endian: false,
    };
    let r = match little.i32_at(996) {
        Some(1000) => little,
        _ => Reader {
            bytes,
            big_endian: true,
        },
    };
    if r.i32_at(996) != Some(1000) {
        return Err(Error::format(
            None,
            "hdr_size is not 1000 in either byte order",
        ));
    }
    let h = header(&r)?;
    let to_world = voxmm_to_world(&h)?;
    let per_point = 3 + h.scalars;
    let mut tracts = Tracts::default();
    let mut at = HEADER_SIZE;
    while at < bytes.len() {
        let n = r.i32_at(at).ok_or_else(|| {
            Error::at_byte(at as u64, "the file ends inside a point count (truncated)")
        })?;
        let needed = (n.max(0) as usize)
            .checked_mul(per_point)
            .and_then(|v| v.checked_add(h.properties))
            .and_then(|v| v.checked_mul(4));
        let Some(size) = needed.filter(|&s| n >= 0 && at + 4 + s <= bytes.len()) else {
            return Err(Error::at_byte(
                at as u64,
                format!(
                    "tract {} announces {n} points, more than the file holds (truncated?)",
                    tracts.len() + 1
                ),
            ));
        };
        let start = at + 4;
        let line: Vec<DVec3> = (0..n as usize)
            .map(|k| {
                let p = start + 4 * per_point * k;
                let v = DVec3::new(
                    r.f32_at(p).unwrap_or(f64::NAN),
                    r.f32_at(p + 4).unwrap_or(f64::NAN),
                    r.f32_at(p + 8).unwrap_or(f64::NAN),
                );
                to_world.transform_point3(v)
            })
            .collect();
        tracts.push(&line);
        at = start + size;
    }
    if h.count != 0 && h.count != tracts.len() {
        return Err(Error::format(
            None,
            format!(
                "the header announces {} tracts but the file holds {} (truncated?)",
                h.count,
                tracts.len()
            ),
        ));
    }
    Ok(tracts)
}
