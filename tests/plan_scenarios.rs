//! The shipped planning scenarios: their committed best lists in `results/` are reproduced
//! bit for bit by `graspopt sweep --no-csv`, and Example 1 planned gives Table 2
//! (tests/plan_at.rs).

use assert_cmd::Command;

#[test]
fn committed_planning_best_lists_are_reproduced() {
    for name in [
        "plan_three_finger_ellipse",
        "plan_fixture_plate",
        "plan_svg_outline",
    ] {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join(format!("{name}.csv"));
        Command::cargo_bin("graspopt")
            .unwrap()
            .args([
                "sweep",
                &format!("scenarios/{name}.toml"),
                "--quiet",
                "-o",
                out.to_str().unwrap(),
            ])
            .assert()
            .success();
        let best = dir.path().join(format!("{name}.best.csv"));
        let fresh = std::fs::read(&best).unwrap();
        let committed = std::fs::read(format!("results/{name}.best.csv")).unwrap();
        assert!(
            fresh == committed,
            "results/{name}.best.csv is stale: rerun `graspopt sweep scenarios/{name}.toml --no-csv`"
        );
        // The sweep exercises the planning statuses, not only `ok`.
        let csv = std::fs::read_to_string(&out).unwrap();
        assert!(
            csv.lines().skip(1).any(|l| l.contains(",ok,")),
            "{name}: no ok point"
        );
    }
}
