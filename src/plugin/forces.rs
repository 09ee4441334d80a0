//! The swarm systems that run before the physics step: geometry, forces, actuation.

use bevy::prelude::*;
use bevy::tasks::ComputeTaskPool;
use bevy_rapier2d::prelude::*;
use nalgebra::Vector2;

use super::contacts::StaticQuery;
use super::near_pairs::{Item, NearPairs};
use super::obstacles::{StaticShape, collect_statics, obstacle_force_on};
use super::{
    Actuation, FormationTemplate, MemberOf, PhysicsSubsteps, Robot, RobotForces, RobotRoute, Swarm,
    SwarmClock, SwarmController, SwarmMembers, SwarmState, Waypoints,
};
use crate::model::{self, AvoidanceReach, SwarmDisc};

/// A swarm's centroid came within its arrival radius of its goal: written as a message and
/// triggered as an entity event on the swarm (for observers, `app.add_observer` or
/// `commands.entity(swarm).observe`). Once per goal: moving the goal re-arms it.
#[derive(Message, EntityEvent, Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serialize", derive(serde::Serialize, serde::Deserialize))]
pub struct SwarmArrived {
    /// The swarm entity.
    #[event_target]
    pub swarm: Entity,
    /// The step after which it had arrived.
    pub step: u64,
    /// Simulated time of arrival.
    pub time: f32,
}

/// Counts robots whose computed force was not finite (and was replaced by zero).
#[derive(Resource, Reflect, Debug, Clone, Copy, Default, PartialEq, Eq)]
#[reflect(Resource)]
#[cfg_attr(feature = "serialize", derive(serde::Serialize, serde::Deserialize))]
pub struct NonFiniteForces {
    /// How many times a robot's force was zeroed because it was NaN or infinite.
    pub zeroed: u64,
}

#[inline]
fn to_na(v: Vec2) -> Vector2<f32> {
    Vector2::new(v.x, v.y)
}

#[inline]
fn to_vec2(v: Vector2<f32>) -> Vec2 {
    Vec2::new(v.x, v.y)
}

/// Every swarm's robots as [`update_geometry`] gathered them this step, by swarm entity:
/// [`compute_forces`] reads them instead of gathering every robot again.
#[derive(Resource, Default)]
pub(crate) struct GatheredSwarms {
    /// Sorted by entity; the first `len` slots are this step's (the rest are kept buffers).
    swarms: Vec<(Entity, GatheredRobots)>,
    len: usize,
}

impl GatheredSwarms {
    /// This step's swarms, in entity order, with their robots.
    pub(super) fn this_step(&self) -> &[(Entity, GatheredRobots)] {
        &self.swarms[..self.len]
    }
}

/// One swarm's robots (in joining order) with what the forces read of them.
#[derive(Default)]
pub(super) struct GatheredRobots {
    pub(super) entities: Vec<Entity>,
    pub(super) positions: Vec<Vector2<f32>>,
    /// Each robot's radius and top speed.
    pub(super) bodies: Vec<(f32, f32)>,
    reach: Reach,
}

impl GatheredRobots {
    fn clear(&mut self) {
        self.entities.clear();
        self.positions.clear();
        self.bodies.clear();
        self.reach = Reach::default();
    }

    fn push(&mut self, entity: Entity, p: Vec2, robot: &Robot) {
        self.entities.push(entity);
        self.reach.add(p, robot.radius);
        self.positions.push(to_na(p));
        self.bodies.push((robot.radius, robot.max_speed));
    }
}

/// Reused buffers, so the per-step systems allocate nothing once warm.
#[derive(Default)]
pub(crate) struct Scratch {
    /// The gathered swarms that have robots and still exist (their indices, in entity order).
    live: Vec<usize>,
    discs: Vec<SwarmDisc<2>>,
    avoidance: Vec<Vector2<f32>>,
    statics: Vec<StaticShape>,
    /// Per live swarm (as `discs`).
    per_swarm: Vec<SwarmWork>,
    /// Each disc's centre and avoidance reach, and the pairs of discs whose avoidance may
    /// not be zero.
    reaches: Vec<Item>,
    near: NearPairs,
}

