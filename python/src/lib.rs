//! `graspopt._native`: the Python binding of the graspopt library (re-exported by the package
//! `graspopt`, see `graspopt/__init__.py`). It is glue only: every number comes from the
//! library, through the same functions as the command line (`graspopt::present::report::analyze_report`
//! for `analyze`, `graspopt::run::sweep::run_table` for `sweep`, `graspopt::run::columns` for the tables,
//! `graspopt::run::select` for the best list), so Python and the CLI give the same values.
//! Units and frames are the library's (SI; points and angles in Σb), see `docs/conventions.md`.
//!
//! Tables leave through the Arrow PyCapsule stream interface (`__arrow_c_stream__`) built on
//! arrow's own `FFI_ArrowArrayStream`: pyarrow, polars and pandas take the record batches
//! without a copy, and the package imports none of them. The `pyo3-arrow` crate would do the
//! same with a dozen more crates (arrow-cast, chrono-tz, numpy, …) for about thirty lines here.
//!
//! Evaluation runs on a thread of its own while the calling thread waits with the GIL
//! released and looks for signals every [`SIGNAL_POLL`]; on Ctrl-C it asks the library to
//! stop (`Progress::stop_requested`, asked before every point), waits for the workers and
//! raises `KeyboardInterrupt`.

use std::num::NonZeroUsize;
use std::panic::AssertUnwindSafe;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::time::Duration;

use arrow_array::ffi_stream::FFI_ArrowArrayStream;
use arrow_array::{RecordBatch, RecordBatchIterator};
use arrow_schema::ffi::FFI_ArrowSchema;
use arrow_schema::{ArrowError, Schema, SchemaRef};
use graspopt::run::columns::EvaluateError;
use graspopt::run::sweep::{Progress, Shard, SweepOptions};
use pyo3::exceptions::{
    PyIndexError, PyMemoryError, PyOSError, PyOverflowError, PyRuntimeError, PyUserWarning,
    PyValueError,
};
use pyo3::prelude::*;
use pyo3::types::{PyCapsule, PyString};

pyo3::create_exception!(
    graspopt,
    ScenarioError,
    PyValueError,
    "A scenario that cannot be used. The message is the command line's: the file (`<string>` \
     for `loads`), the field path (such as `finger[1].contact.curvature`) and the value."
);

/// How often the waiting thread looks for signals (Ctrl-C).
const SIGNAL_POLL: Duration = Duration::from_millis(50);

/// Rows per record batch of `evaluate` (a sweep's batches hold
/// `graspopt::run::sweep::TABLE_CHUNK_ROWS`).
const EVALUATE_BATCH_ROWS: usize = 8192;

// ---------------------------------------------------------------------------------------------
// Tables

/// A table of evaluated grid points (or a best list): Arrow record batches in memory.
///
/// Export it with ``pyarrow.table(t)`` (or ``t.to_arrow()``), ``polars.DataFrame(t)`` or
/// ``t.to_pandas()``: it
/// implements the Arrow PyCapsule stream interface (``__arrow_c_stream__``), and every export is
/// a fresh stream over the same buffers (shared, not copied). Columns, types and values are
/// those of the Parquet output of ``graspopt sweep``.
#[pyclass(frozen, module = "graspopt", name = "Table")]
struct Table {
    schema: SchemaRef,
    batches: Vec<RecordBatch>,
    rows: usize,
}

impl Table {
    fn new(schema: SchemaRef, batches: Vec<RecordBatch>) -> Table {
        let rows = batches.iter().map(RecordBatch::num_rows).sum();
        Table {
            schema,
            batches,
            rows,
        }
    }
}

/// Whether two schemas have the same columns (names, types, nullability), whatever their
/// metadata.
fn same_columns(a: &Schema, b: &Schema) -> bool {
    a.fields().len() == b.fields().len()
        && a.fields().iter().zip(b.fields()).all(|(x, y)| {
            x.name() == y.name()
                && x.data_type() == y.data_type()
                && x.is_nullable() == y.is_nullable()
        })
}

#[pymethods]
impl Table {
    /// The column names, in order (a new list each call).
    #[getter]
    fn column_names(&self) -> Vec<String> {
        self.schema
            .fields()
            .iter()
            .map(|f| f.name().clone())
            .collect()
    }

    /// The number of rows.
    fn __len__(&self) -> usize {
        self.rows
    }

