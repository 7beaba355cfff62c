//! Simple outlines only (`docs/scenario.md#objectshape`): whether a closed
//! outline crosses, touches or retraces itself, in O(n log n) for n segments.
//!
//! **Polygons** ([`check_polygon`]): the Shamos–Hoey sweep (M. I. Shamos, D. Hoey, "Geometric
//! intersection problems", FOCS 1976) over the edges: the edges that meet a vertical line moving
//! from left to right are kept ordered from bottom to top (a `BTreeSet`); an edge is compared
//! only with its neighbours in that order when it enters, and its two neighbours with each other
//! when it leaves. If any two edges meet, two that meet are neighbours at some event no later
//! than the leftmost meeting point, so the sweep finds a meeting whenever there is one: n log n
//! for n edges, whatever their shape. Every decision is an orientation test done exactly (the
//! `robust` crate's adaptive predicates of J. R. Shewchuk), so touching (a vertex on another
//! edge, two equal vertices) and overlapping (a spike that folds back, an outline traced twice)
//! are seen as such and the bottom-to-top order of the sweep is never inconsistent. Ties of the
//! sweep are broken lexicographically (x, then y), which treats vertical edges as a sweep line
//! turned by an infinitesimal angle would. Consecutive edges share their common vertex and meet
//! nowhere else unless they fold back onto each other; equal vertices are found first, by
//! sorting.
//!
//! **Paths** ([`check_path`]): lines, circular and elliptical arcs and cubics. Each curve is
//! flattened into chords whose vertices lie on it, to a deviation of at most [`FLATNESS`] × the
//! outline's size (adaptively, bounded by its sub-control polygon or its sagitta), and the
//! closed polygon of all chords is swept as above. Where two chords meet and one of them stands
//! for a curve, the meeting is confirmed on the curves themselves: Newton's method on
//! `A(s) = B(t)` from the chords' meeting; if it converges within the two sub-pieces, that is
//! the crossing. Otherwise (two curves that come close without meeting, or touch tangentially)
//! the two chords are halved and the sweep runs again; sub-pieces shorter than 1e-12 of the
//! outline's size that still meet are reported as touching (at the contract's accuracy of 1e-12
//! of the perimeter they do). Tangent-continuous junctions are consecutive chords and never a
//! crossing. Limitations: two parts that cross twice within [`FLATNESS`] × size of each other
//! without their chords meeting (a sliver of 1e-7 of the size), or a curve that touches another
//! part tangentially from the side its chords do not reach, are not seen.
//!
//! Frame Σo, metres. Hand-written rather than taken from a crate: geo's validation and sweep
//! need geo's types and report every intersection (O((n + k) log n), far more code); here one
//! meeting decides, and curves need the confirmation above.

use super::svg::Seg;
use crate::math::geometry::{cross, Vec2};
use robust::{orient2d, Coord};
use std::cmp::Ordering;
use std::collections::BTreeSet;

/// Chord deviation from its curve, relative to the outline's size (bounding-box diagonal).
pub(crate) const FLATNESS: f64 = 1e-7;
/// Sweeps with chords halved before a meeting of sub-pieces that is not confirmed on the
/// curves is taken as a touch.
const MAX_REFINE: usize = 64;

#[inline]
fn orient(a: Vec2, b: Vec2, c: Vec2) -> f64 {
    orient2d(
        Coord { x: a.x, y: a.y },
        Coord { x: b.x, y: b.y },
        Coord { x: c.x, y: c.y },
    )
}

#[inline]
fn lex(a: Vec2, b: Vec2) -> Ordering {
    a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y))
}

/// An edge in the sweep's order: left and right end (lexicographic), its index.
#[derive(Clone, Copy, Debug)]
struct Active {
    l: Vec2,
    r: Vec2,
    id: usize,
}

