//! `analyze` and `check`: which point (`--index`, `--best`, `--rank`, `--set`), its report
//! as text or JSON, and the validation of a file without running it.

use super::*;

/// Which grid point `analyze` and `draw` look at.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PointChoice {
    /// Grid point N (`--index N`; 0 by default).
    Index(u64),
    /// The top of the best list (`--best`), ranked as `sweep` ranks for `[select]`.
    Best,
    /// Row R (1 = the best) of the best list that `sweep` writes (`--rank R`): refined values
    /// where refinement moved it.
    Rank(u64),
}

/// The point `analyze` and `draw` evaluate, resolved from `--index`, `--best`, `--rank` and
/// `--set`.
#[derive(Clone, Debug, PartialEq)]
pub struct ChosenPoint {
    /// The grid point: `--index`'s (also the one whose other values `--set` keeps), `--best`'s,
    /// or the one refinement started from (`--rank`).
    pub index: u64,
    /// The index JSON reports: `None` under `--set`.
    pub json_index: Option<u64>,
    /// The variable values to evaluate at (one per sweep variable; a string variable holds
    /// its value's index).
    pub vars: Vec<f64>,
    /// Whether `vars` are grid point `index`'s own values.
    pub on_grid: bool,
    /// How text output names the point: `grid point 12`, `best-list rank 2 (refined from grid
    /// point 12)`, `point set by --set (other variables at grid point 0)`.
    pub place: String,
}

impl Default for PointChoice {
    fn default() -> Self {
        PointChoice::Index(0)
    }
}

