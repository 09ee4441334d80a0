//! [`FuzzySwarmPlugin`]: the paper's fuzzy forces on Rapier rigid bodies, and true contacts.
//!
//! # Example
//!
//! ```
//! use bevy::prelude::*;
//! use bevy_fuzzy_swarm::prelude::*;
//! use bevy_rapier2d::prelude::*;
//!
//! let mut app = App::new();
//! app.add_plugins((MinimalPlugins, TransformPlugin))
//!     .add_plugins(RapierPhysicsPlugin::<NoUserData>::default())
//!     .add_plugins(FuzzySwarmPlugin::default())
//!     .insert_resource(TimestepMode::Fixed { dt: 0.02, substeps: 1 });
//! let swarm = app.world_mut().spawn_swarm(
//!     SwarmSpec::new("red", Vec2::new(500.0, 0.0))
//!         .with_positions([Vec2::new(0.0, 0.0), Vec2::new(40.0, 0.0), Vec2::new(20.0, 35.0)]),
//! );
//! app.finish();
//! app.cleanup();
//! for _ in 0..50 {
//!     app.update(); // one physics step of 0.02 s
//! }
//! let ledger = app.world().resource::<ContactLedger>();
//! assert_eq!(ledger.counts.total(), 0);
//! assert!(app.world().get::<SwarmState>(swarm).unwrap().centroid.x > 20.0);
//! ```
//!
//! # Scheduling
//!
//! The plugin runs in Rapier's schedule (`PostUpdate` unless you move both with
//! [`FuzzySwarmPlugin::in_schedule`] / [`RapierPhysicsPlugin::in_schedule`]), in the chained
//! [`SwarmSystems`] sets: `Geometry`, `Forces` and `Actuate` before
//! [`PhysicsSet::SyncBackend`], `Contacts` after [`PhysicsSet::Writeback`]. With
//! `TimestepMode::Fixed` every run of that schedule is one physics step of `dt`.
//!
//! # Related types
//!
//! [`Swarm`], [`Robot`], [`MemberOf`], [`SwarmMembers`], [`SwarmState`], [`RobotForces`],
//! [`ContactLedger`], [`ContactSettings`], [`ActiveContacts`], [`SwarmArrived`],
//! [`ContactStarted`], [`ContactEnded`], [`Actuation`], [`SwarmClock`], [`PhysicsSubsteps`].

mod clearance;
mod components;
mod contact_grid;
mod contacts;
mod forces;
mod metrics;
mod near_pairs;
mod obstacles;
mod orca;
mod robot_routes;
mod routes;
mod spawn;
mod timings;

use bevy::ecs::change_detection::Tick;
use bevy::ecs::intern::Interned;
use bevy::ecs::message::MessageRegistry;
use bevy::ecs::schedule::ScheduleLabel;
use bevy::ecs::system::SystemChangeTick;
use bevy::prelude::*;
use bevy_rapier2d::pipeline::ContactForceEvent;
use bevy_rapier2d::plugin::DefaultRapierContext;
use bevy_rapier2d::plugin::context::SimulationToRenderTime;
use bevy_rapier2d::prelude::*;

pub use components::{
    FormationTemplate, MemberOf, Obstacle, Robot, RobotForces, Swarm, SwarmColor, SwarmMembers,
    SwarmState, Wall,
};
pub use contacts::{
    ActiveContacts, Clearance, ContactCounts, ContactEnded, ContactEpisode, ContactEvent,
    ContactKind, ContactLedger, ContactPhase, ContactSettings, ContactStarted,
};
pub use forces::{NonFiniteForces, SwarmArrived};
pub use metrics::{MetricsSettings, SwarmMetrics, SwarmMetricsPlugin, distortion, pair_distances};
pub use orca::{OrcaActuation, OrcaSettings, SwarmController};
pub use robot_routes::{RobotProgress, RobotRoute, SIGHT_EVERY, STALL_SECONDS, home_radius};
pub use routes::{Route, RoutingSettings, WaypointReached, Waypoints};
pub use spawn::{SpawnSwarm, SwarmSpec};
pub use timings::{StepTimings, StepTimingsPlugin};

