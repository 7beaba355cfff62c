//! Closed-form inverse kinematics of two-joint chains (R-R, R-P, P-R, P-P, in both the
//! `links` shorthand and the general `joints` form, which are the same [`Chain`]) and the
//! joint-limit rule of fingers of any number of joints
//! (`docs/scenario.md#fixed-hands-joint-values-by-inverse-kinematics`).
//!
//! **Frames and units.** The target is the fingertip-circle centre `p + r_f·n` in Σb; the
//! finger base pose is in Σb. Revolute values in rad, prismatic values in m. With
//! `w = O_1⁻¹ · base⁻¹ · target` (the target in joint 1's frame before it moves) and
//! `v(q2) = O_2 · M_2(q2) · tip` (the tip in joint 1's moved frame) the chain equation
//! `^bA_kf(q) = A_base O_1 M_1(q1) O_2 M_2(q2) A_trans(tip)` (Eqs. 5–7) reads
//! `w = Rot(q1) v(q2)` (joint 1 revolute) or `w = v(q2) + [q1, 0]` (prismatic), where `v(q2)`
//! runs on a circle (joint 2 revolute) or a line (prismatic). Each case is a circle–circle,
//! circle–line or line–line intersection with at most two solutions.
//!
//! **What the next layer calls.** Once per two-joint finger: [`Ik::new`]`(&chain)`. Per point:
//! [`Ik::solve`]`(&base, target, branch)` → [`IkOutcome`] (`Solved(q)`, `Unreachable` → status
//! `unreachable`, `Singular` → status `singular`); then, with `limits` (any number of joints),
//! [`JointLimits::check`]`(kinds, q)` → [`LimitCheck`] (`Within` with the values to use or
//! `Violated` → status `joint_limit`). Revolute values come back wrapped into (−π, π]; `branch = "high"` takes the
//! solution with the larger second joint value (compared wrapped), `"low"` the smaller. The
//! shorthand R-P "low" solution with a negative extension ("behind the base") is a solution.
//! Build the chain with the solved `q` and call `Chain::forward` for frames and Jacobians.
//!
//! **Tolerances.** Reach is tested with a slack of 1e-12 of the chain's length scale
//! (`|offset_1| + |offset_2| + |tip|`): a target that far outside the workspace boundary is
//! reached on the boundary (both branches coincide). A continuum (the target on a revolute
//! axis that the rest of the chain can reach in every direction, zero-length links, parallel
//! prismatic axes) is `Singular`. A joint value counts as inside its inclusive limits when it
//! is at most [`LIMIT_SLACK`] of `max(1, |bound|)` outside: a solved value lands up to a few
//! ulps from its exact value (Example 1's q2 = −π/2 solves to −π/2 − 5e-15), so a limit
//! written as the exact value (`"-pi/2"`) holds it, as inclusive limits promise.

use crate::math::geometry::{cross, wrap_angle as wrap_slow, Pose, Vec2};
use crate::mechanics::chain::{Chain, JointType};
use std::f64::consts::{PI, TAU};
use thiserror::Error;

/// Wraps into (−π, π] like `geometry::wrap_angle`, without its `fmod` for the values within
/// one turn of the range that occur here.
#[inline]
fn wrap_angle(a: f64) -> f64 {
    let w = if a > PI {
        a - TAU
    } else if a <= -PI {
        a + TAU
    } else {
        return a;
    };
    if w > -PI && w <= PI {
        w
    } else {
        wrap_slow(a)
    }
}

/// Which of the two solutions to take.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Branch {
    /// The larger second joint value (default).
    High,
    /// The smaller second joint value.
    Low,
}

impl Branch {
    /// Parses a scenario-file name (`"high"`, `"low"`).
    pub fn from_name(s: &str) -> Option<Branch> {
        match s {
            "high" => Some(Branch::High),
            "low" => Some(Branch::Low),
            _ => None,
        }
    }

    /// The name used in scenario files.
    pub fn as_str(self) -> &'static str {
        match self {
            Branch::High => "high",
            Branch::Low => "low",
        }
    }
}

