//! `profile: Paper` turns the crate's departures from the paper back at once (eq. 7 summed,
//! one `d*`, eq. 14 as printed, `v = f`, every robot pulled by its own goal distance, no
//! walls, obstacle force or routing); each is also a field of its own, and a field the scene
//! sets overrides the profile. The crate profile is what every other test runs.

use bevy::prelude::*;
use bevy_fuzzy_swarm::harness::SwarmTestApp;
use bevy_fuzzy_swarm::model::SwarmGap::{CoveringDiscs, Printed};
use bevy_fuzzy_swarm::prelude::*;
use bevy_fuzzy_swarm::report::{RunOptions, run_scene};
use bevy_fuzzy_swarm::scene::Profile;

fn three_swarms(extra: &str) -> SwarmScene {
    let text = std::fs::read_to_string("scenes/three_swarms.ron").unwrap();
    // The extra fields go in front of the scene's own (RON lets any order).
    let text = text.replacen('(', &format!("({extra}"), 1);
    SwarmScene::parse(&text, "three_swarms.ron").unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn the_paper_profile_turns_every_departure_back() {
    let crate_ = three_swarms("");
    let paper = three_swarms("profile: Paper, ");
    assert_eq!((crate_.profile, paper.profile), (Profile::Crate, Profile::Paper));
    assert_eq!((crate_.world.walls, paper.world.walls), (Some(true), Some(false)));
    assert_eq!((crate_.actuation, paper.actuation), (None, Some(Actuation::Velocity)));
    assert_eq!((crate_.routing, paper.routing), (None, Some(false)));
    for (c, p) in crate_.swarms.iter().zip(&paper.swarms) {
        // Eq. 3 has no clamp: the paper's robots have no top speed.
        assert_eq!((c.robot.max_speed, p.robot.max_speed), (60.0, f32::INFINITY));
        let (c, p) = (&c.controllers, &p.controllers);
        assert_eq!((c.internal.sum, p.internal.sum), (PairSum::MeanAttraction, PairSum::Sum));
        assert!(c.avoidance.pair.is_some() && p.avoidance.pair.is_none());
        assert_eq!((c.avoidance.distance, p.avoidance.distance), (CoveringDiscs, Printed));
        assert!(c.goal.hold_at_goal && !p.goal.hold_at_goal);
        // No obstacle force: its curve is zero everywhere.
        assert!([-100.0, -10.0, -1.0, 0.0].iter().all(|&u| p.obstacle.system.eval(u) == 0.0));
        assert!(c.obstacle.system.eval(-10.0) < 0.0);
        // What the paper leaves open stays the crate's: the curves and the desired distance.
        assert_eq!(c.internal.system, p.internal.system);
        assert_eq!(c.internal.desired_distance, p.internal.desired_distance);
    }
}

#[test]
fn fields_a_scene_sets_override_its_profile() {
    let scene = three_swarms(
        "profile: Paper, world: (size: (1200.0, 1200.0), walls: true), actuation: Tracking, routing: true, \
         robot: (max_speed: 80.0), \
         controllers: (internal: (sum: MeanAttraction), goal: (hold_at_goal: true)), ",
    );
    assert!(scene.swarms.iter().all(|s| s.robot.max_speed == 80.0));
    assert!(scene.warnings().is_empty(), "{:?}", scene.warnings());
    assert_eq!(scene.world.walls, Some(true));
    assert_eq!(scene.actuation, Some(Actuation::Tracking));
    assert_eq!(scene.routing, Some(true));
    for s in &scene.swarms {
        assert_eq!(s.controllers.internal.sum, PairSum::MeanAttraction);
        assert!(s.controllers.goal.hold_at_goal && s.controllers.avoidance.pair.is_none());
    }
    // Each knob alone, under the crate profile.
    let scene = three_swarms(
        "actuation: Direct(gain: 3.0), \
         controllers: (goal: (hold_at_goal: false), avoidance: (distance: Printed)), ",
    );
    assert_eq!(scene.actuation, Some(Actuation::Direct { gain: 3.0 }));
    assert!(scene.swarms.iter().all(|s| !s.controllers.goal.hold_at_goal));
    assert!(scene.swarms.iter().all(|s| s.controllers.avoidance.distance == Printed));
    // And back to the covering discs under the paper's profile.
    let scene =
        three_swarms("profile: Paper, controllers: (avoidance: (distance: CoveringDiscs)), ");
    assert!(scene.swarms.iter().all(|s| s.controllers.avoidance.distance == CoveringDiscs));
    // A swarm distance is for swarms: refused for obstacles, at its own line.
    let bad = std::fs::read_to_string("scenes/three_swarms.ron").unwrap().replacen(
        '(',
        "(controllers: (obstacle: (safe_distance: 30.0,\n distance: Printed)), ",
        1,
    );
    let message = SwarmScene::parse(&bad, "bad.ron").unwrap_err().to_string();
    assert!(
        message.contains("controllers.obstacle.distance") && message.contains("line 2, column 2"),
        "{message}"
    );
    let bad = std::fs::read_to_string("scenes/three_swarms.ron").unwrap().replacen(
        '(',
        "(actuation: Direct(gain: 0.0), ",
        1,
    );
    let message = SwarmScene::parse(&bad, "bad.ron").unwrap_err().to_string();
    assert!(message.contains("actuation") && message.contains("greater than 0"), "{message}");
}

#[test]
fn the_paper_profile_runs_the_paper_law_and_its_report_says_so() {
    let scene = three_swarms("profile: Paper, ");
    let run = run_scene(&scene, &RunOptions { duration: Some(20.0), ..RunOptions::default() });
    assert_eq!(run.report.provenance.profile, "paper");
    // No clamp: the robots go faster than the crate's top speed of 60.
    let fastest = run.report.swarms.iter().map(|s| s.max_speed).fold(0.0, f32::max);
    assert!(fastest > 60.0, "top speed {fastest}");
    let warnings = scene.warnings();
    assert!(warnings.iter().all(|w| w.contains("no top speed")), "{warnings:?}");
    assert_eq!(warnings.len(), scene.swarms.len());
    let crate_ =
        run_scene(&three_swarms(""), &RunOptions { duration: Some(20.0), ..RunOptions::default() });
    assert_eq!(crate_.report.provenance.profile, "crate");
    assert_ne!(
        run.report.swarms[0].path_length, crate_.report.swarms[0].path_length,
        "another law ran"
    );
}

/// Without the hold at the goal every robot keeps its own goal distance after arrival; with
/// it, every robot of the swarm gets the same goal force.
#[test]
fn hold_at_goal_false_keeps_each_robot_on_its_own_goal_distance() {
    let goal_forces = |hold: bool| {
        let mut sim = SwarmTestApp::new(0.02);
        let mut controllers = SwarmControllers::default();
        controllers.goal.hold_at_goal = hold;
        let swarm = sim.spawn_swarm(
            SwarmSpec::new("a", Vec2::new(300.0, 300.0))
                .with_controllers(controllers)
                .with_positions([
                    Vec2::new(280.0, 300.0),
                    Vec2::new(320.0, 300.0),
                    Vec2::new(300.0, 335.0),
                ]),
        );
        sim.run(5);
        assert!(sim.world().get::<SwarmState>(swarm).unwrap().arrived_at.is_some());
        let robots = sim.robots(swarm);
        robots.iter().map(|&r| sim.world().get::<RobotForces>(r).unwrap().goal).collect::<Vec<_>>()
    };
    let held = goal_forces(true);
    assert!(held.windows(2).all(|w| w[0] == w[1]), "{held:?}");
    let own = goal_forces(false);
    assert!(own.windows(2).any(|w| w[0] != w[1]), "{own:?}");
}