    fn __repr__(&self) -> String {
        format!(
            "<graspopt.Table: {} rows, {} columns>",
            self.rows,
            self.schema.fields().len()
        )
    }

    /// The Arrow PyCapsule stream interface: a new ``arrow_array_stream`` capsule on every
    /// call. A ``requested_schema`` other than the table's own raises ``ValueError`` (no casts
    /// are offered).
    #[pyo3(signature = (requested_schema=None))]
    fn __arrow_c_stream__<'py>(
        &self,
        py: Python<'py>,
        requested_schema: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyCapsule>> {
        if let Some(requested) = requested_schema.filter(|r| !r.is_none()) {
            let capsule = requested.cast::<PyCapsule>()?;
            let ptr = capsule.pointer_checked(Some(c"arrow_schema"))?;
            // SAFETY: a capsule named `arrow_schema` holds an `ArrowSchema` struct (the Arrow
            // PyCapsule interface), alive while the capsule is; it is only read here (its
            // owner, the capsule, keeps the release callback).
            #[allow(unsafe_code)]
            let ffi = unsafe { &*(ptr.as_ptr() as *const FFI_ArrowSchema) };
            let wanted = Schema::try_from(ffi).map_err(|e| {
                PyValueError::new_err(format!("requested_schema is not a schema: {e}"))
            })?;
            if !same_columns(&wanted, &self.schema) {
                return Err(PyValueError::new_err(format!(
                    "requested_schema differs from the table's schema (no casts are offered): \
                     requested {wanted}, the table has {}",
                    self.schema
                )));
            }
        }
        let reader = RecordBatchIterator::new(
            self.batches.clone().into_iter().map(Ok::<_, ArrowError>),
            self.schema.clone(),
        );
        PyCapsule::new_with_value(
            py,
            FFI_ArrowArrayStream::new(Box::new(reader)),
            c"arrow_array_stream",
        )
    }

    /// The Arrow PyCapsule schema interface: an ``arrow_schema`` capsule of the table's schema.
    fn __arrow_c_schema__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyCapsule>> {
        let ffi = FFI_ArrowSchema::try_from(self.schema.as_ref())
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        PyCapsule::new_with_value(py, ffi, c"arrow_schema")
    }

    /// The table as a ``pyarrow.Table`` (pyarrow is imported only now), sharing the buffers.
    ///
    /// The same table as ``pyarrow.table(t)``, without the import of pandas that the first
    /// ``pyarrow.table()`` of a process makes where pandas is installed (pyarrow asks whether
    /// its argument is a DataFrame before it reads the stream: 0.2–0.5 s).
    fn to_arrow<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        let pyarrow = slf.py().import("pyarrow")?;
        let reader = pyarrow.getattr("RecordBatchReader")?;
        // `RecordBatchReader.from_stream` came with pyarrow 15; pyarrow 14 reads the
        // PyCapsule stream through `table()` only.
        if reader.hasattr("from_stream")? {
            reader
                .call_method1("from_stream", (slf,))?
                .call_method0("read_all")
        } else {
            pyarrow.call_method1("table", (slf,))
        }
    }

    /// The table as a ``pandas.DataFrame`` (through pyarrow, which is imported only now; pandas
    /// copies the values into its own arrays).
    fn to_pandas<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        Self::to_arrow(slf)?.call_method0("to_pandas")
    }
}

// ---------------------------------------------------------------------------------------------
// Scenarios

/// A parsed and validated scenario (the TOML format of ``docs/scenario.md``).
///
/// Make one with ``graspopt.load(path)`` or ``graspopt.loads(text)``.
#[pyclass(frozen, module = "graspopt", name = "Scenario")]
struct Scenario {
    inner: Arc<graspopt::Scenario>,
}

/// Parses `text`; `file` names it in messages (and warnings).
fn parse(py: Python<'_>, file: &str, text: &str) -> PyResult<Scenario> {
    let inner = graspopt::Scenario::from_toml(text)
        .map_err(|e| ScenarioError::new_err(format!("{file}: {}", with_causes(&e))))?;
    for w in &inner.warnings {
        let message = std::ffi::CString::new(format!("{file}: {w}"))
            .unwrap_or_else(|_| c"a scenario warning (with a NUL byte)".to_owned());
        PyErr::warn(py, py.get_type::<PyUserWarning>().as_any(), &message, 1)?;
    }
    Ok(Scenario {
        inner: Arc::new(inner),
    })
}

