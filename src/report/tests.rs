//! The report against an independent reading of the same run: every figure recomputed from
//! `trajectories.csv` (recorded after every step), the verdict from its parts.

use std::collections::BTreeMap;
use std::sync::atomic::AtomicBool;

use bevy::math::Vec2;

use super::{Report, RunOptions, RunOutput, run_scene_to};
use crate::plugin::{ContactKind, Steering};
use crate::scene::SwarmScene;

/// Two swarms of three meet head-on; the fuzzy controller passes, the goal force alone
/// does not. Recorded every step, settled after two seconds.
const MEET: &str = r#"(
    name: "meet",
    seed: 5,
    world: (size: (800.0, 400.0)),
    time: (duration: 60.0, record_every: 1, settle: 2.0),
    swarms: [
        (name: "a", robots: 3, spawn: Random(center: (150.0, 200.0), radius: 45.0), goal: (650.0, 200.0)),
        (name: "b", robots: 3, spawn: Random(center: (650.0, 200.0), radius: 45.0), goal: (150.0, 200.0)),
    ],
)"#;

/// One robot's row: time, position, velocity.
type Row = (f32, Vec2, Vec2);
/// One recorded step: `step[swarm][robot]`.
type Step = Vec<Vec<Row>>;
/// The recorded rows: `rows[step][swarm][robot]`.
type Rows = Vec<Step>;

fn run(scene: &SwarmScene, options: &RunOptions) -> (RunOutput, Rows) {
    let mut csv = Vec::new();
    let out = run_scene_to(scene, options, &mut csv).unwrap();
    let text = String::from_utf8(csv).unwrap();
    let names: Vec<&str> = scene.swarms.iter().map(|s| s.name.as_str()).collect();
    let mut by_time: BTreeMap<u64, Step> = BTreeMap::new();
    for line in text.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let n = |i: usize| f[i].parse::<f32>().unwrap();
        let t = n(0);
        let step = (f64::from(t) / f64::from(scene.time.dt)).round() as u64;
        let swarm = names.iter().position(|&s| s == f[1]).unwrap();
        let robot: usize = f[2].parse().unwrap();
        let row = by_time.entry(step).or_insert_with(|| vec![Vec::new(); names.len()]);
        assert_eq!(row[swarm].len(), robot, "robots in order");
        row[swarm].push((t, Vec2::new(n(3), n(4)), Vec2::new(n(5), n(6))));
    }
    assert_eq!(
        by_time.keys().copied().collect::<Vec<_>>(),
        (0..=out.report.steps).collect::<Vec<_>>()
    );
    (out, by_time.into_values().collect())
}

fn centroid(robots: &[Row]) -> Vec2 {
    robots.iter().map(|r| r.1).sum::<Vec2>() / robots.len() as f32
}

/// RMS over pairs of `(|p_i − p_j| − ref_ij) / desired`, written out again.
fn shape_error(robots: &[Row], reference: &[f32], desired: f32) -> f32 {
    let mut errors = Vec::new();
    for i in 0..robots.len() {
        for j in i + 1..robots.len() {
            let e = (robots[i].1.distance(robots[j].1) - reference[errors.len()]) / desired;
            errors.push(e * e);
        }
    }
    (errors.iter().sum::<f32>() / errors.len() as f32).sqrt()
}

fn pairs(robots: &[Row]) -> Vec<f32> {
    let mut out = Vec::new();
    for i in 0..robots.len() {
        for j in i + 1..robots.len() {
            out.push(robots[i].1.distance(robots[j].1));
        }
    }
    out
}

fn close(a: f32, b: f32, tolerance: f32) -> bool {
    (a - b).abs() <= tolerance * (1.0 + a.abs().max(b.abs()))
}

