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
//! - robot–robot pairs come from a hashed grid of the post-step positions
//!   ([`ContactGrid`](super::contact_grid)), and their gap is `|p_i − p_j| − (r_i + r_j)`
//!   (robots are balls of [`Robot::radius`]), the same expression the clearance uses, so
//!   the clearance and the ledger never disagree about a pair;
//! - robot–static pairs (every collider that is not a robot or a `Sensor`) come from each
//!   static collider's bounding box against the same grid, and are measured with parry's
//!   exact contact query on the collider's shape.
//!
//! What is not seen: an overlap that begins and ends between two physics steps (a robot
//! crossing another within one step). Robots fast enough to do that get CCD, and
//! `fuzzy-swarm check` warns with the `substeps` that would make every step shorter than a
//! radius of travel.

use std::collections::BTreeMap;

use bevy::prelude::*;
use bevy_rapier2d::parry::bounding_volume::BoundingVolume;
use bevy_rapier2d::parry::math::Pose;
use bevy_rapier2d::parry::query;
use bevy_rapier2d::parry::shape::{Ball, Shape};
use bevy_rapier2d::prelude::*;
use serde::Serialize;

use super::contact_grid::ContactGrid;
use super::{MemberOf, Robot, SwarmClock, Wall};

/// What a robot touched.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Reflect, Serialize)]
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
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Reflect, Serialize)]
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
pub struct ContactEpisode {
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
pub struct ContactSettings {
    /// A pair touches when the distance between the colliders is at most this fraction of
    /// the smaller robot radius (penetration counts). Default `1e-3`.
    pub relative_tolerance: f32,
    /// Gaps below this are measured exactly every step (a grid of this cell size finds the
    /// pairs); beyond it only a lower bound is known. `None`: the largest `safe_distance` of
    /// the swarms' avoidance controllers, but at least four robot radii.
    pub clearance_horizon: Option<f32>,
}

impl Default for ContactSettings {
    fn default() -> Self {
        Self { relative_tolerance: 1e-3, clearance_horizon: None }
    }
}

/// Every true contact of the run, and the minimum inter-swarm clearance.
#[derive(Resource, Reflect, Debug, Clone, Default)]
#[reflect(Resource)]
pub struct ContactLedger {
    /// Episodes by kind.
    pub counts: ContactCounts,
    /// Episodes by kind for each swarm (an inter episode counts for both swarms).
    pub per_swarm: BTreeMap<Entity, ContactCounts>,
    /// Every episode, in the order they started.
    pub episodes: Vec<ContactEpisode>,
    /// The smallest inter-swarm clearance of the run.
    pub min_clearance: Option<Clearance>,
    /// Each swarm's smallest clearance to robots of other swarms.
    pub swarm_min_clearance: BTreeMap<Entity, Clearance>,
    /// The inter-swarm clearance after the last step.
    pub last_clearance: Option<Clearance>,
}

impl ContactLedger {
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
pub struct ContactStarted {
    /// Index of the episode in [`ContactLedger::episodes`].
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
pub struct ContactEnded {
    /// Index of the episode in [`ContactLedger::episodes`].
    pub episode: usize,
    /// What was touched.
    pub kind: ContactKind,
    /// The robot.
    pub robot: Entity,
    /// The other collider.
    pub other: Entity,
}

/// The pairs in contact after the last physics step, each with its episode in
/// [`ContactLedger::episodes`].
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

