//! Resuming a killed sweep: reading back the rows it left in `<output>.partial`.
//!
//! A sweep writes its header, then complete rows in index order, so a killed run leaves a
//! prefix of the uninterrupted file, possibly ending in a torn line. [`scan_partial`] streams
//! that prefix once: it checks the header against the scenario's, checks that the rows carry
//! the contiguous indices from the shard's first index on, counts their statuses and rebuilds
//! the best list from them (every row holds its `status`, `lambda_min` and
//! `weighted_lambda_min` in the shortest round-trip form, so parsing them back gives the very
//! floats the sweep ranked). The caller then re-evaluates the first and last kept rows
//! ([`rows_match_scenario`]) to catch a partial written by a different scenario with the same
//! columns, truncates the torn tail and lets the sweep continue after the kept rows.
//!
//! Rows hold numbers, status and mode names and booleans only (no quoting), so a field is the
//! bytes between two commas. The scanner is hand-written for that reason: a general CSV reader
//! would allocate a record per row and parse every field, which is several times slower on a
//! 10⁷-row partial than this byte scan. No units: the values are copied, not interpreted.

use crate::output::{header, header_line, write_row};
use crate::point::PointEvaluator;
use crate::scenario::Scenario;
use crate::status::Status;
use crate::sweep::{Ranked, SweepSummary, TopK};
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
    /// Its header is not the one this scenario writes.
    #[error("its header differs from the one this scenario writes:\n  partial:  {found}\n  scenario: {expected}")]
    HeaderMismatch {
        /// The partial's first line.
        found: String,
        /// The scenario's header.
        expected: String,
    },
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
            weighted: at("weighted_lambda_min"),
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

/// Streams a partial (`reader` at its start) of the sweep of `scenario` over the index range
/// `shard` with a best list of `top` points.
pub fn scan_partial(
    reader: &mut dyn BufRead,
    scenario: &Scenario,
    shard: Range<u64>,
    top: usize,
) -> Result<Kept, ResumeError> {
    let expected_header = header_line(scenario, false);
    let cols = Columns::of(scenario);
    let mut line: Vec<u8> = Vec::with_capacity(4096);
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

    reader
        .read_until(b'\n', &mut line)
        .map_err(ResumeError::Read)?;
    if line != expected_header {
        if line.last() != Some(&b'\n') && expected_header.starts_with(&line) {
            // Killed while writing the header: nothing to keep.
            return Ok(kept);
        }
        return Err(ResumeError::HeaderMismatch {
            found: String::from_utf8_lossy(line.strip_suffix(b"\n").unwrap_or(&line)).into_owned(),
            expected: String::from_utf8_lossy(
                expected_header
                    .strip_suffix(b"\n")
                    .unwrap_or(&expected_header),
            )
            .into_owned(),
        });
    }
    kept.bytes = line.len() as u64;

    let mut best = TopK::new(top);
    let mut last: Option<(u64, Vec<u8>)> = None;
    let mut line_no: u64 = 1;
    loop {
        line.clear();
        let n = reader
            .read_until(b'\n', &mut line)
            .map_err(ResumeError::Read)?;
        if n == 0 || line.last() != Some(&b'\n') {
            break; // the end, or a torn last line: dropped
        }
        line_no += 1;
        let expected = shard.start + kept.rows;
        let row = &line[..line.len() - 1];
        let mut fields = row.split(|&b| b == b',');
        let first = fields.next().unwrap_or_default();
        let index = parse_index(first).ok_or_else(|| ResumeError::UnexpectedIndex {
            line: line_no,
            found: String::from_utf8_lossy(first).into_owned(),
            expected,
            first: shard.start,
        })?;
        if index >= shard.end {
            return Err(ResumeError::PastEnd {
                line: line_no,
                index,
                end: shard.end,
            });
        }
        if index != expected {
            return Err(ResumeError::UnexpectedIndex {
                line: line_no,
                found: index.to_string(),
                expected,
                first: shard.start,
            });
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
            return Err(ResumeError::Malformed {
                line: line_no,
                what: format!("{n_fields} fields where the header has {}", cols.count),
            });
        }
        let status = Status::ALL
            .iter()
            .copied()
            .find(|s| s.as_str().as_bytes() == status_field)
            .ok_or_else(|| ResumeError::Malformed {
                line: line_no,
                what: format!("unknown status `{}`", String::from_utf8_lossy(status_field)),
            })?;
        kept.summary.counts[status.index()] += 1;
        if top > 0 && status == Status::Ok {
            // The sweep ranks a point with a finite weighted λ_min and a λ_min (CSV: empty
            // field when undefined).
            if let (Some(score), Some(lambda_min)) =
                (parse_float(weighted_field), parse_float(lmin_field))
            {
                if score.is_finite() && best.admits(score, index) {
                    best.push(Ranked {
                        index,
                        score,
                        lambda_min,
                        row: line.clone(),
                    });
                }
            }
        }
        if kept.rows == 0 {
            kept.ends.push((index, line.clone()));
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
        kept.rows += 1;
        kept.bytes += line.len() as u64;
    }
    kept.ends.extend(last);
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
            &ev.vars,
            &ev.analysis,
            ev.has_detail.then_some(&ev.detail),
        );
        if buf != *bytes {
            return Err(ResumeError::ForeignRow { index: *index });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::parse_index;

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
