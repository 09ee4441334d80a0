use nalgebra::SVector;

use super::{InternalController, axis, direction};
use crate::fuzzy::{RampLanes, Ramps};

/// The internal force on every robot of one swarm (eq. 4–7), written into `out` (which must
/// be as long as `positions`; any extra entries are left untouched).
///
/// For each pair, `e_ij = |p_i − p_j| − σ*` and `f_ij = F_int(e_ij) · (p_j − p_i)/|p_j − p_i|`
/// (positive attracts); `f_i = Σ_j w_ij f_ij`, the weights from the controller's
/// [`PairSum`](super::PairSum) (1 for eq. 7's plain sum). Each pair is evaluated once and
/// applied to both robots (`f_ji = −f_ij`), in a fixed order, so the result is
/// deterministic and sums to zero.
///
/// Coincident robots `i < j` take the first axis as `(p_j − p_i)/|p_j − p_i|`, so they are
/// pushed apart along it instead of receiving a NaN.
pub fn internal_forces<const D: usize>(
    positions: &[SVector<f32, D>],
    controller: &InternalController,
    out: &mut [SVector<f32, D>],
) {
    let n = positions.len().min(out.len());
    let (positions, out) = (&positions[..n], &mut out[..n]);
    out.fill(SVector::zeros());
    // A robot alone (a crowd's one-robot swarm) has no pairs.
    if n < 2 {
        return;
    }
    // Coordinates this small cannot overflow `f32` in a squared distance.
    let sane = positions.iter().all(|p| p.iter().all(|c| c.abs() < 1e15));
    let weights = controller.sum.weights(n);
    match controller.system.ramps() {
        Some(ramps) if sane => {
            pairs_fast(positions, &ramps, controller.desired_distance, weights, out)
        }
        _ => pairs_robust(positions, controller, weights, out),
    }
}

/// `F_int(e)` weighted as [`PairSum::weights`] says: attraction (`f > 0`) by the first
/// weight, repulsion by the second.
#[inline(always)]
fn weighted(f: f32, (attraction, repulsion): (f32, f32)) -> f32 {
    f * if f > 0.0 { attraction } else { repulsion }
}

/// Pairs evaluated side by side in [`pairs_fast`]: each lane keeps its own running sum, so
/// the loop vectorises without reordering any single sum (the lanes are added in a fixed
/// order at the end, so results do not depend on the machine).
pub(super) const LANES: usize = 8;

thread_local! {
    /// [`pairs_fast`]'s coordinate and force columns, kept between calls (one per thread).
    static COLUMNS: std::cell::RefCell<Vec<f32>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// The pair loop for ordinary coordinates: branch-free (the curve as a sum of ramps, the
/// coincident case as a select), over coordinate columns (structure of arrays) and
/// [`LANES`] pairs at a time, so it vectorises; the last block of each robot's pairs is
/// masked, so every pair goes through the same vector code. Robot `i`'s pairs `j > i` are
/// summed lane by lane (pair `j` in lane `(j − i − 1) mod LANES`), then the lanes in order.
pub(super) fn pairs_fast<const D: usize>(
    positions: &[SVector<f32, D>],
    ramps: &Ramps,
    desired: f32,
    weights: (f32, f32),
    out: &mut [SVector<f32, D>],
) {
    let n = positions.len();
    // Room for a whole block past the last robot, so the masked block reads in bounds.
    let stride = n + LANES;
    let curve = ramps.lanes::<LANES>();
    let (flat_from, flat) = ramps.right_shoulder();
    let far = (flat_from, weighted(flat, weights));
    COLUMNS.with_borrow_mut(|columns| {
        columns.clear();
        columns.resize(2 * D * stride, 0.0);
        let (coords, forces) = columns.split_at_mut(D * stride);
        for (j, p) in positions.iter().enumerate() {
            for c in 0..D {
                coords[c * stride + j] = p[c];
            }
        }
        let pairs = PairColumns { positions, coords, stride, curve: &curve, desired, weights, far };
        super::dispatch::pair_columns(&pairs, forces);
        for (j, f) in out.iter_mut().enumerate() {
            for c in 0..D {
                f[c] = forces[c * stride + j];
            }
        }
    });
}

/// What [`pair_columns`] reads: the positions, their coordinate columns and the curve.
#[derive(Clone, Copy)]
pub(super) struct PairColumns<'a, const D: usize> {
    pub positions: &'a [SVector<f32, D>],
    /// Coordinate `c` of robot `j` at `c * stride + j`.
    pub coords: &'a [f32],
    /// At least `positions.len() + LANES`: the columns run on past the last robot.
    pub stride: usize,
    pub curve: &'a RampLanes<LANES>,
    pub desired: f32,
    pub weights: (f32, f32),
    /// `(e, F)`: from `e` on the curve is flat, its weighted value there `F` (see
    /// [`Ramps::right_shoulder`]).
    pub far: (f32, f32),
}

