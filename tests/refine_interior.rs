//! `[select] refine = true` where the continuous optimum lies strictly inside the sweep's
//! range and between two grid values: Example 1 (rolling) with the contact pair turned by φ
//! about the object's origin (points ±0.02·(cos φ, sin φ), normals φ and φ + π, squeeze forces
//! along the pair) and finger 1 stiffer in its second joint, so that λ_min(φ) peaks near
//! φ ≈ −0.1 rad, off the grid. The refined best point must be the maximum found by a dense 1-D
//! search through the library's evaluator, to 1e-6 in φ and 1e-9 (relative) in the objective.

mod common;

use graspopt::model::status::Status;
use graspopt::run::point::PointEvaluator;

const LO: f64 = -0.6;
const HI: f64 = 0.6;
const STEPS: u64 = 25;

const TURNED: &str = r#"name = "turned_pair"
[sweep]
phi = { from = -0.6, to = 0.6, steps = 25 }
[select]
top = 3
refine = true
[[finger]]
name = "f1"
links = [0.03, 0.03]
angles = ["pi/4", "pi/2"]
tip_radius = 0.005
stiffness = [1, 2]
force = ["3*cos(phi)", "3*sin(phi)"]
[finger.contact]
point = ["0.02*cos(phi)", "0.02*sin(phi)"]
normal = "phi"
curvature = 50
mode = "rolling"
[[finger]]
name = "f2"
links = [0.03, 0.03]
angles = ["3*pi/4", "-pi/2"]
tip_radius = 0.005
stiffness = [1, 1]
force = ["-3*cos(phi)", "-3*sin(phi)"]
[finger.contact]
point = ["-0.02*cos(phi)", "-0.02*sin(phi)"]
normal = "phi + pi"
curvature = 50
mode = "rolling"
"#;

fn objective(ev: &mut PointEvaluator<'_>, phi: f64) -> f64 {
    let a = ev.evaluate_values(&[phi]);
    match (a.status, a.weighted_lambda_min) {
        (Status::Ok, Some(v)) if v.is_finite() => v,
        _ => f64::NEG_INFINITY,
    }
}

/// `n` + 1 equally spaced points on [a, b], then golden-section search between the
/// neighbours of the best one.
fn dense_max(ev: &mut PointEvaluator<'_>, a: f64, b: f64, n: usize) -> (f64, f64) {
    let at = |k: usize| a + (b - a) * k as f64 / n as f64;
    let (mut kb, mut fb) = (0, f64::NEG_INFINITY);
    for k in 0..=n {
        let f = objective(ev, at(k));
        if f > fb {
            (kb, fb) = (k, f);
        }
    }
    let (mut lo, mut hi) = (at(kb.saturating_sub(1)), at((kb + 1).min(n)));
    let g = (5f64.sqrt() - 1.0) / 2.0;
    let (mut x1, mut x2) = (hi - g * (hi - lo), lo + g * (hi - lo));
    let (mut f1, mut f2) = (objective(ev, x1), objective(ev, x2));
    for _ in 0..200 {
        if f1 >= f2 {
            hi = x2;
            (x2, f2) = (x1, f1);
            x1 = hi - g * (hi - lo);
            f1 = objective(ev, x1);
        } else {
            lo = x1;
            (x1, f1) = (x2, f2);
            x2 = lo + g * (hi - lo);
            f2 = objective(ev, x2);
        }
    }
    if f1 >= f2 {
        (x1, f1)
    } else {
        (x2, f2)
    }
}

#[test]
fn refinement_finds_an_interior_optimum_between_grid_values() {
    let (dir, _) = common::sweep_text(TURNED);
    let mut r = csv::Reader::from_path(dir.path().join("s.best.csv")).unwrap();
    let h = r.headers().unwrap().clone();
    let col = |n: &str| h.iter().position(|c| c == n).unwrap();
    let best = r.records().next().unwrap().unwrap();
    let phi: f64 = best[col("phi")].parse().unwrap();
    let score: f64 = best[col("weighted_lambda_min")].parse().unwrap();
    assert_eq!(&best[col("status")], "ok");
    assert_eq!(&best[col("refined")], "true");

    let s = common::scenario(TURNED);
    let mut ev = PointEvaluator::new(&s);
    let (phi_star, f_star) = dense_max(&mut ev, LO, HI, 24_000);
    // The optimum is inside the range and off the grid (not where the grid alone lands).
    let h_step = (HI - LO) / (STEPS - 1) as f64;
    let nearest = LO + ((phi_star - LO) / h_step).round() * h_step;
    assert!(
        phi_star > LO + h_step && phi_star < HI - h_step,
        "{phi_star}"
    );
    assert!(
        (phi_star - nearest).abs() > 1e-3,
        "{phi_star} is near a grid value"
    );
    assert!(
        (phi - phi_star).abs() <= 1e-6,
        "refined φ = {phi} against the dense search's {phi_star}"
    );
    assert!(
        common::rel(score, f_star) <= 1e-9,
        "refined objective {score} against the dense search's {f_star}"
    );
    // The refined point improves on the best grid point.
    let grid_best = (0..STEPS)
        .map(|k| objective(&mut ev, LO + h_step * k as f64))
        .fold(f64::NEG_INFINITY, f64::max);
    assert!(score > grid_best, "{score} ≤ {grid_best}");
}
