//! Planar rigid-body geometry: SE(2) poses, rotations, Ω and the 2-D cross product.
//!
//! A [`Pose`] `{p, theta}` stands for the homogeneous matrix
//! `A = [[Rot(theta), p], [0 0 1]]` of Eq. (1); composing poses is multiplying those
//! matrices. `Rot(t) = [[c, -s], [s, c]]` (Eq. 8) and `Ω = Rot(π/2)` (Eq. 24).
//! The paper's row operator `(a ⊗)` is `[-a_y, a_x]`, so `(a ⊗) b = a × b`
//! (`docs/conventions.md#frames-and-poses`). Units: metres and radians. Everything here is `Copy`
//! and allocation-free.

use nalgebra::{Matrix2, Matrix3, Vector2, Vector3};

/// A planar vector (m, N, …).
pub type Vec2 = Vector2<f64>;
/// A 3-vector over the object displacement `ε = [x, y, ζ]`.
pub type Vec3 = Vector3<f64>;
/// A 2×2 matrix.
pub type Mat2 = Matrix2<f64>;
/// A 3×3 matrix over `ε`.
pub type Mat3 = Matrix3<f64>;

/// `Rot(t)` of Eq. (8).
#[inline]
pub fn rot(t: f64) -> Mat2 {
    let (s, c) = t.sin_cos();
    Mat2::new(c, -s, s, c)
}

/// `Ω = Rot(π/2)`, written out so that it is exact.
pub const OMEGA: Mat2 = Mat2::new(0.0, -1.0, 1.0, 0.0);

/// `Ω a`: the vector `a` turned by +90°.
#[inline]
pub fn perp(a: Vec2) -> Vec2 {
    Vec2::new(-a.y, a.x)
}

/// The 2-D cross product `a × b = a_x b_y − a_y b_x = (a ⊗) b`.
#[inline]
pub fn cross(a: Vec2, b: Vec2) -> f64 {
    a.x * b.y - a.y * b.x
}

/// The unit vector `e(a) = [cos a, sin a]`.
#[inline]
pub fn unit(a: f64) -> Vec2 {
    let (s, c) = a.sin_cos();
    Vec2::new(c, s)
}

/// Wraps an angle to `(-π, π]`. An angle already in `(-π, π]` is returned unchanged (going
/// through `rem_euclid` would move an in-range negative angle by a rounding of 2π:
/// -0.3 became -0.29999999999999982).
pub fn wrap_angle(a: f64) -> f64 {
    if a > -std::f64::consts::PI && a <= std::f64::consts::PI {
        return a;
    }
    let t = a.rem_euclid(std::f64::consts::TAU);
    if t > std::f64::consts::PI {
        t - std::f64::consts::TAU
    } else {
        t
    }
}

/// The bits of 1/(2π) after the binary point, most significant first (1280 bits: enough for
/// the exponent of any double plus the 192 bits [`reduce_angle`] keeps).
const INV_TWO_PI_BITS: [u64; 20] = [
    0x28BE60DB9391054A,
    0x7F09D5F47D4D3770,
    0x36D8A5664F10E410,
    0x7F9458EAF7AEF158,
    0x6DC91B8E909374B8,
    0x01924BBA82746487,
    0x3F877AC72C4A69CF,
    0xBA208D7D4BAED121,
    0x3A671C09AD17DF90,
    0x4E64758E60D4CE7D,
    0x272117E2EF7E4A0E,
    0xC7FE25FFF7816603,
    0xFBCBC462D6829B47,
    0xDB4D9FB3C9F2C26D,
    0xD3D18FD9A797FA8B,
    0x5D49EEB1FAF97C5E,
    0xCF41CE7DE294A4BA,
    0x9AFED7EC47E35742,
    0x1580CC11BF1EDAEA,
    0xFC33EF0826BD0D87,
];

/// 2π as a double-double (high part, then the rest).
const TWO_PI_HI: f64 = std::f64::consts::TAU;
const TWO_PI_LO: f64 = 2.4492935982947064e-16;

