use approx::assert_relative_eq;
use proptest::prelude::*;

use super::*;

fn reference() -> Peaks {
    FuzzySpec::Uniform { sets: 5, input: (-100.0, 100.0), output: (-20.0, 20.0) }.build().unwrap()
}

#[test]
fn uniform_reference_values_of_design() {
    let f = reference();
    assert_eq!(f.input(), &[-100.0, -50.0, 0.0, 50.0, 100.0]);
    assert_eq!(f.output(), &[-20.0, -10.0, 0.0, 10.0, 20.0]);
    assert_relative_eq!(f.eval(-75.0), -15.0);
    assert_relative_eq!(f.eval(33.0), 6.6, epsilon = 1e-5);
    assert_relative_eq!(f.eval(130.0), 20.0);
    assert_relative_eq!(f.eval(-1e30), -20.0);
    assert_relative_eq!(f.eval(f32::INFINITY), 20.0);
}

#[test]
fn non_uniform_partition_by_hand() {
    // Peaks -90, -30, 0, 20, 80 with consequents -15, -5, 0, 5, 15.
    let f =
        Peaks::new(vec![-90.0, -30.0, 0.0, 20.0, 80.0], vec![-15.0, -5.0, 0.0, 5.0, 15.0]).unwrap();
    let general = f.to_system();
    // (u, by hand): -60 is halfway from -90 to -30: (-15 - 5)/2; -10 is 2/3 of the way from
    // -30 to 0: -5/3; 10 is halfway from 0 to 20: 2.5; 50 halfway from 20 to 80: 10;
    // 35 a quarter of the way from 20 to 80: 5 + 10/4; outside: shoulders.
    let cases = [
        (-200.0, -15.0),
        (-90.0, -15.0),
        (-60.0, -10.0),
        (-30.0, -5.0),
        (-10.0, -5.0 / 3.0),
        (0.0, 0.0),
        (10.0, 2.5),
        (35.0, 7.5),
        (50.0, 10.0),
        (80.0, 15.0),
        (1000.0, 15.0),
    ];
    for (u, expected) in cases {
        assert_relative_eq!(f.eval(u), expected, epsilon = 1e-5);
        assert_relative_eq!(general.eval(u), expected, epsilon = 1e-5);
    }
}

#[test]
fn segment_linearization_formula_matches() {
    // The paper's closed form for segment k: ((a1 - a0) u + a0 u1 - a1 u0) / (u1 - u0).
    let f = Peaks::new(
        vec![-32.0, -16.0, -6.0, 0.0, 6.0, 16.0, 32.0],
        vec![-60.0, -30.0, -10.0, 0.0, 4.0, 8.0, 12.0],
    )
    .unwrap();
    let (u, a) = (f.input(), f.output());
    for k in 0..u.len() - 1 {
        for s in 0..=10 {
            let x = u[k] + (u[k + 1] - u[k]) * s as f32 / 10.0;
            let paper =
                ((a[k + 1] - a[k]) * x + a[k] * u[k + 1] - a[k + 1] * u[k]) / (u[k + 1] - u[k]);
            assert_relative_eq!(f.eval(x), paper, epsilon = 1e-4);
        }
    }
}

#[test]
fn validation_errors_are_typed() {
    assert_eq!(Peaks::new(vec![0.0], vec![1.0]), Err(FuzzyError::TooFewSets { count: 1 }));
    assert_eq!(
        Peaks::new(vec![0.0, 1.0], vec![1.0]),
        Err(FuzzyError::LengthMismatch { input: 2, output: 1 })
    );
    assert_eq!(
        Peaks::new(vec![0.0, 2.0, 2.0], vec![0.0, 1.0, 2.0]),
        Err(FuzzyError::NotIncreasing { index: 2, previous: 2.0, value: 2.0 })
    );
    assert!(matches!(
        Peaks::new(vec![0.0, f32::NAN], vec![0.0, 1.0]),
        Err(FuzzyError::NonFinite { what: "input", index: 1, .. })
    ));
    assert!(matches!(
        Peaks::new(vec![0.0, 1.0], vec![f32::INFINITY, 1.0]),
        Err(FuzzyError::NonFinite { what: "output", index: 0, .. })
    ));
    assert!(matches!(
        FuzzySpec::Uniform { sets: 3, input: (5.0, 5.0), output: (0.0, 1.0) }.build(),
        Err(FuzzyError::EmptyRange { what: "input", .. })
    ));
    assert!(matches!(
        FuzzySpec::Uniform { sets: 1, input: (0.0, 5.0), output: (0.0, 1.0) }.build(),
        Err(FuzzyError::TooFewSets { count: 1 })
    ));
    let degenerate =
        FuzzyRule { input: Membership::Triangle { left: 1.0, peak: 0.0, right: 2.0 }, output: 0.0 };
    let fine =
        FuzzyRule { input: Membership::RightShoulder { left: 0.0, top_start: 1.0 }, output: 1.0 };
    assert!(matches!(
        FuzzySystem::new(vec![fine, degenerate], 0.0),
        Err(FuzzyError::DegenerateSet { index: 1, .. })
    ));
    let point =
        FuzzyRule { input: Membership::Triangle { left: 1.0, peak: 1.0, right: 1.0 }, output: 0.0 };
    assert!(matches!(
        FuzzySystem::new(vec![fine, point], 0.0),
        Err(FuzzyError::DegenerateSet { index: 1, .. })
    ));
    // Every error is a plain sentence.
    assert!(
        FuzzyError::NotIncreasing { index: 2, previous: 2.0, value: 2.0 }
            .to_string()
            .contains("strictly increasing")
    );
}

