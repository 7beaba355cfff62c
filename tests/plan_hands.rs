//! Fixed hands: joint values by inverse kinematics, `branch`, `limits`, and the statuses
//! `unreachable`, `joint_limit` and `singular` (a continuum of solutions), each on a
//! constructed case; and the file errors of these keys.

use assert_cmd::Command;
use graspopt::model::status::Status;
use graspopt::run::point::PointEvaluator;
use graspopt::scenario::Scenario;

const PLANNED: &str = include_str!("../scenarios/paper_ex1_planned.toml");
const WRITTEN: &str = include_str!("../scenarios/paper_ex1_rolling.toml");

/// The planned Example 1 with `from` replaced by `to` (exactly once).
fn edit(text: &str, from: &str, to: &str) -> String {
    assert_eq!(text.matches(from).count(), 1, "{from:?}");
    text.replacen(from, to, 1)
}

fn status_and_h(text: &str) -> (Status, bool) {
    let s = Scenario::from_toml(text).unwrap();
    let mut e = PointEvaluator::new(&s);
    let a = e.evaluate(0);
    (a.status, a.h.is_some())
}

#[test]
fn a_base_out_of_reach_is_unreachable_and_builds_nothing() {
    let text = edit(
        PLANNED,
        "base = [0.025, \"-0.03*sqrt(2)\", 0]",
        "base = [0.025, -0.2, 0]",
    );
    assert_eq!(status_and_h(&text), (Status::Unreachable, false));
    // Swept: only the points out of reach.
    let text = edit(
        PLANNED,
        "base = [0.025, \"-0.03*sqrt(2)\", 0]",
        "base = [0.025, \"y\", 0]",
    ) + "[sweep]\ny = { values = [-0.2, -0.04, -0.0601] }\n";
    let s = Scenario::from_toml(&text).unwrap();
    let mut e = PointEvaluator::new(&s);
    assert_eq!(e.evaluate(0).status, Status::Unreachable);
    assert_ne!(e.evaluate(1).status, Status::Unreachable);
    // |(0, 0.0601)| > l1 + l2 = 0.06
    assert_eq!(e.evaluate(2).status, Status::Unreachable);
}

#[test]
fn a_continuum_of_solutions_is_singular_and_builds_nothing() {
    // Equal links and the tip-circle centre on joint 1's axis: every q1 reaches it.
    let text = edit(
        PLANNED,
        "base = [0.025, \"-0.03*sqrt(2)\", 0]",
        "base = [0.025, 0, 0]",
    );
    assert_eq!(status_and_h(&text), (Status::Singular, false));
}

#[test]
fn solved_values_outside_their_limits_are_joint_limit_and_keep_h() {
    // q1 = π/4 ≈ 0.785 is outside [0, 0.5].
    let text = edit(
        PLANNED,
        "branch = \"high\"",
        "branch = \"high\"\nlimits = [[0, 0.5], [-3.2, 3.2]]",
    );
    assert_eq!(status_and_h(&text), (Status::JointLimit, true));
    // Inside its limits the grasp is ok; a revolute range shifted by 2π contains it too.
    let text = edit(
        PLANNED,
        "branch = \"high\"",
        "branch = \"high\"\nlimits = [[\"2*pi\", \"2*pi + 1\"], [0, 2]]",
    );
    let s = Scenario::from_toml(&text).unwrap();
    let mut e = PointEvaluator::new(&s);
    assert_eq!(e.evaluate(0).status, Status::Ok);
    let q1 = e.grasp().fingers[0].chain().unwrap().joints()[0].q;
    assert!((q1 - (2.0 * std::f64::consts::PI + std::f64::consts::FRAC_PI_4)).abs() < 1e-12);
    // The other branch of finger 1 (q2 = −π/2) is outside [0, 2]: joint_limit, not the
    // other branch.
    let text = edit(
        PLANNED,
        "branch = \"high\"",
        "branch = \"low\"\nlimits = [[-4, 4], [0, 2]]",
    );
    assert_eq!(status_and_h(&text).0, Status::JointLimit);
}

#[test]
fn a_solved_value_on_its_limit_is_inside_it() {
    // Inverse kinematics solves Example 1's joint values to a few ulps of (π/4, π/2) and
    // (3π/4, −π/2) (f2's q2 to −π/2 − 5e-15): limits written as those exact values hold them,
    // as inclusive limits promise; moved by 1e-9 they do not.
    let on = |d: &str| {
        let text = edit(
            PLANNED,
            "branch = \"high\"",
            "branch = \"high\"\nlimits = [[\"pi/4\", \"pi/4\"], [\"pi/2\", \"pi/2\"]]",
        );
        edit(
            &text,
            "branch = \"low\"",
            &format!(
                "branch = \"low\"\nlimits = [[\"3*pi/4\", \"3*pi/4\"], [\"-pi/2{d}\", \"-pi/2{d}\"]]"
            ),
        )
    };
    assert_eq!(status_and_h(&on("")), (Status::Ok, true));
    let s = Scenario::from_toml(&on("")).unwrap();
    let mut e = PointEvaluator::new(&s);
    assert_eq!(e.evaluate(0).status, Status::Ok);
    let q2 = e.grasp().fingers[1].chain().unwrap().joints()[1].q;
    assert!(
        q2 != -std::f64::consts::FRAC_PI_2 && (q2 + std::f64::consts::FRAC_PI_2).abs() < 1e-13,
        "{q2}"
    );
    assert_eq!(status_and_h(&on(" + 1e-9")), (Status::JointLimit, true));
}

