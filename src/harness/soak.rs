//! A game-like soak: swarms sent to new goals again and again in a walled level, obstacles that
//! move, robots that join and leave, for as long as asked, with what the plugin holds in memory
//! sampled as it goes.
//!
//! ```
//! use bevy_fuzzy_swarm::harness::soak::{Soak, SoakSettings};
//! use bevy_fuzzy_swarm::prelude::*;
//!
//! let settings = SoakSettings { seconds: 20.0, retention: EpisodeRetention::Last(50), ..Default::default() };
//! let figures = Soak::new(settings).run();
//! assert!(figures.samples.iter().all(|s| s.episodes_kept <= 50 + s.active_pairs));
//! ```

use bevy::prelude::*;
use bevy_rapier2d::prelude::*;

use super::SwarmTestApp;
use crate::prelude::*;

/// What the soak plays.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SoakSettings {
    /// Simulated seconds to play.
    pub seconds: f32,
    /// What the contact ledger keeps ([`ContactSettings::retention`]).
    pub retention: EpisodeRetention,
    /// The number of swarms.
    pub swarms: usize,
    /// Robots each swarm starts with.
    pub robots: usize,
    /// Seconds between new goals for each swarm (staggered across the swarms).
    pub new_goal_every: f32,
    /// Seconds between one robot leaving a swarm and one joining another.
    pub churn_every: f32,
    /// Seconds between moves of the fixed obstacle (a patrolling one moves all the time).
    pub move_obstacle_every: f32,
    /// Seconds between samples.
    pub sample_every: f32,
    /// Seed of the goals and of which robots join and leave.
    pub seed: u64,
}

impl Default for SoakSettings {
    fn default() -> Self {
        Self {
            seconds: 1800.0,
            retention: EpisodeRetention::All,
            swarms: 6,
            robots: 8,
            new_goal_every: 45.0,
            churn_every: 5.0,
            move_obstacle_every: 60.0,
            sample_every: 60.0,
            seed: 1,
        }
    }
}

/// One sample of what the run holds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SoakSample {
    /// Simulated seconds.
    pub time: f32,
    /// Episodes started so far.
    pub episodes_started: usize,
    /// Episodes the ledger keeps.
    pub episodes_kept: usize,
    /// Pairs in contact now.
    pub active_pairs: usize,
    /// Entities in the world.
    pub entities: usize,
    /// Robots in the world.
    pub robots: usize,
    /// The process's resident memory in bytes (Linux's `/proc/self/statm`; `None` elsewhere).
    pub resident_bytes: Option<u64>,
}

/// What a soak measured.
#[derive(Debug, Clone)]
pub struct SoakFigures {
    /// One sample every `sample_every` seconds, the last at the end.
    pub samples: Vec<SoakSample>,
    /// The ledger at the end.
    pub ledger: ContactLedger,
    /// [`ContactStarted`] and [`ContactEnded`] messages read over the run.
    pub messages: (usize, usize),
    /// Arrivals announced ([`SwarmArrived`]).
    pub arrivals: usize,
    /// Goals given, the first ones included.
    pub goals: usize,
    /// Robots that joined and left after the start.
    pub churned: usize,
}

/// The messages and events the soak counts, read every step.
#[derive(Resource, Default)]
struct Heard {
    started: usize,
    ended: usize,
    arrivals: usize,
}

fn hear(
    mut started: MessageReader<ContactStarted>,
    mut ended: MessageReader<ContactEnded>,
    mut arrived: MessageReader<SwarmArrived>,
    mut heard: ResMut<Heard>,
) {
    heard.started += started.read().count();
    heard.ended += ended.read().count();
    heard.arrivals += arrived.read().count();
}

/// A small deterministic generator (SplitMix64), so the soak needs no random crate.
struct Draws(u64);

impl Draws {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// A number in `[0, 1)`.
    fn unit(&mut self) -> f32 {
        (self.next() >> 40) as f32 / (1u64 << 24) as f32
    }

    /// A point of the level away from its walls.
    fn point(&mut self) -> Vec2 {
        Vec2::new(
            MARGIN + self.unit() * (SIZE - 2.0 * MARGIN),
            MARGIN + self.unit() * (SIZE - 2.0 * MARGIN),
        )
    }
}

/// The level's side.
const SIZE: f32 = 1000.0;
/// How far goals and new robots keep from the walls.
const MARGIN: f32 = 120.0;
/// Physics step.
const DT: f32 = 0.02;

/// The soak: a headless app and what it plays.
pub struct Soak {
    sim: SwarmTestApp,
    settings: SoakSettings,
    swarms: Vec<Entity>,
    obstacle: Entity,
    draws: Draws,
}