/// How the commanded velocity moves the rigid body (`docs/MODEL.md` §4). The plugin's force
/// goes to Rapier as an impulse of `F · dt` each physics step ([`ExternalImpulse`], added to
/// whatever the app put there), never through [`ExternalForce`], which stays the app's: a
/// game's wind or knockback on a robot adds up with the steering.
#[derive(Resource, Reflect, Debug, Clone, Copy, Default, PartialEq)]
#[reflect(Resource, Default)]
#[cfg_attr(feature = "serialize", derive(serde::Serialize, serde::Deserialize))]
pub enum Actuation {
    /// `F = clamp(m · (v_cmd − v) / τ, max_force)`: the body follows the commanded velocity
    /// with time constant `τ` and a real force limit (a departure from eq. 2's `v = f`, which
    /// is [`Actuation::Velocity`]).
    #[default]
    Tracking,
    /// `F = gain · v_cmd`, against the robot's linear damping (with
    /// `linear_damping = gain / mass` the body settles at `v_cmd`).
    Direct {
        /// Force per unit of commanded velocity.
        gain: f32,
    },
    /// The commanded velocity is set on the body before every physics step: for kinematic
    /// bodies (`RigidBody::KinematicVelocityBased`) and character-like robots, and for
    /// controllers that assume the chosen velocity is taken at once (ORCA).
    Velocity,
}

/// Steps and simulated time, advanced after every physics step (after Rapier's writeback).
#[derive(Resource, Reflect, Debug, Clone, Copy, Default, PartialEq)]
#[reflect(Resource, Default)]
#[cfg_attr(feature = "serialize", derive(serde::Serialize, serde::Deserialize))]
pub struct SwarmClock {
    /// Control steps completed (each of [`PhysicsSubsteps`] physics steps).
    pub step: u64,
    /// Physics steps done within the step in progress (0 between steps).
    pub substep: u32,
    /// Simulated seconds (accumulated in `f64`).
    pub time: f64,
}

impl SwarmClock {
    /// Simulated seconds as `f32`.
    pub fn seconds(&self) -> f32 {
        self.time as f32
    }

    /// The 1-based step the last physics step belonged to: [`step`](Self::step) after a
    /// whole step, `step + 1` part-way through one.
    pub fn step_in_progress(&self) -> u64 {
        self.step + u64::from(self.substep > 0)
    }
}

/// Physics steps per control step (default 1).
///
/// With `n > 1`, run Rapier with `TimestepMode::Fixed { dt: dt / n, substeps: 1 }` and the
/// schedule `n` times per control step (the [`harness`](crate::harness) and the runner do):
/// the swarm systems compute the forces on the first of the `n` physics steps and hold them
/// (as Rapier's own substeps hold a body's force), and contacts and clearance are checked
/// after every one of them. Rapier's internal `substeps` would hide all but the last state
/// from the contact pass.
#[derive(Resource, Reflect, Debug, Clone, Copy, PartialEq, Eq)]
#[reflect(Resource, Default)]
#[cfg_attr(feature = "serialize", derive(serde::Serialize, serde::Deserialize))]
pub struct PhysicsSubsteps(pub u32);

impl Default for PhysicsSubsteps {
    fn default() -> Self {
        Self(1)
    }
}

/// The plugin's system sets, chained in this order in Rapier's schedule.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SwarmSystems {
    /// Swarm centroids and radii (eq. 10–12), arrival; CCD for robots fast enough to tunnel.
    Geometry,
    /// Internal, goal and avoidance forces, commanded velocity (eq. 3–18).
    Forces,
    /// The actuator's force from the commanded velocity.
    Actuate,
    /// After the step: the clock, true contacts, clearance.
    Contacts,
    /// After a whole step: [`SwarmMetrics`] (with [`SwarmMetricsPlugin`]).
    Metrics,
}