#[test]
fn limits_apply_to_given_joint_values() {
    let text = edit(
        WRITTEN,
        "angles = [\"pi/4\", \"pi/2\"]",
        "angles = [\"pi/4\", \"pi/2\"]\nlimits = [[-1, 1], [0, 1.5]]",
    );
    assert_eq!(status_and_h(&text), (Status::JointLimit, true));
    let text = edit(
        WRITTEN,
        "angles = [\"pi/4\", \"pi/2\"]",
        "angles = [\"pi/4\", \"pi/2\"]\nlimits = [[-1, 1], [0, 1.6]]",
    );
    assert_eq!(status_and_h(&text).0, Status::Ok);
}

#[test]
fn the_planning_statuses_keep_their_order() {
    let order = [
        Status::InvalidInput,
        Status::Corner,
        Status::Unreachable,
        Status::JointLimit,
        Status::Collision,
        Status::Infeasible,
        Status::SolverFailed,
        Status::Singular,
    ];
    assert_eq!(&Status::ALL[..order.len()], &order);
    assert!(order.windows(2).all(|w| w[0] < w[1]));
    assert!(!Status::Corner.has_stiffness() && !Status::Unreachable.has_stiffness());
    assert!(Status::JointLimit.has_stiffness() && Status::Collision.has_stiffness());
}

/// `graspopt check` on `text`: exit code and stderr.
fn check(name: &str, text: &str) -> (i32, String) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(name);
    std::fs::write(&path, text).unwrap();
    let out = Command::cargo_bin("graspopt")
        .unwrap()
        .arg("check")
        .arg(&path)
        .output()
        .unwrap();
    (
        out.status.code().unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    )
}

fn rejects(name: &str, text: &str, fragments: &[&str]) {
    let (code, stderr) = check(name, text);
    assert_eq!(code, 2, "{stderr}");
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(
        stderr.contains(name) && !stderr.contains("panicked"),
        "{stderr}"
    );
    for f in fragments {
        assert!(stderr.contains(f), "{stderr:?} lacks {f:?}");
    }
}

#[test]
fn bad_hand_keys_are_scenario_errors() {
    assert_eq!(check("ok.toml", PLANNED), (0, String::new()));
    rejects(
        "branch.toml",
        &edit(PLANNED, "branch = \"high\"", "branch = \"hihg\""),
        &["finger[0].branch", "\"hihg\"", "did you mean `high`"],
    );
    rejects(
        "given.toml",
        &edit(
            WRITTEN,
            "angles = [\"pi/4\", \"pi/2\"]",
            "angles = [\"pi/4\", \"pi/2\"]\nbranch = \"low\"",
        ),
        &["finger[0].branch", "\"low\"", "given"],
    );
    rejects(
        "reversed.toml",
        &edit(PLANNED, "branch = \"high\"", "limits = [[1, 0], [0, 1]]"),
        &["finger[0].limits", "lo 1 > hi 0", "[[1, 0], [0, 1]]"],
    );
    let general = edit(
        PLANNED,
        "links = [0.03, 0.03]\nbase = [0.025, \"-0.03*sqrt(2)\", 0]\nbranch = \"high\"",
        "joints = [{ q = 0.1 }, { offset = [0.03, 0, 0] }]\ntip = [0.03, 0]\nbase = [0.025, \"-0.03*sqrt(2)\", 0]",
    );
    rejects(
        "partial.toml",
        &general,
        &["finger[0].joints", "1 of 2 joints"],
    );
    rejects(
        "derived.toml",
        &edit(WRITTEN, "angles = [\"pi/4\", \"pi/2\"]", ""),
        &["finger[0]", "`links` needs `angles`"],
    );
}

#[test]
fn the_general_chain_form_is_solved_too() {
    let general = edit(
        PLANNED,
        "links = [0.03, 0.03]\nbase = [0.025, \"-0.03*sqrt(2)\", 0]\nbranch = \"high\"",
        "joints = [{}, { offset = [0.03, 0, 0] }]\ntip = [0.03, 0]\nbase = [0.025, \"-0.03*sqrt(2)\", 0]",
    );
    let a = Scenario::from_toml(PLANNED).unwrap();
    let b = Scenario::from_toml(&general).unwrap();
    let (mut ea, mut eb) = (PointEvaluator::new(&a), PointEvaluator::new(&b));
    let ha = ea.evaluate(0).h.unwrap();
    let hb = eb.evaluate(0).h.unwrap();
    assert_eq!(ha, hb);
}
