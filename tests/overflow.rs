//! Overflow: a number whose square, or a product the model forms from it (|f|²,
//! m·g, 1/tip_radius), overflows is refused at validation with the field named, or is that
//! point's `invalid_input` where it is swept; and where an overflow no rule foresees makes
//! an output non-finite, the point is `invalid_input` with that output named, so that no
//! output says `ok` (or `stable`) next to a NaN or an infinity.

mod common;

use assert_cmd::Command;
use serde_json::Value;

const EX1: &str = include_str!("../scenarios/paper_ex1_rolling.toml");

fn graspopt() -> Command {
    Command::cargo_bin("graspopt").unwrap()
}

#[test]
fn constants_whose_squares_overflow_are_scenario_errors_naming_the_field() {
    for (from, to, fragments) in [
        (
            "force = [3, 0]",
            "force = [1e160, 1e160]",
            &["finger[0].force[0]", "too large", "(got 1e160)"][..],
        ),
        // Each component's square is finite, |f|² is not.
        (
            "force = [3, 0]",
            "force = [1e154, 1.2e154]",
            &["finger[0].force", "|force|²", "[1e154, 1.2e154]"],
        ),
        (
            "force = [3, 0]",
            "force = [\"2^600\", 0]",
            &["finger[0].force[0]", "too large", "2^600"],
        ),
        (
            "tip_radius = 0.005",
            "tip_radius = 1e-160",
            &["finger[0].tip_radius", "1/tip_radius", "(got 1e-160)"],
        ),
        (
            "curvature = 100",
            "radius = 1e-160",
            &["finger[0].contact.radius", "1/radius", "1e-160"],
        ),
    ] {
        assert!(EX1.contains(from), "{from}");
        let text = EX1.replacen(from, to, 1);
        common::rejects("s.toml", &text, fragments);
    }
    // The weight: m = 1e160 is too large itself; m = 1e153 only with g.
    let held = common::read("scenarios/gravity_held_from_below.toml");
    let text = common::edit(&held, "mass = 0.1", "mass = 1e160");
    common::rejects(
        "s.toml",
        &text,
        &["object.mass", "too large", "(got 1e160)"],
    );
    let text = common::edit(&held, "mass = 0.1", "mass = 1e153");
    let text = common::edit(&text, "gravity = [0, -9.81]", "gravity = [0, -1e3]");
    common::rejects("s.toml", &text, &["object.mass", "m·g", "mass 1e153"]);
    // A density whose mass (density × area) overflows names the density (the rectangle's
    // size is within the range of outline lengths, its area 1e60 m²).
    let text = EX1.to_owned()
        + "[object]\ndensity = 1e100\n[object.shape]\ntype = \"rectangle\"\nsize = [1e30, 1e30]\n";
    common::rejects("s.toml", &text, &["object.density", "area", "(got 1e100)"]);
    // A scale whose square overflows (D·H·D was infinite, and said `stable`).
    let text = EX1.to_owned() + "[select]\nscale = [1e308, 1, 1]\n";
    common::rejects("s.toml", &text, &["select.scale[0]", "too large", "1e308"]);
}

fn sweep_and_analyze(text: &str) -> (Vec<csv::StringRecord>, Vec<String>, Vec<Value>) {
    let (dir, csv_path) = common::sweep_text(text);
    let mut r = csv::Reader::from_path(&csv_path).unwrap();
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    let rows: Vec<csv::StringRecord> = r.records().map(|x| x.unwrap()).collect();
    let toml = dir.path().join("s.toml");
    let json = (0..rows.len())
        .map(|i| {
            let out = graspopt()
                .args([
                    "analyze",
                    toml.to_str().unwrap(),
                    "--format",
                    "json",
                    "--index",
                ])
                .arg(i.to_string())
                .output()
                .unwrap();
            assert!(out.status.success());
            serde_json::from_slice(&out.stdout).unwrap()
        })
        .collect();
    (rows, header, json)
}

/// Every numeric field of an `ok` row is a finite number or empty (CSV writes a non-finite
/// value as empty): H, the eigenvalues and the weighted λ_min are there.
fn assert_ok_rows_are_complete(rows: &[csv::StringRecord], header: &[String]) {
    for row in rows {
        if &row[header.iter().position(|h| h == "status").unwrap()] != "ok" {
            continue;
        }
        for c in [
            "lambda_min",
            "weighted_lambda_min",
            "h_xx",
            "h_zetazeta",
            "residual",
        ] {
            let v: f64 = row[header.iter().position(|h| h == c).unwrap()]
                .parse()
                .unwrap_or_else(|_| panic!("{c} empty in an ok row: {row:?}"));
            assert!(v.is_finite());
        }
    }
}

