//! Taubin smoothing of noisy scans (Taubin 1995, "A signal processing approach to fair surface
//! design", SIGGRAPH), with a volume correction.
//!
//! Each iteration is two umbrella steps, `x ← x + λ U(x)` then `x ← x + μ U(x)` with
//! `μ < −λ < 0` and the uniform umbrella `U(x)_v = mean of the neighbours − x_v`: a low-pass
//! filter that removes noise without the shrinking of plain Laplacian smoothing. Only the free
//! surface moves: vertices on a rim, on the border between two face groups, or on a face of a
//! fixed group (the attachment caps, the `cut:N` caps) stay put. Then the free vertices are
//! moved along their area-weighted normals (Newton steps on the enclosed volume, whose
//! gradient at a vertex is a sixth of the sum of its triangles' doubled area vectors) until
//! the volume is within [`SmoothOptions::volume_tolerance`] of the input's. Each iteration is
//! O(n), parallel over vertices, deterministic.

use glam::DVec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::topology::{EdgeKind, EdgeMap};
use super::TriMesh;
use crate::error::{Error, Result};
use crate::geom::triangle;
use crate::options::OptionName;

/// The largest accepted number of iterations.
pub const MAX_ITERATIONS: usize = 10_000;

/// Newton steps of the volume correction, at most.
const VOLUME_STEPS: usize = 12;

/// How [`taubin_smooth`] smooths.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SmoothOptions {
    /// Number of λ/μ iterations (0 does nothing).
    pub iterations: usize,
    /// The shrinking step, in (0, 1).
    pub lambda: f64,
    /// The inflating step, below `-lambda`.
    pub mu: f64,
    /// Face groups whose vertices stay fixed; a trailing `*` matches a prefix (`cut:*`).
    pub fixed_groups: Vec<String>,
    /// Restore the enclosed volume afterwards.
    pub preserve_volume: bool,
    /// Largest accepted relative volume change, when preserving it.
    pub volume_tolerance: f64,
}

impl Default for SmoothOptions {
    fn default() -> Self {
        SmoothOptions {
            iterations: 0,
            lambda: 0.5,
            mu: -0.53,
            fixed_groups: vec!["origin".into(), "insertion".into(), "cut:*".into()],
            preserve_volume: true,
            volume_tolerance: 0.005,
        }
    }
}

impl SmoothOptions {
    /// Checks the option values: at most [`MAX_ITERATIONS`] iterations, `0 < lambda < 1` and
    /// `-1 < mu < -lambda` (Taubin's condition for a low-pass filter), a positive volume
    /// tolerance.
    pub fn validate(&self) -> Result<()> {
        if self.iterations > MAX_ITERATIONS {
            let problem = format!("must be at most {MAX_ITERATIONS}, not {}", self.iterations);
            return Err(Error::option(OptionName::Smooth, problem));
        }
        if !(self.lambda > 0.0 && self.lambda < 1.0) {
            let problem = format!("must be between 0 and 1, not {}", self.lambda);
            return Err(Error::option(OptionName::SmoothLambda, problem));
        }
        if !(self.mu < -self.lambda && self.mu > -1.0) {
            let problem = format!(
                "must be between -1 and -{} (minus {}), not {}",
                self.lambda,
                OptionName::SmoothLambda,
                self.mu
            );
            return Err(Error::option(OptionName::SmoothMu, problem));
        }
        if self.volume_tolerance.is_nan() || self.volume_tolerance <= 0.0 {
            let problem = format!("must be positive, not {}", self.volume_tolerance);
            return Err(Error::option(OptionName::SmoothVolumeTolerance, problem));
        }
        Ok(())
    }
}

/// What [`taubin_smooth`] did. Lengths in the mesh's units.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct SmoothReport {
    /// Iterations run.
    pub iterations: usize,
    /// Vertices allowed to move.
    pub free_vertices: usize,
    /// Vertices kept fixed (rims, group borders, fixed groups).
    pub fixed_vertices: usize,
    /// Enclosed volume before.
    pub volume_before: f64,
    /// Enclosed volume after smoothing and correction.
    pub volume_after: f64,
    /// `(after - before) / before`.
    pub relative_volume_change: f64,
    /// Largest distance a vertex moved.
    pub max_displacement: f64,
    /// Notes (a correction that could not reach the tolerance).
    pub warnings: Vec<String>,
}

