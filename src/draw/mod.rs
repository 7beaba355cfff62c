//! Pictures of a grasp (`graspopt draw`): the object, every finger, the contact forces with
//! their friction cones, and the object displaced along one eigenvector of H, as an SVG.
//!
//! Two layers: [`picture`](mod@picture) is a pure function from an evaluated grasp to
//! primitives in model coordinates (Σb, metres), and [`svg`] maps them through the public
//! [`View`] transform to picture coordinates (pixels, y down) and writes the document. Tests
//! compute pixel positions with the same [`View`] that the writer uses.

pub mod picture;
pub mod svg;

pub use picture::{
    picture, picture_with_shape, Item, ModeIndex, ModeIndexError, Picture, PointInfo, Role, Shape,
};
pub use svg::{to_svg, View};

use crate::point::PointEvaluator;
use crate::scenario::Scenario;

/// The caption facts of grid point `index` of `scenario`: its variable values in declaration
/// order, a mode by its name and a number to 4 significant digits.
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
    PointInfo {
        name: scenario.name.clone(),
        index,
        place: format!("grid point {index}"),
        values,
        fingers: scenario.fingers.iter().map(|f| f.name.clone()).collect(),
        ranked: scenario.select.is_some(),
    }
}

/// Evaluates grid point `index` of `scenario` and builds its picture (`index` must be in
/// the grid).
pub fn draw_point(scenario: &Scenario, index: u64, mode: ModeIndex) -> Picture {
    let mut ev = PointEvaluator::new(scenario);
    ev.evaluate(index);
    let info = point_info(scenario, index, &ev.vars);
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
