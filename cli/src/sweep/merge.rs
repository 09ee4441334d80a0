//! `fuzzy-swarm merge DIR`: the cells' reports into one summary, the same bytes however the
//! sweep was sharded.

use std::path::{Path, PathBuf};

use serde::Serialize;

use super::plan::Cell;
use super::run::{CellReport, Plan, SWEEP_SCHEMA_VERSION, cell_report};
use crate::plots::PlotFormat;

/// One cell's row of `summary.csv` (and `summary.json`'s `cells`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SummaryRow {
    /// The cell's id.
    pub id: String,
    /// Scene file stem (the path the sweep file gives where two scenes share a stem).
    pub scene: String,
    /// Seed the run used.
    pub seed: u64,
    /// Controller name.
    pub controller: String,
    /// Each varied field's value (RON text), in the sweep's order.
    pub values: Vec<String>,
    /// The verdict passed (all arrived, no contact).
    pub passed: bool,
    /// Every swarm arrived.
    pub all_arrived: bool,
    /// Contact episodes by kind.
    pub inter: u32,
    /// Intra-swarm contact episodes.
    pub intra: u32,
    /// Obstacle contact episodes.
    pub obstacle: u32,
    /// Wall contact episodes.
    pub wall: u32,
    /// Smallest inter-swarm clearance (null: one swarm).
    pub min_clearance: Option<f32>,
    /// `false` when the clearance is a lower bound (no pair came near).
    pub min_clearance_exact: bool,
    /// The last swarm's arrival time (null: one never arrived).
    pub last_arrival: Option<f32>,
    /// A digest of what the run produced: its report less the seed and the provenance
    /// (`outcome_digest`). Two seeds with the same digest gave the same run.
    pub outcome: String,
}

/// Minimum, mean and maximum.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Stats {
    /// Smallest.
    pub min: f64,
    /// Mean.
    pub mean: f64,
    /// Largest.
    pub max: f64,
    /// Values counted.
    pub n: usize,
}

impl Stats {
    fn of(values: impl IntoIterator<Item = f64>) -> Option<Stats> {
        let values: Vec<f64> = values.into_iter().collect();
        if values.is_empty() {
            return None;
        }
        let n = values.len();
        let sum: f64 = values.iter().sum();
        Some(Stats {
            min: values.iter().copied().fold(f64::INFINITY, f64::min),
            mean: sum / n as f64,
            max: values.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            n,
        })
    }
}

/// The runs of one scene × controller × varied values, over seeds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Group {
    /// Scene file stem (the path the sweep file gives where two scenes share a stem).
    pub scene: String,
    /// Controller name.
    pub controller: String,
    /// Each varied field's value, in the sweep's order.
    pub values: Vec<String>,
    /// Runs.
    pub runs: usize,
    /// Runs that passed.
    pub passed: usize,
    /// `passed / runs`.
    pub pass_rate: f64,
    /// The pass rate's 95 % Wilson score interval (each run counted as a trial).
    pub pass_rate_95: [f64; 2],
    /// How many different outcomes the runs gave ([`SummaryRow::outcome`]): fewer than
    /// `runs` where some seeds changed nothing.
    pub distinct: usize,
    /// The distinct outcomes that passed.
    pub distinct_passed: usize,
    /// The 95 % Wilson score interval of the pass rate over the distinct outcomes only: the
    /// evidence the seeds really gave.
    pub distinct_pass_rate_95: [f64; 2],
    /// Smallest inter-swarm clearance over the runs that measured one.
    pub clearance: Option<Stats>,
    /// The last arrival, over the runs where every swarm arrived.
    pub last_arrival: Option<Stats>,
}

/// `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// The format's version.
    pub schema_version: u32,
    /// The sweep's name.
    pub sweep: String,
    /// The varied fields, in order (the columns of `values`).
    pub vary: Vec<String>,
    /// Cells in the sweep.
    pub cells: usize,
    /// Cells without a report yet, by id (those with an unreadable one included).
    pub missing: Vec<String>,
    /// Cells whose report file is there but cannot be used (corrupt, truncated, another
    /// schema): the error, naming the file. Left out of `summary.json` when there are none.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub unreadable: Vec<String>,
    /// One row per finished cell, in the sweep's order.
    pub rows: Vec<SummaryRow>,
    /// The rows grouped by scene × controller × values, in the sweep's order.
    pub groups: Vec<Group>,
}

/// The 95 % Wilson score interval of `k` successes in `n` trials (`[0, 1]` for none).
pub fn wilson_interval(k: usize, n: usize) -> [f64; 2] {
    if n == 0 {
        return [0.0, 1.0];
    }
    const Z: f64 = 1.959_963_984_540_054;
    let (n, p) = (n as f64, k as f64 / n as f64);
    let denominator = 1.0 + Z * Z / n;
    let center = (p + Z * Z / (2.0 * n)) / denominator;
    let half = Z * (p * (1.0 - p) / n + Z * Z / (4.0 * n * n)).sqrt() / denominator;
    [(center - half).max(0.0), (center + half).min(1.0)]
}

