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
//! planning check failed on, each contact's `s`, and with `[select] robust` the tolerance
//! marks (the stretch of outline each varied contact may move over, [`tolerance_marks`]) and
//! the worst perturbed grasp ([`draw_robust_worst`], drawn beside the point by
//! [`svg::to_svg_pair`]).

pub mod labels;
pub mod picture;
pub mod svg;

pub use picture::{
    picture, picture_with_shape, Centre, Failure, Item, ModeIndex, ModeIndexError, Picture,
    PointInfo, Role, Shape, Table, TableRow,
};
pub use svg::{to_svg, View};

use crate::mechanics::ik::{Ik, IkOutcome};
use crate::mechanics::shape::Outline;
use crate::model::status::Status;
use crate::model::BasePlacement;
use crate::run::point::PointEvaluator;
use crate::scenario::{ContactGeometry, Field, Param, Scenario, Slot};

/// The caption facts of grid point `index` of `scenario`: its variable values in declaration
/// order, a mode by its name and a number to 4 significant digits, and each contact's `s`
/// where it is placed `at` a location of the outline (for `at = { piece | edge = K, t }` the
/// perimeter fraction `s` that `t` resolves to on the scenario's outline; see
/// [`point_info_on`] for a point's own outline).
pub fn point_info(scenario: &Scenario, index: u64, vars: &[f64]) -> PointInfo {
    let outline = scenario.object.shape.as_ref().map(|s| &*s.outline);
    point_info_on(scenario, index, vars, outline)
}

