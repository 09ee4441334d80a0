//! Throughput of every hot path: `cargo bench --bench swarm`.
//!
//! Besides criterion's timings, the step benchmarks print the swarm systems' share of the
//! step and the ratio to a bare Rapier step with the same bodies, measured in the same run;
//! `scaling` prints step time against robot and swarm counts.

use std::hint::black_box;
use std::time::{Duration, Instant};

use bevy::prelude::*;
use bevy_fuzzy_swarm::fuzzy::{ImportedSystem, Peaks};
use bevy_fuzzy_swarm::harness::{
    Crowd, crowd_scene_text, headless_app, headless_physics_app, ring_scene,
};
use bevy_fuzzy_swarm::model::internal_forces;
use bevy_fuzzy_swarm::plugin::{RoutingSettings, StepTimings, SwarmPlugins, SwarmTimingsPlugin};
use bevy_fuzzy_swarm::report::{RunOptions, run_scene};
use bevy_fuzzy_swarm::scene::{SwarmScene, spawn_scene};
use bevy_rapier2d::prelude::*;
use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use nalgebra::Vector2;

fn seven_sets() -> Peaks {
    Peaks::new(
        vec![-32.0, -16.0, -6.0, 0.0, 6.0, 16.0, 32.0],
        vec![-60.0, -30.0, -10.0, 0.0, 4.0, 8.0, 12.0],
    )
    .unwrap()
}

fn fuzzy(c: &mut Criterion) {
    let f = seven_sets();
    let general = f.to_system();
    let inputs: Vec<f32> = (0..1024).map(|k| -40.0 + 80.0 * k as f32 / 1024.0).collect();
    let mut g = c.benchmark_group("fuzzy_eval_7_sets");
    g.throughput(Throughput::Elements(inputs.len() as u64));
    g.bench_function("peaks_fast_path", |b| {
        b.iter(|| inputs.iter().map(|&u| f.eval(black_box(u))).sum::<f32>())
    });
    // Independent evaluations into a slice (no running sum chaining them together).
    let mut out = vec![0.0f32; inputs.len()];
    g.bench_function("peaks_fast_path_into_slice", |b| {
        b.iter(|| {
            for (o, &u) in out.iter_mut().zip(&inputs) {
                *o = f.eval(u);
            }
            black_box(&out);
        })
    });
    g.bench_function("peaks_eval_slice", |b| {
        b.iter(|| {
            f.eval_slice(black_box(&inputs), &mut out);
            black_box(&out);
        })
    });
    let ramps = f.ramps().unwrap();
    g.bench_function("ramps_into_slice", |b| {
        b.iter(|| {
            for (o, &u) in out.iter_mut().zip(&inputs) {
                *o = ramps.eval(u);
            }
            black_box(&out);
        })
    });
    g.bench_function("general_evaluator", |b| {
        b.iter(|| inputs.iter().map(|&u| general.eval(black_box(u))).sum::<f32>())
    });
    g.finish();

    // Imported systems: the compiled table (what the force evaluates each step) against the
    // exact evaluation it replaces.
    let fixtures = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/fuzzy");
    for name in ["mamdani_centroid", "sugeno_wtaver"] {
        let system = ImportedSystem::load(fixtures.join(format!("{name}.fll"))).unwrap();
        let table = system.compile().unwrap().peaks;
        let (lo, hi) = system.input.range;
        let inputs: Vec<f32> =
            (0..1024).map(|k| (lo + (hi - lo) * k as f64 / 1024.0) as f32).collect();
        let mut g = c.benchmark_group(format!("imported_{name}"));
        g.throughput(Throughput::Elements(inputs.len() as u64));
        g.bench_function(format!("table_of_{}_points_into_slice", table.input().len()), |b| {
            b.iter(|| {
                for (o, &u) in out.iter_mut().zip(&inputs) {
                    *o = table.eval(u);
                }
                black_box(&out);
            })
        });
        g.sample_size(10);
        g.bench_function("exact", |b| {
            b.iter(|| inputs.iter().map(|&u| system.eval(black_box(f64::from(u)))).sum::<f64>())
        });
        g.finish();
    }
}

