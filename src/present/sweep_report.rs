//! The summary `graspopt sweep` prints when a run ends: points and speed, where the table and
//! the best list went, the status counts, and the best list in words with the points that lie
//! on the border of the swept range.
//!
//! It formats what [`crate::run::sweep`] and [`crate::run::select`] computed: the summary of
//! the run and its final best list. Values are those of the best list (the objective in its
//! units: N/m for the weighted λ_min with D = diag[…], 1/s² for `natural_freq`); seconds for
//! the elapsed time.

use crate::model::status::Status;
use crate::present::report::{point_values, robust_measure_words, text_number, text_value};
use crate::run::select::{on_border, BestEntry, ListKind};
use crate::run::sweep::{Shard, SweepSummary, TableFormat};
use crate::scenario::{Objective, Scenario, Shortest};
use std::fmt::Write as _;
use std::path::Path;

/// What the summary of a finished sweep reports besides the scenario.
#[derive(Clone, Copy, Debug)]
pub struct FinishedSweep<'a> {
    /// The run's summary (resumed rows absorbed).
    pub summary: &'a SweepSummary,
    /// The final best list.
    pub list: &'a [BestEntry],
    /// What the list holds (a shard's candidates or the final list).
    pub kind: ListKind,
    /// The shard swept.
    pub shard: Shard,
    /// Wall time of the run, in seconds.
    pub elapsed: f64,
    /// With `--resume`: the rows kept and the partial they were kept from.
    pub resumed: Option<(u64, &'a Path)>,
    /// The table written and its format (none with `--no-csv`).
    pub table: Option<(&'a Path, TableFormat)>,
    /// The best list's file (written where the scenario has `[select]`).
    pub best: &'a Path,
}

/// The summary text of a finished sweep of `scenario` (lines ending in `\n`).
pub fn sweep_summary(scenario: &Scenario, run: &FinishedSweep) -> String {
    let summary = run.summary;
    let mut s = String::new();
    let evaluated = summary.points - run.resumed.map_or(0, |(k, _)| k);
    let rate = evaluated as f64 / run.elapsed.max(1e-9);
    let _ = writeln!(
        s,
        "sweep {}: {} points (shard {}/{}) in {:.3} s, {rate:.0} points/s",
        scenario.name, summary.points, run.shard.k, run.shard.n, run.elapsed
    );
    if let Some((k, partial)) = run.resumed {
        let _ = writeln!(
            s,
            "  resumed: {k} rows kept from {}, {evaluated} evaluated",
            partial.display()
        );
    }
    if let Some((path, format)) = run.table {
        let label = match format {
            TableFormat::Csv => "csv: ",
            TableFormat::Parquet => "parquet:",
        };
        let _ = writeln!(s, "  {label} {}", path.display());
    }
    if scenario.select.is_some() {
        let _ = writeln!(s, "  best: {}", run.best.display());
    }
    let counts: Vec<String> = Status::ALL
        .iter()
        .zip(summary.counts)
        .filter(|(_, c)| *c > 0)
        .map(|(st, c)| format!("{st} {c}"))
        .collect();
    let _ = writeln!(s, "status counts: {}", counts.join(", "));
    best_points(&mut s, scenario, run);
    s
}

/// The best list in words, with the note on points at the border of the swept range.
fn best_points(s: &mut String, scenario: &Scenario, run: &FinishedSweep) {
    let Some(sel) = &scenario.select else {
        return;
    };
    let (summary, list) = (run.summary, run.list);
    let distinct = if sel.distinct > 0.0 {
        format!(", more than {} grid steps apart", Shortest(sel.distinct))
    } else {
        String::new()
    };
    // With `robust` the list is ranked by the robust measure of the objective.
    let rank_label = match robust_measure_words(scenario) {
        Some(words) => format!("robust {} ({words})", sel.objective.label()),
        None => sel.objective.label().to_string(),
    };
    let entry_label = if scenario.robust().is_some() {
        format!("robust {}", sel.objective.label())
    } else {
        sel.objective.label().to_string()
    };
    match sel.objective {
        Objective::NaturalFreq => {
            let _ = writeln!(
                s,
                "best points by {rank_label} (the smallest μ of H v = μ M v, in 1/s²; \
                 independent of units and frame){distinct}:"
            );
        }
        _ => {
            let _ = writeln!(
                s,
                "best points by {rank_label} (D = diag[{}, {}, {}]){distinct}:",
                Shortest(sel.scale.x),
                Shortest(sel.scale.y),
                Shortest(sel.scale.z)
            );
        }
    }
    if summary.best.is_empty() {
        match summary.counts[Status::Ok.index()] {
            0 => {
                let _ = writeln!(s, "  none: no point has status ok");
            }
            ok => {
                let _ = writeln!(
                    s,
                    "  none: {ok} point(s) have status ok, but none has a finite {entry_label}"
                );
            }
        }
    }
    if run.kind == ListKind::ShardCandidates {
        let _ = writeln!(
            s,
            "  (shard {} of a scenario with distinct = {}: the list holds the shard's {} \
             ranked candidates; `merge-best --scenario` applies distinct to the shards' union)",
            run.shard,
            Shortest(sel.distinct),
            list.len()
        );
    }
    let grid = &scenario.grid;
    let mut borders: Vec<(usize, String)> = Vec::new();
    for (rank, e) in list.iter().enumerate() {
        let values: Vec<String> = point_values(scenario, &e.vars)
            .iter()
            .map(|(k, v)| format!("{k} = {}", text_value(v)))
            .collect();
        let note = match e.refined {
            Some(true) => "  (refined)",
            Some(false) => "  (not moved by refinement)",
            None => "",
        };
        let border: Vec<String> = on_border(grid, &e.vars)
            .into_iter()
            .map(|k| {
                let value = text_number(e.vars[k]);
                if !borders.iter().any(|(j, v)| *j == k && *v == value) {
                    borders.push((k, value.clone()));
                }
                format!("{} = {value}", grid.vars[k].name)
            })
            .collect();
        let border = if border.is_empty() {
            String::new()
        } else {
            format!("  [on the border: {}]", border.join(", "))
        };
        let _ = writeln!(
            s,
            "  {:>3}. index {:>8}  {}  {} = {:.6e}  λ_min = {:.6e}{note}{border}",
            rank + 1,
            e.index,
            values.join(", "),
            entry_label,
            e.score,
            e.lambda_min
        );
    }
    if !borders.is_empty() {
        // One entry per variable, in declaration order, with the ends it sits at
        // (`u1 = 0.05 or 0.45`).
        let on: Vec<String> = (0..grid.vars.len())
            .filter_map(|k| {
                let ends: Vec<&str> = borders
                    .iter()
                    .filter(|(j, _)| *j == k)
                    .map(|(_, v)| v.as_str())
                    .collect();
                (!ends.is_empty()).then(|| format!("{} = {}", grid.vars[k].name, ends.join(" or ")))
            })
            .collect();
        let n = list
            .iter()
            .filter(|e| !on_border(grid, &e.vars).is_empty())
            .count();
        let _ = writeln!(
            s,
            "note: {n} of the {} best points lie on the border of the swept range ({}): \
             the optimum may lie outside it",
            list.len(),
            on.join(", ")
        );
    }
}
