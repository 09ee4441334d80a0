//! [`Steering`]: what steers the robots around each other, chosen for the whole app
//! (the resource) or for one swarm ([`SwarmSteering`]).

use bevy::ecs::system::SystemParam;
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
    /// ORCA's settings, under [`Steering::Orca`].
    pub fn orca(&self) -> Option<&OrcaSettings> {
        match self {
            Self::Orca(settings) => Some(settings),
            _ => None,
        }
    }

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

/// One swarm's own [`Steering`], in place of the [`Steering`] resource for its robots: a game
/// can steer one squad with ORCA and the others with the fuzzy forces. Swarms without it take
/// the resource's.
///
/// A fuzzy swarm avoids every other swarm, whatever steers that one; an ORCA robot takes every
/// robot near it as a neighbour, with the velocity it has.
#[derive(Component, Reflect, Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[reflect(Component)]
pub struct SwarmSteering(pub Steering);

/// What steers each swarm: its [`SwarmSteering`], else the [`Steering`] resource.
#[derive(SystemParam)]
pub(crate) struct Steerings<'w, 's> {
    default: Res<'w, Steering>,
    own: Query<'w, 's, &'static SwarmSteering>,
}

impl Steerings<'_, '_> {
    /// The steering of `swarm` (the resource's for `None` or a swarm without its own).
    pub(crate) fn of(&self, swarm: Option<Entity>) -> Steering {
        match swarm.and_then(|s| self.own.get(s).ok()) {
            Some(own) => own.0,
            None => *self.default,
        }
    }

    /// Whether every swarm takes the resource's steering (no [`SwarmSteering`] anywhere).
    pub(crate) fn uniform(&self) -> bool {
        self.own.is_empty()
    }

    /// Whether some swarm may be steered as `pick` says: the resource's steering does, or a
    /// swarm's own.
    pub(crate) fn any(&self, pick: impl Fn(&Steering) -> bool) -> bool {
        pick(&self.default) || self.own.iter().any(|s| pick(&s.0))
    }
}

/// The [`Steering`] resource (default [`Steering::Fuzzy`]); insert another value to change
/// it, before or while the app runs, or give a swarm its own [`SwarmSteering`].
#[derive(Debug, Clone, Copy, Default)]
pub struct SwarmSteeringPlugin;

impl Plugin for SwarmSteeringPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<Steering>()
            .register_type::<Steering>()
            .register_type::<SwarmSteering>();
    }
}
