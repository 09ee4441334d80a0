//! Obstacles that move (`motion: Patrol(..)` in a scene, [`Patrol`] in an app): they go round
//! their loop on the swarm clock, robots get out of their way under both controllers, and
//! what they hit is counted as an obstacle contact.

use bevy::prelude::*;
use bevy_fuzzy_swarm::harness::SwarmTestApp;
use bevy_fuzzy_swarm::plugin::{ContactKind, Obstacle, Patrol, Route, SwarmState};
use bevy_fuzzy_swarm::report::{RunOptions, run_scene};
use bevy_fuzzy_swarm::scene::{SwarmScene, spawn_scene};
use bevy_rapier2d::prelude::{Collider, RigidBody};

/// One robot waits at its goal in the lane of a disc that patrols up and down through it.
fn robot_in_a_lane(obstacle: &str) -> SwarmScene {
    robot_in_a_lane_at(obstacle, 40.0)
}

fn robot_in_a_lane_at(obstacle: &str, speed: f32) -> SwarmScene {
    let text = format!(
        "(name: \"lane\", world: (size: (600.0, 600.0)), time: (duration: 40.0),
          controllers: (obstacle: ({obstacle})),
          swarms: [(name: \"r\", robots: 1, spawn: Points([(300.0, 300.0)]), goal: (300.0, 300.0))],
          obstacles: [Circle(center: (300.0, 100.0), radius: 30.0,
                             motion: Patrol(points: [(300.0, 500.0)], speed: {speed:.1}))])"
    );
    SwarmScene::parse(&text, "lane.ron").unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn a_patrolling_obstacle_hits_a_robot_that_ignores_it_and_misses_one_that_steps_aside() {
    // No obstacle force: the disc runs into the robot (an obstacle contact, not a wall's).
    let blind = robot_in_a_lane("safe_distance: 0.0, lookahead: 0.0");
    let blind = run_scene(&blind, &RunOptions::default()).report;
    assert!(blind.verdict.obstacle_contacts > 0, "{:?}", blind.verdict);
    assert_eq!(blind.verdict.wall_contacts, 0, "{:?}", blind.verdict);
    assert!(blind.contacts.iter().all(|e| e.kind == ContactKind::Obstacle));
    // The crate's obstacle force, looking ahead at the disc: the robot gets out of its way.
    let seen = run_scene(&robot_in_a_lane("lookahead: 1.0"), &RunOptions::default()).report;
    assert_eq!(seen.verdict.obstacle_contacts + seen.verdict.wall_contacts, 0, "{:?}", seen);
}

/// A disc twice as fast as the robot: seen only where it is, it is felt too late to get out
/// of its way; seen a second ahead (the default), it is dodged.
#[test]
fn a_fast_patrol_is_dodged_only_with_the_look_ahead() {
    let late = run_scene(&robot_in_a_lane_at("lookahead: 0.0", 120.0), &RunOptions::default());
    assert!(late.report.verdict.obstacle_contacts > 0, "{:?}", late.report.verdict);
    let early = run_scene(&robot_in_a_lane_at("lookahead: 1.0", 120.0), &RunOptions::default());
    let v = &early.report.verdict;
    assert_eq!(v.obstacle_contacts + v.wall_contacts, 0, "{v:?}");
}

#[cfg(feature = "orca")]
#[test]
fn orca_gets_out_of_a_patrolling_obstacles_way() {
    let options = RunOptions {
        controller: Some(bevy_fuzzy_swarm::report::parse_controller("orca").unwrap()),
        ..RunOptions::default()
    };
    let report = run_scene(&robot_in_a_lane("lookahead: 1.0"), &options).report;
    assert_eq!(report.verdict.obstacle_contacts + report.verdict.wall_contacts, 0, "{report:?}");
}

#[test]
fn a_patrolled_body_follows_its_loop_on_the_swarm_clock() {
    let mut sim = SwarmTestApp::new(0.02);
    let scene = robot_in_a_lane("lookahead: 1.0");
    spawn_scene(sim.world_mut(), &scene);
    let (mover, patrol) = {
        let world = sim.world_mut();
        let mut q = world.query::<(Entity, &Patrol)>();
        let (e, p) = q.single(world).unwrap();
        (e, p.clone())
    };
    assert_eq!(patrol.points, vec![Vec2::new(300.0, 100.0), Vec2::new(300.0, 500.0)]);
    assert_eq!(sim.world().get::<RigidBody>(mover), Some(&RigidBody::KinematicPositionBased));
    for steps in [1usize, 99, 300, 250] {
        sim.run(steps);
        let t = f64::from(sim.clock().seconds());
        let at = sim.world().get::<Transform>(mover).unwrap().translation.truncate();
        let (want, v) = patrol.at(t);
        assert!(at.distance(want) < 1e-3, "at {t} s: {at:?} against {want:?}");
        let velocity = sim.world().get::<Patrol>(mover).unwrap().velocity();
        assert!(velocity.distance(v) < 1e-3, "at {t} s: {velocity:?} against {v:?}");
    }
}

/// Routes go round the fixed colliders as they are now: one a game adds across a swarm's way
/// is planned round, and once it is removed the swarm heads straight again.
#[test]
fn a_route_is_planned_again_when_a_game_adds_or_removes_a_wall() {
    let mut sim = SwarmTestApp::new(0.05);
    let swarm = sim.spawn_swarm(
        bevy_fuzzy_swarm::plugin::SwarmSpec::new("s", Vec2::new(900.0, 0.0)).with_positions([
            Vec2::new(0.0, 0.0),
            Vec2::new(30.0, 0.0),
            Vec2::new(15.0, 25.0),
        ]),
    );
    sim.run(5);
    assert!(sim.world().get::<Route>(swarm).unwrap().points.is_empty());
    let wall = sim
        .world_mut()
        .spawn((
            Obstacle,
            RigidBody::Fixed,
            Collider::cuboid(20.0, 300.0),
            Transform::from_xyz(450.0, 0.0, 0.0),
        ))
        .id();
    sim.run(30);
    let route = sim.world().get::<Route>(swarm).unwrap().clone();
    assert!(!route.points.is_empty(), "no route round the new wall: {route:?}");
    assert!(route.points.iter().any(|p| p.y.abs() > 300.0), "{route:?}");
    sim.world_mut().despawn(wall);
    sim.run(30);
    assert!(sim.world().get::<Route>(swarm).unwrap().points.is_empty());
    let state: SwarmState = sim.state(swarm);
    assert!(state.centroid.x > 100.0, "{state:?}");
}
