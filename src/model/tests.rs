use approx::assert_relative_eq;
use nalgebra::{SVector, Vector2, Vector3};
use proptest::prelude::*;

use super::*;
use crate::fuzzy::{FuzzySpec, Peaks};

fn peaks(input: &[f32], output: &[f32]) -> Peaks {
    Peaks::new(input.to_vec(), output.to_vec()).unwrap()
}

fn internal(sum: PairSum) -> InternalController {
    InternalController {
        desired_distance: 40.0,
        system: peaks(
            &[-32.0, -16.0, -6.0, 0.0, 6.0, 16.0, 32.0],
            &[-60.0, -30.0, -10.0, 0.0, 4.0, 8.0, 12.0],
        ),
        sum,
    }
}

fn goal() -> GoalController {
    GoalController {
        system: FuzzySpec::Uniform { sets: 4, input: (0.0, 600.0), output: (0.0, 40.0) }
            .build()
            .unwrap(),
        hold_at_goal: true,
    }
}

fn avoidance(passing: Passing) -> AvoidanceController {
    AvoidanceController {
        safe_distance: 100.0,
        pair: None,
        system: peaks(&[-100.0, -50.0, -20.0, 0.0], &[-80.0, -40.0, -12.0, 0.0]),
        passing,
        distance: SwarmGap::CoveringDiscs,
    }
}

/// Embeds planar points in D dimensions (z = 0 and beyond).
fn lift<const D: usize>(p: [f32; 2]) -> SVector<f32, D> {
    let mut v = SVector::zeros();
    v[0] = p[0];
    v[1] = p[1];
    v
}

fn finite<const D: usize>(v: &SVector<f32, D>) -> bool {
    v.iter().all(|c| c.is_finite())
}

// ---- tests written once, run in 2-D and 3-D ----

fn internal_forces_sum_to_zero<const D: usize>(points: &[[f32; 2]]) {
    let positions: Vec<SVector<f32, D>> = points.iter().map(|&p| lift(p)).collect();
    let mut out = vec![SVector::<f32, D>::zeros(); positions.len()];
    internal_forces(&positions, &internal(PairSum::Sum), &mut out);
    let sum: SVector<f32, D> = out.iter().sum();
    let scale: f32 = out.iter().map(|f| f.norm()).sum::<f32>().max(1.0);
    assert!(sum.norm() <= 1e-5 * scale, "sum {sum:?}");
}

fn internal_pair_attracts_and_repels<const D: usize>() {
    let c = internal(PairSum::Sum);
    let mut out = [SVector::<f32, D>::zeros(); 2];
    // 60 apart: e = 20 > 0, attraction F_int(20) = 8 + 4·(4/16) = 9.
    internal_forces(&[lift::<D>([0.0, 0.0]), lift::<D>([60.0, 0.0])], &c, &mut out);
    assert_relative_eq!(out[0], lift::<D>([9.0, 0.0]), epsilon = 1e-4);
    assert_relative_eq!(out[1], lift::<D>([-9.0, 0.0]), epsilon = 1e-4);
    // 30 apart: e = -10, repulsion F_int(-10) = -10 - 20·(4/10) = -18.
    internal_forces(&[lift::<D>([0.0, 0.0]), lift::<D>([0.0, 30.0])], &c, &mut out);
    assert_relative_eq!(out[0], lift::<D>([0.0, -18.0]), epsilon = 1e-4);
    // At the desired distance: no force.
    internal_forces(&[lift::<D>([0.0, 0.0]), lift::<D>([40.0, 0.0])], &c, &mut out);
    assert_relative_eq!(out[0].norm(), 0.0, epsilon = 1e-5);
}

fn coincident_robots_are_pushed_apart<const D: usize>() {
    let mut out = [SVector::<f32, D>::zeros(); 3];
    let p = lift::<D>([5.0, 5.0]);
    internal_forces(&[p, p, p], &internal(PairSum::Mean), &mut out);
    assert!(out.iter().all(finite));
    // Robot 0 is pushed one way along x, robot 2 the other, robot 1 balanced.
    assert!(out[0][0] < 0.0 && out[2][0] > 0.0);
    assert_relative_eq!(out[1].norm(), 0.0, epsilon = 1e-5);
}

fn normalisation_divides_by_n_minus_one<const D: usize>() {
    let positions: Vec<SVector<f32, D>> =
        [[0.0, 0.0], [70.0, 0.0], [0.0, 55.0], [31.0, 29.0]].iter().map(|&p| lift(p)).collect();
    let (mut raw, mut normalized) =
        (vec![SVector::<f32, D>::zeros(); 4], vec![SVector::<f32, D>::zeros(); 4]);
    internal_forces(&positions, &internal(PairSum::Sum), &mut raw);
    internal_forces(&positions, &internal(PairSum::Mean), &mut normalized);
    for (r, n) in raw.iter().zip(&normalized) {
        assert_relative_eq!(*r / 3.0, *n, epsilon = 1e-5);
    }
}

/// `MeanAttraction`, against each pair recomputed by hand: attraction divided by `N − 1`,
/// repulsion not.
fn mean_attraction_weights_pairs_by_sign<const D: usize>() {
    let positions: Vec<SVector<f32, D>> =
        [[0.0, 0.0], [70.0, 0.0], [0.0, 55.0], [25.0, 22.0]].iter().map(|&p| lift(p)).collect();
    let c = internal(PairSum::MeanAttraction);
    let mut out = vec![SVector::<f32, D>::zeros(); 4];
    internal_forces(&positions, &c, &mut out);
    let (mut attracting, mut repelling) = (0, 0);
    for i in 0..4 {
        let mut expected = SVector::<f32, D>::zeros();
        for j in (0..4).filter(|&j| j != i) {
            let offset = positions[j] - positions[i];
            let f = c.system.eval(offset.norm() - c.desired_distance);
            let weight = if f > 0.0 { 1.0 / 3.0 } else { 1.0 };
            if f > 0.0 {
                attracting += 1
            } else {
                repelling += 1
            }
            expected += offset.normalize() * f * weight;
        }
        assert_relative_eq!(out[i], expected, epsilon = 1e-4);
    }
    // The layout has both kinds of pair, so the test tells the variants apart.
    assert!(attracting > 0 && repelling > 0);
}

