//! The boundary of the stuffed tets: the faces on the surface that one tet has, and the
//! removal of tets that make it non-manifold (tets touching along an edge only).

use super::*;
use crate::geom::edges::edges_not_in_two_faces;

/// Boundary faces: faces of output tets whose three nodes lie on the surface (zero lattice
/// vertices or cut points) and that no second tet shares, oriented outward.
pub(super) fn boundary_faces(tets: &[[u32; 4]], state: &[i8], nv: u32) -> Vec<[u32; 3]> {
    let on_surface = |n: u32| n >= nv || state[n as usize] == ZERO;
    let mut candidates: Vec<([u32; 3], [u32; 3])> = tets
        .par_iter()
        .with_min_len(4096)
        .flat_map_iter(|&t| {
            (0..4).filter_map(move |i| {
                let f = crate::volume::topology::opposite_face(t, i);
                if f.iter().all(|&n| on_surface(n)) {
                    let mut key = f;
                    key.sort_unstable();
                    Some((key, f))
                } else {
                    None
                }
            })
        })
        .collect();
    candidates.par_sort_unstable();
    let mut faces = Vec::new();
    let mut i = 0;
    while i < candidates.len() {
        let mut j = i + 1;
        while j < candidates.len() && candidates[j].0 == candidates[i].0 {
            j += 1;
        }
        if j - i == 1 {
            faces.push(candidates[i].1);
        }
        i = j;
    }
    faces
}

/// Where tets meet along an edge only (the boundary has four or more faces at that edge), keeps
/// the largest fan of face-connected tets around the edge and removes the others, until every
/// boundary edge has two faces (at most 8 rounds). Returns the number of removed tets. Runs
/// only on meshes with such edges: O(n log n) per round then, O(f log f) otherwise.
pub(super) fn make_boundary_manifold(tets: &mut Vec<[u32; 4]>, faces: &mut Vec<[u32; 3]>) -> usize {
    let mut removed = 0;
    for _ in 0..8 {
        let bad = edges_not_in_two_faces(faces);
        if bad.is_empty() {
            break;
        }
        // (edge, tet) for every tet holding a bad edge.
        let mut incident: Vec<((u32, u32), u32)> = tets
            .par_iter()
            .enumerate()
            .flat_map_iter(|(ti, t)| {
                let t = *t;
                let bad = &bad;
                [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)]
                    .into_iter()
                    .filter_map(move |(i, j)| {
                        let e = (t[i].min(t[j]), t[i].max(t[j]));
                        bad.binary_search(&e).is_ok().then_some((e, ti as u32))
                    })
            })
            .collect();
        incident.sort_unstable();
        let mut drop = vec![false; tets.len()];
        let mut i = 0;
        while i < incident.len() {
            let mut j = i + 1;
            while j < incident.len() && incident[j].0 == incident[i].0 {
                j += 1;
            }
            let around: Vec<u32> = incident[i..j].iter().map(|x| x.1).collect();
            for t in smaller_fans(tets, &around) {
                drop[t as usize] = true;
            }
            i = j;
        }
        let before = tets.len();
        let mut k = 0;
        tets.retain(|_| {
            k += 1;
            !drop[k - 1]
        });
        removed += before - tets.len();
        *faces = crate::volume::topology::boundary_faces(tets)
            .into_iter()
            .map(|(f, _)| f)
            .collect();
    }
    removed
}

/// The tets of `around` (all holding one edge) outside its largest face-connected fan.
pub(super) fn smaller_fans(tets: &[[u32; 4]], around: &[u32]) -> Vec<u32> {
    let n = around.len();
    let mut fans = UnionFind::new(n);
    for a in 0..n {
        for b in a + 1..n {
            let (ta, tb) = (tets[around[a] as usize], tets[around[b] as usize]);
            let shared = ta.iter().filter(|v| tb.contains(v)).count();
            if shared == 3 {
                fans.union(a as u32, b as u32);
            }
        }
    }
    let roots: Vec<usize> = (0..n).map(|i| fans.find(i as u32) as usize).collect();
    let size = |r: usize| roots.iter().filter(|&&x| x == r).count();
    let best = (0..n)
        .filter(|&i| roots[i] == i)
        .max_by(|&a, &b| size(a).cmp(&size(b)).then(b.cmp(&a)))
        .unwrap_or(0);
    (0..n)
        .filter(|&i| roots[i] != best)
        .map(|i| around[i])
        .collect()
}
