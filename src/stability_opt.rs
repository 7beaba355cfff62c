//! The most stable equilibrium forces: maximise `λ_min(W·H(f)·Wᵀ)` over the polytope of
//! admissible contact forces (`[forces] assign = "max_stability"`).
//!
//! # Problem
//! The force variables are `f = [λ_1, γ_1, λ_2, γ_2, …]` (N): per contact i the normal push
//! `λ_i` and the tangential force `γ_i`, as in `equilibrium` (force on the object
//! `c_i = −λ_i n_i + γ_i t_i`, force on the finger `−c_i`, everything in Σb). A
//! [`ForcePolytope`] is `{A f = b, G f ≤ h, lo ≤ f ≤ hi}` with dense rows;
//! [`ForcePolytope::from_contacts`] builds the one of SCENARIO.md: the three equilibrium rows,
//! `grip ≤ λ_i ≤ limit`, the planar cones `|γ_i| ≤ μ_i λ_i` (two rows) at rolling contacts and
//! `γ_i = 0` (`lo = hi = 0`) at sliding ones. The box must be finite (`limit` is required).
//!
//! For an all-rolling grasp H is affine in the forces (Eqs. 44–47 and 58–59 are linear in
//! `f_Lf` for fixed joint stiffness; `tests/max_stability.rs` checks it on shipped scenarios):
//! `H(f) = H0 + Σ_k f_k H_k`. [`AffineStiffness::from_fn`] obtains H0 and H_k from any function
//! that evaluates H at given forces (the wiring passes one that writes the forces into the
//! grasp and runs the analysis). The objective matrix is `B(f) = W H(f) Wᵀ` ([`Weighting`]):
//! `W = D` for `weighted_lambda_min` (D = diag of `[select] scale`), `W = L⁻¹` with `M = L Lᵀ`
//! for `modal_lambda_min` (`super::modal`). `λ_min` of an affine matrix function is concave, so
//! every local optimum is global.
//!
//! # Method, and why
//! A dedicated primal barrier (interior-point) method for this small problem: one 3×3 LMI
//! `B(f) − t I ⪰ 0` and a few dozen linear inequalities in at most 2n − 3 ≤ 13 internal-force
//! coordinates. The equalities are eliminated with an orthonormal null-space basis (so the
//! iterates satisfy equilibrium to rounding), a phase-1 LP (maximise the smallest row margin)
//! decides feasibility and finds an interior start, then the barrier path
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
//! (the LP methods' forces, ascended), without a bound.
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
//! `super::stability_forces` does it per grid point: it builds the contacts'
//! [`ForcePolytope::from_contacts`] (Σb points and normals, origin = Σo's origin, the weight and
//! its point, grip, limit), gets H0 and H_k with [`AffineStiffness::from_fn`] over the analysis,
//! chooses the [`Weighting`], calls [`maximize`] (all rolling) or [`local_ascent`] (sliding) and
//! writes the forces back as finger forces `λ_i n_i − γ_i t_i` ([`finger_force`]). The point
//! evaluator then recomputes H at those forces as for any other method (it equals the affine
//! model's to rounding) and reports its objective as `force_objective` and the bound minus it
//! as `force_gap`.

// Dense small-matrix kernels index several arrays with one counter; iterator chains would hide
// the row/column structure.
#![allow(clippy::needless_range_loop)]

use crate::eigen::min_eigenvalue_fast as sym_min;
use crate::geometry::{cross, perp, Mat3, Vec2, Vec3};
use crate::modal::MassMatrix;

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
    /// The polytope of SCENARIO.md for these contacts: variables `[λ_1, γ_1, …]`, moment balance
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

