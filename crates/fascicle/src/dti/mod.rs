//! Diffusion tensor (DTI) volumes: a NIfTI map of tensors or principal eigenvectors turned
//! into one world-frame fibre direction per voxel, which [`crate::compare::voxels`] scores a
//! fibre field against, voxel by voxel.
//!
//! What a voxel holds is read from the shape of the volume (4D with 3, 6 or 9 values per
//! voxel, or 5D with the values on the fifth axis, as the NIfTI vector and symmetric-matrix
//! intents store them):
//! - 3: a principal eigenvector (FSL's `dti_V1`, MRtrix's `tensor2metric -vector`);
//! - 6: a symmetric tensor, whose component order differs between tools ([`TensorOrder`]);
//! - 9: a full 3 x 3 matrix, row by row.
//!
//! The frame of the vectors also differs ([`DtiFrame`]): MRtrix writes them in world
//! (scanner) coordinates, FSL and dipy along the voxel axes (FSL with x negated when the
//! affine's determinant is positive). A [`DtiConvention`] names both for a tool; without one,
//! a 6-value volume's order is found from the data: the order under which most tensors are
//! positive definite (as diffusion tensors are), an error when no order clearly wins; the
//! NIfTI symmetric-matrix intent says lower-triangular outright. A vector map says nothing
//! about its frame, so it needs the convention.
//!
//! Voxels whose values are all 0 or not finite are outside the map's mask and left out.

pub mod nifti;

use std::path::Path;

use glam::{DMat3, DVec3};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::geom::symmetric_eigen::symmetric_eigen;
use crate::io::read_file;
use crate::options::{Choice, OptionName};
use nifti::{read_nifti, NiftiVolumeData, INTENT_SYMMATRIX};

pub use nifti::looks_like_nifti;

/// The order of a symmetric tensor's six components.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TensorOrder {
    /// xx, xy, xz, yy, yz, zz (FSL's `dtifit --save_tensor`).
    Fsl,
    /// xx, yy, zz, xy, xz, yz (MRtrix's `dwi2tensor`).
    Mrtrix,
    /// xx, xy, yy, xz, yz, zz: the lower triangle row by row (dipy's `lower_triangular`,
    /// the NIfTI symmetric-matrix intent, ANTs, Camino).
    LowerTriangular,
}

crate::named_choices!(TensorOrder, "tensor component order", [
    Fsl => "fsl": "xx xy xz yy yz zz (FSL dtifit)",
    Mrtrix => "mrtrix": "xx yy zz xy xz yz (MRtrix dwi2tensor)",
    LowerTriangular => "lower-triangular": "xx xy yy xz yz zz (dipy, the NIfTI intent, ANTs)",
]);

impl TensorOrder {
    /// The tensor of six components in this order.
    pub fn matrix(self, c: [f64; 6]) -> [[f64; 3]; 3] {
        let [xx, xy, xz, yy, yz, zz] = match self {
            TensorOrder::Fsl => c,
            TensorOrder::Mrtrix => [c[0], c[3], c[4], c[1], c[5], c[2]],
            TensorOrder::LowerTriangular => [c[0], c[1], c[3], c[2], c[4], c[5]],
        };
        [[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]]
    }
}

/// The frame of a voxel's vector or tensor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DtiFrame {
    /// World (scanner) millimetres, the frame of the affine's output (MRtrix).
    World,
    /// Along the voxel axes i, j, k (dipy with the b-vectors as stored).
    Voxel,
    /// Along the voxel axes with i negated when the affine's determinant is positive (FSL).
    FslVoxel,
}

crate::named_choices!(DtiFrame, "DTI vector frame", [
    World => "world": "world (scanner) coordinates (MRtrix)",
    Voxel => "voxel": "along the voxel axes (dipy)",
    FslVoxel => "fsl-voxel": "along the voxel axes, i negated when det(affine) > 0 (FSL)",
]);

/// A tool's component order and frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DtiConvention {
    Fsl,
    Mrtrix,
    Dipy,
}

crate::named_choices!(DtiConvention, "DTI convention", [
    Fsl => "fsl": "FSL dtifit: order xx xy xz yy yz zz, vectors along the voxel axes (radiological)",
    Mrtrix => "mrtrix": "MRtrix: order xx yy zz xy xz yz, vectors in world coordinates",
    Dipy => "dipy": "dipy: lower-triangular order, vectors along the voxel axes",
]);

