//! `fuzzy-swarm`: run scene files headless (report, trajectories, plots) or check them.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::OnceLock;
use std::sync::atomic::{AtomicBool, Ordering};

use bevy_fuzzy_swarm::report::{
    CONTROLLER_NAMES, RunOptions, compare_markdown, compare_row, controllers_csv,
    export_controllers, parse_controller, plot_controllers, remove_partial_output, run_and_write,
    scene_controllers, write_files,
};
use bevy_fuzzy_swarm::scene::{DEFAULT_MAX_ROBOTS, SwarmScene};
use bevy_fuzzy_swarm::sweep::{Shard, Sweep, merge};
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};

/// Multi-swarm fuzzy collision avoidance on Rapier rigid bodies.
#[derive(Parser)]
#[command(
    name = "fuzzy-swarm",
    version,
    about,
    after_help = "Exit codes: 0 done; 1 `run --strict` and a verdict did not pass; 2 bad input or \
                  usage; 130 interrupted (Ctrl-C), nothing written.\n\n\
                  Example: fuzzy-swarm run scenes/three_swarms.ron --out runs"
)]
struct Cli {
    /// Show more of the plugin's log (-v info, -vv debug, -vvv trace; RUST_LOG overrides).
    /// Warnings are shown by default.
    #[arg(short, long, action = clap::ArgAction::Count, global = true)]
    verbose: u8,
    #[command(subcommand)]
    command: Command,
}

/// Installs a log subscriber writing to stderr: warnings and errors by default, more with
/// `-v`, or what `RUST_LOG` says. (The viewer's own `LogPlugin` installs one of its own.)
fn install_log(verbose: u8) {
    use bevy::log::tracing_subscriber::{EnvFilter, fmt};
    let level = ["warn", "info", "debug", "trace"][usize::from(verbose.min(3))];
    let filter = EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new(level));
    let _ = fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .without_time()
        .with_target(false)
        .try_init();
}

