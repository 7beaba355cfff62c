//! Finding and reading the answers: `[select] distinct` against a brute
//! force over the whole grid, the `on_border` column and summary, `analyze`/`draw` `--rank` and
//! `--set`, sweep values in text with 12 significant digits, null `G`/`residual` where no grasp
//! is built, `reach` at `unreachable`, and the `natural_freq` summary.

mod common;

use assert_cmd::Command;
use serde_json::Value;
use std::path::{Path, PathBuf};

const FIXTURE: &str = include_str!("../scenarios/plan_fixture_plate.toml");
const REFINED: &str = include_str!("../scenarios/paper_fig22_23_refined.toml");
const JOINT_ANGLE: &str = include_str!("../scenarios/paper_fig22_23_joint_angle.toml");
const PLANNED: &str = include_str!("../scenarios/paper_ex1_planned.toml");
const ROLLING: &str = include_str!("../scenarios/paper_ex1_rolling.toml");
const NATURAL: &str = include_str!("../scenarios/natural_freq_joint_angle.toml");

fn graspopt() -> Command {
    Command::cargo_bin("graspopt").unwrap()
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn run(args: &[&str]) -> (String, String) {
    let out = graspopt().args(args).output().unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    (
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    )
}

fn fails(args: &[&str], message: &str) {
    let out = graspopt().args(args).output().unwrap();
    assert_eq!(out.status.code(), Some(2), "{args:?}");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains(message), "{args:?}: {err}");
    assert!(!err.contains("panicked"), "{err}");
}

fn json(args: &[&str]) -> Value {
    serde_json::from_str(&run(args).0).unwrap()
}

/// The fixture plate with `distinct` and `top` set.
fn fixture_with(distinct: &str, top: usize) -> String {
    FIXTURE.replacen(
        "[select]\ntop = 10\n",
        &format!("[select]\ntop = {top}\ndistinct = {distinct}\n"),
        1,
    )
}

/// Rows of a CSV as (header, records).
fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut r = csv::Reader::from_path(path).unwrap();
    let h = r.headers().unwrap().iter().map(String::from).collect();
    let rows = r
        .records()
        .map(|x| x.unwrap().iter().map(String::from).collect())
        .collect();
    (h, rows)
}

fn col(h: &[String], name: &str) -> usize {
    h.iter().position(|c| c == name).unwrap()
}

/// The greedy rule of `distinct` over the whole grid, from the full CSV: every `ok` point ranked
/// by weighted λ_min (ties by index), grid positions from the values s1 (0.55..0.95, 41 steps)
/// and s2 (0.35..0.55, 21 steps) rounded to whole steps.
fn brute_force(csv: &Path, d: f64, top: usize) -> Vec<u64> {
    let (h, rows) = read_csv(csv);
    let (i, st, w, s1, s2) = (
        col(&h, "index"),
        col(&h, "status"),
        col(&h, "weighted_lambda_min"),
        col(&h, "s1"),
        col(&h, "s2"),
    );
    let mut ranked: Vec<(f64, u64, f64, f64)> = rows
        .iter()
        .filter(|r| r[st] == "ok" && !r[w].is_empty())
        .map(|r| {
            let p1 = ((r[s1].parse::<f64>().unwrap() - 0.55) / 0.01).round();
            let p2 = ((r[s2].parse::<f64>().unwrap() - 0.35) / 0.01).round();
            (r[w].parse().unwrap(), r[i].parse().unwrap(), p1, p2)
        })
        .collect();
    ranked.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    let mut kept: Vec<(u64, f64, f64)> = Vec::new();
    for (_, index, p1, p2) in ranked {
        if kept.len() == top {
            break;
        }
        if kept
            .iter()
            .all(|&(_, q1, q2)| (p1 - q1).abs().max((p2 - q2).abs()) > d)
        {
            kept.push((index, p1, p2));
        }
    }
    kept.into_iter().map(|k| k.0).collect()
}

fn best_indices(best: &Path) -> Vec<u64> {
    let (h, rows) = read_csv(best);
    let i = col(&h, "index");
    rows.iter().map(|r| r[i].parse().unwrap()).collect()
}

