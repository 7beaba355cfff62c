//! `merge-best`: the best lists of several shards (or runs) joined into one ranking, the list
//! one run over the whole grid writes.
//!
//! Points are ranked by their score column (`weighted_lambda_min`, `modal_lambda_min` or
//! `robust_objective`, as the scenario's [`Scenario::rank_column`] says), best first, ties in
//! index order; a point listed by several inputs is kept once, and so is a refined point that
//! several starts reached (lists with a `refined` column); ranks are renumbered from 1.
//! With the scenario, every list must have its best-list columns, and where it has
//! `[select] distinct` the rule is applied again to the union ([`select::greedy`] on the rows'
//! variable values) and `steps_to_better` is recomputed. A list ranked with `distinct` (it has
//! a `steps_to_better` column) cannot be merged without the scenario.
//!
//! Inputs are opened through a function the caller passes in and the merged list is returned
//! as CSV bytes: writing it (atomically) is the caller's. Rows are carried as their CSV text,
//! so every value is the one its shard wrote. No units beyond those of the columns.

use crate::run::refine::same_point_tolerance;
use crate::run::select;
use crate::scenario::Scenario;
use std::io::Read;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Why best lists cannot be merged.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum MergeBestError {
    /// No list was given.
    #[error("merge-best needs at least one best list")]
    NoInput,
    /// A list could not be opened (an I/O failure).
    #[error("{file}: {source}")]
    Open {
        /// The list.
        file: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A list could not be read or is not well-formed CSV.
    #[error("{file}: {source}")]
    Csv {
        /// The list.
        file: PathBuf,
        /// The CSV error.
        source: csv::Error,
    },
    /// A list ranked with `distinct`, merged without the scenario that applies it again.
    #[error(
        "{file}: this best list was ranked with [select] distinct (it has a `steps_to_better` \
         column): merge-best needs --scenario FILE to apply distinct again to the union of the \
         lists"
    )]
    NeedsScenario {
        /// The list.
        file: PathBuf,
    },
    /// A list's columns are not the scenario's best-list columns.
    #[error("{file}: its columns are not those of the best list of scenario {scenario}")]
    NotTheScenarios {
        /// The list.
        file: PathBuf,
        /// The scenario's name.
        scenario: String,
    },
    /// Two lists have different columns.
    #[error("{file}: its columns differ from those of {first}")]
    ColumnsDiffer {
        /// The list.
        file: PathBuf,
        /// The first list.
        first: PathBuf,
    },
    /// A column every best list has is missing.
    #[error("{file}: no `{column}` column: not a best list")]
    MissingColumn {
        /// The list.
        file: PathBuf,
        /// The column.
        column: String,
    },
    /// `rank` is not the first column.
    #[error("{file}: `rank` is not the first column: not a best list")]
    RankNotFirst {
        /// The list.
        file: PathBuf,
    },
    /// A row's `index` is not an integer.
    #[error("{file}: line {line}: `index` is not an integer")]
    BadIndex {
        /// The list.
        file: PathBuf,
        /// The line of the row.
        line: u64,
    },
    /// A row's score is not a number.
    #[error("{file}: line {line}: `{column}` is not a number")]
    BadScore {
        /// The list.
        file: PathBuf,
        /// The line of the row.
        line: u64,
        /// The score column.
        column: String,
    },
    /// A row's score is a NaN or an infinity: a sweep never lists one, and it would rank
    /// first (or last) by any order.
    #[error("{file}: line {line}: `{column}` is {value}: a best list holds finite scores only")]
    NonFiniteScore {
        /// The list.
        file: PathBuf,
        /// The line of the row.
        line: u64,
        /// The score column.
        column: String,
        /// The field as written.
        value: String,
    },
    /// A row's sweep variable is not one of the scenario's values (for `distinct`).
    #[error(
        "{file}: the row of index {index} has `{column}` = `{value}`, not a value of scenario \
         {scenario}"
    )]
    NotAValue {
        /// The first list.
        file: PathBuf,
        /// The row's grid index.
        index: u64,
        /// The variable.
        column: String,
        /// The field as written.
        value: String,
        /// The scenario's name.
        scenario: String,
    },
}

impl MergeBestError {
    /// Whether the failure is an I/O failure (reading a list), not a list that does not fit.
    pub fn is_io(&self) -> bool {
        match self {
            MergeBestError::Open { .. } => true,
            MergeBestError::Csv { source, .. } => matches!(source.kind(), csv::ErrorKind::Io(_)),
            _ => false,
        }
    }
}

