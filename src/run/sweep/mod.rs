//! The sweep engine: every grid point evaluated in parallel, rows streamed in index order,
//! the best poses kept in a bounded heap.
//!
//! Points are cut into chunks of consecutive indices. Every rayon worker (one
//! [`PointEvaluator`] each) takes the next chunk, evaluates it and formats its CSV rows; the
//! calling thread writes the chunks in index order from a reorder buffer (`reorder.rs`), and a worker never
//! runs more than a small window of chunks ahead of the writer. Memory is bounded by that
//! window whatever the grid size, and every row depends on its index only, so the output is
//! byte-identical for any thread count.
//!
//! Sharding: `--shard K/N` runs the contiguous index range
//! `[⌊K·len/N⌋, ⌊(K+1)·len/N⌋)`; rows keep their global `index`, so the shards' rows
//! concatenated in K order are the full run.
//!
//! Selection ranks points with status `ok` by the smallest eigenvalue of `D·H·D`; ties keep
//! index order. The engine keeps the `top` best ([`TopK`]); the best list's own rules
//! (`distinct`, `on_border`, refinement) are applied to them afterwards by [`select`](crate::run::select).
//!
//! The engine opens no file and draws nothing: the caller hands in the row sink (any
//! [`Write`] for CSV text with [`run`], a [`TableSink`] for Arrow batches with [`run_table`])
//! and a [`Progress`] handle, and a resumed run ([`SweepOptions::skip`]) starts after the rows
//! a killed run already wrote (see [`crate::run::resume`]). Both kinds of rows follow the one row
//! definition of [`crate::run::row::fill_row`]: CSV text is formatted into byte buffers, Arrow
//! columns are built by a [`ColumnBuilder`] per worker and turned, still in the worker, into
//! what the sink takes by a [`ChunkEncoder`]: one Arrow batch per chunk ([`run_table`]), or
//! the chunk's Parquet pages, encoded and compressed ([`run_encoded`] with
//! [`ParquetChunks`](crate::run::parquet_out::ParquetChunks)), so that the writer thread only
//! appends bytes.

use crate::model::status::Status;
use crate::run::columns::{ColumnBuilder, ColumnPool, RowsError};
use crate::run::point::PointEvaluator;
use crate::run::row::write_row;
use crate::scenario::Scenario;
use std::cmp::{Ordering, Reverse};
use std::collections::BinaryHeap;
use std::io::Write;
use std::num::NonZeroUsize;
use std::ops::Range;
use std::path::Path;
use std::str::FromStr;
use std::sync::atomic::{AtomicU64, Ordering as AtomicOrdering};
use std::sync::Mutex;
use thiserror::Error;

pub use arrow_array::RecordBatch;

/// A `--shard K/N` that does not parse or is out of range.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("--shard {given}: expected K/N with 0 ≤ K < N (e.g. 0/4)")]
pub struct ShardError {
    /// What was given.
    pub given: String,
}

/// The file format of the sweep table.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TableFormat {
    /// CSV text.
    Csv,
    /// Apache Parquet.
    Parquet,
}

impl TableFormat {
    /// The file extension.
    pub fn extension(self) -> &'static str {
        match self {
            TableFormat::Csv => "csv",
            TableFormat::Parquet => "parquet",
        }
    }

    /// The format the end of a path's file name names (`.csv`, `.parquet`; any case), if any.
    /// The whole name counts, so `.parquet` (which [`Path::extension`] sees as a stem without
    /// an extension) ends in `.parquet` as the contract says.
    pub fn of_path(path: &Path) -> Option<TableFormat> {
        let name = path.file_name()?.to_str()?.to_ascii_lowercase();
        [TableFormat::Csv, TableFormat::Parquet]
            .into_iter()
            .find(|f| {
                name.strip_suffix(f.extension())
                    .is_some_and(|stem| stem.ends_with('.'))
            })
    }
}

/// Part K of N of a grid (0-based).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// This part.
    pub k: u64,
    /// Number of parts.
    pub n: u64,
}

impl FromStr for Shard {
    type Err = ShardError;

    /// Parses `K/N` (0-based K, spaces around the numbers allowed).
    fn from_str(s: &str) -> Result<Shard, ShardError> {
        let err = || ShardError {
            given: s.to_owned(),
        };
        let (k, n) = s.split_once('/').ok_or_else(err)?;
        let (k, n): (u64, u64) = (
            k.trim().parse().map_err(|_| err())?,
            n.trim().parse().map_err(|_| err())?,
        );
        if n == 0 || k >= n {
            return Err(err());
        }
        Ok(Shard { k, n })
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.k, self.n)
    }
}

