//! Surfaces as finite-element programs export them: every face of every element, the faces
//! between elements included, the skin wound inward. The test input of the interior-face
//! removal of `repair`.
//!
//! Two element sets are offered: the tetrahedra joining each triangle of a closed surface that
//! is star-shaped about a centre to that centre ([`fan_tetrahedra`]; convex phantoms such as
//! the cylinder), whose skin is then exactly the phantom, and the Kuhn tetrahedra of the cubes
//! of a structured grid whose centres are inside a solid ([`voxel_tetrahedra`], from
//! [`crate::geom::kuhn::kuhn_lattice`]), a staircase that may touch itself along edges and
//! at corners. [`element_faces`] writes the faces. O(n) each.

use glam::DVec3;

use crate::geom::kuhn::kuhn_lattice;
use crate::geom::tetrahedron::opposite_face;
use crate::surface::TriMesh;

/// How [`element_faces`] writes the faces.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FaceExport {
    /// Each element writes its four faces wound into the element (normals inward), so a face
    /// between two elements appears twice, in opposite orientations.
    PerElementInward,
    /// Each distinct face once, wound into the first element that has it.
    UniqueInward,
}

/// Tetrahedra `(a, c, b, centre)` for every triangle `(a, b, c)` of `surface` and the apex
/// `centre` (appended as the last node). Positively oriented when `surface` is closed, outward
/// and star-shaped about `centre`. Returns the nodes and the tets.
pub fn fan_tetrahedra(surface: &TriMesh, centre: DVec3) -> (Vec<DVec3>, Vec<[u32; 4]>) {
    let mut nodes = surface.vertices.clone();
    nodes.push(centre);
    let apex = (nodes.len() - 1) as u32;
    // For outward (a, b, c) the centre is behind the face: (a, c, b, centre) is positive.
    let tets = surface
        .triangles
        .iter()
        .map(|&[a, b, c]| [a, c, b, apex])
        .collect();
    (nodes, tets)
}

/// The Kuhn tetrahedra (six per cube) of the cubes of the grid `[min, max]` with `n` cells per
/// axis whose centres satisfy `inside`. Returns the nodes (all grid nodes; unused ones stay) and
/// the positively oriented tets, and the solid's volume (cubes × cube volume).
pub fn voxel_tetrahedra(
    min: DVec3,
    max: DVec3,
    n: [usize; 3],
    inside: impl Fn(DVec3) -> bool,
) -> (Vec<DVec3>, Vec<[u32; 4]>, f64) {
    let (nodes, grid_tets) = kuhn_lattice(min, max, n);
    let cell = (max - min) / DVec3::new(n[0] as f64, n[1] as f64, n[2] as f64);
    let cube_centre = |tet: &[u32; 4]| {
        let c = tet.iter().map(|&v| nodes[v as usize]).sum::<DVec3>() / 4.0;
        min + ((c - min) / cell).floor() * cell + 0.5 * cell
    };
    let tets: Vec<[u32; 4]> = grid_tets
        .into_iter()
        .filter(|t| inside(cube_centre(t)))
        .collect();
    let volume = tets.len() as f64 / 6.0 * cell.x * cell.y * cell.z;
    (nodes, tets, volume)
}

/// Every face of every tet (see [`FaceExport`]), in one face group. The tets must be positively
/// oriented; node order is kept.
pub fn element_faces(nodes: &[DVec3], tets: &[[u32; 4]], export: FaceExport) -> TriMesh {
    let mut triangles = Vec::with_capacity(4 * tets.len());
    let mut seen = std::collections::HashSet::new();
    for &tet in tets {
        for i in 0..4 {
            let [a, b, c] = opposite_face(tet, i);
            if export == FaceExport::UniqueInward {
                let mut key = [a, b, c];
                key.sort_unstable();
                if !seen.insert(key) {
                    continue;
                }
            }
            triangles.push([a, c, b]);
        }
    }
    TriMesh::new(nodes.to_vec(), triangles)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::tetrahedron::signed_volume as tet_signed_volume;
    use crate::surface::phantom::{phantom, PhantomKind, PhantomOptions};
    use crate::surface::topology::EdgeMap;

    #[test]
    fn fan_of_the_cylinder_fills_its_volume_with_positive_tets() {
        let o = PhantomOptions {
            resolution: 6,
            ..PhantomOptions::default()
        };
        let cyl = phantom(PhantomKind::Cylinder, &o).unwrap();
        let (nodes, tets) = fan_tetrahedra(&cyl, DVec3::new(0.0, 0.0, 50.0));
        let vols: Vec<f64> = tets
            .iter()
            .map(|t| {
                let [a, b, c, d] = t.map(|v| nodes[v as usize]);
                tet_signed_volume(a, b, c, d)
            })
            .collect();
        assert!(vols.iter().all(|&v| v > 0.0));
        let total: f64 = vols.iter().sum();
        assert!((total - cyl.signed_volume()).abs() < 1e-9 * total);
        let faces = element_faces(&nodes, &tets, FaceExport::PerElementInward);
        assert_eq!(faces.len(), 4 * tets.len());
        assert!(
            faces.signed_volume() < 0.0,
            "skin wound inward; interior faces cancel"
        );
        let unique = element_faces(&nodes, &tets, FaceExport::UniqueInward);
        // Skin triangles once, and one interior face per surface edge.
        assert_eq!(unique.len(), cyl.len() + 3 * cyl.len() / 2);
        assert!(EdgeMap::new(&unique.triangles).counts().non_manifold > 0);
    }

    #[test]
    fn voxels_of_a_ball_count_the_cubes_inside() {
        let (nodes, tets, volume) =
            voxel_tetrahedra(DVec3::splat(-2.0), DVec3::splat(2.0), [4, 4, 4], |c| {
                c.length() < 1.9
            });
        // The 8 cubes around the centre are inside (centres at distance 0.87); the next
        // shell (distance 1.66) too, the corners (2.6) not.
        let cubes = tets.len() / 6;
        assert_eq!(cubes, 8 + 24);
        assert!((volume - cubes as f64).abs() < 1e-12);
        let v: f64 = tets
            .iter()
            .map(|t| {
                let [a, b, c, d] = t.map(|i| nodes[i as usize]);
                tet_signed_volume(a, b, c, d)
            })
            .sum();
        assert!((v - volume).abs() < 1e-9);
    }
}
