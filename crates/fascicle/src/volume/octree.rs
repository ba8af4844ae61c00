//! A 2:1-balanced octree of cubes over a box: the cells of the graded stuffing lattice.
//!
//! The box is a grid of `n` top cubes of size `top_size` (level 0); a cube of level `m` splits
//! into eight of level `m + 1`, down to `levels`, the finest, of size
//! `top_size / 2^levels`. A cube is addressed by its level and its integer position
//! `c` in units of its own size from the grid's `origin`. The tree is stored as the set of
//! split cubes per level, so "what is at `(m, c)`" ([`Octree::node`]) is one or two hash
//! lookups.
//!
//! Refinement marks the cubes near a triangle for splitting down to a requested level; the
//! 2:1 balance ([`Octree::balance`]) then splits further until any two leaves that share a
//! point (a face, an edge or a corner) differ by at most one level, which bounds the shapes
//! of the lattice tets between them. O(k log k) for `k` split cubes.

use std::collections::HashSet;

use foldhash::fast::FixedState;
use glam::DVec3;

use crate::error::{Error, Result};
use crate::geom::{triangle, Aabb};
use crate::options::OptionName;

/// Bits per axis in a packed cube position.
const BITS: u32 = 21;
/// The largest number of cubes per axis at the finest level (so that doubled coordinates of
/// lattice vertices fit in [`BITS`] bits too).
pub const MAX_CUBES_PER_AXIS: u64 = 1 << (BITS - 1);

type CubeSet = HashSet<u64, FixedState>;

/// A cube of the tree: its level and its position in units of its size.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Cube {
    pub level: u32,
    pub c: [u32; 3],
}

/// What the tree has at a cube position.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Node {
    /// The cube is split into eight smaller cubes.
    Split,
    /// The cube is a leaf.
    Leaf,
    /// The position lies inside a larger leaf.
    Coarser,
    /// The position is outside the grid.
    Outside,
}

/// The octree (see the module doc).
#[derive(Debug, Clone)]
pub struct Octree {
    /// The minimum corner of the grid.
    pub origin: DVec3,
    /// The size of a top (level 0) cube.
    pub top_size: f64,
    /// Top cubes along x, y, z.
    pub n: [u32; 3],
    /// The finest level.
    pub levels: u32,
    /// Per level below `levels`: the packed positions of the split cubes.
    split: Vec<CubeSet>,
}

#[inline]
fn pack(c: [u32; 3]) -> u64 {
    c[0] as u64 | (c[1] as u64) << BITS | (c[2] as u64) << (2 * BITS)
}

#[inline]
fn unpack(k: u64) -> [u32; 3] {
    let m = (1u64 << BITS) - 1;
    [
        (k & m) as u32,
        ((k >> BITS) & m) as u32,
        ((k >> (2 * BITS)) & m) as u32,
    ]
}

impl Octree {
    /// An unsplit grid of `n` top cubes of size `top_size` from `origin`, `levels` deep.
    pub fn new(origin: DVec3, top_size: f64, n: [u32; 3], levels: u32) -> Result<Self> {
        let finest = n.iter().map(|&x| (x as u64) << levels.min(40)).max();
        if levels > 20 || finest.is_none_or(|f| f >= MAX_CUBES_PER_AXIS) {
            return Err(Error::Limit(format!(
                "a graded lattice of {} x {} x {} cells refined {levels} times is too large; use \
                 a larger {} or {}",
                n[0],
                n[1],
                n[2],
                OptionName::MinCellSize,
                OptionName::CellSize
            )));
        }
        Ok(Octree {
            origin,
            top_size,
            n,
            levels,
            split: (0..levels).map(|_| CubeSet::default()).collect(),
        })
    }

    /// The edge length of a cube of `level`.
    #[inline]
    pub fn size(&self, level: u32) -> f64 {
        self.top_size / (1u64 << level) as f64
    }

    /// Cubes per axis at `level`.
    #[inline]
    pub fn cubes_per_axis(&self, level: u32) -> [u32; 3] {
        self.n.map(|x| x << level)
    }