/// The scene's name in the summary: its file's stem, or the path the sweep file gives it where
/// another of the sweep's scenes has the same stem (a drone scene beside the planar one).
fn scene_label(plan: &Plan, cell: &Cell) -> String {
    let shared = plan.cells.iter().any(|c| c.stem == cell.stem && c.scene != cell.scene);
    if shared { cell.scene.display().to_string() } else { cell.stem.clone() }
}

fn row(cell: &Cell, scene: String, report: &CellReport) -> SummaryRow {
    let v = &report.verdict;
    let last_arrival = report
        .swarms
        .iter()
        .map(|s| s.arrived_at)
        .try_fold(None::<f32>, |acc, t| t.map(|t| Some(acc.map_or(t, |a| a.max(t)))))
        .flatten();
    SummaryRow {
        id: cell.id.clone(),
        scene,
        seed: report.seed,
        controller: cell.controller.name().into(),
        values: cell.values.iter().map(|(_, v)| v.clone()).collect(),
        passed: v.passed,
        all_arrived: v.all_arrived,
        inter: v.inter_swarm_contacts,
        intra: v.intra_swarm_contacts,
        obstacle: v.obstacle_contacts,
        wall: v.wall_contacts,
        min_clearance: report.min_clearance.as_ref().map(|c| c.value),
        min_clearance_exact: report.min_clearance.as_ref().is_some_and(|c| c.exact),
        last_arrival,
        outcome: report.outcome.clone(),
    }
}

/// Reads `dir/plan.json` and every finished cell's report, and builds the summary.
pub fn summarize(dir: &Path) -> std::io::Result<Summary> {
    let plan_path = dir.join("plan.json");
    let text = std::fs::read_to_string(&plan_path).map_err(|e| {
        std::io::Error::new(
            e.kind(),
            format!("{}: {e} (is this a sweep's --out folder?)", plan_path.display()),
        )
    })?;
    let plan: Plan = serde_json::from_str(&text)
        .map_err(|e| std::io::Error::other(format!("{}: {e}", plan_path.display())))?;
    if plan.schema_version != SWEEP_SCHEMA_VERSION {
        return Err(std::io::Error::other(format!(
            "{}: schema_version {}, this fuzzy-swarm reads {SWEEP_SCHEMA_VERSION}",
            plan_path.display(),
            plan.schema_version
        )));
    }
    let mut rows = Vec::new();
    let (mut missing, mut unreadable) = (Vec::new(), Vec::new());
    // Each scene's label once (the first cell of each scene file: cells of one scene are
    // consecutive).
    let mut label = (PathBuf::new(), String::new());
    for cell in &plan.cells {
        if label.0 != cell.scene {
            label = (cell.scene.clone(), scene_label(&plan, cell));
        }
        match cell_report(dir, &cell.id) {
            Ok(Some(report)) if report.provenance.scene_hash != cell.scene_hash => {
                missing.push(cell.id.clone());
                unreadable.push(format!(
                    "{}: ran a scene of digest {}, plan.json's cell has {} (its scene was \
                     edited between shards): run the cell again",
                    super::run::cell_report_path(dir, &cell.id).display(),
                    report.provenance.scene_hash,
                    cell.scene_hash
                ));
            }
            Ok(Some(report))
                if crate::build_id_of(
                    &report.provenance.crate_version,
                    report.provenance.git_commit.as_deref(),
                ) != plan.build =>
            {
                missing.push(cell.id.clone());
                unreadable.push(format!(
                    "{}: run by another build ({} {}), plan.json's is {}: run the cell again",
                    super::run::cell_report_path(dir, &cell.id).display(),
                    report.provenance.crate_version,
                    report.provenance.git_commit.as_deref().unwrap_or("of no known commit"),
                    plan.build
                ));
            }
            Ok(Some(report)) => rows.push(row(cell, label.1.clone(), &report)),
            Ok(None) => missing.push(cell.id.clone()),
            Err(e) => {
                missing.push(cell.id.clone());
                unreadable.push(e);
            }
        }
    }
    // Groups in the order their first row appears.
    let mut order: Vec<(String, String, Vec<String>)> = Vec::new();
    let mut members: Vec<Vec<&SummaryRow>> = Vec::new();
    for r in &rows {
        let key = (r.scene.clone(), r.controller.clone(), r.values.clone());
        match order.iter().position(|o| *o == key) {
            Some(k) => members[k].push(r),
            None => {
                order.push(key);
                members.push(vec![r]);
            }
        }
    }
    let groups = order
        .into_iter()
        .zip(&members)
        .map(|((scene, controller, values), runs)| {
            let passed = runs.iter().filter(|r| r.passed).count();
            // Each outcome once, with the verdict of its first run (the same run gives the
            // same verdict).
            let mut outcomes: Vec<(&str, bool)> = Vec::new();
            for r in runs {
                if !outcomes.iter().any(|(o, _)| *o == r.outcome) {
                    outcomes.push((&r.outcome, r.passed));
                }
            }
            let distinct_passed = outcomes.iter().filter(|(_, passed)| *passed).count();
            Group {
                scene,
                controller,
                values,
                runs: runs.len(),
                passed,
                pass_rate: passed as f64 / runs.len() as f64,
                pass_rate_95: wilson_interval(passed, runs.len()),
                distinct: outcomes.len(),
                distinct_passed,
                distinct_pass_rate_95: wilson_interval(distinct_passed, outcomes.len()),
                clearance: Stats::of(runs.iter().filter_map(|r| r.min_clearance.map(f64::from))),
                last_arrival: Stats::of(runs.iter().filter_map(|r| r.last_arrival.map(f64::from))),
            }
        })
        .collect();
    Ok(Summary {
        schema_version: SWEEP_SCHEMA_VERSION,
        sweep: plan.name,
        vary: plan.vary,
        cells: plan.cells.len(),
        missing,
        unreadable,
        rows,
        groups,
    })
}

