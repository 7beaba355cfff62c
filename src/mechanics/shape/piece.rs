//! The pieces of a boundary that is not a circle or an ellipse: straight lines, circular arcs
//! (fillets) and cubic Béziers (SVG curves), each traversed with the interior on its left.
//! Frame Σo, lengths in m, angles in rad.
//!
//! **Nearest point on a cubic.** The squared distance `|B(t) − p|²` has its interior minima
//! where the quintic `g(t) = (B(t) − p)·B'(t)` changes sign from − to +. Inside an object,
//! near its medial axis (where the deepest point of a link lies), a cubic can have two local
//! minima of almost equal distance; a start chosen from samples then easily lands in the wrong
//! basin and the distance jumps (the signed distance would no longer be 1-Lipschitz, which the
//! collision search relies on). So [`cubic_nearest_t`] isolates every sign change of `g` by the
//! variation-diminishing property of its Bernstein coefficients (recursive de Casteljau
//! subdivision, as in P. J. Schneider, "Solving the nearest-point-on-curve problem", Graphics
//! Gems I, 1990), solves each −/+ change by safeguarded Newton, and compares those minima with
//! both ends. Hand-written: kurbo's `CubicBez::nearest` approximates the cubic by quadratics to
//! a requested accuracy (more pieces and allocation-free only up to its own limits), which is
//! both slower at rounding-level accuracy and not exact. An elliptical arc (an SVG arc with
//! unequal radii) has at most four normals through a point per turn; [`param_nearest_t`]
//! brackets them by sampling and solves each by Newton's method.

use super::curve::{Curve, Param};
use super::quadrature::{GL16, GL8};
use super::svg::Seg;
use crate::math::geometry::{cross, perp, unit, Vec2};

/// One piece of a boundary.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Piece {
    /// From `a` to `b`; `dir` is the unit direction, `len` the length.
    Line {
        a: Vec2,
        b: Vec2,
        dir: Vec2,
        len: f64,
    },
    /// Centre `c`, radius `r`, from angle `a0` through the signed `sweep` (> 0 counter-clockwise:
    /// a convex fillet, curvature 1/r; < 0: the fillet of a reflex corner, curvature −1/r).
    /// `e0`, `e1` are the unit directions from the centre to the ends (fillets turn by less
    /// than π, so these bound the arc).
    Arc {
        c: Vec2,
        r: f64,
        a0: f64,
        sweep: f64,
        e0: Vec2,
        e1: Vec2,
    },
    /// A smooth parametric piece with its arc-length table.
    Curve(Box<Curve>),
}

/// Point, unit tangent and signed curvature at some place on a piece.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Local {
    pub(crate) point: Vec2,
    pub(crate) tangent: Vec2,
    pub(crate) curvature: f64,
}

/// The nearest point of a piece to some point.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Foot {
    pub(crate) dist: f64,
    /// The nearest point.
    pub(crate) foot: Vec2,
    /// `None` inside the piece (then `normal` is the outward normal there); `Some(0)` at its
    /// start, `Some(1)` at its end (the junction's pseudo-normal decides the side).
    pub(crate) end: Option<u8>,
    pub(crate) normal: Vec2,
}

/// The outward normal of a unit tangent: the tangent turned by −π/2.
#[inline]
pub(crate) fn outward(t: Vec2) -> Vec2 {
    Vec2::new(t.y, -t.x)
}

