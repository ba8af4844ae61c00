//! Stratified sampling of weighted elements (triangles by area or flux, tets by volume) with an
//! exact sample count.
//!
//! The elements are laid end to end along a space-filling order (see [`super::hilbert`]), each
//! occupying an interval as long as its weight; sample `i` of `n` sits at `(i + ξ_i) W / n` of
//! the total weight `W`, with a jitter `ξ_i` in (0, 1) (jittered stratification: exactly one
//! sample per stratum of weight `W / n`, so every element gets its expected count within less
//! than two, and a run of elements too). Inside an element, the position within its interval (the residual) and a
//! low-discrepancy coordinate per sample index are mapped area- (volume-) preservingly onto the
//! simplex, so the samples of one element form a lattice rather than a random cloud. Along the
//! Hilbert order neighbouring strata are neighbouring in space: the result is evenly spread,
//! close to blue noise, at O(n + m) cost for `n` samples over `m` elements.

use glam::DVec3;

use crate::random::{hashed_open01, kronecker};

/// One sample of a stratified allocation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Allocated {
    /// The element (an index into the weights) the sample falls in.
    pub element: u32,
    /// Where inside the element's share of the weight the sample falls, in [0, 1).
    pub residual: f64,
}

/// Allocates exactly `n` samples over elements with non-negative `weights` laid out in `order`
/// (a permutation of some or all element indices), jittered by the hash stream `stream`.
/// Returns the samples in order of increasing cumulative weight. Elements of zero weight get no
/// sample. Returns an empty list when `n` is 0 or the total weight is not positive.
/// O(n + m), deterministic.
pub fn stratified_allocation(
    weights: &[f64],
    order: &[u32],
    n: usize,
    stream: u64,
) -> Vec<Allocated> {
    let mut cumulative = Vec::with_capacity(order.len());
    let mut total = 0.0;
    for &e in order {
        let w = weights.get(e as usize).copied().unwrap_or(0.0);
        if w.is_finite() && w > 0.0 {
            total += w;
        }
        cumulative.push(total);
    }
    if n == 0 || total.is_nan() || total <= 0.0 || !total.is_finite() {
        return Vec::new();
    }
    let mut out = Vec::with_capacity(n);
    let mut k = 0usize;
    for i in 0..n {
        let xi = hashed_open01(stream, i as u64);
        let t = ((i as f64 + xi) / n as f64) * total;
        while k + 1 < cumulative.len() && cumulative[k] <= t {
            k += 1;
        }
        // Skip trailing zero-weight elements that rounding could land on.
        while k > 0 && cumulative[k] == cumulative[k - 1] {
            k -= 1;
        }
        let start = if k == 0 { 0.0 } else { cumulative[k - 1] };
        let w = cumulative[k] - start;
        let residual = if w > 0.0 {
            ((t - start) / w).clamp(0.0, 1.0 - f64::EPSILON)
        } else {
            0.5
        };
        out.push(Allocated {
            element: order[k],
            residual,
        });
    }
    out
}

/// A point of triangle `abc` from two coordinates in [0, 1): the square-root warp (Shirley),
/// which maps the unit square onto the triangle preserving area, so uniform (stratified)
/// coordinates give uniform (stratified) points.
#[inline]
pub fn point_in_triangle(a: DVec3, b: DVec3, c: DVec3, r: f64, v: f64) -> DVec3 {
    let s = r.sqrt();
    a * (1.0 - s) + b * (s * (1.0 - v)) + c * (s * v)
}

/// A point of the tet with corners `p` from three coordinates in [0, 1): the folding map of
/// Rocchini & Cignoni, "Generating random points in a tetrahedron" (JGT 2000), which folds the
/// unit cube onto the tet preserving volume.
pub fn point_in_tet(p: [DVec3; 4], s: f64, t: f64, u: f64) -> DVec3 {
    let (mut s, mut t, mut u) = (s, t, u);
    if s + t > 1.0 {
        s = 1.0 - s;
        t = 1.0 - t;
    }
    if t + u > 1.0 {
        let tmp = u;
        u = 1.0 - s - t;
        t = 1.0 - tmp;
    } else if s + t + u > 1.0 {
        let tmp = u;
        u = s + t + u - 1.0;
        s = 1.0 - t - tmp;
    }
    let a = 1.0 - s - t - u;
    p[0] * a + p[1] * s + p[2] * t + p[3] * u
}

/// The two in-element coordinates of sample `index` (its residual and a low-discrepancy
/// coordinate) for a triangle.
#[inline]
pub fn triangle_coordinates(sample: &Allocated, index: u64) -> (f64, f64) {
    (sample.residual, kronecker(index, 0))
}

/// The three in-element coordinates of sample `index` for a tet.
#[inline]
pub fn tet_coordinates(sample: &Allocated, index: u64) -> (f64, f64, f64) {
    (sample.residual, kronecker(index, 1), kronecker(index, 2))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn allocation_gives_exact_count_and_proportional_shares() {
        let weights = [1.0, 0.0, 3.0, 2.0, 4.0];
        let order = [4, 0, 1, 3, 2];
        let n = 1000;
        let s = stratified_allocation(&weights, &order, n, 9);
        assert_eq!(s.len(), n);
        let mut counts = [0usize; 5];
        for a in &s {
            counts[a.element as usize] += 1;
            assert!((0.0..1.0).contains(&a.residual));
        }
        // Jittered stratification: each count is within 2 of its expectation.
        for (c, w) in counts.iter().zip(weights) {
            let expected = w / 10.0 * n as f64;
            assert!((*c as f64 - expected).abs() < 2.0, "{counts:?}");
        }
        assert_eq!(counts[1], 0);
        assert!(stratified_allocation(&weights, &order, 0, 9).is_empty());
        assert!(stratified_allocation(&[0.0, 0.0], &[0, 1], 5, 9).is_empty());
        assert!(stratified_allocation(&[f64::NAN], &[0], 5, 9).is_empty());
    }

    #[test]
    fn triangle_warp_is_area_uniform() {
        let (a, b, c) = (
            DVec3::ZERO,
            DVec3::new(2.0, 0.0, 0.0),
            DVec3::new(0.0, 1.0, 0.0),
        );
        let n = 4000;
        let mut left = 0;
        for i in 0..n {
            let p = point_in_triangle(a, b, c, (i as f64 + 0.5) / n as f64, kronecker(i, 0));
            assert!(p.x >= 0.0 && p.y >= 0.0 && p.x / 2.0 + p.y <= 1.0 + 1e-12);
            if p.x < 1.0 {
                left += 1;
            }
        }
        // x < 1 covers 3/4 of the triangle's area.
        assert!((left as f64 / n as f64 - 0.75).abs() < 0.01, "{left}");
    }

    #[test]
    fn tet_warp_is_volume_uniform() {
        let p = [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z];
        let n = 8000u64;
        let mut near = 0;
        for i in 0..n {
            let q = point_in_tet(
                p,
                (i as f64 + 0.5) / n as f64,
                kronecker(i, 1),
                kronecker(i, 2),
            );
            assert!(q.min_element() >= -1e-12 && q.x + q.y + q.z <= 1.0 + 1e-12);
            if q.x + q.y + q.z < 0.5 {
                near += 1;
            }
        }
        // The corner tet x + y + z < 1/2 holds 1/8 of the volume.
        assert!((near as f64 / n as f64 - 0.125).abs() < 0.01, "{near}");
    }
}
