//! Small closed test surfaces built in memory (the phantoms of `surface::phantom` are the
//! realistic ones), and the defects of real files made from them (soups, noise, renumbering).

use std::f64::consts::TAU;

use glam::DVec3;

use crate::geom::Label;
use crate::surface::TriMesh;

/// A unit cube `[0, 1]³`, 12 outward triangles, vertex `i` at `(i & 1, i >> 1 & 1, i >> 2 & 1)`.
pub(crate) fn unit_cube() -> TriMesh {
    let v: Vec<DVec3> = (0..8)
        .map(|i| DVec3::new((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64))
        .collect();
    let t = vec![
        [0, 2, 1],
        [1, 2, 3],
        [4, 5, 6],
        [5, 7, 6],
        [0, 1, 4],
        [1, 5, 4],
        [2, 6, 3],
        [3, 6, 7],
        [0, 4, 2],
        [2, 4, 6],
        [1, 3, 5],
        [3, 7, 5],
    ];
    TriMesh::new(v, t)
}

/// An icosphere of radius `r` about `c`: 20·4^k outward triangles.
pub(crate) fn icosphere(c: DVec3, r: f64, subdivisions: usize) -> TriMesh {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut v: Vec<DVec3> = [
        (-1.0, t, 0.0),
        (1.0, t, 0.0),
        (-1.0, -t, 0.0),
        (1.0, -t, 0.0),
        (0.0, -1.0, t),
        (0.0, 1.0, t),
        (0.0, -1.0, -t),
        (0.0, 1.0, -t),
        (t, 0.0, -1.0),
        (t, 0.0, 1.0),
        (-t, 0.0, -1.0),
        (-t, 0.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| DVec3::new(x, y, z).normalize())
    .collect();
    let mut f: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..subdivisions {
        let mut mid = std::collections::HashMap::new();
        let mut midpoint = |a: u32, b: u32, v: &mut Vec<DVec3>| -> u32 {
            let key = (a.min(b), a.max(b));
            *mid.entry(key).or_insert_with(|| {
                v.push(((v[a as usize] + v[b as usize]) * 0.5).normalize());
                (v.len() - 1) as u32
            })
        };
        let mut nf = Vec::with_capacity(f.len() * 4);
        for [a, b, cc] in f {
            let ab = midpoint(a, b, &mut v);
            let bc = midpoint(b, cc, &mut v);
            let ca = midpoint(cc, a, &mut v);
            nf.extend([[a, ab, ca], [b, bc, ab], [cc, ca, bc], [ab, bc, ca]]);
        }
        f = nf;
    }
    let v = v.into_iter().map(|p| c + r * p).collect();
    TriMesh::new(v, f)
}

/// `rings + 1` rings of `segments` points `point(i, j)` (ring `j`, point `i` around it, rings
/// stacked along z from 0 to `length`), joined by quads split on one diagonal and closed by
/// fans about `(0, 0, length)` on top and the origin at the bottom. Groups `names`: side, top
/// cap, bottom cap.
fn capped_rings(
    segments: usize,
    rings: usize,
    length: f64,
    point: impl Fn(usize, usize) -> DVec3,
    names: [&str; 3],
) -> TriMesh {
    let mut v = Vec::new();
    for j in 0..=rings {
        for i in 0..segments {
            v.push(point(i, j));
        }
    }
    let id = |i: usize, j: usize| (i % segments + segments * j) as u32;
    let mut t = Vec::new();
    let mut g = Vec::new();
    for j in 0..rings {
        for i in 0..segments {
            t.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            t.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
            g.extend([0, 0]);
        }
    }
    let top = v.len() as u32;
    v.push(DVec3::new(0.0, 0.0, length));
    let bottom = v.len() as u32;
    v.push(DVec3::ZERO);
    for i in 0..segments {
        t.push([top, id(i, rings), id(i + 1, rings)]);
        t.push([bottom, id(i + 1, 0), id(i, 0)]);
        g.extend([1, 2]);
    }
    TriMesh {
        vertices: v,
        triangles: t,
        face_groups: g,
        groups: names.map(String::from).to_vec(),
    }
}

/// A cylinder of `radius` along z from 0 to `length`, `segments` around and `rings` along,
/// with flat caps (fans about a centre vertex). Groups: `side`, `top` (z = length), `bottom`.
pub(crate) fn capped_cylinder(radius: f64, length: f64, segments: usize, rings: usize) -> TriMesh {
    let point = |i: usize, j: usize| {
        let a = TAU * i as f64 / segments as f64;
        let z = length * j as f64 / rings as f64;
        DVec3::new(radius * a.cos(), radius * a.sin(), z)
    };
    capped_rings(segments, rings, length, point, ["side", "top", "bottom"])
}

/// Per triangle of `surface`, `top` on its `top` group, `bottom` on its `bottom` group and
/// free elsewhere (the attachments of a [`capped_cylinder`]).
pub(crate) fn cap_labels(surface: &TriMesh, top: Label, bottom: Label) -> Vec<Label> {
    surface
        .face_groups
        .iter()
        .map(|&g| match surface.groups[g as usize].as_str() {
            "top" => top,
            "bottom" => bottom,
            _ => Label::Free,
        })
        .collect()
}

/// Two capped cylinders side by side (radius 5 at x = 0, radius 3 at x = 20, the same face
/// count each, the larger first), their tops origins and their bottoms insertions.
pub(crate) fn two_heads() -> (TriMesh, Vec<Label>) {
    let mut a = capped_cylinder(5.0, 30.0, 24, 4);
    let mut b = capped_cylinder(3.0, 30.0, 24, 4);
    for v in &mut b.vertices {
        v.x += 20.0;
    }
    let mut labels = cap_labels(&a, Label::Origin, Label::Insertion);
    labels.extend(cap_labels(&b, Label::Origin, Label::Insertion));
    a.append(&b);
    (a, labels)
}

/// A biceps-like spindle along z: `length` long, `width` at its widest (tapering to a quarter
/// of that at the ends), slightly elliptic and bent, with flat caps; groups `surface`,
/// `origin` (top cap) and `insertion` (bottom cap).
pub(crate) fn spindle(length: f64, width: f64, nu: usize, nv: usize) -> TriMesh {
    let point = |i: usize, j: usize| {
        let s = j as f64 / nv as f64;
        let r = 0.5 * width * (0.2 + 0.8 * (std::f64::consts::PI * s).sin().powf(0.8));
        let bend = 0.2 * width * (std::f64::consts::PI * s).sin();
        let a = TAU * i as f64 / nu as f64;
        DVec3::new(bend + r * a.cos(), 0.8 * r * a.sin(), length * s)
    };
    capped_rings(nu, nv, length, point, ["surface", "origin", "insertion"])
}

/// A torus about the z axis: tube centre radius `big`, tube radius `small`.
pub(crate) fn torus(big: f64, small: f64, nu: usize, nv: usize) -> TriMesh {
    let mut v = Vec::new();
    for j in 0..nv {
        let b = std::f64::consts::TAU * j as f64 / nv as f64;
        for i in 0..nu {
            let a = std::f64::consts::TAU * i as f64 / nu as f64;
            let r = big + small * b.cos();
            v.push(DVec3::new(r * a.cos(), r * a.sin(), small * b.sin()));
        }
    }
    let id = |i: usize, j: usize| (i % nu + nu * (j % nv)) as u32;
    let mut t = Vec::new();
    for j in 0..nv {
        for i in 0..nu {
            t.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            t.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    TriMesh::new(v, t)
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

/// A closed, outward box (8 vertices, 12 triangles) with its top cap in group `origin` and
/// its bottom cap in group `insertion`, the sides unnamed. Coordinates are exact in `f32`;
/// vertices are numbered in order of first use and the groups in order of first appearance,
/// so every format (STL included) can give it back exactly.
pub(crate) fn capped_box() -> TriMesh {
    let corner = |i: usize| {
        DVec3::new(
            if i & 1 == 0 { -1.25 } else { 1.25 },
            if i & 2 == 0 { -0.5 } else { 0.5 },
            if i & 4 == 0 { 0.0 } else { 3.75 },
        )
    };
    // Sides first (unnamed), then the top (origin), then the bottom (insertion).
    let sides = [
        [0, 1, 5],
        [0, 5, 4],
        [1, 3, 7],
        [1, 7, 5],
        [3, 2, 6],
        [3, 6, 7],
        [2, 0, 4],
        [2, 4, 6],
    ];
    let top = [[4, 5, 7], [4, 7, 6]];
    let bottom = [[0, 2, 3], [0, 3, 1]];
    let mut mesh = TriMesh::new((0..8).map(corner).collect(), Vec::new());
    let origin = mesh.group_index_or_insert("origin");
    let insertion = mesh.group_index_or_insert("insertion");
    for (tris, g) in [
        (&sides[..], 0),
        (&top[..], origin),
        (&bottom[..], insertion),
    ] {
        for t in tris {
            mesh.triangles.push(*t);
            mesh.face_groups.push(g);
        }
    }
    renumber_by_first_use(&mesh)
}

/// The capped box moved by a third and scaled by a tenth: coordinates that need all 53 bits.
pub(crate) fn capped_box_f64() -> TriMesh {
    let mut m = capped_box();
    for v in &mut m.vertices {
        *v = *v * 0.1 + DVec3::splat(1.0 / 3.0);
    }
    m
}

/// The same surface with every triangle given its own three vertices (an STL-like soup),
/// dropping every triangle `t` with `drop(t)` (small holes).
pub(crate) fn soup(mesh: &TriMesh, drop: impl Fn(usize) -> bool) -> TriMesh {
    let mut out = TriMesh {
        groups: mesh.groups.clone(),
        ..Default::default()
    };
    for t in 0..mesh.len() {
        if drop(t) {
            continue;
        }
        let b = out.vertices.len() as u32;
        out.vertices.extend(mesh.corners(t));
        out.triangles.push([b, b + 1, b + 2]);
        out.face_groups.push(mesh.face_groups[t]);
    }
    out
}

/// The mesh with every vertex moved by a pseudo-random offset of up to `amplitude` per axis
/// (a noisy scan), deterministic in `seed`.
pub(crate) fn jitter(mesh: &TriMesh, amplitude: f64, seed: u64) -> TriMesh {
    let mut s = seed;
    let mut next = move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let mut out = mesh.clone();
    for v in &mut out.vertices {
        *v += amplitude * DVec3::new(next(), next(), next());
    }
    out
}

/// The same mesh with vertices renumbered in order of first use (unused ones dropped).
pub(crate) fn renumber_by_first_use(m: &TriMesh) -> TriMesh {
    let mut new_index = vec![u32::MAX; m.vertices.len()];
    let mut vertices = Vec::new();
    let triangles = m
        .triangles
        .iter()
        .map(|t| {
            t.map(|v| {
                if new_index[v as usize] == u32::MAX {
                    new_index[v as usize] = vertices.len() as u32;
                    vertices.push(m.vertices[v as usize]);
                }
                new_index[v as usize]
            })
        })
        .collect();
    TriMesh {
        vertices,
        triangles,
        face_groups: m.face_groups.clone(),
        groups: m.groups.clone(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shapes_enclose_their_volumes() {
        let c = capped_cylinder(1.0, 3.0, 64, 6);
        c.validate().unwrap();
        let exact = 0.5 * 64.0 * (std::f64::consts::TAU / 64.0).sin() * 3.0;
        assert!((c.signed_volume() - exact).abs() < 1e-9);
        let t = torus(2.0, 0.5, 48, 24);
        let ideal = 2.0 * std::f64::consts::PI.powi(2) * 2.0 * 0.25;
        assert!((t.signed_volume() - ideal).abs() / ideal < 0.02);
        let s = soup(&icosphere(DVec3::ZERO, 1.0, 2), |t| t == 7);
        assert_eq!(s.len(), 319);
        assert_eq!(s.vertices.len(), 3 * 319);
    }
}