impl PartialEq for Active {
    fn eq(&self, other: &Self) -> bool {
        self.id == other.id
    }
}
impl Eq for Active {}
impl PartialOrd for Active {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Active {
    /// Bottom to top at the sweep line, for edges that are both crossed by it and do not cross
    /// each other (which is all the sweep compares until it finds a meeting): the edge that
    /// starts later lies above or below the other's line by where it starts (or, starting on
    /// that line, by where it ends). Collinear edges (an overlap, which the sweep reports) are
    /// ordered by index.
    fn cmp(&self, other: &Self) -> Ordering {
        if self.id == other.id {
            return Ordering::Equal;
        }
        let (a, b, flip) = if lex(self.l, other.l) != Ordering::Greater {
            (self, other, false)
        } else {
            (other, self, true)
        };
        let mut o = orient(a.l, a.r, b.l);
        if o == 0.0 {
            o = orient(a.l, a.r, b.r);
        }
        let ord = if o > 0.0 {
            Ordering::Less
        } else if o < 0.0 {
            Ordering::Greater
        } else {
            a.id.cmp(&b.id)
        };
        if flip {
            ord.reverse()
        } else {
            ord
        }
    }
}

/// Whether `p` (known to lie on the line of `a`–`b`) lies on the closed segment.
#[inline]
fn within(a: Vec2, b: Vec2, p: Vec2) -> bool {
    p.x >= a.x.min(b.x) && p.x <= a.x.max(b.x) && p.y >= a.y.min(b.y) && p.y <= a.y.max(b.y)
}

/// Where the closed segments `a`–`b` and `c`–`d` meet (a point they share), if they do.
fn meet(a: Vec2, b: Vec2, c: Vec2, d: Vec2) -> Option<Vec2> {
    let (d1, d2, d3, d4) = (
        orient(c, d, a),
        orient(c, d, b),
        orient(a, b, c),
        orient(a, b, d),
    );
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        // A proper crossing: where a–b meets the line of c–d.
        let t = d1 / (d1 - d2);
        return Some(a + (b - a) * t);
    }
    if d1 == 0.0 && within(c, d, a) {
        return Some(a);
    }
    if d2 == 0.0 && within(c, d, b) {
        return Some(b);
    }
    if d3 == 0.0 && within(a, b, c) {
        return Some(c);
    }
    if d4 == 0.0 && within(a, b, d) {
        return Some(d);
    }
    None
}

