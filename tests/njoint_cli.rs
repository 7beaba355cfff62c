//! Fingers of n > 2 joints end to end (`docs/scenario.md` "Fingers of more than two
//! joints"): scenario errors, JSON and CSV outputs, `--verify` on the shipped n-joint
//! scenarios, the committed middle-joint sweep, analytic = exact on random scenario-level
//! grasps of 3–5-joint fingers, and the frame invariance H' = TᵀHT.

mod common;

use assert_cmd::Command;
use common::{edit, read, rejects};
use graspopt::exact::exact_stiffness;
use graspopt::math::geometry::Mat3;
use graspopt::model::status::Status;
use graspopt::run::point::PointEvaluator;
use graspopt::scenario::Scenario;
use serde_json::Value;

const THREE: &str = "scenarios/njoint_3r_two_finger.toml";
const N_JOINT_SCENARIOS: [&str; 4] = [
    "njoint_3r_two_finger",
    "njoint_4r_redundant_pair",
    "njoint_hand_three_finger_disc",
    "njoint_middle_joint_sweep",
];

fn graspopt() -> Command {
    Command::cargo_bin("graspopt").unwrap()
}

fn json(args: &[&str]) -> Value {
    common::run_json(args)
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap_or_else(|| panic!("an array: {v}"))
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

#[test]
fn joint_counts_and_lengths_are_scenario_errors_naming_field_and_value() {
    let text = read(THREE);
    rejects(
        "one_joint.toml",
        &edit(
            &text,
            "links = [0.03, 0.03, 0.02]\nangles = [\"pi/4\", \"pi/4\", \"pi/4\"]",
            "links = [0.03]\nangles = [\"pi/4\"]",
        ),
        &["finger[0].links", "at least two joints", "found 1"],
    );
    rejects(
        "angles.toml",
        &edit(
            &text,
            "angles = [\"pi/4\", \"pi/4\", \"pi/4\"]",
            "angles = [\"pi/4\", \"pi/4\"]",
        ),
        &[
            "finger[0].angles",
            "[\"pi/4\", \"pi/4\"]",
            "has 2 entries but `links` has 3",
        ],
    );
    rejects(
        "types.toml",
        &edit(
            &text,
            "angles = [\"pi/4\", \"pi/4\", \"pi/4\"]",
            "angles = [\"pi/4\", \"pi/4\", \"pi/4\"]\ntypes = [\"revolute\", \"prismatic\"]",
        ),
        &[
            "finger[0].types",
            "[\"revolute\", \"prismatic\"]",
            "has 2 entries",
        ],
    );
    let text_s = edit(
        &text,
        "stiffness = [1, 1, 0.5]            # N·m/rad",
        "stiffness = [1, 1]",
    );
    rejects(
        "stiffness.toml",
        &text_s,
        &["finger[0].stiffness", "[1, 1]", "this finger has 3 joints"],
    );
    rejects(
        "stiffness_rows.toml",
        &edit(
            &text,
            "stiffness = [1, 1, 0.5]            # N·m/rad",
            "stiffness = [[1, 0, 0], [0, 1, 0]]",
        ),
        &["finger[0].stiffness", "has 2 rows", "3 joints"],
    );
    rejects(
        "not_spd.toml",
        &edit(
            &text,
            "stiffness = [1, 1, 0.5]            # N·m/rad",
            "stiffness = [[1, 2, 0], [2, 1, 0], [0, 0, 1]]",
        ),
        &["finger[0].stiffness", "symmetric positive definite"],
    );
    // A fixed base with n > 2 needs the joint values; `branch` is for two-joint fingers.
    let fixed = edit(
        &text,
        "angles = [\"pi/4\", \"pi/4\", \"pi/4\"]",
        "base = [0.05, -0.05, 0]",
    );
    rejects(
        "fixed.toml",
        &fixed,
        &[
            "finger[0]",
            "fixed `base` with 3 joints needs the joint values",
        ],
    );
    rejects(
        "branch.toml",
        &edit(
            &text,
            "angles = [\"pi/4\", \"pi/4\", \"pi/4\"]",
            "angles = [\"pi/4\", \"pi/4\", \"pi/4\"]\nbranch = \"low\"",
        ),
        &["finger[0].branch", "two-joint fingers"],
    );
}

#[test]
fn json_reports_n_entries_and_the_internal_freedom() {
    for (index, mode, dof) in [("0", "sliding", 2), ("1", "rolling", 1)] {
        let v = json(&["analyze", THREE, "--format", "json", "--index", index]);
        assert_eq!(v["status"], "ok");
        for f in v["fingers"].as_array().unwrap() {
            assert_eq!(f["mode"], mode);
            assert_eq!(f["n_joints"], 3);
            assert_eq!(f["internal_dof"], dof);
            assert_eq!(f["internal_stable"], true);
            let (tau, q_c, q, q_rest) = (
                floats(&f["tau"]),
                floats(&f["q_c"]),
                floats(&f["q"]),
                floats(&f["q_rest"]),
            );
            assert_eq!(tau.len(), 3);
            let s = f["joint_stiffness"].as_array().unwrap();
            assert_eq!(s.len(), 3);
            for j in 0..3 {
                // q_c = S⁻¹ τ with the diagonal S of the file; q̄ = q − q_c.
                let sjj = s[j][j].as_f64().unwrap();
                assert!((q_c[j] * sjj - tau[j]).abs() <= 1e-15, "{f}");
                assert_eq!(q_rest[j], q[j] - q_c[j]);
            }
            assert_eq!(f["u_alpha_alpha"].is_null(), mode == "rolling");
        }
    }
    // A two-joint scenario reports the same keys, with two entries.
    let v = json(&[
        "analyze",
        "scenarios/paper_ex1_sliding.toml",
        "--format",
        "json",
    ]);
    let f = &v["fingers"][0];
    assert_eq!(f["n_joints"], 2);
    assert_eq!(f["internal_dof"], 1);
    assert_eq!(f["internal_stable"], true);
    assert_eq!(floats(&f["tau"]).len(), 2);
}

#[test]
fn csv_has_a_column_per_joint() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("n.csv");
    graspopt()
        .args(["sweep", THREE, "--quiet", "-o", out.to_str().unwrap()])
        .assert()
        .success();
    let text = std::fs::read_to_string(&out).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    for name in ["f1", "f2"] {
        let at = |c: &str| {
            header
                .iter()
                .position(|h| *h == format!("{name}_{c}"))
                .unwrap_or_else(|| panic!("{name}_{c} in {header:?}"))
        };
        assert_eq!(at("tau2"), at("tau1") + 1);
        assert_eq!(at("tau3"), at("tau1") + 2);
        assert_eq!(at("u_aa"), at("tau1") + 3);
        assert_eq!(at("q3"), at("q1") + 2);
        assert_eq!(at("px"), at("q1") + 3);
    }
    let rows: Vec<Vec<&str>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(rows.len(), 2);
    for row in &rows {
        assert_eq!(row.len(), header.len());
    }
    // Rows equal `analyze` of the same point.
    let v = json(&["analyze", THREE, "--format", "json", "--index", "1"]);
    let tau = floats(&v["fingers"][0]["tau"]);
    let t3 = header.iter().position(|h| *h == "f1_tau3").unwrap();
    assert_eq!(rows[1][t3].parse::<f64>().unwrap(), tau[2]);
}

