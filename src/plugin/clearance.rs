//! The minimum inter-swarm clearance after each physics step, from a grid of the clearance
//! horizon.

use crate::dim::{DVect, Vect, narrow, wide};
use bevy::prelude::*;

use super::contacts::{Touch, ball_gap, ordered, rounding};
use super::dense_grid::DenseGrid;
use super::near_pairs::{Item, NearPairs};
use super::obstacles::box_offset;
use super::{Clearance, ContactKind, ContactLedger, ContactSettings};

/// One robot in the clearance grid.
#[derive(Clone, Copy)]
struct GridEntry {
    cell: (i32, i32),
    position: Vect,
    radius: f32,
    swarm: Entity,
    /// Its swarm's index among the discs.
    disc: u32,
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
    /// Each disc's smallest gap found this step, with its pair (`None` where its swarm had no
    /// pair measured).
    found: Vec<Option<(f32, Entity, Entity)>>,
    /// The disc covering each swarm this step.
    discs: Vec<Disc>,
    /// Each disc's box centre and reach (for `near`), and for each disc the discs whose boxes
    /// come within the horizon of its box.
    reaches: Vec<Item>,
    near: NearPairs,
    /// The finer grid of [`ClearanceGrid::pairs_by_nearest`], and its touches with their
    /// place in the entries' order.
    fine: DenseGrid,
    ordered_touches: Vec<((u32, u32), Touch)>,
    /// Each disc's smallest gap met by [`ClearanceGrid::pairs_by_nearest`].
    met_by_disc: Vec<Option<Met>>,
    /// The entries' sort keys, their order (places before the sort) at the last sort, and the
    /// entries before it ([`ClearanceGrid::sort_by_cell`]).
    keys: Vec<(u64, u32)>,
    sorted: Vec<u32>,
    spare: Vec<GridEntry>,
    /// The swarms of the ledger's last clearances as [`ClearanceGrid::keep_swarm_minima`]
    /// last sorted them, their places in that order, and the swarms it adds to the map.
    sorted_for: Vec<Entity>,
    by_swarm: Vec<u32>,
    new_swarms: Vec<(Entity, Clearance)>,
    /// Whether [`ClearanceGrid::pairs_by_nearest`] runs whatever the crowd (tests compare
    /// the two passes).
    #[cfg(test)]
    nearest: Option<bool>,
}

impl GridEntry {
    /// The inter-swarm touch of this robot and `other` (their `pair`, ordered) at `gap`.
    fn touch(&self, other: &GridEntry, pair: (Entity, Entity), gap: f32) -> Touch {
        Touch {
            pair,
            gap,
            kind: ContactKind::Inter,
            robot: (self.robot, self.swarm),
            other: (other.robot, Some(other.swarm)),
        }
    }
}

/// A gap, the pair's place in the entries' order, and the pair.
type Met = (f32, (u32, u32), (Entity, Entity));

/// From this many robots in the grid a dense crowd is searched robot by robot
/// ([`ClearanceGrid::pairs_by_nearest`]).
const NEAREST_FROM: usize = 256;

