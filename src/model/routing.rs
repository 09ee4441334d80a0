//! Routing round static geometry: a grid search for swarms whose straight line to their goal
//! is blocked.
//!
//! The planner knows nothing of Bevy or Rapier: it sees the world through a `clearance`
//! function (the distance from a point to the nearest obstacle surface, 0 inside one) and a
//! rectangle to search in. Free space is the set of grid cells whose centre is at least the
//! swarm's inflation radius from every obstacle (the configuration space of a disc that
//! size); the search is A* over 8-connected cells ([`pathfinding::directed::astar`]), and the
//! path is shortened by keeping only the cells from which the next kept one is no longer in
//! straight sight.
//!
//! In 3-D (`bevy_fuzzy_swarm3d`) the grid is one of voxels over a box, 26-connected (steps of
//! 10 along an axis, 14 across two, 17 across three; a diagonal step needs every cell it cuts
//! past free), inflated the same way: the plane's grid is the same code with two axes.

use crate::dim::{DIM, Vect};
use pathfinding::prelude::astar;

/// A cell of the grid: its index along each axis.
type At = [usize; DIM];

/// Sight and clearance along a segment are sampled this often, in cells.
const SIGHT_STEP: f32 = 1.0 / 3.0;

/// What the planner found from a start to a target.
#[derive(Debug, Clone, PartialEq)]
pub enum Planned {
    /// The straight segment is clear: no waypoints needed.
    Direct,
    /// Go through these points in order, then to the target (the target is not included).
    Via(Vec<Vect>),
    /// No path of that width connects them.
    Blocked,
}

/// The grid of free cells the search runs on.
pub struct FreeGrid {
    origin: Vect,
    cell: f32,
    /// Cells along each axis.
    size: At,
    free: Vec<bool>,
}

/// At most this many cells: a larger area gets larger cells.
const MAX_CELLS: usize = 250_000;

impl FreeGrid {
    /// The cells of `cell` size over the rectangle `min..max` whose centres keep `radius`
    /// from every obstacle.
    pub fn new(
        min: Vect,
        max: Vect,
        cell: f32,
        radius: f32,
        clearance: impl Fn(Vect) -> f32,
    ) -> Self {
        let extent = (max - min).max(Vect::splat(1.0)).to_array();
        let mut cell = cell.max(1e-3);
        let along = |c: f32| extent.map(|e| ((e / c).ceil() as usize).max(1));
        while along(cell).iter().product::<usize>() > MAX_CELLS {
            cell *= 1.5;
        }
        let size = along(cell);
        let cells = size.iter().product();
        let mut grid = Self { origin: min, cell, size, free: vec![false; cells] };
        // In index order: x fastest, then y (then z).
        for i in 0..cells {
            grid.free[i] = clearance(grid.centre(grid.at(i))) >= radius;
        }
        grid
    }

    /// The cell of index `i` (x fastest).
    fn at(&self, mut i: usize) -> At {
        std::array::from_fn(|k| {
            let c = i % self.size[k];
            i /= self.size[k];
            c
        })
    }

    /// The index of cell `c` (x fastest).
    fn index(&self, c: At) -> usize {
        (0..DIM).rev().fold(0, |i, k| i * self.size[k] + c[k])
    }

    fn centre(&self, c: At) -> Vect {
        self.origin + (Vect::from_array(c.map(|x| x as f32)) + 0.5) * self.cell
    }

    fn cell_of(&self, p: Vect) -> Option<At> {
        let q = ((p - self.origin) / self.cell).floor().to_array();
        let inside = (0..DIM).all(|k| q[k] >= 0.0 && (q[k] as usize) < self.size[k]);
        inside.then(|| q.map(|x| x as usize))
    }

    fn is_free(&self, c: At) -> bool {
        self.free[self.index(c)]
    }

    /// The cell `by` from `c`, where the grid has one.
    fn step(&self, c: At, by: [isize; DIM]) -> Option<At> {
        let mut n = c;
        for k in 0..DIM {
            let x = c[k] as isize + by[k];
            if x < 0 || x >= self.size[k] as isize {
                return None;
            }
            n[k] = x as usize;
        }
        Some(n)
    }

    /// Whether every point of the segment lies in a free cell (sampled at a third of a cell).
    pub fn sees(&self, a: Vect, b: Vect) -> bool {
        let samples = ((a.distance(b) / (self.cell * SIGHT_STEP)).ceil() as usize).max(1);
        (0..=samples).all(|k| {
            let p = a.lerp(b, k as f32 / samples as f32);
            self.cell_of(p).is_some_and(|c| self.is_free(c))
        })
    }

    /// The free cell nearest to `p` (breadth first from `p`'s cell, or the nearest cell of
    /// the grid when `p` lies outside it).
    fn nearest_free(&self, p: Vect) -> Option<At> {
        let q = ((p - self.origin) / self.cell).to_array();
        let start: At = std::array::from_fn(|k| (q[k].max(0.0) as usize).min(self.size[k] - 1));
        let mut seen = vec![false; self.free.len()];
        let mut queue = std::collections::VecDeque::from([start]);
        seen[self.index(start)] = true;
        while let Some(c) = queue.pop_front() {
            if self.is_free(c) {
                return Some(c);
            }
            for n in self.neighbours(c) {
                let i = self.index(n);
                if !seen[i] {
                    seen[i] = true;
                    queue.push_back(n);
                }
            }
        }
        None
    }

