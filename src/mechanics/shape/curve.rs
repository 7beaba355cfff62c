//! Smooth parametric pieces (a whole ellipse, an arc of an ellipse, a cubic Bézier segment) and
//! their arc-length tables: `s(t) = ∫ |p'(τ)| dτ` by Gauss–Legendre quadrature on adaptively
//! chosen panels, and
//! its inverse `t(s)` by Newton's method started from a cubic Hermite guess. Each panel's
//! inverse is also fitted once by a 10-term Chebyshev interpolant through Newton solutions and
//! kept where it matches Newton to 1e-14 of the length at 17 test points; `param_at` uses it
//! there (one polynomial evaluation) and Newton elsewhere. Ellipse panels are at most 0.02 rad
//! wide and keep `sin`/`cos` of their start, so points inside are evaluated trig-free.
//!
//! Accuracy: a panel is accepted when its 6-point and 16-point lengths agree to 4e-16 of the
//! piece's length (the integrand is analytic, so the 16-point value is far more accurate still);
//! panels are halved until they are, which grades them towards the near-singular places of the
//! integrand (the ends of a slender ellipse's major axis, where `|p'|` has complex zeros at a
//! distance ≈ b/a from the real axis), so the table of an ellipse of aspect ratio R has about
//! 315 + 8 log₂(R/50) panels instead of O(R). **Bounded work:** a table holds at most
//! [`MAX_PANELS`] panels and halves a panel at most [`MAX_DEPTH`] times; a piece that cannot be
//! tabulated to 1e-13 of its length within that (or whose length is not finite) is a
//! [`TableError`], which the caller turns into a scenario error naming the key.
//! Newton then solves `s(t) = σ` with the 6-point rule on the partial panel, which is as accurate
//! there. Lengths in m,
//! the parameter `t` dimensionless (the ellipse's eccentric anomaly in rad).

use super::quadrature::{GL16, GL6};
use crate::math::geometry::{cross, Vec2};

/// The geometry of a smooth piece.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Param {
    /// `(a cos t, b sin t)`, `t ∈ [0, 2π]`, counter-clockwise from `(a, 0)`.
    Ellipse { a: f64, b: f64 },
    /// Cubic Bézier `p0 … p3`, `t ∈ [0, 1]` (a quadratic is stored degree-elevated).
    Cubic { p: [Vec2; 4] },
    /// An arc of an ellipse (an SVG arc with unequal radii): `c + Rot(φ) (rx cos θ, ry sin θ)`
    /// with `θ = theta0 + dir·t`, `t ∈ [0, |Δθ|]` (`dir` = ±1, the sense of the arc), `(sin φ,
    /// cos φ)` kept as `rot`.
    EllipseArc {
        c: Vec2,
        rx: f64,
        ry: f64,
        rot: (f64, f64),
        theta0: f64,
        dir: f64,
        span: f64,
    },
}

/// Why an arc-length table cannot be built.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum TableError {
    /// The length (or the speed somewhere) is not a finite number.
    NotFinite,
    /// More than [`MAX_PANELS`] panels, or a panel halved [`MAX_DEPTH`] times without its
    /// length converging to 1e-13 of the piece's.
    TooExtreme { panels: usize },
}

/// Most panels of one table.
pub(crate) const MAX_PANELS: usize = 20_000;
/// Most halvings of one panel.
pub(crate) const MAX_DEPTH: u32 = 48;

impl Param {
    /// The parameter interval.
    pub(crate) fn range(&self) -> (f64, f64) {
        match self {
            Param::Ellipse { .. } => (0.0, std::f64::consts::TAU),
            Param::Cubic { .. } => (0.0, 1.0),
            Param::EllipseArc { span, .. } => (0.0, *span),
        }
    }

