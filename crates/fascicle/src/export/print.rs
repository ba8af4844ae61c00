//! The printing set (`fascicle print OUTDIR`, `run --print`): the muscle and its fiber tubes,
//! each cut in two halves along a plane through the long axis and closed by flat caps, so every
//! half prints lying on its cap and the halves glue together; and the two-material model (the
//! muscle with the tubes as cavities, and the tubes) for a dual-extrusion 3MF.
//!
//! The plane passes through the area centroid of the surface and contains its long axis and
//! its middle axis (its [`PrincipalAxes`]), so the cut is the
//! widest section and the halves are as flat as the muscle allows. The muscle halves are cut
//! from the body with cavities: each shows grooves where the fiber halves lie.

use glam::DVec3;
use serde::Serialize;

use crate::error::{Error, Result};
use crate::export::threemf::{two_material_model, TwoMaterialModel, TwoMaterialReport};
use crate::surface::cut::{cut_and_cap, CutReport, HalfSpace, DEFAULT_CAP_GROUP};
use crate::surface::principal_axes::{principal_axes, PrincipalAxes};
use crate::surface::TriMesh;

/// The plane of the print cut: through the centroid, containing the long and middle axes
/// (normal along the short axis). The half-space keeps the side opposite the normal.
pub fn print_plane(surface: &TriMesh) -> Result<HalfSpace> {
    let axes =
        principal_axes(surface).ok_or_else(|| Error::input("the surface has no area to print"))?;
    HalfSpace::new(
        DVec3::from_array(axes.centroid),
        DVec3::from_array(axes.axes[2]),
    )
}

/// The printing set.
#[derive(Debug, Clone)]
pub struct PrintSet {
    /// Muscle halves (with grooves where fibers lie), behind and in front of the plane.
    pub muscle_halves: [TriMesh; 2],
    /// Fiber tube halves, same sides.
    pub fiber_halves: [TriMesh; 2],
    /// The two-material model for the 3MF (whole bodies).
    pub model: TwoMaterialModel,
    pub report: PrintReport,
}

/// What the printing set contains.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PrintReport {
    pub plane: HalfSpace,
    pub axes: PrincipalAxes,
    pub muscle_cuts: [CutReport; 2],
    pub fiber_cuts: [CutReport; 2],
    /// Volumes of the halves: muscle a, muscle b, fibers a, fibers b.
    pub half_volumes: [f64; 4],
    pub volumes: TwoMaterialReport,
}

/// Builds the printing set from the closed muscle `surface` and fitted `tubes` (triangle `t` of
/// tube `tube_of[t]`; pass an empty mesh for a muscle alone). The tubes must lie strictly
/// inside the surface and apart (see [`crate::export::tubes::TubeOptions::fit`]).
pub fn print_set(surface: &TriMesh, tubes: &TriMesh, tube_of: &[u32]) -> Result<PrintSet> {
    let axes =
        principal_axes(surface).ok_or_else(|| Error::input("the surface has no area to print"))?;
    let plane = HalfSpace::new(
        DVec3::from_array(axes.centroid),
        DVec3::from_array(axes.axes[2]),
    )?;
    let model = two_material_model(surface, tubes, tube_of)?;
    let sides = [plane, plane.flipped()];
    let mut muscle_halves: [TriMesh; 2] = Default::default();
    let mut fiber_halves: [TriMesh; 2] = Default::default();
    let mut muscle_cuts: [CutReport; 2] = Default::default();
    let mut fiber_cuts: [CutReport; 2] = Default::default();
    for (k, side) in sides.iter().enumerate() {
        let (m, r) = cut_and_cap(&model.muscle, side, DEFAULT_CAP_GROUP)?;
        muscle_halves[k] = m;
        muscle_cuts[k] = r;
        if !tubes.is_empty() {
            let (f, r) = cut_and_cap(tubes, side, DEFAULT_CAP_GROUP)?;
            fiber_halves[k] = f;
            fiber_cuts[k] = r;
        }
    }
    let half_volumes = [
        muscle_halves[0].signed_volume(),
        muscle_halves[1].signed_volume(),
        fiber_halves[0].signed_volume(),
        fiber_halves[1].signed_volume(),
    ];
    let report = PrintReport {
        plane,
        axes,
        muscle_cuts,
        fiber_cuts,
        half_volumes,
        volumes: model.report,
    };
    Ok(PrintSet {
        muscle_halves,
        fiber_halves,
        model,
        report,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::export::tubes::{tubes, FitMode, TubeGroups, TubeOptions};
    use crate::test_support::{
        assert_closed_outward, capped_cylinder, components, parallel_fascicles,
    };
    use crate::trace::Fascicles;
    use crate::Silent;

    #[test]
    fn every_phantom_prints_as_two_closed_halves() {
        use crate::surface::phantom::{phantom, PhantomKind, PhantomOptions};
        let opts = PhantomOptions {
            resolution: 8,
            ..PhantomOptions::default()
        };
        for kind in PhantomKind::ALL {
            let surface = phantom(kind, &opts).unwrap();
            let set = print_set(&surface, &TriMesh::default(), &[]).unwrap();
            for (k, h) in set.muscle_halves.iter().enumerate() {
                assert_closed_outward(h, &format!("{kind:?} half {k}"));
            }
            let v = surface.signed_volume();
            let sum = set.report.half_volumes[0] + set.report.half_volumes[1];
            assert!((sum - v).abs() < 1e-6 * v, "{kind:?}: {sum} vs {v}");
            assert!(set.report.muscle_cuts[0].loops >= 1, "{kind:?}");
        }
    }

    #[test]
    fn every_printing_half_is_closed_and_the_halves_fill_the_muscle() {
        let mut surface = capped_cylinder(5.0, 20.0, 48, 10);
        for v in &mut surface.vertices {
            v.y *= 0.8;
        }
        let f = Fascicles {
            lines: parallel_fascicles(4.0, 20.0, 1.5, 20),
        };
        let opts = TubeOptions {
            radius: 0.5,
            fit: Some(FitMode::PerFascicle),
            groups: TubeGroups::PerFascicle,
            ..TubeOptions::default()
        };
        let (t, rep) = tubes(&f, Some(&surface), &opts, &Silent).unwrap();
        let set = print_set(&surface, &t, &t.face_groups.clone()).unwrap();
        for (k, h) in set.muscle_halves.iter().enumerate() {
            assert_closed_outward(h, &format!("muscle half {k}"));
            assert!(h.group_index(DEFAULT_CAP_GROUP).is_some());
        }
        for (k, h) in set.fiber_halves.iter().enumerate() {
            assert_closed_outward(h, &format!("fiber half {k}"));
        }
        // The plane contains the long axis z; its normal is the short axis y.
        assert!(set.report.plane.normal[1].abs() > 0.999);
        // Lines at y = -1.5, 0 and 1.5: the ones at y = 0 are cut, the others stay whole.
        let cut_tubes = rep
            .fascicles
            .iter()
            .filter(|&&i| f.lines[i].points[0].y == 0.0)
            .count();
        assert!(cut_tubes > 0);
        assert_eq!(
            components(&set.fiber_halves[0]) + components(&set.fiber_halves[1]),
            rep.tubes + cut_tubes
        );
        // Muscle halves have a cap with holes where the cut tubes were.
        assert_eq!(set.report.muscle_cuts[0].holes, cut_tubes);
        let total: f64 = set.report.half_volumes.iter().sum();
        let v = surface.signed_volume();
        assert!((total - v).abs() < 1e-6 * v, "{total} vs {v}");
    }
}
