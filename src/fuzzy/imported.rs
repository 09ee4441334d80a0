//! Single-input single-output systems read from MATLAB `.fis` and fuzzylite `.fll` files:
//! evaluated as fuzzylite evaluates them, compiled once to a [`Peaks`] table for the per-step
//! force, and written back in either format.
//!
//! # Evaluation (fuzzylite's)
//!
//! A rule's activation is its weight times its antecedent's degree (`1 − μ` for `not`). With
//! one input the conjunction and disjunction never combine two degrees; they are read and
//! kept. **Mamdani**: each rule's output set is cut (`min`) or scaled (`prod`) by its
//! activation, the sets are aggregated (`max`, `sum`, `probor`), and the aggregate is
//! defuzzified over the output range by the midpoint rule at the system's resolution
//! (fuzzylite's default 1,000 samples; `.fll` files say theirs): `centroid`, `bisector`,
//! `mom` (mean of the samples at the maximum), `som`, `lom`. **Sugeno**: `wtaver`
//! (`Σ w z / Σ w`) or `wtsum` (`Σ w z`), `z` a `constant` or a `linear` `a·x + b`. Inputs are
//! not clamped to the input range (fuzzylite's `lock-range: false`).
//!
//! **No rule fires** (every activation 0): the output is the `.fll` file's `default:` when it
//! is a number, and otherwise 0 — no force — where fuzzylite gives NaN and MATLAB the middle of
//! the output range.
//!
//! # The compiled table
//!
//! [`ImportedSystem::compile`] samples the system over its input range widened by one
//! range-width on either side (beyond that the value is held) into a [`Peaks`] table: 256
//! even cells, each halved until the straight line between its ends is within 10⁻⁴ of the
//! output's span ([`COMPILE_TOLERANCE`]) of the exact evaluation at a quarter, half and three
//! quarters of it ([`Compiled::max_error`] is the largest such difference), or until it is
//! 2⁻²⁰ of the domain wide ([`NARROWEST_CELL`]): there the curve jumps (a maximum
//! defuzzifier switching sets, the edge where no rule fires any more), the table ramps across
//! that one narrow cell, and [`Compiled::jumps`] lists where. The bisector and the maxima
//! pick one of the output's samples, so their exact curve is a staircase of steps of the
//! output range / resolution ([`Compiled::step`]). Between its check points the table is
//! within `tolerance + step` of the system, and a kink inside a cell (a triangle's peak) can
//! add up to a quarter of the tolerance (both tested at points that are not check points).
//! Evaluating the table is a bucket lookup (four even buckets a cell, each knowing its
//! segment) and one multiply-add.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::{FuzzyError, Peaks};

/// A membership function (MATLAB's name, fuzzylite's term).
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// `trimf [a b c]`, `Triangle a b c`.
    Triangle(f64, f64, f64),
    /// `trapmf [a b c d]`, `Trapezoid a b c d`.
    Trapezoid(f64, f64, f64, f64),
    /// `gaussmf [σ c]`, `Gaussian c σ`: `exp(−(x − c)² / 2σ²)`.
    Gaussian {
        /// `c`.
        mean: f64,
        /// `σ`.
        sd: f64,
    },
    /// `gauss2mf [σ1 c1 σ2 c2]`, `GaussianProduct c1 σ1 c2 σ2`: the left Gaussian below `c1`,
    /// the right above `c2`, their product (1 between).
    Gaussian2 {
        /// `c1`.
        mean_a: f64,
        /// `σ1`.
        sd_a: f64,
        /// `c2`.
        mean_b: f64,
        /// `σ2`.
        sd_b: f64,
    },
    /// `gbellmf [a b c]`, `Bell c a b`: `1 / (1 + |(x − c)/a|^(2b))`.
    Bell {
        /// `c`.
        center: f64,
        /// `a`.
        width: f64,
        /// `b`.
        slope: f64,
    },
    /// `sigmf [a c]`, `Sigmoid c a`: `1 / (1 + exp(−a (x − c)))`.
    Sigmoid {
        /// `c`.
        inflection: f64,
        /// `a`.
        slope: f64,
    },
    /// A Sugeno output `z = v`.
    Constant(f64),
    /// A Sugeno output `z = a·x + b`.
    Linear(f64, f64),
}