#[test]
fn distinct_equals_the_greedy_rule_over_the_whole_grid_for_any_thread_count() {
    for (d, top) in [("3", 10), ("2.5", 12), ("1", 30), ("0", 10)] {
        let dir = tempfile::tempdir().unwrap();
        let toml = write(dir.path(), "s.toml", &fixture_with(d, top));
        let toml = toml.to_str().unwrap();
        let mut lists = Vec::new();
        for threads in ["1", "2"] {
            let csv = dir.path().join(format!("t{threads}.csv"));
            run(&[
                "sweep",
                toml,
                "--quiet",
                "--threads",
                threads,
                "-o",
                csv.to_str().unwrap(),
            ]);
            let expected = brute_force(&csv, d.parse().unwrap(), top);
            assert!(expected.len() >= 4, "d = {d}: {expected:?}");
            let best = dir.path().join(format!("t{threads}.best.csv"));
            assert_eq!(best_indices(&best), expected, "d = {d}, threads {threads}");
            lists.push(std::fs::read(&best).unwrap());
            // Without CSV: the same list, byte for byte.
            let no_csv = dir.path().join(format!("n{threads}.csv"));
            run(&[
                "sweep",
                toml,
                "--quiet",
                "--no-csv",
                "--threads",
                threads,
                "-o",
                no_csv.to_str().unwrap(),
            ]);
            assert_eq!(
                std::fs::read(dir.path().join(format!("n{threads}.best.csv"))).unwrap(),
                lists[lists.len() - 1],
                "d = {d}: --no-csv"
            );
        }
        assert_eq!(lists[0], lists[1], "d = {d}: threads 1 and 2");
        let (h, rows) = read_csv(&dir.path().join("t1.best.csv"));
        if d == "0" {
            assert!(!h.contains(&"steps_to_better".to_owned()));
        } else {
            // Every row is more than d steps from every better one.
            let k = col(&h, "steps_to_better");
            assert_eq!(rows[0][k], "");
            for r in &rows[1..] {
                assert!(r[k].parse::<f64>().unwrap() > d.parse().unwrap(), "{r:?}");
            }
        }
    }
}

#[test]
fn distinct_3_spreads_the_list_that_neighbours_of_one_point_fill_without_it() {
    let dir = tempfile::tempdir().unwrap();
    let plain = write(dir.path(), "p.toml", &fixture_with("0", 10));
    let spread = write(dir.path(), "d.toml", &fixture_with("3", 10));
    let (p, d) = (dir.path().join("p.csv"), dir.path().join("d.csv"));
    run(&[
        "sweep",
        plain.to_str().unwrap(),
        "--quiet",
        "--no-csv",
        "-o",
        p.to_str().unwrap(),
    ]);
    let (out, _) = run(&[
        "sweep",
        spread.to_str().unwrap(),
        "--quiet",
        "--no-csv",
        "-o",
        d.to_str().unwrap(),
    ]);
    assert!(out.contains("more than 3 grid steps apart"), "{out}");
    let (a, b) = (
        best_indices(&dir.path().join("p.best.csv")),
        best_indices(&dir.path().join("d.best.csv")),
    );
    assert_eq!(a[0], b[0], "the best point is the best point");
    assert_ne!(a, b);
}

#[test]
fn merge_best_applies_distinct_again_and_needs_the_scenario() {
    let dir = tempfile::tempdir().unwrap();
    let toml = write(dir.path(), "s.toml", &fixture_with("3", 10));
    let toml = toml.to_str().unwrap();
    let whole = dir.path().join("whole.csv");
    run(&[
        "sweep",
        toml,
        "--quiet",
        "--no-csv",
        "-o",
        whole.to_str().unwrap(),
    ]);
    let mut parts = Vec::new();
    for k in 0..3 {
        let part = dir.path().join(format!("part{k}.csv"));
        let shard = format!("{k}/3");
        run(&[
            "sweep",
            toml,
            "--quiet",
            "--no-csv",
            "--shard",
            &shard,
            "-o",
            part.to_str().unwrap(),
        ]);
        parts.push(dir.path().join(format!("part{k}.best.csv")));
    }
    let parts: Vec<&str> = parts.iter().map(|p| p.to_str().unwrap()).collect();
    let merged = dir.path().join("merged.best.csv");
    let mut args = vec!["merge-best"];
    args.extend(&parts);
    args.extend(["-o", merged.to_str().unwrap()]);
    fails(
        &args,
        "merge-best needs --scenario FILE to apply distinct again",
    );
    args.extend(["--scenario", toml]);
    run(&args);
    assert_eq!(
        String::from_utf8(std::fs::read(&merged).unwrap()).unwrap(),
        String::from_utf8(std::fs::read(dir.path().join("whole.best.csv")).unwrap()).unwrap()
    );
    // A list of another scenario does not pass for this one.
    let other = write(dir.path(), "o.toml", &fixture_with("0", 10));
    let o = dir.path().join("o.csv");
    run(&[
        "sweep",
        other.to_str().unwrap(),
        "--quiet",
        "--no-csv",
        "-o",
        o.to_str().unwrap(),
    ]);
    let ob = dir.path().join("o.best.csv");
    fails(
        &[
            "merge-best",
            ob.to_str().unwrap(),
            "-o",
            merged.to_str().unwrap(),
            "--scenario",
            toml,
        ],
        "its columns are not those of the best list of scenario",
    );
}

