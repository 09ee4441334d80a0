//! The tuned defaults hold on scenes nobody tuned them for: seeded rings of 2 to 8 swarms
//! of 5 to 30 robots with radii 6 to 12, swarms of different sizes crossing through the
//! centre to the opposite side. Only `name` and `swarms` are given, as most users write.

use bevy_fuzzy_swarm::report::{RunOptions, run_scene};
use bevy_fuzzy_swarm::scene::SwarmScene;

/// A small deterministic generator (the test must not depend on a rand crate's stream).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: usize, hi: usize) -> usize {
        lo + (self.next() * (hi - lo + 1) as f64) as usize % (hi - lo + 1)
    }
}

/// A ring scene. Swarm sizes are drawn until the goals (on the ring, opposite the starts)
/// leave room for the swarms to park side by side: neighbouring goals at least two swarm
/// radii plus the default safe distance apart. Closer goals than that cannot all be reached
/// without the parked swarms avoiding each other, whatever the tuning.
fn ring_scene(seed: u64) -> String {
    let mut rng = Lcg(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1);
    let swarms = rng.range(2, 8);
    let ring = 400.0f64;
    let room = 2.0 * std::f64::consts::PI * ring / swarms as f64;
    let mut text = format!("(name: \"ring-{seed}\", time: (duration: 200.0), swarms: [");
    for i in 0..swarms {
        let radius = [6.0, 8.0, 10.0, 12.0][rng.range(0, 3)];
        // Settled formations are about σ*·√N/2 = 2.5 r √N across the centre.
        let max_n =
            (((room - 100.0 - 2.0 * radius) / (5.0 * radius)).powi(2) as usize).clamp(5, 30);
        let n = rng.range(5, max_n);
        let a = 2.0 * std::f64::consts::PI * i as f64 / swarms as f64;
        let (cx, cy) = (600.0 + ring * a.cos(), 600.0 + ring * a.sin());
        let (gx, gy) = (600.0 - ring * a.cos(), 600.0 - ring * a.sin());
        let spawn = if rng.range(0, 1) == 0 {
            format!("Grid(center: ({cx:.1}, {cy:.1}), spacing: {:.1})", 5.0 * radius)
        } else {
            format!(
                "Disc(center: ({cx:.1}, {cy:.1}), radius: {:.1})",
                2.5 * radius * (n as f64).sqrt()
            )
        };
        text += &format!(
            "(name: \"s{i}\", robots: {n}, spawn: {spawn}, goal: ({gx:.1}, {gy:.1}), robot: (radius: {radius})),"
        );
    }
    text + "])"
}

fn check(seed: u64) {
    let text = ring_scene(seed);
    let scene = SwarmScene::parse(&text, format!("ring-{seed}.ron"))
        .unwrap_or_else(|e| panic!("{e}\n{text}"));
    let run = run_scene(&scene, &RunOptions::default());
    let v = &run.report.verdict;
    assert!(v.passed, "{text}\n{v:?}\n{:#?}", run.report.swarms);
    let radius = scene.swarms.iter().map(|s| s.robot.radius).fold(0.0, f32::max);
    let clearance = run.report.min_clearance.as_ref().map_or(f32::INFINITY, |c| c.value);
    assert!(clearance >= radius, "{text}\nclearance {clearance}");
}

#[test]
fn ring_scene_1() {
    check(1);
}

#[test]
fn ring_scene_2() {
    check(2);
}

#[test]
fn ring_scene_3() {
    check(3);
}

#[test]
fn ring_scene_4() {
    check(4);
}

#[test]
fn ring_scene_5() {
    check(5);
}

/// The robot radii generated scenes use, read from their `robot: (radius: R)` fields.
fn radii_of(scenes: &[String]) -> std::collections::BTreeSet<String> {
    scenes
        .iter()
        .flat_map(|s| {
            s.split("robot: (radius: ").skip(1).map(|r| r[..r.find(')').unwrap()].to_string())
        })
        .collect()
}

#[test]
fn ring_scenes_cover_the_range() {
    let scenes: Vec<String> = (1..=5).map(ring_scene).collect();
    let counts: Vec<usize> = scenes.iter().map(|s| s.matches("(name: \"s").count()).collect();
    assert!(counts.iter().any(|&c| c >= 5) && counts.iter().any(|&c| c <= 3), "{counts:?}");
    let radii = radii_of(&scenes);
    assert!(radii.contains("12") && radii.contains("6"), "radii {radii:?}");
}

