//! `merge` of Parquet parts: the checks of the CSV merge (columns, version, scenario text,
//! contiguous indices covering the grid), then the parts' row groups copied in index order.

use super::*;

/// The scenario a Parquet merge is given (`merge --scenario FILE`).
#[derive(Clone, Copy, Debug)]
pub struct GivenScenario<'a> {
    /// The scenario.
    pub scenario: &'a Scenario,
    /// Its file's text, which the parts' `graspopt.scenario` must equal.
    pub text: &'a str,
    /// Its file, for messages.
    pub file: &'a Path,
}

/// Joins Parquet parts (any order) into `out` by copying their row groups (see
/// [`copy_row_groups`]), with the checks of the CSV merge: the same columns, version and
/// scenario text in every part, indices contiguous in each part and covering the grid
/// exactly. The grid's length is that of the scenario in the parts' metadata, or of
/// `expected` when given (whose columns the parts must then have, and whose text their
/// `graspopt.scenario`). The output has no `graspopt.shard`.
pub fn merge_parts<W: Write + Send>(
    paths: &[PathBuf],
    out: W,
    expected: Option<GivenScenario<'_>>,
) -> Result<MergeSummary, MergeError> {
    let mut parts: Vec<(PathBuf, File, ParquetMetaData, Range<u64>)> = Vec::new();
    let pq = |part: &Path| {
        let part = part.to_path_buf();
        move |source| MergeError::Parquet { part, source }
    };
    for path in paths {
        let file = File::open(path).map_err(|source| MergeError::Read {
            part: path.clone(),
            source,
        })?;
        let md = ParquetMetaDataReader::new()
            .parse_and_finish(&file)
            .map_err(pq(path))?;
        parts.push((path.clone(), file, md, 0..0));
    }
    let Some((first_path, _, first_md, _)) = parts.first() else {
        return Ok(MergeSummary { rows: 0, parts: 0 });
    };
    let first_name = first_path.display().to_string();
    let mut kv = Vec::new();
    for key in [KEY_VERSION, KEY_SCENARIO] {
        let Some(v) = metadata_value(first_md, key) else {
            return Err(MergeError::Metadata {
                part: first_path.clone(),
                key: key.to_owned(),
                other: None,
            });
        };
        kv.push((key.to_owned(), v.to_owned()));
    }
    if let Some(given) = expected {
        if kv[1].1 != given.text {
            return Err(MergeError::Metadata {
                part: first_path.clone(),
                key: KEY_SCENARIO.to_owned(),
                other: Some(format!("--scenario {}", given.file.display())),
            });
        }
    }
    let embedded = match expected {
        Some(_) => None,
        None => Some(
            Scenario::from_toml(&kv[1].1).map_err(|e| MergeError::ScenarioText {
                part: first_path.clone(),
                message: e.to_string(),
            })?,
        ),
    };
    let scenario = expected
        .map(|g| g.scenario)
        .or(embedded.as_ref())
        .ok_or(MergeError::Write(io::Error::other("no scenario")))?;
    let len = scenario.len();
    for (path, file, md, span) in &mut parts {
        if let Some(_d) = first_column_difference(md, scenario) {
            return Err(MergeError::HeaderMismatch {
                part: path.clone(),
                other: match expected {
                    Some(_) => "the scenario's columns".to_owned(),
                    None => format!("the columns of the scenario in {first_name}"),
                },
            });
        }
        for (key, value) in &kv {
            match metadata_value(md, key) {
                Some(v) if v == value => {}
                found => {
                    return Err(MergeError::Metadata {
                        part: path.clone(),
                        key: key.clone(),
                        other: found.map(|_| first_name.clone()),
                    })
                }
            }
        }
        // The indices: contiguous within the part (the index column alone is decoded).
        let mut next: Option<u64> = None;
        let mut row = 0u64;
        for g in 0..md.num_row_groups() {
            for i in read_index_column(file, g).map_err(pq(path))? {
                let expected_index = next.unwrap_or(i.max(0) as u64);
                if u64::try_from(i).ok() != Some(expected_index) {
                    return Err(MergeError::NotContiguous {
                        part: path.clone(),
                        row,
                        found: i,
                        expected: expected_index,
                    });
                }
                if expected_index >= len {
                    return Err(MergeError::PastEnd {
                        part: path.clone(),
                        index: expected_index,
                        len,
                    });
                }
                next = Some(expected_index + 1);
                row += 1;
            }
        }
        if let Some(end) = next {
            *span = (end - row)..end;
        }
    }
    let mut order: Vec<usize> = (0..parts.len())
        .filter(|&p| !parts[p].3.is_empty())
        .collect();
    order.sort_by_key(|&p| parts[p].3.start); // stable: equal starts keep their order
    let mut next = 0u64;
    let mut previous: Option<usize> = None;
    for &p in &order {
        let span = &parts[p].3;
        if span.start > next {
            return Err(MergeError::Gap {
                missing: next..span.start,
                before: Some(parts[p].0.clone()),
            });
        }
        if span.start < next {
            return Err(MergeError::Overlap {
                index: span.start,
                part: parts[p].0.clone(),
                previous: previous.map_or_else(|| parts[p].0.clone(), |q| parts[q].0.clone()),
            });
        }
        next = span.end;
        previous = Some(p);
    }
    if next < len {
        return Err(MergeError::Gap {
            missing: next..len,
            before: None,
        });
    }
    let sources: Vec<(&File, &ParquetMetaData)> =
        order.iter().map(|&p| (&parts[p].1, &parts[p].2)).collect();
    let rows = copy_row_groups(out, &sources, kv).map_err(|e| MergeError::Write(into_io(e)))?;
    Ok(MergeSummary {
        rows,
        parts: paths.len(),
    })
}