impl DtiConvention {
    /// The tool's tensor component order.
    pub fn order(self) -> TensorOrder {
        match self {
            DtiConvention::Fsl => TensorOrder::Fsl,
            DtiConvention::Mrtrix => TensorOrder::Mrtrix,
            DtiConvention::Dipy => TensorOrder::LowerTriangular,
        }
    }

    /// The frame of the tool's vectors and tensors.
    pub fn frame(self) -> DtiFrame {
        match self {
            DtiConvention::Fsl => DtiFrame::FslVoxel,
            DtiConvention::Mrtrix => DtiFrame::World,
            DtiConvention::Dipy => DtiFrame::Voxel,
        }
    }

    /// The convention whose order is `order`.
    fn of_order(order: TensorOrder) -> DtiConvention {
        match order {
            TensorOrder::Fsl => DtiConvention::Fsl,
            TensorOrder::Mrtrix => DtiConvention::Mrtrix,
            TensorOrder::LowerTriangular => DtiConvention::Dipy,
        }
    }
}

/// How to read a DTI volume.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DtiOptions {
    /// The tool that wrote the volume; `None` finds a tensor's order from the data (and
    /// takes that tool's frame).
    pub convention: Option<DtiConvention>,
    /// The vectors' frame, over the convention's.
    pub frame: Option<DtiFrame>,
    /// Voxels whose tensor has a lower fractional anisotropy are left out (0 keeps all).
    pub min_fa: f64,
}

impl Default for DtiOptions {
    fn default() -> Self {
        DtiOptions {
            convention: None,
            frame: None,
            min_fa: 0.0,
        }
    }
}

/// What a voxel of the volume holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum DtiContent {
    /// A principal eigenvector (3 values).
    Vector,
    /// A symmetric tensor (6 values).
    Tensor,
    /// A full 3 x 3 matrix (9 values).
    Matrix,
}

/// One voxel's fibre direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DtiVoxel {
    pub index: [u32; 3],
    /// The voxel's centre (world mm).
    pub position: DVec3,
    /// The principal direction, a unit vector in world coordinates (its sign is arbitrary).
    pub direction: DVec3,
    /// Fractional anisotropy (NaN for a vector map).
    pub fa: f64,
}

/// What was read and how (for the reports).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DtiReport {
    pub dims: [usize; 3],
    pub voxel_size_mm: [f64; 3],
    /// Which header fields gave the affine: "sform", "qform" or "voxel sizes".
    pub affine_source: &'static str,
    pub content: DtiContent,
    /// The tensor component order (for tensors).
    pub order: Option<TensorOrder>,
    /// Why that order: given, the NIfTI intent, or the shares of positive-definite tensors.
    pub order_rule: String,
    pub frame: DtiFrame,
    /// Voxels with a direction.
    pub voxels: usize,
    /// Voxels left out: all values 0 or not finite (the mask), and below `min_fa`.
    pub empty: usize,
    pub below_min_fa: usize,
    /// Tensors (among `voxels`) that are not positive definite.
    pub not_positive_definite: usize,
}

/// A DTI volume as directions.
#[derive(Debug, Clone, PartialEq)]
pub struct DtiVolume {
    pub voxels: Vec<DtiVoxel>,
    /// Voxel index to world mm.
    pub affine: glam::DMat4,
    pub report: DtiReport,
}

impl DtiVolume {
    /// The volume with every voxel's centre and direction mapped by the affine `m` (the
    /// directions by its linear part, normalised).
    pub fn transformed(&self, m: glam::DMat4) -> DtiVolume {
        let voxels = self
            .voxels
            .iter()
            .map(|v| DtiVoxel {
                position: m.transform_point3(v.position),
                direction: m.transform_vector3(v.direction).normalize(),
                ..*v
            })
            .collect();
        DtiVolume {
            voxels,
            affine: m * self.affine,
            report: self.report.clone(),
        }
    }
}

/// Reads a DTI volume from a NIfTI file (see the module documentation).
pub fn read_dti_volume(path: &Path, options: &DtiOptions) -> Result<DtiVolume> {
    let bytes = read_file(path)?;
    read_dti_bytes(&bytes, options).map_err(|e| e.with_path(path))
}

