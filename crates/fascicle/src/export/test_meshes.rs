//! Test shapes and a closedness check shared by the export and render tests.
//!
//! The check is the one the acceptance list asks for: the project's own `inspect` (watertight:
//! closed, manifold, consistently oriented, no self-intersections; outward), plus a direct count:
//! every edge is used exactly twice, in opposite directions (closed, manifold, consistently
//! oriented), and the signed volume is positive (outward).

use std::collections::HashMap;
use std::f64::consts::TAU;

use glam::DVec3;

use crate::surface::TriMesh;
use crate::trace::{Fascicle, Termination};

/// Panics unless `mesh` is closed, edge-manifold, consistently and outward oriented, with a
/// positive volume and no unreferenced or degenerate triangles.
pub(crate) fn assert_closed_outward(mesh: &TriMesh, what: &str) {
    assert!(mesh.validate().is_ok(), "{what}: {:?}", mesh.validate());
    assert!(!mesh.is_empty(), "{what}: no triangles");
    let mut directed: HashMap<(u32, u32), u32> = HashMap::new();
    for (i, t) in mesh.triangles.iter().enumerate() {
        assert!(
            t[0] != t[1] && t[1] != t[2] && t[0] != t[2],
            "{what}: triangle {i} repeats a vertex: {t:?}"
        );
        for k in 0..3 {
            *directed.entry((t[k], t[(k + 1) % 3])).or_default() += 1;
        }
    }
    for (&(a, b), &n) in &directed {
        assert_eq!(n, 1, "{what}: directed edge {a}->{b} used {n} times");
        assert_eq!(
            directed.get(&(b, a)).copied(),
            Some(1),
            "{what}: edge {a}->{b} has no opposite ({} at {:?})",
            directed.get(&(b, a)).copied().unwrap_or(0),
            mesh.vertices[a as usize]
        );
    }
    let v = mesh.signed_volume();
    assert!(v > 0.0, "{what}: signed volume {v} is not positive");
    // And the project's own inspection agrees.
    let r = crate::surface::inspect(mesh, &crate::Silent).expect("inspect");
    assert!(
        r.watertight && r.outward && r.closed && r.volume > 0.0,
        "{what}: inspect says watertight {} outward {} closed {} volume {} (non-manifold edges {}, vertices {}, inconsistent {}, self-intersections {})",
        r.watertight,
        r.outward,
        r.closed,
        r.volume,
        r.non_manifold_edges,
        r.non_manifold_vertices,
        r.inconsistent_edges,
        r.self_intersections
    );
    assert_eq!(
        r.non_manifold_edges + r.inconsistent_edges + r.boundary_edges,
        0,
        "{what}"
    );
}

/// Number of connected components (by shared vertices).
pub(crate) fn components(mesh: &TriMesh) -> usize {
    crate::surface::topology::connected_components(&mesh.triangles, mesh.vertices.len()).count
}

/// A closed surface of revolution about the z axis: `profile` gives (radius, z) from the bottom
/// pole to the top pole (first and last radius 0 are closed by a centre vertex each), with
/// `segments` around. Outward oriented.
pub(crate) fn revolve(profile: &[(f64, f64)], segments: usize) -> TriMesh {
    let mut vertices = Vec::new();
    let mut triangles = Vec::new();
    let n = profile.len();
    // Bottom centre, rings, top centre.
    vertices.push(DVec3::new(0.0, 0.0, profile[0].1));
    for &(r, z) in &profile[1..n - 1] {
        for j in 0..segments {
            let a = TAU * j as f64 / segments as f64;
            vertices.push(DVec3::new(r * a.cos(), r * a.sin(), z));
        }
    }
    vertices.push(DVec3::new(0.0, 0.0, profile[n - 1].1));
    let rings = n - 2;
    let ring = |i: usize, j: usize| (1 + i * segments + j % segments) as u32;
    let top = (vertices.len() - 1) as u32;
    for j in 0..segments {
        triangles.push([0, ring(0, j + 1), ring(0, j)]);
        triangles.push([top, ring(rings - 1, j), ring(rings - 1, j + 1)]);
    }
    for i in 0..rings - 1 {
        for j in 0..segments {
            let (a, b, c, d) = (
                ring(i, j),
                ring(i, j + 1),
                ring(i + 1, j + 1),
                ring(i + 1, j),
            );
            triangles.push([a, b, c]);
            triangles.push([a, c, d]);
        }
    }
    TriMesh::new(vertices, triangles)
}

