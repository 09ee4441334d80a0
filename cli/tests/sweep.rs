//! `fuzzy-swarm sweep` and `merge` as processes: one run and shards (by `--shard`, a Slurm job
//! array's and a Kubernetes Indexed Job's variables) merge to the same bytes; finished cells
//! are skipped; missing cells are named; bad sweep files are refused with file, line and
//! field.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use fuzzy_swarm_cli::scene::AnyScene;
use fuzzy_swarm_cli::sweep::Sweep;

mod support;
use support::Killed;

fn bin() -> Command {
    let mut c = support::fuzzy_swarm();
    for var in [
        "SLURM_ARRAY_TASK_ID",
        "SLURM_ARRAY_TASK_COUNT",
        "SLURM_ARRAY_TASK_MIN",
        "JOB_COMPLETION_INDEX",
    ] {
        c.env_remove(var);
    }
    c
}

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("fuzzy-swarm-sweep-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

/// Two swarms of three meet head-on; their robots are placed at random (by the seed) in a
/// disc. The fuzzy controller passes it, the goal force alone does not.
const SCENE: &str = r#"(
    name: "meet",
    world: (size: (800.0, 400.0)),
    time: (duration: 60.0),
    swarms: [
        (name: "a", robots: 3, spawn: Random(center: (150.0, 200.0), radius: 45.0), goal: (650.0, 200.0)),
        (name: "b", robots: 3, spawn: Random(center: (650.0, 200.0), radius: 45.0), goal: (150.0, 200.0)),
    ],
)"#;

const SWEEP: &str = r#"(
    name: "meet-sweep",
    scenes: ["scenes/meet.ron"],
    seeds: 2,
    controllers: [Fuzzy, GoalOnly],
    vary: { "controllers.avoidance.safe_distance": [60.0, 110.0] },
)"#;

/// A folder with the scene (in `scenes/`) and the sweep file beside it.
fn sweep_dir(name: &str) -> (PathBuf, PathBuf) {
    let dir = temp(name);
    std::fs::create_dir_all(dir.join("scenes")).unwrap();
    std::fs::write(dir.join("scenes/meet.ron"), SCENE).unwrap();
    let sweep = dir.join("sweep.ron");
    std::fs::write(&sweep, SWEEP).unwrap();
    (dir, sweep)
}

fn run(args: &[&str], envs: &[(&str, String)]) -> Output {
    let mut c = bin();
    c.args(args);
    for (k, v) in envs {
        c.env(k, v);
    }
    c.output().unwrap()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The merged outputs of a folder, by file name.
fn outputs(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut files: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file() && p.file_name().unwrap() != "plan.json")
        .map(|p| {
            (p.file_name().unwrap().to_string_lossy().into_owned(), std::fs::read(&p).unwrap())
        })
        .collect();
    files.sort();
    files
}

/// The 95 % Wilson score interval written another way: the two roots `p` of
/// `(p̂ − p)² = z² p (1 − p) / n`.
fn wilson_roots(k: usize, n: usize) -> [f64; 2] {
    let (z2, n, phat) = (1.959_963_984_540_054f64.powi(2), n as f64, k as f64 / n as f64);
    // (1 + z²/n) p² − (2 p̂ + z²/n) p + p̂² = 0
    let (a, b, c) = (1.0 + z2 / n, -(2.0 * phat + z2 / n), phat * phat);
    let root = (b * b - 4.0 * a * c).max(0.0).sqrt();
    [((-b - root) / (2.0 * a)).max(0.0), ((-b + root) / (2.0 * a)).min(1.0)]
}

