//! Writing the outputs of a run into its staging folder (the README's "Outputs of `run`").

use std::path::Path;
use std::time::Instant;

use glam::DVec3;
use rayon::prelude::*;

use super::config::OutputOptions;
use super::report::PrintSummary;
use super::Timer;
use crate::error::{Error, Result};
use crate::export::gltf::{write_glb, GltfScene};
use crate::export::potential_pos::write_potential_pos_file;
use crate::export::print::print_set;
use crate::export::threemf::{two_material_file_name, write_two_material_3mf, Form};
use crate::export::tubes::{tubes, TubeOptions, TubeReport};
use crate::export::{
    write_fascicles_csv_file, write_fascicles_vtp_with, write_streamlines_geo_file,
    write_streamlines_pos_file,
};
use crate::field::vtu::write_field_vtu;
use crate::field::Field;
use crate::io::StagedDir;
use crate::progress::{check_cancelled, Progress};
use crate::render::{render, write_png, Caption, ColorBy, RenderOptions, Scene};
use crate::surface::{write_surface, TriMesh};
use crate::trace::metrics::{line_pennations_deg, FascicleMetrics};
use crate::trace::Fascicles;
use crate::volume::msh::write_msh_file;

/// The results a run writes.
pub struct Results<'a> {
    /// The prepared surface.
    pub surface: &'a TriMesh,
    pub field: &'a Field,
    pub fascicles: &'a Fascicles,
    pub metrics: &'a FascicleMetrics,
    /// How the muscle lengths are measured, when the tets were classified into belly and
    /// tendon.
    pub belly: Option<&'a crate::trace::tendon::Belly>,
    /// The input's source (report.json's `input.source`), for the picture's caption.
    pub source: &'a str,
}

/// What [`write_all`] wrote.
#[derive(Debug, Default)]
pub struct Written {
    /// Files relative to the output folder, in order.
    pub files: Vec<String>,
    /// Warnings by stage.
    pub warnings: Vec<(String, Vec<String>)>,
    pub tubes: Option<TubeReport>,
    pub print: Option<PrintSummary>,
}

/// Names of the files every run writes, in order (the optional ones follow: fibers.stl,
/// render.png, fibers.glb, print/…; report.json comes last).
pub const CORE_FILES: [&str; 8] = [
    "surface.stl",
    "mesh.msh",
    "field.vtu",
    "potential.pos",
    "streamlines.geo",
    "streamlines.pos",
    "fascicles.vtp",
    "fascicles.csv",
];

/// One independent piece of the outputs.
#[derive(Debug, Clone, Copy)]
enum Task {
    /// One of [`CORE_FILES`].
    Core(&'static str),
    /// fibers.stl.
    Tubes,
    /// render.png.
    Render,
    /// fibers.glb.
    Glb,
    /// print/.
    Print,
}

/// What a [`Task`] did; the outer errors stop the run, the inner ones become warnings.
enum Outcome {
    Core(Result<()>),
    /// Whether fibers.stl was written (no tube made: not), and the tubes' report.
    Tubes(Result<Result<(bool, TubeReport)>>),
    Render(Result<Result<()>>),
    Glb(Result<()>),
    Print(Result<Box<(Vec<String>, PrintSummary)>>),
}

impl Task {
    /// The name the task is timed under.
    fn timing_name(self) -> String {
        match self {
            Task::Core(name) => format!("write:{name}"),
            Task::Tubes => "tubes".into(),
            Task::Render => "render".into(),
            Task::Glb => "write:fibers.glb".into(),
            Task::Print => "print".into(),
        }
    }

