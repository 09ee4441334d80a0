use crate::dim::rapier::prelude::Velocity;
use crate::dim::{DIM, Vect, position};
use bevy::prelude::*;
use serde::{Deserialize, Serialize};

use super::recorder::{Recorder, Recording, SwarmSample};
use crate::plugin::{
    Clearance, ContactCounts, ContactKind, ContactLedger, FormationTemplate, MetricsSettings,
    RobotProgress, SwarmMembers, SwarmMetrics, SwarmMetricsPlugin, SwarmPlugins, SwarmState,
};
use crate::scene::{SwarmScene, spawn_scene};

/// Options of one run.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Replaces the scene's duration.
    pub duration: Option<f32>,
    /// Called after every step with (steps done, steps in all).
    pub progress: Option<fn(u64, u64)>,
    /// When set (by a Ctrl-C handler, say), the run stops after the current step and
    /// returns with [`RunOutput::interrupted`] set.
    pub stop: Option<&'static std::sync::atomic::AtomicBool>,
    /// Measure where the time goes ([`RunOutput::timings`]).
    pub timings: bool,
    /// Replaces the scene's controller.
    pub controller: Option<crate::plugin::Steering>,
    /// Limits Bevy's task pools to this many threads (the first run of a process fixes
    /// them; results are the same for any count). `None`: one where the scene's swarms have
    /// fewer robot pairs than the forces set's parallel threshold, else one per core.
    pub threads: Option<usize>,
    /// Replaces the plugin's routing settings (to compare with per-robot routes off, say).
    pub routing: Option<crate::plugin::RoutingSettings>,
}

impl RunOptions {
    /// `scene` as a run under these options plays it: its duration and controller replaced
    /// where the options replace them (what `scene.resolved.ron` writes, and what
    /// [`Provenance::scene_hash`] digests).
    pub fn played(&self, scene: &SwarmScene) -> SwarmScene {
        let mut played = scene.clone();
        played.time.duration = self.duration.unwrap_or(scene.time.duration);
        played.controller = self.controller.unwrap_or(scene.controller);
        played
    }
}

/// `timings.json`: wall seconds per phase (never part of the deterministic report).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Timings {
    /// Steps run.
    pub steps: u64,
    /// Wall seconds of the whole run loop.
    pub wall_seconds: f64,
    /// Wall seconds per phase.
    pub sets: TimingSets,
}

/// Wall seconds spent in each phase.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct TimingSets {
    /// The swarm systems before the step (geometry, forces, actuation).
    pub swarm_forces: f64,
    /// Contact accounting and clearance.
    pub contacts: f64,
    /// Rapier's sets.
    pub physics: f64,
    /// Everything else: Bevy's frame, the runner's recording.
    pub other: f64,
}

/// The verdict of a run.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Verdict {
    /// Every swarm's centroid came within its arrival radius of its goal.
    pub all_arrived: bool,
    /// Contact episodes between robots of different swarms.
    pub inter_swarm_contacts: u32,
    /// Contact episodes between robots of the same swarm.
    pub intra_swarm_contacts: u32,
    /// Contact episodes with obstacles.
    pub obstacle_contacts: u32,
    /// Contact episodes with walls.
    pub wall_contacts: u32,
    /// All arrived and no contact of any kind.
    pub passed: bool,
}

/// The smallest inter-swarm clearance of the run.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct ClearanceReport {
    /// `|p_i − p_j| − r_i − r_j`.
    pub value: f32,
    /// When.
    pub time: f32,
    /// The two robots, as `swarm/index`, when measured exactly.
    pub robots: Option<[String; 2]>,
    /// `false` when no pair came within the clearance horizon (`value` is then a lower bound).
    pub exact: bool,
}

/// Per-swarm results.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct SwarmReport {
    /// Swarm name.
    pub name: String,
    /// Robots.
    pub robots: usize,
    /// Seconds until the centroid came within the arrival radius (null: never).
    pub arrived_at: Option<f32>,
    /// Centroid to goal at the end.
    pub final_goal_distance: f32,
    /// Smallest gap to a robot of another swarm, with its time, pair and `exact` flag.
    pub min_clearance: Option<ClearanceReport>,
    /// Largest formation distortion after the settling time.
    pub max_formation_distortion: f32,
    /// The shape error at the end: RMS over robot pairs of `(|p_i − p_j| − σ*_ij) / σ*`,
    /// `σ*_ij` the formation template's pair distances or, for a swarm without a formation,
    /// the pair distances at the settling time (null: the run ended before settling).
    pub final_shape_error: Option<f32>,
    /// Length of the centroid's path.
    pub path_length: f32,
    /// Fastest robot speed seen.
    pub max_speed: f32,
    /// Contact episodes by kind.
    pub contacts: ContactCounts,
    /// The longest time, in seconds, any of its robots went without shortening its way to
    /// the goal by a robot radius while not home ([`RobotProgress`](crate::plugin::RobotProgress)).
    #[serde(default)]
    pub max_stall: f32,
    /// Its robots that were not home at the end (within the home disc round the goal,
    /// [`home_radius`](crate::plugin::home_radius)), by name, with where they ended.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub left_behind: Vec<LeftBehind>,
}

