//! SVG arcs `A` in `[object.shape] type = "path"` against closed forms: a circular arc is an
//! exact circular piece, an elliptical arc an exact elliptical piece (point, outward normal and
//! curvature to 1e-12 of the perimeter and 1e-12 relative: the contract), rotated or not,
//! with either flag, radii scaled up where they are too small; and the other commands
//! (relative, `H`/`V`, `S`/`T`) give the path kurbo's parser gives.

use graspopt::math::geometry::{wrap_angle, Vec2};
use graspopt::mechanics::shape::{Location, Outline, ShapeSpec, Surface};
use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI, TAU};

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
        (o.perimeter() - perimeter).abs() <= 1e-13 * perimeter,
        "{} vs {perimeter}",
        o.perimeter()
    );
    let area = 0.5 * PI * a * b;
    assert!((o.mass_properties().area - area).abs() <= 1e-13 * area);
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
            1e-12 * perimeter,
            1e-12,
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

/// `(x, y)` turned by `phi`.
fn turned(phi: f64, p: Vec2) -> Vec2 {
    let (s, c) = phi.sin_cos();
    Vec2::new(c * p.x - s * p.y, s * p.x + c * p.y)
}

#[test]
fn a_rotated_ellipse_of_two_arcs_is_the_ellipse_turned() {
    // The ellipse a = 0.03, b = 0.012 turned by 30°, as two half arcs between the ends of its
    // major axis: at every s the turned `ellipse` shape's point, normal and curvature.
    let (a, b, deg) = (0.03, 0.012, 30.0f64);
    let phi = deg.to_radians();
    let e = Outline::new(&ShapeSpec::Ellipse { semi_axes: [a, b] }).unwrap();
    let (p0, p1) = (
        turned(phi, Vec2::new(a, 0.0)),
        turned(phi, Vec2::new(-a, 0.0)),
    );
    let o = path(&format!(
        "M {} {} A {a} {b} {deg} 0 1 {} {} A {a} {b} {deg} 0 1 {} {} Z",
        p0.x, p0.y, p1.x, p1.y, p0.x, p0.y
    ));
    let perimeter = e.perimeter();
    assert!((o.perimeter() - perimeter).abs() <= 1e-13 * perimeter);
    let m = o.mass_properties();
    assert!((m.area - PI * a * b).abs() <= 1e-13 * PI * a * b);
    assert!(m.centroid.norm() <= 1e-15);
    let j = 0.25 * PI * a * b * (a * a + b * b);
    assert!((m.polar_inertia - j).abs() <= 1e-12 * j);
    assert!(o.corners().is_empty(), "{:?}", o.corners());
    for k in 0..2000 {
        let s = (k as f64 + 0.31) / 2000.0;
        let want = smooth(&e, s);
        check(
            &smooth(&o, s),
            turned(phi, want.point),
            want.normal + phi,
            want.curvature,
            1e-12 * perimeter,
            1e-12,
            &format!("s = {s}"),
        );
    }
}