impl Shape {
    /// The degree of `x` (fuzzylite's formulas, NaN where fuzzylite's is).
    pub fn membership(&self, x: f64) -> f64 {
        match *self {
            Shape::Triangle(a, b, c) => {
                if x < a || x > c {
                    0.0
                } else if x == b
                    || (a == f64::NEG_INFINITY && x < b)
                    || (c == f64::INFINITY && x > b)
                {
                    1.0
                } else if x < b {
                    (x - a) / (b - a)
                } else {
                    (c - x) / (c - b)
                }
            }
            Shape::Trapezoid(a, b, c, d) => {
                if x < a || x > d {
                    0.0
                } else if (b <= x && x <= c)
                    || (a == f64::NEG_INFINITY && x < b)
                    || (d == f64::INFINITY && x > c)
                {
                    1.0
                } else if x < b {
                    (x - a) / (b - a)
                } else {
                    (d - x) / (d - c)
                }
            }
            Shape::Gaussian { mean, sd } => (-(x - mean).powi(2) / (2.0 * sd * sd)).exp(),
            Shape::Gaussian2 { mean_a, sd_a, mean_b, sd_b } => {
                let a = if x < mean_a {
                    (-(x - mean_a).powi(2) / (2.0 * sd_a * sd_a)).exp()
                } else {
                    1.0
                };
                let b = if x > mean_b {
                    (-(x - mean_b).powi(2) / (2.0 * sd_b * sd_b)).exp()
                } else {
                    1.0
                };
                a * b
            }
            Shape::Bell { center, width, slope } => {
                1.0 / (1.0 + ((x - center) / width).abs().powf(2.0 * slope))
            }
            Shape::Sigmoid { inflection, slope } => 1.0 / (1.0 + (-slope * (x - inflection)).exp()),
            Shape::Constant(v) => v,
            Shape::Linear(a, b) => a * x + b,
        }
    }

    /// Whether this is a Sugeno output (`constant`, `linear`) rather than a set.
    pub fn is_sugeno_output(&self) -> bool {
        matches!(self, Shape::Constant(_) | Shape::Linear(..))
    }

    /// The parameters, in MATLAB's order.
    pub fn fis_params(&self) -> (&'static str, Vec<f64>) {
        match *self {
            Shape::Triangle(a, b, c) => ("trimf", vec![a, b, c]),
            Shape::Trapezoid(a, b, c, d) => ("trapmf", vec![a, b, c, d]),
            Shape::Gaussian { mean, sd } => ("gaussmf", vec![sd, mean]),
            Shape::Gaussian2 { mean_a, sd_a, mean_b, sd_b } => {
                ("gauss2mf", vec![sd_a, mean_a, sd_b, mean_b])
            }
            Shape::Bell { center, width, slope } => ("gbellmf", vec![width, slope, center]),
            Shape::Sigmoid { inflection, slope } => ("sigmf", vec![slope, inflection]),
            Shape::Constant(v) => ("constant", vec![v]),
            Shape::Linear(a, b) => ("linear", vec![a, b]),
        }
    }

    /// The parameters, in fuzzylite's order.
    pub fn fll_params(&self) -> (&'static str, Vec<f64>) {
        match *self {
            Shape::Triangle(a, b, c) => ("Triangle", vec![a, b, c]),
            Shape::Trapezoid(a, b, c, d) => ("Trapezoid", vec![a, b, c, d]),
            Shape::Gaussian { mean, sd } => ("Gaussian", vec![mean, sd]),
            Shape::Gaussian2 { mean_a, sd_a, mean_b, sd_b } => {
                ("GaussianProduct", vec![mean_a, sd_a, mean_b, sd_b])
            }
            Shape::Bell { center, width, slope } => ("Bell", vec![center, width, slope]),
            Shape::Sigmoid { inflection, slope } => ("Sigmoid", vec![inflection, slope]),
            Shape::Constant(v) => ("Constant", vec![v]),
            Shape::Linear(a, b) => ("Linear", vec![a, b]),
        }
    }
}

/// A named membership function.
#[derive(Debug, Clone, PartialEq)]
pub struct Term {
    /// Its name.
    pub name: String,
    /// Its shape.
    pub shape: Shape,
}

/// The input or the output.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    /// Its name.
    pub name: String,
    /// Its range.
    pub range: (f64, f64),
    /// Its terms.
    pub terms: Vec<Term>,
}

