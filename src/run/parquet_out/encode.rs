//! Parquet data pages of the sweep table, encoded and compressed where the rows are built: in
//! the sweep's workers ([`ParquetChunks`], a [`ChunkEncoder`]), so that the file's writer only
//! appends bytes.
//!
//! A chunk of rows becomes one data page per column (format v1): the definition levels (the
//! flat, nullable schema has levels 0 = null and 1 = value; RLE/bit-packed hybrid, bit width 1,
//! behind their 4-byte length), then the non-null values: DOUBLE as BYTE_STREAM_SPLIT (the 8
//! bytes of the values in 8 streams, which zstd compresses to 0.74 of PLAIN at the same speed),
//! the others PLAIN (INT64 as 8 bytes little-endian, BOOLEAN bit-packed from the low bit,
//! BYTE_ARRAY as a 4-byte length and the UTF-8 bytes); the whole page compressed by zstd
//! ([`ZSTD_LEVEL`]). The page header is
//! parquet-rs's (`SerializedPageWriter`); [`EncodedChunk`] carries each page's sizes and its
//! statistics (min, max, nulls; merged into the column chunk's by
//! [`super::TableWriter`]). The values are those of [`crate::run::columns`]: no NaN (a null), no
//! −0.0.
//!
//! A page is made once where its bytes are known already: a DOUBLE column whose values are
//! the same bits as an earlier column's in the chunk (`lambda_min` and `lambda_1`; a sweep
//! variable and the contact value it sets) gets that column's compressed page again, and a
//! constant DOUBLE or string column (the scenario's fixed values, the status) the page the
//! encoder made of the same value and rows at an earlier chunk. A page is a function of its
//! values and rows alone, so the file's bytes are the same as without the reuse (every
//! shipped scenario's file is byte-identical to the writer's before it). On
//! `benches/ex1_rolling_1e6.toml` (46 columns: 13 of high-entropy doubles, 3 of those equal to
//! another, and 24 constant or nearly so) the Parquet sweep took 0.953 and 0.958 of the CPU
//! time of the writer before (two series of 21 interleaved whole-process pairs, 2026-12-25;
//! the reuse within a chunk alone, 0.968).
//!
//! Why not parquet-rs's column writers: they take Arrow arrays (or typed batches with `i16`
//! definition levels per value), copy the values through their own page buffers and encode on
//! the thread that owns the file; on `benches/ex1_rolling_1e6.toml` that path (Arrow arrays,
//! level computation, encoders, copies) took ~40 % of the Parquet sweep's CPU time and ran on
//! the one writer thread. Data pages of flat columns are a few lines of byte layout; here they
//! are made straight from the worker's column buffers ([`ColumnValues`]), in parallel.

use super::ZSTD_LEVEL;
use crate::run::columns::{constant_bits, same_bits, ColumnValues};
use crate::run::sweep::{ChunkEncoder, SweepError};
use bytes::Bytes;
use parquet::basic::{Encoding, Type as PhysicalType};
use parquet::column::page::{CompressedPage, Page, PageWriter};
use parquet::data_type::ByteArray;
use parquet::errors::{ParquetError, Result as PqResult};
use parquet::file::statistics::{Statistics, ValueStatistics};
use parquet::file::writer::{SerializedPageWriter, TrackedWrite};
use std::io::{self, Write};

/// The most 8-value groups in one bit-packed run of definition levels (a run header of one
/// byte, as parquet-rs and parquet-mr write them).
const GROUPS_PER_RUN: usize = 63;

/// One column's page in an [`EncodedChunk`].
#[derive(Clone, Debug)]
pub struct PageInfo {
    /// Where the page (header and compressed data) starts in [`EncodedChunk::bytes`].
    pub start: usize,
    /// Its length there.
    pub len: usize,
    /// Header plus uncompressed data (what Parquet counts as a chunk's uncompressed size).
    pub uncompressed: usize,
    /// The physical type of the values.
    pub physical: PhysicalType,
    /// Nulls in the page.
    pub nulls: u64,
    /// Smallest and largest value (None when every value is null).
    pub range: Option<Range>,
}

