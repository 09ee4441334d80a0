//! The `Actuate` set: the actuator's force from the commanded velocity, once per control
//! step, and that force handed to Rapier before every physics step.

use bevy::prelude::*;
use bevy_rapier2d::prelude::*;

use bevy::ecs::intern::Interned;
use bevy::ecs::schedule::ScheduleLabel;

use super::{PhysicsSubsteps, Robot, RobotForces, Steering, SwarmSystems};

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

/// Counts robots whose computed force was not finite (and was replaced by zero).
#[derive(Resource, Reflect, Debug, Clone, Copy, Default, PartialEq, Eq)]
#[reflect(Resource)]
#[cfg_attr(feature = "serialize", derive(serde::Serialize, serde::Deserialize))]
pub struct NonFiniteForces {
    /// How many times a robot's force was zeroed because it was NaN or infinite.
    pub zeroed: u64,
}

/// The actuator's force from the commanded velocity (`docs/MODEL.md` §4), once per control
/// step, into [`RobotForces::applied`] ([`apply_actuator_forces`] hands it to Rapier).
///
/// `Tracking`: `F = clamp(m · (v_cmd − v) / τ, max_force)`, with `τ` no shorter than the
/// control step (a shorter one would overshoot in one explicit step). `Direct { gain }`:
/// `F = gain · v_cmd`. `Velocity` (also under ORCA unless its settings say otherwise, see
/// [`Steering::actuation`]): no force; the body's velocity is set. A non-finite force
/// is replaced by zero and counted in [`NonFiniteForces`].
pub(crate) fn compute_actuator_forces(
    actuation: Res<Actuation>,
    controller: Res<Steering>,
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
pub(crate) fn apply_actuator_forces(
    actuation: Res<Actuation>,
    controller: Res<Steering>,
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

/// The actuator: its force computed once a control step (the `Actuate` set), and handed to
/// Rapier before every physics step.
#[derive(Debug, Clone)]
pub struct SwarmActuationPlugin {
    pub(super) schedule: Interned<dyn ScheduleLabel>,
    pub(super) actuation: Actuation,
}

impl Default for SwarmActuationPlugin {
    fn default() -> Self {
        Self { schedule: PostUpdate.intern(), actuation: Actuation::Tracking }
    }
}

impl SwarmActuationPlugin {
    /// Runs its systems in `schedule` (Rapier's) with `actuation`.
    pub fn new(schedule: impl ScheduleLabel, actuation: Actuation) -> Self {
        Self { schedule: schedule.intern(), actuation }
    }
}

impl Plugin for SwarmActuationPlugin {
    fn build(&self, app: &mut App) {
        app.register_type::<Actuation>()
            .register_type::<NonFiniteForces>()
            .insert_resource(self.actuation)
            .init_resource::<NonFiniteForces>()
            .init_resource::<Steering>()
            .init_resource::<PhysicsSubsteps>()
            .init_resource::<TimestepMode>()
            .add_systems(
                self.schedule,
                (
                    compute_actuator_forces.in_set(SwarmSystems::Actuate),
                    apply_actuator_forces
                        .after(SwarmSystems::Actuate)
                        .before(PhysicsSet::SyncBackend)
                        .before(super::clock::note_before_rapier),
                ),
            );
    }
}
