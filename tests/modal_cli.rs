//! Modal outputs through the command line: `[object] inertia`, the CSV columns
//! `modal_lambda_min` / `natural_freq_min`, the JSON `modal` object, `[select] objective =
//! "natural_freq"`, frame invariance on the shipped pair, and bad input.

mod common;

use assert_cmd::Command;
use serde_json::Value;
use std::path::Path;

fn bin() -> Command {
    Command::cargo_bin("graspopt").unwrap()
}

fn analyze_json(path: &Path) -> Value {
    common::run_json(&["analyze", path.to_str().unwrap(), "--format", "json"])
}

fn analyze_text(path: &Path) -> String {
    common::run_text(&["analyze", path.to_str().unwrap()])
}

fn write(dir: &Path, name: &str, text: &str) -> std::path::PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// The mass matrix of the contract, from the scenario's numbers.
fn mass_matrix(m: f64, c: [f64; 2], i: f64) -> [[f64; 3]; 3] {
    [
        [m, 0.0, -m * c[1]],
        [0.0, m, m * c[0]],
        [-m * c[1], m * c[0], i + m * (c[0] * c[0] + c[1] * c[1])],
    ]
}

fn mat_vec(a: &[[f64; 3]; 3], v: &[f64; 3]) -> [f64; 3] {
    std::array::from_fn(|r| (0..3).map(|k| a[r][k] * v[k]).sum())
}

fn row3(v: &Value) -> [f64; 3] {
    std::array::from_fn(|k| f(&v[k]))
}

#[test]
fn the_frame_pair_has_equal_modal_lambda_min_and_different_lambda_min() {
    let a = analyze_json(Path::new("scenarios/modal_frame_a.toml"));
    let b = analyze_json(Path::new("scenarios/modal_frame_b.toml"));
    assert_eq!(a["status"], "ok");
    assert_eq!(b["status"], "ok");
    let (ma, mb) = (f(&a["modal_lambda_min"]), f(&b["modal_lambda_min"]));
    assert!(
        (ma - mb).abs() <= 1e-10 * ma.abs(),
        "modal_lambda_min {ma} vs {mb}"
    );
    for k in 0..3 {
        let (x, y) = (f(&a["modal"]["lambdas"][k]), f(&b["modal"]["lambdas"][k]));
        assert!((x - y).abs() <= 1e-10 * x.abs(), "μ{k}: {x} vs {y}");
    }
    let (la, lb) = (f(&a["lambda_min"]), f(&b["lambda_min"]));
    assert!(
        (la - lb).abs() > 1e-6 * la.abs(),
        "λ_min depends on the frame: {la} vs {lb}"
    );
    // The same through the CSV of a sweep.
    let dir = tempfile::tempdir().unwrap();
    let mut got = Vec::new();
    for name in ["modal_frame_a", "modal_frame_b"] {
        let out = dir.path().join(format!("{name}.csv"));
        bin()
            .args(["sweep", &format!("scenarios/{name}.toml"), "--quiet", "-o"])
            .arg(&out)
            .assert()
            .success();
        let mut r = csv::Reader::from_path(&out).unwrap();
        let h = r.headers().unwrap().clone();
        let at = h.iter().position(|c| c == "modal_lambda_min").unwrap();
        let row = r.records().next().unwrap().unwrap();
        got.push(row[at].parse::<f64>().unwrap());
    }
    assert_eq!(got[0], ma, "CSV and JSON agree");
    assert!((got[0] - got[1]).abs() <= 1e-10 * got[0].abs());
}

#[test]
fn modal_json_is_the_generalized_eigenproblem_of_the_reported_h() {
    let v = analyze_json(Path::new("scenarios/modal_frame_b.toml"));
    let c = [
        0.3f64.cos() * -0.01 + 0.3f64.sin() * 0.01,
        -(0.3f64.sin()) * -0.01 + 0.3f64.cos() * 0.01,
    ];
    let m = mass_matrix(0.1, c, 2.7e-5);
    let h: [[f64; 3]; 3] = std::array::from_fn(|r| row3(&v["H"][r]));
    let scale = h.iter().flatten().fold(0.0f64, |a, x| a.max(x.abs()));
    let lambdas = row3(&v["modal"]["lambdas"]);
    assert!(lambdas[0] <= lambdas[1] && lambdas[1] <= lambdas[2]);
    assert!((f(&v["modal_lambda_min"]) - lambdas[0]).abs() <= 1e-12 * lambdas[2].abs());
    for k in 0..3 {
        let x = row3(&v["modal"]["vectors"][k]);
        let (hx, mx) = (mat_vec(&h, &x), mat_vec(&m, &x));
        for r in 0..3 {
            assert!(
                (hx[r] - lambdas[k] * mx[r]).abs()
                    <= 1e-9 * scale * x.iter().map(|a| a.abs()).sum::<f64>(),
                "H v = μ M v, mode {k} row {r}"
            );
        }
        let norm: f64 = (0..3).map(|r| x[r] * mx[r]).sum();
        assert!((norm - 1.0).abs() < 1e-9, "vᵀMv = {norm}");
        let big = x
            .iter()
            .copied()
            .fold(0.0f64, |a, b| if b.abs() > a.abs() { b } else { a });
        assert!(big > 0.0, "sign rule");
        let freq = f(&v["modal"]["natural_freqs"][k]);
        assert!((freq - lambdas[k].sqrt() / (2.0 * std::f64::consts::PI)).abs() <= 1e-12 * freq);
    }
    assert_eq!(v["natural_freq_min"], v["modal"]["natural_freqs"][0]);
    let text = analyze_text(Path::new("scenarios/modal_frame_b.toml"));
    assert!(text.contains("Natural modes"), "{text}");
    let f1 = format!("{:.6} Hz", f(&v["natural_freq_min"]));
    assert!(text.contains(&f1), "text shows {f1}: {text}");
}

