//! Tube shells around polylines, with rotation-minimizing frames.
//!
//! The cross-sections are regular `k`-gons perpendicular to the tangent, carried along by
//! rotation-minimizing frames computed with the double reflection method (Wang, Jüttler, Zheng,
//! Liu, "Computation of rotation minimizing frames", ACM TOG 27(1), 2008): no twist between
//! consecutive rings, so the side quads never shear. Before meshing, the polyline is thinned
//! (points closer than half the radius merge) and kinks sharper than the radius allows are
//! removed, so that consecutive rings never cross: a ring point must advance along the segment,
//! `L > r (sin a_i + sin a_{i+1})` where `a_i` is the angle between a ring's normal and the
//! segment. The shell is closed by flat fans around a centre vertex at both ends.
//!
//! Cost O(n k) per tube.

use glam::DVec3;

use crate::surface::TriMesh;

/// Safety factor on the no-crossing condition of consecutive rings.
const KINK_MARGIN: f64 = 1.05;

/// Thins and straightens `points` so that a tube of `radius` around it has no crossing rings:
/// drops points closer than `spacing` to the previous kept point (the ends are kept), then
/// repeatedly removes the interior point at the sharpest kink that violates the ring
/// condition. Returns `None` when fewer than two distinct points remain.
pub fn clean_polyline(points: &[DVec3], radius: f64, spacing: f64) -> Option<Vec<DVec3>> {
    if points.len() < 2 {
        return None;
    }
    let (&first, &last) = (points.first()?, points.last()?);
    let min_gap = spacing.max(1e-9 * radius);
    let mut out = vec![first];
    for &p in &points[1..points.len() - 1] {
        if out.last().is_some_and(|q| q.distance(p) >= min_gap) {
            out.push(p);
        }
    }
    if out.len() > 1 && out.last().is_some_and(|q| q.distance(last) < min_gap) {
        out.pop();
    }
    if first.distance(last) < min_gap && out.len() < 2 {
        return None;
    }
    out.push(last);
    remove_kinks(&mut out, radius);
    truncate_self_approach(&mut out, radius);
    (out.len() >= 2 && out[0].distance(out[out.len() - 1]) > 0.0).then_some(out)
}

/// Distance (in radii) under which two points of a bending line may make the tube touch itself.
const SELF_GAP: f64 = 2.2;
/// Arc-to-chord ratio above which two points count as "the line came back" (a straight or
/// gently curving line has a ratio close to 1 over a few radii).
const BENT: f64 = 1.2;

/// Makes the tube around `points` free of self-intersections: a line that bends back near
/// itself (two points closer than `SELF_GAP r` whose arc length exceeds `BENT` times their
/// distance; found with a uniform grid, O(n)) is tested exactly, and if its tube
/// self-intersects it is cut to the longest clean prefix (binary search over exact tests with
/// [`crate::surface::inspect::self_intersecting_pairs`], O(n log² n)). Straight and gently
/// curving lines, nearly all fascicles, take the O(n) grid pass only.
fn truncate_self_approach(points: &mut Vec<DVec3>, radius: f64) {
    if first_bend_back(points, radius).is_none() {
        return;
    }
    let clean = |n: usize| {
        crate::surface::inspect::self_intersecting_pairs(&tube_shell(&points[..n], radius, 6))
            .is_ok_and(|p| p.is_empty())
    };
    if clean(points.len()) {
        return;
    }
    // Largest clean prefix: clean(lo) holds, clean(hi) fails.
    let (mut lo, mut hi) = (2usize, points.len());
    if !clean(lo) {
        points.truncate(0);
        return;
    }
    while hi - lo > 1 {
        let mid = (lo + hi) / 2;
        if clean(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    points.truncate(lo);
}

/// The first point that comes back within `SELF_GAP r` of an earlier point from which the arc
/// length exceeds `BENT` times the distance, if any.
fn first_bend_back(points: &[DVec3], radius: f64) -> Option<usize> {
    use std::collections::HashMap;
    let cell = SELF_GAP * radius;
    if !(cell > 0.0 && cell.is_finite()) || within_bent_cone(points) {
        return None;
    }
    let key = |p: DVec3| {
        let q = (p / cell).floor();
        (q.x as i64, q.y as i64, q.z as i64)
    };
    // Lookups only (never iterated), with a fast fixed hasher.
    let mut grid: HashMap<(i64, i64, i64), Vec<usize>, foldhash::fast::FixedState> =
        HashMap::default();
    let mut arc = Vec::with_capacity(points.len());
    for (i, &p) in points.iter().enumerate() {
        let s = if i == 0 {
            0.0
        } else {
            arc[i - 1] + points[i - 1].distance(p)
        };
        arc.push(s);
        let (x, y, z) = key(p);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    let Some(list) = grid.get(&(x + dx, y + dy, z + dz)) else {
                        continue;
                    };
                    let back = list.iter().any(|&j| {
                        let d = points[j].distance(p);
                        d < cell && s - arc[j] > BENT * d + 1e-9 * radius
                    });
                    if back {
                        return Some(i);
                    }
                }
            }
        }
        grid.entry((x, y, z)).or_default().push(i);
    }
    None
}