/// What [`compute_forces`] computes for one swarm's robots, in the order they were gathered,
/// kept from step to step.
#[derive(Default)]
struct SwarmWork {
    /// The formation's points, one a robot (empty without one).
    template: Vec<Vector2<f32>>,
    /// Each robot's internal force.
    internal: Vec<Vector2<f32>>,
    /// Each robot's goal force, obstacle force and commanded velocity, computed before any
    /// is written.
    commands: Vec<[Vector2<f32>; 3]>,
    /// The static colliders some robot of the swarm may feel (a subset of the statics, in
    /// their order).
    near: Vec<StaticShape>,
    /// Each robot's own aim and the length of its way from there to the swarm's aim, where
    /// it has a way of its own ([`RobotRoute`]).
    own_aims: Vec<Option<(Vector2<f32>, f32)>>,
}

/// Where a swarm's robots are: the bounding box of their finite positions and their largest
/// radius (NaN if one is NaN).
#[derive(Clone, Copy)]
struct Reach {
    lo: Vec2,
    hi: Vec2,
    radius: f32,
}

impl Default for Reach {
    fn default() -> Self {
        Self { lo: Vec2::INFINITY, hi: Vec2::NEG_INFINITY, radius: 0.0 }
    }
}

impl Reach {
    fn add(&mut self, p: Vec2, radius: f32) {
        if p.is_finite() {
            (self.lo, self.hi) = (self.lo.min(p), self.hi.max(p));
        }
        if radius.is_nan() || radius > self.radius {
            self.radius = radius;
        }
    }

    /// Whether a robot of the swarm may feel `shape` within `reach`. Where this says no,
    /// [`obstacle_force_on`] skips the shape for every robot, so leaving it out changes no
    /// bit: its box test `box_distance(p) − r ≥ reach` holds whenever this one does, with
    /// [`StaticShape::box_gap`] of the swarm's box (at most `box_distance(p)`) and `r` the
    /// largest radius. (Robots with a non-finite position get no obstacle force.)
    fn may_feel(&self, shape: &StaticShape, reach: f32) -> bool {
        let gap = shape.box_gap(self.lo, self.hi);
        // Felt unless surely beyond reach (a NaN keeps the shape).
        (gap - self.radius).partial_cmp(&reach).is_none_or(|o| o.is_lt())
    }
}

/// Below this much work in all, counted in internal-force pairs, the swarms are computed on
/// the calling thread (the task pool's hand-off costs more than it saves).
const PARALLEL_PAIRS: usize = 100_000;

/// What one swarm pair of the avoidance sum weighs, in internal-force pairs: an estimate, from
/// about 20 ns a swarm pair (0.2 ms for the 9,900 of 100 swarms, hand-timed) against
/// 1.5–2 ns an internal pair (the benchmarks' 484–672 M pairs/s), so 10 to 13, rounded up.
const AVOIDANCE_PAIR_WORK: usize = 16;

/// What one robot's goal force and commanded velocity weigh, in internal-force pairs (about
/// as much as a swarm pair).
const ROBOT_WORK: usize = 16;

/// Tasks per thread of the task pool: the swarms are handed out in this many runs of
/// consecutive swarms per thread, so a crowd of one-robot swarms is not a task a robot.
const TASKS_PER_THREAD: usize = 4;

/// Gives continuous collision detection to robots fast enough to cross half their radius in
/// one step, so they cannot tunnel through each other or a wall.
pub(crate) fn enable_ccd_for_fast_robots(
    mut commands: Commands,
    robots: Query<(Entity, &Robot), Added<Robot>>,
    timestep: Res<TimestepMode>,
) {
    let dt = super::step_dt(&timestep);
    for (entity, robot) in &robots {
        if robot.max_speed * dt > 0.5 * robot.radius {
            commands.entity(entity).insert(Ccd::enabled());
        }
    }
}

