//! `fuzzy-swarm run`: scenes run headless, each into its own output folder.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::OnceLock;

use bevy_fuzzy_swarm::report::{self as plane, CONTROLLER_NAMES};
use bevy_fuzzy_swarm::scene::DEFAULT_MAX_ROBOTS;
use bevy_fuzzy_swarm3d::report as space;
use fuzzy_swarm_cli::plots::PlotFormat;
use fuzzy_swarm_cli::scene::AnyScene;
use fuzzy_swarm_cli::{WriteOptions, run_and_write};
use indicatif::{ProgressBar, ProgressStyle};

use super::{STOP, parse_sets, profile_edit, stem_of};

/// The most physics steps one run may take unless `--max-steps` allows more.
const DEFAULT_MAX_STEPS: u64 = 10_000_000;

/// `run`'s arguments.
#[derive(clap::Args)]
pub struct Args {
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
    /// Print nothing but errors (the global `-q`/`--quiet`, set before the command runs).
    #[arg(skip)]
    pub(crate) quiet: bool,
    /// Overwrite files in the output folder that fuzzy-swarm did not write.
    #[arg(long)]
    force: bool,
    /// The plots' file format.
    #[arg(long, value_enum, default_value_t = PlotFormat::Png)]
    plot_format: PlotFormat,
    /// Write timings.json (wall time per phase) beside the report and print the shares.
    #[arg(long)]
    timings: bool,
    /// Threads for Bevy's task pools (default: one for a scene whose swarms are too small
    /// for the forces' parallel loop, else one per core); the report is the same for any
    /// count.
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

/// Validates every scene, then runs each and writes its folder; prints a line per swarm.
pub fn run(
    Args {
        scenes,
        set,
        profile,
        out,
        seed,
        duration,
        strict,
        quiet,
        force,
        plot_format,
        timings,
        controller,
        threads,
        max_robots,
        max_steps,
    }: Args,
) -> ExitCode {
    // An override writes beside the scene's own results (`STEM-NAME`), never over them.
    let suffix = [profile.as_ref(), controller.as_ref()]
        .into_iter()
        .flatten()
        .map(|name| format!("-{name}"))
        .collect::<String>();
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
        sets.insert(0, profile_edit(profile));
    }
    // Validate every scene before running any, so bad input writes nothing.
    let mut loaded = Vec::new();
    let mut bad = false;
    for path in &scenes {
        match AnyScene::load(path, seed, max_robots, &sets) {
            Ok(scene) => {
                for w in scene.warnings() {
                    eprintln!("{}: {w}", path.display());
                }
                let (scene_duration, dt) = scene.duration_and_dt();
                let steps = (f64::from(duration.unwrap_or(scene_duration)) / f64::from(dt)).round();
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
        let write = WriteOptions { force, plot_format };
        let progress = show_bar.then_some(progress as fn(u64, u64));
        // The same options and the same lines for either dimension (their types are each
        // crate's own).
        macro_rules! run_and_report {
            ($report:ident, $run_and_write:path, $scene:expr) => {{
                let scene = $scene;
                let options = $report::RunOptions {
                    duration,
                    progress,
                    stop: Some(&STOP),
                    timings,
                    controller: controller.as_deref().and_then($report::parse_controller),
                    threads,
                    routing: None,
                };
                let written = $run_and_write(&out, &stem, write, scene, &options);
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
                failed |= !report_run!(scene, run, dir, quiet);
            }};
        }
        match &scene {
            AnyScene::Plane(scene) => run_and_report!(plane, run_and_write, scene),
            AnyScene::Space(scene) => {
                run_and_report!(space, fuzzy_swarm_cli::space::run_and_write, scene)
            }
        }
    }
    if strict && failed { ExitCode::from(1) } else { ExitCode::SUCCESS }
}

/// Prints a run's timings (when measured), each swarm's line and the verdict (unless
/// `--quiet`); evaluates to whether it passed. Either dimension's run: the reports have the
/// same fields.
macro_rules! report_run {
    ($scene:expr, $run:expr, $dir:expr, $quiet:expr) => {{
        let (scene, run, dir, quiet) = ($scene, &$run, &$dir, $quiet);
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
                        "{}:   left behind: {} at ({}), {:.1} from the goal (longest stall {:.1} s)",
                        scene.name,
                        r.robot,
                        r.position.map(|c| format!("{c:.1}")).join(", "),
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
        v.passed
    }};
}
use report_run;