fn reduce(p: &ForcePolytope, b0: &Mat3, bk: &[Mat3]) -> Setup {
    let n = p.n;
    let valid = p.a.len().is_multiple_of(n.max(1))
        && p.a.len() / n.max(1) == p.b.len()
        && p.g.len() == p.h.len() * n
        && p.lo.len() == n
        && p.hi.len() == n
        && bk.len() == n
        && n > 0;
    if !valid {
        return Setup::Failed;
    }
    let all_finite =
        p.a.iter()
            .chain(&p.b)
            .chain(&p.g)
            .chain(&p.h)
            .chain(&p.lo)
            .chain(&p.hi)
            .all(|v| v.is_finite())
            && b0
                .iter()
                .chain(bk.iter().flat_map(|m| m.iter()))
                .all(|v| v.is_finite());
    if !all_finite {
        return Setup::Failed;
    }
    let fscale =
        p.lo.iter()
            .chain(&p.hi)
            .fold(0.0f64, |m, v| m.max(v.abs()))
            .max(f64::MIN_POSITIVE);
    let f = fscale;
    // Fixed variables and the box check.
    let mut fixed = vec![None; n];
    for k in 0..n {
        let (lo, hi) = (p.lo[k] / f, p.hi[k] / f);
        if lo > hi + INFEASIBILITY_TOL {
            return Setup::Infeasible;
        }
        if hi - lo <= ROW_TOL {
            fixed[k] = Some(0.5 * (p.lo[k] + p.hi[k]));
        }
    }
    // Equality rows (normalised): A's rows, then one per fixed variable.
    let mut eq: Vec<(Vec<f64>, f64)> = Vec::new();
    for (row, &b) in p.a.chunks(n).zip(&p.b) {
        let len = dot(row, row).sqrt();
        if len == 0.0 {
            if (b / f).abs() > INFEASIBILITY_TOL {
                return Setup::Infeasible;
            }
            continue;
        }
        eq.push((row.iter().map(|v| v / len).collect(), b / f / len));
    }
    let a_rows = eq.len();
    for (k, v) in fixed.iter().enumerate() {
        if let Some(v) = v {
            let mut row = vec![0.0; n];
            row[k] = 1.0;
            eq.push((row, v / f));
        }
    }
    // Gram–Schmidt (twice) over the rows: orthonormal q_j and x0 = Σ c_j q_j solving them all.
    let mut q: Vec<Vec<f64>> = Vec::new();
    let mut arank = 0;
    let mut x0 = vec![0.0; n];
    for (idx, (row, rhs)) in eq.iter().enumerate() {
        let mut v = row.clone();
        for _ in 0..2 {
            for qj in &q {
                let c = dot(&v, qj);
                for (vi, qi) in v.iter_mut().zip(qj) {
                    *vi -= c * qi;
                }
            }
        }
        let len = dot(&v, &v).sqrt();
        if len > 1e-9 {
            v.iter_mut().for_each(|x| *x /= len);
            // Fix x0 along the new direction so that this row holds.
            let c = (rhs - dot(row, &x0)) / dot(row, &v);
            for (xi, vi) in x0.iter_mut().zip(&v) {
                *xi += c * vi;
            }
            q.push(v);
            if idx < a_rows {
                arank += 1;
            }
        }
    }
    // Dependent rows must hold at x0.
    for (row, rhs) in &eq {
        if (dot(row, &x0) - rhs).abs() > INFEASIBILITY_TOL {
            return Setup::Infeasible;
        }
    }
    let arows: Vec<f64> = q[..arank].iter().flatten().copied().collect();
    // Null-space basis: complete q with unit vectors, largest residual first.
    let d = n - q.len();
    let mut basis_cols: Vec<Vec<f64>> = Vec::with_capacity(d);
    let mut used = vec![false; n];
    for _ in 0..d {
        let mut best: Option<(f64, usize, Vec<f64>)> = None;
        for k in (0..n).filter(|&k| !used[k]) {
            let mut v = vec![0.0; n];
            v[k] = 1.0;
            for _ in 0..2 {
                for qj in q.iter().chain(&basis_cols) {
                    let c = dot(&v, qj);
                    for (vi, qi) in v.iter_mut().zip(qj) {
                        *vi -= c * qi;
                    }
                }
            }
            let len = dot(&v, &v).sqrt();
            if best.as_ref().is_none_or(|b| len > b.0) {
                best = Some((len, k, v));
            }
        }
        let Some((len, k, mut v)) = best else {
            return Setup::Failed;
        };
        if len < 1e-6 {
            return Setup::Failed;
        }
        used[k] = true;
        v.iter_mut().for_each(|x| *x /= len);
        basis_cols.push(v);
    }
    let mut basis = vec![0.0; n * d];
    for (j, col) in basis_cols.iter().enumerate() {
        for k in 0..n {
            basis[k * d + j] = col[k];
        }
    }
    // Inequality rows in y.
    let mut rows = Vec::new();
    let mut rhs = Vec::new();
    let mut src = Vec::new();
    let mut push = |a: &[f64], h: f64, s: Source| -> bool {
        let alen = dot(a, a).sqrt();
        let mut g = vec![0.0; d];
        for (j, gj) in g.iter_mut().enumerate() {
            *gj = (0..n).map(|k| a[k] * basis[k * d + j]).sum();
        }
        let r = h / f - dot(a, &x0);
        let rho = dot(&g, &g).sqrt();
        if rho <= ROW_TOL * alen.max(1.0) {
            return r >= -INFEASIBILITY_TOL * alen.max(1.0);
        }
        rows.extend(g.iter().map(|v| v / rho));
        rhs.push(r / rho);
        src.push((s, rho));
        true
    };
    for (i, (row, &h)) in p.g.chunks(n).zip(&p.h).enumerate() {
        if !push(row, h, Source::G(i)) {
            return Setup::Infeasible;
        }
    }
    for k in (0..n).filter(|&k| fixed[k].is_none()) {
        let mut e = vec![0.0; n];
        e[k] = 1.0;
        if !push(&e, p.hi[k], Source::Hi(k)) {
            return Setup::Infeasible;
        }
        e[k] = -1.0;
        if !push(&e, -p.lo[k], Source::Lo(k)) {
            return Setup::Infeasible;
        }
    }
    // LMI in y, scaled by β.
    let mut c0 = *b0;
    for k in 0..n {
        c0 += bk[k] * (f * x0[k]);
    }
    let mut cj = vec![Mat3::zeros(); d];
    for (j, c) in cj.iter_mut().enumerate() {
        for k in 0..n {
            *c += bk[k] * (f * basis[k * d + j]);
        }
    }
    let bscale = (c0.amax() + bk.iter().map(|b| f * b.amax()).sum::<f64>()).max(f64::MIN_POSITIVE);
    c0 /= bscale;
    cj.iter_mut().for_each(|c| *c /= bscale);
    Setup::Ok(Box::new(Reduced {
        n,
        d,
        fscale,
        bscale,
        x0,
        basis,
        arows,
        fixed,
        rows,
        rhs,
        src,
        c0,
        cj,
    }))
}

impl Reduced {
    /// The forces (N) at y, with fixed variables exactly at their values.
    fn forces(&self, y: &[f64]) -> Vec<f64> {
        let d = self.d;
        (0..self.n)
            .map(|k| match self.fixed[k] {
                Some(v) => v,
                None => {
                    self.fscale
                        * (self.x0[k] + (0..d).map(|j| self.basis[k * d + j] * y[j]).sum::<f64>())
                }
            })
            .collect()
    }

    fn lmi(&self, y: &[f64]) -> Mat3 {
        let mut c = self.c0;
        for (cj, &v) in self.cj.iter().zip(y) {
            c += cj * v;
        }
        c
    }
}

