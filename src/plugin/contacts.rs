//! True contacts: after every physics step, every pair of colliders that could be within
//! the contact tolerance is checked on the post-step positions.
//!
//! A **contact** is a pair of colliders, at least one of them a [`Robot`], at distance at
//! most the contact tolerance ([`ContactSettings::relative_tolerance`] × the smaller robot
//! radius; penetration counts) in the state after a physics step. Rapier's
//! `CollisionEvent`s are not used: `Started` also fires for speculative contacts (pairs only
//! predicted to touch), and it comes late or never for a pair that closes faster than
//! Rapier's prediction distance in one step, because the narrow phase runs on the positions
//! before the step. Instead, [`detect_contacts`] runs after each step:
//!
//! - inter-swarm pairs come from the clearance measurement on the same robots
//!   ([`ClearanceGrid`](super::clearance)), which measures every inter-swarm pair within its
//!   horizon (at least four robot radii) on a grid of the post-step positions;
//! - pairs inside a swarm come from a hashed grid of the swarm's robots
//!   ([`ContactGrid`](super::contact_grid)), searched only while a lower bound of the
//!   swarm's smallest gap may be within the tolerance: the bound is renewed by each search
//!   and shrinks every step by twice the largest motion of a robot relative to the swarm's
//!   mean motion (a gap closes by at most the relative motion of its two robots), so a
//!   formation that holds is searched only every few hundred steps;
//! - robot–static pairs (every collider that is not a robot or a `Sensor`) are measured
//!   with parry's exact contact query when the robot is within the tolerance of the
//!   collider's bounding box; each robot keeps a lower bound of its gap to every static
//!   collider, shrunk by its motion, and is measured again only when that bound may be
//!   within the tolerance (or a static collider moved, appeared or went).
//!
//! Robot pairs' gaps are `|p_i − p_j| − (r_i + r_j)` (robots are balls of
//! [`Robot::radius`]), the one expression the clearance uses too, so the clearance and the
//! ledger never disagree about a pair. The bounds allow for `f32` rounding at the robots'
//! coordinates.
//!
//! What is not seen: an overlap that begins and ends between two physics steps (a robot
//! crossing another within one step). Robots fast enough to do that get CCD, and
//! `fuzzy-swarm check` warns with the `substeps` that would make every step shorter than a
//! radius of travel.

use crate::dim::{Vect, pose, pose_at, position};
use std::collections::{BTreeMap, VecDeque};

use crate::dim::rapier::parry::math::Pose;
use crate::dim::rapier::parry::query;
use crate::dim::rapier::parry::shape::{Ball, Shape};
use crate::dim::rapier::prelude::*;
use bevy::prelude::*;
use serde::{Deserialize, Serialize};

use super::clearance::ClearanceGrid;
use super::contact_grid::ContactGrid;
use super::obstacles::{StaticShape, collect_statics};
use super::{Robot, Swarm, SwarmClock, SwarmMembers, Wall};

/// What a robot touched.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Reflect, Serialize, Deserialize,
)]
#[serde(rename_all = "lowercase")]
pub enum ContactKind {
    /// A robot of another swarm.
    Inter,
    /// A robot of its own swarm.
    Intra,
    /// A fixed collider that is not a [`Wall`].
    Obstacle,
    /// A [`Wall`] (world bound).
    Wall,
}

/// Contact episodes counted by kind.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Reflect, Serialize, Deserialize)]
pub struct ContactCounts {
    /// Episodes between robots of different swarms.
    pub inter: u32,
    /// Episodes between robots of the same swarm.
    pub intra: u32,
    /// Episodes between a robot and an obstacle.
    pub obstacle: u32,
    /// Episodes between a robot and a wall.
    pub wall: u32,
}

impl ContactCounts {
    /// Episodes of every kind.
    pub fn total(&self) -> u32 {
        self.inter + self.intra + self.obstacle + self.wall
    }

    /// The count of one kind.
    pub fn get(&self, kind: ContactKind) -> u32 {
        match kind {
            ContactKind::Inter => self.inter,
            ContactKind::Intra => self.intra,
            ContactKind::Obstacle => self.obstacle,
            ContactKind::Wall => self.wall,
        }
    }

    fn add(&mut self, kind: ContactKind) {
        match kind {
            ContactKind::Inter => self.inter += 1,
            ContactKind::Intra => self.intra += 1,
            ContactKind::Obstacle => self.obstacle += 1,
            ContactKind::Wall => self.wall += 1,
        }
    }
}

