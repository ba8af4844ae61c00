//! The tet mesh being conformed, as local moves and edge splits edit it.

use std::collections::BTreeMap;

use glam::DVec3;
use rayon::prelude::*;

use super::{holds_corner, PatchSet};
use crate::volume::improve::tet_quality;

/// The tet mesh being conformed: tets and boundary faces around each node, for local moves
/// and edge splits.
pub(super) struct Editable {
    pub(super) nodes: Vec<DVec3>,
    pub(super) tets: Vec<[u32; 4]>,
    pub(super) faces: Vec<[u32; 3]>,
    node_tets: Vec<Vec<u32>>,
    node_faces: BTreeMap<u32, Vec<u32>>,
}

impl Editable {
    pub(super) fn new(
        nodes: &mut Vec<DVec3>,
        tets: &mut Vec<[u32; 4]>,
        faces: &mut Vec<[u32; 3]>,
    ) -> Self {
        let nodes = std::mem::take(nodes);
        let tets = std::mem::take(tets);
        let faces = std::mem::take(faces);
        let mut node_tets = vec![Vec::new(); nodes.len()];
        for (i, t) in tets.iter().enumerate() {
            for &n in t {
                node_tets[n as usize].push(i as u32);
            }
        }
        let mut node_faces: BTreeMap<u32, Vec<u32>> = BTreeMap::new();
        for (i, f) in faces.iter().enumerate() {
            for &n in f {
                node_faces.entry(n).or_default().push(i as u32);
            }
        }
        Editable {
            nodes,
            tets,
            faces,
            node_tets,
            node_faces,
        }
    }

    pub(super) fn finish(
        self,
        nodes: &mut Vec<DVec3>,
        tets: &mut Vec<[u32; 4]>,
        faces: &mut Vec<[u32; 3]>,
    ) {
        *nodes = self.nodes;
        *tets = self.tets;
        *faces = self.faces;
    }

    /// Undirected boundary edges, sorted.
    pub(super) fn boundary_edges(&self) -> Vec<(u32, u32)> {
        let mut edges = crate::geom::edges::sorted_face_edges(&self.faces);
        edges.dedup();
        edges
    }

    /// The boundary faces that hold a corner ([`holds_corner`]).
    pub(super) fn corner_faces(&self, sets: &BTreeMap<u32, PatchSet>) -> Vec<u32> {
        (0..self.faces.len() as u32)
            .into_par_iter()
            .filter(|&f| holds_corner(sets, self.faces[f as usize]))
            .collect()
    }

    pub(super) fn has_boundary_edge(&self, u: u32, v: u32) -> bool {
        self.node_faces
            .get(&u)
            .is_some_and(|fs| fs.iter().any(|&f| self.faces[f as usize].contains(&v)))
    }

    pub(super) fn worst_quality(&self, tets: impl Iterator<Item = [u32; 4]>) -> f64 {
        tets.map(|t| {
            let [a, b, c, d] = t.map(|k| self.nodes[k as usize]);
            tet_quality(a, b, c, d)
        })
        .fold(f64::INFINITY, f64::min)
    }

    /// Moves node `n` to `q` if every tet around it keeps a quality of at least `floor`.
    pub(super) fn try_move(&mut self, n: u32, q: DVec3, floor: f64) -> bool {
        let old = self.nodes[n as usize];
        self.nodes[n as usize] = q;
        let star = &self.node_tets[n as usize];
        let worst = self.worst_quality(star.iter().map(|&t| self.tets[t as usize]));
        if worst < floor {
            self.nodes[n as usize] = old;
            return false;
        }
        true
    }

    /// Splits edge `uv` at the new node `q` (every tet and boundary face holding it becomes
    /// two) if every new tet has a quality of at least `floor`; returns the new node.
    pub(super) fn try_split(&mut self, u: u32, v: u32, q: DVec3, floor: f64) -> Option<u32> {
        let around: Vec<u32> = self.node_tets[u as usize]
            .iter()
            .copied()
            .filter(|&t| self.tets[t as usize].contains(&v))
            .collect();
        let w = self.nodes.len() as u32;
        let replace = |t: [u32; 4], from: u32| t.map(|k| if k == from { w } else { k });
        self.nodes.push(q);
        let halves = around.iter().flat_map(|&t| {
            let t = self.tets[t as usize];
            [replace(t, u), replace(t, v)]
        });
        if self.worst_quality(halves) < floor {
            self.nodes.pop();
            return None;
        }
        self.node_tets.push(Vec::new());
        for t in around {
            let old = self.tets[t as usize];
            let (a, b) = (replace(old, v), replace(old, u));
            self.tets[t as usize] = a;
            let new = self.tets.len() as u32;
            self.tets.push(b);
            // t no longer holds v; the new tet holds w instead of u.
            self.node_tets[v as usize].retain(|&x| x != t);
            self.node_tets[v as usize].push(new);
            for k in b {
                if k != u && k != v && k != w {
                    self.node_tets[k as usize].push(new);
                }
            }
            self.node_tets[w as usize].extend([t, new]);
        }
        let faces: Vec<u32> = self.node_faces[&u]
            .iter()
            .copied()
            .filter(|&f| self.faces[f as usize].contains(&v))
            .collect();
        for f in faces {
            let old = self.faces[f as usize];
            let swap = |from: u32| old.map(|k| if k == from { w } else { k });
            self.faces[f as usize] = swap(v);
            let new = self.faces.len() as u32;
            self.faces.push(swap(u));
            let vf = self.node_faces.get_mut(&v).expect("v is on the boundary");
            vf.retain(|&x| x != f);
            vf.push(new);
            for k in swap(u) {
                if k != v && k != w {
                    self.node_faces.entry(k).or_default().push(new);
                }
            }
            self.node_faces.entry(w).or_default().extend([f, new]);
        }
        Some(w)
    }
}
