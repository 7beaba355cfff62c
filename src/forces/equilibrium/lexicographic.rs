//! The LP strategies `MinMax` and `MaxMargin`, with the least-norm tie-break: the least-norm
//! point among the optima of an epigraph LP.
//!
//! Stage 1 solves the LP for its optimal value `τ*` (scaled units); stage 2 solves the least-norm
//! QP with the objective bounded by `τ*` (`λ̂_i ≤ τ*` for `MinMax`, `μ_i λ̂_i ∓ γ̂_i ≥ τ*` for
//! `MaxMargin`). `τ*` is taken exactly, not to the solver's tolerance: polished on the LP's
//! active rows, `τ` is constant on their affine hull when `e_τ` lies in their span, and
//! multipliers of dual-feasible sign make it a bound on the optimum (weak duality), so a feasible
//! stage 2 at that bound proves it optimal. Stage 2's interior-point solve uses the bound
//! relaxed by [`LP_OPTIMUM_SLACK`] and is then re-polished at `τ*`.
//!
//! Two fallbacks keep the answer exact where the interior-point solution is not enough: a
//! crossover ([`super::polish::Polisher::crossover`]) from the stage-1 iterate to an optimal
//! vertex when the iterate's active rows do not certify `τ*`, and the LP's vertex itself as the
//! answer when stage 2 cannot be polished at `τ*` and the optimum is unique
//! (`unique_vertex`). `MaxMargin`'s variable is `τ̃ = τ̂ / m` (see [`super::problem`]); every
//! `tau` here is in the LP's own unit, and [`ForceAssigner::stage2_bounds`] turns it into the
//! margin.

use super::polish::{ACTIVE_TOL, MULTIPLIER_TOL};
use super::problem::{Bounds, Layout, Program, EQ_ROWS};
use super::solver::{confident_active_rows, reports_infeasible};
use super::{ForceAssigner, ForceStatus, LP_OPTIMUM_SLACK};
use clarabel::solver::{IPSolver, SolverStatus};

/// The sign of `τ̂` in the LP's objective: `min τ̂` for `MinMax`, `min −τ̃` for `MaxMargin`.
fn objective_sign(program: Program) -> f64 {
    if program == Program::MaxMarginLp {
        -1.0
    } else {
        1.0
    }
}

impl ForceAssigner {
    /// `MinMax` and `MaxMargin`: the least-norm point among the optima of the stage-1 LP.
    ///
    /// With a certified optimum `τ*` (see [`Self::certified_optimum`]) stage 2 bounds the
    /// objective by `τ*` itself: feasibility of that QP proves `τ*` optimal, so its least-norm
    /// solution is the exact answer. The remembered active sets of both stages are tried first;
    /// then Clarabel solves the LP, and stage 2 starts from the remembered set at the certified
    /// bound, else is solved with the bound relaxed by [`LP_OPTIMUM_SLACK`] (robust against the
    /// LP's tolerance) and polished again at `τ*`. Only when no optimum is certified does the
    /// relaxed solution stand.
    pub(super) fn solve_lexicographic(&mut self, program: Program) -> Result<(), ForceStatus> {
        if let Some(tau) = self.epigraph_from_hint(program) {
            let layout = self.load_least_norm(self.stage2_bounds(program, tau));
            if self.try_hint(&layout) {
                self.canonicalize_lexicographic(program, tau);
                return Ok(());
            }
        }
        let (value, exact) = self.solve_epigraph(program)?;
        if let Some(tau) = exact {
            let layout = self.load_least_norm(self.stage2_bounds(program, tau));
            if self.try_hint(&layout) {
                self.canonicalize_lexicographic(program, tau);
                return Ok(());
            }
        }
        let slack = LP_OPTIMUM_SLACK * value.abs().max(1.0);
        let relaxed = match program {
            Program::MaxMarginLp => value - slack,
            _ => value + slack,
        };
        let layout = self.load_least_norm(self.stage2_bounds(program, relaxed));
        if !self.try_hint(&layout) {
            if let Err(status) = self.solve_with_clarabel(&layout) {
                return if exact.is_some() && self.unique_vertex(program) {
                    Ok(())
                } else {
                    Err(status)
                };
            }
        }
        let Some(tau) = exact else { return Ok(()) };
        // The relaxed solution's active set, with the bound moved to the certified optimum.
        self.saved.clone_from(&self.polisher.x);
        let layout = self.load_least_norm(self.stage2_bounds(program, tau));
        if self.try_hint(&layout) {
            self.canonicalize_lexicographic(program, tau);
        } else if !self.unique_vertex(program) {
            self.polisher.x.clone_from(&self.saved);
        }
        Ok(())
    }