#[test]
fn a_bad_distinct_is_a_scenario_error_naming_the_field() {
    let dir = tempfile::tempdir().unwrap();
    for (value, message) in [
        ("-1", "select.distinct"),
        ("\"s1\"", "select.distinct"),
        ("\"1/0\"", "select.distinct"),
    ] {
        let toml = write(dir.path(), "s.toml", &fixture_with(value, 10));
        fails(&["check", toml.to_str().unwrap()], message);
    }
}

#[test]
fn optima_on_the_border_are_a_column_and_a_summary_line() {
    let dir = tempfile::tempdir().unwrap();
    let toml = write(dir.path(), "s.toml", JOINT_ANGLE);
    let csv = dir.path().join("s.csv");
    let (out, _) = run(&[
        "sweep",
        toml.to_str().unwrap(),
        "--quiet",
        "-o",
        csv.to_str().unwrap(),
    ]);
    let (h, rows) = read_csv(&dir.path().join("s.best.csv"));
    let (b, theta) = (col(&h, "on_border"), col(&h, "theta"));
    assert_eq!(h.last().unwrap(), "on_border");
    let last = 5.0 * std::f64::consts::PI / 12.0;
    let first = std::f64::consts::PI / 12.0;
    let mut on = 0;
    for r in &rows {
        let t: f64 = r[theta].parse().unwrap();
        let border = t == last || t == first;
        // `mode` is a string variable: never on a border.
        assert_eq!(r[b], if border { "theta" } else { "" }, "{r:?}");
        on += border as usize;
    }
    assert!(on >= 1);
    assert!(
        out.contains("[on the border: theta = 1.308996939]"),
        "{out}"
    );
    assert!(
        out.contains("lie on the border of the swept range (theta = 1.308996939)"),
        "{out}"
    );
    // Every committed best list has the column.
    for e in std::fs::read_dir("results").unwrap() {
        let p = e.unwrap().path();
        if p.to_str().unwrap().ends_with(".best.csv") {
            let (h, _) = read_csv(&p);
            assert!(h.contains(&"on_border".to_owned()), "{}", p.display());
        }
    }
}

#[test]
fn rank_analyses_a_row_of_the_best_list_and_refined_values_where_it_moved() {
    let dir = tempfile::tempdir().unwrap();
    let toml = write(dir.path(), "r.toml", REFINED);
    let toml = toml.to_str().unwrap();
    let csv = dir.path().join("r.csv");
    run(&[
        "sweep",
        toml,
        "--quiet",
        "--no-csv",
        "-o",
        csv.to_str().unwrap(),
    ]);
    let (h, rows) = read_csv(&dir.path().join("r.best.csv"));
    let (i, theta, refined, w) = (
        col(&h, "index"),
        col(&h, "theta"),
        col(&h, "refined"),
        col(&h, "weighted_lambda_min"),
    );
    let moved = rows.iter().position(|r| r[refined] == "true").unwrap();
    for (k, r) in rows.iter().enumerate() {
        let rank = (k + 1).to_string();
        let v = json(&["analyze", toml, "--rank", &rank, "--format", "json"]);
        assert_eq!(
            v["index"].as_u64(),
            Some(r[i].parse().unwrap()),
            "rank {rank}"
        );
        assert_eq!(
            v["point"]["theta"].as_f64(),
            Some(r[theta].parse().unwrap())
        );
        assert_eq!(v["point"]["mode"].as_str(), Some("rolling"));
        assert_eq!(
            v["weighted_lambda_min"].as_f64(),
            Some(r[w].parse().unwrap())
        );
    }
    let rank = (moved + 1).to_string();
    let (text, err) = run(&["analyze", toml, "--rank", &rank]);
    assert!(
        text.contains(&format!("best-list rank {rank} (refined from grid point")),
        "{text}"
    );
    assert!(err.contains("evaluating all 722 grid points"), "{err}");
    // draw --rank draws that point.
    let svg = dir.path().join("r.svg");
    let (out, _) = run(&["draw", toml, "--rank", &rank, "-o", svg.to_str().unwrap()]);
    assert!(out.contains("refined from grid point"), "{out}");
    assert!(std::fs::read_to_string(&svg)
        .unwrap()
        .contains("refined from grid point"));
}

