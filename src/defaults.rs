//! The crate's tuned defaults: the robot and the four controllers that scenes fall back to.
//!
//! The paper gives no numbers. These are in the crate's scene units (a 1200 × 1200 field,
//! robots of radius 6–12; the paper's robots are points) and seconds. Where the crate departs
//! from the paper's form: `docs/MODEL.md`, "Departures from the paper".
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
//! - Avoidance: a safe gap `d*_ij` for each pair of swarms ([`PairDistance`]): 0.625 times
//!   the sum of their covering radii while they close in at 10 units/s or more (in proportion
//!   below), or half their robots' radii plus two seconds of their closing speed, whichever is
//!   larger (two swarms of covering radius 80 closing in at 80 units/s: `max(100, 168)`; their
//!   robots' size when they stand). The curve (written for a gap of 100) grows to 80 units/s, above the goal
//!   speed, at a fifth of the safe gap, and to 250 when the discs touch. Measured on RVO2's
//!   Circle as 250 one-robot swarms (`scenes/rvo2/circle.ron`): with the paper's one
//!   `d* = 100` for every pair, only 78 of the 250 arrived in 400 s (each neighbour parked 8
//!   apart at the next goal pushed them off); scaled to the pair (0.625 of the covering radii,
//!   7.5 at rest) all arrived, but with half a second of closing speed and the old curve (−80
//!   touching) 1,711 contact episodes came as the ring closed on the centre: a slow squeeze,
//!   pressed by the goal forces of the rings behind (one second: 1,278; two: 544). A steeper
//!   curve held it: 0 episodes with one second and −800 (clearance 0.45), two seconds and −250
//!   (0.60). −800 and −400 then pushed robots at a swarm's edge into obstacles on generated
//!   obstacle fields and blocks (1–2 obstacle contacts), as did −250 with the old obstacle
//!   curve; 1.5 s and −250 let the ring of a 300-robot circle touch (10 episodes). With
//!   the swarms' term at all speeds, 0.625 stopped the swarms of 30 and 300 robots of
//!   `scenes/sizes_1_to_300.ron` 81 units short of their goals, each in the other's safe gap;
//!   0.3 let them park but left one robot of a generated obstacle field caught behind a
//!   block; growing the term with the closing speed (in full from 10 units/s; from 20 the
//!   paper scenes' swarms came within 7.5 of each other) passes both.
//!
//! - Obstacle: acts within 30 of an obstacle's surface and rises steeply (−30 at 20, −150 at
//!   10, −400 at 5, −1,500 touching), so that no sum of the other forces pushes a robot into an
//!   obstacle (an earlier curve peaking at −90 let the swarms of the Blocks scene touch the
//!   blocks and the world's walls; one ending at −600 let the avoidance's −250 press robots at
//!   a swarm's edge into blocks of generated scenes).
//!
//! Chosen by running every scene in `scenes/` (2 to 8 swarms of 5 to 25 robots, radii 6 to
//! 10, swarms of different sizes, and the obstacle scenes `obstacle_on_path`, `blocks`,
//! `warehouse`) with `fuzzy-swarm run`: all pass, the smallest inter-swarm clearance staying
//! above one robot radius (`tests/scenes.rs` asserts both). `tests/untuned_scenes.rs` checks
//! the same on generated scenes none of them was tuned on.

use crate::fuzzy::Peaks;
use crate::model::{
    AvoidanceController, GoalController, InternalController, ObstacleController, PairDistance,
    PairSum, Passing, SwarmControllers,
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
    }
}

/// The default obstacle controller.
pub fn obstacle() -> ObstacleController {
    ObstacleController {
        safe_distance: 30.0,
        system: peaks(&[-30.0, -25.0, -20.0, -10.0, 0.0], &[-1500.0, -400.0, -150.0, -30.0, 0.0]),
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

/// The controllers of the paper's form (a scene's `profile: Paper`): eq. 7 as a plain sum,
/// one `d*` for every pair, no hold at the goal, and no obstacle force (a zero curve). The
/// curves and distances are the crate's: the paper gives no numbers.
pub fn paper_controllers() -> SwarmControllers {
    let mut c = controllers();
    c.internal.sum = PairSum::Sum;
    c.avoidance.pair = None;
    c.goal.hold_at_goal = false;
    c.obstacle.safe_distance = 0.0;
    c.obstacle.system = peaks(&[-1.0, 0.0], &[0.0, 0.0]);
    c
}

/// The default robot.
pub fn robot() -> Robot {
    Robot::default()
}

/// The default arrival radius: a swarm has arrived when its centroid is this close to its goal.
pub const ARRIVAL_RADIUS: f32 = 30.0;
