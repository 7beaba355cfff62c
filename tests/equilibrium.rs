//! Integration tests of `graspopt::forces::equilibrium`: hand-solved grasps, optimality against an
//! independent reference (KKT certificates by NNLS, LP optima and feasibility by vertex
//! enumeration), infeasible instances, malformed input and determinism.

use approx::assert_relative_eq;
use graspopt::forces::equilibrium::*;
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;
use proptest::test_runner::{RngSeed, TestCaseError, TestRunner};
use std::cell::{Cell, RefCell};

const G: f64 = 9.81;

fn contact(x: f64, y: f64, normal_angle: f64, friction: Option<f64>) -> ForceContact {
    ForceContact {
        point: Vec2::new(x, y),
        normal: Vec2::new(normal_angle.cos(), normal_angle.sin()),
        friction,
        grip: None,
        limit: None,
    }
}

/// Two side contacts at (±0.02, 0) with normals ±x.
fn side_pair(friction: Option<f64>) -> Vec<ForceContact> {
    vec![
        contact(0.02, 0.0, 0.0, friction),
        contact(-0.02, 0.0, std::f64::consts::PI, friction),
    ]
}

fn problem(
    contacts: &[ForceContact],
    weight: Vec2,
    grip: f64,
    limit: Option<f64>,
    method: AssignMethod,
) -> ForceProblem<'_> {
    ForceProblem {
        contacts,
        origin: Vec2::zeros(),
        com: Vec2::zeros(),
        weight,
        grip,
        limit,
        method,
    }
}

/// Runs an assignment and returns (outcome, forces, λ, γ).
fn run(p: &ForceProblem<'_>) -> (ForceOutcome, Vec<Vec2>, Vec<f64>, Vec<f64>) {
    let mut assigner = ForceAssigner::new();
    let mut forces = vec![Vec2::zeros(); p.contacts.len()];
    let outcome = assigner.assign(p, &mut forces);
    (
        outcome,
        forces,
        assigner.lambda().to_vec(),
        assigner.gamma().to_vec(),
    )
}

/// The caller's checks, at a tolerance 100× tighter than the caller's 1e-9.
fn assert_downstream_checks(p: &ForceProblem<'_>, forces: &[Vec2]) {
    let tol = 1e-11;
    let cross = |a: Vec2, b: Vec2| a.x * b.y - a.y * b.x;
    let mut net = -p.weight;
    let mut moment = -cross(p.com - p.origin, p.weight);
    let mut total = p.weight.norm();
    for (c, f) in p.contacts.iter().zip(forces) {
        net += f;
        moment += cross(c.point - p.origin, *f);
        total += f.norm();
        let t = Vec2::new(-c.normal.y, c.normal.x);
        let (fn_, ft) = (f.dot(&c.normal), f.dot(&t));
        match c.friction {
            Some(mu) => {
                assert!(
                    ft.abs() <= mu * fn_ + tol * f.norm(),
                    "outside cone: {ft} vs {}",
                    mu * fn_
                );
                assert!(fn_ >= -tol * f.norm());
            }
            None => assert!(ft.abs() <= tol * f.norm(), "sliding force not normal: {ft}"),
        }
        assert!(fn_ >= p.grip * (1.0 - tol), "below grip: {fn_}");
        if let Some(limit) = p.limit {
            assert!(fn_ <= limit * (1.0 + tol), "above limit: {fn_}");
        }
    }
    let residual = net.x.abs().max(net.y.abs()).max(moment.abs());
    assert!(
        residual <= tol * total.max(1.0),
        "not in equilibrium: {residual}"
    );
}

// ---------------------------------------------------------------- hand-solved grasps

#[test]
fn symmetric_squeeze_min_norm_pushes_with_grip() {
    let contacts = side_pair(Some(0.5));
    let p = problem(&contacts, Vec2::zeros(), 2.0, None, AssignMethod::MinNorm);
    let (outcome, forces, lambda, gamma) = run(&p);
    assert_eq!(outcome.status, ForceStatus::Ok);
    for i in 0..2 {
        assert_relative_eq!(lambda[i], 2.0, max_relative = 1e-12);
        assert!(gamma[i].abs() <= 1e-12);
    }
    assert_relative_eq!(forces[0].x, 2.0, max_relative = 1e-12);
    assert_relative_eq!(forces[1].x, -2.0, max_relative = 1e-12);
    assert_relative_eq!(outcome.objective, 8.0, max_relative = 1e-12);
    assert_downstream_checks(&p, &forces);
}

/// An object of mass m between two side contacts: friction carries m g evenly and
/// λ = max(grip, m g / (2 μ)) on both.
#[test]
fn held_mass_friction_carries_weight() {
    let (mu, mass) = (0.5, 0.2);
    let contacts = side_pair(Some(mu));
    let weight = Vec2::new(0.0, -mass * G);
    let needed = mass * G / (2.0 * mu);
    for grip in [0.5 * needed, 2.0 * needed] {
        for method in [AssignMethod::MinNorm, AssignMethod::MinMax] {
            let p = problem(&contacts, weight, grip, None, method);
            let (outcome, forces, lambda, gamma) = run(&p);
            assert_eq!(outcome.status, ForceStatus::Ok, "{method:?} grip {grip}");
            let expected = grip.max(needed);
            assert_relative_eq!(lambda[0], expected, max_relative = 1e-12);
            assert_relative_eq!(lambda[1], expected, max_relative = 1e-12);
            // t = (0, 1) at the right contact, (0, −1) at the left: both carry m g / 2 upwards.
            assert_relative_eq!(gamma[0], mass * G / 2.0, max_relative = 1e-12);
            assert_relative_eq!(gamma[1], -mass * G / 2.0, max_relative = 1e-12);
            // The fingers are pushed down by the object.
            assert_relative_eq!(forces[0].y, -mass * G / 2.0, max_relative = 1e-12);
            assert_downstream_checks(&p, &forces);
        }
    }
    let p = problem(
        &contacts,
        weight,
        0.1,
        Some(0.99 * needed),
        AssignMethod::MinNorm,
    );
    assert_eq!(run(&p).0.status, ForceStatus::Infeasible);
    let p = problem(
        &contacts,
        weight,
        0.1,
        Some(1.01 * needed),
        AssignMethod::MinNorm,
    );
    assert_eq!(run(&p).0.status, ForceStatus::Ok);
}

