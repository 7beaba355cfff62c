//! Fingers of n > 2 joints on an object outline (`[object.shape]`): a contact placed `at` the
//! outline is the contact written out by hand (H to 1e-12), a fixed `base` with given joint
//! values is the derived one it equals (and one that misses its contact is an error, or
//! `invalid_input` where the contact is swept), `corner` and `collision` (a link through the
//! object) on constructed cases, and the analytic H equals the exact-energy H of the n-joint
//! route (`--verify`, 1e-9) on random planned n-joint grasps on circles, ellipses and
//! polygons.

use graspopt::analysis::FingerPlan;
use graspopt::exact::exact_stiffness;
use graspopt::exact::max_rel_diff;
use graspopt::model::status::Status;
use graspopt::run::point::PointEvaluator;
use graspopt::scenario::Scenario;

const HAND: &str = include_str!("../scenarios/njoint_hand_on_ellipse.toml");
const SWEEP: &str = "s = { from = 0.25, to = 0.65, steps = 41 }";

fn edit(text: &str, from: &str, to: &str) -> String {
    assert_eq!(text.matches(from).count(), 1, "{from:?} once in the text");
    text.replacen(from, to, 1)
}

/// The shipped hand at the single location `s` of the middle finger.
fn hand_at(s: f64) -> String {
    edit(HAND, SWEEP, &format!("s = {{ values = [{s:?}] }}"))
}

fn evaluate(text: &str) -> PointEvaluator<'static> {
    let scenario: &'static Scenario = Box::leak(Box::new(Scenario::from_toml(text).unwrap()));
    let mut ev = PointEvaluator::new(scenario);
    ev.evaluate(0);
    ev
}

fn written_out(plan: &FingerPlan) -> String {
    format!(
        "point = [{:?}, {:?}]\nnormal = {:?}\ncurvature = {:?}",
        plan.point.x,
        plan.point.y,
        plan.normal.unwrap(),
        plan.kappa_o.unwrap()
    )
}

fn rel_h(a: &PointEvaluator<'_>, b: &PointEvaluator<'_>) -> f64 {
    let (ha, hb) = (a.analysis().h.unwrap(), b.analysis().h.unwrap());
    (ha - hb).amax() / ha.amax()
}

#[test]
fn at_on_the_outline_equals_the_written_out_contacts() {
    for s in [0.25, 0.33, 0.41, 0.52, 0.65] {
        let text = hand_at(s);
        let placed = evaluate(&text);
        assert_eq!(placed.analysis().status, Status::Ok, "s = {s}");
        assert_eq!(placed.analysis().plan().len(), 3);
        let mut explicit = text.clone();
        for (at, plan) in ["at = 0.75", "at = 0.12", "at = \"s\""]
            .iter()
            .zip(placed.analysis().plan())
        {
            explicit = edit(&explicit, at, &written_out(plan));
        }
        // `s` no longer used: a sweep over another, unused, name keeps one grid point.
        let explicit = edit(
            &explicit,
            &format!("s = {{ values = [{s:?}] }}"),
            "unused = { values = [0] }",
        );
        let written = evaluate(&explicit);
        assert_eq!(written.analysis().status, Status::Ok, "s = {s}");
        let d = rel_h(&placed, &written);
        assert!(d <= 1e-12, "s = {s}: relative H difference {d:e}");
        // The contact is on the ellipse x²/a² + y²/b² = 1 with its outward normal.
        let middle = &placed.analysis().plan()[2];
        let (x, y) = (middle.point.x, middle.point.y);
        assert!((x * x / 0.03f64.powi(2) + y * y / 0.02f64.powi(2) - 1.0).abs() < 1e-12);
        let normal = (y / 0.02f64.powi(2)).atan2(x / 0.03f64.powi(2));
        assert!((normal - middle.normal.unwrap()).abs() < 1e-12, "s = {s}");
        // The joint values reported are the three given ones.
        let q = placed.analysis().plan()[2].q().unwrap();
        assert_eq!(q, &[0.5, 0.6, 0.5][..]);
    }
}

