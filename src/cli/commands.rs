//! The commands behind the CLI: `analyze`, `check`, `draw`, `sweep` (with `--resume`), `merge`
//! and `merge-best`, returning typed errors that the binary maps to exit codes (2 bad usage or
//! scenario, 1 I/O or internal failure).
//!
//! Output goes to writers passed in, so the commands are testable without a terminal.

use graspopt::present::report::AnalyzeReport;
use graspopt::run::merge::MergeError;
use graspopt::run::resume::ResumeError;
use graspopt::run::sweep::{Shard, SweepError};
use graspopt::scenario::{Scenario, ScenarioError, Shortest};
use std::io::Write;
use std::num::NonZeroUsize;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Why a command failed.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum CommandError {
    /// The scenario file is invalid (exit 2).
    #[error("{file}: {source}")]
    Scenario {
        /// The file.
        file: PathBuf,
        /// What is wrong.
        source: ScenarioError,
    },
    /// Bad command-line usage (exit 2).
    #[error("{0}")]
    Usage(String),
    /// `--index`, `--best` or `--mode` do not fit the scenario (exit 2).
    #[error("{file}: {source}")]
    Point {
        /// The scenario file.
        file: PathBuf,
        /// What does not fit.
        source: PointChoiceError,
    },
    /// Reading or writing a file failed (exit 1).
    #[error("{file}: {source}")]
    Io {
        /// The file.
        file: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// Reading or writing a CSV file failed, or it is malformed (exit 1 for I/O, else 2).
    #[error("{file}: {source}")]
    Csv {
        /// The file.
        file: PathBuf,
        /// The CSV error.
        source: csv::Error,
    },
    /// The sweep failed (exit 1); `file` is where its rows were going.
    #[error("{file}: {source}")]
    Sweep {
        /// The partial CSV, or the scenario with `--no-csv`.
        file: PathBuf,
        /// What failed.
        source: SweepError,
    },
    /// A partial cannot be resumed (exit 2); it is left untouched.
    #[error("{file}: cannot resume: {source}")]
    Resume {
        /// The partial.
        file: PathBuf,
        /// Why.
        source: ResumeError,
    },
    /// The parts of `merge` do not make one sweep (exit 2, or 1 for I/O).
    #[error("merge into {output}: {source}")]
    Merge {
        /// The merged CSV.
        output: PathBuf,
        /// Why.
        source: MergeError,
    },
}

impl CommandError {
    /// The process exit code for this error.
    pub fn exit_code(&self) -> i32 {
        match self {
            CommandError::Scenario { .. } | CommandError::Usage(_) | CommandError::Point { .. } => {
                2
            }
            CommandError::Resume {
                source: ResumeError::Read(_),
                ..
            } => 1,
            CommandError::Resume { .. } => 2,
            CommandError::Io { .. } | CommandError::Sweep { .. } => 1,
            CommandError::Csv { source, .. } => match source.kind() {
                csv::ErrorKind::Io(_) => 1,
                _ => 2,
            },
            CommandError::Merge { source, .. } => match source {
                MergeError::Read { .. } | MergeError::Write(_) => 1,
                _ => 2,
            },
        }
    }

    /// An I/O error on `file`.
    pub fn io(file: impl AsRef<Path>, source: std::io::Error) -> Self {
        CommandError::Io {
            file: file.as_ref().to_path_buf(),
            source,
        }
    }
}

/// Reads and validates a scenario file.
pub fn load(path: &Path) -> Result<Scenario, CommandError> {
    load_text(path).map(|(s, _)| s)
}

/// Reads and validates a scenario file; also returns its text.
fn load_text(path: &Path) -> Result<(Scenario, String), CommandError> {
    let text = std::fs::read_to_string(path).map_err(|e| CommandError::io(path, e))?;
    let scenario = Scenario::from_toml(&text).map_err(|source| CommandError::Scenario {
        file: path.to_path_buf(),
        source,
    })?;
    Ok((scenario, text))
}

/// [`load_text`], then the scenario's warnings (an unused sweep variable, say) to `err`.
fn load_warning(path: &Path, err: &mut dyn Write) -> Result<(Scenario, String), CommandError> {
    let (scenario, text) = load_text(path)?;
    for w in &scenario.warnings {
        let _ = writeln!(err, "warning: {}: {w}", path.display());
    }
    Ok((scenario, text))
}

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
    #[error("--set {name}=… is given twice")]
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
fn apply_sets(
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
fn best_list_in_process(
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
    graspopt::present::report::analyze_point(scenario, &point, opts.verify, opts.detail)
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

/// `graspopt check`: validates, prints nothing on success (warnings go to `err`).
pub fn check(path: &Path, err: &mut dyn Write) -> Result<(), CommandError> {
    load_warning(path, err).map(drop)
}

/// Command-line options of `draw`.
#[derive(Clone, Debug, Default)]
pub struct DrawArgs {
    /// The grid point.
    pub point: PointChoice,
    /// The eigenvector of the displaced outline, 1..=3 (default 1, the weakest).
    pub mode: Option<u64>,
    /// SVG path (default `results/<name>.svg`).
    pub output: Option<PathBuf>,
    /// `--set NAME=VALUE`, in the order given.
    pub set: Vec<String>,
    /// `--robust-worst`: the worst perturbation of `[select] robust` beside the point.
    pub robust_worst: bool,
}

/// `graspopt draw`: writes the SVG picture of one grid point.
pub fn draw(
    path: &Path,
    args: &DrawArgs,
    out: &mut dyn Write,
    err: &mut dyn Write,
) -> Result<(), CommandError> {
    let (scenario, _) = load_warning(path, err)?;
    let point_error = |source| CommandError::Point {
        file: path.to_path_buf(),
        source,
    };
    let mode = graspopt::present::draw::ModeIndex::new(args.mode.unwrap_or(1))
        .map_err(|e| point_error(e.into()))?;
    if args.robust_worst && scenario.robust().is_none() {
        return Err(CommandError::Usage(format!(
            "--robust-worst draws the worst perturbation of [select] robust, which {} does not have",
            path.display()
        )));
    }
    let chosen = choose_point(&scenario, args.point, &args.set, err).map_err(point_error)?;
    let place = &chosen.place;
    let title = format!("{}, {place}", scenario.name);
    let svg = if args.robust_worst {
        let vars = (!chosen.on_grid).then_some(&chosen.vars[..]);
        match graspopt::present::draw::draw_robust_worst(&scenario, chosen.index, vars, place, mode)
        {
            Some((nominal, worst, j)) => {
                let worst_title = format!("{}, worst perturbation {j} of {place}", scenario.name);
                graspopt::present::draw::svg::to_svg_pair(
                    (&nominal, &title),
                    (&worst, &worst_title),
                    &format!("{title} and its worst perturbation"),
                )
            }
            None => {
                return Err(CommandError::Usage(format!(
                    "--robust-worst: {} has no robust measure at {place}",
                    path.display()
                )))
            }
        }
    } else {
        let picture = if chosen.on_grid {
            graspopt::present::draw::draw_point(&scenario, chosen.index, mode)
        } else {
            graspopt::present::draw::draw_values(
                &scenario,
                chosen.index,
                &chosen.vars,
                &chosen.place,
                mode,
            )
        };
        graspopt::present::draw::to_svg(&picture, &title)
    };
    let svg_path = args
        .output
        .clone()
        .unwrap_or_else(|| PathBuf::from("results").join(format!("{}.svg", scenario.name)));
    ensure_parent(&svg_path)?;
    write_output(&svg_path, svg.as_bytes())?;
    writeln!(
        out,
        "draw {}: {place}{}, eigenvector {} → {}",
        scenario.name,
        if args.robust_worst {
            " beside its worst perturbation"
        } else {
            ""
        },
        mode.get(),
        svg_path.display()
    )
    .map_err(|e| CommandError::io("<stdout>", e))
}

/// Command-line options of `sweep`.
#[derive(Clone, Debug, Default)]
pub struct SweepArgs {
    /// CSV path (default `results/<name>.csv`).
    pub output: Option<PathBuf>,
    /// Worker threads.
    pub threads: Option<NonZeroUsize>,
    /// `--shard K/N` (None: the whole grid).
    pub shard: Option<Shard>,
    /// No progress bar.
    pub quiet: bool,
    /// Write only the best list and the summary.
    pub no_csv: bool,
    /// Continue from `<output>.partial`.
    pub resume: bool,
    /// `--format` (None: from the extension of `output`, CSV by default).
    pub format: Option<TableFormat>,
}

/// The file format of the sweep table.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TableFormat {
    /// CSV text.
    Csv,
    /// Apache Parquet.
    Parquet,
}

impl TableFormat {
    /// The file extension.
    pub fn extension(self) -> &'static str {
        match self {
            TableFormat::Csv => "csv",
            TableFormat::Parquet => "parquet",
        }
    }

    /// The format an extension names (`.csv`, `.parquet`; any case), if any.
    pub fn of_path(path: &Path) -> Option<TableFormat> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "csv" => Some(TableFormat::Csv),
            "parquet" => Some(TableFormat::Parquet),
            _ => None,
        }
    }
}

