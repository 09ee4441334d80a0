//! The sweep file and the cells it expands to.

use std::fmt;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use bevy_fuzzy_swarm::plugin::Steering;
use bevy_fuzzy_swarm::scene::{DEFAULT_MAX_ROBOTS, Problem, Profile, SceneError};

use crate::scene::AnyScene;

/// A sweep file as serde reads it (RON).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct SweepFile {
    name: String,
    scenes: Vec<PathBuf>,
    #[serde(default)]
    seeds: Option<Seeds>,
    #[serde(default)]
    controllers: Vec<SweepController>,
    #[serde(default, deserialize_with = "ordered_map")]
    vary: Vec<(String, Vec<ron::Value>)>,
}

/// A sweep's `seeds`: a count (`seeds: 8`, the seeds 0 to 7) or the seeds themselves
/// (`seeds: [1, 2]`).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(untagged)]
enum Seeds {
    Count(u64),
    List(Vec<u64>),
}

/// A map read in the file's order (the order of the varied fields is part of the cell order).
fn ordered_map<'de, D: serde::Deserializer<'de>>(
    d: D,
) -> Result<Vec<(String, Vec<ron::Value>)>, D::Error> {
    struct Ordered;
    impl<'de> serde::de::Visitor<'de> for Ordered {
        type Value = Vec<(String, Vec<ron::Value>)>;
        fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
            f.write_str("a map from scene field paths to lists of values")
        }
        fn visit_map<A: serde::de::MapAccess<'de>>(
            self,
            mut map: A,
        ) -> Result<Self::Value, A::Error> {
            let mut out: Vec<(String, Vec<ron::Value>)> = Vec::new();
            while let Some((key, values)) = map.next_entry::<String, Vec<ron::Value>>()? {
                if out.iter().any(|(k, _)| *k == key) {
                    return Err(serde::de::Error::custom(format!("`{key}` is varied twice")));
                }
                out.push((key, values));
            }
            Ok(out)
        }
    }
    d.deserialize_map(Ordered)
}

/// A controller a sweep runs each scene with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum SweepController {
    /// The scene's own `controller`.
    Scene,
    /// The fuzzy controller.
    Fuzzy,
    /// ORCA as RVO2 runs it (`--controller orca`).
    Orca,
    /// ORCA behind the plugin's actuation (`--controller orca-tracking`).
    OrcaTracking,
    /// The goal force only (`--controller none`).
    GoalOnly,
}

impl SweepController {
    /// The name in cell ids and the summary: `scene`, `fuzzy`, `orca`, `orca-tracking`, `none`.
    pub fn name(self) -> &'static str {
        match self {
            SweepController::Scene => "scene",
            SweepController::Fuzzy => "fuzzy",
            SweepController::Orca => "orca",
            SweepController::OrcaTracking => "orca-tracking",
            SweepController::GoalOnly => "none",
        }
    }

    /// What replaces the scene's controller (`None`: the scene's own), as the command line's
    /// `--controller NAME` would.
    pub fn controller(self) -> Option<Steering> {
        bevy_fuzzy_swarm::report::parse_controller(self.name())
    }
}

/// One run of a sweep: a scene, a seed, a controller and one value of each varied field.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Cell {
    /// Its place in the sweep's order (shard `k mod N` runs it).
    pub index: usize,
    /// Stable id, also the name of its report: `0007-three_swarms-fuzzy-s3`, with `-v1.0` (the
    /// index of each varied field's value) when fields are varied.
    pub id: String,
    /// The scene file as the sweep file names it.
    pub scene: PathBuf,
    /// The scene file's stem.
    pub stem: String,
    /// The seed (`None`: the scene's own).
    pub seed: Option<u64>,
    /// The controller.
    pub controller: SweepController,
    /// Each varied field and its value here, as RON text, in the sweep file's order.
    pub values: Vec<(String, String)>,
    /// The digest of the scene this cell runs, resolved with its seed, values and controller
    /// ([`AnyScene::scene_hash`]): a shard that finds another is refused, and `merge` sets
    /// aside a cell report of another.
    pub scene_hash: String,
}

