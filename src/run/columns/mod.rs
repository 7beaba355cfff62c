//! The sweep table as Arrow columns: the schema of a scenario's table and a column builder
//! that stores evaluated points column-wise into Arrow [`RecordBatch`]es, for any list of grid
//! indices, with or without a file (the Parquet writer of [`crate::run::parquet_out`] and, later,
//! tables handed to Python through the Arrow C stream interface).
//!
//! The columns are those of the CSV ([`crate::run::row::header`]), in the same order; what each
//! one holds at a point is defined once, by [`crate::run::row::fill_row`], which both the CSV
//! writer and this builder follow ([`ColumnBuilder`] is a [`RowSink`]). Types (the contract's
//! "Parquet output"): `index` INT64; a numeric sweep variable DOUBLE, a string one UTF8;
//! `stable`, `refined`, `<finger>_ok` and `<finger>_internal_stable` BOOLEAN; `status` UTF8;
//! every other column DOUBLE; every field nullable. Strings are plain `utf8` (not large, view
//! or dictionary). An empty CSV field is a null; a non-finite float is a null and −0.0 is
//! stored as 0, so every double is bit-equal to what the CSV's text parses to. The schema
//! depends on the scenario only, never on the data.
//!
//! The best list has a table of its own ([`best_table`], from the text the sweep writes):
//! `rank` and `index` INT64, `on_border` UTF8, `refined` BOOLEAN, the rest as in the main table.
//!
//! The builder is written for the sweep's workers: one `Vec` per column, reserved for a chunk
//! of rows up front, so that adding a point does not allocate; a double column keeps NaN for
//! a null until [`ColumnBuilder::finish`] derives its validity bitmap in one pass and hands the
//! values to Arrow (without a copy, but for the packed batches below). The value buffers of a
//! finished batch can come back to the
//! builders through a [`ColumnPool`] once the batch is written (fresh buffers for every chunk
//! cost page faults and the kernel's zeroing of every 4 KiB page), or, for batches that are
//! kept (an in-memory table for Python), be copied into one allocation on transparent huge
//! pages per batch ([`ColumnBuilder::packed`]), where a column that repeats an earlier one or
//! a constant of an earlier batch shares that array instead of a copy. Units are those of
//! the CSV (SI; points and angles in Σb).

mod kept;

use crate::run::point::PointEvaluator;
use crate::run::row::{fill_row, header, RowSink};
use crate::scenario::Scenario;
use arrow_array::{
    ArrayRef, BooleanArray, Float64Array, Int64Array, RecordBatch, RecordBatchOptions, StringArray,
};
use arrow_buffer::{BooleanBuffer, Buffer, NullBuffer, OffsetBuffer, ScalarBuffer};
use arrow_schema::{ArrowError, DataType, Field, Schema, SchemaRef};
pub use kept::PACK_MIN_BYTES;
use std::sync::{Arc, Mutex};
use thiserror::Error;

/// The type of a table column.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ColumnType {
    /// INT64 (`index`).
    Int64,
    /// DOUBLE.
    Double,
    /// UTF8 string (`status`, a string sweep variable).
    Utf8,
    /// BOOLEAN.
    Boolean,
}

impl ColumnType {
    /// The Arrow data type.
    pub fn data_type(self) -> DataType {
        match self {
            ColumnType::Int64 => DataType::Int64,
            ColumnType::Double => DataType::Float64,
            ColumnType::Utf8 => DataType::Utf8,
            ColumnType::Boolean => DataType::Boolean,
        }
    }
}

/// The type of the column named `name` at position `position` of a scenario's table (the
/// contract's rule): `index` first, then the sweep variables, then the named columns.
pub fn column_type(scenario: &Scenario, position: usize, name: &str) -> ColumnType {
    let vars = &scenario.grid.vars;
    if position == 0 {
        ColumnType::Int64
    } else if position <= vars.len() {
        if vars[position - 1].values.is_strings() {
            ColumnType::Utf8
        } else {
            ColumnType::Double
        }
    } else if name == "status" {
        ColumnType::Utf8
    } else if name == "stable"
        || name == "refined"
        || name.ends_with("_ok")
        || name.ends_with("_internal_stable")
    {
        ColumnType::Boolean
    } else {
        ColumnType::Double
    }
}

