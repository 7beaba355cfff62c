//! Bad planning input (`[object.shape]`, `density`): exit code 2 and one message that names the
//! file, the field and the value, never a panic.

mod common;

use common::{check, rejects};

const BASE: &str = include_str!("../scenarios/paper_ex1_sliding.toml");

/// The base scenario (Example 1, sliding) with an `[object]` table in front.
fn with_object(object: &str) -> String {
    let (head, fingers) = BASE.split_at(BASE.find("[[finger]]").unwrap());
    format!("{head}{object}\n{fingers}")
}

#[test]
fn a_valid_shape_and_density_pass() {
    let text = with_object(
        "[object]\ndensity = 2700\n[object.shape]\ntype = \"ellipse\"\nsemi_axes = [0.02, \"0.01*sqrt(2)\"]\n",
    );
    assert_eq!(check("ok.toml", &text), (0, String::new()));
}

#[test]
fn self_intersecting_polygon() {
    rejects(
        "bowtie.toml",
        &with_object(
            "[object.shape]\ntype = \"polygon\"\nvertices = [[0, 0], [0.02, 0.02], [0.02, 0], [0, 0.02]]\n",
        ),
        &["object.shape", "vertices", "not simple", "edge 0", "edge 2"],
    );
}

#[test]
fn fillet_too_large() {
    rejects(
        "fillet.toml",
        &with_object(
            "[object.shape]\ntype = \"rectangle\"\nsize = [0.04, 0.01]\ncorner_radius = 0.006\n",
        ),
        &["object.shape", "corner_radius 0.006", "too large", "edge"],
    );
}

#[test]
fn svg_syntax_error_with_its_position() {
    rejects(
        "svg.toml",
        &with_object(
            "[object.shape]\ntype = \"path\"\nsvg = \"M 0 0 L 0.02 0 L 0.02 0.02 Q x Z\"\n",
        ),
        &["object.shape", "svg", "syntax error at character"],
    );
}

#[test]
fn open_and_multi_part_paths() {
    rejects(
        "open.toml",
        &with_object("[object.shape]\ntype = \"path\"\nsvg = \"M 0 0 L 0.02 0 L 0.02 0.02\"\n"),
        &["object.shape", "svg", "open"],
    );
    rejects(
        "two.toml",
        &with_object(
            "[object.shape]\ntype = \"path\"\nsvg = \"M 0 0 L 0.02 0 L 0 0.02 Z M 0.1 0.1 L 0.12 0.1 L 0.1 0.12 Z\"\n",
        ),
        &["object.shape", "svg", "only one closed subpath", "character"],
    );
}

#[test]
fn density_together_with_mass() {
    rejects(
        "both.toml",
        &with_object(
            "[object]\nmass = 1\ndensity = 2\n[object.shape]\ntype = \"circle\"\nradius = 0.02\n",
        ),
        &["object.density", "`mass` or `density`"],
    );
}

#[test]
fn density_without_a_shape() {
    rejects(
        "noshape.toml",
        &with_object("[object]\ndensity = 2\n"),
        &["object.density", "needs an [object.shape]", "2"],
    );
}

#[test]
fn negative_density() {
    rejects(
        "neg.toml",
        &with_object("[object]\ndensity = -2\n[object.shape]\ntype = \"circle\"\nradius = 0.02\n"),
        &["object.density", "≥ 0", "-2"],
    );
}

#[test]
fn keys_of_another_shape_type() {
    rejects(
        "other.toml",
        &with_object("[object.shape]\ntype = \"circle\"\nradius = 0.02\nsemi_axes = [1, 2]\n"),
        &["object.shape.semi_axes", "\"ellipse\"", "circle"],
    );
    rejects(
        "cr.toml",
        &with_object(
            "[object.shape]\ntype = \"ellipse\"\nsemi_axes = [1, 2]\ncorner_radius = 0.1\n",
        ),
        &["object.shape.corner_radius", "\"rectangle\" or \"polygon\""],
    );
}

#[test]
fn unknown_type_missing_and_unknown_keys_and_bad_values() {
    rejects(
        "type.toml",
        &with_object("[object.shape]\ntype = \"elipse\"\nsemi_axes = [1, 2]\n"),
        &["object.shape.type", "\"elipse\"", "did you mean `ellipse`"],
    );
    rejects(
        "missing.toml",
        &with_object("[object.shape]\ntype = \"ellipse\"\n"),
        &["object.shape", "needs `semi_axes`"],
    );
    rejects(
        "unknown.toml",
        &with_object("[object.shape]\ntype = \"circle\"\nradus = 0.02\n"),
        &[
            "object.shape",
            "unknown key `radus`",
            "did you mean `radius`",
        ],
    );
    rejects(
        "neg_radius.toml",
        &with_object("[object.shape]\ntype = \"circle\"\nradius = -0.02\n"),
        &["object.shape", "radius", "-0.02"],
    );
    // A swept shape value is allowed (tests/plan_swept_shape.rs); one that is invalid at
    // every grid point is still an error naming the key and the value.
    rejects(
        "swept.toml",
        &(with_object("[object.shape]\ntype = \"circle\"\nradius = \"r\"\n")
            + "[sweep]\nr = { values = [-0.01] }\n"),
        &["object.shape", "radius", "-0.01"],
    );
}

#[test]
fn at_without_a_shape() {
    let text = BASE.replacen(
        "point = [0.02, 0]\nnormal = 0\ncurvature = 100\n",
        "at = 0\n",
        1,
    );
    rejects(
        "noshape_at.toml",
        &text,
        &["finger[0].contact.at", "needs an [object.shape]", "(got 0)"],
    );
}

#[test]
fn at_together_with_point_normal_or_curvature() {
    let shape = "[object.shape]\ntype = \"circle\"\nradius = 0.02\n";
    for key in ["point = [0.02, 0]", "normal = 0", "curvature = 100"] {
        let text = with_object(shape).replacen(
            "point = [0.02, 0]\nnormal = 0\ncurvature = 100\n",
            &format!("{key}\nat = 0\n"),
            1,
        );
        let field = key.split(' ').next().unwrap();
        rejects(
            "both_at.toml",
            &text,
            &[&format!("finger[0].contact.{field}"), "give `at` or"],
        );
    }
}