/// A validated sweep: every cell's scene has been loaded with its edits.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// The sweep's name.
    pub name: String,
    /// The sweep file.
    pub file: PathBuf,
    /// Every cell, in order.
    pub cells: Vec<Cell>,
    /// The varied fields, in order.
    pub vary: Vec<String>,
    /// Scene paths as opened (relative to the sweep file's folder), by cell.
    paths: Vec<PathBuf>,
    /// The varied values as JSON (for the scene edit), by cell.
    edits: Vec<Vec<(String, serde_json::Value)>>,
}

/// Every problem of a sweep file, each with its line (where known) and field, listed as a
/// scene file's are (the same type: [`SceneError`]).
pub type SweepError = SceneError;

/// The 1-based line of the first occurrence of `needle` in `text`.
fn line_of(text: &str, needle: &str) -> Option<usize> {
    text.find(needle).map(|at| text[..at].matches('\n').count() + 1)
}

/// The problems found so far in one sweep file.
struct Problems<'a> {
    text: &'a str,
    found: Vec<Problem>,
}

impl Problems<'_> {
    /// A problem with `field`, at the line where `needle` first appears (as a field, `needle:`,
    /// where it is one: a sweep's name may hold the word).
    fn add(&mut self, needle: &str, field: impl Into<String>, message: impl Into<String>) {
        let line = line_of(self.text, &format!("{needle}:")).or_else(|| line_of(self.text, needle));
        self.found.push(Problem {
            line,
            column: None,
            field: field.into(),
            message: message.into(),
        });
    }
}