#[test]
fn set_evaluates_at_given_values_off_the_grid() {
    let dir = tempfile::tempdir().unwrap();
    let toml = write(dir.path(), "j.toml", JOINT_ANGLE);
    let toml = toml.to_str().unwrap();
    let v = json(&[
        "analyze",
        toml,
        "--set",
        "theta=pi/4 + 0.001",
        "--format",
        "json",
    ]);
    assert!(v["index"].is_null());
    assert_eq!(
        v["point"]["theta"].as_f64(),
        Some(std::f64::consts::PI / 4.0 + 0.001)
    );
    // The other variable at grid point 0's value (sliding), or --index's.
    assert_eq!(v["point"]["mode"], "sliding");
    // The last grid point (rolling, θ = 5π/12) of 2 × 361.
    let v = json(&[
        "analyze",
        toml,
        "--index",
        "721",
        "--set",
        "theta=0.5",
        "--format",
        "json",
    ]);
    assert_eq!(v["point"]["mode"], "rolling");
    assert_eq!(v["point"]["theta"].as_f64(), Some(0.5));
    // A string value, and the same point as --index gives.
    let a = json(&["analyze", toml, "--set", "mode=rolling", "--format", "json"]);
    let b = json(&["analyze", toml, "--index", "361", "--format", "json"]);
    assert_eq!(a["point"], b["point"]);
    assert_eq!(a["H"], b["H"]);
    assert_eq!(b["index"].as_u64(), Some(361));
    let (text, _) = run(&[
        "analyze",
        toml,
        "--set",
        "theta=0.5",
        "--set",
        "mode=rolling",
    ]);
    assert!(
        text.contains("point set by --set: mode = \"rolling\", theta = 0.5"),
        "{text}"
    );
    let svg = dir.path().join("j.svg");
    run(&[
        "draw",
        toml,
        "--set",
        "theta=0.5",
        "-o",
        svg.to_str().unwrap(),
    ]);
}

#[test]
fn every_bad_rank_and_set_is_exit_2_with_its_message() {
    let dir = tempfile::tempdir().unwrap();
    let toml = write(dir.path(), "j.toml", JOINT_ANGLE);
    let toml = toml.to_str().unwrap();
    let rolling = write(dir.path(), "e.toml", ROLLING);
    let rolling = rolling.to_str().unwrap();
    for cmd in ["analyze", "draw"] {
        let svg = dir.path().join("x.svg");
        let o = svg.to_str().unwrap();
        let with = |extra: &[&'static str]| -> Vec<String> {
            let mut v: Vec<String> = vec![cmd.into(), toml.into()];
            v.extend(extra.iter().map(|s| s.to_string()));
            if cmd == "draw" {
                v.extend(["-o".into(), o.into()]);
            }
            v
        };
        let cases: Vec<(Vec<String>, &str)> = vec![
            (with(&["--set", "thta=1"]), "`thta` is not a sweep variable (did you mean `theta`?); the sweep variables are: mode, theta"),
            (with(&["--set", "theta=1", "--set", "theta=2"]), "--set theta=… is given twice"),
            (with(&["--set", "theta"]), "--set theta: expected NAME=VALUE"),
            (with(&["--set", "theta=x+1"]), "--set theta=x+1: not a constant expression"),
            (with(&["--set", "theta=1/0"]), "--set theta=1/0: not a constant expression"),
            (with(&["--set", "mode=rolling2"]), "--set mode=rolling2: not one of the variable's values (sliding, rolling) (did you mean `rolling`?)"),
            (with(&["--set", "theta=1", "--rank", "1"]), "cannot be used with"),
            (with(&["--set", "theta=1", "--best"]), "cannot be used with"),
            (with(&["--rank", "1", "--best"]), "cannot be used with"),
            (with(&["--rank", "0"]), "--rank 0: ranks count from 1"),
            (with(&["--rank", "6"]), "--rank 6: the best list has 5 row(s)"),
            (with(&["--rank", "-1"]), "unexpected argument '-1'"),
        ];
        for (args, message) in cases {
            let args: Vec<&str> = args.iter().map(String::as_str).collect();
            fails(&args, message);
        }
        let mut args = vec![cmd, rolling, "--rank", "1"];
        if cmd == "draw" {
            args.extend(["-o", o]);
        }
        fails(&args, "--rank needs a [select] table");
        let mut args = vec![cmd, rolling, "--set", "theta=1"];
        if cmd == "draw" {
            args.extend(["-o", o]);
        }
        fails(
            &args,
            "the sweep variables are: none (the scenario has no [sweep])",
        );
    }
}

