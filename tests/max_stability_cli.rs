//! `[forces] assign = "max_stability"` end to end, from graspopt's own reported forces: the
//! objective recomputed at the forces `analyze` reports equals a dense search over the
//! internal-force space (2 and 3 rolling fingers, weighted and modal objectives), the gap is
//! within the contract, the forces pass the checks of the other methods, sliding grasps are
//! never worse than the LP methods, the CSV is the same for 1 and 2 threads, the shipped
//! sweeps reproduce their committed results, and bad input is a scenario error.

mod common;

use assert_cmd::Command;
use common::force_space::ForcePoint;
use graspopt::analysis::{analyze_into, Analysis};
use graspopt::math::geometry::{Mat3, Vec2, Vec3};
use graspopt::scenario::Scenario;
use nalgebra::{DMatrix, DVector};
use serde_json::Value;
use std::path::{Path, PathBuf};

fn bin() -> Command {
    Command::cargo_bin("graspopt").unwrap()
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn analyze_json(path: &Path, index: u64) -> Value {
    let index = index.to_string();
    common::run_json(&[
        "analyze",
        path.to_str().unwrap(),
        "--format",
        "json",
        "--index",
        &index,
    ])
}

fn analyze_text(path: &Path) -> String {
    common::run_text(&["analyze", path.to_str().unwrap()])
}

/// The CSV of `graspopt sweep` with `threads` threads.
fn sweep_csv(path: &Path, threads: usize) -> Vec<u8> {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.csv");
    bin()
        .args(["sweep", path.to_str().unwrap(), "--quiet", "-o"])
        .arg(&out)
        .args(["--threads", &threads.to_string()])
        .assert()
        .success();
    std::fs::read(out).unwrap()
}

fn rows(csv_bytes: &[u8]) -> Vec<std::collections::HashMap<String, String>> {
    let mut r = csv::Reader::from_reader(csv_bytes);
    let header: Vec<String> = r.headers().unwrap().iter().map(str::to_owned).collect();
    r.records()
        .map(|rec| {
            header
                .iter()
                .cloned()
                .zip(rec.unwrap().iter().map(str::to_owned))
                .collect()
        })
        .collect()
}

fn shipped(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("scenarios/{name}.toml"))
}

/// The objective's weighting, computed here independently of the library.
#[derive(Clone, Copy)]
enum Objective {
    /// `λ_min(D H D)`.
    Scale(Vec3),
    /// `λ_min(L⁻¹ H L⁻ᵀ)` with `M = L Lᵀ` about Σo's origin: mass, com (Σo), inertia.
    Modal(f64, Vec2, f64),
}

impl Objective {
    fn value(&self, h: &Mat3) -> f64 {
        let m = self.weighted(h);
        let sym = DMatrix::from_fn(3, 3, |i, j| 0.5 * (m[(i, j)] + m[(j, i)]));
        sym.symmetric_eigen().eigenvalues.min()
    }

    /// The matrix whose smallest eigenvalue is the objective.
    fn weighted(&self, h: &Mat3) -> Mat3 {
        match *self {
            Objective::Scale(s) => {
                let d = Mat3::from_diagonal(&s);
                d * h * d
            }
            Objective::Modal(m, c, i) => {
                let mm = Mat3::new(
                    m,
                    0.0,
                    -m * c.y,
                    0.0,
                    m,
                    m * c.x,
                    -m * c.y,
                    m * c.x,
                    i + m * c.norm_squared(),
                );
                let l = mm.cholesky().unwrap().l();
                let li = l.try_inverse().unwrap();
                li * h * li.transpose()
            }
        }
    }
}

