//! `SwarmClock` counts the physics steps Rapier really takes: none while its pipeline is
//! paused, several in one pass under `TimestepMode::Interpolated`; and the plugin says so when
//! it and Rapier are in different schedules.

use std::sync::{Arc, Mutex};
use std::time::Duration;

use bevy::ecs::schedule::{ScheduleLabel, SingleThreadedExecutor};
use bevy::log::tracing;
use bevy::log::tracing_subscriber::layer::{Context, SubscriberExt};
use bevy::log::tracing_subscriber::{self, Layer};
use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use bevy_fuzzy_swarm::harness::SwarmTestApp;
use bevy_fuzzy_swarm::prelude::*;
use bevy_rapier2d::prelude::*;

/// Collects the messages of every event logged on this thread.
struct Capture(Arc<Mutex<Vec<String>>>);

impl<S: tracing::Subscriber> Layer<S> for Capture {
    fn on_event(&self, event: &tracing::Event<'_>, _: Context<'_, S>) {
        struct Message(String);
        impl tracing::field::Visit for Message {
            fn record_debug(&mut self, field: &tracing::field::Field, value: &dyn std::fmt::Debug) {
                if field.name() == "message" {
                    self.0 = format!("{value:?}");
                }
            }
        }
        let mut m = Message(String::new());
        event.record(&mut m);
        self.0.lock().unwrap().push(m.0);
    }
}

/// Runs `f` with this thread's log captured; returns what was logged.
fn logged(f: impl FnOnce()) -> Vec<String> {
    let logs = Arc::new(Mutex::new(Vec::new()));
    let subscriber = tracing_subscriber::registry().with(Capture(logs.clone()));
    tracing::subscriber::with_default(subscriber, f);
    Arc::try_unwrap(logs).unwrap().into_inner().unwrap()
}

/// Finishes `app` and runs 10 frames with the log captured, every schedule on this thread
/// (where the capture is).
fn run_logged(app: &mut App) -> Vec<String> {
    for label in [PostUpdate.intern(), FixedUpdate.intern()] {
        app.edit_schedule(label, |s| {
            s.set_executor(SingleThreadedExecutor::new());
        });
    }
    app.finish();
    app.cleanup();
    logged(|| {
        for _ in 0..10 {
            app.update();
        }
    })
}

fn one_swarm(sim: &mut SwarmTestApp) -> Entity {
    let swarm = sim.spawn_swarm(
        SwarmSpec::new("a", Vec2::new(900.0, 100.0)).with_positions([Vec2::new(100.0, 100.0)]),
    );
    sim.robots(swarm)[0]
}

#[test]
fn a_paused_pipeline_takes_no_step_and_the_clock_waits() {
    let mut sim = SwarmTestApp::new(0.02);
    let robot = one_swarm(&mut sim);
    sim.run(10);
    assert_eq!(sim.clock().step, 10);
    let pause = |sim: &mut SwarmTestApp, active: bool| {
        let world = sim.world_mut();
        let mut q = world.query::<&mut RapierConfiguration>();
        q.single_mut(world).unwrap().physics_pipeline_active = active;
    };
    pause(&mut sim, false);
    let (at, time) = (sim.position(robot), sim.clock().time);
    let logs = logged(|| sim.run(25));
    assert_eq!(sim.clock().step, 10);
    assert_eq!(sim.clock().time, time);
    assert_eq!(sim.position(robot), at);
    assert!(logs.is_empty(), "{logs:?}");
    pause(&mut sim, true);
    sim.run(5);
    assert_eq!(sim.clock().step, 15);
    assert!(sim.position(robot).x > at.x);
}

#[test]
fn under_interpolated_timesteps_the_clock_counts_every_step_rapier_took() {
    let mut sim = SwarmTestApp::new(0.02);
    one_swarm(&mut sim);
    // Frames of 0.05 s against physics steps of 0.02 s: two or three steps a frame.
    sim.world_mut().insert_resource(TimestepMode::Interpolated {
        dt: 0.02,
        time_scale: 1.0,
        substeps: 1,
    });
    sim.world_mut()
        .insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f32(0.05)));
    let logs = logged(|| {
        for _ in 0..40 {
            sim.app.update();
        }
    });
    // Rapier steps while it lags behind the frame clock: ⌈elapsed / dt⌉ steps.
    let clock = sim.clock();
    let elapsed = sim.world().resource::<Time<Virtual>>().elapsed_secs_f64();
    assert!(elapsed > 1.9, "{elapsed}");
    assert_eq!(clock.step, (elapsed / 0.02 - 1e-6).ceil() as u64, "{clock:?}, {elapsed} s");
    assert!((clock.time - 0.02 * clock.step as f64).abs() < 1e-6, "{clock:?}");
    assert!(logs.iter().any(|l| l.contains("steps in one pass")), "{logs:?}");
}

