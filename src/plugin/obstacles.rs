//! The obstacle-avoidance force's view of the world: every collider that is not a robot or a
//! `Sensor` (scene obstacles, walls, a game's own bodies), measured with parry's exact
//! contact query from each robot near it.

use bevy::prelude::*;
use bevy_rapier2d::parry::math::Pose;
use bevy_rapier2d::parry::query;
use bevy_rapier2d::parry::shape::Ball;
use nalgebra::Vector2;

use super::contacts::{StaticQuery, static_pose};
use crate::model::{self, ObstacleController};

/// A static collider as a system saw it: its pose, bounding box and whether it is a wall
/// (the forces, the router, ORCA and the contact pass all read them this way).
#[derive(Clone, PartialEq)]
pub(crate) struct StaticShape {
    pub(crate) entity: Entity,
    pub(crate) pose: Pose,
    pub(crate) mins: Vec2,
    pub(crate) maxs: Vec2,
    pub(crate) wall: bool,
}

impl StaticShape {
    /// The distance from `p` to the bounding box (0 inside it): a lower bound of the
    /// distance to the shape.
    pub(crate) fn box_distance(&self, p: Vec2) -> f32 {
        self.box_gap(p, p)
    }

    /// The distance from the box `lo..hi` to the bounding box (0 where they overlap), with
    /// the same operations as [`box_distance`](Self::box_distance): for every `p` in
    /// `lo..hi` it is at most `box_distance(p)`, rounding included (each step is monotone).
    pub(crate) fn box_gap(&self, lo: Vec2, hi: Vec2) -> f32 {
        box_offset(lo, hi, self.mins, self.maxs).length()
    }
}

/// The offset between the boxes `a_lo..a_hi` and `b_lo..b_hi` (zero where they overlap): no
/// point of one is nearer than its length to a point of the other. A box of one point
/// (`lo == hi`) gives a point's offset from a box.
pub(crate) fn box_offset(a_lo: Vec2, a_hi: Vec2, b_lo: Vec2, b_hi: Vec2) -> Vec2 {
    (b_lo - a_hi).max(a_lo - b_hi).max(Vec2::ZERO)
}

/// Every static collider's pose and bounding box, in the query's (fixed) order.
pub(crate) fn collect_statics(statics: &StaticQuery, out: &mut Vec<StaticShape>) {
    out.clear();
    for (entity, collider, global, transform, child, wall) in statics {
        let pose = static_pose(global, transform, child);
        let aabb = collider.raw.compute_aabb(&pose);
        out.push(StaticShape { entity, pose, mins: aabb.mins, maxs: aabb.maxs, wall });
    }
}

/// The obstacle force on a robot (a ball of `radius` at `position`, wanting to go along
/// `heading`): [`model::obstacle_force`] summed over the static colliders whose surface is
/// within the safe distance, in `shapes` order (with a safe distance of 0, those the robot
/// overlaps). Colliders whose bounding box is farther are skipped without a query.
pub(crate) fn obstacle_force_on(
    position: Vec2,
    radius: f32,
    heading: Vector2<f32>,
    controller: &ObstacleController,
    shapes: &[StaticShape],
    statics: &StaticQuery,
) -> Vector2<f32> {
    let reach = controller.safe_distance;
    let mut force = Vector2::zeros();
    if reach.is_nan() || !position.is_finite() {
        return force;
    }
    let ball = Ball::new(radius.max(0.0));
    let robot = Pose::translation(position.x, position.y);
    for s in shapes {
        if s.box_distance(position) - radius >= reach {
            continue;
        }
        let Ok((_, collider, ..)) = statics.get(s.entity) else { continue };
        if let Ok(Some(contact)) =
            query::contact(&robot, &ball, &s.pose, collider.raw.as_ref(), reach.max(0.0))
        {
            // `normal1` is the robot's outward normal toward the obstacle.
            let away = Vector2::new(-contact.normal1.x, -contact.normal1.y);
            force += model::obstacle_force(&away, contact.dist, &heading, controller);
        }
    }
    force
}
