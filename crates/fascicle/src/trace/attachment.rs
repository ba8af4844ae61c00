//! The boundary faces of one attachment of a tet mesh with a BVH over them: the closest point
//! to a line that stops next to its target ([`super::integrate`]), the mean normal near a
//! fascicle's end and the area centroid that fixes the line of action ([`super::metrics`]).
//! Building is O(f log f) for f faces; a query is O(log f) typical.

use glam::DVec3;

use crate::geom::Label;
use crate::geom::{triangle, Aabb, Bvh};
use crate::volume::TetMesh;

/// The faces of one attachment, with their area vectors and a BVH.
#[derive(Debug, Clone, Default)]
pub struct AttachmentFaces {
    corners: Vec<[DVec3; 3]>,
    /// Area vectors (outward normal times area).
    area_vectors: Vec<DVec3>,
    bvh: Bvh,
    /// The area centroid; `None` without faces or area.
    centroid: Option<DVec3>,
}

impl AttachmentFaces {
    /// The boundary faces of `mesh` labelled `label` (faces naming a node that does not exist
    /// are left out).
    pub fn new(mesh: &TetMesh, label: Label) -> Self {
        let n = mesh.nodes.len();
        let corners: Vec<[DVec3; 3]> = mesh
            .faces
            .iter()
            .zip(&mesh.face_label)
            .filter(|(f, &l)| l == label && f.iter().all(|&v| (v as usize) < n))
            .map(|(f, _)| f.map(|v| mesh.nodes[v as usize]))
            .collect();
        let area_vectors: Vec<DVec3> = corners
            .iter()
            .map(|&[a, b, c]| 0.5 * triangle::area_vector(a, b, c))
            .collect();
        let area: f64 = area_vectors.iter().map(|v| v.length()).sum();
        let centroid = (!corners.is_empty() && area > 0.0).then(|| {
            corners
                .iter()
                .zip(&area_vectors)
                .map(|(c, v)| (c[0] + c[1] + c[2]) / 3.0 * v.length())
                .sum::<DVec3>()
                / area
        });
        let boxes: Vec<Aabb> = corners.iter().map(Aabb::from_points).collect();
        AttachmentFaces {
            bvh: Bvh::build(&boxes),
            corners,
            area_vectors,
            centroid,
        }
    }

    /// The area centroid of the faces; `None` when there are none or they have no area.
    pub fn centroid(&self) -> Option<DVec3> {
        self.centroid
    }

    fn closest(&self, f: u32, p: DVec3) -> DVec3 {
        let [a, b, c] = self.corners[f as usize];
        triangle::closest_point(p, a, b, c).0
    }

    /// The closest point of the faces to `p` within `reach`.
    pub fn closest_within(&self, p: DVec3, reach: f64) -> Option<DVec3> {
        let (f, _) = self
            .bvh
            .nearest(p, reach * reach, |f| self.closest(f, p).distance_squared(p))?;
        Some(self.closest(f, p))
    }

    /// The mean outward unit normal of the faces within `radius` of `p`, or of the nearest
    /// face when none is that close (zero without faces).
    pub fn normal_near(&self, p: DVec3, radius: f64) -> DVec3 {
        let mut faces = Vec::new();
        let query = Aabb { min: p, max: p }.expanded(radius);
        self.bvh.for_each_overlapping(&query, |f| {
            if self.closest(f, p).distance_squared(p) <= radius * radius {
                faces.push(f);
            }
        });
        faces.sort_unstable();
        let sum: DVec3 = faces.iter().map(|&f| self.area_vectors[f as usize]).sum();
        if sum.length() > 0.0 {
            return sum.normalize();
        }
        self.bvh
            .nearest(p, f64::INFINITY, |f| self.closest(f, p).distance_squared(p))
            .map(|(f, _)| self.area_vectors[f as usize].normalize_or_zero())
            .unwrap_or(DVec3::ZERO)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::volume::structured::box_mesh;

    #[test]
    fn the_top_of_a_box_lands_points_and_faces_up() {
        let mesh = box_mesh(DVec3::ZERO, DVec3::new(2.0, 1.0, 4.0), [2, 1, 4], |c| {
            if c.z > 4.0 - 1e-9 {
                Label::Origin
            } else {
                Label::Free
            }
        });
        let top = AttachmentFaces::new(&mesh, Label::Origin);
        let c = top.centroid().unwrap();
        assert!((c - DVec3::new(1.0, 0.5, 4.0)).length() < 1e-12);
        assert_eq!(
            top.closest_within(DVec3::new(0.3, 0.2, 4.4), 0.5),
            Some(DVec3::new(0.3, 0.2, 4.0))
        );
        assert_eq!(top.closest_within(DVec3::new(0.3, 0.2, 5.0), 0.5), None);
        assert!((top.normal_near(DVec3::new(1.0, 0.5, 4.0), 0.1) - DVec3::Z).length() < 1e-12);
        let none = AttachmentFaces::new(&mesh, Label::Insertion);
        assert_eq!(none.centroid(), None);
        assert_eq!(none.normal_near(DVec3::ZERO, 1.0), DVec3::ZERO);
    }
}
