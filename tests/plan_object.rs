//! `[object.shape]` and `density` through the scenario layer: the outline is built once at
//! validation; mass = density × area (also for a swept density, per point), `com` defaults to
//! the shape's centroid and an explicit `com` wins.

use graspopt::mechanics::shape::{Outline, ShapeSpec};
use graspopt::scenario::{Param, Scenario};

const BASE: &str = include_str!("../scenarios/paper_ex1_sliding.toml");

fn with_object(object: &str) -> String {
    let (head, fingers) = BASE.split_at(BASE.find("[[finger]]").unwrap());
    format!("{head}{object}\n{fingers}")
}

#[test]
fn density_gives_mass_and_the_centroid_is_the_default_com() {
    // An L-shaped plate, off-centre: its centroid is not the origin.
    let vertices = [
        [0.0, 0.0],
        [0.04, 0.0],
        [0.04, 0.01],
        [0.01, 0.01],
        [0.01, 0.03],
        [0.0, 0.03],
    ];
    let text = with_object(
        "[object]\ndensity = 2.5\n[object.shape]\ntype = \"polygon\"\n\
         vertices = [[0, 0], [0.04, 0], [0.04, 0.01], [0.01, 0.01], [0.01, 0.03], [0, 0.03]]\n",
    );
    let s = Scenario::from_toml(&text).unwrap();
    let area = 0.04 * 0.01 + 0.01 * 0.02;
    let Param::Const(mass) = s.object.mass else {
        panic!("a constant density gives a constant mass")
    };
    assert!((mass - 2.5 * area).abs() < 1e-15, "{mass}");
    // The centroid of the L in closed form: the two rectangles' centroids weighted by area.
    let cx = (0.0004 * 0.02 + 0.0002 * 0.005) / area;
    let cy = (0.0004 * 0.005 + 0.0002 * 0.02) / area;
    let [Param::Const(x), Param::Const(y)] = s.object.com else {
        panic!("constant com")
    };
    assert!((x - cx).abs() < 1e-15 && (y - cy).abs() < 1e-15, "{x} {y}");
    // The outline is the one `Outline::new` builds from the same numbers.
    let expected = Outline::new(&ShapeSpec::Polygon {
        vertices: vertices.to_vec(),
        corner_radius: 0.0,
    })
    .unwrap();
    assert_eq!(*s.object.shape.as_ref().unwrap().outline, expected);

    // An explicit com wins; density 0 means no mass.
    let text = with_object(
        "[object]\ndensity = 0\ncom = [0.001, 0.002]\n[object.shape]\ntype = \"circle\"\nradius = 0.02\n",
    );
    let s = Scenario::from_toml(&text).unwrap();
    assert_eq!(s.object.mass, Param::Const(0.0));
    assert_eq!(s.object.com, [Param::Const(0.001), Param::Const(0.002)]);
    // Without density the mass is `mass` (0 by default) and the com the centroid (origin).
    let text = with_object("[object.shape]\ntype = \"circle\"\nradius = 0.02\n");
    let s = Scenario::from_toml(&text).unwrap();
    assert_eq!(s.object.mass, Param::Const(0.0));
    assert_eq!(s.object.density, None);
}

#[test]
fn a_swept_density_gives_the_mass_at_each_point() {
    let text = with_object(
        "[object]\ndensity = \"rho\"\n[object.shape]\ntype = \"ellipse\"\nsemi_axes = [0.02, 0.01]\n",
    ) + "[sweep]\nrho = { values = [0, 1000, 2700] }\n";
    let s = Scenario::from_toml(&text).unwrap();
    let area = s.object.shape.as_ref().unwrap().mass_properties().area;
    assert!((area - std::f64::consts::PI * 0.02 * 0.01).abs() < 1e-15);
    let program = s.compile();
    let mut g = program.grasp();
    let mut vars = vec![0.0];
    for (index, rho) in [0.0, 1000.0, 2700.0].into_iter().enumerate() {
        s.grid.point(index as u64, &mut vars);
        // The point may fail a later rule; the mass is written before any of them.
        let _ = program.instantiate(&s, &vars, &mut g);
        assert_eq!(g.object.mass, rho * area, "point {index}");
    }
}