    /// The minimum corner of a cube.
    pub fn corner(&self, cube: Cube) -> DVec3 {
        let s = self.size(cube.level);
        self.origin + s * DVec3::new(cube.c[0] as f64, cube.c[1] as f64, cube.c[2] as f64)
    }

    /// The centre of a cube.
    pub fn centre(&self, cube: Cube) -> DVec3 {
        self.corner(cube) + DVec3::splat(0.5 * self.size(cube.level))
    }

    /// What is at position `c` (possibly out of range) of `level`.
    pub fn node(&self, level: u32, c: [i64; 3]) -> Node {
        let per_axis = self.cubes_per_axis(level);
        if (0..3).any(|a| c[a] < 0 || c[a] >= per_axis[a] as i64) {
            return Node::Outside;
        }
        let c = c.map(|x| x as u32);
        if level < self.levels && self.split[level as usize].contains(&pack(c)) {
            return Node::Split;
        }
        if level == 0 || self.split[level as usize - 1].contains(&pack(c.map(|x| x >> 1))) {
            Node::Leaf
        } else {
            Node::Coarser
        }
    }

    /// Splits the cube and every ancestor of it.
    pub fn split_cube(&mut self, cube: Cube) {
        let (mut level, mut c) = (cube.level, cube.c);
        while level < self.levels && self.split[level as usize].insert(pack(c)) && level > 0 {
            level -= 1;
            c = c.map(|x| x >> 1);
        }
    }

    /// The cubes of `level` whose centre lies within half their diagonal plus `radius` of the
    /// triangle `abc`: every cube the triangle (grown by `radius`) may touch.
    pub fn cubes_near_triangle(&self, level: u32, tri: [DVec3; 3], radius: f64) -> Vec<[u32; 3]> {
        let s = self.size(level);
        let reach = 0.5 * 3f64.sqrt() * s * (1.0 + 1e-9) + radius;
        let bbox = Aabb::from_points(&tri).expanded(radius + 1e-9 * s);
        let per_axis = self.cubes_per_axis(level);
        let range = |a: usize| {
            let lo = ((bbox.min[a] - self.origin[a]) / s).floor();
            let hi = ((bbox.max[a] - self.origin[a]) / s).floor();
            let top = per_axis[a] as f64 - 1.0;
            (lo.clamp(0.0, top) as u32, hi.clamp(0.0, top) as u32)
        };
        let (rx, ry, rz) = (range(0), range(1), range(2));
        let mut out = Vec::new();
        for k in rz.0..=rz.1 {
            for j in ry.0..=ry.1 {
                for i in rx.0..=rx.1 {
                    let cube = Cube {
                        level,
                        c: [i, j, k],
                    };
                    let centre = self.centre(cube);
                    let (q, _) = triangle::closest_point(centre, tri[0], tri[1], tri[2]);
                    if (q - centre).length() <= reach {
                        out.push(cube.c);
                    }
                }
            }
        }
        out
    }

    /// The leaves whose centre lies within half their diagonal of the triangle `abc`, found by
    /// descending from the top cubes near it.
    pub fn leaves_near_triangle(&self, tri: [DVec3; 3]) -> Vec<Cube> {
        let near = |cube: Cube| {
            let centre = self.centre(cube);
            let (q, _) = triangle::closest_point(centre, tri[0], tri[1], tri[2]);
            (q - centre).length() <= 0.5 * 3f64.sqrt() * self.size(cube.level) * (1.0 + 1e-9)
        };
        let mut out = Vec::new();
        let mut stack: Vec<Cube> = self
            .cubes_near_triangle(0, tri, 0.0)
            .into_iter()
            .map(|c| Cube { level: 0, c })
            .collect();
        while let Some(cube) = stack.pop() {
            match self.node(cube.level, cube.c.map(|x| x as i64)) {
                Node::Leaf => out.push(cube),
                Node::Split => stack.extend(children(cube).filter(|&ch| near(ch))),
                Node::Coarser | Node::Outside => {}
            }
        }
        out.sort_unstable();
        out
    }

