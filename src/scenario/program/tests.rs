//! Unit tests of the per-point program: the compiled bindings against the general path, and
//! which fingers' placements, hand solves and collision tests are tabled.

use super::*;
use crate::forces::equilibrium::AssignMethod;
use crate::mechanics::contact::ContactMode;
use crate::scenario::spec::ContactGeometry;

const BASE: &str = r#"name = "t"
[object]
mass = "m"
[sweep]
m = { values = [1, -1] }
s = { values = [1, 0] }
k = { values = ["rolling", "sliding"] }
[forces]
assign = "min_max"
grip = 1
limit = "1 + m"
[[finger]]
name = "a"
links = [0.03, 0.03]
angles = ["pi/4", "pi/2"]
tip_radius = 0.005
stiffness = [["s", 0], [0, 1]]
[finger.contact]
point = [0.02, 0]
normal = 0
radius = "0.01*s"
mode = "k"
friction = 0.5
"#;

fn scenario() -> Scenario {
    Scenario::from_toml(BASE).unwrap()
}

#[test]
fn the_program_equals_the_general_path_at_every_point() {
    let s = scenario();
    let program = s.compile();
    let mut fast = program.grasp();
    let mut slow = s.empty_grasp();
    let mut vars = vec![0.0; 3];
    for index in 0..s.len() {
        s.grid.point(index, &mut vars);
        let a = program.instantiate(&s, &vars, &mut fast);
        let b = s.instantiate(Some(&vars), &mut slow);
        assert_eq!(a.is_ok(), b.is_ok(), "point {index}");
        if a.is_ok() {
            assert_eq!(fast, slow, "point {index}");
        }
        assert_eq!(
            program.force_bounds(&s, &vars),
            s.force_bounds(Some(&vars)),
            "point {index}"
        );
    }
}

#[test]
fn swept_rules_give_point_errors_naming_the_field() {
    let s = scenario();
    let program = s.compile();
    let mut g = program.grasp();
    // m = -1: the mass rule (limit 0 < grip too, but the grasp is checked first).
    let e = program
        .instantiate(&s, &[-1.0, 1.0, 0.0], &mut g)
        .unwrap_err();
    assert_eq!(e.field.to_string(), "object.mass");
    assert_eq!(e.problem, PointProblem::Rule("must be ≥ 0"));
    // s = 0: the radius 0 cannot be stored (before the stiffness rule is reached).
    let e = program
        .instantiate(&s, &[1.0, 0.0, 0.0], &mut g)
        .unwrap_err();
    assert_eq!(e.field.to_string(), "finger[0].contact.radius");
    let e = program.force_bounds(&s, &[-1.0, 1.0, 0.0]).unwrap_err();
    assert_eq!(e.to_string(), "forces.limit: must be ≥ grip");
    assert_eq!(
        program.force_bounds(&s, &[1.0, 1.0, 0.0]),
        Ok(Some((
            ForceMethod::Program(AssignMethod::MinMax),
            1.0,
            Some(2.0)
        )))
    );
    // The mode variable.
    program.instantiate(&s, &[1.0, 1.0, 1.0], &mut g).unwrap();
    assert_eq!(g.fingers[0].contact.mode, ContactMode::Sliding);
    program.instantiate(&s, &[1.0, 1.0, 0.0], &mut g).unwrap();
    assert_eq!(g.fingers[0].contact.mode, ContactMode::Rolling);
}

#[test]
fn only_swept_rules_are_kept_per_point() {
    let s = scenario();
    let p = s.compile();
    assert_eq!(
        p.rules,
        vec![Rule::Mass, Rule::Weight, Rule::JointStiffness(0)]
    );
    assert_eq!(p.force_rules, vec![Rule::Limit]);
    assert_eq!(p.bindings.len(), 3, "mass, s11, radius");
    assert_eq!(p.force_bindings.len(), 1);
    let constant = Scenario::from_toml(
        &BASE
            .replace("\"0.01*s\"", "0.01")
            .replace("[\"s\", 0]", "[1, 0]")
            .replace("\"m\"", "1")
            .replace("\"1 + m\"", "2"),
    )
    .unwrap();
    let p = constant.compile();
    assert!(p.rules.is_empty() && p.force_rules.is_empty() && p.bindings.is_empty());
}

#[test]
fn without_values_only_constants_are_written_and_checked() {
    let s = scenario();
    let mut g = s.empty_grasp();
    s.instantiate(None, &mut g).unwrap();
    assert_eq!(g.object.mass, 0.0, "swept: left at zero");
    assert_eq!(g.fingers[0].tip_radius, 0.005);
    assert_eq!(
        s.force_bounds(None),
        Ok(Some((
            ForceMethod::Program(AssignMethod::MinMax),
            1.0,
            None
        )))
    );
}

#[test]
fn collision_results_are_tabled_where_their_inputs_repeat() {
    use Touch::{ByValue, Constant};
    let text = std::fs::read_to_string("tests/data/bracket_fixture.toml").unwrap();
    let touches = |text: &str| Scenario::from_toml(text).unwrap().compile().touches;
    // Three locators swept along the edges (placement per value), the clamp at a set place.
    assert_eq!(
        touches(&text),
        vec![Some(ByValue), Some(ByValue), Some(ByValue), Some(Constant)]
    );
    // A swept tip radius: that finger is computed at every point.
    let radius = text.replacen("tip_radius = 0.003", "tip_radius = \"0.003 + 0.01*s1\"", 1);
    assert_eq!(
        touches(&radius),
        vec![None, Some(ByValue), Some(ByValue), Some(Constant)]
    );
    // A swept base angle of the clamp.
    let angle = text.replace("base_angle = \"5*pi/4\"", "base_angle = \"5*pi/4 + s1\"");
    assert_eq!(
        touches(&angle),
        vec![Some(ByValue), Some(ByValue), Some(ByValue), None]
    );
    // A swept object pose moves every finger relative to the object.
    let pose = text.replace("mass = 0.05", "mass = 0.05\npose = [0, 0, \"0.01*s1\"]");
    assert_eq!(touches(&pose), vec![None; 4]);
    // Without a shape there is no collision test.
    assert_eq!(touches(BASE), vec![None]);
}

#[test]
fn a_hand_built_scenario_with_a_bad_constant_fails_every_point() {
    let mut s = scenario();
    if let ContactGeometry::Given { curvature, .. } = &mut s.fingers[0].contact.geometry {
        *curvature = super::super::spec::CurvatureSpec::Radius(Param::ZERO);
    }
    let p = s.compile();
    let mut g = p.grasp();
    let e = p.instantiate(&s, &[1.0, 1.0, 0.0], &mut g).unwrap_err();
    assert_eq!(e.field.to_string(), "finger[0].contact.radius");
}
