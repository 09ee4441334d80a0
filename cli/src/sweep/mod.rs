//! Sweeps: many runs of scenes over seeds, controllers and scene fields, on one machine or as
//! the shards of a cluster job, merged into one summary.
//!
//! A sweep file (RON) names scenes (paths relative to the sweep file), a seed count, the
//! controllers and the scene fields to vary:
//!
//! ```ron
//! (
//!     name: "seeds-and-safe-distance",
//!     scenes: ["../scenes/three_swarms.ron", "../scenes/swarms_4.ron"],
//!     seeds: 8,                        // seeds 0..8, replacing each scene's seed
//!     controllers: [Fuzzy, Orca],      // also OrcaTracking, GoalOnly, Scene (the scene's own)
//!     vary: { "controllers.avoidance.safe_distance": [70.0, 110.0] },
//! )
//! ```
//!
//! The scenes may be planar or 3-D (the world's size says which: [`AnyScene`](crate::scene::AnyScene)); a scene is
//! named in the summary by its stem, or by its path where two of the sweep's scenes share one.
//!
//! A varied field is a path through the scene file's fields as they are named there
//! (`time.duration`, `robot.radius`, `swarms.1.robots`, every swarm with `swarms.*.robots`, an
//! enum's fields under its variant: `swarms.0.spawn.Grid.spacing`); every combination of the
//! values is validated like a scene file before anything runs.
//!
//! **Cells** are the cross product in this order: scenes (as listed), then controllers, then
//! the varied values (the first field slowest), then seeds (fastest). Cell `k` has the id
//! `kkkk-STEM-CONTROLLER[-sSEED][-vI.J…]` (`I`, `J`: the index of each field's value) and
//! belongs to shard `k mod N`. Each cell's report is `DIR/cells/ID.json` (the `report.json`
//! of that run); a cell whose report is there is not run again, so a requeued shard resumes.
//! [`merge`] reads `DIR/plan.json` and the reports and writes `summary.csv`,
//! `summary.json` and the plots — the same bytes whether the sweep ran as one process or as
//! any number of shards.

mod merge;
mod plan;
mod plots;
mod run;

pub use merge::{
    Group, Merged, Stats, Summary, SummaryRow, merge, summarize, summary_csv, wilson_interval,
};
pub use plan::{Cell, Shard, Sweep, SweepController, SweepError, apply_edits, profile_edit};
pub use run::{
    CellReport, CellSwarm, Plan, SWEEP_SCHEMA_VERSION, ShardRun, cell_report, cell_report_path,
    finished, outcome_digest,
};