/// The merged best list.
#[derive(Clone, Debug, PartialEq)]
pub struct MergedBest {
    /// The list as CSV (header and rows), ready to be written.
    pub csv: Vec<u8>,
    /// Its number of rows.
    pub rows: usize,
}

/// One listed point: its score, grid index and row.
type Listed = (f64, u64, csv::StringRecord);

/// The column a best list was ranked by, read from the list itself (`header` and each
/// input's records in rank order): `robust_objective` where the lists have it (SCENARIO.md:
/// "ranks by the column the lists were ranked by (`robust_objective` where present)"), else
/// the first of `weighted_lambda_min` and `modal_lambda_min` (the `natural_freq` objective)
/// that never increases down any of the lists.
pub fn ranked_by(header: &csv::StringRecord, lists: &[&[csv::StringRecord]]) -> &'static str {
    if header.iter().any(|c| c == "robust_objective") {
        return "robust_objective";
    }
    let descending = |name: &str| {
        let Some(col) = header.iter().position(|c| c == name) else {
            return false;
        };
        lists.iter().all(|rows| {
            let scores: Option<Vec<f64>> = rows.iter().map(|r| r[col].parse().ok()).collect();
            scores.is_some_and(|s| s.windows(2).all(|w| w[1] <= w[0]))
        })
    };
    ["weighted_lambda_min", "modal_lambda_min"]
        .into_iter()
        .find(|c| descending(c))
        .unwrap_or("weighted_lambda_min")
}

/// Merges the best lists `inputs` (opened with `open`) into the best `top` points by the
/// column `by` (by [`ranked_by`] where `None`); with `scenario`, checks their columns against
/// it and applies its `distinct` again (see the module paragraph).
pub fn merge_best<R: Read>(
    inputs: &[PathBuf],
    open: &mut dyn FnMut(&Path) -> std::io::Result<R>,
    top: usize,
    by: Option<&str>,
    scenario: Option<&Scenario>,
) -> Result<MergedBest, MergeBestError> {
    let mut header: Option<csv::StringRecord> = None;
    let mut lists: Vec<(PathBuf, Vec<csv::StringRecord>)> = Vec::new();
    for path in inputs {
        let file = || path.clone();
        let csv_err = |source| MergeBestError::Csv {
            file: file(),
            source,
        };
        let reader = open(path).map_err(|source| MergeBestError::Open {
            file: file(),
            source,
        })?;
        let mut r = csv::Reader::from_reader(reader);
        let h = r.headers().map_err(csv_err)?.clone();
        // Each list is a best list before lists are compared (an empty file was taken for the
        // first list, and the next one blamed for differing from it).
        if h.get(0) != Some("rank") {
            return Err(MergeBestError::RankNotFirst { file: file() });
        }
        match scenario {
            None if h.iter().any(|c| c == "steps_to_better") => {
                return Err(MergeBestError::NeedsScenario { file: file() });
            }
            // The expected header as CSV reads it (a finger name with a comma is quoted).
            Some(sc) if h != crate::run::row::header_fields(&select::best_header(sc)) => {
                return Err(MergeBestError::NotTheScenarios {
                    file: file(),
                    scenario: sc.name.clone(),
                });
            }
            _ => {}
        }
        match &header {
            None => header = Some(h.clone()),
            Some(first) if *first != h => {
                return Err(MergeBestError::ColumnsDiffer {
                    file: file(),
                    first: inputs[0].clone(),
                });
            }
            Some(_) => {}
        }
        let records = r
            .records()
            .collect::<Result<Vec<_>, _>>()
            .map_err(csv_err)?;
        lists.push((path.clone(), records));
    }
    let header = header.ok_or(MergeBestError::NoInput)?;
    let by = match by {
        Some(by) => by,
        None => {
            let records: Vec<&[csv::StringRecord]> =
                lists.iter().map(|(_, r)| r.as_slice()).collect();
            ranked_by(&header, &records)
        }
    };
    let mut rows: Vec<Listed> = Vec::new();
    for (path, records) in lists {
        let file = || path.clone();
        let col = |name: &str| {
            header
                .iter()
                .position(|c| c == name)
                .ok_or_else(|| MergeBestError::MissingColumn {
                    file: file(),
                    column: name.to_owned(),
                })
        };
        let (rank, index, score) = (col("rank")?, col("index")?, col(by)?);
        if rank != 0 {
            return Err(MergeBestError::RankNotFirst { file: file() });
        }
        for rec in records {
            let line = rec.position().map_or(0, |p| p.line());
            let i: u64 = rec[index]
                .parse()
                .map_err(|_| MergeBestError::BadIndex { file: file(), line })?;
            let s: f64 = rec[score].parse().map_err(|_| MergeBestError::BadScore {
                file: file(),
                line,
                column: by.to_owned(),
            })?;
            if !s.is_finite() {
                return Err(MergeBestError::NonFiniteScore {
                    file: file(),
                    line,
                    column: by.to_owned(),
                    value: rec[score].to_owned(),
                });
            }
            rows.push((s, i, rec));
        }
    }
    rows.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    // A point listed by several inputs is kept once, at its best place (with another `--by`
    // than the lists' own column its rows need not be neighbours).
    let mut seen = std::collections::HashSet::new();
    rows.retain(|r| seen.insert(r.1));
    if header.iter().any(|c| c == "refined") {
        rows = one_row_per_point(scenario, &header, rows);
    }
    let distinct = scenario
        .and_then(|sc| sc.select.as_ref().map(|sel| (sc, sel.distinct)))
        .filter(|(_, d)| *d > 0.0);
    if let Some((sc, d)) = distinct {
        rows = thinned(sc, d, top, &header, &rows, &inputs[0])?;
    }
    rows.truncate(top);
    let mut w = csv::WriterBuilder::new().from_writer(Vec::new());
    // Writing CSV records into memory cannot fail.
    let into_vec = |source| MergeBestError::Csv {
        file: PathBuf::from("<memory>"),
        source,
    };
    w.write_record(&header).map_err(into_vec)?;
    for (rank, (_, _, rec)) in rows.iter().enumerate() {
        let rank = (rank + 1).to_string();
        w.write_record(std::iter::once(rank.as_str()).chain(rec.iter().skip(1)))
            .map_err(into_vec)?;
    }
    let csv = w
        .into_inner()
        .map_err(|e| into_vec(csv::Error::from(e.into_error())))?;
    Ok(MergedBest {
        csv,
        rows: rows.len(),
    })
}