    /// Point, first and second derivative at `t`.
    #[inline]
    pub(crate) fn eval(&self, t: f64) -> (Vec2, Vec2, Vec2) {
        match *self {
            Param::Ellipse { a, b } => {
                let (s, c) = t.sin_cos();
                (
                    Vec2::new(a * c, b * s),
                    Vec2::new(-a * s, b * c),
                    Vec2::new(-a * c, -b * s),
                )
            }
            Param::Cubic { p } => {
                let u = 1.0 - t;
                let pt = p[0] * (u * u * u)
                    + p[1] * (3.0 * u * u * t)
                    + p[2] * (3.0 * u * t * t)
                    + p[3] * (t * t * t);
                let (d0, d1, d2) = (p[1] - p[0], p[2] - p[1], p[3] - p[2]);
                let d = (d0 * (u * u) + d1 * (2.0 * u * t) + d2 * (t * t)) * 3.0;
                let dd = ((d1 - d0) * u + (d2 - d1) * t) * 6.0;
                (pt, d, dd)
            }
            Param::EllipseArc {
                c,
                rx,
                ry,
                rot: (sp, cp),
                theta0,
                dir,
                ..
            } => {
                let (s, co) = (theta0 + dir * t).sin_cos();
                let turn = |u: f64, v: f64| Vec2::new(cp * u - sp * v, sp * u + cp * v);
                (
                    c + turn(rx * co, ry * s),
                    turn(-rx * s, ry * co) * dir,
                    turn(-rx * co, -ry * s),
                )
            }
        }
    }

    /// `|p'(t)|`.
    #[inline]
    pub(crate) fn speed(&self, t: f64) -> f64 {
        match *self {
            Param::Ellipse { a, b } => {
                let (s, c) = t.sin_cos();
                (a * a * s * s + b * b * c * c).sqrt()
            }
            Param::Cubic { p } => {
                let u = 1.0 - t;
                let (d0, d1, d2) = (p[1] - p[0], p[2] - p[1], p[3] - p[2]);
                ((d0 * (u * u) + d1 * (2.0 * u * t) + d2 * (t * t)) * 3.0).norm()
            }
            Param::EllipseArc {
                rx,
                ry,
                theta0,
                dir,
                ..
            } => {
                let (s, c) = (theta0 + dir * t).sin_cos();
                (rx * rx * s * s + ry * ry * c * c).sqrt()
            }
        }
    }

    /// The unit tangent at `t`, also where `p'(t) = 0` (a Bézier end whose control point
    /// coincides with it: then the direction of the first non-vanishing derivative).
    pub(crate) fn tangent(&self, t: f64) -> Vec2 {
        let (_, d, dd) = self.eval(t);
        let scale = self.scale();
        if d.norm() > 1e-12 * scale {
            return d.normalize();
        }
        if let Param::Cubic { p } = self {
            // Higher derivatives at an end: p'' then p''' (signs towards the curve's direction).
            let d3 = (p[3] - p[2] * 3.0 + p[1] * 3.0 - p[0]) * 6.0;
            let sign = if t < 0.5 { 1.0 } else { -1.0 };
            if dd.norm() > 1e-12 * scale {
                return dd.normalize() * sign;
            }
            if d3.norm() > 1e-12 * scale {
                return d3.normalize();
            }
        }
        Vec2::new(1.0, 0.0)
    }

    /// A length scale of the piece (for relative tolerances).
    pub(crate) fn scale(&self) -> f64 {
        match *self {
            Param::Ellipse { a, b } => a.max(b),
            Param::EllipseArc { rx, ry, .. } => rx.max(ry),
            Param::Cubic { p } => {
                (p[1] - p[0]).norm() + (p[2] - p[1]).norm() + (p[3] - p[2]).norm()
            }
        }
    }

    /// Signed curvature `p' × p'' / |p'|³` at `t`. Where `p'` vanishes (a Bézier end on its
    /// control point) the curvature is evaluated 1e-7 inside the piece, its limit being
    /// unbounded or direction-dependent there.
    #[inline]
    pub(crate) fn curvature(&self, t: f64, d: Vec2, dd: Vec2) -> f64 {
        let v = d.norm();
        if v > 1e-9 * self.scale() {
            return cross(d, dd) / (v * v * v);
        }
        let (lo, hi) = self.range();
        let t2 = if t - lo < hi - t { t + 1e-7 } else { t - 1e-7 };
        let (_, d2, dd2) = self.eval(t2);
        let v2 = d2.norm();
        cross(d2, dd2) / (v2 * v2 * v2)
    }
}

/// A smooth piece with its arc-length table.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Curve {
    pub(crate) param: Param,
    /// Panel boundaries in `t` (first = range start, last = range end).
    t: Vec<f64>,
    /// Arc length from the range start to each boundary.
    s: Vec<f64>,
    /// Speed `|p'|` at each boundary.
    v: Vec<f64>,
    /// `(sin t, cos t)` at each boundary (ellipse only): points inside a panel are then
    /// evaluated with the angle-addition formulas and short Taylor series of the (small)
    /// offset, without trigonometric calls.
    trig: Vec<(f64, f64)>,
    /// Per panel, Chebyshev coefficients of `t` as a function of `x = 2u − 1`,
    /// `u = (s − s_k)/(s_{k+1} − s_k)`, where verified (see [`Curve::fit`]).
    cheb: Vec<Option<[f64; CHEB]>>,
    /// `lookup[j]` is the panel containing arc length `j · length / lookup.len()`: the panel
    /// of any `sigma` is then found by one index and a short forward scan.
    lookup: Vec<u32>,
}