fn goal_force_points_to_goal<const D: usize>() {
    let g = goal();
    let at = lift::<D>([100.0, 100.0]);
    assert_eq!(goal_force(&at, &at, &g), SVector::<f32, D>::zeros());
    let f = goal_force(&lift::<D>([100.0, 100.0]), &lift::<D>([400.0, 500.0]), &g);
    // Distance 500: F_goal(500) = 40·(500/600); direction (0.6, 0.8).
    let magnitude = 40.0 * 500.0 / 600.0;
    assert_relative_eq!(f, lift::<D>([0.6 * magnitude, 0.8 * magnitude]), epsilon = 1e-3);
    // On a route: pulled towards the next point as hard as the whole way left (here 500 to
    // the point and 100 beyond it) warrants; a negative length beyond counts as none.
    let along = goal_force_along(&lift::<D>([100.0, 100.0]), &lift::<D>([400.0, 500.0]), 100.0, &g);
    let magnitude = 40.0 * 600.0 / 600.0;
    assert_relative_eq!(along, lift::<D>([0.6 * magnitude, 0.8 * magnitude]), epsilon = 1e-3);
    let back = goal_force_along(&lift::<D>([100.0, 100.0]), &lift::<D>([400.0, 500.0]), -100.0, &g);
    assert_relative_eq!(back, f, epsilon = 1e-6);
}

fn effective_distance_is_symmetric_gap<const D: usize>() {
    let a = SwarmDisc {
        centroid: lift::<D>([0.0, 0.0]),
        radius: 30.0,
        robot_radius: 8.0,
        velocity: SVector::zeros(),
    };
    let b = SwarmDisc {
        centroid: lift::<D>([300.0, 400.0]),
        radius: 50.0,
        robot_radius: 10.0,
        velocity: SVector::zeros(),
    };
    assert_relative_eq!(effective_distance(&a, &b), 500.0 - 38.0 - 60.0);
    assert_eq!(effective_distance(&a, &b), effective_distance(&b, &a));
}

fn head_on_swarms_repel_and_keep_right<const D: usize>(passing: Passing) {
    // Swarm 0 on the left heading +x, swarm 1 on the right heading -x; gap 60 < d* = 100.
    let discs = [
        SwarmDisc {
            centroid: lift::<D>([0.0, 0.0]),
            radius: 40.0,
            robot_radius: 8.0,
            velocity: SVector::zeros(),
        },
        SwarmDisc {
            centroid: lift::<D>([156.0, 0.0]),
            radius: 40.0,
            robot_radius: 8.0,
            velocity: SVector::zeros(),
        },
    ];
    let c = avoidance(passing);
    let mut out = [SVector::<f32, D>::zeros(); 2];
    avoidance_forces(&discs, &[&c, &c], &mut out);
    assert_relative_eq!(out[0], -out[1], epsilon = 1e-5);
    // u = 60 - 100 = -40: F_av(-40) = -12 - 28·(20/30); pushed apart along x.
    let f = 12.0 + 28.0 * 20.0 / 30.0;
    let side = match passing {
        Passing::Right => -f, // swarm 0 faces +x: its right is -y
        Passing::Left => f,
    };
    assert_relative_eq!(out[0], lift::<D>([-f, side]), epsilon = 1e-3);
    assert!(out[0][0] < 0.0 && out[1][0] > 0.0);
}

fn far_swarms_feel_nothing<const D: usize>() {
    let a = SwarmDisc {
        centroid: lift::<D>([0.0, 0.0]),
        radius: 40.0,
        robot_radius: 8.0,
        velocity: SVector::zeros(),
    };
    let b = SwarmDisc {
        centroid: lift::<D>([500.0, 0.0]),
        radius: 40.0,
        robot_radius: 8.0,
        velocity: SVector::zeros(),
    };
    assert_eq!(
        avoidance_force(&a, &b, &avoidance(Passing::Right), lift::<D>([1.0, 0.0])),
        SVector::<f32, D>::zeros()
    );
}

fn coincident_centroids_are_finite_and_opposite<const D: usize>() {
    let d = SwarmDisc {
        centroid: lift::<D>([10.0, 10.0]),
        radius: 0.0,
        robot_radius: 8.0,
        velocity: SVector::zeros(),
    };
    let c = avoidance(Passing::Right);
    let mut out = [SVector::<f32, D>::zeros(); 2];
    avoidance_forces(&[d, d], &[&c, &c], &mut out);
    assert!(out.iter().all(finite));
    assert!(out[0].norm() > 0.0);
    assert_relative_eq!(out[0], -out[1]);
}

fn geometry_of_small_swarms<const D: usize>() {
    assert_eq!(centroid::<D>(&[]), None);
    assert_eq!(SwarmDisc::<D>::new(&[], 8.0), None);
    let one = SwarmDisc::new(&[lift::<D>([3.0, 4.0])], 8.0).unwrap();
    assert_eq!(one.radius, 0.0);
    assert_eq!(one.centroid, lift::<D>([3.0, 4.0]));
    let square: Vec<SVector<f32, D>> =
        [[0.0, 0.0], [2.0, 0.0], [0.0, 2.0], [2.0, 2.0]].iter().map(|&p| lift(p)).collect();
    let disc = SwarmDisc::new(&square, 1.0).unwrap();
    assert_relative_eq!(disc.centroid, lift::<D>([1.0, 1.0]));
    assert_relative_eq!(disc.radius, 2.0f32.sqrt());
    assert_relative_eq!(disc.outer_radius(), 2.0f32.sqrt() + 1.0);
}

fn obstacle() -> ObstacleController {
    ObstacleController {
        safe_distance: 30.0,
        system: peaks(&[-30.0, -15.0, 0.0], &[-90.0, -30.0, 0.0]),
        passing: Passing::Right,
        lookahead: 1.0,
    }
}

