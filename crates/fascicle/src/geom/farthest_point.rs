//! Farthest-point selection of well-spread points (the tubes' and the picture's choice of
//! well-spread fascicles, by their seeds).
//!
//! Greedy farthest-point sampling (Gonzalez 1985, a 2-approximation of the k-centre problem)
//! over one representative point per line, the seed: the first pick is the seed nearest to
//! the centroid of all seeds, each next pick the seed farthest from every pick so far. Ties go
//! to the lower index, so the choice is deterministic. O(n k).

use glam::DVec3;

/// Indices (into `seeds`) of `k` well-spread points, in the order picked; all indices when
/// `k >= seeds.len()`.
pub fn farthest_point_selection(seeds: &[DVec3], k: usize) -> Vec<usize> {
    if k >= seeds.len() {
        return (0..seeds.len()).collect();
    }
    if k == 0 {
        return Vec::new();
    }
    let centroid = seeds.iter().fold(DVec3::ZERO, |s, &p| s + p) / seeds.len() as f64;
    let first = argmax(seeds.iter().map(|p| -p.distance_squared(centroid)));
    let mut picked = vec![first];
    let mut nearest: Vec<f64> = seeds
        .iter()
        .map(|p| p.distance_squared(seeds[first]))
        .collect();
    while picked.len() < k {
        let next = argmax(nearest.iter().copied());
        picked.push(next);
        let q = seeds[next];
        for (d, p) in nearest.iter_mut().zip(seeds) {
            *d = d.min(p.distance_squared(q));
        }
    }
    picked
}

/// Index of the largest value, the first one on ties (NaN never wins).
fn argmax(values: impl Iterator<Item = f64>) -> usize {
    let mut best = (0, f64::NEG_INFINITY);
    for (i, v) in values.enumerate() {
        if v > best.1 {
            best = (i, v);
        }
    }
    best.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn picks_are_spread_and_deterministic() {
        // A 10 x 10 grid: 4 picks are the 4 corners after the centre-most point.
        let seeds: Vec<DVec3> = (0..100)
            .map(|i| DVec3::new((i % 10) as f64, (i / 10) as f64, 0.0))
            .collect();
        let p = farthest_point_selection(&seeds, 5);
        assert_eq!(p.len(), 5);
        let mut corners = p[1..].to_vec();
        corners.sort_unstable();
        assert_eq!(corners, vec![0, 9, 90, 99]);
        assert_eq!(p, farthest_point_selection(&seeds, 5));
        // 25 picks out of the grid are spread like a 5 x 5 subgrid (spacing 9/4).
        let p = farthest_point_selection(&seeds, 25);
        let min_d = |idx: &[usize]| {
            let mut m = f64::INFINITY;
            for (a, &i) in idx.iter().enumerate() {
                for &j in &idx[a + 1..] {
                    m = m.min(seeds[i].distance(seeds[j]));
                }
            }
            m
        };
        assert!(min_d(&p) >= 2.0, "{}", min_d(&p));
        let mut unique = p.clone();
        unique.sort_unstable();
        unique.dedup();
        assert_eq!(unique.len(), 25);
        assert_eq!(farthest_point_selection(&seeds, 500).len(), 100);
        assert!(farthest_point_selection(&seeds, 0).is_empty());
    }
}
