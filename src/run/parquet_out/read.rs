//! Reading the sweep's Parquet files back: the footer scan from the end of a partial (the
//! last footer that decodes and whose chunks all lie before it), the metadata and columns of a
//! file, its rows, and the copy of encoded row groups that `merge` is built on.

use super::*;

/// Scans back from the end of `file` for the last footer that decodes and whose column chunks
/// all lie in `[4, footer start)`; returns it with the byte offset just after its `PAR1`.
/// `None` when there is none (not a Parquet file, or cut before its first footer).
pub fn find_last_footer(file: &mut File) -> io::Result<Option<(ParquetMetaData, u64)>> {
    let len = file.metadata()?.len();
    let mut magic = [0u8; 4];
    file.seek(SeekFrom::Start(0))?;
    if len < 12 || file.read_exact(&mut magic).is_err() || &magic != b"PAR1" {
        return Ok(None);
    }
    const WINDOW: u64 = 8 << 20;
    let mut hi = len; // candidates end at or before `hi`
    let mut buf = Vec::new();
    while hi >= 12 {
        let lo = hi.saturating_sub(WINDOW).max(4);
        buf.resize((hi - lo) as usize, 0);
        file.seek(SeekFrom::Start(lo))?;
        file.read_exact(&mut buf)?;
        // Every `PAR1` in [lo, hi), last first.
        let mut end = buf.len();
        while end >= 4 {
            let Some(p) = buf[..end].windows(4).rposition(|w| w == b"PAR1") else {
                break;
            };
            let e = lo + p as u64 + 4;
            if let Some(md) = footer_ending_at(file, e)? {
                return Ok(Some((md, e)));
            }
            end = p + 3; // look before this one (overlaps allowed)
        }
        if lo == 4 {
            break;
        }
        hi = lo + 3;
    }
    Ok(None)
}

/// The footer whose `PAR1` ends at byte `e`, if one does and its chunks lie before it.
pub(super) fn footer_ending_at(file: &mut File, e: u64) -> io::Result<Option<ParquetMetaData>> {
    if e < 12 {
        return Ok(None);
    }
    let mut len4 = [0u8; 4];
    file.seek(SeekFrom::Start(e - 8))?;
    file.read_exact(&mut len4)?;
    let flen = u64::from(u32::from_le_bytes(len4));
    if flen == 0 || flen + 12 > e {
        return Ok(None);
    }
    let start = e - 8 - flen;
    let mut bytes = vec![0u8; flen as usize];
    file.seek(SeekFrom::Start(start))?;
    file.read_exact(&mut bytes)?;
    let Ok(md) = ParquetMetaDataReader::decode_metadata(&bytes) else {
        return Ok(None);
    };
    let inside = md.row_groups().iter().all(|g| {
        g.columns().iter().all(|c| {
            let (s, l) = c.byte_range();
            s >= 4 && s.checked_add(l).is_some_and(|end| end <= start)
        })
    });
    Ok(inside.then_some(md))
}

/// The value of `key` in a file's key-value metadata.
pub fn metadata_value<'a>(md: &'a ParquetMetaData, key: &str) -> Option<&'a str> {
    md.file_metadata()
        .key_value_metadata()?
        .iter()
        .find(|kv| kv.key == key)?
        .value
        .as_deref()
}

/// The columns (name, type) a file's schema describes, in order; `None` for a column of a
/// type that no graspopt table has.
pub fn file_columns(md: &ParquetMetaData) -> Vec<(String, Option<ColumnType>)> {
    use parquet::basic::{ConvertedType, LogicalType};
    md.file_metadata()
        .schema_descr()
        .columns()
        .iter()
        .map(|c| {
            let t = match c.physical_type() {
                PhysicalType::INT64 => Some(ColumnType::Int64),
                PhysicalType::DOUBLE => Some(ColumnType::Double),
                PhysicalType::BOOLEAN => Some(ColumnType::Boolean),
                PhysicalType::BYTE_ARRAY
                    if matches!(c.logical_type_ref(), Some(LogicalType::String))
                        || c.converted_type() == ConvertedType::UTF8 =>
                {
                    Some(ColumnType::Utf8)
                }
                _ => None,
            };
            (c.name().to_owned(), t)
        })
        .collect()
}

/// The first column (0-based) in which a file's columns differ from the scenario's, with
/// what each has there (`name (type)`, or `None` past the last).
pub fn first_column_difference(
    md: &ParquetMetaData,
    scenario: &Scenario,
) -> Option<(usize, Option<String>, Option<String>)> {
    let found: Vec<String> = file_columns(md)
        .into_iter()
        .map(|(n, t)| match t {
            Some(t) => format!("{n} ({t:?})"),
            None => format!("{n} (another type)"),
        })
        .collect();
    let expected: Vec<String> = columns(scenario)
        .into_iter()
        .map(|(n, t)| format!("{n} ({t:?})"))
        .collect();
    (0..found.len().max(expected.len()))
        .find(|&k| found.get(k) != expected.get(k))
        .map(|k| (k, found.get(k).cloned(), expected.get(k).cloned()))
}

