//! Scene files as Bevy assets: loaded by the asset server, spawned by a `SwarmSceneRoot` with
//! an offset, despawned with it, respawned when the asset changes, and refused with the
//! command line's message when the file is bad.

use bevy::asset::{AssetPlugin, LoadState};
use bevy::prelude::*;
use bevy_fuzzy_swarm::harness::{headless_app, step_app};
use bevy_fuzzy_swarm::prelude::*;

/// A headless app with the swarm plugin, Rapier, the asset server on `root` (relative to the
/// crate) and the scene assets.
fn app(root: &str) -> App {
    let mut app = headless_app(0.02, 1, SwarmPlugins::default());
    app.add_plugins((AssetPlugin { file_path: root.into(), ..default() }, SwarmScenePlugin));
    app.finish();
    app.cleanup();
    app
}

/// Updates until `done`, for at most [`ASSET_WAIT`] of wall time: the asset server reads on
/// its own threads, which a loaded machine may schedule late.
fn update_until(app: &mut App, mut done: impl FnMut(&mut App) -> bool) {
    let deadline = std::time::Instant::now() + ASSET_WAIT;
    while std::time::Instant::now() < deadline {
        app.update();
        if done(app) {
            return;
        }
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    panic!("not done after {ASSET_WAIT:?}");
}

/// How long a test waits for the asset server.
const ASSET_WAIT: std::time::Duration = std::time::Duration::from_secs(60);

fn parts(app: &App, root: Entity) -> Vec<Entity> {
    app.world().get::<SceneParts>(root).map_or(Vec::new(), |p| p.entities().to_vec())
}

fn count<T: Component>(app: &mut App) -> usize {
    let world = app.world_mut();
    world.query_filtered::<(), With<T>>().iter(world).count()
}

#[test]
fn a_root_spawns_its_scene_shifted_and_despawns_it_with_itself() {
    let mut app = app("scenes");
    let file = SwarmScene::load("scenes/two_swarms_head_on.ron").unwrap();
    let handle = app.world().resource::<AssetServer>().load::<SwarmScene>("two_swarms_head_on.ron");
    let offset = Vec2::new(300.0, -200.0);
    let root = app.world_mut().spawn(SwarmSceneRoot::new(handle).with_offset(offset)).id();
    update_until(&mut app, |app| !parts(app, root).is_empty());

    // Four walls and the two swarms, every position shifted by the offset.
    let spawned = parts(&app, root);
    let walls = spawned.iter().filter(|&&e| app.world().get::<Wall>(e).is_some()).count();
    assert_eq!(walls, 4);
    let swarms: Vec<Entity> =
        spawned.iter().copied().filter(|&e| app.world().get::<Swarm>(e).is_some()).collect();
    assert_eq!(swarms.len(), 2);
    for (&swarm, spec) in swarms.iter().zip(&file.swarms) {
        assert_eq!(app.world().get::<Swarm>(swarm).unwrap().goal, spec.goal + offset);
        let robots = app.world().get::<SwarmMembers>(swarm).unwrap().robots().to_vec();
        assert_eq!(robots.len(), spec.positions.len());
        // (Rapier has taken a step or two since the spawn.)
        for (&r, &p) in robots.iter().zip(&spec.positions) {
            let at = app.world().get::<Transform>(r).unwrap().translation.truncate();
            assert!(at.distance(p + offset) < 2.0, "{at} against {}", p + offset);
        }
    }
    let wall = app.world().get::<Transform>(spawned[0]).unwrap().translation.truncate();
    assert_eq!(wall, Vec2::new(file.world.size.0 / 2.0, -25.0) + offset);

    // The plugin runs what the root spawned: the swarms head for their goals.
    let robot = app.world().get::<SwarmMembers>(swarms[0]).unwrap().robots()[0];
    let before = app.world().get::<Transform>(robot).unwrap().translation.truncate();
    for _ in 0..50 {
        step_app(&mut app);
    }
    let after = app.world().get::<Transform>(robot).unwrap().translation.truncate();
    let goal = file.swarms[0].goal + offset;
    assert!(after.distance(goal) < before.distance(goal) - 10.0, "{before} -> {after}");

    // Despawning the root takes its walls, swarms and robots with it.
    assert_eq!(count::<Robot>(&mut app), 2 * file.swarms[0].positions.len());
    app.world_mut().entity_mut(root).despawn();
    app.update();
    assert_eq!(count::<Robot>(&mut app), 0);
    assert_eq!(count::<Swarm>(&mut app), 0);
    assert_eq!(count::<Wall>(&mut app), 0);
}

#[test]
fn an_edited_scene_asset_is_spawned_anew() {
    // What a hot reload does (Bevy's `file_watcher` replaces the asset; editing it through
    // `Assets` sends the same `Modified` event).
    let mut app = app("scenes");
    let handle = app.world().resource::<AssetServer>().load::<SwarmScene>("blocks.ron");
    let root = app.world_mut().spawn(SwarmSceneRoot::new(handle.clone())).id();
    update_until(&mut app, |app| !parts(app, root).is_empty());
    assert_eq!(count::<Swarm>(&mut app), 4);
    assert_eq!(count::<Obstacle>(&mut app), 4);
    assert_eq!(count::<Robot>(&mut app), 100);
    {
        let mut scenes = app.world_mut().resource_mut::<Assets<SwarmScene>>();
        let mut scene = scenes.get_mut(&handle).unwrap();
        scene.swarms.truncate(1);
        scene.obstacles.pop();
    }
    // The asset's `Modified` event goes out at the end of the frame; the root respawns at the
    // start of the next.
    update_until(&mut app, |app| count::<Swarm>(app) != 4);
    assert_eq!(count::<Swarm>(&mut app), 1);
    assert_eq!(count::<Obstacle>(&mut app), 3);
    assert_eq!(count::<Robot>(&mut app), 25);
    assert_eq!(parts(&app, root).len(), 4 + 3 + 1);
    // Moving the root's offset respawns it there.
    app.world_mut().get_mut::<SwarmSceneRoot>(root).unwrap().offset = Vec2::new(0.0, 50.0);
    app.update();
    assert_eq!(count::<Swarm>(&mut app), 1);
    assert_eq!(count::<Robot>(&mut app), 25);
    let swarm = parts(&app, root).into_iter().find(|&e| app.world().get::<Swarm>(e).is_some());
    assert_eq!(app.world().get::<Swarm>(swarm.unwrap()).unwrap().goal, Vec2::new(300.0, 350.0));
}

#[test]
fn a_bad_scene_file_fails_to_load_with_the_command_lines_message() {
    let mut app = app("tests/bad_scenes");
    let handle = app.world().resource::<AssetServer>().load::<SwarmScene>("bad_colour.ron");
    let root = app.world_mut().spawn(SwarmSceneRoot::new(handle.clone())).id();
    update_until(&mut app, |app| {
        matches!(app.world().resource::<AssetServer>().load_state(&handle), LoadState::Failed(_))
    });
    let LoadState::Failed(error) = app.world().resource::<AssetServer>().load_state(&handle) else {
        unreachable!()
    };
    let message = error.to_string();
    for words in ["bad_colour.ron", "swarms[1].color", "#rrggbb", "line 7, column 108"] {
        assert!(message.contains(words), "{message}");
    }
    assert!(parts(&app, root).is_empty());
    assert_eq!(count::<Swarm>(&mut app), 0);
}

#[test]
fn a_scene_asset_reads_its_fuzzylite_file_through_the_asset_server() {
    let mut app = app("tests/fixtures");
    let handle =
        app.world().resource::<AssetServer>().load::<SwarmScene>("imported_scene.swarm.ron");
    update_until(&mut app, |app| {
        app.world().resource::<Assets<SwarmScene>>().get(&handle).is_some()
    });
    let scene = app.world().resource::<Assets<SwarmScene>>().get(&handle).unwrap();
    let system = scene.controllers.avoidance.system.source().expect("compiled from the .fll");
    assert_eq!(system.name, "sugeno_wtaver");
    assert!((scene.controllers.avoidance.system.eval(-0.9) - (-4.0)).abs() < 1e-3);
}
