//! The `fuzzy-swarm` command line as a process: exit codes, outputs, bad input.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

mod support;

fn bin() -> Command {
    support::fuzzy_swarm()
}

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("fuzzy-swarm-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

/// A short two-swarm scene, passing unless `extra` breaks it.
const SMALL: &str = r#"(
    name: "small",
    time: (duration: 4.0),
    swarms: [
        (name: "a", robots: 3, spawn: Grid(center: (200.0, 200.0), spacing: 40.0), goal: (1000.0, 1000.0)),
        (name: "b", robots: 3, spawn: Grid(center: (1000.0, 1000.0), spacing: 40.0), goal: (200.0, 200.0)),
    ],
)"#;

fn write(dir: &Path, name: &str, contents: &[u8]) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, contents).unwrap();
    path
}

#[test]
fn run_writes_report_trajectories_and_plots_and_is_deterministic() {
    let dir = temp("run");
    let scene = write(&dir, "small.ron", SMALL.as_bytes());
    let mut reports = Vec::new();
    for out in ["out1", "out2"] {
        let o = bin()
            .args(["run", scene.to_str().unwrap(), "--out"])
            .arg(dir.join(out))
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(0), "{}", text(&o));
        assert!(text(&o).contains("small: a"), "{}", text(&o));
        let run = dir.join(out).join("small");
        reports.push(std::fs::read(run.join("report.json")).unwrap());
        let csv = std::fs::read_to_string(run.join("trajectories.csv")).unwrap();
        assert!(csv.starts_with("t,swarm,robot,x,y,vx,vy\n"));
        for png in ["trajectories.png", "snapshots.png", "metrics.png"] {
            let bytes = std::fs::read(run.join(png)).unwrap();
            assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{png}");
            let (w, h) = (
                u32::from_be_bytes(bytes[16..20].try_into().unwrap()),
                u32::from_be_bytes(bytes[20..24].try_into().unwrap()),
            );
            assert!(w >= 600 && h >= 300, "{png} is {w}x{h}");
        }
    }
    assert_eq!(reports[0], reports[1], "report.json differs between two runs");
    let report: serde_json::Value = serde_json::from_slice(&reports[0]).unwrap();
    for key in [
        "scene",
        "seed",
        "steps",
        "dt",
        "simulated_seconds",
        "verdict",
        "swarms",
        "min_clearance",
        "contacts",
    ] {
        assert!(report.get(key).is_some(), "report.json has no {key}");
    }
    assert_eq!(report["steps"], 200);
}

