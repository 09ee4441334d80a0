//! `fuzzy-swarm compare`: every chosen controller on every scene, as one table; with
//! `--profiles`, the ablation of the paper's form instead ([`fuzzy_swarm_cli::ablation`]).

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use bevy_fuzzy_swarm::report::{CONTROLLER_NAMES, CompareRow, compare_markdown};
use bevy_fuzzy_swarm::scene::DEFAULT_MAX_ROBOTS;
use fuzzy_swarm_cli::ablation::{ablation_markdown, ablation_row, load_model, models};
use fuzzy_swarm_cli::scene::AnyScene;
use fuzzy_swarm_cli::write_files;

use super::{parse_sets, profile_edit, stem_of};

/// `compare`'s arguments.
#[derive(clap::Args)]
pub struct Args {
    /// Scene files (RON).
    #[arg(required = true)]
    scenes: Vec<PathBuf>,
    /// Controllers to compare, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "fuzzy,orca,orca-tracking,none", value_parser = CONTROLLER_NAMES)]
    controllers: Vec<String>,
    /// The ablation instead: each scene with its own controller under the paper's profile,
    /// the crate's, and the crate's with each departure from the paper switched back alone.
    #[arg(long, conflicts_with_all = ["controllers", "profile"])]
    profiles: bool,
    /// Set a scene field in every scene (a sweep's field path and a RON value), e.g.
    /// `--set time.duration=60.0`; repeatable. Under `--profiles`, a model's own fields win.
    #[arg(long = "set", value_name = "PATH=VALUE")]
    set: Vec<String>,
    /// Run every scene under a profile's defaults: `paper` (the paper's law) or `crate`
    /// (the same as `--set profile=Paper` on `run`).
    #[arg(long, value_parser = ["paper", "crate"])]
    profile: Option<String>,
    /// Output folder for compare.md and compare.json.
    #[arg(long, default_value = "runs")]
    out: PathBuf,
    /// Overwrite files in the output folder that fuzzy-swarm did not write.
    #[arg(long)]
    force: bool,
    /// Replace every scene's seed.
    #[arg(long)]
    seed: Option<u64>,
    /// Exit with 1 when a run of any controller did not pass.
    #[arg(long)]
    strict: bool,
    /// Print nothing but errors (the global `-q`/`--quiet`, set before the command runs).
    #[arg(skip)]
    pub(crate) quiet: bool,
}

/// Runs the comparison and writes `compare.md` and `compare.json` into the output folder.
pub fn run(
    Args { scenes, controllers, profiles, set, profile, out, force, seed, strict, quiet }: Args,
) -> ExitCode {
    let mut sets = match parse_sets(&set) {
        Ok(sets) => sets,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::from(2);
        }
    };
    if profiles {
        return match ablation(&scenes, seed, &sets, quiet) {
            Ok(rows) => write(&rows, &ablation_markdown(&rows), &out, force, strict, quiet),
            Err(e) => {
                eprintln!("{e}");
                ExitCode::from(2)
            }
        };
    }
    if let Some(profile) = &profile {
        sets.insert(0, profile_edit(profile));
    }
    // Either dimension's scenes (the world's size says which), every one loaded first.
    let mut loaded = Vec::new();
    for path in &scenes {
        match AnyScene::load(path, seed, DEFAULT_MAX_ROBOTS, &sets) {
            Ok(scene) => loaded.push((stem_of(path), scene)),
            Err(e) => {
                eprintln!("{e}");
                return ExitCode::from(2);
            }
        }
    }
    let mut rows = Vec::new();
    for (stem, scene) in &loaded {
        for name in &controllers {
            let row = match scene.compare_row(stem, name) {
                Ok(row) => row,
                Err(e) => {
                    eprintln!("error: {e}");
                    return ExitCode::from(2);
                }
            };
            if !quiet {
                println!(
                    "{stem} / {name}: {} (inter {}, intra {}, obstacle {}, wall {})",
                    if row.passed { "passed" } else { "not passed" },
                    row.inter,
                    row.intra,
                    row.obstacle,
                    row.wall
                );
            }
            rows.push(row);
        }
    }
    write(&rows, &compare_markdown(&rows), &out, force, strict, quiet)
}

/// Every scene under every model of the ablation, in that order (every scene and model is
/// loaded first, so a bad file runs nothing).
fn ablation(
    scenes: &[PathBuf],
    seed: Option<u64>,
    sets: &[(String, serde_json::Value)],
    quiet: bool,
) -> Result<Vec<CompareRow>, String> {
    let models = models();
    let mut loaded = Vec::new();
    for path in scenes {
        for model in &models {
            loaded.push((stem_of(path), model, load_model(path, model, seed, sets)?));
        }
    }
    let mut rows = Vec::new();
    for (stem, model, scene) in &loaded {
        let row = ablation_row(stem, scene, model)?;
        if !quiet {
            let verdict = if row.passed { "passed" } else { "not passed" };
            println!("{stem} / {}: {verdict}", model.label);
        }
        rows.push(row);
    }
    Ok(rows)
}

/// Writes `compare.md` and `compare.json` into `out`; exit 1 under `strict` when a row did
/// not pass.
fn write(
    rows: &[CompareRow],
    markdown: &str,
    out: &Path,
    force: bool,
    strict: bool,
    quiet: bool,
) -> ExitCode {
    let failed = rows.iter().any(|r| !r.passed);
    let json = match serde_json::to_string_pretty(&rows) {
        Ok(json) => json,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    // compare.md and compare.json go straight into DIR.
    let parent = out.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let name = out.file_name().map_or("runs".into(), |n| n.to_string_lossy().into_owned());
    let written = write_files(parent, &name, force, |dir| {
        std::fs::write(dir.join("compare.md"), markdown)?;
        std::fs::write(dir.join("compare.json"), json + "\n")
    });
    match written {
        Ok(dir) => {
            if !quiet {
                println!("-> {}", dir.display());
            }
            if strict && failed { ExitCode::from(1) } else { ExitCode::SUCCESS }
        }
        Err(e) => {
            eprintln!("error: cannot write the comparison: {e}");
            ExitCode::from(2)
        }
    }
}
