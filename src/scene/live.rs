//! A scene played live in an app with a real frame clock (what `fuzzy-swarm view` runs).
//!
//! [`SwarmLiveScenePlugin`] puts Rapier and the swarm plugin in `FixedUpdate` with the scene's
//! `dt`, so physics steps are decoupled from frames: Bevy's fixed loop takes as many steps
//! per frame as virtual time allows, and every step is the step `fuzzy-swarm run` takes.
//! Pause and speed are `Time<Virtual>`'s own (`pause`, `set_relative_speed`);
//! [`LiveScene::step_once`] takes single steps while paused; a [`RestartScene`] message
//! respawns the scene in a fresh Rapier context. The run stops after the scene's duration,
//! in the state the headless runner ends in.
//!
//! ```
//! use std::time::Duration;
//! use bevy::prelude::*;
//! use bevy::time::TimeUpdateStrategy;
//! use bevy_fuzzy_swarm::prelude::*;
//! use bevy_fuzzy_swarm::scene::{LivePlayback, LiveScene, SwarmLiveScenePlugin, SwarmScene};
//!
//! let scene = SwarmScene::parse(
//!     r#"(name: "pair", time: (dt: 0.02, duration: 1.0), swarms: [
//!         (name: "a", robots: 3, spawn: Grid(center: (200.0, 600.0), spacing: 40.0), goal: (1000.0, 600.0)),
//!     ])"#,
//!     "pair.ron",
//! )
//! .unwrap();
//! let mut app = App::new();
//! app.add_plugins((MinimalPlugins, TransformPlugin, SwarmLiveScenePlugin::new(scene)))
//!     // 60 frames a second of 0.02 s steps: 5 steps every 6 frames.
//!     .insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f64(1.0 / 60.0)));
//! app.finish();
//! app.cleanup();
//! while app.world().resource::<LiveScene>().playback(app.world()) != LivePlayback::Finished {
//!     app.update();
//! }
//! assert_eq!(app.world().resource::<SwarmClock>().step, 50);
//! ```

use crate::dim::rapier::plugin::RapierContextInitialization;
use crate::dim::rapier::prelude::*;
use bevy::ecs::schedule::SingleThreadedExecutor;
use bevy::prelude::*;

use super::{SwarmScene, spawn_scene};
use crate::harness;
use crate::plugin::{
    ActiveContacts, ContactLedger, MetricsSettings, NonFiniteForces, Obstacle, Robot, Swarm,
    SwarmClock, SwarmMetricsPlugin, SwarmPlugins, SwarmSystems, Wall,
};

/// Plays a [`SwarmScene`] in `FixedUpdate`: Rapier (zero gravity,
/// [`LENGTH_UNIT`](harness::LENGTH_UNIT)), [`SwarmPlugins`], `Time<Fixed>` of the
/// scene's `dt`, and the scene spawned when the app finishes building. Add it instead of
/// `RapierPhysicsPlugin` and `SwarmPlugins` (it adds both).
///
/// `FixedUpdate` runs on the single-threaded executor: a step of a few hundred robots is
/// shorter than the multi-threaded executor's hand-offs.
#[derive(Debug, Clone)]
pub struct SwarmLiveScenePlugin {
    scene: SwarmScene,
    steps: Option<u64>,
}

impl SwarmLiveScenePlugin {
    /// Plays `scene` for its duration.
    pub fn new(scene: SwarmScene) -> Self {
        Self { scene, steps: None }
    }

    /// Stops after `steps` physics steps instead.
    pub fn with_steps(mut self, steps: u64) -> Self {
        self.steps = Some(steps);
        self
    }
}

/// The scene being played.
#[derive(Resource, Debug, Clone)]
pub struct LiveScene {
    /// The scene.
    pub scene: SwarmScene,
    /// The run stops after this many steps (the scene's duration over `dt`, as `run`
    /// counts them).
    pub total_steps: u64,
    /// The swarm entities, in file order (they change when the scene restarts).
    pub swarms: Vec<Entity>,
}

/// Where a live scene stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LivePlayback {
    /// Steps are being taken as virtual time passes.
    Running,
    /// `Time<Virtual>` is paused.
    Paused,
    /// All [`LiveScene::total_steps`] are done.
    Finished,
}

/// Takes one more physics step in the next frame's fixed loop, also while `Time<Virtual>`
/// is paused: it adds one timestep to `Time<Fixed>`'s overstep, and the fixed loop runs
/// once per timestep of overstep.
pub fn step_once(fixed: &mut Time<Fixed>) {
    let timestep = fixed.timestep();
    fixed.accumulate_overstep(timestep);
}