/// Reads a DTI volume from the bytes of a NIfTI file.
pub fn read_dti_bytes(bytes: &[u8], options: &DtiOptions) -> Result<DtiVolume> {
    if !(options.min_fa.is_finite() && (0.0..1.0).contains(&options.min_fa)) {
        return Err(Error::option(
            OptionName::MinFa,
            format!("must lie in [0, 1), not {}", options.min_fa),
        ));
    }
    let data = read_nifti(bytes)?;
    let (content, components) = content_of(&data)?;
    let values = Components::new(&data, components);
    let (order, order_rule) = match content {
        DtiContent::Tensor => {
            let (o, rule) = tensor_order(&data, &values, options)?;
            (Some(o), rule)
        }
        DtiContent::Vector | DtiContent::Matrix => (None, String::new()),
    };
    let frame = frame_of(content, order, options)?;
    let linear = DMat3::from_mat4(data.affine);
    let axes = DMat3::from_cols(
        linear.x_axis.normalize(),
        linear.y_axis.normalize(),
        linear.z_axis.normalize(),
    );
    let flip_i = frame == DtiFrame::FslVoxel && linear.determinant() > 0.0;
    let to_world = |v: DVec3| -> DVec3 {
        let v = if flip_i {
            DVec3::new(-v.x, v.y, v.z)
        } else {
            v
        };
        match frame {
            DtiFrame::World => v,
            DtiFrame::Voxel | DtiFrame::FslVoxel => axes * v,
        }
        .normalize_or_zero()
    };
    let dims = [data.dim(0), data.dim(1), data.dim(2)];
    let mut report = DtiReport {
        dims,
        voxel_size_mm: [
            linear.x_axis.length(),
            linear.y_axis.length(),
            linear.z_axis.length(),
        ],
        affine_source: data.affine_source,
        content,
        order,
        order_rule,
        frame,
        voxels: 0,
        empty: 0,
        below_min_fa: 0,
        not_positive_definite: 0,
    };
    let mut voxels = Vec::new();
    for v in 0..data.spatial_len() {
        let Some(c) = values.of(v) else {
            report.empty += 1;
            continue;
        };
        let (direction, fa, positive) = match (content, order) {
            (DtiContent::Tensor, Some(o)) => principal(o.matrix(tensor6(&c))),
            (DtiContent::Matrix, _) => principal(matrix9(&c)),
            _ => (DVec3::new(c[0], c[1], c[2]), f64::NAN, true),
        };
        if fa < options.min_fa {
            report.below_min_fa += 1;
            continue;
        }
        let direction = to_world(direction);
        if direction == DVec3::ZERO || !direction.is_finite() {
            report.empty += 1;
            continue;
        }
        report.not_positive_definite += usize::from(!positive);
        let index = [
            (v % dims[0]) as u32,
            ((v / dims[0]) % dims[1]) as u32,
            (v / (dims[0] * dims[1])) as u32,
        ];
        let ijk = DVec3::new(index[0] as f64, index[1] as f64, index[2] as f64);
        voxels.push(DtiVoxel {
            index,
            position: data.affine.transform_point3(ijk),
            direction,
            fa,
        });
    }
    report.voxels = voxels.len();
    if voxels.is_empty() {
        return Err(Error::input(
            "the DTI volume has no voxel with a direction (every voxel is 0, not finite or \
             below the minimum FA)",
        ));
    }
    Ok(DtiVolume {
        voxels,
        affine: data.affine,
        report,
    })
}

/// What the volume's shape says a voxel holds, and how many values.
fn content_of(data: &NiftiVolumeData) -> Result<(DtiContent, usize)> {
    let d = &data.dims;
    let count = match d.len() {
        4 => Some(d[3]),
        5 if d[3] == 1 => Some(d[4]),
        _ => None,
    };
    match count {
        Some(3) => Ok((DtiContent::Vector, 3)),
        Some(6) => Ok((DtiContent::Tensor, 6)),
        Some(9) => Ok((DtiContent::Matrix, 9)),
        _ => Err(Error::format(
            None,
            format!(
                "the volume's shape is {d:?}: a DTI map has 3 (a principal eigenvector), 6 (a \
                 tensor) or 9 (a matrix) values per voxel, on a 4th axis or on a 5th after an \
                 axis of 1"
            ),
        )),
    }
}

/// A voxel's values, read from the component axis.
struct Components<'a> {
    data: &'a NiftiVolumeData,
    count: usize,
    stride: usize,
}

impl<'a> Components<'a> {
    fn new(data: &'a NiftiVolumeData, count: usize) -> Self {
        Components {
            data,
            count,
            stride: data.spatial_len(),
        }
    }

    /// The values of voxel `v`; `None` when all are 0 or any is not finite.
    fn of(&self, v: usize) -> Option<[f64; 9]> {
        let mut c = [0.0; 9];
        for (q, slot) in c.iter_mut().enumerate().take(self.count) {
            *slot = self.data.values[v + q * self.stride];
        }
        let used = &c[..self.count];
        (used.iter().all(|x| x.is_finite()) && used.iter().any(|&x| x != 0.0)).then_some(c)
    }
}

