//! The broad phase of the swarm-level sums for crowds: which pairs of swarms can be near
//! enough to matter, found through grids over the swarms' centres instead of by visiting
//! every pair.
//!
//! Each swarm comes with a reach and a motion, and a pair matters only if its centres are
//! closer than the two reaches plus a weight times the difference of their motions (`|Δm|₁`):
//! the avoidance sum (eq. 18) derives reaches and a weight that bound its exact test, the
//! motion being the swarm's velocity (a pair rule's safe distance grows with the closing
//! speed), and the clearance's near-swarm lists a reach from each swarm's box and no weight.
//! Each makes its exact test on the candidates offered here, so the result is the same set, in
//! the same order, as the exact test over every pair.
//!
//! Swarms are binned by motion (a crowd moving together shares a bin, where the weight adds
//! little to the reach) and each pair of bins is searched through a grid over the centres
//! with cells as wide as that pair of bins needs. A swarm with a reach far above the crowd's
//! (a big swarm among small ones), or one with something not finite, is paired with every
//! other, so the cells stay the size of the crowd's reaches.

use bevy::math::Vec2;

use super::contact_grid::ContactGrid;

/// Below this many swarms every pair is offered: the grids cost more than they save.
const GRID_FROM: usize = 48;

/// A reach above this many times the crowd's mean makes a swarm wide: paired with every
/// other instead of widening every cell.
const WIDE_FACTOR: f32 = 4.0;

/// At most this many bins of motion: each pair of bins is one search, so the bins widen
/// until there are no more than this.
const MAX_BINS: usize = 16;

/// One swarm as the index takes it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Item {
    pub(crate) centre: Vec2,
    pub(crate) reach: f32,
    pub(crate) motion: Vec2,
}

impl Item {
    /// An item that does not move (or whose motion has no weight).
    pub(crate) fn still(centre: Vec2, reach: f32) -> Self {
        Self { centre, reach, motion: Vec2::ZERO }
    }

    fn finite(&self) -> bool {
        self.centre.is_finite() && self.reach.is_finite() && self.motion.is_finite()
    }
}

/// Candidate pairs of swarms, and the buffers that find them.
#[derive(Default)]
pub(crate) struct NearPairs {
    grid: ContactGrid,
    /// The swarms in the grids by bin of motion (sorted by bin, then index), as indices of
    /// the items given, and where each bin's run starts.
    regular: Vec<((i32, i32), u32)>,
    bins: Vec<usize>,
    /// The swarms paired with every other.
    wide: Vec<u32>,
    /// Directed pairs `(i, j)` the caller kept, and by swarm (`lists[starts[i]..starts[i + 1]]`,
    /// increasing).
    kept: Vec<(u32, u32)>,
    starts: Vec<u32>,
    lists: Vec<u32>,
}

