//! The per-finger planning outputs (`docs/scenario.md#csv-columns`): `<name>_q1` …
//! `<name>_kappa_o` after each finger's `<name>_ok`, their values against an independent
//! computation from the grasp, the empty fields at `corner` and `unreachable` points, and the
//! JSON keys `q`, `base` and `contact`.

mod common;

use assert_cmd::Command;
use graspopt::math::geometry::wrap_angle;
use graspopt::model::status::Status;
use graspopt::model::BasePlacement;
use graspopt::run::point::PointEvaluator;
use graspopt::scenario::Scenario;
use std::f64::consts::PI;

const PLANNED: &str = include_str!("../scenarios/paper_ex1_planned.toml");

const ADDED: [&str; 6] = ["q1", "q2", "px", "py", "normal", "kappa_o"];

/// `sweep` of `text` with the CSV parsed: header and records.
fn sweep(text: &str) -> (Vec<String>, Vec<Vec<String>>) {
    let (_dir, out) = common::sweep_text(text);
    let mut r = csv::Reader::from_path(&out).unwrap();
    let h = r.headers().unwrap().iter().map(str::to_owned).collect();
    let rows = r
        .records()
        .map(|x| x.unwrap().iter().map(str::to_owned).collect())
        .collect();
    (h, rows)
}

fn col(h: &[String], name: &str) -> usize {
    h.iter()
        .position(|c| c == name)
        .unwrap_or_else(|| panic!("no column {name}"))
}

fn num(s: &str) -> f64 {
    s.parse()
        .unwrap_or_else(|_| panic!("{s:?} is not a number"))
}

/// Checks every row's planning columns against the grasp the evaluator builds there:
/// point = object pose applied to the Σo point, normal = pose angle + Σo normal wrapped,
/// κo, and q the chain's joint values (where `q_known` says they exist).
fn check_rows(text: &str, q_known: impl Fn(Status, usize) -> bool) -> usize {
    let (h, rows) = sweep(text);
    let s = Scenario::from_toml(text).unwrap();
    let mut e = PointEvaluator::new(&s);
    let status_col = col(&h, "status");
    let mut checked = 0;
    for row in &rows {
        let index: u64 = row[0].parse().unwrap();
        let status = e.evaluate(index).status;
        assert_eq!(row[status_col], status.as_str());
        let pose = e.grasp().object.pose;
        for (k, spec) in s.fingers.iter().enumerate() {
            let f = &e.grasp().fingers[k];
            let cell = |c: &str| row[col(&h, &format!("{}_{c}", spec.name))].clone();
            let p = pose.apply(f.contact.point);
            assert!(
                (num(&cell("px")) - p.x).abs() <= 1e-15,
                "{index} {}",
                spec.name
            );
            assert!(
                (num(&cell("py")) - p.y).abs() <= 1e-15,
                "{index} {}",
                spec.name
            );
            if status != Status::Corner {
                let n = num(&cell("normal"));
                assert!(n > -PI && n <= PI, "{n}");
                let want = wrap_angle(pose.theta() + f.contact.normal.rad());
                assert!((n - want).abs() <= 1e-14, "{index}: {n} vs {want}");
                assert_eq!(num(&cell("kappa_o")), f.contact.kappa_o);
            }
            if q_known(status, k) {
                let q: Vec<f64> = f.chain().unwrap().q().collect();
                assert_eq!(vec![num(&cell("q1")), num(&cell("q2"))], q, "{index}");
            } else {
                assert_eq!((cell("q1"), cell("q2")), (String::new(), String::new()));
            }
            checked += 1;
        }
    }
    checked
}

#[test]
fn the_columns_follow_each_fingers_ok_column_in_a_shipped_scenario() {
    let s =
        Scenario::from_toml(include_str!("../scenarios/paper_fig22_23_joint_angle.toml")).unwrap();
    let h = graspopt::run::row::header(&s);
    for f in &s.fingers {
        let ok = col(&h, &format!("{}_ok", f.name));
        let want: Vec<String> = ADDED.iter().map(|c| format!("{}_{c}", f.name)).collect();
        assert_eq!(h[ok + 1..ok + 1 + ADDED.len()], want[..]);
    }
    // The committed results carry them too.
    let committed = std::fs::read_to_string("results/paper_fig22_23_joint_angle.csv").unwrap();
    let first = committed.lines().next().unwrap();
    assert_eq!(first, h.join(","));
}

#[test]
fn values_equal_the_grasp_and_q_equals_the_given_angles() {
    let text = include_str!("../scenarios/paper_fig22_23_joint_angle.toml");
    let n = check_rows(text, |_, _| true);
    assert!(n > 100);
    // q is `angles` = (θ, π − 2θ) and (π − θ, 2θ − π) at every row.
    let (h, rows) = sweep(text);
    let theta = col(&h, "theta");
    for row in &rows {
        let t = num(&row[theta]);
        let q = |name: &str| num(&row[col(&h, name)]);
        assert!((q("f1_q1") - t).abs() < 1e-15);
        assert!((q("f1_q2") - (PI - 2.0 * t)).abs() < 1e-15);
        assert!((q("f2_q1") - (PI - t)).abs() < 1e-15);
        assert!((q("f2_q2") - (2.0 * t - PI)).abs() < 1e-15);
    }
}