#[test]
fn a_fixed_base_equals_the_derived_one_and_a_missed_contact_is_caught() {
    let text = hand_at(0.41);
    let derived = evaluate(&text);
    let bases: Vec<[f64; 3]> = derived
        .analysis()
        .plan()
        .iter()
        .map(|p| p.base.unwrap())
        .collect();
    let mut fixed = text.clone();
    for (angle, b) in [
        "base_angle = \"-pi/2 + pi - 1.2\"",
        "base_angle = \"pi/4 + pi - 1.6\"",
        "base_angle = \"3*pi/4 + pi - 1.6\"",
    ]
    .iter()
    .zip(&bases)
    {
        fixed = edit(
            &fixed,
            angle,
            &format!("base = [{:?}, {:?}, {:?}]", b[0], b[1], b[2]),
        );
    }
    let fixed_ev = evaluate(&fixed);
    assert_eq!(fixed_ev.analysis().status, Status::Ok);
    assert!(rel_h(&derived, &fixed_ev) <= 1e-12);
    for (a, b) in derived
        .analysis()
        .plan()
        .iter()
        .zip(fixed_ev.analysis().plan())
    {
        assert_eq!(a.base, b.base);
    }
    // The thumb's contact is constant: a base 1 mm off is a scenario error saying so.
    let b = bases[0];
    let off = edit(
        &fixed,
        &format!("base = [{:?}, {:?}, {:?}]", b[0], b[1], b[2]),
        &format!("base = [{:?}, {:?}, {:?}]", b[0] + 1e-3, b[1], b[2]),
    );
    let err = Scenario::from_toml(&off).unwrap_err().to_string();
    assert!(err.contains("finger[0]"), "{err}");
    // The middle finger's contact is swept: its fixed base touches at s = 0.41 only, the
    // other points are `invalid_input`.
    let swept = edit(
        &fixed,
        "s = { values = [0.41] }",
        "s = { values = [0.37, 0.41, 0.45] }",
    );
    let scenario = Scenario::from_toml(&swept).unwrap();
    let mut ev = PointEvaluator::new(&scenario);
    let statuses: Vec<Status> = (0..3).map(|i| ev.evaluate(i).status).collect();
    assert_eq!(
        statuses,
        [Status::InvalidInput, Status::Ok, Status::InvalidInput]
    );
}

#[test]
fn a_link_through_the_object_is_a_collision() {
    // The thumb's last link pointing straight down onto its contact at the bottom: the link
    // comes through the plate from above (its joint 3 point is 0.02 m above the tip centre,
    // inside the ellipse).
    let text = edit(
        &hand_at(0.41),
        "base_angle = \"-pi/2 + pi - 1.2\"",
        "base_angle = \"-pi/2 - 1.2\"",
    );
    let ev = evaluate(&text);
    assert_eq!(ev.analysis().status, Status::Collision);
    assert!(!ev.analysis().stable);
    // The grasp exists; it is just not allowed: H is kept.
    assert!(ev.analysis().h.is_some());
    // The head-on thumb does not collide.
    assert_eq!(evaluate(&hand_at(0.41)).analysis().status, Status::Ok);
}

#[test]
fn tip_circles_that_overlap_are_a_collision() {
    // The middle finger on top of the index finger's contact: the two tip circles overlap.
    let text = edit(&hand_at(0.41), "at = \"s\"", "at = 0.125");
    assert_eq!(evaluate(&text).analysis().status, Status::Collision);
}

