//! Parquet files of the sweep table: a resumable, append-only writer, the footer scan that
//! `--resume` starts from, and `merge` by copying encoded column chunks.
//!
//! Layout of a partial (and of the finished file):
//!
//! ```text
//! PAR1 | F0 | RG1 | F1 | RG2 | F2 | … | RGn | Fn
//! ```
//!
//! `Fk` is a complete Parquet footer (FileMetaData ‖ u32 length ‖ `PAR1`) that lists the row
//! groups RG1…RGk. `F0` (no row group) carries the schema and the key-value metadata from the
//! start; the caller writes it under a temporary name and renames, so that a partial without
//! a footer never exists. The writer never seeks back: the footers of earlier row groups stay
//! in the file as dead bytes between row groups (readers locate column chunks by their
//! offsets, so the gaps are legal, and pyarrow, polars and pandas read such files). The file
//! only grows, so a killed run leaves a prefix of the final byte stream whose last complete
//! footer describes exactly the finished row groups; [`find_last_footer`] scans back for it.
//!
//! Row groups hold [`ROW_GROUP_ROWS`] rows counted from the shard's first row (the last one
//! fewer). Key-value metadata: `graspopt.version`, `graspopt.scenario` (the scenario file's
//! text), `graspopt.shard` (`K/N`, for a shard), and `ARROW:schema` (so that Arrow readers get
//! back exactly `utf8`, `bool`, `int64` and `double`). Encoding: zstd (a fast level); PLAIN
//! for doubles and the index (dictionaries cost twice the CPU on these high-entropy columns for
//! a 3 % smaller file), dictionary for strings; statistics per column chunk; no page index
//! (footers are then self-contained and position-independent). No units: values are those of
//! [`super::rows`].
//!
//! The writing goes through parquet-rs's Arrow column writers (`ArrowColumnWriter`), and the
//! merge through `SerializedRowGroupWriter::append_column`, which copies a part's column chunk
//! bytes and re-bases their offsets: no page is decoded or encoded again.

use crate::merge::{MergeError, MergeSummary};
use crate::resume::ResumeError;
use crate::rows::{columns, ColumnType};
use crate::scenario::Scenario;
use crate::status::Status;
use crate::sweep::{Ranked, SweepSummary, TopK};
use arrow_array::{Array, Int64Array, RecordBatch};
use arrow_schema::SchemaRef;
use parquet::arrow::arrow_reader::{
    ArrowReaderMetadata, ArrowReaderOptions, ParquetRecordBatchReaderBuilder, RowSelection,
    RowSelector,
};
use parquet::arrow::arrow_writer::{
    compute_leaves, ArrowColumnChunk, ArrowColumnWriter, ArrowRowGroupWriterFactory,
};
use parquet::arrow::{add_encoded_arrow_schema_to_metadata, ArrowSchemaConverter, ProjectionMask};
use parquet::basic::{Compression, Type as PhysicalType, ZstdLevel};
use parquet::column::writer::ColumnCloseResult;
use parquet::errors::{ParquetError, Result as PqResult};
use parquet::file::metadata::{
    FileMetaData, KeyValue, ParquetMetaData, ParquetMetaDataReader, ParquetMetaDataWriter,
    RowGroupMetaData,
};
use parquet::file::properties::{EnabledStatistics, WriterProperties, WriterPropertiesPtr};
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::types::SchemaDescPtr;
use std::fs::File;
use std::io::{self, Read, Seek, SeekFrom, Write};
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Rows per row group (the contract: 2^20, counted from the shard's first row).
pub const ROW_GROUP_ROWS: u64 = 1 << 20;

/// Key of the graspopt version in the key-value metadata.
pub const KEY_VERSION: &str = "graspopt.version";
/// Key of the scenario file's text.
pub const KEY_SCENARIO: &str = "graspopt.scenario";
/// Key of `K/N` of a shard.
pub const KEY_SHARD: &str = "graspopt.shard";

/// The zstd level: a negative (fast) level leaves the literals of the high-entropy doubles
/// uncompressed (no Huffman pass). On `benches/ex1_rolling_1e6.toml` zstd fell from 11 % to
/// 5 % of the sweep's CPU samples against level 1, for a file 10 % larger (0.155 of the CSV
/// instead of 0.141); level 3, zstd's default, costs about twice level 1.
const ZSTD_LEVEL: i32 = -1;

/// The `created_by` of the files.
fn created_by() -> String {
    concat!("graspopt ", env!("CARGO_PKG_VERSION")).to_owned()
}

/// The key-value metadata of a sweep's file: version, scenario text, and `K/N` for a shard
/// (`shard` is None for the whole grid).
pub fn metadata_pairs(scenario_text: &str, shard: Option<String>) -> Vec<(String, String)> {
    let mut kv = vec![
        (KEY_VERSION.to_owned(), env!("CARGO_PKG_VERSION").to_owned()),
        (KEY_SCENARIO.to_owned(), scenario_text.to_owned()),
    ];
    if let Some(s) = shard {
        kv.push((KEY_SHARD.to_owned(), s));
    }
    kv
}

/// The Parquet schema of an Arrow schema.
pub fn parquet_schema(schema: &SchemaRef) -> PqResult<SchemaDescPtr> {
    Ok(Arc::new(ArrowSchemaConverter::new().convert(schema)?))
}

/// The writer properties (see the module header).
fn properties(descr: &SchemaDescPtr) -> PqResult<WriterProperties> {
    let mut b = WriterProperties::builder()
        .set_compression(Compression::ZSTD(ZstdLevel::try_new(ZSTD_LEVEL)?))
        .set_statistics_enabled(EnabledStatistics::Chunk)
        .set_offset_index_disabled(true)
        .set_max_row_group_row_count(Some(ROW_GROUP_ROWS as usize))
        .set_created_by(created_by());
    for col in descr.columns() {
        if matches!(
            col.physical_type(),
            PhysicalType::DOUBLE | PhysicalType::INT64
        ) {
            b = b.set_column_dictionary_enabled(col.path().clone(), false);
        }
    }
    Ok(b.build())
}

/// A `Write` that drops the first `skip` bytes: lets a fresh `SerializedFileWriter` continue
/// at byte `skip` of a kept partial with the right offsets (its magic, and zeros written
/// through it, advance its byte count without touching the file).
struct SkipFile {
    file: File,
    skip: u64,
}

impl Write for SkipFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        if self.skip > 0 {
            let n = self.skip.min(buf.len() as u64) as usize;
            self.skip -= n as u64;
            return Ok(n);
        }
        self.file.write(buf)
    }
    fn flush(&mut self) -> io::Result<()> {
        self.file.flush()
    }
}