/// The physical outcome of inverse kinematics (data, not an error).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum IkOutcome {
    /// Joint values reaching the target (revolute values in (−π, π]).
    Solved([f64; 2]),
    /// The target is out of reach.
    Unreachable,
    /// The solutions form a continuum.
    Singular,
}

/// The inverse kinematics of one chain, with its constant parts precomputed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ik {
    kinds: [JointType; 2],
    /// Inverse of joint 1's offset.
    o1_inv: Pose,
    /// Joint 2's offset position and angle (in joint 1's moved frame).
    o2: Vec2,
    phi2: f64,
    /// `a = o2 + Rot(φ2) tip` and `d = Rot(φ2) e_x` (joint 2 prismatic: `v = a + q2 d`).
    a: Vec2,
    d: Vec2,
    /// `|o2|`, `|tip|`, their angles.
    r_o: f64,
    r_t: f64,
    ang_o: f64,
    ang_t: f64,
    /// Absolute reach tolerance (m).
    tol: f64,
}

impl Ik {
    /// Precomputes the chain's constants; `None` unless the chain has two joints.
    pub fn new(chain: &Chain) -> Option<Ik> {
        let &[j1, j2] = chain.joints() else {
            return None;
        };
        let tip = chain.tip();
        let o2 = j2.offset.p;
        let phi2 = j2.offset.theta();
        let d = j2.offset.x_axis();
        let a = o2 + j2.offset.apply_dir(tip);
        let scale = j1.offset.p.norm() + o2.norm() + tip.norm();
        Some(Ik {
            kinds: [j1.kind, j2.kind],
            o1_inv: j1.offset.inverse(),
            o2,
            phi2,
            a,
            d,
            r_o: o2.norm(),
            r_t: tip.norm(),
            ang_o: o2.y.atan2(o2.x),
            ang_t: tip.y.atan2(tip.x),
            tol: 1e-12 * scale.max(f64::MIN_POSITIVE),
        })
    }

    /// The joint kinds, base first.
    pub fn kinds(&self) -> [JointType; 2] {
        self.kinds
    }