#[test]
fn a_swept_value_that_overflows_is_that_points_invalid_input_with_the_field() {
    // fx·1e60 is 1e160 at the second point, 1e154 at the third.
    let text = common::edit(EX1, "force = [3, 0]", "force = [\"fx*1e60\", 0]");
    let text = common::edit(&text, "force = [-3, 0]", "force = [\"-fx*1e60\", 0]")
        + "[sweep]\nfx = { values = [3e-60, 1e100, 1e94] }\n";
    let (rows, header, json) = sweep_and_analyze(&text);
    let status: Vec<&str> = rows.iter().map(|r| &r[2]).collect();
    assert_eq!(status, ["ok", "invalid_input", "ok"], "{header:?}");
    assert_eq!(json[1]["status"], "invalid_input");
    let reason = json[1]["reason"].as_str().unwrap();
    assert!(
        reason.starts_with("finger[0].force") && reason.contains("too large"),
        "{reason}"
    );
    assert!(json[0].get("reason").is_none(), "only at invalid_input");
    assert_ok_rows_are_complete(&rows, &header);
}

#[test]
fn an_output_that_overflows_makes_the_point_invalid_input_naming_it() {
    // Every input keeps its rule; D·H·D overflows where the forces (and H) grow.
    let text = common::edit(EX1, "force = [3, 0]", "force = [\"fx\", 0]");
    let text = common::edit(&text, "force = [-3, 0]", "force = [\"-fx\", 0]")
        + "[sweep]\nfx = { values = [1, 1e153] }\n[select]\nscale = [1e150, 1e150, 1e150]\n";
    let (rows, header, json) = sweep_and_analyze(&text);
    assert_eq!(&rows[0][2], "ok");
    assert_eq!(&rows[1][2], "invalid_input");
    assert_eq!(&rows[1][3], "false", "not stable");
    assert_eq!(json[1]["stable"], false);
    assert!(json[1]["H"].is_null() && json[1]["weighted_lambda_min"].is_null());
    let reason = json[1]["reason"].as_str().unwrap();
    assert!(reason.contains("not finite"), "{reason}");
    assert_ok_rows_are_complete(&rows, &header);
    // The text says why.
    let dir = tempfile::tempdir().unwrap();
    let toml = dir.path().join("s.toml");
    std::fs::write(&toml, &text).unwrap();
    let out = graspopt()
        .args(["analyze", toml.to_str().unwrap(), "--index", "1"])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("Status:  invalid_input (") && stdout.contains("not finite"),
        "{stdout}"
    );
}

/// The status counts of a sweep without a table are those of one with a table: where only
/// `modal_lambda_min` overflows (μ = H/m near 1e308), `--no-csv`, which defers the modal
/// outputs, still counts that point `invalid_input`.
#[test]
fn a_modal_overflow_is_counted_alike_with_and_without_a_table() {
    let text = common::edit_n(EX1, "stiffness = [1, 1]", "stiffness = [\"s\", \"s\"]", 2)
        + "[object]\nmass = 1e-154\ninertia = 1e-154\n"
        // At s = 1e153 two of the three μ ≈ 1e310 overflow: `invalid_input` too (its
        // modal_lambda_min was once the diagonal entry h_ζζ/I, a wrong finite value).
        + "[sweep]\ns = { values = [1e149, 1.3e154] }\n";
    let (dir, csv_path) = common::sweep_text(&text);
    let mut r = csv::Reader::from_path(&csv_path).unwrap();
    let rows: Vec<csv::StringRecord> = r.records().map(|x| x.unwrap()).collect();
    let status: Vec<&str> = rows.iter().map(|r| &r[2]).collect();
    assert_eq!(status, ["ok", "invalid_input"]);
    let toml = dir.path().join("s.toml");
    let mut counts = vec![];
    for table in [
        &["-o", dir.path().join("t.csv").to_str().unwrap()][..],
        &["--no-csv"],
    ] {
        let out = graspopt()
            .arg("sweep")
            .arg(&toml)
            .arg("--quiet")
            .args(table)
            .output()
            .unwrap();
        assert!(out.status.success());
        let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
        let line = stdout
            .lines()
            .find(|l| l.starts_with("status counts:"))
            .unwrap_or_else(|| panic!("{stdout}"))
            .to_owned();
        counts.push(line);
    }
    assert_eq!(counts[0], "status counts: invalid_input 1, ok 1");
    assert_eq!(counts[1], counts[0], "--no-csv counts as the table does");
}

#[test]
fn a_tiny_normal_force_is_normal_however_small() {
    // |f| was f.norm(), the square root of a square that underflows below 1e-154 N: |f| = 0,
    // and the rounding of f·t (1e-186 N for a normal at π) counted as a tangential part, so
    // Example 1's sliding contacts were `force_not_normal` at 1e-170 N and below.
    let sliding = common::edit_n(EX1, "mode = \"rolling\"", "mode = \"sliding\"", 2);
    for f in ["1e-150", "1e-170", "1e-200", "1e-300"] {
        let text = common::edit(
            &common::edit(&sliding, "force = [3, 0]", &format!("force = [{f}, 0]")),
            "force = [-3, 0]",
            &format!("force = [-{f}, 0]"),
        );
        let a = common::analyze(&text);
        assert_eq!(
            a.status,
            graspopt::model::status::Status::Ok,
            "force {f} N: {}",
            a.status.as_str()
        );
    }
}