#[test]
fn verify_agrees_on_every_shipped_n_joint_scenario() {
    for name in N_JOINT_SCENARIOS {
        let path = format!("scenarios/{name}.toml");
        let s = Scenario::from_toml(&read(&path)).unwrap();
        for index in 0..s.len().min(3) {
            let v = json(&[
                "analyze",
                &path,
                "--format",
                "json",
                "--verify",
                "--index",
                &index.to_string(),
            ]);
            let d = v["verify"]["max_rel_diff"]
                .as_f64()
                .unwrap_or_else(|| panic!("{name} {index}: {}", v["verify"]));
            assert!(d <= 1e-9, "{name} point {index}: max_rel_diff {d}");
        }
    }
}

#[test]
fn the_committed_middle_joint_sweep_is_reproduced() {
    let name = "njoint_middle_joint_sweep";
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join(format!("{name}.csv"));
    graspopt()
        .args([
            "sweep",
            &format!("scenarios/{name}.toml"),
            "--quiet",
            "-o",
            out.to_str().unwrap(),
        ])
        .assert()
        .success();
    for ext in ["csv", "best.csv"] {
        let committed = std::fs::read(format!("results/{name}.{ext}")).unwrap();
        let fresh = std::fs::read(dir.path().join(format!("{name}.{ext}"))).unwrap();
        assert!(
            fresh == committed,
            "results/{name}.{ext} is stale: rerun `graspopt sweep scenarios/{name}.toml`"
        );
    }
}

