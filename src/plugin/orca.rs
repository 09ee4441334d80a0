//! The baseline: ORCA (optimal reciprocal collision avoidance, via `dodgy_2d`) in place of
//! the fuzzy inter-swarm avoidance.

use std::borrow::Cow;

use bevy::prelude::*;
use bevy_rapier2d::parry::math::Pose;
use bevy_rapier2d::parry::shape::{Ball, Shape};
use bevy_rapier2d::prelude::*;
use serde::{Deserialize, Serialize};

use super::contacts::StaticQuery;
use super::obstacles::{StaticShape, collect_statics};
use super::{Robot, RobotForces};

/// ORCA's parameters.
#[derive(Debug, Clone, Copy, PartialEq, Reflect, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OrcaSettings {
    /// How far ahead (seconds) collisions with other robots are considered.
    pub time_horizon: f32,
    /// Robots whose centres are within this distance are neighbours.
    pub neighbor_distance: f32,
    /// How far ahead (seconds) collisions with static colliders are considered (RVO2's
    /// `timeHorizonObst`).
    pub obstacle_time_horizon: f32,
}

impl Default for OrcaSettings {
    fn default() -> Self {
        Self { time_horizon: 2.0, neighbor_distance: 120.0, obstacle_time_horizon: 2.0 }
    }
}

/// What steers the robots around each other: the paper's fuzzy avoidance (default), ORCA,
/// or nothing (goal force only), for comparisons on the same scenes.
#[derive(Resource, Debug, Clone, Copy, Default, PartialEq, Reflect, Serialize, Deserialize)]
#[reflect(Resource, Default)]
pub enum SwarmController {
    /// Internal + goal + fuzzy avoidance forces (eq. 3).
    #[default]
    Fuzzy,
    /// ORCA: the preferred velocity is the fuzzy internal plus goal velocity (the goal force
    /// following the same waypoints and routes), and ORCA picks the nearest velocity that
    /// avoids every neighbouring robot (of any swarm) for `time_horizon` seconds and every
    /// static collider for `obstacle_time_horizon` seconds.
    Orca(OrcaSettings),
    /// The goal force only: no formation keeping, no avoidance.
    GoalOnly,
}

/// Buffers the ORCA system reuses from step to step.
#[derive(Default)]
pub(crate) struct OrcaScratch {
    neighbours: Vec<(Entity, dodgy_2d::Agent)>,
    /// The neighbours in entity order, as `dodgy_2d` takes them.
    agents: Vec<Cow<'static, dodgy_2d::Agent>>,
    hits: Vec<Entity>,
    commanded: Vec<(Entity, Vec2)>,
    /// The static colliders as ORCA polygons, each with its index in `shapes`.
    obstacles: Vec<(usize, dodgy_2d::Obstacle)>,
    shapes: Vec<StaticShape>,
}

/// A static collider as a closed ORCA obstacle (vertices counter-clockwise, world frame):
/// a ball as its circumscribed 16-gon, a cuboid or convex polygon as itself, any other shape
/// as its bounding box.
fn orca_obstacle(shape: &dyn Shape, pose: &Pose, aabb: (Vec2, Vec2)) -> dodgy_2d::Obstacle {
    let local: Vec<Vec2> = if let Some(ball) = shape.as_ball() {
        let sides = 16;
        let r = ball.radius / (std::f32::consts::PI / sides as f32).cos();
        (0..sides)
            .map(|k| Vec2::from_angle(std::f32::consts::TAU * k as f32 / sides as f32) * r)
            .collect()
    } else if let Some(cuboid) = shape.as_cuboid() {
        let h = cuboid.half_extents;
        vec![Vec2::new(-h.x, -h.y), Vec2::new(h.x, -h.y), Vec2::new(h.x, h.y), Vec2::new(-h.x, h.y)]
    } else if let Some(polygon) = shape.as_convex_polygon() {
        polygon.points().to_vec()
    } else {
        let (min, max) = aabb;
        let corners = [min, Vec2::new(max.x, min.y), max, Vec2::new(min.x, max.y)];
        return dodgy_2d::Obstacle::Closed { vertices: corners.map(glam_29).to_vec() };
    };
    let vertices = local.into_iter().map(|p| glam_29(pose.transform_point(p))).collect();
    dodgy_2d::Obstacle::Closed { vertices }
}

