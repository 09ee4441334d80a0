//! The run's recording, streamed: `trajectories.csv` rows go to a writer as the run goes,
//! and the plots get bounded, thinned copies of the paths and the series, so memory does
//! not grow with the run's length.

use crate::dim::{DIM, Vect};
use std::io::{self, Write};

use bevy::prelude::*;

/// Points kept per robot path for the plots, at most, and in all robots together.
const PATH_POINTS: usize = 256;
const PATH_POINTS_IN_ALL: usize = 1_000_000;
/// Samples kept of the metrics series.
const SERIES_POINTS: usize = 2048;

/// A sequence sampled every `stride`-th offer, halved (every other sample dropped, stride
/// doubled) whenever it exceeds its capacity: it always spans the whole run, evenly.
#[derive(Debug, Clone)]
pub struct Thinned<T> {
    /// The samples kept, in order.
    pub samples: Vec<T>,
    stride: u64,
    capacity: usize,
}

impl<T> Thinned<T> {
    fn new(capacity: usize) -> Self {
        Self { samples: Vec::new(), stride: 1, capacity: capacity.max(2) }
    }

    /// Offers sample number `index` (0, 1, 2, ...): kept if it falls on the stride.
    fn offer(&mut self, index: u64, sample: impl FnOnce() -> T) {
        if !index.is_multiple_of(self.stride) {
            return;
        }
        self.samples.push(sample());
        if self.samples.len() > self.capacity {
            let mut k = 0;
            self.samples.retain(|_| {
                k += 1;
                k % 2 == 1
            });
            self.stride *= 2;
        }
    }
}

/// A CSV writer with `\n` line ends (the `csv` crate's quoting: a field with a comma, a
/// quote or a line break is quoted).
pub(crate) fn csv_writer<W: Write>(out: W) -> csv::Writer<W> {
    csv::WriterBuilder::new().terminator(csv::Terminator::Any(b'\n')).from_writer(out)
}

/// Sets `field` to `value` written with `Display`, reusing its allocation.
pub(crate) fn set_field(field: &mut String, value: impl std::fmt::Display) {
    use std::fmt::Write as _;
    field.clear();
    let _ = write!(field, "{value}");
}

/// The header of `trajectories.csv`: a row per robot and recorded step, its position and
/// velocity (with `z` and `vz` in 3-D).
#[cfg(not(feature = "dim3"))]
pub const TRAJECTORY_HEADER: [&str; 7] = ["t", "swarm", "robot", "x", "y", "vx", "vy"];
/// The header of `trajectories.csv`: a row per robot and recorded step, its position and
/// velocity (with `z` and `vz` in 3-D).
#[cfg(feature = "dim3")]
pub const TRAJECTORY_HEADER: [&str; 9] = ["t", "swarm", "robot", "x", "y", "z", "vx", "vy", "vz"];

/// `metrics.csv`'s columns: the time; the swarm; its smallest gap to another swarm's robot
/// (empty before the first step and while fewer than two swarms have robots) and whether that
/// gap was measured (`false`:
/// no other swarm within the clearance horizon, which the gap then is); its formation
/// distortion; its robots' mean speed; its centroid's distance to its goal.
pub const METRICS_HEADER: [&str; 7] =
    ["t", "swarm", "clearance", "clearance_measured", "distortion", "speed", "goal_distance"];

/// What the runner keeps of a run for its files and plots.
#[derive(Debug, Clone)]
pub struct Recording {
    /// Each swarm's robots' positions at the thinned recorded steps (swarm, robot, point).
    pub paths: Vec<Vec<Vec<Vect>>>,
    /// `(t, positions per swarm)` at five evenly spaced times, for `snapshots.png`.
    pub snapshots: Vec<(f32, Vec<Vec<Vect>>)>,
    /// `(t, inter-swarm clearance, distortion per swarm)`, thinned.
    pub series: Vec<(f32, Option<f32>, Vec<f32>)>,
    /// Every robot's position and velocity after the last step (swarm, robot).
    pub last: Vec<Vec<(Vect, Vect)>>,
    /// Rows written to `trajectories.csv`.
    pub rows: u64,
}

/// One swarm at a recorded step, as `metrics.csv` gives it.
#[derive(Debug, Clone, Copy)]
pub(crate) struct SwarmSample {
    /// The smallest gap to another swarm's robot, and whether it was measured (`false`: no
    /// other swarm within the clearance horizon, which `value` then is); `None` while fewer
    /// than two swarms have robots.
    pub clearance: Option<(f32, bool)>,
    /// Formation distortion.
    pub distortion: f32,
}

/// Streams the recorded steps and keeps the bounded copies.
pub(crate) struct Recorder<'w> {
    csv: csv::Writer<&'w mut dyn Write>,
    /// `metrics.csv`: a row per recorded step and swarm.
    metrics: csv::Writer<&'w mut dyn Write>,
    /// The fields of the row being written, reused.
    fields: [String; 3 + 2 * DIM],
    names: Vec<String>,
    goals: Vec<Vect>,
    paths: Thinned<Vec<Vec<Vect>>>,
    series: Thinned<(f32, Option<f32>, Vec<f32>)>,
    snapshots: Vec<(f32, Vec<Vec<Vect>>)>,
    records: u64,
    rows: u64,
}

