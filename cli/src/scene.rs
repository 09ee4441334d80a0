//! A scene file of either dimension: the world's size says which crate loads it (two
//! coordinates: `bevy_fuzzy_swarm`, three: `bevy_fuzzy_swarm3d`), and every command that runs
//! scenes (`run`, `check`, `compare`, `sweep`) goes through [`AnyScene`].

use std::path::Path;

use bevy_fuzzy_swarm::report::{self as plane_report, CompareRow};
use bevy_fuzzy_swarm::scene::{self as plane, SceneError};
use bevy_fuzzy_swarm3d::{report as space_report, scene as space};

/// A loaded and validated scene, planar or in space.
#[derive(Debug, Clone)]
pub enum AnyScene {
    /// A planar scene (`bevy_fuzzy_swarm`).
    Plane(plane::SwarmScene),
    /// A 3-D scene (`bevy_fuzzy_swarm3d`).
    Space(space::SwarmScene),
}

/// The `--set` edits of a command line or a sweep's varied values: field paths and values.
pub type Edits = [(String, serde_json::Value)];

impl AnyScene {
    /// Loads the scene at `path` in its dimension, with `seed` replacing the file's and `edits`
    /// applied before it is validated; a 3-D scene's errors in the plane's type (the same
    /// fields).
    pub fn load(
        path: &Path,
        seed: Option<u64>,
        max_robots: usize,
        edits: &Edits,
    ) -> Result<AnyScene, SceneError> {
        if crate::space::dimension_of(path) == 3 {
            let edit = |file: &mut space::SceneFile| crate::sweep::apply_edits(file, edits);
            let options = space::SceneOptions { max_robots, seed, edit: Some(&edit), read: None };
            return space::SwarmScene::load_with(path, &options)
                .map(AnyScene::Space)
                .map_err(crate::space::plane_error);
        }
        let edit = |file: &mut plane::SceneFile| crate::sweep::apply_edits(file, edits);
        let options = plane::SceneOptions { max_robots, seed, edit: Some(&edit), read: None };
        plane::SwarmScene::load_with(path, &options).map(AnyScene::Plane)
    }

    /// `"3-D, "` for a scene in space, `""` for a planar one (as `check` prints it).
    pub fn dimension_label(&self) -> &'static str {
        match self {
            AnyScene::Plane(_) => "",
            AnyScene::Space(_) => "3-D, ",
        }
    }

    /// What may go wrong in a run of it ([`plane::SwarmScene::warnings`]).
    pub fn warnings(&self) -> Vec<String> {
        match self {
            AnyScene::Plane(s) => s.warnings(),
            AnyScene::Space(s) => s.warnings(),
        }
    }

    /// Its swarms and robots.
    pub fn counts(&self) -> (usize, usize) {
        match self {
            AnyScene::Plane(s) => (s.swarms.len(), s.robot_count()),
            AnyScene::Space(s) => (s.swarms.len(), s.robot_count()),
        }
    }

    /// Its duration and physics step, which a run's step limit is checked against.
    pub fn duration_and_dt(&self) -> (f32, f32) {
        match self {
            AnyScene::Plane(s) => (s.time.duration, s.time.dt),
            AnyScene::Space(s) => (s.time.duration, s.time.dt),
        }
    }

    /// Its seed.
    pub fn seed(&self) -> u64 {
        match self {
            AnyScene::Plane(s) => s.seed,
            AnyScene::Space(s) => s.seed,
        }
    }

    /// Its digest as its report's provenance gives it (`Provenance::scene_hash`).
    pub fn scene_hash(&self) -> String {
        match self {
            AnyScene::Plane(s) => {
                let options = plane_report::RunOptions::default();
                plane_report::Provenance::of(s, &options).scene_hash
            }
            AnyScene::Space(s) => {
                let options = space_report::RunOptions::default();
                space_report::Provenance::of(s, &options).scene_hash
            }
        }
    }

    /// Replaces its controller with the one `name` names (`fuzzy`, `orca`, `orca-tracking`,
    /// `none`); any other name keeps the scene's own.
    pub fn set_controller(&mut self, name: &str) {
        match self {
            AnyScene::Plane(s) => {
                if let Some(steering) = plane_report::parse_controller(name) {
                    s.controller = steering;
                }
            }
            AnyScene::Space(s) => {
                if let Some(steering) = space_report::parse_controller(name) {
                    s.controller = steering;
                }
            }
        }
    }

    /// Its run under the controller `name` names (its own for any other name) as a row of
    /// `compare`; a 3-D row in the plane's type (the rows have the same fields, none of them
    /// a position).
    pub fn compare_row(&self, stem: &str, name: &str) -> Result<CompareRow, String> {
        match self {
            AnyScene::Plane(s) => {
                let controller = plane_report::parse_controller(name).unwrap_or(s.controller);
                Ok(plane_report::compare_row(stem, s, controller))
            }
            AnyScene::Space(s) => {
                let controller = space_report::parse_controller(name).unwrap_or(s.controller);
                let row = space_report::compare_row(stem, s, controller);
                in_plane(&row).map_err(|e| format!("{stem}: {e}"))
            }
        }
    }

    /// Its run, single-threaded, as `report.json`'s text with `git_commit` set; `None` when
    /// `stop` ended it first.
    pub fn report_json(
        &self,
        stop: Option<&'static std::sync::atomic::AtomicBool>,
        git_commit: Option<String>,
    ) -> Option<serde_json::Result<String>> {
        match self {
            AnyScene::Plane(s) => {
                let options = plane_report::RunOptions {
                    threads: Some(1),
                    stop,
                    ..plane_report::RunOptions::default()
                };
                let mut run = plane_report::run_scene(s, &options);
                run.report.provenance.git_commit = git_commit;
                (!run.interrupted).then(|| serde_json::to_string_pretty(&run.report))
            }
            AnyScene::Space(s) => {
                let options = space_report::RunOptions {
                    threads: Some(1),
                    stop,
                    ..space_report::RunOptions::default()
                };
                let mut run = space_report::run_scene(s, &options);
                run.report.provenance.git_commit = git_commit;
                (!run.interrupted).then(|| serde_json::to_string_pretty(&run.report))
            }
        }
    }
}

/// A value of one crate's type as the other crate's type of the same fields (a 3-D compare
/// row as the plane's), through JSON.
pub fn in_plane<T: serde::Serialize, U: serde::de::DeserializeOwned>(
    value: &T,
) -> serde_json::Result<U> {
    serde_json::from_value(serde_json::to_value(value)?)
}
