//! Cluttered scenes nobody tuned for (tests/clutter/mod.rs): every swarm arrives whole (no
//! robot left behind), nothing touches, formations end in shape. The seeds the controller
//! was developed on (`TUNED`) are kept apart from the ones checked here.

mod clutter;

use bevy_fuzzy_swarm::plugin::RoutingSettings;
use bevy_fuzzy_swarm::report::{Report, RunOptions, parse_controller, run_scene};
use bevy_fuzzy_swarm::scene::SwarmScene;
use clutter::Family;

/// Seeds looked at while the per-robot navigation was written; the checks use others.
const TUNED: std::ops::Range<u64> = 100..104;

/// Whether a run passed: every swarm arrived, no contact of any kind, no robot left behind,
/// and every swarm with a formation ends within 0.1 of it (if not, why).
fn verdict(scene: &SwarmScene, report: &Report) -> Result<(), String> {
    let v = &report.verdict;
    let mut why = Vec::new();
    if !v.all_arrived {
        why.push("not every swarm arrived".to_string());
    }
    let contacts =
        v.inter_swarm_contacts + v.intra_swarm_contacts + v.obstacle_contacts + v.wall_contacts;
    if contacts > 0 {
        why.push(format!("{contacts} contacts"));
    }
    for (spec, s) in scene.swarms.iter().zip(&report.swarms) {
        if !s.left_behind.is_empty() {
            let names: Vec<_> = s.left_behind.iter().map(|r| r.robot.as_str()).collect();
            why.push(format!("{} left behind {names:?} (stall {:.0} s)", s.name, s.max_stall));
        }
        if let Some(e) = s.final_shape_error.filter(|&e| spec.formation.is_some() && e > 0.1) {
            why.push(format!("{} ends with shape error {e:.2}", s.name));
        }
    }
    if why.is_empty() { Ok(()) } else { Err(why.join("; ")) }
}

fn run(family: Family, seed: u64, controller: Option<&str>) -> Result<(), String> {
    run_with(family, seed, controller, RoutingSettings::default())
}

/// The crate's routing with the robots' own ways off (swarm routes only).
fn swarm_routes_only() -> RoutingSettings {
    RoutingSettings { per_robot: false, ..RoutingSettings::default() }
}

fn run_with(
    family: Family,
    seed: u64,
    controller: Option<&str>,
    routing: RoutingSettings,
) -> Result<(), String> {
    let text = family.scene(seed);
    let scene = SwarmScene::parse(&text, format!("{family:?}-{seed}.ron"))
        .unwrap_or_else(|e| panic!("{e}\n{text}"));
    let options = RunOptions {
        controller: controller.map(|c| parse_controller(c).unwrap()),
        routing: Some(routing),
        ..RunOptions::default()
    };
    verdict(&scene, &run_scene(&scene, &options).report)
}

/// The table the docs give (fuzzy against ORCA per family): `CLUTTER_SEEDS=1..9 cargo test
/// --test clutter_scenes clutter_table -- --ignored --nocapture` (`CLUTTER_FAMILIES=Corridor,..`
/// for some families only).
#[test]
#[ignore = "a measurement: prints the pass table over many seeds"]
fn clutter_table() {
    let seeds: Vec<u64> = std::env::var("CLUTTER_SEEDS")
        .ok()
        .map(|s| {
            let (a, b) = s.split_once("..").unwrap();
            (a.parse().unwrap()..b.parse().unwrap()).collect()
        })
        .unwrap_or_else(|| (1..9).collect());
    let no_stall_replan = RoutingSettings { replan_on_stall: false, ..RoutingSettings::default() };
    let runs: [(&str, Option<&str>, RoutingSettings); 4] = [
        ("fuzzy", None, RoutingSettings::default()),
        ("fuzzy, swarm routes only", None, swarm_routes_only()),
        ("fuzzy, no replanning on a stall", None, no_stall_replan),
        ("orca", Some("orca"), RoutingSettings::default()),
    ];
    let only = std::env::var("CLUTTER_FAMILIES").ok();
    let wanted =
        |f: &Family| only.as_ref().is_none_or(|o| o.split(',').any(|n| n == format!("{f:?}")));
    for family in Family::ALL.into_iter().filter(wanted) {
        let mut passed = [0; 4];
        for &seed in &seeds {
            for (k, &(name, controller, routing)) in runs.iter().enumerate() {
                match run_with(family, seed, controller, routing) {
                    Ok(()) => passed[k] += 1,
                    Err(why) => eprintln!("{family:?} {seed} {name}: {why}"),
                }
            }
        }
        let n = seeds.len();
        println!(
            "{family:?}: fuzzy {}/{n}, fuzzy with swarm routes only {}/{n}, fuzzy without \
             replanning on a stall {}/{n}, orca {}/{n}",
            passed[0], passed[1], passed[2], passed[3]
        );
    }
}

