//! Running a scenario: one grid point end to end ([`point`]), the one row definition of every
//! writer ([`row`]: CSV text, [`columns`]: Arrow columns), the parallel sweep ([`sweep`]), the best
//! list's rules and its local refinement ([`select`], [`refine`]), reading back and joining
//! runs ([`resume`], [`merge`], [`merge_best`]), the resumable Parquet writer ([`parquet_out`]) and the
//! perturbations of `[select] robust` ([`robust`]). Grid values come from the index, so
//! results do not depend on the thread count.

pub mod columns;
pub mod merge;
pub mod merge_best;
pub mod parquet_out;
pub mod point;
pub mod refine;
pub mod resume;
pub mod robust;
pub mod row;
pub mod select;
pub mod sweep;
