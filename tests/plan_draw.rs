//! `draw` with `[object.shape]`: the object is the outline's closed boundary polyline (mapped
//! into Σb by the object pose), not the contact arcs.

use graspopt::present::draw::{draw_point, ModeIndex, Role, Shape};
use graspopt::scenario::Scenario;

#[test]
fn a_shaped_object_is_drawn_as_its_closed_outline() {
    let text = include_str!("../scenarios/plan_svg_outline.toml");
    let s = Scenario::from_toml(text).unwrap();
    let outline = &s.object.shape.as_ref().unwrap().outline;
    let picture = draw_point(&s, 5, ModeIndex::WEAKEST);
    let objects: Vec<&Shape> = picture
        .items
        .iter()
        .filter(|i| i.role == Role::Object)
        .map(|i| &i.shape)
        .collect();
    assert_eq!(objects.len(), 1, "one outline");
    let Shape::Polyline { points, closed } = objects[0] else {
        panic!("the outline is a polyline")
    };
    assert!(*closed);
    assert!(points.len() >= 256);
    // The object pose is the identity: every point is on the boundary.
    let worst = points
        .iter()
        .map(|p| outline.signed_distance(*p).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-12, "{worst:e}");
}

/// The committed pictures of the planning scenarios are what `graspopt draw` writes: the best
/// point of a scenario with `[select]`, grid point 0 otherwise.
#[test]
fn shipped_planning_pictures_are_what_draw_writes() {
    for (name, best) in [
        ("paper_ex1_planned", false),
        ("plan_three_finger_ellipse", true),
        ("plan_fixture_plate", true),
        ("plan_svg_outline", true),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join(format!("{name}.svg"));
        let scenario = format!("scenarios/{name}.toml");
        let mut args = vec!["draw", scenario.as_str(), "-o", out.to_str().unwrap()];
        if best {
            args.push("--best");
        }
        assert_cmd::Command::cargo_bin("graspopt")
            .unwrap()
            .args(&args)
            .assert()
            .success();
        let fresh = std::fs::read(&out).unwrap();
        let committed = std::fs::read(format!("results/{name}.svg")).unwrap();
        assert!(
            fresh == committed,
            "results/{name}.svg is not what `graspopt draw` writes: regenerate it"
        );
        // The caption gives the lowest natural frequency where the object has mass (and so,
        // from its shape, an inertia).
        let massive = name != "paper_ex1_planned" && name != "plan_svg_outline";
        assert_eq!(
            String::from_utf8_lossy(&fresh).contains("natural_freq_min = "),
            massive,
            "{name}"
        );
    }
}
