//! The independent exact route: the potential energy of the displaced grasp, with each
//! finger's internal degrees of freedom settled numerically, then differentiated numerically
//! (`docs/conventions.md#the-analytic-and-the-exact-route`). One route for fingers of any number
//! n ≥ 2 of joints.
//!
//! For a small object displacement ε (initial object frame, Eq. 10) each finger's
//! constrained equilibrium is solved: two "dependent" joints (the pair with the best
//! conditioned 2×2 block of the constraint Jacobian at the grasp) follow from the two contact
//! equations by Newton's method for given values of the free unknowns u (the other n − 2
//! joints, and for sliding the contact location α_o); then u is the stationary point of the
//! spring energy `e(u) = τᵀ d + ½ dᵀ S d` (Eq. 21, d = q − q0), found by Newton's method on
//! fourth-order central differences of e at two steps, extrapolated. The contact constraints:
//! * rolling: `α_o = (Σ_{revolute j} d_j − ζ)/(κo + κf)`, `α_f = −α_o`,
//!   `p_Cf(q, α_f) = p_Co(ε, α_o)` (Eqs. 11, 15, 38–39, exact);
//! * sliding: `p_kf(q) = p_Co(ε, α_o) + r_f ^bR_Co u1` (Eq. 18), α_o where the energy is
//!   stationary (Eq. 27).
//!
//! Both sides of the contact equations are displacements from the initial grasp, where the
//! contact closes, each a sum of small terms (a `Moved` frame: the chain walked joint by
//! joint, Eqs. 6–7, from its initial values and the object by Eq. 10). Their rounding is then
//! relative to the motion, not to the lengths: placed points of a fingertip of 100 m on links
//! of 3 cm carry 1e-14 m of rounding, which a nearly aligned joint pair turns into joint angles
//! noisy at 1e-12 rad, far more than the steps such a grasp needs can difference.
//!
//! The energy is `U(ε) = Σ U_i + U_g` with `U_g = −m g·Δp_g` (`docs/conventions.md#gravity`).
//! The torques τ come from a numerical derivative of the same displacements; G and H of the
//! summed energy from central differences with Ridders' extrapolation (`ridders`; with a
//! finger near a singularity, checked against the differences of the steps below its bend
//! alone, [`AGREEMENT`]). Nothing here uses the kinematics or the derivative code of the
//! analytic routes: it shares only the joints' description, the base placement and the
//! contact frames at the grasp. Units: m, rad, N.
//!
//! **For the wiring:** [`exact_stiffness`] gives the G, H of a model [`Grasp`] (its forces
//! set; what `analyze --verify` compares with; one finger's G_i, H_i are those of a grasp of
//! that finger alone without mass); [`max_rel_diff`] the figure `--verify` reports.

use crate::math::geometry::{arc_frame, arc_offset, perp, rot, Mat3, Pose, Vec2, Vec3};
use crate::mechanics::chain::{Chain, JointType};
use crate::mechanics::contact::ContactMode;
use crate::model::{Finger, Grasp};
use nalgebra::{DMatrix, DVector, Matrix2};
use thiserror::Error;

/// Why the exact route could not evaluate a finger or a grasp.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ExactError {
    /// κo + κf ≤ 0 at a contact: the constraint has no meaning.
    #[error("finger {finger}: κo + κf = {sum} ≤ 0")]
    Curvature {
        /// Finger index.
        finger: usize,
        /// κo + κf.
        sum: f64,
    },
    /// No two joints can follow the contact (the constraint Jacobian has rank < 2).
    #[error("finger {finger}: the contact constraint Jacobian is singular")]
    Singular {
        /// Finger index.
        finger: usize,
    },
    /// A finger's fixed base does not put its fingertip on its contact.
    #[error("finger {finger}: its base cannot be placed at the contact")]
    Placement {
        /// Finger index.
        finger: usize,
    },
    /// A finger's tip radius or joint stiffness cannot be used: 1/tip_radius is not positive
    /// and finite, or no n×n joint stiffness is given for it.
    #[error("finger {finger}: its tip radius or joint stiffness cannot be used")]
    Input {
        /// Finger index.
        finger: usize,
    },
    /// A finger with more joints than the exact route takes ([`MAX_EXACT_JOINTS`]): its
    /// numerical Hessians over the n − 2 free joints cost ~n³ energy evaluations per step.
    #[error(
        "finger {finger}: {joints} joints; the exact route checks fingers of at most {max} joints"
    )]
    TooManyJoints {
        /// Finger index.
        finger: usize,
        /// Its joints.
        joints: usize,
        /// [`MAX_EXACT_JOINTS`].
        max: usize,
    },
    /// Newton's method did not converge on the finger's equilibrium.
    #[error("finger {finger}: the constrained equilibrium did not converge at ε = {eps:?}")]
    NoConvergence {
        /// Finger index.
        finger: usize,
        /// The displacement.
        eps: [f64; 3],
    },
    /// The differences of the energy did not settle to [`RESOLUTION`] of H: rounding swamps
    /// them before the steps are short enough (a finger very near a singularity, nearly
    /// straight, follows the contact by joint motions that amplify the rounding of its
    /// contact equations).
    #[error("the exact energy resolves H only to {estimate:.1e} of its largest entry here (at most {RESOLUTION:e} is a check): a finger near a singularity amplifies rounding")]
    Unresolved {
        /// Ridders' error estimate of H over its largest entry.
        estimate: f64,
    },
}