/// The columns of a scenario's table: names (those of the CSV header) and types.
pub fn columns(scenario: &Scenario) -> Vec<(String, ColumnType)> {
    header(scenario)
        .into_iter()
        .enumerate()
        .map(|(i, name)| {
            let t = column_type(scenario, i, &name);
            (name, t)
        })
        .collect()
}

/// The Arrow schema of a scenario's table (every field nullable).
pub fn schema(scenario: &Scenario) -> SchemaRef {
    let fields: Vec<Field> = columns(scenario)
        .into_iter()
        .map(|(name, t)| Field::new(name, t.data_type(), true))
        .collect();
    Arc::new(Schema::new(fields))
}

/// A lower bound on the memory (bytes) of the in-memory table of `rows` rows of `scenario`: 8
/// bytes per INT64 or DOUBLE value, 4 per UTF8 offset plus 2 of text (the shortest status,
/// `ok`), 1/8 per BOOLEAN value, and 1/8 per value for the validity bitmaps. A caller that keeps
/// the whole table in memory (Python's `sweep` and `evaluate`) asks for this much first, so that
/// a table that cannot fit is refused before any point is evaluated, instead of the process
/// aborting when an allocation fails partway.
pub fn table_bytes(scenario: &Scenario, rows: u64) -> u128 {
    let eighths: u128 = columns(scenario)
        .iter()
        .map(|(_, t)| match t {
            ColumnType::Int64 | ColumnType::Double => 64 + 1,
            ColumnType::Utf8 => 48 + 1,
            ColumnType::Boolean => 1 + 1,
        })
        .sum();
    (eighths * u128::from(rows)).div_ceil(8)
}

/// Why a batch could not be built. Each is a defect of the row definition (a field of another
/// type than its column's, or a row with the wrong number of fields), never of the input.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum RowsError {
    /// A field of one type went to a column of another.
    #[error("column {column} (`{name}`) is {expected:?}, but the row gave it a {found} field")]
    TypeMismatch {
        /// 0-based column.
        column: usize,
        /// Its name.
        name: String,
        /// Its type.
        expected: ColumnType,
        /// The kind of field given.
        found: &'static str,
    },
    /// A row with another number of fields than the table has columns.
    #[error("a row has {found} fields where the table has {expected} columns")]
    RowLength {
        /// Fields given.
        found: usize,
        /// Columns.
        expected: usize,
    },
    /// An index too large for INT64.
    #[error("index {0} does not fit an INT64 column")]
    IndexRange(u64),
    /// A best list's text that does not read back (it is the library's own output).
    #[error("the best list does not read back: {0}")]
    BestList(String),
    /// Arrow refused the arrays (it should not: they follow the schema).
    #[error("building the batch failed")]
    Arrow(#[from] ArrowError),
}

/// One column's values of the rows so far.
#[derive(Debug)]
enum Column {
    /// INT64, never null.
    Int(Vec<i64>),
    /// DOUBLE, NaN for null.
    Double(Vec<f64>),
    /// BOOLEAN: 0 false, 1 true, 2 null.
    Bool(Vec<u8>),
    /// UTF8: ids into `labels`, `u32::MAX` for null.
    Str {
        /// Per row.
        ids: Vec<u32>,
        /// The distinct strings seen (status and mode names: a handful).
        labels: Vec<Box<str>>,
    },
}

const NULL_ID: u32 = u32::MAX;

/// Value buffers of DOUBLE columns handed back by the consumer of the batches (the sweep's
/// writer) for the builders to fill again, instead of freeing them and allocating new ones.
#[derive(Debug, Default)]
pub struct ColumnPool {
    free: Mutex<Vec<Vec<f64>>>,
}

impl ColumnPool {
    /// Takes back the DOUBLE value buffers of `batch`. A buffer that something else still
    /// shares (a clone of the batch, a slice of it) is left alone and freed as usual.
    pub fn give(&self, batch: RecordBatch) {
        let buffers: Vec<Buffer> = batch
            .columns()
            .iter()
            .filter_map(|c| c.as_any().downcast_ref::<Float64Array>())
            .map(|a| a.values().inner().clone())
            .collect();
        drop(batch);
        let mut back: Vec<Vec<f64>> = buffers
            .into_iter()
            .filter_map(|b| b.into_vec::<f64>().ok())
            .collect();
        back.iter_mut().for_each(Vec::clear);
        if let Ok(mut free) = self.free.lock() {
            free.append(&mut back);
        }
    }

