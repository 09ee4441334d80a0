//! RVO2-3D's own example (snape/RVO2-3D, `examples/Sphere.cc`) in its units and numbers, run
//! by the ORCA baseline in space (dodgy_3d) on Rapier 3-D bodies: every agent reaches its
//! antipode and no two bodies ever touch.
//!
//! As in RVO2-3D's loop, the run stops at the first step after which every agent is within
//! its radius of its goal at once (stricter than the scene's `--strict` verdict, whose
//! arrival radius is the goal controller's).

use bevy::prelude::*;
use bevy_fuzzy_swarm3d::harness::{headless_app, step_app};
use bevy_fuzzy_swarm3d::plugin::{
    ContactLedger, OrcaSettings, Steering, SwarmMembers, SwarmPlugins,
};
use bevy_fuzzy_swarm3d::scene::{SwarmScene, spawn_scene};

/// The shipped scene `scenes/rvo2/sphere.ron`: `Sphere.cc`'s 812 agents of radius 1.5 on a
/// sphere of radius 100 (rings 0.1 rad apart, `⌈r / 2.5⌉` agents on a ring of radius `r`),
/// each bound for the antipode; time step 0.125, ORCA with neighbour distance 15, 10
/// neighbours, time horizon 10, maximum speed 2. Moved by +150.
///
/// One departure (the file says it too): `Sphere.cc` steps round a ring by `2π / (r / 2.5)`,
/// so its last agent stops short of the first by the fraction of `r / 2.5` — on three rings
/// 2.7 apart, which overlaps two radii of 1.5 (RVO2-3D lets agents start overlapping; the
/// scene check refuses it). There the ring's agents are spread evenly, `2π / ⌈r / 2.5⌉`
/// apart: the same count on every ring.
fn sphere() -> SwarmScene {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/rvo2/sphere.ron");
    SwarmScene::load(path).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn the_shipped_sphere_is_rvo2_3ds_layout() {
    let scene = sphere();
    assert_eq!(scene.swarms.len(), 812);
    let center = Vec3::splat(150.0);
    let mut starts = Vec::new();
    for swarm in &scene.swarms {
        let start = swarm.positions[0];
        // On the sphere of radius 100, bound for the antipode (the file's 3 decimals).
        assert!((start.distance(center) - 100.0).abs() < 0.01, "{}: {start}", swarm.name);
        assert!((start + swarm.goal - 2.0 * center).length() < 0.01, "{}", swarm.name);
        starts.push(start);
    }
    // Rings 0.1 rad apart from the top: `cos` of every agent's polar angle is a ring's.
    let rings: Vec<f32> = (0..32).map(|i| 100.0 * (i as f32 / 10.0).cos()).collect();
    for p in &starts {
        let z = p.z - 150.0;
        assert!(rings.iter().any(|r| (r - z).abs() < 0.01), "{p} on no ring");
    }
    assert!(matches!(scene.controller, Steering::Orca(_)), "{:?}", scene.controller);
    let robot = &scene.swarms[0].robot;
    assert_eq!((scene.time.dt, robot.radius, robot.max_speed), (0.125, 1.5, 2.0));
}

#[test]
fn rvo2_3d_sphere_every_agent_arrives_without_a_contact() {
    let scene = sphere();
    // RVO2-3D's settings, as the scene file chooses them.
    let orca = OrcaSettings {
        neighbor_dist: Some(15.0),
        max_neighbors: 10,
        time_horizon: 10.0,
        time_horizon_obst: 10.0,
        ..OrcaSettings::default()
    };
    assert_eq!(scene.controller, Steering::Orca(orca));
    let mut app = headless_app(scene.time.dt, scene.time.substeps, SwarmPlugins::default());
    let swarms = spawn_scene(app.world_mut(), &scene);
    app.world_mut().insert_resource(scene.controller);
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