/// One rule: `if input is [not] TERM then output is TERM with WEIGHT`.
#[derive(Debug, Clone, PartialEq)]
pub struct Rule {
    /// The input term (index into the input's terms); `None`: any (MATLAB's 0).
    pub input: Option<usize>,
    /// `not`.
    pub negated: bool,
    /// The output term (index into the output's terms).
    pub output: usize,
    /// The rule's weight.
    pub weight: f64,
}

/// Mamdani or Sugeno.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// Output sets, implication, aggregation, defuzzification.
    Mamdani,
    /// Constant or linear outputs, weighted average or sum.
    Sugeno,
}

/// How a Mamdani rule's activation shapes its output set.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Implication {
    /// Cut at the activation (`min`, fuzzylite's `Minimum`).
    Min,
    /// Scaled by it (`prod`, `AlgebraicProduct`).
    Prod,
}

/// How the rules' output sets combine.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Aggregation {
    /// `max`, `Maximum`.
    Max,
    /// `sum`, `UnboundedSum`.
    Sum,
    /// `probor`, `AlgebraicSum`: `a + b − ab`.
    Probor,
}

/// How the output becomes a number.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Defuzzifier {
    /// `centroid`, `Centroid`.
    Centroid,
    /// `bisector`, `Bisector`.
    Bisector,
    /// `mom`, `MeanOfMaximum`.
    MeanOfMaximum,
    /// `som`, `SmallestOfMaximum`.
    SmallestOfMaximum,
    /// `lom`, `LargestOfMaximum`.
    LargestOfMaximum,
    /// `wtaver`, `WeightedAverage` (Sugeno).
    WeightedAverage,
    /// `wtsum`, `WeightedSum` (Sugeno).
    WeightedSum,
}

/// A single-input single-output system as a `.fis` or `.fll` file defines it.
#[derive(Debug, Clone, PartialEq)]
pub struct ImportedSystem {
    /// Its name.
    pub name: String,
    /// Mamdani or Sugeno.
    pub kind: Kind,
    /// The input.
    pub input: Variable,
    /// The output.
    pub output: Variable,
    /// The rules.
    pub rules: Vec<Rule>,
    /// The conjunction's name as the file gave it (unused with one input).
    pub and_method: String,
    /// The disjunction's name as the file gave it (unused with one input).
    pub or_method: String,
    /// Mamdani implication.
    pub implication: Implication,
    /// Mamdani aggregation.
    pub aggregation: Aggregation,
    /// The defuzzifier.
    pub defuzzifier: Defuzzifier,
    /// Samples of the output range a Mamdani defuzzifier integrates over.
    pub resolution: usize,
    /// The output where no rule fires, when the file gives one.
    pub default: Option<f64>,
}

/// Where an import went wrong: the file, the line (where known) and what.
#[derive(Debug, Clone, PartialEq)]
pub struct ImportError {
    /// The file.
    pub file: PathBuf,
    /// 1-based line.
    pub line: Option<usize>,
    /// What is wrong or unsupported.
    pub message: String,
}

impl std::fmt::Display for ImportError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.line {
            Some(line) => write!(f, "{}: line {line}: {}", self.file.display(), self.message),
            None => write!(f, "{}: {}", self.file.display(), self.message),
        }
    }
}

impl std::error::Error for ImportError {}

/// fuzzylite's default resolution of its integral defuzzifiers.
pub const DEFAULT_RESOLUTION: usize = 1000;

/// A compiled system: the table and what was measured of it against the exact evaluation.
#[derive(Debug, Clone)]
pub struct Compiled {
    /// The table, evaluated by [`Peaks::eval`] (a bucket lookup and one multiply-add).
    pub peaks: Peaks,
    /// The largest `|table − exact|` measured in the cells that met the tolerance.
    pub max_error: f64,
    /// The tolerance each cell was refined to (10⁻⁴ of the output's span).
    pub tolerance: f64,
    /// Where the curve jumps: cells refined down to the narrowest width (2⁻²⁰ of the domain)
    /// without meeting the tolerance; the table ramps across them. Each is a cell's middle,
    /// in order; cells within two narrowest widths of each other are listed once.
    pub jumps: Vec<f64>,
    /// The height of the steps a sampled defuzzifier makes (bisector and the maxima pick one
    /// of `resolution` samples: the output range / resolution; 0 for the centroid and
    /// Sugeno). Between its check points the table is within `tolerance + step` of the
    /// system, away from the jumps.
    pub step: f64,
}

