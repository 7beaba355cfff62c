//! The per-value tables of the planning path (`src/scenario/memo.rs`): a point instantiated
//! with tables filled by earlier points (in any order) is bit for bit the point instantiated
//! without them, statuses included, on grids with corners, unreachable targets, joint limits
//! and collisions, and between grid values (where nothing is tabled). The same for whole
//! evaluated points, whose collision test is tabled per finger: an evaluator that has seen
//! other points gives what a fresh one (every table empty) gives, collisions of every kind
//! included. The perturbed points of `[select] robust`, looked up in tables per (grid value,
//! perturbation), are bit for bit the same points computed without tables.

use graspopt::analysis::Analysis;
use graspopt::mechanics::collision::Collision;
use graspopt::model::Grasp;
use graspopt::run::point::PointEvaluator;
use graspopt::run::robust::{offset, perturbed};
use graspopt::scenario::{PlanMemo, PointError, PointProgram, Scenario};

/// A polygon plate (sharp corners, so `corner` points) held by two fixed hands swept along
/// it (unreachable and joint-limit points) and one locator.
const CORNERS: &str = r#"name = "memo"
[object.shape]
type = "polygon"
vertices = [[0.03, -0.02], [0.03, 0.02], [-0.03, 0.02], [-0.03, -0.02]]

[sweep]
s1 = { from = -0.25, to = 0.25, steps = 41 }
s2 = { values = [0.375, 0.4, 0.5, 0.55, 0.625, 0.7] }

[[finger]]
name = "f1"
links = [0.04, 0.04]
base = [0.07, -0.04, 0]
branch = "high"
limits = [[-3, 3], [0, 1.2]]
tip_radius = 0.005
stiffness = [2, 2]
force = [0.5, 0]
[finger.contact]
at = "s1"
mode = "rolling"
friction = 0.8

[[finger]]
name = "f2"
links = [0.04, 0.04]
base = [-0.07, -0.04, 0]
branch = "low"
tip_radius = 0.005
stiffness = [2, 2]
force = [-0.5, 0]
[finger.contact]
at = "s2"
mode = "rolling"
friction = 0.8

[[finger]]
name = "f3"
links = [0.03, 0.03]
angles = ["-pi/4", "pi/2"]
tip_radius = 0.005
stiffness = [2, 2]
force = [0, 0]
[finger.contact]
at = "0.75 + 0.1*s1"
mode = "sliding"
"#;

/// The same point through the tables (`warm`) and without them (`cold`, a grasp reused in
/// the same order, as an evaluator reuses its own).
fn instantiate_both(
    s: &Scenario,
    vars: &[f64],
    warm: &mut (Grasp, PlanMemo),
    cold: &mut Grasp,
    program: &PointProgram,
) -> (Result<(), PointError>, Result<(), PointError>) {
    let a = program.instantiate_memo(s, vars, &mut warm.0, &mut warm.1);
    let b = program.instantiate(s, vars, cold);
    (a, b)
}

fn check(text: &str) -> std::collections::BTreeSet<String> {
    let s = Scenario::from_toml(text).unwrap();
    let program = s.compile();
    let mut warm = (program.grasp(), program.memo());
    let mut cold = program.grasp();
    let n = s.len();
    let nv = s.grid.vars.len();
    let mut vars = vec![0.0; nv];
    let mut statuses = std::collections::BTreeSet::new();
    // Forward, backward and strided: every table entry is reused from another point.
    let order: Vec<u64> = (0..n)
        .chain((0..n).rev())
        .chain((0..n).map(|i| (i * 7) % n))
        .collect();
    for &index in &order {
        s.grid.point(index, &mut vars);
        let (a, b) = instantiate_both(&s, &vars, &mut warm, &mut cold, &program);
        assert_eq!(a, b, "point {index}");
        // Bit for bit: the Debug form shows every float exactly.
        assert_eq!(
            format!("{:?}", warm.0),
            format!("{cold:?}"),
            "point {index}"
        );
        statuses.insert(format!("{:?}", a.map_err(|e| e.status())));
    }
    // Between grid values nothing is tabled; still the same.
    for index in 0..n.saturating_sub(1) {
        let mut next = vec![0.0; nv];
        s.grid.point(index, &mut vars);
        s.grid.point(index + 1, &mut next);
        let mid: Vec<f64> = vars.iter().zip(&next).map(|(a, b)| 0.5 * (a + b)).collect();
        let (a, b) = instantiate_both(&s, &mid, &mut warm, &mut cold, &program);
        assert_eq!(a, b, "between {index} and {}", index + 1);
        assert_eq!(format!("{:?}", warm.0), format!("{cold:?}"));
    }
    statuses
}

