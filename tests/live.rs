//! A scene played live (the viewer's simulation: fixed steps at a real frame rate, with
//! pauses, single steps, speed changes and restarts) ends in exactly the state the headless
//! runner ends in.

use std::path::Path;
use std::time::Duration;

use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use bevy_fuzzy_swarm::prelude::*;
use bevy_fuzzy_swarm::report::{RunOptions, RunOutput, run_scene};
use bevy_fuzzy_swarm::scene::{
    LivePlayback, LiveScene, RestartScene, SwarmLiveScenePlugin, SwarmScene, step_once,
};
use bevy_rapier2d::prelude::Velocity;

fn live_app(scene: &SwarmScene) -> App {
    let mut app = App::new();
    app.add_plugins((MinimalPlugins, TransformPlugin, SwarmLiveScenePlugin::new(scene.clone())))
        // 60 frames a second against 50 steps a second: steps and frames do not line up.
        .insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f64(1.0 / 60.0)));
    app.finish();
    app.cleanup();
    app
}

fn playback(app: &App) -> LivePlayback {
    app.world().resource::<LiveScene>().playback(app.world())
}

/// Every robot's position and velocity, swarms in file order, robots in joining order.
fn live_state(app: &App) -> Vec<(Vec2, Vec2)> {
    let world = app.world();
    let mut out = Vec::new();
    for &swarm in &world.resource::<LiveScene>().swarms {
        for &robot in world.get::<SwarmMembers>(swarm).unwrap().robots() {
            let p = world.get::<Transform>(robot).unwrap().translation.truncate();
            out.push((p, world.get::<Velocity>(robot).unwrap().linear));
        }
    }
    out
}

/// The runner's rows of its last step, in the same order.
fn runner_state(run: &RunOutput) -> Vec<(Vec2, Vec2)> {
    run.recording.last.iter().flatten().copied().collect()
}

fn assert_same_end(app: &App, run: &RunOutput) {
    let world = app.world();
    assert_eq!(world.resource::<SwarmClock>().step, run.report.steps);
    let live = live_state(app);
    let runner = runner_state(run);
    assert_eq!(live.len(), runner.len());
    for (k, (a, b)) in live.iter().zip(&runner).enumerate() {
        // Bit for bit: the same steps in the same order.
        assert!(a.0 == b.0 && a.1 == b.1, "robot {k}: live {a:?}, runner {b:?}");
    }
    let ledger = world.resource::<ContactLedger>();
    let v = &run.report.verdict;
    assert_eq!(
        (ledger.counts.inter, ledger.counts.intra, ledger.counts.obstacle, ledger.counts.wall),
        (v.inter_swarm_contacts, v.intra_swarm_contacts, v.obstacle_contacts, v.wall_contacts)
    );
    let starts: Vec<u64> = ledger.episodes.iter().map(|e| e.start_step).collect();
    let report_starts: Vec<u64> = run.report.contacts.iter().map(|e| e.start_step).collect();
    assert_eq!(starts, report_starts);
    let live_arrivals: Vec<Option<f32>> = world
        .resource::<LiveScene>()
        .swarms
        .iter()
        .map(|&s| world.get::<SwarmState>(s).unwrap().arrived_at)
        .collect();
    let arrivals: Vec<Option<f32>> = run.report.swarms.iter().map(|s| s.arrived_at).collect();
    assert_eq!(live_arrivals, arrivals);
    // The metrics were kept after every step too (in the fixed schedule, not once a frame:
    // frames of several steps would lose path, top speeds and distortion samples).
    let live_metrics: Vec<(f32, f32, f32)> = world
        .resource::<LiveScene>()
        .swarms
        .iter()
        .map(|&s| {
            let m = world.get::<SwarmMetrics>(s).unwrap();
            (m.path_length as f32, m.max_speed, m.max_distortion)
        })
        .collect();
    let metrics: Vec<(f32, f32, f32)> = run
        .report
        .swarms
        .iter()
        .map(|s| (s.path_length, s.max_speed, s.max_formation_distortion))
        .collect();
    assert_eq!(live_metrics, metrics);
}

#[test]
fn a_live_run_with_pauses_steps_and_speed_changes_ends_as_the_runner_does() {
    // Without avoidance the swarms collide: the ledgers must agree episode for episode.
    let scene = SwarmScene::load(Path::new("scenes/three_swarms_no_avoidance.ron")).unwrap();
    let run = run_scene(&scene, &RunOptions::default());
    assert!(run.report.verdict.inter_swarm_contacts > 0);

    let mut app = live_app(&scene);
    let mut frame = 0u32;
    while playback(&app) != LivePlayback::Finished {
        frame += 1;
        let world = app.world_mut();
        match frame {
            // Faster than real time: several steps a frame.
            100 => world.resource_mut::<Time<Virtual>>().set_relative_speed(7.5),
            // Paused: no steps, then three single steps, one of them two at once.
            400 => world.resource_mut::<Time<Virtual>>().pause(),
            410 | 420 => step_once(&mut world.resource_mut::<Time<Fixed>>()),
            430 => {
                let mut fixed = world.resource_mut::<Time<Fixed>>();
                step_once(&mut fixed);
                step_once(&mut fixed);
            }
            450 => {
                let mut time = world.resource_mut::<Time<Virtual>>();
                time.unpause();
                time.set_relative_speed(0.5);
            }
            600 => world.resource_mut::<Time<Virtual>>().set_relative_speed(20.0),
            _ => {}
        }
        let before = app.world().resource::<SwarmClock>().step;
        app.update();
        let taken = app.world().resource::<SwarmClock>().step - before;
        if (401..=409).contains(&frame) {
            assert_eq!(taken, 0, "frame {frame}: paused, yet {taken} steps");
        }
        if frame == 410 || frame == 420 {
            assert_eq!(taken, 1, "frame {frame}: one single step");
        }
        if frame == 430 {
            assert_eq!(taken, 2);
        }
        assert!(frame < 100_000, "the live scene never finished");
    }
    // Finished: more frames take no more steps.
    for _ in 0..10 {
        app.update();
    }
    assert_same_end(&app, &run);
}

#[test]
fn a_restart_replays_the_run_of_a_fresh_start() {
    let scene = SwarmScene::load(Path::new("scenes/two_swarms_head_on.ron")).unwrap();
    let run = run_scene(&scene, &RunOptions::default());
    let mut app = live_app(&scene);
    app.world_mut().resource_mut::<Time<Virtual>>().set_relative_speed(10.0);
    while app.world().resource::<SwarmClock>().step < run.report.steps / 2 {
        app.update();
    }
    let old_swarms = app.world().resource::<LiveScene>().swarms.clone();
    app.world_mut().write_message(RestartScene);
    app.update();
    let world = app.world();
    assert!(world.resource::<SwarmClock>().step < 10, "the clock restarted");
    assert!(old_swarms.iter().all(|&s| world.get_entity(s).is_err()), "old swarms despawned");
    let robots = world.iter_entities().filter(|e| e.contains::<Robot>()).count();
    assert_eq!(robots, scene.swarms.iter().map(|s| s.positions.len()).sum::<usize>());
    while playback(&app) != LivePlayback::Finished {
        app.update();
    }
    assert_same_end(&app, &run);
}
