//! Problem assembly: the force-assignment problem in scaled units, the variable and row layout
//! of each program, its constraint matrix (CSC, for Clarabel) and the same rows dense (for
//! polishing).
//!
//! Forces are divided by `max(grip, |W|)` and moments, taken about the contact centroid, by that
//! scale times the spread of the contact points about it (equivalent to moments about `p_o`
//! under force balance). Rows `0..3` are the equalities (force x, force y, moment); every other
//! row is an inequality `a_j·x ≤ b_j`.
//!
//! A high friction coefficient would put large numbers into the friction rows and into the
//! margin of `MaxMargin` (up to `μ` times the pushes), so those are scaled too: each friction
//! row `±γ̂ − μ λ̂ (+ τ̂) ≤ −margin` is divided by [`friction_row_scale`]`(μ) = max(1, μ)`, and
//! the `MaxMargin` LP's variable is `τ̃ = τ̂ / m` with the margin scale
//! `m = max(1, min μ_i)` over the rolling contacts (the margin is at most `min μ_i λ̂_i`). With
//! every `μ ≤ 1` both are 1 and the rows are the plain ones, bit for bit. Without this the
//! interior-point solve of `MaxMargin` at `μ = 10⁷` ended without a verdict from a cold start,
//! while a neighbouring grid point's remembered active set still certified: the status of a
//! point depended on the points solved before it.

use super::ForceProblem;
use crate::math::geometry::{cross, perp, Vec2};

/// Rows 0..3 are the equalities: force x, force y, moment.
pub(super) const EQ_ROWS: usize = 3;

/// Which optimisation problem a Clarabel solver holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Program {
    /// `min ½‖x‖²` (the `MinNorm` QP and stage 2 of the LP methods).
    LeastNorm,
    /// `min τ` with `λ_i ≤ τ`.
    MinMaxLp,
    /// `max τ` with `τ ≤ μ_i λ_i ∓ γ_i`, `τ ≥ 0`.
    MaxMarginLp,
}

/// The divisor of a rolling contact's two friction rows: `max(1, μ)`, so that the coefficient
/// of `λ̂` is at most 1 (see the module documentation).
pub(super) fn friction_row_scale(mu: f64) -> f64 {
    mu.max(1.0)
}

/// Variable and row indices of a program for the current contacts.
///
/// Variables: `λ̂_0..λ̂_{n−1}`, then `γ̂` of each rolling contact in order, then `τ̂` for the LPs
/// (`τ̃ = τ̂ / m` for `MaxMarginLp`, see [`ScaledProblem::margin_scale`]).
/// Rows: 3 equalities, `n` grip rows `−λ̂_i ≤ −grip_i`, `n` upper rows (`λ̂_i ≤ upper_i`, or
/// `λ̂_i − τ̂ ≤ 0` for `MinMaxLp`), for `MinMaxLp` with a shared limit one row `τ̂ ≤ limit`, with
/// contacts' own limits `n` rows `λ̂_i ≤ limit_i`, two friction rows `(±γ̂ − μ λ̂ (+ m τ̃)) / d ≤
/// −margin / d` per rolling contact (`d` = [`friction_row_scale`]`(μ)`), and for `MaxMarginLp`
/// the row `−τ̃ ≤ 0`. A contact without an upper bound
/// among rows that others have keeps its row as `0·λ̂_i ≤ 1` (never active), so that the
/// program, `upper`, `own` and the contact modes alone fix the sparsity pattern.
#[derive(Clone, Copy)]
pub(super) struct Layout {
    pub(super) program: Program,
    /// There is a shared upper bound (`limit`, or stage 2 of `MinMax`).
    pub(super) upper: bool,
    /// Some contact has its own limit ([`ScaledProblem::own_limits`]).
    pub(super) own: bool,
    n: usize,
    rolling_count: usize,
}

impl Layout {
    pub(super) fn new(program: Program, scaled: &ScaledProblem, upper: bool) -> Self {
        let (n, rolling_count) = (scaled.rolling.len(), scaled.rolling_contacts.len());
        Self {
            program,
            upper,
            own: scaled.own_limits,
            n,
            rolling_count,
        }
    }

