//! The paper's derived analyses of a grasp (`docs/scenario.md#output`, `detail = true`): how the stiffness H depends on
//! the local curvatures (Secs. 4.3 and 5, Eqs. 36–37, 52–53, Appendix D), the equivalent
//! prismatic stiffness of each finger (Eqs. 34, 49), the difference between rolling and
//! sliding contact (Sec. 6, Eqs. 54–55), and the displacement directions in which those
//! effects vanish (Secs. 9.3–9.4, Eqs. 75–76, 83, 89).
//!
//! # Frames, signs and units
//! Everything is in Σb at the initial grasp, with the conventions of [`crate::stiffness`]:
//! `ε = [x, y, ζ]` in the initial object frame (m, m, rad); H in N/m, N and N·m/rad; the
//! force `f` is the one **on the finger** (`^b f_Lf`), and `n` the object's outward normal, so
//! `^bR_Lf u1 = ^bR_kf u1 = −n`.
//!
//! * `c1 = fᵀ R u1 = −f·n` (N) is the coefficient of Eqs. (36) and (52): negative when the
//!   finger pushes on the object, which makes both curvature derivatives negative
//!   semi-definite (more curvature, less stability).
//! * `Q = ∂α_o/∂ε` (α_o the arc length of the contact on the object, m): `Q_x`, `Q_y`
//!   dimensionless, `Q_ζ` in m/rad. Sliding: `Q^fs = −U_εα/U_αα` (Eq. 37, 114); rolling:
//!   `Q^fr = (W_Lf J_Lf⁻ᵀ c_q − v_ζ)/(κo + κf)` (Eq. 53).
//! * `∂H/∂κo` and `∂H/∂κf` (units of H times m: N, N·m, N·m²/rad) hold the joint positions,
//!   the joint stiffness S, the joint torques τ and the contact point and normal fixed; a change
//!   of κf is a change of the fingertip radius about the same contact point (so Σkf moves
//!   along the normal and `J_kf`, `S_kf` change, as in Appendix D, Eq. 121). This is not the
//!   derivative along a `tip_radius` sweep of a scenario whose base is derived from the
//!   contact: there the whole finger moves with Σkf. Sliding: `c1 Q Qᵀ` and `c1 b bᵀ`
//!   (Eq. 36); rolling: both `c1 Q^fr Q^frᵀ` (Eq. 52).
//! * `b` (same units as Q), sliding only (Eqs. 37 and 123):
//!   `b = κf⁻¹ {(W_kf J_kf⁻ᵀ c_q − v_ζ) + Q^fs ((1 + κo/κf) tᵀ J_kf⁻ᵀ c_q − κo)}`, `t = Ω n`.
//!   This is Eq. (37) with `−κo (^kf p_ko ⊗) ^kfR_b = (1 + κo/κf) tᵀ` and Eq. (123) with
//!   `V_αε/V_αα = −(1 + κo/κf) Q^fs`, `c3 = −tᵀ J_kf⁻ᵀ c_q`: both printed forms agree with
//!   each other and with the finite-difference derivative of H^fs in κf, so neither is an
//!   erratum. (Derivation: with `d/dκf` of Appendix D, the κf-derivative of the 4×4 Hessian
//!   of Eq. 23 is `κf⁻² (z hᵀ + h zᵀ + c1 z zᵀ)`, `z = K c_q − [v_ζ; κo]`, `K = [W_kf; (1 +
//!   κo/κf) tᵀ] J_kf⁻ᵀ`, `h = [U_εα; U_αα]/(1 + κo/κf)`; the Schur complement of Eq. 32 maps
//!   it by `[I₃, Q^fs]`, which annihilates h, leaving `c1 b bᵀ`.)
//! * `prismatic_equivalent` (N/m, contact axes, normal first): Eq. (34) at Σkf for sliding,
//!   Eq. (49) solved for `S_p` at Σlf for rolling ([`crate::stiffness::design::prismatic_equivalent`]).
//! * `rolling_minus_sliding`, for a finger whose force is normal (`U_α = 0`, `|f·t| ≤
//!   1e-9 |f|`) in either mode: `Q^fd = Q^fr − Q^fs` (Eq. 55) and `H^fd = H^fr − H^fs =
//!   U_αα Q^fd Q^fdᵀ` (Eq. 54), positive semi-definite when `U_αα > 0`.
//!
//! # Grasp-level quantities
//! * Invariant directions: the unit vectors ε orthogonal to every vector of a family (the
//!   fingers' Q, the sliding fingers' b, the comparable fingers' Q^fd), i.e. the null space
//!   of the stacked k×3 matrix, taken from its SVD: singular values up to [`NULL_SPACE_TOL`]
//!   times the largest count as zero. With two fingers there is generally one direction
//!   (Eqs. 75, 83, 89), with three or more generally none. Each direction carries `εᵀHε`
//!   (H of Eq. 62), which to first order does not change with the curvatures in question;
//!   for Q^fd it carries `εᵀ(Σ H^fd)ε` instead, the rolling-minus-sliding difference in that
//!   direction (0 by Eq. 54, cf. Eq. 76). Signs follow [`crate::math::eigen::sign_rule`]; a
//!   list is sorted by ascending value.
//!   A family with no vector (e.g. b in a grasp without sliding fingers) gives an empty list;
//!   a family of zero vectors leaves every direction invariant (three orthonormal ones are
//!   listed).
//! * Curvature sensitivity: `C = Σ_i ∂H_i/∂κo_i`, the derivative of H when every object
//!   curvature grows by the same amount (units of H times m). It is negative semi-definite
//!   when every finger pushes; `curvature_sensitivity_min_eig` is its smallest eigenvalue, the
//!   worst loss of stiffness per 1/m of extra curvature.
//!
//! [`grasp_detail_into`] reuses the buffers of a [`GraspDetail`] and does not allocate once
//! they have grown, for the CSV path of sweeps. This module only computes: the JSON and text
//! forms are `present::report::detail_json` and `detail_text`, the CSV
//! columns `run::row::detail_columns` and `write_detail_fields`.

