//! Fingers of n > 2 joints through the scenario path, against the verified two-joint model
//! in its limits (not joint `limits`: those are `tests/njoint_joint_ranges.rs`): a stiff third
//! joint freezes into the two-joint finger (error ∝ 1/k), a soft revolute joint at the fingertip centre of a rolling
//! contact turns it into the sliding two-joint finger (error ∝ k), and a compressed
//! three-joint rolling finger buckles internally (`finger_unstable`) at a large force.

mod common;

use graspopt::analysis::Analysis;
use graspopt::math::geometry::Mat3;
use graspopt::model::status::Status;

/// One finger of the Example 1 geometry (contact at `(±0.02, 0)`, κo = 100) as TOML: `chain`
/// holds the chain keys, `stiffness` a TOML value; `side` is +1 (right, normal 0) or −1.
fn finger(name: &str, chain: &str, stiffness: &str, side: f64, fx: f64, mode: &str) -> String {
    format!(
        r#"
[[finger]]
name = "{name}"
{chain}
tip_radius = 0.005
stiffness = {stiffness}
force = [{f}, 0]
[finger.contact]
point = [{p}, 0]
normal = {normal}
curvature = 100
mode = "{mode}"
"#,
        f = side * fx,
        p = side * 0.02,
        normal = if side > 0.0 { "0" } else { "\"pi\"" },
    )
}

fn grasp(fingers: &[String]) -> Analysis {
    common::analyze(&format!("name = \"limit\"\n{}", fingers.concat()))
}

fn h_of(a: &Analysis) -> Mat3 {
    a.h.unwrap_or_else(|| panic!("H is defined (status {})", a.status))
}

fn rel_diff(a: &Mat3, b: &Mat3) -> f64 {
    (a - b).amax() / b.amax()
}

/// A 3R finger `links = [l1, l2, l3]`, `angles = [a, b, c]`: its
/// chain, and the two-joint finger with that joint frozen (its link folded into the tip).
fn three_and_frozen(side: f64) -> (String, String) {
    let (l1, l2, l3) = (0.03, 0.03, 0.02f64);
    let (a, b, c) = if side > 0.0 {
        (0.7, 0.9, 0.6f64)
    } else {
        (std::f64::consts::PI - 0.7, -0.9, -0.6)
    };
    let three = format!("links = [{l1}, {l2}, {l3}]\nangles = [{a}, {b}, {c}]");
    let frozen = format!(
        "joints = [{{ q = {a} }}, {{ q = {b}, offset = [{l1}, 0, 0] }}]\ntip = [{}, {}]",
        l2 + l3 * c.cos(),
        l3 * c.sin()
    );
    (three, frozen)
}

#[test]
fn a_stiff_third_joint_converges_to_the_frozen_two_joint_finger_as_one_over_k() {
    for mode in ["rolling", "sliding"] {
        let (three_r, frozen_r) = three_and_frozen(1.0);
        let (three_l, frozen_l) = three_and_frozen(-1.0);
        let reference = grasp(&[
            finger("f1", &frozen_r, "[1, 0.8]", 1.0, 3.0, mode),
            finger("f2", &frozen_l, "[1, 0.8]", -1.0, 3.0, mode),
        ]);
        assert_eq!(reference.status, Status::Ok, "{mode}");
        let h_ref = h_of(&reference);
        let mut errors = Vec::new();
        for k in [1e6, 1e8, 1e10] {
            let s = format!("[1, 0.8, {k}]");
            let a = grasp(&[
                finger("f1", &three_r, &s, 1.0, 3.0, mode),
                finger("f2", &three_l, &s, -1.0, 3.0, mode),
            ]);
            assert_eq!(a.status, Status::Ok, "{mode} k = {k}");
            errors.push(rel_diff(&h_of(&a), &h_ref));
        }
        // Error ∝ 1/k: each factor 100 in k divides it by about 100.
        for w in errors.windows(2) {
            let ratio = w[0] / w[1];
            assert!(
                (50.0..200.0).contains(&ratio),
                "{mode}: errors {errors:?} do not fall as 1/k"
            );
        }
        assert!(errors[2] < 1e-8, "{mode}: {errors:?}");
    }
}

#[test]
fn a_soft_joint_at_the_fingertip_centre_makes_rolling_converge_to_sliding() {
    // Joint 3 sits at the fingertip-circle centre (tip = [0, 0] in its frame): with no
    // stiffness the fingertip turns freely about its centre, which is frictionless sliding.
    let chain = |side: f64| {
        let (a, b) = if side > 0.0 {
            ("\"pi/4\"", "\"pi/2\"")
        } else {
            ("\"3*pi/4\"", "\"-pi/2\"")
        };
        (
            format!(
                "joints = [{{ q = {a} }}, {{ q = {b}, offset = [0.03, 0, 0] }}, {{ q = 0, offset = [0.03, 0, 0] }}]\ntip = [0, 0]"
            ),
            format!("links = [0.03, 0.03]\nangles = [{a}, {b}]"),
        )
    };
    let (soft_r, two_r) = chain(1.0);
    let (soft_l, two_l) = chain(-1.0);
    let sliding = grasp(&[
        finger("f1", &two_r, "[1, 1]", 1.0, 3.0, "sliding"),
        finger("f2", &two_l, "[1, 1]", -1.0, 3.0, "sliding"),
    ]);
    assert_eq!(sliding.status, Status::Ok);
    let h_ref = h_of(&sliding);
    let mut errors = Vec::new();
    for k in [1e-6, 1e-8, 1e-10] {
        let s = format!("[1, 1, {k}]");
        let a = grasp(&[
            finger("f1", &soft_r, &s, 1.0, 3.0, "rolling"),
            finger("f2", &soft_l, &s, -1.0, 3.0, "rolling"),
        ]);
        assert_eq!(a.status, Status::Ok, "k = {k}");
        errors.push(rel_diff(&h_of(&a), &h_ref));
    }
    for w in errors.windows(2) {
        let ratio = w[0] / w[1];
        assert!(
            (50.0..200.0).contains(&ratio),
            "errors {errors:?} do not fall as k"
        );
    }
    assert!(errors[2] < 1e-7, "{errors:?}");
}

#[test]
fn a_compressed_three_joint_rolling_finger_buckles_at_a_large_force() {
    // Zig-zag fingers pointing at the object along x, pushed back towards their bases.
    let chain = |side: f64| {
        if side > 0.0 {
            "links = [0.03, 0.03, 0.03]\nangles = [0.3, -0.6, 0.3]\nbase_angle = \"pi\""
        } else {
            "links = [0.03, 0.03, 0.03]\nangles = [0.3, -0.6, 0.3]\nbase_angle = 0"
        }
    };
    let at = |fx: f64| {
        grasp(&[
            finger("f1", chain(1.0), "[1, 1, 1]", 1.0, fx, "rolling"),
            finger("f2", chain(-1.0), "[1, 1, 1]", -1.0, fx, "rolling"),
        ])
    };
    let small = at(0.5);
    assert_eq!(small.status, Status::Ok);
    let large = at(500.0);
    assert_eq!(large.status, Status::FingerUnstable);
    assert!(large.h.is_some(), "H is still reported at finger_unstable");
}