#[test]
fn general_system_with_trapezoids_and_no_fire_value() {
    let rules = vec![
        FuzzyRule {
            input: Membership::Trapezoid { left: 0.0, left_top: 1.0, right_top: 2.0, right: 3.0 },
            output: 10.0,
        },
        FuzzyRule {
            input: Membership::Triangle { left: 5.0, peak: 6.0, right: 7.0 },
            output: 20.0,
        },
    ];
    let f = FuzzySystem::new(rules.clone(), -2.5).unwrap();
    assert_eq!((f.rules(), f.no_fire()), (&rules[..], -2.5));
    assert_relative_eq!(f.eval(1.5), 10.0);
    assert_relative_eq!(f.eval(6.5), 20.0);
    // In the gap between the sets nothing fires: the documented no-fire value.
    assert_relative_eq!(f.eval(4.0), -2.5);
    assert_relative_eq!(f.eval(f32::NAN), -2.5);
    // Overlapping sets average by degree: at 2.5 the trapezoid fires 0.5, nothing else.
    assert_relative_eq!(f.eval(2.5), 10.0);
}

#[test]
fn nan_input_gives_no_force() {
    assert_eq!(reference().eval(f32::NAN), 0.0);
}

#[test]
fn spec_reads_from_ron_and_rejects_unknown_fields() {
    let spec: FuzzySpec =
        ron::from_str("Uniform(sets: 4, input: (0.0, 600.0), output: (0.0, 40.0))").unwrap();
    assert_relative_eq!(spec.build().unwrap().eval(300.0), 20.0);
    assert!(
        ron::from_str::<FuzzySpec>(
            "Uniform(sets: 4, input: (0.0, 1.0), output: (0.0, 1.0), extra: 1)"
        )
        .is_err()
    );
}

#[test]
fn uniform_with_two_sets_is_its_two_end_points() {
    let two =
        FuzzySpec::Uniform { sets: 2, input: (0.0, 10.0), output: (-1.0, 3.0) }.build().unwrap();
    assert_eq!((two.input(), two.output()), (&[0.0, 10.0][..], &[-1.0, 3.0][..]));
    assert!(matches!(
        FuzzySpec::Uniform { sets: 0, input: (0.0, 5.0), output: (0.0, 1.0) }.build(),
        Err(FuzzyError::TooFewSets { count: 0 })
    ));
}

#[test]
fn a_curve_of_up_to_ramps_plus_one_peaks_has_its_ramps() {
    for m in 2..=RAMPS + 2 {
        let input: Vec<f32> = (0..m).map(|k| 10.0 * k as f32).collect();
        let output: Vec<f32> = (0..m).map(|k| ((k * 7) % 5) as f32 - 2.0).collect();
        let f = Peaks::new(input, output).unwrap();
        let ramps = f.ramps();
        assert_eq!(ramps.is_some(), m <= RAMPS + 1, "{m} peaks");
        if let Some(r) = ramps {
            for u in [-5.0, 0.0, 3.0, 10.0, 47.5, 10.0 * (m - 1) as f32, 1e4] {
                assert_relative_eq!(r.eval(u), f.eval(u), epsilon = 1e-5);
            }
        }
    }
}

