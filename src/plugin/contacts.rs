//! True contacts (DESIGN §4) and inter-swarm clearance.

use std::collections::BTreeMap;

use bevy::prelude::*;
use bevy_rapier2d::parry::math::Pose;
use bevy_rapier2d::parry::query;
use bevy_rapier2d::prelude::*;
use serde::Serialize;

use super::{MemberOf, Robot, Swarm, SwarmClock, Wall};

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
    /// The step (1-based: the step after which the pair first touched).
    pub start_step: u64,
    /// Simulated time at `start_step`.
    pub start_time: f32,
    /// The first step after which the pair no longer touched (`None` while it still does).
    pub end_step: Option<u64>,
    /// Simulated time at `end_step`.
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
    fn keep_smaller(slot: &mut Option<Clearance>, candidate: Clearance) {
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

/// Every true contact of the run (DESIGN §4), and the minimum inter-swarm clearance.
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

/// Pairs Rapier reports as colliding (possibly only speculatively) that the plugin watches
/// until they separate, and the episode each is in, if it truly touches.
#[derive(Resource, Default)]
pub struct ContactCandidates {
    pairs: BTreeMap<(Entity, Entity), Candidate>,
    stopped: Vec<(Entity, Entity)>,
}

#[derive(Default, Clone, Copy)]
struct Candidate {
    episode: Option<usize>,
    /// Rapier said `Stopped`: drop the pair once it no longer touches.
    stopped: bool,
}

impl ContactCandidates {
    /// Pairs being watched.
    pub fn len(&self) -> usize {
        self.pairs.len()
    }

    /// Whether no pair is being watched.
    pub fn is_empty(&self) -> bool {
        self.pairs.is_empty()
    }
}

fn ordered(a: Entity, b: Entity) -> (Entity, Entity) {
    if a <= b { (a, b) } else { (b, a) }
}

fn pose(transform: &GlobalTransform) -> Pose {
    let (_, rotation, translation) = transform.to_scale_rotation_translation();
    Pose::new(translation.truncate(), rotation.to_euler(EulerRot::ZYX).0)
}

/// Advances the clock, confirms Rapier's collision events against the real geometry and
/// keeps the ledger (runs after `PhysicsSet::Writeback`).
#[allow(clippy::too_many_arguments)]
pub(crate) fn account_contacts(
    mut events: MessageReader<CollisionEvent>,
    mut candidates: ResMut<ContactCandidates>,
    mut ledger: ResMut<ContactLedger>,
    settings: Res<ContactSettings>,
    clock: Res<SwarmClock>,
    colliders: Query<(&Collider, &GlobalTransform, Option<&Transform>, Option<&Robot>)>,
    members: Query<&MemberOf>,
    walls: Query<(), With<Wall>>,
    mut started: MessageWriter<ContactStarted>,
    mut ended: MessageWriter<ContactEnded>,
) {
    let candidates = &mut *candidates;
    for event in events.read() {
        match *event {
            CollisionEvent::Started(a, b, _) => {
                let entry = candidates.pairs.entry(ordered(a, b)).or_default();
                entry.stopped = false;
            }
            CollisionEvent::Stopped(a, b, _) => {
                if let Some(entry) = candidates.pairs.get_mut(&ordered(a, b)) {
                    entry.stopped = true;
                }
            }
        }
    }
    let (step, time) = (clock.step, clock.seconds());
    for (&(a, b), candidate) in candidates.pairs.iter_mut() {
        let gap = touching_gap(a, b, &colliders, settings.relative_tolerance);
        match (gap, candidate.episode) {
            (Some(gap), Some(index)) => {
                let episode = &mut ledger.episodes[index];
                episode.max_penetration = episode.max_penetration.max(-gap);
            }
            (Some(gap), None) => {
                let Some(episode) = classify(a, b, &members, &walls, &colliders) else { continue };
                let episode = ContactEpisode {
                    start_step: step,
                    start_time: time,
                    max_penetration: (-gap).max(0.0),
                    ..episode
                };
                let index = ledger.episodes.len();
                ledger.counts.add(episode.kind);
                ledger.per_swarm.entry(episode.swarm).or_default().add(episode.kind);
                if let Some(other) = episode.other_swarm.filter(|&s| s != episode.swarm) {
                    ledger.per_swarm.entry(other).or_default().add(episode.kind);
                }
                started.write(ContactStarted {
                    episode: index,
                    kind: episode.kind,
                    robot: episode.robot,
                    other: episode.other,
                });
                ledger.episodes.push(episode);
                candidate.episode = Some(index);
            }
            (None, Some(index)) => {
                let episode = &mut ledger.episodes[index];
                episode.end_step = Some(step);
                episode.end_time = Some(time);
                ended.write(ContactEnded {
                    episode: index,
                    kind: episode.kind,
                    robot: episode.robot,
                    other: episode.other,
                });
                candidate.episode = None;
            }
            (None, None) => {}
        }
        if candidate.stopped && candidate.episode.is_none() {
            candidates.stopped.push((a, b));
        }
    }
    for pair in candidates.stopped.drain(..) {
        candidates.pairs.remove(&pair);
    }
}

/// The signed distance between two colliders if it is within the contact tolerance, from
/// parry's exact contact query on the positions after the step.
fn touching_gap(
    a: Entity,
    b: Entity,
    colliders: &Query<(&Collider, &GlobalTransform, Option<&Transform>, Option<&Robot>)>,
    relative_tolerance: f32,
) -> Option<f32> {
    let [(ca, ga, ta, ra), (cb, gb, tb, rb)] = colliders.get_many([a, b]).ok()?;
    // Robots are top-level bodies: their `Transform` is what Rapier just wrote back (their
    // `GlobalTransform` is propagated later in the frame).
    let pose_of =
        |g: &GlobalTransform, t: Option<&Transform>, robot: Option<&Robot>| match (robot, t) {
            (Some(_), Some(t)) => Pose::new(t.translation.truncate(), 0.0),
            _ => pose(g),
        };
    let radius = match (ra, rb) {
        (Some(x), Some(y)) => x.radius.min(y.radius),
        (Some(x), None) | (None, Some(x)) => x.radius,
        (None, None) => return None,
    };
    let tolerance = relative_tolerance * radius;
    let contact = query::contact(
        &pose_of(ga, ta, ra),
        ca.raw.as_ref(),
        &pose_of(gb, tb, rb),
        cb.raw.as_ref(),
        tolerance,
    )
    .ok()??;
    (contact.dist <= tolerance).then_some(contact.dist)
}

/// The episode template for a pair, or `None` when no robot is involved.
fn classify(
    a: Entity,
    b: Entity,
    members: &Query<&MemberOf>,
    walls: &Query<(), With<Wall>>,
    colliders: &Query<(&Collider, &GlobalTransform, Option<&Transform>, Option<&Robot>)>,
) -> Option<ContactEpisode> {
    let is_robot = |e: Entity| colliders.get(e).is_ok_and(|(_, _, _, r)| r.is_some());
    let swarm_of = |e: Entity| members.get(e).ok().map(|m| m.0);
    let (robot, other) = if is_robot(a) {
        (a, b)
    } else if is_robot(b) {
        (b, a)
    } else {
        return None;
    };
    let swarm = swarm_of(robot)?;
    let other_swarm = if is_robot(other) { swarm_of(other) } else { None };
    let kind = match other_swarm {
        Some(s) if s == swarm => ContactKind::Intra,
        Some(_) => ContactKind::Inter,
        None if walls.contains(other) => ContactKind::Wall,
        None => ContactKind::Obstacle,
    };
    Some(ContactEpisode {
        kind,
        robot,
        other,
        swarm,
        other_swarm,
        start_step: 0,
        start_time: 0.0,
        end_step: None,
        end_time: None,
        max_penetration: 0.0,
    })
}

/// One robot in the clearance grid.
#[derive(Clone, Copy)]
struct GridEntry {
    cell: (i32, i32),
    position: Vec2,
    radius: f32,
    swarm: Entity,
    robot: Entity,
}

/// Reused buffers of the clearance grid.
#[derive(Default)]
pub(crate) struct ClearanceGrid {
    entries: Vec<GridEntry>,
    /// Each swarm's smallest gap found this step, with its pair.
    found: BTreeMap<Entity, (f32, Entity, Entity)>,
    /// Swarms that have robots this step.
    swarms: Vec<Entity>,
    /// The disc covering each swarm this step.
    discs: Vec<Disc>,
    /// For each disc, the indices of the discs within the horizon of it
    /// (`near[near_start[i]..near_start[i + 1]]`).
    near: Vec<usize>,
    near_start: Vec<usize>,
}

/// A swarm's covering disc, accumulated from its robots.
struct Disc {
    swarm: Entity,
    sum: bevy::math::DVec2,
    count: usize,
    center: Vec2,
    radius: f32,
    robot_radius: f32,
}

/// Measures the minimum inter-swarm clearance after the step with a uniform grid (cells of
/// the clearance horizon): each robot is compared only with robots in its own and the eight
/// neighbouring cells, so the cost grows with the number of robots, not its square.
pub(crate) fn measure_clearance(
    mut grid: Local<ClearanceGrid>,
    mut ledger: ResMut<ContactLedger>,
    settings: Res<ContactSettings>,
    clock: Res<SwarmClock>,
    swarms: Query<(Entity, &Swarm, &super::SwarmMembers)>,
    robots: Query<(&Transform, &Robot)>,
) {
    let grid = &mut *grid;
    grid.entries.clear();
    let mut max_radius = 0.0f32;
    let mut safe = 0.0f32;
    for (swarm_entity, swarm, members) in &swarms {
        safe = safe.max(swarm.controllers.avoidance.safe_distance);
        for &robot in members.robots() {
            if let Ok((transform, r)) = robots.get(robot) {
                max_radius = max_radius.max(r.radius);
                grid.entries.push(GridEntry {
                    cell: (0, 0),
                    position: transform.translation.truncate(),
                    radius: r.radius,
                    swarm: swarm_entity,
                    robot,
                });
            }
        }
    }
    let horizon = settings.clearance_horizon.unwrap_or(safe).max(4.0 * max_radius);
    let cell = horizon + 2.0 * max_radius;
    if !(cell.is_finite() && cell > 0.0) {
        return;
    }
    // The discs covering each swarm (robots were pushed swarm by swarm). A robot farther
    // than the horizon from every other swarm's disc has no pair within the horizon: only
    // the others go into the grid, so swarms far apart cost one pass over the robots.
    grid.discs.clear();
    for e in &grid.entries {
        match grid.discs.last_mut() {
            Some(d) if d.swarm == e.swarm => {
                d.sum += e.position.as_dvec2();
                d.count += 1;
                d.robot_radius = d.robot_radius.max(e.radius);
            }
            _ => grid.discs.push(Disc {
                swarm: e.swarm,
                sum: e.position.as_dvec2(),
                count: 1,
                center: Vec2::ZERO,
                radius: 0.0,
                robot_radius: e.radius,
            }),
        }
    }
    for d in &mut grid.discs {
        d.center = (d.sum / d.count as f64).as_vec2();
    }
    let mut disc = 0;
    for e in &grid.entries {
        while grid.discs[disc].swarm != e.swarm {
            disc += 1;
        }
        let d = &mut grid.discs[disc];
        d.radius = d.radius.max(e.position.distance(d.center));
    }
    // Swarms whose discs come within the horizon of each other; a robot need only be checked
    // against those (if two discs are farther apart, so is every robot of one from the other).
    let discs = &grid.discs;
    grid.near.clear();
    grid.near_start.clear();
    for a in discs {
        grid.near_start.push(grid.near.len());
        let outer = a.radius + a.robot_radius;
        grid.near.extend((0..discs.len()).filter(|&b| {
            let d = &discs[b];
            d.swarm != a.swarm
                && a.center.distance(d.center) - outer - d.radius - d.robot_radius < horizon
        }));
    }
    grid.near_start.push(grid.near.len());
    let (near, near_start) = (&grid.near, &grid.near_start);
    // Entries are still in swarm order, like the discs.
    let mut disc = 0;
    grid.entries.retain(|e| {
        while discs[disc].swarm != e.swarm {
            disc += 1;
        }
        near[near_start[disc]..near_start[disc + 1]].iter().any(|&b| {
            let d = &discs[b];
            e.position.distance(d.center) - d.radius - d.robot_radius - e.radius < horizon
        })
    });
    // Every pair not found below is more than the horizon apart: pairs beyond the
    // neighbouring cells have centres more than `cell` apart, and robots left out of the grid
    // are farther than the horizon from every other swarm.
    let bound = horizon;
    let cell_of = |p: Vec2| {
        let c = (p / cell).floor();
        (c.x.clamp(-1e9, 1e9) as i32, c.y.clamp(-1e9, 1e9) as i32)
    };
    for entry in &mut grid.entries {
        entry.cell = cell_of(entry.position);
    }
    // Stable sort: equal cells keep swarm and joining order, so ties resolve the same way.
    grid.entries.sort_by_key(|e| e.cell);
    grid.found.clear();
    grid.swarms.clear();
    let (step, time) = (clock.step, clock.seconds());
    let (entries, found) = (&grid.entries, &mut grid.found);
    let mut best: Option<(f32, Entity, Entity)> = None;
    for (i, e) in entries.iter().enumerate() {
        for dx in -1..=1 {
            for dy in -1..=1 {
                let key = (e.cell.0.saturating_add(dx), e.cell.1.saturating_add(dy));
                let start = entries.partition_point(|x| x.cell < key);
                for (j, o) in entries[start..].iter().enumerate().take_while(|(_, x)| x.cell == key)
                {
                    if start + j <= i || o.swarm == e.swarm {
                        continue;
                    }
                    let gap = e.position.distance(o.position) - e.radius - o.radius;
                    let pair = ordered(e.robot, o.robot);
                    for s in [e.swarm, o.swarm] {
                        let slot = found.entry(s).or_insert((f32::INFINITY, pair.0, pair.1));
                        if gap < slot.0 {
                            *slot = (gap, pair.0, pair.1);
                        }
                    }
                    if best.is_none_or(|b| gap < b.0) {
                        best = Some((gap, pair.0, pair.1));
                    }
                }
            }
        }
    }
    grid.swarms.extend(grid.discs.iter().map(|d| d.swarm));
    grid.swarms.sort_unstable();
    grid.swarms.dedup();
    if grid.swarms.len() < 2 {
        ledger.last_clearance = None;
        return;
    }
    let clearance = |found: Option<(f32, Entity, Entity)>| match found {
        Some((gap, a, b)) if gap <= bound => {
            Clearance { value: gap, step, time, robots: Some((a, b)), exact: true }
        }
        _ => Clearance { value: bound, step, time, robots: None, exact: false },
    };
    let now = clearance(best);
    ledger.last_clearance = Some(now);
    Clearance::keep_smaller(&mut ledger.min_clearance, now);
    for &swarm in &grid.swarms {
        let c = clearance(grid.found.get(&swarm).copied());
        let slot = ledger.swarm_min_clearance.entry(swarm).or_insert(c);
        if c.value < slot.value {
            *slot = c;
        }
    }
}
