//! Principal axes of a surface taken as a uniform sheet: the area centroid and the
//! eigenvectors of the area-weighted covariance. `inspect` reports them, the automatic
//! attachments split caps along them, and the printing set cuts along their plane.
//!
//! The second moment of a triangle is exact, `∫ x xᵀ dA = A/12 (Σ vᵢvᵢᵀ + s sᵀ)` with
//! `s = Σ vᵢ`, taken about an origin near the surface to limit cancellation; the eigenvectors
//! come from [`crate::geom::symmetric_eigen`]. O(n), in parallel over fixed chunks summed in
//! order, so the result is the same for any thread count.

use glam::DVec3;
use rayon::prelude::*;
use serde::Serialize;

use super::TriMesh;
use crate::geom::symmetric_eigen::symmetric_eigen;
use crate::geom::triangle;

/// Triangles per chunk of the deterministic parallel sums.
const CHUNK: usize = 1 << 14;

/// Area centroid and principal axes of a surface.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PrincipalAxes {
    pub centroid: [f64; 3],
    /// Unit axes by decreasing spread (a right-handed basis): `axes[0]` is the long axis.
    pub axes: [[f64; 3]; 3],
    /// Variances along the axes (units²), decreasing.
    pub variances: [f64; 3],
}

impl PrincipalAxes {
    /// The axes as vectors.
    pub fn directions(&self) -> [DVec3; 3] {
        self.axes.map(DVec3::from_array)
    }

    /// Standard deviation of the surface along each axis.
    pub fn spread(&self) -> [f64; 3] {
        self.variances.map(|v| v.max(0.0).sqrt())
    }
}

/// The principal axes of the whole surface, about its bounding-box centre; `None` for a
/// surface without area.
pub fn principal_axes(mesh: &TriMesh) -> Option<PrincipalAxes> {
    principal_axes_of(mesh, mesh.bounding_box().center(), mesh.len(), |i| i)
}

/// The principal axes of the `count` triangles `face(0..count)` only (one component, a
/// selection), about `origin`; `None` when they have no area. Triangles whose area is not
/// finite are left out.
pub fn principal_axes_of(
    mesh: &TriMesh,
    origin: DVec3,
    count: usize,
    face: impl Fn(usize) -> usize + Sync,
) -> Option<PrincipalAxes> {
    // [area, first moment (3), second moment (6: xx yy zz xy xz yz)]
    let chunks: Vec<[f64; 10]> = (0..count.div_ceil(CHUNK))
        .into_par_iter()
        .map(|c| {
            let mut m = [0.0; 10];
            for i in c * CHUNK..((c + 1) * CHUNK).min(count) {
                let [a, b, d] = mesh.corners(face(i)).map(|p| p - origin);
                let area = triangle::area(a, b, d);
                if !area.is_finite() {
                    continue;
                }
                let s = a + b + d;
                m[0] += area;
                for k in 0..3 {
                    m[1 + k] += area * s[k] / 3.0;
                }
                let w = area / 12.0;
                let outer =
                    |i: usize, j: usize| a[i] * a[j] + b[i] * b[j] + d[i] * d[j] + s[i] * s[j];
                for (slot, (i, j)) in [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)]
                    .into_iter()
                    .enumerate()
                {
                    m[4 + slot] += w * outer(i, j);
                }
            }
            m
        })
        .collect();
    let mut m = [0.0; 10];
    for c in &chunks {
        for k in 0..10 {
            m[k] += c[k];
        }
    }
    let total = m[0];
    if total <= 0.0 || !total.is_finite() {
        return None;
    }
    let mean = DVec3::new(m[1], m[2], m[3]) / total;
    let cov = |slot: usize, i: usize, j: usize| m[4 + slot] / total - mean[i] * mean[j];
    let (xy, xz, yz) = (cov(3, 0, 1), cov(4, 0, 2), cov(5, 1, 2));
    let e = symmetric_eigen([
        [cov(0, 0, 0), xy, xz],
        [xy, cov(1, 1, 1), yz],
        [xz, yz, cov(2, 2, 2)],
    ]);
    Some(PrincipalAxes {
        centroid: (mean + origin).to_array(),
        axes: e.vectors.map(|v| v.to_array()),
        variances: e.values,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::capped_cylinder;

    #[test]
    fn principal_axes_of_a_box_like_cylinder() {
        // A cylinder squashed in y: long axis z, middle x, short y.
        let mut c = capped_cylinder(3.0, 20.0, 40, 8);
        for v in &mut c.vertices {
            v.y *= 0.5;
            *v += DVec3::new(1.0, 2.0, 3.0);
        }
        let a = principal_axes(&c).unwrap();
        assert!(
            (DVec3::from_array(a.axes[0]) - DVec3::Z).length() < 1e-9,
            "{:?}",
            a.axes
        );
        assert!((DVec3::from_array(a.axes[1]) - DVec3::X).length() < 1e-9);
        assert!((DVec3::from_array(a.axes[2]) - DVec3::Y).length() < 1e-9);
        assert!((DVec3::from_array(a.centroid) - DVec3::new(1.0, 2.0, 13.0)).length() < 1e-9);
        assert!(a.variances[0] > a.variances[1] && a.variances[1] > a.variances[2]);
        assert!(principal_axes(&TriMesh::default()).is_none());
    }
}