/// One contact episode: from the first step a pair touches to the first step it no longer
/// does.
#[derive(Debug, Clone, PartialEq, Reflect)]
#[cfg_attr(feature = "serialize", derive(serde::Serialize, serde::Deserialize))]
pub struct ContactEpisode {
    /// The episode's number among every episode of the run, from 0 in the order they started:
    /// its index in [`ContactLedger::episodes`] while every episode is kept
    /// ([`EpisodeRetention::All`]).
    pub id: usize,
    /// What was touched.
    pub kind: ContactKind,
    /// The robot (for robot pairs, the one with the smaller entity).
    pub robot: Entity,
    /// The other collider: a robot, an obstacle or a wall.
    pub other: Entity,
    /// The swarm of `robot`.
    pub swarm: Entity,
    /// The swarm of `other`, when it is a robot.
    pub other_swarm: Option<Entity>,
    /// The step (1-based) after whose physics step the pair first touched; with
    /// [`PhysicsSubsteps`](super::PhysicsSubsteps), the step in which that substep ran.
    pub start_step: u64,
    /// Simulated time of the first post-step state in contact (to the substep).
    pub start_time: f32,
    /// The step after which (or in which, with substeps) the pair was first apart again
    /// (`None` while it still touches).
    pub end_step: Option<u64>,
    /// Simulated time of the first post-step state apart.
    pub end_time: Option<f32>,
    /// The largest overlap seen during the episode (0 for a touch without penetration).
    pub max_penetration: f32,
}

/// The smallest gap `|p_i − p_j| − r_i − r_j` between robots of different swarms.
#[derive(Debug, Clone, Copy, PartialEq, Reflect)]
#[cfg_attr(feature = "serialize", derive(serde::Serialize, serde::Deserialize))]
pub struct Clearance {
    /// The gap (negative while the two discs overlap).
    pub value: f32,
    /// Step at which it was seen.
    pub step: u64,
    /// Simulated time at `step`.
    pub time: f32,
    /// The two robots, when known (a lower bound has none).
    pub robots: Option<(Entity, Entity)>,
    /// `false` when every pair was beyond the clearance horizon: `value` is then a lower
    /// bound, not a measured gap.
    pub exact: bool,
}

impl Clearance {
    pub(crate) fn keep_smaller(slot: &mut Option<Clearance>, candidate: Clearance) {
        if slot.is_none_or(|c| candidate.value < c.value) {
            *slot = Some(candidate);
        }
    }
}

/// Contact accounting settings.
#[derive(Resource, Reflect, Debug, Clone, Copy, PartialEq)]
#[reflect(Resource)]
#[cfg_attr(feature = "serialize", derive(serde::Serialize, serde::Deserialize))]
pub struct ContactSettings {
    /// A pair touches when the distance between the colliders is at most this fraction of
    /// the smaller robot radius (penetration counts). Default `1e-3`.
    pub relative_tolerance: f32,
    /// Gaps below this are measured exactly every step (a grid of this cell size finds the
    /// pairs); beyond it only a lower bound is known. `None`: the largest `safe_distance` of
    /// the swarms' avoidance controllers. Either way at least four robot radii (the largest
    /// radius present); `Some(f32::INFINITY)` measures every pair exactly (quadratic cost).
    pub clearance_horizon: Option<f32>,
    /// Which episodes [`ContactLedger::episodes`] keeps once they have ended (default every
    /// one); the counts and clearances are kept whatever it says.
    pub retention: EpisodeRetention,
}

impl Default for ContactSettings {
    fn default() -> Self {
        Self { relative_tolerance: 1e-3, clearance_horizon: None, retention: EpisodeRetention::All }
    }
}

/// Which ended episodes [`ContactLedger::episodes`] keeps, so a game that runs for hours keeps
/// its memory flat. Episodes still going on are always kept (their end is not known yet), and
/// [`ContactLedger::counts`], [`ContactLedger::per_swarm`] and the clearances count every
/// episode whatever this says.
#[derive(Reflect, Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum EpisodeRetention {
    /// Every episode of the run (what reports need; memory grows with the run).
    #[default]
    All,
    /// The last `n` episodes to end, besides those still going on.
    Last(usize),
    /// Only the episodes still going on.
    Ongoing,
}

impl EpisodeRetention {
    /// How many ended episodes may be kept (`usize::MAX` for all).
    fn ended_kept(self) -> usize {
        match self {
            Self::All => usize::MAX,
            Self::Last(n) => n,
            Self::Ongoing => 0,
        }
    }
}

