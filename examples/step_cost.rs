//! The cost of one step, for side-by-side comparisons between commits: the 100 × 100 ring
//! of the benchmarks or the paper scene, 20 steps of warm-up, then the mean of 300 (3,000).
//!
//! `cargo run --release --example step_cost -- ring` (or `-- paper`).
use bevy_fuzzy_swarm::harness::{headless_app, ring_scene};
use bevy_fuzzy_swarm::plugin::FuzzySwarmPlugin;
use bevy_fuzzy_swarm::scene::{SwarmScene, spawn_scene};
use std::time::Instant;

fn main() {
    let which = std::env::args().nth(1).unwrap_or_default();
    let scene = if which == "paper" {
        SwarmScene::load("scenes/three_swarms.ron").unwrap()
    } else {
        ring_scene(100, 100)
    };
    let steps = if which == "paper" { 3000 } else { 300 };
    let mut app = headless_app(scene.time.dt, 1, FuzzySwarmPlugin::default());
    spawn_scene(app.world_mut(), &scene);
    app.finish();
    app.cleanup();
    for _ in 0..20 {
        app.update();
    }
    let t = Instant::now();
    for _ in 0..steps {
        app.update();
    }
    println!("{which}: {:.4} ms/step", t.elapsed().as_secs_f64() * 1e3 / steps as f64);
}
