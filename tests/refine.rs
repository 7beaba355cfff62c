//! `[select] refine = true` on the joint-angle study of Sec. 9.5
//! (`scenarios/paper_fig22_23_joint_angle.toml`): the refined optimum of θ for each contact
//! mode against a dense 1-D search computed here through the library's evaluator, the box of
//! one grid step, the `refined` column, the merging of coinciding points, determinism across
//! thread counts, and a `refine` that is not a bool.

mod common;

use assert_cmd::Command;
use graspopt::model::status::Status;
use graspopt::run::point::PointEvaluator;
use graspopt::scenario::Scenario;
use std::f64::consts::PI;

const LO: f64 = PI / 12.0;
const HI: f64 = 5.0 * PI / 12.0;
const STEPS: u64 = 361;

/// The joint-angle study with `refine = true` and the whole grid (722 points) in the best list.
fn refined_text() -> String {
    let text = common::read("scenarios/paper_fig22_23_joint_angle.toml");
    common::edit(&text, "top = 5\n", "top = 722\nrefine = true\n")
}

/// One row of a best list.
struct Row {
    rank: usize,
    index: u64,
    mode: String,
    theta: f64,
    score: f64,
    refined: bool,
}

/// Sweeps `text` (written to a temp file) with `extra` arguments and returns the best list's
/// bytes.
fn sweep_best(text: &str, extra: &[&str]) -> Vec<u8> {
    let dir = tempfile::tempdir().unwrap();
    let toml = dir.path().join("s.toml");
    std::fs::write(&toml, text).unwrap();
    let out = dir.path().join("s.csv");
    Command::cargo_bin("graspopt")
        .unwrap()
        .args(["sweep", toml.to_str().unwrap(), "--quiet", "-o"])
        .arg(&out)
        .args(extra)
        .assert()
        .success();
    std::fs::read(dir.path().join("s.best.csv")).unwrap()
}

fn parse(bytes: &[u8]) -> Vec<Row> {
    let mut r = csv::Reader::from_reader(bytes);
    let h = r.headers().unwrap().clone();
    let col = |n: &str| {
        h.iter()
            .position(|c| c == n)
            .unwrap_or_else(|| panic!("{n}"))
    };
    let (rank, index, mode, theta, score, refined) = (
        col("rank"),
        col("index"),
        col("mode"),
        col("theta"),
        col("weighted_lambda_min"),
        col("refined"),
    );
    assert_eq!(
        (refined, &h[h.len() - 1]),
        (h.len() - 2, "on_border"),
        "`refined` is followed by the best list's last column `on_border`"
    );
    r.records()
        .map(|rec| {
            let rec = rec.unwrap();
            Row {
                rank: rec[rank].parse().unwrap(),
                index: rec[index].parse().unwrap(),
                mode: rec[mode].to_owned(),
                theta: rec[theta].parse().unwrap(),
                score: rec[score].parse().unwrap(),
                refined: match &rec[refined] {
                    "true" => true,
                    "false" => false,
                    other => panic!("refined = {other}"),
                },
            }
        })
        .collect()
}

/// The objective (weighted λ_min of an `ok` point, else −∞) at `mode` (index into the mode
/// list: 0 sliding, 1 rolling) and `theta`.
fn objective(ev: &mut PointEvaluator<'_>, mode: f64, theta: f64) -> f64 {
    let a = ev.evaluate_values(&[mode, theta]);
    match (a.status, a.weighted_lambda_min) {
        (Status::Ok, Some(v)) if v.is_finite() => v,
        _ => f64::NEG_INFINITY,
    }
}

/// Dense 1-D search for the maximum of the objective on [a, b]: `n` + 1 equally spaced points,
/// then golden-section search between the neighbours of the best one.
fn dense_max(ev: &mut PointEvaluator<'_>, mode: f64, a: f64, b: f64, n: usize) -> (f64, f64) {
    let at = |k: usize| {
        if k == n {
            b
        } else {
            a + (b - a) * k as f64 / n as f64
        }
    };
    let mut best = (a, f64::NEG_INFINITY, 0);
    for k in 0..=n {
        let t = at(k);
        let f = objective(ev, mode, t);
        if f > best.1 {
            best = (t, f, k);
        }
    }
    let (mut lo, mut hi) = (at(best.2.saturating_sub(1)), at((best.2 + 1).min(n)));
    let g = (5f64.sqrt() - 1.0) / 2.0;
    let (mut x1, mut x2) = (hi - g * (hi - lo), lo + g * (hi - lo));
    let (mut f1, mut f2) = (objective(ev, mode, x1), objective(ev, mode, x2));
    for _ in 0..200 {
        if f1 >= f2 {
            hi = x2;
            (x2, f2) = (x1, f1);
            x1 = hi - g * (hi - lo);
            f1 = objective(ev, mode, x1);
        } else {
            lo = x1;
            (x1, f1) = (x2, f2);
            x2 = lo + g * (hi - lo);
            f2 = objective(ev, mode, x2);
        }
    }
    for (t, f) in [(x1, f1), (x2, f2)] {
        if f > best.1 {
            best = (t, f, best.2);
        }
    }
    (best.0, best.1)
}