/// The rows of refined lists (best first) with one row per refined point: rows of different
/// starts that refinement brought to one point count as one, as within one run
/// ([`crate::run::refine::Refiner`]), and the better-ranked (the first) is kept. Their sweep
/// variables (the columns between `index` and `status`) are within
/// [`same_point_tolerance`] of each other with the scenario, and equal as text without it.
fn one_row_per_point(
    scenario: Option<&Scenario>,
    header: &csv::StringRecord,
    rows: Vec<Listed>,
) -> Vec<Listed> {
    let first = header
        .iter()
        .position(|c| c == "index")
        .map_or(0, |i| i + 1);
    let end = header.iter().position(|c| c == "status").unwrap_or(first);
    // Per variable column: the tolerance of a numeric variable (None: compare the text).
    let tolerance: Vec<Option<f64>> = (first..end)
        .map(|c| {
            let var = scenario?.grid.vars.iter().find(|v| v.name == header[c])?;
            (!var.values.is_strings()).then(|| same_point_tolerance(&var.values))
        })
        .collect();
    let same = |a: &csv::StringRecord, b: &csv::StringRecord| {
        (first..end).zip(&tolerance).all(|(c, tol)| {
            let (x, y) = (a.get(c).unwrap_or(""), b.get(c).unwrap_or(""));
            match (tol, x.parse::<f64>(), y.parse::<f64>()) {
                (Some(tol), Ok(x), Ok(y)) => (x - y).abs() <= *tol,
                _ => x == y,
            }
        })
    };
    let mut kept: Vec<Listed> = Vec::with_capacity(rows.len());
    for row in rows {
        if !kept.iter().any(|k| same(&k.2, &row.2)) {
            kept.push(row);
        }
    }
    kept
}

/// The rows that `distinct = d` keeps (best first, at most `top`), each with its
/// `steps_to_better` (the last column) recomputed: the distance to the nearest better row
/// kept, empty for the first.
fn thinned(
    scenario: &Scenario,
    d: f64,
    top: usize,
    header: &csv::StringRecord,
    rows: &[Listed],
    first: &Path,
) -> Result<Vec<Listed>, MergeBestError> {
    let positions = row_positions(scenario, header, rows, first)?;
    let kept = select::greedy(&scenario.grid, d, &positions, top);
    let last = header.len() - 1;
    let mut out = Vec::with_capacity(kept.len());
    for (k, &i) in kept.iter().enumerate() {
        let nearest = kept[..k]
            .iter()
            .map(|&j| select::distance(&scenario.grid, &positions[j], &positions[i]))
            .fold(f64::INFINITY, f64::min);
        let (score, index, rec) = &rows[i];
        let mut fields: Vec<String> = rec.iter().map(String::from).collect();
        fields[last] = if nearest.is_finite() {
            zmij::Buffer::new().format_finite(nearest).to_owned()
        } else {
            String::new()
        };
        out.push((*score, *index, csv::StringRecord::from(fields)));
    }
    Ok(out)
}