/// The smallest and the largest value of a page or column chunk.
#[derive(Clone, Debug, PartialEq)]
pub enum Range {
    /// INT64.
    Int(i64, i64),
    /// DOUBLE.
    Double(f64, f64),
    /// BOOLEAN.
    Bool(bool, bool),
    /// BYTE_ARRAY (UTF-8), compared as bytes.
    Str(Box<str>, Box<str>),
}

impl Range {
    /// Widens `self` to include `other` (of the same type; another type is ignored).
    pub fn merge(&mut self, other: &Range) {
        match (self, other) {
            (Range::Int(a, b), Range::Int(c, d)) => {
                *a = (*a).min(*c);
                *b = (*b).max(*d);
            }
            (Range::Double(a, b), Range::Double(c, d)) => {
                // Never NaN (a NaN is a null).
                *a = a.min(*c);
                *b = b.max(*d);
            }
            (Range::Bool(a, b), Range::Bool(c, d)) => {
                *a = *a && *c;
                *b = *b || *d;
            }
            (Range::Str(a, b), Range::Str(c, d)) => {
                if c.as_bytes() < a.as_bytes() {
                    *a = c.clone();
                }
                if d.as_bytes() > b.as_bytes() {
                    *b = d.clone();
                }
            }
            _ => {}
        }
    }
}

/// How the values of a page of type `physical` are encoded: BYTE_STREAM_SPLIT for DOUBLE,
/// PLAIN for the rest.
pub fn value_encoding(physical: PhysicalType) -> Encoding {
    match physical {
        PhysicalType::DOUBLE => Encoding::BYTE_STREAM_SPLIT,
        _ => Encoding::PLAIN,
    }
}

/// The statistics of a column chunk of type `physical` from its range and null count.
pub fn statistics(physical: PhysicalType, range: Option<&Range>, nulls: u64) -> Statistics {
    let nulls = Some(nulls);
    match (physical, range) {
        (PhysicalType::INT64, Some(Range::Int(a, b))) => {
            Statistics::int64(Some(*a), Some(*b), None, nulls, false)
        }
        (PhysicalType::INT64, _) => Statistics::int64(None, None, None, nulls, false),
        (PhysicalType::BOOLEAN, Some(Range::Bool(a, b))) => {
            Statistics::boolean(Some(*a), Some(*b), None, nulls, false)
        }
        (PhysicalType::BOOLEAN, _) => Statistics::boolean(None, None, None, nulls, false),
        (PhysicalType::BYTE_ARRAY, Some(Range::Str(a, b))) => Statistics::byte_array(
            Some(ByteArray::from(a.as_bytes().to_vec())),
            Some(ByteArray::from(b.as_bytes().to_vec())),
            None,
            nulls,
            false,
        ),
        (PhysicalType::BYTE_ARRAY, _) => Statistics::byte_array(None, None, None, nulls, false),
        // No value is NaN (a NaN is a null): the NaN count that readers of floating-point
        // statistics look for is 0.
        (_, range) => {
            let (lo, hi) = match range {
                Some(Range::Double(a, b)) => (Some(*a), Some(*b)),
                _ => (None, None),
            };
            Statistics::Double(
                ValueStatistics::new(lo, hi, None, nulls, false).with_nan_count(Some(0)),
            )
        }
    }
}

/// The pages of one chunk of rows: one per column, in schema order, back to back.
#[derive(Debug)]
pub struct EncodedChunk {
    /// Rows (values per page, nulls included).
    pub rows: u64,
    /// The pages.
    pub bytes: Vec<u8>,
    /// Per column.
    pub pages: Vec<PageInfo>,
}

