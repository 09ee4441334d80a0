//! The `Forces` set: the fuzzy forces and the commanded velocity of every robot (eq. 3–18).

use crate::dim::{DIM, NaVect, to_na, to_vect};
use bevy::prelude::*;
use bevy::tasks::ComputeTaskPool;

use super::contacts::StaticQuery;
use super::geometry::{GatheredRobots, GatheredSwarms};
use super::near_pairs::{Item, NearPairs};
use super::noise::{Noise, Stream};
use super::obstacles::{StaticShape, collect_statics, obstacle_force_on};
use super::steering::Steerings;
use super::{
    FormationTemplate, RobotForces, RobotRoute, Sensing, Steering, Swarm, SwarmClock, SwarmState,
    SwarmSystems,
};
use crate::model::{self, AvoidanceReach, SwarmDisc};

/// Reused buffers, so the per-step systems allocate nothing once warm.
#[derive(Default)]
pub(crate) struct Scratch {
    /// The gathered swarms that have robots and still exist (their indices, in entity order).
    live: Vec<usize>,
    discs: Vec<SwarmDisc<DIM>>,
    /// Each disc's swarm and its robot count (as `discs`).
    owners: Vec<(Entity, usize)>,
    avoidance: Vec<NaVect>,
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
    template: Vec<NaVect>,
    /// Each robot's internal force.
    internal: Vec<NaVect>,
    /// Each robot's goal force, obstacle force and commanded velocity, computed before any
    /// is written.
    commands: Vec<[NaVect; 3]>,
    /// The static colliders some robot of the swarm may feel (a subset of the statics, in
    /// their order).
    near: Vec<StaticShape>,
    /// Each robot's own aim and the length of its way from there to the swarm's aim, where
    /// it has a way of its own ([`RobotRoute`]).
    own_aims: Vec<Option<(NaVect, f32)>>,
    /// The terms the swarm's steering computes this step.
    terms: Terms,
}