#[test]
fn strict_exits_1_when_the_verdict_fails() {
    let dir = temp("strict");
    // Four seconds is too short to arrive: the verdict fails.
    let scene = write(&dir, "small.ron", SMALL.as_bytes());
    let o = bin()
        .args(["run", "--strict", "--quiet", scene.to_str().unwrap(), "--out"])
        .arg(dir.join("o"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let o = bin()
        .args(["run", "--quiet", scene.to_str().unwrap(), "--out"])
        .arg(dir.join("o"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
}

#[test]
fn usage_errors_exit_2() {
    assert_eq!(bin().output().unwrap().status.code(), Some(2));
    assert_eq!(bin().args(["run"]).output().unwrap().status.code(), Some(2));
    assert_eq!(bin().args(["frobnicate"]).output().unwrap().status.code(), Some(2));
    let o = bin().args(["run", "scenes/three_swarms.ron", "--duration", "-3"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
}

#[test]
fn check_reports_every_shipped_scene_valid() {
    let mut files: Vec<PathBuf> = ["scenes", "scenes/rvo2"]
        .iter()
        .flat_map(|d| std::fs::read_dir(support::repo(d)).unwrap().map(|e| e.unwrap().path()))
        .filter(|p| p.extension().is_some_and(|e| e == "ron"))
        .collect();
    files.sort();
    let o = bin().arg("check").args(&files).output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert_eq!(String::from_utf8_lossy(&o.stdout).matches(": ok").count(), files.len());
}

/// Each bad file: exit 2 from `check` and from `run`, a message with the expected words, no
/// panic or backtrace, and `run` writes nothing.
#[test]
fn bad_scene_files_exit_2_with_a_clear_message() {
    let dir = temp("bad");
    let cases: Vec<(&str, Vec<u8>, &[&str])> = vec![
        ("malformed.ron", b"(name: \"x\", swarms: [\n  (name: \"a\", robots: 3,,\n])".to_vec(), &["line 2"]),
        ("unknown_field.ron", SMALL.replace("time: (duration: 4.0)", "time: (duraton: 4.0)").into_bytes(), &["line 3", "duraton"]),
        ("negative_radius.ron", SMALL.replace("name: \"small\",", "name: \"small\", robot: (radius: -2.0),").into_bytes(), &["robot.radius", "greater than 0"]),
        ("peaks_out_of_order.ron", SMALL.replace("name: \"small\",", "name: \"small\", controllers: (goal: (sets: Peaks(input: [0.0, 300.0, 200.0], output: [0.0, 1.0, 2.0]))),").into_bytes(), &["controllers.goal.sets", "strictly increasing"]),
        ("overlapping.ron", SMALL.replace("spacing: 40.0), goal: (1000.0", "spacing: 5.0), goal: (1000.0").into_bytes(), &["swarms[0].spawn", "overlaps robot"]),
        ("goal_outside.ron", SMALL.replace("goal: (1000.0, 1000.0)", "goal: (5000.0, 1000.0)").into_bytes(), &["swarms[0].goal", "outside the world"]),
        ("nan.ron", SMALL.replace("spacing: 40.0), goal: (1000.0", "spacing: NaN), goal: (1000.0").into_bytes(), &["swarms[0].spawn.spacing", "finite"]),
        ("empty.ron", Vec::new(), &["empty"]),
        ("garbage.ron", vec![0xff, 0xfe, 0x00, 0x13, 0x88, 0x01, 0xc3], &["not UTF-8"]),
    ];
    for (name, contents, expected) in cases {
        let path = write(&dir, name, &contents);
        for command in ["check", "run"] {
            let out = dir.join(format!("out-{name}"));
            let o = bin().arg(command).arg(&path).arg("--out").arg(&out).output();
            let o = if command == "check" {
                bin().arg(command).arg(&path).output().unwrap()
            } else {
                o.unwrap()
            };
            let message = text(&o);
            assert_eq!(o.status.code(), Some(2), "{command} {name}: {message}");
            assert!(
                !message.contains("panicked") && !message.contains("RUST_BACKTRACE"),
                "{name}: {message}"
            );
            assert!(
                message.contains(name),
                "{name}: the message does not name the file: {message}"
            );
            for word in expected {
                assert!(
                    message.contains(word),
                    "{command} {name}: expected {word:?} in: {message}"
                );
            }
            assert!(!out.exists(), "{name}: run wrote output for a bad scene");
        }
    }
}

#[test]
fn seed_flag_replaces_the_scene_seed_and_lays_out_random_spawns_anew() {
    let dir = temp("seed");
    let scene = SMALL.replace(
        "spawn: Grid(center: (200.0, 200.0), spacing: 40.0)",
        "spawn: Random(center: (200.0, 200.0), radius: 60.0)",
    );
    let scene = write(&dir, "small.ron", scene.as_bytes());
    let csv = |seed: &str, out: &str| {
        let o = bin()
            .args([
                "run",
                "--quiet",
                "--duration",
                "0.2",
                "--seed",
                seed,
                scene.to_str().unwrap(),
                "--out",
            ])
            .arg(dir.join(out))
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(0), "{}", text(&o));
        let report = std::fs::read_to_string(dir.join(out).join("small/report.json")).unwrap();
        assert!(report.contains(&format!("\"seed\": {seed}")), "{report}");
        std::fs::read_to_string(dir.join(out).join("small/trajectories.csv")).unwrap()
    };
    assert_eq!(csv("5", "a"), csv("5", "b"));
    assert_ne!(csv("5", "c"), csv("6", "d"));
}

#[test]
fn controllers_tabulates_and_plots_every_system_a_scene_uses() {
    let dir = temp("controllers");
    // Swarm b overrides its avoidance system; a uses the scene's.
    let scene = SMALL.replace(
        "goal: (200.0, 200.0)),",
        "goal: (200.0, 200.0), controllers: (avoidance: (sets: Peaks(input: [-80.0, -10.0, 0.0], output: [-50.0, -5.0, 0.0])))),",
    );
    let scene = write(&dir, "small.ron", scene.as_bytes());
    let o = bin()
        .args(["controllers", scene.to_str().unwrap(), "--out"])
        .arg(dir.join("out"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let csv = std::fs::read_to_string(dir.join("out/small/controllers.csv")).unwrap();
    assert!(csv.starts_with("swarm,system,u,f\n"));
    let rows: Vec<Vec<&str>> = csv.lines().skip(1).map(|l| l.split(',').collect()).collect();
    let owners: std::collections::BTreeSet<(&str, &str)> =
        rows.iter().map(|r| (r[0], r[1])).collect();
    let expected = [
        ("b", "avoidance"),
        ("scene", "avoidance"),
        ("scene", "goal"),
        ("scene", "internal"),
        ("scene", "obstacle"),
    ];
    assert_eq!(owners.into_iter().collect::<Vec<_>>(), expected);
    let b: Vec<(f32, f32)> = rows
        .iter()
        .filter(|r| r[0] == "b")
        .map(|r| (r[2].parse().unwrap(), r[3].parse().unwrap()))
        .collect();
    // A quarter of the domain [-80, 0] beyond either side, every peak, and the curve itself.
    assert_eq!(b.first().unwrap().0, -100.0);
    assert_eq!(b.last().unwrap().0, 20.0);
    for (u, f) in [(-80.0, -50.0), (-10.0, -5.0), (0.0, 0.0)] {
        assert!(b.contains(&(u, f)), "peak ({u}, {f}) missing");
    }
    assert!(b.contains(&(-100.0, -50.0)) && b.contains(&(20.0, 0.0)), "shoulders");
    let png = std::fs::read(dir.join("out/small/controllers.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
}

/// Spreading the swarms' forces over the task pool changes no bit: scenes big enough to go
/// parallel give the same report with one thread and with two. In the first, the swarms feel
/// each other, a formation's template and, from the first step, the obstacle between them (10
/// units from both big swarms' nearest robots, within the obstacle force's 30); the second,
/// 90 one-robot swarms crossing a circle, goes parallel for its 8,010 avoidance pairs alone.
#[test]
fn report_is_byte_identical_with_one_and_two_threads() {
    let dir = temp("threads");
    let big = r#"(name: "big", world: (size: (2000.0, 2000.0)), time: (duration: 1.0), robot: (radius: 5.0),
        controllers: (internal: (desired_distance: 30.0)),
        swarms: [
            (name: "a", robots: 400, spawn: Grid(center: (500.0, 1000.0), spacing: 30.0), goal: (1500.0, 1000.0)),
            (name: "b", robots: 400, spawn: Grid(center: (1500.0, 1000.0), spacing: 30.0), goal: (500.0, 1000.0)),
            (name: "c", robots: 12, spawn: Grid(center: (1000.0, 300.0), spacing: 40.0), goal: (1000.0, 1700.0), formation: Ring),
        ],
        obstacles: [ Circle(center: (1000.0, 1000.0), radius: 200.0) ])"#;
    let singles: Vec<String> = (0..90)
        .map(|k| {
            let a = k as f32 * std::f32::consts::TAU / 90.0;
            let (x, y) = (1000.0 + 600.0 * a.cos(), 1000.0 + 600.0 * a.sin());
            format!(
                "(name: \"s{k}\", robots: 1, spawn: Grid(center: ({x:.1}, {y:.1}), spacing: 20.0), goal: ({:.1}, {:.1}))",
                2000.0 - x,
                2000.0 - y
            )
        })
        .collect();
    let circle = format!(
        "(name: \"circle\", world: (size: (2000.0, 2000.0)), time: (duration: 2.0), swarms: [{}])",
        singles.join(",\n")
    );
    for (stem, text_of_scene) in [("big", big.to_string()), ("circle", circle)] {
        let scene = write(&dir, &format!("{stem}.ron"), text_of_scene.as_bytes());
        let report = |threads: &str| {
            let out = dir.join(format!("{stem}{threads}"));
            let o = bin()
                .args(["run", "--quiet", "--threads", threads, scene.to_str().unwrap(), "--out"])
                .arg(&out)
                .output()
                .unwrap();
            assert_eq!(o.status.code(), Some(0), "{stem}: {}", text(&o));
            std::fs::read(out.join(format!("{stem}/report.json"))).unwrap()
        };
        assert_eq!(report("1"), report("2"), "{stem}");
    }
}

#[test]
fn view_checks_its_input_before_opening_a_window() {
    let dir = temp("view");
    let bad = write(&dir, "bad.ron", b"(name: \"x\", swarms: [(name: \"a\", robots: 0)])");
    let o = bin().args(["view", bad.to_str().unwrap()]).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("bad.ron"), "{}", text(&o));
    assert!(!text(&o).contains("panicked"), "{}", text(&o));
    let scene = write(&dir, "small.ron", SMALL.as_bytes());
    for args in [["--speed", "0"], ["--window", "12x7"], ["--duration", "-1"]] {
        let o = bin().arg("view").arg(&scene).args(args).output().unwrap();
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", text(&o));
    }
}

/// Without the `viewer` feature `view` says how to get the window, and fails as bad usage.
#[cfg(not(feature = "viewer"))]
#[test]
fn view_without_the_feature_says_how_to_build_it() {
    let dir = temp("view-headless");
    let scene = write(&dir, "small.ron", SMALL.as_bytes());
    let o = bin().arg("view").arg(&scene).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("--features viewer"), "{}", text(&o));
}

#[test]
fn check_and_run_warn_when_robots_can_cross_each_other_between_steps() {
    let dir = temp("fast");
    // 1,200 units/s at dt 0.02 is 24 units a step, three radii of 8.
    let fast = SMALL
        .replace("time: (duration: 4.0),", "time: (duration: 0.2), robot: (max_speed: 1200.0),");
    let scene = write(&dir, "fast.ron", fast.as_bytes());
    for args in [vec!["check"], vec!["run", "--out", dir.join("o").to_str().unwrap()]] {
        let o = bin().args(&args).arg(&scene).output().unwrap();
        assert_eq!(o.status.code(), Some(0), "{}", text(&o));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.contains("swarm \"a\"") && err.contains("`time.substeps: 3`"),
            "{args:?}: {err}"
        );
    }
    // With the substeps it asks for, no warning.
    let fixed = fast.replace("time: (duration: 0.2)", "time: (duration: 0.2, substeps: 3)");
    let scene = write(&dir, "fixed.ron", fixed.as_bytes());
    let o = bin().arg("check").arg(&scene).output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert!(!String::from_utf8_lossy(&o.stderr).contains("warning"), "{}", text(&o));
    // A slow scene has none either.
    let scene = write(&dir, "small.ron", SMALL.as_bytes());
    let o = bin().arg("check").arg(&scene).output().unwrap();
    assert!(!String::from_utf8_lossy(&o.stderr).contains("warning"), "{}", text(&o));
}

#[test]
fn per_swarm_clearance_in_the_report_carries_its_exact_flag() {
    let dir = temp("exact");
    let scene = write(&dir, "small.ron", SMALL.as_bytes());
    let o =
        bin().args(["run", scene.to_str().unwrap(), "--out"]).arg(dir.join("o")).output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("o/small/report.json")).unwrap()).unwrap();
    for swarm in report["swarms"].as_array().unwrap() {
        let c = &swarm["min_clearance"];
        assert!(c["exact"].is_boolean() && c["value"].is_number() && c["time"].is_number(), "{c}");
    }
}

#[test]
fn timings_writes_timings_json_and_prints_the_shares() {
    let dir = temp("timings");
    let scene = write(&dir, "small.ron", SMALL.as_bytes());
    let o = bin()
        .args(["run", "--timings", scene.to_str().unwrap(), "--out"])
        .arg(dir.join("o"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert!(text(&o).contains("steps/s") && text(&o).contains("contacts"), "{}", text(&o));
    let t: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("o/small/timings.json")).unwrap()).unwrap();
    assert_eq!(t["steps"].as_u64(), Some(200), "4 s of 0.02 s steps");
    let wall = t["wall_seconds"].as_f64().unwrap();
    let set = |k: &str| t["sets"][k].as_f64().unwrap_or_else(|| panic!("no {k}: {t}"));
    // Each set was measured (a marker out of place leaves one at zero), and the three
    // measured sets fit inside the wall clock (a set counted twice would not).
    let measured: Vec<f64> = ["swarm_forces", "contacts", "physics"].map(set).into();
    assert!(measured.iter().all(|&x| x > 0.0), "{t}");
    assert!(measured.iter().sum::<f64>() <= wall && set("other") >= 0.0, "{t}");
    // The printed line says what timings.json holds.
    let all = text(&o);
    let printed = all.lines().find(|l| l.contains("steps/s")).unwrap_or_else(|| panic!("{all}"));
    let share = |label: &str| -> f64 {
        let at = printed.find(label).unwrap_or_else(|| panic!("no {label}: {printed}"));
        let rest = printed[at + label.len()..].trim_start();
        rest.split(' ').next().unwrap().parse().unwrap()
    };
    for (label, key) in [
        ("swarm forces", "swarm_forces"),
        ("physics", "physics"),
        ("contacts", "contacts"),
        ("other", "other"),
    ] {
        let expected = 100.0 * set(key) / wall;
        assert!((share(label) - expected).abs() <= 0.051, "{label}: {printed} against {t}");
    }
    let before = &printed[..printed.find(" steps/s").unwrap()];
    let steps_per_second: f64 = before.rsplit('(').next().unwrap().parse().unwrap();
    assert!((steps_per_second - 200.0 / wall).abs() <= 0.5, "{printed} against {t}");
    // The report has no wall-clock number in it: it is the same without --timings.
    let o =
        bin().args(["run", scene.to_str().unwrap(), "--out"]).arg(dir.join("p")).output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert_eq!(
        std::fs::read(dir.join("o/small/report.json")).unwrap(),
        std::fs::read(dir.join("p/small/report.json")).unwrap()
    );
    assert!(!dir.join("p/small/timings.json").exists());
}

#[test]
fn help_lists_exit_codes_and_an_example_for_every_command() {
    for args in [
        vec!["--help"],
        vec!["run", "--help"],
        vec!["check", "--help"],
        vec!["controllers", "--help"],
        vec!["compare", "--help"],
        vec!["view", "--help"],
    ] {
        let o = bin().args(&args).output().unwrap();
        assert_eq!(o.status.code(), Some(0), "{args:?}: {}", text(&o));
        let out = text(&o);
        assert!(out.contains("Exit codes: 0"), "{args:?}: {out}");
        assert!(out.contains("Example: fuzzy-swarm "), "{args:?}: {out}");
    }
}

/// `controllers --export` writes every system of a scene as `.fis` and `.fll`, and they read
/// back as the curves the scene runs with: the built-in ones and one imported from a file.
#[test]
fn controllers_export_every_system_and_they_read_back() {
    use bevy_fuzzy_swarm::fuzzy::ImportedSystem;
    let dir = temp("export");
    let fixture = support::repo("tests/fixtures/fuzzy/sugeno_wtaver.fll");
    std::fs::copy(&fixture, dir.join("avoid.fll")).unwrap();
    let scene = SMALL.replace(
        "time: (duration: 4.0),",
        "time: (duration: 4.0),\n    controllers: (avoidance: (sets: Fll(\"avoid.fll\"))),",
    );
    let path = write(&dir, "small.ron", scene.as_bytes());
    let o = bin()
        .args(["controllers", path.to_str().unwrap(), "--export", "--out"])
        .arg(dir.join("out"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert!(
        text(&o).contains(
            "scene: avoidance from `sugeno_wtaver` (Sugeno, 3 sets over [-1, 1], WeightedAverage)"
        ),
        "{}",
        text(&o)
    );
    let loaded = bevy_fuzzy_swarm::scene::SwarmScene::load(&path).unwrap();
    let out = dir.join("out/small");
    for (system, peaks) in [
        ("internal", &loaded.controllers.internal.system),
        ("goal", &loaded.controllers.goal.system),
        ("avoidance", &loaded.controllers.avoidance.system),
        ("obstacle", &loaded.controllers.obstacle.system),
    ] {
        for ext in ["fis", "fll"] {
            let file = out.join(format!("scene-{system}.{ext}"));
            let back = ImportedSystem::load(&file).unwrap_or_else(|e| panic!("{e}"));
            let table = back.compile().unwrap().peaks;
            let (lo, hi) = match peaks.source() {
                Some(s) => (s.input.range.0 as f32, s.input.range.1 as f32),
                None => peaks.domain(),
            };
            for k in 0..=100 {
                let u = lo + (hi - lo) * k as f32 / 100.0;
                let scale = peaks.range().1.abs().max(peaks.range().0.abs()).max(1.0);
                assert!(
                    (table.eval(u) - peaks.eval(u)).abs() <= 2e-3 * scale,
                    "{system}.{ext} at {u}: {} vs {}",
                    table.eval(u),
                    peaks.eval(u)
                );
            }
        }
    }
}

/// A goal or waypoint a robot cannot rest on (the obstacle force holds it off a wall or an
/// obstacle) is a warning from `check` and `run`, naming the swarm, the field and what is near.
#[test]
fn check_warns_about_a_goal_or_waypoint_held_off_by_a_wall_or_an_obstacle() {
    let dir = temp("held-off");
    let near = SMALL
        .replace("goal: (1000.0, 1000.0)),", "goal: (1000.0, 1190.0)),")
        .replace("goal: (200.0, 200.0)),", "goal: (200.0, 200.0), waypoints: [(600.0, 650.0)]),")
        .replace(
            "    ],\n)",
            "    ],\n    obstacles: [Circle(center: (600.0, 600.0), radius: 40.0)],\n)",
        );
    let scene = write(&dir, "near.ron", near.as_bytes());
    for args in [vec!["check"], vec!["run", "--out", dir.join("o").to_str().unwrap()]] {
        let o = bin().args(&args).arg(&scene).output().unwrap();
        assert_eq!(o.status.code(), Some(0), "{}", text(&o));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.contains("swarm \"a\": its goal (1000, 1190) is 10.0 from the wall"),
            "{args:?}: {err}"
        );
        assert!(
            err.contains("swarm \"b\": its waypoints[0] (600, 650) is 10.0 from obstacles[0]"),
            "{args:?}: {err}"
        );
        assert_eq!(err.matches("cannot rest there").count(), 2, "{err}");
    }
}

/// A robot that never gets home is named, with where it ended, in `run`'s output and in the
/// report.
#[test]
fn run_names_the_robots_left_behind() {
    let dir = temp("left-behind");
    // The goal is inside a pen of four walls: no way in.
    let pen = r#"(
    name: "pen",
    time: (duration: 6.0),
    swarms: [
        (name: "a", robots: 1, spawn: Points([(200.0, 200.0)]), goal: (800.0, 800.0)),
    ],
    obstacles: [
        Rect(center: (800.0, 700.0), size: (240.0, 20.0)),
        Rect(center: (800.0, 900.0), size: (240.0, 20.0)),
        Rect(center: (700.0, 800.0), size: (20.0, 240.0)),
        Rect(center: (900.0, 800.0), size: (20.0, 240.0)),
    ],
)"#;
    let scene = write(&dir, "pen.ron", pen.as_bytes());
    let o =
        bin().args(["run", scene.to_str().unwrap(), "--out"]).arg(dir.join("o")).output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert!(text(&o).contains("pen:   left behind: a/0 at ("), "{}", text(&o));
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("o/pen/report.json")).unwrap()).unwrap();
    let left = &report["swarms"][0]["left_behind"][0];
    assert_eq!(left["robot"], "a/0", "{report}");
    assert!(left["goal_distance"].as_f64().unwrap() > 50.0, "{left}");
    assert!(report["swarms"][0]["max_stall"].is_number(), "{report}");
}

/// `--controller` writes beside the scene's own results, and each report says what
/// produced it: the crate's version, the controller and the resolved scene's digest.
#[test]
fn an_overridden_controller_writes_to_its_own_folder_and_says_so() {
    let dir = temp("provenance");
    let scene = write(&dir, "small.ron", SMALL.as_bytes());
    let out = dir.join("o");
    for extra in [&[][..], &["--controller", "orca"][..], &["--controller", "none"][..]] {
        let o = bin()
            .args(["run", scene.to_str().unwrap()])
            .args(extra)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    }
    let read = |stem: &str| -> serde_json::Value {
        serde_json::from_slice(&std::fs::read(out.join(stem).join("report.json")).unwrap()).unwrap()
    };
    let (own, orca, none) = (read("small"), read("small-orca"), read("small-none"));
    assert_eq!(own["provenance"]["controller"], "fuzzy");
    assert_eq!(orca["provenance"]["controller"], "orca");
    assert_eq!(none["provenance"]["controller"], "none");
    assert_eq!(own["provenance"]["crate_version"], env!("CARGO_PKG_VERSION"));
    let hash = |r: &serde_json::Value| r["provenance"]["scene_hash"].as_str().unwrap().to_string();
    assert_eq!(hash(&own).len(), 16);
    assert_ne!(hash(&own), hash(&orca), "the controller is part of what ran");
    // The same scene hashes the same; an edited one does not.
    let again = write(&dir, "again.ron", SMALL.as_bytes());
    let edited =
        write(&dir, "edited.ron", SMALL.replace("duration: 4.0", "duration: 4.5").as_bytes());
    for s in [&again, &edited] {
        let o = bin().args(["run", s.to_str().unwrap(), "--out"]).arg(&out).output().unwrap();
        assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    }
    assert_eq!(hash(&read("again")), hash(&own));
    assert_ne!(hash(&read("edited")), hash(&own));
    // The override's resolved scene is the scene it played: it runs to the same report.
    let resolved = out.join("small-orca/scene.resolved.ron");
    let o = bin().args(["run", resolved.to_str().unwrap(), "--out"]).arg(dir.join("r")).output();
    assert_eq!(o.as_ref().unwrap().status.code(), Some(0), "{}", text(&o.unwrap()));
    let replayed = std::fs::read(dir.join("r/scene.resolved/report.json")).unwrap();
    assert_eq!(replayed, std::fs::read(out.join("small-orca/report.json")).unwrap());
}

/// The plugin's warnings reach the runner's stderr (a log subscriber is installed; `-q`, `-v`
/// and RUST_LOG choose the level): robots of radius 300 have a contact tolerance (0.3) beyond Rapier's
/// prediction distance (0.2), which the plugin raises with a warning.
#[test]
fn the_plugins_warnings_reach_the_runners_stderr() {
    let dir = temp("log");
    let big = r#"(
    name: "big",
    world: (size: (4000.0, 2000.0)),
    time: (duration: 0.2),
    swarms: [(name: "a", robots: 1, spawn: Points([(1000.0, 1000.0)]), goal: (3000.0, 1000.0), robot: (radius: 300.0))],
)"#;
    let scene = write(&dir, "big.ron", big.as_bytes());
    let run_with = |flags: &[&str], env: Option<&str>| {
        let mut c = bin();
        c.args(["run", scene.to_str().unwrap(), "--force", "--out"]).arg(dir.join("o"));
        c.args(flags);
        match env {
            Some(level) => c.env("RUST_LOG", level),
            None => c.env_remove("RUST_LOG"),
        };
        c.output().unwrap()
    };
    let run = |env| run_with(&[], env);
    let o = run(None);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("WARN") && err.contains("raising the prediction distance"), "{err}");
    let o = run(Some("error"));
    assert!(!String::from_utf8_lossy(&o.stderr).contains("prediction distance"), "{}", text(&o));
    // `-q` shows errors only; `-v` shows the plugin's info too.
    let o = run_with(&["-q"], None);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert!(!String::from_utf8_lossy(&o.stderr).contains("prediction distance"), "{}", text(&o));
    let o = run_with(&["-v"], None);
    assert!(String::from_utf8_lossy(&o.stderr).contains("prediction distance"), "{}", text(&o));
    let o = run_with(&["-q", "-v"], None);
    assert_eq!(o.status.code(), Some(2), "-q and -v together are refused: {}", text(&o));
}

