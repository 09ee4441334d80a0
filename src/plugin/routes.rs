//! Where a swarm's goal force pulls: its waypoints in order, then its goal, each reached
//! round the static colliders by a planned [`Route`] where the straight line is blocked.

use crate::dim::Vect;
use std::collections::VecDeque;

use bevy::prelude::*;

use super::Steering;
use super::contacts::StaticQuery;
use super::geometry::aim_along;
use super::obstacles::{StaticShape, collect_statics};
use super::steering::Steerings;
use super::{Swarm, SwarmClock, SwarmState, SwarmSystems};
use crate::model::routing::{GridCache, Planned, plan_route_on, seen_from};

/// Points a swarm visits in order before its goal (a scene's `waypoints`, or the app's).
///
/// The front one is the swarm's current target; once the centroid comes within the swarm's
/// arrival radius of it, it is removed and a [`WaypointReached`] is sent.
/// [`SwarmArrived`](super::SwarmArrived) comes only at the goal, after the last waypoint.
/// Pushing points onto it at run time, or changing [`Swarm::goal`], redirects the swarm (and
/// re-arms its arrival).
#[derive(Component, Reflect, Debug, Clone, Default, PartialEq)]
#[reflect(Component, Default)]
#[cfg_attr(feature = "serialize", derive(serde::Serialize, serde::Deserialize))]
pub struct Waypoints(pub VecDeque<Vect>);

/// The way the router planned round the static colliders to the swarm's current target (the
/// next waypoint, or the goal): the points still to pass, next first. Empty where the
/// straight line is clear or routing is off. Planned again whenever the target moves by more
/// than the swarm's arrival radius (a new goal, a waypoint passed).
#[derive(Component, Reflect, Debug, Clone, Default, PartialEq)]
#[reflect(Component, Default)]
#[cfg_attr(feature = "serialize", derive(serde::Serialize, serde::Deserialize))]
pub struct Route {
    /// The target this route leads to.
    pub target: Option<Vect>,
    /// Points still to pass before the target, next first.
    pub points: Vec<Vect>,
    /// No path even one robot wide was found: the swarm heads straight for its target.
    pub blocked: bool,
}

/// A swarm passed one of its [`Waypoints`] (written as a message and triggered on the swarm).
#[derive(Message, EntityEvent, Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serialize", derive(serde::Serialize, serde::Deserialize))]
pub struct WaypointReached {
    /// The swarm entity.
    #[event_target]
    pub swarm: Entity,
    /// The waypoint it passed.
    pub point: Vect,
    /// Waypoints still ahead of it (the goal not counted).
    pub remaining: usize,
    /// The step after which it had passed it.
    pub step: u64,
    /// Simulated time.
    pub time: f32,
}

/// How routes are planned round the static colliders (every collider that is not a robot
/// or a `Sensor`). Under [`Steering::GoalOnly`] no route is planned.
#[derive(Resource, Reflect, Debug, Clone, Copy, PartialEq)]
#[reflect(Resource, Default)]
#[cfg_attr(feature = "serialize", derive(serde::Serialize, serde::Deserialize))]
pub struct RoutingSettings {
    /// Plan routes where the straight line to a target is blocked (otherwise every swarm
    /// heads straight for its target and only the obstacle force keeps it off).
    pub enabled: bool,
    /// The room kept between the swarm's covering disc and a collider, in robot radii.
    pub margin_in_radii: f32,
    /// The search grid's cell, in robot radii (larger areas get larger cells, at most
    /// 250,000 cells).
    pub cell_in_radii: f32,
    /// Robots that lose sight of their swarm's aim, or stall, plan a way of their own
    /// ([`RobotRoute`](super::RobotRoute)); off, every robot follows its swarm's aim.
    pub per_robot: bool,
    /// A robot that has made no progress for [`STALL_SECONDS`](super::STALL_SECONDS) plans
    /// its way again (at most that often); off, only a lost sight makes it plan.
    pub replan_on_stall: bool,
}

impl Default for RoutingSettings {
    fn default() -> Self {
        Self {
            enabled: true,
            margin_in_radii: 1.0,
            cell_in_radii: 1.25,
            per_robot: true,
            replan_on_stall: true,
        }
    }
}