    /// An empty buffer with room for `capacity` values: a recycled one when there is one.
    fn take(&self, capacity: usize) -> Vec<f64> {
        let recycled = self.free.lock().ok().and_then(|mut f| f.pop());
        match recycled {
            Some(v) if v.capacity() >= capacity => v,
            _ => Vec::with_capacity(capacity),
        }
    }
}

/// Builds the table of evaluated points column-wise (see the module header). Feed a point with
/// [`ColumnBuilder::push`] (or any [`RowSink`] calls followed by [`ColumnBuilder::end_row`]),
/// take the rows so far with [`ColumnBuilder::finish`].
#[derive(Debug)]
pub struct ColumnBuilder {
    schema: SchemaRef,
    cols: Vec<Column>,
    /// The column the next field goes to.
    at: usize,
    rows: usize,
    capacity: usize,
    /// The first defect seen (reported by `finish`).
    defect: Option<RowsError>,
    /// Where the next DOUBLE buffers come from (see [`ColumnPool`]).
    pool: Option<Arc<ColumnPool>>,
    /// Whether [`ColumnBuilder::finish`] packs large batches' DOUBLE columns into one
    /// allocation on huge pages (see [`ColumnBuilder::packed`]).
    pack: bool,
    /// For packed (kept) batches, per column: the last array this builder made of a constant
    /// DOUBLE column, with its value's bits and rows, which a batch where the column holds
    /// the same value again shares instead of a copy of its own.
    constants: Vec<Option<(u64, usize, ArrayRef)>>,
}

impl ColumnBuilder {
    /// A builder for the table of `scenario`, with room for `capacity` rows.
    pub fn new(scenario: &Scenario, capacity: usize) -> Self {
        Self::with_schema(schema(scenario), capacity)
    }

    /// A builder for `schema` (of [`schema`]), with room for `capacity` rows.
    pub fn with_schema(schema: SchemaRef, capacity: usize) -> Self {
        let cols = schema
            .fields()
            .iter()
            .map(|f| new_column(f.data_type(), capacity))
            .collect();
        ColumnBuilder {
            schema,
            cols,
            at: 0,
            rows: 0,
            capacity,
            defect: None,
            pool: None,
            pack: false,
            constants: Vec::new(),
        }
    }

    /// Takes the DOUBLE buffers of the next batches from `pool` (see [`ColumnPool::give`]).
    pub fn with_pool(mut self, pool: Arc<ColumnPool>) -> Self {
        self.pool = Some(pool);
        self
    }

    /// For batches that are kept (an in-memory table): [`ColumnBuilder::finish`] copies the
    /// DOUBLE columns of a batch of at least [`PACK_MIN_BYTES`], as many as fill whole huge
    /// pages, into one anonymous mapping advised for transparent huge pages, which those
    /// columns share (as an Arrow IPC reader's batch shares its body), and keeps its own
    /// buffers for them, which stay in the worker's cache; the other columns are handed over
    /// as they are. Each new 4 KiB page of a table costs a page fault and its zeroing; on the 2-core
    /// virtual machine of the README, the ~90,000 of a 10⁶-row table took 0.3 s of system time,
    /// where a 2 MiB page costs one fault: packed (32 of its 41 DOUBLE columns), a Python
    /// process that sweeps `benches/ex1_rolling_1e6.toml` into pyarrow took 29,000 faults
    /// instead of 90,000, 0.175 s of system time instead of 0.36 and 0.92 s instead of 1.03
    /// (medians of 10 alternating runs, 2026-12-24 19:11). Where the kernel gives no huge
    /// pages (THP `never`) the copy still leaves the builder's buffers warm. A batch whose
    /// consumer drops it should rather come back through a [`ColumnPool`].
    pub fn packed(mut self) -> Self {
        self.pack = true;
        self
    }

    /// The table's schema.
    pub fn schema(&self) -> &SchemaRef {
        &self.schema
    }

    /// Complete rows so far.
    pub fn len(&self) -> usize {
        self.rows
    }

    /// Whether no row is complete.
    pub fn is_empty(&self) -> bool {
        self.rows == 0
    }

    /// Adds the row of the point that `ev` evaluated last (grid point `index`).
    pub fn push(&mut self, ev: &PointEvaluator<'_>, index: u64) {
        fill_row(
            self,
            ev.scenario(),
            index,
            ev.vars(),
            ev.analysis(),
            ev.detail(),
        );
        self.end_row();
    }