    /// The episode of a pair in contact now (either order).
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
pub(crate) fn ball_gap(p: Vec2, r: f32, q: Vec2, s: f32) -> f32 {
    p.distance(q) - (r + s)
}

fn pose_of(transform: &Transform) -> Pose {
    Pose::new(transform.translation.truncate(), transform.rotation.to_euler(EulerRot::ZYX).0)
}

fn global_pose(transform: &GlobalTransform) -> Pose {
    let (_, rotation, translation) = transform.to_scale_rotation_translation();
    Pose::new(translation.truncate(), rotation.to_euler(EulerRot::ZYX).0)
}

/// One robot of this step's pass.
struct RobotEntry {
    entity: Entity,
    swarm: Entity,
    position: Vec2,
    radius: f32,
}

/// A pair found touching this step.
struct Touch {
    pair: (Entity, Entity),
    gap: f32,
    /// The robot's index, and the other robot's (or `None` for a static collider).
    robot: usize,
    other: Option<usize>,
    wall: bool,
}

/// Reused buffers of the exact pass.
#[derive(Default)]
pub(crate) struct ContactScratch {
    robots: Vec<RobotEntry>,
    positions: Vec<Vec2>,
    grid: ContactGrid,
    touches: Vec<Touch>,
    gone: Vec<(Entity, Entity)>,
}

/// The robots as the exact pass sees them: post-step `Transform`s (Rapier just wrote them
/// back; `GlobalTransform` is propagated later in the frame).
pub(crate) type RobotQuery<'w, 's> =
    Query<'w, 's, (Entity, &'static Transform, &'static Robot, &'static MemberOf)>;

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
    ),
    (Without<Robot>, Without<Sensor>),
>;

/// The exact contact pass after each physics step (runs after `PhysicsSet::Writeback`):
/// finds every pair within the contact tolerance on the post-step positions, then opens,
/// extends and closes the ledger's episodes.
#[allow(clippy::too_many_arguments)]
pub(crate) fn detect_contacts(
    mut scratch: Local<ContactScratch>,
    mut active: ResMut<ActiveContacts>,
    mut ledger: ResMut<ContactLedger>,
    settings: Res<ContactSettings>,
    clock: Res<SwarmClock>,
    robots: RobotQuery,
    robot_colliders: Query<&Collider, With<Robot>>,
    statics: StaticQuery,
    mut started: MessageWriter<ContactStarted>,
    mut ended: MessageWriter<ContactEnded>,
) {
    let scratch = &mut *scratch;
    find_touches(scratch, &settings, &robots, &robot_colliders, &statics);
    let step = clock.step_in_progress();
    let time = clock.seconds();
    let ContactScratch { robots: entries, touches, gone, .. } = scratch;
    touches.sort_unstable_by_key(|t| t.pair);
    let ledger = &mut *ledger;
    for touch in touches.iter() {
        let penetration = (-touch.gap).max(0.0);
        if let Some(&index) = active.pairs.get(&touch.pair) {
            let episode = &mut ledger.episodes[index];
            episode.max_penetration = episode.max_penetration.max(penetration);
            continue;
        }
        let robot = &entries[touch.robot];
        let (kind, robot, other, other_swarm) = match touch.other {
            Some(o) => {
                let other = &entries[o];
                let kind = if other.swarm == robot.swarm {
                    ContactKind::Intra
                } else {
                    ContactKind::Inter
                };
                let (a, b) =
                    if robot.entity <= other.entity { (robot, other) } else { (other, robot) };
                (kind, a, b.entity, Some(b.swarm))
            }
            None => {
                let other = if touch.pair.0 == robot.entity { touch.pair.1 } else { touch.pair.0 };
                let kind = if touch.wall { ContactKind::Wall } else { ContactKind::Obstacle };
                (kind, robot, other, None)
            }
        };
        let episode = ContactEpisode {
            kind,
            robot: robot.entity,
            other,
            swarm: robot.swarm,
            other_swarm,
            start_step: step,
            start_time: time,
            end_step: None,
            end_time: None,
            max_penetration: penetration,
        };
        let index = ledger.episodes.len();
        ledger.counts.add(kind);
        ledger.per_swarm.entry(episode.swarm).or_default().add(kind);
        if let Some(s) = other_swarm.filter(|&s| s != episode.swarm) {
            ledger.per_swarm.entry(s).or_default().add(kind);
        }
        started.write(ContactStarted { episode: index, kind, robot: robot.entity, other });
        ledger.episodes.push(episode);
        active.pairs.insert(touch.pair, index);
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
        let Some(index) = active.pairs.remove(&pair) else { continue };
        let episode = &mut ledger.episodes[index];
        episode.end_step = Some(step);
        episode.end_time = Some(time);
        ended.write(ContactEnded {
            episode: index,
            kind: episode.kind,
            robot: episode.robot,
            other: episode.other,
        });
    }
}

/// Fills `scratch.touches` with every pair within the tolerance on the post-step
/// positions.
fn find_touches(
    scratch: &mut ContactScratch,
    settings: &ContactSettings,
    robots: &RobotQuery,
    robot_colliders: &Query<&Collider, With<Robot>>,
    statics: &StaticQuery,
) {
    let ContactScratch { robots: entries, positions, grid, touches, .. } = scratch;
    entries.clear();
    positions.clear();
    touches.clear();
    let mut max_radius = 0.0f32;
    for (entity, transform, robot, member) in robots {
        let position = transform.translation.truncate();
        max_radius = max_radius.max(robot.radius);
        positions.push(position);
        entries.push(RobotEntry { entity, swarm: member.0, position, radius: robot.radius });
    }
    let relative = settings.relative_tolerance.max(0.0);
    // Two robots touch only when their centres are within `r_i + r_j + tolerance`.
    let reach = max_radius * (2.0 + relative);
    let cell = reach * (1.0 + 1e-4) + 1e-3;
    if entries.is_empty() || !cell.is_finite() {
        return;
    }
    grid.rebuild(positions, cell);
    grid.for_each_near_pair(|i, j| {
        let (a, b) = (&entries[i], &entries[j]);
        let gap = ball_gap(a.position, a.radius, b.position, b.radius);
        if gap <= relative * a.radius.min(b.radius) {
            touches.push(Touch {
                pair: ordered(a.entity, b.entity),
                gap,
                robot: i,
                other: Some(j),
                wall: false,
            });
        }
    });
    let margin = max_radius * (1.0 + relative);
    for (entity, collider, global, transform, child, wall) in statics {
        // A top-level body's `Transform` is the post-step one; a child's world pose is
        // only in its `GlobalTransform`.
        let pose = match (transform, child) {
            (Some(t), false) => pose_of(t),
            _ => global_pose(global),
        };
        let shape = collider.raw.as_ref();
        let aabb = shape.compute_aabb(&pose).loosened(margin);
        grid.for_each_in_box(aabb.mins, aabb.maxs, |i| {
            let robot = &entries[i];
            let reach = robot.radius * (1.0 + relative);
            let p = robot.position;
            if p.x < aabb.mins.x - reach + margin
                || p.y < aabb.mins.y - reach + margin
                || p.x > aabb.maxs.x + reach - margin
                || p.y > aabb.maxs.y + reach - margin
            {
                return;
            }
            let tolerance = relative * robot.radius;
            let ball;
            let robot_shape: &dyn Shape = match robot_colliders.get(robot.entity) {
                Ok(c) => c.raw.as_ref(),
                Err(_) => {
                    ball = Ball::new(robot.radius);
                    &ball
                }
            };
            let contact =
                query::contact(&Pose::translation(p.x, p.y), robot_shape, &pose, shape, tolerance);
            if let Ok(Some(contact)) = contact
                && contact.dist <= tolerance
            {
                touches.push(Touch {
                    pair: ordered(robot.entity, entity),
                    gap: contact.dist,
                    robot: i,
                    other: None,
                    wall,
                });
            }
        });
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
