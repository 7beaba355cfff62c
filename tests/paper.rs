//! Golden tests: the paper's published numbers (Tables 1–2, Eqs. 68, 71–73, 78–80) and its
//! stability thresholds, each with an explicit tolerance. Each published value is checked
//! here and only here; `tests/detail.rs` checks the derived analyses built on them.

mod common;

use common::paper::{eq72, eq79};
use common::{analyze, edit, example1, example1_prismatic, example1_with, rel};
use graspopt::model::status::Status;
use serde_json::Value;

const SQRT2: f64 = std::f64::consts::SQRT_2;

fn analyze_json(file: &str) -> Value {
    common::run_json(&["analyze", file, "--format", "json"])
}

/// Half a unit in the last printed digit of a table entry.
fn printed_tol(printed: &str) -> f64 {
    let decimals = printed.split_once('.').map_or(0, |(_, d)| d.len());
    0.5 * 10f64.powi(-(decimals as i32))
}

/// Checks a table: each (eigenvalue, eigenvector) row against the JSON report, eigenvalues to
/// every printed digit (at least 5 significant digits), eigenvectors up to sign to 1e-3.
fn check_table(json: &Value, table: &[(&str, [f64; 3])]) {
    let values: Vec<f64> = json["eigenvalues"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let vectors: Vec<Vec<f64>> = json["eigenvectors"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| {
            v.as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect()
        })
        .collect();
    for (printed, vector) in table {
        let lambda: f64 = printed.parse().unwrap();
        let k = (0..3)
            .min_by(|&a, &b| {
                (values[a] - lambda)
                    .abs()
                    .total_cmp(&(values[b] - lambda).abs())
            })
            .unwrap();
        assert!(
            (values[k] - lambda).abs() <= printed_tol(printed),
            "eigenvalue {} vs table {printed}",
            values[k]
        );
        let dot: f64 = (0..3).map(|i| vectors[k][i] * vector[i]).sum();
        let sign = dot.signum();
        for i in 0..3 {
            assert!(
                (vectors[k][i] - sign * vector[i]).abs() <= 1e-3,
                "eigenvector {:?} vs table {vector:?}",
                vectors[k]
            );
        }
    }
}

#[test]
fn table1_sliding_contact_fx_3() {
    let json = analyze_json("scenarios/paper_ex1_sliding.toml");
    check_table(
        &json,
        &[
            ("-431.034", [0.0, 1.0, 0.0]),
            ("806.812", [0.9999, 0.0, 0.0012]),
            ("-0.104274", [-0.0012, 0.0, 0.9999]),
        ],
    );
    assert_eq!(json["stable"], false);
    assert_eq!(json["status"], "ok");
}

#[test]
fn table2_rolling_contact_fx_3() {
    let json = analyze_json("scenarios/paper_ex1_rolling.toml");
    check_table(
        &json,
        &[
            ("4441.45", [0.0, 1.0, 0.0]),
            ("1433.25", [-0.9997, 0.0, 0.0227]),
            ("0.9531", [0.0227, 0.0, 0.9997]),
        ],
    );
    assert_eq!(json["stable"], true);
}

fn eq68(fx: f64) -> [f64; 5] {
    let d = 125.0 - 3.0 * fx;
    [
        50.0 * (20000.0 - 300.0 * (2.0 + SQRT2) * fx - 9.0 * fx * fx) / (9.0 * d),
        -50000.0 * fx / (3.0 * d),
        -(625.0 - 9.0 * fx) * fx / (150.0 * d),
        (100.0 + 3.0 * SQRT2 * fx) * fx / (3.0 * d),
        50.0 * d,
    ]
}

fn eq73(fx: f64) -> [f64; 4] {
    [
        200.0 * (400.0 * (658.0 + 99.0 * SQRT2) + 3.0 * (706.0 - 47.0 * SQRT2) * fx) / 45369.0,
        400.0 * (73.0 - 12.0 * SQRT2) * (3000.0 - fx) / 15123.0,
        (24000.0 * (73.0 - 12.0 * SQRT2) + (-26357.0 + 3504.0 * SQRT2) * fx) / 756150.0,
        4.0 * (-600.0 * (122.0 + 49.0 * SQRT2) + (209.0 - 2106.0 * SQRT2) * fx) / 15123.0,
    ]
}

#[test]
fn eq68_sliding_closed_form() {
    for fx in [0.5, 3.0, 10.0, 30.0] {
        let a = analyze(&example1("sliding", fx, 100.0, "[1, 1]"));
        let h = a.h.unwrap();
        let [hxx, hyy, hzz, hxz, uaa] = eq68(fx);
        for (got, want, what) in [
            (h[(0, 0)], hxx, "h_xx"),
            (h[(1, 1)], hyy, "h_yy"),
            (h[(2, 2)], hzz, "h_ζζ"),
            (h[(0, 2)], hxz, "h_xζ"),
            (h[(2, 0)], hxz, "h_ζx"),
        ] {
            assert!(
                rel(got, want) < 1e-9,
                "fx = {fx}: {what} = {got}, Eq. 68 gives {want}"
            );
        }
        assert_eq!(a.fingers().len(), 2);
        for f in a.fingers() {
            let u = f.stiffness.u_alpha_alpha.unwrap();
            assert!(rel(u, uaa) < 1e-9, "fx = {fx}: U_αα = {u}, paper {uaa}");
        }
        assert!(h[(0, 1)].abs() < 1e-9 * hxx.abs() && h[(1, 2)].abs() < 1e-9 * hxx.abs());
    }
}

#[test]
fn eq73_rolling_closed_form() {
    for fx in [0.5, 3.0, 10.0, 30.0] {
        let h = analyze(&example1("rolling", fx, 100.0, "[1, 1]"))
            .h
            .unwrap();
        let [hxx, hyy, hzz, hxz] = eq73(fx);
        for (got, want, what) in [
            (h[(0, 0)], hxx, "h_xx"),
            (h[(1, 1)], hyy, "h_yy"),
            (h[(2, 2)], hzz, "h_ζζ"),
            (h[(0, 2)], hxz, "h_xζ"),
        ] {
            assert!(
                rel(got, want) < 1e-9,
                "fx = {fx}: {what} = {got}, Eq. 73 gives {want}"
            );
        }
    }
}

/// Sec. 9.1: a sliding finger of Example 1 fails Eq. (28) (U_αα = 50 (125 − 3 fx) ≤ 0) from
/// fx = 125/3 N on. The force is written as an expression, so the parser's 125/3 is the
/// threshold; both sides are probed at a relative and an absolute distance of 1e-9.
#[test]
fn sliding_finger_check_fails_from_125_over_3() {
    for (fx, unstable) in [
        ("30", false),
        ("40", false),
        ("41", false),
        ("41.6", false),
        ("125/3*(1 - 1e-9)", false),
        ("125/3 - 1e-9", false),
        ("125/3", true),
        ("125/3 + 1e-9", true),
        ("125/3*(1 + 1e-9)", true),
        ("41.7", true),
        ("45", true),
        ("50", true),
    ] {
        let text = example1("sliding", 3.0, 100.0, "[1, 1]");
        let text = edit(&text, "force = [3e0, 0]", &format!("force = [\"{fx}\", 0]"));
        let text = edit(
            &text,
            "force = [-3e0, 0]",
            &format!("force = [\"-({fx})\", 0]"),
        );
        let a = analyze(&text);
        assert_eq!(
            a.status == Status::FingerUnstable,
            unstable,
            "fx = {fx}: status {}",
            a.status
        );
        assert_eq!(a.fingers().len(), 2);
        for f in a.fingers() {
            assert_eq!(
                f.stiffness.status == Status::FingerUnstable,
                unstable,
                "fx = {fx}: finger status {}",
                f.stiffness.status
            );
        }
    }
}

#[test]
fn rolling_rotation_mode_changes_sign_between_18_8_and_18_9() {
    let lowest = |fx: f64| {
        let a = analyze(&example1("rolling", fx, 100.0, "[1, 1]"));
        let e = a.eigen.unwrap();
        let v = e.vector(0);
        assert!(v.z.abs() > 0.99, "the lowest mode is the rotation");
        (e.values[0], a.stable)
    };
    let (l1, s1) = lowest(18.8);
    let (l2, s2) = lowest(18.9);
    assert!(l1 > 0.0 && s1, "λ(18.8) = {l1}");
    assert!(l2 < 0.0 && !s2, "λ(18.9) = {l2}");
}

fn eq71(sx: f64, sy: f64, fx: f64) -> [f64; 3] {
    [
        2.0 * sx,
        -400.0 * sy * fx / (3.0 * sy - 200.0 * fx),
        -(sy - 40.0 * fx) * fx / (10.0 * (3.0 * sy - 200.0 * fx)),
    ]
}

fn eq78(sx: f64, sy: f64, fx: f64) -> [f64; 3] {
    [2.0 * sx, 2.0 * sy, (3.0 * sy - 125.0 * fx) / 3750.0]
}

/// Eq. (80) with the sign of its second term corrected (docs/errata.md).
fn eq80(sx: f64, sy: f64, fx: f64) -> [[f64; 3]; 3] {
    let [a, b, c] = eq78(sx, sy, fx);
    let k = fx * (73.0 - 12.0 * SQRT2) / 378075.0;
    let off = k * 100.0 * (5.0 + 6.0 * SQRT2);
    [
        [a + k * 20000.0, 0.0, off],
        [0.0, b + k * 20000.0, 0.0],
        [off, 0.0, c + k * 12.0 * (1.0 + 2.0 * SQRT2)],
    ]
}

fn assert_matrix(h: &graspopt::math::geometry::Mat3, want: &[[f64; 3]; 3], tol: f64, what: &str) {
    let scale = want.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    for i in 0..3 {
        for j in 0..3 {
            let w = want[i][j];
            let ok = if w == 0.0 {
                h[(i, j)].abs() <= tol * scale
            } else {
                rel(h[(i, j)], w) <= tol
            };
            assert!(ok, "{what}: H[{i}][{j}] = {}, expected {w}", h[(i, j)]);
        }
    }
}

fn diag(d: [f64; 3]) -> [[f64; 3]; 3] {
    [[d[0], 0.0, 0.0], [0.0, d[1], 0.0], [0.0, 0.0, d[2]]]
}

#[test]
fn prismatic_models_eq71_and_eq78() {
    for (sx, sy) in [(1000.0, 2000.0), (500.0, 3000.0)] {
        for fx in [1.0, 3.0, 10.0] {
            let hs = analyze(&example1_prismatic("sliding", fx, sx, sy))
                .h
                .unwrap();
            assert_matrix(
                &hs,
                &diag(eq71(sx, sy, fx)),
                1e-9,
                &format!("Eq. 71 sx={sx} sy={sy} fx={fx}"),
            );
            let hr = analyze(&example1_prismatic("rolling", fx, sx, sy))
                .h
                .unwrap();
            assert_matrix(
                &hr,
                &diag(eq78(sx, sy, fx)),
                1e-9,
                &format!("Eq. 78 sx={sx} sy={sy} fx={fx}"),
            );
        }
    }
}

/// Scenario text of a joint stiffness matrix.
fn toml_matrix(s: [[f64; 2]; 2]) -> String {
    format!(
        "[[{:e}, {:e}], [{:e}, {:e}]]",
        s[0][0], s[0][1], s[1][0], s[1][1]
    )
}

/// Example 1 with revolute fingers of joint stiffness `s` (both fingers).
fn example1_revolute(mode: &str, fx: f64, s: [[f64; 2]; 2]) -> String {
    let s = toml_matrix(s);
    example1_with(
        mode,
        fx,
        100.0,
        &s,
        &s,
        ("pi/4", "pi/2"),
        ("3*pi/4", "-pi/2"),
    )
}

/// The revolute fingers of Fig. 15 given the joint stiffness of Eq. (72) have the H of the
/// prismatic model, Eq. (71); with the stiffness of Eq. (79) (rolling) they have Eq. (80).
#[test]
fn revolute_stiffness_of_eq72_and_eq79_reproduces_eq71_and_eq80() {
    for (sx, sy) in [(1000.0, 2000.0), (500.0, 3000.0)] {
        for fx in [1.0, 3.0, 10.0] {
            let h = analyze(&example1_revolute("sliding", fx, eq72(sx, sy, fx)))
                .h
                .unwrap();
            assert_matrix(
                &h,
                &diag(eq71(sx, sy, fx)),
                1e-9,
                &format!("Eq. 72 → Eq. 71 sx={sx} sy={sy} fx={fx}"),
            );
            let h = analyze(&example1_revolute("rolling", fx, eq79(sx, sy, fx)))
                .h
                .unwrap();
            assert_matrix(
                &h,
                &eq80(sx, sy, fx),
                1e-9,
                &format!("Eq. 79 → Eq. 80 sx={sx} sy={sy} fx={fx}"),
            );
        }
    }
}
