//! The broad phase of the exact contact pass: a hashed uniform grid over the robots'
//! post-step positions, rebuilt every physics step in O(N).
//!
//! Cells are at least as wide as the largest distance at which two robots can still touch
//! (`2 · r_max + tolerance`), so every pair that touches lies in the same or neighbouring
//! cells. Cells are hashed into a table of about twice as many buckets as robots: a
//! collision of two cells in one bucket only adds candidates that the exact check rejects,
//! and each robot is matched against its true cell, so no pair is seen twice.

use bevy::math::Vec2;

/// Robots binned by cell, with their positions and radii.
#[derive(Default)]
pub(crate) struct ContactGrid {
    cell: f32,
    mask: usize,
    /// Each robot's cell.
    cells: Vec<(i32, i32)>,
    /// Robots of bucket `b`: `items[starts[b]..starts[b + 1]]`.
    starts: Vec<u32>,
    items: Vec<u32>,
}

/// The cell holding `p` for cells of size `cell` (coordinates far outside `i32` clamp).
fn cell_of(p: Vec2, cell: f32) -> (i32, i32) {
    let c = (p / cell).floor();
    (c.x.clamp(-1e9, 1e9) as i32, c.y.clamp(-1e9, 1e9) as i32)
}

fn bucket(cell: (i32, i32), mask: usize) -> usize {
    let h = (cell.0 as u32).wrapping_mul(0x9E37_79B1) ^ (cell.1 as u32).wrapping_mul(0x85EB_CA77);
    (h ^ (h >> 15)) as usize & mask
}

impl ContactGrid {
    /// Bins `positions` into cells of size `cell` (which must be finite and positive).
    pub(crate) fn rebuild(&mut self, positions: &[Vec2], cell: f32) {
        self.cell = cell;
        let buckets = (2 * positions.len()).next_power_of_two().max(16);
        self.mask = buckets - 1;
        self.cells.clear();
        self.cells.extend(positions.iter().map(|&p| cell_of(p, cell)));
        self.starts.clear();
        self.starts.resize(buckets + 1, 0);
        for &c in &self.cells {
            self.starts[bucket(c, self.mask) + 1] += 1;
        }
        for b in 0..buckets {
            self.starts[b + 1] += self.starts[b];
        }
        self.items.clear();
        self.items.resize(positions.len(), 0);
        let mut fill = self.starts.clone();
        for (i, &c) in self.cells.iter().enumerate() {
            let b = bucket(c, self.mask);
            self.items[fill[b] as usize] = i as u32;
            fill[b] += 1;
        }
    }

    /// The robots whose cell is exactly `cell`.
    fn in_cell(&self, cell: (i32, i32)) -> impl Iterator<Item = usize> + '_ {
        let b = bucket(cell, self.mask);
        self.items[self.starts[b] as usize..self.starts[b + 1] as usize]
            .iter()
            .map(|&i| i as usize)
            .filter(move |&i| self.cells[i] == cell)
    }

    /// Calls `visit(i, j)` once for every pair `i < j` of robots in the same or
    /// neighbouring cells.
    pub(crate) fn for_each_near_pair(&self, mut visit: impl FnMut(usize, usize)) {
        for (i, &(cx, cy)) in self.cells.iter().enumerate() {
            for dx in -1..=1 {
                for dy in -1..=1 {
                    let key = (cx.saturating_add(dx), cy.saturating_add(dy));
                    for j in self.in_cell(key) {
                        if j > i {
                            visit(i, j);
                        }
                    }
                }
            }
        }
    }

    /// Calls `visit(i)` once for every robot whose cell meets the box `[min, max]`
    /// (robots outside it may be visited too: the caller checks).
    pub(crate) fn for_each_in_box(&self, min: Vec2, max: Vec2, mut visit: impl FnMut(usize)) {
        if !(min.is_finite() && max.is_finite()) || self.cells.is_empty() {
            (0..self.cells.len()).for_each(visit);
            return;
        }
        let (lo, hi) = (cell_of(min, self.cell), cell_of(max, self.cell));
        let span =
            (i64::from(hi.0) - i64::from(lo.0) + 1) * (i64::from(hi.1) - i64::from(lo.1) + 1);
        if span > self.cells.len() as i64 {
            // A box larger than the robots are many: visiting every robot is cheaper.
            (0..self.cells.len()).for_each(visit);
            return;
        }
        for cx in lo.0..=hi.0 {
            for cy in lo.1..=hi.1 {
                self.in_cell((cx, cy)).for_each(&mut visit);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// Every pair within one cell of each other is visited exactly once, whatever the
        /// hash collisions.
        #[test]
        fn near_pairs_are_found_once(
            points in prop::collection::vec((-500.0f32..500.0, -500.0f32..500.0), 0..80),
            cell in 5.0f32..200.0,
        ) {
            let positions: Vec<Vec2> = points.iter().map(|&(x, y)| Vec2::new(x, y)).collect();
            let mut grid = ContactGrid::default();
            grid.rebuild(&positions, cell);
            let mut seen = std::collections::BTreeMap::new();
            grid.for_each_near_pair(|i, j| *seen.entry((i, j)).or_insert(0) += 1);
            prop_assert!(seen.values().all(|&n| n == 1));
            for i in 0..positions.len() {
                for j in i + 1..positions.len() {
                    if positions[i].distance(positions[j]) <= cell {
                        prop_assert!(seen.contains_key(&(i, j)), "missed {i} {j}");
                    }
                }
            }
        }

        /// Every robot inside a box is visited exactly once.
        #[test]
        fn box_visits_every_robot_inside(
            points in prop::collection::vec((-500.0f32..500.0, -500.0f32..500.0), 0..80),
            cell in 5.0f32..200.0,
            corner in (-600.0f32..600.0, -600.0f32..600.0),
            size in (0.0f32..400.0, 0.0f32..400.0),
        ) {
            let positions: Vec<Vec2> = points.iter().map(|&(x, y)| Vec2::new(x, y)).collect();
            let mut grid = ContactGrid::default();
            grid.rebuild(&positions, cell);
            let (min, max) = (Vec2::from(corner), Vec2::from(corner) + Vec2::from(size));
            let mut seen = vec![0; positions.len()];
            grid.for_each_in_box(min, max, |i| seen[i] += 1);
            for (i, p) in positions.iter().enumerate() {
                prop_assert!(seen[i] <= 1);
                if p.cmpge(min).all() && p.cmple(max).all() {
                    prop_assert_eq!(seen[i], 1);
                }
            }
        }
    }
}
