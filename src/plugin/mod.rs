//! [`SwarmPlugins`]: the paper's fuzzy forces on Rapier rigid bodies, and true contacts.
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
//!     .add_plugins(SwarmPlugins::default())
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
//! The plugins run in Rapier's schedule (`PostUpdate` unless you move both with
//! [`SwarmPlugins::in_schedule`] / [`RapierPhysicsPlugin::in_schedule`](crate::dim::rapier::plugin::RapierPhysicsPlugin::in_schedule)), in the chained
//! [`SwarmSystems`] sets: `Geometry`, `Forces` and `Actuate` before
//! [`PhysicsSet::SyncBackend`](crate::dim::rapier::plugin::PhysicsSet::SyncBackend), `Clock` and `Contacts` after [`PhysicsSet::Writeback`](crate::dim::rapier::plugin::PhysicsSet::Writeback), then
//! `Metrics`. With `TimestepMode::Fixed` every run of that schedule is one physics step of
//! `dt`.
//!
//! # The plugins
//!
//! [`SwarmPlugins`] is a plugin group, one plugin a set or a concern, so a game can leave out
//! what it does not want:
//!
//! | plugin | what it runs | may be left out |
//! |---|---|---|
//! | [`SwarmClockPlugin`] | the sets' order, [`SwarmClock`], [`PhysicsSubsteps`] (`Clock`) | no |
//! | [`SwarmGeometryPlugin`] | centroids, radii, arrival, CCD for fast robots (`Geometry`) | no |
//! | [`SwarmSteeringPlugin`] | the [`Steering`] choice (a swarm's own: [`SwarmSteering`]) | yes: the plugins that read it insert the default |
//! | [`SwarmForcesPlugin`] | the fuzzy forces and commanded velocities (`Forces`) | no |
//! | [`SwarmOrcaPlugin`] | ORCA's velocities under [`Steering::Orca`] (`Forces`) | yes |
//! | [`SwarmActuationPlugin`] | the actuator, Rapier's impulses (`Actuate`) | no |
//! | [`SwarmRoutingPlugin`] | waypoints, routes round obstacles, each robot's own way (`Geometry`) | yes: swarms steer straight at their goals |
//! | [`SwarmPatrolPlugin`] | obstacles moved by a [`Patrol`] (every physics step, before Rapier's) | yes: a `Patrol` body stays put |
//! | [`SwarmContactsPlugin`] | the [`ContactLedger`], contact messages and events (`Contacts`) | yes: no contact accounting |
//!
//! ```
//! # use bevy::prelude::*;
//! # use bevy_fuzzy_swarm::prelude::*;
//! # use bevy_rapier2d::prelude::*;
//! # let mut app = App::new();
//! app.add_plugins(SwarmPlugins::default().build().disable::<SwarmContactsPlugin>());
//! ```
//!
//! [`SwarmMetricsPlugin`] and [`SwarmTimingsPlugin`] are not in the group: add them for the
//! run's metrics and the sets' timings.
//!
//! # Related types
//!
//! [`Swarm`], [`Robot`], [`MemberOf`], [`SwarmMembers`], [`SwarmState`], [`RobotForces`],
//! [`ContactLedger`], [`ContactSettings`], [`ActiveContacts`], [`SwarmArrived`],
//! [`ContactStarted`], [`ContactEnded`], [`Actuation`], [`SwarmClock`], [`PhysicsSubsteps`].

use bevy::app::PluginGroupBuilder;
use bevy::ecs::intern::Interned;
use bevy::ecs::schedule::ScheduleLabel;
use bevy::prelude::*;