use crate::analysis::Analysis;
use crate::math::eigen::{min_eigenvalue, sign_rule};
use crate::math::geometry::{Mat2, Mat3, Pose, Vec2, Vec3};
use crate::mechanics::contact::ContactMode;
use crate::model::Grasp;
use crate::stiffness::design::prismatic_equivalent;
use crate::stiffness::{
    invert_jacobian, rolling_terms, sliding_terms, FingerState, RollingTerms, SlidingTerms,
    FORCE_TOL, U_AA_TOL,
};
use nalgebra::{Matrix4x3, Vector4};

/// Relative tolerance of the null spaces: a singular value at most this fraction of the
/// largest one counts as zero.
pub const NULL_SPACE_TOL: f64 = 1e-9;

/// The rolling-minus-sliding comparison of one finger (Sec. 6).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RollingMinusSliding {
    /// `H^fd = H^fr − H^fs = U_αα Q^fd Q^fdᵀ` (Eq. 54).
    pub h_fd: Mat3,
    /// `Q^fd = Q^fr − Q^fs` (Eq. 55).
    pub q_fd: Vec3,
    /// `U_αα` of the finger as a sliding contact (Eq. 23).
    pub u_alpha_alpha: f64,
}

/// The derived analyses of one finger.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FingerDetail {
    /// The finger's contact mode (which formulas `q`, `b` and the derivatives come from).
    pub mode: ContactMode,
    /// `c1 = fᵀ R u1 = −f·n` (N) of Eqs. (36)/(52), with `f_kf` for sliding, `f_Lf` for rolling.
    pub c1: f64,
    /// `∂H_i/∂κo_i` (Eq. 36 or 52).
    pub dh_dkappa_o: Mat3,
    /// `∂H_i/∂κf_i` (Eq. 36 or 52).
    pub dh_dkappa_f: Mat3,
    /// `Q^fs` (Eq. 37) or `Q^fr` (Eq. 53).
    pub q: Vec3,
    /// `b^fs` (Eq. 37), sliding only.
    pub b: Option<Vec3>,
    /// Prismatic stiffness at the contact, contact axes, normal first (Eq. 34 or 49).
    pub prismatic_equivalent: Mat2,
    /// `H^fd`, `Q^fd` when the force is normal and both modes' formulas are defined.
    pub rolling_minus_sliding: Option<RollingMinusSliding>,
}

/// A displacement direction in which some effect vanishes, with the quadratic form there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InvariantDirection {
    /// Unit vector over `[x, y, ζ]`, largest-magnitude component positive.
    pub direction: Vec3,
    /// `εᵀHε` (or `εᵀ(Σ H^fd)ε` for the rolling-minus-sliding family).
    pub value: f64,
}

