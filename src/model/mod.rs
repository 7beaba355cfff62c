//! The concrete grasp of one grid point: every number resolved, every unit SI.
//!
//! A [`Grasp`] is what the scenario layer produces for a grid point and what the stiffness
//! engine consumes. Object quantities are given in Σo where the scenario format says so
//! (contact points, normals, centre of gravity) and in Σb otherwise (object pose, gravity,
//! forces, a fixed finger base). Every finger has one model, whatever its number of joints:
//! its [`Chain`] (n ≥ 2 joints with their values) and its joint stiffness (n×n, or for two
//! joints the stiffness wanted at the contact). Placing a finger ([`Finger::place_into`])
//! resolves its base pose and kinematics in Σb: a derived base puts the fingertip circle on the
//! contact with opposite normals (`docs/conventions.md#finger-kinematics`); a fixed base is
//! checked to do so.

pub mod status;
pub mod tolerances;

use crate::math::geometry::{wrap_angle, Angle, Pose, Vec2};
use crate::mechanics::chain::{Chain, JointType, Kinematics};
use crate::mechanics::contact::{ContactFrame, ContactMode};
use nalgebra::DMatrix;

pub use tolerances::TOUCH_TOL;

/// The grasped object.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Object {
    /// Pose of Σo in Σb.
    pub pose: Pose,
    /// Mass (kg); 0 means no gravity term.
    pub mass: f64,
    /// Centre of gravity in Σo.
    pub com: Vec2,
    /// Physical gravitational acceleration in Σb (pointing down).
    pub gravity: Vec2,
}

impl Object {
    /// The weight vector `m g` in Σb (N).
    pub fn weight(&self) -> Vec2 {
        self.gravity * self.mass
    }
    /// The centre of gravity in Σb.
    pub fn com_b(&self) -> Vec2 {
        self.pose.apply(self.com)
    }
}

/// Where the finger base is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BasePlacement {
    /// Orientation given, position derived from the contact.
    Derived {
        /// Orientation of the base frame in Σb.
        angle: Angle,
    },
    /// A fixed base pose in Σb, checked against the contact.
    Fixed(Pose),
}

/// How the joint stiffness is given.
#[derive(Clone, Debug, PartialEq)]
pub enum Stiffness {
    /// The joint stiffness matrix S itself, n×n symmetric positive definite (N·m/rad, N/m).
    Joint(DMatrix<f64>),
    /// Two-joint fingers only: the prismatic stiffness the finger must show at the contact,
    /// `diag(sx, sy)` in contact axes (normal first); S follows from Eq. (35) or Eq. (49).
    AtContact([f64; 2]),
}

/// The contact of one finger, in Σo.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact {
    /// Contact point on the object surface, in Σo.
    pub point: Vec2,
    /// Angle of the object's outward normal, in Σo.
    pub normal: Angle,
    /// Object surface curvature κo (1/m).
    pub kappa_o: f64,
    /// Sliding or rolling.
    pub mode: ContactMode,
    /// Coulomb coefficient μ, when given.
    pub friction: Option<f64>,
    /// This contact's own force bounds, overriding `[forces]`' (when forces are assigned).
    pub bounds: ContactBounds,
}

/// A contact's own bounds on its normal push λ (N), for force assignment
/// (`[finger.contact] grip`, `limit`, `push`); `None` takes `[forces]`' value.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ContactBounds {
    /// The contact's minimum normal push.
    pub grip: Option<f64>,
    /// The contact's maximum normal push.
    pub limit: Option<f64>,
    /// A set normal push (a clamp): grip = limit = push, over the two above.
    pub push: Option<f64>,
}

impl ContactBounds {
    /// The contact's minimum push: its `push`, else its `grip`, else `grip` (`[forces]`').
    #[inline]
    pub fn grip_or(&self, grip: f64) -> f64 {
        self.push.or(self.grip).unwrap_or(grip)
    }

    /// The contact's maximum push: its `push`, else its `limit`, else `limit` (`[forces]`').
    #[inline]
    pub fn limit_or(&self, limit: Option<f64>) -> Option<f64> {
        self.push.or(self.limit).or(limit)
    }

