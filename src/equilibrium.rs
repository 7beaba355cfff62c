//! Equilibrium force assignment: contact forces that hold the grasped object in static
//! equilibrium, chosen by an optimisation criterion.
//!
//! # Context
//! The stiffness analysis of Yamada et al. ("Static Stability Analysis of a Single Planar Object
//! Grasped by a Multifingered Hand") assumes (A3) that the initial grasp is in static force and
//! moment equilibrium, with each finger either rolling on a frictional contact or sliding on a
//! frictionless one (A7), and takes the contact forces as given. A scenario's `[forces]` table may
//! instead ask for forces to be *assigned*; this module computes them.
//!
//! # Frames, units, signs
//! Everything is in the base frame Σb, in SI units (m, N, N·m). Contact `i` has the point `p_i`,
//! the **outward** unit normal `n_i` of the object and the tangent `t_i = Rot(π/2) n_i =
//! (−n_y, n_x)`. The unknowns are the normal push `λ_i` and the tangential force `γ_i`; the force
//! **on the object** is `c_i = −λ_i n_i + γ_i t_i`, and the force the caller gets back is the one
//! **on the finger**, `f_i = −c_i = λ_i n_i − γ_i t_i` (the paper's `f_Lf`, exerted by the object
//! on the finger). The 2-D cross product is `a × b = a_x b_y − a_y b_x`.
//!
//! # Formulation
//! With the weight `W = m g` acting at the centre of gravity `p_g` and moments taken about `p_o`:
//!
//! ```text
//! Σ c_i + W = 0                                  force balance
//! Σ (p_i − p_o) × c_i + (p_g − p_o) × W = 0      moment balance
//! grip ≤ λ_i (≤ limit, when a limit is given)
//! rolling contact:  |γ_i| ≤ μ_i λ_i              (two linear inequalities)
//! sliding contact:  γ_i = 0                      (γ_i is not a variable at all)
//! ```
//!
//! [`AssignMethod`] selects the objective:
//! * `MinNorm`: minimise `Σ λ_i² + γ_i²`, a strictly convex QP whose optimum is unique;
//! * `MinMax`: minimise `max_i λ_i`, an LP with an epigraph variable `τ ≥ λ_i`;
//! * `MaxMargin`: maximise the smallest friction margin `min_i (μ_i λ_i − |γ_i|)` over the rolling
//!   contacts, an LP with an epigraph variable `τ ≤ μ_i λ_i ∓ γ_i`, `τ ≥ 0`.
//!
//! An LP optimum need not be unique, so the LP methods answer with the **least-norm optimal
//! solution** (first the LP objective, then `Σ λ_i² + γ_i²`), in two stages: stage 1 solves the
//! LP for its optimal value `τ*`; stage 2 solves the `MinNorm` QP with the objective bounded by
//! `τ*` (`λ_i ≤ τ*` for `MinMax`, `μ_i λ_i ∓ γ_i ≥ τ*` for `MaxMargin`). `τ*` is taken exactly,
//! not to the solver's tolerance: on the affine hull of the LP's active rows `τ` is constant
//! when `e_τ` lies in their span, and multipliers of dual-feasible sign make that constant a
//! bound on the optimum (weak duality); a feasible stage 2 at that bound then proves it is the
//! optimum. As the bound leaves stage 2 without interior, its interior-point solve uses the bound
//! relaxed by [`LP_OPTIMUM_SLACK`] (1e-8 relative), and the result is then re-polished at `τ*`.
//! Should no bound be certified (never seen in testing) the relaxed solution is returned, within
//! about 1e-8 (relative) of the exact one.
//!
//! # Numerics
//! The problems are solved with Clarabel after scaling forces by `max(grip, |W|)` and lengths by
//! the spread of the contact points about their centroid (moments are taken about the centroid
//! internally, which is equivalent under force balance). Each QP solution is then **polished**:
//! the active constraints are identified, the equality-constrained least-norm problem on them is
//! solved exactly (Gram–Schmidt on the active rows) and the KKT conditions are checked — primal
//! feasibility of every inequality and non-negative multipliers of the active ones. A few
//! active-set corrections are allowed, and if they do not settle, a primal active-set descent from
//! the interior-point solution finds the active set; a point that passes is the exact optimum up
//! to rounding, whatever status the solver gave. The active set is then made canonical (every row
//! active at the solution, in row order) and the point recomputed from it, so that the result
//! depends only on the problem, not on how it was found (for the LP methods `τ*` likewise).
//! Before anything is returned as [`ForceStatus::Ok`] the forces are checked in SI units:
//! equilibrium residual, grip and limit, friction cones and normality of sliding forces, each to
//! [`VERIFY_TOL`] relative, far inside the caller's 1e-9 tolerances.
//!
//! Infeasibility comes from Clarabel's certificate. Where the solver ends without a verdict (its
//! infeasibility detection can fail to converge on nearly degenerate contact sets) a phase-1 LP,
//! the least possible worst constraint violation, decides: above 1e-8 (scaled) the problem is
//! [`ForceStatus::Infeasible`], otherwise it is a [`ForceStatus::NumericalFailure`].
//!
//! # Speed
//! One [`ForceAssigner`] per worker thread keeps its buffers and one Clarabel solver per problem
//! structure (program, which contacts roll, whether an upper bound exists); later problems of the
//! same structure only overwrite the numbers. It also remembers the last canonical active set of
//! each structure and tries it first: in a sweep, neighbouring grid points nearly always share it,
//! and then a problem costs a few polishes instead of interior-point solves. A guess is only
//! accepted after the full certificate, so it does not change the answer.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSolver, IPSolver, SolverStatus,
    SupportedConeT::{NonnegativeConeT, ZeroConeT},
};
use thiserror::Error;