/// A robot that did not get where its swarm went.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct LeftBehind {
    /// `swarm/index` (the robot's place in its swarm's joining order).
    pub robot: String,
    /// Where it was at the end.
    pub position: [f32; DIM],
    /// How far from the goal.
    pub goal_distance: f32,
}

/// The robots of a swarm that are not home at the end: in the plane as their progress watch
/// (the routing plugin's) last judged; in space, which has no routing yet, those farther from
/// the goal than the swarm's home radius ([`home_radius`](crate::plugin::home_radius)).
fn left_behind(
    world: &World,
    (swarm, name): (Entity, &str),
    goal: Vect,
    members: &[Entity],
) -> Vec<LeftBehind> {
    #[cfg(feature = "dim3")]
    let home = world.get::<crate::plugin::Swarm>(swarm).map_or(f32::INFINITY, |s| {
        crate::plugin::home_radius(s, members.len(), world.get::<FormationTemplate>(swarm))
    });
    #[cfg(not(feature = "dim3"))]
    let _ = swarm;
    let mut out = Vec::new();
    for (k, &robot) in members.iter().enumerate() {
        let (Some(progress), Some(t)) =
            (world.get::<RobotProgress>(robot), world.get::<Transform>(robot))
        else {
            continue;
        };
        #[cfg(feature = "dim3")]
        let at_home = {
            let _ = progress;
            position(t.translation).distance(goal) <= home
        };
        #[cfg(not(feature = "dim3"))]
        let at_home = progress.home;
        if !at_home {
            let p = position(t.translation);
            out.push(LeftBehind {
                robot: format!("{name}/{k}"),
                position: p.to_array(),
                goal_distance: p.distance(goal),
            });
        }
    }
    out
}

/// A swarm's shape error at the end of the run, against its formation template or its
/// settled reference ([`SwarmReport::final_shape_error`]).
fn final_shape_error(
    world: &World,
    swarm: Entity,
    members: &[Entity],
    metrics: &SwarmMetrics,
) -> Option<f32> {
    let positions: Vec<Vect> = members
        .iter()
        .filter_map(|&r| world.get::<Transform>(r).map(|t| position(t.translation)))
        .collect();
    let template = world.get::<FormationTemplate>(swarm).filter(|t| t.0.len() == positions.len());
    let reference = match template {
        Some(t) => t.pair_distances(),
        None => metrics.reference.clone()?,
    };
    let desired = world.get::<crate::plugin::Swarm>(swarm)?.controllers.internal.desired_distance;
    Some(crate::plugin::distortion(&positions, &reference, desired))
}

/// One contact episode.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct EpisodeReport {
    /// `inter`, `intra`, `obstacle` or `wall`.
    pub kind: ContactKind,
    /// The robot, as `swarm/index`.
    pub robot: String,
    /// The other robot (`swarm/index`), or `obstacle` / `wall`.
    pub other: String,
    /// First step touching.
    pub start_step: u64,
    /// Its time.
    pub start_time: f32,
    /// First step no longer touching (null: still touching at the end).
    pub end_step: Option<u64>,
    /// Its time.
    pub end_time: Option<f32>,
    /// Largest overlap.
    pub max_penetration: f32,
}

/// The version of `report.json`'s format: 4 since each swarm has `max_stall` and `left_behind`
/// and the report its `provenance`;
/// 3 since each swarm has `final_shape_error`; 2 since
/// each swarm's `min_clearance` became an object with its time, pair and `exact` flag (1: a
/// bare number, no `schema_version`).
pub const REPORT_SCHEMA_VERSION: u32 = 4;