#[test]
fn without_an_inertia_or_a_mass_the_modal_outputs_are_empty() {
    let dir = tempfile::tempdir().unwrap();
    let no_inertia = std::fs::read_to_string("scenarios/gravity_held_from_below.toml").unwrap();
    let massless = std::fs::read_to_string("scenarios/paper_ex1_rolling.toml")
        .unwrap()
        .replacen("[[finger]]", "[object]\ninertia = 1e-5\n\n[[finger]]", 1);
    for (name, text) in [("no_inertia.toml", no_inertia), ("massless.toml", massless)] {
        let p = write(dir.path(), name, &text);
        let v = analyze_json(&p);
        assert_eq!(v["status"], "ok");
        assert!(v["H"].is_array());
        assert!(v["modal_lambda_min"].is_null(), "{name}");
        assert!(v["natural_freq_min"].is_null(), "{name}");
        assert!(v["modal"].is_null(), "{name}");
        let out = dir.path().join(format!("{name}.csv"));
        bin()
            .arg("sweep")
            .arg(&p)
            .arg("--quiet")
            .arg("-o")
            .arg(&out)
            .assert()
            .success();
        let mut r = csv::Reader::from_path(&out).unwrap();
        let h = r.headers().unwrap().clone();
        let row = r.records().next().unwrap().unwrap();
        for col in ["modal_lambda_min", "natural_freq_min"] {
            let at = h.iter().position(|c| c == col).unwrap();
            assert_eq!(&row[at], "", "{name}: {col}");
        }
        assert_eq!(
            h.iter().position(|c| c == "modal_lambda_min"),
            h.iter().position(|c| c == "residual").map(|i| i + 1),
            "the modal columns follow residual"
        );
    }
}

#[test]
fn an_unstable_mode_has_no_natural_frequency() {
    // Example 1 rolling at fx = 25 N is past the 18.8 N loss of rotational stiffness.
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string("scenarios/paper_ex1_rolling.toml")
        .unwrap()
        .replace("force = [3, 0]", "force = [25, 0]")
        .replace("force = [-3, 0]", "force = [-25, 0]")
        .replacen(
            "[[finger]]",
            "[object]\nmass = 0.1\ngravity = [0, 0]\ninertia = 2e-5\n\n[[finger]]",
            1,
        );
    let v = analyze_json(&write(dir.path(), "unstable.toml", &text));
    assert!(f(&v["lambda_min"]) < 0.0);
    assert!(f(&v["modal_lambda_min"]) < 0.0);
    assert!(v["natural_freq_min"].is_null());
    assert!(v["modal"]["natural_freqs"][0].is_null());
    assert!(v["modal"]["natural_freqs"][2].is_number());
}

#[test]
fn natural_freq_selection_ranks_by_modal_lambda_min() {
    let dir = tempfile::tempdir().unwrap();
    let csv_path = dir.path().join("nf.csv");
    bin()
        .args([
            "sweep",
            "scenarios/natural_freq_joint_angle.toml",
            "--quiet",
            "-o",
        ])
        .arg(&csv_path)
        .assert()
        .success();
    let mut r = csv::Reader::from_path(&csv_path).unwrap();
    let h = r.headers().unwrap().clone();
    let at = |n: &str| h.iter().position(|c| c == n).unwrap();
    let (mcol, icol, scol) = (at("modal_lambda_min"), at("index"), at("status"));
    let mut all: Vec<(f64, u64)> = r
        .records()
        .map(|x| x.unwrap())
        .filter(|x| &x[scol] == "ok")
        .map(|x| (x[mcol].parse().unwrap(), x[icol].parse().unwrap()))
        .collect();
    all.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    let best_path = dir.path().join("nf.best.csv");
    let mut b = csv::Reader::from_path(&best_path).unwrap();
    let got: Vec<u64> = b
        .records()
        .map(|x| x.unwrap()[icol + 1].parse().unwrap())
        .collect();
    let want: Vec<u64> = all.iter().take(5).map(|x| x.1).collect();
    assert_eq!(got, want);
    // The ranking differs from the one by λ_min on this grasp.
    let lcol = at("weighted_lambda_min");
    let mut r = csv::Reader::from_path(&csv_path).unwrap();
    let mut by_l: Vec<(f64, u64)> = r
        .records()
        .map(|x| x.unwrap())
        .map(|x| (x[lcol].parse().unwrap(), x[icol].parse().unwrap()))
        .collect();
    by_l.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    assert_ne!(by_l[0].1, want[0]);
    // The committed results are what the shipped sweep produces.
    assert_eq!(
        std::fs::read(&csv_path).unwrap(),
        std::fs::read("results/natural_freq_joint_angle.csv").unwrap()
    );
    assert_eq!(
        std::fs::read(&best_path).unwrap(),
        std::fs::read("results/natural_freq_joint_angle.best.csv").unwrap()
    );
}

