//! The collision rule (`graspopt::mechanics::collision`) on constructed cases of each kind, segment depths
//! against closed forms and brute force, and the object pose.

use graspopt::math::geometry::{Pose, Vec2};
use graspopt::mechanics::chain::{Chain, JointType};
use graspopt::mechanics::collision::{
    check, segment_depth, segment_exceeds, tip_overlap, Collision, FingerBody, TOLERANCE,
};
use graspopt::mechanics::shape::{Outline, ShapeSpec};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

fn circle(r: f64) -> Outline {
    Outline::new(&ShapeSpec::Circle { radius: r }).unwrap()
}

fn ellipse(a: f64, b: f64) -> Outline {
    Outline::new(&ShapeSpec::Ellipse { semi_axes: [a, b] }).unwrap()
}

fn lshape() -> Outline {
    let v = [
        [0.0, 0.0],
        [0.04, 0.0],
        [0.04, 0.02],
        [0.02, 0.02],
        [0.02, 0.04],
        [0.0, 0.04],
    ];
    Outline::new(&ShapeSpec::Polygon {
        vertices: v.to_vec(),
        corner_radius: 0.0,
    })
    .unwrap()
}

fn square(h: f64) -> Outline {
    Outline::new(&ShapeSpec::Rectangle {
        size: [2.0 * h, 2.0 * h],
        corner_radius: 0.0,
    })
    .unwrap()
}

/// A straight finger body from `base` through `j` to `tip` (Σb).
fn body(base: [f64; 2], j: [f64; 2], tip: [f64; 2], r: f64) -> FingerBody {
    FingerBody {
        points: vec![
            Vec2::new(base[0], base[1]),
            Vec2::new(base[0], base[1]),
            Vec2::new(j[0], j[1]),
        ],
        tip: Vec2::new(tip[0], tip[1]),
        tip_radius: r,
        contact: None,
    }
}

/// The largest −sd over 20 001 points of the segment (brute force).
fn brute_depth(o: &Outline, a: Vec2, b: Vec2) -> f64 {
    (0..=20_000)
        .map(|i| -o.signed_distance(a + (b - a) * (i as f64 / 20_000.0)))
        .fold(0.0, f64::max)
}

#[test]
fn circle_link_depth_closed_form_and_object_pose() {
    let r = 0.01;
    let o = circle(r);
    let pose = Pose::new(0.1, 0.05, 0.3);
    // A link passing 0.004 from the centre (in Σo), mapped into Σb.
    let a = pose.apply(Vec2::new(-0.03, 0.004));
    let b = pose.apply(Vec2::new(0.03, 0.004));
    let tip = pose.apply(Vec2::new(0.03, 0.02));
    let f = FingerBody {
        points: vec![a, a, b],
        tip,
        tip_radius: 0.005,
        contact: None,
    };
    match check(&o, &pose, std::slice::from_ref(&f)) {
        Some(Collision::Link {
            finger: 0,
            segment: 1,
            depth,
        }) => {
            assert!((depth - 0.006).abs() < 1e-15, "{depth}")
        }
        other => panic!("{other:?}"),
    }
    // The same finger with the object at the origin misses it.
    assert_eq!(
        check(&o, &Pose::new(1.0, 1.0, 0.0), std::slice::from_ref(&f)),
        None
    );
    // Depth just below and above the tolerance.
    let d = |y: f64| segment_depth(&o, Vec2::new(-0.03, y), Vec2::new(0.03, y));
    assert!((d(r - 0.5e-6) - 0.5e-6).abs() < 1e-15);
    assert!(!segment_exceeds(
        &o,
        Vec2::new(-0.03, r - 0.5e-6),
        Vec2::new(0.03, r - 0.5e-6),
        TOLERANCE
    ));
    assert!(segment_exceeds(
        &o,
        Vec2::new(-0.03, r - 2e-6),
        Vec2::new(0.03, r - 2e-6),
        TOLERANCE
    ));
    assert_eq!(d(r + 1e-3), 0.0);
}

