//! Per-value tables of the planning path: what a contact `at` a location and its fixed hand
//! come to, computed once per distinct value of the sweep variable the location reads.
//!
//! A location grid sweeps each finger's `at` over one variable whose values repeat: the
//! fastest variable runs through its whole list once per step of the slower ones. For a
//! finger whose `at` reads exactly one numeric variable (the `s` of `at = s`, or the `t` of
//! `at = { piece | edge = K, t }`, whose `s` is resolved first), the placed contact (point, outward
//! normal with its cosine and sine, κo, or a corner) depends on that variable's value only,
//! and so do its joint values and limit outcome when the rest of its inputs (chain, base, tip
//! radius, object pose) are constant. [`PlanMemo`] keeps those per value index, filled the
//! first time a value is met. The tables hold the results of the same functions the untabled
//! path calls, so a tabled point is bit-identical to an untabled one.
//!
//! A value that is not one of the variable's grid values (a refined point between grid
//! values, [`super::super::refine`]) has no index and is computed directly. The tables are
//! sized at [`PointProgram::memo`](super::PointProgram::memo) (an allocation per evaluator,
//! none per point); a variable with more than [`MAX_VALUES`] values is not tabled. Units are
//! those of the grasp: m, rad, 1/m.
//!
//! Where a shape value depends on a sweep variable, nothing is tabled (the outline changes);
//! instead [`PlanMemo`] keeps the outline of each distinct set of shape values it has built
//! (allocating once per set, not at a point that repeats one).

use super::errors::{FieldPath, PointError, PointProblem};
use super::grid::SweepValues;
use super::spec::Scenario;
use crate::geometry::{Angle, Vec2};
use crate::shape::Outline;
use crate::status::Status;
use std::collections::HashMap;
use std::sync::Arc;

/// The most values a tabled variable may have (tables are one entry per value: about
/// 100 bytes each per finger and evaluator).
pub const MAX_VALUES: u64 = 1 << 14;

/// Explicit value lists longer than this are not searched for a value's index.
const MAX_SEARCHED: usize = 64;

/// A contact placed on the outline (what `place_at` writes into the grasp).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Placed {
    /// The boundary point, Σo (m).
    pub point: Vec2,
    /// The outward normal (zero at a corner).
    pub normal: Angle,
    /// κo (1/m; zero at a corner).
    pub kappa_o: f64,
    /// Within 1e-9 of a sharp corner (status `corner`).
    pub corner: bool,
}

/// A finger's step of the fixed-hand solve: the joint values it leaves and its status.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Solved {
    /// The joint values written into the chain.
    pub q: [f64; 2],
    /// The planning status of the finger and the field it names.
    pub flag: Option<(Status, &'static str)>,
}

/// One finger's tables over the values of the variable its `at` reads.
#[derive(Clone, Debug)]
pub(crate) struct FingerTable {
    placed: Box<[Option<Placed>]>,
    /// Only where the finger's other inputs to the solve are constant.
    solved: Option<Box<[Option<Solved>]>>,
}

impl FingerTable {
    /// Empty tables for `len` values.
    pub fn new(len: u64, solved: bool) -> Self {
        let n = len as usize;
        FingerTable {
            placed: vec![None; n].into_boxed_slice(),
            solved: solved.then(|| vec![None; n].into_boxed_slice()),
        }
    }

    /// The placed contact of value index `d`, computed by `f` the first time; `None` past
    /// the end of the table.
    #[inline]
    pub fn placed(&mut self, d: usize, f: impl FnOnce() -> Placed) -> Option<Placed> {
        Some(*self.placed.get_mut(d)?.get_or_insert_with(f))
    }

    /// The solve step of value index `d`, computed by `f` the first time; `None` where the
    /// finger's solve is not tabled.
    #[inline]
    pub fn solved(&mut self, d: usize, f: impl FnOnce() -> Solved) -> Option<Solved> {
        let slot = self.solved.as_mut()?.get_mut(d)?;
        Some(*slot.get_or_insert_with(f))
    }
}

/// The tables of one evaluator, per finger (`None`: the finger is not tabled), and the
/// outlines of a swept shape (one per distinct set of shape values, built the first time:
/// allocation happens then, not at a repeated value).
#[derive(Clone, Debug, Default)]
pub struct PlanMemo {
    pub(crate) fingers: Vec<Option<FingerTable>>,
    /// The outline of the current point, where a shape value is swept.
    pub(crate) current: Option<Arc<Outline>>,
    pub(crate) outlines: HashMap<Vec<u64>, Result<Arc<Outline>, PointError>>,
    pub(crate) values: Vec<f64>,
    pub(crate) key: Vec<u64>,
}

