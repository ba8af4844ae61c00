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

/// Face records `(sorted corners, tet, local face)` sorted by corners, in parallel.
fn sorted_face_records(tets: &[[u32; 4]]) -> Vec<([u32; 3], u32, u8)> {
    let mut rec: Vec<([u32; 3], u32, u8)> = tets
        .par_iter()
        .enumerate()
        .flat_map_iter(|(t, &tet)| {
            (0..4).map(move |i| (sorted(opposite_face(tet, i)), t as u32, i as u8))
        })
        .collect();
    rec.par_sort_unstable();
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

    #[test]
    fn three_tets_on_a_face_is_an_error() {
        let tets = [[0, 1, 2, 3], [4, 1, 3, 2], [5, 1, 3, 2]];
        assert!(face_neighbors(&tets).unwrap_err().contains("shared by 3"));
    }
}
