//! A tendon the user gives (`--tendon plane:z>=240,file:distal.stl`): half-spaces and closed
//! surfaces whose inside is tendon, instead of the thin ends found from the cross-sections.
//!
//! A tet is tendon when its centroid lies in one of the regions; a fascicle's muscle length is
//! the part of it outside them, each step split where it crosses a region's border (found by
//! bisection to 1/1024 of the step; exact for a half-space up to that). A closed surface's
//! inside is where its winding number exceeds one half ([`FastWindingNumber`]), so a surface
//! with small holes still works. O((tets + points) log n) for n triangles of the surfaces.

use std::fmt;
use std::path::PathBuf;
use std::str::FromStr;

use glam::DVec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::{Tendon, TendonEnd, TendonOptions, TendonReport};
use crate::error::{Error, Result};
use crate::field::Field;
use crate::geom::{FastWindingNumber, SurfaceIndex};
use crate::options::OptionName;
use crate::surface::TriMesh;
use crate::trace::Fascicles;

/// One region of a given tendon.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TendonSpec {
    /// The half-space `x[axis] >= value` (or `<=`): `plane:z>=240`.
    Plane {
        axis: usize,
        at_least: bool,
        value: f64,
    },
    /// The inside of a closed surface in a file: `file:PATH`.
    File(PathBuf),
}

const AXES: [&str; 3] = ["x", "y", "z"];

impl FromStr for TendonSpec {
    type Err = Error;

    fn from_str(text: &str) -> Result<Self> {
        let bad = || {
            Error::option(
                OptionName::Tendon,
                format!(
                    "{text:?}: expected auto, off, or a comma-separated list of plane:z>=VALUE, \
                     plane:x<=VALUE (the half-space that is tendon) and file:PATH (a closed \
                     surface whose inside is tendon)"
                ),
            )
        };
        let text = text.trim();
        if let Some(path) = text.strip_prefix("file:") {
            if path.trim().is_empty() {
                return Err(bad());
            }
            return Ok(TendonSpec::File(PathBuf::from(path.trim())));
        }
        let cond = text.strip_prefix("plane:").ok_or_else(bad)?;
        let (at_least, (axis, value)) = match cond.split_once(">=") {
            Some(parts) => (true, parts),
            None => (false, cond.split_once("<=").ok_or_else(bad)?),
        };
        let axis = AXES
            .iter()
            .position(|a| a.eq_ignore_ascii_case(axis.trim()))
            .ok_or_else(bad)?;
        let value: f64 = value.trim().parse().map_err(|_| bad())?;
        if !value.is_finite() {
            return Err(bad());
        }
        Ok(TendonSpec::Plane {
            axis,
            at_least,
            value,
        })
    }
}

impl fmt::Display for TendonSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TendonSpec::Plane {
                axis,
                at_least,
                value,
            } => write!(
                f,
                "plane:{}{}{value}",
                AXES[*axis],
                if *at_least { ">=" } else { "<=" }
            ),
            TendonSpec::File(p) => write!(f, "file:{}", p.display()),
        }
    }
}

/// Parses a comma-separated list of specs (see [`TendonSpec`]).
pub fn parse_specs(text: &str) -> Result<Vec<TendonSpec>> {
    text.split(',').map(str::parse).collect()
}

/// The regions of a given tendon, with their surfaces read.
pub struct GivenTendon {
    specs: Vec<TendonSpec>,
    surfaces: Vec<TriMesh>,
}

impl GivenTendon {
    /// Reads the surfaces of `specs`. Errors: a file that cannot be read or holds no
    /// triangles, named with the option.
    pub fn load(specs: &[TendonSpec]) -> Result<Self> {
        let mut surfaces = Vec::new();
        for spec in specs {
            if let TendonSpec::File(path) = spec {
                let mesh = crate::surface::io::read_surface(path).map_err(|e| {
                    Error::option(OptionName::Tendon, format!("file:{}: {e}", path.display()))
                })?;
                if mesh.is_empty() {
                    return Err(Error::option(
                        OptionName::Tendon,
                        format!("file:{}: the surface has no triangles", path.display()),
                    ));
                }
                surfaces.push(mesh);
            }
        }
        Ok(GivenTendon {
            specs: specs.to_vec(),
            surfaces,
        })
    }