fn internal(c: &mut Criterion) {
    let n = 1000;
    let side = 32;
    let positions: Vec<Vector2<f32>> =
        (0..n).map(|k| Vector2::new((k % side) as f32 * 38.0, (k / side) as f32 * 41.0)).collect();
    let controller = bevy_fuzzy_swarm::defaults::internal();
    let mut out = vec![Vector2::zeros(); n];
    let mut g = c.benchmark_group("internal_force");
    g.throughput(Throughput::Elements((n * (n - 1) / 2) as u64));
    g.bench_function("one_swarm_of_1000_pairs", |b| {
        b.iter(|| internal_forces(black_box(&positions), &controller, &mut out))
    });
    g.finish();
}

fn swarm_app(scene: &SwarmScene) -> App {
    let mut app = headless_app(scene.time.dt, 1, SwarmPlugins::default());
    app.add_plugins(SwarmTimingsPlugin::default());
    spawn_scene(app.world_mut(), scene);
    app.finish();
    app.cleanup();
    app
}

/// The same bodies as `scene`'s robots, with a constant force and no swarm systems.
fn bare_app(scene: &SwarmScene) -> App {
    let mut app = headless_physics_app(scene.time.dt, 1);
    for swarm in &scene.swarms {
        for p in &swarm.positions {
            app.world_mut().spawn((
                RigidBody::Dynamic,
                Collider::ball(swarm.robot.radius),
                ColliderMassProperties::Mass(swarm.robot.mass),
                LockedAxes::ROTATION_LOCKED,
                GravityScale(0.0),
                ActiveEvents::COLLISION_EVENTS,
                Sleeping::disabled(),
                Velocity::default(),
                ExternalForce { force: Vec2::new(10.0, 0.0), torque: 0.0 },
                Transform::from_xyz(p.x, p.y, 0.0),
            ));
        }
    }
    app.finish();
    app.cleanup();
    app
}

fn time_steps(app: &mut App, steps: usize) -> Duration {
    let start = Instant::now();
    for _ in 0..steps {
        app.update();
    }
    start.elapsed()
}

/// Prints one step's cost against bare Rapier's and returns the swarm systems' share of it.
fn report_shares(label: &str, scene: &SwarmScene) -> f64 {
    let mut app = swarm_app(scene);
    let mut bare = bare_app(scene);
    time_steps(&mut app, 20);
    time_steps(&mut bare, 20);
    app.world_mut().insert_resource(StepTimings::default());
    let steps = 100;
    let full = time_steps(&mut app, steps);
    let t = *app.world().resource::<StepTimings>();
    let bare_time = time_steps(&mut bare, steps);
    let per = |d: Duration| d.as_secs_f64() * 1e3 / steps as f64;
    let swarm = t.swarm_forces + t.contacts;
    let share = 100.0 * swarm.as_secs_f64() / full.as_secs_f64();
    println!(
        "{label}: whole step {:.3} ms ({:.0} steps/s), swarm systems {:.3} ms = {:.1} % (forces {:.3}, contacts {:.3}), \
         physics {:.3} ms; bare Rapier step {:.3} ms; ratio {:.2}",
        per(full),
        steps as f64 / full.as_secs_f64(),
        per(swarm),
        share,
        per(t.swarm_forces),
        per(t.contacts),
        per(t.physics),
        per(bare_time),
        full.as_secs_f64() / bare_time.as_secs_f64(),
    );
    share
}

fn full_step(c: &mut Criterion) {
    let mut g = c.benchmark_group("full_step");
    g.sample_size(10).measurement_time(Duration::from_secs(4));
    for (swarms, per) in [(10, 100), (10, 400), (10, 1000), (100, 100), (3, 12)] {
        let scene = ring_scene(swarms, per);
        let label = format!("{swarms}x{per}");
        report_shares(&label, &scene);
        let mut app = swarm_app(&scene);
        g.bench_with_input(BenchmarkId::new("swarm", &label), &(), |b, ()| b.iter(|| app.update()));
        let mut bare = bare_app(&scene);
        g.bench_with_input(BenchmarkId::new("bare_rapier", &label), &(), |b, ()| {
            b.iter(|| bare.update())
        });
    }
    g.finish();
}

