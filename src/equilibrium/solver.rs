//! The solver cache and the active-set memory: one Clarabel solver per problem structure,
//! updated in place, the remembered canonical active set of each structure, and the least-norm
//! solve that every strategy ends in.
//!
//! A structure is the program, whether an upper bound exists (shared, or contacts' own) and which
//! contacts roll: these fix
//! the sparsity pattern, so a later problem only overwrites the numbers (`update_A`, `update_b`),
//! which gives the same bits as a fresh solver. The last canonical active set of a structure is
//! tried first ([`ForceAssigner::try_hint`]); it is accepted only after the full KKT certificate
//! of [`super::polish`], so it changes the cost, never the answer. Where Clarabel ends without a
//! verdict, a phase-1 LP decides between `Infeasible` and `NumericalFailure`. Where it reports
//! the problem infeasible, its certificate's equality multipliers are handed to
//! [`super::farkas`] for the next problems.

use super::polish::ACTIVE_TOL;
use super::problem::{Bounds, Layout, Program, EQ_ROWS};
use super::{ForceAssigner, ForceStatus};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSolver, IPSolver, SolverStatus,
    SupportedConeT::{NonnegativeConeT, ZeroConeT},
};

/// Interior-point tolerances (gap and feasibility) of the scaled problems.
const SOLVER_TOL: f64 = 1e-10;

/// The phase-1 LP's least worst violation (scaled units) above which a problem is infeasible.
const INFEASIBILITY_TOL: f64 = 1e-8;

/// Clarabel solvers kept per assigner (one per problem structure).
const MAX_CACHED_SOLVERS: usize = 8;

/// The interior-point settings of every solve: quiet, single-threaded, without presolve or
/// equilibration (the problems are scaled already), to [`SOLVER_TOL`].
pub(super) fn settings() -> DefaultSettings<f64> {
    DefaultSettings {
        verbose: false,
        presolve_enable: false,
        equilibrate_enable: false,
        tol_gap_abs: SOLVER_TOL,
        tol_gap_rel: SOLVER_TOL,
        tol_feas: SOLVER_TOL,
        max_iter: 100,
        max_threads: 1,
        ..DefaultSettings::default()
    }
}

/// A Clarabel solver kept for one problem structure.
pub(super) struct CachedSolver {
    pub(super) program: Program,
    pub(super) upper: bool,
    /// Whether the contacts have limits of their own (upper rows for every contact).
    pub(super) own: bool,
    pub(super) rolling: Vec<bool>,
    pub(super) solver: DefaultSolver<f64>,
    /// Canonical active set of the last solution of this structure.
    pub(super) active_hint: Option<Vec<usize>>,
    /// Value of the assigner's use counter when this solver was last looked up.
    pub(super) last_use: u64,
}

/// The inequality rows an interior-point solution shows as active (dual above slack), the most
/// confident first.
pub(super) fn confident_active_rows(layout: &Layout, z: &[f64], s: &[f64], out: &mut Vec<usize>) {
    out.clear();
    out.extend((EQ_ROWS..layout.rows()).filter(|&j| z[j] > s[j]));
    let confidence = |j: usize| z[j] / s[j].max(f64::MIN_POSITIVE);
    out.sort_by(|&i, &j| confidence(j).total_cmp(&confidence(i)));
}

/// Whether Clarabel reports the problem primal infeasible (at full or reduced accuracy). Every
/// other status that is not backed by a certified polish is a numerical failure.
pub(super) fn reports_infeasible(status: SolverStatus) -> bool {
    matches!(
        status,
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible
    )
}

impl ForceAssigner {
    /// The least-norm QP for `bounds`, loaded and solved: the remembered active set of its
    /// structure if it certifies, else Clarabel and a polish. The `MinNorm` strategy, and the
    /// last stage of the others.
    pub(super) fn solve_least_norm(&mut self, bounds: Bounds) -> Result<(), ForceStatus> {
        let layout = self.load_least_norm(bounds);
        if self.try_hint(&layout) {
            return Ok(());
        }
        self.solve_with_clarabel(&layout)
    }

    /// Assembles the least-norm program for `bounds` (CSC and dense rows).
    pub(super) fn load_least_norm(&mut self, bounds: Bounds) -> Layout {
        let layout = Layout::new(Program::LeastNorm, &self.scaled, bounds.upper.is_some());
        self.assembly.build(&layout, &self.scaled, bounds);
        self.rows.load(&layout, &self.assembly);
        layout
    }