/// The table's path and format: `-o PATH` in the format its extension names (an explicit
/// `--format` that contradicts it is a usage error), another extension in `--format` (CSV by
/// default); without `-o`, `results/<name>.<csv|parquet>`.
pub fn table_output(
    name: &str,
    output: Option<&Path>,
    format: Option<TableFormat>,
) -> Result<(PathBuf, TableFormat), CommandError> {
    match output {
        None => {
            let f = format.unwrap_or(TableFormat::Csv);
            Ok((
                PathBuf::from("results").join(format!("{name}.{}", f.extension())),
                f,
            ))
        }
        Some(p) => match (TableFormat::of_path(p), format) {
            (Some(by_ext), Some(f)) if by_ext != f => Err(CommandError::Usage(format!(
                "--format {} contradicts the extension of -o {} (drop --format, or name the output .{})",
                f.extension(),
                p.display(),
                f.extension()
            ))),
            (Some(by_ext), _) => Ok((p.to_path_buf(), by_ext)),
            (None, f) => Ok((p.to_path_buf(), f.unwrap_or(TableFormat::Csv))),
        },
    }
}

/// `<dir>/<stem>.best.csv` beside a CSV path.
pub fn best_path(csv: &Path) -> PathBuf {
    let stem = csv
        .file_stem()
        .map_or_else(|| "sweep".into(), |s| s.to_string_lossy().into_owned());
    csv.with_file_name(format!("{stem}.best.csv"))
}