/// [`point_info`] with the contacts placed by piece or edge resolved on `outline` (the point's
/// own where a shape value is swept: [`PointEvaluator::outline`]); `None` (no outline, a `t`
/// outside [0, 1], a piece the outline lacks) leaves that contact's `s` unknown.
pub fn point_info_on(
    scenario: &Scenario,
    index: u64,
    vars: &[f64],
    outline: Option<&Outline>,
) -> PointInfo {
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
            // `at = { piece | edge = K, t }`: v is t, the contact is at the s it resolves to.
            let on = match scenario.fingers.get(i).map(|f| &f.contact.geometry) {
                Some(ContactGeometry::OnPiece { on, .. }) => Some(*on),
                _ => None,
            };
            let v = match on {
                Some(on) => v.and_then(|t| outline.and_then(|o| o.s_of(on, t).ok())),
                None => v,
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
    let grasp = &ev.grasp();
    let analysis = &ev.analysis();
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
        let Some(branch) = spec.branch_at(&scenario.grid, ev.vars()) else {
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
                crate::mechanics::collision::Collision::Link { finger, .. }
                | crate::mechanics::collision::Collision::Tip { finger, .. } => {
                    [Some(finger), None]
                }
                crate::mechanics::collision::Collision::Tips { first, second, .. } => {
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
    // The point's own outline where a shape value is swept.
    let shape = ev.outline();
    let mut info = point_info_on(scenario, index, ev.vars(), shape);
    info.failures = planning_failures(&ev);
    let mut picture = picture_with_shape(ev.grasp(), ev.analysis(), &info, mode, shape);
    mark_tolerances(&mut picture, scenario, &ev);
    picture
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
    let shape = ev.outline();
    let mut info = point_info_on(scenario, index, ev.vars(), shape);
    info.place = place.to_owned();
    let mut picture = picture_with_shape(ev.grasp(), ev.analysis(), &info, mode, shape);
    mark_tolerances(&mut picture, scenario, &ev);
    picture
}

/// The nominal grasp at the variable values `vars` (grid point `index`'s where `None`) and
/// the worst perturbation of `[select] robust` there (the perturbation of the smallest o_j,
/// [`crate::run::robust`]), each as its own picture with the tolerance marks of the nominal point:
/// what `draw --robust-worst` puts side by side, and the perturbation's number. `None`
/// without `robust`.
pub fn draw_robust_worst(
    scenario: &Scenario,
    index: u64,
    vars: Option<&[f64]>,
    place: &str,
    mode: ModeIndex,
) -> Option<(Picture, Picture, usize)> {
    scenario.robust()?;
    let nominal = match vars {
        None => draw_point(scenario, index, mode),
        Some(v) => draw_values(scenario, index, v, place, mode),
    };
    let mut ev = PointEvaluator::new(scenario);
    match vars {
        None => ev.evaluate(index),
        Some(v) => ev.evaluate_values(v),
    };
    let worst = ev.analysis().robust?.worst;
    let marks = tolerance_marks(scenario, &ev);
    let inner = ev.perturbed_evaluator(worst)?;
    let shape = inner.outline();
    let mut info = point_info_on(scenario, index, inner.vars(), shape);
    info.place = format!("worst perturbation {worst} of {place}");
    info.failures = planning_failures(inner);
    let mut picture = picture_with_shape(inner.grasp(), inner.analysis(), &info, mode, shape);
    insert_marks(&mut picture, scenario, marks);
    Some((nominal, picture, worst))
}

/// The stretch of outline one varied contact may move over under `[select] robust`.
#[derive(Clone, Debug, PartialEq)]
pub struct ToleranceMark {
    /// The finger.
    pub finger: usize,
    /// The stretch's ends as arc-length fractions, `from` ≤ `to` (`to` may pass 1: the
    /// stretch then runs through `s = 0`); the nominal contact lies between them.
    pub from: f64,
    /// See [`ToleranceMark::from`].
    pub to: f64,
    /// The stretch in Σb, sampled along the outline.
    pub points: Vec<crate::math::geometry::Vec2>,
}

/// Samples of the outline drawn per tolerance mark.
const MARK_SAMPLES: usize = 48;

/// The tolerance marks of the last point of `ev` (with `[select] robust` and an outline;
/// empty otherwise): for every contact placed `at` a location of the outline that a varied
/// variable moves, the stretch between the smallest and the largest `s` that its location
/// takes over the tolerance box, found at the box's corners and at every perturbation
/// (offsets from the nominal `s` taken in (−½, ½], so a stretch may run through `s = 0`). A
/// perturbed `t` of `at = { piece | edge, t }` outside [0, 1] places no contact and is left
/// out.
pub fn tolerance_marks(scenario: &Scenario, ev: &PointEvaluator) -> Vec<ToleranceMark> {
    let (Some(spec), Some(outline)) = (scenario.robust(), ev.outline()) else {
        return Vec::new();
    };
    let nominal = ev.vars();
    // The perturbations, then the corners of the box (2^d of them, d ≤ a few).
    let d = spec.vary.len().min(12);
    let mut moved: Vec<Vec<f64>> = Vec::new();
    let mut values = nominal.to_vec();
    for j in 1..=spec.samples {
        crate::run::robust::perturbed(spec, nominal, j, &mut values);
        moved.push(values.clone());
    }
    for corner in 0..(1usize << d) {
        let mut v = nominal.to_vec();
        for (i, var) in spec.vary.iter().enumerate().take(d) {
            let sign = if (corner >> i) & 1 == 1 { 1.0 } else { -1.0 };
            v[var.var] = nominal[var.var] + sign * var.tolerance;
        }
        moved.push(v);
    }
    let pose = ev.grasp().object.pose;
    let mut out = Vec::new();
    for (i, finger) in scenario.fingers.iter().enumerate() {
        let s_at = |vars: &[f64]| -> Option<f64> {
            let value = |p: &Param| match p {
                Param::Const(v) => Some(*v),
                Param::Expr(e) => e.eval(vars).ok(),
            };
            match &finger.contact.geometry {
                ContactGeometry::At(p) => value(p)
                    .filter(|v| v.is_finite())
                    .map(|v| v.rem_euclid(1.0)),
                ContactGeometry::OnPiece { on, t } => {
                    value(t).and_then(|t| outline.s_of(*on, t).ok())
                }
                _ => None,
            }
        };
        let Some(s0) = s_at(nominal) else {
            continue;
        };
        let (mut lo, mut hi) = (0.0f64, 0.0f64);
        for v in &moved {
            if let Some(s) = s_at(v) {
                let mut ds = (s - s0).rem_euclid(1.0);
                if ds > 0.5 {
                    ds -= 1.0;
                }
                lo = lo.min(ds);
                hi = hi.max(ds);
            }
        }
        if hi - lo <= 0.0 {
            continue;
        }
        let (from, to) = (s0 + lo, s0 + hi);
        let points = (0..=MARK_SAMPLES)
            .map(|k| {
                let s = from + (to - from) * k as f64 / MARK_SAMPLES as f64;
                pose.apply(outline.at(s).point())
            })
            .collect();
        out.push(ToleranceMark {
            finger: i,
            from: from.rem_euclid(1.0),
            to: from.rem_euclid(1.0) + (to - from),
            points,
        });
    }
    out
}

/// Adds the tolerance marks of the last point of `ev` to its picture.
fn mark_tolerances(picture: &mut Picture, scenario: &Scenario, ev: &PointEvaluator) {
    let marks = tolerance_marks(scenario, ev);
    insert_marks(picture, scenario, marks);
}

/// Draws `marks` over the object and the fingers (below the labels) and names them in the
/// caption.
fn insert_marks(picture: &mut Picture, scenario: &Scenario, marks: Vec<ToleranceMark>) {
    let Some(spec) = scenario.robust() else {
        return;
    };
    if marks.is_empty() {
        return;
    }
    // Over the fingers (translucent, so that the contact shows through), below the labels.
    let at = picture
        .items
        .iter()
        .position(|it| it.role == Role::Label)
        .unwrap_or(picture.items.len());
    let mut words = Vec::new();
    for (k, m) in marks.into_iter().enumerate() {
        let name = scenario
            .fingers
            .get(m.finger)
            .map_or_else(|| format!("finger[{}]", m.finger), |f| f.name.clone());
        words.push(format!(
            "{name} s {}–{}",
            picture::sci(m.from),
            picture::sci(m.to)
        ));
        picture.items.insert(
            at + k,
            Item {
                role: Role::Tolerance,
                shape: Shape::Polyline {
                    points: m.points,
                    closed: false,
                },
            },
        );
    }
    let vary: Vec<String> = spec
        .vary
        .iter()
        .filter_map(|v| {
            let name = &scenario.grid.vars.get(v.var)?.name;
            Some(format!("{name} ± {}", picture::sci(v.tolerance)))
        })
        .collect();
    picture.caption.push(format!(
        "tolerance (broad teal) within {}: {}",
        vary.join(", "),
        words.join(", ")
    ));
}