#[test]
fn text_prints_sweep_values_with_12_significant_digits_and_json_every_digit() {
    // Finger 1's first joint stiffness swept from 0.9 to 1.1 in 21 steps: value 7 is
    // 0.9 + (1.1 − 0.9)·7/20 = 0.9700000000000001 in binary floating point.
    let text = ROLLING
        .replacen("stiffness = [1, 1]", "stiffness = [\"k\", 1]", 1)
        .replacen(
            "[[finger]]",
            "[sweep]\nk = { from = 0.9, to = 1.1, steps = 21 }\n\n[[finger]]",
            1,
        );
    let dir = tempfile::tempdir().unwrap();
    let toml = write(dir.path(), "k.toml", &text);
    let toml = toml.to_str().unwrap();
    let v = json(&["analyze", toml, "--index", "7", "--format", "json"]);
    let k = v["point"]["k"].as_f64().unwrap();
    assert_eq!(
        format!("{k}"),
        "0.9700000000000001",
        "JSON keeps every digit"
    );
    let (out, _) = run(&["analyze", toml, "--index", "7"]);
    assert!(out.contains("grid point 7: k = 0.97\n"), "{out}");
    assert!(!out.contains("0.9700000000000001"), "{out}");
    // The sweep summary too; the CSV keeps every digit.
    let csv = dir.path().join("k.csv");
    let ranked = write(
        dir.path(),
        "r.toml",
        &format!("{text}\n[select]\ntop = 21\n"),
    );
    let (out, _) = run(&[
        "sweep",
        ranked.to_str().unwrap(),
        "--quiet",
        "-o",
        csv.to_str().unwrap(),
    ]);
    assert!(out.contains("k = 0.97  "), "{out}");
    assert!(!out.contains("0.9700000000000001"), "{out}");
    assert!(std::fs::read_to_string(&csv)
        .unwrap()
        .contains("\n7,0.9700000000000001,"));
}

/// `G`, `residual` and the equilibrium line of `analyze` at grid point 0 of `text`.
fn unbuilt(text: &str, status: &str) -> (Value, String) {
    let dir = tempfile::tempdir().unwrap();
    let toml = write(dir.path(), "u.toml", text);
    let toml = toml.to_str().unwrap();
    let v = json(&["analyze", toml, "--format", "json"]);
    assert_eq!(v["status"], status);
    assert!(
        v["G"].is_null() && v["residual"].is_null(),
        "{status}: {} {}",
        v["G"],
        v["residual"]
    );
    let (t, _) = run(&["analyze", toml]);
    assert!(t.contains("no equilibrium computed"), "{status}: {t}");
    assert!(!t.contains("NaN") && !t.contains("max|G|"), "{status}: {t}");
    // The table says the same: no residual where the JSON has none.
    let csv = dir.path().join("u.csv");
    run(&["sweep", toml, "--quiet", "-o", csv.to_str().unwrap()]);
    let (h, rows) = read_csv(&csv);
    assert_eq!(rows[0][col(&h, "status")], status);
    assert_eq!(
        rows[0][col(&h, "residual")],
        "",
        "{status}: the CSV's residual"
    );
    (v, t)
}