fn grid_theta(index: u64) -> f64 {
    let i = index % STEPS;
    if i + 1 == STEPS {
        HI
    } else {
        LO + (HI - LO) * i as f64 / (STEPS - 1) as f64
    }
}

fn mode_of(index: u64) -> f64 {
    (index / STEPS) as f64
}

/// The box of one grid step around the start, inside the range.
fn step_box(index: u64) -> (f64, f64) {
    let h = (HI - LO) / (STEPS - 1) as f64;
    let t0 = grid_theta(index);
    ((t0 - h).max(LO), (t0 + h).min(HI))
}

#[test]
fn the_refined_optimum_of_each_mode_matches_a_dense_search() {
    let text = refined_text();
    let rows = parse(&sweep_best(&text, &[]));
    let s: Scenario = common::scenario(&text);
    let mut ev = PointEvaluator::new(&s);
    for (mode, name) in [(0.0, "sliding"), (1.0, "rolling")] {
        let best = rows
            .iter()
            .filter(|r| r.mode == name)
            .max_by(|a, b| a.score.total_cmp(&b.score).then(b.index.cmp(&a.index)))
            .unwrap();
        let (theta, f) = dense_max(&mut ev, mode, LO, HI, 20_000);
        assert!(
            (best.theta - theta).abs() <= 1e-6,
            "{name}: refined θ = {} against the dense search's {theta}",
            best.theta
        );
        assert!(
            common::rel(best.score, f) <= 1e-9,
            "{name}: refined objective {} against the dense search's {f}",
            best.score
        );
    }
}

#[test]
fn every_refined_point_is_the_maximum_of_its_box_and_reports_it() {
    let text = refined_text();
    let rows = parse(&sweep_best(&text, &[]));
    let s: Scenario = common::scenario(&text);
    let mut ev = PointEvaluator::new(&s);
    let mut moved = 0;
    for (k, r) in rows.iter().enumerate() {
        assert_eq!(r.rank, k + 1);
        let (a, b) = step_box(r.index);
        assert!(
            r.theta >= a - 1e-15 && r.theta <= b + 1e-15,
            "start {}: θ = {} outside [{a}, {b}]",
            r.index,
            r.theta
        );
        assert!(
            (LO..=HI).contains(&r.theta),
            "θ = {} outside the range",
            r.theta
        );
        assert_eq!(
            mode_of(r.index),
            if r.mode == "sliding" { 0.0 } else { 1.0 }
        );
        // The row is the evaluation at the refined θ, and `refined` says whether θ moved.
        assert_eq!(objective(&mut ev, mode_of(r.index), r.theta), r.score);
        assert_eq!(
            r.refined,
            r.theta != grid_theta(r.index),
            "start {}",
            r.index
        );
        moved += usize::from(r.refined);
        // Never worse than the start, and the best of its box.
        assert!(r.score >= objective(&mut ev, mode_of(r.index), grid_theta(r.index)));
        let (theta, f) = dense_max(&mut ev, mode_of(r.index), a, b, 100);
        assert!(
            (r.theta - theta).abs() <= 1e-6 && common::rel(r.score, f) <= 1e-9,
            "start {}: refined ({}, {}) against the box's dense search ({theta}, {f})",
            r.index,
            r.theta,
            r.score
        );
    }
    assert!(
        moved > 0 && moved < rows.len(),
        "{moved} of {} moved",
        rows.len()
    );
    // Ranked again by the refined objective, ties by start index.
    for w in rows.windows(2) {
        assert!(w[0].score > w[1].score || (w[0].score == w[1].score && w[0].index < w[1].index));
    }
}

