//! `SwarmViewerPlugin` in a user's own app: swarms spawned by code (no scene file, no
//! colours, no field), physics in `FixedUpdate`, the plugin's own camera framing them. A
//! screenshot after a known number of steps shows each swarm's robots in one palette colour
//! of its own, and a star of that colour at its goal.
//!
//! winit wants the main thread, so this test has its own `main` (`harness = false`); it
//! needs an X display (`.ci/run` runs it under `xvfb-run`).

use bevy::prelude::*;
use bevy::render::view::screenshot::{Screenshot, ScreenshotCaptured};
use bevy::window::WindowResolution;
use bevy_fuzzy_swarm::prelude::*;
use bevy_fuzzy_swarm::viewer::{SwarmViewerPlugin, ViewerCamera};
use bevy_rapier2d::prelude::*;

const STEPS: u64 = 40;

fn grid(corner: Vec2) -> impl Iterator<Item = Vec2> {
    (0..9).map(move |k| corner + Vec2::new(40.0 * (k % 3) as f32, 40.0 * (k / 3) as f32))
}

fn setup(mut commands: Commands, mut config: Query<&mut RapierConfiguration>) {
    for mut config in &mut config {
        config.gravity = Vec2::ZERO;
    }
    commands.spawn_swarm(
        SwarmSpec::new("west", Vec2::new(900.0, 300.0))
            .with_positions(grid(Vec2::new(100.0, 100.0))),
    );
    commands.spawn_swarm(
        SwarmSpec::new("east", Vec2::new(100.0, 300.0))
            .with_positions(grid(Vec2::new(820.0, 100.0))),
    );
}

/// Per swarm: its robots' pixels and its goal's pixel, taken when the screenshot is asked
/// for (virtual time is paused by then, so nothing moves).
#[derive(Resource, Default)]
struct Expected(Vec<(Vec<Vec2>, Vec2)>);

#[allow(clippy::too_many_arguments)]
fn screenshot_after_steps(
    mut commands: Commands,
    clock: Res<SwarmClock>,
    mut time: ResMut<Time<Virtual>>,
    mut waited: Local<u32>,
    camera: Query<(&Camera, &GlobalTransform), With<ViewerCamera>>,
    swarms: Query<(&Swarm, &SwarmMembers)>,
    robots: Query<&Transform, With<Robot>>,
    mut expected: ResMut<Expected>,
) {
    if clock.step < STEPS {
        return;
    }
    time.pause();
    *waited += 1;
    if *waited != 8 {
        return;
    }
    let (camera, at) = camera.single().expect("the plugin spawned its camera");
    let px = |p: Vec2| camera.world_to_viewport(at, p.extend(0.0)).unwrap();
    for (swarm, members) in &swarms {
        let pixels = robots.iter_many(members.robots()).map(|t| px(t.translation.truncate()));
        expected.0.push((pixels.collect(), px(swarm.goal)));
    }
    commands.spawn(Screenshot::primary_window()).observe(check);
}

fn close(a: [u8; 3], b: [u8; 3]) -> bool {
    (0..3).all(|k| (i32::from(a[k]) - i32::from(b[k])).abs() <= 12)
}

fn check(
    captured: On<ScreenshotCaptured>,
    expected: Res<Expected>,
    mut exit: MessageWriter<AppExit>,
) {
    let image = captured.image.clone().try_into_dynamic().unwrap().to_rgb8();
    // Kept for a look: target/tmp/viewer_plugin.png.
    let _ = image.save(std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("viewer_plugin.png"));
    let at = |p: Vec2| image.get_pixel(p.x.round() as u32, p.y.round() as u32).0;
    let mut problems = Vec::new();
    let mut seen = Vec::new();
    for (k, (robots, goal)) in expected.0.iter().enumerate() {
        let color = at(robots[0]);
        if !SwarmColor::PALETTE.iter().any(|&c| close(c, color)) {
            problems.push(format!("swarm {k}: first robot is {color:?}, not a palette colour"));
        }
        let off = robots.iter().filter(|&&p| !close(at(p), color)).count();
        if off > 0 {
            problems.push(format!("swarm {k}: {off} robots not drawn in {color:?}"));
        }
        if !close(at(*goal), color) {
            problems.push(format!("swarm {k}: goal star is {:?}, not {color:?}", at(*goal)));
        }
        seen.push(color);
    }
    if seen.len() != 2 || close(seen[0], seen[1]) {
        problems.push(format!("two swarms, two colours expected: {seen:?}"));
    }
    let background = at(Vec2::new(500.0, 690.0));
    if SwarmColor::PALETTE.iter().any(|&c| close(c, background)) {
        problems.push(format!("background {background:?} is a swarm colour"));
    }
    if problems.is_empty() {
        println!("viewer plugin screenshot: ok ({} swarms)", seen.len());
        exit.write(AppExit::Success);
    } else {
        eprintln!("viewer plugin screenshot:\n  {}", problems.join("\n  "));
        exit.write(AppExit::error());
    }
}

fn main() {
    let mut app = App::new();
    app.add_plugins(DefaultPlugins.set(WindowPlugin {
        primary_window: Some(Window {
            title: "viewer plugin test".into(),
            resolution: WindowResolution::new(1000, 700),
            ..default()
        }),
        ..default()
    }))
    .add_plugins(RapierPhysicsPlugin::<NoUserData>::pixels_per_meter(10.0).in_fixed_schedule())
    .add_plugins(FuzzySwarmPlugin::default().in_fixed_schedule())
    .add_plugins(SwarmViewerPlugin::default())
    .insert_resource(TimestepMode::Fixed { dt: 1.0 / 64.0, substeps: 1 })
    .init_resource::<Expected>()
    .add_systems(Startup, setup)
    .add_systems(Update, screenshot_after_steps);
    if app.run() != AppExit::Success {
        std::process::exit(1);
    }
}