/// The error's message followed by each cause that the message does not already show (as the
/// command line prints it).
fn with_causes(e: &dyn std::error::Error) -> String {
    let mut msg = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        let text = c.to_string();
        if !msg.contains(&text) {
            msg.push_str(": ");
            msg.push_str(&text);
        }
        cause = c.source();
    }
    msg
}

/// Reads and validates the scenario file ``path`` (a ``str`` or ``os.PathLike``).
///
/// Raises ``OSError`` (``FileNotFoundError``, …) when the file cannot be read and
/// ``ScenarioError`` (a ``ValueError``) when it is not a valid scenario; the message names
/// the file, the field and the value. Scenario warnings (an unused sweep variable, say) are
/// issued as ``UserWarning``.
#[pyfunction]
fn load(py: Python<'_>, path: PathBuf) -> PyResult<Scenario> {
    let bytes = std::fs::File::open(&path)
        .and_then(graspopt::scenario::raw::read_scenario_bytes)
        .map_err(|e| {
            // OSError(errno, strerror, filename): Python picks the subclass from errno.
            let strerror = e.to_string();
            let filename = path.display().to_string();
            match e.raw_os_error() {
                Some(errno) => PyOSError::new_err((errno, strerror, filename)),
                None => PyOSError::new_err(format!("{filename}: {strerror}")),
            }
        })?;
    let file = path.display().to_string();
    let text = graspopt::scenario::raw::scenario_text(bytes)
        .map_err(|e| ScenarioError::new_err(format!("{file}: {e}")))?;
    parse(py, &file, &text)
}

/// Parses and validates scenario TOML text. Messages name the file ``<string>``.
///
/// Raises ``ScenarioError`` (a ``ValueError``) when it is not a valid scenario.
#[pyfunction]
fn loads(py: Python<'_>, text: &str) -> PyResult<Scenario> {
    parse(py, "<string>", text)
}

/// Asks a running sweep or evaluation to stop.
#[derive(Default)]
struct StopFlag(AtomicBool);

impl StopFlag {
    fn requested(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
}

impl Progress for StopFlag {
    fn advance(&self, _n: u64) {}

    fn stop_requested(&self) -> bool {
        self.requested()
    }
}

/// The result of the evaluating thread: its value, or the panic it died of.
type Outcome<T> = std::thread::Result<T>;

/// A one-value channel that the waiting thread can wait on with a timeout (a `Mutex` and a
/// `Condvar`: an `mpsc::Receiver` is not `Sync`, so a GIL-free closure could not borrow it).
struct Slot<T> {
    value: Mutex<Option<Outcome<T>>>,
    ready: Condvar,
}

impl<T> Slot<T> {
    fn put(&self, v: Outcome<T>) {
        *self.value.lock().unwrap_or_else(|e| e.into_inner()) = Some(v);
        self.ready.notify_all();
    }

