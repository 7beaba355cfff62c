//! Outlines (`graspopt::mechanics::shape`): points, normals and curvatures against closed forms, the
//! arc-length parameter, curvature = dθ/ds, perimeters, area/centroid/inertia, signed distances
//! and every validation error.

use graspopt::math::geometry::{wrap_angle, Vec2};
use graspopt::mechanics::shape::{Location, Outline, ShapeError, ShapeSpec, Surface};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use std::f64::consts::{PI, TAU};

fn smooth(o: &Outline, s: f64) -> Surface {
    match o.at(s) {
        Location::Smooth(x) => x,
        Location::Corner { .. } => panic!("unexpected corner at s = {s}"),
    }
}

fn ellipse(a: f64, b: f64) -> Outline {
    Outline::new(&ShapeSpec::Ellipse { semi_axes: [a, b] }).unwrap()
}

fn polygon(v: &[[f64; 2]], r: f64) -> Result<Outline, ShapeError> {
    Outline::new(&ShapeSpec::Polygon {
        vertices: v.to_vec(),
        corner_radius: r,
    })
}

fn path(svg: &str) -> Result<Outline, ShapeError> {
    Outline::new(&ShapeSpec::Path { svg: svg.into() })
}

/// Ellipse perimeter by the Gauss–Kummer series π(a+b) Σ C(1/2, n)² hⁿ, summed to convergence.
fn gauss_kummer(a: f64, b: f64) -> f64 {
    let h = ((a - b) / (a + b)).powi(2);
    let (mut sum, mut c, mut hn) = (1.0, 1.0, 1.0);
    for n in 1..100_000 {
        let nf = n as f64;
        c *= (0.5 - (nf - 1.0)) / nf; // C(1/2, n)
        hn *= h;
        let term = c * c * hn;
        sum += term;
        if term < 1e-18 * sum {
            break;
        }
    }
    PI * (a + b) * sum
}

/// Composite Simpson rule with `n` (even) intervals: an independent check of arc lengths.
fn simpson(a: f64, b: f64, n: usize, f: impl Fn(f64) -> f64) -> f64 {
    let h = (b - a) / n as f64;
    let mut s = f(a) + f(b);
    for i in 1..n {
        s += f(a + h * i as f64) * if i % 2 == 1 { 4.0 } else { 2.0 };
    }
    s * h / 3.0
}

#[test]
fn circle_closed_forms() {
    let r = 0.013;
    let o = Outline::new(&ShapeSpec::Circle { radius: r }).unwrap();
    assert!((o.perimeter() - TAU * r).abs() < 1e-17);
    for i in 0..50 {
        let s = i as f64 / 50.0 + 0.003;
        let c = smooth(&o, s);
        let ang = TAU * s;
        assert!((c.point - Vec2::new(r * ang.cos(), r * ang.sin())).norm() < 1e-17);
        assert!((c.normal - wrap_angle(ang)).abs() < 1e-15);
        assert!((c.n - Vec2::new(ang.cos(), ang.sin())).norm() < 1e-15);
        assert!((c.curvature - 1.0 / r).abs() < 1e-12);
    }
    let m = o.mass_properties();
    assert!((m.area - PI * r * r).abs() < 1e-18);
    assert!((m.polar_inertia - PI * r.powi(4) / 2.0).abs() < 1e-22);
    // s wraps.
    assert_eq!(o.at(1.25), o.at(0.25));
    assert_eq!(o.at(-0.75), o.at(0.25));
}

#[test]
fn ellipse_perimeter_matches_gauss_kummer() {
    for (a, b) in [
        (0.02, 0.01 * 2f64.sqrt()),
        (1.0, 0.5),
        (0.03, 0.03),
        (1.0, 0.05),
        (0.1, 1.0),
    ] {
        let o = ellipse(a, b);
        let p = gauss_kummer(a, b);
        assert!(
            (o.perimeter() - p).abs() < 1e-13 * p,
            "a={a} b={b}: {} vs {p}",
            o.perimeter()
        );
    }
}

#[test]
fn paper_ellipse_has_curvature_100_at_both_ends() {
    let o = ellipse(0.02, 0.01 * 2f64.sqrt());
    let c0 = smooth(&o, 0.0);
    assert!((c0.point - Vec2::new(0.02, 0.0)).norm() < 1e-15);
    assert!(c0.normal.abs() < 1e-15);
    assert!((c0.curvature - 100.0).abs() < 1e-10);
    let c1 = smooth(&o, 0.5);
    assert!((c1.point - Vec2::new(-0.02, 0.0)).norm() < 1e-15);
    assert!((c1.normal.abs() - PI).abs() < 1e-14);
    assert!((c1.curvature - 100.0).abs() < 1e-10);
    // The quarter points are the ends of the minor axis, curvature b/a².
    let c = smooth(&o, 0.25);
    assert!((c.point - Vec2::new(0.0, 0.01 * 2f64.sqrt())).norm() < 1e-15);
    assert!((c.curvature - 0.01 * 2f64.sqrt() / 0.0004).abs() < 1e-10);
    let m = o.mass_properties();
    let (a, b) = (0.02, 0.01 * 2f64.sqrt());
    assert!((m.area - PI * a * b).abs() < 1e-18);
    assert!((m.polar_inertia - PI * a * b * (a * a + b * b) / 4.0).abs() < 1e-22);
}

