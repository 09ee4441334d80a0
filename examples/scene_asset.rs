//! A scene file loaded at run time as a Bevy asset, spawned twice side by side by two
//! `SwarmSceneRoot`s, with an observer on arrivals; headless.
//!
//! `cargo run --example scene_asset`

use bevy::asset::AssetPlugin;
use bevy::prelude::*;
use bevy_fuzzy_swarm::prelude::*;
use bevy_rapier2d::prelude::*;

fn main() {
    let mut app = App::new();
    app.add_plugins((MinimalPlugins, TransformPlugin))
        // The asset folder is the crate's `scenes/` (a game's would be `assets/`).
        .add_plugins(AssetPlugin { file_path: "scenes".into(), ..default() })
        .add_plugins(RapierPhysicsPlugin::<NoUserData>::pixels_per_meter(10.0))
        .add_plugins((SwarmPlugins::default(), SwarmScenePlugin))
        .insert_resource(TimestepMode::Fixed { dt: 0.02, substeps: 1 })
        .add_systems(Startup, setup);
    app.finish();
    app.cleanup();
    for _ in 0..4_000 {
        app.update();
    }
    let world = app.world_mut();
    let robots = world.query::<&Robot>().iter(world).count();
    let ledger = world.resource::<ContactLedger>();
    println!("{robots} robots, {} contact episodes", ledger.episodes.len());
}

fn setup(mut commands: Commands, assets: Res<AssetServer>) {
    let scene = assets.load::<SwarmScene>("two_swarms_head_on.ron");
    // The same scene twice, the second 1,500 units to the right (walls and all).
    commands.spawn(SwarmSceneRoot::new(scene.clone()));
    commands.spawn(SwarmSceneRoot::new(scene).with_offset(Vec2::new(1_500.0, 0.0)));
    commands.spawn(Observer::new(|arrived: On<SwarmArrived>, names: Query<&Name>| {
        let name = names.get(arrived.swarm).map_or("?", |n| n.as_str());
        println!("{name} arrived at {:.1} s", arrived.time);
    }));
}