impl Shard {
    /// The whole grid.
    pub const ALL: Shard = Shard { k: 0, n: 1 };

    /// The index range of this part of a grid of `len` points.
    pub fn range(&self, len: u64) -> Range<u64> {
        let at = |k: u64| ((k as u128 * len as u128) / self.n as u128) as u64;
        at(self.k)..at(self.k + 1)
    }
}

/// How to run a sweep.
#[derive(Clone, Copy, Debug)]
pub struct SweepOptions {
    /// Worker threads (None: all cores).
    pub threads: Option<NonZeroUsize>,
    /// The part of the grid to run.
    pub shard: Shard,
    /// Rows of the shard already written by an earlier, killed run: evaluation starts at
    /// the shard's first index plus `skip` (0 for a fresh run).
    pub skip: u64,
    /// Format CSV rows (off for `--no-csv`). [`run_table`] builds its rows whatever this says.
    pub csv: bool,
    /// How many ranked points to keep (0 without `[select]`): the best list's `top`, or the
    /// candidates of `distinct` ([`candidate_capacity`](crate::run::select::candidate_capacity)).
    pub top: usize,
    /// Keep each ranked point's CSV row (true), or its index and scores only (false, with
    /// `distinct`, whose many candidates would otherwise copy a row each: the rows of the few
    /// points that enter the list are written by [`best_list`](crate::run::select::best_list)).
    pub rows: bool,
}

/// One ranked point.
#[derive(Clone, Debug, PartialEq)]
pub struct Ranked {
    /// Grid index.
    pub index: u64,
    /// Weighted λ_min.
    pub score: f64,
    /// λ_min in SI units.
    pub lambda_min: f64,
    /// The point's CSV row (without `rank`, with its newline).
    pub row: Vec<u8>,
}

impl Eq for Ranked {}
impl PartialOrd for Ranked {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Ranked {
    /// Greater is better: a larger score, then a smaller index.
    fn cmp(&self, other: &Self) -> Ordering {
        self.score
            .total_cmp(&other.score)
            .then_with(|| other.index.cmp(&self.index))
    }
}

/// The k best points seen so far (a bounded min-heap).
#[derive(Clone, Debug, Default)]
pub struct TopK {
    k: usize,
    heap: BinaryHeap<Reverse<Ranked>>,
}

impl TopK {
    /// An empty list of capacity k. Memory grows with the points offered, never with `k`
    /// alone: a `top` larger than the grid holds every ranked point and no more (the heap
    /// starts with room for at most [`TopK::PREALLOCATED`] points).
    pub fn new(k: usize) -> Self {
        TopK {
            k,
            heap: BinaryHeap::with_capacity(k.min(Self::PREALLOCATED) + 1),
        }
    }

    /// The most points a new list makes room for before any is offered.
    pub const PREALLOCATED: usize = 64;

    /// Whether a point with this score and index would enter the list.
    #[inline]
    pub fn admits(&self, score: f64, index: u64) -> bool {
        if self.k == 0 {
            return false;
        }
        if self.heap.len() < self.k {
            return true;
        }
        let worst = &self.heap.peek().expect("non-empty").0;
        score
            .total_cmp(&worst.score)
            .then_with(|| worst.index.cmp(&index))
            == Ordering::Greater
    }

    /// Offers a point.
    pub fn push(&mut self, r: Ranked) {
        if self.admits(r.score, r.index) {
            self.heap.push(Reverse(r));
            if self.heap.len() > self.k {
                self.heap.pop();
            }
        }
    }

    /// Merges another list.
    pub fn merge(&mut self, other: TopK) {
        for Reverse(r) in other.heap {
            self.push(r);
        }
    }

    /// The points, best first.
    pub fn into_sorted(self) -> Vec<Ranked> {
        let mut v: Vec<Ranked> = self.heap.into_iter().map(|r| r.0).collect();
        v.sort_by(|a, b| b.cmp(a));
        v
    }
}

/// Where a sweep reports how many points it has done (a progress bar, or nothing), and where
/// it asks whether to go on.
pub trait Progress: Sync {
    /// `n` more points are done.
    fn advance(&self, n: u64);

