//! fuzzylite's `.fll` format, one input variable, one output variable, one rule block.

use std::path::Path;

use super::imported::{
    Aggregation, DEFAULT_RESOLUTION, Defuzzifier, Implication, ImportError, ImportedSystem, Kind,
    Rule, Shape, Term, Variable,
};

/// A variable being read: its name, range, terms and the line it starts on.
struct Reading {
    name: String,
    range: Option<(f64, f64)>,
    terms: Vec<Term>,
    line: usize,
}

pub(super) fn parse(text: &str, file: &Path) -> Result<ImportedSystem, ImportError> {
    let err = |line: usize, message: String| ImportError {
        file: file.to_path_buf(),
        line: Some(line),
        message,
    };
    let mut name = "fll".to_string();
    let mut inputs: Vec<Reading> = Vec::new();
    let mut outputs: Vec<Reading> = Vec::new();
    let mut rule_lines: Vec<(String, usize)> = Vec::new();
    let (mut aggregation, mut defuzzifier, mut resolution, mut default) =
        (None::<Aggregation>, None::<Defuzzifier>, DEFAULT_RESOLUTION, None::<f64>);
    let (mut implication, mut conjunction, mut disjunction) =
        (None::<Implication>, "Minimum".to_string(), "Maximum".to_string());
    let mut blocks = 0;
    #[derive(PartialEq)]
    enum In {
        Nothing,
        Input,
        Output,
        Rules,
    }
    let mut section = In::Nothing;
    for (n, raw) in text.lines().enumerate() {
        let line_no = n + 1;
        let line = raw.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let (key, value) = line.split_once(':').map_or((line, ""), |(k, v)| (k.trim(), v.trim()));
        match key {
            "Engine" => name = value.to_string(),
            "description" => {}
            "InputVariable" => {
                if !inputs.is_empty() {
                    return Err(err(
                        line_no,
                        format!(
                            "a second input variable (`{value}`): only systems of one input are supported"
                        ),
                    ));
                }
                inputs.push(Reading {
                    name: value.into(),
                    range: None,
                    terms: Vec::new(),
                    line: line_no,
                });
                section = In::Input;
            }
            "OutputVariable" => {
                if !outputs.is_empty() {
                    return Err(err(
                        line_no,
                        format!(
                            "a second output variable (`{value}`): only systems of one output are supported"
                        ),
                    ));
                }
                outputs.push(Reading {
                    name: value.into(),
                    range: None,
                    terms: Vec::new(),
                    line: line_no,
                });
                section = In::Output;
            }
            "RuleBlock" => {
                blocks += 1;
                if blocks > 1 {
                    return Err(err(line_no, "a second rule block: only one is supported".into()));
                }
                section = In::Rules;
            }
            "enabled" | "lock-range" | "lock-previous" | "lock-valid" | "activation" => {}
            "range" => {
                let target = match section {
                    In::Input => inputs.last_mut(),
                    In::Output => outputs.last_mut(),
                    _ => None,
                };
                let Some(target) = target else {
                    return Err(err(line_no, "`range` outside a variable".into()));
                };
                let r = numbers(value).map_err(|e| err(line_no, format!("range: {e}")))?;
                if r.len() != 2 || r[0] >= r[1] || r.iter().any(|v| v.is_nan()) {
                    return Err(err(
                        line_no,
                        format!("range {value}: expected `min max` with min < max"),
                    ));
                }
                target.range = Some((r[0], r[1]));
            }
            "term" => {
                let target = match section {
                    In::Input => inputs.last_mut(),
                    In::Output => outputs.last_mut(),
                    _ => None,
                };
                let Some(target) = target else {
                    return Err(err(line_no, "`term` outside a variable".into()));
                };
                target.terms.push(parse_term(value).map_err(|e| err(line_no, e))?);
            }
            "aggregation" => {
                aggregation = match value {
                    "Maximum" => Some(Aggregation::Max),
                    "UnboundedSum" => Some(Aggregation::Sum),
                    "AlgebraicSum" => Some(Aggregation::Probor),
                    "none" | "" => None,
                    other => {
                        return Err(err(
                            line_no,
                            format!(
                                "aggregation `{other}` is not supported (Maximum, UnboundedSum, AlgebraicSum)"
                            ),
                        ));
                    }
                }
            }
            "accumulation" => {
                return Err(err(
                    line_no,
                    "`accumulation` is fuzzylite 5's spelling: write `aggregation` (fuzzylite 6)"
                        .into(),
                ));
            }
            "defuzzifier" => {
                let mut parts = value.split_whitespace();
                let kind = parts.next().unwrap_or("");
                defuzzifier = Some(match kind {
                    "Centroid" => Defuzzifier::Centroid,
                    "Bisector" => Defuzzifier::Bisector,
                    "MeanOfMaximum" => Defuzzifier::MeanOfMaximum,
                    "SmallestOfMaximum" => Defuzzifier::SmallestOfMaximum,
                    "LargestOfMaximum" => Defuzzifier::LargestOfMaximum,
                    "WeightedAverage" => Defuzzifier::WeightedAverage,
                    "WeightedSum" => Defuzzifier::WeightedSum,
                    other => {
                        return Err(err(
                            line_no,
                            format!(
                                "defuzzifier `{other}` is not supported (Centroid, Bisector, MeanOfMaximum, SmallestOfMaximum, LargestOfMaximum, WeightedAverage, WeightedSum)"
                            ),
                        ));
                    }
                });
                if let Some(r) = parts.next() {
                    match r.parse::<usize>() {
                        Ok(r) if r > 0 => resolution = r,
                        _ if matches!(kind, "WeightedAverage" | "WeightedSum") => {}
                        _ => {
                            return Err(err(
                                line_no,
                                format!("resolution `{r}` is not a positive whole number"),
                            ));
                        }
                    }
                }
            }
            "default" => {
                default = match value {
                    "nan" | "NaN" | "" => None,
                    v => Some(
                        v.parse()
                            .map_err(|_| err(line_no, format!("default `{v}` is not a number")))?,
                    ),
                }
            }
            "conjunction" => conjunction = value.to_string(),
            "disjunction" => disjunction = value.to_string(),
            "implication" => {
                implication = match value {
                    "Minimum" => Some(Implication::Min),
                    "AlgebraicProduct" => Some(Implication::Prod),
                    "none" | "" => None,
                    other => {
                        return Err(err(
                            line_no,
                            format!(
                                "implication `{other}` is not supported (Minimum, AlgebraicProduct)"
                            ),
                        ));
                    }
                }
            }
            "rule" => rule_lines.push((value.to_string(), line_no)),
            other => return Err(err(line_no, format!("`{other}` is not supported here"))),
        }
    }
    let (Some(input), Some(output)) = (inputs.pop(), outputs.pop()) else {
        return Err(ImportError {
            file: file.to_path_buf(),
            line: None,
            message: "needs an InputVariable and an OutputVariable".into(),
        });
    };
    let variable = |r: Reading, what: &str| -> Result<Variable, ImportError> {
        let range =
            r.range.ok_or_else(|| err(r.line, format!("{what} `{}` has no range", r.name)))?;
        if r.terms.is_empty() {
            return Err(err(r.line, format!("{what} `{}` has no terms", r.name)));
        }
        Ok(Variable { name: r.name, range, terms: r.terms })
    };
    let (input_line, output_line) = (input.line, output.line);
    let input = variable(input, "input")?;
    let output = variable(output, "output")?;
    if let Some(t) = input.terms.iter().find(|t| t.shape.is_sugeno_output()) {
        return Err(err(
            input_line,
            format!("input term `{}` is a Sugeno output (Constant, Linear)", t.name),
        ));
    }
    let sugeno_terms = output.terms.iter().filter(|t| t.shape.is_sugeno_output()).count();
    let kind = match sugeno_terms {
        0 => Kind::Mamdani,
        n if n == output.terms.len() => Kind::Sugeno,
        _ => {
            return Err(err(
                output_line,
                "the output mixes sets and Sugeno terms (Constant, Linear)".into(),
            ));
        }
    };
    let defuzzifier = defuzzifier.unwrap_or(match kind {
        Kind::Mamdani => Defuzzifier::Centroid,
        Kind::Sugeno => Defuzzifier::WeightedAverage,
    });
    let sugeno_defuzz =
        matches!(defuzzifier, Defuzzifier::WeightedAverage | Defuzzifier::WeightedSum);
    if sugeno_defuzz != (kind == Kind::Sugeno) {
        return Err(err(
            output_line,
            format!(
                "defuzzifier {defuzzifier:?} does not fit a {} output",
                if kind == Kind::Sugeno { "Sugeno (Constant, Linear)" } else { "Mamdani (sets)" }
            ),
        ));
    }
    let mut rules = Vec::new();
    for (text, line) in &rule_lines {
        rules.push(parse_rule(text, &input, &output).map_err(|e| err(*line, e))?);
    }
    if rules.is_empty() {
        return Err(ImportError {
            file: file.to_path_buf(),
            line: None,
            message: "no rules".into(),
        });
    }
    Ok(ImportedSystem {
        name,
        kind,
        input,
        output,
        rules,
        and_method: if conjunction == "AlgebraicProduct" { "prod".into() } else { "min".into() },
        or_method: if disjunction == "AlgebraicSum" { "probor".into() } else { "max".into() },
        implication: implication.unwrap_or(Implication::Min),
        aggregation: aggregation.unwrap_or(Aggregation::Max),
        defuzzifier,
        resolution,
        default,
    })
}