#[test]
fn solved_values_and_contacts_on_the_outline_match_the_grasp() {
    // Example 1 planned: joint values by inverse kinematics, the ellipse's normals at
    // s = 0 (angle 0) and s = 0.5 (angle π, which is inside (−π, π]).
    let text = PLANNED.to_owned();
    check_rows(&text, |_, _| true);
    let (h, rows) = sweep(&text);
    let q = |name: &str| num(&rows[0][col(&h, name)]);
    assert!((q("f1_q1") - PI / 4.0).abs() < 1e-12);
    assert!((q("f1_q2") - PI / 2.0).abs() < 1e-12);
    assert!(q("f1_normal").abs() < 1e-12);
    // The normal angle π up to rounding, wrapped into (−π, π].
    let n2 = q("f2_normal");
    assert!(
        n2 > -PI && n2 <= PI && wrap_angle(n2 - PI).abs() < 1e-12,
        "{n2}"
    );
    assert!((q("f1_kappa_o") - 100.0).abs() < 1e-9);
    assert!((q("f1_px") - 0.02).abs() < 1e-15);
}

#[test]
fn an_unreachable_finger_has_empty_joint_values_and_the_others_keep_theirs() {
    let text = PLANNED.replacen(
        "base = [0.025, \"-0.03*sqrt(2)\", 0]",
        "base = [0.025, \"y\", 0]",
        1,
    ) + "[sweep]\ny = { values = [-0.2, \"-0.03*sqrt(2)\"] }\n";
    let (h, rows) = sweep(&text);
    assert_eq!(rows[0][col(&h, "status")], "unreachable");
    // Finger 1 is out of reach, finger 2 is solved; both contacts are reported.
    for c in ["f1_q1", "f1_q2"] {
        assert_eq!(rows[0][col(&h, c)], "");
    }
    for c in [
        "f2_q1",
        "f2_q2",
        "f1_px",
        "f1_py",
        "f1_normal",
        "f1_kappa_o",
    ] {
        assert!(!rows[0][col(&h, c)].is_empty(), "{c}");
    }
    assert!((num(&rows[0][col(&h, "f2_q1")]) - 3.0 * PI / 4.0).abs() < 1e-12);
    assert_eq!(rows[1][col(&h, "status")], "ok");
    // The evaluator resets the unsolved values to zero; the output does not read them.
    let n = check_rows(&text, |status, k| {
        !(status == Status::Unreachable && k == 0)
    });
    assert_eq!(n, 4);
}

/// One finger on the right edge of a 0.04 m square; the top-right corner is at s = 0.125.
fn square() -> String {
    common::on_square("\"u\"", "[sweep]\nu = { values = [0.125, 0.05] }\n")
}

#[test]
fn a_corner_has_the_point_and_empty_normal_and_curvature() {
    let (h, rows) = sweep(&square());
    let cell = |r: usize, c: &str| rows[r][col(&h, c)].clone();
    assert_eq!(cell(0, "status"), "corner");
    assert_eq!(
        (cell(0, "f_normal"), cell(0, "f_kappa_o")),
        (String::new(), String::new())
    );
    assert!((num(&cell(0, "f_px")) - 0.02).abs() < 1e-15);
    assert!((num(&cell(0, "f_py")) - 0.02).abs() < 1e-15);
    // Given joint values are the ones used, also at a corner.
    assert_eq!(num(&cell(0, "f_q1")), PI / 4.0);
    assert_eq!(num(&cell(0, "f_q2")), PI / 2.0);
    // On the straight edge the normal (0) and κo (0) are values, not empty.
    assert_eq!(
        (cell(1, "f_normal"), cell(1, "f_kappa_o")),
        ("0.0".to_owned(), "0.0".to_owned())
    );
    check_rows(&square(), |_, _| true);
}

#[test]
fn the_json_report_has_q_base_and_contact() {
    let dir = tempfile::tempdir().unwrap();
    let toml = dir.path().join("s.toml");
    std::fs::write(&toml, PLANNED).unwrap();
    let out = Command::cargo_bin("graspopt")
        .unwrap()
        .args(["analyze", toml.to_str().unwrap(), "--format", "json"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let s = Scenario::from_toml(PLANNED).unwrap();
    let mut e = PointEvaluator::new(&s);
    e.evaluate(0);
    for (k, f) in v["fingers"].as_array().unwrap().iter().enumerate() {
        let g = &e.grasp().fingers[k];
        let q: Vec<f64> = serde_json::from_value(f["q"].clone()).unwrap();
        assert_eq!(q, g.chain().unwrap().q().collect::<Vec<_>>());
        let base: Vec<f64> = serde_json::from_value(f["base"].clone()).unwrap();
        let Some(BasePlacement::Fixed(b)) = g.base() else {
            panic!("fixed bases")
        };
        assert_eq!(base, vec![b.p.x, b.p.y, b.theta()]);
        let c = &f["contact"];
        let p = e.grasp().object.pose.apply(g.contact.point);
        let point: Vec<f64> = serde_json::from_value(c["point"].clone()).unwrap();
        assert_eq!(point, vec![p.x, p.y]);
        let n = c["normal"].as_f64().unwrap();
        assert!(n > -PI && n <= PI);
        assert_eq!(c["curvature"].as_f64().unwrap(), g.contact.kappa_o);
    }
    // The text form shows them.
    let text = Command::cargo_bin("graspopt")
        .unwrap()
        .args(["analyze", toml.to_str().unwrap()])
        .output()
        .unwrap();
    let text = String::from_utf8(text.stdout).unwrap();
    assert!(
        text.contains("f1: q = [0.785398, 1.570796], contact at"),
        "{text}"
    );
}
