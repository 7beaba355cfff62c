//! Shape values that depend on a sweep variable (`docs/scenario.md#objectshape`: "A
//! shape value that depends on a sweep variable changes the perimeter per point; `at` stays a
//! fraction"): each point equals the same grasp written with that value as a constant, a
//! point whose value makes the outline invalid (a fillet too large) is an `invalid_input` row
//! and the sweep goes on, and the object defaults (mass of a density, centre of gravity,
//! inertia) come from each point's own outline.

mod common;

use assert_cmd::Command;
use graspopt::model::status::Status;
use graspopt::run::point::PointEvaluator;

const PLANNED: &str = include_str!("../scenarios/paper_ex1_planned.toml");

const A: [f64; 4] = [0.018, 0.02, 0.022, 0.03];

/// Example 1 planned with the ellipse's first semi-axis swept over `A`.
fn swept() -> String {
    common::edit(PLANNED, "semi_axes = [0.02,", "semi_axes = [\"a\",")
        + "[sweep]\na = { values = [0.018, 0.02, 0.022, 0.03] }\n"
}

fn constant(a: f64) -> String {
    common::edit(
        PLANNED,
        "semi_axes = [0.02,",
        &format!("semi_axes = [{a:?},"),
    )
}

#[test]
fn each_point_equals_the_grasp_with_that_semi_axis_as_a_constant() {
    let text = swept();
    let s = common::scenario(&text);
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    let mut ev = PointEvaluator::new(&s);
    let mut statuses = Vec::new();
    // Forward and back again: the outlines kept by the evaluator give the same points.
    for index in [0, 1, 2, 3, 2, 0, 3, 1] {
        let a = ev.evaluate(index).clone();
        let grasp = ev.grasp().clone();
        let c = common::scenario(&constant(A[index as usize]));
        let mut cv = PointEvaluator::new(&c);
        let b = cv.evaluate(0).clone();
        assert_eq!(a.status, b.status, "a = {}", A[index as usize]);
        assert_eq!(a.h, b.h, "a = {}", A[index as usize]);
        assert_eq!(a.plan(), b.plan(), "a = {}", A[index as usize]);
        assert_eq!(&grasp, cv.grasp(), "a = {}", A[index as usize]);
        // The perimeter changes, the fraction stays: s = 0 is (a, 0) at every point.
        let p = ev.grasp().fingers[0].contact.point;
        assert!(
            (p.x - A[index as usize]).abs() < 1e-15 && p.y.abs() < 1e-15,
            "{p:?}"
        );
        statuses.push(a.status);
    }
    // At a = 0.02 it is the paper's grasp (ok); the others move the contacts.
    assert_eq!(statuses[1], Status::Ok);
}

/// A rounded square plate whose corner radius is swept, one value too large for its edges.
const PLATE: &str = r#"name = "plate"
[object]
mass = 0.1
gravity = [0, 0]
[object.shape]
type = "rectangle"
size = [0.04, 0.04]
corner_radius = "r"
[sweep]
r = { values = [0.002, 0.025, 0.005] }
[[finger]]
name = "f1"
links = [0.03, 0.03]
angles = ["pi/4", "pi/2"]
tip_radius = 0.005
stiffness = [1, 1]
force = [1, 0]
[finger.contact]
at = 0
mode = "sliding"
[[finger]]
name = "f2"
links = [0.03, 0.03]
angles = ["3*pi/4", "-pi/2"]
tip_radius = 0.005
stiffness = [1, 1]
force = [-1, 0]
[finger.contact]
at = 0.5
mode = "sliding"
"#;

