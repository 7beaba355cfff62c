//! The batches of an in-memory table (Python's `sweep` and `evaluate`): what
//! [`ColumnBuilder::finish`] does for a builder made [`ColumnBuilder::packed`]. A DOUBLE column
//! whose values repeat an earlier column's shares that column's Arrow array, a constant one
//! the array its builder made of the same value at an earlier batch, and the DOUBLE columns of
//! values of their own are copied, as far as they fill whole transparent huge pages, into one
//! anonymous mapping per batch (one page fault per 2 MiB instead of one per 4 KiB). Values and
//! units are those of the parent module: nothing here changes a bit of a column, only where
//! its bytes live.
//!
//! Arrow's array builders know neither huge pages nor which columns repeat, so the arrays are
//! made here from the builder's buffers (`memmap2` makes the mapping).

use super::{constant_bits, nan_nulls, same_bits, Column, ColumnBuilder};
use arrow_array::{ArrayRef, Float64Array};
use arrow_buffer::{Buffer, ScalarBuffer, ToByteSlice};
use std::sync::Arc;

/// Where the values of a DOUBLE column of a kept batch come from.
#[derive(Clone)]
enum Values {
    /// Its own (packed or handed over).
    Own,
    /// The array of an earlier column of the batch with the same bits.
    SameAs(usize),
    /// The same column's array of an earlier batch (a constant column).
    Shared(ArrayRef),
}

impl ColumnBuilder {
    /// The arrays of a batch that is kept ([`ColumnBuilder::packed`]) of `rows` rows. A DOUBLE
    /// column whose values are the same bits as an earlier column's (`lambda_min`, `lambda_1`
    /// and, unweighted, `weighted_lambda_min`; a sweep variable and the contact value it sets)
    /// shares that column's array, and a constant one (the scenario's fixed values) the array
    /// this builder made of the same value at an earlier batch; the other DOUBLE columns are
    /// packed on huge pages as far as they fill them. Arrow arrays are immutable, so sharing a
    /// buffer is invisible to readers (pyarrow, polars and pandas copy or share it as any
    /// other). On `benches/ex1_rolling_1e6.toml` 23 of a batch's 41 DOUBLE columns share
    /// (past each worker's first batch), so a Python sweep's table holds 161 MB of buffers
    /// instead of 343 MB, and the process peaks at 209 MB instead of 386 MB; the page faults
    /// saved took it from 1.55× to 1.20–1.23× the time of the CLI's Parquet sweep (medians
    /// of 15–21 pairs, 2026-12-25; the new pages of a table cost this virtual machine 0.05–0.8
    /// s of system time per process, varying from run to run).
    pub(super) fn kept_arrays(&mut self, rows: usize) -> Vec<ArrayRef> {
        let n = self.cols.len();
        if self.constants.len() < n {
            self.constants.resize(n, None);
        }
        let mut sources = vec![Values::Own; n];
        // Per column, the bits of its one value where it is a constant DOUBLE column.
        let mut constant: Vec<Option<u64>> = vec![None; n];
        let mut own: Vec<usize> = Vec::new();
        for c in 0..n {
            let Column::Double(v) = &self.cols[c] else {
                continue;
            };
            let v = &v[..rows];
            constant[c] = constant_bits(v);
            let cached = self.constants[c]
                .as_ref()
                .filter(|(bits, r, _)| *r == rows && constant[c] == Some(*bits));
            sources[c] = if let Some((_, _, array)) = cached {
                Values::Shared(array.clone())
            } else if let Some(&e) = own
                .iter()
                .find(|&&e| same_bits(v, doubles(&self.cols[e], rows)))
            {
                Values::SameAs(e)
            } else {
                own.push(c);
                Values::Own
            };
        }
        let owned: Vec<&[f64]> = own.iter().map(|&c| doubles(&self.cols[c], rows)).collect();
        let (values, packed) = match pack_doubles(&owned, rows) {
            Some((values, packed)) => (Some(values), packed),
            None => (None, 0),
        };
        let (capacity, pool) = (self.capacity, self.pool.clone());
        let mut arrays: Vec<ArrayRef> = Vec::with_capacity(n);
        let mut next = 0;
        for (c, source) in sources.into_iter().enumerate() {
            let array = match source {
                Values::Shared(array) => array,
                Values::SameAs(e) => arrays[e].clone(),
                Values::Own => match (&mut self.cols[c], &values) {
                    (Column::Double(v), Some(values)) if next < packed => {
                        let array = double_array(&v[..rows], values, next * rows);
                        next += 1;
                        array
                    }
                    (col, _) => col.take_array(rows, capacity, pool.as_deref()),
                },
            };
            if let Some(bits) = constant[c] {
                self.constants[c] = Some((bits, rows, array.clone()));
            }
            if let Column::Double(v) = &mut self.cols[c] {
                v.clear();
            }
            arrays.push(array);
        }
        arrays
    }
}

/// The first `rows` values of a DOUBLE column (empty for another type).
fn doubles(col: &Column, rows: usize) -> &[f64] {
    match col {
        Column::Double(v) => &v[..rows],
        _ => &[],
    }
}

/// The smallest batch (bytes of DOUBLE values) that [`ColumnBuilder::packed`] packs: one
/// huge page. Below it the columns go to Arrow as they are.
pub const PACK_MIN_BYTES: usize = HUGE_PAGE;

/// The size of a transparent huge page on x86-64 and (with 4 KiB base pages) aarch64.
const HUGE_PAGE: usize = 2 << 20;

/// The first `rows` values of as many of the first DOUBLE columns as fit in whole huge pages
/// (less than one column's bytes short of them), one after the other in column order, in an
/// anonymous mapping advised for huge pages (its length a multiple of [`HUGE_PAGE`], so that
/// the kernel aligns it and no huge page is faulted in for a few bytes), and how many
/// columns that is. The rest keep their own buffers (with 16384 rows, 16 columns fill 2 MiB
/// exactly). `None` for a batch smaller than [`PACK_MIN_BYTES`], or when the mapping fails
/// (the caller then hands over every column's own buffer).
fn pack_doubles(cols: &[&[f64]], rows: usize) -> Option<(Buffer, usize)> {
    let doubles = cols.len();
    let column_bytes = rows.checked_mul(8)?;
    let len = doubles.checked_mul(column_bytes)? / HUGE_PAGE * HUGE_PAGE;
    if len < PACK_MIN_BYTES {
        return None;
    }
    let packed = len / column_bytes;
    if packed == 0 {
        return None;
    }
    let bytes = packed * column_bytes;
    let mut map = memmap2::MmapOptions::new().len(len).map_anon().ok()?;
    // Advice only: where transparent huge pages are off (or on other systems), the mapping
    // has base pages.
    #[cfg(target_os = "linux")]
    let _ = map.advise(memmap2::Advice::HugePage);
    for (dst, v) in map[..bytes].chunks_exact_mut(column_bytes).zip(cols) {
        dst.copy_from_slice(v.to_byte_slice());
    }
    Some((Buffer::from(bytes::Bytes::from_owner(map)), packed))
}

/// The Arrow array of `v`, whose values are `values` from the `first`-th f64 on (a copy of
/// `v`), with the nulls of `v` (NaN).
fn double_array(v: &[f64], values: &Buffer, first: usize) -> ArrayRef {
    Arc::new(Float64Array::new(
        ScalarBuffer::new(values.clone(), first, v.len()),
        nan_nulls(v),
    ))
}