/// The numbers of a line; `inf`, `-inf` and `nan` (any case) as Rust reads them.
fn numbers(text: &str) -> Result<Vec<f64>, String> {
    text.split_whitespace()
        .map(|s| s.parse::<f64>().map_err(|_| format!("`{s}` is not a number")))
        .collect()
}

/// `NAME Kind p1 p2 …` (a trailing height is not supported).
fn parse_term(text: &str) -> Result<Term, String> {
    let mut parts = text.split_whitespace();
    let name = parts.next().ok_or("a term needs a name")?.to_string();
    let kind = parts.next().ok_or_else(|| format!("term `{name}` needs a kind"))?;
    let p = numbers(&parts.collect::<Vec<_>>().join(" "))?;
    let want = |n: usize| {
        if p.len() == n {
            Ok(())
        } else if p.len() == n + 1 {
            Err(format!(
                "term `{name}`: a height (the last of {} numbers) is not supported",
                p.len()
            ))
        } else {
            Err(format!("term `{name}`: {kind} takes {n} numbers, got {}", p.len()))
        }
    };
    let shape = match kind {
        "Triangle" => want(3).map(|_| Shape::Triangle(p[0], p[1], p[2]))?,
        "Trapezoid" => want(4).map(|_| Shape::Trapezoid(p[0], p[1], p[2], p[3]))?,
        "Gaussian" => want(2).map(|_| Shape::Gaussian { mean: p[0], sd: p[1] })?,
        "GaussianProduct" => want(4).map(|_| Shape::Gaussian2 {
            mean_a: p[0],
            sd_a: p[1],
            mean_b: p[2],
            sd_b: p[3],
        })?,
        "Bell" => want(3).map(|_| Shape::Bell { center: p[0], width: p[1], slope: p[2] })?,
        "Sigmoid" => want(2).map(|_| Shape::Sigmoid { inflection: p[0], slope: p[1] })?,
        "Constant" => want(1).map(|_| Shape::Constant(p[0]))?,
        "Linear" => {
            if p.len() != 2 {
                return Err(format!(
                    "term `{name}`: Linear takes one coefficient per input and a constant (2 numbers), got {}",
                    p.len()
                ));
            }
            Shape::Linear(p[0], p[1])
        }
        other => {
            return Err(format!(
                "term kind `{other}` is not supported (Triangle, Trapezoid, Gaussian, GaussianProduct, Bell, Sigmoid, Constant, Linear)"
            ));
        }
    };
    Ok(Term { name, shape })
}