/// The derived analyses of a grasp.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct GraspDetail {
    /// Per finger, in scenario order.
    pub fingers: Vec<FingerDetail>,
    /// Directions orthogonal to every finger's Q: H there does not depend on κo (nor, for
    /// rolling fingers, on κf) to first order (Eqs. 83, 89).
    pub curvature_invariant_directions: Vec<InvariantDirection>,
    /// Directions orthogonal to every sliding finger's b: H there does not depend on the
    /// sliding fingers' κf to first order.
    pub b_invariant_directions: Vec<InvariantDirection>,
    /// Directions orthogonal to every comparable finger's Q^fd: rolling and sliding give the
    /// same stiffness there (Eqs. 75–76); the value is `εᵀ(Σ H^fd)ε`.
    pub fd_invariant_directions: Vec<InvariantDirection>,
    /// `Σ_i H^fd_i` over the fingers that have a rolling-minus-sliding comparison.
    pub h_fd_sum: Mat3,
    /// `C = Σ_i ∂H_i/∂κo_i`.
    pub curvature_sensitivity: Mat3,
    /// The smallest eigenvalue of C.
    pub curvature_sensitivity_min_eig: f64,
}

impl GraspDetail {
    /// Empties every list (keeping the buffers) and sets the numbers to NaN.
    fn reset(&mut self) {
        self.fingers.clear();
        self.curvature_invariant_directions.clear();
        self.b_invariant_directions.clear();
        self.fd_invariant_directions.clear();
        self.h_fd_sum = Mat3::repeat(f64::NAN);
        self.curvature_sensitivity = Mat3::repeat(f64::NAN);
        self.curvature_sensitivity_min_eig = f64::NAN;
    }
}

/// `c1 = fᵀ R u1` with `R u1 = −n`.
fn c1(force: Vec2, st: &FingerState) -> f64 {
    -force.dot(&st.contact.n)
}

/// `Q^fr` of Eq. (53).
fn q_rolling(terms: &RollingTerms, st: &FingerState) -> Vec3 {
    terms.a / (st.contact.kappa_o + st.contact.kappa_f)
}

/// `b^fs` of Eq. (37) (see the module documentation for the derivation).
fn b_sliding(terms: &SlidingTerms, st: &FingerState) -> Vec3 {
    let c = &st.contact;
    let z: Vector4<f64> = terms.k * st.c_q - Vector4::new(0.0, 0.0, 1.0, c.kappa_o);
    (z.fixed_rows::<3>(0) + terms.q_fs() * z[3]) / c.kappa_f
}

/// The sliding terms of a finger, whatever its mode; `None` when `J_kf` is singular.
fn sliding_terms_of(st: &FingerState, object: &Pose) -> Option<SlidingTerms> {
    let tau = st.kin.jacobian(st.contact.p).transpose() * st.force;
    let j_kf = st.kin.jacobian(st.contact.p_kf());
    let j_kf_inv = invert_jacobian(&j_kf)?;
    Some(sliding_terms(st, object, tau, j_kf, j_kf_inv))
}

/// The rolling terms of a finger, whatever its mode; `None` when `J_Lf` is singular.
fn rolling_terms_of(st: &FingerState, object: &Pose) -> Option<RollingTerms> {
    let j_lf = st.kin.jacobian(st.contact.p);
    let j_lf_inv = invert_jacobian(&j_lf)?;
    Some(rolling_terms(st, object, j_lf, j_lf_inv))
}

/// Whether the contact force is normal (`U_α = 0`, the tolerance of `force_not_normal`).
fn force_is_normal(st: &FingerState) -> bool {
    st.force.dot(&st.contact.t()).abs() <= FORCE_TOL * st.force.x.hypot(st.force.y)
}

/// Eqs. (54)–(55) from both modes' terms, when the force is normal and `U_αα ≠ 0`.
fn rolling_minus_sliding(
    st: &FingerState,
    sliding: Option<&SlidingTerms>,
    rolling: Option<&RollingTerms>,
) -> Option<RollingMinusSliding> {
    let (s, r) = (sliding?, rolling?);
    if !force_is_normal(st) {
        return None;
    }
    let u_aa = s.u_aa();
    if u_aa.abs() <= U_AA_TOL * s.u_aa_scale {
        return None;
    }
    let q_fd = q_rolling(r, st) - s.q_fs();
    Some(RollingMinusSliding {
        h_fd: u_aa * q_fd * q_fd.transpose(),
        q_fd,
        u_alpha_alpha: u_aa,
    })
}

