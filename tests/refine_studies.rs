//! `[select] refine = true` on a practitioner's studies (`tests/data/cam_hand.toml`, a
//! three-finger hand on a cam ranked by natural frequency with `max_stability` forces, on a
//! reduced grid; `tests/data/bracket_fixture.toml`, an L bracket on three locators and a clamp,
//! whole): no two rows of the refined best list are one point (within 1e-6 of each variable's
//! grid step in every variable), and each refined objective is within 1e-9 (relative) of the
//! local maximum, checked by a pattern search of its own (every direction of the cube, diagonals
//! included, with halving steps) inside the row's box.
//!
//! On the reduced cam grid (12 × 11 × 11) refinement from three starts ends at one optimum,
//! 3.3e-9 apart in `s2`: the former merge rule (1e-9 in absolute value) listed it twice.

mod common;

use graspopt::run::point::PointEvaluator;
use graspopt::run::refine::objective_value;
use graspopt::scenario::{Scenario, SweepValues};

/// One row of a best list: the start index, the variables' values and the objective.
struct Row {
    index: u64,
    vars: Vec<f64>,
    score: f64,
}

/// Sweeps `text` and returns its best list: rows of (index, sweep values, the objective column).
fn best_list(text: &str, column: &str) -> Vec<Row> {
    let (dir, csv) = common::sweep_text(text);
    let best = csv.with_extension("best.csv");
    let mut r = csv::Reader::from_path(&best).unwrap();
    let h = r.headers().unwrap().clone();
    let col = |n: &str| {
        h.iter()
            .position(|c| c == n)
            .unwrap_or_else(|| panic!("{n}"))
    };
    let s = common::scenario(text);
    let names: Vec<usize> = s.grid.vars.iter().map(|v| col(&v.name)).collect();
    let (index, score) = (col("index"), col(column));
    let rows = r
        .records()
        .map(|rec| {
            let rec = rec.unwrap();
            Row {
                index: rec[index].parse().unwrap(),
                vars: names.iter().map(|&c| rec[c].parse().unwrap()).collect(),
                score: rec[score].parse().unwrap(),
            }
        })
        .collect();
    drop(dir);
    rows
}

/// The grid step of each (numeric, ranged) sweep variable.
fn steps(s: &Scenario) -> Vec<f64> {
    s.grid
        .vars
        .iter()
        .map(|v| match v.values {
            SweepValues::Range { from, to, steps } => (to - from).abs() / (steps - 1) as f64,
            _ => panic!("ranged variables only"),
        })
        .collect()
}

/// The box refinement may search from grid point `index`: one step either side, inside the
/// sweep's range.
fn search_box(s: &Scenario, index: u64) -> Vec<(f64, f64)> {
    let mut start = vec![0.0; s.grid.vars.len()];
    s.grid.point(index, &mut start);
    s.grid
        .vars
        .iter()
        .zip(steps(s))
        .zip(&start)
        .map(|((v, h), &x)| match v.values {
            SweepValues::Range { from, to, .. } => {
                ((x - h).max(from.min(to)), (x + h).min(from.max(to)))
            }
            _ => unreachable!(),
        })
        .collect()
}

/// The best objective a pattern search finds from `x` inside `bounds`: every one of the
/// 3^k − 1 directions of the cube (diagonals included) at steps halving from half the box's
/// width, a better point being taken at once (first improvement).
fn pattern_search(
    ev: &mut PointEvaluator<'_>,
    s: &Scenario,
    x: &[f64],
    bounds: &[(f64, f64)],
) -> f64 {
    let objective = s.select.as_ref().unwrap().objective;
    let k = x.len();
    let mut value =
        |p: &[f64]| objective_value(objective, ev.evaluate_values(p)).unwrap_or(f64::NEG_INFINITY);
    let mut best = x.to_vec();
    let mut f = value(&best);
    let mut dirs: Vec<Vec<f64>> = Vec::new();
    for code in 0..3usize.pow(k as u32) {
        let mut c = code;
        let d: Vec<f64> = (0..k)
            .map(|_| {
                let v = (c % 3) as f64 - 1.0;
                c /= 3;
                v
            })
            .collect();
        if d.iter().any(|&v| v != 0.0) {
            dirs.push(d);
        }
    }
    let widths: Vec<f64> = bounds.iter().map(|(a, b)| b - a).collect();
    let mut trial = vec![0.0; k];
    for j in 1..=36 {
        let t = 0.5f64.powi(j);
        let mut moved = true;
        while moved {
            moved = false;
            for d in &dirs {
                for i in 0..k {
                    trial[i] = (best[i] + t * widths[i] * d[i]).clamp(bounds[i].0, bounds[i].1);
                }
                let ft = value(&trial);
                if ft > f {
                    f = ft;
                    best.copy_from_slice(&trial);
                    moved = true;
                }
            }
        }
    }
    f
}

/// The checks of the module documentation on the refined best list of `text`.
fn check_refined(name: &str, text: &str, column: &str) {
    let s = common::scenario(text);
    let rows = best_list(text, column);
    assert!(rows.len() >= 2, "{name}: {} rows", rows.len());
    let h = steps(&s);
    // No optimum twice.
    for (i, a) in rows.iter().enumerate() {
        for b in &rows[i + 1..] {
            let same = a
                .vars
                .iter()
                .zip(&b.vars)
                .zip(&h)
                .all(|((x, y), step)| (x - y).abs() <= 1e-6 * step);
            assert!(
                !same,
                "{name}: rows from {} and {} are one point: {:?} and {:?}",
                a.index, b.index, a.vars, b.vars
            );
        }
    }
    // Each refined value is the local maximum of its box to 1e-9.
    let mut ev = PointEvaluator::new(&s);
    for r in &rows {
        let bounds = search_box(&s, r.index);
        for (v, (a, b)) in r.vars.iter().zip(&bounds) {
            assert!(
                *v >= *a && *v <= *b,
                "{name}: row {} leaves its box",
                r.index
            );
        }
        let found = pattern_search(&mut ev, &s, &r.vars, &bounds);
        let gain = (found - r.score) / r.score.abs();
        assert!(
            gain <= 1e-9,
            "{name}: row from {}: the pattern search gains {gain:e}",
            r.index
        );
    }
}

/// The cam study on a 12 × 11 × 11 grid, refined.
fn cam_reduced() -> String {
    let text = common::read("tests/data/cam_hand.toml");
    let text = common::edit(&text, "steps = 24 }", "steps = 12 }");
    let text = common::edit_n(&text, "steps = 21 }", "steps = 11 }", 2);
    common::edit(&text, "top = 10\n", "top = 10\nrefine = true\n")
}

#[test]
fn the_refined_cam_study_lists_each_optimum_once_at_its_maximum() {
    check_refined("cam", &cam_reduced(), "modal_lambda_min");
}

#[test]
fn the_refined_bracket_study_lists_each_optimum_once_at_its_maximum() {
    let text = common::read("tests/data/bracket_fixture.toml");
    let text = common::edit(&text, "top = 10\n", "top = 10\nrefine = true\n");
    check_refined("bracket", &text, "weighted_lambda_min");
}
