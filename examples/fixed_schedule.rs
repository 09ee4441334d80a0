//! The plugin and Rapier in `FixedUpdate` at 50 Hz under 60 frames a second, as a game runs
//! them; each swarm announces its own arrival through an entity observer. Headless.
//!
//! `cargo run --example fixed_schedule`

use std::time::Duration;

use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use bevy_fuzzy_swarm::prelude::*;
use bevy_rapier2d::prelude::*;

/// Frames of 1/60 s (the render rate); the physics runs at 50 Hz whatever the frame rate.
const FRAME: Duration = Duration::from_nanos(1_000_000_000 / 60);

fn main() {
    let mut app = App::new();
    app.add_plugins((MinimalPlugins, TransformPlugin))
        .add_plugins(RapierPhysicsPlugin::<NoUserData>::pixels_per_meter(10.0).in_fixed_schedule())
        .add_plugins(SwarmPlugins::default().in_fixed_schedule())
        // Rapier steps what one pass of `FixedUpdate` is (its default `Variable` mode caps a
        // step at 1/60 s, and the plugin would warn that physics falls behind).
        .insert_resource(Time::<Fixed>::from_hz(50.0))
        .insert_resource(TimestepMode::Fixed { dt: 1.0 / 50.0, substeps: 1 })
        .insert_resource(TimeUpdateStrategy::ManualDuration(FRAME))
        .add_systems(Startup, spawn_swarms);
    app.finish();
    app.cleanup();

    let mut frames = 0;
    while frames < 60 * 120 && !all_arrived(app.world_mut()) {
        app.update();
        frames += 1;
    }
    let clock = *app.world().resource::<SwarmClock>();
    let ledger = app.world().resource::<ContactLedger>();
    println!(
        "{frames} frames ({:.1} s), {} physics steps ({:.1} simulated s), {} contacts",
        frames as f32 / 60.0,
        clock.step,
        clock.time,
        ledger.counts.total()
    );
    if !all_arrived(app.world_mut()) {
        eprintln!("not every swarm arrived");
        std::process::exit(1);
    }
}

fn all_arrived(world: &mut World) -> bool {
    let mut swarms = world.query::<&SwarmState>();
    let states: Vec<&SwarmState> = swarms.iter(world).collect();
    !states.is_empty() && states.iter().all(|s| s.arrived_at.is_some())
}

fn spawn_swarms(mut commands: Commands, mut contexts: Query<&mut RapierConfiguration>) {
    for mut config in &mut contexts {
        config.gravity = Vec2::ZERO;
    }
    let grid =
        |x: f32| (0..6).map(move |k| Vec2::new(x + 40.0 * (k % 3) as f32, 40.0 * (k / 3) as f32));
    for (name, from, to) in [("west", -400.0, 400.0), ("east", 320.0, -480.0)] {
        let swarm = commands
            .spawn_swarm(SwarmSpec::new(name, Vec2::new(to, 20.0)).with_positions(grid(from)));
        // An observer on this swarm only: it hears its own arrival.
        commands.entity(swarm).observe(move |arrived: On<SwarmArrived>| {
            println!("{name} arrived after {} physics steps ({:.1} s)", arrived.step, arrived.time);
        });
    }
}