/// Swarms of very different sizes crossing one field: three or four swarms of 1 to 300
/// robots (drawn log-uniformly), radii 5 to 12, on a ring of radius 1,100, each to the
/// opposite side. None of these layouts was used to choose the defaults.
fn sizes_scene(seed: u64) -> String {
    let mut rng = Lcg(seed.wrapping_mul(0xD1B5_4A32_D192_ED03) | 1);
    let swarms = rng.range(3, 4);
    let (ring, centre) = (1100.0f64, 1600.0f64);
    let turn = rng.next() * std::f64::consts::TAU;
    let mut text = format!(
        "(name: \"sizes-{seed}\", world: (size: (3200.0, 3200.0)), time: (duration: 240.0), swarms: ["
    );
    for i in 0..swarms {
        let radius = [5.0, 6.0, 8.0, 10.0, 12.0][rng.range(0, 4)];
        let n = (300f64.powf(rng.next()).round() as usize).clamp(1, 300);
        let a = turn + std::f64::consts::TAU * i as f64 / swarms as f64;
        let (cx, cy) = (centre + ring * a.cos(), centre + ring * a.sin());
        let (gx, gy) = (centre - ring * a.cos(), centre - ring * a.sin());
        let spacing = 5.0 * radius;
        text += &format!(
            "(name: \"s{i}\", robots: {n}, spawn: Grid(center: ({cx:.1}, {cy:.1}), spacing: {spacing:.1}), goal: ({gx:.1}, {gy:.1}), robot: (radius: {radius})),"
        );
    }
    text + "])"
}

/// One large swarm (600 to 1,000 robots, radius 5 to 10, a grid or a disc) crossing an open
/// field diagonally.
fn large_swarm_scene(seed: u64) -> String {
    let mut rng = Lcg(seed.wrapping_mul(0x94D0_49BB_1331_11EB) | 1);
    let n = rng.range(600, 1000);
    let radius = [5.0, 6.0, 8.0, 10.0][rng.range(0, 3)];
    // Odd seeds spawn a grid, even ones a disc.
    let spawn = if seed % 2 == 1 {
        format!("Grid(center: (800.0, 800.0), spacing: {:.1})", 5.0 * radius)
    } else {
        format!("Disc(center: (800.0, 800.0), radius: {:.1})", 2.7 * radius * (n as f64).sqrt())
    };
    format!(
        "(name: \"large-{seed}\", world: (size: (2800.0, 2800.0)), time: (duration: 120.0), \
         swarms: [(name: \"big\", robots: {n}, spawn: {spawn}, goal: (1900.0, 1900.0), robot: (radius: {radius}))])"
    )
}

/// Every swarm arrives and there is no contact of any kind.
fn check_strict(text: &str) {
    let scene = SwarmScene::parse(text, "untuned.ron").unwrap_or_else(|e| panic!("{e}\n{text}"));
    let run = run_scene(&scene, &RunOptions::default());
    let v = &run.report.verdict;
    assert!(v.passed, "{text}\n{v:?}\n{:#?}", run.report.swarms);
}

#[test]
fn swarms_of_1_to_300_robots_cross_without_contact() {
    for seed in 1..=3 {
        check_strict(&sizes_scene(seed));
    }
}

#[test]
fn large_swarms_cross_a_field_without_contact() {
    for seed in 1..=2 {
        check_strict(&large_swarm_scene(seed));
    }
}

#[test]
fn size_scenes_cover_the_range() {
    let sizes: Vec<usize> = (1..=3)
        .flat_map(|seed| {
            let text = sizes_scene(seed);
            text.split("robots: ")
                .skip(1)
                .map(|r| r[..r.find(',').unwrap()].parse().unwrap())
                .collect::<Vec<usize>>()
        })
        .collect();
    assert!(sizes.iter().any(|&n| n <= 5) && sizes.iter().any(|&n| n >= 100), "{sizes:?}");
    eprintln!("{sizes:?}");
}

