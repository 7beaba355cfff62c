//! Joint `limits` on fingers of n > 2 joints (given joint values): a value outside its range
//! is status `joint_limit` (the grasp is analysed and H kept), a revolute value counts as
//! inside when a value 2kπ away is (and that one is reported), and a wrong count of ranges or
//! `lo > hi` is a scenario error naming the field and the value.

use graspopt::model::status::Status;
use graspopt::run::point::PointEvaluator;
use graspopt::scenario::Scenario;

const HAND: &str = include_str!("../scenarios/njoint_hand_on_ellipse.toml");
const SWEEP: &str = "s = { from = 0.25, to = 0.65, steps = 41 }";
const MIDDLE: &str = "links = [0.045, 0.03, 0.02]\nangles = [0.5, 0.6, 0.5]";

fn edit(text: &str, from: &str, to: &str) -> String {
    assert_eq!(text.matches(from).count(), 1, "{from:?} once in the text");
    text.replacen(from, to, 1)
}

/// The shipped hand with the middle finger at s = 0.41, its middle joint swept over
/// `values` and its `limits` line `limits`.
fn hand(values: &str, limits: &str) -> String {
    let text = edit(
        HAND,
        SWEEP,
        &format!("s = {{ values = [0.41] }}\nq = {{ values = [{values}] }}"),
    );
    edit(
        &text,
        MIDDLE,
        &format!("links = [0.045, 0.03, 0.02]\nangles = [0.5, \"q\", 0.5]\n{limits}"),
    )
}

fn statuses(text: &str) -> Vec<(Status, bool, Option<Vec<f64>>)> {
    let scenario = Scenario::from_toml(text).unwrap_or_else(|e| panic!("{e}"));
    let mut ev = PointEvaluator::new(&scenario);
    (0..scenario.len())
        .map(|i| {
            let a = ev.evaluate(i);
            (
                a.status,
                a.h.is_some(),
                a.plan().get(2).and_then(|p| p.q()).map(<[f64]>::to_vec),
            )
        })
        .collect()
}

#[test]
fn a_given_value_outside_its_range_is_joint_limit() {
    let limited = hand(
        "0.5, 0.6, 0.8",
        "limits = [[\"-pi\", \"pi\"], [0.55, 0.7], [\"-pi\", \"pi\"]]",
    );
    let free = hand("0.5, 0.6, 0.8", "");
    let got = statuses(&limited);
    let without = statuses(&free);
    assert_eq!(
        without.iter().map(|r| r.0).collect::<Vec<_>>(),
        [Status::Ok; 3]
    );
    assert_eq!(
        got.iter().map(|r| r.0).collect::<Vec<_>>(),
        [Status::JointLimit, Status::Ok, Status::JointLimit]
    );
    // The grasp exists at `joint_limit` points: H is kept, and the joint values reported.
    assert!(got.iter().all(|r| r.1));
    assert_eq!(got[0].2.as_deref(), Some(&[0.5, 0.5, 0.5][..]));
    // Limits are inclusive.
    let edge = hand(
        "0.55, 0.7",
        "limits = [[\"-pi\", \"pi\"], [0.55, 0.7], [\"-pi\", \"pi\"]]",
    );
    assert!(statuses(&edge).iter().all(|r| r.0 == Status::Ok));
}

#[test]
fn a_revolute_value_two_pi_away_inside_counts_and_is_reported() {
    let tau = std::f64::consts::TAU;
    let text = hand("0.6", "limits = [[6, 7], [0, 1], [-1, 1]]");
    let scenario = Scenario::from_toml(&text).unwrap();
    let mut ev = PointEvaluator::new(&scenario);
    let h = ev.evaluate(0).h.unwrap();
    assert_eq!(ev.analysis().status, Status::Ok);
    let q = ev.analysis().plan()[2].q().unwrap().to_vec();
    assert_eq!(q, vec![0.5 + tau, 0.6, 0.5]);
    let free = Scenario::from_toml(&hand("0.6", "")).unwrap();
    let mut ev = PointEvaluator::new(&free);
    let h0 = ev.evaluate(0).h.unwrap();
    assert!((h - h0).amax() <= 1e-12 * h0.amax());
    // No shift reaches [1, 2] from 0.5: `joint_limit`, with the value wrapped.
    let out = hand("0.6", "limits = [[1, 2], [0, 1], [-1, 1]]");
    assert_eq!(statuses(&out)[0].0, Status::JointLimit);
    // A given middle value of 4 rad (outside (−π, π]) that no shift brings into [0, 1] is
    // reported wrapped, 4 − 2π (`docs/scenario.md` "limits": a violating value is reported wrapped).
    let out = statuses(&hand("4.0", "limits = [[-1, 1], [0, 1], [-1, 1]]"));
    assert_eq!(out[0].0, Status::JointLimit);
    assert_eq!(out[0].2.as_deref().map(|q| q[1]), Some(4.0 - tau));
}

