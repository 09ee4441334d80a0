//! Hostile input: bad scene files, fuzzed bytes, hostile numbers, interrupts, limits.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

use bevy::math::Vec2;
use bevy_fuzzy_swarm::report::{RunOptions, run_scene_to};
use bevy_fuzzy_swarm::scene::SwarmScene;
use proptest::prelude::*;

mod support;
use support::Killed;

fn bin() -> Command {
    support::fuzzy_swarm()
}

fn temp(name: &str) -> PathBuf {
    let dir =
        std::env::temp_dir().join(format!("fuzzy-swarm-robust-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

fn assert_clean_failure(o: &Output, file: &str, words: &[&str], context: &str) {
    let message = text(o);
    assert_eq!(o.status.code(), Some(2), "{context}: {message}");
    assert!(
        !message.contains("panicked") && !message.contains("backtrace"),
        "{context}: {message}"
    );
    assert!(message.contains(file), "{context}: the message does not name {file}: {message}");
    // The words must be in what the message says, not in the file's name.
    let said = message.replace(file, "");
    for word in words {
        assert!(said.contains(word), "{context}: expected {word:?} in: {message}");
    }
}

/// Every file of `tests/bad_scenes/` gets exit 2 from `check` and from `run`, a message with
/// the words `expected.txt` lists for it, and `run` writes nothing.
#[test]
fn bad_scene_corpus_is_rejected_with_clear_messages() {
    let dir = support::repo("tests/bad_scenes");
    let expected = std::fs::read_to_string(dir.join("expected.txt")).unwrap();
    let cases: Vec<(&str, Vec<&str>)> = expected
        .lines()
        .filter(|l| !l.starts_with('#') && !l.is_empty())
        .map(|l| {
            let (file, words) = l.split_once('\t').unwrap();
            (file, words.split(" | ").collect())
        })
        .collect();
    let on_disk = std::fs::read_dir(&dir)
        .unwrap()
        .filter(|e| e.as_ref().unwrap().path().extension().is_some_and(|x| x == "ron"))
        .count();
    assert_eq!(cases.len(), on_disk, "expected.txt must list every .ron file");
    assert!(cases.len() >= 30);
    let out = temp("corpus");
    for (file, words) in &cases {
        // As a user types it at the repository's root.
        let path = Path::new("tests/bad_scenes").join(file);
        let o = bin().arg("check").arg(&path).output().unwrap();
        assert_clean_failure(&o, file, words, &format!("check {file}"));
        let o = bin().arg("run").arg(&path).arg("--out").arg(&out).output().unwrap();
        assert_clean_failure(&o, file, words, &format!("run {file}"));
    }
    assert_eq!(
        std::fs::read_dir(&out).map(|d| d.count()).unwrap_or(0),
        0,
        "run wrote output for a bad scene"
    );
}

#[test]
fn huge_file_is_refused_without_being_read() {
    let dir = temp("huge");
    let path = dir.join("huge.ron");
    let f = std::fs::File::create(&path).unwrap();
    f.set_len(17 * 1024 * 1024).unwrap();
    let o = bin().arg("check").arg(&path).output().unwrap();
    assert_clean_failure(&o, "huge.ron", &["16 MiB"], "huge");
}

#[test]
fn limits_on_robots_and_steps_give_clear_errors() {
    let o =
        bin().args(["check", "--max-robots", "10", "scenes/three_swarms.ron"]).output().unwrap();
    assert_clean_failure(
        &o,
        "three_swarms.ron",
        &["33 robots in all, more than the limit of 10"],
        "robots",
    );
    let o = bin().args(["run", "--max-steps", "100", "scenes/three_swarms.ron"]).output().unwrap();
    assert_clean_failure(&o, "three_swarms.ron", &["6000 physics steps", "--max-steps"], "steps");
}

const SMALL: &str = r#"(
    name: "small",
    time: (duration: 2.0),
    swarms: [
        (name: "a", robots: 3, spawn: Grid(center: (200.0, 200.0), spacing: 40.0), goal: (1000.0, 1000.0)),
    ],
)"#;

#[test]
fn a_run_never_overwrites_files_it_did_not_create_unless_forced() {
    let dir = temp("force");
    let scene = dir.join("small.ron");
    std::fs::write(&scene, SMALL).unwrap();
    let target = dir.join("out/small");
    std::fs::create_dir_all(&target).unwrap();
    std::fs::write(target.join("report.json"), "my notes").unwrap();
    let run = |force: bool| {
        let mut c = bin();
        c.args(["run", "--quiet", scene.to_str().unwrap(), "--out"]).arg(dir.join("out"));
        if force {
            c.arg("--force");
        }
        c.output().unwrap()
    };
    let o = run(false);
    assert_clean_failure(
        &o,
        "report.json",
        &["was not written by fuzzy-swarm", "--force"],
        "no force",
    );
    assert_eq!(std::fs::read_to_string(target.join("report.json")).unwrap(), "my notes");
    assert!(
        !target.join("trajectories.csv").exists(),
        "nothing is moved when one file is in the way"
    );
    let o = run(true);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert!(std::fs::read_to_string(target.join("report.json")).unwrap().contains("\"scene\""));
    // Now the files are ours: a second run replaces them without --force.
    assert_eq!(run(false).status.code(), Some(0));
}

#[test]
fn ctrl_c_leaves_no_output_folder() {
    let dir = temp("interrupt");
    let scene = dir.join("long.ron");
    std::fs::write(&scene, SMALL.replace("duration: 2.0", "duration: 100000.0")).unwrap();
    let child = Killed::new(
        bin()
            .args(["run", "--quiet", "--max-steps", "100000000", scene.to_str().unwrap(), "--out"])
            .arg(dir.join("out"))
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap(),
    );
    // Ready when the run is under way: its half-written output (the streamed
    // trajectories.csv in the temporary folder) has rows in it. The Ctrl-C handler is
    // installed before any run starts.
    let out = dir.join("out");
    let partial = || -> Option<PathBuf> {
        let entry = std::fs::read_dir(&out)
            .ok()?
            .flatten()
            .find(|e| e.file_name().to_string_lossy().starts_with(".long.partial-"))?;
        let csv = entry.path().join("trajectories.csv");
        (std::fs::metadata(&csv).ok()?.len() > 100).then_some(entry.path())
    };
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(120);
    let mut child = child;
    let half_written = loop {
        if let Some(p) = partial() {
            break p;
        }
        assert!(child.ended().is_none(), "the run ended before it was interrupted");
        assert!(std::time::Instant::now() < deadline, "the run never started writing");
        std::thread::sleep(std::time::Duration::from_millis(20));
    };
    child.interrupt();
    let o = child.output_within(std::time::Duration::from_secs(60));
    assert_eq!(o.status.code(), Some(130), "{}", text(&o));
    assert!(text(&o).contains("interrupted"), "{}", text(&o));
    assert!(!half_written.exists(), "the half-written {} is still there", half_written.display());
    let left: Vec<_> = std::fs::read_dir(&out)
        .map(|d| d.map(|e| e.unwrap().file_name()).collect())
        .unwrap_or_default();
    assert!(left.is_empty(), "left behind: {left:?}");
}

/// A scene from parts, with the given extra top-level fields and swarms.
fn scene(extra: &str, swarms: &str) -> SwarmScene {
    let text = format!("(name: \"hostile\", {extra} swarms: [{swarms}])");
    SwarmScene::parse(&text, "hostile.ron").unwrap_or_else(|e| panic!("{e}\n{text}"))
}

/// Runs to the end and checks: no NaN anywhere, every robot inside the world.
fn survives(scene: &SwarmScene) -> bevy_fuzzy_swarm::report::RunOutput {
    let mut csv = Vec::new();
    let run = run_scene_to(scene, &RunOptions::default(), &mut csv).unwrap();
    let (w, h) = scene.world.size;
    // The clock ran every step (it counts them; `steps` is only what was asked for).
    let expected = scene.steps() as f64 * f64::from(scene.time.dt);
    assert!(
        (f64::from(run.report.simulated_seconds) - expected).abs() <= 1e-3 * expected.max(1.0),
        "{} s simulated of {expected}",
        run.report.simulated_seconds
    );
    // Every row the runner wrote to trajectories.csv.
    let text = String::from_utf8(csv).unwrap();
    let mut rows = 0;
    for line in text.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let n: Vec<f32> = [0, 3, 4, 5, 6].iter().map(|&i| f[i].parse().unwrap()).collect();
        let (t, p, v) = (n[0], Vec2::new(n[1], n[2]), Vec2::new(n[3], n[4]));
        assert!(p.is_finite() && v.is_finite(), "robot {}/{} at t={t}: {p} {v}", f[1], f[2]);
        assert!(
            (0.0..=w).contains(&p.x) && (0.0..=h).contains(&p.y),
            "robot {}/{} left the world at t={t}: {p}",
            f[1],
            f[2]
        );
        rows += 1;
    }
    let records = scene.steps() / scene.time.record_every.max(1) as u64 + 1;
    assert!(rows as u64 >= records * scene.robot_count() as u64, "{rows} rows");
    for s in &run.report.swarms {
        assert!(
            s.final_goal_distance.is_finite()
                && s.path_length.is_finite()
                && s.max_speed.is_finite()
        );
        assert!(s.max_formation_distortion.is_finite());
        assert!(s.final_shape_error.is_none_or(f32::is_finite));
    }
    // Nulls only where a field may be absent: per swarm its arrival, clearance and shape
    // error; per episode its end; the overall clearance and its pair.
    assert!(
        serde_json::to_string(&run.report).unwrap().matches("null").count()
            <= 3 * run.report.swarms.len() + run.report.contacts.len() * 2 + 2
    );
    run
}

const TWO: &str = r#"(name: "a", robots: 9, spawn: Grid(center: (300.0, 600.0), spacing: 40.0), goal: (900.0, 600.0)),
    (name: "b", robots: 9, spawn: Grid(center: (900.0, 600.0), spacing: 40.0), goal: (300.0, 600.0))"#;

#[test]
fn tiny_dt_runs_to_the_end() {
    survives(&scene("time: (dt: 0.0005, duration: 1.0),", TWO));
}

#[test]
fn huge_dt_runs_to_the_end_inside_the_world() {
    // 0.5 s steps: a robot at full speed crosses 30 units, nearly four radii, per step.
    survives(&scene("time: (dt: 0.5, duration: 120.0, settle: 1.0, record_every: 1),", TWO));
}

#[test]
fn robots_fast_enough_to_tunnel_stay_inside_the_walls() {
    // 3,000 units/s: 60 units a step, far beyond the 8-unit radius; CCD keeps them in.
    let run = survives(&scene(
        "time: (duration: 10.0, record_every: 1), robot: (max_speed: 3000.0, max_force: 1000000.0), \
         controllers: (goal: (sets: Peaks(input: [0.0, 10.0], output: [0.0, 3000.0]))),",
        r#"(name: "a", robots: 4, spawn: Grid(center: (300.0, 600.0), spacing: 40.0), goal: (1190.0, 600.0)),
           (name: "b", robots: 4, spawn: Grid(center: (900.0, 600.0), spacing: 40.0), goal: (10.0, 600.0))"#,
    ));
    // They reached the speed the test is about.
    for s in &run.report.swarms {
        assert!(s.max_speed > 2_500.0, "{}: only {} units/s", s.name, s.max_speed);
    }
}

#[test]
fn densest_valid_spawn_runs_to_the_end() {
    // Spacing just above one diameter: the densest grid validation accepts.
    survives(&scene(
        "time: (duration: 10.0),",
        r#"(name: "a", robots: 25, spawn: Grid(center: (600.0, 600.0), spacing: 16.01), goal: (600.0, 600.0))"#,
    ));
}

#[test]
fn one_robot_swarms_same_goals_and_goal_at_spawn_run_to_the_end() {
    let run = survives(&scene(
        "time: (duration: 30.0),",
        r#"(name: "one", robots: 1, spawn: Points([(200.0, 200.0)]), goal: (600.0, 600.0)),
           (name: "two", robots: 1, spawn: Points([(1000.0, 1000.0)]), goal: (600.0, 600.0)),
           (name: "same-goal", robots: 6, spawn: Grid(center: (200.0, 1000.0), spacing: 40.0), goal: (600.0, 600.0)),
           (name: "home", robots: 4, spawn: Grid(center: (1000.0, 200.0), spacing: 40.0), goal: (1000.0, 200.0))"#,
    ));
    assert!(run.report.swarms[3].arrived_at.is_some(), "a swarm at its goal has arrived");
}

#[test]
fn controller_outputs_a_thousand_times_the_defaults_run_to_the_end() {
    survives(&scene(
        "time: (duration: 20.0), controllers: (
            internal: (sets: Peaks(input: [-24.0, -18.0, -12.0, -6.0, 0.0, 10.0, 30.0],
                                   output: [-1200000.0, -500000.0, -150000.0, -20000.0, 0.0, 6000.0, 10000.0])),
            goal: (sets: Peaks(input: [0.0, 600.0], output: [0.0, 40000.0])),
            avoidance: (sets: Peaks(input: [-100.0, -50.0, -20.0, 0.0], output: [-80000.0, -40000.0, -12000.0, 0.0])),
        ),",
        TWO,
    ));
}