impl NearPairs {
    /// Calls `visit(a, b)` (item indices, `a ≠ b`, each unordered pair at most once) for every
    /// pair of `items` whose centres are closer than `reach_a + reach_b + weight · |m_a −
    /// m_b|₁` (and for the pairs with something not finite), and for no other; then keeps, for
    /// each item, the items `visit` returned for it ([`NearPairs::of`]). `visit` returns which
    /// of `(a, b)` and `(b, a)` it keeps. `weight` is finite and not negative.
    pub(crate) fn find(
        &mut self,
        items: &[Item],
        weight: f32,
        mut visit: impl FnMut(usize, usize) -> [bool; 2],
    ) {
        self.kept.clear();
        let w = f64::from(weight);
        let mut offer = |a: usize, b: usize, kept: &mut Vec<(u32, u32)>| {
            // Surely beyond their reaches (`f64` differences of `f32` values are exact, the
            // rest rounds far below the reaches' margins): not a candidate.
            let (x, y) = (&items[a], &items[b]);
            if x.finite() && y.finite() {
                let apart = (x.centre.as_dvec2() - y.centre.as_dvec2()).length_squared();
                let moving = (x.motion.as_dvec2() - y.motion.as_dvec2()).abs().element_sum();
                let reach = f64::from(x.reach) + f64::from(y.reach) + w * moving;
                if apart >= reach * reach {
                    return;
                }
            }
            let [ab, ba] = visit(a, b);
            if ab {
                kept.push((a as u32, b as u32));
            }
            if ba {
                kept.push((b as u32, a as u32));
            }
        };
        let n = items.len();
        if n < GRID_FROM {
            for a in 0..n {
                for b in a + 1..n {
                    offer(a, b, &mut self.kept);
                }
            }
            self.sort_by_swarm(n);
            return;
        }
        let width = self.split(items, weight);
        let scale = self.regular.iter().map(|&(_, k)| items[k as usize].centre.abs().max_element());
        let scale = scale.fold(0.0f32, f32::max);
        let motions =
            self.regular.iter().map(|&(_, k)| items[k as usize].motion.abs().max_element());
        let motions = motions.fold(0.0f32, f32::max);
        let kept = &mut self.kept;
        for (x, run) in self.bins.windows(2).enumerate() {
            for other in self.bins.windows(2).skip(x) {
                let (ours, theirs) =
                    (&self.regular[run[0]..run[1]], &self.regular[other[0]..other[1]]);
                let (p, q) = (ours[0].0, theirs[0].0);
                // The motions of two bins differ by at most their bins' distance plus one
                // bin's width, on each axis, and the rounding of the bins' division (a few
                // units of 2⁻²⁴ of the largest motion).
                let steps = (p.0.abs_diff(q.0) + p.1.abs_diff(q.1) + 2) as f32;
                let extra = weight * (width * steps + motions * 1e-6);
                let reaches = ours.iter().chain(theirs).map(|&(_, k)| items[k as usize].reach);
                let widest = reaches.fold(0.0f32, f32::max);
                // Two centres closer than their reaches and the motions' term are in the same
                // or neighbouring cells; the margins cover the rounding of the cell
                // coordinates (relative to the coordinates' size) and of the reaches.
                let cell = (2.0 * widest + extra) * (1.0 + 1e-4) + scale * 1e-5 + f32::MIN_POSITIVE;
                let centre = |&(_, k): &((i32, i32), u32)| (items[k as usize].centre, 0.0);
                if p == q {
                    self.grid.rebuild(ours.iter().map(centre), cell);
                    self.grid.for_each_near_pair(|a, b, _, _| {
                        offer(ours[a].1 as usize, ours[b].1 as usize, kept)
                    });
                } else {
                    self.grid.rebuild(theirs.iter().map(centre), cell);
                    for &(_, a) in ours {
                        self.grid.for_each_near(items[a as usize].centre, |b| {
                            offer(a as usize, theirs[b].1 as usize, kept)
                        });
                    }
                }
            }
        }
        for (i, &a) in self.wide.iter().enumerate() {
            let regular = self.regular.iter().map(|&(_, k)| k);
            for b in regular.chain(self.wide[i + 1..].iter().copied()) {
                offer(a as usize, b as usize, kept);
            }
        }
        self.sort_by_swarm(n);
    }