#[test]
fn sliding_contacts_have_exactly_normal_forces() {
    let contacts = side_pair(None);
    let p = problem(
        &contacts,
        Vec2::zeros(),
        1.5,
        Some(10.0),
        AssignMethod::MinNorm,
    );
    let (outcome, forces, lambda, gamma) = run(&p);
    assert_eq!(outcome.status, ForceStatus::Ok);
    assert_eq!(gamma, vec![0.0, 0.0]);
    for (c, f) in contacts.iter().zip(&forces) {
        assert_eq!(f.dot(&Vec2::new(-c.normal.y, c.normal.x)), 0.0);
    }
    assert_relative_eq!(lambda[0], 1.5, max_relative = 1e-12);
    assert_relative_eq!(lambda[1], 1.5, max_relative = 1e-12);
}

#[test]
fn sliding_contacts_cannot_hold_a_weight() {
    let contacts = side_pair(None);
    for method in [AssignMethod::MinNorm, AssignMethod::MinMax] {
        let p = problem(&contacts, Vec2::new(0.0, -0.1 * G), 1.0, None, method);
        assert_eq!(run(&p).0.status, ForceStatus::Infeasible, "{method:?}");
    }
    let contacts = vec![
        contact(0.02, 0.0, 0.0, None),
        contact(-0.02, 0.0, std::f64::consts::PI, None),
        contact(0.0, -0.02, -std::f64::consts::FRAC_PI_2, Some(0.0)),
    ];
    // A frictionless bottom contact does hold a weight above grip.
    let p = problem(
        &contacts,
        Vec2::new(0.0, -0.2 * G),
        1.0,
        Some(5.0),
        AssignMethod::MaxMargin,
    );
    let (outcome, forces, lambda, _) = run(&p);
    assert_eq!(outcome.status, ForceStatus::Ok);
    assert_relative_eq!(lambda[2], 0.2 * G, max_relative = 1e-12);
    assert!(outcome.objective.abs() <= 1e-12);
    assert_downstream_checks(&p, &forces);
}

/// Side contacts (sliding) and a bottom contact carrying the weight: every side push between grip
/// and the weight gives the same max λ (= m g), so the MinMax optimum is not unique; the least-norm
/// choice pushes the sides with exactly grip.
#[test]
fn min_max_picks_the_least_norm_optimum() {
    let mass = 0.5;
    let contacts = vec![
        contact(0.02, 0.0, 0.0, None),
        contact(-0.02, 0.0, std::f64::consts::PI, None),
        contact(0.0, -0.02, -std::f64::consts::FRAC_PI_2, Some(0.4)),
    ];
    let weight = Vec2::new(0.0, -mass * G);
    let p = problem(&contacts, weight, 1.0, None, AssignMethod::MinMax);
    let (outcome, forces, lambda, gamma) = run(&p);
    assert_eq!(outcome.status, ForceStatus::Ok);
    assert_relative_eq!(lambda[0], 1.0, max_relative = 1e-12);
    assert_relative_eq!(lambda[1], 1.0, max_relative = 1e-12);
    assert_relative_eq!(lambda[2], mass * G, max_relative = 1e-12);
    assert!(gamma[2].abs() < 1e-12);
    assert_relative_eq!(outcome.objective, mass * G, max_relative = 1e-12);
    assert_downstream_checks(&p, &forces);
}

/// Squeeze without gravity: MinMax pushes with grip; MaxMargin pushes with the limit.
#[test]
fn squeeze_min_max_and_max_margin() {
    let contacts = side_pair(Some(0.5));
    let p = problem(
        &contacts,
        Vec2::zeros(),
        1.0,
        Some(4.0),
        AssignMethod::MinMax,
    );
    let (outcome, _, lambda, _) = run(&p);
    assert_eq!(outcome.status, ForceStatus::Ok);
    assert_relative_eq!(outcome.objective, 1.0, max_relative = 1e-12);
    assert_relative_eq!(lambda[0], 1.0, max_relative = 1e-12);

    let p = problem(
        &contacts,
        Vec2::zeros(),
        1.0,
        Some(4.0),
        AssignMethod::MaxMargin,
    );
    let (outcome, forces, lambda, gamma) = run(&p);
    assert_eq!(outcome.status, ForceStatus::Ok);
    assert_relative_eq!(lambda[0], 4.0, max_relative = 1e-12);
    assert_relative_eq!(lambda[1], 4.0, max_relative = 1e-12);
    assert!(gamma[0].abs() < 1e-12 && gamma[1].abs() < 1e-12);
    assert_relative_eq!(outcome.objective, 2.0, max_relative = 1e-12);
    assert_downstream_checks(&p, &forces);
}

/// Held mass between rolling side contacts: margin μ λ − m g / 2 is largest at λ = limit.
#[test]
fn held_mass_max_margin() {
    let (mu, mass, limit) = (0.5, 0.2, 6.0);
    let contacts = side_pair(Some(mu));
    let p = problem(
        &contacts,
        Vec2::new(0.0, -mass * G),
        1.0,
        Some(limit),
        AssignMethod::MaxMargin,
    );
    let (outcome, forces, lambda, gamma) = run(&p);
    assert_eq!(outcome.status, ForceStatus::Ok);
    assert_relative_eq!(lambda[0], limit, max_relative = 1e-12);
    assert_relative_eq!(gamma[0], mass * G / 2.0, max_relative = 1e-12);
    assert_relative_eq!(
        outcome.objective,
        mu * limit - mass * G / 2.0,
        max_relative = 1e-12
    );
    assert_downstream_checks(&p, &forces);
}

