//! The `collision` status through the scenario layer: with `[object.shape]`, two tip circles
//! that overlap (here: two locators with derived bases close together on one edge) make the
//! point `collision`; the grasp is still analysed (H kept).

use graspopt::model::status::Status;
use graspopt::run::point::PointEvaluator;
use graspopt::scenario::Scenario;

/// Two fingers with derived bases on a 0.04 m square (perimeter 0.16 m): finger `a` at
/// s = 0.05 (0.008 m up the right edge), finger `b` at `u`.
fn two_on_a_square(shape: bool) -> String {
    let shape = if shape {
        "[object.shape]\ntype = \"rectangle\"\nsize = [0.04, 0.04]\n"
    } else {
        ""
    };
    let finger = |name: &str, at: &str, base_angle: &str| {
        format!(
            "[[finger]]\nname = \"{name}\"\nlinks = [0.03, 0.03]\nangles = [\"pi/4\", \"pi/2\"]\n\
             base_angle = {base_angle}\ntip_radius = 0.005\nstiffness = [1, 1]\nforce = [1, 0]\n\
             [finger.contact]\nat = {at}\nmode = \"sliding\"\n"
        )
    };
    format!(
        "name = \"two\"\n{shape}{}{}[sweep]\nu = {{ values = [0.06, 0.3] }}\n\
         ba = {{ values = [\"pi/2\", 0] }}\n",
        finger("a", "0.05", "0"),
        finger("b", "\"u\"", "\"ba\"")
    )
}

#[test]
fn overlapping_tip_circles_are_a_collision_and_keep_h() {
    let s = Scenario::from_toml(&two_on_a_square(true)).unwrap();
    let mut e = PointEvaluator::new(&s);
    // 0.0016 m apart with radii 0.005: the tips overlap by 0.0084 m.
    let a = e.evaluate(0);
    assert_eq!(a.status, Status::Collision);
    assert!(a.h.is_some(), "H is kept at a collision");
    assert!(!a.stable);
    assert_eq!(e.evaluate(1).status, Status::Collision);
    // s = 0.3 is on the top edge at x = -0.008, far from finger a. With its base turned by
    // π/2 finger b's chain stays above the square; with base_angle 0 the chain comes up
    // from below, through the square: a link collision.
    assert_ne!(e.evaluate(2).status, Status::Collision);
    assert_eq!(e.evaluate(3).status, Status::Collision);
    // Without a shape there is no collision check, even for the same overlapping tips.
    let s = Scenario::from_toml(
        &two_on_a_square(false)
            .replace(
                "at = 0.05",
                "point = [0.02, 0.008]\nnormal = 0\ncurvature = 0",
            )
            .replace(
                "at = \"u\"",
                "point = [0.02, 0.0096]\nnormal = 0\ncurvature = 0",
            ),
    )
    .unwrap();
    let mut e = PointEvaluator::new(&s);
    assert_ne!(e.evaluate(0).status, Status::Collision);
}
