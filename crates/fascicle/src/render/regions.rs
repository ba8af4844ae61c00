//! The attachment regions of a labelled surface, as a picture shows them: each connected patch
//! of origin (or insertion) faces is one region (a head's tendon, say) with its own shade of
//! the attachment's colour, and every fascicle belongs to the origin region it starts from.
//!
//! Regions are the vertex-connected components of one label's triangles, ranked by area
//! (largest first, ties by first triangle): the rank picks the shade. Patches under
//! [`NAMED_AREA_FRACTION`] of their label's area are slivers, drawn but not named in the key.
//! O(T α(T)) for the regions and O(L log T) for the lines' heads (a BVH over the origin
//! faces); deterministic.

use glam::DVec3;

use crate::geom::bvh::Bvh;
use crate::geom::Label;
use crate::geom::{triangle, Aabb};
use crate::surface::topology::{connected_components, EdgeMap, HalfEdge};
use crate::surface::TriMesh;
use crate::trace::Fascicles;

/// Shades of the origin, one per head (orange, brown, amber; none near the warning red): the
/// first is [`super::ORIGIN_COLOR`].
pub const ORIGIN_SHADES: [[f32; 3]; 3] =
    [super::ORIGIN_COLOR, [0.58, 0.30, 0.04], [0.98, 0.78, 0.12]];
/// Shades of the insertion (blue, cyan, indigo): the first is [`super::INSERTION_COLOR`].
pub const INSERTION_SHADES: [[f32; 3]; 3] = [
    super::INSERTION_COLOR,
    [0.05, 0.68, 0.85],
    [0.38, 0.22, 0.78],
];

/// Patches smaller than this fraction of their label's area are not named in the key.
pub const NAMED_AREA_FRACTION: f64 = 0.02;

/// One connected patch of attachment faces.
#[derive(Debug, Clone, PartialEq)]
pub struct Region {
    pub label: Label,
    /// Its rank by area within its label (0: the largest).
    pub rank: usize,
    pub area: f64,
    pub color: [f32; 3],
}

impl Region {
    /// Whether the key names it (not a sliver).
    pub fn is_named(&self, label_area: f64) -> bool {
        self.area >= NAMED_AREA_FRACTION * label_area
    }
}

/// The attachment regions of a surface.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Regions {
    /// Origin regions then insertion regions, each by rank.
    pub regions: Vec<Region>,
    /// Per triangle, its region (`None` on free faces).
    pub of_triangle: Vec<Option<u32>>,
}

fn shade(label: Label, rank: usize) -> [f32; 3] {
    let shades = match label {
        Label::Origin => &ORIGIN_SHADES,
        _ => &INSERTION_SHADES,
    };
    shades[rank.min(shades.len() - 1)]
}

impl Regions {
    /// The regions of `surface` under `labels` (one per triangle).
    pub fn of_surface(surface: &TriMesh, labels: &[Label]) -> Regions {
        let mut out = Regions {
            regions: Vec::new(),
            of_triangle: vec![None; surface.len()],
        };
        for label in [Label::Origin, Label::Insertion] {
            let picked: Vec<usize> = (0..surface.len().min(labels.len()))
                .filter(|&t| labels[t] == label)
                .collect();
            let tris: Vec<[u32; 3]> = picked.iter().map(|&t| surface.triangles[t]).collect();
            let comps = connected_components(&tris, surface.vertices.len());
            let mut area = vec![0.0; comps.count];
            for (k, &t) in picked.iter().enumerate() {
                let [a, b, c] = surface.corners(t);
                area[comps.of_triangle[k] as usize] += triangle::area(a, b, c);
            }
            // Rank by area, ties by first triangle (the component numbering).
            let mut order: Vec<usize> = (0..comps.count).collect();
            order.sort_by(|&i, &j| area[j].total_cmp(&area[i]).then(i.cmp(&j)));
            let first = out.regions.len() as u32;
            let mut index_of = vec![0u32; comps.count];
            for (rank, &c) in order.iter().enumerate() {
                index_of[c] = first + rank as u32;
                out.regions.push(Region {
                    label,
                    rank,
                    area: area[c],
                    color: shade(label, rank),
                });
            }
            for (k, &t) in picked.iter().enumerate() {
                out.of_triangle[t] = Some(index_of[comps.of_triangle[k] as usize]);
            }
        }
        out
    }

