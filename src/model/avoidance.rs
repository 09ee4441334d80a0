use nalgebra::SVector;
use serde::{Deserialize, Serialize};

use super::{AvoidanceController, SwarmDisc, axis, direction};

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
/// `u = d − d*_ij` with `d` the [`effective_distance`](super::effective_distance) (or eq. 14
/// as printed, as the controller's [`SwarmGap`](super::SwarmGap) says) and `d*_ij` the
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
    let mut u = controller.distance.between(own, other) - safe;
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
    let own = &discs[i];
    // A pair surely beyond its safe distance adds `+0`, which changes no bit of a sum that
    // starts at `+0` (it never becomes `−0`): skipping it gives the same sum.
    let others =
        (0..discs.len()).filter(|&j| !surely_beyond_safe_distance(own, &discs[j], controller));
    avoidance_force_sum_among(i, discs, others, controller)
}

/// [`avoidance_force_sum`] over the discs `others` only (indices into `discs`, increasing,
/// `i` among them or not): the same sum, bit for bit, wherever `others` holds every `j ≠ i`
/// whose force is not zero, as the candidates of a spatial index built with
/// [`AvoidanceReach`] do (the pairs it leaves out are surely beyond their safe distance).
pub fn avoidance_force_sum_among<const D: usize>(
    i: usize,
    discs: &[SwarmDisc<D>],
    others: impl IntoIterator<Item = usize>,
    controller: &AvoidanceController,
) -> SVector<f32, D> {
    avoidance_force_sum_seen(i, discs, others, controller, |_, disc| *disc)
}

/// [`avoidance_force_sum_among`] with each other disc as swarm `i` perceives it: `seen(j,
/// disc)` (the disc itself for ideal robots; with errors under [`Noise`](crate::plugin::Noise)).
pub fn avoidance_force_sum_seen<const D: usize>(
    i: usize,
    discs: &[SwarmDisc<D>],
    others: impl IntoIterator<Item = usize>,
    controller: &AvoidanceController,
    seen: impl Fn(usize, &SwarmDisc<D>) -> SwarmDisc<D>,
) -> SVector<f32, D> {
    let mut sum = SVector::zeros();
    let own = &discs[i];
    for j in others.into_iter().filter(|&j| j != i) {
        let fallback = if i < j { axis(0) } else { -axis::<D>(0) };
        sum += avoidance_force(own, &seen(j, &discs[j]), controller, fallback);
    }
    sum
}

/// Per-swarm parts of a bound on the centre distance within which one swarm's avoidance sum
/// can feel another: for every pair of finite discs of non-negative radii,
/// `|c_own − c_other| ≥ (1 + ε)² · (own + other + C · |v_own − v_other|₁)` makes the pair's
/// force exactly zero, with `own` from the swarm's own controller ([`AvoidanceReach::own`]),
/// `other` from the other swarm's disc and the largest pair-rule coefficients of all
/// controllers ([`AvoidanceReach::other`]), and `C` the largest closing time. A spatial index
/// over the swarms (their centres and velocities) finds each sum's pairs with it.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct AvoidanceReach {
    swarm: f64,
    robot: f64,
    closing_time: f64,
}

/// `(1 + ε)²` of [`beyond_safe_distance`], and a little more for the `f64` sums.
const REACH_SCALE: f64 = (1.0 + ROUNDING_MARGIN) * (1.0 + ROUNDING_MARGIN) * (1.0 + 1e-6);

