//! Single-triangle geometry: area, normal, closest point.

use glam::DVec3;

/// Twice the area vector (cross product of two edges); its direction is the right-handed normal.
#[inline]
pub fn area_vector(a: DVec3, b: DVec3, c: DVec3) -> DVec3 {
    (b - a).cross(c - a)
}

/// Area of the triangle.
#[inline]
pub fn area(a: DVec3, b: DVec3, c: DVec3) -> f64 {
    0.5 * area_vector(a, b, c).length()
}

/// Unit normal (right-handed), or zero for a degenerate triangle.
#[inline]
pub fn unit_normal(a: DVec3, b: DVec3, c: DVec3) -> DVec3 {
    area_vector(a, b, c).normalize_or_zero()
}

/// The gradient (in the triangle's plane) of the linear interpolant of the corner values `f`,
/// or zero for a degenerate triangle: `sum f_i grad(lambda_i)`, where the barycentric
/// coordinate of `a` grows towards `a` as `N x (c - b) / |N|^2` (`N` the area vector).
pub fn gradient(a: DVec3, b: DVec3, c: DVec3, f: [f64; 3]) -> DVec3 {
    let n = area_vector(a, b, c);
    let n2 = n.length_squared();
    if n2 == 0.0 || !n2.is_finite() {
        return DVec3::ZERO;
    }
    (f[0] * n.cross(c - b) + f[1] * n.cross(a - c) + f[2] * n.cross(b - a)) / n2
}

/// The point of triangle `abc` closest to `p`, with its barycentric coordinates
/// `(u, v, w)` such that the point is `u a + v b + w c`.
///
/// Region-based method of Ericson, *Real-Time Collision Detection* (2005), section 5.1.5;
/// exact for degenerate triangles too (it then returns a point of the segment or vertex).
pub fn closest_point(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> (DVec3, [f64; 3]) {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(ap);
    let d2 = ac.dot(ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return (a, [1.0, 0.0, 0.0]);
    }
    let bp = p - b;
    let d3 = ab.dot(bp);
    let d4 = ac.dot(bp);
    if d3 >= 0.0 && d4 <= d3 {
        return (b, [0.0, 1.0, 0.0]);
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return (a + v * ab, [1.0 - v, v, 0.0]);
    }
    let cp = p - c;
    let d5 = ab.dot(cp);
    let d6 = ac.dot(cp);
    if d6 >= 0.0 && d5 <= d6 {
        return (c, [0.0, 0.0, 1.0]);
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return (a + w * ac, [1.0 - w, 0.0, w]);
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (b + w * (c - b), [0.0, 1.0 - w, w]);
    }
    let denom = va + vb + vc;
    if denom.abs() < f64::MIN_POSITIVE || !denom.is_finite() {
        // Degenerate (collinear) triangle with p projecting inside: fall back to the edges.
        return closest_on_edges(p, a, b, c);
    }
    let v = vb / denom;
    let w = vc / denom;
    (a + ab * v + ac * w, [1.0 - v - w, v, w])
}

fn closest_on_edges(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> (DVec3, [f64; 3]) {
    let mut best = (a, [1.0, 0.0, 0.0]);
    let mut best_d = f64::INFINITY;
    for (i, j, s, t) in [(0usize, 1usize, a, b), (1, 2, b, c), (0, 2, a, c)] {
        let e = t - s;
        let len2 = e.length_squared();
        let f = if len2 > 0.0 {
            ((p - s).dot(e) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let q = s + f * e;
        let d = (q - p).length_squared();
        if d < best_d {
            best_d = d;
            let mut bary = [0.0; 3];
            bary[i] = 1.0 - f;
            bary[j] += f;
            best = (q, bary);
        }
    }
    best
}

/// Signed volume of the tetrahedron `(0, a, b, c)`, one sixth of the triple product; summed over
/// a closed outward surface it gives the enclosed volume.
#[inline]
pub fn signed_volume_from_origin(a: DVec3, b: DVec3, c: DVec3) -> f64 {
    a.dot(b.cross(c)) / 6.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gradient_of_a_linear_function_is_exact_in_the_plane() {
        let (a, b, c) = (
            DVec3::new(1.0, 0.0, 2.0),
            DVec3::new(3.0, 1.0, 2.5),
            DVec3::new(0.5, 2.0, 1.0),
        );
        let g = DVec3::new(0.3, -1.2, 0.7);
        let f = |p: DVec3| 4.0 + g.dot(p);
        let got = gradient(a, b, c, [f(a), f(b), f(c)]);
        // The in-plane part of g: g minus its component along the normal.
        let n = unit_normal(a, b, c);
        let want = g - g.dot(n) * n;
        assert!((got - want).length() < 1e-12, "{got} {want}");
        assert_eq!(gradient(a, a, c, [1.0, 2.0, 3.0]), DVec3::ZERO);
    }

    fn tri() -> (DVec3, DVec3, DVec3) {
        (DVec3::ZERO, DVec3::X, DVec3::Y)
    }

    #[test]
    fn closest_point_regions() {
        let (a, b, c) = tri();
        let (q, bary) = closest_point(DVec3::new(0.25, 0.25, 3.0), a, b, c);
        assert!((q - DVec3::new(0.25, 0.25, 0.0)).length() < 1e-15);
        assert!((bary[0] - 0.5).abs() < 1e-15);
        let (q, _) = closest_point(DVec3::new(-1.0, -1.0, 0.0), a, b, c);
        assert_eq!(q, a);
        let (q, _) = closest_point(DVec3::new(1.0, 1.0, 0.0), a, b, c);
        assert!((q - DVec3::new(0.5, 0.5, 0.0)).length() < 1e-15);
        let (q, _) = closest_point(DVec3::new(0.5, -2.0, 1.0), a, b, c);
        assert!((q - DVec3::new(0.5, 0.0, 0.0)).length() < 1e-15);
    }

    #[test]
    fn closest_point_on_degenerate_triangle_is_on_segment() {
        let (q, _) = closest_point(
            DVec3::new(0.5, 1.0, 0.0),
            DVec3::ZERO,
            DVec3::X,
            DVec3::new(2.0, 0.0, 0.0),
        );
        assert!((q - DVec3::new(0.5, 0.0, 0.0)).length() < 1e-12);
    }

    #[test]
    fn area_and_volume() {
        let (a, b, c) = tri();
        assert!((area(a, b, c) - 0.5).abs() < 1e-15);
        assert_eq!(unit_normal(a, b, c), DVec3::Z);
        let v = signed_volume_from_origin(DVec3::X, DVec3::Y, DVec3::Z);
        assert!((v - 1.0 / 6.0).abs() < 1e-15);
    }
}
