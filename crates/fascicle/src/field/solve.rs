//! The `solve` stage: `TetMesh -> Field`. Assembles the Laplace problem with the boundary
//! condition of the options, solves it, and recovers the nodal gradient.
//!
//! Flux mode (`--bc flux`, Choi & Blemker 2013) is a pure Neumann problem. Its singularity is
//! removed by **pinning** one node per mesh component (its smallest-numbered node) to 0: for
//! compatible loads (checked) the pinned system has the same solution as the singular one up
//! to a constant, and every solver (CG or Cholesky) then sees an SPD matrix. The constant and
//! scale are then fixed per component so that the area-weighted mean potential is the
//! insertion potential over the insertion faces and the origin potential over the origin
//! faces; the report gives the flux density over the origin that this scaling corresponds to.

use glam::DVec3;
use serde::{Deserialize, Serialize};

use super::amg::AmgSettings;
use super::assembly::{assemble, AssemblyInput};
use super::boundary::{attachment_means, dirichlet_values, flux_loads};
use super::components::{mesh_components, Component, Components, NO_COMPONENT};
use super::conductivity::{tet_conductivity, RegionKey};
use super::gradient::{cell_gradients, recover_gradient, Recovery};
use super::incidence::NodeTets;
use super::ordering::Ordering;
use super::solver::{solve_system, LinearOptions, LinearReport, Solver};
use super::Field;
use crate::error::{Error, Result};
use crate::geom::Label;
use crate::options::{Choice, OptionName};
use crate::progress::{check_cancelled, Progress};
use crate::volume::TetMesh;

/// Which boundary condition drives the field.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BoundaryCondition {
    /// Chosen from the attachments' geometry ([`choose_bc`]): flux for broad attachments
    /// (aponeuroses), Dirichlet for tendon ends and caps (the default).
    #[default]
    Auto,
    /// Fixed potentials on origin and insertion.
    Dirichlet,
    /// Uniform inflow over the origin, balancing outflow over the insertion.
    Flux,
}

crate::named_choices!(BoundaryCondition, "boundary condition", [
    Auto => "auto": "Flux when both attachments are broad (each over 3 mean cross-sections of the muscle: aponeuroses), else Dirichlet",
    Dirichlet => "dirichlet": "Potential fixed on origin and insertion (the paper's electrostatics)",
    Flux => "flux": "Uniform inflow over the origin and outflow over the insertion (Choi & Blemker)",
]);

/// Options of the `solve` stage.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SolveOptions {
    pub solver: Solver,
    /// Relative residual of the iterative solvers (default 1e-10).
    pub tolerance: f64,
    pub max_iterations: usize,
    pub bc: BoundaryCondition,
    /// Potential of the origin (default 1) and of the insertion (default 0).
    pub origin_potential: f64,
    pub insertion_potential: f64,
    /// Conductivity per 3D physical group; others get 1.
    pub conductivity: Vec<(RegionKey, f64)>,
    pub recovery: Recovery,
    pub amg: AmgSettings,
    pub ordering: Ordering,
}

impl SolveOptions {
    /// Checks the option values: a tolerance between 0 and 1, an iteration limit of at least
    /// 1, finite and different attachment potentials, positive finite conductivities.
    pub fn validate(&self) -> Result<()> {
        let t = self.tolerance;
        if !(t.is_finite() && t > 0.0 && t < 1.0) {
            let problem = format!("must be between 0 and 1, not {t}");
            return Err(Error::option(OptionName::Tolerance, problem));
        }
        if self.max_iterations == 0 {
            return Err(Error::option(
                OptionName::MaxIterations,
                "must be at least 1",
            ));
        }
        for (option, v) in [
            (OptionName::OriginPotential, self.origin_potential),
            (OptionName::InsertionPotential, self.insertion_potential),
        ] {
            if !v.is_finite() {
                return Err(Error::option(option, format!("must be finite, not {v}")));
            }
        }
        if self.origin_potential == self.insertion_potential {
            let problem = format!(
                "must differ from {} (both are {})",
                OptionName::InsertionPotential,
                self.origin_potential
            );
            return Err(Error::option(OptionName::OriginPotential, problem));
        }
        if let Some((key, v)) = self
            .conductivity
            .iter()
            .find(|(_, v)| !(v.is_finite() && *v > 0.0))
        {
            let problem = format!("of {key} must be positive, not {v}");
            return Err(Error::option(OptionName::Conductivity, problem));
        }
        Ok(())
    }
}

impl Default for SolveOptions {
    fn default() -> Self {
        let l = LinearOptions::default();
        SolveOptions {
            solver: l.solver,
            tolerance: l.tolerance,
            max_iterations: l.max_iterations,
            bc: BoundaryCondition::Auto,
            origin_potential: 1.0,
            insertion_potential: 0.0,
            conductivity: Vec::new(),
            recovery: Recovery::Patch,
            amg: l.amg,
            ordering: l.ordering,
        }
    }
}