/// The derived analyses of one finger at a grasp with the object at `object`; `None` where
/// its stiffness H_i is undefined: the Jacobian its mode needs is singular, `κo + κf ≤ 0`,
/// or (sliding) the force is not normal.
pub fn finger_detail(st: &FingerState, object: &Pose) -> Option<FingerDetail> {
    if !st.contact.curvature_ok() || (st.mode == ContactMode::Sliding && !force_is_normal(st)) {
        return None;
    }
    let sliding = sliding_terms_of(st, object);
    let rolling = rolling_terms_of(st, object);
    let fd = rolling_minus_sliding(st, sliding.as_ref(), rolling.as_ref());
    let sp = prismatic_equivalent(st)?;
    let detail = match st.mode {
        ContactMode::Sliding => {
            let s = sliding?;
            let (q, b, c1) = (s.q_fs(), b_sliding(&s, st), c1(s.f_kf, st));
            FingerDetail {
                mode: st.mode,
                c1,
                dh_dkappa_o: c1 * q * q.transpose(),
                dh_dkappa_f: c1 * b * b.transpose(),
                q,
                b: Some(b),
                prismatic_equivalent: sp,
                rolling_minus_sliding: fd,
            }
        }
        ContactMode::Rolling => {
            let r = rolling?;
            let (q, c1) = (q_rolling(&r, st), c1(st.force, st));
            let d = c1 * q * q.transpose();
            FingerDetail {
                mode: st.mode,
                c1,
                dh_dkappa_o: d,
                dh_dkappa_f: d,
                q,
                b: None,
                prismatic_equivalent: sp,
                rolling_minus_sliding: fd,
            }
        }
    };
    Some(detail)
}

/// Adds `row` to the upper-triangular `r` by Givens rotations, keeping `rᵀr = Σ rowᵢ rowᵢᵀ`
/// (so r has the singular values and right singular vectors of the stacked rows).
fn add_row(r: &mut Mat3, row: Vec3) {
    let mut v = row;
    for j in 0..3 {
        if v[j] == 0.0 {
            continue;
        }
        let h = r[(j, j)].hypot(v[j]);
        let (c, s) = (r[(j, j)] / h, v[j] / h);
        for k in j..3 {
            let (a, b) = (r[(j, k)], v[k]);
            r[(j, k)] = c * a + s * b;
            v[k] = c * b - s * a;
        }
    }
}

/// The null space of the stacked `rows` (see the module documentation), each direction with
/// `εᵀ form ε`, written into `out`.
fn invariant_directions(
    rows: impl Iterator<Item = Vec3>,
    form: &Mat3,
    out: &mut Vec<InvariantDirection>,
) {
    out.clear();
    let mut r = Mat3::zeros();
    let mut any = false;
    for row in rows {
        add_row(&mut r, row);
        any = true;
    }
    if !any || !r.iter().all(|v| v.is_finite()) {
        return;
    }
    // A zero fourth row keeps nalgebra on its bidiagonal SVD: its 3×3 special case goes
    // through rᵀr, which would square the condition number of the null space.
    let mut padded = Matrix4x3::zeros();
    padded.fixed_view_mut::<3, 3>(0, 0).copy_from(&r);
    let Some(svd) = padded.try_svd(false, true, f64::EPSILON, 1000) else {
        return;
    };
    let Some(v_t) = svd.v_t else { return };
    let sigma_max = svd.singular_values.max();
    for k in 0..3 {
        if svd.singular_values[k] <= NULL_SPACE_TOL * sigma_max {
            let e = sign_rule(v_t.row(k).transpose().normalize());
            out.push(InvariantDirection {
                direction: e,
                value: e.dot(&(form * e)),
            });
        }
    }
    out.sort_unstable_by(|a, b| a.value.total_cmp(&b.value));
}

/// Fills `out` with the derived analyses of `grasp` as analysed in `analysis` (whose joint
/// stiffness and forces are used), reusing its buffers. Returns `false`, with `out` emptied,
/// when H is undefined or a finger's analyses are.
pub fn grasp_detail_into(grasp: &Grasp, analysis: &Analysis, out: &mut GraspDetail) -> bool {
    let filled = fill(grasp, analysis, out);
    if !filled {
        out.reset();
    }
    filled
}