    /// Splits the items into the wide ones and the grids' (binned by motion, in bins of the
    /// width it returns, no more than [`MAX_BINS`] of them).
    fn split(&mut self, items: &[Item], weight: f32) -> f32 {
        // Motions beyond `1e5` (a speed no robot has) would need bins past `i32`.
        let regular = |item: &Item| {
            item.finite() && item.reach >= 0.0 && item.motion.abs().max_element() <= 1e5
        };
        let (sum, count) = items
            .iter()
            .filter(|item| regular(item))
            .fold((0.0f64, 0usize), |(s, n), item| (s + f64::from(item.reach), n + 1));
        let mean = (sum / count.max(1) as f64) as f32;
        let limit = mean * WIDE_FACTOR;
        // One pass sorts the items out; the bins are filled in below.
        self.wide.clear();
        self.regular.clear();
        for (k, item) in items.iter().enumerate() {
            match regular(item) && item.reach <= limit {
                true => self.regular.push(((0, 0), k as u32)),
                false => self.wide.push(k as u32),
            }
        }
        // Bins as wide as the motion a mean reach is worth (one bin where motion has no
        // weight), widened until there are few enough.
        let mut width = match weight > 0.0 {
            true => (mean / weight).max(1e-3),
            false => f32::INFINITY,
        };
        loop {
            let bin = |m: Vec2| match width.is_finite() {
                true => {
                    let b = (m / width).floor();
                    (b.x as i32, b.y as i32)
                }
                false => (0, 0),
            };
            for (key, k) in &mut self.regular {
                *key = bin(items[*k as usize].motion);
            }
            self.regular.sort_unstable();
            self.bins.clear();
            for (i, r) in self.regular.iter().enumerate() {
                if i == 0 || self.regular[i - 1].0 != r.0 {
                    self.bins.push(i);
                }
            }
            self.bins.push(self.regular.len());
            if self.bins.len() <= MAX_BINS + 1 {
                return if width.is_finite() { width } else { 0.0 };
            }
            width *= 2.0;
        }
    }

    /// Keeps no pair of `n` items.
    pub(crate) fn clear(&mut self, n: usize) {
        self.kept.clear();
        self.sort_by_swarm(n);
    }

    /// How many directed pairs were kept.
    pub(crate) fn len(&self) -> usize {
        self.lists.len()
    }

    /// The items `i`'s visits kept, in increasing order.
    pub(crate) fn of(&self, i: usize) -> &[u32] {
        &self.lists[self.starts[i] as usize..self.starts[i + 1] as usize]
    }