/// Every true contact of the run, and the minimum inter-swarm clearance.
#[derive(Resource, Reflect, Debug, Clone, Default)]
#[reflect(Resource)]
#[cfg_attr(feature = "serialize", derive(serde::Serialize, serde::Deserialize))]
pub struct ContactLedger {
    /// Episodes by kind.
    pub counts: ContactCounts,
    /// Episodes by kind for each swarm (an inter episode counts for both swarms).
    pub per_swarm: BTreeMap<Entity, ContactCounts>,
    /// The episodes kept ([`ContactSettings::retention`]; by default every one), in the
    /// order they started.
    pub episodes: VecDeque<ContactEpisode>,
    /// The smallest inter-swarm clearance of the run.
    pub min_clearance: Option<Clearance>,
    /// Each swarm's smallest clearance to robots of other swarms.
    pub swarm_min_clearance: BTreeMap<Entity, Clearance>,
    /// The inter-swarm clearance after the last step.
    pub last_clearance: Option<Clearance>,
    /// Each swarm's clearance to robots of other swarms after the last step, in no set
    /// order (empty while fewer than two swarms have robots).
    pub last_swarm_clearance: Vec<(Entity, Clearance)>,
    /// How many ended episodes [`episodes`](Self::episodes) holds.
    ended: usize,
}

impl ContactLedger {
    /// The episode with this [`id`](ContactEpisode::id), while it is kept.
    pub fn episode(&self, id: usize) -> Option<&ContactEpisode> {
        let at = self.episodes.binary_search_by_key(&id, |e| e.id).ok()?;
        self.episodes.get(at)
    }

    fn episode_mut(&mut self, id: usize) -> Option<&mut ContactEpisode> {
        let at = self.episodes.binary_search_by_key(&id, |e| e.id).ok()?;
        self.episodes.get_mut(at)
    }

    /// How many episodes have started in the run (kept or not): the next episode's id.
    pub fn started(&self) -> usize {
        self.counts.total() as usize
    }

    /// Drops the oldest ended episodes until at most `retention` allows are kept.
    fn forget_ended(&mut self, retention: EpisodeRetention) {
        let keep = retention.ended_kept();
        if self.ended <= keep {
            return;
        }
        // The oldest episodes have usually ended: drop them from the front.
        while self.ended > keep && self.episodes.front().is_some_and(|e| e.end_step.is_some()) {
            self.episodes.pop_front();
            self.ended -= 1;
        }
        if self.ended > keep {
            // One that still goes on is older than the ended ones to drop.
            let mut drop = self.ended - keep;
            self.episodes.retain(|e| match e.end_step.is_some() && drop > 0 {
                true => {
                    drop -= 1;
                    false
                }
                false => true,
            });
            self.ended = keep;
        }
    }

    /// Episodes still going on.
    pub fn active(&self) -> impl Iterator<Item = &ContactEpisode> {
        self.episodes.iter().filter(|e| e.end_step.is_none())
    }

    /// The counts of one swarm (zero if it never touched anything).
    pub fn swarm_counts(&self, swarm: Entity) -> ContactCounts {
        self.per_swarm.get(&swarm).copied().unwrap_or_default()
    }
}

/// Sent when a contact episode starts.
#[derive(Message, Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serialize", derive(serde::Serialize, serde::Deserialize))]
pub struct ContactStarted {
    /// The episode's [`id`](ContactEpisode::id) ([`ContactLedger::episode`]).
    pub episode: usize,
    /// What was touched.
    pub kind: ContactKind,
    /// The robot.
    pub robot: Entity,
    /// The other collider.
    pub other: Entity,
}

/// Sent when a contact episode ends.
#[derive(Message, Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serialize", derive(serde::Serialize, serde::Deserialize))]
pub struct ContactEnded {
    /// The episode's [`id`](ContactEpisode::id) ([`ContactLedger::episode`]).
    pub episode: usize,
    /// What was touched.
    pub kind: ContactKind,
    /// The robot.
    pub robot: Entity,
    /// The other collider.
    pub other: Entity,
}

/// Whether a [`ContactEvent`] opens or closes its episode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Reflect)]
#[cfg_attr(feature = "serialize", derive(serde::Serialize, serde::Deserialize))]
pub enum ContactPhase {
    /// The pair touched this step, and had not the step before.
    Started,
    /// The pair no longer touches.
    Ended,
}

/// A contact episode starting or ending, triggered as an entity event on the robot, on the
/// other collider, and on their swarms (once on a swarm whose two robots touched), so an
/// observer on any of them sees the contacts that concern it. The same episodes are also
/// written as the [`ContactStarted`] and [`ContactEnded`] messages.
#[derive(EntityEvent, Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serialize", derive(serde::Serialize, serde::Deserialize))]
pub struct ContactEvent {
    /// The entity the event is triggered on: the robot, the other collider or a swarm.
    #[event_target]
    pub entity: Entity,
    /// Started or ended.
    pub phase: ContactPhase,
    /// The episode's [`id`](ContactEpisode::id) ([`ContactLedger::episode`]).
    pub episode: usize,
    /// What was touched.
    pub kind: ContactKind,
    /// The robot.
    pub robot: Entity,
    /// The other collider.
    pub other: Entity,
}

