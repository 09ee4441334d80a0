use crate::fuzzy::Peaks;

use super::Passing;

/// Parameters of the internal (formation-keeping) force, eq. 4–7.
#[derive(Debug, Clone, PartialEq)]
pub struct InternalController {
    /// The desired distance `σ*` between two robots of the swarm.
    pub desired_distance: f32,
    /// `F_int(e)`, the Takagi–Sugeno system over `e = |p_i − p_j| − σ*` (positive attracts).
    pub system: Peaks,
    /// Divide `Σ_j f_ij` by `N − 1`, so one controller tunes swarms of any size.
    pub normalize: bool,
}

/// Parameters of the goal force, eq. 8–9.
#[derive(Debug, Clone, PartialEq)]
pub struct GoalController {
    /// `F_goal(σ_goal)`, the Mamdani system over the distance to the goal.
    pub system: Peaks,
}

/// Parameters of the inter-swarm avoidance force, eq. 15–18.
#[derive(Debug, Clone, PartialEq)]
pub struct AvoidanceController {
    /// The safe distance `d*`: avoidance acts where the effective distance is below it.
    pub safe_distance: f32,
    /// `F_av(u) ≤ 0`, the Mamdani system over `u = d − d* < 0`.
    pub system: Peaks,
    /// Which side a swarm steps to when it meets another.
    pub passing: Passing,
}

/// The three controllers that steer one swarm.
#[derive(Debug, Clone, PartialEq)]
pub struct SwarmControllers {
    /// Formation keeping (eq. 4–7).
    pub internal: InternalController,
    /// Goal attraction (eq. 8–9).
    pub goal: GoalController,
    /// Inter-swarm avoidance (eq. 15–18).
    pub avoidance: AvoidanceController,
}

impl Default for SwarmControllers {
    /// The crate's tuned defaults (see [`crate::defaults`] for how they were chosen).
    fn default() -> Self {
        crate::defaults::controllers()
    }
}