impl Sweep {
    /// Reads a sweep file, expands its cells and validates every cell's scene (so that a bad
    /// path or value is found before anything runs). Every problem is listed, with its field.
    pub fn load(path: impl AsRef<Path>) -> Result<Sweep, SweepError> {
        let file = path.as_ref().to_path_buf();
        let whole = |message: String| SceneError {
            file: file.clone(),
            problems: vec![Problem { line: None, column: None, field: String::new(), message }],
        };
        let text = std::fs::read_to_string(&file)
            .map_err(|e| whole(format!("cannot read the file: {e}")))?;
        let parsed: SweepFile = ron::Options::default()
            .with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME)
            .from_str(&text)
            .map_err(|e| SceneError {
                file: file.clone(),
                problems: vec![Problem {
                    line: Some(e.span.start.line),
                    column: Some(e.span.start.col),
                    field: String::new(),
                    message: e.code.to_string(),
                }],
            })?;
        let mut problems = Problems { text: &text, found: Vec::new() };
        if parsed.scenes.is_empty() {
            problems.add("scenes", "scenes", "names no scene");
        }
        let seeds: Vec<Option<u64>> = match &parsed.seeds {
            None => vec![None],
            Some(Seeds::Count(0)) => {
                problems.add("seeds", "seeds", "must be at least 1");
                Vec::new()
            }
            Some(Seeds::Count(n)) => (0..*n).map(Some).collect(),
            Some(Seeds::List(list)) => {
                if list.is_empty() {
                    problems.add("seeds", "seeds", "lists no seed");
                }
                if let Some(k) = (1..list.len()).find(|&k| list[..k].contains(&list[k])) {
                    problems.add("seeds", "seeds", format!("lists seed {} twice", list[k]));
                }
                list.iter().copied().map(Some).collect()
            }
        };
        let mut edits_of_key = Vec::new();
        for (key, values) in &parsed.vary {
            let (needle, field) = (format!("\"{key}\""), format!("vary.\"{key}\""));
            if values.is_empty() {
                problems.add(&needle, field, "is varied over no values");
                continue;
            }
            match values.iter().map(serde_json::to_value).collect::<Result<Vec<_>, _>>() {
                Ok(json) => edits_of_key.push((key.clone(), json, values)),
                Err(e) => problems.add(&needle, field, e.to_string()),
            }
        }
        let controllers = if parsed.controllers.is_empty() {
            vec![SweepController::Scene]
        } else {
            parsed.controllers.clone()
        };
        // Every combination of the varied values, the first field slowest.
        let mut combos: Vec<Vec<usize>> = vec![Vec::new()];
        for (_, json, _) in &edits_of_key {
            combos = combos
                .into_iter()
                .flat_map(|c| {
                    (0..json.len()).map(move |k| {
                        let mut c = c.clone();
                        c.push(k);
                        c
                    })
                })
                .collect();
        }
        let base = file.parent().unwrap_or(Path::new("")).to_path_buf();
        let mut sweep = Sweep {
            name: parsed.name.clone(),
            file: file.clone(),
            cells: Vec::new(),
            vary: parsed.vary.iter().map(|(k, _)| k.clone()).collect(),
            paths: Vec::new(),
            edits: Vec::new(),
        };
        for (i, scene) in parsed.scenes.iter().enumerate() {
            let path = base.join(scene);
            let stem =
                path.file_stem().map_or("scene".into(), |s| s.to_string_lossy().into_owned());
            let needle = scene.to_string_lossy().into_owned();
            // A file that cannot be read or parsed, once, without trying the values on it.
            if let Err(e) = Self::scene_with(&path, None, &[])
                && e.problems.iter().all(|p| p.field.is_empty())
            {
                problems.add(&needle, format!("scenes[{i}]"), e.to_string());
                continue;
            }
            // Each of this scene's errors once, however many combinations share it.
            let mut seen: Vec<String> = Vec::new();
            for &controller in &controllers {
                for combo in &combos {
                    let edits: Vec<(String, serde_json::Value)> = combo
                        .iter()
                        .zip(&edits_of_key)
                        .map(|(&k, (key, json, _))| (key.clone(), json[k].clone()))
                        .collect();
                    let values: Vec<(String, String)> = combo
                        .iter()
                        .zip(&edits_of_key)
                        .map(|(&k, (key, _, raw))| {
                            (key.clone(), ron::to_string(&raw[k]).unwrap_or_default())
                        })
                        .collect();
                    // The scene with these values must be valid (checked once per
                    // combination and controller, with the scene's own seed); a combination
                    // that fails is named once, under the first controller.
                    if let Err(e) = Self::scene_with(&path, None, &edits) {
                        let e = e.to_string();
                        if !seen.contains(&e) {
                            let with: Vec<String> =
                                values.iter().map(|(k, v)| format!("{k} = {v}")).collect();
                            // At the varied fields' line where the values are to blame.
                            match edits_of_key.first() {
                                None => problems.add(&needle, format!("scenes[{i}]"), e.clone()),
                                Some((key, _, _)) => problems.add(
                                    &format!("\"{key}\""),
                                    "vary",
                                    format!("{} with {}: {e}", scene.display(), with.join(", ")),
                                ),
                            }
                            seen.push(e);
                        }
                        continue;
                    }
                    for &seed in &seeds {
                        let index = sweep.cells.len();
                        let mut id = format!("{index:04}-{stem}-{}", controller.name());
                        if let Some(seed) = seed {
                            id.push_str(&format!("-s{seed}"));
                        }
                        if !combo.is_empty() {
                            let v: Vec<String> = combo.iter().map(usize::to_string).collect();
                            id.push_str(&format!("-v{}", v.join(".")));
                        }
                        sweep.cells.push(Cell {
                            index,
                            id,
                            scene: scene.clone(),
                            stem: stem.clone(),
                            seed,
                            controller,
                            values: values.clone(),
                            scene_hash: String::new(),
                        });
                        sweep.paths.push(path.clone());
                        sweep.edits.push(edits.clone());
                    }
                }
            }
        }
        if !problems.found.is_empty() {
            problems.found.sort_by_key(|p| (p.line.is_none(), p.line));
            return Err(SceneError { file, problems: problems.found });
        }
        sweep.hash_scenes()?;
        Ok(sweep)
    }

    /// Fills in each cell's [`Cell::scene_hash`]: its scene loaded with its seed, values and
    /// controller, as the report's provenance hashes it.
    fn hash_scenes(&mut self) -> Result<(), SweepError> {
        for k in 0..self.cells.len() {
            self.cells[k].scene_hash = self.scene(k)?.scene_hash();
        }
        Ok(())
    }

    /// Every cell under `profile` (`sweep --profile`): as if the sweep file varied `profile`
    /// over that one value before its other fields, so `plan.json` (every shard's) records
    /// it and a shard run under another profile is refused. Each scene and combination of
    /// values is validated again under it (once: the seeds of one are consecutive cells).
    pub fn with_profile(mut self, profile: Profile) -> Result<Sweep, SweepError> {
        let edit = profile_edit(profile);
        // The value as a sweep file varying `profile` would write it (`"Paper"`).
        let name = edit.1.as_str().unwrap_or_default().to_string();
        let value = ron::to_string(&ron::Value::String(name)).unwrap_or_default();
        self.vary.insert(0, "profile".into());
        for (k, cell) in self.cells.iter_mut().enumerate() {
            cell.values.insert(0, ("profile".into(), value.clone()));
            self.edits[k].insert(0, edit.clone());
            let validated =
                k > 0 && self.paths[k] == self.paths[k - 1] && self.edits[k] == self.edits[k - 1];
            if !validated && let Err(e) = Self::scene_with(&self.paths[k], None, &self.edits[k]) {
                let message = format!("{}: {e}", self.cells[k].scene.display());
                let problem =
                    Problem { line: None, column: None, field: "--profile".into(), message };
                return Err(SceneError { file: self.file.clone(), problems: vec![problem] });
            }
        }
        self.hash_scenes()?;
        Ok(self)
    }

    /// The scene of cell `index`, its seed and varied fields applied and validated.
    pub fn scene(&self, index: usize) -> Result<AnyScene, SceneError> {
        let mut scene =
            Self::scene_with(&self.paths[index], self.cells[index].seed, &self.edits[index])?;
        scene.set_controller(self.cells[index].controller.name());
        Ok(scene)
    }

    /// The scene at `path` with `seed` and `edits`, loaded in its dimension and validated.
    fn scene_with(
        path: &Path,
        seed: Option<u64>,
        edits: &[(String, serde_json::Value)],
    ) -> Result<AnyScene, SceneError> {
        AnyScene::load(path, seed, DEFAULT_MAX_ROBOTS, edits)
    }
}

