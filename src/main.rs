//! The `graspopt` command line: parse the arguments, run the command, map the outcome to an
//! exit code (0 done, 2 bad usage or scenario, 1 I/O or internal failure).
//!
//! The commands themselves (files, writers, exit codes) are CLI glue in `src/cli/`, compiled
//! only into this binary; the computation they call is the `graspopt` library.

/// CLI glue: only the binary needs it, so it is not part of the library's API.
mod cli {
    pub mod commands;
    pub mod progress;
}

use clap::{Args, Parser, Subcommand, ValueEnum};
use cli::commands::{self, AnalyzeOptions, CommandError, Format, PointChoice};
use graspopt::run::sweep::Shard;
use std::num::NonZeroUsize;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "graspopt",
    version,
    about = "Static stability of planar grasps by the potential-energy method"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, ValueEnum)]
enum FormatArg {
    Text,
    Json,
}

/// `sweep --format`: the table's file format.
#[derive(Clone, Copy, ValueEnum)]
enum TableFormatArg {
    Csv,
    Parquet,
}

/// `--index N | --best | --rank R`, and `--set NAME=VALUE`, shared by `analyze` and `draw`.
#[derive(Args, Clone)]
struct PointArgs {
    /// The grid point to look at (default 0).
    #[arg(long, value_name = "N", conflicts_with_all = ["best", "rank"])]
    index: Option<u64>,
    /// The top of the best list of a scenario with [select] (evaluates every grid point in
    /// process; no CSV is written).
    #[arg(long, conflicts_with = "rank")]
    best: bool,
    /// Row R of the best list that `sweep` writes (1 = the best; refined values where
    /// refinement moved it; evaluates every grid point in process).
    #[arg(long, value_name = "R")]
    rank: Option<u64>,
    /// Evaluate at this value of a sweep variable (repeatable; a number may be a constant
    /// expression and lie off the grid; the other variables keep grid point 0's, or --index's).
    #[arg(long, value_name = "NAME=VALUE", conflicts_with_all = ["best", "rank"])]
    set: Vec<String>,
}

impl PointArgs {
    fn choice(&self) -> PointChoice {
        if self.best {
            PointChoice::Best
        } else if let Some(r) = self.rank {
            PointChoice::Rank(r)
        } else {
            PointChoice::Index(self.index.unwrap_or(0))
        }
    }
}

