//! Robots that are not ideal. `noise: (position, velocity, actuation, start)`: off by default
//! (every result the same bits as before); on, the seed changes the run and the same seed
//! repeats it; each error alone changes it; bad values are refused at their line.
//! `sensing: (swarm_range, robot_range, obstacle_range)`: unlimited by default (the same
//! bits); each range cuts off exactly what lies beyond it.

use bevy::prelude::{Entity, Vec2};
use bevy_fuzzy_swarm::prelude::*;
use bevy_fuzzy_swarm::report::{RunOptions, run_scene};

/// `scenes/swarms_4.ron` with `extra` fields in front and `seed`.
fn swarms_4(extra: &str, seed: u64) -> SwarmScene {
    let text = std::fs::read_to_string("scenes/swarms_4.ron").unwrap();
    let text = text.replacen('(', &format!("({extra}seed: {seed}, "), 1);
    SwarmScene::parse(&text, "swarms_4.ron").unwrap_or_else(|e| panic!("{e}"))
}

/// A report as JSON, less the seed and the provenance: what the run produced.
fn bare(report: &bevy_fuzzy_swarm::report::Report) -> serde_json::Value {
    let mut value = serde_json::to_value(report).unwrap();
    value.as_object_mut().unwrap().remove("seed");
    value.as_object_mut().unwrap().remove("provenance");
    value
}

/// What 20 simulated seconds of `scene` produced.
fn outcome(scene: &SwarmScene) -> String {
    let run = run_scene(scene, &RunOptions { duration: Some(20.0), ..RunOptions::default() });
    bare(&run.report).to_string()
}

#[test]
fn without_noise_the_seed_changes_nothing_and_zero_noise_is_no_noise() {
    let plain = outcome(&swarms_4("", 1));
    assert_eq!(outcome(&swarms_4("", 2)), plain, "the robots start at fixed points");
    let zero = "noise: (position: 0.0, velocity: 0.0, actuation: 0.0, start: 0.0), ";
    assert_eq!(outcome(&swarms_4(zero, 1)), plain, "zero noise: the same bits");
}

#[test]
fn with_noise_the_seed_changes_the_run_and_the_same_seed_repeats_it() {
    let noisy = "noise: (position: 3.0, velocity: 2.0, actuation: 2.0, start: 4.0), ";
    let one = outcome(&swarms_4(noisy, 1));
    assert_eq!(outcome(&swarms_4(noisy, 1)), one, "the same seed, the same run");
    assert_ne!(outcome(&swarms_4(noisy, 2)), one, "another seed, another run");
    assert_ne!(outcome(&swarms_4("", 1)), one, "noise changes the run");
    // Each error alone changes it too.
    let plain = outcome(&swarms_4("", 1));
    for alone in [
        "noise: (position: 3.0), ",
        "noise: (velocity: 2.0), ",
        "noise: (actuation: 2.0), ",
        "noise: (start: 4.0), ",
    ] {
        assert_ne!(outcome(&swarms_4(alone, 1)), plain, "{alone}");
    }
}

#[test]
fn start_jitter_moves_each_robot_within_its_radius() {
    let plain = swarms_4("", 1);
    let jittered = swarms_4("noise: (start: 4.0), ", 1);
    let moves: Vec<f32> = (plain.swarms.iter().zip(&jittered.swarms))
        .flat_map(|(a, b)| a.positions.iter().zip(&b.positions).map(|(p, q)| p.distance(*q)))
        .collect();
    assert!(moves.iter().all(|&d| d <= 4.0 + 1e-3), "{moves:?}");
    assert!(moves.iter().all(|&d| d > 0.0), "every robot moves: {moves:?}");
    assert_eq!(jittered.noise, Noise { seed: 1, ..Noise::default() });
}

