//! Every robot gets where its swarm goes. A swarm's [`Route`](super::Route) is planned for
//! its centroid; a robot that has lost sight of its swarm's aim (an obstacle between them,
//! on the free space inflated by the robot's own radius and the routing margin), or that
//! has made no progress for [`STALL_SECONDS`], plans a way of its own to that aim and
//! follows it until it sees the aim again. A robot of a swarm holding a formation also
//! watches its slot: the template laid over the swarm as it stands (the rigid fit of least
//! squares, mirrored where that fits better: the internal force holds the template's pair
//! distances, which a mirror image keeps). A robot that sees the aim but not its slot plans
//! a way to the slot, and on to the aim, and follows it until it sees the slot. Robots that
//! need no way of their own cost one sight test every [`SIGHT_EVERY`] steps. Sight is judged against the fixed colliders; a
//! way is planned round every collider, moving ones where they are at the time.
//!
//! Progress is watched for every robot ([`RobotProgress`]): the way it has left to the goal
//! (to its next point, then on through the swarm's route and waypoints) and how long since
//! it last shortened that way by a robot radius. A robot home (within its swarm's home disc
//! round the goal, [`home_radius`]) is never stalled.

use crate::dim::{NaVect, Vect, horizontal, to_vect, with_horizontal};
use bevy::prelude::*;

use super::contacts::StaticQuery;
use super::geometry::GatheredSwarms;
use super::obstacles::StaticShape;
use super::routes::{KeptGrids, RoutedWorld, clearance, in_sight, search_area};
use super::steering::Steerings;
use super::{FormationTemplate, Swarm};
use super::{RoutingSettings, Steering, SwarmClock, SwarmState};
use crate::model::routing::{GridCache, Planned, plan_route_on};

/// A robot's own way to its swarm's aim, where it has one: the points still to pass, next
/// first. Empty while the robot follows its swarm's aim (the common case).
#[derive(Component, Reflect, Debug, Clone, Default, PartialEq)]
#[reflect(Component, Default)]
#[cfg_attr(feature = "serialize", derive(serde::Serialize, serde::Deserialize))]
pub struct RobotRoute {
    /// The swarm aim the points lead to.
    pub target: Option<Vect>,
    /// Points still to pass before the target, next first.
    pub points: Vec<Vect>,
}