/// Number of Chebyshev coefficients per panel.
const CHEB: usize = 10;

/// `Σ c_m T_m(x)` by Clenshaw's recurrence.
#[inline]
fn clenshaw(c: &[f64; CHEB], x: f64) -> f64 {
    let (mut b1, mut b2) = (0.0, 0.0);
    for &cm in c.iter().skip(1).rev() {
        let b = 2.0 * x * b1 - b2 + cm;
        b2 = b1;
        b1 = b;
    }
    x * b1 - b2 + c[0]
}

/// `(sin u, cos u)` for |u| ≤ 0.02 by Taylor series (remainder below 1e-22).
#[inline]
fn small_sin_cos(u: f64) -> (f64, f64) {
    let u2 = u * u;
    let s = u * (1.0 - u2 / 6.0 * (1.0 - u2 / 20.0 * (1.0 - u2 / 42.0 * (1.0 - u2 / 72.0))));
    let c = 1.0
        - u2 / 2.0 * (1.0 - u2 / 12.0 * (1.0 - u2 / 30.0 * (1.0 - u2 / 56.0 * (1.0 - u2 / 90.0))));
    (s, c)
}

/// Widest panel (rad) of an ellipse table, so that [`small_sin_cos`] applies.
const MAX_TRIG_PANEL: f64 = 0.02;

impl Curve {
    /// Builds the table with at least `min_panels` equal panels, split until each is converged
    /// (within the bounds of the module header).
    pub(crate) fn new(param: Param, min_panels: usize) -> Result<Curve, TableError> {
        let (lo, hi) = param.range();
        let len16 = |a: f64, b: f64| GL16.integrate(a, b, |t| param.speed(t));
        // A first estimate of the length for the relative tolerance.
        let n0 = match param {
            Param::Ellipse { .. } => min_panels.max(((hi - lo) / MAX_TRIG_PANEL).ceil() as usize),
            Param::Cubic { .. } | Param::EllipseArc { .. } => min_panels.max(1),
        };
        if n0 > MAX_PANELS {
            return Err(TableError::TooExtreme { panels: n0 });
        }
        let rough: f64 = (0..n0)
            .map(|i| {
                let a = lo + (hi - lo) * i as f64 / n0 as f64;
                let b = lo + (hi - lo) * (i + 1) as f64 / n0 as f64;
                len16(a, b)
            })
            .sum();
        if !(rough.is_finite() && rough > 0.0) {
            return Err(TableError::NotFinite);
        }
        // A panel is accepted when the 6-point rule (used by the inversion) agrees with the
        // 16-point rule on it, so every partial panel is integrated to rounding accuracy too.
        let tol = 4e-16 * rough;
        let len6 = |a: f64, b: f64| GL6.integrate(a, b, |t| param.speed(t));
        let mut t = vec![lo];
        let mut s = vec![0.0];
        for i in 0..n0 {
            let a = lo + (hi - lo) * i as f64 / n0 as f64;
            let b = if i + 1 == n0 {
                hi
            } else {
                lo + (hi - lo) * (i + 1) as f64 / n0 as f64
            };
            // Depth-first adaptive split; panels are appended in order.
            let mut stack = vec![(a, b, 0u32)];
            while let Some((pa, pb, depth)) = stack.pop() {
                let fine = len16(pa, pb);
                let gap = (len6(pa, pb) - fine).abs();
                if !fine.is_finite() {
                    return Err(TableError::NotFinite);
                }
                if gap <= tol || (depth >= MAX_DEPTH && gap <= 1e-13 * rough) {
                    let base = s[s.len() - 1];
                    t.push(pb);
                    s.push(base + fine);
                    if t.len() > MAX_PANELS + 1 {
                        return Err(TableError::TooExtreme {
                            panels: t.len() - 1,
                        });
                    }
                } else if depth >= MAX_DEPTH {
                    return Err(TableError::TooExtreme {
                        panels: t.len() - 1,
                    });
                } else {
                    let m = 0.5 * (pa + pb);
                    stack.push((m, pb, depth + 1));
                    stack.push((pa, m, depth + 1));
                }
            }
        }
        let v = t.iter().map(|&x| param.speed(x)).collect();
        let trig = match param {
            Param::Ellipse { .. } => t.iter().map(|x| x.sin_cos()).collect(),
            Param::Cubic { .. } | Param::EllipseArc { .. } => Vec::new(),
        };
        let mut curve = Curve {
            param,
            t,
            s,
            v,
            trig,
            cheb: Vec::new(),
            lookup: Vec::new(),
        };
        let m = 2 * (curve.s.len() - 1);
        let len = curve.length();
        curve.lookup = (0..m)
            .map(|j| curve.panel_search(len * j as f64 / m as f64) as u32)
            .collect();
        curve.fit();
        Ok(curve)
    }

