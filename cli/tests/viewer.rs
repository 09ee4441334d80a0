//! The window, for real: `fuzzy-swarm view` under Xvfb (Mesa's software Vulkan), a screenshot
//! after a known number of steps through Bevy's screenshot API, and assertions on its
//! pixels; the state the window ends in is the headless runner's.
//!
//! Needs the `viewer` feature and an X display: `$DISPLAY`, or `xvfb-run` to start one
//! (`.ci/run` installs Debian's `xvfb` and `mesa-vulkan-drivers`).
#![cfg(feature = "viewer")]

use std::path::PathBuf;
use std::process::Command;
use std::sync::OnceLock;

use bevy::math::Vec2;
use bevy_fuzzy_swarm::report::{RunOptions, run_scene};
use bevy_fuzzy_swarm::scene::{ObstacleSpec, SwarmScene};
use image::{Rgb, RgbImage};
use serde_json::Value;

mod support;

const SCENE: &str = "scenes/three_swarms.ron";
/// Simulated seconds before the screenshot: 150 steps of 0.02 s.
const SECONDS: f32 = 3.0;

/// The viewer run under `timeout` (a window that never closes fails the test after
/// [`VIEWER_LIMIT`] instead of hanging it), inside `xvfb-run` where no display is set.
fn view_command(args: &[&str]) -> Command {
    let exe = env!("CARGO_BIN_EXE_fuzzy-swarm");
    let mut cmd = Command::new("timeout");
    cmd.current_dir(support::repo_root());
    cmd.args(["--kill-after=10", VIEWER_LIMIT]);
    if std::env::var_os("DISPLAY").is_none() {
        cmd.args(["xvfb-run", "-a", "-s", "-screen 0 1600x1000x24"]);
    }
    cmd.arg(exe).args(args);
    cmd
}

/// The longest one viewer run may take, in seconds (a software renderer draws the 150
/// steps in well under a minute).
const VIEWER_LIMIT: &str = "300";

/// The viewer's screenshot and its `.json`, taken once for every test here.
fn screenshot() -> &'static (RgbImage, Value) {
    static SHOT: OnceLock<(RgbImage, Value)> = OnceLock::new();
    SHOT.get_or_init(|| take_screenshot("three_swarms"))
}

/// Runs the viewer on `SCENE` to its screenshot; returns the image and its `.json`.
fn take_screenshot(name: &str) -> (RgbImage, Value) {
    take_screenshot_of(SCENE, SECONDS, name)
}