/// A grid point or eigenvector that the scenario does not have.
#[derive(Debug, thiserror::Error)]
pub enum PointChoiceError {
    /// `--index` past the end of the grid.
    #[error("--index {index} is outside the grid, which has {len} point(s): indices 0..={last}", last = len - 1)]
    IndexOutOfRange {
        /// The index given.
        index: u64,
        /// The number of grid points.
        len: u64,
    },
    /// `--best` on a scenario without `[select]`.
    #[error("--best needs a [select] table: without one there is no best list")]
    BestWithoutSelect,
    /// `--best` where no point has status `ok`.
    #[error("--best: no grid point has status ok, so the best list is empty")]
    NoRankedPoint,
    /// `--mode` outside 1..3.
    #[error(transparent)]
    Mode(#[from] graspopt::present::draw::ModeIndexError),
    /// The in-process sweep of `--best` or `--rank` failed.
    #[error("the in-process sweep failed: {0}")]
    Sweep(#[from] SweepError),
    /// `--rank` on a scenario without `[select]`.
    #[error("--rank needs a [select] table: without one there is no best list")]
    RankWithoutSelect,
    /// `--rank 0`.
    #[error("--rank 0: ranks count from 1 (the best)")]
    RankZero,
    /// `--rank R` past the end of the best list.
    #[error("--rank {rank}: the best list has {len} row(s)")]
    RankOutOfRange {
        /// The rank given.
        rank: u64,
        /// The rows of the best list.
        len: usize,
    },
    /// `--set` without `=`.
    #[error("--set {given}: expected NAME=VALUE (a sweep variable and its value)")]
    SetSyntax {
        /// What was given.
        given: String,
    },
    /// `--set` of a name that is not a sweep variable.
    #[error("--set {name}=…: `{name}` is not a sweep variable{suggestion}; the sweep variables are: {known}")]
    SetUnknown {
        /// The name.
        name: String,
        /// ` (did you mean `x`?)` or nothing.
        suggestion: String,
        /// The sweep variables.
        known: String,
    },
    /// The same name twice.
    #[error("--set {name}=… is given twice: give each sweep variable once (the last one is not taken over the first)")]
    SetRepeated {
        /// The name.
        name: String,
    },
    /// A value that the variable cannot take.
    #[error("--set {name}={value}: {problem}")]
    SetValue {
        /// The variable.
        name: String,
        /// The value given.
        value: String,
        /// What is wrong.
        problem: String,
    },
}

/// The values of `--set NAME=VALUE` applied to `vars` (one per sweep variable).
pub(super) fn apply_sets(
    scenario: &Scenario,
    sets: &[String],
    vars: &mut [f64],
) -> Result<(), PointChoiceError> {
    let grid = &scenario.grid;
    let mut seen: Vec<usize> = Vec::new();
    for given in sets {
        let (name, value) = given
            .split_once('=')
            .map(|(n, v)| (n.trim(), v.trim()))
            .ok_or_else(|| PointChoiceError::SetSyntax {
                given: given.clone(),
            })?;
        let names = || grid.vars.iter().map(|v| v.name.as_str());
        let k = grid
            .position(name)
            .ok_or_else(|| PointChoiceError::SetUnknown {
                name: name.to_owned(),
                suggestion: graspopt::scenario::suggest::did_you_mean(name, names()),
                known: if grid.vars.is_empty() {
                    "none (the scenario has no [sweep])".to_owned()
                } else {
                    names().collect::<Vec<_>>().join(", ")
                },
            })?;
        if seen.contains(&k) {
            return Err(PointChoiceError::SetRepeated {
                name: name.to_owned(),
            });
        }
        seen.push(k);
        let values = &grid.vars[k].values;
        let bad = |problem: String| PointChoiceError::SetValue {
            name: name.to_owned(),
            value: value.to_owned(),
            problem,
        };
        vars[k] = if values.is_strings() {
            let labels: Vec<&str> = (0..values.len()).filter_map(|i| values.label(i)).collect();
            let text = value.trim_matches('"');
            match labels.iter().position(|l| *l == text) {
                Some(i) => i as f64,
                None => {
                    return Err(bad(format!(
                        "not one of the variable's values ({}){}",
                        labels.join(", "),
                        graspopt::scenario::suggest::did_you_mean(text, labels.iter().copied())
                    )))
                }
            }
        } else {
            let e = graspopt::scenario::expr::Expr::parse(value, &[])
                .map_err(|e| bad(format!("not a constant expression: {e}")))?;
            let v = e
                .eval(&[])
                .map_err(|e| bad(format!("not a constant expression: {e}")))?;
            if !v.is_finite() {
                return Err(bad(format!("the value {v} is not finite")));
            }
            v
        };
    }
    Ok(())
}

/// The final best list, as `sweep` writes it (evaluates every grid point in process).
pub(super) fn best_list_in_process(
    scenario: &Scenario,
) -> Result<Vec<graspopt::run::select::BestEntry>, PointChoiceError> {
    Ok(graspopt::run::select::best_list_of_grid(
        scenario,
        None,
        &(),
    )?)
}

/// Resolves `choice` and `sets` (`--set NAME=VALUE`, not with `--best` or `--rank`) to the
/// point to evaluate. `--best` and `--rank` evaluate every grid point in process (no CSV is
/// written) and say so on `err`.
pub fn choose_point(
    scenario: &Scenario,
    choice: PointChoice,
    sets: &[String],
    err: &mut dyn Write,
) -> Result<ChosenPoint, PointChoiceError> {
    let grid_point = |index: u64, place: String| {
        let mut vars = vec![0.0; scenario.grid.vars.len()];
        scenario.grid.point(index, &mut vars);
        ChosenPoint {
            index,
            json_index: Some(index),
            vars,
            on_grid: true,
            place,
        }
    };
    match choice {
        PointChoice::Rank(rank) => {
            if scenario.select.is_none() {
                return Err(PointChoiceError::RankWithoutSelect);
            }
            if rank == 0 {
                return Err(PointChoiceError::RankZero);
            }
            let _ = writeln!(
                err,
                "--rank: evaluating all {} grid points of {} in process to rank them (no CSV is written)",
                scenario.len(),
                scenario.name
            );
            let list = best_list_in_process(scenario)?;
            let entry = usize::try_from(rank - 1)
                .ok()
                .and_then(|r| list.get(r))
                .ok_or(PointChoiceError::RankOutOfRange {
                    rank,
                    len: list.len(),
                })?;
            let moved = entry.refined == Some(true);
            let place = if moved {
                format!(
                    "best-list rank {rank} (refined from grid point {})",
                    entry.index
                )
            } else {
                format!("best-list rank {rank} (grid point {})", entry.index)
            };
            let _ = writeln!(
                err,
                "--rank {rank}: {place} ({} = {:.6e})",
                scenario.objective().label(),
                entry.score
            );
            let mut chosen = grid_point(entry.index, place);
            if moved {
                chosen.vars.clone_from(&entry.vars);
                chosen.on_grid = false;
            }
            Ok(chosen)
        }
        PointChoice::Best => {
            let index = resolve_point(scenario, choice, err)?;
            Ok(grid_point(index, format!("grid point {index}")))
        }
        PointChoice::Index(_) => {
            let index = resolve_point(scenario, choice, err)?;
            let mut chosen = grid_point(index, format!("grid point {index}"));
            if !sets.is_empty() {
                apply_sets(scenario, sets, &mut chosen.vars)?;
                chosen.json_index = None;
                chosen.on_grid = false;
                chosen.place = if scenario.grid.vars.len() > sets.len() {
                    format!("point set by --set (other variables at grid point {index})")
                } else {
                    "point set by --set".to_owned()
                };
            }
            Ok(chosen)
        }
    }
}

/// Resolves `choice` to a grid index. `--best` evaluates every grid point in process (no CSV
/// is written) and says so on `err`.
pub fn resolve_point(
    scenario: &Scenario,
    choice: PointChoice,
    err: &mut dyn Write,
) -> Result<u64, PointChoiceError> {
    match choice {
        PointChoice::Index(index) if index < scenario.len() => Ok(index),
        PointChoice::Index(index) => Err(PointChoiceError::IndexOutOfRange {
            index,
            len: scenario.len(),
        }),
        PointChoice::Rank(_) => Err(PointChoiceError::RankWithoutSelect),
        PointChoice::Best => {
            if scenario.select.is_none() {
                return Err(PointChoiceError::BestWithoutSelect);
            }
            let _ = writeln!(
                err,
                "--best: evaluating all {} grid points of {} in process to rank them (no CSV is written)",
                scenario.len(),
                scenario.name
            );
            let opts = graspopt::run::sweep::SweepOptions {
                threads: None,
                shard: Shard::ALL,
                skip: 0,
                csv: false,
                top: 1,
                rows: true,
            };
            let summary = graspopt::run::sweep::run(scenario, &opts, &mut std::io::sink(), &())?;
            let best = summary
                .best
                .first()
                .ok_or(PointChoiceError::NoRankedPoint)?;
            let _ = writeln!(
                err,
                "--best: grid point {} ({}{} = {:.6e})",
                best.index,
                if scenario.robust().is_some() {
                    "robust "
                } else {
                    ""
                },
                scenario.objective().label(),
                best.score
            );
            Ok(best.index)
        }
    }
}

/// Output format of `analyze`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// Human-readable text.
    Text,
    /// JSON with the keys of `docs/scenario.md#json-keys-of-analyze`.
    Json,
}

/// Options of `analyze`.
#[derive(Clone, Debug)]
pub struct AnalyzeOptions {
    /// Text or JSON.
    pub format: Format,
    /// Also run the exact-energy route.
    pub verify: bool,
    /// Add the derived analyses.
    pub detail: bool,
    /// The grid point to analyse.
    pub point: PointChoice,
    /// `--set NAME=VALUE`, in the order given.
    pub set: Vec<String>,
}

/// Builds the `analyze` report of a chosen point ([`choose_point`]).
pub fn analyze_chosen(
    scenario: &Scenario,
    chosen: &ChosenPoint,
    opts: &AnalyzeOptions,
) -> AnalyzeReport {
    let point = graspopt::present::report::ReportPoint {
        index: chosen.index,
        json_index: chosen.json_index,
        vars: (!chosen.on_grid).then_some(chosen.vars.as_slice()),
        place: Some(chosen.place.as_str()),
    };
    graspopt::present::report::analyze_point(scenario, &point, opts.verify, opts.detail, None)
}

/// `graspopt analyze`.
pub fn analyze(
    path: &Path,
    opts: &AnalyzeOptions,
    out: &mut dyn Write,
    err: &mut dyn Write,
) -> Result<(), CommandError> {
    let (scenario, _) = load_warning(path, err)?;
    let chosen = choose_point(&scenario, opts.point, &opts.set, err).map_err(|source| {
        CommandError::Point {
            file: path.to_path_buf(),
            source,
        }
    })?;
    let report = analyze_chosen(&scenario, &chosen, opts);
    let text = match opts.format {
        Format::Json => {
            serde_json::to_string_pretty(&report).expect("the report serialises") + "\n"
        }
        Format::Text => report.to_text(scenario.description.as_deref()),
    };
    out.write_all(text.as_bytes())
        .map_err(|e| CommandError::io("<stdout>", e))
}

/// `graspopt check`: validates and prints nothing on success (the contract's "nothing else"),
/// the scenario's warnings only when `warnings` is set (to `err`); the other commands print
/// them always.
pub fn check(path: &Path, warnings: bool, err: &mut dyn Write) -> Result<(), CommandError> {
    if warnings {
        load_warning(path, err).map(drop)
    } else {
        load_text(path).map(drop)
    }
}
