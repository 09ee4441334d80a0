"""Reference values for the .fis / .fll importer, computed once with pyfuzzylite.

    pip install pyfuzzylite==8.0.6
    python3 scripts/fuzzylite_reference/make_fixtures.py

Writes tests/fixtures/fuzzy/NAME.fll and NAME.fis (the same system in both formats) and
tests/fixtures/fuzzy/reference.json: for each system, fuzzylite's output at inputs inside
the range, at its ends and beyond them (NaN, where no rule fires, is written as null).
pyfuzzylite has no .fis importer: the .fis twin is written here by hand from the same
numbers, and the Rust test checks both files against fuzzylite's values for the .fll.
"""

import json
import math
import pathlib

import fuzzylite as fl
import numpy as np

OUT = pathlib.Path(__file__).resolve().parents[2] / "tests" / "fixtures" / "fuzzy"

# name: (fll text, fis text)
SYSTEMS = {}

SYSTEMS["mamdani_centroid"] = (
    """Engine: mamdani_centroid
InputVariable: e
  enabled: true
  range: -100 100
  lock-range: false
  term: N Trapezoid -200 -150 -60 0
  term: Z Triangle -60 0 60
  term: P Trapezoid 0 60 150 200
OutputVariable: f
  enabled: true
  range: -10 10
  lock-range: false
  aggregation: Maximum
  defuzzifier: Centroid 1000
  default: nan
  lock-previous: false
  term: N Triangle -10 -6 0
  term: Z Triangle -4 0 4
  term: P Triangle 0 6 10
RuleBlock: rules
  enabled: true
  conjunction: Minimum
  disjunction: Maximum
  implication: Minimum
  activation: General
  rule: if e is N then f is N
  rule: if e is Z then f is Z
  rule: if e is P then f is P
""",
    """[System]
Name='mamdani_centroid'
Type='mamdani'
Version=2.0
NumInputs=1
NumOutputs=1
NumRules=3
AndMethod='min'
OrMethod='max'
ImpMethod='min'
AggMethod='max'
DefuzzMethod='centroid'

[Input1]
Name='e'
Range=[-100 100]
NumMFs=3
MF1='N':'trapmf',[-200 -150 -60 0]
MF2='Z':'trimf',[-60 0 60]
MF3='P':'trapmf',[0 60 150 200]

[Output1]
Name='f'
Range=[-10 10]
NumMFs=3
MF1='N':'trimf',[-10 -6 0]
MF2='Z':'trimf',[-4 0 4]
MF3='P':'trimf',[0 6 10]

[Rules]
1, 1 (1) : 1
2, 2 (1) : 1
3, 3 (1) : 1
""",
)

SYSTEMS["mamdani_smooth"] = (
    """Engine: mamdani_smooth
InputVariable: d
  enabled: true
  range: 0 50
  lock-range: false
  term: near Sigmoid 15 -0.4
  term: mid Bell 25 8 2
  term: far Gaussian 45 8
OutputVariable: v
  enabled: true
  range: -1 1
  lock-range: false
  aggregation: UnboundedSum
  defuzzifier: Bisector 1000
  default: nan
  lock-previous: false
  term: back GaussianProduct -0.7 0.2 -0.5 0.15
  term: hold Trapezoid -0.4 -0.1 0.1 0.4
  term: go Triangle 0.2 0.7 1.0
RuleBlock: rules
  enabled: true
  conjunction: Minimum
  disjunction: Maximum
  implication: AlgebraicProduct
  activation: General
  rule: if d is near then v is back
  rule: if d is mid then v is hold with 0.8
  rule: if d is far then v is go
  rule: if d is not near then v is go with 0.3
""",
    """[System]
Name='mamdani_smooth'
Type='mamdani'
Version=2.0
NumInputs=1
NumOutputs=1
NumRules=4
AndMethod='min'
OrMethod='max'
ImpMethod='prod'
AggMethod='sum'
DefuzzMethod='bisector'

[Input1]
Name='d'
Range=[0 50]
NumMFs=3
MF1='near':'sigmf',[-0.4 15]
MF2='mid':'gbellmf',[8 2 25]
MF3='far':'gaussmf',[8 45]

[Output1]
Name='v'
Range=[-1 1]
NumMFs=3
MF1='back':'gauss2mf',[0.2 -0.7 0.15 -0.5]
MF2='hold':'trapmf',[-0.4 -0.1 0.1 0.4]
MF3='go':'trimf',[0.2 0.7 1.0]

[Rules]
1, 1 (1) : 1
2, 2 (0.8) : 1
3, 3 (1) : 1
-1, 3 (0.3) : 1
""",
)

