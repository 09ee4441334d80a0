use nalgebra::SVector;

use super::{InternalController, axis, direction};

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
    out[..n].fill(SVector::zeros());
    for i in 0..n {
        let pi = positions[i];
        for j in i + 1..n {
            let (unit, distance) = direction(&pi, &positions[j]).unwrap_or((axis(0), 0.0));
            let f = unit * controller.system.eval(distance - controller.desired_distance);
            out[i] += f;
            out[j] -= f;
        }
    }
    if controller.normalize && n > 1 {
        let scale = 1.0 / (n - 1) as f32;
        out[..n].iter_mut().for_each(|f| *f *= scale);
    }
}
