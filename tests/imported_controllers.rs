//! Controllers from MATLAB `.fis` and fuzzylite `.fll` files: evaluated as fuzzylite does
//! (reference values computed once with pyfuzzylite 8.0.6 by
//! `scripts/fuzzylite_reference/make_fixtures.py`, for inputs inside, at and beyond the
//! range), compiled to a table within its stated bound, refused clearly where unsupported,
//! written back in both formats, and used by a scene.

use std::path::{Path, PathBuf};

use bevy_fuzzy_swarm::fuzzy::{FuzzySpec, ImportedSystem, Kind};
use bevy_fuzzy_swarm::scene::SwarmScene;

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/fuzzy")
}

/// One system's reference: its name, output range and `(x, fuzzylite's y, or None where it
/// gives NaN)`.
type Reference = (String, (f64, f64), Vec<(f64, Option<f64>)>);

fn reference() -> Vec<Reference> {
    let text = std::fs::read_to_string(fixtures().join("reference.json")).unwrap();
    let json: serde_json::Value = serde_json::from_str(&text).unwrap();
    json.as_object()
        .unwrap()
        .iter()
        .map(|(name, v)| {
            let r = v["output_range"].as_array().unwrap();
            let range = (r[0].as_f64().unwrap(), r[1].as_f64().unwrap());
            let values = v["values"]
                .as_array()
                .unwrap()
                .iter()
                .map(|row| (row[0].as_f64().unwrap(), row[1].as_f64()))
                .collect();
            (name.clone(), range, values)
        })
        .collect()
}

#[test]
fn both_formats_evaluate_as_fuzzylite_does() {
    let reference = reference();
    assert_eq!(reference.len(), 7);
    for (name, (lo, hi), values) in &reference {
        for ext in ["fll", "fis"] {
            let system = ImportedSystem::load(fixtures().join(format!("{name}.{ext}"))).unwrap();
            let mut worst: f64 = 0.0;
            for &(x, expected) in values {
                let got = system.eval(x);
                match expected {
                    // Where no rule fires fuzzylite gives NaN; the crate gives 0 (no force).
                    None => assert_eq!(got, 0.0, "{name}.{ext} at {x}"),
                    Some(y) => worst = worst.max((got - y).abs()),
                }
            }
            // Mamdani: within 0.1 % of the output range (the issue asks 1 %); Sugeno: to
            // rounding.
            let bound = match system.kind {
                Kind::Mamdani => 1e-3 * (hi - lo),
                Kind::Sugeno => 1e-9,
            };
            eprintln!("{name}.{ext}: largest difference from fuzzylite {worst:e}");
            assert!(worst <= bound, "{name}.{ext}: off by {worst} (bound {bound})");
        }
    }
}

#[test]
fn the_compiled_table_keeps_its_bound_and_is_a_peaks_table() {
    for (name, _, _) in reference() {
        let system = ImportedSystem::load(fixtures().join(format!("{name}.fll"))).unwrap();
        let compiled = system.compile().unwrap();
        assert!(compiled.max_error <= compiled.tolerance, "{name}");
        let (lo, hi) = system.input.range;
        let w = hi - lo;
        let narrow = 3.0 * w / 1_048_576.0;
        // 4,001 inputs over the compiled domain, none of them the compile's check points.
        let mut worst: f64 = 0.0;
        for k in 0..=4000 {
            let x = lo - w + 3.0 * w * (k as f64 + 0.371) / 4001.0;
            if compiled.jumps.iter().any(|&j| (x - j).abs() <= 2.0 * narrow) {
                continue;
            }
            let err = (f64::from(compiled.peaks.eval(x as f32)) - system.eval(x)).abs();
            worst = worst.max(err);
        }
        // Between check points the error may exceed what was measured at them, but not by
        // much for these curves; f32 storage adds rounding.
        let slack = 2.0 * compiled.tolerance
            + compiled.step
            + 1e-5 * (1.0 + system.eval(lo).abs().max(system.eval(hi).abs()));
        eprintln!(
            "{name}: table of {} points, max_error {:e}, {} jumps, off by at most {worst:e} at 4,001 points",
            compiled.peaks.input().len(),
            compiled.max_error,
            compiled.jumps.len()
        );
        assert!(worst <= slack, "{name}: table off by {worst} (tolerance {})", compiled.tolerance);
        // Beyond the compiled domain the value is held.
        let far = compiled.peaks.eval((hi + 10.0 * w) as f32);
        assert_eq!(far, compiled.peaks.eval((hi + w) as f32), "{name}");
        // A curve that stops firing beyond its sets jumps there, and says so.
        if name.starts_with("mamdani_centroid") {
            assert!(
                compiled.jumps.iter().any(|&j| (j.abs() - 200.0).abs() < 1.0),
                "{:?}",
                compiled.jumps
            );
        }
    }
}

