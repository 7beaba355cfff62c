//! Contacts by location (`[finger.contact] at`): the contact the outline gives at `s` is the
//! one written out by hand, and a contact at a sharp corner has status `corner`.

mod common;

use graspopt::model::status::Status;
use graspopt::run::point::PointEvaluator;
use graspopt::scenario::Scenario;

const ROLLING: &str = include_str!("../scenarios/paper_ex1_rolling.toml");

/// Example 1 (rolling, derived bases) with its two contacts written as `at` on the ellipse
/// with semi-axes [0.02, 0.01·√2], whose curvature at (±0.02, 0) is a/b² = 100 1/m.
fn ex1_on_the_ellipse() -> String {
    let (head, fingers) = ROLLING.split_at(ROLLING.find("[[finger]]").unwrap());
    let fingers = fingers
        .replacen(
            "point = [0.02, 0]\nnormal = 0\ncurvature = 100\n",
            "at = 0\n",
            1,
        )
        .replacen(
            "point = [-0.02, 0]\nnormal = \"pi\"\ncurvature = 100\n",
            "at = 0.5\n",
            1,
        );
    assert_eq!(fingers.matches("at = ").count(), 2);
    format!(
        "{head}[object.shape]\ntype = \"ellipse\"\nsemi_axes = [0.02, \"0.01*sqrt(2)\"]\n\n{fingers}"
    )
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn at_on_the_ellipse_equals_the_written_out_contacts() {
    let written = Scenario::from_toml(ROLLING).unwrap();
    let placed = Scenario::from_toml(&ex1_on_the_ellipse()).unwrap();
    let mut a = PointEvaluator::new(&written);
    let mut b = PointEvaluator::new(&placed);
    let ha = a.evaluate(0).h.unwrap();
    let hb = b.evaluate(0).h.unwrap();
    assert_eq!(a.analysis().status, Status::Ok);
    assert_eq!(b.analysis().status, Status::Ok);
    let scale = ha.amax();
    let diff = max_abs_diff(ha.as_slice(), hb.as_slice()) / scale;
    assert!(diff <= 1e-12, "relative H difference {diff:e}");
    for (fa, fb) in a.grasp().fingers.iter().zip(&b.grasp().fingers) {
        let (ca, cb) = (&fa.contact, &fb.contact);
        // The outline is exact to 1e-12 of its perimeter (≈ 0.109 m) in point and normal.
        assert!((ca.point - cb.point).norm() <= 1e-13, "{ca:?} {cb:?}");
        let turn = (ca.normal.rad() - cb.normal.rad()).sin().abs();
        assert!(turn <= 1e-12, "{ca:?} {cb:?}");
        assert!(
            (ca.kappa_o - cb.kappa_o).abs() <= 1e-12 * 100.0,
            "{ca:?} {cb:?}"
        );
    }
}

#[test]
fn a_contact_at_a_sharp_corner_has_status_corner() {
    let s = Scenario::from_toml(&common::on_square(
        "\"u\"",
        "[sweep]\nu = { values = [0.125, 0.05, 1.125, -0.875, 0.1250000001] }\n",
    ))
    .unwrap();
    let mut e = PointEvaluator::new(&s);
    let statuses: Vec<Status> = (0..s.len()).map(|i| e.evaluate(i).status).collect();
    // 1.125 and -0.875 wrap to the same corner; 1e-10 away in s is still within 1e-9.
    assert_eq!(statuses[0], Status::Corner);
    assert_ne!(statuses[1], Status::Corner);
    assert_eq!(statuses[2], Status::Corner);
    assert_eq!(statuses[3], Status::Corner);
    assert_eq!(statuses[4], Status::Corner);
    assert!(e.analysis().h.is_none(), "H is empty at a corner");
    // The contact point is still placed: the corner itself.
    e.evaluate(0);
    assert!(
        (e.grasp().fingers[0].contact.point - nalgebra::Vector2::new(0.02, 0.02)).norm() < 1e-15
    );
    // At s = 0.05 (0.008 m up the right edge) the contact is the written-out one.
    e.evaluate(1);
    let c = e.grasp().fingers[0].contact;
    assert!(
        (c.point - nalgebra::Vector2::new(0.02, 0.008)).norm() < 1e-15,
        "{c:?}"
    );
    assert_eq!((c.normal.rad(), c.kappa_o), (0.0, 0.0));
}

#[test]
fn a_constant_corner_is_a_status_not_a_scenario_error() {
    let s = Scenario::from_toml(&common::on_square("0.375", "")).unwrap();
    let mut e = PointEvaluator::new(&s);
    assert_eq!(e.evaluate(0).status, Status::Corner);
    // The general path agrees.
    let mut g = s.empty_grasp();
    assert_eq!(
        s.instantiate(Some(&[]), &mut g).unwrap_err().status(),
        Status::Corner
    );
}

#[test]
fn the_corner_status_comes_after_invalid_input() {
    // A negative tip radius at the same point as a corner: invalid_input wins.
    let text = common::on_square(
        "\"u\"",
        "[sweep]\nu = { values = [0.125] }\nr = { values = [-1, 1] }\n",
    )
    .replace("tip_radius = 0.005", "tip_radius = \"0.005*r\"");
    let s = Scenario::from_toml(&text).unwrap();
    let mut e = PointEvaluator::new(&s);
    assert_eq!(e.evaluate(0).status, Status::InvalidInput);
    assert_eq!(e.evaluate(1).status, Status::Corner);
}

/// Example 1 planned (`scenarios/paper_ex1_planned.toml`: ellipse, `at`, fixed bases, joint
/// values by inverse kinematics) gives the H of the written-out Example 1 (Table 2), and the
/// solved joint values are the paper's.
#[test]
fn example_1_planned_with_fixed_bases_reproduces_table_2() {
    let written = Scenario::from_toml(ROLLING).unwrap();
    let planned = Scenario::from_toml(include_str!("../scenarios/paper_ex1_planned.toml")).unwrap();
    let mut a = PointEvaluator::new(&written);
    let mut b = PointEvaluator::new(&planned);
    let ha = a.evaluate(0).h.unwrap();
    let hb = b.evaluate(0).h.unwrap();
    assert_eq!(b.analysis().status, Status::Ok);
    let diff = max_abs_diff(ha.as_slice(), hb.as_slice()) / ha.amax();
    assert!(diff <= 1e-12, "relative H difference {diff:e}");
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};
    let expected = [[FRAC_PI_4, FRAC_PI_2], [3.0 * FRAC_PI_4, -FRAC_PI_2]];
    for (finger, q) in b.grasp().fingers.iter().zip(expected) {
        for (j, (joint, want)) in finger.chain().unwrap().joints().iter().zip(q).enumerate() {
            let got = joint.q;
            assert!(
                (got - want).abs() <= 1e-12,
                "q{} = {got}, expected {want}",
                j + 1
            );
        }
    }
}