/// The summary recomputed from the cells' own reports (an oracle independent of `merge`):
/// per scene × controller × varied value, the runs, passes, pass rate and its interval, the
/// clearance's and the last arrival's min, mean and max, the last arrival only over runs in
/// which every swarm arrived.
fn assert_summary_from_cells(dir: &Path, summary: &serde_json::Value) {
    let mut ids: Vec<String> = std::fs::read_dir(dir.join("cells"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().trim_end_matches(".json").to_string())
        .collect();
    ids.sort();
    // The group of a cell: its id without the index and the seed (`NNNN-scene-controller-sK-vJ`).
    let mut groups: Vec<(String, Vec<serde_json::Value>)> = Vec::new();
    for id in &ids {
        let parts: Vec<&str> = id.split('-').collect();
        let key = format!("{}-{}-{}", parts[1], parts[2], parts[4]);
        let report: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(dir.join(format!("cells/{id}.json"))).unwrap(),
        )
        .unwrap();
        match groups.iter_mut().find(|(k, _)| *k == key) {
            Some((_, reports)) => reports.push(report),
            None => groups.push((key, vec![report])),
        }
    }
    let got = summary["groups"].as_array().unwrap();
    assert_eq!(got.len(), groups.len());
    let close = |a: f64, b: &serde_json::Value, what: &str| {
        assert!((a - b.as_f64().unwrap()).abs() < 1e-9, "{what}: {a} against {b}");
    };
    let stats = |values: Vec<f64>, got: &serde_json::Value, what: &str| {
        if values.is_empty() {
            assert!(got.is_null(), "{what}: {got}");
            return;
        }
        let min = values.iter().copied().fold(f64::INFINITY, f64::min);
        let max = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        close(min, &got["min"], what);
        close(max, &got["max"], what);
        close(values.iter().sum::<f64>() / values.len() as f64, &got["mean"], what);
        assert_eq!(got["n"].as_u64(), Some(values.len() as u64), "{what}");
    };
    for ((key, reports), g) in groups.iter().zip(got) {
        let (scene, controller) = (key.split('-').next().unwrap(), key.split('-').nth(1).unwrap());
        assert_eq!(
            (g["scene"].as_str(), g["controller"].as_str()),
            (Some(scene), Some(controller))
        );
        let n = reports.len();
        let passed = reports.iter().filter(|r| r["verdict"]["passed"] == true).count();
        assert_eq!(g["runs"].as_u64(), Some(n as u64), "{key}");
        assert_eq!(g["passed"].as_u64(), Some(passed as u64), "{key}");
        close(passed as f64 / n as f64, &g["pass_rate"], key);
        let [lo, hi] = wilson_roots(passed, n);
        close(lo, &g["pass_rate_95"][0], key);
        close(hi, &g["pass_rate_95"][1], key);
        // Distinct outcomes: the reports less their seed and provenance, compared whole.
        let mut outcomes: Vec<(serde_json::Value, bool)> = Vec::new();
        for r in reports {
            let mut bare = r.clone();
            bare.as_object_mut().unwrap().remove("seed");
            bare.as_object_mut().unwrap().remove("provenance");
            if !outcomes.iter().any(|(o, _)| *o == bare) {
                outcomes.push((bare, r["verdict"]["passed"] == true));
            }
        }
        let distinct_passed = outcomes.iter().filter(|(_, p)| *p).count();
        assert_eq!(g["distinct"].as_u64(), Some(outcomes.len() as u64), "{key}");
        assert_eq!(g["distinct_passed"].as_u64(), Some(distinct_passed as u64), "{key}");
        let [lo, hi] = wilson_roots(distinct_passed, outcomes.len());
        close(lo, &g["distinct_pass_rate_95"][0], key);
        close(hi, &g["distinct_pass_rate_95"][1], key);
        let clearances: Vec<f64> = reports
            .iter()
            .filter_map(|r| r["min_clearance"]["value"].as_f64())
            .map(|c| f64::from(c as f32))
            .collect();
        stats(clearances, &g["clearance"], key);
        let last: Vec<f64> = reports
            .iter()
            .filter_map(|r| {
                let times: Vec<Option<f64>> = r["swarms"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|s| s["arrived_at"].as_f64())
                    .collect();
                let all: Option<Vec<f64>> = times.into_iter().collect();
                all.map(|t| t.into_iter().fold(f64::NEG_INFINITY, f64::max))
            })
            .map(|t| f64::from(t as f32))
            .collect();
        stats(last, &g["last_arrival"], key);
    }
}

