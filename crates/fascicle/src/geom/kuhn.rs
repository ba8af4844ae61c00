//! The Kuhn (Freudenthal) lattice: a box grid of cubes, each split into six tetrahedra that
//! share its diagonal from corner 0 to corner 7. The split is conforming across neighbouring
//! cubes, so the lattice is a valid tet mesh of the box; the phantoms polygonise implicit
//! solids on it and the volume stage builds its reference box meshes from it. O(cells).

use glam::DVec3;

/// The six tets of the Kuhn (Freudenthal) subdivision of the unit cube, as corner indices
/// `x + 2y + 4z`; all share the diagonal 0-7 and are conforming across neighbouring cubes.
pub const KUHN: [[usize; 4]; 6] = [
    [0, 1, 3, 7],
    [0, 1, 5, 7],
    [0, 2, 3, 7],
    [0, 2, 6, 7],
    [0, 4, 5, 7],
    [0, 4, 6, 7],
];

/// The box `[min, max]` split into `n[0] x n[1] x n[2]` cubes (each count at least 1) of six
/// Kuhn tets each: the grid nodes, x fastest, then y, then z, and the tets, cube by cube in the
/// same order, every one positively oriented.
pub fn kuhn_lattice(min: DVec3, max: DVec3, n: [usize; 3]) -> (Vec<DVec3>, Vec<[u32; 4]>) {
    let [nx, ny, nz] = n.map(|k| k.max(1));
    let h = (max - min) / DVec3::new(nx as f64, ny as f64, nz as f64);
    let id = |i: usize, j: usize, k: usize| (i + (nx + 1) * (j + (ny + 1) * k)) as u32;
    let mut nodes = Vec::with_capacity((nx + 1) * (ny + 1) * (nz + 1));
    for k in 0..=nz {
        for j in 0..=ny {
            for i in 0..=nx {
                nodes.push(min + h * DVec3::new(i as f64, j as f64, k as f64));
            }
        }
    }
    let mut tets = Vec::with_capacity(6 * nx * ny * nz);
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let corner = |c: usize| id(i + (c & 1), j + ((c >> 1) & 1), k + ((c >> 2) & 1));
                for t in KUHN {
                    let mut tet = t.map(corner);
                    let [a, b, c, d] = tet.map(|v| nodes[v as usize]);
                    if (b - a).dot((c - a).cross(d - a)) < 0.0 {
                        tet.swap(2, 3);
                    }
                    tets.push(tet);
                }
            }
        }
    }
    (nodes, tets)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::tetrahedron::signed_volume;

    #[test]
    fn kuhn_lattice_fills_the_box_with_positive_tets() {
        let (nodes, tets) = kuhn_lattice(DVec3::ZERO, DVec3::new(2.0, 1.0, 3.0), [4, 2, 6]);
        assert_eq!(nodes.len(), 5 * 3 * 7);
        assert_eq!(tets.len(), 6 * 48);
        let volumes: Vec<f64> = tets
            .iter()
            .map(|t| {
                let [a, b, c, d] = t.map(|v| nodes[v as usize]);
                signed_volume(a, b, c, d)
            })
            .collect();
        assert!(volumes.iter().all(|&v| v > 0.0));
        assert!((volumes.iter().sum::<f64>() - 6.0).abs() < 1e-12);
    }
}
