//! The most stable equilibrium forces: maximise `λ_min(W·H(f)·Wᵀ)` over the polytope of
//! admissible contact forces (`[forces] assign = "max_stability"`).
//!
//! # Problem
//! The force variables are `f = [λ_1, γ_1, λ_2, γ_2, …]` (N): per contact i the normal push
//! `λ_i` and the tangential force `γ_i`, as in `equilibrium` (force on the object
//! `c_i = −λ_i n_i + γ_i t_i`, force on the finger `−c_i`, everything in Σb). A
//! [`ForcePolytope`] is `{A f = b, G f ≤ h, lo ≤ f ≤ hi}` with dense rows;
//! [`ForcePolytope::from_contacts`] builds the one of `docs/scenario.md#the-most-stable-forces-max_stability`: the three equilibrium rows,
//! `grip ≤ λ_i ≤ limit`, the planar cones `|γ_i| ≤ μ_i λ_i` (two rows) at rolling contacts and
//! `γ_i = 0` (`lo = hi = 0`) at sliding ones. The box must be finite (`limit` is required).
//!
//! For an all-rolling grasp H is affine in the forces (Eqs. 44–47 and 58–59 are linear in
//! `f_Lf` for fixed joint stiffness; `tests/max_stability.rs` checks it on shipped scenarios):
//! `H(f) = H0 + Σ_k f_k H_k`. [`AffineStiffness::from_fn`] obtains H0 and H_k from any function
//! that evaluates H at given forces (the wiring passes one that writes the forces into the
//! grasp and runs the analysis). The objective matrix is `B(f) = W H(f) Wᵀ` ([`Weighting`]):
//! `W = D` for `weighted_lambda_min` (D = diag of `[select] scale`), `W = L⁻¹` with `M = L Lᵀ`
//! for `modal_lambda_min` (`crate::analysis::modal`). `λ_min` of an affine matrix function is concave, so
//! every local optimum is global.
//!
//! # Method, and why
//! A dedicated primal barrier (interior-point) method for this small problem: one 3×3 LMI
//! `B(f) − t I ⪰ 0` and a few dozen linear inequalities in at most 2n − 3 ≤ 13 internal-force
//! coordinates. The equalities are eliminated with an orthonormal null-space basis (so the
//! iterates satisfy equilibrium to rounding), fixed variables (a clamp's set push) with them, and
//! rows that then bound a single variable are folded into its bounds (`fold_bounds`: a clamp's
//! cone is its tangential force's box, one row per bound); a phase-1 LP (maximise the smallest
//! row margin) decides feasibility and finds an interior start, then the barrier path
//! `min −τ t − log det(B − tI) − Σ log(slack)` is followed with damped Newton steps up to a
//! duality gap of about 1e-10 of the data's scale. τ grows a hundredfold between centrings; on a
//! path that turns sharply (the optimal forces far from the previous centre's, as at a few points
//! in a thousand of a three-finger cam study) the first damped steps after such a long step leave
//! the iterate pinned against the LMI's boundary, from where it advances along the boundary by
//! short steps only and would exhaust its Newton budget; that step is then retried from the
//! previous centre with the square root of the growth (10, 3.2, 1.8), which keeps the iterate in
//! Newton's region (`advance`). The exact centring at the final τ ends where rounding in the
//! barrier's value (~1e-16 of τ·t) hides further descent; where that happens with a decrement
//! above 1e-6 (about a third of the points of the cam study), the centre before stays the source
//! of the best point and of the certificate, and where its bound is too loose for the gap's
//! tolerance the point reached, at least as centred as the rough centre it started from, gives a
//! second one (the smaller bound is kept). Clarabel's PSD cone would need its `sdp` feature with
//! BLAS/LAPACK from system packages (the default build must stay a plain `cargo build`), and a
//! cutting-plane method on Clarabel LPs needs dozens of LP solves of ~50 µs each; the hand-written
//! method needs neither. Measured (`--profile quick`, CPU time on the shared 2-core machine under
//! a load of ~6): 75–90 µs per solve for three rolling contacts with gravity, 30–45 µs for two,
//! against the budget of 200 µs (about 100 Newton steps over the three barrier solves).
//!
//! **Certificate.** For any `Z ⪰ 0` with `tr Z = 1`, `λ_min(B(f)) ≤ ⟨Z, B(f)⟩`, a linear function
//! of f whose maximum over the polytope is bounded by LP duality. The barrier's central point
//! supplies `Z ∝ (B − tI)⁻¹` and row multipliers `∝ 1/slack`; the bound is evaluated in SI
//! units as `⟨Z, B0⟩ + pᵀf_0 + zᵀh + Σ_k max(r_k lo_k, r_k hi_k)` with the multipliers `z ≥ 0`,
//! `p` the part of the residual in the row space of A, and the leftover r absorbed by the box.
//! It is an upper bound whatever the quality of the multipliers, so `bound − value` is a
//! certified gap (up to rounding in evaluating it). Where the barrier's multipliers leave it
//! loose (tiny slacks of active rows, a multiple λ_min at the optimum, a degenerate vertex),
//! it is polished: multipliers by least squares on the active rows (dropping wrong-signed
//! ones), and Z re-mixed over the eigenvectors of the nearly singular part of `B − tI`; each
//! candidate is again a valid bound and the smallest is kept.
//!
//! **Least-norm optimum.** Optimal forces need not be unique. With `δ = 1e-9·max(1, |bound|)`
//! (at least 1e-12 of the data's scale) a second barrier solve minimises `Σ f_k²` subject to
//! `λ_min(B(f)) ≥ bound − δ` on the polytope; it starts at the optimum found, stays strictly
//! feasible, and its answer is the reported one (its LMI is active there, so the check that it
//! reaches its level allows the rounding of evaluating λ_min, 1e-3·δ: without that allowance a
//! coin flip of rounding replaced the least-norm forces by the optimum found, 2e-4 apart in the
//! squeeze of `max_stability_ex1_jaw`). So the reported value is within `δ` (plus the
//! rounding of evaluating λ_min) of the bound, `force_gap = bound − value ≤ 1e-6·max(1, |value|)`,
//! and the forces are the least-norm ones within that gap. The whole computation depends only on
//! the problem's numbers (no warm start across problems), so results are the same for any
//! thread count or shard. λ_min is evaluated by `eigen::min_eigenvalue_fast` (closed form, Jacobi near a
//! double root), which agrees with `analysis::weighted_lambda_min` to ~1e-14 of the matrix's
//! scale; the wiring reports the value recomputed from the analysis' H.
//!
//! **Outcomes are data.** [`OptStatus::Infeasible`] when phase 1 certifies (by its barrier
//! duality gap) that no point satisfies the rows to 1e-9 of the force scale;
//! [`OptStatus::SolverFailed`] when the polytope has no interior (a feasible set of lower
//! dimension that the equalities do not express, as where the weight needs exactly the friction
//! that `limit` allows), when Newton's method fails even on the shortest step in τ, or when the
//! gap is not certified to the required tolerance. The wiring then answers with the local path
//! (the LP methods' forces, ascended) and certifies that answer where it can: [`bound_at`]
//! bounds the optimum from an admissible point alone (`vᵀ B(f) v` for the eigenvector v of
//! λ_min, bounded over the polytope by multipliers on the rows active there), which meets the
//! value where the admissible forces are a single point (the weight needing both friction cones
//! fully at `limit`), and at any maximum where λ_min is simple.
//!
//! **Sliding contacts.** H is not affine there (U_αα enters non-linearly), so [`local_ascent`]
//! climbs from a feasible start by a trust-region method whose steps are [`maximize`] on an
//! affine model of H at the current forces (central differences), cut to a box around them:
//! each step lands on the polytope's boundary or where λ_min is double exactly, as the global
//! solver does, and the value reached is the local maximum to ~1e-9 (relative) or better. The
//! evaluations it is given (a [`Probe`]: the objective's matrix wherever H exists, its value
//! where the forces count, so not where a sliding finger's `U_αα ≤ 0`) come from the caller.
//! It never returns worse than its start; the optimum is local (say so in `analyze`). Start it
//! from the best of `min_norm`, `min_max`, `max_margin`.
//!
//! # Wiring
//! `crate::forces::stability_forces` does it per grid point: it builds the contacts'
//! [`ForcePolytope::from_contacts`] (Σb points and normals, origin = Σo's origin, the weight and
//! its point, grip, limit), gets H0 and H_k with [`AffineStiffness::from_fn`] over the analysis,
//! chooses the [`Weighting`], calls [`maximize`] (all rolling) or [`local_ascent`] (sliding) and
//! writes the forces back as finger forces `λ_i n_i − γ_i t_i` ([`finger_force`]). The point
//! evaluator then recomputes H at those forces as for any other method (it equals the affine
//! model's to rounding) and reports its objective as `force_objective` and the bound minus it
//! as `force_gap`.

