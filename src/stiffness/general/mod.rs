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
//! `J_kfᵀ λ = τ`, in least squares for n > 2, which is f when f is normal: computed as f plus
//! the solution for `c_q ((p − p_kf) × f)`, so that a nearly singular J_kf does not amplify
//! the rounding of τ), the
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
//! pivoting (`math::linalg`), written out because it runs in place on the reused buffers.

use super::{wrench_map, FingerInput, FingerStiffness, FORCE_TOL, SINGULAR_RATIO};
use crate::math::geometry::{Mat3, Pose, Vec2, Vec3};
use crate::math::linalg::{kkt_into, min_eigen, null_space, solve_in_place, zero_2x, zero_dm};
use crate::mechanics::chain::{condition_ratio, lq_solve, JointType};
use crate::mechanics::contact::ContactMode;
use crate::model::status::Status;
use nalgebra::{DMatrix, DVector, Matrix2, Matrix2xX};

pub use crate::model::tolerances::INTERNAL_TOL;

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
    // The force's torque about the tip centre, (p − p_kf) × f: 0 for a normal force.
    let moment = {
        let r = p_c - p_kf;
        r.x * f.y - r.y * f.x
    };
    // A revolute joint j turns the last link: the torque enters its row of τ − J_kfᵀ f.
    let turn = |j: usize| {
        if kin.kinds[j] == JointType::Revolute {
            moment
        } else {
            0.0
        }
    };
    let lambda = if !sliding {
        f
    } else {
        // J_kfᵀ λ = τ (in least squares for n > 2), with τ = J_Lfᵀ f and J_Lf = J_kf +
        // perp(p − p_kf) c_qᵀ (a revolute joint turns the last link): λ = f + the solution for
        // c_q ((p − p_kf) × f), which is 0 for a normal force. Solving for τ itself amplifies
        // its rounding by the Jacobian's conditioning (a residual of 3e-8 N on a 3R finger
        // 1e-4 rad from straight: `not_in_equilibrium`).
        let extra = if moment == 0.0 {
            Some(Vec2::zeros())
        } else if n == 2 {
            // As Eq. (24): J_kf⁻ᵀ.
            let j2 = Matrix2::new(j_x[(0, 0)], j_x[(0, 1)], j_x[(1, 0)], j_x[(1, 1)]);
            j2.try_inverse()
                .map(|inv| inv.transpose() * Vec2::new(turn(0), turn(1)))
        } else {
            // λ = (J Jᵀ)⁻¹ J τ through J = L Q, λ = L⁻ᵀ Q τ; τ on the stack up to 32
            // joints (a sweep's point allocates nothing), in a vector beyond.
            let mut on_stack = [0.0; 32];
            if n <= on_stack.len() {
                on_stack
                    .iter_mut()
                    .take(n)
                    .enumerate()
                    .for_each(|(j, t)| *t = turn(j));
                lq_solve(j_x, &on_stack[..n])
            } else {
                lq_solve(j_x, &(0..n).map(turn).collect::<Vec<_>>())
            }
        };
        extra.map_or(Vec2::repeat(f64::NAN), |e| f + e)
    };
    // The finger's imbalance at the placed point, ∇_x L = (τ − J_kfᵀ λ, U_α) for sliding:
    // τ − J_kfᵀ λ = c_q ((p − p_kf) × f) − J_kfᵀ (λ − f), without τ's rounding (0 for a
    // normal force, and for n = 2).
    let e = lambda - f;
    let imbalance = |j: usize| -> f64 { turn(j) - (j_x[(0, j)] * e.x + j_x[(1, j)] * e.y) };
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
    // |f| by hypot: f.norm() squares, and a force below 1e-154 N squared to a subnormal or 0
    // (|f| = 0 read a normal force of 1e-170 N as `force_not_normal`).
    let f_norm = f.x.hypot(f.y);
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
        if sliding {
            // G with the unknowns x = (d, α) at their equilibrium, as H is its Hessian:
            // L_ε − Bᵀ K⁻¹ [∇_x L; −c] (c = 0 here). A force normal only to the tolerance of
            // `force_not_normal` (or to the rounding of the normal's angle) leaves ∇_x L ≠ 0,
            // and L_ε alone read its torque about the tip centre through a lever of r_f (G_ζ
            // 1.2e-8 on two 3R fingers sliding with tip_radius = 1000).
            let u_alpha = out.u_alpha.unwrap_or(0.0);
            let mut corr: [f64; 3] = std::array::from_fn(|r| y[(n, r)] * u_alpha);
            for j in 0..n {
                let b = imbalance(j);
                for (r, c) in corr.iter_mut().enumerate() {
                    *c += y[(j, r)] * b;
                }
            }
            for (g, c) in out.g.iter_mut().zip(corr) {
                *g -= c;
            }
        }
        h.iter().all(|v| v.is_finite()).then_some(h)
    } else {
        None
    };
    // A KKT matrix that is singular to working precision (joint stiffnesses so far apart that
    // eliminating one absorbs the others: [1, 1e20, 1e20] on a 3R finger) or an H that
    // overflows leaves no H. A stable finger then has no verdict to give: `singular`, not
    // `ok` beside an empty H (an unstable one keeps `finger_unstable`, whose H may be null).
    if out.h.is_none() && out.status == Status::Ok {
        out.status = Status::Singular;
    }
}

#[cfg(test)]
mod tests;
