//! Unit tests of the most-stable-forces optimizer: the dense Cholesky, the folding of fixed
//! bounds, and the barrier method with its certificate on small polytopes.

use super::*;

#[test]
fn cholesky_solve_small() {
    let mut a = vec![4.0, 2.0, 0.4, 2.0, 3.0, 0.5, 0.4, 0.5, 2.0];
    let a0 = a.clone();
    let mut b = vec![1.0, -2.0, 0.5];
    let b0 = b.clone();
    assert!(cholesky_solve(&mut a, 3, &mut b));
    for i in 0..3 {
        let r: f64 = (0..3).map(|k| a0[i * 3 + k] * b[k]).sum();
        assert!((r - b0[i]).abs() < 1e-14);
    }
    let mut bad = vec![1.0, 2.0, 2.0, 1.0];
    assert!(!cholesky_solve(&mut bad, 2, &mut [1.0, 1.0]));
}

#[test]
fn a_box_alone_is_solved_with_its_bound() {
    // max λ_min(diag(f0, f1, 1)) over 0 ≤ f ≤ 2: optimum 1 with f ≥ 1; least norm f = (1, 1).
    let p = ForcePolytope {
        n: 2,
        a: vec![],
        b: vec![],
        g: vec![],
        h: vec![],
        lo: vec![0.0, 0.0],
        hi: vec![2.0, 2.0],
    };
    let b0 = Mat3::from_diagonal(&Vec3::new(0.0, 0.0, 1.0));
    let bk = [
        Mat3::from_diagonal(&Vec3::new(1.0, 0.0, 0.0)),
        Mat3::from_diagonal(&Vec3::new(0.0, 1.0, 0.0)),
    ];
    let r = maximize(&p, &b0, &bk);
    assert_eq!(r.status, OptStatus::Optimal, "{r:?}");
    assert!((r.value - 1.0).abs() < 1e-8, "{r:?}");
    assert!(
        r.bound >= r.value - 1e-15 && r.bound - r.value < 1e-8,
        "{r:?}"
    );
    assert!((r.forces[0] - 1.0).abs() < 1e-6 && (r.forces[1] - 1.0).abs() < 1e-6);
}

#[test]
fn a_set_push_folds_its_cone_into_the_bounds_and_nothing_else() {
    // Three rolling contacts; the third is a clamp with a set push of 20 N (grip = limit).
    let contact = |x: f64, y: f64, angle: f64| PolytopeContact {
        point: Vec2::new(x, y),
        normal: Vec2::new(angle.cos(), angle.sin()),
        friction: Some(0.25),
    };
    let contacts = [
        contact(-0.05, 0.0, std::f64::consts::PI),
        contact(0.0, -0.03, -std::f64::consts::FRAC_PI_2),
        contact(0.05, 0.0, 0.0),
    ];
    let bounds = |i: usize| if i == 2 { (20.0, 20.0) } else { (1.0, 50.0) };
    let weight = Vec2::new(0.0, -4.905);
    let p = ForcePolytope::with_bounds(&contacts, Vec2::zeros(), Vec2::zeros(), weight, bounds);
    let folded = fold_bounds(&p, 50.0).expect("feasible bounds");
    // λ_3 is fixed at its push; its two cone rows ±γ_3 − μ λ_3 ≤ 0 (rows 4 and 5) became
    // γ_3's bounds ±μ·20, the other contacts' rows stay rows.
    assert_eq!(folded.fixed, [None, None, None, None, Some(20.0), None]);
    assert_eq!(folded.folded, [false, false, false, false, true, true]);
    assert_eq!((folded.lo[5], folded.hi[5]), (-5.0, 5.0));
    assert_eq!(&folded.lo[..5], &p.lo[..5]);
    assert_eq!(&folded.hi[..5], &p.hi[..5]);
    // The reduced problem holds each bound once: 5 free variables and 3 equalities (the
    // fixed variable is a fourth) leave d = 2; rows: the four cone rows left and a pair per
    // free variable.
    let b0 = Mat3::identity();
    let bk = vec![Mat3::zeros(); 6];
    let Setup::Ok(red) = reduce(&p, &b0, &bk) else {
        panic!("the polytope reduces");
    };
    assert_eq!(red.d, 2);
    assert_eq!(red.rhs.len(), 4 + 2 * 5);
    // A row that bounds one variable tighter than its box is kept as the tighter bound; one
    // that is looser leaves the box as it was; crossing bounds are infeasible.
    let mut tight = p.clone();
    // λ_2 ≤ 30 and −2 γ_1 ≤ 100 (γ_1 ≥ −50, looser than its box −μ·50).
    tight
        .g
        .extend([0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, -2.0, 0.0, 0.0, 0.0, 0.0]);
    tight.h.extend([30.0, 100.0]);
    let f = fold_bounds(&tight, 50.0).expect("feasible");
    assert_eq!((f.lo[2], f.hi[2]), (1.0, 30.0));
    assert_eq!((f.lo[1], f.hi[1]), (-12.5, 12.5));
    assert_eq!(&f.folded[6..], [true, true]);
    let mut crossing = p.clone();
    crossing.g.extend([0.0, 0.0, 1.0, 0.0, 0.0, 0.0]);
    crossing.h.push(0.5);
    assert!(fold_bounds(&crossing, 50.0).is_none());
}

