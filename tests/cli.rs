//! End-to-end tests of the command line: exit codes, JSON keys, text output, CSV headers,
//! sweep determinism, sharding, atomic output and rows equal to `analyze`.

mod common;

use assert_cmd::Command;
use serde_json::Value;
use std::path::Path;

fn graspopt() -> Command {
    Command::cargo_bin("graspopt").unwrap()
}

fn json(args: &[&str]) -> Value {
    common::run_json(args)
}

#[test]
fn check_prints_nothing_on_success() {
    let mut checked = 0;
    for entry in std::fs::read_dir("scenarios").unwrap() {
        checked += 1;
        let path = entry.unwrap().path();
        let out = graspopt().arg("check").arg(&path).output().unwrap();
        assert!(
            out.status.success(),
            "{}: {}",
            path.display(),
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(
            out.stdout.is_empty() && out.stderr.is_empty(),
            "{}",
            path.display()
        );
    }
    assert!(checked > 0, "no scenario was checked");
}

#[test]
fn analyze_json_has_the_contract_keys() {
    let v = json(&[
        "analyze",
        "scenarios/paper_ex2_mixed.toml",
        "--format",
        "json",
        "--verify",
    ]);
    for key in [
        "name",
        "H",
        "G",
        "eigenvalues",
        "eigenvectors",
        "lambda_min",
        "stable",
        "status",
        "fingers",
        "verify",
    ] {
        assert!(v.get(key).is_some(), "missing key {key}");
    }
    assert_eq!(v["name"], "paper_ex2_mixed");
    assert_eq!(v["H"].as_array().unwrap().len(), 3);
    assert_eq!(v["eigenvectors"].as_array().unwrap().len(), 3);
    let ev: Vec<f64> = v["eigenvalues"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert!(ev[0] <= ev[1] && ev[1] <= ev[2], "ascending");
    assert_eq!(v["lambda_min"].as_f64().unwrap(), ev[0]);
    for vec in v["eigenvectors"].as_array().unwrap() {
        let c: Vec<f64> = vec
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        let norm: f64 = c.iter().map(|x| x * x).sum::<f64>().sqrt();
        assert!((norm - 1.0).abs() < 1e-12);
        let big = c
            .iter()
            .cloned()
            .fold(0.0f64, |m, x| if x.abs() > m.abs() { x } else { m });
        assert!(big > 0.0, "largest component positive");
    }
    let fingers = v["fingers"].as_array().unwrap();
    assert_eq!(fingers.len(), 4);
    for f in fingers {
        for key in [
            "name",
            "mode",
            "force",
            "tau",
            "q_c",
            "G",
            "H",
            "u_alpha_alpha",
            "ok",
        ] {
            assert!(f.get(key).is_some(), "finger lacks {key}");
        }
    }
    assert!(
        fingers[1]["u_alpha_alpha"].is_null(),
        "rolling finger has no U_αα"
    );
    assert!(fingers[0]["u_alpha_alpha"].is_number());
    assert!(v["verify"]["max_rel_diff"].as_f64().unwrap() < 1e-9);
}

#[test]
fn analyze_text_reads_at_a_glance() {
    let out = graspopt()
        .args(["analyze", "scenarios/paper_ex1_sliding.toml"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    for fragment in [
        "Verdict: UNSTABLE",
        "Grasp stiffness H",
        "λ1",
        "pure y translation",
        "mainly rotation",
        "mainly x translation",
        "Fingers:",
        "f1",
        "f2",
        "5.80000e3",
    ] {
        assert!(text.contains(fragment), "text lacks {fragment:?}:\n{text}");
    }
}

/// An unstable grasp is a result, not an error: exit 0 (`json` asserts it), with the verdict
/// in the output. (The text form's exit code and verdict line are checked by
/// `analyze_text_reads_at_a_glance`.)
#[test]
fn unstable_grasp_exits_zero() {
    let v = json(&[
        "analyze",
        "scenarios/paper_ex1_sliding.toml",
        "--format",
        "json",
    ]);
    assert_eq!(v["status"], "ok", "every check passed");
    assert_eq!(v["stable"], false, "and the grasp is unstable");
    assert!(v["lambda_min"].as_f64().unwrap() < 0.0, "λ_min < 0");
}

#[test]
fn undefined_values_are_null_in_json() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("tangential.toml");
    // A sliding contact with a tangential force: H means nothing.
    let text = common::edit(
        &common::example1("sliding", 3.0, 100.0, "[1, 1]"),
        "force = [3e0, 0]",
        "force = [3e0, 0.5]",
    );
    std::fs::write(&path, text).unwrap();
    let v = json(&["analyze", path.to_str().unwrap(), "--format", "json"]);
    assert_eq!(v["status"], "force_not_normal");
    assert!(v["H"].is_null() && v["eigenvalues"].is_null() && v["lambda_min"].is_null());
    assert_eq!(v["stable"], false);
}

fn sweep(file: &str, out: &Path, extra: &[&str]) -> String {
    let o = graspopt()
        .args(["sweep", file, "--quiet", "-o", out.to_str().unwrap()])
        .args(extra)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8(o.stdout).unwrap()
}

#[test]
fn csv_header_has_every_contract_column() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("force.csv");
    sweep("scenarios/paper_fig14_17_force.toml", &out, &[]);
    let mut r = csv::Reader::from_path(&out).unwrap();
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    let mut want = vec![
        "index",
        "mode",
        "fx",
        "status",
        "stable",
        "lambda_min",
        "lambda_1",
        "lambda_2",
        "lambda_3",
        "weighted_lambda_min",
    ];
    want.extend([
        "v_min_x",
        "v_min_y",
        "v_min_zeta",
        "h_xx",
        "h_xy",
        "h_xzeta",
        "h_yy",
        "h_yzeta",
        "h_zetazeta",
        "residual",
    ]);
    for f in ["f1", "f2"] {
        for c in ["fx", "fy", "tau1", "tau2", "u_aa", "ok"] {
            assert!(header.contains(&format!("{f}_{c}")), "missing {f}_{c}");
        }
    }
    assert_eq!(&header[..want.len()], &want[..]);
    let rows: Vec<csv::StringRecord> = r.records().map(|x| x.unwrap()).collect();
    assert_eq!(rows.len(), 802);
    for (i, row) in rows.iter().enumerate() {
        assert_eq!(row[0].parse::<usize>().unwrap(), i, "index order");
    }
    // Rolling fingers leave u_aa empty.
    let uaa = header.iter().position(|h| h == "f1_u_aa").unwrap();
    assert!(rows[0][uaa].parse::<f64>().is_ok());
    assert_eq!(&rows[401][uaa], "");
}

#[test]
fn sweep_rows_equal_analyze_of_the_same_point() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("fig22.csv");
    sweep("scenarios/paper_fig22_23_joint_angle.toml", &out, &[]);
    let mut r = csv::Reader::from_path(&out).unwrap();
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    let rows: Vec<csv::StringRecord> = r.records().map(|x| x.unwrap()).collect();
    let col = |row: &csv::StringRecord, name: &str| -> f64 {
        row[header.iter().position(|h| h == name).unwrap()]
            .parse()
            .unwrap()
    };
    for index in [0usize, 200, 555] {
        let row = &rows[index];
        // The same point as a one-point scenario.
        let text = std::fs::read_to_string("scenarios/paper_fig22_23_joint_angle.toml").unwrap();
        let theta = &row[2];
        let mode = &row[1];
        let sweep_start = text.find("[sweep]").unwrap();
        let sweep_end = text.find("[select]").unwrap();
        let single = format!(
            "{}[sweep]\nmode = {{ values = [\"{mode}\"] }}\ntheta = {{ values = [{theta}] }}\n\n{}",
            &text[..sweep_start],
            &text[sweep_end..]
        );
        let path = dir.path().join(format!("point{index}.toml"));
        std::fs::write(&path, single).unwrap();
        let v = json(&["analyze", path.to_str().unwrap(), "--format", "json"]);
        assert_eq!(v["status"].as_str().unwrap(), &row[3]);
        assert_eq!(v["stable"].as_bool().unwrap().to_string(), &row[4]);
        let ev: Vec<f64> = v["eigenvalues"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        assert_eq!(col(row, "lambda_min"), ev[0]);
        for (k, name) in ["lambda_1", "lambda_2", "lambda_3"].iter().enumerate() {
            assert_eq!(col(row, name), ev[k]);
        }
        assert_eq!(
            col(row, "weighted_lambda_min"),
            v["weighted_lambda_min"].as_f64().unwrap()
        );
        let vmin: Vec<f64> = v["eigenvectors"][0]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        assert_eq!(
            [
                col(row, "v_min_x"),
                col(row, "v_min_y"),
                col(row, "v_min_zeta")
            ],
            [vmin[0], vmin[1], vmin[2]]
        );
        let h = |i: usize, j: usize| v["H"][i][j].as_f64().unwrap();
        for (name, (i, j)) in [
            ("h_xx", (0, 0)),
            ("h_xy", (0, 1)),
            ("h_xzeta", (0, 2)),
            ("h_yy", (1, 1)),
            ("h_yzeta", (1, 2)),
            ("h_zetazeta", (2, 2)),
        ] {
            assert_eq!(col(row, name), h(i, j), "{name}");
        }
        assert_eq!(col(row, "residual"), v["residual"].as_f64().unwrap());
        for (k, f) in ["f1", "f2"].iter().enumerate() {
            let fj = &v["fingers"][k];
            assert_eq!(
                col(row, &format!("{f}_fx")),
                fj["force"][0].as_f64().unwrap()
            );
            assert_eq!(
                col(row, &format!("{f}_fy")),
                fj["force"][1].as_f64().unwrap()
            );
            assert_eq!(
                col(row, &format!("{f}_tau1")),
                fj["tau"][0].as_f64().unwrap()
            );
            assert_eq!(
                col(row, &format!("{f}_tau2")),
                fj["tau"][1].as_f64().unwrap()
            );
            let uaa = &row[header
                .iter()
                .position(|h| *h == format!("{f}_u_aa"))
                .unwrap()];
            match fj["u_alpha_alpha"].as_f64() {
                Some(u) => assert_eq!(uaa.parse::<f64>().unwrap(), u),
                None => assert_eq!(uaa, ""),
            }
            assert_eq!(
                &row[header.iter().position(|h| *h == format!("{f}_ok")).unwrap()],
                fj["ok"].as_bool().unwrap().to_string()
            );
        }
    }
}

#[test]
fn output_is_identical_for_any_thread_count_and_shards_add_up() {
    let dir = tempfile::tempdir().unwrap();
    let one = dir.path().join("one.csv");
    let two = dir.path().join("two.csv");
    sweep(
        "scenarios/paper_fig19_20_curvature.toml",
        &one,
        &["--threads", "1"],
    );
    sweep(
        "scenarios/paper_fig19_20_curvature.toml",
        &two,
        &["--threads", "2"],
    );
    let full = std::fs::read(&one).unwrap();
    assert!(full == std::fs::read(&two).unwrap(), "byte-identical");
    let mut joined = Vec::new();
    for k in 0..3 {
        let part = dir.path().join(format!("part{k}.csv"));
        sweep(
            "scenarios/paper_fig19_20_curvature.toml",
            &part,
            &["--shard", &format!("{k}/3")],
        );
        let bytes = std::fs::read(&part).unwrap();
        let body_start = if k == 0 {
            0
        } else {
            bytes.iter().position(|&b| b == b'\n').unwrap() + 1
        };
        joined.extend_from_slice(&bytes[body_start..]);
    }
    assert!(
        joined == full,
        "shards 0/3, 1/3 and 2/3 together equal the full run"
    );
}

#[test]
fn a_killed_sweep_leaves_no_file_under_the_final_name() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("big.toml");
    let text = common::edit(
        &common::read("scenarios/paper_fig14_17_force.toml"),
        "steps = 401",
        "steps = 50000000",
    );
    std::fs::write(&path, text).unwrap();
    let out = dir.path().join("big.csv");
    let mut child = std::process::Command::new(assert_cmd::cargo::cargo_bin("graspopt"))
        .args([
            "sweep",
            path.to_str().unwrap(),
            "--quiet",
            "-o",
            out.to_str().unwrap(),
        ])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let partial = dir.path().join("big.csv.partial");
    let start = std::time::Instant::now();
    while std::fs::metadata(&partial).map_or(true, |m| m.len() < 100_000)
        && start.elapsed().as_secs() < 60
    {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(
        partial.exists(),
        "rows were being written to the .partial file"
    );
    assert!(!out.exists(), "no file under the final name");
}

#[test]
fn select_writes_the_best_list_with_rank() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("fig22.csv");
    let summary = sweep("scenarios/paper_fig22_23_joint_angle.toml", &out, &[]);
    assert!(
        summary.contains("status counts:") && summary.contains("best points"),
        "{summary}"
    );
    let best = dir.path().join("fig22.best.csv");
    let mut r = csv::Reader::from_path(&best).unwrap();
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    assert_eq!(header[0], "rank");
    let rows: Vec<csv::StringRecord> = r.records().map(|x| x.unwrap()).collect();
    assert_eq!(rows.len(), 5);
    let w = header
        .iter()
        .position(|h| h == "weighted_lambda_min")
        .unwrap();
    let scores: Vec<f64> = rows.iter().map(|r| r[w].parse().unwrap()).collect();
    assert!(scores.windows(2).all(|p| p[0] >= p[1]), "best first");
    // The best of the full CSV is the first of the list.
    let mut all = csv::Reader::from_path(&out).unwrap();
    let h2: Vec<String> = all.headers().unwrap().iter().map(String::from).collect();
    let w2 = h2.iter().position(|h| h == "weighted_lambda_min").unwrap();
    let max = all
        .records()
        .map(|r| r.unwrap())
        .filter(|r| &r[3] == "ok")
        .map(|r| r[w2].parse::<f64>().unwrap())
        .fold(f64::MIN, f64::max);
    assert_eq!(scores[0], max);
    // --no-csv writes the same best list and no CSV.
    let out2 = dir.path().join("nocsv.csv");
    sweep(
        "scenarios/paper_fig22_23_joint_angle.toml",
        &out2,
        &["--no-csv"],
    );
    assert!(!out2.exists());
    assert!(
        std::fs::read(dir.path().join("nocsv.best.csv")).unwrap() == std::fs::read(&best).unwrap(),
        "same best list"
    );
}

#[test]
fn unused_sweep_variable_warns_but_check_prints_nothing_without_warnings() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("unused.toml");
    let text = format!(
        "{}\n[sweep]\nzeta = {{ values = [1, 2] }}\n",
        std::fs::read_to_string("scenarios/paper_ex1_rolling.toml").unwrap()
    );
    std::fs::write(&path, text).unwrap();
    let warns = |out: &std::process::Output| {
        assert!(out.status.success());
        let err = String::from_utf8_lossy(&out.stderr);
        err.contains("warning") && err.contains("`zeta`")
    };
    // `check` prints nothing else on success (the contract), not even on stderr.
    let out = graspopt().arg("check").arg(&path).output().unwrap();
    assert!(!warns(&out) && out.stdout.is_empty() && out.stderr.is_empty());
    let out = graspopt()
        .args(["check", "--warnings"])
        .arg(&path)
        .output()
        .unwrap();
    assert!(warns(&out) && out.stdout.is_empty());
    let out = graspopt()
        .args(["analyze", "--format", "json"])
        .arg(&path)
        .output()
        .unwrap();
    assert!(warns(&out));
}