    /// Where the contact gives one bound of its own and no `push`, whether that bound is on the
    /// wrong side of the shared one it is paired with (`grip`, `limit`: `[forces]`'): its own
    /// `limit` below `grip`, or its own `grip` above `limit`. The rule's message (the field is
    /// `contact.limit`, resp. `contact.grip`); `None` where it holds or does not apply.
    #[inline]
    pub fn against_shared(&self, grip: f64, limit: Option<f64>) -> Option<&'static str> {
        if self.push.is_some() {
            return None;
        }
        match (self.grip, self.limit) {
            (None, Some(own)) if own < grip => Some(
                "must be ≥ forces.grip (a contact without a grip of its own pushes at least that)",
            ),
            (Some(own), None) if limit.is_some_and(|l| l < own) => Some(
                "must be ≤ forces.limit (a contact without a limit of its own pushes at most that)",
            ),
            _ => None,
        }
    }
}

/// What carries a finger's fingertip circle.
#[derive(Debug, PartialEq)]
pub enum Body {
    /// A serial chain of n ≥ 2 joints, with the joint values of the grasp, on its base.
    Chain {
        /// The chain.
        chain: Chain,
        /// Base placement.
        base: BasePlacement,
    },
    /// A locator: a fixed pin, the paper's prismatic model at the contact (two springs along
    /// the contact normal and tangent, Eqs. 70–71 and 77–78). It has no joints of its own, no
    /// base and no links; its stiffness is [`Stiffness::AtContact`] `[s_normal, s_tangent]`,
    /// which its two virtual prismatic joints realise as they are (S = diag).
    Locator,
}

impl Body {
    /// Whether `self` and `other` are the same body bit for bit (the identity of a cache
    /// key: see [`crate::math::geometry::bits_differ`]). Where it holds, they are equal
    /// (`==`) too, unless a value is NaN.
    #[inline]
    pub fn same_bits(&self, other: &Body) -> bool {
        match (self, other) {
            (Body::Chain { chain, base }, Body::Chain { chain: c, base: b }) => {
                let base = match (base, b) {
                    (BasePlacement::Derived { angle }, BasePlacement::Derived { angle: a }) => {
                        angle.bits_differ(a)
                    }
                    (BasePlacement::Fixed(p), BasePlacement::Fixed(q)) => p.bits_differ(q),
                    _ => 1,
                };
                (chain.bits_differ(c) | base) == 0
            }
            (Body::Locator, Body::Locator) => true,
            _ => false,
        }
    }
}

impl Clone for Body {
    fn clone(&self) -> Self {
        match self {
            Body::Chain { chain, base } => Body::Chain {
                chain: chain.clone(),
                base: *base,
            },
            Body::Locator => Body::Locator,
        }
    }

    /// Reuses the chain's buffer where both are chains.
    fn clone_from(&mut self, source: &Self) {
        match (self, source) {
            (Body::Chain { chain, base }, Body::Chain { chain: c, base: b }) => {
                chain.clone_from(c);
                *base = *b;
            }
            (this, source) => *this = source.clone(),
        }
    }
}

/// One finger.
#[derive(Debug, PartialEq)]
pub struct Finger {
    /// A chain on its base, or a locator.
    pub body: Body,
    /// Fingertip radius 1/κf (m), > 0.
    pub tip_radius: f64,
    /// Joint stiffness, or the stiffness required at the contact (a locator's springs).
    pub stiffness: Stiffness,
    /// Force by the object on the finger, Σb (N).
    pub force: Vec2,
    /// The contact.
    pub contact: Contact,
}

impl Clone for Finger {
    fn clone(&self) -> Self {
        Finger {
            body: self.body.clone(),
            tip_radius: self.tip_radius,
            stiffness: self.stiffness.clone(),
            force: self.force,
            contact: self.contact,
        }
    }

    /// Reuses the chain's and the stiffness matrix's buffers where they fit.
    fn clone_from(&mut self, source: &Self) {
        self.body.clone_from(&source.body);
        match (&mut self.stiffness, &source.stiffness) {
            (Stiffness::Joint(a), Stiffness::Joint(b)) if a.shape() == b.shape() => a.copy_from(b),
            (a, b) => *a = b.clone(),
        }
        self.tip_radius = source.tip_radius;
        self.force = source.force;
        self.contact = source.contact;
    }
}

