//! Random fingers of 2–5 joints for the tests of the general route (src/stiffness/general/)
//! and of the exact route (src/exact.rs): mixed revolute/prismatic joints with offsets, both
//! contact modes, object curvature of both signs and zero, a pushing force (normal when
//! sliding, with shear when rolling) and a random SPD stiffness matrix.
#![allow(dead_code)]

use graspopt::math::geometry::{perp, unit, Angle, Pose, Vec2};
use graspopt::mechanics::chain::{Chain, Joint, JointType, Kinematics};
use graspopt::mechanics::contact::{ContactFrame, ContactMode};
use graspopt::model::{BasePlacement, Body, Contact, Finger, Grasp, Object, Stiffness};
use graspopt::stiffness::general::finger_stiffness_general;
use graspopt::stiffness::{FingerInput, FingerStiffness, Scratch};
use nalgebra::DMatrix;
use proptest::prelude::*;

/// One random finger with everything a [`FingerInput`] borrows.
#[derive(Clone, Debug)]
pub struct RandomFinger {
    /// The finger (base derived from its contact; its force set).
    pub finger: Finger,
    /// Its joint stiffness S (n×n SPD).
    pub stiffness: DMatrix<f64>,
    /// The object pose Σo in Σb.
    pub object: Pose,
    /// The finger placed at the grasp.
    pub kin: Kinematics,
}

impl RandomFinger {
    /// A finger on an object at `object`, placed.
    pub fn new(finger: Finger, stiffness: DMatrix<f64>, object: Pose) -> RandomFinger {
        let kin = finger
            .place(&finger.contact_frame(&object))
            .expect("a derived base");
        RandomFinger {
            finger,
            stiffness,
            object,
            kin,
        }
    }

    /// The input of the stiffness routes.
    pub fn input(&self) -> FingerInput<'_> {
        FingerInput::new(&self.finger, &self.kin, &self.stiffness, self.object)
            .expect("a valid random finger")
    }

    /// The general route's result.
    pub fn general(&self) -> FingerStiffness {
        let mut out = FingerStiffness::default();
        finger_stiffness_general(&self.input(), &mut Scratch::default(), &mut out);
        out
    }

    /// The contact in Σb.
    pub fn contact(&self) -> ContactFrame {
        self.finger.contact_frame(&self.object)
    }

    /// The contact mode.
    pub fn mode(&self) -> ContactMode {
        self.finger.contact.mode
    }

    /// The point whose Jacobian decides `singular`: Σlf rolling, Σkf sliding.
    pub fn constrained_point(&self) -> Vec2 {
        let c = self.contact();
        match self.mode() {
            ContactMode::Rolling => c.p,
            ContactMode::Sliding => c.p_kf(),
        }
    }

    /// The same finger with its object frame Σo replaced by `Σo·d` (the contact re-expressed
    /// in the new frame, so that the grasp in Σb is the same), placed again.
    pub fn in_frame(&self, d: &Pose) -> RandomFinger {
        let mut finger = self.finger.clone();
        let c = d
            .inverse()
            .compose(&Pose::oriented(finger.contact.point, finger.contact.normal));
        finger.contact.point = c.p;
        finger.contact.normal = Angle::new(c.theta());
        RandomFinger::new(finger, self.stiffness.clone(), self.object.compose(d))
    }

    /// A grasp of this finger alone, without mass (for the exact route).
    pub fn grasp(&self) -> Grasp {
        Grasp {
            object: Object {
                pose: self.object,
                mass: 0.0,
                com: Vec2::zeros(),
                gravity: Vec2::new(0.0, -9.81),
            },
            fingers: vec![self.finger.clone()],
        }
    }

    /// Whether a joint of each kind is present.
    pub fn is_mixed(&self) -> bool {
        let chain = self.finger.chain().unwrap();
        let rev = (0..chain.len()).filter(|&j| chain.is_revolute(j)).count();
        rev > 0 && rev < chain.len()
    }
}

/// A random finger of `joints` joints (a range).
pub fn random_finger(
    joints: std::ops::RangeInclusive<usize>,
) -> impl Strategy<Value = RandomFinger> {
    joints
        .prop_flat_map(|n| {
            (
                prop::collection::vec(
                    (
                        prop_oneof![3 => Just(JointType::Revolute), 1 => Just(JointType::Prismatic)],
                        (0.005..0.04f64, -0.01..0.01f64, -1.5..1.5f64),
                        -2.0..2.0f64,
                        0.3..3.0f64,
                    ),
                    n,
                ),
                prop::collection::vec(-0.3..0.3f64, n * n),
                (0.01..0.04f64, -0.01..0.01f64, 0.004..0.012f64),
                (-3.1..3.1f64, -3.1..3.1f64, 0.01..0.03f64, -0.6..0.6f64),
                prop_oneof![1 => Just(0.0), 3 => -150.0..400.0f64],
                any::<bool>(),
                (0.5..5.0f64, prop_oneof![1 => Just(0.0), 3 => -0.5..0.5f64]),
                (-0.05..0.05f64, -0.05..0.05f64, -3.1..3.1f64),
            )
        })
        .prop_map(
            |(joints, mix, (tx, ty, r_f), (base_angle, ca, cr, tilt), kappa_o, rolling, (push, shear), obj)| {
                let n = joints.len();
                let chain = Chain::new(
                    joints
                        .iter()
                        .enumerate()
                        .map(|(j, (kind, (x, y, a), q, _))| Joint {
                            kind: *kind,
                            offset: if j == 0 { Pose::IDENTITY } else { Pose::new(*x, *y, *a) },
                            q: if *kind == JointType::Revolute { *q } else { 0.01 * q },
                        })
                        .collect(),
                    Vec2::new(tx, ty),
                )
                .unwrap();
                // S = D^½ (I + M Mᵀ/n) D^½ with D = diag (N·m/rad revolute, N/m prismatic).
                let d: Vec<f64> = joints
                    .iter()
                    .map(|(kind, _, _, s)| s * if *kind == JointType::Prismatic { 1000.0 } else { 1.0 })
                    .collect();
                let m = DMatrix::from_row_slice(n, n, &mix);
                let core = DMatrix::identity(n, n) + &m * m.transpose() / n as f64;
                let stiffness = DMatrix::from_fn(n, n, |r, c| core[(r, c)] * (d[r] * d[c]).sqrt());
                let object = Pose::new(obj.0, obj.1, obj.2);
                let kappa_f = 1.0 / r_f;
                let mode = if rolling { ContactMode::Rolling } else { ContactMode::Sliding };
                let contact = Contact {
                    point: unit(ca) * cr,
                    normal: Angle::new(ca + tilt),
                    kappa_o: kappa_o.max(-0.8 * kappa_f),
                    mode,
                    friction: None,
                    bounds: Default::default(),
                };
                let normal = object.apply_dir(contact.normal.unit());
                let shear = if rolling { shear } else { 0.0 };
                let finger = Finger {
                    body: Body::Chain {
                        chain,
                        base: BasePlacement::Derived { angle: Angle::new(base_angle) },
                    },
                    tip_radius: r_f,
                    stiffness: Stiffness::Joint(stiffness.clone()),
                    force: (normal + perp(normal) * shear) * push,
                    contact,
                };
                RandomFinger::new(finger, stiffness, object)
            },
        )
}