/// Streams record batches of one schema into a Parquet file with a footer after every row
/// group (see the module header).
pub struct TableWriter {
    writer: SerializedFileWriter<SkipFile>,
    factory: ArrowRowGroupWriterFactory,
    schema: SchemaRef,
    descr: SchemaDescPtr,
    kv: Vec<KeyValue>,
    /// Row groups kept from a resumed partial.
    kept: Vec<RowGroupMetaData>,
    /// The column writers of the row group being written.
    columns: Option<Vec<ArrowColumnWriter>>,
    rows_in_group: u64,
    footer: Vec<u8>,
}

impl TableWriter {
    /// A writer that appends to `file`, whose first `skip` bytes (a kept partial's, ending in
    /// its last footer, which lists `kept`) are already there; `skip` = 0 for a new file.
    fn with_file(
        file: File,
        skip: u64,
        schema: SchemaRef,
        kv: Vec<(String, String)>,
        kept: Vec<RowGroupMetaData>,
    ) -> PqResult<Self> {
        let descr = parquet_schema(&schema)?;
        let props: WriterPropertiesPtr = Arc::new(properties(&descr)?);
        let mut writer =
            SerializedFileWriter::new(SkipFile { file, skip }, descr.root_schema_ptr(), props)?;
        if skip > 4 {
            // Advance the byte count to the end of the kept bytes (the magic was the first 4).
            let zeros = vec![0u8; 1 << 16];
            let mut left = skip - 4;
            while left > 0 {
                let n = left.min(zeros.len() as u64) as usize;
                writer.write_all(&zeros[..n])?;
                left -= n as u64;
            }
        }
        let factory = ArrowRowGroupWriterFactory::try_new(&writer, schema.clone())?;
        let mut tmp = WriterProperties::builder()
            .set_key_value_metadata(Some(
                kv.into_iter().map(|(k, v)| KeyValue::new(k, v)).collect(),
            ))
            .build();
        add_encoded_arrow_schema_to_metadata(&schema, &mut tmp);
        let kv = tmp.key_value_metadata().cloned().unwrap_or_default();
        Ok(TableWriter {
            writer,
            factory,
            schema,
            descr,
            kv,
            kept,
            columns: None,
            rows_in_group: 0,
            footer: Vec::new(),
        })
    }