#[test]
fn ellipse_and_polygon_depths_closed_form() {
    let (a, b) = (0.03, 0.012);
    let e = ellipse(a, b);
    // Through the centre: the largest distance to the boundary is b.
    let dep = segment_depth(&e, Vec2::new(-0.05, 0.0), Vec2::new(0.05, 0.0));
    assert!((dep - b).abs() < 1e-10, "{dep}");
    let dep = segment_depth(&e, Vec2::new(0.0, -0.05), Vec2::new(0.0, 0.05));
    assert!((dep - b).abs() < 1e-10, "{dep}");
    // Tangent to the ellipse at (0, b): no depth.
    assert_eq!(
        segment_depth(&e, Vec2::new(-0.05, b), Vec2::new(0.05, b)),
        0.0
    );
    // Ending inside: depth at its end point, the nearest boundary point being (a, 0).
    let dep = segment_depth(&e, Vec2::new(0.05, 0.0), Vec2::new(0.0295, 0.0));
    assert!((dep - 0.0005).abs() < 1e-12, "{dep}");
    // A square of half-size h: a chord at y = 0.9h has depth 0.1h, through the centre h.
    let h = 0.01;
    let sq = square(h);
    let dep = segment_depth(&sq, Vec2::new(-0.02, 0.9 * h), Vec2::new(0.02, 0.9 * h));
    assert!((dep - 0.1 * h).abs() < 1e-10, "{dep}");
    let dep = segment_depth(&sq, Vec2::new(-0.02, 0.0), Vec2::new(0.02, 0.0));
    assert!((dep - h).abs() < 1e-10, "{dep}");
    // Along an edge (on the boundary): not a collision.
    assert!(!segment_exceeds(
        &sq,
        Vec2::new(-0.02, h),
        Vec2::new(0.02, h),
        TOLERANCE
    ));
    // Cutting a corner: the depth of the triangle's incentre-like point.
    let dep = segment_depth(
        &sq,
        Vec2::new(0.5 * h, 1.5 * h),
        Vec2::new(1.5 * h, 0.5 * h),
    );
    // Inside points (x, 2h − x) for x ∈ (h, h)… the chord x + y = 2h only touches the corner.
    assert!(dep < 1e-12);
    let dep = segment_depth(
        &sq,
        Vec2::new(0.4 * h, 1.4 * h),
        Vec2::new(1.4 * h, 0.4 * h),
    );
    // Chord x + y = 1.8h inside from x = 0.8h to h; deepest at (0.9h, 0.9h): 0.1h.
    assert!((dep - 0.1 * h).abs() < 1e-10, "{dep}");
}