/// The error estimate of H, over its largest entry, above which the exact route reports
/// [`ExactError::Unresolved`] for a grasp with a finger near a singularity (its steps set by
/// that nearness), rather than an H. (Ridders' estimate can be optimistic there: before the
/// tableau stopped at its first rise, two of 1,600 random two-finger grasps with one finger
/// 1e-4…5e-2 rad from straight differed from the analytic H by more than this, up to 7.5e-6,
/// where the analytic H equals an independent 70-digit evaluation to 1e-15; now all of them
/// are resolved, to 9.2e-8 at worst. Elsewhere the estimate is pessimistic, so it decides
/// nothing for other grasps.)
pub const RESOLUTION: f64 = 1e-6;

/// How far apart (over H's largest entry) the differences from all steps and those from the
/// steps below the bend may be for a grasp with a finger near a singularity to count as
/// resolved (see [`exact_stiffness`]). Below the bend rounding is larger: on the random n-joint
/// grasps of the tests the two were up to 1.1e-5 apart where the first agreed with the analytic
/// H to 1e-6; on the grasp that needed the check 1.9e-2 (the first 1.4e-1 off the analytic H).
pub const AGREEMENT: f64 = 1e-4;

/// The most joints of a finger the exact route evaluates: with 16 an `analyze --verify` takes a
/// few seconds, with 40 minutes (the free joints' Hessians are numerical).
pub const MAX_EXACT_JOINTS: usize = 16;

/// One finger prepared for energy evaluations.
struct ExactFinger {
    body: ExactBody,
    q0: Vec<f64>,
    revolute: Vec<bool>,
    lf_in_last: Pose,
    lo_in_object: Pose,
    object0: Pose,
    kappa_o: f64,
    kappa_f: f64,
    stiffness: DMatrix<f64>,
    tau: DVector<f64>,
    mode: ContactMode,
    /// The two joints solved from the contact equations.
    dependent: [usize; 2],
    /// The joints that are free unknowns.
    free: Vec<usize>,
    /// Smallest length of the finger and its contact (m).
    scale: f64,
    /// The shortest link or tip radius (m): where the steps in ε start.
    shortest: f64,
    /// The length over which the contact's kinematics bend (m): how far down they go.
    bend: f64,
    /// Largest lever arm of the contact about the object origin (m).
    lever: f64,
    /// Whether the chain's nearness to a singularity sets `bend` (see `new`).
    near_singular: bool,
}

/// What moves a finger's tip circle, as the exact route evaluates it.
#[derive(Clone, Debug)]
enum ExactBody {
    /// A chain on its base pose.
    Chain { chain: Chain, base: Pose },
    /// A locator: its tip circle translates by `q₁ n + q₂ t` from `rest` (the frame of the
    /// tip-circle centre at the grasp, x axis along the object's outward normal n) and does not
    /// turn (the paper's prismatic model). Its energy is the two springs'.
    Locator { rest: Pose },
}

/// A frame moved a little from a reference pose: its origin at `base.p + shift`, its axes
/// those of `base` turned by `turn`. Points are taken as their displacement from their place
/// in the initial grasp, a sum of small terms (`(Rot(t) − I) v` by [`rot_minus_identity`],
/// never a difference of two placed points; see the module header for why).
#[derive(Clone, Copy, Debug)]
struct Moved {
    /// The pose in the initial grasp.
    base: Pose,
    /// The rotation since (rad).
    turn: f64,
    /// The origin's displacement since (m, in the parent frame).
    shift: Vec2,
}

impl Moved {
    /// A frame at its reference pose.
    fn at_rest(base: Pose) -> Self {
        Moved {
            base,
            turn: 0.0,
            shift: Vec2::zeros(),
        }
    }

    /// The displacement of the point at `v + dv` in this frame from its reference place
    /// `base.apply(v)` (`dv` the point's own motion in the frame, 0 for a fixed point).
    fn displacement(&self, v: Vec2, dv: Vec2) -> Vec2 {
        self.shift
            + self
                .base
                .apply_dir(rot_minus_identity(self.turn, v) + rot(self.turn) * dv)
    }

    /// `self · fixed`: the frame at the fixed pose `fixed` in this one.
    fn then(&self, fixed: &Pose) -> Moved {
        Moved {
            base: self.base.compose(fixed),
            turn: self.turn,
            shift: self.displacement(fixed.p, Vec2::zeros()),
        }
    }

    /// `self · small`: the frame at a pose `small` in this one that is the identity in the
    /// reference (a contact frame moved along its surface, Eq. 12).
    fn carried(&self, small: &Pose) -> Moved {
        Moved {
            base: self.base,
            turn: self.turn + small.theta(),
            shift: self.displacement(Vec2::zeros(), small.p),
        }
    }
}

