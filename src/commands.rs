//! The commands behind the CLI: `analyze`, `check`, `draw` and `sweep`, returning typed errors that
//! the binary maps to exit codes (2 bad usage or scenario, 1 I/O or internal failure).
//!
//! Output goes to writers passed in, so the commands are testable without a terminal.

use crate::exact::{exact_stiffness, max_rel_diff};
use crate::point::PointEvaluator;
use crate::report::{AnalyzeReport, VerifyReport};
use crate::scenario::{Scenario, ScenarioError};
use std::io::Write;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Why a command failed.
#[derive(Debug, Error)]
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
}

impl CommandError {
    /// The process exit code for this error.
    pub fn exit_code(&self) -> i32 {
        match self {
            CommandError::Scenario { .. } | CommandError::Usage(_) | CommandError::Point { .. } => {
                2
            }
            CommandError::Io { .. } => 1,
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
    let text = std::fs::read_to_string(path).map_err(|e| CommandError::io(path, e))?;
    Scenario::from_toml(&text).map_err(|source| CommandError::Scenario {
        file: path.to_path_buf(),
        source,
    })
}

/// Which grid point `analyze` and `draw` look at.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PointChoice {
    /// Grid point N (`--index N`; 0 by default).
    Index(u64),
    /// The top of the best list (`--best`), ranked as `sweep` ranks for `[select]`.
    Best,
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
    Mode(#[from] crate::draw::ModeIndexError),
    /// The in-process sweep of `--best` failed.
    #[error("--best: the sweep failed: {0}")]
    Sweep(#[from] crate::sweep::SweepError),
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
            let opts = crate::sweep::SweepOptions {
                threads: None,
                shard: crate::sweep::Shard::ALL,
                csv: false,
                top: 1,
            };
            let progress = crate::output::progress_bar(scenario.len(), true);
            let summary = crate::sweep::run(scenario, &opts, &mut std::io::sink(), &progress)?;
            let best = summary
                .best
                .first()
                .ok_or(PointChoiceError::NoRankedPoint)?;
            let _ = writeln!(
                err,
                "--best: grid point {} (weighted λ_min = {:.6e})",
                best.index, best.score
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
    /// JSON with the keys of SCENARIO.md.
    Json,
}

/// Options of `analyze`.
#[derive(Clone, Copy, Debug)]
pub struct AnalyzeOptions {
    /// Text or JSON.
    pub format: Format,
    /// Also run the exact-energy route.
    pub verify: bool,
    /// Add the derived analyses.
    pub detail: bool,
    /// The grid point to analyse.
    pub point: PointChoice,
}

/// Builds the `analyze` report of grid point `index` (which must lie in the grid).
pub fn analyze_report(scenario: &Scenario, index: u64, opts: &AnalyzeOptions) -> AnalyzeReport {
    let mut ev = PointEvaluator::new(scenario);
    ev.evaluate(index);
    let mut report = AnalyzeReport::new(scenario, index, &ev.vars, &ev.grasp, &ev.analysis);
    if opts.detail {
        let names: Vec<&str> = scenario.fingers.iter().map(|f| f.name.as_str()).collect();
        match crate::detail::grasp_detail(&ev.grasp, &ev.analysis) {
            Some(d) => {
                report.detail = Some(crate::detail::detail_json(&d, &names));
                report.detail_text = Some(crate::detail::detail_text(&d, &names));
            }
            None => {
                report.detail = Some(serde_json::Value::Null);
                report.detail_text = Some(format!(
                    "  not available: H is undefined at status {}",
                    ev.analysis.status
                ));
            }
        }
    }
    if opts.verify {
        report.verify = Some(match ev.analysis.h {
            None => VerifyReport {
                max_rel_diff: None,
                h_exact: None,
                g_exact: None,
                error: Some(format!("H is undefined at status {}", ev.analysis.status)),
            },
            Some(h) => {
                let s: Vec<_> = ev
                    .analysis
                    .fingers
                    .iter()
                    .map(|f| f.joint_stiffness)
                    .collect();
                let mut grasp = ev.grasp.clone();
                for (finger, fo) in grasp.fingers.iter_mut().zip(&ev.analysis.fingers) {
                    finger.force = fo.force;
                }
                match exact_stiffness(&grasp, &s) {
                    Ok((g, he)) => VerifyReport {
                        max_rel_diff: Some(max_rel_diff(&h, &he)),
                        h_exact: Some(std::array::from_fn(|i| std::array::from_fn(|j| he[(i, j)]))),
                        g_exact: Some([g.x, g.y, g.z]),
                        error: None,
                    },
                    Err(e) => VerifyReport {
                        max_rel_diff: None,
                        h_exact: None,
                        g_exact: None,
                        error: Some(e.to_string()),
                    },
                }
            }
        });
    }
    report
}

/// `graspopt analyze`.
pub fn analyze(
    path: &Path,
    opts: &AnalyzeOptions,
    out: &mut dyn Write,
    err: &mut dyn Write,
) -> Result<(), CommandError> {
    let scenario = load(path)?;
    for w in &scenario.warnings {
        let _ = writeln!(err, "warning: {}: {w}", path.display());
    }
    let index =
        resolve_point(&scenario, opts.point, err).map_err(|source| CommandError::Point {
            file: path.to_path_buf(),
            source,
        })?;
    let report = analyze_report(&scenario, index, opts);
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
    let scenario = load(path)?;
    for w in &scenario.warnings {
        let _ = writeln!(err, "warning: {}: {w}", path.display());
    }
    Ok(())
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
}

/// `graspopt draw`: writes the SVG picture of one grid point.
pub fn draw(
    path: &Path,
    args: &DrawArgs,
    out: &mut dyn Write,
    err: &mut dyn Write,
) -> Result<(), CommandError> {
    let scenario = load(path)?;
    for w in &scenario.warnings {
        let _ = writeln!(err, "warning: {}: {w}", path.display());
    }
    let point_error = |source| CommandError::Point {
        file: path.to_path_buf(),
        source,
    };
    let mode =
        crate::draw::ModeIndex::new(args.mode.unwrap_or(1)).map_err(|e| point_error(e.into()))?;
    let index = resolve_point(&scenario, args.point, err).map_err(point_error)?;
    let picture = crate::draw::draw_point(&scenario, index, mode);
    let svg = crate::draw::to_svg(&picture, &format!("{}, grid point {index}", scenario.name));
    let svg_path = args
        .output
        .clone()
        .unwrap_or_else(|| PathBuf::from("results").join(format!("{}.svg", scenario.name)));
    ensure_parent(&svg_path)?;
    write_atomically(&svg_path, svg.as_bytes())?;
    writeln!(
        out,
        "draw {}: grid point {index}, eigenvector {} → {}",
        scenario.name,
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
    pub threads: Option<usize>,
    /// `K/N`.
    pub shard: Option<String>,
    /// No progress bar.
    pub quiet: bool,
    /// Write only the best list and the summary.
    pub no_csv: bool,
}

/// `<dir>/<stem>.best.csv` beside a CSV path.
pub fn best_path(csv: &Path) -> PathBuf {
    let stem = csv
        .file_stem()
        .map_or_else(|| "sweep".into(), |s| s.to_string_lossy().into_owned());
    csv.with_file_name(format!("{stem}.best.csv"))
}

/// `PATH.partial`.
fn partial_path(path: &Path) -> PathBuf {
    let mut s = path.as_os_str().to_owned();
    s.push(".partial");
    PathBuf::from(s)
}

/// Writes `bytes` to `path` through `PATH.partial` and a rename.
fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), CommandError> {
    let partial = partial_path(path);
    std::fs::write(&partial, bytes).map_err(|e| CommandError::io(&partial, e))?;
    std::fs::rename(&partial, path).map_err(|e| CommandError::io(path, e))
}

fn ensure_parent(path: &Path) -> Result<(), CommandError> {
    match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => {
            std::fs::create_dir_all(dir).map_err(|e| CommandError::io(dir, e))
        }
        _ => Ok(()),
    }
}

/// `graspopt sweep`.
pub fn sweep(
    path: &Path,
    args: &SweepArgs,
    out: &mut dyn Write,
    err: &mut dyn Write,
) -> Result<(), CommandError> {
    use crate::output::{header_line, progress_bar};
    use crate::status::Status;
    use crate::sweep::{run, Shard, SweepOptions};

    let scenario = load(path)?;
    for w in &scenario.warnings {
        let _ = writeln!(err, "warning: {}: {w}", path.display());
    }
    let shard = match &args.shard {
        Some(s) => Shard::parse(s).map_err(|e| CommandError::Usage(e.to_string()))?,
        None => Shard::ALL,
    };
    if args.threads == Some(0) {
        return Err(CommandError::Usage(
            "--threads must be at least 1".to_owned(),
        ));
    }
    let csv_path = args
        .output
        .clone()
        .unwrap_or_else(|| PathBuf::from("results").join(format!("{}.csv", scenario.name)));
    let opts = SweepOptions {
        threads: args.threads,
        shard,
        csv: !args.no_csv,
        top: scenario.select.as_ref().map_or(0, |s| s.top),
    };
    let total = {
        let range = shard.range(scenario.len());
        range.end - range.start
    };
    let progress = progress_bar(total, args.quiet);
    let started = std::time::Instant::now();
    let summary = if args.no_csv {
        run(&scenario, &opts, &mut std::io::sink(), &progress)
    } else {
        ensure_parent(&csv_path)?;
        let partial = partial_path(&csv_path);
        // The rows arrive in chunks of a megabyte or so: they go to the file unbuffered.
        let mut file =
            std::fs::File::create(&partial).map_err(|e| CommandError::io(&partial, e))?;
        file.write_all(&header_line(&scenario, false))
            .map_err(|e| CommandError::io(&partial, e))?;
        let summary = run(&scenario, &opts, &mut file, &progress);
        // No fsync: the rename below is what protects against a killed run; durability
        // across a power cut is the file system's business and would cost a disk flush.
        drop(file);
        if summary.is_ok() {
            std::fs::rename(&partial, &csv_path).map_err(|e| CommandError::io(&csv_path, e))?;
        }
        summary
    }
    .map_err(|e| CommandError::io(&csv_path, std::io::Error::other(e.to_string())))?;
    progress.finish_and_clear();
    let elapsed = started.elapsed().as_secs_f64();

    let best = best_path(&csv_path);
    if scenario.select.is_some() {
        ensure_parent(&best)?;
        let mut bytes = header_line(&scenario, true);
        let mut itoa = itoa::Buffer::new();
        for (rank, r) in summary.best.iter().enumerate() {
            bytes.extend_from_slice(itoa.format(rank + 1).as_bytes());
            bytes.push(b',');
            bytes.extend_from_slice(&r.row);
        }
        write_atomically(&best, &bytes)?;
    }

    let mut s = String::new();
    use std::fmt::Write as _;
    let rate = summary.points as f64 / elapsed.max(1e-9);
    let _ = writeln!(
        s,
        "sweep {}: {} points (shard {}/{}) in {elapsed:.3} s, {rate:.0} points/s",
        scenario.name, summary.points, shard.k, shard.n
    );
    if !args.no_csv {
        let _ = writeln!(s, "  csv:  {}", csv_path.display());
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
        let _ = writeln!(
            s,
            "best points by weighted λ_min (D = diag[{}, {}, {}]):",
            sel.scale.x, sel.scale.y, sel.scale.z
        );
        if summary.best.is_empty() {
            let _ = writeln!(s, "  none: no point has status ok");
        }
        let mut vars = vec![0.0; scenario.grid.vars.len()];
        for (rank, r) in summary.best.iter().enumerate() {
            scenario.grid.point(r.index, &mut vars);
            let values = crate::report::point_values(&scenario, &vars);
            let shown: Vec<String> = values.iter().map(|(k, v)| format!("{k} = {v}")).collect();
            let _ = writeln!(
                s,
                "  {:>3}. index {:>8}  {}  weighted λ_min = {:.6e}  λ_min = {:.6e}",
                rank + 1,
                r.index,
                shown.join(", "),
                r.score,
                r.lambda_min
            );
        }
    }
    out.write_all(s.as_bytes())
        .map_err(|e| CommandError::io("<stdout>", e))
}

/// `graspopt merge-best`: merges the best lists of several shards into one ranking (the same
/// list a single run over the whole grid writes): points by weighted λ_min, best first, ties
/// in index order, re-ranked from 1.
pub fn merge_best(inputs: &[PathBuf], output: &Path, top: usize) -> Result<usize, CommandError> {
    let mut header: Option<csv::StringRecord> = None;
    let mut rows: Vec<(f64, u64, csv::StringRecord)> = Vec::new();
    for path in inputs {
        let mut r = csv::Reader::from_path(path)
            .map_err(|e| CommandError::io(path, std::io::Error::other(e.to_string())))?;
        let h = r
            .headers()
            .map_err(|e| CommandError::io(path, std::io::Error::other(e.to_string())))?
            .clone();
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
        let (rank, index, score) = (col("rank")?, col("index")?, col("weighted_lambda_min")?);
        if rank != 0 {
            return Err(CommandError::Usage(format!(
                "{}: `rank` is not the first column: not a best list",
                path.display()
            )));
        }
        for rec in r.records() {
            let rec =
                rec.map_err(|e| CommandError::io(path, std::io::Error::other(e.to_string())))?;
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
                .map_err(|_| bad("`weighted_lambda_min` is not a number"))?;
            rows.push((s, i, rec));
        }
    }
    let header = header
        .ok_or_else(|| CommandError::Usage("merge-best needs at least one best list".to_owned()))?;
    rows.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    rows.dedup_by_key(|r| r.1);
    rows.truncate(top);
    let mut w = csv::WriterBuilder::new().from_writer(Vec::new());
    let io = |e: csv::Error| CommandError::io(output, std::io::Error::other(e.to_string()));
    w.write_record(&header).map_err(io)?;
    for (rank, (_, _, rec)) in rows.iter().enumerate() {
        let mut fields: Vec<String> = rec.iter().map(String::from).collect();
        fields[0] = (rank + 1).to_string();
        w.write_record(&fields).map_err(io)?;
    }
    let bytes = w
        .into_inner()
        .map_err(|e| CommandError::io(output, std::io::Error::other(e.to_string())))?;
    ensure_parent(output)?;
    write_atomically(output, &bytes)?;
    Ok(rows.len())
}