fn take_screenshot_of(scene: &str, seconds: f32, name: &str) -> (RgbImage, Value) {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("viewer");
    std::fs::create_dir_all(&dir).unwrap();
    let png = dir.join(format!("{name}.png"));
    let _ = std::fs::remove_file(&png);
    let duration = seconds.to_string();
    let out = view_command(&[
        "view",
        scene,
        "--duration",
        &duration,
        "--window",
        "1280x800",
        "--screenshot",
        png.to_str().unwrap(),
    ])
    .output()
    .unwrap_or_else(|e| panic!("cannot start the viewer (no $DISPLAY and no xvfb-run?): {e}"));
    assert!(
        out.status.success(),
        "viewer failed ({}):\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    let image = image::open(&png).unwrap().to_rgb8();
    let info: Value =
        serde_json::from_str(&std::fs::read_to_string(png.with_extension("json")).unwrap())
            .unwrap();
    (image, info)
}

fn rgb(v: &Value) -> [u8; 3] {
    let a = v.as_array().unwrap();
    [0, 1, 2].map(|k| a[k].as_u64().unwrap() as u8)
}

fn xy(v: &Value) -> Vec2 {
    Vec2::new(v[0].as_f64().unwrap() as f32, v[1].as_f64().unwrap() as f32)
}

fn close(a: Rgb<u8>, b: [u8; 3], tolerance: i32) -> bool {
    (0..3).all(|k| (i32::from(a.0[k]) - i32::from(b[k])).abs() <= tolerance)
}

fn pixel(image: &RgbImage, p: Vec2) -> Rgb<u8> {
    let x = (p.x.round() as i64).clamp(0, i64::from(image.width()) - 1) as u32;
    let y = (p.y.round() as i64).clamp(0, i64::from(image.height()) - 1) as u32;
    *image.get_pixel(x, y)
}

#[test]
fn the_screenshot_shows_the_field_every_swarm_at_its_robots_and_the_goal_stars() {
    let (image, info) = screenshot();
    assert_eq!((image.width(), image.height()), (1280, 800), "scale factor 1 under Xvfb");
    assert_eq!(info["steps"], 150);
    let field = rgb(&info["field"]);
    let swarms = info["swarms"].as_array().unwrap();
    assert_eq!(swarms.len(), 3);

    // Every robot and goal, to keep the background samples away from them.
    let mut things: Vec<(Vec2, f32)> = Vec::new();
    for swarm in swarms {
        let r = swarm["radius_px"].as_f64().unwrap() as f32;
        for robot in swarm["robots"].as_array().unwrap() {
            things.push((xy(&robot[1]), r));
        }
        things.push((xy(&swarm["goal_px"]), swarm["star_radius_px"].as_f64().unwrap() as f32));
    }

    // The background: the field's floor wherever nothing is drawn. Sample a grid over the
    // field's middle, away from robots, goals and the swarms' paths so far (the trails).
    let mut floor = 0;
    let mut samples = 0;
    for gx in 0..20 {
        for gy in 0..14 {
            let p = Vec2::new(360.0 + 28.0 * gx as f32, 130.0 + 40.0 * gy as f32);
            if things.iter().any(|&(q, r)| p.distance(q) < r + 60.0) {
                continue;
            }
            samples += 1;
            if close(pixel(image, p), field, 3) {
                floor += 1;
            }
        }
    }
    assert!(samples > 100, "{samples} background samples");
    assert!(floor * 10 >= samples * 9, "only {floor} of {samples} samples are the field colour");
    // Outside the field: the window's backdrop, darker than the floor.
    let corner = pixel(image, Vec2::new(1275.0, 795.0));
    assert!(!close(corner, field, 3) && corner.0.iter().all(|&c| c < 40), "corner {corner:?}");

    for swarm in swarms {
        let name = swarm["name"].as_str().unwrap();
        let color = rgb(&swarm["color"]);
        let r = swarm["radius_px"].as_f64().unwrap() as f32;
        assert!(r >= 3.0, "{name}: robots {r} px across");
        // The swarm's colour at its robots: every robot's disc is filled with it.
        let robots = swarm["robots"].as_array().unwrap();
        let mut filled = 0;
        for robot in robots {
            let p = xy(&robot[1]);
            let inside =
                [Vec2::ZERO, Vec2::new(0.5, 0.0), Vec2::new(-0.5, 0.0), Vec2::new(0.0, 0.5)];
            if inside.iter().all(|&d| close(pixel(image, p + d * r), color, 12)) {
                filled += 1;
            }
        }
        assert!(
            filled * 10 >= robots.len() * 9,
            "{name}: {filled} of {} robots drawn in {color:?}",
            robots.len()
        );
        // A goal star: its colour at the middle and along its five points, the floor between
        // the points.
        let goal = xy(&swarm["goal_px"]);
        let star = swarm["star_radius_px"].as_f64().unwrap() as f32;
        assert!(star >= 8.0, "{name}: star {star} px");
        assert!(
            close(pixel(image, goal), color, 12),
            "{name}: goal middle {:?}",
            pixel(image, goal)
        );
        for k in 0..5 {
            let point = std::f32::consts::FRAC_PI_2 + k as f32 * 2.0 * std::f32::consts::PI / 5.0;
            let between = point + std::f32::consts::PI / 5.0;
            // Screen y points down: flip the angle's y.
            let at = |angle: f32, d: f32| goal + Vec2::new(angle.cos(), -angle.sin()) * d;
            let arm = pixel(image, at(point, 0.5 * star));
            assert!(close(arm, color, 12), "{name}: star point {k} is {arm:?}, not {color:?}");
            let gap = pixel(image, at(between, 0.8 * star));
            assert!(!close(gap, color, 40), "{name}: between star points {k} is {gap:?}");
        }
    }
}

#[test]
fn the_window_ends_a_short_scene_where_the_headless_runner_does() {
    let (_, info) = screenshot();
    let scene = SwarmScene::load(support::repo(SCENE)).unwrap();
    let run = run_scene(&scene, &RunOptions { duration: Some(SECONDS), ..Default::default() });
    assert_eq!(info["steps"].as_u64().unwrap(), run.report.steps);
    let runner: Vec<Vec2> = run.recording.last.iter().flatten().map(|s| s.0).collect();
    let window: Vec<Vec2> = info["swarms"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|s| s["robots"].as_array().unwrap().iter().map(|r| xy(&r[0])))
        .collect();
    assert_eq!(window.len(), runner.len());
    for (k, (a, b)) in window.iter().zip(&runner).enumerate() {
        assert!(a == b, "robot {k}: window {a}, runner {b}");
    }
}

#[test]
fn the_screenshot_shows_walls_and_obstacles_in_their_colours() {
    let scene_file = "scenes/four_way_intersection.ron";
    let (image, info) = take_screenshot_of(scene_file, 0.5, "four_way_intersection");
    let scene = SwarmScene::load(support::repo(scene_file)).unwrap();
    let origin = xy(&info["origin_px"]);
    let scale = info["px_per_unit"].as_f64().unwrap() as f32;
    let to_px = |p: Vec2| origin + Vec2::new(p.x, -p.y) * scale;
    let (wall, obstacle) = (rgb(&info["wall"]), rgb(&info["obstacle"]));
    assert!(!scene.obstacles.is_empty());
    for spec in &scene.obstacles {
        let ObstacleSpec::Rect { center, size, .. } = spec else { continue };
        let c = Vec2::from(*center);
        // The middle and four points well inside the rectangle.
        for d in [Vec2::ZERO, Vec2::new(0.3, 0.3), Vec2::new(-0.3, 0.3), Vec2::new(0.3, -0.3)] {
            let p = to_px(c + d * Vec2::from(*size));
            assert!(
                close(pixel(&image, p), obstacle, 3),
                "obstacle at {c} is {:?}",
                pixel(&image, p)
            );
        }
        // Just outside it: not the obstacle.
        let outside = to_px(c + Vec2::new(0.5 * size.0 + 15.0, 0.0));
        assert!(!close(pixel(&image, outside), obstacle, 3), "obstacle bleeds at {c}");
    }
    // The walls, 50 units thick outside the field: the middle of each side.
    let (w, h) = scene.world.size;
    let mut walls_seen = 0;
    for p in [
        Vec2::new(w / 2.0, -25.0),
        Vec2::new(w / 2.0, h + 25.0),
        Vec2::new(-25.0, h / 2.0),
        Vec2::new(w + 25.0, h / 2.0),
    ] {
        let px = to_px(p);
        if px.y < 0.0 || px.y >= image.height() as f32 {
            continue; // framed out of the window
        }
        walls_seen += 1;
        assert!(close(pixel(&image, px), wall, 3), "wall at {p} is {:?}", pixel(&image, px));
    }
    assert!(walls_seen >= 2, "only {walls_seen} walls inside the window");
}

/// Two swarms of drones, one above the other's start, and a tower behind them as the
/// camera sees them (it looks from the south-west, from above). No walls: their wire frames
/// would cross the drones on the screen.
const DRONES: &str = r##"(name: "drones-view", world: (size: (1000.0, 1000.0, 600.0), walls: false),
    time: (duration: 60.0), robot: (radius: 15.0),
    swarms: [
        (name: "low", robots: 4, spawn: Grid(center: (300.0, 300.0, 100.0), spacing: 50.0),
         goal: (700.0, 300.0, 100.0), color: "#d62728"),
        (name: "high", robots: 4, spawn: Grid(center: (300.0, 300.0, 400.0), spacing: 50.0),
         goal: (300.0, 700.0, 400.0), color: "#1f77b4"),
    ],
    obstacles: [Cylinder(center: (850.0, 850.0, 150.0), radius: 50.0, height: 300.0)],
)"##;