    /// Whether the caller wants the run to stop (an interrupted interactive caller). Asked by
    /// the workers after every point and between the perturbations of `[select] robust`
    /// (and between the points a best list's refinement evaluates); once it says true, the
    /// run stops within one point (one perturbation) per worker and returns
    /// [`SweepError::Stopped`]. Never, by default.
    fn stop_requested(&self) -> bool {
        false
    }
}

/// No progress reporting.
impl Progress for () {
    fn advance(&self, _n: u64) {}
}

/// What a sweep found.
#[derive(Clone, Debug)]
pub struct SweepSummary {
    /// Points evaluated.
    pub points: u64,
    /// How many points ended with each status, indexed like [`Status::ALL`].
    pub counts: [u64; Status::ALL.len()],
    /// The best points, best first.
    pub best: Vec<Ranked>,
}

/// Where the rows of [`run_table`] go: Arrow batches of the table of
/// [`crate::run::columns::schema`], in index order.
pub trait TableSink {
    /// The next rows (any number; the rows of one chunk).
    fn write_batch(&mut self, batch: &RecordBatch) -> std::io::Result<()>;
    /// Whether the sink keeps the batches (an in-memory table) rather than writing and
    /// dropping them: kept batches are built for keeping ([`ColumnBuilder::packed`]), the
    /// value buffers of dropped ones go back to the workers ([`ColumnPool`]).
    fn keeps_batches(&self) -> bool {
        false
    }
}

/// Collects the batches in memory.
impl TableSink for Vec<RecordBatch> {
    fn write_batch(&mut self, batch: &RecordBatch) -> std::io::Result<()> {
        self.push(batch.clone());
        Ok(())
    }
    fn keeps_batches(&self) -> bool {
        true
    }
}

/// What the workers make of the columns they build for a chunk of rows, before the writer
/// gets it: Arrow batches ([`run_table`]), or encoded Parquet pages
/// ([`crate::run::parquet_out::PageEncoder`]). It runs in the workers, so that this work is
/// spread over the threads like the evaluation; the writer only receives its output, in index
/// order ([`run_encoded`]).
pub trait ChunkEncoder: Sync {
    /// A worker's own state (scratch buffers, a compressor), made once per worker.
    type Worker;
    /// What a chunk becomes.
    type Output: Send;
    /// A worker's state.
    fn worker(&self) -> Self::Worker;
    /// Rows per chunk (at least 1). A chunk holds consecutive indices and starts a multiple
    /// of this after the first evaluated index.
    fn chunk_rows(&self) -> u64 {
        2048
    }
    /// A worker's column builder, with room for `rows` rows.
    fn builder(&self, scenario: &Scenario, rows: usize) -> ColumnBuilder {
        ColumnBuilder::new(scenario, rows)
    }
    /// The chunk whose first index is `first` and whose rows are those of `columns` (all of
    /// them; the builder is to be left empty, its buffers kept).
    fn encode(
        &self,
        worker: &mut Self::Worker,
        first: u64,
        columns: &mut ColumnBuilder,
    ) -> Result<Self::Output, SweepError>;
}

/// The most worker threads a sweep takes (`--threads`, Python's `threads=`): more would
/// only cost their start and their buffers (each worker keeps a chunk's columns).
pub const MAX_THREADS: usize = 1024;

/// Rows per chunk, and so per batch, of [`run_table`]. Larger than the 2048 rows of the CSV and
/// Parquet chunks, whose buffers are reused and stay in a worker's cache: an in-memory table
/// keeps every batch, so no buffer comes back, and what a chunk costs beyond its rows is a
/// batch for the reader to import. With 2048 rows, 10⁶ points made 489 batches, and
/// `pyarrow.table` of them took 0.04 s against 0.008 s for 62 batches of 16384 rows (and the
/// sweep itself ~4 % less); the whole Python process went from 1.38 to 1.20 times the CLI's
/// Parquet sweep (`benches/ex1_rolling_1e6.toml`, 2 threads, 9 pairs). A chunk takes a
/// worker ~20 ms on that grid, a bound on how unevenly the threads finish.
pub const TABLE_CHUNK_ROWS: u64 = 16384;

/// The rows of [`run_table`]: one Arrow batch per chunk of [`TABLE_CHUNK_ROWS`], whose DOUBLE
/// buffers come back to the builders through a [`ColumnPool`] once the batch is written, or,
/// for a sink that keeps the batches, are packed for keeping ([`ColumnBuilder::packed`]).
struct ArrowBatches {
    pool: std::sync::Arc<ColumnPool>,
    keep: bool,
}

impl ChunkEncoder for ArrowBatches {
    type Worker = ();
    type Output = RecordBatch;
    fn worker(&self) {}
    fn chunk_rows(&self) -> u64 {
        TABLE_CHUNK_ROWS
    }
    fn builder(&self, scenario: &Scenario, rows: usize) -> ColumnBuilder {
        let builder = ColumnBuilder::new(scenario, rows);
        if self.keep {
            builder.packed()
        } else {
            builder.with_pool(self.pool.clone())
        }
    }
    fn encode(
        &self,
        _: &mut (),
        _: u64,
        columns: &mut ColumnBuilder,
    ) -> Result<RecordBatch, SweepError> {
        columns.finish().map_err(SweepError::Rows)
    }
}

/// No columns: the CSV and `--no-csv` runs.
struct NoColumns;

impl ChunkEncoder for NoColumns {
    type Worker = ();
    type Output = ();
    fn worker(&self) {}
    fn encode(&self, _: &mut (), _: u64, _: &mut ColumnBuilder) -> Result<(), SweepError> {
        Ok(())
    }
}

/// Which rows the workers build.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Rows {
    /// None (`--no-csv`): the best list's rows only.
    None,
    /// CSV text.
    Csv,
    /// Columns, handed to a [`ChunkEncoder`].
    Columns,
}

