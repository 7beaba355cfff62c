//! A micro figure (not a timed test: `#[ignore]`d, run by hand with
//! `cargo test --profile quick --test shape_timing -- --ignored --nocapture`): the cost per
//! call of `Outline::at`, `Ik::solve`, `collision::check` and `signed_distance`.

use graspopt::math::geometry::{Pose, Vec2};
use graspopt::mechanics::chain::{Chain, JointType, Kinematics};
use graspopt::mechanics::collision::{check, FingerBody};
use graspopt::mechanics::ik::{Branch, Ik, IkOutcome};
use graspopt::mechanics::shape::{Location, Outline, ShapeSpec};
use std::hint::black_box;
use std::time::Instant;

/// This thread's CPU time in ns (Linux `schedstat`; the machine is shared, so wall time would
/// count other processes' slices), or wall time where that is unavailable.
fn cpu_ns(start: Instant) -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse::<f64>().ok())
        .unwrap_or_else(|| start.elapsed().as_nanos() as f64)
}

fn per_call(n: usize, mut f: impl FnMut(usize)) -> f64 {
    for i in 0..n / 10 {
        f(i);
    }
    let origin = Instant::now();
    let t0 = cpu_ns(origin);
    for i in 0..n {
        f(i);
    }
    (cpu_ns(origin) - t0) / n as f64
}

#[test]
#[ignore]
fn micro_figures() {
    let shapes = [
        (
            "ellipse",
            ShapeSpec::Ellipse {
                semi_axes: [0.02, 0.01 * 2f64.sqrt()],
            },
        ),
        ("circle", ShapeSpec::Circle { radius: 0.02 }),
        (
            "rounded rectangle",
            ShapeSpec::Rectangle {
                size: [0.05, 0.03],
                corner_radius: 0.005,
            },
        ),
        (
            "svg cubics",
            ShapeSpec::Path {
                svg: "M 0 0 C 0.03 -0.02 0.06 0.01 0.05 0.03 C 0.04 0.05 0.01 0.04 0 0 Z".into(),
            },
        ),
    ];
    let chain = Chain::shorthand(&[0.03, 0.03], &[0.0, 0.0], &[JointType::Revolute; 2]).unwrap();
    let ik = Ik::new(&chain).expect("two joints");
    let r_f = 0.005;
    for (name, spec) in &shapes {
        let o = Outline::new(spec).unwrap();
        let (lo, hi) = o.bounds();
        let centre = 0.5 * (lo + hi);
        let n = 4_000_000;
        let at = per_call(n, |i| {
            black_box(o.at(black_box(i as f64 * 0.618_033_988_7)));
        });
        let probes: Vec<Vec2> = (0..1024)
            .map(|i| {
                let s = i as f64 * 0.618_033_988_7;
                centre
                    + Vec2::new(0.04 * (s * 6.0).cos(), 0.04 * (s * 6.0).sin()) * (i % 7) as f64
                        / 5.0
            })
            .collect();
        let sd = per_call(n / 4, |i| {
            black_box(o.signed_distance(black_box(probes[i & 1023])));
        });
        // Three fingers with fixed bases around the object at 120°, contacts near each base.
        let bases: Vec<Pose> = (0..3)
            .map(|k| {
                let ang = k as f64 * 2.0944 + 0.3;
                let p = centre + Vec2::new(ang.cos(), ang.sin()) * 0.06;
                Pose::at(p, ang + std::f64::consts::PI)
            })
            .collect();
        let mut ok = 0usize;
        let mut kin = Kinematics::default();
        let all = per_call(n / 4, |i| {
            let mut bodies: [FingerBody; 3] = std::array::from_fn(|_| FingerBody {
                points: vec![Vec2::zeros(); 3],
                tip: Vec2::zeros(),
                tip_radius: r_f,
                contact: None,
            });
            for (k, base) in bases.iter().enumerate() {
                let s = (k as f64 / 3.0 + 0.05) + 0.02 * ((i % 97) as f64 / 97.0);
                let Location::Smooth(c) = o.at(s) else {
                    continue;
                };
                let target = c.point + c.n * r_f;
                if let IkOutcome::Solved(q) = ik.solve(base, target, Branch::High) {
                    chain.forward_at_into(base, &q, &mut kin);
                    bodies[k].set(&kin, r_f, Some((c.point, c.n)));
                }
            }
            if check(&o, &Pose::IDENTITY, &bodies).is_none() {
                ok += 1;
            }
        });
        let coll = per_call(n / 4, |_| {
            black_box(check(
                &o,
                &Pose::IDENTITY,
                black_box(&std::array::from_fn::<_, 3, _>(|_| FingerBody {
                    points: vec![bases[0].p, bases[0].p, bases[0].p + Vec2::new(0.0, 0.01)],
                    tip: centre + Vec2::new(0.03, 0.0),
                    tip_radius: r_f,
                    contact: None,
                })),
            ));
        });
        let targets: Vec<Vec2> = (0..1024)
            .map(|i| Vec2::new(0.02 + 1e-5 * i as f64, 0.03))
            .collect();
        let ikt = per_call(n, |i| {
            black_box(ik.solve(&Pose::IDENTITY, black_box(targets[i & 1023]), Branch::High));
        });
        println!(
            "{name:>18}: at {at:6.1} ns, signed_distance {sd:7.1} ns, ik {ikt:5.1} ns, check(3 fingers) {coll:7.1} ns, at+ik+check for 3 fingers {all:7.1} ns ({ok} clear)"
        );
    }
}