/// A small deterministic generator (xorshift64*), so that the random grasps are the same on
/// every run.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
    fn pick<T: Copy>(&mut self, items: &[T]) -> T {
        items[((self.next() * items.len() as f64) as usize).min(items.len() - 1)]
    }
}

/// A random grasp as scenario text: 2–3 fingers of 3–5 joints (`joints` form, mixed R/P,
/// offsets), contacts whose normals pass through the object origin (so that `min_norm` finds
/// forces in equilibrium), each sliding or rolling, curvature of either sign or 0, an object
/// pose, and gravity on a mass at the origin.
fn random_scenario(rng: &mut Rng) -> String {
    let fingers = rng.pick(&[2usize, 3]);
    let mass = rng.pick(&[0.0, 0.05, 0.2]);
    let mut text = format!(
        "name = \"random\"\n[object]\npose = [{}, {}, {}]\nmass = {mass}\n[forces]\nassign = \"min_norm\"\ngrip = {}\n",
        rng.range(-0.05, 0.05),
        rng.range(-0.05, 0.05),
        rng.range(-3.0, 3.0),
        rng.range(0.5, 4.0),
    );
    let start = rng.range(-3.1, 3.1);
    for i in 0..fingers {
        let n = rng.pick(&[3usize, 4, 5]);
        let mut joints = Vec::new();
        let mut diag = Vec::new();
        for j in 0..n {
            let prismatic = rng.next() < 0.25;
            let offset = if j == 0 {
                "[0, 0, 0]".to_owned()
            } else {
                format!(
                    "[{}, {}, {}]",
                    rng.range(0.008, 0.035),
                    rng.range(-0.008, 0.008),
                    rng.range(-1.2, 1.2)
                )
            };
            let (kind, q, s) = if prismatic {
                (
                    "prismatic",
                    rng.range(-0.01, 0.01),
                    rng.range(300.0, 3000.0),
                )
            } else {
                ("revolute", rng.range(-1.5, 1.5), rng.range(0.3, 3.0))
            };
            joints.push(format!(
                "{{ type = \"{kind}\", offset = {offset}, q = {q} }}"
            ));
            diag.push(s);
        }
        // S = D^½ (I + c·(e eᵀ)) D^½ with a random coupling c: symmetric positive definite.
        let c = rng.range(0.0, 0.5);
        let rows: Vec<String> = (0..n)
            .map(|r| {
                let row: Vec<String> = (0..n)
                    .map(|k| {
                        let core = if r == k { 1.0 + c } else { c };
                        format!("{}", core * (diag[r] * diag[k]).sqrt())
                    })
                    .collect();
                format!("[{}]", row.join(", "))
            })
            .collect();
        let r_f = rng.range(0.004, 0.01);
        let kappa_o = rng.pick(&[0.0, 1.0, 1.0, -1.0]) * rng.range(20.0, 0.7 / r_f);
        let angle =
            start + 2.0 * std::f64::consts::PI * i as f64 / fingers as f64 + rng.range(-0.3, 0.3);
        let rho = rng.range(0.01, 0.03);
        let mode = rng.pick(&["sliding", "rolling"]);
        text += &format!(
            r#"
[[finger]]
name = "f{i}"
joints = [{joints}]
tip = [{tx}, {ty}]
tip_radius = {r_f}
base_angle = {base_angle}
stiffness = [{rows}]
[finger.contact]
point = [{px}, {py}]
normal = {angle}
curvature = {kappa_o}
mode = "{mode}"
friction = {mu}
"#,
            joints = joints.join(", "),
            tx = rng.range(0.008, 0.03),
            ty = rng.range(-0.005, 0.005),
            base_angle = rng.range(-3.1, 3.1),
            rows = rows.join(", "),
            px = rho * angle.cos(),
            py = rho * angle.sin(),
            mu = rng.range(0.2, 1.0),
        );
    }
    text
}