/// Crowds of one-robot swarms (`benches/scenes/crowd_*.ron` and RVO2's Circle): one step
/// against bare Rapier's, and the swarm systems' share of it held to its target.
fn crowds(c: &mut Criterion) {
    let circle = SwarmScene::load("scenes/rvo2/circle.ron").unwrap();
    let crowd = |c| SwarmScene::parse(&crowd_scene_text(c), "crowd.ron").unwrap();
    let cases = [
        ("250 (RVO2's Circle)", circle, 40.0),
        ("1,000 on a circle", crowd(Crowd::Circle(1000)), 25.0),
        ("4,000 crossing", crowd(Crowd::Crossing(4000)), 30.0),
        ("10,000 crossing", crowd(Crowd::Crossing(10_000)), 35.0),
    ];
    let mut g = c.benchmark_group("crowds");
    g.sample_size(10).measurement_time(Duration::from_secs(4));
    let mut missed = Vec::new();
    for (label, scene, target) in cases {
        let share = report_shares(label, &scene);
        if share > target {
            missed.push(format!(
                "{label}: swarm systems {share:.1} % of the step, target {target} %"
            ));
        }
        let mut app = swarm_app(&scene);
        g.bench_with_input(BenchmarkId::new("swarm", label), &(), |b, ()| b.iter(|| app.update()));
    }
    g.finish();
    assert!(missed.is_empty(), "crowd targets missed:\n{}", missed.join("\n"));
}

fn runner(c: &mut Criterion) {
    let mut scene = SwarmScene::load("scenes/three_swarms.ron").unwrap();
    scene.time.duration = 20.0;
    let mut g = c.benchmark_group("runner");
    g.sample_size(10);
    // Elements are simulated seconds: criterion's "elem/s" is simulated seconds per second.
    g.throughput(Throughput::Elements(20));
    g.bench_function("three_swarms_simulated_seconds", |b| {
        b.iter(|| run_scene(&scene, &RunOptions::default()))
    });
    g.finish();
}

/// One row of a scaling table: ms per step of the whole step and of each phase.
fn scaling_row(label: usize, scene: &SwarmScene) {
    let mut app = swarm_app(scene);
    time_steps(&mut app, 10);
    app.world_mut().insert_resource(StepTimings::default());
    let full = time_steps(&mut app, 50);
    let t = *app.world().resource::<StepTimings>();
    let ms = |d: Duration| d.as_secs_f64() * 1e3 / 50.0;
    println!(
        "| {label:>6} | {:>7.3} | {:>7.3} | {:>7.3} | {:>7.3} |",
        ms(full),
        ms(t.swarm_forces),
        ms(t.contacts),
        ms(t.physics)
    );
}

/// Step time against robot count (10 swarms) and against swarm count (4,000 robots).
fn scaling(_: &mut Criterion) {
    println!("\nscaling: robots in 10 swarms -> ms per step (swarm forces, contacts, physics)");
    for robots in [1_000, 2_000, 4_000, 10_000] {
        scaling_row(robots, &ring_scene(10, robots / 10));
    }
    println!(
        "\nscaling: swarms, 4,000 robots in all -> ms per step (swarm forces, contacts, physics)"
    );
    for swarms in [4, 10, 40, 100] {
        scaling_row(swarms, &ring_scene(swarms, 4_000 / swarms));
    }
}

/// What the robots' own ways cost: the first 60 simulated seconds of cluttered scenes with
/// per-robot routes on and off (swarm routes only), one run each, and the swarm systems'
/// time per step in both (the routes are planned in the geometry set, inside it).
fn robot_routes(_: &mut Criterion) {
    println!(
        "\nrobot_routes: scene -> swarm systems ms per step with / without robots' own ways, \
         and the whole run's wall seconds"
    );
    for path in [
        "scenes/warehouse.ron",
        "scenes/blocks.ron",
        "scenes/clutter/door_both_ways.ron",
        "scenes/clutter/obstacle_field.ron",
    ] {
        let scene = SwarmScene::load(path).unwrap();
        let timed = |per_robot: bool| {
            let routing = RoutingSettings { per_robot, ..default() };
            let options = RunOptions {
                duration: Some(60.0),
                timings: true,
                routing: Some(routing),
                ..default()
            };
            let t = run_scene(&scene, &options).timings.expect("timings asked for");
            (t.sets.swarm_forces * 1e3 / t.steps as f64, t.wall_seconds)
        };
        let ((with, with_wall), (without, without_wall)) = (timed(true), timed(false));
        println!(
            "| {path} | {with:.3} | {without:.3} | {:+.3} | {with_wall:.2} | {without_wall:.2} |",
            with - without
        );
    }
}

// `crowds` last: it fails while a crowd's share is above its target, after the others ran.
criterion_group!(benches, fuzzy, internal, full_step, runner, scaling, robot_routes, crowds);
criterion_main!(benches);
