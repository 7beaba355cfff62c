//! `merge` (shard tables into one) and `merge-best` (best lists into one ranking).

use super::*;

/// `graspopt merge-best`: merges the best lists of several shards into one ranking (the same
/// list a single run over the whole grid writes; `graspopt::run::merge_best` has the rules)
/// and writes it to `output` atomically. `by` is the score column (`None`: the one the lists
/// were ranked by, `graspopt::run::merge_best::ranked_by`). Returns its number of rows.
pub fn merge_best(
    inputs: &[PathBuf],
    output: &Path,
    top: usize,
    by: Option<&str>,
    scenario: Option<&Scenario>,
) -> Result<usize, CommandError> {
    let merged = graspopt::run::merge_best::merge_best(
        inputs,
        &mut |p| std::fs::File::open(p).map(std::io::BufReader::new),
        top,
        by,
        scenario,
    )?;
    ensure_parent(output)?;
    write_output(output, &merged.csv)?;
    Ok(merged.rows)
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
pub fn merge(
    args: &MergeArgs,
    out: &mut dyn Write,
    err: &mut dyn Write,
) -> Result<(), CommandError> {
    use graspopt::run::merge::{merge_parts, Expected};
    use std::io::{BufReader, BufWriter};
    // The same file, not only the same name: an output that is a link to a part (written
    // directly, as links are) was truncated before the part was read.
    if let Some(part) = args.parts.iter().find(|p| same_file(p, &args.output)) {
        return Err(CommandError::Usage(format!(
            "merge: the output {} is also one of the parts ({})",
            args.output.display(),
            part.display()
        )));
    }
    if let Some(scenario) = &args.scenario {
        not_the_scenario(&args.output, scenario, "output")?;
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
    let loaded = args.scenario.as_deref().map(load_text).transpose()?;
    let scenario = loaded.as_ref().map(|(s, _)| s);
    let expected = scenario.map(|s| Expected {
        header: graspopt::run::row::header_line(s, false),
        len: s.len(),
    });
    ensure_parent(&args.output)?;
    let output = OutputFile::create(&args.output)?;
    let mut sink = BufWriter::with_capacity(1 << 20, &output.file);
    let merged = if is_parquet {
        let given =
            loaded
                .as_ref()
                .zip(args.scenario.as_deref())
                .map(
                    |((scenario, text), file)| graspopt::run::parquet_out::GivenScenario {
                        scenario,
                        text,
                        file,
                    },
                );
        graspopt::run::parquet_out::merge_parts(&args.parts, &mut sink, given)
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
    if let Some(sel) = scenario.and_then(|s| s.select.as_ref()) {
        let lists: Vec<PathBuf> = args.parts.iter().map(|p| best_path(p)).collect();
        let best = best_path(&args.output);
        let n = match merge_best(
            &lists,
            &best,
            sel.top,
            Some(scenario.map_or(sel.objective.column(), |s| s.rank_column())),
            scenario,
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
    summary_stream(&args.output, out, err)
        .write_all(s.as_bytes())
        .map_err(|e| CommandError::io("<stdout>", e))
}
