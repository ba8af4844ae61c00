//! Three-dimensional Hilbert-curve keys, for ordering faces and tets so that runs of the order
//! are compact in space (stratified sampling along the order then spreads samples evenly).
//!
//! Skilling, "Programming the Hilbert curve", AIP Conference Proceedings 707 (2004): the
//! coordinates are transformed in place to the "transposed" Hilbert index and the bits
//! interleaved. O(bits) per key.

use glam::DVec3;
use rayon::prelude::*;

use crate::geom::Aabb;

/// Bits per axis of a key (3 x 21 = 63 bits).
pub const BITS: u32 = 21;

/// The Hilbert index of integer coordinates `x` (each below `2^BITS`).
pub fn hilbert_index(mut x: [u32; 3]) -> u64 {
    let m = 1u32 << (BITS - 1);
    // Inverse undo of the excess work.
    let mut q = m;
    while q > 1 {
        let p = q - 1;
        for i in 0..3 {
            if x[i] & q != 0 {
                x[0] ^= p;
            } else {
                let t = (x[0] ^ x[i]) & p;
                x[0] ^= t;
                x[i] ^= t;
            }
        }
        q >>= 1;
    }
    // Gray encode.
    for i in 1..3 {
        x[i] ^= x[i - 1];
    }
    let mut t = 0;
    let mut q = m;
    while q > 1 {
        if x[2] & q != 0 {
            t ^= q - 1;
        }
        q >>= 1;
    }
    for v in &mut x {
        *v ^= t;
    }
    // Interleave the transposed bits, most significant first.
    let mut key = 0u64;
    for b in (0..BITS).rev() {
        for v in &x {
            key = (key << 1) | ((v >> b) & 1) as u64;
        }
    }
    key
}

/// The Hilbert key of point `p` quantised in the box `bounds` (points outside are clamped).
pub fn hilbert_key(p: DVec3, bounds: &Aabb) -> u64 {
    let ext = bounds.extent().max(DVec3::splat(f64::MIN_POSITIVE));
    let scale = ((1u64 << BITS) - 1) as f64;
    let q = ((p - bounds.min) / ext).clamp(DVec3::ZERO, DVec3::ONE) * scale;
    hilbert_index([q.x as u32, q.y as u32, q.z as u32])
}

/// Indices `0..points.len()` sorted along the Hilbert curve through their bounding box, ties
/// broken by index: a deterministic, spatially coherent order. O(n log n).
pub fn hilbert_order(points: &[DVec3]) -> Vec<u32> {
    let bounds = Aabb::from_points(points);
    let mut keyed: Vec<(u64, u32)> = points
        .par_iter()
        .enumerate()
        .map(|(i, &p)| (hilbert_key(p, &bounds), i as u32))
        .collect();
    // The pairs are distinct, so any sort gives the one order.
    keyed.par_sort_unstable();
    keyed.into_par_iter().map(|(_, i)| i).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn consecutive_hilbert_cells_are_face_neighbours() {
        // Visit an 8x8x8 grid of cell centres in key order: each step moves to an adjacent cell.
        let n = 8;
        let mut pts = Vec::new();
        for k in 0..n {
            for j in 0..n {
                for i in 0..n {
                    pts.push(DVec3::new(i as f64, j as f64, k as f64) + 0.5);
                }
            }
        }
        let bounds = Aabb::from_points(&[DVec3::ZERO, DVec3::splat(n as f64)]);
        let mut keyed: Vec<(u64, DVec3)> =
            pts.iter().map(|&p| (hilbert_key(p, &bounds), p)).collect();
        keyed.sort_by_key(|k| k.0);
        for w in keyed.windows(2) {
            assert_ne!(w[0].0, w[1].0);
            let d = (w[1].1 - w[0].1).abs();
            assert!(
                (d.x + d.y + d.z - 1.0).abs() < 1e-12,
                "{:?} -> {:?}",
                w[0].1,
                w[1].1
            );
        }
    }

    #[test]
    fn hilbert_order_is_a_permutation() {
        let pts: Vec<DVec3> = (0..100)
            .map(|i| DVec3::new((i * 37 % 100) as f64, (i * 11 % 7) as f64, 0.0))
            .collect();
        let mut order = hilbert_order(&pts);
        order.sort_unstable();
        assert_eq!(order, (0..100).collect::<Vec<u32>>());
        assert!(hilbert_order(&[]).is_empty());
    }
}