#[test]
fn rapier_in_another_schedule_is_named_in_the_log() {
    let mut app = App::new();
    app.add_plugins((MinimalPlugins, TransformPlugin))
        .add_plugins(RapierPhysicsPlugin::<NoUserData>::pixels_per_meter(10.0).in_fixed_schedule())
        .add_plugins(SwarmPlugins::default())
        .insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f32(0.02)));
    app.world_mut().spawn_swarm(
        SwarmSpec::new("a", Vec2::new(900.0, 100.0)).with_positions([Vec2::new(100.0, 100.0)]),
    );
    let logs = run_logged(&mut app);
    assert!(logs.iter().any(|l| l.contains("same schedule")), "{logs:?}");
    // One step a pass is counted meanwhile (Rapier's default `Variable` mode, 1/60 s).
    let clock = *app.world().resource::<SwarmClock>();
    assert_eq!(clock.step, 10);
    // The same app with both in `FixedUpdate` says nothing of it.
    let mut app = App::new();
    app.add_plugins((MinimalPlugins, TransformPlugin))
        .add_plugins(RapierPhysicsPlugin::<NoUserData>::pixels_per_meter(10.0).in_fixed_schedule())
        .add_plugins(SwarmPlugins::default().in_fixed_schedule())
        .insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f32(0.02)));
    app.world_mut().spawn_swarm(
        SwarmSpec::new("a", Vec2::new(900.0, 100.0)).with_positions([Vec2::new(100.0, 100.0)]),
    );
    let logs = run_logged(&mut app);
    assert!(!logs.iter().any(|l| l.contains("same schedule")), "{logs:?}");
    assert!(app.world().resource::<SwarmClock>().step > 0);
}

#[test]
fn a_fixed_schedule_slower_than_rapiers_max_dt_is_named_in_the_log() {
    // 50 Hz in `FixedUpdate` against Rapier's default `Variable { max_dt: 1/60 }`: each pass of
    // 0.02 s simulates 1/60 s.
    let app_at_50_hz = |timestep: Option<TimestepMode>| {
        let mut app = App::new();
        app.add_plugins((MinimalPlugins, TransformPlugin))
            .add_plugins(
                RapierPhysicsPlugin::<NoUserData>::pixels_per_meter(10.0).in_fixed_schedule(),
            )
            .add_plugins(SwarmPlugins::default().in_fixed_schedule())
            .insert_resource(Time::<Fixed>::from_hz(50.0))
            .insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f32(0.02)));
        if let Some(timestep) = timestep {
            app.insert_resource(timestep);
        }
        app.world_mut().spawn_swarm(
            SwarmSpec::new("a", Vec2::new(900.0, 100.0)).with_positions([Vec2::new(100.0, 100.0)]),
        );
        app
    };
    let mut app = app_at_50_hz(None);
    let logs = run_logged(&mut app);
    assert!(logs.iter().any(|l| l.contains("caps each step at max_dt")), "{logs:?}");
    let clock = *app.world().resource::<SwarmClock>();
    assert!((clock.time - clock.step as f64 / 60.0).abs() < 1e-4, "{clock:?}");
    // Matched: nothing said, and each step is the schedule's 0.02 s.
    let mut app = app_at_50_hz(Some(TimestepMode::Fixed { dt: 0.02, substeps: 1 }));
    let logs = run_logged(&mut app);
    assert!(!logs.iter().any(|l| l.contains("max_dt")), "{logs:?}");
    let clock = *app.world().resource::<SwarmClock>();
    assert!(clock.step > 0 && (clock.time - 0.02 * clock.step as f64).abs() < 1e-4, "{clock:?}");
}