    /// Runs `f` with the inside test of the regions (built once: a BVH and winding-number
    /// dipoles per surface).
    fn with_inside<R>(&self, f: impl FnOnce(&(dyn Fn(DVec3) -> bool + Sync)) -> R) -> R {
        let indices: Vec<SurfaceIndex> = self.surfaces.iter().map(SurfaceIndex::new).collect();
        let numbers: Vec<FastWindingNumber> = indices
            .iter()
            .map(|i| FastWindingNumber::new(i, crate::geom::winding_number::DEFAULT_BETA))
            .collect();
        let planes: Vec<(usize, bool, f64)> = self
            .specs
            .iter()
            .filter_map(|s| match *s {
                TendonSpec::Plane {
                    axis,
                    at_least,
                    value,
                } => Some((axis, at_least, value)),
                TendonSpec::File(_) => None,
            })
            .collect();
        let inside = move |p: DVec3| {
            planes.iter().any(|&(axis, at_least, value)| {
                if at_least {
                    p[axis] >= value
                } else {
                    p[axis] <= value
                }
            }) || numbers.iter().any(|w| w.winding_number(p) > 0.5)
        };
        f(&inside)
    }

    /// The specs as written, comma-separated.
    pub fn text(&self) -> String {
        self.specs
            .iter()
            .map(|s| s.to_string())
            .collect::<Vec<_>>()
            .join(",")
    }

    /// Classifies the tets of `field` and measures every fascicle's muscle arc length (see
    /// the module documentation). Errors: regions that hold every tet. Warnings: regions that
    /// hold none.
    pub fn classify(
        &self,
        field: &Field,
        fascicles: &Fascicles,
    ) -> Result<(Tendon, MuscleArcs, Vec<String>)> {
        self.with_inside(|inside| {
            let mesh = &field.mesh;
            let is_tendon: Vec<bool> = (0..mesh.tets.len())
                .into_par_iter()
                .map(|t| {
                    inside(
                        mesh.tets[t]
                            .iter()
                            .map(|&n| mesh.nodes[n as usize])
                            .sum::<DVec3>()
                            / 4.0,
                    )
                })
                .collect();
            let count = is_tendon.iter().filter(|&&x| x).count();
            if count == mesh.tets.len() {
                return Err(Error::option(
                    OptionName::Tendon,
                    format!(
                        "{}: the tendon covers the whole muscle (all {count} tets); give the \
                         half-space or surface that holds only the tendon",
                        self.text()
                    ),
                ));
            }
            let mut warnings = Vec::new();
            if count == 0 {
                warnings.push(format!(
                    "{} {}: no tet of the muscle lies in the tendon; every tet is muscle",
                    OptionName::Tendon,
                    self.text()
                ));
            }
            let arcs = MuscleArcs(
                fascicles
                    .lines
                    .par_iter()
                    .map(|l| muscle_arc_length(&l.points, inside))
                    .collect(),
            );
            let report = self.report(field, &is_tendon);
            Ok((Tendon { is_tendon, report }, arcs, warnings))
        })
    }

    fn report(&self, field: &Field, is_tendon: &[bool]) -> TendonReport {
        let mesh = &field.mesh;
        let (mut tendon_volume, mut belly_volume) = (0.0, 0.0);
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for (t, &tendon) in is_tendon.iter().enumerate() {
            let v = mesh.tet_volume(t).abs();
            if tendon {
                tendon_volume += v;
            } else {
                belly_volume += v;
                for &n in &mesh.tets[t] {
                    lo = lo.min(field.potential[n as usize]);
                    hi = hi.max(field.potential[n as usize]);
                }
            }
        }
        let (umin, umax) = field
            .potential
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &u| {
                (a.min(u), b.max(u))
            });
        let origin_high = field.fiber_sign() > 0.0;
        let end = |high: bool| {
            // The end is tendon when the tets at its potential are.
            let level = if high { umax } else { umin };
            let tol = 1e-9 * (umax - umin).abs().max(f64::MIN_POSITIVE);
            let (mut tendon, mut all) = (0.0, 0.0);
            for (t, &is) in is_tendon.iter().enumerate() {
                if mesh.tets[t]
                    .iter()
                    .any(|&n| (field.potential[n as usize] - level).abs() <= tol)
                {
                    let v = mesh.tet_volume(t).abs();
                    all += v;
                    if is {
                        tendon += v;
                    }
                }
            }
            let is = all > 0.0 && tendon > 0.5 * all;
            TendonEnd {
                tendon: is,
                length_mm: 0.0,
                area_mm2: 0.0,
                diameter_mm: 0.0,
                thin_length_mm: 0.0,
                min_area_share: 1.0,
                enclosed_mm3: 0.0,
                why: format!(
                    "given by {} {}: {:.0}% of the volume at this end lies in it",
                    OptionName::Tendon,
                    self.text(),
                    if all > 0.0 { 100.0 * tendon / all } else { 0.0 }
                ),
            }
        };
        let total = tendon_volume + belly_volume;
        TendonReport {
            options: TendonOptions::default(),
            belly_area_mm2: 0.0,
            origin: end(origin_high),
            insertion: end(!origin_high),
            belly_potential: if lo <= hi { [lo, hi] } else { [umin, umax] },
            tendon_tets: is_tendon.iter().filter(|&&x| x).count(),
            tendon_volume_share: if total > 0.0 {
                tendon_volume / total
            } else {
                0.0
            },
            belly_volume_mm3: belly_volume,
        }
    }
}