    /// Tries the active set remembered for this structure; `true` if it certifies.
    pub(super) fn try_hint(&mut self, layout: &Layout) -> bool {
        let Some(slot) = self.find_solver(layout) else {
            return false;
        };
        let Some(hint) = self.solvers[slot].active_hint.as_deref() else {
            return false;
        };
        self.polisher.start(&self.rows, hint.iter().copied());
        self.polisher.refine(&self.rows) && self.canonicalize(slot)
    }

    /// Solves the loaded least-norm program with Clarabel and polishes the result.
    pub(super) fn solve_with_clarabel(&mut self, layout: &Layout) -> Result<(), ForceStatus> {
        let slot = self.solver_for(layout)?;
        let solver = &mut self.solvers[slot].solver;
        solver.solve();
        let solution = &solver.solution;
        if reports_infeasible(solution.status) {
            let y = [solution.z[0], solution.z[1], solution.z[2]];
            self.learn_certificate(y);
            return Err(ForceStatus::Infeasible);
        }
        // Whatever the status, the iterate seeds the active set; only a KKT-certified polish
        // counts. The rows the iterate shows as active usually certify at once; otherwise an
        // active-set descent from the iterate finds them.
        confident_active_rows(layout, &solution.z, &solution.s, &mut self.seed);
        self.polisher.start(&self.rows, self.seed.iter().copied());
        let certified = self.polisher.refine(&self.rows)
            || (self.polisher.descend(&self.rows, &solution.x) && self.polisher.refine(&self.rows));
        if certified && self.canonicalize(slot) {
            Ok(())
        } else {
            Err(self.classify_unsettled())
        }
    }

    /// Decides whether a problem the solver did not settle is infeasible, with the phase-1 LP
    /// `min t` subject to `|E x − b| ≤ t`, `G x − h ≤ t`, `t ≥ 0` on the original constraints
    /// (scaled): always feasible and bounded, its optimum is the least possible worst violation,
    /// positive exactly when the constraints are inconsistent. Clarabel settles it reliably where
    /// its infeasibility detection on the original program can fail to converge.
    pub(super) fn classify_unsettled(&mut self) -> ForceStatus {
        self.load_least_norm(Bounds {
            upper: self.scaled.limit,
            margin: 0.0,
        });
        let (rows, a) = (&self.rows, &mut self.assembly);
        a.build_phase_one(rows);
        let (count, vars) = (a.b.len(), rows.vars + 1);
        let matrix = CscMatrix::new(
            count,
            vars,
            a.colptr.clone(),
            a.rowval.clone(),
            a.nzval.clone(),
        );
        let mut q = vec![0.0; vars];
        q[vars - 1] = 1.0;
        let p = CscMatrix::zeros((vars, vars));
        let cones = [NonnegativeConeT(count)];
        let Ok(mut solver) =
            DefaultSolver::new(&p, &q, &matrix, &a.b, &cones, self.settings.clone())
        else {
            return ForceStatus::NumericalFailure;
        };
        solver.solve();
        let solution = &solver.solution;
        if solution.status == SolverStatus::Solved && solution.x[vars - 1] > INFEASIBILITY_TOL {
            ForceStatus::Infeasible
        } else {
            ForceStatus::NumericalFailure
        }
    }

    /// Recomputes the polished point from every row active at it, in row order, so that the
    /// result does not depend on the path that found the active set, and remembers that set as
    /// the structure's next guess. `false` if that fails. Nothing is recomputed when the point
    /// already is the polish of exactly that set, in that order, on these rows.
    pub(super) fn canonicalize(&mut self, slot: usize) -> bool {
        let (rows, polisher) = (&self.rows, &mut self.polisher);
        let hint = self.solvers[slot].active_hint.get_or_insert_with(Vec::new);
        hint.clear();
        hint.extend(
            (EQ_ROWS..rows.count)
                .filter(|&j| rows.slack(j, &polisher.x) <= ACTIVE_TOL * rows.scale(j, &polisher.x)),
        );
        if polisher.solved_version == rows.version && polisher.active == *hint {
            return true;
        }
        polisher.start(rows, hint.iter().copied());
        polisher.solve(rows) && polisher.active == *hint
    }

    /// Index of the cached solver for `layout`'s structure and the current contact modes,
    /// marked as just used.
    pub(super) fn find_solver(&mut self, layout: &Layout) -> Option<usize> {
        let rolling = &self.scaled.rolling;
        let slot = self.solvers.iter().position(|s| {
            s.program == layout.program
                && s.upper == layout.upper
                && s.own == layout.own
                && s.rolling == *rolling
        })?;
        self.clock += 1;
        self.solvers[slot].last_use = self.clock;
        Some(slot)
    }

