use graspopt::analysis::*;
use graspopt::contact::ContactMode;
use graspopt::finger::*;
use graspopt::geometry::*;
use graspopt::model::*;
use std::f64::consts::PI;
fn main() {
    for mode in [ContactMode::Sliding, ContactMode::Rolling] {
        let fx = 3.0;
        let mk = |sgn: f64, q: [f64; 2]| Finger {
            chain: Chain::shorthand([0.03, 0.03], q, [JointType::Revolute; 2]),
            tip_radius: 0.005,
            base: BasePlacement::Derived { angle: 0.0 },
            stiffness: Stiffness::Joint(Mat2::identity()),
            force: Vec2::new(sgn * fx, 0.0),
            contact: Contact { point: Vec2::new(sgn * 0.02, 0.0), normal: if sgn > 0.0 { 0.0 } else { PI }, kappa_o: 100.0, mode, friction: None },
        };
        let g = Grasp {
            object: Object { pose: Pose::IDENTITY, mass: 0.0, com: Vec2::zeros(), gravity: Vec2::new(0.0, -9.81) },
            fingers: vec![mk(1.0, [PI / 4.0, PI / 2.0]), mk(-1.0, [3.0 * PI / 4.0, -PI / 2.0])],
        };
        let mut a = Analysis::default();
        analyze_into(&g, &Vec3::repeat(1.0), &mut a);
        println!("{:?} status {} H {:?}", mode, a.status, a.h);
        println!("eig {:?}", a.eigen);
        for f in &a.fingers { println!("finger uaa {:?} ", f.stiffness.u_alpha_alpha); }
        let s: Vec<Mat2> = a.fingers.iter().map(|f| f.joint_stiffness).collect();
        let (ge, he) = graspopt::exact::exact_stiffness(&g, &s).unwrap();
        println!("exact G {:?}\nexact H {:?}\n rel {}", ge, he, graspopt::exact::max_rel_diff(&a.h.unwrap(), &he));
    }
}