/// Whether every segment of `points` leans less than `acos(1 / BENT)` (33.6 degrees) from the
/// chord from the first point to the last: then between any two points the arc is at most
/// `BENT` times the distance (the distance is at least the arc's projection on the chord,
/// which is at least the arc times the smallest cosine), so no point bends back. O(n), and
/// true of nearly every fascicle, which then skip the grid.
fn within_bent_cone(points: &[DVec3]) -> bool {
    let (Some(&first), Some(&last)) = (points.first(), points.last()) else {
        return true;
    };
    let chord = (last - first).normalize_or_zero();
    // A margin over 1 / BENT for the rounding of the arc lengths compared above.
    let min_cos = 1.0 / BENT + 1e-9;
    chord != DVec3::ZERO
        && points.windows(2).all(|w| {
            let seg = w[1] - w[0];
            seg.dot(chord) >= min_cos * seg.length()
        })
}

/// Removes interior points until every segment satisfies the ring condition.
fn remove_kinks(points: &mut Vec<DVec3>, radius: f64) {
    let mut budget = points.len();
    while points.len() > 2 && budget > 0 {
        budget -= 1;
        let t = tangents(points);
        let mut worst: Option<(usize, f64)> = None;
        for i in 0..points.len() - 1 {
            let seg = points[i + 1] - points[i];
            let len = seg.length();
            let s = seg / len.max(f64::MIN_POSITIVE);
            let sin_a = |k: usize| t[k].cross(s).length();
            let need = radius * (sin_a(i) + sin_a(i + 1)) * KINK_MARGIN;
            if len <= need || len == 0.0 {
                // Remove the sharper interior end.
                let candidates = [i, i + 1]
                    .into_iter()
                    .filter(|&k| k > 0 && k < points.len() - 1);
                for k in candidates {
                    let sharp = 1.0 - t_in(points, k).dot(t_out(points, k));
                    if worst.is_none_or(|(_, w)| sharp > w) {
                        worst = Some((k, sharp));
                    }
                }
            }
        }
        match worst {
            Some((k, _)) => {
                points.remove(k);
            }
            None => return,
        }
    }
}

fn t_in(p: &[DVec3], k: usize) -> DVec3 {
    (p[k] - p[k - 1]).normalize_or_zero()
}

fn t_out(p: &[DVec3], k: usize) -> DVec3 {
    (p[k + 1] - p[k]).normalize_or_zero()
}

/// Unit tangents: the segment directions at the ends, the bisector of the unit segment
/// directions inside (a hairpin falls back to the incoming direction).
pub fn tangents(p: &[DVec3]) -> Vec<DVec3> {
    let n = p.len();
    (0..n)
        .map(|i| {
            if i == 0 {
                t_out(p, 0)
            } else if i == n - 1 {
                t_in(p, n - 1)
            } else {
                let b = t_in(p, i) + t_out(p, i);
                let b = b.normalize_or_zero();
                if b == DVec3::ZERO {
                    t_in(p, i)
                } else {
                    b
                }
            }
        })
        .collect()
}

/// Rotation-minimizing reference vectors (unit, perpendicular to each tangent) along `p` by
/// double reflection (Wang et al. 2008, algorithm 1), starting from a deterministic normal of
/// the first tangent.
pub fn rotation_minimizing_normals(p: &[DVec3], t: &[DVec3]) -> Vec<DVec3> {
    let mut r = Vec::with_capacity(p.len());
    let Some(&t0) = t.first() else {
        return r;
    };
    r.push(t0.any_orthonormal_vector());
    for i in 0..p.len().saturating_sub(1) {
        let ri = r[i];
        let v1 = p[i + 1] - p[i];
        let c1 = v1.dot(v1);
        let (rl, tl) = if c1 > 0.0 {
            (
                ri - (2.0 / c1) * v1.dot(ri) * v1,
                t[i] - (2.0 / c1) * v1.dot(t[i]) * v1,
            )
        } else {
            (ri, t[i])
        };
        let v2 = t[i + 1] - tl;
        let c2 = v2.dot(v2);
        let next = if c2 > 1e-30 {
            rl - (2.0 / c2) * v2.dot(rl) * v2
        } else {
            rl
        };
        // Re-orthonormalise against round-off drift along long lines.
        let next = (next - t[i + 1] * next.dot(t[i + 1])).normalize_or_zero();
        r.push(if next == DVec3::ZERO {
            t[i + 1].any_orthonormal_vector()
        } else {
            next
        });
    }
    r
}