#[test]
fn tip_overlap_away_from_its_contact() {
    let l = lshape();
    // Contact on the inner horizontal edge y = 0.02 at x = 0.025, tip radius 0.008: the circle
    // reaches 0.003 past the inner vertical edge x = 0.02.
    let c = Vec2::new(0.025, 0.028);
    assert!((tip_overlap(&l, c, 0.008) - 0.003).abs() < 1e-15);
    let f = body([0.06, 0.06], [0.04, 0.05], [0.025, 0.028], 0.008);
    match check(&l, &Pose::IDENTITY, std::slice::from_ref(&f)) {
        Some(Collision::Tip { finger: 0, overlap }) => assert!((overlap - 0.003).abs() < 1e-15),
        other => panic!("{other:?}"),
    }
    // The contact hint does not hide it: the L-shape is not convex.
    let hinted = FingerBody {
        contact: Some((Vec2::new(0.025, 0.02), Vec2::new(0.0, 1.0))),
        ..f.clone()
    };
    assert!(!l.is_convex());
    assert!(matches!(
        check(&l, &Pose::IDENTITY, std::slice::from_ref(&hinted)),
        Some(Collision::Tip { .. })
    ));
    // A smaller tip at the same contact clears the other edge.
    let small = body([0.06, 0.06], [0.04, 0.05], [0.025, 0.024], 0.004);
    assert_eq!(
        check(&l, &Pose::IDENTITY, std::slice::from_ref(&small)),
        None
    );
    // On a convex shape the tip touching at its contact never overlaps.
    let e = ellipse(0.03, 0.012);
    let ct = match e.at(0.1) {
        graspopt::mechanics::shape::Location::Smooth(s) => s,
        _ => unreachable!(),
    };
    let centre = ct.point + ct.n * 0.02;
    assert!(tip_overlap(&e, centre, 0.02).abs() < 1e-12);
    // With the contact given, a convex object skips the query; a tip centre that is not at
    // contact + r_f·n is still measured.
    assert!(e.is_convex());
    let ok = body([0.0, 0.05], [0.01, 0.04], [centre.x, centre.y], 0.02);
    let ok = FingerBody {
        contact: Some((ct.point, ct.n)),
        ..ok
    };
    assert_eq!(check(&e, &Pose::IDENTITY, std::slice::from_ref(&ok)), None);
    let inside = FingerBody {
        tip: Vec2::zeros(),
        tip_radius: 0.005,
        points: vec![Vec2::new(0.0, 0.05); 3],
        ..ok.clone()
    };
    match check(&e, &Pose::IDENTITY, std::slice::from_ref(&inside)) {
        Some(Collision::Link { segment: 2, .. }) => {}
        other => panic!("{other:?}"),
    }
    // A tip centre inside the object overlaps by its radius.
    assert_eq!(tip_overlap(&e, Vec2::zeros(), 0.005), 0.005);
}

#[test]
fn tip_pairs_links_crossing_and_order() {
    let o = circle(0.01);
    // Two fingers above the object whose tips overlap by 0.005.
    let f1 = body([-0.05, 0.05], [-0.02, 0.04], [-0.0075, 0.02], 0.01);
    let f2 = body([0.05, 0.05], [0.02, 0.04], [0.0075, 0.02], 0.01);
    match check(&o, &Pose::IDENTITY, &[f1.clone(), f2.clone()]) {
        Some(Collision::Tips {
            first: 0,
            second: 1,
            overlap,
        }) => {
            assert!((overlap - 0.005).abs() < 1e-15)
        }
        other => panic!("{other:?}"),
    }
    // Links crossing each other and another finger's tip: not collisions.
    let g1 = body([-0.05, 0.05], [0.03, 0.03], [0.0, 0.04], 0.005);
    let g2 = body([0.05, 0.05], [-0.03, 0.03], [0.03, 0.05], 0.005);
    assert_eq!(check(&o, &Pose::IDENTITY, &[g1.clone(), g2.clone()]), None);
    // A finger whose base link enters the object is reported before any tip pair.
    let bad = body([-0.05, 0.0], [0.05, 0.0], [0.05, 0.02], 0.005);
    match check(&o, &Pose::IDENTITY, &[f1, bad, f2]) {
        Some(Collision::Link {
            finger: 1,
            segment: 1,
            depth,
        }) => assert!((depth - 0.01).abs() < 1e-15),
        other => panic!("{other:?}"),
    }
}