/// A profile as the scene edit it is (`profile: Paper`), as `--profile` on `run`, `compare`
/// and `sweep` applies it.
pub fn profile_edit(profile: Profile) -> (String, serde_json::Value) {
    let variant = serde_json::to_value(profile).unwrap_or_default();
    ("profile".into(), variant)
}

/// Sets each `(path, value)` in a parsed scene file: the path names fields by their scene-file
/// names, list items by index (`swarms.1.robots`) or all of them (`swarms.*.robots`), and an
/// enum's fields under its variant (`swarms.0.spawn.Grid.spacing`). Any scene file type: the
/// plane's `SceneFile` or space's (`bevy_fuzzy_swarm3d`).
pub fn apply_edits<F: Serialize + serde::de::DeserializeOwned>(
    file: &mut F,
    edits: &[(String, serde_json::Value)],
) -> Result<(), String> {
    if edits.is_empty() {
        return Ok(());
    }
    let mut json = serde_json::to_value(&*file).map_err(|e| e.to_string())?;
    for (path, value) in edits {
        let segments: Vec<&str> = path.split('.').collect();
        set_path(&mut json, &segments, value).map_err(|e| format!("`{path}`: {e}"))?;
    }
    *file = serde_json::from_value(json).map_err(|e| e.to_string())?;
    Ok(())
}

