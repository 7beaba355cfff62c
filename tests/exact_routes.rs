//! The n-joint exact route (src/exact_n.rs) on two-joint grasps, against the two-joint exact
//! route (src/exact.rs) it is to replace: on the paper's examples, on every shipped two-joint
//! scenario and on random grasps (2–5 fingers, revolute/prismatic/mixed joints, both modes,
//! curvatures of both signs and zero, with and without gravity), both routes agree with the
//! analytic H within the `--verify` tolerance, and with each other. The worst figures are
//! printed (`cargo test --test exact_routes -- --nocapture`).

mod common;

use common::random::{build, finger_draw, object_draw, well_posed};
use graspopt::analysis::{analyze_into, Analysis};
use graspopt::exact::{exact_stiffness, max_rel_diff};
use graspopt::exact_n::exact_grasp_model;
use graspopt::geometry::{Mat2, Vec3};
use graspopt::model::Grasp;
use graspopt::point::PointEvaluator;
use proptest::test_runner::{Config, RngAlgorithm, TestCaseError, TestRng, TestRunner};
use std::cell::RefCell;

/// The tolerance of the exact routes against the analytic H (as tests/exact.rs).
const TOL: f64 = 1e-6;

/// `max_rel_diff` of the analytic H against the old and the new exact route, and of the two
/// exact routes against each other (relative to the analytic H), for a grasp whose forces
/// are set.
fn both_routes(grasp: &Grasp) -> Result<[f64; 3], String> {
    let mut a = Analysis::default();
    analyze_into(grasp, &Vec3::repeat(1.0), &mut a);
    let h = a.h.ok_or("no H")?;
    let s: Vec<Mat2> = a.fingers.iter().map(|f| f.joint_stiffness).collect();
    let (g_old, h_old) = exact_stiffness(grasp, &s).map_err(|e| format!("old route: {e}"))?;
    let (g_new, h_new) = exact_grasp_model(grasp, &s).map_err(|e| format!("new route: {e}"))?;
    let g_scale = 1.0 + a.g.amax();
    for (what, g) in [("old", g_old), ("new", g_new)] {
        if (g - a.g).amax() > 1e-6 * g_scale {
            return Err(format!("{what} route: G {g:?} vs analytic {:?}", a.g));
        }
    }
    let between = (h_old - h_new).amax() / h.amax().max(1e-300);
    Ok([max_rel_diff(&h, &h_old), max_rel_diff(&h, &h_new), between])
}

fn worst(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0].max(b[0]), a[1].max(b[1]), a[2].max(b[2])]
}

#[test]
fn both_exact_routes_agree_on_the_shipped_two_joint_scenarios() {
    let mut files: Vec<_> = std::fs::read_dir("scenarios")
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    let (mut n, mut paper, mut all) = (0, [0.0; 3], [0.0; 3]);
    for path in &files {
        let s = common::scenario(&std::fs::read_to_string(path).unwrap());
        let mut ev = PointEvaluator::new(&s);
        ev.evaluate(0);
        if ev.analysis.h.is_none() || !ev.grasp.joints_n.is_empty() {
            continue;
        }
        let mut grasp = ev.grasp.clone();
        for (f, fo) in grasp.fingers.iter_mut().zip(&ev.analysis.fingers) {
            f.force = fo.force;
        }
        let d = both_routes(&grasp).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let name = path.file_name().unwrap().to_string_lossy();
        println!(
            "{name}: old {:.2e}, new {:.2e}, between {:.2e}",
            d[0], d[1], d[2]
        );
        assert!(d[0] <= TOL && d[1] <= TOL, "{name}: {d:?}");
        if name.starts_with("paper_ex") {
            paper = worst(paper, d);
        }
        all = worst(all, d);
        n += 1;
    }
    println!(
        "paper examples: worst old {:.2e}, new {:.2e}, between {:.2e}; all {n} scenarios: \
         worst old {:.2e}, new {:.2e}, between {:.2e}",
        paper[0], paper[1], paper[2], all[0], all[1], all[2]
    );
    assert!(n >= 6 && paper[1] > 0.0);
}

#[test]
fn both_exact_routes_agree_on_random_two_joint_grasps() {
    let config = Config {
        cases: 256,
        max_global_rejects: 20_000,
        ..Config::default()
    };
    let rng = TestRng::from_seed(RngAlgorithm::ChaCha, &[0x65; 32]);
    let mut runner = TestRunner::new_with_rng(config, rng);
    let seen = RefCell::new((0usize, [0.0f64; 3]));
    let strategy = (
        proptest::collection::vec(finger_draw(), 2..=5),
        object_draw(),
    );
    runner
        .run(&strategy, |(draws, (object, mass, com))| {
            let grasp = build(&draws, object, mass, com)
                .ok_or_else(|| TestCaseError::reject("not buildable"))?;
            let mut a = Analysis::default();
            analyze_into(&grasp, &Vec3::repeat(1.0), &mut a);
            if !well_posed(&grasp, &a) {
                return Err(TestCaseError::reject("not well posed"));
            }
            let d = both_routes(&grasp).map_err(TestCaseError::fail)?;
            if d[0] > TOL || d[1] > TOL {
                return Err(TestCaseError::fail(format!("{d:?} for {grasp:?}")));
            }
            let mut s = seen.borrow_mut();
            s.0 += 1;
            s.1 = worst(s.1, d);
            Ok(())
        })
        .unwrap();
    let (n, w) = seen.into_inner();
    println!(
        "{n} random grasps: worst old {:.2e}, new {:.2e}, between {:.2e}",
        w[0], w[1], w[2]
    );
    assert!(n >= 200);
}
