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
//! values, `run::refine`) has no index and is computed directly. The tables are
//! sized at [`PointProgram::memo`](super::PointProgram::memo) (an allocation per evaluator,
//! none per point); a variable with more than [`MAX_VALUES`] values is not tabled. Units are
//! those of the grasp: m, rad, 1/m.
//!
//! The perturbed points of `[select] robust` (`run::robust`) are off the grid, but perturbation
//! j of a variable is the fixed offset δ_j added to the nominal value, so its value at grid
//! value d, g_d + δ_j, repeats as often as g_d does. The evaluator of the perturbed points
//! ([`PointProgram::memo_perturbed`](super::PointProgram::memo_perturbed)) keeps, for a finger
//! whose variable is varied, one entry per (d, j) at d·S + j (S = the perturbations kept per
//! value, [`MAX_PERTURBED`] entries at most; past S a perturbation is computed directly), and
//! [`PlanMemo::set_sample`] says which j the point is. The key is checked on every look-up:
//! (d, j) is an entry of the value x only where g_d + δ_j equals x bit for bit (computed as
//! `run::robust::perturbed` computes it), so an entry always holds the results for exactly
//! the value looked up, whatever point filled it first.
//!
//! The sweep's collision test is tabled the same way, one finger at a time: a finger's own
//! part of it ([`finger_collision`](crate::mechanics::collision::finger_collision): its chain and tip
//! circle against the object) reads only the outline, the object pose and that finger's placed
//! contact, joint values, base and tip radius, so where those are constants or come from the
//! tables above, its result is kept per value index too (or once, for a finger whose inputs
//! are all constant: a clamp at a set place) in a [`CollisionTable`], filled by the point
//! evaluator (`point.rs`) with the result of the same function. The pairs of tip circles are
//! tested at every point (they read two fingers).
//!
//! Where a shape value depends on a sweep variable, nothing is tabled (the outline changes);
//! instead [`PlanMemo`] keeps the outline of each distinct set of shape values it has built
//! (allocating once per set, not at a point that repeats one).

use super::errors::{FieldPath, PointError, PointProblem};
use super::grid::SweepValues;
use super::spec::Scenario;
use crate::math::geometry::{Angle, Vec2};
use crate::mechanics::collision::Collision;
use crate::mechanics::shape::Outline;
use crate::model::status::Status;
use std::collections::HashMap;
use std::sync::Arc;

/// The most values a tabled variable may have (tables are one entry per value: about
/// 100 bytes each per finger and evaluator).
pub const MAX_VALUES: u64 = 1 << 14;

/// The most entries of one perturbed table (values × perturbations kept per value; each entry
/// about 150 bytes per finger and evaluator, so about 20 MB at most).
pub const MAX_PERTURBED: u64 = 1 << 17;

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
    /// Where the variable is perturbed (the evaluator of `[select] robust`'s perturbed
    /// points): the offset δ_j of each perturbation j kept, S = its length entries per value
    /// (see the module header). `None`: one entry per value, whatever the perturbation.
    offsets: Option<Box<[f64]>>,
}

impl FingerTable {
    /// Empty tables for `len` values, each with `offsets.len()` perturbations where
    /// `offsets` is given (at least one: `offsets[0]` is perturbation 0's).
    pub fn new(len: u64, solved: bool, offsets: Option<Box<[f64]>>) -> Self {
        let n = len as usize * offsets.as_ref().map_or(1, |o| o.len().max(1));
        FingerTable {
            placed: vec![None; n].into_boxed_slice(),
            solved: solved.then(|| vec![None; n].into_boxed_slice()),
            offsets,
        }
    }

    /// The entry of the value `x` of the finger's variable (grid values `values`) at
    /// perturbation `sample`: `None` where `x` is not g_d + δ_sample bit for bit for a grid
    /// value g_d (or g_d itself, for a table without perturbations), or past the
    /// perturbations kept. Allocation-free.
    #[inline]
    pub fn entry(&self, values: &SweepValues, x: f64, sample: usize) -> Option<usize> {
        match &self.offsets {
            None => index_of(values, x),
            Some(o) => {
                let d = index_shifted(values, x, Some(*o.get(sample)?))?;
                Some(d * o.len() + sample)
            }
        }
    }