// Where things are: the polytope, the affine H and the driver ([`maximize`]) here; the
// null-space reduction and the folding of single-variable rows in `reduce.rs`; the barrier
// Newton with phase 1 and the least-norm stage in `barrier.rs`; the dual certificate in
// `certificate.rs`; the local ascent of sliding grasps in `ascent.rs`.

// Dense small-matrix kernels index several arrays with one counter; iterator chains would hide
// the row/column structure.
#![allow(clippy::needless_range_loop)]

mod ascent;
mod barrier;
mod certificate;
mod reduce;

use crate::analysis::modal::MassMatrix;
use crate::math::eigen::min_eigenvalue_fast as sym_min;
use crate::math::geometry::{cross, perp, Mat3, Vec2, Vec3};
pub use ascent::{local_ascent, Ascent, Probe};
use barrier::*;
pub use certificate::bound_at;
use certificate::*;
use reduce::*;

/// Relative slack of the least-norm stage: the reported value is within
/// `LEAST_NORM_SLACK·max(1, |bound|)` of the certified bound.
pub const LEAST_NORM_SLACK: f64 = 1e-9;

/// Largest certified gap accepted as optimal, relative to `max(1, |value|)`.
pub const GAP_TOL: f64 = 1e-6;

/// Phase-1 infeasibility threshold: the least worst row violation, in units of the force scale.
pub const INFEASIBILITY_TOL: f64 = 1e-9;

