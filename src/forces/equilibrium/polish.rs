//! Polishing: the exact least-norm point on an active set of rows, and the corrections of that
//! set until the KKT conditions hold.
//!
//! An interior-point solution is only accurate to the solver's tolerance. On the rows it shows as
//! active, the equality-constrained problem `min ½‖x‖²` is solved exactly by modified
//! Gram–Schmidt (with re-orthogonalisation); the point is then checked for primal feasibility of
//! every inequality and dual-feasible (non-negative) multipliers of the active ones, and the set
//! corrected a few times ([`Polisher::refine`]), or found afresh by a primal active-set descent
//! ([`Polisher::descend`]). All quantities are in the scaled units of [`super::problem`].

use super::problem::{dot, DenseRows, EQ_ROWS};

/// Allowed violation of an inequality by a polished point (scaled units, relative to
/// `DenseRows::scale`).
const FEASIBILITY_TOL: f64 = 1e-11;

/// A polished point's row counts as active when its slack is at most this (as above).
pub(super) const ACTIVE_TOL: f64 = 1e-11;

/// Largest wrong-signed KKT multiplier still accepted (scaled units, relative to `max(1, max|x|)`
/// for the least-norm multipliers).
pub(super) const MULTIPLIER_TOL: f64 = 1e-10;

/// A row whose component orthogonal to the previous active rows is shorter than this fraction of
/// `max(1, its length)` is treated as linearly dependent on them (scaled rows have entries of
/// order 1, so a row of rounding-level entries, as from `sin(π)`, counts as zero).
const DEPENDENCE_TOL: f64 = 1e-9;

/// Active-set corrections allowed while polishing one solution.
const MAX_POLISH_STEPS: usize = 10;

/// Removes from `v` its components along the orthonormal rows of `basis` (modified Gram–Schmidt;
/// a second pass only when the first cancelled more than half of `v`'s length, as "twice is
/// enough"), adding them to `projection` and applying the same to `rhs` with `basis_rhs`.
/// Returns the largest term subtracted from `rhs`, the scale of its rounding error.
fn orthogonalize(
    basis: &[f64],
    basis_rhs: &[f64],
    v: &mut [f64],
    rhs: &mut f64,
    projection: &mut [f64],
) -> f64 {
    let length2 = dot(v, v);
    let mut eliminated = 0.0_f64;
    for pass in 0..2 {
        let rows = basis.chunks_exact(v.len()).zip(basis_rhs);
        for ((q, beta), p) in rows.zip(projection.iter_mut()) {
            let h = dot(q, v);
            for (w, qv) in v.iter_mut().zip(q) {
                *w -= h * qv;
            }
            *rhs -= h * beta;
            *p += h;
            eliminated = eliminated.max((h * beta).abs());
        }
        if pass == 0 && 2.0 * dot(v, v) > length2 {
            break;
        }
    }
    eliminated
}

/// Solves `min ½‖x‖²` subject to the equalities and a set of inequality rows held as
/// equalities, by modified Gram–Schmidt (with re-orthogonalisation) over the rows in order, and
/// refines that active set until the KKT conditions hold.
#[derive(Default)]
pub(super) struct Polisher {
    /// Inequality rows held active, in processing order.
    pub(super) active: Vec<usize>,
    /// `DenseRows::version` of the rows of the last `solve`.
    pub(super) solved_version: u64,
    /// Whether each row is in `active` (or is an equality).
    is_active: Vec<bool>,
    /// The least-norm point on the active rows.
    pub(super) x: Vec<f64>,
    /// Per row of `[0, 1, 2] ++ active`: the `u_j` of `x = Σ u_j a_j` (0 for dependent rows).
    /// The inequality multiplier of the KKT conditions `x + Σ w_j a_j = 0` is `w_j = −u_j`.
    coefficients: Vec<f64>,
    /// Orthonormal basis of the independent active rows (row-major) and its right-hand sides.
    basis: Vec<f64>,
    basis_rhs: Vec<f64>,
    /// Position (in `[0, 1, 2] ++ active`) of each basis row.
    basis_source: Vec<usize>,
    /// Lower-triangular `L` with `a_source(i) = Σ_l L[i][l] q_l` (row-major, stride = vars).
    triangle: Vec<f64>,
    /// Projections of the current row on the basis (the next row of `L`).
    projection: Vec<f64>,
    /// Coefficients of a unit vector in the active rows (see `express_unit_vector`).
    pub(super) expression: Vec<f64>,
    /// Iterate and step of [`Self::descend`].
    current: Vec<f64>,
    direction: Vec<f64>,
    /// Positions of dependent rows that the earlier rows contradict.
    contradicted: Vec<usize>,
    work: Vec<f64>,
}

