//! `streamlines.geo`: the fascicles as Gmsh geometry, one curve per fascicle, as the paper's
//! streamline converter wrote them for merging over the muscle surface.
//!
//! Points are numbered consecutively from 1 over all fascicles in order; fascicle `k`
//! (0-based) is curve `k + 1`, a `Spline` (Catmull–Rom through the points, the default) or a
//! `BSpline` (the points as control polygon). Consecutive points closer than 1e-9 of the
//! fascicles' bounding-box diagonal are merged (Gmsh would fuse them at its geometry
//! tolerance and reject the degenerate curve); a fascicle left with fewer than two points
//! gets a comment instead of a curve. Optional `Physical Curve` groups collect the curves by
//! [`Termination`] name. Numbers use the shortest exact decimal form: deterministic and
//! lossless. O(points).

use std::io::{self, Write};
use std::path::Path;

use glam::DVec3;

use crate::error::Result;
use crate::geom::Aabb;
use crate::io::text::{write_items, Text};
use crate::io::write_atomic;
use crate::trace::{Fascicles, Termination};
use rayon::prelude::*;

/// The Gmsh curve type written per fascicle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum GeoCurve {
    /// `Spline`: interpolates every point.
    #[default]
    Spline,
    /// `BSpline`: the points are the control polygon (smoother, does not pass through them).
    BSpline,
}

/// Options of [`write_streamlines_geo`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
pub struct GeoOptions {
    pub curve: GeoCurve,
    /// Write a `Physical Curve` group per termination reason present.
    pub physical_groups: bool,
}

/// The points of a line with near-duplicates merged; the last point is always kept (it
/// replaces a kept point it is too close to, unless that is the first).
fn distinct_points(points: &[DVec3], tolerance: f64) -> Vec<DVec3> {
    let mut out: Vec<DVec3> = Vec::with_capacity(points.len());
    for (i, &p) in points.iter().enumerate() {
        let close = out.last().is_some_and(|q| q.distance(p) <= tolerance);
        if !close {
            out.push(p);
        } else if i + 1 == points.len() && out.len() > 1 {
            out.pop();
            out.push(p);
        }
    }
    out
}

/// Appends a Gmsh list, compressing runs of consecutive tags to `a:b`.
fn tag_list(t: &mut Text, tags: &[usize]) {
    let mut i = 0;
    while i < tags.len() {
        let mut j = i;
        while j + 1 < tags.len() && tags[j + 1] == tags[j] + 1 {
            j += 1;
        }
        if i > 0 {
            t.str(", ");
        }
        t.uint(tags[i]);
        if j > i {
            t.str(":").uint(tags[j]);
        }
        i = j + 1;
    }
}

/// Writes `fascicles` as Gmsh geometry (see the module documentation): the points of each
/// fascicle are numbered from a prefix sum, so fascicles are formatted in parallel and
/// written in order ([`write_items`]).
pub fn write_streamlines_geo(
    w: &mut dyn Write,
    fascicles: &Fascicles,
    options: &GeoOptions,
) -> io::Result<()> {
    let bounds = fascicles
        .lines
        .iter()
        .fold(Aabb::empty(), |b, l| b.union(Aabb::from_points(&l.points)));
    let tolerance = 1e-9 * bounds.diagonal();
    let keyword = match options.curve {
        GeoCurve::Spline => "Spline",
        GeoCurve::BSpline => "BSpline",
    };
    writeln!(
        w,
        "// fascicle {}: {} fascicles, curve k+1 is fascicle k",
        crate::VERSION,
        fascicles.lines.len()
    )?;
    let distinct: Vec<Vec<DVec3>> = fascicles
        .lines
        .par_iter()
        .map(|l| distinct_points(&l.points, tolerance))
        .collect();
    // (first point number, points) per fascicle; lines of fewer than two points get none.
    let mut next_point = 1usize;
    let numbered: Vec<(usize, &[DVec3])> = distinct
        .iter()
        .map(|points| {
            let first = next_point;
            if points.len() >= 2 {
                next_point += points.len();
            }
            (first, points.as_slice())
        })
        .collect();
    write_items(w, &numbered, |t, k, &(first, points)| {
        if points.len() < 2 {
            t.str("// fascicle ")
                .uint(k)
                .str(": fewer than two distinct points, no curve\n");
            return;
        }
        for (i, &p) in points.iter().enumerate() {
            t.str("Point(").uint(first + i).str(") = {");
            t.point(p, ", ").str("};\n");
        }
        t.str(keyword).str("(").uint(k + 1).str(") = {");
        t.uint(first);
        t.str(":").uint(first + points.len() - 1).str("};\n");
    })?;
    if options.physical_groups {
        let mut groups: Vec<(Termination, Vec<usize>)> = Vec::new();
        for (k, (line, points)) in fascicles.lines.iter().zip(&distinct).enumerate() {
            if points.len() < 2 {
                continue;
            }
            match groups.iter_mut().find(|(t, _)| *t == line.termination) {
                Some((_, tags)) => tags.push(k + 1),
                None => groups.push((line.termination, vec![k + 1])),
            }
        }
        groups.sort_by_key(|(t, _)| *t);
        let mut t = Text::new();
        for (termination, tags) in &groups {
            t.str("Physical Curve(\"")
                .str(termination.name())
                .str("\", ");
            t.uint(termination.code() as usize + 1).str(") = {");
            tag_list(&mut t, tags);
            t.str("};\n");
        }
        t.flush_to(w)?;
    }
    Ok(())
}

