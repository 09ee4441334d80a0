//! Running a scene headless and what comes out of it (`docs/MODEL.md` §6): metrics computed during
//! the run, `report.json`, `trajectories.csv` and the plots.

mod compare;
mod controllers;
mod metrics;
#[cfg(feature = "plots")]
pub(crate) mod plots;
mod recorder;
mod write;

pub use compare::{
    CONTROLLER_NAMES, CompareRow, compare_markdown, compare_row, controller_name, parse_controller,
};
#[cfg(feature = "plots")]
pub use controllers::plot_controllers;
pub use controllers::{
    ControllerCurve, controllers_csv, export_controllers, sample_inputs, scene_controllers,
};
pub use metrics::{
    ClearanceReport, EpisodeReport, LeftBehind, Provenance, REPORT_SCHEMA_VERSION, Report,
    RunOptions, RunOutput, SwarmReport, TimingSets, Timings, Verdict, run_scene, run_scene_to,
};
#[cfg(feature = "plots")]
pub use plots::{plot_metrics, plot_snapshots, plot_trajectories};
pub use recorder::Recording;
pub use write::{MANIFEST, remove_partial_output, run_and_write, write_files};

#[cfg(test)]
mod tests;