/// [`pairs_fast`]'s loop: adds every pair's force into the force columns `forces` (laid out
/// as the coordinates). Always inlined, so the callers in
/// [`dispatch`](super::dispatch) compile it for the instruction sets they enable.
#[inline(always)]
pub(super) fn pair_columns<const D: usize>(pairs: &PairColumns<'_, D>, forces: &mut [f32]) {
    let n = pairs.positions.len();
    for i in 0..n {
        let mut lanes = [[0.0f32; LANES]; D];
        let mut j = i + 1;
        while j + LANES <= n {
            block::<D, false>(pairs, i, j, &mut lanes, forces);
            j += LANES;
        }
        if j < n {
            block::<D, true>(pairs, i, j, &mut lanes, forces);
        }
        for (c, sum) in lane_sums(lanes).into_iter().enumerate() {
            forces[c * pairs.stride + i] += sum;
        }
    }
}

/// Each component's lanes added in lane order. Kept out of line: inlined, the compiler sums
/// the components side by side, and to do so keeps the lanes interleaved through the whole
/// pair loop (six shuffles and two blends a block of eight pairs, a third of the loop's time
/// at 1,000 robots); here they stay one register a component.
#[inline(never)]
fn lane_sums<const D: usize>(lanes: [[f32; LANES]; D]) -> [f32; D] {
    lanes.map(|lane| {
        let mut sum = 0.0;
        for v in lane {
            sum += v;
        }
        sum
    })
}

/// The pairs of robot `i` with robots `j..j + LANES` (only those below `n` when `MASKED`):
/// each pair's force added to `i`'s lanes and taken from robot `j`'s column.
#[inline(always)]
fn block<const D: usize, const MASKED: bool>(
    pairs: &PairColumns<'_, D>,
    i: usize,
    j: usize,
    lanes: &mut [[f32; LANES]; D],
    forces: &mut [f32],
) {
    let PairColumns { positions, coords, stride, curve, desired, weights, far } = *pairs;
    let pi = positions[i];
    let mut offset = [[0.0f32; LANES]; D];
    for c in 0..D {
        let column: &[f32; LANES] =
            coords[c * stride + j..c * stride + j + LANES].try_into().unwrap();
        for l in 0..LANES {
            offset[c][l] = column[l] - pi[c];
        }
    }
    let mut d2 = [0.0f32; LANES];
    for axis in &offset {
        for l in 0..LANES {
            d2[l] += axis[l] * axis[l];
        }
    }
    let mut d = [0.0f32; LANES];
    let mut e = [0.0f32; LANES];
    for l in 0..LANES {
        d[l] = d2[l].sqrt();
        e[l] = d[l] - desired;
    }
    // Eight pairs all past the curve's last peak (most of a big swarm's pairs, on its
    // saturated attraction) skip the curve: the same bits. In the masked block only the
    // pairs that count are asked (the others' results are dropped).
    let valid = positions.len() - j;
    let f = if (0..LANES).all(|l| (MASKED && l >= valid) || e[l] >= far.0) {
        [far.1; LANES]
    } else {
        let mut f = curve.eval(&e);
        for f in &mut f {
            *f = weighted(*f, weights);
        }
        f
    };
    let mut scale = [0.0f32; LANES];
    let mut along_x = [0.0f32; LANES];
    for l in 0..LANES {
        // Coincident robots are pushed apart along the first axis.
        let coincident = d2[l] == 0.0;
        scale[l] = if coincident { 0.0 } else { f[l] / d[l] };
        along_x[l] = if coincident { f[l] } else { 0.0 };
    }
    for c in 0..D {
        let column: &mut [f32; LANES] =
            (&mut forces[c * stride + j..c * stride + j + LANES]).try_into().unwrap();
        for l in 0..LANES {
            let mut force = offset[c][l] * scale[l];
            if c == 0 {
                force += along_x[l];
            }
            if !MASKED || l < valid {
                lanes[c][l] += force;
                column[l] -= force;
            }
        }
    }
}

