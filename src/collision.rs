//! The `collision` status of `docs/scenario.md#collision`: a finger's chain (segments base →
//! each joint → tip-circle centre) entering the object deeper than 1e-6 m, a tip circle
//! overlapping the object by more than 1e-6 m away from its own contact, or two tip circles
//! overlapping by more than 1e-6 m. Link–link and link–other-tip crossings are not collisions.
//!
//! **Frames and units.** Finger geometry in Σb (m); the outline in Σo, placed by the object
//! pose; points are mapped into Σo (one inverse pose per call).
//!
//! **Definitions.** A segment's depth is the largest distance to the boundary among its points
//! inside the object (`max(0, −sd)` over the segment, sd the signed distance). A tip circle's
//! overlap is `r_f − dist(centre, object)`: the contact itself is a local distance minimum of
//! exactly `r_f` (the tip touches there with κo + κf > 0), so the overlap is positive only where
//! another part of the object comes closer, which is what "away from its own contact" asks; the
//! contact therefore needs no special treatment. Given the contact, a convex object skips the
//! query (the distance is then exactly `r_f`).
//!
//! **Cost.** No allocation. A circle's segment depth is closed-form; an ellipse's is zero unless
//! the segment meets the interior (a quadratic in the scaled frame), then a golden-section
//! search of the concave depth along the chord. Polygons and paths use the signed distance
//! (analytic per line and arc piece; the global nearest point of a cubic piece by isolating the
//! roots of a quintic, see `shape/piece.rs`, so that the signed distance is the true one and
//! hence 1-Lipschitz) in a Lipschitz branch-and-bound along the segment that stops as soon as
//! no sub-interval can exceed the threshold.
//!
//! **What the next layer calls.** Per finger per point: [`FingerBody::set`]`(&kin, r_f,
//! Some((contact_point_b, outward_normal_b)))` on a reused body (the finger's placed
//! kinematics, any number n of joints: n + 1 segments base → joint 1 → … → joint n →
//! tip-circle centre), or for a locator [`FingerBody::set_tip`] (its tip circle alone); then [`check`]`(&outline, &object_pose, &bodies)` → `Option<Collision>`
//! (the first collision, fingers in order, segments before the tip, tip pairs last).

use crate::chain::Kinematics;
use crate::geometry::{Pose, Vec2};
use crate::shape::Outline;

/// Penetration (m) above which a collision is reported.
pub const TOLERANCE: f64 = 1e-6;

/// The collision geometry of one finger of any number of joints, in Σb. The points live in a
/// reused buffer: refilling a body allocates nothing once it has held as many points.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FingerBody {
    /// The base origin and the n joint points (a revolute joint's rotation centre, a
    /// prismatic joint's frame after it moves), base first.
    pub points: Vec<Vec2>,
    /// Fingertip-circle centre.
    pub tip: Vec2,
    /// Fingertip radius r_f (m).
    pub tip_radius: f64,
    /// The contact point and the object's outward unit normal there (Σb). On a convex object a
    /// tip centred at `contact + r_f · normal` cannot overlap it, which saves the distance query.
    pub contact: Option<(Vec2, Vec2)>,
}

impl FingerBody {
    /// The geometry of a chain as `kin` evaluated it (at its joint values, placed at its
    /// base), with tip radius `tip_radius`, touching the object at `contact` (point and outward
    /// unit normal, Σb) if known.
    pub fn new(kin: &Kinematics, tip_radius: f64, contact: Option<(Vec2, Vec2)>) -> FingerBody {
        let mut body = FingerBody::default();
        body.set(kin, tip_radius, contact);
        body
    }

    /// Refills the body with the geometry of [`FingerBody::new`].
    pub fn set(&mut self, kin: &Kinematics, tip_radius: f64, contact: Option<(Vec2, Vec2)>) {
        self.points.clear();
        self.points.push(kin.base.p);
        self.points
            .extend((0..kin.len()).map(|j| kin.joint_point(j)));
        self.tip = kin.p_kf;
        self.tip_radius = tip_radius;
        self.contact = contact;
    }

    /// Refills the body with a tip circle alone (centre `tip`, Σb), no segments: a locator's
    /// body (`docs/scenario.md#locators-and-clamps`).
    pub fn set_tip(&mut self, tip: Vec2, tip_radius: f64, contact: Option<(Vec2, Vec2)>) {
        self.points.clear();
        self.tip = tip;
        self.tip_radius = tip_radius;
        self.contact = contact;
    }
}

