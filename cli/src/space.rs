//! 3-D scenes on the command line: which dimension a scene file is in (its world's size says),
//! and a 3-D scene's run into its output folder, with `bevy_fuzzy_swarm3d` (the same crate
//! built in space: docs/dimensions.md).
//!
//! `run`, `check`, `compare`, `controllers` and `sweep` take 3-D scenes
//! ([`AnyScene`](crate::scene::AnyScene)); `view` refuses them by name for now.

use std::fs;
use std::path::{Path, PathBuf};

use bevy_fuzzy_swarm3d::report::{RunOptions, RunOutput, RunSinks, run_scene_into};
use bevy_fuzzy_swarm3d::scene::SwarmScene;
use serde::Deserialize;

use crate::WriteOptions;
use crate::plots::{PlotResult, plot_metrics_series, plot_trajectories_3d};
use crate::write::{write_json, write_run};

/// Just enough of a scene file to see its world's size: every other field is skipped.
#[derive(Deserialize)]
struct Probe {
    #[serde(default)]
    world: Option<ProbeWorld>,
}

#[derive(Deserialize)]
struct ProbeWorld {
    #[serde(default)]
    size: Option<ron::Value>,
}

/// How many coordinates a scene's world has: 3 where its `world.size` has three, else 2 (a
/// file without a world, or one that does not parse: the plane's loader then says why).
pub fn dimension_of_text(text: &str) -> usize {
    let options = ron::Options::default()
        .with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME)
        .with_default_extension(ron::extensions::Extensions::UNWRAP_VARIANT_NEWTYPES);
    let size = options.from_str::<Probe>(text).ok().and_then(|p| p.world?.size);
    match size {
        Some(ron::Value::Seq(items)) if items.len() == 3 => 3,
        _ => 2,
    }
}

/// [`dimension_of_text`] of a scene file (2 where it cannot be read: the loader says why).
pub fn dimension_of(path: &Path) -> usize {
    fs::read_to_string(path).map_or(2, |text| dimension_of_text(&text))
}

/// Runs a 3-D scene and writes its folder `out/stem` as the plane's runs do: report.json,
/// trajectories.csv (with `z`), metrics.csv, scene.resolved.ron, trajectories (top and side
/// views) and metrics plots, timings.json when asked for.
pub fn run_and_write(
    out: &Path,
    stem: &str,
    write: WriteOptions,
    scene: &SwarmScene,
    options: &RunOptions,
) -> std::io::Result<(PathBuf, RunOutput)> {
    write_run(
        out,
        (stem, write.force),
        options.played(scene).to_ron(),
        |trajectories, metrics| run_scene_into(scene, options, RunSinks { trajectories, metrics }),
        |run| run.interrupted,
        |dir, run| {
            run.report.provenance.git_commit = crate::GIT_COMMIT.map(str::to_owned);
            write_json(dir, "report.json", &run.report)?;
            let plot = |name: &str, draw: &dyn Fn(&Path) -> PlotResult| {
                let name = format!("{name}.{}", write.plot_format.extension());
                draw(&dir.join(&name)).map_err(|e| std::io::Error::other(format!("{name}: {e}")))
            };
            plot("trajectories", &|path| plot_trajectories_3d(path, scene, run))?;
            let swarms: Vec<(String, [u8; 3])> =
                scene.swarms.iter().map(|s| (s.name.clone(), s.color)).collect();
            plot("metrics", &|path| plot_metrics_series(path, &swarms, &run.recording.series))?;
            if let Some(timings) = &run.timings {
                write_json(dir, "timings.json", timings)?;
            }
            Ok(())
        },
    )
}

/// A 3-D scene's fuzzy systems in the plane's types, for `controllers`' table and picture (a
/// fuzzy system does not depend on the dimension; each crate has its own types). A curve's
/// peaks and consequents are copied, so it evaluates to the same bits; a `.fis` / `.fll`
/// system it was compiled from is carried through its own `.fll` text, which reads back to
/// a system that evaluates as it does (`systems_round_trip_through_both_formats`).
pub fn plane_curves(
    curves: &[bevy_fuzzy_swarm3d::report::ControllerCurve],
) -> Result<Vec<bevy_fuzzy_swarm::report::ControllerCurve>, String> {
    use bevy_fuzzy_swarm::fuzzy::{ImportedSystem, Peaks};
    let curve = |c: &bevy_fuzzy_swarm3d::report::ControllerCurve| {
        let peaks = Peaks::new(c.peaks.input().to_vec(), c.peaks.output().to_vec())
            .map_err(|e| format!("{} {}: {e}", c.owner, c.system))?;
        let peaks = match c.peaks.source() {
            Some(system) => {
                let file = format!("{}.fll", system.name);
                let back = ImportedSystem::parse(&system.to_fll(), file)
                    .map_err(|e| format!("{} {}: {e}", c.owner, c.system))?;
                peaks.with_source(back)
            }
            None => peaks,
        };
        Ok(bevy_fuzzy_swarm::report::ControllerCurve {
            owner: c.owner.clone(),
            system: c.system,
            peaks,
        })
    };
    curves.iter().map(curve).collect()
}

/// A 3-D scene's errors as the plane's type holds them (the same fields: file, and each
/// problem's line, column, field and message), for the commands that list both.
pub fn plane_error(
    e: bevy_fuzzy_swarm3d::scene::SceneError,
) -> bevy_fuzzy_swarm::scene::SceneError {
    let problems = e.problems.into_iter().map(|p| bevy_fuzzy_swarm::scene::Problem {
        line: p.line,
        column: p.column,
        field: p.field,
        message: p.message,
    });
    bevy_fuzzy_swarm::scene::SceneError { file: e.file, problems: problems.collect() }
}

/// The error a command that takes only planar scenes gives for a 3-D one.
pub fn planar_only(path: &Path) -> String {
    format!(
        "error: {}: a 3-D scene (its world's size has three coordinates): this command takes \
         planar scenes only so far; `run`, `check`, `compare`, `controllers` and `sweep` take both",
        path.display()
    )
}

#[cfg(test)]
mod tests {
    use super::dimension_of_text;

    #[test]
    fn the_world_size_says_the_dimension() {
        assert_eq!(dimension_of_text("(name: \"a\", swarms: [])"), 2);
        assert_eq!(dimension_of_text("(name: \"a\", world: (size: (10.0, 10.0)), swarms: [])"), 2);
        let space = "(name: \"a\", world: (size: (10.0, 10.0, 5.0), walls: true), \
                     swarms: [(name: \"s\", robots: 1, spawn: Grid(center: (1.0, 1.0, 1.0), spacing: 4.0), goal: (9.0, 9.0, 1.0))])";
        assert_eq!(dimension_of_text(space), 3);
        // Unreadable text is the plane loader's to report.
        assert_eq!(dimension_of_text("(name: "), 2);
    }
}
