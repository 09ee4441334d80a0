//! The swarm systems that run before the physics step: geometry, forces, actuation.

use bevy::prelude::*;
use bevy::tasks::ComputeTaskPool;
use bevy_rapier2d::prelude::*;
use nalgebra::Vector2;

use super::contacts::StaticQuery;
use super::obstacles::{StaticShape, collect_statics, obstacle_force_on};
use super::{
    Actuation, FormationTemplate, MemberOf, PhysicsSubsteps, Robot, RobotForces, Swarm, SwarmClock,
    SwarmController, SwarmMembers, SwarmState, Waypoints,
};
use crate::model::{self, AvoidanceController, SwarmDisc};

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

/// Reused buffers, so the per-step systems allocate nothing once warm.
#[derive(Default)]
pub(crate) struct Scratch {
    positions: Vec<Vector2<f32>>,
    /// Per swarm (in `swarms` order): robot positions and internal forces.
    swarm_positions: Vec<Vec<Vector2<f32>>>,
    swarm_internal: Vec<Vec<Vector2<f32>>>,
    /// Per swarm: its formation's template points (empty without one).
    swarm_templates: Vec<Vec<Vector2<f32>>>,
    swarms: Vec<Entity>,
    discs: Vec<SwarmDisc<2>>,
    avoidance: Vec<Vector2<f32>>,
    statics: Vec<StaticShape>,
}