impl ExactBody {
    /// The frame the fingertip is fixed in, at joint deviations `d` from the grasp, as an
    /// increment from its reference pose (the chain at its initial joint values, Eqs. 6–7).
    fn moved(&self, d: &[f64]) -> Moved {
        match self {
            ExactBody::Chain { chain, base } => {
                let mut m = Moved::at_rest(*base);
                for (joint, &dj) in chain.joints().iter().zip(d) {
                    m = m.then(&joint.offset);
                    match joint.kind {
                        JointType::Revolute => {
                            m = m.then(&Pose::rot(joint.q));
                            m.turn += dj;
                        }
                        JointType::Prismatic => {
                            m = m.then(&Pose::trans(Vec2::new(joint.q, 0.0)));
                            m.shift = m.displacement(Vec2::zeros(), Vec2::new(dj, 0.0));
                        }
                    }
                }
                m
            }
            ExactBody::Locator { rest } => {
                let n = rest.x_axis();
                Moved {
                    base: *rest,
                    turn: 0.0,
                    shift: n * d[0] + perp(n) * d[1],
                }
            }
        }
    }

    /// The tip-circle centre in the frame [`ExactBody::moved`] gives.
    fn tip(&self) -> Vec2 {
        match self {
            ExactBody::Chain { chain, .. } => chain.tip(),
            ExactBody::Locator { .. } => Vec2::zeros(),
        }
    }
}

/// Solves `r(v) = 0` for a 2-vector by Newton's method with a numerical Jacobian, from
/// `v = 0`; `unit` is the size of a unit of each component (1 for an angle in rad, the
/// finger's length scale for a length in m), the scale of the differences and of the
/// convergence test. Each step is halved until it lowers |r| (a nearly singular Jacobian, a
/// nearly straight finger, makes the full step overshoot into a region without solution).
/// The residuals are increments (see [`Moved`]), so their rounding is relative to v: once the
/// full step is below 1e-9 of v (the rounding amplified by the Jacobian's condition) it takes
/// that step if it lowers |r| and ends; where no step lowers |r| there is no solution.
fn newton2(mut r: impl FnMut(Vec2) -> Vec2, unit: Vec2) -> Option<Vec2> {
    let scaled = |v: Vec2| v.component_div(&unit).norm();
    let mut v = Vec2::zeros();
    let mut r0 = r(v);
    // A NaN residual (a step out of the kinematics' domain) is no decrease either.
    let lower = |a: f64, b: f64| a.partial_cmp(&b) == Some(std::cmp::Ordering::Less);
    for _ in 0..60 {
        // Differences on the scale of v itself, down to 1e-12 of a unit: the contact equations
        // of a nearly aligned pair of joints bend on a short length (a fixed 1e-7 rad left a
        // fingertip of 1e4 m on links of 3 cm with an exact H 5e-7 off the analytic one,
        // 1e-11 with these).
        let h = (1e-6 * scaled(v)).clamp(1e-12, 1e-7);
        let mut jac = Matrix2::zeros();
        for j in 0..2 {
            let mut dv = Vec2::zeros();
            dv[j] = h * unit[j];
            let d = (r(v + dv) - r(v - dv)) / (2.0 * dv[j]);
            jac[(0, j)] = d.x;
            jac[(1, j)] = d.y;
        }
        let inv = jac.try_inverse()?;
        let full = inv * r0;
        let (full_size, size) = (scaled(full), scaled(v));
        if !full_size.is_finite() {
            return None;
        }
        // The contact followed by more than two units (rad, or the finger's length scale)
        // is another branch of the contact equations, not the grasp displaced by a small ε:
        // a step of 2 m on fingertips of 100 m took one, and its smooth energy gave an H_ζζ
        // of 6.2e5 for 0.09, estimated to 5e-8. Such a step cannot be evaluated.
        if size > 2.0 {
            return None;
        }
        if full_size <= 1e-9 * size {
            // Within the rounding amplified by the Jacobian's condition: one more step, taken
            // if it lowers |r| (with no search: a search there follows the noise).
            let next = v - full;
            return Some(if lower(r(next).norm(), r0.norm()) {
                next
            } else {
                v
            });
        }
        let mut t = 1.0;
        let mut next = v - full;
        let mut r_next = r(next);
        while !lower(r_next.norm(), r0.norm()) && t > 1e-6 {
            t *= 0.5;
            next = v - full * t;
            r_next = r(next);
        }
        if !lower(r_next.norm(), r0.norm()) {
            // No step lowers |r|: there is no solution there.
            return None;
        }
        v = next;
        r0 = r_next;
    }
    None
}

