//! One module per command; each has its arguments (`Args`) and `run`, which returns the exit
//! code. What several commands share is here: `--set` edits, profiles, and Ctrl-C (scenes of
//! either dimension load through `fuzzy_swarm_cli::scene::AnyScene`).

use std::path::Path;
use std::sync::atomic::AtomicBool;

use bevy_fuzzy_swarm::scene::Profile;

pub mod check;
pub mod compare;
pub mod controllers;
pub mod merge;
pub mod run;
pub mod sweep;
pub mod view;

/// Set by Ctrl-C: a run stops after the current step and writes nothing; a sweep stops after
/// its running cells.
pub static STOP: AtomicBool = AtomicBool::new(false);

/// `--set PATH=VALUE` arguments as field paths and values (RON, as a sweep's `vary` takes).
fn parse_sets(sets: &[String]) -> Result<Vec<(String, serde_json::Value)>, String> {
    sets.iter()
        .map(|arg| {
            let (path, value) = arg
                .split_once('=')
                .ok_or_else(|| format!("error: --set {arg}: expected PATH=VALUE"))?;
            let value: ron::Value = ron::from_str(value)
                .map_err(|e| format!("error: --set {arg}: the value is not RON: {e}"))?;
            let value =
                serde_json::to_value(value).map_err(|e| format!("error: --set {arg}: {e}"))?;
            Ok((path.trim().to_string(), value))
        })
        .collect()
}

/// `--profile NAME` (`paper` or `crate`, as clap checked) as the profile it names.
fn profile_named(name: &str) -> Profile {
    Profile::from_name(name).unwrap_or_default()
}

/// `--profile NAME` as the scene edit it is (`profile: Paper`).
fn profile_edit(name: &str) -> (String, serde_json::Value) {
    fuzzy_swarm_cli::sweep::profile_edit(profile_named(name))
}

/// The scene file's name without `.ron`: the name of its output folder.
fn stem_of(path: &Path) -> String {
    path.file_stem().map_or("scene".into(), |s| s.to_string_lossy().into_owned())
}
