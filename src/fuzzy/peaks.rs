use serde::{Deserialize, Serialize};

use super::{FuzzyError, FuzzyRule, FuzzySystem, Membership};

/// A fuzzy system as a scene file writes it (`docs/MODEL.md` §3).
///
/// ```
/// use bevy_fuzzy_swarm::fuzzy::FuzzySpec;
///
/// let spec: FuzzySpec = ron::from_str(
///     "Peaks(input: [-90.0, -30.0, 0.0, 20.0, 80.0], output: [-15.0, -5.0, 0.0, 5.0, 15.0])",
/// )
/// .unwrap();
/// assert_eq!(spec.build().unwrap().eval(50.0), 10.0);
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum FuzzySpec {
    /// Triangular sets peaking at the strictly increasing `input` values, each reaching zero
    /// at its neighbours' peaks, with shoulders outside `[input[0], input[m-1]]`; rule `k`
    /// outputs `output[k]`.
    Peaks {
        /// Peak positions `u^k`, strictly increasing.
        input: Vec<f32>,
        /// Consequents `a^k`, one per peak.
        output: Vec<f32>,
    },
    /// Shorthand for `sets` evenly spaced peaks over `input` with evenly spaced consequents
    /// over `output` (the first peak gets `output.0`, the last `output.1`).
    Uniform {
        /// Number of sets (at least 2).
        sets: usize,
        /// `(first peak, last peak)`.
        input: (f32, f32),
        /// `(first consequent, last consequent)`.
        output: (f32, f32),
    },
    /// A MATLAB Fuzzy Logic Toolbox file (one input, one output; see
    /// [`ImportedSystem`](super::ImportedSystem)), its path relative to the scene file.
    Fis(std::path::PathBuf),
    /// A fuzzylite `.fll` file, its path relative to the scene file.
    Fll(std::path::PathBuf),
}

impl FuzzySpec {
    /// The file a `Fis` or `Fll` spec reads.
    pub fn file(&self) -> Option<&std::path::Path> {
        match self {
            FuzzySpec::Fis(path) | FuzzySpec::Fll(path) => Some(path),
            _ => None,
        }
    }

    /// Validates the spec and builds the evaluator; a `Fis` or `Fll` file is read relative to
    /// `dir` (the scene file's folder).
    pub fn build_in(&self, dir: &std::path::Path) -> Result<Peaks, FuzzyError> {
        self.build_with(&|path| {
            std::fs::read_to_string(dir.join(path))
                .map_err(|e| format!("{}: cannot read the file: {e}", dir.join(path).display()))
        })
    }

    /// [`build`](Self::build), with `read` giving the text of a `Fis` or `Fll` file by its
    /// path as the spec writes it (the asset loader reads them through the asset server).
    pub fn build_with(
        &self,
        read: &dyn Fn(&std::path::Path) -> Result<String, String>,
    ) -> Result<Peaks, FuzzyError> {
        let Some(path) = self.file() else { return self.build() };
        let text = read(path).map_err(|message| FuzzyError::Import { message })?;
        let system = super::ImportedSystem::parse(&text, path)
            .map_err(|e| FuzzyError::Import { message: e.to_string() })?;
        let expected = if matches!(self, FuzzySpec::Fis(_)) { "fis" } else { "fll" };
        if path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref()
            != Some(expected)
        {
            return Err(FuzzyError::Import {
                message: format!(
                    "{}: a {} system is a .{expected} file",
                    path.display(),
                    expected.to_uppercase()
                ),
            });
        }
        let compiled = system.compile()?;
        Ok(compiled.peaks.with_source(system))
    }

