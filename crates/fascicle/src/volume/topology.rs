//! Face adjacency of tetrahedra and boundary extraction, by sorting faces: O(n log n).

use rayon::prelude::*;

/// Marker for "no neighbour" (a boundary face) in [`face_neighbors`].
pub const NO_NEIGHBOR: u32 = u32::MAX;

pub use crate::geom::tetrahedron::opposite_face;

#[inline]
fn sorted(f: [u32; 3]) -> [u32; 3] {
    let mut s = f;
    s.sort_unstable();
    s
}

/// A face record: sorted corners, tet, local face.
type FaceRecord = ([u32; 3], u32, u8);

/// Face records `(sorted corners, tet, local face)` in sorted order, by bucketing on the
/// smallest corner (a counting sort: O(n)) and sorting each small bucket, in parallel: the
/// same order as one comparison sort of all records, several times faster. Corner indices far
/// beyond the number of corners (a file's sparse or corrupt numbering) take that one sort
/// instead, so the buckets never outnumber the records.
fn sorted_face_records(tets: &[[u32; 4]]) -> Vec<FaceRecord> {
    let records = |(t, &tet): (usize, &[u32; 4])| {
        (0..4).map(move |i| (sorted(opposite_face(tet, i)), t as u32, i as u8))
    };
    let nodes = tets
        .par_iter()
        .flatten()
        .max()
        .map_or(0, |&m| m as usize + 1);
    if nodes > 4 * tets.len() {
        let mut rec: Vec<FaceRecord> = tets.par_iter().enumerate().flat_map_iter(records).collect();
        rec.par_sort_unstable();
        return rec;
    }
    let mut start = vec![0usize; nodes + 1];
    for (face, _, _) in tets.iter().enumerate().flat_map(records) {
        start[face[0] as usize + 1] += 1;
    }
    for v in 0..nodes {
        start[v + 1] += start[v];
    }
    let mut next = start.clone();
    let mut rec: Vec<FaceRecord> = vec![([0; 3], 0, 0); 4 * tets.len()];
    for r in tets.iter().enumerate().flat_map(records) {
        let slot = &mut next[r.0[0] as usize];
        rec[*slot] = r;
        *slot += 1;
    }
    let mut buckets = Vec::with_capacity(nodes);
    let mut rest = rec.as_mut_slice();
    for v in 0..nodes {
        let (bucket, tail) = rest.split_at_mut(start[v + 1] - start[v]);
        buckets.push(bucket);
        rest = tail;
    }
    buckets
        .into_par_iter()
        .with_min_len(1024)
        .for_each(|b| b.sort_unstable());
    rec
}

/// For every tet and local face `i` (opposite corner `i`), the tet on the other side, or
/// [`NO_NEIGHBOR`] on the boundary. A face shared by more than two tets (invalid mesh) is
/// reported as an error naming it.
pub fn face_neighbors(tets: &[[u32; 4]]) -> Result<Vec<[u32; 4]>, String> {
    let rec = sorted_face_records(tets);
    let mut nb = vec![[NO_NEIGHBOR; 4]; tets.len()];
    let mut i = 0;
    while i < rec.len() {
        let mut j = i + 1;
        while j < rec.len() && rec[j].0 == rec[i].0 {
            j += 1;
        }
        match j - i {
            1 => {}
            2 => {
                let (_, t0, f0) = rec[i];
                let (_, t1, f1) = rec[i + 1];
                nb[t0 as usize][f0 as usize] = t1;
                nb[t1 as usize][f1 as usize] = t0;
            }
            k => {
                return Err(format!(
                    "face {:?} is shared by {k} tetrahedra (at most 2 allowed)",
                    rec[i].0
                ))
            }
        }
        i = j;
    }
    Ok(nb)
}

/// The boundary faces (faces of exactly one tet), oriented outward, each with its tet, in a
/// deterministic order (by sorted corners).
pub fn boundary_faces(tets: &[[u32; 4]]) -> Vec<([u32; 3], u32)> {
    let rec = sorted_face_records(tets);
    let mut out = Vec::new();
    let mut i = 0;
    while i < rec.len() {
        let mut j = i + 1;
        while j < rec.len() && rec[j].0 == rec[i].0 {
            j += 1;
        }
        if j - i == 1 {
            let (_, t, f) = rec[i];
            out.push((opposite_face(tets[t as usize], f as usize), t));
        }
        i = j;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_tets_share_one_face() {
        // Two tets glued on face (1,2,3).
        let tets = [[0, 1, 2, 3], [4, 1, 3, 2]];
        let nb = face_neighbors(&tets).unwrap();
        assert_eq!(nb[0][0], 1);
        assert_eq!(nb[1][0], 0);
        assert_eq!(nb[0].iter().filter(|&&x| x == NO_NEIGHBOR).count(), 3);
        assert_eq!(boundary_faces(&tets).len(), 6);
    }

    /// The reference: every record, one serial comparison sort.
    fn one_sort(tets: &[[u32; 4]]) -> Vec<FaceRecord> {
        let mut records: Vec<FaceRecord> = tets
            .iter()
            .enumerate()
            .flat_map(|(t, &tet)| {
                (0..4).map(move |i| (sorted(opposite_face(tet, i)), t as u32, i as u8))
            })
            .collect();
        records.sort_unstable();
        records
    }

    #[test]
    fn bucketed_records_are_in_the_order_of_one_sort() {
        // A scrambled 4 x 4 x 4 block of cubes, five tets each, with shuffled corners.
        let mut tets = Vec::new();
        let id = |x: u32, y: u32, z: u32| (x * 31 + y * 7 + z * 13) % 125 + 3 * (x + y + z);
        for x in 0..4 {
            for y in 0..4 {
                for z in 0..4 {
                    let c = |i: u32, j: u32, k: u32| id(x + i, y + j, z + k);
                    let (a, b, d, e) = (c(0, 0, 0), c(1, 1, 0), c(1, 0, 1), c(0, 1, 1));
                    tets.push([a, b, d, e]);
                    tets.push([c(1, 0, 0), d, b, a]);
                    tets.push([e, c(0, 1, 0), a, b]);
                    tets.push([d, e, c(0, 0, 1), a]);
                    tets.push([c(1, 1, 1), b, e, d]);
                }
            }
        }
        assert_eq!(sorted_face_records(&tets), one_sort(&tets));
        assert!(sorted_face_records(&[]).is_empty());
        // Sparse corner numbers (here up to u32::MAX) take the one sort: same records.
        let sparse = [[0, 1, 2, u32::MAX], [u32::MAX, 2, 1, 7]];
        assert_eq!(sorted_face_records(&sparse), one_sort(&sparse));
    }

    #[test]
    fn three_tets_on_a_face_is_an_error() {
        let tets = [[0, 1, 2, 3], [4, 1, 3, 2], [5, 1, 3, 2]];
        assert!(face_neighbors(&tets).unwrap_err().contains("shared by 3"));
    }
}
