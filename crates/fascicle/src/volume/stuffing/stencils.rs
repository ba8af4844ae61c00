//! The stencils: every lattice tet to 0–3 output tets from its vertex signs, quadrilaterals
//! split by the paper's rules so that neighbours agree.

use super::*;

/// The stencil stage: lattice signs and cut points to output tets.
pub(super) struct Stencils<'a, L: Lattice> {
    pub(super) lattice: &'a L,
    pub(super) state: &'a [i8],
    pub(super) cuts: &'a [Cut],
    /// Inside vertices of the kept component.
    pub(super) main: &'a [bool],
    /// Number of lattice vertices: cut point `i` is node `nv + i`.
    pub(super) nv: u32,
}

impl<L: Lattice> Stencils<'_, L> {
    /// Every output tet (node ids before compaction), positively oriented in the reference
    /// configuration; the number of dropped tets and of stencil failures.
    pub(super) fn all_tets(&self, progress: &dyn Progress) -> (Vec<[u32; 4]>, usize, usize) {
        let slabs: Vec<(Vec<[u32; 4]>, usize, usize)> = (0..self.lattice.tet_groups())
            .into_par_iter()
            .map(|g| {
                let mut out = Vec::new();
                let mut background = Vec::new();
                let (mut dropped, mut failures) = (0, 0);
                self.lattice.group_tets(g, &mut background);
                for &tet in &background {
                    match self.stencil(tet, &mut out) {
                        Ok(true) => {}
                        Ok(false) => dropped += 1,
                        Err(()) => failures += 1,
                    }
                }
                progress.advance(1);
                (out, dropped, failures)
            })
            .collect();
        let total = slabs.iter().map(|s| s.0.len()).sum();
        let mut tets = Vec::with_capacity(total);
        let (mut dropped, mut failures) = (0, 0);
        for (t, d, f) in slabs {
            tets.extend(t);
            dropped += d;
            failures += f;
        }
        (tets, dropped, failures)
    }

    /// Appends the tets of one BCC tet; `Ok(false)` when they belong to a dropped component.
    pub(super) fn stencil(&self, tet: [u32; 4], out: &mut Vec<[u32; 4]>) -> Result<bool, ()> {
        let s = tet.map(|v| self.state[v as usize]);
        let plus = s.iter().filter(|&&x| x == PLUS).count();
        if plus == 0 {
            return Ok(true);
        }
        let anchor = tet[s.iter().position(|&x| x == PLUS).unwrap_or(0)];
        if !self.main[anchor as usize] {
            return Ok(false);
        }
        let minus = s.iter().filter(|&&x| x == MINUS).count();
        let zero = 4 - plus - minus;
        let pick = |sign: i8| -> Vec<u32> {
            tet.iter()
                .zip(&s)
                .filter(|(_, &x)| x == sign)
                .map(|(&v, _)| v)
                .collect()
        };
        let start = out.len();
        match (plus, zero, minus) {
            (_, _, 0) => out.push(tet),
            (1, 0, 3) => {
                let p = pick(PLUS)[0];
                let n = pick(MINUS);
                out.push([
                    p,
                    self.cut(p, n[0])?,
                    self.cut(p, n[1])?,
                    self.cut(p, n[2])?,
                ]);
            }
            (1, 1, 2) => {
                let (p, z, n) = (pick(PLUS)[0], pick(ZERO)[0], pick(MINUS));
                out.push([p, z, self.cut(p, n[0])?, self.cut(p, n[1])?]);
            }
            (1, 2, 1) => {
                let (p, z, n) = (pick(PLUS)[0], pick(ZERO), pick(MINUS)[0]);
                out.push([p, z[0], z[1], self.cut(p, n)?]);
            }
            (2, 1, 1) => {
                let (pp, z, n) = (pick(PLUS), pick(ZERO)[0], pick(MINUS)[0]);
                let (x, y) = self.quad_diagonal(pp[0], pp[1], n);
                let (cx, cy) = (self.cut(x, n)?, self.cut(y, n)?);
                out.push([x, y, cy, z]);
                out.push([x, cy, cx, z]);
            }
            (3, 0, 1) => {
                let (pp, n) = (pick(PLUS), pick(MINUS)[0]);
                let top = [pp[0], pp[1], pp[2]];
                let bottom = [
                    self.cut(pp[0], n)?,
                    self.cut(pp[1], n)?,
                    self.cut(pp[2], n)?,
                ];
                let mut from = [[false; 3]; 3];
                for (a, b) in [(0, 1), (0, 2), (1, 2)] {
                    let (x, _) = self.quad_diagonal(top[a], top[b], n);
                    from[a][b] = x == top[a];
                    from[b][a] = !from[a][b];
                }
                split_prism(top, bottom, from, out)?;
            }
            (2, 0, 2) => {
                let (pp, nn) = (pick(PLUS), pick(MINUS));
                let (a, b, v, w) = (pp[0], pp[1], nn[0], nn[1]);
                let top = [a, self.cut(a, v)?, self.cut(a, w)?];
                let bottom = [b, self.cut(b, v)?, self.cut(b, w)?];
                let mut from = [[false; 3]; 3];
                let (xv, _) = self.quad_diagonal(a, b, v);
                let (xw, _) = self.quad_diagonal(a, b, w);
                from[0][1] = xv == a;
                from[1][0] = !from[0][1];
                from[0][2] = xw == a;
                from[2][0] = !from[0][2];
                // The inner quad (verticals 1 and 2) is free unless a cycle must be avoided.
                let one_to_two = if from[0][1] && !from[0][2] {
                    // 0→1 and 2→0: 1→2 would close the cycle 0→1→2→0.
                    false
                } else if !from[0][1] && from[0][2] {
                    true
                } else {
                    // Free: the shorter diagonal of the inner quad.
                    let p = |i: u32| self.reference(i);
                    (p(top[1]) - p(bottom[2])).length_squared()
                        <= (p(top[2]) - p(bottom[1])).length_squared()
                };
                from[1][2] = one_to_two;
                from[2][1] = !one_to_two;
                split_prism(top, bottom, from, out)?;
            }
            _ => return Err(()),
        }
        for t in &mut out[start..] {
            self.orient(t);
        }
        Ok(true)
    }

    /// The node of the cut point on edge `uv`.
    #[inline]
    pub(super) fn cut(&self, u: u32, v: u32) -> Result<u32, ()> {
        let key = self.lattice.edge(u, v).ok_or(())?.key;
        let i = self
            .cuts
            .binary_search_by_key(&key, |c| c.key)
            .map_err(|_| ())?;
        Ok(self.nv + i as u32)
    }

    /// Which diagonal splits the quadrilateral left of face `(a, b, v)`: see
    /// [`Lattice::quad_diagonal`].
    #[inline]
    pub(super) fn quad_diagonal(&self, a: u32, b: u32, v: u32) -> (u32, u32) {
        self.lattice.quad_diagonal(a, b, v)
    }

    /// Reference position of a node: its lattice position, or its cut point on the edge.
    #[inline]
    pub(super) fn reference(&self, node: u32) -> DVec3 {
        if node < self.nv {
            self.lattice.position(node)
        } else {
            self.cuts[(node - self.nv) as usize].on_edge
        }
    }

    /// Orients a tet positively in the reference configuration.
    #[inline]
    pub(super) fn orient(&self, t: &mut [u32; 4]) {
        let [a, b, c, d] = t.map(|n| self.reference(n));
        if tet_signed_volume(a, b, c, d) < 0.0 {
            t.swap(2, 3);
        }
    }
}

/// Splits the prism with triangles `top` and `bottom` (`top[i]` above `bottom[i]`) into three
/// tets; `from[i][j]` says the diagonal of quad `(i, j)` runs from `top[i]` to `bottom[j]`.
/// The diagonals must not form a cycle.
pub(super) fn split_prism(
    top: [u32; 3],
    bottom: [u32; 3],
    from: [[bool; 3]; 3],
    out: &mut Vec<[u32; 4]>,
) -> Result<(), ()> {
    // A source has both of its diagonals leaving it, a sink none.
    let out_degree = |i: usize| (0..3).filter(|&j| j != i && from[i][j]).count();
    let s = (0..3).find(|&i| out_degree(i) == 2).ok_or(())?;
    let t = (0..3).find(|&i| out_degree(i) == 0).ok_or(())?;
    let m = 3 - s - t;
    out.push([top[s], top[m], top[t], bottom[t]]);
    out.push([top[s], top[m], bottom[m], bottom[t]]);
    out.push([top[s], bottom[s], bottom[m], bottom[t]]);
    Ok(())
}
