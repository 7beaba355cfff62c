//! The concrete grasp of one grid point: every number resolved, every unit SI.
//!
//! A [`Grasp`] is what the scenario layer produces for a grid point and what the stiffness
//! engine consumes. Object quantities are given in Σo where the scenario format says so
//! (contact points, normals, centre of gravity) and in Σb otherwise (object pose, gravity,
//! forces, a fixed finger base). Placing a finger ([`Finger::place`]) resolves its contact
//! frame and its base pose in Σb: a derived base puts the fingertip circle on the contact
//! with opposite normals (`docs/conventions.md#finger-kinematics`); a fixed base is checked
//! to do so.

use crate::chain_n::ChainN;
use crate::contact::{ContactFrame, ContactMode};
use crate::finger::{Chain, Kinematics};
use crate::geometry::{wrap_angle, Angle, Mat2, Pose, Vec2};
use crate::stiffness::FingerState;

/// Tolerance of the fixed-base touch check: distance (m) and normal angle (rad).
pub const TOUCH_TOL: f64 = 1e-9;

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
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Stiffness {
    /// The joint stiffness matrix S itself (symmetric positive definite).
    Joint(Mat2),
    /// The prismatic stiffness the finger must show at the contact, `diag(sx, sy)` in
    /// contact axes (normal first); S follows from Eq. (35) or Eq. (49).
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
}

/// One finger.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Finger {
    /// The two-joint chain.
    pub chain: Chain,
    /// Fingertip radius 1/κf (m), > 0.
    pub tip_radius: f64,
    /// Base placement.
    pub base: BasePlacement,
    /// Joint stiffness, or the stiffness required at the contact.
    pub stiffness: Stiffness,
    /// Force by the object on the finger, Σb (N).
    pub force: Vec2,
    /// The contact.
    pub contact: Contact,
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

    /// The base pose in Σb, derived or checked, and the chain's kinematics there.
    pub fn place(&self, contact: &ContactFrame) -> Result<(Pose, Kinematics), BaseMiss> {
        match self.base {
            BasePlacement::Derived { angle } => Ok(self.chain.place(angle, contact.p_kf())),
            BasePlacement::Fixed(base) => {
                let kin = self.chain.forward(&base, self.chain.q());
                touch_check(kin.p_kf, contact).map(|()| (base, kin))
            }
        }
    }

    /// The base pose in Σb, derived or checked.
    pub fn base_pose(&self, contact: &ContactFrame) -> Result<Pose, BaseMiss> {
        self.place(contact).map(|(base, _)| base)
    }

    /// The finger placed at the grasp (kinematics from [`Finger::place`]), with a given joint
    /// stiffness and force.
    pub fn state(
        &self,
        contact: ContactFrame,
        kin: Kinematics,
        stiffness: Mat2,
        force: Vec2,
    ) -> FingerState {
        FingerState {
            kin,
            c_q: self.chain.c_q(),
            contact,
            stiffness,
            force,
            mode: self.contact.mode,
            friction: self.contact.friction,
        }
    }
}

/// The chain of a finger with n > 2 joints (SCENARIO.md "Fingers with any number of
/// joints"). Such a finger keeps its [`Finger`] for everything that does not depend on the
/// joint count (tip radius, base placement, force, contact); its `chain` and `stiffness`
/// there are unused, and these are the ones that count.
#[derive(Clone, Debug, PartialEq)]
pub struct FingerJoints {
    /// The n-joint chain (geometry).
    pub chain: ChainN,
    /// The initial joint values q0 (rad or m), n entries.
    pub q: Vec<f64>,
    /// The joint stiffness S, n×n symmetric positive definite (N·m/rad, N/m).
    pub stiffness: nalgebra::DMatrix<f64>,
}

impl FingerJoints {
    /// The base pose in Σb of `finger` (whose base placement and tip radius are used) at
    /// `contact`, derived or checked as [`Finger::place`] does for two joints.
    pub fn base_pose(&self, finger: &Finger, contact: &ContactFrame) -> Result<Pose, BaseMiss> {
        match finger.base {
            BasePlacement::Derived { angle } => {
                Ok(self.chain.base_for(angle, &self.q, contact.p_kf()))
            }
            BasePlacement::Fixed(base) => {
                let p_kf = self.chain.tip_at(&base, &self.q);
                touch_check(p_kf, contact).map(|()| base)
            }
        }
    }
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
#[derive(Clone, Debug, PartialEq)]
pub struct Grasp {
    /// The object.
    pub object: Object,
    /// The fingers, in scenario order.
    pub fingers: Vec<Finger>,
    /// Per finger, its n-joint chain where it has more than two joints; empty when no
    /// finger does (then every finger is a two-joint [`Finger`] and nothing here is read).
    pub joints_n: Vec<Option<FingerJoints>>,
}

impl Grasp {
    /// The n-joint chain of finger `i`, when it has more than two joints.
    #[inline]
    pub fn finger_joints(&self, i: usize) -> Option<&FingerJoints> {
        self.joints_n.get(i).and_then(Option::as_ref)
    }
}