    pub(super) fn vars(&self) -> usize {
        self.n + self.rolling_count + usize::from(self.program != Program::LeastNorm)
    }

    pub(super) fn tau_column(&self) -> usize {
        self.n + self.rolling_count
    }

    pub(super) fn has_upper_rows(&self) -> bool {
        self.program == Program::MinMaxLp || self.upper || self.own
    }

    /// The rows `λ̂_i ≤ limit_i` of `MinMaxLp` with contacts' own limits (its upper rows hold
    /// the epigraph).
    fn has_limit_rows(&self) -> bool {
        self.program == Program::MinMaxLp && self.own
    }

    fn limit_row(&self, i: usize) -> usize {
        EQ_ROWS + 2 * self.n + i
    }

    pub(super) fn grip_row(&self, i: usize) -> usize {
        EQ_ROWS + i
    }

    pub(super) fn upper_row(&self, i: usize) -> usize {
        EQ_ROWS + self.n + i
    }

    pub(super) fn tau_limit_row(&self) -> Option<usize> {
        let first = EQ_ROWS + self.n + if self.has_upper_rows() { self.n } else { 0 };
        (self.program == Program::MinMaxLp && self.upper && !self.own).then_some(first)
    }

    /// First of the two friction rows of rolling variable `r` (`+γ̂`, then `−γ̂`).
    pub(super) fn friction_row(&self, r: usize) -> usize {
        let first = EQ_ROWS + self.n + if self.has_upper_rows() { self.n } else { 0 };
        let limits = if self.has_limit_rows() { self.n } else { 0 };
        first + usize::from(self.tau_limit_row().is_some()) + limits + 2 * r
    }

    pub(super) fn tau_sign_row(&self) -> Option<usize> {
        (self.program == Program::MaxMarginLp).then(|| self.friction_row(self.rolling_count))
    }

    pub(super) fn rows(&self) -> usize {
        self.friction_row(self.rolling_count) + usize::from(self.tau_sign_row().is_some())
    }
}

/// Right-hand sides that vary between the stages (scaled units).
#[derive(Clone, Copy)]
pub(super) struct Bounds {
    /// Upper bound on every `λ̂` (on `τ̂` for `MinMaxLp`), if any.
    pub(super) upper: Option<f64>,
    /// Required friction margin `μ λ̂ − |γ̂|` at every rolling contact (scaled force units,
    /// `τ̂`, not `τ̃`).
    pub(super) margin: f64,
}

/// The problem in scaled units: forces divided by `force_scale`, moments about the contact
/// centroid divided by `force_scale · length_scale`.
#[derive(Default)]
pub(super) struct ScaledProblem {
    pub(super) force_scale: f64,
    pub(super) rolling: Vec<bool>,
    /// The centroid of the contact points (Σb, m), the point moments are taken about.
    pub(super) centroid: Vec2,
    /// The length scale of moments (m).
    pub(super) length: f64,
    /// Coefficients of `λ̂_i` in the three equalities.
    pub(super) normal_columns: Vec<[f64; 3]>,
    /// Per rolling variable: its contact, `μ`, and the coefficients of `γ̂` in the equalities.
    pub(super) rolling_contacts: Vec<(usize, f64, [f64; 3])>,
    pub(super) eq_rhs: [f64; 3],
    /// Per contact: its smallest normal push.
    grips: Vec<f64>,
    /// Per contact: its largest normal push, where it has one (only with `own_limits`).
    limits: Vec<Option<f64>>,
    /// Some contact has its own limit: the limits are per contact (`limits`, which hold the
    /// shared one for the others) and `limit` is `None`.
    pub(super) own_limits: bool,
    /// The shared limit, where no contact has its own.
    pub(super) limit: Option<f64>,
    /// The unit of the `MaxMargin` LP's variable: `τ̂ = margin_scale · τ̃`, with
    /// `margin_scale = max(1, min μ_i)` over the rolling contacts (1 without any).
    pub(super) margin_scale: f64,
}

