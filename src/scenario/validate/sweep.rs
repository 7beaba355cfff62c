//! `[sweep]`: the sweep variables and their values (ranges, lists, modes, branches), each
//! checked once.

use super::*;

pub(super) fn sweep_var(name: &str, raw: &RawSweepVar) -> Result<SweepValues, ScenarioError> {
    let path = format!("sweep.{name}");
    if !is_identifier(name) || is_reserved(name) {
        return Err(ScenarioError::value(
            &path,
            format!("`{name}`"),
            "a sweep variable must be an identifier that is no constant or function name",
        ));
    }
    match (&raw.from, &raw.to, raw.steps, &raw.values) {
        (Some(from), Some(to), Some(steps), None) => {
            if steps < 1 {
                return Err(ScenarioError::value(
                    format!("{path}.steps"),
                    steps,
                    "must be an integer ≥ 1",
                ));
            }
            Ok(SweepValues::Range {
                from: constant(from, &format!("{path}.from"))?,
                to: constant(to, &format!("{path}.to"))?,
                steps: steps as u64,
            })
        }
        (None, None, None, Some(values)) => {
            if values.is_empty() {
                return Err(ScenarioError::value(
                    format!("{path}.values"),
                    "[]",
                    "must not be empty",
                ));
            }
            let is_mode =
                |v: &RawValue| matches!(v, RawValue::Str(s) if ContactMode::from_name(s).is_some());
            let is_branch =
                |v: &RawValue| matches!(v, RawValue::Str(s) if Branch::from_name(s).is_some());
            if !values.iter().any(is_mode) && values.iter().any(is_branch) {
                let mut branches = Vec::with_capacity(values.len());
                for (k, v) in values.iter().enumerate() {
                    match v {
                        RawValue::Str(s) if Branch::from_name(s).is_some() => {
                            branches.extend(Branch::from_name(s))
                        }
                        other => {
                            let shown = match other {
                                RawValue::Num(x) => x.to_string(),
                                RawValue::Str(s) => format!("\"{s}\""),
                            };
                            return Err(ScenarioError::value(
                                format!("{path}.values[{k}]"),
                                shown,
                                "a list of branches must hold only \"high\" and \"low\" \
                                 (numbers, modes and branches are not mixed)",
                            ));
                        }
                    }
                }
                return Ok(SweepValues::Branches(branches));
            }
            if values.iter().any(is_mode) {
                let mut modes = Vec::with_capacity(values.len());
                for (k, v) in values.iter().enumerate() {
                    let mode = match v {
                        RawValue::Str(s) => ContactMode::from_name(s),
                        RawValue::Num(_) => None,
                    };
                    match mode {
                        Some(m) => modes.push(m),
                        None => {
                            let other = v;
                            let shown = match other {
                                RawValue::Num(x) => x.to_string(),
                                RawValue::Str(s) => format!("\"{s}\""),
                            };
                            return Err(ScenarioError::value(format!("{path}.values[{k}]"), shown, "a list of contact modes must hold only \"sliding\" and \"rolling\" (numbers and modes are not mixed)"));
                        }
                    }
                }
                Ok(SweepValues::Modes(modes))
            } else {
                let mut nums = Vec::with_capacity(values.len());
                for (k, v) in values.iter().enumerate() {
                    let vp = format!("{path}.values[{k}]");
                    let raw = match v {
                        RawValue::Num(x) => RawNum::Num(*x),
                        // A word that is no expression: a mistyped mode or branch.
                        RawValue::Str(s) if is_identifier(s) && !is_reserved(s) => {
                            const WORDS: [&str; 4] = ["sliding", "rolling", "high", "low"];
                            return Err(ScenarioError::value(
                                vp,
                                format!("\"{s}\""),
                                format!(
                                    "a string value is a contact mode (\"sliding\", \"rolling\"), \
                                     a branch (\"high\", \"low\") or a constant expression{}",
                                    did_you_mean(s, WORDS)
                                ),
                            ));
                        }
                        RawValue::Str(s) => RawNum::Expr(s.clone()),
                    };
                    nums.push(constant(&raw, &vp)?);
                }
                Ok(SweepValues::Numbers(nums))
            }
        }
        _ => Err(ScenarioError::Conflict {
            path,
            message: "a sweep variable is either { from, to, steps } or { values = [...] }"
                .to_owned(),
        }),
    }
}

/// A sweep variable named like an output column is a scenario error.
pub(super) fn check_names_apart(grid: &Grid, fingers: &[FingerSpec]) -> Result<(), ScenarioError> {
    let names: Vec<&str> = fingers.iter().map(|f| f.name.as_str()).collect();
    match grid
        .vars
        .iter()
        .find(|v| crate::scenario::names::is_output_column(&v.name, &names))
    {
        Some(v) => Err(ScenarioError::value(
            format!("sweep.{}", v.name),
            format!("`{}`", v.name),
            "is the name of an output column: the tables name a column after each sweep \
             variable, so give it a name of its own",
        )),
        None => Ok(()),
    }
}