    /// The face neighbours of `c`: −x, +x, −y, +y (then −z, +z).
    fn neighbours(&self, c: At) -> impl Iterator<Item = At> + '_ {
        (0..2 * DIM).filter_map(move |k| {
            let mut by = [0; DIM];
            by[k / 2] = if k % 2 == 0 { -1 } else { 1 };
            self.step(c, by)
        })
    }

    /// Free neighbours with their step costs (10 along an axis, 14 across two, 17 across
    /// three), in the order of the offsets with x fastest; a diagonal step needs every cell
    /// beside it free (each nonzero part of the step alone, and each pair in 3-D), so paths
    /// never cut an obstacle's corner.
    fn successors(&self, c: At) -> Vec<(At, u32)> {
        let free = |by: [isize; DIM]| self.step(c, by).is_some_and(|n| self.is_free(n));
        let mut out = Vec::with_capacity(3usize.pow(DIM as u32) - 1);
        for k in 0..3usize.pow(DIM as u32) {
            let by: [isize; DIM] =
                std::array::from_fn(|a| (k / 3usize.pow(a as u32) % 3) as isize - 1);
            let axes = by.iter().filter(|&&d| d != 0).count();
            if axes == 0 || !free(by) {
                continue;
            }
            // Every step by a proper part of `by` (some of its nonzero components) is free.
            let parts = 1u32 << DIM;
            let beside = (1..parts - 1).all(|mask| {
                let part: [isize; DIM] =
                    std::array::from_fn(|a| if mask & (1 << a) != 0 { by[a] } else { 0 });
                part == [0; DIM] || part == by || free(part)
            });
            if !beside {
                continue;
            }
            let n = self.step(c, by).expect("a free step is on the grid");
            out.push((n, [0, 10, 14, 17][axes]));
        }
        out
    }

    /// The cheapest path of free cells from `from` to `to` (A* with the octile distance,
    /// which never overestimates the step costs) and its cost.
    fn cell_path(&self, from: At, to: At) -> Option<(Vec<At>, u32)> {
        let heuristic = |c: &At| octile(std::array::from_fn(|k| c[k].abs_diff(to[k])));
        astar(&from, |&c| self.successors(c), heuristic, |&c| c == to)
    }

    /// A path from `start` to `target` through free cells, shortened to the points where it
    /// turns out of straight sight; [`Planned::Direct`] where the segment itself is free.
    pub fn plan(&self, start: Vect, target: Vect) -> Planned {
        if self.sees(start, target) {
            return Planned::Direct;
        }
        let (Some(from), Some(to)) = (self.nearest_free(start), self.nearest_free(target)) else {
            return Planned::Blocked;
        };
        let Some((cells, _)) = self.cell_path(from, to) else {
            return Planned::Blocked;
        };
        let mut path: Vec<Vect> = Vec::with_capacity(cells.len() + 2);
        path.push(start);
        path.extend(cells.iter().map(|&c| self.centre(c)));
        path.push(target);
        // Keep a point only where the next kept one would be out of sight without it.
        let mut kept = Vec::new();
        let mut at = 0;
        while at + 1 < path.len() {
            let mut next = at + 1;
            while next + 1 < path.len() && self.sees(path[at], path[next + 1]) {
                next += 1;
            }
            if next + 1 < path.len() {
                kept.push(path[next]);
            }
            at = next;
        }
        Planned::Via(kept)
    }
}

/// The cheapest cost between two cells `d` apart along the axes on an open grid (10 a
/// straight step, 14 a diagonal across two axes, 17 across three): the octile distance, A*'s
/// heuristic (never above the cost of a path around obstacles, and equal to it where there
/// are none).
fn octile(d: [usize; DIM]) -> u32 {
    let mut d = d.map(|x| x as u32);
    d.sort_unstable_by(|a, b| b.cmp(a));
    // Along the largest axis, with as many steps across two (and three) axes as the others
    // allow: 10 d₀ + 4 d₁ in the plane, 10 d₀ + 4 d₁ + 3 d₂ in space.
    [10, 4, 3].iter().zip(d).map(|(w, x)| w * x).sum()
}

/// Whether the segment from `a` to `b` keeps `radius` from every obstacle (sampled every
/// `step`), leaving out the parts within `radius` of either end: the swarm is already at
/// one and must go to the other, however close to an obstacle they lie.
pub fn clear_between(
    a: Vect,
    b: Vect,
    radius: f32,
    step: f32,
    clearance: impl Fn(Vect) -> f32,
) -> bool {
    along(a, b, step)
        .all(|p| p.distance(a) < radius || p.distance(b) < radius || clearance(p) >= radius)
}

/// Whether a swarm at `a` sees `b`: the segment keeps `radius` from every obstacle or, where
/// the swarm is already closer than that (pushed against one), never comes closer than it is
/// now; the part within `radius` of `b` is left out (it must reach its target however close
/// to an obstacle that lies). Sampled every `step`.
pub fn seen_from(
    a: Vect,
    b: Vect,
    radius: f32,
    step: f32,
    clearance: impl Fn(Vect) -> f32,
) -> bool {
    let floor = radius.min(clearance(a));
    along(a, b, step).all(|p| p.distance(b) < radius || clearance(p) >= floor)
}

