//! `branch` as a string sweep variable (`[sweep] b = { values = ["high", "low"] }`,
//! `branch = "b"`; `docs/scenario.md` "Fixed hands": "a string sweep variable may stand for it, as for
//! `mode`"): each point takes its variable's branch and equals the same grasp written with
//! that branch as a constant; the CSV and JSON show the string; such a variable is neither a
//! number nor a mode, and it is not "unused".

mod common;

use assert_cmd::Command;
use graspopt::run::point::PointEvaluator;

const PLANNED: &str = include_str!("../scenarios/paper_ex1_planned.toml");

/// Example 1 planned with finger 1's branch swept over `b` (and the location over `u`, so
/// that the branch variable is not the only one).
fn swept() -> String {
    let text = common::edit(
        PLANNED,
        "branch = \"high\"                    # q2 = +π/2",
        "branch = \"b\"",
    );
    let text = common::edit(&text, "at = 0\n", "at = \"u\"\n");
    text + "[sweep]\nb = { values = [\"high\", \"low\"] }\nu = { values = [0, 0.01] }\n"
}

fn constant(branch: &str, u: f64) -> String {
    let text = common::edit(
        PLANNED,
        "branch = \"high\"                    # q2 = +π/2",
        &format!("branch = \"{branch}\""),
    );
    common::edit(&text, "at = 0\n", &format!("at = {u}\n"))
}

#[test]
fn each_point_equals_the_grasp_with_that_branch_as_a_constant() {
    let text = swept();
    let s = common::scenario(&text);
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    let mut ev = PointEvaluator::new(&s);
    let mut seen = Vec::new();
    for (index, (branch, u)) in [("high", 0.0), ("high", 0.01), ("low", 0.0), ("low", 0.01)]
        .into_iter()
        .enumerate()
    {
        let a = ev.evaluate(index as u64).clone();
        let q: Vec<f64> = ev.grasp().fingers[0].chain().unwrap().q().collect();
        let c = common::scenario(&constant(branch, u));
        let mut cv = PointEvaluator::new(&c);
        let b = cv.evaluate(0).clone();
        assert_eq!(a.status, b.status, "{branch} {u}");
        assert_eq!(a.h, b.h, "{branch} {u}");
        assert_eq!(a.plan(), b.plan(), "{branch} {u}");
        assert_eq!(
            q,
            cv.grasp().fingers[0]
                .chain()
                .unwrap()
                .q()
                .collect::<Vec<_>>(),
            "{branch} {u}"
        );
        seen.push(q);
    }
    // The two branches are different solutions (q2 of opposite signs at u = 0).
    assert!(seen[0][1] > 0.0 && seen[2][1] < 0.0, "{seen:?}");
}

#[test]
fn the_csv_and_json_show_the_branch_as_a_string() {
    let (dir, out) = common::sweep_text(&swept());
    let toml = dir.path().join("s.toml");
    let mut r = csv::Reader::from_path(&out).unwrap();
    assert_eq!(&r.headers().unwrap()[1], "b");
    let b: Vec<String> = r.records().map(|x| x.unwrap()[1].to_owned()).collect();
    assert_eq!(b, ["high", "high", "low", "low"]);
    let json = Command::cargo_bin("graspopt")
        .unwrap()
        .args(["analyze", toml.to_str().unwrap(), "--format", "json"])
        .output()
        .unwrap();
    assert!(json.status.success());
    let v: serde_json::Value = serde_json::from_slice(&json.stdout).unwrap();
    assert_eq!(v["point"]["b"], "high");
}

#[test]
fn a_branch_variable_is_not_a_number_or_a_mode_and_lists_do_not_mix() {
    let check = |text: &str| {
        let (code, stderr) = common::check("s.toml", text);
        assert_eq!(code, 2, "{text}");
        stderr
    };
    // In a numeric expression.
    let e = check(&common::edit(
        &swept(),
        "force = [3, 0]",
        "force = [\"3*b\", 0]",
    ));
    assert!(e.contains("branch variable") && e.contains("force"), "{e}");
    // As a mode.
    let e = check(&common::edit_n(
        &swept(),
        "mode = \"rolling\"\n",
        "mode = \"b\"\n",
        2,
    ));
    assert!(e.contains("holds branches, not contact modes"), "{e}");
    // Mixed with a number.
    let e = check(&common::edit(
        &swept(),
        "b = { values = [\"high\", \"low\"] }",
        "b = { values = [\"high\", 1] }",
    ));
    assert!(e.contains("sweep.b.values[1]"), "{e}");
    // A numeric variable named in `branch`.
    let e = check(&common::edit(
        &swept(),
        "b = { values = [\"high\", \"low\"] }",
        "b = { values = [1, 2] }",
    ));
    assert!(e.contains("branch") && e.contains("\"b\""), "{e}");
}

#[test]
fn a_branch_value_that_is_no_branch_or_a_branch_variable_on_given_joints_is_named() {
    let check = |text: &str| {
        let (code, stderr) = common::check("s.toml", text);
        assert_eq!(code, 2, "{text}");
        assert_eq!(stderr.lines().count(), 1, "{stderr}");
        stderr
    };
    // Both values mistyped: neither a branch, a mode nor an expression.
    let e = check(&common::edit(
        &swept(),
        "b = { values = [\"high\", \"low\"] }",
        "b = { values = [\"hihg\", \"lwo\"] }",
    ));
    for part in [
        "sweep.b.values[0]",
        "\"hihg\"",
        "branch",
        "did you mean `high`",
    ] {
        assert!(e.contains(part), "{part:?} in {e}");
    }
    // One of them.
    let e = check(&common::edit(
        &swept(),
        "b = { values = [\"high\", \"low\"] }",
        "b = { values = [\"high\", \"lo\"] }",
    ));
    assert!(
        e.contains("sweep.b.values[1]") && e.contains("\"lo\""),
        "{e}"
    );
    // A numeric variable named as a branch says what it holds.
    let e = check(&common::edit(
        &swept(),
        "b = { values = [\"high\", \"low\"] }",
        "b = { values = [1, 2] }",
    ));
    assert!(
        e.contains("finger[0].branch") && e.contains("holds numbers"),
        "{e}"
    );
    // A branch variable on a finger whose joint values are given, as a constant branch.
    let e = check(&common::edit(
        &swept(),
        "branch = \"b\"",
        "branch = \"b\"\nangles = [0.7, 1.5]",
    ));
    assert!(e.contains("finger[0].branch") && e.contains("given"), "{e}");
}
