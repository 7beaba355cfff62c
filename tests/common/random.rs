//! Random grasps for property tests (adapted from the generator of tests/exact.rs): 2–5
//! fingers, revolute/prismatic/mixed joints, both contact modes, object curvatures of both
//! signs and zero, forces in equilibrium (with and without gravity).

use graspopt::analysis::Analysis;
use graspopt::chain::{condition_ratio, Chain, Joint, JointType};
use graspopt::contact::ContactMode;
use graspopt::geometry::{perp, unit, Angle, Pose, Vec2};
use graspopt::model::{BasePlacement, Body, Contact, Finger, Grasp, Object, Stiffness};
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;

/// One random finger, before forces are known.
#[derive(Clone, Debug)]
pub struct FingerDraw {
    kinds: [JointType; 2],
    offsets: [Pose; 2],
    q: [f64; 2],
    tip: Vec2,
    tip_radius: f64,
    base_angle: f64,
    contact_angle: f64,
    contact_radius: f64,
    normal_tilt: f64,
    kappa_o: f64,
    rolling: bool,
    s: [f64; 3],
    push: f64,
    shear: f64,
}

/// A random finger; a rolling finger's drawn shear is zero in a quarter of the draws.
pub fn finger_draw() -> impl Strategy<Value = FingerDraw> {
    let kinds = prop::array::uniform2(
        prop_oneof![3 => Just(JointType::Revolute), 1 => Just(JointType::Prismatic)],
    );
    let offset =
        (0.0..0.04f64, -0.01..0.01f64, -1.5..1.5f64).prop_map(|(x, y, a)| Pose::new(x, y, a));
    let kappa = prop_oneof![1 => Just(0.0), 3 => -150.0..400.0f64];
    let shear = prop_oneof![1 => Just(0.0), 3 => -0.5..0.5f64];
    (
        kinds,
        prop::array::uniform2(offset),
        prop::array::uniform2(-2.0..2.0f64),
        (0.01..0.04f64, -0.01..0.01f64),
        (0.004..0.012f64),
        -3.1..3.1f64,
        (-3.1..3.1f64, 0.01..0.03f64, -0.6..0.6f64),
        kappa,
        any::<bool>(),
        (0.3..3.0f64, 0.3..3.0f64, -0.6..0.6f64),
        (0.5..5.0f64, shear),
    )
        .prop_map(
            |(
                kinds,
                offsets,
                q,
                tip,
                tip_radius,
                base_angle,
                (ca, cr, tilt),
                kappa_o,
                rolling,
                s,
                (push, shear),
            )| FingerDraw {
                kinds,
                offsets,
                q,
                tip: Vec2::new(tip.0, tip.1),
                tip_radius,
                base_angle,
                contact_angle: ca,
                contact_radius: cr,
                normal_tilt: tilt,
                kappa_o,
                rolling,
                s: [s.0, s.1, s.2],
                push,
                shear,
            },
        )
}

/// An object pose and an optional (mass, com) for gravity.
pub fn object_draw() -> impl Strategy<Value = (Pose, f64, Vec2)> {
    (
        (-0.05..0.05f64, -0.05..0.05f64, -3.1..3.1f64),
        prop_oneof![
            Just(None),
            (0.05..0.5f64, -0.01..0.01f64, -0.01..0.01f64).prop_map(Some)
        ],
    )
        .prop_map(|(p, g)| {
            let (mass, com) = g.map_or((0.0, Vec2::zeros()), |(m, x, y)| (m, Vec2::new(x, y)));
            (Pose::new(p.0, p.1, p.2), mass, com)
        })
}

