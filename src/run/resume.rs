//! Resuming a killed sweep: reading back the rows it left in `<output>.partial`.
//!
//! A sweep writes its header, then complete rows in index order, so a killed run leaves a
//! prefix of the uninterrupted file, possibly ending in a torn line. [`scan_partial`] reads
//! that prefix once, in byte ranges cut at line starts and scanned in parallel: it checks the header against the scenario's, checks that the rows carry
//! the contiguous indices from the shard's first index on, counts their statuses and rebuilds
//! the best list from them (every row holds its `status`, `lambda_min` and
//! `weighted_lambda_min` in the shortest round-trip form, so parsing them back gives the very
//! floats the sweep ranked). The caller then re-evaluates the first and last kept rows
//! ([`rows_match_scenario`]) to catch a partial written by a different scenario with the same
//! columns, truncates the torn tail and lets the sweep continue after the kept rows.
//!
//! Rows hold numbers, status and mode names and booleans only (no quoting), so a field is the
//! bytes between two commas. The scanner is hand-written for that reason: a general CSV reader
//! would allocate a record per row and parse every field, several times the work of this
//! byte scan on a 10⁷-row partial. No units: the values are copied, not interpreted.

use crate::model::status::Status;
use crate::run::point::PointEvaluator;
use crate::run::row::{header, header_line, write_row};
use crate::run::sweep::{Ranked, SweepSummary, TopK};
use crate::scenario::Scenario;
use std::io::BufRead;
use std::ops::Range;
use thiserror::Error;

/// Why a partial cannot be resumed. The partial is left as it is in every case.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ResumeError {
    /// Reading the partial failed.
    #[error("reading it failed")]
    Read(#[source] std::io::Error),
    /// Its header is not the one this scenario writes: the first column that differs.
    #[error("its header differs from the one this scenario writes: {}", describe_column(*.column, found.as_deref(), expected.as_deref()))]
    HeaderMismatch {
        /// The first column (1-based) that differs.
        column: usize,
        /// The partial's column there (`None` past its last column).
        found: Option<String>,
        /// The scenario's column there (`None` past its last column).
        expected: Option<String>,
    },
    /// A header line that is no text: a binary file under the partial's name.
    #[error("it is not CSV text (its first line is not UTF-8 without NUL bytes): a binary file under the partial's name?")]
    NotText,
    /// A header line that ends in CRLF: the file went through an editor or a transfer.
    #[error("its lines end in CRLF (\\r\\n) where graspopt writes LF (\\n): was it converted by an editor or a transfer? Convert it back (dos2unix) or remove it")]
    LineEndings,
    /// A row carries another index than the next one of the shard.
    #[error("line {line}: index {found} where {expected} was expected (the rows must be the contiguous run of shard indices from {first}; was it written with another --shard?)")]
    UnexpectedIndex {
        /// 1-based line number.
        line: u64,
        /// The index found (or the field's text when it is no integer).
        found: String,
        /// The index expected.
        expected: u64,
        /// The shard's first index.
        first: u64,
    },
    /// More rows than the shard holds.
    #[error("line {line}: index {index} is past the shard's end ({end}): written with another --shard or scenario?")]
    PastEnd {
        /// 1-based line number.
        line: u64,
        /// The index found.
        index: u64,
        /// One past the shard's last index.
        end: u64,
    },
    /// A complete row that this scenario cannot have written.
    #[error("line {line}: {what}")]
    Malformed {
        /// 1-based line number.
        line: u64,
        /// What is wrong.
        what: String,
    },
    /// A kept row differs from the row the scenario gives at its index.
    #[error("the row of index {index} differs from what this scenario computes there: the partial was written by another scenario (or another version of it)")]
    ForeignRow {
        /// The grid index.
        index: u64,
    },
    /// A Parquet partial without one complete footer: not a Parquet file that a sweep began.
    #[error("no complete Parquet footer in it: not the partial of a Parquet sweep")]
    NoFooter,
    /// A Parquet partial whose columns (names and types) are not this scenario's.
    #[error("its columns differ from this scenario's: {}", describe_column(*.column, found.as_deref(), expected.as_deref()))]
    SchemaMismatch {
        /// The first column (1-based) that differs.
        column: usize,
        /// The partial's column there, `name (type)` (`None` past its last column).
        found: Option<String>,
        /// The scenario's column there (`None` past its last column).
        expected: Option<String>,
    },
    /// A Parquet partial whose key-value metadata is not this run's.
    #[error("its metadata `{key}` {}", describe_value(found.as_deref(), expected.as_deref()))]
    MetadataMismatch {
        /// The key (`graspopt.version`, `graspopt.scenario`, `graspopt.shard`).
        key: String,
        /// The partial's value (the scenario text is not repeated).
        found: Option<String>,
        /// This run's value.
        expected: Option<String>,
    },
    /// A Parquet partial whose row groups are not those of this shard's run.
    #[error("{0}")]
    RowGroups(String),
    /// A finished table (no partial beside it, so `--resume` would keep it as it is) without
    /// every row of the shard, or with bytes after them.
    #[error(
        "it holds {rows} complete rows where the shard has {expected}, or more bytes after them"
    )]
    Incomplete {
        /// The complete rows read.
        rows: u64,
        /// The shard's rows.
        expected: u64,
    },
    /// The kept rows of a Parquet partial cannot be decoded.
    #[error("its kept rows cannot be read")]
    Parquet(#[source] parquet::errors::ParquetError),
}

