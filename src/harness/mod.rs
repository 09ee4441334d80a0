//! A headless app for tests and batch runs: Rapier and the swarm plugin with a fixed step,
//! no window, one `update()` per physics step.
//!
//! This is what the crate's own integration tests use; use it for yours.
//!
//! ```
//! use bevy::prelude::*;
//! use bevy_fuzzy_swarm::harness::SwarmTestApp;
//! use bevy_fuzzy_swarm::prelude::*;
//!
//! let mut sim = SwarmTestApp::new(0.02);
//! let red = sim.spawn_swarm(
//!     SwarmSpec::new("red", Vec2::new(400.0, 0.0)).with_positions([Vec2::ZERO, Vec2::new(0.0, 40.0)]),
//! );
//! sim.run(100); // two simulated seconds
//! assert_eq!(sim.ledger().counts.total(), 0);
//! assert!(sim.state(red).centroid.x > 0.0);
//! ```

#[cfg(not(feature = "dim3"))]
pub mod soak;

use crate::dim::{Vect, position, translation};
use std::time::Duration;

use crate::dim::rapier::prelude::*;
use crate::dim::rapier::rapier::dynamics::IntegrationParameters;
use bevy::app::FixedMain;
use bevy::ecs::schedule::SingleThreadedExecutor;
use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;

use crate::prelude::*;
#[cfg(not(feature = "dim3"))]
use crate::scene::{SceneOptions, SwarmScene};

/// A headless Bevy app with `MinimalPlugins`, `TransformPlugin`, Rapier (zero gravity,
/// `TimestepMode::Fixed`) and [`SwarmPlugins`], where each [`step`](Self::step) is one
/// physics step.
pub struct SwarmTestApp {
    /// The app, for anything the helpers don't cover.
    pub app: App,
    ready: bool,
}

/// Rapier's length unit for scenes in the crate's units (a 1200 × 1200 field, robots of
/// radius 6–12; the paper's robots are points and it gives no units): ten scene units to the metre. It scales Rapier's tolerances (prediction
/// distance `0.002 × 10`, allowed penetration `0.001 × 10`) and its speed limit
/// (`400 × 10` units/s).
pub const LENGTH_UNIT: f32 = 10.0;

/// Applies `edit` to every schedule a frame of `MinimalPlugins` runs, the fixed pass's
/// included (`FixedMain` and each schedule it runs).
fn for_each_frame_schedule(app: &mut App, mut edit: impl FnMut(&mut Schedule)) {
    app.edit_schedule(First, &mut edit)
        .edit_schedule(PreUpdate, &mut edit)
        .edit_schedule(RunFixedMainLoop, &mut edit)
        .edit_schedule(FixedMain, &mut edit)
        .edit_schedule(FixedFirst, &mut edit)
        .edit_schedule(FixedPreUpdate, &mut edit)
        .edit_schedule(FixedUpdate, &mut edit)
        .edit_schedule(FixedPostUpdate, &mut edit)
        .edit_schedule(FixedLast, &mut edit)
        .edit_schedule(Update, &mut edit)
        .edit_schedule(PostUpdate, &mut edit)
        .edit_schedule(Last, &mut edit);
}

/// The length of one physics step when a step of `dt` is taken in `substeps` of them.
pub fn physics_dt(dt: f32, substeps: u32) -> f32 {
    dt / substeps.max(1) as f32
}

/// Runs one control step of an app built by [`headless_app`]: one update per physics step
/// ([`PhysicsSubsteps`] of them).
pub fn step_app(app: &mut App) {
    let substeps = app.world().get_resource::<PhysicsSubsteps>().map_or(1, |s| s.0.max(1));
    for _ in 0..substeps {
        app.update();
    }
}

/// Builds the headless app the harness and the runner use: zero gravity,
/// [`LENGTH_UNIT`], one fixed physics step of `dt / substeps` per update, and the plugin's
/// [`PhysicsSubsteps`] set to `substeps`, so that [`step_app`] runs one step of `dt` and the
/// contact pass sees the state after each physics step. Every frame schedule runs
/// single-threaded, and Bevy's [`StaticTransformOptimizations`] are off (a scene has no
/// transform hierarchy for them to skip).
pub fn headless_app(dt: f32, substeps: usize, plugin: SwarmPlugins) -> App {
    headless_app_with_threads(dt, substeps, plugin, None)
}