impl<'w> Recorder<'w> {
    /// A recorder for swarms of these names and goals, `robots` in all; writes both CSV
    /// headers.
    pub(crate) fn new(
        csv: &'w mut dyn Write,
        metrics: &'w mut dyn Write,
        (names, goals): (Vec<String>, Vec<Vect>),
        robots: usize,
    ) -> io::Result<Self> {
        let mut csv = csv_writer(csv);
        csv.write_record(TRAJECTORY_HEADER)?;
        let mut metrics = csv_writer(metrics);
        metrics.write_record(METRICS_HEADER)?;
        let per_path = (PATH_POINTS_IN_ALL / robots.max(1)).clamp(16, PATH_POINTS);
        Ok(Self {
            csv,
            metrics,
            fields: Default::default(),
            names,
            goals,
            paths: Thinned::new(per_path),
            series: Thinned::new(SERIES_POINTS),
            snapshots: Vec::new(),
            records: 0,
            rows: 0,
        })
    }

    /// A recorded step: `states[s][k]` is robot `k` of swarm `s` as (position, velocity),
    /// `swarms[s]` what swarm `s`'s metrics were.
    pub(crate) fn record(
        &mut self,
        t: f32,
        states: &[Vec<(Vect, Vect)>],
        clearance: Option<f32>,
        swarms: &[SwarmSample],
    ) -> io::Result<()> {
        let f = &mut self.fields;
        set_field(&mut f[0], t);
        for (((name, robots), sample), goal) in
            self.names.iter().zip(states).zip(swarms).zip(&self.goals)
        {
            set_field(&mut f[1], name);
            let (gap, measured) = sample
                .clearance
                .map_or((String::new(), String::new()), |c| (c.0.to_string(), c.1.to_string()));
            set_field(&mut f[2], gap);
            set_field(&mut f[3], measured);
            set_field(&mut f[4], sample.distortion);
            let n = robots.len().max(1) as f32;
            let speed = robots.iter().map(|s| s.1.length()).sum::<f32>() / n;
            let centroid = robots.iter().map(|s| s.0).sum::<Vect>() / n;
            set_field(&mut f[5], speed);
            set_field(&mut f[6], centroid.distance(*goal));
            self.metrics.write_record(f[..METRICS_HEADER.len()].iter())?;
        }
        for (name, robots) in self.names.iter().zip(states) {
            set_field(&mut f[1], name);
            for (k, (p, v)) in robots.iter().enumerate() {
                set_field(&mut f[2], k);
                let values = p.to_array().into_iter().chain(v.to_array());
                for (field, x) in f[3..].iter_mut().zip(values) {
                    set_field(field, x);
                }
                self.csv.write_record(f.iter())?;
                self.rows += 1;
            }
        }
        let index = self.records;
        self.paths.offer(index, || {
            states.iter().map(|robots| robots.iter().map(|s| s.0).collect()).collect()
        });
        self.series.offer(index, || (t, clearance, swarms.iter().map(|s| s.distortion).collect()));
        self.records += 1;
        Ok(())
    }

    /// A snapshot for `snapshots.png`.
    pub(crate) fn snapshot(&mut self, t: f32, states: &[Vec<(Vect, Vect)>]) {
        if self.snapshots.last().is_none_or(|(st, _)| *st != t) {
            let positions = states.iter().map(|r| r.iter().map(|s| s.0).collect()).collect();
            self.snapshots.push((t, positions));
        }
    }

    /// The bounded copies, with the state after the last step.
    pub(crate) fn finish(mut self, last: Vec<Vec<(Vect, Vect)>>) -> io::Result<Recording> {
        self.csv.flush()?;
        self.metrics.flush()?;
        let swarms = last.len();
        let mut paths: Vec<Vec<Vec<Vect>>> =
            last.iter().map(|r| vec![Vec::new(); r.len()]).collect();
        for sample in
            self.paths.samples.iter().chain(std::iter::once(
                &last.iter().map(|r| r.iter().map(|s| s.0).collect()).collect(),
            ))
        {
            for (s, robots) in sample.iter().enumerate().take(swarms) {
                for (k, &p) in robots.iter().enumerate() {
                    if let Some(path) = paths[s].get_mut(k) {
                        path.push(p);
                    }
                }
            }
        }
        Ok(Recording {
            paths,
            snapshots: self.snapshots,
            series: self.series.samples,
            last,
            rows: self.rows,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thinned_spans_the_run_within_its_capacity() {
        let mut t = Thinned::new(100);
        for i in 0..100_000u64 {
            t.offer(i, || i);
        }
        assert!(t.samples.len() <= 100 && t.samples.len() >= 50, "{}", t.samples.len());
        assert_eq!(t.samples[0], 0);
        assert!(*t.samples.last().unwrap() > 90_000);
        let gaps: Vec<u64> = t.samples.windows(2).map(|w| w[1] - w[0]).collect();
        assert!(gaps.iter().all(|&g| g == gaps[0]), "even spacing");
    }

    #[test]
    fn csv_fields_are_quoted_when_needed() {
        let mut out = Vec::new();
        {
            let mut w = csv_writer(&mut out);
            w.write_record(["red", "a,b", "say \"hi\"", "two\nlines"]).unwrap();
        }
        let text = String::from_utf8(out).unwrap();
        assert_eq!(text, "red,\"a,b\",\"say \"\"hi\"\"\",\"two\nlines\"\n");
    }
}