/// Sliding sides and a rolling bottom contact: the margin only involves the bottom contact
/// (μ m g), so the side pushes are free; the least-norm answer uses grip there.
#[test]
fn max_margin_picks_the_least_norm_optimum() {
    let (mu, mass) = (0.4, 0.5);
    let contacts = vec![
        contact(0.02, 0.0, 0.0, None),
        contact(-0.02, 0.0, std::f64::consts::PI, None),
        contact(0.0, -0.02, -std::f64::consts::FRAC_PI_2, Some(mu)),
    ];
    let p = problem(
        &contacts,
        Vec2::new(0.0, -mass * G),
        1.0,
        Some(20.0),
        AssignMethod::MaxMargin,
    );
    let (outcome, forces, lambda, _) = run(&p);
    assert_eq!(outcome.status, ForceStatus::Ok);
    assert_relative_eq!(lambda[0], 1.0, max_relative = 1e-12);
    assert_relative_eq!(lambda[1], 1.0, max_relative = 1e-12);
    assert_relative_eq!(outcome.objective, mu * mass * G, max_relative = 1e-12);
    assert_downstream_checks(&p, &forces);
}

#[test]
fn limit_below_grip_is_infeasible() {
    let contacts = side_pair(Some(0.5));
    let p = problem(
        &contacts,
        Vec2::zeros(),
        2.0,
        Some(1.0),
        AssignMethod::MinNorm,
    );
    assert_eq!(run(&p).0.status, ForceStatus::Infeasible);
}

#[test]
fn malformed_input_fails_without_panic() {
    let mut contacts = side_pair(Some(0.5));
    contacts[1].point.x = f64::NAN;
    let p = problem(&contacts, Vec2::zeros(), 1.0, None, AssignMethod::MinNorm);
    assert_eq!(
        p.validate(),
        Err(ForceInputError::NonFiniteContact { contact: 1 })
    );
    let (outcome, forces, lambda, _) = run(&p);
    assert_eq!(outcome.status, ForceStatus::NumericalFailure);
    assert!(outcome.objective.is_nan() && forces[0].x.is_nan() && lambda[0].is_nan());

    let contacts = side_pair(Some(0.5));
    let p = problem(
        &contacts,
        Vec2::new(f64::INFINITY, 0.0),
        1.0,
        None,
        AssignMethod::MinNorm,
    );
    assert_eq!(run(&p).0.status, ForceStatus::NumericalFailure);
    let p = problem(&[], Vec2::zeros(), 1.0, None, AssignMethod::MinNorm);
    assert_eq!(p.validate(), Err(ForceInputError::NoContacts));
    assert_eq!(run(&p).0.status, ForceStatus::NumericalFailure);

    let p = problem(&contacts, Vec2::zeros(), 1.0, None, AssignMethod::MinNorm);
    let mut short = vec![Vec2::zeros(); 1];
    let outcome = ForceAssigner::new().assign(&p, &mut short);
    assert_eq!(outcome.status, ForceStatus::NumericalFailure);
}

#[test]
fn max_margin_without_limit_is_not_ok() {
    let contacts = side_pair(Some(0.5));
    let p = problem(&contacts, Vec2::zeros(), 1.0, None, AssignMethod::MaxMargin);
    assert_eq!(run(&p).0.status, ForceStatus::NumericalFailure);
}

// ---------------------------------------------------------------- independent reference

/// The problem written independently in natural units: variables λ_0..λ_{n−1}, then γ of each
/// rolling contact, then (LPs) τ. Equalities `e x = eb` (force, moment about the origin) and
/// inequalities `g x ≤ h`.
struct Reference {
    vars: usize,
    e: DMatrix<f64>,
    eb: DVector<f64>,
    g: Vec<Vec<f64>>,
    h: Vec<f64>,
}

impl Reference {
    fn new(p: &ForceProblem<'_>, with_tau: bool) -> Self {
        let n = p.contacts.len();
        let rolling: Vec<(usize, f64)> = p
            .contacts
            .iter()
            .enumerate()
            .filter_map(|(i, c)| c.friction.map(|mu| (i, mu)))
            .collect();
        let vars = n + rolling.len() + usize::from(with_tau);
        let cross = |a: Vec2, b: Vec2| a.x * b.y - a.y * b.x;
        let mut e = DMatrix::zeros(3, vars);
        for (i, c) in p.contacts.iter().enumerate() {
            let r = c.point - p.origin;
            // c_i = −λ n + γ t
            e[(0, i)] = -c.normal.x;
            e[(1, i)] = -c.normal.y;
            e[(2, i)] = -cross(r, c.normal);
        }
        for (k, &(i, _)) in rolling.iter().enumerate() {
            let c = &p.contacts[i];
            let t = Vec2::new(-c.normal.y, c.normal.x);
            e[(0, n + k)] = t.x;
            e[(1, n + k)] = t.y;
            e[(2, n + k)] = cross(c.point - p.origin, t);
        }
        let w = p.weight;
        let eb = DVector::from_vec(vec![-w.x, -w.y, -cross(p.com - p.origin, w)]);
        let mut reference = Self {
            vars,
            e,
            eb,
            g: Vec::new(),
            h: Vec::new(),
        };
        for i in 0..n {
            reference.row(&[(i, -1.0)], -p.grip);
        }
        for (k, &(i, mu)) in rolling.iter().enumerate() {
            reference.row(&[(n + k, 1.0), (i, -mu)], 0.0);
            reference.row(&[(n + k, -1.0), (i, -mu)], 0.0);
        }
        if let Some(limit) = p.limit {
            for i in 0..n {
                reference.row(&[(i, 1.0)], limit);
            }
        }
        reference
    }

    fn row(&mut self, entries: &[(usize, f64)], rhs: f64) {
        let mut row = vec![0.0; self.vars];
        for &(j, v) in entries {
            row[j] += v;
        }
        self.g.push(row);
        self.h.push(rhs);
    }

    /// The `max_margin` LP on a reference made `with_tau`: adds the rows τ ≤ μ λ − |γ| of every
    /// rolling contact and τ ≥ 0, and returns the cost `c` (minimise `c·x`, that is maximise τ).
    fn max_margin_objective(&mut self, p: &ForceProblem<'_>) -> Vec<f64> {
        let tau = self.vars - 1;
        let mut c = vec![0.0; self.vars];
        c[tau] = -1.0;
        let mut k = p.contacts.len();
        for (i, contact) in p.contacts.iter().enumerate() {
            if let Some(mu) = contact.friction {
                self.row(&[(tau, 1.0), (k, 1.0), (i, -mu)], 0.0);
                self.row(&[(tau, 1.0), (k, -1.0), (i, -mu)], 0.0);
                k += 1;
            }
        }
        self.row(&[(tau, -1.0)], 0.0);
        c
    }