/// Swarm geometry (eq. 10–12) and arrival (re-armed when the goal moves).
pub(crate) fn update_geometry(
    mut swarms: Query<(Entity, &Swarm, Option<&SwarmMembers>, &mut SwarmState, &Waypoints)>,
    robots: Query<(&Transform, &Robot, Option<&Velocity>), With<MemberOf>>,
    clock: Res<SwarmClock>,
    mut arrived: MessageWriter<SwarmArrived>,
    mut commands: Commands,
    mut gathered: ResMut<GatheredSwarms>,
) {
    let gathered = &mut *gathered;
    gathered.len = 0;
    for (entity, swarm, members, mut state, waypoints) in &mut swarms {
        if gathered.len == gathered.swarms.len() {
            gathered.swarms.push((entity, GatheredRobots::default()));
        }
        let (slot, robots_now) = &mut gathered.swarms[gathered.len];
        gathered.len += 1;
        *slot = entity;
        robots_now.clear();
        let mut robot_radius = 0.0f32;
        let mut velocity = Vec2::ZERO;
        for &robot in members.map_or(&[][..], SwarmMembers::robots) {
            if let Ok((transform, r, v)) = robots.get(robot) {
                robots_now.push(robot, transform.translation.truncate(), r);
                robot_radius = robot_radius.max(r.radius);
                velocity += v.map_or(Vec2::ZERO, |v| v.linear);
            }
        }
        let positions = &robots_now.positions;
        let disc = SwarmDisc::new(positions, robot_radius);
        state.robots = positions.len();
        state.velocity = velocity / positions.len().max(1) as f32;
        state.avoidance = Vec2::ZERO;
        state.robot_radius = robot_radius;
        (state.centroid, state.radius) =
            disc.map_or((swarm.goal, 0.0), |d| (to_vec2(d.centroid), d.radius));
        if state.arrived_at.is_some() && state.arrival_goal != Some(swarm.goal) {
            // A new goal: the swarm travels again and arrives anew.
            state.arrived_at = None;
        }
        if state.arrived_at.is_none()
            && disc.is_some()
            && waypoints.0.is_empty()
            && state.centroid.distance(swarm.goal) <= swarm.arrival_radius
        {
            state.arrived_at = Some(clock.seconds());
            state.arrival_goal = Some(swarm.goal);
            let event = SwarmArrived { swarm: entity, step: clock.step, time: clock.seconds() };
            arrived.write(event);
            commands.trigger(event);
        }
    }
    gathered.swarms[..gathered.len].sort_unstable_by_key(|(e, _)| *e);
}

/// Rebuilds the evaluation tables of every fuzzy curve of a swarm whose [`Swarm`] changed
/// (an edit through reflection, an inspector, or the app's own code writing the curves'
/// `input` and `output` in place): see [`Peaks::refresh`](crate::fuzzy::Peaks::refresh). An
/// invalid edit is logged as an error and the curve keeps its last valid tables.
pub(crate) fn refresh_edited_controllers(mut swarms: Query<(&mut Swarm, &Name), Changed<Swarm>>) {
    for (mut swarm, name) in &mut swarms {
        // Written without marking the swarm changed again.
        let c = &mut swarm.bypass_change_detection().controllers;
        let curves = [
            ("internal", &mut c.internal.system),
            ("goal", &mut c.goal.system),
            ("avoidance", &mut c.avoidance.system),
            ("obstacle", &mut c.obstacle.system),
        ];
        for (what, curve) in curves {
            if let Err(e) = curve.refresh() {
                error!(
                    "swarm {name}: its edited {what} curve is not valid ({e}): keeping the last"
                );
            }
        }
    }
}