/// Green's-theorem moments (see [`line_moments`]) of a parametric piece about the point `o`:
/// by the 8-point rule for a cubic, exact (its integrands are polynomials of degree ≤ 11); by
/// the 16-point rule on panels of at most π/8 for an elliptical arc, whose integrands are
/// trigonometric polynomials of degree ≤ 4 (error far below rounding).
pub(crate) fn param_moments(param: &Param, o: Vec2) -> [f64; 4] {
    let (lo, hi) = param.range();
    let mut m = [0.0; 4];
    let integrand = |i: usize, t: f64| {
        let (p, d, _) = param.eval(t);
        let p = p - o;
        let c = cross(p, d);
        match i {
            0 => 0.5 * c,
            1 => p.x * c / 3.0,
            2 => p.y * c / 3.0,
            _ => 0.25 * p.norm_squared() * c,
        }
    };
    for (i, mi) in m.iter_mut().enumerate() {
        *mi = match param {
            Param::EllipseArc { .. } => {
                let n = ((hi - lo) / (std::f64::consts::PI / 8.0)).ceil().max(1.0) as usize;
                (0..n)
                    .map(|k| {
                        let a = lo + (hi - lo) * k as f64 / n as f64;
                        let b = lo + (hi - lo) * (k + 1) as f64 / n as f64;
                        GL16.integrate(a, b, |t| integrand(i, t))
                    })
                    .sum()
            }
            _ => GL8.integrate(lo, hi, |t| integrand(i, t)),
        };
    }
    m
}

/// Green's-theorem moments `[A, ∫x, ∫y, ∫(x²+y²)]` (per unit areal density, about Σo's origin)
/// contributed by the directed segment `p → q` (the triangle origin–p–q).
#[inline]
pub(crate) fn line_moments(p: Vec2, q: Vec2) -> [f64; 4] {
    let c = cross(p, q);
    [
        0.5 * c,
        c * (p.x + q.x) / 6.0,
        c * (p.y + q.y) / 6.0,
        c * (p.x * p.x + p.x * q.x + q.x * q.x + p.y * p.y + p.y * q.y + q.y * q.y) / 12.0,
    ]
}

impl Piece {
    /// A fillet arc (|sweep| < π).
    pub(crate) fn arc(c: Vec2, r: f64, a0: f64, sweep: f64) -> Piece {
        Piece::Arc {
            c,
            r,
            a0,
            sweep,
            e0: unit(a0),
            e1: unit(a0 + sweep),
        }
    }

    /// A line piece.
    pub(crate) fn line(a: Vec2, b: Vec2) -> Piece {
        let d = b - a;
        let len = d.norm();
        Piece::Line {
            a,
            b,
            dir: d / len,
            len,
        }
    }

    /// The piece's length.
    pub(crate) fn len(&self) -> f64 {
        match self {
            Piece::Line { len, .. } => *len,
            Piece::Arc { r, sweep, .. } => r * sweep.abs(),
            Piece::Curve(c) => c.length(),
        }
    }

    /// Start and end points.
    pub(crate) fn ends(&self) -> (Vec2, Vec2) {
        match self {
            Piece::Line { a, b, .. } => (*a, *b),
            Piece::Arc {
                c, r, a0, sweep, ..
            } => (c + unit(*a0) * *r, c + unit(a0 + sweep) * *r),
            Piece::Curve(c) => match c.param {
                Param::Cubic { p } => (p[0], p[3]),
                Param::Ellipse { a, .. } => (Vec2::new(a, 0.0), Vec2::new(a, 0.0)),
                Param::EllipseArc { span, .. } => (c.param.eval(0.0).0, c.param.eval(span).0),
            },
        }
    }

    /// The raw segment of a line or an arc piece (`None` for a curve).
    pub(crate) fn as_seg(&self) -> Option<Seg> {
        match self {
            Piece::Line { a, b, .. } => Some(Seg::Line(*a, *b)),
            Piece::Arc {
                c, r, a0, sweep, ..
            } => Some(Seg::Arc {
                c: *c,
                r: *r,
                a0: *a0,
                sweep: *sweep,
            }),
            Piece::Curve(_) => None,
        }
    }