impl Polisher {
    /// Sets the active inequality rows (row indices ≥ 3, in processing order).
    pub(super) fn start(&mut self, rows: &DenseRows, active: impl Iterator<Item = usize>) {
        self.active.clear();
        self.active.extend(active);
        self.is_active.clear();
        self.is_active.resize(rows.count, false);
        self.is_active[..EQ_ROWS].fill(true);
        for &j in &self.active {
            self.is_active[j] = true;
        }
    }

    /// The number of independent rows (equalities and active) of the last `solve`.
    pub(super) fn rank(&self) -> usize {
        self.basis_source.len()
    }

    fn selected(&self, position: usize) -> usize {
        if position < EQ_ROWS {
            position
        } else {
            self.active[position - EQ_ROWS]
        }
    }

    /// Computes `x` and `coefficients` for the current active set. An active inequality row that
    /// depends on earlier rows which contradict it cannot hold as an equality and leaves the
    /// active set (it is then slack or violated at `x`). `false` if the equalities contradict each
    /// other or the numbers are not finite.
    pub(super) fn solve(&mut self, rows: &DenseRows) -> bool {
        self.solved_version = rows.version;
        let vars = rows.vars;
        self.basis.clear();
        self.basis_rhs.clear();
        self.basis_source.clear();
        self.contradicted.clear();
        self.triangle.clear();
        self.triangle.resize(vars * vars, 0.0);
        for position in 0..EQ_ROWS + self.active.len() {
            let j = self.selected(position);
            let row = rows.row(j);
            self.work.clear();
            self.work.extend_from_slice(row);
            let mut rhs = rows.b[j];
            let accepted = self.basis_source.len();
            self.projection.clear();
            self.projection.resize(accepted, 0.0);
            let eliminated = orthogonalize(
                &self.basis,
                &self.basis_rhs,
                &mut self.work,
                &mut rhs,
                &mut self.projection,
            );
            let length = dot(row, row).sqrt();
            let residual = dot(&self.work, &self.work).sqrt();
            if residual <= DEPENDENCE_TOL * length.max(1.0) {
                if rhs.abs() > FEASIBILITY_TOL * eliminated.max(rows.b[j].abs()).max(1.0) {
                    if j < EQ_ROWS {
                        return false;
                    }
                    self.contradicted.push(position);
                }
                continue;
            }
            let tri_row = &mut self.triangle[accepted * vars..(accepted + 1) * vars];
            tri_row[..accepted].copy_from_slice(&self.projection);
            tri_row[accepted] = residual;
            self.basis.extend(self.work.iter().map(|w| w / residual));
            self.basis_rhs.push(rhs / residual);
            self.basis_source.push(position);
        }
        let accepted = self.basis_source.len();
        self.x.clear();
        self.x.resize(vars, 0.0);
        for l in 0..accepted {
            let beta = self.basis_rhs[l];
            for (x, q) in self.x.iter_mut().zip(&self.basis[l * vars..(l + 1) * vars]) {
                *x += beta * q;
            }
        }
        let (beta, mut coefficients) = (
            std::mem::take(&mut self.basis_rhs),
            std::mem::take(&mut self.coefficients),
        );
        self.express(&beta, &mut coefficients);
        (self.basis_rhs, self.coefficients) = (beta, coefficients);
        for &position in self.contradicted.iter().rev() {
            let j = self.active.remove(position - EQ_ROWS);
            self.coefficients.remove(position);
            self.is_active[j] = false;
        }
        let contradicted = &self.contradicted;
        for position in &mut self.basis_source {
            *position -= contradicted.partition_point(|&p| p < *position);
        }
        self.x
            .iter()
            .chain(&self.coefficients)
            .all(|v| v.is_finite())
    }

