#![doc = include_str!("../README.md")]
#![warn(missing_docs)]
// `unsafe` only in `model::dispatch` (runtime AVX2 dispatch; its reason is written there).
#![deny(unsafe_code)]

#[cfg(feature = "debug")]
pub mod debug;
pub mod defaults;
pub mod fuzzy;
pub mod harness;
pub mod model;
pub mod plugin;
pub mod report;
pub mod routing;
pub mod scene;
pub mod sweep;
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
        ContactKind, ContactLedger, ContactSettings, ContactStarted, FuzzySwarmPlugin, MemberOf,
        MetricsSettings, NonFiniteForces, Obstacle, OrcaActuation, OrcaSettings, PhysicsSubsteps,
        Robot, RobotForces, Route, RoutingSettings, SpawnSwarm, StepTimings, StepTimingsPlugin,
        Swarm, SwarmArrived, SwarmClock, SwarmColor, SwarmController, SwarmMembers, SwarmMetrics,
        SwarmMetricsPlugin, SwarmSpec, SwarmState, SwarmSystems, Wall, WaypointReached, Waypoints,
    };
    #[cfg(feature = "asset")]
    pub use crate::scene::{PartOfScene, SceneParts, SwarmScenePlugin, SwarmSceneRoot};
    pub use crate::scene::{SwarmScene, spawn_scene};
}
