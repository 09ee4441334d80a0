//! The cost of one step, for side-by-side comparisons between commits: the 100 × 100 ring
//! of the benchmarks, its 10 × 1,000 ring or the paper scene, 20 steps of warm-up, then the
//! mean of 300 (3,000 for the paper scene) or of the count given: the swarm systems and
//! their share of the step as [`StepTimings`] counts them (the runner's `--timings` and the
//! benchmarks read the same), Rapier's sets, and the swarm time split into geometry, forces,
//! actuation (with its hand-off to the bodies) and, after Rapier, the contact accounting.
//!
//! `cargo run --release --example step_cost -- ring` (or `-- big`, `-- paper`, the crowds of
//! one-robot swarms `-- circle` (RVO2's, 250), `-- crowd1000`, `-- crowd4000`, `-- crowd10000`; `-- ring 30`
//! for 30 steps, as under callgrind, where two counts' difference leaves the set-up out).
use bevy::prelude::*;
use bevy_fuzzy_swarm::harness::{Crowd, crowd_scene_text, headless_app, ring_scene};
use bevy_fuzzy_swarm::plugin::{StepTimings, SwarmPlugins, SwarmSystems, SwarmTimingsPlugin};
use bevy_fuzzy_swarm::scene::{SwarmScene, spawn_scene};
use std::time::{Duration, Instant};

/// Wall time between the markers: geometry, forces.
#[derive(Resource, Default)]
struct Phases {
    last: Option<Instant>,
    time: [Duration; 2],
}

/// Adds the time since the previous marker to phase `K - 1` (marker 0 only starts).
fn mark<const K: usize>(mut phases: ResMut<Phases>) {
    let now = Instant::now();
    if let (Some(last), Some(k)) = (phases.last, K.checked_sub(1)) {
        phases.time[k] += now - last;
    }
    phases.last = Some(now);
}

fn main() {
    let which = std::env::args().nth(1).unwrap_or_default();
    let crowd = |c| SwarmScene::parse(&crowd_scene_text(c), "crowd.ron").unwrap();
    let scene = match which.as_str() {
        "paper" => SwarmScene::load("scenes/three_swarms.ron").unwrap(),
        "big" => ring_scene(10, 1000),
        "circle" => SwarmScene::load("scenes/rvo2/circle.ron").unwrap(),
        "crowd1000" => crowd(Crowd::Circle(1000)),
        "crowd4000" => crowd(Crowd::Crossing(4000)),
        "crowd10000" => crowd(Crowd::Crossing(10_000)),
        _ => ring_scene(100, 100),
    };
    let steps = std::env::args()
        .nth(2)
        .and_then(|s| s.parse().ok())
        .unwrap_or(if which == "paper" { 3000 } else { 300 });
    let mut app = headless_app(scene.time.dt, 1, SwarmPlugins::default());
    app.add_plugins(SwarmTimingsPlugin::default());
    app.init_resource::<Phases>().add_systems(
        PostUpdate,
        (
            mark::<0>.before(SwarmSystems::Geometry),
            mark::<1>.after(SwarmSystems::Geometry).before(SwarmSystems::Forces),
            mark::<2>.after(SwarmSystems::Forces).before(SwarmSystems::Actuate),
        ),
    );
    spawn_scene(app.world_mut(), &scene);
    app.finish();
    app.cleanup();
    for _ in 0..20 {
        app.update();
    }
    app.world_mut().insert_resource(Phases::default());
    app.world_mut().insert_resource(StepTimings::default());
    let t = Instant::now();
    for _ in 0..steps {
        app.update();
    }
    let per_step = |d: Duration| d.as_secs_f64() * 1e3 / steps as f64;
    let whole = per_step(t.elapsed());
    let [geometry, forces] = app.world().resource::<Phases>().time.map(per_step);
    let timings = app.world().resource::<StepTimings>();
    let (before, contacts) = (per_step(timings.swarm_forces), per_step(timings.contacts));
    let swarm = before + contacts;
    println!(
        "{which}: {whole:.4} ms/step, swarm systems {swarm:.4} ms ({:.1} %): geometry \
         {geometry:.3}, forces {forces:.3}, actuation {:.3}, contacts {contacts:.3}; Rapier {:.3}",
        100.0 * swarm / whole,
        before - geometry - forces,
        per_step(timings.physics),
    );
}