    /// Joint values that put the fingertip-circle centre at `target` (Σb) with the finger base
    /// at `base` (Σb), on `branch`. No allocation.
    pub fn solve(&self, base: &Pose, target: Vec2, branch: Branch) -> IkOutcome {
        let w = self.o1_inv.apply(base.inverse().apply(target));
        let tol = self.tol;
        // Up to two candidates (q2, v(q2)), v the tip in joint 1's moved frame; q1 follows.
        // Written without trigonometric calls beyond one inverse function per case.
        let wrap2 = |q: f64| match self.kinds[1] {
            JointType::Revolute => wrap_angle(q),
            JointType::Prismatic => q,
        };
        let choose = |x: (f64, Vec2), y: (f64, Vec2)| {
            let (qx, qy) = (wrap2(x.0), wrap2(y.0));
            let high = qx >= qy;
            match (branch, high) {
                (Branch::High, true) | (Branch::Low, false) => (qx, x.1),
                _ => (qy, y.1),
            }
        };
        let (q2, v) = match self.kinds {
            [JointType::Revolute, JointType::Revolute] => {
                let (ro, rt) = (self.r_o, self.r_t);
                let rw = w.norm();
                if ro <= tol || rt <= tol {
                    // |v| is constant: either q2 or q1 + q2 is free.
                    return if (rw - (ro + rt)).abs() <= tol {
                        IkOutcome::Singular
                    } else {
                        IkOutcome::Unreachable
                    };
                }
                if rw > ro + rt + tol || rw < (ro - rt).abs() - tol {
                    return IkOutcome::Unreachable;
                }
                if rw <= tol {
                    return IkOutcome::Singular; // target on joint 1's axis, reached for every q1
                }
                // cos(ψ + ang_t − ang_o) = c with ψ = φ2 + q2; then Rot(ψ) tip = rt·Rot(±g) ô.
                let c = ((rw * rw - ro * ro - rt * rt) / (2.0 * ro * rt)).clamp(-1.0, 1.0);
                let g = c.acos();
                let sg = (1.0 - c * c).max(0.0).sqrt();
                let u = self.o2 / ro;
                let base_q = self.ang_o - self.ang_t - self.phi2;
                let plus = self.o2 + (u * c + Vec2::new(-u.y, u.x) * sg) * rt;
                let minus = self.o2 + (u * c - Vec2::new(-u.y, u.x) * sg) * rt;
                choose((base_q + g, plus), (base_q - g, minus))
            }
            [JointType::Revolute, JointType::Prismatic] => {
                let h = cross(self.a, self.d);
                let foot = -self.a.dot(&self.d);
                let rw = w.norm();
                if rw < h.abs() - tol {
                    return IkOutcome::Unreachable;
                }
                if rw <= tol && h.abs() <= tol {
                    return IkOutcome::Singular; // the line passes through joint 1's axis
                }
                let root = (rw * rw - h * h).max(0.0).sqrt();
                let (x, y) = (foot + root, foot - root);
                choose((x, self.a + self.d * x), (y, self.a + self.d * y))
            }
            [JointType::Prismatic, JointType::Revolute] => {
                let rt = self.r_t;
                let dy = w.y - self.o2.y;
                if rt <= tol {
                    return if dy.abs() <= tol {
                        IkOutcome::Singular
                    } else {
                        IkOutcome::Unreachable
                    };
                }
                if dy.abs() > rt + tol {
                    return IkOutcome::Unreachable;
                }
                // ψ + ang_t = β or π − β with sin β = dy / rt.
                let sn = (dy / rt).clamp(-1.0, 1.0);
                let beta = sn.asin();
                let cs = (1.0 - sn * sn).max(0.0).sqrt();
                let base_q = -self.ang_t - self.phi2;
                choose(
                    (beta + base_q, self.o2 + Vec2::new(cs, sn) * rt),
                    (PI - beta + base_q, self.o2 + Vec2::new(-cs, sn) * rt),
                )
            }
            [JointType::Prismatic, JointType::Prismatic] => {
                if self.d.y.abs() <= 1e-12 {
                    return if (w.y - self.a.y).abs() <= tol {
                        IkOutcome::Singular
                    } else {
                        IkOutcome::Unreachable
                    };
                }
                let q2 = (w.y - self.a.y) / self.d.y;
                (q2, self.a + self.d * q2)
            }
        };
        let pick = q2;
        let q1 = match self.kinds[0] {
            // The angle from v to w.
            JointType::Revolute => wrap_angle(cross(v, w).atan2(v.dot(&w))),
            JointType::Prismatic => w.x - v.x,
        };
        IkOutcome::Solved([q1, pick])
    }
}

/// How far a chain had to reach for a target ([`Ik::reach`]), for the report of an
/// `unreachable` point.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Reach {
    /// The distance (m) the chain must span: for a first revolute joint, from its axis to the
    /// fingertip-circle centre; for a first prismatic joint, from the slide's line (through
    /// joint 2's offset) to that centre.
    pub distance: f64,
    /// The least such distance the chain reaches (m).
    pub min: f64,
    /// The largest (m); null where a prismatic joint makes it unbounded.
    #[serde(serialize_with = "finite_or_null")]
    pub max: f64,
    /// Whether `distance` is measured from the slide's line (a first prismatic joint) rather
    /// than from the first joint's axis; for the text (the JSON's `reach` is `{ distance, min,
    /// max }`).
    #[serde(skip)]
    pub from_slide: bool,
}

fn finite_or_null<S: serde::Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
    if v.is_finite() {
        s.serialize_f64(*v)
    } else {
        s.serialize_none()
    }
}

