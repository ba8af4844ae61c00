//! A DTI volume against a field, voxel by voxel: at the centre of every voxel with a
//! direction that lies inside the mesh, the angle between the voxel's principal direction and
//! the fibre of the tet holding the centre, folded to 0-90 degrees; the same against the long
//! axis; both by region, as for tracts ([`super::compare`]).
//!
//! A volume's field of view is usually larger than the muscle, so most voxels lie outside it
//! and that is no error; the frame check is the other way round: at least half of the
//! muscle's volume must lie in the field of view, and some voxel with a direction inside it.
//!
//! Cost: O(n log n) to index the mesh, O(voxels log n) to score, in parallel, the results in
//! voxel order (the same for any thread count).

use std::path::Path;

use glam::DVec3;
use rayon::prelude::*;
use serde::Serialize;

use super::{overall, regions, score_columns, AngleSummary, Context, RegionAngles, Score};
use crate::dti::{DtiReport, DtiVolume};
use crate::error::{Error, Result};
use crate::field::Field;
use crate::io::write_atomic;

/// One voxel inside the mesh, scored.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VoxelScore {
    pub index: [u32; 3],
    /// Fractional anisotropy (NaN for a vector map).
    pub fa: f64,
    /// The voxel's principal direction (world, unit).
    pub direction: DVec3,
    pub score: Score,
}

/// What [`compare_voxels`] measured.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VoxelComparison {
    /// "dti volume" (a tract comparison has no such key).
    pub measured: &'static str,
    pub volume: DtiReport,
    /// Voxels with a direction, those inside the mesh, and their share.
    pub points: usize,
    pub inside: usize,
    pub inside_share: f64,
    /// The share of the muscle's volume inside the volume's field of view.
    pub muscle_in_view_share: f64,
    pub field: AngleSummary,
    pub long_axis: AngleSummary,
    pub long_axis_direction: [f64; 3],
    pub regions: Vec<RegionAngles>,
}

/// The comparison and the scores of the voxels inside the mesh (in voxel order).
#[derive(Debug, Clone)]
pub struct VoxelCompared {
    pub comparison: VoxelComparison,
    pub scores: Vec<VoxelScore>,
}

/// Scores `volume` against `field` (see the module documentation). Errors when less than
/// half of the muscle lies in the volume's field of view, or no voxel with a direction lies
/// inside the muscle (the frames differ).
pub fn compare_voxels(field: &Field, volume: &DtiVolume) -> Result<VoxelCompared> {
    let (surface, _) = field.mesh.boundary_surface();
    let context = Context::new(field, &surface)?;
    let in_view = muscle_in_view_share(field, volume);
    if in_view < 0.5 {
        return Err(frame_error(field, volume, in_view));
    }
    let scores: Vec<VoxelScore> = volume
        .voxels
        .par_iter()
        .filter_map(|v| {
            let hit = context.locator.locate_bvh(v.position)?;
            Some(VoxelScore {
                index: v.index,
                fa: v.fa,
                direction: v.direction,
                score: context.score_at(v.position, v.direction, Some(hit)),
            })
        })
        .collect();
    let plain: Vec<Score> = scores.iter().map(|s| s.score).collect();
    let Some((field_angles, axis_angles)) = overall(&plain) else {
        return Err(Error::input(format!(
            "none of the {} voxels with a direction lies inside the muscle: the volume's mask \
             misses it, or the frames differ (scale or transform the volume into the muscle's)",
            volume.voxels.len()
        )));
    };
    let comparison = VoxelComparison {
        measured: "dti volume",
        volume: volume.report.clone(),
        points: volume.voxels.len(),
        inside: scores.len(),
        inside_share: scores.len() as f64 / volume.voxels.len() as f64,
        muscle_in_view_share: in_view,
        field: field_angles,
        long_axis: axis_angles,
        long_axis_direction: context.axis.to_array(),
        regions: regions(&plain),
    };
    Ok(VoxelCompared { comparison, scores })
}

/// The volume-weighted share of the tets whose centroid lies in the volume's field of view.
fn muscle_in_view_share(field: &Field, volume: &DtiVolume) -> f64 {
    let to_voxel = volume.affine.inverse();
    let dims = volume.report.dims;
    let (inside, total) = (0..field.mesh.tets.len())
        .into_par_iter()
        .map(|t| {
            let corners = field.mesh.corners(t);
            let c = corners.iter().sum::<DVec3>() / 4.0;
            let v = ((corners[1] - corners[0])
                .cross(corners[2] - corners[0])
                .dot(corners[3] - corners[0])
                / 6.0)
                .abs();
            let ijk = to_voxel.transform_point3(c);
            let seen = (0..3).all(|a| ijk[a] >= -0.5 && ijk[a] <= dims[a] as f64 - 0.5);
            (if seen { v } else { 0.0 }, v)
        })
        .reduce(|| (0.0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1));
    if total > 0.0 {
        inside / total
    } else {
        0.0
    }
}

fn frame_error(field: &Field, volume: &DtiVolume, share: f64) -> Error {
    let muscle = crate::geom::Aabb::from_points(&field.mesh.nodes);
    let d = volume.report.dims;
    let corners = [0.0, 1.0].into_iter().flat_map(|a| {
        [0.0, 1.0].into_iter().flat_map(move |b| {
            [0.0, 1.0].into_iter().map(move |c| {
                DVec3::new(
                    a * (d[0] as f64 - 1.0),
                    b * (d[1] as f64 - 1.0),
                    c * (d[2] as f64 - 1.0),
                )
            })
        })
    });
    let world: Vec<DVec3> = corners
        .map(|ijk| volume.affine.transform_point3(ijk))
        .collect();
    let view = crate::geom::Aabb::from_points(&world);
    let show = |v: DVec3| format!("({:.1}, {:.1}, {:.1})", v.x, v.y, v.z);
    Error::input(format!(
        "only {:.0}% of the muscle lies in the DTI volume's field of view: the frames differ \
         (the volume spans {} to {}, the muscle {} to {}): scale or transform the volume into \
         the muscle's",
        100.0 * share,
        show(view.min),
        show(view.max),
        show(muscle.min),
        show(muscle.max)
    ))
}

/// Writes the scores of the voxels inside the mesh as CSV: i, j, k (0-based), fa, then the
/// columns of a tract point's score.
pub fn write_voxel_scores_csv(path: &Path, scores: &[VoxelScore]) -> Result<()> {
    write_atomic(path, |w| {
        writeln!(
            w,
            "i,j,k,fa,x,y,z,inside,field_angle_deg,long_axis_angle_deg,depth_mm,along_axis"
        )?;
        for s in scores {
            let fa = if s.fa.is_nan() {
                String::new()
            } else {
                format!("{:.4}", s.fa)
            };
            writeln!(
                w,
                "{},{},{},{fa},{}",
                s.index[0],
                s.index[1],
                s.index[2],
                score_columns(&s.score)
            )?;
        }
        Ok(())
    })
}
