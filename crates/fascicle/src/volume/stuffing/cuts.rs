//! Cut points on the lattice edges whose ends have opposite signs (the surface crossing, or
//! the winding number's 0.5 crossing across a hole), and warping of the vertices next to them.

use super::*;

/// A cut point on a lattice edge.
#[derive(Debug, Clone, Copy)]
pub(super) struct Cut {
    pub(super) key: u64,
    /// The edge's first endpoint (see [`crate::volume::lattice::LatticeEdge`]) and the other one.
    pub(super) first: u32,
    pub(super) second: u32,
    /// The edge's warp threshold.
    pub(super) alpha: f64,
    /// Parameter from `first` in `[0, 1]`.
    pub(super) t: f64,
    /// Position on the surface.
    pub(super) position: DVec3,
    /// Position on the edge (the reference configuration that orients output tets).
    pub(super) on_edge: DVec3,
}

/// The cut point of every lattice edge whose (evaluated) endpoints have opposite signs,
/// sorted by edge key.
pub(super) fn cut_points<L: Lattice>(
    fwn: &FastWindingNumber,
    lattice: &L,
    state: &[i8],
    evaluated: &[bool],
    stats: &mut StuffingStats,
) -> Vec<Cut> {
    // Candidate edges: from every evaluated vertex to its higher-numbered neighbours.
    const CHUNK: usize = 1 << 14;
    let nv = lattice.vertex_count();
    let edges: Vec<(u32, u32)> = (0..nv.div_ceil(CHUNK))
        .into_par_iter()
        .flat_map_iter(|c| {
            let mut out = Vec::new();
            let mut nb = Vec::with_capacity(16);
            for v in c * CHUNK..((c + 1) * CHUNK).min(nv) {
                if !evaluated[v] {
                    continue;
                }
                lattice.neighbors(v as u32, &mut nb);
                for &w in &nb {
                    if w as usize > v && evaluated[w as usize] && state[w as usize] != state[v] {
                        out.push((v as u32, w));
                    }
                }
            }
            out
        })
        .collect();
    let mut cuts: Vec<(Cut, bool)> = edges
        .par_iter()
        .with_min_len(64)
        .map(|&(u, v)| cut_on_edge(fwn, lattice, state, u, v))
        .collect();
    cuts.par_sort_unstable_by_key(|(c, _)| c.key);
    stats.bisected_cut_points = cuts.iter().filter(|(_, b)| *b).count();
    cuts.into_iter().map(|(c, _)| c).collect()
}

/// The cut point on edge `uv` (signs differ) and whether bisection found it.
pub(super) fn cut_on_edge<L: Lattice>(
    fwn: &FastWindingNumber,
    lattice: &L,
    state: &[i8],
    u: u32,
    v: u32,
) -> (Cut, bool) {
    let key = lattice
        .edge(u, v)
        .expect("candidate edges join lattice neighbours");
    let (first, second) = if key.first == u { (u, v) } else { (v, u) };
    let (p, q) = (lattice.position(first), lattice.position(second));
    let first_inside = state[first as usize] == PLUS;
    // Triangle crossings, nearest the inside end.
    let mesh = fwn.index.mesh;
    let seg_box = Aabb::from_points(&[p, q]).expanded(1e-9 * lattice.scale());
    let mut best: Option<f64> = None;
    fwn.index.bvh.for_each_overlapping(&seg_box, |t| {
        let [a, b, c] = mesh.corners(t as usize);
        if let Some(s) = segment_triangle(p, q, a, b, c) {
            let from_inside = if first_inside { s } else { 1.0 - s };
            let better = match best {
                None => true,
                Some(bs) => {
                    let bi = if first_inside { bs } else { 1.0 - bs };
                    from_inside < bi || (from_inside == bi && s < bs)
                }
            };
            if better {
                best = Some(s);
            }
        }
    });
    let (t, bisected) = match best {
        Some(t) => (t, false),
        None => (bisect(fwn, p, q, first_inside), true),
    };
    let on_edge = p + t * (q - p);
    let mut position = on_edge;
    if bisected {
        if let Some(c) = fwn.index.closest_point(on_edge) {
            if c.distance < 0.05 * lattice.scale() {
                position = c.point;
            }
        }
    }
    (
        Cut {
            key: key.key,
            first,
            second,
            alpha: key.alpha,
            t,
            position,
            on_edge,
        },
        bisected,
    )
}

/// The winding number's 0.5 crossing on `pq` by bisection (48 halvings).
pub(super) fn bisect(fwn: &FastWindingNumber, p: DVec3, q: DVec3, p_inside: bool) -> f64 {
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for _ in 0..48 {
        let mid = 0.5 * (lo + hi);
        let inside = fwn.is_inside(p + mid * (q - p));
        if inside == p_inside {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Warps violated vertices (but not those flagged `still`) onto their nearest violating cut
/// point (vertex order), setting them to zero. Returns the warped vertices with their new positions, sorted by vertex.
pub(super) fn warp(cuts: &[Cut], state: &mut [i8], still: &[bool]) -> Vec<(u32, DVec3)> {
    let mut incident: Vec<(u32, u32)> = cuts
        .iter()
        .enumerate()
        .flat_map(|(i, c)| [(c.first, i as u32), (c.second, i as u32)])
        .collect();
    incident.par_sort_unstable();
    let mut warped = Vec::new();
    let mut i = 0;
    while i < incident.len() {
        let v = incident[i].0;
        let mut j = i;
        let mut nearest: Option<(f64, u32)> = None;
        if still[v as usize] {
            while j < incident.len() && incident[j].0 == v {
                j += 1;
            }
            i = j;
            continue;
        }
        while j < incident.len() && incident[j].0 == v {
            let c = &cuts[incident[j].1 as usize];
            j += 1;
            if state[c.first as usize] == ZERO || state[c.second as usize] == ZERO {
                continue; // this cut point vanished with an earlier warp
            }
            let distance = if c.first == v { c.t } else { 1.0 - c.t };
            if distance < c.alpha && nearest.is_none_or(|(d, _)| distance < d) {
                nearest = Some((distance, incident[j - 1].1));
            }
        }
        if let Some((_, ci)) = nearest {
            state[v as usize] = ZERO;
            warped.push((v, cuts[ci as usize].position));
        }
        i = j;
    }
    warped
}
