//! Contact frames, contact modes and local curvature (Sec. 3.3, Eqs. 11–13).
//!
//! The object's contact frame Σlo sits at the contact point with its `u1` axis along the
//! **outward normal of the object**; the finger's frame Σlf is the same point turned by π
//! (Eq. 12), so its `u1` is the finger's outward normal. Curvature κ is positive for a
//! convex, zero for a flat and negative for a concave surface; the centre of curvature is
//! at `−u1/κ` in the body's own frame, so the fingertip-circle centre is
//! `p_kf = p + n/κf` (n the object's outward normal). Two bodies touch at one point only
//! when `κo + κf > 0` (Sec. 3.3). Frames are given in Σb; lengths in m, curvature in 1/m.

use crate::math::geometry::{perp, Angle, Pose, Vec2};
use std::f64::consts::PI;

/// How a fingertip moves on the object.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ContactMode {
    /// Frictionless: the finger slides, its force stays normal (Sec. 4).
    Sliding,
    /// Frictional: the finger rolls without slipping, `α_o + α_f = 0` (Sec. 5, Eq. 38).
    Rolling,
}

impl ContactMode {
    /// The name used in scenario files and outputs.
    pub fn as_str(self) -> &'static str {
        match self {
            ContactMode::Sliding => "sliding",
            ContactMode::Rolling => "rolling",
        }
    }

    /// Parses a scenario-file name.
    pub fn from_name(s: &str) -> Option<Self> {
        match s {
            "sliding" => Some(ContactMode::Sliding),
            "rolling" => Some(ContactMode::Rolling),
            _ => None,
        }
    }
}

/// The initial contact between one finger and the object, in Σb.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactFrame {
    /// Contact point.
    pub p: Vec2,
    /// Outward unit normal of the object (`u1` of Σlo).
    pub n: Vec2,
    /// Orientation of Σlo in Σb.
    pub theta: f64,
    /// Object surface curvature κo (1/m).
    pub kappa_o: f64,
    /// Fingertip curvature κf = 1/r_f (1/m), > 0.
    pub kappa_f: f64,
}

impl ContactFrame {
    /// The contact of a point `point_o` with outward normal angle `normal_o`, both given in
    /// the object frame `object` (`^bA_Lo = ^bA_o ^oA_Lo`, Eq. 9 at ε = 0).
    pub fn on_object(
        object: &Pose,
        point_o: Vec2,
        normal_o: Angle,
        kappa_o: f64,
        kappa_f: f64,
    ) -> Self {
        let theta = object.theta() + normal_o.rad();
        ContactFrame {
            p: object.apply(point_o),
            n: object.apply_dir(normal_o.unit()),
            theta,
            kappa_o,
            kappa_f,
        }
    }

    /// Tangent `t = Ω n` of the object surface (`u2` of Σlo).
    #[inline]
    pub fn t(&self) -> Vec2 {
        perp(self.n)
    }

    /// Radius of the fingertip circle `r_f = 1/κf`.
    #[inline]
    pub fn tip_radius(&self) -> f64 {
        1.0 / self.kappa_f
    }

    /// The values a finger's placement at this contact is computed from (every field but
    /// κo, which no placement reads): `[p.x, p.y, n.x, n.y, θ, κf]`, the key of the
    /// placement cache (compared bit for bit, without the division of
    /// [`ContactFrame::p_kf`]).
    #[inline]
    pub fn placement_key(&self) -> [f64; 6] {
        [
            self.p.x,
            self.p.y,
            self.n.x,
            self.n.y,
            self.theta,
            self.kappa_f,
        ]
    }

    /// Centre of the fingertip circle, Σkf.
    #[inline]
    pub fn p_kf(&self) -> Vec2 {
        self.p + self.n / self.kappa_f
    }

    /// The finger's contact frame Σlf (Eq. 12: `^bA_Lf = ^bA_Lo A_rot(π)`).
    #[inline]
    pub fn finger_frame(&self) -> Pose {
        Pose::with_axis(self.p, self.theta + PI, -self.n)
    }

    /// `κo + κf > 0`: the surfaces touch at a single point (Sec. 3.3).
    #[inline]
    pub fn curvature_ok(&self) -> bool {
        self.kappa_o + self.kappa_f > 0.0
    }

    /// `κo ^kf p_ko · u1 = 1 + κo/κf`: finite also for a flat object (Eq. 109;
    /// `docs/conventions.md#contact-frames-and-curvature`).
    #[inline]
    pub fn lever(&self) -> f64 {
        1.0 + self.kappa_o / self.kappa_f
    }
}