#[test]
fn a_3d_scene_shows_its_drones_and_goals_in_perspective_where_the_runner_has_them() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("viewer");
    std::fs::create_dir_all(&dir).unwrap();
    let scene_file = dir.join("drones_view.ron");
    std::fs::write(&scene_file, DRONES).unwrap();
    let (image, info) = take_screenshot_of(scene_file.to_str().unwrap(), 1.0, "drones_view");
    assert_eq!(info["steps"], 50);
    // The state the window ends in is the headless runner's, in space.
    let scene = bevy_fuzzy_swarm3d::scene::SwarmScene::load(&scene_file).unwrap();
    let options =
        bevy_fuzzy_swarm3d::report::RunOptions { duration: Some(1.0), ..Default::default() };
    let run = bevy_fuzzy_swarm3d::report::run_scene(&scene, &options);
    let runner: Vec<[f32; 3]> =
        run.recording.last.iter().flatten().map(|s| s.0.to_array()).collect();
    let swarms = info["swarms"].as_array().unwrap();
    let window: Vec<[f32; 3]> = swarms
        .iter()
        .flat_map(|s| s["robots"].as_array().unwrap().iter())
        .map(|r| [0, 1, 2].map(|k| r[0][k].as_f64().unwrap() as f32))
        .collect();
    assert_eq!(window, runner);
    // Each drone a ball in its swarm's colour at its pixel; each goal's star too.
    let mut middles = Vec::new();
    for swarm in swarms {
        let (name, color) = (swarm["name"].as_str().unwrap(), rgb(&swarm["color"]));
        let r = swarm["radius_px"].as_f64().unwrap() as f32;
        assert!(r >= 3.0, "{name}: drones {r} px across");
        let robots = swarm["robots"].as_array().unwrap();
        let inside = [Vec2::ZERO, Vec2::new(0.4, 0.0), Vec2::new(-0.4, 0.0), Vec2::new(0.0, 0.4)];
        let filled = robots
            .iter()
            .map(|robot| xy(&robot[1]))
            .filter(|&p| inside.iter().all(|&d| close(pixel(&image, p + d * r), color, 12)))
            .count();
        assert!(filled == robots.len(), "{name}: {filled} of {} drones in {color:?}", robots.len());
        let goal = xy(&swarm["goal_px"]);
        assert!(close(pixel(&image, goal), color, 12), "{name}: goal {:?}", pixel(&image, goal));
        let n = robots.len() as f32;
        middles.push(robots.iter().map(|robot| xy(&robot[1])).sum::<Vec2>() / n);
    }
    // `+z` is up: the high swarm, 300 m above the low one's start, is higher on the screen
    // (pixel y points down), and the view looks down on the field from the south-west.
    assert!(middles[1].y + 50.0 < middles[0].y, "low at {}, high at {}", middles[0], middles[1]);
    // Above the field's far edge: the window's backdrop.
    let sky = pixel(&image, Vec2::new(1275.0, 5.0));
    assert!(sky.0.iter().all(|&c| c < 40), "the top corner is {sky:?}");
}