impl AvoidanceReach {
    /// The largest pair-rule coefficients among `controllers` (0 where none has a rule).
    pub fn widest<'a>(controllers: impl IntoIterator<Item = &'a AvoidanceController>) -> Self {
        let mut widest = Self::default();
        for pair in controllers.into_iter().filter_map(|c| c.pair) {
            widest.swarm = widest.swarm.max(f64::from(pair.swarm).abs());
            widest.robot = widest.robot.max(f64::from(pair.robot).abs());
            widest.closing_time = widest.closing_time.max(f64::from(pair.closing_time).abs());
        }
        widest
    }

    /// The own swarm's part: its covering radius, and its controller's safe distance (for a
    /// pair rule, the terms that read the own swarm, at their largest).
    pub fn own<const D: usize>(disc: &SwarmDisc<D>, controller: &AvoidanceController) -> f64 {
        let covering = f64::from(disc.outer_radius());
        covering
            + match controller.pair {
                None => f64::from(controller.safe_distance).max(0.0),
                Some(pair) => {
                    f64::from(pair.swarm).abs() * covering
                        + f64::from(pair.robot).abs() * f64::from(disc.robot_radius)
                }
            }
    }

    /// The other swarm's part, with the widest coefficients.
    pub fn other<const D: usize>(&self, disc: &SwarmDisc<D>) -> f64 {
        let covering = f64::from(disc.outer_radius());
        covering * (1.0 + self.swarm) + self.robot * f64::from(disc.robot_radius)
    }

    /// A reach for a symmetric index: the larger of the two parts, scaled by `(1 + ε)²` and
    /// rounded up, so that a pair that may feel a force has its centres closer than the sum of
    /// the two reaches and [`AvoidanceReach::weight`] times `|v_a − v_b|₁`. NaN for a disc with
    /// a negative or non-finite radius (the index then pairs it with every other).
    pub fn reach<const D: usize>(
        &self,
        disc: &SwarmDisc<D>,
        controller: &AvoidanceController,
    ) -> f32 {
        if !(disc.radius >= 0.0 && disc.robot_radius >= 0.0) {
            return f32::NAN;
        }
        round_up(Self::own(disc, controller).max(self.other(disc)) * REACH_SCALE)
    }

    /// The weight of the velocities' difference: the largest closing time, scaled as
    /// [`AvoidanceReach::reach`] is.
    pub fn weight(&self) -> f32 {
        round_up(self.closing_time * REACH_SCALE)
    }
}

/// The `f32` at or above `x`.
fn round_up(x: f64) -> f32 {
    match x as f32 {
        r if f64::from(r) >= x => r,
        r => r.next_up(),
    }
}

/// Relative margin of [`surely_beyond_safe_distance`] over the rounding of [`avoidance_force`]'s
/// `f32` arithmetic (a few units of `2⁻²⁴ ≈ 6·10⁻⁸` each).
const ROUNDING_MARGIN: f64 = 1e-5;

/// Whether `own` and `other` are surely farther apart than any safe distance `controller`
/// gives the pair, so that [`avoidance_force`] is exactly zero (`u ≥ 0`) whatever its
/// rounding: their centroids at least [`beyond_safe_distance`] apart (in `f64`, squared).
pub(crate) fn surely_beyond_safe_distance<const D: usize>(
    own: &SwarmDisc<D>,
    other: &SwarmDisc<D>,
    controller: &AvoidanceController,
) -> bool {
    beyond_safe_distance(own, other, controller).is_some_and(|reach| {
        let offset = own.centroid.cast::<f64>() - other.centroid.cast::<f64>();
        offset.norm_squared() >= reach * reach
    })
}