impl ExactFinger {
    /// Prepares finger `index` of a grasp whose object is at `object0`, with the joint
    /// stiffness `stiffness`.
    fn new(
        finger: &Finger,
        object0: Pose,
        stiffness: &DMatrix<f64>,
        index: usize,
    ) -> Result<Self, ExactError> {
        let n = finger.joint_count();
        if n > MAX_EXACT_JOINTS {
            return Err(ExactError::TooManyJoints {
                finger: index,
                joints: n,
                max: MAX_EXACT_JOINTS,
            });
        }
        let c = finger.contact_frame(&object0);
        if !(c.kappa_f > 0.0 && c.kappa_f.is_finite()) || stiffness.shape() != (n, n) {
            return Err(ExactError::Input { finger: index });
        }
        if c.kappa_o + c.kappa_f <= 0.0 {
            return Err(ExactError::Curvature {
                finger: index,
                sum: c.kappa_o + c.kappa_f,
            });
        }
        let base = finger
            .base_pose(&c)
            .map_err(|_| ExactError::Placement { finger: index })?;
        let (body, q0, revolute): (_, Vec<f64>, Vec<bool>) = match finger.chain() {
            Some(chain) => (
                ExactBody::Chain {
                    chain: chain.clone(),
                    base,
                },
                chain.q().collect(),
                (0..n).map(|j| chain.is_revolute(j)).collect(),
            ),
            None => (
                ExactBody::Locator {
                    rest: Pose::with_axis(c.p_kf(), c.theta, c.n),
                },
                vec![0.0; 2],
                vec![false; 2],
            ),
        };
        let last = body.moved(&vec![0.0; n]).base;
        let lf_in_last = last.inverse().compose(&c.finger_frame());
        let lo_b = Pose::with_axis(c.p, c.theta, c.n);
        let r_f = 1.0 / c.kappa_f;
        let mut scale = r_f.min(1.0 / (c.kappa_o + c.kappa_f));
        if c.kappa_o != 0.0 {
            scale = scale.min(1.0 / c.kappa_o.abs());
        }
        // The length over which the contact's kinematics bend, for the steps in ε: the tip
        // radius, shrunk where the surfaces nearly conform. Rolling, the contact's arc angles on
        // the object and the fingertip are Δφ·κo/(κo + κf) and Δφ·κf/(κo + κf) (Eqs. 38–39);
        // sliding, the tip centre runs on the offset curve of radius |1/κo + 1/κf| =
        // r_f·|κo + κf|/|κo|. A concave object of nearly the tip's radius (κo + κf → 0⁺) makes
        // both large for tiny motions; a sharp edge (κo → ∞) does not, as it neither rolls far
        // nor bends the offset curve (`scale`'s 1/κo made the steps in ε of an edge so short
        // that rounding swamped the differences: 5e-2 at κo = 1e6).
        let conform = (c.kappa_o + c.kappa_f) / c.kappa_o.abs().max(c.kappa_f);
        let mut reach = r_f;
        if let Some(chain) = finger.chain() {
            // Offsets far below the chain's longest (a tip offset of 5e-15 m, say) bend
            // nothing: as step scales they only bring rounding in.
            let longest = chain
                .joints()
                .iter()
                .map(|j| j.offset.p.norm())
                .chain(std::iter::once(chain.tip().norm()))
                .fold(r_f, f64::max);
            let lengths = chain.joints().iter().map(|j| j.offset.p.norm());
            for l in lengths.chain(std::iter::once(chain.tip().norm())) {
                if l > 1e-3 * longest {
                    scale = scale.min(l);
                    reach = reach.min(l);
                }
            }
        }
        let lever = (lo_b.p - object0.p)
            .norm()
            .max((lo_b.p + lo_b.x_axis() * r_f - object0.p).norm());
        let mut prepared = ExactFinger {
            revolute,
            body,
            q0,
            lf_in_last,
            lo_in_object: Pose::oriented(finger.contact.point, finger.contact.normal),
            object0,
            kappa_o: c.kappa_o,
            kappa_f: c.kappa_f,
            stiffness: stiffness.clone(),
            tau: DVector::zeros(n),
            mode: finger.contact.mode,
            dependent: [0, 1],
            free: Vec::new(),
            scale,
            shortest: reach,
            bend: reach.min(r_f * conform),
            lever,
            near_singular: false,
        };
        // τ = J_Lfᵀ f with J_Lf from central differences of the kinematics (one Richardson
        // step), and the dependent pair from the constraint Jacobian, likewise numerical.
        let jac_of = |point: &dyn Fn(&[f64]) -> Vec2| {
            let mut m = nalgebra::Matrix2xX::zeros(n);
            for j in 0..n {
                let h = 1e-3 * if prepared.revolute[j] { 1.0 } else { scale };
                let diff = |h: f64| {
                    let mut d = vec![0.0; n];
                    d[j] = h;
                    let p = point(&d);
                    d[j] = -h;
                    (p - point(&d)) / (2.0 * h)
                };
                let col = (diff(h / 2.0) * 4.0 - diff(h)) / 3.0;
                m[(0, j)] = col.x;
                m[(1, j)] = col.y;
            }
            m
        };
        let j_lf = jac_of(&|d: &[f64]| prepared.lf(d).shift);
        let j_c = jac_of(&|d: &[f64]| prepared.residual(d, 0.0, &Vec3::zeros()));
        prepared.tau = j_lf.transpose() * finger.force;
        let (mut best, mut pair) = (0.0, [0, 1]);
        for a in 0..n {
            for b in a + 1..n {
                let det = (j_c[(0, a)] * j_c[(1, b)] - j_c[(0, b)] * j_c[(1, a)]).abs();
                if det > best {
                    (best, pair) = (det, [a, b]);
                }
            }
        }
        let size = j_c.amax();
        if best.is_nan() || best <= 1e-10 * size * size {
            return Err(ExactError::Singular { finger: index });
        }
        prepared.dependent = pair;
        prepared.free = (0..n).filter(|j| !pair.contains(j)).collect();
        if let Some(chain) = finger.chain() {
            // A chain near a singularity (nearly straight, say) follows the contact by large
            // joint motions: the solution of the contact equations bends on the length
            // σ_min²/L, σ_min the smallest singular value of the dependent pair's block (a
            // prismatic column in units of L, the chain's length) and L the most any joint's
            // second derivative can turn it; the tip leaves reach after a few such lengths.
            // A 2R finger at q2 = 0.03 rad bends on ~4 µm (its stiffness along the finger
            // ~1e7 N/m), one at q2 = −0.007 leaves reach after 0.85 µm: steps of 2e-2 of
            // the tip radius on eight halvings gave its H_xx 38 % off, or no convergence.
            let length = chain
                .joints()
                .iter()
                .map(|j| j.offset.p.norm())
                .sum::<f64>()
                + chain.tip().norm()
                + r_f;
            let column = |j: usize| {
                let unit = if prepared.revolute[j] { 1.0 } else { length };
                Vec2::new(j_c[(0, j)], j_c[(1, j)]) * unit
            };
            let block = Matrix2::from_columns(&[column(pair[0]), column(pair[1])]);
            let smin = block.singular_values().min();
            let straight = smin * smin / length;
            if straight.is_finite() && straight > 0.0 {
                prepared.near_singular = straight < prepared.bend;
                prepared.bend = prepared.bend.min(straight);
                // The free unknowns' steps too: moving the contact along the surface by
                // more than this may leave the reach (by 0.85 µm at q2 = −0.007 rad).
                prepared.scale = prepared.scale.min(straight);
            }
        }
        Ok(prepared)
    }