/// The closed, outward tube of `radius` with `sides` sides around the polyline `p` (at least
/// two distinct points; see [`clean_polyline`]): `sides * n + 2` vertices and
/// `2 sides n` triangles, all in group 0.
pub fn tube_shell(p: &[DVec3], radius: f64, sides: usize) -> TriMesh {
    let n = p.len();
    let t = tangents(p);
    let r = rotation_minimizing_normals(p, &t);
    let mut vertices = Vec::with_capacity(n * sides + 2);
    let angles: Vec<(f64, f64)> = (0..sides)
        .map(|j| (std::f64::consts::TAU * j as f64 / sides as f64).sin_cos())
        .collect();
    for i in 0..n {
        let b = t[i].cross(r[i]);
        for &(s, c) in &angles {
            vertices.push(p[i] + radius * (c * r[i] + s * b));
        }
    }
    vertices.push(p[0]);
    vertices.push(p[n - 1]);
    let (start, end) = ((n * sides) as u32, (n * sides + 1) as u32);
    let id = |i: usize, j: usize| (i * sides + j % sides) as u32;
    let mut triangles = Vec::with_capacity(2 * sides * n);
    for i in 0..n - 1 {
        for j in 0..sides {
            let (a, b, c, d) = (id(i, j), id(i, j + 1), id(i + 1, j + 1), id(i + 1, j));
            triangles.push([a, b, c]);
            triangles.push([a, c, d]);
        }
    }
    for j in 0..sides {
        triangles.push([start, id(0, j + 1), id(0, j)]);
        triangles.push([end, id(n - 1, j), id(n - 1, j + 1)]);
    }
    TriMesh::new(vertices, triangles)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::assert_closed_outward;

    fn helix(n: usize, turns: f64, radius: f64, pitch: f64) -> Vec<DVec3> {
        (0..n)
            .map(|i| {
                let a = std::f64::consts::TAU * turns * i as f64 / (n - 1) as f64;
                DVec3::new(radius * a.cos(), radius * a.sin(), pitch * a)
            })
            .collect()
    }

    #[test]
    fn straight_hexagonal_tube_has_the_hexagon_volume() {
        let p: Vec<DVec3> = (0..11).map(|i| DVec3::new(0.0, 0.0, i as f64)).collect();
        let m = tube_shell(&p, 0.5, 6);
        assert_closed_outward(&m, "straight tube");
        let hexagon = 1.5 * 3f64.sqrt() * 0.25;
        assert!((m.signed_volume() - hexagon * 10.0).abs() < 1e-9);
        assert_eq!(m.len(), 2 * 6 * 11);
    }

    #[test]
    fn helix_tube_is_closed_and_untwisted() {
        let p = helix(200, 2.0, 5.0, 0.5);
        let t = tangents(&p);
        let r = rotation_minimizing_normals(&p, &t);
        for i in 0..p.len() - 1 {
            assert!(r[i].dot(t[i]).abs() < 1e-12);
            // Rotation minimizing: the frame turns only as much as the tangent does (the
            // reference vector's change has no component along the binormal beyond O(h^2)).
            let b = t[i].cross(r[i]);
            let twist = (r[i + 1] - r[i]).dot(b);
            let h = (p[i + 1] - p[i]).length();
            assert!(twist.abs() < 0.05 * h, "twist {twist} at {i}");
        }
        let m = tube_shell(&p, 0.3, 8);
        assert_closed_outward(&m, "helix tube");
        // Volume close to the prism area times the arc length.
        let len: f64 = p.windows(2).map(|w| (w[1] - w[0]).length()).sum();
        let octagon = 2.0 * 2f64.sqrt() * 0.09;
        assert!((m.signed_volume() / (octagon * len) - 1.0).abs() < 0.01);
    }

    #[test]
    fn duplicates_and_kinks_are_cleaned() {
        let mut p = vec![DVec3::ZERO, DVec3::ZERO, DVec3::new(0.0, 0.0, 1e-12)];
        p.extend((1..10).map(|i| DVec3::new(0.0, 0.0, i as f64)));
        // A sharp kink at z = 9: back down at an angle of 170 degrees.
        p.push(DVec3::new(0.3, 0.0, 8.0));
        p.push(DVec3::new(0.6, 0.0, 7.0));
        let c = clean_polyline(&p, 0.5, 0.25).unwrap();
        assert!(c.len() < p.len());
        // The part doubling back beside the line is cut off.
        assert!(c.iter().all(|q| q.x < 0.3), "{c:?}");
        let t = tangents(&c);
        for i in 0..c.len() - 1 {
            let s = (c[i + 1] - c[i]).normalize();
            let need = 0.5 * (t[i].cross(s).length() + t[i + 1].cross(s).length());
            assert!((c[i + 1] - c[i]).length() > need);
        }
        assert_closed_outward(&tube_shell(&c, 0.5, 6), "cleaned kinked tube");
        assert!(clean_polyline(&[DVec3::ONE, DVec3::ONE], 0.5, 0.25).is_none());
        assert!(clean_polyline(&[DVec3::ONE], 0.5, 0.25).is_none());
        assert!(clean_polyline(&[], 0.5, 0.25).is_none());
    }

    #[test]
    fn a_line_folding_back_on_itself_is_cut_before_the_fold() {
        // Up 10, a U-turn of radius 2 (four radii, a legal bend), down 10 at 4 apart: the tube
        // of radius 0.5 is fine; with radius 2.5 the branches would overlap.
        let mut p: Vec<DVec3> = (0..=20)
            .map(|i| DVec3::new(0.0, 0.0, i as f64 * 0.5))
            .collect();
        for k in 1..20 {
            let a = std::f64::consts::PI * k as f64 / 20.0;
            p.push(DVec3::new(2.0 - 2.0 * a.cos(), 0.0, 10.0 + 2.0 * a.sin()));
        }
        p.extend((0..=20).map(|i| DVec3::new(4.0, 0.0, 10.0 - i as f64 * 0.5)));
        let thin = clean_polyline(&p, 0.3, 0.15).unwrap();
        assert!(thin.last().unwrap().distance(DVec3::new(4.0, 0.0, 0.0)) < 1e-12);
        assert_closed_outward(&tube_shell(&thin, 0.3, 6), "thin U tube");
        let thick = clean_polyline(&p, 2.5, 1.25).unwrap();
        assert!(
            thick.len() < 10 && thick.iter().any(|q| q.x > 1.0),
            "{thick:?}"
        );
        assert_closed_outward(&tube_shell(&thick, 2.5, 6), "thick U tube, cut");
    }

    #[test]
    fn lines_within_the_cone_skip_the_grid_and_never_bend_back() {
        // An arc turning 60 degrees in all leans 30 degrees from its chord at the ends: within
        // the cone, and no pair of points has an arc over BENT times their distance.
        let arc = |turn: f64, n: usize| -> Vec<DVec3> {
            (0..=n)
                .map(|k| {
                    let a = turn * k as f64 / n as f64;
                    DVec3::new(10.0 * (1.0 - a.cos()), 0.0, 10.0 * a.sin())
                })
                .collect()
        };
        let gentle = arc(60f64.to_radians(), 200);
        assert!(within_bent_cone(&gentle));
        for i in 0..gentle.len() {
            for j in 0..i {
                let arc_length = 10.0 * 60f64.to_radians() * (i - j) as f64 / 200.0;
                assert!(arc_length <= BENT * gentle[i].distance(gentle[j]) + 1e-12);
            }
        }
        assert!(first_bend_back(&gentle, 0.5).is_none());
        // Turning 90 degrees leans 45 at the ends: the grid decides (and finds no bend back
        // at this radius); a U-turn leaves the cone and bends back.
        let quarter = arc(90f64.to_radians(), 200);
        assert!(!within_bent_cone(&quarter));
        assert!(first_bend_back(&quarter, 0.5).is_none());
        let u_turn = arc(180f64.to_radians(), 200);
        assert!(!within_bent_cone(&u_turn));
        assert!(first_bend_back(&u_turn, 10.0).is_some());
        assert!(within_bent_cone(&[DVec3::ZERO, DVec3::X]));
    }

    #[test]
    fn a_coil_tighter_than_the_radius_is_limited_to_a_valid_tube() {
        let p = helix(100, 3.0, 0.2, 0.2);
        let c = clean_polyline(&p, 1.0, 0.5).unwrap();
        assert!(c.len() < 10, "{}", c.len());
        assert_closed_outward(&tube_shell(&c, 1.0, 6), "limited coil");
    }
}
