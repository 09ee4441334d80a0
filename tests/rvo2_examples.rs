//! RVO2's own examples (snape/RVO2, `examples/Circle.cpp` and `examples/Blocks.cpp` with the
//! routes of `examples/Roadmap.cpp`) in RVO2's units and numbers, run by the ORCA baseline on
//! Rapier bodies: every agent reaches its goal and no two bodies ever touch.
//!
//! As in RVO2's loops, a run stops at the first step after which every agent is within the
//! example's distance of its goal at once; that step is what the README reports.

use bevy::prelude::*;
use bevy_fuzzy_swarm::harness::{headless_app, step_app};
use bevy_fuzzy_swarm::plugin::{ContactLedger, OrcaSettings, Steering, SwarmMembers, SwarmPlugins};
use bevy_fuzzy_swarm::scene::{SwarmScene, spawn_scene};

/// RVO2's `setAgentDefaults(neighborDist, maxNeighbors, timeHorizon, timeHorizonObst, ..)`
/// with the crate's default radius margin.
fn rvo2_orca(
    neighbor_dist: f32,
    max_neighbors: usize,
    horizon: f32,
    horizon_obst: f32,
) -> OrcaSettings {
    OrcaSettings {
        neighbor_dist: Some(neighbor_dist),
        time_horizon: horizon,
        time_horizon_obst: horizon_obst,
        max_neighbors,
        ..OrcaSettings::default()
    }
}

/// An agent's start and goal.
type Agent = ((f32, f32), (f32, f32));

/// One-robot swarms in RVO2's units. The goal force is RVO2's preferred velocity: unit speed
/// towards the goal, the distance itself within one unit (`Peaks` clamps beyond its last
/// point).
fn scene(name: &str, size: f32, radius: f32, agents: &[Agent], obstacles: &str) -> SwarmScene {
    let swarms: Vec<String> = agents
        .iter()
        .enumerate()
        .map(|(i, (p, g))| {
            format!(
                "(name: \"a{i}\", robots: 1, spawn: Points([({}, {})]), goal: ({}, {})),",
                p.0, p.1, g.0, g.1
            )
        })
        .collect();
    let text = format!(
        "(name: \"{name}\", world: (size: ({size}, {size}), walls: false),
          time: (dt: 0.25, duration: 2000.0),
          robot: (radius: {radius}, max_speed: 2.0),
          controllers: (goal: (sets: Peaks(input: [0.0, 1.0], output: [0.0, 1.0]))),
          swarms: [{}], obstacles: [{obstacles}])",
        swarms.join("\n")
    );
    SwarmScene::parse(&text, format!("{name}.ron")).unwrap()
}

struct Outcome {
    /// The step after which every agent was within the distance of its goal.
    last_arrival_step: Option<u64>,
    contacts: u32,
    min_clearance: f32,
}

/// Steps `scene` under `orca` until every agent is within `within` of its goal at once, as
/// RVO2's examples do, or `max_steps` pass.
fn run(scene: &SwarmScene, orca: OrcaSettings, within: f32, max_steps: u64) -> Outcome {
    let mut app = headless_app(scene.time.dt, scene.time.substeps, SwarmPlugins::default());
    let swarms = spawn_scene(app.world_mut(), scene);
    app.world_mut().insert_resource(Steering::Orca(orca));
    app.finish();
    app.cleanup();
    let robots: Vec<(Entity, Vec2)> = swarms
        .iter()
        .zip(&scene.swarms)
        .map(|(&e, spec)| {
            let robot = app.world().get::<SwarmMembers>(e).unwrap().robots()[0];
            (robot, spec.goal)
        })
        .collect();
    let mut last_arrival_step = None;
    for step in 1..=max_steps {
        step_app(&mut app);
        let world = app.world();
        let all_in = robots.iter().all(|&(r, goal)| {
            world.get::<Transform>(r).unwrap().translation.truncate().distance(goal) <= within
        });
        if all_in {
            last_arrival_step = Some(step);
            break;
        }
    }
    let ledger = app.world().resource::<ContactLedger>();
    let c = ledger.counts;
    Outcome {
        last_arrival_step,
        contacts: c.inter + c.intra + c.obstacle + c.wall,
        min_clearance: ledger.min_clearance.map_or(f32::INFINITY, |c| c.value),
    }
}

/// `Circle.cpp`: 250 agents of radius 1.5 evenly on a circle of radius 200, each bound for
/// the antipode; time step 0.25, neighbour distance 15, 10 neighbours, time horizons 10,
/// maximum speed 2; done when every agent is within its radius of its goal. Moved by +250.
fn circle() -> SwarmScene {
    let agents: Vec<_> = (0..250)
        .map(|i| {
            let a = i as f32 * 2.0 * std::f32::consts::PI / 250.0;
            let p = (200.0 * a.cos(), 200.0 * a.sin());
            ((250.0 + p.0, 250.0 + p.1), (250.0 - p.0, 250.0 - p.1))
        })
        .collect();
    scene("rvo2-circle", 500.0, 1.5, &agents, "")
}

/// Runs `scene` as [`run`] does and asserts RVO2's outcome without its overlaps: every agent
/// home within `max_steps`, no contact of any kind, a positive clearance; prints the step.
fn assert_home_without_contact(
    what: &str,
    scene: &SwarmScene,
    orca: OrcaSettings,
    within: f32,
    max_steps: u64,
) {
    let out = run(scene, orca, within, max_steps);
    eprintln!(
        "{what}: all within {within} of their goals after step {:?}, {} contacts, min clearance {}",
        out.last_arrival_step, out.contacts, out.min_clearance
    );
    assert!(out.last_arrival_step.is_some(), "{what}: not every agent home in {max_steps} steps");
    assert_eq!(out.contacts, 0, "{what}");
    assert!(out.min_clearance > 0.0, "{what}: {}", out.min_clearance);
}

#[test]
fn rvo2_circle_every_agent_arrives_without_a_contact() {
    assert_home_without_contact("Circle", &circle(), rvo2_orca(15.0, 10, 10.0, 10.0), 1.5, 4000);
}

/// `Blocks.cpp`: four groups of 25 agents of radius 2 on a 10 grid in the corners, each bound
/// for the opposite corner round four 30 × 30 blocks; time step 0.25, neighbour distance 15,
/// 10 neighbours, time horizons 5, maximum speed 2; done when every agent is within 20 of its
/// goal. The crate's router stands in for `Roadmap.cpp`'s roadmap. Moved by +100.
fn blocks() -> SwarmScene {
    let mut agents = Vec::new();
    for i in 0..5 {
        for j in 0..5 {
            let (x, y) = (55.0 + i as f32 * 10.0, 55.0 + j as f32 * 10.0);
            for (sx, sy) in [(1.0, 1.0), (-1.0, 1.0), (1.0, -1.0), (-1.0, -1.0)] {
                agents.push((
                    (100.0 + sx * x, 100.0 + sy * y),
                    (100.0 - sx * 75.0, 100.0 - sy * 75.0),
                ));
            }
        }
    }
    let obstacles = [(-25.0, 25.0), (25.0, 25.0), (25.0, -25.0), (-25.0, -25.0)]
        .map(|(x, y)| format!("Rect(center: ({}, {}), size: (30.0, 30.0)),", 100.0 + x, 100.0 + y))
        .join(" ");
    scene("rvo2-blocks", 200.0, 2.0, &agents, &obstacles)
}

#[test]
fn rvo2_blocks_every_agent_arrives_without_a_contact() {
    assert_home_without_contact("Blocks", &blocks(), rvo2_orca(15.0, 10, 5.0, 5.0), 20.0, 8000);
}
