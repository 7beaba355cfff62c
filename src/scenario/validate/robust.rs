//! `[select] robust`: the varied sweep variables with their tolerances (each a constant > 0),
//! the number of perturbations and the measure, validated against the grid; each varied
//! variable gets the prime of its Halton sequence in declaration order.

use super::*;
use crate::scenario::raw::RawRobust;
use crate::scenario::spec::{Measure, Robust, Varied};

/// The most perturbations `[select] robust.samples` may ask for.
pub const MAX_ROBUST_SAMPLES: i64 = 4096;

/// The `i`-th prime (0-based: 2, 3, 5, …), by trial division (a handful of variables).
pub(super) fn nth_prime(i: usize) -> u64 {
    let mut found = 0;
    let mut n = 1u64;
    loop {
        n += 1;
        if (2..n)
            .take_while(|d| d * d <= n)
            .all(|d| !n.is_multiple_of(d))
        {
            if found == i {
                return n;
            }
            found += 1;
        }
    }
}

/// `[select] robust`, validated against the sweep variables (the perturbations are `run::robust`'s).
pub(super) fn robust_spec(raw: &RawRobust, grid: &Grid) -> Result<Robust, ScenarioError> {
    let numeric: Vec<&str> = grid
        .vars
        .iter()
        .filter(|v| !v.values.is_strings())
        .map(|v| v.name.as_str())
        .collect();
    let vary = match &raw.vary {
        Some(v) if !v.is_empty() => v,
        given => {
            return Err(ScenarioError::value(
                "select.robust.vary",
                if given.is_some() { "{}" } else { "nothing" },
                "must map at least one numeric sweep variable to its tolerance (e.g. vary = { s1 = 0.002 })",
            ))
        }
    };
    let mut tolerances: Vec<Option<f64>> = vec![None; grid.vars.len()];
    for (name, t) in vary {
        let path = format!("select.robust.vary.{name}");
        let Some(k) = grid.vars.iter().position(|v| &v.name == name) else {
            return Err(ScenarioError::value(
                path,
                name,
                format!(
                    "is not a sweep variable (the numeric ones: {}){}",
                    numeric.join(", "),
                    did_you_mean(name, numeric.iter().copied())
                ),
            ));
        };
        if grid.vars[k].values.is_strings() {
            return Err(ScenarioError::value(
                path,
                name,
                "is a contact-mode or branch variable; only numeric sweep variables can be varied",
            ));
        }
        let v = constant(t, &path)?;
        if !(v > 0.0 && v.is_finite()) {
            return Err(ScenarioError::value(
                path,
                Shortest(v),
                "must be > 0 (a tolerance in the variable's units)",
            ));
        }
        tolerances[k] = Some(v);
    }
    let vary = tolerances
        .iter()
        .enumerate()
        .filter_map(|(var, t)| t.map(|t| (var, t)))
        .enumerate()
        .map(|(i, (var, tolerance))| Varied {
            var,
            tolerance,
            prime: nth_prime(i),
        })
        .collect();
    let samples = raw.samples.unwrap_or(16);
    if !(1..=MAX_ROBUST_SAMPLES).contains(&samples) {
        return Err(ScenarioError::value(
            "select.robust.samples",
            samples,
            format!("must be an integer in 1..={MAX_ROBUST_SAMPLES}"),
        ));
    }
    const MEASURE: &str = "must be \"worst\" or a quantile q with 0 < q < 1";
    let measure = match &raw.measure {
        None => Measure::Worst,
        Some(RawNum::Expr(s)) if s.trim() == "worst" => Measure::Worst,
        Some(r) => {
            let shown = match r {
                RawNum::Num(v) => Shortest(*v).to_string(),
                RawNum::Expr(s) => format!("\"{s}\""),
            };
            let hint = did_you_mean(shown.trim_matches('"'), ["worst"]);
            match constant(r, "select.robust.measure") {
                Ok(q) if q > 0.0 && q < 1.0 => Measure::Quantile(q),
                Ok(q) => {
                    return Err(ScenarioError::value(
                        "select.robust.measure",
                        Shortest(q),
                        MEASURE,
                    ))
                }
                Err(_) => {
                    return Err(ScenarioError::value(
                        "select.robust.measure",
                        shown,
                        format!("{MEASURE}{hint}"),
                    ))
                }
            }
        }
    };
    Ok(Robust {
        vary,
        samples: samples as usize,
        measure,
    })
}
