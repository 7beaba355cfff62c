//! Closed-form inverse kinematics (`graspopt::mechanics::ik`): solutions re-checked by forward kinematics
//! for random chains of every type in both chain forms; branch, unreachable, singular and the
//! joint-limit rule on constructed cases.

use graspopt::math::geometry::{wrap_angle, Pose, Vec2};
use graspopt::mechanics::chain::{Chain, Joint, JointType};
use graspopt::mechanics::ik::{Branch, Ik, IkOutcome, JointLimits, LimitCheck, LimitsError};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI, TAU};

use JointType::{Prismatic as P, Revolute as R};

fn kinds(i: usize) -> [JointType; 2] {
    [[R, R], [R, P], [P, R], [P, P]][i]
}

fn general(k: [JointType; 2], o1: [f64; 3], o2: [f64; 3], tip: [f64; 2], q: [f64; 2]) -> Chain {
    let joints = vec![
        Joint {
            kind: k[0],
            offset: Pose::new(o1[0], o1[1], o1[2]),
            q: q[0],
        },
        Joint {
            kind: k[1],
            offset: Pose::new(o2[0], o2[1], o2[2]),
            q: q[1],
        },
    ];
    Chain::new(joints, Vec2::new(tip[0], tip[1])).unwrap()
}

/// The `links`/`angles`/`types` shorthand of two joints.
fn shorthand(links: [f64; 2], q: [f64; 2], k: [JointType; 2]) -> Chain {
    Chain::shorthand(&links, &q, &k).unwrap()
}

/// The inverse kinematics of a two-joint chain.
fn ik_of(chain: &Chain) -> Ik {
    Ik::new(chain).expect("two joints")
}

/// The forward kinematics' tip-circle centre of `chain` at `q`.
fn tip_centre(chain: &Chain, base: &Pose, q: [f64; 2]) -> Vec2 {
    chain.forward_at(base, &q).p_kf
}

fn solved(o: IkOutcome) -> [f64; 2] {
    match o {
        IkOutcome::Solved(q) => q,
        other => panic!("expected a solution, got {other:?}"),
    }
}

fn wrap_kind(k: JointType, q: f64) -> f64 {
    match k {
        R => wrap_angle(q),
        P => q,
    }
}

/// Forward kinematics reaches the target; the original values are one of the branches.
fn recheck(chain: &Chain, base: &Pose, scale: f64) {
    let q0: Vec<f64> = chain.q().collect();
    let q0 = [q0[0], q0[1]];
    let target = tip_centre(chain, base, q0);
    let ik = ik_of(chain);
    let k = ik.kinds();
    let hi = solved(ik.solve(base, target, Branch::High));
    let lo = solved(ik.solve(base, target, Branch::Low));
    for q in [hi, lo] {
        let p = tip_centre(chain, base, q);
        assert!(
            (p - target).norm() < 1e-11 * scale,
            "{:?}: {q:?} misses by {}",
            k,
            (p - target).norm()
        );
        for j in 0..2 {
            if k[j] == R {
                assert!(q[j] > -PI && q[j] <= PI);
            }
        }
    }
    assert!(hi[1] >= lo[1]);
    let w = [wrap_kind(k[0], q0[0]), wrap_kind(k[1], q0[1])];
    let close = |a: [f64; 2], b: [f64; 2]| {
        (0..2).all(|j| {
            let d = a[j] - b[j];
            let d = if k[j] == R { wrap_angle(d) } else { d };
            d.abs() < 1e-8
        })
    };
    assert!(
        close(hi, w) || close(lo, w),
        "{k:?}: q0 {w:?} not in {hi:?} / {lo:?}"
    );
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, rng_seed: RngSeed::Fixed(0x696b), ..ProptestConfig::default() })]
    #[test]
    fn random_general_chains_are_solved(
        t in 0usize..4,
        o1 in prop::array::uniform3(-0.05f64..0.05),
        o2 in prop::array::uniform3(-0.05f64..0.05),
        tip in prop::array::uniform2(-0.05f64..0.05),
        q in prop::array::uniform2(-3.1f64..3.1),
        b in prop::array::uniform3(-0.2f64..0.2),
    ) {
        let k = kinds(t);
        let mut o1 = o1;
        let mut o2 = o2;
        // Angles of the offsets in a full turn.
        o1[2] *= 60.0;
        o2[2] *= 60.0;
        // Keep P-P axes far from parallel and R-R links of distinct, non-zero lengths.
        if k == [P, P] && (o2[2]).sin().abs() < 0.05 {
            o2[2] += 1.0;
        }
        let mut q = q;
        for j in 0..2 {
            if k[j] == P {
                q[j] *= 0.02;
            }
        }
        let chain = general(k, o1, o2, tip, q);
        let scale = 0.05 + Vec2::new(o2[0], o2[1]).norm() + Vec2::new(tip[0], tip[1]).norm();
        let ik = ik_of(&chain);
        let target = tip_centre(&chain, &Pose::new(b[0], b[1], b[2]), q);
        // Skip the measure-zero degenerate configurations (a continuum or a double root).
        if let IkOutcome::Singular = ik.solve(&Pose::new(b[0], b[1], b[2]), target, Branch::High) {
            return Ok(());
        }
        recheck(&chain, &Pose::new(b[0], b[1], b[2]), scale);
    }

    #[test]
    fn random_shorthand_chains_are_solved(
        t in 0usize..4,
        links in prop::array::uniform2(0.005f64..0.08),
        q in prop::array::uniform2(-3.1f64..3.1),
        b in prop::array::uniform3(-0.2f64..0.2),
    ) {
        let k = kinds(t);
        if k == [P, P] {
            // The shorthand P-P has parallel axes: every reachable target is a continuum.
            let chain = shorthand(links, [0.01, 0.02], k);
            let base = Pose::new(b[0], b[1], b[2]);
            let target = chain.tip_at(&base);
            prop_assert_eq!(ik_of(&chain).solve(&base, target, Branch::High), IkOutcome::Singular);
            return Ok(());
        }
        let mut q = q;
        for j in 0..2 {
            if k[j] == P {
                q[j] *= 0.02;
            }
        }
        // R-P shorthand: the prismatic axis passes through joint 1, a continuum only at the axis.
        let chain = shorthand(links, q, k);
        recheck(&chain, &Pose::new(b[0], b[1], b[2]), 0.2);
    }
}