#[test]
fn a_system_in_a_file_is_read_through_the_reader_and_its_extension_checked() {
    let fll = include_str!("../../tests/fixtures/fuzzy/sugeno_wtaver.fll");
    let fis = include_str!("../../tests/fixtures/fuzzy/sugeno_wtaver.fis");
    let read = |path: &std::path::Path| match path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .as_deref()
    {
        Some("fll") => Ok(fll.to_string()),
        Some("fis") => Ok(fis.to_string()),
        _ => Err(format!("{}: no such file", path.display())),
    };
    let peaks = |x: f32| FuzzySpec::Peaks { input: vec![0.0, x], output: vec![0.0, 1.0] };
    assert_eq!(peaks(1.0).file(), None);
    for spec in [FuzzySpec::Fll("c/a.fll".into()), FuzzySpec::Fis("c/a.FIS".into())] {
        let built = spec.build_with(&read).unwrap();
        assert!(built.source().is_some(), "{spec:?}");
        assert!(matches!(spec.build(), Err(FuzzyError::Import { .. })), "{spec:?}");
    }
    assert!(FuzzySpec::Fll("c/a.fll".into()).file().unwrap().ends_with("c/a.fll"));
    assert!(FuzzySpec::Fis("c/a.fis".into()).file().unwrap().ends_with("c/a.fis"));
    // A system in the other format's file is refused, naming the file.
    for (spec, expected) in [
        (FuzzySpec::Fll("c/a.fis".into()), "c/a.fis: a FLL system is a .fll file"),
        (FuzzySpec::Fis("c/a.fll".into()), "c/a.fll: a FIS system is a .fis file"),
    ] {
        let err = spec.build_with(&read).unwrap_err().to_string();
        assert!(err.contains(expected), "{err}");
    }
    // The reader's error is the message; a table spec never calls it.
    let err = FuzzySpec::Fll("c/a.txt".into()).build_with(&read).unwrap_err().to_string();
    assert!(err.contains("c/a.txt: no such file"), "{err}");
    assert_eq!(peaks(2.0).build_with(&|_| unreachable!()).unwrap().input(), &[0.0, 2.0]);
}

#[test]
fn an_edit_through_reflection_takes_effect_on_refresh_and_a_bad_one_is_refused() {
    use bevy::reflect::{GetPath, Reflect};
    let edit = |p: &mut Peaks, input: Vec<f32>| {
        *p.as_reflect_mut().path_mut::<Vec<f32>>("input").unwrap() = input;
    };
    let mut p = Peaks::new(vec![0.0, 10.0], vec![0.0, 1.0]).unwrap();
    assert_eq!(p.domain(), (0.0, 10.0));
    assert!(!p.refresh().unwrap(), "nothing was edited");
    edit(&mut p, vec![0.0, 20.0]);
    assert_eq!(p.eval(10.0), 1.0, "an edit waits for refresh");
    assert!(p.refresh().unwrap());
    assert_eq!((p.eval(10.0), p.domain(), p.input()), (0.5, (0.0, 20.0), &[0.0, 20.0][..]));
    assert!(!p.refresh().unwrap(), "refreshed already");
    edit(&mut p, vec![5.0, 5.0]);
    assert!(matches!(p.refresh(), Err(FuzzyError::NotIncreasing { index: 1, .. })));
    assert_eq!((p.eval(10.0), p.domain()), (0.5, (0.0, 20.0)), "the last valid curve is kept");
    assert_eq!(p.as_reflect().path::<Vec<f32>>("input").unwrap(), &vec![5.0, 5.0]);
}

/// The partition whose first peak is `start` and whose next peaks follow `gaps` apart.
fn from_gaps(start: f32, gaps: Vec<f32>, output: Vec<f32>) -> Peaks {
    let mut input = vec![start];
    for gap in gaps {
        input.push(input.last().unwrap() + gap);
    }
    Peaks::new(input, output).unwrap()
}

/// A random Peaks partition: 2 to 13 strictly increasing peaks (so both the inline lookup,
/// up to `LOOKUP_PEAKS`, and the general path) and finite consequents.
fn partition() -> impl Strategy<Value = Peaks> {
    (2usize..14)
        .prop_flat_map(|m| {
            (
                -1000.0f32..1000.0,
                prop::collection::vec(0.01f32..300.0, m - 1),
                prop::collection::vec(-500.0f32..500.0, m),
            )
        })
        .prop_map(|(start, gaps, output)| from_gaps(start, gaps, output))
}

/// A long partition, as a compiled `.fis` / `.fll` table is: 33 to 400 peaks (past
/// `Buckets::FROM`, so evaluation goes through the buckets), gaps from 0.01 to 300 mixed,
/// or all under 1 (a dense table: many buckets a unit, on either side of zero).
fn long_partition() -> impl Strategy<Value = Peaks> {
    (33usize..400)
        .prop_flat_map(|m| {
            (
                -1000.0f32..1000.0,
                prop_oneof![
                    prop::collection::vec(prop_oneof![0.01f32..1.0, 1.0f32..300.0], m - 1),
                    prop::collection::vec(0.01f32..1.0, m - 1),
                ],
                prop::collection::vec(-500.0f32..500.0, m),
            )
        })
        .prop_map(|(start, gaps, output)| from_gaps(start, gaps, output))
}