impl Soak {
    /// The level: four walls, a fixed block, a patrolling block, and the swarms at their
    /// first goals' far side.
    pub fn new(settings: SoakSettings) -> Self {
        let mut sim = SwarmTestApp::new(DT);
        sim.world_mut().resource_mut::<ContactSettings>().retention = settings.retention;
        sim.world_mut().init_resource::<Heard>();
        sim.app.add_systems(Last, hear);
        let half = SIZE / 2.0;
        for (center, size) in [
            (Vec2::new(half, -10.0), Vec2::new(SIZE, 20.0)),
            (Vec2::new(half, SIZE + 10.0), Vec2::new(SIZE, 20.0)),
            (Vec2::new(-10.0, half), Vec2::new(20.0, SIZE)),
            (Vec2::new(SIZE + 10.0, half), Vec2::new(20.0, SIZE)),
        ] {
            sim.spawn_wall(center, size);
        }
        let obstacle = sim.spawn_circle_obstacle(Vec2::new(half, half), 60.0);
        let lap = [Vec2::new(250.0, 250.0), Vec2::new(750.0, 250.0), Vec2::new(750.0, 750.0)];
        sim.world_mut().spawn((
            Obstacle,
            Patrol::new(lap, 40.0),
            Collider::cuboid(30.0, 30.0),
            Transform::from_translation(lap[0].extend(0.0)),
        ));
        let mut draws = Draws(settings.seed);
        let mut swarms = Vec::new();
        for k in 0..settings.swarms {
            let at = Vec2::new(160.0 + 130.0 * (k % 6) as f32, 160.0 + 640.0 * (k / 6 % 2) as f32);
            let positions =
                (0..settings.robots).map(|i| at + Vec2::new((i % 3) as f32, (i / 3) as f32) * 30.0);
            let spec = SwarmSpec::new(format!("s{k}"), draws.point()).with_positions(positions);
            swarms.push(sim.spawn_swarm(spec));
        }
        Self { sim, settings, swarms, obstacle, draws }
    }

    /// The app, for anything the soak does not sample.
    pub fn app(&mut self) -> &mut SwarmTestApp {
        &mut self.sim
    }

    /// Plays the soak to its end.
    pub fn run(mut self) -> SoakFigures {
        let s = self.settings;
        let steps = (s.seconds / DT).round() as u64;
        let every = |seconds: f32| ((seconds / DT).round() as u64).max(1);
        let (goal_every, churn_every) = (every(s.new_goal_every), every(s.churn_every));
        let (move_every, sample_every) = (every(s.move_obstacle_every), every(s.sample_every));
        let mut figures = SoakFigures {
            samples: Vec::new(),
            ledger: ContactLedger::default(),
            messages: (0, 0),
            arrivals: 0,
            goals: self.swarms.len(),
            churned: 0,
        };
        let stagger = goal_every / self.swarms.len().max(1) as u64;
        for step in 1..=steps {
            for (k, &swarm) in self.swarms.iter().enumerate() {
                if (step + k as u64 * stagger).is_multiple_of(goal_every) {
                    let goal = self.draws.point();
                    self.sim.world_mut().get_mut::<Swarm>(swarm).expect("a swarm").goal = goal;
                    figures.goals += 1;
                }
            }
            if step.is_multiple_of(churn_every) {
                figures.churned += self.churn();
            }
            if step.is_multiple_of(move_every) {
                let to = self.draws.point();
                let mut obstacle = self.sim.world_mut().entity_mut(self.obstacle);
                obstacle.insert(Transform::from_translation(to.extend(0.0)));
            }
            self.sim.step();
            if step.is_multiple_of(sample_every) || step == steps {
                figures.samples.push(self.sample(step));
            }
        }
        let heard = self.sim.world().resource::<Heard>();
        figures.messages = (heard.started, heard.ended);
        figures.arrivals = heard.arrivals;
        figures.ledger = self.sim.ledger().clone();
        figures
    }

    /// One robot leaves a swarm (despawned) and one joins another, at a free point beside
    /// that swarm's centroid: 1 when both happened.
    fn churn(&mut self) -> usize {
        let n = self.swarms.len();
        let from = self.swarms[(self.draws.next() % n as u64) as usize];
        let to = self.swarms[(self.draws.next() % n as u64) as usize];
        let robots = self.sim.robots(from);
        if robots.len() < 2 {
            return 0;
        }
        let leaving = robots[(self.draws.next() % robots.len() as u64) as usize];
        self.sim.world_mut().entity_mut(leaving).despawn();
        let state = self.sim.state(to);
        let away = Vec2::from_angle(self.draws.unit() * std::f32::consts::TAU);
        let at = state.centroid + away * (state.radius + 40.0);
        let at = at.clamp(Vec2::splat(MARGIN), Vec2::splat(SIZE - MARGIN));
        let robot = self.sim.world().get::<Robot>(robots[0]).copied().unwrap_or_default();
        self.sim.world_mut().spawn((
            robot,
            MemberOf(to),
            Transform::from_translation(at.extend(0.0)),
        ));
        1
    }

    fn sample(&mut self, step: u64) -> SoakSample {
        let world = self.sim.world_mut();
        let robots = world.query::<&Robot>().iter(world).count();
        let entities = world.query::<Entity>().iter(world).count();
        let ledger = world.resource::<ContactLedger>();
        SoakSample {
            time: step as f32 * DT,
            episodes_started: ledger.started(),
            episodes_kept: ledger.episodes.len(),
            active_pairs: world.resource::<ActiveContacts>().len(),
            entities,
            robots,
            resident_bytes: resident_bytes(),
        }
    }
}

/// The process's resident memory (Linux), in bytes.
fn resident_bytes() -> Option<u64> {
    let statm = std::fs::read_to_string("/proc/self/statm").ok()?;
    let pages: u64 = statm.split_whitespace().nth(1)?.parse().ok()?;
    Some(pages * 4096)
}
