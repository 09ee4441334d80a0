use bevy::prelude::*;
use bevy_rapier2d::prelude::Velocity;
use serde::Serialize;

use crate::plugin::{
    Clearance, ContactCounts, ContactKind, ContactLedger, FuzzySwarmPlugin, SwarmMembers, SwarmState,
};
use crate::scene::{Scene, spawn_scene};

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
    pub controller: Option<crate::plugin::SwarmController>,
    /// Limits Bevy's task pools to this many threads (the first run of a process fixes
    /// them; results are the same for any count).
    pub threads: Option<usize>,
}

/// `timings.json`: wall seconds per phase (never part of the deterministic report).
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Timings {
    /// Steps run.
    pub steps: u64,
    /// Wall seconds of the whole run loop.
    pub wall_seconds: f64,
    /// Wall seconds per phase.
    pub sets: TimingSets,
}

/// Wall seconds spent in each phase.
#[derive(Debug, Clone, Serialize, PartialEq)]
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
#[derive(Debug, Clone, Serialize, PartialEq)]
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
#[derive(Debug, Clone, Serialize, PartialEq)]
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
#[derive(Debug, Clone, Serialize, PartialEq)]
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
    /// Length of the centroid's path.
    pub path_length: f32,
    /// Fastest robot speed seen.
    pub max_speed: f32,
    /// Contact episodes by kind.
    pub contacts: ContactCounts,
}

/// One contact episode.
#[derive(Debug, Clone, Serialize, PartialEq)]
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

/// `report.json`: deterministic, no wall-clock numbers.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Report {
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
}

/// Everything a run produced.
#[derive(Debug, Clone)]
pub struct RunOutput {
    /// The report.
    pub report: Report,
    /// `trajectories.csv` rows: `t, swarm, robot, x, y, vx, vy`.
    pub trajectories: Vec<(f32, usize, usize, Vec2, Vec2)>,
    /// Robot positions per swarm at a few times, for `snapshots.png`.
    pub snapshots: Vec<(f32, Vec<Vec<Vec2>>)>,
    /// `(t, min clearance, distortion per swarm)` at each recorded step.
    pub series: Vec<(f32, Option<f32>, Vec<f32>)>,
    /// The run was stopped before its end (its outputs should not be written).
    pub interrupted: bool,
    /// Where the time went, when asked for.
    pub timings: Option<Timings>,
}

struct SwarmTrack {
    entity: Entity,
    robots: Vec<Entity>,
    reference: Option<Vec<f32>>,
    last_centroid: Vec2,
    path_length: f64,
    max_speed: f32,
    max_distortion: f32,
}

/// RMS over robot pairs of `(|p_i − p_j| − reference_ij) / σ*` (DESIGN §7).
fn distortion(positions: &[Vec2], reference: &[f32], desired: f32) -> f32 {
    let mut sum = 0.0f64;
    let mut k = 0;
    for i in 0..positions.len() {
        for j in i + 1..positions.len() {
            let e = (positions[i].distance(positions[j]) - reference[k]) / desired;
            sum += f64::from(e * e);
            k += 1;
        }
    }
    if k == 0 { 0.0 } else { (sum / k as f64).sqrt() as f32 }
}

fn pair_distances(positions: &[Vec2]) -> Vec<f32> {
    let mut out = Vec::with_capacity(positions.len() * positions.len().saturating_sub(1) / 2);
    for i in 0..positions.len() {
        for j in i + 1..positions.len() {
            out.push(positions[i].distance(positions[j]));
        }
    }
    out
}

fn clearance_report(c: &Clearance, name: &dyn Fn(Entity) -> String) -> ClearanceReport {
    ClearanceReport {
        value: c.value,
        time: c.time,
        robots: c.robots.map(|(a, b)| [name(a), name(b)]),
        exact: c.exact,
    }
}

