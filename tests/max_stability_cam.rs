//! `assign = "max_stability"` on a practitioner's study, `tests/data/cam_hand.toml` (copied
//! from a practitioner's report: a three-finger hand with fixed bases holding a steel cam given as
//! SVG path data, ranked by natural frequency, 10,584 points). It used to answer
//! `solver_failed` at 44 points where `min_norm` finds forces, all listed here: the barrier
//! path's long step in τ ran out of Newton steps there (43 points), or the exact centring at the
//! final τ stopped at rounding and the certificate of the centre before it was loose (index
//! 9618). Compared point by point with a `min_norm` twin of the scenario on every formerly
//! failing point and a sample of the grid; plus forces that leave no interior (the weight
//! needs exactly the friction that `limit` allows), where the LP methods' answer stands and,
//! being the only admissible force system, is certified as the optimum.
//!
//! The contacts at `s2 = 1.0` (s = 0 on the outline) sit on a junction whose kink (~1.5e-7 rad)
//! is near the corner threshold; the points checked here keep away from it, so they do not
//! depend on that threshold.

mod common;

use graspopt::analysis::{Analysis, ForceOptimum};
use graspopt::model::status::Status;
use graspopt::run::point::PointEvaluator;
use graspopt::scenario::Scenario;

/// The grid points of the cam study that were `solver_failed` before the barrier path learnt to
/// shorten its step in τ (all `ok` with `min_norm`).
const FORMERLY_FAILING: [u64; 44] = [
    35, 64, 93, 126, 136, 484, 520, 945, 962, 983, 1345, 1386, 1396, 1428, 1948, 2013, 2219, 2247,
    2345, 2831, 3117, 3977, 4007, 4051, 4426, 4508, 4905, 5832, 5854, 6235, 6361, 7575, 7994, 8016,
    8189, 8390, 8435, 8876, 8963, 9317, 9596, 9618, 9952, 10561,
];

const CAM: &str = "tests/data/cam_hand.toml";

fn cam() -> String {
    common::read(CAM)
}

/// The same study with the least-norm forces.
fn min_norm_twin(text: &str) -> String {
    common::edit(text, "assign = \"max_stability\"", "assign = \"min_norm\"")
}

/// Whether every contact parameter of grid point `index` keeps 1e-6 away from s = 0 (mod 1).
fn away_from_s0(s: &Scenario, index: u64) -> bool {
    let mut vars = vec![0.0; s.grid.vars.len()];
    s.grid.point(index, &mut vars);
    vars.iter().all(|v| {
        let frac = v - v.round();
        frac.abs() > 1e-6
    })
}

/// The points checked: the formerly failing ones and every 31st grid point, away from s = 0.
fn checked(s: &Scenario) -> Vec<u64> {
    let mut out: Vec<u64> = FORMERLY_FAILING.to_vec();
    out.extend((0..s.len()).step_by(31));
    out.sort_unstable();
    out.dedup();
    out.retain(|&i| away_from_s0(s, i));
    out
}

/// The certified relative gap of an analysed point: `force_gap / max(1, |force_objective|)`.
fn relative_gap(a: &Analysis) -> f64 {
    let v = a.force_objective.expect("an objective");
    let g = a.force_gap.expect("a certified gap");
    g / v.abs().max(1.0)
}