    /// Unit tangents at the start and at the end.
    pub(crate) fn end_tangents(&self) -> (Vec2, Vec2) {
        match self {
            Piece::Line { dir, .. } => (*dir, *dir),
            Piece::Arc { a0, sweep, .. } => {
                let s = sweep.signum();
                (perp(unit(*a0)) * s, perp(unit(a0 + sweep)) * s)
            }
            Piece::Curve(c) => {
                let (lo, hi) = c.param.range();
                (c.param.tangent(lo), c.param.tangent(hi))
            }
        }
    }

    /// Point, tangent and curvature at arc length `sigma ∈ [0, len]` from the start.
    #[inline]
    pub(crate) fn local(&self, sigma: f64) -> Local {
        match self {
            Piece::Line { a, dir, .. } => Local {
                point: a + dir * sigma,
                tangent: *dir,
                curvature: 0.0,
            },
            Piece::Arc {
                c, r, a0, sweep, ..
            } => {
                let s = sweep.signum();
                let e = unit(a0 + s * sigma / r);
                Local {
                    point: c + e * *r,
                    tangent: perp(e) * s,
                    curvature: s / r,
                }
            }
            Piece::Curve(curve) => {
                let (t, k) = curve.param_at(sigma);
                let (p, d, dd) = curve.eval_in(k, t);
                let v = d.norm();
                let tangent = if v > 1e-12 * curve.param.scale() {
                    d / v
                } else {
                    curve.param.tangent(t)
                };
                Local {
                    point: p,
                    tangent,
                    curvature: curve.param.curvature(t, d, dd),
                }
            }
        }
    }

    /// Green's-theorem moments `[A, ∫x, ∫y, ∫(x²+y²)]` of this piece about the point `o`
    /// (see [`line_moments`]): exact for lines and arcs (a sector minus two triangles),
    /// Gauss–Legendre for curves (see [`param_moments`]). About `o = 0` the arithmetic is that of
    /// Σo's coordinates exactly (`x − 0 = x`).
    pub(crate) fn moments_about(&self, o: Vec2) -> [f64; 4] {
        match self {
            Piece::Line { a, b, .. } => line_moments(a - o, b - o),
            Piece::Arc {
                c, r, a0, sweep, ..
            } => {
                let (p0, p1) = self.ends();
                let (c, p0, p1) = (&(c - o), p0 - o, p1 - o);
                let a1 = a0 + sweep;
                let area = 0.5 * r * r * sweep;
                let r3 = r * r * r / 3.0;
                let ux = r3 * (a1.sin() - a0.sin());
                let uy = r3 * (a0.cos() - a1.cos());
                let sector = [
                    area,
                    c.x * area + ux,
                    c.y * area + uy,
                    c.norm_squared() * area
                        + 2.0 * (c.x * ux + c.y * uy)
                        + r * r * r * r * sweep / 4.0,
                ];
                let t0 = line_moments(*c, p0);
                let t1 = line_moments(p1, *c);
                [0, 1, 2, 3].map(|i| sector[i] - t0[i] - t1[i])
            }
            Piece::Curve(curve) => param_moments(&curve.param, o),
        }
    }

