//! The broad phase of the exact contact pass: a hashed uniform grid over the robots'
//! post-step positions, rebuilt every physics step in O(N).
//!
//! Cells are at least as wide as the largest distance at which two robots can still touch
//! (`2 · r_max + tolerance`), so every pair that touches lies in the same or neighbouring
//! cells. Cells are hashed into a table of at least as many buckets as robots, and the
//! robots are counting-sorted by bucket, so a bucket's robots (their cells, positions and
//! radii) lie side by side in memory. A collision of two cells in one bucket only adds
//! candidates that are filtered by their cell, so no pair is seen twice. Each robot looks
//! at its own cell and half of its neighbours (four of eight in the plane, 13 of 26 in
//! space; the other half see it).

use crate::dim::{Cell, DIM, HALF_NEIGHBOURS, Vect, cell_hash, cell_of, offset};

/// A robot before the sort: its bucket, cell and disc.
type Staged = (u32, Cell, (Vect, f32));

/// Robots binned by cell, sorted by bucket.
#[derive(Default)]
pub(crate) struct ContactGrid {
    shift: u32,
    /// The cells' size.
    cell: f32,
    /// Robots of bucket `b`: sorted slots `starts[b]..starts[b + 1]`.
    starts: Vec<u32>,
    /// Per sorted slot: the robot's index as given, its cell, position and radius.
    index: Vec<u32>,
    cells: Vec<Cell>,
    discs: Vec<(Vect, f32)>,
    /// Per robot as given: its bucket, cell and disc (scratch for the sort).
    staged: Vec<Staged>,
}

/// Multiplicative hashing: the top bits of a product of the coordinates' mix.
#[inline]
fn bucket(cell: Cell, shift: u32) -> usize {
    (cell_hash(cell).wrapping_mul(0x1656_67B1_9E37_79F9) >> shift) as usize
}

/// Counting-sorts items by their `keys` (each below `buckets`): fills `starts` so that key
/// `b`'s items take the slots `starts[b]..starts[b + 1]`, and calls `place(item, slot)` for
/// every item, in order (items keep their given order within a key).
pub(super) fn counting_sort(
    keys: impl Iterator<Item = u32> + Clone,
    buckets: usize,
    starts: &mut Vec<u32>,
    mut place: impl FnMut(usize, usize),
) {
    starts.clear();
    starts.resize(buckets + 1, 0);
    for b in keys.clone() {
        starts[b as usize + 1] += 1;
    }
    for b in 0..buckets {
        starts[b + 1] += starts[b];
    }
    // Each item goes to its key's next free slot, which advances every key's start to its
    // end: a key's end is the next one's start, so they are shifted back after.
    for (i, b) in keys.enumerate() {
        let k = &mut starts[b as usize];
        place(i, *k as usize);
        *k += 1;
    }
    for b in (1..=buckets).rev() {
        starts[b] = starts[b - 1];
    }
    starts[0] = 0;
}

impl ContactGrid {
    /// Bins the discs `(centre, radius)` into cells of size `cell` (finite and positive).
    pub(crate) fn rebuild(&mut self, discs: impl ExactSizeIterator<Item = (Vect, f32)>, cell: f32) {
        let n = discs.len();
        self.cell = cell;
        let bits = n.next_power_of_two().max(16).trailing_zeros();
        self.shift = 64 - bits;
        let buckets = 1usize << bits;
        self.staged.clear();
        self.staged.extend(discs.map(|d| {
            let c = cell_of(d.0, cell);
            (bucket(c, self.shift) as u32, c, d)
        }));
        self.index.resize(n, 0);
        self.cells.resize(n, [0; DIM]);
        self.discs.resize(n, (Vect::ZERO, 0.0));
        let staged = &self.staged;
        counting_sort(staged.iter().map(|s| s.0), buckets, &mut self.starts, |i, k| {
            let (_, c, d) = staged[i];
            self.index[k] = i as u32;
            self.cells[k] = c;
            self.discs[k] = d;
        });
    }