/// Triggers `event` on the episode's robot, the other collider and their swarms.
fn trigger_on_each(commands: &mut Commands, episode: &ContactEpisode, event: ContactEvent) {
    let swarms = [Some(episode.swarm), episode.other_swarm.filter(|&s| s != episode.swarm)];
    let targets = [Some(episode.robot), Some(episode.other)].into_iter().chain(swarms).flatten();
    for entity in targets {
        commands.trigger(ContactEvent { entity, ..event });
    }
}

/// The pairs in contact after the last physics step, each with its episode's
/// [`id`](ContactEpisode::id).
#[derive(Resource, Default)]
pub struct ActiveContacts {
    pairs: BTreeMap<(Entity, Entity), usize>,
}

impl ActiveContacts {
    /// Pairs in contact now.
    pub fn len(&self) -> usize {
        self.pairs.len()
    }

    /// Whether no pair is in contact.
    pub fn is_empty(&self) -> bool {
        self.pairs.is_empty()
    }

    /// The pairs in contact now, each as `(smaller entity, larger entity)`, in order.
    pub fn pairs(&self) -> impl Iterator<Item = (Entity, Entity)> + '_ {
        self.pairs.keys().copied()
    }

    /// The [`id`](ContactEpisode::id) of the episode of a pair in contact now (either order);
    /// [`ContactLedger::episode`] finds it.
    pub fn episode(&self, a: Entity, b: Entity) -> Option<usize> {
        self.pairs.get(&ordered(a, b)).copied()
    }
}

pub(crate) fn ordered(a: Entity, b: Entity) -> (Entity, Entity) {
    if a <= b { (a, b) } else { (b, a) }
}

/// The gap between two robots' discs, `|p_i − p_j| − (r_i + r_j)` (negative while they
/// overlap). Symmetric bit for bit, and the one expression the contact pass and the
/// clearance both use.
#[inline]
pub(crate) fn ball_gap(p: Vect, r: f32, q: Vect, s: f32) -> f32 {
    p.distance(q) - (r + s)
}

/// A static collider's pose now: a top-level body's `Transform` (Rapier's post-step one,
/// or the app's own before the step); a child's world pose is only in its `GlobalTransform`.
pub(crate) fn static_pose(
    global: &GlobalTransform,
    transform: Option<&Transform>,
    child: bool,
) -> Pose {
    match (transform, child) {
        (Some(t), false) => pose_of(t),
        _ => global_pose(global),
    }
}

fn pose_of(transform: &Transform) -> Pose {
    pose(transform.translation, transform.rotation)
}

fn global_pose(transform: &GlobalTransform) -> Pose {
    let (_, rotation, translation) = transform.to_scale_rotation_translation();
    pose(translation, rotation)
}

/// A pair found within the tolerance after this physics step.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Touch {
    pub(crate) pair: (Entity, Entity),
    pub(crate) gap: f32,
    pub(crate) kind: ContactKind,
    /// The robot and its swarm (for robot pairs, either one).
    pub(crate) robot: (Entity, Entity),
    /// The other collider, and its swarm when it is a robot.
    pub(crate) other: (Entity, Option<Entity>),
}

/// One robot of this step's pass, swarm by swarm.
struct RobotEntry {
    entity: Entity,
    position: Vect,
    radius: f32,
    /// A lower bound of its gap to every static collider (`-∞`: unknown).
    static_bound: f32,
}

/// One swarm's robots in [`ContactScratch::robots`].
struct SwarmSpan {
    swarm: Entity,
    range: std::ops::Range<usize>,
    /// Its avoidance controller's safe distance (`None`: members but no [`Swarm`], so no
    /// clearance is measured to it).
    safe_distance: Option<f32>,
    /// A lower bound of the smallest gap between two of its robots (`-∞`: unknown).
    bound: f32,
}

/// What the exact pass keeps from step to step: the robots' last positions and lower
/// bounds of their gaps, so that a swarm whose robots kept their distances, or a robot far
/// from every static collider, is not searched again (conservative advancement: a gap
/// shrinks by at most how far the two moved relative to each other).
#[derive(Default)]
pub(crate) struct ContactScratch {
    robots: Vec<RobotEntry>,
    swarms: Vec<SwarmSpan>,
    statics: Vec<StaticShape>,
    /// Last step's robots (entity, position, static bound), swarms' bounds and statics.
    last_robots: Vec<(Entity, Vect, f32)>,
    last_swarms: Vec<(Entity, f32)>,
    last_statics: Vec<StaticShape>,
    grid: ContactGrid,
    touches: Vec<Touch>,
    gone: Vec<(Entity, Entity)>,
}