#[test]
fn bad_noise_is_refused_at_its_line() {
    let text = std::fs::read_to_string("scenes/swarms_4.ron").unwrap().replacen(
        '(',
        "(\n noise: (position: -1.0, start: 2.0),\n ",
        1,
    );
    let message = SwarmScene::parse(&text, "bad.ron").unwrap_err().to_string();
    assert!(message.contains("noise.position") && message.contains("line 2"), "{message}");
    assert!(message.contains("at least 0"), "{message}");
    let text = std::fs::read_to_string("scenes/swarms_4.ron").unwrap().replacen(
        '(',
        "(noise: (postion: 1.0), ",
        1,
    );
    let message = SwarmScene::parse(&text, "bad.ron").unwrap_err().to_string();
    assert!(message.contains("postion"), "{message}");
}

/// A crowd of 64 one-robot swarms (the near-pair index's grid, not every pair) under
/// perception noise: the same seed repeats the run, another changes it, and the robots still
/// keep clear of each other.
#[test]
fn a_noisy_crowd_repeats_with_its_seed_and_keeps_clear() {
    use bevy_fuzzy_swarm::harness::{Crowd, crowd_scene_text};
    let text = crowd_scene_text(Crowd::Circle(64));
    let crowd = |seed: u64| {
        let noisy = text.replacen(
            '(',
            &format!("(seed: {seed}, noise: (position: 2.0, velocity: 1.0), "),
            1,
        );
        SwarmScene::parse(&noisy, "crowd.ron").unwrap_or_else(|e| panic!("{e}"))
    };
    let run =
        |seed| run_scene(&crowd(seed), &RunOptions { duration: Some(15.0), ..Default::default() });
    let (one, again, other) = (run(1), run(1), run(2));
    assert_eq!(bare(&one.report), bare(&again.report));
    assert_ne!(bare(&one.report), bare(&other.report));
    assert_eq!(one.report.verdict.inter_swarm_contacts, 0, "{:?}", one.report.min_clearance);
}

/// A scene of one-robot or small swarms placed at `Points`, with `extra` fields in front.
fn placed(extra: &str, swarms: &str, obstacles: &str) -> SwarmScene {
    let text = format!(
        "({extra} name: \"placed\", world: (size: (1200.0, 1200.0)), \
         controllers: (avoidance: (safe_distance: 100.0)), swarms: [{swarms}], \
         obstacles: [{obstacles}])"
    );
    SwarmScene::parse(&text, "placed.ron").unwrap_or_else(|e| panic!("{e}"))
}

/// Every robot's forces after one step of `scene` (swarm by swarm, in robot order).
fn first_forces(scene: &SwarmScene) -> Vec<Vec<RobotForces>> {
    let mut app = bevy_fuzzy_swarm::harness::headless_app(
        scene.time.dt,
        scene.time.substeps,
        SwarmPlugins::default(),
    );
    let swarms = spawn_scene(app.world_mut(), scene);
    app.finish();
    app.cleanup();
    bevy_fuzzy_swarm::harness::step_app(&mut app);
    let world = app.world();
    let robots = |s: Entity| world.get::<SwarmMembers>(s).unwrap().robots().to_vec();
    swarms
        .iter()
        .map(|&s| robots(s).iter().map(|&r| *world.get::<RobotForces>(r).unwrap()).collect())
        .collect()
}

#[test]
fn unlimited_sensing_is_no_limit_and_far_ranges_change_nothing() {
    let plain = outcome(&swarms_4("", 1));
    let unlimited = "sensing: (swarm_range: inf, robot_range: inf, obstacle_range: inf), ";
    assert_eq!(outcome(&swarms_4(unlimited, 1)), plain, "`inf` is left out");
    // Ranges beyond every distance in the scene keep every bit too (the internal force's
    // range, given at all, sums robot by robot: the same forces, other last bits).
    let far = "sensing: (swarm_range: 100000.0, obstacle_range: 100000.0), ";
    assert_eq!(outcome(&swarms_4(far, 1)), plain);
    let scene = swarms_4("sensing: (robot_range: 100000.0), ", 1);
    let (near, all) = (first_forces(&scene), first_forces(&swarms_4("", 1)));
    for (a, b) in near.iter().flatten().zip(all.iter().flatten()) {
        assert!((a.internal - b.internal).length() <= 1e-3 * b.internal.length().max(1.0));
    }
}