/// `summary.csv`: one row per finished cell.
pub fn summary_csv(summary: &Summary) -> std::io::Result<String> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header: Vec<String> = ["id", "scene", "seed", "controller"].map(String::from).to_vec();
    header.extend(summary.vary.iter().cloned());
    header.extend(
        [
            "passed",
            "all_arrived",
            "inter",
            "intra",
            "obstacle",
            "wall",
            "min_clearance",
            "min_clearance_exact",
            "last_arrival",
            "outcome",
        ]
        .map(String::from),
    );
    w.write_record(&header)?;
    let opt = |x: Option<f32>| x.map_or(String::new(), |x| x.to_string());
    for r in &summary.rows {
        let mut record =
            vec![r.id.clone(), r.scene.clone(), r.seed.to_string(), r.controller.clone()];
        record.extend(r.values.iter().cloned());
        record.extend([
            r.passed.to_string(),
            r.all_arrived.to_string(),
            r.inter.to_string(),
            r.intra.to_string(),
            r.obstacle.to_string(),
            r.wall.to_string(),
            opt(r.min_clearance),
            r.min_clearance_exact.to_string(),
            opt(r.last_arrival),
            r.outcome.clone(),
        ]);
        w.write_record(&record)?;
    }
    let bytes = w.into_inner().map_err(|e| std::io::Error::other(e.to_string()))?;
    String::from_utf8(bytes).map_err(std::io::Error::other)
}

/// What `merge` wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct Merged {
    /// The summary.
    pub summary: Summary,
    /// The files written in `dir`.
    pub files: Vec<String>,
}

/// Writes `dir/summary.csv`, `dir/summary.json` and the pass rate and
/// clearance against each numeric varied field (`pass_rate_FIELD.png`,
/// `clearance_FIELD.png`, or `.svg`).
pub fn merge(dir: &Path, format: PlotFormat) -> std::io::Result<Merged> {
    let summary = summarize(dir)?;
    std::fs::write(dir.join("summary.csv"), summary_csv(&summary)?)?;
    let json = serde_json::to_string_pretty(&summary).map_err(std::io::Error::other)? + "\n";
    std::fs::write(dir.join("summary.json"), json)?;
    let mut files = vec!["summary.csv".to_string(), "summary.json".to_string()];
    files.extend(
        super::plots::plot_summary(dir, &summary, format)
            .map_err(|e| std::io::Error::other(format!("cannot draw the plots: {e}")))?,
    );
    Ok(Merged { summary, files })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wilson_interval_matches_the_textbook_values() {
        let [lo, hi] = wilson_interval(8, 10);
        assert!((lo - 0.4902).abs() < 1e-4 && (hi - 0.9433).abs() < 1e-4, "{lo} {hi}");
        let [lo, hi] = wilson_interval(0, 10);
        assert!(lo.abs() < 1e-12 && (hi - 0.2775).abs() < 1e-4, "{lo} {hi}");
        let [lo, hi] = wilson_interval(10, 10);
        assert!((lo - 0.7225).abs() < 1e-4 && (hi - 1.0).abs() < 1e-12, "{lo} {hi}");
        assert_eq!(wilson_interval(0, 0), [0.0, 1.0]);
    }

    #[test]
    fn stats_of_nothing_is_none() {
        assert_eq!(Stats::of([]), None);
        let s = Stats::of([3.0, 1.0, 2.0]).unwrap();
        assert_eq!((s.min, s.mean, s.max, s.n), (1.0, 2.0, 3.0, 3));
    }
}