#[test]
fn analytic_equals_exact_on_random_grasps_of_three_to_five_joint_fingers() {
    let mut rng = Rng(0x6e6a_6f69_6e74_7321);
    let (mut checked, mut tried) = (0, 0);
    let (mut sliding, mut rolling, mut prismatic, mut gravity, mut curv) = (0, 0, 0, 0, [0; 3]);
    while checked < 120 {
        tried += 1;
        assert!(tried < 2000, "too few well-posed random grasps: {checked}");
        let text = random_scenario(&mut rng);
        let s = Scenario::from_toml(&text).unwrap_or_else(|e| panic!("{e}\n{text}"));
        let mut ev = PointEvaluator::new(&s);
        ev.evaluate(0);
        if ev.analysis().status != Status::Ok {
            continue;
        }
        let h = ev.analysis().h.expect("H at ok");
        assert!((h - h.transpose()).amax() <= 1e-9 * h.amax(), "H symmetric");
        let mut grasp = ev.grasp().clone();
        for (f, fo) in grasp.fingers.iter_mut().zip(ev.analysis().fingers()) {
            f.force = fo.force;
        }
        let stiffness: Vec<_> = ev
            .analysis()
            .fingers()
            .iter()
            .map(|f| f.joint_stiffness.clone())
            .collect();
        let (g, he) = exact_stiffness(&grasp, &stiffness)
            .unwrap_or_else(|e| panic!("the exact route converges: {e}\n{text}"));
        let d = (h - he).amax() / h.amax();
        assert!(d <= 1e-9, "max_rel_diff {d}\n{text}");
        assert!(
            g.amax() <= 1e-9 * (1.0 + ev.analysis().g.amax()),
            "in equilibrium: {g}"
        );
        checked += 1;
        for f in &grasp.fingers {
            match f.contact.mode {
                graspopt::mechanics::contact::ContactMode::Sliding => sliding += 1,
                graspopt::mechanics::contact::ContactMode::Rolling => rolling += 1,
            }
            let k = f.contact.kappa_o;
            curv[if k < 0.0 {
                0
            } else if k == 0.0 {
                1
            } else {
                2
            }] += 1;
        }
        prismatic += text.contains("prismatic") as usize;
        gravity += (grasp.object.mass > 0.0) as usize;
    }
    assert!(
        sliding > 20 && rolling > 20,
        "{sliding} sliding, {rolling} rolling"
    );
    assert!(
        prismatic > 20 && gravity > 20,
        "{prismatic} mixed, {gravity} with gravity"
    );
    assert!(curv.iter().all(|&c| c > 10), "curvatures −/0/+: {curv:?}");
}

#[test]
fn moving_the_object_frame_transforms_h_by_t() {
    // The same grasp in Σb, described in an object frame moved by (d, φ): contact points and
    // normals in Σo change, nothing in Σb does. With ε = T ε', T = [[R_φ, −Ω d], [0, 1]].
    let text = read("scenarios/njoint_hand_three_finger_disc.toml");
    let (dx, dy, phi) = (0.004, -0.007, 0.6f64);
    let moved = |point: (&str, &str), normal: &str| -> (String, String) {
        // p' = R_φᵀ (p − d), normal' = normal − φ, written as expressions.
        (
            format!(
                "point = [\"cos({phi})*(({x}) - {dx}) + sin({phi})*(({y}) - {dy})\", \"-sin({phi})*(({x}) - {dx}) + cos({phi})*(({y}) - {dy})\"]",
                x = point.0,
                y = point.1
            ),
            format!("normal = \"{normal} - {phi}\""),
        )
    };
    let mut t2 = edit(&text, "mass = 0.05", &format!("mass = 0.05\npose = [{dx}, {dy}, {phi}]\ncom = [\"-cos({phi})*{dx} - sin({phi})*{dy}\", \"sin({phi})*{dx} - cos({phi})*{dy}\"]"));
    for a in ["-pi/2", "pi/2 - pi/4", "pi/2 + pi/4"] {
        let p = (format!("0.02*cos({a})"), format!("0.02*sin({a})"));
        let (pt, nm) = moved((&p.0, &p.1), a);
        t2 = edit(&t2, &format!("point = [\"{}\", \"{}\"]", p.0, p.1), &pt);
        t2 = edit(&t2, &format!("normal = \"{a}\""), &nm);
    }
    let h_of = |t: &str| {
        let s = Scenario::from_toml(t).unwrap_or_else(|e| panic!("{e}\n{t}"));
        let mut ev = PointEvaluator::new(&s);
        ev.evaluate(0);
        assert_eq!(ev.analysis().status, Status::Ok);
        ev.analysis().h.unwrap()
    };
    let (h, h2) = (h_of(&text), h_of(&t2));
    let (c, s) = (phi.cos(), phi.sin());
    // −Ω d = (d_y, −d_x).
    let t = Mat3::new(c, -s, dy, s, c, -dx, 0.0, 0.0, 1.0);
    let expected = t.transpose() * h * t;
    let d = (h2 - expected).amax() / expected.amax();
    assert!(d <= 1e-9, "H' vs TᵀHT: {d}\n{h2}\n{expected}");
    assert!((h2 - h2.transpose()).amax() <= 1e-9 * h2.amax());
}

