//! Two swarms cross head-on in a headless app; prints the contact ledger.
//!
//! `cargo run --example headless`

use bevy::prelude::*;
use bevy_fuzzy_swarm::prelude::*;
use bevy_rapier2d::prelude::*;

fn main() {
    let mut app = App::new();
    app.add_plugins((MinimalPlugins, TransformPlugin))
        .add_plugins(RapierPhysicsPlugin::<NoUserData>::pixels_per_meter(10.0))
        .add_plugins(SwarmPlugins::default())
        .insert_resource(TimestepMode::Fixed { dt: 0.02, substeps: 1 })
        .add_systems(Startup, spawn_swarms);
    app.finish();
    app.cleanup();
    for _ in 0..3_000 {
        app.update(); // one 0.02 s physics step each: 60 simulated seconds
    }

    let world = app.world_mut();
    let ledger = world.resource::<ContactLedger>().clone();
    let mut swarms = world.query::<(Entity, &Name, &SwarmState)>();
    for (entity, name, state) in swarms.iter(world) {
        let counts = ledger.swarm_counts(entity);
        println!(
            "{name}: arrived at {:?} s, {} contacts (inter {}, intra {})",
            state.arrived_at,
            counts.total(),
            counts.inter,
            counts.intra
        );
    }
    match ledger.min_clearance {
        Some(c) => println!("minimum inter-swarm clearance {:.1} at {:.2} s", c.value, c.time),
        None => println!("no inter-swarm clearance measured"),
    }
    println!("{} contact episodes", ledger.episodes.len());
}

fn spawn_swarms(mut commands: Commands, mut contexts: Query<&mut RapierConfiguration>) {
    for mut config in &mut contexts {
        config.gravity = Vec2::ZERO; // a top-down plane
    }
    let grid = |x: f32| {
        (0..9).map(move |k| Vec2::new(x + 40.0 * (k % 3) as f32, 560.0 + 40.0 * (k / 3) as f32))
    };
    commands
        .spawn_swarm(SwarmSpec::new("west", Vec2::new(1000.0, 600.0)).with_positions(grid(160.0)));
    commands
        .spawn_swarm(SwarmSpec::new("east", Vec2::new(200.0, 600.0)).with_positions(grid(960.0)));
}