/// `PATH.partial`.
pub fn partial_path(path: &Path) -> PathBuf {
    let mut s = path.as_os_str().to_owned();
    s.push(".partial");
    PathBuf::from(s)
}

/// An output file being written: a regular file (or a path that does not exist yet) through
/// `PATH.partial` and a rename, so that its name never holds half a file; a path that exists
/// and is not a regular file (a device such as `/dev/null` or `/dev/full`, a FIFO, a
/// symbolic link such as `/dev/stdout`) directly, without a partial, so that it is never
/// replaced (every writer of the CLI goes through here: sweep CSV and best list, `merge`,
/// `merge-best`, `draw`).
pub struct OutputFile {
    /// The open file: the partial, or the path itself.
    pub file: std::fs::File,
    /// The path the output is meant for.
    path: PathBuf,
    /// `PATH.partial` when written through a rename; `None` when written directly.
    partial: Option<PathBuf>,
}

/// Whether `path` is written directly (it exists and is not a regular file; a symbolic link
/// is not followed for this test, so that a link is written through rather than replaced).
pub fn writes_directly(path: &Path) -> bool {
    std::fs::symlink_metadata(path).is_ok_and(|m| !m.file_type().is_file())
}

impl OutputFile {
    /// Opens the output for `path` (see [`OutputFile`]).
    pub fn create(path: &Path) -> Result<OutputFile, CommandError> {
        if writes_directly(path) {
            let file = std::fs::OpenOptions::new()
                .write(true)
                .truncate(true)
                .open(path)
                .map_err(|e| CommandError::io(path, e))?;
            return Ok(OutputFile {
                file,
                path: path.to_path_buf(),
                partial: None,
            });
        }
        let partial = partial_path(path);
        let file = std::fs::File::create(&partial).map_err(|e| CommandError::io(&partial, e))?;
        Ok(OutputFile {
            file,
            path: path.to_path_buf(),
            partial: Some(partial),
        })
    }

    /// The partial of a killed run reopened for `--resume` (see [`reopen_partial`]), to be
    /// completed into `path`.
    fn resumed(file: std::fs::File, path: &Path) -> OutputFile {
        OutputFile {
            file,
            path: path.to_path_buf(),
            partial: Some(partial_path(path)),
        }
    }

    /// The file the bytes go to now (the partial, or the path itself), for messages.
    pub fn writing(&self) -> &Path {
        self.partial.as_deref().unwrap_or(&self.path)
    }

    /// Completes the output: the partial is renamed over the path (a direct output is
    /// complete as written).
    pub fn finish(self) -> Result<(), CommandError> {
        drop(self.file);
        match &self.partial {
            Some(partial) => {
                std::fs::rename(partial, &self.path).map_err(|e| CommandError::io(&self.path, e))
            }
            None => Ok(()),
        }
    }

    /// Gives the output up: the partial is removed (a direct output is left as written).
    pub fn abandon(self) {
        drop(self.file);
        if let Some(partial) = &self.partial {
            let _ = std::fs::remove_file(partial);
        }
    }
}

/// Writes `bytes` to `path` as an [`OutputFile`]: through `PATH.partial` and a rename, or
/// directly where `path` is not a regular file.
fn write_output(path: &Path, bytes: &[u8]) -> Result<(), CommandError> {
    let mut out = OutputFile::create(path)?;
    if let Err(e) = out.file.write_all(bytes) {
        let file = out.writing().to_path_buf();
        out.abandon();
        return Err(CommandError::io(file, e));
    }
    out.finish()
}

fn ensure_parent(path: &Path) -> Result<(), CommandError> {
    match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => {
            std::fs::create_dir_all(dir).map_err(|e| CommandError::io(dir, e))
        }
        _ => Ok(()),
    }
}

/// Opens `<csv>.partial` for a resumed run: checks what a killed run left there, cuts a torn
/// last line and returns the file positioned after the kept rows, with the kept rows'
/// summary. The partial is not modified when it cannot be resumed.
fn reopen_partial(
    scenario: &Scenario,
    partial: &Path,
    opts: &graspopt::run::sweep::SweepOptions,
) -> Result<(std::fs::File, graspopt::run::resume::Kept), CommandError> {
    use graspopt::run::resume::{rows_match_scenario, scan_partial};
    use std::io::{Seek, SeekFrom};
    let resume_err = |source| CommandError::Resume {
        file: partial.to_path_buf(),
        source,
    };
    let mut file = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .open(partial)
        .map_err(|e| CommandError::io(partial, e))?;
    let range = opts.shard.range(scenario.len());
    // The kept rows are scanned in parallel pieces, on as many threads as the sweep uses.
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(t) = opts.threads {
        pool = pool.num_threads(t.get());
    }
    let pool = pool.build().map_err(|source| CommandError::Sweep {
        file: partial.to_path_buf(),
        source: SweepError::Threads {
            threads: opts.threads,
            source,
        },
    })?;
    let pieces = pool.current_num_threads() * 4;
    let kept = pool
        .install(|| scan_partial(&file, scenario, range, opts.top, pieces))
        .map_err(resume_err)?;
    rows_match_scenario(scenario, &kept.ends).map_err(resume_err)?;
    file.set_len(kept.bytes)
        .map_err(|e| CommandError::io(partial, e))?;
    file.seek(SeekFrom::End(0))
        .map_err(|e| CommandError::io(partial, e))?;
    if kept.bytes == 0 {
        file.write_all(&graspopt::run::row::header_line(scenario, false))
            .map_err(|e| CommandError::io(partial, e))?;
    }
    Ok((file, kept))
}

