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
//! on the finger). The 2-D cross product is [`crate::math::geometry::cross`], `a × b = a_x b_y − a_y b_x`,
//! and `t_i` is [`crate::math::geometry::perp`]`(n_i)`.
//!
//! # Formulation
//! With the weight `W = m g` acting at the centre of gravity `p_g` and moments taken about `p_o`:
//!
//! ```text
//! Σ c_i + W = 0                                  force balance
//! Σ (p_i − p_o) × c_i + (p_g − p_o) × W = 0      moment balance
//! grip_i ≤ λ_i (≤ limit_i, when a limit is given)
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
//! Where the interior-point iterate's active rows do not certify `τ*` (a nearly degenerate LP,
//! whose optimum barely depends on some row), a crossover walks from the iterate along the edges
//! of the feasible set to an optimal vertex, whose rows do. Where stage 2 cannot be polished at
//! `τ*` but the optimum is unique (strictly positive multipliers on rows that fix every
//! variable), the LP's vertex is the answer. Should neither hold, the relaxed solution is
//! returned, within about 1e-8 (relative) of the exact one. In testing that happened only with
//! friction coefficients above [`HISTORY_FREE_FRICTION`] (10⁵): on 5 of the 600 random problems
//! of the high-friction test, all `MaxMargin` with μ above 2·10⁷. (Before the crossover it also
//! happened at μ = 0.5: on 100 of the 10⁵ points of `benches/ex2_assign_max_margin.toml`.)
//!
//! # Numerics
//! The problems are solved with Clarabel after scaling forces by `max(grip, |W|)` and lengths by
//! the spread of the contact points about their centroid (moments are taken about the centroid
//! internally, which is equivalent under force balance), each friction row by `max(1, μ)` and
//! the `MaxMargin` margin by `max(1, min μ)` (see `problem`; with every μ ≤ 1 nothing changes).
//! Each QP solution is then **polished**:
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
//! Each contact may carry its own bounds ([`ForceContact::grip`], [`ForceContact::limit`]; a
//! set force is `grip = limit`), which replace the problem's for that contact; where no contact
//! has its own limit, the rows are exactly those of the shared bounds.
//!
//! Infeasibility comes from Clarabel's certificate. Where the solver ends without a verdict (its
//! infeasibility detection can fail to converge on nearly degenerate contact sets) a phase-1 LP,
//! the least possible worst constraint violation, decides: above 1e-8 (scaled) the problem is
//! [`ForceStatus::Infeasible`], otherwise it is a [`ForceStatus::NumericalFailure`]. Before any
//! of that, the infeasibility certificate learnt at an earlier problem (a wrench functional that
//! separates the weight from every admissible contact wrench, `farkas`) is checked exactly at
//! the problem; it is accepted only where it proves the phase-1 optimum above 1e-6, so that every
//! path of the solve would also end in `Infeasible`.
//!
//! # Speed
//! One [`ForceAssigner`] per worker thread keeps its buffers and one Clarabel solver per problem
//! structure (program, which contacts roll, whether an upper bound exists); later problems of the
//! same structure only overwrite the numbers. It also remembers the last canonical active set of
//! each structure and tries it first: in a sweep, neighbouring grid points nearly always share it,
//! and then a problem costs a few polishes instead of interior-point solves. A guess is only
//! accepted after the full certificate, so it does not change the answer; above a friction
//! coefficient of [`HISTORY_FREE_FRICTION`] no guess is tried, since there the certificate of a
//! guess may succeed where the cold solve ends in the relaxed answer. Infeasible problems
//! are the same in reverse: the equality multipliers of Clarabel's last infeasibility
//! certificate, kept in Σb, usually prove the next infeasible grid point too, in a few dozen
//! flops instead of an interior-point solve that ends in a dual ray (measured on a 40³ grid of
//! `benches/bracket_fixture_1e6.toml`, 12,538 of its 12,585 infeasible points, one thread).
//!
//! # Layout
//! This file is the façade: the problem and outcome types, [`ForceAssigner`] and the dispatch
//! from [`AssignMethod`] to a strategy. Behind it, one private file per idea:
//!
//! | file | responsibility |
//! |---|---|
//! | `problem` | scaling, the variable/row layout of each program, CSC and dense assembly |
//! | `polish` | exact least-norm point on an active set, KKT corrections, active-set descent |
//! | `solver` | the Clarabel solver cache, the remembered active sets, the least-norm solve (`MinNorm`) |
//! | `lexicographic` | the LP strategies `MinMax`/`MaxMargin` with the least-norm tie-break |
//! | `farkas` | infeasibility certificates: the exact check at a problem, the transport between problems |
//! | `check` | input validation ([`ForceInputError`], re-exported) and the SI-unit verification of every `Ok` answer |
//!
//! A new strategy is a new [`AssignMethod`] variant, its file (an `impl ForceAssigner` block
//! that leaves the scaled answer in the polisher, as the existing ones do), one arm in
//! `ForceAssigner::solve_scaled` and one in `objective`; assembly, polishing, caching and the
//! final check are shared.