#[test]
fn no_solver_failed_where_min_norm_finds_forces_and_every_optimum_is_certified() {
    let text = cam();
    let ms = common::scenario(&text);
    let mn = common::scenario(&min_norm_twin(&text));
    let mut most = PointEvaluator::new(&ms);
    let mut least = PointEvaluator::new(&mn);
    let indices = checked(&ms);
    assert!(
        FORMERLY_FAILING.iter().all(|i| indices.contains(i)),
        "every formerly failing point is away from s = 0 and checked"
    );
    let mut ok = 0;
    for &index in &indices {
        let a = most.evaluate(index).clone();
        let b = least.evaluate(index).clone();
        assert_ne!(a.status, Status::SolverFailed, "index {index}");
        // The geometry's statuses are the same; the forces of either method are admissible.
        assert_eq!(a.status, b.status, "index {index}");
        if FORMERLY_FAILING.contains(&index) {
            assert_eq!(a.status, Status::Ok, "index {index}");
        }
        if a.status != Status::Ok {
            continue;
        }
        ok += 1;
        // All contacts roll: the optimum is global and certified.
        assert_eq!(a.force_optimum, Some(ForceOptimum::Global), "index {index}");
        let gap = relative_gap(&a);
        assert!((0.0..=1e-6).contains(&gap), "index {index}: gap {gap:e}");
        // The min_norm forces are admissible, so the optimum is at least as good.
        let v = a.force_objective.unwrap();
        let w = b.modal_lambda_min.unwrap();
        assert!(
            v >= w - 1e-9 * w.abs(),
            "index {index}: {v} < min_norm's {w}"
        );
        assert_eq!(
            a.modal_lambda_min,
            Some(v),
            "index {index}: reported is the H's"
        );
    }
    assert!(ok > 300, "enough ok points checked: {ok}");
}

#[test]
fn the_optimum_at_index_35_is_certified_through_the_command_line() {
    let json = common::run_json(&["analyze", CAM, "--index", "35", "--format", "json"]);
    assert_eq!(json["status"], "ok", "{json}");
    let v = json["force_objective"].as_f64().unwrap();
    let gap = json["force_gap"].as_f64().unwrap();
    assert!(
        (0.0..=1e-6 * v.abs().max(1.0)).contains(&gap),
        "gap {gap:e} at objective {v}"
    );
    assert_eq!(json["modal_lambda_min"].as_f64(), Some(v));
    let text = common::run_text(&["analyze", CAM, "--index", "35"]);
    assert!(text.contains("global optimum"), "{text}");
}

/// Example 1 rolling with the centre of gravity on the contact line, friction 0.5 and
/// `limit = 1`: the weight needs a squeeze of mg / (2μ), which reaches `limit` at m = 1/9.81 kg.
fn knife_edge(assign: &str) -> String {
    let text = common::read("scenarios/max_stability_ex1_rolling.toml");
    let text = common::edit(
        &text,
        "m = { from = 0.01, to = 0.2, steps = 20 }",
        "m = { values = [0.1, \"1/9.81\"] }",
    );
    let text = common::edit(&text, "com = [0.004, 0.003]", "com = [0, 0]");
    let text = common::edit(&text, "limit = 30", "limit = 1");
    common::edit(
        &text,
        "assign = \"max_stability\"",
        &format!("assign = \"{assign}\""),
    )
}

#[test]
fn forces_without_an_interior_get_the_lp_answer_certified_where_it_is_the_only_one() {
    let ms = common::scenario(&knife_edge("max_stability"));
    let mn = common::scenario(&knife_edge("min_norm"));
    let mut most = PointEvaluator::new(&ms);
    let mut least = PointEvaluator::new(&mn);
    // m = 0.1: an interior, a certified optimum.
    let a = most.evaluate(0).clone();
    assert_eq!(a.status, Status::Ok);
    assert_eq!(a.force_optimum, Some(ForceOptimum::Global));
    assert!(relative_gap(&a) <= 1e-6);
    // m = 1/9.81: one admissible force system, λ = limit with the cones tight.
    let a = most.evaluate(1).clone();
    let b = least.evaluate(1).clone();
    assert_eq!(b.status, Status::Ok, "min_norm finds the forces");
    assert_eq!(a.status, Status::Ok, "max_stability too");
    // The only admissible forces are the optimum: certified from that point alone (SCENARIO.md:
    // with every contact rolling the optimum is global, its gap at most 1e-6).
    assert_eq!(a.force_optimum, Some(ForceOptimum::Global));
    assert!(relative_gap(&a) <= 1e-6, "gap {:?}", a.force_gap);
    for (fa, fb) in a.fingers().iter().zip(b.fingers()) {
        assert!(
            (fa.force - fb.force).amax() <= 1e-12,
            "{:?} against min_norm's {:?}",
            fa.force,
            fb.force
        );
        assert!(
            (fa.force.x.abs() - 1.0).abs() <= 1e-12,
            "λ = limit: {:?}",
            fa.force
        );
    }
}