    /// The value, waiting at most `timeout` for it (or until it comes, with `None`).
    fn wait(&self, timeout: Option<Duration>) -> Option<Outcome<T>> {
        let mut guard = self.value.lock().unwrap_or_else(|e| e.into_inner());
        loop {
            if let Some(v) = guard.take() {
                return Some(v);
            }
            match timeout {
                Some(t) => {
                    let (g, r) = self
                        .ready
                        .wait_timeout(guard, t)
                        .unwrap_or_else(|e| e.into_inner());
                    guard = g;
                    if r.timed_out() {
                        return guard.take();
                    }
                }
                None => guard = self.ready.wait(guard).unwrap_or_else(|e| e.into_inner()),
            }
        }
    }
}

/// Runs `work` on a thread of its own while this thread waits with the GIL released, looking
/// for signals every [`SIGNAL_POLL`]. On a signal whose handler raises (Ctrl-C:
/// `KeyboardInterrupt`), the stop flag is set, the work is awaited (the library stops within a
/// point per worker) and the handler's exception returned.
fn interruptible<T: Send>(py: Python<'_>, work: impl FnOnce(&StopFlag) -> T + Send) -> PyResult<T> {
    let stop = StopFlag::default();
    let slot = Slot {
        value: Mutex::new(None),
        ready: Condvar::new(),
    };
    let outcome = std::thread::scope(|s| {
        s.spawn(|| slot.put(std::panic::catch_unwind(AssertUnwindSafe(|| work(&stop)))));
        loop {
            if let Some(v) = py.detach(|| slot.wait(Some(SIGNAL_POLL))) {
                return Ok(v);
            }
            if let Err(e) = py.check_signals() {
                stop.0.store(true, Ordering::Relaxed);
                let _ = py.detach(|| slot.wait(None));
                return Err(e);
            }
        }
    })?;
    outcome.map_err(|_| {
        PyRuntimeError::new_err("graspopt: the evaluation failed with an internal error (a panic)")
    })
}

/// A flag argument by its truth value (`bool(obj)`; absent: false), as Python's own flags take
/// `1` or `numpy.True_` as well as `True`.
fn flag(obj: Option<&Bound<'_, PyAny>>) -> PyResult<bool> {
    obj.map_or(Ok(false), |o| o.is_truthy())
}

/// A grid index from any object with `__index__`: `IndexError` outside `0..len`.
fn grid_index(item: &Bound<'_, PyAny>, len: u64) -> PyResult<u64> {
    let outside = |shown: String| {
        PyIndexError::new_err(format!(
            "index {shown} is outside the grid, which has {len} point(s): indices 0..={}",
            len.saturating_sub(1)
        ))
    };
    match item.extract::<i64>() {
        Ok(i) if i >= 0 && (i as u64) < len => Ok(i as u64),
        Ok(i) => Err(outside(i.to_string())),
        Err(e) if e.is_instance_of::<PyOverflowError>(item.py()) => Err(outside(
            item.str()
                .map_or_else(|_| "?".to_owned(), |s| s.to_string()),
        )),
        Err(e) => Err(e),
    }
}

/// The worker threads of `threads=` (None: all cores), from any object with `__index__`: a
/// count below 1 or above the most is `ValueError` however large (a negative one, or one
/// past 64 bits, was the `OverflowError` of a conversion to an unsigned integer).
fn thread_count(threads: Option<&Bound<'_, PyAny>>) -> PyResult<Option<NonZeroUsize>> {
    let Some(obj) = threads.filter(|o| !o.is_none()) else {
        return Ok(None);
    };
    let most = graspopt::run::sweep::MAX_THREADS;
    let t: i128 = match obj.extract::<i64>() {
        Ok(t) => i128::from(t),
        Err(e) if e.is_instance_of::<PyOverflowError>(obj.py()) => {
            // Past 64 bits: below 1 or above the most by its sign.
            return Err(PyValueError::new_err(if obj.lt(0)? {
                format!("threads must be at least 1 (or None: all cores) (got {obj})")
            } else {
                format!("threads must be at most {most} (got {obj})")
            }));
        }
        Err(e) => return Err(e),
    };
    if t < 1 {
        return Err(PyValueError::new_err(format!(
            "threads must be at least 1 (or None: all cores) (got {t})"
        )));
    }
    match usize::try_from(t) {
        Ok(t) if t <= most => Ok(NonZeroUsize::new(t)),
        _ => Err(PyValueError::new_err(format!(
            "threads must be at most {most} (got {t})"
        ))),
    }
}

/// `MemoryError` where the table of `rows` rows of `scenario` could not be held: its least
/// size ([`graspopt::run::columns::table_bytes`]) is asked of the allocator (and given back at
/// once) before any point is evaluated. The batches themselves are allocated as they fill, by
/// Arrow, which aborts the process when an allocation fails; asking first turns the usual case,
/// a table far larger than the memory, into an exception.
fn reserve_table(scenario: &graspopt::Scenario, rows: u64, what: &str) -> PyResult<()> {
    let bytes = graspopt::run::columns::table_bytes(scenario, rows);
    let fits = usize::try_from(bytes)
        .ok()
        .is_some_and(|b| Vec::<u8>::new().try_reserve_exact(b).is_ok());
    if fits {
        return Ok(());
    }
    Err(PyMemoryError::new_err(format!(
        "{what}: the table of {rows} rows needs at least {:.3} GiB, which cannot be allocated; \
         take part of it (shard=\"K/N\", fewer indices) or write it to a file \
         (graspopt sweep FILE -o OUT.parquet)",
        bytes as f64 / f64::from(1u32 << 30)
    )))
}

/// A library failure that is not the caller's (it should not happen).
fn internal(e: &dyn std::error::Error) -> PyErr {
    PyRuntimeError::new_err(format!("graspopt: {}", with_causes(e)))
}

#[pymethods]
impl Scenario {
    /// The scenario's ``name``.
    #[getter]
    fn name(&self) -> String {
        self.inner.name.clone()
    }

