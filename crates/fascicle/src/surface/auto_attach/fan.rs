//! The broad border of a fan, as the faces that face its narrow end.
//!
//! A fan's fascicles converge from a long border to one narrow end. On a flat sector the
//! border is at one geodesic distance from the narrow end, but a fan as muscles are (a
//! deltoid: curved over the shoulder, its border ragged and its corners nearer the insertion
//! than its middle) has no such level set. What holds on every fan is that the border faces
//! its narrow end: a ray cast inward from a border face runs through the muscle the way the
//! fascicles run, back towards the narrow end, so where it leaves the muscle it points down
//! the geodesic distance from that end (within 60 degrees of the surface's steepest descent
//! there) and the distance there is smaller. A ray from a broad face crosses the thickness,
//! across the descent; one from a side runs across the fan, also across it (or up it, into
//! the border); neither is border. The descent is the gradient of the distance interpolated
//! linearly over the face the ray leaves by, so the shell's curvature (its inner face is
//! shorter than its outer) does not enter.
//!
//! The border is then the largest edge-connected region of such faces, after a closing (one
//! ring of growth, one of shrinking) that bridges the gaps a noisy scan leaves. O(n log n) for
//! the rays over a BVH, in parallel; deterministic.

use rayon::prelude::*;

use super::ends::{face_distance, End};
use super::Faces;
use crate::geom::SurfaceIndex;
use crate::surface::geodesic::SurfaceGraph;
use crate::surface::TriMesh;

/// Only faces at least this fraction of the largest geodesic distance from the narrow end are
/// border candidates (a fan's border is its far side).
const FAR_FRACTION: f64 = 0.5;
/// A face faces the narrow end when its inward ray leaves the muscle within 60 degrees of the
/// surface's steepest descent of the distance there: the cosine.
const FACING_COSINE: f64 = 0.5;

/// The faces (sorted) of the border that faces `end`: see the module documentation. `None`
/// when `end` has no distances or no face faces it.
pub(super) fn border_facing(
    mesh: &TriMesh,
    faces: &Faces,
    list: &[u32],
    graph: &SurfaceGraph,
    end: &End,
) -> Option<Vec<u32>> {
    let d = end.distances.as_ref()?;
    let distance: Vec<f64> = list
        .iter()
        .map(|&t| face_distance(mesh, graph, d, t))
        .collect();
    let far = distance
        .iter()
        .copied()
        .filter(|x| x.is_finite())
        .fold(0.0, f64::max);
    if far <= 0.0 {
        return None;
    }
    let component = TriMesh::new(
        mesh.vertices.clone(),
        list.iter().map(|&t| mesh.triangles[t as usize]).collect(),
    );
    let index = SurfaceIndex::new(&component);
    let reach = 2.0 * component.bounding_box().diagonal();
    let skip = 1e-9 * reach;
    let facing: Vec<bool> = (0..list.len())
        .into_par_iter()
        .map(|i| {
            let t = list[i] as usize;
            let n = faces.normals[t];
            if distance[i] < FAR_FRACTION * far || n == glam::DVec3::ZERO {
                return false;
            }
            let Some((hit, _)) = index.first_hit(faces.centroids[t], -n, skip, reach) else {
                return false;
            };
            let [a, b, c] = component.corners(hit as usize);
            let at = |k: usize| {
                d[graph.node_of_vertex[component.triangles[hit as usize][k] as usize] as usize]
            };
            let descent = -crate::geom::triangle::gradient(a, b, c, [at(0), at(1), at(2)]);
            distance[hit as usize] < distance[i]
                && descent.normalize_or_zero().dot(-n) >= FACING_COSINE
        })
        .collect();
    let member: Vec<Option<usize>> = {
        let mut at = vec![None; mesh.len()];
        for (i, &t) in list.iter().enumerate() {
            at[t as usize] = Some(i);
        }
        at
    };
    let closed = shrink(faces, list, &member, &grow(faces, list, &member, &facing));
    largest_region(faces, list, &member, &closed)
}

/// How far a set of faces reaches: the largest distance from the face centroid farthest from
/// the first one (a two-sweep estimate of the diameter, at least half of it and exact for a
/// straight strip). Zero for an empty set.
pub(super) fn span(faces: &Faces, set: &[u32]) -> f64 {
    let point = |t: u32| faces.centroids[t as usize];
    let Some(&first) = set.first() else {
        return 0.0;
    };
    let farthest_from = |p: glam::DVec3| {
        set.iter()
            .map(|&t| (point(t).distance(p), t))
            .fold((0.0, first), |a, b| if b.0 > a.0 { b } else { a })
    };
    let (_, end) = farthest_from(point(first));
    farthest_from(point(end)).0
}

/// The set with every face that shares an edge with one of it added.
fn grow(faces: &Faces, list: &[u32], member: &[Option<usize>], set: &[bool]) -> Vec<bool> {
    (0..list.len())
        .map(|i| {
            set[i]
                || faces
                    .neighbours(list[i] as usize)
                    .iter()
                    .any(|&u| member[u as usize].is_some_and(|j| set[j]))
        })
        .collect()
}

/// The set without every face that shares an edge with a face outside it.
fn shrink(faces: &Faces, list: &[u32], member: &[Option<usize>], set: &[bool]) -> Vec<bool> {
    (0..list.len())
        .map(|i| {
            set[i]
                && faces
                    .neighbours(list[i] as usize)
                    .iter()
                    .all(|&u| member[u as usize].is_some_and(|j| set[j]))
        })
        .collect()
}

/// The edge-connected region of the set with the largest area (the first of equal ones), as
/// sorted face numbers; `None` for an empty set.
fn largest_region(
    faces: &Faces,
    list: &[u32],
    member: &[Option<usize>],
    set: &[bool],
) -> Option<Vec<u32>> {
    let mut seen = vec![false; list.len()];
    let mut best: Option<(f64, Vec<u32>)> = None;
    let mut stack = Vec::new();
    for start in 0..list.len() {
        if !set[start] || seen[start] {
            continue;
        }
        seen[start] = true;
        stack.push(start);
        let mut region = Vec::new();
        let mut area = 0.0;
        while let Some(i) = stack.pop() {
            let t = list[i];
            region.push(t);
            area += faces.areas[t as usize];
            for &u in faces.neighbours(t as usize) {
                if let Some(j) = member[u as usize] {
                    if set[j] && !seen[j] {
                        seen[j] = true;
                        stack.push(j);
                    }
                }
            }
        }
        if best.as_ref().is_none_or(|(a, _)| area > *a) {
            region.sort_unstable();
            best = Some((area, region));
        }
    }
    best.map(|(_, region)| region)
}