/// Runs a scene headless to its end and computes every metric of DESIGN §7 as it goes.
pub fn run_scene(scene: &Scene, options: &RunOptions) -> RunOutput {
    let duration = options.duration.unwrap_or(scene.time.duration);
    let steps = (f64::from(duration) / f64::from(scene.time.dt)).round() as u64;
    let mut app = crate::harness::headless_app_with_threads(
        scene.time.dt,
        scene.time.substeps,
        FuzzySwarmPlugin::default(),
        options.threads,
    );
    if options.timings {
        app.add_plugins(crate::plugin::StepTimingsPlugin::default());
    }
    let swarm_entities = spawn_scene(app.world_mut(), scene);
    if let Some(controller) = options.controller {
        app.world_mut().insert_resource(controller);
    }
    app.finish();
    app.cleanup();

    let mut tracks: Vec<SwarmTrack> = swarm_entities
        .iter()
        .zip(&scene.swarms)
        .map(|(&entity, s)| SwarmTrack {
            entity,
            robots: app
                .world()
                .get::<SwarmMembers>(entity)
                .map(|m| m.robots().to_vec())
                .unwrap_or_default(),
            reference: None,
            last_centroid: crate::model::centroid(
                &s.positions.iter().map(|p| nalgebra::Vector2::new(p.x, p.y)).collect::<Vec<_>>(),
            )
            .map_or(s.goal, |c| Vec2::new(c.x, c.y)),
            path_length: 0.0,
            max_speed: 0.0,
            max_distortion: 0.0,
        })
        .collect();
    let index_of = |robot: Entity, tracks: &[SwarmTrack]| -> String {
        for (s, t) in tracks.iter().enumerate() {
            if let Some(k) = t.robots.iter().position(|&r| r == robot) {
                return format!("{}/{k}", scene.swarms[s].name);
            }
        }
        "unknown".into()
    };

    let record_every = scene.time.record_every.max(1) as u64;
    let snapshot_steps: Vec<u64> = (0..=4).map(|k| steps * k / 4).collect();
    let mut out = RunOutput {
        report: Report {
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
        },
        trajectories: Vec::new(),
        snapshots: Vec::new(),
        series: Vec::new(),
        interrupted: false,
        timings: None,
    };
    let mut positions: Vec<Vec2> = Vec::new();
    let started = std::time::Instant::now();
    for step in 0..=steps {
        if step > 0 {
            crate::harness::step_app(&mut app);
            if let Some(progress) = options.progress {
                progress(step, steps);
            }
            if options.stop.is_some_and(|s| s.load(std::sync::atomic::Ordering::Relaxed)) {
                out.interrupted = true;
                return out;
            }
        }
        let t = (step as f64 * f64::from(scene.time.dt)) as f32;
        let record = step % record_every == 0 || step == steps;
        let settled = t + 1e-6 >= scene.time.settle;
        let mut distortions = Vec::with_capacity(tracks.len());
        let mut snapshot = Vec::new();
        for (s, track) in tracks.iter_mut().enumerate() {
            let world = app.world();
            positions.clear();
            for (k, &robot) in track.robots.iter().enumerate() {
                let p =
                    world.get::<Transform>(robot).map_or(Vec2::ZERO, |t| t.translation.truncate());
                let v = world.get::<Velocity>(robot).map_or(Vec2::ZERO, |v| v.linear);
                positions.push(p);
                track.max_speed = track.max_speed.max(v.length());
                if record {
                    out.trajectories.push((t, s, k, p, v));
                }
            }
            if step > 0 {
                // The swarm's state is computed before the step: use the positions after it.
                let centroid =
                    positions.iter().copied().sum::<Vec2>() / positions.len().max(1) as f32;
                track.path_length += f64::from(centroid.distance(track.last_centroid));
                track.last_centroid = centroid;
            }
            if record {
                let d = match (&track.reference, settled) {
                    (None, true) => {
                        track.reference = Some(pair_distances(&positions));
                        0.0
                    }
                    (Some(reference), _) => distortion(
                        &positions,
                        reference,
                        scene.swarms[s].controllers.internal.desired_distance,
                    ),
                    (None, false) => 0.0,
                };
                track.max_distortion = track.max_distortion.max(d);
                distortions.push(d);
            }
            if snapshot_steps.contains(&step) {
                snapshot.push(positions.clone());
            }
        }
        if record {
            let ledger = app.world().resource::<ContactLedger>();
            out.series.push((t, ledger.last_clearance.map(|c| c.value), distortions));
        }
        if !snapshot.is_empty() && out.snapshots.last().is_none_or(|(st, _)| *st != t) {
            out.snapshots.push((t, snapshot));
        }
    }

    let wall = started.elapsed().as_secs_f64();
    let world = app.world();
    if let Some(t) = world.get_resource::<crate::plugin::StepTimings>() {
        let (s, c, p) =
            (t.swarm_forces.as_secs_f64(), t.contacts.as_secs_f64(), t.physics.as_secs_f64());
        out.timings = Some(Timings {
            steps,
            wall_seconds: wall,
            sets: TimingSets {
                swarm_forces: s,
                contacts: c,
                physics: p,
                other: (wall - s - c - p).max(0.0),
            },
        });
    }
    let ledger = world.resource::<ContactLedger>();
    let mut all_arrived = true;
    for (s, track) in tracks.iter().enumerate() {
        let spec = &scene.swarms[s];
        let state = world.get::<SwarmState>(track.entity).copied().unwrap_or_default();
        all_arrived &= state.arrived_at.is_some();
        out.report.swarms.push(SwarmReport {
            name: spec.name.clone(),
            robots: track.robots.len(),
            arrived_at: state.arrived_at,
            final_goal_distance: track.last_centroid.distance(spec.goal),
            min_clearance: ledger
                .swarm_min_clearance
                .get(&track.entity)
                .map(|c| clearance_report(c, &|r| index_of(r, &tracks))),
            max_formation_distortion: track.max_distortion,
            path_length: track.path_length as f32,
            max_speed: track.max_speed,
            contacts: ledger.swarm_counts(track.entity),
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
    out.report.min_clearance =
        ledger.min_clearance.map(|m| clearance_report(&m, &|r| index_of(r, &tracks)));
    out.report.contacts = ledger
        .episodes
        .iter()
        .map(|e| EpisodeReport {
            kind: e.kind,
            robot: index_of(e.robot, &tracks),
            other: match e.kind {
                ContactKind::Inter | ContactKind::Intra => index_of(e.other, &tracks),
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
    out
}