/// Two to four swarms of 4 to 16 robots crossing a field strewn with four to seven
/// obstacles (circles of radius 40 to 110 and rotated rectangles) placed at random away from
/// the starts and goals. None of these layouts was used to choose the defaults.
fn obstacle_field_scene(seed: u64) -> String {
    let mut rng = Lcg(seed.wrapping_mul(0xA076_1D64_78BD_642F) | 1);
    let swarms = rng.range(2, 4);
    let (ring, centre) = (450.0f64, 600.0f64);
    let turn = rng.next() * std::f64::consts::TAU;
    let mut ends = Vec::new();
    let mut text = format!("(name: \"field-{seed}\", time: (duration: 200.0), swarms: [");
    for i in 0..swarms {
        let n = rng.range(4, 16);
        let a = turn + std::f64::consts::TAU * i as f64 / swarms as f64;
        let (cx, cy) = (centre + ring * a.cos(), centre + ring * a.sin());
        let (gx, gy) = (centre - ring * a.cos(), centre - ring * a.sin());
        ends.extend([(cx, cy), (gx, gy)]);
        text += &format!(
            "(name: \"s{i}\", robots: {n}, spawn: Grid(center: ({cx:.1}, {cy:.1}), spacing: 40.0), goal: ({gx:.1}, {gy:.1})),"
        );
    }
    text += "], obstacles: [";
    let (mut placed, mut tries) = (Vec::new(), 0);
    let count = rng.range(4, 7);
    while placed.len() < count && tries < 1000 {
        tries += 1;
        let (x, y) = (250.0 + 700.0 * rng.next(), 250.0 + 700.0 * rng.next());
        let size = 40.0 + 70.0 * rng.next();
        // Room for a swarm to park at its goal and leave its start, and between obstacles.
        let clear = |&(ex, ey): &(f64, f64), room: f64| (x - ex).hypot(y - ey) > size + room;
        if !ends.iter().all(|e| clear(e, 200.0))
            || !placed.iter().all(|&(px, py, ps)| clear(&(px, py), ps + 90.0))
        {
            continue;
        }
        placed.push((x, y, size));
        text += &if rng.range(0, 1) == 0 {
            format!("Circle(center: ({x:.1}, {y:.1}), radius: {size:.1}),")
        } else {
            let angle = 180.0 * rng.next();
            format!(
                "Rect(center: ({x:.1}, {y:.1}), size: ({:.1}, {:.1}), angle: {angle:.1}),",
                2.0 * size,
                size
            )
        };
    }
    text + "])"
}

/// RVO2's Blocks with other numbers: three or four groups of 9 to 25 robots swapping
/// corners round four blocks of 80 to 160 with corridors 60 to 120 wide.
fn blocks_scene(seed: u64) -> String {
    let mut rng = Lcg(seed.wrapping_mul(0xE703_7ED1_A0B4_28DB) | 1);
    let side = rng.range(3, 5);
    let block = 80.0 + 80.0 * rng.next();
    let corridor = 60.0 + 60.0 * rng.next();
    let offset = (block + corridor) / 2.0;
    let groups = rng.range(3, 4);
    let mut text = format!("(name: \"blocks-{seed}\", time: (duration: 220.0), swarms: [");
    for (k, (sx, sy)) in
        [(1.0, 1.0), (-1.0, 1.0), (1.0, -1.0), (-1.0, -1.0)].into_iter().take(groups).enumerate()
    {
        let (cx, cy) = (600.0 + sx * 330.0, 600.0 + sy * 330.0);
        let (gx, gy) = (600.0 - sx * 330.0, 600.0 - sy * 330.0);
        text += &format!(
            "(name: \"g{k}\", robots: {}, spawn: Grid(center: ({cx:.1}, {cy:.1}), spacing: 40.0), goal: ({gx:.1}, {gy:.1})),",
            side * side
        );
    }
    text += "], obstacles: [";
    for (sx, sy) in [(1.0, 1.0), (-1.0, 1.0), (1.0, -1.0), (-1.0, -1.0)] {
        let (x, y) = (600.0 + sx * offset, 600.0 + sy * offset);
        text += &format!("Rect(center: ({x:.1}, {y:.1}), size: ({block:.1}, {block:.1})),");
    }
    text + "])"
}

/// A warehouse with other numbers: three to five rows of shelves in two blocks, aisles 110
/// to 170 wide, and three swarms: along an aisle, up the cross-aisle, and diagonally.
fn warehouse_scene(seed: u64) -> String {
    let mut rng = Lcg(seed.wrapping_mul(0x8EBC_6AF0_9C88_C6E3) | 1);
    let rows = rng.range(3, 5);
    let aisle = 110.0 + 60.0 * rng.next();
    let pitch = aisle + 40.0;
    let first = 600.0 - pitch * (rows - 1) as f64 / 2.0;
    let lane = first + pitch / 2.0;
    let top = first + pitch * (rows - 1) as f64;
    let mut text = format!(
        "(name: \"warehouse-{seed}\", world: (size: (1600.0, 1200.0)), time: (duration: 220.0), swarms: [\
         (name: \"aisle\", robots: {}, spawn: Grid(center: (1450.0, {lane:.1}), spacing: 40.0), goal: (150.0, {lane:.1})),\
         (name: \"cross\", robots: 4, spawn: Grid(center: (800.0, 1080.0), spacing: 40.0), goal: (800.0, 120.0)),\
         (name: \"diagonal\", robots: {}, spawn: Grid(center: (150.0, 120.0), spacing: 40.0), goal: (1450.0, 1080.0)),\
         ], obstacles: [",
        rng.range(4, 8),
        rng.range(4, 9),
    );
    for r in 0..rows {
        let y = first + pitch * r as f64;
        for x in [550.0, 1050.0] {
            text += &format!("Rect(center: ({x:.1}, {y:.1}), size: (400.0, 40.0)),");
        }
    }
    assert!(top + 20.0 < 1080.0 - 60.0, "the shelves leave room at the top");
    text + "])"
}

