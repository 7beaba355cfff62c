//! The analytic wrench G and stiffness H of each finger, of gravity, and their sums.
//!
//! * Frictionless sliding: Eqs. (22)–(25) give the 4×4 Hessian of `U_i(ε, α_o)` and
//!   Eqs. (31)–(32) eliminate α_o: `H^fs = U_εε − U_εα U_αα⁻¹ U_αε`.
//! * Frictional rolling: Eqs. (44)–(47) with `^o p_Lf` in the second term
//!   (`docs/errata.md#eq-45-the-object-position-in-the-rolling-stiffness`).
//! * Gravity: Eqs. (56)–(59) with the physical sign of `docs/conventions.md#gravity`.
//! * The grasp: Eqs. (61)–(62).
//!
//! `S_kf`/`S_Lf` use the Eq. (47) form without Ω (the Ω of Eq. 25 is an erratum). The force
//! `f` is the paper's `^b f_Lf`: exerted **by the object on the finger**, in Σb; joint
//! torques are `τ = J_Lfᵀ f` (Eq. 46) and the spring pre-compression `q_c = S⁻¹ τ` (Eq. 4).
//! G and H are with respect to `ε = [x, y, ζ]` in the initial object frame (Eq. 10): G in N
//! and N·m, H in N/m, N and N·m/rad. Every function is pure, allocation-free and works on
//! fixed-size matrices.

use crate::contact::{ContactFrame, ContactMode};
use crate::finger::{condition_ratio, Kinematics};
use crate::geometry::{perp, Mat2, Mat3, Pose, Vec2, Vec3};
use crate::status::Status;
use nalgebra::{Matrix3x2, Matrix4, Matrix4x2, Vector4};

/// A finger Jacobian is singular below this `σ_min/σ_max` (`docs/scenario.md#tolerances`).
pub const SINGULAR_RATIO: f64 = 1e-12;
/// Relative tolerance of the force checks (`docs/scenario.md#tolerances`).
pub const FORCE_TOL: f64 = 1e-9;

/// One finger at the initial grasp, with everything the formulas need (Σb).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FingerState {
    /// Forward kinematics at the initial joint values.
    pub kin: Kinematics,
    /// `c_q` of Eq. (15).
    pub c_q: Vec2,
    /// The contact with the object.
    pub contact: ContactFrame,
    /// Joint stiffness S (symmetric positive definite).
    pub stiffness: Mat2,
    /// Contact force on the finger `^b f_Lf` (N).
    pub force: Vec2,
    /// Sliding or rolling.
    pub mode: ContactMode,
    /// Coulomb coefficient μ, when given.
    pub friction: Option<f64>,
}

/// The analytic result for one finger.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FingerStiffness {
    /// `ok` or the first check this finger failed.
    pub status: Status,
    /// Joint torques `τ = J_Lfᵀ f` (N·m, or N for a prismatic joint).
    pub tau: Vec2,
    /// Spring pre-compression `q_c = S⁻¹ τ` (rad or m).
    pub q_c: Vec2,
    /// The finger's wrench `G_i` (Eqs. 31, 44).
    pub g: Vec3,
    /// The finger's stiffness `H_i` (Eqs. 32, 45); `None` where it means nothing.
    pub h: Option<Mat3>,
    /// `U_α` of Eq. (22) (sliding only).
    pub u_alpha: Option<f64>,
    /// `U_αα` of Eq. (23) (sliding only); the finger is stable when it is > 0 (Eq. 28).
    pub u_alpha_alpha: Option<f64>,
}

/// `W_X = [I₂; (^o p_X ⊗)] ^oR_b` of Eqs. (24)/(46), for `r = p_X − p_o` in Σb. Its ζ row
/// is `(Ω r)ᵀ`, since `R_o Ω R_oᵀ = Ω`.
#[inline]
pub fn wrench_map(object: &Pose, r: Vec2) -> Matrix3x2<f64> {
    let rt = object.rotation().transpose();
    let w = perp(r);
    Matrix3x2::new(rt[(0, 0)], rt[(0, 1)], rt[(1, 0)], rt[(1, 1)], w.x, w.y)
}

