//! Scan defects added to phantoms on request: holes, noise and unwelding.
//!
//! They model what the paper's CT-derived biceps had (holes near the fork, its figure 2) and
//! what surface files often are (unwelded STL soups), so that the repair stages can be tested
//! against a known truth. All randomness comes from the caller's seeded generator.

use glam::DVec3;

use super::group_of;
use crate::geom::triangle;
use crate::options::OptionName;
use crate::random::SplitMix64;
use crate::surface::{Label, TriMesh};

/// Holes must keep at least this many edges between them and from the caps.
pub const HOLE_SEPARATION: usize = 4;

/// Punches `count` small holes into the free surface: each removes the triangles around one
/// vertex (its star, a disk of about six triangles) and the vertex itself, leaving one simple
/// boundary loop. Centres are drawn at random among interior free-surface vertices at least
/// [`HOLE_SEPARATION`] edges from the caps and from each other, so the result has exactly
/// `count` boundary loops. Fails with a message when fewer holes fit. O(n).
pub fn punch_holes(mesh: &mut TriMesh, count: usize, rng: &mut SplitMix64) -> Result<(), String> {
    let n = mesh.vertices.len();
    let neighbours = neighbour_lists(&mesh.triangles, n);
    let mut star_size = vec![0usize; n];
    for &v in mesh.triangles.iter().flatten() {
        star_size[v as usize] += 1;
    }
    let free = group_of(Label::Free);
    let cap_vertices: Vec<u32> = mesh
        .triangles
        .iter()
        .zip(&mesh.face_groups)
        .filter(|(_, &g)| g != free)
        .flat_map(|(t, _)| *t)
        .collect();
    // A closed fan around an interior vertex has as many triangles as neighbours.
    let mut blocked = within_distance(&neighbours, &cap_vertices, HOLE_SEPARATION - 1);
    let mut candidates: Vec<u32> = (0..n as u32)
        .filter(|&v| {
            let k = neighbours[v as usize].len();
            !blocked[v as usize] && k >= 3 && star_size[v as usize] == k
        })
        .collect();
    rng.shuffle(&mut candidates);
    let mut centres = Vec::with_capacity(count.min(n));
    for v in candidates {
        if centres.len() == count {
            break;
        }
        if blocked[v as usize] {
            continue;
        }
        centres.push(v);
        for u in within_distance_list(&neighbours, v, HOLE_SEPARATION - 1) {
            blocked[u as usize] = true;
        }
    }
    if centres.len() < count {
        return Err(format!(
            "only {} holes fit on the free surface (asked for {count}); raise {} or lower {}",
            centres.len(),
            OptionName::PhantomResolution,
            OptionName::Holes
        ));
    }
    remove_stars(mesh, &centres);
    Ok(())
}

/// Jitters every vertex that is not on a cap along its area-weighted normal by a uniform
/// random offset in `[-amplitude, amplitude]` mm. Caps, including their rims, stay exactly as
/// they were. O(n).
pub fn jitter(mesh: &mut TriMesh, amplitude: f64, rng: &mut SplitMix64) {
    let mut normals = vec![DVec3::ZERO; mesh.vertices.len()];
    let mut on_cap = vec![false; mesh.vertices.len()];
    let free = group_of(Label::Free);
    for (t, &g) in mesh.triangles.iter().zip(&mesh.face_groups) {
        let [a, b, c] = t.map(|v| mesh.vertices[v as usize]);
        let n = triangle::area_vector(a, b, c);
        for &v in t {
            normals[v as usize] += n;
            if g != free {
                on_cap[v as usize] = true;
            }
        }
    }
    for (v, p) in mesh.vertices.iter_mut().enumerate() {
        let offset = amplitude * rng.next_signed();
        if !on_cap[v] {
            *p += offset * normals[v].normalize_or_zero();
        }
    }
}

/// The same triangles with three vertices of their own each (a soup), positions bitwise
/// unchanged, groups kept. O(n).
pub fn unweld(mesh: &TriMesh) -> TriMesh {
    let mut vertices = Vec::with_capacity(3 * mesh.len());
    let mut triangles = Vec::with_capacity(mesh.len());
    for t in 0..mesh.len() {
        let base = vertices.len() as u32;
        vertices.extend(mesh.corners(t));
        triangles.push([base, base + 1, base + 2]);
    }
    TriMesh {
        vertices,
        triangles,
        face_groups: mesh.face_groups.clone(),
        groups: mesh.groups.clone(),
    }
}

fn neighbour_lists(triangles: &[[u32; 3]], n: usize) -> Vec<Vec<u32>> {
    let mut lists: Vec<Vec<u32>> = vec![Vec::new(); n];
    for t in triangles {
        for c in 0..3 {
            let (a, b) = (t[c], t[(c + 1) % 3]);
            for (x, y) in [(a, b), (b, a)] {
                if !lists[x as usize].contains(&y) {
                    lists[x as usize].push(y);
                }
            }
        }
    }
    lists
}

/// Marks every vertex within `radius` edges of any of `sources`.
fn within_distance(neighbours: &[Vec<u32>], sources: &[u32], radius: usize) -> Vec<bool> {
    let mut mark = vec![false; neighbours.len()];
    let mut frontier: Vec<u32> = Vec::new();
    for &s in sources {
        if !mark[s as usize] {
            mark[s as usize] = true;
            frontier.push(s);
        }
    }
    for _ in 0..radius {
        let mut next = Vec::new();
        for v in frontier {
            for &u in &neighbours[v as usize] {
                if !mark[u as usize] {
                    mark[u as usize] = true;
                    next.push(u);
                }
            }
        }
        frontier = next;
    }
    mark
}

/// The vertices within `radius` edges of `source` (including it).
fn within_distance_list(neighbours: &[Vec<u32>], source: u32, radius: usize) -> Vec<u32> {
    let mut seen = vec![source];
    let mut frontier = vec![source];
    for _ in 0..radius {
        let mut next = Vec::new();
        for v in frontier {
            for &u in &neighbours[v as usize] {
                if !seen.contains(&u) {
                    seen.push(u);
                    next.push(u);
                }
            }
        }
        frontier = next;
    }
    seen
}

/// Removes the triangles around each centre and the centres themselves, renumbering the
/// remaining vertices in their old order.
fn remove_stars(mesh: &mut TriMesh, centres: &[u32]) {
    let mut removed = vec![false; mesh.vertices.len()];
    for &c in centres {
        removed[c as usize] = true;
    }
    let mut new_index = vec![u32::MAX; mesh.vertices.len()];
    let mut vertices = Vec::with_capacity(mesh.vertices.len() - centres.len());
    for (v, p) in mesh.vertices.iter().enumerate() {
        if !removed[v] {
            new_index[v] = vertices.len() as u32;
            vertices.push(*p);
        }
    }
    let (triangles, face_groups): (Vec<[u32; 3]>, Vec<u32>) = mesh
        .triangles
        .iter()
        .zip(&mesh.face_groups)
        .filter(|(t, _)| !t.iter().any(|&v| removed[v as usize]))
        .map(|(t, &g)| (t.map(|v| new_index[v as usize]), g))
        .unzip();
    mesh.vertices = vertices;
    mesh.triangles = triangles;
    mesh.face_groups = face_groups;
}