/// The centre distance beyond which two swarms surely feel no avoidance: `(O + S)(1 + ε)²`,
/// `O` the two covering radii and `S` an upper bound of the pair's safe distance
/// (`safe_distance`, or for a [`PairDistance`](super::PairDistance) rule its two terms at their
/// largest: the share at 1, the closing speed at most `|v_own − v_other|₁`), `ε` the
/// [`ROUNDING_MARGIN`]. `None` where something is not finite or a radius sum is negative (the
/// exact path decides those pairs).
fn beyond_safe_distance<const D: usize>(
    own: &SwarmDisc<D>,
    other: &SwarmDisc<D>,
    controller: &AvoidanceController,
) -> Option<f64> {
    let f = f64::from;
    let covering = f(own.outer_radius()) + f(other.outer_radius());
    let safe = match controller.pair {
        None => f(controller.safe_distance),
        Some(pair) => {
            let robots = f(own.robot_radius) + f(other.robot_radius);
            let closing: f64 = (own.velocity - other.velocity).iter().map(|&v| f(v).abs()).sum();
            let swarms = f(pair.swarm).abs() * covering;
            let robots = f(pair.robot).abs() * robots + f(pair.closing_time).abs() * closing;
            swarms.max(robots)
        }
    };
    let safe = safe * (1.0 + ROUNDING_MARGIN);
    (covering >= 0.0 && safe <= f(f32::MAX))
        .then(|| (covering + safe.max(0.0)) * (1.0 + ROUNDING_MARGIN))
}

#[cfg(test)]
mod tests {
    use nalgebra::Vector2;
    use proptest::prelude::*;

    use super::*;
    use crate::fuzzy::Peaks;
    use crate::model::PairDistance;

    fn controller(safe_distance: f32, pair: Option<PairDistance>) -> AvoidanceController {
        let system = Peaks::new(vec![-100.0, -50.0, -20.0, 0.0], vec![-80.0, -40.0, -12.0, 0.0]);
        AvoidanceController {
            safe_distance,
            pair,
            system: system.unwrap(),
            passing: Passing::Right,
            distance: crate::model::SwarmGap::default(),
        }
    }

    fn disc(x: f32, y: f32, radius: f32, robot_radius: f32, v: (f32, f32)) -> SwarmDisc<2> {
        let (centroid, velocity) = (Vector2::new(x, y), Vector2::new(v.0, v.1));
        SwarmDisc { centroid, radius, robot_radius, velocity }
    }

    /// The sum as eq. 18 writes it: every other swarm's force, none skipped.
    fn every_pair(i: usize, discs: &[SwarmDisc<2>], c: &AvoidanceController) -> Vector2<f32> {
        let mut sum = Vector2::zeros();
        for (j, other) in discs.iter().enumerate().filter(|&(j, _)| j != i) {
            let fallback = if i < j { Vector2::x() } else { -Vector2::x() };
            sum += avoidance_force(&discs[i], other, c, fallback);
        }
        sum
    }

    fn rule() -> impl Strategy<Value = Option<PairDistance>> {
        prop::option::of((0.0f32..4.0, 0.0f32..60.0, 0.0f32..4.0, 0.0f32..3.0).prop_map(
            |(swarm, swarm_speed, robot, closing_time)| PairDistance {
                swarm,
                swarm_speed,
                robot,
                closing_time,
            },
        ))
    }

    proptest! {
        /// At the edge of the skip, within a few margins either side: a skipped pair feels
        /// exactly no force. Velocities along the line of centres (or none), so the pair's
        /// closing speed reaches the bound's.
        #[test]
        fn a_pair_surely_beyond_its_safe_distance_feels_no_force(
            (x, y) in (-1e4f32..1e4, -1e4f32..1e4),
            radii in (0.0f32..400.0, 0.0f32..20.0, 0.0f32..400.0, 0.0f32..20.0),
            speeds in (-80.0f32..80.0, -80.0f32..80.0),
            along in any::<bool>(),
            angle in 0.0f32..std::f32::consts::TAU,
            t in -4e-5f64..4e-5,
            safe in 0.0f32..500.0,
            pair in rule(),
        ) {
            let c = controller(safe, pair);
            let (dx, dy) = if along { (1.0, 0.0) } else { (angle.cos(), angle.sin()) };
            let own = disc(x, y, radii.0, radii.1, (speeds.0, 0.0));
            let mut other = disc(x, y, radii.2, radii.3, (speeds.1, 0.0));
            let reach = beyond_safe_distance(&own, &other, &c).unwrap();
            let d = (reach * (1.0 + t)) as f32;
            other.centroid = Vector2::new(x + d * dx, y + d * dy);
            if surely_beyond_safe_distance(&own, &other, &c) {
                let f = avoidance_force(&own, &other, &c, Vector2::x());
                prop_assert_eq!(f, Vector2::zeros(), "reach {} at {}", reach, d);
            }
        }

        /// The row sum with the skip is bit for bit the sum over every pair.
        #[test]
        fn skipping_changes_no_bit_of_the_sum(
            swarms in prop::collection::vec(
                ((-3e3f32..3e3, -3e3f32..3e3), (0.0f32..300.0, 1.0f32..15.0),
                 (-60.0f32..60.0, -60.0f32..60.0)),
                2..24),
            safe in 0.0f32..600.0,
            pair in rule(),
        ) {
            let c = controller(safe, pair);
            let discs: Vec<_> =
                swarms.iter().map(|&((x, y), (r, s), v)| disc(x, y, r, s, v)).collect();
            for i in 0..discs.len() {
                let (kept, all) = (avoidance_force_sum(i, &discs, &c), every_pair(i, &discs, &c));
                prop_assert_eq!((kept.x.to_bits(), kept.y.to_bits()), (all.x.to_bits(), all.y.to_bits()));
            }
        }
    }

