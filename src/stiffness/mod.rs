//! The stiffness of one finger, whatever its number of joints, and of gravity: the wrench G_i
//! and stiffness H_i of the paper, with the finger's checks.
//!
//! **The one entry point** is [`finger_stiffness`]: a placed finger ([`FingerInput`]: its
//! model, its kinematics at the grasp, the joint stiffness used, the object pose) into a
//! [`FingerStiffness`] with n-entry joint torques and pre-compression. Two joints take the
//! paper's closed forms below; more take the constrained-Hessian route of [`general`], which
//! reproduces the closed forms at n = 2 to 1e-12 (`tests/stiffness_general.rs`), so that the
//! closed forms are a fast path and not a second model.
//!
//! **The closed forms** (two joints):
//! * Frictionless sliding: Eqs. (22)–(25) give the 4×4 Hessian of `U_i(ε, α_o)` and
//!   Eqs. (31)–(32) eliminate α_o: `H^fs = U_εε − U_εα U_αα⁻¹ U_αε`.
//! * Frictional rolling: Eqs. (44)–(47) with `^o p_Lf` in the second term
//!   (`docs/errata.md#eq-45-the-object-position-in-the-rolling-stiffness`).
//! * Gravity: Eqs. (56)–(59) with the physical sign of `docs/conventions.md#gravity`.
//! * The grasp: Eqs. (61)–(62) (summed by the analysis).
//!
//! `S_kf`/`S_Lf` use the Eq. (47) form without Ω (the Ω of Eq. 25 is an erratum). The force
//! `f` is the paper's `^b f_Lf`: exerted **by the object on the finger**, in Σb; joint
//! torques are `τ = J_Lfᵀ f` (Eq. 46) and the spring pre-compression `q_c = S⁻¹ τ` (Eq. 4).
//! G and H are with respect to `ε = [x, y, ζ]` in the initial object frame (Eq. 10): G in N
//! and N·m, H in N/m, N and N·m/rad. The closed forms are pure, allocation-free and work on
//! fixed-size matrices; [`FingerState`] and the terms are public for the derived analyses of
//! two-joint fingers (`design`, `detail`).
//!
//! The general route lives in `src/stiffness/general/` as the child module [`general`]
//! (it uses the input and result types defined here).

use crate::math::geometry::{perp, Mat2, Mat3, Pose, Vec2, Vec3};
use crate::mechanics::chain::{condition_below, JointType, Kinematics};
use crate::mechanics::contact::{ContactFrame, ContactMode};
use crate::model::status::Status;
use crate::model::Finger;
use nalgebra::{DMatrix, Matrix3x2, Matrix4, Matrix4x2, Vector4};
use thiserror::Error;

pub mod design;
pub mod general;

pub use general::Scratch;

pub use crate::model::tolerances::{FORCE_TOL, SINGULAR_RATIO, U_AA_TOL};

/// Why a [`FingerInput`] could not be built.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
#[non_exhaustive]
pub enum FingerInputError {
    /// The kinematics are not those of a chain of this many joints.
    #[error("the kinematics have {got} joints for a chain of {joints}")]
    Kinematics {
        /// Number of joints of the chain.
        joints: usize,
        /// Joints of the kinematics given.
        got: usize,
    },
    /// The stiffness matrix is not n×n.
    #[error("the stiffness is {rows}×{cols} for a chain of {joints} joints")]
    StiffnessShape {
        /// Number of joints.
        joints: usize,
        /// Rows given.
        rows: usize,
        /// Columns given.
        cols: usize,
    },
    /// The fingertip curvature 1/tip_radius is not positive and finite.
    #[error("the curvature 1/tip_radius = {kappa_f} is not positive and finite")]
    TipCurvature {
        /// The value.
        kappa_f: f64,
    },
    /// Stiffness by design (`{ prismatic = … }`, Eqs. 35/49) asked of a finger that has not
    /// two joints.
    #[error("stiffness by design is for two-joint fingers; this one has {joints} joints")]
    Design {
        /// Number of joints.
        joints: usize,
    },
}

