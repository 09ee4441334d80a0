//! Runtime CPU-feature dispatch for the internal force's pair loop, the one place in the
//! crate with `unsafe`.
//!
//! Why: at 1,000 robots a swarm the pair loop is most of a step, and it is bound by the
//! vector instructions it issues (SSE2 by default: a library cannot choose its users'
//! `target-cpu`). Compiled for AVX2 the same loop does its eight pairs at a time in one
//! register instead of two. What: [`pair_columns`] checks once per call
//! (`is_x86_feature_detected!` caches the answer) and runs the loop compiled with AVX2 where
//! the CPU has it, else the portable build. The loop is the same source
//! ([`internal::pair_columns`](super::internal::pair_columns), always inlined) with the same
//! operations in the same order, and AVX2 fuses nothing (no FMA is enabled), so both builds
//! give the same bits: a run's report does not depend on the machine
//! (`avx2_and_portable_builds_agree_bit_for_bit` checks it).
#![allow(unsafe_code)]

use super::internal::{PairColumns, pair_columns as portable};

/// The pair loop, through the widest instruction set this CPU has.
pub(super) fn pair_columns<const D: usize>(pairs: &PairColumns<'_, D>, forces: &mut [f32]) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: `avx2` only requires that the CPU supports AVX2, checked just above.
        return unsafe { avx2(pairs, forces) };
    }
    portable(pairs, forces)
}

/// The pair loop compiled with AVX2 (callable only where the CPU has it).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn avx2<const D: usize>(pairs: &PairColumns<'_, D>, forces: &mut [f32]) {
    portable(pairs, forces)
}

#[cfg(test)]
mod tests {
    use nalgebra::Vector2;

    use super::*;
    use crate::fuzzy::Peaks;

    /// The coordinate columns of `positions` (as `pairs_fast` lays them out) and their stride.
    fn columns(positions: &[Vector2<f32>]) -> (Vec<f32>, usize) {
        let stride = positions.len() + super::super::internal::LANES;
        let mut coords = vec![0.0; 2 * stride];
        for (j, p) in positions.iter().enumerate() {
            coords[j] = p.x;
            coords[stride + j] = p.y;
        }
        (coords, stride)
    }

    #[test]
    fn avx2_and_portable_builds_agree_bit_for_bit() {
        let curve = Peaks::new(
            vec![-24.0, -18.0, -12.0, -6.0, 0.0, 10.0, 30.0],
            vec![-1200.0, -500.0, -150.0, -20.0, 0.0, 6.0, 10.0],
        )
        .unwrap();
        let ramps = curve.ramps().unwrap();
        let lanes = ramps.lanes();
        // 37 robots (four lanes of eight and a tail), some coincident, spread over a few σ*.
        let mut seed = 7u32;
        let mut next = || {
            seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (seed >> 8) as f32 / (1u32 << 24) as f32 * 300.0
        };
        let mut positions: Vec<Vector2<f32>> =
            (0..37).map(|_| Vector2::new(next(), next())).collect();
        positions[5] = positions[4];
        let (coords, stride) = columns(&positions);
        let (flat_from, flat) = ramps.right_shoulder();
        let pairs = PairColumns {
            positions: &positions,
            coords: &coords,
            stride,
            curve: &lanes,
            desired: 40.0,
            weights: (1.0 / 36.0, 1.0),
            far: (flat_from, flat * (1.0 / 36.0)),
        };
        let (mut dispatched, mut plain) = (vec![0.0; 2 * stride], vec![0.0; 2 * stride]);
        pair_columns(&pairs, &mut dispatched);
        portable(&pairs, &mut plain);
        assert!(dispatched.iter().any(|&f| f != 0.0));
        let bits = |v: &[f32]| v.iter().map(|f| f.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&dispatched), bits(&plain));
        // The shortcut for eight pairs past the last peak gives what the curve gives.
        let mut curve_only = vec![0.0; 2 * stride];
        portable(&PairColumns { far: (f32::INFINITY, 0.0), ..pairs }, &mut curve_only);
        assert_eq!(bits(&curve_only), bits(&plain));
        let mut wrong = vec![0.0; 2 * stride];
        portable(&PairColumns { far: (pairs.far.0, pairs.far.1 * 2.0), ..pairs }, &mut wrong);
        assert_ne!(bits(&wrong), bits(&plain), "no block of eight took the shortcut");
        // Five robots far apart: each robot's one block is masked, and takes the shortcut.
        let few: Vec<Vector2<f32>> = (0..5).map(|k| Vector2::new(k as f32 * 200.0, 0.0)).collect();
        let (coords, stride) = columns(&few);
        let few = PairColumns { positions: &few, coords: &coords, stride, ..pairs };
        let (mut shortcut, mut curve_only) = (vec![0.0; 2 * stride], vec![0.0; 2 * stride]);
        portable(&few, &mut shortcut);
        portable(&PairColumns { far: (f32::INFINITY, 0.0), ..few }, &mut curve_only);
        assert_eq!(bits(&shortcut), bits(&curve_only));
        let mut wrong = vec![0.0; 2 * stride];
        portable(&PairColumns { far: (few.far.0, few.far.1 * 2.0), ..few }, &mut wrong);
        assert_ne!(bits(&wrong), bits(&shortcut), "no masked block took the shortcut");
    }
}