#[test]
fn a_straight_three_joint_finger_is_singular_with_h_null() {
    // All joints on one line through the contact: the 2×3 Jacobian has rank 1.
    let text = edit(
        &read(THREE),
        "angles = [\"pi/4\", \"pi/4\", \"pi/4\"]",
        "angles = [\"pi\", 0, 0]",
    );
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("straight.toml");
    std::fs::write(&path, text).unwrap();
    let v = json(&["analyze", path.to_str().unwrap(), "--format", "json"]);
    assert_eq!(v["status"], "singular");
    assert!(v["H"].is_null());
    assert_eq!(v["fingers"][0]["status"], "singular");
    assert!(v["fingers"][0]["internal_stable"].is_null());
}

#[test]
fn draw_shows_every_joint_and_link_of_n_joint_fingers() {
    use graspopt::present::draw::picture::finger_geometry;
    use graspopt::present::draw::{draw_point, ModeIndex, Role};
    for (name, joints) in [
        ("njoint_4r_redundant_pair", 8),
        ("njoint_hand_three_finger_disc", 9),
    ] {
        let s = Scenario::from_toml(&read(&format!("scenarios/{name}.toml"))).unwrap();
        let mut ev = PointEvaluator::new(&s);
        ev.evaluate(0);
        for (i, f) in ev.grasp().fingers.iter().enumerate() {
            let g = finger_geometry(f, &ev.grasp().object.pose).expect("placed");
            let n = f.chain().unwrap().len();
            assert!(n > 2, "an n-joint finger");
            assert_eq!(g.joints.len(), n);
            // base, each joint's frame and moved frame, the tip centre.
            assert_eq!(g.links.len(), 2 * n + 2);
            let c = f.contact_frame(&ev.grasp().object.pose);
            assert!(
                (g.tip_centre - c.p_kf()).norm() <= 1e-12,
                "{name} finger {i}"
            );
            assert_eq!(g.links.last().copied(), Some(g.tip_centre));
        }
        let picture = draw_point(&s, 0, ModeIndex::WEAKEST);
        let drawn = picture
            .items
            .iter()
            .filter(|it| it.role == Role::Joint)
            .count();
        assert_eq!(drawn, joints, "{name}: every revolute joint is drawn");
    }
}

#[test]
fn detail_says_it_does_not_generalise_to_n_joints() {
    let v = json(&[
        "analyze", THREE, "--format", "json", "--detail", "--index", "1",
    ]);
    assert!(v["H"].is_array());
    assert!(v["detail"].is_null());
    let out = graspopt()
        .args(["analyze", THREE, "--detail", "--index", "1"])
        .output()
        .unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("two-joint closed forms") && text.contains("more than two joints"),
        "{text}"
    );
}

