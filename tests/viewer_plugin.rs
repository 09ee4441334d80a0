//! `SwarmViewerPlugin` in a user's own app: swarms spawned by code (no scene file, no
//! colours, no field), physics in `FixedUpdate`, the plugin's own camera framing them. The
//! controls are driven as a user would (keys and mouse into Bevy's input resources) and
//! their effects checked; then a screenshot after a known number of steps shows each swarm's
//! robots in one palette colour of its own, and a star of that colour at its goal.
//!
//! winit wants the main thread, so this test has its own `main` (`harness = false`); it
//! needs an X display (`.ci/run` runs it under `xvfb-run`).

use bevy::input::mouse::{AccumulatedMouseMotion, AccumulatedMouseScroll, MouseScrollUnit};
use bevy::prelude::*;
use bevy::render::view::screenshot::{Screenshot, ScreenshotCaptured};
use bevy::window::WindowResolution;
use bevy_fuzzy_swarm::debug::SwarmDebugSettings;
use bevy_fuzzy_swarm::prelude::*;
use bevy_fuzzy_swarm::scene::RestartScene;
use bevy_fuzzy_swarm::viewer::{
    SwarmViewerPlugin, ViewerCamera, ViewerControls, ViewerSettings, ViewerSystems,
};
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

/// Where the scripted user is: frames since the script started, and what it recorded.
#[derive(Default)]
struct Script {
    frame: u32,
    step: u64,
    scale: f32,
    x: f32,
    done: bool,
}

fn press(keys: &mut ButtonInput<KeyCode>, key: KeyCode) {
    keys.release(key);
    keys.press(key);
}

