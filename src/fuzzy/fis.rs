//! MATLAB's `.fis` format (Fuzzy Logic Toolbox), one input and one output.

use std::path::Path;

use super::imported::{
    Aggregation, DEFAULT_RESOLUTION, Defuzzifier, Implication, ImportError, ImportedSystem, Kind,
    Rule, Shape, Term, Variable,
};

/// A `key=value` line (a rule line has an empty key) and its line number.
type Entry<'a> = (&'a str, &'a str, usize);

/// A section: its name, its line and its entries.
type Section<'a> = (&'a str, usize, Vec<Entry<'a>>);

/// The file's sections in order.
struct Sections<'a> {
    sections: Vec<Section<'a>>,
}

impl<'a> Sections<'a> {
    fn get(&self, section: &str) -> Option<&Section<'a>> {
        self.sections.iter().find(|s| s.0.eq_ignore_ascii_case(section))
    }
}

pub(super) fn parse(text: &str, file: &Path) -> Result<ImportedSystem, ImportError> {
    let err = |line: Option<usize>, message: String| ImportError {
        file: file.to_path_buf(),
        line,
        message,
    };
    let mut sections = Sections { sections: Vec::new() };
    for (n, raw) in text.lines().enumerate() {
        let line = raw.split('%').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        if let Some(name) = line.strip_prefix('[').and_then(|l| l.strip_suffix(']')) {
            sections.sections.push((name.trim(), n + 1, Vec::new()));
            continue;
        }
        let Some(current) = sections.sections.last_mut() else {
            return Err(err(Some(n + 1), "text before the first [section]".into()));
        };
        if current.0.eq_ignore_ascii_case("Rules") {
            current.2.push(("", line, n + 1));
        } else {
            let (key, value) = line
                .split_once('=')
                .ok_or_else(|| err(Some(n + 1), format!("expected `Key=value`, got `{line}`")))?;
            current.2.push((key.trim(), value.trim(), n + 1));
        }
    }
    let (_, system_line, system) =
        sections.get("System").ok_or_else(|| err(None, "no [System] section".into()))?;
    let value = |entries: &[(&str, &str, usize)], key: &str| -> Option<(String, usize)> {
        entries
            .iter()
            .find(|(k, _, _)| k.eq_ignore_ascii_case(key))
            .map(|(_, v, l)| (v.trim_matches('\'').to_string(), *l))
    };
    let required = |entries: &[(&str, &str, usize)], key: &str, line: usize| {
        value(entries, key).ok_or_else(|| err(Some(line), format!("no `{key}`")))
    };
    for (key, what) in [("NumInputs", "input"), ("NumOutputs", "output")] {
        if let Some((n, line)) = value(system, key)
            && n.trim() != "1"
        {
            return Err(err(
                Some(line),
                format!("{key}={n}: only systems of one {what} are supported"),
            ));
        }
    }
    let (kind_name, kind_line) = required(system, "Type", *system_line)?;
    let kind = match kind_name.to_ascii_lowercase().as_str() {
        "mamdani" => Kind::Mamdani,
        "sugeno" => Kind::Sugeno,
        other => {
            return Err(err(
                Some(kind_line),
                format!("Type='{other}' is not supported (mamdani or sugeno)"),
            ));
        }
    };
    let method = |key: &str, default: &str| {
        value(system, key).unwrap_or((default.to_string(), *system_line))
    };
    let (and_method, and_line) = method("AndMethod", "min");
    let (or_method, or_line) = method("OrMethod", "max");
    if !["min", "prod"].contains(&and_method.as_str()) {
        return Err(err(
            Some(and_line),
            format!("AndMethod='{and_method}' is not supported (min, prod)"),
        ));
    }
    if !["max", "probor"].contains(&or_method.as_str()) {
        return Err(err(
            Some(or_line),
            format!("OrMethod='{or_method}' is not supported (max, probor)"),
        ));
    }
    let (imp, imp_line) = method("ImpMethod", "min");
    let implication = match imp.as_str() {
        "min" => Implication::Min,
        "prod" => Implication::Prod,
        other => {
            return Err(err(
                Some(imp_line),
                format!("ImpMethod='{other}' is not supported (min, prod)"),
            ));
        }
    };
    let (agg, agg_line) = method("AggMethod", "max");
    let aggregation = match agg.as_str() {
        "max" => Aggregation::Max,
        "sum" => Aggregation::Sum,
        "probor" => Aggregation::Probor,
        other => {
            return Err(err(
                Some(agg_line),
                format!("AggMethod='{other}' is not supported (max, sum, probor)"),
            ));
        }
    };
    let (defuzz, defuzz_line) =
        method("DefuzzMethod", if kind == Kind::Mamdani { "centroid" } else { "wtaver" });
    let defuzzifier = match (kind, defuzz.as_str()) {
        (Kind::Mamdani, "centroid") => Defuzzifier::Centroid,
        (Kind::Mamdani, "bisector") => Defuzzifier::Bisector,
        (Kind::Mamdani, "mom") => Defuzzifier::MeanOfMaximum,
        (Kind::Mamdani, "som") => Defuzzifier::SmallestOfMaximum,
        (Kind::Mamdani, "lom") => Defuzzifier::LargestOfMaximum,
        (Kind::Sugeno, "wtaver") => Defuzzifier::WeightedAverage,
        (Kind::Sugeno, "wtsum") => Defuzzifier::WeightedSum,
        (_, other) => {
            let allowed = if kind == Kind::Mamdani {
                "centroid, bisector, mom, lom, som"
            } else {
                "wtaver, wtsum"
            };
            return Err(err(
                Some(defuzz_line),
                format!("DefuzzMethod='{other}' is not supported here ({allowed})"),
            ));
        }
    };
    let name = value(system, "Name").map_or_else(|| "fis".to_string(), |v| v.0);

    let variable = |section: &str, sugeno_output: bool| -> Result<Variable, ImportError> {
        let (_, line, entries) =
            sections.get(section).ok_or_else(|| err(None, format!("no [{section}] section")))?;
        let name = required(entries, "Name", *line)?.0;
        let (range, range_line) = required(entries, "Range", *line)?;
        let r = numbers(&range).map_err(|e| err(Some(range_line), format!("Range: {e}")))?;
        if r.len() != 2 || r[0] >= r[1] || r.iter().any(|v| v.is_nan()) {
            return Err(err(
                Some(range_line),
                format!("Range={range}: expected [min max] with min < max"),
            ));
        }
        let mut terms = Vec::new();
        for k in 1.. {
            let Some((mf, mf_line)) = value(entries, &format!("MF{k}")) else { break };
            terms.push(
                parse_mf(&mf, sugeno_output)
                    .map_err(|e| err(Some(mf_line), format!("MF{k}: {e}")))?,
            );
        }
        if let Some((n, l)) = value(entries, "NumMFs")
            && n.trim().parse::<usize>().ok() != Some(terms.len())
        {
            return Err(err(Some(l), format!("NumMFs={n} but {} MFs are given", terms.len())));
        }
        if terms.is_empty() {
            return Err(err(Some(*line), format!("[{section}] has no MF1")));
        }
        Ok(Variable { name, range: (r[0], r[1]), terms })
    };
    if sections.get("Input2").is_some() {
        let line = sections.get("Input2").map(|s| s.1);
        return Err(err(line, "a second input: only systems of one input are supported".into()));
    }
    if sections.get("Output2").is_some() {
        let line = sections.get("Output2").map(|s| s.1);
        return Err(err(line, "a second output: only systems of one output are supported".into()));
    }
    let input = variable("Input1", false)?;
    let output = variable("Output1", kind == Kind::Sugeno)?;
    let (_, rules_line, rule_lines) =
        sections.get("Rules").ok_or_else(|| err(None, "no [Rules] section".into()))?;
    let mut rules = Vec::new();
    for &(_, line, n) in rule_lines {
        rules.push(
            parse_rule(line, input.terms.len(), output.terms.len()).map_err(|e| err(Some(n), e))?,
        );
    }
    if rules.is_empty() {
        return Err(err(Some(*rules_line), "no rules".into()));
    }
    Ok(ImportedSystem {
        name,
        kind,
        input,
        output,
        rules,
        and_method,
        or_method,
        implication,
        aggregation,
        defuzzifier,
        resolution: DEFAULT_RESOLUTION,
        default: None,
    })
}

