use thiserror::Error;

/// Why a fuzzy system could not be built. Every constructor validates its input and returns
/// one of these instead of panicking.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum FuzzyError {
    /// A system needs at least two sets to define a transfer curve.
    #[error("a fuzzy system needs at least 2 sets, got {count}")]
    TooFewSets {
        /// How many sets were given.
        count: usize,
    },
    /// The input peaks must be strictly increasing.
    #[error("input peaks must be strictly increasing: peak {index} ({value}) is not above peak {} ({previous})", .index - 1)]
    NotIncreasing {
        /// Index of the offending peak.
        index: usize,
        /// The peak before it.
        previous: f32,
        /// The offending peak.
        value: f32,
    },
    /// Input peaks and output consequents must pair up one to one.
    #[error(
        "input has {input} peaks but output has {output} values; they must have the same length"
    )]
    LengthMismatch {
        /// Number of input peaks.
        input: usize,
        /// Number of output consequents.
        output: usize,
    },
    /// A number was NaN or infinite.
    #[error("{what} {index} is not a finite number ({value})")]
    NonFinite {
        /// Which list the number is in (`"input"`, `"output"`, …).
        what: &'static str,
        /// Its index in that list.
        index: usize,
        /// The value itself.
        value: f32,
    },
    /// A system read from a `.fis` or `.fll` file could not be read (the message names the
    /// file, the line and what is wrong or unsupported).
    #[error("{message}")]
    Import {
        /// What went wrong, with the file and line.
        message: String,
    },
    /// A membership function whose breakpoints are out of order or of zero width.
    #[error("set {index} is degenerate: {reason}")]
    DegenerateSet {
        /// Index of the set.
        index: usize,
        /// A plain sentence saying what is wrong.
        reason: &'static str,
    },
    /// A `Uniform` range whose low end is not below its high end.
    #[error("{what} range ({lo}, {hi}) is empty: the first value must be below the second")]
    EmptyRange {
        /// `"input"` or `"output"`.
        what: &'static str,
        /// Low end.
        lo: f32,
        /// High end.
        hi: f32,
    },
}