    /// Validates the spec and builds the evaluator (a `Fis` or `Fll` spec needs the scene's
    /// folder: [`build_in`](Self::build_in)).
    pub fn build(&self) -> Result<Peaks, FuzzyError> {
        match self {
            FuzzySpec::Fis(path) | FuzzySpec::Fll(path) => Err(FuzzyError::Import {
                message: format!(
                    "{}: a system in a file is read relative to its scene (FuzzySpec::build_in)",
                    path.display()
                ),
            }),
            FuzzySpec::Peaks { input, output } => Peaks::new(input.clone(), output.clone()),
            &FuzzySpec::Uniform { sets, input, output } => {
                if sets < 2 {
                    return Err(FuzzyError::TooFewSets { count: sets });
                }
                for (what, (lo, hi)) in [("input", input), ("output", output)] {
                    for (index, value) in [lo, hi].into_iter().enumerate() {
                        if !value.is_finite() {
                            return Err(FuzzyError::NonFinite { what, index, value });
                        }
                    }
                }
                if input.0 >= input.1 {
                    return Err(FuzzyError::EmptyRange { what: "input", lo: input.0, hi: input.1 });
                }
                let spaced = |(lo, hi): (f32, f32)| -> Vec<f32> {
                    let last = (sets - 1) as f32;
                    (0..sets).map(|k| lo + (hi - lo) * (k as f32 / last)).collect()
                };
                Peaks::new(spaced(input), spaced(output))
            }
        }
    }
}

/// The most segments a [`Ramps`] holds (partitions of up to nine peaks).
pub const RAMPS: usize = 8;

/// A [`Peaks`] curve written as a sum of ramps,
/// `f(u) = a^1 + Σ_k s_k · min(max(u − u^k, 0), u^{k+1} − u^k)` with `s_k` the slope of
/// segment `k`: the same piecewise-linear function (up to rounding) with no segment lookup
/// and no branch, so a loop over many inputs vectorises. Segment `k`'s ramp is computed as
/// `clamp(u, u^k, u^{k+1}) − u^k`, which equals `min(max(u − u^k, 0), u^{k+1} − u^k)` in
/// floating point too (subtraction is monotonic) in three instructions. Unused segments
/// start and end at 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ramps {
    /// Segments in use (`m − 1`); the rest have zero width and slope.
    used: usize,
    base: f32,
    start: [f32; RAMPS],
    end: [f32; RAMPS],
    slope: [f32; RAMPS],
}

impl Ramps {
    /// `f(u)`; a NaN input gives `f(u^1)`.
    #[inline(always)]
    pub fn eval(&self, u: f32) -> f32 {
        let mut f = self.base;
        for k in 0..RAMPS {
            f += self.slope[k] * ramp(u, self.start[k], self.end[k]);
        }
        f
    }

    /// Where the curve turns flat on the right, and its value there: every `u ≥ from` gives
    /// `value` from [`RampLanes::eval`], bit for bit (each ramp is then its whole width).
    pub fn right_shoulder(&self) -> (f32, f32) {
        let from = match self.used {
            0 => f32::NEG_INFINITY,
            used => self.end[used.min(RAMPS) - 1],
        };
        (from, self.lanes::<1>().eval(&[from])[0])
    }

    /// The curve laid out for `L` lanes at once ([`RampLanes`]).
    pub fn lanes<const L: usize>(&self) -> RampLanes<L> {
        let mut lanes = RampLanes {
            used: self.used,
            base: [self.base; L],
            start: [[0.0; L]; RAMPS],
            end: [[0.0; L]; RAMPS],
            slope: [[0.0; L]; RAMPS],
        };
        for k in 0..self.used {
            lanes.start[k] = [self.start[k]; L];
            lanes.end[k] = [self.end[k]; L];
            lanes.slope[k] = [self.slope[k]; L];
        }
        lanes
    }
}

/// A [`Ramps`] curve with every coefficient repeated `L` times, so a loop over `L` inputs
/// reads whole vectors of coefficients instead of broadcasting each one.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(align(32))]
pub struct RampLanes<const L: usize> {
    used: usize,
    base: [f32; L],
    start: [[f32; L]; RAMPS],
    end: [[f32; L]; RAMPS],
    slope: [[f32; L]; RAMPS],
}