/// The part of [`SwarmPlugins`] that runs systems: the schedule they run in (Rapier's). Alone,
/// each runs in `PostUpdate`; [`SwarmPlugins::in_schedule`] sets all of them.
macro_rules! schedule_plugin {
    ($(#[$doc:meta])* $name:ident) => {
        $(#[$doc])*
        #[derive(Debug, Clone)]
        pub struct $name {
            pub(super) schedule: bevy::ecs::intern::Interned<dyn bevy::ecs::schedule::ScheduleLabel>,
        }

        impl Default for $name {
            fn default() -> Self {
                Self { schedule: bevy::ecs::schedule::ScheduleLabel::intern(&bevy::prelude::PostUpdate) }
            }
        }

        impl $name {
            /// Runs its systems in `schedule` (Rapier's).
            pub fn in_schedule(schedule: impl bevy::ecs::schedule::ScheduleLabel) -> Self {
                Self { schedule: bevy::ecs::schedule::ScheduleLabel::intern(&schedule) }
            }
        }
    };
}

mod actuation;
mod clearance;
mod clock;
mod components;
mod contact_grid;
mod contacts;
mod dense_grid;
mod forces;
mod geometry;
mod metrics;
mod near_pairs;
mod noise;
mod obstacles;
mod orca;
mod patrol;
mod robot_routes;
mod routes;
mod sensing;
mod spawn;
mod steering;
mod timings;

pub use actuation::{Actuation, NonFiniteForces, RobotRest, RobotSleep, SwarmActuationPlugin};
pub use clock::{PhysicsSubsteps, SwarmClock, SwarmClockPlugin};
pub(crate) use clock::{control_dt, step_dt};
pub use components::{
    FormationTemplate, MemberOf, Obstacle, Robot, RobotForces, Swarm, SwarmColor, SwarmMembers,
    SwarmState, Wall,
};
pub use contacts::{
    ActiveContacts, Clearance, ContactCounts, ContactEnded, ContactEpisode, ContactEvent,
    ContactKind, ContactLedger, ContactPhase, ContactSettings, ContactStarted, EpisodeRetention,
    SwarmContactsPlugin,
};
pub(crate) use forces::PARALLEL_PAIRS;
pub use forces::SwarmForcesPlugin;
pub use geometry::{SwarmArrived, SwarmGeometryPlugin};
pub use metrics::{MetricsSettings, SwarmMetrics, SwarmMetricsPlugin, distortion, pair_distances};
pub use noise::Noise;
pub use orca::{OrcaActuation, OrcaSettings, SwarmOrcaPlugin};
pub use patrol::{Patrol, SwarmPatrolPlugin};
pub use robot_routes::{RobotProgress, RobotRoute, SIGHT_EVERY, STALL_SECONDS, home_radius};
pub use routes::{
    REPLAN_SECONDS, Route, RoutingSettings, SwarmRoutingPlugin, WaypointReached, Waypoints,
};
pub use sensing::Sensing;
pub use spawn::{SpawnSwarm, SwarmSpec};
pub use steering::{Steering, SwarmSteering, SwarmSteeringPlugin};
pub use timings::{StepTimings, SwarmTimingsPlugin};

/// The plugin's system sets, chained in this order in Rapier's schedule.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SwarmSystems {
    /// Swarm centroids and radii (eq. 10–12), arrival, routes; CCD for robots fast enough to
    /// tunnel.
    Geometry,
    /// Internal, goal and avoidance forces, commanded velocity (eq. 3–18).
    Forces,
    /// The actuator's force from the commanded velocity.
    Actuate,
    /// After the physics step: [`SwarmClock`] advanced by the steps Rapier took.
    Clock,
    /// After the clock: true contacts and clearance, into the [`ContactLedger`].
    Contacts,
    /// After a whole step: [`SwarmMetrics`] (with [`SwarmMetricsPlugin`]).
    Metrics,
}

/// Drives [`Swarm`]s of [`Robot`]s with the paper's fuzzy forces and keeps the
/// [`ContactLedger`]: every plugin of the table in the [module docs](self). Add it with
/// (before or after) `RapierPhysicsPlugin`, in the same schedule.
#[derive(Debug, Clone)]
pub struct SwarmPlugins {
    schedule: Interned<dyn ScheduleLabel>,
    actuation: Actuation,
    substeps: PhysicsSubsteps,
    sleep: RobotSleep,
}

impl Default for SwarmPlugins {
    fn default() -> Self {
        Self {
            schedule: PostUpdate.intern(),
            actuation: Actuation::Tracking,
            substeps: PhysicsSubsteps::default(),
            sleep: RobotSleep::default(),
        }
    }
}

impl SwarmPlugins {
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

    /// Lets robots at rest fall asleep ([`RobotSleep`]; default off, because it changes
    /// results).
    pub fn with_sleeping(mut self, allowed: bool) -> Self {
        self.sleep = RobotSleep { allowed, ..default() };
        self
    }

    /// `n` physics steps per control step ([`PhysicsSubsteps`]; default 1).
    pub fn with_substeps(mut self, n: u32) -> Self {
        self.substeps = PhysicsSubsteps(n.max(1));
        self
    }
}

impl PluginGroup for SwarmPlugins {
    fn build(self) -> PluginGroupBuilder {
        let schedule = self.schedule;
        PluginGroupBuilder::start::<Self>()
            .add(SwarmClockPlugin { schedule, substeps: self.substeps })
            .add(SwarmGeometryPlugin { schedule })
            .add(SwarmSteeringPlugin)
            .add(SwarmForcesPlugin { schedule })
            .add(SwarmOrcaPlugin { schedule })
            .add(SwarmActuationPlugin { schedule, actuation: self.actuation, sleep: self.sleep })
            .add(SwarmRoutingPlugin { schedule })
            .add(SwarmPatrolPlugin { schedule })
            .add(SwarmContactsPlugin { schedule })
    }
}
