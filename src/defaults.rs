//! The crate's tuned defaults: the robot and the three controllers that scenes fall back to.
//!
//! The paper gives no numbers. These are in scene units (the paper's 1200 × 1200 field,
//! robots of radius 6–12) and seconds.
//!
//! - Internal: desired distance 40 (five radii of an 8-unit robot); strong repulsion when
//!   robots come closer than the desired distance, gentle attraction beyond it, normalised
//!   by `N − 1` so the same curve holds for 5 or 30 robots.
//! - Goal: rises with distance to 40 units/s at 600 units, so a swarm crosses the field
//!   in about a minute and slows as it arrives.
//! - Avoidance: acts below a safe gap of 100 between the swarms' covering discs, and
//!   grows to 80 units/s (above the goal speed) when they nearly touch.

use crate::fuzzy::Peaks;
use crate::model::{
    AvoidanceController, GoalController, InternalController, Passing, SwarmControllers,
};
use crate::plugin::Robot;

fn peaks(input: &[f32], output: &[f32]) -> Peaks {
    Peaks::new(input.to_vec(), output.to_vec()).expect("the default partitions are valid")
}

/// The default internal (formation) controller.
pub fn internal() -> InternalController {
    InternalController {
        desired_distance: 40.0,
        system: peaks(
            &[-32.0, -16.0, -6.0, 0.0, 6.0, 16.0, 32.0],
            &[-60.0, -30.0, -10.0, 0.0, 4.0, 8.0, 12.0],
        ),
        normalize: false,
    }
}

/// The default goal controller.
pub fn goal() -> GoalController {
    GoalController {
        system: peaks(&[0.0, 200.0, 400.0, 600.0], &[0.0, 13.333_333, 26.666_666, 40.0]),
    }
}

/// The default avoidance controller.
pub fn avoidance() -> AvoidanceController {
    AvoidanceController {
        safe_distance: 100.0,
        system: peaks(&[-100.0, -50.0, -20.0, 0.0], &[-80.0, -40.0, -12.0, 0.0]),
        passing: Passing::Right,
    }
}

/// The default controllers of a swarm.
pub fn controllers() -> SwarmControllers {
    SwarmControllers { internal: internal(), goal: goal(), avoidance: avoidance() }
}

/// The default robot.
pub fn robot() -> Robot {
    Robot::default()
}

/// The default arrival radius: a swarm has arrived when its centroid is this close to its goal.
pub const ARRIVAL_RADIUS: f32 = 30.0;