impl<const L: usize> RampLanes<L> {
    /// `f` at `L` inputs, segment by segment over the lanes (so the lanes vectorise) and only
    /// over the segments in use. Each lane is [`Ramps::eval`]'s sum in its order, less the
    /// unused segments' `+ 0`.
    #[inline(always)]
    pub fn eval(&self, u: &[f32; L]) -> [f32; L] {
        let mut f = self.base;
        for k in 0..self.used.min(RAMPS) {
            let (start, end, slope) = (&self.start[k], &self.end[k], &self.slope[k]);
            for l in 0..L {
                f[l] += slope[l] * ramp(u[l], start[l], end[l]);
            }
        }
        f
    }
}

/// `clamp(u, start, end) − start` (NaN gives 0), the clamp written as the two selects that
/// x86's `maxps` and `minps` are, one instruction each (`f32::max` and `f32::min` also
/// order NaNs and signed zeros, a compare and a blend more per lane).
#[inline(always)]
fn ramp(u: f32, start: f32, end: f32) -> f32 {
    let t = if u > start { u } else { start };
    let t = if t < end { t } else { end };
    t - start
}

/// The fast path: a partition of triangles peaking at `u^1 < … < u^m` (`docs/MODEL.md` §3, `Peaks`).
///
/// With weighted-average defuzzification (eq. 6) at most two neighbouring sets fire, their
/// degrees sum to one, and `f` is the paper's segment linearization
/// `f(u) = ((a^{k+1} − a^k) u + a^k u^{k+1} − a^{k+1} u^k) / (u^{k+1} − u^k)` on
/// `[u^k, u^{k+1}]`, saturating at `a^1` and `a^m` outside the peaks.
///
/// Reflected as its peaks and consequents (`input`, `output`): an edit through reflection (an
/// inspector) takes effect once [`Peaks::refresh`] rebuilds the tables evaluation uses, which
/// `SwarmPlugins` does for every [`Swarm`](crate::plugin::Swarm) that changed.
#[derive(Debug, Clone, PartialEq, bevy::reflect::Reflect)]
#[reflect(Debug, Clone, PartialEq)]
#[cfg_attr(
    feature = "serialize",
    derive(Serialize, Deserialize),
    serde(try_from = "FuzzySpec", into = "FuzzySpec")
)]
pub struct Peaks {
    /// The peaks as reflection edits them (what [`Peaks::refresh`] validates).
    input: Vec<f32>,
    /// The consequents as reflection edits them.
    output: Vec<f32>,
    /// The last valid partition, which every evaluation uses.
    #[reflect(ignore)]
    valid: Partition,
    /// The `.fis` / `.fll` system this table was compiled from.
    #[reflect(ignore)]
    source: Option<std::sync::Arc<super::ImportedSystem>>,
}

/// With feature `serialize`, a [`Peaks`] is written as the partition it evaluates, in a
/// scene file's form.
impl From<Peaks> for FuzzySpec {
    fn from(peaks: Peaks) -> Self {
        FuzzySpec::Peaks { input: peaks.valid.input, output: peaks.valid.output }
    }
}

/// Read back with the validation of [`FuzzySpec::build`].
impl TryFrom<FuzzySpec> for Peaks {
    type Error = FuzzyError;

    fn try_from(spec: FuzzySpec) -> Result<Self, FuzzyError> {
        spec.build()
    }
}

/// A validated partition and its evaluation tables.
#[derive(Debug, Clone, PartialEq, Default)]
struct Partition {
    input: Vec<f32>,
    output: Vec<f32>,
    /// Slope of each segment, so evaluation multiplies instead of dividing.
    slopes: Vec<f32>,
    /// The segments inline, for partitions of up to [`LOOKUP_PEAKS`] peaks.
    lookup: Lookup,
    /// For long partitions (a compiled table): even buckets over `[u^1, u^m]`, each holding
    /// the segment its start lies in, so a lookup is a multiplication and a short scan.
    buckets: Option<Buckets>,
}