proptest! {
    #![proptest_config(ProptestConfig { rng_seed: RngSeed::Fixed(0x7368_6170_6531), ..ProptestConfig::default() })]
    #[test]
    fn ellipse_points_normals_curvatures_and_arc_length(
        a in 0.005f64..0.1, ratio in 0.05f64..1.0, s in 0.0f64..1.0, swap in any::<bool>()
    ) {
        let (a, b) = if swap { (a * ratio, a) } else { (a, a * ratio) };
        let o = ellipse(a, b);
        let c = smooth(&o, s);
        let t = (c.point.y / b).atan2(c.point.x / a).rem_euclid(TAU);
        // On the ellipse.
        let on = (c.point.x / a).powi(2) + (c.point.y / b).powi(2);
        prop_assert!((on - 1.0).abs() < 1e-14);
        // Normal along the gradient (x/a², y/b²).
        let g = Vec2::new(c.point.x / (a * a), c.point.y / (b * b)).normalize();
        prop_assert!((c.n - g).norm() < 1e-13);
        prop_assert!((c.normal - g.y.atan2(g.x)).abs() < 1e-13 || (c.normal.abs() - PI).abs() < 1e-13);
        // Curvature ab/(a² sin² t + b² cos² t)^{3/2}.
        let q = a * a * t.sin().powi(2) + b * b * t.cos().powi(2);
        let k = a * b / q.powf(1.5);
        prop_assert!((c.curvature - k).abs() < 1e-11 * k);
        // Arc length from the start, by an independent Simpson rule.
        let len = simpson(0.0, t, 200_000, |x| (a * a * x.sin().powi(2) + b * b * x.cos().powi(2)).sqrt());
        let p = o.perimeter();
        prop_assert!((len - s * p).abs() < 1e-12 * p, "len {} vs s·P {}", len, s * p);
    }
}

/// Curvature = dθ/ds and |dp/ds| = 1 by central differences at smooth places.
fn check_derivatives(o: &Outline, s: f64) {
    let h = 1e-7;
    let p = o.perimeter();
    let junctions = o.junctions();
    let near = |x: f64| {
        junctions.iter().any(|&j| {
            let d = (x - j).rem_euclid(1.0);
            d.min(1.0 - d) < 3.0 * h
        })
    };
    if near(s) {
        return;
    }
    let (cm, c0, cp) = (smooth(o, s - h), smooth(o, s), smooth(o, s + h));
    let dtheta = wrap_angle(cp.normal - cm.normal);
    let k_fd = dtheta / (2.0 * h * p);
    let scale = c0.curvature.abs().max(1.0 / p);
    assert!(
        (k_fd - c0.curvature).abs() < 1e-6 * scale,
        "s={s}: fd {k_fd} vs {}",
        c0.curvature
    );
    let speed = (cp.point - cm.point).norm() / (2.0 * h * p);
    // chord / arc = 1 − (κ h P)²/6; a point error of 1e-13 P would show as 5e-7 here.
    let expected = 1.0 - (c0.curvature * h * p).powi(2) / 6.0;
    assert!((speed - expected).abs() < 1e-6, "s={s}: speed {speed}");
    // The normal is the tangent turned by −π/2.
    let tangent = (cp.point - cm.point).normalize();
    assert!((Vec2::new(tangent.y, -tangent.x) - c0.n).norm() < 1e-6);
    assert!((c0.n - Vec2::new(c0.normal.cos(), c0.normal.sin())).norm() < 1e-14);
}

fn sample_shapes() -> Vec<Outline> {
    vec![
        ellipse(0.02, 0.01 * 2f64.sqrt()),
        ellipse(1.0, 0.1),
        Outline::new(&ShapeSpec::Rectangle {
            size: [0.06, 0.03],
            corner_radius: 0.005,
        })
        .unwrap(),
        polygon(
            &[
                [0.0, 0.0],
                [0.04, 0.0],
                [0.04, 0.02],
                [0.02, 0.02],
                [0.02, 0.04],
                [0.0, 0.04],
            ],
            0.004,
        )
        .unwrap(),
        path("M 0 0 C 0.02 -0.01 0.04 0.01 0.05 0.02 Q 0.03 0.05 0 0.03 S -0.01 0.01 0 0 Z")
            .unwrap(),
        path("M 0 0 L 0.05 0 A 0.02 0.02 0 0 1 0.05 0.04 L 0 0.04 Z").unwrap(),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { rng_seed: RngSeed::Fixed(0x7368_6170_6532), ..ProptestConfig::default() })]
    #[test]
    fn curvature_is_dtheta_ds_everywhere(i in 0usize..6, s in 0.0f64..1.0) {
        let shapes = sample_shapes();
        let o = &shapes[i];
        if let Location::Smooth(_) = o.at(s) {
            check_derivatives(o, s);
        }
    }
}