/// The scenario at `path`.
fn load(path: &Path) -> Scenario {
    Scenario::from_toml(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// Equilibrium to 1e-12 of the limit, bounds and cones exactly, γ = 0 where sliding.
fn admissible(p: &ForcePoint, f: &[f64]) -> bool {
    let (a, b) = p.equalities(false);
    let r = &a * DVector::from_column_slice(f) - b;
    r.amax() <= 1e-12 * p.limit
        && p.inside(f)
        && (0..p.normals.len()).all(|i| p.friction[i].is_some() || f[2 * i + 1] == 0.0)
}

/// The feasibility checks of the other methods on reported variables `f`, in SI units.
fn assert_feasible(p: &ForcePoint, name: &str, f: &[f64]) {
    let forces = p.forces(f);
    let total: f64 = forces.iter().map(|v| v.norm()).sum::<f64>() + p.grasp.object.weight().norm();
    let (a, b) = p.equalities(false);
    let residual = (&a * DVector::from_column_slice(f) - b).amax();
    assert!(
        residual <= 1e-9 * total.max(1.0),
        "{name}: residual {residual}"
    );
    for (i, (mu, v)) in p.friction.iter().zip(&forces).enumerate() {
        let (l, g) = (f[2 * i], f[2 * i + 1]);
        let tol = 1e-9 * p.limit;
        assert!(
            l >= p.grip - tol && l <= p.limit + tol,
            "{name}: λ_{i} = {l}"
        );
        match mu {
            Some(mu) => assert!(g.abs() <= mu * l + 1e-9 * v.norm(), "{name}: cone {i}"),
            None => assert!(g.abs() <= 1e-9 * v.norm(), "{name}: sliding {i} not normal"),
        }
    }
}

/// The variables of reported finger forces (JSON `fingers[].force`).
fn reported_variables(p: &ForcePoint, report: &Value) -> Vec<f64> {
    let forces: Vec<Vec2> = report["fingers"]
        .as_array()
        .unwrap()
        .iter()
        .map(|finger| {
            Vec2::new(
                finger["force"][0].as_f64().unwrap(),
                finger["force"][1].as_f64().unwrap(),
            )
        })
        .collect();
    p.variables(&forces)
}

/// The maximum of `objective` over the admissible forces by a zooming grid over the
/// internal forces (null space of the equalities, from nalgebra's SVD).
fn dense_search(p: &ForcePoint, objective: impl Fn(&[f64]) -> f64) -> f64 {
    let (a, b) = p.equalities(false);
    let n = a.ncols();
    let svd = a.clone().svd(true, true);
    let x0 = svd.solve(&b, 1e-12).unwrap();
    let e = (a.transpose() * &a).symmetric_eigen();
    let top = e.eigenvalues.amax();
    let basis: Vec<DVector<f64>> = (0..n)
        .filter(|&k| e.eigenvalues[k].abs() < 1e-10 * top)
        .map(|k| e.eigenvectors.column(k).into_owned())
        .collect();
    let d = basis.len();
    let per_dim: usize = match d {
        1 => 401,
        2 => 61,
        _ => 17,
    };
    let mut center = vec![0.0; d];
    let mut half = 2.0 * p.limit * (n as f64).sqrt() + x0.norm();
    let mut best = f64::NEG_INFINITY;
    for _ in 0..70 {
        let mut level = (f64::NEG_INFINITY, center.clone());
        for idx in 0..per_dim.pow(d as u32) {
            let mut rem = idx;
            let y: Vec<f64> = center
                .iter()
                .map(|c| {
                    let i = rem % per_dim;
                    rem /= per_dim;
                    c + half * (2.0 * i as f64 / (per_dim - 1) as f64 - 1.0)
                })
                .collect();
            let mut f = x0.clone();
            for (bv, yj) in basis.iter().zip(&y) {
                f += bv * *yj;
            }
            if !admissible(p, f.as_slice()) {
                continue;
            }
            let v = objective(f.as_slice());
            if v > level.0 {
                level = (v, y);
            }
        }
        best = best.max(level.0);
        center = level.1;
        half *= 0.7;
    }
    best
}

/// Checks one reported point: status, gap, feasibility, the reported objective against the one
/// recomputed from the reported forces, and against the dense search.
fn check_optimum(name: &str, path: &Path, index: u64, grip: f64, limit: f64, w: Objective) {
    let report = analyze_json(path, index);
    assert_eq!(report["status"], "ok", "{name}");
    let p = ForcePoint::new(&load(path), index, grip, limit);
    let f = reported_variables(&p, &report);
    assert_feasible(&p, name, &f);
    let reported = report["force_objective"].as_f64().unwrap();
    let gap = report["force_gap"].as_f64().unwrap();
    assert!(
        gap >= 0.0 && gap <= 1e-6 * reported.abs().max(1.0),
        "{name}: gap {gap}"
    );
    let a = p.analysis(&f);
    let h = a.h.unwrap();
    let recomputed = w.value(&h);
    // Two eigen-solvers agree to rounding at the matrix's scale.
    assert!(
        (recomputed - reported).abs() <= 1e-13 * w.weighted(&h).amax(),
        "{name}: reported {reported}, recomputed {recomputed}"
    );
    // The reported H is the H of the reported forces.
    for (i, row) in report["H"].as_array().unwrap().iter().enumerate() {
        for (j, v) in row.as_array().unwrap().iter().enumerate() {
            assert_eq!(v.as_f64().unwrap(), h[(i, j)], "{name}: H[{i}][{j}]");
        }
    }
    let dense = dense_search(&p, |f| w.value(&p.analysis(f).h.unwrap()));
    assert!(
        dense <= reported + gap + 1e-12 * reported.abs().max(1.0),
        "{name}: dense search {dense} above the certified bound {}",
        reported + gap
    );
    assert!(
        (reported - dense).abs() <= 1e-7 * dense.abs(),
        "{name}: {reported} vs dense search {dense}"
    );
}

#[test]
fn stiffness_of_the_shipped_rolling_grasps_is_affine_in_the_forces() {
    for (name, grip, limit) in [
        ("max_stability_ex1_rolling", 0.1, 30.0),
        ("max_stability_ex1_jaw", 0.1, 30.0),
        ("max_stability_three_rolling", 0.5, 12.0),
    ] {
        let p = ForcePoint::new(&load(&shipped(name)), 5, grip, limit);
        let n = 2 * p.normals.len();
        let h0 = p.analysis(&vec![0.0; n]).h.unwrap();
        let hk: Vec<Mat3> = (0..n)
            .map(|k| {
                let mut e = vec![0.0; n];
                e[k] = 1.0;
                p.analysis(&e).h.unwrap() - h0
            })
            .collect();
        let mut seed = 7u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..20 {
            let f: Vec<f64> = (0..n).map(|_| limit * (2.0 * next() - 1.0)).collect();
            let h = p.analysis(&f).h.unwrap();
            let mut m = h0;
            for (hk, fk) in hk.iter().zip(&f) {
                m += hk * *fk;
            }
            assert!(
                (h - m).amax() <= 1e-9 * h.amax(),
                "{name}: not affine, {}",
                (h - m).amax() / h.amax()
            );
        }
    }
}

#[test]
fn two_rolling_fingers_equal_a_dense_search() {
    let path = shipped("max_stability_ex1_rolling");
    for index in [0, 9, 19] {
        check_optimum(
            &format!("ex1 point {index}"),
            &path,
            index,
            0.1,
            30.0,
            Objective::Scale(Vec3::repeat(1.0)),
        );
    }
    // Weighted by `[select] scale`.
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(&path)
        .unwrap()
        .replace("[forces]", "[select]\nscale = [0.02, 0.02, 1]\n\n[forces]");
    let scaled = write(dir.path(), "scaled.toml", &text);
    check_optimum(
        "ex1 scaled",
        &scaled,
        4,
        0.1,
        30.0,
        Objective::Scale(Vec3::new(0.02, 0.02, 1.0)),
    );
}

#[test]
fn three_rolling_fingers_equal_a_dense_search() {
    let path = shipped("max_stability_three_rolling");
    for index in [0, 6, 15] {
        check_optimum(
            &format!("three point {index}"),
            &path,
            index,
            0.5,
            12.0,
            Objective::Scale(Vec3::repeat(1.0)),
        );
    }
}

#[test]
fn the_modal_objective_is_maximised_too() {
    let dir = tempfile::tempdir().unwrap();
    let base = std::fs::read_to_string(shipped("max_stability_three_rolling")).unwrap();
    let text = base
        .replace(
            "gravity = [0, -9.81]",
            "gravity = [0, -9.81]\ninertia = 3e-5",
        )
        .replace(
            "[forces]",
            "[select]\nobjective = \"natural_freq\"\n\n[forces]",
        );
    let path = write(dir.path(), "modal.toml", &text);
    let report = analyze_json(&path, 9);
    // The objective is modal_lambda_min, reported at the reported forces.
    assert_eq!(report["force_objective"], report["modal_lambda_min"]);
    assert!(analyze_text(&path).contains("modal λ_min"));
    // cy = 0.005 at point 9 (cy is the slow variable, 4 × 4 grid).
    let w = Objective::Modal(0.1, Vec2::new(0.0, 0.005), 3e-5);
    check_optimum("three, modal", &path, 9, 0.5, 12.0, w);
    // Two fingers.
    let ex1 = std::fs::read_to_string(shipped("max_stability_ex1_rolling"))
        .unwrap()
        .replace(
            "gravity = [0, -9.81]",
            "gravity = [0, -9.81]\ninertia = 2e-6",
        )
        .replace(
            "[forces]",
            "[select]\nobjective = \"natural_freq\"\n\n[forces]",
        );
    let path = write(dir.path(), "modal2.toml", &ex1);
    let m = 0.01 + 0.01 * 7.0;
    let w = Objective::Modal(m, Vec2::new(0.004, 0.003), 2e-6);
    check_optimum("ex1, modal", &path, 7, 0.1, 30.0, w);
}

#[test]
fn the_jaw_gripper_is_most_stable_at_an_interior_squeeze_above_the_least_norm_one() {
    let path = shipped("max_stability_ex1_jaw");
    for index in [0, 10, 19] {
        check_optimum(
            &format!("jaw point {index}"),
            &path,
            index,
            0.1,
            30.0,
            Objective::Scale(Vec3::repeat(1.0)),
        );
    }
    let ms = rows(&sweep_csv(&path, 1));
    let mn = rows(&sweep_csv(&shipped("max_stability_ex1_jaw_min_norm"), 1));
    assert_eq!(ms.len(), 20);
    for (a, b) in ms.iter().zip(&mn) {
        let best: f64 = a["force_objective"].parse().unwrap();
        let least_norm: f64 = b["weighted_lambda_min"].parse().unwrap();
        // Not the least-norm forces: the optimum is where squeezing stops helping.
        assert!(best > 1.4 * least_norm, "{best} vs {least_norm}");
        let squeeze: f64 = a["f1_fx"].parse().unwrap();
        let least: f64 = b["f1_fx"].parse().unwrap();
        assert!(
            squeeze > 2.0 * least && squeeze < 30.0 - 1.0,
            "{squeeze} vs {least}"
        );
        let gap: f64 = a["force_gap"].parse().unwrap();
        assert!(gap >= 0.0 && gap <= 1e-6 * best.abs().max(1.0), "gap {gap}");
    }
}

#[test]
fn the_least_norm_squeeze_of_the_jaw_is_reported_at_every_mass() {
    // The jaw's optimum is flat along the squeeze, so the least-norm choice decides it. Its
    // answer lies on its level to rounding, and a check without allowance for that rounding used
    // to throw it away at some masses, reporting the optimum found instead: a squeeze 1.5e-3 N
    // off a curve that is smooth in the mass (second differences now ~1e-8 N).
    let ms = rows(&sweep_csv(&shipped("max_stability_ex1_jaw"), 1));
    let squeeze: Vec<f64> = ms.iter().map(|r| r["f1_fx"].parse().unwrap()).collect();
    for (i, w) in squeeze.windows(3).enumerate() {
        let second = w[0] - 2.0 * w[1] + w[2];
        assert!(second.abs() < 1e-6, "points {i}..{}: {w:?}", i + 2);
    }
}

#[test]
fn never_worse_than_min_norm_and_strictly_inside_the_bounds() {
    let ms = rows(&sweep_csv(&shipped("max_stability_ex1_rolling"), 1));
    let mn = rows(&sweep_csv(
        &shipped("max_stability_ex1_rolling_min_norm"),
        1,
    ));
    assert_eq!(ms.len(), 20);
    for (a, b) in ms.iter().zip(&mn) {
        let best: f64 = a["force_objective"].parse().unwrap();
        let least_norm: f64 = b["weighted_lambda_min"].parse().unwrap();
        assert!(best >= least_norm, "{best} < {least_norm}");
        assert_eq!(a["weighted_lambda_min"], a["force_objective"]);
        // The squeeze lies strictly between grip and limit: the cones set it.
        let squeeze: f64 = a["f1_fx"].parse().unwrap();
        assert!(squeeze > 0.1 + 1e-3 && squeeze < 30.0, "{squeeze}");
        let gap: f64 = a["force_gap"].parse().unwrap();
        assert!(gap >= 0.0 && gap <= 1e-6 * best.abs().max(1.0), "gap {gap}");
        // The optimum is the least squeeze the cones allow, so the least-norm optimal forces
        // are the min_norm forces themselves.
        for column in ["f1_fx", "f1_fy", "f2_fx", "f2_fy"] {
            assert_eq!(a[column], b[column], "{column}");
        }
    }
}

#[test]
fn sliding_contacts_never_lose_to_the_lp_methods_and_say_the_optimum_is_local() {
    let path = shipped("max_stability_sliding_below");
    let report = analyze_json(&path, 0);
    assert_eq!(report["status"], "ok");
    assert!(report["force_gap"].is_null());
    let best = report["force_objective"].as_f64().unwrap();
    assert_eq!(report["weighted_lambda_min"].as_f64().unwrap(), best);
    let text = std::fs::read_to_string(&path).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let mut starts = Vec::new();
    for method in ["min_norm", "min_max", "max_margin"] {
        let p = write(
            dir.path(),
            &format!("{method}.toml"),
            &text.replace("\"max_stability\"", &format!("\"{method}\"")),
        );
        let r = analyze_json(&p, 0);
        assert_eq!(r["status"], "ok", "{method}");
        starts.push(r["weighted_lambda_min"].as_f64().unwrap());
    }
    let top = starts.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    assert!(best >= top, "{best} < best start {top} ({starts:?})");
    // The local ascent does move here (a stiffer grasp than every LP answer).
    assert!(best > top * (1.0 + 1e-6), "{best} vs {top}");
    // Admissible, and the sliding finger is stable there.
    let p = ForcePoint::new(&load(&path), 0, 0.5, 12.0);
    let f = reported_variables(&p, &report);
    assert_feasible(&p, "sliding", &f);
    let a = p.analysis(&f);
    assert!(a
        .fingers()
        .iter()
        .all(|o| o.stiffness.u_alpha_alpha.is_none_or(|u| u > 0.0)));
    let text = analyze_text(&path);
    assert!(text.contains("local optimum"), "{text}");
    assert!(text.contains("none certified"), "{text}");
    // In the CSV the gap is empty.
    let csv = rows(&sweep_csv(&path, 1));
    assert_eq!(csv[0]["force_gap"], "");
    assert!(!csv[0]["force_objective"].is_empty());
}

#[test]
fn the_global_optimum_is_said_in_analyze() {
    let text = analyze_text(&shipped("max_stability_three_rolling"));
    assert!(
        text.lines().any(
            |l| l.starts_with("Most stable forces (global optimum): weighted λ_min")
                && l.contains("gap = ")
        ),
        "{text}"
    );
}

#[test]
fn the_csv_is_the_same_for_one_and_two_threads_and_matches_results() {
    for name in [
        "max_stability_ex1_rolling",
        "max_stability_ex1_rolling_min_norm",
        "max_stability_three_rolling",
    ] {
        let one = sweep_csv(&shipped(name), 1);
        let two = sweep_csv(&shipped(name), 2);
        assert!(one == two, "{name}: 1 and 2 threads differ");
        let committed = std::fs::read(
            Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("results/{name}.csv")),
        )
        .unwrap();
        assert!(
            one == committed,
            "results/{name}.csv is stale: rerun `graspopt sweep scenarios/{name}.toml`"
        );
    }
    // A larger grid, where the threads really interleave.
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(shipped("max_stability_three_rolling"))
        .unwrap()
        .replace("steps = 4 }", "steps = 15 }");
    let path = write(dir.path(), "grid.toml", &text);
    let one = sweep_csv(&path, 1);
    assert!(one == sweep_csv(&path, 2));
    let header = rows(&one);
    assert_eq!(header.len(), 225);
    let first = String::from_utf8(one).unwrap();
    let cols = first.lines().next().unwrap();
    assert!(cols.ends_with(",force_objective,force_gap"), "{cols}");
}

#[test]
fn the_min_norm_twin_has_no_gap_column() {
    let csv =
        String::from_utf8(sweep_csv(&shipped("max_stability_ex1_rolling_min_norm"), 1)).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(header.ends_with(",force_objective"), "{header}");
    let json = analyze_json(&shipped("max_stability_ex1_rolling_min_norm"), 0);
    assert!(json["force_gap"].is_null());
}

#[test]
fn infeasible_points_are_statuses_and_do_not_abort_a_sweep() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(shipped("max_stability_ex1_rolling"))
        .unwrap()
        .replace("friction = 0.5", "friction = \"mu\"")
        .replace(
            "m = { from = 0.01, to = 0.2, steps = 20 }",
            "m = { values = [0.05] }\nmu = { values = [0.01, 0.5] }",
        )
        .replace("limit = 30", "limit = 5");
    let path = write(dir.path(), "infeasible.toml", &text);
    let csv = rows(&sweep_csv(&path, 1));
    assert_eq!(csv[0]["status"], "infeasible");
    assert_eq!(csv[0]["force_objective"], "");
    assert_eq!(csv[0]["force_gap"], "");
    assert_eq!(csv[0]["h_xx"], "");
    assert_eq!(csv[1]["status"], "ok");
    let json = analyze_json(&path, 0);
    assert_eq!(json["status"], "infeasible");
    assert!(json["force_objective"].is_null() && json["force_gap"].is_null());
    assert!(json["H"].is_null());
}