/// A scene struct with arbitrary (often wrong) numbers, as a fuzzer writes it.
fn wrong_scene() -> impl Strategy<Value = String> {
    let number = prop_oneof![
        -2000.0f32..2000.0,
        Just(0.0f32),
        Just(f32::NAN),
        Just(f32::INFINITY),
        Just(-1e30f32),
        Just(1e30f32),
    ];
    (
        prop::collection::vec(number.clone(), 12),
        0usize..40,
        0usize..4,
        prop::collection::vec(number, 0..6),
    )
        .prop_map(|(n, robots, spawn, peaks)| {
            // `{:?}` writes `inf`, `-inf` and `NaN`, which RON reads back.
            let f = |x: f32| format!("{x:?}");
            let spawn = match spawn {
                0 => format!("Grid(center: ({}, {}), spacing: {})", f(n[0]), f(n[1]), f(n[2])),
                1 => format!("Disc(center: ({}, {}), radius: {})", f(n[0]), f(n[1]), f(n[2])),
                2 => format!("Random(center: ({}, {}), radius: {})", f(n[0]), f(n[1]), f(n[2])),
                _ => format!("Points([({}, {})])", f(n[0]), f(n[1])),
            };
            let list = |v: &[f32]| v.iter().map(|&x| f(x)).collect::<Vec<_>>().join(", ");
            format!(
                "(name: \"fuzz\", world: (size: ({}, {})), time: (dt: {}, duration: {}), \
                 robot: (radius: {}, mass: {}), controllers: (internal: (desired_distance: {}, \
                 sets: Peaks(input: [{}], output: [{}]))), \
                 swarms: [(name: \"a\", robots: {robots}, spawn: {spawn}, goal: ({}, {}))], \
                 obstacles: [Circle(center: ({}, {}), radius: {})])",
                f(n[3]),
                f(n[4]),
                f(n[5]),
                f(n[6]),
                f(n[7]),
                f(n[8]),
                f(n[9]),
                list(&peaks),
                list(&peaks.iter().rev().copied().collect::<Vec<_>>()),
                f(n[10]),
                f(n[11]),
                f(n[0]),
                f(n[11]),
                f(n[2]),
            )
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(3000))]

    /// 3,000 cases of arbitrary bytes: an error or a scene, never a panic.
    #[test]
    fn arbitrary_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..400)) {
        let text = String::from_utf8_lossy(&bytes);
        let _ = SwarmScene::parse(&text, "fuzz.ron");
    }

    /// 3,000 well-formed scenes with wrong numbers: an error or a valid scene, never a panic;
    /// a valid one has only finite, positive sizes.
    #[test]
    fn well_formed_but_wrong_scenes_never_panic(text in wrong_scene()) {
        if let Ok(scene) = SwarmScene::parse(&text, "fuzz.ron") {
            prop_assert!(scene.time.dt > 0.0 && scene.time.dt.is_finite());
            prop_assert!(scene.swarms.iter().all(|s| s.robot.radius > 0.0 && s.positions.iter().all(|p: &Vec2| p.is_finite())));
        }
    }
}