/// Points from `a` to `b` (both included) at most `step` apart.
fn along(a: Vect, b: Vect, step: f32) -> impl Iterator<Item = Vect> {
    let samples = ((a.distance(b) / step.max(1e-3)).ceil() as usize).clamp(1, 100_000);
    (0..=samples).map(move |k| a.lerp(b, k as f32 / samples as f32))
}

/// Plans for a swarm of inflation `radius` (its covering disc plus a margin), and where no
/// path that wide exists, for a single robot's width (`squeeze`), so a swarm is aimed into a
/// narrow corridor only when nothing wider connects. `min..max` is the area searched.
pub fn plan_route(
    start: Vect,
    target: Vect,
    area: (Vect, Vect),
    radius: f32,
    squeeze: f32,
    cell: f32,
    clearance: impl Fn(Vect) -> f32,
) -> Planned {
    let mut once = GridCache::default();
    plan_route_on(start, target, area, (radius, squeeze), cell, clearance, &mut once)
}

/// [`plan_route`] on the grids `cache` keeps: a grid already built for this area, cell and
/// inflation is searched again instead of built again (the same grid, so the same route).
/// The caller clears the cache when the colliders behind `clearance` change.
pub fn plan_route_on(
    start: Vect,
    target: Vect,
    (min, max): (Vect, Vect),
    (radius, squeeze): (f32, f32),
    cell: f32,
    clearance: impl Fn(Vect) -> f32,
    cache: &mut GridCache,
) -> Planned {
    // The common case first, without a grid: the segment keeps the radius everywhere.
    if clear_between(start, target, radius, cell * SIGHT_STEP, &clearance) {
        return Planned::Direct;
    }
    let wide = cache.grid((min, max), cell, radius, &clearance).plan(start, target);
    if wide != Planned::Blocked || squeeze >= radius {
        return wide;
    }
    cache.grid((min, max), cell, squeeze, &clearance).plan(start, target)
}

/// Free grids kept from one plan to the next, so that planning again round colliders that
/// have not changed is a search alone: building a grid (a clearance query for each of up to
/// 250,000 cells) is most of a plan's cost, and the robots of a scene plan on a few grids (one
/// an inflation, the area being the colliders' box wherever the world has walls). The last
/// [`GridCache::KEEP`] grids are kept until [`GridCache::clear`].
#[derive(Default)]
pub struct GridCache {
    grids: Vec<(Vec<u32>, FreeGrid)>,
    /// Grids built.
    pub built: u64,
    /// Plans that searched a grid already built.
    pub reused: u64,
}

impl GridCache {
    /// How many grids are kept (the oldest is dropped for a new one past it).
    pub const KEEP: usize = 8;

    /// Forgets every grid (the colliders changed).
    pub fn clear(&mut self) {
        self.grids.clear();
    }

    /// The grid over `min..max` of `cell` size for `radius`, built where not kept.
    fn grid(
        &mut self,
        (min, max): (Vect, Vect),
        cell: f32,
        radius: f32,
        clearance: impl Fn(Vect) -> f32,
    ) -> &FreeGrid {
        let key: Vec<u32> = (min.to_array().into_iter().chain(max.to_array()))
            .chain([cell, radius])
            .map(f32::to_bits)
            .collect();
        let at = match self.grids.iter().position(|(k, _)| *k == key) {
            Some(at) => {
                self.reused += 1;
                at
            }
            None => {
                if self.grids.len() >= Self::KEEP {
                    self.grids.remove(0);
                }
                self.built += 1;
                self.grids.push((key, FreeGrid::new(min, max, cell, radius, clearance)));
                self.grids.len() - 1
            }
        };
        &self.grids[at].1
    }
}

#[cfg(all(test, not(feature = "dim3")))]
mod tests {
    use super::*;

    /// A wall along x = 500 from y = 0 to 800, 40 thick, in a 1000 × 1000 field.
    fn wall(p: Vect) -> f32 {
        let (c, half) = (Vect::new(500.0, 400.0), Vect::new(20.0, 400.0));
        let d = ((p - c).abs() - half).max(Vect::ZERO).length();
        // The field's own edges.
        d.min(p.x).min(p.y).min(1000.0 - p.x).min(1000.0 - p.y)
    }

    fn bounds() -> (Vect, Vect) {
        (Vect::ZERO, Vect::splat(1000.0))
    }