/// Even buckets over a partition's peaks ([`Partition::buckets`]).
#[derive(Debug, Clone, PartialEq, Default)]
struct Buckets {
    start: f32,
    /// Buckets per unit of input.
    scale: f32,
    /// The segment each bucket's start lies in.
    first: Vec<u32>,
}

impl Buckets {
    /// Partitions of more than this many peaks get buckets.
    const FROM: usize = 32;

    /// Four buckets per segment. Each bucket holds the interior peaks that [`Self::bucket`]
    /// puts in earlier buckets: the mapping is monotonic, so they all lie below any `u` of
    /// this bucket, whatever the rounding (a table built from the buckets' nominal starts
    /// could be one peak past `u`).
    fn new(input: &[f32]) -> Option<Buckets> {
        let m = input.len();
        if m <= Self::FROM {
            return None;
        }
        let (start, end) = (input[0], input[m - 1]);
        let count = 4 * (m - 1);
        let mut buckets =
            Buckets { start, scale: count as f32 / (end - start), first: vec![0; count] };
        let mut k = 0;
        for b in 0..count {
            while k + 2 < m && buckets.bucket(input[k + 1]) < b {
                k += 1;
            }
            buckets.first[b] = k as u32;
        }
        Some(buckets)
    }

    /// The bucket of `u`, the same rounding for building the table and reading it.
    #[inline]
    fn bucket(&self, u: f32) -> usize {
        (((u - self.start) * self.scale) as usize).min(self.first.len() - 1)
    }

    /// The segment of `u` (inside the peaks): the bucket's first segment, then on past every
    /// peak at or below `u`.
    #[inline]
    fn segment(&self, input: &[f32], u: f32) -> usize {
        let mut k = self.first[self.bucket(u)] as usize;
        while k + 2 < input.len() && input[k + 1] <= u {
            k += 1;
        }
        k
    }
}

/// The most peaks [`Peaks::eval`] looks up in its inline table (more take the general path).
pub const LOOKUP_PEAKS: usize = 9;

/// Segment `k` of a partition inline: `f = base[k] + slope[k] (u − start[k])`, `k` found by a
/// branch-free binary search over the interior peaks (padded with +∞).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Lookup {
    /// The partition fits (`m ≤ LOOKUP_PEAKS`).
    fits: bool,
    /// Interior peaks `u^2 … u^{m−1}`, then +∞.
    interior: [f32; 8],
    start: [f32; 8],
    base: [f32; 8],
    slope: [f32; 8],
    first: f32,
    last: f32,
    out_first: f32,
    out_last: f32,
}

impl Lookup {
    fn new(input: &[f32], output: &[f32], slopes: &[f32]) -> Self {
        let m = input.len();
        let mut t = Lookup {
            fits: m <= LOOKUP_PEAKS,
            interior: [f32::INFINITY; 8],
            start: [0.0; 8],
            base: [0.0; 8],
            slope: [0.0; 8],
            first: input[0],
            last: input[m - 1],
            out_first: output[0],
            out_last: output[m - 1],
        };
        if t.fits {
            for k in 0..m - 1 {
                t.start[k] = input[k];
                t.base[k] = output[k];
                t.slope[k] = slopes[k];
                if k + 1 < m - 1 {
                    t.interior[k] = input[k + 1];
                }
            }
        }
        t
    }

    /// The segment of `u`: how many interior peaks are `≤ u` (0 for NaN), in three
    /// branch-free halvings.
    #[inline(always)]
    fn segment(&self, u: f32) -> usize {
        let mut k = 0;
        k += 4 * usize::from(self.interior[3] <= u);
        k += 2 * usize::from(self.interior[k + 1] <= u);
        k += usize::from(self.interior[k] <= u);
        k
    }
}

