//! A windowed game: a scene file's swarms, loaded at run time through the asset server, in
//! the game's own world and camera, drawn by the debug overlay, physics in the fixed schedule,
//! arrivals announced by an observer. Click to send the nearest swarm to the cursor (its
//! arrival re-arms); Tab shows and hides the overlay; F toggles the force arrows.
//!
//! `cargo run --release --features viewer --example game`
//!
//! With `GAME_FRAMES=N` it quits after `N` frames (CI runs it so under Xvfb).

use bevy::asset::AssetPlugin;
use bevy::camera::ScalingMode;
use bevy::prelude::*;
use bevy::window::PrimaryWindow;
use bevy_fuzzy_swarm::debug::{SwarmDebugPlugin, SwarmDebugSettings, SwarmGizmos};
use bevy_fuzzy_swarm::prelude::*;
use bevy_rapier2d::prelude::*;

fn main() {
    App::new()
        // The asset folder is the crate's `scenes/` (a game's would be `assets/`).
        .add_plugins(DefaultPlugins.set(AssetPlugin { file_path: "scenes".into(), ..default() }))
        .insert_resource(ClearColor(Color::srgb(0.06, 0.08, 0.07)))
        .add_plugins(RapierPhysicsPlugin::<NoUserData>::pixels_per_meter(10.0).in_fixed_schedule())
        .add_plugins(SwarmPlugins::default().in_fixed_schedule())
        .add_plugins((SwarmScenePlugin, SwarmDebugPlugin::default()))
        // Rapier steps what one pass of `FixedUpdate` is (its default `Variable` mode caps a
        // step at 1/60 s: physics would fall behind, and the plugin would say so).
        .insert_resource(Time::<Fixed>::from_hz(50.0))
        .insert_resource(TimestepMode::Fixed { dt: 1.0 / 50.0, substeps: 1 })
        .add_systems(Startup, setup)
        .add_systems(Update, (send_nearest_swarm, toggle_overlay, quit_after_frames))
        .add_observer(announce_arrival)
        .run();
}

fn setup(mut commands: Commands, assets: Res<AssetServer>) {
    // The game's camera, framing the scene's 1200 × 1200 field.
    commands.spawn((
        Camera2d,
        Projection::Orthographic(OrthographicProjection {
            scaling_mode: ScalingMode::AutoMin { min_width: 1250.0, min_height: 1250.0 },
            ..OrthographicProjection::default_2d()
        }),
        Transform::from_xyz(600.0, 600.0, 0.0),
    ));
    commands.spawn(SwarmSceneRoot::new(assets.load("four_way_intersection.ron")));
}

/// A left click sends the swarm whose centroid is nearest the cursor there.
fn send_nearest_swarm(
    buttons: Res<ButtonInput<MouseButton>>,
    window: Query<&Window, With<PrimaryWindow>>,
    camera: Query<(&Camera, &GlobalTransform)>,
    mut swarms: Query<(&mut Swarm, &SwarmState, &Name)>,
) {
    if !buttons.just_pressed(MouseButton::Left) {
        return;
    }
    let (Ok(window), Ok((camera, at))) = (window.single(), camera.single()) else { return };
    let Some(target) =
        window.cursor_position().and_then(|c| camera.viewport_to_world_2d(at, c).ok())
    else {
        return;
    };
    let nearest = swarms
        .iter_mut()
        .min_by(|a, b| a.1.centroid.distance(target).total_cmp(&b.1.centroid.distance(target)));
    if let Some((mut swarm, _, name)) = nearest {
        swarm.goal = target;
        info!("{name} heads for ({:.0}, {:.0})", target.x, target.y);
    }
}

fn toggle_overlay(
    keys: Res<ButtonInput<KeyCode>>,
    mut store: ResMut<GizmoConfigStore>,
    mut settings: ResMut<SwarmDebugSettings>,
) {
    if keys.just_pressed(KeyCode::Tab) {
        let (config, _) = store.config_mut::<SwarmGizmos>();
        config.enabled = !config.enabled;
    }
    if keys.just_pressed(KeyCode::KeyF) {
        settings.forces = !settings.forces;
    }
}

fn announce_arrival(arrived: On<SwarmArrived>, names: Query<&Name>) {
    let name = names.get(arrived.swarm).map_or("?", |n| n.as_str());
    info!("{name} arrived at {:.1} s", arrived.time);
}

fn quit_after_frames(
    mut frames: Local<u32>,
    clock: Res<SwarmClock>,
    robots: Query<(), With<Robot>>,
    ledger: Res<ContactLedger>,
    mut exit: MessageWriter<AppExit>,
) {
    let Some(limit) = std::env::var("GAME_FRAMES").ok().and_then(|n| n.parse::<u32>().ok()) else {
        return;
    };
    *frames += 1;
    if *frames == limit {
        let robots = robots.iter().count();
        println!(
            "{limit} frames: {robots} robots, {} physics steps, {} contacts",
            clock.step,
            ledger.counts.total()
        );
        exit.write(if robots > 0 { AppExit::Success } else { AppExit::error() });
    }
}