/// Long run (ignored by default; `scripts/soak.sh` runs it in release): 1,000 robots in ten
/// swarms for 100,000 steps, with contacts happening. Resident memory stays flat and the
/// ledger holds one record per episode.
#[test]
#[ignore]
fn soak_1000_robots_100000_steps_memory_stays_flat() {
    use bevy_fuzzy_swarm::harness::SwarmTestApp;
    use bevy_fuzzy_swarm::plugin::ContactLedger;
    let mut swarms = String::new();
    for i in 0..10 {
        let a = i as f32 * std::f32::consts::TAU / 10.0;
        let (c, g) = (
            Vec2::new(1000.0, 1000.0) + Vec2::from_angle(a) * 700.0,
            Vec2::new(1000.0, 1000.0) - Vec2::from_angle(a) * 700.0,
        );
        swarms += &format!(
            "(name: \"s{i}\", robots: 100, spawn: Grid(center: ({}, {}), spacing: 30.0), goal: ({}, {})),",
            c.x, c.y, g.x, g.y
        );
    }
    // Avoidance off so the swarms keep meeting and touching.
    let scene = scene(
        "world: (size: (2000.0, 2000.0)), robot: (radius: 5.0), controllers: (internal: (desired_distance: 30.0), \
         avoidance: (sets: Peaks(input: [-1.0, 0.0], output: [0.0, 0.0]))),",
        &swarms,
    );
    let mut sim = SwarmTestApp::new(scene.time.dt);
    bevy_fuzzy_swarm::scene::spawn_scene(sim.world_mut(), &scene);
    let rss = || -> u64 {
        let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
        status
            .lines()
            .find(|l| l.starts_with("VmRSS:"))
            .and_then(|l| l.split_whitespace().nth(1)?.parse().ok())
            .unwrap_or(0)
    };
    sim.run(5_000);
    let start = rss();
    for chunk in 1..=19 {
        sim.run(5_000);
        println!(
            "step {:>6}: RSS {} kB, {} episodes",
            5_000 * (chunk + 1),
            rss(),
            sim.world().resource::<ContactLedger>().episodes.len()
        );
    }
    let end = rss();
    let ledger = sim.world().resource::<ContactLedger>();
    println!(
        "RSS after 5,000 steps {start} kB, after 100,000 steps {end} kB; {} episodes",
        ledger.episodes.len()
    );
    assert_eq!(ledger.episodes.len() as u32, ledger.counts.total());
    let episode_bytes = (ledger.episodes.len()
        * std::mem::size_of::<bevy_fuzzy_swarm::plugin::ContactEpisode>())
        as u64
        / 1024;
    assert!(end <= start + episode_bytes + 16 * 1024, "RSS grew from {start} kB to {end} kB");
}