/// Flux-mode details of one mesh component.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ComponentFluxReport {
    pub origin_area: f64,
    pub insertion_area: f64,
    /// The uniform inflow flux density (per unit area, times conductivity) over the origin
    /// that yields the reported, normalised potential.
    pub origin_flux_density: f64,
}

/// Flux-mode details.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FluxReport {
    /// Compatibility check: `|sum of loads| / sum |loads|`, worst component.
    pub imbalance: f64,
    pub components: Vec<ComponentFluxReport>,
}

/// What the `solve` stage did (report.json's `solve`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SolveReport {
    pub solver: &'static str,
    pub iterations: usize,
    /// True relative residual `||b - Ax|| / ||b||` of the solved system.
    pub residual: f64,
    pub unknowns: usize,
    pub nonzeros: usize,
    pub nodes: usize,
    pub tets: usize,
    pub components: usize,
    /// The condition used (`auto` resolved), and why.
    pub bc: BoundaryCondition,
    pub bc_rule: String,
    pub recovery: Recovery,
    pub assembly_seconds: f64,
    pub setup_seconds: f64,
    pub solve_seconds: f64,
    pub gradient_seconds: f64,
    /// Nodes that belong to no tet (given the insertion potential and a zero gradient).
    pub unused_nodes: usize,
    pub linear: LinearReport,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub flux: Option<FluxReport>,
    pub warnings: Vec<String>,
}

fn describe(index: usize, total: usize, c: &Component) -> String {
    let [x, y, z] = c.bounds.center().to_array();
    format!(
        "mesh part {} of {total} ({} tets, {} nodes, centred at ({x:.4}, {y:.4}, {z:.4}))",
        index + 1,
        c.tets,
        c.nodes
    )
}

/// Which attachments each component touches: `[origin, insertion]`.
fn attachments_per_component(mesh: &TetMesh, comps: &Components) -> Vec<[bool; 2]> {
    let mut out = vec![[false; 2]; comps.components.len()];
    for (f, l) in mesh.faces.iter().zip(&mesh.face_label) {
        let c = comps.node_component[f[0] as usize];
        if c == NO_COMPONENT {
            continue;
        }
        match l {
            Label::Origin => out[c as usize][0] = true,
            Label::Insertion => out[c as usize][1] = true,
            Label::Free => {}
        }
    }
    out
}

/// Dirichlet values, or (flux) pinned nodes and loads, plus warnings.
struct Conditions {
    fixed: Vec<Option<f64>>,
    load: Vec<f64>,
    flux: Option<super::boundary::FluxLoads>,
    warnings: Vec<String>,
}

/// Under `auto`, attachments broader than this many mean cross-sections of the muscle take
/// the flux condition.
pub const BROAD_ATTACHMENT_SECTIONS: f64 = 3.0;

/// The condition `auto` stands for on `mesh`, and why: flux when the smaller attachment's
/// area is over [`BROAD_ATTACHMENT_SECTIONS`] mean cross-sections (the volume over its
/// length along the long axis). Aponeuroses run along much of a pennate muscle, and fibres
/// cross them obliquely, which fixed potentials cannot give (their field lines leave an
/// attachment at right angles); tendon ends and cut caps are about one cross-section or
/// less, where fixed potentials give the fusiform field. The rule reads only the labelled
/// mesh, so it is the same for every kind of attachment spec.
pub fn choose_bc(mesh: &TetMesh) -> (BoundaryCondition, String) {
    let area = |label: Label| -> f64 {
        mesh.faces
            .iter()
            .zip(&mesh.face_label)
            .filter(|(_, &l)| l == label)
            .map(|(f, _)| {
                let [a, b, c] = f.map(|v| mesh.nodes[v as usize]);
                0.5 * (b - a).cross(c - a).length()
            })
            .sum()
    };
    let (origin, insertion) = (area(Label::Origin), area(Label::Insertion));
    let axis = mesh.long_axis();
    let (lo, hi) = crate::geom::polyline::extent_along(&mesh.nodes, axis);
    let section = mesh.volume().abs() / (hi - lo).max(f64::MIN_POSITIVE);
    let ratio = origin.min(insertion) / section.max(f64::MIN_POSITIVE);
    let broad = ratio > BROAD_ATTACHMENT_SECTIONS;
    let bc = if broad {
        BoundaryCondition::Flux
    } else {
        BoundaryCondition::Dirichlet
    };
    let rule = format!(
        "auto: the attachments ({origin:.0} and {insertion:.0} mm²) are {} mean \
         cross-sections ({section:.0} mm²), {}",
        if broad { "broad, over 3" } else { "within 3" },
        if broad {
            "aponeuroses: flux"
        } else {
            "tendon ends or caps: dirichlet"
        }
    );
    (bc, rule)
}