fn tensor6(c: &[f64; 9]) -> [f64; 6] {
    [c[0], c[1], c[2], c[3], c[4], c[5]]
}

fn matrix9(c: &[f64; 9]) -> [[f64; 3]; 3] {
    // Symmetrised: the tensor a full matrix stands for.
    let m = |i: usize, j: usize| 0.5 * (c[3 * i + j] + c[3 * j + i]);
    [
        [m(0, 0), m(0, 1), m(0, 2)],
        [m(1, 0), m(1, 1), m(1, 2)],
        [m(2, 0), m(2, 1), m(2, 2)],
    ]
}

/// The principal eigenvector, the fractional anisotropy and whether the tensor is positive
/// definite.
fn principal(m: [[f64; 3]; 3]) -> (DVec3, f64, bool) {
    let e = symmetric_eigen(m);
    let [l1, l2, l3] = e.values;
    let norm = (l1 * l1 + l2 * l2 + l3 * l3).sqrt();
    let spread = ((l1 - l2).powi(2) + (l2 - l3).powi(2) + (l3 - l1).powi(2)).sqrt();
    let fa = if norm > 0.0 {
        (0.5f64).sqrt() * spread / norm
    } else {
        0.0
    };
    (e.vectors[0], fa, l3 > 0.0)
}

/// True when the symmetric matrix is positive definite (Sylvester's criterion).
fn positive_definite(m: [[f64; 3]; 3]) -> bool {
    let minor2 = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    m[0][0] > 0.0 && minor2 > 0.0 && DMat3::from_cols_array_2d(&m).determinant() > 0.0
}

/// The tensor component order: given, said by the NIfTI intent, or the one under which
/// clearly most tensors are positive definite.
fn tensor_order(
    data: &NiftiVolumeData,
    values: &Components,
    options: &DtiOptions,
) -> Result<(TensorOrder, String)> {
    if let Some(c) = options.convention {
        return Ok((c.order(), format!("given: the {} convention", c.name())));
    }
    if data.dims.len() == 5 && data.intent == INTENT_SYMMATRIX {
        return Ok((
            TensorOrder::LowerTriangular,
            "the file's NIfTI symmetric-matrix intent".to_string(),
        ));
    }
    let tensors: Vec<[f64; 6]> = (0..data.spatial_len())
        .filter_map(|v| values.of(v))
        .map(|c| tensor6(&c))
        .collect();
    let shares: Vec<(TensorOrder, f64)> = TensorOrder::ALL
        .iter()
        .map(|&o| {
            let pd = tensors
                .iter()
                .filter(|&&c| positive_definite(o.matrix(c)))
                .count();
            (o, pd as f64 / tensors.len().max(1) as f64)
        })
        .collect();
    let mut ranked = shares.clone();
    ranked.sort_by(|a, b| b.1.total_cmp(&a.1));
    let listing: Vec<String> = shares
        .iter()
        .map(|(o, s)| format!("{} {:.0}%", o.name(), 100.0 * s))
        .collect();
    let (best, share) = ranked[0];
    if share >= 0.75 && share - ranked[1].1 >= 0.25 {
        return Ok((
            best,
            format!(
                "found: positive-definite tensors by order: {}",
                listing.join(", ")
            ),
        ));
    }
    Err(Error::input(format!(
        "cannot tell the tensor component order from the data (positive-definite tensors by \
         order: {}): give the convention that wrote it ({}): fsl, mrtrix or dipy",
        listing.join(", "),
        OptionName::DtiConvention
    )))
}

/// The vectors' frame: given, else the convention's (given or found from the order).
fn frame_of(
    content: DtiContent,
    order: Option<TensorOrder>,
    options: &DtiOptions,
) -> Result<DtiFrame> {
    if let Some(f) = options.frame {
        return Ok(f);
    }
    if let Some(c) = options.convention {
        return Ok(c.frame());
    }
    match order {
        Some(o) => Ok(DtiConvention::of_order(o).frame()),
        None => Err(Error::input(format!(
            "a {} map does not say the frame of its vectors: give the convention that wrote \
             it ({}): fsl (dtifit's V1), mrtrix (tensor2metric -vector) or dipy; or the frame \
             ({})",
            match content {
                DtiContent::Vector => "principal-eigenvector",
                _ => "matrix",
            },
            OptionName::DtiConvention,
            OptionName::DtiFrame
        ))),
    }
}

#[cfg(test)]
mod tests;
