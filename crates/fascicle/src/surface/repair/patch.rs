//! A hole patch under construction: the loop's vertices, the vertices added inside, and the
//! patch triangles in local indices.

use glam::DVec3;

/// A patch closing one boundary loop.
///
/// Local vertex `i < boundary` is the loop's `i`-th vertex (the loop runs in the direction the
/// surrounding triangles traverse it); vertices from `boundary` on are new. Triangles traverse
/// every loop edge opposite to the surface, so patch and surface are consistently oriented.
#[derive(Debug, Clone, PartialEq)]
pub struct Patch {
    /// Positions of the loop vertices, then of the new vertices.
    pub positions: Vec<DVec3>,
    /// Number of loop vertices.
    pub boundary: usize,
    /// Triangles, as local vertex indices.
    pub triangles: Vec<[u32; 3]>,
}

impl Patch {
    /// Total area of the patch triangles.
    pub fn area(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|v| self.positions[v as usize]);
                crate::geom::triangle::area(a, b, c)
            })
            .sum()
    }

    /// Number of vertices added inside the loop.
    pub fn interior_vertices(&self) -> usize {
        self.positions.len() - self.boundary
    }

    /// True when local vertices `a` and `b` are consecutive on the loop.
    pub fn is_loop_edge(&self, a: u32, b: u32) -> bool {
        let n = self.boundary as u32;
        a < n && b < n && ((a + 1) % n == b || (b + 1) % n == a)
    }
}