/// The first collision found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Collision {
    /// Segment `segment` of finger `finger` (k: from point k of its body to point k + 1; 0
    /// from the base to joint 1, n from joint n to the tip centre) enters the object by
    /// `depth` m.
    Link {
        /// The finger (0-based, scenario order).
        finger: usize,
        /// The segment (0 to n for a finger of n joints).
        segment: usize,
        /// How deep it enters (m).
        depth: f64,
    },
    /// Finger `finger`'s tip circle overlaps the object by `overlap` m away from its contact.
    Tip {
        /// The finger (0-based, scenario order).
        finger: usize,
        /// The overlap (m).
        overlap: f64,
    },
    /// The tip circles of fingers `first` < `second` overlap by `overlap` m.
    Tips {
        /// The lower-numbered finger.
        first: usize,
        /// The other finger.
        second: usize,
        /// The overlap (m).
        overlap: f64,
    },
}

/// The contract's collision check (see the module header): fingers in order, each finger's
/// segments from the base out, then its tip; tip pairs last. No allocation.
pub fn check(outline: &Outline, object: &Pose, fingers: &[FingerBody]) -> Option<Collision> {
    let to_o = object.inverse();
    for (i, f) in fingers.iter().enumerate() {
        let tip = to_o.apply(f.tip);
        let mut prev = None;
        for (k, &b) in f.points.iter().chain(std::iter::once(&f.tip)).enumerate() {
            let b = if k == f.points.len() {
                tip
            } else {
                to_o.apply(b)
            };
            if let Some(a) = prev {
                if segment_exceeds(outline, a, b, TOLERANCE) {
                    return Some(Collision::Link {
                        finger: i,
                        segment: k - 1,
                        depth: segment_depth(outline, a, b),
                    });
                }
            }
            prev = Some(b);
        }
        if let Some(c) = tip_collision(outline, i, tip, f.tip, f.tip_radius, f.contact) {
            return Some(c);
        }
    }
    tip_pairs(fingers.len(), |i| (fingers[i].tip, fingers[i].tip_radius))
}

/// The tip-circle test of finger `i`: its tip circle (centre `tip_o` in Σo, `tip` in Σb)
/// overlaps the object, except where it touches a convex object at its own contact.
#[inline]
fn tip_collision(
    outline: &Outline,
    i: usize,
    tip_o: Vec2,
    tip: Vec2,
    tip_radius: f64,
    contact: Option<(Vec2, Vec2)>,
) -> Option<Collision> {
    let touching_convex = outline.is_convex()
        && contact.is_some_and(|(c, n)| (c + n * tip_radius - tip).norm() <= 1e-9 * tip_radius);
    let overlap = if touching_convex {
        0.0
    } else {
        tip_overlap(outline, tip_o, tip_radius)
    };
    (overlap > TOLERANCE).then_some(Collision::Tip { finger: i, overlap })
}

/// The finger-pair test over `n` fingers, `tip(i)` the centre (Σb) and radius of finger i's
/// tip circle: the first pair (in order) whose circles overlap.
#[inline]
fn tip_pairs(n: usize, tip: impl Fn(usize) -> (Vec2, f64)) -> Option<Collision> {
    for i in 0..n {
        for j in i + 1..n {
            let ((a, ra), (b, rb)) = (tip(i), tip(j));
            let overlap = ra + rb - (a - b).norm();
            if overlap > TOLERANCE {
                return Some(Collision::Tips {
                    first: i,
                    second: j,
                    overlap,
                });
            }
        }
    }
    None
}

/// `r − dist(c, object)` for a circle of radius `r` centred at `c` (Σo).
#[inline]
pub fn tip_overlap(outline: &Outline, c: Vec2, r: f64) -> f64 {
    r - outline.signed_distance(c).max(0.0)
}

/// The depth of segment `a`–`b` (Σo): the largest distance to the boundary among its points
/// inside the object, 0 when none is (accurate to about 1e-10 m).
pub fn segment_depth(outline: &Outline, a: Vec2, b: Vec2) -> f64 {
    depth_search(outline, a, b, None)
}

/// Whether the depth of `a`–`b` exceeds `threshold` (cheaper than [`segment_depth`]: stops
/// as soon as the answer is known).
#[inline]
pub fn segment_exceeds(outline: &Outline, a: Vec2, b: Vec2, threshold: f64) -> bool {
    depth_search(outline, a, b, Some(threshold)) > threshold
}

