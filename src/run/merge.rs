//! `graspopt merge`: joining the CSVs of the shards of one sweep into the file one run over
//! the whole grid writes.
//!
//! The parts may be given in any order: each part's header and first index are read first,
//! the parts are ordered by that index, then their rows are streamed to the sink one line at
//! a time (memory stays flat whatever their size). Every row's index is checked on the way:
//! the indices must run 0, 1, 2, … without a gap or an overlap, the headers must be equal, and
//! no part may end in a torn line (a shard that was killed), and each row must have the
//! header's number of fields and a known `status`, as `sweep --resume` checks the rows it
//! keeps (a hand-edited or damaged part was copied into the table). A part with a header only
//! (an empty shard) is allowed.
//!
//! "Complete" is known from the indices alone (they start at 0 and are contiguous); with the
//! scenario given ([`Expected`]) the header must also be that scenario's and the rows must
//! end at its grid length. No units: rows are copied byte for byte.

use crate::model::status::Status;
use crate::run::resume::parse_index;
use std::io::{BufRead, Write};
use std::ops::Range;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Why the parts do not make one sweep.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum MergeError {
    /// Reading a part failed.
    #[error("{}: reading it failed", part.display())]
    Read {
        /// The part.
        part: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// Writing the merged rows failed.
    #[error("writing the merged rows failed")]
    Write(#[source] std::io::Error),
    /// A part has no complete header line.
    #[error("{}: no header line: not a sweep CSV", part.display())]
    NoHeader {
        /// The part.
        part: PathBuf,
    },
    /// Two headers differ.
    #[error("{}: its header differs from {}", part.display(), other)]
    HeaderMismatch {
        /// The part.
        part: PathBuf,
        /// What it was compared with (another part, or the scenario).
        other: String,
    },
    /// A part ends in a line without newline: the shard did not finish.
    #[error("{}: line {line} is torn (no newline): that shard did not finish; resume it with `sweep --resume`", part.display())]
    TornLine {
        /// The part.
        part: PathBuf,
        /// 1-based line number.
        line: u64,
    },
    /// A row whose first field is not an index.
    #[error("{}: line {line}: `{found}` is not a grid index", part.display())]
    BadIndex {
        /// The part.
        part: PathBuf,
        /// 1-based line number.
        line: u64,
        /// The field.
        found: String,
    },
    /// A row that is not one of a sweep's: its fields do not match the header, or its status is
    /// not one.
    #[error("{}: line {line}: {what}", part.display())]
    Malformed {
        /// The part.
        part: PathBuf,
        /// 1-based line number.
        line: u64,
        /// What is wrong.
        what: String,
    },
    /// Indices are missing.
    #[error("gap: indices {}..={} are missing{}", missing.start, missing.end - 1, before.as_ref().map_or_else(|| " at the end".to_owned(), |p| format!(" before {}", p.display())))]
    Gap {
        /// The missing indices.
        missing: Range<u64>,
        /// The part that starts after the gap (None: the gap is at the end).
        before: Option<PathBuf>,
    },
    /// An index is present twice.
    #[error("overlap: index {index} of {} was already written (by {})", part.display(), previous.display())]
    Overlap {
        /// The first index that repeats.
        index: u64,
        /// The part where it repeats.
        part: PathBuf,
        /// The part that held it before.
        previous: PathBuf,
    },
    /// More rows than the scenario's grid.
    #[error("{}: index {index} is past the grid's end ({len} points)", part.display())]
    PastEnd {
        /// The part.
        part: PathBuf,
        /// The index.
        index: u64,
        /// The grid length.
        len: u64,
    },
    /// A Parquet part that cannot be read as one (not Parquet, or damaged).
    #[error("{}: not a readable Parquet file", part.display())]
    Parquet {
        /// The part.
        part: PathBuf,
        /// The cause.
        #[source]
        source: parquet::errors::ParquetError,
    },
    /// A Parquet part whose key-value metadata differs from another part's or lacks a key.
    #[error("{}: its metadata `{key}` {}", part.display(), match other { Some(o) => format!("differs from that of {o}"), None => "is missing: not written by a graspopt sweep".to_owned() })]
    Metadata {
        /// The part.
        part: PathBuf,
        /// The key.
        key: String,
        /// The part it was compared with (`None`: the key is missing).
        other: Option<String>,
    },
    /// The scenario text in a Parquet part's metadata is not a valid scenario.
    #[error("{}: the scenario in its metadata (`graspopt.scenario`) is invalid: {message}", part.display())]
    ScenarioText {
        /// The part.
        part: PathBuf,
        /// Why.
        message: String,
    },
    /// A Parquet part whose `index` column is not a contiguous run of indices.
    #[error("{}: row {row}: index {found} where {expected} was expected (the rows of a part are contiguous)", part.display())]
    NotContiguous {
        /// The part.
        part: PathBuf,
        /// 0-based row in the part.
        row: u64,
        /// The index found.
        found: i64,
        /// The index expected.
        expected: u64,
    },
}

/// What the merged file must be, when the scenario is known.
#[derive(Clone, Debug)]
pub struct Expected {
    /// The scenario's header line (with newline).
    pub header: Vec<u8>,
    /// The grid length.
    pub len: u64,
}

/// What was merged.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MergeSummary {
    /// Rows written.
    pub rows: u64,
    /// Parts read (empty ones included).
    pub parts: usize,
}

fn read_line(r: &mut dyn BufRead, buf: &mut Vec<u8>, part: &Path) -> Result<usize, MergeError> {
    buf.clear();
    r.read_until(b'\n', buf).map_err(|source| MergeError::Read {
        part: part.to_path_buf(),
        source,
    })
}

fn row_index(line: &[u8], part: &Path, line_no: u64) -> Result<u64, MergeError> {
    if line.last() != Some(&b'\n') {
        return Err(MergeError::TornLine {
            part: part.to_path_buf(),
            line: line_no,
        });
    }
    let field = line[..line.len() - 1]
        .split(|&b| b == b',')
        .next()
        .unwrap_or_default();
    parse_index(field).ok_or_else(|| MergeError::BadIndex {
        part: part.to_path_buf(),
        line: line_no,
        found: String::from_utf8_lossy(field).into_owned(),
    })
}

/// The shape of a sweep's row, from its header: the number of fields and the `status` column.
struct RowShape {
    fields: usize,
    status: Option<usize>,
}

impl RowShape {
    /// Whether `line` (with its newline) has the header's number of fields and a known status,
    /// as `sweep --resume` checks the rows it keeps (the fields of a row are never quoted).
    fn check(&self, line: &[u8], part: &Path, line_no: u64) -> Result<(), MergeError> {
        let row = &line[..line.len() - 1];
        let malformed = |what: String| MergeError::Malformed {
            part: part.to_path_buf(),
            line: line_no,
            what,
        };
        // The commas counted 64 bytes at a time in u8 lanes (vectorised; a byte-by-byte filter,
        // or memchr's search stopping at each of the 45 commas of a row, made the merge of 10⁶
        // rows several times as costly in CPU), then the status field, early in the row.
        let n = 1 + row
            .chunks(64)
            .map(|c| usize::from(c.iter().map(|&b| u8::from(b == b',')).sum::<u8>()))
            .sum::<usize>();
        let status = self.status.and_then(|at| row.split(|&b| b == b',').nth(at));
        if n != self.fields {
            return Err(malformed(format!(
                "{n} fields where the header has {}",
                self.fields
            )));
        }
        if let Some(field) = status {
            if !Status::ALL.iter().any(|s| s.as_str().as_bytes() == field) {
                return Err(malformed(format!(
                    "unknown status `{}`",
                    String::from_utf8_lossy(field)
                )));
            }
        }
        Ok(())
    }
}

/// Merges the parts at `paths` (opened with `open`, each read twice: once for its head, once
/// to stream its rows) into `out`: the header once, then every row in index order.
pub fn merge_parts<R: BufRead>(
    paths: &[PathBuf],
    open: &mut dyn FnMut(&Path) -> std::io::Result<R>,
    out: &mut dyn Write,
    expected: Option<&Expected>,
) -> Result<MergeSummary, MergeError> {
    let mut opened = |p: &Path| {
        open(p).map_err(|source| MergeError::Read {
            part: p.to_path_buf(),
            source,
        })
    };
    let mut line = Vec::with_capacity(4096);
    // The heads: header and first index of every part.
    let mut header: Option<(Vec<u8>, String)> =
        expected.map(|e| (e.header.clone(), "the scenario's header".to_owned()));
    let mut heads: Vec<(u64, &PathBuf)> = Vec::new();
    for path in paths {
        let mut r = opened(path)?;
        read_line(&mut r, &mut line, path)?;
        if line.last() != Some(&b'\n') {
            return Err(MergeError::NoHeader { part: path.clone() });
        }
        match &header {
            None => header = Some((line.clone(), path.display().to_string())),
            Some((h, other)) if *h != line => {
                return Err(MergeError::HeaderMismatch {
                    part: path.clone(),
                    other: other.clone(),
                })
            }
            Some(_) => {}
        }
        if read_line(&mut r, &mut line, path)? > 0 {
            heads.push((row_index(&line, path, 2)?, path));
        }
    }
    let Some((header, _)) = header else {
        return Ok(MergeSummary { rows: 0, parts: 0 });
    };
    heads.sort_by_key(|h| h.0); // stable: equal first indices keep their order (an overlap)
                                // The header's fields as CSV reads them (a finger name may be quoted), and where `status` is.
    let columns = crate::run::row::header_fields(&header);
    let shape = RowShape {
        fields: columns.len(),
        status: columns.iter().position(|c| c == "status"),
    };

    out.write_all(&header).map_err(MergeError::Write)?;
    let mut next: u64 = 0;
    let mut previous: Option<&PathBuf> = None;
    for &(first, path) in &heads {
        if first > next {
            return Err(MergeError::Gap {
                missing: next..first,
                before: Some(path.clone()),
            });
        }
        if first < next {
            return Err(MergeError::Overlap {
                index: first,
                part: path.clone(),
                previous: previous.expect("a part came before").clone(),
            });
        }
        let mut r = opened(path)?;
        read_line(&mut r, &mut line, path)?; // the header, checked above
        let mut line_no = 1;
        while read_line(&mut r, &mut line, path)? > 0 {
            line_no += 1;
            let index = row_index(&line, path, line_no)?;
            shape.check(&line, path, line_no)?;
            if let Some(e) = expected {
                if index >= e.len {
                    return Err(MergeError::PastEnd {
                        part: path.clone(),
                        index,
                        len: e.len,
                    });
                }
            }
            if index > next {
                return Err(MergeError::Gap {
                    missing: next..index,
                    before: Some(path.clone()),
                });
            }
            if index < next {
                return Err(MergeError::Overlap {
                    index,
                    part: path.clone(),
                    previous: path.clone(),
                });
            }
            out.write_all(&line).map_err(MergeError::Write)?;
            next += 1;
        }
        previous = Some(path);
    }
    if let Some(e) = expected {
        if next < e.len {
            return Err(MergeError::Gap {
                missing: next..e.len,
                before: None,
            });
        }
    }
    Ok(MergeSummary {
        rows: next,
        parts: paths.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;
    use std::io::Cursor;

    fn run(parts: &[(&str, &str)], expected: Option<&Expected>) -> Result<String, MergeError> {
        let files: HashMap<PathBuf, String> = parts
            .iter()
            .map(|(p, t)| (PathBuf::from(p), (*t).to_owned()))
            .collect();
        let paths: Vec<PathBuf> = parts.iter().map(|(p, _)| PathBuf::from(p)).collect();
        let mut out = Vec::new();
        merge_parts(
            &paths,
            &mut |p| Ok(Cursor::new(files[p].clone().into_bytes())),
            &mut out,
            expected,
        )?;
        Ok(String::from_utf8(out).expect("utf-8"))
    }

    #[test]
    fn parts_in_any_order_join_in_index_order() {
        let got = run(
            &[
                ("b", "i,x\n2,c\n3,d\n"),
                ("e", "i,x\n"),
                ("a", "i,x\n0,a\n1,b\n"),
            ],
            Some(&Expected {
                header: b"i,x\n".to_vec(),
                len: 4,
            }),
        )
        .expect("merges");
        assert_eq!(got, "i,x\n0,a\n1,b\n2,c\n3,d\n");
    }

    #[test]
    fn gaps_overlaps_and_torn_parts_are_named() {
        let gap = run(&[("a", "i,x\n0,a\n"), ("c", "i,x\n2,c\n")], None).unwrap_err();
        assert!(
            matches!(&gap, MergeError::Gap { missing, .. } if *missing == (1..2)),
            "{gap}"
        );
        assert_eq!(gap.to_string(), "gap: indices 1..=1 are missing before c");
        let start = run(&[("b", "i,x\n1,b\n")], None).unwrap_err();
        assert!(matches!(start, MergeError::Gap { missing, .. } if missing == (0..1)));
        let twice = run(&[("a", "i,x\n0,a\n1,b\n"), ("a2", "i,x\n0,a\n1,b\n")], None).unwrap_err();
        assert!(
            matches!(&twice, MergeError::Overlap { index: 0, .. }),
            "{twice}"
        );
        let torn = run(&[("a", "i,x\n0,a\n1,")], None).unwrap_err();
        assert!(matches!(torn, MergeError::TornLine { line: 3, .. }));
        let header = run(&[("a", "i,x\n0,a\n"), ("b", "i,y\n1,b\n")], None).unwrap_err();
        assert!(matches!(header, MergeError::HeaderMismatch { .. }));
        let short = run(
            &[("a", "i,x\n0,a\n")],
            Some(&Expected {
                header: b"i,x\n".to_vec(),
                len: 3,
            }),
        )
        .unwrap_err();
        assert_eq!(
            short.to_string(),
            "gap: indices 1..=2 are missing at the end"
        );
    }

    #[test]
    fn rows_of_another_shape_or_status_are_named() {
        let head = "index,status,\"f,1_fx\"\n";
        let good = format!("{head}0,ok,1\n1,singular,\n");
        assert_eq!(run(&[("a", &good)], None).expect("merges"), good);
        let short = run(&[("a", &format!("{head}0,ok,1\n1,ok\n"))], None).unwrap_err();
        assert_eq!(
            short.to_string(),
            "a: line 3: 2 fields where the header has 3"
        );
        let status = run(&[("a", &format!("{head}0,okay,1\n"))], None).unwrap_err();
        assert_eq!(status.to_string(), "a: line 2: unknown status `okay`");
    }
}