/// Encodes chunks of rows into pages (one per worker: scratch buffers and a zstd context).
pub struct PageEncoder {
    zstd: zstd::bulk::Compressor<'static>,
    /// The uncompressed page being built.
    plain: Vec<u8>,
    /// The non-null values of a DOUBLE page with nulls.
    dense: Vec<f64>,
    compressed: Vec<u8>,
    /// The chunk's pages so far (headers by parquet-rs's page writer).
    out: TrackedWrite<Vec<u8>>,
    /// Per column, the last page this encoder made of a constant column (its value and
    /// rows): a column that is constant again, as the scenario's fixed values are at every
    /// chunk, gets that page again instead of being encoded and compressed anew.
    constants: Vec<Option<(ConstantKey, Compressed)>>,
}

/// A compressed data page without its header, and what the page's [`PageInfo`] says of it.
#[derive(Clone, Debug)]
struct Compressed {
    /// The compressed levels and values.
    buf: Bytes,
    /// Their length before compression.
    plain: usize,
    physical: PhysicalType,
    nulls: u64,
    range: Option<Range>,
}

/// What a page of a constant column is made from: its rows and its one value (bit for bit;
/// a null is NaN in a DOUBLE column and no label in a string one). Only DOUBLE and string
/// columns: those are the scenario's fixed values and the status.
#[derive(Clone, Debug, PartialEq)]
enum ConstantKey {
    Double {
        rows: usize,
        bits: u64,
    },
    Str {
        rows: usize,
        label: Option<Box<str>>,
    },
}

impl ConstantKey {
    /// The key of `col` (of `rows` values) when every value is the same, else `None`.
    fn of(col: ColumnValues<'_>, rows: usize) -> Option<ConstantKey> {
        match col {
            ColumnValues::Double(v) => {
                constant_bits(v).map(|bits| ConstantKey::Double { rows, bits })
            }
            ColumnValues::Str { ids, labels } => {
                let id = *ids.first()?;
                ids.iter().all(|&i| i == id).then(|| ConstantKey::Str {
                    rows,
                    label: labels.get(id as usize).cloned(),
                })
            }
            ColumnValues::Int(_) | ColumnValues::Bool(_) => None,
        }
    }
}

impl std::fmt::Debug for PageEncoder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PageEncoder").finish_non_exhaustive()
    }
}

impl PageEncoder {
    /// An encoder (a zstd context at `ZSTD_LEVEL`).
    pub fn new() -> io::Result<Self> {
        Ok(PageEncoder {
            zstd: zstd::bulk::Compressor::new(ZSTD_LEVEL)?,
            plain: Vec::new(),
            dense: Vec::new(),
            compressed: Vec::new(),
            out: TrackedWrite::new(Vec::new()),
            constants: Vec::new(),
        })
    }