#[derive(Subcommand)]
enum Command {
    /// Run scenes headless and write report.json, trajectories.csv and plots.
    #[command(
        after_help = "Exit codes: 0 done; 1 --strict and a verdict did not pass; 2 bad input; \
                      130 interrupted.\n\n\
                      Example: fuzzy-swarm run scenes/three_swarms.ron --seed 3 --strict --out runs"
    )]
    Run {
        /// Scene files (RON).
        #[arg(required = true)]
        scenes: Vec<PathBuf>,
        /// Set a scene field for this run (a sweep's field path and a RON value), e.g.
        /// `--set controllers.avoidance.safe_distance=80.0`; repeatable.
        #[arg(long = "set", value_name = "PATH=VALUE")]
        set: Vec<String>,
        /// Run the scene under a profile's defaults: `paper` (the paper's law) or `crate`
        /// (the tuned model); fields the scene sets still apply (the same as
        /// `--set profile=Paper`).
        #[arg(long, value_parser = ["paper", "crate"])]
        profile: Option<String>,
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
        /// Overwrite files in the output folder that fuzzy-swarm did not write.
        #[arg(long)]
        force: bool,
        /// Write timings.json (wall time per phase) beside the report and print the shares.
        #[arg(long)]
        timings: bool,
        /// Threads for Bevy's task pools (default: one per core); the report is the same for
        /// any count.
        #[arg(long)]
        threads: Option<usize>,
        /// Replace the scene's controller: fuzzy, orca (velocity set as RVO2 does), orca-tracking
        /// (ORCA behind the plugin's actuation), or none (goal force only).
        #[arg(long, value_parser = CONTROLLER_NAMES)]
        controller: Option<String>,
        /// Refuse scenes with more robots than this.
        #[arg(long, default_value_t = DEFAULT_MAX_ROBOTS)]
        max_robots: usize,
        /// Refuse runs of more physics steps than this.
        #[arg(long, default_value_t = DEFAULT_MAX_STEPS)]
        max_steps: u64,
    },
    /// Plot and tabulate the scene's fuzzy systems (controllers.png, controllers.csv).
    #[command(
        after_help = "Exit codes: 0 written; 2 bad input or the output cannot be written.\n\n\
                      Example: fuzzy-swarm controllers scenes/three_swarms.ron --out runs --export"
    )]
    Controllers {
        /// Scene file (RON).
        scene: PathBuf,
        /// Output folder; writes DIR/STEM/controllers.png and controllers.csv.
        #[arg(long, default_value = "runs")]
        out: PathBuf,
        /// Overwrite files in the output folder that fuzzy-swarm did not write.
        #[arg(long)]
        force: bool,
        /// Also write every system as OWNER-SYSTEM.fis and .fll (MATLAB, fuzzylite).
        #[arg(long)]
        export: bool,
    },
    /// Run every controller on every scene; write compare.md and compare.json.
    #[command(
        after_help = "Exit codes: 0 written; 1 --strict and a run did not pass; 2 bad input or the \
                      output cannot be written.\n\n\
                      Example: fuzzy-swarm compare scenes/*.ron --controllers fuzzy,orca --out runs"
    )]
    Compare {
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
    },
    /// Watch a scene in a window (needs the `viewer` feature).
    #[command(
        after_help = "Exit codes: 0 closed or screenshot written; 2 bad input, or built without \
                      the `viewer` feature.\n\n\
                      Example: fuzzy-swarm view scenes/three_swarms.ron --speed 4"
    )]
    View {
        /// Scene file (RON).
        scene: PathBuf,
        /// Replace the scene's seed.
        #[arg(long)]
        seed: Option<u64>,
        /// Replace the scene's duration (simulated seconds).
        #[arg(long)]
        duration: Option<f32>,
        /// Replace the scene's controller: fuzzy, orca (velocity set as RVO2 does), orca-tracking
        /// (ORCA behind the plugin's actuation), or none (goal force only).
        #[arg(long, value_parser = CONTROLLER_NAMES)]
        controller: Option<String>,
        /// Simulation speed: 1 is real time; + and − in the window double and halve it.
        #[arg(long, default_value_t = 1.0)]
        speed: f32,
        /// Start paused (Space resumes, → steps).
        #[arg(long)]
        paused: bool,
        /// Start with the force vectors shown (F toggles them).
        #[arg(long)]
        forces: bool,
        /// Window size, WIDTHxHEIGHT in logical pixels.
        #[arg(long, default_value = "1280x800", value_parser = parse_window)]
        window: (u32, u32),
        /// When the run is done, save a PNG screenshot here (and FILE.json: where every robot
        /// and goal is, in pixels), then exit.
        #[arg(long)]
        screenshot: Option<PathBuf>,
        /// Refuse scenes with more robots than this.
        #[arg(long, default_value_t = DEFAULT_MAX_ROBOTS)]
        max_robots: usize,
    },
    /// Run a sweep: its scenes × controllers × varied fields × seeds, or one shard of them.
    #[command(
        after_help = "The shard: --shard I/N, else a Slurm job array's SLURM_ARRAY_TASK_ID of \
                      SLURM_ARRAY_TASK_COUNT, else a Kubernetes Indexed Job's JOB_COMPLETION_INDEX \
                      of --shard-count N; with none of these every cell runs and the summary is \
                      merged at the end. Cells already finished in DIR are skipped.\n\n\
                      Exit codes: 0 every cell of the shard has its report; 1 a cell could not \
                      run; 2 bad input or DIR holds another sweep; 130 interrupted (finished \
                      cells stay).\n\n\
                      Example: fuzzy-swarm sweep sweeps/seeds.ron --out sweep --shard 0/4 --jobs 2"
    )]
    Sweep {
        /// Sweep file (RON).
        sweep: PathBuf,
        /// Output folder: plan.json, cells/ID.json, and (merged) summary.csv, summary.json.
        #[arg(long, default_value = "sweep")]
        out: PathBuf,
        /// Run shard I of N (cell k belongs to shard k mod N).
        #[arg(long, value_parser = Shard::parse)]
        shard: Option<Shard>,
        /// The number of shards, for a Kubernetes Indexed Job (JOB_COMPLETION_INDEX).
        #[arg(long)]
        shard_count: Option<usize>,
        /// Cells run at once, each single-threaded (default: one per core).
        #[arg(long)]
        jobs: Option<usize>,
        /// Print nothing but errors.
        #[arg(long)]
        quiet: bool,
    },
    /// Merge a sweep's cell reports: DIR/summary.csv, DIR/summary.json and plots.
    #[command(
        after_help = "Exit codes: 0 written, every cell there; 1 written, but cells are missing \
                      (listed); 2 DIR is not a sweep's folder or cannot be written.\n\n\
                      Example: fuzzy-swarm merge sweep"
    )]
    Merge {
        /// A sweep's output folder.
        dir: PathBuf,
        /// Print nothing but errors.
        #[arg(long)]
        quiet: bool,
    },
    /// Validate scenes only (and warn about robots fast enough to cross between steps).
    #[command(
        after_help = "Exit codes: 0 every scene is valid; 2 a scene is not (every problem is \
                      listed with its file, line and field).\n\n\
                      Example: fuzzy-swarm check scenes/*.ron"
    )]
    Check {
        /// Scene files (RON).
        #[arg(required = true)]
        scenes: Vec<PathBuf>,
        /// Set a scene field before checking (as `run --set`); repeatable.
        #[arg(long = "set", value_name = "PATH=VALUE")]
        set: Vec<String>,
        /// Refuse scenes with more robots than this.
        #[arg(long, default_value_t = DEFAULT_MAX_ROBOTS)]
        max_robots: usize,
    },
}