impl RobotRoute {
    /// Where the robot's goal force pulls and the length of its way from there to the
    /// swarm's aim (`None` without a way of its own).
    pub fn aim(&self) -> Option<(Vect, f32)> {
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
    steerings: Steerings,
    clock: Res<SwarmClock>,
    timestep: Res<crate::dim::rapier::prelude::TimestepMode>,
    substeps: Res<super::PhysicsSubsteps>,
    world: Res<RoutedWorld>,
    mut slots: Local<Vec<Vect>>,
    mut kept: Local<KeptGrids>,
) {
    // The grids of the ways planned round every collider, kept while none moves.
    let grids = std::cell::RefCell::new(std::mem::take(kept.round(&world.every)));
    let dt = super::control_dt(&timestep, *substeps);
    let routing = settings.enabled && settings.per_robot;
    for (entity, gathered) in gathered.this_step() {
        let Ok((swarm, state, template)) = swarms.get(*entity) else { continue };
        // The colliders the router collected this step: sight is judged against the fixed
        // ones; a way is planned round all of them (none under the goal force alone).
        let (every, seen) = match routing && steerings.of(Some(*entity)) != Steering::GoalOnly {
            true => (&world.every[..], &world.fixed[..]),
            false => (&[][..], &[][..]),
        };
        let shapes = Shapes { seen, every, statics: &statics, grids: &grids };
        let n = gathered.entities.len();
        let home = home_radius(swarm, n, template);
        let margin = settings.margin_in_radii.max(0.0);
        slots.clear();
        if let Some(t) = template.filter(|t| t.0.len() == n && !every.is_empty()) {
            fitted_slots(&t.0, &gathered.positions, &mut slots);
        }
        for (k, (&robot, p)) in gathered.entities.iter().zip(&gathered.positions).enumerate() {
            let Ok((mut route, mut progress)) = robots.get_mut(robot) else { continue };
            let p = to_vect(*p);
            let radius = gathered.bodies[k].0.max(1e-3);
            let wide = radius * (1.0 + margin);
            if world.changed && route.target.is_some() {
                // A fixed collider was added, moved or removed: plan again where needed.
                *route = RobotRoute::default();
            }
            if !every.is_empty() {
                let sight_due = (clock.step + k as u64).is_multiple_of(SIGHT_EVERY);
                let slot = slots.get(k).copied();
                let aims = Aims { aim: state.aim, slot };
                let watched = as_steered(&progress, settings.replan_on_stall);
                match steer(&mut route, p, aims, wide, sight_due, &watched, &shapes) {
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
    *kept.round(&world.every) = grids.into_inner();
}

/// The colliders a robot's way is judged by: its sight of the swarm's aim by the fixed ones
/// (`seen`), its plans round `every` one (moving ones where they are now).
struct Shapes<'a, 'w, 's> {
    seen: &'a [StaticShape],
    every: &'a [StaticShape],
    statics: &'a StaticQuery<'w, 's>,
    /// The grids planned on round `every`.
    grids: &'a std::cell::RefCell<GridCache>,
}

/// Where a robot is headed: its swarm's aim, and its formation slot where the swarm holds
/// one.
#[derive(Clone, Copy)]
struct Aims {
    aim: Vect,
    slot: Option<Vect>,
}

/// What [`steer`] did.
enum Planning {
    /// Nothing to plan.
    NotNeeded,
    /// It planned: `true` when that gave the robot a way of its own.
    Planned(bool),
}

/// One robot's own way: passed points dropped, dropped whole once the swarm's aim is in
/// sight, planned where the aim or the robot's formation slot is out of sight (tested when
/// `sight_due`) or the robot has stalled (at most once every [`STALL_SECONDS`]), and planned
/// again when the swarm's aim has moved. A way to a hidden slot ends at the slot (the
/// route's target stays the swarm's aim), so it is followed until the slot is in sight.
fn steer(
    route: &mut RobotRoute,
    p: Vect,
    Aims { aim, slot }: Aims,
    wide: f32,
    sight_due: bool,
    progress: &RobotProgress,
    around: &impl Surroundings,
) -> Planning {
    let sees = |from: Vect, to: Vect| around.sees(from, to, wide);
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
        let due = sight_due && progress.since_plan >= RETRY_SECONDS;
        let aim_lost = due && !sees(p, aim);
        // A slot inside an obstacle (the template laid over a swarm split by it) is not a
        // place to go.
        let hidden_slot = slot.filter(|&s| due && !aim_lost && !sees(p, s) && around.free(s, wide));
        if let Some(slot) = hidden_slot.filter(|_| !stalled(progress)) {
            let points = match around.plan(p, slot, wide) {
                Planned::Via(mut points) => {
                    points.push(slot);
                    points
                }
                _ => Vec::new(),
            };
            *route = match points.is_empty() {
                true => RobotRoute::default(),
                false => RobotRoute { target: Some(aim), points },
            };
            return Planning::Planned(!route.points.is_empty());
        }
        if !(stalled(progress) || aim_lost) {
            return Planning::NotNeeded;
        }
    }
    *route = match around.plan(p, aim, wide) {
        Planned::Via(points) if !points.is_empty() => RobotRoute { target: Some(aim), points },
        _ => RobotRoute::default(),
    };
    Planning::Planned(!route.points.is_empty())
}

/// Each robot's formation slot: `template` (one point a robot) laid over `positions` by the
/// rigid motion of least squares (Kabsch's, in the plane a rotation angle from two sums),
/// or by its mirror image where that fits better. In space the fit turns the template about
/// the vertical only (the same sums over the horizontal parts; heights keep their offsets).
fn fitted_slots(template: &[Vect], positions: &[NaVect], out: &mut Vec<Vect>) {
    let n = template.len().min(positions.len());
    if n == 0 {
        return;
    }
    let robots = || positions[..n].iter().map(|&p| to_vect(p));
    let centre = robots().sum::<Vect>() / n as f32;
    let middle = template[..n].iter().sum::<Vect>() / n as f32;
    // Σ a·b and Σ a×b of the template's offsets `a` and the robots' `b`, and the same for
    // the template mirrored in its x axis: the best angle is the sums' `atan2`, and the fit
    // the better the longer the sums' vector.
    let (mut turn, mut mirrored) = (Vec2::ZERO, Vec2::ZERO);
    for (q, p) in template.iter().zip(robots()) {
        let (a, b) = (horizontal(*q - middle), horizontal(p - centre));
        turn += Vec2::new(a.dot(b), a.perp_dot(b));
        let m = Vec2::new(a.x, -a.y);
        mirrored += Vec2::new(m.dot(b), m.perp_dot(b));
    }
    let mirror = mirrored.length() > turn.length();
    let rotation = match mirror {
        true => mirrored,
        false => turn,
    }
    .try_normalize()
    .unwrap_or(Vec2::X);
    out.extend(template[..n].iter().map(|q| {
        let a = *q - middle;
        let flat = horizontal(a);
        let flat = if mirror { Vec2::new(flat.x, -flat.y) } else { flat };
        centre + with_horizontal(a, rotation.rotate(flat))
    }));
}

/// A robot's progress as [`steer`] reads it: without replanning on a stall
/// ([`RoutingSettings::replan_on_stall`] off) it is never stalled there (the report's stall
/// times still count).
fn as_steered(progress: &RobotProgress, replan_on_stall: bool) -> RobotProgress {
    let stalled_for = if replan_on_stall { progress.stalled_for } else { 0.0 };
    RobotProgress { stalled_for, ..*progress }
}

/// Whether a robot has made no progress for [`STALL_SECONDS`] away from home, and has not
/// planned in that time.
fn stalled(progress: &RobotProgress) -> bool {
    !progress.home && progress.stalled_for >= STALL_SECONDS && progress.since_plan >= STALL_SECONDS
}

/// What a robot's way is judged by: its sight, and its planner.
trait Surroundings {
    /// Whether a robot inflated by `wide` at `from` sees `to`.
    fn sees(&self, from: Vect, to: Vect, wide: f32) -> bool;
    /// A way for one robot (inflated by `wide`) from `from` to `to`.
    fn plan(&self, from: Vect, to: Vect, wide: f32) -> Planned;
    /// Whether a robot inflated by `wide` fits at `at`.
    fn free(&self, at: Vect, wide: f32) -> bool;
}

impl Surroundings for Shapes<'_, '_, '_> {
    fn sees(&self, from: Vect, to: Vect, wide: f32) -> bool {
        // A segment whose box, grown by `wide`, meets no collider's box is in sight without
        // sampling it (every point of it is farther than `wide` from every collider): in
        // open space, and far from the walls, the test costs a few box comparisons.
        let (lo, hi) = (from.min(to) - wide, from.max(to) + wide);
        let near = self.seen.iter().any(|s| s.mins.cmple(hi).all() && s.maxs.cmpge(lo).all());
        let open = !near && from.is_finite() && to.is_finite();
        open || in_sight(from, to, wide, self.seen, self.statics)
    }

    fn plan(&self, from: Vect, to: Vect, wide: f32) -> Planned {
        let cell = wide / 1.6;
        let area = search_area(from, to, self.every, wide, cell);
        let clearance = |q: Vect| clearance(q, self.every, self.statics);
        let grids = &mut *self.grids.borrow_mut();
        plan_route_on(from, to, area, (wide, wide), cell, clearance, grids)
    }

    fn free(&self, at: Vect, wide: f32) -> bool {
        clearance(at, self.every, self.statics) >= wide
    }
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

#[cfg(all(test, not(feature = "dim3")))]
mod tests {
    use super::*;
    use crate::dim::to_na;

    /// A bar from (−5, −100) to (5, 100), and a planner that goes round its top.
    struct Bar;

    impl Bar {
        fn distance(p: Vect) -> f32 {
            ((p.abs() - Vect::new(5.0, 100.0)).max(Vect::ZERO)).length()
        }
    }

    impl Surroundings for Bar {
        fn sees(&self, from: Vect, to: Vect, wide: f32) -> bool {
            (0..=200).all(|k| Bar::distance(from.lerp(to, k as f32 / 200.0)) >= wide)
        }

        fn plan(&self, from: Vect, to: Vect, wide: f32) -> Planned {
            match self.sees(from, to, wide) {
                true => Planned::Direct,
                false => Planned::Via(vec![Vect::new(0.0, 100.0 + 2.0 * wide)]),
            }
        }

        fn free(&self, at: Vect, wide: f32) -> bool {
            Bar::distance(at) >= wide
        }
    }

    fn steer_at(route: &mut RobotRoute, p: Vect, slot: Option<Vect>) -> Planning {
        let aims = Aims { aim: AIM, slot };
        steer(route, p, aims, 10.0, true, &RobotProgress::default(), &Bar)
    }

    /// The swarm's aim, far below: in sight from both sides of the bar.
    const AIM: Vect = Vect::new(-30.0, -2000.0);

    #[test]
    fn a_robot_that_sees_its_aim_but_not_its_slot_goes_round_to_the_slot() {
        let (left, slot) = (Vect::new(-30.0, 0.0), Vect::new(30.0, 0.0));
        let mut route = RobotRoute::default();
        assert!(matches!(steer_at(&mut route, left, Some(slot)), Planning::Planned(true)));
        // Round the bar's top to the slot; the way still leads on to the swarm's aim.
        assert_eq!(route.points, vec![Vect::new(0.0, 120.0), slot]);
        assert_eq!(route.target, Some(AIM));
        let (first, beyond) = route.aim().unwrap();
        assert_eq!(first, Vect::new(0.0, 120.0));
        assert!((beyond - (120.0f32.hypot(30.0) + slot.distance(AIM))).abs() < 1e-2);
        // Followed until the slot is in sight (here from the bar's far side), then dropped.
        assert!(matches!(steer_at(&mut route, left, Some(slot)), Planning::NotNeeded));
        assert_eq!(route.points.len(), 2);
        steer_at(&mut route, Vect::new(20.0, 50.0), Some(slot));
        assert_eq!(route, RobotRoute::default());
    }

    #[test]
    fn a_slot_in_sight_inside_an_obstacle_or_none_needs_no_way() {
        let left = Vect::new(-30.0, 0.0);
        for slot in [None, Some(Vect::new(-30.0, 50.0)), Some(Vect::new(0.0, 0.0))] {
            let mut route = RobotRoute::default();
            assert!(matches!(steer_at(&mut route, left, slot), Planning::NotNeeded), "{slot:?}");
            assert_eq!(route, RobotRoute::default());
        }
    }

    /// A robot stalled for [`STALL_SECONDS`] beside the bar with its aim behind it plans
    /// round; with replanning on a stall off it waits for its next sight test instead.
    #[test]
    fn a_stalled_robot_plans_again_unless_replanning_on_a_stall_is_off() {
        let stuck =
            RobotProgress { stalled_for: STALL_SECONDS, since_plan: STALL_SECONDS, ..default() };
        let (p, aim) = (Vect::new(-30.0, 0.0), Vect::new(30.0, 0.0));
        for (replan, planned) in [(true, true), (false, false)] {
            let mut route = RobotRoute::default();
            let aims = Aims { aim, slot: None };
            // No sight test this step: only the stall can make it plan.
            let progress = as_steered(&stuck, replan);
            let did = steer(&mut route, p, aims, 10.0, false, &progress, &Bar);
            assert_eq!(matches!(did, Planning::Planned(true)), planned, "replan {replan}");
            assert_eq!(route.points.is_empty(), !planned);
        }
    }

    #[test]
    fn slots_are_the_template_laid_over_the_swarm_turned_or_mirrored() {
        let template = [(-40.0, 0.0), (0.0, 0.0), (40.0, 0.0), (0.0, 30.0)].map(Vect::from);
        let turn = Vect::from_angle(0.7);
        for mirror in [false, true] {
            let robots: Vec<_> = template
                .iter()
                .map(|&q| if mirror { Vect::new(q.x, -q.y) } else { q })
                .map(|q| turn.rotate(q) + Vect::new(300.0, -120.0))
                .collect();
            // The robots a little off their places: the slots are still the template's.
            let moved: Vec<_> = robots.iter().map(|&p| to_na(p)).collect();
            let mut slots = Vec::new();
            fitted_slots(&template, &moved, &mut slots);
            for (s, p) in slots.iter().zip(&robots) {
                assert!(s.distance(*p) < 1e-3, "mirror {mirror}: {s} against {p}");
            }
            let mut shaken = moved.clone();
            shaken[0].x += 6.0;
            shaken[2].x -= 6.0;
            slots.clear();
            fitted_slots(&template, &shaken, &mut slots);
            let spread = |k: usize, j: usize| slots[k].distance(slots[j]);
            assert!((spread(0, 2) - 80.0).abs() < 1e-3 && (spread(1, 3) - 30.0).abs() < 1e-3);
            // Still laid where the swarm stands (a wrong turn or mirror puts the fourth slot
            // 60 units off; the shake moves the fit by under 4).
            for (s, p) in slots.iter().zip(&robots) {
                assert!(s.distance(*p) < 4.0, "shaken, mirror {mirror}: {s} against {p}");
            }
        }
    }
}