impl ScaledProblem {
    pub(super) fn load(&mut self, problem: &ForceProblem<'_>) {
        let contacts = problem.contacts;
        let centroid = contacts.iter().map(|c| c.point).sum::<Vec2>() / contacts.len() as f64;
        let weight = problem.weight;
        let mut length = contacts
            .iter()
            .map(|c| (c.point - centroid).norm())
            .fold(0.0, f64::max);
        if weight != Vec2::zeros() {
            length = length.max((problem.com - centroid).norm());
        }
        let length = if length > 0.0 { length } else { 1.0 };
        let force = contacts
            .iter()
            .fold(problem.grip, |m, c| m.max(c.grip_in(problem)))
            .max(weight.norm());
        let force = if force > 0.0 {
            force
        } else {
            let largest = contacts
                .iter()
                .filter_map(|c| c.limit_in(problem))
                .fold(problem.limit.unwrap_or(0.0), f64::max);
            Some(largest).filter(|&l| l > 0.0).unwrap_or(1.0)
        };
        self.force_scale = force;
        self.centroid = centroid;
        self.length = length;
        self.rolling.clear();
        self.normal_columns.clear();
        self.rolling_contacts.clear();
        for (i, c) in contacts.iter().enumerate() {
            let arm = c.point - centroid;
            let tangent = perp(c.normal);
            self.rolling.push(c.friction.is_some());
            self.normal_columns
                .push([-c.normal.x, -c.normal.y, -cross(arm, c.normal) / length]);
            if let Some(mu) = c.friction {
                let column = [tangent.x, tangent.y, cross(arm, tangent) / length];
                self.rolling_contacts.push((i, mu, column));
            }
        }
        let least_mu = self
            .rolling_contacts
            .iter()
            .map(|rc| rc.1)
            .fold(f64::INFINITY, f64::min);
        self.margin_scale = if least_mu.is_finite() {
            least_mu.max(1.0)
        } else {
            1.0
        };
        let weight_moment = cross(problem.com - centroid, weight);
        self.eq_rhs = [
            -weight.x / force,
            -weight.y / force,
            -weight_moment / (length * force),
        ];
        self.grips.clear();
        self.grips
            .extend(contacts.iter().map(|c| c.grip_in(problem) / force));
        self.own_limits = contacts.iter().any(|c| c.limit.is_some());
        self.limits.clear();
        if self.own_limits {
            self.limits.extend(
                contacts
                    .iter()
                    .map(|c| c.limit_in(problem).map(|l| l / force)),
            );
            self.limit = None;
        } else {
            self.limit = problem.limit.map(|l| l / force);
        }
    }

    /// The largest friction coefficient of the rolling contacts (0 without any).
    pub(super) fn largest_friction(&self) -> f64 {
        self.rolling_contacts.iter().fold(0.0, |m, rc| m.max(rc.1))
    }

    /// Contact i's own upper bound (scaled), where limits are per contact.
    fn own_limit(&self, i: usize) -> Option<f64> {
        self.limits.get(i).copied().flatten()
    }

    /// The bounds of contact `i`'s normal push `λ̂_i`: lower, and upper if any.
    pub(super) fn normal_bounds(&self, i: usize) -> (f64, Option<f64>) {
        let upper = if self.own_limits {
            self.own_limit(i)
        } else {
            self.limit
        };
        (self.grips[i], upper)
    }
}

/// A program's constraint matrix (CSC) and right-hand side, rebuilt in place for every solve.
#[derive(Default)]
pub(super) struct Assembly {
    pub(super) colptr: Vec<usize>,
    pub(super) rowval: Vec<usize>,
    pub(super) nzval: Vec<f64>,
    pub(super) b: Vec<f64>,
}

