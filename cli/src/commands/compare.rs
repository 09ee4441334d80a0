//! `fuzzy-swarm compare`: every chosen controller on every scene, as one table.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use bevy_fuzzy_swarm::report::{CONTROLLER_NAMES, compare_markdown, compare_row, parse_controller};
use bevy_fuzzy_swarm::scene::DEFAULT_MAX_ROBOTS;
use fuzzy_swarm_cli::write_files;

use super::{load, stem_of};

/// `compare`'s arguments.
#[derive(clap::Args)]
pub struct Args {
    /// Scene files (RON).
    #[arg(required = true)]
    scenes: Vec<PathBuf>,
    /// Controllers to compare, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "fuzzy,orca,orca-tracking,none", value_parser = CONTROLLER_NAMES)]
    controllers: Vec<String>,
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
    /// Print nothing but errors.
    #[arg(long)]
    quiet: bool,
}

/// Runs the comparison and writes `compare.md` and `compare.json` into the output folder.
pub fn run(Args { scenes, controllers, out, force, seed, strict, quiet }: Args) -> ExitCode {
    let mut loaded = Vec::new();
    for path in &scenes {
        match load(path, seed, DEFAULT_MAX_ROBOTS) {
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
            let Some(controller) = parse_controller(name) else { continue };
            let row = compare_row(stem, scene, controller);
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
        std::fs::write(dir.join("compare.md"), compare_markdown(&rows))?;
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
