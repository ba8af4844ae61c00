//! Connected components: their sizes, and keeping the largest.
//!
//! Scans often carry loose debris (a few triangles of another structure, a detached island);
//! the muscle is the largest piece by area. O(n).

use serde::{Deserialize, Serialize};

use super::edit::retain_triangles;
use crate::geom::{triangle, Aabb};
use crate::options::OptionName;
use crate::surface::topology::connected_components;
use crate::surface::TriMesh;

/// Which components [`super::repair`] keeps.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ComponentPolicy {
    /// The component of largest area; the others are dropped with a warning naming them.
    #[default]
    Largest,
    /// Every component (several muscles in one file, meshed together).
    All,
}

crate::named_choices!(ComponentPolicy, "components policy", [
    Largest => "largest": "The component of largest area; the others are dropped with a warning naming them",
    All => "all": "Every component (several muscles in one file)",
]);

/// One connected component (triangles sharing a vertex are connected).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ComponentReport {
    /// Its number, in order of first triangle.
    pub index: usize,
    /// Number of triangles.
    pub triangles: usize,
    /// Total area, units².
    pub area: f64,
    /// Centre of its bounding box.
    pub center: [f64; 3],
}

/// The components of `mesh` with their sizes, and per triangle its component.
pub fn component_reports(mesh: &TriMesh) -> (Vec<ComponentReport>, Vec<u32>) {
    let comps = connected_components(&mesh.triangles, mesh.vertices.len());
    let mut area = vec![0.0; comps.count];
    let mut count = vec![0usize; comps.count];
    let mut boxes = vec![Aabb::empty(); comps.count];
    for (t, &c) in comps.of_triangle.iter().enumerate() {
        let p = mesh.corners(t);
        area[c as usize] += triangle::area(p[0], p[1], p[2]);
        count[c as usize] += 1;
        boxes[c as usize] = boxes[c as usize].union(Aabb::from_points(&p));
    }
    let reports = (0..comps.count)
        .map(|c| ComponentReport {
            index: c,
            triangles: count[c],
            area: area[c],
            center: boxes[c].center().to_array(),
        })
        .collect();
    (reports, comps.of_triangle)
}

/// Applies `policy`: returns the kept and the dropped components (dropped ones removed from
/// `mesh`; vertices are left for the caller to compact). Ties in area go to the lower index.
pub fn select_components(
    mesh: &mut TriMesh,
    policy: ComponentPolicy,
) -> (Vec<ComponentReport>, Vec<ComponentReport>) {
    let (reports, of_triangle) = component_reports(mesh);
    if policy == ComponentPolicy::All || reports.len() <= 1 {
        return (reports, Vec::new());
    }
    let largest = reports
        .iter()
        .max_by(|a, b| a.area.total_cmp(&b.area).then(b.index.cmp(&a.index)))
        .map_or(0, |r| r.index);
    let keep: Vec<bool> = of_triangle.iter().map(|&c| c as usize == largest).collect();
    retain_triangles(mesh, &keep);
    let (kept, dropped) = reports.into_iter().partition(|r| r.index == largest);
    (kept, dropped)
}

/// A warning naming the dropped components.
pub fn dropped_warning(dropped: &[ComponentReport]) -> Option<String> {
    if dropped.is_empty() {
        return None;
    }
    let listed: Vec<String> = dropped
        .iter()
        .take(10)
        .map(|c| {
            format!(
                "#{} ({} triangles, area {:.4}, centre ({:.3}, {:.3}, {:.3}))",
                c.index, c.triangles, c.area, c.center[0], c.center[1], c.center[2]
            )
        })
        .collect();
    let more = if dropped.len() > 10 {
        format!(" and {} more", dropped.len() - 10)
    } else {
        String::new()
    };
    Some(format!(
        "kept the largest component and dropped {} other{}: {}{more}; use {} all to keep them",
        dropped.len(),
        if dropped.len() == 1 { "" } else { "s" },
        listed.join(", "),
        OptionName::Components
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    #[test]
    fn largest_component_by_area_is_kept_and_the_other_named() {
        let mut m = TriMesh::new(
            vec![
                DVec3::ZERO,
                DVec3::X,
                DVec3::Y,
                DVec3::new(5.0, 0.0, 0.0),
                DVec3::new(9.0, 0.0, 0.0),
                DVec3::new(5.0, 4.0, 0.0),
            ],
            vec![[0, 1, 2], [3, 4, 5]],
        );
        let (kept, dropped) = select_components(&mut m, ComponentPolicy::Largest);
        assert_eq!(kept.len(), 1);
        assert_eq!(kept[0].index, 1);
        assert_eq!(m.triangles, vec![[3, 4, 5]]);
        assert_eq!(dropped[0].triangles, 1);
        assert!((dropped[0].area - 0.5).abs() < 1e-12);
        let w = dropped_warning(&dropped).unwrap();
        assert!(
            w.contains("#0") && w.contains("use `repair.components` all"),
            "{w}"
        );
        assert_eq!(
            "ALL".parse::<ComponentPolicy>().unwrap(),
            ComponentPolicy::All
        );
        assert!("most".parse::<ComponentPolicy>().is_err());
    }
}
