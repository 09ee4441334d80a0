//! The baseline: ORCA (optimal reciprocal collision avoidance, via `dodgy_2d` in the plane
//! and `dodgy_3d` in space) in place of the fuzzy inter-swarm avoidance.

#[cfg(feature = "orca")]
use crate::dim::{Vect, position as position_of};
#[cfg(feature = "orca")]
use std::borrow::Cow;

#[cfg(all(feature = "orca", not(feature = "dim3")))]
use dodgy_2d as dodgy;
#[cfg(all(feature = "orca", feature = "dim3"))]
use dodgy_3d as dodgy;

#[cfg(all(feature = "orca", not(feature = "dim3")))]
use crate::dim::rapier::parry::math::Pose;
#[cfg(feature = "orca")]
use crate::dim::rapier::parry::shape::{Ball, Shape};
#[cfg(feature = "orca")]
use crate::dim::rapier::prelude::*;
use bevy::prelude::*;
use serde::{Deserialize, Serialize};

#[cfg(feature = "orca")]
use super::contacts::StaticQuery;
#[cfg(feature = "orca")]
use super::obstacles::{StaticShape, collect_statics};
use super::steering::Steerings;
#[cfg(feature = "orca")]
use super::{MemberOf, RobotForces};
use super::{Robot, Steering, SwarmSystems};

/// ORCA's parameters, under the names RVO2's `setAgentDefaults` gives them.
#[derive(Debug, Clone, Copy, PartialEq, Reflect, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OrcaSettings {
    /// Robots whose centres are within this distance are neighbours (RVO2's
    /// `neighborDist`). `None` (default): `2 · (max_speed · time_horizon + radius)` of each
    /// robot, the farthest two robots approaching at full speed can be apart and still meet
    /// within the horizon.
    #[serde(alias = "neighbor_distance")]
    pub neighbor_dist: Option<f32>,
    /// At most this many neighbours, the nearest first (RVO2's `maxNeighbors`).
    pub max_neighbors: usize,
    /// How far ahead (seconds) collisions with other robots are considered (RVO2's
    /// `timeHorizon`).
    pub time_horizon: f32,
    /// How far ahead (seconds) collisions with static colliders are considered (RVO2's
    /// `timeHorizonObst`).
    #[serde(alias = "obstacle_time_horizon")]
    pub time_horizon_obst: f32,
    /// ORCA plans with each robot's radius enlarged by this fraction of it: ORCA lets
    /// robots come exactly to touching, and `f32` rounding and the physics step would then
    /// turn some of those into contacts.
    pub radius_margin: f32,
    /// How the chosen velocity reaches the body.
    pub actuation: OrcaActuation,
}

impl Default for OrcaSettings {
    fn default() -> Self {
        Self {
            neighbor_dist: None,
            max_neighbors: 10,
            time_horizon: 2.0,
            time_horizon_obst: 2.0,
            radius_margin: 0.25,
            actuation: OrcaActuation::Velocity,
        }
    }
}

impl OrcaSettings {
    /// The neighbour distance of a robot going at most `top_speed`
    /// ([`OrcaSettings::neighbor_dist`]).
    pub fn neighbor_dist_for(&self, robot: &Robot, top_speed: f32) -> f32 {
        self.neighbor_dist.unwrap_or_else(|| {
            2.0 * (top_speed.max(0.0) * self.time_horizon.max(0.0)
                + robot.radius * (1.0 + self.radius_margin.max(0.0)))
        })
    }
}

/// ORCA's top speed for a robot (RVO2's `maxSpeed`): its `max_speed`, or where that is
/// unbounded (the paper profile asks for no clamp) the speed of its preferred velocity, so ORCA
/// never goes faster than the robot wants to.
#[cfg(feature = "orca")]
fn orca_top_speed(robot: &Robot, preferred: Vect) -> f32 {
    match robot.max_speed.is_finite() {
        true => robot.max_speed,
        false => preferred.length(),
    }
}

/// How ORCA's velocity reaches the body.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Reflect, Serialize, Deserialize)]
pub enum OrcaActuation {
    /// Set on the body before every physics step, as RVO2 takes it (its agents move at the
    /// chosen velocity for the whole step): [`Actuation::Velocity`](super::Actuation)
    /// whatever the plugin's actuation.
    #[default]
    Velocity,
    /// Through the plugin's [`Actuation`](super::Actuation), as the fuzzy controller's
    /// velocity is (`Tracking` by default: a time constant and a force limit), to show what
    /// the actuator costs ORCA.
    Plugin,
}