/// The terms of the sliding-contact energy `U_i(ε, α_o)` at 0 (Eqs. 22–25), kept for the
/// derived analyses.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SlidingTerms {
    /// `J_kf` of Eq. (25).
    pub j_kf: Mat2,
    /// `f_kf = J_kf⁻ᵀ τ` of Eq. (24).
    pub f_kf: Vec2,
    /// `S_kf` of Eq. (25) (corrected).
    pub s_kf: Mat2,
    /// `[W_kf; −κo (^kf p_ko ⊗) ^kfR_b] J_kf⁻ᵀ` (4×2).
    pub k: Matrix4x2<f64>,
    /// `[U_ε; U_α]` of Eq. (22).
    pub grad: Vector4<f64>,
    /// The 4×4 Hessian of Eq. (23).
    pub hess: Matrix4<f64>,
    /// Sum of the magnitudes of the terms of `U_αα`, the scale of its rounding error.
    pub u_aa_scale: f64,
}

/// `U_αα` counts as zero (Eq. 28 fails) below this fraction of the size of its terms.
pub const U_AA_TOL: f64 = 1e-12;

impl SlidingTerms {
    /// `U_αα`.
    pub fn u_aa(&self) -> f64 {
        self.hess[(3, 3)]
    }
    /// `U_εα` (3).
    pub fn u_ea(&self) -> Vec3 {
        Vec3::new(self.hess[(0, 3)], self.hess[(1, 3)], self.hess[(2, 3)])
    }
    /// `U_εε` (3×3).
    pub fn u_ee(&self) -> Mat3 {
        self.hess.fixed_view::<3, 3>(0, 0).into_owned()
    }
    /// `Q^fs = −U_αε U_αα⁻¹` of Eq. (37).
    pub fn q_fs(&self) -> Vec3 {
        -self.u_ea() / self.u_aa()
    }
    /// `H^fs` of Eq. (32).
    pub fn h(&self) -> Mat3 {
        let u = self.u_ea();
        self.u_ee() - u * u.transpose() / self.u_aa()
    }
}

/// Eqs. (22)–(25) for a finger with torques `tau`, given `J_kf` and its inverse.
pub fn sliding_terms(
    st: &FingerState,
    object: &Pose,
    tau: Vec2,
    j_kf: Mat2,
    j_kf_inv: Mat2,
) -> SlidingTerms {
    let c = &st.contact;
    let p_kf = c.p_kf();
    let lever = c.lever(); // κo ^kf p_ko = (1 + κo/κf) u1
    let t = c.t(); // ^bR_kf u2 = −t
    let f_kf = j_kf_inv.transpose() * tau;
    let s_kf = st.kin.force_hessian(&j_kf, f_kf);
    let w = wrench_map(object, p_kf - object.p);
    // M = [W_kf; −κo (^kf p_ko ⊗) ^kfR_b]; its 4th row is −(1 + κo/κf) (R_kf u2)ᵀ = lever tᵀ.
    let m = Matrix4x2::new(
        w[(0, 0)],
        w[(0, 1)],
        w[(1, 0)],
        w[(1, 1)],
        w[(2, 0)],
        w[(2, 1)],
        lever * t.x,
        lever * t.y,
    );
    let k = m * j_kf_inv.transpose();
    let grad = m * f_kf;
    let k4 = k.row(3);
    let spring = (k4 * st.stiffness * k4.transpose())[0];
    let geometric = (k4 * s_kf * k4.transpose())[0];
    let mut hess = k * (st.stiffness - s_kf) * k.transpose();
    hess[(2, 2)] -= f_kf.dot(&(p_kf - object.p));
    let c1 = -f_kf.dot(&c.n); // f_kfᵀ R_kf u1, R_kf u1 = −n
    hess[(2, 3)] += lever * c1;
    hess[(3, 2)] += lever * c1;
    hess[(3, 3)] += c.kappa_o * lever * c1;
    let u_aa_scale = spring.abs() + geometric.abs() + (c.kappa_o * lever * c1).abs();
    SlidingTerms {
        j_kf,
        f_kf,
        s_kf,
        k,
        grad,
        hess,
        u_aa_scale,
    }
}

/// The terms of the rolling-contact stiffness (Eqs. 44–47, 53).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RollingTerms {
    /// `J_Lf` of Eq. (47).
    pub j_lf: Mat2,
    /// `S_Lf` of Eq. (47) (corrected).
    pub s_lf: Mat2,
    /// `W_Lf J_Lf⁻ᵀ` (3×2), Eq. (125).
    pub k: Matrix3x2<f64>,
    /// `W_Lf J_Lf⁻ᵀ c_q − v_ζ` (so that `Q^fr` of Eq. 53 is this over κo + κf).
    pub a: Vec3,
    /// `H^fr` of Eq. (45).
    pub h: Mat3,
}