impl Peaks {
    /// Builds the partition, checking at least two peaks, equal lengths, finite numbers and
    /// strictly increasing peaks.
    pub fn new(input: Vec<f32>, output: Vec<f32>) -> Result<Self, FuzzyError> {
        if input.len() != output.len() {
            return Err(FuzzyError::LengthMismatch { input: input.len(), output: output.len() });
        }
        if input.len() < 2 {
            return Err(FuzzyError::TooFewSets { count: input.len() });
        }
        for (what, values) in [("input", &input), ("output", &output)] {
            if let Some((index, &value)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Err(FuzzyError::NonFinite { what, index, value });
            }
        }
        if let Some(index) = (1..input.len()).find(|&k| input[k] <= input[k - 1]) {
            return Err(FuzzyError::NotIncreasing {
                index,
                previous: input[index - 1],
                value: input[index],
            });
        }
        let slopes: Vec<f32> = (0..input.len() - 1)
            .map(|k| (output[k + 1] - output[k]) / (input[k + 1] - input[k]))
            .collect();
        let lookup = Lookup::new(&input, &output, &slopes);
        let buckets = Buckets::new(&input);
        Ok(Self {
            valid: Partition {
                input: input.clone(),
                output: output.clone(),
                slopes,
                lookup,
                buckets,
            },
            source: None,
            input,
            output,
        })
    }

    /// Rebuilds the evaluation tables from the peaks and consequents after they were edited
    /// in place (through reflection). Returns whether anything changed; an invalid edit (see
    /// [`Peaks::new`]) is an error and leaves the tables as they were, so the curve keeps
    /// evaluating as it last validly did.
    pub fn refresh(&mut self) -> Result<bool, FuzzyError> {
        let fresh = Peaks::new(self.input.clone(), self.output.clone())?;
        // An edited table is no longer its `.fis` / `.fll` source's: the source goes with it.
        let changed = fresh.valid != self.valid;
        if changed {
            *self = fresh;
        }
        Ok(changed)
    }

    /// This table with the `.fis` / `.fll` system it was compiled from (drawn and exported by
    /// `fuzzy-swarm controllers`).
    pub fn with_source(mut self, system: super::ImportedSystem) -> Self {
        self.source = Some(std::sync::Arc::new(system));
        self
    }

    /// The `.fis` / `.fll` system this table was compiled from, if it was.
    pub fn source(&self) -> Option<&super::ImportedSystem> {
        self.source.as_deref()
    }

    /// The peaks `u^k`.
    pub fn input(&self) -> &[f32] {
        &self.valid.input
    }

    /// The consequents `a^k`.
    pub fn output(&self) -> &[f32] {
        &self.valid.output
    }

    /// The input domain `[u^1, u^m]` (outside it the output saturates).
    pub fn domain(&self) -> (f32, f32) {
        (self.valid.input[0], self.valid.input[self.valid.input.len() - 1])
    }