/// Buffers the ORCA system reuses from step to step.
#[cfg(feature = "orca")]
#[derive(Default)]
pub(crate) struct OrcaScratch {
    /// Candidate neighbours with their squared distance.
    neighbours: Vec<(f32, Entity, dodgy::Agent)>,
    /// The kept neighbours, nearest first, as `dodgy` takes them.
    agents: Vec<Cow<'static, dodgy::Agent>>,
    hits: Vec<Entity>,
    commanded: Vec<(Entity, Vect)>,
    /// The fixed colliders as ORCA polygons, each with its index in `shapes` (in space,
    /// which has no ORCA obstacles, the fixed colliders' indices alone).
    #[cfg(not(feature = "dim3"))]
    obstacles: Vec<(usize, dodgy::Obstacle)>,
    #[cfg(feature = "dim3")]
    obstacles: Vec<(usize, ())>,
    /// The moving colliders as agents that do not give way, each with its index in `shapes`.
    movers: Vec<(usize, dodgy::Agent)>,
    shapes: Vec<StaticShape>,
    /// Each robot's search radius at the last step: a little beyond its farthest kept
    /// neighbour, where this step's search starts.
    searched: bevy::ecs::entity::EntityHashMap<f32>,
    /// This step's, which replace them (a robot gone leaves nothing behind).
    searching: bevy::ecs::entity::EntityHashMap<f32>,
}

/// A moving collider as an ORCA agent that leaves all the avoiding to the robots
/// (`avoidance_responsibility` 0): a ball as itself, any other shape as the disc round its
/// bounding box.
#[cfg(feature = "orca")]
fn orca_mover(shape: &dyn Shape, s: &StaticShape) -> dodgy::Agent {
    let (position, radius) = match shape.as_ball() {
        Some(ball) => (s.pose.translation, ball.radius),
        None => ((s.mins + s.maxs) / 2.0, (s.maxs - s.mins).length() / 2.0),
    };
    dodgy::Agent {
        position: glam_29(position),
        velocity: glam_29(s.velocity),
        radius,
        avoidance_responsibility: 0.0,
    }
}

/// Space's stand-in for ORCA's obstacles (RVO2-3D has none): the point of a fixed
/// collider's surface nearest the robot, as a still agent of no size that leaves the avoiding
/// to the robot, so ORCA keeps the robot's velocity off the collider's tangent plane there.
#[cfg(all(feature = "orca", feature = "dim3"))]
fn orca_surface_point(shape: &dyn Shape, pose: &Pose3, at: Vect) -> dodgy::Agent {
    let nearest = shape.project_point(pose, at, true).point;
    dodgy::Agent {
        position: glam_29(nearest),
        velocity: dodgy::Vec3::ZERO,
        radius: 0.0,
        avoidance_responsibility: 0.0,
    }
}

#[cfg(all(feature = "orca", feature = "dim3"))]
use crate::dim::rapier::parry::math::Pose as Pose3;

/// A static collider as a closed ORCA obstacle (vertices counter-clockwise, world frame):
/// a ball as its circumscribed 16-gon, a cuboid or convex polygon as itself, any other shape
/// as its bounding box.
#[cfg(all(feature = "orca", not(feature = "dim3")))]
fn orca_obstacle(shape: &dyn Shape, pose: &Pose, aabb: (Vect, Vect)) -> dodgy_2d::Obstacle {
    let local: Vec<Vect> = if let Some(ball) = shape.as_ball() {
        let sides = 16;
        let r = ball.radius / (std::f32::consts::PI / sides as f32).cos();
        (0..sides)
            .map(|k| Vect::from_angle(std::f32::consts::TAU * k as f32 / sides as f32) * r)
            .collect()
    } else if let Some(cuboid) = shape.as_cuboid() {
        let h = cuboid.half_extents;
        vec![Vect::new(-h.x, -h.y), Vect::new(h.x, -h.y), Vect::new(h.x, h.y), Vect::new(-h.x, h.y)]
    } else if let Some(polygon) = shape.as_convex_polygon() {
        polygon.points().to_vec()
    } else {
        let (min, max) = aabb;
        let corners = [min, Vect::new(max.x, min.y), max, Vect::new(min.x, max.y)];
        return dodgy_2d::Obstacle::Closed { vertices: corners.map(glam_29).to_vec() };
    };
    let vertices = local.into_iter().map(|p| glam_29(pose.transform_point(p))).collect();
    dodgy_2d::Obstacle::Closed { vertices }
}