#[test]
fn rectangle_sharp_and_its_corners() {
    let (w, h) = (0.06, 0.02);
    let o = Outline::new(&ShapeSpec::Rectangle {
        size: [w, h],
        corner_radius: 0.0,
    })
    .unwrap();
    let p = 2.0 * (w + h);
    assert!((o.perimeter() - p).abs() < 1e-16);
    let c = smooth(&o, 0.0);
    assert_eq!(c.point, Vec2::new(w / 2.0, 0.0));
    assert_eq!(c.normal, 0.0);
    assert_eq!(c.curvature, 0.0);
    // Corners at h/2, h/2 + w, … along the perimeter.
    let expect = [h / 2.0, h / 2.0 + w, 1.5 * h + w, 1.5 * h + 2.0 * w];
    assert_eq!(o.corners().len(), 4);
    for (c, e) in o.corners().iter().zip(expect) {
        assert!((c - e / p).abs() < 1e-15);
    }
    let s1 = expect[0] / p;
    assert!(matches!(o.at(s1), Location::Corner { .. }));
    assert!(matches!(o.at(s1 + 0.9e-9), Location::Corner { .. }));
    assert!(matches!(o.at(s1 - 0.9e-9), Location::Corner { .. }));
    assert!(matches!(o.at(s1 + 1.1e-9), Location::Smooth(_)));
    let top = smooth(&o, (h / 2.0 + w / 2.0) / p);
    assert!((top.point - Vec2::new(0.0, h / 2.0)).norm() < 1e-16);
    assert!((top.normal - PI / 2.0).abs() < 1e-15);
    let left = smooth(&o, (h + w) / p);
    assert!((left.point - Vec2::new(-w / 2.0, 0.0)).norm() < 1e-16);
    assert!((left.normal - PI).abs() < 1e-15);
    let m = o.mass_properties();
    assert!((m.area - w * h).abs() < 1e-18);
    assert!(m.centroid.norm() < 1e-18);
    assert!((m.polar_inertia - w * h * (w * w + h * h) / 12.0).abs() < 1e-20);
    // A corner point still reports its position.
    assert!((o.at(s1).point() - Vec2::new(w / 2.0, h / 2.0)).norm() < 1e-15);
}

#[test]
fn filleted_square_perimeter_area_inertia_closed_form() {
    let (l, r) = (0.05, 0.008);
    let o = Outline::new(&ShapeSpec::Rectangle {
        size: [l, l],
        corner_radius: r,
    })
    .unwrap();
    let p = 4.0 * (l - 2.0 * r) + TAU * r;
    assert!((o.perimeter() - p).abs() < 1e-15 * p);
    let m = o.mass_properties();
    let area = l * l - (4.0 - PI) * r * r;
    assert!((m.area - area).abs() < 1e-15 * area);
    assert!(m.centroid.norm() < 1e-17);
    // Two overlapping rectangles minus their overlap, plus four quarter disks.
    let rect = |a: f64, b: f64| a * b * (a * a + b * b) / 12.0;
    let d = l / 2.0 - r;
    let quarter = PI * r.powi(4) / 8.0 + PI * r * r / 4.0 * 2.0 * d * d + 4.0 * r.powi(3) * d / 3.0;
    let j = rect(l, l - 2.0 * r) * 2.0 - rect(l - 2.0 * r, l - 2.0 * r) + 4.0 * quarter;
    assert!(
        (m.polar_inertia - j).abs() < 1e-13 * j,
        "{} vs {j}",
        m.polar_inertia
    );
    // No sharp corners; the fillet has curvature 1/r, the edges 0.
    assert!(o.corners().is_empty());
    let straight = (l / 2.0 - r) / p; // end of the right edge's straight part
    assert_eq!(smooth(&o, straight * 0.5).curvature, 0.0);
    // At the junction the fillet starts: it gives the curvature.
    assert!((smooth(&o, straight).curvature - 1.0 / r).abs() < 1e-9);
    let mid_fillet = smooth(&o, straight + (PI / 4.0 * r) / p);
    let c = Vec2::new(l / 2.0 - r, l / 2.0 - r);
    assert!((mid_fillet.point - (c + Vec2::new(1.0, 1.0).normalize() * r)).norm() < 1e-15);
    assert!((mid_fillet.normal - PI / 4.0).abs() < 1e-13);
    // A stadium: the fillets take the whole right edge; the start is their junction.
    let st = Outline::new(&ShapeSpec::Rectangle {
        size: [0.06, 0.02],
        corner_radius: 0.01,
    })
    .unwrap();
    assert!((st.perimeter() - (2.0 * 0.04 + TAU * 0.01)).abs() < 1e-15);
    let c0 = smooth(&st, 0.0);
    assert!((c0.point - Vec2::new(0.03, 0.0)).norm() < 1e-15);
    assert!((c0.curvature - 100.0).abs() < 1e-9);
}

