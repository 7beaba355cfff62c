//! A sweep without CSV completes the planning outputs (`<name>_q1` … `<name>_kappa_o`) and,
//! unless it ranks by them, the modal outputs only for the rows of its best list: that best list must be byte-identical to the one of the
//! same sweep with CSV, and each of its rows the full CSV's row of that index.

use assert_cmd::Command;
use std::path::Path;

fn sweep(file: &str, out: &Path, extra: &[&str]) {
    let o = Command::cargo_bin("graspopt")
        .unwrap()
        .args(["sweep", file, "--quiet", "-o", out.to_str().unwrap()])
        .args(extra)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// Every shipped scenario with `[select]`: planning (shapes, fixed hands, locators), modal
/// and refined ones.
const RANKED: [&str; 8] = [
    "natural_freq_joint_angle",
    "njoint_hand_on_ellipse",
    "njoint_middle_joint_sweep",
    "paper_fig22_23_joint_angle",
    "paper_fig22_23_refined",
    "plan_fixture_plate",
    "plan_svg_outline",
    "plan_three_finger_ellipse",
];

#[test]
fn the_best_list_without_csv_equals_the_one_with_csv() {
    let dir = tempfile::tempdir().unwrap();
    for name in RANKED {
        let file = format!("scenarios/{name}.toml");
        let with = dir.path().join(format!("{name}.csv"));
        let without = dir.path().join(format!("{name}_nocsv.csv"));
        sweep(&file, &with, &[]);
        sweep(&file, &without, &["--no-csv"]);
        let best = std::fs::read(dir.path().join(format!("{name}.best.csv"))).unwrap();
        let best_nocsv = std::fs::read(dir.path().join(format!("{name}_nocsv.best.csv"))).unwrap();
        assert!(!best.is_empty(), "{name}: a best list");
        assert!(best == best_nocsv, "{name}: same best list with --no-csv");

        // An unrefined best row (`rank` first) is the full CSV's row of its index.
        let full = std::fs::read_to_string(&with).unwrap();
        let rows: Vec<&str> = full.lines().skip(1).collect();
        let text = String::from_utf8(best).unwrap();
        let header = text.lines().next().unwrap();
        if header.ends_with(",refined,on_border") {
            continue;
        }
        assert!(header.ends_with(",on_border"), "{name}: {header}");
        let mut checked = 0;
        for line in text.lines().skip(1) {
            // The row without `rank` and the best list's last column `on_border`.
            let (_rank, row) = line.split_once(',').unwrap();
            let (row, _on_border) = row.rsplit_once(',').unwrap();
            let index: usize = row.split(',').next().unwrap().parse().unwrap();
            assert_eq!(row, rows[index], "{name}: best row of index {index}");
            checked += 1;
        }
        assert!(checked > 0, "{name}: rows compared");
    }
}

#[test]
fn the_plain_path_needs_no_planning_or_modal_work() {
    use graspopt::scenario::{PlanNeeds, Scenario};
    let needs = |name: &str| {
        let text = std::fs::read_to_string(name).unwrap();
        PlanNeeds::of(&Scenario::from_toml(&text).unwrap())
    };
    let plain = needs("benches/ex1_rolling_1e6.toml");
    assert!(!plain.planning() && !plain.modal, "{plain:?}");
    let planned = needs("scenarios/plan_three_finger_ellipse.toml");
    assert!(
        planned.shape && planned.hands && planned.modal,
        "{planned:?}"
    );
    // Locators: a shape, no hand to solve.
    let fixture = needs("scenarios/plan_fixture_plate.toml");
    assert!(fixture.shape && !fixture.hands, "{fixture:?}");
    let modal = needs("scenarios/natural_freq_joint_angle.toml");
    assert!(!modal.planning() && modal.modal, "{modal:?}");
}