/// A fixed base that does not put the fingertip on its contact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BaseMiss {
    /// Distance between the fingertip-circle centre and where it must be (m).
    pub distance: f64,
    /// Angle between the fingertip normal and the reversed object normal (rad).
    pub angle: f64,
}

impl Finger {
    /// The chain, unless the finger is a locator.
    #[inline]
    pub fn chain(&self) -> Option<&Chain> {
        match &self.body {
            Body::Chain { chain, .. } => Some(chain),
            Body::Locator => None,
        }
    }

    /// The chain, mutably, unless the finger is a locator.
    #[inline]
    pub fn chain_mut(&mut self) -> Option<&mut Chain> {
        match &mut self.body {
            Body::Chain { chain, .. } => Some(chain),
            Body::Locator => None,
        }
    }

    /// The base placement, unless the finger is a locator.
    #[inline]
    pub fn base(&self) -> Option<BasePlacement> {
        match &self.body {
            Body::Chain { base, .. } => Some(*base),
            Body::Locator => None,
        }
    }

    /// Whether the finger is a locator.
    #[inline]
    pub fn is_locator(&self) -> bool {
        matches!(self.body, Body::Locator)
    }

    /// The number of joints: the chain's, or a locator's two virtual prismatic ones (the
    /// entries of its `tau`).
    #[inline]
    pub fn joint_count(&self) -> usize {
        self.chain().map_or(2, Chain::len)
    }

    /// The contact frame in Σb for an object at `object`.
    pub fn contact_frame(&self, object: &Pose) -> ContactFrame {
        ContactFrame::on_object(
            object,
            self.contact.point,
            self.contact.normal,
            self.contact.kappa_o,
            1.0 / self.tip_radius,
        )
    }

    /// The base pose in Σb, derived or checked, and the chain's kinematics there, into
    /// `out` (whose `base` is that pose; see [`Chain::place_into`]). Allocation-free once
    /// `out` has held as many joints.
    pub fn place_into(&self, contact: &ContactFrame, out: &mut Kinematics) -> Result<(), BaseMiss> {
        match &self.body {
            Body::Chain {
                chain,
                base: BasePlacement::Derived { angle },
            } => {
                chain.place_into(*angle, contact.p_kf(), out);
                Ok(())
            }
            Body::Chain {
                chain,
                base: BasePlacement::Fixed(base),
            } => {
                chain.forward_into(base, out);
                touch_check(out.p_kf, contact)
            }
            Body::Locator => {
                locator_kinematics(contact, out);
                Ok(())
            }
        }
    }

    /// [`Finger::place_into`] into a new buffer.
    pub fn place(&self, contact: &ContactFrame) -> Result<Kinematics, BaseMiss> {
        let mut kin = Kinematics::default();
        self.place_into(contact, &mut kin).map(|()| kin)
    }

    /// The base pose in Σb, derived or checked (without keeping the kinematics).
    /// A locator's is the frame of its first virtual joint (at the tip-circle centre, x axis
    /// along the object's outward normal).
    pub fn base_pose(&self, contact: &ContactFrame) -> Result<Pose, BaseMiss> {
        match &self.body {
            Body::Chain {
                chain,
                base: BasePlacement::Derived { angle },
            } => Ok(chain.base_for(*angle, contact.p_kf())),
            Body::Chain {
                chain,
                base: BasePlacement::Fixed(base),
            } => touch_check(chain.tip_at(base), contact).map(|()| *base),
            Body::Locator => Ok(locator_frames(contact)[0]),
        }
    }
}

/// The frames of a locator's two virtual prismatic joints at `contact`: both at the
/// tip-circle centre Σkf, the first with its x axis along the object's outward normal n
/// (`−R_Lf u1`), the second along the tangent t = Ω n (`−R_Lf u2`), as the paper's prismatic
/// model has them (`docs/conventions.md#finger-kinematics`, Eqs. 26/48).
pub fn locator_frames(contact: &ContactFrame) -> [Pose; 2] {
    let p = contact.p_kf();
    [
        Pose::with_axis(p, contact.theta, contact.n),
        Pose::with_axis(p, contact.theta + std::f64::consts::FRAC_PI_2, contact.t()),
    ]
}

