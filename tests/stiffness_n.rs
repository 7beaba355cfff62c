//! The general n-joint route (src/stiffness_n.rs) against the two-joint closed forms of
//! src/stiffness.rs, and its limits, invariances and internal stability.

mod common;

use common::random::{build, finger_draw, object_draw};
use graspopt::analysis::Analysis;
use graspopt::chain_n::ChainN;
use graspopt::geometry::{Mat3, Pose};
use graspopt::model::Grasp;
use graspopt::point::PointEvaluator;
use graspopt::scenario::Scenario;
use graspopt::status::Status;
use graspopt::stiffness_n::{finger_stiffness_n, FingerInput, FingerStiffnessN};
use nalgebra::DMatrix;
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
    for (i, (finger, fo)) in grasp.fingers.iter().zip(&analysis.fingers).enumerate() {
        let (chain, q0) = ChainN::from_chain(&finger.chain);
        let s = DMatrix::from_fn(2, 2, |r, c| fo.joint_stiffness[(r, c)]);
        let input = FingerInput::from_model(finger, &object, &chain, &q0, &s)
            .expect("placed")
            .expect("valid input");
        let general: FingerStiffnessN = finger_stiffness_n(&input);
        let closed = &fo.stiffness;
        let ctx = format!("{what}, finger {i}");
        assert_eq!(general.status, closed.status, "{ctx}: status");
        for k in 0..2 {
            assert!(
                (general.tau[k] - closed.tau[k]).abs() <= 1e-12 * closed.tau.amax().max(1e-300),
                "{ctx}: tau {:?} vs {:?}",
                general.tau,
                closed.tau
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
            if ev.analysis.fingers.len() != ev.grasp.fingers.len() {
                continue; // a point without per-finger results (infeasible forces)
            }
            let grasp = ev.grasp.clone();
            total += compare(
                &grasp,
                &ev.analysis,
                &format!("{} point {index}", path.display()),
            );
        }
    }
    assert!(total > 100, "{total}");
}
