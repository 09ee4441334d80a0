use crate::dim::Vect;
use crate::dim::rapier::prelude::*;
use bevy::ecs::lifecycle::HookContext;
use bevy::ecs::world::DeferredWorld;
use bevy::prelude::*;

use super::{RobotProgress, RobotRoute, Route, Waypoints};
use crate::model::SwarmControllers;

/// A swarm: its goal and the fuzzy controllers that steer its robots.
///
/// Robots join a swarm through the [`MemberOf`] relationship; the swarm entity then holds
/// them in [`SwarmMembers`], in the order they joined (which fixes the order forces are
/// summed in, so runs are deterministic). Despawning a swarm despawns its robots.
#[derive(Component, Reflect, Debug, Clone)]
#[reflect(Component, Default)]
#[require(SwarmState, Waypoints, Route, Name::new("swarm"))]
#[cfg_attr(feature = "serialize", derive(serde::Serialize, serde::Deserialize))]
pub struct Swarm {
    /// Where the swarm's robots are attracted to (eq. 8).
    pub goal: Vect,
    /// The swarm has arrived once its centroid is within this distance of the goal.
    pub arrival_radius: f32,
    /// Internal, goal and avoidance controllers (the desired distance and the passing side
    /// live in them).
    pub controllers: SwarmControllers,
}

impl Default for Swarm {
    /// A swarm bound for the origin with the default arrival radius and controllers.
    fn default() -> Self {
        Self {
            goal: Vect::ZERO,
            arrival_radius: crate::defaults::ARRIVAL_RADIUS,
            controllers: SwarmControllers::default(),
        }
    }
}

/// The colour a swarm is drawn in (sRGB bytes). Scenes set it from their `color` field;
/// the simulation ignores it, viewers and plots read it.
#[derive(Component, Reflect, Debug, Clone, Copy, PartialEq, Eq)]
#[reflect(Component, Default)]
#[cfg_attr(feature = "serialize", derive(serde::Serialize, serde::Deserialize))]
pub struct SwarmColor(pub [u8; 3]);

impl Default for SwarmColor {
    /// The palette's first colour.
    fn default() -> Self {
        Self::nth(0)
    }
}

impl SwarmColor {
    /// A qualitative palette (the paper's figures use these hues), for swarms without a
    /// colour of their own: the `index`-th swarm gets `PALETTE[index % 8]`.
    pub const PALETTE: [[u8; 3]; 8] = [
        [0xd6, 0x27, 0x28],
        [0x1f, 0x77, 0xb4],
        [0x2c, 0xa0, 0x2c],
        [0xff, 0x7f, 0x0e],
        [0x94, 0x67, 0xbd],
        [0x8c, 0x56, 0x4b],
        [0xe3, 0x77, 0xc2],
        [0x17, 0xbe, 0xcf],
    ];

    /// The palette colour of the `index`-th swarm.
    pub fn nth(index: usize) -> Self {
        Self(Self::PALETTE[index % Self::PALETTE.len()])
    }
}

/// What the plugin computed for a swarm this step (read-only for users).
#[derive(Component, Reflect, Debug, Clone, Copy, Default, PartialEq)]
#[reflect(Component, Default)]
#[cfg_attr(feature = "serialize", derive(serde::Serialize, serde::Deserialize))]
pub struct SwarmState {
    /// The centroid `c_s` (eq. 10), or the goal while the swarm has no robots.
    pub centroid: Vect,
    /// The swarm radius `R_s` (eq. 12), between robot centres.
    pub radius: f32,
    /// The largest robot radius in the swarm.
    pub robot_radius: f32,
    /// The mean of its robots' velocities (what the per-pair safe distance's closing speed
    /// reads, [`PairDistance`](crate::model::PairDistance)).
    pub velocity: Vect,
    /// Robots in the swarm.
    pub robots: usize,
    /// The avoidance force every robot of the swarm receives (eq. 18).
    pub avoidance: Vect,
    /// Simulated time of arrival, once the centroid has come within the arrival radius of
    /// the current goal.
    pub arrived_at: Option<f32>,
    /// The goal `arrived_at` refers to (a different goal re-arms arrival).
    pub arrival_goal: Option<Vect>,
    /// Where the goal force pulls: the next point of the swarm's [`Route`], else its next
    /// [`Waypoints`] entry, else its goal.
    pub aim: Vect,
    /// The length of the way from `aim` on to the goal (through the rest of the route and
    /// the waypoints); the goal force's input is the distance to `aim` plus this.
    pub beyond: f32,
}

/// The formation a swarm holds: robot `i`'s template point (in joining order), the
/// template's pair distances being the per-pair desired distances `σ*_ij` of the internal
/// force ([`internal_forces_shaped`](crate::model::internal_forces_shaped)). Set by
/// [`SwarmSpec::with_formation`](super::SwarmSpec::with_formation) or a scene's `formation`.
/// While the swarm has a different number of robots than points (a robot joined or left), the
/// internal force falls back to the single desired distance.
#[derive(Component, Reflect, Debug, Clone, Default, PartialEq)]
#[reflect(Component, Default)]
#[cfg_attr(feature = "serialize", derive(serde::Serialize, serde::Deserialize))]
pub struct FormationTemplate(pub Vec<Vect>);

