//! The library behind the `fuzzy-swarm` command line: what the binary does besides parsing its
//! arguments, for tests and for tools that drive runs themselves.
//!
//! - [`ablation`]: the paper's form against the crate's, one departure at a time
//!   (`compare --profiles`).
//! - [`write`](mod@write): a run's output folder (`report.json`, `trajectories.csv`, the plots), written
//!   through a temporary folder so nothing is half-written.
//! - [`plots`]: the PNG plots of a run and of a scene's fuzzy systems.
//! - [`sweep`]: sweeps over seeds, controllers and scene fields, sharded for clusters, and their
//!   merged summary.
//!
//! The simulation itself (the plugin, scenes, headless runs and their [`Report`]) is
//! `bevy_fuzzy_swarm`'s.
//!
//! [`Report`]: bevy_fuzzy_swarm::report::Report

#![warn(missing_docs)]
#![deny(unsafe_code)]

pub mod ablation;
pub mod plots;
pub mod sweep;
pub mod write;

pub use write::{MANIFEST, remove_partial_output, run_and_write, write_files};
