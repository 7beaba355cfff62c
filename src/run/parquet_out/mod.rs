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
//! [`crate::run::columns`].
//!
//! The writing goes through parquet-rs's Arrow column writers (`ArrowColumnWriter`), and the
//! merge through `SerializedRowGroupWriter::append_column`, which copies a part's column chunk
//! bytes and re-bases their offsets: no page is decoded or encoded again.

mod merge;
mod read;

use crate::model::status::Status;
use crate::run::columns::{columns, ColumnType};
use crate::run::merge::{MergeError, MergeSummary};
use crate::run::resume::ResumeError;
use crate::run::sweep::{Ranked, SweepSummary, TopK};
use crate::scenario::Scenario;
use arrow_array::{Array, Int64Array, RecordBatch};
use arrow_schema::SchemaRef;
pub use merge::merge_parts;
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