#[test]
fn an_n_joint_contact_at_a_sharp_corner_is_corner() {
    let text = r#"name = "corner"
[object.shape]
type = "rectangle"
size = [0.04, 0.04]
[[finger]]
name = "f"
links = [0.03, 0.03, 0.02]
angles = [0.4, 0.5, 0.6]
tip_radius = 0.005
stiffness = [1, 1, 1]
force = [-1, 0]
[finger.contact]
at = "s"
mode = "rolling"
[sweep]
s = { values = [0.05, 0.125] }
"#;
    let scenario = Scenario::from_toml(text).unwrap();
    let mut ev = PointEvaluator::new(&scenario);
    ev.evaluate(1);
    assert_eq!(ev.analysis().status, Status::Corner);
    assert!(ev.analysis().h.is_none());
    assert!(ev.analysis().plan()[0].normal.is_none());
    // A derived base cannot be placed without the normal; the joint values are known.
    assert_eq!(ev.analysis().plan()[0].base, None);
    assert_eq!(ev.analysis().plan()[0].q(), Some(&[0.4, 0.5, 0.6][..]));
    ev.evaluate(0);
    assert_ne!(ev.analysis().status, Status::Corner);
    assert!(ev.analysis().h.is_some());
    // A fixed base is the base used at every point, a corner too (as for two joints).
    let fixed = text.replace(
        "tip_radius = 0.005",
        "base = [0.1, -0.05, 0.3]\ntip_radius = 0.005",
    );
    let scenario = Scenario::from_toml(&fixed).unwrap();
    let mut ev = PointEvaluator::new(&scenario);
    ev.evaluate(1);
    assert_eq!(ev.analysis().status, Status::Corner);
    assert_eq!(ev.analysis().plan()[0].base, Some([0.1, -0.05, 0.3]));
}

/// A small deterministic generator (xorshift64*), so that the random grasps are the same on
/// every run.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

fn random_grasp(rng: &mut Rng) -> String {
    let shape = match (rng.next() * 3.0) as usize {
        0 => format!("type = \"circle\"\nradius = {:?}", rng.range(0.015, 0.03)),
        1 => format!(
            "type = \"ellipse\"\nsemi_axes = [{:?}, {:?}]",
            rng.range(0.015, 0.035),
            rng.range(0.012, 0.03)
        ),
        _ => {
            // A filleted quadrilateral with a reflex-free but irregular outline, or an
            // arrow head with a reflex corner.
            let (a, b) = (rng.range(0.02, 0.03), rng.range(0.015, 0.025));
            let vertices = if rng.next() < 0.5 {
                format!(
                    "[[{a:?}, {:?}], [{a:?}, {b:?}], [{:?}, {b:?}], [{:?}, {:?}]]",
                    -b,
                    -0.6 * a,
                    -a,
                    -0.3 * b
                )
            } else {
                format!(
                    "[[{a:?}, {:?}], [{a:?}, {b:?}], [{:?}, 0], [{:?}, {b:?}], [{:?}, {:?}]]",
                    -b,
                    -0.3 * a,
                    -a,
                    -a,
                    -b
                )
            };
            format!("type = \"polygon\"\nvertices = {vertices}\ncorner_radius = 0.002")
        }
    };
    let gravity = if rng.next() < 0.5 {
        format!("density = {:?}\n", rng.range(50.0, 500.0))
    } else {
        String::new()
    };
    let s0 = rng.next();
    let mut fingers = String::new();
    for k in 0..3 {
        let n = 3 + (rng.next() * 3.0) as usize % 3;
        let list = |rng: &mut Rng, lo: f64, hi: f64| {
            (0..n)
                .map(|_| format!("{:?}", rng.range(lo, hi)))
                .collect::<Vec<_>>()
                .join(", ")
        };
        // Joint j > 0 prismatic with probability 1/4: a short slide (m) and a stiff spring
        // (N/m), so that the spring deflection under the ~1 N forces stays small.
        let prismatic: Vec<bool> = (0..n).map(|j| j > 0 && rng.next() < 0.25).collect();
        let types = prismatic
            .iter()
            .map(|&p| if p { "\"prismatic\"" } else { "\"revolute\"" })
            .collect::<Vec<_>>()
            .join(", ");
        let per_joint = |rng: &mut Rng, revolute: (f64, f64), slide: (f64, f64)| {
            prismatic
                .iter()
                .map(|&p| {
                    let (lo, hi) = if p { slide } else { revolute };
                    format!("{:?}", rng.range(lo, hi))
                })
                .collect::<Vec<_>>()
                .join(", ")
        };
        let mode = if rng.next() < 0.7 {
            "rolling"
        } else {
            "sliding"
        };
        fingers += &format!(
            "[[finger]]\nname = \"f{k}\"\nlinks = [{}]\nangles = [{}]\ntypes = [{types}]\nbase_angle = {:?}\ntip_radius = {:?}\nstiffness = [{}]\n[finger.contact]\nat = {:?}\nmode = \"{mode}\"\nfriction = 0.8\n\n",
            list(rng, 0.015, 0.035),
            per_joint(rng, (0.2, 0.9), (0.005, 0.02)),
            rng.range(-3.0, 3.0),
            rng.range(0.003, 0.008),
            per_joint(rng, (0.5, 3.0), (200.0, 2000.0)),
            (s0 + k as f64 / 3.0 + rng.range(-0.05, 0.05)).rem_euclid(1.0),
        );
    }
    format!(
        "name = \"random\"\n[object]\n{gravity}[object.shape]\n{shape}\n\n[forces]\nassign = \"min_norm\"\ngrip = 1\n\n{fingers}"
    )
}