#[test]
fn where_no_grasp_is_built_g_and_residual_are_null_and_the_text_says_so() {
    // unreachable: finger 1's base far below its target (0.025, 0): 0.2 m away, the chain
    // reaches |0.03 − 0.03| = 0 to 0.06 m.
    let far = PLANNED.replacen(
        "base = [0.025, \"-0.03*sqrt(2)\", 0]",
        "base = [0.025, -0.2, 0]",
        1,
    );
    let (v, t) = unbuilt(&far, "unreachable");
    let reach = &v["fingers"][0]["reach"];
    assert!(
        (reach["distance"].as_f64().unwrap() - 0.2).abs() < 1e-15,
        "{reach}"
    );
    assert_eq!(reach["min"].as_f64(), Some(0.0));
    assert_eq!(reach["max"].as_f64(), Some(0.06));
    assert!(v["fingers"][1]["reach"].is_null(), "finger 2 reaches");
    assert!(
        t.contains("f1: unreachable: the target (fingertip-circle centre) is 2.000000e-1 m from the chain's first joint; the chain reaches 0.000000e0 m to 6.000000e-2 m"),
        "{t}"
    );
    // A first joint that slides: the distance is the target's from the slide's line (the
    // text said "from the chain's first joint", 0.0968 m away).
    let slide = r#"name = "pr_reach"
[object.shape]
type = "circle"
radius = 0.02
[forces]
assign = "min_norm"
grip = 1
[[finger]]
name = "pr"
links = [0.01, 0.02]
types = ["prismatic", "revolute"]
base = [-0.08, 0.0, 0.0]
tip_radius = 0.005
stiffness = [100, 1]
[finger.contact]
at = 0.15
mode = "rolling"
friction = 0.5
"#;
    let (v, t) = unbuilt(slide, "unreachable");
    let d = v["fingers"][0]["reach"]["distance"].as_f64().unwrap();
    // The target: the tip-circle centre 0.025 m out from the circle's centre at s = 0.15.
    let a = 0.3 * std::f64::consts::PI;
    assert!((d - 0.025 * a.sin()).abs() < 1e-15, "{d}");
    assert!(
        t.contains("m from the line of the chain's first joint, a slide; the chain reaches 0.000000e0 m to 2.000000e-2 m"),
        "{t}"
    );
    // singular: the target on joint 1's axis.
    let on_axis = PLANNED.replacen(
        "base = [0.025, \"-0.03*sqrt(2)\", 0]",
        "base = [0.025, 0, 0]",
        1,
    );
    let (v, _) = unbuilt(&on_axis, "singular");
    assert!(v["fingers"][0]["reach"].is_null());
    // singular: a straight sliding finger (its Jacobian, given joint values; G of its given
    // forces is no equilibrium of a built grasp either).
    let straight = ROLLING
        .replacen("angles = [\"pi/4\", \"pi/2\"]", "angles = [\"pi/4\", 0]", 1)
        .replacen("mode = \"rolling\"", "mode = \"sliding\"", 1);
    unbuilt(&straight, "singular");
    // corner: a contact at the corner of a square.
    let corner = &common::on_square("0.125", "");
    unbuilt(corner, "corner");
    // invalid_input: a swept tip radius that is negative at grid point 0.
    let invalid = ROLLING
        .replacen("tip_radius = 0.005", "tip_radius = \"r\"", 1)
        .replacen(
            "[[finger]]",
            "[sweep]\nr = { values = [-0.005, 0.005] }\n\n[[finger]]",
            1,
        );
    unbuilt(&invalid, "invalid_input");
    // infeasible without H: the fixture plate where no forces exist.
    let dir = tempfile::tempdir().unwrap();
    let toml = write(dir.path(), "f.toml", FIXTURE);
    let csv = dir.path().join("f.csv");
    run(&[
        "sweep",
        toml.to_str().unwrap(),
        "--quiet",
        "-o",
        csv.to_str().unwrap(),
    ]);
    let (h, rows) = read_csv(&csv);
    let row = rows
        .iter()
        .find(|r| r[col(&h, "status")] == "infeasible")
        .unwrap();
    let index = &row[col(&h, "index")];
    let v = json(&[
        "analyze",
        toml.to_str().unwrap(),
        "--index",
        index,
        "--format",
        "json",
    ]);
    assert_eq!(v["status"], "infeasible");
    assert!(v["H"].is_null() && v["G"].is_null() && v["residual"].is_null());
    let (t, _) = run(&["analyze", toml.to_str().unwrap(), "--index", index]);
    assert!(
        t.contains("no equilibrium computed (no grasp is built at status infeasible)"),
        "{t}"
    );
    // A built point keeps its G and residual, and no reach.
    let v = json(&[
        "analyze",
        toml.to_str().unwrap(),
        "--index",
        &row_ok(&h, &rows),
        "--format",
        "json",
    ]);
    assert_eq!(v["status"], "ok");
    assert_eq!(v["G"].as_array().map(Vec::len), Some(3));
    assert!(v["residual"].as_f64().is_some());
    assert!(v["fingers"]
        .as_array()
        .unwrap()
        .iter()
        .all(|f| f["reach"].is_null()));
}

fn row_ok(h: &[String], rows: &[Vec<String>]) -> String {
    let r = rows.iter().find(|r| r[col(h, "status")] == "ok").unwrap();
    r[col(h, "index")].clone()
}

