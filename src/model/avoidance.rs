use nalgebra::SVector;
use serde::{Deserialize, Serialize};

use super::{AvoidanceController, SwarmDisc, axis, direction, effective_distance};

/// Which side two swarms pass each other on.
///
/// Facing the other swarm, each swarm steps to its own right (`Right`, the default, like road
/// traffic that keeps right) or to its own left (`Left`).
#[derive(
    Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Serialize, Deserialize, bevy::reflect::Reflect,
)]
pub enum Passing {
    /// Keep right: `t = (−n_y, n_x)`, a quarter turn counter-clockwise of `n`.
    #[default]
    Right,
    /// Keep left: `t = (n_y, −n_x)`, a quarter turn clockwise of `n`.
    Left,
}

/// The unit tangent `t_ij` of eq. 17 for the normal `n_ij` (pointing away from the other
/// swarm).
///
/// In 2-D, `Right` turns `n` a quarter turn counter-clockwise, `(−n_y, n_x)`: a swarm facing
/// the other one (along `−n`) steps to its right. In 3-D, `t = up × n` with `up = +z` (for
/// `Right`), the same quarter turn about the vertical, so a 3-D scene in the plane `z = 0`
/// moves exactly as the 2-D one; where `n` is vertical that cross product vanishes and `t` is
/// `±y`. In 1-D there is no side to step to and `t = 0`; beyond 3-D the first three
/// components are used.
pub fn tangent<const D: usize>(n: &SVector<f32, D>, passing: Passing) -> SVector<f32, D> {
    let mut t = SVector::<f32, D>::zeros();
    if D >= 2 {
        t[0] = -n[1];
        t[1] = n[0];
        if D >= 3 {
            let planar = (t[0] * t[0] + t[1] * t[1]).sqrt();
            if planar > 1e-6 {
                t[0] /= planar;
                t[1] /= planar;
            } else {
                t[0] = 0.0;
                t[1] = if n[2] >= 0.0 { 1.0 } else { -1.0 };
            }
        }
    }
    match passing {
        Passing::Right => t,
        Passing::Left => -t,
    }
}

/// The avoidance force of swarm `own` against swarm `other` (eq. 15–17).
///
/// `u = d − d*_ij` with `d` the [`effective_distance`] and `d*_ij` the
/// [`pair_safe_distance`] (read on the curve's scale, see [`PairDistance`](super::PairDistance));
/// where `u ≥ 0` there is no force.
/// Otherwise `f = −F_av(u) · (n + t)` with `n = (c_own − c_other)/|c_own − c_other|` and `t`
/// from [`tangent`]. Where the centroids coincide `n` is `fallback_normal` (which
/// [`avoidance_forces`] sets to `±` the first axis, opposite for the two swarms: `+` for the lower index).
///
/// **Deviation from the paper.** Eq. 17 multiplies the output `F_av(u) ≤ 0` by `n + t`,
/// which would pull the swarms *towards* each other; we negate it so the force points away
/// from the other swarm, plus the side step.
pub fn avoidance_force<const D: usize>(
    own: &SwarmDisc<D>,
    other: &SwarmDisc<D>,
    controller: &AvoidanceController,
    fallback_normal: SVector<f32, D>,
) -> SVector<f32, D> {
    let towards = direction(&other.centroid, &own.centroid);
    let safe = safe_distance_along(own, other, controller, towards.map(|(n, _)| n));
    let mut u = effective_distance(own, other) - safe;
    if u.is_nan() || u >= 0.0 {
        return SVector::zeros();
    }
    if controller.pair.is_some() {
        // The pair's range [−d*_ij, 0] read as the curve's [−d*, 0].
        u = if safe > 0.0 {
            u / safe * controller.safe_distance
        } else {
            -controller.safe_distance
        };
    }
    let n = towards.map_or(fallback_normal, |(unit, _)| unit);
    (n + tangent(&n, controller.passing)) * -controller.system.eval(u)
}

/// The safe distance `d*_ij` between swarms `own` and `other` (eq. 15): the controller's
/// `safe_distance`, or its [`PairDistance`](super::PairDistance) rule for the pair.
pub fn pair_safe_distance<const D: usize>(
    own: &SwarmDisc<D>,
    other: &SwarmDisc<D>,
    controller: &AvoidanceController,
) -> f32 {
    let normal = direction(&other.centroid, &own.centroid).map(|(n, _)| n);
    safe_distance_along(own, other, controller, normal)
}

/// [`pair_safe_distance`] with the unit vector from `other` to `own` already known (`None`
/// where the centroids coincide), so [`avoidance_force`] finds it once.
fn safe_distance_along<const D: usize>(
    own: &SwarmDisc<D>,
    other: &SwarmDisc<D>,
    controller: &AvoidanceController,
    normal: Option<SVector<f32, D>>,
) -> f32 {
    let Some(pair) = controller.pair else { return controller.safe_distance };
    let closing = normal.map_or(0.0, |n| closing_along(own, other, &n));
    let share = if pair.swarm_speed > 0.0 { (closing / pair.swarm_speed).min(1.0) } else { 1.0 };
    let swarms = pair.swarm * (own.outer_radius() + other.outer_radius()) * share;
    let robots = pair.robot * (own.robot_radius + other.robot_radius) + pair.closing_time * closing;
    swarms.max(robots)
}

/// How fast the centroids of `a` and `b` approach each other: `−(v_a − v_b) · n`, `n` the unit
/// vector from `b` to `a`; 0 while they part, stand, coincide, or a velocity is not finite.
pub fn closing_speed<const D: usize>(a: &SwarmDisc<D>, b: &SwarmDisc<D>) -> f32 {
    direction(&b.centroid, &a.centroid).map_or(0.0, |(n, _)| closing_along(a, b, &n))
}

/// [`closing_speed`] along the known unit vector `n` from `b` to `a`.
fn closing_along<const D: usize>(a: &SwarmDisc<D>, b: &SwarmDisc<D>, n: &SVector<f32, D>) -> f32 {
    let closing = -(a.velocity - b.velocity).dot(n);
    if closing > 0.0 && closing.is_finite() { closing } else { 0.0 }
}

/// The total avoidance force on each swarm (eq. 18): `out[i] = Σ_{j≠i} f_ij`, each swarm
/// with its own controller. `discs`, `controllers` and `out` are indexed alike (the shortest
/// of them bounds the work); the sum runs in index order, so it is deterministic.
///
/// Every robot of swarm `i` receives `out[i]`, so a formation moves as one.
pub fn avoidance_forces<const D: usize>(
    discs: &[SwarmDisc<D>],
    controllers: &[&AvoidanceController],
    out: &mut [SVector<f32, D>],
) {
    let n = discs.len().min(controllers.len()).min(out.len());
    for (i, out) in out[..n].iter_mut().enumerate() {
        *out = avoidance_force_sum(i, &discs[..n], controllers[i]);
    }
}

/// Swarm `i`'s term of [`avoidance_forces`]: `Σ_{j≠i} f_ij` over every disc, in index order,
/// with its own `controller` (eq. 18). Each swarm's sum depends on no other's, so callers may
/// compute them on different threads.
pub fn avoidance_force_sum<const D: usize>(
    i: usize,
    discs: &[SwarmDisc<D>],
    controller: &AvoidanceController,
) -> SVector<f32, D> {
    let mut sum = SVector::zeros();
    for (j, other) in discs.iter().enumerate() {
        if i != j {
            let fallback = if i < j { axis(0) } else { -axis::<D>(0) };
            sum += avoidance_force(&discs[i], other, controller, fallback);
        }
    }
    sum
}