/// How a partial's metadata value differs from this run's, in a message: short values quoted,
/// a long or multi-line text (the scenario file) by its first differing line.
fn describe_value(found: Option<&str>, expected: Option<&str>) -> String {
    let short = |v: &str| v.len() <= 60 && !v.contains('\n');
    match (found, expected) {
        (Some(f), Some(e)) if !(short(f) && short(e)) => {
            let (fl, el) = (f.lines(), e.lines());
            let Some((line, a, b)) = fl
                .map(Some)
                .chain(std::iter::repeat(None))
                .zip(el.map(Some).chain(std::iter::repeat(None)))
                .take(f.len().max(e.len()) + 1)
                .enumerate()
                .find(|(_, (a, b))| a != b)
                .map(|(k, (a, b))| (k + 1, a, b))
            else {
                // `lines` drops the line ends: the same lines, other ends.
                return "differs from this run's only in its line ends (CRLF or LF) or its final newline".to_owned();
            };
            let show = |l: Option<&str>| match l {
                None => "the text's end".to_owned(),
                Some(l) => show_text(l),
            };
            format!(
                "differs from this run's at line {line}: {} where this run has {}",
                show(a),
                show(b)
            )
        }
        (f, e) => format!(
            "is {} where this run writes {}",
            f.map_or("missing".to_owned(), show_text),
            e.map_or("none".to_owned(), show_text)
        ),
    }
}

/// A piece of text in a message: quoted, control characters escaped (a `\r` shows), cut at 60
/// characters.
fn show_text(v: &str) -> String {
    let mut s: String = v
        .chars()
        .take(60)
        .collect::<String>()
        .escape_debug()
        .to_string();
    if v.chars().count() > 60 {
        s.push('…');
    }
    format!("`{s}`")
}

/// The first column in which a partial's header line `found` differs from `expected`.
fn header_mismatch(found: &[u8], expected: &[u8]) -> ResumeError {
    if found.contains(&0) || std::str::from_utf8(found).is_err() {
        return ResumeError::NotText;
    }
    if found.strip_suffix(b"\r\n").is_some()
        && found.strip_suffix(b"\r\n") == expected.strip_suffix(b"\n")
    {
        return ResumeError::LineEndings;
    }
    let fields = |line: &[u8]| -> Vec<String> {
        let line = line.strip_suffix(b"\n").unwrap_or(line);
        let mut r = csv::ReaderBuilder::new()
            .has_headers(false)
            .flexible(true)
            .from_reader(line);
        match r.records().next() {
            Some(Ok(rec)) => rec.iter().map(String::from).collect(),
            _ => vec![String::from_utf8_lossy(line).into_owned()],
        }
    };
    let (found, expected) = (fields(found), fields(expected));
    let k = (0..found.len().max(expected.len()))
        .find(|&k| found.get(k) != expected.get(k))
        .unwrap_or(0);
    ResumeError::HeaderMismatch {
        column: k + 1,
        found: found.get(k).cloned(),
        expected: expected.get(k).cloned(),
    }
}

/// One line naming the differing column of a [`ResumeError::HeaderMismatch`].
fn describe_column(column: usize, found: Option<&str>, expected: Option<&str>) -> String {
    match (found, expected) {
        (Some(f), Some(e)) => format!(
            "column {column} is {} where the scenario has {}",
            show_text(f),
            show_text(e)
        ),
        (Some(f), None) => format!(
            "it has a column {column} ({}) past the scenario's last, column {}",
            show_text(f),
            column - 1
        ),
        (None, Some(e)) => format!(
            "it ends after column {} where the scenario has a column {column} ({})",
            column - 1,
            show_text(e)
        ),
        (None, None) => format!("column {column}"),
    }
}