/// A swarm's covering disc and the bounding box of its robots' centres, accumulated from its
/// robots.
struct Disc {
    swarm: Entity,
    /// Its robots' entries.
    robots: std::ops::Range<usize>,
    sum: DVect,
    center: Vect,
    radius: f32,
    robot_radius: f32,
    /// The box of the centres. `Vec2::min` and `max` are selects: a NaN centre after the
    /// first makes the box NaN, which the box tests may take as near (a `max` with a NaN on
    /// its left gives its right side), leaving the choice to the disc tests.
    lo: Vect,
    hi: Vect,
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
        R: Iterator<Item = (Entity, Vect, f32)>,
    {
        self.touches.clear();
        let relative = settings.relative_tolerance.max(0.0);
        // The robots, swarm by swarm, and the disc covering each swarm and the box of its
        // centres. A robot farther than the horizon from every other swarm's disc or box has no
        // pair within the horizon: only the others go into the grid, so swarms far apart cost
        // one pass over the robots.
        self.entries.clear();
        self.discs.clear();
        let (mut max_radius, mut safe, mut scale) = (0.0f32, 0.0f32, 0.0f32);
        for (swarm, safe_distance, robots) in swarms {
            safe = safe.max(safe_distance);
            let start = self.entries.len();
            // Seeded with NaN: `f32::max` and `Vec2`'s `min` and `max` (selects that take the
            // right side when the comparison fails) then give the first robot's own values.
            let mut d = Disc {
                swarm,
                robots: start..start,
                sum: DVect::ZERO,
                center: Vect::ZERO,
                radius: 0.0,
                robot_radius: f32::NAN,
                lo: Vect::NAN,
                hi: Vect::NAN,
            };
            for (robot, position, radius) in robots {
                max_radius = max_radius.max(radius);
                scale = scale.max(position.abs().max_element());
                let disc = self.discs.len() as u32;
                self.entries.push(GridEntry { cell: (0, 0), position, radius, swarm, disc, robot });
                d.sum += wide(position);
                d.robot_radius = d.robot_radius.max(radius);
                (d.lo, d.hi) = (d.lo.min(position), d.hi.max(position));
            }
            d.robots.end = self.entries.len();
            if !d.robots.is_empty() {
                d.center = narrow(d.sum / d.robots.len() as f64);
                self.discs.push(d);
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
        // Swarms of a robot or two (a crowd's) are not worth sorting out: every robot goes into
        // the grid, which finds the same pairs within the horizon (the robots left out below
        // have none).
        if self.entries.len() >= 2 * self.discs.len() {
            self.keep_robots_near_other_swarms(horizon, slack, scale);
        }
        // Every pair not found below is more than the horizon apart: pairs beyond the
        // neighbouring cells have centres more than `cell` apart, and robots left out of the grid
        // are farther than the horizon from every other swarm.
        self.bound = horizon;
        let cell_of = |p: Vect| {
            let c = (p / cell).floor();
            (c.x.clamp(-1e9, 1e9) as i32, c.y.clamp(-1e9, 1e9) as i32)
        };
        for entry in &mut self.entries {
            entry.cell = cell_of(entry.position);
        }
        self.sort_by_cell();
        self.found.clear();
        self.found.resize(self.discs.len(), None);
        self.best = match self.fine_cell(cell) {
            Some((fine, lo, hi)) => {
                self.fine.rebuild(self.entries.iter().map(|e| e.position), lo, hi, fine);
                self.pairs_by_nearest(fine, relative, horizon, max_radius, slack)
            }
            None => {
                // Centres farther apart than this (squared) have a gap beyond the horizon and the
                // contact tolerance, which the record takes as no pair: skipped before their
                // square root (the factor covers the gap's rounding).
                let reach = horizon.max(relative * max_radius) + 2.0 * max_radius + slack;
                self.pairs_by_cells(relative, (reach * (1.0 + 1e-5)).powi(2))
            }
        };
    }

    /// Sorts the entries by cell, equal cells in swarm and joining order (so ties resolve the
    /// same way): the keys (cell, place) are sorted, not the entries, starting from last step's
    /// order (nearly sorted: few robots change cells between steps). Keys are unique, so
    /// whatever the start, the order is the same.
    fn sort_by_cell(&mut self) {
        // `(x, y)` in order: each flipped at its sign bit to sort as unsigned.
        let flip = |v: i32| u64::from(v as u32 ^ 0x8000_0000);
        let key = |(x, y): (i32, i32)| (flip(x) << 32) | flip(y);
        let n = self.entries.len();
        let entries = &self.entries;
        self.keys.clear();
        match self.sorted.len() == n {
            true => {
                self.keys.extend(self.sorted.iter().map(|&i| (key(entries[i as usize].cell), i)))
            }
            false => self.keys.extend(entries.iter().zip(0..).map(|(e, i)| (key(e.cell), i))),
        }
        self.keys.sort_unstable();
        self.sorted.clear();
        self.sorted.extend(self.keys.iter().map(|&(_, i)| i));
        self.spare.clear();
        self.spare.extend(self.sorted.iter().map(|&i| entries[i as usize]));
        std::mem::swap(&mut self.entries, &mut self.spare);
    }

    /// The cells of a finer grid for [`ClearanceGrid::pairs_by_nearest`] (about a robot a
    /// cell) and the box of the robots, for a crowd dense in the grid's `cell`s; `None` where
    /// [`ClearanceGrid::pairs_by_cells`] is as cheap, or something is not finite.
    fn fine_cell(&self, cell: f32) -> Option<(f32, Vect, Vect)> {
        let n = self.entries.len();
        #[cfg(test)]
        let small = self.nearest.is_none() && n < NEAREST_FROM;
        #[cfg(not(test))]
        let small = n < NEAREST_FROM;
        let finite = |e: &GridEntry| e.position.is_finite() && e.radius.is_finite();
        if small || n == 0 || !cell.is_finite() || !self.entries.iter().all(finite) {
            return None;
        }
        // Robots an occupied cell of the grid (the entries are sorted by cell).
        let cells = 1 + self.entries.windows(2).filter(|w| w[0].cell != w[1].cell).count();
        let dense = n as f32 / cells as f32;
        let fine = cell / dense.sqrt().floor().clamp(2.0, 8.0);
        let (lo, hi) =
            self.entries.iter().fold((Vect::INFINITY, Vect::NEG_INFINITY), |(lo, hi), e| {
                (lo.min(e.position), hi.max(e.position))
            });
        // A few cells a robot at most: the crowd fills its box.
        let few = DenseGrid::cells_over(lo, hi, fine).is_some_and(|c| c <= 4 * n as u64 + 64);
        #[cfg(test)]
        if let Some(nearest) = self.nearest {
            return (nearest && few).then_some((fine, lo, hi));
        }
        (dense >= 8.0 && few).then_some((fine, lo, hi))
    }

    /// Every inter-swarm pair in the same or neighbouring cells of the grid, each once, in the
    /// entries' order (`(i, k)`, `i < k`, by `i` then `k`): each disc keeps its smallest gap, of
    /// equal ones the pair met first; the smallest of all is returned. Pairs whose centres are
    /// farther apart than `√far` count as none and are skipped.
    fn pairs_by_cells(&mut self, relative: f32, far: f32) -> Option<(f32, Entity, Entity)> {
        let (entries, found, touches) = (&self.entries, &mut self.found, &mut self.touches);
        let mut best: Option<(f32, Entity, Entity)> = None;
        // Each pair once, from the entry that comes first. The entries are sorted by cell, `x`
        // first: the three cells `(x, y − 1..=y + 1)` of a column are one run of them, and as
        // `e` moves on in that order each column's run starts no earlier, so one cursor a
        // column finds it. The column to the left holds only entries before `e`. (Cells are
        // clamped far inside `i32`, so the neighbours never saturate into each other.)
        let mut cursors = [0usize; 2];
        for (i, e) in entries.iter().enumerate() {
            for (dx, cursor) in (0..=1).zip(&mut cursors) {
                let x = e.cell.0 + dx;
                let (first, last) = ((x, e.cell.1 - 1), (x, e.cell.1 + 1));
                while entries.get(*cursor).is_some_and(|o| o.cell < first) {
                    *cursor += 1;
                }
                let column = entries.iter().enumerate().skip((*cursor).max(i + 1));
                for (k, o) in column.take_while(|(_, o)| o.cell <= last) {
                    if k <= i || o.swarm == e.swarm || e.position.distance_squared(o.position) > far
                    {
                        continue;
                    }
                    let gap = ball_gap(e.position, e.radius, o.position, o.radius);
                    let pair = ordered(e.robot, o.robot);
                    if gap <= relative * e.radius.min(o.radius) {
                        touches.push(e.touch(o, pair, gap));
                    }
                    for s in [e.disc, o.disc] {
                        let slot = found[s as usize].get_or_insert((f32::INFINITY, pair.0, pair.1));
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
        best
    }

    /// What [`ClearanceGrid::pairs_by_cells`] finds, the same bits, for a crowd: each robot
    /// searches a grid of `fine` cells ring by ring, nearest first, until no robot left can
    /// come within its smallest gap so far (or the contact tolerance, or the `horizon`), and
    /// of equal gaps keeps the pair that comes first in the entries' order, as the grid's pass
    /// meets them. Pairs beyond the horizon it may leave out count as none there too.
    fn pairs_by_nearest(
        &mut self,
        fine: f32,
        relative: f32,
        horizon: f32,
        max_radius: f32,
        slack: f32,
    ) -> Option<(f32, Entity, Entity)> {
        let earlier =
            |a: &Met, b: &Option<Met>| b.is_none_or(|b| a.0 < b.0 || (a.0 == b.0 && a.1 < b.1));
        let entries = &self.entries;
        let mut touches = std::mem::take(&mut self.ordered_touches);
        touches.clear();
        let mut best: Option<Met> = None;
        let by_disc = &mut self.met_by_disc;
        by_disc.clear();
        by_disc.resize(self.discs.len(), None);
        for (i, e) in entries.iter().enumerate() {
            let mut mine: Option<Met> = None;
            let tolerance = relative * e.radius;
            let cell = self.fine.cell_of(e.position);
            // The rings end where nothing beyond can matter (`wanted` is at most the horizon
            // or the tolerance, both finite here) or past the grid's edge.
            for ring in 0.. {
                // A robot in this ring or beyond is at least `ring − 1` cells away, but for
                // the rounding of the cells (a robot lies within `ε |p|` of its cell) and of
                // the gap (the slack and the factor).
                let apart = (ring - 1).max(0) as f32 * fine * (1.0 - 1e-5);
                let least = apart - e.radius - max_radius - slack;
                let wanted = mine.map_or(f32::INFINITY, |m| m.0).min(horizon).max(tolerance);
                if least > wanted || !self.fine.has_ring(cell, ring) {
                    break;
                }
                // Robots farther than this (squared) have a gap above the one wanted: their
                // square roots are skipped (not where the gap wanted is an overlap's).
                let beyond = (wanted + e.radius + max_radius) * (1.0 + 1e-5) + slack;
                let far = if beyond > 0.0 { beyond * beyond } else { f32::INFINITY };
                self.fine.for_each_in_ring(cell, ring, |k, at| {
                    if e.position.distance_squared(at) > far || k == i {
                        return;
                    }
                    let o = &entries[k];
                    if o.swarm == e.swarm {
                        return;
                    }
                    // As the grid's pass computes it: the earlier entry first.
                    let (first, second) = if i < k { (e, o) } else { (o, e) };
                    let gap =
                        ball_gap(first.position, first.radius, second.position, second.radius);
                    let met = (gap, (i.min(k) as u32, i.max(k) as u32), ordered(e.robot, o.robot));
                    if i < k && gap <= relative * e.radius.min(o.radius) {
                        touches.push((met.1, e.touch(o, met.2, gap)));
                    }
                    if earlier(&met, &mine) {
                        mine = Some(met);
                    }
                });
            }
            if let Some(met) = mine {
                let slot = &mut by_disc[e.disc as usize];
                if earlier(&met, slot) {
                    *slot = Some(met);
                }
                if earlier(&met, &best) {
                    best = Some(met);
                }
            }
        }
        for (found, met) in self.found.iter_mut().zip(by_disc.iter()) {
            *found = met.map(|(gap, _, (a, b))| (gap, a, b));
        }
        touches.sort_unstable_by_key(|(key, _)| *key);
        self.touches.extend(touches.drain(..).map(|(_, t)| t));
        self.ordered_touches = touches;
        best.map(|(gap, _, (a, b))| (gap, a, b))
    }

    /// Leaves out of the grid the robots farther than the horizon from every other swarm's
    /// box or covering disc.
    fn keep_robots_near_other_swarms(&mut self, horizon: f32, slack: f32, scale: f32) {
        // Swarms whose boxes come within the horizon of each other (if two boxes are farther
        // apart, so is every robot of one from the other), compared squared. Two such boxes
        // have centres closer than the sum of their reaches: half the box's diagonal, its
        // largest robot and half the horizon and slack each (rounded up, and by more than
        // the box centres' rounding at the coordinates' size).
        let discs = &self.discs;
        let half = (horizon + slack) / 2.0;
        self.reaches.clear();
        self.reaches.extend(discs.iter().map(|d| {
            let reach = (d.hi - d.lo).length() / 2.0 + d.robot_radius + half;
            Item::still((d.lo + d.hi) / 2.0, reach * (1.0 + 1e-5) + scale * 1e-6)
        }));
        let near_box = |a: &Disc, d: &Disc| {
            let reach = horizon + a.robot_radius + d.robot_radius + slack;
            let offset = box_offset(a.lo, a.hi, d.lo, d.hi);
            d.swarm != a.swarm && offset.length_squared() < reach * reach
        };
        self.near.find(&self.reaches, 0.0, |a, b| {
            [near_box(&discs[a], &discs[b]), near_box(&discs[b], &discs[a])]
        });
        // The covering discs of the swarms that have a swarm near (the others' robots are left
        // out below whatever their disc).
        for (k, d) in self.discs.iter_mut().enumerate() {
            if !self.near.of(k).is_empty() {
                for e in &self.entries[d.robots.clone()] {
                    d.radius = d.radius.max(e.position.distance(d.center));
                }
            }
        }
        // Entries are still in swarm order, like the discs: the robots within the horizon of a
        // near swarm's box and disc, in their order. Both distances are lower bounds of the
        // robot's gaps to that swarm but for their own rounding (hence the allowance, which
        // also keeps a gap of exactly the horizon, as the grid below measures it).
        let (discs, near) = (&self.discs, &self.near);
        let mut kept = 0;
        for (k, d) in discs.iter().enumerate() {
            let near = near.of(k);
            if near.is_empty() {
                continue;
            }
            for i in d.robots.clone() {
                let e = self.entries[i];
                let near_one = |&b: &u32| {
                    let d = &discs[b as usize];
                    let robots = e.radius + d.robot_radius;
                    box_offset(e.position, e.position, d.lo, d.hi).length() - robots - slack
                        < horizon
                        && e.position.distance(d.center) - d.radius - robots - slack < horizon
                };
                if near.iter().any(near_one) {
                    self.entries[kept] = e;
                    kept += 1;
                }
            }
        }
        self.entries.truncate(kept);
    }

    /// The inter-swarm pairs within the contact tolerance that [`ClearanceGrid::measure`]
    /// found.
    pub(crate) fn touches(&self) -> &[Touch] {
        &self.touches
    }

    /// Writes what [`ClearanceGrid::measure`] found into the ledger: this step's clearance,
    /// and the smallest so far, of all and of each swarm.
    pub(crate) fn record(&mut self, ledger: &mut ContactLedger, step: u64, time: f32) {
        // One disc for each swarm with robots this step.
        ledger.last_swarm_clearance.clear();
        if self.discs.len() < 2 {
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
        let found = self.discs.iter().zip(&self.found).map(|(d, &f)| (d.swarm, clearance(f)));
        ledger.last_swarm_clearance.extend(found);
        self.keep_swarm_minima(ledger);
    }

    /// Keeps each swarm's smallest clearance of the run: the map is walked once, in step with
    /// this step's clearances sorted by swarm (the order is kept while the swarms are the
    /// same), instead of a lookup a swarm; swarms new to the map are added after.
    fn keep_swarm_minima(&mut self, ledger: &mut ContactLedger) {
        let now = &ledger.last_swarm_clearance;
        let same = self.sorted_for.len() == now.len()
            && self.sorted_for.iter().zip(now).all(|(&s, &(swarm, _))| s == swarm);
        if !same {
            self.sorted_for.clear();
            self.sorted_for.extend(now.iter().map(|&(swarm, _)| swarm));
            self.by_swarm.clear();
            self.by_swarm.extend(0..now.len() as u32);
            self.by_swarm.sort_unstable_by_key(|&k| now[k as usize].0);
        }
        let mut kept = ledger.swarm_min_clearance.iter_mut().peekable();
        self.new_swarms.clear();
        for &k in &self.by_swarm {
            let (swarm, c) = now[k as usize];
            while kept.next_if(|(s, _)| **s < swarm).is_some() {}
            match kept.peek_mut() {
                Some((s, slot)) if **s == swarm => {
                    if c.value < slot.value {
                        **slot = c;
                    }
                }
                _ => self.new_swarms.push((swarm, c)),
            }
        }
        ledger.swarm_min_clearance.extend(self.new_swarms.drain(..));
    }
}

#[cfg(all(test, not(feature = "dim3")))]
mod tests {
    use super::*;

    /// Resting swarms tie every step: of pairs at equal gaps, the clearance (of all, and of
    /// each swarm) names the one found first, so the report's pair does not move between
    /// steps or runs.
    #[test]
    fn equal_gaps_keep_the_pair_found_first() {
        let mut world = World::new();
        let mut spawn = |n: usize| (0..n).map(|_| world.spawn_empty().id()).collect::<Vec<_>>();
        let (swarms, robots) = (spawn(5), spawn(5));
        // Three in a row 20 apart (gaps of 10), and two more 20 apart in a cell found later.
        let at = [0.0f32, 20.0, 40.0, 1000.0, 1020.0].map(|x| Vect::new(x, 0.0));
        let mut grid = ClearanceGrid::default();
        let one_robot_swarms =
            (0..5).map(|k| (swarms[k], 100.0, std::iter::once((robots[k], at[k], 5.0))));
        grid.measure(&ContactSettings::default(), one_robot_swarms);
        let mut ledger = ContactLedger::default();
        grid.record(&mut ledger, 1, 0.02);
        let first = Some(ordered(robots[0], robots[1]));
        let now = ledger.last_clearance.unwrap();
        assert_eq!((now.value, now.robots, now.exact), (10.0, first, true));
        // The middle swarm's two pairs tie: the first stays.
        assert_eq!(ledger.swarm_min_clearance[&swarms[1]].robots, first);
        let last = Some(ordered(robots[3], robots[4]));
        assert_eq!(ledger.swarm_min_clearance[&swarms[4]].robots, last);
    }

    /// Each swarm's smallest clearance of the run is kept from step to step while swarms come,
    /// go and change places in the query's order, and a swarm the app took out of the map
    /// comes back with this step's clearance.
    #[test]
    fn each_swarms_smallest_clearance_is_kept_as_swarms_come_and_go() {
        let mut world = World::new();
        let swarms: Vec<Entity> = (0..4).map(|_| world.spawn_empty().id()).collect();
        let robots: Vec<Entity> = (0..4).map(|_| world.spawn_empty().id()).collect();
        let (mut grid, mut ledger) = (ClearanceGrid::default(), ContactLedger::default());
        // One-robot swarms `(k, x)` on the x axis, radius 5, measured in the order given.
        let mut step = |at: &[(usize, f32)], ledger: &mut ContactLedger| {
            let one = |&(k, x): &(usize, f32)| {
                (swarms[k], 100.0, std::iter::once((robots[k], Vect::new(x, 0.0), 5.0)))
            };
            grid.measure(&ContactSettings::default(), at.iter().map(one));
            grid.record(ledger, 1, 0.02);
        };
        let minima = |ledger: &ContactLedger| -> Vec<(usize, f32)> {
            let index = |e: &Entity| swarms.iter().position(|s| s == e).unwrap();
            let mut m: Vec<_> =
                ledger.swarm_min_clearance.iter().map(|(e, c)| (index(e), c.value)).collect();
            m.sort_by_key(|&(k, _)| k);
            m
        };
        // Gaps 10 and 20.
        step(&[(0, 0.0), (1, 20.0), (2, 50.0)], &mut ledger);
        assert_eq!(minima(&ledger), [(0, 10.0), (1, 10.0), (2, 20.0)]);
        // The third closes to a gap of 4, the first drops out, the order turns round.
        step(&[(2, 34.0), (1, 20.0)], &mut ledger);
        assert_eq!(minima(&ledger), [(0, 10.0), (1, 4.0), (2, 4.0)]);
        // Wider again (minima kept), a fourth joins, and the app forgot the second.
        ledger.swarm_min_clearance.remove(&swarms[1]);
        step(&[(3, -60.0), (1, 20.0), (2, 80.0)], &mut ledger);
        assert_eq!(minima(&ledger), [(0, 10.0), (1, 50.0), (2, 4.0), (3, 70.0)]);
        let last: Vec<Entity> = ledger.last_swarm_clearance.iter().map(|&(e, _)| e).collect();
        assert_eq!(last, [swarms[3], swarms[1], swarms[2]]);
    }

    proptest::proptest! {
        /// A crowd searched robot by robot finds what the grid's pass finds, bit for bit:
        /// every disc's smallest gap and its pair (of equal gaps on a lattice, the same one),
        /// the smallest of all, and the touches in the same order.
        #[test]
        fn the_nearest_robot_search_finds_what_the_grid_pass_finds(
            lattice in 4usize..30,
            spacing in proptest::prop_oneof![proptest::strategy::Just(12.0f32), 10.0f32..40.0],
            jitter in proptest::collection::vec((-3.0f32..3.0, -3.0f32..3.0, 0usize..4), 0..60),
            per_swarm in 1usize..4,
            origin in proptest::prop_oneof![proptest::strategy::Just(0.0f32), -2e4f32..2e4],
        ) {
            let mut world = World::new();
            let n = lattice * lattice;
            let mut at: Vec<Vect> = (0..n)
                .map(|k| Vect::new(origin + spacing * (k % lattice) as f32, spacing * (k / lattice) as f32))
                .collect();
            let mut radii = vec![5.0f32; n];
            for (k, &(dx, dy, what)) in jitter.iter().enumerate() {
                let i = (k * 7919) % n;
                match what {
                    0 => at[i] += Vect::new(dx, dy),
                    1 => at[i] = at[(i + 1) % n] + Vect::new(dx, dy) * 0.5,
                    2 => radii[i] = 4.0 + dx.abs(),
                    _ => at[i] = at[(i + lattice) % n],
                }
            }
            let robots: Vec<Entity> = (0..n).map(|_| world.spawn_empty().id()).collect();
            let swarms: Vec<Entity> = (0..n.div_ceil(per_swarm)).map(|_| world.spawn_empty().id()).collect();
            let settings = ContactSettings { relative_tolerance: 0.05, ..default() };
            let measured = |nearest: bool| {
                let mut grid = ClearanceGrid { nearest: Some(nearest), ..default() };
                let members = |s: usize| {
                    (s * per_swarm..((s + 1) * per_swarm).min(n)).map(|i| (robots[i], at[i], radii[i]))
                };
                grid.measure(&settings, (0..swarms.len()).map(|s| (swarms[s], 40.0, members(s))));
                let touches: Vec<_> = grid.touches().iter().map(|t| (t.pair, t.gap.to_bits())).collect();
                let bits = |f: &Option<(f32, Entity, Entity)>| f.map(|(g, a, b)| (g.to_bits(), a, b));
                let found: Vec<_> = grid.found.iter().map(bits).collect();
                (bits(&grid.best), found, touches, grid.bound)
            };
            let (by_cells, by_nearest) = (measured(false), measured(true));
            // Pairs beyond the horizon count as none (the record reads them so).
            type Found = Option<(u32, Entity, Entity)>;
            let within = |(best, found, touches, bound): (Found, Vec<Found>, _, f32)| {
                let keep = |f: Found| f.filter(|f| f32::from_bits(f.0) <= bound);
                (keep(best), found.into_iter().map(keep).collect::<Vec<_>>(), touches)
            };
            proptest::prop_assert_eq!(within(by_cells), within(by_nearest));
        }
    }

    /// Two swarms of two robots in a row at `x` + (−50, 0, `l`, `l` + 50), radius 5, with a
    /// clearance horizon of 100: the clearance as measured.
    fn clearance_of_a_row(x: f32, l: f32) -> Clearance {
        clearance_of_robots_at(x, [-50.0, 0.0, l, l + 50.0], 5.0, 100.0)
    }

    /// Two swarms of two robots on the `x` axis at `x + offsets` (the first two one swarm's),
    /// of `radius`, with a clearance `horizon`: the clearance as measured.
    fn clearance_of_robots_at(x: f32, offsets: [f32; 4], radius: f32, horizon: f32) -> Clearance {
        let mut world = World::new();
        let mut spawn = |n: usize| (0..n).map(|_| world.spawn_empty().id()).collect::<Vec<_>>();
        let (swarms, robots) = (spawn(2), spawn(4));
        let at = offsets.map(|dx| Vect::new(x + dx, 0.0));
        let settings = ContactSettings { clearance_horizon: Some(horizon), ..default() };
        let swarm = |k: usize| {
            let members = (2 * k..2 * k + 2).map(|i| (robots[i], at[i], radius));
            (swarms[k], 100.0, members.collect::<Vec<_>>().into_iter())
        };
        let mut grid = ClearanceGrid::default();
        grid.measure(&settings, (0..2).map(swarm));
        let mut ledger = ContactLedger::default();
        grid.record(&mut ledger, 1, 0.02);
        ledger.last_clearance.unwrap()
    }

    /// Two swarms whose nearest robots are a tenth of a unit inside the horizon, at
    /// coordinates near 1e5 where `f32` keeps 1/128 of a unit: their gap is measured exactly.
    /// The rounding allowance (0.19 there) is what keeps them: without it, or with it taken
    /// the other way, the swarms' boxes or the robot's box distance fall just outside the
    /// horizon and the clearance is only its bound.
    #[test]
    fn a_pair_just_inside_the_horizon_far_from_the_origin_is_measured() {
        for x in [0.0, 1e5] {
            let c = clearance_of_a_row(x, 109.9);
            let gap = (x + 109.9) - x - 10.0;
            assert!(c.exact && c.value == gap && c.value < 100.0, "at {x}: {c:?}");
            // And one just outside is not.
            let c = clearance_of_a_row(x, 110.5);
            assert!(!c.exact && c.value == 100.0, "at {x}: {c:?}");
        }
    }

    /// A gap of exactly the horizon is within it (`gap <= bound` is measured): the boxes'
    /// distance then equals the reach before the rounding allowance, so without the allowance
    /// the swarms' box test (a strict `<`) would leave the pair out.
    #[test]
    fn a_pair_exactly_at_the_horizon_is_measured() {
        for x in [0.0, 1e5] {
            let c = clearance_of_a_row(x, 110.0);
            assert!(c.exact && c.value == 100.0 && c.robots.is_some(), "at {x}: {c:?}");
        }
    }

    /// Robots a hundredth of a unit across, near the origin, 3e-7 inside a horizon of 0.1:
    /// the allowance (16 ε of the coordinates' size, about 4e-6 here) is then larger than the
    /// near-pair search's own margins, and it is what keeps the two swarms a candidate pair.
    #[test]
    fn tiny_robots_just_inside_the_horizon_are_measured() {
        let l = 0.12 - 3e-7;
        let c = clearance_of_robots_at(1.0, [0.0, 0.0, l, l], 0.01, 0.1);
        let gap = (1.0 + l) - 1.0 - 0.02;
        assert!(c.exact && c.value == gap && c.value < 0.1, "{c:?}");
    }
}