/// A linear map from forces to stiffness matrices: `H(f) = H0 + Σ_k f_k H_k`.
#[derive(Clone, Debug, PartialEq)]
pub struct AffineStiffness {
    /// The constant part (e.g. the gravity term and the force-independent stiffness).
    pub h0: Mat3,
    /// One matrix per force variable.
    pub hk: Vec<Mat3>,
}

impl AffineStiffness {
    /// Builds the model from `n` + 1 evaluations of `h` (H at the given force variables): H0 at
    /// `f = 0`, `H_k = (H(step·e_k) − H0) / step`. `step` should be of the order of the forces
    /// (N); an exactly affine H gives the same model for any step, up to rounding. `None` when
    /// `h` does.
    pub fn from_fn(n: usize, step: f64, mut h: impl FnMut(&[f64]) -> Option<Mat3>) -> Option<Self> {
        let mut f = vec![0.0; n];
        let h0 = h(&f)?;
        let mut hk = Vec::with_capacity(n);
        for k in 0..n {
            f[k] = step;
            let hs = h(&f)?;
            f[k] = 0.0;
            hk.push((hs - h0) / step);
        }
        Some(Self { h0, hk })
    }

    /// `H0 + Σ_k f_k H_k`.
    pub fn at(&self, f: &[f64]) -> Mat3 {
        let mut h = self.h0;
        for (hk, &fk) in self.hk.iter().zip(f) {
            h += hk * fk;
        }
        h
    }

