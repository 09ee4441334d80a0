//! Every scene in `scenes/` runs headless and meets the verdict its description states, and
//! its report and trajectories are the ones checked in (`tests/golden/`): a change that
//! alters a shipped scene's result fails here until its digests are updated on purpose
//! (`GOLDEN_UPDATE=1 cargo test --test scenes`, and the commit says why).

use std::path::Path;

use bevy_fuzzy_swarm::plugin::ContactKind;
use bevy_fuzzy_swarm::report::{Report, RunOptions, run_scene, run_scene_to};
use bevy_fuzzy_swarm::scene::SwarmScene;

fn expected_to_pass(scene: &SwarmScene) -> bool {
    !scene.description.contains("expected NOT to pass")
}

/// The report never contradicts itself: an exact clearance (overall or per swarm) at or
/// below the contact tolerance has an inter-swarm episode of that pair covering its time.
fn assert_report_consistent(scene: &SwarmScene, report: &Report) {
    let radius = scene.swarms.iter().map(|s| s.robot.radius).fold(f32::INFINITY, f32::min);
    let clearances = report
        .min_clearance
        .iter()
        .chain(report.swarms.iter().filter_map(|s| s.min_clearance.as_ref()));
    for c in clearances.filter(|c| c.exact && c.value <= 1e-3 * radius) {
        let pair = c.robots.as_ref().unwrap();
        assert!(
            report.contacts.iter().any(|e| e.kind == ContactKind::Inter
                && ((&e.robot, &e.other) == (&pair[0], &pair[1])
                    || (&e.robot, &e.other) == (&pair[1], &pair[0]))
                && e.start_time <= c.time
                && e.end_time.is_none_or(|t| t > c.time)),
            "{}: clearance {c:?} without its contact",
            scene.name
        );
    }
    for s in &report.swarms {
        // Clearance is between swarms: a scene of one swarm has none.
        assert_eq!(s.min_clearance.is_some(), scene.swarms.len() > 1, "{}", s.name);
        if let (Some(c), Some(overall)) = (&s.min_clearance, &report.min_clearance) {
            assert!(c.value >= overall.value, "{}: a swarm below the overall minimum", s.name);
        }
    }
}

/// FNV-1a over 64 bits: the same digest on every machine and Rust version.
#[derive(Clone, Copy)]
struct Fnv(u64);

impl Fnv {
    fn new() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }
    fn add(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0 ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
        }
    }
}