#[test]
fn coinciding_refined_points_count_as_one_keeping_the_better_start() {
    let text = refined_text();
    let rows = parse(&sweep_best(&text, &[]));
    for (i, a) in rows.iter().enumerate() {
        for b in &rows[i + 1..] {
            // One optimum is one row: within 1e-6 of the grid step is the same point.
            let step = (HI - LO) / (STEPS - 1) as f64;
            assert!(
                a.mode != b.mode || (a.theta - b.theta).abs() > 1e-6 * step,
                "starts {} and {} both kept at θ = {}",
                a.index,
                b.index,
                a.theta
            );
        }
    }
    // Every start was refined (top = the whole grid); a missing start's refined point is one
    // that a better-ranked start (by its grid objective) reached.
    let s: Scenario = common::scenario(&text);
    let mut ev = PointEvaluator::new(&s);
    let kept: std::collections::HashSet<u64> = rows.iter().map(|r| r.index).collect();
    let missing: Vec<u64> = (0..2 * STEPS).filter(|i| !kept.contains(i)).collect();
    assert!(!missing.is_empty(), "some starts reach the same optimum");
    for &i in &missing {
        let (a, b) = step_box(i);
        let (theta, _) = dense_max(&mut ev, mode_of(i), a, b, 100);
        let start = objective(&mut ev, mode_of(i), grid_theta(i));
        let twin = rows
            .iter()
            .find(|r| mode_of(r.index) == mode_of(i) && (r.theta - theta).abs() <= 1e-6)
            .unwrap_or_else(|| {
                panic!("start {i} is missing but its optimum θ = {theta} is not listed")
            });
        let twin_start = objective(&mut ev, mode_of(twin.index), grid_theta(twin.index));
        assert!(
            twin_start > start || (twin_start == start && twin.index < i),
            "start {i} was dropped in favour of the worse-ranked start {}",
            twin.index
        );
    }
}

#[test]
fn the_refined_list_is_the_same_for_one_and_two_threads() {
    let text = common::edit(&refined_text(), "top = 722\n", "top = 40\n");
    let one = sweep_best(&text, &["--threads", "1"]);
    let two = sweep_best(&text, &["--threads", "2"]);
    assert!(one == two, "the best lists differ between 1 and 2 threads");
    assert!(parse(&one).len() > 1);
}

#[test]
fn refine_off_writes_no_refined_column() {
    let text = common::read("scenarios/paper_fig22_23_joint_angle.toml");
    let off = common::edit(&text, "top = 5\n", "top = 5\nrefine = false\n");
    let bytes = sweep_best(&off, &[]);
    let header = String::from_utf8(bytes.split(|&b| b == b'\n').next().unwrap().to_vec()).unwrap();
    assert!(!header.contains("refined"), "{header}");
    assert!(
        bytes == sweep_best(&text, &[]),
        "refine = false is the default"
    );
}

#[test]
fn refine_that_is_not_a_bool_is_exit_2_naming_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let text = common::edit(&refined_text(), "refine = true\n", "refine = \"yes\"\n");
    let toml = dir.path().join("bad.toml");
    std::fs::write(&toml, text).unwrap();
    for cmd in ["check", "sweep"] {
        let out = Command::cargo_bin("graspopt")
            .unwrap()
            .current_dir(dir.path())
            .args([cmd, "bad.toml"])
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{cmd}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains("bad.toml") && err.contains("refine"),
            "{cmd}: {err}"
        );
    }
}