/// The fuzzy forces and the commanded velocity of every robot (eq. 3–18, and the obstacle
/// force against every static collider near a robot).
///
/// Swarms are visited in entity order and robots in joining order, so every sum runs in a
/// fixed order. After arrival a swarm holds at its goal: every robot then gets the goal
/// force of the centroid, so the formation stays put instead of collapsing onto the goal.
/// The robots are those the geometry set gathered this step ([`GatheredSwarms`]). The
/// avoidance sum (eq. 18) of each swarm runs over the swarms a spatial index offers
/// ([`NearPairs`], with reaches from [`AvoidanceReach`]): the others add `+0`, so the sums keep
/// every bit. Large runs spread the swarms over the compute task pool in a few runs of
/// consecutive swarms a thread; each swarm's sums run in the same order on one thread, so the
/// result does not depend on how many threads there are.
#[allow(clippy::too_many_arguments)]
pub(crate) fn compute_forces(
    mut swarms: Query<(&Swarm, &mut SwarmState)>,
    mut robots: Query<&mut RobotForces>,
    own_routes: Query<&RobotRoute>,
    formations: Query<&FormationTemplate>,
    statics: StaticQuery,
    controller: Res<SwarmController>,
    gathered: Res<GatheredSwarms>,
    mut scratch: Local<Scratch>,
) {
    let Scratch { live, discs, avoidance, statics: shapes, per_swarm, reaches, near } =
        &mut *scratch;
    let forces = match *controller {
        SwarmController::Fuzzy => Terms { internal: true, avoidance: true },
        SwarmController::Orca(_) => Terms { internal: true, avoidance: false },
        SwarmController::GoalOnly => Terms { internal: false, avoidance: false },
    };
    // The swarms with robots, as the geometry set gathered them this step (in entity order),
    // that still exist (an observer of `SwarmArrived` may have despawned one since).
    let this_step = gathered.this_step();
    live.clear();
    live.extend((0..this_step.len()).filter(|&k| {
        let (entity, robots_now) = &this_step[k];
        !robots_now.positions.is_empty() && swarms.contains(*entity)
    }));
    let live_swarms = || live.iter().map(|&k| (this_step[k].0, &this_step[k].1));
    discs.clear();
    discs.extend(live_swarms().map(|(entity, _)| {
        let (.., state) = swarms.get(entity).expect("a live swarm");
        SwarmDisc {
            centroid: to_na(state.centroid),
            radius: state.radius,
            robot_radius: state.robot_radius,
            velocity: to_na(state.velocity),
        }
    }));
    let count = discs.len();
    avoidance.clear();
    avoidance.resize(count, Vector2::zeros());
    shapes.clear();
    if forces.avoidance {
        collect_statics(&statics, shapes);
    }
    // The pairs of swarms whose avoidance force may not be zero: every other pair adds `+0`
    // to the sums (eq. 18), so the sums over these alone keep every bit.
    reaches.clear();
    match forces.avoidance {
        true => {
            let controllers: Vec<_> = live_swarms()
                .map(|(entity, _)| &swarms.get(entity).expect("a live swarm").0.controllers)
                .map(|c| &c.avoidance)
                .collect();
            let widest = AvoidanceReach::widest(controllers.iter().copied());
            let item = |(d, c): (&SwarmDisc<2>, &model::AvoidanceController)| Item {
                centre: to_vec2(d.centroid),
                reach: widest.reach(d, c),
                motion: to_vec2(d.velocity),
            };
            reaches.extend(discs.iter().zip(controllers.iter().copied()).map(item));
            near.find(reaches, widest.weight(), |a, b| {
                let (da, db) = (&discs[a], &discs[b]);
                [
                    !model::surely_beyond_safe_distance(da, db, controllers[a]),
                    !model::surely_beyond_safe_distance(db, da, controllers[b]),
                ]
            });
        }
        false => near.clear(count),
    }

    per_swarm.resize_with(count, SwarmWork::default);
    let mut pairs = 0usize;
    for ((entity, robots_now), work) in live_swarms().zip(per_swarm.iter_mut()) {
        let n = robots_now.positions.len();
        work.internal.clear();
        work.internal.resize(n, Vector2::zeros());
        // A formation's template, while the swarm has one robot per point (else empty).
        work.template.clear();
        if let Some(t) = formations.get(entity).ok().filter(|t| t.0.len() == n) {
            work.template.extend(t.0.iter().map(|&p| to_na(p)));
        }
        // The robots with a way of their own (most have none).
        work.own_aims.clear();
        let own =
            robots_now.entities.iter().map(|&r| own_routes.get(r).ok().and_then(RobotRoute::aim));
        work.own_aims.extend(own.map(|a| a.map(|(aim, beyond)| (to_na(aim), beyond))));
        pairs += n * n.saturating_sub(1) / 2;
    }

    let shared = &Shared { discs, near, shapes, statics: &statics };
    let jobs = live_swarms().zip(per_swarm.iter_mut()).zip(avoidance.iter_mut()).enumerate().map(
        |(index, (((entity, robots), work), avoidance))| {
            let (swarm, state) = swarms.get(entity).expect("a live swarm");
            SwarmJob { swarm, state, index, avoidance, robots, work }
        },
    );
    let robots_now: usize = live_swarms().map(|(_, r)| r.positions.len()).sum();
    let work = pairs + AVOIDANCE_PAIR_WORK * near.len() + ROBOT_WORK * robots_now;
    match ComputeTaskPool::try_get().filter(|p| p.thread_num() > 1 && work >= PARALLEL_PAIRS) {
        Some(pool) => {
            // Runs of consecutive swarms of about equal work, a few a thread.
            let share = work.div_ceil(pool.thread_num() * TASKS_PER_THREAD);
            let mut runs: Vec<Vec<SwarmJob>> = Vec::new();
            let mut filled = share;
            for job in jobs {
                let n = job.robots.positions.len();
                let weight = n * n.saturating_sub(1) / 2
                    + AVOIDANCE_PAIR_WORK * near.of(job.index).len()
                    + ROBOT_WORK * n;
                if filled >= share {
                    runs.push(Vec::new());
                    filled = 0;
                }
                filled += weight;
                runs.last_mut().expect("a run").push(job);
            }
            pool.scope(|scope| {
                for run in runs {
                    scope.spawn(async move { run.into_iter().for_each(|j| j.run(forces, shared)) });
                }
            });
        }
        None => jobs.for_each(|job| job.run(forces, shared)),
    }

    let computed_swarms = live_swarms().zip(per_swarm.iter()).zip(avoidance.iter());
    for (((entity, robots_now), work), &avoidance) in computed_swarms {
        // The robots as gathered, with what was computed for each.
        let computed = work.commands.iter().zip(&work.internal);
        for (&robot, (&[f_goal, f_obs, v], f_int)) in robots_now.entities.iter().zip(computed) {
            let Ok(mut forces) = robots.get_mut(robot) else { continue };
            forces.internal = to_vec2(*f_int);
            forces.goal = to_vec2(f_goal);
            forces.swarm = to_vec2(avoidance);
            forces.obstacle = to_vec2(f_obs);
            forces.commanded = to_vec2(v);
        }
        if let Ok((_, mut state)) = swarms.get_mut(entity) {
            state.avoidance = to_vec2(avoidance);
        }
    }
}