/// Drives [`Swarm`]s of [`Robot`]s with the paper's fuzzy forces and keeps the
/// [`ContactLedger`]. Add it with (before or after) `RapierPhysicsPlugin`, in the same
/// schedule.
#[derive(Debug, Clone)]
pub struct FuzzySwarmPlugin {
    schedule: Interned<dyn ScheduleLabel>,
    actuation: Actuation,
    substeps: PhysicsSubsteps,
}

impl Default for FuzzySwarmPlugin {
    fn default() -> Self {
        Self {
            schedule: PostUpdate.intern(),
            actuation: Actuation::Tracking,
            substeps: PhysicsSubsteps::default(),
        }
    }
}

impl FuzzySwarmPlugin {
    /// Runs the swarm systems in `schedule` (it must be Rapier's; default `PostUpdate`).
    pub fn in_schedule(mut self, schedule: impl ScheduleLabel) -> Self {
        self.schedule = schedule.intern();
        self
    }

    /// Runs in `FixedUpdate`, matching `RapierPhysicsPlugin::in_fixed_schedule()`.
    pub fn in_fixed_schedule(self) -> Self {
        self.in_schedule(FixedUpdate)
    }

    /// Chooses the actuation (default [`Actuation::Tracking`]).
    pub fn with_actuation(mut self, actuation: Actuation) -> Self {
        self.actuation = actuation;
        self
    }

    /// `n` physics steps per control step ([`PhysicsSubsteps`]; default 1).
    pub fn with_substeps(mut self, n: u32) -> Self {
        self.substeps = PhysicsSubsteps(n.max(1));
        self
    }
}

/// Registers Rapier's messages exactly once with Bevy's message updates, so they are
/// cleared every frame: `RapierPhysicsPlugin` only inserts the storage, which would
/// otherwise grow for the whole run.
fn register_message_updates<M: Message>(app: &mut App) {
    let world = app.world_mut();
    MessageRegistry::deregister_messages::<M>(world);
    MessageRegistry::register_message::<M>(world);
}