/// `a` reduced exactly into (−π, π]: `a − 2πk` for the integer k nearest `a/(2π)`, correctly
/// to the last bit or so at any magnitude (Payne–Hanek: the fraction of `a/(2π)` from the
/// bits of 1/(2π), in integer arithmetic). [`wrap_angle`]'s `rem_euclid` by a rounded 2π is off
/// by about `|a|·1e-17` (4e-5 rad at a = 1e12); angles of the scenario outside (−π, π] are
/// reduced by this function once, so that the angle used (its cosine and sine) and the angle
/// reported are the same. A value inside (−π, π] (and a non-finite one) is returned as it is.
/// Allocation-free.
pub fn reduce_angle(a: f64) -> f64 {
    use std::f64::consts::PI;
    if !a.is_finite() || (a > -PI && a <= PI) {
        return a;
    }
    let bits = a.abs().to_bits();
    // |a| > π: a normal number m·2^e with m < 2^53.
    let m = u128::from((bits & ((1 << 52) - 1)) | (1 << 52));
    let e = ((bits >> 52) & 0x7ff) as i64 - 1075;
    // The bits of 1/(2π) from position s = max(e + 1, 1) on (those before it make whole turns).
    let s = (e + 1).max(1) as usize;
    let bit = |i: usize| -> u64 {
        // Bit i (1-based) after the binary point.
        let (w, b) = ((i - 1) / 64, (i - 1) % 64);
        INV_TWO_PI_BITS
            .get(w)
            .map_or(0, |word| (word >> (63 - b)) & 1)
    };
    let window = |from: usize| -> u64 { (0..64).fold(0, |acc, t| (acc << 1) | bit(from + t)) };
    // W: 192 bits of 1/(2π) from position s, as three limbs (most significant first).
    let w = [window(s), window(s + 64), window(s + 128)];
    // P = m·W (256 bits, four limbs, least significant first).
    let mut p = [0u64; 4];
    let mut carry: u128 = 0;
    for (k, &limb) in w.iter().rev().enumerate() {
        let t = m * u128::from(limb) + carry;
        p[k] = t as u64;
        carry = t >> 64;
    }
    p[3] = carry as u64;
    // a/(2π) = P·2^(e − s + 1 − 192): `frac_bits` bits of P are below the binary point.
    let frac_bits = (192 - (e - s as i64 + 1)) as u32;
    // The 128 bits just below the binary point.
    let wide = |from: u32| -> u128 {
        // Bits [from, from + 128) of P.
        let (limb, off) = ((from / 64) as usize, from % 64);
        let at = |k: usize| u128::from(p.get(k).copied().unwrap_or(0));
        let lo = (at(limb) | (at(limb + 1) << 64)) >> off;
        if off == 0 {
            lo
        } else {
            lo | (at(limb + 2) << (128 - off))
        }
    };
    let f = wide(frac_bits - 128);
    // The fraction in [−1/2, 1/2): the two's complement reading of its 128 bits.
    let signed = f as i128;
    let hi = signed as f64;
    let lo = (signed - hi as i128) as f64;
    let scale = 2f64.powi(-128);
    let (th, tl) = (hi * scale, lo * scale);
    let prod = th * TWO_PI_HI;
    let err = th.mul_add(TWO_PI_HI, -prod);
    let r = prod + (err + th.mul_add(TWO_PI_LO, tl * TWO_PI_HI));
    let r = if a < 0.0 { -r } else { r };
    if r <= -PI {
        r + 2.0 * PI
    } else {
        r
    }
}

/// A planar angle (rad) with its cosine and sine, computed once.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Angle {
    rad: f64,
    c: f64,
    s: f64,
}

impl Angle {
    /// Zero.
    pub const ZERO: Angle = Angle {
        rad: 0.0,
        c: 1.0,
        s: 0.0,
    };

    /// The angle `rad`.
    #[inline]
    pub fn new(rad: f64) -> Self {
        let (s, c) = rad.sin_cos();
        Angle { rad, c, s }
    }