/// A planar vector in Σb (m or N).
pub type Vec2 = nalgebra::Vector2<f64>;

/// Relative slack on the LP optimum used by the second (least-norm) stage of `MinMax` and
/// `MaxMargin`.
pub const LP_OPTIMUM_SLACK: f64 = 1e-8;

/// Relative tolerance of the final check of every `Ok` answer (equilibrium residual against
/// `max(1, Σ|f_i| + |W|)`, friction cone and sliding normality against `|f_i|`, grip and limit
/// against the force scale).
pub const VERIFY_TOL: f64 = 1e-11;

/// Interior-point tolerances (gap and feasibility) of the scaled problems.
const SOLVER_TOL: f64 = 1e-10;
/// Allowed violation of an inequality by a polished point (scaled units, relative to
/// `DenseRows::scale`).
const FEASIBILITY_TOL: f64 = 1e-11;
/// A polished point's row counts as active when its slack is at most this (as above).
const ACTIVE_TOL: f64 = 1e-11;
/// Largest wrong-signed KKT multiplier still accepted (scaled units, relative to `max(1, max|x|)`
/// for the least-norm multipliers).
const MULTIPLIER_TOL: f64 = 1e-10;
/// A row whose component orthogonal to the previous active rows is shorter than this fraction of
/// `max(1, its length)` is treated as linearly dependent on them (scaled rows have entries of
/// order 1, so a row of rounding-level entries, as from `sin(π)`, counts as zero).
const DEPENDENCE_TOL: f64 = 1e-9;
/// The phase-1 LP's least worst violation (scaled units) above which a problem is infeasible.
const INFEASIBILITY_TOL: f64 = 1e-8;
/// Active-set corrections allowed while polishing one solution.
const MAX_POLISH_STEPS: usize = 10;
/// Clarabel solvers kept per assigner (one per problem structure).
const MAX_CACHED_SOLVERS: usize = 8;
/// Rows 0..3 are the equalities: force x, force y, moment.
const EQ_ROWS: usize = 3;

/// How the equilibrium forces are chosen.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AssignMethod {
    /// Minimise `Σ λ_i² + γ_i²`.
    MinNorm,
    /// Minimise the largest normal push `max_i λ_i`.
    MinMax,
    /// Maximise the smallest friction margin `min (μ_i λ_i − |γ_i|)` over the rolling contacts.
    MaxMargin,
}

/// One contact between the object and a fingertip, in Σb.
#[derive(Clone, Copy, Debug)]
pub struct ForceContact {
    /// Contact point `p_i` (m).
    pub point: Vec2,
    /// Outward unit normal `n_i` of the object at the point.
    pub normal: Vec2,
    /// `Some(μ)`: rolling contact with Coulomb friction `μ ≥ 0`; `None`: frictionless sliding.
    pub friction: Option<f64>,
}

/// A force-assignment problem; see the module documentation for the formulation.
#[derive(Clone, Copy, Debug)]
pub struct ForceProblem<'a> {
    /// The contacts (at least one).
    pub contacts: &'a [ForceContact],
    /// The point `p_o` moments are taken about (the object origin), Σb (m).
    pub origin: Vec2,
    /// The centre of gravity `p_g`, Σb (m).
    pub com: Vec2,
    /// The weight `W = m g` (N); zero without gravity.
    pub weight: Vec2,
    /// Smallest normal push at every contact (N), `≥ 0`.
    pub grip: f64,
    /// Largest normal push at every contact (N), if any; below `grip` the problem is infeasible.
    pub limit: Option<f64>,
    /// The objective.
    pub method: AssignMethod,
}

/// Why a [`ForceProblem`] is malformed (as opposed to infeasible).
#[derive(Clone, Debug, PartialEq, Error)]
pub enum ForceInputError {
    /// The problem has no contact.
    #[error("a force assignment needs at least one contact")]
    NoContacts,
    /// A contact's point, normal or friction coefficient is NaN or infinite.
    #[error("contact {contact}: point, normal or friction is not finite")]
    NonFiniteContact {
        /// Index of the contact.
        contact: usize,
    },
    /// A contact normal is not a unit vector (to 1e-9).
    #[error("contact {contact}: the normal has length {length}, not 1")]
    NotUnitNormal {
        /// Index of the contact.
        contact: usize,
        /// Its length.
        length: f64,
    },
    /// A friction coefficient is negative.
    #[error("contact {contact}: friction coefficient {friction} is negative")]
    NegativeFriction {
        /// Index of the contact.
        contact: usize,
        /// The coefficient.
        friction: f64,
    },
    /// `origin`, `com`, `weight`, `grip` or `limit` is NaN or infinite.
    #[error("{field} is not finite")]
    NonFinite {
        /// Name of the field.
        field: &'static str,
    },
    /// `grip` is negative.
    #[error("grip {0} is negative")]
    NegativeGrip(f64),
}

