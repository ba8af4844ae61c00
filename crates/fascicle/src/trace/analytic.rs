//! Reference fields with known streamlines, for the tracer's tests and benchmarks (and any
//! check that needs a [`Field`] without the mesher and the solver).
//!
//! Each is an exact solution of the fascicle problem (Laplace's equation, potential 1 on the
//! origin, 0 on the insertion, zero normal flux elsewhere) on a structured tet mesh
//! ([`box_mesh`], possibly mapped), with the exact gradient at the nodes standing in for the
//! recovered one and the exact P1 gradient per tet:
//! - [`linear_box`]: a box, origin on top, insertion at the bottom, `u = z / L`: straight
//!   vertical fascicles of length `L`.
//! - [`bent_sector`]: a box bent into an annular sector of angle `Θ` (radii `r0..r1`, height
//!   `h`), origin on the plane `θ = 0`, insertion on `θ = Θ`, `u = 1 - θ/Θ`: circular
//!   fascicles of length `r Θ` (the harmonic angle function; its gradient is tangent to the
//!   curved walls).
//! - [`fan_sector`]: the same sector with the origin on the inner wall and the insertion on
//!   the outer, `u = ln(r1/r) / ln(r1/r0)`: straight radial fascicles of length `r1 - r0`.

use glam::DVec3;

use crate::field::Field;
use crate::geom::Label;
use crate::volume::structured::box_mesh;
use crate::volume::TetMesh;

/// A field from a potential function and its gradient sampled at the nodes of `mesh`, with
/// the exact P1 gradient per tet.
pub fn field_from_function(
    mesh: TetMesh,
    potential: impl Fn(DVec3) -> f64,
    gradient: impl Fn(DVec3) -> DVec3,
) -> Field {
    let potential: Vec<f64> = mesh.nodes.iter().map(|&p| potential(p)).collect();
    let gradient: Vec<DVec3> = mesh.nodes.iter().map(|&p| gradient(p)).collect();
    let cell_gradient = p1_cell_gradients(&mesh, &potential);
    Field {
        mesh,
        potential,
        gradient,
        cell_gradient,
    }
}

/// The constant gradient of the P1 interpolant of nodal `potential` in every tet.
/// O(tets).
pub fn p1_cell_gradients(mesh: &TetMesh, potential: &[f64]) -> Vec<DVec3> {
    (0..mesh.tets.len())
        .map(|t| {
            let p = mesh.corners(t);
            let u = mesh.tets[t].map(|v| potential[v as usize]);
            let (e1, e2, e3) = (p[1] - p[0], p[2] - p[0], p[3] - p[0]);
            let det = e1.dot(e2.cross(e3));
            let g1 = e2.cross(e3) / det;
            let g2 = e3.cross(e1) / det;
            let g3 = e1.cross(e2) / det;
            g1 * (u[1] - u[0]) + g2 * (u[2] - u[0]) + g3 * (u[3] - u[0])
        })
        .collect()
}

/// The box `[0, size]` in `n` cubes (six tets each), origin on the top face `z = size.z`,
/// insertion on the bottom `z = 0`, potential `u = z / size.z`.
pub fn linear_box(size: DVec3, n: [usize; 3]) -> Field {
    let tol = 1e-9 * size.max_element();
    let mesh = box_mesh(DVec3::ZERO, size, n, |c| {
        if c.z > size.z - tol {
            Label::Origin
        } else if c.z < tol {
            Label::Insertion
        } else {
            Label::Free
        }
    });
    let l = size.z;
    field_from_function(mesh, |p| p.z / l, |_| DVec3::new(0.0, 0.0, 1.0 / l))
}

/// Maps parameter-space nodes `(r, θ, z)` onto the annular sector.
fn bend(mesh: &mut TetMesh) {
    for p in &mut mesh.nodes {
        let (r, theta, z) = (p.x, p.y, p.z);
        *p = DVec3::new(r * theta.cos(), r * theta.sin(), z);
    }
}