    /// The value in radians.
    #[inline]
    pub fn rad(&self) -> f64 {
        self.rad
    }

    /// `e(a) = [cos a, sin a]`.
    #[inline]
    pub fn unit(&self) -> Vec2 {
        Vec2::new(self.c, self.s)
    }

    /// The bits in which `self` and `other` differ, OR-ed together: 0 where they are the
    /// same bit for bit (see [`bits_differ`]).
    #[inline]
    pub fn bits_differ(&self, other: &Angle) -> u64 {
        bits_differ(&[self.rad, self.c, self.s], &[other.rad, other.c, other.s])
    }
}

/// The bits in which the doubles of `a` and `b` differ, OR-ed together (and a set bit where
/// the lengths differ): 0 exactly where both hold the same values bit for bit. This is the
/// identity of a cache key, not `==`: a NaN is the same as itself and −0.0 is not +0.0,
/// and a function of the values gives the same result for both. Branch-free, for the
/// placement cache's compare at every point of a sweep.
#[inline]
pub fn bits_differ(a: &[f64], b: &[f64]) -> u64 {
    let lengths = u64::from(a.len() != b.len());
    a.iter()
        .zip(b)
        .fold(lengths, |acc, (x, y)| acc | (x.to_bits() ^ y.to_bits()))
}

/// A frame in SE(2): origin `p` and orientation `theta` relative to a parent frame. The
/// cosine and sine of `theta` are kept with it, so composing poses costs no trigonometry.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// Origin of the frame in the parent frame.
    pub p: Vec2,
    theta: f64,
    c: f64,
    s: f64,
}

impl Pose {
    /// The identity pose.
    pub const IDENTITY: Pose = Pose {
        p: Vec2::new(0.0, 0.0),
        theta: 0.0,
        c: 1.0,
        s: 0.0,
    };

    /// A pose from its parts.
    #[inline]
    pub fn new(x: f64, y: f64, theta: f64) -> Self {
        Pose::at(Vec2::new(x, y), theta)
    }

    /// A pose at `p` with orientation `theta`.
    #[inline]
    pub fn at(p: Vec2, theta: f64) -> Self {
        let (s, c) = theta.sin_cos();
        Pose { p, theta, c, s }
    }

    /// A pose at `p` with orientation `angle`.
    #[inline]
    pub fn oriented(p: Vec2, angle: Angle) -> Self {
        Pose {
            p,
            theta: angle.rad,
            c: angle.c,
            s: angle.s,
        }
    }

    /// A pose whose x axis `(cos θ, sin θ)` is already known (unit length, consistent with θ).
    #[inline]
    pub fn with_axis(p: Vec2, theta: f64, x_axis: Vec2) -> Self {
        Pose {
            p,
            theta,
            c: x_axis.x,
            s: x_axis.y,
        }
    }

    /// `A_trans(v)` of Eq. (8).
    #[inline]
    pub fn trans(v: Vec2) -> Self {
        Pose {
            p: v,
            ..Pose::IDENTITY
        }
    }

    /// `A_rot(t)` of Eq. (8).
    #[inline]
    pub fn rot(t: f64) -> Self {
        Pose::at(Vec2::zeros(), t)
    }

    /// The same orientation at another origin.
    #[inline]
    pub fn moved_to(&self, p: Vec2) -> Self {
        Pose { p, ..*self }
    }

    /// Orientation in the parent frame (rad).
    #[inline]
    pub fn theta(&self) -> f64 {
        self.theta
    }

    /// The bits in which `self` and `other` differ, OR-ed together: 0 where they are the
    /// same bit for bit (see [`bits_differ`]).
    #[inline]
    pub fn bits_differ(&self, other: &Pose) -> u64 {
        let [a, b] = [self, other].map(|q| [q.p.x, q.p.y, q.theta, q.c, q.s]);
        bits_differ(&a, &b)
    }

    /// The rotation block `R` of this pose.
    #[inline]
    pub fn rotation(&self) -> Mat2 {
        Mat2::new(self.c, -self.s, self.s, self.c)
    }

