//! The signs of the lattice vertices: inside (+) or outside (−) by the generalized winding
//! number, evaluated in the band of cubes near the surface and around its holes and
//! flood-filled elsewhere; and the largest inside component, which alone is kept.

use super::*;

/// Signs of every lattice vertex and which vertices were evaluated exactly.
pub(super) fn vertex_signs<L: Lattice>(
    fwn: &FastWindingNumber,
    lattice: &L,
    progress: &dyn Progress,
    stats: &mut StuffingStats,
) -> Result<(Vec<i8>, Vec<bool>)> {
    let nv = lattice.vertex_count();
    let clock = std::time::Instant::now();
    let band = lattice.band(fwn);
    stats
        .phase_seconds
        .push(("band".into(), clock.elapsed().as_secs_f64()));
    let mut state = vec![ZERO; nv];
    let mut evaluated = band;
    evaluate(fwn, lattice, &mut state, &evaluated, progress);
    stats
        .phase_seconds
        .push(("winding".into(), clock.elapsed().as_secs_f64()));
    check_cancelled(progress)?;
    let fallback = flood_fill_signs(lattice, &mut state, &evaluated);
    stats
        .phase_seconds
        .push(("flood".into(), clock.elapsed().as_secs_f64()));
    if !fallback.is_empty() {
        for &v in &fallback {
            evaluated[v as usize] = true;
        }
        let sub: Vec<i8> = fallback
            .par_iter()
            .with_min_len(64)
            .map(|&v| sign_of(fwn.winding_number(lattice.position(v))))
            .collect();
        for (&v, s) in fallback.iter().zip(sub) {
            state[v as usize] = s;
        }
    }
    Ok((state, evaluated))
}

#[inline]
pub(super) fn sign_of(w: f64) -> i8 {
    if w >= 0.5 {
        PLUS
    } else {
        MINUS
    }
}

/// The vertices whose incident lattice edges may cross the surface: the corners and centre of
/// every cube that touches a triangle, and the centres of its six face neighbours (for the red
/// edges that leave the cube). Around every hole of the input (loop of open edges) all cubes
/// in the loop's box, grown by a cell, are added, so that the winding number's 0.5 level set
/// spanning the hole stays inside the evaluated band and never joins the inside and outside
/// components of the flood fill. O(n + marked cubes), in parallel.
pub(in crate::volume) fn bcc_band(fwn: &FastWindingNumber, lattice: &BccLattice) -> Vec<bool> {
    let mesh = fwn.index.mesh;
    let h = lattice.h;
    let [nx, ny, nz] = lattice.n;
    let marked: Vec<AtomicBool> = (0..lattice.red_count())
        .map(|_| AtomicBool::new(false))
        .collect();
    let cube_range = |bbox: &Aabb| {
        let lo = ((bbox.min - lattice.origin) / h).floor();
        let hi = ((bbox.max - lattice.origin) / h).floor();
        let clamp = |x: f64, n: usize| x.clamp(0.0, (n - 1) as f64) as usize;
        (
            [clamp(lo.x, nx), clamp(lo.y, ny), clamp(lo.z, nz)],
            [clamp(hi.x, nx), clamp(hi.y, ny), clamp(hi.z, nz)],
        )
    };
    let mark = |i: usize, j: usize, k: usize| {
        marked[lattice.red(i, j, k) as usize - lattice.black_count()]
            .store(true, Ordering::Relaxed);
    };
    let half_diagonal = 0.5 * 3f64.sqrt() * h * (1.0 + 1e-9);
    (0..mesh.len()).into_par_iter().for_each(|t| {
        let [a, b, c] = mesh.corners(t);
        let bbox = Aabb::from_points(&[a, b, c]).expanded(1e-9 * h);
        let (lo, hi) = cube_range(&bbox);
        let small = (hi[0] - lo[0] + 1) * (hi[1] - lo[1] + 1) * (hi[2] - lo[2] + 1) <= 8;
        for k in lo[2]..=hi[2] {
            for j in lo[1]..=hi[1] {
                for i in lo[0]..=hi[0] {
                    if !small {
                        let centre = lattice.position(lattice.red(i, j, k));
                        let (q, _) = triangle::closest_point(centre, a, b, c);
                        if (q - centre).length() > half_diagonal {
                            continue;
                        }
                    }
                    mark(i, j, k);
                }
            }
        }
    });
    for loop_box in open_loop_boxes(mesh) {
        let (lo, hi) = cube_range(&loop_box.expanded(h));
        (lo[2]..=hi[2]).into_par_iter().for_each(|k| {
            for j in lo[1]..=hi[1] {
                for i in lo[0]..=hi[0] {
                    mark(i, j, k);
                }
            }
        });
    }
    let mut band = vec![false; lattice.vertex_count()];
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let red = lattice.red(i, j, k);
                if !marked[red as usize - lattice.black_count()].load(Ordering::Relaxed) {
                    continue;
                }
                band[red as usize] = true;
                for c in 0..8 {
                    band[lattice.black(i + (c & 1), j + ((c >> 1) & 1), k + ((c >> 2) & 1))
                        as usize] = true;
                }
                for axis in 0..3 {
                    let mut cell = [i, j, k];
                    if cell[axis] > 0 {
                        cell[axis] -= 1;
                        band[lattice.red(cell[0], cell[1], cell[2]) as usize] = true;
                    }
                    cell = [i, j, k];
                    if cell[axis] + 1 < lattice.n[axis] {
                        cell[axis] += 1;
                        band[lattice.red(cell[0], cell[1], cell[2]) as usize] = true;
                    }
                }
            }
        }
    }
    band
}