#[test]
fn shards_merge_to_the_bytes_of_one_run() {
    let (dir, sweep) = sweep_dir("shards");
    // One process: every cell, merged at the end.
    let one = dir.join("one");
    let o = run(&["sweep", s(&sweep), "--out", s(&one), "--jobs", "2"], &[]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let reference = outputs(&one);
    let names: Vec<&str> = reference.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(
        names,
        [
            "clearance_controllers_avoidance_safe_distance.png",
            "pass_rate_controllers_avoidance_safe_distance.png",
            "summary.csv",
            "summary.json"
        ]
    );
    let csv = String::from_utf8(reference[2].1.clone()).unwrap();
    let rows: Vec<&str> = csv.lines().collect();
    assert_eq!(rows.len(), 9, "a header and 8 cells (2 controllers × 2 values × 2 seeds):\n{csv}");
    assert!(
        rows[0].starts_with("id,scene,seed,controller,controllers.avoidance.safe_distance,passed")
    );
    assert!(rows[1].starts_with("0000-meet-fuzzy-s0-v0,meet,0,fuzzy,60.0,"), "{}", rows[1]);
    assert!(rows[8].starts_with("0007-meet-none-s1-v1,meet,1,none,110.0,"), "{}", rows[8]);
    // The cells really differ: the goal force alone collides, the fuzzy controller does not,
    // and the seed moves the robots.
    let summary: serde_json::Value = serde_json::from_slice(&reference[3].1).unwrap();
    assert_summary_from_cells(&one, &summary);
    // The plots again as SVG.
    let o = run(&["merge", s(&one), "--plot-format", "svg", "--quiet"], &[]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let svg =
        std::fs::read_to_string(one.join("pass_rate_controllers_avoidance_safe_distance.svg"));
    assert!(svg.unwrap().contains("pass rate (95 % Wilson interval)"));
    for name in ["pass_rate", "clearance"] {
        std::fs::remove_file(one.join(format!("{name}_controllers_avoidance_safe_distance.svg")))
            .unwrap();
    }
    let groups = summary["groups"].as_array().unwrap();
    assert_eq!(groups.len(), 4);
    for g in groups {
        let expected = if g["controller"] == "fuzzy" { 1.0 } else { 0.0 };
        assert_eq!(g["pass_rate"], expected, "{g}");
        assert_eq!(g["runs"], 2);
        assert_eq!(g["distinct"], 2, "the seed places the robots: {g}");
    }
    assert!(!String::from_utf8_lossy(&o.stderr).contains("warning"), "{}", text(&o));
    let reports: Vec<String> = (0..2)
        .map(|seed| {
            std::fs::read_to_string(one.join(format!("cells/000{seed}-meet-fuzzy-s{seed}-v0.json")))
                .unwrap()
        })
        .collect();
    assert_ne!(reports[0], reports[1], "two seeds, one run");
    let clearance = |id: &str| -> f64 {
        let r: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(one.join(format!("cells/{id}.json"))).unwrap(),
        )
        .unwrap();
        r["min_clearance"]["value"].as_f64().unwrap()
    };
    assert_ne!(
        clearance("0000-meet-fuzzy-s0-v0"),
        clearance("0002-meet-fuzzy-s0-v1"),
        "the safe distance applied"
    );

    // `--shard I/N`, three processes.
    let flags = dir.join("flags");
    for i in 0..3 {
        let o = run(
            &["sweep", s(&sweep), "--out", s(&flags), "--shard", &format!("{i}/3"), "--quiet"],
            &[],
        );
        assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    }
    // Before the merge nothing is summarised; after it, the same bytes.
    assert!(outputs(&flags).is_empty(), "a shard does not merge");
    let o = run(&["merge", s(&flags)], &[]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert_eq!(outputs(&flags), reference, "--shard");

    // A Slurm job array --array=1-4 (four tasks, the first numbered 1).
    let slurm = dir.join("slurm");
    for id in 1..=4 {
        let env = [
            ("SLURM_ARRAY_TASK_ID", id.to_string()),
            ("SLURM_ARRAY_TASK_COUNT", "4".into()),
            ("SLURM_ARRAY_TASK_MIN", "1".into()),
        ];
        let o = run(&["sweep", s(&sweep), "--out", s(&slurm)], &env);
        assert_eq!(o.status.code(), Some(0), "{}", text(&o));
        assert!(text(&o).contains(&format!("shard {}/4: 2 cells", id - 1)), "{}", text(&o));
    }
    let o = run(&["merge", s(&slurm), "--quiet"], &[]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert_eq!(outputs(&slurm), reference, "Slurm");

    // A Kubernetes Indexed Job of 2 completions.
    let k8s = dir.join("k8s");
    for index in 0..2 {
        let env = [("JOB_COMPLETION_INDEX", index.to_string())];
        let o = run(&["sweep", s(&sweep), "--out", s(&k8s), "--shard-count", "2"], &env);
        assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    }
    let o = run(&["merge", s(&k8s)], &[]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert_eq!(outputs(&k8s), reference, "Kubernetes");

    // A requeued shard finds its cells finished and runs none.
    let o = run(&["sweep", s(&sweep), "--out", s(&flags), "--shard", "1/3"], &[]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert!(text(&o).contains("3 cells, 0 run, 3 finished before"), "{}", text(&o));

    // A lost report: merge names it, and the shard that owns it runs only it.
    std::fs::remove_file(flags.join("cells/0004-meet-none-s0-v0.json")).unwrap();
    let o = run(&["merge", s(&flags)], &[]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(
        text(&o).contains("1 of 8 cells have no report yet: 0004-meet-none-s0-v0"),
        "{}",
        text(&o)
    );
    let o = run(&["sweep", s(&sweep), "--out", s(&flags), "--shard", "1/3"], &[]);
    assert!(text(&o).contains("3 cells, 1 run, 2 finished before"), "{}", text(&o));
    let o = run(&["merge", s(&flags), "--quiet"], &[]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert_eq!(outputs(&flags), reference, "after the rerun");

    // A truncated report and one of another schema: merge names each file with its error
    // (and counts the cells as without a report); the shards run them again.
    let (cut, other) = (
        flags.join("cells/0001-meet-fuzzy-s1-v0.json"),
        flags.join("cells/0002-meet-fuzzy-s0-v1.json"),
    );
    let full = std::fs::read_to_string(&cut).unwrap();
    std::fs::write(&cut, &full[..full.len() / 2]).unwrap();
    let text_of_other = std::fs::read_to_string(&other).unwrap();
    let version =
        format!("\"schema_version\": {}", bevy_fuzzy_swarm::report::REPORT_SCHEMA_VERSION);
    assert!(text_of_other.contains(&version), "{text_of_other}");
    std::fs::write(&other, text_of_other.replacen(&version, "\"schema_version\": 99", 1)).unwrap();
    let o = run(&["merge", s(&flags), "--quiet"], &[]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let said = text(&o);
    assert!(said.contains("0001-meet-fuzzy-s1-v0.json: not a report"), "{said}");
    assert!(said.contains("0002-meet-fuzzy-s0-v1.json: schema_version 99"), "{said}");
    assert!(said.contains("2 of 8 cells have no report yet"), "{said}");
    let o = run(&["sweep", s(&sweep), "--out", s(&flags), "--quiet"], &[]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert_eq!(outputs(&flags), reference, "after the corrupt cells ran again");
}

#[test]
fn bad_sweeps_are_refused_with_file_line_and_field() {
    let (dir, good) = sweep_dir("bad");
    let case = |name: &str, text_of: &str| -> String {
        let path = dir.join(name);
        std::fs::write(&path, text_of).unwrap();
        let o = run(&["sweep", s(&path), "--out", s(&dir.join("out"))], &[]);
        assert_eq!(o.status.code(), Some(2), "{}", text(&o));
        assert!(!dir.join("out").exists(), "a refused sweep writes nothing");
        text(&o)
    };
    let unknown = case(
        "unknown.ron",
        "(\n    name: \"x\",\n    scenes: [\"scenes/meet.ron\"],\n    vary: { \"controllers.avoidance.nope\": [1.0] },\n)",
    );
    assert!(unknown.contains("unknown.ron: line 4"), "{unknown}");
    assert!(unknown.contains("`controllers.avoidance.nope`: no field `nope`"), "{unknown}");
    assert!(unknown.contains("safe_distance"), "the fields there are listed: {unknown}");

    let typed = case(
        "typed.ron",
        "(\n    name: \"x\",\n    scenes: [\"scenes/meet.ron\"],\n    vary: { \"swarms.*.robots\": [2.5] },\n)",
    );
    assert!(typed.contains("typed.ron: line 4"), "{typed}");
    assert!(typed.contains("2.5"), "{typed}");

    // A value the scene's validation refuses (a negative radius), named by that validation.
    let invalid = case(
        "invalid.ron",
        "(\n    name: \"x\",\n    scenes: [\"scenes/meet.ron\"],\n\n    vary: { \"robot.radius\": [8.0, -1.0] },\n)",
    );
    assert!(invalid.contains("invalid.ron: line 5"), "{invalid}");
    assert!(invalid.contains("radius"), "{invalid}");

    let missing = case("missing.ron", "(name: \"x\", scenes: [\"scenes/none.ron\"])");
    assert!(missing.contains("none.ron") && missing.contains("cannot read"), "{missing}");

    let syntax = case(
        "syntax.ron",
        "(\n    name: \"x\",\n    scenes: [\"scenes/meet.ron\"],\n    seeds: \"many\",\n)",
    );
    assert!(syntax.contains("syntax.ron: line 4"), "{syntax}");

    let o = run(&["sweep", s(&dir.join("unknown.ron")), "--shard", "3/3"], &[]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let o = run(&["sweep", s(&good), "--out", s(&dir.join("out")), "--shard-count", "2"], &[]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("JOB_COMPLETION_INDEX is not set"), "{}", text(&o));
}

#[test]
fn a_folder_of_another_sweep_is_refused() {
    let (dir, sweep) = sweep_dir("other");
    let out = dir.join("out");
    let o = run(&["sweep", s(&sweep), "--out", s(&out), "--shard", "0/8", "--quiet"], &[]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let other = dir.join("other.ron");
    std::fs::write(&other, SWEEP.replace("seeds: 2", "seeds: 3")).unwrap();
    let o = run(&["sweep", s(&other), "--out", s(&out), "--shard", "0/8"], &[]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("holds another sweep"), "{}", text(&o));
    let o = run(&["merge", s(&dir)], &[]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("plan.json"), "{}", text(&o));
}

#[test]
fn the_shipped_sweep_expands_to_its_64_cells_in_the_documented_order() {
    let sweep = Sweep::load(support::repo("sweeps/seeds_and_safe_distance.ron")).unwrap();
    assert_eq!(sweep.cells.len(), 2 * 2 * 2 * 8);
    let ids: Vec<&str> = sweep.cells.iter().map(|c| c.id.as_str()).collect();
    assert_eq!(ids[0], "0000-three_swarms-fuzzy-s0-v0");
    assert_eq!(ids[1], "0001-three_swarms-fuzzy-s1-v0", "seeds fastest");
    assert_eq!(ids[8], "0008-three_swarms-fuzzy-s0-v1", "then the values");
    assert_eq!(ids[16], "0016-three_swarms-orca-s0-v0", "then the controllers");
    assert_eq!(ids[63], "0063-swarms_4-orca-s7-v1", "scenes slowest");
    // Cell 8's scene: seed 0, the second safe distance on every swarm, the fuzzy controller.
    let Ok(AnyScene::Plane(scene)) = sweep.scene(8) else { panic!("a planar scene") };
    assert_eq!(scene.seed, 0);
    assert!(scene.swarms.iter().all(|s| s.controllers.avoidance.safe_distance == 110.0));
    let Ok(AnyScene::Plane(orca)) = sweep.scene(16) else { panic!("a planar scene") };
    assert!(matches!(orca.controller, bevy_fuzzy_swarm::plugin::Steering::Orca(_)));
    assert!(orca.swarms.iter().all(|s| s.controllers.avoidance.safe_distance == 70.0));
}

/// Ctrl-C during a sweep: the cell running is stopped and not written, the finished cells
/// stay, the exit code is 130, and the sweep run again resumes from them.
#[test]
fn ctrl_c_keeps_the_finished_cells_and_a_rerun_resumes() {
    let dir = temp("interrupt");
    std::fs::create_dir_all(dir.join("scenes")).unwrap();
    std::fs::write(dir.join("scenes/meet.ron"), SCENE).unwrap();
    // Long enough to be running when the interrupt comes, short enough to finish on the rerun
    // (a scene edited between the two would be refused: the plan holds its digest).
    let long = SCENE.replace("duration: 60.0", "duration: 1500.0");
    std::fs::write(dir.join("scenes/long.ron"), &long).unwrap();
    let sweep = dir.join("sweep.ron");
    std::fs::write(
        &sweep,
        r#"(name: "stop", scenes: ["scenes/meet.ron", "scenes/long.ron"], controllers: [Fuzzy])"#,
    )
    .unwrap();
    let out = dir.join("out");
    let cells = out.join("cells");
    let mut child = Killed::new(
        bin()
            .args(["sweep", s(&sweep), "--out", s(&out), "--jobs", "1", "--quiet"])
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap(),
    );
    // Ready when the first cell's report is there: one job, so the long cell runs next.
    let first = cells.join("0000-meet-fuzzy.json");
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(120);
    while !first.exists() {
        if let Some(status) = child.ended() {
            panic!("the sweep ended before its first cell was written: {status}");
        }
        assert!(std::time::Instant::now() < deadline, "the first cell never finished");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let report = std::fs::read(&first).unwrap();
    child.interrupt();
    let o = child.output_within(std::time::Duration::from_secs(60));
    assert_eq!(o.status.code(), Some(130), "{}", text(&o));
    assert!(text(&o).contains("interrupted: the finished cells' reports stay"), "{}", text(&o));
    let mut left: Vec<String> = std::fs::read_dir(&cells)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    left.sort();
    assert_eq!(left, ["0000-meet-fuzzy.json"], "the long cell is neither written nor half there");
    assert!(!dir.join("summary.csv").exists() && !out.join("summary.csv").exists());
    // The rerun runs only the missing cell and merges both.
    let o = run(&["sweep", s(&sweep), "--out", s(&out), "--jobs", "1"], &[]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert!(text(&o).contains("2 cells, 1 run, 1 finished before"), "{}", text(&o));
    assert_eq!(std::fs::read(&first).unwrap(), report, "the finished cell was not run again");
    assert!(cells.join("0001-long-fuzzy.json").exists());
    assert!(out.join("summary.csv").exists());
}

/// A cell whose report cannot be written fails the sweep with exit 1, naming the cell; the
/// other cells are written and nothing is merged.
#[test]
fn a_cell_that_cannot_be_written_fails_the_sweep_with_exit_1() {
    let (dir, sweep) = sweep_dir("unwritable");
    let out = dir.join("out");
    // A folder where the first cell's report should go.
    std::fs::create_dir_all(out.join("cells/0000-meet-fuzzy-s0-v0.json")).unwrap();
    let o = run(&["sweep", s(&sweep), "--out", s(&out), "--jobs", "2", "--quiet"], &[]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(text(&o).contains("error: cell 0000-meet-fuzzy-s0-v0"), "{}", text(&o));
    assert!(!out.join("summary.csv").exists(), "merged after a failure");
    assert!(out.join("cells/0007-meet-none-s1-v1.json").is_file());
}

/// `--profile paper` runs every cell under the paper's profile and plan.json records it (as a
/// varied `profile` of one value), so a run of the same folder under the crate's is refused.
#[test]
fn a_sweep_under_the_paper_profile_records_it_and_refuses_another() {
    let (dir, _) = sweep_dir("profile");
    let sweep = dir.join("paper.ron");
    std::fs::write(
        &sweep,
        r#"(name: "meet-paper", scenes: ["scenes/meet.ron"], controllers: [Fuzzy], vary: { "time.duration": [5.0] })"#,
    )
    .unwrap();
    let out = dir.join("out");
    let o = run(&["sweep", s(&sweep), "--profile", "paper", "--quiet", "--out", s(&out)], &[]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let plan = std::fs::read_to_string(out.join("plan.json")).unwrap();
    assert!(plan.contains("\"profile\""), "{plan}");
    let cells: Vec<PathBuf> =
        std::fs::read_dir(out.join("cells")).unwrap().map(|e| e.unwrap().path()).collect();
    assert_eq!(cells.len(), 1);
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&cells[0]).unwrap()).unwrap();
    assert_eq!(report["provenance"]["profile"], "paper", "{report}");
    let o = run(&["sweep", s(&sweep), "--quiet", "--out", s(&out)], &[]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("holds another sweep"), "{}", text(&o));
}

/// A sweep's `seeds` is a count (the seeds from 0) or the seeds themselves; a list that names
/// a seed twice, or none, is refused at its line.
#[test]
fn seeds_are_a_count_or_a_list() {
    let (dir, _) = sweep_dir("seed-list");
    let load = |seeds: &str| {
        let path = dir.join("list.ron");
        let text = format!(
            "(\n    name: \"x\",\n    scenes: [\"scenes/meet.ron\"],\n    seeds: {seeds},\n)"
        );
        std::fs::write(&path, text).unwrap();
        Sweep::load(&path)
    };
    let sweep = load("[3, 7]").unwrap();
    let seeds: Vec<Option<u64>> = sweep.cells.iter().map(|c| c.seed).collect();
    assert_eq!(seeds, [Some(3), Some(7)]);
    assert!(sweep.cells[1].id.ends_with("-s7"), "{}", sweep.cells[1].id);
    let counted = load("2").unwrap();
    assert_eq!(counted.cells.iter().map(|c| c.seed).collect::<Vec<_>>(), [Some(0), Some(1)]);
    for (seeds, words) in [("[3, 3]", "seed 3 twice"), ("[]", "lists no seed"), ("0", "at least 1")]
    {
        let e = load(seeds).unwrap_err();
        assert_eq!(e.problems[0].line, Some(4), "{e}");
        assert_eq!(e.problems[0].field, "seeds", "{e}");
        assert!(e.to_string().contains(words), "{seeds}: {e}");
    }
}

/// Seeds that change nothing (robots at fixed points) are counted as one outcome, with the
/// pass rate's interval over that one, and `merge` warns.
#[test]
fn seeds_that_change_nothing_are_one_outcome_and_merge_warns() {
    let (dir, _) = sweep_dir("no-effect");
    let fixed = SCENE
        .replace(
            "Random(center: (150.0, 200.0), radius: 45.0)",
            "Points([(150.0, 200.0), (150.0, 240.0), (150.0, 160.0)])",
        )
        .replace(
            "Random(center: (650.0, 200.0), radius: 45.0)",
            "Points([(650.0, 200.0), (650.0, 240.0), (650.0, 160.0)])",
        );
    std::fs::write(dir.join("scenes/fixed.ron"), fixed).unwrap();
    let sweep = dir.join("fixed-sweep.ron");
    std::fs::write(
        &sweep,
        "(name: \"fixed\", scenes: [\"scenes/fixed.ron\"], seeds: 3, controllers: [Fuzzy], \
         vary: { \"controllers.avoidance.safe_distance\": [80.0] })",
    )
    .unwrap();
    let out = dir.join("out");
    let o = run(&["sweep", s(&sweep), "--out", s(&out)], &[]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains(
            "warning: fixed / fuzzy controllers.avoidance.safe_distance=80.0: 3 seeds, the seed \
             has no effect on this scene"
        ),
        "{err}"
    );
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    assert_summary_from_cells(&out, &summary);
    let g = &summary["groups"][0];
    assert_eq!((g["runs"].as_u64(), g["distinct"].as_u64()), (Some(3), Some(1)), "{g}");
    assert_eq!(g["distinct_passed"], 1, "{g}");
    // One outcome is one trial: its interval is wider than three runs' would be.
    let width = |k: &str| g[k][1].as_f64().unwrap() - g[k][0].as_f64().unwrap();
    assert!(width("distinct_pass_rate_95") > width("pass_rate_95"), "{g}");
    let rows = summary["rows"].as_array().unwrap();
    assert!(rows.iter().all(|r| r["outcome"] == rows[0]["outcome"]), "{rows:?}");
    // `merge` again says the same.
    let o = run(&["merge", s(&out)], &[]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("the seed has no effect"), "{}", text(&o));
}

/// A sweep file's problems are listed at once, each with its line and field.
#[test]
fn every_problem_of_a_sweep_file_is_listed_at_once() {
    let (dir, _) = sweep_dir("all-problems");
    let path = dir.join("several.ron");
    // The name holds the words `seeds` and `scenes`: each problem is still at its field's line.
    let text_of = "(\n    name: \"seeds, scenes\",\n    scenes: [\"scenes/meet.ron\", \"scenes/none.ron\"],\n    \
                   seeds: [4, 4],\n    vary: { \"time.duration\": [], \"robot.radius\": [-1.0] },\n)";
    std::fs::write(&path, text_of).unwrap();
    let e = Sweep::load(&path).unwrap_err();
    let fields: Vec<&str> = e.problems.iter().map(|p| p.field.as_str()).collect();
    assert_eq!(fields, ["scenes[1]", "seeds", "vary.\"time.duration\"", "vary"], "{e}");
    let lines: Vec<Option<usize>> = e.problems.iter().map(|p| p.line).collect();
    assert_eq!(lines, [Some(3), Some(4), Some(5), Some(5)], "{e}");
    let o = run(&["sweep", s(&path), "--out", s(&dir.join("out"))], &[]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let said = text(&o);
    assert!(said.contains("several.ron: 4 problems"), "{said}");
    for words in ["cannot read", "seed 4 twice", "no values", "radius"] {
        assert!(said.contains(words), "{words}: {said}");
    }
}

/// plan.json records the build and each cell's scene digest: a shard after the scene was
/// edited is refused (naming the scene and `scene_hash`), so is one of another build
/// (`build`), and `merge` sets aside a cell report of another scene, naming its file.
#[test]
fn a_shard_after_an_edit_or_from_another_build_is_refused() {
    let (dir, sweep) = sweep_dir("edited");
    let out = dir.join("out");
    let shard =
        |k: &str| run(&["sweep", s(&sweep), "--out", s(&out), "--shard", k, "--quiet"], &[]);
    let o = shard("0/8");
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let plan: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("plan.json")).unwrap()).unwrap();
    assert_eq!(plan["build"], fuzzy_swarm_cli::build_id());
    let hashes: Vec<&str> = plan["cells"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["scene_hash"].as_str().unwrap())
        .collect();
    assert!(hashes.iter().all(|h| h.len() == 16), "{hashes:?}");
    // Cells differing only in their seed or controller run different scenes.
    assert_ne!(hashes[0], hashes[1]);
    let scene = dir.join("scenes/meet.ron");
    std::fs::write(&scene, SCENE.replace("duration: 60.0", "duration: 61.0")).unwrap();
    let o = shard("1/8");
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let said = text(&o);
    assert!(
        said.contains("scenes/meet.ron changed since") && said.contains("`scene_hash`"),
        "{said}"
    );
    std::fs::write(&scene, SCENE).unwrap();
    let o = shard("1/8");
    assert_eq!(o.status.code(), Some(0), "restored, it runs: {}", text(&o));

    // Another build: plan.json as a build of another commit would have written it.
    let planned = std::fs::read_to_string(out.join("plan.json")).unwrap();
    let other = planned.replace(
        &format!("\"build\": \"{}\"", fuzzy_swarm_cli::build_id()),
        "\"build\": \"0.0.1\"",
    );
    assert_ne!(other, planned);
    std::fs::write(out.join("plan.json"), &other).unwrap();
    let o = shard("2/8");
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("`build` is 0.0.1"), "{}", text(&o));
    std::fs::write(out.join("plan.json"), &planned).unwrap();

    // A cell report of another scene (as a shard run before an edit would have left it).
    let cell = out.join("cells").join(format!("{}.json", plan["cells"][0]["id"].as_str().unwrap()));
    let report = std::fs::read_to_string(&cell).unwrap();
    std::fs::write(&cell, report.replace(hashes[0], "0123456789abcdef")).unwrap();
    let o = run(&["merge", s(&out)], &[]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let said = text(&o);
    assert!(
        said.contains(&cell.display().to_string()) && said.contains("0123456789abcdef"),
        "{said}"
    );
}