    /// `self · other` (this frame's child `other` expressed in this frame's parent).
    #[inline]
    pub fn compose(&self, other: &Pose) -> Pose {
        Pose {
            p: self.apply(other.p),
            theta: self.theta + other.theta,
            c: self.c * other.c - self.s * other.s,
            s: self.s * other.c + self.c * other.s,
        }
    }

    /// The inverse transformation.
    #[inline]
    pub fn inverse(&self) -> Pose {
        let (c, s) = (self.c, -self.s);
        let p = -Vec2::new(c * self.p.x - s * self.p.y, s * self.p.x + c * self.p.y);
        Pose {
            p,
            theta: -self.theta,
            c,
            s,
        }
    }

    /// Maps a point given in this frame to the parent frame.
    #[inline]
    pub fn apply(&self, v: Vec2) -> Vec2 {
        self.p + self.apply_dir(v)
    }

    /// Maps a direction given in this frame to the parent frame.
    #[inline]
    pub fn apply_dir(&self, v: Vec2) -> Vec2 {
        Vec2::new(self.c * v.x - self.s * v.y, self.s * v.x + self.c * v.y)
    }

    /// The frame's x axis (`u1`) in the parent frame.
    #[inline]
    pub fn x_axis(&self) -> Vec2 {
        Vec2::new(self.c, self.s)
    }
}

/// Position of a contact frame moved by arc length `alpha` along a surface of curvature
/// `kappa`, in the original contact frame: `(Rot(κα) − I) u1 / κ` (Eq. 12), written as
/// `(−2 sin²(κα/2)/κ, sin(κα)/κ)` so that it stays accurate as κ → 0 (Eq. 13).
#[inline]
pub fn arc_offset(kappa: f64, alpha: f64) -> Vec2 {
    let t = kappa * alpha;
    if t.abs() < 1e-300 || kappa == 0.0 {
        return Vec2::new(0.0, alpha);
    }
    let h = (0.5 * t).sin();
    Vec2::new(-2.0 * h * h / kappa, t.sin() / kappa)
}

/// The contact frame moved along its surface: `^L A_C(α)` of Eq. (12).
#[inline]
pub fn arc_frame(kappa: f64, alpha: f64) -> Pose {
    Pose::at(arc_offset(kappa, alpha), kappa * alpha)
}

#[cfg(test)]
mod tests {
    #[test]
    fn angles_are_reduced_exactly_at_any_magnitude() {
        // x − 2πk for the nearest k, from an exact rational computation with π to 1600 bits
        // (an independent reference, not this function).
        for (x, reduced) in [
            (1e12, -0.6576247591367864),
            (-1e12, 0.6576247591367864),
            (1e300, -2.1838724841522326),
            (2f64.powi(1000), -0.15988199027632277),
            (-1e22, 1.020177392559087),
            // The hardest double to reduce (closest to a multiple of π/2, Kahan–McDonald).
            (
                6381956970095103.0 * 2f64.powi(797),
                std::f64::consts::FRAC_PI_2,
            ),
            (f64::MAX, 3.136630678439006),
            (4.0, -2.2831853071795867),
            (100.0, -0.5309649148733836),
            (3.15, -3.1331853071795868),
            (12345.678, -0.7811286078875436),
        ] {
            let r = reduce_angle(x);
            assert!(
                (r - reduced).abs() <= 4.0 * f64::EPSILON * reduced.abs().max(1.0),
                "{x}: {r} vs {reduced}"
            );
            assert!(r > -std::f64::consts::PI && r <= std::f64::consts::PI);
            // The same direction as the platform's (exactly reduced) sine and cosine.
            assert!((r.sin() - x.sin()).abs() < 1e-15 && (r.cos() - x.cos()).abs() < 1e-15);
        }
        // Inside (−π, π] (and a non-finite value) as it is.
        for x in [0.0, -0.0, 1.0, -3.0, std::f64::consts::PI, f64::NAN] {
            assert_eq!(reduce_angle(x).to_bits(), x.to_bits());
        }
        assert_eq!(
            reduce_angle(-std::f64::consts::PI),
            std::f64::consts::PI,
            "−π is π"
        );
    }

    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn wrap_angle_keeps_an_angle_in_range_as_it_is() {
        // rem_euclid by the rounded 2π once turned -0.3 into -0.29999999999999982.
        for x in [-0.3, -1e-300, -3.0, -0.0, 0.0, 0.3, std::f64::consts::PI] {
            assert_eq!(wrap_angle(x).to_bits(), x.to_bits(), "{x}");
        }
        assert_eq!(wrap_angle(-std::f64::consts::PI), std::f64::consts::PI);
        assert!((wrap_angle(4.0) - (4.0 - std::f64::consts::TAU)).abs() < 1e-15);
        assert!((wrap_angle(-4.0) - (std::f64::consts::TAU - 4.0)).abs() < 1e-15);
        assert!(wrap_angle(f64::NAN).is_nan());
    }

