//! Node-to-tet incidence: for every node, the tets that contain it, in ascending tet order.
//!
//! Built by a counting sort over the tet corners: O(n) time and memory, deterministic. Mesh
//! smoothing (the star of a vertex), the field's assembly (each matrix row sums its tets in
//! this order) and its gradient recovery (patches) use it.

/// For node `v`, `tets[offsets[v]..offsets[v + 1]]` are the tets containing `v`, ascending.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct NodeTets {
    pub offsets: Vec<usize>,
    pub tets: Vec<u32>,
}

impl NodeTets {
    /// The incidence of `tets` over `node_count` nodes. Corner indices must be below
    /// `node_count` (as [`crate::TetMesh::validate`] checks).
    pub fn new(node_count: usize, tets: &[[u32; 4]]) -> Self {
        let mut offsets = vec![0usize; node_count + 1];
        for t in tets {
            for &v in t {
                offsets[v as usize + 1] += 1;
            }
        }
        for i in 0..node_count {
            offsets[i + 1] += offsets[i];
        }
        let mut fill = offsets.clone();
        let mut out = vec![0u32; offsets[node_count]];
        for (ti, t) in tets.iter().enumerate() {
            for &v in t {
                let slot = &mut fill[v as usize];
                out[*slot] = ti as u32;
                *slot += 1;
            }
        }
        NodeTets { offsets, tets: out }
    }

    /// The tets containing node `v`, ascending.
    #[inline]
    pub fn of(&self, v: usize) -> &[u32] {
        &self.tets[self.offsets[v]..self.offsets[v + 1]]
    }

    /// Number of nodes.
    pub fn node_count(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn incidence_lists_every_tet_of_a_node_in_order() {
        let tets = [[0, 1, 2, 3], [1, 2, 3, 4], [4, 5, 1, 2]];
        let inc = NodeTets::new(7, &tets);
        assert_eq!(inc.of(1), &[0, 1, 2]);
        assert_eq!(inc.of(0), &[0]);
        assert_eq!(inc.of(4), &[1, 2]);
        assert!(inc.of(6).is_empty());
        assert_eq!(inc.node_count(), 7);
    }
}