fn glam_29(v: Vec2) -> dodgy_2d::Vec2 {
    dodgy_2d::Vec2::new(v.x, v.y)
}

/// Replaces each robot's commanded velocity by ORCA's avoiding velocity (runs after the
/// fuzzy forces, before actuation, only under [`SwarmController::Orca`]).
///
/// Neighbours come from Rapier's broad phase (a ball query of `neighbor_distance`),
/// sorted by entity so the result does not depend on the query's order. `dodgy_2d` picks a
/// random direction for two agents at the same point; a neighbour exactly on top of a
/// robot is moved a thousandth of a unit along `x` (away from the smaller entity) first, so
/// the choice is deterministic.
pub(crate) fn orca_velocities(
    controller: Res<SwarmController>,
    timestep: Res<TimestepMode>,
    substeps: Res<super::PhysicsSubsteps>,
    context: ReadRapierContext,
    mut robots: Query<(Entity, &Transform, &Velocity, &Robot, &mut RobotForces)>,
    statics: StaticQuery,
    mut scratch: Local<OrcaScratch>,
) {
    let OrcaScratch { neighbours, agents, hits, commanded, obstacles, shapes } = &mut *scratch;
    let SwarmController::Orca(settings) = *controller else { return };
    collect_statics(&statics, shapes);
    obstacles.clear();
    for (k, s) in shapes.iter().enumerate() {
        if let Ok((_, collider, ..)) = statics.get(s.entity) {
            let obstacle = orca_obstacle(collider.raw.as_ref(), &s.pose, (s.mins, s.maxs));
            obstacles.push((k, obstacle));
        }
    }
    let Ok(context) = context.single() else { return };
    let dt = super::control_dt(&timestep, *substeps);
    let agent = |t: &Transform, v: &Velocity, r: &Robot| dodgy_2d::Agent {
        position: glam_29(t.translation.truncate()),
        velocity: glam_29(v.linear),
        radius: r.radius,
        avoidance_responsibility: 1.0,
    };
    let options = dodgy_2d::AvoidanceOptions {
        obstacle_margin: 0.0,
        time_horizon: settings.time_horizon,
        obstacle_time_horizon: settings.obstacle_time_horizon,
    };
    let ball = Ball::new(settings.neighbor_distance);
    commanded.clear();
    for (entity, transform, velocity, robot, forces) in robots.iter() {
        let me = agent(transform, velocity, robot);
        let position = transform.translation.truncate();
        neighbours.clear();
        hits.clear();
        context.with_query_pipeline(QueryFilter::default(), |q| {
            hits.extend(q.intersect_shape(position, 0.0, &ball));
        });
        for &other in hits.iter() {
            if other == entity {
                continue;
            }
            if let Ok((_, t, v, r, _)) = robots.get(other) {
                let mut a = agent(t, v, r);
                if a.position == me.position {
                    let away = if other > entity { 1e-3 } else { -1e-3 };
                    a.position.x += away;
                }
                neighbours.push((other, a));
            }
        }
        neighbours.sort_by_key(|(e, _)| *e);
        agents.clear();
        agents.extend(neighbours.drain(..).map(|(_, a)| Cow::Owned(a)));
        // The obstacles it could reach within their horizon.
        let reach = settings.obstacle_time_horizon.max(0.0) * robot.max_speed + robot.radius;
        let near: Vec<Cow<dodgy_2d::Obstacle>> = obstacles
            .iter()
            .filter(|(k, _)| shapes[*k].box_distance(position) <= reach)
            .map(|(_, o)| Cow::Borrowed(o))
            .collect();
        let v = me.compute_avoiding_velocity(
            agents,
            &near,
            glam_29(forces.commanded),
            robot.max_speed,
            dt,
            &options,
        );
        let v = Vec2::new(v.x, v.y);
        commanded.push((entity, if v.is_finite() { v } else { Vec2::ZERO }));
    }
    for &(entity, v) in commanded.iter() {
        if let Ok((.., mut forces)) = robots.get_mut(entity) {
            forces.swarm = v - forces.commanded;
            forces.commanded = v;
        }
    }
}