mod check;
mod farkas;
mod lexicographic;
mod polish;
mod problem;
mod solver;

use crate::math::geometry::perp;
/// A planar vector in Σb (m or N): the crate's [`crate::math::geometry::Vec2`].
pub use crate::math::geometry::Vec2;
pub use check::ForceInputError;
use clarabel::solver::DefaultSettings;
use farkas::Certificate;
use polish::Polisher;
use problem::{Assembly, Bounds, DenseRows, Program, ScaledProblem};
use solver::CachedSolver;

/// Relative slack on the LP optimum used by the second (least-norm) stage of `MinMax` and
/// `MaxMargin`.
pub const LP_OPTIMUM_SLACK: f64 = 1e-8;

/// The friction coefficient above which a problem is solved without the active sets remembered
/// from earlier problems. There a friction row carries `γ̂` with the weight `1/μ` beside a
/// margin of order `μ λ̂`, so the exact polish of an LP's optimal face can miss its `1e-11`
/// tolerances by rounding: the remembered set of a neighbouring point may then certify where the
/// cold solve returns the relaxed answer (see [`LP_OPTIMUM_SLACK`]), and the answer would
/// depend on the points solved before it. Up to this value the random problems of the tests are
/// exact either way.
pub const HISTORY_FREE_FRICTION: f64 = 1e5;

/// Relative tolerance of the final check of every `Ok` answer (equilibrium residual against
/// `max(1, Σ|f_i| + |W|)`, friction cone and sliding normality against `|f_i|`, grip and limit
/// against the force scale).
pub const VERIFY_TOL: f64 = 1e-11;

/// How the equilibrium forces are chosen.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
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
    /// This contact's own smallest normal push (N), over the problem's `grip`.
    pub grip: Option<f64>,
    /// This contact's own largest normal push (N), over the problem's `limit`. A set force (a
    /// clamp) is `grip = limit`.
    pub limit: Option<f64>,
}

impl ForceContact {
    /// The contact's smallest normal push in `problem` (N).
    #[inline]
    #[must_use]
    pub fn grip_in(&self, problem: &ForceProblem<'_>) -> f64 {
        self.grip.unwrap_or(problem.grip)
    }

    /// The contact's largest normal push in `problem` (N), if any.
    #[inline]
    #[must_use]
    pub fn limit_in(&self, problem: &ForceProblem<'_>) -> Option<f64> {
        self.limit.or(problem.limit)
    }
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
    /// Smallest normal push at every contact without its own (N), `≥ 0`.
    pub grip: f64,
    /// Largest normal push at every contact without its own (N), if any; a contact whose
    /// largest push is below its smallest makes the problem infeasible.
    pub limit: Option<f64>,
    /// The objective.
    pub method: AssignMethod,
}

/// Result class of an assignment.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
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
    /// The stage-1 LP's interior-point solution, the start of a crossover.
    iterate: Vec<f64>,
    /// The stage-1 LP's point at its last certified optimum.
    lp_point: Vec<f64>,
    /// The LP rows (in processing order) whose polish gave the last certified `τ`.
    tau_source: Vec<usize>,
    lambda: Vec<f64>,
    gamma: Vec<f64>,
    /// The infeasibility certificate of the last problem that had one (see `farkas`).
    certificate: Option<Certificate>,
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
        Self {
            settings: solver::settings(),
            solvers: Vec::new(),
            clock: 0,
            scaled: ScaledProblem::default(),
            assembly: Assembly::default(),
            rows: DenseRows::default(),
            polisher: Polisher::default(),
            seed: Vec::new(),
            saved: Vec::new(),
            point: Vec::new(),
            iterate: Vec::new(),
            lp_point: Vec::new(),
            tau_source: Vec::new(),
            lambda: Vec::new(),
            gamma: Vec::new(),
            certificate: None,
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
        let empty = |c: &ForceContact| c.limit_in(problem).is_some_and(|l| l < c.grip_in(problem));
        if problem.contacts.iter().any(empty) {
            return ForceOutcome::failed(ForceStatus::Infeasible);
        }
        self.scaled.load(problem);
        if self.scaled.largest_friction() > HISTORY_FREE_FRICTION {
            for cached in &mut self.solvers {
                cached.active_hint = None;
            }
        }
        if self.certificate.is_some_and(|c| c.proves(&self.scaled)) {
            return ForceOutcome::failed(ForceStatus::Infeasible);
        }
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

    /// Keeps the equality multipliers `y` of a Clarabel infeasibility certificate of the
    /// current problem as the certificate to try on the next problems, if they prove this one
    /// infeasible by the margin of `farkas` (else the previous certificate stays).
    fn learn_certificate(&mut self, y: [f64; 3]) {
        if farkas::proves_infeasible(&self.scaled, y) {
            self.certificate = Certificate::from_scaled(&self.scaled, y).or(self.certificate);
        }
    }

    /// Runs the method's strategy on the scaled problem; the answer is left in `self.polisher.x`.
    fn solve_scaled(&mut self, method: AssignMethod) -> Result<(), ForceStatus> {
        match method {
            AssignMethod::MinNorm => self.solve_least_norm(Bounds {
                upper: self.scaled.limit,
                margin: 0.0,
            }),
            AssignMethod::MinMax => self.solve_lexicographic(Program::MinMaxLp),
            AssignMethod::MaxMargin => self.solve_lexicographic(Program::MaxMarginLp),
        }
    }

    /// Unscales the polished solution, writes the forces, verifies them in SI units and computes
    /// the objective.
    fn finish(&mut self, problem: &ForceProblem<'_>, forces: &mut [Vec2]) -> ForceOutcome {
        let scale = self.scaled.force_scale;
        let x = &self.polisher.x;
        let mut rolling_var = problem.contacts.len();
        for (i, contact) in problem.contacts.iter().enumerate() {
            // A set force (grip = limit, a clamp) is that force exactly.
            self.lambda[i] = match (contact.grip, contact.limit) {
                (Some(g), Some(l)) if g == l => g,
                _ => scale * x[i],
            };
            self.gamma[i] = match contact.friction {
                Some(_) => {
                    rolling_var += 1;
                    scale * x[rolling_var - 1]
                }
                None => 0.0,
            };
            let tangent = perp(contact.normal);
            forces[i] = self.lambda[i] * contact.normal - self.gamma[i] * tangent;
        }
        if !check::verify(problem, &self.lambda, forces) {
            forces.fill(Vec2::repeat(f64::NAN));
            self.lambda.fill(f64::NAN);
            self.gamma.fill(f64::NAN);
            return ForceOutcome::failed(ForceStatus::NumericalFailure);
        }
        let objective = objective(problem, &self.lambda, &self.gamma);
        ForceOutcome {
            status: ForceStatus::Ok,
            objective,
        }
    }
}