    /// The pages of `rows` rows given column by column (every column `rows` long).
    pub fn encode(
        &mut self,
        rows: usize,
        columns: &mut dyn Iterator<Item = ColumnValues<'_>>,
    ) -> PqResult<EncodedChunk> {
        let mut pages: Vec<PageInfo> = Vec::new();
        // The DOUBLE pages compressed so far in this chunk, with their values: a column whose
        // values are the same bits as an earlier one's (λ_min and λ_1; a sweep variable and
        // the contact value it sets) gets that page again.
        let mut doubles: Vec<(&[f64], Compressed)> = Vec::new();
        let num_values = u32::try_from(rows)
            .map_err(|_| ParquetError::General(format!("{rows} rows in one page")))?;
        for (c, col) in columns.enumerate() {
            let len = match col {
                ColumnValues::Int(v) => v.len(),
                ColumnValues::Double(v) => v.len(),
                ColumnValues::Bool(v) => v.len(),
                ColumnValues::Str { ids, .. } => ids.len(),
            };
            if len != rows {
                return Err(ParquetError::General(format!(
                    "column {c} has {len} values where the chunk has {rows} rows"
                )));
            }
            if self.constants.len() <= c {
                self.constants.resize(c + 1, None);
            }
            let values = match col {
                ColumnValues::Double(v) => Some(v),
                _ => None,
            };
            let constant = ConstantKey::of(col, rows);
            let cached = self.constants[c]
                .as_ref()
                .filter(|(key, _)| constant.as_ref() == Some(key))
                .map(|(_, page)| page.clone());
            let earlier = || {
                let v = values?;
                let (_, page) = doubles.iter().find(|(w, _)| same_bits(v, w))?;
                Some(page.clone())
            };
            let page = match cached.or_else(earlier) {
                Some(page) => page,
                None => {
                    let (physical, nulls, range) = self.uncompressed_page(col);
                    self.compressed.clear();
                    self.compressed
                        .reserve(zstd::zstd_safe::compress_bound(self.plain.len()));
                    self.zstd
                        .compress_to_buffer(&self.plain[..], &mut self.compressed)?;
                    // A constant column's page is kept for the next chunks: a copy of its few
                    // bytes. Any other page's buffer is handed over as it is (no copy; the
                    // next page compresses into a new one).
                    let buf = if constant.is_some() {
                        Bytes::copy_from_slice(&self.compressed)
                    } else {
                        Bytes::from(std::mem::take(&mut self.compressed))
                    };
                    let page = Compressed {
                        buf,
                        plain: self.plain.len(),
                        physical,
                        nulls,
                        range,
                    };
                    if let Some(key) = constant {
                        self.constants[c] = Some((key, page.clone()));
                    }
                    if let Some(v) = values {
                        doubles.push((v, page.clone()));
                    }
                    page
                }
            };
            let Compressed {
                buf,
                plain,
                physical,
                nulls,
                range,
            } = page;
            let page = Page::DataPage {
                buf,
                num_values,
                encoding: value_encoding(physical),
                def_level_encoding: Encoding::RLE,
                rep_level_encoding: Encoding::RLE,
                statistics: None,
            };
            let start = self.out.bytes_written();
            let spec = SerializedPageWriter::new(&mut self.out)
                .write_page(CompressedPage::new(page, plain))?;
            pages.push(PageInfo {
                start,
                len: self.out.bytes_written() - start,
                uncompressed: spec.uncompressed_size,
                physical,
                nulls,
                range,
            });
        }
        self.out.flush()?;
        let base = pages.first().map_or(0, |p| p.start);
        pages.iter_mut().for_each(|p| p.start -= base);
        // The chunk's bytes are handed over (no copy); the next chunk's go into a buffer of
        // the same capacity.
        let bytes = self.out.inner_mut();
        let capacity = bytes.capacity();
        let out = std::mem::replace(bytes, Vec::with_capacity(capacity));
        Ok(EncodedChunk {
            rows: rows as u64,
            bytes: out,
            pages,
        })
    }