impl Ik {
    /// The distance the chain must span to put the fingertip-circle centre at `target` (Σb)
    /// from a base at `base`, with the interval of distances it can span ([`Reach`]); `None`
    /// for two prismatic joints (their reach is not a distance).
    pub fn reach(&self, base: &Pose, target: Vec2) -> Option<Reach> {
        let w = self.o1_inv.apply(base.inverse().apply(target));
        match self.kinds {
            [JointType::Revolute, JointType::Revolute] => Some(Reach {
                distance: w.norm(),
                min: (self.r_o - self.r_t).abs(),
                max: self.r_o + self.r_t,
                from_slide: false,
            }),
            [JointType::Revolute, JointType::Prismatic] => Some(Reach {
                distance: w.norm(),
                min: cross(self.a, self.d).abs(),
                max: f64::INFINITY,
                from_slide: false,
            }),
            [JointType::Prismatic, JointType::Revolute] => Some(Reach {
                distance: (w.y - self.o2.y).abs(),
                min: 0.0,
                max: self.r_t,
                from_slide: true,
            }),
            [JointType::Prismatic, JointType::Prismatic] => None,
        }
    }
}

/// Why `limits` is rejected.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum LimitsError {
    /// `lo > hi`.
    #[error("limits[{joint}]: lo {lo} > hi {hi}")]
    Reversed {
        /// The joint (0-based).
        joint: usize,
        /// The lower bound given.
        lo: f64,
        /// The upper bound given.
        hi: f64,
    },
    /// A bound is NaN.
    #[error("limits[{joint}]: a bound is not a number")]
    NotANumber {
        /// The joint (0-based).
        joint: usize,
    },
    /// A revolute range further than [`MAX_REVOLUTE_REACH`] from zero.
    #[error(
        "limits[{joint}]: a revolute range must reach within 4096 rad of zero (a joint value \
         shifted by 2kπ into [{lo}, {hi}] would lose the precision the kinematics needs)"
    )]
    FarFromZero {
        /// The joint (0-based).
        joint: usize,
        /// The lower bound given.
        lo: f64,
        /// The upper bound given.
        hi: f64,
    },
}

impl LimitsError {
    /// The rule broken, without the values (for a point's `invalid_input`).
    pub fn rule(&self) -> &'static str {
        match self {
            LimitsError::Reversed { .. } => "a range has lo > hi at this point",
            LimitsError::NotANumber { .. } => "a bound is not a number at this point",
            LimitsError::FarFromZero { .. } => {
                "a revolute range lies further than 4096 rad from zero at this point (a \
                 value shifted by 2kπ into it would lose its precision)"
            }
        }
    }
}

/// How far from zero a revolute joint's range may lie (rad): the range must reach into
/// `[-MAX_REVOLUTE_REACH, MAX_REVOLUTE_REACH]`. A value shifted by 2kπ into a range further out
/// loses the precision the kinematics needs (a double near 1e9 rad is only known to about
/// 1e-7 rad, and a fixed base then misses its contact); near 4096 rad it is known to 5e-13.
pub const MAX_REVOLUTE_REACH: f64 = 4096.0;

/// Checks one joint's range `[lo, hi]` (joint `joint`, 0-based; `revolute` for a revolute
/// joint): both bounds numbers, `lo ≤ hi`, and a revolute range within
/// [`MAX_REVOLUTE_REACH`] of zero. The one rule of `limits`, for constant bounds (at
/// validation) and swept ones (at each point).
pub fn check_range(joint: usize, lo: f64, hi: f64, revolute: bool) -> Result<(), LimitsError> {
    if lo.is_nan() || hi.is_nan() {
        return Err(LimitsError::NotANumber { joint });
    }
    if lo > hi {
        return Err(LimitsError::Reversed { joint, lo, hi });
    }
    if revolute && (lo > MAX_REVOLUTE_REACH || hi < -MAX_REVOLUTE_REACH) {
        return Err(LimitsError::FarFromZero { joint, lo, hi });
    }
    Ok(())
}

/// How far (a fraction of `max(1, |bound|)`, in rad or m) a joint value may lie outside a
/// bound of its limits and still count as inside: the rounding of a solved or 2kπ-shifted
/// value, far below any joint's precision.
pub const LIMIT_SLACK: f64 = 1e-12;

/// Whether `v` lies in `[lo, hi]` to [`LIMIT_SLACK`].
#[inline]
fn within(v: f64, lo: f64, hi: f64) -> bool {
    let slack = |b: f64| LIMIT_SLACK * b.abs().max(1.0);
    v >= lo - slack(lo) && v <= hi + slack(hi)
}