#[test]
fn analytic_equals_exact_on_random_planned_n_joint_grasps() {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let mut compared = 0;
    let mut shapes = [0usize; 3];
    for _ in 0..60 {
        let text = random_grasp(&mut rng);
        let scenario = Scenario::from_toml(&text).unwrap_or_else(|e| panic!("{e}\n{text}"));
        let mut ev = PointEvaluator::new(&scenario);
        ev.evaluate(0);
        // Only the grasps the exact route is defined for: an internally stable finger
        // equilibrium (`ok`, or `collision`, which keeps H).
        if !matches!(ev.analysis().status, Status::Ok | Status::Collision) {
            continue;
        }
        let Some(h) = ev.analysis().h else { continue };
        let s: Vec<_> = ev
            .analysis()
            .fingers()
            .iter()
            .map(|f| f.joint_stiffness.clone())
            .collect();
        let mut grasp = ev.grasp().clone();
        for (finger, fo) in grasp.fingers.iter_mut().zip(ev.analysis().fingers()) {
            finger.force = fo.force;
        }
        assert!(grasp.fingers.iter().any(|f| f.chain().unwrap().len() > 2));
        let (_, he) = exact_stiffness(&grasp, &s).unwrap_or_else(|e| panic!("{e}\n{text}"));
        let d = max_rel_diff(&h, &he);
        assert!(d <= 1e-9, "max_rel_diff {d:e}\n{text}");
        compared += 1;
        for (k, name) in ["circle", "ellipse", "polygon"].iter().enumerate() {
            if text.contains(&format!("type = \"{name}\"")) {
                shapes[k] += 1;
            }
        }
    }
    assert!(compared >= 30, "only {compared} grasps compared");
    assert!(shapes.iter().all(|&c| c >= 5), "{shapes:?}");
}

/// The hand with its thumb replaced by a two-joint finger at base angle `angle`: a grasp that
/// mixes two- and three-joint fingers.
fn mixed_hand(angle: &str) -> String {
    edit(
        &hand_at(0.41),
        "links = [0.035, 0.03, 0.02]\nangles = [0.4, 0.5, 0.3]\nbase_angle = \"-pi/2 + pi - 1.2\"",
        &format!("links = [0.035, 0.03]\nangles = [0.4, 0.5]\nbase_angle = \"{angle}\""),
    )
    .replacen("stiffness = [1.5, 1, 0.6]", "stiffness = [1.5, 1]", 1)
}

#[test]
fn a_two_joint_finger_beside_n_joint_ones_is_checked_too() {
    // Head-on from below: no collision.
    assert_eq!(
        evaluate(&mixed_hand("-pi/2 + pi - 0.9")).analysis().status,
        Status::Ok
    );
    // Its last link pointing down onto the bottom contact passes through the plate.
    let ev = evaluate(&mixed_hand("-pi/2 - 0.9"));
    assert_eq!(ev.analysis().status, Status::Collision);
    assert!(ev.analysis().h.is_some());
}
