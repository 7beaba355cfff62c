//! Revolute ⇄ prismatic stiffness equivalence (Eqs. 33–35 and 49).
//!
//! A finger with joint stiffness S behaves at its contact like a prismatic spring `S_p`
//! expressed in the contact axes of Σlf (first axis the normal): for sliding at Σkf,
//! `S_p^fs = ^kfR_b J_kf⁻ᵀ (S − S_kf) J_kf⁻¹ ^bR_kf` (Eq. 34); for rolling at Σlf, Eq. (49)
//! solved for `S_p`. Conversely the joint stiffness that realises a wanted `S_p` is
//! `S = (J_kfᵀ R_kf) S_p (J_kfᵀ R_kf)ᵀ + S_kf` (Eq. 35), or with Lf for rolling (Eq. 49). The
//! joint torques, hence `S_kf`/`S_Lf`, follow from the contact force and not from S.
//! Units: N/m for `S_p`; N·m/rad (revolute) or N/m (prismatic) for S.

use crate::math::geometry::{Mat2, Vec2};
use crate::mechanics::contact::ContactMode;
use crate::stiffness::{invert_jacobian, FingerState};

/// `(J, S_X)` at the point the contact mode uses: Σkf for sliding, Σlf for rolling.
fn jacobian_and_force_hessian(st: &FingerState) -> Option<(Mat2, Mat2)> {
    let c = &st.contact;
    let j_lf = st.kin.jacobian(c.p);
    let tau = j_lf.transpose() * st.force;
    match st.mode {
        ContactMode::Sliding => {
            let j_kf = st.kin.jacobian(c.p_kf());
            let f_kf = invert_jacobian(&j_kf)?.transpose() * tau;
            Some((j_kf, st.kin.force_hessian(&j_kf, f_kf)))
        }
        ContactMode::Rolling => {
            invert_jacobian(&j_lf)?;
            Some((j_lf, st.kin.force_hessian(&j_lf, st.force)))
        }
    }
}

/// `^bR_Lf = ^bR_kf`: columns `−n`, `−t`.
fn contact_rotation(st: &FingerState) -> Mat2 {
    st.contact.finger_frame().rotation()
}

/// The joint stiffness that makes the finger show `diag(sx, sy)` at its contact
/// (Eq. 35 for sliding, Eq. 49 for rolling); `None` when the Jacobian is singular.
pub fn joint_stiffness_for(st: &FingerState, sp: [f64; 2]) -> Option<Mat2> {
    let (j, s_x) = jacobian_and_force_hessian(st)?;
    let a = j.transpose() * contact_rotation(st);
    Some(a * Mat2::from_diagonal(&Vec2::new(sp[0], sp[1])) * a.transpose() + s_x)
}

/// The prismatic stiffness the finger shows at its contact (Eq. 34 for sliding; Eq. 49
/// solved for `S_p` for rolling), in contact axes, normal first.
pub fn prismatic_equivalent(st: &FingerState) -> Option<Mat2> {
    let (j, s_x) = jacobian_and_force_hessian(st)?;
    let j_inv = invert_jacobian(&j)?;
    let r = contact_rotation(st);
    Some(r.transpose() * j_inv.transpose() * (st.stiffness - s_x) * j_inv * r)
}
