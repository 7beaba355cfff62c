//! Gauss–Legendre quadrature on an interval, with nodes computed once (Newton's method on the
//! Legendre polynomial, to machine precision) and kept in statics.
//!
//! Hand-written because it is twenty lines and the hot path (`Outline::at`) wants the nodes as a
//! plain array without any crate's abstraction in between. Dimensionless.

use std::sync::LazyLock;

/// Nodes on [−1, 1] and their weights of an `N`-point Gauss–Legendre rule.
pub(crate) struct Rule<const N: usize> {
    pub(crate) x: [f64; N],
    pub(crate) w: [f64; N],
}

impl<const N: usize> Rule<N> {
    fn compute() -> Self {
        let mut x = [0.0; N];
        let mut w = [0.0; N];
        let n = N as f64;
        for i in 0..N {
            // Chebyshev-like initial guess, then Newton on P_N.
            let mut z = (std::f64::consts::PI * (i as f64 + 0.75) / (n + 0.5)).cos();
            let mut dp = 0.0;
            for _ in 0..100 {
                let (mut p0, mut p1) = (1.0, z);
                for k in 2..=N {
                    let kf = k as f64;
                    let p2 = ((2.0 * kf - 1.0) * z * p1 - (kf - 1.0) * p0) / kf;
                    p0 = p1;
                    p1 = p2;
                }
                dp = n * (z * p1 - p0) / (z * z - 1.0);
                let dz = p1 / dp;
                z -= dz;
                if dz.abs() < 1e-17 {
                    break;
                }
            }
            x[i] = -z;
            w[i] = 2.0 / ((1.0 - z * z) * dp * dp);
        }
        Rule { x, w }
    }

    /// `∫_a^b f` by this rule.
    #[inline]
    pub(crate) fn integrate(&self, a: f64, b: f64, mut f: impl FnMut(f64) -> f64) -> f64 {
        let h = 0.5 * (b - a);
        let m = 0.5 * (a + b);
        let mut sum = 0.0;
        for i in 0..N {
            sum += self.w[i] * f(m + h * self.x[i]);
        }
        sum * h
    }
}

/// The 6-point rule (exact for polynomials of degree ≤ 11).
pub(crate) static GL6: LazyLock<Rule<6>> = LazyLock::new(Rule::compute);
/// The 8-point rule (exact for polynomials of degree ≤ 15).
pub(crate) static GL8: LazyLock<Rule<8>> = LazyLock::new(Rule::compute);
/// The 16-point rule (exact for polynomials of degree ≤ 31).
pub(crate) static GL16: LazyLock<Rule<16>> = LazyLock::new(Rule::compute);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rules_integrate_polynomials_and_cosine_exactly() {
        let p15 = |x: f64| x.powi(15) + 3.0 * x.powi(14) - x.powi(3) + 2.0;
        // ∫_{-1}^{2} of p15 = [x^16/16 + 3x^15/15 − x^4/4 + 2x] from −1 to 2
        let prim = |x: f64| x.powi(16) / 16.0 + x.powi(15) / 5.0 - x.powi(4) / 4.0 + 2.0 * x;
        let exact = prim(2.0) - prim(-1.0);
        assert!((GL8.integrate(-1.0, 2.0, p15) - exact).abs() < 1e-12 * exact.abs());
        let c = GL16.integrate(0.0, 1.0, f64::cos);
        assert!((c - 1f64.sin()).abs() < 1e-15);
        let wsum: f64 = GL16.w.iter().sum();
        assert!((wsum - 2.0).abs() < 1e-14);
    }
}