/// Eqs. (45)–(47) for a rolling finger, given `J_Lf` and its inverse.
pub fn rolling_terms(st: &FingerState, object: &Pose, j_lf: Mat2, j_lf_inv: Mat2) -> RollingTerms {
    let c = &st.contact;
    let f = st.force;
    let s_lf = st.kin.force_hessian(&j_lf, f);
    let k = wrench_map(object, c.p - object.p) * j_lf_inv.transpose();
    let a = k * st.c_q - Vec3::z();
    let mut h = k * (st.stiffness - s_lf) * k.transpose();
    h[(2, 2)] -= f.dot(&(c.p - object.p));
    // −(fᵀ R_Lf u1)/(κo + κf) a aᵀ with R_Lf u1 = −n.
    h += (f.dot(&c.n) / (c.kappa_o + c.kappa_f)) * a * a.transpose();
    RollingTerms {
        j_lf,
        s_lf,
        k,
        a,
        h,
    }
}

/// Whether a 2×2 Jacobian is invertible by the `σ_min/σ_max` rule; its inverse if so.
#[inline]
pub fn invert_jacobian(j: &Mat2) -> Option<Mat2> {
    if condition_ratio(j) < SINGULAR_RATIO {
        return None;
    }
    j.try_inverse()
}

/// The analytic wrench and stiffness of one finger, with its checks.
pub fn finger_stiffness(st: &FingerState, object: &Pose) -> FingerStiffness {
    let c = &st.contact;
    let f = st.force;
    let j_lf = st.kin.jacobian(c.p);
    let tau = j_lf.transpose() * f;
    let q_c = st
        .stiffness
        .try_inverse()
        .map_or(Vec2::repeat(f64::NAN), |s| s * tau);
    let g = wrench_map(object, c.p - object.p) * f;
    let mut out = FingerStiffness {
        status: Status::Ok,
        tau,
        q_c,
        g,
        h: None,
        u_alpha: None,
        u_alpha_alpha: None,
    };
    let f_norm = f.norm();
    match st.mode {
        ContactMode::Sliding => {
            let j_kf = st.kin.jacobian(c.p_kf());
            let Some(j_kf_inv) = invert_jacobian(&j_kf) else {
                out.status = Status::Singular;
                return out;
            };
            if !c.curvature_ok() {
                out.status = Status::InvalidCurvature;
                return out;
            }
            let terms = sliding_terms(st, object, tau, j_kf, j_kf_inv);
            let u_aa = terms.u_aa();
            out.u_alpha = Some(terms.grad[3]);
            out.u_alpha_alpha = Some(u_aa);
            // G^fs = U_ε (Eq. 31); equal to W_Lf f when the force is normal.
            out.g = terms.grad.fixed_rows::<3>(0).into_owned();
            if u_aa <= U_AA_TOL * terms.u_aa_scale {
                out.status = Status::FingerUnstable;
            } else if f.dot(&c.t()).abs() > FORCE_TOL * f_norm {
                out.status = Status::ForceNotNormal;
            }
            if out.status != Status::ForceNotNormal && u_aa != 0.0 {
                let h = terms.h();
                out.h = h.iter().all(|v| v.is_finite()).then_some(h);
            }
        }
        ContactMode::Rolling => {
            let Some(j_lf_inv) = invert_jacobian(&j_lf) else {
                out.status = Status::Singular;
                return out;
            };
            if !c.curvature_ok() {
                out.status = Status::InvalidCurvature;
                return out;
            }
            out.h = Some(rolling_terms(st, object, j_lf, j_lf_inv).h);
            let (fn_, ft) = (f.dot(&c.n), f.dot(&c.t()).abs());
            let outside = fn_ < -FORCE_TOL * f_norm
                || st
                    .friction
                    .is_some_and(|mu| ft > mu * fn_ + FORCE_TOL * f_norm);
            if outside {
                out.status = Status::OutsideFrictionCone;
            }
        }
    }
    out
}

/// Gravity's wrench and stiffness (Eqs. 58–59 with the physical sign of
/// `docs/conventions.md#gravity`): `U_g = −m g·Δp_g`, `G_g = −W_g m g`,
/// `H_g = ((p_g − p_o)·m g) v_ζ v_ζᵀ`, where `weight = m g` and `com` is the centre of gravity
/// in Σb.
pub fn gravity(object: &Pose, com: Vec2, weight: Vec2) -> (Vec3, Mat3) {
    let r = com - object.p;
    let g = -(wrench_map(object, r) * weight);
    let mut h = Mat3::zeros();
    h[(2, 2)] = r.dot(&weight);
    (g, h)
}