    /// Starts a new file in `file` (empty, open for writing): the magic and the footer F0.
    pub fn create(file: File, schema: SchemaRef, kv: Vec<(String, String)>) -> PqResult<Self> {
        let mut w = Self::with_file(file, 0, schema, kv, Vec::new())?;
        w.write_footer()?;
        Ok(w)
    }

    /// Continues a partial that [`find_last_footer`] found valid up to byte `end` (its
    /// `kept` footer): the file is cut there and the next row group follows.
    pub fn resume(
        mut file: File,
        end: u64,
        kept: &ParquetMetaData,
        schema: SchemaRef,
        kv: Vec<(String, String)>,
    ) -> PqResult<Self> {
        file.set_len(end)?;
        file.seek(SeekFrom::Start(end))?;
        Self::with_file(file, end, schema, kv, kept.row_groups().to_vec())
    }

    /// Appends the rows of `batch`, closing a row group (and writing a footer) every
    /// [`ROW_GROUP_ROWS`] rows.
    pub fn write(&mut self, batch: &RecordBatch) -> PqResult<()> {
        let n = batch.num_rows() as u64;
        let mut off = 0;
        while off < n {
            let take = (ROW_GROUP_ROWS - self.rows_in_group).min(n - off);
            self.encode(&batch.slice(off as usize, take as usize))?;
            self.rows_in_group += take;
            off += take;
            if self.rows_in_group == ROW_GROUP_ROWS {
                self.flush_group()?;
            }
        }
        Ok(())
    }

    fn encode(&mut self, batch: &RecordBatch) -> PqResult<()> {
        if self.columns.is_none() {
            let index = self.kept.len() + self.writer.flushed_row_groups().len();
            self.columns = Some(self.factory.create_column_writers(index)?);
        }
        let Some(writers) = self.columns.as_mut() else {
            return Ok(());
        };
        for (w, (field, col)) in writers
            .iter_mut()
            .zip(self.schema.fields().iter().zip(batch.columns()))
        {
            // One leaf per column: the schema is flat.
            for leaf in compute_leaves(field, col)? {
                w.write(&leaf)?;
            }
        }
        Ok(())
    }

    fn flush_group(&mut self) -> PqResult<()> {
        let Some(writers) = self.columns.take() else {
            return Ok(());
        };
        let chunks: Vec<ArrowColumnChunk> = writers
            .into_iter()
            .map(ArrowColumnWriter::close)
            .collect::<PqResult<_>>()?;
        let mut rg = self.writer.next_row_group()?;
        for c in chunks {
            c.append_to_row_group(&mut rg)?;
        }
        rg.close()?;
        self.rows_in_group = 0;
        self.write_footer()
    }

    /// The metadata of everything finished so far.
    fn metadata(&self) -> PqResult<ParquetMetaData> {
        let groups: Vec<RowGroupMetaData> = self
            .kept
            .iter()
            .chain(self.writer.flushed_row_groups())
            .cloned()
            .enumerate()
            .map(|(i, g)| {
                g.into_builder()
                    .set_ordinal(i32::try_from(i).unwrap_or(i32::MAX))
                    .build()
            })
            .collect::<PqResult<_>>()?;
        let rows = groups.iter().map(RowGroupMetaData::num_rows).sum();
        let fm = FileMetaData::new(
            1,
            rows,
            Some(created_by()),
            Some(self.kv.clone()),
            self.descr.clone(),
            None,
        );
        Ok(ParquetMetaData::new(fm, groups))
    }

    fn write_footer(&mut self) -> PqResult<()> {
        let md = self.metadata()?;
        self.footer.clear();
        ParquetMetaDataWriter::new(&mut self.footer, &md).finish()?;
        // Through the writer, so that its byte count (the next chunks' offsets) stays right.
        self.writer.write_all(&self.footer)?;
        self.writer.flush()?;
        Ok(())
    }