/// This step's colliders as the router saw them (in entity order, for the robots' own ways
/// too), the fixed ones routes were last planned round, and whether those changed this step
/// (then every swarm's route and every robot's own way is planned again).
#[derive(Resource, Default)]
pub(crate) struct RoutedWorld {
    /// Every collider that is not a robot or a `Sensor` (empty while no route is planned).
    pub(crate) every: Vec<StaticShape>,
    /// The ones of `every` that do not move.
    pub(crate) fixed: Vec<StaticShape>,
    /// The fixed colliders as the last replanning saw them.
    planned_round: Vec<StaticShape>,
    /// When (clock seconds) routes were last planned again for a change.
    replanned_at: Option<f64>,
    /// The fixed colliders changed this step: routes are being planned again.
    pub(crate) changed: bool,
}

/// The free grids a system's plans searched ([`GridCache`]), kept while the colliders they
/// were built round stay as they are: plans round unchanged colliders are searches alone.
#[derive(Default)]
pub(crate) struct KeptGrids {
    round: Vec<StaticShape>,
    cache: GridCache,
}

impl KeptGrids {
    /// The grids for plans round `shapes`: those kept, unless `shapes` changed since.
    pub(crate) fn round(&mut self, shapes: &[StaticShape]) -> &mut GridCache {
        if self.round != shapes {
            self.round.clear();
            self.round.extend_from_slice(shapes);
            self.cache.clear();
        }
        &mut self.cache
    }
}

/// Routes are planned again for a change of the fixed colliders at most once in this many
/// seconds (a game that moves a fixed collider every frame does not replan every step).
pub const REPLAN_SECONDS: f64 = 1.0;

/// Passes route points, plans a route when the target (the next waypoint, else the goal)
/// changes or a fixed collider is added, moved or removed, and sets each swarm's
/// [`SwarmState::aim`] and [`SwarmState::beyond`] along it for the goal force (after
/// [`follow_waypoints`](super::geometry::follow_waypoints) has set them along the waypoints
/// alone). Routes go round the fixed colliders only: a moving one (a kinematic or dynamic
/// body) is left to the obstacle force, and to the ways robots that stall behind it plan.
#[allow(clippy::too_many_arguments)]
pub(crate) fn follow_routes(
    mut swarms: Query<(Entity, &Swarm, &mut SwarmState, &Waypoints, &mut Route)>,
    statics: StaticQuery,
    settings: Res<RoutingSettings>,
    steerings: Steerings,
    clock: Res<SwarmClock>,
    mut world: ResMut<RoutedWorld>,
    mut kept: Local<KeptGrids>,
) {
    let world = &mut *world;
    world.changed = false;
    world.every.clear();
    world.fixed.clear();
    let routed = steerings.any(|s| *s != Steering::GoalOnly);
    if !settings.enabled || !routed || swarms.is_empty() {
        for (.., mut route) in &mut swarms {
            route.set_if_neq(Route::default());
        }
        return;
    }
    collect_statics(&statics, &mut world.every);
    // Compared in entity order: the query's order moves when Rapier adds its components
    // (every use below is a minimum or a box, whatever the order).
    world.every.sort_by_key(|s| s.entity);
    world.fixed.extend(world.every.iter().filter(|s| !s.moving).cloned());
    let due = world.replanned_at.is_none_or(|t| clock.time - t >= REPLAN_SECONDS);
    if world.fixed != world.planned_round && due {
        world.planned_round.clone_from(&world.fixed);
        world.replanned_at = Some(clock.time);
        world.changed = true;
    }
    let shapes = &world.fixed;
    let grids = kept.round(shapes);
    for (entity, swarm, mut state, waypoints, mut route) in &mut swarms {
        if state.robots == 0 {
            continue;
        }
        if steerings.of(Some(entity)) == Steering::GoalOnly {
            route.set_if_neq(Route::default());
            continue;
        }
        let centroid = state.centroid;
        let target = waypoints.0.front().copied().unwrap_or(swarm.goal);
        // A new target (a goal that moved by less than the arrival radius keeps its route, so
        // a slowly moving goal is not planned for every step), or a changed world.
        if world.changed || route.target.is_none_or(|t| t.distance(target) > swarm.arrival_radius) {
            let round = (shapes.as_slice(), &statics, &mut *grids);
            let planned = plan_for(&state, (centroid, target), &settings, round);
            *route = Route {
                target: Some(target),
                blocked: planned == Planned::Blocked,
                points: match planned {
                    Planned::Via(points) => points,
                    _ => Vec::new(),
                },
            };
        }
        let pass = swarm.arrival_radius;
        while route.points.first().is_some_and(|p| p.distance(centroid) <= pass) {
            route.points.remove(0);
        }
        // Pure pursuit: a point is passed as soon as the one after it is in clear sight of
        // the swarm's covering disc, so a swarm pushed off its route does not go back for it.
        if !route.points.is_empty() {
            let wide = inflation(&state, &settings).0;
            loop {
                let next = match route.points.len() {
                    0 => break,
                    1 => target,
                    _ => route.points[1],
                };
                if !in_sight(centroid, next, wide, shapes, &statics) {
                    break;
                }
                route.points.remove(0);
            }
        }
        // The goal force pulls toward the next point with the length of the whole way left;
        // without route points that is the waypoints' aim `follow_waypoints` set this step.
        if !route.points.is_empty() {
            (state.aim, state.beyond) =
                aim_along(route.points.iter().chain(&waypoints.0), swarm.goal);
        }
    }
}

