//! `noise: (position, velocity, actuation, start)`: robots that are not ideal. Off by default
//! (every result the same bits as before); on, the seed changes the run and the same seed
//! repeats it; each error alone changes it; bad values are refused at their line.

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