    /// The leaves whose box overlaps `query`.
    pub fn leaves_overlapping(&self, query: &Aabb) -> Vec<Cube> {
        let overlaps = |cube: Cube| {
            let lo = self.corner(cube);
            Aabb {
                min: lo,
                max: lo + DVec3::splat(self.size(cube.level)),
            }
            .overlaps(query)
        };
        let s = self.top_size;
        let range = |a: usize| {
            let lo = ((query.min[a] - self.origin[a]) / s).floor();
            let hi = ((query.max[a] - self.origin[a]) / s).floor();
            let top = self.n[a] as f64 - 1.0;
            (lo.clamp(0.0, top) as u32, hi.clamp(0.0, top) as u32)
        };
        let (rx, ry, rz) = (range(0), range(1), range(2));
        let mut stack = Vec::new();
        for k in rz.0..=rz.1 {
            for j in ry.0..=ry.1 {
                for i in rx.0..=rx.1 {
                    stack.push(Cube {
                        level: 0,
                        c: [i, j, k],
                    });
                }
            }
        }
        let mut out = Vec::new();
        while let Some(cube) = stack.pop() {
            if !overlaps(cube) {
                continue;
            }
            match self.node(cube.level, cube.c.map(|x| x as i64)) {
                Node::Leaf => out.push(cube),
                Node::Split => stack.extend(children(cube)),
                Node::Coarser | Node::Outside => {}
            }
        }
        out.sort_unstable();
        out
    }

    /// Splits cubes until every two leaves sharing a point differ by at most one level: a
    /// split cube's 26 neighbours of its level must lie in split cubes of the level above.
    /// One pass from the finest level up suffices, since splitting at one level only adds
    /// splits at coarser ones.
    pub fn balance(&mut self) {
        for level in (1..self.levels).rev() {
            let mut here: Vec<u64> = self.split[level as usize].iter().copied().collect();
            here.sort_unstable();
            for key in here {
                let c = unpack(key).map(|x| x as i64);
                for d in neighbour_offsets() {
                    let nb = [c[0] + d[0], c[1] + d[1], c[2] + d[2]];
                    let parent_level = level - 1;
                    let parent = nb.map(|x| x.div_euclid(2));
                    if self.node(parent_level, parent) == Node::Outside {
                        continue;
                    }
                    self.split_cube(Cube {
                        level: parent_level,
                        c: parent.map(|x| x as u32),
                    });
                }
            }
        }
    }

    /// Every leaf, sorted by level then position.
    pub fn leaves(&self) -> Vec<Cube> {
        let mut out = Vec::new();
        for k in 0..self.n[2] {
            for j in 0..self.n[1] {
                for i in 0..self.n[0] {
                    if self.levels == 0 || !self.split[0].contains(&pack([i, j, k])) {
                        out.push(Cube {
                            level: 0,
                            c: [i, j, k],
                        });
                    }
                }
            }
        }
        for level in 1..=self.levels {
            let mut parents: Vec<u64> = self.split[level as usize - 1].iter().copied().collect();
            parents.sort_unstable();
            for p in parents {
                let parent = Cube {
                    level: level - 1,
                    c: unpack(p),
                };
                for child in children(parent) {
                    if level == self.levels || !self.split[level as usize].contains(&pack(child.c))
                    {
                        out.push(child);
                    }
                }
            }
        }
        out.sort_unstable();
        out
    }

    /// Number of split cubes per level.
    pub fn split_counts(&self) -> Vec<usize> {
        self.split.iter().map(|s| s.len()).collect()
    }
}

/// The eight children of a cube.
pub fn children(cube: Cube) -> impl Iterator<Item = Cube> {
    (0..8u32).map(move |ch| Cube {
        level: cube.level + 1,
        c: [
            2 * cube.c[0] + (ch & 1),
            2 * cube.c[1] + ((ch >> 1) & 1),
            2 * cube.c[2] + ((ch >> 2) & 1),
        ],
    })
}