/// Builds a grasp whose forces satisfy Σf = m g and the moment balance, by the least-norm
/// correction of the drawn normal and tangential components (sliding forces stay normal).
pub fn build(draws: &[FingerDraw], object: Pose, mass: f64, com: Vec2) -> Option<Grasp> {
    let mut fingers = Vec::new();
    for d in draws {
        // A prismatic joint moves along its axis; its stiffness is in N/m.
        let scale = |k: JointType| {
            if k == JointType::Prismatic {
                1000.0
            } else {
                1.0
            }
        };
        let (a, b) = (d.s[0] * scale(d.kinds[0]), d.s[1] * scale(d.kinds[1]));
        let c = d.s[2] * (a * b).sqrt();
        let q = d.q.map(|q| q * 0.01);
        let joints = vec![
            Joint {
                kind: d.kinds[0],
                offset: d.offsets[0],
                q: if d.kinds[0] == JointType::Revolute {
                    d.q[0]
                } else {
                    q[0]
                },
            },
            Joint {
                kind: d.kinds[1],
                offset: d.offsets[1],
                q: if d.kinds[1] == JointType::Revolute {
                    d.q[1]
                } else {
                    q[1]
                },
            },
        ];
        let kappa_o = d.kappa_o.max(-0.8 / d.tip_radius);
        fingers.push(Finger {
            body: Body::Chain {
                chain: Chain::new(joints, d.tip).expect("two joints"),
                base: BasePlacement::Derived {
                    angle: Angle::new(d.base_angle),
                },
            },
            tip_radius: d.tip_radius,
            stiffness: Stiffness::Joint(DMatrix::from_row_slice(2, 2, &[a, c, c, b])),
            force: Vec2::zeros(),
            contact: Contact {
                point: unit(d.contact_angle) * d.contact_radius,
                normal: Angle::new(d.contact_angle + d.normal_tilt),
                kappa_o,
                mode: if d.rolling {
                    ContactMode::Rolling
                } else {
                    ContactMode::Sliding
                },
                friction: None,
                bounds: Default::default(),
            },
        });
    }
    let gravity = Vec2::new(0.0, -9.81);
    let mut grasp = Grasp {
        object: Object {
            pose: object,
            mass,
            com,
            gravity,
        },
        fingers,
    };
    // Unknowns: λ_i (normal) for every finger, γ_i (tangential) for rolling fingers.
    let n = draws.len();
    let mut cols: Vec<(usize, bool)> = (0..n).map(|i| (i, false)).collect();
    cols.extend((0..n).filter(|&i| draws[i].rolling).map(|i| (i, true)));
    if cols.len() < 3 {
        return None; // a statically indeterminate set of unknowns is needed
    }
    let frames: Vec<_> = grasp
        .fingers
        .iter()
        .map(|f| f.contact_frame(&object))
        .collect();
    let mut a = DMatrix::<f64>::zeros(3, cols.len());
    let mut x0 = DVector::<f64>::zeros(cols.len());
    for (k, &(i, tangential)) in cols.iter().enumerate() {
        let dir = if tangential {
            perp(frames[i].n)
        } else {
            frames[i].n
        };
        let r = frames[i].p - object.p;
        a[(0, k)] = dir.x;
        a[(1, k)] = dir.y;
        a[(2, k)] = graspopt::geometry::cross(r, dir);
        x0[k] = if tangential {
            draws[i].shear * draws[i].push
        } else {
            draws[i].push
        };
    }
    // Σ f_i = m g;  Σ r_i × f_i = (p_g − p_o) × m g  (forces on the fingers).
    let w = gravity * mass;
    let rg = grasp.object.com_b() - object.p;
    let b = DVector::from_vec(vec![w.x, w.y, graspopt::geometry::cross(rg, w)]);
    let aat = &a * a.transpose();
    let y = aat.try_inverse()? * (&b - &a * &x0);
    let x = x0 + a.transpose() * y;
    if (&a * &x - &b).amax() > 1e-12 * (1.0 + b.amax()) || x.amax() > 1e3 {
        return None; // degenerate contact layout
    }
    for (k, &(i, tangential)) in cols.iter().enumerate() {
        let dir = if tangential {
            perp(frames[i].n)
        } else {
            frames[i].n
        };
        grasp.fingers[i].force += dir * x[k];
    }
    Some(grasp)
}

/// Whether a random grasp is well-posed: H defined, Jacobians (at Σlf and Σkf) far from
/// singular and a sliding finger's U_αα far from zero.
pub fn well_posed(grasp: &Grasp, a: &Analysis) -> bool {
    if !a.status.has_stiffness() || a.h.is_none() {
        return false;
    }
    for (f, fo) in grasp.fingers.iter().zip(a.fingers()) {
        let c = f.contact_frame(&grasp.object.pose);
        let Ok(kin) = f.place(&c) else {
            return false;
        };
        if condition_ratio(&kin.jacobian(c.p)) < 0.05
            || condition_ratio(&kin.jacobian(c.p_kf())) < 0.05
        {
            return false;
        }
        if let (Some(u), Some(h)) = (fo.stiffness.u_alpha_alpha, fo.stiffness.h) {
            if u.abs() < 1e-2 * h.amax().max(1.0) {
                return false;
            }
        }
    }
    true
}