    /// The total area of `label`'s faces.
    pub fn label_area(&self, label: Label) -> f64 {
        self.regions
            .iter()
            .filter(|r| r.label == label)
            .map(|r| r.area)
            .sum()
    }

    /// The key's entries: per label, its named regions, called `ORIGIN` when there is one and
    /// `ORIGIN 1`, `ORIGIN 2`, ... (by rank) when there are several.
    pub fn key(&self) -> Vec<(String, [f32; 3])> {
        let mut out = Vec::new();
        for (label, name) in [(Label::Origin, "ORIGIN"), (Label::Insertion, "INSERTION")] {
            let total = self.label_area(label);
            let named: Vec<&Region> = self
                .regions
                .iter()
                .filter(|r| r.label == label && r.is_named(total))
                .collect();
            match named.len() {
                0 => {}
                1 => out.push((name.to_string(), named[0].color)),
                _ => out.extend(
                    named
                        .iter()
                        .map(|r| (format!("{name} {}", r.rank + 1), r.color)),
                ),
            }
        }
        out
    }

    /// The rims of the regions: every surface edge between a region's face and a face that is
    /// not in it (or no face), as `(a, b, colour)`, in edge order. Drawn over the veil, they
    /// show an attachment seen edge-on (a flat cap from the side) and outline the others.
    pub fn rims(&self, surface: &TriMesh) -> Vec<(DVec3, DVec3, [f32; 3])> {
        let edges = EdgeMap::new(&surface.triangles);
        let mut out = Vec::new();
        for e in 0..edges.len() {
            let halves = edges.edge(e);
            let region =
                |h: &HalfEdge| self.of_triangle.get(h.triangle as usize).copied().flatten();
            let mut here: Vec<u32> = halves.iter().filter_map(region).collect();
            here.sort_unstable();
            here.dedup();
            for r in here {
                let inside = halves.iter().filter(|h| region(h) == Some(r)).count();
                if inside < halves.len() || halves.len() == 1 {
                    let [a, b] = edges.vertices(e);
                    let (a, b) = (surface.vertices[a as usize], surface.vertices[b as usize]);
                    out.push((a, b, self.regions[r as usize].color));
                }
            }
        }
        out
    }