    #[test]
    fn only_pairs_beyond_every_safe_distance_they_could_have_are_skipped() {
        let fixed = controller(100.0, None);
        let a = disc(0.0, 0.0, 40.0, 8.0, (0.0, 0.0));
        // Covering radii 48 + 48 and 100 of safe distance: the force ends at 196.
        let at = |x: f32| disc(x, 0.0, 40.0, 8.0, (0.0, 0.0));
        assert!(surely_beyond_safe_distance(&a, &at(197.0), &fixed));
        assert!(surely_beyond_safe_distance(&a, &at(-1e6), &fixed));
        // At 196 the force is zero too, but within the margin: computed, not skipped.
        assert_eq!(avoidance_force(&a, &at(196.0), &fixed, Vector2::x()), Vector2::zeros());
        assert!(!surely_beyond_safe_distance(&a, &at(196.0), &fixed));
        assert!(!surely_beyond_safe_distance(&a, &at(150.0), &fixed));
        // A pair rule: robots' term 2 · 16 + 1 s of closing speed, the swarms' 0.5 · 96.
        let rule = PairDistance { swarm: 0.5, swarm_speed: 10.0, robot: 2.0, closing_time: 1.0 };
        let paired = controller(100.0, Some(rule));
        assert!(surely_beyond_safe_distance(&a, &at(145.0), &paired));
        assert!(!surely_beyond_safe_distance(&a, &at(143.0), &paired));
        // Closing at 40 (in either swarm's velocity, by its size): the robots' term is 72.
        let closing = disc(0.0, 0.0, 40.0, 8.0, (30.0, -10.0));
        assert!(!surely_beyond_safe_distance(&closing, &at(145.0), &paired));
        assert!(surely_beyond_safe_distance(&closing, &at(169.0), &paired));
        // Nothing is skipped that is not finite, or of a negative size.
        let odd = |radius: f32, v: f32| disc(1e4, 0.0, radius, 8.0, (v, 0.0));
        assert!(!surely_beyond_safe_distance(&a, &odd(f32::NAN, 0.0), &fixed));
        assert!(!surely_beyond_safe_distance(&a, &odd(-1e3, 0.0), &fixed));
        assert!(!surely_beyond_safe_distance(&a, &odd(40.0, f32::INFINITY), &paired));
        assert!(!surely_beyond_safe_distance(&a, &odd(40.0, 0.0), &controller(f32::NAN, None)));
        let endless = controller(f32::INFINITY, None);
        assert!(!surely_beyond_safe_distance(&a, &odd(40.0, 0.0), &endless));
        assert!(surely_beyond_safe_distance(&a, &odd(40.0, 0.0), &controller(-50.0, None)));
    }
}