    #[test]
    fn sight_ends_at_the_grid_s_edges_wherever_the_grid_lies() {
        // Open space, searched only over 100..300 × 100..300.
        let open = |_: Vect| f32::INFINITY;
        let grid = FreeGrid::new(Vect::splat(100.0), Vect::splat(300.0), 10.0, 5.0, open);
        let at = Vect::splat(150.0);
        assert!(grid.sees(at, Vect::splat(290.0)));
        let just_past = [(305.0, 150.0), (150.0, 305.0), (95.0, 150.0), (150.0, 95.0)];
        for outside in [(350.0, 150.0), (50.0, 150.0), (150.0, 350.0), (150.0, 50.0)]
            .into_iter()
            .chain(just_past)
        {
            assert!(!grid.sees(at, Vect::from(outside)), "{outside:?}");
        }
        assert_eq!(grid.plan(at, Vect::splat(290.0)), Planned::Direct);
        // Cells are where their points are: the wall blocks sight across it, in the bottom
        // row too, and not above its end.
        let walled = FreeGrid::new(Vect::ZERO, Vect::splat(1000.0), 10.0, 5.0, wall);
        for y in [5.0, 300.0, 795.0] {
            assert!(!walled.sees(Vect::new(100.0, y), Vect::new(900.0, y)), "y {y}");
            assert!(walled.sees(Vect::new(100.0, y), Vect::new(400.0, y)), "y {y}");
        }
        assert!(walled.sees(Vect::new(100.0, 900.0), Vect::new(900.0, 900.0)));
        // A wall 2 thick is not stepped over, whatever the segment's phase against the cells.
        let thin = |p: Vect| (p.x - 500.0).abs() - 1.0;
        let grid = FreeGrid::new(Vect::ZERO, Vect::splat(1000.0), 10.0, 5.0, thin);
        for k in 0..10 {
            let from = Vect::new(100.0 + 3.7 * k as f32, 200.0);
            assert!(!grid.sees(from, Vect::new(900.0 - 2.9 * k as f32, 260.0)), "{k}");
        }
    }

    #[test]
    fn a_clear_line_needs_no_waypoints() {
        let planned = plan_route(
            Vect::new(100.0, 900.0),
            Vect::new(900.0, 900.0),
            bounds(),
            50.0,
            10.0,
            10.0,
            wall,
        );
        assert_eq!(planned, Planned::Direct);
    }

    #[test]
    fn a_blocked_line_goes_round_the_end_of_the_wall_with_room_to_spare() {
        let (start, target) = (Vect::new(200.0, 300.0), Vect::new(800.0, 300.0));
        let Planned::Via(points) = plan_route(start, target, bounds(), 60.0, 10.0, 10.0, wall)
        else {
            panic!("expected a route");
        };
        assert!(!points.is_empty() && points.len() <= 4, "{points:?}");
        // Every leg keeps the inflation radius (less a cell) from the wall, and the route
        // goes over its end (y > 800).
        let mut legs = vec![start];
        legs.extend(&points);
        legs.push(target);
        for pair in legs.windows(2) {
            for k in 0..=100 {
                let p = pair[0].lerp(pair[1], k as f32 / 100.0);
                assert!(
                    wall(p) >= 60.0 - 10.0 || p.distance(start) < 1.0 || p.distance(target) < 1.0,
                    "{p} on {pair:?}"
                );
            }
        }
        assert!(points.iter().any(|p| p.y > 800.0), "{points:?}");
    }

    /// Walls along x = 500 with a 60-wide gap at y = 480..540; `open_top` leaves the field
    /// open above y = 800 as well.
    fn gapped(open_top: bool) -> impl Fn(Vect) -> f32 {
        move |p: Vect| {
            let slab = |c: Vect, h: Vect| ((p - c).abs() - h).max(Vect::ZERO).length();
            let below = slab(Vect::new(500.0, 240.0), Vect::new(20.0, 240.0));
            let above = match open_top {
                true => slab(Vect::new(500.0, 670.0), Vect::new(20.0, 130.0)),
                false => slab(Vect::new(500.0, 770.0), Vect::new(20.0, 230.0)),
            };
            below.min(above).min(p.x).min(p.y).min(1000.0 - p.x).min(1000.0 - p.y)
        }
    }

    #[test]
    fn a_gap_too_narrow_for_the_swarm_is_used_only_when_nothing_else_connects() {
        let (start, target) = (Vect::new(200.0, 300.0), Vect::new(800.0, 300.0));
        let in_gap = |p: &Vect| (p.x - 500.0).abs() < 60.0 && (470.0..=550.0).contains(&p.y);
        let closed = gapped(false);
        let grid = FreeGrid::new(Vect::ZERO, Vect::splat(1000.0), 10.0, 60.0, &closed);
        assert_eq!(grid.plan(start, target), Planned::Blocked);
        let Planned::Via(points) = plan_route(start, target, bounds(), 60.0, 12.0, 10.0, &closed)
        else {
            panic!("the robots' width fits the gap");
        };
        assert!(points.iter().any(in_gap), "{points:?}");
        // With the field open above the walls, the wide way round is taken instead.
        let Planned::Via(points) =
            plan_route(start, target, bounds(), 60.0, 12.0, 10.0, gapped(true))
        else {
            panic!("expected a route");
        };
        assert!(!points.iter().any(in_gap) && points.iter().any(|p| p.y > 800.0), "{points:?}");
    }

