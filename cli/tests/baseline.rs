//! The ORCA baseline and `fuzzy-swarm compare`.

use std::path::PathBuf;

use bevy_fuzzy_swarm::plugin::{OrcaActuation, OrcaSettings, Steering};
use bevy_fuzzy_swarm::report::{RunOptions, parse_controller, run_scene};
use bevy_fuzzy_swarm::scene::SwarmScene;

mod support;

fn scenes() -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(support::repo("scenes"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "ron"))
        .collect();
    files.sort();
    files
}

fn report(scene: &SwarmScene, controller: Steering) -> String {
    let run =
        run_scene(scene, &RunOptions { controller: Some(controller), ..RunOptions::default() });
    // The clock counts the steps taken: it ran to the end.
    let expected = scene.steps() as f32 * scene.time.dt;
    assert!((run.report.simulated_seconds - expected).abs() < 1e-3 * expected, "ran to the end");
    // Every number is finite (serde_json would write a NaN or an infinity as null).
    for s in &run.report.swarms {
        let numbers =
            [s.final_goal_distance, s.max_formation_distortion, s.path_length, s.max_speed];
        assert!(numbers.iter().all(|x| x.is_finite()), "{s:?}");
        assert!(s.min_clearance.as_ref().is_none_or(|c| c.value.is_finite()), "{s:?}");
    }
    assert!(run.report.contacts.iter().all(|e| e.max_penetration.is_finite()));
    serde_json::to_string_pretty(&run.report).unwrap()
}

#[test]
fn orca_runs_every_scene_to_the_end_deterministically() {
    let orca = Steering::Orca(OrcaSettings::default());
    for path in scenes() {
        let scene = SwarmScene::load(&path).unwrap();
        // Determinism does not depend on size; the 1,000-robot scenes would only add minutes.
        if scene.swarms.iter().map(|s| s.positions.len()).sum::<usize>() > 200 {
            continue;
        }
        let first = report(&scene, orca);
        assert_eq!(first, report(&scene, orca), "{}: two ORCA runs differ", path.display());
    }
}

#[test]
fn goal_only_collides_on_the_head_on_scene_and_fuzzy_does_not() {
    let scene = SwarmScene::load(support::repo("scenes/two_swarms_head_on.ron")).unwrap();
    let run = |c| {
        run_scene(&scene, &RunOptions { controller: Some(c), ..RunOptions::default() })
            .report
            .verdict
    };
    assert!(run(Steering::GoalOnly).inter_swarm_contacts > 0);
    let fuzzy = run(Steering::Fuzzy);
    assert_eq!(fuzzy.inter_swarm_contacts, 0);
    assert!(fuzzy.passed);
}

#[test]
fn orca_steers_robots_off_their_preferred_velocity() {
    // An ORCA that passed the preferred velocity through would hit the other swarm head-on
    // like the goal force alone does.
    let scene = SwarmScene::load(support::repo("scenes/two_swarms_head_on.ron")).unwrap();
    let run =
        |c| run_scene(&scene, &RunOptions { controller: Some(c), ..RunOptions::default() }).report;
    let goal_only = run(Steering::GoalOnly);
    let orca = run(Steering::Orca(OrcaSettings::default()));
    assert!(goal_only.verdict.inter_swarm_contacts > 0, "{:?}", goal_only.verdict);
    // ORCA steers them past each other: no contact of any kind, both arrive, and a gap
    // kept (the goal force alone closes it to a contact).
    assert_eq!(all_contacts(&orca.verdict), 0, "{:?}", orca.verdict);
    assert!(orca.verdict.passed, "{:?}", orca.verdict);
    let (o, g) = (orca.min_clearance.unwrap(), goal_only.min_clearance.unwrap());
    assert!(o.exact && o.value > 0.0 && g.value <= 0.0, "ORCA's clearance {o:?} against {g:?}");
}