    /// Ends a row given by [`RowSink`] calls.
    pub fn end_row(&mut self) {
        if self.at != self.cols.len() && self.defect.is_none() {
            self.defect = Some(RowsError::RowLength {
                found: self.at,
                expected: self.cols.len(),
            });
        }
        // A short row is padded with nulls so that the columns keep one length.
        while self.at < self.cols.len() {
            self.null();
        }
        self.at = 0;
        self.rows += 1;
    }

    /// Records a field of kind `found` given to column `column` (the first defect is kept).
    fn mismatch(&mut self, column: usize, found: &'static str) {
        if self.defect.is_some() {
            return;
        }
        self.defect = Some(match self.schema.fields().get(column) {
            Some(f) => RowsError::TypeMismatch {
                column,
                name: f.name().clone(),
                expected: kind_of(f.data_type()),
                found,
            },
            None => RowsError::RowLength {
                found: column + 1,
                expected: self.cols.len(),
            },
        });
    }

    /// The next column, or `None` past the last (a defect, recorded).
    #[inline]
    fn next(&mut self) -> Option<&mut Column> {
        let at = self.at;
        if at >= self.cols.len() {
            self.mismatch(at, "extra");
            return None;
        }
        self.at += 1;
        self.cols.get_mut(at)
    }

    /// The rows so far as one batch; the builder is empty afterwards (with room for as many
    /// rows as it was made with).
    pub fn finish(&mut self) -> Result<RecordBatch, RowsError> {
        if self.at != 0 {
            self.end_row();
        }
        if let Some(e) = self.defect.take() {
            self.cols.iter_mut().for_each(Column::clear);
            self.rows = 0;
            return Err(e);
        }
        let rows = self.rows;
        let capacity = self.capacity;
        let pool = self.pool.as_deref();
        let arrays: Vec<ArrayRef> = if self.pack {
            self.kept_arrays(rows)
        } else {
            self.cols
                .iter_mut()
                .map(|c| c.take_array(rows, capacity, pool))
                .collect()
        };
        self.rows = 0;
        let options = RecordBatchOptions::new().with_row_count(Some(rows));
        Ok(RecordBatch::try_new_with_options(
            self.schema.clone(),
            arrays,
            &options,
        )?)
    }
}

