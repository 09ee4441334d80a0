use super::{FuzzyError, Membership};

/// One rule of a SISO system: "if `u` is `input` then the output is `output`".
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FuzzyRule {
    /// The input set `B^k`.
    pub input: Membership,
    /// The constant consequent `a^k` (for a Mamdani system, the centroid of `A^k`).
    pub output: f32,
}

/// The general SISO fuzzy system: arbitrary input sets, constant consequents, and
/// weighted-average defuzzification (paper eq. 6, 9, 15).
///
/// This is the reference evaluator; scenes use the fast [`Peaks`](super::Peaks) form, which a
/// property test shows equal to this one on every Peaks partition.
#[derive(Debug, Clone, PartialEq)]
pub struct FuzzySystem {
    rules: Vec<FuzzyRule>,
    no_fire: f32,
}

impl FuzzySystem {
    /// Builds a system from at least two rules. `no_fire` is the output where no set fires
    /// (`Σ μ = 0`, which happens only with gaps between the sets); `0.0` means "no force".
    pub fn new(rules: Vec<FuzzyRule>, no_fire: f32) -> Result<Self, FuzzyError> {
        if rules.len() < 2 {
            return Err(FuzzyError::TooFewSets { count: rules.len() });
        }
        for (index, rule) in rules.iter().enumerate() {
            rule.input.validate(index)?;
            if !rule.output.is_finite() {
                return Err(FuzzyError::NonFinite { what: "output", index, value: rule.output });
            }
        }
        if !no_fire.is_finite() {
            return Err(FuzzyError::NonFinite { what: "no-fire value", index: 0, value: no_fire });
        }
        Ok(Self { rules, no_fire })
    }

    /// The rules, in order.
    pub fn rules(&self) -> &[FuzzyRule] {
        &self.rules
    }

    /// The output where no set fires.
    pub fn no_fire(&self) -> f32 {
        self.no_fire
    }

    /// `f(u) = Σ a^k μ_k(u) / Σ μ_k(u)` (eq. 6), or [`no_fire`](Self::no_fire) where no set
    /// fires (including a NaN input).
    pub fn eval(&self, u: f32) -> f32 {
        let (num, den) = self.rules.iter().fold((0.0f32, 0.0f32), |(num, den), rule| {
            let mu = rule.input.degree(u);
            (num + mu * rule.output, den + mu)
        });
        if den > 0.0 { num / den } else { self.no_fire }
    }
}
