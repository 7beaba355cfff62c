//! Analytic stiffness = exact-energy stiffness (src/exact.rs, one route for any number of
//! joints): on every shipped scenario, on random two-joint grasps (2–5 fingers,
//! revolute/prismatic/mixed joints, both contact modes, curvatures of both signs and zero,
//! forces in equilibrium, with and without gravity), on random fingers of 3–5 joints and on a
//! grasp of two such fingers with gravity.

mod common;
mod njoint_common;

use common::random::{build, finger_draw, object_draw, well_posed};
use graspopt::analysis::{analyze_into, Analysis};
use graspopt::exact::{exact_stiffness, max_rel_diff};
use graspopt::math::geometry::{Mat3, Vec2, Vec3};
use graspopt::mechanics::chain::condition_ratio;
use graspopt::mechanics::contact::ContactMode;
use graspopt::model::status::Status;
use graspopt::model::{Grasp, Object};
use graspopt::run::point::PointEvaluator;
use graspopt::stiffness::gravity;
use nalgebra::DMatrix;
use njoint_common::{random_finger, RandomFinger};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use proptest::test_runner::{Config, RngAlgorithm, TestCaseError, TestRng, TestRunner};
use std::cell::RefCell;

/// How far the analytic H may be from the exact one, over its largest entry, and G from the
/// exact G (over 1 + its largest entry). The exact route on displacements (`src/exact.rs`) agrees
/// to 3.1e-11 at worst on the ~900 random grasps and shipped scenarios of these tests and of
/// `njoint_*.rs`, `plan_exact.rs` and `locators.rs` (most to 1e-12), with fingertips of 1 m
/// to 10 km on links of 3 cm and on a grasp scaled up 1000×; on placed points it agreed to
/// 1.5e-7 on the random grasps, not at all on most of the others, and this was 1e-6.
const TOL: f64 = 1e-9;

const BASE_SLIDING: &str = include_str!("../scenarios/paper_ex1_sliding.toml");

/// The joint stiffness each finger of an analysis used, as the exact route takes it.
fn joint_stiffness(a: &Analysis) -> Vec<DMatrix<f64>> {
    a.fingers()
        .iter()
        .map(|f| f.joint_stiffness.clone())
        .collect()
}

/// The grasp of an evaluated point with the forces its analysis assigned.
fn with_assigned_forces(ev: &PointEvaluator) -> Grasp {
    let mut grasp = ev.grasp().clone();
    for (f, fo) in grasp.fingers.iter_mut().zip(ev.analysis().fingers()) {
        f.force = fo.force;
    }
    grasp
}

