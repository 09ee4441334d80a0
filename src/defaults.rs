//! The crate's tuned defaults: the robot and the four controllers that scenes fall back to.
//!
//! The paper gives no numbers; these are in the crate's scene units (a 1200 × 1200 field,
//! robots of radius 6–12) and seconds. In short:
//!
//! - Internal: desired distance five robot radii; attraction averaged over the `N − 1` others
//!   ([`PairSum::MeanAttraction`]) and saturating at 10; repulsion steep inside it (−150 at
//!   28, −1200 at 16 between centres).
//! - Goal: rises with distance to 40 units/s at 600 units.
//! - Avoidance: a safe gap for each pair of swarms ([`PairDistance`]): 0.625 times their
//!   covering radii while they close in, or half their robots' radii plus two seconds of
//!   their closing speed, whichever is larger; the curve reaches −250 when the discs touch.
//! - Obstacle: acts within 30 of a surface and rises to −1,500 touching.
//!
//! How each was chosen, on which scenes, and what the alternatives did: the repository's
//! `docs/tuning.md`. Where the crate departs from the paper's form: `docs/MODEL.md`.

use crate::fuzzy::Peaks;
use crate::model::{
    AvoidanceController, GoalController, InternalController, ObstacleController, PairDistance,
    PairSum, Passing, SwarmControllers, SwarmGap,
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
        hold_at_goal: true,
    }
}

/// The default per-pair safe distance (see the module's notes for how it was chosen).
pub fn pair_distance() -> PairDistance {
    PairDistance { swarm: 0.625, swarm_speed: 10.0, robot: 0.5, closing_time: 2.0 }
}

/// The default avoidance controller.
pub fn avoidance() -> AvoidanceController {
    AvoidanceController {
        safe_distance: 100.0,
        pair: Some(pair_distance()),
        system: peaks(&[-100.0, -80.0, -50.0, -20.0, 0.0], &[-250.0, -80.0, -40.0, -12.0, 0.0]),
        passing: Passing::Right,
        distance: SwarmGap::CoveringDiscs,
    }
}

/// The obstacle force's default look-ahead at moving colliders, in seconds.
pub const MOVER_LOOKAHEAD: f32 = 1.0;

/// The default obstacle controller.
pub fn obstacle() -> ObstacleController {
    ObstacleController {
        safe_distance: 30.0,
        system: peaks(&[-30.0, -25.0, -20.0, -10.0, 0.0], &[-1500.0, -400.0, -150.0, -30.0, 0.0]),
        passing: Passing::Right,
        lookahead: MOVER_LOOKAHEAD,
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

/// The controllers of the paper's form (a scene's `profile: Paper`): eq. 7 as a plain sum,
/// one `d*` for every pair, eq. 14 as printed, no hold at the goal, and no obstacle force (a
/// zero curve). The curves and distances are the crate's: the paper gives no numbers.
pub fn paper_controllers() -> SwarmControllers {
    let mut c = controllers();
    c.internal.sum = PairSum::Sum;
    c.avoidance.pair = None;
    c.avoidance.distance = SwarmGap::Printed;
    c.goal.hold_at_goal = false;
    c.obstacle.safe_distance = 0.0;
    c.obstacle.system = peaks(&[-1.0, 0.0], &[0.0, 0.0]);
    c
}

/// The default robot.
pub fn robot() -> Robot {
    Robot::default()
}

/// The robot of the paper's form (a scene's `profile: Paper`): the crate's, with no top speed
/// (eq. 3 has no clamp; a scene's `robot.max_speed` sets one).
pub fn paper_robot() -> Robot {
    Robot { max_speed: f32::INFINITY, ..robot() }
}

/// The default arrival radius: a swarm has arrived when its centroid is this close to its goal.
pub const ARRIVAL_RADIUS: f32 = 30.0;
