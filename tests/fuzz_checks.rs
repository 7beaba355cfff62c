//! The fuzzing session's reproductions that concern validation, statuses and outputs
//! (`tests/data/fuzz/`, copied from the cases; the shape cases beside them are
//! `tests/fuzz_shapes.rs`'s): each goes through the CLI (`check`, `analyze` in text and JSON,
//! `sweep`) and ends with exit 0 or 2; an exit 2 names the field and the value, and no output
//! says `ok` (or `stable`) next to a NaN or an infinity. Then what each case was about.

use assert_cmd::Command;
use serde_json::Value;
use std::path::{Path, PathBuf};

fn graspopt() -> Command {
    Command::cargo_bin("graspopt").unwrap()
}

fn case(name: &str) -> PathBuf {
    Path::new("tests/data/fuzz").join(format!("{name}.toml"))
}

/// `graspopt ARGS` with its exit code, stdout and stderr.
fn run(args: &[&str]) -> (i32, String, String) {
    let out = graspopt().args(args).output().unwrap();
    let code = out.status.code().expect("an exit code, not a signal");
    let (stdout, stderr) = (
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(code == 0 || code == 2, "exit {code}: {stderr}");
    (code, stdout, stderr)
}

/// A refused case: every command exits 2 with one line naming the file and `fragments` (the
/// field and the value).
fn refused(name: &str, fragments: &[&str]) {
    let path = case(name);
    let file = path.to_str().unwrap();
    for args in [
        vec!["check", file],
        vec!["analyze", file],
        vec!["analyze", file, "--format", "json"],
    ] {
        let (code, stdout, stderr) = run(&args);
        assert_eq!(code, 2, "{args:?}: {stdout}");
        assert_eq!(stderr.lines().count(), 1, "{stderr}");
        assert!(
            stderr.starts_with("error: ") && stderr.contains(file),
            "{stderr}"
        );
        for f in fragments {
            assert!(stderr.contains(f), "{name}: {f:?} in {stderr}");
        }
    }
}

/// Whether `text` holds a NaN or an infinity as a word (`NaN`, `inf`, `-inf`).
fn has_non_finite(text: &str) -> bool {
    text.split(|c: char| !(c.is_ascii_alphanumeric() || c == '.'))
        .any(|w| matches!(w, "NaN" | "nan" | "inf" | "Infinity"))
}

/// An accepted case: exit 0 everywhere, and nowhere `ok` or `stable` beside a non-finite
/// value. Returns the JSON of grid point 0 and the sweep CSV's rows (with its header).
fn accepted(name: &str) -> (Value, Vec<Vec<String>>) {
    let path = case(name);
    let file = path.to_str().unwrap();
    let (code, _, stderr) = run(&["check", file]);
    assert_eq!(code, 0, "{stderr}");
    // Text: an `ok` status comes with finite numbers only.
    let (code, text, _) = run(&["analyze", file]);
    assert_eq!(code, 0);
    if text.contains("Status:  ok") {
        assert!(!has_non_finite(&text), "{name}: {text}");
    }
    // JSON: serde writes a non-finite number as null; at `ok` the analysis' values are there.
    let (code, json, _) = run(&["analyze", file, "--format", "json"]);
    assert_eq!(code, 0);
    let v: Value = serde_json::from_str(&json).unwrap();
    if v["status"] == "ok" || v["stable"] == true {
        assert_eq!(v["status"], "ok");
        for key in [
            "H",
            "G",
            "residual",
            "eigenvalues",
            "eigenvectors",
            "lambda_min",
            "weighted_lambda_min",
        ] {
            let s = v[key].to_string();
            assert!(
                !v[key].is_null() && !s.contains("null"),
                "{name}: {key} = {s}"
            );
        }
        for f in v["fingers"].as_array().unwrap() {
            for key in ["force", "tau", "q_c", "G", "H"] {
                assert!(!f[key].to_string().contains("null"), "{name}: {key} {f}");
            }
        }
    }
    // CSV: an `ok` row has every value of H and its eigen-decomposition (a non-finite value
    // would be an empty field).
    let dir = tempfile::tempdir().unwrap();
    let csv_path = dir.path().join("out.csv");
    let (code, summary, stderr) =
        run(&["sweep", file, "--quiet", "-o", csv_path.to_str().unwrap()]);
    assert_eq!(code, 0, "{stderr}");
    assert!(!has_non_finite(&summary), "{summary}");
    let mut r = csv::Reader::from_path(&csv_path).unwrap();
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    let mut rows = vec![header.clone()];
    let col = |c: &str| header.iter().position(|h| h == c).unwrap();
    for rec in r.records() {
        let rec: Vec<String> = rec.unwrap().iter().map(String::from).collect();
        if rec[col("status")] == "ok" {
            for c in [
                "lambda_min",
                "lambda_3",
                "weighted_lambda_min",
                "v_min_x",
                "h_xx",
                "h_zetazeta",
                "residual",
            ] {
                let x: f64 = rec[col(c)]
                    .parse()
                    .unwrap_or_else(|_| panic!("{name}: {c} empty in an ok row"));
                assert!(x.is_finite());
            }
        } else {
            assert_eq!(rec[col("stable")], "false");
        }
        rows.push(rec);
    }
    (v, rows)
}

#[test]
fn huge_force_is_refused_naming_the_force() {
    refused(
        "huge_force_status_ok",
        &["finger[0].force[0]", "too large", "(got 1e160)"],
    );
}

#[test]
fn huge_weight_is_refused_naming_the_mass() {
    refused(
        "huge_weight_status_ok",
        &["object.mass", "too large", "(got 1e160)"],
    );
}

#[test]
fn a_scale_whose_square_overflows_is_refused() {
    refused(
        "select_scale_overflow_weighted_inf_null",
        &["select.scale[0]", "too large", "(got 1e308)"],
    );
}

#[test]
fn limits_far_from_zero_are_refused_naming_the_range() {
    refused(
        "limits_2kpi_shift_constant_invalid_input",
        &["finger[0].limits", "limits[0]", "4096 rad", "\"1e9 + 7\""],
    );
}

#[test]
fn three_limit_rows_on_two_joints_say_so() {
    refused(
        "weak_limits_rows_message",
        &[
            "finger[0].limits",
            "3 rows",
            "2 rows for this finger of 2 joints",
        ],
    );
}

#[test]
fn a_list_longer_than_the_grid_holds_every_ranked_point() {
    // `top = 1000000000` on a two-point grid: the sweep once aborted on a 48 GB allocation.
    let (_, rows) = accepted("select_top_huge_oom");
    assert_eq!(rows.len(), 3, "header and two rows");
    let dir = tempfile::tempdir().unwrap();
    let csv_path = dir.path().join("s.csv");
    for extra in [&[][..], &["--no-csv"][..]] {
        let file = case("select_top_huge_oom");
        let mut args = vec![
            "sweep",
            file.to_str().unwrap(),
            "--quiet",
            "-o",
            csv_path.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let (code, summary, _) = run(&args);
        assert_eq!(code, 0);
        assert!(summary.contains("ok 2"), "{summary}");
        let best = std::fs::read_to_string(dir.path().join("s.best.csv")).unwrap();
        assert_eq!(best.lines().count(), 3, "both points ranked: {best}");
    }
    // `analyze --best` ranks them too.
    let file = case("select_top_huge_oom");
    let (code, _, _) = run(&["analyze", file.to_str().unwrap(), "--best"]);
    assert_eq!(code, 0);
}

#[test]
fn modal_lambda_min_is_modal_lambdas_0() {
    let (v, rows) = accepted("modal_lambda_min_disagrees_with_modal_lambdas");
    assert_eq!(v["modal_lambda_min"], v["modal"]["lambdas"][0]);
    assert_eq!(v["natural_freq_min"], v["modal"]["natural_freqs"][0]);
    // And the CSV's value at the same point.
    let header = &rows[0];
    let k = header.iter().position(|h| h == "modal_lambda_min").unwrap();
    let csv: f64 = rows[1][k].parse().unwrap();
    assert_eq!(Some(csv), v["modal_lambda_min"].as_f64());
}

#[test]
fn a_huge_normal_is_reported_as_the_angle_used() {
    let (v, _) = accepted("normal_huge_angle_reported_inconsistent");
    // 1e12 rad reduced exactly: 1e12 − 2πk = −0.6576247591367864 (π to 1600 bits).
    let reported = v["fingers"][0]["contact"]["normal"].as_f64().unwrap();
    assert!((reported + 0.6576247591367864).abs() < 1e-15, "{reported}");
    // The grasp with the reduced normal written out is the same grasp, to the last bit (the
    // reported angle is that one wrapped by the outputs, within an ulp).
    let text = std::fs::read_to_string(case("normal_huge_angle_reported_inconsistent"))
        .unwrap()
        .replacen("normal = 1e12", "normal = -0.6576247591367864", 1);
    let dir = tempfile::tempdir().unwrap();
    let toml = dir.path().join("reduced.toml");
    std::fs::write(&toml, text).unwrap();
    let (code, json, _) = run(&["analyze", toml.to_str().unwrap(), "--format", "json"]);
    assert_eq!(code, 0);
    let w: Value = serde_json::from_str(&json).unwrap();
    assert_eq!(v["H"], w["H"]);
    assert_eq!(v["fingers"][0]["contact"], w["fingers"][0]["contact"]);
    assert_eq!(
        v["fingers"][0]["force_parts"],
        w["fingers"][0]["force_parts"]
    );
}

/// Grid point 0 of an accepted case is `invalid_input` with the reason naming `what`.
fn overflow_is_invalid_input(name: &str, what: &str) {
    let (v, rows) = accepted(name);
    assert_eq!(v["status"], "invalid_input", "{name}: {v}");
    let reason = v["reason"].as_str().unwrap_or_default();
    assert!(
        reason.starts_with(&format!("{what} is not finite")),
        "{name}: {reason}"
    );
    let status = rows[0].iter().position(|c| c == "status").unwrap();
    assert_eq!(rows[1][status], "invalid_input", "{name}: the CSV row");
}

#[test]
fn a_sliding_finger_whose_h_overflows_is_invalid_input_not_ok_without_h() {
    // Accepted values (≤ 1.3e154) whose products overflow in a sliding finger's H: it was
    // dropped (H null) and the point said `ok` ("NO VERDICT").
    overflow_is_invalid_input("ok_null_H_sliding_curvature", "H");
    overflow_is_invalid_input("ok_with_null_H_stiff_prismatic", "H");
}

#[test]
fn an_overflowing_weighted_or_modal_matrix_is_invalid_input_not_its_diagonal() {
    // D·H·D with D = 1e154·I, and the mass-reduced H of a subnormal mass or inertia, hold an
    // infinity: the eigen-solver returned the diagonal (a wrong, finite λ_min at `ok`).
    overflow_is_invalid_input("scale_overflow_wrong_weighted", "weighted_lambda_min");
    overflow_is_invalid_input("modal_subnormal_inertia_wrong_min", "modal_lambda_min");
    overflow_is_invalid_input("modal_subnormal_mass_wrong_min", "modal_lambda_min");
}