#[test]
fn a_scene_uses_a_system_from_a_file() {
    let dir = std::env::temp_dir().join(format!("fuzzy-swarm-import-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("controllers")).unwrap();
    std::fs::copy(fixtures().join("mamdani_centroid.fis"), dir.join("controllers/internal.fis"))
        .unwrap();
    std::fs::copy(fixtures().join("sugeno_wtaver.fll"), dir.join("controllers/avoid.fll")).unwrap();
    let scene = r#"(
        name: "imported",
        controllers: (
            internal: (desired_distance: 40.0, sets: Fis("controllers/internal.fis")),
            avoidance: (sets: Fll("controllers/avoid.fll")),
        ),
        swarms: [
            (name: "a", robots: 3, spawn: Grid(center: (200.0, 600.0), spacing: 40.0), goal: (1000.0, 600.0)),
        ],
    )"#;
    let path = dir.join("imported.ron");
    std::fs::write(&path, scene).unwrap();
    let scene = SwarmScene::load(&path).unwrap();
    let internal = &scene.controllers.internal.system;
    let exact = ImportedSystem::load(fixtures().join("mamdani_centroid.fis")).unwrap();
    for x in [-150.0f32, -37.5, 0.0, 12.0, 99.0] {
        let diff = f64::from(internal.eval(x)) - exact.eval(f64::from(x));
        assert!(diff.abs() < 2e-3, "{x}: {diff}");
    }
    assert_eq!(internal.source().map(|s| s.name.as_str()), Some("mamdani_centroid"));
    assert!(scene.controllers.avoidance.system.source().is_some());
    // A missing file and an unsupported one are the scene's errors, with file and line.
    std::fs::write(dir.join("controllers/two.fis"), two_inputs()).unwrap();
    for (sets, expected) in [
        ("Fis(\"controllers/none.fis\")", "cannot read the file"),
        ("Fis(\"controllers/two.fis\")", "line 22: a second input"),
        ("Fll(\"controllers/internal.fis\")", "a FLL system is a .fll file"),
    ] {
        let text = std::fs::read_to_string(&path)
            .unwrap()
            .replace("Fis(\"controllers/internal.fis\")", sets);
        let bad = dir.join("bad.ron");
        std::fs::write(&bad, text).unwrap();
        let err = SwarmScene::load(&bad).unwrap_err().to_string();
        assert!(err.contains("controllers.internal.sets") && err.contains(expected), "{err}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

fn two_inputs() -> String {
    std::fs::read_to_string(fixtures().join("mamdani_centroid.fis")).unwrap().replace(
        "[Output1]",
        "[Input2]\nName='x'\nRange=[0 1]\nNumMFs=1\nMF1='a':'trimf',[0 0.5 1]\n\n[Output1]",
    )
}

#[test]
fn unsupported_parts_are_refused_with_file_line_and_what() {
    let fis = std::fs::read_to_string(fixtures().join("mamdani_centroid.fis")).unwrap();
    let fll = std::fs::read_to_string(fixtures().join("mamdani_centroid.fll")).unwrap();
    let cases: Vec<(String, &str, &str)> = vec![
        (
            fis.replace("NumInputs=1", "NumInputs=2"),
            "x.fis",
            "line 5: NumInputs=2: only systems of one input",
        ),
        (
            fis.replace("'trimf',[-60 0 60]", "'pimf',[-60 0 60 70]"),
            "x.fis",
            "line 19: MF2: membership function `pimf` is not supported",
        ),
        (
            fis.replace("DefuzzMethod='centroid'", "DefuzzMethod='wtaver'"),
            "x.fis",
            "line 12: DefuzzMethod='wtaver' is not supported here",
        ),
        (
            fis.replace("Type='mamdani'", "Type='tsk'"),
            "x.fis",
            "line 3: Type='tsk' is not supported",
        ),
        (fis.replace("2, 2 (1) : 1", "2, 7 (1) : 1"), "x.fis", "line 32: rule output term 7"),
        (
            fll.replace("term: Z Triangle -60 0 60", "term: Z Triangle -60 0 60 0.5"),
            "x.fll",
            "line 7: term `Z`: a height",
        ),
        (
            fll.replace("rule: if e is Z then f is Z", "rule: if e is Z and x is N then f is Z"),
            "x.fll",
            "line 27: rule `if e is Z and x is N then f is Z`: `and` / `or` need two inputs",
        ),
        (
            fll.replace("defuzzifier: Centroid 1000", "defuzzifier: Tsukamoto"),
            "x.fll",
            "line 14: defuzzifier `Tsukamoto` is not supported",
        ),
        (
            format!("{fll}InputVariable: second\n  range: 0 1\n"),
            "x.fll",
            "line 29: a second input variable (`second`)",
        ),
        (fll.clone(), "x.txt", "ends in .fis (MATLAB) or .fll (fuzzylite)"),
    ];
    for (text, file, expected) in cases {
        let err = ImportedSystem::parse(&text, file).unwrap_err().to_string();
        assert!(
            err.starts_with(file) && err.contains(expected),
            "{file}: expected `{expected}`, got `{err}`"
        );
    }
}

#[test]
fn systems_round_trip_through_both_formats() {
    for (name, _, values) in reference() {
        let system = ImportedSystem::load(fixtures().join(format!("{name}.fll"))).unwrap();
        for (text, file) in [(system.to_fis(), "back.fis"), (system.to_fll(), "back.fll")] {
            let back = ImportedSystem::parse(&text, file)
                .unwrap_or_else(|e| panic!("{name}: {e}\n{text}"));
            for &(x, _) in &values {
                assert_eq!(back.eval(x), system.eval(x), "{name} through {file} at {x}");
            }
        }
    }
    // A built-in curve is the Sugeno system it stands for: exported, imported and compiled,
    // it evaluates as the original.
    let peaks = FuzzySpec::Peaks {
        input: vec![-90.0, -30.0, 0.0, 20.0, 80.0],
        output: vec![-15.0, -5.0, 0.0, 5.0, 15.0],
    }
    .build()
    .unwrap();
    let system = ImportedSystem::from_peaks(&peaks, "internal");
    for (text, file) in [(system.to_fis(), "internal.fis"), (system.to_fll(), "internal.fll")] {
        let compiled = ImportedSystem::parse(&text, file).unwrap().compile().unwrap();
        // The curve's span is 30: the tolerance is 3e-3, met at the check points; a kink
        // between them (a peak) adds at most a quarter.
        assert!((compiled.tolerance - 3e-3).abs() < 1e-9, "{}", compiled.tolerance);
        for k in 0..=200 {
            let u = -150.0 + 1.5 * k as f32;
            let (back, original) = (compiled.peaks.eval(u), peaks.eval(u));
            let off = f64::from((back - original).abs());
            assert!(off <= 1.25 * compiled.tolerance + 1e-5, "{file} at {u}: {back} vs {original}");
        }
    }
}
