//! SVG arcs `A` in `[object.shape] type = "path"` against closed forms: a circular arc is an
//! exact circular piece (point, outward normal and curvature to 1e-12 of the perimeter), an
//! elliptical arc is followed within 1e-9 of the perimeter in point and normal angle and 1e-9
//! relative in curvature, and the other commands (relative, `H`/`V`, `S`/`T`) give the path
//! kurbo's parser gives.

use graspopt::geometry::{wrap_angle, Vec2};
use graspopt::shape::{Location, Outline, ShapeSpec, Surface};
use std::f64::consts::{FRAC_PI_2, PI, TAU};

fn path(svg: &str) -> Outline {
    Outline::new(&ShapeSpec::Path { svg: svg.into() }).unwrap()
}

fn smooth(o: &Outline, s: f64) -> Surface {
    match o.at(s) {
        Location::Smooth(c) => c,
        Location::Corner { .. } => panic!("corner at s = {s}"),
    }
}

/// Compares a surface point with the expected point, normal angle and curvature.
fn check(c: &Surface, p: Vec2, normal: f64, kappa: f64, tol_p: f64, tol_k: f64, at: &str) {
    assert!(
        (c.point - p).norm() <= tol_p,
        "{at}: point {:?} vs {p:?}",
        c.point
    );
    assert!(
        wrap_angle(c.normal - normal).abs() <= tol_p,
        "{at}: normal {} vs {normal}",
        c.normal
    );
    assert!(
        (c.curvature - kappa).abs() <= tol_k * kappa.abs().max(1.0),
        "{at}: curvature {} vs {kappa}",
        c.curvature
    );
}

#[test]
fn a_circle_of_two_arcs_is_the_circle() {
    let r = 0.05;
    let o = path("M 0.05 0 A 0.05 0.05 0 0 1 -0.05 0 A 0.05 0.05 0 0 1 0.05 0 Z");
    let perimeter = TAU * r;
    assert!((o.perimeter() - perimeter).abs() <= 1e-12 * perimeter);
    assert!((o.mass_properties().area - PI * r * r).abs() <= 1e-12 * PI * r * r);
    for k in 0..1000 {
        let s = k as f64 / 1000.0 + 1.234e-4;
        let a = TAU * s;
        let p = Vec2::new(a.cos(), a.sin()) * r;
        check(
            &smooth(&o, s),
            p,
            a,
            1.0 / r,
            1e-12 * perimeter,
            1e-12,
            &format!("s = {s}"),
        );
    }
}

#[test]
fn a_stadium_of_lines_and_arcs_against_its_closed_form() {
    // Straight edges 0.04 long at y = ±0.01, half circles of radius 0.01 at both ends.
    let (l, r) = (0.04, 0.01);
    let o = path(
        "M 0 -0.01 L 0.04 -0.01 A 0.01 0.01 0 0 1 0.04 0.01 L 0 0.01 a 0.01 0.01 0 0 1 0 -0.02 Z",
    );
    let perimeter = 2.0 * l + TAU * r;
    assert!((o.perimeter() - perimeter).abs() <= 1e-12 * perimeter);
    let area = 2.0 * r * l + PI * r * r;
    assert!((o.mass_properties().area - area).abs() <= 1e-12 * area);
    // No corner anywhere: the arcs are tangent to the lines.
    for k in 0..2000 {
        let s = (k as f64 + 0.5) / 2000.0;
        let sigma = s * perimeter;
        let (p, n, kappa) = if sigma < l {
            (Vec2::new(sigma, -r), -FRAC_PI_2, 0.0)
        } else if sigma < l + PI * r {
            let t = -FRAC_PI_2 + (sigma - l) / r;
            (Vec2::new(l + r * t.cos(), r * t.sin()), t, 1.0 / r)
        } else if sigma < 2.0 * l + PI * r {
            (Vec2::new(l - (sigma - l - PI * r), r), FRAC_PI_2, 0.0)
        } else {
            let t = FRAC_PI_2 + (sigma - 2.0 * l - PI * r) / r;
            (Vec2::new(r * t.cos(), r * t.sin()), t, 1.0 / r)
        };
        check(
            &smooth(&o, s),
            p,
            n,
            kappa,
            1e-12 * perimeter,
            1e-12,
            &format!("s = {s}"),
        );
    }
}

#[test]
fn an_elliptical_arc_follows_the_ellipse() {
    // The upper half of the ellipse a = 0.03, b = 0.02, closed by its major axis.
    let (a, b) = (0.03, 0.02);
    let o = path("M 0.03 0 A 0.03 0.02 0 0 1 -0.03 0 Z");
    let e = Outline::new(&ShapeSpec::Ellipse { semi_axes: [a, b] }).unwrap();
    let half = 0.5 * e.perimeter();
    let perimeter = half + 2.0 * a;
    assert!(
        (o.perimeter() - perimeter).abs() <= 1e-9 * perimeter,
        "{} vs {perimeter}",
        o.perimeter()
    );
    let area = 0.5 * PI * a * b;
    assert!((o.mass_properties().area - area).abs() <= 1e-9 * area);
    for k in 1..1000 {
        // Points on the arc, away from its two corners with the axis.
        let sigma = half * k as f64 / 1000.0;
        let c = smooth(&o, sigma / o.perimeter());
        let want = smooth(&e, sigma / e.perimeter());
        check(
            &c,
            want.point,
            want.normal,
            want.curvature,
            1e-9 * perimeter,
            1e-9,
            &format!("σ = {sigma}"),
        );
    }
}

#[test]
fn relative_and_shorthand_commands_give_kurbos_path() {
    use kurbo::{ParamCurveArclen, Shape};
    let data = "m 0 0 h 0.04 v 0.01 c 0.005 0 0.01 0.005 0.01 0.01 s -0.005 0.01 -0.01 0.01 \
                q -0.01 0.005 -0.02 0 t -0.02 0 L 0 0.02 V 0.005 H 0.001 Z";
    let o = path(data);
    let bez = kurbo::BezPath::from_svg(data).unwrap();
    let arclen: f64 = bez.segments().map(|s| s.arclen(1e-14)).sum();
    assert!(
        (o.perimeter() - arclen).abs() <= 1e-12 * arclen,
        "{} vs {arclen}",
        o.perimeter()
    );
    let area = bez.area().abs();
    assert!((o.mass_properties().area - area).abs() <= 1e-13 * area);
}
