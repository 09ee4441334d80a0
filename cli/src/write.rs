//! Writing a run's files: every output folder is filled through a temporary folder, so an
//! interrupted or failed run publishes nothing, and files `fuzzy-swarm` did not write are kept.

use std::fs;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use bevy_fuzzy_swarm::report::{RunOptions, RunOutput, RunSinks, run_scene_into};
use bevy_fuzzy_swarm::scene::SwarmScene;

use crate::plots::{PlotFormat, PlotResult, plot_metrics, plot_snapshots, plot_trajectories};

/// The temporary folder being written now, so an interrupt can remove it.
static PARTIAL: Mutex<Option<PathBuf>> = Mutex::new(None);

/// The file in each output folder that lists the files `fuzzy-swarm` wrote there.
pub const MANIFEST: &str = ".fuzzy-swarm";

/// Removes the temporary folder of a write in progress, if any (for a Ctrl-C handler).
pub fn remove_partial_output() {
    if let Ok(mut partial) = PARTIAL.lock()
        && let Some(dir) = partial.take()
    {
        let _ = fs::remove_dir_all(dir);
    }
}

/// How [`run_and_write`] writes a run's folder.
#[derive(Debug, Clone, Copy, Default)]
pub struct WriteOptions {
    /// Overwrite files in the folder that `fuzzy-swarm` did not write.
    pub force: bool,
    /// The plots' format.
    pub plot_format: PlotFormat,
}

/// Runs `scene` and writes its folder `out/<stem>/`; returns the folder and the run:
///
/// - `report.json`, its provenance naming this build's commit ([`GIT_COMMIT`](crate::GIT_COMMIT));
/// - `trajectories.csv` and `metrics.csv`, streamed as the run goes;
/// - `scene.resolved.ron`, the scene as the run played it (`options`' duration and controller
///   in) with every default filled in ([`SwarmScene::to_ron`]), which `fuzzy-swarm run` takes
///   as it is;
/// - the three plots, PNG or SVG.
///
/// Everything is written to a temporary folder first (see [`write_files`]): a run that is
/// interrupted ([`RunOptions::stop`](bevy_fuzzy_swarm::report::RunOptions::stop)) or fails publishes nothing, and its
/// half-written folder is removed.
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
            write_rest(dir, scene, run, write.plot_format)
        },
    )
}

/// A run's folder `out/stem` (replacing files it wrote before, others only when `force`),
/// for either dimension's runs: `scene.resolved.ron` (`resolved`), `trajectories.csv` and
/// `metrics.csv` as `run` streams them, then, unless `interrupted` says the run was stopped
/// (an `Interrupted` error, nothing published), whatever `rest` writes beside them.
pub fn write_run<R>(
    out: &Path,
    (stem, force): (&str, bool),
    resolved: String,
    run: impl FnOnce(&mut dyn std::io::Write, &mut dyn std::io::Write) -> std::io::Result<R>,
    interrupted: impl Fn(&R) -> bool,
    rest: impl FnOnce(&Path, &mut R) -> std::io::Result<()>,
) -> std::io::Result<(PathBuf, R)> {
    let mut result = None;
    let dir = write_files(out, stem, force, |dir| {
        fs::write(dir.join("scene.resolved.ron"), resolved)?;
        let mut csv = BufWriter::new(fs::File::create(dir.join("trajectories.csv"))?);
        let mut metrics = BufWriter::new(fs::File::create(dir.join("metrics.csv"))?);
        let mut done = run(&mut csv, &mut metrics)?;
        drop((csv, metrics));
        if interrupted(&done) {
            return Err(std::io::Error::new(std::io::ErrorKind::Interrupted, "interrupted"));
        }
        rest(dir, &mut done)?;
        result = Some(done);
        Ok(())
    })?;
    match result {
        Some(done) => Ok((dir, done)),
        None => Err(std::io::Error::other("the run produced nothing")),
    }
}