    /// The objective's model `B(f) = W H(f) Wᵀ`: `(W H0 Wᵀ, [W H_k Wᵀ])`.
    pub fn weighted(&self, w: &Weighting) -> (Mat3, Vec<Mat3>) {
        (
            w.apply(&self.h0),
            self.hk.iter().map(|h| w.apply(h)).collect(),
        )
    }
}

/// Which `λ_min` is maximised.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Weighting {
    /// `λ_min(D H D)`, D = diag(scale): `weighted_lambda_min` (units of `[select] scale`).
    Scale(Vec3),
    /// `λ_min(L⁻¹ H L⁻ᵀ)`, `M = L Lᵀ`: `modal_lambda_min` (1/s²).
    Modal(MassMatrix),
}

impl Weighting {
    /// `W H Wᵀ`.
    pub fn apply(&self, h: &Mat3) -> Mat3 {
        match self {
            Weighting::Scale(s) => {
                let d = Mat3::from_diagonal(s);
                d * h * d
            }
            Weighting::Modal(m) => m.reduce(h),
        }
    }

    /// The objective `λ_min(W H Wᵀ)`.
    pub fn objective(&self, h: &Mat3) -> f64 {
        sym_min(&self.apply(h))
    }
}

/// One contact of a force polytope, in Σb.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PolytopeContact {
    /// Contact point (m).
    pub point: Vec2,
    /// The object's outward unit normal.
    pub normal: Vec2,
    /// `Some(μ)` rolling with Coulomb coefficient μ ≥ 0; `None` sliding (γ = 0).
    pub friction: Option<f64>,
}

/// The admissible forces `{A f = b, G f ≤ h, lo ≤ f ≤ hi}` (dense, row-major).
#[derive(Clone, Debug, PartialEq)]
pub struct ForcePolytope {
    /// Number of variables.
    pub n: usize,
    /// Equality rows, `a.len() = rows·n`.
    pub a: Vec<f64>,
    /// Right-hand sides of the equalities.
    pub b: Vec<f64>,
    /// Inequality rows, `g.len() = rows·n`.
    pub g: Vec<f64>,
    /// Right-hand sides of the inequalities.
    pub h: Vec<f64>,
    /// Finite lower bounds, one per variable.
    pub lo: Vec<f64>,
    /// Finite upper bounds, one per variable (`lo == hi` fixes a variable).
    pub hi: Vec<f64>,
}

/// The force on finger i from its variables: `λ_i n_i − γ_i t_i`, `t_i = Rot(π/2) n_i` (Σb, N).
pub fn finger_force(normal: Vec2, lambda: f64, gamma: f64) -> Vec2 {
    normal * lambda - perp(normal) * gamma
}

impl ForcePolytope {
    /// The polytope of `docs/scenario.md#the-most-stable-forces-max_stability` for these contacts: variables `[λ_1, γ_1, …]`, moment balance
    /// about `origin` (Σo's origin in Σb), the weight `weight = m g` (N) acting at `com` (Σb),
    /// `grip ≤ λ_i ≤ limit`, `|γ_i| ≤ μ_i λ_i` at rolling contacts, `γ_i = 0` at sliding ones.
    pub fn from_contacts(
        contacts: &[PolytopeContact],
        origin: Vec2,
        com: Vec2,
        weight: Vec2,
        grip: f64,
        limit: f64,
    ) -> Self {
        Self::with_bounds(contacts, origin, com, weight, |_| (grip, limit))
    }