    /// The piece's length.
    pub(crate) fn length(&self) -> f64 {
        *self.s.last().expect("non-empty")
    }

    /// `|p'(t)|` for `t` in panel `k`.
    #[inline]
    fn panel_speed(&self, k: usize, t: f64) -> f64 {
        match self.param {
            Param::Ellipse { a, b } => {
                let (s, c) = self.panel_sin_cos(k, t);
                (a * a * s * s + b * b * c * c).sqrt()
            }
            Param::Cubic { .. } | Param::EllipseArc { .. } => self.param.speed(t),
        }
    }

    /// `(sin t, cos t)` for `t` in panel `k` of an ellipse table.
    #[inline]
    fn panel_sin_cos(&self, k: usize, t: f64) -> (f64, f64) {
        let (sk, ck) = self.trig[k];
        let (su, cu) = small_sin_cos(t - self.t[k]);
        (sk * cu + ck * su, ck * cu - sk * su)
    }

    /// Point, first and second derivative at `t` in panel `k` (see [`Param::eval`]).
    #[inline]
    pub(crate) fn eval_in(&self, k: usize, t: f64) -> (Vec2, Vec2, Vec2) {
        match self.param {
            Param::Ellipse { a, b } => {
                let (s, c) = self.panel_sin_cos(k, t);
                (
                    Vec2::new(a * c, b * s),
                    Vec2::new(-a * s, b * c),
                    Vec2::new(-a * c, -b * s),
                )
            }
            Param::Cubic { .. } | Param::EllipseArc { .. } => self.param.eval(t),
        }
    }

    /// The panel containing arc length `sigma`: the last boundary with `s ≤ sigma`, kept below
    /// the final boundary. The lookup entry of `sigma`'s bucket and the next one bracket the
    /// answer; a short forward scan finds it, and a binary search within the bracket where the
    /// bucket holds many (graded) panels, so a call costs O(log n) at worst.
    #[inline]
    fn panel(&self, sigma: f64) -> usize {
        let n = self.s.len();
        let m = self.lookup.len();
        let j = (sigma / self.length() * m as f64) as usize; // saturates at 0 for sigma < 0
        if j >= m {
            return n - 2;
        }
        let mut k = self.lookup[j] as usize;
        for _ in 0..8 {
            if !(k + 2 < n && self.s[k + 1] <= sigma) {
                return k;
            }
            k += 1;
        }
        // The answer lies in [k, n − 2]; binary search for the last boundary ≤ sigma.
        let hi = self
            .lookup
            .get(j + 1)
            .map_or(n - 2, |&h| (h as usize + 1).min(n - 2));
        let hi = hi.max(k);
        k + self.s[k + 1..=hi].partition_point(|&x| x <= sigma)
    }

    /// [`Curve::panel`] by binary search (used to build the lookup table).
    fn panel_search(&self, sigma: f64) -> usize {
        let n = self.s.len();
        (self.s.partition_point(|&x| x <= sigma).max(1) - 1).min(n - 2)
    }

    /// The parameter at arc length `sigma ∈ [0, length]` from the piece's start, and the panel
    /// it lies in: the panel's Chebyshev interpolant of `t(s)` where it was verified against
    /// Newton's method, Newton itself elsewhere. No allocation.
    #[inline]
    pub(crate) fn param_at(&self, sigma: f64) -> (f64, usize) {
        let k = self.panel(sigma);
        if let Some(c) = self.cheb.get(k).and_then(|c| c.as_ref()) {
            let ds = self.s[k + 1] - self.s[k];
            let u = ((sigma - self.s[k]) / ds).clamp(0.0, 1.0);
            return (
                clenshaw(c, 2.0 * u - 1.0).clamp(self.t[k], self.t[k + 1]),
                k,
            );
        }
        (self.newton_in(k, sigma), k)
    }

