//! Single-tetrahedron geometry and the corner/face convention every tet mesh of the crate
//! follows (the volume mesh, the phantoms' element exports, the tracer's walk).

use glam::DVec3;

/// Signed volume of the tetrahedron `abcd`: positive when `d` lies on the side of `abc` that
/// `(b - a) × (c - a)` points to.
#[inline]
pub fn signed_volume(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> f64 {
    (b - a).dot((c - a).cross(d - a)) / 6.0
}

/// The face of a tet opposite its corner `i`, oriented outward for a positively oriented tet.
#[inline]
pub fn opposite_face(t: [u32; 4], i: usize) -> [u32; 3] {
    let [a, b, c, d] = t;
    match i {
        0 => [b, c, d],
        1 => [a, d, c],
        2 => [a, b, d],
        _ => [a, c, b],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn opposite_faces_point_away_from_their_corner() {
        let p = [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z];
        assert!((signed_volume(p[0], p[1], p[2], p[3]) - 1.0 / 6.0).abs() < 1e-15);
        for i in 0..4 {
            let [a, b, c] = opposite_face([0, 1, 2, 3], i).map(|v| p[v as usize]);
            // The corner lies behind its opposite face: the face's normal points outward.
            assert!(signed_volume(a, b, c, p[i]) < 0.0, "face {i}");
        }
    }
}
