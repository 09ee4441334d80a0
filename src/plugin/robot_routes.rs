//! Every robot gets where its swarm goes. A swarm's [`Route`](super::Route) is planned for
//! its centroid; a robot that has lost sight of its swarm's aim (an obstacle between them,
//! on the free space inflated by the robot's own radius and the routing margin), or that
//! has made no progress for [`STALL_SECONDS`], plans a way of its own to that aim and
//! follows it until it sees the aim again. Robots that need no way of their own cost one
//! sight test every [`SIGHT_EVERY`] steps. Sight is judged against the fixed colliders; a
//! way is planned round every collider, moving ones where they are at the time.
//!
//! Progress is watched for every robot ([`RobotProgress`]): the way it has left to the goal
//! (to its next point, then on through the swarm's route and waypoints) and how long since
//! it last shortened that way by a robot radius. A robot home (within its swarm's home disc
//! round the goal, [`home_radius`]) is never stalled.

use bevy::prelude::*;

use super::contacts::StaticQuery;
use super::geometry::GatheredSwarms;
use super::obstacles::StaticShape;
use super::routes::{RoutedWorld, clearance, in_sight, search_area};
use super::{FormationTemplate, RoutingSettings, Steering, Swarm, SwarmClock, SwarmState};
use crate::model::routing::{Planned, plan_route};

/// A robot's own way to its swarm's aim, where it has one: the points still to pass, next
/// first. Empty while the robot follows its swarm's aim (the common case).
#[derive(Component, Reflect, Debug, Clone, Default, PartialEq)]
#[reflect(Component, Default)]
#[cfg_attr(feature = "serialize", derive(serde::Serialize, serde::Deserialize))]
pub struct RobotRoute {
    /// The swarm aim the points lead to.
    pub target: Option<Vec2>,
    /// Points still to pass before the target, next first.
    pub points: Vec<Vec2>,
}

impl RobotRoute {
    /// Where the robot's goal force pulls and the length of its way from there to the
    /// swarm's aim (`None` without a way of its own).
    pub fn aim(&self) -> Option<(Vec2, f32)> {
        let (&first, target) = (self.points.first()?, self.target?);
        let mut beyond = 0.0;
        let mut last = first;
        for &p in self.points[1..].iter().chain(std::iter::once(&target)) {
            beyond += last.distance(p);
            last = p;
        }
        Some((first, beyond))
    }
}

/// How a robot is getting on towards its swarm's goal.
#[derive(Component, Reflect, Debug, Clone, Copy, PartialEq)]
#[reflect(Component, Default)]
#[cfg_attr(feature = "serialize", derive(serde::Serialize, serde::Deserialize))]
pub struct RobotProgress {
    /// The way it has left: to its next point (its own route's, else its swarm's aim),
    /// then on to the goal.
    pub remaining: f32,
    /// The shortest `remaining` since it last made progress.
    pub best: f32,
    /// Seconds since it last shortened its way by a robot radius (0 while home).
    pub stalled_for: f32,
    /// Whether it is within its swarm's home disc round the goal ([`home_radius`]).
    pub home: bool,
    /// Seconds since it last planned a way of its own (a stalled robot plans again at most
    /// once every [`STALL_SECONDS`]).
    pub since_plan: f32,
}

impl Default for RobotProgress {
    /// Nothing watched yet.
    fn default() -> Self {
        Self {
            remaining: f32::INFINITY,
            best: f32::INFINITY,
            stalled_for: 0.0,
            home: false,
            since_plan: f32::INFINITY,
        }
    }
}

/// A robot that has made no progress for this long plans a way of its own.
pub const STALL_SECONDS: f32 = 3.0;

/// A robot that lost sight of its swarm's aim and found no way of its own tries again after
/// this long.
pub const RETRY_SECONDS: f32 = 1.0;

/// Robots without a way of their own test their sight of the swarm's aim once every this
/// many steps (robot `k` of a swarm on the steps `≡ k` modulo this).
pub const SIGHT_EVERY: u64 = 5;