/// One finger placed at the initial grasp, as the stiffness routes read it (borrowed, Σb):
/// its model (chain with the joint values q0, tip radius, force on the finger, contact in Σo),
/// its kinematics there, the joint stiffness S used (given, or by design) and the object pose.
#[derive(Clone, Copy, Debug)]
pub struct FingerInput<'a> {
    finger: &'a Finger,
    kin: &'a Kinematics,
    stiffness: &'a DMatrix<f64>,
    object: Pose,
    contact: ContactFrame,
}

impl<'a> FingerInput<'a> {
    /// A finger: `kin` must be its chain placed at its base with the tip circle on the contact
    /// and opposite normals (as [`Finger::place_into`] does), `stiffness` its joint stiffness
    /// (n×n, symmetric positive definite: the scenario layer checks that), `object` the pose
    /// of Σo in Σb.
    pub fn new(
        finger: &'a Finger,
        kin: &'a Kinematics,
        stiffness: &'a DMatrix<f64>,
        object: Pose,
    ) -> Result<Self, FingerInputError> {
        let contact = finger.contact_frame(&object);
        FingerInput::with_contact(finger, kin, stiffness, object, contact)
    }

    /// [`FingerInput::new`] with the finger's contact frame already at hand (it must be
    /// `finger.contact_frame(&object)`).
    pub(crate) fn with_contact(
        finger: &'a Finger,
        kin: &'a Kinematics,
        stiffness: &'a DMatrix<f64>,
        object: Pose,
        contact: ContactFrame,
    ) -> Result<Self, FingerInputError> {
        let n = finger.joint_count();
        if kin.len() != n {
            return Err(FingerInputError::Kinematics {
                joints: n,
                got: kin.len(),
            });
        }
        if stiffness.nrows() != n || stiffness.ncols() != n {
            return Err(FingerInputError::StiffnessShape {
                joints: n,
                rows: stiffness.nrows(),
                cols: stiffness.ncols(),
            });
        }
        if !(contact.kappa_f > 0.0 && contact.kappa_f.is_finite()) {
            return Err(FingerInputError::TipCurvature {
                kappa_f: contact.kappa_f,
            });
        }
        Ok(FingerInput {
            finger,
            kin,
            stiffness,
            object,
            contact,
        })
    }

    /// The finger's model.
    pub fn finger(&self) -> &'a Finger {
        self.finger
    }
    /// The chain placed at the grasp.
    pub fn kinematics(&self) -> &'a Kinematics {
        self.kin
    }
    /// The base pose in Σb.
    pub fn base(&self) -> Pose {
        self.kin.base
    }
    /// The joint stiffness S.
    pub fn stiffness(&self) -> &'a DMatrix<f64> {
        self.stiffness
    }
    /// The force on the finger, Σb.
    pub fn force(&self) -> Vec2 {
        self.finger.force
    }
    /// The object pose Σo in Σb.
    pub fn object(&self) -> Pose {
        self.object
    }
    /// The contact in Σb (Σlo, curvatures).
    pub fn contact(&self) -> &ContactFrame {
        &self.contact
    }
}

/// The stiffness of one finger: its checks, its n-entry joint quantities, `G_i` and `H_i`.
#[derive(Clone, Debug, PartialEq)]
pub struct FingerStiffness {
    /// `ok` or the first check this finger failed.
    pub status: Status,
    /// Joint torques `τ = J_Lfᵀ f` (n entries; N·m, or N for a prismatic joint).
    pub tau: Vec<f64>,
    /// Spring pre-compression `q_c = S⁻¹ τ` (n entries; rad or m).
    pub q_c: Vec<f64>,
    /// Spring rest position `q̄ = q0 − q_c` (n entries).
    pub q_rest: Vec<f64>,
    /// The finger's wrench `G_i` (Eqs. 31, 44).
    pub g: Vec3,
    /// The finger's stiffness `H_i` (Eqs. 32, 45); `None` where it means nothing.
    pub h: Option<Mat3>,
    /// `U_α` of Eq. (22), `∂E/∂α` (sliding only; zero when the force is normal).
    pub u_alpha: Option<f64>,
    /// `U_αα` of Eq. (23) (sliding only): for more joints `∂²E/∂α²` with the self-motion
    /// relaxed. The two-joint finger is stable when it is > 0 (Eq. 28).
    pub u_alpha_alpha: Option<f64>,
    /// Internal degrees of freedom: n − 2 rolling, n − 1 sliding.
    pub internal_dof: usize,
    /// Whether they form a strict constrained minimum (two joints: none when rolling,
    /// `U_αα > 0` when sliding); `None` when the checks before it (`singular`,
    /// `invalid_curvature`) failed.
    pub internal_stable: Option<bool>,
    /// The smallest eigenvalue of the reduced Hessian in the basis used (its sign is the
    /// verdict; its size depends on the basis; for two sliding joints `U_αα`); `None` when
    /// not evaluated or dof = 0.
    pub reduced_min: Option<f64>,
}