/// Contacts of every kind in a report's verdict.
fn all_contacts(v: &bevy_fuzzy_swarm::report::Verdict) -> u32 {
    v.inter_swarm_contacts + v.intra_swarm_contacts + v.obstacle_contacts + v.wall_contacts
}

#[test]
fn orca_taking_its_velocity_at_once_never_touches_and_behind_tracking_it_does() {
    // 16 swarms of 8 swapping places through the centre of a circle.
    let scene = SwarmScene::load(support::repo("scenes/circle_16x8.ron")).unwrap();
    let run = |name| {
        let controller = parse_controller(name).unwrap();
        run_scene(&scene, &RunOptions { controller: Some(controller), ..RunOptions::default() })
            .report
    };
    let faithful = run("orca");
    assert!(faithful.verdict.passed, "{:?}", faithful.verdict);
    assert_eq!(all_contacts(&faithful.verdict), 0);
    // The radius margin keeps a gap.
    let clearance = faithful.min_clearance.as_ref().map_or(0.0, |c| c.value);
    assert!(clearance > 0.5, "{:?}", faithful.min_clearance);
    let tracking = run("orca-tracking");
    assert!(all_contacts(&tracking.verdict) > 0, "{:?}", tracking.verdict);
}

/// `file` under the default ORCA (`--controller orca`): it passes with no contact of any kind.
fn assert_orca_passes_untouched(file: &str) {
    let scene = SwarmScene::load(support::repo(file)).unwrap();
    let orca = Steering::Orca(OrcaSettings::default());
    let v = run_scene(&scene, &RunOptions { controller: Some(orca), ..RunOptions::default() })
        .report
        .verdict;
    assert!(v.passed, "{file}: {v:?}");
    assert_eq!(all_contacts(&v), 0, "{file}");
}

#[test]
fn orca_brings_every_robot_of_rvo2s_circle_home_without_a_contact() {
    // RVO2's Circle scaled by four: 250 one-robot swarms to their antipodes, at the crate's
    // robot speed (17,893 contact episodes when ORCA's velocity went through Tracking with
    // no radius margin).
    assert_orca_passes_untouched("scenes/rvo2/circle.ron");
}

#[test]
fn orca_keeps_off_the_obstacles() {
    // Blocks: four swarms of 25 round four blocks (dodgy_2d keeps an agent `obstacle_margin`
    // from obstacles, not its radius: with a zero margin every swarm scraped the blocks).
    assert_orca_passes_untouched("scenes/blocks.ron");
}

#[test]
fn orca_settings_read_under_rvo2_names_and_the_old_ones() {
    let text = std::fs::read_to_string(support::repo("scenes/two_swarms_head_on.ron")).unwrap();
    let with = |controller: &str| {
        let text = text.replacen("swarms: [", &format!("controller: {controller}, swarms: ["), 1);
        SwarmScene::parse(&text, "head_on_orca.ron").map(|s| s.controller)
    };
    let rvo2 = with(
        "Orca(neighbor_dist: 15.0, max_neighbors: 4, time_horizon: 10.0, time_horizon_obst: 5.0, \
         radius_margin: 0.1, actuation: Plugin)",
    )
    .unwrap();
    assert_eq!(
        rvo2,
        Steering::Orca(OrcaSettings {
            neighbor_dist: Some(15.0),
            max_neighbors: 4,
            time_horizon: 10.0,
            time_horizon_obst: 5.0,
            radius_margin: 0.1,
            actuation: OrcaActuation::Plugin,
        })
    );
    let old = with("Orca(neighbor_distance: 120.0, obstacle_time_horizon: 3.0)").unwrap();
    assert_eq!(
        old,
        Steering::Orca(OrcaSettings {
            neighbor_dist: Some(120.0),
            time_horizon_obst: 3.0,
            ..OrcaSettings::default()
        })
    );
    let err = with("Orca(neighbour_dist: 15.0)").unwrap_err().to_string();
    assert!(err.contains("neighbour_dist"), "{err}");
}