/// `--set PATH=VALUE` changes a scene field for one run or check (the sweep's field paths,
/// RON values); a path that names no field is refused naming it, and nothing is written.
#[test]
fn set_overrides_a_field_for_one_run_and_refuses_a_wrong_path() {
    let dir = temp("set");
    let scene = write(&dir, "small.ron", SMALL.as_bytes());
    let out = dir.join("o");
    let o = bin()
        .args(["run", scene.to_str().unwrap(), "--set", "time.duration=1.0"])
        .args(["--set", "swarms.*.robots=2", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("small/report.json")).unwrap()).unwrap();
    assert_eq!(report["steps"], 50, "1 s of 0.02 s steps");
    assert!(report["swarms"].as_array().unwrap().iter().all(|s| s["robots"] == 2), "{report}");
    let o = bin()
        .args(["check", scene.to_str().unwrap(), "--set", "time.duraton=1.0"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("duraton") && text(&o).contains("small.ron"), "{}", text(&o));
    let o =
        bin().args(["check", scene.to_str().unwrap(), "--set", "time.duration"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("expected PATH=VALUE"), "{}", text(&o));
    let o = bin()
        .args(["check", scene.to_str().unwrap(), "--set", "time.duration=-1.0"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains("time.duration") && text(&o).contains("greater than 0"),
        "{}",
        text(&o)
    );
}

/// The pictures the docs show are what `run` draws now (the README's three swarms,
/// plugin.md's blocks), so a change of model or plot cannot leave them stale.
/// `DOCS_FIGURES_UPDATE=1 cargo test -p fuzzy-swarm-cli --test cli docs_figures` redraws them.
#[test]
fn the_docs_figures_are_what_run_draws_now() {
    let out = temp("figures");
    let figures = [
        ("three_swarms", "docs/three_swarms_trajectories.png"),
        ("blocks", "docs/blocks_trajectories.png"),
    ];
    for (scene, figure) in figures {
        let o = bin()
            .args(["run", "--quiet", "--out"])
            .arg(&out)
            .arg(support::repo(format!("scenes/{scene}.ron")))
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", text(&o));
        let drawn = std::fs::read(out.join(scene).join("trajectories.png")).unwrap();
        let path = support::repo(figure);
        if std::env::var_os("DOCS_FIGURES_UPDATE").is_some() {
            std::fs::write(&path, &drawn).unwrap();
        }
        assert!(
            std::fs::read(&path).unwrap() == drawn,
            "{figure} is stale: redraw it with \
             DOCS_FIGURES_UPDATE=1 cargo test -p fuzzy-swarm-cli --test cli docs_figures"
        );
    }
}

/// A run's folder holds `scene.resolved.ron` (which runs as it is, to the same report, byte
/// for byte) and `metrics.csv` (a row per recorded step and swarm), and its report names the
/// commit the binary was built from.
#[test]
fn a_run_writes_its_resolved_scene_and_metrics_and_names_its_commit() {
    let dir = temp("resolved");
    let scene = write(&dir, "small.ron", SMALL.as_bytes());
    let out = dir.join("o");
    let o = bin().args(["run", scene.to_str().unwrap(), "--out"]).arg(&out).output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let first = out.join("small");
    let resolved = std::fs::read_to_string(first.join("scene.resolved.ron")).unwrap();
    assert!(resolved.contains("max_force:") && resolved.contains("Peaks("), "{resolved}");
    let o = bin()
        .args(["run", first.join("scene.resolved.ron").to_str().unwrap(), "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let report = std::fs::read(first.join("report.json")).unwrap();
    assert_eq!(std::fs::read(out.join("scene.resolved/report.json")).unwrap(), report);

    let parsed: serde_json::Value = serde_json::from_slice(&report).unwrap();
    let head = std::process::Command::new("git")
        .args(["rev-parse", "HEAD"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .ok()
        .filter(|o| o.status.success());
    let commit = parsed["provenance"]["git_commit"].as_str();
    if let Some(head) = head {
        let head = String::from_utf8_lossy(&head.stdout).trim().to_string();
        assert!(commit.is_some_and(|c| c.starts_with(&head)), "{commit:?} is not {head}");
    }

    let metrics = std::fs::read_to_string(first.join("metrics.csv")).unwrap();
    let mut lines = metrics.lines();
    assert_eq!(
        lines.next(),
        Some("t,swarm,clearance,clearance_measured,distortion,speed,goal_distance")
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    // Every 10th step of 200, and the last, for each of the two swarms.
    assert_eq!(rows.len(), 2 * 21);
    let min = parsed["min_clearance"]["value"].as_f64().unwrap();
    // Before the first step nothing was measured yet: the clearance is empty there only.
    assert!(rows[..2].iter().all(|r| r[0] == "0" && r[2].is_empty()), "{:?}", &rows[..2]);
    let gaps: Vec<f64> = rows[2..].iter().map(|r| r[2].parse().unwrap()).collect();
    assert!(gaps.iter().all(|&g| g >= min - 1e-3), "{gaps:?} below {min}");
    assert!(rows[2..].iter().all(|r| r[3] == "true" || r[3] == "false"));
    let last_a = rows.iter().rev().find(|r| r[1] == "a").unwrap();
    let final_a = parsed["swarms"][0]["final_goal_distance"].as_f64().unwrap();
    assert!((last_a[6].parse::<f64>().unwrap() - final_a).abs() < 1e-2, "{last_a:?} {final_a}");
    let start_a = rows.iter().find(|r| r[1] == "a").unwrap();
    assert!(start_a[5].parse::<f64>().unwrap() < 1.0, "at rest at the start: {start_a:?}");
    assert!(rows.iter().any(|r| r[5].parse::<f64>().unwrap() > 10.0), "they move");
}

/// `--plot-format svg` draws the plots as SVG (and `controllers` its picture).
#[test]
fn plots_can_be_svg() {
    let dir = temp("svg");
    let scene = write(&dir, "small.ron", SMALL.as_bytes());
    let o = bin()
        .args(["run", scene.to_str().unwrap(), "--plot-format", "svg", "--out"])
        .arg(dir.join("o"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    for (name, caption) in [
        ("trajectories.svg", "small: trajectories"),
        ("snapshots.svg", "t = 0.0 s"),
        ("metrics.svg", "formation distortion"),
    ] {
        let svg = std::fs::read_to_string(dir.join("o/small").join(name)).unwrap();
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"), "{name}");
        assert!(svg.contains(caption), "{name} has its captions as text");
        assert!(!dir.join("o/small").join(name.replace("svg", "png")).exists());
    }
    let o = bin()
        .args(["controllers", scene.to_str().unwrap(), "--plot-format", "svg", "--out"])
        .arg(dir.join("c"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let svg = std::fs::read_to_string(dir.join("c/small/controllers.svg")).unwrap();
    assert!(svg.starts_with("<svg"), "{svg}");
    let o = bin().args(["run", scene.to_str().unwrap(), "--plot-format", "jpg"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
}