    /// Where stage 2 cannot be polished at the certified optimum but the optimum is unique, the
    /// LP's vertex is the answer: the least-norm point of a one-point optimal set. That is when
    /// the rows with strictly dual-feasible multipliers (beyond [`MULTIPLIER_TOL`]) fix every
    /// variable together with the equalities: complementary slackness then holds every optimum
    /// on them. Stage 2 fails there when its feasible set is that one point, cut out by more
    /// rows than variables that agree only to rounding; at friction far above 1 (a margin of
    /// `μ λ̂` beside a `γ̂` of order 1) that rounding exceeds the polish's tolerances. The vertex
    /// is recomputed from every LP row active at the certified point, in row order, so it does
    /// not depend on how that point was found. `true` with the answer left in `polisher.x`.
    fn unique_vertex(&mut self, program: Program) -> bool {
        let layout = self.load_epigraph(program);
        let (rows, point) = (&self.rows, &self.lp_point);
        if point.len() != rows.vars {
            return false;
        }
        self.seed.clear();
        self.seed.extend(
            (EQ_ROWS..rows.count)
                .filter(|&j| rows.slack(j, point) <= ACTIVE_TOL * rows.scale(j, point)),
        );
        let column = layout.tau_column();
        self.polisher.start(rows, self.seed.iter().copied());
        if !(self.polisher.solve(rows) && self.polisher.express_unit_vector(column)) {
            return false;
        }
        let sign = objective_sign(program);
        let polisher = &mut self.polisher;
        self.seed.clear();
        self.seed.extend(
            (0..polisher.active.len())
                .filter(|&i| sign * polisher.expression[EQ_ROWS + i] < -MULTIPLIER_TOL)
                .map(|i| polisher.active[i]),
        );
        polisher.start(rows, self.seed.iter().copied());
        if !(polisher.solve(rows) && polisher.rank() == rows.vars) {
            return false;
        }
        let x = &polisher.x;
        if (EQ_ROWS..rows.count).any(|j| rows.slack(j, x) < -ACTIVE_TOL * rows.scale(j, x)) {
            return false;
        }
        polisher.x.truncate(column);
        true
    }

    /// Stage-2 bounds for the stage-1 objective value `tau`.
    pub(super) fn stage2_bounds(&self, program: Program, tau: f64) -> Bounds {
        let limit = self.scaled.limit;
        match program {
            Program::MaxMarginLp => Bounds {
                upper: limit,
                margin: (self.scaled.margin_scale * tau).max(0.0),
            },
            _ => Bounds {
                upper: Some(limit.map_or(tau, |l| l.min(tau))),
                margin: 0.0,
            },
        }
    }

    /// Loads the stage-1 LP (CSC and dense rows).
    pub(super) fn load_epigraph(&mut self, program: Program) -> Layout {
        let bounds = Bounds {
            upper: self.scaled.limit,
            margin: 0.0,
        };
        let layout = Layout::new(program, &self.scaled, bounds.upper.is_some());
        self.assembly.build(&layout, &self.scaled, bounds);
        self.rows.load(&layout, &self.assembly);
        layout
    }

    /// The stage-1 optimum certified from the LP's remembered active set, if it is.
    pub(super) fn epigraph_from_hint(&mut self, program: Program) -> Option<f64> {
        let layout = self.load_epigraph(program);
        let slot = self.find_solver(&layout)?;
        let hint = self.solvers[slot].active_hint.as_deref()?;
        self.polisher.start(&self.rows, hint.iter().copied());
        self.certified_optimum(&layout)
    }

    /// Stage 1 with Clarabel: an estimate of the optimum (scaled units) and the optimum
    /// certified from the active rows of the solver's iterate, if it is. The iterate seeds the
    /// certificate whatever the solver's status, as for the QP; without `Solved` the estimate is
    /// the certified value, and without either the problem goes to
    /// [`Self::classify_unsettled`].
    pub(super) fn solve_epigraph(
        &mut self,
        program: Program,
    ) -> Result<(f64, Option<f64>), ForceStatus> {
        let layout = self.load_epigraph(program);
        let slot = self.solver_for(&layout)?;
        let solver = &mut self.solvers[slot].solver;
        solver.solve();
        let solution = &solver.solution;
        if reports_infeasible(solution.status) {
            let y = [solution.z[0], solution.z[1], solution.z[2]];
            self.learn_certificate(y);
            return Err(ForceStatus::Infeasible);
        }
        let solved =
            (solution.status == SolverStatus::Solved).then(|| solution.x[layout.tau_column()]);
        self.iterate.clone_from(&solution.x);
        confident_active_rows(&layout, &solution.z, &solution.s, &mut self.seed);
        self.polisher.start(&self.rows, self.seed.iter().copied());
        let mut exact = self.certified_optimum(&layout);
        if exact.is_none() && solved.is_some() {
            // The iterate's active rows do not certify, as on a nearly degenerate LP (one
            // whose optimum barely depends on a row, such as a friction cone of μ = 10⁶ beside
            // one of 10⁷): the crossover walks from the iterate to an optimal vertex.
            let sign = objective_sign(program);
            let column = layout.tau_column();
            if self
                .polisher
                .crossover(&self.rows, &self.iterate, column, sign)
            {
                exact = self.certified_optimum(&layout);
            }
        }
        match solved.or(exact) {
            Some(value) => Ok((value, exact)),
            None => Err(self.classify_unsettled()),
        }
    }

