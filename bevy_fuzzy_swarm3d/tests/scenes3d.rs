//! 3-D scene files: the shipped ones (`bevy_fuzzy_swarm3d/scenes/`) pass as their
//! descriptions say, scenes nobody tuned for (generated here: other sizes, seeds and
//! layouts) pass too, and bad ones are refused with the file, line and field.

use bevy_fuzzy_swarm3d::plugin::Steering;
use bevy_fuzzy_swarm3d::report::{RunOptions, TRAJECTORY_HEADER, run_scene, run_scene_to};
use bevy_fuzzy_swarm3d::scene::{SceneOptions, SwarmScene};

/// Runs a scene; every swarm arrives, nothing touches, every swarm with a formation ends
/// with a shape error of at most 0.1 (`run --strict`'s verdict and the formation rule).
fn passes(scene: &SwarmScene) -> Result<(), String> {
    let run = run_scene(scene, &RunOptions::default());
    let report = &run.report;
    let mut problems = Vec::new();
    if !report.verdict.passed {
        problems.push(format!("verdict {:?}", report.verdict));
    }
    for (s, file) in report.swarms.iter().zip(&scene.swarms) {
        if s.arrived_at.is_none() {
            problems
                .push(format!("{} did not arrive ({:.0} m short)", s.name, s.final_goal_distance));
        }
        let shaped = file.formation.is_some();
        if let Some(e) = s.final_shape_error.filter(|&e| shaped && (e.is_nan() || e > 0.1)) {
            problems.push(format!("{} ends with shape error {e:.3}", s.name));
        }
    }
    match problems.is_empty() {
        true => Ok(()),
        false => Err(format!("{}: {}", scene.name, problems.join("; "))),
    }
}

fn shipped() -> Vec<std::path::PathBuf> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .expect("the shipped scenes")
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "ron"))
        .collect();
    files.sort();
    files
}

#[test]
fn every_shipped_3d_scene_passes_strict() {
    let files = shipped();
    assert!(files.len() >= 4, "{files:?}");
    let failures: Vec<String> = files
        .iter()
        .map(|path| SwarmScene::load(path).unwrap_or_else(|e| panic!("{e}")))
        .filter_map(|scene| passes(&scene).err())
        .collect();
    assert!(failures.is_empty(), "{failures:#?}");
}

#[test]
fn the_shipped_scenes_state_their_expected_verdict() {
    for path in shipped() {
        let scene = SwarmScene::load(&path).unwrap();
        assert!(scene.description.contains("Expected to pass"), "{}", path.display());
    }
}

/// `k` swarms of `n` drones on a ring of radius `ring` round the middle of a cube of side
/// `side`, each bound for the opposite side at an altitude of its own: every path crosses
/// every other over the middle. The drones start in a spawn of the `layout`'s kind.
fn crossing_text(k: usize, n: usize, side: f32, seed: u64, layout: usize) -> String {
    let c = side / 2.0;
    let ring = side / 2.0 - 150.0;
    let mut text = format!(
        "(name: \"untuned-{k}x{n}-{seed}\", world: (size: ({side}, {side}, 600.0)), \
         time: (duration: 300.0), seed: {seed}, swarms: ["
    );
    for i in 0..k {
        let a = i as f32 * std::f32::consts::TAU / k as f32 + 0.3 * seed as f32;
        let (x, y) = (c + ring * a.cos(), c + ring * a.sin());
        let z = 200.0 + 200.0 * ((i * 7 + seed as usize) % 5) as f32 / 4.0;
        let z_goal = 200.0 + 200.0 * ((i * 3 + seed as usize + 2) % 5) as f32 / 4.0;
        let spawn = match (layout + i) % 4 {
            0 => format!("Grid(center: ({x}, {y}, {z}), spacing: 40.0)"),
            1 => format!("Ball(center: ({x}, {y}, {z}), radius: 70.0)"),
            2 => format!("Random(center: ({x}, {y}, {z}), radius: 90.0)"),
            _ => format!("Plane(center: ({x}, {y}, {z}), spacing: 40.0, normal: (0.0, 0.3, 1.0))"),
        };
        let (gx, gy) = (2.0 * c - x, 2.0 * c - y);
        text += &format!(
            "(name: \"s{i}\", robots: {n}, spawn: {spawn}, goal: ({gx}, {gy}, {z_goal})),"
        );
    }
    text + "])"
}

#[test]
fn untuned_3d_crossings_pass() {
    // (swarms, drones each, cube side, seed, layout): none of these was run while the
    // defaults were chosen.
    let cases = [
        (3, 6, 1000.0, 1, 0),
        (4, 9, 1200.0, 2, 1),
        (5, 8, 1400.0, 3, 2),
        (6, 5, 1400.0, 4, 3),
        (2, 16, 1000.0, 5, 1),
        (8, 4, 1600.0, 6, 0),
    ];
    let failures: Vec<String> = cases
        .iter()
        .map(|&(k, n, side, seed, layout)| {
            let text = crossing_text(k, n, side, seed, layout);
            SwarmScene::parse(&text, "untuned.ron").unwrap_or_else(|e| panic!("{e}\n{text}"))
        })
        .filter_map(|scene| passes(&scene).err())
        .collect();
    assert!(failures.is_empty(), "{failures:#?}");
}

