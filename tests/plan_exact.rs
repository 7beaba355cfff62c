//! The analytic H equals the exact-energy H (`graspopt::exact`, as `analyze --verify`, to 1e-9)
//! on random planned grasps: random shapes (circle, ellipse, filleted rectangle), contacts
//! placed `at` random locations, fixed bases with joint values by inverse kinematics,
//! forces by `min_norm`, with and without gravity (mass from `density`).

use graspopt::exact::{exact_stiffness, max_rel_diff};
use graspopt::math::geometry::{Pose, Vec2};
use graspopt::mechanics::chain::{Chain, JointType};
use graspopt::mechanics::shape::Location;
use graspopt::run::point::PointEvaluator;
use graspopt::scenario::Scenario;
use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use std::cell::Cell;

const TOL: f64 = 1e-9;

thread_local! {
    /// How many random grasps this thread built and compared (proptest runs the cases on
    /// the calling thread).
    static COMPARED: Cell<usize> = const { Cell::new(0) };
}

#[derive(Debug, Clone)]
struct Draw {
    shape: u8,
    dims: [f64; 2],
    s0: f64,
    jitter: [f64; 3],
    links: [[f64; 2]; 3],
    q: [[f64; 2]; 3],
    base_angle: [f64; 3],
    tip_radius: [f64; 3],
    stiffness: [[f64; 2]; 3],
    density: Option<f64>,
}

fn draw() -> impl Strategy<Value = Draw> {
    (
        0u8..3,
        [0.012..0.03f64, 0.012..0.03f64],
        0.0..1.0f64,
        [-0.05..0.05f64, -0.05..0.05f64, -0.05..0.05f64],
        prop::array::uniform3([0.02..0.04f64, 0.02..0.04f64]),
        prop::array::uniform3([0.3..1.2f64, 0.6..2.0f64]),
        prop::array::uniform3(-0.5..0.5f64),
        prop::array::uniform3(0.003..0.008f64),
        prop::array::uniform3([0.5..3.0f64, 0.5..3.0f64]),
        prop_oneof![Just(None), (100.0..3000.0f64).prop_map(Some)],
    )
        .prop_map(
            |(shape, dims, s0, jitter, links, q, base_angle, tip_radius, stiffness, density)| {
                Draw {
                    shape,
                    dims,
                    s0,
                    jitter,
                    links,
                    q,
                    base_angle,
                    tip_radius,
                    stiffness,
                    density,
                }
            },
        )
}

/// The scenario text of a draw: three fingers `at` s0 + i/3 (+ jitter), each with a fixed base
/// that reaches its contact at the drawn joint values (on the branch those values are).
fn scenario_text(d: &Draw) -> String {
    let shape = match d.shape {
        0 => format!("type = \"circle\"\nradius = {:?}\n", d.dims[0]),
        1 => format!(
            "type = \"ellipse\"\nsemi_axes = [{:?}, {:?}]\n",
            d.dims[0], d.dims[1]
        ),
        _ => format!(
            "type = \"rectangle\"\nsize = [{:?}, {:?}]\ncorner_radius = 0.004\n",
            2.0 * d.dims[0],
            2.0 * d.dims[1]
        ),
    };
    let spec = Scenario::from_toml(&format!(
        "name = \"x\"\n[object.shape]\n{shape}[[finger]]\nname = \"a\"\nlinks = [1, 1]\nangles = [0, 1]\n\
         tip_radius = 1\nstiffness = [1, 1]\nforce = [0, 0]\n[finger.contact]\npoint = [0, 0]\nnormal = 0\ncurvature = 0\nmode = \"rolling\"\n"
    ))
    .unwrap();
    let outline = &spec.object.shape.as_ref().unwrap().outline;
    let mut text = String::from("name = \"random_planned\"\n[object]\n");
    if let Some(rho) = d.density {
        text += &format!("density = {rho:?}\n");
    }
    text += &format!("[object.shape]\n{shape}");
    text += "[forces]\nassign = \"min_norm\"\ngrip = 1\n";
    for i in 0..3 {
        let s = (d.s0 + i as f64 / 3.0 + d.jitter[i]).rem_euclid(1.0);
        let Location::Smooth(c) = outline.at(s) else {
            continue;
        };
        // The contact's normal turned to the finger: the base frame is rotated so that the
        // chain comes from outside, roughly along the normal.
        let theta_b = c.normal - std::f64::consts::FRAC_PI_2 + d.base_angle[i];
        let [l1, l2] = d.links[i];
        let q = d.q[i];
        let chain = Chain::shorthand(&[l1, l2], &q, &[JointType::Revolute; 2]).unwrap();
        let at_origin = chain.forward(&Pose::at(Vec2::zeros(), theta_b));
        let target = c.point + d.tip_radius[i] * c.n;
        let base = target - at_origin.p_kf;
        text += &format!(
            "[[finger]]\nname = \"f{i}\"\nlinks = [{l1:?}, {l2:?}]\nbase = [{:?}, {:?}, {theta_b:?}]\n\
             branch = \"high\"\ntip_radius = {:?}\nstiffness = [{:?}, {:?}]\n\
             [finger.contact]\nat = {s:?}\nmode = \"rolling\"\nfriction = 2\n",
            base.x, base.y, d.tip_radius[i], d.stiffness[i][0], d.stiffness[i][1]
        );
    }
    text
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, rng_seed: RngSeed::Fixed(0x706c_616e), ..ProptestConfig::default() })]

    #[test]
    fn random_planned_grasps_agree_with_the_exact_route(d in draw()) {
        let text = scenario_text(&d);
        let s = Scenario::from_toml(&text).unwrap();
        prop_assume!(s.fingers.len() == 3);
        let mut ev = PointEvaluator::new(&s);
        let a = ev.evaluate(0);
        // Built points only (not at a corner, reachable, forces found).
        prop_assume!(a.h.is_some());
        let h = a.h.unwrap();
        let stiffness: Vec<_> = a.fingers().iter().map(|f| f.joint_stiffness.clone()).collect();
        let mut grasp = ev.grasp().clone();
        for (finger, fo) in grasp.fingers.iter_mut().zip(ev.analysis().fingers()) {
            finger.force = fo.force;
        }
        let (_, he) = exact_stiffness(&grasp, &stiffness)
            .unwrap_or_else(|e| panic!("the exact route converges: {e:?}\n{text}"));
        let diff = max_rel_diff(&h, &he);
        prop_assert!(diff <= TOL, "max_rel_diff {diff:e}\n{text}");
        COMPARED.with(|c| c.set(c.get() + 1));
    }
}

#[test]
fn at_least_100_planned_grasps_are_compared() {
    // The property test runs in this binary; run it here too so that the count is known.
    COMPARED.with(|c| c.set(0));
    random_planned_grasps_agree_with_the_exact_route();
    let n = COMPARED.with(Cell::get);
    eprintln!("{n} random planned grasps compared with the exact route");
    assert!(n >= 100, "only {n} random planned grasps were built");
}
