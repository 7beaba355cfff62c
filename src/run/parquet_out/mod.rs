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
//! Row groups hold [`row_group_rows`] of the shard's rows (a power of two from 2^16 to the
//! contract's most, 2^20), counted from the shard's first row (the last one fewer). Key-value metadata: `graspopt.version`, `graspopt.scenario` (the scenario file's
//! text), `graspopt.shard` (`K/N`, for a shard), and `ARROW:schema` (so that Arrow readers get
//! back exactly `utf8`, `bool`, `int64` and `double`). Pages (see [`PageEncoder`]): one data page
//! per column per chunk of 2048 rows, DOUBLE values BYTE_STREAM_SPLIT and the others PLAIN,
//! behind RLE/bit-packed definition levels, zstd at a fast level; no dictionaries (on these
//! high-entropy doubles they cost CPU for a few per cent of size, and zstd already shrinks the
//! constant and repeated columns and the status strings); statistics (min, max, nulls; for
//! DOUBLE a NaN count of 0) per column chunk.
//! parquet-rs writes the footer's column orders itself, IEEE 754 total order for DOUBLE (the
//! same as the signed order here: no NaN, no −0.0), which pyarrow 26 does not know yet: it reads
//! the INT64, BOOLEAN and UTF-8 statistics and drops the DOUBLE ones. No page index (footers are
//! then self-contained and position-independent). No units: values are those of
//! [`crate::run::columns`].
//!
//! The sweep's workers encode and compress the pages ([`ParquetChunks`]); [`TableWriter`]
//! copies each column's pages into that column's buffer as a chunk arrives (a column chunk is
//! contiguous, so a row group is complete before its first column can be written), then
//! builds the row group's metadata and footer and hands the buffers to a thread of their own,
//! which writes the column chunks at their offsets, one after the other (a second writing
//! thread only waited on the file's inode lock: see `write_columns`), and the footer after
//! them, while the sweep's next rows go into a second set of buffers. Only one row group is
//! written at a time, so the file stays a prefix of its final bytes. Before, the workers
//! waited while a row group went to the page cache: on Example 1 over 4·2^20 points (row
//! groups of 86 MB, 2 threads) one core stood idle for 50–90 ms at each row group, and the
//! run takes 0.965 (0.83–1.09) of that time now (7 whole-process pairs), for a peak RSS of
//! 193 MB instead of 103 MB. With more cores per writer the wait grew with them. One buffer
//! per column rather than the chunks themselves: freeing a row group of chunk buffers
//! (hundreds of `munmap`s) took as long as writing them. `merge` goes through
//! `SerializedRowGroupWriter::append_column`, which copies a part's column chunk bytes and
//! re-bases their offsets: no page is decoded or encoded again.

mod encode;
mod merge;
mod read;