    /// The sorted slots of the robots whose cell is exactly `cell`.
    #[inline]
    fn slots_in(&self, cell: Cell) -> impl Iterator<Item = usize> + '_ {
        let b = bucket(cell, self.shift);
        (self.starts[b] as usize..self.starts[b + 1] as usize)
            .filter(move |&k| self.cells[k] == cell)
    }

    /// Calls `visit(i, j, disc_i, disc_j)` once for every pair of robots (indices as
    /// given) in the same or neighbouring cells.
    pub(crate) fn for_each_near_pair(
        &self,
        mut visit: impl FnMut(usize, usize, (Vect, f32), (Vect, f32)),
    ) {
        for k in 0..self.cells.len() {
            let cell = self.cells[k];
            let me = self.discs[k];
            let i = self.index[k] as usize;
            // The robot's own cell: the robots after it in its bucket.
            let end = self.starts[bucket(cell, self.shift) + 1] as usize;
            for m in k + 1..end {
                if self.cells[m] == cell {
                    visit(i, self.index[m] as usize, me, self.discs[m]);
                }
            }
            // Half of the neighbour cells; the robots in the other half look at this one.
            for by in HALF_NEIGHBOURS {
                for m in self.slots_in(offset(cell, by)) {
                    visit(i, self.index[m] as usize, me, self.discs[m]);
                }
            }
        }
    }
}

#[cfg(all(test, not(feature = "dim3")))]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn grid_of(points: &[(f32, f32)], cell: f32) -> (Vec<Vect>, ContactGrid) {
        let positions: Vec<Vect> = points.iter().map(|&(x, y)| Vect::new(x, y)).collect();
        let mut grid = ContactGrid::default();
        grid.rebuild(positions.iter().map(|&p| (p, 1.0)), cell);
        (positions, grid)
    }

    /// Robots farther apart than two cells are never offered as a pair: the grid prunes, it
    /// does not hand every pair to the caller.
    #[test]
    fn far_apart_robots_are_not_paired() {
        for origin in [Vect::ZERO, Vect::new(-5_000.0, 7_000.0)] {
            let points: Vec<(f32, f32)> = (0..400)
                .map(|k| (origin.x + 35.0 * (k % 20) as f32, origin.y + 35.0 * (k / 20) as f32))
                .collect();
            let (_, grid) = grid_of(&points, 10.0);
            let mut offered = 0;
            grid.for_each_near_pair(|_, _, _, _| offered += 1);
            assert_eq!(offered, 0);
            // Cells of 20: each robot's four lattice neighbours at 35 units are in
            // neighbouring cells about half of the time, never more than all of them.
            let (_, grid) = grid_of(&points, 20.0);
            let mut offered = 0;
            grid.for_each_near_pair(|_, _, a, b| {
                assert!(a.0.distance(b.0) <= 2.0 * 20.0 * std::f32::consts::SQRT_2 + 1e-3);
                offered += 1;
            });
            assert!(offered <= 4 * 400, "{offered} pairs offered");
        }
    }

    proptest! {
        /// Every pair within one cell of each other is visited exactly once, whatever the
        /// hash collisions, with the discs as given.
        #[test]
        fn near_pairs_are_found_once(
            points in prop::collection::vec((-500.0f32..500.0, -500.0f32..500.0), 0..80),
            cell in 5.0f32..200.0,
        ) {
            let (positions, grid) = grid_of(&points, cell);
            let mut seen = std::collections::BTreeMap::new();
            grid.for_each_near_pair(|i, j, a, b| {
                assert_eq!((a.0, b.0), (positions[i], positions[j]));
                *seen.entry((i.min(j), i.max(j))).or_insert(0) += 1;
            });
            prop_assert!(seen.values().all(|&n| n == 1));
            for i in 0..positions.len() {
                for j in i + 1..positions.len() {
                    if positions[i].distance(positions[j]) <= cell {
                        prop_assert!(seen.contains_key(&(i, j)), "missed {i} {j}");
                    }
                }
            }
        }
    }
}
