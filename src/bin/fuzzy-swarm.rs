//! `fuzzy-swarm`: run scene files headless (report, trajectories, plots) or check them.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::OnceLock;

use bevy_fuzzy_swarm::report::{
    RunOptions, controllers_csv, plot_controllers, run_scene, scene_controllers, write_files,
    write_outputs,
};
use bevy_fuzzy_swarm::scene::{DEFAULT_MAX_ROBOTS, Scene};
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};

/// Multi-swarm fuzzy collision avoidance on Rapier rigid bodies.
#[derive(Parser)]
#[command(name = "fuzzy-swarm", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run scenes headless and write report.json, trajectories.csv and plots.
    Run {
        /// Scene files (RON).
        #[arg(required = true)]
        scenes: Vec<PathBuf>,
        /// Output folder; each scene writes to DIR/STEM/, STEM being the scene file name without `.ron`.
        #[arg(long, default_value = "runs")]
        out: PathBuf,
        /// Replace the scene's seed.
        #[arg(long)]
        seed: Option<u64>,
        /// Replace the scene's duration (simulated seconds).
        #[arg(long)]
        duration: Option<f32>,
        /// Exit with 1 when a verdict did not pass.
        #[arg(long)]
        strict: bool,
        /// Print nothing but errors.
        #[arg(long)]
        quiet: bool,
    },
    /// Plot and tabulate the scene's fuzzy systems (controllers.png, controllers.csv).
    Controllers {
        /// Scene file (RON).
        scene: PathBuf,
        /// Output folder; writes DIR/STEM/controllers.png and controllers.csv.
        #[arg(long, default_value = "runs")]
        out: PathBuf,
    },
    /// Validate scenes only.
    Check {
        /// Scene files (RON).
        #[arg(required = true)]
        scenes: Vec<PathBuf>,
    },
}

fn load(path: &Path, seed: Option<u64>) -> Result<Scene, String> {
    Scene::load_with(path, DEFAULT_MAX_ROBOTS, seed).map_err(|e| e.to_string())
}

fn stem_of(path: &Path) -> String {
    path.file_stem().map_or("scene".into(), |s| s.to_string_lossy().into_owned())
}

static BAR: OnceLock<ProgressBar> = OnceLock::new();

fn progress(step: u64, total: u64) {
    if let Some(bar) = BAR.get()
        && (step.is_multiple_of(50) || step == total)
    {
        bar.set_length(total);
        bar.set_position(step);
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Check { scenes } => {
            let mut bad = false;
            for path in &scenes {
                match Scene::load(path) {
                    Ok(scene) => println!(
                        "{}: ok ({} swarms, {} robots)",
                        path.display(),
                        scene.swarms.len(),
                        scene.robot_count()
                    ),
                    Err(e) => {
                        eprintln!("{e}");
                        bad = true;
                    }
                }
            }
            if bad { ExitCode::from(2) } else { ExitCode::SUCCESS }
        }
        Command::Controllers { scene: path, out } => {
            let scene = match Scene::load(&path) {
                Ok(scene) => scene,
                Err(e) => {
                    eprintln!("{e}");
                    return ExitCode::from(2);
                }
            };
            let curves = scene_controllers(&scene);
            let stem = stem_of(&path);
            let written = write_files(&out, &stem, |dir| {
                std::fs::write(dir.join("controllers.csv"), controllers_csv(&curves))?;
                plot_controllers(&dir.join("controllers.png"), &curves)
                    .map_err(|e| std::io::Error::other(e.to_string()))
            });
            match written {
                Ok(dir) => {
                    for c in &curves {
                        let (lo, hi) = c.peaks.domain();
                        println!(
                            "{}: {} {} sets over [{lo}, {hi}]",
                            c.owner,
                            c.system,
                            c.peaks.input().len()
                        );
                    }
                    println!("-> {}", dir.display());
                    ExitCode::SUCCESS
                }
                Err(e) => {
                    eprintln!("error: cannot write the controllers of {}: {e}", path.display());
                    ExitCode::from(2)
                }
            }
        }
        Command::Run { scenes, out, seed, duration, strict, quiet } => {
            if let Some(d) = duration.filter(|d| !(d.is_finite() && *d > 0.0)) {
                eprintln!("error: --duration must be a positive number of seconds, got {d}");
                return ExitCode::from(2);
            }
            // Validate every scene before running any, so bad input writes nothing.
            let mut loaded = Vec::new();
            let mut bad = false;
            for path in &scenes {
                match load(path, seed) {
                    Ok(scene) => loaded.push((path, scene)),
                    Err(e) => {
                        eprintln!("{e}");
                        bad = true;
                    }
                }
            }
            if bad {
                return ExitCode::from(2);
            }
            let mut failed = false;
            for (path, scene) in loaded {
                let stem =
                    path.file_stem().map_or("scene".into(), |s| s.to_string_lossy().into_owned());
                let show_bar = !quiet && std::io::stderr().is_terminal();
                if show_bar {
                    let bar = BAR.get_or_init(|| ProgressBar::new(0));
                    bar.reset();
                    bar.set_style(
                        ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} steps ({eta})")
                            .unwrap_or_else(|_| ProgressStyle::default_bar()),
                    );
                    bar.set_message(stem.clone());
                }
                let options =
                    RunOptions { duration, progress: show_bar.then_some(progress as fn(u64, u64)) };
                let run = run_scene(&scene, &options);
                if let Some(bar) = BAR.get() {
                    bar.finish_and_clear();
                }
                let dir = match write_outputs(&out, &stem, &scene, &run) {
                    Ok(dir) => dir,
                    Err(e) => {
                        eprintln!("error: cannot write the outputs of {}: {e}", path.display());
                        return ExitCode::from(2);
                    }
                };
                let v = &run.report.verdict;
                failed |= !v.passed;
                if !quiet {
                    for s in &run.report.swarms {
                        println!(
                            "{}: {:<12} {:>3} robots  arrived {:>7}  clearance {:>7}  distortion {:.3}  contacts {} (inter {}, intra {}, obstacle {}, wall {})",
                            scene.name,
                            s.name,
                            s.robots,
                            s.arrived_at.map_or("never".into(), |t| format!("{t:.1} s")),
                            s.min_clearance.map_or("-".into(), |c| format!("{c:.1}")),
                            s.max_formation_distortion,
                            s.contacts.total(),
                            s.contacts.inter,
                            s.contacts.intra,
                            s.contacts.obstacle,
                            s.contacts.wall,
                        );
                    }
                    println!(
                        "{}: {} -> {}",
                        scene.name,
                        if v.passed { "PASSED" } else { "NOT PASSED" },
                        dir.display()
                    );
                }
            }
            if strict && failed { ExitCode::from(1) } else { ExitCode::SUCCESS }
        }
    }
}
