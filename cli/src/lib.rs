//! The library behind the `fuzzy-swarm` command line: what the binary does besides parsing its
//! arguments, for tests and for tools that drive runs themselves.
//!
//! - [`ablation`]: the paper's form against the crate's, one departure at a time
//!   (`compare --profiles`).
//! - [`write`](mod@write): a run's output folder (`report.json`, `trajectories.csv`,
//!   `metrics.csv`, `scene.resolved.ron`, the plots), written through a temporary folder so
//!   nothing is half-written.
//! - [`plots`]: the plots of a run and of a scene's fuzzy systems, PNG or SVG.
//! - [`sweep`]: sweeps over seeds, controllers and scene fields, sharded for clusters, and their
//!   merged summary.
//! - [`scene`]: a scene file of either dimension, loaded by the crate of its dimension.
//! - [`space`]: 3-D scenes (`bevy_fuzzy_swarm3d`): which dimension a scene file is in, and a
//!   3-D run's folder.
//!
//! The simulation itself (the plugin, scenes, headless runs and their [`Report`]) is
//! `bevy_fuzzy_swarm`'s.
//!
//! [`Report`]: bevy_fuzzy_swarm::report::Report

#![warn(missing_docs)]
#![deny(unsafe_code)]

pub mod ablation;
pub mod plots;
pub mod scene;
pub mod space;
pub mod sweep;
pub mod write;

pub use write::{MANIFEST, WriteOptions, remove_partial_output, run_and_write, write_files};

/// The commit this program was built from (`git rev-parse HEAD`, `-dirty` where tracked files
/// differed from it), where the build knew it: the reports' `provenance.git_commit`.
pub const GIT_COMMIT: Option<&str> = option_env!("FUZZY_SWARM_GIT_COMMIT");

/// This build as `plan.json` records it: the crate's version and, where known, its commit.
pub fn build_id() -> String {
    build_id_of(env!("CARGO_PKG_VERSION"), GIT_COMMIT)
}

/// A build as `plan.json` records it: `0.1.0 (COMMIT)`, or the version alone.
pub fn build_id_of(version: &str, commit: Option<&str>) -> String {
    match commit {
        Some(commit) => format!("{version} ({commit})"),
        None => version.to_string(),
    }
}