/// Symmetric 3×3 matrices from a fixed linear congruential sequence (entries in [−s, s]).
fn matrices(count: usize, s: f64, seed: u64) -> Vec<Mat3> {
    let mut x = seed;
    let mut next = move || {
        x = x
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0) * s
    };
    (0..count)
        .map(|_| {
            let m = Mat3::from_fn(|_, _| next());
            (m + m.transpose()) * 0.5
        })
        .collect()
}

/// Two opposed rolling contacts on the x axis (μ = 0.5, 1 ≤ λ ≤ `limit`) carrying the weight
/// `weight` (N, downwards) at the origin.
fn opposed_pair(limit: f64, weight: f64) -> ForcePolytope {
    let contact = |x: f64, angle: f64| PolytopeContact {
        point: Vec2::new(x, 0.0),
        normal: Vec2::new(angle.cos(), angle.sin()),
        friction: Some(0.5),
    };
    let contacts = [contact(0.02, 0.0), contact(-0.02, std::f64::consts::PI)];
    ForcePolytope::from_contacts(
        &contacts,
        Vec2::zeros(),
        Vec2::zeros(),
        Vec2::new(0.0, -weight),
        1.0,
        limit,
    )
}

#[test]
fn a_bound_from_any_admissible_point_is_never_below_the_optimum() {
    // Three rolling contacts with an interior; an affine B = B0 + Σ f_k B_k whose λ_min has a
    // maximum inside. Whatever admissible point the bound starts from (the reported least-norm
    // forces, points around them in the null space of the equalities), it is not below the
    // optimum (nor, so, below the value the barrier reached).
    let contact = |x: f64, y: f64, angle: f64| PolytopeContact {
        point: Vec2::new(x, y),
        normal: Vec2::new(angle.cos(), angle.sin()),
        friction: Some(0.4),
    };
    let contacts = [
        contact(-0.05, 0.0, std::f64::consts::PI),
        contact(0.0, -0.03, -std::f64::consts::FRAC_PI_2),
        contact(0.05, 0.0, 0.0),
    ];
    let p = ForcePolytope::from_contacts(
        &contacts,
        Vec2::zeros(),
        Vec2::zeros(),
        Vec2::new(0.0, -4.0),
        1.0,
        20.0,
    );
    let b0 = Mat3::from_diagonal(&Vec3::new(30.0, 40.0, 50.0));
    let bk = matrices(6, 1.0, 7);
    let r = maximize(&p, &b0, &bk);
    assert_eq!(r.status, OptStatus::Optimal, "{r:?}");
    let at_reported = bound_at(&p, &b0, &bk, &r.forces).expect("a bound");
    assert!(
        at_reported >= r.value - 1e-12 * r.value.abs(),
        "{at_reported} < {}",
        r.value
    );
    let mut checked = 0;
    // Admissible points other than the optimum: the reported forces moved along the null space
    // of the equalities (directions that keep equilibrium), where they stay inside the rows.
    let Setup::Ok(red) = reduce(&p, &b0, &bk) else {
        panic!("reduces");
    };
    for j in 0..red.d {
        for step in [0.02, -0.02, 0.1, -0.1, 0.5, -0.5, 2.0, -2.0] {
            let mut f = r.forces.clone();
            for k in 0..p.n {
                f[k] += step * red.basis[k * red.d + j];
            }
            if p.violation(&f) > 1e-12 {
                continue;
            }
            checked += 1;
            let b = bound_at(&p, &b0, &bk, &f).expect("a bound");
            assert!(b >= r.value - 1e-12 * r.value.abs(), "{b} < {}", r.value);
        }
    }
    assert!(checked >= 6, "admissible points checked: {checked}");
}

#[test]
fn the_only_admissible_point_is_certified_as_the_optimum() {
    // Weight 2·μ·limit: both cones used fully at λ = limit, one admissible force system
    // (λ = 2, γ = ±1), which no equality expresses: the barrier has no interior.
    let p = opposed_pair(2.0, 2.0);
    let b0 = Mat3::from_diagonal(&Vec3::new(3.0, 5.0, 7.0));
    let bk = matrices(4, 0.5, 11);
    let r = maximize(&p, &b0, &bk);
    assert_eq!(r.status, OptStatus::SolverFailed, "no interior: {r:?}");
    let f = [2.0, 1.0, 2.0, -1.0];
    assert!(p.violation(&f) <= 1e-15, "the point is admissible");
    let value = objective_at(&b0, &bk, &f);
    let b = bound_at(&p, &b0, &bk, &f).expect("a bound");
    assert!(
        b >= value - 1e-12 && b - value <= 1e-9 * value.abs().max(1.0),
        "bound {b} against {value}"
    );
    // A lighter weight leaves an interior: the optimum is above that point's value, and the
    // point's bound is not below the optimum.
    let p = opposed_pair(2.0, 1.0);
    let r = maximize(&p, &b0, &bk);
    assert_eq!(r.status, OptStatus::Optimal, "{r:?}");
    let f = [2.0, 0.5, 2.0, -0.5];
    assert!(p.violation(&f) <= 1e-15);
    let b = bound_at(&p, &b0, &bk, &f).expect("a bound");
    assert!(b >= r.value - 1e-9 * r.value.abs(), "{b} < {}", r.value);
}