/// The route for a swarm from `from` to `target`: inflated by its covering disc plus the
/// margin, or squeezed to one robot plus the margin where nothing that wide connects.
fn plan_for(
    state: &SwarmState,
    (from, target): (Vect, Vect),
    settings: &RoutingSettings,
    (shapes, statics, grids): (&[StaticShape], &StaticQuery, &mut GridCache),
) -> Planned {
    if shapes.is_empty() {
        return Planned::Direct;
    }
    let (wide, squeeze) = inflation(state, settings);
    let cell = (settings.cell_in_radii * state.robot_radius).max(1e-3);
    let clearance = |p: Vect| clearance(p, shapes, statics);
    let area = search_area(from, target, shapes, wide, cell);
    plan_route_on(from, target, area, (wide, squeeze), cell, clearance, grids)
}

/// The rectangle a plan from `from` to `target` searches: both ends and every collider's
/// box, padded by twice the inflation `wide` and four cells.
pub(super) fn search_area(
    from: Vect,
    target: Vect,
    shapes: &[StaticShape],
    wide: f32,
    cell: f32,
) -> (Vect, Vect) {
    let (mut min, mut max) = (from.min(target), from.max(target));
    for s in shapes {
        (min, max) = (min.min(s.mins), max.max(s.maxs));
    }
    let pad = Vect::splat(2.0 * wide + 4.0 * cell);
    (min - pad, max + pad)
}

/// How far a swarm's path keeps from colliders: its covering disc plus the margin, and one
/// robot plus the margin (where nothing wider connects).
fn inflation(state: &SwarmState, settings: &RoutingSettings) -> (f32, f32) {
    let r = state.robot_radius.max(1e-3);
    let margin = settings.margin_in_radii.max(0.0) * r;
    (state.radius + r + margin, r + margin)
}

/// Whether a swarm at `a` sees `b` ([`seen_from`], sampled every quarter of `radius`).
pub(super) fn in_sight(
    a: Vect,
    b: Vect,
    radius: f32,
    shapes: &[StaticShape],
    statics: &StaticQuery,
) -> bool {
    seen_from(a, b, radius, radius / 4.0, |p| clearance(p, shapes, statics))
}

/// The distance from `p` to the nearest static collider's surface (0 inside one).
pub(super) fn clearance(p: Vect, shapes: &[StaticShape], statics: &StaticQuery) -> f32 {
    let mut best = f32::INFINITY;
    for s in shapes {
        if s.box_distance(p) >= best {
            continue;
        }
        if let Ok((_, collider, ..)) = statics.get(s.entity) {
            let d = collider.raw.distance_to_point(&s.pose, p, true);
            best = best.min(d);
        }
    }
    best
}

schedule_plugin!(
    /// Waypoints, routes round static colliders and each robot's own way to its swarm's aim
    /// (in the `Geometry` set, after the geometry). Without it a swarm steers straight at its
    /// goal and its [`Waypoints`] are not followed.
    SwarmRoutingPlugin
);

impl Plugin for SwarmRoutingPlugin {
    fn build(&self, app: &mut App) {
        app.register_type::<Waypoints>()
            .register_type::<Route>()
            .register_type::<super::RobotRoute>()
            .register_type::<super::RobotProgress>()
            .register_type::<RoutingSettings>()
            .init_resource::<RoutingSettings>()
            .init_resource::<RoutedWorld>()
            .init_resource::<Steering>()
            .add_systems(
                self.schedule,
                (follow_routes, super::robot_routes::follow_robot_routes)
                    .chain()
                    .in_set(SwarmSystems::Geometry)
                    .after(super::geometry::follow_waypoints),
            );
    }
}