#[test]
fn every_problem_is_listed_at_once_and_each_only_once() {
    // A scene-wide bad mass that both swarms inherit is one problem.
    let o = bin().args(["check", "tests/bad_scenes/zero_mass.ron"]).output().unwrap();
    assert_clean_failure(&o, "zero_mass.ron", &["1 problem", "robot.mass"], "zero mass");
    assert_eq!(text(&o).matches("robot.mass").count(), 1, "{}", text(&o));
    // Three different mistakes in one file: all three, each with its line.
    let dir = temp("many");
    let scene = dir.join("many.ron");
    std::fs::write(
        &scene,
        "(\n    name: \"many\",\n    time: (dt: -0.02),\n    swarms: [\n        \
         (name: \"a\", robots: 0, spawn: Grid(center: (200.0, 200.0), spacing: 40.0), goal: (1000.0, 1000.0)),\n        \
         (name: \"b\", robots: 4, spawn: Grid(center: (1000.0, 1000.0), spacing: 40.0), goal: (5000.0, 200.0)),\n    ],\n)\n",
    )
    .unwrap();
    let o = bin().arg("check").arg(&scene).output().unwrap();
    assert_clean_failure(
        &o,
        "many.ron",
        &[
            "3 problems",
            "line 3, column 12: `time.dt`",
            "line 5",
            "`swarms[0].robots`",
            "line 6",
            "`swarms[1].goal`",
        ],
        "three problems",
    );
}
