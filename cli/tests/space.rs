//! 3-D scenes through the `fuzzy-swarm` binary: `run` and `check` take them (the world's
//! size says the dimension), the other commands refuse them by name.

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
    let mut shipped: Vec<PathBuf> = std::fs::read_dir(support::repo("bevy_fuzzy_swarm3d/scenes"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    shipped.sort();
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
fn the_planar_only_commands_refuse_a_3d_scene_by_name() {
    let dir = temp("refuse");
    let scene = write(&dir, "space.ron", &crossing(40.0));
    let out = dir.join("out");
    for args in [
        vec!["compare", scene.to_str().unwrap(), "--profiles", "--out", out.to_str().unwrap()],
        vec!["controllers", scene.to_str().unwrap(), "--out", out.to_str().unwrap()],
    ] {
        let o = run(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", text(&o));
        let t = text(&o);
        assert!(
            t.contains("space.ron") && t.contains("a 3-D scene") && t.contains("take both"),
            "{t}"
        );
    }
}
