//! The `Clock` set: [`SwarmClock`] advanced by the physics steps Rapier really took, and the
//! control step that holds the forces for [`PhysicsSubsteps`] physics steps.

use crate::dim::rapier::pipeline::ContactForceEvent;
use crate::dim::rapier::plugin::DefaultRapierContext;
use crate::dim::rapier::plugin::context::SimulationToRenderTime;
use crate::dim::rapier::prelude::*;
use bevy::ecs::change_detection::Tick;
use bevy::ecs::intern::Interned;
use bevy::ecs::message::MessageRegistry;
use bevy::ecs::schedule::ScheduleLabel;
use bevy::ecs::system::SystemChangeTick;
use bevy::prelude::*;

use super::SwarmSystems;

/// Steps and simulated time, advanced after every physics step (after Rapier's writeback).
#[derive(Resource, Reflect, Debug, Clone, Copy, Default, PartialEq)]
#[reflect(Resource, Default)]
#[cfg_attr(feature = "serialize", derive(serde::Serialize, serde::Deserialize))]
pub struct SwarmClock {
    /// Control steps completed (each of [`PhysicsSubsteps`] physics steps).
    pub step: u64,
    /// Physics steps done within the step in progress (0 between steps).
    pub substep: u32,
    /// Simulated seconds (accumulated in `f64`).
    pub time: f64,
}

impl SwarmClock {
    /// Simulated seconds as `f32`.
    pub fn seconds(&self) -> f32 {
        self.time as f32
    }

    /// The 1-based step the last physics step belonged to: [`step`](Self::step) after a
    /// whole step, `step + 1` part-way through one.
    pub fn step_in_progress(&self) -> u64 {
        self.step + u64::from(self.substep > 0)
    }
}

/// Physics steps per control step (default 1).
///
/// With `n > 1`, run Rapier with `TimestepMode::Fixed { dt: dt / n, substeps: 1 }` and the
/// schedule `n` times per control step (the [`harness`](crate::harness) and the runner do):
/// the swarm systems compute the forces on the first of the `n` physics steps and hold them
/// (as Rapier's own substeps hold a body's force), and contacts and clearance are checked
/// after every one of them. Rapier's internal `substeps` would hide all but the last state
/// from the contact pass.
#[derive(Resource, Reflect, Debug, Clone, Copy, PartialEq, Eq)]
#[reflect(Resource, Default)]
#[cfg_attr(feature = "serialize", derive(serde::Serialize, serde::Deserialize))]
pub struct PhysicsSubsteps(pub u32);

impl Default for PhysicsSubsteps {
    fn default() -> Self {
        Self(1)
    }
}

/// Registers Rapier's messages exactly once with Bevy's message updates, so they are
/// cleared every frame: `RapierPhysicsPlugin` only inserts the storage, which would
/// otherwise grow for the whole run.
fn register_message_updates<M: Message>(app: &mut App) {
    let world = app.world_mut();
    MessageRegistry::deregister_messages::<M>(world);
    MessageRegistry::register_message::<M>(world);
}

/// The length of one physics step under `timestep` (for `Variable`, its upper bound).
pub(crate) fn step_dt(timestep: &TimestepMode) -> f32 {
    match *timestep {
        TimestepMode::Fixed { dt, .. } | TimestepMode::Interpolated { dt, .. } => dt,
        TimestepMode::Variable { max_dt, .. } => max_dt,
    }
}

/// The length of one control step: the forces computed at its start are held for it.
pub(crate) fn control_dt(timestep: &TimestepMode, substeps: PhysicsSubsteps) -> f32 {
    step_dt(timestep) * substeps.0.max(1) as f32
}

/// The swarm systems run on the first physics step of each control step.
fn at_step_start(clock: Res<SwarmClock>) -> bool {
    clock.substep == 0
}

/// What the clock needs from before Rapier's step in this pass: Rapier's render-time lag
/// (under `TimestepMode::Interpolated`) and the tick our systems had reached.
#[derive(Resource, Default)]
pub(crate) struct BeforeRapier {
    lag: f32,
    tick: Tick,
}

/// Notes [`BeforeRapier`] (runs every pass, after the actuation, before Rapier's sync).
pub(super) fn note_before_rapier(
    mut before: ResMut<BeforeRapier>,
    contexts: Query<Option<&SimulationToRenderTime>, With<DefaultRapierContext>>,
    ticks: SystemChangeTick,
) {
    before.lag = contexts.single().ok().flatten().map_or(0.0, |t| t.diff);
    before.tick = ticks.this_run();
}

