//! The exact route for fingers of any number of joints: the potential energy of the
//! displaced grasp, with each finger's internal degrees of freedom settled numerically, then
//! differentiated numerically (CONVENTIONS §3, in the spirit of [`super::exact`]).
//!
//! For a small object displacement ε (initial object frame, Eq. 10) each finger's
//! constrained equilibrium is solved: two "dependent" joints (the pair with the best
//! conditioned 2×2 block of the constraint Jacobian at the grasp) follow from the two contact
//! equations by Newton's method for given values of the free unknowns u (the other n − 2
//! joints, and for sliding the contact location α_o); then u is the stationary point of the
//! spring energy `e(u) = τᵀ d + ½ dᵀ S d` (Eq. 21, d = q − q0), found by Newton's method on
//! fourth-order central differences of e at two steps, extrapolated. The constraints are those of [`super::exact`]:
//! * rolling: `α_o = (Σ_{revolute j} d_j − ζ)/(κo + κf)`, `α_f = −α_o`,
//!   `p_Cf(q, α_f) = p_Co(ε, α_o)` (Eqs. 11, 15, 38–39, exact);
//! * sliding: `p_kf(q) = p_Co(ε, α_o) + r_f ^bR_Co u1` (Eq. 18).
//!
//! The torques τ come from a numerical derivative of the forward kinematics; G and H of the
//! summed energy from central differences with Ridders' extrapolation. Nothing here uses the
//! derivative code of [`super::stiffness_n`] or [`super::stiffness`]: it shares only the
//! forward kinematics ([`ChainN::forward`]) and the frames. Units: m, rad, N.
//!
//! **For the wiring:** [`exact_finger_n`] gives one finger's G_i, H_i; [`exact_grasp_n`] the
//! grasp's G, H with gravity; [`exact_grasp_model`] the same for a model
//! [`Grasp`] of two- and n-joint fingers (`analyze --verify` when a finger has n > 2 joints).

use crate::chain_n::ChainN;
use crate::contact::ContactMode;
use crate::geometry::{arc_frame, arc_offset, Mat3, Pose, Vec2, Vec3};
use crate::model::Grasp;
use crate::stiffness_n::{ContactN, FingerInput};
use nalgebra::{DMatrix, DVector, Matrix2};
use thiserror::Error;

/// Why the exact route could not evaluate a finger or a grasp.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ExactNError {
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
    /// The fingers of a grasp disagree on the object pose.
    #[error("finger {finger}: its object pose differs from finger 0's")]
    ObjectPose {
        /// Finger index.
        finger: usize,
    },
    /// A finger's base cannot be placed (a fixed base that misses its contact), or its input
    /// is malformed.
    #[error("finger {finger}: its base cannot be placed at the contact")]
    Placement {
        /// Finger index.
        finger: usize,
    },
    /// Newton's method did not converge on the finger's equilibrium.
    #[error("finger {finger}: the constrained equilibrium did not converge at ε = {eps:?}")]
    NoConvergence {
        /// Finger index.
        finger: usize,
        /// The displacement.
        eps: [f64; 3],
    },
}

/// One finger prepared for energy evaluations.
pub struct ExactFingerN {
    chain: ChainN,
    base: Pose,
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
    /// Largest lever arm of the contact about the object origin (m).
    lever: f64,
}

/// The object pose displaced by ε: `^bA_o(ε) = ^bA_bo A_trans(x) A_rot(ζ)` (Eq. 10).
fn displaced(object: &Pose, eps: &Vec3) -> Pose {
    object.compose(&Pose::new(eps.x, eps.y, eps.z))
}

/// Solves `r(v) = 0` for a 2-vector by Newton's method with a numerical Jacobian.
fn newton2(mut r: impl FnMut(Vec2) -> Vec2, h: f64) -> Option<Vec2> {
    let mut v = Vec2::zeros();
    let mut last_step = f64::INFINITY;
    for _ in 0..60 {
        let r0 = r(v);
        let mut jac = Matrix2::zeros();
        for j in 0..2 {
            let mut dv = Vec2::zeros();
            dv[j] = h;
            let d = (r(v + dv) - r(v - dv)) / (2.0 * h);
            jac[(0, j)] = d.x;
            jac[(1, j)] = d.y;
        }
        let inv = jac.try_inverse()?;
        let step = inv * r0;
        v -= step;
        let size = step.norm();
        if !size.is_finite() {
            return None;
        }
        if size <= 1e-15 * (1.0 + v.norm()) || (size >= last_step && size < 1e-13) {
            let polished = v - inv * r(v);
            return Some(if r(polished).norm() <= r(v).norm() {
                polished
            } else {
                v
            });
        }
        last_step = size;
    }
    None
}

