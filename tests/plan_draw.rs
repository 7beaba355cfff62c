//! `draw` with `[object.shape]`: the object is the outline's closed boundary polyline (mapped
//! into Σb by the object pose), not the contact arcs.

use graspopt::draw::{draw_point, ModeIndex, Role, Shape};
use graspopt::scenario::Scenario;

#[test]
fn a_shaped_object_is_drawn_as_its_closed_outline() {
    let text = include_str!("../scenarios/plan_svg_outline.toml");
    let s = Scenario::from_toml(text).unwrap();
    let outline = &s.object.shape.as_ref().unwrap().outline;
    let picture = draw_point(&s, 5, ModeIndex::WEAKEST);
    let objects: Vec<&Shape> = picture
        .items
        .iter()
        .filter(|i| i.role == Role::Object)
        .map(|i| &i.shape)
        .collect();
    assert_eq!(objects.len(), 1, "one outline");
    let Shape::Polyline { points, closed } = objects[0] else {
        panic!("the outline is a polyline")
    };
    assert!(*closed);
    assert!(points.len() >= 256);
    // The object pose is the identity: every point is on the boundary.
    let worst = points
        .iter()
        .map(|p| outline.signed_distance(*p).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-12, "{worst:e}");
}