#[test]
fn bad_input_is_a_scenario_error() {
    let text = std::fs::read_to_string(shipped("max_stability_ex1_rolling")).unwrap();
    // `limit` is required.
    common::rejects(
        "no_limit.toml",
        &text.replace("limit = 30\n", ""),
        &["forces", "`max_stability`", "`limit`"],
    );
    // `natural_freq` needs an inertia, with max_stability as with ranking.
    common::rejects(
        "no_inertia.toml",
        &text.replace(
            "[forces]",
            "[select]\nobjective = \"natural_freq\"\n\n[forces]",
        ),
        &["select.objective", "inertia"],
    );
    // A misspelt method suggests the right one.
    common::rejects(
        "typo.toml",
        &text.replace("\"max_stability\"", "\"max_stabilty\""),
        &["forces.assign", "max_stability"],
    );
    // `grip` is required too.
    common::rejects(
        "no_grip.toml",
        &text.replace("grip = 0.1\n", ""),
        &["forces", "grip"],
    );
    // A rolling contact needs friction.
    common::rejects(
        "no_friction.toml",
        &text.replacen("friction = 0.5\n", "", 1),
        &["friction"],
    );
}

#[test]
fn sliding_fingers_unstable_at_every_admissible_force_are_infeasible() {
    // Example 1 with both contacts sliding and no weight: the squeeze is the only internal
    // force, U_αα falls with it and is lost above 125/3 N (Sec. 9.3). With grip 45 N no
    // admissible force counts ("Forces at which a sliding finger's U_αα ≤ 0 do not count as
    // feasible"): the point is `infeasible`, as for the other methods.
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(shipped("max_stability_ex1_rolling"))
        .unwrap()
        .replace("mode = \"rolling\"", "mode = \"sliding\"")
        .replace("friction = 0.5\n", "")
        .replace("mass = \"m\"", "mass = 0")
        .replace(
            "m = { from = 0.01, to = 0.2, steps = 20 }",
            "g = { values = [30, 45] }",
        )
        .replace("grip = 0.1", "grip = \"g\"")
        .replace("limit = 30", "limit = 50");
    let path = write(dir.path(), "sliding.toml", &text);
    let ms = rows(&sweep_csv(&path, 1));
    let mn = rows(&sweep_csv(
        &write(
            dir.path(),
            "sliding_min_norm.toml",
            &text.replace("\"max_stability\"", "\"min_norm\""),
        ),
        1,
    ));
    // At 30 N the least squeeze is the most stable: exactly the min_norm forces.
    assert_eq!(ms[0]["status"], "ok");
    assert_eq!(ms[0]["f1_fx"], mn[0]["f1_fx"]);
    assert_eq!(ms[0]["force_objective"], mn[0]["weighted_lambda_min"]);
    assert!(ms[0]["f1_fx"].parse::<f64>().unwrap() >= 30.0);
    assert!(ms[0]["f1_u_aa"].parse::<f64>().unwrap() > 0.0);
    // At 45 N nothing counts (min_norm's forces there leave the fingers unstable).
    assert_eq!(mn[1]["status"], "finger_unstable");
    assert_eq!(ms[1]["status"], "infeasible");
    for column in ["force_objective", "force_gap", "f1_fx", "lambda_min"] {
        assert_eq!(ms[1][column], "", "{column}");
    }
    let json = analyze_json(&path, 1);
    assert!(json["force_objective"].is_null() && json["force_gap"].is_null());
    assert!(json["H"].is_null());
    let out = bin()
        .args(["analyze", path.to_str().unwrap(), "--index", "1"])
        .output()
        .unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("infeasible") && !text.contains("Most stable forces"));
}