fn set_path(
    at: &mut serde_json::Value,
    path: &[&str],
    value: &serde_json::Value,
) -> Result<(), String> {
    use serde_json::Value;
    let Some((&first, rest)) = path.split_first() else {
        *at = value.clone();
        return Ok(());
    };
    match at {
        Value::Object(fields) => {
            let names: Vec<String> = fields.keys().cloned().collect();
            let Some(field) = fields.get_mut(first) else {
                return Err(format!("no field `{first}` here (fields: {})", names.join(", ")));
            };
            set_path(field, rest, value)
        }
        Value::Array(items) if first == "*" => {
            items.iter_mut().try_for_each(|item| set_path(item, rest, value))
        }
        Value::Array(items) => {
            let n = items.len();
            let item =
                first.parse::<usize>().ok().and_then(|k| items.get_mut(k)).ok_or_else(|| {
                    format!("`{first}` is not an index of this list of {n} (or `*`)")
                })?;
            set_path(item, rest, value)
        }
        Value::Null => Err(format!("cannot go into `{first}`: the field above it is unset")),
        other => Err(format!("cannot go into `{first}`: the field above it is the value {other}")),
    }
}

/// Which cells a process runs: cell `k` belongs to shard `k mod count`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// This shard, `0..count`.
    pub index: usize,
    /// How many shards there are.
    pub count: usize,
}

impl Shard {
    /// Every cell.
    pub const ALL: Shard = Shard { index: 0, count: 1 };

    /// Parses `I/N`.
    pub fn parse(text: &str) -> Result<Shard, String> {
        let (i, n) = text.split_once('/').ok_or_else(|| format!("expected I/N, got `{text}`"))?;
        let (index, count) = (i.trim().parse::<usize>(), n.trim().parse::<usize>());
        match (index, count) {
            (Ok(index), Ok(count)) if count > 0 && index < count => Ok(Shard { index, count }),
            _ => Err(format!("expected I/N with 0 ≤ I < N, got `{text}`")),
        }
    }