/// Bounding boxes of the loops of open edges (edges of one triangle, matched by vertex
/// position so soups count as closed where they are): the holes of the input. O(n log n).
pub(in crate::volume) fn open_loop_boxes(mesh: &crate::surface::TriMesh) -> Vec<Aabb> {
    let canon = canonical_vertices(&mesh.vertices);
    let welded: Vec<[u32; 3]> = mesh
        .triangles
        .iter()
        .map(|t| t.map(|v| canon[v as usize]))
        .collect();
    let edges = crate::geom::edges::sorted_face_edges(&welded);
    let open: Vec<(u32, u32)> = edges
        .chunk_by(|a, b| a == b)
        .filter(|run| run[0].0 != run[0].1 && run.len() % 2 == 1)
        .map(|run| run[0])
        .collect();
    if open.is_empty() {
        return Vec::new();
    }
    // Union-find over the open edges' vertices.
    let mut loops = UnionFind::new(mesh.vertices.len());
    for &(a, b) in &open {
        loops.union(a, b);
    }
    let mut boxes: std::collections::BTreeMap<u32, Aabb> = std::collections::BTreeMap::new();
    for &(a, b) in &open {
        let r = loops.find(a);
        let e = boxes.entry(r).or_insert_with(Aabb::empty);
        *e = e
            .include_point(mesh.vertices[a as usize])
            .include_point(mesh.vertices[b as usize]);
    }
    boxes.into_values().collect()
}

/// Winding-number signs of the flagged vertices, in parallel.
pub(super) fn evaluate<L: Lattice>(
    fwn: &FastWindingNumber,
    lattice: &L,
    state: &mut [i8],
    flagged: &[bool],
    progress: &dyn Progress,
) {
    const CHUNK: usize = 1 << 14;
    state
        .par_chunks_mut(CHUNK)
        .enumerate()
        .for_each(|(c, chunk)| {
            let base = c * CHUNK;
            for (o, s) in chunk.iter_mut().enumerate() {
                if flagged[base + o] {
                    *s = sign_of(fwn.winding_number(lattice.position((base + o) as u32)));
                }
            }
            progress.advance(chunk.len() as u64);
        });
}

/// Gives every unevaluated vertex the sign of its connected component (through unevaluated
/// vertices) when all the evaluated vertices bordering the component agree; returns the
/// vertices of components whose borders disagree (or that have none), which need their own
/// evaluation.
pub(super) fn flood_fill_signs<L: Lattice>(
    lattice: &L,
    state: &mut [i8],
    evaluated: &[bool],
) -> Vec<u32> {
    let nv = lattice.vertex_count();
    let mut visited = vec![false; nv];
    let mut fallback = Vec::new();
    let mut component = Vec::new();
    let mut stack = Vec::new();
    let mut nb = Vec::with_capacity(14);
    for start in 0..nv {
        if evaluated[start] || visited[start] {
            continue;
        }
        component.clear();
        stack.push(start as u32);
        visited[start] = true;
        let (mut plus, mut minus) = (false, false);
        while let Some(v) = stack.pop() {
            component.push(v);
            lattice.neighbors(v, &mut nb);
            for &w in &nb {
                let wi = w as usize;
                if evaluated[wi] {
                    plus |= state[wi] == PLUS;
                    minus |= state[wi] == MINUS;
                } else if !visited[wi] {
                    visited[wi] = true;
                    stack.push(w);
                }
            }
        }
        if plus != minus {
            let s = if plus { PLUS } else { MINUS };
            for &v in &component {
                state[v as usize] = s;
            }
        } else {
            fallback.extend_from_slice(&component);
        }
    }
    fallback.sort_unstable();
    fallback
}

/// Component ids of inside vertices, keeping only the largest (`true` for its vertices).
pub(super) fn largest_inside_component<L: Lattice>(
    lattice: &L,
    state: &[i8],
    stats: &mut StuffingStats,
) -> Vec<bool> {
    let nv = lattice.vertex_count();
    let mut comp = vec![u32::MAX; nv];
    let mut sizes: Vec<usize> = Vec::new();
    let mut stack = Vec::new();
    let mut nb = Vec::with_capacity(14);
    for start in 0..nv {
        if state[start] != PLUS || comp[start] != u32::MAX {
            continue;
        }
        let id = sizes.len() as u32;
        let mut size = 0;
        comp[start] = id;
        stack.push(start as u32);
        while let Some(v) = stack.pop() {
            size += 1;
            lattice.neighbors(v, &mut nb);
            for &w in &nb {
                if state[w as usize] == PLUS && comp[w as usize] == u32::MAX {
                    comp[w as usize] = id;
                    stack.push(w);
                }
            }
        }
        sizes.push(size);
    }
    let best = sizes
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.cmp(b.1).then(b.0.cmp(&a.0)))
        .map(|(i, _)| i as u32);
    stats.dropped_components = sizes.len().saturating_sub(1);
    comp.into_iter().map(|c| Some(c) == best).collect()
}
