//! The `Actuate` set: the actuator's force from the commanded velocity, once per control
//! step, and that force handed to Rapier before every physics step.

use crate::dim::Vect;
use crate::dim::rapier::prelude::*;
use bevy::prelude::*;

use bevy::ecs::intern::Interned;
use bevy::ecs::schedule::ScheduleLabel;

use super::steering::Steerings;
use super::{MemberOf, PhysicsSubsteps, Robot, RobotForces, Steering, SwarmSystems};

/// How the commanded velocity moves the rigid body (`docs/MODEL.md` §4). The plugin's force
/// goes to Rapier as an impulse of `F · dt` each physics step ([`ExternalImpulse`], added to
/// whatever the app put there), never through [`ExternalForce`], which stays the app's: a
/// game's wind or knockback on a robot adds up with the steering.
#[derive(Resource, Reflect, Debug, Clone, Copy, Default, PartialEq)]
#[reflect(Resource, Default)]
#[cfg_attr(feature = "serialize", derive(serde::Serialize, serde::Deserialize))]
pub enum Actuation {
    /// `F = clamp(m · (v_cmd − v) / τ, max_force)`: the body follows the commanded velocity
    /// with time constant `τ` and a real force limit (a departure from eq. 2's `v = f`, which
    /// is [`Actuation::Velocity`]).
    #[default]
    Tracking,
    /// `F = gain · v_cmd`, against the robot's linear damping (with
    /// `linear_damping = gain / mass` the body settles at `v_cmd`).
    Direct {
        /// Force per unit of commanded velocity.
        gain: f32,
    },
    /// The commanded velocity is set on the body before every physics step: for kinematic
    /// bodies (`RigidBody::KinematicVelocityBased`) and character-like robots, and for
    /// controllers that assume the chosen velocity is taken at once (ORCA).
    Velocity,
}

/// Whether robots at rest may fall asleep (Rapier's sleeping: a sleeping body is not
/// simulated until something wakes it). Off by default, because it changes results: a
/// sleeping robot stays where it settled instead of being nudged about by its swarm's forces.
///
/// With `allowed`, every robot gets Rapier's default [`Sleeping`] thresholds (without, its
/// thresholds are negative and it never sleeps). The actuator pushes every robot with an
/// impulse, which would keep it awake, so the plugin puts robots to sleep itself: a robot of an
/// arrived swarm whose velocity and commanded velocity have both stayed within its rest speed
/// (`rest_fraction` of its `max_speed`) for Rapier's time until sleep (2 s) is put to sleep,
/// and the actuator then leaves it alone while its commanded velocity stays within the rest
/// speed. It wakes when its swarm is sent on or a force grows (the commanded velocity leaves
/// the rest speed), or when a body touches it (Rapier wakes what it touches). How long each
/// robot has been at rest is its [`RobotRest`].
///
/// The rest speed is the plugin's, not Rapier's threshold (`0.05 × length_unit`): a held
/// formation settles on its goal at a few hundredths of its top speed, and would never sleep.
#[derive(Resource, Reflect, Debug, Clone, Copy, PartialEq)]
#[reflect(Resource, Default)]
#[cfg_attr(feature = "serialize", derive(serde::Serialize, serde::Deserialize))]
pub struct RobotSleep {
    /// Robots may sleep (default `false`).
    pub allowed: bool,
    /// A robot is at rest below this fraction of its [`Robot::max_speed`] (default `0.02`).
    pub rest_fraction: f32,
}

impl Default for RobotSleep {
    fn default() -> Self {
        Self { allowed: false, rest_fraction: 0.02 }
    }
}

/// How long a robot has been at rest ([`RobotSleep`]; every robot has one, which stays 0
/// while robots may not sleep).
#[derive(Component, Reflect, Debug, Clone, Copy, Default, PartialEq)]
#[reflect(Component, Default)]
pub struct RobotRest {
    /// Seconds of the robot's arrived swarm with the robot's velocity and commanded velocity
    /// within its sleeping threshold (0 while it sleeps).
    pub seconds: f32,
}

/// Gives robots Rapier's sleeping thresholds when [`RobotSleep::allowed`] (and takes them
/// back, waking every robot, when it is not): for robots that joined, or for every robot when
/// the setting changed.
pub(crate) fn set_robot_sleep(
    sleep: Res<RobotSleep>,
    mut robots: Query<(Ref<Robot>, &mut Sleeping)>,
    added: Query<(), Added<Robot>>,
) {
    let (thresholds, all) = match sleep.allowed {
        true => (Sleeping::default(), sleep.is_changed()),
        false => (Sleeping::disabled(), sleep.is_changed() && !sleep.is_added()),
    };
    // Most steps the setting is as it was and no robot joined: nothing to do.
    if !all && added.is_empty() {
        return;
    }
    for (robot, mut sleeping) in &mut robots {
        if !(all || robot.is_added()) {
            continue;
        }
        let wanted = Sleeping { sleeping: sleeping.sleeping && sleep.allowed, ..thresholds };
        sleeping.set_if_neq(wanted);
    }
}

