use std::fs;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use super::plots::PlotResult;
use super::{RunOutput, plot_metrics, plot_snapshots, plot_trajectories};
use crate::scene::Scene;

/// Writes `report.json`, `trajectories.csv` and the three plots to `out/<stem>/`.
///
/// See [`write_files`] for how nothing is left half-written.
pub fn write_outputs(
    out: &Path,
    stem: &str,
    scene: &Scene,
    run: &RunOutput,
) -> std::io::Result<PathBuf> {
    write_files(out, stem, |dir| write_all(dir, scene, run))
}

/// Runs `write` on a fresh temporary folder beside `out/<stem>/`, then moves each file it
/// wrote into `out/<stem>/` (created if needed) and removes the temporary folder. If `write`
/// fails nothing is moved, so a failed run leaves nothing half-written; files of other names
/// already in `out/<stem>/` are left alone.
pub fn write_files(
    out: &Path,
    stem: &str,
    write: impl FnOnce(&Path) -> std::io::Result<()>,
) -> std::io::Result<PathBuf> {
    fs::create_dir_all(out)?;
    let target = out.join(stem);
    let temp = out.join(format!(".{stem}.partial-{}", std::process::id()));
    if temp.exists() {
        fs::remove_dir_all(&temp)?;
    }
    fs::create_dir_all(&temp)?;
    if let Err(e) = write(&temp) {
        let _ = fs::remove_dir_all(&temp);
        return Err(e);
    }
    fs::create_dir_all(&target)?;
    let mut names: Vec<_> =
        fs::read_dir(&temp)?.map(|e| e.map(|e| e.file_name())).collect::<Result<_, _>>()?;
    names.sort();
    for name in names {
        fs::rename(temp.join(&name), target.join(&name))?;
    }
    fs::remove_dir(&temp)?;
    Ok(target)
}

fn write_all(dir: &Path, scene: &Scene, run: &RunOutput) -> std::io::Result<()> {
    let json = serde_json::to_string_pretty(&run.report).map_err(std::io::Error::other)?;
    fs::write(dir.join("report.json"), json + "\n")?;
    let mut csv = BufWriter::new(fs::File::create(dir.join("trajectories.csv"))?);
    writeln!(csv, "t,swarm,robot,x,y,vx,vy")?;
    for (t, s, k, p, v) in &run.trajectories {
        writeln!(csv, "{t},{},{k},{},{},{},{}", scene.swarms[*s].name, p.x, p.y, v.x, v.y)?;
    }
    csv.flush()?;
    let plot = |name: &str, f: fn(&Path, &Scene, &RunOutput) -> PlotResult| {
        f(&dir.join(name), scene, run).map_err(|e| std::io::Error::other(format!("{name}: {e}")))
    };
    plot("trajectories.png", plot_trajectories)?;
    plot("snapshots.png", plot_snapshots)?;
    plot("metrics.png", plot_metrics)?;
    Ok(())
}
