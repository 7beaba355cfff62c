//! Analytic stiffness = exact-energy stiffness, on every shipped scenario and on random
//! grasps: 2–5 fingers, revolute/prismatic/mixed joints, both contact modes, curvatures of
//! both signs and zero, forces in equilibrium, with and without gravity.

mod common;

use common::random::{build, finger_draw, object_draw, well_posed};
use graspopt::analysis::{analyze_into, Analysis};
use graspopt::exact::{exact_stiffness, max_rel_diff};
use graspopt::geometry::{Mat2, Vec3};
use graspopt::model::{Grasp, Object};
use graspopt::point::PointEvaluator;
use graspopt::status::Status;
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

const TOL: f64 = 1e-6;

fn analytic_vs_exact(grasp: &Grasp) -> (Analysis, f64) {
    let mut a = Analysis::default();
    analyze_into(grasp, &Vec3::repeat(1.0), &mut a);
    let h = a.h.expect("H is defined");
    let s: Vec<Mat2> = a.fingers.iter().map(|f| f.joint_stiffness).collect();
    let (g, he) = exact_stiffness(grasp, &s).unwrap_or_else(|e| {
        let u: Vec<_> = a
            .fingers
            .iter()
            .map(|f| {
                (
                    f.stiffness.u_alpha_alpha,
                    f.stiffness.u_alpha,
                    f.stiffness.h.map(|h| h.amax()),
                )
            })
            .collect();
        panic!("the exact route converges: {e:?} (U_αα, U_α, max|H_i|: {u:?}) for {grasp:?}")
    });
    if (g - a.g).amax() > 1e-6 * (1.0 + a.g.amax()) || max_rel_diff(&h, &he) > TOL {
        for (i, (f, fo)) in grasp.fingers.iter().zip(&a.fingers).enumerate() {
            let one = Grasp {
                object: Object {
                    mass: 0.0,
                    ..grasp.object
                },
                fingers: vec![*f],
                joints_n: Vec::new(),
            };
            let (gi, hi) = exact_stiffness(&one, &s[i..=i]).unwrap();
            eprintln!("object {:?}", grasp.object);
            eprintln!(
                "finger {i}: {:?} κo={} rf={} G_a={:?} G_e={:?} dH={:e} uaa={:?}\n  {:?}",
                f.contact.mode,
                f.contact.kappa_o,
                f.tip_radius,
                fo.stiffness.g,
                gi,
                (fo.stiffness.h.unwrap() - hi).amax(),
                fo.stiffness.u_alpha_alpha,
                f
            );
        }
    }
    assert!(
        (g - a.g).amax() <= 1e-6 * (1.0 + a.g.amax()),
        "G analytic {:?} vs exact {:?}",
        a.g,
        g
    );
    let d = max_rel_diff(&h, &he);
    (a, d)
}

#[test]
fn shipped_scenarios_agree_with_the_exact_route() {
    let mut n = 0;
    for entry in std::fs::read_dir("scenarios").unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "toml") {
            continue;
        }
        let s = common::scenario(&std::fs::read_to_string(&path).unwrap());
        let mut ev = PointEvaluator::new(&s);
        ev.evaluate(0);
        if ev.analysis.h.is_none() || !ev.grasp.joints_n.is_empty() {
            // Fingers of n > 2 joints have their own exact route (tests/njoint_cli.rs).
            continue;
        }
        let mut grasp = ev.grasp.clone();
        for (f, fo) in grasp.fingers.iter_mut().zip(&ev.analysis.fingers) {
            f.force = fo.force;
        }
        let (_, d) = analytic_vs_exact(&grasp);
        assert!(d < TOL, "{}: max_rel_diff = {d:e}", path.display());
        n += 1;
    }
    assert!(n >= 6, "all shipped single-grasp scenarios were checked");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, max_global_rejects: 20000, rng_seed: RngSeed::Fixed(0x6_7261_7370), ..ProptestConfig::default() })]

    #[test]
    fn random_grasps_agree_with_the_exact_route(
        draws in prop::collection::vec(finger_draw(), 2..=5),
        (object, mass, com) in object_draw(),
    ) {
        let grasp = build(&draws, object, mass, com);
        prop_assume!(grasp.is_some());
        let grasp = grasp.unwrap();
        let mut a = Analysis::default();
        analyze_into(&grasp, &Vec3::repeat(1.0), &mut a);
        prop_assume!(well_posed(&grasp, &a));
        prop_assert!(!matches!(a.status, Status::NotInEquilibrium), "forces are in equilibrium: residual {}", a.residual);
        let (_, d) = analytic_vs_exact(&grasp);
        prop_assert!(d < TOL, "max_rel_diff = {d:e} for {grasp:?}");
    }
}
