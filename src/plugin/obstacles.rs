//! The obstacle-avoidance force's view of the world: every collider that is not a robot or a
//! `Sensor` (scene obstacles, walls, a game's own bodies), measured with parry's exact
//! contact query from each robot near it.

use crate::dim::rapier::parry::math::Pose;
use crate::dim::rapier::parry::query;
use crate::dim::rapier::parry::shape::Ball;
use crate::dim::rapier::prelude::RigidBody;
use crate::dim::{NaVect, Vect, pose_at, right_of, to_na, to_vect};
use bevy::prelude::*;

use super::contacts::{StaticQuery, static_pose};
use crate::model::{self, ObstacleController};

/// A collider that is not a robot as a system saw it: its pose, bounding box, whether it is
/// a wall, and whether and how it moves (the forces, the router, ORCA and the contact pass all
/// read them this way).
#[derive(Clone, PartialEq)]
pub(crate) struct StaticShape {
    pub(crate) entity: Entity,
    pub(crate) pose: Pose,
    pub(crate) mins: Vect,
    pub(crate) maxs: Vect,
    pub(crate) wall: bool,
    /// Its body is kinematic or dynamic (a fixed body, or none, does not move): routes are
    /// not planned round it.
    pub(crate) moving: bool,
    /// Its body's linear velocity: a [`Patrol`](super::Patrol)'s, else its `Velocity`'s (zero
    /// where it does not move or has neither).
    pub(crate) velocity: Vect,
}

impl StaticShape {
    /// The distance from `p` to the bounding box (0 inside it): a lower bound of the
    /// distance to the shape.
    pub(crate) fn box_distance(&self, p: Vect) -> f32 {
        self.box_gap(p, p)
    }

    /// The distance from the box `lo..hi` to the bounding box (0 where they overlap), with
    /// the same operations as [`box_distance`](Self::box_distance): for every `p` in
    /// `lo..hi` it is at most `box_distance(p)`, rounding included (each step is monotone).
    pub(crate) fn box_gap(&self, lo: Vect, hi: Vect) -> f32 {
        box_offset(lo, hi, self.mins, self.maxs).length()
    }

    /// How much farther than the safe distance the obstacle force feels it: as far as it
    /// moves in `lookahead` seconds (0 for a collider that does not move).
    pub(crate) fn ahead(&self, lookahead: f32) -> f32 {
        if self.moving { lookahead.max(0.0) * self.velocity.length() } else { 0.0 }
    }
}

/// The offset between the boxes `a_lo..a_hi` and `b_lo..b_hi` (zero where they overlap): no
/// point of one is nearer than its length to a point of the other. A box of one point
/// (`lo == hi`) gives a point's offset from a box.
pub(crate) fn box_offset(a_lo: Vect, a_hi: Vect, b_lo: Vect, b_hi: Vect) -> Vect {
    (b_lo - a_hi).max(a_lo - b_hi).max(Vect::ZERO)
}

/// Every static collider's pose and bounding box, in the query's (fixed) order.
pub(crate) fn collect_statics(statics: &StaticQuery, out: &mut Vec<StaticShape>) {
    out.clear();
    for (entity, collider, global, transform, child, wall, body, velocity, patrol) in statics {
        let pose = static_pose(global, transform, child);
        let aabb = collider.raw.compute_aabb(&pose);
        let moving = body.is_some_and(|b| *b != RigidBody::Fixed);
        // A patrol knows its velocity; Rapier writes a game body's into its `Velocity`.
        let velocity = match (patrol, velocity) {
            _ if !moving => Vect::ZERO,
            (Some(p), _) => p.velocity(),
            (None, v) => v.map_or(Vect::ZERO, |v| v.linear),
        };
        let velocity = if velocity.is_finite() { velocity } else { Vect::ZERO };
        let (mins, maxs) = (aabb.mins, aabb.maxs);
        out.push(StaticShape { entity, pose, mins, maxs, wall, moving, velocity });
    }
}

/// The obstacle force on a robot (a ball of `radius` at `position`, wanting to go along
/// `heading`): [`model::obstacle_force`] summed over the colliders whose surface is within
/// the safe distance and the robot's sensing `range`, in `shapes` order (with a safe distance
/// of 0, those the robot overlaps). Colliders whose bounding box is farther are skipped
/// without a query.
///
/// A moving collider is also seen where it will be ([`near_or_dodge`]), and felt as much
/// farther out as it moves in [`lookahead`](ObstacleController::lookahead) seconds.
pub(crate) fn obstacle_force_on(
    (position, radius): (Vect, f32),
    heading: NaVect,
    controller: &ObstacleController,
    (shapes, range): (&[StaticShape], f32),
    statics: &StaticQuery,
) -> NaVect {
    let reach = controller.safe_distance;
    let mut force = NaVect::zeros();
    if reach.is_nan() || !position.is_finite() {
        return force;
    }
    let ball = Ball::new(radius.max(0.0));
    let robot = pose_at(position);
    for s in shapes {
        let ahead = s.ahead(controller.lookahead);
        // Nothing beyond the robot's sensing range (`Sensing::obstacle_range`) is felt.
        let felt = (reach + ahead).min(range);
        if s.box_distance(position) - radius >= felt {
            continue;
        }
        let Ok((_, collider, ..)) = statics.get(s.entity) else { continue };
        if let Ok(Some(contact)) =
            query::contact(&robot, &ball, &s.pose, collider.raw.as_ref(), felt.max(0.0))
        {
            // `normal1` is the robot's outward normal toward the obstacle.
            let away = -to_na(contact.normal1);
            let near = model::obstacle_force(&away, contact.dist, &heading, controller);
            force += match ahead > 0.0 {
                true => near_or_dodge(near, away, contact.dist, heading, s.velocity, controller),
                false => near,
            };
        }
    }
    force
}

/// The force from a moving collider: the one from where it is (`near`, as from a fixed
/// collider), or, where stronger, the one from where it will be. A collider closing on the
/// robot (its velocity `v` along the normal `away` towards the robot, when positive) is taken
/// as `lookahead · closing` nearer, and the robot is pushed out of its way at right angles to
/// its motion, to the side of its path the robot is on (a robot dead ahead steps to the side
/// its heading points to, else to the right of the collider's motion); no side step along
/// the motion (that could be towards the collider).
fn near_or_dodge(
    near: NaVect,
    away: NaVect,
    gap: f32,
    heading: NaVect,
    v: Vect,
    controller: &ObstacleController,
) -> NaVect {
    let closing = v.dot(to_vect(away));
    let speed = v.length();
    if !(closing > 0.0 && speed > 0.0) {
        return near;
    }
    // Right of the collider's motion.
    let right = to_na(right_of(v, speed));
    let side = [away.dot(&right), heading.dot(&right)].into_iter().find(|s| s.abs() > 1e-3);
    let dodge = right * side.unwrap_or(1.0).signum();
    let ahead = gap - controller.lookahead * closing;
    let early = model::obstacle_force(&dodge, ahead, &NaVect::zeros(), controller);
    if early.norm_squared() > near.norm_squared() { early } else { near }
}
