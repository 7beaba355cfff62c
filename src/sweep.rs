//! The sweep engine: every grid point evaluated in parallel, rows streamed in index order,
//! the best poses kept in a bounded heap.
//!
//! Points are cut into chunks of consecutive indices; a batch of chunks is evaluated in
//! parallel with rayon (one [`PointEvaluator`] per worker), each chunk formatting its own CSV
//! rows, and a writer thread writes the batches in order while the next batch is computed.
//! Memory is bounded by two batches whatever the grid size, and every row depends on its
//! index only, so the output is byte-identical for any thread count.
//!
//! Sharding: `--shard K/N` runs the contiguous index range
//! `[⌊K·len/N⌋, ⌊(K+1)·len/N⌋)`; rows keep their global `index`, so the shards' rows
//! concatenated in K order are the full run.
//!
//! Selection ranks points with status `ok` by the smallest eigenvalue of `D·H·D`; ties keep
//! index order.

use crate::output::write_row;
use crate::point::PointEvaluator;
use crate::scenario::Scenario;
use crate::status::Status;
use indicatif::ProgressBar;
use rayon::prelude::*;
use std::cmp::{Ordering, Reverse};
use std::collections::BinaryHeap;
use std::io::Write;
use std::ops::Range;
use thiserror::Error;

/// A `--shard K/N` that does not parse or is out of range.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("--shard {given}: expected K/N with 0 ≤ K < N, e.g. 0/4")]
pub struct ShardError {
    /// What was given.
    pub given: String,
}

/// Part K of N of a grid (0-based).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// This part.
    pub k: u64,
    /// Number of parts.
    pub n: u64,
}

impl Shard {
    /// The whole grid.
    pub const ALL: Shard = Shard { k: 0, n: 1 };

    /// Parses `K/N`.
    pub fn parse(s: &str) -> Result<Shard, ShardError> {
        let err = || ShardError { given: s.to_owned() };
        let (k, n) = s.split_once('/').ok_or_else(err)?;
        let (k, n): (u64, u64) = (k.trim().parse().map_err(|_| err())?, n.trim().parse().map_err(|_| err())?);
        if n == 0 || k >= n {
            return Err(err());
        }
        Ok(Shard { k, n })
    }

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
    pub threads: Option<usize>,
    /// The part of the grid to run.
    pub shard: Shard,
    /// Format CSV rows (off for `--no-csv`).
    pub csv: bool,
    /// Length of the best list (0 without `[select]`).
    pub top: usize,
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
        self.score.total_cmp(&other.score).then_with(|| other.index.cmp(&self.index))
    }
}

/// The k best points seen so far (a bounded min-heap).
#[derive(Clone, Debug, Default)]
pub struct TopK {
    k: usize,
    heap: BinaryHeap<Reverse<Ranked>>,
}