#[derive(Subcommand)]
enum Command {
    /// Analyse one grasp (grid point 0, or --index N, or --best): stiffness matrix,
    /// eigenvalues, verdict.
    Analyze {
        /// Scenario file (TOML).
        file: PathBuf,
        #[command(flatten)]
        point: PointArgs,
        /// Output format.
        #[arg(long, value_enum, default_value = "text")]
        format: FormatArg,
        /// Also compute H from the exact potential energy and report the difference.
        #[arg(long)]
        verify: bool,
        /// Add the derived analyses (curvature sensitivity, sliding vs rolling, prismatic equivalence).
        #[arg(long)]
        detail: bool,
    },
    /// Draw one grasp as an SVG: object, fingers, forces, and the object displaced along an
    /// eigenvector of H.
    Draw {
        /// Scenario file (TOML).
        file: PathBuf,
        #[command(flatten)]
        point: PointArgs,
        /// The eigenvector of the dashed displaced outline: 1 (the weakest, default), 2 or 3.
        #[arg(long, value_name = "K")]
        mode: Option<u64>,
        /// SVG output path (default results/<name>.svg).
        #[arg(short = 'o', long = "output")]
        output: Option<PathBuf>,
        /// With [select] robust: draw the worst perturbed grasp beside the nominal one.
        #[arg(long = "robust-worst")]
        robust_worst: bool,
    },
    /// Run every grid point of the scenario's [sweep] and write the table (CSV or Parquet).
    Sweep {
        /// Scenario file (TOML).
        file: PathBuf,
        /// Table output path (default results/<name>.csv, or .parquet with --format
        /// parquet); a path ending in .parquet is written as Parquet, .csv as CSV.
        #[arg(short = 'o', long = "output")]
        output: Option<PathBuf>,
        /// Table format: csv or parquet (default: from the extension of -o, else csv).
        #[arg(long, value_enum, value_name = "FORMAT")]
        format: Option<TableFormatArg>,
        /// Worker threads, 1 to 1024 (default: all cores; never more than the chunks of
        /// points to evaluate).
        #[arg(long, value_name = "N", value_parser = parse_threads)]
        threads: Option<NonZeroUsize>,
        /// Run part K of N (0-based): the contiguous index range [K·len/N, (K+1)·len/N).
        #[arg(long, value_name = "K/N")]
        shard: Option<Shard>,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
        /// Evaluate every point but write only the best list and the summary (no table in
        /// either format).
        #[arg(long = "no-csv")]
        no_csv: bool,
        /// Continue a killed run from <output>.partial (a finished run is left as it is).
        #[arg(long)]
        resume: bool,
    },
    /// Join the tables (CSV, or Parquet by copying row groups) of the shards of one sweep
    /// into the table of the whole grid.
    Merge {
        /// The merged table (written through OUT.partial and a rename); .parquet for Parquet
        /// parts.
        output: PathBuf,
        /// The shard tables, in any order (all CSV or all Parquet).
        #[arg(required = true, value_name = "PART")]
        parts: Vec<PathBuf>,
        /// The scenario they were swept from: check the header and that every grid point is
        /// there, and merge the best lists beside the parts when it has [select].
        #[arg(long, value_name = "FILE")]
        scenario: Option<PathBuf>,
    },
    /// Merge the best lists of several shards into one ranking.
    MergeBest {
        /// Best lists (`*.best.csv`) of the shards.
        #[arg(required = true)]
        inputs: Vec<PathBuf>,
        /// The merged list.
        #[arg(short = 'o', long = "output")]
        output: PathBuf,
        /// How many points to keep, at least 1 (as `[select] top`; default the scenario's
        /// `top` with --scenario, else 10).
        #[arg(long, value_parser = parse_top)]
        top: Option<usize>,
        /// The score column the lists are ranked by (default the scenario's ranking column
        /// with --scenario, else the lists': `robust_objective` where they have it, else
        /// `weighted_lambda_min` or, for lists ranked by natural frequency, `modal_lambda_min`).
        #[arg(long)]
        by: Option<String>,
        /// The scenario the lists were swept from: needed where it has `[select] distinct`
        /// (the rule is applied again to the union); the lists' columns are checked against it.
        #[arg(long, value_name = "FILE")]
        scenario: Option<PathBuf>,
    },
    /// List the object's outline: perimeter, area, mass, centroid, inertia, its pieces with
    /// their ranges of s (for `at = { piece = K, t }`) and its corners.
    Outline {
        /// Scenario file (TOML) with an [object.shape].
        file: PathBuf,
        /// The grid point whose outline to list, where a shape value is swept (default 0).
        #[arg(long, value_name = "N")]
        index: Option<u64>,
        /// Output format.
        #[arg(long, value_enum, default_value = "text")]
        format: FormatArg,
    },
    /// Parse and validate a scenario; print nothing else on success.
    Check {
        /// Scenario file (TOML).
        file: PathBuf,
        /// Also print the scenario's warnings (a sweep variable that no value uses) to stderr;
        /// without it a valid file prints nothing at all.
        #[arg(long)]
        warnings: bool,
    },
}