impl ForceProblem<'_> {
    /// Checks that the data are well formed: at least one contact, finite numbers, unit normals,
    /// `μ ≥ 0` and `grip ≥ 0`. [`ForceAssigner::assign`] answers a malformed problem with
    /// [`ForceStatus::NumericalFailure`]; call this first for a precise message.
    ///
    /// # Errors
    /// The first problem found, as a [`ForceInputError`].
    pub fn validate(&self) -> Result<(), ForceInputError> {
        if self.contacts.is_empty() {
            return Err(ForceInputError::NoContacts);
        }
        for (contact, c) in self.contacts.iter().enumerate() {
            let finite = c.point.iter().chain(c.normal.iter()).all(|v| v.is_finite())
                && c.friction.is_none_or(f64::is_finite);
            if !finite {
                return Err(ForceInputError::NonFiniteContact { contact });
            }
            let length = c.normal.norm();
            if (length - 1.0).abs() > 1e-9 {
                return Err(ForceInputError::NotUnitNormal { contact, length });
            }
            if let Some(friction) = c.friction.filter(|&mu| mu < 0.0) {
                return Err(ForceInputError::NegativeFriction { contact, friction });
            }
        }
        let vectors = [
            ("origin", self.origin),
            ("com", self.com),
            ("weight", self.weight),
        ];
        for (field, v) in vectors {
            if !v.iter().all(|x| x.is_finite()) {
                return Err(ForceInputError::NonFinite { field });
            }
        }
        if !self.grip.is_finite() {
            return Err(ForceInputError::NonFinite { field: "grip" });
        }
        if self.grip < 0.0 {
            return Err(ForceInputError::NegativeGrip(self.grip));
        }
        if !self.limit.is_none_or(f64::is_finite) {
            return Err(ForceInputError::NonFinite { field: "limit" });
        }
        Ok(())
    }
}

/// Result class of an assignment.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ForceStatus {
    /// Forces found and verified.
    Ok,
    /// No forces satisfy the constraints.
    Infeasible,
    /// The solver failed, the answer failed verification, the input was malformed
    /// ([`ForceProblem::validate`]) or `MaxMargin` was unbounded (no limit, or no rolling
    /// contact).
    NumericalFailure,
}

/// Status and objective value of an assignment.
#[derive(Clone, Copy, Debug)]
pub struct ForceOutcome {
    /// The result class.
    pub status: ForceStatus,
    /// NaN unless `Ok`; then `Σ λ_i² + γ_i²` (N²) for `MinNorm`, `max λ_i` (N) for `MinMax`, the
    /// smallest friction margin `min (μ_i λ_i − |γ_i|)` (N) for `MaxMargin`.
    pub objective: f64,
}

impl ForceOutcome {
    fn failed(status: ForceStatus) -> Self {
        Self {
            status,
            objective: f64::NAN,
        }
    }
}

/// Solves force-assignment problems, reusing its buffers and solvers between calls. Keep one per
/// worker thread. The answer to a problem does not depend on what was solved before (every path
/// ends in the same canonical polish), barring a certificate that fails on one path only.
pub struct ForceAssigner {
    settings: DefaultSettings<f64>,
    solvers: Vec<CachedSolver>,
    /// Counts solver look-ups, to find the least recently used one.
    clock: u64,
    scaled: ScaledProblem,
    assembly: Assembly,
    rows: DenseRows,
    polisher: Polisher,
    /// Seed active set taken from an interior-point solution.
    seed: Vec<usize>,
    /// A stage-2 solution kept while another is tried.
    saved: Vec<f64>,
    /// A stage-2 solution extended by `τ`, as a point of the stage-1 LP.
    point: Vec<f64>,
    /// The LP rows (in processing order) whose polish gave the last certified `τ`.
    tau_source: Vec<usize>,
    lambda: Vec<f64>,
    gamma: Vec<f64>,
}

impl Default for ForceAssigner {
    fn default() -> Self {
        Self::new()
    }
}

impl ForceAssigner {
    /// A new assigner with empty caches.
    #[must_use]
    pub fn new() -> Self {
        let settings = DefaultSettings {
            verbose: false,
            presolve_enable: false,
            equilibrate_enable: false,
            tol_gap_abs: SOLVER_TOL,
            tol_gap_rel: SOLVER_TOL,
            tol_feas: SOLVER_TOL,
            max_iter: 100,
            max_threads: 1,
            ..DefaultSettings::default()
        };
        Self {
            settings,
            solvers: Vec::new(),
            clock: 0,
            scaled: ScaledProblem::default(),
            assembly: Assembly::default(),
            rows: DenseRows::default(),
            polisher: Polisher::default(),
            seed: Vec::new(),
            saved: Vec::new(),
            point: Vec::new(),
            tau_source: Vec::new(),
            lambda: Vec::new(),
            gamma: Vec::new(),
        }
    }