#[test]
fn natural_modes_are_named_by_their_kinetic_energy() {
    let dir = tempfile::tempdir().unwrap();
    let toml = write(dir.path(), "n.toml", NATURAL);
    let toml = toml.to_str().unwrap();
    let v = json(&["analyze", toml, "--format", "json"]);
    let names: Vec<&str> = v["modal"]["names"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| n.as_str().unwrap())
        .collect();
    assert_eq!(names.len(), 3);
    for n in &names {
        assert!(
            n.starts_with("mainly rotation") || n.starts_with("mainly translation"),
            "{n}"
        );
    }
    let (text, _) = run(&["analyze", toml]);
    for n in &names {
        assert!(text.contains(n), "{text}");
    }
}

#[test]
fn the_natural_freq_summary_says_what_it_ranks_by() {
    let dir = tempfile::tempdir().unwrap();
    let toml = write(dir.path(), "n.toml", NATURAL);
    let csv = dir.path().join("n.csv");
    let (out, _) = run(&[
        "sweep",
        toml.to_str().unwrap(),
        "--quiet",
        "--no-csv",
        "-o",
        csv.to_str().unwrap(),
    ]);
    assert!(!out.contains("D = diag"), "{out}");
    assert!(
        out.contains("(the smallest μ of H v = μ M v, in 1/s²; independent of units and frame)"),
        "{out}"
    );
    // The weighted objective still shows its D.
    let toml = write(dir.path(), "j.toml", JOINT_ANGLE);
    let (out, _) = run(&[
        "sweep",
        toml.to_str().unwrap(),
        "--quiet",
        "--no-csv",
        "-o",
        csv.to_str().unwrap(),
    ]);
    assert!(out.contains("D = diag["), "{out}");
}

/// A grasp that is built but whose forces were never assigned (a `collision` point of the
/// shipped fixture, where no forces exist either) has no G: null in JSON, and the text says
/// why rather than printing the zero wrench of unassigned forces.
#[test]
fn a_built_grasp_without_assigned_forces_has_no_g() {
    let toml = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenarios/plan_fixture_plate.toml"
    );
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("p.csv");
    run(&["sweep", toml, "--quiet", "-o", csv.to_str().unwrap()]);
    let (h, rows) = read_csv(&csv);
    let unassigned: Vec<&Vec<String>> = rows
        .iter()
        .filter(|r| r[col(&h, "status")] == "collision" && r[col(&h, "residual")].is_empty())
        .collect();
    assert!(
        !unassigned.is_empty(),
        "the fixture has collision points without forces"
    );
    for row in unassigned.iter().take(3) {
        let index = &row[col(&h, "index")];
        let v = json(&["analyze", toml, "--index", index, "--format", "json"]);
        assert_eq!(v["status"], "collision");
        assert!(
            v["G"].is_null() && v["residual"].is_null(),
            "{index}: {}",
            v["G"]
        );
        let (t, _) = run(&["analyze", toml, "--index", index]);
        assert!(
            t.contains("no equilibrium computed (no forces were assigned at status collision)"),
            "{t}"
        );
        assert!(!t.contains("NaN") && !t.contains("max|G|"), "{t}");
    }
}

/// The border note names each variable once, with the ends its optima sit at: the bracket's
/// best points lie at both ends of u1's range.
#[test]
fn the_border_note_names_each_variable_once() {
    let toml = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenarios/fixture_bracket.toml"
    );
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("b.csv");
    let (out, _) = run(&["sweep", toml, "--quiet", "-o", csv.to_str().unwrap()]);
    let note = out
        .lines()
        .find(|l| l.starts_with("note:") && l.contains("on the border"))
        .unwrap_or_else(|| panic!("{out}"));
    let names = note.split('(').nth(1).unwrap().split(')').next().unwrap();
    assert!(names.contains("u1 = 0.05 or 0.45"), "{note}");
    for var in ["u1", "u2", "u3"] {
        assert!(names.matches(&format!("{var} = ")).count() <= 1, "{note}");
    }
}