#[test]
fn branches_of_the_paper_finger() {
    // Example 1's finger: links 0.03, 0.03, angles π/4, π/2.
    let chain = shorthand([0.03, 0.03], [FRAC_PI_4, FRAC_PI_2], [R, R]);
    let base = Pose::new(0.025, -0.03 * 2f64.sqrt(), 0.0);
    let target = chain.tip_at(&base);
    let ik = ik_of(&chain);
    let hi = solved(ik.solve(&base, target, Branch::High));
    assert!((hi[0] - FRAC_PI_4).abs() < 1e-14 && (hi[1] - FRAC_PI_2).abs() < 1e-14);
    let lo = solved(ik.solve(&base, target, Branch::Low));
    assert!((lo[1] + FRAC_PI_2).abs() < 1e-14);
    assert!((lo[0] - 3.0 * FRAC_PI_4).abs() < 1e-14);
    assert_eq!(Branch::from_name("high"), Some(Branch::High));
    assert_eq!(Branch::from_name("low"), Some(Branch::Low));
    assert_eq!(Branch::from_name("up"), None);
}

#[test]
fn branch_compares_wrapped_second_values() {
    // Solutions q2 = ±(π − 0.1): wrapped, the high one is π − 0.1.
    let chain = shorthand([0.03, 0.02], [0.0, PI - 0.1], [R, R]);
    let target = chain.tip_at(&Pose::IDENTITY);
    let ik = ik_of(&chain);
    let hi = solved(ik.solve(&Pose::IDENTITY, target, Branch::High));
    let lo = solved(ik.solve(&Pose::IDENTITY, target, Branch::Low));
    assert!((hi[1] - (PI - 0.1)).abs() < 1e-12);
    assert!((lo[1] + (PI - 0.1)).abs() < 1e-12);
}

#[test]
fn rp_low_solution_behind_the_base_is_a_solution() {
    // Shorthand R-P: target at distance 0.05 from the base; links [0.02, 0.01]: q2 = 0.02
    // (reach 0.02 + 0.02 + 0.01) or q2 = −0.08 (pointing backwards).
    let chain = shorthand([0.02, 0.01], [0.3, 0.02], [R, P]);
    let target = chain.tip_at(&Pose::IDENTITY);
    let ik = ik_of(&chain);
    let hi = solved(ik.solve(&Pose::IDENTITY, target, Branch::High));
    let lo = solved(ik.solve(&Pose::IDENTITY, target, Branch::Low));
    assert!((hi[1] - 0.02).abs() < 1e-15 && (hi[0] - 0.3).abs() < 1e-14);
    assert!((lo[1] + 0.08).abs() < 1e-15);
    assert!((lo[0] - wrap_angle(0.3 + PI)).abs() < 1e-14);
    assert!((tip_centre(&chain, &Pose::IDENTITY, lo) - target).norm() < 1e-16);
}