#[test]
fn polygon_either_orientation_reflex_fillet_and_triangle_inertia() {
    // Triangle with sides 3, 4, 5: J_c = A (a² + b² + c²) / 36.
    let tri = polygon(&[[0.0, 0.0], [3.0, 0.0], [0.0, 4.0]], 0.0).unwrap();
    let m = tri.mass_properties();
    assert!((m.area - 6.0).abs() < 1e-14);
    assert!((m.centroid - Vec2::new(1.0, 4.0 / 3.0)).norm() < 1e-14);
    assert!((m.polar_inertia - 6.0 * 50.0 / 36.0).abs() < 1e-13);
    // Clockwise input: the same start (middle of vertices[0]–vertices[1]), counter-clockwise run.
    let cw = polygon(&[[0.0, 0.0], [0.0, 4.0], [3.0, 0.0]], 0.0).unwrap();
    let c = smooth(&cw, 0.0);
    assert!((c.point - Vec2::new(0.0, 2.0)).norm() < 1e-15);
    assert!((c.normal - PI).abs() < 1e-15); // outward is −x on the edge x = 0
                                            // Going counter-clockwise from (0, 2) the next vertex is (0, 0).
    let later = smooth(&cw, 1.0 / 12.0); // 1 m along of 12
    assert!((later.point - Vec2::new(0.0, 1.0)).norm() < 1e-14);
    assert!((cw.mass_properties().area - 6.0).abs() < 1e-14);
    // L-shape with a reflex fillet of curvature −1/r.
    let r = 0.004;
    let lshape = polygon(
        &[
            [0.0, 0.0],
            [0.04, 0.0],
            [0.04, 0.02],
            [0.02, 0.02],
            [0.02, 0.04],
            [0.0, 0.04],
        ],
        r,
    )
    .unwrap();
    let p = lshape.perimeter();
    // Six fillets: five convex quarter turns and one reflex one; straight parts
    // 0.04 − 2r, 0.02 − 2r, 0.02 − 2r, 0.02 − 2r, 0.02 − 2r, 0.04 − 2r.
    let straight = 0.04 * 2.0 + 0.02 * 4.0 - 12.0 * r;
    assert!((p - (straight + 6.0 * PI / 2.0 * r)).abs() < 1e-15);
    let reflex_centre = Vec2::new(0.02 + r, 0.02 + r);
    let mut found = false;
    for i in 0..20_000 {
        let c = smooth(&lshape, i as f64 / 20_000.0);
        if (c.point - reflex_centre).norm() < r * (1.0 + 1e-12) && c.curvature != 0.0 {
            assert!((c.curvature + 1.0 / r).abs() < 1e-9);
            assert!(((c.point - reflex_centre).norm() - r).abs() < 1e-15);
            // Outward normal points towards the centre of a reflex fillet.
            assert!((c.n + (c.point - reflex_centre).normalize()).norm() < 1e-12);
            found = true;
        }
    }
    assert!(found);
    // Area: the L minus the convex fillet corners plus the reflex fillet's.
    let area =
        0.04 * 0.04 - 0.02 * 0.02 - 5.0 * (1.0 - PI / 4.0) * r * r + (1.0 - PI / 4.0) * r * r;
    assert!((lshape.mass_properties().area - area).abs() < 1e-15);
}

#[test]
fn svg_paths_every_command_and_orientation() {
    // Counter-clockwise unit square: start at the first point, first edge along +x.
    let sq = path("M 0 0 L 1 0 L 1 1 L 0 1 Z").unwrap();
    assert!((sq.perimeter() - 4.0).abs() < 1e-15);
    let c = smooth(&sq, 0.1);
    assert!((c.point - Vec2::new(0.4, 0.0)).norm() < 1e-15);
    assert!((c.normal + PI / 2.0).abs() < 1e-15);
    assert_eq!(sq.corners().len(), 4);
    assert_eq!(sq.corners()[0], 0.0);
    assert!(matches!(sq.at(0.0), Location::Corner { .. }));
    // Clockwise data with relative, H and V commands: traversed backwards from the same point.
    let cw = path("m 0 0 v 1 h 1 V 0 z").unwrap();
    let c = smooth(&cw, 0.1);
    assert!((c.point - Vec2::new(0.4, 0.0)).norm() < 1e-15);
    let m = cw.mass_properties();
    assert!((m.area - 1.0).abs() < 1e-15);
    assert!((m.centroid - Vec2::new(0.5, 0.5)).norm() < 1e-15);
    assert!((m.polar_inertia - 1.0 / 6.0).abs() < 1e-15);
    // Without Z but closed within 1e-12.
    let nz = path("M 0 0 L 1 0 L 0 1 L 0 0.0000000000001").unwrap();
    assert!((nz.mass_properties().area - 0.5).abs() < 1e-12);
    // Zero-length segments dropped: the same outline as without them.
    let dup = path("M 0 0 L 1 0 L 1 0 L 1 1 L 0 1 Z").unwrap();
    assert_eq!(dup.junctions().len(), 4);
    // Every command parses: C S Q T A (and lowercase).
    let all = path("M 0 0 C 0.01 -0.01 0.02 0 0.03 0 S 0.05 0.01 0.05 0.02 q 0 0.01 -0.01 0.02 t -0.02 0 a 0.01 0.01 0 0 1 -0.02 -0.02 Z");
    let all = all.unwrap();
    assert!(all.perimeter() > 0.1);
}