    /// Assigns equilibrium forces. On `Ok`, `forces[i]` is `f_i`, the force **on finger i** (Σb,
    /// N), and [`lambda`](Self::lambda) / [`gamma`](Self::gamma) hold `λ_i`, `γ_i`; otherwise all
    /// of them are NaN. `forces.len()` must equal `problem.contacts.len()` (else
    /// `NumericalFailure`). Never panics and never prints.
    pub fn assign(&mut self, problem: &ForceProblem<'_>, forces: &mut [Vec2]) -> ForceOutcome {
        let n = problem.contacts.len();
        forces.fill(Vec2::repeat(f64::NAN));
        self.lambda.clear();
        self.lambda.resize(n, f64::NAN);
        self.gamma.clear();
        self.gamma.resize(n, f64::NAN);
        if forces.len() != n || problem.validate().is_err() {
            return ForceOutcome::failed(ForceStatus::NumericalFailure);
        }
        if problem.limit.is_some_and(|limit| limit < problem.grip) {
            return ForceOutcome::failed(ForceStatus::Infeasible);
        }
        self.scaled.load(problem);
        match self.solve_scaled(problem.method) {
            Ok(()) => self.finish(problem, forces),
            Err(status) => ForceOutcome::failed(status),
        }
    }

    /// `λ_i` (N) of the last assignment, one per contact; NaN unless it was `Ok`.
    #[must_use]
    pub fn lambda(&self) -> &[f64] {
        &self.lambda
    }

    /// `γ_i` (N) of the last assignment, one per contact (0 for sliding contacts); NaN unless it
    /// was `Ok`.
    #[must_use]
    pub fn gamma(&self) -> &[f64] {
        &self.gamma
    }

    /// Runs the method's stages on the scaled problem; the answer is left in `self.polisher.x`.
    fn solve_scaled(&mut self, method: AssignMethod) -> Result<(), ForceStatus> {
        match method {
            AssignMethod::MinNorm => {
                let stage1 = Bounds {
                    upper: self.scaled.limit,
                    margin: 0.0,
                };
                let layout = self.load_least_norm(stage1);
                if self.try_hint(&layout) {
                    return Ok(());
                }
                self.solve_with_clarabel(&layout)
            }
            AssignMethod::MinMax => self.solve_lexicographic(Program::MinMaxLp),
            AssignMethod::MaxMargin => self.solve_lexicographic(Program::MaxMarginLp),
        }
    }