#[test]
fn unreachable_targets() {
    let ik = ik_of(&shorthand([0.03, 0.02], [0.0, 0.0], [R, R]));
    let b = Pose::IDENTITY;
    assert_eq!(
        ik.solve(&b, Vec2::new(0.0501, 0.0), Branch::High),
        IkOutcome::Unreachable
    );
    assert_eq!(
        ik.solve(&b, Vec2::new(0.0, 0.0099), Branch::High),
        IkOutcome::Unreachable
    );
    // On the boundary: both branches coincide (straight finger).
    let q = solved(ik.solve(&b, Vec2::new(0.0, 0.05), Branch::Low));
    assert!((q[0] - FRAC_PI_2).abs() < 1e-7 && q[1].abs() < 1e-7);
    // R-P with an offset axis: the line stays 0.01 from joint 1.
    let rp = ik_of(&general(
        [R, P],
        [0.0; 3],
        [0.0, 0.01, 0.0],
        [0.0, 0.0],
        [0.0; 2],
    ));
    assert_eq!(
        rp.solve(&b, Vec2::new(0.0, 0.009), Branch::High),
        IkOutcome::Unreachable
    );
    assert!(matches!(
        rp.solve(&b, Vec2::new(0.0, 0.011), Branch::High),
        IkOutcome::Solved(_)
    ));
    // P-R: the tip circle of radius 0.02 around the slider.
    let pr = ik_of(&shorthand([0.01, 0.02], [0.0, 0.0], [P, R]));
    assert_eq!(
        pr.solve(&b, Vec2::new(0.3, 0.021), Branch::High),
        IkOutcome::Unreachable
    );
    let q = solved(pr.solve(&b, Vec2::new(0.3, 0.019), Branch::High));
    let chain = shorthand([0.01, 0.02], q, [P, R]);
    assert!((tip_centre(&chain, &b, q) - Vec2::new(0.3, 0.019)).norm() < 1e-15);
    // P-P with parallel axes, off their line.
    let pp = ik_of(&general(
        [P, P],
        [0.0; 3],
        [0.01, 0.0, 0.0],
        [0.0, 0.005],
        [0.0; 2],
    ));
    assert_eq!(
        pp.solve(&b, Vec2::new(0.1, 0.0), Branch::High),
        IkOutcome::Unreachable
    );
}

#[test]
fn singular_continua() {
    let b = Pose::new(0.1, 0.2, 0.7);
    // R-R with equal links, target on joint 1's axis: every q1 works.
    let ik = ik_of(&shorthand([0.03, 0.03], [0.0, 0.0], [R, R]));
    assert_eq!(ik.solve(&b, b.p, Branch::High), IkOutcome::Singular);
    // R-R with a zero-length last link: q2 is free where reachable.
    let zero = ik_of(&general(
        [R, R],
        [0.0; 3],
        [0.03, 0.0, 0.0],
        [0.0, 0.0],
        [0.0; 2],
    ));
    assert_eq!(
        zero.solve(&b, b.apply(Vec2::new(0.0, 0.03)), Branch::High),
        IkOutcome::Singular
    );
    assert_eq!(
        zero.solve(&b, b.apply(Vec2::new(0.0, 0.02)), Branch::High),
        IkOutcome::Unreachable
    );
    // R-P shorthand (axis through joint 1), target at the base.
    let rp = ik_of(&shorthand([0.02, 0.01], [0.0, 0.0], [R, P]));
    assert_eq!(rp.solve(&b, b.p, Branch::High), IkOutcome::Singular);
    // P-R with a zero tip: q2 free on the slider's line.
    let pr = ik_of(&general(
        [P, R],
        [0.0; 3],
        [0.0, 0.01, 0.0],
        [0.0, 0.0],
        [0.0; 2],
    ));
    assert_eq!(
        pr.solve(&b, b.apply(Vec2::new(0.3, 0.01)), Branch::High),
        IkOutcome::Singular
    );
    // P-P with parallel axes, on their line.
    let pp = ik_of(&general(
        [P, P],
        [0.0; 3],
        [0.01, 0.0, 0.0],
        [0.0, 0.005],
        [0.0; 2],
    ));
    assert_eq!(
        pp.solve(&b, b.apply(Vec2::new(0.1, 0.005)), Branch::High),
        IkOutcome::Singular
    );
    // The paper's prismatic model (P-P at right angles) has exactly one solution.
    let model = general(
        [P, P],
        [0.0, 0.0, 0.0],
        [0.0, 0.0, FRAC_PI_2],
        [0.0, 0.0],
        [0.0; 2],
    );
    let q = solved(ik_of(&model).solve(&b, b.apply(Vec2::new(0.04, -0.01)), Branch::Low));
    assert!((q[0] - 0.04).abs() < 1e-15 && (q[1] + 0.01).abs() < 1e-15);
}