impl Plugin for FuzzySwarmPlugin {
    fn build(&self, app: &mut App) {
        register_message_updates::<CollisionEvent>(app);
        register_message_updates::<ContactForceEvent>(app);
        register_message_updates::<MassModifiedEvent>(app);
        app.register_type::<Swarm>()
            .register_type::<crate::model::SwarmControllers>()
            .register_type::<crate::model::InternalController>()
            .register_type::<crate::model::GoalController>()
            .register_type::<crate::model::AvoidanceController>()
            .register_type::<crate::model::ObstacleController>()
            .register_type::<crate::model::PairSum>()
            .register_type::<crate::model::Passing>()
            .register_type::<crate::fuzzy::Peaks>()
            .register_type::<SwarmState>()
            .register_type::<SwarmColor>()
            .register_type::<MemberOf>()
            .register_type::<SwarmMembers>()
            .register_type::<Robot>()
            .register_type::<RobotForces>()
            .register_type::<Wall>()
            .register_type::<Obstacle>()
            .register_type::<ContactLedger>()
            .register_type::<ContactSettings>()
            .register_type::<Actuation>()
            .register_type::<SwarmClock>()
            .register_type::<NonFiniteForces>()
            .register_type::<PhysicsSubsteps>()
            .register_type::<Waypoints>()
            .register_type::<FormationTemplate>()
            .register_type::<Route>()
            .register_type::<RobotRoute>()
            .register_type::<RobotProgress>()
            .register_type::<RoutingSettings>()
            .init_resource::<RoutingSettings>()
            .add_message::<WaypointReached>()
            .insert_resource(self.actuation)
            .insert_resource(self.substeps)
            .init_resource::<SwarmClock>()
            .init_resource::<BeforeRapier>()
            .init_resource::<SwarmController>()
            .init_resource::<forces::GatheredSwarms>()
            .register_type::<SwarmController>()
            .init_resource::<ContactLedger>()
            .init_resource::<ContactSettings>()
            .init_resource::<NonFiniteForces>()
            .init_resource::<ActiveContacts>()
            .init_resource::<TimestepMode>()
            .add_message::<SwarmArrived>()
            .add_message::<ContactStarted>()
            .add_message::<ContactEnded>()
            .configure_sets(
                self.schedule,
                (SwarmSystems::Geometry, SwarmSystems::Forces, SwarmSystems::Actuate)
                    .chain()
                    .run_if(at_step_start)
                    .before(PhysicsSet::SyncBackend),
            )
            .configure_sets(
                self.schedule,
                SwarmSystems::Contacts.after(PhysicsSet::Writeback).after(SwarmSystems::Actuate),
            )
            .configure_sets(self.schedule, SwarmSystems::Metrics.after(SwarmSystems::Contacts))
            .add_systems(
                self.schedule,
                (
                    (
                        forces::refresh_edited_controllers,
                        forces::enable_ccd_for_fast_robots,
                        contacts::cover_tolerance_with_prediction,
                        forces::update_geometry,
                        routes::follow_routes,
                        robot_routes::follow_robot_routes,
                    )
                        .chain()
                        .in_set(SwarmSystems::Geometry),
                    (forces::compute_forces, orca::orca_velocities)
                        .chain()
                        .in_set(SwarmSystems::Forces),
                    forces::actuate.in_set(SwarmSystems::Actuate),
                    // Every physics step, also those of a step's substeps.
                    (forces::apply_actuation, note_before_rapier)
                        .chain()
                        .after(SwarmSystems::Actuate)
                        .before(PhysicsSet::SyncBackend),
                    (advance_clock, contacts::detect_contacts, warn_about_hidden_substeps)
                        .chain()
                        .in_set(SwarmSystems::Contacts)
                        // Ordered after the note even where Rapier's sets are empty (Rapier in
                        // another schedule), so the clock can tell.
                        .after(note_before_rapier),
                ),
            );
    }
}

/// The length of one physics step under `timestep` (for `Variable`, its upper bound).
pub(crate) fn step_dt(timestep: &TimestepMode) -> f32 {
    match *timestep {
        TimestepMode::Fixed { dt, .. } | TimestepMode::Interpolated { dt, .. } => dt,
        TimestepMode::Variable { max_dt, .. } => max_dt,
    }
}

/// The length of one control step: the forces computed at its start are held for it.
pub(crate) fn control_dt(timestep: &TimestepMode, substeps: PhysicsSubsteps) -> f32 {
    step_dt(timestep) * substeps.0.max(1) as f32
}

/// The swarm systems run on the first physics step of each control step.
fn at_step_start(clock: Res<SwarmClock>) -> bool {
    clock.substep == 0
}

/// What the clock needs from before Rapier's step in this pass: Rapier's render-time lag
/// (under `TimestepMode::Interpolated`) and the tick our systems had reached.
#[derive(Resource, Default)]
pub(crate) struct BeforeRapier {
    lag: f32,
    tick: Tick,
}

/// Notes [`BeforeRapier`] (runs every pass, after the actuation, before Rapier's sync).
fn note_before_rapier(
    mut before: ResMut<BeforeRapier>,
    contexts: Query<Option<&SimulationToRenderTime>, With<DefaultRapierContext>>,
    ticks: SystemChangeTick,
) {
    before.lag = contexts.single().ok().flatten().map_or(0.0, |t| t.diff);
    before.tick = ticks.this_run();
}

