//! Random fingers of 2–5 joints for the tests of the general route (src/stiffness_n.rs) and
//! the n-joint exact route (src/exact_n.rs): mixed revolute/prismatic joints with offsets,
//! both contact modes, object curvature of both signs and zero, a pushing force (normal when
//! sliding, with shear when rolling) and a random SPD stiffness matrix.
#![allow(dead_code)]

use graspopt::chain_n::{ChainN, JointN};
use graspopt::contact::ContactMode;
use graspopt::finger::JointType;
use graspopt::geometry::{perp, unit, Angle, Pose, Vec2};
use graspopt::stiffness_n::{ContactN, FingerInput};
use nalgebra::DMatrix;
use proptest::prelude::*;

/// One random finger with everything a [`FingerInput`] borrows.
#[derive(Clone, Debug)]
pub struct RandomFinger {
    pub chain: ChainN,
    pub q0: Vec<f64>,
    pub stiffness: DMatrix<f64>,
    pub base: Pose,
    pub force: Vec2,
    pub contact: ContactN,
    pub object: Pose,
}

impl RandomFinger {
    /// The input of the general and exact routes.
    pub fn input(&self) -> FingerInput<'_> {
        FingerInput::new(
            &self.chain,
            self.base,
            &self.q0,
            &self.stiffness,
            self.force,
            self.contact,
            self.object,
        )
        .expect("a valid random finger")
    }

    /// Whether a joint of each kind is present.
    pub fn is_mixed(&self) -> bool {
        let rev = (0..self.chain.len())
            .filter(|&j| self.chain.is_revolute(j))
            .count();
        rev > 0 && rev < self.chain.len()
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
                let chain = ChainN::new(
                    joints
                        .iter()
                        .enumerate()
                        .map(|(j, (kind, (x, y, a), _, _))| JointN {
                            kind: *kind,
                            offset: if j == 0 { Pose::IDENTITY } else { Pose::new(*x, *y, *a) },
                        })
                        .collect(),
                    Vec2::new(tx, ty),
                )
                .unwrap();
                let q0: Vec<f64> = joints
                    .iter()
                    .map(|(kind, _, q, _)| if *kind == JointType::Revolute { *q } else { 0.01 * q })
                    .collect();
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
                let contact = ContactN {
                    pose: Pose::at(unit(ca) * cr, ca + tilt),
                    kappa_o: kappa_o.max(-0.8 * kappa_f),
                    kappa_f,
                    mode: if rolling { ContactMode::Rolling } else { ContactMode::Sliding },
                    friction: None,
                };
                let lo = object.compose(&contact.pose);
                let normal = lo.x_axis();
                let base = chain.base_for(Angle::new(base_angle), &q0, lo.p + normal * r_f);
                let shear = if rolling { shear } else { 0.0 };
                let force = (normal + perp(normal) * shear) * push;
                RandomFinger { chain, q0, stiffness, base, force, contact, object }
            },
        )
}