/// The radius round the goal within which a robot of a swarm of `n` robots counts as home:
/// the arrival radius plus the farthest point of the formation's template (one point a
/// robot), or without one the radius of a hexagonal packing of `n` robots at the desired
/// distance (`σ* · (0.6 √n + 1)`, a little more than `σ* · 0.525 √n`).
pub fn home_radius(swarm: &Swarm, n: usize, template: Option<&FormationTemplate>) -> f32 {
    let spread = match template.filter(|t| t.0.len() == n) {
        Some(t) => t.0.iter().map(|p| p.length()).fold(0.0, f32::max),
        None => {
            let sigma = swarm.controllers.internal.desired_distance;
            sigma * (0.6 * (n as f32).sqrt() + 1.0)
        }
    };
    swarm.arrival_radius + spread
}

/// Plans, follows and drops the robots' own ways, and watches every robot's progress (runs
/// after the swarms' routes, before the forces).
#[allow(clippy::too_many_arguments)]
pub(crate) fn follow_robot_routes(
    swarms: Query<(&Swarm, &SwarmState, Option<&FormationTemplate>)>,
    mut robots: Query<(&mut RobotRoute, &mut RobotProgress)>,
    gathered: Res<GatheredSwarms>,
    statics: StaticQuery,
    settings: Res<RoutingSettings>,
    controller: Res<Steering>,
    clock: Res<SwarmClock>,
    timestep: Res<bevy_rapier2d::prelude::TimestepMode>,
    substeps: Res<super::PhysicsSubsteps>,
    world: Res<RoutedWorld>,
) {
    let dt = super::control_dt(&timestep, *substeps);
    let routing = settings.enabled && settings.per_robot && *controller != Steering::GoalOnly;
    // The colliders the router collected this step: sight is judged against the fixed ones; a
    // way is planned round all of them.
    let (every, seen) = match routing {
        true => (&world.every[..], &world.fixed[..]),
        false => (&[][..], &[][..]),
    };
    let shapes = Shapes { seen, every, statics: &statics };
    for (entity, gathered) in gathered.this_step() {
        let Ok((swarm, state, template)) = swarms.get(*entity) else { continue };
        let n = gathered.entities.len();
        let home = home_radius(swarm, n, template);
        let margin = settings.margin_in_radii.max(0.0);
        for (k, (&robot, p)) in gathered.entities.iter().zip(&gathered.positions).enumerate() {
            let Ok((mut route, mut progress)) = robots.get_mut(robot) else { continue };
            let p = Vec2::new(p.x, p.y);
            let radius = gathered.bodies[k].0.max(1e-3);
            let wide = radius * (1.0 + margin);
            if world.changed && route.target.is_some() {
                // A fixed collider was added, moved or removed: plan again where needed.
                *route = RobotRoute::default();
            }
            if !every.is_empty() {
                let sight_due = (clock.step + k as u64).is_multiple_of(SIGHT_EVERY);
                match steer(&mut route, p, state.aim, wide, sight_due, &progress, &shapes) {
                    Planning::NotNeeded => {}
                    // A new way: progress is measured along it from here.
                    Planning::Planned(true) => {
                        (progress.best, progress.since_plan) = (f32::INFINITY, 0.0)
                    }
                    Planning::Planned(false) => progress.since_plan = 0.0,
                }
            } else if route.target.is_some() {
                *route = RobotRoute::default();
            }
            let (aim, beyond) = match route.aim() {
                Some((aim, own)) => (aim, own + state.beyond),
                None => (state.aim, state.beyond),
            };
            watch(
                &mut progress,
                p.distance(aim) + beyond,
                p.distance(swarm.goal) <= home,
                radius,
                dt,
            );
        }
    }
}

/// The colliders a robot's way is judged by: its sight of the swarm's aim by the fixed ones
/// (`seen`), its plans round `every` one (moving ones where they are now).
struct Shapes<'a, 'w, 's> {
    seen: &'a [StaticShape],
    every: &'a [StaticShape],
    statics: &'a StaticQuery<'w, 's>,
}

