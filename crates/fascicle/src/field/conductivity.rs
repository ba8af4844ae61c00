//! Per-region conductivity: a map from a 3D physical group (by name or tag) to the
//! conductivity of its tets. Tets of groups not in the map get 1.
//!
//! The Laplace field of a homogeneous body does not depend on the conductivity; different
//! values per region bend the field lines at region interfaces (`--conductivity` in the CLI).

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::volume::TetMesh;

/// A 3D physical group named by its name or its tag.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum RegionKey {
    Tag(i32),
    Name(String),
}

impl std::fmt::Display for RegionKey {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RegionKey::Tag(t) => write!(f, "tag {t}"),
            RegionKey::Name(n) => write!(f, "{n:?}"),
        }
    }
}

/// The conductivity of every tet of `mesh` from `map` (later entries win), 1 by default; the
/// values are those [`super::SolveOptions::validate`] accepts (positive and finite). Errors
/// when a key names no 3D group of the mesh. O(tets + groups · map).
pub fn tet_conductivity(mesh: &TetMesh, map: &[(RegionKey, f64)]) -> Result<Vec<f64>> {
    let mut per_group = vec![1.0; mesh.groups.len()];
    for (key, value) in map {
        let hits: Vec<usize> = mesh
            .groups
            .iter()
            .enumerate()
            .filter(|(_, g)| {
                g.dim == 3
                    && match key {
                        RegionKey::Tag(t) => g.tag == *t,
                        RegionKey::Name(n) => g.name == *n,
                    }
            })
            .map(|(i, _)| i)
            .collect();
        if hits.is_empty() {
            let known: Vec<String> = mesh
                .groups
                .iter()
                .filter(|g| g.dim == 3)
                .map(|g| format!("{:?} (tag {})", g.name, g.tag))
                .collect();
            return Err(Error::input(format!(
                "conductivity given for region {key}, but the mesh has no such volume group; \
                 its volume groups are: {}",
                if known.is_empty() {
                    "none".to_string()
                } else {
                    known.join(", ")
                }
            )));
        }
        for i in hits {
            per_group[i] = *value;
        }
    }
    Ok(mesh
        .tet_group
        .iter()
        .map(|&g| per_group.get(g as usize).copied().unwrap_or(1.0))
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::Label;
    use crate::volume::structured::box_mesh;
    use crate::volume::PhysicalGroup;
    use glam::DVec3;

    fn two_region_box() -> TetMesh {
        let mut m = box_mesh(DVec3::ZERO, DVec3::ONE, [2, 2, 2], |_| Label::Free);
        m.groups.push(PhysicalGroup {
            dim: 3,
            tag: 7,
            name: "Tendon".into(),
        });
        let g = (m.groups.len() - 1) as u32;
        for t in 0..m.tets.len() {
            if m.corners(t).iter().all(|p| p.z >= 0.5) {
                m.tet_group[t] = g;
            }
        }
        m
    }

    #[test]
    fn conductivity_by_name_and_tag_reaches_the_right_tets() {
        let m = two_region_box();
        let by_name = tet_conductivity(&m, &[(RegionKey::Name("Tendon".into()), 5.0)]).unwrap();
        let by_tag = tet_conductivity(&m, &[(RegionKey::Tag(7), 5.0)]).unwrap();
        assert_eq!(by_name, by_tag);
        assert_eq!(
            by_name.iter().filter(|&&s| s == 5.0).count(),
            m.tets.len() / 2
        );
        assert_eq!(
            by_name.iter().filter(|&&s| s == 1.0).count(),
            m.tets.len() / 2
        );
    }

    #[test]
    fn unknown_region_and_bad_value_are_reported() {
        let m = two_region_box();
        let e = tet_conductivity(&m, &[(RegionKey::Name("Fat".into()), 2.0)]).unwrap_err();
        assert!(e.to_string().contains("\"Fat\"") && e.to_string().contains("Tendon"));
        let options = crate::field::SolveOptions {
            conductivity: vec![(RegionKey::Tag(1), f64::NAN)],
            ..Default::default()
        };
        let e = options.validate().unwrap_err().to_string();
        assert_eq!(e, "`solve.conductivity` of tag 1 must be positive, not NaN");
    }
}