#[test]
fn each_swarms_figures_are_those_of_its_trajectories() {
    let scene = SwarmScene::parse(MEET, "meet.ron").unwrap();
    let (out, rows) = run(&scene, &RunOptions::default());
    let report = &out.report;
    assert!(!out.interrupted && out.timings.is_none());
    assert_eq!((report.steps, scene.time.dt), (3000, 0.02));
    assert_eq!((report.scene.as_str(), report.seed), ("meet", 5));
    assert!(close(report.simulated_seconds, 60.0, 1e-5), "{}", report.simulated_seconds);
    let settle = (2.0 / scene.time.dt).round() as usize;
    for (s, (spec, swarm)) in scene.swarms.iter().zip(&report.swarms).enumerate() {
        assert_eq!((swarm.name.as_str(), swarm.robots), (spec.name.as_str(), 3));
        let path: Vec<Vec2> = rows.iter().map(|step| centroid(&step[s])).collect();
        let last = *path.last().unwrap();
        assert!(close(swarm.final_goal_distance, last.distance(spec.goal), 1e-4));
        let length: f32 = path.windows(2).map(|w| w[0].distance(w[1])).sum();
        assert!(close(swarm.path_length, length, 1e-4), "{} vs {length}", swarm.path_length);
        let top = rows.iter().flat_map(|step| &step[s]).map(|r| r.2.length()).fold(0.0, f32::max);
        assert!(close(swarm.max_speed, top, 1e-5), "{} vs {top}", swarm.max_speed);
        // Arrival: the first recorded step whose centroid is within the arrival radius.
        let first = path.iter().position(|c| c.distance(spec.goal) <= spec.arrival_radius).unwrap();
        let arrived = swarm.arrived_at.unwrap();
        assert!(close(arrived, first as f32 * scene.time.dt, 1e-4), "{arrived} vs step {first}");
        // The shape against the pair distances when it settled: the largest sampled and
        // the last.
        let reference = pairs(&rows[settle][s]);
        let desired = spec.controllers.internal.desired_distance;
        let errors: Vec<f32> =
            rows[settle..].iter().map(|step| shape_error(&step[s], &reference, desired)).collect();
        let worst = errors.iter().copied().fold(0.0, f32::max);
        assert!(worst > 0.0);
        assert!(
            close(swarm.max_formation_distortion, worst, 1e-3),
            "{} vs {worst}",
            swarm.max_formation_distortion
        );
        let end = swarm.final_shape_error.unwrap();
        assert!(close(end, *errors.last().unwrap(), 1e-3), "{end} vs {errors:?}");
        assert_eq!(swarm.contacts.total(), 0);
    }
    // The smallest inter-swarm gap, brute force over the recorded steps.
    let radius = scene.swarms[0].robot.radius + scene.swarms[1].robot.radius;
    let mut least = (f32::INFINITY, 0, 0, 0);
    for (step, swarms) in rows.iter().enumerate() {
        for (i, a) in swarms[0].iter().enumerate() {
            for (j, b) in swarms[1].iter().enumerate() {
                let gap = a.1.distance(b.1) - radius;
                if gap < least.0 {
                    least = (gap, step, i, j);
                }
            }
        }
    }
    let overall = report.min_clearance.as_ref().unwrap();
    assert!(overall.exact);
    assert!(close(overall.value, least.0, 1e-4), "{} vs {least:?}", overall.value);
    assert!(close(overall.time, least.1 as f32 * scene.time.dt, 1e-4));
    let pair = [format!("a/{}", least.2), format!("b/{}", least.3)];
    let named = overall.robots.clone().unwrap();
    assert!(named == pair || named == [pair[1].clone(), pair[0].clone()], "{named:?}");
    for swarm in &report.swarms {
        assert_eq!(swarm.min_clearance.as_ref().unwrap().value, overall.value);
    }
    // The plots' copies: five snapshots at evenly spaced steps, the state after the last step,
    // a row per robot and recorded step.
    let recording = &out.recording;
    let times: Vec<f32> = recording.snapshots.iter().map(|s| s.0).collect();
    assert_eq!(times, [0.0, 15.0, 30.0, 45.0, 60.0]);
    for (t, positions) in &recording.snapshots {
        let step = &rows[(t / scene.time.dt).round() as usize];
        for (s, swarm) in positions.iter().enumerate() {
            assert_eq!(*swarm, step[s].iter().map(|r| r.1).collect::<Vec<_>>());
        }
    }
    let last = rows.last().unwrap();
    for (s, swarm) in recording.last.iter().enumerate() {
        assert_eq!(*swarm, last[s].iter().map(|r| (r.1, r.2)).collect::<Vec<_>>());
    }
    assert_eq!(recording.rows, 3001 * 6);
    let v = &report.verdict;
    assert!(v.all_arrived && v.passed, "{v:?}");
    assert!(report.contacts.is_empty() && report.non_finite_forces == 0);
}