impl ExactFingerN {
    /// Prepares finger `index` of a grasp.
    pub fn new(input: &FingerInput<'_>, index: usize) -> Result<Self, ExactNError> {
        let chain = input.chain().clone();
        let n = chain.len();
        let c = input.contact();
        if c.kappa_o + c.kappa_f <= 0.0 {
            return Err(ExactNError::Curvature {
                finger: index,
                sum: c.kappa_o + c.kappa_f,
            });
        }
        let base = input.base();
        let q0 = input.q0().to_vec();
        let last = chain.forward(&base, &q0).last;
        let lf_in_last = last.inverse().compose(&input.finger_frame());
        let lo_b = input.contact_frame();
        let r_f = 1.0 / c.kappa_f;
        let mut scale = r_f.min(1.0 / (c.kappa_o + c.kappa_f));
        if c.kappa_o != 0.0 {
            scale = scale.min(1.0 / c.kappa_o.abs());
        }
        for j in chain.joints() {
            let l = j.offset.p.norm();
            if l > 0.0 {
                scale = scale.min(l);
            }
        }
        if chain.tip().norm() > 0.0 {
            scale = scale.min(chain.tip().norm());
        }
        let object0 = input.object();
        let lever = (lo_b.p - object0.p)
            .norm()
            .max((lo_b.p + lo_b.x_axis() * r_f - object0.p).norm());
        let mut finger = ExactFingerN {
            revolute: (0..n).map(|j| chain.is_revolute(j)).collect(),
            chain,
            base,
            q0,
            lf_in_last,
            lo_in_object: input.contact().pose,
            object0,
            kappa_o: c.kappa_o,
            kappa_f: c.kappa_f,
            stiffness: input.stiffness().clone(),
            tau: DVector::zeros(n),
            mode: c.mode,
            dependent: [0, 1],
            free: Vec::new(),
            scale,
            lever,
        };
        // τ = J_Lfᵀ f with J_Lf from central differences of the kinematics (one Richardson
        // step), and the dependent pair from the constraint Jacobian, likewise numerical.
        let jac_of = |point: &dyn Fn(&[f64]) -> Vec2| {
            let mut m = nalgebra::Matrix2xX::zeros(n);
            for j in 0..n {
                let h = 1e-3 * if finger.revolute[j] { 1.0 } else { scale };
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
        let j_lf = jac_of(&|d: &[f64]| finger.lf(d).p);
        let j_c = jac_of(&|d: &[f64]| finger.residual(d, 0.0, &finger.object0, 0.0));
        finger.tau = j_lf.transpose() * input.force();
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
            return Err(ExactNError::Singular { finger: index });
        }
        finger.dependent = pair;
        finger.free = (0..n).filter(|j| !pair.contains(j)).collect();
        Ok(finger)
    }

    fn q(&self, d: &[f64]) -> Vec<f64> {
        self.q0.iter().zip(d).map(|(q, d)| q + d).collect()
    }

    fn lf(&self, d: &[f64]) -> Pose {
        self.chain
            .forward(&self.base, &self.q(d))
            .last
            .compose(&self.lf_in_last)
    }

    /// The contact equations at deviations d (and α_o when sliding), object at `object`
    /// displaced by the rotation `zeta`.
    fn residual(&self, d: &[f64], alpha: f64, object: &Pose, zeta: f64) -> Vec2 {
        let lo = object.compose(&self.lo_in_object);
        match self.mode {
            ContactMode::Rolling => {
                let turn: f64 = d
                    .iter()
                    .zip(&self.revolute)
                    .filter(|(_, r)| **r)
                    .map(|(d, _)| d)
                    .sum();
                let alpha_o = (turn - zeta) / (self.kappa_o + self.kappa_f);
                let p_co = lo.apply(arc_offset(self.kappa_o, alpha_o));
                let p_cf = self.lf(d).apply(arc_offset(self.kappa_f, -alpha_o));
                p_cf - p_co
            }
            ContactMode::Sliding => {
                let target = lo
                    .compose(&arc_frame(self.kappa_o, alpha))
                    .apply(Vec2::new(1.0 / self.kappa_f, 0.0));
                self.chain.forward(&self.base, &self.q(d)).p_kf - target
            }
        }
    }

    fn spring(&self, d: &[f64]) -> f64 {
        let d = DVector::from_column_slice(d);
        self.tau.dot(&d) + 0.5 * d.dot(&(&self.stiffness * &d))
    }

    /// The energy for free unknowns `u` (free joints, then α_o when sliding), the dependent
    /// joints solved from the contact equations.
    fn energy_at(&self, u: &[f64], object: &Pose, zeta: f64) -> Option<f64> {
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
        let h = 1e-7;
        let v = newton2(
            |v| {
                let mut dd = d.clone();
                dd[a] = v.x;
                dd[b] = v.y;
                self.residual(&dd, alpha, object, zeta)
            },
            h,
        )?;
        d[a] = v.x;
        d[b] = v.y;
        Some(self.spring(&d))
    }

    /// `U_i(ε) − U_i(0)`: the energy with the internal unknowns at their stationary point.
    pub fn energy(&self, eps: &Vec3) -> Option<f64> {
        let object = displaced(&self.object0, eps);
        let k = self.free.len() + usize::from(self.mode == ContactMode::Sliding);
        let mut u = vec![0.0; k];
        if k == 0 {
            return self.energy_at(&u, &object, eps.z);
        }
        // Steps of the free unknowns: rad for a revolute joint, m for a prismatic one and α.
        let step: Vec<f64> = (0..k)
            .map(|i| {
                let length = i >= self.free.len() || !self.revolute[self.free[i]];
                1e-3 * if length { self.scale } else { 1.0 }
            })
            .collect();
        let cap: Vec<f64> = step.iter().map(|s| 100.0 * s).collect();
        let e = |u: &[f64]| self.energy_at(u, &object, eps.z);
        let mut last = f64::INFINITY;
        for _ in 0..50 {
            let mut grad = DVector::zeros(k);
            let mut hess = DMatrix::zeros(k, k);
            let e0 = e(&u)?;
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
            let mut size: f64 = 0.0;
            for i in 0..k {
                let s = delta[i].clamp(-cap[i], cap[i]);
                if !s.is_finite() {
                    return None;
                }
                u[i] -= s;
                size = size.max(s.abs() / step[i]);
            }
            // Converged: Newton's step fell below 1e-10 of the difference step, or below
            // 1e-6 of it and stopped shrinking (the rounding noise of the gradient).
            if size <= 1e-10 || (size <= 1e-6 && size >= 0.5 * last) {
                return e(&u).filter(|v| v.is_finite());
            }
            last = size;
        }
        None
    }
}

/// The exact-energy `G_i`, `H_i` of one finger.
pub fn exact_finger_n(input: &FingerInput<'_>) -> Result<(Vec3, Mat3), ExactNError> {
    let finger = ExactFingerN::new(input, 0)?;
    let energy = |eps: &Vec3| {
        finger.energy(eps).ok_or(ExactNError::NoConvergence {
            finger: 0,
            eps: [eps.x, eps.y, eps.z],
        })
    };
    let rho = finger.lever.max(finger.scale);
    crate::exact::ridders(
        &energy,
        finger.scale,
        rho,
        ExactNError::NoConvergence {
            finger: 0,
            eps: [0.0; 3],
        },
    )
}

/// `(Rot(t) − I) v`, accurate for small t.
fn rot_minus_identity(t: f64, v: Vec2) -> Vec2 {
    let c1 = -2.0 * (0.5 * t).sin().powi(2);
    let s = t.sin();
    Vec2::new(c1 * v.x - s * v.y, s * v.x + c1 * v.y)
}

/// The exact-energy G, H of a grasp: its fingers (all with the same object pose) and gravity
/// `U_g = −m g·Δp_g` (CONVENTIONS §5) with `weight = m g` in Σb and the centre of gravity
/// `com` in Σo.
pub fn exact_grasp_n(
    fingers: &[FingerInput<'_>],
    weight: Vec2,
    com: Vec2,
) -> Result<(Vec3, Mat3), ExactNError> {
    let object0 = fingers.first().map_or(Pose::IDENTITY, |f| f.object());
    let mut prepared = Vec::with_capacity(fingers.len());
    let (mut ell, mut rho) = (f64::INFINITY, 0.0f64);
    for (i, input) in fingers.iter().enumerate() {
        let o = input.object();
        if o.p != object0.p || o.theta() != object0.theta() {
            return Err(ExactNError::ObjectPose { finger: i });
        }
        let f = ExactFingerN::new(input, i)?;
        ell = ell.min(f.scale);
        rho = rho.max(f.lever);
        prepared.push(f);
    }
    rho = rho.max(com.norm()).max(ell);
    let energy = |eps: &Vec3| -> Result<f64, ExactNError> {
        let mut u = 0.0;
        for (i, f) in prepared.iter().enumerate() {
            u += f.energy(eps).ok_or(ExactNError::NoConvergence {
                finger: i,
                eps: [eps.x, eps.y, eps.z],
            })?;
        }
        let dp = object0.apply_dir(Vec2::new(eps.x, eps.y) + rot_minus_identity(eps.z, com));
        Ok(u - weight.dot(&dp))
    };
    crate::exact::ridders(
        &energy,
        ell,
        rho,
        ExactNError::NoConvergence {
            finger: 0,
            eps: [0.0; 3],
        },
    )
}

/// The exact-energy G, H of a model grasp (its forces set) through [`exact_grasp_n`]: every
/// finger, of two joints (with its joint stiffness from `joint_stiffness`, as the analysis
/// used it) or of n > 2 joints (its `joints_n` entry), becomes a [`FingerInput`].
pub fn exact_grasp_model(
    grasp: &Grasp,
    joint_stiffness: &[crate::geometry::Mat2],
) -> Result<(Vec3, Mat3), ExactNError> {
    let object = grasp.object.pose;
    // Owned chains, values and stiffness of the two-joint fingers, borrowed below.
    let mut owned = Vec::with_capacity(grasp.fingers.len());
    for (i, finger) in grasp.fingers.iter().enumerate() {
        owned.push(match grasp.finger_joints(i) {
            Some(_) => None,
            None => {
                let (chain, q) = ChainN::from_chain(&finger.chain);
                let s = joint_stiffness
                    .get(i)
                    .ok_or(ExactNError::Placement { finger: i })?;
                let s = DMatrix::from_fn(2, 2, |r, c| s[(r, c)]);
                Some((chain, q.to_vec(), s))
            }
        });
    }
    let mut inputs = Vec::with_capacity(grasp.fingers.len());
    for (i, (finger, own)) in grasp.fingers.iter().zip(&owned).enumerate() {
        let contact = finger.contact_frame(&object);
        let placement = ExactNError::Placement { finger: i };
        let (chain, q, s, base) = match (grasp.finger_joints(i), own) {
            (Some(fj), _) => (
                &fj.chain,
                &fj.q,
                &fj.stiffness,
                fj.base_pose(finger, &contact)
                    .map_err(|_| placement.clone())?,
            ),
            (None, Some((chain, q, s))) => (
                chain,
                q,
                s,
                finger.base_pose(&contact).map_err(|_| placement.clone())?,
            ),
            (None, None) => return Err(placement),
        };
        let input = FingerInput::new(
            chain,
            base,
            q,
            s,
            finger.force,
            ContactN {
                pose: Pose::oriented(finger.contact.point, finger.contact.normal),
                kappa_o: finger.contact.kappa_o,
                kappa_f: 1.0 / finger.tip_radius,
                mode: finger.contact.mode,
                friction: finger.contact.friction,
            },
            object,
        )
        .map_err(|_| placement)?;
        inputs.push(input);
    }
    exact_grasp_n(&inputs, grasp.object.weight(), grasp.object.com)
}
