//! The general stiffness route for fingers of any number n ≥ 2 of joints, through the
//! constrained Hessian (`docs/scenario.md#fingers-of-more-than-two-joints`); the child
//! `general` of module `stiffness`, whose [`finger_stiffness`](super::finger_stiffness) takes
//! it for n > 2.
//!
//! **Model.** Finger i has the spring energy `E = ½ (q − q̄)ᵀ S (q − q̄)` with the rest
//! position `q̄ = q0 − q_c`, `q_c = S⁻¹ τ`, `τ = J_Lfᵀ f` (Eqs. 4, 46; f the force by the object
//! on the finger, Σb). Written in the deviations `d = q − q0` it is `τᵀ d + ½ dᵀ S d` plus a
//! constant. The contact constraints `c = 0` (2 equations) are those of the paper:
//! * rolling (Eqs. 11, 15, 38–39): `α_o = (Σ_{revolute j} d_j − ζ)/(κo + κf)`, `α_f = −α_o`,
//!   and the contact points match, `c = p_Cf(q, α_f) − p_Co(ε, α_o)`; unknowns `x = d`;
//! * sliding (Eq. 18): the tip-circle centre stays on the object's offset curve at a free
//!   contact location α, `c = p_kf(q) − (p_Co(ε, α) + r_f ^bR_Co(ε, α) u1)`; unknowns
//!   `x = (d, α)`.
//!
//! With the Lagrangian `L = E − λᵀ c` (λ = f for rolling; for sliding the solution of
//! `J_kfᵀ λ = τ`, in least squares for n > 2, which is f when f is normal), the
//! implicit-function theorem on `∇_{x,λ} L = 0` gives `H_i = L_εε − Bᵀ K⁻¹ B` with the KKT matrix
//! `K = [[L_xx, −c_xᵀ], [−c_x, 0]]` and `B = [L_xε; −c_ε]`, and `G_i = L_ε = −c_εᵀ λ`
//! (envelope theorem). ε = [x, y, ζ] is the object displacement in the initial object frame
//! (Eq. 10); G in N and N·m, H in N/m, N and N·m/rad.
//!
//! **Exact second derivatives** in closed form, in two parts that the chain rule joins
//! exactly: the chain `p_X(q0 + d)` (X = Σlf rolling, Σkf sliding; its Jacobian's classical
//! columns and `∂J_b/∂q_a = Ω J_b` for a revolute joint a ≤ b, 0 for a prismatic one) and the
//! contact geometry `g(φ, ζ)` (φ = the last link's turn `Σ_rev d_j` when rolling, α when
//! sliding; from the arc offsets of Eq. 13), so that `c = p_X(q) + g` (rolling) or
//! `c = p_kf(q) − g − R_o [x, y]` (sliding). Unit tests check both against forward-mode
//! automatic differentiation with hyper-dual numbers (`num_dual::HyperDual64`) of the chain
//! and of the contact geometry written for any scalar. The translation x, y enters c additively
//! through the constant `R_o`, so its first derivatives are those columns and its second
//! derivatives vanish; no finite difference is used anywhere here.
//!
//! **Checks** (the order of `docs/scenario.md#statuses`): `singular` (σ_min/σ_max of the 2×n
//! Jacobian J_Lf rolling, J_kf sliding, below 1e-12), `invalid_curvature`, `finger_unstable`
//! (the reduced Hessian `Zᵀ L_xx Z` on the constraints' tangent space, Z a null-space basis of
//! c_x, not positive definite; `internal_dof` = n − 2 rolling, n − 1 sliding), then
//! `force_not_normal` (sliding) or `outside_friction_cone` (rolling) with the tolerances of
//! module `stiffness`. The reduced Hessian fails when its smallest eigenvalue is
//! ≤ [`INTERNAL_TOL`] times the size of its two parts (`Zᵀ S Z`, `Zᵀ λᵀc_xx Z`); for n = 2
//! sliding this is the `U_αα` rule of the closed form up to how that size is measured (the two
//! can disagree only within 1e-12 of neutral). H is null for `singular`, `invalid_curvature`,
//! `force_not_normal` and where the KKT system is singular (LU fails, or H is not finite, as
//! the closed form's `U_αα = 0`); it is reported for `finger_unstable`. `internal_stable` is
//! `None` when `singular` or `invalid_curvature` stopped the checks. `u_alpha_alpha` (sliding)
//! is `∂²E/∂α²` with α prescribed and the self-motion relaxed: the same implicit-function
//! formula with α as the parameter and (d, λ) as the unknowns (for n = 2 the paper's U_αα,
//! Eq. 23).
//!
//! **For the wiring:** [`finger_stiffness_general`] takes the same [`FingerInput`] and fills
//! the same [`FingerStiffness`] as the one entry point, for any n ≥ 2 (public so that its
//! agreement with the closed forms at n = 2 can be shown: `tests/stiffness_general.rs`, to
//! 1e-12). Cost: about 1.2 µs per 3R finger (quick profile) with a reused [`Scratch`] (no
//! allocation per finger). The KKT systems are solved by Gaussian elimination with partial
//! pivoting, written out here because it runs in place on the reused buffers.

use super::{wrench_map, FingerInput, FingerStiffness, FORCE_TOL, SINGULAR_RATIO};
use crate::chain::{condition_ratio, lq_solve, JointType};
use crate::contact::ContactMode;
use crate::geometry::{Mat3, Pose, Vec2, Vec3};
use crate::status::Status;
use nalgebra::{DMatrix, DVector, Matrix2, Matrix2xX};