impl Default for FingerStiffness {
    /// Nothing computed yet (a buffer to fill).
    fn default() -> Self {
        FingerStiffness {
            status: Status::Ok,
            tau: Vec::new(),
            q_c: Vec::new(),
            q_rest: Vec::new(),
            g: Vec3::zeros(),
            h: None,
            u_alpha: None,
            u_alpha_alpha: None,
            internal_dof: 0,
            internal_stable: None,
            reduced_min: None,
        }
    }
}

/// The wrench, stiffness and checks of one finger into `out` (every field is set; its vectors
/// are reused): the closed forms for two joints, the general route ([`general`]) for more,
/// with the buffers of `scratch`. Allocation-free once the buffers have grown (see
/// [`Scratch`]).
#[inline]
pub fn finger_stiffness(input: &FingerInput<'_>, scratch: &mut Scratch, out: &mut FingerStiffness) {
    match (JointFrames::of(input.kin), input.stiffness.as_slice()) {
        // A two-joint chain has a 2×2 S (checked by `FingerInput`), stored column-major.
        (Some(joints), &[s11, s21, s12, s22]) => {
            closed_form_into(input, joints, Mat2::new(s11, s12, s21, s22), out)
        }
        _ => general::finger_stiffness_general(input, scratch, out),
    }
}

/// The two joints of a two-joint chain as the closed forms read them (Σb).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointFrames {
    /// Joint kinds, base first.
    pub kinds: [JointType; 2],
    /// Frame of each joint before its own motion (see [`Kinematics::frames`]).
    pub frames: [Pose; 2],
}

impl JointFrames {
    /// The joints of `kin`, when it is the kinematics of a two-joint chain.
    #[inline]
    pub fn of(kin: &Kinematics) -> Option<JointFrames> {
        match (&kin.kinds[..], &kin.frames[..]) {
            (&[a, b], &[fa, fb]) => Some(JointFrames {
                kinds: [a, b],
                frames: [fa, fb],
            }),
            _ => None,
        }
    }

    /// `J_X = ∂p_X/∂q` for a point X fixed to the last link (Eqs. 25, 47, 131–132): a revolute
    /// column is `Ω (p_X − o_j)`, a prismatic column the joint's axis.
    #[inline]
    pub fn jacobian(&self, x: Vec2) -> Mat2 {
        let col = |j: usize| match self.kinds[j] {
            JointType::Revolute => perp(x - self.frames[j].p),
            JointType::Prismatic => self.frames[j].x_axis(),
        };
        let (a, b) = (col(0), col(1));
        Mat2::new(a.x, b.x, a.y, b.y)
    }

    /// `S_X = ∂²(fᵀ p_X)/∂q∂qᵀ` for the Jacobian `j = J_X` (Eqs. 25, 47, 131–132 in the
    /// corrected form of `docs/errata.md#eq-25-the-force-hessian-s_kf`): `S_ab = S_ba = fᵀ Ω J_b`
    /// for a ≤ b when joint a is revolute, else 0.
    #[inline]
    pub fn force_hessian(&self, j: &Mat2, f: Vec2) -> Mat2 {
        let fo = Vec2::new(f.y, -f.x); // fᵀ Ω = (Ωᵀ f)ᵀ
        let col = |b: usize| Vec2::new(j[(0, b)], j[(1, b)]);
        let rev = |a: usize| self.kinds[a] == JointType::Revolute;
        let s11 = if rev(0) { fo.dot(&col(0)) } else { 0.0 };
        let s12 = if rev(0) { fo.dot(&col(1)) } else { 0.0 };
        let s22 = if rev(1) { fo.dot(&col(1)) } else { 0.0 };
        Mat2::new(s11, s12, s12, s22)
    }
}

