//! `limits` as expressions of sweep variables (`docs/scenario.md`: every number may be an
//! expression): each point equals the grasp with that point's ranges written as constants, a
//! swept range with lo > hi (or out of a revolute joint's reach of zero) is that point's
//! `invalid_input` naming `finger[i].limits`, and the per-value tables of the planning path
//! stay correct when a finger's limits depend on a variable (its solve is then not tabled).
//! A constant range far from zero (`[1e9, "1e9 + 7"]`, which once passed `check` and gave an
//! unexplained `invalid_input`) is a scenario error naming the field and value.

mod common;

use graspopt::model::status::Status;
use graspopt::run::point::PointEvaluator;

const PLANNED: &str = include_str!("../scenarios/paper_ex1_planned.toml");

/// Example 1 planned with finger 1's location `at` swept over `s` (the fastest variable, so
/// that its table is used) and its limits `limits` (an expression of `w`).
fn swept(limits: &str, w: &str) -> String {
    let text = common::edit(
        PLANNED,
        "branch = \"high\"                    # q2 = +π/2",
        &format!("branch = \"high\"\nlimits = {limits}"),
    );
    let text = common::edit(&text, "at = 0\n", "at = \"s\"\n");
    text + &format!("[sweep]\nw = {{ values = {w} }}\ns = {{ values = [0, 0.01, 0.02] }}\n")
}

fn constant(limits: &str, s: f64) -> String {
    let text = common::edit(
        PLANNED,
        "branch = \"high\"                    # q2 = +π/2",
        &format!("branch = \"high\"\nlimits = {limits}"),
    );
    common::edit(&text, "at = 0\n", &format!("at = {s}\n"))
}

#[test]
fn each_point_equals_its_ranges_written_as_constants() {
    let ws = [3.0, 0.5, 0.9];
    let text = swept("[[\"-w\", \"w\"], [0, 3]]", "[3, 0.5, 0.9]");
    let s = common::scenario(&text);
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    let mut ev = PointEvaluator::new(&s);
    let mut statuses = Vec::new();
    for index in 0..s.len() {
        let a = ev.evaluate(index).clone();
        let q: Vec<f64> = ev.grasp().fingers[0].chain().unwrap().q().collect();
        let (w, at) = (
            ws[index as usize / 3],
            [0.0, 0.01, 0.02][index as usize % 3],
        );
        let c = common::scenario(&constant(&format!("[[-{w}, {w}], [0, 3]]"), at));
        let mut cv = PointEvaluator::new(&c);
        let b = cv.evaluate(0).clone();
        assert_eq!(a.status, b.status, "w = {w}, s = {at}");
        assert_eq!(a.h, b.h, "w = {w}, s = {at}");
        assert_eq!(a.plan(), b.plan(), "w = {w}, s = {at}");
        assert_eq!(
            q,
            cv.grasp().fingers[0]
                .chain()
                .unwrap()
                .q()
                .collect::<Vec<_>>(),
            "w = {w}, s = {at}"
        );
        statuses.push(a.status);
    }
    // q1 ≈ π/4 is inside [−3, 3] and [−0.9, 0.9] (then the forces decide: they balance at
    // s = 0 only), outside [−0.5, 0.5]: the ranges decide, point by point.
    assert_eq!(statuses[0], Status::Ok, "{statuses:?}");
    assert!(
        statuses[3..6].iter().all(|&s| s == Status::JointLimit),
        "{statuses:?}"
    );
    assert_eq!(statuses[6..], statuses[..3], "{statuses:?}");
    // And a second evaluator going backwards (tables filled in another order) agrees.
    let mut back = PointEvaluator::new(&s);
    for index in (0..s.len()).rev() {
        assert_eq!(back.evaluate(index).status, statuses[index as usize]);
    }
}

#[test]
fn a_swept_range_that_breaks_its_rule_is_that_points_invalid_input() {
    // w = −1: lo = 1 > hi = −1. w = 1e4: both bounds beyond 4096 rad.
    let text = swept("[[\"-w\", \"w\"], [0, 3]]", "[3, -1]");
    let s = common::scenario(&text);
    let mut ev = PointEvaluator::new(&s);
    assert_eq!(ev.evaluate(0).status, Status::Ok);
    assert_eq!(ev.evaluate(3).status, Status::InvalidInput);
    let reason = ev.invalid_reason().unwrap();
    assert!(
        reason.starts_with("finger[0].limits") && reason.contains("lo > hi"),
        "{reason}"
    );
    let text = swept("[[\"w\", \"w + 7\"], [0, 3]]", "[-3, 1e4]");
    let s = common::scenario(&text);
    let mut ev = PointEvaluator::new(&s);
    assert_eq!(ev.evaluate(0).status, Status::Ok);
    assert_eq!(ev.evaluate(3).status, Status::InvalidInput);
    let reason = ev.invalid_reason().unwrap();
    assert!(
        reason.starts_with("finger[0].limits") && reason.contains("4096"),
        "{reason}"
    );
}

#[test]
fn constant_ranges_break_their_rule_at_validation() {
    common::rejects(
        "far.toml",
        &constant("[[1e9, \"1e9 + 7\"], [0, 3]]", 0.0),
        &["finger[0].limits", "limits[0]", "4096 rad", "\"1e9 + 7\""],
    );
    // Below zero as well; a prismatic range is a length and may lie anywhere.
    common::rejects(
        "far.toml",
        &constant("[[0, 1], [-1e5, -5000]]", 0.0),
        &["finger[0].limits", "limits[1]", "4096 rad"],
    );
    // A range that reaches within 4096 rad of zero is fine however wide it is.
    let s = common::scenario(&constant("[[-1e9, 1e9], [0, 3]]", 0.0));
    assert_eq!(PointEvaluator::new(&s).evaluate(0).status, Status::Ok);
    // The row count names the rows and the joints, for two joints as for more.
    common::rejects(
        "rows.toml",
        &constant("[[0, 1], [0, 1], [0, 1]]", 0.0),
        &[
            "finger[0].limits",
            "3 rows",
            "2 rows for this finger of 2 joints",
        ],
    );
}
