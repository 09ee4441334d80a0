use bevy::prelude::ReflectDefault;

use crate::fuzzy::Peaks;

use super::{Passing, SwarmGap};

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
    /// Once the swarm has arrived, every robot takes the goal force at the swarm's centroid
    /// (the swarm parks as one; a departure from the paper, whose robots keep their own goal
    /// distance: `false`).
    pub hold_at_goal: bool,
}

/// Parameters of the inter-swarm avoidance force, eq. 15–18.
#[derive(Debug, Clone, PartialEq, bevy::reflect::Reflect)]
#[reflect(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serialize", derive(serde::Serialize, serde::Deserialize))]
pub struct AvoidanceController {
    /// The safe distance `d*`: avoidance acts where the effective distance is below it. With
    /// a [`pair`](Self::pair) rule it is the distance the curve is written for instead: the
    /// pair's own `d*_ij` is then mapped onto it.
    pub safe_distance: f32,
    /// The per-pair safe distance `d*_ij`; `None`: `safe_distance` for every pair, as in the
    /// paper.
    pub pair: Option<PairDistance>,
    /// `F_av(u) ≤ 0`, the Mamdani system over `u = d − d* < 0`.
    pub system: Peaks,
    /// Which side a swarm steps to when it meets another.
    pub passing: Passing,
    /// How the distance `d` between two swarms is measured (eq. 14).
    pub distance: SwarmGap,
}

/// A safe distance scaled to each pair of swarms, the paper's `d*_{Csi,Csj}` (eq. 15):
///
/// ```text
/// d*_ij = max( swarm · (R_i + r_i + R_j + r_j) · min(1, v_ij / swarm_speed),
///              robot · (r_i + r_j) + closing_time · v_ij )
/// ```
///
/// with `R` the swarm radii, `r` their robots' radii and `v_ij ≥ 0` the speed at which the two
/// centroids close in (0 while they part or stand). Swarms closing in keep room in proportion
/// to their size; swarms at rest beside each other (parked at neighbouring goals) only their
/// robots' size, so they do not push each other off their goals; one-robot swarms avoid each
/// other as close as their robots and their closing speed warrant, so robots rushing at each
/// other still turn in time. The curve keeps its shape: `u = d − d*_ij` is read as
/// `u · d* / d*_ij`, `d*` being the controller's `safe_distance`, so a gap of 0 gives the
/// curve's value at `−d*` for every pair.
#[derive(Debug, Clone, Copy, PartialEq, bevy::reflect::Reflect)]
#[reflect(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serialize", derive(serde::Serialize, serde::Deserialize))]
pub struct PairDistance {
    /// Times the sum of the two swarms' covering radii `R + r`.
    pub swarm: f32,
    /// The closing speed from which the swarms' term counts in full (below it, in proportion;
    /// 0: always in full).
    pub swarm_speed: f32,
    /// Times the sum of the two swarms' robot radii.
    pub robot: f32,
    /// Seconds of closing speed added to the robots' term.
    pub closing_time: f32,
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
    /// How many seconds ahead a moving collider is seen: its gap is taken as shrunk by how
    /// far its velocity closes it in that time (fixed colliders are seen as they are).
    pub lookahead: f32,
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