/// True when group `name` matches one of the `patterns` (exact, or prefix with a trailing `*`).
pub fn group_matches(name: &str, patterns: &[String]) -> bool {
    patterns.iter().any(|p| match p.strip_suffix('*') {
        Some(prefix) => name.starts_with(prefix),
        None => name == p,
    })
}

/// Smooths `mesh` (see the module doc). Fails for invalid options.
pub fn taubin_smooth(mesh: &TriMesh, options: &SmoothOptions) -> Result<(TriMesh, SmoothReport)> {
    options.validate()?;
    let mut out = mesh.clone();
    let volume_before = mesh.signed_volume();
    let mut report = SmoothReport {
        iterations: options.iterations,
        volume_before,
        volume_after: volume_before,
        ..SmoothReport::default()
    };
    if options.iterations == 0 || mesh.is_empty() {
        return Ok((out, report));
    }
    let edges = EdgeMap::new(&mesh.triangles);
    let (starts, adjacent) = edges.vertex_adjacency(mesh.vertices.len());
    let free = free_vertices(mesh, &edges, &options.fixed_groups);
    report.free_vertices = free.iter().filter(|&&f| f).count();
    report.fixed_vertices = free.len() - report.free_vertices;
    for _ in 0..options.iterations {
        for factor in [options.lambda, options.mu] {
            umbrella_step(&mut out.vertices, &starts, &adjacent, &free, factor);
        }
    }
    if options.preserve_volume && volume_before > 0.0 {
        correct_volume(
            &mut out,
            &free,
            volume_before,
            options.volume_tolerance,
            &mut report,
        );
    }
    report.volume_after = out.signed_volume();
    report.relative_volume_change = if volume_before != 0.0 {
        (report.volume_after - volume_before) / volume_before
    } else {
        0.0
    };
    report.max_displacement = mesh
        .vertices
        .iter()
        .zip(&out.vertices)
        .map(|(a, b)| a.distance(*b))
        .fold(0.0, f64::max);
    Ok((out, report))
}

/// Per vertex, whether it may move.
fn free_vertices(mesh: &TriMesh, edges: &EdgeMap, fixed_groups: &[String]) -> Vec<bool> {
    let n = mesh.vertices.len();
    let mut group_of = vec![u32::MAX; n];
    let mut free = vec![false; n];
    let fixed_group: Vec<bool> = mesh
        .groups
        .iter()
        .map(|g| group_matches(g, fixed_groups))
        .collect();
    for (t, &g) in mesh.triangles.iter().zip(&mesh.face_groups) {
        for &v in t {
            let v = v as usize;
            if group_of[v] == u32::MAX {
                group_of[v] = g;
                free[v] = true;
            } else if group_of[v] != g {
                free[v] = false;
            }
            if fixed_group[g as usize] {
                free[v] = false;
            }
        }
    }
    for e in 0..edges.len() {
        if !matches!(edges.kind(e), EdgeKind::Manifold { .. }) {
            for v in edges.vertices(e) {
                free[v as usize] = false;
            }
        }
    }
    free
}

/// `x_v += factor * U(x)_v` for the free vertices, all from the old positions.
fn umbrella_step(
    positions: &mut [DVec3],
    starts: &[u32],
    adjacent: &[u32],
    free: &[bool],
    factor: f64,
) {
    let old: &[DVec3] = positions;
    let moved: Vec<DVec3> = (0..old.len())
        .into_par_iter()
        .map(|v| {
            let around = &adjacent[starts[v] as usize..starts[v + 1] as usize];
            if !free[v] || around.is_empty() {
                return old[v];
            }
            let mean = around.iter().map(|&u| old[u as usize]).sum::<DVec3>() / around.len() as f64;
            old[v] + factor * (mean - old[v])
        })
        .collect();
    positions.copy_from_slice(&moved);
}