/// `[1 2.5 -3]` or `1 2.5 -3`.
fn numbers(text: &str) -> Result<Vec<f64>, String> {
    text.trim()
        .trim_start_matches('[')
        .trim_end_matches(']')
        .split(|c: char| c.is_whitespace() || c == ',')
        .filter(|s| !s.is_empty())
        .map(|s| s.parse::<f64>().map_err(|_| format!("`{s}` is not a number")))
        .collect()
}

/// `'name':'trimf',[a b c]`.
fn parse_mf(text: &str, sugeno_output: bool) -> Result<Term, String> {
    let mut parts = text.splitn(3, ':');
    let name = parts.next().unwrap_or("").trim().trim_matches('\'').to_string();
    let rest = parts.collect::<Vec<_>>().join(":");
    let (kind, params) = rest
        .split_once(',')
        .ok_or_else(|| format!("expected 'name':'type',[params], got `{text}`"))?;
    let kind = kind.trim().trim_matches('\'').to_ascii_lowercase();
    let p = numbers(params)?;
    let want = |n: usize| {
        if p.len() == n {
            Ok(())
        } else {
            Err(format!("{kind} takes {n} parameters, got {}", p.len()))
        }
    };
    let shape = match kind.as_str() {
        "trimf" => want(3).map(|_| Shape::Triangle(p[0], p[1], p[2]))?,
        "trapmf" => want(4).map(|_| Shape::Trapezoid(p[0], p[1], p[2], p[3]))?,
        "gaussmf" => want(2).map(|_| Shape::Gaussian { sd: p[0], mean: p[1] })?,
        "gauss2mf" => want(4).map(|_| Shape::Gaussian2 {
            sd_a: p[0],
            mean_a: p[1],
            sd_b: p[2],
            mean_b: p[3],
        })?,
        "gbellmf" => want(3).map(|_| Shape::Bell { width: p[0], slope: p[1], center: p[2] })?,
        "sigmf" => want(2).map(|_| Shape::Sigmoid { slope: p[0], inflection: p[1] })?,
        "constant" => want(1).map(|_| Shape::Constant(p[0]))?,
        "linear" => want(2).map(|_| Shape::Linear(p[0], p[1]))?,
        other => {
            return Err(format!(
                "membership function `{other}` is not supported (trimf, trapmf, gaussmf, gauss2mf, gbellmf, sigmf, constant, linear)"
            ));
        }
    };
    if shape.is_sugeno_output() != sugeno_output {
        return Err(if sugeno_output {
            format!("a Sugeno output is `constant` or `linear`, not `{kind}`")
        } else {
            format!("`{kind}` is a Sugeno output, not a membership function")
        });
    }
    Ok(Term { name, shape })
}