/// What a killed run left behind.
#[derive(Debug)]
pub struct Kept {
    /// The complete rows kept.
    pub rows: u64,
    /// Bytes of the header and the kept rows: the partial is cut to this length. 0 when the
    /// run was killed before its header was complete (the header is then written again).
    pub bytes: u64,
    /// Status counts and best list of the kept rows, as the sweep would have reported them.
    pub summary: SweepSummary,
    /// The first and the last kept row (index and bytes with newline), for
    /// [`rows_match_scenario`].
    pub ends: Vec<(u64, Vec<u8>)>,
}

/// Column positions in a row.
struct Columns {
    count: usize,
    status: usize,
    lambda_min: usize,
    /// The `[select]` objective's score column.
    weighted: usize,
}

impl Columns {
    fn of(scenario: &Scenario) -> Columns {
        let cols = header(scenario);
        let at = |name: &str| {
            cols.iter()
                .position(|c| c == name)
                .expect("every sweep header has this column")
        };
        Columns {
            count: cols.len(),
            status: at("status"),
            lambda_min: at("lambda_min"),
            weighted: at(scenario.rank_column()),
        }
    }
}

/// Parses a non-negative decimal integer (no sign, no spaces).
pub(crate) fn parse_index(field: &[u8]) -> Option<u64> {
    if field.is_empty() || field.len() > 20 {
        return None;
    }
    let mut v: u64 = 0;
    for &b in field {
        if !b.is_ascii_digit() {
            return None;
        }
        v = v.checked_mul(10)?.checked_add(u64::from(b - b'0'))?;
    }
    Some(v)
}

fn parse_float(field: &[u8]) -> Option<f64> {
    std::str::from_utf8(field).ok()?.parse().ok()
}

/// The rows of one byte range of a partial.
struct Segment {
    /// Index of its first row (None: no complete row).
    first: Option<u64>,
    rows: u64,
    /// Bytes of its complete rows.
    bytes: u64,
    counts: [u64; Status::ALL.len()],
    best: TopK,
    ends: Vec<(u64, Vec<u8>)>,
}

/// A row error with its line number counted from the segment's start (1 = its first row);
/// made absolute once the rows before the segment are known.
type RowError = (u64, Box<dyn FnOnce(u64) -> ResumeError + Send>);

/// Scans the complete rows readable from `reader` (a torn last line is left out). The first
/// row's index is `expected` when given (else any index: the segment's start, checked by
/// the caller); every following row must carry the next index.
fn scan_rows(
    reader: &mut dyn BufRead,
    cols: &Columns,
    expected: Option<u64>,
    shard: &Range<u64>,
    top: usize,
) -> Result<Segment, RowError> {
    let mut seg = Segment {
        first: None,
        rows: 0,
        bytes: 0,
        counts: [0; Status::ALL.len()],
        best: TopK::new(top),
        ends: Vec::new(),
    };
    let mut line: Vec<u8> = Vec::with_capacity(4096);
    let mut last: Option<(u64, Vec<u8>)> = None;
    let (first_of_shard, end) = (shard.start, shard.end);
    loop {
        line.clear();
        let n = match reader.read_until(b'\n', &mut line) {
            Ok(n) => n,
            Err(e) => return Err((seg.rows + 1, Box::new(move |_| ResumeError::Read(e)))),
        };
        if n == 0 || line.last() != Some(&b'\n') {
            break; // the end, or a torn last line: dropped
        }
        let local = seg.rows + 1;
        let row = &line[..line.len() - 1];
        let mut fields = row.split(|&b| b == b',');
        let first = fields.next().unwrap_or_default();
        let want = seg.first.map(|f| f + seg.rows).or(expected);
        let Some(index) = parse_index(first) else {
            let found = String::from_utf8_lossy(first).into_owned();
            return Err((
                local,
                Box::new(move |line| ResumeError::UnexpectedIndex {
                    line,
                    found,
                    expected: want.unwrap_or(first_of_shard),
                    first: first_of_shard,
                }),
            ));
        };
        if index >= end {
            return Err((
                local,
                Box::new(move |line| ResumeError::PastEnd { line, index, end }),
            ));
        }
        if let Some(want) = want.filter(|&w| w != index) {
            return Err((
                local,
                Box::new(move |line| ResumeError::UnexpectedIndex {
                    line,
                    found: index.to_string(),
                    expected: want,
                    first: first_of_shard,
                }),
            ));
        }
        // One pass over the fields: the three that matter, and how many there are.
        let mut status_field: &[u8] = &[];
        let mut lmin_field: &[u8] = &[];
        let mut weighted_field: &[u8] = &[];
        let mut n_fields = 1;
        for f in fields {
            if n_fields == cols.status {
                status_field = f;
            } else if n_fields == cols.lambda_min {
                lmin_field = f;
            } else if n_fields == cols.weighted {
                weighted_field = f;
            }
            n_fields += 1;
        }
        if n_fields != cols.count {
            let what = format!("{n_fields} fields where the header has {}", cols.count);
            return Err((
                local,
                Box::new(move |line| ResumeError::Malformed { line, what }),
            ));
        }
        let Some(status) = Status::ALL
            .iter()
            .copied()
            .find(|s| s.as_str().as_bytes() == status_field)
        else {
            let what = format!("unknown status `{}`", String::from_utf8_lossy(status_field));
            return Err((
                local,
                Box::new(move |line| ResumeError::Malformed { line, what }),
            ));
        };
        seg.counts[status.index()] += 1;
        if top > 0 && status == Status::Ok {
            // The sweep ranks a point with a finite score (weighted λ_min or modal λ_min, the
            // `[select]` objective's column) and a λ_min (CSV: empty
            // field when undefined).
            if let (Some(score), Some(lambda_min)) =
                (parse_float(weighted_field), parse_float(lmin_field))
            {
                if score.is_finite() && seg.best.admits(score, index) {
                    seg.best.push(Ranked {
                        index,
                        score,
                        lambda_min,
                        row: line.clone(),
                    });
                }
            }
        }
        if seg.first.is_none() {
            seg.first = Some(index);
            seg.ends.push((index, line.clone()));
        } else {
            match &mut last {
                Some((i, bytes)) => {
                    *i = index;
                    bytes.clear();
                    bytes.extend_from_slice(&line);
                }
                None => last = Some((index, line.clone())),
            }
        }
        seg.rows += 1;
        seg.bytes += line.len() as u64;
    }
    seg.ends.extend(last);
    Ok(seg)
}