/// Whether forces found by other means pass the final check of every `Ok` answer of
/// [`ForceAssigner::assign`]: `forces[i]` the force on finger i and `lambda[i]` its normal push
/// `λ_i` (Σb, N), checked in SI units to [`VERIFY_TOL`] for the equilibrium residual, grip and
/// limit, the friction cones of rolling contacts and the normality of sliding forces. The
/// problem's `method` is not read. False on a length mismatch or a non-finite value.
#[must_use]
pub fn verify_forces(problem: &ForceProblem<'_>, lambda: &[f64], forces: &[Vec2]) -> bool {
    let n = problem.contacts.len();
    n > 0 && lambda.len() == n && forces.len() == n && check::verify(problem, lambda, forces)
}

/// The value of the method's objective at an answer (SI units): `Σ λ_i² + γ_i²` (N²) for
/// `MinNorm`, `max λ_i` (N) for `MinMax`, `min (μ_i λ_i − |γ_i|)` over the rolling contacts (N)
/// for `MaxMargin`.
fn objective(problem: &ForceProblem<'_>, lambda: &[f64], gamma: &[f64]) -> f64 {
    match problem.method {
        AssignMethod::MinNorm => lambda.iter().chain(gamma).map(|v| v * v).sum(),
        AssignMethod::MinMax => lambda.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        AssignMethod::MaxMargin => problem
            .contacts
            .iter()
            .zip(lambda.iter().zip(gamma))
            .filter_map(|(c, (l, g))| c.friction.map(|mu| mu * l - g.abs()))
            .fold(f64::INFINITY, f64::min),
    }
}

/// Problems shared by the unit tests of the pieces.
#[cfg(test)]
mod fixtures {
    use super::{AssignMethod, ForceContact, ForceProblem, Vec2};

    /// Two opposed contacts at x = ±0.02 m, outward normals ±x, with friction `friction`.
    pub(crate) fn squeeze(friction: Option<f64>) -> Vec<ForceContact> {
        vec![
            ForceContact {
                point: Vec2::new(0.02, 0.0),
                normal: Vec2::new(1.0, 0.0),
                friction,
                grip: None,
                limit: None,
            },
            ForceContact {
                point: Vec2::new(-0.02, 0.0),
                normal: Vec2::new(-1.0, 0.0),
                friction,
                grip: None,
                limit: None,
            },
        ]
    }

    /// `contacts` holding 1 N of weight at the origin, grip 1 N, limit 5 N, `MinNorm`.
    pub(crate) fn held(contacts: &[ForceContact]) -> ForceProblem<'_> {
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

    /// As [`held`] with 2 N of weight. On [`squeeze`] with μ = 0.5 the balance forces
    /// `γ₁ = −γ₂ = 1 N` (moments about the origin) and `λ₁ = λ₂`, so `λ ≥ |γ|/μ = 2 N`: the
    /// forces on the fingers `f_i = λ n_i − γ_i t_i` are (2, −1) and (−2, −1) N at λ = 2 N.
    pub(crate) fn lifted(contacts: &[ForceContact]) -> ForceProblem<'_> {
        ForceProblem {
            weight: Vec2::new(0.0, -2.0),
            ..held(contacts)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn assigner_is_send() {
        fn send<T: Send>() {}
        send::<ForceAssigner>();
    }
}