/// The sweep over the closed polygon `v` (edge i from `v[i]` to `v[i+1]`, cyclically; no two
/// consecutive vertices equal): `Err((i, j, point))` for two edges that meet other than
/// consecutive ones at their common vertex.
fn sweep(v: &[Vec2]) -> Result<(), (usize, usize, Vec2)> {
    let n = v.len();
    if n < 3 {
        return Ok(());
    }
    // Equal vertices: the outline touches itself there.
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_unstable_by(|&i, &j| lex(v[i], v[j]));
    for w in order.windows(2) {
        if v[w[0]] == v[w[1]] {
            let (i, j) = (w[0].min(w[1]), w[0].max(w[1]));
            return Err((i, j, v[i]));
        }
    }
    let edge = |i: usize| {
        let (a, b) = (v[i], v[(i + 1) % n]);
        if lex(a, b) == Ordering::Less {
            Active { l: a, r: b, id: i }
        } else {
            Active { l: b, r: a, id: i }
        }
    };
    // Two edges that meet, other than consecutive ones at their common vertex (those meet
    // elsewhere only when they fold back: collinear and leaving it in the same direction).
    let test = |i: usize, j: usize| -> Option<Vec2> {
        let (a, b) = (v[i], v[(i + 1) % n]);
        let (c, d) = (v[j], v[(j + 1) % n]);
        if (i + 1) % n == j || (j + 1) % n == i {
            let (p, f, g) = if (i + 1) % n == j {
                (b, a, d)
            } else {
                (a, b, c)
            };
            let fold = orient(p, f, g) == 0.0 && (f - p).dot(&(g - p)) > 0.0;
            return fold.then(|| {
                if (f - p).norm() < (g - p).norm() {
                    f
                } else {
                    g
                }
            });
        }
        meet(a, b, c, d)
    };
    // Events: (point, 0 = leave, 1 = enter, edge); at one point edges leave before others enter.
    let mut events: Vec<(Vec2, u8, usize)> = Vec::with_capacity(2 * n);
    for i in 0..n {
        let e = edge(i);
        events.push((e.l, 1, i));
        events.push((e.r, 0, i));
    }
    events.sort_unstable_by(|a, b| lex(a.0, b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
    let mut status: BTreeSet<Active> = BTreeSet::new();
    let check = |i: usize, j: usize| test(i, j).map(|p| (i.min(j), i.max(j), p));
    for &(_, kind, i) in &events {
        let e = edge(i);
        if kind == 1 {
            let below = status.range(..e).next_back().copied();
            let above = status.range(e..).next().copied();
            for other in [below, above].into_iter().flatten() {
                if let Some(found) = check(i, other.id) {
                    return Err(found);
                }
            }
            status.insert(e);
        } else {
            let below = status.range(..e).next_back().copied();
            let above = status.range(e..).nth(1).copied();
            if !status.remove(&e) {
                // Cannot happen with exact predicates before a meeting is found; stop safely
                // with the edge's end as the place where the order broke down.
                return Err((i, i, e.r));
            }
            if let (Some(b), Some(a)) = (below, above) {
                if let Some(found) = check(b.id, a.id) {
                    return Err(found);
                }
            }
        }
    }
    Ok(())
}

/// Whether the polygon of `vertices` (either orientation) is simple: `Err((edge, edge,
/// point))` for two edges that cross, touch or overlap (edge i from `vertices[i]`).
pub(crate) fn check_polygon(vertices: &[Vec2]) -> Result<(), (usize, usize, Vec2)> {
    sweep(vertices)
}

/// A chord of the flattened path: segment `seg`, parameters `t0 … t1` of it (lines: the whole).
#[derive(Clone, Copy, Debug)]
struct Chord {
    seg: usize,
    t0: f64,
    t1: f64,
}

/// Point and derivative of segment `s` at `t ∈ [0, 1]`.
fn eval(s: &Seg, t: f64) -> (Vec2, Vec2) {
    match *s {
        Seg::Line(a, b) => (a + (b - a) * t, b - a),
        Seg::Cubic(p) => {
            let u = 1.0 - t;
            let pt = p[0] * (u * u * u)
                + p[1] * (3.0 * u * u * t)
                + p[2] * (3.0 * u * t * t)
                + p[3] * (t * t * t);
            let d =
                ((p[1] - p[0]) * (u * u) + (p[2] - p[1]) * (2.0 * u * t) + (p[3] - p[2]) * (t * t))
                    * 3.0;
            (pt, d)
        }
        Seg::Arc { c, r, a0, sweep } => {
            let (sa, ca) = (a0 + sweep * t).sin_cos();
            (c + Vec2::new(ca, sa) * r, Vec2::new(-sa, ca) * (r * sweep))
        }
        Seg::EllipseArc {
            c,
            rx,
            ry,
            phi,
            theta0,
            dtheta,
        } => {
            let (sp, cp) = phi.sin_cos();
            let (st, ct) = (theta0 + dtheta * t).sin_cos();
            let turn = |u: f64, v: f64| Vec2::new(cp * u - sp * v, sp * u + cp * v);
            (c + turn(rx * ct, ry * st), turn(-rx * st, ry * ct) * dtheta)
        }
    }
}

/// The largest distance of segment `s` between `t0` and `t1` from the chord of those points
/// (an upper bound for a cubic, by its sub-control polygon; the sagitta of an arc; the
/// midpoint's distance, doubled, for an elliptical arc of at most π/8).
fn deviation(s: &Seg, t0: f64, t1: f64) -> f64 {
    let (a, _) = eval(s, t0);
    let (b, _) = eval(s, t1);
    let dist = |p: Vec2| {
        let d = b - a;
        let l = d.norm();
        if l > 0.0 {
            (cross(d, p - a) / l).abs()
        } else {
            (p - a).norm()
        }
    };
    match *s {
        Seg::Line(..) => 0.0,
        Seg::Cubic(p) => {
            let sub = sub_cubic(&p, t0, t1);
            dist(sub[1]).max(dist(sub[2]))
        }
        Seg::Arc { r, sweep, .. } => {
            let half = 0.5 * (sweep * (t1 - t0)).abs();
            if half >= std::f64::consts::FRAC_PI_2 {
                2.0 * r
            } else {
                r * (1.0 - half.cos())
            }
        }
        Seg::EllipseArc { dtheta, .. } => {
            if (dtheta * (t1 - t0)).abs() > std::f64::consts::PI / 8.0 {
                f64::INFINITY
            } else {
                2.0 * dist(eval(s, 0.5 * (t0 + t1)).0)
            }
        }
    }
}

/// The control points of the cubic `p` between parameters `t0` and `t1`: the blossom
/// values b(t0,t0,t0), b(t0,t0,t1), b(t0,t1,t1), b(t1,t1,t1).
fn sub_cubic(p: &[Vec2; 4], t0: f64, t1: f64) -> [Vec2; 4] {
    let blossom = |u: f64, v: f64, w: f64| {
        let lerp = |a: Vec2, b: Vec2, t: f64| a + (b - a) * t;
        let q = [
            lerp(p[0], p[1], u),
            lerp(p[1], p[2], u),
            lerp(p[2], p[3], u),
        ];
        let r = [lerp(q[0], q[1], v), lerp(q[1], q[2], v)];
        lerp(r[0], r[1], w)
    };
    [
        blossom(t0, t0, t0),
        blossom(t0, t0, t1),
        blossom(t0, t1, t1),
        blossom(t1, t1, t1),
    ]
}

/// Whether the closed path of `segs` (consecutive, the last ending where the first starts) is
/// simple: `Err((seg, seg, point))` for two segments (or one curve with itself) that cross,
/// touch or overlap, at a point they share.
pub(crate) fn check_path(segs: &[Seg]) -> Result<(), (usize, usize, Vec2)> {
    if segs.is_empty() {
        return Ok(());
    }
    let (mut lo, mut hi) = (Vec2::repeat(f64::INFINITY), Vec2::repeat(f64::NEG_INFINITY));
    for s in segs {
        for k in 0..=8 {
            let (p, _) = eval(s, k as f64 / 8.0);
            lo = lo.inf(&p);
            hi = hi.sup(&p);
        }
    }
    let size = (hi - lo).norm();
    let eps = FLATNESS * size;
    // Flatten: each segment into chords of deviation ≤ eps (at most 2^16 per segment).
    let mut chords: Vec<Chord> = Vec::new();
    for (k, s) in segs.iter().enumerate() {
        if matches!(s, Seg::Line(..)) {
            chords.push(Chord {
                seg: k,
                t0: 0.0,
                t1: 1.0,
            });
            continue;
        }
        let mut stack = vec![(0.0f64, 1.0f64, 0u32)];
        while let Some((t0, t1, depth)) = stack.pop() {
            if depth >= 16 || deviation(s, t0, t1) <= eps {
                chords.push(Chord { seg: k, t0, t1 });
            } else {
                let m = 0.5 * (t0 + t1);
                stack.push((m, t1, depth + 1));
                stack.push((t0, m, depth + 1));
            }
        }
    }
    let curved = |c: &Chord| !matches!(segs[c.seg], Seg::Line(..));
    for _ in 0..MAX_REFINE {
        // The polygon of the chords' start points, zero-length chords left out.
        let mut v: Vec<Vec2> = Vec::with_capacity(chords.len());
        let mut of: Vec<usize> = Vec::with_capacity(chords.len());
        for (k, c) in chords.iter().enumerate() {
            let p = eval(&segs[c.seg], c.t0).0;
            if v.last() != Some(&p) {
                v.push(p);
                of.push(k);
            }
        }
        while v.len() > 1 && v.first() == v.last() {
            v.pop();
            of.pop();
        }
        let Err((i, j, point)) = sweep(&v) else {
            return Ok(());
        };
        // The chords behind polygon edges i and j.
        let (ci, cj) = (of[i], of[j]);
        let (a, b) = (chords[ci], chords[cj]);
        if !curved(&a) && !curved(&b) {
            return Err((a.seg, b.seg, point));
        }
        if let Some(p) = confirm(segs, &a, &b, point, size) {
            return Err((a.seg, b.seg, p));
        }
        let short = |c: &Chord| {
            !curved(c)
                || (eval(&segs[c.seg], c.t1).0 - eval(&segs[c.seg], c.t0).0).norm() <= 1e-12 * size
        };
        if short(&a) && short(&b) {
            return Err((a.seg, b.seg, point));
        }
        // Halve the curve chords of the meeting and sweep again.
        let mut next = Vec::with_capacity(chords.len() + 2);
        for (k, c) in chords.iter().enumerate() {
            if (k == ci || k == cj) && curved(c) {
                let m = 0.5 * (c.t0 + c.t1);
                next.push(Chord {
                    seg: c.seg,
                    t0: c.t0,
                    t1: m,
                });
                next.push(Chord {
                    seg: c.seg,
                    t0: m,
                    t1: c.t1,
                });
            } else {
                next.push(*c);
            }
        }
        chords = next;
    }
    // Still meeting after every halving: at the precision of the refinement they touch.
    Err((0, 0, eval(&segs[0], 0.0).0))
}

/// The point where the sub-pieces of chords `a` and `b` meet, by Newton's method on
/// `A(s) − B(t) = 0` from the chords' meeting `start`, if it converges inside both (to 1e-13
/// of the outline's `size`) and is not the common end of consecutive segments or one place
/// of one curve.
fn confirm(segs: &[Seg], a: &Chord, b: &Chord, start: Vec2, size: f64) -> Option<Vec2> {
    let (sa, sb) = (&segs[a.seg], &segs[b.seg]);
    // Start parameters: where `start` divides each chord.
    let frac = |c: &Chord, s: &Seg| {
        let (p, q) = (eval(s, c.t0).0, eval(s, c.t1).0);
        let d = q - p;
        let l2 = d.norm_squared();
        let u = if l2 > 0.0 {
            ((start - p).dot(&d) / l2).clamp(0.0, 1.0)
        } else {
            0.5
        };
        c.t0 + (c.t1 - c.t0) * u
    };
    let (mut s, mut t) = (frac(a, sa), frac(b, sb));
    for _ in 0..50 {
        let (pa, da) = eval(sa, s);
        let (pb, db) = eval(sb, t);
        let r = pa - pb;
        if r.norm() <= 1e-13 * size {
            break;
        }
        // J = [da, −db]; solve J (Δs, Δt) = −r by Cramer's rule.
        let det = cross(da, -db);
        if det == 0.0 || !det.is_finite() {
            return None;
        }
        let ds = cross(-r, -db) / det;
        let dt = cross(da, -r) / det;
        s = (s + ds).clamp(0.0, 1.0);
        t = (t + dt).clamp(0.0, 1.0);
    }
    let (pa, _) = eval(sa, s);
    let (pb, _) = eval(sb, t);
    if (pa - pb).norm() > 1e-13 * size {
        return None;
    }
    // Inside both sub-pieces (with a margin of a tenth of each).
    let inside = |c: &Chord, x: f64| {
        let m = 0.1 * (c.t1 - c.t0);
        x >= c.t0 - m && x <= c.t1 + m
    };
    if !(inside(a, s) && inside(b, t)) {
        return None;
    }
    let n = segs.len();
    if a.seg == b.seg && (s - t).abs() <= 1e-9 {
        return None;
    }
    let ends = |x: f64| !(1e-9..=1.0 - 1e-9).contains(&x);
    if a.seg != b.seg
        && ((a.seg + 1) % n == b.seg || (b.seg + 1) % n == a.seg)
        && ends(s)
        && ends(t)
    {
        return None;
    }
    Some(0.5 * (pa + pb))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, PI};

    fn v(x: f64, y: f64) -> Vec2 {
        Vec2::new(x, y)
    }

    #[test]
    fn polygons_simple_crossing_touching_and_folding() {
        let square = [v(0.0, 0.0), v(1.0, 0.0), v(1.0, 1.0), v(0.0, 1.0)];
        assert!(check_polygon(&square).is_ok());
        // Bow tie: edges 0 and 2 cross at (0.5, 0.5).
        let bow = [v(0.0, 0.0), v(1.0, 1.0), v(1.0, 0.0), v(0.0, 1.0)];
        let (i, j, p) = check_polygon(&bow).unwrap_err();
        assert_eq!((i, j), (0, 2));
        assert!((p - v(0.5, 0.5)).norm() < 1e-15);
        // A vertex on another edge.
        let touch = [
            v(0.0, 0.0),
            v(2.0, 0.0),
            v(2.0, 2.0),
            v(1.0, 0.0),
            v(0.0, 2.0),
        ];
        let (_, _, p) = check_polygon(&touch).unwrap_err();
        assert_eq!(p, v(1.0, 0.0));
        // A spike folding back along its edge.
        let spike = [v(0.0, 0.0), v(2.0, 0.0), v(1.0, 0.0), v(1.0, 1.0)];
        assert!(check_polygon(&spike).is_err());
        // Two equal vertices (a figure eight through one point).
        let eight = [
            v(0.0, 0.0),
            v(1.0, 1.0),
            v(2.0, 0.0),
            v(2.0, 2.0),
            v(1.0, 1.0),
            v(0.0, 2.0),
        ];
        let (_, _, p) = check_polygon(&eight).unwrap_err();
        assert_eq!(p, v(1.0, 1.0));
        // Vertical edges, collinear consecutive edges and a reflex vertex are fine.
        let l_shape = [
            v(0.0, 0.0),
            v(1.0, 0.0),
            v(2.0, 0.0),
            v(2.0, 1.0),
            v(1.0, 1.0),
            v(1.0, 2.0),
            v(0.0, 2.0),
            v(0.0, 1.0),
        ];
        assert!(check_polygon(&l_shape).is_ok());
    }

    /// The sweep agrees with the all-pairs test on random polygons (many of them not simple,
    /// many with collinear and touching edges on a coarse grid).
    #[test]
    fn sweep_agrees_with_all_pairs() {
        let mut rng = 0x5eed_1234_abcd_u64;
        let mut next = move || {
            rng = rng
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (rng >> 40) as f64 / (1u64 << 24) as f64
        };
        let mut simple = 0;
        for case in 0..4000 {
            let n = 3 + case % 9;
            let pts: Vec<Vec2> = (0..n)
                .map(|k| {
                    if case % 2 == 0 {
                        // Star-shaped around the origin (often simple).
                        let a = std::f64::consts::TAU * (k as f64 + 0.5 * next()) / n as f64;
                        let r = 0.5 + next();
                        v(
                            (r * a.cos() * 8.0).round() / 8.0,
                            (r * a.sin() * 8.0).round() / 8.0,
                        )
                    } else {
                        v((next() * 4.0).round(), (next() * 4.0).round())
                    }
                })
                .collect();
            if (0..n).any(|i| pts[i] == pts[(i + 1) % n]) {
                continue;
            }
            let mut brute = false;
            for i in 0..n {
                for j in i + 1..n {
                    let (a, b) = (pts[i], pts[(i + 1) % n]);
                    let (c, d) = (pts[j], pts[(j + 1) % n]);
                    let hit = if j == i + 1 {
                        orient(b, a, d) == 0.0 && (a - b).dot(&(d - b)) > 0.0
                    } else if i == 0 && j == n - 1 {
                        orient(a, b, c) == 0.0 && (b - a).dot(&(c - a)) > 0.0
                    } else {
                        meet(a, b, c, d).is_some()
                    };
                    brute |= hit;
                }
            }
            simple += usize::from(!brute);
            assert_eq!(check_polygon(&pts).is_err(), brute, "case {case}: {pts:?}");
        }
        assert!(simple > 500, "{simple} simple polygons");
    }

    #[test]
    fn paths_of_curves() {
        // A circle of two arcs is simple: tangent-continuous junctions are no crossing.
        let circle = [
            Seg::Arc {
                c: v(0.0, 0.0),
                r: 0.05,
                a0: 0.0,
                sweep: PI,
            },
            Seg::Arc {
                c: v(0.0, 0.0),
                r: 0.05,
                a0: PI,
                sweep: PI,
            },
        ];
        assert!(check_path(&circle).is_ok());
        // A cubic that loops over itself crosses itself, at a point on the curve.
        let lp = [
            Seg::Cubic([v(0.0, 0.0), v(0.06, 0.05), v(-0.02, 0.05), v(0.04, 0.0)]),
            Seg::Line(v(0.04, 0.0), v(0.0, 0.0)),
        ];
        let (i, j, p) = check_path(&lp).unwrap_err();
        assert_eq!((i, j), (0, 0));
        // The cubic is symmetric about x = 0.02 and y(t) = 0.15 t (1 − t): the crossing is at
        // x = 0.02, at the t that y gives.
        assert!((p.x - 0.02).abs() < 1e-13, "{p:?}");
        let t = 0.5 * (1.0 - (1.0 - 4.0 * p.y / 0.15).sqrt());
        assert!((eval(&lp[0], t).0 - p).norm() < 1e-12, "{p:?}");
        // A wall 1e-6 m beside the arc's extreme point (0.1, 0.05) leaves the path simple; a
        // wall 1e-6 m inside cuts the arc there.
        let walled = |x: f64| {
            [
                Seg::Line(v(0.0, 0.0), v(0.05, 0.0)),
                Seg::Arc {
                    c: v(0.05, 0.05),
                    r: 0.05,
                    a0: -FRAC_PI_2,
                    sweep: PI,
                },
                Seg::Line(v(0.05, 0.1), v(x, 0.12)),
                Seg::Line(v(x, 0.12), v(x, -0.02)),
                Seg::Line(v(x, -0.02), v(0.0, -0.02)),
                Seg::Line(v(0.0, -0.02), v(0.0, 0.0)),
            ]
        };
        assert!(check_path(&walled(0.1 + 1e-6)).is_ok());
        let (i, j, p) = check_path(&walled(0.1 - 1e-6)).unwrap_err();
        assert_eq!((i.min(j), i.max(j)), (1, 3));
        assert!((p.x - (0.1 - 1e-6)).abs() < 1e-15);
        assert!(((p - v(0.05, 0.05)).norm() - 0.05).abs() < 1e-15);
    }
}