#[test]
fn limits_with_the_2k_pi_rule() {
    let kinds = [R, P];
    let l = JointLimits::new(vec![[FRAC_PI_2, 3.0 * FRAC_PI_2], [0.0, 0.01]]).unwrap();
    // −π + 0.1 is inside when shifted by 2π.
    match l.check(&kinds, &[-PI + 0.1, 0.005]) {
        LimitCheck::Within(q) => {
            assert!((q[0] - (PI + 0.1)).abs() < 1e-15);
            assert_eq!(q[1], 0.005);
        }
        other => panic!("{other:?}"),
    }
    // Inclusive bounds, prismatic.
    assert_eq!(
        l.check(&kinds, &[PI, 0.01]),
        LimitCheck::Within(vec![PI, 0.01])
    );
    assert_eq!(
        l.check(&kinds, &[PI, 0.0]),
        LimitCheck::Within(vec![PI, 0.0])
    );
    assert_eq!(
        l.check(&kinds, &[PI, 0.0100001]),
        LimitCheck::Violated {
            joint: 1,
            value: 0.0100001
        }
    );
    // Rounding outside a bound is inside (1e-12 of max(1, |bound|)), and is reported as it is;
    // more is not.
    assert_eq!(
        l.check(&kinds, &[PI, 0.01 + 5e-13]),
        LimitCheck::Within(vec![PI, 0.01 + 5e-13])
    );
    assert!(matches!(
        l.check(&kinds, &[PI, 0.01 + 2e-12]),
        LimitCheck::Violated { joint: 1, .. }
    ));
    let far = JointLimits::new(vec![[0.0, 1000.0]]).unwrap();
    assert!(matches!(
        far.check(&[P], &[1000.0 + 5e-10]),
        LimitCheck::Within(_)
    ));
    assert!(matches!(
        far.check(&[P], &[1000.0 + 2e-9]),
        LimitCheck::Violated { .. }
    ));
    // A violating revolute value is reported wrapped.
    let l2 = JointLimits::new(vec![[0.0, 1.0], [-1.0, 1.0]]).unwrap();
    match l2.check(&[R, R], &[5.0, 0.0]) {
        LimitCheck::Violated { joint, value } => {
            assert_eq!(joint, 0);
            assert!((value - (5.0 - TAU)).abs() < 1e-15);
        }
        other => panic!("{other:?}"),
    }
    // 7 rad is 0.7168… after wrapping: inside [0, 1].
    match l2.check(&[R, R], &[7.0, 0.0]) {
        LimitCheck::Within(q) => assert!((q[0] - (7.0 - TAU)).abs() < 1e-15),
        other => panic!("{other:?}"),
    }
    // A range wider than 2π that excludes the wrapped value: the smallest |k|.
    let wide = JointLimits::new(vec![[1.0, 20.0], [-20.0, -1.0]]).unwrap();
    match wide.check(&[R, R], &[0.5, 0.5]) {
        LimitCheck::Within(q) => {
            assert!((q[0] - (0.5 + TAU)).abs() < 1e-15);
            assert!((q[1] - (0.5 - TAU)).abs() < 1e-15);
        }
        other => panic!("{other:?}"),
    }
    // Inside without a shift stays unshifted even where shifts fit too.
    let huge = JointLimits::new(vec![[-20.0, 20.0], [-20.0, 20.0]]).unwrap();
    assert_eq!(
        huge.check(&[R, R], &[0.5, -3.0]),
        LimitCheck::Within(vec![0.5, -3.0])
    );
    // Infinite bounds.
    let free = JointLimits::new(vec![
        [f64::NEG_INFINITY, f64::INFINITY],
        [0.0, f64::INFINITY],
    ])
    .unwrap();
    assert_eq!(
        free.check(&[P, P], &[-1e9, 1e9]),
        LimitCheck::Within(vec![-1e9, 1e9])
    );
}

#[test]
fn limits_errors() {
    assert_eq!(
        JointLimits::new(vec![[0.0, 1.0], [2.0, 1.0]]).unwrap_err(),
        LimitsError::Reversed {
            joint: 1,
            lo: 2.0,
            hi: 1.0
        }
    );
    assert!(JointLimits::new(vec![[0.0, 1.0], [2.0, 1.0]])
        .unwrap_err()
        .to_string()
        .contains("limits[1]"));
    assert_eq!(
        JointLimits::new(vec![[f64::NAN, 1.0], [0.0, 1.0]]).unwrap_err(),
        LimitsError::NotANumber { joint: 0 }
    );
    // lo = hi is allowed.
    assert!(JointLimits::new(vec![[1.0, 1.0], [0.0, 0.0]]).is_ok());
}