    /// Axis-aligned bounds (conservative for a cubic: its control polygon).
    pub(crate) fn bounds(&self) -> (Vec2, Vec2) {
        let mut lo = Vec2::repeat(f64::INFINITY);
        let mut hi = Vec2::repeat(f64::NEG_INFINITY);
        let mut add = |p: Vec2| {
            lo = lo.inf(&p);
            hi = hi.sup(&p);
        };
        match self {
            Piece::Line { a, b, .. } => {
                add(*a);
                add(*b);
            }
            Piece::Arc {
                c, r, a0, sweep, ..
            } => {
                let (p0, p1) = self.ends();
                add(p0);
                add(p1);
                for k in 0..4 {
                    let ang = k as f64 * std::f64::consts::FRAC_PI_2;
                    if angle_in_arc(ang, *a0, *sweep) {
                        add(c + unit(ang) * *r);
                    }
                }
            }
            Piece::Curve(curve) => match curve.param {
                Param::Cubic { p } => p.iter().for_each(|&q| add(q)),
                Param::Ellipse { a, b } => {
                    add(Vec2::new(-a, -b));
                    add(Vec2::new(a, b));
                }
                Param::EllipseArc {
                    c,
                    rx,
                    ry,
                    rot: (sp, cp),
                    theta0,
                    dir,
                    span,
                } => {
                    // The ends and the extremes in x and y that lie on the arc: x(θ) =
                    // cx + cp rx cos θ − sp ry sin θ is extreme where tan θ = −sp ry/(cp rx).
                    add(curve.param.eval(0.0).0);
                    add(curve.param.eval(span).0);
                    let tx = (-sp * ry).atan2(cp * rx);
                    let ty = (cp * ry).atan2(sp * rx);
                    for base in [tx, ty] {
                        for k in 0..2 {
                            let th = base + std::f64::consts::PI * k as f64;
                            let rel = ((th - theta0) * dir).rem_euclid(std::f64::consts::TAU);
                            if rel <= span {
                                add(super::svg::ellipse_point(c, rx, ry, sp.atan2(cp), th));
                            }
                        }
                    }
                }
            },
        }
        (lo, hi)
    }

    /// The nearest point of this piece to `p`.
    #[inline]
    pub(crate) fn nearest(&self, p: Vec2) -> Foot {
        match self {
            Piece::Line { a, dir, len, .. } => {
                let u = (p - a).dot(dir);
                let (foot, end) = if u <= 0.0 {
                    (*a, Some(0))
                } else if u >= *len {
                    (a + dir * *len, Some(1))
                } else {
                    (a + dir * u, None)
                };
                Foot {
                    dist: (p - foot).norm(),
                    foot,
                    end,
                    normal: outward(*dir),
                }
            }
            Piece::Arc {
                c,
                r,
                sweep,
                e0,
                e1,
                ..
            } => {
                let d = p - c;
                let sg = sweep.signum();
                let rho = d.norm();
                if rho > 0.0 && cross(*e0, d) * sg >= 0.0 && cross(d, *e1) * sg >= 0.0 {
                    let e = d / rho;
                    Foot {
                        dist: (rho - r).abs(),
                        foot: c + e * *r,
                        end: None,
                        normal: e * sg,
                    }
                } else {
                    let (p0, p1) = (c + e0 * *r, c + e1 * *r);
                    let (d0, d1) = ((p - p0).norm(), (p - p1).norm());
                    Foot {
                        dist: d0.min(d1),
                        foot: if d0 <= d1 { p0 } else { p1 },
                        end: Some(if d0 <= d1 { 0 } else { 1 }),
                        normal: Vec2::zeros(),
                    }
                }
            }
            Piece::Curve(curve) => {
                let scale = curve.param.scale();
                let t = match curve.param {
                    Param::Cubic { p: cp } => cubic_nearest_t(&cp, p),
                    _ => param_nearest_t(&curve.param, p),
                };
                let (b, d, _) = curve.param.eval(t);
                let end = if t <= 0.0 {
                    Some(0)
                } else if t >= curve.param.range().1 {
                    Some(1)
                } else {
                    None
                };
                let v = d.norm();
                let tangent = if v > 1e-12 * scale {
                    d / v
                } else {
                    curve.param.tangent(t)
                };
                Foot {
                    dist: (p - b).norm(),
                    foot: b,
                    end,
                    normal: outward(tangent),
                }
            }
        }
    }
}

/// Binomial weights `C(3, i) C(2, j) / C(5, i + j)` of the product of a cubic and a quadratic
/// Bernstein polynomial, indexed `[i][j]`.
const PRODUCT_WEIGHTS: [[f64; 3]; 4] = [
    [1.0, 0.4, 0.1],
    [0.6, 0.6, 0.3],
    [0.3, 0.6, 0.6],
    [0.1, 0.4, 1.0],
];