/// Which swarm-level terms the controller computes (the goal and obstacle forces always).
#[derive(Clone, Copy)]
struct Terms {
    /// The internal force (eq. 4–7).
    internal: bool,
    /// The swarm avoidance force (eq. 13–18).
    avoidance: bool,
}

/// What every swarm's job reads: every swarm's disc (in `compute_forces`' order), the pairs
/// of them whose avoidance may not be zero, and the static colliders.
struct Shared<'a, 'w, 's> {
    discs: &'a [SwarmDisc<2>],
    near: &'a NearPairs,
    shapes: &'a [StaticShape],
    statics: &'a StaticQuery<'w, 's>,
}

/// One swarm's internal force: shaped by its formation's `template` (one point a robot), with
/// the single desired distance where the template is empty.
fn internal(
    positions: &[Vector2<f32>],
    template: &[Vector2<f32>],
    controller: &crate::model::InternalController,
    out: &mut [Vector2<f32>],
) {
    if template.is_empty() {
        model::internal_forces(positions, controller, out);
    } else {
        model::internal_forces_shaped(positions, template, controller, out);
    }
}

/// One swarm's share of [`compute_forces`]: the swarm, its index among the discs, where its
/// avoidance force goes, and its buffers.
struct SwarmJob<'a> {
    swarm: &'a Swarm,
    state: &'a SwarmState,
    index: usize,
    avoidance: &'a mut Vector2<f32>,
    robots: &'a GatheredRobots,
    work: &'a mut SwarmWork,
}

