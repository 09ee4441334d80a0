//! Obstacles that move: a [`Patrol`] drives a kinematic body round a closed loop of points at
//! a constant speed. Its position is a function of the [`SwarmClock`]'s time, so a run is the
//! same whatever the frame rate or the thread count.
//!
//! The swarms see a moving collider through its velocity (a patrol's own, or a game body's
//! [`Velocity`](bevy_rapier2d::prelude::Velocity)): the obstacle force looks
//! ahead along it, ORCA takes it as a neighbour that does not give way, routes are planned
//! round the fixed colliders only, and the contact pass judges contacts with it as obstacle
//! (or wall) contacts.

use crate::dim::rapier::plugin::PhysicsSet;
use crate::dim::rapier::prelude::{RigidBody, TimestepMode};
use crate::dim::{Vect, translation_at};
use bevy::prelude::*;

use super::{SwarmClock, SwarmSystems, step_dt};

/// Moves its entity's body round the closed loop `points[0] → points[1] → … → points[0]` at
/// `speed` units a second, starting at `points[0]` at time 0: a kinematic body
/// (`RigidBody::KinematicPositionBased`, required).
///
/// Set every physics step, before Rapier's, to where the loop puts it at the end of the step
/// (`Transform`'s translation; its rotation and depth are kept).
#[derive(Component, Reflect, Debug, Clone, PartialEq)]
#[reflect(Component)]
#[require(RigidBody = RigidBody::KinematicPositionBased)]
#[cfg_attr(feature = "serialize", derive(serde::Serialize, serde::Deserialize))]
pub struct Patrol {
    /// The loop's corners, from its start.
    pub points: Vec<Vect>,
    /// Units a second along the loop.
    pub speed: f32,
    /// Its velocity over the physics step under way (set with its position).
    velocity: Vect,
}

impl Patrol {
    /// The loop through `points` (from the first) at `speed`.
    pub fn new(points: impl IntoIterator<Item = Vect>, speed: f32) -> Self {
        Self { points: points.into_iter().collect(), speed, velocity: Vect::ZERO }
    }

    /// Its velocity over the last physics step it was moved for (zero before the first).
    pub fn velocity(&self) -> Vect {
        self.velocity
    }

    /// The loop's length.
    pub fn length(&self) -> f64 {
        self.segments().map(|(a, b)| f64::from(a.distance(b))).sum()
    }

    /// Where the loop puts the body `t` seconds after its start, and its velocity there. A
    /// loop of no length, no speed or with anything not finite stays at its first point.
    pub fn at(&self, t: f64) -> (Vect, Vect) {
        let Some(&start) = self.points.first() else { return (Vect::ZERO, Vect::ZERO) };
        let length = self.length();
        let speed = f64::from(self.speed);
        if !(length > 0.0
            && length.is_finite()
            && speed > 0.0
            && speed.is_finite()
            && t.is_finite())
        {
            return (start, Vect::ZERO);
        }
        let mut left = (speed * t).rem_euclid(length);
        let mut first = None;
        for (a, b) in self.segments() {
            let d = f64::from(a.distance(b));
            if d == 0.0 {
                continue;
            }
            let along = (b - a) / d as f32;
            first = first.or(Some(along));
            if left < d {
                return (a + along * left as f32, along * self.speed);
            }
            left -= d;
        }
        // Rounding left a little past the last corner: back at the start.
        (start, first.unwrap_or(Vect::ZERO) * self.speed)
    }

    /// The loop's segments, the closing one last.
    fn segments(&self) -> impl Iterator<Item = (Vect, Vect)> + '_ {
        let n = self.points.len();
        (0..n).map(move |i| (self.points[i], self.points[(i + 1) % n]))
    }
}

