//! The runner's recording: rows streamed as the run goes, bounded copies for the plots.

use std::io::Write;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};

use bevy_fuzzy_swarm::report::{
    REPORT_SCHEMA_VERSION, Report, RunOptions, run_scene, run_scene_to,
};
use bevy_fuzzy_swarm::scene::SwarmScene;

/// Bytes the run has written so far.
static WRITTEN: AtomicUsize = AtomicUsize::new(0);
/// Bytes written when the run was half-way.
static AT_HALF: AtomicUsize = AtomicUsize::new(0);
static STEPS: AtomicU64 = AtomicU64::new(0);

struct Counting(Vec<u8>);

impl Write for Counting {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.extend_from_slice(buf);
        WRITTEN.fetch_add(buf.len(), Ordering::SeqCst);
        Ok(buf.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

fn at_half(step: u64, steps: u64) {
    STEPS.store(steps, Ordering::SeqCst);
    if step == steps / 2 {
        AT_HALF.store(WRITTEN.load(Ordering::SeqCst), Ordering::SeqCst);
    }
}

const SCENE: &str = r#"(
    name: "stream, \"quoted\"",
    time: (duration: 20.0, record_every: 1),
    swarms: [
        (name: "a,b", robots: 4, spawn: Grid(center: (200.0, 200.0), spacing: 40.0), goal: (1000.0, 1000.0)),
        (name: "c", robots: 4, spawn: Grid(center: (1000.0, 1000.0), spacing: 40.0), goal: (200.0, 200.0)),
    ],
)"#;

#[test]
fn trajectories_are_written_as_the_run_goes_and_the_plot_copies_are_bounded() {
    let scene = SwarmScene::parse(SCENE, "stream.ron").unwrap();
    let options = RunOptions { progress: Some(at_half), ..RunOptions::default() };
    let mut out = Counting(Vec::new());
    let run = run_scene_to(&scene, &options, &mut out).unwrap();
    let total = WRITTEN.load(Ordering::SeqCst);
    let half = AT_HALF.load(Ordering::SeqCst);
    // Half the rows were out when half the steps had run.
    assert!(half > total / 3 && half < 2 * total / 3, "{half} of {total} bytes at half-way");
    let text = String::from_utf8(out.0).unwrap();
    let steps = STEPS.load(Ordering::SeqCst);
    assert_eq!(text.lines().count() as u64, 1 + 8 * (steps + 1), "a header and 8 rows a step");
    assert_eq!(run.recording.rows, 8 * (steps + 1));
    // A name with a comma is one quoted field.
    assert!(text.lines().nth(1).unwrap().starts_with("0,\"a,b\",0,"), "{}", &text[..80]);
    // The plots' copies: every robot's path spans the run within the bound.
    for robots in &run.recording.paths {
        for path in robots {
            assert!(path.len() <= 257 && path.len() > 128, "{} points", path.len());
        }
    }
    assert!(run.recording.series.len() <= 2048);
    assert_eq!(run.recording.snapshots.len(), 5);
    // The last point of each path is the last state.
    assert_eq!(run.recording.paths[0][0].last().copied(), Some(run.recording.last[0][0].0));
}

#[test]
fn the_report_does_not_depend_on_where_the_rows_go() {
    let scene = SwarmScene::parse(SCENE, "stream.ron").unwrap();
    let a = run_scene(&scene, &RunOptions::default()).report;
    let b = run_scene_to(&scene, &RunOptions::default(), &mut Vec::new()).unwrap().report;
    assert_eq!(serde_json::to_string(&a).unwrap(), serde_json::to_string(&b).unwrap());
}

#[test]
fn the_report_reads_back_and_says_its_version() {
    let scene = SwarmScene::parse(SCENE, "stream.ron").unwrap();
    let report = run_scene(&scene, &RunOptions::default()).report;
    let json = serde_json::to_string_pretty(&report).unwrap();
    assert!(json.starts_with("{\n  \"schema_version\": 4,"), "{}", &json[..60]);
    let back: Report = serde_json::from_str(&json).unwrap();
    assert_eq!(back, report);
    assert_eq!(back.schema_version, REPORT_SCHEMA_VERSION);
}

/// A short scene of `n` one-robot swarms on a `w × h` field, crossing it.
fn many_swarms(n: usize, w: f32, h: f32) -> SwarmScene {
    let swarms: Vec<String> = (0..n)
        .map(|k| {
            let cols = (n as f32).sqrt().ceil() as usize;
            let x = w * (0.1 + 0.8 * (k % cols) as f32 / cols as f32);
            let y = h * (0.1 + 0.8 * (k / cols) as f32 / cols as f32);
            format!(
                "(name: \"s{k}\", robots: 1, spawn: Points([({x}, {y})]), goal: ({}, {}))",
                w - x,
                h - y
            )
        })
        .collect();
    let text = format!(
        "(name: \"plots\", world: (size: ({w}, {h})), time: (duration: 0.4), swarms: [{}])",
        swarms.join(",\n")
    );
    SwarmScene::parse(&text, "plots.ron").unwrap()
}

/// The plots at 1, 10 and 250 swarms on square, wide and tall fields: they draw, and each
/// picture has the field's shape.
#[test]
fn plots_draw_at_any_swarm_count_and_field_shape() {
    use fuzzy_swarm_cli::plots::{plot_metrics, plot_snapshots, plot_trajectories};
    let dir = std::env::temp_dir().join(format!("fuzzy-swarm-plots-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for n in [1, 10, 250] {
        for (w, h) in [(1200.0, 1200.0), (5000.0, 3000.0), (900.0, 3200.0)] {
            let scene = many_swarms(n, w, h);
            let run = run_scene(&scene, &RunOptions::default());
            let trajectories = dir.join(format!("t-{n}-{w}.png"));
            plot_trajectories(&trajectories, &scene, &run).unwrap();
            plot_snapshots(&dir.join(format!("s-{n}-{w}.png")), &scene, &run).unwrap();
            plot_metrics(&dir.join(format!("m-{n}-{w}.png")), &scene, &run).unwrap();
            let (pw, ph) = image::image_dimensions(&trajectories).unwrap();
            // The plotting area (less the label margins) has the field's aspect ratio.
            let ratio = ((pw - 100) as f32 / (ph - 90) as f32) / (w / h);
            assert!((ratio - 1.0).abs() < 0.01, "{n} swarms on {w}×{h}: {pw}×{ph}");
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}
