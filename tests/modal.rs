//! The object's mass matrix and the modal eigenproblem `H v = μ M v` (graspopt::analysis::modal):
//! M against the kinetic energy of a moving discretised body by finite differences, and the
//! frame invariance of μ (while λ_min changes) on constructed matrices and on real grasps.

use graspopt::analysis::modal::{modal, modal_lambda_min, MassMatrix};
use graspopt::analysis::{analyze_into, min_eigenvalue, Analysis};
use graspopt::math::geometry::{rot, Angle, Mat3, Pose, Vec2, Vec3, OMEGA};
use graspopt::model::Grasp;
use graspopt::scenario::Scenario;

/// A deterministic pseudo-random sequence in [-1, 1).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
}

/// A lamina discretised into point masses: an L-shaped outline on a grid, with a density that
/// varies across it, so that the centre of gravity is off the origin and off the grid centre.
fn body() -> Vec<(f64, Vec2)> {
    let mut pts = Vec::new();
    let h = 0.001;
    for i in 0..40 {
        for j in 0..30 {
            let r = Vec2::new(-0.012 + (i as f64 + 0.5) * h, -0.009 + (j as f64 + 0.5) * h);
            if r.x > 0.01 && r.y > 0.004 {
                continue; // the notch of the L
            }
            let density = 1.0 + 0.8 * r.x / 0.04 + 30.0 * r.y * r.y;
            pts.push((density * h * h * 2.0, r));
        }
    }
    pts
}

/// Mass, centre of gravity and inertia about it of point masses.
fn moments(pts: &[(f64, Vec2)]) -> (f64, Vec2, f64) {
    let m: f64 = pts.iter().map(|p| p.0).sum();
    let c = pts
        .iter()
        .map(|p| p.1 * p.0)
        .fold(Vec2::zeros(), |a, b| a + b)
        / m;
    let i = pts.iter().map(|p| p.0 * (p.1 - c).norm_squared()).sum();
    (m, c, i)
}

/// The body's points in Σb at displacement ε (Eq. 10): `A_bo · A_trans([x, y]) · A_rot(ζ)`.
fn positions(a_bo: &Pose, eps: Vec3, pts: &[(f64, Vec2)]) -> Vec<Vec2> {
    let moved = a_bo
        .compose(&Pose::trans(Vec2::new(eps[0], eps[1])))
        .compose(&Pose::rot(eps[2]));
    pts.iter().map(|p| moved.apply(p.1)).collect()
}

#[test]
fn mass_matrix_is_the_kinetic_energy_of_the_moving_body() {
    let pts = body();
    let (m, c, i) = moments(&pts);
    assert!(
        c.norm() > 1e-3,
        "the test needs an off-origin centre of gravity"
    );
    let mass = MassMatrix::new(m, c, i).unwrap();
    let mm = mass.matrix();
    let mut rnd = Lcg(7);
    for _ in 0..6 {
        let a_bo = Pose::new(0.05 * rnd.next(), 0.05 * rnd.next(), 3.0 * rnd.next());
        let rate = Vec3::new(0.3 * rnd.next(), 0.3 * rnd.next(), 20.0 * rnd.next());
        // Velocities of the points by central differences of positions along ε(t) = rate·t.
        let dt = 1e-6;
        let ahead = positions(&a_bo, rate * dt, &pts);
        let behind = positions(&a_bo, -rate * dt, &pts);
        let kinetic: f64 = pts
            .iter()
            .zip(ahead.iter().zip(&behind))
            .map(|(p, (a, b))| 0.5 * p.0 * ((a - b) / (2.0 * dt)).norm_squared())
            .sum();
        let quadratic = 0.5 * (rate.transpose() * mm * rate)[0];
        assert!(
            (kinetic - quadratic).abs() <= 1e-8 * quadratic,
            "kinetic {kinetic} vs ½ε̇ᵀMε̇ {quadratic}"
        );
    }
}

#[test]
fn mass_matrix_of_a_point_mass_with_inertia() {
    // A point mass m at c with a rotational inertia I about c: the kinetic energy is
    // ½ m |v_c|² + ½ I ζ̇², v_c from finite differences of c's position.
    let (m, c, i) = (0.25, Vec2::new(-0.013, 0.021), 3.3e-5);
    let mm = MassMatrix::new(m, c, i).unwrap().matrix();
    let a_bo = Pose::new(0.1, -0.2, 0.7);
    let mut rnd = Lcg(99);
    for _ in 0..6 {
        let rate = Vec3::new(rnd.next(), rnd.next(), 30.0 * rnd.next());
        let dt = 1e-6;
        let p = |s: f64| positions(&a_bo, rate * s, &[(m, c)])[0];
        let vc = (p(dt) - p(-dt)) / (2.0 * dt);
        let kinetic = 0.5 * m * vc.norm_squared() + 0.5 * i * rate[2] * rate[2];
        let quadratic = 0.5 * (rate.transpose() * mm * rate)[0];
        assert!((kinetic - quadratic).abs() <= 1e-8 * quadratic);
    }
}

/// ε = T ε' when the object frame Σo' sits at `d` turned by `phi` in Σo (first order in ε):
/// `[x, y] = R [x', y'] − ζ Ω d`, `ζ = ζ'`.
fn frame_change(d: Vec2, phi: f64) -> Mat3 {
    let r = rot(phi);
    let od = OMEGA * d;
    Mat3::new(
        r[(0, 0)],
        r[(0, 1)],
        -od.x,
        r[(1, 0)],
        r[(1, 1)],
        -od.y,
        0.0,
        0.0,
        1.0,
    )
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs())
}