#[test]
fn contacts_fail_the_run_and_each_episode_is_named_as_the_trajectories_show_it() {
    let scene = SwarmScene::parse(MEET, "meet.ron").unwrap();
    let options = RunOptions { controller: Some(Steering::GoalOnly), ..RunOptions::default() };
    let (out, rows) = run(&scene, &options);
    let report = &out.report;
    let v = &report.verdict;
    assert!(v.inter_swarm_contacts > 0 && !v.passed, "{v:?}");
    let of = |kind: ContactKind| report.contacts.iter().filter(|e| e.kind == kind).count() as u32;
    assert_eq!(v.inter_swarm_contacts, of(ContactKind::Inter));
    assert_eq!(v.intra_swarm_contacts, of(ContactKind::Intra));
    assert_eq!(v.obstacle_contacts, of(ContactKind::Obstacle));
    assert_eq!(v.wall_contacts, of(ContactKind::Wall));
    // An inter-swarm episode counts for both swarms.
    for (s, swarm) in report.swarms.iter().enumerate() {
        let prefix = format!("{}/", scene.swarms[s].name);
        let inter = report
            .contacts
            .iter()
            .filter(|e| e.kind == ContactKind::Inter)
            .filter(|e| e.robot.starts_with(&prefix) || e.other.starts_with(&prefix))
            .count() as u32;
        assert_eq!(swarm.contacts.inter, inter);
    }
    let radius = scene.swarms[0].robot.radius * 2.0;
    let robot = |name: &str| -> (usize, usize) {
        let (swarm, k) = name.split_once('/').unwrap();
        (scene.swarms.iter().position(|s| s.name == swarm).unwrap(), k.parse().unwrap())
    };
    for e in report.contacts.iter().filter(|e| e.kind == ContactKind::Inter) {
        let ((sa, a), (sb, b)) = (robot(&e.robot), robot(&e.other));
        assert_ne!(sa, sb);
        let gap = |step: u64| {
            let swarms = &rows[step as usize];
            swarms[sa][a].1.distance(swarms[sb][b].1) - radius
        };
        assert!(gap(e.start_step) <= 0.01, "{e:?}: gap {} at its start", gap(e.start_step));
        assert!(gap(e.start_step - 1) > 0.0, "{e:?}: touching before its start");
        assert!(close(e.start_time, e.start_step as f32 * scene.time.dt, 1e-4));
        assert!(e.max_penetration >= -gap(e.start_step).min(0.0));
        if let Some(end) = e.end_step {
            assert!(end > e.start_step && gap(end) > 0.0, "{e:?}");
            assert!(close(e.end_time.unwrap(), end as f32 * scene.time.dt, 1e-4));
        }
    }
}

#[test]
fn a_swarm_not_home_fails_the_run_without_any_contact() {
    let scene = SwarmScene::parse(MEET, "meet.ron").unwrap();
    let options = RunOptions { duration: Some(4.0), timings: true, ..RunOptions::default() };
    let (out, _) = run(&scene, &options);
    let v = &out.report.verdict;
    assert!(!v.all_arrived && !v.passed, "{v:?}");
    assert_eq!(
        v.inter_swarm_contacts + v.intra_swarm_contacts + v.obstacle_contacts + v.wall_contacts,
        0
    );
    assert!(out.report.swarms.iter().all(|s| s.arrived_at.is_none()));
    assert_eq!(out.report.steps, 200);
    // Timings: every phase measured, the rest what the wall clock leaves.
    let t = out.timings.unwrap();
    assert_eq!(t.steps, 200);
    let s = &t.sets;
    assert!(s.swarm_forces > 0.0 && s.contacts > 0.0 && s.physics > 0.0 && s.other > 0.0, "{s:?}");
    // The measured sets fit inside the wall clock (a set counted twice would not).
    let measured = s.swarm_forces + s.contacts + s.physics;
    assert!(measured <= t.wall_seconds, "{t:?}");
}