#[test]
fn tabled_points_equal_untabled_ones_on_corners_limits_and_unreachable_targets() {
    let kinds = check(CORNERS);
    for k in [
        "Ok(())",
        "Err(Corner)",
        "Err(Unreachable)",
        "Err(JointLimit)",
    ] {
        assert!(kinds.contains(k), "{k} among {kinds:?}");
    }
}

#[test]
fn tabled_points_equal_untabled_ones_in_the_shipped_planning_scenarios() {
    for name in [
        "plan_three_finger_ellipse",
        "plan_fixture_plate",
        "plan_svg_outline",
        "paper_ex1_planned",
    ] {
        let text = std::fs::read_to_string(format!("scenarios/{name}.toml")).unwrap();
        check(&text);
    }
}

/// The L-bracket fixture of issue 19 (`tests/data/bracket_fixture.toml`: three locators swept
/// along its edges, a clamp at a set place, so one finger whose collision inputs are all
/// constant) on a coarse grid that reaches the two bottom locators' overlapping tips, with a
/// fifth finger swept along the inner edge into the concave corner (its chain comes from
/// above, clear of the bracket; its tip circle overlaps the other arm near the corner).
fn bracket_with_a_corner_finger() -> String {
    let text = std::fs::read_to_string("tests/data/bracket_fixture.toml").unwrap();
    let grid = |line: &str| {
        text.lines()
            .find(|l| l.starts_with(line))
            .unwrap()
            .to_string()
    };
    text.replace(
        &grid("s1 = "),
        "s1 = { from = 0.86, to = 0.995, steps = 10 }",
    )
    .replace(
        &grid("s2 = "),
        "s2 = { from = 0.005, to = 0.14, steps = 10 }",
    )
    .replace(
        &grid("s3 = "),
        "s3 = { from = 0.66, to = 0.835, steps = 3 }\ns4 = { from = 0.3, to = 0.442, steps = 8 }",
    ) + r#"
[[finger]]
name = "P"
links = [0.01, 0.01]
angles = ["pi/4", "pi/2"]
base_angle = "pi/2"
tip_radius = 0.003
stiffness = { prismatic = [1e4, 1e4] }
[finger.contact]
at = "s4"
mode = "rolling"
friction = 0.2
"#
}

/// What an evaluated point reports (every output, not the evaluator's reused buffers), in a
/// Debug form that shows every float exactly.
fn reported(a: &Analysis) -> String {
    format!(
        "{:?} {:?} {:?} {:?} {:?} {:?} {:?} {:?} {:?} {:?} {:?} {:?} {:?} {:?} {:?}",
        a.status,
        a.g,
        a.h,
        a.eigen,
        a.weighted_lambda_min,
        a.residual,
        a.stable,
        a.force_objective,
        a.force_gap,
        a.force_optimum,
        a.modal_lambda_min,
        a.natural_freq_min,
        a.invalid,
        a.fingers(),
        a.plan()
    )
}