/// A barrier problem in z ∈ Rᵖ: minimise `τ (linᵀz + ½ quad |z|²) − Σ log(rhs_i − rows_iᵀz)
/// − log det(S0 + Σ z_j S_j)` (the LMI term only when `lmi` is given).
struct Barrier {
    p: usize,
    lin: Vec<f64>,
    quad: f64,
    rows: Vec<f64>,
    rhs: Vec<f64>,
    lmi: Option<(Mat3, Vec<Mat3>)>,
    // Workspace.
    grad: Vec<f64>,
    hess: Vec<f64>,
    step: Vec<f64>,
    slack: Vec<f64>,
    trial: Vec<f64>,
    prods: Vec<Mat3>,
}

/// Newton iterations allowed per centering, and centerings per solve.
const MAX_NEWTON: usize = 60;
const MAX_OUTER: usize = 40;
/// Growth of τ between centerings.
const TAU_GROWTH: f64 = 100.0;
/// The smallest growth of τ that [`advance`] retries with (after 100, 10, 3.2, 1.8).
const MIN_GROWTH: f64 = 1.5;
/// The rounding (relative to the least-norm slack δ) allowed in checking that the least-norm
/// stage's answer reaches its level: evaluating λ_min carries ~1e-15 of the matrix' scale,
/// δ is at least 1e-12 of it.
const LEVEL_ROUNDING: f64 = 1e-3;
/// Squared Newton decrement below which a point counts as centred: on the way, and for the
/// point the certificate is taken from.
const ROUGHLY_CENTRED: f64 = 1e-3;
const CENTRED: f64 = 1e-18;

impl Barrier {
    fn new(
        p: usize,
        lin: Vec<f64>,
        quad: f64,
        rows: Vec<f64>,
        rhs: Vec<f64>,
        lmi: Option<(Mat3, Vec<Mat3>)>,
    ) -> Self {
        let m = rhs.len();
        Self {
            p,
            lin,
            quad,
            rows,
            rhs,
            lmi,
            grad: vec![0.0; p],
            hess: vec![0.0; p * p],
            step: vec![0.0; p],
            slack: vec![0.0; m],
            trial: vec![0.0; p],
            prods: vec![Mat3::zeros(); p],
        }
    }

    /// The barrier parameter ν (rows, plus 3 for the LMI).
    fn nu(&self) -> f64 {
        (self.rhs.len() + if self.lmi.is_some() { 3 } else { 0 }) as f64
    }

    fn lmi_at(&self, z: &[f64]) -> Option<Mat3> {
        self.lmi.as_ref().map(|(s0, sj)| {
            let mut s = *s0;
            for (m, &v) in sj.iter().zip(z) {
                s += m * v;
            }
            s
        })
    }

    /// The barrier function at z, `None` outside the domain.
    fn value(&self, z: &[f64], tau: f64) -> Option<f64> {
        let mut v = tau * (dot(&self.lin, z) + 0.5 * self.quad * dot(z, z));
        for (row, &r) in self.rows.chunks(self.p.max(1)).zip(&self.rhs) {
            let s = r - dot(row, z);
            if s.is_nan() || s <= 0.0 {
                return None;
            }
            v -= s.ln();
        }
        if let Some(s) = self.lmi_at(z) {
            let ch = s.cholesky()?;
            let l = ch.l();
            let ld = 2.0 * (l[(0, 0)].ln() + l[(1, 1)].ln() + l[(2, 2)].ln());
            if !ld.is_finite() {
                return None;
            }
            v -= ld;
        }
        v.is_finite().then_some(v)
    }

    /// One Newton direction at z; returns the squared Newton decrement, `None` on failure.
    fn newton(&mut self, z: &[f64], tau: f64) -> Option<f64> {
        let p = self.p;
        for j in 0..p {
            self.grad[j] = tau * (self.lin[j] + self.quad * z[j]);
        }
        self.hess.fill(0.0);
        for j in 0..p {
            self.hess[j * p + j] = tau * self.quad;
        }
        for (i, (row, &r)) in self.rows.chunks(p.max(1)).zip(&self.rhs).enumerate() {
            let s = r - dot(row, z);
            if s.is_nan() || s <= 0.0 {
                return None;
            }
            self.slack[i] = s;
            let inv = 1.0 / s;
            for a in 0..p {
                let ga = row[a] * inv;
                self.grad[a] += ga;
                for b in 0..=a {
                    self.hess[a * p + b] += ga * row[b] * inv;
                }
            }
        }
        if let Some(s) = self.lmi_at(z) {
            let sinv = s.cholesky()?.inverse();
            let (_, sj) = self.lmi.as_ref()?;
            for (pj, m) in self.prods.iter_mut().zip(sj) {
                *pj = sinv * m;
            }
            for a in 0..p {
                self.grad[a] -= self.prods[a].trace();
                for b in 0..=a {
                    self.hess[a * p + b] += frob(&self.prods[a], &self.prods[b].transpose());
                }
            }
        }
        for a in 0..p {
            for b in 0..a {
                self.hess[b * p + a] = self.hess[a * p + b];
            }
        }
        for j in 0..p {
            self.step[j] = -self.grad[j];
        }
        if !cholesky_solve(&mut self.hess, p, &mut self.step) {
            return None;
        }
        let dec = -dot(&self.grad, &self.step);
        (dec.is_finite() && dec >= 0.0).then_some(dec)
    }