fn conditions(
    mesh: &TetMesh,
    comps: &Components,
    bc: BoundaryCondition,
    options: &SolveOptions,
) -> Result<Conditions> {
    let total = comps.components.len();
    match bc {
        BoundaryCondition::Auto => Err(Error::input("the boundary condition was not resolved")),
        BoundaryCondition::Dirichlet => {
            let fixed =
                dirichlet_values(mesh, options.origin_potential, options.insertion_potential)?;
            let touches = attachments_per_component(mesh, comps);
            let mut warnings = Vec::new();
            for (i, t) in touches.iter().enumerate() {
                let c = &comps.components[i];
                match t {
                    [false, false] => {
                        return Err(Error::input(format!(
                            "{} touches neither the origin nor the insertion, so its potential \
                             is undefined (the system is singular there): remove that part from \
                             the mesh or label an attachment on it",
                            describe(i, total, c)
                        )))
                    }
                    [true, false] | [false, true] => warnings.push(format!(
                        "{} touches only the {}: its potential is constant and it has no fibers",
                        describe(i, total, c),
                        if t[0] { "origin" } else { "insertion" }
                    )),
                    _ => {}
                }
            }
            Ok(Conditions {
                fixed,
                load: Vec::new(),
                flux: None,
                warnings,
            })
        }
        BoundaryCondition::Flux => {
            let loads = flux_loads(mesh, comps)?;
            let mut fixed = vec![None; mesh.nodes.len()];
            let mut pinned = vec![false; total];
            for (v, &c) in comps.node_component.iter().enumerate() {
                if c != NO_COMPONENT && !pinned[c as usize] {
                    pinned[c as usize] = true;
                    fixed[v] = Some(0.0);
                }
            }
            Ok(Conditions {
                fixed,
                load: loads.load.clone(),
                flux: Some(loads),
                warnings: Vec::new(),
            })
        }
    }
}

/// Rescales each component's flux solution so that its origin and insertion means are the
/// requested potentials; returns the per-component report.
fn normalise_flux(
    mesh: &TetMesh,
    comps: &Components,
    loads: &super::boundary::FluxLoads,
    u: &mut [f64],
    options: &SolveOptions,
) -> Result<FluxReport> {
    let o = attachment_means(mesh, comps, u, Label::Origin);
    let i = attachment_means(mesh, comps, u, Label::Insertion);
    let mut reports = Vec::new();
    let mut shift = vec![0.0; o.len()];
    let mut scale = vec![1.0; o.len()];
    for c in 0..o.len() {
        let mo = o[c].0 / o[c].1;
        let mi = i[c].0 / i[c].1;
        let span = mo - mi;
        if !(span.is_finite() && span > 0.0) {
            return Err(Error::input(format!(
                "the flux solution of {} does not fall from origin to insertion",
                describe(c, o.len(), &comps.components[c])
            )));
        }
        scale[c] = (options.origin_potential - options.insertion_potential) / span;
        shift[c] = mi;
        reports.push(ComponentFluxReport {
            origin_area: loads.components[c].origin_area,
            insertion_area: loads.components[c].insertion_area,
            origin_flux_density: scale[c] / loads.components[c].origin_area,
        });
    }
    for (v, x) in u.iter_mut().enumerate() {
        let c = comps.node_component[v];
        if c != NO_COMPONENT {
            let c = c as usize;
            *x = options.insertion_potential + (*x - shift[c]) * scale[c];
        }
    }
    Ok(FluxReport {
        imbalance: loads.imbalance,
        components: reports,
    })
}

/// Solves the Laplace problem on `mesh` and returns the field and a report.
///
/// Errors (all [`Error::Input`] with a message saying what to do): an invalid mesh, no origin
/// or insertion faces, attachments sharing nodes with different potentials, a mesh part that
/// touches no attachment (Dirichlet) or lacks one (flux), an unknown conductivity region, a
/// solver that does not converge. O(tets) for assembly and recovery; the AMG solve is about
/// O(tets) too.
pub fn solve(
    mesh: TetMesh,
    options: &SolveOptions,
    progress: &dyn Progress,
) -> Result<(Field, SolveReport)> {
    let (field, report, ()) = solve_beside(mesh, options, progress, |_| ())?;
    Ok((field, report))
}