#[test]
fn a_prismatic_value_outside_its_range_is_joint_limit() {
    let text = |limits: &str| {
        edit(
            &hand("0.6", limits),
            "angles = [0.5, \"q\", 0.5]",
            "angles = [0.5, \"q\", 0.01]\ntypes = [\"revolute\", \"revolute\", \"prismatic\"]",
        )
        .replacen(
            "stiffness = [1, 0.8, 0.5]\n[finger.contact]\nat = \"s\"",
            "stiffness = [1, 0.8, 500]\n[finger.contact]\nat = \"s\"",
            1,
        )
    };
    let inside = statuses(&text("limits = [[-1, 1], [-1, 1], [0, 0.02]]"));
    assert_ne!(inside[0].0, Status::JointLimit);
    // A slide is not wrapped: 0.01 + 2π would not count anyway, and [0.02, 0.03] misses it.
    let outside = statuses(&text("limits = [[-1, 1], [-1, 1], [0.02, 0.03]]"));
    assert_eq!(outside[0].0, Status::JointLimit);
}

#[test]
fn a_wrong_count_of_ranges_or_lo_above_hi_is_a_scenario_error() {
    let two = hand("0.6", "limits = [[-1, 1], [0, 1]]");
    let e = Scenario::from_toml(&two).unwrap_err().to_string();
    for part in ["finger[2].limits", "2 rows", "3 joints"] {
        assert!(e.contains(part), "{part:?} in {e}");
    }
    let four = hand("0.6", "limits = [[-1, 1], [0, 1], [0, 1], [0, 1]]");
    let e = Scenario::from_toml(&four).unwrap_err().to_string();
    assert!(
        e.contains("finger[2].limits") && e.contains("4 rows"),
        "{e}"
    );
    let reversed = hand("0.6", "limits = [[-1, 1], [1, 0], [0, 1]]");
    let e = Scenario::from_toml(&reversed).unwrap_err().to_string();
    for part in ["finger[2].limits", "[1, 0]", "lo 1 > hi 0"] {
        assert!(e.contains(part), "{part:?} in {e}");
    }
    let short = hand("0.6", "limits = [[-1, 1], [0], [0, 1]]");
    let e = Scenario::from_toml(&short).unwrap_err().to_string();
    assert!(e.contains("finger[2].limits[1]"), "{e}");
}

#[test]
fn at_a_joint_outside_its_range_the_others_are_reported_by_their_own_ranges() {
    // Joint 1 is inside [6, 7] only when shifted by 2π, joint 2 is outside [0, 0.5]: the
    // point is `joint_limit`, joint 2's value is reported (wrapped) and joint 1's shifted into
    // its range, as where joint 2 is inside too (SCENARIO.md: "a revolute value counts as
    // inside when any value 2kπ away is; the reported value is then that one").
    let tau = std::f64::consts::TAU;
    let out = statuses(&hand("0.6", "limits = [[6, 7], [0, 0.5], [-1, 1]]"));
    assert_eq!(out[0].0, Status::JointLimit);
    assert_eq!(out[0].2.as_deref(), Some(&[0.5 + tau, 0.6, 0.5][..]));
    let inside = statuses(&hand("0.4", "limits = [[6, 7], [0, 0.5], [-1, 1]]"));
    assert_eq!(inside[0].0, Status::Ok);
    assert_eq!(inside[0].2.as_deref(), Some(&[0.5 + tau, 0.4, 0.5][..]));
}
