//! Running a shard's cells: in parallel, each single-threaded, skipping finished ones.

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use serde::Serialize;
use serde::de::DeserializeOwned;

use super::plan::{Cell, Shard, Sweep};
use bevy_fuzzy_swarm::report::{
    ClearanceReport, Provenance, REPORT_SCHEMA_VERSION, Report, Verdict, fnv1a,
};

/// `DIR/plan.json`: the sweep's name, varied fields and every cell (what `merge` reads).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Plan {
    /// The format's version.
    pub schema_version: u32,
    /// The sweep's name.
    pub name: String,
    /// The build that wrote it ([`build_id`](crate::build_id)): every shard must be run by
    /// it.
    pub build: String,
    /// The varied fields, in order.
    pub vary: Vec<String>,
    /// Every cell of the sweep (of every shard), with the digest of its scene.
    pub cells: Vec<Cell>,
}

impl Plan {
    /// Why a shard of `self` (the sweep as this process loaded it) may not write into a folder
    /// whose `plan.json` is `there`, if it may not: another sweep, another build, or a scene
    /// edited since, named with the field that differs.
    pub fn conflict(&self, there: &Plan) -> Option<String> {
        let ids = |p: &Plan| p.cells.iter().map(|c| c.id.clone()).collect::<Vec<_>>();
        if (there.schema_version, &there.name, &there.vary, ids(there))
            != (self.schema_version, &self.name, &self.vary, ids(self))
        {
            return Some(
                "holds another sweep (its plan.json names other cells); choose another --out"
                    .into(),
            );
        }
        if there.build != self.build {
            return Some(format!(
                "was planned by another build: plan.json's `build` is {}, this is {}; run every \
                 shard with one build, or choose another --out",
                there.build, self.build
            ));
        }
        let changed: Vec<(&Cell, &Cell)> = (there.cells.iter().zip(&self.cells))
            .filter(|(a, b)| a.scene_hash != b.scene_hash)
            .collect();
        let (old, new) = changed.first()?;
        let mut scenes: Vec<String> =
            changed.iter().map(|(_, b)| b.scene.display().to_string()).collect();
        scenes.dedup();
        Some(format!(
            "was planned with other scene contents: {} changed since (cell {}'s `scene_hash` is \
             {} in plan.json, {} now; {} cells differ); restore the scene, or choose another --out",
            scenes.join(", "),
            new.id,
            old.scene_hash,
            new.scene_hash,
            changed.len()
        ))
    }
}

/// The version of `plan.json` and `summary.json`: 2 since the plan records its build and each
/// cell's scene digest.
pub const SWEEP_SCHEMA_VERSION: u32 = 2;

/// What a shard did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ShardRun {
    /// Cells this shard owns.
    pub owned: usize,
    /// Cells run now.
    pub ran: usize,
    /// Cells found finished (a requeued shard resumes).
    pub skipped: usize,
    /// Cells that could not be run, with why.
    pub failed: Vec<(String, String)>,
    /// Stopped before every cell ran.
    pub interrupted: bool,
}

/// Where cell `id`'s report lives.
pub fn cell_report_path(out: &Path, id: &str) -> PathBuf {
    out.join("cells").join(format!("{id}.json"))
}

/// What the summary reads of a cell's report, in either dimension (a planar run's
/// `report.json` or a 3-D one's: they differ only in the positions of robots left behind).
#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
pub struct CellReport {
    /// The report's format version.
    pub schema_version: u32,
    /// The seed the run used.
    pub seed: u64,
    /// Its verdict.
    pub verdict: Verdict,
    /// Each swarm's arrival.
    pub swarms: Vec<CellSwarm>,
    /// The smallest inter-swarm clearance (no position in it: the same in either dimension).
    pub min_clearance: Option<ClearanceReport>,
    /// What produced it.
    pub provenance: Provenance,
    /// [`outcome_digest`] of the report.
    #[serde(skip)]
    pub outcome: String,
}

/// A swarm of a [`CellReport`].
#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
pub struct CellSwarm {
    /// When it arrived (`None`: never).
    pub arrived_at: Option<f32>,
}

impl CellReport {
    /// Reads a report of type `R` (the plane's or space's) from `text`.
    fn read<R: Serialize + DeserializeOwned>(text: &str) -> serde_json::Result<CellReport> {
        let value = serde_json::to_value(serde_json::from_str::<R>(text)?)?;
        let outcome = digest_of(value.clone());
        Ok(CellReport { outcome, ..serde_json::from_value(value)? })
    }
}

/// The digest of what a run produced: FNV-1a of its report (either dimension's) as JSON with
/// the seed and the provenance (which names the seed through the scene's digest) left out.
pub fn outcome_digest<R: Serialize>(report: &R) -> String {
    digest_of(serde_json::to_value(report).expect("a report is JSON"))
}

/// [`outcome_digest`] of a report already as JSON.
fn digest_of(mut value: serde_json::Value) -> String {
    if let Some(map) = value.as_object_mut() {
        map.remove("seed");
        map.remove("provenance");
    }
    format!("{:016x}", fnv1a(value.to_string().as_bytes()))
}

/// The report of a finished cell, if it is there and readable.
pub fn finished(out: &Path, id: &str) -> Option<CellReport> {
    cell_report(out, id).ok().flatten()
}