/// The result of one chunk.
struct ChunkOut<O> {
    bytes: Vec<u8>,
    encoded: Option<Result<O, SweepError>>,
    counts: [u64; Status::ALL.len()],
    top: TopK,
    /// The run was stopped before the chunk was complete.
    stopped: bool,
}

/// Row buffers handed back by the writer, so that chunks reuse memory instead of mapping
/// fresh pages for every chunk.
type BufferPool = Mutex<Vec<Vec<u8>>>;

fn take_buffer(pool: &BufferPool, capacity: usize) -> Vec<u8> {
    let reused = pool.lock().ok().and_then(|mut p| p.pop());
    let mut buf = reused.unwrap_or_default();
    buf.clear();
    buf.reserve(capacity);
    buf
}

#[allow(clippy::too_many_arguments)]
fn evaluate_chunk<E: ChunkEncoder>(
    ev: &mut PointEvaluator<'_>,
    range: Range<u64>,
    opts: &SweepOptions,
    rows: Rows,
    (encoder, worker): (&E, &mut E::Worker),
    columns: &mut ColumnBuilder,
    progress: &dyn Progress,
    buffers: &BufferPool,
) -> ChunkOut<E::Output> {
    let scenario = ev.scenario();
    let n = (range.end - range.start) as usize;
    let csv = rows == Rows::Csv;
    let mut out = ChunkOut {
        bytes: if csv {
            take_buffer(buffers, n * 32 * (8 + scenario.fingers.len()))
        } else {
            Vec::new()
        },
        encoded: None,
        counts: [0; Status::ALL.len()],
        top: TopK::new(opts.top),
        stopped: false,
    };
    let mut scratch = Vec::new();
    let first = range.start;
    for index in range {
        // Without rows the planning outputs are needed only for the rows of the best list:
        // they are completed below for a point that enters it.
        if rows == Rows::None {
            ev.evaluate_unplanned(index);
        } else {
            ev.evaluate(index);
        }
        // Asked after the point (whose robust perturbations ask too, `with_stop`): a point
        // the stop cut short is never counted or written (the chunk is dropped).
        if progress.stop_requested() {
            out.stopped = true;
            break;
        }
        if rows == Rows::Columns {
            columns.push(ev, index);
        }
        let a = &ev.analysis();
        out.counts[a.status.index()] += 1;
        let start = out.bytes.len();
        if csv {
            write_row(&mut out.bytes, scenario, index, ev.vars(), a, ev.detail());
        }
        if a.status == Status::Ok {
            if let (Some(score), Some(lmin)) = (scenario.rank_score(a), a.lambda_min()) {
                if score.is_finite() && out.top.admits(score, index) {
                    let row = if !opts.rows {
                        Vec::new()
                    } else if csv {
                        out.bytes[start..].to_vec()
                    } else {
                        if rows == Rows::None {
                            ev.complete_plan();
                        }
                        let a = &ev.analysis();
                        scratch.clear();
                        write_row(&mut scratch, scenario, index, ev.vars(), a, ev.detail());
                        scratch.clone()
                    };
                    out.top.push(Ranked {
                        index,
                        score,
                        lambda_min: lmin,
                        row,
                    });
                }
            }
        }
    }
    if rows == Rows::Columns {
        out.encoded = Some(encoder.encode(worker, first, columns));
    }
    progress.advance(n as u64);
    out
}