#[test]
fn an_arc_through_the_vertex_has_curvature_a_over_b_squared() {
    // From θ = −π/4 to π/4 through (a, 0), closed by two lines through the centre.
    let (a, b) = (0.04, 0.01);
    let e = Outline::new(&ShapeSpec::Ellipse { semi_axes: [a, b] }).unwrap();
    let q = |t: f64| Vec2::new(a * t.cos(), b * t.sin());
    let (p0, p1) = (q(-FRAC_PI_4), q(FRAC_PI_4));
    let o = path(&format!(
        "M {} {} A {a} {b} 0 0 1 {} {} L 0 0 Z",
        p0.x, p0.y, p1.x, p1.y
    ));
    // The arc's half length is the ellipse's from s = 0 (at θ = 0) to θ = π/4: bisection on
    // the eccentric anomaly of the `ellipse` shape's points.
    let theta = |s: f64| {
        let p = smooth(&e, s).point;
        (p.y / b).atan2(p.x / a)
    };
    let (mut lo, mut hi) = (0.0, 0.25);
    for _ in 0..80 {
        let mid = 0.5 * (lo + hi);
        if theta(mid) < FRAC_PI_4 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let half = 0.5 * (lo + hi) * e.perimeter();
    assert!((o.perimeter() - (2.0 * half + 2.0 * (p0.norm()))).abs() <= 1e-13 * o.perimeter());
    check(
        &smooth(&o, half / o.perimeter()),
        Vec2::new(a, 0.0),
        0.0,
        a / (b * b),
        1e-12 * o.perimeter(),
        1e-12,
        "the vertex",
    );
}

#[test]
fn the_four_flag_choices_and_scaled_radii() {
    // From (a, 0) to (0, b) with radii a, b: the quarter about (0, 0) (large 0, sweep 1), the
    // three quarters about (0, 0) clockwise (1, 0), the quarter about (a, b) clockwise (0, 0)
    // and the three quarters about (a, b) (1, 1); each closed by the chord back.
    let (a, b) = (0.03, 0.02);
    let quarter = Outline::new(&ShapeSpec::Ellipse { semi_axes: [a, b] })
        .unwrap()
        .perimeter()
        / 4.0;
    let chord = (a * a + b * b).sqrt();
    for (large, sweep, centre, turns) in [
        (0, 1, Vec2::new(0.0, 0.0), 1.0),
        (1, 0, Vec2::new(0.0, 0.0), 3.0),
        (0, 0, Vec2::new(a, b), 1.0),
        (1, 1, Vec2::new(a, b), 3.0),
    ] {
        let o = path(&format!("M {a} 0 A {a} {b} 0 {large} {sweep} 0 {b} Z"));
        let want = turns * quarter + chord;
        assert!(
            (o.perimeter() - want).abs() <= 1e-13 * want,
            "flags {large} {sweep}: {} vs {want}",
            o.perimeter()
        );
        // Every point of the arc lies on the ellipse about `centre`, with the outward normal
        // along the gradient of (x/a)² + (y/b)² and a positive curvature (the region between an
        // arc and its chord is inside its ellipse). Clockwise data (sweep 0 here) is traversed
        // backwards from its first point: the chord first, then the arc.
        let arc = turns * quarter / o.perimeter();
        let from = if sweep == 1 { 0.0 } else { 1.0 - arc };
        for k in 1..200 {
            let s = from + arc * k as f64 / 200.0;
            let c = smooth(&o, s);
            let d = c.point - centre;
            let on = (d.x / a).powi(2) + (d.y / b).powi(2);
            assert!(
                (on - 1.0).abs() <= 1e-13,
                "flags {large} {sweep} s {s}: {on}"
            );
            let g = Vec2::new(d.x / (a * a), d.y / (b * b)).normalize();
            assert!((c.n - g).norm() <= 1e-12, "flags {large} {sweep}");
            let t = (d.y / b).atan2(d.x / a);
            let k = a * b / (a * a * t.sin().powi(2) + b * b * t.cos().powi(2)).powf(1.5);
            assert!(
                (c.curvature - k).abs() <= 1e-12 * k,
                "flags {large} {sweep}"
            );
        }
    }
    // Radii too small to reach the end point are scaled up (SVG F.6.6): 0.01 × 0.005 over a
    // chord of 0.1 becomes the half ellipse 0.05 × 0.025 about (0.05, 0).
    let o = path("M 0 0 A 0.01 0.005 0 0 1 0.1 0 Z");
    let half = Outline::new(&ShapeSpec::Ellipse {
        semi_axes: [0.05, 0.025],
    })
    .unwrap()
    .perimeter()
        / 2.0;
    assert!((o.perimeter() - (half + 0.1)).abs() <= 1e-13 * (half + 0.1));
    let area = 0.5 * PI * 0.05 * 0.025;
    assert!((o.mass_properties().area - area).abs() <= 1e-13 * area);
    // A radius of 5 µm is an arc, not a straight line (kurbo took radii up to 1e-5 for lines).
    let r = 5e-6;
    let o = path(&format!("M 0 0 A {r} {} 0 0 1 {} 0 Z", 2.0 * r, 2.0 * r));
    let want = Outline::new(&ShapeSpec::Ellipse {
        semi_axes: [r, 2.0 * r],
    })
    .unwrap()
    .perimeter()
        / 2.0
        + 2.0 * r;
    assert!((o.perimeter() - want).abs() <= 1e-13 * want);
}