    /// Sorts the kept pairs into per-item lists (a counting sort by the first, then each
    /// list by the second).
    fn sort_by_swarm(&mut self, n: usize) {
        self.starts.clear();
        self.starts.resize(n + 1, 0);
        for &(i, _) in &self.kept {
            self.starts[i as usize + 1] += 1;
        }
        for i in 0..n {
            self.starts[i + 1] += self.starts[i];
        }
        self.lists.resize(self.kept.len(), 0);
        let mut next = self.starts.clone();
        for &(i, j) in &self.kept {
            self.lists[next[i as usize] as usize] = j;
            next[i as usize] += 1;
        }
        for i in 0..n {
            self.lists[self.starts[i] as usize..self.starts[i + 1] as usize].sort_unstable();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::defaults;
    use crate::model::{
        AvoidanceController, AvoidanceReach, PairDistance, SwarmDisc, avoidance_force_sum,
        avoidance_force_sum_among, surely_beyond_safe_distance,
    };
    use nalgebra::Vector2;
    use proptest::prelude::*;

    /// The kept lists of every pair within the reaches, and of nothing else, as brute force.
    fn check(items: &[Item], weight: f32) -> Result<(), TestCaseError> {
        // Closer than the reaches and the motions' term (in `f64`), or something not finite.
        let near = |a: usize, b: usize| {
            let (x, y) = (&items[a], &items[b]);
            let moving = (x.motion.as_dvec2() - y.motion.as_dvec2()).abs().element_sum();
            let reach = f64::from(x.reach) + f64::from(y.reach) + f64::from(weight) * moving;
            let apart = (x.centre.as_dvec2() - y.centre.as_dvec2()).length_squared();
            !(x.finite() && y.finite()) || apart < reach * reach
        };
        // Keeps some directions of a near pair and not others, by the items' labels.
        let keep = |from: usize, to: usize| near(from, to) && !(from + 2 * to).is_multiple_of(3);
        let mut pairs = NearPairs::default();
        let mut offered = std::collections::BTreeSet::new();
        pairs.find(items, weight, |a, b| {
            assert_ne!(a, b);
            assert!(offered.insert((a.min(b), a.max(b))), "{a} {b} offered twice");
            assert!(near(a, b), "{a} {b} offered beyond their reaches");
            [keep(a, b), keep(b, a)]
        });
        for i in 0..items.len() {
            let brute: Vec<u32> =
                (0..items.len()).filter(|&j| j != i && keep(i, j)).map(|j| j as u32).collect();
            prop_assert_eq!(pairs.of(i), &brute[..], "item {}", i);
        }
        Ok(())
    }

    /// An item as the strategies draw it: `(centre, reach, motion)`.
    type Raw = ((f32, f32), f32, (f32, f32));

    /// Items from their drawn parts.
    fn items_of(raw: Vec<Raw>) -> Vec<Item> {
        let item = |((x, y), reach, (u, v))| Item {
            centre: Vec2::new(x, y),
            reach,
            motion: Vec2::new(u, v),
        };
        raw.into_iter().map(item).collect()
    }

    proptest! {
        /// Crowds large enough for the grids, moving in a few directions or every way, with a
        /// few wide and non-finite items.
        #[test]
        fn the_grid_keeps_what_brute_force_keeps(
            raw in prop::collection::vec(
                (
                    (-2000.0f32..2000.0, -2000.0f32..2000.0),
                    0.0f32..60.0,
                    prop_oneof![
                        Just((60.0f32, 0.0f32)),
                        Just((0.0, -60.0)),
                        (-80.0f32..80.0, -80.0f32..80.0),
                    ],
                ),
                GRID_FROM..200,
            ),
            weight in prop_oneof![Just(0.0f32), 0.0f32..3.0],
            wide in prop::collection::vec((0usize..200, 300.0f32..3000.0), 0..4),
            odd in prop::collection::vec((0usize..200, 0usize..6), 0..3),
        ) {
            let mut items = items_of(raw);
            let n = items.len();
            for (k, r) in wide {
                items[k % n].reach = r;
            }
            for (k, what) in odd {
                let item = &mut items[k % n];
                match what {
                    0 => item.centre.x = f32::NAN,
                    1 => item.reach = f32::INFINITY,
                    2 => item.reach = -1.0,
                    3 => item.motion.y = f32::NAN,
                    4 => item.motion.x = 3e5,
                    _ => item.centre.y = 1e30,
                }
            }
            check(&items, weight)?;
        }

        /// Fewer than the grid's threshold: every pair is offered.
        #[test]
        fn small_sets_are_brute_force(
            raw in prop::collection::vec(
                ((-200.0f32..200.0, -200.0f32..200.0), 0.0f32..60.0, (-80.0f32..80.0, -80.0f32..80.0)),
                0..GRID_FROM,
            ),
            weight in 0.0f32..3.0,
        ) {
            check(&items_of(raw), weight)?;
        }
    }

    /// Eq. 18's sums through the index, as `compute_forces` takes them (reaches from
    /// [`AvoidanceReach`], candidates kept by the exact test), equal the sums over every pair
    /// bit for bit: crowds of swarms of every size, moving, with the crate's pair rule, one
    /// `d*` for all, or a mixture.
    fn indexed_sums_equal_every_pair(discs: &[SwarmDisc<2>], controllers: &[AvoidanceController]) {
        let widest = AvoidanceReach::widest(controllers);
        let items: Vec<Item> = discs
            .iter()
            .zip(controllers)
            .map(|(d, c)| Item {
                centre: Vec2::new(d.centroid.x, d.centroid.y),
                reach: widest.reach(d, c),
                motion: Vec2::new(d.velocity.x, d.velocity.y),
            })
            .collect();
        let mut near = NearPairs::default();
        near.find(&items, widest.weight(), |a, b| {
            [
                !surely_beyond_safe_distance(&discs[a], &discs[b], &controllers[a]),
                !surely_beyond_safe_distance(&discs[b], &discs[a], &controllers[b]),
            ]
        });
        let mut felt = 0;
        for (i, c) in controllers.iter().enumerate() {
            let others = near.of(i).iter().map(|&j| j as usize);
            let indexed = avoidance_force_sum_among(i, discs, others, c);
            let every = avoidance_force_sum(i, discs, c);
            assert_eq!(indexed.map(f32::to_bits), every.map(f32::to_bits), "swarm {i}");
            felt += usize::from(every != Vector2::zeros());
        }
        // Some sums are forces, and the index left pairs out.
        assert!(felt > 0, "no swarm felt another");
        assert!(near.len() < discs.len() * (discs.len() - 1), "every pair kept");
    }

    proptest! {
        #[test]
        fn avoidance_through_the_index_keeps_every_bit(
            discs in prop::collection::vec(
                (
                    (0.0f32..3000.0, 0.0f32..3000.0),
                    prop_oneof![Just(0.0f32), 0.0f32..120.0],
                    3.0f32..10.0,
                    (-80.0f32..80.0, -80.0f32..80.0),
                    0usize..3,
                ),
                GRID_FROM..160,
            ),
            safe in 20.0f32..200.0,
        ) {
            let mut rule = defaults::avoidance();
            let single = AvoidanceController { safe_distance: safe, pair: None, ..rule.clone() };
            rule.pair = Some(PairDistance { closing_time: 1.0, ..defaults::pair_distance() });
            let choices = [defaults::avoidance(), single, rule];
            let (discs, controllers): (Vec<_>, Vec<_>) = discs
                .into_iter()
                .map(|((x, y), radius, robot_radius, (vx, vy), c)| {
                    let (centroid, velocity) = (Vector2::new(x, y), Vector2::new(vx, vy));
                    (SwarmDisc { centroid, radius, robot_radius, velocity }, choices[c].clone())
                })
                .unzip();
            indexed_sums_equal_every_pair(&discs, &controllers);
        }
    }

    /// The crowds the benchmarks step, at rest and moving.
    #[test]
    fn avoidance_through_the_index_keeps_every_bit_in_a_crowd() {
        for (n, speed) in [(400, 0.0), (400, 60.0), (2000, 45.0)] {
            let discs: Vec<SwarmDisc<2>> = (0..n)
                .map(|k| {
                    let (row, col) = ((k / 40) as f32, (k % 40) as f32);
                    let centroid = Vector2::new(col * 15.0 + 0.37 * row, row * 15.0);
                    let heading = if k % 2 == 0 { Vector2::x() } else { Vector2::y() };
                    SwarmDisc {
                        centroid,
                        radius: 0.0,
                        robot_radius: 6.0,
                        velocity: heading * speed,
                    }
                })
                .collect();
            indexed_sums_equal_every_pair(&discs, &vec![defaults::avoidance(); n]);
        }
    }

    /// Far coordinates: pairs at the edge of their reach are still found where the cell
    /// coordinates round.
    #[test]
    fn pairs_at_their_reach_are_found_far_from_the_origin() {
        for origin in [0.0f32, 1.0e5, -3.0e6] {
            let items: Vec<Item> = (0..100)
                .map(|k| Item::still(Vec2::new(origin + 9.999 * k as f32, origin), 5.0))
                .collect();
            check(&items, 0.0).unwrap();
            // The same robots, every other one moving at 1 unit/s more: each pair's motions
            // add just under the gap to their reaches.
            let moving: Vec<Item> = items
                .iter()
                .enumerate()
                .map(|(k, &i)| Item { motion: Vec2::new((k % 2) as f32, 0.0), ..i })
                .collect();
            check(&moving, 0.4).unwrap();
            // Fast and nearly together (a game's pixels a second): the bins are narrow beside
            // the motions, and their rounding must not lose a pair.
            let fast: Vec<Item> = items
                .iter()
                .enumerate()
                .map(|(k, &i)| Item {
                    motion: Vec2::new(5000.0 + 0.01 * (k % 7) as f32, -3000.0),
                    ..i
                })
                .collect();
            check(&fast, 0.4).unwrap();
        }
    }
}