    fn slack(&self, j: usize, x: &[f64]) -> f64 {
        self.h[j] - self.g[j].iter().zip(x).map(|(a, b)| a * b).sum::<f64>()
    }

    /// Certifies that `x` minimises ½‖x‖²: primal feasibility (to `tol` relative), and
    /// stationarity `x + Eᵀν + G_Aᵀw = 0` with `w ≥ 0` on the rows active to 100 `tol`, found by
    /// NNLS. Returns the relative stationarity residual.
    fn least_norm_kkt_residual(&self, x: &[f64], tol: f64) -> f64 {
        let scale = x.iter().fold(1.0_f64, |m, v| m.max(v.abs()));
        let eq = &self.e * DVector::from_column_slice(x) - &self.eb;
        assert!(eq.amax() <= tol * scale, "equality residual {}", eq.amax());
        let active: Vec<usize> = (0..self.g.len())
            .filter(|&j| {
                let s = self.slack(j, x);
                assert!(
                    s >= -tol * scale.max(self.h[j].abs()),
                    "row {j} violated by {s}"
                );
                s <= 100.0 * tol * scale.max(self.h[j].abs())
            })
            .collect();
        // Columns: Eᵀ, −Eᵀ (free ν as a difference of non-negatives), G_Aᵀ.
        let cols = 6 + active.len();
        let mut a = DMatrix::zeros(self.vars, cols);
        for k in 0..3 {
            for v in 0..self.vars {
                a[(v, k)] = self.e[(k, v)];
                a[(v, 3 + k)] = -self.e[(k, v)];
            }
        }
        for (c, &j) in active.iter().enumerate() {
            for v in 0..self.vars {
                a[(v, 6 + c)] = self.g[j][v];
            }
        }
        let d = -DVector::from_column_slice(x);
        let y = nnls(&a, &d);
        (&a * y - d).norm() / scale
    }

    /// Minimum of `c·x` by vertex enumeration (`None`: infeasible). Vertices are the feasible
    /// solutions of `E x = eb` plus `vars − rank E` inequality rows held tight with a nonsingular
    /// system. Requires a pointed feasible set (true for these problems).
    fn lp_min(&self, c: &[f64]) -> Option<(f64, Vec<f64>)> {
        // The linearly independent rows of E (Gram–Schmidt); the others are checked at the end.
        let mut basis: Vec<DVector<f64>> = Vec::new();
        let mut eq_rows = Vec::new();
        for k in 0..3 {
            let row = self.e.row(k).transpose();
            let mut v = row.clone();
            for q in &basis {
                v -= q * q.dot(&v);
            }
            if v.norm() > 1e-9 * row.norm().max(1e-300) {
                basis.push(v.normalize());
                eq_rows.push((row.iter().copied().collect::<Vec<f64>>(), self.eb[k]));
            }
        }
        let need = self.vars.checked_sub(eq_rows.len())?;
        let m = self.g.len();
        let mut best: Option<(f64, Vec<f64>)> = None;
        let mut mat = vec![0.0; self.vars * self.vars];
        let mut rhs = vec![0.0; self.vars];
        for subset in combinations(m, need) {
            let rows = eq_rows.iter().map(|(r, b)| (r.as_slice(), *b));
            let rows = rows.chain(subset.iter().map(|&j| (self.g[j].as_slice(), self.h[j])));
            for (k, (row, b)) in rows.enumerate() {
                mat[k * self.vars..(k + 1) * self.vars].copy_from_slice(row);
                rhs[k] = b;
            }
            if !solve_square(&mut mat, &mut rhs, self.vars) {
                continue;
            }
            let x = &rhs;
            // Each row to 1e-9 of the size of its own terms (a margin of 1e9 N beside pushes
            // of 1 N must not widen the equilibrium's tolerance).
            let terms = |row: &[f64], b: f64| {
                row.iter()
                    .zip(x)
                    .fold(b.abs().max(1.0), |m, (a, v)| m + (a * v).abs())
            };
            let eq = &self.e * DVector::from_column_slice(x) - &self.eb;
            let row = |k: usize| self.e.row(k).iter().copied().collect::<Vec<f64>>();
            if (0..3).any(|k| eq[k].abs() > 1e-9 * terms(&row(k), self.eb[k])) {
                continue;
            }
            if (0..m).any(|j| self.slack(j, x) < -1e-9 * terms(&self.g[j], self.h[j])) {
                continue;
            }
            let value: f64 = c.iter().zip(x).map(|(a, b)| a * b).sum();
            if best.as_ref().is_none_or(|(v, _)| value < *v) {
                best = Some((value, x.clone()));
            }
        }
        best
    }
}

/// Gaussian elimination with partial pivoting of the row-major `n × n` system; the solution
/// replaces `rhs`. `false` if the matrix is (numerically) singular. Rows, then columns, are
/// first scaled to a largest entry of 1, so that the singularity test does not depend on the
/// units of a row or a variable (a friction row with μ = 1e9 beside moment arms of 1e-2).
fn solve_square(mat: &mut [f64], rhs: &mut [f64], n: usize) -> bool {
    for row in 0..n {
        let size = mat[row * n..(row + 1) * n]
            .iter()
            .fold(0.0_f64, |m, v| m.max(v.abs()));
        if size == 0.0 {
            return false;
        }
        mat[row * n..(row + 1) * n]
            .iter_mut()
            .for_each(|v| *v /= size);
        rhs[row] /= size;
    }
    let mut columns = vec![0.0_f64; n];
    for (col, c) in columns.iter_mut().enumerate() {
        *c = (0..n).fold(0.0_f64, |m, row| m.max(mat[row * n + col].abs()));
        if *c == 0.0 {
            return false;
        }
        (0..n).for_each(|row| mat[row * n + col] /= *c);
    }
    if !eliminate(mat, rhs, n) {
        return false;
    }
    rhs.iter_mut().zip(&columns).for_each(|(x, c)| *x /= c);
    true
}