#[test]
fn swarms_cross_obstacle_fields_without_contact() {
    for seed in 1..=4 {
        check_strict(&obstacle_field_scene(seed));
    }
}

#[test]
fn blocks_of_other_sizes_are_passed_without_contact() {
    for seed in 1..=3 {
        check_strict(&blocks_scene(seed));
    }
}

#[test]
fn other_warehouses_are_crossed_without_contact() {
    for seed in 1..=3 {
        check_strict(&warehouse_scene(seed));
    }
}

#[test]
fn obstacle_scenes_cover_the_range() {
    let fields: Vec<String> = (1..=4).map(obstacle_field_scene).collect();
    let obstacles: Vec<usize> =
        fields.iter().map(|t| t.matches("Circle(").count() + t.matches("Rect(").count()).collect();
    assert!(obstacles.iter().all(|&n| n >= 4), "{obstacles:?}");
    assert!(
        fields.iter().any(|t| t.contains("Circle(")) && fields.iter().any(|t| t.contains("Rect("))
    );
}

/// Three to five swarms of 4 to 20 robots (lines up to 10), each holding a formation of a
/// kind, angle and size drawn at random, crossing a ring to the opposite side.
fn formation_scene(seed: u64) -> String {
    let mut rng = Lcg(seed.wrapping_mul(0xBF58_476D_1CE4_E5B9) | 1);
    let swarms = rng.range(3, 5);
    let turn = rng.next() * std::f64::consts::TAU;
    let mut text = format!("(name: \"formations-{seed}\", time: (duration: 200.0), swarms: [");
    for i in 0..swarms {
        let kind = rng.range(0, 4);
        // A line longer than ten would not fit between a goal and the world's edge.
        let n = rng.range(4, if kind == 1 { 10 } else { 20 });
        let formation = match kind {
            0 => "Ring".to_string(),
            1 => format!("Line(angle: {:.0})", 180.0 * rng.next()),
            2 => format!("Wedge(angle: {:.0})", 30.0 + 90.0 * rng.next()),
            3 => "Lattice".to_string(),
            _ => {
                let points: Vec<String> = (0..n)
                    .map(|k| {
                        format!("({}.0, {:.1})", k % 5, (k / 5) as f64 * 1.5 + 0.3 * rng.next())
                    })
                    .collect();
                format!("Points([{}])", points.join(", "))
            }
        };
        let a = turn + std::f64::consts::TAU * i as f64 / swarms as f64;
        let (cx, cy) = (600.0 + 420.0 * a.cos(), 600.0 + 420.0 * a.sin());
        let (gx, gy) = (600.0 - 420.0 * a.cos(), 600.0 - 420.0 * a.sin());
        text += &format!(
            "(name: \"s{i}\", robots: {n}, spawn: Disc(center: ({cx:.1}, {cy:.1}), radius: {:.1}), goal: ({gx:.1}, {gy:.1}), formation: {formation}),",
            22.0 * (n as f64).sqrt()
        );
    }
    text + "])"
}

#[test]
fn formations_of_every_kind_cross_and_end_in_shape() {
    for seed in 1..=4 {
        let text = formation_scene(seed);
        let scene =
            SwarmScene::parse(&text, "untuned.ron").unwrap_or_else(|e| panic!("{e}\n{text}"));
        let run = run_scene(&scene, &RunOptions::default());
        let v = &run.report.verdict;
        assert!(v.passed, "{text}\n{v:?}\n{:#?}", run.report.swarms);
        for s in &run.report.swarms {
            let e = s.final_shape_error.unwrap();
            assert!(e <= 0.1, "{text}\n{}: shape error {e}", s.name);
        }
    }
}

