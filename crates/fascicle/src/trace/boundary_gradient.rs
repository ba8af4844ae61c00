//! The zero-flux condition imposed on the recovered gradient at the free surface.
//!
//! The Laplace problem has no normal flux through the free muscle surface, so its gradient is
//! tangent there; a recovered nodal gradient (patch recovery or averaging) is not exactly, and
//! its outward part drives streamlines into the wall, where they can only crawl along it or
//! leave. [`tangential_boundary_gradient`] removes, at every node of a free face, the
//! component along the node's free-surface normal, weighted by the faces' angles at the node
//! (Thürmer & Wüthrich 1998: independent of how the surface is triangulated, unlike area
//! weights, which tilt normals wherever quads were split unevenly). Nodes on attachment faces
//! only keep their gradient; rim nodes (on both) lose only the part across the free wall,
//! which a correct field does not have either. O(faces + nodes), deterministic.

use glam::DVec3;

use crate::geom::triangle;
use crate::geom::Label;
use crate::volume::TetMesh;

/// Angle-weighted vertex normals of the boundary faces whose label `pick` accepts.
fn vertex_normals(mesh: &TetMesh, n: usize, pick: impl Fn(Label) -> bool) -> Vec<DVec3> {
    let mut normal = vec![DVec3::ZERO; n];
    for (f, &label) in mesh.faces.iter().zip(&mesh.face_label) {
        if !pick(label) || f.iter().any(|&v| v as usize >= n) {
            continue;
        }
        let p = f.map(|v| mesh.nodes[v as usize]);
        let unit = triangle::unit_normal(p[0], p[1], p[2]);
        for k in 0..3 {
            let angle = (p[(k + 1) % 3] - p[k]).angle_between(p[(k + 2) % 3] - p[k]);
            if angle.is_finite() {
                normal[f[k] as usize] += unit * angle;
            }
        }
    }
    normal
}

/// The nodal `gradient` of `mesh` with its normal component removed at the nodes of free
/// boundary faces (see the module documentation). At rim nodes, which also lie on an
/// attachment, the free normal is first made orthogonal to the attachment's normal: the
/// faces on one side of the rim only would tilt it towards the attachment by half a cell.
/// Faces with out-of-range corners are skipped; `gradient` must have one entry per node.
pub fn tangential_boundary_gradient(mesh: &TetMesh, gradient: &[DVec3]) -> Vec<DVec3> {
    let n = mesh.nodes.len().min(gradient.len());
    let free = vertex_normals(mesh, n, |l| l == Label::Free);
    let attached = vertex_normals(mesh, n, |l| l != Label::Free);
    gradient
        .iter()
        .enumerate()
        .map(|(i, &g)| {
            let Some(&m) = free.get(i) else {
                return g;
            };
            let a = attached[i];
            let m = if a != DVec3::ZERO {
                m - a * (m.dot(a) / a.length_squared())
            } else {
                m
            };
            let u = m.normalize_or_zero();
            g - u * g.dot(u)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trace::analytic::linear_box;

    #[test]
    fn wall_nodes_lose_their_outward_gradient_only() {
        let mut f = linear_box(DVec3::new(10.0, 10.0, 20.0), [2, 2, 4]);
        // An outward (+x) error on every node.
        for g in &mut f.gradient {
            g.x += 0.3;
        }
        let fixed = tangential_boundary_gradient(&f.mesh, &f.gradient);
        for (i, p) in f.mesh.nodes.iter().enumerate() {
            let on_x_wall = p.x == 0.0 || p.x == 10.0;
            let on_y_wall_only = (p.y == 0.0 || p.y == 10.0) && !on_x_wall;
            let on_cap_only =
                (p.z == 0.0 || p.z == 20.0) && !on_x_wall && !(p.y == 0.0 || p.y == 10.0);
            let interior = p.x > 0.0 && p.x < 10.0 && p.y > 0.0 && p.y < 10.0;
            if on_x_wall && p.y > 0.0 && p.y < 10.0 {
                // Flat x wall: the x part is gone, the z part (along the wall) stays.
                assert!(fixed[i].x.abs() < 1e-12, "{p} {}", fixed[i]);
                assert!((fixed[i].z - 1.0 / 20.0).abs() < 1e-12);
            } else if on_y_wall_only || on_cap_only || interior {
                // The gradient has no y part, and caps and the interior are left alone.
                assert_eq!(fixed[i], f.gradient[i]);
            }
        }
    }
}