/// `f(u)` with the segment found by scanning every peak: eval's arithmetic, no lookup.
fn by_scan(f: &Peaks, u: f32) -> f32 {
    let (input, output) = (f.input(), f.output());
    let m = input.len();
    if u.is_nan() {
        return 0.0;
    }
    if u <= input[0] {
        return output[0];
    }
    if u >= input[m - 1] {
        return output[m - 1];
    }
    let k = (1..m - 1).filter(|&k| input[k] <= u).count();
    let slope = (output[k + 1] - output[k]) / (input[k + 1] - input[k]);
    output[k] + slope * (u - input[k])
}

#[test]
fn compiled_tables_find_the_segment_beside_every_peak() {
    // Evenly spaced tables, as the importer compiles them: every peak sits where a bucket
    // nominally starts, so rounding decides the bucket of the values just beside it.
    for m in [33, 101, 305, 365, 1001] {
        for (start, width) in
            [(0.0, 1.0), (-1000.0, 30.0), (-3.7, 0.9), (12.5, 700.0), (-250.0, 500.0)]
        {
            let input: Vec<f32> =
                (0..m).map(|k| start + width * k as f32 / (m - 1) as f32).collect();
            let output: Vec<f32> = (0..m).map(|k| ((k * 37) % 23) as f32 * 40.0 - 450.0).collect();
            let f = Peaks::new(input, output).unwrap();
            for &p in f.input() {
                for u in [p.next_down(), p, p.next_up()] {
                    assert_eq!(
                        f.eval(u).to_bits(),
                        by_scan(&f, u).to_bits(),
                        "{m} peaks from {start}: u = {u}"
                    );
                }
            }
        }
    }
}

proptest! {
    #[test]
    fn fast_path_equals_general_evaluator(f in partition(), s in -0.5f32..1.5) {
        let (lo, hi) = f.domain();
        let u = lo + (hi - lo) * s;
        let general = f.to_system();
        let scale = f.range().1.abs().max(f.range().0.abs()).max(1.0);
        prop_assert!((f.eval(u) - general.eval(u)).abs() <= 1e-4 * scale,
            "u = {u}: fast {} vs general {}", f.eval(u), general.eval(u));
    }

    #[test]
    fn long_partitions_find_every_segment(f in long_partition(), s in prop::collection::vec(-0.1f32..1.1, 50)) {
        // Every peak, the points between and just beside them, random points and beyond.
        let input = f.input().to_vec();
        let mut points: Vec<f32> = s.iter().map(|&s| input[0] + (input[input.len() - 1] - input[0]) * s).collect();
        for w in input.windows(2) {
            points.extend([w[0], 0.5 * (w[0] + w[1]), w[0].next_up(), w[1].next_down()]);
        }
        points.extend([f32::NAN, f32::INFINITY, f32::NEG_INFINITY]);
        for u in points {
            prop_assert_eq!(f.eval(u).to_bits(), by_scan(&f, u).to_bits(), "u = {}", u);
        }
    }

    #[test]
    fn eval_slice_agrees_with_eval(
        f in partition(),
        s in prop::collection::vec(-0.5f32..1.5, 0..40),
        specials in prop::collection::vec(0usize..4, 0..5),
    ) {
        let (lo, hi) = f.domain();
        let mut inputs: Vec<f32> = s.iter().map(|&s| lo + (hi - lo) * s).collect();
        for k in specials {
            inputs.push([f32::NAN, f32::INFINITY, f32::NEG_INFINITY, lo][k]);
        }
        let mut out = vec![7.0; inputs.len() + 1];
        f.eval_slice(&inputs, &mut out);
        let scale = f.range().1.abs().max(f.range().0.abs()).max(1.0);
        for (&u, &y) in inputs.iter().zip(&out) {
            let e = f.eval(u);
            prop_assert!((y - e).abs() <= 1e-4 * scale || (u.is_nan() && y == 0.0 && e == 0.0),
                "u = {u}: slice {y} vs eval {e}");
        }
        prop_assert_eq!(out[inputs.len()], 7.0, "the entry past the inputs is left alone");
    }

    #[test]
    fn output_stays_within_consequents(f in partition(), u in prop::num::f32::ANY) {
        let (lo, hi) = f.range();
        let y = f.eval(u);
        prop_assert!(y.is_finite());
        prop_assert!(y >= lo - 1e-3 && y <= hi + 1e-3 || (u.is_nan() && y == 0.0));
    }

    #[test]
    fn output_is_continuous(f in partition(), s in -0.5f32..1.5) {
        // Lipschitz with the steepest segment's slope: a small step in u moves f little.
        let (lo, hi) = f.domain();
        let u = lo + (hi - lo) * s;
        let (inp, out) = (f.input(), f.output());
        let slope = (0..inp.len() - 1)
            .map(|k| ((out[k + 1] - out[k]) / (inp[k + 1] - inp[k])).abs())
            .fold(0.0f32, f32::max);
        // The step `u + h` really takes (rounded to f32 it can be 2 % longer than `h` far
        // from 0: a 962-unit input moved 1.65e-3 for an `h` of 1.62e-3).
        let v = u + 1e-3 * (hi - lo).max(1.0);
        let h = v - u;
        let jump = (f.eval(v) - f.eval(u)).abs();
        prop_assert!(jump <= slope * h * 1.01 + 1e-3, "jump {jump} over h {h}, slope {slope}");
    }
}