/// A reader of `file` described by `md` (a footer found anywhere in the file, such as the
/// last complete one of a partial), not by the file's tail.
pub(super) fn reader_with(
    file: &File,
    md: &ParquetMetaData,
) -> PqResult<ParquetRecordBatchReaderBuilder<File>> {
    let meta = ArrowReaderMetadata::try_new(Arc::new(md.clone()), ArrowReaderOptions::new())?;
    Ok(ParquetRecordBatchReaderBuilder::new_with_metadata(
        file.try_clone()?,
        meta,
    ))
}

/// Reads rows `[start, start + len)` of a Parquet file described by `md` as batches (all
/// columns).
pub fn read_rows(
    file: &File,
    md: &ParquetMetaData,
    start: u64,
    len: u64,
) -> PqResult<Vec<RecordBatch>> {
    let builder = reader_with(file, md)?;
    let total = builder.metadata().file_metadata().num_rows().max(0) as u64;
    let start = start.min(total);
    let len = len.min(total - start);
    let selection = RowSelection::from(vec![
        RowSelector::skip(start as usize),
        RowSelector::select(len as usize),
        RowSelector::skip((total - start - len) as usize),
    ]);
    builder
        .with_row_selection(selection)
        .build()?
        .map(|b| b.map_err(ParquetError::from))
        .collect()
}

/// Reads a whole Parquet file as batches (tests and checks; a sweep table of 10⁶ rows takes
/// a few hundred MB).
pub fn read_all(file: &File) -> PqResult<Vec<RecordBatch>> {
    ParquetRecordBatchReaderBuilder::try_new(file.try_clone()?)?
        .build()?
        .map(|b| b.map_err(ParquetError::from))
        .collect()
}

/// The `index` column (the first) of row group `group`, decoded alone.
pub fn read_index_column(file: &File, group: usize) -> PqResult<Vec<i64>> {
    let builder = ParquetRecordBatchReaderBuilder::try_new(file.try_clone()?)?;
    let mask = ProjectionMask::roots(builder.parquet_schema(), [0]);
    let reader = builder
        .with_projection(mask)
        .with_row_groups(vec![group])
        .with_batch_size(1 << 16)
        .build()?;
    let mut out = Vec::new();
    for b in reader {
        let b = b?;
        let col = b
            .column(0)
            .as_any()
            .downcast_ref::<Int64Array>()
            .ok_or_else(|| ParquetError::General("the first column is not INT64".into()))?;
        if col.null_count() > 0 {
            return Err(ParquetError::General("the index column has nulls".into()));
        }
        out.extend_from_slice(col.values());
    }
    Ok(out)
}

/// Writes a file that holds the row groups of `parts` (opened Parquet files of one schema,
/// with their metadata) in the given order, by copying their column chunks; `kv` is the
/// output's key-value metadata (with `ARROW:schema`: the first part's Arrow schema, with `kv` as
/// its metadata). Returns the
/// rows written.
pub fn copy_row_groups<W: Write + Send>(
    out: W,
    parts: &[(&File, &ParquetMetaData)],
    kv: Vec<(String, String)>,
) -> PqResult<u64> {
    let Some((_, first)) = parts.first() else {
        return Err(ParquetError::General("no parts".into()));
    };
    let descr = first.file_metadata().schema_descr_ptr();
    // The parts' Arrow schema, with the output's metadata (a part's holds its shard).
    let schema = parquet::arrow::parquet_to_arrow_schema(
        &descr,
        first.file_metadata().key_value_metadata(),
    )?;
    let kvs = with_arrow_schema(&schema, kv);
    let props = WriterProperties::builder()
        .set_statistics_enabled(EnabledStatistics::Chunk)
        .set_offset_index_disabled(true)
        .set_key_value_metadata(Some(kvs))
        .set_created_by(created_by())
        .build();
    let mut w = SerializedFileWriter::new(out, descr.root_schema_ptr(), Arc::new(props))?;
    let mut rows = 0u64;
    for (file, md) in parts {
        for g in md.row_groups() {
            let mut rg = w.next_row_group()?;
            for c in g.columns() {
                let close = ColumnCloseResult {
                    bytes_written: c.compressed_size().max(0) as u64,
                    rows_written: g.num_rows().max(0) as u64,
                    metadata: c.clone(),
                    bloom_filter: None,
                    column_index: None,
                    offset_index: None,
                };
                rg.append_column(*file, close)?;
            }
            rg.close()?;
            rows += g.num_rows().max(0) as u64;
        }
    }
    w.close()?;
    Ok(rows)
}