    /// The number of grid points (1 without ``[sweep]``).
    #[getter]
    fn size(&self) -> u64 {
        self.inner.len()
    }

    /// The sweep variables' names, in grid order (the last varies fastest).
    #[getter]
    fn variables(&self) -> Vec<String> {
        self.inner
            .grid
            .vars
            .iter()
            .map(|v| v.name.clone())
            .collect()
    }

    /// The table's column names (the CSV header; the same for Parquet and Python tables).
    #[getter]
    fn columns(&self) -> Vec<String> {
        graspopt::run::row::header(&self.inner)
    }

    fn __repr__(&self) -> String {
        format!(
            "<graspopt.Scenario {:?}: {} grid point(s), variables {:?}>",
            self.inner.name,
            self.inner.len(),
            self.variables()
        )
    }

    /// Analyses grid point ``index`` and returns the report as a dict: the same as
    /// ``json.loads`` of ``graspopt analyze FILE --format json --index INDEX`` (with
    /// ``--verify`` / ``--detail``), so keys, lists, ``None`` for null and floats are equal.
    /// It always carries ``index`` and ``point`` (the variables' values).
    ///
    /// ``verify`` adds the exact-energy check (``verify.max_rel_diff``); ``detail`` the derived
    /// analyses; either takes any object with a truth value (``1``, ``numpy.True_``), as Python's
    /// own flags do. Raises ``IndexError`` for an index outside the grid. The GIL is released
    /// while the point is evaluated; Ctrl-C raises ``KeyboardInterrupt`` (within one of the
    /// placements of a ``[select] robust`` score).
    #[pyo3(
        signature = (index=None, verify=None, detail=None),
        text_signature = "($self, index=0, verify=False, detail=False)"
    )]
    fn analyze<'py>(
        &self,
        py: Python<'py>,
        index: Option<&Bound<'py, PyAny>>,
        verify: Option<&Bound<'py, PyAny>>,
        detail: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let verify = flag(verify)?;
        let detail = flag(detail)?;
        let index = match index {
            Some(i) => grid_index(i, self.inner.len())?,
            None => 0,
        };
        let scenario = &*self.inner;
        // On a thread of its own, as the sweeps: Ctrl-C stops a long point (a robust score of
        // thousands of perturbations) within one perturbation.
        let json = interruptible(py, |stop| {
            let stop = || stop.requested();
            let report = graspopt::present::report::analyze_report(
                scenario,
                index,
                verify,
                detail,
                Some(&stop),
            );
            serde_json::to_string(&report)
        })?
        .map_err(|e| internal(&e))?;
        py.import("json")?
            .call_method1("loads", (PyString::new(py, &json),))
    }

    /// Evaluates every grid point (of the shard ``"K/N"``: rows ⌊K·n/N⌋ to ⌊(K+1)·n/N⌋, K
    /// from 0) in parallel on ``threads`` worker threads (None: all cores) and returns the
    /// ``Table``, in index order. Its columns, types and values are those of
    /// ``graspopt sweep --format parquet``, for any thread count.
    ///
    /// The GIL is released while the points are evaluated; Ctrl-C stops the sweep and raises
    /// ``KeyboardInterrupt``. Raises ``MemoryError``, before any point is evaluated, where the
    /// table cannot be allocated.
    #[pyo3(signature = (threads=None, shard=None))]
    fn sweep(
        &self,
        py: Python<'_>,
        threads: Option<&Bound<'_, PyAny>>,
        shard: Option<&str>,
    ) -> PyResult<Table> {
        let shard = match shard {
            None => Shard::ALL,
            Some(s) => s.parse::<Shard>().map_err(|_| {
                PyValueError::new_err(format!(
                    "shard {s:?}: expected \"K/N\" with 0 <= K < N (e.g. \"0/4\")"
                ))
            })?,
        };
        let opts = SweepOptions {
            threads: thread_count(threads)?,
            shard,
            skip: 0,
            csv: false,
            top: 0,
            rows: true,
        };
        let scenario = &*self.inner;
        let range = shard.range(scenario.len());
        reserve_table(scenario, range.end - range.start, "sweep")?;
        let batches = interruptible(py, |stop| {
            let mut batches: Vec<RecordBatch> = Vec::new();
            graspopt::run::sweep::run_table(scenario, &opts, &mut batches, stop).map(|_| batches)
        })?
        .map_err(|e| internal(&e))?;
        Ok(Table::new(
            graspopt::run::columns::schema(scenario),
            batches,
        ))
    }

    /// Evaluates the grid points ``indices`` (an iterable of ints or anything with
    /// ``__index__``, such as NumPy integers) in the given order, duplicates kept, and returns
    /// their ``Table`` (the columns of ``sweep``). An empty iterable gives a table of zero rows.
    ///
    /// Raises ``IndexError`` for an index outside the grid (negative indices too: they are not
    /// counted from the end), and ``MemoryError``, before any point is evaluated, where the
    /// table cannot be allocated. The GIL is released while the points are evaluated; Ctrl-C
    /// raises ``KeyboardInterrupt``.
    fn evaluate(&self, py: Python<'_>, indices: &Bound<'_, PyAny>) -> PyResult<Table> {
        let len = self.inner.len();
        // Collected with fallible growth (`range(10**12)` aborted the process when the vector
        // could not grow: MemoryError instead) and Ctrl-C honoured while a long iterable runs.
        let mut list: Vec<u64> = Vec::new();
        for (k, item) in indices.try_iter()?.enumerate() {
            if list.len() == list.capacity() {
                list.try_reserve(list.len().max(1024)).map_err(|_| {
                    PyMemoryError::new_err(format!(
                        "evaluate: no memory for more than {} indices",
                        list.len()
                    ))
                })?;
            }
            list.push(grid_index(&item?, len)?);
            if k % 65536 == 65535 {
                py.check_signals()?;
            }
        }
        let indices = list;
        let scenario = &*self.inner;
        reserve_table(scenario, indices.len() as u64, "evaluate")?;
        let batches = interruptible(py, |stop| {
            graspopt::run::columns::evaluate_indices_until(
                scenario,
                &indices,
                EVALUATE_BATCH_ROWS,
                &|| stop.requested(),
            )
        })?
        .map_err(|e| match e {
            EvaluateError::OutsideGrid { index, len } => PyIndexError::new_err(format!(
                "index {index} is outside the grid, which has {len} point(s): indices 0..={}",
                len.saturating_sub(1)
            )),
            e => internal(&e),
        })?;
        Ok(Table::new(
            graspopt::run::columns::schema(scenario),
            batches,
        ))
    }

    /// Sweeps the whole grid and returns the best list as ``graspopt sweep`` writes it to
    /// ``<name>.best.csv``: ``rank`` first, ranked by the ``[select]`` objective, refined where
    /// ``refine = true`` (with the column ``refined``), then ``on_border`` (the variables at the
    /// first or last value of their grid, joined by ``;``) and, with ``distinct``,
    /// ``steps_to_better``. ``rank`` and ``index`` are int64, ``on_border`` a string, the other
    /// columns typed as in the sweep's table.
    ///
    /// Raises ``ValueError`` when the scenario has no ``[select]`` table. The GIL is released
    /// meanwhile; Ctrl-C raises ``KeyboardInterrupt``.
    #[pyo3(signature = (threads=None))]
    fn best(&self, py: Python<'_>, threads: Option<&Bound<'_, PyAny>>) -> PyResult<Table> {
        if self.inner.select.is_none() {
            return Err(PyValueError::new_err(format!(
                "{}: best() needs a [select] table: without one there is no best list",
                self.inner.name
            )));
        }
        let threads = thread_count(threads)?;
        let scenario = &*self.inner;
        let batch = interruptible(
            py,
            |stop| -> Result<RecordBatch, Box<dyn std::error::Error + Send + Sync>> {
                let list = graspopt::run::select::best_list_of_grid(scenario, threads, stop)?;
                let csv = graspopt::run::select::best_csv(scenario, &list);
                Ok(graspopt::run::columns::best_table(scenario, &csv)?)
            },
        )?
        .map_err(|e| internal(e.as_ref()))?;
        Ok(Table::new(batch.schema(), vec![batch]))
    }
}

/// The extension module, re-exported by the package `graspopt`.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", graspopt::VERSION)?;
    m.add("ScenarioError", m.py().get_type::<ScenarioError>())?;
    m.add_class::<Scenario>()?;
    m.add_class::<Table>()?;
    m.add_function(wrap_pyfunction!(load, m)?)?;
    m.add_function(wrap_pyfunction!(loads, m)?)?;
    Ok(())
}
