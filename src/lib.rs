//! Robot swarms steered by the three fuzzy forces of Nga & Dung (2026) — formation keeping
//! inside a swarm (eq. 4–7), attraction to a goal (eq. 8–9), avoidance between swarms
//! (eq. 13–18) — applied as forces on Rapier rigid bodies, with contacts decided by the
//! colliders' true distances.
//!
//! # Getting started
//!
//! Add Rapier and [`SwarmPlugins`](plugin::SwarmPlugins) to an app, spawn swarms with
//! [`SpawnSwarm::spawn_swarm`](plugin::SpawnSwarm), step, and read the
//! [`ContactLedger`](plugin::ContactLedger):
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
//! assert_eq!(app.world().resource::<ContactLedger>().counts.total(), 0);
//! assert!(app.world().get::<SwarmState>(swarm).unwrap().centroid.x > 20.0);
//! ```
//!
//! A robot is one component: `(Robot { .. }, MemberOf(swarm), Transform)` brings the
//! dynamic body, its ball collider, locked rotation, zero gravity and the actuator's
//! impulse. Scene files ([`scene::SwarmScene`]) describe whole worlds; with the `asset`
//! feature they load through Bevy's asset server.
//!
//! # Scheduling
//!
//! The plugins run in Rapier's schedule (`PostUpdate` unless both are moved with
//! `in_schedule` or `in_fixed_schedule`), in the chained
//! [`SwarmSystems`](plugin::SwarmSystems) sets: `Geometry` (swarm geometry, waypoints,
//! routes, each robot's own way where it needs one), `Forces`, `Actuate` before Rapier's
//! `PhysicsSet::SyncBackend`, `Clock` and `Contacts` after `PhysicsSet::Writeback`, then
//! `Metrics`. With `TimestepMode::Fixed` every run of that schedule is one physics step of
//! `dt`.
//!
//! [`SwarmPlugins`](plugin::SwarmPlugins) is a plugin group, one plugin a set or a concern
//! (the table is in [`plugin`]'s docs): a game leaves out contact accounting or routing with
//! `SwarmPlugins::default().build().disable::<SwarmContactsPlugin>()`.
//!
//! # Features
//!
//! | feature | default | what it adds |
//! |---|---|---|
//! | `asset` | yes | scene files as Bevy assets |
//! | `orca` | no | the ORCA baseline's solver (dodgy_2d) |
//! | `debug` | no | `SwarmDebugPlugin`, a gizmo overlay for games |
//! | `serialize` | no | serde on the components and resources |
//! | `viewer` | no | a window onto the simulation |
//!
//! # Contents
//!
//! - [`fuzzy`]: fuzzy sets and SISO systems (eq. 5–6, 9, 16), `.fis` and `.fll` import.
//! - [`model`]: the paper's forces and swarm geometry as pure functions, in any dimension.
//! - [`plugin`]: the Bevy plugin, its components, messages and the contact ledger.
//! - [`model::routing`]: the grid planner for routes round static colliders.
//! - [`scene`]: scene files, their validation, and spawning them.
//! - [`report`]: a headless run, its metrics, its report and trajectories.
//! - [`harness`]: a headless app for tests.
//!
//! The command line (`fuzzy-swarm run`, plots, sweeps) is a crate of its own in the same
//! repository (`cli/`), so a game that adds this crate compiles none of its dependencies.
//!
//! The repository's `docs/` folder has the long material: the model and its departures from
//! the paper, the scene format, the command line, contacts, testing and performance.
#![cfg_attr(docsrs, feature(doc_cfg))]
#![warn(missing_docs)]
// `unsafe` only in `model::dispatch` (runtime AVX2 dispatch; its reason is written there).
#![deny(unsafe_code)]

#[cfg(feature = "debug")]
pub mod debug;
pub mod defaults;
pub mod dim;
pub mod fuzzy;
pub mod harness;
pub mod model;
pub mod plugin;
pub mod report;
pub mod scene;
#[cfg(feature = "viewer")]
pub mod viewer;

/// The types a Bevy app needs: `use bevy_fuzzy_swarm::prelude::*;`.
pub mod prelude {
    pub use crate::fuzzy::{FuzzySpec, Peaks};
    pub use crate::model::{
        AvoidanceController, GoalController, InternalController, ObstacleController, PairSum,
        Passing, SwarmControllers,
    };
    pub use crate::plugin::{
        ActiveContacts, Actuation, Clearance, ContactCounts, ContactEnded, ContactEpisode,
        ContactEvent, ContactKind, ContactLedger, ContactPhase, ContactSettings, ContactStarted,
        EpisodeRetention, MemberOf, MetricsSettings, Noise, NonFiniteForces, Obstacle,
        OrcaActuation, OrcaSettings, Patrol, PhysicsSubsteps, Robot, RobotForces, RobotProgress,
        RobotRest, RobotRoute, RobotSleep, Route, RoutingSettings, Sensing, SpawnSwarm, Steering,
        StepTimings, Swarm, SwarmActuationPlugin, SwarmArrived, SwarmClock, SwarmClockPlugin,
        SwarmColor, SwarmContactsPlugin, SwarmForcesPlugin, SwarmGeometryPlugin, SwarmMembers,
        SwarmMetrics, SwarmMetricsPlugin, SwarmOrcaPlugin, SwarmPatrolPlugin, SwarmPlugins,
        SwarmRoutingPlugin, SwarmSpec, SwarmState, SwarmSteering, SwarmSteeringPlugin,
        SwarmSystems, SwarmTimingsPlugin, Wall, WaypointReached, Waypoints,
    };
    #[cfg(feature = "asset")]
    pub use crate::scene::{PartOfScene, SceneParts, SwarmScenePlugin, SwarmSceneRoot};
    pub use crate::scene::{SwarmScene, spawn_scene};
}

/// The README's examples compile (they are doc tests of this hidden item).
#[cfg(all(doctest, not(feature = "dim3")))]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
