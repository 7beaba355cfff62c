//! `sweep`: the grid in parallel to CSV or Parquet with the best list and the summary,
//! `--resume` from a partial, shards of a Slurm array; the progress bar lives here.

use super::*;
pub use graspopt::run::sweep::TableFormat;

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

/// Opens a partial for reading and appending.
fn open_partial(partial: &Path) -> Result<std::fs::File, CommandError> {
    let file = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .open(partial)
        .map_err(|e| CommandError::io(partial, e))?;
    lock_partial(&file, partial)?;
    Ok(file)
}

/// Opens `<csv>.partial` for a resumed run: checks what a killed run left there, cuts a torn
/// last line and returns the file positioned after the kept rows, with the kept rows'
/// summary. The partial is not modified when it cannot be resumed.
pub(super) fn reopen_partial(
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
    let mut file = open_partial(partial)?;
    let range = opts.shard.range(scenario.len());
    // The kept rows are scanned in parallel pieces, on as many threads as the sweep uses.
    // No more threads than megabytes to scan (a thread costs its start; the scan's result does
    // not depend on their number).
    let size = file.metadata().map_or(0, |m| m.len());
    let wanted = opts.threads.map_or_else(
        || std::thread::available_parallelism().map_or(1, NonZeroUsize::get),
        NonZeroUsize::get,
    );
    let threads = wanted.min(usize::try_from(size >> 20).unwrap_or(usize::MAX).max(1));
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads);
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
/// directly where `path` is not a regular file; row groups as a shard of `rows` rows has them.
pub(super) fn create_parquet(
    path: &Path,
    scenario: &Scenario,
    kv: Vec<(String, String)>,
    rows: u64,
) -> Result<(OutputFile, graspopt::run::parquet_out::TableWriter), CommandError> {
    use graspopt::run::parquet_out::{row_group_rows, TableWriter};
    let schema = graspopt::run::columns::schema(scenario);
    let group_rows = row_group_rows(rows);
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
        let w = TableWriter::create(file, schema, kv, group_rows).map_err(io_err(path))?;
        return Ok((out, w));
    }
    let partial = partial_path(path);
    let mut tmp = partial.as_os_str().to_owned();
    tmp.push(".new");
    let tmp = PathBuf::from(tmp);
    // Not over the partial (or the first footer) of a run that is still writing it; the new
    // one is locked before it takes the partial's name.
    partial_not_taken(&partial)?;
    partial_not_taken(&tmp)?;
    let file = std::fs::File::create(&tmp).map_err(|e| CommandError::io(&tmp, e))?;
    lock_partial(&file, &tmp)?;
    let writer_file = file.try_clone().map_err(|e| CommandError::io(&tmp, e))?;
    let w = match TableWriter::create(writer_file, schema, kv, group_rows) {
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
pub(super) fn reopen_parquet_partial(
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
    use graspopt::run::parquet_out::{row_group_rows, scan_partial, TableWriter};
    let mut file = open_partial(partial)?;
    let range = opts.shard.range(scenario.len());
    let group_rows = row_group_rows(range.end - range.start);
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
        group_rows,
    )
    .map_err(|e| CommandError::io(partial, std::io::Error::other(e)))?;
    Ok((file, w, kept))
}

/// Checks that `path`, a finished table that `--resume` leaves as it is (no partial beside
/// it), is this run's: the checks a partial gets (header, or columns and metadata; contiguous
/// indices; the first and last rows as the scenario computes them) and every row of the shard.
/// A finished file of another scenario or shard was reported "complete; nothing to do".
fn finished_is_this_runs(
    scenario: &Scenario,
    path: &Path,
    format: TableFormat,
    shard: Shard,
    kv: Vec<(String, String)>,
) -> Result<(), CommandError> {
    use graspopt::run::resume::{rows_match_scenario, ResumeError};
    let finished = |source| CommandError::Finished {
        file: path.to_path_buf(),
        source,
    };
    let mut file = std::fs::File::open(path).map_err(|e| CommandError::io(path, e))?;
    let len = file
        .metadata()
        .map_err(|e| CommandError::io(path, e))?
        .len();
    let range = shard.range(scenario.len());
    let expected = range.end - range.start;
    let (rows, end) = match format {
        TableFormat::Parquet => {
            let kept = graspopt::run::parquet_out::scan_partial(&mut file, scenario, &kv, range, 0)
                .map_err(finished)?;
            (kept.rows, kept.end)
        }
        TableFormat::Csv => {
            let pieces = 4 * rayon::current_num_threads();
            let kept = graspopt::run::resume::scan_partial(&file, scenario, range, 0, pieces)
                .map_err(finished)?;
            rows_match_scenario(scenario, &kept.ends).map_err(finished)?;
            (kept.rows, kept.bytes)
        }
    };
    if rows != expected || end != len {
        return Err(finished(ResumeError::Incomplete { rows, expected }));
    }
    Ok(())
}

/// `graspopt sweep`.
pub fn sweep(
    path: &Path,
    args: &SweepArgs,
    out: &mut dyn Write,
    err: &mut dyn Write,
) -> Result<(), CommandError> {
    use crate::cli::progress::progress_bar;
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
    if !args.no_csv {
        not_the_scenario(&csv_path, path, "output")?;
        not_the_scenario(&partial, path, "partial output")?;
    }
    if scenario.select.is_some() {
        not_the_scenario(&best_path(&csv_path), path, "best list")?;
    }
    if args.resume && !args.no_csv && writes_directly(&csv_path) {
        return Err(CommandError::Usage(format!(
            "--resume continues {}, but {} is not a regular file: it is written directly, \
             without a partial to resume from (drop --resume)",
            partial.display(),
            csv_path.display()
        )));
    }
    if args.resume && !partial.exists() && csv_path.exists() {
        let kv = graspopt::run::parquet_out::metadata_pairs(
            &text,
            (shard != Shard::ALL).then(|| shard.to_string()),
        );
        finished_is_this_runs(&scenario, &csv_path, format, shard, kv)?;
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
            let (o, w) = create_parquet(&csv_path, &scenario, kv, total)?;
            (o, w, None)
        };
        let table = csv_out.insert(out_file);
        opts.skip = kept.as_ref().map_or(0, |k| k.rows);
        let progress = progress_bar(total, args.quiet);
        progress.set_position(opts.skip);
        // The workers encode and compress the pages; this thread only appends them.
        let summary = graspopt::run::sweep::run_encoded(
            &scenario,
            &opts,
            &graspopt::run::parquet_out::ParquetChunks,
            &mut |chunk| {
                writer
                    .append(chunk)
                    .map_err(|e| SweepError::Write(std::io::Error::other(e)))
            },
            &progress,
        )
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

    let out: &mut dyn Write = if args.no_csv {
        &mut *out
    } else {
        summary_stream(&csv_path, &mut *out, &mut *err)
    };
    let s = graspopt::present::sweep_report::sweep_summary(
        &scenario,
        &graspopt::present::sweep_report::FinishedSweep {
            summary: &summary,
            list: &list,
            kind,
            shard,
            elapsed,
            resumed: kept_rows.map(|k| (k, partial.as_path())),
            table: (!args.no_csv).then_some((csv_path.as_path(), format)),
            best: &best,
        },
    );
    out.write_all(s.as_bytes())
        .map_err(|e| CommandError::io("<stdout>", e))
}
