"""Reference values for tests/imported_controllers.rs'
`every_mamdani_combination_evaluates_as_fuzzylite_does`, computed once with pyfuzzylite.

    pip install pyfuzzylite==8.0.6
    python3 scripts/fuzzylite_reference/mamdani_combinations.py

One small Mamdani system (a plateau and a triangle overlapping it, four samples, an `any` rule and a
weighted one) under each aggregation, implication and defuzzifier, at three inputs; and a
rule whose output set lies outside the output range (fuzzylite: NaN). Prints the rows of
the test's table.
"""

import warnings

import fuzzylite as fl

warnings.simplefilter("ignore")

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


def row(aggregation, implication, defuzzifier, rules, inputs):
    values = ", ".join(
        "f64::NAN" if v != v else repr(v)
        for v in (evaluate(system(aggregation, defuzzifier, implication, rules), x) for x in inputs)
    )
    return f'("{aggregation}", "{implication}", "{defuzzifier}", [{values}]),'


DEFUZZIFIERS = ["Centroid", "Bisector", "MeanOfMaximum", "SmallestOfMaximum", "LargestOfMaximum"]
for aggregation in ["Maximum", "UnboundedSum", "AlgebraicSum"]:
    for implication in ["Minimum", "AlgebraicProduct"]:
        for defuzzifier in DEFUZZIFIERS:
            print(row(aggregation, implication, defuzzifier, RULES, (0.0, 0.5, 5.0)))
print("outside:")
for defuzzifier in DEFUZZIFIERS:
    print(row("UnboundedSum", "Minimum", defuzzifier, OUTSIDE, (8.0, 0.0, 6.5)))