    /// Builds the uncompressed page of `col` in `self.plain`: its type, nulls and range.
    fn uncompressed_page(&mut self, col: ColumnValues<'_>) -> (PhysicalType, u64, Option<Range>) {
        let p = &mut self.plain;
        p.clear();
        match col {
            ColumnValues::Int(v) => {
                levels(p, v.len(), 0, |_| true);
                let at = p.len();
                p.resize(at + v.len() * 8, 0);
                for (d, x) in p[at..].chunks_exact_mut(8).zip(v) {
                    d.copy_from_slice(&x.to_le_bytes());
                }
                let range = v.iter().min().zip(v.iter().max());
                (
                    PhysicalType::INT64,
                    0,
                    range.map(|(a, b)| Range::Int(*a, *b)),
                )
            }
            ColumnValues::Double(v) => {
                let nulls = v.iter().filter(|x| x.is_nan()).count();
                levels(p, v.len(), nulls, |i| !v[i].is_nan());
                let at = p.len();
                let n = v.len() - nulls;
                p.resize(at + n * 8, 0);
                if nulls == 0 {
                    byte_stream_split(&mut p[at..], v);
                } else {
                    let dense = &mut self.dense;
                    dense.clear();
                    dense.extend(v.iter().filter(|x| !x.is_nan()));
                    byte_stream_split(&mut p[at..], dense);
                }
                let range = (nulls < v.len()).then(|| {
                    let (lo, hi) = min_max(v);
                    Range::Double(lo, hi)
                });
                (PhysicalType::DOUBLE, nulls as u64, range)
            }
            ColumnValues::Bool(v) => {
                let nulls = v.iter().filter(|&&b| b > 1).count();
                levels(p, v.len(), nulls, |i| v[i] <= 1);
                let mut byte = 0u8;
                let mut bit = 0;
                let (mut any_false, mut any_true) = (false, false);
                for &b in v.iter().filter(|&&b| b <= 1) {
                    any_true |= b == 1;
                    any_false |= b == 0;
                    byte |= b << bit;
                    bit += 1;
                    if bit == 8 {
                        p.push(byte);
                        (byte, bit) = (0, 0);
                    }
                }
                if bit > 0 {
                    p.push(byte);
                }
                let range = (nulls < v.len()).then_some(Range::Bool(!any_false, any_true));
                (PhysicalType::BOOLEAN, nulls as u64, range)
            }
            ColumnValues::Str { ids, labels } => {
                let label = |id: u32| labels.get(id as usize);
                let nulls = ids.iter().filter(|&&id| label(id).is_none()).count();
                levels(p, ids.len(), nulls, |i| label(ids[i]).is_some());
                let mut range: Option<(&str, &str)> = None;
                let mut last = u32::MAX;
                for &id in ids {
                    let Some(s) = label(id) else { continue };
                    // Labels are a few bytes: far from u32.
                    p.extend_from_slice(&(s.len() as u32).to_le_bytes());
                    p.extend_from_slice(s.as_bytes());
                    if id != last {
                        last = id;
                        range = Some(match range {
                            None => (s, s),
                            Some((a, b)) => (
                                if s.as_bytes() < a.as_bytes() { s } else { a },
                                if s.as_bytes() > b.as_bytes() { s } else { b },
                            ),
                        });
                    }
                }
                let range = range.map(|(a, b)| Range::Str(a.into(), b.into()));
                (PhysicalType::BYTE_ARRAY, nulls as u64, range)
            }
        }
    }
}

/// The values of a DOUBLE page in the BYTE_STREAM_SPLIT encoding: `out` (8 bytes per value)
/// is 8 streams of `out.len() / 8` bytes, stream k holding byte k (little-endian) of every
/// value in order. The exponent and high mantissa bytes of neighbouring rows are alike, so
/// zstd compresses their streams far better than interleaved 8-byte values; the low bytes
/// cost it little (a file 0.74 of PLAIN's at the same CPU time).
fn byte_stream_split(out: &mut [u8], values: &[f64]) {
    let n = values.len();
    if n == 0 {
        return;
    }
    // Eight values at a time: their 8×8 bytes transposed in registers (three rounds of
    // masked swaps), then one 8-byte store per stream. Byte by byte (a shift and a store per
    // byte; the baseline x86-64 target has no vector shuffle for it) costs about 3× more.
    let blocks = n / 8;
    for b in 0..blocks {
        let mut a: [u64; 8] = std::array::from_fn(|i| values[8 * b + i].to_bits());
        transpose_bytes(&mut a);
        for (k, w) in a.iter().enumerate() {
            let at = k * n + 8 * b;
            out[at..at + 8].copy_from_slice(&w.to_le_bytes());
        }
    }
    for (i, x) in values.iter().enumerate().skip(8 * blocks) {
        for (k, byte) in x.to_le_bytes().into_iter().enumerate() {
            out[k * n + i] = byte;
        }
    }
}

/// Transposes the 8×8 byte matrix whose row i is `a[i]` (byte k = bits 8k..8k+8): afterwards
/// byte i of `a[k]` is what byte k of `a[i]` was.
#[inline(always)]
fn transpose_bytes(a: &mut [u64; 8]) {
    #[inline(always)]
    fn swap(a: &mut [u64; 8], i: usize, j: usize, shift: u32, mask: u64) {
        let t = ((a[i] >> shift) ^ a[j]) & mask;
        a[j] ^= t;
        a[i] ^= t << shift;
    }
    // Swap the off-diagonal blocks of 4×4 bytes, then of 2×2 within them, then single bytes
    // (written out: a loop over the pairs is not unrolled and keeps `a` in memory).
    const M4: u64 = 0x0000_0000_FFFF_FFFF;
    const M2: u64 = 0x0000_FFFF_0000_FFFF;
    const M1: u64 = 0x00FF_00FF_00FF_00FF;
    swap(a, 0, 4, 32, M4);
    swap(a, 1, 5, 32, M4);
    swap(a, 2, 6, 32, M4);
    swap(a, 3, 7, 32, M4);
    swap(a, 0, 2, 16, M2);
    swap(a, 1, 3, 16, M2);
    swap(a, 4, 6, 16, M2);
    swap(a, 5, 7, 16, M2);
    swap(a, 0, 1, 8, M1);
    swap(a, 2, 3, 8, M1);
    swap(a, 4, 5, 8, M1);
    swap(a, 6, 7, 8, M1);
}

