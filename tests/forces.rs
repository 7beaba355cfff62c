//! Equilibrium force assignment inside the sweep and the reports: hand-derived solutions,
//! infeasible points as data, and the stiffness that follows from the assigned forces.

mod common;

use assert_cmd::Command;
use common::{analyze, rel};
use graspopt::model::status::Status;

/// Example 1 with rolling contacts of friction `mu` and a `[forces]` table.
fn example1_assigned(forces: &str, mu: f64, extra: &str) -> String {
    // Both contacts.
    common::edit_n(
        &common::example1("rolling", 3.0, 100.0, "[1, 1]"),
        "mode = \"rolling\"",
        &format!("mode = \"rolling\"\nfriction = {mu:e}"),
        2,
    ) + extra
        + "\n[forces]\n"
        + forces
        + "\n"
}

#[test]
fn symmetric_squeeze_gets_grip_on_both_contacts_and_reproduces_table2() {
    let a = analyze(&example1_assigned(
        "assign = \"min_norm\"\ngrip = 3",
        0.5,
        "",
    ));
    assert_eq!(a.status, Status::Ok);
    let f1 = a.fingers()[0].force;
    let f2 = a.fingers()[1].force;
    // λ = grip = 3 N along each outward normal, γ = 0: the forces of Example 1 at fx = 3 N.
    assert!((f1.x - 3.0).abs() < 1e-9 && f1.y.abs() < 1e-9, "{f1:?}");
    assert!((f2.x + 3.0).abs() < 1e-9 && f2.y.abs() < 1e-9, "{f2:?}");
    assert!(
        rel(a.force_objective.unwrap(), 18.0) < 1e-9,
        "Σλ² + γ² = 2·3²"
    );
    // So H is Table 2's.
    let given = analyze(&common::example1("rolling", 3.0, 100.0, "[1, 1]"));
    assert!((a.h.unwrap() - given.h.unwrap()).amax() < 1e-6 * given.h.unwrap().amax());
}

/// A 0.2 kg object between two rolling side contacts, gravity down.
fn held_mass(grip: f64, limit: Option<f64>, mu: f64) -> String {
    let limit = limit.map_or(String::new(), |l| format!("\nlimit = {l:e}"));
    example1_assigned(
        &format!("assign = \"min_norm\"\ngrip = {grip:e}{limit}"),
        mu,
        "\n[object]\nmass = 0.2\n",
    )
}

#[test]
fn weight_between_two_frictional_side_contacts() {
    let mg = 0.2 * 9.81;
    for (grip, mu) in [(1.0, 0.5), (3.0, 0.5), (1.0, 2.0)] {
        let a = analyze(&held_mass(grip, None, mu));
        assert_eq!(a.status, Status::Ok, "grip {grip}, μ {mu}");
        let lambda = grip.max(mg / (2.0 * mu));
        for (k, f) in a.fingers().iter().enumerate() {
            let n = if k == 0 { 1.0 } else { -1.0 };
            // Force on the finger: λ along the object's outward normal; the object pushes the
            // fingers down by half its weight each.
            assert!(
                rel(f.force.x * n, lambda) < 1e-8,
                "normal {} vs {lambda}",
                f.force.x * n
            );
            assert!(
                rel(f.force.y, -mg / 2.0) < 1e-8,
                "tangential {} vs {}",
                f.force.y,
                -mg / 2.0
            );
        }
        assert!(a.residual < 1e-9);
    }
    // A limit below mg/(2μ) makes the point infeasible: a result, not an error.
    let a = analyze(&held_mass(1.0, Some(0.9 * mg), 0.5));
    assert_eq!(a.status, Status::Infeasible);
    assert!(a.h.is_none() && a.eigen.is_none() && !a.stable);
    let a = analyze(&held_mass(1.0, Some(1.1 * mg), 0.5));
    assert_eq!(a.status, Status::Ok);
}

