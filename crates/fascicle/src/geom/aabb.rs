//! Axis-aligned bounding boxes.

use glam::DVec3;

/// An axis-aligned box; `empty()` has `min > max` so that any union with it is the other box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aabb {
    pub min: DVec3,
    pub max: DVec3,
}

impl Aabb {
    /// The eight corners: corner `i` takes `max` on x when bit 0 of `i` is set, on y for bit 1,
    /// on z for bit 2.
    pub fn corners(&self) -> [DVec3; 8] {
        std::array::from_fn(|i| {
            let pick = |bit: usize, lo: f64, hi: f64| if i & bit == 0 { lo } else { hi };
            DVec3::new(
                pick(1, self.min.x, self.max.x),
                pick(2, self.min.y, self.max.y),
                pick(4, self.min.z, self.max.z),
            )
        })
    }

    /// The empty box, neutral for [`Aabb::union`].
    pub fn empty() -> Self {
        Aabb {
            min: DVec3::splat(f64::INFINITY),
            max: DVec3::splat(f64::NEG_INFINITY),
        }
    }

    /// The smallest box containing every point (empty for no points).
    pub fn from_points<'a>(points: impl IntoIterator<Item = &'a DVec3>) -> Self {
        points
            .into_iter()
            .fold(Self::empty(), |b, p| b.include_point(*p))
    }

    /// True when the box holds no point.
    pub fn is_empty(&self) -> bool {
        self.min.x > self.max.x || self.min.y > self.max.y || self.min.z > self.max.z
    }

    /// This box grown to contain `p`.
    pub fn include_point(self, p: DVec3) -> Self {
        Aabb {
            min: self.min.min(p),
            max: self.max.max(p),
        }
    }

    /// The smallest box containing both.
    pub fn union(self, other: Aabb) -> Self {
        Aabb {
            min: self.min.min(other.min),
            max: self.max.max(other.max),
        }
    }

    /// The parameter interval `[t0, t1]` (clipped to `[0, max_t]`) over which the ray
    /// `origin + t dir` lies in the box, or `None` when it misses (slab test).
    pub fn ray_interval(&self, origin: DVec3, inv_dir: DVec3, max_t: f64) -> Option<(f64, f64)> {
        let (mut t0, mut t1) = (0.0f64, max_t);
        for a in 0..3 {
            let (lo, hi) = (
                (self.min[a] - origin[a]) * inv_dir[a],
                (self.max[a] - origin[a]) * inv_dir[a],
            );
            // NaN: a zero direction component with the origin on the slab's plane, so the
            // ray runs in the (closed) slab: the slab keeps the interval.
            if lo.is_nan() || hi.is_nan() {
                continue;
            }
            let (lo, hi) = if lo <= hi { (lo, hi) } else { (hi, lo) };
            if lo > t0 {
                t0 = lo;
            }
            if hi < t1 {
                t1 = hi;
            }
            if t0 > t1 {
                return None;
            }
        }
        Some((t0, t1))
    }

    /// Edge lengths (zero vector for an empty box).
    pub fn extent(&self) -> DVec3 {
        if self.is_empty() {
            DVec3::ZERO
        } else {
            self.max - self.min
        }
    }

    /// Centre of the box.
    pub fn center(&self) -> DVec3 {
        0.5 * (self.min + self.max)
    }

    /// Length of the diagonal.
    pub fn diagonal(&self) -> f64 {
        self.extent().length()
    }

    /// The box grown by `margin` on every side.
    pub fn expanded(&self, margin: f64) -> Self {
        Aabb {
            min: self.min - DVec3::splat(margin),
            max: self.max + DVec3::splat(margin),
        }
    }

    /// True when the boxes share at least one point.
    pub fn overlaps(&self, other: &Aabb) -> bool {
        self.min.x <= other.max.x
            && other.min.x <= self.max.x
            && self.min.y <= other.max.y
            && other.min.y <= self.max.y
            && self.min.z <= other.max.z
            && other.min.z <= self.max.z
    }

    /// True when `p` lies in the closed box.
    pub fn contains(&self, p: DVec3) -> bool {
        p.cmpge(self.min).all() && p.cmple(self.max).all()
    }

    /// Squared distance from `p` to the box (0 inside).
    pub fn distance_squared(&self, p: DVec3) -> f64 {
        let d = (self.min - p).max(p - self.max).max(DVec3::ZERO);
        d.length_squared()
    }

    /// Index (0, 1, 2) of the longest axis.
    pub fn longest_axis(&self) -> usize {
        let e = self.extent();
        if e.x >= e.y && e.x >= e.z {
            0
        } else if e.y >= e.z {
            1
        } else {
            2
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_eight_corners_are_distinct_and_bound_the_box() {
        let b = Aabb::from_points(&[DVec3::new(-1.0, 2.0, 3.0), DVec3::new(4.0, 5.0, 9.0)]);
        let c = b.corners();
        assert_eq!(c[0], b.min);
        assert_eq!(c[7], b.max);
        assert_eq!(c[5], DVec3::new(4.0, 2.0, 9.0));
        for i in 0..8 {
            assert!((i + 1..8).all(|j| c[i] != c[j]));
        }
        assert_eq!(Aabb::from_points(&c), b);
    }

    #[test]
    fn union_with_empty_is_identity() {
        let b = Aabb::from_points(&[DVec3::ZERO, DVec3::ONE]);
        assert_eq!(Aabb::empty().union(b), b);
        assert!(Aabb::empty().is_empty());
    }

    #[test]
    fn distance_to_box() {
        let b = Aabb::from_points(&[DVec3::ZERO, DVec3::ONE]);
        assert_eq!(b.distance_squared(DVec3::new(0.5, 0.5, 0.5)), 0.0);
        assert!((b.distance_squared(DVec3::new(2.0, 0.5, 3.0)) - 5.0).abs() < 1e-12);
        assert_eq!(b.longest_axis(), 0);
    }

    #[test]
    fn a_ray_along_a_face_of_the_box_meets_it() {
        // Direction 0 in y with the origin on the plane y = 0 (min) or y = 1 (max): the
        // products 0 * inf are NaN and must not close the interval.
        let b = Aabb::from_points(&[DVec3::ZERO, DVec3::ONE]);
        let dir = DVec3::new(1.0, 0.0, 0.5);
        for y in [0.0, 1.0] {
            let origin = DVec3::new(-1.0, y, 0.0);
            let (t0, t1) = b.ray_interval(origin, DVec3::ONE / dir, 10.0).unwrap();
            assert_eq!((t0, t1), (1.0, 2.0), "y = {y}");
        }
    }
}