# The same sets under each maximum defuzzifier, and with AlgebraicSum aggregation.
BASE_MAX_FLL = SYSTEMS["mamdani_centroid"][0]
BASE_MAX_FIS = SYSTEMS["mamdani_centroid"][1]
for fll_name, fis_name, name in [
    ("MeanOfMaximum", "mom", "mamdani_mom"),
    ("SmallestOfMaximum", "som", "mamdani_som"),
    ("LargestOfMaximum", "lom", "mamdani_lom"),
]:
    fll = (
        BASE_MAX_FLL.replace("Engine: mamdani_centroid", f"Engine: {name}")
        .replace("defuzzifier: Centroid 1000", f"defuzzifier: {fll_name} 1000")
        .replace("aggregation: Maximum", "aggregation: AlgebraicSum")
    )
    fis = (
        BASE_MAX_FIS.replace("Name='mamdani_centroid'", f"Name='{name}'")
        .replace("DefuzzMethod='centroid'", f"DefuzzMethod='{fis_name}'")
        .replace("AggMethod='max'", "AggMethod='probor'")
    )
    SYSTEMS[name] = (fll, fis)

SYSTEMS["sugeno_wtaver"] = (
    """Engine: sugeno_wtaver
InputVariable: e
  enabled: true
  range: -1 1
  lock-range: false
  term: neg Trapezoid -2 -1.5 -0.8 0
  term: zero Triangle -0.5 0 0.5
  term: pos Trapezoid 0 0.8 1.5 2
OutputVariable: f
  enabled: true
  range: -5 5
  lock-range: false
  aggregation: none
  defuzzifier: WeightedAverage
  default: nan
  lock-previous: false
  term: down Constant -4
  term: flat Linear 2 0.5
  term: up Constant 3
RuleBlock: rules
  enabled: true
  conjunction: Minimum
  disjunction: Maximum
  implication: none
  activation: General
  rule: if e is neg then f is down
  rule: if e is zero then f is flat with 0.5
  rule: if e is pos then f is up
""",
    """[System]
Name='sugeno_wtaver'
Type='sugeno'
Version=2.0
NumInputs=1
NumOutputs=1
NumRules=3
AndMethod='prod'
OrMethod='probor'
ImpMethod='prod'
AggMethod='sum'
DefuzzMethod='wtaver'

[Input1]
Name='e'
Range=[-1 1]
NumMFs=3
MF1='neg':'trapmf',[-2 -1.5 -0.8 0]
MF2='zero':'trimf',[-0.5 0 0.5]
MF3='pos':'trapmf',[0 0.8 1.5 2]

[Output1]
Name='f'
Range=[-5 5]
NumMFs=3
MF1='down':'constant',[-4]
MF2='flat':'linear',[2 0.5]
MF3='up':'constant',[3]

[Rules]
1, 1 (1) : 1
2, 2 (0.5) : 1
3, 3 (1) : 1
""",
)

SYSTEMS["sugeno_wtsum"] = (
    SYSTEMS["sugeno_wtaver"][0]
    .replace("Engine: sugeno_wtaver", "Engine: sugeno_wtsum")
    .replace("defuzzifier: WeightedAverage", "defuzzifier: WeightedSum"),
    SYSTEMS["sugeno_wtaver"][1]
    .replace("Name='sugeno_wtaver'", "Name='sugeno_wtsum'")
    .replace("DefuzzMethod='wtaver'", "DefuzzMethod='wtsum'"),
)


def inputs(lo, hi):
    w = hi - lo
    xs = [lo - 0.5 * w, lo - 0.01 * w, lo, hi, hi + 0.01 * w, hi + 0.5 * w]
    xs += [lo + w * k / 40 for k in range(1, 40)]
    return sorted(set(round(x, 6) for x in xs))


reference = {}
for name, (fll, fis) in SYSTEMS.items():
    (OUT / f"{name}.fll").write_text(fll)
    (OUT / f"{name}.fis").write_text(fis)
    engine = fl.FllImporter().from_string(fll)
    x_var = engine.input_variables[0]
    y_var = engine.output_variables[0]
    rows = []
    for x in inputs(x_var.minimum, x_var.maximum):
        x_var.value = x
        engine.process()
        y = float(np.ravel(y_var.value)[0])
        rows.append([x, None if math.isnan(y) else y])
    reference[name] = {
        "output_range": [y_var.minimum, y_var.maximum],
        "values": rows,
    }

(OUT / "reference.json").write_text(json.dumps(reference, indent=1) + "\n")
print(f"wrote {len(SYSTEMS)} systems to {OUT}")