    /// The number of entries (of [`FingerTable::entry`]).
    pub fn len(&self) -> usize {
        self.placed.len()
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

/// One finger's own collision results ([`crate::mechanics::collision::finger_collision`]) per value
/// index of its location variable, or a single entry for a finger whose inputs are all
/// constant; `None` until the first point with that value computes it.
#[derive(Clone, Debug)]
pub(crate) struct CollisionTable {
    results: Box<[Option<Option<Collision>>]>,
}

impl CollisionTable {
    /// An empty table of `len` entries.
    pub fn new(len: u64) -> Self {
        CollisionTable {
            results: vec![None; len as usize].into_boxed_slice(),
        }
    }
}

/// The tables of one evaluator, per finger (`None`: the finger is not tabled), and the
/// outlines of a swept shape (one per distinct set of shape values, built the first time:
/// allocation happens then, not at a repeated value).
#[derive(Clone, Debug, Default)]
pub struct PlanMemo {
    pub(crate) fingers: Vec<Option<FingerTable>>,
    /// Per finger, its own collision results (`None`: not tabled).
    pub(crate) collisions: Vec<Option<CollisionTable>>,
    /// The outline of the current point, where a shape value is swept.
    pub(crate) current: Option<Arc<Outline>>,
    pub(crate) outlines: HashMap<Vec<u64>, Result<Arc<Outline>, PointError>>,
    pub(crate) values: Vec<f64>,
    pub(crate) key: Vec<u64>,
    /// Per finger, its entry in `fingers` (and a by-value `collisions`) at the current point
    /// (`None`: not tabled there), looked up once per point by `instantiate_memo`.
    pub(crate) entries: Vec<Option<usize>>,
    /// The perturbation of `[select] robust` the current point is (0: the nominal point, or
    /// any point of an evaluator without perturbed tables); see [`PlanMemo::set_sample`].
    pub(crate) sample: usize,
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

    /// Finger `i`'s own collision result kept at entry `d`
    /// ([`PointProgram::collision_entry`](super::PointProgram)): `None` where it is not known
    /// yet (or the finger is not tabled), `Some(None)` for no collision.
    #[inline]
    pub(crate) fn collision(&self, i: usize, d: usize) -> Option<Option<Collision>> {
        *self.collisions.get(i)?.as_ref()?.results.get(d)?
    }

    /// Keeps `result` as finger `i`'s own collision result at entry `d` (nothing where the
    /// finger is not tabled).
    #[inline]
    pub(crate) fn keep_collision(&mut self, i: usize, d: usize, result: Option<Collision>) {
        let entry = self
            .collisions
            .get_mut(i)
            .and_then(Option::as_mut)
            .and_then(|t| t.results.get_mut(d));
        if let Some(e) = entry {
            *e = Some(result);
        }
    }

    /// The outline of the current point, where a shape value is swept.
    pub fn current_outline(&self) -> Option<&Outline> {
        self.current.as_deref()
    }

    /// The points instantiated next are perturbation `sample` of `[select] robust` (0: a
    /// nominal point): the perturbed tables look their values up at that perturbation's
    /// entries. A wrong `sample` costs speed, never correctness (the key is checked; see the
    /// module header).
    pub fn set_sample(&mut self, sample: usize) {
        self.sample = sample;
    }
}

/// The index of `v` among `values` when it is one of them bit for bit (see the module
/// header); `None` otherwise.
#[inline]
pub(crate) fn index_of(values: &SweepValues, v: f64) -> Option<usize> {
    index_shifted(values, v, None)
}

/// The index d of the grid value g_d with g_d + `shift` = `v` bit for bit (g_d = `v` without a
/// shift; the sum is the one `run::robust::perturbed` makes); `None` where there is none.
#[inline]
fn index_shifted(values: &SweepValues, v: f64, shift: Option<f64>) -> Option<usize> {
    let shifted = |g: f64| match shift {
        Some(s) => g + s,
        None => g,
    };
    let d = match values {
        SweepValues::Range { from, to, steps } => {
            if *steps <= 1 || to == from {
                0
            } else {
                // The candidate; the check below decides.
                let g = match shift {
                    Some(s) => v - s,
                    None => v,
                };
                let x = (g - from) / (to - from) * (*steps - 1) as f64;
                if !(x >= -0.5 && x < *steps as f64 - 0.5) {
                    return None;
                }
                x.round() as u64
            }
        }
        SweepValues::Numbers(list) if list.len() <= MAX_SEARCHED => {
            list.iter()
                .position(|&g| shifted(g).to_bits() == v.to_bits())? as u64
        }
        _ => return None,
    };
    (shifted(values.value(d)).to_bits() == v.to_bits()).then_some(d as usize)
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
    fn a_perturbed_value_has_its_entry_and_others_none() {
        let offsets = [0.0, 0.0031, -0.0017, 1e-12];
        let r = SweepValues::Range {
            from: -0.2,
            to: 0.2,
            steps: 1000,
        };
        let list = SweepValues::Numbers(vec![0.5, -0.0, 0.25]);
        for values in [&r, &list] {
            let n = values.len();
            let t = FingerTable::new(n, true, Some(offsets.into()));
            assert_eq!(t.len(), n as usize * offsets.len());
            for d in 0..n {
                for (j, &o) in offsets.iter().enumerate() {
                    let x = values.value(d) + o;
                    assert_eq!(
                        t.entry(values, x, j),
                        Some(d as usize * 4 + j),
                        "({d}, {j})"
                    );
                }
                // Past the perturbations kept, and at another perturbation's offset.
                assert_eq!(t.entry(values, values.value(d) + 0.0031, 5), None);
                assert_eq!(t.entry(values, values.value(d) + 0.0031, 2), None);
                assert_eq!(t.entry(values, values.value(d) + 0.00311, 1), None);
            }
            // Without offsets: the plain index, whatever the perturbation.
            let plain = FingerTable::new(n, false, None);
            assert_eq!(plain.entry(values, values.value(2), 3), Some(2));
        }
    }

    #[test]
    fn a_table_computes_each_value_once() {
        let mut t = FingerTable::new(3, true, None);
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
        let mut untabled = FingerTable::new(3, false, None);
        assert_eq!(untabled.solved(0, || s), None);
    }
}
