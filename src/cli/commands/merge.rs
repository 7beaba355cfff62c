//! `merge` (shard tables into one) and `merge-best` (best lists into one ranking).

use super::*;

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
pub(super) fn row_positions(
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