/// Starts a Parquet table for `path`: through `PATH.partial` (whose magic and first footer are
/// written under a temporary name and renamed, so that a partial always has a footer), or
/// directly where `path` is not a regular file.
fn create_parquet(
    path: &Path,
    scenario: &Scenario,
    kv: Vec<(String, String)>,
) -> Result<(OutputFile, graspopt::run::parquet_out::TableWriter), CommandError> {
    use graspopt::run::parquet_out::TableWriter;
    let schema = graspopt::run::columns::schema(scenario);
    let io_err = |file: &Path| {
        let file = file.to_path_buf();
        move |e: parquet::errors::ParquetError| CommandError::io(&file, std::io::Error::other(e))
    };
    if writes_directly(path) {
        let out = OutputFile::create(path)?;
        let file = out
            .file
            .try_clone()
            .map_err(|e| CommandError::io(path, e))?;
        let w = TableWriter::create(file, schema, kv).map_err(io_err(path))?;
        return Ok((out, w));
    }
    let partial = partial_path(path);
    let mut tmp = partial.as_os_str().to_owned();
    tmp.push(".new");
    let tmp = PathBuf::from(tmp);
    let file = std::fs::File::create(&tmp).map_err(|e| CommandError::io(&tmp, e))?;
    let writer_file = file.try_clone().map_err(|e| CommandError::io(&tmp, e))?;
    let w = match TableWriter::create(writer_file, schema, kv) {
        Ok(w) => w,
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            return Err(io_err(&tmp)(e));
        }
    };
    std::fs::rename(&tmp, &partial).map_err(|e| CommandError::io(&partial, e))?;
    Ok((OutputFile::resumed(file, path), w))
}

/// Opens `<table>.parquet.partial` for a resumed run: checks that it is this run's (columns,
/// metadata, row groups, first and last kept rows), then cuts it after its last complete
/// footer and returns a writer that continues there, with the kept rows' summary. The partial
/// is not modified when it cannot be resumed.
fn reopen_parquet_partial(
    scenario: &Scenario,
    partial: &Path,
    opts: &graspopt::run::sweep::SweepOptions,
    kv: Vec<(String, String)>,
) -> Result<
    (
        std::fs::File,
        graspopt::run::parquet_out::TableWriter,
        graspopt::run::parquet_out::KeptTable,
    ),
    CommandError,
> {
    use graspopt::run::parquet_out::{scan_partial, TableWriter};
    let mut file = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .open(partial)
        .map_err(|e| CommandError::io(partial, e))?;
    let range = opts.shard.range(scenario.len());
    let kept = scan_partial(&mut file, scenario, &kv, range, opts.top).map_err(|source| {
        CommandError::Resume {
            file: partial.to_path_buf(),
            source,
        }
    })?;
    let writer_file = file.try_clone().map_err(|e| CommandError::io(partial, e))?;
    let w = TableWriter::resume(
        writer_file,
        kept.end,
        &kept.metadata,
        graspopt::run::columns::schema(scenario),
        kv,
    )
    .map_err(|e| CommandError::io(partial, std::io::Error::other(e)))?;
    Ok((file, w, kept))
}