/// Intervals narrower than this (in `t`) with several sign changes of `g` left are not split
/// further: `g` then has a (near) double root there, where the distance is flat to far below
/// rounding, and the interval's midpoint is taken as a candidate.
const MIN_WIDTH: f64 = 1e-10;

/// The value and derivative (in the local parameter `u ∈ [0, 1]`) of a quintic in Bernstein
/// form, by de Casteljau's algorithm.
#[inline]
fn bernstein5(c: &[f64; 6], u: f64) -> (f64, f64) {
    let mut b = *c;
    for n in (2..6).rev() {
        for k in 0..n {
            b[k] = b[k] * (1.0 - u) + b[k + 1] * u;
        }
    }
    (b[0] * (1.0 - u) + b[1] * u, 5.0 * (b[1] - b[0]))
}

/// The root in `u ∈ [0, 1]` of a quintic in Bernstein form with `c[0] < 0 < c[5]` and exactly
/// one sign change among its coefficients (so exactly one root): Newton's method kept inside a
/// shrinking bracket, bisection when a step would leave it.
fn bernstein5_root(c: &[f64; 6]) -> f64 {
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    // Regula-falsi start from the end coefficients.
    let mut u = c[0] / (c[0] - c[5]);
    for _ in 0..60 {
        let (v, dv) = bernstein5(c, u);
        if v == 0.0 {
            return u;
        }
        if v < 0.0 {
            lo = u;
        } else {
            hi = u;
        }
        let mut next = if dv > 0.0 {
            u - v / dv
        } else {
            0.5 * (lo + hi)
        };
        if !(next > lo && next < hi) {
            next = 0.5 * (lo + hi);
        }
        let step = (next - u).abs();
        u = next;
        // Quadratic convergence: after a step below 1e-9 the error is at rounding level.
        if step <= 1e-9 || hi - lo <= 1e-15 {
            break;
        }
    }
    u
}

