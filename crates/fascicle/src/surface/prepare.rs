//! The prepare stage: the surface as read to the closed, outward surface the mesher fills.
//! First [`repair`] (weld, clean, orient, keep components, fill holes, smooth), then the cuts
//! in the order given, the cap of cut `k` going into the face group [`cut_group`]`(k)`:
//! weld, orient, fill holes, then cut. `fascicle repair` and `fascicle run`
//! both prepare through [`prepare_surface`], so `fascicle repair X --cut P -o a.stl` writes
//! the surface.stl of `fascicle run X --cut P`.

use serde::Serialize;

use super::cut::{cut_and_cap, cut_group, CutReport, HalfSpace};
use super::repair::{repair, RepairOptions, RepairReport};
use super::TriMesh;
use crate::error::{Error, Result};
use crate::progress::{check_cancelled, Progress};

/// What [`prepare_surface`] did.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct PrepareReport {
    /// The repair, unless the surface was taken as it is.
    pub repair: Option<RepairReport>,
    /// One report per cut, in order; the cap of cut `k` (1-based) is the face group `cut:k`.
    pub cuts: Vec<CutReport>,
}

/// Repairs `mesh` with `repair_options` (`None` takes it as it is) and then applies `cuts` in
/// order. Returns the prepared surface and what was done.
///
/// Errors: what repair cannot fix (a surface it cannot close), a cut of a surface that is not
/// closed, a cut that leaves nothing, or cancellation.
pub fn prepare_surface(
    mesh: &TriMesh,
    repair_options: Option<&RepairOptions>,
    cuts: &[HalfSpace],
    progress: &dyn Progress,
) -> Result<(TriMesh, PrepareReport)> {
    let (mut surface, repair_report) = match repair_options {
        Some(options) => {
            let (s, r) = repair(mesh, options, progress)?;
            (s, Some(r))
        }
        None => (mesh.clone(), None),
    };
    let mut cut_reports = Vec::with_capacity(cuts.len());
    for (k, cut) in cuts.iter().enumerate() {
        check_cancelled(progress)?;
        let (s, r) = cut_and_cap(&surface, cut, &cut_group(k + 1))
            .map_err(|e| Error::input(format!("cut {} ({cut}): {e}", k + 1)))?;
        if s.is_empty() {
            return Err(Error::input(format!(
                "cut {} ({cut}) removes the whole surface: nothing lies on the kept side; keep \
                 the other side ({})",
                k + 1,
                cut.flipped()
            )));
        }
        surface = s;
        cut_reports.push(r);
    }
    Ok((
        surface,
        PrepareReport {
            repair: repair_report,
            cuts: cut_reports,
        },
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::progress::Silent;
    use crate::surface::phantom::{phantom, PhantomKind, PhantomOptions};
    use crate::test_support::{assert_closed_outward, capped_cylinder, soup};

    #[test]
    fn repair_comes_first_then_the_cuts_in_order() {
        // A soup with a hole: only a repaired surface can be cut.
        let c = capped_cylinder(5.0, 20.0, 24, 8);
        let holed = soup(&c, |t| t == 30);
        let cuts = [
            HalfSpace::parse("z<=15").unwrap(),
            HalfSpace::parse("z>=5").unwrap(),
        ];
        let options = RepairOptions::default();
        let (s, r) = prepare_surface(&holed, Some(&options), &cuts, &Silent).unwrap();
        assert_closed_outward(&s, "prepared");
        assert_eq!(r.repair.as_ref().map(|r| r.holes_filled), Some(1));
        assert_eq!(r.cuts.len(), 2);
        for k in 1..=2 {
            assert!(s.group_index(&cut_group(k)).is_some(), "cut:{k}");
        }
        let b = s.bounding_box();
        assert!((b.min.z - 5.0).abs() < 1e-9 && (b.max.z - 15.0).abs() < 1e-9);
        // Without repair the holed soup cannot be cut, and the message names the cut.
        let e = prepare_surface(&holed, None, &cuts, &Silent).unwrap_err();
        assert!(e.to_string().starts_with("cut 1 (z<=15)"), "{e}");
    }

    #[test]
    fn a_cut_that_keeps_nothing_names_the_other_side() {
        let m = phantom(PhantomKind::Cylinder, &PhantomOptions::default()).unwrap();
        let cut = HalfSpace::parse("z>=500").unwrap();
        let e = prepare_surface(&m, None, &[cut], &Silent)
            .unwrap_err()
            .to_string();
        assert!(e.contains("whole surface") && e.contains("(z<=500)"), "{e}");
    }
}