#[test]
fn generated_scenes_load_and_cover_every_family() {
    for family in Family::ALL {
        for seed in TUNED.chain(1..5) {
            let text = family.scene(seed);
            SwarmScene::parse(&text, "clutter.ron").unwrap_or_else(|e| panic!("{e}\n{text}"));
        }
    }
}

/// Each family's check seeds (not [`TUNED`]) pass under the fuzzy controller with the
/// crate's defaults.
fn family_passes(family: Family) {
    let failed: Vec<String> = (1..=8)
        .filter_map(|seed| run(family, seed, None).err().map(|why| format!("seed {seed}: {why}")))
        .collect();
    assert!(failed.is_empty(), "{family:?}:\n{}", failed.join("\n"));
}

#[test]
fn doorways_one_way_are_crossed_by_every_robot() {
    family_passes(Family::DoorOneWay);
}

#[test]
fn doorways_both_ways_are_crossed_without_deadlock_or_contact() {
    family_passes(Family::DoorBothWays);
}

#[test]
fn formations_pass_a_gap_whole_and_re_form() {
    family_passes(Family::FormationGap);
}

#[test]
fn swarms_cross_obstacle_fields_whole() {
    family_passes(Family::ObstacleField);
}

#[test]
fn swarms_follow_a_corridor_round_its_bend() {
    family_passes(Family::Corridor);
}

#[test]
fn swarms_cross_the_lanes_of_patrolling_obstacles_without_contact() {
    family_passes(Family::MovingObstacles);
}

/// `scenes/clutter/` ships one check scene of each family, as the generator writes it with
/// its description (`CLUTTER_SCENES_UPDATE=1` rewrites them), and each meets the verdict it
/// states: it passes.
#[test]
fn the_shipped_clutter_examples_are_the_generators_and_pass() {
    for family in Family::ALL {
        let file = format!("scenes/clutter/{}.ron", family.file_stem());
        let text = family.scene(EXAMPLE_SEED).replacen(
            ", world:",
            &format!(
                ", description: \"{} Generated by tests/clutter/mod.rs (seed {EXAMPLE_SEED}); expected to pass.\", world:",
                family.description()
            ),
            1,
        );
        if std::env::var_os("CLUTTER_SCENES_UPDATE").is_some() {
            std::fs::create_dir_all("scenes/clutter").unwrap();
            std::fs::write(&file, &text).unwrap();
        }
        assert_eq!(std::fs::read_to_string(&file).unwrap_or_default(), text, "{file}");
        let scene = SwarmScene::load(&file).unwrap();
        verdict(&scene, &run_scene(&scene, &RunOptions::default()).report)
            .unwrap_or_else(|why| panic!("{file}: {why}"));
    }
}

/// The seed of the shipped examples (a check seed).
const EXAMPLE_SEED: u64 = 1;

/// The defect as measured: with swarm routes alone a one-robot swarm pushed down the wall
/// beside the door stops there (its report names it, with a stall of minutes); with
/// per-robot routes every robot crosses.
#[test]
fn swarm_routes_alone_leave_a_robot_at_the_wall_and_per_robot_routes_bring_it_through() {
    let why = run_with(Family::DoorOneWay, 101, None, swarm_routes_only()).unwrap_err();
    assert!(why.contains("left behind [\"r4/0\"]"), "{why}");
    run_with(Family::DoorOneWay, 101, None, RoutingSettings::default()).unwrap();
}

/// Writes the generated scenes to a folder, to run them with the command line:
/// `CLUTTER_DUMP=runs/clutter CLUTTER_SEEDS=1..9 cargo test --test clutter_scenes dump -- --ignored`.
#[test]
#[ignore = "a tool: writes the generated scenes out"]
fn dump() {
    let dir = std::path::PathBuf::from(std::env::var("CLUTTER_DUMP").unwrap());
    std::fs::create_dir_all(&dir).unwrap();
    let seeds = std::env::var("CLUTTER_SEEDS").unwrap_or_else(|_| "1..9".into());
    let (a, b) = seeds.split_once("..").unwrap();
    for family in Family::ALL {
        for seed in a.parse::<u64>().unwrap()..b.parse().unwrap() {
            std::fs::write(dir.join(format!("{family:?}-{seed}.ron")), family.scene(seed)).unwrap();
        }
    }
}