#[test]
fn the_untuned_crossings_collide_without_avoidance() {
    // The same scenes steered by the goal force alone: they are close calls, not empty sky.
    let cases =
        [(3, 6, 1000.0, 1, 0), (4, 9, 1200.0, 2, 1), (5, 8, 1400.0, 3, 2), (6, 5, 1400.0, 4, 3)];
    let options = RunOptions { controller: Some(Steering::GoalOnly), ..RunOptions::default() };
    let colliding = cases
        .iter()
        .filter(|&&(k, n, side, seed, layout)| {
            let scene =
                SwarmScene::parse(&crossing_text(k, n, side, seed, layout), "u.ron").unwrap();
            run_scene(&scene, &options).report.verdict.inter_swarm_contacts > 0
        })
        .count();
    assert!(colliding >= 3, "only {colliding} of {} collide", cases.len());
}

#[test]
fn trajectories_have_a_z_column_and_positions_in_space() {
    let path = shipped().into_iter().find(|p| p.ends_with("three_swarms.ron")).unwrap();
    let scene = SwarmScene::load(path).unwrap();
    let mut csv = Vec::new();
    let options = RunOptions { duration: Some(2.0), ..RunOptions::default() };
    run_scene_to(&scene, &options, &mut csv).unwrap();
    let text = String::from_utf8(csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next().unwrap(), TRAJECTORY_HEADER.join(","));
    assert_eq!(TRAJECTORY_HEADER, ["t", "swarm", "robot", "x", "y", "z", "vx", "vy", "vz"]);
    let first: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(first.len(), 9, "{first:?}");
    // Red starts as a cubic lattice round z = 250.
    let z: f32 = first[5].parse().unwrap();
    assert!((200.0..=300.0).contains(&z), "{first:?}");
}

/// The problem lines of a scene that must be refused.
fn refused(text: &str) -> String {
    let options = SceneOptions::default();
    match SwarmScene::parse_with(text, "bad3d.ron", &options) {
        Ok(_) => panic!("accepted: {text}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn bad_3d_scenes_are_refused_with_file_line_and_field() {
    let swarm =
        |spawn: &str, goal: &str| format!("(name: \"a\", robots: 4, spawn: {spawn}, goal: {goal})");
    // A planar point in a 3-D scene: the parser names its line.
    let flat = format!(
        "(name: \"flat\",\n world: (size: (1000.0, 1000.0, 500.0)),\n swarms: [\n  {}\n ])",
        swarm("Grid(center: (100.0, 100.0, 100.0), spacing: 40.0)", "(900.0, 900.0)")
    );
    let e = refused(&flat);
    assert!(e.contains("bad3d.ron") && e.contains("line 4"), "{e}");
    assert!(e.contains("tuple of size 3"), "{e}");
    // A goal above the ceiling.
    let high = format!(
        "(name: \"high\",\n world: (size: (1000.0, 1000.0, 500.0)),\n swarms: [\n  {}\n ])",
        swarm("Grid(center: (100.0, 100.0, 100.0), spacing: 40.0)", "(900.0, 900.0, 800.0)")
    );
    let e = refused(&high);
    assert!(e.contains("swarms[0].goal") && e.contains("outside the world"), "{e}");
    assert!(e.contains("(0..1000, 0..1000, 0..500)"), "{e}");
    // A layer with no normal, and a tower of no height.
    let layer = format!(
        "(name: \"layer\",\n swarms: [\n  {}\n ],\n obstacles: [Cylinder(center: (500.0, 500.0, 0.0), radius: 20.0, height: 0.0)])",
        swarm(
            "Plane(center: (100.0, 100.0, 100.0), spacing: 40.0, normal: (0.0, 0.0, 0.0))",
            "(900.0, 900.0, 100.0)"
        )
    );
    let e = refused(&layer);
    assert!(e.contains("swarms[0].spawn.normal"), "{e}");
    assert!(e.contains("obstacles[0].height"), "{e}");
    // The plane's shapes are not space's.
    let circle =
        "(name: \"c\", swarms: [], obstacles: [Circle(center: (1.0, 1.0, 1.0), radius: 5.0)])";
    let e = refused(circle);
    assert!(e.contains("Circle"), "{e}");
}

#[test]
fn a_drone_spawned_inside_a_tower_is_refused() {
    let text = "(name: \"in\", swarms: [(name: \"a\", robots: 1, spawn: Points([(500.0, 500.0, 100.0)]), goal: (900.0, 900.0, 100.0))],\n obstacles: [Cylinder(center: (500.0, 500.0, 150.0), radius: 40.0, height: 300.0)])";
    let e = refused(text);
    assert!(e.contains("overlaps an obstacle") && e.contains("(500.0, 500.0, 100.0)"), "{e}");
    // Beside it, or above its roof, it starts.
    for at in ["(560.0, 500.0, 100.0)", "(500.0, 500.0, 330.0)"] {
        let ok = text.replace("(500.0, 500.0, 100.0)", at);
        SwarmScene::parse(&ok, "ok.ron").unwrap_or_else(|e| panic!("{at}: {e}"));
    }
}