/// Whether the segment's bounding box misses the outline's (then it is outside).
#[inline]
fn misses_bounds(outline: &Outline, a: Vec2, b: Vec2) -> bool {
    let (lo, hi) = outline.bounds();
    a.x.max(b.x) < lo.x || a.x.min(b.x) > hi.x || a.y.max(b.y) < lo.y || a.y.min(b.y) > hi.y
}

/// The depth (or, with `stop`, any value above `stop` as soon as one is found, else a value
/// ≤ `stop`).
fn depth_search(outline: &Outline, a: Vec2, b: Vec2, stop: Option<f64>) -> f64 {
    if misses_bounds(outline, a, b) {
        return 0.0;
    }
    let d = b - a;
    let len = d.norm();
    let f = |t: f64| -outline.signed_distance(a + d * t);
    if let Some(c) = outline.circle_radius() {
        // r minus the distance from the centre to the segment.
        let t = if len > 0.0 {
            (-a.dot(&d) / (len * len)).clamp(0.0, 1.0)
        } else {
            0.0
        };
        return (c - (a + d * t).norm()).max(0.0);
    }
    if let Some((ea, eb)) = outline.ellipse_axes() {
        // Scaled to the unit circle: |A + tD|² < 1 on an interval of t.
        let (sa, sd) = (Vec2::new(a.x / ea, a.y / eb), Vec2::new(d.x / ea, d.y / eb));
        let qa = sd.norm_squared();
        let qb = 2.0 * sa.dot(&sd);
        let qc = sa.norm_squared() - 1.0;
        let (t0, t1) = if qa > 0.0 {
            let disc = qb * qb - 4.0 * qa * qc;
            if disc <= 0.0 {
                return 0.0;
            }
            let r = disc.sqrt();
            (
                ((-qb - r) / (2.0 * qa)).max(0.0),
                ((-qb + r) / (2.0 * qa)).min(1.0),
            )
        } else if qc < 0.0 {
            (0.0, 0.0)
        } else {
            return 0.0;
        };
        if t0 > t1 {
            return 0.0;
        }
        // The depth is concave on the convex interior: golden-section search.
        let g = 0.5 * (5f64.sqrt() - 1.0);
        let (mut lo, mut hi) = (t0, t1);
        let mut x1 = hi - g * (hi - lo);
        let mut x2 = lo + g * (hi - lo);
        let (mut f1, mut f2) = (f(x1), f(x2));
        for _ in 0..60 {
            if (hi - lo) * len < 1e-10 {
                break;
            }
            if let Some(s) = stop {
                if f1.max(f2) > s {
                    break;
                }
            }
            if f1 < f2 {
                lo = x1;
                x1 = x2;
                f1 = f2;
                x2 = lo + g * (hi - lo);
                f2 = f(x2);
            } else {
                hi = x2;
                x2 = x1;
                f2 = f1;
                x1 = hi - g * (hi - lo);
                f1 = f(x1);
            }
        }
        return f1.max(f2).max(f(t0)).max(f(t1)).max(0.0);
    }
    // Lipschitz branch-and-bound: f is 1-Lipschitz in arc length, so on [t0, t1] it is at most
    // (f0 + f1)/2 + len (t1 − t0)/2.
    let (fa, fb) = (f(0.0), f(1.0));
    let mut best = fa.max(fb).max(0.0);
    let floor = stop.unwrap_or(0.0);
    let mut stack = [(0.0f64, 1.0f64, fa, fb); 96];
    let mut top = 1;
    let mut evaluations = 0;
    while top > 0 {
        top -= 1;
        let (t0, t1, f0, f1) = stack[top];
        let bound = 0.5 * (f0 + f1) + 0.5 * len * (t1 - t0);
        if bound <= floor.max(best) + 1e-10 {
            continue;
        }
        if let Some(s) = stop {
            if best > s {
                return best;
            }
        }
        if evaluations >= 20_000 || top + 2 > stack.len() {
            continue;
        }
        let tm = 0.5 * (t0 + t1);
        let fm = f(tm);
        evaluations += 1;
        best = best.max(fm);
        stack[top] = (tm, t1, fm, f1);
        stack[top + 1] = (t0, tm, f0, fm);
        top += 2;
    }
    best
}