/// The values of one column of a [`ColumnBuilder`]'s rows, borrowed (see
/// [`ColumnBuilder::finish_with`]): what an encoder reads instead of an Arrow array.
#[derive(Clone, Copy, Debug)]
pub enum ColumnValues<'a> {
    /// INT64, never null.
    Int(&'a [i64]),
    /// DOUBLE: NaN is a null (a stored value is never NaN, infinite or −0.0).
    Double(&'a [f64]),
    /// BOOLEAN: 0 false, 1 true, 2 null.
    Bool(&'a [u8]),
    /// UTF8: per row an id into `labels`, or [`ColumnValues::NULL_ID`] for a null.
    Str {
        /// Per row.
        ids: &'a [u32],
        /// The distinct strings.
        labels: &'a [Box<str>],
    },
}

impl ColumnValues<'_> {
    /// The id of a null string.
    pub const NULL_ID: u32 = NULL_ID;
}

impl ColumnBuilder {
    /// Hands the rows so far to `encode`, one [`ColumnValues`] per column in schema order (no
    /// Arrow array is built), then empties the builder, keeping its buffers. A defect of the
    /// row definition is returned instead (and the rows dropped), as by [`ColumnBuilder::finish`].
    pub fn finish_with<R>(
        &mut self,
        encode: impl FnOnce(usize, &mut dyn Iterator<Item = ColumnValues<'_>>) -> R,
    ) -> Result<R, RowsError> {
        if self.at != 0 {
            self.end_row();
        }
        let rows = self.rows;
        self.rows = 0;
        if let Some(e) = self.defect.take() {
            self.cols.iter_mut().for_each(Column::clear);
            return Err(e);
        }
        let r = encode(rows, &mut self.cols.iter().map(Column::values));
        self.cols.iter_mut().for_each(Column::clear);
        Ok(r)
    }
}

/// The bits of the one value of `v` where every value has the same bits (a null is NaN, so
/// an all-null column is constant too), else `None` (and for an empty `v`): stops at the
/// first value that differs.
pub(crate) fn constant_bits(v: &[f64]) -> Option<u64> {
    let bits = v.first()?.to_bits();
    v.iter().all(|x| x.to_bits() == bits).then_some(bits)
}

/// Whether `a` and `b` hold the same values bit for bit (a null, NaN, equals a null): the
/// first, middle and last values are compared before the rest, so that columns that differ
/// (most of them, at their first value) cost three comparisons each.
pub(crate) fn same_bits(a: &[f64], b: &[f64]) -> bool {
    let at = |v: &[f64], i: usize| v[i].to_bits();
    let n = a.len();
    n == b.len()
        && (n == 0
            || (at(a, 0) == at(b, 0)
                && at(a, n / 2) == at(b, n / 2)
                && at(a, n - 1) == at(b, n - 1)
                && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())))
}

/// The validity of a DOUBLE column's values (NaN is a null); `None` where none is null.
fn nan_nulls(v: &[f64]) -> Option<NullBuffer> {
    let valid = BooleanBuffer::collect_bool(v.len(), |i| !v[i].is_nan());
    (valid.count_set_bits() < v.len()).then(|| NullBuffer::new(valid))
}

fn new_column(t: &DataType, capacity: usize) -> Column {
    match t {
        DataType::Int64 => Column::Int(Vec::with_capacity(capacity)),
        DataType::Boolean => Column::Bool(Vec::with_capacity(capacity)),
        DataType::Utf8 => Column::Str {
            ids: Vec::with_capacity(capacity),
            labels: Vec::new(),
        },
        _ => Column::Double(Vec::with_capacity(capacity)),
    }
}

fn kind_of(t: &DataType) -> ColumnType {
    match t {
        DataType::Int64 => ColumnType::Int64,
        DataType::Boolean => ColumnType::Boolean,
        DataType::Utf8 => ColumnType::Utf8,
        _ => ColumnType::Double,
    }
}

impl Column {
    fn values(&self) -> ColumnValues<'_> {
        match self {
            Column::Int(v) => ColumnValues::Int(v),
            Column::Double(v) => ColumnValues::Double(v),
            Column::Bool(v) => ColumnValues::Bool(v),
            Column::Str { ids, labels } => ColumnValues::Str { ids, labels },
        }
    }

    fn clear(&mut self) {
        match self {
            Column::Int(v) => v.clear(),
            Column::Double(v) => v.clear(),
            Column::Bool(v) => v.clear(),
            Column::Str { ids, .. } => ids.clear(),
        }
    }

    /// The values as an Arrow array; the column starts again empty with `capacity` room (a
    /// DOUBLE column's buffer from `pool` when there is one).
    fn take_array(&mut self, rows: usize, capacity: usize, pool: Option<&ColumnPool>) -> ArrayRef {
        match self {
            Column::Int(v) => {
                let v = std::mem::replace(v, Vec::with_capacity(capacity));
                Arc::new(Int64Array::new(ScalarBuffer::from(v), None))
            }
            Column::Double(v) => {
                let fresh = match pool {
                    Some(p) => p.take(capacity),
                    None => Vec::with_capacity(capacity),
                };
                let v = std::mem::replace(v, fresh);
                let nulls = nan_nulls(&v[..rows]);
                Arc::new(Float64Array::new(ScalarBuffer::from(v), nulls))
            }
            Column::Bool(v) => {
                let values = BooleanBuffer::collect_bool(rows, |i| v[i] == 1);
                let valid = BooleanBuffer::collect_bool(rows, |i| v[i] != 2);
                let nulls = (valid.count_set_bits() < rows).then(|| NullBuffer::new(valid));
                v.clear();
                Arc::new(BooleanArray::new(values, nulls))
            }
            Column::Str { ids, labels } => {
                let mut offsets: Vec<i32> = Vec::with_capacity(rows + 1);
                let mut bytes: Vec<u8> = Vec::new();
                offsets.push(0);
                for &id in ids.iter() {
                    if let Some(l) = labels.get(id as usize) {
                        bytes.extend_from_slice(l.as_bytes());
                    }
                    // Labels are a few bytes and a batch a few thousand rows: far from i32.
                    offsets.push(i32::try_from(bytes.len()).unwrap_or(i32::MAX));
                }
                let valid = BooleanBuffer::collect_bool(rows, |i| ids[i] != NULL_ID);
                let nulls = (valid.count_set_bits() < rows).then(|| NullBuffer::new(valid));
                ids.clear();
                Arc::new(StringArray::new(
                    OffsetBuffer::new(ScalarBuffer::from(offsets)),
                    bytes.into(),
                    nulls,
                ))
            }
        }
    }
}