    /// Writes into `expression` the coefficients (per row of `[0, 1, 2] ++ active`) of the unit
    /// vector `e_k` in the rows used by the last `solve`; `false` if it is not in their span,
    /// and then `work` holds the component of `e_k` orthogonal to them.
    pub(super) fn express_unit_vector(&mut self, k: usize) -> bool {
        let vars = self.x.len();
        self.work.clear();
        self.work.resize(vars, 0.0);
        self.work[k] = 1.0;
        self.projection.clear();
        self.projection.resize(self.basis_source.len(), 0.0);
        let mut unused_rhs = 0.0;
        orthogonalize(
            &self.basis,
            &self.basis_rhs,
            &mut self.work,
            &mut unused_rhs,
            &mut self.projection,
        );
        if dot(&self.work, &self.work).sqrt() > DEPENDENCE_TOL {
            return false;
        }
        let mut expression = std::mem::take(&mut self.expression);
        let projection = std::mem::take(&mut self.projection);
        self.express(&projection, &mut expression);
        self.projection = projection;
        self.expression = expression;
        true
    }

    /// Given `v = Σ_l β_l q_l`, writes the coefficients `u` (per row of `[0, 1, 2] ++ active`,
    /// 0 for dependent rows) with `v = Σ u_i a_i`: since `a_source(i) = Σ_l L[i][l] q_l`,
    /// `Lᵀ u = β`.
    fn express(&mut self, beta: &[f64], out: &mut Vec<f64>) {
        let vars = self.x.len();
        let accepted = self.basis_source.len();
        self.work.clear();
        self.work.resize(accepted, 0.0);
        for i in (0..accepted).rev() {
            let mut value = beta[i];
            for k in i + 1..accepted {
                value -= self.triangle[k * vars + i] * self.work[k];
            }
            self.work[i] = value / self.triangle[i * vars + i];
        }
        out.clear();
        out.resize(EQ_ROWS + self.active.len(), 0.0);
        for (i, &position) in self.basis_source.iter().enumerate() {
            out[position] = self.work[i];
        }
    }

    /// Primal active-set method from `start`, a point that satisfies the inequalities (the
    /// interior-point solution): repeatedly steps towards the least-norm point of the working
    /// rows, adding the first row that blocks the step, and at a full step drops the working row
    /// with the most wrong-signed multiplier. Blocking rows are independent of the working rows,
    /// and each step lowers the norm, so it converges; `true` when no row needs dropping. The
    /// working rows are left in `active` for [`Self::refine`] to certify.
    pub(super) fn descend(&mut self, rows: &DenseRows, start: &[f64]) -> bool {
        self.current.clear();
        self.current.extend_from_slice(start);
        self.start(rows, std::iter::empty());
        for _ in 0..3 * rows.count {
            if !self.solve(rows) {
                return false;
            }
            self.direction.clear();
            self.direction
                .extend(self.x.iter().zip(&self.current).map(|(x, c)| x - c));
            let mut step = 1.0;
            let mut blocking = None;
            for j in (EQ_ROWS..rows.count).filter(|&j| !self.is_active[j]) {
                let rate = dot(rows.row(j), &self.direction);
                if rate > 0.0 {
                    let reach = rows.slack(j, &self.current).max(0.0) / rate;
                    if reach < step {
                        (step, blocking) = (reach, Some(j));
                    }
                }
            }
            if let Some(j) = blocking {
                for (c, d) in self.current.iter_mut().zip(&self.direction) {
                    *c += step * d;
                }
                self.active.push(j);
                self.is_active[j] = true;
                continue;
            }
            self.current.clone_from(&self.x);
            if !self.drop_wrong_signed() {
                return true;
            }
        }
        false
    }