/// Below this much work in all, counted in internal-force pairs, the swarms are computed on
/// the calling thread (the task pool's hand-off costs more than it saves).
pub(crate) const PARALLEL_PAIRS: usize = 100_000;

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
/// result does not depend on how many threads there are. Each swarm computes the terms its
/// own steering asks for ([`SwarmSteering`](super::SwarmSteering), else [`Steering`]).
#[allow(clippy::too_many_arguments)]
pub(crate) fn compute_forces(
    mut swarms: Query<(&Swarm, &mut SwarmState)>,
    mut robots: Query<&mut RobotForces>,
    own_routes: Query<&RobotRoute>,
    formations: Query<&FormationTemplate>,
    statics: StaticQuery,
    steerings: Steerings,
    gathered: Res<GatheredSwarms>,
    noise: Res<Noise>,
    sensing: Res<Sensing>,
    clock: Res<SwarmClock>,
    mut scratch: Local<Scratch>,
) {
    let Scratch { live, discs, owners, avoidance, statics: shapes, per_swarm, reaches, near } =
        &mut *scratch;
    // Whether any swarm avoids the others (and the static colliders) with the fuzzy forces.
    let fuzzy = steerings.any(|s| Terms::of(s).avoidance);
    // The swarms with robots, as the geometry set gathered them this step (in entity order),
    // that still exist (an observer of `SwarmArrived` may have despawned one since).
    let this_step = gathered.this_step();
    live.clear();
    live.extend((0..this_step.len()).filter(|&k| {
        let (entity, robots_now) = &this_step[k];
        !robots_now.positions.is_empty() && swarms.contains(*entity)
    }));
    let live_swarms = || live.iter().map(|&k| (this_step[k].0, &this_step[k].1));
    // Each live swarm's components, looked up once (as `discs`).
    let looked_up: Vec<(&Swarm, &SwarmState)> =
        live_swarms().map(|(entity, _)| swarms.get(entity).expect("a live swarm")).collect();
    discs.clear();
    discs.extend(looked_up.iter().map(|&(_, state)| SwarmDisc {
        centroid: to_na(state.centroid),
        radius: state.radius,
        robot_radius: state.robot_radius,
        velocity: to_na(state.velocity),
    }));
    owners.clear();
    owners.extend(live_swarms().map(|(entity, robots)| (entity, robots.positions.len())));
    let count = discs.len();
    avoidance.clear();
    avoidance.resize(count, NaVect::zeros());
    shapes.clear();
    if fuzzy {
        collect_statics(&statics, shapes);
    }
    // The pairs of swarms whose avoidance force may not be zero: every other pair adds `+0`
    // to the sums (eq. 18), so the sums over these alone keep every bit.
    reaches.clear();
    match fuzzy {
        true => {
            let controller = |k: usize| &looked_up[k].0.controllers.avoidance;
            let widest = AvoidanceReach::widest((0..count).map(controller));
            // Perceived discs stray from the true ones: six σ of the centroid, and of the
            // velocity through the closing-speed term, on each axis of both swarms.
            let stray = match noise.perceives() {
                true => {
                    6.0 * noise.position.max(0.0) * (DIM as f32).sqrt()
                        + widest.weight() * 24.0 * noise.velocity.max(0.0)
                }
                false => 0.0,
            };
            let item = |(d, c): (&SwarmDisc<DIM>, &model::AvoidanceController)| Item {
                centre: to_vect(d.centroid),
                reach: widest.reach(d, c) + stray,
                motion: to_vect(d.velocity),
            };
            reaches.extend(discs.iter().zip((0..count).map(controller)).map(item));
            near.find(reaches, widest.weight(), |a, b| {
                if stray > 0.0 {
                    // The exact test reads the true discs; each swarm sees perceived ones.
                    return [true, true];
                }
                let (da, db) = (&discs[a], &discs[b]);
                [
                    !model::surely_beyond_safe_distance(da, db, controller(a)),
                    !model::surely_beyond_safe_distance(db, da, controller(b)),
                ]
            });
        }
        false => near.clear(count),
    }

    per_swarm.resize_with(count, SwarmWork::default);
    let mut pairs = 0usize;
    for ((entity, robots_now), work) in live_swarms().zip(per_swarm.iter_mut()) {
        let n = robots_now.positions.len();
        work.terms = Terms::of(&steerings.of(Some(entity)));
        work.internal.clear();
        work.internal.resize(n, NaVect::zeros());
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

    let perceived =
        noise.perceives().then_some(Perceived { noise: *noise, step: clock.step, owners });
    let shared = &Shared { discs, near, shapes, statics: &statics, perceived, sensing: *sensing };
    let jobs = live_swarms().zip(&looked_up).zip(per_swarm.iter_mut()).zip(avoidance.iter_mut());
    let jobs =
        jobs.enumerate().map(|(index, ((((_, robots), &(swarm, state)), work), avoidance))| {
            SwarmJob { swarm, state, index, avoidance, robots, work }
        });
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
                    scope.spawn(async move { run.into_iter().for_each(|j| j.run(shared)) });
                }
            });
        }
        None => jobs.for_each(|job| job.run(shared)),
    }

    let computed_swarms = live_swarms().zip(per_swarm.iter()).zip(avoidance.iter());
    for (((entity, robots_now), work), &avoidance) in computed_swarms {
        // The robots as gathered, with what was computed for each.
        let computed = work.commands.iter().zip(&work.internal);
        for (&robot, (&[f_goal, f_obs, v], f_int)) in robots_now.entities.iter().zip(computed) {
            let Ok(mut forces) = robots.get_mut(robot) else { continue };
            forces.internal = to_vect(*f_int);
            forces.goal = to_vect(f_goal);
            forces.swarm = to_vect(avoidance);
            forces.obstacle = to_vect(f_obs);
            forces.commanded = to_vect(v);
        }
        if let Ok((_, mut state)) = swarms.get_mut(entity) {
            state.avoidance = to_vect(avoidance);
        }
    }
}

/// Which terms a swarm's steering computes (the goal force always).
#[derive(Clone, Copy, Default)]
struct Terms {
    /// The internal force (eq. 4–7).
    internal: bool,
    /// The swarm avoidance force (eq. 13–18) and the obstacle force.
    avoidance: bool,
}

impl Terms {
    fn of(steering: &Steering) -> Self {
        match steering {
            Steering::Fuzzy => Terms { internal: true, avoidance: true },
            Steering::Orca(_) => Terms { internal: true, avoidance: false },
            Steering::GoalOnly => Terms { internal: false, avoidance: false },
        }
    }
}

/// What every swarm's job reads: every swarm's disc (in `compute_forces`' order), the pairs
/// of them whose avoidance may not be zero, and the static colliders.
struct Shared<'a, 'w, 's> {
    discs: &'a [SwarmDisc<DIM>],
    near: &'a NearPairs,
    shapes: &'a [StaticShape],
    statics: &'a StaticQuery<'w, 's>,
    /// How swarms perceive each other, where [`Noise`] gives them errors.
    perceived: Option<Perceived<'a>>,
    /// How far robots sense.
    sensing: Sensing,
}

/// The draws of [`Noise`]'s perception errors this step.
struct Perceived<'a> {
    noise: Noise,
    step: u64,
    /// Each disc's swarm and robot count.
    owners: &'a [(Entity, usize)],
}