    /// `MinMax` and `MaxMargin`: the least-norm point among the optima of the stage-1 LP.
    ///
    /// With a certified optimum `τ*` (see [`Self::certified_optimum`]) stage 2 bounds the
    /// objective by `τ*` itself: feasibility of that QP proves `τ*` optimal, so its least-norm
    /// solution is the exact answer. The remembered active sets of both stages are tried first;
    /// then Clarabel solves the LP, and stage 2 starts from the remembered set at the certified
    /// bound, else is solved with the bound relaxed by [`LP_OPTIMUM_SLACK`] (robust against the
    /// LP's tolerance) and polished again at `τ*`. Only when no optimum is certified does the
    /// relaxed solution stand.
    fn solve_lexicographic(&mut self, program: Program) -> Result<(), ForceStatus> {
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
            self.solve_with_clarabel(&layout)?;
        }
        let Some(tau) = exact else { return Ok(()) };
        // The relaxed solution's active set, with the bound moved to the certified optimum.
        self.saved.clone_from(&self.polisher.x);
        let layout = self.load_least_norm(self.stage2_bounds(program, tau));
        if self.try_hint(&layout) {
            self.canonicalize_lexicographic(program, tau);
        } else {
            self.polisher.x.clone_from(&self.saved);
        }
        Ok(())
    }

    /// Stage-2 bounds for the stage-1 objective value `tau`.
    fn stage2_bounds(&self, program: Program, tau: f64) -> Bounds {
        let limit = self.scaled.limit;
        match program {
            Program::MaxMarginLp => Bounds {
                upper: limit,
                margin: tau.max(0.0),
            },
            _ => Bounds {
                upper: Some(limit.map_or(tau, |l| l.min(tau))),
                margin: 0.0,
            },
        }
    }

    /// Loads the stage-1 LP (CSC and dense rows).
    fn load_epigraph(&mut self, program: Program) -> Layout {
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
    fn epigraph_from_hint(&mut self, program: Program) -> Option<f64> {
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
    fn solve_epigraph(&mut self, program: Program) -> Result<(f64, Option<f64>), ForceStatus> {
        let layout = self.load_epigraph(program);
        let slot = self.solver_for(&layout)?;
        let solver = &mut self.solvers[slot].solver;
        solver.solve();
        let solution = &solver.solution;
        if reports_infeasible(solution.status) {
            return Err(ForceStatus::Infeasible);
        }
        let solved =
            (solution.status == SolverStatus::Solved).then(|| solution.x[layout.tau_column()]);
        confident_active_rows(&layout, &solution.z, &solution.s, &mut self.seed);
        self.polisher.start(&self.rows, self.seed.iter().copied());
        let exact = self.certified_optimum(&layout);
        match solved.or(exact) {
            Some(value) => Ok((value, exact)),
            None => Err(self.classify_unsettled()),
        }
    }

    /// Polishes the LP on its current active rows and returns `τ` there if it is a certified
    /// bound on the optimum: `e_τ` lies in the span of the active rows (so `τ` is the same all
    /// over their affine hull) with multipliers of dual-feasible sign (so that value is the dual
    /// objective: a lower bound on `min τ`, an upper bound on `max τ`).
    fn certified_optimum(&mut self, layout: &Layout) -> Option<f64> {
        let tau = layout.tau_column();
        let direction = if layout.program == Program::MaxMarginLp {
            -1.0
        } else {
            1.0
        };
        let polisher = &mut self.polisher;
        let certified = polisher.solve(&self.rows)
            && polisher.express_unit_vector(tau)
            && polisher.expression[EQ_ROWS..]
                .iter()
                .all(|&v| direction * v <= MULTIPLIER_TOL);
        self.tau_source.clone_from(&polisher.active);
        certified.then(|| polisher.x[tau])
    }

    /// Makes an exact lexicographic answer canonical: recomputes `τ*` from every LP row active
    /// at it (in row order), then the stage-2 point from every stage-2 row active at it, and
    /// remembers both sets. When `tau` already came from exactly those LP rows the stage-2 point,
    /// canonical for `tau`, stays. Keeps the answer as it is if `τ*` cannot be recomputed.
    fn canonicalize_lexicographic(&mut self, program: Program, tau: f64) {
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

    /// Assembles the least-norm program for `bounds` (CSC and dense rows).
    fn load_least_norm(&mut self, bounds: Bounds) -> Layout {
        let layout = Layout::new(Program::LeastNorm, &self.scaled, bounds.upper.is_some());
        self.assembly.build(&layout, &self.scaled, bounds);
        self.rows.load(&layout, &self.assembly);
        layout
    }

    /// Tries the active set remembered for this structure; `true` if it certifies.
    fn try_hint(&mut self, layout: &Layout) -> bool {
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
    fn solve_with_clarabel(&mut self, layout: &Layout) -> Result<(), ForceStatus> {
        let slot = self.solver_for(layout)?;
        let solver = &mut self.solvers[slot].solver;
        solver.solve();
        let solution = &solver.solution;
        if reports_infeasible(solution.status) {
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
    fn classify_unsettled(&mut self) -> ForceStatus {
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
    fn canonicalize(&mut self, slot: usize) -> bool {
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
    fn find_solver(&mut self, layout: &Layout) -> Option<usize> {
        let rolling = &self.scaled.rolling;
        let slot = self.solvers.iter().position(|s| {
            s.program == layout.program && s.upper == layout.upper && s.rolling == *rolling
        })?;
        self.clock += 1;
        self.solvers[slot].last_use = self.clock;
        Some(slot)
    }

    /// The cached solver for the current assembly's structure, loaded with its numbers, or a new
    /// one (replacing the least recently used beyond [`MAX_CACHED_SOLVERS`]).
    fn solver_for(&mut self, layout: &Layout) -> Result<usize, ForceStatus> {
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

    /// Unscales the polished solution, writes the forces, verifies them in SI units and computes
    /// the objective.
    fn finish(&mut self, problem: &ForceProblem<'_>, forces: &mut [Vec2]) -> ForceOutcome {
        let scale = self.scaled.force_scale;
        let x = &self.polisher.x;
        let mut rolling_var = problem.contacts.len();
        for (i, contact) in problem.contacts.iter().enumerate() {
            self.lambda[i] = scale * x[i];
            self.gamma[i] = match contact.friction {
                Some(_) => {
                    rolling_var += 1;
                    scale * x[rolling_var - 1]
                }
                None => 0.0,
            };
            let tangent = Vec2::new(-contact.normal.y, contact.normal.x);
            forces[i] = self.lambda[i] * contact.normal - self.gamma[i] * tangent;
        }
        if !verify(problem, &self.lambda, forces) {
            forces.fill(Vec2::repeat(f64::NAN));
            self.lambda.fill(f64::NAN);
            self.gamma.fill(f64::NAN);
            return ForceOutcome::failed(ForceStatus::NumericalFailure);
        }
        let (lambda, gamma) = (&self.lambda, &self.gamma);
        let objective = match problem.method {
            AssignMethod::MinNorm => lambda.iter().chain(gamma).map(|v| v * v).sum(),
            AssignMethod::MinMax => lambda.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            AssignMethod::MaxMargin => problem
                .contacts
                .iter()
                .zip(lambda.iter().zip(gamma))
                .filter_map(|(c, (l, g))| c.friction.map(|mu| mu * l - g.abs()))
                .fold(f64::INFINITY, f64::min),
        };
        ForceOutcome {
            status: ForceStatus::Ok,
            objective,
        }
    }
}

/// The inequality rows an interior-point solution shows as active (dual above slack), the most
/// confident first.
fn confident_active_rows(layout: &Layout, z: &[f64], s: &[f64], out: &mut Vec<usize>) {
    out.clear();
    out.extend((EQ_ROWS..layout.rows()).filter(|&j| z[j] > s[j]));
    let confidence = |j: usize| z[j] / s[j].max(f64::MIN_POSITIVE);
    out.sort_by(|&i, &j| confidence(j).total_cmp(&confidence(i)));
}

/// Whether Clarabel reports the problem primal infeasible (at full or reduced accuracy). Every
/// other status that is not backed by a certified polish is a numerical failure.
fn reports_infeasible(status: SolverStatus) -> bool {
    matches!(
        status,
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible
    )
}

/// The 2-D cross product `a × b = a_x b_y − a_y b_x`.
fn cross(a: Vec2, b: Vec2) -> f64 {
    a.x * b.y - a.y * b.x
}

/// Checks the SI-unit answer against the constraints with [`VERIFY_TOL`].
fn verify(problem: &ForceProblem<'_>, lambda: &[f64], forces: &[Vec2]) -> bool {
    let weight = problem.weight;
    let mut net_force = -weight;
    let mut net_moment = -cross(problem.com - problem.origin, weight);
    let mut total = weight.norm();
    let mut force_scale = problem.grip.max(weight.norm());
    for ((contact, f), &l) in problem.contacts.iter().zip(forces).zip(lambda) {
        if !(f.x.is_finite() && f.y.is_finite() && l.is_finite()) {
            return false;
        }
        net_force += f;
        net_moment += cross(contact.point - problem.origin, *f);
        total += f.norm();
        force_scale = force_scale.max(l);
    }
    let bound_tol = VERIFY_TOL * force_scale;
    let residual = net_force
        .x
        .abs()
        .max(net_force.y.abs())
        .max(net_moment.abs());
    if residual > VERIFY_TOL * total.max(1.0) {
        return false;
    }
    problem
        .contacts
        .iter()
        .zip(forces)
        .zip(lambda)
        .all(|((contact, f), &l)| {
            let tangent = Vec2::new(-contact.normal.y, contact.normal.x);
            let (f_n, f_t, size) = (f.dot(&contact.normal), f.dot(&tangent), f.norm());
            let in_bounds = l >= problem.grip - bound_tol
                && problem.limit.is_none_or(|limit| l <= limit + bound_tol);
            let in_cone = match contact.friction {
                Some(mu) => f_t.abs() <= mu * f_n + VERIFY_TOL * size && f_n >= -VERIFY_TOL * size,
                None => f_t.abs() <= VERIFY_TOL * size,
            };
            in_bounds && in_cone
        })
}

/// Which optimisation problem a Clarabel solver holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Program {
    /// `min ½‖x‖²` (the `MinNorm` QP and stage 2 of the LP methods).
    LeastNorm,
    /// `min τ` with `λ_i ≤ τ`.
    MinMaxLp,
    /// `max τ` with `τ ≤ μ_i λ_i ∓ γ_i`, `τ ≥ 0`.
    MaxMarginLp,
}

/// Variable and row indices of a program for the current contacts.
///
/// Variables: `λ̂_0..λ̂_{n−1}`, then `γ̂` of each rolling contact in order, then `τ̂` for the LPs.
/// Rows: 3 equalities, `n` grip rows `−λ̂_i ≤ −grip`, `n` upper rows (`λ̂_i ≤ upper`, or
/// `λ̂_i − τ̂ ≤ 0` for `MinMaxLp`), for `MinMaxLp` with a limit one row `τ̂ ≤ limit`, two friction
/// rows `±γ̂ − μ λ̂ (+ τ̂) ≤ −margin` per rolling contact, and for `MaxMarginLp` the row `−τ̂ ≤ 0`.
/// The program, `upper` and the contact modes fix the sparsity pattern.
#[derive(Clone, Copy)]
struct Layout {
    program: Program,
    /// There is an upper bound (`limit`, or stage 2 of `MinMax`).
    upper: bool,
    n: usize,
    rolling_count: usize,
}

impl Layout {
    fn new(program: Program, scaled: &ScaledProblem, upper: bool) -> Self {
        let (n, rolling_count) = (scaled.rolling.len(), scaled.rolling_contacts.len());
        Self {
            program,
            upper,
            n,
            rolling_count,
        }
    }

    fn vars(&self) -> usize {
        self.n + self.rolling_count + usize::from(self.program != Program::LeastNorm)
    }

    fn tau_column(&self) -> usize {
        self.n + self.rolling_count
    }

    fn has_upper_rows(&self) -> bool {
        self.program == Program::MinMaxLp || self.upper
    }

    fn grip_row(&self, i: usize) -> usize {
        EQ_ROWS + i
    }

    fn upper_row(&self, i: usize) -> usize {
        EQ_ROWS + self.n + i
    }

    fn tau_limit_row(&self) -> Option<usize> {
        let first = EQ_ROWS + self.n + if self.has_upper_rows() { self.n } else { 0 };
        (self.program == Program::MinMaxLp && self.upper).then_some(first)
    }

    /// First of the two friction rows of rolling variable `r` (`+γ̂`, then `−γ̂`).
    fn friction_row(&self, r: usize) -> usize {
        let first = EQ_ROWS + self.n + if self.has_upper_rows() { self.n } else { 0 };
        first + usize::from(self.tau_limit_row().is_some()) + 2 * r
    }

    fn tau_sign_row(&self) -> Option<usize> {
        (self.program == Program::MaxMarginLp).then(|| self.friction_row(self.rolling_count))
    }

    fn rows(&self) -> usize {
        self.friction_row(self.rolling_count) + usize::from(self.tau_sign_row().is_some())
    }
}

/// Right-hand sides that vary between the stages (scaled units).
#[derive(Clone, Copy)]
struct Bounds {
    /// Upper bound on every `λ̂` (on `τ̂` for `MinMaxLp`), if any.
    upper: Option<f64>,
    /// Required friction margin `μ λ̂ − |γ̂|` at every rolling contact.
    margin: f64,
}

/// The problem in scaled units: forces divided by `force_scale`, moments about the contact
/// centroid divided by `force_scale · length_scale`.
#[derive(Default)]
struct ScaledProblem {
    force_scale: f64,
    rolling: Vec<bool>,
    /// Coefficients of `λ̂_i` in the three equalities.
    normal_columns: Vec<[f64; 3]>,
    /// Per rolling variable: its contact, `μ`, and the coefficients of `γ̂` in the equalities.
    rolling_contacts: Vec<(usize, f64, [f64; 3])>,
    eq_rhs: [f64; 3],
    grip: f64,
    limit: Option<f64>,
}

impl ScaledProblem {
    fn load(&mut self, problem: &ForceProblem<'_>) {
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
        let force = problem.grip.max(weight.norm());
        let force = if force > 0.0 {
            force
        } else {
            problem.limit.filter(|&l| l > 0.0).unwrap_or(1.0)
        };
        self.force_scale = force;
        self.rolling.clear();
        self.normal_columns.clear();
        self.rolling_contacts.clear();
        for (i, c) in contacts.iter().enumerate() {
            let arm = c.point - centroid;
            let tangent = Vec2::new(-c.normal.y, c.normal.x);
            self.rolling.push(c.friction.is_some());
            self.normal_columns
                .push([-c.normal.x, -c.normal.y, -cross(arm, c.normal) / length]);
            if let Some(mu) = c.friction {
                let column = [tangent.x, tangent.y, cross(arm, tangent) / length];
                self.rolling_contacts.push((i, mu, column));
            }
        }
        let weight_moment = cross(problem.com - centroid, weight);
        self.eq_rhs = [
            -weight.x / force,
            -weight.y / force,
            -weight_moment / (length * force),
        ];
        self.grip = problem.grip / force;
        self.limit = problem.limit.map(|l| l / force);
    }
}

/// A program's constraint matrix (CSC) and right-hand side, rebuilt in place for every solve.
#[derive(Default)]
struct Assembly {
    colptr: Vec<usize>,
    rowval: Vec<usize>,
    nzval: Vec<f64>,
    b: Vec<f64>,
}

impl Assembly {
    fn build(&mut self, layout: &Layout, scaled: &ScaledProblem, bounds: Bounds) {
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
                self.entry(layout.upper_row(i), 1.0);
            }
            if let Some(&(r, &(_, mu, _))) = rolling.peek().filter(|(_, rc)| rc.0 == i) {
                self.entry(layout.friction_row(r), -mu);
                self.entry(layout.friction_row(r) + 1, -mu);
                rolling.next();
            }
            self.colptr.push(self.rowval.len());
        }
        for (r, (_, _, column)) in scaled.rolling_contacts.iter().enumerate() {
            for (row, &v) in column.iter().enumerate() {
                self.entry(row, v);
            }
            self.entry(layout.friction_row(r), 1.0);
            self.entry(layout.friction_row(r) + 1, -1.0);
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
                for r in 0..layout.rolling_count {
                    self.entry(layout.friction_row(r), 1.0);
                    self.entry(layout.friction_row(r) + 1, 1.0);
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
            self.b[layout.grip_row(i)] = -scaled.grip;
            if layout.has_upper_rows() && program != Program::MinMaxLp {
                self.b[layout.upper_row(i)] = bounds.upper.unwrap_or(0.0);
            }
        }
        if let Some(row) = layout.tau_limit_row() {
            self.b[row] = bounds.upper.unwrap_or(0.0);
        }
        for r in 0..layout.rolling_count {
            self.b[layout.friction_row(r)] = -bounds.margin;
            self.b[layout.friction_row(r) + 1] = -bounds.margin;
        }
    }

    /// The phase-1 LP of [`ForceAssigner::classify_unsettled`] over the least-norm rows, variables
    /// `[x, t]`: rows `±(a_k x − b_k) − t ≤ 0` for the equalities (rows `2k`, `2k + 1`),
    /// `a_j x − t ≤ b_j` for the inequalities (row `j + 3`), and `−t ≤ 0` last.
    fn build_phase_one(&mut self, rows: &DenseRows) {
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
struct DenseRows {
    /// Incremented by every `load`, so a polish can tell whether it is of the current rows.
    version: u64,
    count: usize,
    vars: usize,
    a: Vec<f64>,
    b: Vec<f64>,
}

impl DenseRows {
    fn load(&mut self, layout: &Layout, assembly: &Assembly) {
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

    fn row(&self, j: usize) -> &[f64] {
        &self.a[j * self.vars..(j + 1) * self.vars]
    }

    /// `b_j − a_j·x` (negative: violated inequality).
    fn slack(&self, j: usize, x: &[f64]) -> f64 {
        self.b[j] - dot(self.row(j), x)
    }

    /// Scale for tolerances on row `j` at `x`: `max(1, |b_j|, max|x_k|)`, the size of the terms
    /// of `b_j − a_j·x` and of the rounding errors in a polished `x` (scaled rows have entries of
    /// order 1).
    fn scale(&self, j: usize, x: &[f64]) -> f64 {
        x.iter()
            .fold(self.b[j].abs().max(1.0), |m, v| m.max(v.abs()))
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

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
struct Polisher {
    /// Inequality rows held active, in processing order.
    active: Vec<usize>,
    /// `DenseRows::version` of the rows of the last `solve`.
    solved_version: u64,
    /// Whether each row is in `active` (or is an equality).
    is_active: Vec<bool>,
    /// The least-norm point on the active rows.
    x: Vec<f64>,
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
    expression: Vec<f64>,
    /// Iterate and step of [`Self::descend`].
    current: Vec<f64>,
    direction: Vec<f64>,
    /// Positions of dependent rows that the earlier rows contradict.
    contradicted: Vec<usize>,
    work: Vec<f64>,
}

impl Polisher {
    /// Sets the active inequality rows (row indices ≥ 3, in processing order).
    fn start(&mut self, rows: &DenseRows, active: impl Iterator<Item = usize>) {
        self.active.clear();
        self.active.extend(active);
        self.is_active.clear();
        self.is_active.resize(rows.count, false);
        self.is_active[..EQ_ROWS].fill(true);
        for &j in &self.active {
            self.is_active[j] = true;
        }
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
    fn solve(&mut self, rows: &DenseRows) -> bool {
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
    /// vector `e_k` in the rows used by the last `solve`; `false` if it is not in their span.
    fn express_unit_vector(&mut self, k: usize) -> bool {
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
    fn descend(&mut self, rows: &DenseRows, start: &[f64]) -> bool {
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

    /// Drops the active row whose multiplier has the most wrong sign (beyond [`MULTIPLIER_TOL`]
    /// relative to `max(1, max|x|)`); `false` if there is none, i.e. the multipliers are dual
    /// feasible.
    fn drop_wrong_signed(&mut self) -> bool {
        let tol = MULTIPLIER_TOL * self.x.iter().fold(1.0_f64, |m, v| m.max(v.abs()));
        let wrong_sign = (0..self.active.len())
            .map(|k| (k, self.coefficients[EQ_ROWS + k]))
            .filter(|&(_, u)| u > tol)
            .max_by(|a, b| a.1.total_cmp(&b.1));
        let Some((k, _)) = wrong_sign else {
            return false;
        };
        let j = self.active.remove(k);
        self.is_active[j] = false;
        true
    }

    /// Solves, then corrects the active set (adding the most violated row in front, else dropping
    /// the row with the most wrong-signed multiplier) until the KKT conditions hold; `true` if
    /// they do.
    fn refine(&mut self, rows: &DenseRows) -> bool {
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

/// A Clarabel solver kept for one problem structure.
struct CachedSolver {
    program: Program,
    upper: bool,
    rolling: Vec<bool>,
    solver: DefaultSolver<f64>,
    /// Canonical active set of the last solution of this structure.
    active_hint: Option<Vec<usize>>,
    /// Value of the assigner's use counter when this solver was last looked up.
    last_use: u64,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn squeeze(friction: Option<f64>) -> Vec<ForceContact> {
        vec![
            ForceContact {
                point: Vec2::new(0.02, 0.0),
                normal: Vec2::new(1.0, 0.0),
                friction,
            },
            ForceContact {
                point: Vec2::new(-0.02, 0.0),
                normal: Vec2::new(-1.0, 0.0),
                friction,
            },
        ]
    }

    fn held(contacts: &[ForceContact]) -> ForceProblem<'_> {
        ForceProblem {
            contacts,
            origin: Vec2::zeros(),
            com: Vec2::zeros(),
            weight: Vec2::new(0.0, -1.0),
            grip: 1.0,
            limit: Some(5.0),
            method: AssignMethod::MinNorm,
        }
    }

    fn dense(rows: &[&[f64]], b: &[f64]) -> DenseRows {
        DenseRows {
            version: 1,
            count: rows.len(),
            vars: rows[0].len(),
            a: rows.concat(),
            b: b.to_vec(),
        }
    }

    #[test]
    fn assigner_is_send() {
        fn send<T: Send>() {}
        send::<ForceAssigner>();
    }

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

    #[test]
    fn validate_names_the_problem() {
        let mut contacts = squeeze(Some(0.5));
        contacts[0].normal = Vec2::new(2.0, 0.0);
        let bad = held(&contacts).validate();
        assert_eq!(
            bad,
            Err(ForceInputError::NotUnitNormal {
                contact: 0,
                length: 2.0
            })
        );
        contacts[0].normal = Vec2::new(1.0, 0.0);
        contacts[1].friction = Some(-0.1);
        let bad = held(&contacts).validate();
        assert_eq!(
            bad,
            Err(ForceInputError::NegativeFriction {
                contact: 1,
                friction: -0.1
            })
        );
        let good = squeeze(Some(0.5));
        let p = held(&good);
        assert_eq!(
            ForceProblem { grip: -1.0, ..p }.validate(),
            Err(ForceInputError::NegativeGrip(-1.0))
        );
        let bad = ForceProblem {
            limit: Some(f64::NAN),
            ..p
        };
        assert_eq!(
            bad.validate(),
            Err(ForceInputError::NonFinite { field: "limit" })
        );
        assert_eq!(p.validate(), Ok(()));
    }
}