    /// Per line of `fascicles` in `lines`, the origin region its first point lies on (the
    /// nearest origin face), `None` without origin faces or a finite first point.
    pub fn heads(
        &self,
        surface: &TriMesh,
        fascicles: &Fascicles,
        lines: &[usize],
    ) -> Vec<Option<u32>> {
        let origin: Vec<usize> = (0..self.of_triangle.len())
            .filter(|&t| {
                self.of_triangle[t].is_some_and(|r| self.regions[r as usize].label == Label::Origin)
            })
            .collect();
        let boxes: Vec<Aabb> = origin
            .iter()
            .map(|&t| Aabb::from_points(surface.corners(t).iter()))
            .collect();
        let bvh = Bvh::build(&boxes);
        lines
            .iter()
            .map(|&i| {
                let p: DVec3 = *fascicles.lines[i].points.first()?;
                if !p.is_finite() {
                    return None;
                }
                let (k, _) = bvh.nearest(p, f64::INFINITY, |k| {
                    let [a, b, c] = surface.corners(origin[k as usize]);
                    triangle::closest_point(p, a, b, c).0.distance_squared(p)
                })?;
                self.of_triangle[origin[k as usize]]
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::{cap_labels, capped_cylinder, fascicle, two_heads};
    use crate::trace::Termination;

    #[test]
    fn each_patch_is_a_region_ranked_by_area_with_its_own_shade() {
        let (s, labels) = two_heads();
        let r = Regions::of_surface(&s, &labels);
        let origins: Vec<&Region> = r
            .regions
            .iter()
            .filter(|x| x.label == Label::Origin)
            .collect();
        assert_eq!(origins.len(), 2);
        assert!(origins[0].area > origins[1].area);
        assert_eq!(origins[0].color, ORIGIN_SHADES[0]);
        assert_eq!(origins[1].color, ORIGIN_SHADES[1]);
        let names: Vec<String> = r.key().into_iter().map(|(n, _)| n).collect();
        assert_eq!(
            names,
            ["ORIGIN 1", "ORIGIN 2", "INSERTION 1", "INSERTION 2"]
        );
        // Free faces have no region; every attachment face has one of its label.
        for (t, &l) in labels.iter().enumerate() {
            match r.of_triangle[t] {
                None => assert_eq!(l, Label::Free),
                Some(k) => assert_eq!(r.regions[k as usize].label, l),
            }
        }
    }

    #[test]
    fn a_line_belongs_to_the_origin_it_starts_from() {
        let (s, labels) = two_heads();
        let r = Regions::of_surface(&s, &labels);
        let lines = Fascicles {
            lines: vec![
                fascicle(
                    vec![DVec3::new(1.0, 0.0, 30.0), DVec3::new(1.0, 0.0, 0.0)],
                    Termination::ReachedInsertion,
                ),
                fascicle(
                    vec![DVec3::new(20.5, 0.5, 30.0), DVec3::new(20.5, 0.5, 0.0)],
                    Termination::ReachedInsertion,
                ),
                fascicle(vec![DVec3::NAN], Termination::Stalled),
            ],
        };
        let heads = r.heads(&s, &lines, &[0, 1, 2]);
        let rank = |h: Option<u32>| h.map(|k| r.regions[k as usize].rank);
        assert_eq!(
            heads.iter().map(|&h| rank(h)).collect::<Vec<_>>(),
            [Some(0), Some(1), None]
        );
    }

    #[test]
    fn the_rims_of_two_caps_are_their_polygons() {
        let (s, labels) = two_heads();
        let r = Regions::of_surface(&s, &labels);
        let rims = r.rims(&s);
        // Four caps of 24 sides each, every rim edge at its cap's height and radius.
        assert_eq!(rims.len(), 4 * 24);
        for (a, b, _) in &rims {
            assert!(a.z == b.z && (a.z == 0.0 || a.z == 30.0), "{a} {b}");
        }
        let orange = rims.iter().filter(|x| x.2 == ORIGIN_SHADES[0]).count();
        assert_eq!(orange, 24);
    }

    #[test]
    fn one_patch_per_label_is_named_plainly_and_slivers_are_not_named() {
        let s = capped_cylinder(5.0, 30.0, 24, 30);
        let mut labels = cap_labels(&s, Label::Origin, Label::Free);
        let names = |labels: &[Label]| -> Vec<String> {
            Regions::of_surface(&s, labels)
                .key()
                .into_iter()
                .map(|(n, _)| n)
                .collect()
        };
        assert_eq!(names(&labels), ["ORIGIN"]);
        // One side triangle far from the cap, labelled origin: a sliver, drawn unnamed.
        let side = (0..s.len())
            .find(|&t| labels[t] == Label::Free && s.corners(t).iter().all(|p| p.z < 10.0))
            .unwrap();
        labels[side] = Label::Origin;
        let r = Regions::of_surface(&s, &labels);
        assert_eq!(
            r.regions
                .iter()
                .filter(|x| x.label == Label::Origin)
                .count(),
            2
        );
        assert_eq!(names(&labels), ["ORIGIN"]);
    }
}