/// A vector as `dodgy` takes it (its own glam).
#[cfg(all(feature = "orca", not(feature = "dim3")))]
fn glam_29(v: Vect) -> dodgy::Vec2 {
    dodgy::Vec2::new(v.x, v.y)
}

/// A vector as `dodgy` takes it (its own glam).
#[cfg(all(feature = "orca", feature = "dim3"))]
fn glam_29(v: Vect) -> dodgy::Vec3 {
    dodgy::Vec3::new(v.x, v.y, v.z)
}

/// `dodgy`'s vector as this crate's.
#[cfg(feature = "orca")]
fn from_glam_29(v: impl Into<[f32; crate::dim::DIM]>) -> Vect {
    Vect::from_array(v.into())
}

/// Replaces the commanded velocity of each robot ORCA steers ([`Steering::Orca`], the app's
/// or its swarm's [`SwarmSteering`](super::SwarmSteering)) by ORCA's avoiding velocity (runs
/// after the fuzzy forces, before actuation). Every robot near it is a neighbour, whatever
/// steers that one.
///
/// Neighbours come from Rapier's broad phase (a ball query of the neighbour distance); as
/// in RVO2 the `max_neighbors` nearest are kept and handed to the solver nearest first
/// (ties by entity, so the result does not depend on the query's order). Fixed colliders are
/// ORCA's polygon obstacles; moving ones (a kinematic or dynamic body) are neighbours that do
/// not give way, within the neighbour distance, besides the robots. Every radius is
/// enlarged by `radius_margin`. `dodgy_2d` picks a random direction for two agents at the
/// same point; a neighbour exactly on top of a robot is moved a thousandth of a unit along
/// `x` (away from the smaller entity) first, so the choice is deterministic.
#[cfg(feature = "orca")]
#[allow(clippy::too_many_arguments)]
pub(crate) fn choose_orca_velocities(
    steerings: Steerings,
    timestep: Res<TimestepMode>,
    substeps: Res<super::PhysicsSubsteps>,
    context: ReadRapierContext,
    mut robots: Query<(Entity, &Transform, &Velocity, &Robot, &mut RobotForces)>,
    members: Query<&MemberOf>,
    statics: StaticQuery,
    sensing: Res<super::Sensing>,
    mut scratch: Local<OrcaScratch>,
) {
    let OrcaScratch {
        neighbours,
        agents,
        hits,
        commanded,
        obstacles,
        movers,
        shapes,
        searched,
        searching,
    } = &mut *scratch;
    if !steerings.any(|s| matches!(s, Steering::Orca(_))) {
        return;
    }
    // The ORCA settings of a robot's swarm, where ORCA steers it.
    let uniform = steerings.uniform().then(|| steerings.of(None).orca().copied()).flatten();
    let orca_of = |robot: Entity| match uniform {
        Some(settings) => Some(settings),
        None => steerings.of(members.get(robot).ok().map(|m| m.0)).orca().copied(),
    };
    collect_statics(&statics, shapes);
    obstacles.clear();
    movers.clear();
    for (k, s) in shapes.iter().enumerate() {
        if let Ok((_, collider, ..)) = statics.get(s.entity) {
            let shape = collider.raw.as_ref();
            if s.moving {
                movers.push((k, orca_mover(shape, s)));
            } else {
                #[cfg(not(feature = "dim3"))]
                obstacles.push((k, orca_obstacle(shape, &s.pose, (s.mins, s.maxs))));
                #[cfg(feature = "dim3")]
                obstacles.push((k, ()));
            }
        }
    }
    let Ok(context) = context.single() else { return };
    let dt = super::control_dt(&timestep, *substeps);
    let agent = |t: &Transform, v: &Velocity, r: &Robot, grow: f32| dodgy::Agent {
        position: glam_29(position_of(t.translation)),
        velocity: glam_29(v.linear),
        radius: r.radius * grow,
        avoidance_responsibility: 1.0,
    };
    commanded.clear();
    // The obstacles within a robot's reach, borrowed for this run (one buffer for all robots).
    #[cfg(not(feature = "dim3"))]
    let mut near: Vec<Cow<dodgy::Obstacle>> = Vec::with_capacity(obstacles.len());
    for (entity, transform, velocity, robot, forces) in robots.iter() {
        let Some(settings) = orca_of(entity) else { continue };
        let grow = 1.0 + settings.radius_margin.max(0.0);
        let me = agent(transform, velocity, robot, grow);
        #[cfg(not(feature = "dim3"))]
        let options = dodgy::AvoidanceOptions {
            // `dodgy_2d` keeps agents this far from obstacles (their radius is for agents only).
            obstacle_margin: me.radius,
            time_horizon: settings.time_horizon,
            obstacle_time_horizon: settings.time_horizon_obst,
        };
        #[cfg(feature = "dim3")]
        let options = dodgy::AvoidanceOptions { time_horizon: settings.time_horizon };
        let position = position_of(transform.translation);
        let top_speed = orca_top_speed(robot, forces.commanded);
        // A robot senses no robot beyond its range (`Sensing::robot_range`).
        let reach = settings.neighbor_dist_for(robot, top_speed).min(sensing.robot_range);
        // The `max_neighbors` nearest robots within `reach`, from a ball a little beyond the
        // last step's farthest kept neighbour (a few radii at first).
        let first = searched.get(&entity).copied().unwrap_or(8.0 * robot.radius);
        let k = settings.max_neighbors;
        let radius = nearest_within(first, reach, k, neighbours, |radius, found| {
            hits.clear();
            let ball = Ball::new(radius);
            context.with_query_pipeline(QueryFilter::default(), |q| {
                hits.extend(q.intersect_shape(position, crate::dim::NO_TURN, &ball));
            });
            for &other in hits.iter() {
                if other == entity {
                    continue;
                }
                let Ok((_, t, v, r, _)) = robots.get(other) else { continue };
                // RVO2 counts a neighbour by its centre within the distance.
                let d2 = position_of(t.translation).distance_squared(position);
                if d2 >= radius * radius {
                    continue;
                }
                let mut a = agent(t, v, r, grow);
                if a.position == me.position {
                    let away = if other > entity { 1e-3 } else { -1e-3 };
                    a.position.x += away;
                }
                found.push((d2, other, a));
            }
        });
        let farthest = neighbours.last().map_or(radius, |n| n.0.sqrt());
        searching.insert(entity, 1.1 * farthest + 0.5 * robot.radius);
        agents.clear();
        agents.extend(neighbours.drain(..).map(|(.., a)| Cow::Owned(a)));
        // Moving colliders within the neighbour distance of their surface, besides the
        // `max_neighbors` robots.
        agents.extend(
            movers
                .iter()
                .filter(|(k, _)| shapes[*k].box_distance(position) < reach)
                .map(|(_, a)| Cow::Owned(a.clone())),
        );
        // The obstacles it could reach within their horizon (RVO2's range).
        let reach = settings.time_horizon_obst.max(0.0) * top_speed + me.radius;
        let reachable =
            obstacles.iter().filter(|(k, _)| shapes[*k].box_distance(position) <= reach);
        #[cfg(not(feature = "dim3"))]
        let v = {
            near.clear();
            near.extend(reachable.map(|(_, o)| Cow::Borrowed(o)));
            me.compute_avoiding_velocity(
                agents,
                &near,
                glam_29(forces.commanded),
                top_speed,
                dt,
                &options,
            )
        };
        // In space each reachable fixed collider is its nearest surface point.
        #[cfg(feature = "dim3")]
        let v = {
            for (k, _) in reachable {
                if let Ok((_, collider, ..)) = statics.get(shapes[*k].entity) {
                    let point =
                        orca_surface_point(collider.raw.as_ref(), &shapes[*k].pose, position);
                    agents.push(Cow::Owned(point));
                }
            }
            me.compute_avoiding_velocity(agents, glam_29(forces.commanded), top_speed, dt, &options)
        };
        let v = from_glam_29(v);
        commanded.push((entity, if v.is_finite() { v } else { Vect::ZERO }));
    }
    std::mem::swap(searched, searching);
    searching.clear();
    for &(entity, v) in commanded.iter() {
        if let Ok((.., mut forces)) = robots.get_mut(entity) {
            forces.swarm = v - forces.commanded;
            forces.commanded = v;
        }
    }
}