/// One two-joint finger at the initial grasp, with everything the closed forms need (Σb).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FingerState {
    /// The joints at the initial joint values.
    pub kin: JointFrames,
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

impl FingerState {
    /// A two-joint finger placed at the grasp (kinematics from [`Finger::place_into`], contact
    /// from [`Finger::contact_frame`]), with a given joint stiffness and force; `None` unless
    /// the finger has two joints.
    pub fn new(
        finger: &Finger,
        contact: ContactFrame,
        kin: &Kinematics,
        stiffness: Mat2,
        force: Vec2,
    ) -> Option<FingerState> {
        Some(FingerState {
            kin: JointFrames::of(kin)?,
            c_q: c_q(&kin.kinds),
            contact,
            stiffness,
            force,
            mode: finger.contact.mode,
            friction: finger.contact.friction,
        })
    }
}

/// `c_q` of Eq. (15) of two joints: 1 for a revolute joint, 0 for a prismatic one.
#[inline]
fn c_q(kinds: &[JointType]) -> Vec2 {
    let c = |k: JointType| if k == JointType::Revolute { 1.0 } else { 0.0 };
    Vec2::new(c(kinds[0]), c(kinds[1]))
}

/// The closed-form result for one two-joint finger.
#[derive(Clone, Copy, Debug, PartialEq)]
struct ClosedForm {
    status: Status,
    tau: Vec2,
    q_c: Vec2,
    g: Vec3,
    h: Option<Mat3>,
    u_alpha: Option<f64>,
    u_alpha_alpha: Option<f64>,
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
    /// `H^fs` of Eq. (32) without its cancellation near a singularity, where one is needed
    /// (`stable_schur`); `None`: [`SlidingTerms::h`] takes Eq. (32) as it is written.
    pub h_near_singular: Option<Mat3>,
}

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
    /// `G^fs = U_ε − U_εα U_αα⁻¹ U_α`: the gradient of the energy with the contact location α
    /// at its equilibrium, as `H^fs` (Eq. 32) is its Hessian. Eq. (31)'s `U_ε` where `U_α = 0`,
    /// as it is for a normal force; a force normal only to the tolerance of `force_not_normal`
    /// (or to the rounding of the normal's angle) leaves `U_α ≠ 0`, and its torque about the
    /// tip centre, `r_f` times the force's tangential part, came back in `U_ε`'s moment through
    /// a lever of `r_f` again: Example 1 sliding with `tip_radius = 1000`, its forces ±[3, 0],
    /// had G_ζ = 8.7e-9 (`not_in_equilibrium`) where the energy with α relaxed has 1e-14.
    pub fn reduced_gradient(&self) -> Vec3 {
        let g = self.grad.fixed_rows::<3>(0).into_owned();
        g - self.u_ea() * (self.grad[3] / self.u_aa())
    }
    /// `H^fs` of Eq. (32).
    pub fn h(&self) -> Mat3 {
        if let Some(h) = self.h_near_singular {
            return h;
        }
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
    let near_singular = condition_below(&j_kf, STABLE_SCHUR_RATIO);
    let f_kf = if near_singular {
        // J_Lf = J_kf + perp(p − p_kf) c_qᵀ (a revolute joint turns the last link), so
        // J_kf⁻ᵀ τ = f + J_kf⁻ᵀ c_q ((p − p_kf) × f): exactly f for a normal force, where
        // J_kf⁻ᵀ (J_Lfᵀ f) amplifies the rounding of τ by 1/(σ_min/σ_max) (a residual of
        // 5e-7 of the force at q2 = 1e-9 rad, read as `not_in_equilibrium`).
        let r = c.p - p_kf;
        let moment = r.x * st.force.y - r.y * st.force.x;
        st.force + j_kf_inv.transpose() * (c_q(&st.kin.kinds) * moment)
    } else {
        j_kf_inv.transpose() * tau
    };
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
    let h_near_singular = near_singular
        .then(|| {
            let corrections = SchurCorrections {
                zeta_zeta: -f_kf.dot(&(p_kf - object.p)),
                zeta_alpha: lever * c1,
                alpha_alpha: c.kappa_o * lever * c1,
            };
            stable_schur(&j_kf, &(st.stiffness - s_kf), &w, lever * t, corrections)
        })
        .flatten();
    SlidingTerms {
        j_kf,
        f_kf,
        s_kf,
        k,
        grad,
        hess,
        u_aa_scale,
        h_near_singular,
    }
}