impl RowSink for ColumnBuilder {
    #[inline]
    fn int(&mut self, v: u64) {
        let Ok(x) = i64::try_from(v) else {
            if self.defect.is_none() {
                self.defect = Some(RowsError::IndexRange(v));
            }
            self.null();
            return;
        };
        let at = self.at;
        match self.next() {
            Some(Column::Int(c)) => c.push(x),
            Some(c) => {
                c.push_null();
                self.mismatch(at, "integer");
            }
            None => {}
        }
    }

    #[inline(always)]
    fn float(&mut self, v: f64) {
        // No NaN, no infinity (null) and no −0.0 (+0.0: −0 + 0 is +0).
        let v = if v.is_finite() { v + 0.0 } else { f64::NAN };
        // The sweep's case, inlined into the row definition: a DOUBLE column with room (the
        // builder was made for the chunk's rows). Everything else takes `float_slow`.
        if let Some(Column::Double(c)) = self.cols.get_mut(self.at) {
            if c.len() < c.capacity() {
                c.push(v);
                self.at += 1;
                return;
            }
        }
        self.float_slow(v);
    }

    #[inline(always)]
    fn bool(&mut self, b: bool) {
        if let Some(Column::Bool(c)) = self.cols.get_mut(self.at) {
            if c.len() < c.capacity() {
                c.push(u8::from(b));
                self.at += 1;
                return;
            }
        }
        self.bool_slow(b);
    }

    #[inline]
    fn raw(&mut self, s: &str) {
        let at = self.at;
        match self.next() {
            Some(Column::Str { ids, labels }) => {
                let id = match labels.iter().position(|l| **l == *s) {
                    Some(i) => i,
                    None => {
                        labels.push(s.into());
                        labels.len() - 1
                    }
                };
                ids.push(id as u32);
            }
            Some(c) => {
                c.push_null();
                self.mismatch(at, "string");
            }
            None => {}
        }
    }

    #[inline]
    fn null(&mut self) {
        let at = self.at;
        match self.next() {
            Some(Column::Int(c)) => {
                // INT64 (`index`) is never empty.
                c.push(0);
                self.mismatch(at, "empty");
            }
            Some(c) => c.push_null(),
            None => {}
        }
    }
}

impl ColumnBuilder {
    /// [`RowSink::float`] where the next column is not a DOUBLE column with room.
    #[cold]
    #[inline(never)]
    fn float_slow(&mut self, v: f64) {
        let at = self.at;
        match self.next() {
            Some(Column::Double(c)) => c.push(v),
            Some(c) => {
                c.push_null();
                self.mismatch(at, "float");
            }
            None => {}
        }
    }

    /// [`RowSink::bool`] where the next column is not a BOOLEAN column with room.
    #[cold]
    #[inline(never)]
    fn bool_slow(&mut self, b: bool) {
        let at = self.at;
        match self.next() {
            Some(Column::Bool(c)) => c.push(u8::from(b)),
            Some(c) => {
                c.push_null();
                self.mismatch(at, "boolean");
            }
            None => {}
        }
    }
}

impl Column {
    #[inline]
    fn push_null(&mut self) {
        match self {
            Column::Int(v) => v.push(0),
            Column::Double(v) => v.push(f64::NAN),
            Column::Bool(v) => v.push(2),
            Column::Str { ids, .. } => ids.push(NULL_ID),
        }
    }
}

/// The table rows of the given grid indices, in the given order (duplicates kept), as batches
/// of at most `batch_rows` rows (one thread; the sweep engine runs the parallel case).
/// Indices outside the grid are an error naming the first.
pub fn evaluate_indices(
    scenario: &Scenario,
    indices: &[u64],
    batch_rows: usize,
) -> Result<Vec<RecordBatch>, EvaluateError> {
    evaluate_indices_until(scenario, indices, batch_rows, &|| false)
}