/// Puts to sleep each robot ([`RobotSleep`]) of an arrived swarm that has been at rest for
/// Rapier's time until sleep: its velocity and commanded velocity within its rest speed
/// (after the actuator's force is computed, before it is applied).
pub(crate) fn put_resting_robots_to_sleep(
    sleep: Res<RobotSleep>,
    timestep: Res<TimestepMode>,
    substeps: Res<PhysicsSubsteps>,
    mut robots: Query<(
        &Robot,
        &RobotForces,
        &mut Velocity,
        &MemberOf,
        &mut Sleeping,
        &mut RobotRest,
    )>,
    swarms: Query<&super::SwarmState>,
) {
    if !sleep.allowed {
        return;
    }
    let dt = super::control_dt(&timestep, *substeps);
    let until =
        crate::dim::rapier::rapier::dynamics::RigidBodyActivation::default_time_until_sleep();
    for (robot, forces, mut velocity, member, mut sleeping, mut rest) in &mut robots {
        let limit = sleep.rest_speed(robot);
        let arrived = swarms.get(member.0).is_ok_and(|s| s.arrived_at.is_some());
        let still = forces.commanded.length() <= limit && velocity.linear.length() <= limit;
        if sleeping.sleeping || !(arrived && still) {
            rest.seconds = 0.0;
            continue;
        }
        rest.seconds += dt;
        if rest.seconds >= until {
            // Rapier stops a body it puts to sleep; the velocity it is handed after that must
            // be the same, or it wakes the body again.
            sleeping.sleeping = true;
            velocity.linear = Vect::ZERO;
            rest.seconds = 0.0;
        }
    }
}

impl RobotSleep {
    /// The speed below which `robot` is at rest (none for a robot with no top speed: it never
    /// sleeps).
    fn rest_speed(&self, robot: &Robot) -> f32 {
        match robot.max_speed.is_finite() {
            true => self.rest_fraction.max(0.0) * robot.max_speed,
            false => 0.0,
        }
    }

    /// Whether the actuator leaves a robot alone this step: it sleeps, and its commanded
    /// velocity is within its rest speed.
    fn lets_sleep(&self, robot: &Robot, sleeping: Option<&Sleeping>, commanded: Vect) -> bool {
        let asleep = self.allowed && sleeping.is_some_and(|s| s.sleeping);
        asleep && commanded.length() <= self.rest_speed(robot)
    }
}

/// Counts robots whose computed force was not finite (and was replaced by zero).
#[derive(Resource, Reflect, Debug, Clone, Copy, Default, PartialEq, Eq)]
#[reflect(Resource)]
#[cfg_attr(feature = "serialize", derive(serde::Serialize, serde::Deserialize))]
pub struct NonFiniteForces {
    /// How many times a robot's force was zeroed because it was NaN or infinite.
    pub zeroed: u64,
}

/// The actuator's force from the commanded velocity (`docs/MODEL.md` §4), once per control
/// step, into [`RobotForces::applied`] ([`apply_actuator_forces`] hands it to Rapier). With
/// [`Noise::actuation`](super::Noise::actuation) the commanded velocity first takes its error:
/// [`RobotForces::commanded`] is then what the actuator was told.
///
/// `Tracking`: `F = clamp(m · (v_cmd − v) / τ, max_force)`, with `τ` no shorter than the
/// control step (a shorter one would overshoot in one explicit step). `Direct { gain }`:
/// `F = gain · v_cmd`. `Velocity` (also for robots ORCA steers unless its settings say
/// otherwise, see [`Steering::actuation`]): no force; the body's velocity is set. A non-finite force
/// is replaced by zero and counted in [`NonFiniteForces`].
#[allow(clippy::too_many_arguments)]
pub(crate) fn compute_actuator_forces(
    actuation: Res<Actuation>,
    steerings: Steerings,
    timestep: Res<TimestepMode>,
    substeps: Res<PhysicsSubsteps>,
    noise: Res<super::Noise>,
    clock: Res<super::SwarmClock>,
    mut robots: Query<(Entity, &Robot, &mut RobotForces, &Velocity, Option<&MemberOf>)>,
    mut non_finite: ResMut<NonFiniteForces>,
) {
    // The force is held for the whole control step.
    let dt = super::control_dt(&timestep, *substeps);
    let uniform = uniform_actuation(&steerings, *actuation);
    for (entity, robot, mut forces, velocity, member) in &mut robots {
        if noise.actuation > 0.0 {
            // What the actuator delivers is off the command ([`Noise::actuation`]).
            let draw = noise.normal(super::noise::Stream::Actuation, clock.step, entity, entity);
            forces.commanded += draw * noise.actuation;
        }
        let force = match uniform.unwrap_or_else(|| actuation_of(&steerings, *actuation, member)) {
            Actuation::Tracking => {
                let tau = robot.response_time.max(dt);
                let f = robot.mass * (forces.commanded - velocity.linear) / tau;
                f.clamp_length_max(robot.max_force.max(0.0))
            }
            Actuation::Direct { gain } => gain * forces.commanded,
            Actuation::Velocity => Vect::ZERO,
        };
        let force = if force.is_finite() {
            force
        } else {
            non_finite.zeroed += 1;
            Vect::ZERO
        };
        forces.applied = force;
    }
}