/// [`solve_square`] on the scaled system.
fn eliminate(mat: &mut [f64], rhs: &mut [f64], n: usize) -> bool {
    let size = mat.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    for col in 0..n {
        let pivot = (col..n)
            .max_by(|&a, &b| mat[a * n + col].abs().total_cmp(&mat[b * n + col].abs()))
            .unwrap();
        if mat[pivot * n + col].abs() <= 1e-10 * size {
            return false;
        }
        if pivot != col {
            for k in 0..n {
                mat.swap(pivot * n + k, col * n + k);
            }
            rhs.swap(pivot, col);
        }
        for row in col + 1..n {
            let factor = mat[row * n + col] / mat[col * n + col];
            for k in col..n {
                mat[row * n + k] -= factor * mat[col * n + k];
            }
            rhs[row] -= factor * rhs[col];
        }
    }
    for col in (0..n).rev() {
        let tail: f64 = (col + 1..n).map(|k| mat[col * n + k] * rhs[k]).sum();
        rhs[col] = (rhs[col] - tail) / mat[col * n + col];
    }
    true
}

fn combinations(m: usize, k: usize) -> Vec<Vec<usize>> {
    let mut out = Vec::new();
    let mut current = Vec::with_capacity(k);
    fn recurse(
        start: usize,
        m: usize,
        k: usize,
        current: &mut Vec<usize>,
        out: &mut Vec<Vec<usize>>,
    ) {
        if current.len() == k {
            out.push(current.clone());
            return;
        }
        for j in start..m {
            if m - j < k - current.len() {
                break;
            }
            current.push(j);
            recurse(j + 1, m, k, current, out);
            current.pop();
        }
    }
    recurse(0, m, k, &mut current, &mut out);
    out
}

fn binomial(m: usize, k: usize) -> usize {
    (0..k.min(m)).fold(1, |acc, i| acc * (m - i) / (i + 1))
}

/// Lawson–Hanson non-negative least squares: `min ‖A y − d‖` subject to `y ≥ 0`.
fn nnls(a: &DMatrix<f64>, d: &DVector<f64>) -> DVector<f64> {
    let cols = a.ncols();
    let mut y = DVector::zeros(cols);
    let mut passive = vec![false; cols];
    let tol = 1e-12 * a.amax().max(1.0) * d.amax().max(1.0);
    let solve_passive = |passive: &[bool]| -> DVector<f64> {
        let idx: Vec<usize> = (0..cols).filter(|&j| passive[j]).collect();
        let sub = a.select_columns(&idx);
        let z = sub.svd(true, true).solve(d, 1e-13).expect("svd solve");
        let mut full = DVector::zeros(cols);
        for (k, &j) in idx.iter().enumerate() {
            full[j] = z[k];
        }
        full
    };
    for _ in 0..(3 * cols + 10) {
        let w = a.transpose() * (d - a * &y);
        let candidate = (0..cols)
            .filter(|&j| !passive[j])
            .max_by(|&i, &j| w[i].total_cmp(&w[j]));
        match candidate {
            Some(j) if w[j] > tol => passive[j] = true,
            _ => break,
        }
        loop {
            let s = solve_passive(&passive);
            if (0..cols).filter(|&j| passive[j]).all(|j| s[j] > 0.0) {
                y = s;
                break;
            }
            let alpha = (0..cols)
                .filter(|&j| passive[j] && s[j] <= 0.0)
                .map(|j| y[j] / (y[j] - s[j]))
                .fold(f64::INFINITY, f64::min);
            y += (s - &y) * alpha;
            for j in 0..cols {
                if passive[j] && y[j] <= 1e-15 {
                    passive[j] = false;
                    y[j] = 0.0;
                }
            }
        }
    }
    y
}

// ---------------------------------------------------------------- random problems

/// Owned data of a random problem.
#[derive(Clone, Debug)]
struct Instance {
    contacts: Vec<ForceContact>,
    origin: Vec2,
    com: Vec2,
    weight: Vec2,
    grip: f64,
    limit: Option<f64>,
}

/// A random problem with `n` contacts on a circle (centre within 0.1 m of the origin, radius
/// 1–5 cm), normals within 0.6 rad of the radial direction, 60% of them rolling (μ in
/// 0.1–1); gravity on half of the problems (0.05–1 kg), the centre of mass within 0.3 radii of
/// the centre, the moment origin at the centre or anywhere within 0.2 m; grip 0.5–5 N and on
/// 40% of the problems a limit of 1–20 grips.
fn instance(n: std::ops::RangeInclusive<usize>) -> impl Strategy<Value = Instance> {
    let draw = (
        0.0..std::f64::consts::TAU,
        -0.6..0.6f64,
        prop::option::weighted(0.6, 0.1..1.0f64),
    );
    (
        (-0.1..0.1f64, -0.1..0.1f64, 0.01..0.05f64),
        prop::collection::vec(draw, n),
        prop::option::weighted(0.5, 0.05..1.0f64),
        (-1.0..1.0f64, -1.0..1.0f64),
        prop::option::weighted(0.5, (-0.2..0.2f64, -0.2..0.2f64)),
        0.5..5.0f64,
        prop::option::weighted(0.4, 1.0..20.0f64),
    )
        .prop_map(
            |((cx, cy, radius), contacts, mass, (ox, oy), origin, grip, limit)| {
                let centre = Vec2::new(cx, cy);
                let contacts = contacts
                    .into_iter()
                    .map(|(theta, tilt, friction)| {
                        let p = centre + radius * Vec2::new(theta.cos(), theta.sin());
                        contact(p.x, p.y, theta + tilt, friction)
                    })
                    .collect();
                Instance {
                    contacts,
                    origin: origin.map_or(centre, |(x, y)| Vec2::new(x, y)),
                    com: centre + 0.3 * radius * Vec2::new(ox, oy),
                    weight: mass.map_or(Vec2::zeros(), |m| Vec2::new(0.0, -m * G)),
                    grip,
                    limit: limit.map(|k| grip * k),
                }
            },
        )
}

/// A proptest runner with a fixed seed, `cases` cases and at most `rejects` rejected draws,
/// for the properties below that also count their cases (and so are written with
/// `TestRunner::run` rather than `proptest!`).
fn runner(cases: u32, rejects: u32, seed: u64) -> TestRunner {
    TestRunner::new(ProptestConfig {
        cases,
        max_global_rejects: rejects,
        rng_seed: RngSeed::Fixed(seed),
        failure_persistence: None,
        ..ProptestConfig::default()
    })
}

