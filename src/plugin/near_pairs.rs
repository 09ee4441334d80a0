//! The broad phase of the swarm-level sums for crowds: which pairs of swarms can be near
//! enough to matter, found through a tree over the swarms' centres instead of by visiting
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
//! The tree halves the swarms at the median of their centres along the wider side of their
//! box until a node holds a few, and each node bounds its swarms' centres, their motions and
//! their largest reach. The tree is joined with itself: two nodes are searched further only
//! where some pair of their swarms may be within reach, the motions' bound being the largest
//! difference of the two nodes' motions, so neighbours moving alike (a crowd's usual case)
//! add little to the reach, and a big swarm among small ones widens only the nodes above it.
//! A swarm with something not finite, or a negative reach, is paired with every other.

use crate::dim::{DIM, DVect, Vect, wide};

/// Below this many swarms every pair is offered: the tree costs more than it saves.
const TREE_FROM: usize = 48;

/// A node with at most this many swarms is a leaf.
const LEAF: usize = 8;

/// A tree is refitted to the swarms' new places for this many steps, then built anew (its
/// shape follows them; it finds the same pairs either way).
const REFIT_STEPS: u32 = 8;

/// One swarm as the index takes it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Item {
    pub(crate) centre: Vect,
    pub(crate) reach: f32,
    pub(crate) motion: Vect,
}

impl Item {
    /// An item that does not move (or whose motion has no weight).
    pub(crate) fn still(centre: Vect, reach: f32) -> Self {
        Self { centre, reach, motion: Vect::ZERO }
    }

    fn finite(&self) -> bool {
        self.centre.is_finite() && self.reach.is_finite() && self.motion.is_finite()
    }

    /// Whether the tree takes it (else it is paired with every other).
    fn regular(&self) -> bool {
        self.finite() && self.reach >= 0.0
    }
}

/// A node of the tree: the boxes of its swarms' centres and motions, their largest reach,
/// its swarms (`order[start..end]`), and the next node after its subtree (its first child,
/// if it has children, is the node after it).
#[derive(Clone, Copy)]
struct Node {
    lo: Vect,
    hi: Vect,
    motion_lo: Vect,
    motion_hi: Vect,
    reach: f32,
    start: u32,
    end: u32,
    next: u32,
}

impl Node {
    /// Whether the node has no children.
    fn is_leaf(&self) -> bool {
        self.end - self.start <= LEAF as u32
    }

    /// The bounds of the swarms `members` (at least one; the node's place is left empty).
    fn of(items: &[Item], members: &[u32]) -> Self {
        let first = &items[members[0] as usize];
        let mut node = Node {
            lo: first.centre,
            hi: first.centre,
            motion_lo: first.motion,
            motion_hi: first.motion,
            reach: first.reach,
            start: 0,
            end: 0,
            next: 0,
        };
        for &k in &members[1..] {
            let item = &items[k as usize];
            (node.lo, node.hi) = (node.lo.min(item.centre), node.hi.max(item.centre));
            node.motion_lo = node.motion_lo.min(item.motion);
            node.motion_hi = node.motion_hi.max(item.motion);
            node.reach = node.reach.max(item.reach);
        }
        node
    }

    /// The bounds of both nodes' swarms (the place is `self`'s).
    fn union(&self, other: &Node) -> Self {
        Node {
            lo: self.lo.min(other.lo),
            hi: self.hi.max(other.hi),
            motion_lo: self.motion_lo.min(other.motion_lo),
            motion_hi: self.motion_hi.max(other.motion_hi),
            reach: self.reach.max(other.reach),
            ..*self
        }
    }