/// Newton steps along the volume gradient of the free vertices.
fn correct_volume(
    mesh: &mut TriMesh,
    free: &[bool],
    target: f64,
    tolerance: f64,
    report: &mut SmoothReport,
) {
    for _ in 0..VOLUME_STEPS {
        let volume = mesh.signed_volume();
        if (volume - target).abs() <= 0.1 * tolerance * target {
            return;
        }
        let mut gradient = vec![DVec3::ZERO; mesh.vertices.len()];
        for t in 0..mesh.len() {
            let [a, b, c] = mesh.corners(t);
            let g = triangle::area_vector(a, b, c) / 6.0;
            for v in mesh.triangles[t] {
                gradient[v as usize] += g;
            }
        }
        let rate: f64 = gradient
            .iter()
            .zip(free)
            .filter(|(_, &f)| f)
            .map(|(g, _)| g.length())
            .sum();
        if rate.is_nan() || rate <= 0.0 {
            break;
        }
        let step = (target - volume) / rate;
        for ((p, g), &f) in mesh.vertices.iter_mut().zip(&gradient).zip(free) {
            if f {
                *p += step * g.normalize_or_zero();
            }
        }
    }
    let volume = mesh.signed_volume();
    if (volume - target).abs() > tolerance * target {
        report.warnings.push(format!(
            "the volume correction after smoothing left a change of {:.3}% (tolerance {:.3}%)",
            100.0 * (volume - target) / target,
            100.0 * tolerance
        ));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::progress::Silent;
    use crate::surface::inspect::inspect;
    use crate::surface::phantom::{phantom, PhantomKind, PhantomOptions};

    fn noisy(kind: PhantomKind, noise: f64) -> TriMesh {
        phantom(
            kind,
            &PhantomOptions {
                resolution: 8,
                noise,
                seed: 3,
                ..PhantomOptions::default()
            },
        )
        .unwrap()
    }

    /// Mean distance of the free-surface vertices from the cylinder's side.
    fn side_error(m: &TriMesh) -> f64 {
        let side: Vec<f64> = m
            .vertices
            .iter()
            .filter(|p| p.z > 1e-9 && p.z < 100.0 - 1e-9)
            .map(|p| (p.truncate().length() - 20.0).abs())
            .collect();
        side.iter().sum::<f64>() / side.len() as f64
    }

    #[test]
    fn taubin_removes_noise_keeps_caps_and_the_volume_within_half_a_percent() {
        let m = noisy(PhantomKind::Cylinder, 1.0);
        let options = SmoothOptions {
            iterations: 10,
            ..SmoothOptions::default()
        };
        let (s, r) = taubin_smooth(&m, &options).unwrap();
        assert!(
            side_error(&s) < 0.5 * side_error(&m),
            "{} -> {}",
            side_error(&m),
            side_error(&s)
        );
        assert!(r.relative_volume_change.abs() <= 0.005, "{r:?}");
        assert!((s.signed_volume() - m.signed_volume()).abs() <= 0.005 * m.signed_volume());
        // The caps did not move.
        for (a, b) in m.vertices.iter().zip(&s.vertices) {
            if a.z == 0.0 || a.z == 100.0 {
                assert_eq!(a, b);
            }
        }
        assert!(r.fixed_vertices > 0 && r.free_vertices > r.fixed_vertices);
        assert!(inspect(&s, &Silent).unwrap().watertight);
    }

    #[test]
    fn the_volume_correction_is_needed_and_zero_iterations_change_nothing() {
        let m = noisy(PhantomKind::Spindle, 0.5);
        let options = SmoothOptions {
            iterations: 30,
            preserve_volume: false,
            ..SmoothOptions::default()
        };
        // On a coarse mesh the shape itself is near Taubin's pass band: 30 iterations change
        // the volume by more than the tolerance, and the correction brings it back.
        let (_, r) = taubin_smooth(&m, &options).unwrap();
        assert!(r.relative_volume_change.abs() > 0.005, "{r:?}");
        let corrected = SmoothOptions {
            preserve_volume: true,
            ..options
        };
        let (_, rc) = taubin_smooth(&m, &corrected).unwrap();
        assert!(rc.relative_volume_change.abs() <= 0.005, "{rc:?}");
        assert!(rc.warnings.is_empty());
        let (same, r0) = taubin_smooth(&m, &SmoothOptions::default()).unwrap();
        assert_eq!(same, m);
        assert_eq!(r0.max_displacement, 0.0);
    }

    #[test]
    fn bad_parameters_are_option_errors() {
        let m = noisy(PhantomKind::Cylinder, 0.0);
        for (lambda, mu) in [(0.0, -0.5), (0.5, -0.4), (0.5, f64::NAN)] {
            let o = SmoothOptions {
                iterations: 1,
                lambda,
                mu,
                ..SmoothOptions::default()
            };
            assert!(matches!(taubin_smooth(&m, &o), Err(Error::Option { .. })));
        }
        assert!(group_matches("cut:2", &["cut:*".to_string()]));
        assert!(!group_matches("cutaway", &["cut:*".to_string()]));
    }
}
