//! A game's squads: contact accounting switched off, one squad steered by ORCA and the others by
//! the fuzzy forces, and robots that sleep once their squad has arrived. Prints each arrival
//! from an observer, then how far each squad ends from its goal and how many robots sleep.
//!
//! `cargo run --example squads --features orca`

use bevy::prelude::*;
use bevy_fuzzy_swarm::prelude::*;
use bevy_rapier2d::prelude::*;

fn main() {
    let mut app = App::new();
    app.add_plugins((MinimalPlugins, TransformPlugin, bevy::log::LogPlugin::default()))
        .add_plugins(RapierPhysicsPlugin::<NoUserData>::pixels_per_meter(10.0))
        // No contact ledger: a game that does not count contacts does not pay for them.
        .add_plugins(
            SwarmPlugins::default().with_sleeping(true).build().disable::<SwarmContactsPlugin>(),
        )
        .insert_resource(TimestepMode::Fixed { dt: 0.02, substeps: 1 })
        .add_systems(Startup, spawn_squads);
    app.finish();
    app.cleanup();
    for _ in 0..6_000 {
        app.update(); // 120 simulated seconds
    }
    let world = app.world_mut();
    assert!(world.get_resource::<ContactLedger>().is_none(), "no contact accounting");
    let mut squads = world.query::<(&Name, &Swarm, &SwarmState)>();
    for (name, swarm, state) in squads.iter(world) {
        println!("{name}: {:.0} from its goal", state.centroid.distance(swarm.goal));
    }
    let sleeping = world.query::<&Sleeping>().iter(world).filter(|s| s.sleeping).count();
    println!("{sleeping} of 27 robots asleep at the end");
}

fn spawn_squads(mut commands: Commands, mut contexts: Query<&mut RapierConfiguration>) {
    for mut config in &mut contexts {
        config.gravity = Vec2::ZERO; // a top-down plane
    }
    let block =
        |at: Vec2| (0..9).map(move |k| at + 30.0 * Vec2::new((k % 3) as f32, (k / 3) as f32));
    let squads = [
        (
            "rangers",
            Vec2::new(100.0, 500.0),
            Vec2::new(1100.0, 500.0),
            Some(Steering::Orca(OrcaSettings::default())),
        ),
        ("lancers", Vec2::new(1100.0, 470.0), Vec2::new(100.0, 500.0), None),
        ("scouts", Vec2::new(600.0, 100.0), Vec2::new(600.0, 900.0), None),
    ];
    for (name, from, to, steering) in squads {
        let squad = commands.spawn_swarm(SwarmSpec::new(name, to).with_positions(block(from)));
        if let Some(steering) = steering {
            // This squad's own steering; the others take the `Steering` resource (fuzzy).
            commands.entity(squad).insert(SwarmSteering(steering));
        }
        commands.entity(squad).observe(move |arrived: On<SwarmArrived>| {
            println!("{name} arrived at {:.1} s", arrived.time);
        });
    }
}
