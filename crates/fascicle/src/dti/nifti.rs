//! NIfTI-1 volumes (`.nii`, `.nii.gz`): the header and voxels through the `nifti` crate, the
//! voxel-to-world affine chosen as nibabel's `get_best_affine` does (sform when its code is
//! set, else qform, else the base affine of the voxel sizes), and checks that turn a
//! truncated, garbled or singular file into an error before any voxel is read.

use std::io::Read;

use glam::{DMat3, DMat4, DVec3, DVec4};
use nifti::{InMemNiftiObject, NiftiHeader, NiftiObject, RandomAccessNiftiVolume};

use crate::error::{Error, Result};

/// The NIfTI-1 symmetric-matrix intent (`NIFTI_INTENT_SYMMATRIX`): a 5D volume whose fifth
/// axis holds the lower triangle of a matrix, row by row.
pub const INTENT_SYMMATRIX: i16 = 1005;

/// Size of a NIfTI-1 header in bytes.
const HEADER_BYTES: usize = 348;

/// True when `bytes` (as stored: gzip or not) look like a NIfTI-1 file: the gzip magic, or
/// `n+1` / `ni1` at byte 344.
pub fn looks_like_nifti(bytes: &[u8]) -> bool {
    bytes.starts_with(&[0x1f, 0x8b]) || is_plain_nifti(bytes)
}

fn is_plain_nifti(bytes: &[u8]) -> bool {
    bytes.len() >= HEADER_BYTES && (bytes[344..348] == *b"n+1\0" || bytes[344..348] == *b"ni1\0")
}

/// A NIfTI volume read into memory: its shape, affine and every voxel value (scaled by
/// `scl_slope`/`scl_inter` as the format asks), x fastest.
#[derive(Debug, Clone, PartialEq)]
pub struct NiftiVolumeData {
    /// The extents of axes 1-7 that the file uses (`dim[1..=dim[0]]`).
    pub dims: Vec<usize>,
    /// Voxel index (i, j, k, 1) to world millimetres.
    pub affine: DMat4,
    /// Which header fields gave the affine: "sform", "qform" or "voxel sizes".
    pub affine_source: &'static str,
    /// `NIFTI_INTENT_*` code.
    pub intent: i16,
    /// The values, index `i + nx (j + ny (k + nz (t + ...)))`.
    pub values: Vec<f64>,
}

impl NiftiVolumeData {
    /// The number of voxels of the first three axes.
    pub fn spatial_len(&self) -> usize {
        self.dims.iter().take(3).product()
    }

    /// The extent of axis `a` (1 past the used axes).
    pub fn dim(&self, a: usize) -> usize {
        self.dims.get(a).copied().unwrap_or(1)
    }
}

/// Reads a NIfTI-1 file from its bytes (gzip-compressed or not). Errors: not NIfTI, a
/// truncated file (the voxels the header declares are missing), a header from a separate
/// `.hdr`/`.img` pair, a complex or RGB voxel type, and an affine that is singular or not
/// finite.
pub fn read_nifti(bytes: &[u8]) -> Result<NiftiVolumeData> {
    let plain = decompress(bytes)?;
    if !is_plain_nifti(&plain) {
        return Err(Error::format(
            None,
            "not a NIfTI-1 file (no 'n+1' or 'ni1' magic at byte 344)",
        ));
    }
    if plain[344..348] == *b"ni1\0" {
        return Err(Error::format(
            None,
            "this NIfTI header keeps its voxels in a separate .img file: give a single-file \
             .nii or .nii.gz (fslchfiletype NIFTI_GZ, or mrconvert)",
        ));
    }
    let header = NiftiHeader::from_reader(&plain[..]).map_err(nifti_error)?;
    let dims = check_dims(&header)?;
    check_length(&header, &dims, plain.len())?;
    let (affine, affine_source) = best_affine(&header)?;
    let object = InMemNiftiObject::from_reader(&plain[..]).map_err(nifti_error)?;
    let volume = object.volume();
    let values = read_values(volume, &dims)?;
    Ok(NiftiVolumeData {
        dims,
        affine,
        affine_source,
        intent: header.intent_code,
        values,
    })
}

fn nifti_error(e: nifti::NiftiError) -> Error {
    Error::format(None, format!("cannot read the NIfTI file: {e}"))
}

