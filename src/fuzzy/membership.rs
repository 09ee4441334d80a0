use super::FuzzyError;

/// A fuzzy set's membership function `μ(u) ∈ [0, 1]` over a scalar input.
///
/// Breakpoints are listed left to right. A zero-width ramp (for example a triangle whose
/// `left` equals its `peak`) is a vertical edge: the set is fully on from that point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Membership {
    /// Rises from 0 at `left` to 1 at `peak`, falls back to 0 at `right`.
    Triangle {
        /// Where the set starts to fire.
        left: f32,
        /// Where it fires fully.
        peak: f32,
        /// Where it stops firing.
        right: f32,
    },
    /// Rises from 0 at `left` to 1 at `left_top`, stays at 1 until `right_top`, falls to 0
    /// at `right`.
    Trapezoid {
        /// Where the set starts to fire.
        left: f32,
        /// Start of the plateau.
        left_top: f32,
        /// End of the plateau.
        right_top: f32,
        /// Where it stops firing.
        right: f32,
    },
    /// Saturating on the left: 1 for every `u ≤ top_end`, falling to 0 at `right`.
    LeftShoulder {
        /// End of the plateau.
        top_end: f32,
        /// Where it stops firing.
        right: f32,
    },
    /// Saturating on the right: 0 at `left`, rising to 1 at `top_start` and 1 beyond.
    RightShoulder {
        /// Where the set starts to fire.
        left: f32,
        /// Start of the plateau.
        top_start: f32,
    },
}

/// Degree to which `u` lies on a ramp rising from `lo` (0) to `hi` (1); a zero-width ramp
/// is a step at `hi`.
#[inline]
fn rising(u: f32, lo: f32, hi: f32) -> f32 {
    if u >= hi {
        1.0
    } else if u <= lo {
        0.0
    } else {
        (u - lo) / (hi - lo)
    }
}

/// Degree to which `u` lies on a ramp falling from `lo` (1) to `hi` (0).
#[inline]
fn falling(u: f32, lo: f32, hi: f32) -> f32 {
    if u <= lo {
        1.0
    } else if u >= hi {
        0.0
    } else {
        (hi - u) / (hi - lo)
    }
}

impl Membership {
    /// The membership degree `μ(u)`. A NaN input belongs to no set (0).
    pub fn degree(&self, u: f32) -> f32 {
        if u.is_nan() {
            return 0.0;
        }
        match *self {
            Membership::Triangle { left, peak, right } => {
                if u <= peak {
                    if left == peak { f32::from(u == peak) } else { rising(u, left, peak) }
                } else {
                    falling(u, peak, right)
                }
            }
            Membership::Trapezoid { left, left_top, right_top, right } => {
                if u < left_top {
                    rising(u, left, left_top)
                } else if u <= right_top {
                    1.0
                } else {
                    falling(u, right_top, right)
                }
            }
            Membership::LeftShoulder { top_end, right } => falling(u, top_end, right),
            Membership::RightShoulder { left, top_start } => rising(u, left, top_start),
        }
    }

    /// The breakpoints, left to right.
    pub fn breakpoints(&self) -> Vec<f32> {
        match *self {
            Membership::Triangle { left, peak, right } => vec![left, peak, right],
            Membership::Trapezoid { left, left_top, right_top, right } => {
                vec![left, left_top, right_top, right]
            }
            Membership::LeftShoulder { top_end, right } => vec![top_end, right],
            Membership::RightShoulder { left, top_start } => vec![left, top_start],
        }
    }

    /// The input where the set fires fully (the centre of its plateau for trapezoids and
    /// the plateau's inner end for shoulders).
    pub fn peak(&self) -> f32 {
        match *self {
            Membership::Triangle { peak, .. } => peak,
            Membership::Trapezoid { left_top, right_top, .. } => 0.5 * (left_top + right_top),
            Membership::LeftShoulder { top_end, .. } => top_end,
            Membership::RightShoulder { top_start, .. } => top_start,
        }
    }

    /// Checks the breakpoints are finite, in order, and span a non-empty interval.
    pub fn validate(&self, index: usize) -> Result<(), FuzzyError> {
        let points = self.breakpoints();
        if let Some(&value) = points.iter().find(|v| !v.is_finite()) {
            return Err(FuzzyError::NonFinite { what: "breakpoint of set", index, value });
        }
        if points.windows(2).any(|w| w[0] > w[1]) {
            return Err(FuzzyError::DegenerateSet {
                index,
                reason: "its breakpoints are not in increasing order",
            });
        }
        if points.first() == points.last() {
            return Err(FuzzyError::DegenerateSet { index, reason: "it has zero width" });
        }
        Ok(())
    }
}
