//! `fuzzy-swarm compare`: every controller on every scene, side by side.

use serde::{Deserialize, Serialize};

use super::{RunOptions, run_scene};
use crate::plugin::{OrcaActuation, OrcaSettings, Steering};
use crate::scene::SwarmScene;

/// The controllers' command-line names, as `--controller` and `--controllers` take them.
pub const CONTROLLER_NAMES: [&str; 4] = ["fuzzy", "orca", "orca-tracking", "none"];

/// A controller as the command line names it: `fuzzy`, `orca` (ORCA as RVO2 runs it: its
/// velocity set on the body), `orca-tracking` (ORCA behind the plugin's actuation, as the
/// fuzzy controller is) or `none` (the goal force only).
pub fn parse_controller(name: &str) -> Option<Steering> {
    match name {
        "fuzzy" => Some(Steering::Fuzzy),
        "orca" => Some(Steering::Orca(OrcaSettings::default())),
        "orca-tracking" => Some(Steering::Orca(OrcaSettings {
            actuation: OrcaActuation::Plugin,
            ..OrcaSettings::default()
        })),
        "none" => Some(Steering::GoalOnly),
        _ => None,
    }
}

/// The command-line name of a controller.
pub fn controller_name(controller: &Steering) -> &'static str {
    match controller {
        Steering::Fuzzy => "fuzzy",
        Steering::Orca(OrcaSettings { actuation: OrcaActuation::Velocity, .. }) => "orca",
        Steering::Orca(_) => "orca-tracking",
        Steering::GoalOnly => "none",
    }
}

/// One row of the comparison: one scene run with one controller.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct CompareRow {
    /// Scene file stem.
    pub scene: String,
    /// `fuzzy`, `orca`, `orca-tracking` or `none`.
    pub controller: String,
    /// The verdict passed.
    pub passed: bool,
    /// Inter-swarm contact episodes.
    pub inter: u32,
    /// Intra-swarm contact episodes.
    pub intra: u32,
    /// Obstacle contact episodes.
    pub obstacle: u32,
    /// Wall contact episodes.
    pub wall: u32,
    /// Smallest inter-swarm clearance.
    pub min_clearance: Option<f32>,
    /// `false` when no pair came within the clearance horizon (`min_clearance` is then a
    /// lower bound).
    pub min_clearance_exact: bool,
    /// Arrival time of each swarm (null: never).
    pub arrived_at: Vec<Option<f32>>,
    /// Largest formation distortion of any swarm.
    pub max_formation_distortion: f32,
    /// Mean centroid path length over the swarms.
    pub mean_path_length: f32,
    /// Physics steps per wall-clock second (the one number here that varies between runs).
    pub steps_per_second: f64,
}

impl CompareRow {
    /// The smallest clearance as a table shows it: one decimal, `≥` before a lower bound
    /// (no pair came within the horizon), `-` without one.
    pub fn min_clearance_text(&self) -> String {
        match (self.min_clearance, self.min_clearance_exact) {
            (None, _) => "-".into(),
            (Some(c), true) => format!("{c:.1}"),
            (Some(c), false) => format!("≥ {c:.1}"),
        }
    }
}

/// Runs `scene` with `controller` and summarises it.
pub fn compare_row(stem: &str, scene: &SwarmScene, controller: Steering) -> CompareRow {
    let start = std::time::Instant::now();
    let run =
        run_scene(scene, &RunOptions { controller: Some(controller), ..RunOptions::default() });
    let wall = start.elapsed().as_secs_f64();
    let r = &run.report;
    let n = r.swarms.len().max(1) as f32;
    CompareRow {
        scene: stem.to_owned(),
        controller: controller_name(&controller).to_owned(),
        passed: r.verdict.passed,
        inter: r.verdict.inter_swarm_contacts,
        intra: r.verdict.intra_swarm_contacts,
        obstacle: r.verdict.obstacle_contacts,
        wall: r.verdict.wall_contacts,
        min_clearance: r.min_clearance.as_ref().map(|c| c.value),
        min_clearance_exact: r.min_clearance.as_ref().is_none_or(|c| c.exact),
        arrived_at: r.swarms.iter().map(|s| s.arrived_at).collect(),
        max_formation_distortion: r
            .swarms
            .iter()
            .map(|s| s.max_formation_distortion)
            .fold(0.0, f32::max),
        mean_path_length: r.swarms.iter().map(|s| s.path_length).sum::<f32>() / n,
        steps_per_second: r.steps as f64 / wall.max(1e-9),
    }
}

/// `compare.md`: the rows as a Markdown table.
pub fn compare_markdown(rows: &[CompareRow]) -> String {
    let mut md = String::from(
        "| scene | controller | passed | inter | intra | obstacle | wall | min clearance | arrivals (s) | max distortion | mean path | steps/s |\n\
         |---|---|---|---:|---:|---:|---:|---:|---|---:|---:|---:|\n",
    );
    for r in rows {
        let arrivals: Vec<String> =
            r.arrived_at.iter().map(|a| a.map_or("never".into(), |t| format!("{t:.1}"))).collect();
        md += &format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {:.3} | {:.0} | {:.0} |\n",
            r.scene,
            r.controller,
            if r.passed { "yes" } else { "no" },
            r.inter,
            r.intra,
            r.obstacle,
            r.wall,
            r.min_clearance_text(),
            arrivals.join(", "),
            r.max_formation_distortion,
            r.mean_path_length,
            r.steps_per_second,
        );
    }
    md
}