/// A closed cylinder of `radius` from z = 0 to z = `height`, flat caps, `rings` rings.
pub(crate) fn capped_cylinder(radius: f64, height: f64, segments: usize, rings: usize) -> TriMesh {
    let mut profile = vec![(0.0, 0.0)];
    for i in 0..=rings {
        profile.push((radius, height * i as f64 / rings as f64));
    }
    profile.push((0.0, height));
    revolve(&profile, segments)
}

/// A UV sphere of `radius` about the origin.
pub(crate) fn sphere(radius: f64, segments: usize, stacks: usize) -> TriMesh {
    let profile: Vec<(f64, f64)> = (0..=stacks)
        .map(|i| {
            let th = std::f64::consts::PI * i as f64 / stacks as f64;
            (radius * th.sin(), -radius * th.cos())
        })
        .collect();
    let mut m = revolve(&profile, segments);
    // The poles have radius sin(0) = 0 exactly and sin(pi) ~ 1e-16: fine for a closed mesh.
    m.vertices[0] = DVec3::new(0.0, 0.0, -radius);
    m
}

/// A closed torus with major radius `big_r` about the z axis and tube radius `small_r`.
pub(crate) fn torus(big_r: f64, small_r: f64, around: usize, tube: usize) -> TriMesh {
    let mut vertices = Vec::new();
    for i in 0..around {
        let u = TAU * i as f64 / around as f64;
        for j in 0..tube {
            let v = TAU * j as f64 / tube as f64;
            let r = big_r + small_r * v.cos();
            vertices.push(DVec3::new(r * u.cos(), r * u.sin(), small_r * v.sin()));
        }
    }
    let id = |i: usize, j: usize| ((i % around) * tube + j % tube) as u32;
    let mut triangles = Vec::new();
    for i in 0..around {
        for j in 0..tube {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            triangles.push([a, b, c]);
            triangles.push([a, c, d]);
        }
    }
    let m = TriMesh::new(vertices, triangles);
    if m.signed_volume() < 0.0 {
        let mut f = m;
        f.flip();
        f
    } else {
        m
    }
}

/// A fascicle through `points`, with potential falling linearly from 1 to 0 along arc length.
pub(crate) fn fascicle(points: Vec<DVec3>, termination: Termination) -> Fascicle {
    let arc = crate::geom::polyline::arc_lengths(&points);
    let total = arc.last().copied().unwrap_or(0.0).max(f64::MIN_POSITIVE);
    let potential = arc.iter().map(|s| 1.0 - s / total).collect();
    Fascicle {
        points,
        potential,
        arc_length: arc,
        termination,
    }
}

/// A straight fascicle from `a` to `b` with `n` points.
pub(crate) fn straight(a: DVec3, b: DVec3, n: usize) -> Fascicle {
    let pts = (0..n)
        .map(|i| a.lerp(b, i as f64 / (n - 1) as f64))
        .collect();
    fascicle(pts, Termination::ReachedInsertion)
}

/// A grid of straight fascicles along z inside the capped cylinder of radius `radius` and
/// height `height`: points from z = 0 to z = height (ending on the caps), spacing `step`.
pub(crate) fn parallel_fascicles(radius: f64, height: f64, step: f64, n: usize) -> Vec<Fascicle> {
    let mut out = Vec::new();
    let k = (radius / step).floor() as i64;
    for ix in -k..=k {
        for iy in -k..=k {
            let (x, y) = (ix as f64 * step, iy as f64 * step);
            if x * x + y * y < (0.8 * radius).powi(2) {
                out.push(straight(
                    DVec3::new(x, y, 0.0),
                    DVec3::new(x + 0.1 * y, y, height),
                    n,
                ));
            }
        }
    }
    out
}