/// Two one-robot swarms whose bodies are 60 apart, under a safe distance of 100: each avoids
/// the other unless its sensing range is under 60.
#[test]
fn a_swarm_avoids_only_the_swarms_within_its_range() {
    let swarms = "(name: \"a\", robots: 1, spawn: Points([(500.0, 600.0)]), goal: (1000.0, 600.0)), \
                  (name: \"b\", robots: 1, spawn: Points([(576.0, 600.0)]), goal: (100.0, 600.0))";
    let swarm_force = |extra: &str| first_forces(&placed(extra, swarms, ""))[0][0].swarm;
    let unlimited = swarm_force("");
    assert!(unlimited.length() > 1.0, "{unlimited}");
    assert_eq!(swarm_force("sensing: (swarm_range: 50.0),"), Vec2::ZERO);
    assert_eq!(swarm_force("sensing: (swarm_range: 70.0),"), unlimited);
}

/// Three robots of one swarm at 0, 40 and 140 along a line: with a range of 50 the last one
/// senses no mate (no internal force) and the first only the second, as in a swarm of two.
#[test]
fn a_robot_senses_only_the_mates_within_its_range() {
    let three = "(name: \"a\", robots: 3, spawn: Points([(500.0, 600.0), (540.0, 600.0), \
                 (640.0, 600.0)]), goal: (1000.0, 600.0))";
    let two = "(name: \"a\", robots: 2, spawn: Points([(500.0, 600.0), (540.0, 600.0)]), \
               goal: (1000.0, 600.0))";
    let internal = |extra: &str, swarm: &str| -> Vec<Vec2> {
        first_forces(&placed(extra, swarm, ""))[0].iter().map(|f| f.internal).collect()
    };
    let unlimited = internal("", three);
    assert!(unlimited[2].length() > 1.0, "the far robot is pulled in: {unlimited:?}");
    let near = internal("sensing: (robot_range: 50.0),", three);
    assert_eq!(near[2], Vec2::ZERO, "{near:?}");
    let pair = internal("", two);
    assert!((near[0] - pair[0]).length() <= 1e-3 * pair[0].length().max(1.0), "{near:?} {pair:?}");
    assert_ne!(near[0], unlimited[0]);
}

/// A robot 20 from an obstacle's surface (the obstacle force acts within 30): a range of 10
/// leaves it unfelt, one of 25 feels it as an unlimited range does.
#[test]
fn a_robot_feels_only_the_obstacles_within_its_range() {
    let robot = "(name: \"a\", robots: 1, spawn: Points([(500.0, 600.0)]), goal: (1000.0, 600.0))";
    // Radius 8: the body's edge at 508, the circle's at 528.
    let circle = "Circle(center: (578.0, 600.0), radius: 50.0)";
    let obstacle = |extra: &str| first_forces(&placed(extra, robot, circle))[0][0].obstacle;
    let unlimited = obstacle("");
    assert!(unlimited.length() > 0.1, "{unlimited}");
    assert_eq!(obstacle("sensing: (obstacle_range: 10.0),"), Vec2::ZERO);
    assert_eq!(obstacle("sensing: (obstacle_range: 25.0),"), unlimited);
}

#[test]
fn bad_sensing_is_refused_at_its_line() {
    let text = std::fs::read_to_string("scenes/swarms_4.ron").unwrap().replacen(
        '(',
        "(\n sensing: (robot_range: -5.0),\n ",
        1,
    );
    let message = SwarmScene::parse(&text, "bad.ron").unwrap_err().to_string();
    assert!(message.contains("sensing.robot_range") && message.contains("line 2"), "{message}");
    let scene = swarms_4("sensing: (swarm_range: 200.0), ", 1);
    assert_eq!(scene.sensing.swarm_range, 200.0);
    assert_eq!(scene.sensing.robot_range, f32::INFINITY);
    assert!(scene.to_ron().contains("swarm_range: 200.0"), "the resolved scene keeps it");
}
