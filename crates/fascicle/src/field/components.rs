//! Connected components of a tet mesh (tets connected through shared nodes), by union-find:
//! O(tets · α) time, deterministic (components are numbered by their smallest node).
//!
//! The solver uses them to find parts of the mesh that touch no Dirichlet node: the Laplace
//! system is singular there, so the stage reports them before solving.

use glam::DVec3;

use crate::geom::aabb::Aabb;
use crate::union_find::UnionFind;

/// Marker for a node that belongs to no tet.
pub const NO_COMPONENT: u32 = u32::MAX;

/// One connected component.
#[derive(Debug, Clone, PartialEq)]
pub struct Component {
    pub tets: usize,
    pub nodes: usize,
    /// Bounding box of its nodes.
    pub bounds: Aabb,
}

/// Components of a mesh: `node_component[v]` is the component of node `v` (or
/// [`NO_COMPONENT`]), `components[c]` its summary.
#[derive(Debug, Clone, PartialEq)]
pub struct Components {
    pub node_component: Vec<u32>,
    pub components: Vec<Component>,
}

/// The connected components of `tets` over `nodes`.
pub fn mesh_components(nodes: &[DVec3], tets: &[[u32; 4]]) -> Components {
    let n = nodes.len();
    let mut sets = UnionFind::new(n);
    let mut used = vec![false; n];
    for t in tets {
        for &v in t {
            used[v as usize] = true;
        }
        for &v in &t[1..] {
            sets.union(t[0], v);
        }
    }
    let mut node_component = vec![NO_COMPONENT; n];
    let mut root_id = vec![NO_COMPONENT; n];
    let mut components: Vec<Component> = Vec::new();
    for v in 0..n {
        if !used[v] {
            continue;
        }
        let r = sets.find(v as u32) as usize;
        if root_id[r] == NO_COMPONENT {
            root_id[r] = components.len() as u32;
            components.push(Component {
                tets: 0,
                nodes: 0,
                bounds: Aabb::empty(),
            });
        }
        let c = root_id[r];
        node_component[v] = c;
        let comp = &mut components[c as usize];
        comp.nodes += 1;
        comp.bounds = comp.bounds.include_point(nodes[v]);
    }
    for t in tets {
        components[node_component[t[0] as usize] as usize].tets += 1;
    }
    Components {
        node_component,
        components,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_separate_tets_and_an_unused_node_make_two_components() {
        let mut nodes: Vec<DVec3> = [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z]
            .into_iter()
            .collect();
        nodes.extend(nodes.clone().iter().map(|p| *p + DVec3::splat(5.0)));
        nodes.push(DVec3::splat(-9.0));
        let tets = [[4, 5, 6, 7], [0, 1, 2, 3], [1, 2, 3, 0]];
        let c = mesh_components(&nodes, &tets);
        assert_eq!(c.components.len(), 2);
        assert_eq!(c.node_component[0], 0);
        assert_eq!(c.node_component[5], 1);
        assert_eq!(c.node_component[8], NO_COMPONENT);
        assert_eq!(c.components[0].tets, 2);
        assert_eq!(c.components[1].tets, 1);
        assert_eq!(c.components[1].nodes, 4);
        assert!((c.components[1].bounds.center() - DVec3::splat(5.5)).length() < 1e-12);
    }

    #[test]
    fn one_tet_is_one_component_whatever_its_corner_order() {
        // The copy this replaced kept joining to the first corner's stale root, which split a
        // tet listed from its largest node into three parts.
        let nodes = [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z];
        for tet in [[0, 1, 2, 3], [3, 2, 1, 0], [2, 0, 3, 1]] {
            let c = mesh_components(&nodes, &[tet]);
            assert_eq!(c.components.len(), 1, "{tet:?}");
            assert_eq!((c.components[0].tets, c.components[0].nodes), (1, 4));
        }
    }
}
