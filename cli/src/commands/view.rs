//! `fuzzy-swarm view`: a scene in a window, when the binary is built with `viewer`; a 3-D
//! scene in the 3-D viewer (an orbiting camera).

use std::path::PathBuf;
use std::process::ExitCode;

use bevy_fuzzy_swarm::report::CONTROLLER_NAMES;
use bevy_fuzzy_swarm::scene::DEFAULT_MAX_ROBOTS;
use fuzzy_swarm_cli::scene::AnyScene;

/// `view`'s arguments.
#[derive(clap::Args)]
#[cfg_attr(not(feature = "viewer"), allow(dead_code))]
pub struct Args {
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
}

fn parse_window(text: &str) -> Result<(u32, u32), String> {
    let parsed = text.split_once('x').and_then(|(w, h)| Some((w.parse().ok()?, h.parse().ok()?)));
    match parsed {
        Some((w, h)) if w >= 64 && h >= 64 && w <= 16384 && h <= 16384 => Ok((w, h)),
        _ => Err(format!("expected WIDTHxHEIGHT (64 to 16384 each), got \"{text}\"")),
    }
}

/// Loads the scene (either dimension's) with the overrides and opens the window.
pub fn run(args: Args) -> ExitCode {
    let mut scene = match AnyScene::load(&args.scene, args.seed, args.max_robots, &[]) {
        Ok(scene) => scene,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::from(2);
        }
    };
    if let Some(d) = args.duration {
        if !(d.is_finite() && d > 0.0) {
            eprintln!("error: --duration must be a positive number of seconds, got {d}");
            return ExitCode::from(2);
        }
        match &mut scene {
            AnyScene::Plane(s) => s.time.duration = d,
            AnyScene::Space(s) => s.time.duration = d,
        }
    }
    if let Some(controller) = &args.controller {
        scene.set_controller(controller);
    }
    if !(args.speed.is_finite() && args.speed > 0.0) {
        eprintln!("error: --speed must be a positive number, got {}", args.speed);
        return ExitCode::from(2);
    }
    open_window(scene, args)
}

#[cfg(feature = "viewer")]
fn open_window(scene: AnyScene, args: Args) -> ExitCode {
    // The same options for either dimension's viewer (their types are each crate's own).
    macro_rules! options {
        ($viewer:path) => {{
            use $viewer as viewer;
            viewer::ViewOptions {
                steps: None,
                speed: args.speed,
                paused: args.paused,
                show_forces: args.forces,
                window: args.window,
                screenshot: args.screenshot.clone(),
            }
        }};
    }
    let exit = match scene {
        AnyScene::Plane(scene) => {
            let options = options!(bevy_fuzzy_swarm::viewer);
            bevy_fuzzy_swarm::viewer::view_app(scene, &options).run()
        }
        AnyScene::Space(scene) => {
            let options = options!(bevy_fuzzy_swarm3d::viewer);
            bevy_fuzzy_swarm3d::viewer::view_app(scene, &options).run()
        }
    };
    match exit {
        bevy::app::AppExit::Success => ExitCode::SUCCESS,
        bevy::app::AppExit::Error(_) => ExitCode::FAILURE,
    }
}

#[cfg(not(feature = "viewer"))]
fn open_window(_scene: AnyScene, _args: Args) -> ExitCode {
    eprintln!(
        "error: this fuzzy-swarm was built without its window; rebuild it with the viewer \
         feature: cargo run --release --features viewer -- view SCENE"
    );
    ExitCode::from(2)
}