impl Perceived<'_> {
    /// Disc `j` as swarm `i` perceives it: its centroid and velocity off by `σ / √n` on each
    /// axis ([`Noise`]).
    fn seen(&self, i: usize, j: usize, disc: &SwarmDisc<DIM>) -> SwarmDisc<DIM> {
        let ((me, _), (them, n)) = (self.owners[i], self.owners[j]);
        let scale = 1.0 / (n.max(1) as f32).sqrt();
        let draw = |stream, sigma: f32| match sigma > 0.0 {
            true => to_na(self.noise.normal(stream, self.step, me, them) * sigma * scale),
            false => NaVect::zeros(),
        };
        SwarmDisc {
            centroid: disc.centroid + draw(Stream::Position, self.noise.position),
            velocity: disc.velocity + draw(Stream::Velocity, self.noise.velocity),
            ..*disc
        }
    }
}

/// One swarm's internal force: shaped by its formation's `template` (one point a robot), with
/// the single desired distance where the template is empty, over the swarm-mates each robot
/// senses (`range`).
fn internal(
    positions: &[NaVect],
    template: &[NaVect],
    controller: &crate::model::InternalController,
    range: f32,
    out: &mut [NaVect],
) {
    if range < f32::INFINITY {
        model::internal_forces_within(positions, template, controller, range, out);
    } else if template.is_empty() {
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
    avoidance: &'a mut NaVect,
    robots: &'a GatheredRobots,
    work: &'a mut SwarmWork,
}

impl SwarmJob<'_> {
    /// The swarm's avoidance force, its internal force (each where its steering asks), then
    /// every robot's goal force, obstacle force (against the static colliders within the
    /// swarm's reach) and commanded velocity, in robot order.
    fn run(self, shared: &Shared) {
        let SwarmJob { swarm, state, index, avoidance, robots, work } = self;
        let GatheredRobots { positions, bodies, reach, .. } = robots;
        let SwarmWork { template, internal, commands, near, own_aims, terms } = work;
        let controllers = &swarm.controllers;
        if terms.avoidance {
            // The swarms this one senses: their covering discs within its range.
            let range = shared.sensing.swarm_range;
            let me = &shared.discs[index];
            let others = shared.near.of(index).iter().map(|&j| j as usize).filter(|&j| {
                range == f32::INFINITY || {
                    let d = &shared.discs[j];
                    let reach = me.radius + me.robot_radius + d.radius + d.robot_radius;
                    (me.centroid - d.centroid).norm() - reach <= range
                }
            });
            let c = &controllers.avoidance;
            *avoidance = match &shared.perceived {
                None => model::avoidance_force_sum_among(index, shared.discs, others, c),
                Some(p) => {
                    model::avoidance_force_sum_seen(index, shared.discs, others, c, |j, d| {
                        p.seen(index, j, d)
                    })
                }
            };
        }
        let avoidance = *avoidance;
        if terms.internal {
            let range = shared.sensing.robot_range;
            self::internal(positions, template, &controllers.internal, range, internal);
        }
        let (aim, beyond) = (to_na(state.aim), state.beyond);
        let held = state.arrived_at.filter(|_| controllers.goal.hold_at_goal).map(|_| {
            model::goal_force(&to_na(state.centroid), &to_na(swarm.goal), &controllers.goal)
        });
        // Only the static colliders some robot of the swarm may feel: most swarms are far
        // from every wall, and their robots then skip the obstacle force and its heading.
        let (safe, lookahead) =
            (controllers.obstacle.safe_distance, controllers.obstacle.lookahead);
        near.clear();
        if terms.avoidance {
            let felt = |s: &&StaticShape| reach.may_feel(s, safe + s.ahead(lookahead));
            near.extend(shared.shapes.iter().filter(felt).cloned());
        }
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
                true => NaVect::zeros(),
                false => obstacle_force_on(
                    (to_vect(*p), radius),
                    f_goal.try_normalize(0.0).unwrap_or_else(NaVect::zeros),
                    &controllers.obstacle,
                    (near, shared.sensing.obstacle_range),
                    shared.statics,
                ),
            };
            let v = model::commanded_velocity(f_int, &f_goal, &avoidance, &f_obs, max_speed);
            [f_goal, f_obs, v]
        }));
    }
}

schedule_plugin!(
    /// The fuzzy forces and every robot's commanded velocity (eq. 3–18): the `Forces` set.
    SwarmForcesPlugin
);

impl Plugin for SwarmForcesPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<Steering>()
            .init_resource::<Noise>()
            .register_type::<Noise>()
            .init_resource::<Sensing>()
            .register_type::<Sensing>()
            .register_type::<super::SwarmSteering>()
            .init_resource::<GatheredSwarms>()
            .add_systems(self.schedule, compute_forces.in_set(SwarmSystems::Forces));
    }
}
