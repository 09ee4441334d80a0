//! The tuned defaults hold on scenes nobody tuned them for: seeded rings of 2 to 8 swarms
//! of 5 to 30 robots with radii 6 to 12, swarms of different sizes crossing through the
//! centre to the opposite side. Only `name` and `swarms` are given, as most users write.

use bevy_fuzzy_swarm::report::{RunOptions, run_scene};
use bevy_fuzzy_swarm::scene::Scene;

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
    let scene =
        Scene::parse(&text, format!("ring-{seed}.ron")).unwrap_or_else(|e| panic!("{e}\n{text}"));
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

#[test]
fn ring_scenes_cover_the_range() {
    let scenes: Vec<String> = (1..=5).map(ring_scene).collect();
    let counts: Vec<usize> = scenes.iter().map(|s| s.matches("(name: \"s").count()).collect();
    assert!(counts.iter().any(|&c| c >= 5) && counts.iter().any(|&c| c <= 3), "{counts:?}");
    // The robot radii the scenes use, read from their `robot: (radius: R)` fields.
    let radii: std::collections::BTreeSet<String> = scenes
        .iter()
        .flat_map(|s| {
            s.split("robot: (radius: ").skip(1).map(|r| r[..r.find(')').unwrap()].to_string())
        })
        .collect();
    assert!(radii.contains("12") && radii.contains("6"), "radii {radii:?}");
}