/// A locator's kinematics at `contact` into `out`: its two virtual prismatic joints at zero
/// displacement (see [`locator_frames`]); the tip circle is fixed in the second one's frame,
/// at its origin. Allocation-free once `out` has held two joints.
pub fn locator_kinematics(contact: &ContactFrame, out: &mut Kinematics) {
    let frames = locator_frames(contact);
    out.base = frames[0];
    out.kinds.clear();
    out.kinds.extend([JointType::Prismatic; 2]);
    out.q.clear();
    out.q.extend([0.0; 2]);
    out.frames.clear();
    out.frames.extend(frames);
    out.last = frames[1];
    out.p_kf = frames[1].p;
}

/// Whether a fingertip-circle centre at `p_kf` touches `contact` with opposite normals
/// (within [`TOUCH_TOL`]).
fn touch_check(p_kf: Vec2, contact: &ContactFrame) -> Result<(), BaseMiss> {
    let d = contact.p - p_kf;
    // The fingertip touches the contact point when it is on the circle, and the normals are
    // opposite when the contact lies along −n from the centre.
    let distance = (p_kf - contact.p_kf()).norm();
    let angle = if d.norm() > 0.0 {
        wrap_angle(d.y.atan2(d.x) - (contact.theta + std::f64::consts::PI)).abs()
    } else {
        std::f64::consts::PI
    };
    if distance <= TOUCH_TOL && angle <= TOUCH_TOL {
        Ok(())
    } else {
        Err(BaseMiss { distance, angle })
    }
}

/// A grasp: one object and its fingers.
#[derive(Debug, PartialEq)]
pub struct Grasp {
    /// The object.
    pub object: Object,
    /// The fingers, in scenario order.
    pub fingers: Vec<Finger>,
}

impl Clone for Grasp {
    fn clone(&self) -> Self {
        Grasp {
            object: self.object,
            fingers: self.fingers.clone(),
        }
    }

    /// Reuses the fingers' buffers (no allocation when the shapes are the same).
    fn clone_from(&mut self, source: &Self) {
        self.object = source.object;
        self.fingers.clone_from(&source.fingers);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chain(q1: f64, kinds: [JointType; 2], base: BasePlacement) -> Body {
        Body::Chain {
            chain: Chain::shorthand(&[0.03, 0.03], &[0.7, q1], &kinds).unwrap(),
            base,
        }
    }

    #[test]
    fn same_bits_tells_every_input_of_a_placement_apart() {
        let rr = [JointType::Revolute; 2];
        let rp = [JointType::Revolute, JointType::Prismatic];
        let derived = BasePlacement::Derived {
            angle: Angle::new(0.2),
        };
        let a = chain(1.1, rr, derived);
        assert!(a.same_bits(&chain(1.1, rr, derived)));
        assert!(a.same_bits(&a.clone()));
        assert!(Body::Locator.same_bits(&Body::Locator));
        for other in [
            chain(1.1 + 1e-15, rr, derived),
            chain(1.1, rp, derived),
            chain(
                1.1,
                rr,
                BasePlacement::Derived {
                    angle: Angle::new(0.2 + 1e-15),
                },
            ),
            chain(1.1, rr, BasePlacement::Fixed(Pose::new(0.0, 0.0, 0.2))),
            Body::Locator,
        ] {
            assert!(!a.same_bits(&other) && !other.same_bits(&a), "{other:?}");
        }
        let fixed = |x| chain(1.1, rr, BasePlacement::Fixed(Pose::new(x, 0.0, 0.2)));
        assert!(fixed(0.01).same_bits(&fixed(0.01)));
        assert!(!fixed(0.01).same_bits(&fixed(0.010000000000000002)));
        // The tip and the joint count are inputs too.
        let Body::Chain { chain: c, .. } = &a else {
            unreachable!()
        };
        let mut tip = c.clone();
        *tip.tip_mut() += Vec2::new(0.0, 1e-9);
        assert!(!a.same_bits(&Body::Chain {
            chain: tip,
            base: derived
        }));
        let three = Chain::shorthand(
            &[0.03, 0.03, 0.03],
            &[0.7, 1.1, 0.0],
            &[JointType::Revolute; 3],
        )
        .unwrap();
        assert!(!a.same_bits(&Body::Chain {
            chain: three,
            base: derived
        }));
    }
}