/// The 26 offsets to the cubes sharing a face, an edge or a corner.
pub fn neighbour_offsets() -> impl Iterator<Item = [i64; 3]> {
    (0..27)
        .map(|i| [i % 3 - 1, (i / 3) % 3 - 1, i / 9 - 1])
        .filter(|d| *d != [0, 0, 0])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tree(levels: u32) -> Octree {
        Octree::new(DVec3::ZERO, 8.0, [4, 3, 2], levels).unwrap()
    }

    /// Every pair of leaves that share a point differ by at most one level.
    fn assert_balanced(t: &Octree) {
        let leaves = t.leaves();
        for leaf in &leaves {
            for d in neighbour_offsets() {
                let c = leaf.c.map(|x| x as i64);
                let nb = [c[0] + d[0], c[1] + d[1], c[2] + d[2]];
                // Two levels finer than the leaf next to it: its neighbour cell split twice.
                let node = t.node(leaf.level, nb);
                if node == Node::Split {
                    let children = (0..8).map(|ch: i64| {
                        [
                            2 * nb[0] + (ch & 1),
                            2 * nb[1] + ((ch >> 1) & 1),
                            2 * nb[2] + ((ch >> 2) & 1),
                        ]
                    });
                    for child in children {
                        // Only children touching the leaf matter.
                        let touches = (0..3).all(|a| {
                            let lo = 2 * c[a];
                            child[a] >= lo - 1 && child[a] <= lo + 2
                        });
                        if touches {
                            assert_ne!(
                                t.node(leaf.level + 1, child),
                                Node::Split,
                                "leaf {leaf:?} touches a cube two levels finer"
                            );
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn leaves_tile_the_box_exactly() {
        let mut t = tree(3);
        t.split_cube(Cube {
            level: 2,
            c: [5, 5, 3],
        });
        t.split_cube(Cube {
            level: 1,
            c: [0, 0, 0],
        });
        let volume: f64 = t.leaves().iter().map(|l| t.size(l.level).powi(3)).sum();
        assert!((volume - 8f64.powi(3) * 24.0).abs() < 1e-9, "{volume}");
        // The ancestors of a split cube are split.
        assert_eq!(t.node(1, [2, 2, 1]), Node::Split);
        assert_eq!(t.node(0, [1, 1, 0]), Node::Split);
        assert_eq!(t.node(3, [10, 10, 6]), Node::Leaf);
        assert_eq!(t.node(2, [0, 0, 3]), Node::Coarser);
        assert_eq!(t.node(0, [4, 0, 0]), Node::Outside);
    }

    #[test]
    fn balance_leaves_neighbouring_leaves_within_one_level() {
        let mut t = tree(4);
        t.split_cube(Cube {
            level: 3,
            c: [13, 9, 7],
        });
        let before = t.leaves().len();
        t.balance();
        assert!(t.leaves().len() > before);
        assert_balanced(&t);
        let volume: f64 = t.leaves().iter().map(|l| t.size(l.level).powi(3)).sum();
        assert!((volume - 8f64.powi(3) * 24.0).abs() < 1e-9);
    }

    #[test]
    fn cubes_near_a_triangle_cover_it() {
        let t = tree(2);
        let tri = [
            DVec3::new(1.0, 1.0, 1.0),
            DVec3::new(20.0, 3.0, 2.0),
            DVec3::new(5.0, 18.0, 9.0),
        ];
        let near = t.cubes_near_triangle(2, tri, 0.0);
        // Every sample point of the triangle lies in one of the cubes.
        for u in 0..=10 {
            for v in 0..=(10 - u) {
                let p = tri[0]
                    + (tri[1] - tri[0]) * (u as f64 / 10.0)
                    + (tri[2] - tri[0]) * (v as f64 / 10.0);
                let c = ((p - t.origin) / t.size(2)).floor();
                let c = [c.x as u32, c.y as u32, c.z as u32];
                assert!(near.contains(&c), "{p} in {c:?}");
            }
        }
        let grown = t.cubes_near_triangle(2, tri, 3.0);
        assert!(grown.len() > near.len());
    }

    #[test]
    fn oversized_trees_are_refused() {
        assert!(matches!(
            Octree::new(DVec3::ZERO, 1.0, [3000, 10, 10], 10),
            Err(Error::Limit(_))
        ));
    }
}