#[test]
fn two_and_three_joint_fingers_mix_in_one_grasp() {
    // Finger 1 keeps Example 1's two joints, finger 2 has three: each is analysed by its own
    // route, and the exact route of the whole grasp agrees.
    let text = edit(
        &read("scenarios/paper_ex1_rolling.toml"),
        "links = [0.03, 0.03]\nangles = [\"3*pi/4\", \"-pi/2\"]\ntip_radius = 0.005\nstiffness = [1, 1]",
        "links = [0.03, 0.03, 0.02]\nangles = [\"3*pi/4\", \"-pi/4\", \"-pi/4\"]\ntip_radius = 0.005\nstiffness = [1, 1, 0.5]",
    );
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("mixed.toml");
    std::fs::write(&path, &text).unwrap();
    let v = json(&[
        "analyze",
        path.to_str().unwrap(),
        "--format",
        "json",
        "--verify",
    ]);
    assert_eq!(v["status"], "ok");
    assert_eq!(v["fingers"][0]["n_joints"], 2);
    assert_eq!(v["fingers"][1]["n_joints"], 3);
    let d = v["verify"]["max_rel_diff"].as_f64().unwrap();
    assert!(d <= 1e-9, "{d}");
    // Finger 1's own stiffness is the two-joint closed form's, unchanged by finger 2.
    let alone = json(&[
        "analyze",
        "scenarios/paper_ex1_rolling.toml",
        "--format",
        "json",
    ]);
    assert_eq!(v["fingers"][0]["H"], alone["fingers"][0]["H"]);
    let out = dir.path().join("mixed.csv");
    graspopt()
        .args([
            "sweep",
            path.to_str().unwrap(),
            "--quiet",
            "-o",
            out.to_str().unwrap(),
        ])
        .assert()
        .success();
    let csv = std::fs::read_to_string(&out).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(
        header.contains("f1_tau2,f1_u_aa") && header.contains("f2_tau3,f2_u_aa"),
        "{header}"
    );
    assert!(
        header.contains("f1_q2,f1_px") && header.contains("f2_q3,f2_px"),
        "{header}"
    );
}

/// One finger model: the analysis of a mixed grasp holds, for every finger, all n entries of
/// τ, q_c and q̄, the n×n joint stiffness it used, and the planning outputs' n joint values;
/// the n-entry quantities are those of the general route for the three-joint finger and of
/// the closed forms for the two-joint one (τ = J_Lfᵀ f, q_c = S⁻¹τ, q̄ = q0 − q_c).
#[test]
fn every_finger_outcome_holds_all_its_joint_entries() {
    let text = edit(
        &read("scenarios/paper_ex1_rolling.toml"),
        "links = [0.03, 0.03]\nangles = [\"3*pi/4\", \"-pi/2\"]\ntip_radius = 0.005\nstiffness = [1, 1]",
        "links = [0.03, 0.03, 0.02]\nangles = [\"3*pi/4\", \"-pi/4\", \"-pi/4\"]\ntip_radius = 0.005\nstiffness = [[1, 0.1, 0], [0.1, 1, 0], [0, 0, 0.5]]",
    );
    let s = Scenario::from_toml(&text).unwrap();
    let mut ev = PointEvaluator::new(&s);
    ev.evaluate(0);
    let a = &ev.analysis();
    assert_eq!(a.status, Status::Ok);
    assert_eq!(a.fingers().len(), 2);
    let object = ev.grasp().object.pose;
    for (k, (finger, fo)) in ev.grasp().fingers.iter().zip(a.fingers()).enumerate() {
        let n = finger.chain().unwrap().len();
        assert_eq!(n, 2 + k);
        let st = &fo.stiffness;
        assert_eq!((st.tau.len(), st.q_c.len(), st.q_rest.len()), (n, n, n));
        let graspopt::model::Stiffness::Joint(given) = &finger.stiffness else {
            panic!("a given stiffness")
        };
        assert_eq!(&fo.joint_stiffness, given, "finger {k}: the S used");
        let contact = finger.contact_frame(&object);
        let kin = finger.place(&contact).unwrap();
        let j = kin.jacobian(contact.p);
        let q0: Vec<f64> = finger.chain().unwrap().q().collect();
        assert_eq!(a.plan()[k].q(), Some(&q0[..]), "finger {k}: q");
        for i in 0..n {
            let tau = j.column(i).dot(&fo.force);
            assert!(
                (st.tau[i] - tau).abs() <= 1e-12 * tau.abs().max(1e-3),
                "finger {k} τ{i}"
            );
            let s_qc: f64 = (0..n).map(|c| given[(i, c)] * st.q_c[c]).sum();
            assert!(
                (s_qc - st.tau[i]).abs() <= 1e-12 * tau.abs().max(1e-3),
                "finger {k} S q_c"
            );
            assert_eq!(st.q_rest[i], q0[i] - st.q_c[i], "finger {k} q̄{i}");
        }
        assert_eq!(st.internal_dof, n - 2, "rolling");
        assert_eq!(st.internal_stable, Some(true));
    }
}