#[test]
fn the_scene_file_chooses_the_controller() {
    let text = std::fs::read_to_string(support::repo("scenes/two_swarms_head_on.ron")).unwrap();
    let text = text.replacen("swarms: [", "controller: GoalOnly, swarms: [", 1);
    let scene = SwarmScene::parse(&text, "head_on_goal_only.ron").unwrap();
    assert_eq!(scene.controller, Steering::GoalOnly);
    let v = run_scene(&scene, &RunOptions::default()).report.verdict;
    assert!(v.inter_swarm_contacts > 0);
    let orca = text.replace("controller: GoalOnly", "controller: Orca(time_horizon: 3.0)");
    let scene = SwarmScene::parse(&orca, "head_on_orca.ron").unwrap();
    assert_eq!(
        scene.controller,
        Steering::Orca(OrcaSettings { time_horizon: 3.0, ..OrcaSettings::default() })
    );
}

#[test]
fn compare_writes_one_row_per_scene_and_controller() {
    let out = std::env::temp_dir().join(format!("fuzzy-swarm-compare-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let dir = out.join("scenes");
    std::fs::create_dir_all(&dir).unwrap();
    let short = |name: &str| {
        let text = std::fs::read_to_string(support::repo("scenes").join(name)).unwrap();
        let text = text.replace("time: (duration: 100.0)", "time: (duration: 5.0)");
        let path = dir.join(name);
        std::fs::write(&path, text.replace("time: (duration: 120.0)", "time: (duration: 5.0)"))
            .unwrap();
        path
    };
    let files = [short("two_swarms_head_on.ron"), short("swarms_2.ron")];
    let o = support::fuzzy_swarm()
        .arg("compare")
        .args(&files)
        .args(["--controllers", "fuzzy,orca,none", "--out"])
        .arg(out.join("cmp"))
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("cmp/compare.json")).unwrap())
            .unwrap();
    let rows = json.as_array().unwrap();
    assert_eq!(rows.len(), 6);
    let mut pairs: Vec<(String, String)> = rows
        .iter()
        .map(|r| (r["scene"].as_str().unwrap().into(), r["controller"].as_str().unwrap().into()))
        .collect();
    pairs.sort();
    let mut expected = Vec::new();
    for scene in ["swarms_2", "two_swarms_head_on"] {
        for c in ["fuzzy", "none", "orca"] {
            expected.push((scene.to_string(), c.to_string()));
        }
    }
    assert_eq!(pairs, expected);
    let md = std::fs::read_to_string(out.join("cmp/compare.md")).unwrap();
    assert_eq!(
        md.lines()
            .filter(|l| l.starts_with("| two_swarms_head_on") || l.starts_with("| swarms_2"))
            .count(),
        6
    );
}

