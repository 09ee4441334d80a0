//! [`Noise`]: robots that are not ideal. What a swarm perceives of the other swarms and what
//! a robot's actuator delivers carry Gaussian errors, drawn from the scene's seed with a
//! counter-based generator keyed by the step and the entities involved, so a run is the same
//! for the same seed whatever the thread count or the order the draws are made in.

use crate::dim::Vect;
use bevy::prelude::*;
use serde::{Deserialize, Serialize};

/// Gaussian errors on what robots perceive and do (every σ 0 by default: ideal robots, the
/// same bits as without the resource). A scene's `noise: (..)` sets it, with the scene's
/// `seed`; `start` is a scene's alone (it jitters the spawn positions).
#[derive(Resource, Reflect, Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[reflect(Resource, Default)]
pub struct Noise {
    /// σ of each robot's perceived position (units): a swarm perceives another swarm's
    /// centroid off by `σ / √n` on each axis, `n` that swarm's robots (the mean of `n`
    /// robots' perceived positions), redrawn every step for every pair of swarms.
    pub position: f32,
    /// σ of each robot's perceived velocity (units/s): the perceived mean velocity is off by
    /// `σ / √n` on each axis.
    pub velocity: f32,
    /// σ of what a robot's actuator delivers (units/s on each axis of the commanded
    /// velocity), redrawn every control step for every robot.
    pub actuation: f32,
    /// The seed of every draw (a scene's `seed`).
    pub seed: u64,
}

/// The draws' streams, so the perception and the actuator never share a draw.
#[derive(Clone, Copy)]
pub(crate) enum Stream {
    Position = 1,
    Velocity = 2,
    Actuation = 3,
}

impl Noise {
    /// Whether a swarm perceives the others with errors.
    pub fn perceives(&self) -> bool {
        self.position > 0.0 || self.velocity > 0.0
    }

    /// A standard normal draw on each axis for `stream` at `step`, keyed by two entities (`b`
    /// may be `a`): the same for the same arguments, whatever else was drawn. The first two
    /// axes are one Box–Muller pair; in 3-D the third is the first of a second pair, from the
    /// key mixed once more.
    pub(crate) fn normal(&self, stream: Stream, step: u64, a: Entity, b: Entity) -> Vect {
        let mut key = self.seed ^ (stream as u64).wrapping_mul(0xa076_1d64_78bd_642f);
        for word in [step, a.to_bits(), b.to_bits()] {
            key = splitmix(key ^ word);
        }
        let (x, y) = box_muller(key);
        #[cfg(not(feature = "dim3"))]
        return Vect::new(x, y);
        #[cfg(feature = "dim3")]
        return Vect::new(x, y, box_muller(splitmix(key ^ 0x2545_f491_4f6c_dd1d)).0);
    }
}

/// Box–Muller on two uniforms in (0, 1] drawn from `key`: a standard normal pair.
fn box_muller(key: u64) -> (f32, f32) {
    let u1 = ((splitmix(key) >> 11) as f64 + 1.0) / (1u64 << 53) as f64;
    let u2 = (splitmix(key ^ 0x5851_f42d_4c95_7f2d) >> 11) as f64 / (1u64 << 53) as f64;
    let r = (-2.0 * u1.ln()).sqrt();
    let angle = std::f64::consts::TAU * u2;
    ((r * angle.cos()) as f32, (r * angle.sin()) as f32)
}

/// SplitMix64's finaliser.
fn splitmix(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

#[cfg(all(test, not(feature = "dim3")))]
mod tests {
    use super::*;

    #[test]
    fn draws_are_keyed_and_standard_normal() {
        let noise = Noise { seed: 7, ..default() };
        let (a, b) = (Entity::from_raw_u32(3).unwrap(), Entity::from_raw_u32(9).unwrap());
        let d = noise.normal(Stream::Position, 5, a, b);
        assert_eq!(d, noise.normal(Stream::Position, 5, a, b), "the same key, the same draw");
        for other in [
            noise.normal(Stream::Velocity, 5, a, b),
            noise.normal(Stream::Position, 6, a, b),
            noise.normal(Stream::Position, 5, b, a),
            Noise { seed: 8, ..noise }.normal(Stream::Position, 5, a, b),
        ] {
            assert_ne!(d, other);
        }
        // Mean 0 and variance 1 on each axis, over many keys.
        let n = 20_000;
        let draws: Vec<Vect> = (0..n).map(|s| noise.normal(Stream::Actuation, s, a, a)).collect();
        let mean = draws.iter().sum::<Vect>() / n as f32;
        let var = draws.iter().map(|d| (*d - mean) * (*d - mean)).sum::<Vect>() / n as f32;
        assert!(mean.abs().max_element() < 0.03, "{mean}");
        assert!((var - Vect::ONE).abs().max_element() < 0.04, "{var}");
    }
}
