//! The barrier method: Newton centering of the log-barrier of the rows and of
//! `log det` of the LMI, with τ grown between centerings, on the reduced problem; and the two
//! stages built on it besides the ascent itself: phase 1 (a strictly feasible start) and the
//! least-norm stage (the smallest forces at the optimum's level).

use super::*;

/// A barrier problem in z ∈ Rᵖ: minimise `τ (linᵀz + ½ quad |z|²) − Σ log(rhs_i − rows_iᵀz)
/// − log det(S0 + Σ z_j S_j)` (the LMI term only when `lmi` is given).
pub(super) struct Barrier {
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
pub(super) const MAX_NEWTON: usize = 60;
pub(super) const MAX_OUTER: usize = 40;
/// Growth of τ between centerings.
pub(super) const TAU_GROWTH: f64 = 100.0;
/// The smallest growth of τ that [`advance`] retries with (after 100, 10, 3.2, 1.8).
pub(super) const MIN_GROWTH: f64 = 1.5;
/// The rounding (relative to the least-norm slack δ) allowed in checking that the least-norm
/// stage's answer reaches its level: evaluating λ_min carries ~1e-15 of the matrix' scale,
/// δ is at least 1e-12 of it.
pub(super) const LEVEL_ROUNDING: f64 = 1e-3;
/// Squared Newton decrement below which a point counts as centred: on the way, and for the
/// point the certificate is taken from.
pub(super) const ROUGHLY_CENTRED: f64 = 1e-3;
pub(super) const CENTRED: f64 = 1e-18;

impl Barrier {
    pub(super) fn new(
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
    pub(super) fn nu(&self) -> f64 {
        (self.rhs.len() + if self.lmi.is_some() { 3 } else { 0 }) as f64
    }

    pub(super) fn lmi_at(&self, z: &[f64]) -> Option<Mat3> {
        self.lmi.as_ref().map(|(s0, sj)| {
            let mut s = *s0;
            for (m, &v) in sj.iter().zip(z) {
                s += m * v;
            }
            s
        })
    }

    /// The barrier function at z, `None` outside the domain.
    pub(super) fn value(&self, z: &[f64], tau: f64) -> Option<f64> {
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
    pub(super) fn newton(&mut self, z: &[f64], tau: f64) -> Option<f64> {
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
    pub(super) fn center(&mut self, z: &mut [f64], tau: f64, tol: f64) -> bool {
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

/// One step along the central path of `bar`: from z, centred at `tau`, to the centre at a larger
/// τ, which is returned. The step multiplies τ by [`TAU_GROWTH`]. Where that centring fails
/// (on a path that turns sharply, the first damped Newton steps after a long step in τ leave
/// the iterate pinned against the LMI's boundary, from where it advances along it by short
/// steps and exhausts [`MAX_NEWTON`]), the step is retried from the centre at `tau` with the
/// square root of the growth, down to [`MIN_GROWTH`]. `None` when even that fails; z is then
/// the centre at `tau` again. `saved` is workspace of z's length.
pub(super) fn advance(
    bar: &mut Barrier,
    z: &mut [f64],
    tau: f64,
    saved: &mut [f64],
) -> Option<f64> {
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
pub(super) fn least_norm_slack(v: f64, bscale: f64) -> f64 {
    (LEAST_NORM_SLACK * v.abs().max(1.0)).max(1e-12 * bscale)
}

pub(super) enum Phase1 {
    Interior(Vec<f64>),
    Infeasible,
    Failed,
}

/// Phase 1: `max s` subject to `g_iᵀ y + s ≤ r_i`, stopped at the first centred point with a
/// positive margin, or once its optimum is bounded below −[`INFEASIBILITY_TOL`] (by twice the
/// barrier gap of the exact centre, for the rough centring).
pub(super) fn phase1(red: &Reduced) -> Phase1 {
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
pub(super) fn least_norm(red: &Reduced, y: &[f64], level: f64) -> Option<Vec<f64>> {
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
