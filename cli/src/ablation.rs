//! The ablation behind `fuzzy-swarm compare --profiles`: each scene under the paper's profile,
//! under the crate's, and under the crate's with each departure from the paper switched back
//! alone (docs/MODEL.md §8 lists them, with the scene field each one is here).

use std::path::Path;

use bevy_fuzzy_swarm::report::CompareRow;
use bevy_fuzzy_swarm::scene::{DEFAULT_MAX_ROBOTS, Profile};

use crate::scene::AnyScene;
use serde_json::{Value, json};

/// One model of the ablation: its label in the table and the scene fields it sets.
pub struct Model {
    /// `paper`, `crate`, or `crate, ...` with the departure switched back.
    pub label: &'static str,
    /// Field paths (as `--set` and a sweep's `vary` write them) and their values.
    pub edits: Vec<(String, Value)>,
}

/// The models, in the table's order: the paper's profile, the crate's, then the crate's with
/// one departure switched back to the paper's form (the fields of docs/MODEL.md §8's last
/// column).
pub fn models() -> Vec<Model> {
    let model = |label, edits: &[(&str, Value)]| Model {
        label,
        edits: edits.iter().map(|(path, value)| (path.to_string(), value.clone())).collect(),
    };
    let zero_curve = json!({ "Peaks": { "input": [-1.0, 0.0], "output": [0.0, 0.0] } });
    vec![
        Model { label: "paper", edits: vec![crate::sweep::profile_edit(Profile::Paper)] },
        model("crate", &[]),
        model("crate, eq. 7 summed", &[("controllers.internal.sum", json!("Sum"))]),
        model("crate, one d* (eq. 15)", &[("controllers.avoidance.pair", json!("Fixed"))]),
        model("crate, eq. 14 as printed", &[("controllers.avoidance.distance", json!("Printed"))]),
        model("crate, v = f (eq. 2)", &[("actuation", json!("Velocity"))]),
        model("crate, no hold at goal", &[("controllers.goal.hold_at_goal", json!(false))]),
        model(
            "crate, points in open space",
            &[
                ("world.walls", json!(false)),
                ("routing", json!(false)),
                ("controllers.obstacle.sets", zero_curve),
            ],
        ),
    ]
}

/// Loads `path` as `model` has it: `sets` (a command line's `--set`) and then the model's
/// fields set over the file's, then validated; a scene of either dimension.
pub fn load_model(
    path: &Path,
    model: &Model,
    seed: Option<u64>,
    sets: &[(String, Value)],
) -> Result<AnyScene, String> {
    let edits: Vec<(String, Value)> = sets.iter().chain(&model.edits).cloned().collect();
    AnyScene::load(path, seed, DEFAULT_MAX_ROBOTS, &edits).map_err(|e| e.to_string())
}

/// Runs `scene` (loaded for `model`) with its own controller; the row's `controller` is the
/// model's label.
pub fn ablation_row(stem: &str, scene: &AnyScene, model: &Model) -> Result<CompareRow, String> {
    let row = scene.compare_row(stem, "scene")?;
    Ok(CompareRow { controller: model.label.to_string(), ..row })
}

/// `compare.md` of an ablation: a row a scene and model, with what passed, how many swarms
/// arrived (and the last when all did), the smallest clearance and the contacts of each kind.
pub fn ablation_markdown(rows: &[CompareRow]) -> String {
    let mut md = String::from(
        "| scene | model | passed | arrived | min clearance | inter | intra | obstacle | wall |\n\
         |---|---|---|---|---:|---:|---:|---:|---:|\n",
    );
    for r in rows {
        let arrived = r.arrived_at.iter().flatten().count();
        let last = r.arrived_at.iter().flatten().fold(f32::NAN, |a, &b| a.max(b));
        let arrivals = match arrived == r.arrived_at.len() && last.is_finite() {
            true => format!("{arrived}/{} (last {last:.1} s)", r.arrived_at.len()),
            false => format!("{arrived}/{}", r.arrived_at.len()),
        };
        md += &format!(
            "| {} | {} | {} | {arrivals} | {} | {} | {} | {} | {} |\n",
            r.scene,
            r.controller,
            if r.passed { "yes" } else { "no" },
            r.min_clearance_text(),
            r.inter,
            r.intra,
            r.obstacle,
            r.wall,
        );
    }
    md
}
