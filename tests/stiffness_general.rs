//! The general route (src/stiffness/general/, every n ≥ 2) against the two-joint closed forms
//! of src/stiffness/mod.rs, which the one entry point takes for two joints: equal to 1e-12 on every
//! shipped scenario and on random grasps. Then the general route's limits, invariances and
//! internal stability.

mod common;
mod njoint_common;

use common::random::{build, finger_draw, object_draw, well_posed};
use graspopt::analysis::{analyze_into, Analysis};
use graspopt::math::geometry::{perp, Angle, Mat3, Pose, Vec2, Vec3};
use graspopt::mechanics::chain::{Chain, Joint, JointType};
use graspopt::mechanics::contact::ContactMode;
use graspopt::model::status::Status;
use graspopt::model::{BasePlacement, Body, Contact, Finger, Grasp, Stiffness};
use graspopt::run::point::PointEvaluator;
use graspopt::scenario::Scenario;
use graspopt::stiffness::general::finger_stiffness_general;
use graspopt::stiffness::{FingerInput, FingerStiffness, Scratch};
use nalgebra::DMatrix;
use njoint_common::{random_finger, RandomFinger};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

/// max|a − b| / max(max|a|, max|b|).
fn rel3(a: &Mat3, b: &Mat3) -> f64 {
    (a - b).amax() / a.amax().max(b.amax()).max(1e-300)
}

/// Compares every finger of an analysed grasp with the general route; returns the number of
/// fingers compared.
fn compare(grasp: &Grasp, analysis: &Analysis, what: &str) -> usize {
    let object = grasp.object.pose;
    let mut compared = 0;
    let mut scratch = Scratch::default();
    for (i, (finger, fo)) in grasp.fingers.iter().zip(analysis.fingers()).enumerate() {
        // A locator has no chain (its H, Eqs. 70–71 and 77–78, is tests/locators.rs's).
        let Some(chain) = finger.chain() else {
            continue;
        };
        if chain.len() != 2 {
            continue; // n > 2 joints: the general route is the analysis itself
        }
        let kin = finger
            .place(&finger.contact_frame(&object))
            .expect("placed");
        let input = FingerInput::new(finger, &kin, &fo.joint_stiffness, object).expect("valid");
        let mut general = FingerStiffness::default();
        finger_stiffness_general(&input, &mut scratch, &mut general);
        let closed = &fo.stiffness;
        let ctx = format!("{what}, finger {i}");
        assert_eq!(general.status, closed.status, "{ctx}: status");
        assert_eq!(general.internal_stable, closed.internal_stable, "{ctx}");
        assert_eq!(general.internal_dof, closed.internal_dof, "{ctx}");
        let tau_scale = closed.tau.iter().fold(1e-300f64, |m, t| m.max(t.abs()));
        for k in 0..2 {
            assert!(
                (general.tau[k] - closed.tau[k]).abs() <= 1e-12 * tau_scale,
                "{ctx}: tau {:?} vs {:?}",
                general.tau,
                closed.tau
            );
            let q_scale = closed.q_c[k].abs().max(1e-300);
            assert!(
                (general.q_c[k] - closed.q_c[k]).abs() <= 1e-12 * q_scale.max(tau_scale),
                "{ctx}: q_c {:?} vs {:?}",
                general.q_c,
                closed.q_c
            );
        }
        let gs = closed.g.amax().max(general.g.amax()).max(1e-300);
        assert!(
            (general.g - closed.g).amax() <= 1e-12 * gs,
            "{ctx}: G {} vs {}",
            general.g,
            closed.g
        );
        match (&general.h, &closed.h) {
            (Some(a), Some(b)) => assert!(
                rel3(a, b) <= 1e-12,
                "{ctx}: H rel {:e}\n{a}\n{b}",
                rel3(a, b)
            ),
            (None, None) => {}
            (a, b) => panic!("{ctx}: H {a:?} vs {b:?}"),
        }
        match (general.u_alpha_alpha, closed.u_alpha_alpha) {
            (Some(a), Some(b)) => {
                let scale = a
                    .abs()
                    .max(b.abs())
                    .max(closed.h.map_or(0.0, |h| h.amax() * 1e-6));
                assert!(
                    (a - b).abs() <= 1e-12 * scale.max(1e-300),
                    "{ctx}: U_aa {a:e} vs {b:e}"
                );
            }
            (None, None) => {}
            (a, b) => panic!("{ctx}: U_aa {a:?} vs {b:?}"),
        }
        compared += 1;
    }
    compared
}