/// A compiled cell is refined until it is within this share of the output's span.
pub const COMPILE_TOLERANCE: f64 = 1e-4;

/// The narrowest cell, as a share of the compiled domain (three input ranges wide).
pub const NARROWEST_CELL: f64 = 1.0 / 1_048_576.0;

impl ImportedSystem {
    /// Reads a `.fis` or `.fll` file (by its extension).
    pub fn load(path: impl AsRef<Path>) -> Result<ImportedSystem, ImportError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| ImportError {
            file: path.to_path_buf(),
            line: None,
            message: format!("cannot read the file: {e}"),
        })?;
        Self::parse(&text, path)
    }

    /// Parses `.fis` or `.fll` text; `file`'s extension says which, and names it in errors.
    pub fn parse(text: &str, file: impl AsRef<Path>) -> Result<ImportedSystem, ImportError> {
        let file = file.as_ref();
        match file.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
            Some("fis") => super::fis::parse(text, file),
            Some("fll") => super::fll::parse(text, file),
            _ => Err(ImportError {
                file: file.to_path_buf(),
                line: None,
                message: "a fuzzy system file ends in .fis (MATLAB) or .fll (fuzzylite)".into(),
            }),
        }
    }

    /// The activation of each rule at `x`.
    fn activations(&self, x: f64) -> impl Iterator<Item = (f64, &Term)> + '_ {
        self.rules.iter().map(move |r| {
            let degree = match r.input {
                Some(k) => self.input.terms[k].shape.membership(x),
                None => 1.0,
            };
            let degree = if r.negated { 1.0 - degree } else { degree };
            (r.weight * degree, &self.output.terms[r.output])
        })
    }

    /// The output at `x`, exactly as the module docs say.
    pub fn eval(&self, x: f64) -> f64 {
        let v = match self.kind {
            Kind::Sugeno => self.eval_sugeno(x),
            Kind::Mamdani => self.eval_mamdani(x),
        };
        if v.is_finite() { v } else { self.default.unwrap_or(0.0) }
    }

    fn eval_sugeno(&self, x: f64) -> f64 {
        let (mut sum_w, mut sum_wz) = (0.0, 0.0);
        for (w, term) in self.activations(x) {
            if w > 0.0 {
                sum_w += w;
                sum_wz += w * term.shape.membership(x);
            }
        }
        match self.defuzzifier {
            Defuzzifier::WeightedSum if sum_w > 0.0 => sum_wz,
            _ if sum_w > 0.0 => sum_wz / sum_w,
            _ => f64::NAN,
        }
    }

    fn eval_mamdani(&self, x: f64) -> f64 {
        let fired: Vec<(f64, &Term)> = self.activations(x).filter(|(w, _)| *w > 0.0).collect();
        if fired.is_empty() {
            return f64::NAN;
        }
        let (lo, hi) = self.output.range;
        let n = self.resolution.max(1);
        let dx = (hi - lo) / n as f64;
        let aggregate = |y: f64| -> f64 {
            let mut acc = 0.0;
            for &(w, term) in &fired {
                let m = term.shape.membership(y);
                let m = match self.implication {
                    Implication::Min => m.min(w),
                    Implication::Prod => m * w,
                };
                acc = match self.aggregation {
                    Aggregation::Max => f64::max(acc, m),
                    Aggregation::Sum => acc + m,
                    Aggregation::Probor => acc + m - acc * m,
                };
            }
            acc
        };
        let samples: Vec<(f64, f64)> =
            (0..n).map(|i| lo + (i as f64 + 0.5) * dx).map(|y| (y, aggregate(y))).collect();
        match self.defuzzifier {
            Defuzzifier::Centroid | Defuzzifier::WeightedAverage | Defuzzifier::WeightedSum => {
                let area: f64 = samples.iter().map(|s| s.1).sum();
                samples.iter().map(|s| s.0 * s.1).sum::<f64>() / area
            }
            Defuzzifier::Bisector => {
                let total: f64 = samples.iter().map(|s| s.1).sum();
                let mut cumulative = 0.0;
                let distances: Vec<f64> = samples
                    .iter()
                    .map(|s| {
                        cumulative += s.1;
                        (cumulative / total - 0.5).abs()
                    })
                    .collect();
                let best = distances.iter().copied().fold(f64::INFINITY, f64::min);
                mean(samples.iter().zip(&distances).filter(|(_, d)| **d == best).map(|(s, _)| s.0))
            }
            maximum => {
                let top = samples.iter().map(|s| s.1).fold(0.0, f64::max);
                let at_top = samples.iter().filter(|s| s.1 > 0.0 && s.1 == top).map(|s| s.0);
                match maximum {
                    Defuzzifier::SmallestOfMaximum => {
                        at_top.fold(f64::NAN, |a, b| if a.is_nan() { b } else { a.min(b) })
                    }
                    Defuzzifier::LargestOfMaximum => {
                        at_top.fold(f64::NAN, |a, b| if a.is_nan() { b } else { a.max(b) })
                    }
                    _ => mean(at_top),
                }
            }
        }
    }

    /// The output range of the compiled curve's values (for error bounds).
    fn value_scale(&self) -> f64 {
        match self.kind {
            Kind::Mamdani => self.output.range.1 - self.output.range.0,
            Kind::Sugeno => {
                let (lo, hi) = self.input.range;
                let w = hi - lo;
                let values = (0..=64).map(|k| self.eval(lo - w + 3.0 * w * k as f64 / 64.0));
                let (a, b) = values
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
                (b - a).max(self.output.range.1 - self.output.range.0).max(1e-9)
            }
        }
    }

    /// Compiles the system to a table (module docs).
    pub fn compile(&self) -> Result<Compiled, FuzzyError> {
        let (lo, hi) = self.input.range;
        let w = hi - lo;
        let (start, end) = (lo - w, hi + w);
        let tolerance = COMPILE_TOLERANCE * self.value_scale();
        let narrowest = (end - start) * NARROWEST_CELL;
        let mut points = Vec::new();
        let mut max_error: f64 = 0.0;
        let mut jumps = Vec::new();
        let cells = 256;
        let h = (end - start) / cells as f64;
        // Each grid point is evaluated once, as the right end of one cell and the left of the
        // next.
        let mut left = (start, self.eval(start));
        for k in 1..=cells {
            let b = start + h * k as f64;
            let right = (b, self.eval(b));
            self.refine(left, right, tolerance, narrowest, &mut points, &mut max_error, &mut jumps);
            left = right;
        }
        points.push((end, self.eval(end)));
        let input = points.iter().map(|p| p.0 as f32).collect();
        let output = points.iter().map(|p| p.1 as f32).collect();
        let peaks = Peaks::new(input, output)?;
        jumps.dedup_by(|a, b| (*a - *b).abs() <= 2.0 * narrowest);
        let step = match (self.kind, self.defuzzifier) {
            (Kind::Sugeno, _) | (_, Defuzzifier::Centroid) => 0.0,
            _ => (self.output.range.1 - self.output.range.0) / self.resolution.max(1) as f64,
        };
        Ok(Compiled { peaks, max_error, tolerance, jumps, step })
    }

    /// Pushes the table's points from `a` up to (not including) `b`, halving the cell until
    /// the straight line between its ends is within `tolerance` of the system at a quarter,
    /// half and three quarters of it, or it is `narrowest` wide (a jump).
    #[allow(clippy::too_many_arguments)]
    fn refine(
        &self,
        (a, fa): (f64, f64),
        (b, fb): (f64, f64),
        tolerance: f64,
        narrowest: f64,
        points: &mut Vec<(f64, f64)>,
        max_error: &mut f64,
        jumps: &mut Vec<f64>,
    ) {
        let error = [0.25, 0.5, 0.75]
            .into_iter()
            .map(|t| (self.eval(a + t * (b - a)) - (fa + t * (fb - fa))).abs())
            .fold(0.0, f64::max);
        if error <= tolerance {
            *max_error = max_error.max(error);
            points.push((a, fa));
        } else if b - a <= narrowest {
            jumps.push((a + b) / 2.0);
            points.push((a, fa));
        } else {
            let m = (a + b) / 2.0;
            let fm = self.eval(m);
            self.refine((a, fa), (m, fm), tolerance, narrowest, points, max_error, jumps);
            self.refine((m, fm), (b, fb), tolerance, narrowest, points, max_error, jumps);
        }
    }

    /// A built-in partition as the Sugeno system it is: a triangle peaking at each `u^k`
    /// (shoulders at the ends, as trapezoids reaching past the range), constant outputs
    /// `a^k`, weighted average.
    pub fn from_peaks(peaks: &Peaks, name: &str) -> ImportedSystem {
        let (u, a) = (peaks.input(), peaks.output());
        let m = u.len();
        let (lo, hi) = (f64::from(u[0]), f64::from(u[m - 1]));
        let pad = hi - lo;
        let terms = (0..m)
            .map(|k| {
                // A `Peaks` has at least two peaks: the first and last are distinct.
                let p = f64::from(u[k]);
                let shape = if k == 0 {
                    Shape::Trapezoid(lo - 2.0 * pad, lo - pad, p, f64::from(u[1]))
                } else if k + 1 == m {
                    Shape::Trapezoid(f64::from(u[k - 1]), p, hi + pad, hi + 2.0 * pad)
                } else {
                    Shape::Triangle(f64::from(u[k - 1]), p, f64::from(u[k + 1]))
                };
                Term { name: format!("set{}", k + 1), shape }
            })
            .collect();
        let outputs: Vec<Term> = (0..m)
            .map(|k| Term {
                name: format!("out{}", k + 1),
                shape: Shape::Constant(f64::from(a[k])),
            })
            .collect();
        let (out_lo, out_hi) = peaks.range();
        ImportedSystem {
            name: name.to_string(),
            kind: Kind::Sugeno,
            input: Variable { name: "u".into(), range: (lo - pad, hi + pad), terms },
            output: Variable {
                name: "f".into(),
                range: (f64::from(out_lo), f64::from(out_hi).max(f64::from(out_lo) + 1e-6)),
                terms: outputs,
            },
            rules: (0..m)
                .map(|k| Rule { input: Some(k), negated: false, output: k, weight: 1.0 })
                .collect(),
            and_method: "min".into(),
            or_method: "max".into(),
            implication: Implication::Min,
            aggregation: Aggregation::Max,
            defuzzifier: Defuzzifier::WeightedAverage,
            resolution: DEFAULT_RESOLUTION,
            default: None,
        }
    }

    /// The system as a MATLAB `.fis` file.
    pub fn to_fis(&self) -> String {
        let mut s = String::new();
        let kind = match self.kind {
            Kind::Mamdani => "mamdani",
            Kind::Sugeno => "sugeno",
        };
        let _ = writeln!(s, "[System]\nName='{}'\nType='{kind}'\nVersion=2.0", self.name);
        let _ = writeln!(s, "NumInputs=1\nNumOutputs=1\nNumRules={}", self.rules.len());
        let (imp, agg) = match self.kind {
            Kind::Mamdani => (
                match self.implication {
                    Implication::Min => "min",
                    Implication::Prod => "prod",
                },
                match self.aggregation {
                    Aggregation::Max => "max",
                    Aggregation::Sum => "sum",
                    Aggregation::Probor => "probor",
                },
            ),
            Kind::Sugeno => ("prod", "sum"),
        };
        let _ = writeln!(
            s,
            "AndMethod='{}'\nOrMethod='{}'\nImpMethod='{imp}'\nAggMethod='{agg}'",
            self.and_method, self.or_method
        );
        let _ = writeln!(s, "DefuzzMethod='{}'\n", fis_defuzz(self.defuzzifier));
        for (section, v) in [("Input1", &self.input), ("Output1", &self.output)] {
            let _ = writeln!(
                s,
                "[{section}]\nName='{}'\nRange=[{} {}]\nNumMFs={}",
                v.name,
                num(v.range.0),
                num(v.range.1),
                v.terms.len()
            );
            for (k, t) in v.terms.iter().enumerate() {
                let (kind, params) = t.shape.fis_params();
                let params: Vec<String> = params.iter().map(|&p| num(p)).collect();
                let _ = writeln!(s, "MF{}='{}':'{kind}',[{}]", k + 1, t.name, params.join(" "));
            }
            s.push('\n');
        }
        s.push_str("[Rules]\n");
        for r in &self.rules {
            let input = r.input.map_or(0, |k| k as i64 + 1) * if r.negated { -1 } else { 1 };
            let _ = writeln!(s, "{input}, {} ({}) : 1", r.output + 1, num(r.weight));
        }
        s
    }

    /// The system as a fuzzylite `.fll` file.
    pub fn to_fll(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(s, "Engine: {}", self.name);
        let _ = writeln!(
            s,
            "InputVariable: {}\n  enabled: true\n  range: {} {}\n  lock-range: false",
            self.input.name,
            num(self.input.range.0),
            num(self.input.range.1)
        );
        for t in &self.input.terms {
            let _ = writeln!(s, "  term: {} {}", t.name, fll_shape(&t.shape));
        }
        let o = &self.output;
        let _ = writeln!(
            s,
            "OutputVariable: {}\n  enabled: true\n  range: {} {}\n  lock-range: false",
            o.name,
            num(o.range.0),
            num(o.range.1)
        );
        let aggregation = match (self.kind, self.aggregation) {
            (Kind::Sugeno, _) => "none",
            (_, Aggregation::Max) => "Maximum",
            (_, Aggregation::Sum) => "UnboundedSum",
            (_, Aggregation::Probor) => "AlgebraicSum",
        };
        let defuzzifier = match self.defuzzifier {
            Defuzzifier::WeightedAverage => "WeightedAverage".to_string(),
            Defuzzifier::WeightedSum => "WeightedSum".to_string(),
            d => format!("{} {}", fll_defuzz(d), self.resolution),
        };
        let default = self.default.map_or("nan".to_string(), num);
        let _ = writeln!(
            s,
            "  aggregation: {aggregation}\n  defuzzifier: {defuzzifier}\n  default: {default}\n  lock-previous: false"
        );
        for t in &o.terms {
            let _ = writeln!(s, "  term: {} {}", t.name, fll_shape(&t.shape));
        }
        let implication = match (self.kind, self.implication) {
            (Kind::Sugeno, _) => "none",
            (_, Implication::Min) => "Minimum",
            (_, Implication::Prod) => "AlgebraicProduct",
        };
        let _ = writeln!(
            s,
            "RuleBlock: rules\n  enabled: true\n  conjunction: {}\n  disjunction: {}\n  implication: {implication}\n  activation: General",
            fll_norm(&self.and_method, true),
            fll_norm(&self.or_method, false)
        );
        for r in &self.rules {
            let antecedent = match r.input {
                Some(k) => format!(
                    "{} is {}{}",
                    self.input.name,
                    if r.negated { "not " } else { "" },
                    self.input.terms[k].name
                ),
                None => format!("{} is any", self.input.name),
            };
            let weight =
                if r.weight == 1.0 { String::new() } else { format!(" with {}", num(r.weight)) };
            let _ = writeln!(
                s,
                "  rule: if {antecedent} then {} is {}{weight}",
                o.name, o.terms[r.output].name
            );
        }
        s
    }
}

