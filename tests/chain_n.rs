//! n-joint chains (src/chain_n.rs): forward kinematics against the two-joint chain, the
//! Jacobian against central differences, and the 2×n singular test.

use graspopt::chain_n::{condition_ratio_2xn, ChainN, JointN};
use graspopt::finger::{Chain, JointType};
use graspopt::geometry::{Pose, Vec2};
use nalgebra::Matrix2xX;

fn mixed_chain() -> (ChainN, Vec<f64>) {
    let kinds = [
        JointType::Revolute,
        JointType::Prismatic,
        JointType::Revolute,
        JointType::Revolute,
    ];
    let joints = kinds
        .iter()
        .enumerate()
        .map(|(j, &kind)| JointN {
            kind,
            offset: Pose::new(0.01 * j as f64, 0.003, 0.4 - 0.3 * j as f64),
        })
        .collect();
    (
        ChainN::new(joints, Vec2::new(0.015, -0.004)).unwrap(),
        vec![0.3, 0.01, -0.7, 1.1],
    )
}

#[test]
fn two_joint_chains_match_the_finger_module() {
    let two = Chain::shorthand(
        [0.03, 0.025],
        [0.4, 1.2],
        [JointType::Revolute, JointType::Prismatic],
    );
    let (n, q0) = ChainN::from_chain(&two);
    let base = Pose::new(0.1, -0.05, 0.7);
    let a = two.forward(&base, q0);
    let b = n.forward(&base, &q0);
    assert_eq!(a.p_kf, b.p_kf);
    assert_eq!(a.last.p, b.last.p);
    let x = a.p_kf + Vec2::new(0.002, -0.001);
    let (ja, jb) = (a.jacobian(x), b.jacobian(x));
    for r in 0..2 {
        for c in 0..2 {
            assert_eq!(ja[(r, c)], jb[(r, c)]);
        }
    }
    // The generic evaluation in f64 agrees with the f64 forward kinematics.
    let p = n.tip_centre(&base, &q0, &[0.0, 0.0]);
    assert!((Vec2::new(p[0], p[1]) - a.p_kf).amax() < 1e-16);
    let s =
        ChainN::shorthand(&[0.03, 0.025], &[JointType::Revolute, JointType::Prismatic]).unwrap();
    assert_eq!(s.forward(&base, &q0).p_kf, a.p_kf);
}

#[test]
fn jacobian_matches_central_differences() {
    let (chain, q0) = mixed_chain();
    let base = Pose::new(-0.02, 0.04, 1.3);
    let kin = chain.forward(&base, &q0);
    let local = Vec2::new(0.02, 0.005);
    let x = kin.last.apply(local);
    let j = kin.jacobian(x);
    let h = 1e-6;
    for c in 0..chain.len() {
        let (mut qp, mut qm) = (q0.clone(), q0.clone());
        qp[c] += h;
        qm[c] -= h;
        let d = (chain.forward(&base, &qp).last.apply(local)
            - chain.forward(&base, &qm).last.apply(local))
            / (2.0 * h);
        assert!(
            (d.x - j[(0, c)]).abs() < 1e-9 && (d.y - j[(1, c)]).abs() < 1e-9,
            "column {c}"
        );
    }
}

#[test]
fn singular_test_of_a_two_by_n_jacobian() {
    // Rank one: every column parallel.
    let rank1 = Matrix2xX::from_column_slice(&[1.0, 2.0, -0.5, -1.0, 3.0, 6.0]);
    assert!(condition_ratio_2xn(&rank1) < 1e-12);
    // Orthonormal rows: ratio 1.
    let good = Matrix2xX::from_column_slice(&[1.0, 0.0, 0.0, 1.0, 0.0, 0.0]);
    assert!((condition_ratio_2xn(&good) - 1.0).abs() < 1e-15);
    // A known ratio of 1e-10, far below what forming J Jᵀ can resolve.
    let tiny = Matrix2xX::from_column_slice(&[1.0, 0.0, 0.0, 1e-10, 0.0, 0.0]);
    assert!((condition_ratio_2xn(&tiny) / 1e-10 - 1.0).abs() < 1e-6);
    assert_eq!(condition_ratio_2xn(&Matrix2xX::zeros(4)), 0.0);
    // Fewer than two joints is an error.
    assert!(ChainN::new(
        vec![JointN {
            kind: JointType::Revolute,
            offset: Pose::IDENTITY
        }],
        Vec2::zeros()
    )
    .is_err());
}