    /// Whether some swarm of the node may be a candidate of some swarm of `other`: not when
    /// every two are farther apart than the nodes' largest reaches and the weight times the
    /// largest difference of their motions. Computed in `f64` as the exact test of
    /// [`NearPairs::find`] is, every step bounding that test's (rounding is monotone), so no
    /// candidate is left out.
    fn may_meet(&self, other: &Node, weight: f64) -> bool {
        let d = wide;
        let gap = (d(other.lo) - d(self.hi)).max(d(self.lo) - d(other.hi)).max(DVect::ZERO);
        let moving = (d(self.motion_hi) - d(other.motion_lo))
            .abs()
            .max((d(other.motion_hi) - d(self.motion_lo)).abs());
        let reach = f64::from(self.reach) + f64::from(other.reach) + weight * moving.element_sum();
        gap.length_squared() < reach * reach
    }
}

/// Offers every pair of swarms of nodes `a` and `b` (of every two swarms of `a` where they are
/// the same node) that the nodes' bounds do not rule out, each once.
fn join(
    items: &[Item],
    nodes: &[Node],
    order: &[u32],
    (a, b): (usize, usize),
    weight: f64,
    offer: &mut impl FnMut(u32, u32),
) {
    let (x, y) = (&nodes[a], &nodes[b]);
    let children = |i: usize| (i + 1, nodes[i + 1].next as usize);
    let swarms = |n: &Node| &order[n.start as usize..n.end as usize];
    if a == b {
        if x.is_leaf() {
            let members = swarms(x);
            for (k, &p) in members.iter().enumerate() {
                members[k + 1..].iter().for_each(|&q| offer(p, q));
            }
        } else {
            let (l, r) = children(a);
            join(items, nodes, order, (l, l), weight, offer);
            join(items, nodes, order, (l, r), weight, offer);
            join(items, nodes, order, (r, r), weight, offer);
        }
        return;
    }
    if !x.may_meet(y, weight) {
        return;
    }
    match (x.is_leaf(), y.is_leaf()) {
        // Each swarm of one leaf is tested against the other leaf's bounds first (a node of
        // one swarm, the same test, so no candidate is lost): two leaves that may meet
        // usually do so at a few of their swarms.
        (true, true) => {
            for &p in swarms(x) {
                if Node::of(items, &[p]).may_meet(y, weight) {
                    swarms(y).iter().for_each(|&q| offer(p, q));
                }
            }
        }
        // The larger node (or the one that is not a leaf) is split.
        (false, _) if y.is_leaf() || x.end - x.start >= y.end - y.start => {
            let (l, r) = children(a);
            join(items, nodes, order, (l, b), weight, offer);
            join(items, nodes, order, (r, b), weight, offer);
        }
        _ => {
            let (l, r) = children(b);
            join(items, nodes, order, (a, l), weight, offer);
            join(items, nodes, order, (a, r), weight, offer);
        }
    }
}