/// The most outlines of a swept shape kept (past it the cache starts afresh).
const MAX_OUTLINES: usize = 1024;

impl PlanMemo {
    /// The outline at the current point: the point's where a shape value is swept, else the
    /// scenario's.
    #[inline]
    pub(crate) fn outline<'a>(&'a self, scenario: &'a Scenario) -> Option<&'a Outline> {
        match &self.current {
            Some(o) => Some(o),
            None => scenario.object.shape.as_ref().map(|s| &*s.outline),
        }
    }

    /// Sets the current outline for the point at `vars` (nothing to do for a constant
    /// shape); where the point's shape values make no valid outline, that point's error
    /// (`invalid_input`).
    #[inline]
    pub(crate) fn shape_at(&mut self, scenario: &Scenario, vars: &[f64]) -> Result<(), PointError> {
        let Some(shape) = scenario.object.shape.as_ref().filter(|s| s.swept.is_some()) else {
            return Ok(());
        };
        self.current = None;
        if let Some(Err(e)) = shape.values_at(vars, &mut self.values) {
            return Err(PointError {
                field: FieldPath::top("object.shape"),
                problem: PointProblem::Eval(e),
            });
        }
        self.key.clear();
        self.key.extend(self.values.iter().map(|v| v.to_bits()));
        let built = match self.outlines.get(self.key.as_slice()) {
            Some(b) => b.clone(),
            None => {
                let b = shape.outline_at(vars);
                if self.outlines.len() >= MAX_OUTLINES {
                    self.outlines.clear();
                }
                self.outlines.insert(self.key.clone(), b.clone());
                b
            }
        };
        self.current = Some(built?);
        Ok(())
    }

    /// The outline of the current point, where a shape value is swept.
    pub fn current_outline(&self) -> Option<&Outline> {
        self.current.as_deref()
    }
}

/// The index of `v` among `values` when it is one of them bit for bit (see the module
/// header); `None` otherwise.
#[inline]
pub(crate) fn index_of(values: &SweepValues, v: f64) -> Option<usize> {
    let d = match values {
        SweepValues::Range { from, to, steps } => {
            if *steps <= 1 || to == from {
                0
            } else {
                let x = (v - from) / (to - from) * (*steps - 1) as f64;
                if !(x >= -0.5 && x < *steps as f64 - 0.5) {
                    return None;
                }
                x.round() as u64
            }
        }
        SweepValues::Numbers(list) if list.len() <= MAX_SEARCHED => {
            list.iter().position(|x| x.to_bits() == v.to_bits())? as u64
        }
        _ => return None,
    };
    (values.value(d).to_bits() == v.to_bits()).then_some(d as usize)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_values_have_their_index_and_others_none() {
        let r = SweepValues::Range {
            from: -0.2,
            to: 0.2,
            steps: 1000,
        };
        for d in 0..1000 {
            assert_eq!(index_of(&r, r.value(d)), Some(d as usize));
        }
        assert_eq!(index_of(&r, 0.5 * (r.value(3) + r.value(4))), None);
        assert_eq!(index_of(&r, 1.0), None);
        assert_eq!(index_of(&r, f64::NAN), None);
        let one = SweepValues::Range {
            from: 0.3,
            to: 0.3,
            steps: 1,
        };
        assert_eq!(index_of(&one, 0.3), Some(0));
        assert_eq!(index_of(&one, 0.4), None);
        let list = SweepValues::Numbers(vec![0.5, -0.0, 0.25]);
        assert_eq!(index_of(&list, 0.25), Some(2));
        assert_eq!(index_of(&list, -0.0), Some(1));
        assert_eq!(index_of(&list, 0.0), None, "bit for bit");
    }

    #[test]
    fn a_table_computes_each_value_once() {
        let mut t = FingerTable::new(3, true);
        let mut calls = 0;
        let p = Placed {
            point: Vec2::new(1.0, 2.0),
            normal: Angle::new(0.5),
            kappa_o: 3.0,
            corner: false,
        };
        for _ in 0..3 {
            assert_eq!(
                t.placed(1, || {
                    calls += 1;
                    p
                }),
                Some(p)
            );
        }
        assert_eq!(calls, 1);
        assert_eq!(t.placed(7, || p), None, "out of range");
        let s = Solved {
            q: [0.1, 0.2],
            flag: Some((Status::JointLimit, "limits")),
        };
        assert_eq!(t.solved(2, || s), Some(s));
        assert_eq!(t.solved(2, || unreachable!()), Some(s));
        let mut untabled = FingerTable::new(3, false);
        assert_eq!(untabled.solved(0, || s), None);
    }
}