/// [`evaluate_indices`], asking `stop` after every point and between its robust perturbations
/// ([`PointEvaluator::with_stop`]): once it says true the evaluation ends with
/// [`EvaluateError::Stopped`] (an interrupted interactive caller).
pub fn evaluate_indices_until(
    scenario: &Scenario,
    indices: &[u64],
    batch_rows: usize,
    stop: &(dyn Fn() -> bool + Sync),
) -> Result<Vec<RecordBatch>, EvaluateError> {
    if let Some(&bad) = indices.iter().find(|&&i| i >= scenario.len()) {
        return Err(EvaluateError::OutsideGrid {
            index: bad,
            len: scenario.len(),
        });
    }
    let batch_rows = batch_rows.max(1);
    let mut ev = PointEvaluator::new(scenario).with_stop(stop);
    let mut b = ColumnBuilder::new(scenario, batch_rows.min(indices.len())).packed();
    let mut out = Vec::with_capacity(indices.len().div_ceil(batch_rows));
    for chunk in indices.chunks(batch_rows) {
        for &i in chunk {
            ev.evaluate(i);
            if stop() {
                return Err(EvaluateError::Stopped);
            }
            b.push(&ev, i);
        }
        out.push(b.finish()?);
    }
    if out.is_empty() {
        out.push(b.finish()?);
    }
    Ok(out)
}

/// Why [`evaluate_indices`] failed.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum EvaluateError {
    /// An index outside the grid.
    #[error("index {index} is outside the grid, which has {len} point(s): indices 0..={}", len.saturating_sub(1))]
    OutsideGrid {
        /// The index.
        index: u64,
        /// The grid's length.
        len: u64,
    },
    /// The batch could not be built.
    #[error(transparent)]
    Rows(#[from] RowsError),
    /// The caller asked the evaluation to stop.
    #[error("the evaluation was stopped before it was complete")]
    Stopped,
}

/// The type of column `name` of a best list: `rank` and `index` INT64, `on_border` UTF8,
/// `refined` BOOLEAN, any other the type of the main table's column of that name.
fn best_column_type(scenario: &Scenario, main: &[(String, ColumnType)], name: &str) -> ColumnType {
    match name {
        "rank" | "index" => ColumnType::Int64,
        "on_border" => ColumnType::Utf8,
        "refined" => ColumnType::Boolean,
        _ => match main.iter().position(|(n, _)| n == name) {
            Some(p) => main[p].1,
            None => column_type(scenario, usize::MAX, name),
        },
    }
}

/// The best list as one Arrow batch, from its CSV (the text `sweep` writes,
/// [`select::best_csv`](crate::run::select::best_csv)): the same columns in the same order, with
/// the types of `best_column_type`; an empty field is a null, and every double is the value its text
/// parses to (the CSV's text is the shortest that round-trips, so nothing is lost).
pub fn best_table(scenario: &Scenario, csv: &[u8]) -> Result<RecordBatch, RowsError> {
    let mut reader = csv::ReaderBuilder::new().has_headers(true).from_reader(csv);
    let main = columns(scenario);
    let names: Vec<String> = reader
        .headers()
        .map_err(|e| RowsError::BestList(e.to_string()))?
        .iter()
        .map(str::to_owned)
        .collect();
    let types: Vec<ColumnType> = names
        .iter()
        .map(|n| best_column_type(scenario, &main, n))
        .collect();
    let fields: Vec<Field> = names
        .iter()
        .zip(&types)
        .map(|(n, t)| Field::new(n.clone(), t.data_type(), true))
        .collect();
    let mut b = ColumnBuilder::with_schema(Arc::new(Schema::new(fields)), 0);
    for record in reader.records() {
        let record = record.map_err(|e| RowsError::BestList(e.to_string()))?;
        for ((field, t), name) in record.iter().zip(&types).zip(&names) {
            let bad = || RowsError::BestList(format!("column `{name}`: cannot read {field:?}"));
            match t {
                _ if field.is_empty() => b.null(),
                ColumnType::Int64 => b.int(field.parse().map_err(|_| bad())?),
                ColumnType::Double => b.float(field.parse().map_err(|_| bad())?),
                ColumnType::Utf8 => b.raw(field),
                ColumnType::Boolean => b.bool(match field {
                    "true" => true,
                    "false" => false,
                    _ => return Err(bad()),
                }),
            }
        }
        b.end_row();
    }
    b.finish()
}