#[test]
fn two_numeric_variables_are_refined_together_to_the_best_of_their_box() {
    // The joint-angle study with the grasping force swept too, on a coarse grid.
    let text = common::read("scenarios/paper_fig22_23_joint_angle.toml");
    let text = common::edit(&text, "top = 5\n", "top = 8\nrefine = true\n");
    let text = common::edit(
        &text,
        "steps = 361 }\n",
        "steps = 13 }\nfx = { from = 2, to = 4, steps = 5 }\n",
    );
    let text = common::edit(&text, "force = [3, 0]", "force = [\"fx\", 0]");
    let text = common::edit(&text, "force = [-3, 0]", "force = [\"-fx\", 0]");
    let s: Scenario = common::scenario(&text);
    let bytes = sweep_best(&text, &[]);
    let mut r = csv::Reader::from_reader(&bytes[..]);
    let h = r.headers().unwrap().clone();
    let col = |n: &str| h.iter().position(|c| c == n).unwrap();
    let (index, theta, fx, score) = (
        col("index"),
        col("theta"),
        col("fx"),
        col("weighted_lambda_min"),
    );
    let mut ev = PointEvaluator::new(&s);
    let mut vars = vec![0.0; 3];
    let (th_step, fx_step) = ((HI - LO) / 12.0, 0.5);
    let mut rows = 0;
    for rec in r.records() {
        let rec = rec.unwrap();
        let i: u64 = rec[index].parse().unwrap();
        let (t, f, v): (f64, f64, f64) = (
            rec[theta].parse().unwrap(),
            rec[fx].parse().unwrap(),
            rec[score].parse().unwrap(),
        );
        s.grid.point(i, &mut vars);
        let (ta, tb) = ((vars[1] - th_step).max(LO), (vars[1] + th_step).min(HI));
        let (fa, fb) = ((vars[2] - fx_step).max(2.0), (vars[2] + fx_step).min(4.0));
        assert!(t >= ta - 1e-15 && t <= tb + 1e-15 && f >= fa - 1e-15 && f <= fb + 1e-15);
        let at = ev
            .evaluate_values(&[vars[0], t, f])
            .weighted_lambda_min
            .unwrap();
        assert_eq!(at, v, "the row is the evaluation at the refined values");
        // No point of a dense 2-D grid over the box is better.
        let n = 40;
        for a in 0..=n {
            for b in 0..=n {
                let tt = ta + (tb - ta) * a as f64 / n as f64;
                let ff = fa + (fb - fa) * b as f64 / n as f64;
                let an = ev.evaluate_values(&[vars[0], tt, ff]);
                if an.status == Status::Ok {
                    let w = an.weighted_lambda_min.unwrap();
                    assert!(
                        w <= v + 1e-9 * v.abs(),
                        "start {i}: ({tt}, {ff}) gives {w} > refined {v} at ({t}, {f})"
                    );
                }
            }
        }
        rows += 1;
    }
    assert!(rows > 1);
}

/// A rectangle held by two fingers and a thumb placed by `at`, `min_max` forces, refined: some
/// starts on either side of a shard boundary refine to one point.
const SHARDED_REFINE: &str = r#"name = "sharded_refine"
[object]
density = 50
[object.shape]
type = "rectangle"
size = [0.04, 0.03]
[sweep]
s1 = { values = [-0.05, 0, 0.05, "3/28", 0.15] }
s2 = { from = 0.4, to = 0.6, steps = 9 }
s3 = { from = 0.7, to = 0.8, steps = 6 }
[forces]
assign = "min_max"
grip = 0.5
limit = 20
[select]
objective = "lambda_min"
top = 6
refine = true
[[finger]]
name = "r"
links = [0.03, 0.03]
angles = ["pi/4", "pi/2"]
tip_radius = 0.005
stiffness = [1, 1]
[finger.contact]
at = "s1"
mode = "rolling"
friction = 0.3
[[finger]]
name = "l"
links = [0.03, 0.03]
angles = ["3*pi/4", "-pi/2"]
tip_radius = 0.005
stiffness = [1, 1]
[finger.contact]
at = "s2"
mode = "rolling"
friction = 0.3
[[finger]]
name = "thumb"
links = [0.025, 0.025]
base = [0.0, -0.06, "pi/2"]
branch = "low"
tip_radius = 0.004
stiffness = [2, 2]
[finger.contact]
at = "s3"
mode = "rolling"
friction = 0.3
"#;

#[test]
fn merged_refined_lists_show_each_refined_point_once() {
    let dir = tempfile::tempdir().unwrap();
    let toml = dir.path().join("s.toml");
    std::fs::write(&toml, SHARDED_REFINE).unwrap();
    let graspopt = || Command::cargo_bin("graspopt").unwrap();
    let mut parts = Vec::new();
    for k in [2, 3] {
        let part = dir.path().join(format!("part{k}.csv"));
        graspopt()
            .args(["sweep", toml.to_str().unwrap(), "--quiet", "--shard"])
            .arg(format!("{k}/7"))
            .arg("-o")
            .arg(&part)
            .assert()
            .success();
        parts.push(dir.path().join(format!("part{k}.best.csv")));
    }
    let merged = dir.path().join("merged.best.csv");
    graspopt()
        .args(["merge-best", "--scenario", toml.to_str().unwrap(), "-o"])
        .arg(&merged)
        .args(&parts)
        .assert()
        .success();
    let mut r = csv::Reader::from_path(&merged).unwrap();
    let h = r.headers().unwrap().clone();
    let col = |n: &str| h.iter().position(|c| c == n).unwrap();
    let (s1, s2, s3) = (col("s1"), col("s2"), col("s3"));
    let rows: Vec<[f64; 3]> = r
        .records()
        .map(|rec| {
            let rec = rec.unwrap();
            [s1, s2, s3].map(|c| rec[c].parse().unwrap())
        })
        .collect();
    assert_eq!(rows.len(), 6);
    // 1e-6 of each variable's step (for s1's list, of its smallest gap 3/28 − 0.05).
    let tolerance = [1e-6 * (3.0 / 28.0 - 0.05), 1e-6 * 0.025, 1e-6 * 0.02];
    for (i, a) in rows.iter().enumerate() {
        for b in &rows[i + 1..] {
            assert!(
                (0..3).any(|k| (a[k] - b[k]).abs() > tolerance[k]),
                "one refined point listed twice: {a:?}"
            );
        }
    }
}