fn parse_window(text: &str) -> Result<(u32, u32), String> {
    let parsed = text.split_once('x').and_then(|(w, h)| Some((w.parse().ok()?, h.parse().ok()?)));
    match parsed {
        Some((w, h)) if w >= 64 && h >= 64 && w <= 16384 && h <= 16384 => Ok((w, h)),
        _ => Err(format!("expected WIDTHxHEIGHT (64 to 16384 each), got \"{text}\"")),
    }
}

/// `fuzzy-swarm view`: the window, when the binary has it.
#[allow(clippy::too_many_arguments)]
fn view(
    path: &Path,
    seed: Option<u64>,
    duration: Option<f32>,
    controller: Option<String>,
    options: ViewArgs,
    max_robots: usize,
) -> ExitCode {
    let mut scene = match load(path, seed, max_robots) {
        Ok(scene) => scene,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::from(2);
        }
    };
    if let Some(d) = duration {
        if !(d.is_finite() && d > 0.0) {
            eprintln!("error: --duration must be a positive number of seconds, got {d}");
            return ExitCode::from(2);
        }
        scene.time.duration = d;
    }
    if let Some(controller) = controller.as_deref().and_then(parse_controller) {
        scene.controller = controller;
    }
    if !(options.speed.is_finite() && options.speed > 0.0) {
        eprintln!("error: --speed must be a positive number, got {}", options.speed);
        return ExitCode::from(2);
    }
    open_window(scene, options)
}

/// The `view` options that only the window reads.
#[cfg_attr(not(feature = "viewer"), allow(dead_code))]
struct ViewArgs {
    speed: f32,
    paused: bool,
    forces: bool,
    window: (u32, u32),
    screenshot: Option<PathBuf>,
}

#[cfg(feature = "viewer")]
fn open_window(scene: SwarmScene, args: ViewArgs) -> ExitCode {
    use bevy_fuzzy_swarm::viewer::{ViewOptions, view_app};
    let options = ViewOptions {
        steps: None,
        speed: args.speed,
        paused: args.paused,
        show_forces: args.forces,
        window: args.window,
        screenshot: args.screenshot,
    };
    match view_app(scene, &options).run() {
        bevy::app::AppExit::Success => ExitCode::SUCCESS,
        bevy::app::AppExit::Error(_) => ExitCode::FAILURE,
    }
}

#[cfg(not(feature = "viewer"))]
fn open_window(_scene: SwarmScene, _args: ViewArgs) -> ExitCode {
    eprintln!(
        "error: this fuzzy-swarm was built without its window; rebuild it with the viewer \
         feature: cargo run --release --features viewer -- view SCENE"
    );
    ExitCode::from(2)
}

/// The most physics steps one run may take unless `--max-steps` allows more.
const DEFAULT_MAX_STEPS: u64 = 10_000_000;

/// Set by Ctrl-C: the run stops after the current step and writes nothing.
static STOP: AtomicBool = AtomicBool::new(false);

fn load(path: &Path, seed: Option<u64>, max_robots: usize) -> Result<SwarmScene, String> {
    load_set(path, seed, max_robots, &[])
}

