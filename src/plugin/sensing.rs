//! [`Sensing`]: how far robots sense the other swarms, their swarm-mates and the obstacles.

use bevy::prelude::*;
use serde::{Deserialize, Serialize};

/// How far robots sense (every range unlimited by default: the same bits as without the
/// resource). A scene's `sensing: (..)` sets it.
///
/// - `swarm_range`: a swarm reacts only to the swarms whose covering disc (its robots' bodies)
///   comes within this gap of its own; eq. 18 sums over those.
/// - `robot_range`: a robot senses the robots of its own swarm only within this distance
///   (centre to centre): eq. 7 sums over them, and the pair weights count them in place of the
///   swarm's `N − 1` ([`internal_forces_within`](crate::model::internal_forces_within)). ORCA's
///   neighbour distance is capped by it too.
/// - `obstacle_range`: a robot's obstacle force feels only the colliders whose surface is
///   within this gap of its body (the obstacle force acts within `d*_obs` anyway, so a range
///   beyond it changes nothing).
///
/// Routing still plans on the whole map: a map is known in advance, sensing is what a robot
/// perceives as it goes.
#[derive(Resource, Reflect, Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[reflect(Resource, Default)]
pub struct Sensing {
    /// The largest gap between two swarms' covering discs at which one reacts to the other.
    pub swarm_range: f32,
    /// The largest distance from a robot to a swarm-mate it senses.
    pub robot_range: f32,
    /// The largest gap from a robot's body to an obstacle it senses.
    pub obstacle_range: f32,
}

impl Default for Sensing {
    fn default() -> Self {
        Self::UNLIMITED
    }
}

impl Sensing {
    /// Every range unlimited (the default).
    pub const UNLIMITED: Sensing = Sensing {
        swarm_range: f32::INFINITY,
        robot_range: f32::INFINITY,
        obstacle_range: f32::INFINITY,
    };
}