    /// Centres z for this τ by damped Newton. False on failure.
    fn center(&mut self, z: &mut [f64], tau: f64, tol: f64) -> bool {
        let Some(mut f0) = self.value(z, tau) else {
            return false;
        };
        for _ in 0..MAX_NEWTON {
            let Some(dec) = self.newton(z, tau) else {
                return false;
            };
            if dec <= tol {
                return true;
            }
            // Ratio test on the linear rows: stay 1 % inside their boundary.
            let mut alpha: f64 = 1.0;
            for (i, row) in self.rows.chunks(self.p.max(1)).enumerate() {
                let rate = dot(row, &self.step);
                if rate > 0.0 {
                    alpha = alpha.min(0.99 * self.slack[i] / rate);
                }
            }
            let accepted = loop {
                for j in 0..self.p {
                    self.trial[j] = z[j] + alpha * self.step[j];
                }
                if let Some(f1) = self.value(&self.trial, tau) {
                    // Inside the quadratic-convergence region of the self-concordant barrier
                    // (Newton decrement below 1/4) the full step is taken without the descent
                    // test, which rounding in the large barrier values defeats at high τ.
                    if f1 <= f0 - 0.25 * alpha * dec && f1 < f0 {
                        break Some(f1);
                    }
                }
                alpha *= 0.5;
                if alpha < 1e-12 {
                    break None;
                }
            };
            match accepted {
                Some(f1) => {
                    z.copy_from_slice(&self.trial);
                    let small = dec < 1e-9;
                    f0 = f1;
                    if small && alpha == 1.0 {
                        // Quadratic convergence: one more full step leaves it at rounding.
                        if let Some(dec2) = self.newton(z, tau) {
                            for j in 0..self.p {
                                self.trial[j] = z[j] + self.step[j];
                            }
                            if dec2 < 1e-9 && self.value(&self.trial, tau).is_some() {
                                z.copy_from_slice(&self.trial);
                            }
                        }
                        return true;
                    }
                }
                // No descent to rounding: as centred as it gets.
                None => return dec < 1e-6,
            }
        }
        false
    }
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

/// One step along the central path of `bar`: from z, centred at `tau`, to the centre at a larger
/// τ, which is returned. The step multiplies τ by [`TAU_GROWTH`]. Where that centring fails
/// (on a path that turns sharply, the first damped Newton steps after a long step in τ leave
/// the iterate pinned against the LMI's boundary, from where it advances along it by short
/// steps and exhausts [`MAX_NEWTON`]), the step is retried from the centre at `tau` with the
/// square root of the growth, down to [`MIN_GROWTH`]. `None` when even that fails; z is then
/// the centre at `tau` again. `saved` is workspace of z's length.
fn advance(bar: &mut Barrier, z: &mut [f64], tau: f64, saved: &mut [f64]) -> Option<f64> {
    saved.copy_from_slice(z);
    let mut growth = TAU_GROWTH;
    loop {
        let next = tau * growth;
        if bar.center(z, next, ROUGHLY_CENTRED) {
            return Some(next);
        }
        z.copy_from_slice(saved);
        growth = growth.sqrt();
        if growth < MIN_GROWTH {
            return None;
        }
    }
}

/// δ of the least-norm stage.
fn least_norm_slack(v: f64, bscale: f64) -> f64 {
    (LEAST_NORM_SLACK * v.abs().max(1.0)).max(1e-12 * bscale)
}

enum Phase1 {
    Interior(Vec<f64>),
    Infeasible,
    Failed,
}

/// Phase 1: `max s` subject to `g_iᵀ y + s ≤ r_i`, stopped at the first centred point with a
/// positive margin, or once its optimum is bounded below −[`INFEASIBILITY_TOL`] (by twice the
/// barrier gap of the exact centre, for the rough centring).
fn phase1(red: &Reduced) -> Phase1 {
    let d = red.d;
    let m = red.rhs.len();
    if m == 0 {
        return Phase1::Interior(vec![0.0; d]);
    }
    let mut rows = Vec::with_capacity(m * (d + 1));
    for row in red.rows.chunks(d) {
        rows.extend_from_slice(row);
        rows.push(1.0);
    }
    let mut lin = vec![0.0; d + 1];
    lin[d] = -1.0;
    let mut bar = Barrier::new(d + 1, lin, 0.0, rows, red.rhs.clone(), None);
    let mut z = vec![0.0; d + 1];
    z[d] = red.rhs.iter().copied().fold(f64::INFINITY, f64::min) - 1.0;
    let nu = bar.nu();
    let mut tau = 30.0 * nu;
    for _ in 0..MAX_OUTER {
        if !bar.center(&mut z, tau, ROUGHLY_CENTRED) {
            return Phase1::Failed;
        }
        let s = z[d];
        // Twice the exact centre's gap, for the rough centring.
        let gap = 2.0 * nu / tau;
        if s + gap < -INFEASIBILITY_TOL {
            return Phase1::Infeasible;
        }
        if s > 0.0 {
            z.truncate(d);
            return Phase1::Interior(z);
        }
        if gap < 1e-13 {
            return if s < -INFEASIBILITY_TOL {
                Phase1::Infeasible
            } else {
                Phase1::Failed
            };
        }
        tau *= TAU_GROWTH;
    }
    Phase1::Failed
}

/// The least-norm stage: `min |x0 + N y|²` subject to `C(y) − (level/β) I ⪰ 0` and the rows,
/// from the strictly feasible `y`.
fn least_norm(red: &Reduced, y: &[f64], level: f64) -> Option<Vec<f64>> {
    let d = red.d;
    // |x0 + N y|² = |x0|² + 2 (Nᵀx0)ᵀ y + |y|²: lin = Nᵀ x0 (times 2, halved with quad = 2 → 1).
    let mut lin = vec![0.0; d];
    for (j, l) in lin.iter_mut().enumerate() {
        *l = 2.0
            * (0..red.n)
                .map(|k| red.basis[k * d + j] * red.x0[k])
                .sum::<f64>();
    }
    let s0 = red.c0 - Mat3::identity() * (level / red.bscale);
    let mut bar = Barrier::new(
        d,
        lin,
        2.0,
        red.rows.clone(),
        red.rhs.clone(),
        Some((s0, red.cj.clone())),
    );
    let mut z = y.to_vec();
    bar.value(&z, 1.0)?;
    let nu = bar.nu();
    let scale = dot(&red.x0, &red.x0).max(1.0);
    let mut tau = 10.0 * nu;
    let mut ok = false;
    for _ in 0..MAX_OUTER {
        if !bar.center(&mut z, tau, ROUGHLY_CENTRED) {
            break;
        }
        ok = true;
        if nu / tau <= 1e-11 * scale {
            break;
        }
        tau *= TAU_GROWTH;
    }
    ok.then_some(z)
}

/// The certified upper bound (SI units) from the centred phase-2 point z; the polishing steps
/// are skipped once the bound is at most `enough`.
fn certificate(
    p: &ForcePolytope,
    b0: &Mat3,
    bk: &[Mat3],
    red: &Reduced,
    bar: &Barrier,
    z: &[f64],
    enough: f64,
) -> f64 {
    let n = red.n;
    let d = red.d;
    let Some(s) = bar.lmi_at(z) else {
        return f64::NAN;
    };
    let Some(ch) = s.cholesky() else {
        return f64::NAN;
    };
    // Z ∝ S⁻¹, made exactly symmetric, PSD and of unit trace.
    let sinv = ch.inverse();
    let sinv = (sinv + sinv.transpose()) * 0.5;
    let tr = sinv.trace();
    let e = crate::eigen::eigen_sym(&sinv);
    let mut zmat = Mat3::zeros();
    for k in 0..3 {
        let v = e.vector(k);
        zmat += v * v.transpose() * e.values[k].max(0.0);
    }
    let ztr = zmat.trace();
    if ztr.is_nan() || ztr <= 0.0 {
        return f64::NAN;
    }
    zmat /= ztr;
    // Row multipliers in SI units: z_i = β w_i / (ρ_i F), w_i = 1 / (slack_i tr S⁻¹) (the
    // centrality conditions divided by tr S⁻¹, which is τ at the exact centre).
    let mut zg = vec![0.0; p.h.len()];
    let mut zbox = vec![0.0; n];
    for (i, row) in red.rows.chunks(d).enumerate() {
        let slack = red.rhs[i] - dot(row, &z[..d]);
        let w = 1.0 / (slack * tr);
        let (srcs, rho) = red.src[i];
        let zi = (red.bscale * w / (rho * red.fscale)).max(0.0);
        match srcs {
            Source::G(r) => zg[r] = zi,
            Source::Hi(k) => zbox[k] += zi,
            Source::Lo(k) => zbox[k] -= zi,
        }
    }
    let c: Vec<f64> = bk.iter().map(|b| frob(&zmat, b)).collect();
    // q = c − Gᵀ z_G − z_box; p = its projection on the row space of A.
    let mut q = c.clone();
    for (row, &zi) in p.g.chunks(n).zip(&zg) {
        for k in 0..n {
            q[k] -= zi * row[k];
        }
    }
    let mut qb = q.clone();
    for k in 0..n {
        qb[k] -= zbox[k];
    }
    let mut proj = vec![0.0; n];
    for qa in red.arows.chunks(n) {
        let cpl = dot(qa, &qb);
        for k in 0..n {
            proj[k] += cpl * qa[k];
        }
    }
    let f0: Vec<f64> = red.x0.iter().map(|x| x * red.fscale).collect();
    let base = frob(&zmat, b0);
    let mut bound = base + dot(&proj, &f0) + dot(&zg, &p.h);
    for k in 0..n {
        let r = q[k] - proj[k];
        bound += (r * p.lo[k]).max(r * p.hi[k]);
    }
    if bound <= enough {
        return bound;
    }
    // Polished multipliers: the barrier's multipliers of nearly active rows carry the relative
    // error of their tiny slacks, which the box term then pays for. Solving for exact ones on the
    // active rows (least squares, signs clipped) gives a second valid bound; take the smaller.
    let mut cols: Vec<(Vec<f64>, f64, bool)> = Vec::new();
    for (row, &b) in p.a.chunks(n).zip(&p.b) {
        cols.push((row.to_vec(), b, false));
    }
    for (k, v) in red.fixed.iter().enumerate() {
        if let Some(v) = v {
            let mut e = vec![0.0; n];
            e[k] = 1.0;
            cols.push((e, *v, false));
        }
    }
    for (i, row) in red.rows.chunks(d).enumerate() {
        let slack = red.rhs[i] - dot(row, &z[..d]);
        if slack > ACTIVE_SLACK {
            continue;
        }
        let (a, h) = match red.src[i].0 {
            Source::G(r) => (p.g[r * n..(r + 1) * n].to_vec(), p.h[r]),
            Source::Hi(k) => {
                let mut e = vec![0.0; n];
                e[k] = 1.0;
                (e, p.hi[k])
            }
            Source::Lo(k) => {
                let mut e = vec![0.0; n];
                e[k] = -1.0;
                (e, -p.lo[k])
            }
        };
        cols.push((a, h, true));
    }
    if let Some(polished) = polish(p, &cols, &zmat, b0, bk) {
        bound = bound.min(polished);
    }
    if bound <= enough {
        return bound;
    }
    // Polished Z as well: at a maximum where λ_min is multiple, the optimal Z mixes the
    // eigenvectors of the nearly singular part of S, and S⁻¹ gets the mix only to the centring's
    // accuracy. Solve for the mix W (Z = V W Vᵀ, tr W = 1) together with the multipliers, make W
    // PSD, and polish the multipliers for that Z.
    let es = crate::eigen::eigen_sym(&s);
    let k = (1..3)
        .take_while(|&i| es.values[i] <= 1e3 * es.values[0].max(0.0))
        .count()
        + 1;
    let mut params: Vec<(usize, usize)> = Vec::new();
    for a in 0..k {
        for b in a..k {
            params.push((a, b));
        }
    }
    let basis_mat = |a: usize, b: usize| -> Mat3 {
        let (va, vb) = (es.vector(a), es.vector(b));
        if a == b {
            va * va.transpose()
        } else {
            va * vb.transpose() + vb * va.transpose()
        }
    };
    let ncols = params.len() + cols.len();
    let mut sys = nalgebra::DMatrix::zeros(n + 1, ncols);
    for (j, &(a, b)) in params.iter().enumerate() {
        let e = basis_mat(a, b);
        for kk in 0..n {
            sys[(kk, j)] = frob(&e, &bk[kk]);
        }
        sys[(n, j)] = if a == b { 1.0 } else { 0.0 };
    }
    for (j, (a, _, _)) in cols.iter().enumerate() {
        for kk in 0..n {
            sys[(kk, params.len() + j)] = -a[kk];
        }
    }
    let mut rhs = nalgebra::DVector::zeros(n + 1);
    rhs[n] = 1.0;
    if sys.iter().all(|v| v.is_finite()) {
        if let Some(svd) = nalgebra::linalg::SVD::try_new(sys, true, true, f64::EPSILON, 200) {
            if let Ok(sol) = svd.solve(&rhs, 1e-12) {
                let mut w = Mat3::zeros();
                for (j, &(a, b)) in params.iter().enumerate() {
                    w += basis_mat(a, b) * sol[j];
                }
                let ew = crate::eigen::eigen_sym(&((w + w.transpose()) * 0.5));
                let mut zw = Mat3::zeros();
                for i in 0..3 {
                    let v = ew.vector(i);
                    zw += v * v.transpose() * ew.values[i].max(0.0);
                }
                let tr = zw.trace();
                if tr > 0.0 && tr.is_finite() {
                    zw /= tr;
                    if let Some(polished) = polish(p, &cols, &zw, b0, bk) {
                        bound = bound.min(polished);
                    }
                }
            }
        }
    }
    bound
}

/// The bound `⟨Z, B0⟩ + max_f ⟨Z, Σ f_k B_k⟩` over the polytope, bounded through multipliers
/// solved by least squares on the given rows (`(a, rhs, inequality)`; inequality multipliers
/// clipped to ≥ 0) and the box for the residual. Valid for any PSD Z of unit trace.
fn polish(
    p: &ForcePolytope,
    cols: &[(Vec<f64>, f64, bool)],
    zmat: &Mat3,
    b0: &Mat3,
    bk: &[Mat3],
) -> Option<f64> {
    let n = p.n;
    let c: Vec<f64> = bk.iter().map(|b| frob(zmat, b)).collect();
    if cols.is_empty() || !c.iter().all(|v| v.is_finite()) {
        return None;
    }
    // At a degenerate vertex (more active rows than free directions) the least-squares
    // multipliers may take wrong signs although valid ones exist: drop the most negative
    // inequality row and solve again; every attempt gives a valid bound, the smallest is kept.
    let mut keep: Vec<usize> = (0..cols.len()).collect();
    let mut best: Option<f64> = None;
    for _ in 0..=cols.len() {
        if keep.is_empty() {
            break;
        }
        let mat = nalgebra::DMatrix::from_fn(n, keep.len(), |r, j| cols[keep[j]].0[r]);
        let svd = nalgebra::linalg::SVD::try_new(mat, true, true, f64::EPSILON, 200)?;
        let mult = svd
            .solve(&nalgebra::DVector::from_column_slice(&c), 1e-12)
            .ok()?;
        let mut resid = c.clone();
        let mut bound = frob(zmat, b0);
        let mut worst: Option<(f64, usize)> = None;
        for (j, &col) in keep.iter().enumerate() {
            let (a, h, sign) = &cols[col];
            let raw = mult[j];
            if !raw.is_finite() {
                return best;
            }
            if *sign && raw < 0.0 && worst.is_none_or(|w| raw < w.0) {
                worst = Some((raw, j));
            }
            let mu = if *sign { raw.max(0.0) } else { raw };
            bound += mu * h;
            for k in 0..n {
                resid[k] -= mu * a[k];
            }
        }
        for k in 0..n {
            bound += (resid[k] * p.lo[k]).max(resid[k] * p.hi[k]);
        }
        if bound.is_finite() {
            best = Some(best.map_or(bound, |b: f64| b.min(bound)));
        }
        match worst {
            Some((_, j)) => {
                keep.remove(j);
            }
            None => break,
        }
    }
    best
}

/// Scaled slack below which a row counts as active for the polished certificate.
const ACTIVE_SLACK: f64 = 1e-6;

/// The result of [`local_ascent`].
#[derive(Clone, Debug, PartialEq)]
pub struct Ascent {
    /// The best forces found (N).
    pub forces: Vec<f64>,
    /// The objective there.
    pub value: f64,
    /// Evaluations of the grasp used.
    pub evaluations: usize,
}

/// What [`local_ascent`] learns from one evaluation of the grasp at forces f.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Probe {
    /// The objective's matrix `B(f) = W H(f) Wᵀ`, wherever H exists (also at forces off
    /// equilibrium: the affine models are built from such evaluations).
    pub matrix: Mat3,
    /// The objective `λ_min(B(f))` as reported, where the forces count (admissible forces at
    /// which the grasp is `ok`, a sliding finger's `U_αα > 0` above all); `None` elsewhere.
    pub value: Option<f64>,
}

