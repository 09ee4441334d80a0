//! `SwarmDebugPlugin` in a headless game: what it draws lands in its own gizmo group (robot
//! outlines at their radius, the goal star, the swarm ring, force arrows when asked), the
//! group's switch and the settings turn parts off, and it needs no input, camera or clear
//! colour.

use std::any::TypeId;

use bevy::asset::AssetPlugin;
use bevy::gizmos::{GizmoAsset, GizmoHandles, GizmoPlugin};
use bevy::mesh::MeshPlugin;
use bevy::prelude::*;
use bevy_fuzzy_swarm::debug::{SwarmDebugPlugin, SwarmDebugSettings, SwarmGizmos};
use bevy_fuzzy_swarm::harness::{headless_app, step_app};
use bevy_fuzzy_swarm::prelude::*;

const ROBOTS: [Vec2; 3] =
    [Vec2::new(100.0, 100.0), Vec2::new(140.0, 100.0), Vec2::new(120.0, 135.0)];
const GOAL: Vec2 = Vec2::new(600.0, 400.0);
const RADIUS: f32 = 7.0;

/// A headless app (no input, no window) with the plugin and Bevy's gizmos (which want meshes:
/// their skinned-mesh bounds read them), one swarm.
fn app(settings: SwarmDebugSettings) -> App {
    let mut app = headless_app(0.02, 1, SwarmPlugins::default());
    app.add_plugins((AssetPlugin::default(), MeshPlugin, GizmoPlugin));
    app.add_plugins(SwarmDebugPlugin { settings });
    app.world_mut().spawn_swarm(
        SwarmSpec::new("blue", GOAL)
            .with_positions(ROBOTS)
            .with_robot(Robot { radius: RADIUS, ..default() }),
    );
    app.finish();
    app.cleanup();
    app
}

/// The line points the overlay produced in the last frame.
fn drawn(app: &App) -> Vec<Vec2> {
    let world = app.world();
    let handles = world.resource::<GizmoHandles>();
    let Some(Some(handle)) = handles.handles().get(&TypeId::of::<SwarmGizmos>()) else {
        return Vec::new();
    };
    let asset = world.resource::<Assets<GizmoAsset>>().get(handle).expect("the overlay's asset");
    let view = asset.buffer().buffer();
    view.list_positions
        .iter()
        .chain(view.strip_positions.iter())
        .filter(|p| p.is_finite())
        .map(|p| p.truncate())
        .collect()
}

/// Points on a circle of `radius` about `center` (within rounding), and how many.
fn on_circle(points: &[Vec2], center: Vec2, radius: f32) -> usize {
    points.iter().filter(|p| (p.distance(center) - radius).abs() < 1e-3).count()
}

/// Where the robots are now: where the next frame's `Update` (the overlay) sees them.
fn robot_positions(app: &mut App) -> Vec<Vec2> {
    let world = app.world_mut();
    let mut q = world.query_filtered::<&GlobalTransform, With<Robot>>();
    q.iter(world).map(|t| t.translation().truncate()).collect()
}

#[test]
fn draws_robots_goal_and_ring_in_its_own_group() {
    let mut app = app(SwarmDebugSettings::default());
    for _ in 0..3 {
        step_app(&mut app);
    }
    let robots = robot_positions(&mut app);
    let state = *app.world_mut().query::<&SwarmState>().single(app.world()).unwrap();
    step_app(&mut app);
    let points = drawn(&app);
    for robot in robots {
        assert!(on_circle(&points, robot, RADIUS) >= 16, "no outline of radius 7 about {robot}");
    }
    // The goal's star: a point of it straight above the goal, 3 robot radii up.
    assert!(points.iter().any(|p| p.distance(GOAL + Vec2::new(0.0, 21.0)) < 1e-3), "no goal star");
    assert!(state.radius > 10.0);
    assert!(on_circle(&points, state.centroid, state.radius) >= 32, "no swarm ring");
    // Nothing else in the group: no arrows while forces are off (the same scene with them
    // on draws more).
    let mut with_forces = self::app(SwarmDebugSettings { forces: true, ..default() });
    for _ in 0..3 {
        step_app(&mut with_forces);
    }
    assert!(drawn(&with_forces).len() > points.len(), "force arrows add lines");
    // The plugin took over nothing a game owns.
    assert!(!app.world().contains_resource::<ClearColor>());
}

#[test]
fn settings_and_the_group_switch_turn_it_off() {
    let mut app = app(SwarmDebugSettings { robots: false, ..default() });
    // The first frame's overlay sees no swarm state yet (the plugin computes it after).
    step_app(&mut app);
    let robots = robot_positions(&mut app);
    step_app(&mut app);
    let points = drawn(&app);
    assert!(!points.is_empty(), "the ring and the goal are still drawn");
    for robot in robots {
        assert_eq!(on_circle(&points, robot, RADIUS), 0, "robots off, yet an outline at {robot}");
    }
    app.world_mut().resource_mut::<GizmoConfigStore>().config_mut::<SwarmGizmos>().0.enabled =
        false;
    step_app(&mut app);
    assert!(drawn(&app).is_empty(), "the group's switch hides everything");
    // The settings are a resource a game (or an inspector) edits at run time.
    app.world_mut().resource_mut::<GizmoConfigStore>().config_mut::<SwarmGizmos>().0.enabled = true;
    app.world_mut().resource_mut::<SwarmDebugSettings>().robots = true;
    let robots = robot_positions(&mut app);
    step_app(&mut app);
    let points = drawn(&app);
    for robot in robots {
        assert!(on_circle(&points, robot, RADIUS) >= 16, "robots back on: no outline at {robot}");
    }
}

#[test]
#[should_panic(expected = "add Bevy's GizmoPlugin")]
fn without_bevys_gizmos_it_says_what_is_missing() {
    let mut app = headless_app(0.02, 1, SwarmPlugins::default());
    app.add_plugins(SwarmDebugPlugin::default());
    app.finish();
}
