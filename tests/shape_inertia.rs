//! The object's inertia defaults to that of the uniform shape (`docs/scenario.md`, `[object]`):
//! with `density` and no explicit `com`, the modal outputs use I = m·J/A about the centroid; an
//! explicit `com` removes the default.

mod common;

use common::{edit, read};
use graspopt::{PointEvaluator, Scenario};

/// Example 1 planned on its ellipse (a = 0.02, b = 0.01·√2), made massive by a density and
/// without gravity (the squeeze stays in equilibrium; the mass enters only M).
fn planned(object: &str) -> Scenario {
    let text = edit(
        &read("scenarios/paper_ex1_planned.toml"),
        "[object.shape]",
        &format!("[object]\ngravity = [0, 0]\n{object}\n\n[object.shape]"),
    );
    Scenario::from_toml(&text).expect("a valid scenario")
}

fn modal_lambda_min(s: &Scenario) -> Option<f64> {
    PointEvaluator::new(s).evaluate(0).modal_lambda_min
}

#[test]
fn inertia_defaults_to_the_uniform_shape() {
    let (a, b) = (0.02_f64, 0.01 * 2f64.sqrt());
    let density = 7.8;
    let mass = density * std::f64::consts::PI * a * b;
    let defaulted = modal_lambda_min(&planned(&format!("density = {density}")))
        .expect("modal outputs from the shape's inertia");
    // The same object with its centre of gravity and inertia written out (an ellipse's polar
    // moment of area about its centre is πab(a² + b²)/4, so I = m(a² + b²)/4).
    let written = modal_lambda_min(&planned(&format!(
        "density = {density}\ncom = [0, 0]\ninertia = {:e}",
        mass * (a * a + b * b) / 4.0
    )))
    .expect("modal outputs from the given inertia");
    assert!(
        (defaulted - written).abs() <= 1e-12 * written.abs(),
        "{defaulted} vs {written}"
    );
    // And the inertia matters: a tenfold inertia changes the answer.
    let heavier = modal_lambda_min(&planned(&format!(
        "density = {density}\ncom = [0, 0]\ninertia = {:e}",
        10.0 * mass * (a * a + b * b) / 4.0
    )))
    .unwrap();
    assert!((heavier - written).abs() > 1e-3 * written.abs());
}

#[test]
fn an_explicit_com_has_no_default_inertia() {
    let s = planned("density = 7.8\ncom = [0, 0]");
    assert_eq!(modal_lambda_min(&s), None);
}