/// Writes `streamlines.geo` to `path` atomically.
pub fn write_streamlines_geo_file(
    path: &Path,
    fascicles: &Fascicles,
    options: &GeoOptions,
) -> Result<()> {
    write_atomic(path, |w| write_streamlines_geo(w, fascicles, options))
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::trace::Fascicle;

    fn line(points: Vec<DVec3>, termination: Termination) -> Fascicle {
        let n = points.len();
        let arc = crate::geom::polyline::arc_lengths(&points);
        Fascicle {
            points,
            potential: vec![0.5; n],
            arc_length: arc,
            termination,
        }
    }

    pub(crate) fn sample() -> Fascicles {
        Fascicles {
            lines: vec![
                line(
                    vec![
                        DVec3::new(0.0, 0.0, 10.0),
                        DVec3::new(0.0, 0.5, 5.0),
                        DVec3::ZERO,
                    ],
                    Termination::ReachedInsertion,
                ),
                line(vec![DVec3::X], Termination::Stalled),
                line(
                    vec![DVec3::new(1.0, 1.0, 10.0), DVec3::new(1.0, 1.0, 3.25e-7)],
                    Termination::ReachedInsertion,
                ),
                line(
                    vec![DVec3::Y, DVec3::Y * 2.0, DVec3::Y * 2.0, DVec3::Y * 3.0],
                    Termination::LeftVolume,
                ),
            ],
        }
    }

    type Parsed = (Vec<(usize, DVec3)>, Vec<(usize, Vec<usize>)>);

    /// Parses `Point(tag) = {x, y, z};` lines and `Spline(tag) = {...};` lists.
    fn parse(text: &str) -> Parsed {
        let mut points = Vec::new();
        let mut curves = Vec::new();
        let expand = |list: &str| -> Vec<usize> {
            list.split(',')
                .flat_map(|item| {
                    let item = item.trim();
                    match item.split_once(':') {
                        Some((a, b)) => {
                            (a.parse::<usize>().unwrap()..=b.parse::<usize>().unwrap()).collect()
                        }
                        None => vec![item.parse().unwrap()],
                    }
                })
                .collect()
        };
        for l in text.lines() {
            let inner = |l: &str| l[l.find('{').unwrap() + 1..l.rfind('}').unwrap()].to_string();
            let tag = |l: &str| l[l.find('(').unwrap() + 1..l.find(')').unwrap()].to_string();
            if l.starts_with("Point(") {
                let v: Vec<f64> = inner(l)
                    .split(',')
                    .map(|x| x.trim().parse().unwrap())
                    .collect();
                points.push((tag(l).parse().unwrap(), DVec3::new(v[0], v[1], v[2])));
            } else if l.starts_with("Spline(") || l.starts_with("BSpline(") {
                curves.push((tag(l).parse().unwrap(), expand(&inner(l))));
            }
        }
        (points, curves)
    }

    #[test]
    fn geo_has_one_curve_per_fascicle_through_its_points() {
        let f = sample();
        let mut out = Vec::new();
        write_streamlines_geo(&mut out, &f, &GeoOptions::default()).unwrap();
        let text = String::from_utf8(out).unwrap();
        let (points, curves) = parse(&text);
        // Line 1 has one point (no curve); line 3 has a duplicate point merged.
        assert_eq!(points.len(), 3 + 2 + 3);
        assert_eq!(
            curves.iter().map(|c| c.0).collect::<Vec<_>>(),
            vec![1, 3, 4]
        );
        assert_eq!(
            points.iter().map(|p| p.0).collect::<Vec<_>>(),
            (1..=8).collect::<Vec<_>>()
        );
        for (tag, list) in &curves {
            let l = &f.lines[tag - 1];
            let coords: Vec<DVec3> = list.iter().map(|&p| points[p - 1].1).collect();
            assert_eq!(coords[0], l.points[0]);
            assert_eq!(coords.last(), l.points.last());
        }
        assert_eq!(points[4].1.z, 3.25e-7, "numbers are exact");
        assert!(text.contains("fewer than two distinct points"));
        assert!(!text.contains("Physical"));
    }

    #[test]
    fn physical_groups_collect_curves_by_termination() {
        let mut f = sample();
        f.lines.push(f.lines[0].clone());
        let mut out = Vec::new();
        let o = GeoOptions {
            curve: GeoCurve::BSpline,
            physical_groups: true,
        };
        write_streamlines_geo(&mut out, &f, &o).unwrap();
        let text = String::from_utf8(out).unwrap();
        assert!(text.contains("BSpline(5) = {9:11};"), "{text}");
        assert!(text.contains("Physical Curve(\"reached_insertion\", 1) = {1, 3, 5};"));
        assert!(text.contains("Physical Curve(\"left_volume\", 2) = {4};"));
        assert!(!text.contains("stalled"));
    }
}