fn mean(values: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = values.fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    if n == 0 { f64::NAN } else { sum / n as f64 }
}

/// A number as both formats write it: the shortest text that reads back the same.
fn num(x: f64) -> String {
    if x.is_nan() {
        "nan".into()
    } else if x == f64::INFINITY {
        "inf".into()
    } else if x == f64::NEG_INFINITY {
        "-inf".into()
    } else {
        format!("{x}")
    }
}

fn fll_shape(shape: &Shape) -> String {
    let (kind, params) = shape.fll_params();
    let params: Vec<String> = params.iter().map(|&p| num(p)).collect();
    format!("{kind} {}", params.join(" "))
}

fn fis_defuzz(d: Defuzzifier) -> &'static str {
    match d {
        Defuzzifier::Centroid => "centroid",
        Defuzzifier::Bisector => "bisector",
        Defuzzifier::MeanOfMaximum => "mom",
        Defuzzifier::SmallestOfMaximum => "som",
        Defuzzifier::LargestOfMaximum => "lom",
        Defuzzifier::WeightedAverage => "wtaver",
        Defuzzifier::WeightedSum => "wtsum",
    }
}

fn fll_defuzz(d: Defuzzifier) -> &'static str {
    match d {
        Defuzzifier::Centroid => "Centroid",
        Defuzzifier::Bisector => "Bisector",
        Defuzzifier::MeanOfMaximum => "MeanOfMaximum",
        Defuzzifier::SmallestOfMaximum => "SmallestOfMaximum",
        Defuzzifier::LargestOfMaximum => "LargestOfMaximum",
        Defuzzifier::WeightedAverage => "WeightedAverage",
        Defuzzifier::WeightedSum => "WeightedSum",
    }
}

/// MATLAB's and / or method names as fuzzylite's norms.
fn fll_norm(name: &str, conjunction: bool) -> &'static str {
    match (name, conjunction) {
        ("prod", true) => "AlgebraicProduct",
        (_, true) => "Minimum",
        ("probor", false) => "AlgebraicSum",
        (_, false) => "Maximum",
    }
}