    /// Polishes the LP on its current active rows and returns `τ` there if it is a certified
    /// bound on the optimum: `e_τ` lies in the span of the active rows (so `τ` is the same all
    /// over their affine hull) with multipliers of dual-feasible sign (so that value is the dual
    /// objective: a lower bound on `min τ`, an upper bound on `max τ`).
    pub(super) fn certified_optimum(&mut self, layout: &Layout) -> Option<f64> {
        let tau = layout.tau_column();
        let direction = objective_sign(layout.program);
        let polisher = &mut self.polisher;
        let certified = polisher.solve(&self.rows)
            && polisher.express_unit_vector(tau)
            && polisher.expression[EQ_ROWS..]
                .iter()
                .all(|&v| direction * v <= MULTIPLIER_TOL);
        self.tau_source.clone_from(&polisher.active);
        if certified {
            self.lp_point.clone_from(&polisher.x);
        }
        certified.then(|| polisher.x[tau])
    }

    /// Makes an exact lexicographic answer canonical: recomputes `τ*` from every LP row active
    /// at it (in row order), then the stage-2 point from every stage-2 row active at it, and
    /// remembers both sets. When `tau` already came from exactly those LP rows the stage-2 point,
    /// canonical for `tau`, stays. Keeps the answer as it is if `τ*` cannot be recomputed.
    pub(super) fn canonicalize_lexicographic(&mut self, program: Program, tau: f64) {
        self.saved.clone_from(&self.polisher.x);
        let layout = self.load_epigraph(program);
        self.point.clone_from(&self.saved);
        self.point.push(tau);
        let Some(slot) = self.find_solver(&layout) else {
            return;
        };
        let (rows, point) = (&self.rows, &self.point);
        let hint = self.solvers[slot].active_hint.get_or_insert_with(Vec::new);
        hint.clear();
        hint.extend(
            (EQ_ROWS..rows.count)
                .filter(|&j| rows.slack(j, point) <= ACTIVE_TOL * rows.scale(j, point)),
        );
        if *hint == self.tau_source {
            return;
        }
        self.polisher.start(rows, hint.iter().copied());
        let column = layout.tau_column();
        if !(self.polisher.solve(&self.rows) && self.polisher.express_unit_vector(column)) {
            self.polisher.x.clone_from(&self.saved);
            return;
        }
        let tau = self.polisher.x[column];
        let layout = self.load_least_norm(self.stage2_bounds(program, tau));
        self.polisher.x.clone_from(&self.saved);
        let stage2 = self.find_solver(&layout);
        if !stage2.is_some_and(|slot| self.canonicalize(slot)) {
            self.polisher.x.clone_from(&self.saved);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::forces::equilibrium::fixtures::{held, lifted, squeeze};

    /// On [`lifted`] (|γ| = 1 N, μ = 0.5) `min max λ` is |γ|/μ = 2 N, and with λ ≤ 5 N the
    /// widest margin is μ·5 − 1 = 1.5 N. Stage 1 certifies both values exactly from its
    /// active rows.
    #[test]
    fn stage_one_certifies_the_lp_optimum() {
        let contacts = squeeze(Some(0.5));
        let p = lifted(&contacts);
        for (program, want) in [(Program::MinMaxLp, 2.0), (Program::MaxMarginLp, 1.5)] {
            let mut assigner = ForceAssigner::new();
            assigner.scaled.load(&p);
            let (value, exact) = assigner.solve_epigraph(program).unwrap();
            let scale = assigner.scaled.force_scale;
            let tau = exact.expect("certified") * scale;
            assert!(
                (tau - want).abs() <= 1e-13 * want,
                "{program:?}: τ* = {tau}"
            );
            assert!(
                (value * scale - want).abs() <= 1e-8 * want,
                "{program:?}: {value}"
            );
        }
    }

    /// Stage 2 bounds: `MinMax` caps every λ̂ at `min(limit, τ*)`, `MaxMargin` asks every
    /// rolling contact for the margin `τ*` (never below 0) and keeps the limit.
    #[test]
    fn stage_two_bounds_follow_the_program() {
        let contacts = squeeze(Some(0.5));
        let mut assigner = ForceAssigner::new();
        assigner.scaled.load(&held(&contacts));
        let limit = assigner.scaled.limit.unwrap();
        let b = assigner.stage2_bounds(Program::MinMaxLp, 0.5 * limit);
        assert_eq!((b.upper, b.margin), (Some(0.5 * limit), 0.0));
        let b = assigner.stage2_bounds(Program::MinMaxLp, 2.0 * limit);
        assert_eq!(b.upper, Some(limit));
        let b = assigner.stage2_bounds(Program::MaxMarginLp, 0.25);
        assert_eq!((b.upper, b.margin), (Some(limit), 0.25));
        assert_eq!(
            assigner.stage2_bounds(Program::MaxMarginLp, -1.0).margin,
            0.0
        );
    }
}