/// Advances [`SwarmClock`] by the physics steps Rapier really took in this pass: none while
/// its pipeline is paused, one under `Fixed` and `Variable` (of the time `Variable` took),
/// and under `Interpolated` as many as its loop ran (0, 1 or several, from its render-time
/// lag before and after). Says once if Rapier did not run between the plugin's systems (they
/// are in different schedules: one step a pass is counted then, as nothing better is known),
/// took several steps in one pass (the swarm systems and the contact pass then ran once for
/// all of them), or, under `Variable`, stepped less time than its schedule advanced (`max_dt`
/// below a pass of `FixedUpdate`: the simulation falls behind the app's clock).
#[allow(clippy::too_many_arguments)]
fn advance_clock(
    mut clock: ResMut<SwarmClock>,
    timestep: Res<TimestepMode>,
    substeps: Res<PhysicsSubsteps>,
    time: Res<Time>,
    before: Res<BeforeRapier>,
    contexts: Query<
        (&RapierConfiguration, Ref<SimulationToRenderTime>),
        With<DefaultRapierContext>,
    >,
    ticks: SystemChangeTick,
    mut warned: Local<(bool, bool, bool)>,
) {
    let Ok((config, lag)) = contexts.single() else { return };
    if !config.physics_pipeline_active {
        return;
    }
    // Rapier's step system, and only it, writes the render-time lag (when not paused).
    let rapier_ran = lag.last_changed().is_newer_than(before.tick, ticks.this_run());
    if !rapier_ran && !warned.0 {
        warned.0 = true;
        warn!(
            "Rapier did not run between the swarm systems: RapierPhysicsPlugin and \
             SwarmPlugins must be in the same schedule (SwarmPlugins::in_schedule or \
             in_fixed_schedule, as Rapier's); counting one step per pass meanwhile"
        );
    }
    let (steps, dt) = match *timestep {
        _ if !rapier_ran => (1, step_dt(&timestep)),
        TimestepMode::Fixed { dt, .. } => (1, dt),
        TimestepMode::Variable { max_dt, time_scale, .. } => {
            let wanted = time.delta_secs() * time_scale;
            if wanted > max_dt * 1.001 && !warned.2 {
                warned.2 = true;
                warn!(
                    "Rapier's TimestepMode::Variable caps each step at max_dt {max_dt} s while \
                     its schedule advances {wanted} s a pass: the simulation runs at {:.0} % of \
                     the app's time; in FixedUpdate set TimestepMode::Fixed {{ dt }} to \
                     Time<Fixed>'s timestep",
                    100.0 * max_dt / wanted
                );
            }
            (1, wanted.min(max_dt))
        }
        TimestepMode::Interpolated { dt, time_scale, .. } => {
            let after = lag.diff;
            let ran = ((before.lag + time.delta_secs() - after) / dt.max(f32::EPSILON)).round();
            (ran.max(0.0) as u32, dt * time_scale)
        }
    };
    if steps > 1 && !warned.1 {
        warned.1 = true;
        warn!(
            "Rapier took {steps} steps in one pass (TimestepMode::Interpolated): the swarm \
             forces and the contact pass ran once for them; use TimestepMode::Fixed, or both \
             plugins in FixedUpdate"
        );
    }
    for _ in 0..steps {
        clock.time += f64::from(dt);
        clock.substep += 1;
        if clock.substep >= substeps.0.max(1) {
            clock.substep = 0;
            clock.step += 1;
        }
    }
}

/// Says once that Rapier's own substeps hide states from the contact pass.
fn warn_about_hidden_substeps(timestep: Res<TimestepMode>, mut warned: Local<bool>) {
    let substeps = match *timestep {
        TimestepMode::Fixed { substeps, .. }
        | TimestepMode::Interpolated { substeps, .. }
        | TimestepMode::Variable { substeps, .. } => substeps,
    };
    if substeps > 1 && !*warned {
        *warned = true;
        warn!(
            "TimestepMode has {substeps} Rapier substeps: contacts are checked only after the \
             last of them; use SwarmPlugins::with_substeps({substeps}) with Rapier at dt / \
             {substeps} and one substep instead"
        );
    }
}

/// The clock and the order of the [`SwarmSystems`] sets in the schedule; every other swarm
/// plugin needs it. It also registers Rapier's messages so they are cleared every frame.
#[derive(Debug, Clone)]
pub struct SwarmClockPlugin {
    pub(super) schedule: Interned<dyn ScheduleLabel>,
    pub(super) substeps: PhysicsSubsteps,
}

impl Default for SwarmClockPlugin {
    fn default() -> Self {
        Self { schedule: PostUpdate.intern(), substeps: PhysicsSubsteps::default() }
    }
}

impl SwarmClockPlugin {
    /// Runs its systems in `schedule` (Rapier's), with `n` physics steps a control step.
    pub fn new(schedule: impl ScheduleLabel, substeps: u32) -> Self {
        Self { schedule: schedule.intern(), substeps: PhysicsSubsteps(substeps.max(1)) }
    }
}

impl Plugin for SwarmClockPlugin {
    fn build(&self, app: &mut App) {
        register_message_updates::<CollisionEvent>(app);
        register_message_updates::<ContactForceEvent>(app);
        register_message_updates::<MassModifiedEvent>(app);
        let schedule = self.schedule;
        app.register_type::<SwarmClock>()
            .register_type::<PhysicsSubsteps>()
            .insert_resource(self.substeps)
            .init_resource::<SwarmClock>()
            .init_resource::<BeforeRapier>()
            .init_resource::<TimestepMode>()
            .configure_sets(
                schedule,
                (SwarmSystems::Geometry, SwarmSystems::Forces, SwarmSystems::Actuate)
                    .chain()
                    .run_if(at_step_start)
                    .before(PhysicsSet::SyncBackend),
            )
            .configure_sets(
                schedule,
                SwarmSystems::Clock.after(PhysicsSet::Writeback).after(SwarmSystems::Actuate),
            )
            .configure_sets(schedule, SwarmSystems::Contacts.after(SwarmSystems::Clock))
            .configure_sets(schedule, SwarmSystems::Metrics.after(SwarmSystems::Contacts))
            .add_systems(
                schedule,
                (
                    // Every physics step, also those of a step's substeps.
                    note_before_rapier.after(SwarmSystems::Actuate).before(PhysicsSet::SyncBackend),
                    (advance_clock, warn_about_hidden_substeps)
                        .chain()
                        .in_set(SwarmSystems::Clock)
                        // Ordered after the note even where Rapier's sets are empty (Rapier in
                        // another schedule), so the clock can tell.
                        .after(note_before_rapier),
                ),
            );
    }
}
