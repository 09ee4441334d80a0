//! Where a step's time goes: the swarm systems, Rapier, the contact accounting.

use std::time::{Duration, Instant};

use crate::dim::rapier::prelude::PhysicsSet;
use bevy::ecs::intern::Interned;
use bevy::ecs::schedule::ScheduleLabel;
use bevy::prelude::*;

use super::SwarmSystems;

/// Wall time spent per phase of the physics step, accumulated over the run. Insert
/// [`SwarmTimingsPlugin`] to fill it.
#[derive(Resource, Debug, Clone, Copy, Default, PartialEq)]
pub struct StepTimings {
    /// Steps measured.
    pub steps: u64,
    /// Geometry, forces and actuation (`SwarmSystems::Geometry..=Actuate`), and the actuation
    /// handed to the bodies before each physics step.
    pub swarm_forces: Duration,
    /// Rapier's sets (`PhysicsSet::SyncBackend..=Writeback`).
    pub physics: Duration,
    /// The clock, contact accounting and clearance (`SwarmSystems::Clock` and `Contacts`).
    pub contacts: Duration,
    mark: Option<Instant>,
}

/// Measures [`StepTimings`] with marker systems between the sets (the sets are chained, so
/// the markers bracket them exactly). Add it after `SwarmPlugins`, in the same schedule.
#[derive(Debug, Clone)]
pub struct SwarmTimingsPlugin {
    schedule: Interned<dyn ScheduleLabel>,
}

impl Default for SwarmTimingsPlugin {
    fn default() -> Self {
        Self { schedule: PostUpdate.intern() }
    }
}

impl SwarmTimingsPlugin {
    /// Measures in `schedule` (the one the physics runs in).
    pub fn in_schedule(schedule: impl ScheduleLabel) -> Self {
        Self { schedule: schedule.intern() }
    }
}

fn lap(timings: &mut StepTimings) -> Duration {
    let now = Instant::now();
    let elapsed = timings.mark.map_or(Duration::ZERO, |m| now - m);
    timings.mark = Some(now);
    elapsed
}

fn start_swarm(mut t: ResMut<StepTimings>) {
    lap(&mut t);
}

fn end_swarm(mut t: ResMut<StepTimings>) {
    let elapsed = lap(&mut t);
    t.swarm_forces += elapsed;
}

fn end_physics(mut t: ResMut<StepTimings>) {
    let elapsed = lap(&mut t);
    t.physics += elapsed;
}

fn end_contacts(mut t: ResMut<StepTimings>) {
    let elapsed = lap(&mut t);
    t.contacts += elapsed;
    t.steps += 1;
}

impl Plugin for SwarmTimingsPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<StepTimings>().add_systems(
            self.schedule,
            (
                start_swarm.before(SwarmSystems::Geometry),
                // After the hand-off of the actuation to Rapier (the plugin's last system
                // before Rapier's sets), so it counts as the swarm's.
                end_swarm
                    .after(SwarmSystems::Actuate)
                    .after(super::clock::note_before_rapier)
                    .before(PhysicsSet::SyncBackend),
                end_physics.after(PhysicsSet::Writeback).before(SwarmSystems::Clock),
                end_contacts.after(SwarmSystems::Contacts),
            ),
        );
    }
}