/// Runs a property, panicking with proptest's (shrunk) failing case.
fn check<S: Strategy>(
    mut runner: TestRunner,
    strategy: &S,
    test: impl Fn(S::Value) -> Result<(), TestCaseError>,
) where
    S::Value: std::fmt::Debug,
{
    if let Err(e) = runner.run(strategy, test) {
        panic!("{e}");
    }
}

impl Instance {
    fn problem(&self, method: AssignMethod) -> ForceProblem<'_> {
        ForceProblem {
            contacts: &self.contacts,
            origin: self.origin,
            com: self.com,
            weight: self.weight,
            grip: self.grip,
            limit: self.limit,
            method,
        }
    }
}

/// λ, then γ of each rolling contact, from an assignment.
fn variables(p: &ForceProblem<'_>, lambda: &[f64], gamma: &[f64]) -> Vec<f64> {
    let mut x = lambda.to_vec();
    x.extend(
        p.contacts
            .iter()
            .zip(gamma)
            .filter(|(c, _)| c.friction.is_some())
            .map(|(_, g)| *g),
    );
    x
}

/// MinNorm on random problems: every `Ok` answer passes the caller's checks and a KKT certificate
/// of the reference; for n ≤ 4 the Ok/Infeasible verdict agrees with vertex enumeration.
#[test]
fn min_norm_is_optimal_on_random_problems() {
    let assigner = RefCell::new(ForceAssigner::new());
    let (feasible, infeasible) = (Cell::new(0), Cell::new(0));
    check(runner(600, 0, 0x5eed_0001), &instance(2..=5), |inst| {
        let mut assigner = assigner.borrow_mut();
        let n = inst.contacts.len();
        let p = inst.problem(AssignMethod::MinNorm);
        let mut forces = vec![Vec2::zeros(); n];
        let outcome = assigner.assign(&p, &mut forces);
        let reference = Reference::new(&p, false);
        if n <= 4 {
            let zero = vec![0.0; reference.vars];
            let reachable = reference.lp_min(&zero).is_some();
            assert_eq!(
                outcome.status == ForceStatus::Ok,
                reachable,
                "{:?}",
                outcome.status
            );
        }
        match outcome.status {
            ForceStatus::Ok => {
                feasible.set(feasible.get() + 1);
                assert_downstream_checks(&p, &forces);
                let x = variables(&p, assigner.lambda(), assigner.gamma());
                let residual = reference.least_norm_kkt_residual(&x, 1e-9);
                assert!(residual <= 1e-6, "KKT residual {residual}");
                let norm2: f64 = x.iter().map(|v| v * v).sum();
                assert_relative_eq!(outcome.objective, norm2, max_relative = 1e-12);
            }
            ForceStatus::Infeasible => infeasible.set(infeasible.get() + 1),
            ForceStatus::NumericalFailure => panic!("numerical failure"),
            other => panic!("unexpected status {other:?}"),
        }
        Ok(())
    });
    let (feasible, infeasible) = (feasible.get(), infeasible.get());
    assert!(feasible >= 100, "only {feasible} feasible problems");
    assert!(infeasible >= 50, "only {infeasible} infeasible problems");
}

/// The LP methods on random problems: the objective equals the vertex-enumeration optimum, and
/// the answer is the least-norm point of the optimal set (KKT certificate of the QP with the
/// objective bounded by the optimum).
#[test]
fn lp_methods_are_optimal_and_least_norm_on_random_problems() {
    let assigner = RefCell::new(ForceAssigner::new());
    let checked = Cell::new([0usize; 2]);
    // A MaxMargin problem gets a limit of 1.5–20 grips, and a rolling first contact (μ in
    // 0.1–1) if it has none.
    let strategy = (
        instance(2..=4),
        prop_oneof![Just(AssignMethod::MinMax), Just(AssignMethod::MaxMargin)],
        1.5..20.0f64,
        0.1..1.0f64,
    );
    check(
        runner(900, 0, 0x5eed_0002),
        &strategy,
        |(mut inst, method, limit, mu)| {
            let mut assigner = assigner.borrow_mut();
            let n = inst.contacts.len();
            if method == AssignMethod::MaxMargin {
                inst.limit = Some(inst.grip * limit);
                if inst.contacts.iter().all(|c| c.friction.is_none()) {
                    inst.contacts[0].friction = Some(mu);
                }
            }
            let p = inst.problem(method);
            let mut forces = vec![Vec2::zeros(); n];
            let outcome = assigner.assign(&p, &mut forces);
            let has_rolling = p.contacts.iter().any(|c| c.friction.is_some());
            let mut lp = Reference::new(&p, true);
            let tau = lp.vars - 1;
            let mut c = vec![0.0; lp.vars];
            match method {
                AssignMethod::MinMax => {
                    c[tau] = 1.0;
                    for i in 0..n {
                        lp.row(&[(i, 1.0), (tau, -1.0)], 0.0);
                    }
                }
                _ => c = lp.max_margin_objective(&p),
            }
            if binomial(lp.g.len(), lp.vars.saturating_sub(3)) > 20_000 {
                return Ok(());
            }
            let optimum = lp.lp_min(&c);
            if method == AssignMethod::MaxMargin && !has_rolling {
                assert_ne!(outcome.status, ForceStatus::Ok);
                return Ok(());
            }
            let Some((value, _)) = optimum else {
                assert_eq!(outcome.status, ForceStatus::Infeasible, "{method:?}");
                return Ok(());
            };
            assert_eq!(outcome.status, ForceStatus::Ok, "{method:?}");
            assert_downstream_checks(&p, &forces);
            let optimum = if method == AssignMethod::MinMax {
                value
            } else {
                -value
            };
            // The optimum is certified exactly (see the module documentation), so far tighter than
            // the required 1e-6.
            assert!(
                (outcome.objective - optimum).abs() <= 1e-9 * optimum.abs().max(1.0),
                "{method:?}: objective {} vs optimum {optimum}",
                outcome.objective
            );
            // Least norm among the optima: the QP with the objective bounded by the optimum.
            let mut stage2 = Reference::new(&p, false);
            let mut k = n;
            for (i, contact) in p.contacts.iter().enumerate() {
                if method == AssignMethod::MinMax {
                    stage2.row(&[(i, 1.0)], optimum);
                } else if let Some(mu) = contact.friction {
                    stage2.row(&[(k, 1.0), (i, -mu)], -optimum);
                    stage2.row(&[(k, -1.0), (i, -mu)], -optimum);
                    k += 1;
                }
            }
            let x = variables(&p, assigner.lambda(), assigner.gamma());
            let residual = stage2.least_norm_kkt_residual(&x, 1e-8);
            assert!(residual <= 1e-6, "{method:?}: KKT residual {residual}");
            let mut counts = checked.get();
            counts[usize::from(method == AssignMethod::MaxMargin)] += 1;
            checked.set(counts);
            Ok(())
        },
    );
    let checked = checked.get();
    assert!(checked[0] >= 50 && checked[1] >= 50, "checked {checked:?}");
}

