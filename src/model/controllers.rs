use bevy::prelude::ReflectDefault;

use crate::fuzzy::Peaks;

use super::Passing;

/// Parameters of the internal (formation-keeping) force, eq. 4–7.
#[derive(Debug, Clone, PartialEq, bevy::reflect::Reflect)]
#[reflect(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serialize", derive(serde::Serialize, serde::Deserialize))]
pub struct InternalController {
    /// The desired distance `σ*` between two robots of the swarm.
    pub desired_distance: f32,
    /// `F_int(e)`, the Takagi–Sugeno system over `e = |p_i − p_j| − σ*` (positive attracts).
    pub system: Peaks,
    /// How the pair forces `f_ij` add up to robot `i`'s internal force.
    pub sum: PairSum,
}

/// How eq. 7 adds a robot's pair forces `f_ij` over the `N − 1` others.
///
/// The paper's plain sum grows with `N`, so no single curve holds for swarms of 5 and of
/// 500. Dividing the whole sum by `N − 1` fixes the attraction but also divides one near
/// neighbour's repulsion by `N − 1`: measured on a 1,000-robot grid, the swarm contracted from
/// spacing 40 to about 16 with thousands of intra-swarm contacts. [`PairSum::MeanAttraction`]
/// (the default) divides only the attraction: the pull toward the others is their mean, at
/// most the curve's largest output whatever `N`, while a neighbour closer than `σ*` repels
/// with the curve's full value, as it would in a swarm of two.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Default,
    serde::Serialize,
    serde::Deserialize,
    bevy::reflect::Reflect,
)]
pub enum PairSum {
    /// `f_i = Σ_j f_ij`, eq. 7 as the paper writes it.
    Sum,
    /// `f_i = Σ_j f_ij / (N − 1)`.
    Mean,
    /// Attracting pairs (`F_int(e_ij) > 0`) count `1/(N − 1)`, repelling pairs count fully.
    #[default]
    MeanAttraction,
}

impl PairSum {
    /// The weights of an attracting and of a repelling pair in a swarm of `n` robots.
    pub fn weights(self, n: usize) -> (f32, f32) {
        let mean = if n > 1 { 1.0 / (n - 1) as f32 } else { 1.0 };
        match self {
            PairSum::Sum => (1.0, 1.0),
            PairSum::Mean => (mean, mean),
            PairSum::MeanAttraction => (mean, 1.0),
        }
    }
}

/// Parameters of the goal force, eq. 8–9.
#[derive(Debug, Clone, PartialEq, bevy::reflect::Reflect)]
#[reflect(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serialize", derive(serde::Serialize, serde::Deserialize))]
pub struct GoalController {
    /// `F_goal(σ_goal)`, the Mamdani system over the distance to the goal.
    pub system: Peaks,
}

/// Parameters of the inter-swarm avoidance force, eq. 15–18.
#[derive(Debug, Clone, PartialEq, bevy::reflect::Reflect)]
#[reflect(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serialize", derive(serde::Serialize, serde::Deserialize))]
pub struct AvoidanceController {
    /// The safe distance `d*`: avoidance acts where the effective distance is below it.
    pub safe_distance: f32,
    /// `F_av(u) ≤ 0`, the Mamdani system over `u = d − d* < 0`.
    pub system: Peaks,
    /// Which side a swarm steps to when it meets another.
    pub passing: Passing,
}

/// Parameters of the obstacle-avoidance force ([`obstacle_force`](super::obstacle_force)),
/// the swarm avoidance force's form applied between each robot and each static collider.
#[derive(Debug, Clone, PartialEq, bevy::reflect::Reflect)]
#[reflect(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serialize", derive(serde::Serialize, serde::Deserialize))]
pub struct ObstacleController {
    /// The safe gap `d*_obs` between a robot's body and an obstacle's surface: the force acts
    /// where the gap is smaller.
    pub safe_distance: f32,
    /// `F_obs(u) ≤ 0`, the Mamdani system over `u = gap − d*_obs < 0`.
    pub system: Peaks,
    /// Which side a robot heading into an obstacle steps to.
    pub passing: Passing,
}

/// The controllers that steer one swarm.
#[derive(Debug, Clone, PartialEq, bevy::reflect::Reflect)]
#[reflect(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "serialize", derive(serde::Serialize, serde::Deserialize))]
pub struct SwarmControllers {
    /// Formation keeping (eq. 4–7).
    pub internal: InternalController,
    /// Goal attraction (eq. 8–9).
    pub goal: GoalController,
    /// Inter-swarm avoidance (eq. 15–18).
    pub avoidance: AvoidanceController,
    /// Obstacle avoidance (eq. 15–17 against static colliders).
    pub obstacle: ObstacleController,
}

impl Default for SwarmControllers {
    /// The crate's tuned defaults (see [`crate::defaults`] for how they were chosen).
    fn default() -> Self {
        crate::defaults::controllers()
    }
}
