use nalgebra::SVector;

use super::{ObstacleController, tangent};

/// The sine of the angle within which a heading counts as straight at the obstacle (3°).
const HEAD_ON: f32 = 0.052;

/// The obstacle-avoidance force on one robot from one static obstacle, in the form of the
/// swarm avoidance force (eq. 15–17) with the obstacle's nearest point in place of the other
/// swarm.
///
/// `gap` is the distance from the robot's body to the obstacle's surface (negative where they
/// overlap) and `away` the unit vector from the obstacle's nearest point to the robot (the
/// surface normal there). `u = gap − d*_obs`; where `u ≥ 0` there is no force. Otherwise
/// `f = −F_obs(u) · (n + w·t)`, with `n = away` and `w = clamp(−heading · n, 0, 1)`: the
/// robot steps aside only as much as its `heading` (the unit direction it wants to go, or
/// zero) points into the obstacle, so one moving along a wall or past an obstacle is pushed
/// off it but not turned. The side step `t` is along the surface, the way the heading
/// already slides (so a robot meeting a wall at an angle follows it toward its goal, not
/// away from it); a robot heading straight at the obstacle (the heading within 3° of `−n`)
/// takes eq. 17's tangent ([`tangent`]): to its right with `Passing::Right`.
///
/// A NaN `gap` or a non-finite `away` gives no force.
pub fn obstacle_force<const D: usize>(
    away: &SVector<f32, D>,
    gap: f32,
    heading: &SVector<f32, D>,
    controller: &ObstacleController,
) -> SVector<f32, D> {
    let u = gap - controller.safe_distance;
    if u.is_nan() || u >= 0.0 || !away.iter().all(|c| c.is_finite()) {
        return SVector::zeros();
    }
    let into = -heading.dot(away);
    let w = if into > 0.0 { into.min(1.0) } else { 0.0 };
    let t = tangent(away, controller.passing);
    let slide = heading.dot(&t);
    let side = if slide < -HEAD_ON { -t } else { t };
    (away + side * w) * -controller.system.eval(u)
}