    /// The output range `[min a, max a]`, which bounds every value of [`eval`](Self::eval).
    pub fn range(&self) -> (f32, f32) {
        self.valid
            .output
            .iter()
            .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), &a| (lo.min(a), hi.max(a)))
    }

    /// Evaluates `f(u)` (eq. 6 on this partition). ±∞ saturate; NaN gives 0 (no force), as
    /// the general evaluator's "no set fires".
    #[inline]
    pub fn eval(&self, u: f32) -> f32 {
        let t = &self.valid.lookup;
        if t.fits {
            // The same arithmetic as below, with selects instead of branches.
            let k = t.segment(u).min(7);
            let inside = t.base[k] + t.slope[k] * (u - t.start[k]);
            let v = if u >= t.last { t.out_last } else { inside };
            let v = if u <= t.first { t.out_first } else { v };
            return if u.is_nan() { 0.0 } else { v };
        }
        if u.is_nan() {
            return 0.0;
        }
        let m = self.valid.input.len();
        let (first, last) = (self.valid.input[0], self.valid.input[m - 1]);
        // Segment k ∈ [0, m-2]: the number of interior peaks at or below u, counted without
        // branches for a few peaks and through the buckets for a compiled table.
        let k = match &self.valid.buckets {
            Some(buckets) => buckets.segment(&self.valid.input, u.clamp(first, last)),
            None => self.valid.input[1..m - 1].iter().map(|&p| usize::from(p <= u)).sum(),
        };
        let inside = self.valid.output[k] + self.valid.slopes[k] * (u - self.valid.input[k]);
        // Shoulders: exactly the end consequents outside the peaks.
        if u <= first {
            self.valid.output[0]
        } else if u >= last {
            self.valid.output[m - 1]
        } else {
            inside
        }
    }

    /// `f` at every input, into `out` (up to the shorter of the two): eight at a time through
    /// the ramps form ([`RampLanes`]) when the partition has at most [`RAMPS`]` + 1` peaks,
    /// which vectorises; [`eval`](Self::eval) one at a time otherwise. The ramps form is the
    /// same curve summed differently: values agree with `eval` to a few ulps, not bit for
    /// bit (NaN still gives 0; beyond the peaks, the end consequents to rounding).
    pub fn eval_slice(&self, inputs: &[f32], out: &mut [f32]) {
        const L: usize = 8;
        let n = inputs.len().min(out.len());
        let (inputs, out) = (&inputs[..n], &mut out[..n]);
        let Some(ramps) = self.ramps() else {
            out.iter_mut().zip(inputs).for_each(|(o, &u)| *o = self.eval(u));
            return;
        };
        let curve = ramps.lanes::<L>();
        let mut in_chunks = inputs.chunks_exact(L);
        let mut out_chunks = out.chunks_exact_mut(L);
        for (u, o) in (&mut in_chunks).zip(&mut out_chunks) {
            let u: &[f32; L] = u.try_into().expect("chunks of L");
            let f = curve.eval(u);
            for l in 0..L {
                o[l] = if u[l].is_nan() { 0.0 } else { f[l] };
            }
        }
        for (o, &u) in out_chunks.into_remainder().iter_mut().zip(in_chunks.remainder()) {
            *o = if u.is_nan() { 0.0 } else { ramps.eval(u) };
        }
    }

    /// The same curve as a sum of ramps ([`Ramps`]), for loops that evaluate it many times;
    /// `None` beyond [`RAMPS`]` + 1` peaks.
    pub fn ramps(&self) -> Option<Ramps> {
        let m = self.valid.input.len();
        if m > RAMPS + 1 {
            return None;
        }
        let mut r = Ramps {
            used: m - 1,
            base: self.valid.output[0],
            start: [0.0; RAMPS],
            end: [0.0; RAMPS],
            slope: [0.0; RAMPS],
        };
        for k in 0..m - 1 {
            let width = self.valid.input[k + 1] - self.valid.input[k];
            r.start[k] = self.valid.input[k];
            r.end[k] = self.valid.input[k + 1];
            r.slope[k] = (self.valid.output[k + 1] - self.valid.output[k]) / width;
        }
        Some(r)
    }

    /// The input sets: a left shoulder, triangles, a right shoulder.
    pub fn sets(&self) -> impl Iterator<Item = Membership> + '_ {
        let m = self.valid.input.len();
        let u = &self.valid.input;
        (0..m).map(move |k| match k {
            0 => Membership::LeftShoulder { top_end: u[0], right: u[1] },
            k if k == m - 1 => Membership::RightShoulder { left: u[m - 2], top_start: u[m - 1] },
            k => Membership::Triangle { left: u[k - 1], peak: u[k], right: u[k + 1] },
        })
    }

    /// The same partition as a general [`FuzzySystem`] (the reference evaluator).
    pub fn to_system(&self) -> FuzzySystem {
        let rules = self
            .sets()
            .zip(&self.valid.output)
            .map(|(input, &output)| FuzzyRule { input, output })
            .collect();
        FuzzySystem::new(rules, 0.0).expect("a validated Peaks partition is a valid system")
    }
}