fn obstacle_pushes_off_and_turns_right<const D: usize>() {
    let c = obstacle();
    let away = lift::<D>([-1.0, 0.0]);
    // Beyond the safe gap: nothing; NaN: nothing.
    assert_eq!(obstacle_force(&away, 30.0, &lift([1.0, 0.0]), &c), SVector::<f32, D>::zeros());
    assert_eq!(obstacle_force(&away, f32::NAN, &lift([1.0, 0.0]), &c), SVector::<f32, D>::zeros());
    // Heading straight at it (east), 15 units off: pushed back with F(−15) = −30 and
    // stepped to its right (south) as much.
    let f = obstacle_force(&away, 15.0, &lift([1.0, 0.0]), &c);
    assert_relative_eq!(f, lift::<D>([-30.0, -30.0]), epsilon = 1e-4);
    // Keep left steps north.
    let left = ObstacleController { passing: Passing::Left, ..obstacle() };
    let f = obstacle_force(&away, 15.0, &lift([1.0, 0.0]), &left);
    assert_relative_eq!(f, lift::<D>([-30.0, 30.0]), epsilon = 1e-4);
    // Moving along the surface (north), or away from it: pushed off, not turned.
    for heading in [[0.0, 1.0], [-1.0, 0.0], [0.0, 0.0]] {
        let f = obstacle_force(&away, 15.0, &lift(heading), &c);
        assert_relative_eq!(f, lift::<D>([-30.0, 0.0]), epsilon = 1e-4);
    }
    // Half into it, sliding north: half the side step, northward (along its own slide, not
    // to its right); sliding south, southward.
    let north = lift::<D>([0.5, 0.75f32.sqrt()]);
    let f = obstacle_force(&away, 15.0, &north, &c);
    assert_relative_eq!(f, lift::<D>([-30.0, 15.0]), epsilon = 1e-4);
    let south = lift::<D>([0.5, -(0.75f32.sqrt())]);
    let f = obstacle_force(&away, 15.0, &south, &c);
    assert_relative_eq!(f, lift::<D>([-30.0, -15.0]), epsilon = 1e-4);
    // Within 3° of head-on: to its right still.
    let nearly = lift::<D>([1.0, 0.04]).normalize();
    let f = obstacle_force(&away, 15.0, &nearly, &c);
    assert!(f[1] < -29.0, "{f:?}");
    let f = obstacle_force(&away, 0.0, &lift([1.0, 0.0]), &c);
    assert_relative_eq!(f[0], -90.0, epsilon = 1e-3);
    // Beyond the safe gap there is no force even where the curve does not end at zero.
    let shifted = ObstacleController { system: peaks(&[-30.0, 0.0], &[-90.0, -5.0]), ..obstacle() };
    for gap in [30.0, 45.0, f32::NAN] {
        let f = obstacle_force(&away, gap, &lift([1.0, 0.0]), &shifted);
        assert_eq!(f, SVector::<f32, D>::zeros(), "gap {gap}");
    }
    assert!(obstacle_force(&away, 29.0, &lift([1.0, 0.0]), &shifted)[0] < -5.0);
}

fn commanded_velocity_is_clamped<const D: usize>() {
    let v = commanded_velocity(
        &lift::<D>([30.0, 0.0]),
        &lift::<D>([0.0, 40.0]),
        &lift::<D>([0.0, 0.0]),
        &lift::<D>([0.0, 0.0]),
        60.0,
    );
    assert_relative_eq!(v, lift::<D>([30.0, 40.0]));
    // All four terms add up.
    let v = commanded_velocity(
        &lift::<D>([1.0, 0.0]),
        &lift::<D>([0.0, 2.0]),
        &lift::<D>([4.0, 0.0]),
        &lift::<D>([0.0, 8.0]),
        60.0,
    );
    assert_relative_eq!(v, lift::<D>([5.0, 10.0]));
    let v = commanded_velocity(
        &lift::<D>([300.0, 0.0]),
        &lift::<D>([0.0, 400.0]),
        &lift::<D>([0.0, 0.0]),
        &lift::<D>([0.0, 0.0]),
        60.0,
    );
    assert_relative_eq!(v, lift::<D>([36.0, 48.0]), epsilon = 1e-4);
    assert_eq!(
        commanded_velocity(
            &lift::<D>([1.0, 0.0]),
            &lift::<D>([0.0, 0.0]),
            &lift::<D>([0.0, 0.0]),
            &lift::<D>([0.0, 0.0]),
            -5.0
        ),
        SVector::<f32, D>::zeros()
    );
}

