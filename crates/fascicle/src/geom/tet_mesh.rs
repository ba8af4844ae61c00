//! `TetMesh`: tetrahedra filling the muscle, with labelled boundary faces and Gmsh-style
//! physical groups.

use glam::DVec3;

use crate::geom::Label;

/// A Gmsh physical group: a dimension (2 for boundary faces, 3 for tets), a tag and a name.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PhysicalGroup {
    pub dim: u8,
    pub tag: i32,
    pub name: String,
}

/// Tetrahedra with labelled boundary triangles.
///
/// Invariants (checked by [`TetMesh::validate`]): every tet is positively oriented
/// (`(b-a)·((c-a)×(d-a)) > 0`); `faces` are triangles on the boundary, oriented outward;
/// `face_group`, `face_label` have one entry per face; `tet_group` one per tet; group indices
/// point into `groups`. `node_tags` and `tet_tags` are the numbers of the nodes and elements in
/// the mesh file (1-based and consecutive for meshes fascicle makes), kept so exported fiber
/// data joins the user's own model.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TetMesh {
    pub nodes: Vec<DVec3>,
    pub tets: Vec<[u32; 4]>,
    pub tet_group: Vec<u32>,
    pub faces: Vec<[u32; 3]>,
    pub face_group: Vec<u32>,
    pub face_label: Vec<Label>,
    pub groups: Vec<PhysicalGroup>,
    pub node_tags: Vec<u64>,
    pub tet_tags: Vec<u64>,
}

/// Physical tags fascicle writes: Body 1, Origin 2, Insertion 3, Surface 4; Muscle 5 and
/// Tendon 6 once the tets are classified ([`TetMesh::set_tendon`]).
pub const BODY_TAG: i32 = 1;
/// The 3D group of the belly's tets.
pub const MUSCLE_TAG: i32 = 5;
/// The 3D group of the tendon's tets.
pub const TENDON_TAG: i32 = 6;
/// The first tag of the 2D groups beyond the attachments' (internal sheets).
pub const FIRST_FACE_GROUP_TAG: i32 = 7;
/// The names of the two 3D groups of a classified mesh.
pub const MUSCLE_GROUP: &str = "Muscle";
pub const TENDON_GROUP: &str = "Tendon";

impl TetMesh {
    /// The boundary as a triangle surface over all the nodes (faces outward, in order) and
    /// its labels: what the field was solved on, attachments included.
    pub fn boundary_surface(&self) -> (crate::geom::tri_mesh::TriMesh, Vec<Label>) {
        (
            crate::geom::tri_mesh::TriMesh::new(self.nodes.clone(), self.faces.clone()),
            self.face_label.clone(),
        )
    }

    /// The long axis: the eigenvector of the largest eigenvalue of the covariance of the
    /// volume (its exact second moment, each tet integrated as `V/20 (sum v v^T + (sum v)
    /// (sum v)^T)`, so it does not depend on how the volume is cut into tets), with its
    /// largest component positive; +z for a mesh without volume.
    pub fn long_axis(&self) -> DVec3 {
        let mut volume = 0.0;
        let mut first = DVec3::ZERO;
        let mut second = [[0.0; 3]; 3];
        for t in 0..self.tets.len() {
            let c = self.corners(t);
            let v = self.tet_volume(t).abs();
            let sum: DVec3 = c.iter().sum();
            volume += v;
            first += v * sum / 4.0;
            for (i, row) in second.iter_mut().enumerate() {
                for (j, e) in row.iter_mut().enumerate() {
                    let corners: f64 = c.iter().map(|p| p[i] * p[j]).sum();
                    *e += v / 20.0 * (corners + sum[i] * sum[j]);
                }
            }
        }
        if volume <= 0.0 {
            return DVec3::Z;
        }
        let mean = first / volume;
        let covariance = std::array::from_fn(|i| {
            std::array::from_fn(|j| second[i][j] / volume - mean[i] * mean[j])
        });
        crate::geom::symmetric_eigen::symmetric_eigen(covariance).vectors[0]
    }

    /// Builds a mesh from nodes, positively oriented tets and labelled outward boundary faces,
    /// with fascicle's standard physical groups (Body; Origin, Insertion, Surface) and
    /// consecutive 1-based tags.
    pub fn with_labels(
        nodes: Vec<DVec3>,
        tets: Vec<[u32; 4]>,
        faces: Vec<[u32; 3]>,
        face_label: Vec<Label>,
    ) -> Self {
        let groups = vec![
            PhysicalGroup {
                dim: 3,
                tag: BODY_TAG,
                name: "Body".into(),
            },
            PhysicalGroup {
                dim: 2,
                tag: 2,
                name: Label::Origin.group_name().into(),
            },
            PhysicalGroup {
                dim: 2,
                tag: 3,
                name: Label::Insertion.group_name().into(),
            },
            PhysicalGroup {
                dim: 2,
                tag: 4,
                name: Label::Free.group_name().into(),
            },
        ];
        let face_group = face_label
            .iter()
            .map(|l| match l {
                Label::Origin => 1,
                Label::Insertion => 2,
                Label::Free => 3,
            })
            .collect();
        let node_tags = (1..=nodes.len() as u64).collect();
        let tet_tags = (1..=tets.len() as u64).collect();
        TetMesh {
            tet_group: vec![0; tets.len()],
            nodes,
            tets,
            faces,
            face_group,
            face_label,
            groups,
            node_tags,
            tet_tags,
        }
    }

    /// The four corner positions of tet `t`.
    #[inline]
    pub fn corners(&self, t: usize) -> [DVec3; 4] {
        let [a, b, c, d] = self.tets[t];
        [
            self.nodes[a as usize],
            self.nodes[b as usize],
            self.nodes[c as usize],
            self.nodes[d as usize],
        ]
    }