/// An ellipse on two locators placed by `at` (9 × 9 grid) and a sliding one opposite:
/// refinement brings some of the best distinct grid points within `distinct` of better ones.
const REFILL: &str = r#"name = "refill"
[object]
mass = 0.01
[object.shape]
type = "ellipse"
semi_axes = [0.03, 0.02]
[sweep]
s1 = { from = 0.55, to = 0.95, steps = 9 }
s2 = { from = 0.05, to = 0.45, steps = 9 }
[select]
top = 4
distinct = 1.5
refine = true
[forces]
assign = "min_norm"
grip = 0.5
[[finger]]
name = "A"
locator = true
tip_radius = 0.003
stiffness = { prismatic = [1e5, 1e5] }
[finger.contact]
at = "s1"
mode = "rolling"
friction = 0.5
[[finger]]
name = "B"
locator = true
tip_radius = 0.003
stiffness = { prismatic = [1e5, 1e5] }
[finger.contact]
at = "s2"
mode = "rolling"
friction = 0.5
[[finger]]
name = "C"
locator = true
tip_radius = 0.003
stiffness = { prismatic = [1e4, 1e4] }
[finger.contact]
at = 0.5
mode = "sliding"
"#;

#[test]
fn a_refined_distinct_list_is_refilled_to_top_from_the_next_starts() {
    // The greedy grid list is 0, 80, 18, 78; 18 and 78 refine to within 1.5 steps of 0 and
    // 80, so the list takes the next distinct grid points instead of stopping at two rows.
    let dir = tempfile::tempdir().unwrap();
    let toml = write(dir.path(), "refill.toml", REFILL);
    let csv = dir.path().join("refill.csv");
    run(&[
        "sweep",
        toml.to_str().unwrap(),
        "--quiet",
        "-o",
        csv.to_str().unwrap(),
    ]);
    let (h, rows) = read_csv(&dir.path().join("refill.best.csv"));
    assert_eq!(rows.len(), 4, "{rows:?}");
    let (s1, s2, w, refined) = (
        col(&h, "s1"),
        col(&h, "s2"),
        col(&h, "weighted_lambda_min"),
        col(&h, "refined"),
    );
    let value = |r: &Vec<String>, c: usize| r[c].parse::<f64>().unwrap();
    for (k, r) in rows.iter().enumerate() {
        for better in &rows[..k] {
            let steps = ((value(r, s1) - value(better, s1)).abs() / 0.05)
                .max((value(r, s2) - value(better, s2)).abs() / 0.05);
            assert!(
                steps > 1.5,
                "rows {better:?} and {r:?} are {steps} steps apart"
            );
            assert!(value(better, w) >= value(r, w));
        }
    }
    assert!(rows.iter().any(|r| r[refined] == "true"), "{rows:?}");
    // `--rank 4` reads the same list.
    let v = json(&[
        "analyze",
        toml.to_str().unwrap(),
        "--rank",
        "4",
        "--format",
        "json",
    ]);
    assert_eq!(v["weighted_lambda_min"].as_f64(), Some(value(&rows[3], w)));
}

/// Sweep values are listed in the order the `[sweep]` declares them (the grid's and the CSV
/// columns' order), not by name: in `analyze` text and JSON `point`, and in the sweep summary.
#[test]
fn sweep_values_are_listed_in_declaration_order() {
    let dir = tempfile::tempdir().unwrap();
    let text = JOINT_ANGLE.replacen(
        "mode = { values = [\"sliding\", \"rolling\"] }\ntheta = { from = \"pi/12\", to = \"5*pi/12\", steps = 361 }\n",
        "theta = { from = \"pi/12\", to = \"5*pi/12\", steps = 361 }\nmode = { values = [\"sliding\", \"rolling\"] }\n",
        1,
    );
    assert_ne!(text, JOINT_ANGLE);
    let toml = write(dir.path(), "t.toml", &text);
    let toml = toml.to_str().unwrap();
    let v = json(&["analyze", toml, "--index", "1", "--format", "json"]);
    let keys: Vec<&str> = v["point"]
        .as_object()
        .unwrap()
        .keys()
        .map(String::as_str)
        .collect();
    assert_eq!(keys, ["theta", "mode"]);
    assert_eq!(v["point"]["mode"], "rolling");
    let (out, _) = run(&["analyze", toml, "--index", "1"]);
    assert!(
        out.contains("grid point 1: theta = 0.261799387799, mode = \"rolling\""),
        "{out}"
    );
    let csv = dir.path().join("t.csv");
    let (summary, _) = run(&["sweep", toml, "-o", csv.to_str().unwrap()]);
    let first = summary
        .lines()
        .find(|l| l.trim_start().starts_with("1. index"))
        .unwrap();
    let (t, m) = (
        first.find("theta = ").unwrap(),
        first.find("mode = ").unwrap(),
    );
    assert!(t < m, "{first}");
    let header = std::fs::read_to_string(&csv).unwrap();
    assert!(header.starts_with("index,theta,mode,"), "{header:.40}");
}
