//! The broad phase of the swarm-level sums for crowds: which pairs of swarms can be near
//! enough to matter, found through a grid over the swarms' centres instead of by visiting
//! every pair.
//!
//! Each swarm comes with a reach, and a pair matters only if its centres are closer than
//! the sum of the two reaches: the avoidance sum (eq. 18) and the clearance's near-swarm
//! lists each derive reaches that bound their own exact tests, and make those tests on the
//! candidates offered here. A candidate is offered at least once (the caller's exact test
//! decides), so the result is the same set, in the same order, as the exact test over every
//! pair. A swarm with a reach far above the crowd's (a big swarm among small ones), or one
//! whose centre or reach is not finite, is paired with every other, so the grid's cells stay
//! the size of the crowd's reaches.

use bevy::math::Vec2;

use super::contact_grid::ContactGrid;

/// Below this many swarms every pair is offered: the grid costs more than it saves.
const GRID_FROM: usize = 48;

/// A reach above this many times the crowd's mean makes a swarm wide: paired with every
/// other instead of widening every cell.
const WIDE_FACTOR: f32 = 4.0;

/// Candidate pairs of swarms, and the buffers that find them.
#[derive(Default)]
pub(crate) struct NearPairs {
    grid: ContactGrid,
    /// The swarms in the grid, as indices of the items given.
    regular: Vec<u32>,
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
    /// pair of `items` `(centre, reach)` whose centres are closer than `reach_a + reach_b`
    /// (and for the pairs with a non-finite centre or reach), and for no other; then keeps, for each item, the items `visit` returned for it
    /// ([`NearPairs::of`]). `visit` returns which of `(a, b)` and `(b, a)` it keeps.
    pub(crate) fn find(
        &mut self,
        items: &[(Vec2, f32)],
        mut visit: impl FnMut(usize, usize) -> [bool; 2],
    ) {
        self.kept.clear();
        let mut offer = |a: usize, b: usize, kept: &mut Vec<(u32, u32)>| {
            // Surely beyond their reaches (`f64` differences of `f32` centres are exact, the
            // squares round far below the reaches' margins): not a candidate.
            let ((p, r), (q, s)) = (items[a], items[b]);
            let finite = p.is_finite() && q.is_finite() && r.is_finite() && s.is_finite();
            let (offset, reach) = ((p.as_dvec2() - q.as_dvec2()), f64::from(r) + f64::from(s));
            if finite && offset.length_squared() >= reach * reach {
                return;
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
        } else {
            self.split(items);
            let regular = &self.regular;
            let scale = regular.iter().map(|&k| items[k as usize].0.abs().max_element());
            let scale = scale.fold(0.0f32, f32::max);
            let widest = regular.iter().map(|&k| items[k as usize].1).fold(0.0f32, f32::max);
            // Two regular centres closer than their reaches are closer than `2 · widest`, so
            // in the same or neighbouring cells; the margins cover the rounding of the cell
            // coordinates (relative to the coordinates' size) and of the reaches.
            let cell = 2.0 * widest * (1.0 + 1e-4) + scale * 1e-5 + f32::MIN_POSITIVE;
            self.grid.rebuild(regular.iter().map(|&k| (items[k as usize].0, 0.0)), cell);
            let kept = &mut self.kept;
            self.grid.for_each_near_pair(|a, b, _, _| {
                offer(regular[a] as usize, regular[b] as usize, kept)
            });
            for (w, &a) in self.wide.iter().enumerate() {
                let others = regular.iter().chain(&self.wide[w + 1..]);
                for &b in others {
                    offer(a as usize, b as usize, kept);
                }
            }
        }
        self.sort_by_swarm(n);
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

    /// Splits the items into the grid's and the wide ones.
    fn split(&mut self, items: &[(Vec2, f32)]) {
        let finite = |&(c, r): &(Vec2, f32)| c.is_finite() && r.is_finite() && r >= 0.0;
        let (sum, count) = items
            .iter()
            .filter(|item| finite(item))
            .fold((0.0f64, 0usize), |(s, n), item| (s + f64::from(item.1), n + 1));
        let limit = (sum / count.max(1) as f64) as f32 * WIDE_FACTOR;
        self.regular.clear();
        self.wide.clear();
        for (k, item) in items.iter().enumerate() {
            match finite(item) && item.1 <= limit {
                true => self.regular.push(k as u32),
                false => self.wide.push(k as u32),
            }
        }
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
    fn check(items: &[(Vec2, f32)]) -> Result<(), TestCaseError> {
        // Closer than the reaches (in `f64`), or something not finite.
        let near = |a: usize, b: usize| {
            let ((p, r), (q, s)) = (items[a], items[b]);
            let finite = p.is_finite() && q.is_finite() && r.is_finite() && s.is_finite();
            let reach = f64::from(r) + f64::from(s);
            !finite || (p.as_dvec2() - q.as_dvec2()).length_squared() < reach * reach
        };
        // Keeps some directions of a near pair and not others, by the items' labels.
        let keep = |from: usize, to: usize| near(from, to) && (from + 2 * to) % 3 != 0;
        let mut pairs = NearPairs::default();
        let mut offered = std::collections::BTreeSet::new();
        pairs.find(items, |a, b| {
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

    proptest! {
        /// Crowds large enough for the grid, with a few wide and non-finite items.
        #[test]
        fn the_grid_keeps_what_brute_force_keeps(
            items in prop::collection::vec(
                ((-2000.0f32..2000.0, -2000.0f32..2000.0), 0.0f32..60.0),
                GRID_FROM..200,
            ),
            wide in prop::collection::vec((0usize..200, 300.0f32..3000.0), 0..4),
            odd in prop::collection::vec((0usize..200, 0usize..4), 0..3),
        ) {
            let mut items: Vec<(Vec2, f32)> =
                items.into_iter().map(|((x, y), r)| (Vec2::new(x, y), r)).collect();
            let n = items.len();
            for (k, r) in wide {
                items[k % n].1 = r;
            }
            for (k, what) in odd {
                let item = &mut items[k % n];
                match what {
                    0 => item.0.x = f32::NAN,
                    1 => item.1 = f32::INFINITY,
                    2 => item.1 = -1.0,
                    _ => item.0.y = 1e30,
                }
            }
            check(&items)?;
        }

        /// Fewer than the grid's threshold: every pair is offered.
        #[test]
        fn small_sets_are_brute_force(
            items in prop::collection::vec(
                ((-200.0f32..200.0, -200.0f32..200.0), 0.0f32..60.0),
                0..GRID_FROM,
            ),
        ) {
            let items: Vec<(Vec2, f32)> =
                items.into_iter().map(|((x, y), r)| (Vec2::new(x, y), r)).collect();
            check(&items)?;
        }
    }

    /// Eq. 18's sums through the index, as `compute_forces` takes them (reaches from
    /// [`AvoidanceReach`], candidates kept by the exact test), equal the sums over every pair
    /// bit for bit: crowds of swarms of every size, moving, with the crate's pair rule, one
    /// `d*` for all, or a mixture.
    fn indexed_sums_equal_every_pair(discs: &[SwarmDisc<2>], controllers: &[AvoidanceController]) {
        let widest = AvoidanceReach::widest(controllers);
        let items: Vec<(Vec2, f32)> = discs
            .iter()
            .zip(controllers)
            .map(|(d, c)| (Vec2::new(d.centroid.x, d.centroid.y), widest.reach(d, c)))
            .collect();
        let mut near = NearPairs::default();
        near.find(&items, |a, b| {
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
            let items: Vec<(Vec2, f32)> =
                (0..100).map(|k| (Vec2::new(origin + 9.999 * k as f32, origin), 5.0)).collect();
            check(&items).unwrap();
        }
    }
}