    #[test]
    fn compose_and_inverse_round_trip() {
        let a = Pose::new(0.3, -0.2, 0.7);
        let b = Pose::new(-1.0, 2.0, -2.1);
        let c = a.compose(&b).compose(&b.inverse());
        assert_relative_eq!(c.p, a.p, epsilon = 1e-14);
        assert_relative_eq!(c.theta(), a.theta(), epsilon = 1e-14);
        assert_relative_eq!(c.rotation(), a.rotation(), epsilon = 1e-14);
    }

    #[test]
    fn cross_is_row_operator() {
        let a = Vec2::new(2.0, 3.0);
        let b = Vec2::new(-1.0, 5.0);
        assert_eq!(cross(a, b), 13.0); // a_x b_y − a_y b_x = 2·5 − 3·(−1)
        assert_eq!(cross(a, b), perp(a).dot(&b));
        assert_relative_eq!(OMEGA * a, perp(a));
    }

    #[test]
    fn arc_offset_matches_rotation_and_flat_limit() {
        let (k, a) = (100.0, 0.003);
        let r = rot(k * a) - Mat2::identity();
        let exact = r * Vec2::new(1.0 / k, 0.0);
        assert_relative_eq!(arc_offset(k, a), exact, epsilon = 1e-15);
        assert_eq!(arc_offset(0.0, 0.01), Vec2::new(0.0, 0.01));
        assert_relative_eq!(
            arc_offset(1e-9, 0.01),
            Vec2::new(0.0, 0.01),
            epsilon = 1e-12
        );
        let f = arc_frame(-50.0, 0.01);
        assert_relative_eq!(f.theta(), -0.5);
    }

    #[test]
    fn bits_differ_is_identity_bit_for_bit() {
        assert_eq!(
            bits_differ(&[1.0, -2.5, f64::NAN], &[1.0, -2.5, f64::NAN]),
            0
        );
        assert_eq!(bits_differ(&[], &[]), 0);
        // Not `==`: −0.0 is not +0.0 (an angle's sine keeps the sign), and lengths count.
        assert_ne!(bits_differ(&[0.0], &[-0.0]), 0);
        assert_ne!(bits_differ(&[1.0], &[1.0, 2.0]), 0);
        assert_ne!(
            bits_differ(&[1.0, 2.0], &[1.0, 2.0 + 2.0 * f64::EPSILON]),
            0
        );
        let (a, b) = (Pose::new(0.1, -0.2, 0.7), Pose::new(0.1, -0.2, 0.7));
        assert_eq!(a.bits_differ(&b), 0);
        assert_ne!(a.bits_differ(&Pose::new(0.1, -0.2, 0.7000000000000001)), 0);
        assert_ne!(a.bits_differ(&a.moved_to(Vec2::new(0.1, 0.2))), 0);
        assert_eq!(Angle::new(0.3).bits_differ(&Angle::new(0.3)), 0);
        assert_ne!(Angle::new(0.0).bits_differ(&Angle::new(-0.0)), 0);
    }
}
