//! Fuzzy sets and single-input single-output (SISO) fuzzy systems (paper §2.2).
//!
//! All three of the paper's controllers are SISO systems whose rules are
//! "if `u` is `B^k` then the output is `a^k`", with constant consequents `a^k`
//! (Takagi–Sugeno; for the Mamdani systems of eq. 9 and 15 `a^k` is the centroid of
//! the output set) and weighted-average defuzzification (eq. 6, 9, 15):
//!
//! ```text
//! f(u) = Σ a^k μ_k(u) / Σ μ_k(u)
//! ```
//!
//! Two evaluators give that value:
//!
//! - [`FuzzySystem`], the general reference: any triangular, trapezoidal or shoulder input
//!   sets, with a defined [`FuzzySystem::no_fire`] value where no set fires;
//! - [`Peaks`], the fast path for partitions of triangles that peak at strictly increasing
//!   `u^k` and reach zero at their neighbours' peaks, with shoulders outside `[u^1, u^m]`.
//!   On such a partition at most two sets fire and their memberships sum to one, so eq. 6
//!   is exactly the paper's "segment linearization" (piecewise-linear interpolation between
//!   `(u^k, a^k)`), which [`Peaks::eval`] computes with one segment lookup.
//!
//! A property test shows the two agree on every `Peaks` partition.
//!
//! This module knows nothing of Bevy.
//!
//! # Example
//!
//! ```
//! use bevy_fuzzy_swarm::fuzzy::{FuzzySpec, Peaks};
//!
//! // The reference partition of `docs/MODEL.md` §3.
//! let f = FuzzySpec::Uniform { sets: 5, input: (-100.0, 100.0), output: (-20.0, 20.0) }
//!     .build()
//!     .unwrap();
//! assert_eq!(f.eval(-75.0), -15.0);
//! assert!((f.eval(33.0) - 6.6).abs() < 1e-5);
//! assert_eq!(f.eval(130.0), 20.0);
//! ```

mod error;
mod fis;
mod fll;
mod imported;
mod membership;
mod peaks;
mod system;

pub use error::FuzzyError;
pub use imported::{
    Aggregation, Compiled, DEFAULT_RESOLUTION, Defuzzifier, Implication, ImportError,
    ImportedSystem, Kind, Rule, Shape, Term, Variable,
};
pub use membership::Membership;
pub use peaks::{FuzzySpec, LOOKUP_PEAKS, Peaks, RAMPS, RampLanes, Ramps};
pub use system::{FuzzyRule, FuzzySystem};

#[cfg(test)]
mod tests;