    fn run(
        self,
        dir: &StagedDir,
        results: &Results,
        options: &OutputOptions,
        progress: &dyn Progress,
    ) -> Outcome {
        if let Err(e) = check_cancelled(progress) {
            return match self {
                Task::Core(_) => Outcome::Core(Err(e)),
                Task::Tubes => Outcome::Tubes(Err(e)),
                Task::Render => Outcome::Render(Err(e)),
                Task::Glb => Outcome::Glb(Err(e)),
                Task::Print => Outcome::Print(Err(e)),
            };
        }
        match self {
            Task::Core(name) => {
                Outcome::Core(write_core_file(name, &dir.file(name), results, options))
            }
            Task::Tubes => Outcome::Tubes(write_tubes(dir, results, options, progress)),
            Task::Render => Outcome::Render(options.render.as_ref().map_or(Ok(Ok(())), |o| {
                optional(render_picture(&dir.file("render.png"), results, o))
            })),
            Task::Glb => Outcome::Glb(write_glb(
                &dir.file("fibers.glb"),
                &GltfScene::new(Some(results.surface), results.fascicles),
            )),
            Task::Print => Outcome::Print(match &options.print {
                Some(tubes) => write_print_set(dir, results, tubes, progress).map(Box::new),
                None => Err(Error::input("no printing set was asked for")),
            }),
        }
    }
}

/// fibers.stl: the fascicles as tubes, unless none could be made.
fn write_tubes(
    dir: &StagedDir,
    results: &Results,
    options: &OutputOptions,
    progress: &dyn Progress,
) -> Result<Result<(bool, TubeReport)>> {
    let Some(tube_options) = &options.tubes else {
        return Err(Error::input("no tubes were asked for"));
    };
    let made = optional(tubes(
        results.fascicles,
        Some(results.surface),
        tube_options,
        progress,
    ))?;
    Ok(match made {
        Ok((mesh, report)) => {
            if !mesh.is_empty() {
                write_surface(&dir.file("fibers.stl"), &mesh)?;
            }
            Ok((!mesh.is_empty(), report))
        }
        Err(e) => Err(e),
    })
}

/// Writes every output of `results` selected by `options` into `dir`, timing each under
/// `write:NAME` (tubes, render and print under their own names). The outputs are
/// independent: all are made concurrently (the times overlap; `outputs` in the run's timings
/// is the wall time of all), and gathered in a fixed order (the core files, fibers.stl,
/// render.png, fibers.glb, print/), so what is written and reported does not depend on the
/// threads. The first error in that order stops the run.
pub(crate) fn write_all(
    dir: &StagedDir,
    results: &Results,
    options: &OutputOptions,
    timer: &mut Timer,
    progress: &dyn Progress,
) -> Result<Written> {
    let mut written = Written::default();
    check_cancelled(progress)?;
    let mut tasks: Vec<Task> = CORE_FILES
        .into_iter()
        .filter(|name| options.files.iter().any(|f| f == name))
        .map(Task::Core)
        .collect();
    let optional_tasks = [
        (options.tubes.is_some(), Task::Tubes),
        (options.render.is_some(), Task::Render),
        (options.glb, Task::Glb),
        (options.print.is_some(), Task::Print),
    ];
    tasks.extend(optional_tasks.iter().filter(|x| x.0).map(|x| x.1));
    let done: Vec<(f64, Outcome)> = tasks
        .par_iter()
        .map(|&task| {
            let start = Instant::now();
            let outcome = task.run(dir, results, options, progress);
            (start.elapsed().as_secs_f64(), outcome)
        })
        .collect();
    for (task, (seconds, outcome)) in tasks.into_iter().zip(done) {
        match outcome {
            Outcome::Core(result) => {
                result?;
                if let Task::Core(name) = task {
                    written.files.push(name.to_string());
                }
            }
            Outcome::Tubes(result) => match result? {
                Ok((wrote, report)) => {
                    if wrote {
                        written.files.push("fibers.stl".into());
                    } else {
                        written.warnings.push((
                            "tubes".into(),
                            vec![
                                "no fascicle could be made into a tube: fibers.stl not written"
                                    .into(),
                            ],
                        ));
                    }
                    written
                        .warnings
                        .push(("tubes".into(), report.warnings.clone()));
                    written.tubes = Some(report);
                }
                Err(e) => written
                    .warnings
                    .push(("tubes".into(), vec![format!("fibers.stl not written: {e}")])),
            },
            Outcome::Render(result) => match result? {
                Ok(()) => written.files.push("render.png".into()),
                Err(e) => written.warnings.push((
                    "render".into(),
                    vec![format!("render.png not written: {e}")],
                )),
            },
            Outcome::Glb(result) => {
                result?;
                written.files.push("fibers.glb".into());
            }
            Outcome::Print(result) => {
                let (files, summary) = *result?;
                written
                    .warnings
                    .push(("print".into(), summary.tubes.warnings.clone()));
                written.files.extend(files);
                written.print = Some(summary);
            }
        }
        timer.record(&task.timing_name(), seconds);
    }
    Ok(written)
}

/// An optional output's result: cancellation and I/O errors stop the run; any other error
/// (the input cannot be drawn or thickened) is returned to become a warning.
fn optional<T>(result: Result<T>) -> Result<Result<T>> {
    match result {
        Err(e @ (Error::Cancelled | Error::Io { .. })) => Err(e),
        other => Ok(other),
    }
}

fn write_core_file(
    name: &str,
    path: &Path,
    results: &Results,
    options: &OutputOptions,
) -> Result<()> {
    let field = results.field;
    let fascicles = results.fascicles;
    match name {
        "surface.stl" => write_surface(path, results.surface),
        "mesh.msh" => write_msh_file(path, &field.mesh, options.binary_msh),
        "field.vtu" => write_field_vtu(path, field),
        "potential.pos" => write_potential_pos_file(path, field, options.potential_pos_volume),
        "streamlines.geo" => write_streamlines_geo_file(path, fascicles, &options.geo),
        "streamlines.pos" => write_streamlines_pos_file(path, fascicles),
        "fascicles.vtp" => {
            let muscle = results.belly.map(|b| b.muscle_lengths(fascicles));
            write_fascicles_vtp_with(path, fascicles, muscle, &options.vtp)
        }
        "fascicles.csv" => write_fascicles_csv_file(path, fascicles, results.belly),
        other => Err(Error::input(format!("no output named {other}"))),
    }
}

/// One value per line for the colour of `render.png`: lengths or pennation angles.
pub fn line_values(
    fascicles: &Fascicles,
    metrics: &FascicleMetrics,
    color_by: ColorBy,
) -> Option<Vec<f64>> {
    match color_by {
        ColorBy::Potential | ColorBy::Head | ColorBy::Termination => None,
        ColorBy::Length => Some(fascicles.lines.iter().map(|l| l.length()).collect()),
        ColorBy::Pennation => Some(line_pennations_deg(
            fascicles,
            DVec3::from_array(metrics.line_of_action),
        )),
    }
}

/// render.png: the fascicles over the mesh's boundary, its attachments painted (the picture
/// `fascicle render OUTDIR` draws again from mesh.msh).
fn render_picture(path: &Path, results: &Results, options: &RenderOptions) -> Result<()> {
    let values = line_values(results.fascicles, results.metrics, options.color_by);
    let (boundary, labels) = results.field.mesh.boundary_surface();
    let tendon = results.field.mesh.tendon_faces();
    let m = results.metrics;
    let caption = Caption {
        input: Caption::input_name(results.source),
        tets: Some(results.field.mesh.tets.len()),
        seeded: m.seeded,
        reached: m.reached_insertion,
        mean_length_mm: m.length_mm.as_ref().map(|s| s.mean),
        mean_pennation_deg: m.pennation_deg.as_ref().map(|s| s.mean),
    };
    let scene = Scene {
        surface: Some(&boundary),
        fascicles: results.fascicles,
        line_values: values.as_deref(),
        labels: Some(&labels),
        tendon: tendon.as_deref(),
        caption: Some(&caption),
    };
    let picture = render(&scene, options)?;
    write_png(path, &picture)
}

/// The printing set in `print/`: muscle_a/b.stl and fibers_a/b.stl (halves with flat caps)
/// and the two-material model as muscle_fibers.3mf (PrusaSlicer and others) and
/// muscle_fibers_cura.3mf (Cura). Returns the files written.
fn write_print_set(
    dir: &StagedDir,
    results: &Results,
    tube_options: &TubeOptions,
    progress: &dyn Progress,
) -> Result<(Vec<String>, PrintSummary)> {
    let (tube_mesh, tube_report) = tubes(
        results.fascicles,
        Some(results.surface),
        tube_options,
        progress,
    )?;
    let set = print_set(results.surface, &tube_mesh, &tube_mesh.face_groups)?;
    let folder = dir.file("print");
    std::fs::create_dir_all(&folder)
        .map_err(|e| Error::io(&folder, "create the printing folder", e))?;
    let mut files = Vec::new();
    let halves = [
        ("muscle_a.stl", &set.muscle_halves[0]),
        ("muscle_b.stl", &set.muscle_halves[1]),
        ("fibers_a.stl", &set.fiber_halves[0]),
        ("fibers_b.stl", &set.fiber_halves[1]),
    ];
    for (name, mesh) in halves {
        if mesh.is_empty() {
            continue;
        }
        write_surface(&folder.join(name), mesh)?;
        files.push(format!("print/{name}"));
    }
    for form in [Form::OneObject, Form::Group] {
        let name = two_material_file_name(form);
        write_two_material_3mf(&folder.join(name), &set.model, form)?;
        files.push(format!("print/{name}"));
    }
    Ok((
        files,
        PrintSummary {
            tubes: tube_report,
            set: set.report,
        },
    ))
}
