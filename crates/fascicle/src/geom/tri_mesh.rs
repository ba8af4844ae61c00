//! `TriMesh`: an indexed triangle surface with named face groups, the surface type every stage
//! shares. It lives in the ground layer, with the geometry it is built on, so the queries of
//! `geom` need no stage; the surface stage re-exports it.

use glam::DVec3;

use super::{triangle, Aabb};

/// An indexed triangle surface, in the units of the file it came from.
///
/// It may be a soup (unwelded), open, non-manifold or inconsistently oriented: readers keep
/// what the file says, and the `prepare` stage makes it a closed, outward surface.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TriMesh {
    /// Vertex positions.
    pub vertices: Vec<DVec3>,
    /// Triangles as vertex indices, counter-clockwise seen from outside when oriented.
    pub triangles: Vec<[u32; 3]>,
    /// Per triangle, an index into `groups`; always as long as `triangles`.
    pub face_groups: Vec<u32>,
    /// Face group names (OBJ `o`/`g`, a PLY label property, phantom caps). A file without groups
    /// has the single unnamed group `""`.
    pub groups: Vec<String>,
}

/// The name that [`TriMesh`] gives the faces of files without groups.
pub const UNNAMED_GROUP: &str = "";

impl TriMesh {
    /// A mesh whose faces all belong to the unnamed group.
    pub fn new(vertices: Vec<DVec3>, triangles: Vec<[u32; 3]>) -> Self {
        let face_groups = vec![0; triangles.len()];
        TriMesh {
            vertices,
            triangles,
            face_groups,
            groups: vec![UNNAMED_GROUP.to_string()],
        }
    }

    /// Number of triangles.
    pub fn len(&self) -> usize {
        self.triangles.len()
    }

    /// True when there are no triangles.
    pub fn is_empty(&self) -> bool {
        self.triangles.is_empty()
    }

    /// The three corner positions of triangle `t`.
    #[inline]
    pub fn corners(&self, t: usize) -> [DVec3; 3] {
        let [a, b, c] = self.triangles[t];
        [
            self.vertices[a as usize],
            self.vertices[b as usize],
            self.vertices[c as usize],
        ]
    }

    /// Bounding box of the vertices.
    pub fn bounding_box(&self) -> Aabb {
        Aabb::from_points(&self.vertices)
    }

    /// Total area of the triangles.
    pub fn area(&self) -> f64 {
        (0..self.len())
            .map(|t| {
                let [a, b, c] = self.corners(t);
                triangle::area(a, b, c)
            })
            .sum()
    }

    /// Signed enclosed volume (positive for a closed, outward-oriented surface). Computed about
    /// the bounding-box centre to limit cancellation far from the origin.
    pub fn signed_volume(&self) -> f64 {
        let o = self.bounding_box().center();
        (0..self.len())
            .map(|t| {
                let [a, b, c] = self.corners(t);
                triangle::signed_volume_from_origin(a - o, b - o, c - o)
            })
            .sum()
    }

    /// Index of the group named `name`, if any.
    pub fn group_index(&self, name: &str) -> Option<u32> {
        self.groups.iter().position(|g| g == name).map(|i| i as u32)
    }

    /// Index of the group `name`, appending it when missing.
    pub fn group_index_or_insert(&mut self, name: &str) -> u32 {
        match self.group_index(name) {
            Some(i) => i,
            None => {
                self.groups.push(name.to_string());
                (self.groups.len() - 1) as u32
            }
        }
    }

    /// True when the file had named groups (anything beyond the unnamed one).
    pub fn has_named_groups(&self) -> bool {
        self.groups.iter().any(|g| g != UNNAMED_GROUP)
    }

    /// Appends another mesh (its groups merged by name).
    pub fn append(&mut self, other: &TriMesh) {
        let offset = self.vertices.len() as u32;
        self.vertices.extend_from_slice(&other.vertices);
        let remap: Vec<u32> = other
            .groups
            .iter()
            .map(|g| self.group_index_or_insert(g))
            .collect();
        for (t, g) in other.triangles.iter().zip(&other.face_groups) {
            self.triangles
                .push([t[0] + offset, t[1] + offset, t[2] + offset]);
            self.face_groups.push(remap[*g as usize]);
        }
    }

    /// Multiplies every coordinate by `factor` (unit change, e.g. 1000 for metres to mm).
    pub fn scale(&mut self, factor: f64) {
        for v in &mut self.vertices {
            *v *= factor;
        }
    }

    /// Reverses the orientation of every triangle.
    pub fn flip(&mut self) {
        for t in &mut self.triangles {
            t.swap(1, 2);
        }
    }

    /// Checks the index invariants; readers call it before returning. Returns a description of
    /// the first violation.
    pub fn validate(&self) -> Result<(), String> {
        if self.face_groups.len() != self.triangles.len() {
            return Err(format!(
                "{} face groups for {} triangles",
                self.face_groups.len(),
                self.triangles.len()
            ));
        }
        let n = self.vertices.len() as u32;
        for (i, t) in self.triangles.iter().enumerate() {
            if let Some(v) = t.iter().find(|&&v| v >= n) {
                return Err(format!(
                    "triangle {i} refers to vertex {v} but there are {n} vertices"
                ));
            }
        }
        if let Some(g) = self
            .face_groups
            .iter()
            .find(|&&g| g as usize >= self.groups.len())
        {
            return Err(format!("face group {g} does not exist"));
        }
        if let Some(i) = self.vertices.iter().position(|v| !v.is_finite()) {
            return Err(format!("vertex {i} has a non-finite coordinate"));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::unit_cube;

    #[test]
    fn cube_volume_and_area() {
        let m = unit_cube();
        assert!((m.signed_volume() - 1.0).abs() < 1e-12);
        assert!((m.area() - 6.0).abs() < 1e-12);
        assert!(m.validate().is_ok());
    }

    #[test]
    fn flip_negates_volume_and_append_merges_groups() {
        let mut m = unit_cube();
        m.flip();
        assert!((m.signed_volume() + 1.0).abs() < 1e-12);
        let mut a = unit_cube();
        a.append(&unit_cube());
        assert_eq!(a.len(), 24);
        assert_eq!(a.groups.len(), 1);
        assert!(a.validate().is_ok());
    }

    #[test]
    fn validate_reports_bad_index() {
        let m = TriMesh::new(vec![DVec3::ZERO], vec![[0, 0, 3]]);
        assert!(m.validate().unwrap_err().contains("vertex 3"));
    }
}