/// The grid positions (for `distinct`) of best-list rows, from their variable columns.
fn row_positions(
    scenario: &Scenario,
    header: &csv::StringRecord,
    rows: &[Listed],
    first: &Path,
) -> Result<Vec<Vec<f64>>, MergeBestError> {
    let grid = &scenario.grid;
    let cols: Vec<Option<usize>> = grid
        .vars
        .iter()
        .map(|v| header.iter().position(|c| c == v.name))
        .collect();
    let mut out = Vec::with_capacity(rows.len());
    let mut vars = vec![0.0; grid.vars.len()];
    for (_, index, rec) in rows {
        for ((var, &c), v) in grid.vars.iter().zip(&cols).zip(vars.iter_mut()) {
            let field = c.and_then(|c| rec.get(c)).unwrap_or("");
            let value = if var.values.is_strings() {
                (0..var.values.len())
                    .find(|&i| var.values.label(i) == Some(field))
                    .map(|i| i as f64)
            } else {
                field.parse::<f64>().ok().filter(|x| x.is_finite())
            };
            *v = value.ok_or_else(|| MergeBestError::NotAValue {
                file: first.to_path_buf(),
                index: *index,
                column: var.name.clone(),
                value: field.to_owned(),
                scenario: scenario.name.clone(),
            })?;
        }
        let mut p = vec![0.0; grid.vars.len()];
        select::value_positions(grid, &vars, &mut p);
        out.push(p);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Merges in-memory lists named `a.csv`, `b.csv`, … by `weighted_lambda_min`.
    fn merge(lists: &[&str], top: usize) -> Result<MergedBest, MergeBestError> {
        let names: Vec<PathBuf> = (0..lists.len())
            .map(|i| PathBuf::from(format!("{}.csv", (b'a' + i as u8) as char)))
            .collect();
        let mut open = |p: &Path| {
            let i = names.iter().position(|n| n == p).expect("a listed name");
            Ok(lists[i].as_bytes())
        };
        merge_best(&names, &mut open, top, Some("weighted_lambda_min"), None)
    }

    const HEADER: &str = "rank,index,u,weighted_lambda_min\n";

    #[test]
    fn ranks_the_union_best_first_keeps_a_point_once_and_renumbers() {
        let a = format!("{HEADER}1,7,0.7,3.5\n2,2,0.2,1.25\n");
        let b = format!("{HEADER}1,4,0.4,3.5\n2,7,0.7,3.5\n3,9,0.9,0.5\n");
        let m = merge(&[&a, &b], 3).unwrap();
        assert_eq!(m.rows, 3);
        // Ties in index order; index 7 once; ranks from 1; fields as written.
        assert_eq!(
            String::from_utf8(m.csv).unwrap(),
            format!("{HEADER}1,4,0.4,3.5\n2,7,0.7,3.5\n3,2,0.2,1.25\n")
        );
    }

    #[test]
    fn a_non_finite_score_or_a_foreign_header_is_refused_with_the_file_and_line() {
        let a = format!("{HEADER}1,7,0.7,inf\n");
        let e = merge(&[&a], 3).unwrap_err();
        assert!(
            matches!(e, MergeBestError::NonFiniteScore { line: 2, .. }),
            "{e:?}"
        );
        assert_eq!(
            e.to_string(),
            "a.csv: line 2: `weighted_lambda_min` is inf: a best list holds finite scores only"
        );
        assert!(!e.is_io());
        let b = "rank,index,v,weighted_lambda_min\n1,3,0.3,1.0\n";
        let e = merge(&[&format!("{HEADER}1,7,0.7,2\n"), b], 3).unwrap_err();
        assert_eq!(
            e.to_string(),
            "b.csv: its columns differ from those of a.csv"
        );
        let e = merge(&[], 3).unwrap_err();
        assert!(matches!(e, MergeBestError::NoInput));
    }

    #[test]
    fn a_list_that_cannot_be_opened_is_an_io_failure() {
        let names = [PathBuf::from("gone.csv")];
        let mut open = |_: &Path| -> std::io::Result<&[u8]> {
            Err(std::io::Error::from(std::io::ErrorKind::NotFound))
        };
        let e = merge_best(&names, &mut open, 3, Some("weighted_lambda_min"), None).unwrap_err();
        assert!(e.is_io());
        assert!(e.to_string().starts_with("gone.csv: "), "{e}");
    }
}
