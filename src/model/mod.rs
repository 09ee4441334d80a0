//! The paper's force model (§2.2) as pure functions over positions (and, for the per-pair
//! safe distance, the swarms' velocities).
//!
//! Everything here is written over nalgebra's [`SVector<f32, D>`](nalgebra::SVector), so it
//! holds in the paper's `n` dimensions; the plugin calls it with `D = 2`. Functions take
//! slices of positions and write into caller-owned output slices: nothing allocates per call.
//!
//! | paper | here |
//! |---|---|
//! | eq. 4–7, internal force | [`internal_forces`]; with per-pair `σ*_ij` from a [`Formation`], [`internal_forces_shaped`] |
//! | eq. 8–9, goal force | [`goal_force`], [`goal_force_along`] (through waypoints) |
//! | eq. 10–12, centroid and swarm radius | [`centroid`], [`swarm_radius`], [`SwarmDisc`] |
//! | eq. 13–14, effective distance | [`effective_distance`] (deviates, see there) |
//! | eq. 15–18, avoidance force | [`avoidance_force`], [`avoidance_forces`] ([`avoidance_force_sum`] for one swarm; eq. 17 deviates); per-pair `d*` [`pair_safe_distance`] |
//! | eq. 15–17 against obstacles (not in the paper) | [`obstacle_force`] |
//! | eq. 1–3, commanded velocity | [`commanded_velocity`] |
//!
//! Degenerate geometry never yields a NaN: coincident robots or centroids get a fixed,
//! documented direction, a robot at its goal gets no goal force, a one-robot swarm has
//! radius 0, an empty swarm has no disc. Any finite input gives a finite output.
//!
//! This module knows nothing of Bevy.

mod avoidance;
mod controllers;
mod dispatch;
mod formation;
mod geometry;
mod internal;
mod obstacle;
pub mod routing;

pub(crate) use avoidance::surely_beyond_safe_distance;
pub use avoidance::{
    AvoidanceReach, Passing, avoidance_force, avoidance_force_sum, avoidance_force_sum_among,
    avoidance_force_sum_seen, avoidance_forces, closing_speed, pair_safe_distance, tangent,
};
pub use controllers::{
    AvoidanceController, GoalController, InternalController, ObstacleController, PairDistance,
    PairSum, SwarmControllers,
};
pub use formation::{Formation, OPTIMAL_ASSIGNMENT_UP_TO, assign_slots, formation_template};
pub use geometry::{SwarmDisc, SwarmGap, centroid, effective_distance, swarm_radius};
pub use internal::{internal_forces, internal_forces_shaped, internal_forces_within};
pub use obstacle::obstacle_force;

use nalgebra::SVector;

/// The paper's goal force (eq. 8–9): `F_goal(|p_goal − p|)` along the unit vector from `p`
/// to the goal. A robot exactly at its goal gets no force (there is no direction to pull in).
pub fn goal_force<const D: usize>(
    position: &SVector<f32, D>,
    goal: &SVector<f32, D>,
    controller: &GoalController,
) -> SVector<f32, D> {
    goal_force_along(position, goal, 0.0, controller)
}

/// The goal force on a way to the goal through intermediate points: `F_goal(|aim − p| +
/// beyond)` along the unit vector from `p` to `aim`, the next point, `beyond` being the
/// length of the way from `aim` on to the goal. With `beyond = 0` and `aim` the goal it is
/// eq. 8–9; otherwise the robot is pulled as hard as the whole way left warrants, so it does
/// not slow down at every waypoint. A robot exactly at `aim` gets no force.
pub fn goal_force_along<const D: usize>(
    position: &SVector<f32, D>,
    aim: &SVector<f32, D>,
    beyond: f32,
    controller: &GoalController,
) -> SVector<f32, D> {
    match direction(position, aim) {
        Some((unit, distance)) => unit * controller.system.eval(distance + beyond.max(0.0)),
        None => SVector::zeros(),
    }
}

/// The commanded velocity (eq. 1–3): `f_int + f_goal + f_swarm + f_obs`, its length clamped
/// to `max_speed` (a negative or NaN `max_speed` is taken as 0).
pub fn commanded_velocity<const D: usize>(
    internal: &SVector<f32, D>,
    goal: &SVector<f32, D>,
    swarm: &SVector<f32, D>,
    obstacle: &SVector<f32, D>,
    max_speed: f32,
) -> SVector<f32, D> {
    let max_speed = if max_speed > 0.0 { max_speed } else { 0.0 };
    let sum = internal + goal + swarm + obstacle;
    match direction(&SVector::zeros(), &sum) {
        Some((unit, speed)) => unit * speed.min(max_speed),
        None => SVector::zeros(),
    }
}

/// Unit vector and distance from `from` to `to`, or `None` where they coincide (or an
/// input is not finite). Falls back to `f64` when the `f32` difference overflows, so any
/// finite input gives a finite direction and a distance saturated at `f32::MAX`.
#[inline]
pub(crate) fn direction<const D: usize>(
    from: &SVector<f32, D>,
    to: &SVector<f32, D>,
) -> Option<(SVector<f32, D>, f32)> {
    let offset = to - from;
    let distance = offset.norm();
    if distance > 0.0 && distance.is_finite() {
        let unit = offset / distance;
        if unit.iter().all(|c| c.is_finite()) {
            return Some((unit, distance));
        }
    }
    if distance == 0.0 {
        return None;
    }
    let offset = to.cast::<f64>() - from.cast::<f64>();
    let distance = offset.norm();
    if distance > 0.0 && distance.is_finite() {
        Some(((offset / distance).cast::<f32>(), distance.min(f64::from(f32::MAX)) as f32))
    } else {
        None
    }
}

/// The `axis`-th unit vector (a fixed direction for degenerate geometry).
#[inline]
pub(crate) fn axis<const D: usize>(axis: usize) -> SVector<f32, D> {
    let mut v = SVector::zeros();
    if D > axis {
        v[axis] = 1.0;
    }
    v
}

#[cfg(test)]
mod tests;