use crate::model::status::Status;
use crate::run::columns::ColumnValues;
use crate::run::columns::{columns, ColumnType};
use crate::run::merge::{MergeError, MergeSummary};
use crate::run::resume::ResumeError;
use crate::run::sweep::{Ranked, SweepSummary, TopK};
use crate::scenario::Scenario;
use arrow_array::{Array, Int64Array, RecordBatch};
use arrow_schema::{DataType, SchemaRef};
use encode::{statistics, value_encoding, Range as ValueRange};
pub use encode::{EncodedChunk, PageEncoder, PageInfo, ParquetChunks};
pub use merge::{merge_parts, GivenScenario};
use parquet::arrow::arrow_reader::{
    ArrowReaderMetadata, ArrowReaderOptions, ParquetRecordBatchReaderBuilder, RowSelection,
    RowSelector,
};
use parquet::arrow::{add_encoded_arrow_schema_to_metadata, ArrowSchemaConverter, ProjectionMask};
use parquet::basic::{Compression, Encoding, Type as PhysicalType, ZstdLevel};
use parquet::column::writer::ColumnCloseResult;
use parquet::errors::{ParquetError, Result as PqResult};
use parquet::file::metadata::{
    ColumnChunkMetaData, FileMetaData, KeyValue, ParquetMetaData, ParquetMetaDataReader,
    ParquetMetaDataWriter, RowGroupMetaData,
};
use parquet::file::properties::{EnabledStatistics, WriterProperties};
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::types::SchemaDescPtr;
use read::reader_with;
pub use read::{
    copy_row_groups, file_columns, find_last_footer, first_column_difference, metadata_value,
    read_all, read_index_column, read_rows,
};
use std::fs::File;
use std::io::{self, Read, Seek, SeekFrom, Write};
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The most rows in a row group (the contract's "at most 1,048,576").
pub const MAX_ROW_GROUP_ROWS: u64 = 1 << 20;

/// The fewest rows in a row group of a shard of more rows: 32 pages of 2048 rows per column.
pub const MIN_ROW_GROUP_ROWS: u64 = 1 << 16;

/// The rows of each row group (the last one fewer) in the table of a shard of `rows` rows: the
/// power of two that makes about 16 row groups, from [`MIN_ROW_GROUP_ROWS`] to
/// [`MAX_ROW_GROUP_ROWS`]. A function of the shard's size alone, so that `--resume` knows
/// the row groups a partial must have.
///
/// Why not always the most: a column chunk is contiguous, so a row group is held in memory
/// until its last row is in and then written while the sweep's workers go on. With one row
/// group of 2^20 rows, a 10⁶-row Example 1 sweep held its whole 82 MB table until the end
/// (peak RSS 90 MB) and then wrote it with a core idle; with row groups of 2^16 rows it runs
/// in 0.925 (0.80–1.00) of the time (11 whole-process pairs) with a peak RSS of 23 MB, and a
/// killed run loses at most 2^16 rows. Why not always the fewest: every row group writes the
/// footer again (see the module header), so the dead footer bytes grow with the square of the
/// row groups' number; about 16 of them cost about 1 % of the file, and a shard of 10⁸ rows
/// still has row groups of 2^20 (96 of them, as before).
pub fn row_group_rows(rows: u64) -> u64 {
    rows.div_ceil(16)
        .checked_next_power_of_two()
        .unwrap_or(MAX_ROW_GROUP_ROWS)
        .clamp(MIN_ROW_GROUP_ROWS, MAX_ROW_GROUP_ROWS)
}

/// Key of the graspopt version in the key-value metadata.
pub const KEY_VERSION: &str = "graspopt.version";
/// Key of the scenario file's text.
pub const KEY_SCENARIO: &str = "graspopt.scenario";
/// Key of `K/N` of a shard.
pub const KEY_SHARD: &str = "graspopt.shard";

/// The zstd level: a negative (fast) level leaves the literals of the high-entropy doubles
/// uncompressed (no Huffman pass). On `benches/ex1_rolling_1e6.toml` zstd fell from 11 % to
/// 5 % of the sweep's CPU samples against level 1, for a file 10 % larger (0.155 of the CSV
/// instead of 0.141); level 3, zstd's default, costs about twice level 1. With the pages of
/// 2048 rows that the workers compress (see [`PageEncoder`]), −5 costs less CPU than −1 for a
/// file 2 % larger (110.7 MB against 108.2 MB, 0.177 of the CSV). Faster levels gain
/// nothing more: −20 and −100 took the CPU of −5 to within the noise of 11–15 rotating
/// rounds (2026-12-24) for files of 88.7 and 101.8 MB against 82.1 MB.
pub(crate) const ZSTD_LEVEL: i32 = -5;

/// The file's key-value metadata: `kv` and `ARROW:schema`, the Arrow schema of the table with
/// `kv` as its metadata too (Arrow readers take a table's schema metadata from `ARROW:schema`:
/// so `pyarrow.parquet.read_table(f).schema.metadata` holds the `graspopt.*` keys).
pub(crate) fn with_arrow_schema(
    schema: &arrow_schema::Schema,
    kv: Vec<(String, String)>,
) -> Vec<KeyValue> {
    let metadata: std::collections::HashMap<String, String> = kv.iter().cloned().collect();
    let schema = schema.clone().with_metadata(metadata);
    let mut props = WriterProperties::builder()
        .set_key_value_metadata(Some(
            kv.into_iter().map(|(k, v)| KeyValue::new(k, v)).collect(),
        ))
        .build();
    add_encoded_arrow_schema_to_metadata(&schema, &mut props);
    props.key_value_metadata().cloned().unwrap_or_default()
}

/// The `created_by` of the files.
fn created_by() -> String {
    concat!("graspopt version ", env!("CARGO_PKG_VERSION")).to_owned()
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

/// The compression of every column chunk.
fn compression() -> PqResult<Compression> {
    Ok(Compression::ZSTD(ZstdLevel::try_new(ZSTD_LEVEL)?))
}

/// Streams the sweep table into a Parquet file with a footer after every row group (see the
/// module header): chunks of pages encoded by the sweep's workers ([`TableWriter::append`]),
/// or Arrow batches ([`TableWriter::write`], encoded here by the same [`PageEncoder`]). The
/// pages of a row group wait in memory, each column's copied into one buffer as its chunk
/// arrives, until the row group is complete (a column chunk is contiguous in the file); then
/// the column chunks are written at their offsets, one after the other, and the footer after
/// them, on a thread of their own while the next row group's pages arrive (so at most two
/// row groups of buffers are held).
pub struct TableWriter {
    /// Shared with the thread that writes the previous row group (see `flushing`).
    file: Arc<File>,
    /// Bytes in the file: the offset of the next byte.
    offset: u64,
    descr: SchemaDescPtr,
    kv: Vec<KeyValue>,
    /// Row groups kept from a resumed partial, then the ones written.
    groups: Vec<RowGroupMetaData>,
    /// The column chunks of the row group being written (one per column, in schema order).
    pending: Vec<PendingColumn>,
    rows_in_group: u64,
    /// Rows of every row group but the last.
    group_rows: u64,
    /// For [`TableWriter::write`].
    encoder: Option<PageEncoder>,
    /// The write of the last completed row group and of its footer, on a thread of its own, so
    /// that the sweep's next rows are taken in meanwhile; it hands the column buffers back.
    /// At most one runs: the next row group is written only after it has finished, so that the
    /// file stays a prefix of its final bytes whose last complete footer lists exactly the
    /// row groups written before it.
    flushing: Option<std::thread::JoinHandle<io::Result<Flushed>>>,
}

/// What a row group's write hands back: the column buffers, emptied, and the footer's buffer.
struct Flushed {
    columns: Vec<PendingColumn>,
    footer: Vec<u8>,
}

impl TableWriter {
    /// A writer that appends to `file` at byte `offset` (a kept partial's length, ending in
    /// its last footer, which lists `kept`; 0 for a new file), closing a row group every
    /// `group_rows` rows (from 1 to [`MAX_ROW_GROUP_ROWS`]).
    fn with_file(
        file: File,
        offset: u64,
        schema: SchemaRef,
        kv: Vec<(String, String)>,
        kept: Vec<RowGroupMetaData>,
        group_rows: u64,
    ) -> PqResult<Self> {
        if !(1..=MAX_ROW_GROUP_ROWS).contains(&group_rows) {
            return Err(ParquetError::General(format!(
                "row groups of {group_rows} rows (from 1 to {MAX_ROW_GROUP_ROWS})"
            )));
        }
        let descr = parquet_schema(&schema)?;
        // The pages' layout (see `encode`) is that of flat, nullable columns of these types.
        for (col, field) in descr.columns().iter().zip(schema.fields()) {
            let want = match field.data_type() {
                DataType::Int64 => PhysicalType::INT64,
                DataType::Boolean => PhysicalType::BOOLEAN,
                DataType::Utf8 => PhysicalType::BYTE_ARRAY,
                _ => PhysicalType::DOUBLE,
            };
            if col.max_def_level() != 1 || col.max_rep_level() != 0 || col.physical_type() != want {
                return Err(ParquetError::General(format!(
                    "column `{}` is not a flat nullable {want} column",
                    field.name()
                )));
            }
        }
        let kv = with_arrow_schema(&schema, kv);
        let pending = (0..descr.num_columns())
            .map(|_| PendingColumn::default())
            .collect();
        Ok(TableWriter {
            file: Arc::new(file),
            offset,
            descr,
            kv,
            groups: kept,
            pending,
            rows_in_group: 0,
            group_rows,
            encoder: None,
            flushing: None,
        })
    }

    /// Starts a new file in `file` (empty, open for writing): the magic and the footer F0.
    /// Row groups of `group_rows` rows: a sweep's are [`row_group_rows`] of its shard's rows.
    pub fn create(
        file: File,
        schema: SchemaRef,
        kv: Vec<(String, String)>,
        group_rows: u64,
    ) -> PqResult<Self> {
        let mut w = Self::with_file(file, 0, schema, kv, Vec::new(), group_rows)?;
        (&*w.file).write_all(b"PAR1")?;
        w.offset = 4;
        let footer = w.footer(Vec::new())?;
        (&*w.file).write_all(&footer)?;
        w.offset += footer.len() as u64;
        Ok(w)
    }

    /// Continues a partial that [`find_last_footer`] found valid up to byte `end` (its
    /// `kept` footer): the file is cut there and the next row group follows, of `group_rows`
    /// rows as the kept ones.
    pub fn resume(
        mut file: File,
        end: u64,
        kept: &ParquetMetaData,
        schema: SchemaRef,
        kv: Vec<(String, String)>,
        group_rows: u64,
    ) -> PqResult<Self> {
        file.set_len(end)?;
        file.seek(SeekFrom::Start(end))?;
        Self::with_file(
            file,
            end,
            schema,
            kv,
            kept.row_groups().to_vec(),
            group_rows,
        )
    }

    /// Appends the rows of `batch` (of the writer's schema; a NaN is written as a null, as
    /// the table has none), closing a row group (and writing a footer) every `group_rows`
    /// rows.
    pub fn write(&mut self, batch: &RecordBatch) -> PqResult<()> {
        let n = batch.num_rows() as u64;
        let mut off = 0;
        while off < n {
            let take = (self.group_rows - self.rows_in_group).min(n - off);
            let part = batch.slice(off as usize, take as usize);
            let owned: Vec<OwnedColumn> = part
                .columns()
                .iter()
                .map(|c| OwnedColumn::of(c.as_ref()))
                .collect::<PqResult<_>>()?;
            let encoder = match &mut self.encoder {
                Some(e) => e,
                None => self.encoder.insert(PageEncoder::new()?),
            };
            let chunk =
                encoder.encode(take as usize, &mut owned.iter().map(OwnedColumn::values))?;
            self.append(chunk)?;
            off += take;
        }
        Ok(())
    }

    /// Appends a chunk of encoded rows (one page per column, of this writer's schema), closing
    /// the row group (and writing a footer) once it holds `group_rows` rows. A chunk
    /// that would cross a row group's end is refused (the sweep's chunks divide it).
    pub fn append(&mut self, chunk: EncodedChunk) -> PqResult<()> {
        if chunk.pages.len() != self.descr.num_columns() {
            return Err(ParquetError::General(format!(
                "a chunk of {} pages where the table has {} columns",
                chunk.pages.len(),
                self.descr.num_columns()
            )));
        }
        for (page, col) in chunk.pages.iter().zip(self.descr.columns()) {
            if page.physical != col.physical_type() {
                return Err(ParquetError::General(format!(
                    "a page of {} values for the {} column `{}`",
                    page.physical,
                    col.physical_type(),
                    col.name()
                )));
            }
        }
        if self.rows_in_group + chunk.rows > self.group_rows {
            return Err(ParquetError::General(format!(
                "a chunk of {} rows crosses the end of a row group at row {}",
                chunk.rows, self.rows_in_group
            )));
        }
        if chunk.rows == 0 {
            return Ok(());
        }
        self.rows_in_group += chunk.rows;
        for (col, page) in self.pending.iter_mut().zip(&chunk.pages) {
            col.add(page, &chunk.bytes[page.start..page.start + page.len]);
        }
        if self.rows_in_group == self.group_rows {
            self.flush_group()?;
        }
        Ok(())
    }

    /// Waits for the write of the previous row group (if any) and takes its buffers back.
    fn wait_for_flush(&mut self) -> PqResult<Option<Flushed>> {
        match self.flushing.take() {
            None => Ok(None),
            Some(job) => match job.join() {
                Ok(done) => Ok(Some(done?)),
                Err(_) => Err(ParquetError::General(
                    "the thread writing a row group panicked".to_owned(),
                )),
            },
        }
    }

    /// Closes the pending column chunks as a row group: its metadata is made here, and its
    /// column chunks and the footer after them are written on a thread of their own (see
    /// `flushing`), once the previous row group's write has finished.
    fn flush_group(&mut self) -> PqResult<()> {
        if self.rows_in_group == 0 {
            return Ok(());
        }
        let recycled = self.wait_for_flush()?;
        let start = self.offset;
        let mut at = Vec::with_capacity(self.pending.len());
        for col in &self.pending {
            at.push(self.offset);
            self.offset += col.bytes.len() as u64;
        }
        let size = |v: u64| i64::try_from(v).unwrap_or(i64::MAX);
        let mut columns = Vec::with_capacity(self.descr.num_columns());
        let mut total_uncompressed = 0i64;
        for ((descr, col), &at) in self.descr.columns().iter().zip(&self.pending).zip(&at) {
            total_uncompressed += size(col.uncompressed);
            columns.push(
                ColumnChunkMetaData::builder(descr.clone())
                    .set_compression(compression()?)
                    .set_encodings(vec![value_encoding(descr.physical_type()), Encoding::RLE])
                    .set_num_values(size(self.rows_in_group))
                    .set_total_compressed_size(size(col.bytes.len() as u64))
                    .set_total_uncompressed_size(size(col.uncompressed))
                    .set_data_page_offset(size(at))
                    .set_statistics(statistics(
                        descr.physical_type(),
                        col.range.as_ref(),
                        col.nulls,
                    ))
                    .build()?,
            );
        }
        let group = RowGroupMetaData::builder(self.descr.clone())
            .set_column_metadata(columns)
            .set_total_byte_size(total_uncompressed)
            .set_num_rows(i64::try_from(self.rows_in_group).unwrap_or(i64::MAX))
            .set_ordinal(i32::try_from(self.groups.len()).unwrap_or(i32::MAX))
            .set_file_offset(i64::try_from(start).unwrap_or(i64::MAX))
            .build()?;
        self.groups.push(group);
        let (next, footer) = match recycled {
            Some(Flushed { columns, footer }) => (columns, footer),
            None => (
                (0..self.pending.len())
                    .map(|_| PendingColumn::default())
                    .collect(),
                Vec::new(),
            ),
        };
        let footer = self.footer(footer)?;
        self.offset += footer.len() as u64;
        let columns = std::mem::replace(&mut self.pending, next);
        self.rows_in_group = 0;
        let file = Arc::clone(&self.file);
        let job = std::thread::Builder::new()
            .name("graspopt-parquet-write".to_owned())
            .spawn(move || -> io::Result<Flushed> {
                let mut columns = columns;
                write_columns(&file, &columns)?;
                (&*file).write_all(&footer)?;
                // The buffers keep their room for a later row group.
                columns.iter_mut().for_each(PendingColumn::clear);
                Ok(Flushed { columns, footer })
            })?;
        self.flushing = Some(job);
        Ok(())
    }

    /// The metadata of everything finished so far.
    fn metadata(&self) -> PqResult<ParquetMetaData> {
        let groups: Vec<RowGroupMetaData> = self
            .groups
            .iter()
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

    /// The footer of everything finished so far, in `buf` (emptied first).
    fn footer(&self, mut buf: Vec<u8>) -> PqResult<Vec<u8>> {
        let md = self.metadata()?;
        buf.clear();
        ParquetMetaDataWriter::new(&mut buf, &md).finish()?;
        Ok(buf)
    }

    /// Closes the last (short) row group, writes the final footer and waits for the writes;
    /// returns the rows.
    pub fn finish(mut self) -> PqResult<u64> {
        self.flush_group()?;
        self.wait_for_flush()?;
        Ok(self.groups.iter().map(|g| g.num_rows().max(0) as u64).sum())
    }
}

impl Drop for TableWriter {
    /// A writer dropped without [`TableWriter::finish`] (a run that failed or was stopped)
    /// still waits for the row group being written, so that the partial ends at that row
    /// group's footer rather than inside it.
    fn drop(&mut self) {
        let _ = self.wait_for_flush();
    }
}

/// One column's pages of the row group being written, and what its metadata needs.
#[derive(Debug, Default)]
struct PendingColumn {
    /// The pages (headers and compressed data), back to back.
    bytes: Vec<u8>,
    /// Headers plus uncompressed data.
    uncompressed: u64,
    nulls: u64,
    range: Option<ValueRange>,
}

impl PendingColumn {
    /// Appends `page` (its header and data, `bytes`) and takes in its sizes and statistics.
    fn add(&mut self, page: &PageInfo, bytes: &[u8]) {
        self.bytes.extend_from_slice(bytes);
        self.uncompressed += page.uncompressed as u64;
        self.nulls += page.nulls;
        match (&mut self.range, &page.range) {
            (Some(r), Some(q)) => r.merge(q),
            (None, Some(q)) => self.range = Some(q.clone()),
            _ => {}
        }
    }

    fn clear(&mut self) {
        self.bytes.clear();
        self.uncompressed = 0;
        self.nulls = 0;
        self.range = None;
    }
}

/// Writes the columns' bytes back to back at the file's position, which is the first one's
/// offset: the writer only appends, and writes nothing else while a row group is being
/// written, so that the offsets of the metadata hold and a pipe or a FIFO (`-o /dev/stdout`)
/// takes the file as a regular file does. One thread: a second one writing half of the columns
/// at their offsets gained nothing, since buffered writes to one file take its inode's lock on
/// ext4 and tmpfs and the second thread spun on it (whole-process A/B on ext4, 21 pairs: one
/// thread 0.97 of the wall and of the CPU time of two).
fn write_columns(mut file: &File, columns: &[PendingColumn]) -> io::Result<()> {
    columns.iter().try_for_each(|c| file.write_all(&c.bytes))
}

/// An Arrow array's values in the layout of [`ColumnValues`] (for [`TableWriter::write`]).
enum OwnedColumn {
    Int(Vec<i64>),
    Double(Vec<f64>),
    Bool(Vec<u8>),
    Str(Vec<u32>, Vec<Box<str>>),
}

impl OwnedColumn {
    fn of(array: &dyn Array) -> PqResult<Self> {
        use arrow_array::{BooleanArray, Float64Array, StringArray};
        let any = array.as_any();
        if let Some(a) = any.downcast_ref::<Int64Array>() {
            return Ok(OwnedColumn::Int(a.values().to_vec()));
        }
        if let Some(a) = any.downcast_ref::<Float64Array>() {
            return Ok(OwnedColumn::Double(
                a.iter().map(|v| v.unwrap_or(f64::NAN)).collect(),
            ));
        }
        if let Some(a) = any.downcast_ref::<BooleanArray>() {
            return Ok(OwnedColumn::Bool(
                a.iter().map(|v| v.map_or(2, u8::from)).collect(),
            ));
        }
        if let Some(a) = any.downcast_ref::<StringArray>() {
            let mut labels: Vec<Box<str>> = Vec::new();
            let ids = a
                .iter()
                .map(|v| match v {
                    None => ColumnValues::NULL_ID,
                    Some(s) => match labels.iter().position(|l| **l == *s) {
                        Some(i) => i as u32,
                        None => {
                            labels.push(s.into());
                            (labels.len() - 1) as u32
                        }
                    },
                })
                .collect();
            return Ok(OwnedColumn::Str(ids, labels));
        }
        Err(ParquetError::General(format!(
            "a column of type {} (the table's are INT64, DOUBLE, BOOLEAN and UTF8)",
            array.data_type()
        )))
    }

    fn values(&self) -> ColumnValues<'_> {
        match self {
            OwnedColumn::Int(v) => ColumnValues::Int(v),
            OwnedColumn::Double(v) => ColumnValues::Double(v),
            OwnedColumn::Bool(v) => ColumnValues::Bool(v),
            OwnedColumn::Str(ids, labels) => ColumnValues::Str { ids, labels },
        }
    }
}

impl crate::run::sweep::TableSink for TableWriter {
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
    let group_rows = row_group_rows(shard_rows);
    let mut rows = 0u64;
    for (g, rg) in groups.iter().enumerate() {
        let n = rg.num_rows().max(0) as u64;
        let last = g + 1 == groups.len();
        if n != group_rows && !(last && rows + n == shard_rows) {
            return Err(ResumeError::RowGroups(format!(
                "row group {g} holds {n} rows where this run writes {} (the partial of another run?)",
                group_rows.min(shard_rows - rows.min(shard_rows))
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
    let names = crate::run::row::header(scenario);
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
        let want = crate::run::columns::evaluate_indices(scenario, &[index], 1)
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
    let mut ev = crate::run::point::PointEvaluator::new(scenario);
    summary.best = topk
        .into_sorted()
        .into_iter()
        .map(|mut r| {
            ev.evaluate(r.index);
            crate::run::row::write_row(
                &mut r.row,
                scenario,
                r.index,
                ev.vars(),
                ev.analysis(),
                ev.detail(),
            );
            r
        })
        .collect();
    Ok(summary)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn row_groups_are_powers_of_two_of_about_a_sixteenth() {
        let chunk = ParquetChunks::ROWS;
        for (rows, want) in [
            (0, 1 << 16),
            (1, 1 << 16),
            (1_000_000, 1 << 16),
            (1 << 20, 1 << 16),
            ((1 << 20) + 1, 1 << 17),
            (4 << 20, 1 << 18),
            (100_000_000, 1 << 20),
            (u64::MAX, 1 << 20),
        ] {
            let r = row_group_rows(rows);
            assert_eq!(r, want, "{rows}");
            assert_eq!(r % chunk, 0, "a chunk never crosses a row group");
            if (16 * MIN_ROW_GROUP_ROWS..=16 * MAX_ROW_GROUP_ROWS).contains(&rows) {
                assert!((8..=16).contains(&rows.div_ceil(r)), "{rows}: {r}");
            }
        }
    }
}