    /// Plans on kept grids are the plans made afresh; a grid is built once for each inflation
    /// and area, searched again by every later plan on it, and built again after a clear.
    #[test]
    fn kept_grids_give_the_same_routes_and_are_built_once() {
        let mut cache = GridCache::default();
        let closed = gapped(false);
        let ends = [
            (200.0, 300.0, 800.0, 300.0),
            (150.0, 200.0, 850.0, 350.0),
            (250.0, 250.0, 750.0, 250.0),
        ];
        for (k, &(ax, ay, bx, by)) in ends.iter().enumerate() {
            let (a, b) = (Vect::new(ax, ay), Vect::new(bx, by));
            let fresh = plan_route(a, b, bounds(), 60.0, 12.0, 10.0, &closed);
            let kept = plan_route_on(a, b, bounds(), (60.0, 12.0), 10.0, &closed, &mut cache);
            assert!(matches!(fresh, Planned::Via(_)), "{fresh:?}");
            assert_eq!(kept, fresh);
            // The wide grid finds no way, the squeezed one does: two grids, built at the first
            // plan and searched by the others.
            assert_eq!((cache.built, cache.reused), (2, 2 * k as u64));
        }
        cache.clear();
        let (a, b) = (Vect::new(200.0, 300.0), Vect::new(800.0, 300.0));
        plan_route_on(a, b, bounds(), (60.0, 12.0), 10.0, &closed, &mut cache);
        assert_eq!(cache.built, 4, "cleared, built again");
        // Another area is another grid.
        let smaller = (Vect::ZERO, Vect::splat(990.0));
        plan_route_on(a, b, smaller, (60.0, 12.0), 10.0, &closed, &mut cache);
        assert_eq!(cache.built, 6);
    }

    #[test]
    fn a_start_inside_the_inflated_region_still_gets_a_route() {
        // 30 from the wall with an inflation of 60: the search starts from the nearest free cell.
        let planned = plan_route(
            Vect::new(450.0, 300.0),
            Vect::new(800.0, 300.0),
            bounds(),
            60.0,
            10.0,
            10.0,
            wall,
        );
        assert!(matches!(planned, Planned::Via(ref p) if !p.is_empty()), "{planned:?}");
    }

    /// A grid of unit cells over `width × height` whose blocked cells are `blocked` (radius
    /// 0.25, so a cell is free exactly when its centre is).
    fn bitmap(width: usize, height: usize, blocked: &[bool]) -> FreeGrid {
        let clearance = move |p: Vect| {
            let (x, y) = (p.x.floor() as usize, p.y.floor() as usize);
            if blocked[y * width + x] { 0.0 } else { f32::INFINITY }
        };
        let size = Vect::new(width as f32, height as f32);
        FreeGrid::new(Vect::ZERO, size, 1.0, 0.25, clearance)
    }

    /// Brute force: Dijkstra over the same moves, written out again (8 neighbours, 10
    /// straight, 14 diagonal, a diagonal only between two free side cells).
    fn cheapest(
        width: usize,
        height: usize,
        blocked: &[bool],
        from: (usize, usize),
        to: (usize, usize),
    ) -> Option<u32> {
        let free = |x: isize, y: isize| {
            x >= 0
                && y >= 0
                && (x as usize) < width
                && (y as usize) < height
                && !blocked[y as usize * width + x as usize]
        };
        let mut cost = vec![u32::MAX; width * height];
        let mut done = vec![false; width * height];
        cost[from.1 * width + from.0] = 0;
        loop {
            let i = (0..cost.len())
                .filter(|&i| !done[i] && cost[i] < u32::MAX)
                .min_by_key(|&i| cost[i])?;
            let (x, y) = ((i % width) as isize, (i / width) as isize);
            if (x as usize, y as usize) == to {
                return Some(cost[i]);
            }
            done[i] = true;
            for (dx, dy) in [(-1, -1), (0, -1), (1, -1), (-1, 0), (1, 0), (-1, 1), (0, 1), (1, 1)] {
                let diagonal = dx != 0 && dy != 0;
                if !free(x + dx, y + dy) || diagonal && !(free(x + dx, y) && free(x, y + dy)) {
                    continue;
                }
                let j = (y + dy) as usize * width + (x + dx) as usize;
                cost[j] = cost[j].min(cost[i] + if diagonal { 14 } else { 10 });
            }
        }
    }