/// [`headless_app`] with `threads` compute threads (`None`: one per core) for the swarm
/// systems' parallel loops. Bevy's pools are per process: the first app of a process fixes
/// them.
pub fn headless_app_with_threads(
    dt: f32,
    substeps: usize,
    plugin: SwarmPlugins,
    threads: Option<usize>,
) -> App {
    let mut app = physics_app(dt, substeps, threads);
    app.add_plugins(plugin.with_substeps(substeps.max(1) as u32));
    app
}

/// [`headless_app`] without the swarm plugin: bare Rapier, for comparisons.
pub fn headless_physics_app(dt: f32, substeps: usize) -> App {
    physics_app(dt, substeps, None)
}

/// The Rapier context every scene runs in: zero gravity, [`LENGTH_UNIT`].
pub fn rapier_initialization() -> RapierContextInitialization {
    RapierContextInitialization::InitializeDefaultRapierContext {
        integration_parameters: IntegrationParameters { length_unit: LENGTH_UNIT, ..default() },
        rapier_configuration: RapierConfiguration {
            gravity: Vect::ZERO,
            ..RapierConfiguration::new(LENGTH_UNIT)
        },
    }
}

/// `RapierPhysicsPlugin` with [`rapier_initialization`], in `PostUpdate`.
pub fn rapier_plugin() -> RapierPhysicsPlugin<NoUserData> {
    RapierPhysicsPlugin::<NoUserData>::default().with_custom_initialization(rapier_initialization())
}

fn physics_app(dt: f32, substeps: usize, threads: Option<usize>) -> App {
    let dt = physics_dt(dt, substeps.max(1) as u32);
    let mut app = App::new();
    // Bevy's default gives IO and async compute a thread each first, which on two cores
    // leaves compute one: give compute a thread per core (or `threads`).
    let compute = threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .max(1);
    let mut pools = TaskPoolOptions::default();
    pools.compute.min_threads = compute;
    pools.compute.max_threads = compute;
    app.add_plugins((
        MinimalPlugins.set(TaskPoolPlugin { task_pool_options: pools }),
        TransformPlugin,
    ))
    .add_plugins(rapier_plugin())
    .insert_resource(TimestepMode::Fixed { dt, substeps: 1 })
    .insert_resource(PhysicsSubsteps(substeps.max(1) as u32))
    // One update is `dt` of virtual time and exactly one fixed pass, so Bevy clears
    // messages every update (it waits for a fixed pass before clearing them).
    .insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f32(dt)))
    .insert_resource(Time::<Fixed>::from_seconds(f64::from(dt)))
    // Scenes have no transform hierarchy (swarms are relationships, not parents): Bevy's
    // marking of dirty trees would only hand every frame to the task pool and back.
    .insert_resource(StaticTransformOptimizations::Disabled);
    // A step of a few hundred robots is far shorter than the multi-threaded executor's
    // hand-offs between threads (measured: 1.1 ms a step for the 33-robot paper scene, 0.12 ms
    // single-threaded), so every schedule of the frame runs on the calling thread. The task
    // pools keep their threads for the systems' own parallel loops.
    for_each_frame_schedule(&mut app, |s| {
        s.set_executor(SingleThreadedExecutor::new());
    });
    app
}

impl SwarmTestApp {
    /// A headless app stepping `dt` seconds per update, with the default plugin.
    pub fn new(dt: f32) -> Self {
        Self::with_plugin(dt, SwarmPlugins::default())
    }

    /// A headless app with a configured plugin.
    pub fn with_plugin(dt: f32, plugin: SwarmPlugins) -> Self {
        Self::with_substeps(dt, 1, plugin)
    }

    /// A headless app whose steps of `dt` are each `substeps` physics steps, with the
    /// contacts checked after every one of them.
    pub fn with_substeps(dt: f32, substeps: usize, plugin: SwarmPlugins) -> Self {
        Self { app: headless_app(dt, substeps, plugin), ready: false }
    }