fn decompress(bytes: &[u8]) -> Result<Vec<u8>> {
    if !bytes.starts_with(&[0x1f, 0x8b]) {
        return Ok(bytes.to_vec());
    }
    let mut out = Vec::new();
    flate2::read::MultiGzDecoder::new(bytes)
        .read_to_end(&mut out)
        .map_err(|e| {
            Error::format(
                None,
                format!("the gzip stream is damaged or truncated ({e})"),
            )
        })?;
    Ok(out)
}

/// The used extents, checked: 1 to 7 axes, none of extent 0.
fn check_dims(header: &NiftiHeader) -> Result<Vec<usize>> {
    let n = header.dim[0] as usize;
    if !(1..=7).contains(&n) {
        return Err(Error::format(
            None,
            format!("the header's dim[0] is {n}: a NIfTI volume has 1 to 7 axes"),
        ));
    }
    let dims: Vec<usize> = header.dim[1..=n].iter().map(|&d| d as usize).collect();
    if dims.contains(&0) {
        return Err(Error::format(
            None,
            format!("the header gives an axis of extent 0 (dim = {dims:?})"),
        ));
    }
    Ok(dims)
}

/// Errors when the file is shorter than the header's voxel offset plus its voxels.
fn check_length(header: &NiftiHeader, dims: &[usize], len: usize) -> Result<()> {
    let bits = header.bitpix.max(0) as u64;
    let count = dims.iter().map(|&d| d as u64).product::<u64>();
    let offset = header.vox_offset.max(HEADER_BYTES as f32) as u64;
    let needed = offset.saturating_add(count.saturating_mul(bits) / 8);
    if (len as u64) < needed {
        return Err(Error::format(
            None,
            format!(
                "the file is truncated: its header declares {} voxels of {} bits from byte {}, \
                 {} bytes in all, but it holds {} bytes",
                count, bits, offset, needed, len
            ),
        ));
    }
    Ok(())
}

/// Every value, x fastest, scaled as the header asks.
fn read_values(volume: &impl RandomAccessNiftiVolume, dims: &[usize]) -> Result<Vec<f64>> {
    let total: usize = dims.iter().product();
    let shape: Vec<u16> = volume.dim().to_vec();
    let mut coords = vec![0u16; shape.len()];
    let mut values = Vec::with_capacity(total);
    for _ in 0..total {
        values.push(volume.get_f64(&coords).map_err(nifti_error)?);
        for (c, &d) in coords.iter_mut().zip(&shape) {
            *c += 1;
            if *c < d {
                break;
            }
            *c = 0;
        }
    }
    Ok(values)
}

/// The voxel-to-world affine as nibabel's `get_best_affine` picks it: the sform when
/// `sform_code > 0`, else the qform when `qform_code > 0`, else the voxel sizes (centred, x
/// flipped, as ANALYZE images are). Errors when it is not finite or singular.
pub fn best_affine(header: &NiftiHeader) -> Result<(DMat4, &'static str)> {
    let (m, source) = if header.sform_code > 0 {
        (sform(header), "sform")
    } else if header.qform_code > 0 {
        (qform(header), "qform")
    } else {
        (base_affine(header), "voxel sizes")
    };
    let linear = DMat3::from_mat4(m);
    let det = linear.determinant();
    if !m.is_finite() || det.is_nan() || det.abs() <= 1e-12 {
        return Err(Error::format(
            None,
            format!(
                "the {source} affine is singular or not finite (rows {:?}, {:?}, {:?}): the \
                 voxels have no place in space",
                m.row(0).to_array(),
                m.row(1).to_array(),
                m.row(2).to_array()
            ),
        ));
    }
    Ok((m, source))
}

fn sform(h: &NiftiHeader) -> DMat4 {
    let row = |r: [f32; 4]| DVec4::new(r[0] as f64, r[1] as f64, r[2] as f64, r[3] as f64);
    DMat4::from_cols(row(h.srow_x), row(h.srow_y), row(h.srow_z), DVec4::W).transpose()
}