/// Each shape's degree at its breakpoints, on its ramps and beyond, by hand (vertical edges
/// included).
#[test]
fn every_membership_shape_by_hand() {
    let cases: [(Membership, &[(f32, f32)]); 6] = [
        (
            Membership::Triangle { left: 0.0, peak: 10.0, right: 30.0 },
            &[
                (-1.0, 0.0),
                (0.0, 0.0),
                (5.0, 0.5),
                (10.0, 1.0),
                (20.0, 0.5),
                (30.0, 0.0),
                (31.0, 0.0),
            ],
        ),
        // A vertical left edge: fully on from the peak, off just below it.
        (
            Membership::Triangle { left: 10.0, peak: 10.0, right: 20.0 },
            &[(9.99, 0.0), (10.0, 1.0), (15.0, 0.5), (20.0, 0.0)],
        ),
        (
            Membership::Trapezoid { left: 0.0, left_top: 10.0, right_top: 20.0, right: 40.0 },
            &[
                (-1.0, 0.0),
                (0.0, 0.0),
                (5.0, 0.5),
                (10.0, 1.0),
                (15.0, 1.0),
                (20.0, 1.0),
                (30.0, 0.5),
                (40.0, 0.0),
                (41.0, 0.0),
            ],
        ),
        (
            Membership::Trapezoid { left: 10.0, left_top: 10.0, right_top: 20.0, right: 20.0 },
            &[(9.99, 0.0), (10.0, 1.0), (20.0, 1.0), (20.01, 0.0)],
        ),
        (
            Membership::LeftShoulder { top_end: 0.0, right: 10.0 },
            &[(-100.0, 1.0), (0.0, 1.0), (5.0, 0.5), (10.0, 0.0), (11.0, 0.0)],
        ),
        (
            Membership::RightShoulder { left: 0.0, top_start: 10.0 },
            &[(-1.0, 0.0), (0.0, 0.0), (5.0, 0.5), (10.0, 1.0), (100.0, 1.0)],
        ),
    ];
    for (set, points) in cases {
        for &(u, mu) in points {
            assert_eq!(set.degree(u), mu, "{set:?} at {u}");
        }
        assert_eq!(set.degree(f32::NAN), 0.0, "{set:?}");
    }
    let trapezoid =
        Membership::Trapezoid { left: 0.0, left_top: 10.0, right_top: 20.0, right: 40.0 };
    assert_eq!(trapezoid.breakpoints(), [0.0, 10.0, 20.0, 40.0]);
    assert_eq!(trapezoid.peak(), 15.0);
    assert_eq!(Membership::Triangle { left: -1.0, peak: 2.0, right: 7.0 }.peak(), 2.0);
    // Vertical edges are valid sets; zero width and disorder are not.
    assert!(Membership::Triangle { left: 10.0, peak: 10.0, right: 20.0 }.validate(0).is_ok());
    assert!(
        Membership::Trapezoid { left: 1.0, left_top: 1.0, right_top: 2.0, right: 2.0 }
            .validate(0)
            .is_ok()
    );
    assert!(Membership::Triangle { left: 1.0, peak: 1.0, right: 1.0 }.validate(0).is_err());
    assert!(Membership::Triangle { left: 2.0, peak: 1.0, right: 3.0 }.validate(0).is_err());
    assert_eq!(Membership::LeftShoulder { top_end: -3.0, right: 1.0 }.peak(), -3.0);
    assert_eq!(Membership::RightShoulder { left: -3.0, top_start: 1.0 }.peak(), 1.0);
}