/// `1, 2 (1) : 1` (or `1 2 (1) : 1`): input term (negative: `not`; 0: any), output term,
/// weight, connection.
fn parse_rule(text: &str, inputs: usize, outputs: usize) -> Result<Rule, String> {
    let (body, _connection) = text.split_once(':').unwrap_or((text, "1"));
    let (terms, weight) = match body.split_once('(') {
        Some((terms, weight)) => (terms, weight.trim().trim_end_matches(')').trim()),
        None => (body, "1"),
    };
    let weight: f64 =
        weight.parse().map_err(|_| format!("rule weight `{weight}` is not a number"))?;
    let indices: Vec<i64> = terms
        .split(|c: char| c.is_whitespace() || c == ',')
        .filter(|s| !s.is_empty())
        .map(|s| {
            s.parse::<f64>()
                .map(|v| v as i64)
                .map_err(|_| format!("rule term `{s}` is not a number"))
        })
        .collect::<Result<_, _>>()?;
    if indices.len() != 2 {
        return Err(format!(
            "a rule names one input term and one output term, got {} numbers (`{text}`)",
            indices.len()
        ));
    }
    let (i, o) = (indices[0], indices[1]);
    if i.unsigned_abs() as usize > inputs {
        return Err(format!("rule input term {i}: the input has {inputs} MFs"));
    }
    if o < 1 || o as usize > outputs {
        return Err(format!("rule output term {o}: the output has {outputs} MFs (1 to {outputs})"));
    }
    Ok(Rule {
        input: if i == 0 { None } else { Some(i.unsigned_abs() as usize - 1) },
        negated: i < 0,
        output: o as usize - 1,
        weight,
    })
}