    /// The finger's contact frame Σlf at joint deviations `d`.
    fn lf(&self, d: &[f64]) -> Moved {
        self.body.moved(d).then(&self.lf_in_last)
    }

    /// The contact equations at deviations d (and α_o when sliding), the object displaced by
    /// ε: the displacement of the finger's contact point (rolling) or tip-circle centre
    /// (sliding) minus that of its place on the object, both from the initial grasp, where
    /// the two coincide.
    fn residual(&self, d: &[f64], alpha: f64, eps: &Vec3) -> Vec2 {
        let object = Moved {
            base: self.object0,
            turn: eps.z,
            shift: self.object0.apply_dir(Vec2::new(eps.x, eps.y)),
        };
        let lo = object.then(&self.lo_in_object);
        match self.mode {
            ContactMode::Rolling => {
                let turn: f64 = d
                    .iter()
                    .zip(&self.revolute)
                    .filter(|(_, r)| **r)
                    .map(|(d, _)| d)
                    .sum();
                let alpha_o = (turn - eps.z) / (self.kappa_o + self.kappa_f);
                let p_co = lo.displacement(Vec2::zeros(), arc_offset(self.kappa_o, alpha_o));
                let p_cf = self
                    .lf(d)
                    .displacement(Vec2::zeros(), arc_offset(self.kappa_f, -alpha_o));
                p_cf - p_co
            }
            ContactMode::Sliding => {
                let target = lo
                    .carried(&arc_frame(self.kappa_o, alpha))
                    .displacement(Vec2::new(1.0 / self.kappa_f, 0.0), Vec2::zeros());
                self.body
                    .moved(d)
                    .displacement(self.body.tip(), Vec2::zeros())
                    - target
            }
        }
    }

    fn spring(&self, d: &[f64]) -> f64 {
        let d = DVector::from_column_slice(d);
        self.tau.dot(&d) + 0.5 * d.dot(&(&self.stiffness * &d))
    }

    /// The energy for free unknowns `u` (free joints, then α_o when sliding), the dependent
    /// joints solved from the contact equations.
    fn energy_at(&self, u: &[f64], eps: &Vec3) -> Option<f64> {
        let n = self.q0.len();
        let mut d = vec![0.0; n];
        for (k, &j) in self.free.iter().enumerate() {
            d[j] = u[k];
        }
        let alpha = if self.mode == ContactMode::Sliding {
            u[self.free.len()]
        } else {
            0.0
        };
        let [a, b] = self.dependent;
        let unit = |j: usize| if self.revolute[j] { 1.0 } else { self.scale };
        let v = newton2(
            |v| {
                let mut dd = d.clone();
                dd[a] = v.x;
                dd[b] = v.y;
                self.residual(&dd, alpha, eps)
            },
            Vec2::new(unit(a), unit(b)),
        )?;
        d[a] = v.x;
        d[b] = v.y;
        Some(self.spring(&d))
    }