/// Every grid point (and a point between grid values) evaluated by one evaluator in an order
/// that reuses every table entry from other points, and by a fresh evaluator: the same
/// analysis and collision bit for bit. Returns the collisions' kinds seen.
fn check_evaluated(text: &str) -> std::collections::BTreeSet<&'static str> {
    let s = Scenario::from_toml(text).unwrap();
    let mut warm = PointEvaluator::new(&s);
    let n = s.len();
    let order = (0..n).rev().chain((0..n).map(|i| (i * 7) % n));
    let mut kinds = std::collections::BTreeSet::new();
    for index in order {
        let a = reported(warm.evaluate(index));
        let mut cold = PointEvaluator::new(&s);
        assert_eq!(a, reported(cold.evaluate(index)), "point {index}");
        assert_eq!(warm.collision(), cold.collision(), "point {index}");
        kinds.insert(match warm.collision() {
            None => "none",
            Some(Collision::Link { .. }) => "link",
            Some(Collision::Tip { .. }) => "tip",
            Some(Collision::Tips { .. }) => "tips",
        });
    }
    // Between grid values (nothing is tabled for the swept fingers).
    let (mut vars, mut next) = (vec![0.0; s.grid.vars.len()], vec![0.0; s.grid.vars.len()]);
    for index in (0..n.saturating_sub(1)).step_by(5) {
        s.grid.point(index, &mut vars);
        s.grid.point(index + 1, &mut next);
        let mid: Vec<f64> = vars.iter().zip(&next).map(|(a, b)| 0.5 * (a + b)).collect();
        let a = reported(warm.evaluate_values(&mid));
        let mut cold = PointEvaluator::new(&s);
        let b = reported(cold.evaluate_values(&mid));
        assert_eq!(a, b, "between {index} and {}", index + 1);
        assert_eq!(warm.collision(), cold.collision());
    }
    kinds
}

#[test]
fn tabled_collision_tests_equal_untabled_ones_at_tip_and_tip_pair_collisions() {
    let kinds = check_evaluated(&bracket_with_a_corner_finger());
    for k in ["none", "tip", "tips"] {
        assert!(kinds.contains(k), "{k} among {kinds:?}");
    }
}

#[test]
fn tabled_collision_tests_equal_untabled_ones_with_fixed_hands_and_link_collisions() {
    // Fixed hands solved by inverse kinematics (their joint values come from the tables too).
    let kinds = check_evaluated(CORNERS);
    for k in ["none", "link"] {
        assert!(kinds.contains(k), "{k} among {kinds:?}");
    }
}

/// The planning benchmark's scenario (`benches/plan_three_finger_robust_1e5.toml`: fixed hands
/// by inverse kinematics, collisions, a constant thumb) on a coarse grid.
fn three_finger_robust() -> String {
    std::fs::read_to_string("benches/plan_three_finger_robust_1e5.toml")
        .unwrap()
        .replace(
            "s1 = { from = -0.2, to = 0.2, steps = 1000 }",
            "s1 = { from = -0.2, to = 0.2, steps = 23 }",
        )
        .replace(
            "s2 = { from = 0.3, to = 0.7, steps = 100 }",
            "s2 = { from = 0.3, to = 0.7, steps = 9 }",
        )
        .replace("samples = 32", "samples = 12")
}

/// `text` with `[select] robust` varying `vary` (a TOML inline table's body), in its
/// `[select]` table (added where it has none).
fn with_robust(text: &str, vary: &str, samples: usize) -> String {
    let robust = format!("robust = {{ vary = {{ {vary} }}, samples = {samples} }}");
    if text.contains("\n[select]\n") {
        text.replacen("\n[select]\n", &format!("\n[select]\n{robust}\n"), 1)
    } else {
        format!("{text}\n[select]\n{robust}\n")
    }
}

/// The δ_j of every varied variable, as the evaluator of the perturbed points tables them.
fn offsets(s: &Scenario) -> Vec<Vec<f64>> {
    let r = s.robust().unwrap();
    let mut o = vec![Vec::new(); s.grid.vars.len()];
    for v in &r.vary {
        o[v.var] = (0..=r.samples)
            .map(|j| offset(j, v.tolerance, v.prime))
            .collect();
    }
    o
}

/// Every perturbation of every grid point (in an order that reuses entries from other grid
/// points) instantiated through the perturbed tables and without tables: the same result and
/// grasp bit for bit; also when the tables are told another perturbation (the key is checked,
/// so a wrong one costs only speed). Returns the statuses seen.
fn check_perturbed_instantiation(text: &str) -> std::collections::BTreeSet<String> {
    let s = Scenario::from_toml(text).unwrap();
    let spec = s.robust().unwrap().clone();
    let program = s.compile();
    let mut warm = (program.grasp(), program.memo_perturbed(&offsets(&s)));
    let mut cold = program.grasp();
    let n = s.len();
    let (mut nominal, mut v) = (vec![0.0; s.grid.vars.len()], vec![0.0; s.grid.vars.len()]);
    let mut statuses = std::collections::BTreeSet::new();
    let order: Vec<u64> = (0..n)
        .chain((0..n).rev())
        .chain((0..n).map(|i| (i * 7) % n))
        .collect();
    for &index in &order {
        s.grid.point(index, &mut nominal);
        for j in 0..=spec.samples {
            perturbed(&spec, &nominal, j, &mut v);
            for told in [j, (j + 1) % (spec.samples + 1)] {
                warm.1.set_sample(told);
                let (a, b) = instantiate_both(&s, &v, &mut warm, &mut cold, &program);
                assert_eq!(a, b, "perturbation {j} of point {index} (told {told})");
                assert_eq!(
                    format!("{:?}", warm.0),
                    format!("{cold:?}"),
                    "perturbation {j} of point {index} (told {told})"
                );
                statuses.insert(format!("{:?}", a.map_err(|e| e.status())));
            }
        }
    }
    statuses
}