/// The body of [`grasp_detail_into`]; `false` as soon as something is undefined.
fn fill(grasp: &Grasp, analysis: &Analysis, out: &mut GraspDetail) -> bool {
    let Some(h) = analysis.h else { return false };
    let outcomes = analysis.fingers();
    if outcomes.len() != grasp.fingers.len() {
        return false;
    }
    if grasp.fingers.iter().any(|f| f.joint_count() != 2) {
        // Fingers of n > 2 joints: Q (Eqs. 37, 53) and ∂H/∂κo are two-joint closed forms
        // that do not generalise; nothing is reported for such a grasp.
        return false;
    }
    let object = grasp.object.pose;
    out.fingers.clear();
    out.h_fd_sum = Mat3::zeros();
    out.curvature_sensitivity = Mat3::zeros();
    for (i, (finger, outcome)) in grasp.fingers.iter().zip(outcomes).enumerate() {
        let contact = finger.contact_frame(&object);
        // The analysis' own placement (no second pass), else a fresh one.
        let fresh;
        let kin = match analysis.placement(i, finger, &contact) {
            Some(Ok(kin)) => kin,
            Some(Err(_)) => return false,
            None => match finger.place(&contact) {
                Ok(kin) => {
                    fresh = kin;
                    &fresh
                }
                Err(_) => return false,
            },
        };
        let s = &outcome.joint_stiffness;
        if s.shape() != (2, 2) {
            return false;
        }
        let stiffness = Mat2::new(s[(0, 0)], s[(0, 1)], s[(1, 0)], s[(1, 1)]);
        let Some(st) = FingerState::new(finger, contact, kin, stiffness, outcome.force) else {
            return false;
        };
        let Some(d) = finger_detail(&st, &object) else {
            return false;
        };
        out.curvature_sensitivity += d.dh_dkappa_o;
        if let Some(fd) = &d.rolling_minus_sliding {
            out.h_fd_sum += fd.h_fd;
        }
        out.fingers.push(d);
    }
    let fingers = &out.fingers;
    invariant_directions(
        fingers.iter().map(|f| f.q),
        &h,
        &mut out.curvature_invariant_directions,
    );
    invariant_directions(
        fingers.iter().filter_map(|f| f.b),
        &h,
        &mut out.b_invariant_directions,
    );
    let h_fd = out.h_fd_sum;
    invariant_directions(
        fingers
            .iter()
            .filter_map(|f| f.rolling_minus_sliding.map(|r| r.q_fd)),
        &h_fd,
        &mut out.fd_invariant_directions,
    );
    out.curvature_sensitivity_min_eig = min_eigenvalue(&out.curvature_sensitivity);
    true
}

/// The derived analyses of `grasp` as analysed in `analysis`; `None` when H is undefined.
pub fn grasp_detail(grasp: &Grasp, analysis: &Analysis) -> Option<GraspDetail> {
    let mut out = GraspDetail::default();
    grasp_detail_into(grasp, analysis, &mut out).then_some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn directions_of(rows: &[Vec3]) -> Vec<Vec3> {
        let mut out = Vec::new();
        invariant_directions(rows.iter().copied(), &Mat3::identity(), &mut out);
        out.iter().map(|d| d.direction).collect()
    }

    #[test]
    fn givens_rows_keep_the_gram_matrix() {
        let rows = [
            Vec3::new(1.0, 2.0, -0.5),
            Vec3::new(-0.3, 0.1, 4.0),
            Vec3::new(2.0, 0.0, 1.0),
            Vec3::new(0.5, -1.0, 0.2),
        ];
        let mut r = Mat3::zeros();
        let mut gram = Mat3::zeros();
        for v in rows {
            add_row(&mut r, v);
            gram += v * v.transpose();
        }
        assert!((r.transpose() * r - gram).amax() <= 1e-14 * gram.amax());
        assert!(r[(1, 0)] == 0.0 && r[(2, 0)] == 0.0 && r[(2, 1)] == 0.0);
    }

    #[test]
    fn null_spaces_of_small_stacks() {
        // Two vectors: their normalised cross product, sign rule applied.
        let (a, b) = (Vec3::new(0.2, -0.7, 0.01), Vec3::new(0.2, 0.7, 0.01));
        let d = directions_of(&[a, b]);
        assert_eq!(d.len(), 1);
        assert!((d[0] - sign_rule(a.cross(&b).normalize())).amax() < 1e-14);
        // One vector, or two parallel ones: a plane; three independent ones: nothing.
        assert_eq!(directions_of(&[a]).len(), 2);
        assert_eq!(directions_of(&[a, -3.0 * a]).len(), 2);
        assert!(directions_of(&[a, b, Vec3::z()]).is_empty());
        // No vector: no list; zero vectors: every direction.
        assert!(directions_of(&[]).is_empty());
        assert_eq!(directions_of(&[Vec3::zeros()]).len(), 3);
        assert!(directions_of(&[Vec3::new(f64::NAN, 0.0, 0.0)]).is_empty());
    }
}
