use nalgebra::SVector;

use super::{InternalController, axis, direction};
use crate::fuzzy::Ramps;

/// The internal force on every robot of one swarm (eq. 4–7), written into `out` (which must
/// be as long as `positions`; any extra entries are left untouched).
///
/// For each pair, `e_ij = |p_i − p_j| − σ*` and `f_ij = F_int(e_ij) · (p_j − p_i)/|p_j − p_i|`
/// (positive attracts); `f_i = Σ_j f_ij`, divided by `N − 1` when the controller normalises.
/// Each pair is evaluated once and applied to both robots (`f_ji = −f_ij`), in a fixed
/// order, so the result is deterministic and, unnormalised, sums to zero.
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
    match controller.system.ramps() {
        Some(ramps) if sane => pairs_fast(positions, &ramps, controller.desired_distance, out),
        _ => pairs_robust(positions, controller, out),
    }
    if controller.normalize && n > 1 {
        let scale = 1.0 / (n - 1) as f32;
        out.iter_mut().for_each(|f| *f *= scale);
    }
}

/// Pairs evaluated side by side in [`pairs_fast`]: each lane keeps its own running sum, so
/// the loop vectorises without reordering any single sum (the lanes are added in a fixed
/// order at the end, so results do not depend on the machine).
const LANES: usize = 8;

/// `f_ij` for one pair with the curve as ramps; coincident robots use the first axis.
#[inline(always)]
fn pair_force<const D: usize>(
    pi: &SVector<f32, D>,
    pj: &SVector<f32, D>,
    ramps: &Ramps,
    desired: f32,
) -> SVector<f32, D> {
    let offset = pj - pi;
    let d2 = offset.norm_squared();
    let d = d2.sqrt();
    let f = ramps.eval(d - desired);
    let coincident = d2 == 0.0;
    let mut force = offset * if coincident { 0.0 } else { f / d };
    force[0] += if coincident { f } else { 0.0 };
    force
}

/// The pair loop for ordinary coordinates: branch-free (the curve as a sum of ramps, the
/// coincident case as a select) and [`LANES`] pairs at a time, so it vectorises.
fn pairs_fast<const D: usize>(
    positions: &[SVector<f32, D>],
    ramps: &Ramps,
    desired: f32,
    out: &mut [SVector<f32, D>],
) {
    for i in 0..positions.len() {
        let pi = positions[i];
        let (head, tail) = out.split_at_mut(i + 1);
        let mut lanes = [SVector::<f32, D>::zeros(); LANES];
        let mut p_chunks = positions[i + 1..].chunks_exact(LANES);
        let mut f_chunks = tail.chunks_exact_mut(LANES);
        for (pc, fc) in (&mut p_chunks).zip(&mut f_chunks) {
            for l in 0..LANES {
                let force = pair_force(&pi, &pc[l], ramps, desired);
                lanes[l] += force;
                fc[l] -= force;
            }
        }
        let mut sum = SVector::<f32, D>::zeros();
        for (pj, fj) in p_chunks.remainder().iter().zip(f_chunks.into_remainder()) {
            let force = pair_force(&pi, pj, ramps, desired);
            sum += force;
            *fj -= force;
        }
        for lane in lanes {
            sum += lane;
        }
        head[i] += sum;
    }
}

/// The pair loop for any finite coordinates (directions in `f64` where `f32` overflows).
fn pairs_robust<const D: usize>(
    positions: &[SVector<f32, D>],
    controller: &InternalController,
    out: &mut [SVector<f32, D>],
) {
    for i in 0..positions.len() {
        let pi = positions[i];
        for j in i + 1..positions.len() {
            let (unit, distance) = direction(&pi, &positions[j]).unwrap_or((axis(0), 0.0));
            let f = unit * controller.system.eval(distance - controller.desired_distance);
            out[i] += f;
            out[j] -= f;
        }
    }
}