    /// The shard a cluster job says this process is: `SLURM_ARRAY_TASK_ID` (less
    /// `SLURM_ARRAY_TASK_MIN` when set, so `--array=1-8` works as `0-7`) of
    /// `SLURM_ARRAY_TASK_COUNT`, or a Kubernetes Indexed Job's `JOB_COMPLETION_INDEX` of
    /// `shard_count`. `Ok(None)` when neither is set.
    pub fn from_env(
        shard_count: Option<usize>,
        var: impl Fn(&str) -> Option<String>,
    ) -> Result<Option<Shard>, String> {
        let number = |name: &str| -> Result<Option<usize>, String> {
            match var(name) {
                None => Ok(None),
                Some(v) => v
                    .trim()
                    .parse()
                    .map(Some)
                    .map_err(|_| format!("{name} is `{v}`, not a whole number")),
            }
        };
        if let Some(id) = number("SLURM_ARRAY_TASK_ID")? {
            let count = number("SLURM_ARRAY_TASK_COUNT")?
                .ok_or("SLURM_ARRAY_TASK_ID is set but SLURM_ARRAY_TASK_COUNT is not")?;
            let index = id
                .checked_sub(number("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0))
                .ok_or("SLURM_ARRAY_TASK_ID is below SLURM_ARRAY_TASK_MIN")?;
            return Shard::parse(&format!("{index}/{count}")).map(Some);
        }
        if let Some(index) = number("JOB_COMPLETION_INDEX")? {
            let count = shard_count.ok_or(
                "JOB_COMPLETION_INDEX is set (a Kubernetes Indexed Job): pass --shard-count N, \
                 N being the job's completions",
            )?;
            return Shard::parse(&format!("{index}/{count}")).map(Some);
        }
        Ok(None)
    }

    /// Whether cell `index` is this shard's.
    pub fn owns(self, index: usize) -> bool {
        index % self.count == self.index
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bevy_fuzzy_swarm::scene::SceneFile;

    fn file() -> SceneFile {
        let text = r#"(name: "t", swarms: [
            (name: "a", robots: 2, spawn: Grid(center: (100.0, 100.0), spacing: 40.0), goal: (500.0, 100.0)),
            (name: "b", robots: 3, spawn: Grid(center: (500.0, 100.0), spacing: 40.0), goal: (100.0, 100.0)),
        ])"#;
        ron::from_str(text).unwrap()
    }

    #[test]
    fn edits_reach_fields_items_all_items_and_enum_variants() {
        let mut f = file();
        let edits = [
            ("controllers.avoidance.safe_distance".to_string(), serde_json::json!(70.0)),
            ("swarms.1.robots".to_string(), serde_json::json!(5)),
            ("swarms.*.goal".to_string(), serde_json::json!([300.0, 300.0])),
            ("swarms.0.spawn.Grid.spacing".to_string(), serde_json::json!(25.0)),
            ("time.duration".to_string(), serde_json::json!(12)),
        ];
        apply_edits(&mut f, &edits).unwrap();
        assert_eq!(f.controllers.avoidance.safe_distance, Some(70.0));
        assert_eq!(f.swarms[1].robots, 5);
        assert!(f.swarms.iter().all(|s| s.goal == (300.0, 300.0)));
        assert!(matches!(
            f.swarms[0].spawn,
            bevy_fuzzy_swarm::scene::Spawn::Grid { spacing: 25.0, .. }
        ));
        assert_eq!(f.time.duration, 12.0);
    }

    #[test]
    fn a_wrong_path_says_where_it_went_wrong() {
        let bad = |path: &str, value: serde_json::Value| {
            apply_edits(&mut file(), &[(path.to_string(), value)]).unwrap_err()
        };
        let e = bad("controllers.avoidance.nope", 1.into());
        assert!(e.contains("no field `nope`") && e.contains("safe_distance"), "{e}");
        assert!(bad("swarms.7.robots", 1.into()).contains("not an index of this list of 2"));
        assert!(bad("name.x", 1.into()).contains("cannot go into `x`"));
        assert!(bad("swarms.0.robots", "many".into()).contains("many"));
    }

    #[test]
    fn shards_come_from_flags_slurm_and_kubernetes() {
        assert_eq!(Shard::parse("2/5"), Ok(Shard { index: 2, count: 5 }));
        assert!(Shard::parse("5/5").is_err() && Shard::parse("0/0").is_err());
        assert!(Shard::parse("x").is_err());
        fn env<'a>(vars: &'a [(&'a str, &'a str)]) -> impl Fn(&str) -> Option<String> + 'a {
            move |name: &str| vars.iter().find(|(k, _)| *k == name).map(|(_, v)| v.to_string())
        }
        let slurm = [
            ("SLURM_ARRAY_TASK_ID", "3"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
        ];
        assert_eq!(Shard::from_env(None, env(&slurm)), Ok(Some(Shard { index: 2, count: 4 })));
        assert!(Shard::from_env(None, env(&[("SLURM_ARRAY_TASK_ID", "3")])).is_err());
        let k8s = [("JOB_COMPLETION_INDEX", "1")];
        assert_eq!(Shard::from_env(Some(3), env(&k8s)), Ok(Some(Shard { index: 1, count: 3 })));
        assert!(Shard::from_env(None, env(&k8s)).unwrap_err().contains("--shard-count"));
        assert_eq!(Shard::from_env(Some(3), env(&[])), Ok(None));
        let owned: Vec<usize> = (0..10).filter(|&k| Shard { index: 1, count: 3 }.owns(k)).collect();
        assert_eq!(owned, [1, 4, 7]);
    }
}