/// The smallest and the largest of the values of `v` that are not NaN (±infinity when all
/// are): four independent accumulators, so that the comparisons do not wait on each other.
fn min_max(v: &[f64]) -> (f64, f64) {
    let mut lo = [f64::INFINITY; 4];
    let mut hi = [f64::NEG_INFINITY; 4];
    let mut quads = v.chunks_exact(4);
    for q in &mut quads {
        for k in 0..4 {
            // A NaN fails both comparisons and is skipped.
            if q[k] < lo[k] {
                lo[k] = q[k];
            }
            if q[k] > hi[k] {
                hi[k] = q[k];
            }
        }
    }
    for &x in quads.remainder() {
        if x < lo[0] {
            lo[0] = x;
        }
        if x > hi[0] {
            hi[0] = x;
        }
    }
    let lo = lo
        .iter()
        .fold(f64::INFINITY, |a, &b| if b < a { b } else { a });
    let hi = hi
        .iter()
        .fold(f64::NEG_INFINITY, |a, &b| if b > a { b } else { a });
    (lo, hi)
}

/// Appends the definition levels of `n` values (`valid(i)`: level 1, else 0; `nulls` of them
/// 0) to `p` as the page's level section: a 4-byte little-endian length, then the
/// RLE/bit-packed hybrid of bit width 1 (one RLE run when every level is the same, bit-packed
/// runs otherwise, only the last one padded).
fn levels(p: &mut Vec<u8>, n: usize, nulls: usize, valid: impl Fn(usize) -> bool) {
    let at = p.len();
    p.extend_from_slice(&[0; 4]);
    if nulls == 0 || nulls == n {
        varint(p, (n as u64) << 1);
        p.push(u8::from(nulls == 0));
    } else {
        let mut i = 0;
        while i < n {
            let values = (n - i).min(GROUPS_PER_RUN * 8);
            let groups = values.div_ceil(8);
            varint(p, ((groups as u64) << 1) | 1);
            for g in 0..groups {
                let mut byte = 0u8;
                for j in 0..8 {
                    let k = i + g * 8 + j;
                    if k < n && valid(k) {
                        byte |= 1 << j;
                    }
                }
                p.push(byte);
            }
            i += values;
        }
    }
    let len = (p.len() - at - 4) as u32;
    p[at..at + 4].copy_from_slice(&len.to_le_bytes());
}

/// ULEB128.
fn varint(p: &mut Vec<u8>, mut v: u64) {
    while v >= 0x80 {
        p.push((v as u8) | 0x80);
        v >>= 7;
    }
    p.push(v as u8);
}

/// The sweep's Parquet pages: a [`ChunkEncoder`] for [`crate::run::sweep::run_encoded`] whose
/// chunks go to [`super::TableWriter::append`].
#[derive(Clone, Copy, Debug, Default)]
pub struct ParquetChunks;

impl ParquetChunks {
    /// Rows per chunk, and so per page: a divisor of every [`super::row_group_rows`] (powers
    /// of two from 2^16), so that no chunk crosses a row group. On `benches/ex1_rolling_1e6.toml` 2048 rows cost less CPU
    /// than 256, 512 or 1024 (fewer pages: less zstd set-up per page, smaller headers) and
    /// give the smallest file (108 MB against 119 MB with 1024). Larger chunks give smaller
    /// files but no faster sweep: with this stop's encoder, 8192 rows took 1.02 of the CPU
    /// of 2048 for a file of 72.9 MB instead of 82.1 MB (15 rotating rounds, 2026-12-24),
    /// and 4096 rows with zstd at −20 the same CPU as 2048 at −5 (81.4 MB).
    pub const ROWS: u64 = 2048;
}