#[test]
fn min_max_and_max_margin_through_the_scenario() {
    let mg = 0.2 * 9.81;
    let a = analyze(&example1_assigned(
        "assign = \"min_max\"\ngrip = 1",
        0.5,
        "\n[object]\nmass = 0.2\n",
    ));
    assert_eq!(a.status, Status::Ok);
    assert!(
        rel(a.force_objective.unwrap(), mg) < 1e-8,
        "max λ = mg/(2μ) = mg"
    );
    let a = analyze(&example1_assigned(
        "assign = \"max_margin\"\ngrip = 1\nlimit = 4",
        0.5,
        "\n[object]\nmass = 0.2\n",
    ));
    assert_eq!(a.status, Status::Ok);
    // The margin μλ − |γ| is largest at λ = limit: 0.5·4 − mg/2.
    assert!(rel(a.force_objective.unwrap(), 0.5 * 4.0 - mg / 2.0) < 1e-8);
}

#[test]
fn infeasible_points_are_rows_and_the_sweep_goes_on() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("assign.toml");
    let text = example1_assigned(
        "assign = \"min_norm\"\ngrip = 1\nlimit = 3",
        0.5,
        "\n[object]\nmass = \"m\"\n\n[sweep]\nm = { from = 0, to = 0.5, steps = 11 }\n",
    );
    std::fs::write(&path, text).unwrap();
    let out = dir.path().join("assign.csv");
    let o = Command::cargo_bin("graspopt")
        .unwrap()
        .args([
            "sweep",
            path.to_str().unwrap(),
            "--quiet",
            "-o",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut r = csv::Reader::from_path(&out).unwrap();
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    assert_eq!(header.last().unwrap(), "force_objective");
    let mut statuses = Vec::new();
    for row in r.records() {
        let row = row.unwrap();
        let m: f64 = row[1].parse().unwrap();
        // Feasible while mg/(2μ) = m g ≤ limit = 3 N.
        let feasible = m * 9.81 <= 3.0;
        assert_eq!(&row[2] == "ok", feasible, "m = {m}: {}", &row[2]);
        if !feasible {
            assert_eq!(&row[2], "infeasible");
            assert_eq!(row[header.len() - 1].len(), 0, "no objective");
        }
        statuses.push(row[2].to_owned());
    }
    assert_eq!(statuses.len(), 11);
    assert!(statuses.iter().any(|s| s == "infeasible") && statuses.iter().any(|s| s == "ok"));
}

#[test]
fn analyze_reports_each_contact_force_split() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("held.toml");
    std::fs::write(&path, held_mass(1.0, None, 0.5)).unwrap();
    let o = Command::cargo_bin("graspopt")
        .unwrap()
        .args(["analyze", path.to_str().unwrap(), "--format", "json"])
        .output()
        .unwrap();
    assert!(o.status.success());
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let mg = 0.2 * 9.81;
    let fingers = v["fingers"].as_array().unwrap();
    assert_eq!(fingers.len(), 2);
    for f in fingers {
        let parts = &f["force_parts"];
        assert!(rel(parts["normal"].as_f64().unwrap(), mg) < 1e-8);
        assert!(rel(parts["tangential"].as_f64().unwrap().abs(), mg / 2.0) < 1e-8);
        assert!(
            rel(parts["friction_use"].as_f64().unwrap(), 1.0) < 1e-8,
            "at the edge of the cone"
        );
    }
    assert!(v["force_objective"].is_number());
    let o = Command::cargo_bin("graspopt")
        .unwrap()
        .args(["analyze", path.to_str().unwrap()])
        .output()
        .unwrap();
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(
        text.contains("Force assignment objective") && text.contains("100.0%"),
        "{text}"
    );
}