/// Advances [`SwarmClock`] by the physics steps Rapier really took in this pass: none while
/// its pipeline is paused, one under `Fixed` and `Variable` (of the time `Variable` took),
/// and under `Interpolated` as many as its loop ran (0, 1 or several, from its render-time
/// lag before and after). Says once if Rapier did not run between the plugin's systems (they
/// are in different schedules: one step a pass is counted then, as nothing better is known),
/// took several steps in one pass (the swarm systems and the contact pass then ran once for
/// all of them), or, under `Variable`, stepped less time than its schedule advanced (`max_dt`
/// below a pass of `FixedUpdate`: the simulation falls behind the app's clock).
#[allow(clippy::too_many_arguments)]
fn advance_clock(
    mut clock: ResMut<SwarmClock>,
    timestep: Res<TimestepMode>,
    substeps: Res<PhysicsSubsteps>,
    time: Res<Time>,
    before: Res<BeforeRapier>,
    contexts: Query<
        (&RapierConfiguration, Ref<SimulationToRenderTime>),
        With<DefaultRapierContext>,
    >,
    ticks: SystemChangeTick,
    mut warned: Local<(bool, bool, bool)>,
) {
    let Ok((config, lag)) = contexts.single() else { return };
    if !config.physics_pipeline_active {
        return;
    }
    // Rapier's step system, and only it, writes the render-time lag (when not paused).
    let rapier_ran = lag.last_changed().is_newer_than(before.tick, ticks.this_run());
    if !rapier_ran && !warned.0 {
        warned.0 = true;
        warn!(
            "Rapier did not run between the swarm systems: RapierPhysicsPlugin and \
             FuzzySwarmPlugin must be in the same schedule (FuzzySwarmPlugin::in_schedule or \
             in_fixed_schedule, as Rapier's); counting one step per pass meanwhile"
        );
    }
    let (steps, dt) = match *timestep {
        _ if !rapier_ran => (1, step_dt(&timestep)),
        TimestepMode::Fixed { dt, .. } => (1, dt),
        TimestepMode::Variable { max_dt, time_scale, .. } => {
            let wanted = time.delta_secs() * time_scale;
            if wanted > max_dt * 1.001 && !warned.2 {
                warned.2 = true;
                warn!(
                    "Rapier's TimestepMode::Variable caps each step at max_dt {max_dt} s while \
                     its schedule advances {wanted} s a pass: the simulation runs at {:.0} % of \
                     the app's time; in FixedUpdate set TimestepMode::Fixed {{ dt }} to \
                     Time<Fixed>'s timestep",
                    100.0 * max_dt / wanted
                );
            }
            (1, wanted.min(max_dt))
        }
        TimestepMode::Interpolated { dt, time_scale, .. } => {
            let after = lag.diff;
            let ran = ((before.lag + time.delta_secs() - after) / dt.max(f32::EPSILON)).round();
            (ran.max(0.0) as u32, dt * time_scale)
        }
    };
    if steps > 1 && !warned.1 {
        warned.1 = true;
        warn!(
            "Rapier took {steps} steps in one pass (TimestepMode::Interpolated): the swarm \
             forces and the contact pass ran once for them; use TimestepMode::Fixed, or both \
             plugins in FixedUpdate"
        );
    }
    for _ in 0..steps {
        clock.time += f64::from(dt);
        clock.substep += 1;
        if clock.substep >= substeps.0.max(1) {
            clock.substep = 0;
            clock.step += 1;
        }
    }
}

/// Says once that Rapier's own substeps hide states from the contact pass.
fn warn_about_hidden_substeps(timestep: Res<TimestepMode>, mut warned: Local<bool>) {
    let substeps = match *timestep {
        TimestepMode::Fixed { substeps, .. }
        | TimestepMode::Interpolated { substeps, .. }
        | TimestepMode::Variable { substeps, .. } => substeps,
    };
    if substeps > 1 && !*warned {
        *warned = true;
        warn!(
            "TimestepMode has {substeps} Rapier substeps: contacts are checked only after the \
             last of them; use FuzzySwarmPlugin::with_substeps({substeps}) with Rapier at dt / \
             {substeps} and one substep instead"
        );
    }
}
