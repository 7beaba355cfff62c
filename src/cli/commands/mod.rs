//! The commands behind the CLI: `analyze`, `check`, `draw`, `sweep` (with `--resume`), `merge`
//! and `merge-best`, returning typed errors that the binary maps to exit codes (2 bad usage or
//! scenario, 1 I/O or internal failure).
//!
//! Output goes to writers passed in, so the commands are testable without a terminal. One
//! file per command; this one holds the errors, loading a scenario and writing output files.

mod analyze;
mod draw;
mod merge;
mod outline;
mod sweep;

pub use analyze::*;
pub use draw::*;
pub use merge::*;
pub use outline::*;
pub use sweep::*;

use graspopt::present::report::AnalyzeReport;
use graspopt::run::merge::MergeError;
use graspopt::run::merge_best::MergeBestError;
use graspopt::run::resume::ResumeError;
use graspopt::run::sweep::{Shard, SweepError};
use graspopt::scenario::{Scenario, ScenarioError};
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
    /// `--resume` found the finished table (no partial beside it) of another run (exit 2, or 1
    /// for I/O); it is left untouched.
    #[error("{file}: --resume found this finished table, but it is not this run's: {source} (remove it, or drop --resume to write it again)")]
    Finished {
        /// The table.
        file: PathBuf,
        /// What differs.
        source: ResumeError,
    },
    /// The best lists of `merge-best` do not make one ranking (exit 2, or 1 for I/O).
    #[error(transparent)]
    MergeBest(#[from] MergeBestError),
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
            }
            | CommandError::Finished {
                source: ResumeError::Read(_),
                ..
            } => 1,
            CommandError::Resume { .. } | CommandError::Finished { .. } => 2,
            CommandError::Io { .. } | CommandError::Sweep { .. } => 1,
            CommandError::MergeBest(e) => {
                if e.is_io() {
                    1
                } else {
                    2
                }
            }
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
    let bytes = std::fs::File::open(path)
        .and_then(graspopt::scenario::raw::read_scenario_bytes)
        .map_err(|e| CommandError::io(path, e))?;
    let scenario_error = |source| CommandError::Scenario {
        file: path.to_path_buf(),
        source,
    };
    let text = graspopt::scenario::raw::scenario_text(bytes)
        .map_err(|e| scenario_error(ScenarioError::Raw(e)))?;
    let scenario = Scenario::from_toml(&text).map_err(scenario_error)?;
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

/// Refuses to write `output` over the scenario file `scenario` (`sweep F.toml -o F.toml`
/// replaced the scenario with its table): exit 2 naming both. An output that does not exist
/// yet is no file of the scenario.
pub fn not_the_scenario(output: &Path, scenario: &Path, what: &str) -> Result<(), CommandError> {
    match (
        std::fs::canonicalize(output),
        std::fs::canonicalize(scenario),
    ) {
        (Ok(a), Ok(b)) if a == b => Err(CommandError::Usage(format!(
            "the {what} {} is the scenario file {}: choose another output",
            output.display(),
            scenario.display()
        ))),
        _ => Ok(()),
    }
}

/// Whether `a` and `b` name the same existing file once links are followed (the same device
/// and inode: `out.csv` a link to `part0.csv`, `./res/p.csv` and `res/p.csv`), or are the same
/// path.
pub fn same_file(a: &Path, b: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (std::fs::metadata(a), std::fs::metadata(b)) {
        (Ok(x), Ok(y)) => x.dev() == y.dev() && x.ino() == y.ino(),
        _ => a == b,
    }
}

/// Takes the advisory lock of a partial that this run writes (held while `file` is open):
/// exit 2 when another graspopt run holds it, so that two runs never write one partial. A
/// file system without locks (some network ones) takes none and goes on.
pub fn lock_partial(file: &std::fs::File, partial: &Path) -> Result<(), CommandError> {
    match file.try_lock() {
        Err(std::fs::TryLockError::WouldBlock) => Err(CommandError::Usage(format!(
            "{} is being written by another graspopt run (it holds the file's lock): wait for \
             that run to end, or write to another output",
            partial.display()
        ))),
        Ok(()) | Err(std::fs::TryLockError::Error(_)) => Ok(()),
    }
}

/// Refuses to start a partial where another run holds the lock of `partial` (see
/// [`lock_partial`]); a partial that does not exist or that nobody holds is no obstacle.
pub fn partial_not_taken(partial: &Path) -> Result<(), CommandError> {
    match std::fs::File::open(partial) {
        Ok(f) => lock_partial(&f, partial),
        Err(_) => Ok(()),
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

/// Whether `path` is written directly ([`writes_directly`]) and is, once links are followed,
/// the file, pipe or terminal that this process's standard output is (`-o /dev/stdout`, or a
/// FIFO that stdout also goes to).
fn is_stdout(path: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    writes_directly(path)
        && match (std::fs::metadata(path), std::fs::metadata("/dev/stdout")) {
            (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
            _ => false,
        }
}

/// Where a command that wrote its output to `path` prints its summary: stdout, or stderr when
/// the output went to this process's own standard output, so that the stream holds the output
/// alone (`graspopt sweep FILE -o /dev/stdout | reader`).
pub fn summary_stream<'a>(
    path: &Path,
    out: &'a mut dyn Write,
    err: &'a mut dyn Write,
) -> &'a mut dyn Write {
    if is_stdout(path) {
        err
    } else {
        out
    }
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
        // Opened without truncating, locked, then emptied: a second run on the same output
        // emptied the partial a first one was still writing (exit 0 with a corrupt file).
        let file = std::fs::OpenOptions::new()
            .write(true)
            .create(true)
            .truncate(false)
            .open(&partial)
            .map_err(|e| CommandError::io(&partial, e))?;
        lock_partial(&file, &partial)?;
        file.set_len(0).map_err(|e| CommandError::io(&partial, e))?;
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
pub(super) fn write_output(path: &Path, bytes: &[u8]) -> Result<(), CommandError> {
    let mut out = OutputFile::create(path)?;
    if let Err(e) = out.file.write_all(bytes) {
        let file = out.writing().to_path_buf();
        out.abandon();
        return Err(CommandError::io(file, e));
    }
    out.finish()
}

pub(super) fn ensure_parent(path: &Path) -> Result<(), CommandError> {
    match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => {
            std::fs::create_dir_all(dir).map_err(|e| CommandError::io(dir, e))
        }
        _ => Ok(()),
    }
}