impl FormationTemplate {
    /// The template's pair distances in the order of [`pair_distances`](super::pair_distances).
    pub fn pair_distances(&self) -> Vec<f32> {
        super::pair_distances(&self.0)
    }
}

/// Membership of a robot in a [`Swarm`] (a Bevy relationship, like `ChildOf`).
#[derive(Component, Reflect, Debug, Clone, Copy, PartialEq, Eq)]
#[reflect(Component)]
#[relationship(relationship_target = SwarmMembers)]
#[cfg_attr(feature = "serialize", derive(serde::Serialize, serde::Deserialize))]
pub struct MemberOf(pub Entity);

/// The robots of a swarm, in the order they joined (the target of [`MemberOf`]).
#[derive(Component, Reflect, Debug, Default)]
#[reflect(Component)]
#[relationship_target(relationship = MemberOf, linked_spawn)]
pub struct SwarmMembers(Vec<Entity>);

impl SwarmMembers {
    /// The member robots, in joining order.
    pub fn robots(&self) -> &[Entity] {
        &self.0
    }
}

/// A robot: a rotation-locked dynamic disc (a ball in 3-D) driven by its swarm's fuzzy forces.
///
/// Spawning `(Robot { .. }, MemberOf(swarm), Transform)` is enough: the rigid body, a
/// `Collider::ball(radius)` with the given mass, zero gravity, an [`ExternalImpulse`] (the
/// plugin's actuator) and an [`ExternalForce`] (the app's) come with it. Sleeping is disabled
/// unless [`RobotSleep`](super::RobotSleep) allows it. Rapier's `CollisionEvent`s are not
/// asked for (the contact ledger does not read them): insert `ActiveEvents::COLLISION_EVENTS`
/// on a robot whose events the game reads.
#[derive(Component, Reflect, Debug, Clone, Copy, PartialEq)]
#[reflect(Component, Default)]
#[component(on_insert = Robot::attach_body)]
#[require(
    RigidBody::Dynamic,
    Velocity,
    ExternalForce,
    ExternalImpulse,
    LockedAxes::ROTATION_LOCKED,
    GravityScale(0.0),
    Sleeping::disabled(),
    RobotForces,
    RobotRoute,
    RobotProgress,
    super::RobotRest,
    Transform
)]
#[cfg_attr(feature = "serialize", derive(serde::Serialize, serde::Deserialize))]
pub struct Robot {
    /// Radius of the robot's disc (ball, in 3-D).
    pub radius: f32,
    /// Mass of the robot.
    pub mass: f32,
    /// The commanded velocity is clamped to this speed (the crate's top speed; eq. 3 has no
    /// clamp, and `f32::INFINITY` has none either: the paper profile's robots).
    pub max_speed: f32,
    /// The actuator's force limit (`Tracking` actuation).
    pub max_force: f32,
    /// The time constant `τ` with which `Tracking` actuation follows the commanded velocity.
    pub response_time: f32,
    /// Rapier linear damping of the body (what `Direct` actuation balances against).
    pub linear_damping: f32,
}

impl Default for Robot {
    fn default() -> Self {
        Self {
            radius: 8.0,
            mass: 1.0,
            max_speed: 60.0,
            max_force: 400.0,
            response_time: 0.1,
            linear_damping: 0.0,
        }
    }
}

impl Robot {
    fn attach_body(mut world: DeferredWorld, context: HookContext) {
        let Some(&robot) = world.get::<Robot>(context.entity) else { return };
        world.commands().entity(context.entity).insert((
            Collider::ball(robot.radius),
            ColliderMassProperties::Mass(robot.mass),
            Damping { linear_damping: robot.linear_damping, angular_damping: 0.0 },
        ));
    }
}

/// The forces the plugin computed for a robot this step (read-only, for debugging and
/// drawing).
#[derive(Component, Reflect, Debug, Clone, Copy, Default, PartialEq)]
#[reflect(Component, Default)]
#[cfg_attr(feature = "serialize", derive(serde::Serialize, serde::Deserialize))]
pub struct RobotForces {
    /// Internal force `f_int` (eq. 7).
    pub internal: Vect,
    /// Goal force `f_goal` (eq. 9).
    pub goal: Vect,
    /// Avoidance force `f_swarm` (eq. 18).
    pub swarm: Vect,
    /// Obstacle-avoidance force `f_obs` (summed over the static colliders near the robot).
    pub obstacle: Vect,
    /// Commanded velocity: eq. 3's sum of the forces, clamped to `max_speed`.
    pub commanded: Vect,
    /// The actuator's force, held for the control step (zero under `Actuation::Velocity`).
    pub applied: Vect,
}

/// Marks a fixed collider as a wall (world bound): robot contacts with it are `wall`
/// contacts. Any other non-robot collider counts as an obstacle.
#[derive(Component, Reflect, Debug, Clone, Copy, Default)]
#[reflect(Component, Default)]
#[cfg_attr(feature = "serialize", derive(serde::Serialize, serde::Deserialize))]
pub struct Wall;

/// Marks a fixed collider as an obstacle (for drawing and reports; contacts with any
/// non-robot, non-wall collider count as obstacle contacts).
#[derive(Component, Reflect, Debug, Clone, Copy, Default)]
#[reflect(Component, Default)]
#[cfg_attr(feature = "serialize", derive(serde::Serialize, serde::Deserialize))]
pub struct Obstacle;