/// A limit just below the smallest feasible max λ (found by vertex enumeration) is infeasible for
/// every method; just above it, feasible.
///
/// 40 instances are checked; the instances that need no finite push or have no rolling contact
/// are rejected and redrawn, at most 260 times (300 draws in all).
#[test]
fn limit_below_the_needed_push_is_infeasible() {
    check(
        runner(40, 260, 0x5eed_0003),
        &instance(2..=4),
        |mut inst| {
            let n = inst.contacts.len();
            inst.limit = None;
            let p = inst.problem(AssignMethod::MinMax);
            let mut lp = Reference::new(&p, true);
            let tau = lp.vars - 1;
            for i in 0..n {
                lp.row(&[(i, 1.0), (tau, -1.0)], 0.0);
            }
            let mut c = vec![0.0; lp.vars];
            c[tau] = 1.0;
            let needed = lp.lp_min(&c).map(|(needed, _)| needed);
            prop_assume!(needed.is_some(), "no feasible push");
            prop_assume!(
                p.contacts.iter().any(|c| c.friction.is_some()),
                "no rolling contact"
            );
            let needed = needed.unwrap();
            for method in [
                AssignMethod::MinNorm,
                AssignMethod::MinMax,
                AssignMethod::MaxMargin,
            ] {
                inst.limit = Some(needed * (1.0 - 1e-6));
                let status = run(&inst.problem(method)).0.status;
                assert_eq!(status, ForceStatus::Infeasible, "{method:?} below");
                inst.limit = Some(needed * (1.0 + 1e-6));
                let status = run(&inst.problem(method)).0.status;
                assert_eq!(status, ForceStatus::Ok, "{method:?} above");
            }
            Ok(())
        },
    );
}

/// The answer depends only on the problem: a smooth sweep solved by one assigner (which reuses
/// solvers and active sets) gives bit-identical forces to a fresh assigner per point, with the
/// friction coefficients of 0.3–0.6 and those times 10, 10³, 10⁵ (where the remembered active
/// sets are still tried) and 10⁷ (where they are not).
#[test]
fn answers_do_not_depend_on_history() {
    let mut sweeping = ForceAssigner::new();
    for (method, scale) in [
        AssignMethod::MinNorm,
        AssignMethod::MinMax,
        AssignMethod::MaxMargin,
    ]
    .into_iter()
    .flat_map(|m| [1.0, 10.0, 1e3, 1e5, 1e7].map(|k| (m, k)))
    {
        for step in 0..60 {
            let tilt = 0.1 - 0.005 * step as f64;
            let contacts = vec![
                contact(0.02, 0.0, tilt, Some(0.6 * scale)),
                contact(-0.02, 0.0, std::f64::consts::PI + 0.05, Some(0.6 * scale)),
                contact(0.0, -0.02, -std::f64::consts::FRAC_PI_2, None),
                contact(
                    0.0,
                    0.02,
                    std::f64::consts::FRAC_PI_2 + 0.1,
                    Some(0.3 * scale),
                ),
            ];
            let p = ForceProblem {
                contacts: &contacts,
                origin: Vec2::new(0.01, 0.0),
                com: Vec2::new(0.001 * step as f64, 0.0),
                weight: Vec2::new(0.0, -0.3 * G),
                grip: 1.0,
                limit: Some(15.0),
                method,
            };
            let mut swept = vec![Vec2::zeros(); 4];
            let a = sweeping.assign(&p, &mut swept);
            let (b, fresh, _, _) = run(&p);
            assert_eq!(a.status, b.status, "{method:?} μ × {scale} step {step}");
            assert_eq!(
                a.status,
                ForceStatus::Ok,
                "{method:?} μ × {scale} step {step}"
            );
            assert_eq!(
                a.objective.to_bits(),
                b.objective.to_bits(),
                "{method:?} μ × {scale} step {step}"
            );
            for (f, g) in swept.iter().zip(&fresh) {
                assert_eq!(
                    (f.x.to_bits(), f.y.to_bits()),
                    (g.x.to_bits(), g.y.to_bits()),
                    "{method:?} μ × {scale} step {step}"
                );
            }
        }
    }
}

