"""Reference values for tests/imported_controllers.rs'
`every_mamdani_combination_evaluates_as_fuzzylite_does`, computed once with pyfuzzylite.

    pip install pyfuzzylite==8.0.6
    python3 scripts/fuzzylite_reference/mamdani_combinations.py

One small Mamdani system (a plateau and a triangle overlapping it, four samples, an `any` rule and a
weighted one) under each aggregation, implication and defuzzifier, at three inputs; and a
rule whose output set lies outside the output range (fuzzylite: NaN). Writes
tests/fixtures/fuzzy/combinations.json: each case's `.fll` text, its inputs and fuzzylite's
values (NaN written as null).
"""

import json
import pathlib
import warnings

import fuzzylite as fl

warnings.simplefilter("ignore")

OUT = pathlib.Path(__file__).resolve().parents[2] / "tests" / "fixtures" / "fuzzy"

RULES = "  rule: if e is any then f is a\n  rule: if e is mid then f is b with 0.5\n"
OUTSIDE = "  rule: if e is far then f is out\n"


def system(aggregation, defuzzifier, implication, rules):
    return f"""Engine: combinations
InputVariable: e
  enabled: true
  range: -10 10
  lock-range: false
  term: mid Triangle -1 0 1
  term: far Triangle 5 8 11
OutputVariable: f
  enabled: true
  range: 0 4
  lock-range: false
  aggregation: {aggregation}
  defuzzifier: {defuzzifier} 4
  default: nan
  lock-previous: false
  term: a Trapezoid 0 0.5 2.5 3
  term: b Triangle 1 2.5 4
  term: out Triangle 10 11 12
RuleBlock: rules
  enabled: true
  conjunction: Minimum
  disjunction: Maximum
  implication: {implication}
  activation: General
{rules}"""


def evaluate(text, x):
    engine = fl.FllImporter().from_string(text)
    engine.input_variable("e").value = x
    engine.process()
    return float(engine.output_variable("f").value)


def case(aggregation, implication, defuzzifier, rules, inputs):
    text = system(aggregation, defuzzifier, implication, rules)
    values = [evaluate(text, x) for x in inputs]
    return {
        "aggregation": aggregation,
        "implication": implication,
        "defuzzifier": defuzzifier,
        "fll": text,
        "inputs": list(inputs),
        "values": [None if v != v else v for v in values],
    }


DEFUZZIFIERS = ["Centroid", "Bisector", "MeanOfMaximum", "SmallestOfMaximum", "LargestOfMaximum"]
cases = [
    case(aggregation, implication, defuzzifier, RULES, (0.0, 0.5, 5.0))
    for aggregation in ["Maximum", "UnboundedSum", "AlgebraicSum"]
    for implication in ["Minimum", "AlgebraicProduct"]
    for defuzzifier in DEFUZZIFIERS
]
cases += [case("UnboundedSum", "Minimum", d, OUTSIDE, (8.0, 0.0, 6.5)) for d in DEFUZZIFIERS]
(OUT / "combinations.json").write_text(json.dumps(cases, indent=1) + "\n")