/// Every fascicle's muscle arc length at each of its points, in the order of the lines.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MuscleArcs(pub Vec<Vec<f64>>);

/// Bisection steps that place a crossing of a region's border within a step.
const CROSSING_STEPS: usize = 10;

/// The muscle length from the first point up to each point: the steps' lengths outside the
/// regions, a step that crosses a border split where it crosses (by bisection).
fn muscle_arc_length(points: &[DVec3], inside: &(dyn Fn(DVec3) -> bool + Sync)) -> Vec<f64> {
    let mut arc = Vec::with_capacity(points.len());
    let Some(&first) = points.first() else {
        return arc;
    };
    arc.push(0.0);
    let (mut s, mut was) = (0.0, inside(first));
    for w in points.windows(2) {
        let is = inside(w[1]);
        let length = (w[1] - w[0]).length();
        let share = if was == is {
            if is {
                0.0
            } else {
                1.0
            }
        } else {
            // The fraction along the step where it crosses.
            let (mut a, mut b) = (0.0, 1.0);
            for _ in 0..CROSSING_STEPS {
                let m = 0.5 * (a + b);
                if inside(w[0].lerp(w[1], m)) == was {
                    a = m;
                } else {
                    b = m;
                }
            }
            let at = 0.5 * (a + b);
            if was {
                1.0 - at
            } else {
                at
            }
        };
        s += share * length;
        arc.push(s);
        was = is;
    }
    arc
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn specs_parse_and_print_back() {
        let specs = parse_specs("plane:z>=240, plane:x<=-1.5,file:a b.stl").unwrap();
        assert_eq!(
            specs,
            vec![
                TendonSpec::Plane {
                    axis: 2,
                    at_least: true,
                    value: 240.0
                },
                TendonSpec::Plane {
                    axis: 0,
                    at_least: false,
                    value: -1.5
                },
                TendonSpec::File(PathBuf::from("a b.stl")),
            ]
        );
        let text: Vec<String> = specs.iter().map(|s| s.to_string()).collect();
        assert_eq!(text.join(","), "plane:z>=240,plane:x<=-1.5,file:a b.stl");
        for bad in [
            "plane:z>>1",
            "plane:q>=1",
            "plane:z>=nan",
            "file:",
            "tip:1",
            "",
        ] {
            let e = parse_specs(bad).unwrap_err().to_string();
            assert!(
                e.contains("`tendon`") && e.contains("plane:z>=VALUE"),
                "{bad}: {e}"
            );
        }
    }

    #[test]
    fn muscle_length_stops_exactly_at_a_plane() {
        // A straight line from z = 0 to 10 in steps of 1; tendon z >= 7.25.
        let points: Vec<DVec3> = (0..=10).map(|i| DVec3::new(0.0, 0.0, i as f64)).collect();
        let inside = |p: DVec3| p.z >= 7.25;
        let arc = muscle_arc_length(&points, &inside);
        assert_eq!(arc.len(), 11);
        assert!((arc[10] - 7.25).abs() < 1.0 / 1024.0 + 1e-12, "{}", arc[10]);
        assert_eq!(arc[7], 7.0);
        // Starting in the tendon: the muscle length is what lies below.
        let reversed: Vec<DVec3> = points.iter().rev().copied().collect();
        let back = muscle_arc_length(&reversed, &inside);
        assert!(
            (back[10] - 7.25).abs() < 1.0 / 1024.0 + 1e-12,
            "{}",
            back[10]
        );
        assert_eq!(back[2], 0.0);
    }

    #[test]
    fn a_closed_surface_holds_its_inside() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("cube.stl");
        crate::surface::write_surface(&path, &crate::test_support::unit_cube()).unwrap();
        let given =
            GivenTendon::load(&parse_specs(&format!("file:{}", path.display())).unwrap()).unwrap();
        given.with_inside(|inside| {
            assert!(inside(DVec3::splat(0.5)) && inside(DVec3::new(0.9, 0.1, 0.5)));
            assert!(!inside(DVec3::new(1.1, 0.5, 0.5)) && !inside(DVec3::splat(-0.2)));
            // A line through the cube along x: its muscle is what lies outside, 2 of 3 mm.
            let points: Vec<DVec3> = (0..=6)
                .map(|i| DVec3::new(-1.0 + 0.5 * i as f64, 0.5, 0.5))
                .collect();
            let arc = muscle_arc_length(&points, inside);
            assert!((arc[6] - 2.0).abs() < 1e-3, "{arc:?}");
        });
        let missing = GivenTendon::load(&parse_specs("file:/no/such.stl").unwrap());
        assert!(missing.is_err());
    }
}