    /// The LP counterpart of [`Self::descend`], a crossover from an interior-point solution to
    /// an optimal vertex: minimises `sign · x_k` over the rows from `start`, a point that
    /// satisfies the inequalities. While `e_k` is not in the span of the working rows it steps
    /// along the component of `−sign · e_k` orthogonal to them, to the first row that blocks
    /// the step, which joins them; once it is, it drops the working row whose multiplier has the
    /// most wrong sign (`sign · u_j` above [`MULTIPLIER_TOL`]), which turns the next step away
    /// from that row. `true` when none is left: the working rows, left in `active`, then certify
    /// the optimum (as `certified_optimum` of the LP strategies checks again). `false` on an
    /// unbounded direction, a failed solve or more than `3 · rows` steps (a degenerate vertex
    /// that cycles).
    pub(super) fn crossover(
        &mut self,
        rows: &DenseRows,
        start: &[f64],
        k: usize,
        sign: f64,
    ) -> bool {
        self.current.clear();
        self.current.extend_from_slice(start);
        self.start(rows, std::iter::empty());
        for _ in 0..3 * rows.count {
            if !self.solve(rows) {
                return false;
            }
            if self.express_unit_vector(k) {
                let multipliers = &self.expression[EQ_ROWS..EQ_ROWS + self.active.len()];
                let wrong_sign =
                    most_wrong_signed(multipliers.iter().map(|u| sign * u), self.multiplier_tol());
                let Some(i) = wrong_sign else {
                    return true;
                };
                let j = self.active.remove(i);
                self.is_active[j] = false;
                continue;
            }
            self.direction.clear();
            self.direction.extend(self.work.iter().map(|r| -sign * r));
            let mut blocking: Option<(f64, usize)> = None;
            for j in (EQ_ROWS..rows.count).filter(|&j| !self.is_active[j]) {
                let rate = dot(rows.row(j), &self.direction);
                if rate > 0.0 {
                    let reach = rows.slack(j, &self.current).max(0.0) / rate;
                    if blocking.is_none_or(|(step, _)| reach < step) {
                        blocking = Some((reach, j));
                    }
                }
            }
            let Some((step, j)) = blocking else {
                return false;
            };
            for (c, d) in self.current.iter_mut().zip(&self.direction) {
                *c += step * d;
            }
            self.active.push(j);
            self.is_active[j] = true;
        }
        false
    }

    /// [`MULTIPLIER_TOL`] relative to `max(1, max|x|)`: how far a multiplier may be on the
    /// wrong side of zero and still count as dual feasible.
    fn multiplier_tol(&self) -> f64 {
        MULTIPLIER_TOL * self.x.iter().fold(1.0_f64, |m, v| m.max(v.abs()))
    }

    /// Drops the active row whose multiplier has the most wrong sign (beyond
    /// [`Self::multiplier_tol`]); `false` if there is none, i.e. the multipliers are dual
    /// feasible.
    fn drop_wrong_signed(&mut self) -> bool {
        let multipliers = &self.coefficients[EQ_ROWS..EQ_ROWS + self.active.len()];
        let Some(k) = most_wrong_signed(multipliers.iter().copied(), self.multiplier_tol()) else {
            return false;
        };
        let j = self.active.remove(k);
        self.is_active[j] = false;
        true
    }