#[test]
fn a_stopped_run_says_so_and_reports_nothing_measured() {
    static STOP: AtomicBool = AtomicBool::new(true);
    let scene = SwarmScene::parse(MEET, "meet.ron").unwrap();
    let mut csv = Vec::new();
    let options = RunOptions { stop: Some(&STOP), ..RunOptions::default() };
    let out = run_scene_to(&scene, &options, &mut csv).unwrap();
    assert!(out.interrupted);
    let report: &Report = &out.report;
    assert!(report.swarms.is_empty() && !report.verdict.passed && report.min_clearance.is_none());
    assert_eq!(report.simulated_seconds, 0.0);
}

#[test]
fn a_formation_is_measured_against_its_template_and_a_plain_swarm_against_its_settled_shape() {
    use crate::plugin::{FormationTemplate, MetricsSettings, SwarmMetrics, SwarmMetricsPlugin};
    let scene = SwarmScene::parse(
        r#"(name: "shapes", world: (size: (900.0, 600.0)), swarms: [
            (name: "ring", robots: 6, spawn: Grid(center: (150.0, 300.0), spacing: 40.0), goal: (750.0, 300.0), formation: Ring),
            (name: "plain", robots: 6, spawn: Grid(center: (750.0, 100.0), spacing: 40.0), goal: (150.0, 100.0)),
        ])"#,
        "shapes.ron",
    )
    .unwrap();
    let mut app =
        crate::harness::headless_app(scene.time.dt, 1, crate::plugin::SwarmPlugins::default());
    app.add_plugins(SwarmMetricsPlugin::default())
        .insert_resource(MetricsSettings { settle: 1.0, sample_every: 1 });
    let swarms = crate::scene::spawn_scene(app.world_mut(), &scene);
    app.finish();
    app.cleanup();
    for _ in 0..60 {
        crate::harness::step_app(&mut app);
    }
    let world = app.world();
    let reference = |e| world.get::<SwarmMetrics>(e).unwrap().reference.clone().unwrap();
    let template = world.get::<FormationTemplate>(swarms[0]).unwrap().pair_distances();
    assert_eq!(reference(swarms[0]), template);
    assert!(world.get::<FormationTemplate>(swarms[1]).is_none());
    // The plain swarm's reference is its shape at the settling step, which is no template's.
    assert_eq!(reference(swarms[1]).len(), 15);
    assert_ne!(reference(swarms[1]), template);
}

#[test]
fn every_recorded_step_and_the_last_are_written() {
    let mut scene = SwarmScene::parse(MEET, "meet.ron").unwrap();
    scene.time.record_every = 7;
    let mut csv = Vec::new();
    let options = RunOptions { duration: Some(4.0), ..RunOptions::default() };
    let out = run_scene_to(&scene, &options, &mut csv).unwrap();
    let text = String::from_utf8(csv).unwrap();
    let mut steps: Vec<u64> = text
        .lines()
        .skip(1)
        .map(|l| (l.split(',').next().unwrap().parse::<f64>().unwrap() / 0.02).round() as u64)
        .collect();
    steps.dedup();
    let mut expected: Vec<u64> = (0..=200).step_by(7).collect();
    expected.push(200);
    assert_eq!(steps, expected);
    assert_eq!(out.recording.rows, 6 * expected.len() as u64);
}

/// A formation's final shape error is measured against its template even when the run ends
/// before the settling time (no settled shape exists then); a plain swarm's is null.
#[test]
fn a_formation_run_shorter_than_the_settling_time_still_has_a_shape_error() {
    let scene = SwarmScene::parse(
        r#"(name: "short", world: (size: (900.0, 600.0)), time: (duration: 1.0, settle: 5.0), swarms: [
            (name: "ring", robots: 6, spawn: Grid(center: (150.0, 300.0), spacing: 40.0), goal: (750.0, 300.0), formation: Ring),
            (name: "plain", robots: 6, spawn: Grid(center: (750.0, 100.0), spacing: 40.0), goal: (150.0, 100.0)),
        ])"#,
        "short.ron",
    )
    .unwrap();
    let out = run_scene_to(&scene, &RunOptions::default(), &mut std::io::sink()).unwrap();
    let e = out.report.swarms[0].final_shape_error.expect("the ring's shape error");
    // A grid is far from a ring after one second.
    assert!(e.is_finite() && e > 0.05, "{e}");
    assert_eq!(out.report.swarms[1].final_shape_error, None);
}
