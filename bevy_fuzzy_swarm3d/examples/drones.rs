//! Two drone swarms swap places through one another in 3-D: the README's example, whole.
//!
//! `cargo run -p bevy_fuzzy_swarm3d --example drones`

use bevy::prelude::*;
use bevy_fuzzy_swarm3d::prelude::*;
use bevy_rapier3d::prelude::*;

fn main() {
    let mut app = App::new();
    app.add_plugins((MinimalPlugins, TransformPlugin, bevy::log::LogPlugin::default()))
        .add_plugins(RapierPhysicsPlugin::<NoUserData>::default())
        .add_plugins(SwarmPlugins::default())
        .insert_resource(TimestepMode::Fixed { dt: 0.02, substeps: 1 })
        .add_systems(Startup, |mut commands: Commands| {
            // Two layers of nine drones, 100 m apart in altitude, that swap sides and heights
            // (robots have no gravity: the swarm forces carry them).
            let layer = |x: f32, z: f32| {
                (0..9).map(move |k| {
                    Vec3::new(x + 40.0 * (k % 3) as f32, 560.0 + 40.0 * (k / 3) as f32, z)
                })
            };
            commands.spawn_swarm(
                SwarmSpec::new("low", Vec3::new(1000.0, 600.0, 300.0))
                    .with_positions(layer(160.0, 200.0)),
            );
            commands.spawn_swarm(
                SwarmSpec::new("high", Vec3::new(200.0, 600.0, 200.0))
                    .with_positions(layer(960.0, 300.0)),
            );
        });
    app.finish();
    app.cleanup();
    for _ in 0..3000 {
        app.update(); // one 0.02 s physics step each
    }
    let ledger = app.world().resource::<ContactLedger>();
    println!("{} contacts, {} inter-swarm", ledger.counts.total(), ledger.counts.inter);
    let mut swarms = app.world_mut().query::<(&Name, &SwarmState)>();
    for (name, state) in swarms.iter(app.world()) {
        println!("{name}: centroid {:.0}, arrived {:?}", state.centroid, state.arrived_at);
    }
}
