//! Writing a run's files: every output folder is filled through a temporary folder, so an
//! interrupted or failed run publishes nothing, and files `fuzzy-swarm` did not write are kept.

use std::fs;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use bevy_fuzzy_swarm::report::{RunOptions, RunOutput, run_scene_to};
use bevy_fuzzy_swarm::scene::SwarmScene;

use crate::plots::{PlotResult, plot_metrics, plot_snapshots, plot_trajectories};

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

/// Runs `scene` and writes `report.json`, `trajectories.csv` (streamed as the run goes)
/// and the three plots to `out/<stem>/`; returns the folder and the run.
///
/// Everything is written to a temporary folder first (see [`write_files`]): a run that is
/// interrupted ([`RunOptions::stop`](bevy_fuzzy_swarm::report::RunOptions::stop)) or fails publishes nothing, and its
/// half-written folder is removed.
pub fn run_and_write(
    out: &Path,
    stem: &str,
    force: bool,
    scene: &SwarmScene,
    options: &RunOptions,
) -> std::io::Result<(PathBuf, RunOutput)> {
    let mut result = None;
    let dir = write_files(out, stem, force, |dir| {
        let mut csv = BufWriter::new(fs::File::create(dir.join("trajectories.csv"))?);
        let run = run_scene_to(scene, options, &mut csv)?;
        drop(csv);
        if run.interrupted {
            return Err(std::io::Error::new(std::io::ErrorKind::Interrupted, "interrupted"));
        }
        write_rest(dir, scene, &run)?;
        result = Some(run);
        Ok(())
    })?;
    match result {
        Some(run) => Ok((dir, run)),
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

fn write_rest(dir: &Path, scene: &SwarmScene, run: &RunOutput) -> std::io::Result<()> {
    let json = serde_json::to_string_pretty(&run.report).map_err(std::io::Error::other)?;
    fs::write(dir.join("report.json"), json + "\n")?;
    let plot = |name: &str, f: fn(&Path, &SwarmScene, &RunOutput) -> PlotResult| {
        let path = dir.join(name);
        f(&path, scene, run).map_err(|e| std::io::Error::other(format!("{name}: {e}")))
    };
    plot("trajectories.png", plot_trajectories)?;
    plot("snapshots.png", plot_snapshots)?;
    plot("metrics.png", plot_metrics)?;
    if let Some(timings) = &run.timings {
        let json = serde_json::to_string_pretty(timings).map_err(std::io::Error::other)?;
        fs::write(dir.join("timings.json"), json + "\n")?;
    }
    Ok(())
}