impl std::io::Write for Fnv {
    fn write(&mut self, bytes: &[u8]) -> std::io::Result<usize> {
        self.add(bytes);
        Ok(bytes.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

/// The report's and the trajectories' digests against `tests/golden/<file>.digest`.
fn assert_golden(file: &str, report: &Report, trajectories: Fnv) {
    // The results, not what produced them (the crate's version, the scene's digest).
    let results = Report { provenance: Default::default(), ..report.clone() };
    let mut digest = Fnv::new();
    digest.add(&serde_json::to_vec_pretty(&results).unwrap());
    let got = format!("report {:016x}\ntrajectories {:016x}\n", digest.0, trajectories.0);
    let path = Path::new("tests/golden").join(format!("{file}.digest"));
    if std::env::var_os("GOLDEN_UPDATE").is_some() {
        std::fs::write(&path, &got).unwrap();
        return;
    }
    let want = std::fs::read_to_string(&path).unwrap_or_default();
    assert_eq!(
        got, want,
        "{file}: its results changed. If on purpose, rerun with GOLDEN_UPDATE=1 and say why in \
         the commit"
    );
}

fn check(file: &str) {
    let scene = SwarmScene::load(Path::new("scenes").join(file)).unwrap();
    let mut trajectories = Fnv::new();
    let run = run_scene_to(&scene, &RunOptions::default(), &mut trajectories).unwrap();
    assert_golden(file, &run.report, trajectories);
    assert_report_consistent(&scene, &run.report);
    let v = &run.report.verdict;
    if expected_to_pass(&scene) {
        assert!(v.passed, "{file}: {v:?}\n{:#?}", run.report.swarms);
        // Margin: the swarms stayed at least a robot radius apart.
        let clearance = run.report.min_clearance.as_ref().map_or(f32::INFINITY, |c| c.value);
        let radius = scene.swarms.iter().map(|s| s.robot.radius).fold(0.0, f32::max);
        assert!(clearance >= radius, "{file}: min clearance {clearance} below a radius");
        // Every robot got where its swarm went.
        for s in &run.report.swarms {
            assert!(s.left_behind.is_empty(), "{file}: {} left {:?} behind", s.name, s.left_behind);
        }
        // Swarms holding a formation end within a tenth of σ* (RMS) of it.
        for (spec, s) in scene.swarms.iter().zip(&run.report.swarms) {
            if spec.formation.is_some() {
                let e = s.final_shape_error.expect("a shape error");
                assert!(e <= 0.1, "{file}: {} ends with shape error {e}", s.name);
            }
        }
    } else {
        assert!(!v.passed, "{file} passed but its description says it must not");
        assert!(v.inter_swarm_contacts > 0, "{file}: {v:?}");
        assert!(run.report.contacts.iter().any(|e| e.kind == ContactKind::Inter));
    }
}

macro_rules! scene_tests {
    ($($name:ident => $file:literal,)*) => {
        $(#[test] fn $name() { check($file); })*

        #[test]
        fn every_scene_file_has_a_test() {
            let mut files: Vec<String> = std::fs::read_dir("scenes").unwrap()
                .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .filter(|f| f.ends_with(".ron"))
                .collect();
            files.sort();
            let mut tested = vec![$($file.to_string()),*];
            tested.sort();
            assert_eq!(files, tested);
            // And each has its digests, and no digest is of a scene that is gone.
            let mut digests: Vec<String> = std::fs::read_dir("tests/golden").unwrap()
                .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .filter_map(|f| f.strip_suffix(".digest").map(str::to_string))
                .collect();
            digests.sort();
            assert_eq!(digests, tested);
        }
    };
}

scene_tests! {
    three_swarms => "three_swarms.ron",
    three_swarms_no_avoidance => "three_swarms_no_avoidance.ron",
    two_swarms_head_on => "two_swarms_head_on.ron",
    four_way_intersection => "four_way_intersection.ron",
    swarms_2 => "swarms_2.ron",
    swarms_4 => "swarms_4.ron",
    swarms_6 => "swarms_6.ron",
    swarms_8 => "swarms_8.ron",
    drone_show => "drone_show.ron",
    circle_16x8 => "circle_16x8.ron",
    sizes_1_to_300 => "sizes_1_to_300.ron",
    thousand_robots => "thousand_robots.ron",
    blocks => "blocks.ron",
    obstacle_on_path => "obstacle_on_path.ron",
    warehouse => "warehouse.ron",
    patrol_waypoints => "patrol_waypoints.ron",
    formations => "formations.ron",
    three_swarms_imported => "three_swarms_imported.ron",
}

/// RVO2's Circle scaled by four as 250 one-robot swarms, the scene the per-pair safe distance
/// was chosen on: under the fuzzy controller every swarm gets home (all by 100 s; the paper's
/// one safe distance for every pair let only 78 arrive in 400 s) and no two robots touch. The margin
/// is a fraction of a radius, not the radius the other scenes keep: 250 robots cross one
/// centre.
#[test]
fn rvo2_circle_passes_under_the_fuzzy_controller() {
    let scene = SwarmScene::load("scenes/rvo2/circle.ron").unwrap();
    let run = run_scene(&scene, &RunOptions { duration: Some(100.0), ..RunOptions::default() });
    assert_report_consistent(&scene, &run.report);
    let v = &run.report.verdict;
    assert!(v.passed, "{v:?}");
    let clearance = run.report.min_clearance.as_ref().unwrap();
    assert!(clearance.exact && clearance.value > 0.1, "{clearance:?}");
    assert_eq!(run.report.contacts.len(), 0);
}

/// `benches/scenes/` holds the benchmarks' crowds of one-robot swarms as scene files (the
/// text `harness::crowd_scene_text` gives; `BENCH_SCENES_UPDATE=1` writes them), valid
/// scenes of one-robot swarms.
#[test]
fn the_benchmark_crowds_on_disk_are_the_benchmarks_own() {
    use bevy_fuzzy_swarm::harness::{Crowd, crowd_scene_text};
    for (crowd, file) in [
        (Crowd::Circle(1000), "crowd_circle_1000"),
        (Crowd::Crossing(4000), "crowd_crossing_4000"),
        (Crowd::Crossing(10_000), "crowd_crossing_10000"),
    ] {
        let path = format!("benches/scenes/{file}.ron");
        let text = crowd_scene_text(crowd);
        if std::env::var_os("BENCH_SCENES_UPDATE").is_some() {
            std::fs::write(&path, &text).unwrap();
        }
        let on_disk = std::fs::read_to_string(&path).unwrap_or_default();
        assert!(on_disk == text, "{path} is not harness::crowd_scene_text({crowd:?})");
        let scene = SwarmScene::load(&path).unwrap();
        let (Crowd::Circle(n) | Crowd::Crossing(n)) = crowd;
        assert_eq!(scene.swarms.len(), n, "{path}");
        assert!(scene.swarms.iter().all(|s| s.positions.len() == 1), "{path}");
    }
}

/// `benches/scenes/` holds the benchmarks' rings as scene files, so that the runner's
/// `--timings` measures the scenes the benchmarks step: the same text `harness::ring_scene`
/// parses, and a valid scene.
#[test]
fn the_benchmark_rings_on_disk_are_the_benchmarks_own() {
    for (swarms, per) in [(100, 100), (10, 1000)] {
        let path = format!("benches/scenes/ring_{swarms}x{per}.ron");
        let on_disk = std::fs::read_to_string(&path).unwrap_or_default();
        let text = bevy_fuzzy_swarm::harness::ring_scene_text(swarms, per);
        assert_eq!(on_disk, text, "{path} is not harness::ring_scene_text({swarms}, {per})");
        let scene = SwarmScene::load(&path).unwrap();
        assert_eq!(scene.swarms.len(), swarms);
        assert!(scene.swarms.iter().all(|s| s.positions.len() == per), "{path}");
    }
}

/// Every scene file this repository ships, recursively.
fn shipped_scene_files() -> Vec<std::path::PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                walk(&path, out);
            } else if path.extension().is_some_and(|e| e == "ron") {
                out.push(path);
            }
        }
    }
    let mut files = Vec::new();
    walk(Path::new("scenes"), &mut files);
    walk(Path::new("benches/scenes"), &mut files);
    files.retain(|f| !f.starts_with("scenes/controllers"));
    files.sort();
    files
}