/// Below this many internal-force pairs in all, the swarms are computed on the calling
/// thread (the task pool's hand-off costs more than it saves).
const PARALLEL_PAIRS: usize = 100_000;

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
    mut scratch: Local<Scratch>,
) {
    for (entity, swarm, members, mut state, waypoints) in &mut swarms {
        scratch.positions.clear();
        let mut robot_radius = 0.0f32;
        let mut velocity = Vec2::ZERO;
        for &robot in members.map_or(&[][..], SwarmMembers::robots) {
            if let Ok((transform, r, v)) = robots.get(robot) {
                scratch.positions.push(to_na(transform.translation.truncate()));
                robot_radius = robot_radius.max(r.radius);
                velocity += v.map_or(Vec2::ZERO, |v| v.linear);
            }
        }
        let disc = SwarmDisc::new(&scratch.positions, robot_radius);
        state.robots = scratch.positions.len();
        state.velocity = velocity / scratch.positions.len().max(1) as f32;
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
pub(crate) fn compute_forces(
    mut swarms: Query<(Entity, &Swarm, Option<&SwarmMembers>, &mut SwarmState)>,
    mut robots: Query<(&Transform, &Robot, &mut RobotForces)>,
    formations: Query<&FormationTemplate>,
    statics: StaticQuery,
    controller: Res<SwarmController>,
    mut scratch: Local<Scratch>,
) {
    let scratch = &mut *scratch;
    let (formation, fuzzy_avoidance) = match *controller {
        SwarmController::Fuzzy => (true, true),
        SwarmController::Orca(_) => (true, false),
        SwarmController::GoalOnly => (false, false),
    };
    scratch.swarms.clear();
    scratch.swarms.extend(swarms.iter().filter(|(_, _, _, s)| s.robots > 0).map(|(e, ..)| e));
    scratch.swarms.sort_unstable();
    scratch.discs.clear();
    let mut controllers: Vec<&AvoidanceController> = Vec::with_capacity(scratch.swarms.len());
    for &entity in &scratch.swarms {
        let (_, swarm, _, state) = swarms.get(entity).expect("listed above");
        scratch.discs.push(SwarmDisc {
            centroid: to_na(state.centroid),
            radius: state.radius,
            robot_radius: state.robot_radius,
            velocity: to_na(state.velocity),
        });
        controllers.push(&swarm.controllers.avoidance);
    }
    scratch.avoidance.clear();
    scratch.avoidance.resize(scratch.swarms.len(), Vector2::zeros());
    if fuzzy_avoidance {
        model::avoidance_forces(&scratch.discs, &controllers, &mut scratch.avoidance);
        collect_statics(&statics, &mut scratch.statics);
    } else {
        scratch.statics.clear();
    }
    drop(controllers);

    // Internal forces (eq. 4-7): each swarm on its own, the large ones spread over the
    // compute task pool. Each swarm's sum runs in a fixed order on one thread, so the result
    // does not depend on how many threads there are.
    let count = scratch.swarms.len();
    scratch.swarm_positions.resize_with(count, Vec::new);
    scratch.swarm_internal.resize_with(count, Vec::new);
    scratch.swarm_templates.resize_with(count, Vec::new);
    let mut pairs = 0usize;
    for (k, &entity) in scratch.swarms.iter().enumerate() {
        let (_, _, members, _) = swarms.get(entity).expect("listed above");
        let positions = &mut scratch.swarm_positions[k];
        positions.clear();
        positions.extend(
            members
                .map_or(&[][..], SwarmMembers::robots)
                .iter()
                .filter_map(|&r| robots.get(r).ok())
                .map(|(t, ..)| to_na(t.translation.truncate())),
        );
        scratch.swarm_internal[k].clear();
        scratch.swarm_internal[k].resize(positions.len(), Vector2::zeros());
        // A formation's template, while the swarm has one robot per point (else empty).
        let template = &mut scratch.swarm_templates[k];
        template.clear();
        if let Some(t) = formations.get(entity).ok().filter(|t| t.0.len() == positions.len()) {
            template.extend(t.0.iter().map(|&p| to_na(p)));
        }
        pairs += positions.len() * positions.len().saturating_sub(1) / 2;
    }
    if formation {
        let jobs = scratch
            .swarms
            .iter()
            .zip(&scratch.swarm_positions)
            .zip(&scratch.swarm_templates)
            .zip(&mut scratch.swarm_internal);
        let controller_of =
            |e: Entity| &swarms.get(e).expect("listed above").1.controllers.internal;
        match ComputeTaskPool::try_get().filter(|p| p.thread_num() > 1 && pairs >= PARALLEL_PAIRS) {
            Some(pool) => {
                pool.scope(|scope| {
                    for (((&entity, positions), template), out) in jobs {
                        let controller = controller_of(entity);
                        scope.spawn(async move { internal(positions, template, controller, out) });
                    }
                });
            }
            None => {
                for (((&entity, positions), template), out) in jobs {
                    internal(positions, template, controller_of(entity), out);
                }
            }
        }
    }

    for (k, &entity) in scratch.swarms.iter().enumerate() {
        let (_, swarm, members, state) = swarms.get(entity).expect("listed above");
        let Some(members) = members else { continue };
        let avoidance = scratch.avoidance[k];
        let (aim, beyond) = (to_na(state.aim), state.beyond);
        let held = state.arrived_at.map(|_| {
            model::goal_force(&to_na(state.centroid), &to_na(swarm.goal), &swarm.controllers.goal)
        });
        let mut i = 0;
        for &robot in members.robots() {
            let Ok((transform, r, mut forces)) = robots.get_mut(robot) else { continue };
            let p = to_na(transform.translation.truncate());
            let f_goal = held.unwrap_or_else(|| {
                model::goal_force_along(&p, &aim, beyond, &swarm.controllers.goal)
            });
            let f_int = scratch.swarm_internal[k][i];
            let heading = f_goal.try_normalize(0.0).unwrap_or_else(Vector2::zeros);
            let f_obs = match scratch.statics.is_empty() {
                true => Vector2::zeros(),
                false => obstacle_force_on(
                    transform.translation.truncate(),
                    r.radius,
                    heading,
                    &swarm.controllers.obstacle,
                    &scratch.statics,
                    &statics,
                ),
            };
            let v = model::commanded_velocity(&f_int, &f_goal, &avoidance, &f_obs, r.max_speed);
            forces.internal = to_vec2(f_int);
            forces.goal = to_vec2(f_goal);
            forces.swarm = to_vec2(avoidance);
            forces.obstacle = to_vec2(f_obs);
            forces.commanded = to_vec2(v);
            i += 1;
        }
    }
    for (&entity, &avoidance) in scratch.swarms.iter().zip(&scratch.avoidance) {
        if let Ok((.., mut state)) = swarms.get_mut(entity) {
            state.avoidance = to_vec2(avoidance);
        }
    }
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
