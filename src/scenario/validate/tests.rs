//! Unit tests of the validation of a raw scenario into a [`Scenario`](crate::scenario::Scenario).

use super::*;

/// Example 1 of the paper, sliding (one file of `scenarios/`, inlined so that these
/// tests do not depend on it).
const EX1: &str = r#"name = "ex1"
[[finger]]
name = "f1"
links = [0.03, 0.03]
angles = ["pi/4", "pi/2"]
tip_radius = 0.005
stiffness = [1, 1]
force = [3, 0]
[finger.contact]
point = [0.02, 0]
normal = 0
curvature = 100
mode = "sliding"
[[finger]]
name = "f2"
links = [0.03, 0.03]
angles = ["3*pi/4", "-pi/2"]
tip_radius = 0.005
stiffness = [1, 1]
force = [-3, 0]
[finger.contact]
point = [-0.02, 0]
normal = "pi"
curvature = 100
mode = "sliding"
"#;

fn edit(from: &str, to: &str) -> String {
    assert!(EX1.contains(from), "{from:?}");
    EX1.replacen(from, to, 1)
}

fn err(text: &str) -> String {
    Scenario::from_toml(text).unwrap_err().to_string()
}

#[test]
fn constant_expressions_are_folded_and_swept_ones_kept() {
    let s = Scenario::from_toml(
        &(edit("tip_radius = 0.005", "tip_radius = \"0.01/2\"")
            + "[sweep]\nq = { values = [0.1] }\n"),
    )
    .unwrap();
    assert_eq!(s.fingers[0].tip_radius, Param::Const(0.005));
    let s = Scenario::from_toml(
        &(edit("angles = [\"pi/4\"", "angles = [\"q\"") + "[sweep]\nq = { values = [0.1] }\n"),
    )
    .unwrap();
    assert!(!s.fingers[0].joints[0].q.as_ref().unwrap().is_constant());
    assert!(s.warnings.is_empty());
    assert_eq!(s.fingers[0].joints.len(), 2);
    assert_eq!(s.fingers[0].tip, [Param::Const(0.03), Param::ZERO]);
}

#[test]
fn a_constant_rule_is_a_scenario_error_with_path_and_value() {
    assert_eq!(
        err(&edit("tip_radius = 0.005", "tip_radius = \"-0.005\"")),
        "finger[0].tip_radius: must be > 0 (got -0.005)"
    );
    assert_eq!(
        err(&edit("stiffness = [1, 1]", "stiffness = [[1, 2], [2, 1]]")),
        "finger[0].stiffness: must be symmetric positive definite (got [[1, 2], [2, 1]])"
    );
    assert_eq!(
        err(&(EX1.to_owned() + "[forces]\nassign = \"min_max\"\ngrip = 2\nlimit = 1\n")),
        "forces.limit: must be ≥ grip (got 1)"
    );
    assert_eq!(
        err(&edit("curvature = 100", "radius = 0")),
        "finger[0].contact.radius: must not be 0 (use curvature = 0 for a flat surface) (got 0)"
    );
    let e = err(&edit("curvature = 100", "curvature = -300"));
    assert!(
        e.starts_with("finger[0].contact.curvature: κo + κf must be > 0"),
        "{e}"
    );
    assert!(e.contains("κo = -300, κf = 1/tip_radius = 200"), "{e}");
}

#[test]
fn the_same_rule_with_a_swept_input_is_left_to_the_points() {
    let sweep = "[sweep]\ns = { values = [-1, 1] }\n";
    for (from, to) in [
        ("tip_radius = 0.005", "tip_radius = \"0.005*s\""),
        ("stiffness = [1, 1]", "stiffness = [[\"s\", 2], [2, 1]]"),
        ("curvature = 100", "curvature = \"-300*s\""),
        ("curvature = 100", "radius = \"0.01*(s + 1)\""),
        // A swept fixed base: once a NaN placeholder made this a scenario error.
        (
            "links = [0.03, 0.03]",
            "base = [\"0.025*s\", -0.04, 0]\nlinks = [0.03, 0.03]",
        ),
    ] {
        let text = edit(from, to) + sweep;
        assert!(
            Scenario::from_toml(&text).is_ok(),
            "{to}: {:?}",
            Scenario::from_toml(&text)
        );
    }
    // A constant base that misses is caught whatever else is swept.
    let text = edit(
        "links = [0.03, 0.03]",
        "base = [0.025, -0.04, 0]\nlinks = [0.03, 0.03]",
    )
    .replacen("curvature = 100", "curvature = \"100*s\"", 1)
        + sweep;
    assert!(matches!(
        Scenario::from_toml(&text),
        Err(ScenarioError::BaseMiss { ref path, .. }) if path == "finger[0].base"
    ));
}

#[test]
fn choices_come_from_their_tables() {
    let rolling = edit("mode = \"sliding\"", "mode = \"rolling\"\nfriction = 0.5");
    let forces = |assign: &str| {
        Scenario::from_toml(&format!(
            "{rolling}[forces]\nassign = \"{assign}\"\ngrip = 1\nlimit = 5\n"
        ))
    };
    for (name, method) in ASSIGN_METHODS {
        let s = forces(name).unwrap();
        assert_eq!(s.assign_method(), *method, "{name}");
    }
    let e = forces("min_nrom").unwrap_err().to_string();
    assert!(e.contains("did you mean `min_norm`"), "{e}");
    let s = Scenario::from_toml(&format!("{EX1}[select]\nobjective = \"lambda_min\"\n")).unwrap();
    assert_eq!(s.select.map(|s| s.objective), Some(Objective::LambdaMin));
}

#[test]
fn chains_in_both_forms_and_their_conflicts() {
    let general = edit(
            "links = [0.03, 0.03]\nangles = [\"pi/4\", \"pi/2\"]",
            "joints = [{ q = \"pi/4\" }, { q = \"pi/2\", offset = [0.03, 0, 0], type = \"prismatic\" }]\ntip = [0.03, 0]",
        );
    let s = Scenario::from_toml(&general).unwrap();
    assert_eq!(s.fingers[0].joints[1].kind, JointType::Prismatic);
    assert_eq!(s.fingers[0].joints[1].offset[0], Param::Const(0.03));
    let e = err(&edit(
        "links = [0.03, 0.03]",
        "links = [0.03, 0.03]\nbase = [0, 0, 0]\nbase_angle = 0",
    ));
    assert_eq!(
        e,
        "finger[0]: give `base_angle` or a fixed `base`, not both"
    );
    let e = err(&edit("links = [0.03, 0.03]", "links = [0.03, 0.03, 0.01]"));
    assert!(
        e.starts_with("finger[0].angles: has 2 entries but `links` has 3"),
        "{e}"
    );
    let e = err(&edit("links = [0.03, 0.03]", "links = [0.03]"));
    assert_eq!(
        e,
        "finger[0].links: a finger needs at least two joints, found 1"
    );
}

#[test]
fn sweep_variables() {
    let names = Scenario::from_toml(
        &(EX1.to_owned() + "[sweep]\nb = { values = [1] }\na = { from = 0, to = 1, steps = 3 }\n"),
    )
    .unwrap();
    let order: Vec<&str> = names.grid.vars.iter().map(|v| v.name.as_str()).collect();
    assert_eq!(order, ["b", "a"], "declaration order");
    assert_eq!(names.warnings.len(), 2);
    assert!(err(&(EX1.to_owned() + "[sweep]\nsin = { values = [1] }\n")).contains("identifier"));
    assert!(err(&(EX1.to_owned() + "[sweep]\na = { values = [] }\n")).contains("must not be empty"));
}
