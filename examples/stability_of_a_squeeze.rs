//! The library's main path on a shipped scenario: Example 1 of the paper (two 2R fingers
//! squeezing an object with rolling contacts, 3 N each).
//!
//! 1. Load `scenarios/paper_ex1_rolling.toml` into a [`Scenario`], evaluate grid point 0 and
//!    print the stiffness eigenvalues (Eq. 62), the verdict and the weakest direction.
//! 2. Replace the given forces by an equilibrium force assignment ([`ForceAssigner`], the
//!    smallest forces with a firmer 6 N grip and friction μ = 0.5) and analyse the grasp again.
//!
//! Run with `cargo run --example stability_of_a_squeeze`. Units: m, N, rad (see
//! `docs/conventions.md`).

use graspopt::analysis::analyze_into;
use graspopt::present::report::mode_name;
use graspopt::{
    Analysis, AssignMethod, ForceAssigner, ForceContact, ForceProblem, ForceStatus, PointEvaluator,
    Scenario,
};

fn print_analysis(analysis: &Analysis) {
    println!(
        "  status: {:?}, stable: {}",
        analysis.status, analysis.stable
    );
    let Some(eigen) = &analysis.eigen else {
        println!("  (no stiffness matrix at this status)");
        return;
    };
    for k in 0..3 {
        let v = eigen.vector(k);
        println!(
            "  λ{} = {:>12.6e}  along [x, y, ζ] = [{:>9.6}, {:>9.6}, {:>9.6}]",
            k + 1,
            eigen.values[k],
            v.x,
            v.y,
            v.z
        );
    }
    // The eigenvalues are ascending: the first is the weakest direction.
    println!("  weakest direction: {}", mode_name(&eigen.vector(0)));
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let toml = include_str!("../scenarios/paper_ex1_rolling.toml");
    let scenario = Scenario::from_toml(toml)?;
    let mut evaluator = PointEvaluator::new(&scenario);
    let given = evaluator.evaluate(0).clone();
    println!("{} with the given forces:", scenario.name);
    print_analysis(&given);

    // Force assignment on the same contacts.
    let mut grasp = evaluator.grasp().clone();
    let object = grasp.object;
    let contacts: Vec<ForceContact> = grasp
        .fingers
        .iter()
        .map(|finger| {
            let frame = finger.contact_frame(&object.pose);
            ForceContact {
                point: frame.p,
                normal: frame.n,
                friction: Some(0.5),
                grip: None,
                limit: None,
            }
        })
        .collect();
    let problem = ForceProblem {
        contacts: &contacts,
        origin: object.pose.p,
        com: object.com_b(),
        weight: object.weight(),
        grip: 6.0,
        limit: None,
        method: AssignMethod::MinNorm,
    };
    let mut forces = vec![graspopt::math::geometry::Vec2::zeros(); contacts.len()];
    let outcome = ForceAssigner::new().assign(&problem, &mut forces);
    if outcome.status != ForceStatus::Ok {
        println!("force assignment: {:?}", outcome.status);
        return Ok(());
    }
    println!("\nassigned forces (min_norm, grip 6 N, μ = 0.5):");
    for (finger, f) in grasp.fingers.iter_mut().zip(&forces) {
        println!("  [{:>9.6}, {:>9.6}] N", f.x, f.y);
        finger.force = *f;
    }
    let mut assigned = Analysis::with_capacity(grasp.fingers.len());
    analyze_into(&grasp, &scenario.scale(), &mut assigned);
    print_analysis(&assigned);
    Ok(())
}