/// The `k` nearest robots within `reach` of a robot into `found`, nearest first (ties by
/// entity), as RVO2's tree search narrows to them. `gather(radius, found)` puts every robot
/// whose centre lies within `radius` of it (squared distance below `radius²`), and no other,
/// with that squared distance. The search starts at a ball of `start` (kept within
/// `[reach / 64, reach]`) and doubles it until it holds `k` robots or is `reach` wide: every
/// robot left out is no nearer than all those found, so the nearest within the ball are the
/// nearest within `reach`, whatever the start. Returns the last radius searched.
#[cfg(feature = "orca")]
pub(crate) fn nearest_within<T>(
    start: f32,
    reach: f32,
    k: usize,
    found: &mut Vec<(f32, Entity, T)>,
    mut gather: impl FnMut(f32, &mut Vec<(f32, Entity, T)>),
) -> f32 {
    let mut radius = start.max(reach / 64.0).min(reach);
    found.clear();
    if k > 0 && reach > 0.0 {
        gather(radius, found);
        while found.len() < k && radius < reach {
            radius = (radius * 2.0).min(reach);
            found.clear();
            gather(radius, found);
        }
    }
    found.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    found.truncate(k);
    radius
}

/// Built without the `orca` feature: ORCA cannot run; chosen anyway (by the app: scenes
/// refuse it), it is logged once as an error and the robots get the fuzzy internal and goal
/// forces alone.
#[cfg(not(feature = "orca"))]
pub(crate) fn choose_orca_velocities(steerings: Steerings, mut told: Local<bool>) {
    if !*told && steerings.any(|s| matches!(s, Steering::Orca(_))) {
        error!("Steering::Orca needs bevy_fuzzy_swarm's `orca` feature: not avoiding");
        *told = true;
    }
}