#[test]
fn compare_takes_seed_quiet_and_strict() {
    let out =
        std::env::temp_dir().join(format!("fuzzy-swarm-compare-flags-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    std::fs::create_dir_all(&out).unwrap();
    // Two swarms spawned (at random) at their own goals: they arrive at once and pass.
    let scene = out.join("parked.ron");
    std::fs::write(
        &scene,
        r#"(name: "parked", time: (duration: 1.0), swarms: [
            (name: "a", robots: 5, spawn: Random(center: (300.0, 300.0), radius: 60.0), goal: (300.0, 300.0)),
            (name: "b", robots: 5, spawn: Random(center: (900.0, 900.0), radius: 60.0), goal: (900.0, 900.0)),
        ])"#,
    )
    .unwrap();
    let compare = |extra: &[&str], dir: &str| {
        support::fuzzy_swarm()
            .arg("compare")
            .arg(&scene)
            .args(extra)
            .arg("--out")
            .arg(out.join(dir))
            .output()
            .unwrap()
    };
    let o = compare(&["--controllers", "fuzzy", "--quiet", "--strict", "--seed", "1"], "s1");
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(o.stdout.is_empty(), "--quiet printed {}", String::from_utf8_lossy(&o.stdout));
    let o = compare(&["--controllers", "fuzzy", "--quiet", "--seed", "2"], "s2");
    assert_eq!(o.status.code(), Some(0));
    // compare.json also says how fast each run went: leave that out of the comparison.
    let json = |dir: &str| {
        let text = std::fs::read_to_string(out.join(dir).join("compare.json")).unwrap();
        text.lines().filter(|l| !l.contains("steps_per_second")).collect::<Vec<_>>().join("\n")
    };
    assert_ne!(json("s1"), json("s2"), "the seed moves the random spawns");
    let o = compare(&["--controllers", "fuzzy", "--quiet", "--seed", "1"], "s1b");
    assert_eq!(o.status.code(), Some(0));
    assert_eq!(json("s1"), json("s1b"));
    // Without a goal force nothing moves, yet they are parked at their goals: make one
    // swarm's goal far away so a run fails, and --strict says so.
    let text = std::fs::read_to_string(&scene)
        .unwrap()
        .replace("goal: (900.0, 900.0)", "goal: (300.0, 900.0)");
    std::fs::write(&scene, text).unwrap();
    let o = compare(&["--controllers", "fuzzy", "--strict"], "s3");
    assert_eq!(o.status.code(), Some(1), "{}", String::from_utf8_lossy(&o.stdout));
    assert!(String::from_utf8_lossy(&o.stdout).contains("not passed"));
    assert!(out.join("s3/compare.json").exists(), "the comparison is written all the same");
}

/// docs/ablation.md is what `compare --profiles` makes: the rows of two of the paper's
/// scenarios (three swarms; four swarms) are made again and must be in it line for line, so
/// the table's verdicts (paper, crate, each departure alone) cannot go stale.
#[test]
fn the_docs_ablation_table_is_what_compare_profiles_makes() {
    let out = std::env::temp_dir().join(format!("fuzzy-swarm-ablation-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let o = support::fuzzy_swarm()
        .args(["compare", "--profiles", "--quiet", "--out"])
        .arg(out.join("abl"))
        .args([support::repo("scenes/three_swarms.ron"), support::repo("scenes/swarms_4.ron")])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    let made = std::fs::read_to_string(out.join("abl/compare.md")).unwrap();
    let docs = std::fs::read_to_string(support::repo("docs/ablation.md")).unwrap();
    let rows: Vec<&str> = made.lines().skip(2).collect();
    assert_eq!(rows.len(), 2 * fuzzy_swarm_cli::ablation::models().len());
    for row in &rows {
        assert!(
            docs.lines().any(|line| line == *row),
            "docs/ablation.md is stale (regenerate it with the command it gives): {row}"
        );
    }
    // The paper's law and the crate's do differ on the paper's scenarios.
    let verdict = |model: &str| {
        let prefix = format!("| three_swarms | {model} |");
        rows.iter().find(|r| r.starts_with(&prefix)).map(|r| r.split('|').nth(3).unwrap().trim())
    };
    assert_eq!(verdict("crate"), Some("yes"));
    assert_eq!(verdict("paper"), Some("no"));
}

/// `compare --set` changes a field of every scene for that comparison (here the duration, too
/// short to arrive in); a path that names no field is refused before anything runs.
#[test]
fn compare_takes_set_for_every_scene() {
    let out = std::env::temp_dir().join(format!("fuzzy-swarm-compare-set-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let compare = |set: &str| {
        support::fuzzy_swarm()
            .args(["compare", "--controllers", "fuzzy", "--quiet", "--set", set, "--out"])
            .arg(out.join("cmp"))
            .arg(support::repo("scenes/two_swarms_head_on.ron"))
            .output()
            .unwrap()
    };
    let o = compare("time.duration=2.0");
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("cmp/compare.json")).unwrap())
            .unwrap();
    let row = &json[0];
    assert_eq!(row["passed"], false, "2 s is too short to arrive: {row}");
    assert!(row["arrived_at"].as_array().unwrap().iter().all(|a| a.is_null()), "{row}");
    let o = compare("time.nope=2.0");
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("nope"), "{o:?}");
}