/// The reduced Hessian counts as not positive definite below this fraction of the size of
/// its terms (as `U_AA_TOL` of the closed form).
pub const INTERNAL_TOL: f64 = 1e-12;

/// The derivatives of the contact part: value, gradient in (φ, ζ) and the λ-weighted Hessian
/// `[λ·g_φφ, λ·g_φζ, λ·g_ζζ]`.
struct ContactDerivatives {
    g_phi: Vec2,
    g_zeta: Vec2,
    l_pp: f64,
    l_pz: f64,
    l_zz: f64,
}

/// [`ContactDerivatives`] of [`contact_part`] at φ = ζ = 0 in closed form, from the arc
/// offset `a(t) = (Rot(κt) − I) u1/κ` with `a(0) = 0`, `a'(0) = e2`, `a''(0) = −κ e1` (Eq. 13)
/// and `d Rot(t) v/dt = Ω Rot(t) v`. Rolling, with `s = 1/(κo + κf)`, `α = s (φ − ζ)`:
/// the finger part `R_lf Rot(φ) a_f(−α)` and the object part `p_o + R_o Rot(ζ) w(α)`,
/// `w = p_lo + R_lo a_o(α)`. Sliding (φ = α): `p_o + R_o Rot(ζ) w(α)` with
/// `w = p_lo + R_lo (a_o(α) + r_f (cos κo α, sin κo α))`. Exact; the hyper-dual evaluation
/// of [`contact_part`] gives the same to rounding (unit test below).
fn contact_derivatives(input: &FingerInput<'_>, lambda: Vec2) -> ContactDerivatives {
    let c = input.contact();
    let obj = input.object();
    let lo = contact_in_object(input);
    let ro = obj.x_axis();
    let rlo = lo.x_axis();
    let e1 = Vec2::new(1.0, 0.0);
    let e2 = Vec2::new(0.0, 1.0);
    let rot = |a: Vec2, v: Vec2| Vec2::new(v.x * a.x - v.y * a.y, v.x * a.y + v.y * a.x);
    let omega = |v: Vec2| Vec2::new(-v.y, v.x);
    // First and second derivatives of g in (φ, ζ): [g_φ, g_ζ], [g_φφ, g_φζ, g_ζζ].
    let (g1, g2) = match input.finger().contact.mode {
        ContactMode::Rolling => {
            let s = 1.0 / (c.kappa_o + c.kappa_f);
            let rlf = c.finger_frame().x_axis();
            let w = lo.p;
            let w_p = rot(rlo, e2) * s;
            let w_z = -w_p;
            let w_pp = rot(rlo, e1) * (-c.kappa_o * s * s);
            let w_pz = -w_pp;
            let w_zz = w_pp;
            let f_p = rot(rlf, e2) * (-s);
            let f_z = -f_p;
            let f_pp = rot(rlf, e1) * (2.0 * s - c.kappa_f * s * s);
            let f_pz = rot(rlf, e1) * (-s + c.kappa_f * s * s);
            let f_zz = rot(rlf, e1) * (-c.kappa_f * s * s);
            let o_p = rot(ro, w_p);
            let o_z = rot(ro, omega(w) + w_z);
            let o_pp = rot(ro, w_pp);
            let o_pz = rot(ro, omega(w_p) + w_pz);
            let o_zz = rot(ro, -w + omega(w_z) * 2.0 + w_zz);
            (
                [f_p - o_p, f_z - o_z],
                [f_pp - o_pp, f_pz - o_pz, f_zz - o_zz],
            )
        }
        ContactMode::Sliding => {
            let r_f = 1.0 / c.kappa_f;
            let grow = 1.0 + r_f * c.kappa_o;
            let w = lo.p + rot(rlo, e1 * r_f);
            let w_a = rot(rlo, e2 * grow);
            let w_aa = rot(rlo, e1 * (-c.kappa_o * grow));
            (
                [rot(ro, w_a), rot(ro, omega(w))],
                [rot(ro, w_aa), rot(ro, omega(w_a)), rot(ro, -w)],
            )
        }
    };
    ContactDerivatives {
        g_phi: g1[0],
        g_zeta: g1[1],
        l_pp: lambda.dot(&g2[0]),
        l_pz: lambda.dot(&g2[1]),
        l_zz: lambda.dot(&g2[2]),
    }
}

/// The object's contact frame Σlo in Σo (origin the contact point, x axis the object's
/// outward normal).
#[inline]
fn contact_in_object(input: &FingerInput<'_>) -> Pose {
    let c = &input.finger().contact;
    Pose::oriented(c.point, c.normal)
}

/// The chain part `Λ = Σ_k λ_k ∂²p_X,k/∂q²` (n×n) for a point X fixed to the last link with
/// Jacobian `j = J_X` (classical columns), in closed form: for a ≤ b, `∂J_b/∂q_a = Ω J_b`
/// when joint a is revolute (it turns everything after it, J_b included; for a = b too) and
/// 0 when it is prismatic (a translation leaves the columns after it unchanged), so
/// `Λ_ab = Λ_ba = λᵀ Ω J_b` for a ≤ b with a revolute, else 0 (Eqs. 25, 47 with n joints:
/// the two-joint `S_X` of the closed forms). Exact, no trigonometry; the hyper-dual
/// evaluation of the chain gives the same to rounding (unit test below). Into `lam`.
fn chain_hessian_into(
    kinds: &[JointType],
    j: &Matrix2xX<f64>,
    lambda: Vec2,
    lam: &mut DMatrix<f64>,
) {
    let n = kinds.len();
    let lo = Vec2::new(lambda.y, -lambda.x); // λᵀ Ω = (Ωᵀ λ)ᵀ
    zero_dm(lam, n, n);
    for a in 0..n {
        if kinds[a] != JointType::Revolute {
            continue;
        }
        for b in a..n {
            let v = lo.x * j[(0, b)] + lo.y * j[(1, b)];
            lam[(a, b)] = v;
            lam[(b, a)] = v;
        }
    }
}