/// Reads a file from `pos` to `end` through positioned reads (several readers share it).
struct At<'a> {
    file: &'a std::fs::File,
    pos: u64,
    end: u64,
}

impl std::io::Read for At<'_> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        use std::os::unix::fs::FileExt;
        let want = buf.len().min((self.end - self.pos) as usize);
        if want == 0 {
            return Ok(0);
        }
        let n = self.file.read_at(&mut buf[..want], self.pos)?;
        self.pos += n as u64;
        Ok(n)
    }
}

/// The offset just after the first newline at or after `from` (or `end`).
fn next_line_start(file: &std::fs::File, from: u64, end: u64) -> std::io::Result<u64> {
    use std::io::Read;
    let mut r = At {
        file,
        pos: from,
        end,
    };
    let mut buf = [0u8; 8192];
    let mut at = from;
    loop {
        let n = r.read(&mut buf)?;
        if n == 0 {
            return Ok(end);
        }
        if let Some(i) = buf[..n].iter().position(|&b| b == b'\n') {
            return Ok(at + i as u64 + 1);
        }
        at += n as u64;
    }
}

/// Scans the partial `file` of the sweep of `scenario` over the index range `shard` with a
/// best list of `top` points, cut into `pieces` byte ranges at line starts that are scanned in
/// parallel (on the current rayon pool) and joined in order: the result is the one a single
/// pass gives.
pub fn scan_partial(
    file: &std::fs::File,
    scenario: &Scenario,
    shard: Range<u64>,
    top: usize,
    pieces: usize,
) -> Result<Kept, ResumeError> {
    use rayon::prelude::*;
    use std::io::BufReader;
    let expected_header = header_line(scenario, false);
    let cols = Columns::of(scenario);
    let len = file.metadata().map_err(ResumeError::Read)?.len();
    let mut kept = Kept {
        rows: 0,
        bytes: 0,
        summary: SweepSummary {
            points: 0,
            counts: [0; Status::ALL.len()],
            best: Vec::new(),
        },
        ends: Vec::new(),
    };

    let mut line = Vec::new();
    BufReader::new(At {
        file,
        pos: 0,
        end: len,
    })
    .read_until(b'\n', &mut line)
    .map_err(ResumeError::Read)?;
    if line != expected_header {
        if line.last() != Some(&b'\n') && expected_header.starts_with(&line) {
            // Killed while writing the header: nothing to keep.
            return Ok(kept);
        }
        return Err(header_mismatch(&line, &expected_header));
    }
    let body = line.len() as u64;
    kept.bytes = body;

    // Cut points at line starts; a piece below a few MiB is not worth a thread.
    let pieces = (pieces as u64).clamp(1, ((len - body) >> 22).max(1));
    let mut cuts = vec![body];
    for k in 1..pieces {
        let at = body + (len - body) * k / pieces;
        let start = next_line_start(file, at.max(*cuts.last().expect("non-empty")), len)
            .map_err(ResumeError::Read)?;
        cuts.push(start);
    }
    cuts.push(len);
    cuts.dedup();
    let segments: Vec<Result<Segment, RowError>> = cuts
        .par_windows(2)
        .enumerate()
        .map(|(k, w)| {
            let mut r = BufReader::with_capacity(
                1 << 20,
                At {
                    file,
                    pos: w[0],
                    end: w[1],
                },
            );
            scan_rows(&mut r, &cols, (k == 0).then_some(shard.start), &shard, top)
        })
        .collect();

    let mut best = TopK::new(top);
    let mut last_end: Option<(u64, Vec<u8>)> = None;
    let n_segments = segments.len();
    for (k, seg) in segments.into_iter().enumerate() {
        let seg = seg.map_err(|(local, err)| err(1 + kept.rows + local))?;
        let Some(first) = seg.first else { continue };
        let expected = shard.start + kept.rows;
        if first != expected {
            return Err(ResumeError::UnexpectedIndex {
                line: 2 + kept.rows,
                found: first.to_string(),
                expected,
                first: shard.start,
            });
        }
        if k + 1 < n_segments && seg.bytes != cuts[k + 1] - cuts[k] {
            // Only the last piece may end in a torn line.
            return Err(ResumeError::Malformed {
                line: 2 + kept.rows + seg.rows,
                what: "a line without newline inside the file".to_owned(),
            });
        }
        if kept.ends.is_empty() {
            kept.ends.push(seg.ends[0].clone());
        }
        last_end = seg.ends.last().cloned();
        kept.rows += seg.rows;
        kept.bytes += seg.bytes;
        for (total, n) in kept.summary.counts.iter_mut().zip(seg.counts) {
            *total += n;
        }
        best.merge(seg.best);
    }
    if kept.rows > 1 {
        kept.ends.extend(last_end);
    }
    kept.summary.points = kept.rows;
    kept.summary.best = best.into_sorted();
    Ok(kept)
}

