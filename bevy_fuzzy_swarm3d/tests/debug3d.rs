//! `SwarmDebugPlugin` in space, headless: robots and the swarm's radius as spheres about
//! their centres in 3-D, the goal's star level with the goal, fixed bodies as wire frames
//! (a ball, a box turned with its body, an upright cylinder), force arrows when asked.

use std::any::TypeId;

use bevy::asset::AssetPlugin;
use bevy::gizmos::{GizmoAsset, GizmoHandles, GizmoPlugin};
use bevy::mesh::MeshPlugin;
use bevy::prelude::*;
use bevy_fuzzy_swarm3d::debug::{SwarmDebugPlugin, SwarmDebugSettings, SwarmGizmos};
use bevy_fuzzy_swarm3d::harness::{headless_app, step_app};
use bevy_fuzzy_swarm3d::prelude::*;
use bevy_rapier3d::prelude::{Collider, RigidBody};

/// Three drones at three altitudes.
const ROBOTS: [Vec3; 3] =
    [Vec3::new(100.0, 100.0, 50.0), Vec3::new(140.0, 100.0, 80.0), Vec3::new(120.0, 135.0, 65.0)];
const GOAL: Vec3 = Vec3::new(600.0, 400.0, 200.0);
const RADIUS: f32 = 7.0;
const BALL: (Vec3, f32) = (Vec3::new(400.0, 100.0, 60.0), 30.0);
const TOWER: (Vec3, f32, f32) = (Vec3::new(300.0, 300.0, 100.0), 20.0, 200.0);
const BOX: (Vec3, Vec3) = (Vec3::new(500.0, 300.0, 100.0), Vec3::new(20.0, 10.0, 5.0));

/// The box's turn: 30° about the vertical, then 20° of pitch.
fn box_turn() -> Quat {
    Quat::from_rotation_z(30f32.to_radians()) * Quat::from_rotation_y(20f32.to_radians())
}

fn app(settings: SwarmDebugSettings) -> App {
    let mut app = headless_app(0.02, 1, SwarmPlugins::default());
    app.add_plugins((AssetPlugin::default(), MeshPlugin, GizmoPlugin));
    app.add_plugins(SwarmDebugPlugin { settings });
    let world = app.world_mut();
    world.spawn_swarm(
        SwarmSpec::new("blue", GOAL)
            .with_positions(ROBOTS)
            .with_robot(Robot { radius: RADIUS, ..default() }),
    );
    world.spawn((
        Obstacle,
        RigidBody::Fixed,
        Collider::ball(BALL.1),
        Transform::from_translation(BALL.0),
    ));
    // A tower: Rapier's cylinder runs along y, stood upright along z.
    world.spawn((
        Obstacle,
        RigidBody::Fixed,
        Collider::cylinder(TOWER.2 / 2.0, TOWER.1),
        Transform::from_translation(TOWER.0)
            .with_rotation(Quat::from_rotation_x(std::f32::consts::FRAC_PI_2)),
    ));
    world.spawn((
        Obstacle,
        RigidBody::Fixed,
        Collider::cuboid(BOX.1.x, BOX.1.y, BOX.1.z),
        Transform::from_translation(BOX.0).with_rotation(box_turn()),
    ));
    app.finish();
    app.cleanup();
    app
}

/// The line points the overlay produced in the last frame.
fn drawn(app: &App) -> Vec<Vec3> {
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
        .copied()
        .filter(|p| p.is_finite())
        .collect()
}

/// Points on a sphere of `radius` about `center` (within rounding).
fn on_sphere(points: &[Vec3], center: Vec3, radius: f32) -> Vec<&Vec3> {
    points.iter().filter(|p| (p.distance(center) - radius).abs() < 1e-2).collect()
}

fn robot_positions(app: &mut App) -> Vec<Vec3> {
    let world = app.world_mut();
    let mut q = world.query_filtered::<&GlobalTransform, With<Robot>>();
    q.iter(world).map(|t| t.translation()).collect()
}

#[test]
fn draws_robots_and_the_swarm_as_spheres_and_the_goal_level() {
    let mut app = app(SwarmDebugSettings::default());
    for _ in 0..3 {
        step_app(&mut app);
    }
    let robots = robot_positions(&mut app);
    let state = *app.world_mut().query::<&SwarmState>().single(app.world()).unwrap();
    step_app(&mut app);
    let points = drawn(&app);
    for robot in robots {
        let on = on_sphere(&points, robot, RADIUS);
        assert!(on.len() >= 48, "no sphere of radius 7 about {robot}: {}", on.len());
        // A sphere, not a flat ring: points above and below the robot's centre.
        assert!(on.iter().any(|p| p.z > robot.z + 0.9 * RADIUS), "nothing above {robot}");
        assert!(on.iter().any(|p| p.z < robot.z - 0.9 * RADIUS), "nothing below {robot}");
    }
    // The swarm's radius about its centroid, in space (the drones are at three altitudes).
    assert!(state.centroid.z > 50.0 && state.radius > 10.0, "{state:?}");
    assert!(on_sphere(&points, state.centroid, state.radius).len() >= 96, "no swarm sphere");
    // The goal's star: a point of it 3 robot radii along +y, at the goal's altitude.
    let tip = GOAL + Vec3::new(0.0, 21.0, 0.0);
    assert!(points.iter().any(|p| p.distance(tip) < 1e-3), "no goal star at {tip}");
    // The ball obstacle and the upright tower as wire frames: the tower's top rim at its
    // radius about the axis, half its height above its centre.
    assert!(on_sphere(&points, BALL.0, BALL.1).len() >= 48, "no ball obstacle");
    let top = TOWER.0 + Vec3::new(0.0, 0.0, TOWER.2 / 2.0);
    let rim = points.iter().filter(|p| (p.z - top.z).abs() < 1e-2);
    let rim = rim.filter(|p| (p.truncate().distance(top.truncate()) - TOWER.1).abs() < 1e-2);
    assert!(rim.count() >= 32, "no tower rim at z = {}", top.z);
    // The turned box: its eight corners where its body's turn puts them.
    for corner in 0..8 {
        let sign = |bit: usize| if corner >> bit & 1 == 1 { 1.0 } else { -1.0 };
        let local = BOX.1 * Vec3::new(sign(0), sign(1), sign(2));
        let at = BOX.0 + box_turn() * local;
        assert!(points.iter().any(|p| p.distance(at) < 1e-3), "no box corner at {at}");
    }
    // Force arrows add lines.
    let mut with_forces = self::app(SwarmDebugSettings { forces: true, ..default() });
    for _ in 0..3 {
        step_app(&mut with_forces);
    }
    assert!(drawn(&with_forces).len() > points.len(), "force arrows add lines");
}