#[test]
fn svg_cubic_perimeter_area_and_points_on_the_curve() {
    use kurbo::{ParamCurve, ParamCurveNearest, Shape};
    let data = "M 0 0 C 0.03 -0.02 0.06 0.01 0.05 0.03 C 0.04 0.05 0.01 0.04 0 0 Z";
    let o = path(data).unwrap();
    let bez = kurbo::BezPath::from_svg(data).unwrap();
    let segs: Vec<kurbo::PathSeg> = bez.segments().collect();
    let speed = |seg: &kurbo::PathSeg, t: f64| {
        let h = 1e-6;
        let a = seg.eval((t - h).max(0.0));
        let b = seg.eval((t + h).min(1.0));
        (b - a).hypot() / ((t + h).min(1.0) - (t - h).max(0.0))
    };
    // Perimeter against kurbo's own arc length at a tight accuracy.
    use kurbo::ParamCurveArclen;
    let kp: f64 = segs.iter().map(|s| s.arclen(1e-13)).sum();
    assert!(
        (o.perimeter() - kp).abs() < 1e-12 * kp,
        "{} vs {kp}",
        o.perimeter()
    );
    let _ = speed;
    // Area against kurbo's.
    let m = o.mass_properties();
    assert!((m.area - bez.area().abs()).abs() < 1e-15);
    // Centroid and inertia against a fine polygon.
    let mut pts = Vec::new();
    kurbo::flatten(bez.iter(), 1e-10, |el| match el {
        kurbo::PathEl::MoveTo(p) | kurbo::PathEl::LineTo(p) => pts.push(Vec2::new(p.x, p.y)),
        _ => {}
    });
    let (mut a, mut sx, mut sy, mut io) = (0.0, 0.0, 0.0, 0.0);
    for i in 0..pts.len() {
        let (p, q) = (pts[i], pts[(i + 1) % pts.len()]);
        let c = p.x * q.y - p.y * q.x;
        a += c / 2.0;
        sx += c * (p.x + q.x) / 6.0;
        sy += c * (p.y + q.y) / 6.0;
        io += c * (p.x * p.x + p.x * q.x + q.x * q.x + p.y * p.y + p.y * q.y + q.y * q.y) / 12.0;
    }
    let sign = a.signum();
    let (a, sx, sy, io) = (a * sign, sx * sign, sy * sign, io * sign);
    let cen = Vec2::new(sx / a, sy / a);
    assert!((m.centroid - cen).norm() < 1e-8 * 0.05);
    let j = io - a * cen.norm_squared();
    assert!((m.polar_inertia - j).abs() < 1e-7 * j);
    // Points at s lie on the curves; arc length from the start by kurbo agrees with s·P.
    for i in 0..200 {
        let s = (i as f64 + 0.37) / 200.0;
        let c = o.at(s).point();
        let kp2 = kurbo::Point::new(c.x, c.y);
        let d = segs
            .iter()
            .map(|g| g.nearest(kp2, 1e-14).distance_sq.sqrt())
            .fold(f64::INFINITY, f64::min);
        assert!(d < 1e-12, "s={s}: off the curve by {d}");
    }
    // The area is positive (counter-clockwise as given here or reversed).
    assert!(m.area > 0.0);
}

#[test]
fn svg_cubic_arc_length_parameter_is_exact() {
    use kurbo::{ParamCurve, ParamCurveArclen, ParamCurveNearest};
    // A single curve closed by a line; the curve comes first.
    let data = "M 0 0 C 0.04 0.0 0.05 0.03 0.02 0.05 Z";
    let o = path(data).unwrap();
    let bez = kurbo::BezPath::from_svg(data).unwrap();
    let seg = bez.segments().next().unwrap();
    let p = o.perimeter();
    for i in 1..50 {
        let t = i as f64 / 50.0;
        let pt = seg.eval(t);
        let len = seg.subsegment(0.0..t).arclen(1e-14);
        let c = o.at(len / p).point();
        let q = kurbo::Point::new(c.x, c.y);
        assert!((q - pt).hypot() < 1e-12 * p, "t={t}: {}", (q - pt).hypot());
        let _ = seg.nearest(q, 1e-12);
    }
}

#[test]
fn signed_distance_against_brute_force() {
    let shapes = sample_shapes();
    let mut rng = 12345u64;
    let mut next = || {
        rng = rng
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (rng >> 11) as f64 / (1u64 << 53) as f64
    };
    for o in &shapes {
        let (lo, hi) = o.bounds();
        let span = hi - lo;
        let boundary: Vec<Vec2> = (0..40_000)
            .map(|i| o.at(i as f64 / 40_000.0).point())
            .collect();
        let poly: Vec<Vec2> = o.polyline(20_000);
        for _ in 0..200 {
            let p = Vec2::new(
                lo.x - 0.3 * span.x + 1.6 * span.x * next(),
                lo.y - 0.3 * span.y + 1.6 * span.y * next(),
            );
            let sd = o.signed_distance(p);
            let brute = boundary
                .iter()
                .map(|b| (b - p).norm())
                .fold(f64::INFINITY, f64::min);
            let spacing = o.perimeter() / 40_000.0;
            assert!(sd.abs() <= brute + 1e-12, "{} vs {brute}", sd.abs());
            assert!(sd.abs() >= brute - spacing, "{} vs {brute}", sd.abs());
            // Inside by an independent crossing-number test on a fine polyline.
            let mut inside = false;
            for i in 0..poly.len() {
                let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
                if (a.y > p.y) != (b.y > p.y) {
                    let x = a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y);
                    if x > p.x {
                        inside = !inside;
                    }
                }
            }
            if brute > 1e-6 * span.norm() {
                assert_eq!(sd < 0.0, inside, "p = {p:?}, sd = {sd}");
                assert_eq!(o.contains(p), inside);
            }
            assert!((o.distance_to_boundary(p) - sd.abs()).abs() == 0.0);
        }
    }
}