/// The parameter `t ∈ [0, 1]` of the point of the cubic Bézier `cp` nearest to `p` (the global
/// minimum of the distance; see the module header). No allocation.
pub(crate) fn cubic_nearest_t(cp: &[Vec2; 4], p: Vec2) -> f64 {
    let q = [cp[0] - p, cp[1] - p, cp[2] - p, cp[3] - p];
    let e = [
        (cp[1] - cp[0]) * 3.0,
        (cp[2] - cp[1]) * 3.0,
        (cp[3] - cp[2]) * 3.0,
    ];
    // Bernstein coefficients of g = (B − p)·B' (degree 5).
    let mut g = [0.0; 6];
    for (i, qi) in q.iter().enumerate() {
        for (j, ej) in e.iter().enumerate() {
            g[i + j] += PRODUCT_WEIGHTS[i][j] * qi.dot(ej);
        }
    }
    let dist2 = |t: f64| {
        let u = 1.0 - t;
        (q[0] * (u * u * u)
            + q[1] * (3.0 * u * u * t)
            + q[2] * (3.0 * u * t * t)
            + q[3] * (t * t * t))
            .norm_squared()
    };
    // The best candidate so far: (squared distance, t).
    let mut best = (dist2(0.0), 0.0);
    let consider = |t: f64, best: &mut (f64, f64)| {
        let d = dist2(t);
        if d < best.0 {
            *best = (d, t);
        }
    };
    consider(1.0, &mut best);
    // |B'| is at most the largest of its Bernstein coefficients e_j (convex hull), so on an
    // interval of half-width h around m the distance is at least |B(m) − p| − speed · h: an
    // interval that cannot beat the best candidate so far is dropped unexamined.
    let speed = e[0].norm().max(e[1].norm()).max(e[2].norm());
    let mut stack = [(0.0f64, 1.0f64, [0.0f64; 6]); 48];
    stack[0] = (0.0, 1.0, g);
    let mut top = 1;
    while top > 0 {
        top -= 1;
        let (lo, hi, c) = stack[top];
        let mid = 0.5 * (lo + hi);
        let dm = dist2(mid);
        if dm < best.0 {
            best = (dm, mid);
        }
        if dm.sqrt() - speed * 0.5 * (hi - lo) > best.0.sqrt() {
            continue;
        }
        let mut changes = 0;
        let mut last = 0.0f64;
        for &ck in &c {
            if ck != 0.0 {
                if last != 0.0 && (ck > 0.0) != (last > 0.0) {
                    changes += 1;
                }
                last = ck;
            }
        }
        if changes == 0 {
            // A root exactly at an end (a split point) shows as a zero end coefficient.
            if c[0] == 0.0 {
                consider(lo, &mut best);
            }
            if c[5] == 0.0 {
                consider(hi, &mut best);
            }
            continue;
        }
        if changes == 1 && c[0] != 0.0 && c[5] != 0.0 {
            // Exactly one root; a minimum of the distance only where g goes from − to +.
            if c[0] < 0.0 {
                consider(lo + (hi - lo) * bernstein5_root(&c), &mut best);
            }
            continue;
        }
        if hi - lo <= MIN_WIDTH || top + 2 > stack.len() {
            continue; // its midpoint is already a candidate
        }
        // Split at the middle (de Casteljau): left coefficients from the first column, right
        // from the diagonal.
        let mut b = c;
        let mut left = [0.0; 6];
        let mut right = [0.0; 6];
        left[0] = b[0];
        right[5] = b[5];
        for n in (1..6).rev() {
            for k in 0..n {
                b[k] = 0.5 * (b[k] + b[k + 1]);
            }
            left[6 - n] = b[0];
            right[n - 1] = b[n - 1];
        }
        stack[top] = (mid, hi, right);
        stack[top + 1] = (lo, mid, left);
        top += 2;
    }
    // Polish the winner to full precision: Newton steps on g(t) = (B − p)·B' (its isolation
    // above ends at MIN_WIDTH or in a bracketed solve), kept only while they bring B closer.
    let point = |t: f64| {
        let u = 1.0 - t;
        q[0] * (u * u * u)
            + q[1] * (3.0 * u * u * t)
            + q[2] * (3.0 * u * t * t)
            + q[3] * (t * t * t)
    };
    let d1 = |t: f64| {
        let u = 1.0 - t;
        e[0] * (u * u) + e[1] * (2.0 * u * t) + e[2] * (t * t)
    };
    let d2 = |t: f64| ((e[1] - e[0]) * (1.0 - t) + (e[2] - e[1]) * t) * 2.0;
    for _ in 0..4 {
        let t = best.1;
        let (r, v) = (point(t), d1(t));
        let slope = v.norm_squared() + r.dot(&d2(t));
        if slope <= 0.0 {
            break;
        }
        let next = (t - r.dot(&v) / slope).clamp(0.0, 1.0);
        let d = dist2(next);
        if d < best.0 {
            best = (d, next);
        } else {
            break;
        }
    }
    best.1
}