/// The qform: the rotation of the unit quaternion (a, b, c, d) with a = sqrt(1 - b² - c² -
/// d²), times the voxel sizes, the third negated when `qfac = pixdim[0]` is -1.
fn qform(h: &NiftiHeader) -> DMat4 {
    let (b, c, d) = (h.quatern_b as f64, h.quatern_c as f64, h.quatern_d as f64);
    let a2 = 1.0 - (b * b + c * c + d * d);
    let (a, b, c, d) = if a2 < 1e-7 {
        // Not a unit quaternion: normalise (b, c, d) and take a = 0, as nifti1_io does.
        let n = (b * b + c * c + d * d).sqrt();
        (0.0, b / n, c / n, d / n)
    } else {
        (a2.sqrt(), b, c, d)
    };
    let r = DMat3::from_cols(
        DVec3::new(
            a * a + b * b - c * c - d * d,
            2.0 * (b * c + a * d),
            2.0 * (b * d - a * c),
        ),
        DVec3::new(
            2.0 * (b * c - a * d),
            a * a + c * c - b * b - d * d,
            2.0 * (c * d + a * b),
        ),
        DVec3::new(
            2.0 * (b * d + a * c),
            2.0 * (c * d - a * b),
            a * a + d * d - c * c - b * b,
        ),
    );
    let qfac = if h.pixdim[0] < 0.0 { -1.0 } else { 1.0 };
    let s = DVec3::new(
        h.pixdim[1] as f64,
        h.pixdim[2] as f64,
        qfac * h.pixdim[3] as f64,
    );
    let m = r * DMat3::from_diagonal(s);
    let t = DVec3::new(h.quatern_x as f64, h.quatern_y as f64, h.quatern_z as f64);
    DMat4::from_cols(
        m.x_axis.extend(0.0),
        m.y_axis.extend(0.0),
        m.z_axis.extend(0.0),
        t.extend(1.0),
    )
}

/// nibabel's base affine: voxel sizes on the diagonal, x negated, the centre voxel at 0.
fn base_affine(h: &NiftiHeader) -> DMat4 {
    let size = |a: usize| {
        let s = h.pixdim[a].abs() as f64;
        if s > 0.0 {
            s
        } else {
            1.0
        }
    };
    let zoom = DVec3::new(-size(1), size(2), size(3));
    let extent = |a: usize| {
        if a <= h.dim[0] as usize {
            h.dim[a] as f64
        } else {
            1.0
        }
    };
    let centre = DVec3::new(
        (extent(1) - 1.0) / 2.0,
        (extent(2) - 1.0) / 2.0,
        (extent(3) - 1.0) / 2.0,
    );
    let t = -zoom * centre;
    DMat4::from_cols(
        DVec4::new(zoom.x, 0.0, 0.0, 0.0),
        DVec4::new(0.0, zoom.y, 0.0, 0.0),
        DVec4::new(0.0, 0.0, zoom.z, 0.0),
        t.extend(1.0),
    )
}