/// The swarms and their robots, as the exact pass reads them (post-step `Transform`s:
/// Rapier just wrote them back; `GlobalTransform` is propagated later in the frame).
pub(crate) type SwarmQuery<'w, 's> =
    Query<'w, 's, (Entity, &'static SwarmMembers, Option<&'static Swarm>)>;
pub(crate) type RobotQuery<'w, 's> =
    Query<'w, 's, (&'static Transform, &'static Robot, Option<&'static Collider>)>;

/// Colliders that are not robots: obstacles, walls and any other body of the app.
pub(crate) type StaticQuery<'w, 's> = Query<
    'w,
    's,
    (
        Entity,
        &'static Collider,
        &'static GlobalTransform,
        Option<&'static Transform>,
        Has<ChildOf>,
        Has<Wall>,
        Option<&'static RigidBody>,
        Option<&'static Velocity>,
        Option<&'static super::Patrol>,
    ),
    (Without<Robot>, Without<Sensor>),
>;

/// The contact accounting after each physics step (runs after `PhysicsSet::Writeback`):
/// reads every swarm's robots once, measures the clearance on them
/// ([`ClearanceGrid::measure`], which also finds the inter-swarm pairs within the contact
/// tolerance), finds the pairs within the tolerance inside swarms and with static colliders,
/// records the clearance in the ledger, then opens, extends and closes the ledger's
/// episodes.
#[allow(clippy::too_many_arguments)]
pub(crate) fn detect_contacts(
    mut scratch: Local<ContactScratch>,
    mut clearance: Local<ClearanceGrid>,
    mut active: ResMut<ActiveContacts>,
    mut ledger: ResMut<ContactLedger>,
    settings: Res<ContactSettings>,
    clock: Res<SwarmClock>,
    swarms: SwarmQuery,
    robots: RobotQuery,
    statics: StaticQuery,
    mut started: MessageWriter<ContactStarted>,
    mut ended: MessageWriter<ContactEnded>,
    mut commands: Commands,
) {
    let scratch = &mut *scratch;
    let relative = settings.relative_tolerance.max(0.0);
    collect(scratch, &swarms, &robots, &statics);
    // The clearance is measured between the swarms that have a `Swarm` (in the same order).
    let ContactScratch { robots: entries, swarms: spans, .. } = &*scratch;
    let measured = spans.iter().filter_map(|span| {
        let robots = entries[span.range.clone()].iter().map(|e| (e.entity, e.position, e.radius));
        Some((span.swarm, span.safe_distance?, robots))
    });
    clearance.measure(&settings, measured);
    // The inter-swarm pairs first, then those inside swarms and with static colliders.
    scratch.touches.clear();
    scratch.touches.extend_from_slice(clearance.touches());
    find_intra_touches(scratch, relative);
    find_static_touches(scratch, relative, &robots, &statics);
    let step = clock.step_in_progress();
    let time = clock.seconds();
    clearance.record(&mut ledger, step, time);
    let ContactScratch { touches, gone, .. } = scratch;
    touches.sort_unstable_by_key(|t| t.pair);
    touches.dedup_by_key(|t| t.pair);
    let ledger = &mut *ledger;
    for touch in touches.iter() {
        let penetration = (-touch.gap).max(0.0);
        if let Some(&id) = active.pairs.get(&touch.pair) {
            let episode = ledger.episode_mut(id).expect("an episode going on is kept");
            episode.max_penetration = episode.max_penetration.max(penetration);
            continue;
        }
        // For robot pairs the episode's robot is the smaller entity.
        let ((robot, swarm), (other, other_swarm)) = match touch.other {
            (o, Some(s)) if o < touch.robot.0 => ((o, s), (touch.robot.0, Some(touch.robot.1))),
            _ => (touch.robot, touch.other),
        };
        let kind = touch.kind;
        let id = ledger.started();
        ledger.counts.add(kind);
        ledger.per_swarm.entry(swarm).or_default().add(kind);
        if let Some(s) = other_swarm.filter(|&s| s != swarm) {
            ledger.per_swarm.entry(s).or_default().add(kind);
        }
        started.write(ContactStarted { episode: id, kind, robot, other });
        ledger.episodes.push_back(ContactEpisode {
            id,
            kind,
            robot,
            other,
            swarm,
            other_swarm,
            start_step: step,
            start_time: time,
            end_step: None,
            end_time: None,
            max_penetration: penetration,
        });
        let event = ContactEvent {
            entity: robot,
            phase: ContactPhase::Started,
            episode: id,
            kind,
            robot,
            other,
        };
        trigger_on_each(&mut commands, ledger.episodes.back().expect("just kept"), event);
        active.pairs.insert(touch.pair, id);
    }
    // Pairs in contact before this step and not now have separated (or lost a collider).
    gone.clear();
    let mut now = touches.iter().map(|t| t.pair).peekable();
    for &pair in active.pairs.keys() {
        while now.peek().is_some_and(|&p| p < pair) {
            now.next();
        }
        if now.peek() != Some(&pair) {
            gone.push(pair);
        }
    }
    for pair in gone.drain(..) {
        let Some(id) = active.pairs.remove(&pair) else { continue };
        ledger.ended += 1;
        let episode = ledger.episode_mut(id).expect("an episode going on is kept");
        episode.end_step = Some(step);
        episode.end_time = Some(time);
        ended.write(ContactEnded {
            episode: id,
            kind: episode.kind,
            robot: episode.robot,
            other: episode.other,
        });
        let event = ContactEvent {
            entity: episode.robot,
            phase: ContactPhase::Ended,
            episode: id,
            kind: episode.kind,
            robot: episode.robot,
            other: episode.other,
        };
        trigger_on_each(&mut commands, episode, event);
    }
    ledger.forget_ended(settings.retention);
}

/// Rounding allowance of a gap computed in `f32` at coordinates up to `scale`.
pub(crate) fn rounding(scale: f32) -> f32 {
    16.0 * f32::EPSILON * (scale + 1.0)
}

/// Reads this step's robots (swarm by swarm) and static colliders, and
/// carries last step's bounds over: each shrunk by how far the robots moved since.
fn collect(
    scratch: &mut ContactScratch,
    swarms: &SwarmQuery,
    robots: &RobotQuery,
    statics: &StaticQuery,
) {
    let ContactScratch {
        robots: entries,
        swarms: spans,
        statics: fixed,
        last_robots,
        last_swarms,
        last_statics,
        ..
    } = scratch;
    std::mem::swap(fixed, last_statics);
    collect_statics(statics, fixed);
    let statics_kept = fixed == last_statics;
    // Last step's entries, to measure displacements (same robots in the same order).
    last_robots.clear();
    last_robots.extend(entries.iter().map(|e| (e.entity, e.position, e.static_bound)));
    last_swarms.clear();
    last_swarms.extend(spans.iter().map(|s| (s.swarm, s.bound)));
    entries.clear();
    spans.clear();
    // The query's order is the same from step to step (and touches are sorted by pair).
    for (swarm, members, spec) in swarms {
        let start = entries.len();
        for &robot in members.robots() {
            if let Ok((transform, r, _)) = robots.get(robot) {
                entries.push(RobotEntry {
                    entity: robot,
                    position: position(transform.translation),
                    radius: r.radius,
                    static_bound: f32::NEG_INFINITY,
                });
            }
        }
        let safe_distance = spec.map(|s| s.controllers.avoidance.safe_distance);
        let range = start..entries.len();
        spans.push(SwarmSpan { swarm, range, safe_distance, bound: f32::NEG_INFINITY });
    }
    let same = entries.len() == last_robots.len()
        && entries.iter().zip(last_robots.iter()).all(|(e, l)| e.entity == l.0)
        && spans.len() == last_swarms.len()
        && spans.iter().zip(last_swarms.iter()).all(|(s, l)| s.swarm == l.0);
    if !same {
        return;
    }
    for (k, span) in spans.iter_mut().enumerate() {
        let range = span.range.clone();
        let n = range.len().max(1) as f32;
        let mean = range.clone().map(|i| entries[i].position - last_robots[i].1).sum::<Vect>() / n;
        let mut relative = 0.0f32;
        for i in range {
            let moved = entries[i].position - last_robots[i].1;
            relative = relative.max((moved - mean).length());
            if statics_kept {
                entries[i].static_bound = last_robots[i].2 - moved.length();
            }
        }
        // Two robots of the swarm close in by at most twice the largest motion relative
        // to the swarm's mean motion.
        span.bound = last_swarms[k].1 - 2.0 * relative;
    }
}

/// Pairs of robots of one swarm within the tolerance: each swarm whose bound may be within
/// it is searched with the grid (which renews its bound); the others cannot touch.
fn find_intra_touches(scratch: &mut ContactScratch, relative: f32) {
    let ContactScratch { robots: entries, swarms: spans, grid, touches, .. } = scratch;
    for span in spans.iter_mut() {
        let robots = &entries[span.range.clone()];
        let (mut max_radius, mut scale) = (0.0f32, 0.0f32);
        for e in robots {
            max_radius = max_radius.max(e.radius);
            scale = scale.max(e.position.abs().max_element());
        }
        let tolerance = relative * max_radius;
        if robots.len() < 2 || span.bound - rounding(scale) > tolerance {
            continue;
        }
        // Cells of twice the touching distance: pairs in cells farther apart are at least
        // `cell - 2 r_max` apart, which bounds the swarm's gaps until it is searched again.
        let cell = 2.0 * (2.0 * max_radius + tolerance) + 1e-3;
        if !cell.is_finite() {
            continue;
        }
        let mut smallest = cell - 2.0 * max_radius;
        grid.rebuild(robots.iter().map(|e| (e.position, e.radius)), cell);
        grid.for_each_near_pair(|i, j, (p, r), (q, s)| {
            let gap = ball_gap(p, r, q, s);
            smallest = smallest.min(gap);
            if gap <= relative * r.min(s) {
                let (a, b) = (robots[i].entity, robots[j].entity);
                touches.push(Touch {
                    pair: ordered(a, b),
                    gap,
                    kind: ContactKind::Intra,
                    robot: (a, span.swarm),
                    other: (b, Some(span.swarm)),
                });
            }
        });
        span.bound = smallest;
    }
}

/// Robots within the tolerance of a static collider: each robot whose bound may be within
/// it is measured against the static colliders near its disc (parry's exact contact query;
/// the others' boxes bound its gap).
fn find_static_touches(
    scratch: &mut ContactScratch,
    relative: f32,
    robots: &RobotQuery,
    statics: &StaticQuery,
) {
    let ContactScratch { robots: entries, swarms: spans, statics: fixed, touches, .. } = scratch;
    if fixed.is_empty() {
        for e in entries.iter_mut() {
            e.static_bound = f32::INFINITY;
        }
        return;
    }
    for span in spans.iter() {
        for e in &mut entries[span.range.clone()] {
            let tolerance = relative * e.radius;
            let scale = e.position.abs().max_element();
            if e.static_bound - rounding(scale) > tolerance {
                continue;
            }
            let mut bound = f32::INFINITY;
            for s in fixed.iter() {
                // The distance to the box bounds the distance to the shape inside it.
                let boxed = s.box_distance(e.position) - e.radius;
                if boxed - rounding(scale) > tolerance {
                    bound = bound.min(boxed);
                    continue;
                }
                let (Ok((_, shape, ..)), Ok((_, _, robot_collider))) =
                    (statics.get(s.entity), robots.get(e.entity))
                else {
                    continue;
                };
                let ball;
                let robot_shape: &dyn Shape = match robot_collider {
                    Some(c) => c.raw.as_ref(),
                    None => {
                        ball = Ball::new(e.radius);
                        &ball
                    }
                };
                let p = e.position;
                let contact = query::contact(
                    &pose_at(p),
                    robot_shape,
                    &s.pose,
                    shape.raw.as_ref(),
                    tolerance,
                );
                match contact {
                    Ok(Some(contact)) if contact.dist <= tolerance => {
                        bound = bound.min(contact.dist);
                        touches.push(Touch {
                            pair: ordered(e.entity, s.entity),
                            gap: contact.dist,
                            kind: if s.wall { ContactKind::Wall } else { ContactKind::Obstacle },
                            robot: (e.entity, span.swarm),
                            other: (s.entity, None),
                        });
                    }
                    // Farther than the tolerance: known only to be beyond it.
                    _ => bound = bound.min(tolerance.max(boxed)),
                }
            }
            e.static_bound = bound;
        }
    }
}

/// Keeps the contact tolerance meaningful: a negative or non-finite
/// [`ContactSettings::relative_tolerance`] is refused (reset to the default, with an error
/// in the log), and Rapier's prediction distance is raised to cover the largest tolerance
/// of the robots present (with a warning), so that every pair the ledger calls a contact is
/// one Rapier's contact solver acts on.
pub(crate) fn cover_tolerance_with_prediction(
    mut settings: ResMut<ContactSettings>,
    robots: Query<&Robot>,
    added: Query<(), Added<Robot>>,
    mut contexts: Query<&mut RapierContextSimulation>,
) {
    if !settings.is_changed() && added.is_empty() {
        return;
    }
    let relative = settings.relative_tolerance;
    if !(relative.is_finite() && relative >= 0.0) {
        error!(
            "ContactSettings::relative_tolerance must be a finite number at least 0, not \
             {relative}: using {}",
            ContactSettings::default().relative_tolerance
        );
        settings.relative_tolerance = ContactSettings::default().relative_tolerance;
    }
    let largest = robots.iter().map(|r| r.radius).fold(0.0f32, f32::max);
    let tolerance = settings.relative_tolerance * largest;
    for mut context in &mut contexts {
        let parameters = &mut context.integration_parameters;
        if tolerance > parameters.prediction_distance() && parameters.length_unit > 0.0 {
            warn!(
                "the contact tolerance {tolerance} is beyond Rapier's prediction distance {}: \
                 raising the prediction distance to cover it",
                parameters.prediction_distance()
            );
            parameters.normalized_prediction_distance = tolerance / parameters.length_unit;
        }
    }
}

schedule_plugin!(
    /// Contact accounting: every contact episode from the colliders' true distances into the
    /// [`ContactLedger`], with [`ContactStarted`] / [`ContactEnded`] messages and
    /// [`ContactEvent`]s (the `Contacts` set), and Rapier's prediction distance widened to
    /// cover the contact tolerance. Leave it out where a game does not count contacts.
    SwarmContactsPlugin
);

impl Plugin for SwarmContactsPlugin {
    fn build(&self, app: &mut App) {
        app.register_type::<ContactLedger>()
            .register_type::<ContactSettings>()
            .init_resource::<ContactLedger>()
            .init_resource::<ContactSettings>()
            .init_resource::<ActiveContacts>()
            .add_message::<ContactStarted>()
            .add_message::<ContactEnded>()
            .add_systems(
                self.schedule,
                (
                    cover_tolerance_with_prediction
                        .in_set(super::SwarmSystems::Geometry)
                        .after(super::geometry::enable_ccd_for_fast_robots)
                        .before(super::geometry::update_geometry),
                    detect_contacts.in_set(super::SwarmSystems::Contacts),
                ),
            );
    }
}

#[cfg(all(test, not(feature = "dim3")))]
mod tests {
    use super::*;

    #[test]
    fn the_oldest_ended_episodes_are_forgotten_and_those_going_on_kept() {
        let episode = |id, ended: bool| ContactEpisode {
            id,
            kind: ContactKind::Wall,
            robot: Entity::PLACEHOLDER,
            other: Entity::PLACEHOLDER,
            swarm: Entity::PLACEHOLDER,
            other_swarm: None,
            start_step: id as u64,
            start_time: 0.0,
            end_step: ended.then_some(10),
            end_time: ended.then_some(0.2),
            max_penetration: 0.0,
        };
        let pattern = [false, true, true, false, true, true];
        let ledger = || ContactLedger {
            episodes: pattern.iter().enumerate().map(|(id, &e)| episode(id, e)).collect(),
            ended: 4,
            ..default()
        };
        let ids = |l: &ContactLedger| l.episodes.iter().map(|e| e.id).collect::<Vec<_>>();
        for (retention, kept) in [
            (EpisodeRetention::All, vec![0, 1, 2, 3, 4, 5]),
            (EpisodeRetention::Last(4), vec![0, 1, 2, 3, 4, 5]),
            (EpisodeRetention::Last(3), vec![0, 2, 3, 4, 5]),
            (EpisodeRetention::Last(1), vec![0, 3, 5]),
            (EpisodeRetention::Ongoing, vec![0, 3]),
        ] {
            let mut l = ledger();
            l.forget_ended(retention);
            assert_eq!(ids(&l), kept, "{retention:?}");
            assert_eq!(l.ended, kept.len() - 2, "{retention:?}");
            assert!(kept.iter().all(|&id| l.episode(id).is_some_and(|e| e.id == id)));
            assert!(l.episode(6).is_none());
        }
        // With the oldest ended, they go from the front.
        let mut l = ledger();
        l.episodes.pop_front();
        l.forget_ended(EpisodeRetention::Last(2));
        assert_eq!(ids(&l), [3, 4, 5]);
    }

    #[test]
    fn counts_add_up_by_kind() {
        let mut counts = ContactCounts::default();
        for (kind, n) in [
            (ContactKind::Inter, 1),
            (ContactKind::Intra, 2),
            (ContactKind::Obstacle, 3),
            (ContactKind::Wall, 4),
        ] {
            for _ in 0..n {
                counts.add(kind);
            }
        }
        assert_eq!(counts, ContactCounts { inter: 1, intra: 2, obstacle: 3, wall: 4 });
        assert_eq!(counts.total(), 10);
        let kinds =
            [ContactKind::Inter, ContactKind::Intra, ContactKind::Obstacle, ContactKind::Wall];
        assert_eq!(kinds.map(|k| counts.get(k)), [1, 2, 3, 4]);
    }

    #[test]
    fn the_smallest_clearance_keeps_the_first_time_it_was_seen() {
        let at =
            |value, step| Clearance { value, step, time: step as f32, robots: None, exact: true };
        let mut slot = None;
        Clearance::keep_smaller(&mut slot, at(5.0, 1));
        Clearance::keep_smaller(&mut slot, at(3.0, 2));
        Clearance::keep_smaller(&mut slot, at(3.0, 3));
        Clearance::keep_smaller(&mut slot, at(4.0, 4));
        assert_eq!(slot.map(|c| (c.value, c.step)), Some((3.0, 2)));
    }
}