    /// `U_i(ε) − U_i(0)`: the energy with the internal unknowns at their stationary point.
    fn energy(&self, eps: &Vec3) -> Option<f64> {
        let k = self.free.len() + usize::from(self.mode == ContactMode::Sliding);
        let mut u = vec![0.0; k];
        if k == 0 {
            return self.energy_at(&u, eps);
        }
        // Steps of the free unknowns: rad for a revolute joint, m for a prismatic one and α.
        let step: Vec<f64> = (0..k)
            .map(|i| {
                let length = i >= self.free.len() || !self.revolute[self.free[i]];
                1e-3 * if length { self.scale } else { 1.0 }
            })
            .collect();
        let cap: Vec<f64> = step.iter().map(|s| 100.0 * s).collect();
        let e = |u: &[f64]| self.energy_at(u, eps);
        let mut last = f64::INFINITY;
        let mut e0 = e(&u)?;
        for _ in 0..50 {
            let mut grad = DVector::zeros(k);
            let mut hess = DMatrix::zeros(k, k);
            let shifted = |i: usize, si: f64, j: usize, sj: f64| {
                let mut v = u.clone();
                v[i] += si * step[i];
                v[j] += sj * step[j];
                e(&v)
            };
            for i in 0..k {
                let (p1, m1) = (shifted(i, 1.0, i, 0.0)?, shifted(i, -1.0, i, 0.0)?);
                let (p2, m2) = (shifted(i, 2.0, i, 0.0)?, shifted(i, -2.0, i, 0.0)?);
                let (ph, mh) = (shifted(i, 0.5, i, 0.0)?, shifted(i, -0.5, i, 0.0)?);
                // Fourth-order gradients at steps s and s/2, extrapolated (error ∝ s⁶).
                let coarse = (8.0 * (p1 - m1) - (p2 - m2)) / (12.0 * step[i]);
                let fine = (8.0 * (ph - mh) - (p1 - m1)) / (6.0 * step[i]);
                grad[i] = (16.0 * fine - coarse) / 15.0;
                hess[(i, i)] =
                    (-(p2 + m2) + 16.0 * (p1 + m1) - 30.0 * e0) / (12.0 * step[i] * step[i]);
                for j in 0..i {
                    let pp = shifted(i, 1.0, j, 1.0)?;
                    let pm = shifted(i, 1.0, j, -1.0)?;
                    let mp = shifted(i, -1.0, j, 1.0)?;
                    let mm = shifted(i, -1.0, j, -1.0)?;
                    let v = (pp - pm - mp + mm) / (4.0 * step[i] * step[j]);
                    hess[(i, j)] = v;
                    hess[(j, i)] = v;
                }
            }
            let delta = hess.lu().solve(&grad)?;
            // The energy Newton's step would still gain, against the rounding of e itself: on a
            // flat energy (a sliding finger near its limit of stability, U_αα small) the
            // step's noise stays large although no digit of e changes any more.
            let gain = 0.5 * grad.dot(&delta).abs();
            let mut s: Vec<f64> = (0..k).map(|i| delta[i].clamp(-cap[i], cap[i])).collect();
            if s.iter().any(|s| !s.is_finite()) {
                return None;
            }
            // Newton's step, halved until the contact equations have a solution there: a
            // nearly straight finger reaches the offset curve of a convex object only for
            // contact locations within ~√(spare reach · radius) (0.2 mm for a 2R finger at
            // q2 = 0.03 rad on a 6 mm radius), less than the step's cap.
            let mut halvings = 0;
            let (next, e_next) = loop {
                let trial: Vec<f64> = u.iter().zip(&s).map(|(u, s)| u - s).collect();
                if let Some(v) = e(&trial) {
                    break (trial, v);
                }
                halvings += 1;
                if halvings > 40 {
                    return None;
                }
                s.iter_mut().for_each(|s| *s *= 0.5);
            };
            let size = (0..k).map(|i| s[i].abs() / step[i]).fold(0.0, f64::max);
            u = next;
            e0 = e_next;
            // Converged: Newton's step fell below 1e-10 of the difference step, or below
            // 1e-3 of it and stopped shrinking (the rounding noise of the gradient; the
            // energy's error is of second order in it: ½ U_αα (1e-3·step)²). A nearly
            // straight finger amplifies the rounding of its contact equations by 1/σ_min:
            // at q2 = 0.03 rad its steps stalled at 1e-5 of the difference step.
            if halvings == 0
                && (size <= 1e-10
                    || (size <= 1e-3 && size >= 0.5 * last)
                    || gain <= 1e-15 * e0.abs())
            {
                return Some(e0).filter(|v| v.is_finite());
            }
            last = size;
        }
        None
    }
}

/// `(Rot(t) − I) v`, accurate for small t.
fn rot_minus_identity(t: f64, v: Vec2) -> Vec2 {
    let c1 = -2.0 * (0.5 * t).sin().powi(2);
    let s = t.sin();
    Vec2::new(c1 * v.x - s * v.y, s * v.x + c1 * v.y)
}