/// [`solve`], running `beside` on the mesh at the same time (on the cores the solver's serial
/// parts leave idle): the pipeline builds the tracer's point location there. Returns the
/// field, the report and what `beside` returned; errors: those of [`solve`].
pub fn solve_beside<T: Send>(
    mesh: TetMesh,
    options: &SolveOptions,
    progress: &dyn Progress,
    beside: impl FnOnce(&TetMesh) -> T + Send,
) -> Result<(Field, SolveReport, T)> {
    // Called from outside a rayon pool (the command line's main thread), `beside` gets a
    // thread of its own, its parallel loops going to the global pool as the solver's do: in
    // a rayon join the solver's thread could pick up a piece of it while waiting on its own
    // loops, and then wait for that piece (measured slower). Inside a pool (a caller's
    // `install`), a join keeps both in that pool.
    let (solved, extra) = if rayon::current_num_threads() == 1 {
        (solve_mesh(&mesh, options, progress), beside(&mesh))
    } else if rayon::current_thread_index().is_some() {
        rayon::join(|| solve_mesh(&mesh, options, progress), || beside(&mesh))
    } else {
        std::thread::scope(|scope| {
            let side = scope.spawn(|| beside(&mesh));
            let solved = solve_mesh(&mesh, options, progress);
            let extra = side
                .join()
                .unwrap_or_else(|panic| std::panic::resume_unwind(panic));
            (solved, extra)
        })
    };
    let (values, report) = solved?;
    let (potential, gradient, cell_gradient) = values;
    Ok((
        Field {
            mesh,
            potential,
            gradient,
            cell_gradient,
        },
        report,
        extra,
    ))
}

/// The potential, node gradients and tet gradients of [`solve`].
type Values = (Vec<f64>, Vec<DVec3>, Vec<DVec3>);

fn solve_mesh(
    mesh: &TetMesh,
    options: &SolveOptions,
    progress: &dyn Progress,
) -> Result<(Values, SolveReport)> {
    options.validate()?;
    mesh.validate()
        .map_err(|m| Error::input(format!("the tet mesh is invalid: {m}")))?;
    if mesh.tets.is_empty() {
        return Err(Error::input("the mesh has no tetrahedra"));
    }
    progress.begin("solve", 3);
    let t0 = std::time::Instant::now();
    let comps = mesh_components(&mesh.nodes, &mesh.tets);
    let sigma = tet_conductivity(mesh, &options.conductivity)?;
    let (bc, bc_rule) = match options.bc {
        BoundaryCondition::Auto => choose_bc(mesh),
        given => (given, "given".to_string()),
    };
    let cond = conditions(mesh, &comps, bc, options)?;
    let incidence = NodeTets::new(mesh.nodes.len(), &mesh.tets);
    let system = assemble(&AssemblyInput {
        nodes: &mesh.nodes,
        tets: &mesh.tets,
        incidence: &incidence,
        conductivity: &sigma,
        fixed: &cond.fixed,
        load: &cond.load,
    });
    let assembly_seconds = t0.elapsed().as_secs_f64();
    progress.advance(1);
    check_cancelled(progress)?;
    let linear = LinearOptions {
        solver: options.solver,
        tolerance: options.tolerance,
        max_iterations: options.max_iterations,
        amg: options.amg,
        ordering: options.ordering,
    };
    let (x, lin) = solve_system(&system.matrix, &system.rhs, &linear, progress)?;
    progress.advance(1);
    check_cancelled(progress)?;
    let unused_nodes = comps
        .node_component
        .iter()
        .filter(|&&c| c == NO_COMPONENT)
        .count();
    let mut potential = system.expand(&x, &cond.fixed, options.insertion_potential);
    let flux = match &cond.flux {
        Some(loads) => Some(normalise_flux(
            mesh,
            &comps,
            loads,
            &mut potential,
            options,
        )?),
        None => None,
    };
    let t1 = std::time::Instant::now();
    let cell_gradient = cell_gradients(&mesh.nodes, &mesh.tets, &potential);
    let mut gradient = recover_gradient(
        &mesh.nodes,
        &mesh.tets,
        &incidence,
        &cell_gradient,
        options.recovery,
    );
    for (g, &c) in gradient.iter_mut().zip(&comps.node_component) {
        if c == NO_COMPONENT {
            *g = DVec3::ZERO;
        }
    }
    let gradient_seconds = t1.elapsed().as_secs_f64();
    progress.advance(1);
    progress.end();
    let report = SolveReport {
        solver: options.solver.name(),
        iterations: lin.iterations,
        residual: lin.residual,
        unknowns: lin.unknowns,
        nonzeros: lin.nonzeros,
        nodes: mesh.nodes.len(),
        tets: mesh.tets.len(),
        components: comps.components.len(),
        bc,
        bc_rule,
        recovery: options.recovery,
        assembly_seconds,
        setup_seconds: lin.setup_seconds,
        solve_seconds: lin.solve_seconds,
        gradient_seconds,
        unused_nodes,
        linear: lin,
        flux,
        warnings: cond.warnings,
    };
    Ok(((potential, gradient, cell_gradient), report))
}