    /// Shows the app's log on stderr at `level` and above (Bevy's `LogPlugin`; `RUST_LOG`
    /// overrides): the plugin's warnings, in a test that wants to see them. A process has one
    /// log subscriber, so only the first app to ask installs it.
    ///
    /// ```
    /// # use bevy_fuzzy_swarm::harness::SwarmTestApp;
    /// let sim = SwarmTestApp::new(0.02).with_log(bevy::log::Level::WARN);
    /// ```
    pub fn with_log(mut self, level: bevy::log::Level) -> Self {
        self.app.add_plugins(bevy::log::LogPlugin { level, ..Default::default() });
        self
    }

    /// The world.
    pub fn world(&self) -> &World {
        self.app.world()
    }

    /// The world, mutably.
    pub fn world_mut(&mut self) -> &mut World {
        self.app.world_mut()
    }

    /// Spawns a swarm.
    pub fn spawn_swarm(&mut self, spec: SwarmSpec) -> Entity {
        self.app.world_mut().spawn_swarm(spec)
    }

    /// Spawns a fixed circular obstacle.
    pub fn spawn_circle_obstacle(&mut self, center: Vect, radius: f32) -> Entity {
        self.app
            .world_mut()
            .spawn((
                Obstacle,
                RigidBody::Fixed,
                Collider::ball(radius),
                Transform::from_translation(translation(center)),
            ))
            .id()
    }

    /// Spawns a fixed wall: an axis-aligned box of `size` centred at `center`.
    pub fn spawn_wall(&mut self, center: Vect, size: Vect) -> Entity {
        self.app
            .world_mut()
            .spawn((
                Wall,
                RigidBody::Fixed,
                crate::dim::cuboid(size / 2.0),
                Transform::from_translation(translation(center)),
            ))
            .id()
    }

    /// One step of `dt` (its physics substeps, if any).
    pub fn step(&mut self) {
        self.make_ready();
        step_app(&mut self.app);
    }

    /// One physics step: one update, a substep when steps have several.
    pub fn physics_step(&mut self) {
        self.make_ready();
        self.app.update();
    }

    fn make_ready(&mut self) {
        if !self.ready {
            self.app.finish();
            self.app.cleanup();
            self.ready = true;
        }
    }

    /// `n` steps.
    pub fn run(&mut self, n: usize) {
        for _ in 0..n {
            self.step();
        }
    }

    /// Steps until `done` holds or `max_steps` have run; returns whether it held.
    pub fn run_until(&mut self, max_steps: usize, mut done: impl FnMut(&World) -> bool) -> bool {
        for _ in 0..max_steps {
            self.step();
            if done(self.world()) {
                return true;
            }
        }
        false
    }

    /// The contact ledger.
    pub fn ledger(&self) -> &ContactLedger {
        self.world().resource::<ContactLedger>()
    }

    /// What the plugin computed for a swarm.
    pub fn state(&self, swarm: Entity) -> SwarmState {
        *self.world().get::<SwarmState>(swarm).expect("not a swarm entity")
    }

    /// The swarm's robots, in joining order.
    pub fn robots(&self, swarm: Entity) -> Vec<Entity> {
        self.world().get::<SwarmMembers>(swarm).map(|m| m.robots().to_vec()).unwrap_or_default()
    }

    /// A robot's position.
    pub fn position(&self, robot: Entity) -> Vect {
        position(self.world().get::<Transform>(robot).expect("not a robot").translation)
    }

    /// A robot's velocity.
    pub fn velocity(&self, robot: Entity) -> Vect {
        self.world().get::<Velocity>(robot).expect("not a robot").linear
    }

    /// The simulated clock.
    pub fn clock(&self) -> SwarmClock {
        *self.world().resource::<SwarmClock>()
    }
}

/// The benchmarks' scene: `swarms` swarms of `per` robots (radius 5, 30 apart) in a ring,
/// each heading across it (`benches/swarm.rs`, `examples/step_cost.rs`).
#[cfg(not(feature = "dim3"))]
pub fn ring_scene(swarms: usize, per: usize) -> SwarmScene {
    let options = SceneOptions { max_robots: 100_000, ..SceneOptions::default() };
    SwarmScene::parse_with(&ring_scene_text(swarms, per), "ring.ron", &options)
        .expect("the ring scene is valid")
}