/// Candidate pairs of swarms, and the buffers that find them.
#[derive(Default)]
pub(crate) struct NearPairs {
    /// The tree's swarms (indices of the items given) in its order, and its nodes in
    /// depth-first order.
    order: Vec<u32>,
    nodes: Vec<Node>,
    /// The swarms paired with every other, and this step's before they replace them.
    wide: Vec<u32>,
    fresh: Vec<u32>,
    /// How many items the tree was last built for, and the steps it has been refitted since.
    built_for: usize,
    refits: u32,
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
                let apart = (wide(x.centre) - wide(y.centre)).length_squared();
                let moving = (wide(x.motion) - wide(y.motion)).abs().element_sum();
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
        if n < TREE_FROM {
            for a in 0..n {
                for b in a + 1..n {
                    offer(a, b, &mut self.kept);
                }
            }
            self.sort_by_swarm(n);
            return;
        }
        self.build(items);
        // The tree is joined with itself: two nodes are searched further only where some
        // pair of their swarms may be within reach, and each pair is offered once.
        let (order, nodes, kept) = (&self.order, &self.nodes, &mut self.kept);
        if !nodes.is_empty() {
            let mut pair = |a: u32, b: u32| offer(a as usize, b as usize, kept);
            join(items, nodes, order, (0, 0), w, &mut pair);
        }
        for (i, &a) in self.wide.iter().enumerate() {
            for &b in self.order.iter().chain(&self.wide[i + 1..]) {
                offer(a as usize, b as usize, kept);
            }
        }
        self.sort_by_swarm(n);
    }

    /// Sorts the items out into the tree's and the wide ones, and builds the tree, or refits
    /// last step's where the same items are the tree's (for at most [`REFIT_STEPS`] steps).
    fn build(&mut self, items: &[Item]) {
        let regular = |k: &u32| items[*k as usize].regular();
        self.fresh.clear();
        self.fresh.extend((0..items.len() as u32).filter(|k| !regular(k)));
        let same = items.len() == self.built_for && self.fresh == self.wide;
        std::mem::swap(&mut self.fresh, &mut self.wide);
        if same && self.refits < REFIT_STEPS {
            self.refits += 1;
            return self.refit(items);
        }
        self.refits = 0;
        self.built_for = items.len();
        self.order.clear();
        self.order.extend((0..items.len() as u32).filter(regular));
        self.nodes.clear();
        if !self.order.is_empty() {
            self.subtree(items, 0, self.order.len());
        }
    }

    /// Renews every node's bounds from its swarms as they are now, keeping the tree's shape:
    /// any shape finds the same pairs (a stale one only offers more candidates).
    fn refit(&mut self, items: &[Item]) {
        // Children come after their parent: in reverse, each is refitted before it.
        for i in (0..self.nodes.len()).rev() {
            let node = self.nodes[i];
            let fitted = match node.is_leaf() {
                true => Node::of(items, &self.order[node.start as usize..node.end as usize]),
                false => {
                    let left = self.nodes[i + 1];
                    left.union(&self.nodes[left.next as usize])
                }
            };
            self.nodes[i] = Node { start: node.start, end: node.end, next: node.next, ..fitted };
        }
    }

    /// Adds the node of `order[start..end]` and its subtree.
    fn subtree(&mut self, items: &[Item], start: usize, end: usize) {
        let node = Node {
            start: start as u32,
            end: end as u32,
            ..Node::of(items, &self.order[start..end])
        };
        let at = self.nodes.len();
        self.nodes.push(node);
        if !node.is_leaf() {
            // Halved at the median along the widest side (the first of equal ones; ties by
            // index, so the tree does not depend on how the sort breaks them).
            let size = node.hi - node.lo;
            let axis =
                (1..DIM).fold(0, |widest, k| if size[widest] >= size[k] { widest } else { k });
            let along = |k: &u32| (items[*k as usize].centre[axis], *k);
            let mid = start + (end - start) / 2;
            self.order[start..end].select_nth_unstable_by(mid - start, |a, b| {
                let ((p, i), (q, j)) = (along(a), along(b));
                p.total_cmp(&q).then(i.cmp(&j))
            });
            self.subtree(items, start, mid);
            self.subtree(items, mid, end);
        }
        self.nodes[at].next = self.nodes.len() as u32;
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

#[cfg(all(test, not(feature = "dim3")))]
mod tests {
    use super::*;
    use crate::defaults;
    use crate::dim::NaVect;
    use crate::model::{
        AvoidanceController, AvoidanceReach, PairDistance, SwarmDisc, avoidance_force_sum,
        avoidance_force_sum_among, surely_beyond_safe_distance,
    };
    use nalgebra::Vector2;
    use proptest::prelude::*;

    /// The kept lists of every pair within the reaches, and of nothing else, as brute force.
    fn check(items: &[Item], weight: f32) -> Result<(), TestCaseError> {
        check_with(&mut NearPairs::default(), items, weight)
    }

    /// [`check`] with `pairs` as last step left it.
    fn check_with(pairs: &mut NearPairs, items: &[Item], weight: f32) -> Result<(), TestCaseError> {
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
            centre: Vect::new(x, y),
            reach,
            motion: Vect::new(u, v),
        };
        raw.into_iter().map(item).collect()
    }

    proptest! {
        /// Crowds large enough for the tree, moving in a few directions or every way, with a
        /// few wide and non-finite items.
        #[test]
        fn the_tree_keeps_what_brute_force_keeps(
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
                TREE_FROM..200,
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

        /// Steps of a crowd that moves (and at times loses a swarm, or has one turn wide): the
        /// refitted tree, then the one built anew, keeps what brute force keeps every step.
        #[test]
        fn a_refitted_tree_keeps_what_brute_force_keeps(
            raw in prop::collection::vec(
                ((-2000.0f32..2000.0, -2000.0f32..2000.0), 0.0f32..60.0, (-80.0f32..80.0, -80.0f32..80.0)),
                TREE_FROM..150,
            ),
            moves in prop::collection::vec((0usize..150, -900.0f32..900.0, -900.0f32..900.0), 0..40),
            weight in 0.0f32..3.0,
            events in prop::collection::vec(0usize..4, 2 * REFIT_STEPS as usize),
        ) {
            let mut items = items_of(raw);
            let mut pairs = NearPairs::default();
            for (step, event) in events.into_iter().enumerate() {
                check_with(&mut pairs, &items, weight)?;
                let n = items.len();
                for &(k, dx, dy) in &moves {
                    let item = &mut items[(k + step) % n];
                    item.centre += Vect::new(dx, dy) / (1 + step) as f32;
                    item.motion = Vect::new(item.motion.y, item.motion.x);
                }
                match event {
                    0 if n > TREE_FROM => {
                        items.remove(step % n);
                    }
                    1 => items[step % n].reach = f32::INFINITY,
                    _ => {}
                }
            }
        }

        /// Fewer than the tree's threshold: every pair is offered.
        #[test]
        fn small_sets_are_brute_force(
            raw in prop::collection::vec(
                ((-200.0f32..200.0, -200.0f32..200.0), 0.0f32..60.0, (-80.0f32..80.0, -80.0f32..80.0)),
                0..TREE_FROM,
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
    fn indexed_sums_equal_every_pair(
        discs: &[SwarmDisc<DIM>],
        controllers: &[AvoidanceController],
    ) {
        let widest = AvoidanceReach::widest(controllers);
        let items: Vec<Item> = discs
            .iter()
            .zip(controllers)
            .map(|(d, c)| Item {
                centre: Vect::new(d.centroid.x, d.centroid.y),
                reach: widest.reach(d, c),
                motion: Vect::new(d.velocity.x, d.velocity.y),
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
            felt += usize::from(every != NaVect::zeros());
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
                TREE_FROM..160,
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
            let discs: Vec<SwarmDisc<DIM>> = (0..n)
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

    /// Far coordinates: pairs at the edge of their reach are still found where the
    /// coordinates round.
    #[test]
    fn pairs_at_their_reach_are_found_far_from_the_origin() {
        for origin in [0.0f32, 1.0e5, -3.0e6] {
            let items: Vec<Item> = (0..100)
                .map(|k| Item::still(Vect::new(origin + 9.999 * k as f32, origin), 5.0))
                .collect();
            check(&items, 0.0).unwrap();
            // The same robots, every other one moving at 1 unit/s more: each pair's motions
            // add just under the gap to their reaches.
            let moving: Vec<Item> = items
                .iter()
                .enumerate()
                .map(|(k, &i)| Item { motion: Vect::new((k % 2) as f32, 0.0), ..i })
                .collect();
            check(&moving, 0.4).unwrap();
            // Fast and nearly together (a game's pixels a second): the motions' differences
            // are small beside the motions, and their rounding must not lose a pair.
            let fast: Vec<Item> = items
                .iter()
                .enumerate()
                .map(|(k, &i)| Item {
                    motion: Vect::new(5000.0 + 0.01 * (k % 7) as f32, -3000.0),
                    ..i
                })
                .collect();
            check(&fast, 0.4).unwrap();
        }
    }
}
