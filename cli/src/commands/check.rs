//! `fuzzy-swarm check`: validate scenes only (and warn about what may go wrong in a run).

use std::path::PathBuf;
use std::process::ExitCode;

use bevy_fuzzy_swarm::scene::DEFAULT_MAX_ROBOTS;

use fuzzy_swarm_cli::scene::AnyScene;

use super::parse_sets;

/// `check`'s arguments.
#[derive(clap::Args)]
pub struct Args {
    /// Scene files (RON).
    #[arg(required = true)]
    scenes: Vec<PathBuf>,
    /// Set a scene field before checking (as `run --set`); repeatable.
    #[arg(long = "set", value_name = "PATH=VALUE")]
    set: Vec<String>,
    /// Refuse scenes with more robots than this.
    #[arg(long, default_value_t = DEFAULT_MAX_ROBOTS)]
    max_robots: usize,
}

/// Checks every scene; every problem of every scene is printed.
pub fn run(Args { scenes, set, max_robots }: Args) -> ExitCode {
    let sets = match parse_sets(&set) {
        Ok(sets) => sets,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::from(2);
        }
    };
    let mut bad = false;
    for path in &scenes {
        match AnyScene::load(path, None, max_robots, &sets) {
            Ok(scene) => {
                for w in scene.warnings() {
                    eprintln!("{}: {w}", path.display());
                }
                let ((swarms, robots), space) = (scene.counts(), scene.dimension_label());
                println!("{}: ok ({space}{swarms} swarms, {robots} robots)", path.display())
            }
            Err(e) => {
                eprintln!("{e}");
                bad = true;
            }
        }
    }
    if bad { ExitCode::from(2) } else { ExitCode::SUCCESS }
}