/// The parameter of the point of a smooth piece other than a cubic (an elliptical arc) nearest
/// to `p`: `g(t) = (B(t) − p)·B'(t)` sampled at steps of at most π/32 of the eccentric anomaly,
/// each − to + change of sign solved by safeguarded Newton steps, compared with both ends and
/// every sample. For an ellipse `g` is a trigonometric polynomial of degree 2 (at most four
/// roots a turn), so two roots hide between samples only where the distance is flat to the
/// third order in the step. No allocation.
pub(crate) fn param_nearest_t(param: &Param, p: Vec2) -> f64 {
    let (lo, hi) = param.range();
    let n = (((hi - lo) / (std::f64::consts::PI / 32.0)).ceil() as usize).clamp(2, 4096);
    let g = |t: f64| {
        let (b, d, dd) = param.eval(t);
        let r = b - p;
        (r.dot(&d), d.norm_squared() + r.dot(&dd), r.norm_squared())
    };
    let mut best = (f64::INFINITY, lo);
    let (mut t_prev, mut g_prev) = (lo, g(lo));
    if g_prev.2 < best.0 {
        best = (g_prev.2, lo);
    }
    for k in 1..=n {
        let t = if k == n {
            hi
        } else {
            lo + (hi - lo) * k as f64 / n as f64
        };
        let gt = g(t);
        if gt.2 < best.0 {
            best = (gt.2, t);
        }
        if g_prev.0 < 0.0 && gt.0 > 0.0 {
            // A minimum of the distance in (t_prev, t): Newton kept in the bracket.
            let (mut a, mut b) = (t_prev, t);
            let mut x = 0.5 * (a + b);
            for _ in 0..60 {
                let (v, dv, d2) = g(x);
                if d2 < best.0 {
                    best = (d2, x);
                }
                if v == 0.0 {
                    break;
                }
                if v < 0.0 {
                    a = x;
                } else {
                    b = x;
                }
                let mut next = if dv > 0.0 { x - v / dv } else { 0.5 * (a + b) };
                if !(next > a && next < b) {
                    next = 0.5 * (a + b);
                }
                let step = (next - x).abs();
                x = next;
                if step <= 1e-15 * (hi - lo).max(1.0) || b - a <= 1e-16 * (hi - lo) {
                    break;
                }
            }
            let d2 = g(x).2;
            if d2 < best.0 {
                best = (d2, x);
            }
        }
        (t_prev, g_prev) = (t, gt);
    }
    best.1
}

/// Whether the direction angle `phi` lies on the arc from `a0` through the signed `sweep`.
#[inline]
pub(crate) fn angle_in_arc(phi: f64, a0: f64, sweep: f64) -> bool {
    let rel = ((phi - a0) * sweep.signum()).rem_euclid(std::f64::consts::TAU);
    rel <= sweep.abs()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The nearest point is never farther than the best of 4001 samples of the cubic, for
    /// points all over (and around) the two-cubic path of the collision tests, including those
    /// near its medial axis where a cubic has two almost equally near local minima.
    #[test]
    fn cubic_nearest_is_global() {
        let v = Vec2::new;
        let cubics = [
            [v(0.0, 0.0), v(0.03, -0.02), v(0.06, 0.01), v(0.05, 0.03)],
            [v(0.05, 0.03), v(0.04, 0.05), v(0.01, 0.04), v(0.0, 0.0)],
            // An S-curve and a loop-like cubic.
            [v(0.0, 0.0), v(0.05, 0.04), v(-0.01, 0.04), v(0.04, 0.0)],
            [v(0.0, 0.0), v(0.06, 0.05), v(-0.02, 0.05), v(0.04, 0.0)],
        ];
        let mut rng = 0x9e37_79b9_7f4a_7c15u64;
        let mut uniform = move || {
            rng = rng
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (rng >> 11) as f64 / (1u64 << 53) as f64
        };
        let bez = |c: &[Vec2; 4], t: f64| {
            let u = 1.0 - t;
            c[0] * (u * u * u)
                + c[1] * (3.0 * u * u * t)
                + c[2] * (3.0 * u * t * t)
                + c[3] * (t * t * t)
        };
        for c in &cubics {
            for _ in 0..1500 {
                let p = v(-0.02 + 0.1 * uniform(), -0.03 + 0.1 * uniform());
                let d = (bez(c, cubic_nearest_t(c, p)) - p).norm();
                let dense = (0..=4000)
                    .map(|i| (bez(c, i as f64 / 4000.0) - p).norm())
                    .fold(f64::INFINITY, f64::min);
                assert!(d <= dense + 1e-15, "{c:?}, {p:?}: {d} > sampled {dense}");
            }
        }
    }
}