    /// [`ForcePolytope::from_contacts`] with each contact's own bounds: `bounds(i)` is
    /// `(grip_i, limit_i)`, so that `grip_i ≤ λ_i ≤ limit_i` (a set force where they are equal).
    pub fn with_bounds(
        contacts: &[PolytopeContact],
        origin: Vec2,
        com: Vec2,
        weight: Vec2,
        bounds: impl Fn(usize) -> (f64, f64),
    ) -> Self {
        let n = 2 * contacts.len();
        let mut a = vec![0.0; 3 * n];
        let (mut g, mut h) = (Vec::new(), Vec::new());
        let (mut lo, mut hi) = (vec![0.0; n], vec![0.0; n]);
        for (i, c) in contacts.iter().enumerate() {
            let t = perp(c.normal);
            let r = c.point - origin;
            let (l, y) = (2 * i, 2 * i + 1);
            // c_i = −λ n + γ t: force x, force y, moment about the origin.
            a[l] = -c.normal.x;
            a[y] = t.x;
            a[n + l] = -c.normal.y;
            a[n + y] = t.y;
            a[2 * n + l] = -cross(r, c.normal);
            a[2 * n + y] = cross(r, t);
            let (grip, limit) = bounds(i);
            lo[l] = grip;
            hi[l] = limit;
            match c.friction {
                Some(mu) if mu > 0.0 => {
                    lo[y] = -mu * limit;
                    hi[y] = mu * limit;
                    for sign in [1.0, -1.0] {
                        let mut row = vec![0.0; n];
                        row[y] = sign;
                        row[l] = -mu;
                        g.extend_from_slice(&row);
                        h.push(0.0);
                    }
                }
                _ => {}
            }
        }
        let b = vec![-weight.x, -weight.y, -cross(com - origin, weight)];
        Self {
            n,
            a,
            b,
            g,
            h,
            lo,
            hi,
        }
    }

    /// The largest violation of any row by `f` (N, or N·m for the moment row): equalities by
    /// `|A f − b|`, inequalities and bounds by their positive part.
    pub fn violation(&self, f: &[f64]) -> f64 {
        let n = self.n;
        let mut v: f64 = 0.0;
        for (row, &b) in self.a.chunks(n).zip(&self.b) {
            v = v.max((dot(row, f) - b).abs());
        }
        for (row, &h) in self.g.chunks(n).zip(&self.h) {
            v = v.max(dot(row, f) - h);
        }
        for k in 0..n {
            v = v.max(self.lo[k] - f[k]).max(f[k] - self.hi[k]);
        }
        v
    }
}

/// The result class of [`maximize`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OptStatus {
    /// Optimal: `gap ≤ 1e-6·max(1, |value|)`.
    Optimal,
    /// No admissible forces.
    Infeasible,
    /// No certified answer (no interior, Newton failure, or a gap above the tolerance); the
    /// forces, if finite, are admissible but not certified optimal.
    SolverFailed,
}

/// The answer of [`maximize`].
#[derive(Clone, Debug, PartialEq)]
pub struct MaxStability {
    /// The result class.
    pub status: OptStatus,
    /// `λ_min(B(f))` at the returned forces; NaN when infeasible or failed without forces.
    pub value: f64,
    /// A certified upper bound on the optimum; NaN where none is certified.
    pub bound: f64,
    /// The forces `[λ_1, γ_1, …]` (N); NaN when infeasible or failed without forces.
    pub forces: Vec<f64>,
}

impl MaxStability {
    /// `bound − value` (the objective's units): `force_gap`; `None` where no bound is certified.
    pub fn gap(&self) -> Option<f64> {
        let g = self.bound - self.value;
        g.is_finite().then_some(g)
    }

    fn failed(status: OptStatus, n: usize) -> Self {
        Self {
            status,
            value: f64::NAN,
            bound: f64::NAN,
            forces: vec![f64::NAN; n],
        }
    }
}

#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

#[inline]
fn frob(a: &Mat3, b: &Mat3) -> f64 {
    a.component_mul(b).sum()
}

/// `λ_min(B0 + Σ f_k B_k)`.
fn objective_at(b0: &Mat3, bk: &[Mat3], f: &[f64]) -> f64 {
    let mut m = *b0;
    for (b, &x) in bk.iter().zip(f) {
        m += b * x;
    }
    sym_min(&m)
}