/// The pair loop for any finite coordinates (directions in `f64` where `f32` overflows).
pub(super) fn pairs_robust<const D: usize>(
    positions: &[SVector<f32, D>],
    controller: &InternalController,
    weights: (f32, f32),
    out: &mut [SVector<f32, D>],
) {
    for i in 0..positions.len() {
        let pi = positions[i];
        for j in i + 1..positions.len() {
            let (unit, distance) = direction(&pi, &positions[j]).unwrap_or((axis(0), 0.0));
            let f = controller.system.eval(distance - controller.desired_distance);
            let f = unit * weighted(f, weights);
            out[i] += f;
            out[j] -= f;
        }
    }
}

/// The internal force of a swarm holding a formation: eq. 4–7 with the paper's per-pair
/// desired distances `σ*_ij = |t_i − t_j|`, `t_i` robot `i`'s template point.
///
/// The pair's error is scaled by how far apart the pair belongs,
/// `e_ij = (|p_i − p_j| − σ*_ij) · √(σ* / σ*_ij)`, so the controller's curve (tuned for
/// neighbours at `σ*`) applies unchanged to neighbours, while a far pair off by the same few
/// units pulls or pushes less: across a ring's diameter of ten `σ*`, 10 units of squash feel
/// like 3.2 between neighbours. (A full strain, `σ* / σ*_ij`, left long lines bent by a wall
/// at 0.114 shape error where this leaves 0.083; no scaling, 0.064, but then a far pair a
/// little off pushes as hard as a neighbour about to touch.)
/// Weighted and summed as [`internal_forces`] (`PairSum`), deterministic, summing to zero.
/// `template` must be as long as `positions` (extra entries of either are ignored).
pub fn internal_forces_shaped<const D: usize>(
    positions: &[SVector<f32, D>],
    template: &[SVector<f32, D>],
    controller: &InternalController,
    out: &mut [SVector<f32, D>],
) {
    let n = positions.len().min(template.len()).min(out.len());
    let (positions, template, out) = (&positions[..n], &template[..n], &mut out[..n]);
    out.fill(SVector::zeros());
    let weights = controller.sum.weights(n);
    let desired = controller.desired_distance;
    for i in 0..n {
        for j in i + 1..n {
            let (unit, distance) =
                direction(&positions[i], &positions[j]).unwrap_or((axis(0), 0.0));
            let target = (template[i] - template[j]).norm();
            let strain = if target > 0.0 { (desired / target).sqrt() } else { 1.0 };
            let f = controller.system.eval((distance - target) * strain);
            let f = unit * weighted(f, weights);
            out[i] += f;
            out[j] -= f;
        }
    }
}

/// The internal force (eq. 4–7) as robots that sense their swarm-mates only within `range`
/// (centre to centre) compute it: a pair farther apart adds nothing, and robot `i`'s weights
/// count the `k_i` mates it senses in place of `N − 1` (`PairSum::weights(k_i + 1)`). With a
/// formation `template` (one point a robot; empty for none) a pair's desired distance is its
/// template distance, as in [`internal_forces_shaped`](super::internal_forces_shaped).
///
/// Each robot sums its pairs in robot order. With robots at different counts the pair forces
/// no longer cancel: what one senses of the other need not be what the other senses.
pub fn internal_forces_within<const D: usize>(
    positions: &[SVector<f32, D>],
    template: &[SVector<f32, D>],
    controller: &InternalController,
    range: f32,
    out: &mut [SVector<f32, D>],
) {
    let n = positions.len().min(out.len());
    let shaped = template.len() >= n && n > 0;
    let desired = controller.desired_distance;
    for i in 0..n {
        let sensed = |j: usize| j != i && (positions[j] - positions[i]).norm() <= range;
        let weights = controller.sum.weights((0..n).filter(|&j| sensed(j)).count() + 1);
        let mut f = SVector::zeros();
        for j in (0..n).filter(|&j| sensed(j)) {
            // Coincident robots: the lower index is pushed along the first axis.
            let (unit, distance) = match direction(&positions[i], &positions[j]) {
                Some(d) => d,
                None if i < j => (axis(0), 0.0),
                None => (-axis::<D>(0), 0.0),
            };
            let e = match shaped {
                true => {
                    let target = (template[i] - template[j]).norm();
                    let strain = if target > 0.0 { (desired / target).sqrt() } else { 1.0 };
                    (distance - target) * strain
                }
                false => distance - desired,
            };
            f += unit * weighted(controller.system.eval(e), weights);
        }
        out[i] = f;
    }
}