/// Runs `write` on a fresh temporary folder beside `out/<stem>/`, then moves each file it
/// wrote into `out/<stem>/` (created if needed) and removes the temporary folder.
///
/// - If `write` fails, nothing is moved: a failed run leaves nothing half-written.
/// - A file already in `out/<stem>/` is replaced only if an earlier run wrote it (it is
///   listed in the folder's [`MANIFEST`]) or `force` is set; otherwise nothing is moved and
///   the error says which file is in the way. Files of other names are left alone.
pub fn write_files(
    out: &Path,
    stem: &str,
    force: bool,
    write: impl FnOnce(&Path) -> std::io::Result<()>,
) -> std::io::Result<PathBuf> {
    fs::create_dir_all(out)?;
    let target = out.join(stem);
    let temp = out.join(format!(".{stem}.partial-{}", std::process::id()));
    if temp.exists() {
        fs::remove_dir_all(&temp)?;
    }
    fs::create_dir_all(&temp)?;
    if let Ok(mut partial) = PARTIAL.lock() {
        *partial = Some(temp.clone());
    }
    let result = write(&temp).and_then(|()| publish(&temp, &target, force));
    if let Ok(mut partial) = PARTIAL.lock() {
        *partial = None;
    }
    let _ = fs::remove_dir_all(&temp);
    result.map(|()| target)
}

fn publish(temp: &Path, target: &Path, force: bool) -> std::io::Result<()> {
    if target.exists() && !target.is_dir() {
        return Err(std::io::Error::new(
            std::io::ErrorKind::AlreadyExists,
            format!("{} exists and is not a folder", target.display()),
        ));
    }
    let manifest = target.join(MANIFEST);
    let mut ours: Vec<String> = fs::read_to_string(&manifest)
        .map(|t| t.lines().map(str::to_owned).collect())
        .unwrap_or_default();
    let mut names: Vec<String> = fs::read_dir(temp)?
        .map(|e| e.map(|e| e.file_name().to_string_lossy().into_owned()))
        .collect::<Result<_, _>>()?;
    names.sort();
    if !force
        && let Some(name) = names.iter().find(|n| target.join(n).exists() && !ours.contains(n))
    {
        return Err(std::io::Error::new(
            std::io::ErrorKind::AlreadyExists,
            format!(
                "{} exists and was not written by fuzzy-swarm; pass --force to overwrite it",
                target.join(name).display()
            ),
        ));
    }
    fs::create_dir_all(target)?;
    for name in &names {
        fs::rename(temp.join(name), target.join(name))?;
        if !ours.contains(name) {
            ours.push(name.clone());
        }
    }
    ours.sort();
    fs::write(manifest, ours.join("\n") + "\n")
}

fn write_rest(
    dir: &Path,
    scene: &SwarmScene,
    run: &RunOutput,
    format: PlotFormat,
) -> std::io::Result<()> {
    write_json(dir, "report.json", &run.report)?;
    let plot = |name: &str, f: fn(&Path, &SwarmScene, &RunOutput) -> PlotResult| {
        let name = format!("{name}.{}", format.extension());
        f(&dir.join(&name), scene, run).map_err(|e| std::io::Error::other(format!("{name}: {e}")))
    };
    plot("trajectories", plot_trajectories)?;
    plot("snapshots", plot_snapshots)?;
    plot("metrics", plot_metrics)?;
    if let Some(timings) = &run.timings {
        write_json(dir, "timings.json", timings)?;
    }
    Ok(())
}

/// Writes `value` as pretty JSON, a newline after it, to `dir/name` (a run's `report.json` and
/// `timings.json`, of either dimension).
pub fn write_json(dir: &Path, name: &str, value: &impl serde::Serialize) -> std::io::Result<()> {
    let json = serde_json::to_string_pretty(value).map_err(std::io::Error::other)?;
    fs::write(dir.join(name), json + "\n")
}