/// `if IN is [not] TERM then OUT is TERM [with W]` (or `IN is any`).
fn parse_rule(text: &str, input: &Variable, output: &Variable) -> Result<Rule, String> {
    let words: Vec<&str> = text.split_whitespace().collect();
    let then = words
        .iter()
        .position(|&w| w == "then")
        .ok_or_else(|| format!("rule `{text}` has no `then`"))?;
    let (antecedent, consequent) = (&words[..then], &words[then + 1..]);
    if antecedent.first() != Some(&"if") {
        return Err(format!("rule `{text}` does not start with `if`"));
    }
    if antecedent.iter().any(|&w| w == "and" || w == "or") {
        return Err(format!("rule `{text}`: `and` / `or` need two inputs; one is supported"));
    }
    let (negated, term) = match &antecedent[1..] {
        [v, "is", "not", t] if *v == input.name => (true, *t),
        [v, "is", t] if *v == input.name => (false, *t),
        _ => return Err(format!("rule `{text}`: expected `if {} is [not] TERM`", input.name)),
    };
    let input_term = if term == "any" {
        None
    } else {
        Some(
            input
                .terms
                .iter()
                .position(|t| t.name == term)
                .ok_or_else(|| format!("rule `{text}`: no input term `{term}`"))?,
        )
    };
    let (out, weight) = match consequent {
        [v, "is", t] if *v == output.name => (*t, 1.0),
        [v, "is", t, "with", w] if *v == output.name => (
            *t,
            w.parse::<f64>().map_err(|_| format!("rule `{text}`: weight `{w}` is not a number"))?,
        ),
        _ => {
            return Err(format!(
                "rule `{text}`: expected `then {} is TERM [with WEIGHT]`",
                output.name
            ));
        }
    };
    let output_term = output
        .terms
        .iter()
        .position(|t| t.name == out)
        .ok_or_else(|| format!("rule `{text}`: no output term `{out}`"))?;
    Ok(Rule { input: input_term, negated, output: output_term, weight })
}
