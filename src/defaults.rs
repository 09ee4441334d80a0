//! The crate's tuned defaults: the robot and the four controllers that scenes fall back to.
//!
//! The paper gives no numbers. These are in scene units (the paper's 1200 × 1200 field,
//! robots of radius 6–12) and seconds.
//!
//! - Internal: desired distance five robot radii (40 for the default robot; a scene that gives
//!   `desired_distance` fixes it instead). Attraction is averaged over the `N − 1` others and
//!   repulsion is not ([`PairSum::MeanAttraction`]), so one curve holds for 1 or 1,000
//!   robots (averaging both let a 1,000-robot grid collapse to spacing 16). Attraction
//!   saturates at 10 beyond the desired distance, while repulsion grows steeply inside it (−150 at 28, −1200 at 16 between
//!   centres): one near neighbour outweighs the pull of all the others, which is what keeps
//!   large swarms free of intra-swarm contacts. (The original example curve, unnormalised with
//!   repulsion of only −60, let 12-robot grids collapse into contact while settling.)
//! - Goal: rises with distance to 40 units/s at 600 units, so a swarm crosses the field
//!   in about a minute and slows as it arrives.
//! - Avoidance: acts below a safe gap of 100 between the swarms' covering discs, and
//!   grows to 80 units/s (above the goal speed) when they nearly touch.
//!
//! - Obstacle: acts within 30 of an obstacle's surface and rises steeply (−30 at 20, −150 at
//!   10, −600 touching), so that no sum of the other forces pushes a robot into an obstacle
//!   (an earlier curve peaking at −90 let the swarms of the Blocks scene touch the blocks and
//!   the world's walls).
//!
//! Chosen by running every scene in `scenes/` (2 to 8 swarms of 5 to 25 robots, radii 6 to
//! 10, swarms of different sizes, and the obstacle scenes `obstacle_on_path`, `blocks`,
//! `warehouse`) with `fuzzy-swarm run`: all pass, the smallest inter-swarm clearance staying
//! above one robot radius (`tests/scenes.rs` asserts both). `tests/untuned_scenes.rs` checks
//! the same on generated scenes none of them was tuned on.

use crate::fuzzy::Peaks;
use crate::model::{
    AvoidanceController, GoalController, InternalController, ObstacleController, PairSum, Passing,
    SwarmControllers,
};
use crate::plugin::Robot;

fn peaks(input: &[f32], output: &[f32]) -> Peaks {
    Peaks::new(input.to_vec(), output.to_vec()).expect("the default partitions are valid")
}

/// Robot centres sit this many radii apart in a settled formation, unless a scene sets
/// `desired_distance`.
pub const DESIRED_DISTANCE_IN_RADII: f32 = 5.0;

/// The default desired distance `σ*` for robots of `radius`: five radii (40 for the default
/// robot), so the gap kept between neighbours, and the room the repulsion has to act in,
/// grows with the robots.
pub fn desired_distance(radius: f32) -> f32 {
    DESIRED_DISTANCE_IN_RADII * radius
}

/// The default internal (formation) controller (for the default robot).
pub fn internal() -> InternalController {
    InternalController {
        desired_distance: desired_distance(Robot::default().radius),
        system: peaks(
            &[-24.0, -18.0, -12.0, -6.0, 0.0, 10.0, 30.0],
            &[-1200.0, -500.0, -150.0, -20.0, 0.0, 6.0, 10.0],
        ),
        sum: PairSum::MeanAttraction,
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

/// The default obstacle controller.
pub fn obstacle() -> ObstacleController {
    ObstacleController {
        safe_distance: 30.0,
        system: peaks(&[-30.0, -20.0, -10.0, 0.0], &[-600.0, -150.0, -30.0, 0.0]),
        passing: Passing::Right,
    }
}

/// The default controllers of a swarm.
pub fn controllers() -> SwarmControllers {
    SwarmControllers {
        internal: internal(),
        goal: goal(),
        avoidance: avoidance(),
        obstacle: obstacle(),
    }
}

/// The default robot.
pub fn robot() -> Robot {
    Robot::default()
}

/// The default arrival radius: a swarm has arrived when its centroid is this close to its goal.
pub const ARRIVAL_RADIUS: f32 = 30.0;