/// A `max_margin` sweep over friction coefficients from 1e3 to 1e9 and held masses of 0–3 kg
/// (the squeeze of a new user's report): each grid point's row is the same in the full sweep,
/// in every shard of 12, and alone (`analyze --index`), and every point is `ok` with both
/// contacts at the limit. Before the friction rows were scaled, 7 of the 48 points were `ok` in
/// the sweep and `solver_failed` in a shard or alone, at μ from 1e6 to 1e7.
#[test]
fn high_friction_rows_are_the_same_in_a_shard_and_alone() {
    let text = common::edit_n(
        &common::example1("rolling", 3.0, 100.0, "[1, 1]"),
        "mode = \"rolling\"",
        "mode = \"rolling\"\nfriction = \"mu\"",
        2,
    ) + "\n[object]\nmass = \"m\"\ninertia = 1e-4\n\n[sweep]\n\
         mu = { values = [1e3, 3e3, 1e4, 3e4, 1e5, 3e5, 1e6, 3e6, 1e7, 3e7, 1e8, 1e9] }\n\
         m = { values = [0, 0.3, 1, 3] }\n\n\
         [forces]\nassign = \"max_margin\"\ngrip = 1\nlimit = 50\n";
    let (dir, full) = common::sweep_text(&text);
    let toml = dir.path().join("s.toml");
    let toml = toml.to_str().unwrap();
    let rows = |path: &std::path::Path| -> Vec<String> {
        let text = std::fs::read_to_string(path).unwrap();
        text.lines().skip(1).map(String::from).collect()
    };
    let full_rows = rows(&full);
    assert_eq!(full_rows.len(), 48);
    for row in &full_rows {
        assert!(row.contains(",ok,"), "{row}");
    }
    let mut sharded = Vec::new();
    for k in 0..12 {
        let part = dir.path().join(format!("part{k}.csv"));
        let shard = format!("{k}/12");
        common::run_ok(&[
            "sweep",
            toml,
            "--quiet",
            "--shard",
            &shard,
            "-o",
            part.to_str().unwrap(),
        ]);
        sharded.extend(rows(&part));
    }
    assert_eq!(sharded, full_rows);
    for index in [1, 6, 8, 9, 20, 33, 44] {
        let alone = common::run_json(&[
            "analyze",
            toml,
            "--index",
            &index.to_string(),
            "--format",
            "json",
        ]);
        assert_eq!(alone["status"], "ok", "index {index}");
        for finger in alone["fingers"].as_array().unwrap() {
            let lambda = finger["force"][0].as_f64().unwrap().abs();
            assert!(
                (lambda - 50.0).abs() <= 1e-9 * 50.0,
                "index {index}: {finger}"
            );
        }
    }
}

/// Example 2 without weight under `max_margin` (the first 100 points of
/// `benches/ex2_assign_max_margin.toml`, μ = 0.5): every contact pushes at the limit of 20 N
/// with no tangential force, so the margin is 0.5 · 20 = 10 N. The LP's optimum is a degenerate
/// vertex (every upper row and both rows of each friction cone active), whose interior-point
/// solution did not certify it; the crossover to the vertex does. Before it, these points got
/// the answer relaxed by 1e-8: pushes of 19.9999998 N and a margin of 9.9999999 N.
#[test]
fn a_degenerate_max_margin_optimum_is_exact() {
    let bench = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/benches/ex2_assign_max_margin.toml"
    );
    for index in ["0", "57", "99"] {
        let a = common::run_json(&["analyze", bench, "--index", index, "--format", "json"]);
        assert_eq!(a["status"], "ok");
        let objective = a["force_objective"].as_f64().unwrap();
        assert!(
            rel(objective, 10.0) < 1e-14,
            "index {index}: margin {objective}"
        );
        for finger in a["fingers"].as_array().unwrap() {
            let f = &finger["force"];
            let push = f[0].as_f64().unwrap().hypot(f[1].as_f64().unwrap());
            assert!(rel(push, 20.0) < 1e-14, "index {index}: {finger}");
        }
    }
}
