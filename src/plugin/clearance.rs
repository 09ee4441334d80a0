//! The minimum inter-swarm clearance after each physics step, from a grid of the clearance
//! horizon.

use std::collections::BTreeMap;

use bevy::prelude::*;

use super::contacts::{Touch, ball_gap, ordered, rounding};
use super::{Clearance, ContactKind, ContactLedger, ContactSettings, Swarm};

/// The swarms the clearance measures between.
pub(crate) type ClearanceSwarms<'w, 's> = Query<'w, 's, &'static Swarm>;

/// One robot in the clearance grid.
#[derive(Clone, Copy)]
struct GridEntry {
    cell: (i32, i32),
    position: Vec2,
    radius: f32,
    swarm: Entity,
    robot: Entity,
}

/// Reused buffers of the clearance grid, and what it found this step.
#[derive(Default)]
pub(crate) struct ClearanceGrid {
    entries: Vec<GridEntry>,
    /// The inter-swarm pairs within the contact tolerance, for the contact pass.
    touches: Vec<Touch>,
    /// The smallest gap found this step, with its pair.
    best: Option<(f32, Entity, Entity)>,
    /// Every pair not found is farther apart than this.
    bound: f32,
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

/// A swarm's covering disc and the bounding box of its robots' centres, accumulated from its
/// robots.
struct Disc {
    swarm: Entity,
    /// Its robots' entries.
    robots: std::ops::Range<usize>,
    sum: bevy::math::DVec2,
    center: Vec2,
    radius: f32,
    robot_radius: f32,
    /// The box of the finite centres (`f32::min` and `max` pass over NaN).
    lo: Vec2,
    hi: Vec2,
}

/// The distance from `p` to the box `lo..hi` (0 inside it): no point of the box is nearer.
fn box_distance(p: Vec2, lo: Vec2, hi: Vec2) -> f32 {
    (lo - p).max(p - hi).max(Vec2::ZERO).length()
}

/// The offset between two swarms' boxes (zero where they overlap): no two of their points are
/// nearer than its length.
fn boxes_offset(a: &Disc, b: &Disc) -> Vec2 {
    (b.lo - a.hi).max(a.lo - b.hi).max(Vec2::ZERO)
}

impl ClearanceGrid {
    /// Measures the minimum inter-swarm clearance after the step with a uniform grid (cells
    /// of the clearance horizon): each robot is compared only with robots in its own and the
    /// eight neighbouring cells, so the cost grows with the number of robots, not its square.
    ///
    /// Every inter-swarm pair within the contact tolerance is among the pairs it measures: it
    /// keeps them for the contact pass ([`ClearanceGrid::touches`]).
    pub(crate) fn measure<R>(
        &mut self,
        settings: &ContactSettings,
        swarms: impl Iterator<Item = (Entity, f32, R)>,
    ) where
        R: Iterator<Item = (Entity, Vec2, f32)>,
    {
        let grid = self;
        grid.touches.clear();
        let relative = settings.relative_tolerance.max(0.0);
        // The robots, swarm by swarm, and the disc covering each swarm and the box of its
        // centres. A robot farther than the horizon from every other swarm's disc or box has no
        // pair within the horizon: only the others go into the grid, so swarms far apart cost
        // one pass over the robots.
        grid.entries.clear();
        grid.discs.clear();
        let (mut max_radius, mut safe, mut scale) = (0.0f32, 0.0f32, 0.0f32);
        for (swarm, safe_distance, robots) in swarms {
            safe = safe.max(safe_distance);
            let start = grid.entries.len();
            let mut disc: Option<Disc> = None;
            for (robot, position, radius) in robots {
                max_radius = max_radius.max(radius);
                scale = scale.max(position.abs().max_element());
                grid.entries.push(GridEntry { cell: (0, 0), position, radius, swarm, robot });
                match &mut disc {
                    Some(d) => {
                        d.sum += position.as_dvec2();
                        d.robot_radius = d.robot_radius.max(radius);
                        (d.lo, d.hi) = (d.lo.min(position), d.hi.max(position));
                    }
                    None => {
                        disc = Some(Disc {
                            swarm,
                            robots: start..start,
                            sum: position.as_dvec2(),
                            center: Vec2::ZERO,
                            radius: 0.0,
                            robot_radius: radius,
                            lo: position,
                            hi: position,
                        })
                    }
                }
            }
            if let Some(mut d) = disc {
                d.robots.end = grid.entries.len();
                d.center = (d.sum / d.robots.len() as f64).as_vec2();
                grid.discs.push(d);
            }
        }
        let horizon = settings.clearance_horizon.unwrap_or(safe).max(4.0 * max_radius);
        // An infinite horizon (or robots of no size) puts every robot in one cell: every pair is
        // measured. (Returning here instead would hand the contact pass no inter-swarm touches.)
        let cell = match horizon + 2.0 * max_radius {
            cell if cell > 0.0 => cell,
            _ => f32::INFINITY,
        };
        // The boxes' distances below are exact lower bounds but for the gaps' own rounding.
        let slack = rounding(scale);
        // Swarms whose boxes come within the horizon of each other (if two boxes are farther
        // apart, so is every robot of one from the other): compared squared, the cheap test
        // first.
        let discs = &grid.discs;
        grid.near.clear();
        grid.near_start.clear();
        for a in discs {
            grid.near_start.push(grid.near.len());
            grid.near.extend((0..discs.len()).filter(|&b| {
                let d = &discs[b];
                let reach = horizon + a.robot_radius + d.robot_radius + slack;
                d.swarm != a.swarm && boxes_offset(a, d).length_squared() < reach * reach
            }));
        }
        grid.near_start.push(grid.near.len());
        // The covering discs of the swarms that have a swarm near (the others' robots are left
        // out below whatever their disc), and of those pairs the ones whose discs also come
        // within the horizon.
        for (k, d) in grid.discs.iter_mut().enumerate() {
            if grid.near_start[k] < grid.near_start[k + 1] {
                for e in &grid.entries[d.robots.clone()] {
                    d.radius = d.radius.max(e.position.distance(d.center));
                }
            }
        }
        let discs = &grid.discs;
        let (mut kept, mut from) = (0, 0);
        for a in 0..discs.len() {
            let to = grid.near_start[a + 1];
            grid.near_start[a] = kept;
            let outer = discs[a].radius + discs[a].robot_radius;
            for k in from..to {
                let d = &discs[grid.near[k]];
                if discs[a].center.distance(d.center) - outer - d.radius - d.robot_radius < horizon
                {
                    grid.near[kept] = grid.near[k];
                    kept += 1;
                }
            }
            from = to;
        }
        grid.near_start[discs.len()] = kept;
        grid.near.truncate(kept);
        // Entries are still in swarm order, like the discs: the robots near another swarm, in
        // their order.
        let (discs, near, near_start) = (&grid.discs, &grid.near, &grid.near_start);
        let mut kept = 0;
        for (k, d) in discs.iter().enumerate() {
            let near = &near[near_start[k]..near_start[k + 1]];
            for i in d.robots.clone().filter(|_| !near.is_empty()) {
                let e = grid.entries[i];
                let near_one = |&b: &usize| {
                    let d = &discs[b];
                    let robots = e.radius + d.robot_radius;
                    box_distance(e.position, d.lo, d.hi) - robots - slack < horizon
                        && e.position.distance(d.center) - d.radius - d.robot_radius - e.radius
                            < horizon
                };
                if near.iter().any(near_one) {
                    grid.entries[kept] = e;
                    kept += 1;
                }
            }
        }
        grid.entries.truncate(kept);
        // Every pair not found below is more than the horizon apart: pairs beyond the
        // neighbouring cells have centres more than `cell` apart, and robots left out of the grid
        // are farther than the horizon from every other swarm.
        grid.bound = horizon;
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
        let (entries, found, touches) = (&grid.entries, &mut grid.found, &mut grid.touches);
        let mut best: Option<(f32, Entity, Entity)> = None;
        for (i, e) in entries.iter().enumerate() {
            for dx in -1..=1 {
                for dy in -1..=1 {
                    let key = (e.cell.0.saturating_add(dx), e.cell.1.saturating_add(dy));
                    let start = entries.partition_point(|x| x.cell < key);
                    for (j, o) in
                        entries[start..].iter().enumerate().take_while(|(_, x)| x.cell == key)
                    {
                        if start + j <= i || o.swarm == e.swarm {
                            continue;
                        }
                        let gap = ball_gap(e.position, e.radius, o.position, o.radius);
                        let pair = ordered(e.robot, o.robot);
                        if gap <= relative * e.radius.min(o.radius) {
                            touches.push(Touch {
                                pair,
                                gap,
                                kind: ContactKind::Inter,
                                robot: (e.robot, e.swarm),
                                other: (o.robot, Some(o.swarm)),
                            });
                        }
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
        grid.best = best;
        grid.swarms.extend(grid.discs.iter().map(|d| d.swarm));
        grid.swarms.sort_unstable();
        grid.swarms.dedup();
    }

    /// The inter-swarm pairs within the contact tolerance that [`ClearanceGrid::measure`]
    /// found.
    pub(crate) fn touches(&self) -> &[Touch] {
        &self.touches
    }

    /// Writes what [`ClearanceGrid::measure`] found into the ledger: this step's clearance,
    /// and the smallest so far, of all and of each swarm.
    pub(crate) fn record(&self, ledger: &mut ContactLedger, step: u64, time: f32) {
        if self.swarms.len() < 2 {
            ledger.last_clearance = None;
            return;
        }
        let bound = self.bound;
        let clearance = |found: Option<(f32, Entity, Entity)>| match found {
            Some((gap, a, b)) if gap <= bound => {
                Clearance { value: gap, step, time, robots: Some((a, b)), exact: true }
            }
            _ => Clearance { value: bound, step, time, robots: None, exact: false },
        };
        let now = clearance(self.best);
        ledger.last_clearance = Some(now);
        Clearance::keep_smaller(&mut ledger.min_clearance, now);
        for &swarm in &self.swarms {
            let c = clearance(self.found.get(&swarm).copied());
            let slot = ledger.swarm_min_clearance.entry(swarm).or_insert(c);
            if c.value < slot.value {
                *slot = c;
            }
        }
    }
}
