//! RVO2-3D's own example (snape/RVO2-3D, `examples/Sphere.cc`) in its units and numbers, run
//! by the ORCA baseline in space (dodgy_3d) on Rapier 3-D bodies: every agent reaches its
//! antipode and no two bodies ever touch.
//!
//! As in RVO2-3D's loop, the run stops at the first step after which every agent is within
//! its radius of its goal at once.

use bevy::prelude::*;
use bevy_fuzzy_swarm3d::harness::{headless_app, step_app};
use bevy_fuzzy_swarm3d::plugin::{
    ContactLedger, OrcaSettings, Steering, SwarmMembers, SwarmPlugins,
};
use bevy_fuzzy_swarm3d::scene::{SwarmScene, spawn_scene};

/// `Sphere.cc`: 812 agents of radius 1.5 on a sphere of radius 100 (rings 0.1 rad apart,
/// `⌈r / 2.5⌉` agents on a ring of radius `r`), each bound for the antipode; time step
/// 0.125, neighbour distance 15, 10 neighbours, time horizon 10, maximum speed 2. Moved by
/// +150.
///
/// One departure: `Sphere.cc` steps round a ring by `2π / (r / 2.5)`, so its last agent
/// stops short of the first by the fraction of `r / 2.5` — on three rings 2.7 apart, which
/// overlaps two radii of 1.5 (RVO2-3D lets agents start overlapping; the scene check
/// refuses it). Here the ring's agents are spread evenly, `2π / ⌈r / 2.5⌉` apart: the same
/// count on every ring.
fn sphere() -> SwarmScene {
    let mut agents = Vec::new();
    let mut i = 0usize;
    while (i as f32) < 5.0 * std::f32::consts::TAU {
        let (z, r) = (100.0 * (i as f32 / 10.0).cos(), 100.0 * (i as f32 / 10.0).sin());
        // `Sphere.cc`'s `j < r / 2.5`: as many agents as that loop adds.
        let n = (r / 2.5).ceil().max(0.0) as usize;
        for j in 0..n {
            let a = j as f32 * std::f32::consts::TAU / n as f32;
            agents.push(Vec3::new(r * a.cos(), r * a.sin(), z));
        }
        i += 1;
    }
    let swarms: Vec<String> = agents
        .iter()
        .enumerate()
        .map(|(k, p)| {
            let (at, goal) = (Vec3::splat(150.0) + *p, Vec3::splat(150.0) - *p);
            format!(
                "(name: \"a{k}\", robots: 1, spawn: Points([({}, {}, {})]), goal: ({}, {}, {})),",
                at.x, at.y, at.z, goal.x, goal.y, goal.z
            )
        })
        .collect();
    // The goal force is RVO2's preferred velocity: unit speed towards the goal, the distance
    // itself within one unit.
    let text = format!(
        "(name: \"rvo2-3d-sphere\", world: (size: (300.0, 300.0, 300.0), walls: false),
          time: (dt: 0.125, duration: 2000.0),
          robot: (radius: 1.5, max_speed: 2.0),
          controllers: (goal: (sets: Peaks(input: [0.0, 1.0], output: [0.0, 1.0]))),
          swarms: [{}])",
        swarms.join("\n")
    );
    SwarmScene::parse(&text, "rvo2-3d-sphere.ron").unwrap()
}

#[test]
fn rvo2_3d_sphere_has_its_812_agents() {
    assert_eq!(sphere().swarms.len(), 812);
}

#[test]
fn rvo2_3d_sphere_every_agent_arrives_without_a_contact() {
    let scene = sphere();
    let orca = OrcaSettings {
        neighbor_dist: Some(15.0),
        max_neighbors: 10,
        time_horizon: 10.0,
        time_horizon_obst: 10.0,
        ..OrcaSettings::default()
    };
    let mut app = headless_app(scene.time.dt, scene.time.substeps, SwarmPlugins::default());
    let swarms = spawn_scene(app.world_mut(), &scene);
    app.world_mut().insert_resource(Steering::Orca(orca));
    app.finish();
    app.cleanup();
    let robots: Vec<(Entity, Vec3)> = swarms
        .iter()
        .zip(&scene.swarms)
        .map(|(&e, spec)| (app.world().get::<SwarmMembers>(e).unwrap().robots()[0], spec.goal))
        .collect();
    let mut home_after = None;
    for step in 1..=4000u64 {
        step_app(&mut app);
        let world = app.world();
        let all_in = robots
            .iter()
            .all(|&(r, goal)| world.get::<Transform>(r).unwrap().translation.distance(goal) <= 1.5);
        if all_in {
            home_after = Some(step);
            break;
        }
    }
    let ledger = app.world().resource::<ContactLedger>();
    let clearance = ledger.min_clearance.map_or(f32::INFINITY, |c| c.value);
    eprintln!(
        "Sphere: all within 1.5 of their goals after step {home_after:?}, {} contacts, min clearance {clearance}",
        ledger.counts.total()
    );
    assert!(home_after.is_some(), "not every agent home in 4000 steps");
    assert_eq!(ledger.counts.total(), 0, "{:?}", ledger.counts);
    assert!(clearance > 0.0, "{clearance}");
}
