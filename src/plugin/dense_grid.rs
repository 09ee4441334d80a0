//! A dense uniform grid over a box of points, for searches ring by ring round a point: cells
//! in rows, each cell's points side by side, no hashing.

use crate::dim::Vect;

use super::contact_grid::counting_sort;

/// Points binned by cell (counting-sorted), over the box they were given in.
#[derive(Default)]
pub(crate) struct DenseGrid {
    origin: Vect,
    cell: f32,
    width: i32,
    height: i32,
    /// The points of cell `c` (`x + y · width`): `slots[starts[c]..starts[c + 1]]`, as the
    /// points' indices in the order given, each beside its point (a ring's candidates are
    /// measured without a lookup).
    starts: Vec<u32>,
    slots: Vec<(u32, Vect)>,
    /// The points as given (scratch for the sort).
    points: Vec<Vect>,
    /// Each point's cell (scratch for the sort).
    cells: Vec<u32>,
}

impl DenseGrid {
    /// How many cells of size `cell` a grid over the box `lo..=hi` has (`None` past `u32`, or
    /// where something is not finite).
    pub(crate) fn cells_over(lo: Vect, hi: Vect, cell: f32) -> Option<u64> {
        let span = ((hi - lo) / cell).floor() + 1.0;
        (span.is_finite() && span.min_element() >= 1.0 && span.x * span.y < u32::MAX as f32)
            .then(|| span.x as u64 * span.y as u64)
    }

    /// Bins `points` (every one within `lo..=hi`, finite) into cells of size `cell` (finite
    /// and positive; [`DenseGrid::cells_over`] the box is `Some`).
    pub(crate) fn rebuild(
        &mut self,
        points: impl Iterator<Item = Vect>,
        lo: Vect,
        hi: Vect,
        cell: f32,
    ) {
        let span = ((hi - lo) / cell).floor() + 1.0;
        (self.origin, self.cell, self.width, self.height) =
            (lo, cell, span.x as i32, span.y as i32);
        let count = self.width as usize * self.height as usize;
        let (mut cells, mut at) =
            (std::mem::take(&mut self.cells), std::mem::take(&mut self.points));
        at.clear();
        at.extend(points);
        cells.clear();
        cells.extend(at.iter().map(|&p| {
            let (x, y) = self.cell_of(p);
            (x + y * self.width) as u32
        }));
        self.slots.resize(cells.len(), (0, Vect::ZERO));
        let slots = &mut self.slots;
        let place = |i: usize, k: usize| slots[k] = (i as u32, at[i]);
        counting_sort(cells.iter().copied(), count, &mut self.starts, place);
        (self.cells, self.points) = (cells, at);
    }

    /// The cell holding `p` (clamped into the grid: a point lies within `ε |p|` of its cell).
    pub(crate) fn cell_of(&self, p: Vect) -> (i32, i32) {
        let c = ((p - self.origin) / self.cell).floor();
        ((c.x as i32).clamp(0, self.width - 1), (c.y as i32).clamp(0, self.height - 1))
    }

    /// Whether the ring `ring` cells from `cell` ([`DenseGrid::cell_of`]), or one beyond it,
    /// has a cell of the grid.
    pub(crate) fn has_ring(&self, (x, y): (i32, i32), ring: i32) -> bool {
        ring <= x.max(self.width - 1 - x).max(y).max(self.height - 1 - y)
    }

    /// Calls `visit(i, p)` for every point `p` (index `i` as given) in the cells `ring` cells
    /// from `cell` ([`DenseGrid::cell_of`]): the cell itself for `ring` 0, else the square
    /// round it.
    pub(crate) fn for_each_in_ring(
        &self,
        (cx, cy): (i32, i32),
        ring: i32,
        mut visit: impl FnMut(usize, Vect),
    ) {
        let mut row = |y: i32, x0: i32, x1: i32| {
            if (0..self.height).contains(&y) {
                let (x0, x1) = (x0.max(0), x1.min(self.width - 1));
                if x0 <= x1 {
                    let from = self.starts[(x0 + y * self.width) as usize] as usize;
                    let to = self.starts[(x1 + y * self.width) as usize + 1] as usize;
                    self.slots[from..to].iter().for_each(|&(i, p)| visit(i as usize, p));
                }
            }
        };
        if ring == 0 {
            return row(cy, cx, cx);
        }
        row(cy - ring, cx - ring, cx + ring);
        row(cy + ring, cx - ring, cx + ring);
        for y in cy - ring + 1..cy + ring {
            row(y, cx - ring, cx - ring);
            row(y, cx + ring, cx + ring);
        }
    }
}

#[cfg(all(test, not(feature = "dim3")))]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// Every point is visited once over the rings, in the ring of its cell's distance,
        /// which bounds how far it is from the query point.
        #[test]
        fn rings_visit_every_point_once_at_its_distance(
            points in prop::collection::vec((-300.0f32..300.0, -300.0f32..300.0), 1..120),
            query in (-400.0f32..400.0, -400.0f32..400.0),
            cell in 5.0f32..80.0,
        ) {
            let points: Vec<Vect> = points.into_iter().map(|(x, y)| Vect::new(x, y)).collect();
            let lo = points.iter().fold(Vect::INFINITY, |a, &p| a.min(p));
            let hi = points.iter().fold(Vect::NEG_INFINITY, |a, &p| a.max(p));
            prop_assume!(DenseGrid::cells_over(lo, hi, cell).is_some());
            let mut grid = DenseGrid::default();
            grid.rebuild(points.iter().copied(), lo, hi, cell);
            let q = Vect::new(query.0, query.1).clamp(lo, hi);
            let mut seen = vec![0; points.len()];
            let mut ring = 0;
            let at = grid.cell_of(q);
            while grid.has_ring(at, ring) {
                grid.for_each_in_ring(at, ring, |i, p| {
                    assert_eq!(p, points[i]);
                    seen[i] += 1;
                    // At least `ring − 1` cells away (a little less for the rounding).
                    let least = (ring - 1).max(0) as f32 * cell * (1.0 - 1e-5) - 1e-3;
                    assert!(points[i].distance(q) >= least, "{i} in ring {ring}");
                });
                ring += 1;
            }
            prop_assert!(seen.iter().all(|&n| n == 1), "{:?}", seen);
        }
    }
}