#[test]
fn analyze_detail_adds_the_derived_analyses() {
    let v = json(&[
        "analyze",
        "scenarios/paper_ex1_sliding.toml",
        "--format",
        "json",
        "--detail",
    ]);
    let d = &v["detail"];
    for key in [
        "fingers",
        "curvature_invariant_directions",
        "b_invariant_directions",
        "fd_invariant_directions",
        "curvature_sensitivity_min_eig",
    ] {
        assert!(d.get(key).is_some(), "detail lacks {key}");
    }
    for key in [
        "dH_dkappa_o",
        "dH_dkappa_f",
        "Q",
        "b",
        "prismatic_equivalent",
        "rolling_minus_sliding",
    ] {
        assert!(
            d["fingers"][0].get(key).is_some(),
            "detail.fingers[0] lacks {key}"
        );
    }
    // Without --detail there is no detail key.
    let plain = json(&[
        "analyze",
        "scenarios/paper_ex1_sliding.toml",
        "--format",
        "json",
    ]);
    assert!(plain.get("detail").is_none());
    let out = graspopt()
        .args(["analyze", "scenarios/paper_ex1_rolling.toml", "--detail"])
        .output()
        .unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("Curvature-invariant directions"), "{text}");
}

#[test]
fn sweep_detail_columns() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("detail.toml");
    let text = std::fs::read_to_string("scenarios/paper_fig19_20_curvature.toml").unwrap()
        + "\n[output]\ndetail = true\n";
    std::fs::write(&path, text).unwrap();
    let out = dir.path().join("detail.csv");
    sweep(path.to_str().unwrap(), &out, &[]);
    let mut r = csv::Reader::from_path(&out).unwrap();
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    for c in [
        "f1_Q_x",
        "f1_Q_y",
        "f1_Q_zeta",
        "f2_Q_x",
        "f2_Q_y",
        "f2_Q_zeta",
        "curvature_sensitivity_min_eig",
    ] {
        assert!(header.contains(&c.to_owned()), "missing {c}");
    }
    let k = header
        .iter()
        .position(|h| h == "curvature_sensitivity_min_eig")
        .unwrap();
    let mut rows = 0;
    for row in r.records() {
        let row = row.unwrap();
        assert_eq!(row.len(), header.len());
        assert!(
            row[k].parse::<f64>().unwrap() <= 1e-12,
            "Σ ∂H/∂κo is negative semi-definite"
        );
        rows += 1;
    }
    // Every point of the grid was checked: as many rows as the committed curve has.
    let committed = csv::Reader::from_path("results/paper_fig19_20_curvature.csv")
        .unwrap()
        .records()
        .count();
    assert!(committed > 0);
    assert_eq!(rows, committed);
}