#[test]
fn modal_eigenvalues_do_not_depend_on_the_object_frame() {
    let (m, c, i) = (0.2, Vec2::new(0.004, -0.003), 1.7e-5);
    let h = Mat3::new(900.0, 15.0, 2.1, 15.0, 650.0, -0.8, 2.1, -0.8, 0.07);
    let mass = MassMatrix::new(m, c, i).unwrap();
    for (d, phi) in [
        (Vec2::new(0.03, -0.02), 0.9),
        (Vec2::new(-0.1, 0.05), -2.5),
        (Vec2::new(0.0, 0.0), 1.3),
    ] {
        let t = frame_change(d, phi);
        // The same body written in Σo': its centre of gravity there, the same inertia.
        let c2 = rot(phi).transpose() * (c - d);
        let mass2 = MassMatrix::new(m, c2, i).unwrap();
        assert!(
            (mass2.matrix() - t.transpose() * mass.matrix() * t).amax() < 1e-15,
            "M' = TᵀMT"
        );
        let h2 = t.transpose() * h * t;
        let a = modal(&h, &mass);
        let b = modal(&h2, &mass2);
        for k in 0..3 {
            assert!(rel(a.lambdas[k], b.lambdas[k]) < 1e-10, "{a:?} {b:?}");
            // The mode shapes are the same physical motion: v = T v'.
            let v = a.vector(k);
            let v2 = t * b.vector(k);
            assert!((v - v2).amax() < 1e-8 * v.amax(), "{v:?} {v2:?}");
        }
        // The per-point smallest μ (closed form) and the full decomposition agree to rounding.
        assert!((modal_lambda_min(&h2, &mass2) - b.lambdas[0]).abs() < 1e-13 * b.lambdas.amax());
        if d.norm() > 0.0 {
            assert!(rel(min_eigenvalue(&h), min_eigenvalue(&h2)) > 1e-3);
        }
    }
}

/// H of a grasp whose forces are set.
fn stiffness(grasp: &Grasp) -> (Mat3, f64) {
    let mut a = Analysis::with_capacity(grasp.fingers.len());
    analyze_into(grasp, &Vec3::repeat(1.0), &mut a);
    (a.h.expect("H is defined"), a.residual)
}

/// The grasp of a shipped scenario.
fn shipped(name: &str) -> Grasp {
    let path = format!("{}/scenarios/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    let s = Scenario::from_toml(&std::fs::read_to_string(path).unwrap()).unwrap();
    let mut g = s.empty_grasp();
    s.instantiate(None, &mut g).unwrap();
    g
}

/// The same physical grasp with Σo moved to `d` and turned by `phi` (in the old Σo).
fn reframed(g: &Grasp, d: Vec2, phi: f64) -> Grasp {
    let mut g2 = g.clone();
    let shift = Pose::new(d.x, d.y, phi);
    g2.object.pose = g.object.pose.compose(&shift);
    let back = shift.inverse();
    g2.object.com = back.apply(g.object.com);
    for (f2, f) in g2.fingers.iter_mut().zip(&g.fingers) {
        f2.contact.point = back.apply(f.contact.point);
        f2.contact.normal = Angle::new(f.contact.normal.rad() - phi);
    }
    g2
}

#[test]
fn the_same_grasp_in_two_object_frames_has_the_same_modal_lambda_min() {
    for (name, mass_com) in [
        // Example 1 rolling has no weight; give it a mass for M only (gravity stays zero).
        ("paper_ex1_rolling", Some((0.05, Vec2::new(0.002, 0.001)))),
        // Held from below with gravity, a sliding and two rolling fingers.
        ("gravity_held_from_below", None),
    ] {
        let mut g = shipped(name);
        if let Some((m, c)) = mass_com {
            g.object.mass = m;
            g.object.com = c;
            g.object.gravity = Vec2::zeros();
        }
        let (h, residual) = stiffness(&g);
        assert!(residual < 1e-12, "{name}: in equilibrium");
        let inertia = 1.2e-5;
        let mass = MassMatrix::new(g.object.mass, g.object.com, inertia).unwrap();
        for (d, phi) in [(Vec2::new(0.3, -0.2), 0.6), (Vec2::new(-0.03, 0.02), -2.0)] {
            let g2 = reframed(&g, d, phi);
            let (h2, residual2) = stiffness(&g2);
            assert!(residual2 < 1e-12, "{name}: still in equilibrium");
            let t = frame_change(d, phi);
            assert!(
                (h2 - t.transpose() * h * t).amax() < 1e-9 * h.amax(),
                "{name}: H' = TᵀHT\n{h2}\n{}",
                t.transpose() * h * t
            );
            let mass2 = MassMatrix::new(g2.object.mass, g2.object.com, inertia).unwrap();
            let (a, b) = (modal_lambda_min(&h, &mass), modal_lambda_min(&h2, &mass2));
            assert!(rel(a, b) < 1e-10, "{name}: {a} vs {b}");
            let (l1, l2) = (min_eigenvalue(&h), min_eigenvalue(&h2));
            assert!(
                rel(l1, l2) > 1e-4,
                "{name}: λ_min {l1} vs {l2} should differ"
            );
        }
    }
}

#[test]
fn mass_matrix_is_symmetric_positive_definite_with_the_parallel_axis_term() {
    let mass = MassMatrix::new(0.4, Vec2::new(0.01, 0.02), 2e-5).unwrap();
    let mm = mass.matrix();
    assert_eq!(mm, mm.transpose());
    assert!(min_eigenvalue(&mm) > 0.0);
    // About the centre of gravity the rotational entry is I; about Σo's origin I + m|c|².
    assert!((mm[(2, 2)] - (2e-5 + 0.4 * 5e-4)).abs() < 1e-18);
}
