//! `assign = "max_stability"` with a clamp of set force (`push`): a contact whose normal force
//! is fixed (grip = limit). Its cone rows `|γ| ≤ μ λ` are then bounds on γ alone, the very bounds
//! of γ's box; kept twice, they left the barrier's certificate loose wherever the optimum has the
//! clamp at the edge of its cone, and `maximize` failed there (on the `locators` branch the
//! point's status was `solver_failed`, on main a local optimum without a bound). Every point
//! here must have the status of a `min_norm` twin, and every `ok` one a certified global
//! optimum with the clamp at exactly its push.

mod common;

use common::{clamp_fixture, edit};

use graspopt::analysis::ForceOptimum;
use graspopt::model::status::Status;
use graspopt::run::point::PointEvaluator;
use graspopt::scenario::Scenario;

/// The L bracket of `scenarios/fixture_bracket.toml` (60 × 40 mm, 10 mm arms, 2 mm fillets,
/// 50 g) on three locators and a 20 N clamp in the inner fillet, at the locator places where
/// the failures were (`L1` at t = 0.06 of the bottom edge, `L3` at t = 0.82 of the left edge),
/// with `L2` swept along the bottom edge and `[forces] grip` over a range.
const BRACKET: &str = r#"name = "bracket_clamp"
[object]
mass = 0.05
gravity = [0, -9.81]
[object.shape]
type = "polygon"
vertices = [[0, 0], [0.06, 0], [0.06, 0.01], [0.01, 0.01], [0.01, 0.04], [0, 0.04]]
corner_radius = 0.002
[sweep]
grip = { values = [0.5, 1, 1.2, 1.6, 2, 2.5, 3] }
u2 = { from = 0.52, to = 0.98, steps = 24 }
[forces]
assign = "max_stability"
grip = "grip"
limit = 50
[select]
scale = [0.001, 0.001, "pi/180"]
[[finger]]
name = "L1"
locator = true
tip_radius = 0.003
stiffness = { prismatic = [1e6, 1e6] }
[finger.contact]
at = { edge = 0, t = 0.06 }
mode = "rolling"
friction = 0.2
[[finger]]
name = "L2"
locator = true
tip_radius = 0.003
stiffness = { prismatic = [1e6, 1e6] }
[finger.contact]
at = { edge = 0, t = "u2" }
mode = "rolling"
friction = 0.2
[[finger]]
name = "L3"
locator = true
tip_radius = 0.003
stiffness = { prismatic = [1e6, 1e6] }
[finger.contact]
at = { edge = 5, t = 0.82 }
mode = "rolling"
friction = 0.2
[[finger]]
name = "clamp"
locator = true
tip_radius = 0.0015
stiffness = { prismatic = [1e4, 1e4] }
[finger.contact]
at = { piece = 5, t = 0.5 }
mode = "rolling"
friction = 0.2
push = 20
"#;

/// Two locators and a clamp (a two-joint finger) on a 0.5 kg block, `[forces] grip` swept: the
/// clamp fixture of `tests/locators.rs` over the grip values the defect was reported at.
fn block() -> String {
    let text = clamp_fixture("max_stability", "limit = 50", "push = 20");
    let text = edit(&text, "grip = 1\n", "grip = \"grip\"\n");
    edit(
        &text,
        "[forces]\n",
        "[sweep]\ngrip = { values = [0.5, 1, 1.2, 1.6, 2, 2.5, 3, 5, 10] }\n[forces]\n",
    )
}

/// Per grid point of `text` (the clamp is its last contact): the status under `max_stability`
/// equals the `min_norm` twin's, never `solver_failed`; an `ok` point is a certified global
/// optimum (relative gap ≤ 1e-6) with the clamp pushing exactly 20 N. Returns the number of
/// `ok` points and of the others.
fn same_status_as_min_norm_and_certified(text: &str) -> (usize, usize) {
    let ms: Scenario = common::scenario(text);
    let mn: Scenario = common::scenario(&edit(
        text,
        "assign = \"max_stability\"",
        "assign = \"min_norm\"",
    ));
    let mut most = PointEvaluator::new(&ms);
    let mut least = PointEvaluator::new(&mn);
    let (mut ok, mut other) = (0, 0);
    for index in 0..ms.len() {
        let want = least.evaluate(index).status;
        let a = most.evaluate(index);
        assert_ne!(a.status, Status::SolverFailed, "point {index}");
        assert_eq!(a.status, want, "point {index}: max_stability vs min_norm");
        if a.status != Status::Ok {
            other += 1;
            continue;
        }
        ok += 1;
        assert_eq!(a.force_optimum, Some(ForceOptimum::Global), "point {index}");
        let value = a.force_objective.expect("an objective");
        let gap = a.force_gap.expect("a certified gap");
        assert!(
            (0.0..=1e-6 * value.abs().max(1.0)).contains(&gap),
            "point {index}: gap {gap} at {value}"
        );
        let pose = most.grasp().object.pose;
        let clamp = most.grasp().fingers.last().expect("a clamp");
        let push = clamp.force.dot(&clamp.contact_frame(&pose).n);
        assert!(
            (push - 20.0).abs() <= 1e-13 * 20.0,
            "point {index}: clamp λ = {push}"
        );
    }
    (ok, other)
}

#[test]
fn a_clamp_at_the_edge_of_its_cone_gets_certified_optima_over_a_range_of_grips() {
    let (ok, other) = same_status_as_min_norm_and_certified(BRACKET);
    // 149 of the 168 points have forces (143 of them were uncertified before); the rest are
    // infeasible under both methods.
    assert_eq!((ok, other), (149, 19));
}

#[test]
fn the_block_clamp_is_certified_at_every_grip() {
    let (ok, other) = same_status_as_min_norm_and_certified(&block());
    assert_eq!((ok, other), (9, 0));
}
