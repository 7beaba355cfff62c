//! `analyze --format json` at points where nothing is built (`corner`, `unreachable`, an
//! inverse-kinematics `singular`): every finger is listed with what is known there, its
//! contact point (and normal and curvature off a corner), its base and the joint values of
//! the fingers that were solved, and the analysis' values null, so that a user can see
//! where the failure is. The values equal those of the CSV columns of the same point.

mod common;

use assert_cmd::Command;
use serde_json::Value;
use std::f64::consts::PI;

const PLANNED: &str = include_str!("../scenarios/paper_ex1_planned.toml");

fn analyze(text: &str) -> Value {
    let dir = tempfile::tempdir().unwrap();
    let toml = dir.path().join("s.toml");
    std::fs::write(&toml, text).unwrap();
    let out = Command::cargo_bin("graspopt")
        .unwrap()
        .args(["analyze", toml.to_str().unwrap(), "--format", "json"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // The text form lists the contacts too and does not fail.
    let text_out = Command::cargo_bin("graspopt")
        .unwrap()
        .args(["analyze", toml.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(text_out.status.success());
    assert!(String::from_utf8_lossy(&text_out.stdout).contains("contact at"));
    serde_json::from_slice(&out.stdout).unwrap()
}

fn nums(v: &Value) -> Vec<f64> {
    serde_json::from_value(v.clone()).unwrap()
}

/// The analysis' keys of a finger that was not analysed: null, as the CSV's fields are empty
/// (`ok` too: `<name>_ok` is empty there).
const ANALYSIS_KEYS: [&str; 10] = [
    "force",
    "force_parts",
    "tau",
    "q_c",
    "joint_stiffness",
    "G",
    "H",
    "u_alpha_alpha",
    "status",
    "ok",
];

fn assert_unanalysed(f: &Value) {
    for k in ANALYSIS_KEYS {
        assert!(f[k].is_null(), "{k} = {}", f[k]);
    }
}

#[test]
fn an_unreachable_point_lists_every_finger_with_its_contact_and_base() {
    // Finger 1's base moved far below: out of reach.
    let text = PLANNED.replacen(
        "base = [0.025, \"-0.03*sqrt(2)\", 0]",
        "base = [0.025, -0.2, 0]",
        1,
    );
    let v = analyze(&text);
    assert_eq!(v["status"], "unreachable");
    let fingers = v["fingers"].as_array().unwrap();
    assert_eq!(fingers.len(), 2);
    let (f1, f2) = (&fingers[0], &fingers[1]);
    assert_eq!(
        (f1["name"].as_str(), f2["name"].as_str()),
        (Some("f1"), Some("f2"))
    );
    assert_eq!(f1["mode"], "rolling");
    for f in fingers {
        assert_unanalysed(f);
    }
    // The contacts at s = 0 (a, 0) and s = 0.5 (−a, 0) of the ellipse, normals 0 and π.
    let p1 = nums(&f1["contact"]["point"]);
    assert!(
        (p1[0] - 0.02).abs() < 1e-15 && p1[1].abs() < 1e-15,
        "{p1:?}"
    );
    assert!(f1["contact"]["normal"].as_f64().unwrap().abs() < 1e-12);
    assert!((f1["contact"]["curvature"].as_f64().unwrap() - 100.0).abs() < 1e-9);
    let p2 = nums(&f2["contact"]["point"]);
    assert!(
        (p2[0] + 0.02).abs() < 1e-15 && p2[1].abs() < 1e-15,
        "{p2:?}"
    );
    let n2 = f2["contact"]["normal"].as_f64().unwrap();
    assert!(
        n2 > -PI && n2 <= PI && (n2.abs() - PI).abs() < 1e-12,
        "{n2}"
    );
    // The fixed bases as given; finger 1 has no joint values, finger 2 its solved ones.
    assert_eq!(nums(&f1["base"]), vec![0.025, -0.2, 0.0]);
    assert!(f1["q"].is_null());
    let q2 = nums(&f2["q"]);
    assert!((q2[0] - 3.0 * PI / 4.0).abs() < 1e-12 && (q2[1] + PI / 2.0).abs() < 1e-12);
    assert_eq!(nums(&f2["base"])[0], -0.025);
}

#[test]
fn a_corner_point_has_the_point_and_null_normal_and_curvature() {
    // The top-right corner of a 0.04 m square is at s = 0.125.
    let text = &common::on_square("0.125", "");
    let v = analyze(text);
    assert_eq!(v["status"], "corner");
    let f = &v["fingers"][0];
    assert_unanalysed(f);
    assert_eq!(f["mode"], "sliding");
    let p = nums(&f["contact"]["point"]);
    assert!(
        (p[0] - 0.02).abs() < 1e-15 && (p[1] - 0.02).abs() < 1e-15,
        "{p:?}"
    );
    assert!(f["contact"]["normal"].is_null() && f["contact"]["curvature"].is_null());
    // Given joint values are the ones used; a derived base has no placement at a corner.
    assert_eq!(nums(&f["q"]), vec![PI / 4.0, PI / 2.0]);
    assert!(f["base"].is_null());
}

#[test]
fn a_built_point_keeps_every_analysis_value() {
    let v = analyze(PLANNED);
    assert_eq!(v["status"], "ok");
    for f in v["fingers"].as_array().unwrap() {
        for k in [
            "force",
            "force_parts",
            "tau",
            "q_c",
            "joint_stiffness",
            "G",
            "H",
            "status",
        ] {
            assert!(!f[k].is_null(), "{k}");
        }
        assert_eq!(f["ok"], Value::Bool(true));
        assert_eq!(f["status"], "ok");
    }
}

/// The JSON `fingers` of grid point 0 against the CSV row of the same point: every finger
/// listed, its contact point, normal, curvature and joint values those of the CSV (null where
/// the CSV field is empty), and the analysis' values null (they are empty in the CSV).
fn json_equals_csv(text: &str, status: &str) -> Value {
    let v = analyze(text);
    assert_eq!(v["status"], status);
    let dir = tempfile::tempdir().unwrap();
    let toml = dir.path().join("s.toml");
    std::fs::write(&toml, text).unwrap();
    let csv_path = dir.path().join("s.csv");
    let out = Command::cargo_bin("graspopt")
        .unwrap()
        .args(["sweep", toml.to_str().unwrap(), "--quiet", "-o"])
        .arg(&csv_path)
        .output()
        .unwrap();
    assert!(out.status.success());
    let mut r = csv::Reader::from_path(&csv_path).unwrap();
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    let row = r.records().next().unwrap().unwrap();
    let field = |name: &str| -> Option<f64> {
        let k = header.iter().position(|h| h == name).unwrap();
        (!row[k].is_empty()).then(|| row[k].parse().unwrap())
    };
    let status_at = header.iter().position(|h| h == "status").unwrap();
    assert_eq!(&row[status_at], status);
    let fingers = v["fingers"].as_array().unwrap();
    let names: Vec<&str> = header
        .iter()
        .filter_map(|h| h.strip_suffix("_px"))
        .collect();
    assert_eq!(fingers.len(), names.len(), "every finger is listed");
    for (f, name) in fingers.iter().zip(names) {
        assert_eq!(f["name"], name);
        assert_unanalysed(f);
        let c = &f["contact"];
        assert_eq!(
            c["point"][0].as_f64(),
            field(&format!("{name}_px")),
            "{name}"
        );
        assert_eq!(
            c["point"][1].as_f64(),
            field(&format!("{name}_py")),
            "{name}"
        );
        assert_eq!(
            c["normal"].as_f64(),
            field(&format!("{name}_normal")),
            "{name}"
        );
        assert_eq!(
            c["curvature"].as_f64(),
            field(&format!("{name}_kappa_o")),
            "{name}"
        );
        if let Some(n) = c["normal"].as_f64() {
            assert!(n > -PI && n <= PI, "{n}");
        }
        let n = f["n_joints"].as_u64().unwrap() as usize;
        let csv_q: Vec<Option<f64>> = (1..=n).map(|j| field(&format!("{name}_q{j}"))).collect();
        match f["q"].as_array() {
            Some(q) => {
                let q: Vec<Option<f64>> = q.iter().map(Value::as_f64).collect();
                assert_eq!(q, csv_q, "{name}");
            }
            None => assert!(csv_q.iter().all(Option::is_none), "{name}: {csv_q:?}"),
        }
    }
    v
}

#[test]
fn unreachable_points_report_what_the_csv_reports() {
    let text = PLANNED.replacen(
        "base = [0.025, \"-0.03*sqrt(2)\", 0]",
        "base = [0.025, -0.2, 0]",
        1,
    );
    let v = json_equals_csv(&text, "unreachable");
    assert!(v["fingers"][0]["q"].is_null() && !v["fingers"][1]["q"].is_null());
}

#[test]
fn inverse_kinematics_singular_points_report_what_the_csv_reports() {
    // Finger 1's base on its tip-circle centre with equal links: every q1 reaches it.
    let text = PLANNED.replacen(
        "base = [0.025, \"-0.03*sqrt(2)\", 0]",
        "base = [0.025, 0, 0]",
        1,
    );
    let v = json_equals_csv(&text, "singular");
    let (f1, f2) = (&v["fingers"][0], &v["fingers"][1]);
    assert!(f1["q"].is_null(), "not solved");
    assert_eq!(nums(&f1["base"]), vec![0.025, 0.0, 0.0]);
    assert!(
        !f1["contact"]["normal"].is_null(),
        "no corner: the normal exists"
    );
    assert!(!f2["q"].is_null(), "the other finger was solved");
}

#[test]
fn corner_points_report_what_the_csv_reports_for_any_joint_count() {
    // A three-joint finger at the top-right corner of a square, a two-joint one on the left.
    let text = r#"name = "corner"
[object.shape]
type = "rectangle"
size = [0.04, 0.04]
[[finger]]
name = "f"
links = [0.02, 0.02, 0.02]
angles = [0.3, 0.4, 0.5]
tip_radius = 0.005
stiffness = [1, 1, 1]
force = [1, 0]
[finger.contact]
at = 0.125
mode = "rolling"
[[finger]]
name = "g"
links = [0.03, 0.03]
angles = ["3*pi/4", "-pi/2"]
tip_radius = 0.005
stiffness = [1, 1]
force = [-1, 0]
[finger.contact]
at = 0.5
mode = "rolling"
"#;
    let v = json_equals_csv(text, "corner");
    let (f, g) = (&v["fingers"][0], &v["fingers"][1]);
    assert!(f["contact"]["normal"].is_null() && f["contact"]["curvature"].is_null());
    assert_eq!(nums(&f["contact"]["point"]), vec![0.02, 0.02]);
    assert_eq!(nums(&f["q"]), vec![0.3, 0.4, 0.5], "given values exist");
    assert!(!g["contact"]["normal"].is_null(), "off the corner");
}

#[test]
fn an_invalid_input_point_lists_every_finger_with_null_values() {
    // A swept tip radius that is negative at grid point 0: nothing is known but the fingers'
    // names and modes, as the table keeps every finger's (empty) columns.
    let text = include_str!("../scenarios/paper_ex1_rolling.toml")
        .replacen("tip_radius = 0.005", "tip_radius = \"r\"", 1)
        .replacen(
            "[[finger]]",
            "[sweep]\nr = { values = [-0.005, 0.005] }\n\n[[finger]]",
            1,
        );
    let dir = tempfile::tempdir().unwrap();
    let toml = dir.path().join("s.toml");
    std::fs::write(&toml, &text).unwrap();
    let out = Command::cargo_bin("graspopt")
        .unwrap()
        .args(["analyze", toml.to_str().unwrap(), "--format", "json"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["status"], "invalid_input");
    let fingers = v["fingers"].as_array().unwrap();
    let names: Vec<&str> = fingers
        .iter()
        .map(|f| f["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["f1", "f2"]);
    for f in fingers {
        assert_eq!(f["mode"], "rolling");
        assert_unanalysed(f);
        assert!(f["q"].is_null() && f["contact"].is_null(), "{f}");
    }
}