impl TopK {
    /// An empty list of capacity k.
    pub fn new(k: usize) -> Self {
        TopK { k, heap: BinaryHeap::with_capacity(k + 1) }
    }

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
        score.total_cmp(&worst.score).then_with(|| worst.index.cmp(&index)) == Ordering::Greater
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

/// The result of one chunk.
struct ChunkOut {
    bytes: Vec<u8>,
    counts: [u64; Status::ALL.len()],
    top: TopK,
}

fn evaluate_chunk(ev: &mut PointEvaluator<'_>, range: Range<u64>, opts: &SweepOptions, progress: &ProgressBar) -> ChunkOut {
    let scenario = ev.scenario();
    let n = (range.end - range.start) as usize;
    let mut out = ChunkOut {
        bytes: Vec::with_capacity(if opts.csv { n * 32 * (8 + scenario.fingers.len()) } else { 0 }),
        counts: [0; Status::ALL.len()],
        top: TopK::new(opts.top),
    };
    let mut scratch = Vec::new();
    for index in range {
        ev.evaluate(index);
        let a = &ev.analysis;
        out.counts[a.status.index()] += 1;
        let start = out.bytes.len();
        if opts.csv {
            write_row(&mut out.bytes, scenario, index, &ev.vars, a, ev.has_detail.then_some(&ev.detail));
        }
        if a.status == Status::Ok {
            if let (Some(score), Some(lmin)) = (a.weighted_lambda_min, a.lambda_min()) {
                if score.is_finite() && out.top.admits(score, index) {
                    let row = if opts.csv {
                        out.bytes[start..].to_vec()
                    } else {
                        scratch.clear();
                        write_row(&mut scratch, scenario, index, &ev.vars, a, ev.has_detail.then_some(&ev.detail));
                        scratch.clone()
                    };
                    out.top.push(Ranked { index, score, lambda_min: lmin, row });
                }
            }
        }
    }
    progress.inc(n as u64);
    out
}

/// Errors of a sweep run.
#[derive(Debug, Error)]
pub enum SweepError {
    /// Writing the rows failed.
    #[error("writing the CSV failed: {0}")]
    Write(#[from] std::io::Error),
    /// The thread pool could not be built.
    #[error("could not start {threads} worker threads: {message}")]
    Threads {
        /// Requested threads.
        threads: usize,
        /// The reason.
        message: String,
    },
}

/// Runs the sweep, writing rows (not the header) to `sink` in index order.
pub fn run(scenario: &Scenario, opts: &SweepOptions, sink: &mut (dyn Write + Send), progress: &ProgressBar) -> Result<SweepSummary, SweepError> {
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(t) = opts.threads {
        builder = builder.num_threads(t);
    }
    let pool = builder.build().map_err(|e| SweepError::Threads { threads: opts.threads.unwrap_or(0), message: e.to_string() })?;
    let range = opts.shard.range(scenario.len());
    let chunk: u64 = if opts.csv { 2048 } else { 8192 };
    let n_chunks = (range.end - range.start).div_ceil(chunk);
    let per_batch = (pool.current_num_threads() as u64 * 4).max(1);
    let mut counts = [0u64; Status::ALL.len()];
    let mut top = TopK::new(opts.top);
    let (tx, rx) = std::sync::mpsc::sync_channel::<Vec<Vec<u8>>>(1);
    let written = std::thread::scope(|s| {
        let writer = s.spawn(move || -> std::io::Result<()> {
            for batch in rx {
                for bytes in batch {
                    sink.write_all(&bytes)?;
                }
            }
            Ok(())
        });
        let mut first = 0;
        while first < n_chunks {
            let last = (first + per_batch).min(n_chunks);
            let outs: Vec<ChunkOut> = pool.install(|| {
                (first..last)
                    .into_par_iter()
                    .map_init(
                        || PointEvaluator::new(scenario),
                        |ev, c| {
                            let start = range.start + c * chunk;
                            evaluate_chunk(ev, start..(start + chunk).min(range.end), opts, progress)
                        },
                    )
                    .collect()
            });
            let mut bytes = Vec::with_capacity(outs.len());
            for out in outs {
                for (total, c) in counts.iter_mut().zip(out.counts) {
                    *total += c;
                }
                top.merge(out.top);
                if opts.csv {
                    bytes.push(out.bytes);
                }
            }
            if opts.csv && tx.send(bytes).is_err() {
                break; // the writer failed; its error is reported below
            }
            first = last;
        }
        drop(tx);
        writer.join().unwrap_or_else(|_| Err(std::io::Error::other("the CSV writer thread panicked")))
    });
    written?;
    Ok(SweepSummary { points: range.end - range.start, counts, best: top.into_sorted() })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_partition_the_grid() {
        for len in [0u64, 1, 7, 100, 1001] {
            for n in 1..6 {
                let mut next = 0;
                for k in 0..n {
                    let r = Shard { k, n }.range(len);
                    assert_eq!(r.start, next);
                    next = r.end;
                }
                assert_eq!(next, len);
            }
        }
        assert_eq!(Shard::parse("1/3"), Ok(Shard { k: 1, n: 3 }));
        assert!(Shard::parse("3/3").is_err());
        assert!(Shard::parse("0/0").is_err());
        assert!(Shard::parse("a/b").is_err());
    }

    #[test]
    fn top_k_keeps_best_and_breaks_ties_by_index() {
        let mut t = TopK::new(2);
        for (i, s) in [(0, 1.0), (1, 3.0), (2, 3.0), (3, 2.0), (4, 3.0)] {
            t.push(Ranked { index: i, score: s, lambda_min: s, row: Vec::new() });
        }
        let v: Vec<u64> = t.into_sorted().iter().map(|r| r.index).collect();
        assert_eq!(v, vec![1, 2]);
    }
}