impl LiveScene {
    /// Running, paused or finished.
    pub fn playback(&self, world: &World) -> LivePlayback {
        if world.resource::<SwarmClock>().step >= self.total_steps {
            LivePlayback::Finished
        } else if world.resource::<Time<Virtual>>().is_paused() {
            LivePlayback::Paused
        } else {
            LivePlayback::Running
        }
    }
}

/// Send it to respawn the scene from its start: a fresh Rapier context, a zero clock and an
/// empty ledger, so the run that follows is the run of a fresh start.
#[derive(Message, Debug, Clone, Copy, Default)]
pub struct RestartScene;

impl Plugin for SwarmLiveScenePlugin {
    fn build(&self, app: &mut App) {
        let time = &self.scene.time;
        let total_steps = self
            .steps
            .unwrap_or_else(|| (f64::from(time.duration) / f64::from(time.dt)).round() as u64);
        let substeps = time.substeps.max(1) as u32;
        let physics_dt = harness::physics_dt(time.dt, substeps);
        app.add_plugins(harness::rapier_plugin().in_fixed_schedule())
            .add_plugins(SwarmPlugins::default().in_fixed_schedule().with_substeps(substeps))
            .add_plugins(SwarmMetricsPlugin::in_schedule(FixedUpdate))
            .insert_resource(MetricsSettings {
                settle: time.settle,
                sample_every: time.record_every.max(1) as u64,
            })
            .insert_resource(TimestepMode::Fixed { dt: physics_dt, substeps: 1 })
            .insert_resource(Time::<Fixed>::from_seconds(f64::from(physics_dt)))
            .insert_resource(LiveScene {
                scene: self.scene.clone(),
                total_steps,
                swarms: Vec::new(),
            })
            .add_message::<RestartScene>()
            .configure_sets(
                FixedUpdate,
                (
                    PhysicsSet::SyncBackend,
                    PhysicsSet::StepSimulation,
                    PhysicsSet::Writeback,
                    SwarmSystems::Geometry,
                    SwarmSystems::Forces,
                    SwarmSystems::Actuate,
                    SwarmSystems::Clock,
                    SwarmSystems::Contacts,
                    SwarmSystems::Metrics,
                )
                    .run_if(steps_left),
            )
            .add_systems(PreUpdate, restart_on_request)
            .edit_schedule(FixedUpdate, |s| {
                s.set_executor(SingleThreadedExecutor::new());
            });
    }

    fn finish(&self, app: &mut App) {
        let world = app.world_mut();
        let swarms = spawn_scene(world, &self.scene);
        world.resource_mut::<LiveScene>().swarms = swarms;
    }
}

/// The run condition of every physics and swarm set: steps are left.
fn steps_left(live: Res<LiveScene>, clock: Res<SwarmClock>) -> bool {
    clock.step < live.total_steps
}

/// Despawns the scene and the Rapier context, resets the plugin's resources and spawns the
/// scene again.
fn restart_on_request(world: &mut World) {
    if world.resource_mut::<Messages<RestartScene>>().drain().count() == 0 {
        return;
    }
    let doomed: Vec<Entity> =
        world
            .query_filtered::<Entity, Or<(
                With<Swarm>,
                With<Robot>,
                With<Wall>,
                With<Obstacle>,
                With<RapierContextSimulation>,
            )>>()
            .iter(world)
            .collect();
    for entity in doomed {
        // A swarm's robots go with it (linked spawn): some are already gone.
        let _ = world.try_despawn(entity);
    }
    if let Some(RapierContextInitialization::InitializeDefaultRapierContext {
        integration_parameters,
        rapier_configuration,
    }) = world.get_resource::<RapierContextInitialization>().cloned()
    {
        let mut simulation = RapierContextSimulation::default();
        simulation.integration_parameters = integration_parameters;
        world.spawn((
            Name::new("Rapier Context"),
            simulation,
            rapier_configuration,
            DefaultRapierContext,
        ));
    }
    world.insert_resource(SwarmClock::default());
    world.insert_resource(ContactLedger::default());
    world.insert_resource(ActiveContacts::default());
    world.insert_resource(NonFiniteForces::default());
    world.resource_mut::<Time<Fixed>>().discard_overstep(std::time::Duration::MAX);
    let scene = world.resource::<LiveScene>().scene.clone();
    let swarms = spawn_scene(world, &scene);
    world.resource_mut::<LiveScene>().swarms = swarms;
}