    /// Signed volume of tet `t`.
    #[inline]
    pub fn tet_volume(&self, t: usize) -> f64 {
        let [a, b, c, d] = self.corners(t);
        tet_signed_volume(a, b, c, d)
    }

    /// Total volume of the tets.
    pub fn volume(&self) -> f64 {
        (0..self.tets.len()).map(|t| self.tet_volume(t)).sum()
    }

    /// Number of boundary faces with label `l`.
    pub fn count_label(&self, l: Label) -> usize {
        self.face_label.iter().filter(|&&x| x == l).count()
    }

    /// Puts every tet into the 3D group Muscle or Tendon (`is_tendon`, one per tet), the
    /// groups added when missing; Body stays the group every tet belongs to in the files
    /// (mesh.msh gives each of the two volumes the physical groups Muscle or Tendon and
    /// Body). Nothing changes when no tet is tendon, nor when `is_tendon` has the wrong length.
    pub fn set_tendon(&mut self, is_tendon: &[bool]) {
        if is_tendon.len() != self.tets.len() || !is_tendon.iter().any(|&t| t) {
            return;
        }
        let muscle = self.group_index(3, MUSCLE_TAG, MUSCLE_GROUP);
        let tendon = self.group_index(3, TENDON_TAG, TENDON_GROUP);
        for (g, &t) in self.tet_group.iter_mut().zip(is_tendon) {
            *g = if t { tendon } else { muscle };
        }
    }

    /// Puts the boundary faces `faces` into the 2D group `name` (added with the first tag from
    /// [`FIRST_FACE_GROUP_TAG`] that is free): an internal sheet's faces, which keep their
    /// attachment label (mesh.msh writes the label's group as their first physical tag).
    pub fn set_face_group(&mut self, faces: &[usize], name: &str) {
        if faces.is_empty() {
            return;
        }
        let g = self.group_index(2, FIRST_FACE_GROUP_TAG, name);
        for &f in faces {
            self.face_group[f] = g;
        }
    }

    /// Per boundary face (in the order of `faces`), whether its tet is tendon; `None` when
    /// no tet is ([`TetMesh::tendon_tets`]). O(tets) with a hash of the faces.
    pub fn tendon_faces(&self) -> Option<Vec<bool>> {
        let tendon = self.tendon_tets()?;
        let key = |mut k: [u32; 3]| {
            k.sort_unstable();
            k
        };
        let of_face: std::collections::HashMap<[u32; 3], usize> = self
            .faces
            .iter()
            .enumerate()
            .map(|(f, &face)| (key(face), f))
            .collect();
        let mut out = vec![false; self.faces.len()];
        for (t, &[a, b, c, d]) in self.tets.iter().enumerate() {
            for face in [[a, b, c], [a, b, d], [a, c, d], [b, c, d]] {
                if let Some(&f) = of_face.get(&key(face)) {
                    out[f] = tendon[t];
                }
            }
        }
        Some(out)
    }

    /// Which tets are in the 3D group named Tendon (`None` when there is no such group).
    pub fn tendon_tets(&self) -> Option<Vec<bool>> {
        let tendon = self
            .groups
            .iter()
            .position(|g| g.dim == 3 && g.name.eq_ignore_ascii_case(TENDON_GROUP))?
            as u32;
        Some(self.tet_group.iter().map(|&g| g == tendon).collect())
    }

    /// The index of the group of dimension `dim` named `name`, added with `tag` (or, when
    /// that tag is taken in the dimension, the next free one) when missing.
    fn group_index(&mut self, dim: u8, tag: i32, name: &str) -> u32 {
        if let Some(i) = self
            .groups
            .iter()
            .position(|g| g.dim == dim && g.name == name)
        {
            return i as u32;
        }
        let taken = |t: i32| self.groups.iter().any(|g| g.dim == dim && g.tag == t);
        let mut tag = tag;
        while taken(tag) {
            tag += 1;
        }
        self.groups.push(PhysicalGroup {
            dim,
            tag,
            name: name.into(),
        });
        (self.groups.len() - 1) as u32
    }

    /// Checks the invariants of the type; returns the first violation.
    pub fn validate(&self) -> Result<(), String> {
        let n = self.nodes.len() as u32;
        if self.tet_group.len() != self.tets.len() || self.tet_tags.len() != self.tets.len() {
            return Err("tet groups or tags do not match the tet count".into());
        }
        if self.face_group.len() != self.faces.len() || self.face_label.len() != self.faces.len() {
            return Err("face groups or labels do not match the face count".into());
        }
        if self.node_tags.len() != self.nodes.len() {
            return Err("node tags do not match the node count".into());
        }
        for (i, t) in self.tets.iter().enumerate() {
            if t.iter().any(|&v| v >= n) {
                return Err(format!("tet {i} refers to a missing node"));
            }
            let v = self.tet_volume(i);
            if v.is_nan() || v <= 0.0 {
                return Err(format!("tet {i} has non-positive volume"));
            }
        }
        if self.faces.iter().any(|f| f.iter().any(|&v| v >= n)) {
            return Err("a boundary face refers to a missing node".into());
        }
        let ng = self.groups.len() as u32;
        if self
            .tet_group
            .iter()
            .chain(&self.face_group)
            .any(|&g| g >= ng)
        {
            return Err("a group index points past the group list".into());
        }
        Ok(())
    }
}

/// Signed volume of the tetrahedron `abcd` (the ground layer's
/// [`crate::geom::tetrahedron::signed_volume`], under the name the volume stage uses).
pub use crate::geom::tetrahedron::signed_volume as tet_signed_volume;