/// Below this `σ_min/σ_max` of `J_kf` the sliding H is taken by [`stable_schur`]: there
/// Eq. (32)'s rounding, about 1e-16 of H over the square of the ratio, would pass 1e-12 of H.
/// Above it Eq. (32) as written (the same H to rounding), so that the outputs of grasps away
/// from a singularity stay bit for bit those of earlier versions.
const STABLE_SCHUR_RATIO: f64 = 1e-2;

/// The O(1) terms of Eq. (23)'s Hessian beside `M K Mᵀ`: at (ζ, ζ), (ζ, α) and (α, α).
#[derive(Clone, Copy, Debug)]
struct SchurCorrections {
    zeta_zeta: f64,
    zeta_alpha: f64,
    alpha_alpha: f64,
}

/// `H^fs = U_εε − U_εα U_αα⁻¹ U_αε` (Eq. 32) in a form without cancellation.
///
/// Eq. (23)'s Hessian is `M K Mᵀ + C`, with `M = [W_kf; m_αᵀ]` (the wrench map and the α row
/// `(1 + κo/κf) t`), `K = J⁻ᵀ A J⁻¹` the Cartesian stiffness of the tip (`A = S − S_kf`) and
/// `C` the O(1) corrections. Near a singularity of `J = J_kf` (a nearly straight finger), K
/// grows like the inverse square of `σ_min/σ_max` along one direction, and so do `U_εε`,
/// `U_εα` and `U_αα`, while H stays finite: Eq. (32) subtracts numbers of that size (at
/// q2 = 1e-8 rad it gave H_xx = −3693 N/m for 721 N/m). Exactly, with `D = mᵀ K m`,
/// `β = M_ε K m / D`, `c = C_εα`, `d = C_αα`:
///
/// `H = M_ε (K − K m mᵀ K / D) M_εᵀ + C_εε + (d ββᵀ − βcᵀ − cβᵀ − ccᵀ/D) / (1 + d/D)`,
///
/// and for a symmetric 2×2 K, `K − K m mᵀ K / D = det(K)/D · m⊥ m⊥ᵀ` (it annihilates m).
/// With `adj(J) = det(J) J⁻¹`, `det(J)² K = adj(J)ᵀ A adj(J)`, so every factor is a ratio of
/// bounded numbers: `D⁻¹ = det(J)² / g`, `β = M_ε adj(J)ᵀ A g⃗ / g`, `det(K)/D = det(A) / g`
/// with `g⃗ = adj(J) m`, `g = g⃗ᵀ A g⃗`. `None` where `g` is 0 or not finite (m along the
/// direction the tip cannot move; Eq. 32 then has no cancellation to avoid).
fn stable_schur(
    j: &Mat2,
    a: &Mat2,
    w_eps: &Matrix3x2<f64>,
    m: Vec2,
    corr: SchurCorrections,
) -> Option<Mat3> {
    let adj = Mat2::new(j[(1, 1)], -j[(0, 1)], -j[(1, 0)], j[(0, 0)]);
    let gv = adj * m;
    let g = gv.dot(&(a * gv));
    if g == 0.0 || !g.is_finite() {
        return None;
    }
    let inv_d = j.determinant().powi(2) / g;
    let beta: Vec3 = w_eps * (adj.transpose() * (a * gv)) / g;
    let v: Vec3 = w_eps * perp(m);
    let c = Vec3::new(0.0, 0.0, corr.zeta_alpha);
    let d = corr.alpha_alpha;
    let mut h = v * v.transpose() * (a.determinant() / g)
        + (beta * beta.transpose() * d
            - beta * c.transpose()
            - c * beta.transpose()
            - c * c.transpose() * inv_d)
            / (1.0 + d * inv_d);
    h[(2, 2)] += corr.zeta_zeta;
    Some(h)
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
    if condition_below(j, SINGULAR_RATIO) {
        return None;
    }
    j.try_inverse()
}

