//! The `graspopt` command line: parse the arguments, run the command, map the outcome to an
//! exit code (0 done, 2 bad usage or scenario, 1 I/O or internal failure).
//!
//! The commands themselves (files, writers, exit codes) are CLI glue in `src/cli/`, compiled
//! only into this binary; the computation they call is the `graspopt` library.

/// CLI glue: only the binary needs it, so it is not part of the library's API.
mod cli {
    pub mod commands;
}

use clap::{Args, Parser, Subcommand, ValueEnum};
use cli::commands::{self, AnalyzeOptions, CommandError, Format, PointChoice};
use graspopt::sweep::Shard;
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

/// `--index N | --best`, shared by `analyze` and `draw`.
#[derive(Args, Clone, Copy)]
struct PointArgs {
    /// The grid point to look at (default 0).
    #[arg(long, value_name = "N", conflicts_with = "best")]
    index: Option<u64>,
    /// The top of the best list of a scenario with [select] (evaluates every grid point in
    /// process; no CSV is written).
    #[arg(long)]
    best: bool,
}

impl PointArgs {
    fn choice(self) -> PointChoice {
        if self.best {
            PointChoice::Best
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
    },
    /// Run every grid point of the scenario's [sweep] and write CSV.
    Sweep {
        /// Scenario file (TOML).
        file: PathBuf,
        /// CSV output path (default results/<name>.csv).
        #[arg(short = 'o', long = "output")]
        output: Option<PathBuf>,
        /// Worker threads, at least 1 (default: all cores).
        #[arg(long, value_name = "N", value_parser = parse_threads)]
        threads: Option<NonZeroUsize>,
        /// Run part K of N (0-based): the contiguous index range [K·len/N, (K+1)·len/N).
        #[arg(long, value_name = "K/N")]
        shard: Option<Shard>,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
        /// Evaluate every point but write only the best list and the summary.
        #[arg(long = "no-csv")]
        no_csv: bool,
        /// Continue a killed run from <output>.partial (a finished run is left as it is).
        #[arg(long)]
        resume: bool,
    },
    /// Join the CSVs of the shards of one sweep into the CSV of the whole grid.
    Merge {
        /// The merged CSV (written through OUT.partial and a rename).
        output: PathBuf,
        /// The shard CSVs, in any order.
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
        /// How many points to keep, at least 1 (as `[select] top`).
        #[arg(long, default_value_t = 10, value_parser = parse_top)]
        top: usize,
        /// The score column the lists are ranked by (`modal_lambda_min` for
        /// `objective = "natural_freq"`).
        #[arg(long, default_value = "weighted_lambda_min")]
        by: String,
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
        } => commands::draw(
            &file,
            &commands::DrawArgs {
                point: point.choice(),
                mode,
                output,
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
        } => {
            let opts = commands::SweepArgs {
                output,
                threads,
                shard,
                quiet,
                no_csv,
                resume,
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
        ),
        Command::MergeBest {
            inputs,
            output,
            top,
            by,
        } => commands::merge_best(&inputs, &output, top, &by).map(|_| ()),
        Command::Check { file } => commands::check(&file, &mut stderr),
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

/// `--threads N`: a whole number of at least 1.
fn parse_threads(s: &str) -> Result<NonZeroUsize, String> {
    match s.trim().parse::<usize>() {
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
