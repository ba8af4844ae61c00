//! Keeping the attachments `auto` chooses apart: where its origin and insertion touch (a box,
//! a flat part, two bodies side by side), the faces of the auto sides near the contact are set
//! free, so that a band of free faces separates them and the solve never meets a node fixed to
//! two potentials; when that would take too much of a side, an error says that no two separate
//! ends were found and which specs would work.

use glam::DVec3;
use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::geom::{Aabb, Bvh, TriMesh};
use crate::options::OptionName;

/// The width of the band, as a share of the surface's bounding-box diagonal: about two cells
/// of the default mesh, so that the band survives meshing.
pub const BAND_SHARE: f64 = 0.03;

/// The smallest share of an auto side's area the band may leave it.
pub const MIN_KEPT_AREA: f64 = 0.5;

/// What separating the sides did.
#[derive(Debug, Clone, PartialEq)]
pub struct Separation {
    /// Vertices the two sides shared.
    pub shared: usize,
    /// The shared vertex nearest their centroid.
    pub at: DVec3,
    /// Faces set free, origin's and insertion's.
    pub freed: [usize; 2],
    /// The band's width (mm).
    pub width: f64,
}

impl Separation {
    /// The warning a run reports.
    pub fn warning(&self) -> String {
        format!(
            "auto's origin and insertion touched at {} vertices (near ({:.1}, {:.1}, {:.1})): \
             a band {:.1} wide between them was set free ({} origin and {} insertion faces)",
            self.shared, self.at.x, self.at.y, self.at.z, self.width, self.freed[0], self.freed[1]
        )
    }
}

/// The vertices of the faces `selected` picks, as flags.
fn vertices_of(mesh: &TriMesh, selected: &[bool]) -> Vec<bool> {
    let mut on = vec![false; mesh.vertices.len()];
    for (t, tri) in mesh.triangles.iter().enumerate() {
        if selected[t] {
            for &v in tri {
                on[v as usize] = true;
            }
        }
    }
    on
}

/// Separates `origin` and `insertion` (face flags) where they share vertices, shrinking the
/// sides `shrink` marks (the auto ones): their faces with a vertex within [`BAND_SHARE`] of the
/// diagonal of a shared vertex are set free. `Ok(None)` when they do not touch. Errors when no
/// side may shrink, or a side would keep less than [`MIN_KEPT_AREA`] of its area. O(n log n).
pub fn separate(
    mesh: &TriMesh,
    origin: &mut [bool],
    insertion: &mut [bool],
    shrink: [bool; 2],
) -> Result<Option<Separation>> {
    let (in_o, in_i) = (vertices_of(mesh, origin), vertices_of(mesh, insertion));
    let shared: Vec<u32> = (0..mesh.vertices.len() as u32)
        .filter(|&v| in_o[v as usize] && in_i[v as usize])
        .collect();
    if shared.is_empty() {
        return Ok(None);
    }
    let points: Vec<DVec3> = shared.iter().map(|&v| mesh.vertices[v as usize]).collect();
    let centroid = points.iter().sum::<DVec3>() / points.len() as f64;
    let at = points
        .iter()
        .copied()
        .min_by(|a, b| {
            a.distance_squared(centroid)
                .total_cmp(&b.distance_squared(centroid))
        })
        .unwrap_or(centroid);
    let width = BAND_SHARE * mesh.bounding_box().diagonal();
    if !shrink.iter().any(|&s| s) {
        return Err(touching_error(mesh, shared.len(), at));
    }
    let boxes: Vec<Aabb> = points.iter().map(|p| Aabb::from_points([p])).collect();
    let bvh = Bvh::build(&boxes);
    let near = |p: DVec3| {
        bvh.nearest(p, width * width, |k| points[k as usize].distance_squared(p))
            .is_some()
    };
    let mut freed = [0, 0];
    for (side, faces) in [&mut *origin, &mut *insertion].into_iter().enumerate() {
        if !shrink[side] {
            continue;
        }
        let area = |keep: &dyn Fn(usize) -> bool| -> f64 {
            (0..mesh.len())
                .filter(|&t| keep(t))
                .map(|t| {
                    let [a, b, c] = mesh.corners(t);
                    crate::geom::triangle::area(a, b, c)
                })
                .sum()
        };
        let before = area(&|t| faces[t]);
        let drop: Vec<bool> = (0..mesh.len())
            .into_par_iter()
            .map(|t| faces[t] && mesh.corners(t).iter().any(|&p| near(p)))
            .collect();
        let kept = area(&|t| faces[t] && !drop[t]);
        if kept < MIN_KEPT_AREA * before {
            return Err(touching_error(mesh, shared.len(), at));
        }
        for (f, d) in faces.iter_mut().zip(&drop) {
            if *d {
                *f = false;
                freed[side] += 1;
            }
        }
    }
    Ok(Some(Separation {
        shared: shared.len(),
        at,
        freed,
        width,
    }))
}