#[test]
fn merged_shard_best_lists_equal_the_full_run() {
    let dir = tempfile::tempdir().unwrap();
    let full = dir.path().join("full.csv");
    sweep(
        "scenarios/paper_fig22_23_joint_angle.toml",
        &full,
        &["--no-csv"],
    );
    let mut parts = Vec::new();
    for k in 0..3 {
        let part = dir.path().join(format!("part{k}.csv"));
        sweep(
            "scenarios/paper_fig22_23_joint_angle.toml",
            &part,
            &["--no-csv", "--shard", &format!("{k}/3")],
        );
        parts.push(dir.path().join(format!("part{k}.best.csv")));
    }
    let merged = dir.path().join("merged.best.csv");
    let o = graspopt()
        .arg("merge-best")
        .args(&parts)
        .args(["-o", merged.to_str().unwrap(), "--top", "5"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        std::fs::read(&merged).unwrap() == std::fs::read(dir.path().join("full.best.csv")).unwrap(),
        "same ranking"
    );
    let bad = graspopt()
        .args([
            "merge-best",
            "scenarios/paper_ex1_rolling.toml",
            "-o",
            merged.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
}

#[test]
fn merge_best_refuses_top_zero_and_non_finite_scores() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("merged.best.csv");
    let csv = dir.path().join("s.csv");
    sweep(
        "scenarios/paper_fig22_23_joint_angle.toml",
        &csv,
        &["--no-csv"],
    );
    let best = dir.path().join("s.best.csv");
    // `--top 0` is refused as `[select] top = 0` is.
    let o = graspopt()
        .arg("merge-best")
        .arg(&best)
        .args(["-o", out.to_str().unwrap(), "--top", "0"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("--top") && e.contains("≥ 1"), "{e}");
    assert!(!out.exists());
    // A NaN (or infinite) score is no score a sweep ranks: refused, naming the line.
    let text = std::fs::read_to_string(&best).unwrap();
    let mut r = csv::Reader::from_reader(text.as_bytes());
    let k = r
        .headers()
        .unwrap()
        .iter()
        .position(|c| c == "weighted_lambda_min")
        .unwrap();
    for bad in ["NaN", "inf", "-inf"] {
        let mut lines: Vec<String> = text.lines().map(String::from).collect();
        let mut fields: Vec<String> = lines[2].split(',').map(String::from).collect();
        fields[k] = bad.to_owned();
        lines[2] = fields.join(",");
        let edited = dir.path().join("edited.best.csv");
        std::fs::write(&edited, lines.join("\n") + "\n").unwrap();
        let o = graspopt()
            .arg("merge-best")
            .arg(&edited)
            .args(["-o", out.to_str().unwrap()])
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "{bad}");
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(
            e.contains("line 3") && e.contains("weighted_lambda_min") && e.contains(bad),
            "{e}"
        );
        assert!(!out.exists());
    }
    // An empty file among the lists is named itself (the next list was blamed for differing
    // from it).
    let empty = dir.path().join("empty.best.csv");
    std::fs::write(&empty, "").unwrap();
    let o = graspopt()
        .arg("merge-best")
        .arg(&empty)
        .arg(&best)
        .args(["-o", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("empty.best.csv: `rank` is not the first column: not a best list"),
        "{e}"
    );
}

#[test]
fn stiffness_by_design_reports_the_joint_stiffness() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("design.toml");
    // Both fingers.
    let text = common::edit_n(
        &common::read("scenarios/paper_ex1_sliding.toml"),
        "stiffness = [1, 1]",
        "stiffness = { prismatic = [1000, 2000] }",
        2,
    );
    std::fs::write(&path, &text).unwrap();
    let v = json(&["analyze", path.to_str().unwrap(), "--format", "json"]);
    // The report carries the design and the joint stiffness the library computed from it
    // (whose values, Eq. 72, tests/detail.rs checks).
    let library = common::analyze(&text);
    for (k, f) in v["fingers"].as_array().unwrap().iter().enumerate() {
        let design: Vec<f64> = f["prismatic_stiffness"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        assert_eq!(design, [1000.0, 2000.0], "finger {k}");
        let s = &library.fingers()[k].joint_stiffness;
        for i in 0..2 {
            for j in 0..2 {
                let reported = f["joint_stiffness"][i][j].as_f64().unwrap();
                assert!(
                    common::rel(reported, s[(i, j)]) <= 1e-15,
                    "finger {k} S[{i}][{j}]: reported {reported}, library {}",
                    s[(i, j)]
                );
            }
        }
    }
    let out = graspopt()
        .args(["analyze", path.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&out.stdout).contains("stiffness by design"));
}

#[test]
fn point_statuses_in_a_sweep_leave_undefined_values_empty() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("statuses.toml");
    // κo + κf crosses zero (κf = 200) and θ = π/2 straightens the fingers (sliding: J_kf singular).
    let text = common::read("scenarios/paper_fig22_23_joint_angle.toml");
    let text = common::edit(
        &text,
        "mode = { values = [\"sliding\", \"rolling\"] }",
        "mode = { values = [\"sliding\"] }\nk = { values = [-250, -200, -50] }",
    );
    let text = common::edit(
        &text,
        "theta = { from = \"pi/12\", to = \"5*pi/12\", steps = 361 }",
        "theta = { values = [\"pi/4\", \"pi/2\"] }",
    );
    // Both fingers.
    let text = common::edit_n(&text, "curvature = -50", "curvature = \"k\"", 2);
    std::fs::write(&path, text).unwrap();
    let out = dir.path().join("statuses.csv");
    sweep(path.to_str().unwrap(), &out, &[]);
    let mut r = csv::Reader::from_path(&out).unwrap();
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    let h_xx = header.iter().position(|h| h == "h_xx").unwrap();
    let got: Vec<(String, String)> = r
        .records()
        .map(|x| x.unwrap())
        .map(|row| (row[4].to_owned(), row[h_xx].to_owned()))
        .collect();
    for (status, h) in &got {
        if status == "invalid_curvature" || status == "singular" {
            assert_eq!(h, "", "H is empty at status {status}");
        } else {
            assert!(h.parse::<f64>().is_ok());
        }
    }
    let statuses: Vec<&str> = got.iter().map(|g| g.0.as_str()).collect();
    // k = -250, -200 (κo + κf ≤ 0) then -50, each at θ = π/4 and π/2.
    assert_eq!(
        statuses,
        [
            "invalid_curvature",
            "singular",
            "invalid_curvature",
            "singular",
            "ok",
            "singular"
        ]
    );
}