/// One joint value `q` against its range `[lo, hi]` (inclusive, to [`LIMIT_SLACK`]; rad or m): `Ok` with the value
/// to use and report (a revolute value wrapped into (−π, π], or shifted by 2kπ into the range
/// with the smallest |k|, then the smaller value), or `Err` with the violating value to report
/// (a revolute value wrapped into (−π, π]). What [`JointLimits::check`] does for each joint.
#[inline]
pub fn check_joint(lo: f64, hi: f64, revolute: bool, q: f64) -> Result<f64, f64> {
    if revolute {
        let w = wrap_angle(q);
        shift_into(w, lo, hi).ok_or(w)
    } else if within(q, lo, hi) {
        Ok(q)
    } else {
        Err(q)
    }
}

/// Validated joint ranges, one `[lo, hi]` per joint (inclusive; rad or m; infinite bounds
/// allowed).
#[derive(Clone, Debug, PartialEq)]
pub struct JointLimits {
    ranges: Vec<[f64; 2]>,
}

/// The outcome of checking joint values against limits.
#[derive(Clone, Debug, PartialEq)]
pub enum LimitCheck {
    /// Inside; the values to report (revolute values possibly shifted by 2kπ into the range).
    Within(Vec<f64>),
    /// Joint `joint` (0-based) is outside its range; `value` is its value (wrapped into
    /// (−π, π] for a revolute joint).
    Violated {
        /// The joint (0-based).
        joint: usize,
        /// Its value (rad or m).
        value: f64,
    },
}

impl JointLimits {
    /// Validates the ranges (one per joint).
    pub fn new(ranges: Vec<[f64; 2]>) -> Result<JointLimits, LimitsError> {
        for (joint, [lo, hi]) in ranges.iter().copied().enumerate() {
            if lo.is_nan() || hi.is_nan() {
                return Err(LimitsError::NotANumber { joint });
            }
            if lo > hi {
                return Err(LimitsError::Reversed { joint, lo, hi });
            }
        }
        Ok(JointLimits { ranges })
    }

    /// The ranges, one per joint.
    pub fn ranges(&self) -> &[[f64; 2]] {
        &self.ranges
    }

    /// Checks `q` (given or solved; joint kinds `kinds`) joint by joint with
    /// [`check_joint`]. A revolute value counts as inside when a value `wrap(q) + 2kπ` is;
    /// among several, the smallest `|k|`, then the smaller value, is reported.
    pub fn check(&self, kinds: &[JointType], q: &[f64]) -> LimitCheck {
        let mut out = q.to_vec();
        for (j, (&[lo, hi], qj)) in self.ranges.iter().zip(out.iter_mut()).enumerate() {
            let revolute = kinds.get(j) == Some(&JointType::Revolute);
            match check_joint(lo, hi, revolute, *qj) {
                Ok(v) => *qj = v,
                Err(value) => return LimitCheck::Violated { joint: j, value },
            }
        }
        LimitCheck::Within(out)
    }
}

/// `w + 2kπ` inside `[lo, hi]` with the smallest `|k|` (then the smaller value), if any.
fn shift_into(w: f64, lo: f64, hi: f64) -> Option<f64> {
    let inside = |v: f64| within(v, lo, hi);
    if inside(w) {
        return Some(w);
    }
    if lo.is_infinite() && hi.is_infinite() {
        return Some(w);
    }
    // Candidate k nearest to 0 on the side of the range, then its neighbours (rounding).
    let k0 = if w < lo {
        ((lo - w) / TAU).ceil()
    } else {
        ((hi - w) / TAU).floor()
    };
    let mut best: Option<(f64, f64)> = None;
    for k in [k0 - 1.0, k0, k0 + 1.0] {
        if k == 0.0 {
            continue;
        }
        let v = w + k * TAU;
        if inside(v) {
            let better = match best {
                None => true,
                Some((bk, bv)) => k.abs() < bk.abs() || (k.abs() == bk.abs() && v < bv),
            };
            if better {
                best = Some((k, v));
            }
        }
    }
    best.map(|(_, v)| v)
}