/// No two separate ends: the message names the contact and gives specs that work, the two
/// ends of the longest extent.
fn touching_error(mesh: &TriMesh, shared: usize, at: DVec3) -> Error {
    let b = mesh.bounding_box();
    let size = b.extent();
    let axis = if size.x >= size.y && size.x >= size.z {
        0
    } else if size.y >= size.z {
        1
    } else {
        2
    };
    let name = ["x", "y", "z"][axis];
    let (lo, hi) = (b.min[axis], b.max[axis]);
    let reach = 0.1 * (hi - lo);
    Error::input(format!(
        "auto found no two separate ends: the origin and insertion it chose touch at {shared} \
         vertices (near ({:.1}, {:.1}, {:.1})) and a band between them would leave too little \
         of either; give both ends, for instance {} plane:{name}>={:.2} and {} \
         plane:{name}<={:.2} (the two ends of the longest extent)",
        at.x,
        at.y,
        at.z,
        OptionName::Origin,
        hi - reach,
        OptionName::Insertion,
        lo + reach
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::unit_cube;

    /// The unit cube scaled to 40 mm with two adjacent faces (+x, +y) as the two sides.
    fn adjacent_faces() -> (TriMesh, Vec<bool>, Vec<bool>) {
        let mut m = unit_cube();
        m.scale(40.0);
        let facing = |t: usize, axis: usize| {
            let c = m.corners(t);
            c.iter().all(|p| (p[axis] - 40.0).abs() < 1e-9)
        };
        let o = (0..m.len()).map(|t| facing(t, 0)).collect();
        let i = (0..m.len()).map(|t| facing(t, 1)).collect();
        (m, o, i)
    }

    #[test]
    fn touching_sides_get_a_free_band_or_a_clear_error() {
        let (m, mut o, mut i) = adjacent_faces();
        assert!(o.iter().any(|&x| x) && i.iter().any(|&x| x));
        // Two triangles per cube face: a band would take all of both: an error with specs.
        let e = separate(&m, &mut o.clone(), &mut i.clone(), [true, true])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("no two separate ends") && e.contains("plane:"),
            "{e}"
        );
        let e = separate(&m, &mut o, &mut i, [false, false]).unwrap_err();
        assert!(e.to_string().contains("`origin`"), "{e}");
    }

    #[test]
    fn a_fine_surface_keeps_most_of_each_side_and_no_shared_vertex() {
        // A cylinder 100 long, its side's upper half the origin and its lower half the
        // insertion: they share the middle ring.
        let m = crate::test_support::capped_cylinder(20.0, 100.0, 48, 40);
        let side = |t: usize, upper: bool| {
            let c = m.corners(t);
            let on_side = c.iter().all(|p| (p.x.hypot(p.y) - 20.0).abs() < 1e-6);
            on_side
                && c.iter().all(|p| {
                    if upper {
                        p.z >= 50.0 - 1e-9
                    } else {
                        p.z <= 50.0 + 1e-9
                    }
                })
        };
        let pick = |upper: bool| -> Vec<bool> { (0..m.len()).map(|t| side(t, upper)).collect() };
        let (mut o, mut i) = (pick(true), pick(false));
        let count = |f: &[bool]| f.iter().filter(|&&x| x).count();
        let before = [count(&o), count(&i)];
        assert!(before[0] > 100 && before[1] > 100);
        let s = separate(&m, &mut o, &mut i, [true, true]).unwrap().unwrap();
        assert_eq!(s.shared, 48, "the middle ring");
        assert!(s.freed[0] > 0 && s.freed[1] > 0, "{s:?}");
        let (vo, vi) = (vertices_of(&m, &o), vertices_of(&m, &i));
        assert!(!vo.iter().zip(&vi).any(|(a, b)| *a && *b));
        assert_eq!(
            [count(&o), count(&i)],
            [before[0] - s.freed[0], before[1] - s.freed[1]]
        );
        // The band: no kept face within the width of the middle ring.
        for (t, _) in o
            .iter()
            .zip(&i)
            .enumerate()
            .filter(|(_, (a, b))| **a || **b)
        {
            assert!(m
                .corners(t)
                .iter()
                .all(|p| (p.z - 50.0).abs() > s.width * 0.999));
        }
        // Only one side may shrink: the other keeps every face.
        let (mut o2, mut i2) = (pick(true), pick(false));
        let s = separate(&m, &mut o2, &mut i2, [true, false])
            .unwrap()
            .unwrap();
        assert_eq!(s.freed[1], 0);
        assert_eq!(count(&i2), before[1]);
        // Apart already: nothing to do.
        assert_eq!(separate(&m, &mut o2, &mut i2, [true, true]).unwrap(), None);
    }

    /// The boundary of a structured box mesh, `cells` per side.
    fn box_surface(size: DVec3, cells: [usize; 3]) -> TriMesh {
        let m = crate::volume::structured::box_mesh(DVec3::ZERO, size, cells, |_| {
            crate::geom::Label::Free
        });
        m.boundary_surface().0
    }

    #[test]
    fn auto_on_a_cube_leaves_a_band_and_on_a_flat_box_says_which_specs_work() {
        use crate::surface::attach::{label_surface, AttachmentSpec};
        let cube = box_surface(DVec3::splat(40.0), [10, 10, 10]);
        let (labelled, report) =
            label_surface(&cube, &[AttachmentSpec::Auto], &[AttachmentSpec::Auto]).unwrap();
        let side = |l| -> Vec<bool> { labelled.labels.iter().map(|&x| x == l).collect() };
        let (o, i) = (
            side(crate::geom::Label::Origin),
            side(crate::geom::Label::Insertion),
        );
        assert!(o.iter().any(|&x| x) && i.iter().any(|&x| x));
        let (vo, vi) = (vertices_of(&cube, &o), vertices_of(&cube, &i));
        assert!(
            !vo.iter().zip(&vi).any(|(a, b)| *a && *b),
            "the sides share a vertex"
        );
        assert_eq!(report.warnings.len(), 1);
        assert!(
            report.warnings[0].contains("touched at 40 vertices"),
            "{:?}",
            report.warnings
        );
        let flat = box_surface(DVec3::new(60.0, 60.0, 20.0), [12, 12, 4]);
        // On the flat box auto's two ends meet along an edge, and a band would take more than
        // half of one of them: the error gives the ends of the longest extent.
        let e = label_surface(&flat, &[AttachmentSpec::Auto], &[AttachmentSpec::Auto])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("no two separate ends") && e.contains("plane:x>=54.00"),
            "{e}"
        );
        // The specs it gives work.
        let spec = |s: &str| -> AttachmentSpec { s.parse().unwrap() };
        let (l, r) = label_surface(&flat, &[spec("plane:x>=54")], &[spec("plane:x<=6")]).unwrap();
        assert!(r.warnings.is_empty() && l.labels.contains(&crate::geom::Label::Origin));
    }
}
