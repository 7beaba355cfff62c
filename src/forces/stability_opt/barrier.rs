//! The barrier method: Newton centering of the log-barrier of the rows and of
//! `log det` of the LMI, with τ grown between centerings, on the reduced problem.

use super::*;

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
