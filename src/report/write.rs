use std::fs;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use super::plots::PlotResult;
use super::{RunOutput, plot_metrics, plot_snapshots, plot_trajectories};
use crate::scene::Scene;

/// Writes `report.json`, `trajectories.csv` and the three plots to `out/<stem>/`.
///
/// Everything is written into a temporary folder beside it first and renamed into place at
/// the end, so a failed run leaves nothing half-written. An existing `out/<stem>/` from an
/// earlier run is replaced.
pub fn write_outputs(
    out: &Path,
    stem: &str,
    scene: &Scene,
    run: &RunOutput,
) -> std::io::Result<PathBuf> {
    fs::create_dir_all(out)?;
    let target = out.join(stem);
    let temp = out.join(format!(".{stem}.partial-{}", std::process::id()));
    if temp.exists() {
        fs::remove_dir_all(&temp)?;
    }
    fs::create_dir_all(&temp)?;
    let result = write_all(&temp, scene, run);
    if let Err(e) = result {
        let _ = fs::remove_dir_all(&temp);
        return Err(e);
    }
    if target.exists() {
        fs::remove_dir_all(&target)?;
    }
    fs::rename(&temp, &target)?;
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