#[test]
fn general_route_reproduces_closed_forms_on_every_shipped_scenario() {
    let mut files: Vec<_> = std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 9);
    let mut total = 0;
    for path in &files {
        let text = std::fs::read_to_string(path).unwrap();
        let scenario = Scenario::from_toml(&text).unwrap();
        let mut ev = PointEvaluator::new(&scenario);
        let points = scenario.len();
        for index in 0..points {
            ev.evaluate(index);
            if ev.analysis().fingers().len() != ev.grasp().fingers.len() {
                continue; // a point without per-finger results (infeasible forces)
            }
            let grasp = ev.grasp().clone();
            total += compare(
                &grasp,
                ev.analysis(),
                &format!("{} point {index}", path.display()),
            );
        }
    }
    assert!(total > 100, "{total}");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, max_global_rejects: 20000, rng_seed: RngSeed::Fixed(0x6e6a_6f69), ..ProptestConfig::default() })]

    #[test]
    fn general_route_reproduces_closed_forms_on_random_two_joint_grasps(
        draws in prop::collection::vec(finger_draw(), 2..=5),
        (object, mass, com) in object_draw(),
    ) {
        let grasp = build(&draws, object, mass, com);
        prop_assume!(grasp.is_some());
        let grasp = grasp.unwrap();
        let mut a = Analysis::default();
        analyze_into(&grasp, &Vec3::repeat(1.0), &mut a);
        prop_assume!(a.fingers().len() == grasp.fingers.len() && well_posed(&grasp, &a));
        prop_assert!(compare(&grasp, &a, "random grasp") >= 2);
    }

    #[test]
    fn h_is_symmetric_and_moves_with_the_object_frame(
        rf in random_finger(2..=5),
        (dx, dy, dt) in (-0.05..0.05f64, -0.05..0.05f64, -3.1..3.1f64),
    ) {
        let a = rf.general();
        prop_assume!(a.h.is_some() && a.reduced_min.is_none_or(|m| m > 5e-2 * rf.stiffness.amax().min(1.0)));
        prop_assume!(graspopt::mechanics::chain::condition_ratio(&rf.kin.jacobian(rf.constrained_point())) > 0.05);
        let h = a.h.unwrap();
        prop_assert!((h - h.transpose()).amax() <= 1e-12 * h.amax(), "asymmetric {h}");
        // The same grasp described in a frame Σo' = Σo·D: contact pose D⁻¹·C, ε' = T ε with
        // T = [[R_dᵀ, R_dᵀ Ω p_d], [0, 1]] to first order, so G = Tᵀ G'.
        let d = Pose::new(dx, dy, dt);
        let b = rf.in_frame(&d).general();
        prop_assert_eq!(a.status, b.status);
        let hm = b.h.expect("H in the moved frame");
        let rt = d.rotation().transpose();
        let w = rt * perp(d.p);
        let t = Mat3::new(rt[(0, 0)], rt[(0, 1)], w.x, rt[(1, 0)], rt[(1, 1)], w.y, 0.0, 0.0, 1.0);
        // ε' = φ(ε) = (R_dᵀ (v + (Rot ζ − I) p_d), ζ) is nonlinear in ζ, so a finger that is
        // not in equilibrium alone (G ≠ 0) has the extra term G'_xy·∂²φ_xy/∂ζ² in H_ζζ; in
        // equilibrium (the grasp's G = 0) it is H = Tᵀ H' T.
        let mut back = t.transpose() * hm * t;
        back[(2, 2)] -= Vec2::new(b.g.x, b.g.y).dot(&(rt * d.p));
        prop_assert!(rel3(&h, &back) <= 1e-11, "rel {:e}\n{h}\n{back}\n{rf:?}\n{a:?}", rel3(&h, &back));
        let g_back = t.transpose() * b.g;
        prop_assert!((a.g - g_back).amax() <= 1e-12 * a.g.amax().max(1e-300));
    }
}