/// Loads a scene with `--set` edits (field path, value) applied before it is validated.
fn load_set(
    path: &Path,
    seed: Option<u64>,
    max_robots: usize,
    sets: &[(String, serde_json::Value)],
) -> Result<SwarmScene, String> {
    if sets.is_empty() {
        return SwarmScene::load_with(path, max_robots, seed).map_err(|e| e.to_string());
    }
    SwarmScene::load_edited(path, max_robots, |file| {
        if let Some(seed) = seed {
            file.seed = seed;
        }
        bevy_fuzzy_swarm::sweep::apply_edits(file, sets)
    })
    .map_err(|e| e.to_string())
}

/// `--set PATH=VALUE` arguments as field paths and values (RON, as a sweep's `vary` takes).
fn parse_sets(sets: &[String]) -> Result<Vec<(String, serde_json::Value)>, String> {
    sets.iter()
        .map(|arg| {
            let (path, value) = arg
                .split_once('=')
                .ok_or_else(|| format!("error: --set {arg}: expected PATH=VALUE"))?;
            let value: ron::Value = ron::from_str(value)
                .map_err(|e| format!("error: --set {arg}: the value is not RON: {e}"))?;
            let value =
                serde_json::to_value(value).map_err(|e| format!("error: --set {arg}: {e}"))?;
            Ok((path.trim().to_string(), value))
        })
        .collect()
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
    if !matches!(cli.command, Command::View { .. }) {
        install_log(cli.verbose);
    }
    // Ctrl-C: stop the run; a write in progress is removed so nothing is half-written.
    let _ = ctrlc::set_handler(|| {
        if STOP.swap(true, Ordering::SeqCst) {
            remove_partial_output();
            std::process::exit(130);
        }
        remove_partial_output();
    });
    match cli.command {
        Command::Sweep { sweep, out, shard, shard_count, jobs, quiet } => {
            run_sweep(&sweep, &out, shard, shard_count, jobs, quiet)
        }
        Command::Merge { dir, quiet } => merge_sweep(&dir, quiet),
        Command::Compare { scenes, controllers, out, force, seed, strict, quiet } => {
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
            let parent =
                out.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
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
        Command::View {
            scene,
            seed,
            duration,
            controller,
            speed,
            paused,
            forces,
            window,
            screenshot,
            max_robots,
        } => view(
            &scene,
            seed,
            duration,
            controller,
            ViewArgs { speed, paused, forces, window, screenshot },
            max_robots,
        ),
        Command::Check { scenes, set, max_robots } => {
            let sets = match parse_sets(&set) {
                Ok(sets) => sets,
                Err(e) => {
                    eprintln!("{e}");
                    return ExitCode::from(2);
                }
            };
            let mut bad = false;
            for path in &scenes {
                match load_set(path, None, max_robots, &sets) {
                    Ok(scene) => {
                        for w in scene.warnings() {
                            eprintln!("{}: {w}", path.display());
                        }
                        println!(
                            "{}: ok ({} swarms, {} robots)",
                            path.display(),
                            scene.swarms.len(),
                            scene.robot_count()
                        )
                    }
                    Err(e) => {
                        eprintln!("{e}");
                        bad = true;
                    }
                }
            }
            if bad { ExitCode::from(2) } else { ExitCode::SUCCESS }
        }
        Command::Controllers { scene: path, out, force, export } => {
            let scene = match SwarmScene::load(&path) {
                Ok(scene) => scene,
                Err(e) => {
                    eprintln!("{e}");
                    return ExitCode::from(2);
                }
            };
            let curves = scene_controllers(&scene);
            let stem = stem_of(&path);
            let written = write_files(&out, &stem, force, |dir| {
                std::fs::write(dir.join("controllers.csv"), controllers_csv(&curves))?;
                if export {
                    for (name, text) in export_controllers(&curves) {
                        std::fs::write(dir.join(name), text)?;
                    }
                }
                plot_controllers(&dir.join("controllers.png"), &curves)
                    .map_err(|e| std::io::Error::other(e.to_string()))
            });
            match written {
                Ok(dir) => {
                    for c in &curves {
                        match c.peaks.source() {
                            Some(system) => println!(
                                "{}: {} from `{}` ({:?}, {} sets over [{}, {}], {:?}), a table of {} points",
                                c.owner,
                                c.system,
                                system.name,
                                system.kind,
                                system.input.terms.len(),
                                system.input.range.0,
                                system.input.range.1,
                                system.defuzzifier,
                                c.peaks.input().len()
                            ),
                            None => {
                                let (lo, hi) = c.peaks.domain();
                                println!(
                                    "{}: {} {} sets over [{lo}, {hi}]",
                                    c.owner,
                                    c.system,
                                    c.peaks.input().len()
                                );
                            }
                        }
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
        Command::Run {
            scenes,
            set,
            profile,
            out,
            seed,
            duration,
            strict,
            quiet,
            force,
            timings,
            controller,
            threads,
            max_robots,
            max_steps,
        } => {
            // An override writes beside the scene's own results (`STEM-NAME`), never over them.
            let suffix = [profile.as_ref(), controller.as_ref()]
                .into_iter()
                .flatten()
                .map(|name| format!("-{name}"))
                .collect::<String>();
            let controller = controller.as_deref().and_then(parse_controller);
            if let Some(d) = duration.filter(|d| !(d.is_finite() && *d > 0.0)) {
                eprintln!("error: --duration must be a positive number of seconds, got {d}");
                return ExitCode::from(2);
            }
            let mut sets = match parse_sets(&set) {
                Ok(sets) => sets,
                Err(e) => {
                    eprintln!("{e}");
                    return ExitCode::from(2);
                }
            };
            if let Some(profile) = &profile {
                // The profile's variant as the scene file's serde form names it.
                let variant = if profile == "paper" { "Paper" } else { "Crate" };
                sets.insert(0, ("profile".into(), serde_json::Value::String(variant.into())));
            }
            // Validate every scene before running any, so bad input writes nothing.
            let mut loaded = Vec::new();
            let mut bad = false;
            for path in &scenes {
                match load_set(path, seed, max_robots, &sets) {
                    Ok(scene) => {
                        for w in scene.warnings() {
                            eprintln!("{}: {w}", path.display());
                        }
                        let steps = (f64::from(duration.unwrap_or(scene.time.duration))
                            / f64::from(scene.time.dt))
                        .round();
                        if steps > max_steps as f64 {
                            eprintln!(
                                "{}: {steps} physics steps (duration / dt) is more than the limit of {max_steps}; \
                                 shorten `time.duration`, lengthen `time.dt`, or pass --max-steps",
                                path.display()
                            );
                            bad = true;
                        } else {
                            loaded.push((path, scene));
                        }
                    }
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
                let stem = stem_of(path) + &suffix;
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
                let options = RunOptions {
                    duration,
                    progress: show_bar.then_some(progress as fn(u64, u64)),
                    stop: Some(&STOP),
                    timings,
                    controller,
                    threads,
                    routing: None,
                };
                let written = run_and_write(&out, &stem, force, &scene, &options);
                if let Some(bar) = BAR.get() {
                    bar.finish_and_clear();
                }
                let (dir, run) = match written {
                    Ok(done) => done,
                    Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {
                        eprintln!("interrupted: {} was not written", out.join(&stem).display());
                        return ExitCode::from(130);
                    }
                    Err(e) => {
                        eprintln!("error: cannot write the outputs of {}: {e}", path.display());
                        return ExitCode::from(2);
                    }
                };
                if let Some(t) = &run.timings
                    && !quiet
                {
                    let share = |x: f64| 100.0 * x / t.wall_seconds.max(1e-9);
                    println!(
                        "{}: {} steps in {:.2} s ({:.0} steps/s, {:.1}x real time): swarm forces {:.1} %, physics {:.1} %, contacts {:.1} %, other {:.1} %",
                        scene.name,
                        t.steps,
                        t.wall_seconds,
                        t.steps as f64 / t.wall_seconds.max(1e-9),
                        run.report.simulated_seconds as f64 / t.wall_seconds.max(1e-9),
                        share(t.sets.swarm_forces),
                        share(t.sets.physics),
                        share(t.sets.contacts),
                        share(t.sets.other),
                    );
                }
                let v = &run.report.verdict;
                failed |= !v.passed;
                if !quiet {
                    for s in &run.report.swarms {
                        println!(
                            "{}: {:<12} {:>3} robots  arrived {:>7}  clearance {:>7}  distortion {:.3}  shape {}  contacts {} (inter {}, intra {}, obstacle {}, wall {})",
                            scene.name,
                            s.name,
                            s.robots,
                            s.arrived_at.map_or("never".into(), |t| format!("{t:.1} s")),
                            s.min_clearance.as_ref().map_or("-".into(), |c| {
                                format!("{}{:.1}", if c.exact { "" } else { ">" }, c.value)
                            }),
                            s.max_formation_distortion,
                            s.final_shape_error.map_or("-".into(), |e| format!("{e:.3}")),
                            s.contacts.total(),
                            s.contacts.inter,
                            s.contacts.intra,
                            s.contacts.obstacle,
                            s.contacts.wall,
                        );
                        for r in &s.left_behind {
                            println!(
                                "{}:   left behind: {} at ({:.1}, {:.1}), {:.1} from the goal (longest stall {:.1} s)",
                                scene.name,
                                r.robot,
                                r.position[0],
                                r.position[1],
                                r.goal_distance,
                                s.max_stall
                            );
                        }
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

/// `fuzzy-swarm sweep`.
fn run_sweep(
    path: &Path,
    out: &Path,
    shard: Option<Shard>,
    shard_count: Option<usize>,
    jobs: Option<usize>,
    quiet: bool,
) -> ExitCode {
    let sweep = match Sweep::load(path) {
        Ok(sweep) => sweep,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::from(2);
        }
    };
    let from_env = match Shard::from_env(shard_count, |name| std::env::var(name).ok()) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    if shard.is_none() && from_env.is_none() && shard_count.is_some() {
        eprintln!(
            "error: --shard-count is for a Kubernetes Indexed Job, but JOB_COMPLETION_INDEX is not set"
        );
        return ExitCode::from(2);
    }
    let chosen = shard.or(from_env);
    let jobs = jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let bar = (!quiet && std::io::stderr().is_terminal()).then(|| {
        let bar = ProgressBar::new(0);
        bar.set_style(
            ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} cells ({eta})")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        bar.set_message(sweep.name.clone());
        bar
    });
    let done = |k: usize, n: usize| {
        if let Some(bar) = &bar {
            bar.set_length(n as u64);
            bar.set_position(k as u64);
        }
    };
    let ran = sweep.run_shard(out, chosen.unwrap_or(Shard::ALL), jobs.max(1), Some(&STOP), &done);
    if let Some(bar) = &bar {
        bar.finish_and_clear();
    }
    let ran = match ran {
        Ok(ran) => ran,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let which = chosen.map_or("all cells".into(), |s| format!("shard {}/{}", s.index, s.count));
    if !quiet {
        println!(
            "{}: {which}: {} cells, {} run, {} finished before -> {}",
            sweep.name,
            ran.owned,
            ran.ran,
            ran.skipped,
            out.display()
        );
    }
    for (id, why) in &ran.failed {
        eprintln!("error: cell {id}: {why}");
    }
    if ran.interrupted || STOP.load(Ordering::SeqCst) {
        eprintln!(
            "interrupted: the finished cells' reports stay in {}",
            out.join("cells").display()
        );
        return ExitCode::from(130);
    }
    if !ran.failed.is_empty() {
        return ExitCode::from(1);
    }
    if chosen.is_none() {
        return merge_sweep(out, quiet);
    }
    ExitCode::SUCCESS
}

/// `fuzzy-swarm merge`.
fn merge_sweep(dir: &Path, quiet: bool) -> ExitCode {
    let merged = match merge(dir) {
        Ok(merged) => merged,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let s = &merged.summary;
    if !quiet {
        for g in &s.groups {
            let values: Vec<String> =
                s.vary.iter().zip(&g.values).map(|(f, v)| format!(" {f}={v}")).collect();
            println!(
                "{} / {}{}: passed {}/{} ({:.0} %, 95 % CI {:.0}-{:.0} %)",
                g.scene,
                g.controller,
                values.concat(),
                g.passed,
                g.runs,
                100.0 * g.pass_rate,
                100.0 * g.pass_rate_95[0],
                100.0 * g.pass_rate_95[1]
            );
        }
        println!("-> {}: {}", dir.display(), merged.files.join(", "));
    }
    if s.missing.is_empty() {
        ExitCode::SUCCESS
    } else {
        eprintln!(
            "{} of {} cells have no report yet: {}",
            s.missing.len(),
            s.cells,
            s.missing.join(", ")
        );
        ExitCode::from(1)
    }
}
