//! Unit tests of the picture: roles, failures, the centre of rotation and the captions.

use super::*;
use crate::math::geometry::Angle;
use crate::model::{Contact, Object};

#[test]
fn mode_index_is_one_to_three() {
    assert!(ModeIndex::new(0).is_err());
    assert!(ModeIndex::new(4).is_err());
    assert_eq!(ModeIndex::new(3).unwrap().get(), 3);
    assert_eq!(ModeIndex::WEAKEST.get(), 1);
    assert_eq!(
        ModeIndex::new(7).unwrap_err().to_string(),
        "--mode 7 is outside 1..3 (1 is the eigenvector of the smallest eigenvalue)"
    );
}

#[test]
fn numbers_keep_four_significant_digits() {
    assert_eq!(sci(0.953_14), "0.9531");
    assert_eq!(sci(-431.04), "-431.0");
    assert_eq!(sci(3.853_833e-4), "3.854e-4");
    assert_eq!(sci(0.0), "0");
    assert_eq!(fixed3(-1e-5), "0.000");
}

fn one_contact(kappa_o: f64) -> Grasp {
    let chain = crate::mechanics::chain::Chain::shorthand(
        &[0.03, 0.03],
        &[0.7, 1.2],
        &[JointType::Revolute, JointType::Revolute],
    )
    .unwrap();
    Grasp {
        object: Object {
            pose: Pose::new(0.1, -0.2, 0.4),
            mass: 0.0,
            com: Vec2::zeros(),
            gravity: Vec2::new(0.0, -9.81),
        },
        fingers: vec![Finger {
            body: crate::model::Body::Chain {
                chain,
                base: BasePlacement::Derived { angle: Angle::ZERO },
            },
            tip_radius: 0.005,
            stiffness: crate::model::Stiffness::Joint(nalgebra::DMatrix::identity(2, 2)),
            force: Vec2::new(1.0, 0.0),
            contact: Contact {
                point: Vec2::new(0.02, 0.01),
                normal: Angle::new(0.3),
                kappa_o,
                mode: ContactMode::Rolling,
                friction: Some(0.5),
                bounds: Default::default(),
            },
        }],
    }
}

#[test]
fn contact_arcs_have_the_local_curvature() {
    for kappa in [100.0, -50.0] {
        let grasp = one_contact(kappa);
        let outline = object_outline(&grasp, 0.08);
        let c = &grasp.fingers[0].contact;
        // The centre of curvature is 1/κ inside along the outward normal (Eq. 13).
        let centre = c.point - c.normal.unit() / kappa;
        let arc = &outline.pieces[0];
        assert!(arc.iter().any(|p| (p - c.point).norm() < 1e-15));
        for p in arc {
            assert!(((p - centre).norm() - 1.0 / kappa.abs()).abs() < 1e-12);
        }
    }
    let flat = object_outline(&one_contact(0.0), 0.08);
    let c = one_contact(0.0).fingers[0].contact;
    for p in &flat.pieces[0] {
        assert!(
            (p - c.point).dot(&c.normal.unit()).abs() < 1e-15,
            "a flat contact is a segment"
        );
    }
}

#[test]
fn the_displaced_pose_follows_eq_10() {
    let object = Pose::new(0.1, -0.2, 0.4);
    let eps = Vec3::new(0.003, -0.001, 0.2);
    let moved = displaced_pose(&object, eps);
    let q = Vec2::new(0.02, 0.01);
    let expected = object.apply(Vec2::new(eps.x, eps.y) + crate::math::geometry::rot(eps.z) * q);
    assert!((moved.apply(q) - expected).norm() < 1e-15);
}

#[test]
fn the_grasp_size_is_the_diameter_of_its_points() {
    let grasp = one_contact(100.0);
    let g = finger_geometry(&grasp.fingers[0], &grasp.object.pose).unwrap();
    let size = grasp_size(&grasp, &[Some(g.clone())]);
    // At least the base–tip distance plus the tip radius, at most the whole chain's reach.
    assert!(size >= (g.links[0] - g.tip_centre).norm());
    assert!(size <= (g.links[0] - grasp.object.pose.p).norm() + 0.06 + 0.01);
}