/// The exact-energy G, H of a model grasp (its forces set), fingers of any number of joints,
/// with the joint stiffness the analysis used (`joint_stiffness[i]` for finger i: n×n, given
/// or by design) and gravity `U_g = −m g·Δp_g` (`docs/conventions.md#gravity`).
pub fn exact_stiffness(
    grasp: &Grasp,
    joint_stiffness: &[DMatrix<f64>],
) -> Result<(Vec3, Mat3), ExactError> {
    let object0 = grasp.object.pose;
    let mut prepared = Vec::with_capacity(grasp.fingers.len());
    let (mut ell, mut bend, mut rho) = (f64::INFINITY, f64::INFINITY, 0.0f64);
    for (i, finger) in grasp.fingers.iter().enumerate() {
        let s = joint_stiffness
            .get(i)
            .ok_or(ExactError::Input { finger: i })?;
        let f = ExactFinger::new(finger, object0, s, i)?;
        ell = ell.min(f.shortest);
        bend = bend.min(f.bend);
        rho = rho.max(f.lever);
        prepared.push(f);
    }
    let (weight, com) = (grasp.object.weight(), grasp.object.com);
    // The centre of gravity's lever arm only where there is a weight (a massless object's com
    // does not enter the energy; `com = [1e6, 0]` made the rotation steps vanish).
    if weight.norm() > 0.0 {
        rho = rho.max(com.norm());
    }
    rho = rho.max(ell);
    let energy = |eps: &Vec3| -> Result<f64, ExactError> {
        let mut u = 0.0;
        for (i, f) in prepared.iter().enumerate() {
            u += f.energy(eps).ok_or(ExactError::NoConvergence {
                finger: i,
                eps: [eps.x, eps.y, eps.z],
            })?;
        }
        // U_g = −m g·(p_g(ε) − p_g(0)), p_g(ε) − p_g(0) = R_o (x + (Rot ζ − I) ^o p_g).
        let dp = object0.apply_dir(Vec2::new(eps.x, eps.y) + rot_minus_identity(eps.z, com));
        Ok(u - weight.dot(&dp))
    };
    let no_convergence = ExactError::NoConvergence {
        finger: 0,
        eps: [0.0; 3],
    };
    let near_singular = prepared.iter().any(|f| f.near_singular);
    let (g, h, error) = ridders(&energy, ell, bend, rho, no_convergence.clone(), false)?;
    let estimate = error / h.amax();
    if near_singular {
        if estimate > RESOLUTION {
            return Err(ExactError::Unresolved { estimate });
        }
        // The same differences from the steps below the bend only. Above it a nearly straight
        // finger's energy can be another smooth function, whose differences agree with each
        // other (an optimistic error estimate) on a wrong second derivative: a sliding finger
        // at q2 = 0.0024 rad (bending on 17 nm) beside a stiff rolling one gave H_xx 1.2e5 N/m
        // too large, estimated to 2e-7 of H. Where the two disagree, H is not resolved.
        // (The energy fails only by not converging: such steps cannot confirm H either.)
        let apart = ridders(&energy, ell, bend, rho, no_convergence, true)
            .map_or(f64::INFINITY, |(_, hb, _)| (hb - h).amax() / h.amax());
        if apart.is_nan() || apart > AGREEMENT {
            return Err(ExactError::Unresolved {
                estimate: apart.max(estimate),
            });
        }
    }
    Ok((g, h))
}

