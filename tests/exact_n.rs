//! The general n-joint route (src/stiffness_n.rs) equals the independent exact route
//! (src/exact_n.rs) on random fingers of 3–5 joints, and on a grasp with gravity.

mod njoint_common;

use graspopt::chain_n::condition_ratio_2xn;
use graspopt::contact::ContactMode;
use graspopt::exact_n::exact_finger_n;
use graspopt::geometry::Mat3;
use graspopt::stiffness_n::finger_stiffness_n;
use njoint_common::random_finger;
use proptest::test_runner::{Config, RngAlgorithm, TestCaseError, TestRng, TestRunner};
use std::cell::RefCell;

fn rel3(a: &Mat3, b: &Mat3) -> f64 {
    (a - b).amax() / a.amax().max(1e-300)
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
            let input = rf.input();
            let a = finger_stiffness_n(&input);
            let (Some(h), Some(true)) = (a.h, a.internal_stable) else {
                return Err(TestCaseError::reject("no H or internally unstable"));
            };
            let kin = rf.chain.forward(&rf.base, &rf.q0);
            let lo = rf.object.compose(&rf.contact.pose);
            let x = match rf.contact.mode {
                ContactMode::Rolling => lo.p,
                ContactMode::Sliding => lo.p + lo.x_axis() / rf.contact.kappa_f,
            };
            if condition_ratio_2xn(&kin.jacobian(x)) < 0.05 {
                return Err(TestCaseError::reject("near-singular Jacobian"));
            }
            if a.reduced_min
                .is_some_and(|m| m < 5e-2 * rf.stiffness.amax().min(1.0))
            {
                return Err(TestCaseError::reject("nearly neutral internal motion"));
            }
            let (g, he) =
                exact_finger_n(&input).map_err(|e| TestCaseError::fail(format!("{e}")))?;
            let d = rel3(&h, &he);
            let gd = (g - a.g).amax() / a.g.amax().max(1e-300);
            if d > 1e-6 || gd > 1e-6 {
                return Err(TestCaseError::fail(format!(
                    "rel {d:e}, G rel {gd:e}\nanalytic {h}\nexact {he}\n{rf:?}"
                )));
            }
            let mut s = seen.borrow_mut();
            s[0] += usize::from(rf.is_mixed());
            s[1] += usize::from(rf.contact.mode == ContactMode::Sliding);
            s[2] += usize::from(rf.contact.mode == ContactMode::Rolling);
            s[3] += usize::from(rf.contact.kappa_o < 0.0);
            s[4] += usize::from(rf.contact.kappa_o == 0.0);
            s[5] += usize::from(rf.contact.kappa_o > 0.0);
            s[3 + rf.chain.len()] += 1;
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
fn a_grasp_with_gravity_agrees_with_the_exact_route() {
    use graspopt::exact_n::exact_grasp_n;
    use graspopt::geometry::{Vec2, Vec3};
    use graspopt::stiffness::gravity;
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
        .run(&strategy, |(a, mut b, (mass, cx, cy))| {
            // Both fingers on one object: b's contact is re-expressed on a's object.
            b.contact.pose = a
                .object
                .inverse()
                .compose(&b.object.compose(&b.contact.pose));
            b.object = a.object;
            let fingers = [a.input(), b.input()];
            let mut h = Mat3::zeros();
            let mut g = Vec3::zeros();
            for (rf, input) in [&a, &b].into_iter().zip(&fingers) {
                let r = finger_stiffness_n(input);
                let (Some(hi), Some(true)) = (r.h, r.internal_stable) else {
                    return Err(TestCaseError::reject("no H or internally unstable"));
                };
                if r.reduced_min
                    .is_some_and(|m| m < 5e-2 * rf.stiffness.amax().min(1.0))
                {
                    return Err(TestCaseError::reject("nearly neutral internal motion"));
                }
                let kin = rf.chain.forward(&rf.base, &rf.q0);
                let lo = rf.object.compose(&rf.contact.pose);
                let x = match rf.contact.mode {
                    ContactMode::Rolling => lo.p,
                    ContactMode::Sliding => lo.p + lo.x_axis() / rf.contact.kappa_f,
                };
                if condition_ratio_2xn(&kin.jacobian(x)) < 0.05 {
                    return Err(TestCaseError::reject("near-singular Jacobian"));
                }
                h += hi;
                g += r.g;
            }
            let weight = Vec2::new(0.0, -9.81) * mass;
            let com = Vec2::new(cx, cy);
            let (gg, hg) = gravity(&a.object, a.object.apply(com), weight);
            h += hg;
            g += gg;
            let (ge, he) = exact_grasp_n(&fingers, weight, com)
                .map_err(|e| TestCaseError::fail(format!("{e}")))?;
            let d = rel3(&h, &he);
            let gd = (g - ge).amax() / g.amax().max(1e-300);
            if d > 1e-6 || gd > 1e-6 {
                return Err(TestCaseError::fail(format!(
                    "rel {d:e}, G rel {gd:e}\n{h}\n{he}"
                )));
            }
            Ok(())
        })
        .unwrap();
}