/// Friction coefficients far above 1 are scaled out of the friction rows and the margin, so
/// that each answer comes from its problem alone. Two families, each solved in order by one
/// assigner and point by point by fresh ones, must agree bit for bit, with no numerical failure:
/// the squeeze of `side_pair` with μ from 1e3 to 1e9 and 0–3 kg held, and random problems whose
/// rolling contacts have μ = 10^k (k from −1 to 9, per contact). `MaxMargin` answers are also
/// held to the vertex-enumeration optimum. Before the scaling, `MaxMargin` on the squeeze at
/// μ = 1e7 and 1 kg was `Ok` after μ = 1e5 and a numerical failure alone.
#[test]
fn high_friction_answers_do_not_depend_on_history() {
    let methods = [
        AssignMethod::MinNorm,
        AssignMethod::MinMax,
        AssignMethod::MaxMargin,
    ];
    let compare = |sweeping: &mut ForceAssigner, p: &ForceProblem<'_>, what: &str| {
        let mut swept = vec![Vec2::zeros(); p.contacts.len()];
        let a = sweeping.assign(p, &mut swept);
        let (b, fresh, _, _) = run(p);
        assert_eq!(a.status, b.status, "{what}");
        assert_ne!(b.status, ForceStatus::NumericalFailure, "{what}");
        assert_eq!(a.objective.to_bits(), b.objective.to_bits(), "{what}");
        for (f, g) in swept.iter().zip(&fresh) {
            assert_eq!(
                (f.x.to_bits(), f.y.to_bits()),
                (g.x.to_bits(), g.y.to_bits()),
                "{what}"
            );
        }
        if b.status == ForceStatus::Ok {
            assert_downstream_checks(p, &fresh);
        }
        b
    };
    for method in methods {
        let mut sweeping = ForceAssigner::new();
        for mass in [0.0, 0.3, 1.0, 3.0] {
            for mu in [1e3, 3e3, 1e4, 3e4, 1e5, 3e5, 1e6, 3e6, 1e7, 3e7, 1e8, 1e9] {
                let contacts = side_pair(Some(mu));
                let p = problem(
                    &contacts,
                    Vec2::new(0.0, -mass * G),
                    1.0,
                    Some(50.0),
                    method,
                );
                let outcome = compare(&mut sweeping, &p, &format!("{method:?} μ {mu:e} m {mass}"));
                assert_eq!(
                    outcome.status,
                    ForceStatus::Ok,
                    "{method:?} μ {mu:e} m {mass}"
                );
            }
        }
    }
    let sweeping = RefCell::new(ForceAssigner::new());
    let optimal = [Cell::new(0), Cell::new(0)];
    let strategy = (
        instance(2..=4),
        prop::collection::vec(-1..=9i32, 4),
        prop_oneof![
            Just(AssignMethod::MinNorm),
            Just(AssignMethod::MinMax),
            Just(AssignMethod::MaxMargin)
        ],
        1.5..20.0f64,
    );
    check(
        runner(600, 0, 0x5eed_0005),
        &strategy,
        |(mut inst, exponents, method, limit)| {
            for (c, k) in inst.contacts.iter_mut().zip(&exponents) {
                c.friction = c.friction.map(|mu| mu * 10f64.powi(*k));
            }
            if method == AssignMethod::MaxMargin {
                inst.limit = Some(inst.grip * limit);
                if inst.contacts.iter().all(|c| c.friction.is_none()) {
                    inst.contacts[0].friction = Some(10f64.powi(exponents[0]));
                }
            }
            let p = inst.problem(method);
            let outcome = compare(
                &mut sweeping.borrow_mut(),
                &p,
                &format!("{method:?} {inst:?}"),
            );
            if method != AssignMethod::MaxMargin {
                return Ok(());
            }
            let mut lp = Reference::new(&p, true);
            let c = lp.max_margin_objective(&p);
            if binomial(lp.g.len(), lp.vars.saturating_sub(3)) > 20_000 {
                return Ok(());
            }
            match lp.lp_min(&c) {
                None => assert_eq!(outcome.status, ForceStatus::Infeasible),
                Some((value, _)) => {
                    assert_eq!(outcome.status, ForceStatus::Ok);
                    // Up to HISTORY_FREE_FRICTION the optimum is certified exactly; above it the
                    // answer may be the relaxed one, within LP_OPTIMUM_SLACK (plus the LP's gap).
                    let largest = p
                        .contacts
                        .iter()
                        .filter_map(|c| c.friction)
                        .fold(0.0, f64::max);
                    let tol = if largest <= HISTORY_FREE_FRICTION {
                        1e-9
                    } else {
                        2.0 * LP_OPTIMUM_SLACK
                    };
                    assert!(
                        (outcome.objective + value).abs() <= tol * value.abs().max(1.0),
                        "objective {} vs optimum {}",
                        outcome.objective,
                        -value
                    );
                    optimal[usize::from(largest > HISTORY_FREE_FRICTION)]
                        .set(optimal[usize::from(largest > HISTORY_FREE_FRICTION)].get() + 1);
                }
            }
            Ok(())
        },
    );
    let optimal = optimal.map(|c| c.get());
    assert!(
        optimal[0] >= 20 && optimal[1] >= 20,
        "optima checked (up to and above HISTORY_FREE_FRICTION): {optimal:?}"
    );
}

// ---------------------------------------------------------------- arbitrary input

fn arbitrary_contact() -> impl Strategy<Value = ForceContact> {
    (
        -1.0..1.0f64,
        -1.0..1.0f64,
        0.0..std::f64::consts::TAU,
        prop::option::of(0.0..2.0f64),
    )
        .prop_map(|(x, y, angle, friction)| contact(x, y, angle, friction))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, rng_seed: RngSeed::Fixed(0x6571_7569), ..ProptestConfig::default() })]
    /// Arbitrary problems never panic, never fail numerically, and every Ok answer passes the
    /// caller's checks.
    #[test]
    fn arbitrary_problems_are_ok_or_infeasible(
        contacts in prop::collection::vec(arbitrary_contact(), 1..6),
        weight in (-20.0..20.0f64, -20.0..20.0f64),
        com in (-1.0..1.0f64, -1.0..1.0f64),
        grip in 0.0..10.0f64,
        limit in prop::option::of(0.0..50.0f64),
        method in prop_oneof![Just(AssignMethod::MinNorm), Just(AssignMethod::MinMax), Just(AssignMethod::MaxMargin)],
    ) {
        let has_rolling = contacts.iter().any(|c| c.friction.is_some());
        let limit = if method == AssignMethod::MaxMargin { Some(limit.unwrap_or(30.0)) } else { limit };
        let p = ForceProblem {
            contacts: &contacts,
            origin: Vec2::zeros(),
            com: Vec2::new(com.0, com.1),
            weight: Vec2::new(weight.0, weight.1),
            grip,
            limit,
            method,
        };
        let (outcome, forces, _, _) = run(&p);
        match outcome.status {
            ForceStatus::Ok => assert_downstream_checks(&p, &forces),
            ForceStatus::Infeasible => {}
            ForceStatus::NumericalFailure => {
                prop_assert!(method == AssignMethod::MaxMargin && !has_rolling, "numerical failure");
            }
            other => prop_assert!(false, "unexpected status {:?}", other),
        }
    }
}
