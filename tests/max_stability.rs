//! The most stable forces (graspopt::forces::stability_opt) on real grasps of the crate: H is affine
//! in the forces of an all-rolling grasp; the certified optimum equals a dense search over the
//! internal-force space; the gap, feasibility, infeasibility, determinism; the local ascent
//! for grasps with sliding contacts.

use graspopt::analysis::modal::MassMatrix;
use graspopt::analysis::{analyze_into, Analysis};
use graspopt::forces::stability_opt::{
    finger_force, local_ascent, maximize, AffineStiffness, ForcePolytope, MaxStability, OptStatus,
    PolytopeContact, Probe, Weighting, GAP_TOL,
};
use graspopt::math::geometry::{Mat3, Vec2, Vec3};
use graspopt::mechanics::contact::ContactMode;
use graspopt::model::Grasp;
use graspopt::scenario::Scenario;
use nalgebra::{DMatrix, DVector};

/// The grasp of a shipped scenario, with every rolling contact given friction `mu`.
fn shipped(name: &str, mu: f64) -> Grasp {
    let path = format!("{}/scenarios/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    let s = Scenario::from_toml(&std::fs::read_to_string(path).unwrap()).unwrap();
    let mut g = s.empty_grasp();
    s.instantiate(None, &mut g).unwrap();
    for f in &mut g.fingers {
        if f.contact.mode == ContactMode::Rolling {
            f.contact.friction = Some(mu);
        }
    }
    g
}

/// `gravity_held_from_below` with its bottom finger rolling too: three rolling contacts
/// carrying a weight.
fn three_rolling(mu: f64, gravity: bool) -> Grasp {
    let mut g = shipped("gravity_held_from_below", mu);
    g.fingers[0].contact.mode = ContactMode::Rolling;
    g.fingers[0].contact.friction = Some(mu);
    if !gravity {
        g.object.mass = 0.0;
    }
    g
}

/// Example 1's rolling grasp, optionally with a weight whose centre is off the contact line.
fn two_rolling(mu: f64, gravity: bool) -> Grasp {
    let mut g = shipped("paper_ex1_rolling", mu);
    if gravity {
        g.object.mass = 0.05;
        g.object.com = Vec2::new(0.004, 0.003);
        g.object.gravity = Vec2::new(0.0, -9.81);
    }
    g
}

struct Case {
    grasp: Grasp,
    contacts: Vec<PolytopeContact>,
    polytope: ForcePolytope,
}

fn case(grasp: Grasp, grip: f64, limit: f64) -> Case {
    let pose = grasp.object.pose;
    let contacts: Vec<PolytopeContact> = grasp
        .fingers
        .iter()
        .map(|f| {
            let c = f.contact_frame(&pose);
            PolytopeContact {
                point: c.p,
                normal: c.n,
                friction: match f.contact.mode {
                    ContactMode::Rolling => f.contact.friction,
                    ContactMode::Sliding => None,
                },
            }
        })
        .collect();
    let polytope = ForcePolytope::from_contacts(
        &contacts,
        pose.p,
        grasp.object.com_b(),
        grasp.object.weight(),
        grip,
        limit,
    );
    Case {
        grasp,
        contacts,
        polytope,
    }
}

impl Case {
    /// The analysis of the grasp at force variables `f = [λ_1, γ_1, …]`.
    fn analysis(&self, f: &[f64]) -> Analysis {
        let mut g = self.grasp.clone();
        for (i, (finger, c)) in g.fingers.iter_mut().zip(&self.contacts).enumerate() {
            finger.force = finger_force(c.normal, f[2 * i], f[2 * i + 1]);
        }
        let mut a = Analysis::with_capacity(g.fingers.len());
        analyze_into(&g, &Vec3::repeat(1.0), &mut a);
        a
    }

    fn h(&self, f: &[f64]) -> Option<Mat3> {
        self.analysis(f).h
    }

    fn model(&self) -> AffineStiffness {
        AffineStiffness::from_fn(self.polytope.n, 1.0, |f| self.h(f)).unwrap()
    }
}

/// A deterministic pseudo-random sequence in [0, 1).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

#[test]
fn stiffness_of_all_rolling_grasps_is_affine_in_the_forces() {
    for (name, grasp) in [
        ("ex1", two_rolling(0.5, false)),
        ("ex1 with weight", two_rolling(0.5, true)),
        ("three rolling", three_rolling(0.6, true)),
    ] {
        let c = case(grasp, 0.5, 20.0);
        let model = c.model();
        let mut rnd = Lcg(3);
        for _ in 0..20 {
            let f: Vec<f64> = (0..c.polytope.n)
                .map(|k| c.polytope.lo[k] + rnd.next() * (c.polytope.hi[k] - c.polytope.lo[k]))
                .collect();
            let h = c.h(&f).unwrap();
            let m = model.at(&f);
            assert!(
                (h - m).amax() <= 1e-9 * h.amax(),
                "{name}: H not affine: {}",
                (h - m).amax() / h.amax()
            );
        }
    }
    // With a sliding finger it is not (U_αα enters non-linearly): the check has teeth.
    // (The sliding finger's γ stays 0: a tangential force there has no H at all.)
    let c = case(shipped("gravity_held_from_below", 0.8), 0.5, 20.0);
    let model = AffineStiffness::from_fn(6, 1.0, |f| {
        let mut f = f.to_vec();
        f[1] = 0.0;
        c.h(&f)
    })
    .unwrap();
    let f = [3.0, 0.0, 7.0, 0.5, 9.0, -0.4];
    let h = c.h(&f).unwrap();
    assert!((h - model.at(&f)).amax() > 1e-6 * h.amax());
}

/// An orthonormal basis of the null space of A and a particular solution, independently of the
/// library (nalgebra's symmetric eigen-decomposition and pseudo-inverse).
fn internal_forces(p: &ForcePolytope) -> (DVector<f64>, Vec<DVector<f64>>) {
    let n = p.n;
    let a = DMatrix::from_row_slice(p.b.len(), n, &p.a);
    let b = DVector::from_column_slice(&p.b);
    let x0 = a.clone().pseudo_inverse(1e-12).unwrap() * b;
    let e = (a.transpose() * &a).symmetric_eigen();
    let top = e.eigenvalues.amax();
    let basis = (0..n)
        .filter(|&k| e.eigenvalues[k].abs() < 1e-10 * top)
        .map(|k| e.eigenvectors.column(k).into_owned())
        .collect();
    (x0, basis)
}

/// Inequalities and bounds hold exactly, equalities to 1e-12 of the force scale (the
/// null-space parametrisation leaves rounding there).
fn admissible(p: &ForcePolytope, f: &[f64], scale: f64) -> bool {
    let n = p.n;
    let eq = p.a.chunks(n).zip(&p.b).all(|(row, b)| {
        (row.iter().zip(f).map(|(a, x)| a * x).sum::<f64>() - b).abs() <= 1e-12 * scale
    });
    let ineq =
        p.g.chunks(n)
            .zip(&p.h)
            .all(|(row, h)| row.iter().zip(f).map(|(a, x)| a * x).sum::<f64>() <= *h);
    let bounds = (0..n).all(|k| p.lo[k] <= f[k] && f[k] <= p.hi[k]);
    eq && ineq && bounds
}

/// The maximum of `objective` over the polytope by a zooming grid over the internal forces.
fn dense_search(p: &ForcePolytope, objective: impl Fn(&[f64]) -> f64) -> (f64, Vec<f64>) {
    let (x0, basis) = internal_forces(p);
    let d = basis.len();
    let reach =
        p.lo.iter()
            .zip(&p.hi)
            .map(|(l, h)| l.abs().max(h.abs()).powi(2))
            .sum::<f64>()
            .sqrt()
            + x0.norm();
    let per_dim: usize = match d {
        1 => 401,
        2 => 61,
        _ => 17,
    };
    let mut center = vec![0.0; d];
    let mut half = reach;
    let mut best = (f64::NEG_INFINITY, Vec::new());
    let scale = p.hi.iter().fold(1.0f64, |m, v| m.max(v.abs()));
    for _ in 0..70 {
        let mut level_best = (f64::NEG_INFINITY, center.clone());
        let total = per_dim.pow(d as u32);
        for idx in 0..total {
            let mut rem = idx;
            let mut y = vec![0.0; d];
            for yj in y.iter_mut().zip(&center) {
                let i = rem % per_dim;
                rem /= per_dim;
                *yj.0 = yj.1 + half * (2.0 * i as f64 / (per_dim - 1) as f64 - 1.0);
            }
            let mut f = x0.clone();
            for (b, yj) in basis.iter().zip(&y) {
                f += b * *yj;
            }
            if !admissible(p, f.as_slice(), scale) {
                continue;
            }
            let v = objective(f.as_slice());
            if v > level_best.0 {
                level_best = (v, y);
            }
        }
        if level_best.0 > best.0 {
            let mut f = x0.clone();
            for (b, yj) in basis.iter().zip(&level_best.1) {
                f += b * *yj;
            }
            best = (level_best.0, f.as_slice().to_vec());
        }
        center = level_best.1;
        half *= 0.7;
    }
    best
}

fn lambda_min_of(model_b: &(Mat3, Vec<Mat3>), f: &[f64]) -> f64 {
    let mut m = model_b.0;
    for (b, x) in model_b.1.iter().zip(f) {
        m += b * *x;
    }
    graspopt::analysis::min_eigenvalue(&m)
}

/// The checks on one solved case: gap, feasibility (also by the crate's own analysis), the
/// value at the forces from the analysis' H, and the dense search.
fn check(name: &str, c: &Case, w: &Weighting, r: &MaxStability) {
    assert_eq!(r.status, OptStatus::Optimal, "{name}: {r:?}");
    let gap = r.gap().unwrap();
    assert!(
        gap >= -1e-12 * r.value.abs().max(1.0) && gap <= GAP_TOL * r.value.abs().max(1.0),
        "{name}: gap {gap}"
    );
    // Feasible to 1e-9: equilibrium, grip/limit, cones.
    let p = &c.polytope;
    let total: f64 = (0..p.n / 2)
        .map(|i| r.forces[2 * i].hypot(r.forces[2 * i + 1]))
        .sum::<f64>()
        + c.grasp.object.weight().norm();
    assert!(
        p.violation(&r.forces) <= 1e-9 * total.max(1.0),
        "{name}: {r:?}"
    );
    let a = c.analysis(&r.forces);
    assert_eq!(a.status, graspopt::model::status::Status::Ok, "{name}");
    assert!(a.residual <= 1e-9 * total.max(1.0));
    // The value is the objective of the H the analysis computes at the reported forces.
    let real = w.objective(&a.h.unwrap());
    assert!(
        (real - r.value).abs() <= 1e-9 * real.abs().max(1.0),
        "{name}: {real} vs {}",
        r.value
    );
    // Against the dense search.
    let bmodel = c.model().weighted(w);
    let (dense, at) = dense_search(p, |f| lambda_min_of(&bmodel, f));
    assert!(
        dense <= r.bound + 1e-12 * r.bound.abs().max(1.0),
        "{name}: dense search {dense} above the certified bound {} (at {at:?})",
        r.bound
    );
    assert!(
        (r.value - dense).abs() <= 1e-7 * dense.abs(),
        "{name}: optimum {} vs dense search {dense} (at {at:?}; forces {:?})",
        r.value,
        r.forces
    );
}

fn objectives(g: &Grasp) -> Vec<(&'static str, Weighting)> {
    let m = if g.object.mass > 0.0 {
        g.object.mass
    } else {
        0.1
    };
    vec![
        ("D = I", Weighting::Scale(Vec3::repeat(1.0))),
        (
            "D = mm, deg",
            Weighting::Scale(Vec3::new(1e-3, 1e-3, 1.0f64.to_radians())),
        ),
        (
            "modal",
            Weighting::Modal(MassMatrix::new(m, g.object.com, 2e-5).unwrap()),
        ),
    ]
}

#[test]
fn optimum_equals_a_dense_search_on_two_rolling_contacts() {
    for gravity in [false, true] {
        let c = case(two_rolling(0.5, gravity), 1.0, 30.0);
        let model = c.model();
        for (wname, w) in objectives(&c.grasp) {
            let (b0, bk) = model.weighted(&w);
            let r = maximize(&c.polytope, &b0, &bk);
            check(&format!("two, gravity {gravity}, {wname}"), &c, &w, &r);
        }
    }
}

#[test]
fn optimum_equals_a_dense_search_on_three_rolling_contacts() {
    for gravity in [false, true] {
        let c = case(three_rolling(0.6, gravity), 0.5, 12.0);
        let model = c.model();
        for (wname, w) in objectives(&c.grasp) {
            let (b0, bk) = model.weighted(&w);
            let r = maximize(&c.polytope, &b0, &bk);
            check(&format!("three, gravity {gravity}, {wname}"), &c, &w, &r);
        }
    }
}

#[test]
fn example_one_with_a_weight_has_an_interior_squeeze() {
    // Example 1 loses rotational stiffness with squeeze; the weight needs friction, hence a
    // least squeeze: with D = I the optimum lies strictly between grip and limit or at the
    // squeeze the cones demand, not at the limit.
    let c = case(two_rolling(0.5, true), 0.1, 30.0);
    let w = Weighting::Scale(Vec3::repeat(1.0));
    let (b0, bk) = c.model().weighted(&w);
    let r = maximize(&c.polytope, &b0, &bk);
    assert_eq!(r.status, OptStatus::Optimal, "{r:?}");
    let (l1, l2) = (r.forces[0], r.forces[2]);
    assert!(
        l1 > 0.1 + 1e-6 && l2 > 0.1 + 1e-6 && l1 < 30.0 && l2 < 30.0,
        "{r:?}"
    );
}

#[test]
fn infeasible_problems_are_reported_as_data() {
    // Two side contacts with little friction cannot carry the weight below the limit.
    let c = case(two_rolling(0.01, true), 0.5, 5.0);
    let (b0, bk) = c.model().weighted(&Weighting::Scale(Vec3::repeat(1.0)));
    let r = maximize(&c.polytope, &b0, &bk);
    assert_eq!(r.status, OptStatus::Infeasible);
    assert!(r.value.is_nan() && r.gap().is_none() && r.forces.iter().all(|f| f.is_nan()));
    // Grip above the limit.
    let c = case(two_rolling(0.5, false), 6.0, 5.0);
    let (b0, bk) = c.model().weighted(&Weighting::Scale(Vec3::repeat(1.0)));
    assert_eq!(
        maximize(&c.polytope, &b0, &bk).status,
        OptStatus::Infeasible
    );
    // Enough friction makes the first one feasible.
    let c = case(two_rolling(0.2, true), 0.5, 5.0);
    let (b0, bk) = c.model().weighted(&Weighting::Scale(Vec3::repeat(1.0)));
    assert_eq!(maximize(&c.polytope, &b0, &bk).status, OptStatus::Optimal);
}

#[test]
fn grip_equal_to_limit_fixes_the_normal_forces() {
    let c = case(two_rolling(0.5, false), 4.0, 4.0);
    let w = Weighting::Scale(Vec3::repeat(1.0));
    let (b0, bk) = c.model().weighted(&w);
    let r = maximize(&c.polytope, &b0, &bk);
    assert_eq!(r.status, OptStatus::Optimal, "{r:?}");
    assert_eq!((r.forces[0], r.forces[2]), (4.0, 4.0));
}

#[test]
fn results_are_deterministic_across_runs_and_threads() {
    let c = case(three_rolling(0.6, true), 0.5, 12.0);
    let w = objectives(&c.grasp)[2].1;
    let (b0, bk) = c.model().weighted(&w);
    let first = maximize(&c.polytope, &b0, &bk);
    let again = maximize(&c.polytope, &b0, &bk);
    let p = c.polytope.clone();
    let bk2 = bk.clone();
    let other = std::thread::spawn(move || maximize(&p, &b0, &bk2))
        .join()
        .unwrap();
    for r in [&again, &other] {
        assert_eq!(r.value.to_bits(), first.value.to_bits());
        assert_eq!(r.bound.to_bits(), first.bound.to_bits());
        assert!(r
            .forces
            .iter()
            .zip(&first.forces)
            .all(|(a, b)| a.to_bits() == b.to_bits()));
    }
}

#[test]
fn least_norm_among_equal_optima() {
    // Whatever the set of optimal forces, no admissible force whose objective is within the
    // reported gap of the bound has a smaller norm than the reported forces (random samples
    // of the internal-force space).
    let c = case(two_rolling(0.5, false), 1.0, 30.0);
    let w = Weighting::Scale(Vec3::repeat(1.0));
    let bmodel = c.model().weighted(&w);
    let r = maximize(&c.polytope, &bmodel.0, &bmodel.1);
    let norm = |f: &[f64]| f.iter().map(|v| v * v).sum::<f64>();
    let gap = r.gap().unwrap();
    let (x0, basis) = internal_forces(&c.polytope);
    let level = r.bound - gap;
    let mut rnd = Lcg(11);
    for _ in 0..2000 {
        let mut f = x0.clone();
        for b in &basis {
            f += b * (60.0 * rnd.next() - 30.0);
        }
        let f = f.as_slice();
        if c.polytope.violation(f) > 0.0 || lambda_min_of(&bmodel, f) < level {
            continue;
        }
        assert!(
            norm(f) >= norm(&r.forces) * (1.0 - 1e-9),
            "{f:?} beats {r:?}"
        );
    }
}

#[test]
fn local_ascent_with_a_sliding_contact_improves_and_stays_admissible() {
    let c = case(shipped("gravity_held_from_below", 0.8), 0.5, 12.0);
    let w = Weighting::Scale(Vec3::repeat(1.0));
    let value = |f: &[f64]| -> Option<f64> {
        let a = c.analysis(f);
        let sliding_ok = a
            .fingers()
            .iter()
            .all(|o| o.stiffness.u_alpha_alpha.is_none_or(|u| u > 0.0));
        (sliding_ok && a.status == graspopt::model::status::Status::Ok)
            .then(|| w.objective(&a.h.unwrap()))
    };
    let objective = |f: &[f64]| -> Option<Probe> {
        let h = c.analysis(f).h?;
        Some(Probe {
            matrix: w.apply(&h),
            value: value(f),
        })
    };
    // An admissible start: the least-norm admissible forces (a constant objective makes
    // `maximize` return exactly those).
    let zeros = vec![Mat3::zeros(); c.polytope.n];
    let start = maximize(&c.polytope, &Mat3::zeros(), &zeros);
    assert_eq!(start.status, OptStatus::Optimal);
    let v0 = value(&start.forces).unwrap();
    let r = local_ascent(&c.polytope, &start.forces, 2000, objective).unwrap();
    assert!(r.value >= v0);
    assert!(r.value > v0 + 1e-6 * v0.abs(), "{v0} → {}", r.value);
    assert!(c.polytope.violation(&r.forces) <= 1e-9 * 12.0);
    assert_eq!(value(&r.forces), Some(r.value));
    // Deterministic.
    let again = local_ascent(&c.polytope, &start.forces, 2000, objective).unwrap();
    assert_eq!(again, r);
    // A start outside the polytope is refused.
    let mut bad = start.forces.clone();
    bad[0] += 1.0;
    assert!(local_ascent(&c.polytope, &bad, 100, objective).is_none());
    // A start off equilibrium by rounding-level amounts (as from another solver) is accepted,
    // and the ascent does not leave the polytope by more than the start does.
    let mut near = start.forces.clone();
    near[2] += 1e-11;
    let r = local_ascent(&c.polytope, &near, 2000, objective).unwrap();
    assert!(r.value >= value(&near).unwrap());
    assert!(c.polytope.violation(&r.forces) <= c.polytope.violation(&near).max(1e-12 * 12.0));
}

/// A random symmetric matrix with entries in [-s, s].
fn random_sym(rnd: &mut Lcg, s: f64) -> Mat3 {
    let mut m = Mat3::zeros();
    for i in 0..3 {
        for j in i..3 {
            let v = s * (2.0 * rnd.next() - 1.0);
            m[(i, j)] = v;
            m[(j, i)] = v;
        }
    }
    m
}

#[test]
fn random_objectives_on_real_polytopes_are_certified() {
    // Random affine objectives on the force polytopes of real grasps with random grip, limit
    // and friction: every answer is optimal or infeasible, and when optimal, no sampled
    // admissible force beats the certified bound and the forces are admissible.
    let mut rnd = Lcg(2026);
    let mut optimal = 0;
    for trial in 0..60 {
        let mu = 0.05 + rnd.next();
        let grasp = if trial % 2 == 0 {
            three_rolling(mu, trial % 4 == 0)
        } else {
            two_rolling(mu, trial % 3 == 0)
        };
        let grip = 0.1 + 2.0 * rnd.next();
        let limit = grip + 20.0 * rnd.next();
        let c = case(grasp, grip, limit);
        let n = c.polytope.n;
        let b0 = random_sym(&mut rnd, 10.0);
        let bk: Vec<Mat3> = (0..n).map(|_| random_sym(&mut rnd, 1.0)).collect();
        let r = maximize(&c.polytope, &b0, &bk);
        match r.status {
            OptStatus::Infeasible => continue,
            OptStatus::SolverFailed => panic!("trial {trial}: {r:?}"),
            OptStatus::Optimal => optimal += 1,
        }
        let gap = r.gap().unwrap();
        assert!(
            gap <= GAP_TOL * r.value.abs().max(1.0),
            "trial {trial}: {r:?}"
        );
        assert!(c.polytope.violation(&r.forces) <= 1e-9 * limit.max(1.0));
        let model = (b0, bk);
        assert!(
            (lambda_min_of(&model, &r.forces) - r.value).abs() <= 1e-12 * r.value.abs().max(1.0)
        );
        let (x0, basis) = internal_forces(&c.polytope);
        for _ in 0..300 {
            let mut f = x0.clone();
            for b in &basis {
                f += b * (2.0 * limit * (2.0 * rnd.next() - 1.0));
            }
            let f = f.as_slice();
            if !admissible(&c.polytope, f, limit) {
                continue;
            }
            let v = lambda_min_of(&model, f);
            assert!(
                v <= r.bound + 1e-12 * r.bound.abs().max(1.0),
                "trial {trial}: {v} at {f:?} beats the bound {}",
                r.bound
            );
        }
    }
    assert!(optimal >= 30, "{optimal} of 60 feasible");
}