    /// Newton's method for `s(t) = sigma` in panel `k` (started from a cubic Hermite guess).
    fn newton_in(&self, k: usize, sigma: f64) -> f64 {
        let (t0, t1) = (self.t[k], self.t[k + 1]);
        let (s0, s1) = (self.s[k], self.s[k + 1]);
        let ds = s1 - s0;
        if ds <= 0.0 {
            return t0;
        }
        let h = t1 - t0;
        let u = ((sigma - s0) / ds).clamp(0.0, 1.0);
        // Cubic Hermite guess of t(s): slopes dt/ds = 1/v at the ends.
        let (v0, v1) = (self.v[k], self.v[k + 1]);
        let mut t = if v0 > 1e-3 * ds / h && v1 > 1e-3 * ds / h {
            let (m0, m1) = (ds / (v0 * h), ds / (v1 * h));
            let (u2, u3) = (u * u, u * u * u);
            let h10 = u3 - 2.0 * u2 + u;
            let h01 = -2.0 * u3 + 3.0 * u2;
            let h11 = u3 - u2;
            t0 + h * (h01 + h10 * m0 + h11 * m1)
        } else {
            t0 + h * u
        };
        t = t.clamp(t0, t1);
        let target = sigma - s0;
        let (mut lo, mut hi) = (t0, t1);
        // Newton on ∫_{t0}^{t} |p'| = target, safeguarded by bisection. Quadratic convergence:
        // once a step is below 1e-7 of the panel, the remaining error is below ~1e-14 of it
        // squared, i.e. at rounding level, so no further quadrature is spent.
        for _ in 0..8 {
            let f = GL6.integrate(t0, t, |x| self.panel_speed(k, x)) - target;
            if f == 0.0 {
                break;
            }
            if f > 0.0 {
                hi = t;
            } else {
                lo = t;
            }
            let v = self.panel_speed(k, t);
            let mut next = if v > 0.0 { t - f / v } else { 0.5 * (lo + hi) };
            if !(next >= lo && next <= hi) {
                next = 0.5 * (lo + hi);
            }
            let step = (next - t).abs();
            t = next;
            if step <= 1e-7 * h {
                break;
            }
        }
        t
    }

