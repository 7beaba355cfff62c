//! Pictures of a grasp (`graspopt draw`): the object, every finger (a failed one in a warning
//! colour, one without a chain as its base and the target it could not reach), the contact
//! forces with their friction cones, the object displaced along one eigenvector of H over it
//! with the mode's centre of rotation, a caption with a table of the contacts, as an SVG.
//!
//! Three layers: [`picture`](mod@picture) is a pure function from an evaluated grasp to
//! primitives in model coordinates (Σb, metres); [`labels`] places the text labels in picture
//! coordinates (px) so that they cover neither each other nor an arrow head; and [`svg`]
//! maps everything through the public [`View`] transform to picture coordinates (pixels, y
//! down) and writes the document. Tests compute pixel positions with the same [`View`] that
//! the writer uses. This module adds what only the point evaluator knows: which finger a
//! planning check failed on, and each contact's `s`.

pub mod labels;
pub mod picture;
pub mod svg;

pub use picture::{
    picture, picture_with_shape, Centre, Failure, Item, ModeIndex, ModeIndexError, Picture,
    PointInfo, Role, Shape, Table, TableRow,
};
pub use svg::{to_svg, View};

use crate::ik::{Ik, IkOutcome};
use crate::model::BasePlacement;
use crate::point::PointEvaluator;
use crate::scenario::{Field, Param, Scenario, Slot};
use crate::status::Status;

/// The caption facts of grid point `index` of `scenario`: its variable values in declaration
/// order, a mode by its name and a number to 4 significant digits, and each contact's `s`
/// where it is placed `at` a location of the outline.
pub fn point_info(scenario: &Scenario, index: u64, vars: &[f64]) -> PointInfo {
    let values = scenario
        .grid
        .vars
        .iter()
        .zip(vars)
        .map(|(var, &v)| {
            let shown = match var.values.label(v as u64) {
                Some(label) => label.to_owned(),
                _ => picture::sci(v),
            };
            (var.name.clone(), shown)
        })
        .collect();
    let mut s = vec![None; scenario.fingers.len()];
    scenario.fields(|field| {
        if let Field::Num(Slot::At(i), p) = field {
            let v = match p {
                Param::Const(v) => Some(*v),
                Param::Expr(e) => e.eval(vars).ok(),
            };
            if let (Some(v), Some(slot)) = (v, s.get_mut(i)) {
                // `at` wraps (s mod 1).
                *slot = Some(if v.is_finite() { v.rem_euclid(1.0) } else { v });
            }
        }
    });
    PointInfo {
        name: scenario.name.clone(),
        index,
        place: format!("grid point {index}"),
        values,
        fingers: scenario.fingers.iter().map(|f| f.name.clone()).collect(),
        ranked: scenario.select.is_some(),
        s,
        failures: Vec::new(),
    }
}

/// Which finger each planning check of the last point of `ev` failed on: a fixed hand whose
/// joint values were not solved (the inverse kinematics derived again, as the planning
/// outputs do: `unreachable`, `singular`, or not solved because the point stopped earlier),
/// the finger outside its `limits`, and the fingers of a collision.
pub fn planning_failures(ev: &PointEvaluator) -> Vec<Option<Failure>> {
    let scenario = ev.scenario();
    let grasp = &ev.grasp;
    let analysis = &ev.analysis;
    let mut out = vec![None; grasp.fingers.len()];
    let pose = grasp.object.pose;
    for (i, (plan, finger)) in analysis.plan().iter().zip(&grasp.fingers).enumerate() {
        if plan.normal.is_none() || plan.q().is_some() {
            continue;
        }
        let (Some(spec), Some(BasePlacement::Fixed(base)), Some(chain)) =
            (scenario.fingers.get(i), finger.base(), finger.chain())
        else {
            continue;
        };
        let Some(branch) = spec.branch_at(&scenario.grid, &ev.vars) else {
            continue;
        };
        let contact = finger.contact_frame(&pose);
        // The target of `solve_hands`, as the planning outputs derive it.
        let target = contact.p + finger.tip_radius * contact.n;
        out[i] = Some(
            match Ik::new(chain).map(|ik| ik.solve(&base, target, branch)) {
                Some(IkOutcome::Solved(_)) => Failure::NotSolved,
                Some(IkOutcome::Singular) => Failure::IkSingular,
                Some(IkOutcome::Unreachable) | None => {
                    let first_joint = chain
                        .joints()
                        .first()
                        .map_or(base.p, |j| base.apply(j.offset.p));
                    Failure::Unreachable {
                        distance: (target - first_joint).norm(),
                    }
                }
            },
        );
    }
    if let Some(e) = ev.planning() {
        if let (Status::JointLimit, Some(i)) = (e.status(), e.field.finger) {
            if let Some(slot) = out.get_mut(i) {
                *slot = Some(Failure::JointLimit);
            }
        }
    }
    if analysis.status == Status::Collision {
        if let Some(c) = ev.collision() {
            let fingers = match c {
                crate::collision::Collision::Link { finger, .. }
                | crate::collision::Collision::Tip { finger, .. } => [Some(finger), None],
                crate::collision::Collision::Tips { first, second, .. } => {
                    [Some(first), Some(second)]
                }
            };
            for i in fingers.into_iter().flatten() {
                if let Some(slot) = out.get_mut(i) {
                    *slot = Some(Failure::Collision(c));
                }
            }
        }
    }
    out
}

/// Evaluates grid point `index` of `scenario` and builds its picture (`index` must be in
/// the grid).
pub fn draw_point(scenario: &Scenario, index: u64, mode: ModeIndex) -> Picture {
    let mut ev = PointEvaluator::new(scenario);
    ev.evaluate(index);
    let mut info = point_info(scenario, index, &ev.vars);
    info.failures = planning_failures(&ev);
    // The point's own outline where a shape value is swept.
    let shape = ev.outline();
    picture_with_shape(&ev.grasp, &ev.analysis, &info, mode, shape)
}

/// Evaluates `scenario` at the variable values `vars` (one per sweep variable; off the grid
/// too, as `--set` and a refined `--rank` give them) and builds its picture; `place` names the
/// point in the caption and `index` is the grid point it comes from.
pub fn draw_values(
    scenario: &Scenario,
    index: u64,
    vars: &[f64],
    place: &str,
    mode: ModeIndex,
) -> Picture {
    let mut ev = PointEvaluator::new(scenario);
    ev.evaluate_values(vars);
    let mut info = point_info(scenario, index, &ev.vars);
    info.place = place.to_owned();
    let shape = ev.outline();
    picture_with_shape(&ev.grasp, &ev.analysis, &info, mode, shape)
}
