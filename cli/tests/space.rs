//! 3-D scenes through the `fuzzy-swarm` binary: every command takes them (the world's size
//! says the dimension; the window's test is `tests/viewer.rs`).

use std::path::{Path, PathBuf};
use std::process::Output;

mod support;

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("fuzzy-swarm-space-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

/// Two drones of radius 8 crossing at right angles over (500, 500), `dz` apart in altitude.
fn crossing(dz: f32) -> String {
    format!(
        "(name: \"crossing\", world: (size: (1000.0, 1000.0, 600.0)), time: (duration: 80.0),\n \
         swarms: [\n  (name: \"east\", robots: 1, spawn: Points([(100.0, 500.0, 300.0)]), goal: (900.0, 500.0, 300.0)),\n  \
         (name: \"north\", robots: 1, spawn: Points([(500.0, 100.0, {z})]), goal: (500.0, 900.0, {z})),\n ])",
        z = 300.0 + dz
    )
}

fn write(dir: &Path, name: &str, contents: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, contents).unwrap();
    path
}

fn run(args: &[&str]) -> Output {
    support::fuzzy_swarm().args(args).output().unwrap()
}

#[test]
fn a_3d_scene_runs_into_a_report_with_z_and_is_deterministic() {
    let dir = temp("run");
    let scene = support::repo("bevy_fuzzy_swarm3d/scenes/three_swarms.ron");
    let (a, b) = (dir.join("a"), dir.join("b"));
    for out in [&a, &b] {
        let o = run(&[
            "run",
            scene.to_str().unwrap(),
            "--duration",
            "10",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", text(&o));
        assert!(text(&o).contains("three-swarms-3d: red"), "{}", text(&o));
    }
    let folder = |out: &Path| out.join("three_swarms");
    for f in [
        "report.json",
        "trajectories.csv",
        "metrics.csv",
        "scene.resolved.ron",
        "trajectories.png",
        "metrics.png",
    ] {
        assert!(folder(&a).join(f).is_file(), "missing {f}");
    }
    let csv = std::fs::read_to_string(folder(&a).join("trajectories.csv")).unwrap();
    assert!(csv.starts_with("t,swarm,robot,x,y,z,vx,vy,vz\n"), "{}", &csv[..80]);
    // The same scene and seed: the same bytes (the build's commit aside).
    for f in ["trajectories.csv", "metrics.csv", "scene.resolved.ron"] {
        let read = |out: &Path| std::fs::read(folder(out).join(f)).unwrap();
        assert_eq!(read(&a), read(&b), "{f}");
    }
    let report = |out: &Path| {
        let text = std::fs::read_to_string(folder(out).join("report.json")).unwrap();
        text.lines().filter(|l| !l.contains("git_commit")).collect::<Vec<_>>().join("\n")
    };
    assert_eq!(report(&a), report(&b));
    // The resolved scene loads as a 3-D scene again.
    let o = run(&["check", folder(&a).join("scene.resolved.ron").to_str().unwrap()]);
    assert!(
        o.status.success() && text(&o).contains("ok (3-D, 3 swarms, 33 robots)"),
        "{}",
        text(&o)
    );
}

#[test]
fn strict_passes_apart_and_fails_when_the_drones_meet_without_avoidance() {
    let dir = temp("strict");
    let apart = write(&dir, "apart.ron", &crossing(40.0));
    let level = write(&dir, "level.ron", &crossing(0.0));
    let out = dir.join("runs");
    let strict = |scene: &Path, extra: &[&str]| {
        let mut args =
            vec!["run", scene.to_str().unwrap(), "--strict", "--out", out.to_str().unwrap()];
        args.extend_from_slice(extra);
        run(&args)
    };
    // Steered by the goal force alone: 40 m of altitude keeps them apart, none does not.
    let o = strict(&apart, &["--controller", "none"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let o = strict(&level, &["--controller", "none"]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(text(&o).contains("inter 1"), "{}", text(&o));
    // With the fuzzy forces the level crossing passes.
    let o = strict(&level, &[]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
}

#[test]
fn check_validates_3d_scenes_and_names_their_problems() {
    let dir = temp("check");
    // The shipped 3-D scenes and RVO2-3D's Sphere (`scenes/rvo2/`).
    let ron_in = |dir: &str| {
        let entries = std::fs::read_dir(support::repo(dir)).unwrap().map(|e| e.unwrap().path());
        entries.filter(|p| p.extension().is_some_and(|e| e == "ron")).collect::<Vec<PathBuf>>()
    };
    let mut shipped = ron_in("bevy_fuzzy_swarm3d/scenes");
    shipped.extend(ron_in("bevy_fuzzy_swarm3d/scenes/rvo2"));
    shipped.sort();
    assert!(shipped.iter().any(|p| p.ends_with("rvo2/sphere.ron")), "{shipped:?}");
    let mut args = vec!["check".to_string()];
    args.extend(shipped.iter().map(|p| p.display().to_string()));
    let o = support::fuzzy_swarm().args(&args).output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(text(&o).matches(": ok (3-D, ").count(), shipped.len(), "{}", text(&o));
    // A goal above the ceiling, at its line and field.
    let bad = write(
        &dir,
        "high.ron",
        &crossing(0.0).replace("(900.0, 500.0, 300.0)", "(900.0, 500.0, 900.0)"),
    );
    let o = run(&["check", bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let t = text(&o);
    assert!(t.contains("high.ron") && t.contains("line 3") && t.contains("swarms[0].goal"), "{t}");
    assert!(!t.contains("panicked"), "{t}");
}

#[test]
fn compare_tabulates_3d_and_planar_scenes_together() {
    let dir = temp("compare");
    let level = write(&dir, "level.ron", &crossing(0.0));
    let planar = support::repo("scenes/three_swarms.ron");
    let out = dir.join("table");
    let o = run(&[
        "compare",
        level.to_str().unwrap(),
        planar.to_str().unwrap(),
        "--controllers",
        "fuzzy,none",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let table = std::fs::read_to_string(out.join("compare.md")).unwrap();
    let rows: Vec<serde_json::Value> =
        serde_json::from_str(&std::fs::read_to_string(out.join("compare.json")).unwrap()).unwrap();
    assert_eq!(rows.len(), 4, "{table}");
    let row = |scene: &str, controller: &str| {
        rows.iter().find(|r| r["scene"] == scene && r["controller"] == controller).unwrap().clone()
    };
    assert_eq!(row("level", "fuzzy")["passed"], true, "{table}");
    assert_eq!(row("level", "none")["inter"], 1, "{table}");
    assert_eq!(row("three_swarms", "fuzzy")["passed"], true, "{table}");
}

#[test]
fn the_ablation_runs_a_3d_scene_under_each_model() {
    let dir = temp("ablation");
    let level = write(&dir, "level.ron", &crossing(0.0));
    let out = dir.join("table");
    let o =
        run(&["compare", level.to_str().unwrap(), "--profiles", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    let rows: Vec<serde_json::Value> =
        serde_json::from_str(&std::fs::read_to_string(out.join("compare.json")).unwrap()).unwrap();
    let models: Vec<&str> = rows.iter().map(|r| r["controller"].as_str().unwrap()).collect();
    assert_eq!(models.len(), 8, "{models:?}");
    assert_eq!(&models[..2], ["paper", "crate"]);
    let crate_row = &rows[1];
    assert_eq!(crate_row["passed"], true, "{crate_row}");
    // The paper's law and the crate's are different runs of the same two drones.
    assert_ne!(rows[0]["min_clearance"], crate_row["min_clearance"], "{rows:?}");
}

#[test]
fn a_3d_scene_has_the_same_fuzzy_systems_as_the_plane_and_imports_them() {
    let dir = temp("controllers");
    let out = dir.join("out");
    let controllers = |scene: &Path, stem: &str| {
        let o = run(&[
            "controllers",
            scene.to_str().unwrap(),
            "--export",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", text(&o));
        (text(&o), std::fs::read_to_string(out.join(stem).join("controllers.csv")).unwrap())
    };
    // The crate profile's defaults, in the plane and in space: the same systems.
    let (_, plane) = controllers(&support::repo("scenes/three_swarms.ron"), "three_swarms");
    let space_scene = support::repo("bevy_fuzzy_swarm3d/scenes/three_swarms.ron");
    let (_, space) = controllers(&space_scene, "three_swarms");
    assert_eq!(plane, space);
    // A 3-D scene whose goal system is a MATLAB `.fis`: drawn from its file's sets.
    std::fs::create_dir_all(dir.join("controllers")).unwrap();
    let fis = support::repo("scenes/controllers/goal_mamdani.fis");
    std::fs::copy(&fis, dir.join("controllers/goal_mamdani.fis")).unwrap();
    let imported = write(
        &dir,
        "imported.ron",
        &crossing(0.0).replacen(
            "time: (duration: 80.0),",
            "time: (duration: 80.0), controllers: (goal: (sets: Fis(\"controllers/goal_mamdani.fis\"))),",
            1,
        ),
    );
    let (printed, _) = controllers(&imported, "imported");
    assert!(printed.contains("scene: goal from `"), "{printed}");
    assert!(printed.contains("Mamdani"), "{printed}");
    assert!(out.join("imported/controllers.png").is_file());
    assert!(out.join("imported/scene-goal.fis").is_file());
}

#[test]
fn a_sweep_runs_3d_and_planar_scenes_and_merges_their_shards() {
    let dir = temp("sweep");
    write(&dir, "level.ron", &crossing(0.0));
    // The same crossing in the plane, under the same stem in another folder: the summary
    // names the two by their paths.
    std::fs::create_dir_all(dir.join("plane")).unwrap();
    let flat = crossing(0.0)
        .replace("(1000.0, 1000.0, 600.0)", "(1000.0, 1000.0)")
        .replace(", 300.0)", ")")
        .replace(", 300)", ")");
    write(&dir, "plane/level.ron", &flat);
    // The second duration is too short to arrive: the drones' reports list them left
    // behind, at three coordinates.
    let sweep = write(
        &dir,
        "sweep.ron",
        "(name: \"drones\", scenes: [\"level.ron\", \"plane/level.ron\"], seeds: [1, 2], \
         controllers: [Fuzzy, GoalOnly], vary: { \"time.duration\": [150.0, 20.0] })",
    );
    let (whole, shards) = (dir.join("whole"), dir.join("shards"));
    let o = run(&["sweep", sweep.to_str().unwrap(), "--out", whole.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    for shard in ["0/2", "1/2"] {
        let (sweep, shards) = (sweep.to_str().unwrap(), shards.to_str().unwrap());
        let o = run(&["sweep", sweep, "--shard", shard, "--out", shards]);
        assert!(o.status.success(), "{}", text(&o));
    }
    let o = run(&["merge", shards.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    let read = |d: &Path, f: &str| std::fs::read_to_string(d.join(f)).unwrap();
    assert_eq!(read(&whole, "summary.csv"), read(&shards, "summary.csv"));
    let summary: serde_json::Value = serde_json::from_str(&read(&whole, "summary.json")).unwrap();
    assert_eq!(summary["missing"], serde_json::json!([]), "{summary}");
    assert!(summary["unreadable"].as_array().is_none_or(Vec::is_empty), "{summary}");
    let rows = summary["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 2 * 2 * 2 * 2);
    let runs = |scene: &str, controller: &str, duration: &str| {
        rows.iter()
            .filter(|r| r["scene"] == scene && r["controller"] == controller)
            .filter(|r| r["values"][0] == duration)
            .collect::<Vec<_>>()
    };
    let drones = |controller: &str, duration: &str| runs("level.ron", controller, duration);
    // In space as in the plane: the fuzzy forces keep the level crossing apart, the goal
    // force alone makes one contact, and 20 s is too short for anyone.
    assert!(drones("fuzzy", "150.0").iter().all(|r| r["passed"] == true), "{rows:?}");
    assert!(drones("none", "150.0").iter().all(|r| r["inter"] == 1), "{rows:?}");
    assert!(drones("fuzzy", "20.0").iter().all(|r| r["all_arrived"] == false), "{rows:?}");
    let short = read(&whole, "cells/0002-level-fuzzy-s1-v1.json");
    let report: serde_json::Value = serde_json::from_str(&short).unwrap();
    let position = &report["swarms"][0]["left_behind"][0]["position"];
    assert_eq!(position.as_array().map(Vec::len), Some(3), "{report}");
    assert_eq!(drones("fuzzy", "150.0").len(), 2, "{rows:?}");
    // The planar scene's cells are planar runs beside them, the same verdicts.
    let flat = |controller: &str| runs("plane/level.ron", controller, "150.0");
    assert!(flat("fuzzy").iter().all(|r| r["passed"] == true), "{rows:?}");
    assert!(flat("none").iter().all(|r| r["inter"] == 1), "{rows:?}");
    assert_eq!(flat("fuzzy").len(), 2, "{rows:?}");
}

/// Without the window (`viewer`), `view` says how to get it, for a 3-D scene as for a planar
/// one (with it, `tests/viewer.rs` opens the 3-D viewer).
#[cfg(not(feature = "viewer"))]
#[test]
fn view_without_the_window_says_how_to_build_it_for_a_3d_scene_too() {
    let dir = temp("view");
    let scene = write(&dir, "space.ron", &crossing(40.0));
    let o = run(&["view", scene.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let t = text(&o);
    assert!(t.contains("built without its window") && t.contains("viewer"), "{t}");
    // A bad 3-D scene is still refused at its line and field first.
    let bad = write(&dir, "bad.ron", &crossing(0.0).replace("robots: 1", "robots: 0"));
    let o = run(&["view", bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("bad.ron") && text(&o).contains("swarms[0].robots"), "{}", text(&o));
}