/// The length of the physics step about to run: `dt` under `Fixed` and `Interpolated`, the
/// frame's scaled time up to `max_dt` under `Variable` (as the clock will count it).
fn next_step_dt(timestep: &TimestepMode, time: &Time) -> f32 {
    match *timestep {
        TimestepMode::Variable { max_dt, time_scale, .. } => {
            (time.delta_secs() * time_scale).min(max_dt)
        }
        _ => step_dt(timestep),
    }
}

/// Puts every [`Patrol`]led body where its loop has it at the end of the coming physics step,
/// and notes its velocity over the step.
pub(crate) fn drive_patrols(
    clock: Res<SwarmClock>,
    timestep: Res<TimestepMode>,
    time: Res<Time>,
    mut patrols: Query<(&mut Patrol, &mut Transform)>,
) {
    let end = clock.time + f64::from(next_step_dt(&timestep, &time));
    for (mut patrol, mut transform) in &mut patrols {
        let (p, _) = patrol.at(end);
        let (_, during) = patrol.at((clock.time + end) / 2.0);
        let z = transform.translation.z;
        transform.set_if_neq(Transform { translation: translation_at(p, z), ..*transform });
        if patrol.velocity != during {
            patrol.velocity = during;
        }
    }
}

schedule_plugin!(
    /// Moves [`Patrol`]led obstacles every physics step (after the actuation, before
    /// Rapier's step). Without it a `Patrol` body stays where it is.
    SwarmPatrolPlugin
);

impl Plugin for SwarmPatrolPlugin {
    fn build(&self, app: &mut App) {
        app.register_type::<Patrol>().add_systems(
            self.schedule,
            drive_patrols.after(SwarmSystems::Actuate).before(PhysicsSet::SyncBackend),
        );
    }
}

#[cfg(all(test, not(feature = "dim3")))]
mod tests {
    use super::*;

    fn square() -> Patrol {
        let corners = [(0.0, 0.0), (100.0, 0.0), (100.0, 100.0), (0.0, 100.0)];
        Patrol::new(corners.map(Vect::from), 50.0)
    }

    #[test]
    fn a_patrol_goes_round_its_loop_at_its_speed() {
        let p = square();
        assert_eq!(p.length(), 400.0);
        assert_eq!(p.at(0.0), (Vect::ZERO, Vect::new(50.0, 0.0)));
        assert_eq!(p.at(1.0), (Vect::new(50.0, 0.0), Vect::new(50.0, 0.0)));
        assert_eq!(p.at(3.0), (Vect::new(100.0, 50.0), Vect::new(0.0, 50.0)));
        // The closing side, then round again.
        assert_eq!(p.at(7.0), (Vect::new(0.0, 50.0), Vect::new(0.0, -50.0)));
        assert_eq!(p.at(9.0), p.at(1.0));
        assert_eq!(p.at(8.0 * 1000.0 + 1.0), p.at(1.0));
    }

    #[test]
    fn one_point_goes_there_and_back() {
        let p = Patrol::new([Vect::ZERO, Vect::new(0.0, 30.0)], 10.0);
        assert_eq!(p.at(1.5), (Vect::new(0.0, 15.0), Vect::new(0.0, 10.0)));
        assert_eq!(p.at(4.5), (Vect::new(0.0, 15.0), Vect::new(0.0, -10.0)));
    }

    #[test]
    fn a_loop_that_cannot_move_stays_at_its_start() {
        let start = Vect::new(5.0, 6.0);
        for p in [
            Patrol::new([start], 10.0),
            Patrol::new([start, start], 10.0),
            Patrol::new([start, Vect::ONE], 0.0),
            Patrol::new([start, Vect::ONE], f32::NAN),
            Patrol::new([start, Vect::new(f32::INFINITY, 0.0)], 10.0),
        ] {
            assert_eq!(p.at(2.0), (start, Vect::ZERO), "{p:?}");
        }
        assert_eq!(Patrol::new([], 1.0).at(1.0), (Vect::ZERO, Vect::ZERO));
        assert_eq!(square().at(f64::NAN), (Vect::ZERO, Vect::ZERO));
    }
}