fn analytic_vs_exact(grasp: &Grasp) -> (Analysis, f64) {
    let mut a = Analysis::default();
    analyze_into(grasp, &Vec3::repeat(1.0), &mut a);
    let h = a.h.expect("H is defined");
    let s = joint_stiffness(&a);
    let (g, he) = exact_stiffness(grasp, &s).unwrap_or_else(|e| {
        let u: Vec<_> = a
            .fingers()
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
    if (g - a.g).amax() > TOL * (1.0 + a.g.amax()) || max_rel_diff(&h, &he) > TOL {
        for (i, (f, fo)) in grasp.fingers.iter().zip(a.fingers()).enumerate() {
            let one = Grasp {
                object: Object {
                    mass: 0.0,
                    ..grasp.object
                },
                fingers: vec![f.clone()],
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
        (g - a.g).amax() <= TOL * (1.0 + a.g.amax()),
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
        if ev.analysis().h.is_none() {
            continue;
        }
        let (_, d) = analytic_vs_exact(&with_assigned_forces(&ev));
        assert!(d < TOL, "{}: max_rel_diff = {d:e}", path.display());
        n += 1;
    }
    assert!(n >= 10, "all shipped single-grasp scenarios were checked");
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

fn rel3(a: &Mat3, b: &Mat3) -> f64 {
    (a - b).amax() / a.amax().max(1e-300)
}

/// The general route's H and G of a random finger where the comparison means something:
/// H defined and internally stable, the Jacobian the checks use and the internal motion far
/// from singular.
fn well_conditioned(rf: &RandomFinger) -> Result<(Mat3, Vec3), TestCaseError> {
    let a = rf.general();
    let (Some(h), Some(true)) = (a.h, a.internal_stable) else {
        return Err(TestCaseError::reject("no H or internally unstable"));
    };
    if condition_ratio(&rf.kin.jacobian(rf.constrained_point())) < 0.05 {
        return Err(TestCaseError::reject("near-singular Jacobian"));
    }
    if a.reduced_min
        .is_some_and(|m| m < 5e-2 * rf.stiffness.amax().min(1.0))
    {
        return Err(TestCaseError::reject("nearly neutral internal motion"));
    }
    Ok((h, a.g))
}

#[test]
fn analytic_equals_exact_on_random_three_to_five_joint_fingers() {
    let config = Config {
        cases: 120,
        max_global_rejects: 100_000,
        ..Config::default()
    };
    let rng = TestRng::from_seed(RngAlgorithm::ChaCha, &[0x6e; 32]);
    let mut runner = TestRunner::new_with_rng(config, rng);
    // Coverage: [mixed R/P, sliding, rolling, κo < 0, κo = 0, κo > 0, n = 3, 4, 5].
    let seen = RefCell::new([0usize; 9]);
    let worst = RefCell::new(0.0f64);
    runner
        .run(&random_finger(3..=5), |rf| {
            let (h, g_a) = well_conditioned(&rf)?;
            let (g, he) = exact_stiffness(&rf.grasp(), std::slice::from_ref(&rf.stiffness))
                .map_err(|e| TestCaseError::fail(format!("{e}")))?;
            let d = rel3(&h, &he);
            let gd = (g - g_a).amax() / g_a.amax().max(1e-300);
            if d > TOL || gd > TOL {
                return Err(TestCaseError::fail(format!(
                    "rel {d:e}, G rel {gd:e}\nanalytic {h}\nexact {he}\n{rf:?}"
                )));
            }
            let mut s = seen.borrow_mut();
            let kappa_o = rf.finger.contact.kappa_o;
            s[0] += usize::from(rf.is_mixed());
            s[1] += usize::from(rf.mode() == ContactMode::Sliding);
            s[2] += usize::from(rf.mode() == ContactMode::Rolling);
            s[3] += usize::from(kappa_o < 0.0);
            s[4] += usize::from(kappa_o == 0.0);
            s[5] += usize::from(kappa_o > 0.0);
            s[3 + rf.finger.chain().unwrap().len()] += 1;
            let mut w = worst.borrow_mut();
            *w = w.max(d);
            Ok(())
        })
        .unwrap();
    let seen = seen.into_inner();
    println!("coverage {seen:?}, worst rel {:e}", worst.into_inner());
    assert!(seen.iter().all(|&c| c >= 5), "coverage {seen:?}");
}

#[test]
fn a_grasp_of_longer_fingers_with_gravity_agrees_with_the_exact_route() {
    let config = Config {
        cases: 12,
        max_global_rejects: 100_000,
        ..Config::default()
    };
    let rng = TestRng::from_seed(RngAlgorithm::ChaCha, &[0x67; 32]);
    let mut runner = TestRunner::new_with_rng(config, rng);
    let strategy = (
        random_finger(3..=4),
        random_finger(2..=5),
        (0.05..0.5f64, -0.01..0.01f64, -0.01..0.01f64),
    );
    runner
        .run(&strategy, |(a, b, (mass, cx, cy))| {
            // Both fingers on one object: b's contact is re-expressed on a's object.
            let b = b.in_frame(&b.object.inverse().compose(&a.object));
            let mut h = Mat3::zeros();
            let mut g = Vec3::zeros();
            for rf in [&a, &b] {
                let (hi, gi) = well_conditioned(rf)?;
                h += hi;
                g += gi;
            }
            let weight = Vec2::new(0.0, -9.81) * mass;
            let com = Vec2::new(cx, cy);
            let (gg, hg) = gravity(&a.object, a.object.apply(com), weight);
            h += hg;
            g += gg;
            let mut grasp = a.grasp();
            grasp.fingers.push(b.finger.clone());
            grasp.object.mass = mass;
            grasp.object.com = com;
            let (ge, he) = exact_stiffness(&grasp, &[a.stiffness.clone(), b.stiffness.clone()])
                .map_err(|e| TestCaseError::fail(format!("{e}")))?;
            let d = rel3(&h, &he);
            let gd = (g - ge).amax() / g.amax().max(1e-300);
            if d > TOL || gd > TOL {
                return Err(TestCaseError::fail(format!(
                    "rel {d:e}, G rel {gd:e}\n{h}\n{he}"
                )));
            }
            Ok(())
        })
        .unwrap();
}

/// Example 1 (both fingers) with the contact curvature `kappa` and `mode`.
fn example_one(kappa: &str, mode: &str) -> String {
    let text = std::fs::read_to_string("scenarios/paper_ex1_rolling.toml").unwrap();
    let text = text.replace("curvature = 100", &format!("curvature = {kappa}"));
    text.replace("mode = \"rolling\"", &format!("mode = \"{mode}\""))
}

#[test]
fn nearly_conforming_and_sharp_contacts_agree_with_the_exact_route() {
    // A concave object of nearly the tip's radius (κo + κf = 0.01 1/m: the contact rolls, or
    // the tip centre turns, a long way for a micrometre of motion) and a 1 µm edge (κo = 1e6,
    // which neither rolls far nor bends the sliding tip's path): the steps of the exact route
    // follow the length on which the contact bends, not 1/κo (false alarms of 5e-2 and 7e-2,
    // and a sliding solve that did not converge, before).
    let mut checked = 0;
    for (kappa, mode) in [
        ("-199.99", "rolling"),
        ("-199.99", "sliding"),
        ("1e6", "rolling"),
        ("1e6", "sliding"),
    ] {
        let text = example_one(kappa, mode);
        assert_eq!(text.matches(&format!("curvature = {kappa}")).count(), 2);
        let s = common::scenario(&text);
        let mut ev = PointEvaluator::new(&s);
        ev.evaluate(0);
        let grasp = ev.grasp().clone();
        let (_, d) = analytic_vs_exact(&grasp);
        assert!(d < TOL, "κo = {kappa}, {mode}: max_rel_diff = {d:e}");
        checked += 1;
    }
    assert_eq!(checked, 4);
}

/// Two sliding 2R fingers squeezing along x, finger `f1` nearly straight along the squeeze.
fn nearly_straight(f1_q2: &str, f2_angles: &str, f2_mode: &str) -> String {
    format!(
        r#"name = "nearly_straight"

[[finger]]
name = "f1"
links = [0.06905654065761127, 0.031703633770245356]
angles = [3.1137044568930126, {f1_q2}]
tip_radius = 0.011605850209232948
stiffness = [48.82053185616663, 3.4014484125935067]
force = [0.09406614722621137, 0]
[finger.contact]
point = [0.01129725, 0]
normal = 0
curvature = 163.43116871706212
mode = "sliding"

[[finger]]
name = "f2"
links = [0.07413888848537059, 0.07455319937289212]
angles = {f2_angles}
tip_radius = 0.018792371149189732
stiffness = [4.049692408283495, 3.597152487638843]
force = [-0.09406614722621137, 0]
[finger.contact]
point = [-0.01129725, 0]
normal = "pi"
curvature = 82.15884997877836
mode = "{f2_mode}"
"#
    )
}

#[test]
fn nearly_straight_fingers_agree_with_the_exact_route() {
    // A finger nearly straight along its force is stiff along it (here ~1.4e7 N/m, ∝ 1/sin²q2)
    // and follows the contact by large joint motions: its contact equations bend on
    // σ_min²/L (4 µm at q2 = 0.03 rad) and leave its reach a little further (0.85 µm at
    // q2 = −0.0068). The exact route's steps of 2e-2 of the tip radius, its undamped Newton
    // steps and its noisy deep Ridders levels gave max_rel_diff 0.38 on the first grasp and no
    // convergence on the second, before.
    let cases = [
        (
            nearly_straight(
                "0.02974776432778297",
                "[-2.7986804360098847, -1.091696292956992]",
                "sliding",
            ),
            Some(0),
        ),
        (
            nearly_straight(
                "0.02974776432778297",
                "[-2.513272419524631, -0.006787939508538012]",
                "sliding",
            ),
            None,
        ),
        (
            nearly_straight(
                "0.02974776432778297",
                "[-2.513272419524631, -0.006787939508538012]",
                "rolling",
            ),
            None,
        ),
    ];
    for (k, (text, golden)) in cases.iter().enumerate() {
        let s = common::scenario(text);
        let mut ev = PointEvaluator::new(&s);
        let status = ev.evaluate(0).status;
        assert_eq!(status, Status::Ok, "case {k}");
        let grasp = ev.grasp().clone();
        let (a, d) = analytic_vs_exact(&grasp);
        assert!(d < TOL, "case {k}: max_rel_diff = {d:e}");
        if let Some(f) = golden {
            // The finger's H_xx by an independent route: the same energy (a tip circle on the
            // object's osculating circle, 2R inverse kinematics, the contact angle minimised)
            // in 60-digit arithmetic (mpmath), second differences at 1e-10…1e-12 m:
            // 13800235.924922 N/m.
            let h = a.fingers()[*f].stiffness.h.expect("H of the finger");
            let independent = 13_800_235.924_922;
            assert!(
                (h[(0, 0)] - independent).abs() < 1e-8 * independent,
                "H_xx = {}",
                h[(0, 0)]
            );
        }
    }
}

/// A nearly straight sliding finger (q2 = 0.0024 rad, its contact equations bending on 17 nm)
/// beside a stiff rolling one: the exact route resolves H and agrees with the analytic one.
/// (On placed points its differences at steps above the bend agreed with each other on an
/// H_xx 1.2e5 N/m too large, estimated to 0.2 N/m: `analyze --verify` said 1.37e-1 where the
/// analytic H is right; then, with the steps below the bend compared, that it resolved H only
/// to 3.5e-2. On displacements it agrees to 2e-13.)
#[test]
fn a_finger_near_straight_beside_a_stiff_one_agrees_with_the_exact_route() {
    let text = r#"name = "nearly_straight_slider"

[[finger]]
name = "f1"
links = [0.029019004394400416, 0.03242366543079867]
angles = [2.3174373741728527, 0.12291270563659988]
tip_radius = 0.0055364261680837445
stiffness = [0.4101057281062734, 17.945038851431878]
force = [5.512201118839349, 0]
[finger.contact]
point = [0.04736928685467719, 0]
normal = 0
curvature = -133.7925227393429
mode = "rolling"

[[finger]]
name = "f2"
links = [0.05278536332877308, 0.026380541476379096]
angles = [-2.6763927932335894, 0.0024281387054860713]
tip_radius = 0.019454503812221184
stiffness = [56.57276246249226, 91.82661478848577]
force = [-5.512201118839349, 0]
[finger.contact]
point = [-0.04736928685467719, 0]
normal = "pi"
curvature = 159.39203053354538
mode = "sliding"
"#;
    let s = common::scenario(text);
    let mut ev = PointEvaluator::new(&s);
    assert_eq!(ev.evaluate(0).status, Status::Ok);
    let (a, d) = analytic_vs_exact(ev.grasp());
    let h = a.h.expect("H");
    // An independent route: each finger's energy under a translation of the object (a tip
    // circle on the object's osculating circle by 2R inverse kinematics, the contact angle
    // minimised for the slider, the rolling constraint solved for the other) in 60-digit
    // arithmetic (mpmath), second differences at 1e-10…1e-12 m: H_xx = 829734.60732 +
    // 41294.53822 N/m, H_yy = 589538.06507 N/m.
    for (got, want) in [(h[(0, 0)], 871_029.145_539), (h[(1, 1)], 589_538.065_074)] {
        assert!((got - want).abs() < 1e-9 * want, "{got} against {want}");
    }
    assert!(d < TOL, "the exact route says {d:e} for an H that is right");
}

/// A sliding finger 1.08e-4 rad from straight (its contact equations bending on 49 pm; no
/// step above 1e-10 m keeps it in reach) beside an ordinary one. Its H_xx settled at 2486.4267
/// (error 1.6e-5) and then, twelve levels below, two noisy differences agreed by chance on
/// 2486.4081: `--verify` said 7.5e-6 where the analytic H equals an independent 70-digit
/// evaluation (mpmath; `H_xx = 2486.426663768216`, `H_yy = −1057.538235716637`,
/// `H_ζζ = −0.05829998237420463`) to 1e-15. The tableau now stops at its first rise. (So near
/// a singularity the exact route resolves H to ~1e-8, not to `TOL`.)
#[test]
fn a_finger_a_tenth_of_a_milliradian_from_straight_is_not_misjudged() {
    let text = r#"name = "near_straight"
[[finger]]
name = "f1"
links = [0.04260107150178239, 0.04717353279871299]
angles = [0.7852924951628424, 0.00010785675382729901]
tip_radius = 0.0043158444799303725
stiffness = [5.05825537120033, 9.832239949363661]
force = [4.411377908433748, 0]
[finger.contact]
point = [0.01766569121906623, 0]
normal = 0
curvature = -59.793563684593664
mode = "sliding"
[[finger]]
name = "f2"
links = [0.047785525491988556, 0.04826510273327618]
angles = [-1.7973134861716624, -1.3342842380069448]
tip_radius = 0.003431973199472304
stiffness = [6.316845169890903, 2.1519380220074815]
force = [-4.411377908433748, 0]
[finger.contact]
point = [-0.01766569121906623, 0]
normal = "pi"
curvature = 254.23870955814047
mode = "sliding"
"#;
    let s = common::scenario(text);
    let mut ev = PointEvaluator::new(&s);
    assert_eq!(ev.evaluate(0).status, Status::Ok);
    let h = ev.analysis().h.expect("H");
    for (got, want) in [
        (h[(0, 0)], 2486.426663768216),
        (h[(1, 1)], -1057.538235716637),
        (h[(2, 2)], -0.05829998237420463),
    ] {
        assert!((got - want).abs() <= 1e-12 * 2486.4, "{got} against {want}");
    }
    let (_, d) = analytic_vs_exact(ev.grasp());
    assert!(
        d < 1e-7,
        "the exact route says {d:e} for an H that is right"
    );
}

/// Two nearly straight fingers with tips of 100 m: steps of 2 m in ε made Newton's method
/// follow a far branch of the contact equations, whose smooth energy gave an H_ζζ of 6.2e5
/// where the analytic one is 0.09, estimated to 5e-8 (`--verify` said 1.2e2). The exact route
/// may not resolve such a grasp, but it must not give a figure that is its own error.
#[test]
fn a_far_branch_of_the_contact_equations_is_not_taken() {
    let text = std::fs::read_to_string("tests/data/exact/far_branch_big_tips.toml").unwrap();
    let s = common::scenario(&text);
    let mut ev = PointEvaluator::new(&s);
    assert_eq!(ev.evaluate(0).status, Status::Ok);
    let h = ev.analysis().h.expect("H");
    match exact_stiffness(&with_assigned_forces(&ev), &joint_stiffness(ev.analysis())) {
        Ok((_, he)) => {
            let d = max_rel_diff(&h, &he);
            assert!(d < 1e-6, "the exact route says {d:e}");
        }
        Err(e) => assert!(
            matches!(
                e,
                graspopt::exact::ExactError::NoConvergence { .. }
                    | graspopt::exact::ExactError::Unresolved { .. }
            ),
            "{e}"
        ),
    }
}

/// Fingertips of 1 m to 10 km on Example 1's links of 3 cm. On placed points (up to 10 km
/// from the object) the exact route did not converge for the tips of 100 m and more, or said
/// it resolved H only to 5e-6, and agreed to 4e-8 at 1 m. (A sliding tip of 10 km is still
/// beyond it: its differences do not settle to `RESOLUTION`.)
#[test]
fn fingertips_far_larger_than_the_links_agree_with_the_exact_route() {
    let mut checked = 0;
    for (mode, tips) in [
        ("rolling", &["1", "100", "1e4"][..]),
        ("sliding", &["1", "100"]),
    ] {
        for tip in tips {
            for kappa in ["100", "0"] {
                let text = example_one(kappa, mode)
                    .replace("tip_radius = 0.005", &format!("tip_radius = {tip}"));
                assert_eq!(text.matches(&format!("tip_radius = {tip}")).count(), 2);
                let s = common::scenario(&text);
                let mut ev = PointEvaluator::new(&s);
                ev.evaluate(0);
                let (_, d) = analytic_vs_exact(ev.grasp());
                assert!(
                    d < TOL,
                    "{mode}, tip {tip} m, κo = {kappa}: max_rel_diff = {d:e}"
                );
                checked += 1;
            }
        }
    }
    assert_eq!(checked, 10);
}

/// Two three-finger grasps with mixed and prismatic joints where no finger is near a
/// singularity: one with tips of 1 m on a concave object, one of 3 cm links scaled up 1000×
/// (lengths × 1e3, forces / 1e3, prismatic stiffness / 1e6, mass / 1e3). On placed points
/// neither converged (the same grasp at its own size did).
#[test]
fn large_tips_and_a_scaled_up_grasp_agree_with_the_exact_route() {
    for name in ["large_tips_concave.toml", "scaled_up_1e3.toml"] {
        let text = std::fs::read_to_string(format!("tests/data/exact/{name}")).unwrap();
        let s = common::scenario(&text);
        let mut ev = PointEvaluator::new(&s);
        assert_eq!(ev.evaluate(0).status, Status::Ok, "{name}");
        let (_, d) = analytic_vs_exact(&with_assigned_forces(&ev));
        assert!(d < TOL, "{name}: max_rel_diff = {d:e}");
    }
}

#[test]
fn a_finger_beyond_the_exact_routes_joints_is_said_not_checked() {
    // Example 1 with finger 1 split into n equal links: up to `MAX_EXACT_JOINTS` the exact
    // route checks it; beyond, `--verify` says why it does not (it took minutes at n = 40).
    use graspopt::exact::MAX_EXACT_JOINTS;
    let split = |n: usize| {
        let text = std::fs::read_to_string("scenarios/paper_ex1_rolling.toml").unwrap();
        let links = vec![format!("{}", 0.06 / n as f64); n].join(", ");
        let mut angles = vec!["\"pi/4\"".to_owned()];
        angles.extend((1..n).map(|_| format!("\"pi/2/{}\"", n - 1)));
        let ones = vec!["1"; n].join(", ");
        let text = text.replacen(
            "links = [0.03, 0.03]\nangles = [\"pi/4\", \"pi/2\"]",
            &format!("links = [{links}]\nangles = [{}]", angles.join(", ")),
            1,
        );
        text.replacen("stiffness = [1, 1]", &format!("stiffness = [{ones}]"), 1)
    };
    let grasp_of = |n: usize| {
        let s = common::scenario(&split(n));
        assert_eq!(s.fingers[0].joint_count(), n);
        let mut ev = PointEvaluator::new(&s);
        ev.evaluate(0);
        (ev.grasp().clone(), ev.analysis().clone())
    };
    let (grasp, a) = grasp_of(MAX_EXACT_JOINTS + 1);
    let e = exact_stiffness(&grasp, &joint_stiffness(&a))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("17 joints") && e.contains("at most 16 joints"),
        "{e}"
    );
    let (grasp, _) = grasp_of(6);
    let (_, d) = analytic_vs_exact(&grasp);
    assert!(d < TOL, "six joints: {d:e}");
}

#[test]
fn a_massless_far_centre_of_gravity_and_a_tiny_tip_offset_do_not_shrink_the_steps() {
    // A massless object with `com = [1e6, 0]` (its com does not enter the energy) and a
    // prismatic finger whose tip is offset by 5e-15 m (which bends nothing): their lengths
    // once set the steps of the exact route, and rounding gave max_rel_diff 27 and 2.7e-2.
    for name in ["verify_far_com_massless", "verify_tiny_tip_offset"] {
        let text = std::fs::read_to_string(format!("tests/data/fuzz/{name}.toml")).unwrap();
        let s = common::scenario(&text);
        let mut ev = PointEvaluator::new(&s);
        ev.evaluate(0);
        let (_, d) = analytic_vs_exact(ev.grasp());
        assert!(d < TOL, "{name}: max_rel_diff = {d:e}");
    }
}

/// Example 1 with sliding contacts, forces ±3 N, finger f1 at q = (π/4, `q2`): as q2 → 0 the
/// finger straightens (σ_min/σ_max of J_kf ≈ q2/2), `U_εε`, `U_εα` and `U_αα` grow like 1/q2²
/// while H stays finite.
fn straightening_slider(q2: f64) -> String {
    format!(
        r#"
name = "straightening_slider"
[[finger]]
name = "f1"
links = [0.03, 0.03]
angles = ["pi/4", {q2:e}]
tip_radius = 0.005
stiffness = [1, 1]
force = [3, 0]
[finger.contact]
point = [0.02, 0]
normal = 0
curvature = 100
mode = "sliding"
[[finger]]
name = "f2"
links = [0.03, 0.03]
angles = ["3*pi/4", "-pi/2"]
tip_radius = 0.005
stiffness = [1, 1]
force = [-3, 0]
[finger.contact]
point = [-0.02, 0]
normal = "pi"
curvature = 100
mode = "sliding"
"#
    )
}

#[test]
fn a_nearly_straight_sliding_finger_keeps_its_stiffness_and_its_equilibrium() {
    // H of the grasp by an independent 90-digit evaluation (mpmath: each finger's energy with
    // its contact constraint solved and the contact location minimised, differentiated at
    // steps of 1e-34), at q2 = 1e-3 and 1e-8. The exact route of this crate agrees to 3.7e-10
    // at 1e-3 (it resolved H only to 2.7e-2 on placed points) and cannot resolve 1e-8. Eq. (32) as written subtracted numbers of
    // 1/q2² and gave H_xx = 691 N/m at 1e-7 and −3693 at 1e-8 (status ok), and the rounding of
    // J_kf⁻ᵀ J_Lfᵀ f a residual of 5e-7 N at 1e-9 (`not_in_equilibrium`).
    let reference: [(f64, [[f64; 3]; 3]); 2] = [
        (
            1e-3,
            [
                [721.1276182733285, -248.350750135267, -1.5117150697892385],
                [-248.350750135267, -415.51725540525746, 0.1551722735336318],
                [
                    -1.5117150697892385,
                    0.1551722735336318,
                    -0.10155172554052574,
                ],
            ],
        ),
        (
            1e-8,
            [
                [721.3186941452614, -248.58961918810115, -1.51410376031758],
                [-248.58961918810115, -415.5172413793103, 0.15517241379310312],
                [-1.51410376031758, 0.15517241379310312, -0.10155172413793104],
            ],
        ),
    ];
    matches_reference(&straightening_slider, &reference);
    // Down to q2 = 5.5e-12 (σ_min/σ_max ≈ 3e-12, above the 1e-12 of `singular`), H follows its
    // limit linearly (H(q2) − H(1e-8) ≈ (q2 − 1e-8)·dH/dq2, dH_xx/dq2 ≈ −191 N/m/rad) and
    // the residual stays at rounding.
    let at_1e8 = common::analyze(&straightening_slider(1e-8)).h.unwrap();
    for q2 in [1e-9, 1e-10, 1e-11, 5.5e-12] {
        let a = common::analyze(&straightening_slider(q2));
        assert_eq!(a.status, Status::Ok, "q2 = {q2}");
        let h = a.h.expect("H");
        assert!(
            max_rel_diff(&at_1e8, &h) <= 1e-8,
            "q2 = {q2}: H = {h} against {at_1e8} at 1e-8"
        );
        assert!(a.residual <= 1e-14, "q2 = {q2}: residual {}", a.residual);
    }
}

#[test]
fn a_nearly_straight_three_joint_sliding_finger_keeps_its_equilibrium() {
    // The 3R finger at q = (π/4, s, −s) in place of Example 1's f1 (links 0.03, 0.02, 0.02):
    // its 2×3 Jacobian J_kf loses rank as s → 0. Its multiplier λ came from the least squares
    // of J_kfᵀ λ = τ, which amplified the rounding of τ: a residual of 3e-8 N at s = 1e-4
    // (`not_in_equilibrium`) and 0.12 N at 1e-7. The reference H: the independent 90-digit
    // evaluation of the test above, for this grasp.
    let text = |s: f64| {
        common::edit(
            &common::edit(
                &straightening_slider(0.0),
                "links = [0.03, 0.03]\nangles = [\"pi/4\", 0e0]\ntip_radius = 0.005\nstiffness = [1, 1]",
                &format!(
                    "links = [0.03, 0.02, 0.02]\nangles = [\"pi/4\", {s:e}, {:e}]\ntip_radius = 0.005\nstiffness = [1, 1, 1]",
                    -s
                ),
            ),
            "name = \"straightening_slider\"",
            "name = \"straightening_3r\"",
        )
    };
    let reference: [(f64, [[f64; 3]; 3]); 2] = [
        (
            1e-3,
            [
                [557.9047837759362, -248.4623896107046, -1.5128314645436147],
                [-248.4623896107046, -415.5172491433538, 0.15517233615266846],
                [
                    -1.5128314645436147,
                    0.15517233615266846,
                    -0.10155172491433538,
                ],
            ],
        ),
        (
            1e-6,
            [
                [557.8972463094435, -248.589494306187, -1.5141025114984386],
                [-248.589494306187, -415.5172413793181, 0.15517241379302543],
                [
                    -1.5141025114984386,
                    0.15517241379302543,
                    -0.10155172413793181,
                ],
            ],
        ),
    ];
    matches_reference(&text, &reference);
    for s in [1e-7, 1e-9] {
        let a = common::analyze(&text(s));
        assert_eq!(a.status, Status::Ok, "s = {s}");
        assert!(a.residual <= 1e-14, "s = {s}: residual {}", a.residual);
    }
}

#[test]
fn a_sliding_grasp_with_a_huge_fingertip_keeps_its_equilibrium() {
    // Example 1 sliding on a flat object with fingertips of radius 1000 m (a flat pad), its
    // forces ±[3, 0] exactly: their tip centres lie 1000 m behind the contacts, and the
    // normal of angle π is (−1, 1.2e-16) in floating point, so the force's torque about the tip
    // centre, r_f |f| 1.2e-16 = 3.7e-13 N·m, came back in G_ζ through a lever of r_f again:
    // G_ζ = 8.7e-9 (`not_in_equilibrium`; 1.2e-8 with 3R fingers), where the energy with the
    // contact locations relaxed has 9.3e-15. The reference G: an independent 70-digit
    // evaluation (mpmath) of that energy for the float64 inputs, differentiated numerically.
    let two_joint = BASE_SLIDING
        .replace("tip_radius = 0.005", "tip_radius = 1000")
        .replace("curvature = 100", "curvature = 0");
    let three_joint = two_joint
        .replace(
            "links = [0.03, 0.03]\nangles = [\"pi/4\", \"pi/2\"]",
            "links = [0.03, 0.03, 0.02]\nangles = [\"pi/4\", \"pi/4\", \"pi/4\"]",
        )
        .replace(
            "links = [0.03, 0.03]\nangles = [\"3*pi/4\", \"-pi/2\"]",
            "links = [0.03, 0.03, 0.02]\nangles = [\"3*pi/4\", \"-pi/4\", \"-pi/4\"]",
        )
        .replace("stiffness = [1, 1]", "stiffness = [1, 1, 0.5]");
    assert_eq!(three_joint.matches("0.02]").count(), 2, "{three_joint}");
    let reference = [
        (
            &two_joint,
            [
                1.0611991929805011e-11,
                3.6739403974290634e-16,
                9.345374312077964e-15,
            ],
        ),
        (
            &three_joint,
            [
                8.115157322861223e-12,
                3.673940397432121e-16,
                2.7044281041839857e-14,
            ],
        ),
    ];
    for (text, want) in reference {
        let a = common::analyze(text);
        assert_eq!(a.status, Status::Ok, "{text}");
        for k in 0..3 {
            assert!(
                (a.g[k] - want[k]).abs() <= 1e-15,
                "G = {:?} against {want:?}",
                a.g
            );
        }
    }
}

/// Each `(value, H)` of `reference` (an independent 90-digit evaluation) against the analysis
/// of `text(value)`: status `ok`, the residual at rounding and H to 1e-12 of its largest entry.
fn matches_reference(text: &dyn Fn(f64) -> String, reference: &[(f64, [[f64; 3]; 3])]) {
    for &(v, want) in reference {
        let a = common::analyze(&text(v));
        assert_eq!(a.status, Status::Ok, "at {v}");
        assert!(a.residual <= 1e-14, "at {v}: residual {}", a.residual);
        let h = a.h.expect("H");
        let want = Mat3::from_fn(|i, j| want[i][j]);
        assert!(
            max_rel_diff(&want, &h) <= 1e-12,
            "at {v}: H = {h} against {want}"
        );
    }
}