/// `report.json`: deterministic, no wall-clock numbers. Reads back with serde
/// (`serde_json::from_str::<Report>`).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Report {
    /// The format's version ([`REPORT_SCHEMA_VERSION`]); readers should check it.
    pub schema_version: u32,
    /// Scene name.
    pub scene: String,
    /// Seed.
    pub seed: u64,
    /// Physics steps run.
    pub steps: u64,
    /// Seconds per step.
    pub dt: f32,
    /// Simulated seconds.
    pub simulated_seconds: f32,
    /// The verdict.
    pub verdict: Verdict,
    /// Per swarm.
    pub swarms: Vec<SwarmReport>,
    /// Smallest inter-swarm clearance.
    pub min_clearance: Option<ClearanceReport>,
    /// Every contact episode.
    pub contacts: Vec<EpisodeReport>,
    /// Times a robot's force came out NaN or infinite and was replaced by zero.
    pub non_finite_forces: u64,
    /// What produced the report.
    #[serde(default)]
    pub provenance: Provenance,
}

/// What produced a report: the crate's version, the controller that steered and a digest
/// of the scene as resolved (every default filled in) with the run's overrides, so two
/// reports from different scene contents or controllers cannot be taken for one another.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct Provenance {
    /// This crate's version.
    pub crate_version: String,
    /// The commit the program that ran it was built from, where it knows (the command line
    /// records its build's `git rev-parse HEAD`, with `-dirty` for uncommitted changes; the
    /// library alone leaves it `None`, and `report.json` then leaves it out).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub git_commit: Option<String>,
    /// The controller's command-line name (`fuzzy`, `orca`, `orca-tracking`, `none`).
    pub controller: String,
    /// The model the scene's defaults came from: `crate` or `paper`.
    pub profile: String,
    /// FNV-1a (64 bits, hex) of the debug form of the resolved scene as the run played it
    /// ([`RunOptions::played`]): the same for the same scene contents under one crate version.
    pub scene_hash: String,
}

impl Provenance {
    /// The provenance of a run of `scene` as `options` change it.
    pub fn of(scene: &SwarmScene, options: &RunOptions) -> Self {
        let played = options.played(scene);
        let hash = fnv1a(format!("{played:?}").as_bytes());
        let controller = played.controller;
        Self {
            crate_version: env!("CARGO_PKG_VERSION").into(),
            git_commit: None,
            controller: super::controller_name(&controller).into(),
            profile: scene.profile.name().into(),
            scene_hash: format!("{hash:016x}"),
        }
    }
}

/// FNV-1a, 64 bits: the digest of [`Provenance::scene_hash`] and of a sweep's outcomes.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut hash = 0xcbf2_9ce4_8422_2325u64;
    for &b in bytes {
        hash = (hash ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
    }
    hash
}

/// Everything a run produced.
#[derive(Debug, Clone)]
pub struct RunOutput {
    /// The report.
    pub report: Report,
    /// The bounded copies of the run the plots are drawn from, and the last state.
    pub recording: Recording,
    /// The run was stopped before its end (its outputs should not be written).
    pub interrupted: bool,
    /// Where the time went, when asked for.
    pub timings: Option<Timings>,
}

fn clearance_report(c: &Clearance, name: &dyn Fn(Entity) -> String) -> ClearanceReport {
    ClearanceReport {
        value: c.value,
        time: c.time,
        robots: c.robots.map(|(a, b)| [name(a), name(b)]),
        exact: c.exact,
    }
}

/// Runs a scene headless to its end, keeping nothing of `trajectories.csv` (see
/// [`run_scene_to`]).
pub fn run_scene(scene: &SwarmScene, options: &RunOptions) -> RunOutput {
    match run_scene_to(scene, options, &mut std::io::sink()) {
        Ok(run) => run,
        Err(e) => unreachable!("writing to a sink failed: {e}"),
    }
}

/// Runs a scene headless to its end, streaming `trajectories.csv` to `csv` and keeping
/// nothing of `metrics.csv` (see [`run_scene_into`]).
pub fn run_scene_to(
    scene: &SwarmScene,
    options: &RunOptions,
    csv: &mut dyn std::io::Write,
) -> std::io::Result<RunOutput> {
    run_scene_into(scene, options, RunSinks { trajectories: csv, metrics: &mut std::io::sink() })
}

/// Where a run streams its recorded steps (every `time.record_every` steps, and the last).
pub struct RunSinks<'a> {
    /// `trajectories.csv`: [`TRAJECTORY_HEADER`](super::TRAJECTORY_HEADER)'s columns, a row
    /// per robot.
    pub trajectories: &'a mut dyn std::io::Write,
    /// `metrics.csv`: a row per swarm ([`METRICS_HEADER`](super::METRICS_HEADER) names the
    /// columns).
    pub metrics: &'a mut dyn std::io::Write,
}