impl ChunkEncoder for ParquetChunks {
    type Worker = io::Result<PageEncoder>;
    type Output = EncodedChunk;

    fn worker(&self) -> io::Result<PageEncoder> {
        PageEncoder::new()
    }

    fn chunk_rows(&self) -> u64 {
        Self::ROWS
    }

    fn encode(
        &self,
        worker: &mut io::Result<PageEncoder>,
        _first: u64,
        columns: &mut crate::run::columns::ColumnBuilder,
    ) -> Result<EncodedChunk, SweepError> {
        let encoder = match worker {
            Ok(e) => e,
            Err(e) => return Err(SweepError::Write(io::Error::new(e.kind(), e.to_string()))),
        };
        columns
            .finish_with(|rows, cols| encoder.encode(rows, cols))
            .map_err(SweepError::Rows)?
            .map_err(|e| SweepError::Write(super::into_io(e)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Decodes the level section written by `levels`.
    fn decode_levels(p: &[u8], n: usize) -> Vec<bool> {
        let len = u32::from_le_bytes([p[0], p[1], p[2], p[3]]) as usize;
        assert_eq!(len, p.len() - 4);
        let mut out = Vec::new();
        let mut i = 4;
        while out.len() < n {
            let (mut h, mut shift) = (0u64, 0);
            loop {
                let b = p[i];
                i += 1;
                h |= u64::from(b & 0x7f) << shift;
                shift += 7;
                if b < 0x80 {
                    break;
                }
            }
            if h & 1 == 0 {
                let v = p[i] == 1;
                i += 1;
                out.extend(std::iter::repeat_n(v, (h >> 1) as usize));
            } else {
                for _ in 0..(h >> 1) {
                    out.extend((0..8).map(|j| p[i] >> j & 1 == 1));
                    i += 1;
                }
            }
        }
        assert_eq!(i, p.len());
        out.truncate(n);
        out
    }

    #[test]
    fn levels_round_trip() {
        for n in [1usize, 7, 8, 9, 503, 504, 505, 1024, 2000] {
            for pattern in 0..4 {
                let valid = |i: usize| match pattern {
                    0 => true,
                    1 => false,
                    2 => !i.is_multiple_of(3),
                    _ => i + 1 != n,
                };
                let nulls = (0..n).filter(|&i| !valid(i)).count();
                let mut p = Vec::new();
                levels(&mut p, n, nulls, valid);
                let want: Vec<bool> = (0..n).map(valid).collect();
                assert_eq!(decode_levels(&p, n), want, "n {n}, pattern {pattern}");
            }
        }
    }

    #[test]
    fn byte_stream_split_puts_byte_k_of_value_i_at_k_n_plus_i() {
        for n in [1usize, 7, 8, 9, 16, 2047, 2048] {
            let values: Vec<f64> = (0..n)
                .map(|i| f64::from_bits(0x0123_4567_89AB_CDEF_u64.wrapping_mul(i as u64 + 3)))
                .collect();
            let mut out = vec![0u8; 8 * n];
            byte_stream_split(&mut out, &values);
            for (i, x) in values.iter().enumerate() {
                for (k, byte) in x.to_le_bytes().into_iter().enumerate() {
                    assert_eq!(out[k * n + i], byte, "n {n}, value {i}, byte {k}");
                }
            }
        }
    }

    /// The bytes of each page of `chunk` (header and data), in column order.
    fn page_bytes(chunk: &EncodedChunk) -> Vec<&[u8]> {
        chunk
            .pages
            .iter()
            .map(|p| &chunk.bytes[p.start..p.start + p.len])
            .collect()
    }

    #[test]
    fn reused_pages_are_the_pages_a_fresh_encoder_makes_of_each_column_alone() {
        let n = 2048;
        let noise: Vec<f64> = (0..n)
            .map(|i| (i as f64 * 0.37).sin() * 1e3 + i as f64)
            .collect();
        // Equal to `noise` at the first, middle and last value only.
        let mut decoy = noise.clone();
        decoy[1] += 1.0;
        let mut nulls = noise.clone();
        nulls[7] = f64::NAN;
        let constant = vec![1.5; n];
        let all_null = vec![f64::NAN; n];
        let zeros = vec![0.0; n];
        let labels: Vec<Box<str>> = vec!["ok".into(), "unstable".into()];
        let ok = vec![0u32; n];
        let none = vec![ColumnValues::NULL_ID; n];
        let mut mixed = ok.clone();
        mixed[9] = 1;
        let index: Vec<i64> = (0..n as i64).collect();
        let columns = [
            ColumnValues::Int(&index),
            ColumnValues::Double(&noise),
            ColumnValues::Double(&decoy),
            ColumnValues::Double(&noise),
            ColumnValues::Double(&constant),
            ColumnValues::Double(&nulls),
            ColumnValues::Double(&all_null),
            ColumnValues::Double(&constant),
            ColumnValues::Double(&nulls),
            ColumnValues::Double(&zeros),
            ColumnValues::Double(&all_null),
            ColumnValues::Str {
                ids: &ok,
                labels: &labels,
            },
            ColumnValues::Str {
                ids: &none,
                labels: &labels,
            },
            ColumnValues::Str {
                ids: &mixed,
                labels: &labels,
            },
        ];
        let alone: Vec<EncodedChunk> = columns
            .iter()
            .map(|&c| {
                let mut fresh = PageEncoder::new().unwrap();
                fresh.encode(n, &mut std::iter::once(c)).unwrap()
            })
            .collect();
        let mut encoder = PageEncoder::new().unwrap();
        // Twice: the second chunk takes the constant columns' pages from the first.
        for round in 0..2 {
            let chunk = encoder.encode(n, &mut columns.iter().copied()).unwrap();
            let pages = page_bytes(&chunk);
            for (c, one) in alone.iter().enumerate() {
                assert_eq!(pages[c], page_bytes(one)[0], "round {round}, column {c}");
                let (got, want) = (&chunk.pages[c], &one.pages[0]);
                assert_eq!(
                    (got.uncompressed, got.physical, got.nulls, &got.range),
                    (want.uncompressed, want.physical, want.nulls, &want.range),
                    "round {round}, column {c}"
                );
            }
        }
        // The decoy is its own page (it differs from `noise` at one value).
        assert_ne!(page_bytes(&alone[1])[0], page_bytes(&alone[2])[0]);
        // A constant column of fewer rows (column 4 again) is not the page of more.
        let short = [
            ColumnValues::Int(&index[..100]),
            ColumnValues::Double(&noise[..100]),
            ColumnValues::Double(&decoy[..100]),
            ColumnValues::Double(&noise[..100]),
            ColumnValues::Double(&constant[..100]),
        ];
        let got = encoder.encode(100, &mut short.iter().copied()).unwrap();
        let want = PageEncoder::new()
            .unwrap()
            .encode(100, &mut short.iter().copied())
            .unwrap();
        assert_eq!(got.bytes, want.bytes);
        assert_ne!(page_bytes(&got)[4], page_bytes(&alone[4])[0]);
    }

    #[test]
    fn ranges_merge() {
        let mut r = Range::Double(1.0, 2.0);
        r.merge(&Range::Double(-3.0, 1.5));
        assert_eq!(r, Range::Double(-3.0, 2.0));
        let mut r = Range::Bool(true, true);
        r.merge(&Range::Bool(false, false));
        assert_eq!(r, Range::Bool(false, true));
        let mut r = Range::Str("ok".into(), "ok".into());
        r.merge(&Range::Str("infeasible".into(), "unstable".into()));
        assert_eq!(r, Range::Str("infeasible".into(), "unstable".into()));
    }
}