/// What [`steer`] did.
enum Planning {
    /// Nothing to plan.
    NotNeeded,
    /// It planned: `true` when that gave the robot a way of its own.
    Planned(bool),
}

/// One robot's own way: passed points dropped, dropped whole once the swarm's aim is in
/// sight, planned where the aim is out of sight (tested when `sight_due`) or the robot has
/// stalled (at most once every [`STALL_SECONDS`]), and planned again when the swarm's aim
/// has moved.
fn steer(
    route: &mut RobotRoute,
    p: Vec2,
    aim: Vec2,
    wide: f32,
    sight_due: bool,
    progress: &RobotProgress,
    shapes: &Shapes,
) -> Planning {
    let Shapes { seen, every, statics } = *shapes;
    // A segment whose box, grown by `wide`, meets no collider's box is in sight without
    // sampling it (every point of it is farther than `wide` from every collider): in open
    // space, and far from the walls, the test costs a few box comparisons.
    let sees = |from: Vec2, to: Vec2| {
        let (lo, hi) = (from.min(to) - wide, from.max(to) + wide);
        let near = seen.iter().any(|s| s.mins.cmple(hi).all() && s.maxs.cmpge(lo).all());
        let open = !near && from.is_finite() && to.is_finite();
        open || in_sight(from, to, wide, seen, statics)
    };
    if route.target.is_some_and(|t| t.distance(aim) > wide) {
        // The swarm's aim moved on (a route point or waypoint passed): start again from it.
        *route = RobotRoute::default();
    }
    if !route.points.is_empty() {
        // Pure pursuit, as the swarm's route: a point is passed once the one after it is in
        // sight, or once the robot is on it.
        while route.points.first().is_some_and(|q| q.distance(p) <= wide) {
            route.points.remove(0);
        }
        while let Some(&next) = route.points.get(1).or(route.target.as_ref()) {
            if route.points.is_empty() || !sees(p, next) {
                break;
            }
            route.points.remove(0);
        }
        if route.points.is_empty() {
            // Rejoined: the swarm's aim is in sight.
            *route = RobotRoute::default();
        }
        if !stalled(progress) {
            return Planning::NotNeeded;
        }
    } else {
        let lost = sight_due && progress.since_plan >= RETRY_SECONDS && !sees(p, aim);
        if !(stalled(progress) || lost) {
            return Planning::NotNeeded;
        }
    }
    let planned = plan_alone(p, aim, wide, every, statics);
    *route = match planned {
        Planned::Via(points) if !points.is_empty() => RobotRoute { target: Some(aim), points },
        _ => RobotRoute::default(),
    };
    Planning::Planned(!route.points.is_empty())
}

/// Whether a robot has made no progress for [`STALL_SECONDS`] away from home, and has not
/// planned in that time.
fn stalled(progress: &RobotProgress) -> bool {
    !progress.home && progress.stalled_for >= STALL_SECONDS && progress.since_plan >= STALL_SECONDS
}

/// A way for one robot (inflated by `wide`) from `from` to `target`.
fn plan_alone(
    from: Vec2,
    target: Vec2,
    wide: f32,
    shapes: &[StaticShape],
    statics: &StaticQuery,
) -> Planned {
    let cell = wide / 1.6;
    let area = search_area(from, target, shapes, wide, cell);
    let clearance = |q: Vec2| clearance(q, shapes, statics);
    plan_route(from, target, area, wide, wide, cell, clearance)
}

/// Advances a robot's progress watch by one step of `dt` with `remaining` way left.
fn watch(progress: &mut RobotProgress, remaining: f32, home: bool, radius: f32, dt: f32) {
    progress.remaining = remaining;
    progress.home = home;
    progress.since_plan += dt;
    if home || !progress.best.is_finite() || remaining < progress.best - radius {
        progress.best = remaining;
        progress.stalled_for = 0.0;
    } else {
        progress.stalled_for += dt;
    }
}
