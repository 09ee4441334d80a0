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

/// `f_ij` for one pair with the curve as ramps; coincident robots use the first axis.
#[inline(always)]
fn pair_force<const D: usize>(
    pi: &SVector<f32, D>,
    pj: &SVector<f32, D>,
    ramps: &Ramps,
    desired: f32,
    weights: (f32, f32),
) -> SVector<f32, D> {
    let offset = pj - pi;
    let d2 = offset.norm_squared();
    let d = d2.sqrt();
    let f = weighted(ramps.eval(d - desired), weights);
    let coincident = d2 == 0.0;
    let mut force = offset * if coincident { 0.0 } else { f / d };
    force[0] += if coincident { f } else { 0.0 };
    force
}

thread_local! {
    /// [`pairs_fast`]'s coordinate and force columns, kept between calls (one per thread).
    static COLUMNS: std::cell::RefCell<Vec<f32>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// The pair loop for ordinary coordinates: branch-free (the curve as a sum of ramps, the
/// coincident case as a select), over coordinate columns (structure of arrays) and
/// [`LANES`] pairs at a time, so it vectorises. Each lane's pair force is computed exactly
/// as [`pair_force`] computes it (the curve over its used segments only,
/// [`RampLanes::eval`](crate::fuzzy::RampLanes::eval)) and summed in the same order, so the result is the same, bit for
/// bit, as one pair at a time in that order.
fn pairs_fast<const D: usize>(
    positions: &[SVector<f32, D>],
    ramps: &Ramps,
    desired: f32,
    weights: (f32, f32),
    out: &mut [SVector<f32, D>],
) {
    let n = positions.len();
    let curve = ramps.lanes::<LANES>();
    COLUMNS.with_borrow_mut(|columns| {
        columns.clear();
        columns.resize(2 * D * n, 0.0);
        let (coords, forces) = columns.split_at_mut(D * n);
        for (j, p) in positions.iter().enumerate() {
            for c in 0..D {
                coords[c * n + j] = p[c];
            }
        }
        let pairs = PairColumns { positions, coords, ramps, curve: &curve, desired, weights };
        super::dispatch::pair_columns(&pairs, forces);
        for (j, f) in out.iter_mut().enumerate() {
            for c in 0..D {
                f[c] = forces[c * n + j];
            }
        }
    });
}

/// What [`pair_columns`] reads: the positions, their coordinate columns and the curve.
#[derive(Clone, Copy)]
pub(super) struct PairColumns<'a, const D: usize> {
    pub positions: &'a [SVector<f32, D>],
    /// Coordinate `c` of robot `j` at `c * n + j`.
    pub coords: &'a [f32],
    pub ramps: &'a Ramps,
    pub curve: &'a RampLanes<LANES>,
    pub desired: f32,
    pub weights: (f32, f32),
}

/// [`pairs_fast`]'s loop: adds every pair's force into the force columns `forces` (laid out
/// as the coordinates). Always inlined, so the callers in
/// [`dispatch`](super::dispatch) compile it for the instruction sets they enable.
#[inline(always)]
pub(super) fn pair_columns<const D: usize>(pairs: &PairColumns<'_, D>, forces: &mut [f32]) {
    let PairColumns { positions, coords, ramps, curve, desired, weights } = *pairs;
    let n = positions.len();
    for i in 0..n {
        let pi = positions[i];
        let mut lanes = [[0.0f32; LANES]; D];
        let mut j = i + 1;
        while j + LANES <= n {
            let mut offset = [[0.0f32; LANES]; D];
            for c in 0..D {
                let column: &[f32; LANES] =
                    coords[c * n + j..c * n + j + LANES].try_into().unwrap();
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
            let mut f = curve.eval(&e);
            for f in &mut f {
                *f = weighted(*f, weights);
            }
            let mut scale = [0.0f32; LANES];
            let mut along_x = [0.0f32; LANES];
            for l in 0..LANES {
                let coincident = d2[l] == 0.0;
                scale[l] = if coincident { 0.0 } else { f[l] / d[l] };
                along_x[l] = if coincident { f[l] } else { 0.0 };
            }
            for c in 0..D {
                let column: &mut [f32; LANES] =
                    (&mut forces[c * n + j..c * n + j + LANES]).try_into().unwrap();
                for l in 0..LANES {
                    let mut force = offset[c][l] * scale[l];
                    if c == 0 {
                        force += along_x[l];
                    }
                    lanes[c][l] += force;
                    column[l] -= force;
                }
            }
            j += LANES;
        }
        let mut sum = SVector::<f32, D>::zeros();
        for (pj, k) in positions[j..].iter().zip(j..) {
            let force = pair_force(&pi, pj, ramps, desired, weights);
            sum += force;
            for c in 0..D {
                forces[c * n + k] -= force[c];
            }
        }
        // Each component adds its lanes in lane order, as `sum += lane` per lane would.
        for (s, lane) in sum.iter_mut().zip(&lanes) {
            for &v in lane {
                *s += v;
            }
        }
        for c in 0..D {
            forces[c * n + i] += sum[c];
        }
    }
}

/// The pair loop for any finite coordinates (directions in `f64` where `f32` overflows).
fn pairs_robust<const D: usize>(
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