/// In-place Cholesky solve of the dense SPD system `a x = rhs` (`a` is p×p row-major, destroyed;
/// the solution overwrites `rhs`). False when `a` is not numerically positive definite.
fn cholesky_solve(a: &mut [f64], p: usize, rhs: &mut [f64]) -> bool {
    for j in 0..p {
        let mut d = a[j * p + j];
        for k in 0..j {
            d -= a[j * p + k] * a[j * p + k];
        }
        if d.is_nan() || d <= 0.0 || !d.is_finite() {
            return false;
        }
        let d = d.sqrt();
        a[j * p + j] = d;
        for i in j + 1..p {
            let mut s = a[i * p + j];
            for k in 0..j {
                s -= a[i * p + k] * a[j * p + k];
            }
            a[i * p + j] = s / d;
        }
    }
    for i in 0..p {
        let mut s = rhs[i];
        for k in 0..i {
            s -= a[i * p + k] * rhs[k];
        }
        rhs[i] = s / a[i * p + i];
    }
    for i in (0..p).rev() {
        let mut s = rhs[i];
        for k in i + 1..p {
            s -= a[k * p + i] * rhs[k];
        }
        rhs[i] = s / a[i * p + i];
    }
    true
}

/// Where a reduced inequality row came from.
#[derive(Clone, Copy, Debug)]
enum Source {
    /// Row i of G.
    G(usize),
    /// `f_k ≥ lo_k`.
    Lo(usize),
    /// `f_k ≤ hi_k`.
    Hi(usize),
}

/// The problem in internal-force coordinates y: `x = f / F = x0 + N y` (N orthonormal), rows
/// `g_iᵀ y ≤ r_i` with `|g_i| = 1`, LMI matrix `C(y) = C0 + Σ y_j C_j = B(f) / β`.
struct Reduced {
    n: usize,
    d: usize,
    /// Force scale F (N).
    fscale: f64,
    /// Objective scale β.
    bscale: f64,
    x0: Vec<f64>,
    /// N, row-major n×d.
    basis: Vec<f64>,
    /// Orthonormal basis of the row space of A (only A's rows), row-major, `arank` rows of n.
    arows: Vec<f64>,
    fixed: Vec<Option<f64>>,
    /// The bounds of the variables (N), `p.lo` and `p.hi` tightened by the rows of G that bound
    /// a single free variable (folded into them, see [`fold_bounds`]); they are the box rows and
    /// the box of the certificate.
    lo: Vec<f64>,
    hi: Vec<f64>,
    rows: Vec<f64>,
    rhs: Vec<f64>,
    /// Per row: source and `ρ = |Nᵀ a|` (the row's length before normalisation).
    src: Vec<(Source, f64)>,
    c0: Mat3,
    cj: Vec<Mat3>,
}

enum Setup {
    Ok(Box<Reduced>),
    Infeasible,
    Failed,
}

/// Row tolerance of the reduction (scaled units).
const ROW_TOL: f64 = 1e-12;

/// The variables' bounds after [`fold_bounds`].
struct Folded {
    /// The value (N) of each fixed variable (`hi − lo ≤ ROW_TOL` of the force scale).
    fixed: Vec<Option<f64>>,
    /// The bounds (N), tightened by the folded rows.
    lo: Vec<f64>,
    hi: Vec<f64>,
    /// Per row of G: folded into the bounds (and so left out of the barrier's rows).
    folded: Vec<bool>,
}