/// Two rolling contacts on an ellipse, at the fractions `s1` and `s2` of its perimeter near its
/// two ends, forces by `min_norm`: λ_min has a ridge along the symmetric placements
/// (s2 − 0.5 = −s1, a kink across it where the assigned forces change branch) and rises along
/// it to its maximum near (−5.2e-4, 0.50052), inside the boxes of the grid points (0, 0.5) and
/// (0, 0.525). Coordinate line searches stop wherever they first meet the ridge.
const RIDGE: &str = r#"
name = "ridge"
[object]
density = 10
[object.shape]
type = "ellipse"
semi_axes = [0.025, 0.018]

[sweep]
s1 = { from = -0.05, to = 0.05, steps = 5 }
s2 = { from = 0.45, to = 0.55, steps = 5 }

[select]
top = 4
refine = true

[forces]
assign = "min_norm"
grip = 1

[[finger]]
name = "r"
links = [0.03, 0.03]
angles = ["pi/4", "pi/2"]
tip_radius = 0.005
stiffness = [1, 1]
[finger.contact]
at = "s1"
mode = "rolling"
friction = 0.5

[[finger]]
name = "l"
links = [0.03, 0.03]
angles = ["3*pi/4", "-pi/2"]
tip_radius = 0.005
stiffness = [1, 1]
[finger.contact]
at = "s2"
mode = "rolling"
friction = 0.5
"#;

#[test]
fn refinement_climbs_a_ridge_oblique_to_the_variables_to_its_maximum() {
    let rows = parse_vars(&sweep_best(RIDGE, &[]), &["s1", "s2"]);
    let scenario: Scenario = common::scenario(RIDGE);
    let mut ev = PointEvaluator::new(&scenario);
    let mut score = |x: &[f64]| {
        let a = ev.evaluate_values(x);
        assert_eq!(a.status, Status::Ok, "{x:?}");
        a.weighted_lambda_min.unwrap()
    };
    let (best, f) = (rows[0].0, rows[0].1);
    assert!((score(&best) - f).abs() <= 1e-15 * f, "{best:?}: {f}");
    // A local maximum: no straight line from it rises, in 16 directions (the ridge's tangent,
    // 3π/4, among them) and at steps from 1e-6 to 1e-3 of the grid step (0.025), by more than
    // 1e-9 of the objective. The coordinate search's point (−1.0e-4, 0.5001) rises by 6e-6.
    for k in 0..16 {
        let t = k as f64 * PI / 8.0;
        for h in [2.5e-8, 2.5e-7, 2.5e-6, 2.5e-5] {
            let x = [best[0] + h * t.cos(), best[1] + h * t.sin()];
            let g = score(&x);
            assert!(
                g <= f * (1.0 + 1e-9),
                "at {x:?} (direction {k}π/8, step {h}) the objective is {g}, above the refined {f} at {best:?}"
            );
        }
    }
    // Both grid points whose boxes hold the maximum reach it and count as one: index 12
    // (0, 0.5) is listed, 13 (0, 0.525) is not.
    let indices: Vec<u64> = rows.iter().map(|r| r.2).collect();
    assert_eq!(indices[0], 12, "{indices:?}");
    assert!(!indices.contains(&13), "{indices:?}");
}

/// The best list's rows as (values of `vars`, weighted λ_min, index).
fn parse_vars(bytes: &[u8], vars: &[&str]) -> Vec<([f64; 2], f64, u64)> {
    let mut r = csv::Reader::from_reader(bytes);
    let h = r.headers().unwrap().clone();
    let col = |n: &str| h.iter().position(|c| c == n).unwrap();
    let (a, b, w, i) = (
        col(vars[0]),
        col(vars[1]),
        col("weighted_lambda_min"),
        col("index"),
    );
    r.records()
        .map(|rec| {
            let rec = rec.unwrap();
            (
                [rec[a].parse().unwrap(), rec[b].parse().unwrap()],
                rec[w].parse().unwrap(),
                rec[i].parse().unwrap(),
            )
        })
        .collect()
}
