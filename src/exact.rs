//! The independent exact route: potential energy of the displaced grasp, differentiated
//! numerically (`docs/conventions.md#the-analytic-and-the-exact-route`).
//!
//! For a small object displacement ε (in the initial object frame, Eq. 10) each finger's
//! nonlinear contact constraint, Eq. (11), is solved by Newton's method:
//! * rolling: `α_o = (c_qᵀ q_d − ζ)/(κo + κf)`, `α_f = −α_o` (Eqs. 15, 38–39, exact) and the two
//!   position equations `p_Cf(q₀ + q_d, α_f) = p_Co(ε, α_o)` give `q_d`;
//! * sliding: for a trial `α_o` the fingertip-circle centre must sit at
//!   `p_Co(ε, α_o) + r_f ^bR_Co u1` (Eq. 18); `α_o` is then the stationary point of the finger
//!   energy, `∂U_i/∂α_o = 0` (Eq. 27).
//!
//! The energy is `U(ε) = Σ U_i + U_g` with `U_i − U_i(0) = τᵀ q_d + ½ q_dᵀ S q_d` (Eq. 21,
//! `S q_c = τ`) and `U_g = −m g·Δp_g` (`docs/conventions.md#gravity`). The torques `τ` come from a
//! numerical derivative of the forward kinematics. G and H are central differences with one
//! Richardson step. Nothing here calls the analytic stiffness formulas; it shares only the forward
//! kinematics and the frames. Units as everywhere: m, rad, N.

use crate::contact::ContactMode;
use crate::finger::Chain;
use crate::geometry::{arc_frame, arc_offset, Mat2, Mat3, Pose, Vec2, Vec3};
use crate::model::Grasp;
use thiserror::Error;

/// Why the exact route could not evaluate a grasp.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ExactError {
    /// A finger could not be placed (a fixed base that misses its contact).
    #[error("finger {finger}: the base does not put the fingertip on its contact")]
    Placement {
        /// Finger index.
        finger: usize,
    },
    /// κo + κf ≤ 0 at a contact: the constraint has no meaning.
    #[error("finger {finger}: κo + κf ≤ 0")]
    Curvature {
        /// Finger index.
        finger: usize,
    },
    /// Newton's method did not converge on a contact constraint.
    #[error("finger {finger}: the contact constraint did not converge at ε = {eps:?}")]
    NoConvergence {
        /// Finger index.
        finger: usize,
        /// The displacement.
        eps: [f64; 3],
    },
}

/// One finger prepared for energy evaluations.
struct FingerEnergy {
    chain: Chain,
    base: Pose,
    q0: [f64; 2],
    c_q: Vec2,
    /// Σlf in the last joint's moved frame.
    lf_in_last: Pose,
    /// Σlo in Σo.
    lo_in_object: Pose,
    kappa_o: f64,
    kappa_f: f64,
    stiffness: Mat2,
    tau: Vec2,
    mode: ContactMode,
    /// Arc-length step for the sliding stationarity condition.
    d_alpha: f64,
    /// Largest Newton step in α.
    alpha_cap: f64,
}

/// `(Rot(t) − I) v`, accurate for small t.
fn rot_minus_identity(t: f64, v: Vec2) -> Vec2 {
    let c1 = -2.0 * (0.5 * t).sin().powi(2);
    let s = t.sin();
    Vec2::new(c1 * v.x - s * v.y, s * v.x + c1 * v.y)
}

/// The object pose displaced by ε: `^bA_o(ε) = ^bA_bo A_trans(x) A_rot(ζ)` (Eq. 10).
fn displaced(object: &Pose, eps: &Vec3) -> Pose {
    object.compose(&Pose::new(eps.x, eps.y, eps.z))
}

/// Solves `r(q_d) = 0` for a 2-vector by Newton's method with a numerical Jacobian.
fn newton2(mut r: impl FnMut(Vec2) -> Vec2) -> Option<Vec2> {
    let mut q = Vec2::zeros();
    let h = 1e-7;
    let mut last_step = f64::INFINITY;
    for _ in 0..60 {
        let r0 = r(q);
        let mut jac = Mat2::zeros();
        for j in 0..2 {
            let mut dq = Vec2::zeros();
            dq[j] = h;
            let d = (r(q + dq) - r(q - dq)) / (2.0 * h);
            jac[(0, j)] = d.x;
            jac[(1, j)] = d.y;
        }
        let step = jac.try_inverse()? * r0;
        q -= step;
        let size = step.norm();
        if size <= 1e-15 * (1.0 + q.norm()) || (size >= last_step && size < 1e-13) {
            // One more step polishes the last bits; keep it only if it does not worsen r.
            let polished = q - jac.try_inverse()? * r(q);
            return Some(if r(polished).norm() <= r(q).norm() {
                polished
            } else {
                q
            });
        }
        last_step = size;
    }
    None
}