schedule_plugin!(
    /// ORCA's velocities in place of the fuzzy avoidance, under [`Steering::Orca`] (in the
    /// `Forces` set, after the fuzzy forces it takes its preferred velocity from). Without the
    /// `orca` feature it logs an error once if ORCA is chosen.
    SwarmOrcaPlugin
);

impl Plugin for SwarmOrcaPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<Steering>().init_resource::<super::Sensing>().add_systems(
            self.schedule,
            choose_orca_velocities
                .in_set(SwarmSystems::Forces)
                .after(super::forces::compute_forces),
        );
    }
}

#[cfg(all(test, feature = "orca"))]
mod tests {
    use bevy::prelude::Entity;

    use super::nearest_within;
    use crate::dim::Vect;

    /// The narrowing search keeps what a search of the whole neighbour distance keeps: the
    /// `k` nearest by squared distance, ties by entity, for lattices (many ties) and
    /// scattered crowds, sparse and dense, whatever ball it starts from.
    #[test]
    fn the_narrowing_search_finds_the_nearest_the_whole_distance_finds() {
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut unit = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 40) as f32 / (1u64 << 24) as f32
        };
        for case in 0..240usize {
            let n = 1 + case % 57;
            let spread = [15.0, 80.0, 600.0][case % 3];
            let points: Vec<(Entity, Vect)> = (0..n)
                .map(|i| {
                    let p = match case % 4 {
                        // A lattice about the robot: equal distances in fours.
                        0 => {
                            let side = (n as f32).sqrt().ceil() as usize;
                            let at = |c: usize| (c as f32 - side as f32 / 2.0) * spread / 4.0;
                            let mut p = Vect::splat(at(i % side));
                            p[1] = at(i / side);
                            p
                        }
                        _ => (Vect::splat(unit()) - Vect::splat(0.5)) * 2.0 * spread,
                    };
                    (Entity::from_raw_u32(n as u32 - i as u32).unwrap(), p)
                })
                .collect();
            let gather = |radius: f32, found: &mut Vec<(f32, Entity, ())>| {
                for &(e, p) in &points {
                    let d2 = p.length_squared();
                    if d2 < radius * radius {
                        found.push((d2, e, ()));
                    }
                }
            };
            let (reach, k) = ([10.0, 50.0, 300.0][case / 3 % 3], [1, 4, 10][case / 9 % 3]);
            let mut whole = Vec::new();
            gather(reach, &mut whole);
            whole.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            whole.truncate(k);
            for start in [0.0, 0.5, 6.0, 40.0, 1e6] {
                let mut found = Vec::new();
                let radius = nearest_within(start, reach, k, &mut found, gather);
                assert_eq!(found, whole, "case {case}, start {start}");
                assert!(radius <= reach && radius >= reach / 64.0, "{radius}");
            }
        }
    }
}