/// Re-evaluates the given rows and checks that the scenario writes exactly these bytes.
pub fn rows_match_scenario(
    scenario: &Scenario,
    rows: &[(u64, Vec<u8>)],
) -> Result<(), ResumeError> {
    let mut ev = PointEvaluator::new(scenario);
    let mut buf = Vec::new();
    for (index, bytes) in rows {
        if *index >= scenario.len() {
            return Err(ResumeError::ForeignRow { index: *index });
        }
        ev.evaluate(*index);
        buf.clear();
        write_row(
            &mut buf,
            scenario,
            *index,
            ev.vars(),
            ev.analysis(),
            ev.detail(),
        );
        if buf != *bytes {
            return Err(ResumeError::ForeignRow { index: *index });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::{describe_value, parse_index};

    #[test]
    fn a_long_metadata_text_is_shown_by_its_first_differing_line() {
        let d = |f: &str, e: &str| describe_value(Some(f), Some(e));
        let a = "name = \"a\"\n[sweep]\nx = 1\n";
        assert_eq!(
            d(a, "name = \"a\"\n[sweep]\nx = 2\n"),
            "differs from this run's at line 3: `x = 1` where this run has `x = 2`"
        );
        assert_eq!(
            d(a, &format!("{a}# edited\n")),
            "differs from this run's at line 4: the text's end where this run has `# edited`"
        );
        for other in [a.replace('\n', "\r\n"), a.trim_end().to_owned()] {
            assert!(d(a, &other).contains("only in its line ends"), "{other:?}");
        }
        assert_eq!(
            describe_value(None, Some("0/4")),
            "is missing where this run writes `0/4`"
        );
        assert_eq!(
            describe_value(Some("1/2"), None),
            "is `1/2` where this run writes none"
        );
    }

    #[test]
    fn indices_parse_strictly() {
        assert_eq!(parse_index(b"0"), Some(0));
        assert_eq!(parse_index(b"18446744073709551615"), Some(u64::MAX));
        assert_eq!(parse_index(b"18446744073709551616"), None);
        for bad in [&b""[..], b"-1", b"1.0", b" 1", b"x"] {
            assert_eq!(parse_index(bad), None);
        }
    }
}
