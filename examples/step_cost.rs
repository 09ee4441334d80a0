//! The cost of one step, for side-by-side comparisons between commits: the 100 × 100 ring
//! of the benchmarks or the paper scene, 20 steps of warm-up, then the mean of 300 (3,000).
//!
//! `cargo run --release --example step_cost -- ring` (or `-- paper`).
use bevy::prelude::*;
use bevy_fuzzy_swarm::harness::headless_app;
use bevy_fuzzy_swarm::plugin::FuzzySwarmPlugin;
use bevy_fuzzy_swarm::scene::{Scene, spawn_scene};
use std::time::Instant;

fn ring_scene(swarms: usize, per: usize) -> Scene {
    let side = (per as f32).sqrt().ceil();
    let ring = (swarms as f32 * side * 30.0 * 1.6 / std::f32::consts::TAU).max(side * 30.0) + 100.0;
    let size = 2.0 * ring + side * 30.0 + 200.0;
    let mut text = format!(
        "(name: \"ring\", world: (size: ({size}, {size})), robot: (radius: 5.0), \
         controllers: (internal: (desired_distance: 30.0)), swarms: ["
    );
    for i in 0..swarms {
        let a = Vec2::from_angle(i as f32 * std::f32::consts::TAU / swarms as f32);
        let (c, g) = (Vec2::splat(size / 2.0) + a * ring, Vec2::splat(size / 2.0) - a * ring);
        text += &format!(
            "(name: \"s{i}\", robots: {per}, spawn: Grid(center: ({}, {}), spacing: 30.0), goal: ({}, {})),",
            c.x, c.y, g.x, g.y
        );
    }
    Scene::parse_with_limit(&(text + "])"), "ring.ron", 100_000).unwrap()
}

fn main() {
    let which = std::env::args().nth(1).unwrap_or_default();
    let scene = if which == "paper" {
        Scene::load("scenes/three_swarms.ron").unwrap()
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