/// Maximises `λ_min(B0 + Σ_k f_k B_k)` over the polytope (`b0`, `bk` from
/// [`AffineStiffness::weighted`]). See the module documentation for the method, the certificate
/// and the least-norm choice. Never panics; a malformed problem (wrong lengths, non-finite
/// numbers) is [`OptStatus::SolverFailed`].
pub fn maximize(polytope: &ForcePolytope, b0: &Mat3, bk: &[Mat3]) -> MaxStability {
    let n = polytope.n;
    let red = match reduce(polytope, b0, bk) {
        Setup::Ok(r) => r,
        Setup::Infeasible => return MaxStability::failed(OptStatus::Infeasible, n),
        Setup::Failed => return MaxStability::failed(OptStatus::SolverFailed, n),
    };
    let d = red.d;
    if d == 0 {
        // A single point: feasible (every row was checked as a constant row) and optimal.
        let forces = red.forces(&[]);
        let value = objective_at(b0, bk, &forces);
        return MaxStability {
            status: OptStatus::Optimal,
            value,
            bound: value,
            forces,
        };
    }
    // Phase 1: maximise the smallest margin s over (y, s).
    let y = match phase1(&red) {
        Phase1::Interior(y) => y,
        Phase1::Infeasible => return MaxStability::failed(OptStatus::Infeasible, n),
        Phase1::Failed => return MaxStability::failed(OptStatus::SolverFailed, n),
    };
    // Phase 2 up to a barrier gap of a quarter of the least-norm slack.
    let bscale = red.bscale;
    let Some(path) = phase2(&red, b0, bk, y, |v| 0.25 * least_norm_slack(v, bscale)) else {
        return MaxStability::failed(OptStatus::SolverFailed, n);
    };
    let PathEnd {
        bar,
        best: zbest,
        centred: zc,
        second,
    } = path;
    let ystar = &zbest[..d];
    let f_star = red.forces(ystar);
    let v_star = objective_at(b0, bk, &f_star);
    // A bound within a quarter of the least-norm slack of the best value needs no polishing.
    let enough = v_star + 0.25 * least_norm_slack(v_star, red.bscale);
    let mut bound = certificate(polytope, b0, bk, &red, &bar, &zc, enough);
    if let Some(z2) = &second {
        // Where the exact centring stopped short and the centre before leaves the bound too
        // loose for the gap's tolerance (9e-5 relative at a point of the cam study, where the
        // final point's is tight), the final point's certificate too. Each is an upper bound:
        // the smaller is kept.
        if bound.is_nan() || bound - v_star > 0.5 * GAP_TOL * v_star.abs().max(1.0) {
            let b2 = certificate(polytope, b0, bk, &red, &bar, z2, enough);
            if b2 < bound || bound.is_nan() {
                bound = b2;
            }
        }
    }
    // Least-norm stage: min |f|² s.t. λ_min(B(f)) ≥ τ_ln on the polytope.
    let delta = least_norm_slack(bound, red.bscale);
    let level = if bound.is_finite() {
        (bound - delta).min(v_star - 0.5 * delta)
    } else {
        v_star - 0.5 * delta
    };
    // The least-norm point lies on the level to rounding (its LMI is active there): the check,
    // which only rejects a least-norm stage that went wrong, allows that rounding.
    let y_ln = least_norm(&red, ystar, level).filter(|y| {
        let f = red.forces(y);
        objective_at(b0, bk, &f) >= level - LEVEL_ROUNDING * delta
    });
    let y_out = y_ln.as_deref().unwrap_or(ystar);
    let forces = red.forces(y_out);
    let value = objective_at(b0, bk, &forces);
    let gap_ok = bound.is_finite() && bound - value <= GAP_TOL * value.abs().max(1.0);
    MaxStability {
        status: if gap_ok {
            OptStatus::Optimal
        } else {
            OptStatus::SolverFailed
        },
        value,
        bound: if bound.is_finite() { bound } else { f64::NAN },
        forces,
    }
}

/// The end of [`phase2`]: its barrier, the best point seen, the last centred point (the
/// certificate's source) and, where the exact centring at the final τ stopped short, the point
/// it reached (a second source).
struct PathEnd {
    bar: Barrier,
    best: Vec<f64>,
    centred: Vec<f64>,
    second: Option<Vec<f64>>,
}