impl SwarmJob<'_> {
    /// The swarm's avoidance force, its internal force (each where `terms` asks), then every
    /// robot's goal force, obstacle force (against the static colliders within the swarm's
    /// reach) and commanded velocity, in robot order.
    fn run(self, terms: Terms, shared: &Shared) {
        let SwarmJob { swarm, state, index, avoidance, robots, work } = self;
        let GatheredRobots { positions, bodies, reach, .. } = robots;
        let SwarmWork { template, internal, commands, near, own_aims } = work;
        let controllers = &swarm.controllers;
        if terms.avoidance {
            let others = shared.near.of(index).iter().map(|&j| j as usize);
            *avoidance = model::avoidance_force_sum_among(
                index,
                shared.discs,
                others,
                &controllers.avoidance,
            );
        }
        let avoidance = *avoidance;
        if terms.internal {
            self::internal(positions, template, &controllers.internal, internal);
        }
        let (aim, beyond) = (to_na(state.aim), state.beyond);
        let held = state.arrived_at.filter(|_| controllers.goal.hold_at_goal).map(|_| {
            model::goal_force(&to_na(state.centroid), &to_na(swarm.goal), &controllers.goal)
        });
        // Only the static colliders some robot of the swarm may feel: most swarms are far
        // from every wall, and their robots then skip the obstacle force and its heading.
        let safe = controllers.obstacle.safe_distance;
        near.clear();
        near.extend(shared.shapes.iter().filter(|s| reach.may_feel(s, safe)).cloned());
        // A loop of arithmetic alone (the robots' square roots and divisions overlap); the
        // system writes the results.
        commands.clear();
        let robots = positions.iter().zip(bodies.iter()).zip(internal.iter()).zip(own_aims.iter());
        commands.extend(robots.map(|(((p, &(radius, max_speed)), f_int), own)| {
            // A robot on a way of its own follows it, the swarm's hold at the goal included
            // (it is not where its swarm is).
            let f_goal = match own {
                Some((own_aim, own_beyond)) => {
                    model::goal_force_along(p, own_aim, own_beyond + beyond, &controllers.goal)
                }
                None => held
                    .unwrap_or_else(|| model::goal_force_along(p, &aim, beyond, &controllers.goal)),
            };
            let f_obs = match near.is_empty() {
                true => Vector2::zeros(),
                false => obstacle_force_on(
                    to_vec2(*p),
                    radius,
                    f_goal.try_normalize(0.0).unwrap_or_else(Vector2::zeros),
                    &controllers.obstacle,
                    near,
                    shared.statics,
                ),
            };
            let v = model::commanded_velocity(f_int, &f_goal, &avoidance, &f_obs, max_speed);
            [f_goal, f_obs, v]
        }));
    }
}

/// The actuator's force from the commanded velocity (`docs/MODEL.md` §4), once per control
/// step, into [`RobotForces::applied`] ([`apply_actuation`] hands it to Rapier).
///
/// `Tracking`: `F = clamp(m · (v_cmd − v) / τ, max_force)`, with `τ` no shorter than the
/// control step (a shorter one would overshoot in one explicit step). `Direct { gain }`:
/// `F = gain · v_cmd`. `Velocity` (also under ORCA unless its settings say otherwise, see
/// [`SwarmController::actuation`]): no force; the body's velocity is set. A non-finite force
/// is replaced by zero and counted in [`NonFiniteForces`].
pub(crate) fn actuate(
    actuation: Res<Actuation>,
    controller: Res<SwarmController>,
    timestep: Res<TimestepMode>,
    substeps: Res<PhysicsSubsteps>,
    mut robots: Query<(&Robot, &mut RobotForces, &Velocity)>,
    mut non_finite: ResMut<NonFiniteForces>,
) {
    // The force is held for the whole control step.
    let dt = super::control_dt(&timestep, *substeps);
    let actuation = controller.actuation(*actuation);
    for (robot, mut forces, velocity) in &mut robots {
        let force = match actuation {
            Actuation::Tracking => {
                let tau = robot.response_time.max(dt);
                let f = robot.mass * (forces.commanded - velocity.linear) / tau;
                f.clamp_length_max(robot.max_force.max(0.0))
            }
            Actuation::Direct { gain } => gain * forces.commanded,
            Actuation::Velocity => Vec2::ZERO,
        };
        let force = if force.is_finite() {
            force
        } else {
            non_finite.zeroed += 1;
            Vec2::ZERO
        };
        forces.applied = force;
    }
}