#[test]
fn bad_modal_input_exits_2_naming_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let base = std::fs::read_to_string("scenarios/natural_freq_joint_angle.toml").unwrap();
    let cases = [
        (
            "no_inertia.toml",
            base.replace("inertia = 1e-5\n", ""),
            ["select.objective", "object.inertia"],
        ),
        (
            "zero_inertia.toml",
            base.replace("inertia = 1e-5", "inertia = 0"),
            ["object.inertia", "> 0"],
        ),
        (
            "negative_inertia.toml",
            base.replace("inertia = 1e-5", "inertia = \"-1e-5\""),
            ["object.inertia", "-1e-5"],
        ),
        (
            "massless.toml",
            base.replace("mass = 0.05", "mass = 0"),
            ["object.mass", "natural_freq"],
        ),
    ];
    for (name, text, fragments) in cases {
        let p = write(dir.path(), name, &text);
        let out = bin().arg("check").arg(&p).output().unwrap();
        let err = String::from_utf8(out.stderr).unwrap();
        assert_eq!(out.status.code(), Some(2), "{name}: {err}");
        assert!(!err.contains("panicked"), "{err}");
        for frag in fragments {
            assert!(err.contains(frag), "{name}: `{frag}` in {err}");
        }
    }
}

/// "Wherever a number is expected … a string holding an expression may stand": a swept
/// `inertia` gives each point the modal outputs of that value as a constant, and a point where
/// it is ≤ 0 is `invalid_input` naming `object.inertia` (the sweep goes on).
#[test]
fn a_swept_inertia_is_each_points_constant() {
    let dir = tempfile::tempdir().unwrap();
    let base = std::fs::read_to_string("scenarios/natural_freq_joint_angle.toml").unwrap();
    let swept = common::edit(
        &common::edit(&base, "inertia = 1e-5", "inertia = \"j\""),
        "[sweep]\n",
        "[sweep]\nj = { values = [1e-5, 3e-5, -1e-5] }\n",
    );
    let s = common::scenario(&swept);
    let per_j = s.len() / 3;
    let mut ev = graspopt::run::point::PointEvaluator::new(&s);
    for (k, j) in [1e-5, 3e-5].into_iter().enumerate() {
        let c = common::scenario(&common::edit(
            &base,
            "inertia = 1e-5",
            &format!("inertia = {j:?}"),
        ));
        let mut cv = graspopt::run::point::PointEvaluator::new(&c);
        for i in [0, per_j / 2, per_j - 1] {
            let a = ev.evaluate(k as u64 * per_j + i).clone();
            let b = cv.evaluate(i).clone();
            assert!(a.modal_lambda_min.is_some(), "j = {j}");
            assert_eq!(a.modal_lambda_min, b.modal_lambda_min, "j = {j}, point {i}");
            assert_eq!(a.natural_freq_min, b.natural_freq_min, "j = {j}, point {i}");
        }
    }
    let p = write(dir.path(), "swept_inertia.toml", &swept);
    let v = common::run_json(&[
        "analyze",
        p.to_str().unwrap(),
        "--format",
        "json",
        "--index",
        &(2 * per_j).to_string(),
    ]);
    assert_eq!(v["status"], "invalid_input");
    let text = common::run_text(&[
        "analyze",
        p.to_str().unwrap(),
        "--index",
        &(2 * per_j).to_string(),
    ]);
    assert!(text.contains("object.inertia: must be > 0"), "{text}");
}

#[test]
fn modal_sweeps_are_the_same_bytes_for_1_and_2_threads() {
    let dir = tempfile::tempdir().unwrap();
    let mut got = Vec::new();
    for threads in ["1", "2"] {
        let out = dir.path().join(format!("nf{threads}.csv"));
        bin()
            .args([
                "sweep",
                "scenarios/natural_freq_joint_angle.toml",
                "--quiet",
            ])
            .args(["--threads", threads, "-o"])
            .arg(&out)
            .assert()
            .success();
        let best = dir.path().join(format!("nf{threads}.best.csv"));
        got.push((std::fs::read(&out).unwrap(), std::fs::read(&best).unwrap()));
    }
    assert!(
        got[0] == got[1],
        "1 and 2 threads give the same CSV and best list"
    );
}