#[test]
fn the_benchmark_sweep_is_the_shipped_grasp_on_a_finer_grid() {
    let bench = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("benches/max_stability_three_rolling_sweep.toml");
    let b = Scenario::from_toml(&std::fs::read_to_string(bench).unwrap()).unwrap();
    let s = Scenario::from_toml(
        &std::fs::read_to_string(shipped("max_stability_three_rolling")).unwrap(),
    )
    .unwrap();
    assert_eq!(b.len(), 10_000);
    assert_eq!(
        (&b.fingers, &b.forces, &b.object),
        (&s.fingers, &s.forces, &s.object)
    );
}

#[test]
fn fingers_of_three_joints_are_not_affine_and_get_a_local_optimum() {
    // The shipped three-finger 3R hand: H is not affine in the forces (the second difference
    // along one force component is far above rounding), so the answer is a local one, never
    // worse than the LP methods.
    let path = shipped("njoint_hand_three_finger_disc");
    let s = Scenario::from_toml(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let mut g = s.empty_grasp();
    s.instantiate(None, &mut g).unwrap();
    let n = g.fingers.len();
    let h = |fx: f64| -> Mat3 {
        let mut gg = g.clone();
        for finger in &mut gg.fingers {
            finger.force = Vec2::zeros();
        }
        gg.fingers[0].force = Vec2::new(fx, 0.0);
        let mut a = Analysis::with_capacity(n);
        analyze_into(&gg, &Vec3::repeat(1.0), &mut a);
        a.h.unwrap()
    };
    let (h0, h1, h2) = (h(0.0), h(1.0), h(2.0));
    assert!(((h2 - h1) - (h1 - h0)).amax() > 1e-9 * h1.amax());

    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.contains("assign = \"min_norm\"") && text.contains("grip = 1\n"));
    let dir = tempfile::tempdir().unwrap();
    let with = |method: &str| {
        text.replace("assign = \"min_norm\"", &format!("assign = \"{method}\""))
            .replace("grip = 1\n", "grip = 1\nlimit = 20\n")
    };
    let p = write(dir.path(), "ms.toml", &with("max_stability"));
    let report = analyze_json(&p, 0);
    assert_eq!(report["status"], "ok");
    assert!(report["force_gap"].is_null());
    let best = report["force_objective"].as_f64().unwrap();
    for method in ["min_norm", "min_max", "max_margin"] {
        let q = write(dir.path(), &format!("{method}.toml"), &with(method));
        let r = analyze_json(&q, 0);
        let v = r["weighted_lambda_min"].as_f64().unwrap();
        assert!(best >= v, "{method}: {v} beats {best}");
    }
    assert!(analyze_text(&p).contains("(local optimum)"));
}

#[test]
fn shards_merge_into_the_bytes_of_the_full_run() {
    // Every point's answer depends only on that point: shards (each starting cold, at a
    // different point) give the same rows as one run.
    let dir = tempfile::tempdir().unwrap();
    let path = shipped("max_stability_three_rolling");
    let full = sweep_csv(&path, 1);
    let mut parts = Vec::new();
    for k in 0..3 {
        let out = dir.path().join(format!("part.{k}.csv"));
        bin()
            .args(["sweep", path.to_str().unwrap(), "--quiet", "-o"])
            .arg(&out)
            .args(["--shard", &format!("{k}/3")])
            .assert()
            .success();
        parts.push(out);
    }
    let merged = dir.path().join("merged.csv");
    bin()
        .arg("merge")
        .arg(&merged)
        .args(&parts)
        .assert()
        .success();
    assert!(std::fs::read(merged).unwrap() == full);
}