/// The closed forms for a two-joint finger placed at the grasp, with its joint stiffness
/// `stiffness`, into `out`.
#[inline]
fn closed_form_into(
    input: &FingerInput<'_>,
    kin: JointFrames,
    stiffness: Mat2,
    out: &mut FingerStiffness,
) {
    let st = FingerState {
        kin,
        c_q: c_q(&kin.kinds),
        contact: input.contact,
        stiffness,
        force: input.finger.force,
        mode: input.finger.contact.mode,
        friction: input.finger.contact.friction,
    };
    let cf = closed_form(&st, &input.object);
    // q0 as placed: the chain's joint values, a locator's virtual joints at 0.
    let q0 = match input.kin.q.as_slice() {
        &[a, b] => Vec2::new(a, b),
        _ => Vec2::repeat(f64::NAN),
    };
    set_pair(&mut out.tau, cf.tau);
    set_pair(&mut out.q_c, cf.q_c);
    set_pair(&mut out.q_rest, q0 - cf.q_c);
    out.status = cf.status;
    out.g = cf.g;
    out.h = cf.h;
    out.u_alpha = cf.u_alpha;
    out.u_alpha_alpha = cf.u_alpha_alpha;
    let sliding = st.mode == ContactMode::Sliding;
    out.internal_dof = usize::from(sliding);
    out.internal_stable = match cf.status {
        Status::Singular | Status::InvalidCurvature => None,
        Status::FingerUnstable => Some(false),
        _ => Some(true),
    };
    out.reduced_min = if sliding { cf.u_alpha_alpha } else { None };
}

/// `v = [x.x, x.y]`, in place.
#[inline]
fn set_pair(v: &mut Vec<f64>, x: Vec2) {
    if let [a, b] = &mut v[..] {
        (*a, *b) = (x.x, x.y);
    } else {
        v.clear();
        v.extend_from_slice(&[x.x, x.y]);
    }
}

/// The closed-form wrench and stiffness of one two-joint finger, with its checks.
fn closed_form(st: &FingerState, object: &Pose) -> ClosedForm {
    let c = &st.contact;
    let f = st.force;
    let j_lf = st.kin.jacobian(c.p);
    let tau = j_lf.transpose() * f;
    let q_c = st
        .stiffness
        .try_inverse()
        .map_or(Vec2::repeat(f64::NAN), |s| s * tau);
    let g = wrench_map(object, c.p - object.p) * f;
    let mut out = ClosedForm {
        status: Status::Ok,
        tau,
        q_c,
        g,
        h: None,
        u_alpha: None,
        u_alpha_alpha: None,
    };
    // |f| by hypot: f.norm() squares, and a force below 1e-154 N squared to a subnormal or 0
    // (|f| = 0 read a normal force of 1e-170 N as `force_not_normal`).
    let f_norm = f.x.hypot(f.y);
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
            // G^fs = U_ε (Eq. 31), equal to W_Lf f when the force is normal; with α relaxed
            // (`reduced_gradient`) where α has an equilibrium (U_αα > 0).
            out.g = terms.grad.fixed_rows::<3>(0).into_owned();
            if u_aa <= U_AA_TOL * terms.u_aa_scale {
                out.status = Status::FingerUnstable;
            } else {
                out.g = terms.reduced_gradient();
                if f.dot(&c.t()).abs() > FORCE_TOL * f_norm {
                    out.status = Status::ForceNotNormal;
                }
            }
            // H as computed, finite or not: an overflow is the point's `invalid_input` (the
            // check of every output), never an `ok` without H.
            if out.status != Status::ForceNotNormal && u_aa != 0.0 {
                out.h = Some(terms.h());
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