impl Assembly {
    pub(super) fn build(&mut self, layout: &Layout, scaled: &ScaledProblem, bounds: Bounds) {
        self.colptr.clear();
        self.rowval.clear();
        self.nzval.clear();
        self.colptr.push(0);
        let program = layout.program;
        let mut rolling = scaled.rolling_contacts.iter().enumerate().peekable();
        for (i, column) in scaled.normal_columns.iter().enumerate() {
            for (row, &v) in column.iter().enumerate() {
                self.entry(row, v);
            }
            self.entry(layout.grip_row(i), -1.0);
            if layout.has_upper_rows() {
                // Without a bound of either kind the row is `0 ≤ 1` (see [`Layout`]).
                let bounded = program == Program::MinMaxLp
                    || bounds.upper.is_some()
                    || scaled.own_limit(i).is_some();
                self.entry(layout.upper_row(i), if bounded { 1.0 } else { 0.0 });
            }
            if layout.has_limit_rows() {
                let bounded = scaled.own_limit(i).is_some();
                self.entry(layout.limit_row(i), if bounded { 1.0 } else { 0.0 });
            }
            if let Some(&(r, &(_, mu, _))) = rolling.peek().filter(|(_, rc)| rc.0 == i) {
                let v = -mu / friction_row_scale(mu);
                self.entry(layout.friction_row(r), v);
                self.entry(layout.friction_row(r) + 1, v);
                rolling.next();
            }
            self.colptr.push(self.rowval.len());
        }
        for (r, &(_, mu, ref column)) in scaled.rolling_contacts.iter().enumerate() {
            for (row, &v) in column.iter().enumerate() {
                self.entry(row, v);
            }
            let v = 1.0 / friction_row_scale(mu);
            self.entry(layout.friction_row(r), v);
            self.entry(layout.friction_row(r) + 1, -v);
            self.colptr.push(self.rowval.len());
        }
        match program {
            Program::LeastNorm => {}
            Program::MinMaxLp => {
                for i in 0..layout.n {
                    self.entry(layout.upper_row(i), -1.0);
                }
                if let Some(row) = layout.tau_limit_row() {
                    self.entry(row, 1.0);
                }
                self.colptr.push(self.rowval.len());
            }
            Program::MaxMarginLp => {
                for (r, &(_, mu, _)) in scaled.rolling_contacts.iter().enumerate() {
                    let v = scaled.margin_scale / friction_row_scale(mu);
                    self.entry(layout.friction_row(r), v);
                    self.entry(layout.friction_row(r) + 1, v);
                }
                if let Some(row) = layout.tau_sign_row() {
                    self.entry(row, -1.0);
                }
                self.colptr.push(self.rowval.len());
            }
        }

        self.b.clear();
        self.b.resize(layout.rows(), 0.0);
        self.b[..EQ_ROWS].copy_from_slice(&scaled.eq_rhs);
        for i in 0..layout.n {
            self.b[layout.grip_row(i)] = -scaled.grips[i];
            if layout.has_upper_rows() && program != Program::MinMaxLp {
                self.b[layout.upper_row(i)] = match (bounds.upper, scaled.own_limit(i)) {
                    (Some(u), Some(l)) => u.min(l),
                    (Some(u), None) => u,
                    (None, Some(l)) => l,
                    (None, None) => 1.0,
                };
            }
            if layout.has_limit_rows() {
                self.b[layout.limit_row(i)] = scaled.own_limit(i).unwrap_or(1.0);
            }
        }
        if let Some(row) = layout.tau_limit_row() {
            self.b[row] = bounds.upper.unwrap_or(0.0);
        }
        for (r, &(_, mu, _)) in scaled.rolling_contacts.iter().enumerate() {
            let v = -bounds.margin / friction_row_scale(mu);
            self.b[layout.friction_row(r)] = v;
            self.b[layout.friction_row(r) + 1] = v;
        }
    }