/// Initial trust-region radius of [`local_ascent`], relative to the force scale F (the largest
/// bound of a variable).
const ASCENT_RADIUS: f64 = 0.1;
/// Radius below which the ascent stops (relative to F).
const ASCENT_MIN_RADIUS: f64 = 1e-9;
/// Central-difference step of the affine models (relative to F).
const ASCENT_STEP: f64 = 1e-6;
/// Predicted gain (relative to the value) below which the ascent has converged.
const ASCENT_PREDICTED: f64 = 1e-12;
/// Halvings of a rejected step that the ascent tries along it.
const ASCENT_HALVINGS: usize = 6;
/// The eigenvalue cap of the ascent's models, in units of the model's largest change over its
/// box.
const ASCENT_CAP: f64 = 1e3;

/// Local ascent of `λ_min(B(f))` inside the polytope, for grasps whose H is not affine in the
/// forces (sliding contacts, fingers of more than two joints).
///
/// `probe(f)` evaluates the grasp at forces `f = [λ_1, γ_1, …]` ([`Probe`]; `None` where H does
/// not exist). From the admissible `start` (with a value) it runs a trust-region method on
/// affine models. At the current forces x, B is linearised by central differences (step 1e-6
/// of the force scale F) in every variable that is not fixed; the model's λ_min, a concave
/// function, is maximised over the polytope shifted to x and cut to the box `|f − x|∞ ≤ r` by the
/// barrier method of [`maximize`] (phase 1 and 2, to a gap of 1e-12 of the model's scale, without
/// certificate or least-norm choice), and its answer replaces x where the true objective rises.
/// The model is written in B(x)'s eigenbasis with the eigenvalues that lie more than 1e3 times the
/// model's largest change over the box above λ_min capped there: they cannot become the minimum
/// in the box, the cap moves the model's λ_min by at most 1e-3 of its change, and it scales the
/// subproblem to λ_min rather than to λ_max (which is 1e3–1e4 times larger in typical grasps, and
/// would otherwise limit the solve to ~1e-8 relative). The radius doubles after a step that
/// gains at least ¾ of the predicted gain, halves after one below ¼; a step that loses is
/// halved along its direction up to six times on the true objective (its points are admissible),
/// and where that fails too the radius shrinks fourfold. The ascent stops where the model
/// predicts no gain above 1e-12 (relative) on a box small enough for the cap to resolve that,
/// where r falls below 1e-9 F, or after `max_evaluations`.
///
/// Why this and not a derivative-free simplex (the method before): the optimum of such grasps
/// often lies on the polytope's boundary (the cones of the rolling contacts, the grip) or where
/// λ_min is double, and a simplex that ranks outside points worst creeps towards a boundary
/// optimum and stops short of it, or, from an LP method's vertex whose neighbourhood is a thin
/// wedge, does not move at all (up to 8.7 % short on `max_stability_sliding_below` swept over the
/// height of the centre of gravity and the friction coefficient). Each
/// model solve lands on the boundary or the eigenvalue crossing as the global solver does; at a
/// smooth interior optimum the steps converge linearly, about fivefold per solve.
///
/// The start must be admissible to 1e-9 of F (the tolerance of the crate's force checks), as the
/// other methods' forces are; every trial point is admissible to the start's violation or 1e-12
/// F. The result is never worse than the start; `None` when `start` is not admissible or has no
/// value.
pub fn local_ascent(
    polytope: &ForcePolytope,
    start: &[f64],
    max_evaluations: usize,
    mut probe: impl FnMut(&[f64]) -> Option<Probe>,
) -> Option<Ascent> {
    let n = polytope.n;
    if start.len() != n || polytope.lo.len() != n || polytope.hi.len() != n {
        return None;
    }
    let fscale = polytope
        .lo
        .iter()
        .chain(&polytope.hi)
        .fold(0.0f64, |m, v| m.max(v.abs()));
    if !(fscale.is_finite() && fscale > 0.0 && start.iter().all(|v| v.is_finite())) {
        return None;
    }
    let start_violation = polytope.violation(start);
    if start_violation > 1e-9 * fscale.max(1.0) {
        return None;
    }
    let tol = start_violation.max(1e-12 * fscale);
    let first = probe(start)?;
    let mut value = first.value.filter(|v| v.is_finite())?;
    let mut evaluations = 1;
    let mut x = start.to_vec();
    let mut bx = first.matrix;
    let free: Vec<usize> = (0..n)
        .filter(|&k| polytope.hi[k] - polytope.lo[k] > ROW_TOL * fscale)
        .collect();
    let step = ASCENT_STEP * fscale;
    let mut radius = ASCENT_RADIUS * fscale;
    // The model at x: B(x)'s eigenvalues and, rotated into its eigenbasis, ∂B/∂f_k.
    let mut model: Option<(Vec3, Vec<Mat3>)> = None;
    let mut sub = polytope.clone();
    let mut probe_at = x.clone();
    while !free.is_empty() && radius >= ASCENT_MIN_RADIUS * fscale {
        if model.is_none() {
            if evaluations + 2 * free.len() > max_evaluations {
                break;
            }
            let e = crate::eigen::eigen_sym(&bx);
            let v = Mat3::from_columns(&[e.vector(0), e.vector(1), e.vector(2)]);
            let mut bk = vec![Mat3::zeros(); n];
            for &k in &free {
                probe_at.copy_from_slice(&x);
                probe_at[k] = x[k] + step;
                let up = probe(&probe_at);
                probe_at[k] = x[k] - step;
                let down = probe(&probe_at);
                evaluations += 2;
                let (Some(up), Some(down)) = (up, down) else {
                    return Some(Ascent {
                        forces: x,
                        value,
                        evaluations,
                    });
                };
                let d = v.transpose() * ((up.matrix - down.matrix) / (2.0 * step)) * v;
                bk[k] = (d + d.transpose()) * 0.5;
            }
            model = Some((e.values, bk));
        }
        let Some((lambda, bk)) = model.as_ref() else {
            break;
        };
        if evaluations >= max_evaluations {
            break;
        }
        // The step u = f − x on the polytope shifted to x (a row that x violates within the
        // tolerance counts as met there) and cut to the box |u|∞ ≤ r.
        for (i, row) in polytope.a.chunks(n).enumerate() {
            sub.b[i] = polytope.b[i] - dot(row, &x);
        }
        for (i, row) in polytope.g.chunks(n).enumerate() {
            sub.h[i] = (polytope.h[i] - dot(row, &x)).max(0.0);
        }
        for k in 0..n {
            let (lo, hi) = (polytope.lo[k] - x[k], polytope.hi[k] - x[k]);
            if free.contains(&k) {
                sub.lo[k] = lo.min(0.0).max(-radius);
                sub.hi[k] = hi.max(0.0).min(radius);
            } else {
                sub.lo[k] = 0.0;
                sub.hi[k] = 0.0;
            }
        }
        // In B(x)'s eigenbasis, eigenvalues more than K times the model's largest change over
        // the box above λ_min cannot become the minimum there: capping them at that level
        // changes the model's λ_min by at most 1/K of its change, and scales the subproblem to
        // what matters in the box (so its barrier resolves λ_min, not λ_max).
        let change: f64 = radius * bk.iter().map(|m| m.norm()).sum::<f64>();
        let cap = lambda[0] + ASCENT_CAP * change;
        let b0 = Mat3::from_diagonal(&Vec3::new(
            lambda[0],
            lambda[1].min(cap),
            lambda[2].min(cap),
        ));
        let Some((u, predicted_value)) = model_optimum(&sub, &b0, bk) else {
            radius *= 0.25;
            continue;
        };
        let predicted = predicted_value - lambda[0];
        if predicted <= ASCENT_PREDICTED * value.abs().max(1e-300) {
            // No gain the model resolves. Its solve resolves ~1e-12 of its scale, which the cap
            // brings down to a few |λ_min| only on a small enough box: shrink to that box once
            // before concluding.
            let total: f64 = bk.iter().map(|m| m.norm()).sum();
            let resolving = 10.0 * lambda[0].abs() / (ASCENT_CAP * total);
            // (A NaN, from a zero derivative, ends the ascent too.)
            if resolving.is_nan() || resolving >= 0.5 * radius {
                break;
            }
            radius = resolving;
            continue;
        }
        for k in 0..n {
            probe_at[k] = if free.contains(&k) { x[k] + u[k] } else { x[k] };
        }
        if polytope.violation(&probe_at) > tol {
            radius *= 0.25;
            continue;
        }
        evaluations += 1;
        let trial = probe(&probe_at);
        let gain = trial
            .and_then(|t| t.value.filter(|v| v.is_finite()).map(|v| (v - value, t)))
            .filter(|(g, _)| *g > 0.0);
        match gain {
            Some((g, t)) => {
                let moved = u.iter().fold(0.0f64, |a, q| a.max(q.abs()));
                x.copy_from_slice(&probe_at);
                value = t.value.unwrap_or(value);
                bx = t.matrix;
                model = None;
                let ratio = g / predicted;
                if ratio >= 0.75 && moved >= 0.5 * radius {
                    radius = (2.0 * radius).min(fscale);
                } else if ratio < 0.25 {
                    radius *= 0.5;
                }
            }
            None => {
                // The model overshoots along u: the true objective along the segment, halving
                // the step (points between x and x + u are admissible as both ends are).
                let moved = u.iter().fold(0.0f64, |a, q| a.max(q.abs()));
                let mut alpha = 0.5;
                let mut found = None;
                for _ in 0..ASCENT_HALVINGS {
                    if evaluations >= max_evaluations {
                        break;
                    }
                    for k in 0..n {
                        probe_at[k] = if free.contains(&k) {
                            x[k] + alpha * u[k]
                        } else {
                            x[k]
                        };
                    }
                    evaluations += 1;
                    let better = probe(&probe_at).and_then(|t| {
                        t.value
                            .filter(|v| v.is_finite() && *v > value)
                            .map(|v| (v, t))
                    });
                    if better.is_some() {
                        found = better;
                        break;
                    }
                    alpha *= 0.5;
                }
                match found {
                    Some((v, t)) => {
                        x.copy_from_slice(&probe_at);
                        value = v;
                        bx = t.matrix;
                        model = None;
                        radius = (2.0 * alpha * moved).min(radius);
                    }
                    None => radius *= 0.25,
                }
            }
        }
    }
    Some(Ascent {
        forces: x,
        value,
        evaluations,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cholesky_solve_small() {
        let mut a = vec![4.0, 2.0, 0.4, 2.0, 3.0, 0.5, 0.4, 0.5, 2.0];
        let a0 = a.clone();
        let mut b = vec![1.0, -2.0, 0.5];
        let b0 = b.clone();
        assert!(cholesky_solve(&mut a, 3, &mut b));
        for i in 0..3 {
            let r: f64 = (0..3).map(|k| a0[i * 3 + k] * b[k]).sum();
            assert!((r - b0[i]).abs() < 1e-14);
        }
        let mut bad = vec![1.0, 2.0, 2.0, 1.0];
        assert!(!cholesky_solve(&mut bad, 2, &mut [1.0, 1.0]));
    }

    #[test]
    fn a_box_alone_is_solved_with_its_bound() {
        // max λ_min(diag(f0, f1, 1)) over 0 ≤ f ≤ 2: optimum 1 with f ≥ 1; least norm f = (1, 1).
        let p = ForcePolytope {
            n: 2,
            a: vec![],
            b: vec![],
            g: vec![],
            h: vec![],
            lo: vec![0.0, 0.0],
            hi: vec![2.0, 2.0],
        };
        let b0 = Mat3::from_diagonal(&Vec3::new(0.0, 0.0, 1.0));
        let bk = [
            Mat3::from_diagonal(&Vec3::new(1.0, 0.0, 0.0)),
            Mat3::from_diagonal(&Vec3::new(0.0, 1.0, 0.0)),
        ];
        let r = maximize(&p, &b0, &bk);
        assert_eq!(r.status, OptStatus::Optimal, "{r:?}");
        assert!((r.value - 1.0).abs() < 1e-8, "{r:?}");
        assert!(
            r.bound >= r.value - 1e-15 && r.bound - r.value < 1e-8,
            "{r:?}"
        );
        assert!((r.forces[0] - 1.0).abs() < 1e-6 && (r.forces[1] - 1.0).abs() < 1e-6);
    }
}