/// Sets `m` to the zero r×c matrix, reusing its buffer when the shape is the same.
#[inline]
fn zero_dm(m: &mut DMatrix<f64>, r: usize, c: usize) {
    if m.nrows() == r && m.ncols() == c {
        m.fill(0.0);
    } else {
        *m = DMatrix::zeros(r, c);
    }
}

/// Sets `m` to the zero 2×c matrix, reusing its buffer when the shape is the same.
#[inline]
fn zero_2x(m: &mut Matrix2xX<f64>, c: usize) {
    if m.ncols() == c {
        m.fill(0.0);
    } else {
        *m = Matrix2xX::zeros(c);
    }
}

/// A null-space basis Z (m×(m−2)) of a full-rank 2×m matrix C into `z`: the two columns with
/// the largest |det| are the dependent ones, so every entry of `−C_B⁻¹ C_N` is at most 1 in
/// magnitude (maximal-volume pivoting) and Z is well conditioned.
fn null_space(c: &Matrix2xX<f64>, z: &mut DMatrix<f64>) {
    let m = c.ncols();
    let (mut pa, mut pb, mut best) = (0, 1, -1.0);
    for a in 0..m {
        for b in a + 1..m {
            let det = (c[(0, a)] * c[(1, b)] - c[(0, b)] * c[(1, a)]).abs();
            if det > best {
                (pa, pb, best) = (a, b, det);
            }
        }
    }
    let cb = Matrix2::new(c[(0, pa)], c[(0, pb)], c[(1, pa)], c[(1, pb)]);
    let cb_inv = cb.try_inverse().unwrap_or_else(Matrix2::zeros);
    zero_dm(z, m, m - 2);
    let mut k = 0;
    for col in 0..m {
        if col == pa || col == pb {
            continue;
        }
        let y = -(cb_inv * Vec2::new(c[(0, col)], c[(1, col)]));
        z[(pa, k)] = y.x;
        z[(pb, k)] = y.y;
        z[(col, k)] = 1.0;
        k += 1;
    }
}

/// The smallest eigenvalue of a small symmetric matrix (closed form up to 2×2).
fn min_eigen(m: &DMatrix<f64>) -> f64 {
    match m.nrows() {
        0 => f64::INFINITY,
        1 => m[(0, 0)],
        2 => {
            let (a, b, d) = (m[(0, 0)], m[(0, 1)], m[(1, 1)]);
            let mean = 0.5 * (a + d);
            let half = 0.5 * (a - d);
            // The smaller root of λ² − (a + d) λ + (ad − b²), without cancellation.
            let r = half.hypot(b);
            if mean > 0.0 {
                // λ_min = mean − r = (ad − b²)/(mean + r).
                (a * d - b * b) / (mean + r)
            } else {
                mean - r
            }
        }
        _ => m
            .clone()
            .symmetric_eigenvalues()
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min),
    }
}

/// Fills `k` with the KKT matrix `[[A, −Cᵀ], [−C, 0]]` of the leading m×m block of `a` and
/// the first m columns of `c`.
fn kkt_into(a: &DMatrix<f64>, c: &Matrix2xX<f64>, m: usize, k: &mut DMatrix<f64>) {
    zero_dm(k, m + 2, m + 2);
    for r in 0..m {
        for s in 0..m {
            k[(r, s)] = a[(r, s)];
        }
    }
    for r in 0..2 {
        for j in 0..m {
            k[(j, m + r)] = -c[(r, j)];
            k[(m + r, j)] = -c[(r, j)];
        }
    }
}

/// Solves `K Y = B` in place (Gaussian elimination with partial pivoting; `K` is destroyed,
/// `B` becomes Y). `false` when a pivot is zero or not finite: K is singular. Works on the
/// column-major storage directly (entry (r, s) of an n-row matrix at `r + s·n`).
fn solve_in_place(k: &mut DMatrix<f64>, b: &mut DMatrix<f64>) -> bool {
    let n = k.nrows();
    let rhs = b.ncols();
    if k.ncols() != n || b.nrows() != n {
        return false;
    }
    let kd = k.as_mut_slice();
    let bd = b.as_mut_slice();
    for col in 0..n {
        let column = &kd[col * n..(col + 1) * n];
        let mut p = col;
        for r in col + 1..n {
            if column[r].abs() > column[p].abs() {
                p = r;
            }
        }
        let pivot = column[p];
        if pivot == 0.0 || !pivot.is_finite() {
            return false;
        }
        if p != col {
            for s in 0..n {
                kd.swap(p + s * n, col + s * n);
            }
            for s in 0..rhs {
                bd.swap(p + s * n, col + s * n);
            }
        }
        for r in col + 1..n {
            let factor = kd[r + col * n] / pivot;
            if factor == 0.0 {
                continue;
            }
            for s in col + 1..n {
                kd[r + s * n] -= factor * kd[col + s * n];
            }
            for s in 0..rhs {
                bd[r + s * n] -= factor * bd[col + s * n];
            }
        }
    }
    for col in (0..n).rev() {
        let pivot = kd[col + col * n];
        for s in 0..rhs {
            let mut v = bd[col + s * n];
            for r in col + 1..n {
                v -= kd[col + r * n] * bd[r + s * n];
            }
            bd[col + s * n] = v / pivot;
        }
    }
    true
}