/// G and H of an energy function of ε by central differences at steps `h_k = h_0/2^k` with a
/// Richardson (Neville) tableau per entry, keeping the estimate with the smallest error
/// estimate (Ridders' method); `ell` is the length scale (m) where the steps start, `bend` the
/// shortest length on which the contact's kinematics bend (m), `rho` the lever arm (m) that
/// turns it into a rotation step; with `below_bend` only the steps at or below 2e-2·bend are
/// taken (none where the 9 + log2(ell/bend) levels, at most 60, do not reach it). A step
/// whose energy cannot be evaluated (a constraint that does not converge that far from the
/// initial grasp) starts the tableau lower, and ends it one level lower too (at most 60
/// levels in all); where no entry could be estimated, the last such error (or
/// `no_convergence`) is returned. Also returns the largest error estimate of an
/// entry of H.
fn ridders<E>(
    energy: &dyn Fn(&Vec3) -> Result<f64, E>,
    ell: f64,
    bend: f64,
    rho: f64,
    no_convergence: E,
    below_bend: bool,
) -> Result<(Vec3, Mat3, f64), E> {
    // Nine halvings below 2e-2·ell, more where the contact bends on a shorter length, down to
    // 2e-2·bend/2⁸ (at most 60 levels).
    let extra = if bend < ell {
        (ell / bend).log2().ceil()
    } else {
        0.0
    };
    const MAX_LEVELS: usize = 60;
    let levels = 9 + extra.min((MAX_LEVELS - 9) as f64) as usize;
    let central = |base_step: f64| -> Result<[f64; 9], E> {
        let steps = Vec3::new(base_step, base_step, base_step / rho);
        let at = |k: usize, sk: f64, l: usize, sl: f64| {
            let mut e = Vec3::zeros();
            e[k] += sk * steps[k];
            e[l] += sl * steps[l];
            e
        };
        let mut d = [0.0; 9]; // G_x, G_y, G_ζ, H_xx, H_yy, H_ζζ, H_xy, H_xζ, H_yζ
        for k in 0..3 {
            let up = energy(&at(k, 1.0, k, 0.0))?;
            let um = energy(&at(k, -1.0, k, 0.0))?;
            d[k] = (up - um) / (2.0 * steps[k]);
            d[3 + k] = (up + um) / (steps[k] * steps[k]); // U(0) = 0
        }
        for (slot, (k, l)) in [(0, 1), (0, 2), (1, 2)].into_iter().enumerate() {
            let pp = energy(&at(k, 1.0, l, 1.0))?;
            let pm = energy(&at(k, 1.0, l, -1.0))?;
            let mp = energy(&at(k, -1.0, l, 1.0))?;
            let mm = energy(&at(k, -1.0, l, -1.0))?;
            d[6 + slot] = (pp - pm - mp + mm) / (4.0 * steps[k] * steps[l]);
        }
        Ok(d)
    };
    let h0 = 2e-2 * ell;
    let mut best = [f64::NAN; 9];
    let mut best_err = [f64::INFINITY; 9];
    // Levels since an entry's error estimate last improved, counted where the steps are below
    // 2e-2·bend (above, the differences may still be settling on the bend): after STALE of
    // them the entry is final (Ridders' rule: once rounding takes over, the error only grows;
    // on the levels far below, two noisy differences can agree by chance, which gave a nearly
    // straight finger's H_yy 5.8e3 for −9.63 from a level 12 halvings below its best).
    const STALE: usize = 4;
    const SAFE: f64 = 2.0;
    let mut stale = [0usize; 9];
    let mut prev: Option<Vec<[f64; 9]>> = None;
    let mut last_error = None;
    let first = if below_bend {
        (0..levels)
            .find(|&l| h0 / 2f64.powi(l as i32) <= 2e-2 * bend)
            .unwrap_or(levels)
    } else {
        0
    };
    // A level whose energy cannot be evaluated before the first that can moves the end down
    // with it: the tableau keeps its levels (a sliding RPR finger whose first five levels left
    // its reach kept four, and H_xy 1.2e-8 off).
    let mut end = levels;
    for level in first.. {
        if level >= end || (prev.is_some() && stale.iter().all(|&s| s >= STALE)) {
            break;
        }
        let d0 = match central(h0 / 2f64.powi(level as i32)) {
            Ok(d) => d,
            Err(e) => {
                last_error = Some(e);
                if prev.is_some() {
                    break;
                }
                end = (end + 1).min(MAX_LEVELS);
                continue;
            }
        };
        let mut row = vec![d0];
        if let Some(p) = &prev {
            let mut factor = 4.0;
            let mut candidate = [(f64::INFINITY, f64::NAN); 9];
            for j in 1..=p.len() {
                let mut t = [0.0; 9];
                for q in 0..9 {
                    t[q] = (factor * row[j - 1][q] - p[j - 1][q]) / (factor - 1.0);
                    let err = (t[q] - row[j - 1][q]).abs().max((t[q] - p[j - 1][q]).abs());
                    if err < candidate[q].0 {
                        candidate[q] = (err, t[q]);
                    }
                }
                row.push(t);
                factor *= 4.0;
            }
            let settled = h0 / 2f64.powi(level as i32) <= 2e-2 * bend;
            let (newest, last) = (row[row.len() - 1], p[p.len() - 1]);
            for q in 0..9 {
                // Ridders' own rule (as Numerical Recipes' dfridr has it): where the steps are
                // settled, a newest diagonal that moves from the last by SAFE times the best
                // error says rounding has taken over, and the entry is final. (Deeper, two
                // noisy differences can agree by chance: a finger 1e-4 rad from straight,
                // settled at 1.6e-5 on H_xx = 2486.4267, took 2486.4081 with an "error" of
                // 4.5e-13 from level 30.)
                if settled
                    && best_err[q].is_finite()
                    && stale[q] < STALE
                    && (newest[q] - last[q]).abs() >= SAFE * best_err[q]
                {
                    stale[q] = STALE;
                    continue;
                }
                if stale[q] < STALE && candidate[q].0 < best_err[q] {
                    (best_err[q], best[q]) = candidate[q];
                    stale[q] = 0;
                } else if settled && best_err[q].is_finite() {
                    stale[q] += 1;
                }
            }
        }
        prev = Some(row);
    }
    if best.iter().any(|v| v.is_nan()) {
        return Err(last_error.unwrap_or(no_convergence));
    }
    let g = Vec3::new(best[0], best[1], best[2]);
    let h = Mat3::new(
        best[3], best[6], best[7], best[6], best[4], best[8], best[7], best[8], best[5],
    );
    let error = best_err[3..].iter().copied().fold(0.0, f64::max);
    Ok((g, h, error))
}

/// `max|H_a − H_e| / max|H_a|`, the figure `analyze --verify` reports.
pub fn max_rel_diff(analytic: &Mat3, exact: &Mat3) -> f64 {
    let scale = analytic.amax();
    (analytic - exact).amax() / if scale > 0.0 { scale } else { 1.0 }
}
