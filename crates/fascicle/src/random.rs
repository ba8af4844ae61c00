//! Deterministic pseudo-random and low-discrepancy numbers for seeding and sampling.
//!
//! [`SplitMix64`] (Steele, Lea & Flood, "Fast splittable pseudorandom number generators",
//! OOPSLA 2014) is a 64-bit generator with a one-multiply-two-xorshift output function; its
//! finalizer [`mix64`] also hashes `(stream, index)` pairs, so sample `i` of a sequence can be
//! drawn independently of every other sample: the same numbers for any thread count and any
//! evaluation order. The additive recurrences [`kronecker`] (the R-sequences of Roberts 2018,
//! built on the golden ratio and the plastic number) give well-spread coordinates per index.

/// The SplitMix64 generator: a 64-bit state advanced by the golden-ratio increment.
#[derive(Debug, Clone)]
pub struct SplitMix64 {
    state: u64,
}

const GOLDEN_GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;

/// The SplitMix64 output function (Stafford's "Mix13" finalizer): a bijective hash of 64 bits.
#[inline]
pub fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

impl SplitMix64 {
    /// A generator started from `seed`.
    pub fn new(seed: u64) -> Self {
        SplitMix64 { state: seed }
    }

    /// The next 64 random bits.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(GOLDEN_GAMMA);
        mix64(self.state)
    }

    /// A uniform number in the open interval (0, 1), 53 bits of precision.
    #[inline]
    pub fn next_open01(&mut self) -> f64 {
        open01(self.next_u64())
    }

    /// A uniform number in `[0, 1)` with 53 random bits.
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// A uniform number in `[-1, 1)`.
    pub fn next_signed(&mut self) -> f64 {
        2.0 * self.next_f64() - 1.0
    }

    /// A uniform integer in `0..n` (`n > 0`), without modulo bias (Lemire's multiply-shift with
    /// rejection). Returns 0 for `n == 0`.
    pub fn below(&mut self, n: u64) -> u64 {
        if n == 0 {
            return 0;
        }
        let threshold = n.wrapping_neg() % n;
        loop {
            let m = (self.next_u64() as u128) * (n as u128);
            if (m as u64) >= threshold {
                return (m >> 64) as u64;
            }
        }
    }

    /// Shuffles `items` in place (Fisher–Yates).
    pub fn shuffle<T>(&mut self, items: &mut [T]) {
        for i in (1..items.len()).rev() {
            let j = self.below(i as u64 + 1) as usize;
            items.swap(i, j);
        }
    }
}

/// Maps 64 random bits to a uniform number in the open interval (0, 1).
#[inline]
pub fn open01(bits: u64) -> f64 {
    ((bits >> 11) as f64 + 0.5) * (1.0 / (1u64 << 53) as f64)
}

/// A uniform number in (0, 1) for sample `index` of the independent stream `stream`:
/// a hash, so any sample can be drawn alone, in any order, on any thread.
#[inline]
pub fn hashed_open01(stream: u64, index: u64) -> f64 {
    let key = mix64(stream ^ mix64(index.wrapping_mul(GOLDEN_GAMMA).wrapping_add(1)));
    open01(key)
}

/// The increments of the R-sequences in 64-bit fixed point: `1/φ` (golden ratio) in one
/// dimension; `(1/ρ, 1/ρ²)` with the plastic number ρ in two.
const R_FIXED: [u64; 3] = [
    0x9E37_79B9_7F4A_7C15,
    0xC13F_A9A9_02A6_328F,
    0x91E1_0DA5_C79E_7B1C,
];

/// Coordinate `dim` (0, 1 or 2) of the low-discrepancy additive recurrence at `index`, in
/// (0, 1): dimension 0 is the golden-ratio sequence, dimensions 1 and 2 the two-dimensional
/// R-sequence. Consecutive indices are spread evenly (a rank-1 lattice), which stratifies the
/// second and third coordinate of samples whose first coordinate is already stratified.
/// Computed in exact fixed point (`index * alpha mod 1`), so large indices keep all bits.
#[inline]
pub fn kronecker(index: u64, dim: usize) -> f64 {
    let alpha = R_FIXED[dim.min(2)];
    let frac = index.wrapping_mul(alpha).wrapping_add(1 << 63);
    open01(frac)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix_matches_reference_values() {
        // First outputs of SplitMix64 seeded with 0 (the reference C implementation).
        let mut g = SplitMix64::new(0);
        assert_eq!(g.next_u64(), 0xE220_A839_7B1D_CDAF);
        assert_eq!(g.next_u64(), 0x6E78_9E6A_A1B9_65F4);
        assert_eq!(g.next_u64(), 0x06C4_5D18_8009_454F);
    }

    #[test]
    fn uniform_numbers_have_mean_one_half_and_stay_open() {
        let mut g = SplitMix64::new(42);
        let n = 100_000;
        let mut sum = 0.0;
        for _ in 0..n {
            let x = g.next_open01();
            assert!(x > 0.0 && x < 1.0);
            sum += x;
        }
        assert!((sum / n as f64 - 0.5).abs() < 0.005);
        let h: Vec<f64> = (0..1000).map(|i| hashed_open01(7, i)).collect();
        assert!(h.iter().all(|&x| x > 0.0 && x < 1.0));
        assert_ne!(hashed_open01(7, 3), hashed_open01(8, 3));
    }

    #[test]
    fn kronecker_sequence_fills_every_bin() {
        // 1000 consecutive points of each dimension put 10 +- 2 points in each of 100 bins.
        for dim in 0..3 {
            let mut bins = [0usize; 100];
            for i in 0..1000u64 {
                bins[(kronecker(i, dim) * 100.0) as usize] += 1;
            }
            assert!(
                bins.iter().all(|&b| (8..=12).contains(&b)),
                "{dim}: {bins:?}"
            );
        }
        let big = kronecker(u64::MAX / 3, 1);
        assert!(big > 0.0 && big < 1.0);
    }

    #[test]
    fn sequence_is_fixed_by_the_seed() {
        // Reference values of SplitMix64 for seed 0 (Vigna's splitmix64.c).
        let mut r = SplitMix64::new(0);
        assert_eq!(r.next_u64(), 0xE220_A839_7B1D_CDAF);
        assert_eq!(r.next_u64(), 0x6E78_9E6A_A1B9_65F4);
        let mut a = SplitMix64::new(7);
        let mut b = SplitMix64::new(7);
        let mut c = SplitMix64::new(8);
        let xs: Vec<u64> = (0..10).map(|_| a.next_u64()).collect();
        let ys: Vec<u64> = (0..10).map(|_| b.next_u64()).collect();
        let zs: Vec<u64> = (0..10).map(|_| c.next_u64()).collect();
        assert_eq!(xs, ys);
        assert_ne!(xs, zs);
    }

    #[test]
    fn ranges_are_respected_and_roughly_uniform() {
        let mut r = SplitMix64::new(42);
        let mut counts = [0usize; 5];
        for _ in 0..50_000 {
            let k = r.below(5) as usize;
            counts[k] += 1;
            let x = r.next_f64();
            assert!((0.0..1.0).contains(&x));
        }
        assert!(
            counts.iter().all(|&c| (9_000..11_000).contains(&c)),
            "{counts:?}"
        );
        let mut v: Vec<u32> = (0..100).collect();
        r.shuffle(&mut v);
        let mut sorted = v.clone();
        sorted.sort_unstable();
        assert_eq!(sorted, (0..100).collect::<Vec<_>>());
        assert_ne!(v, sorted);
    }
}