/// A finger of `joints` (with their values) and `tip`, tip radius 5 mm, base angle 0,
/// touching an object (Σo = Σb) whose outward normal at the contact has angle
/// `normal_angle`; the force on the finger is `push` along that normal plus `shear` times it
/// along the tangent.
fn touching(
    joints: Vec<Joint>,
    tip: Vec2,
    mode: ContactMode,
    kappa_o: f64,
    normal_angle: f64,
    push: f64,
    shear: f64,
) -> Finger {
    let chain = Chain::new(joints, tip).unwrap();
    let r_f = 0.005;
    let p_kf = chain.tip_at(&Pose::IDENTITY);
    // Contact point on the tip circle opposite to the object's outward normal.
    let n = Vec2::new(normal_angle.cos(), normal_angle.sin());
    let f = n * push;
    Finger {
        body: Body::Chain {
            chain,
            base: BasePlacement::Derived { angle: Angle::ZERO },
        },
        tip_radius: r_f,
        stiffness: Stiffness::Joint(DMatrix::identity(1, 1)),
        force: f + perp(f) * shear,
        contact: Contact {
            point: p_kf - n * r_f,
            normal: Angle::new(normal_angle),
            kappa_o,
            mode,
            friction: None,
            bounds: Default::default(),
        },
    }
}

/// The general route on `finger` with joint stiffness `s`, the object at Σb.
fn general(finger: &Finger, s: DMatrix<f64>) -> FingerStiffness {
    RandomFinger::new(finger.clone(), s, Pose::IDENTITY).general()
}

fn revolute(x: f64, y: f64, a: f64, q: f64) -> Joint {
    Joint {
        kind: JointType::Revolute,
        offset: Pose::new(x, y, a),
        q,
    }
}

/// `finger` with joint 3 frozen at its value: a two-joint chain whose tip is joint 3's frame
/// turned by q3, then the tip.
fn frozen(finger: &Finger) -> Finger {
    let j = finger.chain().unwrap().joints();
    let last = j[2].offset.compose(&Pose::rot(j[2].q));
    Finger {
        body: Body::Chain {
            chain: Chain::new(vec![j[0], j[1]], last.apply(finger.chain().unwrap().tip())).unwrap(),
            base: finger.base().unwrap(),
        },
        ..finger.clone()
    }
}

#[test]
fn a_stiff_third_joint_converges_to_the_frozen_two_joint_finger() {
    let joints = vec![
        revolute(0.0, 0.0, 0.0, 0.6),
        revolute(0.03, 0.0, 0.0, 0.9),
        revolute(0.025, 0.0, 0.0, -0.5),
    ];
    for (mode, kappa_o) in [
        (ContactMode::Rolling, 100.0),
        (ContactMode::Sliding, -50.0),
        (ContactMode::Rolling, 0.0),
    ] {
        let shear = if mode == ContactMode::Rolling {
            0.2
        } else {
            0.0
        };
        let three = touching(
            joints.clone(),
            Vec2::new(0.02, 0.0),
            mode,
            kappa_o,
            -2.2,
            2.0,
            shear,
        );
        let s2 = DMatrix::from_row_slice(2, 2, &[1.2, 0.1, 0.1, 0.7]);
        let reference = general(&frozen(&three), s2);
        let h2 = reference.h.unwrap();
        assert_eq!(reference.status, Status::Ok, "{mode:?}");
        let mut errors = Vec::new();
        for k in [1e6, 1e8, 1e10] {
            let s3 = DMatrix::from_row_slice(3, 3, &[1.2, 0.1, 0.0, 0.1, 0.7, 0.0, 0.0, 0.0, k]);
            let r = general(&three, s3);
            assert_eq!(r.status, Status::Ok, "{mode:?} k = {k:e}");
            errors.push(rel3(&r.h.unwrap(), &h2));
            if mode == ContactMode::Sliding {
                let (a, b) = (r.u_alpha_alpha.unwrap(), reference.u_alpha_alpha.unwrap());
                assert!((a - b).abs() <= 1e-4 * b.abs(), "U_aa {a} vs {b}");
            }
        }
        // The error falls as 1/k: each factor 100 in k divides it by about 100.
        assert!(errors[0] < 1e-4, "{mode:?}: {errors:?}");
        for w in errors.windows(2) {
            let ratio = w[0] / w[1];
            assert!(
                (50.0..200.0).contains(&ratio),
                "{mode:?}: errors {errors:?}"
            );
        }
    }
}

