//! Per-step swarm metrics as ECS systems: path length, top speed and formation distortion,
//! kept on each swarm in [`SwarmMetrics`] after every step. The runner, the live scene (and
//! so the viewer) and any app that adds [`SwarmMetricsPlugin`] share them; arrival is the
//! plugin's own ([`SwarmState::arrived_at`](super::SwarmState)).

use crate::dim::rapier::prelude::Velocity;
use crate::dim::{Vect, position};
use bevy::ecs::intern::Interned;
use bevy::ecs::schedule::ScheduleLabel;
use bevy::prelude::*;

use super::{FormationTemplate, Swarm, SwarmClock, SwarmMembers, SwarmState, SwarmSystems};

/// A swarm's metrics so far (inserted on every [`Swarm`] by [`SwarmMetricsPlugin`]).
#[derive(Component, Reflect, Debug, Clone, Default, PartialEq)]
#[reflect(Component, Default)]
#[cfg_attr(feature = "serialize", derive(serde::Serialize, serde::Deserialize))]
pub struct SwarmMetrics {
    /// Length of the centroid's path (summed in `f64`).
    pub path_length: f64,
    /// The last centroid the path length was summed to (after the last step).
    pub centroid: Option<Vect>,
    /// Fastest robot speed seen after a step.
    pub max_speed: f32,
    /// Formation distortion at the last sample: the RMS over robot pairs of
    /// `(|p_i − p_j| − ref_ij) / σ*`, against the pair distances at the first sample at or
    /// after [`MetricsSettings::settle`] (0 until then).
    pub distortion: f32,
    /// The largest distortion sampled.
    pub max_distortion: f32,
    /// The settled pair distances `ref_ij` (pairs `i < j` in joining order).
    pub reference: Option<Vec<f32>>,
    /// The longest [`RobotProgress::stalled_for`](super::RobotProgress) of any of its robots
    /// after a step.
    pub max_stall: f32,
}

/// When the metrics sample the formation.
#[derive(Resource, Reflect, Debug, Clone, Copy, PartialEq)]
#[reflect(Resource, Default)]
#[cfg_attr(feature = "serialize", derive(serde::Serialize, serde::Deserialize))]
pub struct MetricsSettings {
    /// Simulated seconds before the formation's reference is taken.
    pub settle: f32,
    /// Distortion is sampled every this many steps (it costs O(n²) per swarm).
    pub sample_every: u64,
}

impl Default for MetricsSettings {
    fn default() -> Self {
        Self { settle: 5.0, sample_every: 10 }
    }
}

/// Keeps [`SwarmMetrics`] after every step, in the `SwarmSystems::Metrics` set (after
/// `Contacts`). Add it with [`SwarmPlugins`](super::SwarmPlugins), in the same
/// schedule.
#[derive(Debug, Clone)]
pub struct SwarmMetricsPlugin {
    schedule: Interned<dyn ScheduleLabel>,
}

impl Default for SwarmMetricsPlugin {
    fn default() -> Self {
        Self { schedule: PostUpdate.intern() }
    }
}

impl SwarmMetricsPlugin {
    /// Runs in `schedule` (the one the physics runs in).
    pub fn in_schedule(schedule: impl ScheduleLabel) -> Self {
        Self { schedule: schedule.intern() }
    }
}

impl Plugin for SwarmMetricsPlugin {
    fn build(&self, app: &mut App) {
        app.register_type::<SwarmMetrics>()
            .register_type::<MetricsSettings>()
            .init_resource::<MetricsSettings>()
            .register_required_components::<Swarm, SwarmMetrics>()
            .add_systems(self.schedule, update_metrics.in_set(SwarmSystems::Metrics));
    }
}

/// The distortion of `positions` against `reference` (the report's formation metric): RMS over
/// pairs of `(|p_i − p_j| − ref_ij) / desired`.
pub fn distortion(positions: &[Vect], reference: &[f32], desired: f32) -> f32 {
    let mut sum = 0.0f64;
    let mut k = 0;
    for i in 0..positions.len() {
        for j in i + 1..positions.len() {
            let Some(&r) = reference.get(k) else { return f32::NAN };
            let e = (positions[i].distance(positions[j]) - r) / desired;
            sum += f64::from(e * e);
            k += 1;
        }
    }
    if k == 0 { 0.0 } else { (sum / k as f64).sqrt() as f32 }
}

/// The distances of every pair `i < j`.
pub fn pair_distances(positions: &[Vect]) -> Vec<f32> {
    let mut out = Vec::with_capacity(positions.len() * positions.len().saturating_sub(1) / 2);
    for i in 0..positions.len() {
        for j in i + 1..positions.len() {
            out.push(positions[i].distance(positions[j]));
        }
    }
    out
}

/// What [`update_metrics`] reads and writes of a swarm.
type MetricsSwarm = (
    &'static Swarm,
    &'static SwarmState,
    Option<&'static SwarmMembers>,
    &'static mut SwarmMetrics,
    Option<&'static FormationTemplate>,
);

/// After a whole step: the centroid's path, the top speed, and every `sample_every` steps
/// the formation distortion.
fn update_metrics(
    clock: Res<SwarmClock>,
    settings: Res<MetricsSettings>,
    mut swarms: Query<MetricsSwarm>,
    robots: Query<(&Transform, &Velocity, Option<&super::RobotProgress>)>,
    mut positions: Local<Vec<Vect>>,
) {
    if clock.substep != 0 {
        return;
    }
    let sample = clock.step.is_multiple_of(settings.sample_every.max(1));
    let settled = clock.seconds() + 1e-6 >= settings.settle;
    for (swarm, state, members, mut metrics, template) in &mut swarms {
        positions.clear();
        let (mut top, mut stall) = (metrics.max_speed, metrics.max_stall);
        for &robot in members.map_or(&[][..], SwarmMembers::robots) {
            if let Ok((t, v, progress)) = robots.get(robot) {
                positions.push(position(t.translation));
                top = top.max(v.linear.length());
                stall = stall.max(progress.map_or(0.0, |p| p.stalled_for));
            }
        }
        metrics.max_stall = stall;
        if positions.is_empty() {
            continue;
        }
        let centroid = positions.iter().copied().sum::<Vect>() / positions.len() as f32;
        // The state's centroid is the one before this step: the start of the path.
        let last = metrics.centroid.unwrap_or(state.centroid);
        metrics.path_length += f64::from(centroid.distance(last));
        metrics.centroid = Some(centroid);
        metrics.max_speed = top;
        if sample {
            let desired = swarm.controllers.internal.desired_distance;
            let d = match (&metrics.reference, settled) {
                (Some(reference), _) => distortion(&positions, reference, desired),
                (None, true) => {
                    // A formation is measured against its template, any other swarm against
                    // its shape when it settled.
                    let reference = match template.filter(|t| t.0.len() == positions.len()) {
                        Some(t) => t.pair_distances(),
                        None => pair_distances(&positions),
                    };
                    let d = distortion(
                        &positions,
                        &reference,
                        swarm.controllers.internal.desired_distance,
                    );
                    metrics.reference = Some(reference);
                    d
                }
                (None, false) => 0.0,
            };
            metrics.distortion = d;
            metrics.max_distortion = metrics.max_distortion.max(d);
        }
    }
}
