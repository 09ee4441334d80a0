//! [`Steering`]: what steers the robots around each other, chosen for the whole app.

use bevy::prelude::*;
use serde::{Deserialize, Serialize};

use super::{Actuation, OrcaActuation, OrcaSettings};

/// What steers the robots around each other: the paper's fuzzy avoidance (default), ORCA,
/// or nothing (goal force only), for comparisons on the same scenes.
#[derive(Resource, Debug, Clone, Copy, Default, PartialEq, Reflect, Serialize, Deserialize)]
#[reflect(Resource, Default)]
pub enum Steering {
    /// Internal + goal + fuzzy avoidance forces (eq. 3).
    #[default]
    Fuzzy,
    /// ORCA: the preferred velocity is the fuzzy internal plus goal velocity (the goal force
    /// following the same waypoints and routes), and ORCA picks the nearest velocity that
    /// avoids the `max_neighbors` nearest robots (of any swarm, its own included) for
    /// `time_horizon` seconds and every static collider for `time_horizon_obst` seconds.
    Orca(OrcaSettings),
    /// The goal force only: no formation keeping, no avoidance.
    GoalOnly,
}

impl Steering {
    /// The actuation robots get under this controller: the plugin's, except under ORCA with
    /// [`OrcaActuation::Velocity`].
    pub fn actuation(&self, plugin: Actuation) -> Actuation {
        match self {
            Self::Orca(OrcaSettings { actuation: OrcaActuation::Velocity, .. }) => {
                Actuation::Velocity
            }
            _ => plugin,
        }
    }
}

/// The [`Steering`] resource (default [`Steering::Fuzzy`]); insert another value to change
/// it, before or while the app runs.
#[derive(Debug, Clone, Copy, Default)]
pub struct SwarmSteeringPlugin;

impl Plugin for SwarmSteeringPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<Steering>().register_type::<Steering>();
    }
}