/// The threads a run of `scene` takes where [`RunOptions::threads`] is `None`: one where its
/// swarms' internal-force pairs stay below the forces set's parallel threshold (a crowd of
/// small swarms, the paper's scenes), `None` (one per core) otherwise. Measured on two cores
/// (`docs/performance.md`): one thread ran the paper's three swarms 1.7 times as fast and the
/// crowds (whose avoidance pairs can still reach the threshold) as fast or a little faster,
/// since Bevy's own parallel loops pay their hand-offs every frame.
fn run_threads(scene: &SwarmScene) -> Option<usize> {
    let pairs: usize =
        scene.swarms.iter().map(|s| s.positions.len()).map(|n| n * n.saturating_sub(1) / 2).sum();
    (pairs < crate::plugin::PARALLEL_PAIRS).then_some(1)
}

/// Runs a scene headless to its end: builds the app (Rapier, [`SwarmPlugins`],
/// [`SwarmMetricsPlugin`]), steps it, streams the recorded steps' rows to `sinks` as it goes,
/// and collects the report from the plugins' resources and components.
pub fn run_scene_into(
    scene: &SwarmScene,
    options: &RunOptions,
    sinks: RunSinks,
) -> std::io::Result<RunOutput> {
    let duration = options.duration.unwrap_or(scene.time.duration);
    let steps = (f64::from(duration) / f64::from(scene.time.dt)).round() as u64;
    let mut app = crate::harness::headless_app_with_threads(
        scene.time.dt,
        scene.time.substeps,
        SwarmPlugins::default(),
        options.threads.or(run_threads(scene)),
    );
    let record_every = scene.time.record_every.max(1) as u64;
    app.add_plugins(SwarmMetricsPlugin::default())
        .insert_resource(MetricsSettings { settle: scene.time.settle, sample_every: record_every });
    if options.timings {
        app.add_plugins(crate::plugin::SwarmTimingsPlugin::default());
    }
    let swarm_entities = spawn_scene(app.world_mut(), scene);
    if let Some(routing) = options.routing {
        app.world_mut().insert_resource(routing);
    }
    if let Some(controller) = options.controller {
        app.world_mut().insert_resource(controller);
    }
    app.finish();
    app.cleanup();
    let robots: Vec<Vec<Entity>> = swarm_entities
        .iter()
        .map(|&e| {
            app.world().get::<SwarmMembers>(e).map(|m| m.robots().to_vec()).unwrap_or_default()
        })
        .collect();
    let names = scene.swarms.iter().map(|s| s.name.clone()).collect();
    let goals = scene.swarms.iter().map(|s| s.goal).collect();
    let mut recorder = Recorder::new(
        sinks.trajectories,
        sinks.metrics,
        (names, goals),
        robots.iter().map(Vec::len).sum(),
    )?;
    let states = |world: &World| -> Vec<Vec<(Vect, Vect)>> {
        robots
            .iter()
            .map(|swarm| {
                swarm
                    .iter()
                    .map(|&r| {
                        let p = world
                            .get::<Transform>(r)
                            .map_or(Vect::ZERO, |t| position(t.translation));
                        let v = world.get::<Velocity>(r).map_or(Vect::ZERO, |v| v.linear);
                        (p, v)
                    })
                    .collect()
            })
            .collect()
    };
    let snapshot_steps: Vec<u64> = (0..=4).map(|k| steps * k / 4).collect();
    let started = std::time::Instant::now();
    for step in 0..=steps {
        if step > 0 {
            crate::harness::step_app(&mut app);
            if let Some(progress) = options.progress {
                progress(step, steps);
            }
            if options.stop.is_some_and(|s| s.load(std::sync::atomic::Ordering::Relaxed)) {
                return Ok(RunOutput {
                    report: empty_report(scene, steps, options),
                    recording: recorder.finish(Vec::new())?,
                    interrupted: true,
                    timings: None,
                });
            }
        }
        let record = step % record_every == 0 || step == steps;
        let snapshot = snapshot_steps.contains(&step);
        if !(record || snapshot) {
            continue;
        }
        let world = app.world();
        let now = states(world);
        let t = (step as f64 * f64::from(scene.time.dt)) as f32;
        if record {
            let ledger = world.resource::<ContactLedger>();
            // The ledger's clearances are in its query's order, usually the scene's: read in
            // place where they are, through a map otherwise.
            let last = &ledger.last_swarm_clearance;
            let in_order = last.len() == swarm_entities.len()
                && last.iter().zip(&swarm_entities).all(|((e, _), s)| e == s);
            let gaps: std::collections::HashMap<Entity, (f32, bool)> = match in_order {
                true => Default::default(),
                false => last.iter().map(|(e, c)| (*e, (c.value, c.exact))).collect(),
            };
            let samples: Vec<SwarmSample> = swarm_entities
                .iter()
                .enumerate()
                .map(|(k, &e)| SwarmSample {
                    clearance: match in_order {
                        true => Some((last[k].1.value, last[k].1.exact)),
                        false => gaps.get(&e).copied(),
                    },
                    distortion: world.get::<SwarmMetrics>(e).map_or(0.0, |m| m.distortion),
                })
                .collect();
            let clearance = ledger.last_clearance.map(|c| c.value);
            recorder.record(t, &now, clearance, &samples)?;
        }
        if snapshot {
            recorder.snapshot(t, &now);
        }
    }

    let wall = started.elapsed().as_secs_f64();
    let world = app.world();
    let timings = world.get_resource::<crate::plugin::StepTimings>().map(|t| {
        let (s, c, p) =
            (t.swarm_forces.as_secs_f64(), t.contacts.as_secs_f64(), t.physics.as_secs_f64());
        Timings {
            steps,
            wall_seconds: wall,
            sets: TimingSets {
                swarm_forces: s,
                contacts: c,
                physics: p,
                other: (wall - s - c - p).max(0.0),
            },
        }
    });
    let ledger = world.resource::<ContactLedger>();
    let index_of = |robot: Entity| -> String {
        for (s, members) in robots.iter().enumerate() {
            if let Some(k) = members.iter().position(|&r| r == robot) {
                return format!("{}/{k}", scene.swarms[s].name);
            }
        }
        "unknown".into()
    };
    let mut out = RunOutput {
        report: empty_report(scene, steps, options),
        recording: recorder.finish(states(world))?,
        interrupted: false,
        timings,
    };
    let mut all_arrived = true;
    for ((spec, &entity), members) in scene.swarms.iter().zip(&swarm_entities).zip(&robots) {
        let state = world.get::<SwarmState>(entity).copied().unwrap_or_default();
        let metrics = world.get::<SwarmMetrics>(entity).cloned().unwrap_or_default();
        all_arrived &= state.arrived_at.is_some();
        out.report.swarms.push(SwarmReport {
            name: spec.name.clone(),
            robots: members.len(),
            arrived_at: state.arrived_at,
            final_goal_distance: metrics.centroid.unwrap_or(state.centroid).distance(spec.goal),
            min_clearance: ledger
                .swarm_min_clearance
                .get(&entity)
                .map(|c| clearance_report(c, &index_of)),
            max_formation_distortion: metrics.max_distortion,
            final_shape_error: final_shape_error(world, entity, members, &metrics),
            path_length: metrics.path_length as f32,
            max_speed: metrics.max_speed,
            contacts: ledger.swarm_counts(entity),
            max_stall: metrics.max_stall,
            left_behind: left_behind(world, (entity, &spec.name), spec.goal, members),
        });
    }
    let c = ledger.counts;
    out.report.non_finite_forces = world.resource::<crate::plugin::NonFiniteForces>().zeroed;
    out.report.simulated_seconds = world.resource::<crate::plugin::SwarmClock>().seconds();
    out.report.verdict = Verdict {
        all_arrived,
        inter_swarm_contacts: c.inter,
        intra_swarm_contacts: c.intra,
        obstacle_contacts: c.obstacle,
        wall_contacts: c.wall,
        passed: all_arrived && c.total() == 0,
    };
    out.report.min_clearance = ledger.min_clearance.map(|m| clearance_report(&m, &index_of));
    out.report.contacts = ledger
        .episodes
        .iter()
        .map(|e| EpisodeReport {
            kind: e.kind,
            robot: index_of(e.robot),
            other: match e.kind {
                ContactKind::Inter | ContactKind::Intra => index_of(e.other),
                ContactKind::Obstacle => "obstacle".into(),
                ContactKind::Wall => "wall".into(),
            },
            start_step: e.start_step,
            start_time: e.start_time,
            end_step: e.end_step,
            end_time: e.end_time,
            max_penetration: e.max_penetration,
        })
        .collect();
    Ok(out)
}

/// A report with the scene's identity and nothing measured yet.
fn empty_report(scene: &SwarmScene, steps: u64, options: &RunOptions) -> Report {
    Report {
        schema_version: REPORT_SCHEMA_VERSION,
        scene: scene.name.clone(),
        seed: scene.seed,
        steps,
        dt: scene.time.dt,
        simulated_seconds: 0.0,
        verdict: Verdict {
            all_arrived: false,
            inter_swarm_contacts: 0,
            intra_swarm_contacts: 0,
            obstacle_contacts: 0,
            wall_contacts: 0,
            passed: false,
        },
        swarms: Vec::new(),
        min_clearance: None,
        contacts: Vec::new(),
        non_finite_forces: 0,
        provenance: Provenance::of(scene, options),
    }
}