impl SweepSummary {
    /// Adds the points of another part of the same shard (a resumed run's kept rows).
    pub fn absorb(&mut self, other: SweepSummary, top: usize) {
        self.points += other.points;
        for (total, n) in self.counts.iter_mut().zip(other.counts) {
            *total += n;
        }
        let mut list = TopK::new(top);
        for r in self.best.drain(..).chain(other.best) {
            list.push(r);
        }
        self.best = list.into_sorted();
    }
}

/// Errors of a sweep run.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum SweepError {
    /// Writing the rows to the sink failed.
    #[error("writing the rows failed")]
    Write(#[source] std::io::Error),
    /// The thread pool could not be built.
    #[error("could not start {} worker threads", threads.map_or(0, NonZeroUsize::get))]
    Threads {
        /// Requested threads (None: all cores).
        threads: Option<NonZeroUsize>,
        /// The reason.
        #[source]
        source: rayon::ThreadPoolBuildError,
    },
    /// A worker thread panicked (a bug): the rows after the last written chunk are missing.
    #[error("a sweep worker panicked")]
    WorkerPanicked,
    /// The Arrow columns of a chunk could not be built (a bug of the row definition).
    #[error("building the table's columns failed")]
    Rows(#[source] RowsError),
    /// The caller asked the run to stop ([`Progress::stop_requested`]); the rows after the
    /// last written chunk are missing.
    #[error("the sweep was stopped before it was complete")]
    Stopped,
}

/// Runs the sweep, writing rows (not the header) to `sink` in index order. With
/// [`SweepOptions::skip`] the first `skip` rows of the shard are not evaluated (they are on
/// disk already) and the summary covers the evaluated points only.
pub fn run(
    scenario: &Scenario,
    opts: &SweepOptions,
    sink: &mut dyn Write,
    progress: &dyn Progress,
) -> Result<SweepSummary, SweepError> {
    let rows = if opts.csv { Rows::Csv } else { Rows::None };
    run_rows(
        scenario,
        opts,
        rows,
        &NoColumns,
        &mut |out| {
            if rows == Rows::Csv {
                sink.write_all(&out.bytes).map_err(SweepError::Write)?;
            }
            Ok(())
        },
        progress,
    )
}

/// Runs the sweep as [`run`] does, handing the rows to `sink` as Arrow batches of the table
/// of [`crate::run::columns::schema`] in index order (one batch per chunk of
/// [`TABLE_CHUNK_ROWS`] consecutive indices).
pub fn run_table(
    scenario: &Scenario,
    opts: &SweepOptions,
    sink: &mut dyn TableSink,
    progress: &dyn Progress,
) -> Result<SweepSummary, SweepError> {
    // The value buffers of written batches go back to the workers (see `ColumnPool`); kept
    // ones stay where they are.
    let batches = ArrowBatches {
        pool: std::sync::Arc::new(ColumnPool::default()),
        keep: sink.keeps_batches(),
    };
    run_encoded(
        scenario,
        opts,
        &batches,
        &mut |batch| {
            let written = sink.write_batch(&batch).map_err(SweepError::Write);
            if !batches.keep {
                batches.pool.give(batch);
            }
            written
        },
        progress,
    )
}

/// Runs the sweep as [`run`] does, the workers building each chunk's columns and handing them
/// to `encoder`; `sink` gets the encoded chunks in index order (its error ends the run).
pub fn run_encoded<E: ChunkEncoder>(
    scenario: &Scenario,
    opts: &SweepOptions,
    encoder: &E,
    sink: &mut dyn FnMut(E::Output) -> Result<(), SweepError>,
    progress: &dyn Progress,
) -> Result<SweepSummary, SweepError> {
    run_rows(
        scenario,
        opts,
        Rows::Columns,
        encoder,
        &mut |out| match out.encoded.take() {
            Some(Ok(encoded)) => sink(encoded),
            Some(Err(e)) => Err(e),
            None => Ok(()),
        },
        progress,
    )
}

/// What the engine's writer does with a chunk.
type WriteChunk<'a, O> = dyn FnMut(&mut ChunkOut<O>) -> Result<(), SweepError> + 'a;

/// The engine of [`run`] and [`run_encoded`]: `write` gets every chunk in index order.
fn run_rows<E: ChunkEncoder>(
    scenario: &Scenario,
    opts: &SweepOptions,
    rows: Rows,
    encoder: &E,
    write: &mut WriteChunk<'_, E::Output>,
    progress: &dyn Progress,
) -> Result<SweepSummary, SweepError> {
    let range = {
        let r = opts.shard.range(scenario.len());
        (r.start + opts.skip).min(r.end)..r.end
    };
    // CSV text and Parquet pages in chunks small enough for a worker's reused buffers to stay
    // in its cache (46 columns × 2048 rows of doubles are 0.75 MB; 8192 rows cost the Parquet
    // sweep ~15 % more CPU in an A/B on 10⁶ rows with an earlier encoder, 2 % with today's:
    // see `ParquetChunks::ROWS`); the encoder says (an in-memory table,
    // whose buffers are kept, takes `TABLE_CHUNK_ROWS`); bare evaluation in bigger ones.
    let chunk: u64 = match rows {
        Rows::None => 8192,
        Rows::Csv => 2048,
        Rows::Columns => encoder.chunk_rows().max(1),
    };
    let n_chunks = (range.end - range.start).div_ceil(chunk);
    // No more workers than chunks: a thread without a chunk only costs its start (a thousand
    // threads on a 15-point grid took seconds), and the results do not depend on the count.
    let wanted = opts.threads.map_or_else(
        || std::thread::available_parallelism().map_or(1, NonZeroUsize::get),
        NonZeroUsize::get,
    );
    let workers = wanted
        .min(MAX_THREADS)
        .min(usize::try_from(n_chunks).unwrap_or(usize::MAX).max(1));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(workers)
        .build()
        .map_err(|source| SweepError::Threads {
            threads: opts.threads,
            source,
        })?;
    let threads = pool.current_num_threads();
    // At most this many chunks are evaluated ahead of the writer: the bound of the reorder buffer.
    let window = (threads as u64 * 4).max(2);
    let next_chunk = AtomicU64::new(0);
    let order = Reorder::new();
    let buffers: BufferPool = Mutex::new(Vec::new());
    let mut counts = [0u64; Status::ALL.len()];
    let mut top = TopK::new(opts.top);

    let written = std::thread::scope(|s| -> Result<(), SweepError> {
        // The workers: rayon threads that take the next chunk index, wait while they would run
        // more than `window` chunks ahead of the writer, and hand their chunk to the writer.
        let workers = s.spawn(|| {
            // Should a worker panic, the writer must not wait for its chunk forever.
            let _stop = StopOnDrop(&order);
            pool.broadcast(|_| {
                let stop = || progress.stop_requested();
                let mut ev = PointEvaluator::new(scenario).with_stop(&stop);
                let mut columns = if rows == Rows::Columns {
                    encoder.builder(scenario, chunk as usize)
                } else {
                    ColumnBuilder::new(scenario, 0)
                };
                let mut worker = encoder.worker();
                loop {
                    let c = next_chunk.fetch_add(1, AtomicOrdering::Relaxed);
                    if c >= n_chunks {
                        break;
                    }
                    if !order.wait_for_room(c, window) {
                        break; // the writer stopped
                    }
                    let start = range.start + c * chunk;
                    let out = evaluate_chunk(
                        &mut ev,
                        start..(start + chunk).min(range.end),
                        opts,
                        rows,
                        (encoder, &mut worker),
                        &mut columns,
                        progress,
                        &buffers,
                    );
                    order.put(c, out);
                }
            });
        });
        // The writer (this thread): chunks in index order.
        let mut result = Ok(());
        for c in 0..n_chunks {
            let Some(mut out) = order.take(c) else { break };
            for (total, n) in counts.iter_mut().zip(out.counts) {
                *total += n;
            }
            top.merge(std::mem::take(&mut out.top));
            if out.stopped && result.is_ok() {
                result = Err(SweepError::Stopped);
                order.stop();
            }
            if result.is_ok() {
                result = write(&mut out);
                if result.is_err() {
                    order.stop();
                }
            }
            if let Ok(mut pool) = buffers.lock() {
                pool.push(out.bytes);
            }
        }
        order.stop();
        workers.join().map_err(|_| SweepError::WorkerPanicked)?;
        result
    });
    written?;
    Ok(SweepSummary {
        points: range.end - range.start,
        counts,
        best: top.into_sorted(),
    })
}

mod reorder;
use reorder::{Reorder, StopOnDrop};

#[cfg(test)]
mod tests;