    /// Solves, then corrects the active set (adding the most violated row in front, else dropping
    /// the row with the most wrong-signed multiplier) until the KKT conditions hold; `true` if
    /// they do.
    pub(super) fn refine(&mut self, rows: &DenseRows) -> bool {
        for _ in 0..MAX_POLISH_STEPS {
            if !self.solve(rows) {
                return false;
            }
            let violated = (EQ_ROWS..rows.count)
                .filter(|&j| !self.is_active[j])
                .map(|j| (j, rows.slack(j, &self.x) / rows.scale(j, &self.x)))
                .filter(|&(_, s)| s < -FEASIBILITY_TOL)
                .min_by(|a, b| a.1.total_cmp(&b.1));
            if let Some((j, _)) = violated {
                self.active.insert(0, j);
                self.is_active[j] = true;
                continue;
            }
            if !self.drop_wrong_signed() {
                return true;
            }
        }
        false
    }
}

/// The position of the largest of `multipliers` (one per working row, in order, signed so that
/// a positive one is wrong) that exceeds `tol`: the working row to drop; `None` when every one
/// is dual feasible.
fn most_wrong_signed(multipliers: impl Iterator<Item = f64>, tol: f64) -> Option<usize> {
    multipliers
        .enumerate()
        .filter(|&(_, u)| u > tol)
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(k, _)| k)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dense(rows: &[&[f64]], b: &[f64]) -> DenseRows {
        DenseRows {
            version: 1,
            count: rows.len(),
            vars: rows[0].len(),
            a: rows.concat(),
            b: b.to_vec(),
        }
    }

    /// Least-norm point on `x0 + x1 = 2` with `x1 ≤ 1.5` held active, a duplicated equality and a
    /// rounding-level row: x = (0.5, 1.5) = Σ u_j a_j; the row's multiplier has the wrong sign
    /// (it pulls x1 up from 1), so refining drops it.
    #[test]
    fn polisher_handles_dependent_and_tiny_rows() {
        let rows = dense(
            &[&[1.0, 1.0], &[2.0, 2.0], &[1e-17, 0.0], &[0.0, 1.0]],
            &[2.0, 4.0, 0.0, 1.5],
        );
        let mut polisher = Polisher::default();
        polisher.start(&rows, [3].into_iter());
        assert!(polisher.solve(&rows));
        assert!((polisher.x[0] - 0.5).abs() < 1e-15 && (polisher.x[1] - 1.5).abs() < 1e-15);
        let mut sum = [0.0; 2];
        for (position, u) in polisher.coefficients.iter().enumerate() {
            for (s, a) in sum.iter_mut().zip(rows.row(polisher.selected(position))) {
                *s += u * a;
            }
        }
        assert!((sum[0] - 0.5).abs() < 1e-15 && (sum[1] - 1.5).abs() < 1e-15);
        assert!(polisher.coefficients[EQ_ROWS] > MULTIPLIER_TOL);
        assert!(polisher.refine(&rows));
        assert!(polisher.active.is_empty());
        assert!((polisher.x[0] - 1.0).abs() < 1e-15 && (polisher.x[1] - 1.0).abs() < 1e-15);
        // e_0 is not in the span of the single independent row (1, 1); (1, 1)/2 is.
        assert!(!polisher.express_unit_vector(0));
    }

    #[test]
    fn contradicted_inequality_leaves_the_active_set() {
        let rows = dense(
            &[&[1.0, 0.0], &[0.0, 1.0], &[0.0, 0.0], &[1.0, 0.0]],
            &[1.0, 1.0, 0.0, 3.0],
        );
        let mut polisher = Polisher::default();
        polisher.start(&rows, [3].into_iter());
        assert!(polisher.solve(&rows));
        assert!(polisher.active.is_empty() && !polisher.is_active[3]);
        // Contradictory equalities are an error.
        let rows = dense(&[&[1.0, 0.0], &[1.0, 0.0], &[0.0, 0.0]], &[1.0, 2.0, 0.0]);
        polisher.start(&rows, std::iter::empty());
        assert!(!polisher.solve(&rows));
    }
}