impl FingerEnergy {
    fn kf(&self, q_d: Vec2) -> Vec2 {
        self.chain
            .forward(&self.base, [self.q0[0] + q_d.x, self.q0[1] + q_d.y])
            .p_kf
    }

    fn lf(&self, q_d: Vec2) -> Pose {
        self.chain
            .forward(&self.base, [self.q0[0] + q_d.x, self.q0[1] + q_d.y])
            .last
            .compose(&self.lf_in_last)
    }

    fn spring(&self, q_d: Vec2) -> f64 {
        self.tau.dot(&q_d) + 0.5 * q_d.dot(&(self.stiffness * q_d))
    }

    /// Sliding: the energy for a given `α_o`.
    fn sliding_at(&self, object: &Pose, alpha: f64) -> Option<f64> {
        let co = object
            .compose(&self.lo_in_object)
            .compose(&arc_frame(self.kappa_o, alpha));
        let target = co.apply(Vec2::new(1.0 / self.kappa_f, 0.0));
        let q_d = newton2(|q| self.kf(q) - target)?;
        Some(self.spring(q_d))
    }

    /// `U_i(ε) − U_i(0)`.
    fn energy(&self, object0: &Pose, eps: &Vec3) -> Option<f64> {
        let object = displaced(object0, eps);
        match self.mode {
            ContactMode::Rolling => {
                let lo = object.compose(&self.lo_in_object);
                let ks = self.kappa_o + self.kappa_f;
                let q_d = newton2(|q| {
                    let alpha_o = (self.c_q.dot(&q) - eps.z) / ks;
                    let p_co = lo.apply(arc_offset(self.kappa_o, alpha_o));
                    let p_cf = self.lf(q).apply(arc_offset(self.kappa_f, -alpha_o));
                    p_cf - p_co
                })?;
                Some(self.spring(q_d))
            }
            ContactMode::Sliding => {
                // Newton on ∂U/∂α = 0 with fourth-order central differences in α.
                let d = self.d_alpha;
                let mut alpha = 0.0;
                for _ in 0..40 {
                    let u = |a: f64| self.sliding_at(&object, a);
                    let (um2, um1, u0, up1, up2) = (
                        u(alpha - 2.0 * d)?,
                        u(alpha - d)?,
                        u(alpha)?,
                        u(alpha + d)?,
                        u(alpha + 2.0 * d)?,
                    );
                    let g = (8.0 * (up1 - um1) - (up2 - um2)) / (12.0 * d);
                    let gg = (-(up2 + um2) + 16.0 * (up1 + um1) - 30.0 * u0) / (12.0 * d * d);
                    if gg == 0.0 || !gg.is_finite() {
                        return None;
                    }
                    // Newton's step, kept within a tenth of the contact's curvature scale so
                    // that a poor early estimate cannot throw α far from the contact.
                    let step = (g / gg).clamp(-self.alpha_cap, self.alpha_cap);
                    if !step.is_finite() {
                        return None;
                    }
                    alpha -= step;
                    if step.abs() <= 1e-13 * d {
                        break;
                    }
                }
                self.sliding_at(&object, alpha).filter(|u| u.is_finite())
            }
        }
    }
}

/// Central first derivative of `p(q)` in each joint, with one Richardson step.
fn numerical_jacobian(point: impl Fn([f64; 2]) -> Vec2, q0: [f64; 2]) -> Mat2 {
    let diff = |j: usize, h: f64| {
        let (mut qp, mut qm) = (q0, q0);
        qp[j] += h;
        qm[j] -= h;
        (point(qp) - point(qm)) / (2.0 * h)
    };
    let mut m = Mat2::zeros();
    for j in 0..2 {
        let h = 1e-3;
        let d = (4.0 * diff(j, h / 2.0) - diff(j, h)) / 3.0;
        m[(0, j)] = d.x;
        m[(1, j)] = d.y;
    }
    m
}

