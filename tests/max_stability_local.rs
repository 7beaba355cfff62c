//! `assign = "max_stability"` where a contact slides: the local ascent reaches the local
//! optimum to 1e-9 (relative), checked independently of the library's search by a zooming grid
//! over the internal forces around the reported forces.

mod common;

use common::force_space::ForcePoint;
use graspopt::math::geometry::Vec2;
use graspopt::model::status::Status;
use graspopt::run::point::PointEvaluator;
use nalgebra::DVector;

/// The best objective a zooming grid over the internal forces finds around `start`: the null
/// space of the equalities (orthonormal, from the eigenvectors of AᵀA), `per_dim` points per
/// dimension over a cube of half-width `half` around the best point so far, shrunk by 0.7 per
/// round; points outside the bounds and cones do not count.
fn zoom_search(p: &ForcePoint, start: &[f64], half: f64, rounds: usize) -> f64 {
    let (a, _) = p.equalities(true);
    let n = a.ncols();
    let ata = (a.transpose() * &a).symmetric_eigen();
    let top = ata.eigenvalues.amax();
    let basis: Vec<DVector<f64>> = (0..n)
        .filter(|&k| ata.eigenvalues[k].abs() < 1e-12 * top)
        .map(|k| ata.eigenvectors.column(k).into_owned())
        .collect();
    let d = basis.len();
    let per_dim: usize = match d {
        1 => 201,
        2 => 41,
        _ => 13,
    };
    let x0 = DVector::from_column_slice(start);
    let mut best = (p.objective(start), vec![0.0; d]);
    let mut half = half;
    for _ in 0..rounds {
        let centre = best.1.clone();
        for idx in 0..per_dim.pow(d as u32) {
            let mut rem = idx;
            let y: Vec<f64> = centre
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
            if !p.inside(f.as_slice()) {
                continue;
            }
            let v = p.objective(f.as_slice());
            if v > best.0 {
                best = (v, y);
            }
        }
        half *= 0.7;
    }
    best.0
}

/// Analyses grid point `index` of `text` and checks that a zooming search from the reported
/// forces gains at most 1e-9 (relative): the ascent ended at the local optimum.
fn check_local_optimum(name: &str, text: &str, index: u64, grip: f64, limit: f64) {
    let s = common::scenario(text);
    let mut ev = PointEvaluator::new(&s);
    let a = ev.evaluate(index).clone();
    assert_eq!(a.status, Status::Ok, "{name}");
    assert_eq!(a.force_gap, None, "{name}: no bound where a contact slides");
    let reported = a.force_objective.unwrap();
    let p = ForcePoint::new(&s, index, grip, limit);
    let forces: Vec<Vec2> = a.fingers().iter().map(|f| f.force).collect();
    let f = p.variables(&forces);
    let here = p.objective(&f);
    assert!(
        (here - reported).abs() <= 1e-13 * reported.abs(),
        "{name}: {here} vs {reported}"
    );
    let found = zoom_search(&p, &f, 0.05 * limit, 80);
    let gain = (found - reported) / reported.abs().max(1.0);
    assert!(gain <= 1e-9, "{name}: the zooming search gains {gain:e}");
}

#[test]
fn the_sliding_grasp_below_is_at_its_local_optimum() {
    let text = common::read("scenarios/max_stability_sliding_below.toml");
    check_local_optimum("sliding below", &text, 0, 0.5, 12.0);
}

/// `max_stability_sliding_below` with the height of the centre of gravity and the friction
/// coefficient of the rolling fingers swept (4 × 4): the simplex ascent stopped up to 4.2 %
/// short here, at points where the LP methods' forces sit on a vertex (grip and cones active).
#[test]
fn the_sliding_grasp_below_is_at_its_local_optimum_across_weights_and_friction() {
    let text = common::read("scenarios/max_stability_sliding_below.toml");
    let text = common::edit(&text, "com = [0, 0.005]", "com = [0, \"cy\"]");
    let text = common::edit_n(&text, "friction = 0.8", "friction = \"mu\"", 2);
    let text = format!(
        "{text}\n[sweep]\ncy = {{ from = -0.005, to = 0.01, steps = 4 }}\nmu = {{ from = 0.3, to = 0.9, steps = 4 }}\n"
    );
    for index in 0..16 {
        check_local_optimum(
            &format!("sliding below, point {index}"),
            &text,
            index,
            0.5,
            12.0,
        );
    }
}

/// Example 2 (two sliding, two rolling fingers) with its forces assigned by `max_stability`: the
/// simplex ascent stopped 6 % short.
#[test]
fn example_two_is_at_its_local_optimum() {
    let text = common::read("scenarios/paper_ex2_mixed.toml");
    let text = common::edit_n(
        &text,
        "mode = \"rolling\"",
        "mode = \"rolling\"\nfriction = 0.5",
        2,
    );
    let text = format!("{text}\n[forces]\nassign = \"max_stability\"\ngrip = 0.5\nlimit = 10\n");
    check_local_optimum("example 2", &text, 0, 0.5, 10.0);
}

/// Example 1 sliding (two opposed sliding fingers: one internal force, the squeeze).
#[test]
fn example_one_sliding_is_at_its_local_optimum() {
    let text = common::read("scenarios/paper_ex1_sliding.toml");
    let text = format!("{text}\n[forces]\nassign = \"max_stability\"\ngrip = 0.5\nlimit = 10\n");
    check_local_optimum("example 1 sliding", &text, 0, 0.5, 10.0);
}