    /// The phase-1 LP of `ForceAssigner::classify_unsettled` over the least-norm rows, variables
    /// `[x, t]`: rows `±(a_k x − b_k) − t ≤ 0` for the equalities (rows `2k`, `2k + 1`),
    /// `a_j x − t ≤ b_j` for the inequalities (row `j + 3`), and `−t ≤ 0` last.
    pub(super) fn build_phase_one(&mut self, rows: &DenseRows) {
        self.colptr.clear();
        self.rowval.clear();
        self.nzval.clear();
        self.colptr.push(0);
        for col in 0..rows.vars {
            for k in 0..EQ_ROWS {
                let value = rows.row(k)[col];
                self.entry(2 * k, value);
                self.entry(2 * k + 1, -value);
            }
            for j in EQ_ROWS..rows.count {
                self.entry(j + EQ_ROWS, rows.row(j)[col]);
            }
            self.colptr.push(self.rowval.len());
        }
        let count = rows.count + EQ_ROWS + 1;
        for row in 0..count {
            self.entry(row, -1.0);
        }
        self.colptr.push(self.rowval.len());
        self.b.clear();
        for k in 0..EQ_ROWS {
            self.b.extend([rows.b[k], -rows.b[k]]);
        }
        self.b.extend_from_slice(&rows.b[EQ_ROWS..]);
        self.b.push(0.0);
    }

    fn entry(&mut self, row: usize, value: f64) {
        self.rowval.push(row);
        self.nzval.push(value);
    }
}

/// A program's rows as a dense row-major matrix, for polishing.
#[derive(Default)]
pub(super) struct DenseRows {
    /// Incremented by every `load`, so a polish can tell whether it is of the current rows.
    pub(super) version: u64,
    pub(super) count: usize,
    pub(super) vars: usize,
    pub(super) a: Vec<f64>,
    pub(super) b: Vec<f64>,
}

impl DenseRows {
    pub(super) fn load(&mut self, layout: &Layout, assembly: &Assembly) {
        self.version += 1;
        self.count = layout.rows();
        self.vars = layout.vars();
        self.a.clear();
        self.a.resize(self.count * self.vars, 0.0);
        for col in 0..self.vars {
            for k in assembly.colptr[col]..assembly.colptr[col + 1] {
                self.a[assembly.rowval[k] * self.vars + col] = assembly.nzval[k];
            }
        }
        self.b.clear();
        self.b.extend_from_slice(&assembly.b);
    }

    pub(super) fn row(&self, j: usize) -> &[f64] {
        &self.a[j * self.vars..(j + 1) * self.vars]
    }

    /// `b_j − a_j·x` (negative: violated inequality).
    pub(super) fn slack(&self, j: usize, x: &[f64]) -> f64 {
        self.b[j] - dot(self.row(j), x)
    }

    /// Scale for tolerances on row `j` at `x`: `max(1, |b_j|, max|x_k|)`, the size of the terms
    /// of `b_j − a_j·x` and of the rounding errors in a polished `x` (scaled rows have entries of
    /// order 1).
    pub(super) fn scale(&self, j: usize, x: &[f64]) -> f64 {
        x.iter()
            .fold(self.b[j].abs().max(1.0), |m, v| m.max(v.abs()))
    }
}

pub(super) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::forces::equilibrium::fixtures::{held, squeeze};

    #[test]
    fn layout_rows_are_contiguous_and_distinct() {
        let contacts = squeeze(Some(0.5));
        let mut scaled = ScaledProblem::default();
        scaled.load(&held(&contacts));
        for program in [Program::LeastNorm, Program::MinMaxLp, Program::MaxMarginLp] {
            for upper in [false, true] {
                let layout = Layout::new(program, &scaled, upper);
                let mut rows: Vec<usize> = (0..EQ_ROWS).collect();
                for i in 0..layout.n {
                    rows.push(layout.grip_row(i));
                    if layout.has_upper_rows() {
                        rows.push(layout.upper_row(i));
                    }
                }
                rows.extend(layout.tau_limit_row());
                for r in 0..layout.rolling_count {
                    rows.extend([layout.friction_row(r), layout.friction_row(r) + 1]);
                }
                rows.extend(layout.tau_sign_row());
                rows.sort_unstable();
                assert_eq!(
                    rows,
                    (0..layout.rows()).collect::<Vec<_>>(),
                    "{program:?} {upper}"
                );
            }
        }
    }
}