/// The exact-energy G and H of a grasp whose fingers have joint stiffnesses `joint_stiffness`
/// (in finger order) and the forces stored in the grasp.
pub fn exact_stiffness(
    grasp: &Grasp,
    joint_stiffness: &[Mat2],
) -> Result<(Vec3, Mat3), ExactError> {
    let object0 = grasp.object.pose;
    let mut fingers = Vec::with_capacity(grasp.fingers.len());
    let mut ell = f64::INFINITY; // smallest length of the grasp
    let mut rho: f64 = 0.0; // largest lever arm about the object origin
    for (i, finger) in grasp.fingers.iter().enumerate() {
        let contact = finger.contact_frame(&object0);
        if !contact.curvature_ok() {
            return Err(ExactError::Curvature { finger: i });
        }
        let base = finger
            .base_pose(&contact)
            .map_err(|_| ExactError::Placement { finger: i })?;
        let q0 = finger.chain.q();
        let last = finger.chain.forward(&base, q0).last;
        let lf_in_last = last.inverse().compose(&contact.finger_frame());
        let j_num = numerical_jacobian(
            |q| finger.chain.forward(&base, q).last.compose(&lf_in_last).p,
            q0,
        );
        let tau = j_num.transpose() * finger.force;
        let r_f = finger.tip_radius;
        let mut scale = r_f.min(1.0 / (contact.kappa_o + contact.kappa_f));
        if contact.kappa_o != 0.0 {
            scale = scale.min(1.0 / contact.kappa_o.abs());
        }
        for j in &finger.chain.joints {
            let l = j.offset.p.norm();
            if l > 0.0 {
                scale = scale.min(l);
            }
        }
        if finger.chain.tip.norm() > 0.0 {
            scale = scale.min(finger.chain.tip.norm());
        }
        ell = ell.min(scale);
        rho = rho
            .max((contact.p - object0.p).norm())
            .max((contact.p_kf() - object0.p).norm());
        fingers.push(FingerEnergy {
            chain: finger.chain,
            base,
            q0,
            c_q: finger.chain.c_q(),
            lf_in_last,
            lo_in_object: Pose::oriented(finger.contact.point, finger.contact.normal),
            kappa_o: finger.contact.kappa_o,
            kappa_f: 1.0 / r_f,
            stiffness: joint_stiffness[i],
            tau,
            mode: finger.contact.mode,
            d_alpha: 1e-4 * scale,
            alpha_cap: 0.1 * scale,
        });
    }
    let weight = grasp.object.weight();
    let com = grasp.object.com;
    rho = rho.max(com.norm()).max(ell);

    let energy = |eps: &Vec3| -> Result<f64, ExactError> {
        let mut u = 0.0;
        for (i, f) in fingers.iter().enumerate() {
            u += f.energy(&object0, eps).ok_or(ExactError::NoConvergence {
                finger: i,
                eps: [eps.x, eps.y, eps.z],
            })?;
        }
        // U_g = −m g·(p_g(ε) − p_g(0)), p_g(ε) − p_g(0) = R_o (x + (Rot ζ − I) ^o p_g).
        let dp = object0.apply_dir(Vec2::new(eps.x, eps.y) + rot_minus_identity(eps.z, com));
        Ok(u - weight.dot(&dp))
    };

    // Central differences extrapolated by Ridders' method (see [`ridders`]).
    ridders(
        &energy,
        ell,
        rho,
        ExactError::NoConvergence {
            finger: 0,
            eps: [0.0; 3],
        },
    )
}

/// G and H of an energy function of ε by central differences at steps `h_k = h_0/2^k` with a
/// Richardson (Neville) tableau per entry, keeping the estimate with the smallest error
/// estimate (Ridders' method); `ell` is the length scale (m), `rho` the lever arm (m) that
/// turns it into a rotation step. A step whose energy cannot be evaluated (a constraint that
/// does not converge that far from the initial grasp) starts the tableau lower; where no
/// entry could be estimated, the last such error (or `no_convergence`) is returned. Shared by
/// the exact routes of two- and n-joint fingers (`exact_n`).
pub(crate) fn ridders<E>(
    energy: &dyn Fn(&Vec3) -> Result<f64, E>,
    ell: f64,
    rho: f64,
    no_convergence: E,
) -> Result<(Vec3, Mat3), E> {
    const LEVELS: usize = 9;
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
    let mut prev: Option<Vec<[f64; 9]>> = None;
    let mut last_error = None;
    for level in 0..LEVELS {
        let d0 = match central(h0 / 2f64.powi(level as i32)) {
            Ok(d) => d,
            Err(e) => {
                last_error = Some(e);
                if prev.is_some() {
                    break;
                }
                continue;
            }
        };
        let mut row = vec![d0];
        if let Some(p) = &prev {
            let mut factor = 4.0;
            for j in 1..=p.len() {
                let mut t = [0.0; 9];
                for q in 0..9 {
                    t[q] = (factor * row[j - 1][q] - p[j - 1][q]) / (factor - 1.0);
                    let err = (t[q] - row[j - 1][q]).abs().max((t[q] - p[j - 1][q]).abs());
                    if err < best_err[q] {
                        best_err[q] = err;
                        best[q] = t[q];
                    }
                }
                row.push(t);
                factor *= 4.0;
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
    Ok((g, h))
}

/// `max|H_a − H_e| / max|H_a|`, the figure `analyze --verify` reports.
pub fn max_rel_diff(analytic: &Mat3, exact: &Mat3) -> f64 {
    let scale = analytic.amax();
    (analytic - exact).amax() / if scale > 0.0 { scale } else { 1.0 }
}
