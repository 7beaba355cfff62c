//! Infeasibility certificates reused between grid points: a worker proves an
//! infeasible point with the wrench functional learnt at an earlier one, checked exactly at the
//! point, so every answer must be the one a fresh evaluator gives. Checked on the practitioner's
//! L-bracket fixture (`tests/data/bracket_fixture.toml`, three locators and a clamp, `min_norm`,
//! 28,224 points of which about a fifth are `infeasible`), walked in grid order by one evaluator:
//! every third infeasible point and every fifteenth other point against a fresh evaluator, CSV
//! row for CSV row.

mod common;

use graspopt::model::status::Status;
use graspopt::run::point::PointEvaluator;
use graspopt::run::row::write_row;

#[test]
fn a_worker_that_saw_other_points_answers_as_a_fresh_one() {
    let scenario = common::scenario(&common::read("tests/data/bracket_fixture.toml"));
    let mut warm = PointEvaluator::new(&scenario);
    let (mut compared, mut infeasible, mut ok) = (0, 0, 0);
    let (mut a, mut b) = (Vec::new(), Vec::new());
    for index in 0..scenario.len() {
        let status = warm.evaluate(index).status;
        match status {
            Status::Infeasible => infeasible += 1,
            Status::Ok => ok += 1,
            _ => {}
        }
        if index % 3 != 0 || (status != Status::Infeasible && index % 15 != 0) {
            continue;
        }
        a.clear();
        write_row(&mut a, &scenario, index, warm.vars(), warm.analysis(), None);
        let mut fresh = PointEvaluator::new(&scenario);
        fresh.evaluate(index);
        b.clear();
        write_row(
            &mut b,
            &scenario,
            index,
            fresh.vars(),
            fresh.analysis(),
            None,
        );
        assert_eq!(
            String::from_utf8_lossy(&a),
            String::from_utf8_lossy(&b),
            "point {index}"
        );
        compared += 1;
    }
    assert!(infeasible >= 4000, "only {infeasible} infeasible points");
    assert!(ok >= 15000, "only {ok} ok points");
    assert!(compared >= 2500, "{compared}");
}