#[test]
fn formation_scenes_cover_every_kind() {
    let all: String = (1..=4).map(formation_scene).collect();
    for kind in ["Ring", "Line(", "Wedge(", "Lattice", "Points("] {
        assert!(all.contains(kind), "no {kind} in {all}");
    }
}

/// `n` one-robot swarms (RVO2's Circle at other sizes): radius 4 to 10, evenly on a circle
/// whose circumference leaves 3 to 5 radii between neighbours, each bound for the antipode.
fn circle_of_agents_scene(seed: u64) -> String {
    let mut rng = Lcg(seed.wrapping_mul(0x2545_F491_4F6C_DD1D) | 1);
    let n = rng.range(30, 160);
    let radius = rng.range(4, 10) as f64;
    let spacing = radius * rng.range(3, 5) as f64;
    let ring = (n as f64 * spacing / std::f64::consts::TAU).max(200.0);
    let size = 2.0 * ring + 200.0;
    let c = size / 2.0;
    let mut text = format!(
        "(name: \"agents-{seed}\", world: (size: ({size:.1}, {size:.1})), time: (duration: 300.0), \
         robot: (radius: {radius}), swarms: ["
    );
    for i in 0..n {
        let a = std::f64::consts::TAU * i as f64 / n as f64;
        let (x, y) = (c + ring * a.cos(), c + ring * a.sin());
        text += &format!(
            "(name: \"a{i}\", robots: 1, spawn: Points([({x:.2}, {y:.2})]), goal: ({:.2}, {:.2})),",
            2.0 * c - x,
            2.0 * c - y
        );
    }
    text + "])"
}

/// The fuzzy controller's per-pair safe distance (chosen on `scenes/rvo2/circle.ron`, 250
/// robots of radius 6 three and a third radii apart) on circles of other sizes, radii and
/// spacings: every one-robot swarm gets home and nothing touches.
#[test]
fn circles_of_one_robot_swarms_swap_without_contact() {
    for seed in 1..=4 {
        check_strict(&circle_of_agents_scene(seed));
    }
}

#[test]
fn circle_scenes_cover_the_range() {
    let scenes: Vec<String> = (1..=4).map(circle_of_agents_scene).collect();
    let counts: Vec<usize> = scenes.iter().map(|s| s.matches("robots: 1,").count()).collect();
    assert!(counts.iter().any(|&n| n >= 100) && counts.iter().any(|&n| n < 100), "{counts:?}");
    let radii = radii_of(&scenes);
    assert!(radii.len() >= 2, "{radii:?}");
}

/// The ORCA baseline's defaults (its radius margin was chosen on RVO2's Circle, the 16
/// swarms of 8 and Blocks) on generated scenes: no contact of any kind, and every swarm
/// arrives but the one measured not to (ring 1's swarm of 23 parks 64 units short: ORCA
/// alone has no rule that lets a parked crowd make room), so a change either way shows.
#[cfg(feature = "orca")]
#[test]
fn orca_touches_nothing_on_untuned_scenes() {
    let orca = bevy_fuzzy_swarm::report::parse_controller("orca").unwrap();
    let scenes: Vec<String> = (1..=3)
        .map(ring_scene)
        .chain((1..=3).map(circle_of_agents_scene))
        .chain((1..=2).map(obstacle_field_scene))
        .chain((1..=2).map(blocks_scene))
        .chain((1..=2).map(warehouse_scene))
        .collect();
    for text in &scenes {
        let scene =
            SwarmScene::parse(text, "untuned.ron").unwrap_or_else(|e| panic!("{e}\n{text}"));
        let options = RunOptions { controller: Some(orca), ..RunOptions::default() };
        let run = run_scene(&scene, &options);
        let v = &run.report.verdict;
        let stalled: Vec<_> = run.report.swarms.iter().filter(|s| s.arrived_at.is_none()).collect();
        let stalled: Vec<_> =
            stalled.iter().map(|s| (&s.name, s.robots, s.final_goal_distance)).collect();
        eprintln!(
            "{}: {} robots, not arrived {stalled:?}",
            scene.name,
            scene.swarms.iter().map(|s| s.positions.len()).sum::<usize>()
        );
        let contacts =
            v.inter_swarm_contacts + v.intra_swarm_contacts + v.obstacle_contacts + v.wall_contacts;
        assert_eq!(contacts, 0, "{}: {v:?}", scene.name);
        let short: Vec<&str> = stalled.iter().map(|s| s.0.as_str()).collect();
        let expected: &[&str] = if scene.name == "ring-1" { &["s0"] } else { &[] };
        assert_eq!(short, expected, "{}: swarms that did not arrive", scene.name);
    }
}