/// What [`apply_actuator_forces`] reads and writes of a robot.
type ActuatedRobot = (
    &'static Robot,
    &'static RobotForces,
    &'static mut ExternalImpulse,
    &'static mut Velocity,
    Option<&'static MemberOf>,
    Option<&'static Sleeping>,
);

/// Hands the actuator to Rapier before every physics step: the held force as an impulse of
/// `F · dt` added to the robot's [`ExternalImpulse`] (the same velocity change a force gives
/// over the step, and it leaves [`ExternalForce`] to the app: a game's own forces on a robot
/// add up with the plugin's), or, under [`Actuation::Velocity`], the commanded velocity set on
/// the body (dynamic or kinematic). A robot asleep is left alone while its commanded velocity
/// is within its rest speed ([`RobotSleep`]).
pub(crate) fn apply_actuator_forces(
    actuation: Res<Actuation>,
    steerings: Steerings,
    timestep: Res<TimestepMode>,
    sleep: Res<RobotSleep>,
    mut robots: Query<ActuatedRobot>,
) {
    let dt = super::step_dt(&timestep);
    let uniform = uniform_actuation(&steerings, *actuation);
    for (robot, forces, mut impulse, mut velocity, member, sleeping) in &mut robots {
        if sleep.lets_sleep(robot, sleeping, forces.commanded) {
            continue;
        }
        match uniform.unwrap_or_else(|| actuation_of(&steerings, *actuation, member)) {
            Actuation::Velocity => {
                if velocity.linear != forces.commanded && forces.commanded.is_finite() {
                    velocity.linear = forces.commanded;
                }
            }
            _ => {
                if forces.applied != Vect::ZERO {
                    impulse.impulse += forces.applied * dt;
                }
            }
        }
    }
}

/// Every robot's actuation, where no swarm has a steering of its own.
fn uniform_actuation(steerings: &Steerings, plugin: Actuation) -> Option<Actuation> {
    steerings.uniform().then(|| steerings.of(None).actuation(plugin))
}

/// The actuation of a robot: the plugin's, or its steering's own ([`Steering::actuation`]).
fn actuation_of(steerings: &Steerings, plugin: Actuation, member: Option<&MemberOf>) -> Actuation {
    steerings.of(member.map(|m| m.0)).actuation(plugin)
}

/// The actuator: its force computed once a control step (the `Actuate` set), and handed to
/// Rapier before every physics step.
#[derive(Debug, Clone)]
pub struct SwarmActuationPlugin {
    pub(super) schedule: Interned<dyn ScheduleLabel>,
    pub(super) actuation: Actuation,
    pub(super) sleep: RobotSleep,
}

impl Default for SwarmActuationPlugin {
    fn default() -> Self {
        Self {
            schedule: PostUpdate.intern(),
            actuation: Actuation::Tracking,
            sleep: RobotSleep::default(),
        }
    }
}

impl SwarmActuationPlugin {
    /// Runs its systems in `schedule` (Rapier's) with `actuation`.
    pub fn new(schedule: impl ScheduleLabel, actuation: Actuation) -> Self {
        Self { schedule: schedule.intern(), actuation, sleep: RobotSleep::default() }
    }
}

impl Plugin for SwarmActuationPlugin {
    fn build(&self, app: &mut App) {
        app.register_type::<Actuation>()
            .register_type::<NonFiniteForces>()
            .register_type::<RobotSleep>()
            .register_type::<RobotRest>()
            .insert_resource(self.actuation)
            .insert_resource(self.sleep)
            .init_resource::<NonFiniteForces>()
            .init_resource::<Steering>()
            .init_resource::<PhysicsSubsteps>()
            .init_resource::<TimestepMode>()
            .init_resource::<super::Noise>()
            .add_systems(
                self.schedule,
                (
                    set_robot_sleep.in_set(SwarmSystems::Actuate),
                    compute_actuator_forces.in_set(SwarmSystems::Actuate),
                    put_resting_robots_to_sleep
                        .in_set(SwarmSystems::Actuate)
                        .after(compute_actuator_forces),
                    apply_actuator_forces
                        .after(SwarmSystems::Actuate)
                        .before(PhysicsSet::SyncBackend)
                        .before(super::clock::note_before_rapier),
                ),
            );
    }
}