/// The report of cell `id`: `None` where it has none yet, an error naming the file where
/// its file cannot be read, is not a report (corrupt or truncated) or is of another schema.
/// A planar report is read as one first, then a 3-D one (a 3-D report whose every robot
/// arrived reads as either, to the same digest); where neither reads, the error is the one
/// that got further into the file.
pub fn cell_report(out: &Path, id: &str) -> Result<Option<CellReport>, String> {
    let path = cell_report_path(out, id);
    let text = match std::fs::read_to_string(&path) {
        Ok(text) => text,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(format!("{}: {e}", path.display())),
    };
    let report = CellReport::read::<Report>(&text)
        .or_else(|plane| {
            CellReport::read::<bevy_fuzzy_swarm3d::report::Report>(&text).map_err(|space| {
                let reach = |e: &serde_json::Error| (e.line(), e.column());
                if reach(&space) > reach(&plane) { space } else { plane }
            })
        })
        .map_err(|e| format!("{}: not a report: {e}", path.display()))?;
    if report.schema_version != REPORT_SCHEMA_VERSION {
        return Err(format!(
            "{}: schema_version {}, this fuzzy-swarm reads {REPORT_SCHEMA_VERSION}",
            path.display(),
            report.schema_version
        ));
    }
    Ok(Some(report))
}

/// Writes `text` to `path` through a temporary file beside it and a rename, so a reader (or a
/// shard killed halfway) never sees half a file.
fn write_atomic(path: &Path, text: &str) -> std::io::Result<()> {
    let tmp = path.with_extension(format!("tmp{}", std::process::id()));
    std::fs::write(&tmp, text)?;
    std::fs::rename(&tmp, path)
}

impl Sweep {
    /// The plan every shard writes (the same bytes from each).
    pub fn plan(&self) -> Plan {
        Plan {
            schema_version: SWEEP_SCHEMA_VERSION,
            name: self.name.clone(),
            build: crate::build_id(),
            vary: self.vary.clone(),
            cells: self.cells.clone(),
        }
    }

    /// Runs the cells of `shard` not already finished in `out`, over `jobs` threads, each
    /// run single-threaded; `done` is called after each cell (finished or skipped) with the
    /// count so far. Writes `out/plan.json` first (refusing a folder whose plan is another
    /// sweep's, another build's or one of other scene contents: [`Plan::conflict`]) and each
    /// cell's report to `out/cells/ID.json` as it finishes. `stop` ends the shard after the
    /// runs in progress (their reports are not written).
    pub fn run_shard(
        &self,
        out: &Path,
        shard: Shard,
        jobs: usize,
        stop: Option<&'static AtomicBool>,
        done: &(dyn Fn(usize, usize) + Sync),
    ) -> std::io::Result<ShardRun> {
        std::fs::create_dir_all(out.join("cells"))?;
        let plan =
            serde_json::to_string_pretty(&self.plan()).map_err(std::io::Error::other)? + "\n";
        let plan_path = out.join("plan.json");
        match std::fs::read_to_string(&plan_path) {
            Ok(existing) if existing != plan => {
                let why = match serde_json::from_str::<Plan>(&existing) {
                    Ok(there) => self.plan().conflict(&there).unwrap_or_else(|| {
                        "holds a plan.json written differently; choose another --out".into()
                    }),
                    Err(e) => format!("holds a plan.json this fuzzy-swarm cannot read ({e})"),
                };
                return Err(std::io::Error::other(format!("{} {why}", out.display())));
            }
            Ok(_) => {}
            Err(_) => write_atomic(&plan_path, &plan)?,
        }
        let owned: Vec<&Cell> = self.cells.iter().filter(|c| shard.owns(c.index)).collect();
        let mut result = ShardRun { owned: owned.len(), ..ShardRun::default() };
        let todo: Vec<&Cell> =
            owned.iter().copied().filter(|c| finished(out, &c.id).is_none()).collect();
        result.skipped = owned.len() - todo.len();
        let counted = AtomicUsize::new(result.skipped);
        done(result.skipped, owned.len());
        let next = AtomicUsize::new(0);
        let outcome = Mutex::new((0usize, Vec::new(), false));
        std::thread::scope(|scope| {
            for _ in 0..jobs.clamp(1, todo.len().max(1)) {
                scope.spawn(|| {
                    loop {
                        if stop.is_some_and(|s| s.load(Ordering::Relaxed)) {
                            outcome.lock().unwrap().2 = true;
                            return;
                        }
                        let k = next.fetch_add(1, Ordering::Relaxed);
                        let Some(cell) = todo.get(k) else { return };
                        let ran = self.run_cell(cell.index, out, stop);
                        let mut o = outcome.lock().unwrap();
                        match ran {
                            Ok(true) => o.0 += 1,
                            Ok(false) => o.2 = true,
                            Err(e) => o.1.push((cell.id.clone(), e)),
                        }
                        drop(o);
                        done(counted.fetch_add(1, Ordering::Relaxed) + 1, owned.len());
                    }
                });
            }
        });
        let (ran, failed, interrupted) = outcome.into_inner().unwrap();
        result.ran = ran;
        result.failed = failed;
        result.interrupted = interrupted;
        Ok(result)
    }

    /// Runs one cell and writes its report; `Ok(false)` when stopped first.
    fn run_cell(
        &self,
        index: usize,
        out: &Path,
        stop: Option<&'static AtomicBool>,
    ) -> Result<bool, String> {
        let cell = &self.cells[index];
        let scene = self.scene(index).map_err(|e| e.to_string())?;
        let report = scene.report_json(stop, crate::GIT_COMMIT.map(str::to_owned));
        let Some(json) = report else { return Ok(false) };
        let json = json.map_err(|e| e.to_string())? + "\n";
        write_atomic(&cell_report_path(out, &cell.id), &json)
            .map_err(|e| format!("cannot write its report: {e}"))?;
        Ok(true)
    }
}