    /// Fits each panel's `t(s)` by a Chebyshev interpolant through Newton solutions and keeps
    /// it where it agrees with Newton to 1e-14 of the piece's length (in position) at 17 test
    /// points.
    fn fit(&mut self) {
        let len = self.length();
        let n = self.s.len() - 1;
        let mut cheb = Vec::with_capacity(n);
        for k in 0..n {
            let (s0, s1) = (self.s[k], self.s[k + 1]);
            let ds = s1 - s0;
            if ds <= 0.0 {
                cheb.push(None);
                continue;
            }
            let mut vals = [0.0; CHEB];
            for (j, v) in vals.iter_mut().enumerate() {
                let x = -(std::f64::consts::PI * (j as f64 + 0.5) / CHEB as f64).cos();
                *v = self.newton_in(k, s0 + ds * 0.5 * (x + 1.0));
            }
            let mut c = [0.0; CHEB];
            for (m, cm) in c.iter_mut().enumerate() {
                let mut sum = 0.0;
                for (j, v) in vals.iter().enumerate() {
                    let ang = std::f64::consts::PI * m as f64 * (j as f64 + 0.5) / CHEB as f64;
                    // Nodes were taken at −cos(...), i.e. x_j = cos(π − …): T_m(x_j) = (−1)^m cos.
                    let sign = if m % 2 == 0 { 1.0 } else { -1.0 };
                    sum += v * sign * ang.cos();
                }
                *cm = sum * 2.0 / CHEB as f64;
            }
            c[0] *= 0.5;
            let vmax = self.v[k]
                .max(self.v[k + 1])
                .max(self.param.speed(0.5 * (self.t[k] + self.t[k + 1])));
            let ok = (0..=16).all(|i| {
                let u = i as f64 / 16.0;
                let exact = self.newton_in(k, s0 + ds * u);
                (clenshaw(&c, 2.0 * u - 1.0) - exact).abs() * vmax <= 1e-14 * len
            });
            cheb.push(ok.then_some(c));
        }
        self.cheb = cheb;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolants_agree_with_newton_and_cover_ellipse_panels() {
        for param in [
            Param::Ellipse {
                a: 0.02,
                b: 0.01 * 2f64.sqrt(),
            },
            Param::Ellipse { a: 1.0, b: 0.05 },
            Param::Cubic {
                p: [
                    Vec2::new(0.0, 0.0),
                    Vec2::new(0.03, -0.02),
                    Vec2::new(0.06, 0.01),
                    Vec2::new(0.05, 0.03),
                ],
            },
        ] {
            let c = Curve::new(param, 64).unwrap();
            let verified = c.cheb.iter().filter(|x| x.is_some()).count();
            // Panels where the interpolant is not verified fall back to Newton (the slender
            // ellipse's ends); elsewhere the fast path covers every panel.
            let slender = matches!(param, Param::Ellipse { a, b } if b < 0.1 * a);
            if slender {
                assert!(verified * 10 >= c.cheb.len() * 9 && verified < c.cheb.len());
            } else {
                assert_eq!(
                    verified,
                    c.cheb.len(),
                    "{param:?}: {verified} of {}",
                    c.cheb.len()
                );
            }
            let len = c.length();
            for i in 0..=20_000 {
                let sigma = len * i as f64 / 20_000.0;
                assert_eq!(c.panel(sigma), c.panel_search(sigma));
                assert_eq!(
                    c.panel(c.s[i % c.s.len()]),
                    c.panel_search(c.s[i % c.s.len()])
                );
            }
            for i in 0..=1000 {
                let sigma = len * (i as f64 + 0.123) / 1000.5;
                let (t, k) = c.param_at(sigma);
                let newton = c.newton_in(k, sigma);
                assert!((t - newton).abs() * c.param.scale() <= 1e-13 * len);
                // And the arc length to t is sigma (16-point rule from the panel start).
                let back = c.s[k] + GL16.integrate(c.t[k], t, |x| c.param.speed(x));
                assert!(
                    (back - sigma).abs() <= 1e-14 * len,
                    "{param:?}: {back} vs {sigma}"
                );
            }
        }
    }

    /// A slender ellipse's table is graded towards the ends of its major axis: O(log ratio)
    /// panels (not O(ratio)), its length the closed form's to 1e-13; one too slender to
    /// tabulate within the bounds, or one whose length overflows, is an error (no hang).
    #[test]
    fn slender_ellipses_are_bounded() {
        for ratio in [1e2, 1e4, 1e7, 1e10] {
            let (a, b) = (0.02, 0.02 / ratio);
            let c = Curve::new(Param::Ellipse { a, b }, 64).unwrap();
            let panels = c.s.len() - 1;
            assert!(
                panels < 315 + 40 * (ratio.log2() as usize),
                "{ratio}: {panels} panels"
            );
            // Perimeter of a slender ellipse: 4a (1 + (m/2)(ln(4/√m) − 1/2) + …), m = (b/a)².
            let m = (b / a).powi(2);
            let approx = 4.0 * a * (1.0 + 0.5 * m * ((4.0 / m.sqrt()).ln() - 0.5));
            assert!((c.length() - approx).abs() <= 1e-13 * approx + 4.0 * a * m * m.sqrt() * 10.0);
            // The panel lookup agrees with the binary search everywhere.
            for i in 0..=10_000 {
                let sigma = c.length() * i as f64 / 10_000.0;
                assert_eq!(c.panel(sigma), c.panel_search(sigma));
            }
            for &x in &c.s {
                assert_eq!(c.panel(x), c.panel_search(x));
            }
        }
        // Even a needle (b/a = 1e-300, a segment traced twice) is tabulated to its length 4a
        // within the bounds.
        let needle = Curve::new(Param::Ellipse { a: 1.0, b: 1e-300 }, 64).unwrap();
        assert!((needle.length() - 4.0).abs() < 1e-13 && needle.s.len() < MAX_PANELS);
        assert_eq!(
            Curve::new(Param::Ellipse { a: 1.0, b: 0.5 }, MAX_PANELS + 1).unwrap_err(),
            TableError::TooExtreme {
                panels: MAX_PANELS + 1
            }
        );
        assert_eq!(
            Curve::new(Param::Ellipse { a: 1e200, b: 1e200 }, 64).unwrap_err(),
            TableError::NotFinite
        );
    }
}