    /// The cached solver for the current assembly's structure, loaded with its numbers, or a new
    /// one (replacing the least recently used beyond [`MAX_CACHED_SOLVERS`]).
    pub(super) fn solver_for(&mut self, layout: &Layout) -> Result<usize, ForceStatus> {
        if let Some(slot) = self.find_solver(layout) {
            let (a, solver) = (&self.assembly, &mut self.solvers[slot].solver);
            solver
                .update_A(&a.nzval)
                .map_err(|_| ForceStatus::NumericalFailure)?;
            solver
                .update_b(&a.b)
                .map_err(|_| ForceStatus::NumericalFailure)?;
            return Ok(slot);
        }
        let a = &self.assembly;
        let vars = layout.vars();
        let matrix = CscMatrix::new(
            layout.rows(),
            vars,
            a.colptr.clone(),
            a.rowval.clone(),
            a.nzval.clone(),
        );
        let mut q = vec![0.0; vars];
        let p = match layout.program {
            Program::LeastNorm => CscMatrix::identity(vars),
            Program::MinMaxLp => {
                q[layout.tau_column()] = 1.0;
                CscMatrix::zeros((vars, vars))
            }
            Program::MaxMarginLp => {
                q[layout.tau_column()] = -1.0;
                CscMatrix::zeros((vars, vars))
            }
        };
        let cones = [
            ZeroConeT(EQ_ROWS),
            NonnegativeConeT(layout.rows() - EQ_ROWS),
        ];
        let solver = DefaultSolver::new(&p, &q, &matrix, &a.b, &cones, self.settings.clone())
            .map_err(|_| ForceStatus::NumericalFailure)?;
        self.clock += 1;
        let cached = CachedSolver {
            program: layout.program,
            upper: layout.upper,
            own: layout.own,
            rolling: self.scaled.rolling.clone(),
            solver,
            active_hint: None,
            last_use: self.clock,
        };
        if self.solvers.len() < MAX_CACHED_SOLVERS {
            self.solvers.push(cached);
            return Ok(self.solvers.len() - 1);
        }
        let oldest = (0..self.solvers.len())
            .min_by_key(|&k| self.solvers[k].last_use)
            .unwrap_or(0);
        self.solvers[oldest] = cached;
        Ok(oldest)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::equilibrium::fixtures::{held, squeeze};
    use crate::equilibrium::{ForceProblem, Vec2};

    /// The premise of reusing solvers: a Clarabel solver updated with new numbers returns the
    /// same bits as one built for them.
    #[test]
    fn reused_solver_matches_a_fresh_one() {
        let first_contacts = squeeze(Some(0.5));
        let first = held(&first_contacts);
        let mut contacts = squeeze(Some(0.6));
        contacts[0].normal = Vec2::new(0.1_f64.cos(), 0.1_f64.sin());
        let second = ForceProblem {
            weight: Vec2::new(0.05, -1.2),
            ..held(&contacts)
        };
        let mut reused = ForceAssigner::new();
        let mut fresh = ForceAssigner::new();
        let bounds = |a: &ForceAssigner| Bounds {
            upper: a.scaled.limit,
            margin: 0.0,
        };
        for (assigner, problems) in [
            (&mut reused, vec![first, second]),
            (&mut fresh, vec![second]),
        ] {
            for p in problems {
                assigner.scaled.load(&p);
                let layout = assigner.load_least_norm(bounds(assigner));
                let slot = assigner.solver_for(&layout).unwrap();
                assigner.solvers[slot].solver.solve();
            }
        }
        let (a, b) = (
            &reused.solvers[0].solver.solution,
            &fresh.solvers[0].solver.solution,
        );
        assert_eq!(a.status, SolverStatus::Solved);
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(
            (bits(&a.x), bits(&a.z), bits(&a.s)),
            (bits(&b.x), bits(&b.z), bits(&b.s))
        );
    }

    /// After one solve the structure's active set is remembered, and a nearby problem certifies
    /// from it without Clarabel.
    #[test]
    fn remembered_active_set_certifies_a_nearby_problem() {
        let contacts = squeeze(Some(0.5));
        let p = held(&contacts);
        let mut assigner = ForceAssigner::new();
        let mut forces = [Vec2::zeros(); 2];
        assert_eq!(assigner.assign(&p, &mut forces).status, ForceStatus::Ok);
        let nearby = ForceProblem {
            weight: Vec2::new(0.0, -1.01),
            ..p
        };
        assigner.scaled.load(&nearby);
        let layout = assigner.load_least_norm(Bounds {
            upper: assigner.scaled.limit,
            margin: 0.0,
        });
        assert!(assigner.try_hint(&layout));
        let lambda = assigner.scaled.force_scale * assigner.polisher.x[0];
        assert!((lambda - 1.01).abs() < 1e-12, "λ = {lambda}");
    }
}