#[test]
fn a_soft_joint_at_the_fingertip_centre_turns_rolling_into_sliding() {
    // Joint 3 sits at the tip-circle centre: the fingertip disc turns about its centre.
    let joints = vec![
        revolute(0.0, 0.0, 0.0, 0.6),
        revolute(0.03, 0.0, 0.0, 0.9),
        revolute(0.03, 0.0, 0.0, 0.3),
    ];
    for kappa_o in [100.0, 0.0, -60.0] {
        let three = touching(
            joints.clone(),
            Vec2::zeros(),
            ContactMode::Rolling,
            kappa_o,
            -2.0,
            1.5,
            0.0,
        );
        let mut two = three.clone();
        *two.chain_mut().unwrap() =
            Chain::shorthand(&[0.03, 0.03], &[0.6, 0.9], &[JointType::Revolute; 2]).unwrap();
        two.contact.mode = ContactMode::Sliding;
        let s2 = DMatrix::from_row_slice(2, 2, &[1.0, 0.2, 0.2, 0.8]);
        let reference = general(&two, s2);
        assert_eq!(reference.status, Status::Ok);
        let h_s = reference.h.unwrap();
        let mut errors = Vec::new();
        for k in [1e-3, 1e-5, 1e-7] {
            let s3 = DMatrix::from_row_slice(3, 3, &[1.0, 0.2, 0.0, 0.2, 0.8, 0.0, 0.0, 0.0, k]);
            let r = general(&three, s3);
            assert_eq!(r.status, Status::Ok, "κo {kappa_o} k {k:e}");
            assert_eq!(r.internal_dof, 1);
            errors.push(rel3(&r.h.unwrap(), &h_s));
        }
        assert!(errors[2] < 1e-5, "κo {kappa_o}: {errors:?}");
        for w in errors.windows(2) {
            let ratio = w[0] / w[1];
            assert!(
                (50.0..200.0).contains(&ratio),
                "κo {kappa_o}: errors {errors:?}"
            );
        }
    }
}

#[test]
fn a_compressed_three_joint_rolling_finger_buckles() {
    // A nearly straight 3R finger pushing along its length on a flat object.
    let joints = vec![
        revolute(0.0, 0.0, 0.0, 0.15),
        revolute(0.03, 0.0, 0.0, -0.3),
        revolute(0.03, 0.0, 0.0, 0.15),
    ];
    let status_at = |push: f64| {
        let finger = touching(
            joints.clone(),
            Vec2::new(0.03, 0.0),
            ContactMode::Rolling,
            0.0,
            std::f64::consts::PI,
            push,
            0.0,
        );
        let s = DMatrix::from_row_slice(3, 3, &[0.5, 0.0, 0.0, 0.0, 0.5, 0.0, 0.0, 0.0, 0.5]);
        let r = general(&finger, s);
        assert_eq!(r.internal_dof, 1);
        assert!(r.h.is_some(), "H is still reported");
        (r.status, r.internal_stable)
    };
    assert_eq!(status_at(0.5), (Status::Ok, Some(true)));
    assert_eq!(status_at(200.0), (Status::FingerUnstable, Some(false)));
}