fn run(cli: Cli) -> Result<(), CommandError> {
    let mut stdout = std::io::stdout().lock();
    let mut stderr = std::io::stderr();
    match cli.command {
        Command::Analyze {
            file,
            point,
            format,
            verify,
            detail,
        } => {
            let format = match format {
                FormatArg::Text => Format::Text,
                FormatArg::Json => Format::Json,
            };
            commands::analyze(
                &file,
                &AnalyzeOptions {
                    format,
                    verify,
                    detail,
                    point: point.choice(),
                    set: point.set,
                },
                &mut stdout,
                &mut stderr,
            )
        }
        Command::Draw {
            file,
            point,
            mode,
            output,
            robust_worst,
        } => commands::draw(
            &file,
            &commands::DrawArgs {
                point: point.choice(),
                mode,
                output,
                set: point.set,
                robust_worst,
            },
            &mut stdout,
            &mut stderr,
        ),
        Command::Sweep {
            file,
            output,
            threads,
            shard,
            quiet,
            no_csv,
            resume,
            format,
        } => {
            let opts = commands::SweepArgs {
                output,
                threads,
                shard,
                quiet,
                no_csv,
                resume,
                format: format.map(|f| match f {
                    TableFormatArg::Csv => commands::TableFormat::Csv,
                    TableFormatArg::Parquet => commands::TableFormat::Parquet,
                }),
            };
            commands::sweep(&file, &opts, &mut stdout, &mut stderr)
        }
        Command::Merge {
            output,
            parts,
            scenario,
        } => commands::merge(
            &commands::MergeArgs {
                output,
                parts,
                scenario,
            },
            &mut stdout,
            &mut stderr,
        ),
        Command::MergeBest {
            inputs,
            output,
            top,
            by,
            scenario,
        } => {
            let scenario = scenario.as_deref().map(commands::load).transpose()?;
            let sel = scenario.as_ref().and_then(|s| s.select.as_ref());
            let top = top.or(sel.map(|s| s.top)).unwrap_or(10);
            // Without a column, the scenario's ranking column, or the one the lists show.
            let by = by.or_else(|| {
                scenario
                    .as_ref()
                    .filter(|_| sel.is_some())
                    .map(|s| s.rank_column().to_owned())
            });
            commands::merge_best(&inputs, &output, top, by.as_deref(), scenario.as_ref())
                .map(|_| ())
        }
        Command::Check { file, warnings } => commands::check(&file, warnings, &mut stderr),
        Command::Outline {
            file,
            index,
            format,
        } => {
            let format = match format {
                FormatArg::Text => Format::Text,
                FormatArg::Json => Format::Json,
            };
            commands::outline(&file, format, index.unwrap_or(0), &mut stdout, &mut stderr)
        }
    }
}

/// `--threads N`: a whole number of at least 1 and at most `MAX_THREADS`.
fn parse_threads(s: &str) -> Result<NonZeroUsize, String> {
    use graspopt::run::sweep::MAX_THREADS;
    match s.trim().parse::<usize>() {
        Ok(n) if n > MAX_THREADS => Err(format!("at most {MAX_THREADS} threads (got {n})")),
        Ok(n) => NonZeroUsize::new(n).ok_or_else(|| "expected at least 1 thread".to_owned()),
        Err(_) => Err(format!("expected a whole number of threads, got `{s}`")),
    }
}

/// `merge-best --top N`: a whole number of at least 1, the rule of `[select] top`.
fn parse_top(s: &str) -> Result<usize, String> {
    match s.trim().parse::<usize>() {
        Ok(0) => Err("must be an integer ≥ 1 (as `[select] top`)".to_owned()),
        Ok(n) => Ok(n),
        Err(_) => Err(format!("expected a whole number ≥ 1, got `{s}`")),
    }
}

/// The error's message followed by each cause that the message does not already show.
fn with_causes(e: &dyn std::error::Error) -> String {
    let mut msg = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        let text = c.to_string();
        if !msg.contains(&text) {
            msg.push_str(": ");
            msg.push_str(&text);
        }
        cause = c.source();
    }
    msg
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", with_causes(&e));
            ExitCode::from(e.exit_code() as u8)
        }
    }
}