/// A single-file NIfTI-1 (`.nii`) of float32 values, x fastest (then the 4th and 5th axes),
/// placed by `affine` (written as the sform, code 2 "aligned"; no qform), little-endian.
/// What fascicle's tests and a user's script can write a DTI map with; panics when `values`
/// does not hold one value per voxel or an axis exceeds 32767.
pub fn write_nifti_f32(dims: &[usize], affine: DMat4, intent: i16, values: &[f32]) -> Vec<u8> {
    assert_eq!(
        values.len(),
        dims.iter().product::<usize>(),
        "one value per voxel"
    );
    assert!(dims.len() <= 7 && dims.iter().all(|&d| d <= i16::MAX as usize));
    let mut h = vec![0u8; 352];
    let put_i16 =
        |h: &mut Vec<u8>, at: usize, v: i16| h[at..at + 2].copy_from_slice(&v.to_le_bytes());
    let put_f32 =
        |h: &mut Vec<u8>, at: usize, v: f32| h[at..at + 4].copy_from_slice(&v.to_le_bytes());
    h[0..4].copy_from_slice(&348i32.to_le_bytes());
    put_i16(&mut h, 40, dims.len() as i16);
    for (a, &d) in dims.iter().enumerate() {
        put_i16(&mut h, 42 + 2 * a, d as i16);
    }
    put_i16(&mut h, 68, intent);
    put_i16(&mut h, 70, 16); // float32
    put_i16(&mut h, 72, 32);
    let linear = DMat3::from_mat4(affine);
    put_f32(&mut h, 76, 1.0);
    for (a, axis) in [linear.x_axis, linear.y_axis, linear.z_axis]
        .iter()
        .enumerate()
    {
        put_f32(&mut h, 80 + 4 * a, axis.length() as f32);
    }
    put_f32(&mut h, 108, 352.0);
    put_f32(&mut h, 112, 1.0);
    put_i16(&mut h, 254, 2); // sform_code: aligned
    for r in 0..3 {
        for c in 0..4 {
            put_f32(&mut h, 280 + 16 * r + 4 * c, affine.col(c)[r] as f32);
        }
    }
    h[344..348].copy_from_slice(b"n+1\0");
    for v in values {
        h.extend_from_slice(&v.to_le_bytes());
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header() -> NiftiHeader {
        NiftiHeader {
            dim: [3, 2, 3, 4, 1, 1, 1, 1],
            pixdim: [1.0, 2.0, 3.0, 4.0, 0.0, 0.0, 0.0, 0.0],
            sform_code: 0,
            qform_code: 0,
            ..NiftiHeader::default()
        }
    }

    #[test]
    fn sform_wins_over_qform() {
        let mut h = header();
        h.sform_code = 1;
        h.qform_code = 1;
        h.srow_x = [-2.0, 0.0, 0.0, 10.0];
        h.srow_y = [0.0, 3.0, 0.0, 20.0];
        h.srow_z = [0.0, 0.0, 4.0, 30.0];
        let (m, source) = best_affine(&h).unwrap();
        assert_eq!(source, "sform");
        let p = m.transform_point3(DVec3::new(1.0, 1.0, 1.0));
        assert_eq!(p, DVec3::new(8.0, 23.0, 34.0));
    }

    #[test]
    fn qform_of_a_half_turn_about_z_with_qfac() {
        // b = c = 0, d = 1: a = 0, a rotation by 180 degrees about z.
        let mut h = header();
        h.qform_code = 1;
        h.quatern_d = 1.0;
        h.pixdim[0] = -1.0;
        h.quatern_x = 5.0;
        let (m, source) = best_affine(&h).unwrap();
        assert_eq!(source, "qform");
        let p = m.transform_point3(DVec3::new(1.0, 1.0, 1.0));
        assert!(
            (p - DVec3::new(5.0 - 2.0, -3.0, -4.0)).length() < 1e-12,
            "{p}"
        );
    }

    #[test]
    fn qform_of_a_quarter_turn_about_x() {
        let mut h = header();
        h.qform_code = 1;
        let s = std::f64::consts::FRAC_1_SQRT_2 as f32;
        h.quatern_b = s;
        let (m, _) = best_affine(&h).unwrap();
        // x stays; y goes to z, z to -y.
        let p = m.transform_vector3(DVec3::new(0.0, 1.0, 1.0));
        assert!((p - DVec3::new(0.0, -4.0, 3.0)).length() < 1e-6, "{p}");
    }

    #[test]
    fn base_affine_centres_and_flips_x() {
        let (m, source) = best_affine(&header()).unwrap();
        assert_eq!(source, "voxel sizes");
        assert_eq!(m.transform_point3(DVec3::new(0.5, 1.0, 1.5)), DVec3::ZERO);
        assert_eq!(m.transform_vector3(DVec3::X), DVec3::new(-2.0, 0.0, 0.0));
    }

    #[test]
    fn singular_sform_is_an_error() {
        let mut h = header();
        h.sform_code = 2;
        h.srow_x = [1.0, 0.0, 0.0, 0.0];
        h.srow_y = [2.0, 0.0, 0.0, 0.0];
        h.srow_z = [0.0, 0.0, 1.0, 0.0];
        let e = best_affine(&h).unwrap_err().to_string();
        assert!(e.contains("singular"), "{e}");
    }

    #[test]
    fn garbage_and_truncation_are_errors() {
        assert!(read_nifti(b"").is_err());
        assert!(read_nifti(&[0u8; 400]).is_err());
        let gz = [0x1f, 0x8b, 8, 0, 0, 0];
        let e = read_nifti(&gz).unwrap_err().to_string();
        assert!(e.contains("gzip"), "{e}");
    }
}