#[test]
fn a_fillet_too_large_at_one_point_is_an_invalid_input_row() {
    let (dir, out) = common::sweep_text(PLATE);
    let mut r = csv::Reader::from_path(&out).unwrap();
    let h = r.headers().unwrap().clone();
    let status = h.iter().position(|c| c == "status").unwrap();
    let statuses: Vec<String> = r.records().map(|x| x.unwrap()[status].to_owned()).collect();
    assert_eq!(statuses[1], "invalid_input", "{statuses:?}");
    assert_ne!(statuses[0], "invalid_input", "{statuses:?}");
    assert_ne!(statuses[2], "invalid_input", "{statuses:?}");
    // The same value as a constant is a scenario error naming the key.
    let bad = PLATE.replace("corner_radius = \"r\"", "corner_radius = 0.025");
    let toml2 = dir.path().join("bad.toml");
    std::fs::write(&toml2, bad).unwrap();
    let o = Command::cargo_bin("graspopt")
        .unwrap()
        .args(["check", toml2.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("corner_radius"));
}

/// A quadrilateral plate whose top-left vertex moves with `r`, of areal density 1000 kg/m²
/// and no `com` or `inertia`, under gravity.
const MOVING_VERTEX: &str = r#"name = "moving_vertex"
[object]
density = 1000
[object.shape]
type = "polygon"
vertices = [[0.02, -0.02], [0.02, 0.02], ["-r", 0.02], [-0.02, -0.02]]
[sweep]
r = { values = [0.02, 0.03, 0.005] }
[[finger]]
name = "f1"
links = [0.03, 0.03]
angles = ["pi/4", "pi/2"]
tip_radius = 0.005
stiffness = [1, 1]
force = [1, 0]
[finger.contact]
at = 0
mode = "rolling"
friction = 1
[[finger]]
name = "f2"
links = [0.03, 0.03]
angles = ["3*pi/4", "-pi/2"]
tip_radius = 0.005
stiffness = [1, 1]
force = [-1, 0]
[finger.contact]
at = 0.5
mode = "rolling"
friction = 1
"#;

#[test]
fn each_point_takes_mass_centroid_and_inertia_from_its_own_outline() {
    // `[object]` with a shape: mass = density × area, `com` the centroid, `inertia` the uniform
    // shape's; with a swept vertex all three change per point, and each point equals the
    // scenario with that value as a constant (whose defaults come from its one outline).
    let s = common::scenario(MOVING_VERTEX);
    let mut ev = PointEvaluator::new(&s);
    let mut masses = Vec::new();
    for index in [0, 1, 2, 1, 0] {
        let r = [0.02, 0.03, 0.005][index as usize];
        let a = ev.evaluate(index).clone();
        let grasp = ev.grasp().clone();
        let c = common::scenario(&common::edit(
            MOVING_VERTEX,
            "[\"-r\", 0.02]",
            &format!("[{:?}, 0.02]", -r),
        ));
        let mut cv = PointEvaluator::new(&c);
        let b = cv.evaluate(0).clone();
        assert_eq!(&grasp.object, &cv.grasp().object, "r = {r}");
        assert_eq!(a.status, b.status, "r = {r}");
        assert_eq!(a.h, b.h, "r = {r}");
        assert!(a.modal_lambda_min.is_some(), "r = {r}");
        assert_eq!(a.modal_lambda_min, b.modal_lambda_min, "r = {r}");
        assert_eq!(a.natural_freq_min, b.natural_freq_min, "r = {r}");
        // The trapezoid's area by hand: (0.04 + 0.02 + r) / 2 × 0.04, times the density.
        let area = (0.04 + 0.02 + r) / 2.0 * 0.04;
        assert!(
            (grasp.object.mass - 1000.0 * area).abs() <= 1e-15,
            "r = {r}"
        );
        masses.push(grasp.object.mass);
    }
    assert!(masses[0] != masses[1] && masses[1] != masses[2]);
    // `outline --index` reports the point's mass too.
    let dir = tempfile::tempdir().unwrap();
    let toml = dir.path().join("m.toml");
    std::fs::write(&toml, MOVING_VERTEX).unwrap();
    let out = Command::cargo_bin("graspopt")
        .unwrap()
        .args([
            "outline",
            toml.to_str().unwrap(),
            "--index",
            "1",
            "--format",
            "json",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["mass"].as_f64(), Some(masses[1]));
}

#[test]
fn a_given_com_still_leaves_a_swept_shape_without_a_default_inertia() {
    let s = common::scenario(&common::edit(
        MOVING_VERTEX,
        "density = 1000",
        "density = 1000\ncom = [0, 0]",
    ));
    assert_eq!(s.object.inertia, None);
    let mut ev = PointEvaluator::new(&s);
    assert_eq!(ev.evaluate(1).modal_lambda_min, None);
    assert_eq!(
        ev.grasp().object.com,
        graspopt::math::geometry::Vec2::zeros()
    );
}

#[test]
fn natural_freq_takes_a_swept_shapes_mass_from_its_density() {
    // The mass field of a swept shape's density is 0 until each point's area is known: the
    // `natural_freq` objective asks the density instead.
    let ranked = format!("{MOVING_VERTEX}\n[select]\nobjective = \"natural_freq\"\n");
    let s = common::scenario(&ranked);
    let mut ev = PointEvaluator::new(&s);
    assert!(ev.evaluate(0).modal_lambda_min.is_some());
    let e =
        graspopt::scenario::Scenario::from_toml(&ranked.replace("density = 1000", "density = 0"))
            .unwrap_err()
            .to_string();
    assert!(
        e.contains("object.density") && e.contains("natural_freq"),
        "{e}"
    );
}