macro_rules! in_2d_and_3d {
    ($($name:ident => $body:expr;)*) => {
        mod in_2d {
            use super::*;
            $(#[test] fn $name() { const D: usize = 2; $body })*
        }
        mod in_3d {
            use super::*;
            $(#[test] fn $name() { const D: usize = 3; $body })*
        }
    };
}

in_2d_and_3d! {
    internal_forces_of_a_swarm_sum_to_zero => internal_forces_sum_to_zero::<D>(&[
        [0.0, 0.0], [35.0, 2.0], [80.0, -10.0], [10.0, 90.0], [44.0, 44.0], [45.0, 44.5],
    ]);
    internal_pair_attracts_beyond_and_repels_within_desired_distance => internal_pair_attracts_and_repels::<D>();
    coincident_robots_get_a_fixed_direction => coincident_robots_are_pushed_apart::<D>();
    normalisation_divides_the_sum_by_n_minus_one => normalisation_divides_by_n_minus_one::<D>();
    mean_attraction_divides_only_attraction => mean_attraction_weights_pairs_by_sign::<D>();
    goal_force_points_to_goal_and_vanishes_there => goal_force_points_to_goal::<D>();
    effective_distance_is_the_symmetric_gap_between_discs => effective_distance_is_symmetric_gap::<D>();
    head_on_swarms_are_pushed_apart_and_keep_right => head_on_swarms_repel_and_keep_right::<D>(Passing::Right);
    head_on_swarms_keep_left_when_asked => head_on_swarms_repel_and_keep_right::<D>(Passing::Left);
    swarms_beyond_the_safe_distance_feel_no_avoidance => far_swarms_feel_nothing::<D>();
    coincident_centroids_give_finite_opposite_forces => coincident_centroids_are_finite_and_opposite::<D>();
    centroid_and_radius_of_empty_one_robot_and_square_swarms => geometry_of_small_swarms::<D>();
    commanded_velocity_is_clamped_to_max_speed => commanded_velocity_is_clamped::<D>();
    obstacle_force_pushes_off_and_turns_a_robot_heading_into_it => obstacle_pushes_off_and_turns_right::<D>();
}

#[test]
fn three_d_in_the_plane_moves_exactly_as_two_d() {
    let planar = [[0.0, 0.0], [37.0, 5.0], [12.0, 60.0], [-20.0, 33.0]];
    let p2: Vec<Vector2<f32>> = planar.iter().map(|&p| lift(p)).collect();
    let p3: Vec<Vector3<f32>> = planar.iter().map(|&p| lift(p)).collect();
    let (mut f2, mut f3) = (vec![Vector2::zeros(); 4], vec![Vector3::zeros(); 4]);
    internal_forces(&p2, &internal(PairSum::Sum), &mut f2);
    internal_forces(&p3, &internal(PairSum::Sum), &mut f3);
    for (a, b) in f2.iter().zip(&f3) {
        assert_relative_eq!(a.x, b.x, epsilon = 1e-5);
        assert_relative_eq!(a.y, b.y, epsilon = 1e-5);
        assert_eq!(b.z, 0.0);
    }
    let n = Vector2::new(0.6, 0.8);
    let t3 = tangent(&Vector3::new(0.6, 0.8, 0.0), Passing::Right);
    assert_relative_eq!(tangent(&n, Passing::Right), Vector2::new(t3.x, t3.y));
    // A vertical normal still gets a unit side step.
    assert_relative_eq!(tangent(&Vector3::new(0.0, 0.0, 1.0), Passing::Right).norm(), 1.0);
}

// ---- properties: finite in, finite out ----

fn any_finite() -> impl Strategy<Value = f32> {
    prop_oneof![
        -2000.0f32..2000.0,
        prop::num::f32::NORMAL,
        Just(f32::MAX),
        Just(-f32::MAX),
        Just(0.0f32),
    ]
}

fn points(max: usize) -> impl Strategy<Value = Vec<[f32; 2]>> {
    prop::collection::vec([any_finite(), any_finite()], 0..max)
}

proptest! {
    #[test]
    fn model_is_finite_for_any_finite_input(
        a in points(8),
        b in points(8),
        g in [any_finite(), any_finite()],
        radius in 0.0f32..50.0,
    ) {
        let pa: Vec<Vector2<f32>> = a.iter().map(|&p| lift(p)).collect();
        let pb: Vec<Vector2<f32>> = b.iter().map(|&p| lift(p)).collect();
        let mut out = vec![Vector2::zeros(); pa.len()];
        internal_forces(&pa, &internal(PairSum::Mean), &mut out);
        prop_assert!(out.iter().all(finite));
        internal_forces(&pa, &internal(PairSum::Sum), &mut out);
        prop_assert!(out.iter().all(finite));
        for p in &pa {
            prop_assert!(finite(&goal_force(p, &lift(g), &goal())));
        }
        let discs: Vec<SwarmDisc<2>> =
            [SwarmDisc::new(&pa, radius), SwarmDisc::new(&pb, radius)].into_iter().flatten().collect();
        for d in &discs {
            prop_assert!(finite(&d.centroid) && d.radius.is_finite() && d.radius >= 0.0);
        }
        let c = avoidance(Passing::Right);
        let mut forces = vec![Vector2::zeros(); discs.len()];
        avoidance_forces(&discs, &vec![&c; discs.len()], &mut forces);
        prop_assert!(forces.iter().all(finite));
        let v = commanded_velocity(&out.first().copied().unwrap_or_default(), &lift(g), &forces.first().copied().unwrap_or_default(), &Vector2::zeros(), 60.0);
        prop_assert!(finite(&v) && v.norm() <= 60.0 + 1e-3);
    }

    #[test]
    fn internal_forces_equal_the_pairwise_definition(a in prop::collection::vec([-500.0f32..500.0, -500.0f32..500.0], 1..40)) {
        // eq. 4-7 written out directly, with the reference evaluator.
        let c = internal(PairSum::Sum);
        let general = c.system.to_system();
        let p: Vec<Vector2<f32>> = a.iter().map(|&q| lift(q)).collect();
        let mut out = vec![Vector2::zeros(); p.len()];
        internal_forces(&p, &c, &mut out);
        for i in 0..p.len() {
            let mut f = Vector2::zeros();
            for j in 0..p.len() {
                let d = (p[j] - p[i]).norm();
                if i != j && d > 0.0 {
                    f += (p[j] - p[i]) / d * general.eval(d - c.desired_distance);
                }
            }
            prop_assert!((f - out[i]).norm() <= 1e-3 * (1.0 + f.norm()), "robot {i}: {f:?} vs {:?}", out[i]);
        }
    }

    #[test]
    fn obstacle_force_never_pulls_toward_the_obstacle_and_is_bounded(
        angle in 0.0f32..std::f32::consts::TAU,
        heading in 0.0f32..std::f32::consts::TAU,
        gap in prop_oneof![-50.0f32..60.0, Just(f32::NAN), Just(f32::INFINITY), Just(-f32::MAX)],
        still in any::<bool>(),
    ) {
        let away = Vector2::new(angle.cos(), angle.sin());
        let heading = if still { Vector2::zeros() } else { Vector2::new(heading.cos(), heading.sin()) };
        let c = obstacle();
        let f = obstacle_force(&away, gap, &heading, &c);
        prop_assert!(finite(&f));
        // Along the normal it only pushes away; it never exceeds the curve's largest output
        // along the normal and along the side step.
        prop_assert!(f.dot(&away) >= -1e-4);
        prop_assert!(f.dot(&away) <= 90.0 + 1e-3 && f.norm() <= 90.0 * 2f32.sqrt() + 1e-3);
        if gap.is_nan() || gap >= c.safe_distance {
            prop_assert_eq!(f, Vector2::zeros());
        }
    }

    #[test]
    fn ramps_equal_the_segment_lookup(u in -100.0f32..100.0) {
        let f = internal(PairSum::Sum).system;
        let r = f.ramps().unwrap();
        prop_assert!((r.eval(u) - f.eval(u)).abs() <= 1e-3);
    }

    #[test]
    fn internal_forces_sum_to_zero_for_any_swarm(a in prop::collection::vec([-500.0f32..500.0, -500.0f32..500.0], 1..12)) {
        internal_forces_sum_to_zero::<2>(&a);
        internal_forces_sum_to_zero::<3>(&a);
    }

    #[test]
    fn effective_distance_is_symmetric(
        ca in [any_finite(), any_finite()], cb in [any_finite(), any_finite()],
        ra in 0.0f32..500.0, rb in 0.0f32..500.0,
    ) {
        let a = SwarmDisc { centroid: lift::<2>(ca), radius: ra, robot_radius: 8.0, velocity: SVector::zeros() };
        let b = SwarmDisc { centroid: lift::<2>(cb), radius: rb, robot_radius: 10.0, velocity: SVector::zeros() };
        prop_assert_eq!(effective_distance(&a, &b), effective_distance(&b, &a));
        prop_assert!(!effective_distance(&a, &b).is_nan());
    }
}

// ---- formations ----

#[cfg(not(feature = "dim3"))]
fn nearest_pair(points: &[Vector2<f32>]) -> f32 {
    let mut nearest = f32::INFINITY;
    for i in 0..points.len() {
        for j in i + 1..points.len() {
            nearest = nearest.min((points[i] - points[j]).norm());
        }
    }
    nearest
}

// The plane's templates (the 3-D ones: bevy_fuzzy_swarm3d/tests/formations.rs).
#[cfg(not(feature = "dim3"))]
#[test]
fn every_template_has_its_nearest_pair_at_the_desired_distance_and_is_centred() {
    let kinds = [
        Formation::Lattice,
        Formation::Ring,
        Formation::Line { angle: 90.0 },
        Formation::Wedge { angle: 60.0 },
        Formation::Wedge { angle: 20.0 },
        Formation::Points(vec![(0.0, 0.0), (3.0, 0.0), (0.0, 5.0), (7.0, 7.0)]),
    ];
    for kind in &kinds {
        for n in [2usize, 4, 7, 19, 60] {
            let t = formation_template(kind, n, 40.0);
            let expected = if let Formation::Points(p) = kind { p.len().min(n) } else { n };
            assert_eq!(t.len(), expected, "{kind:?}");
            assert_relative_eq!(nearest_pair(&t), 40.0, epsilon = 1e-2);
            let centre = t.iter().sum::<Vector2<f32>>() / t.len() as f32;
            assert!(centre.norm() < 1e-3, "{kind:?} {n}: centre {centre}");
        }
    }
    // The shapes: a ring's points are equally far from its centre, a line's on one line at
    // its angle, a wedge's apex alone in front.
    let ring = formation_template(&Formation::Ring, 12, 40.0);
    let r = ring[0].norm();
    assert!(ring.iter().all(|p| (p.norm() - r).abs() < 1e-3));
    assert_relative_eq!(r, 40.0 / (2.0 * (std::f32::consts::PI / 12.0).sin()), epsilon = 1e-3);
    let line = formation_template(&Formation::Line { angle: 90.0 }, 5, 40.0);
    assert!(line.iter().all(|p| p.x.abs() < 1e-3));
    let wedge = formation_template(&Formation::Wedge { angle: 60.0 }, 7, 40.0);
    let apex = wedge[0];
    for p in &wedge[1..] {
        // Behind the apex, on one of two arms 30° either side of straight back.
        let back = apex - p;
        assert!(back.x > 0.0, "{p} is not behind the apex {apex}");
        assert_relative_eq!(back.y.abs().atan2(back.x), 30f32.to_radians(), epsilon = 1e-3);
    }
    // A lattice of 7 is a hexagon round its centre: 12 pairs at σ*, the rest at √3 σ* or more.
    let hex = formation_template(&Formation::Lattice, 7, 40.0);
    let mut pairs = Vec::new();
    for i in 0..7 {
        for j in i + 1..7 {
            pairs.push((hex[i] - hex[j]).norm());
        }
    }
    assert_eq!(pairs.iter().filter(|&&d| (d - 40.0).abs() < 1e-2).count(), 12, "{pairs:?}");
    assert!(pairs.iter().all(|&d| (d - 40.0).abs() < 1e-2 || d >= 3f32.sqrt() * 40.0 - 1e-2));
    // Degenerate templates stay finite: one robot sits at the centre, coincident points are
    // left unscaled.
    assert_eq!(formation_template(&Formation::Ring, 1, 40.0), vec![Vector2::zeros()]);
    let same = Formation::Points(vec![(1.0, 1.0), (1.0, 1.0), (1.0, 1.0)]);
    assert!(formation_template(&same, 3, 40.0).iter().all(|p| p.iter().all(|c| c.is_finite())));
    let left = wedge.iter().filter(|p| p.y > apex.y + 1e-3).count();
    let right = wedge.iter().filter(|p| p.y < apex.y - 1e-3).count();
    assert_eq!((left, right), (3, 3));
}

#[cfg(not(feature = "dim3"))]
#[test]
fn slots_are_assigned_optimally_and_greedily_beyond_the_optimal_size() {
    // Robots exactly on a shuffled template (shifted) get their own points back.
    let template = formation_template(&Formation::Lattice, 30, 40.0);
    let order: Vec<usize> = (0..30).map(|i| (i * 7) % 30).collect();
    let robots: Vec<Vector2<f32>> =
        order.iter().map(|&k| template[k] + Vector2::new(500.0, 300.0)).collect();
    assert_eq!(assign_slots(&robots, &template), order);
    // Optimal, not greedy: robot 0 would grab the middle point robot 1 needs more.
    let line = [Vector2::new(-10.0, 0.0), Vector2::new(0.0, 0.0), Vector2::new(10.0, 0.0)];
    let robots = [Vector2::new(1.0, 0.0), Vector2::new(0.9, 0.0), Vector2::new(-1.9, 0.0)];
    assert_eq!(assign_slots(&robots, &line), [2, 1, 0]);
    // Beyond the optimal size, greedily: robots on the template (shifted) get their own
    // points, and the slots are a permutation for any layout.
    let big = formation_template(&Formation::Lattice, OPTIMAL_ASSIGNMENT_UP_TO + 5, 40.0);
    let shifted: Vec<Vector2<f32>> = big.iter().map(|p| p + Vector2::new(500.0, 300.0)).collect();
    assert_eq!(assign_slots(&shifted, &big), (0..big.len()).collect::<Vec<_>>());
    let robots: Vec<Vector2<f32>> = big.iter().map(|p| p * 1.1).collect();
    let mut slots = assign_slots(&robots, &big);
    slots.sort_unstable();
    assert_eq!(slots, (0..big.len()).collect::<Vec<_>>());
}

#[cfg(not(feature = "dim3"))]
#[test]
fn a_swarm_on_its_template_feels_no_internal_force_and_a_distorted_one_is_pulled_back() {
    let c = internal(PairSum::MeanAttraction);
    let template = formation_template(&Formation::Ring, 10, c.desired_distance);
    let mut out = vec![Vector2::zeros(); 10];
    // Turned and shifted: pair distances are all that matter.
    let (s, k) = (0.3f32.sin(), 0.3f32.cos());
    let placed: Vec<Vector2<f32>> = template
        .iter()
        .map(|p| Vector2::new(k * p.x - s * p.y, s * p.x + k * p.y) + Vector2::new(200.0, 100.0))
        .collect();
    internal_forces_shaped(&placed, &template, &c, &mut out);
    assert!(out.iter().all(|f| f.norm() < 1e-3), "{out:?}");
    // Squashed along y: the robots at the top and bottom are pushed back out, and the
    // forces sum to zero.
    let squashed: Vec<Vector2<f32>> =
        template.iter().map(|p| Vector2::new(p.x, 0.8 * p.y)).collect();
    internal_forces_shaped(&squashed, &template, &c, &mut out);
    let top = (0..10).max_by(|&a, &b| squashed[a].y.total_cmp(&squashed[b].y)).unwrap();
    assert!(out[top].y > 0.0, "{:?}", out[top]);
    let sum: Vector2<f32> = out.iter().sum();
    assert!(sum.norm() < 1e-3, "{sum}");
    // With every template distance equal to σ*, it is the plain internal force.
    let pair = [Vector2::new(0.0, 0.0), Vector2::new(c.desired_distance, 0.0)];
    let at = [Vector2::new(0.0, 0.0), Vector2::new(55.0, 10.0)];
    let (mut shaped, mut plain) = (vec![Vector2::zeros(); 2], vec![Vector2::zeros(); 2]);
    internal_forces_shaped(&at, &pair, &c, &mut shaped);
    internal_forces(&at, &c, &mut plain);
    assert_relative_eq!(shaped[0], plain[0], epsilon = 1e-4);
}

/// The 3-D side step: a tilted normal's tangent is the unit quarter turn of its horizontal
/// part; a vertical normal steps along `±y` by the sign of its `z`.
#[test]
fn three_d_tangents_are_unit_and_horizontal() {
    let tilted = tangent(&Vector3::new(0.6, 0.0, 0.8), Passing::Right);
    assert_relative_eq!(tilted, Vector3::new(0.0, 1.0, 0.0), epsilon = 1e-6);
    let tilted = tangent(&Vector3::new(0.0, -0.3, 0.9539392), Passing::Left);
    assert_relative_eq!(tilted, Vector3::new(-1.0, 0.0, 0.0), epsilon = 1e-6);
    assert_eq!(tangent(&Vector3::new(0.0, 0.0, 1.0), Passing::Right), Vector3::new(0.0, 1.0, 0.0));
    assert_eq!(
        tangent(&Vector3::new(0.0, 0.0, -1.0), Passing::Right),
        Vector3::new(0.0, -1.0, 0.0)
    );
}

/// Beyond the safe distance there is no force whatever the curve gives there (one that does
/// not end at zero included); swarms on one spot part along the first axis, the lower index
/// towards `+x`.
#[test]
fn avoidance_acts_only_inside_the_safe_distance_and_parts_coincident_swarms_by_index() {
    let offset = AvoidanceController {
        safe_distance: 100.0,
        pair: None,
        system: peaks(&[-100.0, 0.0], &[-80.0, -5.0]),
        passing: Passing::Right,
        distance: SwarmGap::CoveringDiscs,
    };
    let a = SwarmDisc {
        centroid: Vector2::new(0.0, 0.0),
        radius: 10.0,
        robot_radius: 5.0,
        velocity: SVector::zeros(),
    };
    let at = |x: f32| SwarmDisc {
        centroid: Vector2::new(x, 0.0),
        radius: 10.0,
        robot_radius: 5.0,
        velocity: SVector::zeros(),
    };
    // Gap 130 - 30 = 100 = d*: on the boundary, nothing; 1 unit inside it, the curve's value.
    assert_eq!(avoidance_force(&a, &at(130.0), &offset, Vector2::x()), Vector2::zeros());
    assert_eq!(avoidance_force(&a, &at(400.0), &offset, Vector2::x()), Vector2::zeros());
    assert!(avoidance_force(&a, &at(129.0), &offset, Vector2::x()).x < -5.0);
    let d = SwarmDisc {
        centroid: Vector2::new(10.0, 10.0),
        radius: 0.0,
        robot_radius: 8.0,
        velocity: SVector::zeros(),
    };
    let c = avoidance(Passing::Right);
    let mut out = [Vector2::zeros(); 2];
    avoidance_forces(&[d, d], &[&c, &c], &mut out);
    assert!(out[0].x > 0.0 && out[1].x < 0.0, "{out:?}");
}

#[test]
fn pair_weights_by_sum_and_swarm_size() {
    assert_eq!(PairSum::Sum.weights(5), (1.0, 1.0));
    assert_eq!(PairSum::Mean.weights(5), (0.25, 0.25));
    assert_eq!(PairSum::MeanAttraction.weights(5), (0.25, 1.0));
    // One robot has no pairs: finite weights all the same.
    assert_eq!(PairSum::Mean.weights(1), (1.0, 1.0));
    assert_eq!(PairSum::MeanAttraction.weights(0), (1.0, 1.0));
}

#[test]
fn effective_distance_away_from_the_origin() {
    let a = SwarmDisc {
        centroid: Vector2::new(100.0, 100.0),
        radius: 20.0,
        robot_radius: 5.0,
        velocity: SVector::zeros(),
    };
    let b = SwarmDisc {
        centroid: Vector2::new(400.0, 500.0),
        radius: 30.0,
        robot_radius: 5.0,
        velocity: SVector::zeros(),
    };
    assert_eq!(effective_distance(&a, &b), 500.0 - 60.0);
}

/// A one-robot swarm at `x` on the first axis, moving at `vx`.
fn robot_at(x: f32, vx: f32) -> SwarmDisc<2> {
    SwarmDisc {
        centroid: Vector2::new(x, 0.0),
        radius: 0.0,
        robot_radius: 6.0,
        velocity: Vector2::new(vx, 0.0),
    }
}

fn scaled(passing: Passing) -> AvoidanceController {
    AvoidanceController {
        pair: Some(PairDistance { swarm: 0.625, swarm_speed: 10.0, robot: 0.5, closing_time: 0.5 }),
        ..avoidance(passing)
    }
}

/// The pair rule: robots at rest keep `0.5 · 12 = 6`; closing at 120 adds `0.5 s · 120`;
/// parting adds nothing; big swarms closing in take the swarms' term, in proportion below
/// 10 units/s and none at rest; the paper's rule (`pair: None`) keeps one `d*`.
#[test]
fn pair_safe_distance_scales_with_the_pair_and_its_closing_speed() {
    let c = scaled(Passing::Right);
    let d = |a: &SwarmDisc<2>, b: &SwarmDisc<2>| pair_safe_distance(a, b, &c);
    assert_eq!(d(&robot_at(0.0, 0.0), &robot_at(20.0, 0.0)), 6.0);
    assert_eq!(d(&robot_at(0.0, 60.0), &robot_at(100.0, -60.0)), 6.0 + 60.0);
    assert_eq!(d(&robot_at(100.0, -60.0), &robot_at(0.0, 60.0)), 66.0);
    // Moving together, or apart: no closing speed.
    assert_eq!(d(&robot_at(0.0, 60.0), &robot_at(100.0, 60.0)), 6.0);
    assert_eq!(d(&robot_at(0.0, -60.0), &robot_at(100.0, 60.0)), 6.0);
    // One side's speed counts as much as both halves.
    assert_eq!(d(&robot_at(0.0, 0.0), &robot_at(100.0, -40.0)), 6.0 + 20.0);
    let big = |x: f32, vx: f32| SwarmDisc { radius: 74.0, ..robot_at(x, vx) };
    assert_eq!(d(&big(0.0, 0.0), &big(500.0, 0.0)), 6.0);
    assert_eq!(d(&big(0.0, 5.0), &big(500.0, 0.0)), 0.625 * 160.0 * 0.5);
    assert_eq!(d(&big(0.0, 20.0), &big(500.0, 0.0)), 0.625 * 160.0);
    let always = AvoidanceController {
        pair: Some(PairDistance { swarm_speed: 0.0, ..c.pair.unwrap() }),
        ..c.clone()
    };
    assert_eq!(pair_safe_distance(&big(0.0, 0.0), &big(500.0, 0.0), &always), 100.0);
    let fixed = avoidance(Passing::Right);
    assert_eq!(pair_safe_distance(&robot_at(0.0, 60.0), &robot_at(20.0, -60.0), &fixed), 100.0);
}

#[test]
fn closing_speed_is_zero_for_coincident_or_non_finite_swarms() {
    assert_eq!(closing_speed(&robot_at(5.0, 60.0), &robot_at(5.0, -60.0)), 0.0);
    assert_eq!(closing_speed(&robot_at(0.0, f32::NAN), &robot_at(50.0, 0.0)), 0.0);
    assert_eq!(closing_speed(&robot_at(0.0, f32::INFINITY), &robot_at(50.0, 0.0)), 0.0);
    assert_eq!(closing_speed(&robot_at(0.0, 30.0), &robot_at(50.0, 0.0)), 30.0);
    // Sideways motion does not close in.
    let mut side = robot_at(0.0, 0.0);
    side.velocity = Vector2::new(0.0, 60.0);
    assert_eq!(closing_speed(&side, &robot_at(50.0, 0.0)), 0.0);
}

/// Under the pair rule the curve is read on the pair's own range: two parked neighbours 8
/// apart feel nothing, 5 apart a little, touching the curve's value at `−d*`; two robots
/// rushing at each other 40 apart already turn, and parting from there they do not.
#[test]
fn pair_rule_reads_the_curve_on_the_pairs_range() {
    let c = scaled(Passing::Right);
    let f = |a: SwarmDisc<2>, b: SwarmDisc<2>| avoidance_force(&a, &b, &c, Vector2::x());
    assert_eq!(f(robot_at(0.0, 0.0), robot_at(20.0, 0.0)), Vector2::zeros());
    let near = f(robot_at(0.0, 0.0), robot_at(17.0, 0.0));
    // u = 5 − 6 = −1, read as −1 / 6 · 100 = −16.7: F = −12 · 16.7 / 20 = −10.
    assert_relative_eq!(near.x, -10.0, epsilon = 1e-3);
    assert_relative_eq!(near.y, -10.0, epsilon = 1e-3);
    let touching = f(robot_at(0.0, 0.0), robot_at(12.0, 0.0));
    assert_relative_eq!(touching.x, -80.0, epsilon = 1e-3);
    assert!(f(robot_at(0.0, 60.0), robot_at(52.0, -60.0)).x < -20.0);
    assert_eq!(f(robot_at(0.0, -60.0), robot_at(52.0, 60.0)), Vector2::zeros());
    // The fixed rule would push the parked pair apart (gap 8 < 100).
    let fixed = avoidance(Passing::Right);
    assert!(
        avoidance_force(&robot_at(0.0, 0.0), &robot_at(20.0, 0.0), &fixed, Vector2::x()).x < -50.0
    );
}

/// A pair rule of all zeros gives `d*_ij = 0`: overlapping robots get the curve's value at
/// `−d*` (the touching value), robots apart get nothing.
#[test]
fn a_zero_pair_distance_still_parts_overlapping_swarms() {
    let c = AvoidanceController {
        pair: Some(PairDistance { swarm: 0.0, swarm_speed: 10.0, robot: 0.0, closing_time: 0.0 }),
        ..avoidance(Passing::Right)
    };
    let (a, b) = (robot_at(0.0, 0.0), robot_at(10.0, 0.0));
    assert_eq!(pair_safe_distance(&a, &b, &c), 0.0);
    let f = avoidance_force(&a, &b, &c, Vector2::x());
    assert_relative_eq!(f.x, -80.0, epsilon = 1e-3);
    assert_eq!(avoidance_force(&a, &robot_at(13.0, 0.0), &c, Vector2::x()), Vector2::zeros());
}

#[test]
fn ordinary_directions_are_computed_in_f32() {
    // The fast path: `offset / |offset|` in `f32`, bit for bit (the `f64` fallback is only
    // for offsets whose `f32` norm overflows). These offsets round differently in `f64`.
    let mut differs = 0;
    for k in 1..200 {
        let from = Vector2::new(0.37 * k as f32, -1.3);
        let to = Vector2::new(17.0 / k as f32, 0.1 * k as f32);
        let offset = to - from;
        let (unit, distance) = direction(&from, &to).unwrap();
        assert_eq!((unit, distance), (offset / offset.norm(), offset.norm()));
        let wide = to.cast::<f64>() - from.cast::<f64>();
        differs += usize::from((wide / wide.norm()).cast::<f32>() != unit);
    }
    assert!(differs > 0, "no offset tells the two paths apart");
    assert_eq!(direction(&Vector2::new(1.0, 2.0), &Vector2::new(1.0, 2.0)), None);
    let far = direction(&Vector2::new(-3e38, 0.0), &Vector2::new(3e38, 0.0)).unwrap();
    assert_eq!(far, (Vector2::new(1.0, 0.0), f32::MAX));
}

#[test]
fn ordinary_swarms_take_the_vector_loop_and_huge_ones_the_robust_sum() {
    let c = internal(PairSum::MeanAttraction);
    let weights = c.sum.weights(37);
    let ramps = c.system.ramps().unwrap();
    let mut seed = 11u32;
    let mut next = || {
        seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
        (seed >> 8) as f32 / (1u32 << 24) as f32 * 400.0
    };
    let p: Vec<Vector2<f32>> = (0..37).map(|_| Vector2::new(next(), next())).collect();
    let bits = |v: &[Vector2<f32>]| {
        v.iter().flat_map(|f| [f.x.to_bits(), f.y.to_bits()]).collect::<Vec<_>>()
    };
    let (mut out, mut fast, mut robust) =
        (vec![Vector2::zeros(); 37], vec![Vector2::zeros(); 37], vec![Vector2::zeros(); 37]);
    internal_forces(&p, &c, &mut out);
    internal::pairs_fast(&p, &ramps, c.desired_distance, weights, &mut fast);
    internal::pairs_robust(&p, &c, weights, &mut robust);
    assert_eq!(bits(&out), bits(&fast));
    assert_ne!(bits(&fast), bits(&robust), "the two sums round alike here: no test of the path");
    // Far beyond `f32`'s squared range the robust sum still pulls the pair together.
    let huge = [Vector2::new(-1e20, 0.0), Vector2::new(1e20, 0.0)];
    let mut out = vec![Vector2::zeros(); 2];
    internal_forces(&huge, &c, &mut out);
    assert_eq!(out[0], Vector2::new(12.0, 0.0));
    assert_eq!(out[1], Vector2::new(-12.0, 0.0));
}

// ---- inputs that tell apart code the mutation runs once called equivalent ----

/// A normal whose planar part is exactly the threshold (1e-6) is treated as vertical: the
/// tangent is `±y`, not the (ill-conditioned) normalised planar turn.
#[test]
fn a_normal_at_the_vertical_threshold_takes_the_vertical_tangent() {
    let n = Vector3::new(0.0, 1e-6, 1.0);
    assert_eq!(tangent(&n, Passing::Right), Vector3::new(0.0, 1.0, 0.0));
    assert_eq!(tangent(&n, Passing::Left), Vector3::new(0.0, -1.0, 0.0));
    // Just above it the planar turn is kept.
    let t = tangent(&Vector3::new(0.0, 2e-6, 1.0), Passing::Right);
    assert_relative_eq!(t, Vector3::new(-1.0, 0.0, 0.0), epsilon = 1e-6);
}

/// A pair rule that gives a safe distance of 0 to overlapping swarms reads the curve at
/// `−d*` (its full strength at the scene's scale), not at `−∞`.
#[test]
fn a_zero_pair_safe_distance_reads_the_curve_at_minus_the_scale() {
    let mut c = avoidance(Passing::Right);
    c.safe_distance = 70.0;
    c.pair = Some(PairDistance { swarm: 0.0, swarm_speed: 0.0, robot: 0.0, closing_time: 0.0 });
    let disc = |x: f32| SwarmDisc {
        centroid: Vector2::new(x, 0.0),
        radius: 20.0,
        robot_radius: 5.0,
        velocity: Vector2::zeros(),
    };
    let f = avoidance_force(&disc(0.0), &disc(10.0), &c, Vector2::new(1.0, 0.0));
    let n = Vector2::new(-1.0, 0.0);
    let expected = (n + tangent(&n, Passing::Right)) * -c.system.eval(-70.0);
    assert_eq!(f, expected);
    assert!(c.system.eval(-70.0) > c.system.eval(f32::NEG_INFINITY));
}

/// A swarm speed of −0.0 counts the swarms' term in full, as 0 does (it is not a positive
/// speed to scale by); scene files refuse it.
#[test]
fn a_negative_zero_swarm_speed_counts_the_swarm_term_in_full() {
    let mut c = avoidance(Passing::Right);
    let rule =
        |swarm_speed| PairDistance { swarm: 1.0, swarm_speed, robot: 0.0, closing_time: 0.0 };
    let own = SwarmDisc {
        centroid: Vector2::new(0.0, 0.0),
        radius: 30.0,
        robot_radius: 5.0,
        velocity: Vector2::new(10.0, 0.0),
    };
    let other = SwarmDisc { centroid: Vector2::new(200.0, 0.0), velocity: Vector2::zeros(), ..own };
    c.pair = Some(rule(0.0));
    let plus = pair_safe_distance(&own, &other, &c);
    c.pair = Some(rule(-0.0));
    assert_eq!(pair_safe_distance(&own, &other, &c), plus);
    assert_eq!(plus, 70.0, "the covering radii in full");
}

/// A robot at an infinite coordinate gives no direction (not a NaN one), so the internal
/// force stays finite.
#[test]
fn an_infinite_coordinate_gives_no_direction() {
    let origin = Vector2::new(0.0, 0.0);
    assert_eq!(direction(&origin, &Vector2::new(f32::INFINITY, 0.0)), None);
    assert_eq!(direction(&Vector2::new(f32::NEG_INFINITY, 1.0), &origin), None);
    let positions = [origin, Vector2::new(f32::INFINITY, 0.0)];
    let mut out = [Vector2::zeros(); 2];
    internal_forces(&positions, &internal(PairSum::Sum), &mut out);
    assert!(out.iter().all(finite), "{out:?}");
}

/// Robot `i`'s pairs start at `i + 1`: two robots beyond the curve's last peak get exactly
/// its flat value, with no trace of a robot paired with itself (a self pair's strong
/// repulsion, added and taken away again, would round the small value away).
#[test]
fn two_robots_far_apart_get_exactly_the_curve_s_far_value() {
    let controller = InternalController {
        desired_distance: 40.0,
        system: peaks(&[-24.0, -12.0, 0.0, 30.0], &[-1200.0, -150.0, 0.0, 0.1]),
        sum: PairSum::Sum,
    };
    let positions = [Vector2::new(0.0, 0.0), Vector2::new(100.0, 0.0)];
    let mut out = [Vector2::zeros(); 2];
    internal_forces(&positions, &controller, &mut out);
    let far = controller.system.eval(60.0);
    assert_eq!(out[0], Vector2::new(far, 0.0));
    assert_eq!(out[1], -out[0]);
}

/// Eq. 14 as printed: `σ − (R_i − R_j)`, each swarm seeing the other from its own radius (not
/// symmetric), never nearer than the covering discs' gap.
#[test]
fn the_printed_swarm_distance_is_eq_14_as_the_paper_writes_it() {
    let disc = |x: f32, radius: f32| SwarmDisc {
        centroid: Vector2::new(x, 0.0),
        radius,
        robot_radius: 5.0,
        velocity: Vector2::zeros(),
    };
    let (small, large) = (disc(0.0, 10.0), disc(300.0, 60.0));
    assert_eq!(SwarmGap::Printed.between(&small, &large), 300.0 - (10.0 - 60.0));
    assert_eq!(SwarmGap::Printed.between(&large, &small), 300.0 - (60.0 - 10.0));
    let discs = SwarmGap::CoveringDiscs.between(&small, &large);
    assert_eq!(discs, effective_distance(&small, &large));
    assert_eq!(discs, 300.0 - 10.0 - 5.0 - 60.0 - 5.0);
    // Under the printed form the large swarm's avoidance starts nearer: at 300 apart with a
    // safe distance of 260 it feels the small one (250 < 260), which it would not as printed
    // for the small one (350).
    let c = AvoidanceController {
        distance: SwarmGap::Printed,
        safe_distance: 260.0,
        ..avoidance(Passing::Right)
    };
    assert!(avoidance_force(&large, &small, &c, Vector2::x()).norm() > 0.0);
    assert_eq!(avoidance_force(&small, &large, &c, Vector2::x()), Vector2::zeros());
}