/// [`ring_scene`] as a scene file's text: `benches/scenes/ring_100x100.ron` and
/// `ring_10x1000.ron` hold it, for the runner's `--timings`.
#[cfg(not(feature = "dim3"))]
pub fn ring_scene_text(swarms: usize, per: usize) -> String {
    let side = (per as f32).sqrt().ceil();
    let ring = (swarms as f32 * side * 30.0 * 1.6 / std::f32::consts::TAU).max(side * 30.0) + 100.0;
    let size = 2.0 * ring + side * 30.0 + 200.0;
    let mut text = format!(
        "(\n    name: \"ring\",\n    world: (size: ({size}, {size})),\n    robot: (radius: 5.0),\n    \
         controllers: (internal: (desired_distance: 30.0)),\n    swarms: [\n"
    );
    for i in 0..swarms {
        let a = Vec2::from_angle(i as f32 * std::f32::consts::TAU / swarms as f32);
        let (c, g) = (Vec2::splat(size / 2.0) + a * ring, Vec2::splat(size / 2.0) - a * ring);
        text += &format!(
            "        (name: \"s{i}\", robots: {per}, spawn: Grid(center: ({}, {}), spacing: 30.0), goal: ({}, {})),\n",
            c.x, c.y, g.x, g.y
        );
    }
    text + "    ],\n)\n"
}

/// A crowd of one-robot swarms, the case of RVO2's and Menge's crowds and of a game's units
/// (`benches/scenes/crowd_*.ron`, `benches/swarm.rs`).
#[cfg(not(feature = "dim3"))]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Crowd {
    /// `n` robots evenly on a circle, 20 apart along it, each bound for its antipode
    /// (RVO2's Circle, as `scenes/rvo2/circle.ron` has it for 250).
    Circle(usize),
    /// Two square crowds of `n / 2` robots on a 25 grid crossing at right angles in the
    /// middle of the world, each robot bound for its place shifted across it.
    Crossing(usize),
}

/// [`Crowd`] as a scene file's text: radius-6 robots, each its own swarm, the crate's
/// defaults otherwise.
#[cfg(not(feature = "dim3"))]
pub fn crowd_scene_text(crowd: Crowd) -> String {
    let mut robots: Vec<(Vec2, Vec2)> = Vec::new();
    let (name, size) = match crowd {
        Crowd::Circle(n) => {
            let ring = (n as f32 * 20.0 / std::f32::consts::TAU).max(200.0);
            let size = (2.0 * ring + 400.0).round();
            let centre = Vec2::splat(size / 2.0);
            for i in 0..n {
                let a = Vec2::from_angle(i as f32 * std::f32::consts::TAU / n as f32) * ring;
                robots.push((centre + a, centre - a));
            }
            (format!("crowd-circle-{n}"), size)
        }
        Crowd::Crossing(n) => {
            let side = ((n / 2) as f32).sqrt().ceil() as usize;
            let span = side as f32 * 25.0;
            let size = (3.0 * span + 400.0).round();
            let centre = Vec2::splat(size / 2.0);
            for crowd in 0..2 {
                // West to east, then south to north; each crowd starts `span` before the centre.
                let (along, across) = match crowd {
                    0 => (Vec2::X, Vec2::Y),
                    _ => (Vec2::Y, Vec2::X),
                };
                for k in 0..n / 2 + (n % 2) * crowd {
                    let (row, col) = ((k / side) as f32, (k % side) as f32);
                    let offset = across * (col - side as f32 / 2.0) * 25.0
                        + along * (row - side as f32 / 2.0) * 25.0;
                    let start = centre - along * (span + 100.0) + offset;
                    robots.push((start, start + along * 2.0 * (span + 100.0)));
                }
            }
            (format!("crowd-crossing-{n}"), size)
        }
    };
    let mut text = format!(
        "(\n    name: \"{name}\",\n    world: (size: ({size}, {size}), walls: false),\n    \
         time: (duration: 60.0),\n    robot: (radius: 6.0),\n    swarms: [\n"
    );
    for (i, (p, g)) in robots.iter().enumerate() {
        text += &format!(
            "        (name: \"a{i}\", robots: 1, spawn: Points([({:.2}, {:.2})]), goal: ({:.2}, {:.2})),\n",
            p.x, p.y, g.x, g.y
        );
    }
    text + "    ],\n)\n"
}
