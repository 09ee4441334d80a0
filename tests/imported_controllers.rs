//! Controllers from MATLAB `.fis` and fuzzylite `.fll` files: evaluated as fuzzylite does
//! (reference values computed once with pyfuzzylite 8.0.6 by
//! `scripts/fuzzylite_reference/make_fixtures.py`, for inputs inside, at and beyond the
//! range), compiled to a table within its stated bound, refused clearly where unsupported,
//! written back in both formats, and used by a scene.

use std::path::{Path, PathBuf};

use bevy_fuzzy_swarm::fuzzy::{
    Aggregation, Defuzzifier, FuzzySpec, Implication, ImportedSystem, Kind,
};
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
        let (out_lo, out_hi) = system.output.range;
        // The narrowest cell: 2⁻²⁰ of the compiled domain, three widths wide.
        let narrow = 3.0 * w / 1_048_576.0;
        // The staircase of a sampled defuzzifier: the output range over its samples.
        let sampled = system.kind == Kind::Mamdani && system.defuzzifier != Defuzzifier::Centroid;
        let step = if sampled { (out_hi - out_lo) / system.resolution as f64 } else { 0.0 };
        assert_eq!(compiled.step, step, "{name}");
        // Jumps are listed once each, in order (no fixture has two jumps close enough to be
        // merged, so this holds the order, not the merging).
        assert!(
            compiled.jumps.windows(2).all(|j| j[1] - j[0] > 2.0 * narrow),
            "{name}: {:?}",
            compiled.jumps
        );
        // The table spans the input range widened by its width on either side.
        let table = compiled.peaks.input();
        assert_eq!(
            (table[0], table[table.len() - 1]),
            ((lo - w) as f32, (hi + w) as f32),
            "{name}"
        );
        // The tolerance is 10⁻⁴ of the output's span: the output range for Mamdani, and for
        // Sugeno the larger of that and the values' own span over the compiled domain.
        let span: f64 = match system.kind {
            Kind::Mamdani => out_hi - out_lo,
            Kind::Sugeno => {
                let (a, b) = (0..=4000)
                    .map(|k| system.eval(lo - w + 3.0 * w * k as f64 / 4000.0))
                    .fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(v), b.max(v)));
                assert!(compiled.tolerance >= 1e-4 * (out_hi - out_lo), "{name}");
                (b - a).max(out_hi - out_lo)
            }
        };
        assert!(
            compiled.tolerance <= 1e-4 * span * (1.0 + 1e-12)
                && compiled.tolerance >= 1e-4 * span * 0.99,
            "{name}: tolerance {} for a span of {span}",
            compiled.tolerance
        );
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
        // A smooth curve needs few points: a few hundred here, jumps only where rules stop
        // firing (a wrong straight line between a cell's ends would refine every cell).
        if !sampled {
            assert!(
                compiled.peaks.input().len() < 1000 && compiled.jumps.len() <= 2,
                "{name}: {} points, {} jumps",
                compiled.peaks.input().len(),
                compiled.jumps.len()
            );
        }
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
    let sugeno_fis = std::fs::read_to_string(fixtures().join("sugeno_wtaver.fis")).unwrap();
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
            "line 12: DefuzzMethod='wtaver' is not supported here (centroid, bisector, mom, lom, som)",
        ),
        (
            sugeno_fis.replace("DefuzzMethod='wtaver'", "DefuzzMethod='centroid'"),
            "x.fis",
            "line 12: DefuzzMethod='centroid' is not supported here (wtaver, wtsum)",
        ),
        (format!("\n\njunk=1\n{fis}"), "x.fis", "line 3: text before the first [section]"),
        (
            fis.replace("NumInputs=1", "NumInputs 1"),
            "x.fis",
            "line 5: expected `Key=value`, got `NumInputs 1`",
        ),
        (
            fis.replace("Range=[-100 100]", "Range=[-100 0 100]"),
            "x.fis",
            "line 16: Range=[-100 0 100]: expected [min max] with min < max",
        ),
        (
            fis.replace("Range=[-100 100]", "Range=[100 -100]"),
            "x.fis",
            "line 16: Range=[100 -100]: expected [min max] with min < max",
        ),
        (
            fis.replace("Range=[-100 100]", "Range=[NaN 100]"),
            "x.fis",
            "line 16: Range=[NaN 100]: expected [min max] with min < max",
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
        (
            format!("{fll}RuleBlock: more\n  rule: if e is Z then f is Z\n"),
            "x.fll",
            "line 29: a second rule block: only one is supported",
        ),
        (
            fll.replace("range: -100 100", "range: -100 0 100"),
            "x.fll",
            "line 4: range -100 0 100: expected `min max` with min < max",
        ),
        (
            fll.replace("range: -100 100", "range: 100 -100"),
            "x.fll",
            "line 4: range 100 -100: expected `min max` with min < max",
        ),
        (
            fll.replace("range: -100 100", "range: nan 100"),
            "x.fll",
            "line 4: range nan 100: expected `min max` with min < max",
        ),
        (
            fll.replace("defuzzifier: Centroid 1000", "defuzzifier: Centroid 0"),
            "x.fll",
            "line 14: resolution `0` is not a positive whole number",
        ),
        (
            fll.replace("defuzzifier: Centroid 1000", "defuzzifier: Centroid Automatic"),
            "x.fll",
            "line 14: resolution `Automatic` is not a positive whole number",
        ),
        (
            fll.replace("term: Z Triangle -4 0 4", "term: Z Constant 0"),
            "x.fll",
            "line 9: the output mixes sets and Sugeno terms",
        ),
        (
            fll.replace("rule: if e is Z then f is Z", "rule: if x is Z then f is Z"),
            "x.fll",
            "line 27: rule `if x is Z then f is Z`: expected `if e is [not] TERM`",
        ),
        (
            fll.replace("rule: if e is Z then f is Z", "rule: if x is not Z then f is Z"),
            "x.fll",
            "line 27: rule `if x is not Z then f is Z`: expected `if e is [not] TERM`",
        ),
        (
            fll.replace("rule: if e is Z then f is Z", "rule: if e is Z then g is Z"),
            "x.fll",
            "line 27: rule `if e is Z then g is Z`: expected `then f is TERM [with WEIGHT]`",
        ),
        (
            fll.replace("rule: if e is Z then f is Z", "rule: if e is Z then g is Z with 0.5"),
            "x.fll",
            "line 27: rule `if e is Z then g is Z with 0.5`: expected `then f is TERM [with WEIGHT]`",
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

/// A `.fis` file without its methods takes MATLAB's defaults: implication `min`, aggregation
/// `max`, and `centroid` for Mamdani, `wtaver` for Sugeno.
#[test]
fn a_fis_file_without_its_methods_takes_matlabs_defaults() {
    for (name, defuzzifier) in [
        ("mamdani_centroid", Defuzzifier::Centroid),
        ("sugeno_wtaver", Defuzzifier::WeightedAverage),
    ] {
        let fis = std::fs::read_to_string(fixtures().join(format!("{name}.fis"))).unwrap();
        let bare: String =
            fis.lines().filter(|l| !l.contains("Method=")).map(|l| format!("{l}\n")).collect();
        assert_ne!(bare, fis);
        let system = ImportedSystem::parse(&bare, "bare.fis").unwrap();
        assert_eq!(system.defuzzifier, defuzzifier, "{name}");
        assert_eq!((system.implication, system.aggregation), (Implication::Min, Aggregation::Max));
    }
}

/// What fuzzylite writes besides a Mamdani system's own: a Sugeno defuzzifier's second word
/// (`TakagiSugeno`, `Automatic`: not a resolution), the rule block's `AlgebraicProduct` and
/// `AlgebraicSum` (kept for the export), and in a `.fis` rule an input term 0, MATLAB's
/// "any".
#[test]
fn fuzzylites_extra_words_and_matlabs_any_term_are_read() {
    let fll = std::fs::read_to_string(fixtures().join("sugeno_wtaver.fll")).unwrap();
    let plain = ImportedSystem::parse(&fll, "plain.fll").unwrap();
    let typed =
        fll.replace("defuzzifier: WeightedAverage", "defuzzifier: WeightedAverage Automatic");
    let typed = ImportedSystem::parse(&typed, "typed.fll").unwrap();
    assert_eq!(typed, plain);
    assert_eq!((plain.and_method.as_str(), plain.or_method.as_str()), ("min", "max"));
    let algebraic = fll
        .replace("conjunction: Minimum", "conjunction: AlgebraicProduct")
        .replace("disjunction: Maximum", "disjunction: AlgebraicSum");
    let algebraic = ImportedSystem::parse(&algebraic, "algebraic.fll").unwrap();
    assert_eq!((algebraic.and_method.as_str(), algebraic.or_method.as_str()), ("prod", "probor"));
    assert!(algebraic.to_fis().contains("AndMethod='prod'\nOrMethod='probor'"));
    let norms = |s: &ImportedSystem| {
        let fll = s.to_fll();
        ["conjunction", "disjunction"]
            .map(|k| fll.lines().find_map(|l| l.trim().strip_prefix(k)).map(str::to_string))
    };
    let written = [": AlgebraicProduct", ": AlgebraicSum"].map(|v| Some(v.to_string()));
    assert_eq!(norms(&algebraic), written);
    assert_eq!(norms(&plain), [": Minimum", ": Maximum"].map(|v| Some(v.to_string())));
    // Infinite shoulders as fuzzylite writes them.
    let shoulders = fll
        .replace("term: neg Trapezoid -2 -1.5 -0.8 0", "term: neg Trapezoid -inf -Inf -0.8 0")
        .replace("term: pos Trapezoid 0 0.8 1.5 2", "term: pos Trapezoid 0 0.8 inf Inf");
    let shoulders = ImportedSystem::parse(&shoulders, "shoulders.fll").unwrap();
    let ends = [0, 2].map(|k| shoulders.input.terms[k].shape.membership(1e300 * (k as f64 - 1.0)));
    assert_eq!(ends, [1.0, 1.0]);

    let fis = std::fs::read_to_string(fixtures().join("sugeno_wtaver.fis")).unwrap();
    let any = ImportedSystem::parse(&fis.replace("2, 2 (0.5) : 1", "0, 2 (0.5) : 1"), "any.fis");
    let any = any.unwrap();
    assert_eq!((any.rules[1].input, any.rules[1].negated), (None, false));
    let written =
        fll.replace("rule: if e is zero then f is flat", "rule: if e is any then f is flat");
    let written = ImportedSystem::parse(&written, "any.fll").unwrap();
    for x in [-1.0, -0.2, 0.0, 0.3, 1.2] {
        assert_eq!(any.eval(x), written.eval(x), "at {x}");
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

/// A built-in curve as a Sugeno system (`from_peaks`): one rule a peak, the curve itself over
/// the system's input range (the peaks' span widened by that span on either side), its
/// shoulders firing out to twice the span, and nothing beyond (the crate's 0).
#[test]
fn a_built_in_curve_is_the_sugeno_system_it_stands_for() {
    let curve =
        |input: Vec<f32>, output: Vec<f32>| FuzzySpec::Peaks { input, output }.build().unwrap();
    let peaks = curve(vec![-90.0, -30.0, 0.0, 20.0, 80.0], vec![-15.0, -5.0, 0.0, 5.0, 15.0]);
    let system = ImportedSystem::from_peaks(&peaks, "internal");
    assert_eq!((system.kind, system.defuzzifier), (Kind::Sugeno, Defuzzifier::WeightedAverage));
    assert_eq!((system.name.as_str(), system.rules.len()), ("internal", 5));
    assert_eq!(system.input.range, (-260.0, 250.0));
    assert_eq!(system.output.range, (-15.0, 15.0));
    // The sets a plot of the system draws: shoulders out to twice the span, triangles between.
    use bevy_fuzzy_swarm::fuzzy::Shape::{Trapezoid, Triangle};
    let sets: Vec<_> = system.input.terms.iter().map(|t| t.shape.clone()).collect();
    assert_eq!(
        sets,
        [
            Trapezoid(-430.0, -260.0, -90.0, -30.0),
            Triangle(-90.0, -30.0, 0.0),
            Triangle(-30.0, 0.0, 20.0),
            Triangle(0.0, 20.0, 80.0),
            Trapezoid(20.0, 80.0, 250.0, 420.0),
        ]
    );
    for k in 0..=510 {
        let u = -260.0 + f64::from(k);
        let (got, want) = (system.eval(u), f64::from(peaks.eval(u as f32)));
        assert!((got - want).abs() < 1e-4, "at {u}: {got} vs {want}");
    }
    // The shoulders reach 170 past the range, then nothing fires.
    for (u, want) in [(-429.0, -15.0), (419.0, 15.0), (-431.0, 0.0), (421.0, 0.0)] {
        assert!((system.eval(u) - want).abs() < 1e-9, "at {u}: {}", system.eval(u));
    }
    // A flat curve still has an output range of some width.
    let flat = ImportedSystem::from_peaks(&curve(vec![0.0, 10.0], vec![2.0, 2.0]), "flat");
    assert_eq!(flat.output.range, (2.0, 2.0 + 1e-6));
    assert_eq!(flat.eval(5.0), 2.0);
}

/// Every shape by fuzzylite's formula at its vertices, on its slopes, beyond its ends and
/// with infinite shoulders (the fixtures' shapes are all finite and their vertices distinct).
#[test]
fn each_shape_is_fuzzylites_at_its_vertices_and_shoulders() {
    use bevy_fuzzy_swarm::fuzzy::Shape::{self, *};
    let inf = f64::INFINITY;
    let e = std::f64::consts::E;
    // Widths other than 1 and 2, vertices other than 0: a mutated formula gives another value.
    let cases: &[(Shape, &[(f64, f64)])] = &[
        (
            Triangle(1.0, 3.0, 5.0),
            &[(0.9, 0.0), (1.0, 0.0), (2.0, 0.5), (3.0, 1.0), (4.5, 0.25), (5.0, 0.0), (5.1, 0.0)],
        ),
        // A vertical edge: at the vertex 1 (fuzzylite tests `x == b` before the slopes).
        (Triangle(0.0, 0.0, 1.0), &[(0.0, 1.0), (0.25, 0.75), (-1e-9, 0.0)]),
        (Triangle(0.0, 1.0, 1.0), &[(1.0, 1.0), (0.25, 0.25), (1.0 + 1e-9, 0.0)]),
        // An infinite vertex is a shoulder: 1 all the way out.
        (Triangle(-inf, 0.0, 1.0), &[(-1e12, 1.0), (-1.0, 1.0), (0.5, 0.5), (1.5, 0.0)]),
        (Triangle(-1.0, 0.0, inf), &[(1e12, 1.0), (1.0, 1.0), (-0.5, 0.5), (-1.5, 0.0)]),
        (
            Trapezoid(1.0, 3.0, 5.0, 9.0),
            &[
                (0.9, 0.0),
                (1.0, 0.0),
                (2.0, 0.5),
                (3.0, 1.0),
                (4.0, 1.0),
                (5.0, 1.0),
                (7.0, 0.5),
                (9.0, 0.0),
                (9.1, 0.0),
            ],
        ),
        (Trapezoid(0.0, 0.0, 1.0, 1.0), &[(0.0, 1.0), (1.0, 1.0), (-1e-9, 0.0), (1.0 + 1e-9, 0.0)]),
        (Trapezoid(-inf, -inf, 0.0, 2.0), &[(-1e12, 1.0), (1.0, 0.5), (2.5, 0.0)]),
        (Trapezoid(-inf, 0.0, 1.0, 2.0), &[(-1e12, 1.0), (-1.0, 1.0), (1.5, 0.5)]),
        (Trapezoid(-2.0, -1.0, 0.0, inf), &[(1e12, 1.0), (1.0, 1.0), (-1.5, 0.5), (-3.0, 0.0)]),
        (Gaussian { mean: 1.0, sd: 3.0 }, &[(1.0, 1.0), (4.0, e.powf(-0.5)), (-5.0, e.powf(-2.0))]),
        // The left Gaussian below c1, the right above c2, 1 between, their product where
        // they overlap (c1 > c2).
        (
            Gaussian2 { mean_a: 0.0, sd_a: 3.0, mean_b: 2.0, sd_b: 0.5 },
            &[(-3.0, e.powf(-0.5)), (0.0, 1.0), (1.0, 1.0), (2.0, 1.0), (3.0, e.powf(-2.0))],
        ),
        (
            Gaussian2 { mean_a: 2.0, sd_a: 1.0, mean_b: 0.0, sd_b: 2.0 },
            &[(1.0, e.powf(-0.5) * e.powf(-0.125)), (3.0, e.powf(-1.125)), (-1.0, e.powf(-4.5))],
        ),
        (
            Bell { center: 1.0, width: 2.0, slope: 3.0 },
            &[(1.0, 1.0), (3.0, 0.5), (-1.0, 0.5), (5.0, 1.0 / 65.0), (-3.0, 1.0 / 65.0)],
        ),
        (
            Sigmoid { inflection: 1.0, slope: 2.0 },
            &[(1.0, 0.5), (2.0, 1.0 / (1.0 + e.powf(-2.0))), (0.0, 1.0 / (1.0 + e.powf(2.0)))],
        ),
        (Sigmoid { inflection: 0.0, slope: -0.5 }, &[(4.0, 1.0 / (1.0 + e.powf(2.0)))]),
        (Constant(-3.0), &[(0.0, -3.0), (7.0, -3.0)]),
        (Linear(2.0, -1.0), &[(0.0, -1.0), (3.0, 5.0), (-2.0, -5.0)]),
    ];
    for (shape, points) in cases {
        for &(x, expected) in *points {
            let got = shape.membership(x);
            assert!((got - expected).abs() <= 1e-12, "{shape:?} at {x}: {got}, not {expected}");
        }
    }
    assert!(Constant(1.0).is_sugeno_output() && Linear(1.0, 0.0).is_sugeno_output());
    assert!(!Triangle(0.0, 1.0, 2.0).is_sugeno_output());
}

/// A `.fll` system written here: one input term `mid` over -1..1, two Sugeno outputs.
fn sugeno(rules: &str, defuzzifier: &str, default: &str) -> ImportedSystem {
    let text = format!(
        "Engine: small\nInputVariable: e\n  range: -10 10\n  term: mid Triangle -1 0 1\n\
         OutputVariable: f\n  range: -1 1\n  default: {default}\n  defuzzifier: {defuzzifier}\n\
         \x20 term: up Constant 1\n  term: down Constant -1\nRuleBlock: r\n{rules}"
    );
    ImportedSystem::parse(&text, "small.fll").unwrap_or_else(|e| panic!("{e}\n{text}"))
}

/// Where no rule fires the output is the file's `default:` when it is a number and 0
/// otherwise; an `any` rule fires everywhere at its weight; weights and `not` scale the
/// activations the weighted average and sum combine.
#[test]
fn defaults_any_rules_weights_and_negation_evaluate_as_fuzzylite_does() {
    let one = "  rule: if e is mid then f is up\n";
    let system = sugeno(one, "WeightedAverage", "0.25");
    assert_eq!(system.default, Some(0.25));
    assert_eq!(system.eval(5.0), 0.25);
    assert_eq!(system.eval(0.5), 1.0);
    assert_eq!(sugeno(one, "WeightedSum", "0.25").eval(5.0), 0.25);
    assert_eq!(sugeno(one, "WeightedSum", "0.25").eval(0.5), 0.5);
    assert_eq!(sugeno(one, "WeightedAverage", "nan").eval(5.0), 0.0);
    // `any` at 0.5 and `mid` at 1 − |e|: (0.5·1 + μ·(−1)) / (0.5 + μ), and the plain sum.
    let both = "  rule: if e is any then f is up with 0.5\n  rule: if e is mid then f is down\n";
    for (e, mid) in [(0.0, 1.0), (0.5, 0.5), (5.0, 0.0)] {
        let average = sugeno(both, "WeightedAverage", "nan").eval(e);
        assert!((average - (0.5 - mid) / (0.5 + mid)).abs() < 1e-12, "{e}: {average}");
        let sum = sugeno(both, "WeightedSum", "nan").eval(e);
        assert!((sum - (0.5 - mid)).abs() < 1e-12, "{e}: {sum}");
    }
    // `not mid` at 1 − μ, weighted 0.5: at e = 0.75, μ = 0.25.
    let negated =
        "  rule: if e is not mid then f is up with 0.5\n  rule: if e is mid then f is down\n";
    let got = sugeno(negated, "WeightedSum", "nan").eval(0.75);
    assert!((got - (0.5 * 0.75 - 0.25)).abs() < 1e-12, "{got}");
}

/// One small Mamdani system under every aggregation, implication and defuzzifier, and a rule
/// whose output set lies outside the output range: pyfuzzylite 8.0.6's values, written to
/// `combinations.json` with each case's `.fll` text by
/// `scripts/fuzzylite_reference/mamdani_combinations.py` (its NaN, written as null, is the
/// crate's 0).
#[test]
fn every_mamdani_combination_evaluates_as_fuzzylite_does() {
    let text = std::fs::read_to_string(fixtures().join("combinations.json")).unwrap();
    let cases: serde_json::Value = serde_json::from_str(&text).unwrap();
    let cases = cases.as_array().unwrap();
    // 3 aggregations × 2 implications × 5 defuzzifiers, and the 5 beyond the range.
    assert_eq!(cases.len(), 35);
    let mut nowhere = 0;
    for case in cases {
        let name = ["aggregation", "implication", "defuzzifier"].map(|k| case[k].as_str().unwrap());
        let fll = case["fll"].as_str().unwrap();
        let system = ImportedSystem::parse(fll, "combinations.fll")
            .unwrap_or_else(|e| panic!("{name:?}: {e}"));
        let inputs = case["inputs"].as_array().unwrap();
        let values = case["values"].as_array().unwrap();
        assert_eq!(inputs.len(), values.len());
        for (x, y) in inputs.iter().zip(values) {
            let x = x.as_f64().unwrap();
            let got = system.eval(x);
            let y = y.as_f64().unwrap_or_else(|| {
                nowhere += 1;
                0.0
            });
            assert!((got - y).abs() <= 1e-12, "{name:?} at {x}: {got}, fuzzylite {y}");
        }
    }
    // Only the rule beyond the range leaves fuzzylite without a value, under every defuzzifier.
    assert_eq!(nowhere, 15);
}

/// A Sugeno output that leaves its stated range (`2·e` over a range of ±1): the compiled
/// tolerance follows the values' own span over the compiled domain (±15 gives ±30), not the
/// range.
#[test]
fn a_sugeno_tables_tolerance_follows_its_values() {
    let text = "Engine: steep\nInputVariable: e\n  range: -5 5\n  term: all Trapezoid -20 -15 15 20\n\
                OutputVariable: f\n  range: -1 1\n  term: up Linear 2 0\n\
                RuleBlock: r\n  rule: if e is all then f is up\n";
    let system = ImportedSystem::parse(text, "steep.fll").unwrap();
    let compiled = system.compile().unwrap();
    assert!((compiled.tolerance - 1e-4 * 60.0).abs() < 1e-12, "{}", compiled.tolerance);
    assert_eq!(compiled.peaks.eval(15.0), 30.0);
    assert_eq!(compiled.peaks.eval(-12.5), -25.0);
}

/// Jumps closer than two of the narrowest cells (2⁻²⁰ of the compiled domain, here
/// 60 · 2⁻²⁰ ≈ 5.7 · 10⁻⁵) are listed once; farther ones, each. The curve is 1, −1 and 1
/// on three sets and 0 where none fires: between 1 and 1.00006 (adjacent cells, one jump),
/// between 5 and 5.00016 (three cells apart, two jumps), and beyond −1 and 7.
#[test]
fn jumps_closer_than_two_narrowest_cells_are_listed_once() {
    let text = "Engine: gaps\nInputVariable: e\n  range: -10 10\n  term: a Triangle -1 0 1\n\
                \x20 term: b Trapezoid 1.00006 1.5 4.5 5\n  term: c Triangle 5.00016 6 7\n\
                OutputVariable: f\n  range: -1 1\n  defuzzifier: WeightedAverage\n\
                \x20 term: up Constant 1\n  term: down Constant -1\nRuleBlock: r\n\
                \x20 rule: if e is a then f is up\n  rule: if e is b then f is down\n\
                \x20 rule: if e is c then f is up\n";
    let system = ImportedSystem::parse(text, "gaps.fll").unwrap();
    let compiled = system.compile().unwrap();
    let narrow = 60.0 / 1_048_576.0;
    let expected = [-1.0, 1.00003, 5.0, 5.00016, 7.0];
    assert_eq!(compiled.jumps.len(), expected.len(), "{:?}", compiled.jumps);
    for (got, want) in compiled.jumps.iter().zip(expected) {
        assert!((got - want).abs() <= 1.5 * narrow, "{:?}", compiled.jumps);
    }
}
