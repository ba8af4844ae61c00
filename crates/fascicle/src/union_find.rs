//! Disjoint sets (union-find) over `0..n`, the one implementation every stage uses: surface
//! components, pinched fans, tet-mesh components, the stuffing's holes and fans.
//!
//! Path halving and "the smaller index becomes the root" (Tarjan & van Leeuwen 1984): O(α(n))
//! amortised per operation, and the root of every set is its smallest element, so the result
//! does not depend on the order of the unions.

/// Disjoint sets over `0..n`; the root of a set is its smallest element.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct UnionFind {
    parent: Vec<u32>,
}

impl UnionFind {
    /// `n` singleton sets.
    pub fn new(n: usize) -> Self {
        UnionFind {
            parent: (0..n as u32).collect(),
        }
    }

    /// Number of elements.
    pub fn len(&self) -> usize {
        self.parent.len()
    }

    /// True when there are no elements.
    pub fn is_empty(&self) -> bool {
        self.parent.is_empty()
    }

    /// The root (smallest element) of the set of `x`.
    pub fn find(&mut self, mut x: u32) -> u32 {
        while self.parent[x as usize] != x {
            let grand = self.parent[self.parent[x as usize] as usize];
            self.parent[x as usize] = grand;
            x = grand;
        }
        x
    }

    /// Joins the sets of `a` and `b`.
    pub fn union(&mut self, a: u32, b: u32) {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra != rb {
            let (lo, hi) = (ra.min(rb), ra.max(rb));
            self.parent[hi as usize] = lo;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_root_of_a_set_is_its_smallest_element_whatever_the_order() {
        let mut a = UnionFind::new(6);
        for (x, y) in [(5, 3), (3, 4), (1, 2)] {
            a.union(x, y);
        }
        let mut b = UnionFind::new(6);
        for (x, y) in [(2, 1), (4, 5), (4, 3)] {
            b.union(x, y);
        }
        let roots = |u: &mut UnionFind| (0..6).map(|x| u.find(x)).collect::<Vec<_>>();
        assert_eq!(roots(&mut a), vec![0, 1, 1, 3, 3, 3]);
        assert_eq!(roots(&mut a), roots(&mut b));
    }
}