#[test]
fn a_swept_n_joint_stiffness_is_used_at_every_point() {
    // One evaluator over a sweep of the third joint's stiffness (its factor is cached while S
    // stays the same) equals fresh evaluations of each value.
    let text = read(THREE);
    let swept = edit(
        &edit(
            &text,
            "mode = { values = [\"sliding\", \"rolling\"] }",
            "mode = { values = [\"rolling\"] }\nk3 = { values = [0.5, 2, 0.5] }",
        ),
        "stiffness = [1, 1, 0.5]            # N·m/rad",
        "stiffness = [[1, 0.1, 0], [0.1, 1, 0], [0, 0, \"k3\"]]",
    );
    let s = Scenario::from_toml(&swept).unwrap();
    let mut ev = PointEvaluator::new(&s);
    for (index, k3) in [(0u64, "0.5"), (1, "2"), (2, "0.5")] {
        ev.evaluate(index);
        let fixed = edit(&swept, "k3 = { values = [0.5, 2, 0.5] }", "");
        let fixed = edit(&fixed, "\"k3\"", k3);
        let one = Scenario::from_toml(&fixed).unwrap();
        let mut fresh = PointEvaluator::new(&one);
        fresh.evaluate(0);
        assert_eq!(ev.analysis().status, Status::Ok);
        assert_eq!(ev.analysis().h, fresh.analysis().h, "point {index}");
        let (a, b) = (&ev.analysis().fingers()[0], &fresh.analysis().fingers()[0]);
        assert_eq!(a, b, "point {index}");
        assert_eq!(
            ev.analysis().plan()[0],
            fresh.analysis().plan()[0],
            "point {index}"
        );
    }
}

/// Two 3R fingers (the middle-joint study) with one finger's last two joints nearly rigid,
/// stiffness [1, 1e20, 1e20]: eliminating them absorbs the soft joint, so the KKT matrix is
/// singular to working precision at some points. Those are `singular`; before, they were `ok`
/// with no H and an empty λ_min (a mutant of the fuzz target, seed 4242). At [1, 1e6, 1e6]
/// every point is `ok` and the exact route agrees.
#[test]
fn a_finger_whose_kkt_matrix_is_singular_to_rounding_is_not_ok() {
    let study = read("scenarios/njoint_middle_joint_sweep.toml");
    // Only the second finger's joints are stiffened.
    let old = "stiffness = [1, 1, 0.5]";
    let at = study.rfind(old).unwrap();
    assert_ne!(study.find(old), Some(at), "two fingers, one stiffness each");
    let stiff = |k: &str| {
        format!(
            "{}stiffness = [1, {k}, {k}]{}",
            &study[..at],
            &study[at + old.len()..]
        )
    };
    let rigid = Scenario::from_toml(&stiff("1e20")).unwrap();
    let mut ev = PointEvaluator::new(&rigid);
    let mut singular = 0;
    for i in 0..rigid.len() {
        ev.evaluate(i);
        let a = ev.analysis();
        match a.status {
            Status::Ok => assert!(
                a.h.is_some() && a.eigen.is_some(),
                "point {i}: ok without H"
            ),
            Status::Singular => singular += 1,
            other => panic!("point {i}: {other:?}"),
        }
    }
    assert!(singular > 0, "no point reached the singular KKT matrix");
    let firm = Scenario::from_toml(&stiff("1e6")).unwrap();
    let mut ev = PointEvaluator::new(&firm);
    for i in 0..firm.len() {
        ev.evaluate(i);
        assert_eq!(ev.analysis().status, Status::Ok, "point {i}");
    }
}