/// Reusable buffers of [`finger_stiffness_general`]: with one kept per thread (the analysis
/// keeps one), evaluating fingers allocates nothing once each joint count and contact mode
/// met has its set of buffers (but where the reduced Hessian is larger than 2×2, rolling
/// n ≥ 5 or sliding n ≥ 4, whose eigenvalues nalgebra computes).
#[derive(Clone, Debug, Default)]
pub struct Scratch {
    /// One set per (joint count, sliding).
    sets: Vec<(usize, bool, Buffers)>,
}

impl Scratch {
    /// The buffers for fingers of `n` joints in the given mode.
    fn buffers(&mut self, n: usize, sliding: bool) -> &mut Buffers {
        let at = match self.sets.iter().position(|s| s.0 == n && s.1 == sliding) {
            Some(at) => at,
            None => {
                self.sets.push((n, sliding, Buffers::default()));
                self.sets.len() - 1
            }
        };
        &mut self.sets[at].2
    }
}

/// The buffers of one joint count and mode.
#[derive(Clone, Debug, Default)]
struct Buffers {
    j_lf: Matrix2xX<f64>,
    j_kf: Matrix2xX<f64>,
    chol: Option<nalgebra::linalg::Cholesky<f64, nalgebra::Dyn>>,
    chol_of: Option<DMatrix<f64>>,
    q_c: DVector<f64>,
    lam: DMatrix<f64>,
    cx: Matrix2xX<f64>,
    lcxx: DMatrix<f64>,
    a: DMatrix<f64>,
    z: DMatrix<f64>,
    red: DMatrix<f64>,
    k: DMatrix<f64>,
    b: DMatrix<f64>,
    b_eps: DMatrix<f64>,
    k_alpha: DMatrix<f64>,
    b_alpha: DMatrix<f64>,
}

