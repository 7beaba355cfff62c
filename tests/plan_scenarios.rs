//! The shipped planning sweeps have `ok` points
//! (their committed best lists are checked bit for bit by tests/scenarios.rs, and Example 1
//! planned gives Table 2 in tests/plan_at.rs).

use assert_cmd::Command;

#[test]
fn the_planning_sweeps_have_ok_points() {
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
        let csv = std::fs::read_to_string(&out).unwrap();
        assert!(
            csv.lines().skip(1).any(|l| l.contains(",ok,")),
            "{name}: no ok point"
        );
    }
}