/// `scene.resolved.ron` ([`SwarmScene::to_ron`]): every shipped scene written with its
/// defaults filled in loads again, from another folder, as the same scene (imported fuzzy
/// systems come back as the tables they compiled to, so that one's run is compared instead).
/// A paper-profile scene with noise, a `Random` spawn and swarms of their own robot and
/// controllers round-trips too.
#[test]
fn every_scene_written_resolved_loads_as_the_same_scene() {
    let elsewhere = std::env::temp_dir().join("fuzzy-swarm-resolved/scene.resolved.ron");
    let mut files = shipped_scene_files();
    assert!(files.len() > 25, "{files:?}");
    let mixed = r#"(name: "mixed", profile: Paper, seed: 7,
        noise: (position: 2.0, velocity: 1.0, actuation: 0.5, start: 3.0),
        controllers: (avoidance: (safe_distance: 90.0)),
        swarms: [
            (name: "a", robots: 9, spawn: Random(center: (200.0, 600.0), radius: 80.0),
             goal: (1000.0, 600.0), formation: Some(Ring)),
            (name: "b", robots: 4, spawn: Grid(center: (1000.0, 300.0), spacing: 40.0),
             goal: (200.0, 300.0), robot: (radius: 12.0, max_speed: 60.0),
             controllers: (goal: (arrival_radius: 30.0, hold_at_goal: true),
                           avoidance: (pair: Scaled(swarm: 1.5)))),
        ])"#;
    std::fs::write(std::env::temp_dir().join("fuzzy-swarm-mixed.ron"), mixed).unwrap();
    files.push(std::env::temp_dir().join("fuzzy-swarm-mixed.ron"));
    for file in &files {
        let scene = SwarmScene::load(file).unwrap();
        let text = scene.to_ron();
        let again = SwarmScene::parse(&text, &elsewhere)
            .unwrap_or_else(|e| panic!("{}: {e}\n{text}", file.display()));
        if file.ends_with("three_swarms_imported.ron") {
            // Tables that came from files compare unequal to the same tables written inline
            // (they keep their source), so the second writing is the one that must repeat.
            let third = SwarmScene::parse(&again.to_ron(), &elsewhere).unwrap();
            assert_eq!(third.to_ron(), again.to_ron(), "{}", file.display());
            let short = RunOptions { duration: Some(3.0), ..RunOptions::default() };
            let bare = |s: &SwarmScene| Report {
                provenance: Default::default(),
                ..run_scene(s, &short).report
            };
            assert_eq!(bare(&again), bare(&scene), "{}", file.display());
        } else {
            assert_eq!(again.to_ron(), text, "{}", file.display());
            assert_eq!(format!("{again:?}"), format!("{scene:?}"), "{}", file.display());
        }
    }
    // A controller with settings of its own (ORCA's, where the feature is built).
    if cfg!(feature = "orca") {
        let text = std::fs::read_to_string("scenes/swarms_4.ron").unwrap();
        let text = text.replacen('(', "(controller: Orca(time_horizon: 3.0), ", 1);
        let scene = SwarmScene::parse(&text, "orca.ron").unwrap();
        let again = SwarmScene::parse(&scene.to_ron(), &elsewhere).unwrap();
        assert_eq!(format!("{again:?}"), format!("{scene:?}"));
    }
    let mixed = SwarmScene::load(files.last().unwrap()).unwrap();
    assert_eq!(mixed.swarms[0].robot.max_speed, f32::INFINITY);
    assert!(mixed.to_ron().contains("Random("), "the layout stays as the file gives it");
}
