//! The commands behind the CLI: `analyze`, `check`, `draw`, `sweep` (with `--resume`), `merge`
//! and `merge-best`, returning typed errors that the binary maps to exit codes (2 bad usage or
//! scenario, 1 I/O or internal failure).
//!
//! Output goes to writers passed in, so the commands are testable without a terminal.

use graspopt::exact::{exact_stiffness, max_rel_diff};
use graspopt::merge::MergeError;
use graspopt::point::PointEvaluator;
use graspopt::report::{AnalyzeReport, VerifyReport};
use graspopt::resume::ResumeError;
use graspopt::scenario::{Scenario, ScenarioError, Shortest};
use graspopt::sweep::{Shard, SweepError};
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
    let text = std::fs::read_to_string(path).map_err(|e| CommandError::io(path, e))?;
    Scenario::from_toml(&text).map_err(|source| CommandError::Scenario {
        file: path.to_path_buf(),
        source,
    })
}

/// [`load`], then the scenario's warnings (an unused sweep variable, say) to `err`.
fn load_warning(path: &Path, err: &mut dyn Write) -> Result<Scenario, CommandError> {
    let scenario = load(path)?;
    for w in &scenario.warnings {
        let _ = writeln!(err, "warning: {}: {w}", path.display());
    }
    Ok(scenario)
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
    Mode(#[from] graspopt::draw::ModeIndexError),
    /// The in-process sweep of `--best` failed.
    #[error("--best: the sweep failed: {0}")]
    Sweep(#[from] SweepError),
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
            let opts = graspopt::sweep::SweepOptions {
                threads: None,
                shard: Shard::ALL,
                skip: 0,
                csv: false,
                top: 1,
            };
            let summary = graspopt::sweep::run(scenario, &opts, &mut std::io::sink(), &())?;
            let best = summary
                .best
                .first()
                .ok_or(PointChoiceError::NoRankedPoint)?;
            let _ = writeln!(
                err,
                "--best: grid point {} ({} = {:.6e})",
                best.index,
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
    report.reason = ev.invalid_reason();
    if opts.detail {
        let names: Vec<&str> = scenario.fingers.iter().map(|f| f.name.as_str()).collect();
        match graspopt::detail::grasp_detail(&ev.grasp, &ev.analysis) {
            Some(d) => {
                report.detail = Some(graspopt::report::detail_json(&d, &names));
                report.detail_text = Some(graspopt::report::detail_text(&d, &names));
            }
            None => {
                report.detail = Some(serde_json::Value::Null);
                report.detail_text = Some(
                    if ev.grasp.fingers.iter().all(|f| f.joint_count() == 2)
                        || ev.analysis.h.is_none()
                    {
                        format!(
                            "  not available: H is undefined at status {}",
                            ev.analysis.status
                        )
                    } else {
                        "  not available: the derived analyses (Q, ∂H/∂κo, rolling − sliding) are \
                     two-joint closed forms; this grasp has a finger of more than two joints"
                            .to_owned()
                    },
                );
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
                    .fingers()
                    .iter()
                    .map(|f| f.joint_stiffness.clone())
                    .collect();
                let mut grasp = ev.grasp.clone();
                for (finger, fo) in grasp.fingers.iter_mut().zip(ev.analysis.fingers()) {
                    finger.force = fo.force;
                }
                match exact_stiffness(&grasp, &s).map_err(|e| e.to_string()) {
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
                        error: Some(e),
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
    let scenario = load_warning(path, err)?;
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
}

/// `graspopt draw`: writes the SVG picture of one grid point.
pub fn draw(
    path: &Path,
    args: &DrawArgs,
    out: &mut dyn Write,
    err: &mut dyn Write,
) -> Result<(), CommandError> {
    let scenario = load_warning(path, err)?;
    let point_error = |source| CommandError::Point {
        file: path.to_path_buf(),
        source,
    };
    let mode = graspopt::draw::ModeIndex::new(args.mode.unwrap_or(1))
        .map_err(|e| point_error(e.into()))?;
    let index = resolve_point(&scenario, args.point, err).map_err(point_error)?;
    let picture = graspopt::draw::draw_point(&scenario, index, mode);
    let svg = graspopt::draw::to_svg(&picture, &format!("{}, grid point {index}", scenario.name));
    let svg_path = args
        .output
        .clone()
        .unwrap_or_else(|| PathBuf::from("results").join(format!("{}.svg", scenario.name)));
    ensure_parent(&svg_path)?;
    write_output(&svg_path, svg.as_bytes())?;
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
    pub threads: Option<NonZeroUsize>,
    /// `--shard K/N` (None: the whole grid).
    pub shard: Option<Shard>,
    /// No progress bar.
    pub quiet: bool,
    /// Write only the best list and the summary.
    pub no_csv: bool,
    /// Continue from `<output>.partial`.
    pub resume: bool,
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
    opts: &graspopt::sweep::SweepOptions,
) -> Result<(std::fs::File, graspopt::resume::Kept), CommandError> {
    use graspopt::resume::{rows_match_scenario, scan_partial};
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
        file.write_all(&graspopt::output::header_line(scenario, false))
            .map_err(|e| CommandError::io(partial, e))?;
    }
    Ok((file, kept))
}

/// `graspopt sweep`.
pub fn sweep(
    path: &Path,
    args: &SweepArgs,
    out: &mut dyn Write,
    err: &mut dyn Write,
) -> Result<(), CommandError> {
    use graspopt::output::{header_line, progress_bar};
    use graspopt::status::Status;
    use graspopt::sweep::{run, SweepOptions};

    let scenario = load_warning(path, err)?;
    if args.resume && args.no_csv {
        return Err(CommandError::Usage(
            "--resume continues the CSV of a killed run; with --no-csv there is no CSV to resume from (drop one of the two)".to_owned(),
        ));
    }
    let shard = args.shard.unwrap_or(Shard::ALL);
    let csv_path = args
        .output
        .clone()
        .unwrap_or_else(|| PathBuf::from("results").join(format!("{}.csv", scenario.name)));
    let mut opts = SweepOptions {
        threads: args.threads,
        shard,
        skip: 0,
        csv: !args.no_csv,
        top: scenario.select.as_ref().map_or(0, |s| s.top),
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
    // With `refine`, the best list is polished after the whole shard is known (resumed rows
    // included), so it depends on the shard's best grid points only.
    let refined = scenario
        .select
        .as_ref()
        .filter(|s| s.refine)
        .map(|_| graspopt::refine::refine_best(&scenario, &summary.best));
    if scenario.select.is_some() {
        ensure_parent(&best)?;
        let mut itoa = itoa::Buffer::new();
        let mut bytes;
        match &refined {
            Some(list) => {
                bytes = graspopt::refine::best_header(&scenario);
                for (rank, r) in list.iter().enumerate() {
                    bytes.extend_from_slice(itoa.format(rank + 1).as_bytes());
                    bytes.push(b',');
                    bytes.extend_from_slice(&r.row);
                }
            }
            None => {
                bytes = header_line(&scenario, true);
                for (rank, r) in summary.best.iter().enumerate() {
                    bytes.extend_from_slice(itoa.format(rank + 1).as_bytes());
                    bytes.push(b',');
                    bytes.extend_from_slice(&r.row);
                }
            }
        }
        write_output(&best, &bytes)?;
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
            "best points by {} (D = diag[{}, {}, {}]):",
            sel.objective.label(),
            Shortest(sel.scale.x),
            Shortest(sel.scale.y),
            Shortest(sel.scale.z)
        );
        if summary.best.is_empty() {
            match summary.counts[Status::Ok.index()] {
                0 => {
                    let _ = writeln!(s, "  none: no point has status ok");
                }
                ok => {
                    let _ = writeln!(
                        s,
                        "  none: {ok} point(s) have status ok, but none has a finite {}",
                        sel.objective.label()
                    );
                }
            }
        }
        let mut vars = vec![0.0; scenario.grid.vars.len()];
        /// A line of the summary: start index, variable values, objective, λ_min, and
        /// whether refinement moved it (None without refinement).
        type Shown = (u64, Vec<f64>, f64, f64, Option<bool>);
        let shown: Vec<Shown> = match &refined {
            Some(list) => list
                .iter()
                .map(|r| {
                    (
                        r.start,
                        r.vars.clone(),
                        r.score,
                        r.lambda_min,
                        Some(r.moved),
                    )
                })
                .collect(),
            None => summary
                .best
                .iter()
                .map(|r| {
                    scenario.grid.point(r.index, &mut vars);
                    (r.index, vars.clone(), r.score, r.lambda_min, None)
                })
                .collect(),
        };
        for (rank, (index, vars, score, lambda_min, moved)) in shown.iter().enumerate() {
            let values = graspopt::report::point_values(&scenario, vars);
            let values: Vec<String> = values.iter().map(|(k, v)| format!("{k} = {v}")).collect();
            let note = match moved {
                Some(true) => "  (refined)",
                Some(false) => "  (not moved by refinement)",
                None => "",
            };
            let _ = writeln!(
                s,
                "  {:>3}. index {:>8}  {}  {} = {:.6e}  λ_min = {:.6e}{note}",
                rank + 1,
                index,
                values.join(", "),
                sel.objective.label(),
                score,
                lambda_min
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
pub fn merge_best(
    inputs: &[PathBuf],
    output: &Path,
    top: usize,
    by: &str,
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
    use graspopt::merge::{merge_parts, Expected};
    use std::io::{BufReader, BufWriter};
    if args.parts.contains(&args.output) {
        return Err(CommandError::Usage(format!(
            "merge: the output {} is also one of the parts",
            args.output.display()
        )));
    }
    let scenario = args.scenario.as_deref().map(load).transpose()?;
    let expected = scenario.as_ref().map(|s| Expected {
        header: graspopt::output::header_line(s, false),
        len: s.len(),
    });
    ensure_parent(&args.output)?;
    let output = OutputFile::create(&args.output)?;
    let mut sink = BufWriter::with_capacity(1 << 20, &output.file);
    let merged = merge_parts(
        &args.parts,
        &mut |p| Ok(BufReader::with_capacity(1 << 20, std::fs::File::open(p)?)),
        &mut sink,
        expected.as_ref(),
    )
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
        let n = match merge_best(&lists, &best, sel.top, sel.objective.column()) {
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