    /// Closes the last (short) row group and writes the final footer; returns the rows.
    pub fn finish(mut self) -> PqResult<u64> {
        if self.rows_in_group > 0 {
            self.flush_group()?;
        }
        self.writer.flush()?;
        Ok(self
            .kept
            .iter()
            .chain(self.writer.flushed_row_groups())
            .map(|g| g.num_rows() as u64)
            .sum())
    }
}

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
fn footer_ending_at(file: &mut File, e: u64) -> io::Result<Option<ParquetMetaData>> {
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
fn reader_with(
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
/// output's key-value metadata (`ARROW:schema` is taken from the first part). Returns the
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
    let mut kvs: Vec<KeyValue> = kv.into_iter().map(|(k, v)| KeyValue::new(k, v)).collect();
    if let Some(a) = first
        .file_metadata()
        .key_value_metadata()
        .and_then(|m| m.iter().find(|k| k.key == "ARROW:schema"))
    {
        kvs.push(a.clone());
    }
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

impl crate::sweep::TableSink for TableWriter {
    fn write_batch(&mut self, batch: &RecordBatch) -> io::Result<()> {
        self.write(batch).map_err(into_io)
    }
}

/// A Parquet error as an I/O error (what the sweep reports for its sink).
fn into_io(e: ParquetError) -> io::Error {
    match e {
        ParquetError::External(inner) => match inner.downcast::<io::Error>() {
            Ok(io) => *io,
            Err(other) => io::Error::other(other),
        },
        other => io::Error::other(other),
    }
}

/// What a resume keeps of a Parquet partial.
#[derive(Debug)]
pub struct KeptTable {
    /// Rows in the kept row groups.
    pub rows: u64,
    /// Bytes kept: the file is cut here (just after the kept footer).
    pub end: u64,
    /// The kept footer.
    pub metadata: ParquetMetaData,
    /// Status counts and best list of the kept rows, as the sweep would have reported them.
    pub summary: SweepSummary,
}

/// Checks that a Parquet partial (open for reading) belongs to this run and reads back what
/// a resume keeps of it: the finished row groups after the last valid footer, their status
/// counts and best list. `kv` is the run's key-value metadata, `range` the shard's indices.
/// Nothing is written: the caller cuts the file at [`KeptTable::end`].
pub fn scan_partial(
    file: &mut File,
    scenario: &Scenario,
    kv: &[(String, String)],
    range: Range<u64>,
    top: usize,
) -> Result<KeptTable, ResumeError> {
    let (md, end) = find_last_footer(file)
        .map_err(ResumeError::Read)?
        .ok_or(ResumeError::NoFooter)?;
    if let Some((k, found, expected)) = first_column_difference(&md, scenario) {
        return Err(ResumeError::SchemaMismatch {
            column: k + 1,
            found,
            expected,
        });
    }
    for key in [KEY_VERSION, KEY_SCENARIO, KEY_SHARD] {
        let want = kv.iter().find(|(k, _)| k == key).map(|(_, v)| v.as_str());
        let have = metadata_value(&md, key);
        if have != want {
            return Err(ResumeError::MetadataMismatch {
                key: key.to_owned(),
                found: have.map(str::to_owned),
                expected: want.map(str::to_owned),
            });
        }
    }
    let groups = md.row_groups();
    let shard_rows = range.end - range.start;
    let mut rows = 0u64;
    for (g, rg) in groups.iter().enumerate() {
        let n = rg.num_rows().max(0) as u64;
        let last = g + 1 == groups.len();
        if n != ROW_GROUP_ROWS && !(last && rows + n == shard_rows) {
            return Err(ResumeError::RowGroups(format!(
                "row group {g} holds {n} rows where this run writes {} (the partial of another run?)",
                ROW_GROUP_ROWS.min(shard_rows - rows.min(shard_rows))
            )));
        }
        rows += n;
    }
    if rows > shard_rows {
        return Err(ResumeError::RowGroups(format!(
            "{rows} rows where the shard has {shard_rows}"
        )));
    }
    let summary = kept_summary(file, scenario, &md, range.start, rows, top)?;
    Ok(KeptTable {
        rows,
        end,
        metadata: md,
        summary,
    })
}

/// Status counts and best list of the kept rows (`rows` from index `first` on, whose index
/// column must run contiguously), and the first and last kept rows compared with the rows the
/// scenario computes there.
fn kept_summary(
    file: &File,
    scenario: &Scenario,
    md: &ParquetMetaData,
    first: u64,
    rows: u64,
    top: usize,
) -> Result<SweepSummary, ResumeError> {
    use arrow_array::{Float64Array, StringArray};
    let mut summary = SweepSummary {
        points: rows,
        counts: [0; Status::ALL.len()],
        best: Vec::new(),
    };
    if rows == 0 {
        return Ok(summary);
    }
    let pq = ResumeError::Parquet;
    let names = crate::output::header(scenario);
    let at = |name: &str| names.iter().position(|c| c == name);
    let (Some(status_col), Some(lmin_col), Some(score_col)) =
        (at("status"), at("lambda_min"), at(scenario.rank_column()))
    else {
        return Err(ResumeError::RowGroups(
            "the table lacks status or λ_min".into(),
        ));
    };
    // The partial's footer, not the file's tail: decode only the kept row groups.
    let builder = reader_with(file, md).map_err(pq)?;
    let mask = ProjectionMask::roots(
        builder.parquet_schema(),
        [0, status_col, lmin_col, score_col],
    );
    let reader = builder
        .with_projection(mask)
        .with_row_groups((0..md.num_row_groups()).collect())
        .with_batch_size(1 << 16)
        .build()
        .map_err(pq)?;
    let mut topk = TopK::new(top);
    let mut next = first;
    let bad = |what: String| ResumeError::RowGroups(what);
    for b in reader {
        let b = b.map_err(|e| pq(ParquetError::from(e)))?;
        let col = |i: usize| b.column_by_name(&names[i]).map(|c| c.as_any());
        let (Some(index), Some(status), Some(lmin), Some(score)) = (
            col(0).and_then(|c| c.downcast_ref::<Int64Array>()),
            col(status_col).and_then(|c| c.downcast_ref::<StringArray>()),
            col(lmin_col).and_then(|c| c.downcast_ref::<Float64Array>()),
            col(score_col).and_then(|c| c.downcast_ref::<Float64Array>()),
        ) else {
            return Err(bad("its columns have other types".into()));
        };
        for r in 0..b.num_rows() {
            let i = index.value(r);
            if index.is_null(r) || u64::try_from(i).ok() != Some(next) {
                return Err(bad(format!(
                    "row {}: index {i} where {next} was expected (was it written with another --shard?)",
                    next - first
                )));
            }
            let st = status.is_valid(r).then(|| status.value(r));
            let Some(st) = Status::ALL.iter().copied().find(|s| Some(s.as_str()) == st) else {
                return Err(bad(format!("row {}: unknown status", next - first)));
            };
            summary.counts[st.index()] += 1;
            if top > 0 && st == Status::Ok && score.is_valid(r) && lmin.is_valid(r) {
                let s = score.value(r);
                if s.is_finite() && topk.admits(s, next) {
                    topk.push(Ranked {
                        index: next,
                        score: s,
                        lambda_min: lmin.value(r),
                        row: Vec::new(),
                    });
                }
            }
            next += 1;
        }
    }
    if next != first + rows {
        return Err(bad(format!(
            "{} rows decoded where its footer lists {rows}",
            next - first
        )));
    }
    // The first and the last kept rows must be what this scenario computes there.
    for index in [first, first + rows - 1] {
        let want = crate::rows::evaluate_indices(scenario, &[index], 1)
            .map_err(|_| ResumeError::ForeignRow { index })?;
        let got = read_rows(file, md, index - first, 1).map_err(pq)?;
        let same = want.len() == 1
            && got.len() == 1
            && want[0].num_rows() == 1
            && got[0].num_rows() == 1
            && want[0].columns() == got[0].columns();
        if !same {
            return Err(ResumeError::ForeignRow { index });
        }
    }
    // The best list's rows are CSV text (the best list stays CSV): formatted again.
    let mut ev = crate::point::PointEvaluator::new(scenario);
    summary.best = topk
        .into_sorted()
        .into_iter()
        .map(|mut r| {
            ev.evaluate(r.index);
            crate::output::write_row(
                &mut r.row,
                scenario,
                r.index,
                &ev.vars,
                &ev.analysis,
                ev.has_detail.then_some(&ev.detail),
            );
            r
        })
        .collect();
    Ok(summary)
}

/// Joins Parquet parts (any order) into `out` by copying their row groups (see
/// [`copy_row_groups`]), with the checks of the CSV merge: the same columns, version and
/// scenario text in every part, indices contiguous in each part and covering the grid
/// exactly. The grid's length is that of the scenario in the parts' metadata, or of
/// `expected` when given (whose columns the parts must then have). The output has no
/// `graspopt.shard`.
pub fn merge_parts<W: Write + Send>(
    paths: &[PathBuf],
    out: W,
    expected: Option<&Scenario>,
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