/// Every grid point of a robust scenario evaluated by one evaluator (its perturbed points
/// through tables filled by other grid points), and each of its perturbations: the robust
/// outcome equals a fresh evaluator's (whose tables hold nothing of other points), and every
/// perturbed point (analysis, collision, planning check) equals that point evaluated by a fresh
/// evaluator at those values, bit for bit. Returns the statuses seen at perturbed points.
fn check_perturbed_points(text: &str) -> std::collections::BTreeSet<String> {
    let s = Scenario::from_toml(text).unwrap();
    let samples = s.robust().unwrap().samples;
    let mut warm = PointEvaluator::new(&s);
    let n = s.len();
    let mut statuses = std::collections::BTreeSet::new();
    for index in (0..n).rev().chain((0..n).map(|i| (i * 7) % n)) {
        let robust = format!("{:?}", warm.evaluate(index).robust);
        let mut fresh = PointEvaluator::new(&s);
        assert_eq!(
            robust,
            format!("{:?}", fresh.evaluate(index).robust),
            "robust outcome of point {index}"
        );
        for j in 0..=samples {
            let (values, a) = warm.perturbation(j).unwrap();
            let (values, a) = (values.to_vec(), reported(a));
            let p = warm.perturbed_evaluator(j).unwrap();
            let (collision, planning) = (p.collision(), format!("{:?}", p.planning()));
            statuses.insert(format!("{:?}", p.analysis().status));
            let mut cold = PointEvaluator::new(&s);
            let b = reported(cold.evaluate_values(&values));
            assert_eq!(a, b, "perturbation {j} of point {index}");
            assert_eq!(
                collision,
                cold.collision(),
                "perturbation {j} of point {index}"
            );
            assert_eq!(planning, format!("{:?}", cold.planning()));
        }
    }
    statuses
}

#[test]
fn perturbed_points_through_tables_equal_untabled_ones_on_corners_limits_and_lists() {
    // s1 is a range, s2 a list of values; a tolerance of s1 that is not a multiple of its step.
    let text = with_robust(CORNERS, "s1 = 0.007, s2 = 0.03", 6);
    let kinds = check_perturbed_instantiation(&text);
    for k in [
        "Ok(())",
        "Err(Corner)",
        "Err(Unreachable)",
        "Err(JointLimit)",
    ] {
        assert!(kinds.contains(k), "{k} among {kinds:?}");
    }
    let kinds = check_perturbed_points(&text);
    for k in ["Collision", "JointLimit", "Unreachable"] {
        assert!(kinds.contains(k), "{k} among {kinds:?}");
    }
}

#[test]
fn perturbed_points_through_tables_equal_untabled_ones_in_the_planning_benchmark() {
    let text = three_finger_robust();
    check_perturbed_instantiation(&text);
    let kinds = check_perturbed_points(&text);
    for k in ["Collision", "Unreachable"] {
        assert!(kinds.contains(k), "{k} among {kinds:?}");
    }
}

#[test]
fn perturbed_points_through_tables_equal_untabled_ones_with_a_varied_and_an_unvaried_finger() {
    // s4 moves the fifth finger into the concave corner; s1 is varied too, s2 and s3 are not
    // (their fingers keep one entry per value).
    let text = with_robust(&bracket_with_a_corner_finger(), "s4 = 0.01, s1 = 0.004", 5);
    check_perturbed_instantiation(&text);
    let kinds = check_perturbed_points(&text);
    assert!(kinds.contains("Collision"), "{kinds:?}");
}