/// Presses keys and moves the mouse one frame, checks the effect the next (it runs before
/// the viewer reads input).
#[allow(clippy::too_many_arguments)]
fn scripted_user(
    mut script: Local<Script>,
    clock: Res<SwarmClock>,
    mut keys: ResMut<ButtonInput<KeyCode>>,
    mut buttons: ResMut<ButtonInput<MouseButton>>,
    mut motion: ResMut<AccumulatedMouseMotion>,
    mut scroll: ResMut<AccumulatedMouseScroll>,
    time: Res<Time<Virtual>>,
    settings: Res<ViewerSettings>,
    overlay: Res<SwarmDebugSettings>,
    mut controls: ResMut<ViewerControls>,
    camera: Query<(&Transform, &Projection), With<ViewerCamera>>,
    mut restarts: MessageReader<RestartScene>,
    mut exit: MessageWriter<AppExit>,
    mut finished: ResMut<ScriptFinished>,
) {
    if script.done || clock.step < 10 {
        return;
    }
    let Ok((transform, Projection::Orthographic(ortho))) = camera.single() else { return };
    let mut problems = Vec::new();
    let mut expect = |ok: bool, what: &str| {
        if !ok {
            problems.push(what.to_string());
        }
    };
    let k = script.frame;
    script.frame += 1;
    match k {
        0 => press(&mut keys, KeyCode::Space),
        1 => {
            expect(time.is_paused(), "Space pauses");
            script.step = clock.step;
        }
        4 => {
            expect(clock.step == script.step, "no steps while paused");
            press(&mut keys, KeyCode::ArrowRight);
        }
        5 => {
            expect(clock.step == script.step + 1, "→ takes one step while paused");
            press(&mut keys, KeyCode::Equal);
        }
        6 => {
            expect(time.relative_speed() == 2.0, "+ doubles the speed");
            press(&mut keys, KeyCode::Minus);
        }
        7 => {
            expect(time.relative_speed() == 1.0, "- halves it");
            press(&mut keys, KeyCode::KeyF);
            press(&mut keys, KeyCode::KeyH);
        }
        8 => {
            expect(overlay.forces && settings.show_help, "F and H show forces and help");
            press(&mut keys, KeyCode::KeyF);
            press(&mut keys, KeyCode::KeyH);
        }
        9 => {
            expect(!overlay.forces && !settings.show_help, "F and H toggle back");
            script.scale = ortho.scale;
            *scroll = AccumulatedMouseScroll { unit: MouseScrollUnit::Line, delta: Vec2::Y };
        }
        10 => {
            expect((ortho.scale / script.scale - 0.85).abs() < 1e-4, "the wheel zooms in");
            script.x = transform.translation.x;
            buttons.press(MouseButton::Left);
            motion.delta = Vec2::new(10.0, 0.0);
        }
        11 => {
            let moved = script.x - transform.translation.x;
            expect((moved - 10.0 * ortho.scale).abs() < 1e-3, "dragging pans the camera");
            buttons.release(MouseButton::Left);
            press(&mut keys, KeyCode::KeyR);
        }
        12 => {
            expect(restarts.read().count() == 1, "R asks for a restart");
            press(&mut keys, KeyCode::Space);
        }
        13 => {
            expect(!time.is_paused(), "Space resumes");
            // Rebound: P pauses, Space no longer does.
            controls.pause = vec![KeyCode::KeyP];
            press(&mut keys, KeyCode::Space);
        }
        14 => {
            expect(!time.is_paused(), "Space unbound");
            expect(controls.help().contains(&("P".into(), "pause / resume")), "help lists P");
            press(&mut keys, KeyCode::KeyP);
        }
        15 => {
            expect(time.is_paused(), "P pauses once bound");
            *controls = ViewerControls::none();
            press(&mut keys, KeyCode::KeyP);
            script.scale = ortho.scale;
            *scroll = AccumulatedMouseScroll { unit: MouseScrollUnit::Line, delta: Vec2::Y };
        }
        16 => {
            expect(time.is_paused(), "no bindings: P does nothing");
            expect(ortho.scale == script.scale, "no bindings: the wheel does nothing");
            expect(controls.help().is_empty(), "no bindings, no help lines");
            *controls = ViewerControls::default();
            press(&mut keys, KeyCode::Space);
        }
        17 => {
            expect(!time.is_paused(), "the defaults back: Space resumes");
            script.done = true;
            finished.0 = true;
            println!("viewer plugin controls: ok");
        }
        _ => {}
    }
    if !problems.is_empty() {
        eprintln!("viewer plugin controls, frame {k}: {}", problems.join("; "));
        exit.write(AppExit::error());
    }
}

/// Set by the scripted user once every check of the controls has passed: the screenshot
/// waits for it (it pauses virtual time, which the script must control alone until then).
#[derive(Resource, Default)]
struct ScriptFinished(bool);

/// The longest the whole test may run before it fails (a software renderer takes well under
/// a minute).
const LIMIT: std::time::Duration = std::time::Duration::from_secs(300);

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
    finished: Res<ScriptFinished>,
) {
    if !finished.0 || clock.step < STEPS {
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
    finished: Res<ScriptFinished>,
    mut exit: MessageWriter<AppExit>,
) {
    assert!(finished.0, "the screenshot is taken only after the scripted user finished");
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
    // A watchdog: a window that never reaches its screenshot fails instead of hanging.
    std::thread::spawn(|| {
        std::thread::sleep(LIMIT);
        eprintln!("viewer plugin test: not done after {LIMIT:?}");
        std::process::exit(2);
    });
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
    .add_plugins(SwarmPlugins::default().in_fixed_schedule())
    .add_plugins(SwarmViewerPlugin::default())
    .insert_resource(TimestepMode::Fixed { dt: 1.0 / 64.0, substeps: 1 })
    .init_resource::<Expected>()
    .init_resource::<ScriptFinished>()
    .add_systems(Startup, setup)
    .add_systems(
        Update,
        (scripted_user.before(ViewerSystems::Input), screenshot_after_steps.after(scripted_user)),
    );
    if app.run() != AppExit::Success {
        std::process::exit(1);
    }
}