#[test]
fn finger_body_points_of_prismatic_joints_move() {
    // P-R shorthand: joint 1 slides along x, so joint 2's point (the rotation centre) is at
    // [links[0] + q1, 0]; the base origin stays.
    let chain = Chain::shorthand(
        &[0.01, 0.02],
        &[0.03, 0.5],
        &[JointType::Prismatic, JointType::Revolute],
    )
    .unwrap();
    let base = Pose::new(0.1, 0.0, 0.0);
    let kin = chain.forward(&base);
    let f = FingerBody::new(&kin, 0.004, None);
    assert_eq!(f.points[0], Vec2::new(0.1, 0.0));
    assert!((f.points[1] - Vec2::new(0.13, 0.0)).norm() < 1e-16); // joint 1 after it moves
    assert!((f.points[2] - Vec2::new(0.14, 0.0)).norm() < 1e-16);
    assert_eq!(f.tip, kin.p_kf);
    // R-P: joint 2's point is its frame after it moves, i.e. at q2 along link 1's direction.
    let rp = Chain::shorthand(
        &[0.01, 0.02],
        &[0.0, 0.03],
        &[JointType::Revolute, JointType::Prismatic],
    )
    .unwrap();
    let kin = rp.forward(&Pose::IDENTITY);
    let f = FingerBody::new(&kin, 0.004, None);
    assert!((f.points[2] - Vec2::new(0.04, 0.0)).norm() < 1e-16);
    assert!((f.tip - Vec2::new(0.06, 0.0)).norm() < 1e-16);
}

/// The SVG path of two cubics used by the depth tests.
fn two_cubics() -> Outline {
    Outline::new(&ShapeSpec::Path {
        svg: "M 0 0 C 0.03 -0.02 0.06 0.01 0.05 0.03 C 0.04 0.05 0.01 0.04 0 0 Z".into(),
    })
    .unwrap()
}

/// Regression (found by `depth_matches_brute_force`): this link passes near the medial axis of
/// the two-cubic path, where the second cubic has two local distance minima 5e-6 m apart; the
/// nearest-point query used to settle in the wrong one, overstating the distance there and
/// making the signed distance jump. The depth must match brute force and the signed distance
/// must be 1-Lipschitz along the link.
#[test]
fn depth_near_the_medial_axis_of_two_cubics() {
    let o = two_cubics();
    let a = Vec2::new(0.04028796763186102, 0.02059992293178656);
    let b = Vec2::new(-0.004990184710863571, 0.03844073551539045);
    let d = segment_depth(&o, a, b);
    let brute = brute_depth(&o, a, b);
    let spacing = (b - a).norm() / 20_000.0;
    assert!(d >= brute - 1e-9, "{d} < brute {brute}");
    assert!(d <= brute + spacing + 1e-9, "{d} > brute {brute}");
    let n = 200_000;
    let step = (b - a).norm() / n as f64;
    let sd = |i: usize| o.signed_distance(a + (b - a) * (i as f64 / n as f64));
    let mut prev = sd(0);
    for i in 1..=n {
        let cur = sd(i);
        assert!(
            (cur - prev).abs() <= step * (1.0 + 1e-9) + 1e-15,
            "jump at {i}: {prev} → {cur}"
        );
        prev = cur;
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 60, rng_seed: RngSeed::Fixed(0x636f_6c6c), ..ProptestConfig::default() })]
    #[test]
    fn depth_matches_brute_force(shape in 0usize..4, a in prop::array::uniform2(-0.05f64..0.05), b in prop::array::uniform2(-0.05f64..0.05)) {
        let shapes = [
            ellipse(0.03, 0.012),
            lshape(),
            Outline::new(&ShapeSpec::Rectangle { size: [0.05, 0.03], corner_radius: 0.006 }).unwrap(),
            two_cubics(),
        ];
        let o = &shapes[shape];
        let (a, b) = (Vec2::new(a[0], a[1]), Vec2::new(b[0], b[1]));
        let d = segment_depth(o, a, b);
        let brute = brute_depth(o, a, b);
        let spacing = (b - a).norm() / 20_000.0;
        prop_assert!(d >= brute - 1e-9, "{} < brute {}", d, brute);
        prop_assert!(d <= brute + spacing + 1e-9, "{} > brute {}", d, brute);
        if (d - TOLERANCE).abs() > 1e-9 {
            prop_assert_eq!(segment_exceeds(o, a, b, TOLERANCE), d > TOLERANCE);
        }
    }
}
