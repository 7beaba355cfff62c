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

/// Wraps an angle to `(-π, π]`.
pub fn wrap_angle(a: f64) -> f64 {
    let t = a.rem_euclid(std::f64::consts::TAU);
    if t > std::f64::consts::PI {
        t - std::f64::consts::TAU
    } else {
        t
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
    use super::*;
    use approx::assert_relative_eq;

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
}