/// Hands the actuator to Rapier before every physics step: the held force as an impulse of
/// `F · dt` added to the robot's [`ExternalImpulse`] (the same velocity change a force gives
/// over the step, and it leaves [`ExternalForce`] to the app: a game's own forces on a robot
/// add up with the plugin's), or, under [`Actuation::Velocity`], the commanded velocity set on
/// the body (dynamic or kinematic).
pub(crate) fn apply_actuation(
    actuation: Res<Actuation>,
    controller: Res<SwarmController>,
    timestep: Res<TimestepMode>,
    mut robots: Query<(&RobotForces, &mut ExternalImpulse, &mut Velocity), With<Robot>>,
) {
    let dt = super::step_dt(&timestep);
    let actuation = controller.actuation(*actuation);
    for (forces, mut impulse, mut velocity) in &mut robots {
        match actuation {
            Actuation::Velocity => {
                if velocity.linear != forces.commanded && forces.commanded.is_finite() {
                    velocity.linear = forces.commanded;
                }
            }
            _ => {
                if forces.applied != Vec2::ZERO {
                    impulse.impulse += forces.applied * dt;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bevy_rapier2d::parry::math::Pose;
    use proptest::prelude::*;

    fn shape(mins: Vec2, maxs: Vec2) -> StaticShape {
        let pose = Pose::translation(0.0, 0.0);
        StaticShape { entity: Entity::PLACEHOLDER, pose, mins, maxs, wall: true }
    }

    proptest! {
        /// Where a swarm may not feel a shape, no robot of it does: each robot's own box test
        /// (`obstacle_force_on`'s) skips it too, whatever the rounding.
        #[test]
        fn a_shape_a_swarm_may_not_feel_no_robot_feels(
            robots in prop::collection::vec(
                ((-1e4f32..1e4, -1e4f32..1e4), 0.0f32..20.0), 1..12),
            // The wall's near corner beyond the box's far corner by about reach + radius.
            off in (-0.5f32..0.5, -1e3f32..1e3),
            size in (0.0f32..500.0, 0.0f32..500.0),
            reach in 0.0f32..300.0,
        ) {
            let mut swarm = Reach::default();
            for &((x, y), r) in &robots {
                swarm.add(Vec2::new(x, y), r);
            }
            let mins = Vec2::new(swarm.hi.x + reach + swarm.radius + off.0, swarm.lo.y + off.1);
            let wall = shape(mins, mins + Vec2::from(size));
            if !swarm.may_feel(&wall, reach) {
                for &((x, y), r) in &robots {
                    prop_assert!(wall.box_distance(Vec2::new(x, y)) - r >= reach);
                }
            }
        }
    }

    #[test]
    fn a_swarm_feels_a_shape_within_reach_of_its_box_and_largest_robot() {
        let mut swarm = Reach::default();
        swarm.add(Vec2::new(0.0, 0.0), 2.0);
        swarm.add(Vec2::new(10.0, 0.0), 5.0);
        // A wall whose box begins 30 beyond the swarm's box: felt by a robot of radius 5
        // within a reach above 25, not at 25 (where the robot's own test skips it).
        let wall = shape(Vec2::new(40.0, -100.0), Vec2::new(50.0, 100.0));
        assert!(swarm.may_feel(&wall, 25.5));
        assert!(!swarm.may_feel(&wall, 25.0));
        assert!(!swarm.may_feel(&wall, 10.0));
        // Beyond the box's other side, across its width and diagonally.
        assert!(swarm.may_feel(&shape(Vec2::new(-30.0, 0.0), Vec2::new(-29.0, 1.0)), 25.5));
        assert!(!swarm.may_feel(&shape(Vec2::new(-30.0, 0.0), Vec2::new(-29.0, 1.0)), 24.0));
        let corner = shape(Vec2::new(13.0, 4.0), Vec2::new(20.0, 20.0));
        assert!(swarm.may_feel(&corner, 0.1) && !swarm.may_feel(&corner, 0.0));
        // A NaN radius or reach keeps every shape; non-finite positions are left out.
        let mut odd = swarm;
        odd.add(Vec2::new(0.0, 0.0), f32::NAN);
        assert!(odd.may_feel(&wall, 1.0));
        assert!(swarm.may_feel(&wall, f32::NAN));
        let mut lost = Reach::default();
        lost.add(Vec2::new(f32::NAN, 0.0), 1.0);
        lost.add(Vec2::new(f32::INFINITY, 0.0), 1.0);
        assert!(!lost.may_feel(&wall, 1e9));
    }
}