/// The annular sector `r0 <= r <= r1`, `0 <= θ <= angle` (radians), `0 <= z <= height`,
/// meshed as a bent box of `n = [radial, angular, vertical]` cells, with its boundary faces
/// labelled by `label(r, θ, z)` of their parameter-space centroid.
fn sector_mesh(
    radii: [f64; 2],
    angle: f64,
    height: f64,
    n: [usize; 3],
    label: impl Fn(DVec3) -> Label,
) -> TetMesh {
    let mut mesh = box_mesh(
        DVec3::new(radii[0], 0.0, 0.0),
        DVec3::new(radii[1], angle, height),
        n,
        label,
    );
    bend(&mut mesh);
    mesh
}

/// The bent sector with origin on `θ = 0` and insertion on `θ = angle`, `u = 1 - θ / angle`
/// (see the module documentation). `n = [radial, angular, vertical]` cells.
pub fn bent_sector(radii: [f64; 2], angle: f64, height: f64, n: [usize; 3]) -> Field {
    let tol = 1e-9 * angle;
    let mesh = sector_mesh(radii, angle, height, n, |c| {
        if c.y < tol {
            Label::Origin
        } else if c.y > angle - tol {
            Label::Insertion
        } else {
            Label::Free
        }
    });
    field_from_function(
        mesh,
        |p| 1.0 - p.y.atan2(p.x) / angle,
        |p| {
            let r2 = p.x * p.x + p.y * p.y;
            // grad θ = (-y, x) / r².
            DVec3::new(p.y, -p.x, 0.0) / (r2 * angle)
        },
    )
}

/// The fan: the sector with origin on the inner wall `r = r0` and insertion on the outer
/// `r = r1`, `u = ln(r1 / r) / ln(r1 / r0)`. `n = [radial, angular, vertical]` cells.
pub fn fan_sector(radii: [f64; 2], angle: f64, height: f64, n: [usize; 3]) -> Field {
    let tol = 1e-9 * radii[1];
    let [r0, r1] = radii;
    let mesh = sector_mesh(radii, angle, height, n, |c| {
        if c.x < r0 + tol {
            Label::Origin
        } else if c.x > r1 - tol {
            Label::Insertion
        } else {
            Label::Free
        }
    });
    let scale = 1.0 / (r1 / r0).ln();
    field_from_function(
        mesh,
        move |p| (r1 / p.truncate().length()).ln() * scale,
        move |p| {
            let r2 = p.x * p.x + p.y * p.y;
            DVec3::new(-p.x, -p.y, 0.0) * (scale / r2)
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reference_meshes_are_valid_and_labelled() {
        for f in [
            linear_box(DVec3::new(10.0, 10.0, 100.0), [2, 2, 10]),
            bent_sector([40.0, 60.0], 1.5, 10.0, [2, 12, 2]),
            fan_sector([20.0, 60.0], 1.0, 10.0, [6, 8, 2]),
        ] {
            f.mesh.validate().unwrap();
            assert!(f.mesh.count_label(Label::Origin) > 0);
            assert!(f.mesh.count_label(Label::Insertion) > 0);
            assert_eq!(f.cell_gradient.len(), f.mesh.tets.len());
        }
    }

    #[test]
    fn p1_gradient_of_a_linear_potential_is_exact() {
        let f = bent_sector([40.0, 60.0], 1.5, 10.0, [2, 8, 2]);
        let u: Vec<f64> = f
            .mesh
            .nodes
            .iter()
            .map(|p| 2.0 * p.x - p.y + 0.5 * p.z)
            .collect();
        for g in p1_cell_gradients(&f.mesh, &u) {
            assert!((g - DVec3::new(2.0, -1.0, 0.5)).length() < 1e-12);
        }
    }

    #[test]
    fn sector_potentials_take_their_attachment_values() {
        let f = bent_sector([40.0, 60.0], 1.5, 10.0, [2, 8, 2]);
        for (i, &l) in f.mesh.face_label.iter().enumerate() {
            let u = f.mesh.faces[i].map(|v| f.potential[v as usize]);
            match l {
                Label::Origin => assert!(u.iter().all(|x| (x - 1.0).abs() < 1e-12)),
                Label::Insertion => assert!(u.iter().all(|x| x.abs() < 1e-12)),
                Label::Free => {}
            }
        }
    }
}