/// Buffers carry no result: any two are equal (so that a result holding them compares by its
/// values).
impl PartialEq for Scratch {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

/// The general-route wrench, stiffness and checks of one finger of any n ≥ 2 joints into `out`
/// (every field is set; its vectors are reused) with the buffers of `ws`.
pub fn finger_stiffness_general(
    input: &FingerInput<'_>,
    ws: &mut Scratch,
    out: &mut FingerStiffness,
) {
    let finger = input.finger();
    let kin = input.kinematics();
    let n = kin.len();
    let c = input.contact();
    let f = finger.force;
    let sliding = finger.contact.mode == ContactMode::Sliding;
    let p_c = c.p;
    let normal = c.n;
    let tangent = Vec2::new(-normal.y, normal.x);
    let p_kf = c.p_kf();
    let object = input.object();
    let ws = ws.buffers(n, sliding);

    kin.jacobian_into(p_c, &mut ws.j_lf);
    let j_lf = &ws.j_lf;
    out.tau.clear();
    out.tau
        .extend((0..n).map(|j| j_lf[(0, j)] * f.x + j_lf[(1, j)] * f.y));
    // q_c = S⁻¹ τ by Cholesky, the factor kept while S stays the same (as in a sweep that
    // does not sweep the stiffness).
    if ws.q_c.len() != n {
        ws.q_c = DVector::zeros(n);
    }
    ws.q_c.iter_mut().zip(&out.tau).for_each(|(q, t)| *q = *t);
    let stiffness = input.stiffness();
    if ws.chol_of.as_ref() != Some(stiffness) {
        // Refactor into the old factor's buffer when it has the shape.
        let mut m = ws
            .chol
            .take()
            .map(|c| c.unpack())
            .filter(|m| m.shape() == stiffness.shape())
            .unwrap_or_else(|| stiffness.clone());
        m.copy_from(stiffness);
        match &mut ws.chol_of {
            Some(o) if o.shape() == stiffness.shape() => o.copy_from(stiffness),
            o => *o = Some(stiffness.clone()),
        }
        ws.chol = m.cholesky();
    }
    match &ws.chol {
        Some(ch) => ch.solve_mut(&mut ws.q_c),
        // Not positive definite (a joint stiffness by design can be indefinite; a given one is
        // checked to be SPD): by LU, with its own buffers.
        None => {
            if !stiffness.clone().lu().solve_mut(&mut ws.q_c) {
                ws.q_c.fill(f64::NAN);
            }
        }
    }
    out.q_c.clear();
    out.q_c.extend(ws.q_c.iter().copied());
    out.q_rest.clear();
    out.q_rest
        .extend(kin.q.iter().zip(&out.q_c).map(|(q, c)| q - c));
    out.status = Status::Ok;
    out.g = wrench_map(&object, p_c - object.p) * f;
    out.h = None;
    out.u_alpha = None;
    out.u_alpha_alpha = None;
    out.internal_dof = if sliding { n - 1 } else { n - 2 };
    out.internal_stable = None;
    out.reduced_min = None;

    // The constrained point X and the multipliers.
    let j_x = if sliding {
        kin.jacobian_into(p_kf, &mut ws.j_kf);
        &ws.j_kf
    } else {
        &ws.j_lf
    };
    if condition_ratio(j_x) < SINGULAR_RATIO {
        out.status = Status::Singular;
        return;
    }
    if c.kappa_o + c.kappa_f <= 0.0 {
        out.status = Status::InvalidCurvature;
        return;
    }
    let lambda = if !sliding {
        f
    } else if n == 2 {
        // J_kfᵀ λ = τ: λ = J_kf⁻ᵀ τ, as Eq. (24).
        let j2 = Matrix2::new(j_x[(0, 0)], j_x[(0, 1)], j_x[(1, 0)], j_x[(1, 1)]);
        j2.try_inverse().map_or(Vec2::repeat(f64::NAN), |inv| {
            inv.transpose() * Vec2::new(out.tau[0], out.tau[1])
        })
    } else {
        // Least squares of J_kfᵀ λ = τ: λ = (J Jᵀ)⁻¹ J τ through J = L Q, λ = L⁻ᵀ Q τ.
        lq_solve(j_x, &out.tau).unwrap_or(Vec2::repeat(f64::NAN))
    };
    chain_hessian_into(&kin.kinds, j_x, lambda, &mut ws.lam);
    let lam_chain = &ws.lam;
    let cd = contact_derivatives(input, lambda);
    let rx = object.x_axis(); // R_o e1
    let ry = Vec2::new(-rx.y, rx.x); // R_o e2

    // Assemble c_x (2×m), λᵀc_xx (m×m), λᵀc_xε (only its ζ column is non-zero), c_ε (2×3),
    // λᵀc_εε (ζζ only).
    let m = if sliding { n + 1 } else { n };
    let rev = |j: usize| {
        if kin.kinds[j] == JointType::Revolute {
            1.0
        } else {
            0.0
        }
    };
    zero_2x(&mut ws.cx, m);
    zero_dm(&mut ws.lcxx, m, m);
    let cx = &mut ws.cx;
    let lcxx = &mut ws.lcxx;
    let mut lcxe_z = [0.0; 16];
    let mut lcxe_zeta = |j: usize, v: f64| {
        if let Some(e) = lcxe_z.get_mut(j) {
            *e = v;
        }
    };
    let c_eps;
    let lc_zz;
    if sliding {
        for j in 0..n {
            cx[(0, j)] = j_x[(0, j)];
            cx[(1, j)] = j_x[(1, j)];
            for k in 0..n {
                lcxx[(j, k)] = lam_chain[(j, k)];
            }
        }
        cx[(0, n)] = -cd.g_phi.x;
        cx[(1, n)] = -cd.g_phi.y;
        lcxx[(n, n)] = -cd.l_pp;
        lcxe_zeta(n, -cd.l_pz);
        c_eps = [-rx, -ry, -cd.g_zeta];
        lc_zz = -cd.l_zz;
    } else {
        for j in 0..n {
            cx[(0, j)] = j_x[(0, j)] + cd.g_phi.x * rev(j);
            cx[(1, j)] = j_x[(1, j)] + cd.g_phi.y * rev(j);
            lcxe_zeta(j, cd.l_pz * rev(j));
            for k in 0..n {
                lcxx[(j, k)] = lam_chain[(j, k)] + cd.l_pp * rev(j) * rev(k);
            }
        }
        c_eps = [-rx, -ry, cd.g_zeta];
        lc_zz = cd.l_zz;
    }
    // More unknowns than the buffer: λᵀc_xε goes through a dynamic column instead.
    let lcxe_col: DVector<f64>;
    let lcxe: &[f64] = if m <= lcxe_z.len() {
        &lcxe_z[..m]
    } else {
        let mut v = DVector::zeros(m);
        if sliding {
            v[n] = -cd.l_pz;
        } else {
            for j in 0..n {
                v[j] = cd.l_pz * rev(j);
            }
        }
        lcxe_col = v;
        lcxe_col.as_slice()
    };
    let g = Vec3::new(
        -c_eps[0].dot(&lambda),
        -c_eps[1].dot(&lambda),
        -c_eps[2].dot(&lambda),
    );
    // A = S (joints) − λᵀc_xx.
    zero_dm(&mut ws.a, m, m);
    let a = &mut ws.a;
    for r in 0..m {
        for s in 0..m {
            let sv = if r < n && s < n {
                stiffness[(r, s)]
            } else {
                0.0
            };
            a[(r, s)] = sv - lcxx[(r, s)];
        }
    }
    if sliding {
        out.g = g;
        out.u_alpha = Some(-(cx[(0, n)] * lambda.x + cx[(1, n)] * lambda.y));
        // α prescribed, (d, λ) relaxed: U_αα = A_αα − bᵀ K_q⁻¹ b, b = [A_dα; −c_α].
        kkt_into(a, cx, n, &mut ws.k_alpha);
        zero_dm(&mut ws.b_alpha, n + 2, 1);
        for j in 0..n {
            ws.b_alpha[(j, 0)] = a[(j, n)];
        }
        ws.b_alpha[(n, 0)] = -cx[(0, n)];
        ws.b_alpha[(n + 1, 0)] = -cx[(1, n)];
        let rhs: [f64; 2] = [ws.b_alpha[(n, 0)], ws.b_alpha[(n + 1, 0)]];
        let y = &mut ws.b_alpha;
        out.u_alpha_alpha = if solve_in_place(&mut ws.k_alpha, y) {
            let mut bty = rhs[0] * y[(n, 0)] + rhs[1] * y[(n + 1, 0)];
            for j in 0..n {
                bty += a[(j, n)] * y[(j, 0)];
            }
            Some(a[(n, n)] - bty).filter(|v| v.is_finite())
        } else {
            None
        };
    }

    // Internal stability: the reduced Hessian on the tangent space of the constraints.
    let stable = if m > 2 {
        null_space(cx, &mut ws.z);
        let z = &ws.z;
        let r = m - 2;
        // Zᵀ A Z, and the size of its two parts Zᵀ S Z and Zᵀ (λᵀc_xx) Z.
        zero_dm(&mut ws.red, r, r);
        let red = &mut ws.red;
        let (mut s_size, mut c_size) = (0.0f64, 0.0f64);
        for k in 0..r {
            for l in k..r {
                let (mut vs, mut vc) = (0.0, 0.0);
                for i in 0..m {
                    let zi = z[(i, k)];
                    if zi == 0.0 {
                        continue;
                    }
                    for j in 0..m {
                        let w = zi * z[(j, l)];
                        if i < n && j < n {
                            vs += w * stiffness[(i, j)];
                        }
                        vc += w * lcxx[(i, j)];
                    }
                }
                red[(k, l)] = vs - vc;
                red[(l, k)] = vs - vc;
                s_size = s_size.max(vs.abs());
                c_size = c_size.max(vc.abs());
            }
        }
        let scale = s_size + c_size;
        let mu = min_eigen(red);
        out.reduced_min = Some(mu);
        mu > INTERNAL_TOL * scale
    } else {
        true
    };
    out.internal_stable = Some(stable);
    let f_norm = f.norm();
    if !stable {
        out.status = Status::FingerUnstable;
    }
    if sliding {
        if stable && f.dot(&tangent).abs() > FORCE_TOL * f_norm {
            out.status = Status::ForceNotNormal;
            return;
        }
    } else {
        let (fn_, ft) = (f.dot(&normal), f.dot(&tangent).abs());
        let outside = fn_ < -FORCE_TOL * f_norm
            || finger
                .contact
                .friction
                .is_some_and(|mu| ft > mu * fn_ + FORCE_TOL * f_norm);
        if outside && stable {
            out.status = Status::OutsideFrictionCone;
        }
    }

    // H = L_εε − Bᵀ K⁻¹ B, B = [λᵀc_xε; −c_ε] (λᵀc_xε enters with a minus: −L_xε).
    kkt_into(a, cx, m, &mut ws.k);
    zero_dm(&mut ws.b, m + 2, 3);
    zero_dm(&mut ws.b_eps, m + 2, 3);
    for (j, v) in lcxe.iter().enumerate() {
        ws.b[(j, 2)] = -v;
    }
    for (e, col) in c_eps.iter().enumerate() {
        ws.b[(m, e)] = -col.x;
        ws.b[(m + 1, e)] = -col.y;
    }
    ws.b_eps.copy_from(&ws.b);
    out.h = if solve_in_place(&mut ws.k, &mut ws.b_eps) {
        let y = &ws.b_eps;
        let b = &ws.b;
        let mut h = Mat3::zeros();
        h[(2, 2)] = -lc_zz;
        for r in 0..3 {
            for s in 0..3 {
                let mut corr = 0.0;
                for i in 0..m + 2 {
                    corr += b[(i, r)] * y[(i, s)];
                }
                h[(r, s)] -= corr;
            }
        }
        h.iter().all(|v| v.is_finite()).then_some(h)
    } else {
        None
    };
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chain::{Chain, Joint, Kinematics};
    use crate::contact::ContactFrame;
    use crate::geometry::Angle;
    use crate::model::{BasePlacement, Contact, Finger, Stiffness};
    use num_dual::{DualNum, HyperDual64};

    #[inline]
    fn hd(re: f64, e1: f64, e2: f64) -> HyperDual64 {
        HyperDual64::new(re, e1, e2, 0.0)
    }

    /// A planar frame with a generic scalar: origin `p`, and `c = cos θ`, `s = sin θ`.
    #[derive(Clone, Copy)]
    struct Frame<T> {
        p: [T; 2],
        c: T,
        s: T,
    }

    impl<T: DualNum<f64> + Copy> Frame<T> {
        fn constant(pose: &Pose) -> Self {
            let x = pose.x_axis();
            Frame {
                p: [T::from(pose.p.x), T::from(pose.p.y)],
                c: T::from(x.x),
                s: T::from(x.y),
            }
        }

        fn apply(&self, v: Vec2) -> [T; 2] {
            [
                self.p[0] + self.c * v.x - self.s * v.y,
                self.p[1] + self.s * v.x + self.c * v.y,
            ]
        }

        fn then(&self, o: &Pose) -> Self {
            let a = o.x_axis();
            Frame {
                p: self.apply(o.p),
                c: self.c * a.x - self.s * a.y,
                s: self.s * a.x + self.c * a.y,
            }
        }

        fn then_rot(&self, t: T) -> Self {
            let (st, ct) = t.sin_cos();
            Frame {
                p: self.p,
                c: self.c * ct - self.s * st,
                s: self.s * ct + self.c * st,
            }
        }

        fn then_slide(&self, t: T) -> Self {
            Frame {
                p: [self.p[0] + self.c * t, self.p[1] + self.s * t],
                c: self.c,
                s: self.s,
            }
        }
    }

    /// The point at `local` in the last moved frame at joint values `q0 + d`, for any scalar:
    /// the forward kinematics written once more, generically (Eqs. 5–7).
    fn chain_point<T: DualNum<f64> + Copy>(
        chain: &Chain,
        base: &Pose,
        d: &[T],
        local: Vec2,
    ) -> [T; 2] {
        let mut frame = Frame::<T>::constant(base);
        for (joint, &dj) in chain.joints().iter().zip(d) {
            frame = frame.then(&joint.offset);
            let q = dj + joint.q;
            frame = match joint.kind {
                JointType::Revolute => frame.then_rot(q),
                JointType::Prismatic => frame.then_slide(q),
            };
        }
        frame.apply(local)
    }

    /// `(Rot(κα) − I) u1 / κ` (Eq. 12) in the accurate form of Eq. (13), for any scalar.
    fn arc_offset_t<T: DualNum<f64> + Copy>(kappa: f64, alpha: T) -> [T; 2] {
        if kappa == 0.0 {
            return [T::zero(), alpha];
        }
        let t = alpha * kappa;
        let h = (t * 0.5).sin();
        [h * h * (-2.0 / kappa), t.sin() * (1.0 / kappa)]
    }

    /// `R v` for a constant rotation given by its x axis `a`.
    fn rotate<T: DualNum<f64> + Copy>(a: Vec2, v: [T; 2]) -> [T; 2] {
        [v[0] * a.x - v[1] * a.y, v[0] * a.y + v[1] * a.x]
    }

    /// `Rot(t) v` for a variable angle t.
    fn rotate_by<T: DualNum<f64> + Copy>(t: T, v: [T; 2]) -> [T; 2] {
        let (s, c) = t.sin_cos();
        [c * v[0] - s * v[1], s * v[0] + c * v[1]]
    }

    /// The contact-geometry part `g(φ, ζ)` of the constraint (x = y = 0; see the module
    /// header), for any scalar: differentiated by hyper-dual numbers, the check of the closed
    /// forms of [`contact_derivatives`].
    fn contact_part<T: DualNum<f64> + Copy>(input: &FingerInput<'_>, phi: T, zeta: T) -> [T; 2] {
        let c = input.contact();
        let obj = input.object();
        let lo = contact_in_object(input);
        // A point v given in Σlo, moved with the object by ζ: p_o + R_o Rot(ζ) (p_lo + R_lo v).
        let on_object = |v: [T; 2], zeta: T| -> [T; 2] {
            let w = rotate(lo.x_axis(), v);
            let w = [w[0] + lo.p.x, w[1] + lo.p.y];
            let w = rotate(obj.x_axis(), rotate_by(zeta, w));
            [w[0] + obj.p.x, w[1] + obj.p.y]
        };
        match input.finger().contact.mode {
            ContactMode::Rolling => {
                let alpha = (phi - zeta) * (1.0 / (c.kappa_o + c.kappa_f));
                let a_f = arc_offset_t(c.kappa_f, -alpha);
                let a_o = arc_offset_t(c.kappa_o, alpha);
                let lf = c.finger_frame();
                let finger = rotate(lf.x_axis(), rotate_by(phi, a_f));
                let object = on_object(a_o, zeta);
                [finger[0] - object[0], finger[1] - object[1]]
            }
            ContactMode::Sliding => {
                let a_o = arc_offset_t(c.kappa_o, phi);
                let (s, co) = (phi * c.kappa_o).sin_cos();
                let r_f = 1.0 / c.kappa_f;
                on_object([a_o[0] + co * r_f, a_o[1] + s * r_f], zeta)
            }
        }
    }

    /// [`ContactDerivatives`] by three hyper-dual evaluations of [`contact_part`].
    fn contact_derivatives_hd(input: &FingerInput<'_>, lambda: Vec2) -> ContactDerivatives {
        let second = |a: [f64; 2], b: [f64; 2]| {
            let g = contact_part(input, hd(0.0, a[0], b[0]), hd(0.0, a[1], b[1]));
            (
                Vec2::new(g[0].eps1, g[1].eps1),
                lambda.x * g[0].eps1eps2 + lambda.y * g[1].eps1eps2,
            )
        };
        let (g_phi, l_pp) = second([1.0, 0.0], [1.0, 0.0]);
        let (_, l_pz) = second([1.0, 0.0], [0.0, 1.0]);
        let (g_zeta, l_zz) = second([0.0, 1.0], [0.0, 1.0]);
        ContactDerivatives {
            g_phi,
            g_zeta,
            l_pp,
            l_pz,
            l_zz,
        }
    }

    /// `J_X` (2×n) and `Λ = Σ_k λ_k ∂²p_X,k/∂q²` (n×n) for the point at `local` in the last
    /// moved frame, by hyper-dual evaluation of [`chain_point`] (the check of
    /// [`chain_hessian_into`]).
    fn chain_derivatives(
        chain: &Chain,
        base: &Pose,
        local: Vec2,
        lambda: Vec2,
    ) -> (Matrix2xX<f64>, DMatrix<f64>) {
        let n = chain.len();
        let mut j = Matrix2xX::zeros(n);
        let mut lam = DMatrix::zeros(n, n);
        let mut d = vec![HyperDual64::from_re(0.0); n];
        for a in 0..n {
            for b in a..n {
                d[a] = hd(0.0, 1.0, if a == b { 1.0 } else { 0.0 });
                d[b] = hd(0.0, if a == b { 1.0 } else { 0.0 }, 1.0);
                let p = chain_point(chain, base, &d, local);
                if a == b {
                    j[(0, a)] = p[0].eps1;
                    j[(1, a)] = p[1].eps1;
                }
                let v = lambda.x * p[0].eps1eps2 + lambda.y * p[1].eps1eps2;
                lam[(a, b)] = v;
                lam[(b, a)] = v;
                d[a] = HyperDual64::from_re(0.0);
                d[b] = HyperDual64::from_re(0.0);
            }
        }
        (j, lam)
    }

    /// A finger of `chain` with its base derived (angle `base_angle`), touching at `point`
    /// (normal angle `normal`, Σo) with curvature `kappa_o` and a 5 mm tip.
    fn finger(chain: Chain, point: Vec2, normal: f64, kappa_o: f64, mode: ContactMode) -> Finger {
        Finger {
            body: crate::model::Body::Chain {
                chain,
                base: BasePlacement::Derived {
                    angle: Angle::new(0.2),
                },
            },
            tip_radius: 0.005,
            stiffness: Stiffness::Joint(DMatrix::identity(1, 1)),
            force: Vec2::new(0.8, -0.3),
            contact: Contact {
                point,
                normal: Angle::new(normal),
                kappa_o,
                mode,
                friction: None,
                bounds: Default::default(),
            },
        }
    }

    fn placed(finger: &Finger, object: &Pose) -> (ContactFrame, Kinematics) {
        let contact = finger.contact_frame(object);
        let kin = finger.place(&contact).expect("a derived base");
        (contact, kin)
    }

    #[test]
    fn the_closed_form_chain_hessian_equals_hyper_dual_differentiation() {
        let kinds = [
            JointType::Revolute,
            JointType::Prismatic,
            JointType::Revolute,
            JointType::Revolute,
            JointType::Prismatic,
        ];
        let q0 = [0.3, 0.01, -0.7, 1.1, -0.004];
        let joints = kinds
            .iter()
            .zip(q0)
            .enumerate()
            .map(|(j, (&kind, q))| Joint {
                kind,
                offset: Pose::new(
                    0.01 + 0.003 * j as f64,
                    -0.002 * j as f64,
                    0.4 - 0.3 * j as f64,
                ),
                q,
            })
            .collect();
        let chain = Chain::new(joints, Vec2::new(0.012, 0.003)).unwrap();
        let base = Pose::new(0.02, -0.05, 0.2);
        let kin = chain.forward(&base);
        let x = kin.p_kf + Vec2::new(0.004, -0.003);
        let lambda = Vec2::new(-1.3, 0.7);
        let (j_ad, lam_ad) = chain_derivatives(&chain, &base, kin.last.inverse().apply(x), lambda);
        let j = kin.jacobian(x);
        assert!((&j - &j_ad).amax() <= 1e-15, "{j} vs {j_ad}");
        let mut lam = DMatrix::zeros(0, 0);
        chain_hessian_into(&kin.kinds, &j, lambda, &mut lam);
        assert!(
            (&lam - &lam_ad).amax() <= 1e-15 * lam.amax(),
            "{lam} vs {lam_ad}"
        );
        assert!(lam.amax() > 0.0);
    }

    #[test]
    fn the_closed_form_contact_derivatives_equal_hyper_dual_differentiation() {
        let chain = Chain::shorthand(
            &[0.03, 0.03, 0.02],
            &[0.4, 0.7, 0.3],
            &[JointType::Revolute; 3],
        )
        .unwrap();
        let stiffness = DMatrix::identity(3, 3);
        for (mode, kappa_o) in [
            (ContactMode::Rolling, 80.0),
            (ContactMode::Rolling, -40.0),
            (ContactMode::Rolling, 0.0),
            (ContactMode::Sliding, 0.0),
            (ContactMode::Sliding, 120.0),
            (ContactMode::Sliding, -60.0),
        ] {
            let f = finger(chain.clone(), Vec2::new(0.02, 0.01), 0.3, kappa_o, mode);
            let object = Pose::new(0.01, -0.02, 0.7);
            let (_, kin) = placed(&f, &object);
            let input = FingerInput::new(&f, &kin, &stiffness, object).unwrap();
            let lambda = Vec2::new(1.1, -0.4);
            let a = contact_derivatives(&input, lambda);
            let b = contact_derivatives_hd(&input, lambda);
            let scale = [b.l_pp, b.l_pz, b.l_zz]
                .iter()
                .fold(0.0f64, |m, v| m.max(v.abs()));
            let close = |x: f64, y: f64, s: f64| (x - y).abs() <= 1e-13 * s;
            let gs = b.g_phi.amax().max(b.g_zeta.amax());
            assert!(
                (a.g_phi - b.g_phi).amax() <= 1e-13 * gs,
                "{mode:?} {kappa_o}"
            );
            assert!(
                (a.g_zeta - b.g_zeta).amax() <= 1e-13 * gs,
                "{mode:?} {kappa_o}"
            );
            assert!(
                close(a.l_pp, b.l_pp, scale)
                    && close(a.l_pz, b.l_pz, scale)
                    && close(a.l_zz, b.l_zz, scale),
                "{mode:?} {kappa_o}: {:?} vs {:?}",
                [a.l_pp, a.l_pz, a.l_zz],
                [b.l_pp, b.l_pz, b.l_zz]
            );
            assert!(scale > 0.0);
        }
    }
}