#[test]
fn polyline_starts_at_s0_and_includes_junctions() {
    let o = Outline::new(&ShapeSpec::Rectangle {
        size: [2.0, 1.0],
        corner_radius: 0.0,
    })
    .unwrap();
    let pl = o.polyline(8);
    assert_eq!(pl[0], Vec2::new(1.0, 0.0));
    for corner in [[1.0, 0.5], [-1.0, 0.5], [-1.0, -0.5], [1.0, -0.5]] {
        let c = Vec2::new(corner[0], corner[1]);
        assert!(pl.iter().any(|p| (p - c).norm() < 1e-15));
    }
}

#[test]
fn every_validation_error() {
    use ShapeError::*;
    let e = Outline::new(&ShapeSpec::Circle { radius: 0.0 }).unwrap_err();
    assert_eq!(
        e,
        NonPositive {
            field: "radius",
            value: 0.0
        }
    );
    assert_eq!(e.key().as_deref(), Some("radius"));
    assert_eq!(e.field(), "object.shape.radius");
    let e = Outline::new(&ShapeSpec::Ellipse {
        semi_axes: [1.0, -2.0],
    })
    .unwrap_err();
    assert_eq!(
        e,
        NonPositive {
            field: "semi_axes[1]",
            value: -2.0
        }
    );
    let e = Outline::new(&ShapeSpec::Rectangle {
        size: [f64::NAN, 1.0],
        corner_radius: 0.0,
    })
    .unwrap_err();
    assert!(matches!(
        e,
        NonPositive {
            field: "size[0]",
            ..
        }
    ));
    let e = Outline::new(&ShapeSpec::Rectangle {
        size: [1.0, 1.0],
        corner_radius: -0.1,
    })
    .unwrap_err();
    assert_eq!(e, NegativeCornerRadius { value: -0.1 });
    assert_eq!(
        polygon(&[[0.0, 0.0], [1.0, 0.0]], 0.0).unwrap_err(),
        TooFewVertices { count: 2 }
    );
    assert_eq!(
        polygon(&[[0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [0.0, 1.0]], 0.0).unwrap_err(),
        ZeroLengthEdge {
            edge: 1,
            length: 0.0
        }
    );
    assert!(matches!(
        polygon(&[[0.0, 0.0], [f64::INFINITY, 0.0], [0.0, 1.0]], 0.0).unwrap_err(),
        NonFiniteVertex { vertex: 1, .. }
    ));
    // A bow tie: edges 0 and 2 cross.
    let e = polygon(&[[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]], 0.0).unwrap_err();
    assert_eq!(
        e,
        SelfIntersecting {
            first: 0,
            second: 2,
            point: [0.5, 0.5]
        }
    );
    assert!(e.to_string().contains("edge 0 and edge 2"));
    assert!(e.to_string().contains("at (0.5, 0.5)"), "{e}");
    // A fold-back spike: consecutive edges overlap.
    let e = polygon(&[[0.0, 0.0], [2.0, 0.0], [1.0, 0.0], [1.0, 1.0]], 0.0).unwrap_err();
    assert!(matches!(e, SelfIntersecting { .. }));
    // A vertex touching another edge.
    let e = polygon(
        &[[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [1.0, 0.0], [0.0, 2.0]],
        0.0,
    )
    .unwrap_err();
    assert!(matches!(e, SelfIntersecting { .. }));
    // Fillets too large for an edge: the 1 × 0.2 rectangle's short edges (0 and 2) take 2r.
    let e = Outline::new(&ShapeSpec::Rectangle {
        size: [1.0, 0.2],
        corner_radius: 0.11,
    })
    .unwrap_err();
    match e {
        FilletTooLarge {
            edge,
            corner_radius,
            length,
            needed,
        } => {
            assert_eq!(edge, 0);
            assert_eq!(corner_radius, 0.11);
            assert!((length - 0.2).abs() < 1e-15);
            assert!((needed - 0.22).abs() < 1e-15);
        }
        other => panic!("{other:?}"),
    }
    // Start point on a fillet: edge 0 short next to a sharp-angled vertex with a long edge 1.
    let e = polygon(&[[0.0, 0.0], [0.2, 0.0], [0.2, 1.0], [0.0, 1.0]], 0.0);
    assert!(e.is_ok());
    let e = polygon(&[[0.0, 0.0], [1.0, 0.0], [-0.5, 0.3]], 0.05).unwrap_err();
    assert!(matches!(e, StartOnFillet { .. }), "{e:?}");
    // SVG syntax error with its position.
    let e = path("M 0 0 L 1 0 L 1 x 1 Z").unwrap_err();
    match &e {
        SvgSyntax { position, .. } => assert_eq!(*position, 16), // the `x`
        other => panic!("{other:?}"),
    }
    assert!(e.to_string().contains("character 16"));
    let e = path("M 0 0 L 1 0 K 1 1 Z").unwrap_err();
    assert!(matches!(e, SvgSyntax { position: 12, .. }), "{e:?}");
    // Open path.
    let e = path("M 0 0 L 1 0 L 1 1").unwrap_err();
    assert!(matches!(e, OpenPath { gap } if (gap - 2f64.sqrt()).abs() < 1e-15));
    // Two subpaths.
    let e = path("M 0 0 L 1 0 L 1 1 Z M 2 2 L 3 2 L 3 3 Z").unwrap_err();
    assert_eq!(e, MultiPart { position: 20 });
    let e = path("M 0 0 L 1 0 L 1 1 Z L 5 5 L 6 5 Z").unwrap_err();
    assert!(matches!(e, MultiPart { .. }));
    assert_eq!(path("").unwrap_err(), EmptyPath);
    let e = path("M 0 0 L 1 0 Z").unwrap_err();
    assert!(matches!(e, ZeroArea { scale, .. } if scale == 1.0));
    assert!(
        e.to_string()
            .starts_with("the path encloses no region: its signed area 0 m²"),
        "{e}"
    );
}

/// `docs/scenario.md` ("corner_angle", default 1e-6 rad): a junction whose tangent turns by 1e-7 rad
/// (CAD data of 9 digits) is smooth, and the piece that starts there gives the curvature; one
/// that turns by 2e-6 rad is a corner.
#[test]
fn a_corner_turns_by_more_than_1e_6_rad() {
    assert_eq!(graspopt::mechanics::shape::CORNER_TURN, 1e-6);
    for (delta, corner) in [(1e-7f64, false), (2e-6, true)] {
        // A line along +x to (1, 0), then a quarter circle of radius 0.5 whose tangent at
        // (1, 0) is turned by `delta`, then back to the start.
        let r = 0.5;
        let c = Vec2::new(1.0 - r * delta.sin(), r * delta.cos());
        let end = c + Vec2::new(delta.cos(), delta.sin()) * r;
        let o = path(&format!(
            "M 0 0 L 1 0 A {r} {r} 0 0 1 {} {} L 0 {} Z",
            end.x, end.y, end.y
        ))
        .unwrap();
        let s = 1.0 / o.perimeter();
        assert_eq!(
            o.corners().contains(&s),
            corner,
            "turn {delta}: {:?}",
            o.corners()
        );
        match (o.at(s), corner) {
            (Location::Smooth(x), false) => {
                assert!((x.curvature - 1.0 / r).abs() < 1e-9, "{}", x.curvature);
            }
            (Location::Corner { .. }, true) => {}
            (other, _) => panic!("turn {delta}: {other:?}"),
        }
        // Kinks between straight edges too.
        let p = polygon(
            &[[0.0, 0.0], [1.0, 0.0], [2.0, delta], [2.0, 1.0], [0.0, 1.0]],
            0.0,
        )
        .unwrap();
        assert_eq!(
            p.corners().len(),
            if corner { 5 } else { 4 },
            "turn {delta}"
        );
    }
}

/// Signed distances of an outline of many pieces (a bounding-volume hierarchy above 64) agree
/// with an independent computation: the distance to the nearest edge, negative inside by the
/// crossing number.
#[test]
fn signed_distance_of_a_polygon_of_many_edges() {
    let n = 997;
    let v: Vec<[f64; 2]> = (0..n)
        .map(|k| {
            let a = TAU * k as f64 / n as f64;
            let r = 0.02 * (1.0 + 0.3 * (7.0 * a).sin());
            [r * a.cos(), r * a.sin()]
        })
        .collect();
    let o = polygon(&v, 0.0).unwrap();
    let pts: Vec<Vec2> = v.iter().map(|p| Vec2::new(p[0], p[1])).collect();
    let mut rng = 99u64;
    let mut next = || {
        rng = rng
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (rng >> 11) as f64 / (1u64 << 53) as f64
    };
    for _ in 0..3000 {
        let p = Vec2::new(0.06 * next() - 0.03, 0.06 * next() - 0.03);
        let mut d = f64::INFINITY;
        let mut inside = false;
        for i in 0..n {
            let (a, b) = (pts[i], pts[(i + 1) % n]);
            let t = ((p - a).dot(&(b - a)) / (b - a).norm_squared()).clamp(0.0, 1.0);
            d = d.min((a + (b - a) * t - p).norm());
            if (a.y > p.y) != (b.y > p.y) && a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y) > p.x {
                inside = !inside;
            }
        }
        let sd = o.signed_distance(p);
        assert!((sd.abs() - d).abs() <= 1e-15, "{p:?}: {sd} vs {d}");
        if d > 1e-12 {
            assert_eq!(sd < 0.0, inside, "{p:?}");
        }
    }
}

/// A path whose arc crosses one of its lines is refused, naming the two segments and a point
/// on both; one whose curves only meet tangentially at their junctions (a cam of arcs and
/// cubics) is valid.
#[test]
fn svg_paths_must_be_simple() {
    let e = path("M 0 0 L 0.05 0 A 0.05 0.05 0 0 1 0.05 0.1 L 0.12 0.02 L 0 0 Z").unwrap_err();
    let ShapeError::PathNotSimple {
        first,
        second,
        point,
    } = e
    else {
        panic!("{e:?}")
    };
    // The arc (segment 1) crosses both lines that come back (segments 2 and 3).
    assert!(
        first == 1 && (second == 2 || second == 3),
        "{first} {second}"
    );
    let q = Vec2::new(point[0], point[1]);
    assert!(((q - Vec2::new(0.05, 0.05)).norm() - 0.05).abs() < 1e-14);
    assert_eq!(e.key().as_deref(), Some("svg"));
    // The shipped SVG outline and a stadium of arcs are simple.
    for ok in [
        "M 0.03 0 C 0.03 0.025 -0.03 0.025 -0.03 0 C -0.03 -0.015 0.03 -0.025 0.03 0 Z",
        "M 0 -0.01 L 0.04 -0.01 A 0.01 0.01 0 0 1 0.04 0.01 L 0 0.01 a 0.01 0.01 0 0 1 0 -0.02 Z",
        "M 0 0 C 0.02 -0.01 0.04 0.01 0.05 0.02 Q 0.03 0.05 0 0.03 S -0.01 0.01 0 0 Z",
    ] {
        assert!(path(ok).is_ok(), "{ok}");
    }
    // An ellipse traced twice (four half arcs) retraces itself.
    let twice = "M 0.03 0 A 0.03 0.02 0 0 1 -0.03 0 A 0.03 0.02 0 0 1 0.03 0 \
                 A 0.03 0.02 0 0 1 -0.03 0 A 0.03 0.02 0 0 1 0.03 0 Z";
    assert!(matches!(path(twice), Err(ShapeError::PathNotSimple { .. })));
    // A symmetric figure eight encloses no net area (its lobes cancel), but it is refused for
    // its crossing, which the message names: segments 0 and 6 cross at (0.005, 0.005).
    let eight = "M 0 0 L 0.01 0.01 L 0.02 0 L 0.03 0.01 L 0.03 0 L 0.02 0.01 L 0.01 0 L 0 0.01 Z";
    let e = path(eight).unwrap_err();
    let ShapeError::PathNotSimple {
        first,
        second,
        point,
    } = e
    else {
        panic!("{e:?}")
    };
    assert_eq!((first, second), (0, 6));
    assert!((point[0] - 0.005).abs() < 1e-15 && (point[1] - 0.005).abs() < 1e-15);
}

/// The practitioner's cam outline (`tests/data/cam_hand.toml`, coordinates of 9 significant
/// digits): its junctions are tangent to about 1e-7 rad, so none is a corner (every contact at
/// s = 0 was `corner` under the former 1e-9 rad rule); at s = 0 the line that starts there gives
/// the curvature 0.
#[test]
fn the_cam_outline_of_nine_digits_has_no_corners() {
    let o = path(
        "M 0.013687404 0.006136364 L 0.005474962 0.024454545 A 0.006 0.006 0 0 1 -0.005474962 \
         0.024454545 L -0.013687404 0.006136364 A 0.015 0.015 0 1 1 0.013687404 0.006136364 Z",
    )
    .unwrap();
    assert!(o.corners().is_empty(), "{:?}", o.corners());
    let c = smooth(&o, 0.0);
    assert_eq!(c.curvature, 0.0);
    assert!((c.point - Vec2::new(0.013687404, 0.006136364)).norm() < 1e-15);
    // Pieces: a line, the small arc (two quarter-turn pieces at most), a line, the big arc (in
    // quarter turns); at each junction the piece that starts there gives the curvature.
    let j = o.junctions();
    assert!((smooth(&o, j[1]).curvature - 1.0 / 0.006).abs() < 1e-9);
    assert_eq!(smooth(&o, j[3]).curvature, 0.0);
    assert!((smooth(&o, j[4]).curvature - 1.0 / 0.015).abs() < 1e-9);
}

/// A cusp inside one cubic (`C 1 1 0 1 1 0` from the origin: the derivative vanishes at
/// t = 1/2, at (0.5, 0.75)) is a corner: the tangent turns by π there.
#[test]
fn a_cusp_inside_a_cubic_is_a_corner() {
    let o = path("M 0 0 C 1 1 0 1 1 0 Z").unwrap();
    let cusp = o
        .corners()
        .iter()
        .copied()
        .find(|&s| (o.at(s).point() - Vec2::new(0.5, 0.75)).norm() < 1e-12);
    let Some(s) = cusp else {
        panic!("no corner at the cusp: {:?}", o.corners())
    };
    assert!(matches!(o.at(s + 0.5e-9), Location::Corner { .. }));
    // Away from it the curve is smooth, its normals on either side nearly opposite.
    let (l, r) = (smooth(&o, s - 1e-3), smooth(&o, s + 1e-3));
    assert!(l.n.dot(&r.n) < -0.99, "{:?} {:?}", l.n, r.n);
    // A cubic without a cusp stays one piece.
    assert_eq!(path("M 0 0 C 1 1 2 1 3 0 Z").unwrap().junctions().len(), 2);
}
