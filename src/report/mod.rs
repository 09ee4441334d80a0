//! Running a scene headless and what comes out of it (`docs/MODEL.md` §6): the metrics computed
//! during the run, the [`Report`] (`report.json`), the trajectories (`trajectories.csv`) and the
//! recording the plots are drawn from. Writing them to folders and drawing the plots is the
//! command line's (`fuzzy-swarm-cli`).

mod compare;
mod controllers;
mod metrics;
mod recorder;

pub use compare::{
    CONTROLLER_NAMES, CompareRow, compare_markdown, compare_row, controller_name, parse_controller,
};
pub use controllers::{
    ControllerCurve, controllers_csv, export_controllers, sample_inputs, scene_controllers,
};
pub use metrics::{
    ClearanceReport, EpisodeReport, LeftBehind, Provenance, REPORT_SCHEMA_VERSION, Report,
    RunOptions, RunOutput, RunSinks, SwarmReport, TimingSets, Timings, Verdict, fnv1a, run_scene,
    run_scene_into, run_scene_to,
};
pub use recorder::{METRICS_HEADER, Recording, TRAJECTORY_HEADER};

#[cfg(all(test, not(feature = "dim3")))]
mod tests;