/// `graspopt sweep`.
pub fn sweep(
    path: &Path,
    args: &SweepArgs,
    out: &mut dyn Write,
    err: &mut dyn Write,
) -> Result<(), CommandError> {
    use crate::cli::progress::progress_bar;
    use graspopt::model::status::Status;
    use graspopt::run::row::header_line;
    use graspopt::run::sweep::{run, SweepOptions};

    let (scenario, text) = load_warning(path, err)?;
    if args.resume && args.no_csv {
        return Err(CommandError::Usage(
            "--resume continues the table of a killed run; with --no-csv there is no table to resume from (drop one of the two)".to_owned(),
        ));
    }
    let shard = args.shard.unwrap_or(Shard::ALL);
    let (csv_path, format) = table_output(&scenario.name, args.output.as_deref(), args.format)?;
    let mut opts = SweepOptions {
        threads: args.threads,
        shard,
        skip: 0,
        csv: !args.no_csv,
        top: graspopt::run::select::candidate_capacity(&scenario),
        rows: scenario.select.as_ref().is_none_or(|s| s.distinct <= 0.0),
    };
    let partial = partial_path(&csv_path);
    if args.resume && !args.no_csv && writes_directly(&csv_path) {
        return Err(CommandError::Usage(format!(
            "--resume continues {}, but {} is not a regular file: it is written directly, \
             without a partial to resume from (drop --resume)",
            partial.display(),
            csv_path.display()
        )));
    }
    if args.resume && !partial.exists() && csv_path.exists() {
        return writeln!(
            out,
            "sweep {}: {} is complete (no {} to resume from); nothing to do",
            scenario.name,
            csv_path.display(),
            partial.display()
        )
        .map_err(|e| CommandError::io("<stdout>", e));
    }
    let total = {
        let range = shard.range(scenario.len());
        range.end - range.start
    };
    let started = std::time::Instant::now();
    let mut kept_rows = None;
    // The CSV being written (none with --no-csv): completed after the best list.
    let mut csv_out: Option<OutputFile> = None;
    let summary = if args.no_csv {
        let progress = progress_bar(total, args.quiet);
        let s = run(&scenario, &opts, &mut std::io::sink(), &progress);
        progress.finish_and_clear();
        s
    } else if format == TableFormat::Parquet {
        ensure_parent(&csv_path)?;
        let kv = graspopt::run::parquet_out::metadata_pairs(
            &text,
            (shard != Shard::ALL).then(|| shard.to_string()),
        );
        let (out_file, mut writer, kept) = if args.resume && partial.exists() {
            let (file, writer, kept) = reopen_parquet_partial(&scenario, &partial, &opts, kv)?;
            (OutputFile::resumed(file, &csv_path), writer, Some(kept))
        } else {
            let (o, w) = create_parquet(&csv_path, &scenario, kv)?;
            (o, w, None)
        };
        let table = csv_out.insert(out_file);
        opts.skip = kept.as_ref().map_or(0, |k| k.rows);
        let progress = progress_bar(total, args.quiet);
        progress.set_position(opts.skip);
        let summary = graspopt::run::sweep::run_table(&scenario, &opts, &mut writer, &progress)
            .and_then(|mut s| {
                writer
                    .finish()
                    .map_err(|e| SweepError::Write(std::io::Error::other(e)))?;
                if let Some(k) = kept {
                    kept_rows = Some(k.rows);
                    s.absorb(k.summary, opts.top);
                }
                Ok(s)
            });
        let _ = table;
        progress.finish_and_clear();
        summary
    } else {
        ensure_parent(&csv_path)?;
        let (csv, kept) = if args.resume && partial.exists() {
            let (file, kept) = reopen_partial(&scenario, &partial, &opts)?;
            (OutputFile::resumed(file, &csv_path), Some(kept))
        } else {
            let mut csv = OutputFile::create(&csv_path)?;
            if let Err(e) = csv.file.write_all(&header_line(&scenario, false)) {
                let file = csv.writing().to_path_buf();
                csv.abandon();
                return Err(CommandError::io(file, e));
            }
            (csv, None)
        };
        let csv = csv_out.insert(csv);
        opts.skip = kept.as_ref().map_or(0, |k| k.rows);
        let progress = progress_bar(total, args.quiet);
        progress.set_position(opts.skip);
        // The rows arrive in chunks of a megabyte or so: they go to the file unbuffered.
        // No fsync: the rename at the end is what protects against a killed run; durability
        // across a power cut is the file system's business and would cost a disk flush.
        let summary = run(&scenario, &opts, &mut csv.file, &progress).map(|mut s| {
            if let Some(k) = kept {
                kept_rows = Some(k.rows);
                s.absorb(k.summary, opts.top);
            }
            s
        });
        progress.finish_and_clear();
        summary
    }
    .map_err(|source| CommandError::Sweep {
        // A write error is the CSV's (its partial, or the path written directly); the others
        // are the sweep of the scenario.
        file: match (&source, &csv_out) {
            (SweepError::Write(_), Some(csv)) => csv.writing().to_path_buf(),
            _ => path.to_path_buf(),
        },
        source,
    })?;
    let elapsed = started.elapsed().as_secs_f64();

    // The best list before the rename: a final CSV under its name means the run is complete,
    // its best list included.
    let best = best_path(&csv_path);
    // The final list (`distinct`, refinement, `on_border`) after the whole shard is known
    // (resumed rows included), so it depends on the shard's ranked grid points only.
    let kind = graspopt::run::select::shard_list_kind(&scenario, shard.n);
    let list = graspopt::run::select::best_list(&scenario, &summary.best, kind);
    if scenario.select.is_some() {
        ensure_parent(&best)?;
        write_output(&best, &graspopt::run::select::best_csv(&scenario, &list))?;
    }
    if let Some(csv) = csv_out {
        csv.finish()?;
    }

    let mut s = String::new();
    use std::fmt::Write as _;
    let evaluated = summary.points - kept_rows.unwrap_or(0);
    let rate = evaluated as f64 / elapsed.max(1e-9);
    let _ = writeln!(
        s,
        "sweep {}: {} points (shard {}/{}) in {elapsed:.3} s, {rate:.0} points/s",
        scenario.name, summary.points, shard.k, shard.n
    );
    if let Some(k) = kept_rows {
        let _ = writeln!(
            s,
            "  resumed: {k} rows kept from {}, {evaluated} evaluated",
            partial.display()
        );
    }
    if !args.no_csv {
        let label = match format {
            TableFormat::Csv => "csv: ",
            TableFormat::Parquet => "parquet:",
        };
        let _ = writeln!(s, "  {label} {}", csv_path.display());
    }
    if scenario.select.is_some() {
        let _ = writeln!(s, "  best: {}", best.display());
    }
    let counts: Vec<String> = Status::ALL
        .iter()
        .zip(summary.counts)
        .filter(|(_, c)| *c > 0)
        .map(|(st, c)| format!("{st} {c}"))
        .collect();
    let _ = writeln!(s, "status counts: {}", counts.join(", "));
    if let Some(sel) = &scenario.select {
        let distinct = if sel.distinct > 0.0 {
            format!(", more than {} grid steps apart", Shortest(sel.distinct))
        } else {
            String::new()
        };
        // With `robust` the list is ranked by the robust measure of the objective.
        let rank_label = match graspopt::present::report::robust_measure_words(&scenario) {
            Some(words) => format!("robust {} ({words})", sel.objective.label()),
            None => sel.objective.label().to_string(),
        };
        let entry_label = if scenario.robust().is_some() {
            format!("robust {}", sel.objective.label())
        } else {
            sel.objective.label().to_string()
        };
        match sel.objective {
            graspopt::scenario::Objective::NaturalFreq => {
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
        if kind == graspopt::run::select::ListKind::ShardCandidates {
            let _ = writeln!(
                s,
                "  (shard {shard} of a scenario with distinct = {}: the list holds the shard's {} \
                 ranked candidates; `merge-best --scenario` applies distinct to the shards' union)",
                Shortest(sel.distinct),
                list.len()
            );
        }
        let mut borders: Vec<(usize, String)> = Vec::new();
        for (rank, e) in list.iter().enumerate() {
            let values = graspopt::present::report::point_values(&scenario, &e.vars);
            let values: Vec<String> = values
                .iter()
                .map(|(k, v)| format!("{k} = {}", graspopt::present::report::text_value(v)))
                .collect();
            let note = match e.refined {
                Some(true) => "  (refined)",
                Some(false) => "  (not moved by refinement)",
                None => "",
            };
            let border: Vec<String> = graspopt::run::select::on_border(&scenario.grid, &e.vars)
                .into_iter()
                .map(|k| {
                    let value = graspopt::present::report::text_number(e.vars[k]);
                    let name = &scenario.grid.vars[k].name;
                    if !borders.iter().any(|(j, v)| *j == k && *v == value) {
                        borders.push((k, value.clone()));
                    }
                    format!("{name} = {value}")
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
            let on: Vec<String> = (0..scenario.grid.vars.len())
                .filter_map(|k| {
                    let ends: Vec<&str> = borders
                        .iter()
                        .filter(|(j, _)| *j == k)
                        .map(|(_, v)| v.as_str())
                        .collect();
                    (!ends.is_empty())
                        .then(|| format!("{} = {}", scenario.grid.vars[k].name, ends.join(" or ")))
                })
                .collect();
            let n = list
                .iter()
                .filter(|e| !graspopt::run::select::on_border(&scenario.grid, &e.vars).is_empty())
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
    out.write_all(s.as_bytes())
        .map_err(|e| CommandError::io("<stdout>", e))
}

/// `graspopt merge-best`: merges the best lists of several shards into one ranking (the same
/// list a single run over the whole grid writes): points by weighted λ_min, best first, ties
/// in index order, re-ranked from 1. `by` is the score column (`weighted_lambda_min`, or
/// `modal_lambda_min` for `objective = "natural_freq"`).
///
/// With `scenario` (`--scenario FILE`), every list must have that scenario's best-list columns,
/// and where it has `[select] distinct` the rule is applied again to the union (its rows' variable
/// values give the distances) and `steps_to_better` is recomputed. A list ranked with `distinct`
/// (it has a `steps_to_better` column) cannot be merged without the scenario.
pub fn merge_best(
    inputs: &[PathBuf],
    output: &Path,
    top: usize,
    by: &str,
    scenario: Option<&Scenario>,
) -> Result<usize, CommandError> {
    let mut header: Option<csv::StringRecord> = None;
    let mut rows: Vec<(f64, u64, csv::StringRecord)> = Vec::new();
    for path in inputs {
        let csv_err = |source| CommandError::Csv {
            file: path.clone(),
            source,
        };
        let mut r = csv::Reader::from_path(path).map_err(csv_err)?;
        let h = r.headers().map_err(csv_err)?.clone();
        match scenario {
            None if h.iter().any(|c| c == "steps_to_better") => {
                return Err(CommandError::Usage(format!(
                    "{}: this best list was ranked with [select] distinct (it has a \
                     `steps_to_better` column): merge-best needs --scenario FILE to apply \
                     distinct again to the union of the lists",
                    path.display()
                )));
            }
            Some(sc) => {
                let expected = graspopt::run::select::best_header(sc);
                let expected = String::from_utf8_lossy(&expected);
                let fields: Vec<&str> = expected.trim_end().split(',').collect();
                if h.iter().ne(fields.iter().copied()) {
                    return Err(CommandError::Usage(format!(
                        "{}: its columns are not those of the best list of scenario {}",
                        path.display(),
                        sc.name
                    )));
                }
            }
            None => {}
        }
        match &header {
            None => header = Some(h.clone()),
            Some(first) if *first != h => {
                return Err(CommandError::Usage(format!(
                    "{}: its columns differ from those of {}",
                    path.display(),
                    inputs[0].display()
                )));
            }
            Some(_) => {}
        }
        let col = |name: &str| {
            h.iter().position(|c| c == name).ok_or_else(|| {
                CommandError::Usage(format!(
                    "{}: no `{name}` column: not a best list",
                    path.display()
                ))
            })
        };
        let (rank, index, score) = (col("rank")?, col("index")?, col(by)?);
        if rank != 0 {
            return Err(CommandError::Usage(format!(
                "{}: `rank` is not the first column: not a best list",
                path.display()
            )));
        }
        for rec in r.records() {
            let rec = rec.map_err(csv_err)?;
            let bad = |what: &str| {
                CommandError::Usage(format!(
                    "{}: line {}: {what}",
                    path.display(),
                    rec.position().map_or(0, |p| p.line())
                ))
            };
            let i: u64 = rec[index]
                .parse()
                .map_err(|_| bad("`index` is not an integer"))?;
            let s: f64 = rec[score]
                .parse()
                .map_err(|_| bad(&format!("`{by}` is not a number")))?;
            // A best list ranks finite scores only: a NaN or an infinity was not written by
            // a sweep, and would rank first (or last) by any order.
            if !s.is_finite() {
                return Err(bad(&format!(
                    "`{by}` is {}: a best list holds finite scores only",
                    &rec[score]
                )));
            }
            rows.push((s, i, rec));
        }
    }
    let header = header
        .ok_or_else(|| CommandError::Usage("merge-best needs at least one best list".to_owned()))?;
    rows.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    rows.dedup_by_key(|r| r.1);
    let distinct = scenario
        .and_then(|sc| sc.select.as_ref().map(|sel| (sc, sel.distinct)))
        .filter(|(_, d)| *d > 0.0);
    if let Some((sc, d)) = distinct {
        let positions = row_positions(sc, &header, &rows, inputs)?;
        let kept = graspopt::run::select::greedy(&sc.grid, d, &positions, top);
        let last = header.len() - 1;
        let mut thinned = Vec::with_capacity(kept.len());
        for (k, &i) in kept.iter().enumerate() {
            let nearest = kept[..k]
                .iter()
                .map(|&j| graspopt::run::select::distance(&sc.grid, &positions[j], &positions[i]))
                .fold(f64::INFINITY, f64::min);
            let (score, index, rec) = &rows[i];
            let mut fields: Vec<String> = rec.iter().map(String::from).collect();
            fields[last] = if nearest.is_finite() {
                zmij::Buffer::new().format_finite(nearest).to_owned()
            } else {
                String::new()
            };
            thinned.push((*score, *index, csv::StringRecord::from(fields)));
        }
        rows = thinned;
    }
    rows.truncate(top);
    let mut w = csv::WriterBuilder::new().from_writer(Vec::new());
    let io = |source| CommandError::Csv {
        file: output.to_path_buf(),
        source,
    };
    w.write_record(&header).map_err(io)?;
    for (rank, (_, _, rec)) in rows.iter().enumerate() {
        let mut fields: Vec<String> = rec.iter().map(String::from).collect();
        fields[0] = (rank + 1).to_string();
        w.write_record(&fields).map_err(io)?;
    }
    let bytes = w
        .into_inner()
        .map_err(|e| CommandError::io(output, e.into_error()))?;
    ensure_parent(output)?;
    write_output(output, &bytes)?;
    Ok(rows.len())
}

/// The positions of `distinct` of best-list rows, from their variable columns.
fn row_positions(
    scenario: &Scenario,
    header: &csv::StringRecord,
    rows: &[(f64, u64, csv::StringRecord)],
    inputs: &[PathBuf],
) -> Result<Vec<Vec<f64>>, CommandError> {
    let grid = &scenario.grid;
    let cols: Vec<usize> = grid
        .vars
        .iter()
        .map(|v| {
            header
                .iter()
                .position(|c| c == v.name)
                .unwrap_or(usize::MAX)
        })
        .collect();
    let mut out = Vec::with_capacity(rows.len());
    for (_, index, rec) in rows {
        let bad = |name: &str, value: &str| {
            CommandError::Usage(format!(
                "{}: the row of index {index} has `{name}` = `{value}`, not a value of scenario {}",
                inputs[0].display(),
                scenario.name
            ))
        };
        let mut vars = vec![0.0; grid.vars.len()];
        for ((var, &c), v) in grid.vars.iter().zip(&cols).zip(vars.iter_mut()) {
            let field = rec.get(c).unwrap_or("");
            *v = if var.values.is_strings() {
                (0..var.values.len())
                    .find(|&i| var.values.label(i) == Some(field))
                    .ok_or_else(|| bad(&var.name, field))? as f64
            } else {
                field
                    .parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| bad(&var.name, field))?
            };
        }
        let mut p = vec![0.0; grid.vars.len()];
        graspopt::run::select::value_positions(grid, &vars, &mut p);
        out.push(p);
    }
    Ok(out)
}

/// Options of `graspopt merge`.
#[derive(Clone, Debug)]
pub struct MergeArgs {
    /// The merged CSV.
    pub output: PathBuf,
    /// The shard CSVs, in any order.
    pub parts: Vec<PathBuf>,
    /// The scenario the parts were swept from: then the header must be its header, the rows
    /// must cover its whole grid, and with `[select]` the parts' best lists are merged too.
    pub scenario: Option<PathBuf>,
}

/// `graspopt merge`: joins shard CSVs into the file one run over the whole grid writes,
/// through `OUTPUT.partial` and a rename (the partial is removed when the parts do not fit).
pub fn merge(args: &MergeArgs, out: &mut dyn Write) -> Result<(), CommandError> {
    use graspopt::run::merge::{merge_parts, Expected};
    use std::io::{BufReader, BufWriter};
    if args.parts.contains(&args.output) {
        return Err(CommandError::Usage(format!(
            "merge: the output {} is also one of the parts",
            args.output.display()
        )));
    }
    // Parts and output all CSV or all Parquet (by their extensions).
    let parquet = |p: &PathBuf| TableFormat::of_path(p) == Some(TableFormat::Parquet);
    let is_parquet = parquet(&args.output);
    if let Some(odd) = args.parts.iter().find(|p| parquet(p) != is_parquet) {
        return Err(CommandError::Usage(format!(
            "merge: {} is {} but the output {} is {}: parts and output are all CSV or all Parquet",
            odd.display(),
            if is_parquet { "not Parquet" } else { "Parquet" },
            args.output.display(),
            if is_parquet { "Parquet" } else { "CSV" },
        )));
    }
    let scenario = args.scenario.as_deref().map(load).transpose()?;
    let expected = scenario.as_ref().map(|s| Expected {
        header: graspopt::run::row::header_line(s, false),
        len: s.len(),
    });
    ensure_parent(&args.output)?;
    let output = OutputFile::create(&args.output)?;
    let mut sink = BufWriter::with_capacity(1 << 20, &output.file);
    let merged = if is_parquet {
        graspopt::run::parquet_out::merge_parts(&args.parts, &mut sink, scenario.as_ref())
    } else {
        merge_parts(
            &args.parts,
            &mut |p| Ok(BufReader::with_capacity(1 << 20, std::fs::File::open(p)?)),
            &mut sink,
            expected.as_ref(),
        )
    }
    .and_then(|m| {
        sink.flush().map_err(MergeError::Write)?;
        Ok(m)
    });
    drop(sink);
    let summary = match merged {
        Ok(m) => m,
        Err(source) => {
            output.abandon();
            return Err(CommandError::Merge {
                output: args.output.clone(),
                source,
            });
        }
    };
    let mut s = format!(
        "merge: {} rows from {} parts into {}\n",
        summary.rows,
        summary.parts,
        args.output.display()
    );
    // The best lists before the rename, as `sweep` does: a final CSV means a complete merge.
    if let Some(sel) = scenario.as_ref().and_then(|s| s.select.as_ref()) {
        let lists: Vec<PathBuf> = args.parts.iter().map(|p| best_path(p)).collect();
        let best = best_path(&args.output);
        let n = match merge_best(
            &lists,
            &best,
            sel.top,
            scenario
                .as_ref()
                .map_or(sel.objective.column(), |s| s.rank_column()),
            scenario.as_ref(),
        ) {
            Ok(n) => n,
            Err(e) => {
                output.abandon();
                return Err(e);
            }
        };
        s.push_str(&format!(
            "  best: {n} points from {} best lists into {}\n",
            lists.len(),
            best.display()
        ));
    }
    output.finish()?;
    out.write_all(s.as_bytes())
        .map_err(|e| CommandError::io("<stdout>", e))
}

/// `graspopt outline`: the outline of grid point `index` (its own where a shape value is
/// swept) with its mass properties, pieces and corners. A scenario without `[object.shape]`,
/// an index outside the grid, or a point where the swept shape is no valid outline is exit 2.
pub fn outline(
    path: &Path,
    format: Format,
    index: u64,
    out: &mut dyn Write,
    err: &mut dyn Write,
) -> Result<(), CommandError> {
    let (scenario, _) = load_warning(path, err)?;
    let index = resolve_point(&scenario, PointChoice::Index(index), err).map_err(|source| {
        CommandError::Point {
            file: path.to_path_buf(),
            source,
        }
    })?;
    let Some(shape) = scenario.object.shape.as_ref() else {
        return Err(CommandError::Usage(format!(
            "{}: outline: the scenario has no [object.shape]",
            path.display()
        )));
    };
    let mut vars = vec![0.0; scenario.grid.vars.len()];
    scenario.grid.point(index, &mut vars);
    let at_point = |problem: String| {
        CommandError::Usage(format!(
            "{}: outline --index {index}: {problem}",
            path.display()
        ))
    };
    // The point's outline: the scenario's, or built from the point's shape values.
    let mut values = Vec::new();
    let outline = match shape.values_at(&vars, &mut values) {
        None => shape.outline.clone(),
        Some(Err(e)) => return Err(at_point(format!("object.shape: {e}"))),
        Some(Ok(())) => std::sync::Arc::new(
            graspopt::mechanics::shape::Outline::with_options(
                &shape.spec.with_values(&values),
                &shape.options,
            )
            .map_err(|e| {
                at_point(format!(
                    "{}: the shape is not a valid outline at this point: {e}",
                    e.key()
                        .map_or("object.shape".to_owned(), |k| format!("object.shape.{k}"))
                ))
            })?,
        ),
    };
    let mass = match (&scenario.object.mass.constant(), &scenario.object.mass) {
        (Some(v), _) => *v,
        (None, graspopt::scenario::Param::Expr(e)) => e
            .eval(&vars)
            .map_err(|e| at_point(format!("object.mass: {e}")))?,
        (None, _) => 0.0,
    };
    let report = graspopt::present::outline_report::OutlineReport::new(
        &scenario,
        index,
        graspopt::present::report::point_values(&scenario, &vars),
        &outline,
        mass,
    );
    let text = match format {
        Format::Json => {
            serde_json::to_string_pretty(&report).expect("the report serialises") + "\n"
        }
        Format::Text => report.to_text(),
    };
    out.write_all(text.as_bytes())
        .map_err(|e| CommandError::io("<stdout>", e))
}
