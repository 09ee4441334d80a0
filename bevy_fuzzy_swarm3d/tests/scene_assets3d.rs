//! 3-D scene files as Bevy assets: loaded by the asset server, spawned by a `SwarmSceneRoot`
//! shifted in space, run by the plugin, despawned with the root.

use bevy::asset::AssetPlugin;
use bevy::prelude::*;
use bevy_fuzzy_swarm3d::harness::{headless_app, step_app};
use bevy_fuzzy_swarm3d::prelude::*;

/// Updates until `done`, for at most a minute of wall time (the asset server reads on its
/// own threads).
fn update_until(app: &mut App, mut done: impl FnMut(&mut App) -> bool) {
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(60);
    while std::time::Instant::now() < deadline {
        app.update();
        if done(app) {
            return;
        }
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    panic!("not done in a minute");
}

fn count<T: Component>(app: &mut App) -> usize {
    let world = app.world_mut();
    world.query_filtered::<(), With<T>>().iter(world).count()
}

#[test]
fn a_root_spawns_a_3d_scene_shifted_in_space_and_despawns_it_with_itself() {
    let mut app = headless_app(0.02, 1, SwarmPlugins::default());
    app.add_plugins((AssetPlugin { file_path: "scenes".into(), ..default() }, SwarmScenePlugin));
    app.finish();
    app.cleanup();
    let file = SwarmScene::load("scenes/towers.ron").unwrap();
    let handle = app.world().resource::<AssetServer>().load::<SwarmScene>("towers.ron");
    let offset = Vec3::new(300.0, -200.0, 50.0);
    let root = app.world_mut().spawn(SwarmSceneRoot::new(handle).with_offset(offset)).id();
    let parts = |app: &App| {
        app.world().get::<SceneParts>(root).map_or(Vec::new(), |p| p.entities().to_vec())
    };
    update_until(&mut app, |app| !parts(app).is_empty());
    // The six faces of the box, the nine towers, the three swarms.
    let spawned = parts(&app);
    let has = |e: Entity, f: fn(&World, Entity) -> bool| f(app.world(), e);
    let walls = spawned.iter().filter(|&&e| has(e, |w, e| w.get::<Wall>(e).is_some())).count();
    let towers = spawned.iter().filter(|&&e| has(e, |w, e| w.get::<Obstacle>(e).is_some())).count();
    assert_eq!((walls, towers), (6, 9));
    let swarms: Vec<Entity> =
        spawned.iter().copied().filter(|&e| app.world().get::<Swarm>(e).is_some()).collect();
    assert_eq!(swarms.len(), 3);
    for (&swarm, spec) in swarms.iter().zip(&file.swarms) {
        assert_eq!(app.world().get::<Swarm>(swarm).unwrap().goal, spec.goal + offset);
        let robots = app.world().get::<SwarmMembers>(swarm).unwrap().robots().to_vec();
        for (&r, &p) in robots.iter().zip(&spec.positions) {
            let at = app.world().get::<Transform>(r).unwrap().translation;
            assert!(at.distance(p + offset) < 2.0, "{at} against {}", p + offset);
        }
    }
    // The plugin runs it: the first swarm heads for its goal.
    let robot = app.world().get::<SwarmMembers>(swarms[0]).unwrap().robots()[0];
    let goal = file.swarms[0].goal + offset;
    let before = app.world().get::<Transform>(robot).unwrap().translation.distance(goal);
    for _ in 0..50 {
        step_app(&mut app);
    }
    let after = app.world().get::<Transform>(robot).unwrap().translation.distance(goal);
    assert!(after < before - 10.0, "{before} -> {after}");
    app.world_mut().entity_mut(root).despawn();
    app.update();
    assert_eq!(
        (count::<Robot>(&mut app), count::<Swarm>(&mut app), count::<Wall>(&mut app)),
        (0, 0, 0)
    );
}