/// Phase 2: `max t` subject to `C(y) − t I ⪰ 0` and the rows, `z = (y, t)`, from the interior
/// point y of phase 1, along the central path until the barrier's gap `ν/τ·β` is at most
/// `target(v)` (v the objective at the centre, SI units). `None` when even the first centring
/// fails.
fn phase2(
    red: &Reduced,
    b0: &Mat3,
    bk: &[Mat3],
    y: Vec<f64>,
    target: impl Fn(f64) -> f64,
) -> Option<PathEnd> {
    let d = red.d;
    let m = red.rhs.len();
    let mut rows2 = Vec::with_capacity(m * (d + 1));
    for row in red.rows.chunks(d) {
        rows2.extend_from_slice(row);
        rows2.push(0.0);
    }
    let mut sj = red.cj.clone();
    sj.push(-Mat3::identity());
    let mut lin = vec![0.0; d + 1];
    lin[d] = -1.0;
    let mut bar = Barrier::new(d + 1, lin, 0.0, rows2, red.rhs.clone(), Some((red.c0, sj)));
    let mut z = y;
    z.push(sym_min(&red.lmi(&z)) - 1.0);
    let nu = bar.nu();
    // The first τ puts the barrier's gap at a tenth of the scaled objective's range.
    let mut tau = 10.0 * nu;
    if !bar.center(&mut z, tau, ROUGHLY_CENTRED) {
        return None;
    }
    let mut best: Option<(f64, Vec<f64>)> = None;
    let mut centred: Option<Vec<f64>> = None;
    let mut second: Option<Vec<f64>> = None;
    let mut saved = vec![0.0; d + 1];
    for _ in 0..MAX_OUTER {
        // z is centred at τ.
        let f = red.forces(&z[..d]);
        let v = objective_at(b0, bk, &f);
        let last = nu / tau * red.bscale <= target(v);
        if !last || bar.center(&mut z, tau, CENTRED) {
            let f = red.forces(&z[..d]);
            let v = objective_at(b0, bk, &f);
            if best.as_ref().is_none_or(|b| v > b.0) {
                best = Some((v, z.clone()));
            }
            centred = Some(z.clone());
        } else {
            // Stopped short of the exact centre, where rounding in the barrier's value hides
            // further descent. The best point and the certificate's source stay those of the
            // centres before; but only descent steps left the rough centre at this τ (whose
            // barrier gap already meets the target), so z is at least as centred: a second
            // source of the certificate where the first leaves it loose.
            second = Some(z.clone());
        }
        if last {
            break;
        }
        match advance(&mut bar, &mut z, tau, &mut saved) {
            Some(next) => tau = next,
            None => break,
        }
    }
    Some(PathEnd {
        bar,
        best: best?.1,
        centred: centred?,
        second,
    })
}

/// The maximiser of the model `λ_min(B0 + Σ f_k B_k)` over the polytope to a barrier gap of
/// [`MODEL_GAP`] of the model's scale β, without certificate or least-norm choice (the steps of
/// [`local_ascent`]): its forces and model value, `None` where the polytope has no interior or
/// the path fails.
fn model_optimum(polytope: &ForcePolytope, b0: &Mat3, bk: &[Mat3]) -> Option<(Vec<f64>, f64)> {
    let Setup::Ok(red) = reduce(polytope, b0, bk) else {
        return None;
    };
    let forces = if red.d == 0 {
        red.forces(&[])
    } else {
        let Phase1::Interior(y) = phase1(&red) else {
            return None;
        };
        let gap = 0.25 * MODEL_GAP * red.bscale;
        let path = phase2(&red, b0, bk, y, |_| gap)?;
        red.forces(&path.best[..red.d])
    };
    let value = objective_at(b0, bk, &forces);
    value.is_finite().then_some((forces, value))
}

/// Barrier gap of [`model_optimum`], relative to the model's scale.
const MODEL_GAP: f64 = 1e-12;

#[cfg(test)]
mod tests;