    /// A small xorshift for the random grids (the test draws the same grids every run).
    fn draws(seed: u64) -> impl FnMut() -> u64 {
        let mut s = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
        move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            s
        }
    }

    #[test]
    fn every_cell_path_is_as_cheap_as_brute_force_finds_and_never_cuts_a_corner() {
        let (width, height) = (12, 10);
        let mut reachable = 0;
        for seed in 0..60 {
            let mut next = draws(seed);
            let blocked: Vec<bool> = (0..width * height).map(|_| next() % 100 < 30).collect();
            let grid = bitmap(width, height, &blocked);
            let free: Vec<(usize, usize)> = (0..width * height)
                .filter(|&i| !blocked[i])
                .map(|i| (i % width, i / width))
                .collect();
            for _ in 0..8 {
                let from = free[next() as usize % free.len()];
                let to = free[next() as usize % free.len()];
                let expected = cheapest(width, height, &blocked, from, to);
                let found = grid.cell_path([from.0, from.1], [to.0, to.1]);
                assert_eq!(
                    found.as_ref().map(|f| f.1),
                    expected,
                    "seed {seed}: {from:?} -> {to:?}"
                );
                let Some((cells, cost)) = found else { continue };
                reachable += 1;
                // The path is made of the moves it is priced at, through free cells only.
                let mut priced = 0;
                for step in cells.windows(2) {
                    let (a, b) = (step[0], step[1]);
                    let (dx, dy) = (a[0].abs_diff(b[0]), a[1].abs_diff(b[1]));
                    assert!(dx <= 1 && dy <= 1 && dx + dy > 0, "seed {seed}: {a:?} -> {b:?}");
                    assert!(grid.is_free(b), "seed {seed}: through {b:?}");
                    if dx + dy == 2 {
                        assert!(
                            grid.is_free([a[0], b[1]]) && grid.is_free([b[0], a[1]]),
                            "seed {seed}: corner cut at {a:?} -> {b:?}"
                        );
                    }
                    priced += if dx + dy == 2 { 14 } else { 10 };
                }
                assert_eq!(priced, cost, "seed {seed}");
                assert_eq!((cells[0], *cells.last().unwrap()), ([from.0, from.1], [to.0, to.1]));
            }
        }
        assert!(reachable > 200, "only {reachable} pairs were connected");
    }

    #[test]
    fn a_planned_route_sees_each_next_point_and_is_no_longer_than_its_cells() {
        let (width, height) = (16, 16);
        let mut routed = 0;
        for seed in 0..40 {
            let mut next = draws(seed + 1000);
            let blocked: Vec<bool> = (0..width * height).map(|_| next() % 100 < 25).collect();
            let grid = bitmap(width, height, &blocked);
            let centre = |i: usize| Vect::new((i % width) as f32 + 0.5, (i / width) as f32 + 0.5);
            let free: Vec<usize> = (0..width * height).filter(|&i| !blocked[i]).collect();
            let (a, b) = (free[next() as usize % free.len()], free[next() as usize % free.len()]);
            let (start, target) = (centre(a), centre(b));
            match grid.plan(start, target) {
                Planned::Direct => assert!(grid.sees(start, target), "seed {seed}"),
                Planned::Blocked => {
                    let to = (b % width, b / width);
                    assert_eq!(cheapest(width, height, &blocked, (a % width, a / width), to), None);
                }
                Planned::Via(points) => {
                    routed += 1;
                    let mut legs = vec![start];
                    legs.extend(&points);
                    legs.push(target);
                    for leg in legs.windows(2) {
                        assert!(grid.sees(leg[0], leg[1]), "seed {seed}: {leg:?} is not in sight");
                    }
                    // Shortened, the way is no longer than the cells' own path.
                    let length: f32 = legs.windows(2).map(|l| l[0].distance(l[1])).sum();
                    let to = (b % width, b / width);
                    let (cells, _) = grid.cell_path([a % width, a / width], [to.0, to.1]).unwrap();
                    let centres: Vec<Vect> = cells.iter().map(|&c| grid.centre(c)).collect();
                    let own: f32 = centres.windows(2).map(|l| l[0].distance(l[1])).sum();
                    assert!(length <= own + 1e-3, "seed {seed}: {length} > {own}");
                }
            }
        }
        assert!(routed >= 10, "only {routed} routes");
    }

    /// [`bitmap`] with its lower corner at `origin` (cells of 1).
    fn bitmap_at(origin: Vect, width: usize, height: usize, blocked: &[bool]) -> FreeGrid {
        let blocked = blocked.to_vec();
        let clearance = move |p: Vect| {
            let q = p - origin;
            let (x, y) = (q.x.floor() as usize, q.y.floor() as usize);
            if blocked[y * width + x] { 0.0 } else { f32::INFINITY }
        };
        let size = Vect::new(width as f32, height as f32);
        FreeGrid::new(origin, origin + size, 1.0, 0.25, clearance)
    }

    /// Every cell blocked but `free`.
    fn only_free(width: usize, height: usize, free: &[(usize, usize)]) -> Vec<bool> {
        let mut blocked = vec![true; width * height];
        for &(x, y) in free {
            blocked[y * width + x] = false;
        }
        blocked
    }

    /// Breadth first over every cell, free or not: the nearest free cell is one at the least
    /// step distance, ties going to the first found (left, right, down, up from each cell),
    /// and a lone free cell anywhere is found from anywhere, wherever the grid lies.
    #[test]
    fn nearest_free_searches_every_way_and_breaks_ties_in_its_order() {
        for origin in [Vect::ZERO, Vect::new(-37.0, 12.0)] {
            let at = |x: f32, y: f32| origin + Vect::new(x, y);
            let (w, h) = (5, 5);
            // A lone free cell in each corner and on each edge, from the centre and the corners.
            for free in [(0, 0), (4, 0), (0, 4), (4, 4), (2, 0), (0, 2), (4, 2), (2, 4)] {
                let grid = bitmap_at(origin, w, h, &only_free(w, h, &[free]));
                for start in [at(2.5, 2.5), at(0.5, 0.5), at(4.5, 4.5), at(4.5, 0.5), at(0.5, 4.5)]
                {
                    assert_eq!(
                        grid.nearest_free(start),
                        Some([free.0, free.1]),
                        "{free:?} from {start}"
                    );
                }
            }
            // Ties: left before right, down before up.
            let grid = bitmap_at(origin, w, h, &only_free(w, h, &[(1, 2), (3, 2)]));
            assert_eq!(grid.nearest_free(at(2.5, 2.5)), Some([1, 2]));
            let grid = bitmap_at(origin, w, h, &only_free(w, h, &[(2, 1), (2, 3)]));
            assert_eq!(grid.nearest_free(at(2.5, 2.5)), Some([2, 1]));
            // The least step distance against brute force, on scattered free cells.
            let mut state = 7u32;
            for _ in 0..50 {
                let free: Vec<(usize, usize)> = (0..3)
                    .map(|_| {
                        state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
                        (((state >> 8) % 5) as usize, ((state >> 20) % 5) as usize)
                    })
                    .collect();
                let grid = bitmap_at(origin, w, h, &only_free(w, h, &free));
                for (sx, sy) in [(0, 0), (2, 2), (4, 1), (3, 4)] {
                    let found = grid.nearest_free(at(sx as f32 + 0.5, sy as f32 + 0.5)).unwrap();
                    let found = (found[0], found[1]);
                    let steps = |c: (usize, usize)| c.0.abs_diff(sx) + c.1.abs_diff(sy);
                    assert!(free.contains(&found));
                    assert_eq!(steps(found), free.iter().map(|&c| steps(c)).min().unwrap());
                }
            }
        }
    }

    /// Sight is sampled at least every third of a cell: a segment that crosses a blocked cell
    /// for 0.57 of a cell (diagonally, through its corner) is blocked, whatever the grid's
    /// origin.
    #[test]
    fn sight_catches_a_short_crossing_of_a_blocked_cell() {
        for (origin, cell) in
            [(Vect::ZERO, 1.0), (Vect::new(300.0, -40.0), 1.0), (Vect::ZERO, 10.0)]
        {
            let blocked = only_free_but(12, 12, (5, 5));
            let grid = scaled(bitmap_at(origin, 12, 12, &blocked), origin, cell, &blocked);
            // y = x + 0.6 runs through cell (5, 5) for x in [5, 5.4), in cells.
            let at = |x: f32, y: f32| origin + Vect::new(x, y) * cell;
            let (a, b) = (at(0.8, 1.4), at(9.8, 10.4));
            assert!(!grid.sees(a, b));
            assert!(!grid.sees(b, a));
            // Beside it, clear.
            assert!(grid.sees(at(0.8, 2.4), at(9.8, 11.4)));
        }
    }

    /// `grid` again with cells of `cell` (the same cells blocked).
    fn scaled(grid: FreeGrid, origin: Vect, cell: f32, blocked: &[bool]) -> FreeGrid {
        if cell == 1.0 {
            return grid;
        }
        let (width, height) = (grid.size[0], grid.size[1]);
        let blocked = blocked.to_vec();
        let clearance = move |p: Vect| {
            let q = (p - origin) / cell;
            let (x, y) = (q.x.floor() as usize, q.y.floor() as usize);
            if blocked[y * width + x] { 0.0 } else { f32::INFINITY }
        };
        let size = Vect::new(width as f32, height as f32) * cell;
        FreeGrid::new(origin, origin + size, cell, 0.25, clearance)
    }

    /// Every cell free but `blocked`.
    fn only_free_but(width: usize, height: usize, blocked: (usize, usize)) -> Vec<bool> {
        let mut cells = vec![false; width * height];
        cells[blocked.1 * width + blocked.0] = true;
        cells
    }

    /// A*'s heuristic is the cheapest cost on an open grid, cell pair by cell pair: never
    /// above it (the paths stay the cheapest) and never below (A* searches no more than it
    /// must).
    #[test]
    fn the_heuristic_is_the_open_grid_s_cost() {
        let open = vec![false; 9 * 9];
        for dx in 0..9 {
            for dy in 0..9 {
                assert_eq!(Some(octile([dx, dy])), cheapest(9, 9, &open, (0, 0), (dx, dy)));
            }
        }
    }

    /// The fast path of a plan samples clearance every third of a cell: a wall too close for
    /// a swarm of radius 2 over 4.2 units of the way (less than half a cell of 10) is not
    /// missed.
    #[test]
    fn a_thin_wall_across_the_way_is_not_taken_for_a_clear_line() {
        // A wall 0.2 thick at x = 45 with a way round above it.
        let wall = |p: Vect| {
            let (c, half) = (Vect::new(45.0, 0.0), Vect::new(0.1, 60.0));
            ((p - c).abs() - half).max(Vect::ZERO).length()
        };
        let area = (Vect::new(-100.0, -100.0), Vect::new(200.0, 200.0));
        let (start, target) = (Vect::new(0.0, 0.0), Vect::new(100.0, 0.0));
        let planned = plan_route(start, target, area, 2.0, 2.0, 10.0, wall);
        assert!(matches!(planned, Planned::Via(ref way) if !way.is_empty()), "{planned:?}");
    }

    /// A swarm pressed against a wall, at either end of a segment leading straight away from
    /// it, goes straight: the parts within its radius of the ends are left out of the fast
    /// path's clearance test, and only those.
    #[test]
    fn a_way_straight_off_a_wall_is_direct_from_either_end() {
        // The wall is the half-plane below y = −3; the swarm's radius is 5.
        let below = |p: Vect| p.y + 3.0;
        let area = (Vect::new(-60.0, -60.0), Vect::new(60.0, 160.0));
        let (pressed, away) = (Vect::ZERO, Vect::new(0.0, 100.0));
        for (start, target) in [(pressed, away), (away, pressed)] {
            assert!(clear_between(start, target, 5.0, 1.0, below));
            let planned = plan_route(start, target, area, 5.0, 5.0, 3.0, below);
            assert_eq!(planned, Planned::Direct, "{start} to {target}");
        }
        // Along the wall instead, it is not clear.
        assert!(!clear_between(pressed, Vect::new(100.0, 0.0), 5.0, 1.0, below));
    }

    /// The ends' parts are those closer than the radius: a point exactly the radius from an
    /// end is tested (samples on exact binary fractions of a segment 64 long, every 2).
    #[test]
    fn a_point_at_the_radius_from_an_end_is_tested() {
        let post = |centre: Vect| move |p: Vect| p.distance(centre) - 1.0;
        let (a, b) = (Vect::ZERO, Vect::new(64.0, 0.0));
        // Too close at x = 8 (7.44 from the post), clear from x = 10 on (8.12 and more).
        let near_a = post(Vect::new(6.0, -8.2));
        assert!(!clear_between(a, b, 8.0, 2.0, near_a));
        assert!(!clear_between(b, a, 8.0, 2.0, near_a));
        // The same 8 from the far end, for sight from a swarm in the open.
        let near_b = post(Vect::new(58.0, -8.2));
        assert!(!seen_from(a, b, 8.0, 2.0, near_b));
        // A little farther from the end, the same post is left out.
        assert!(seen_from(a, b, 8.0, 2.0, post(Vect::new(60.0, -8.2))));
    }

    #[test]
    fn nearest_free_is_the_nearest_free_cell_in_steps() {
        // A block of 5 × 5 blocked cells in a 9 × 9 grid, with one free cell on its edge.
        let (width, height) = (9, 9);
        let mut blocked = vec![false; width * height];
        for y in 2..7 {
            for x in 2..7 {
                blocked[y * width + x] = true;
            }
        }
        let grid = bitmap(width, height, &blocked);
        // From the block's centre the nearest free cells are three steps away: the first
        // found is one of them.
        let found = grid.nearest_free(Vect::new(4.5, 4.5)).unwrap();
        assert!(!blocked[found[1] * width + found[0]]);
        assert_eq!(found[0].abs_diff(4) + found[1].abs_diff(4), 3, "{found:?}");
        // A free cell is its own nearest; a point outside the grid starts at the edge.
        assert_eq!(grid.nearest_free(Vect::new(0.5, 8.5)), Some([0, 8]));
        assert_eq!(grid.nearest_free(Vect::new(-50.0, 4.5)), Some([0, 4]));
        assert_eq!(grid.nearest_free(Vect::new(4.5, 50.0)), Some([4, 8]));
        // Nothing free: nothing found.
        let full = bitmap(3, 3, &[true; 9]);
        assert_eq!(full.nearest_free(Vect::new(1.5, 1.5)), None);
    }

    #[test]
    fn a_target_walled_in_is_blocked_and_the_start_s_side_is_searched_whole() {
        // A ring of blocked cells round (6, 6) in a 12 × 12 grid.
        let (width, height) = (12, 12);
        let mut blocked = vec![false; width * height];
        for y in 4..9 {
            for x in 4..9 {
                blocked[y * width + x] = x == 4 || x == 8 || y == 4 || y == 8;
            }
        }
        let grid = bitmap(width, height, &blocked);
        assert_eq!(grid.plan(Vect::new(1.5, 1.5), Vect::new(6.5, 6.5)), Planned::Blocked);
        // A gap in the ring: a route, through it.
        blocked[4 * width + 6] = false;
        let grid = bitmap(width, height, &blocked);
        let planned = grid.plan(Vect::new(1.5, 1.5), Vect::new(6.5, 6.5));
        assert!(matches!(planned, Planned::Via(ref p) if !p.is_empty()), "{planned:?}");
    }

    #[test]
    fn a_swarm_pressed_against_a_wall_sees_along_it_but_not_closer() {
        // 10 from the wall's face (x = 480) with a radius of 40: the floor is 10.
        let at = Vect::new(470.0, 300.0);
        assert!(seen_from(at, Vect::new(470.0, 100.0), 40.0, 5.0, wall), "along the face");
        assert!(seen_from(at, Vect::new(300.0, 300.0), 40.0, 5.0, wall), "away from it");
        assert!(!seen_from(at, Vect::new(475.0, 100.0), 40.0, 5.0, wall), "closer than now");
        // Without the floor (the clear-everywhere test) the way along the face is not clear.
        assert!(!clear_between(at, Vect::new(470.0, 100.0), 40.0, 5.0, wall));
        // The part within the radius of the target is left out.
        assert!(seen_from(Vect::new(300.0, 300.0), Vect::new(470.0, 300.0), 40.0, 5.0, wall));
    }
}
