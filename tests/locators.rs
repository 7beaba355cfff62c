//! Locators (`locator = true`, the paper's prismatic model at the contact) and per-contact
//! force bounds (`[finger.contact] grip`, `limit`, `push`): H against Eqs. 70–71 and 77–78 and
//! against the equivalent prismatic chain, the exact route, the forbidden keys, the outputs, a
//! clamp of set force under every assigning method, and collision through the tip circle.

mod common;

use common::{analyze, clamp_fixture, edit, example1_prismatic, rejects, run_json, sweep_text};
use graspopt::model::status::Status;

/// Example 1 (Sec. 9) with two locators at its contacts: κo = 100, r_f = 0.005, forces
/// ±[fx, 0], springs [sx, sy] along the contact normal and tangent.
fn example1_locators(mode: &str, fx: f64, sx: f64, sy: f64) -> String {
    let pin = |name: &str, x: f64, normal: &str, f: f64| {
        format!(
            r#"
[[finger]]
name = "{name}"
locator = true
tip_radius = 0.005
stiffness = {{ prismatic = [{sx:e}, {sy:e}] }}
force = [{f:e}, 0]
[finger.contact]
point = [{x:e}, 0]
normal = "{normal}"
curvature = 100
mode = "{mode}"
"#
        )
    };
    format!(
        "name = \"ex1l\"\n{}{}",
        pin("f1", 0.02, "0", fx),
        pin("f2", -0.02, "pi", -fx)
    )
}

fn max_abs_diff(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> f64 {
    (0..3)
        .flat_map(|r| (0..3).map(move |c| (a[r][c] - b[r][c]).abs()))
        .fold(0.0, f64::max)
}

fn rows(h: &graspopt::math::geometry::Mat3) -> [[f64; 3]; 3] {
    [0, 1, 2].map(|r| [0, 1, 2].map(|c| h[(r, c)]))
}

/// Eq. (71), sliding: `H = diag[2 s_x, −400 s_y f_x/(3 s_y − 200 f_x), −(s_y − 40 f_x) f_x /
/// (10 (3 s_y − 200 f_x))]`, and Eq. (78), rolling: `H = diag[2 s_x, 2 s_y, (3 s_y − 125 f_x) /
/// 3750]`, written out.
#[test]
fn a_locator_pair_has_the_h_of_eqs_71_and_78() {
    for (sx, sy) in [(1000.0, 2000.0), (500.0, 3000.0)] {
        for fx in [1.0, 3.0, 10.0] {
            let d = 3.0 * sy - 200.0 * fx;
            let eq71 = [
                [2.0 * sx, 0.0, 0.0],
                [0.0, -400.0 * sy * fx / d, 0.0],
                [0.0, 0.0, -(sy - 40.0 * fx) * fx / (10.0 * d)],
            ];
            let eq78 = [
                [2.0 * sx, 0.0, 0.0],
                [0.0, 2.0 * sy, 0.0],
                [0.0, 0.0, (3.0 * sy - 125.0 * fx) / 3750.0],
            ];
            for (mode, want) in [("sliding", eq71), ("rolling", eq78)] {
                let a = analyze(&example1_locators(mode, fx, sx, sy));
                assert_eq!(a.status, Status::Ok, "{mode}");
                let h = rows(&a.h.unwrap());
                let scale = want.iter().flatten().fold(0.0_f64, |m, v| m.max(v.abs()));
                assert!(
                    max_abs_diff(&h, &want) <= 1e-12 * scale,
                    "{mode} sx={sx} sy={sy} fx={fx}: {h:?} vs {want:?}"
                );
            }
        }
    }
}

/// The same springs as a two-joint prismatic chain (tests/common: the paper's prismatic
/// example 1, joints along the normal and the tangent) give the same H, G and τ.
#[test]
fn a_locator_pair_reproduces_the_prismatic_chain_of_example_1() {
    for mode in ["sliding", "rolling"] {
        for fx in [0.5, 3.0, 12.0] {
            let pins = analyze(&example1_locators(mode, fx, 800.0, 2500.0));
            let chain = analyze(&example1_prismatic(mode, fx, 800.0, 2500.0));
            let (hp, hc) = (rows(&pins.h.unwrap()), rows(&chain.h.unwrap()));
            let scale = hc.iter().flatten().fold(0.0_f64, |m, v| m.max(v.abs()));
            assert!(
                max_abs_diff(&hp, &hc) <= 1e-12 * scale,
                "{mode} {fx}: {hp:?} vs {hc:?}"
            );
            for (p, c) in pins.fingers().iter().zip(chain.fingers()) {
                assert!((p.stiffness.g - c.stiffness.g).amax() <= 1e-15);
                assert_eq!(p.stiffness.tau.len(), 2);
            }
        }
    }
}

/// A locator that is not on a symmetric grasp: a tilted contact on a concave surface, gravity,
/// one locator sliding and one rolling, and a finger with a chain.
const MIXED: &str = r#"
name = "mixed"
[object]
pose = [0.01, -0.02, 0.3]
mass = 0.2
com = [0.003, 0.001]
[forces]
assign = "min_norm"
grip = 2
[[finger]]
name = "pin"
locator = true
tip_radius = 0.006
stiffness = { prismatic = [3e3, 1.2e3] }
[finger.contact]
point = [0.03, 0.004]
normal = 0.2
curvature = -40
mode = "sliding"
[[finger]]
name = "rest"
locator = true
tip_radius = 0.004
stiffness = { prismatic = [5e3, 4e3] }
[finger.contact]
point = [-0.025, -0.01]
normal = 3.4
curvature = 60
mode = "rolling"
friction = 0.6
[[finger]]
name = "top"
links = [0.04, 0.03]
angles = [1.2, 0.9]
tip_radius = 0.005
stiffness = [2, 1.5]
[finger.contact]
point = [0.0, 0.03]
normal = "pi/2"
curvature = 30
mode = "rolling"
friction = 0.6
"#;

fn toml_file(text: &str) -> (tempfile::TempDir, String) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.toml");
    std::fs::write(&path, text).unwrap();
    let p = path.to_str().unwrap().to_owned();
    (dir, p)
}

#[test]
fn the_exact_route_agrees_on_locators() {
    let cases = [
        MIXED.to_owned(),
        example1_locators("sliding", 3.0, 1000.0, 2000.0),
        example1_locators("rolling", 3.0, 1000.0, 2000.0),
    ];
    for text in cases {
        let (_dir, path) = toml_file(&text);
        let v = run_json(&["analyze", &path, "--verify", "--format", "json"]);
        assert_eq!(v["status"], "ok", "{v}");
        let diff = v["verify"]["max_rel_diff"].as_f64().unwrap();
        assert!(diff < 1e-9, "max_rel_diff = {diff}");
    }
}

#[test]
fn locators_report_no_joints_no_base_and_their_spring_forces() {
    let (_dir, path) = toml_file(MIXED);
    let v = run_json(&["analyze", &path, "--format", "json"]);
    let pin = &v["fingers"][0];
    assert!(pin["q"].is_null() && pin["base"].is_null(), "{pin}");
    assert_eq!(pin["locator"], true);
    assert!(
        v["fingers"][2].get("locator").is_none(),
        "only locators say so"
    );
    assert!(v["fingers"][2]["q"].is_array());
    // τ = the spring forces along the contact normal and tangent: [f·n, f·t].
    for f in &v["fingers"].as_array().unwrap()[..2] {
        let force: Vec<f64> = serde_json::from_value(f["force"].clone()).unwrap();
        let tau: Vec<f64> = serde_json::from_value(f["tau"].clone()).unwrap();
        let normal = f["contact"]["normal"].as_f64().unwrap();
        let (n, t) = ([normal.cos(), normal.sin()], [-normal.sin(), normal.cos()]);
        let dot = |a: [f64; 2]| a[0] * force[0] + a[1] * force[1];
        assert!(
            (tau[0] - dot(n)).abs() <= 1e-12 * tau[0].abs().max(1.0),
            "{f}"
        );
        assert!(
            (tau[1] - dot(t)).abs() <= 1e-12 * tau[0].abs().max(1.0),
            "{f}"
        );
        assert!(tau[0] >= 2.0 - 1e-9, "the locator pushes at least the grip");
    }
    let (_d, csv) = sweep_text(MIXED);
    let text = std::fs::read_to_string(csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let row: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| row[header.iter().position(|h| *h == name).unwrap()];
    for pin in ["pin", "rest"] {
        assert_eq!(col(&format!("{pin}_q1")), "");
        assert_eq!(col(&format!("{pin}_q2")), "");
        assert_ne!(col(&format!("{pin}_tau1")), "");
        assert_eq!(col(&format!("{pin}_ok")), "true");
    }
    assert_eq!(col("top_q1"), "1.2");
    assert_eq!(col("status"), "ok");
}

const PIN: &str = r#"name = "p"
[[finger]]
name = "a"
locator = true
tip_radius = 0.005
stiffness = { prismatic = [100, 200] }
force = [1, 0]
[finger.contact]
point = [0.02, 0]
normal = 0
curvature = 0
mode = "sliding"
"#;

#[test]
fn a_locator_refuses_every_key_of_a_chain() {
    let at = "stiffness = { prismatic = [100, 200] }";
    for (key, line) in [
        ("links", "links = [0.03, 0.03]"),
        ("joints", "joints = [{ q = 0 }, { q = 0 }]"),
        ("angles", "angles = [0, 0]"),
        ("types", "types = [\"prismatic\", \"prismatic\"]"),
        ("tip", "tip = [0, 0]"),
        ("base", "base = [0, 0, 0]"),
        ("base_angle", "base_angle = 0"),
        ("branch", "branch = \"high\""),
        ("limits", "limits = [[0, 1], [0, 1]]"),
    ] {
        let text = edit(PIN, at, &format!("{at}\n{line}"));
        rejects(
            "pin.toml",
            &text,
            &[&format!("finger[0].{key}"), "locator", "does not apply"],
        );
    }
    for other in ["[100, 200]", "[[100, 0], [0, 200]]"] {
        let text = edit(PIN, "{ prismatic = [100, 200] }", other);
        rejects(
            "pin.toml",
            &text,
            &["finger[0].stiffness", "prismatic = [s_normal, s_tangent]"],
        );
    }
    rejects(
        "pin.toml",
        &edit(PIN, "[100, 200] }", "[100, 0] }"),
        &["finger[0].stiffness.prismatic", "must be > 0"],
    );
    rejects(
        "pin.toml",
        &edit(PIN, "force = [1, 0]\n", ""),
        &["finger[0]", "missing `force`"],
    );
    rejects(
        "pin.toml",
        &edit(PIN, "mode = \"sliding\"", "mode = \"sliding\"\npush = 20"),
        &["finger[0].contact.push", "assign = \"given\""],
    );
}

/// The normal pushes λ_i = f_i·n_i of the fingers of an analysis of `text`.
fn pushes(text: &str) -> Vec<f64> {
    let s = common::scenario(text);
    let mut ev = graspopt::run::point::PointEvaluator::new(&s);
    assert_eq!(ev.evaluate(0).status, Status::Ok, "{text}");
    let pose = ev.grasp().object.pose;
    ev.grasp()
        .fingers
        .iter()
        .map(|f| f.force.dot(&f.contact_frame(&pose).n))
        .collect()
}

#[test]
fn a_clamp_pushes_its_set_force_under_every_method() {
    for assign in ["min_norm", "min_max", "max_margin", "max_stability"] {
        let text = clamp_fixture(assign, "limit = 50", "push = 20");
        let lambda = pushes(&text);
        assert!(
            (lambda[2] - 20.0).abs() <= 1e-13 * 20.0,
            "{assign}: clamp λ = {}",
            lambda[2]
        );
        assert!(
            lambda[..2]
                .iter()
                .all(|&l| (1.0 - 1e-9..=50.0 + 1e-9).contains(&l)),
            "{assign}: {lambda:?}"
        );
        // Without the clamp's force the others are assigned differently: the clamp is
        // what they are assigned around.
        let free = pushes(&clamp_fixture(assign, "limit = 50", ""));
        assert!((free[2] - 20.0).abs() > 1e-3, "{assign}: {free:?}");
    }
    // With min_norm and no limit anywhere, and with the limit met by the contacts' own.
    let text = clamp_fixture("min_norm", "", "push = 20");
    assert!((pushes(&text)[2] - 20.0).abs() <= 1e-13 * 20.0);
}

#[test]
fn per_contact_grip_and_limit_are_honoured() {
    // min_norm without the contact's own grip puts the bottom locator below 8 N.
    let base = clamp_fixture("min_norm", "", "push = 20");
    assert!(pushes(&base)[1] < 8.0, "{:?}", pushes(&base));
    let gripped = edit(&base, "point = [0, -0.03]", "point = [0, -0.03]\ngrip = 8");
    let l = pushes(&gripped);
    assert!((l[1] - 8.0).abs() <= 1e-9, "{l:?}");
    // max_margin pushes as hard as it may; the left locator's own limit caps it.
    let margin = clamp_fixture("max_margin", "limit = 50", "push = 20");
    assert!(pushes(&margin)[0] > 19.0);
    let capped = edit(
        &margin,
        "point = [-0.05, 0]",
        "point = [-0.05, 0]\nlimit = 18",
    );
    let l = pushes(&capped);
    assert!(l[0] <= 18.0 + 1e-9 && l[0] >= 1.0, "{l:?}");
    // Every contact gives its own bounds: no [forces] grip or limit needed.
    let own = clamp_fixture("max_stability", "", "push = 20")
        .replace("grip = 1\n", "")
        .replace(
            "mode = \"rolling\"\nfriction = 0.5\n[[finger]]",
            "mode = \"rolling\"\nfriction = 0.5\ngrip = 1\nlimit = 40\n[[finger]]",
        );
    let l = pushes(&own);
    assert!((l[2] - 20.0).abs() <= 1e-13 * 20.0);
    assert!(
        l[..2]
            .iter()
            .all(|&x| (1.0 - 1e-9..=40.0 + 1e-9).contains(&x)),
        "{l:?}"
    );
}

#[test]
fn per_contact_force_keys_are_checked() {
    let text = clamp_fixture("max_margin", "", "push = 20");
    rejects("f.toml", &text, &["forces", "`max_margin` needs a `limit`"]);
    let no_grip = clamp_fixture("min_norm", "", "push = 20").replace("grip = 1\n", "");
    rejects("f.toml", &no_grip, &["forces", "missing `grip`"]);
    rejects(
        "f.toml",
        &clamp_fixture("min_norm", "", "push = -1"),
        &["finger[2].contact.push", "must be > 0"],
    );
    rejects(
        "f.toml",
        &clamp_fixture("min_norm", "", "grip = 5\nlimit = 4"),
        &["finger[2].contact.limit", "must be ≥ this contact's grip"],
    );
    // Swept: that point only is invalid_input.
    let swept =
        clamp_fixture("min_norm", "", "push = \"p\"") + "[sweep]\np = { values = [-1, 20] }\n";
    let s = common::scenario(&swept);
    let mut ev = graspopt::run::point::PointEvaluator::new(&s);
    assert_eq!(ev.evaluate(0).status, Status::InvalidInput);
    assert_eq!(ev.evaluate(1).status, Status::Ok);
}

/// A contact's own bound on the wrong side of the shared one it is paired with (`limit ≥ grip`
/// per contact, SCENARIO.md `[forces]` and "Forces per contact"): a scenario error naming the
/// contact's key where both are constant, the point's `invalid_input` where one is swept; a
/// `push` overrides both bounds, so it is exempt.
#[test]
fn a_contacts_own_bound_against_the_shared_one_is_a_rule() {
    for assign in ["min_norm", "max_stability"] {
        // Its own limit below [forces] grip (the clamp at 4 N at most, every contact ≥ 5 N).
        let low = clamp_fixture(assign, "limit = 50", "limit = 4").replace("grip = 1", "grip = 5");
        rejects(
            "f.toml",
            &low,
            &[
                "finger[2].contact.limit",
                "must be ≥ forces.grip",
                "got 4, with forces.grip = 5",
            ],
        );
        // Its own grip above [forces] limit.
        let high = clamp_fixture(assign, "limit = 50", "grip = 60");
        rejects(
            "f.toml",
            &high,
            &[
                "finger[2].contact.grip",
                "must be ≤ forces.limit",
                "got 60, with forces.limit = 50",
            ],
        );
        // A push overrides its own bounds: no rule against the shared ones.
        let pushed = clamp_fixture(assign, "limit = 50", "limit = 4\npush = 20");
        assert!((pushes(&pushed)[2] - 20.0).abs() <= 1e-13 * 20.0);
        // Nor between them: its own grip above its own limit, both overridden.
        let pushed = clamp_fixture(assign, "limit = 50", "grip = 30\nlimit = 4\npush = 20");
        assert!((pushes(&pushed)[2] - 20.0).abs() <= 1e-13 * 20.0);
        // Swept (the contact's limit, then the shared grip): the points that break it are
        // invalid_input with the reason, the others are solved.
        let swept_own = clamp_fixture(assign, "limit = 50", "limit = \"l\"")
            + "[sweep]\nl = { values = [0.5, 30] }\n";
        let swept_shared = clamp_fixture(assign, "limit = 50", "limit = 30")
            .replace("grip = 1", "grip = \"g\"")
            + "[sweep]\ng = { values = [40, 1] }\n";
        for text in [swept_own, swept_shared] {
            let s = common::scenario(&text);
            let mut ev = graspopt::run::point::PointEvaluator::new(&s);
            assert_eq!(ev.evaluate(0).status, Status::InvalidInput, "{assign}");
            let reason = ev.invalid_reason().unwrap();
            assert!(
                reason.contains("finger[2].contact.limit") && reason.contains("forces.grip"),
                "{reason}"
            );
            assert_eq!(ev.evaluate(1).status, Status::Ok, "{assign}");
        }
    }
}

/// An L-shaped plate: a locator on the top of its lower arm near the inner corner overlaps the
/// upright arm with its tip circle (a collision); further out it does not. No segment of a
/// chain is tested: a locator has none.
#[test]
fn a_locator_collides_through_its_tip_circle_only() {
    let plate = |x: f64, r: f64| {
        format!(
            r#"name = "l"
[object.shape]
type = "polygon"
vertices = [[0, 0], [0.1, 0], [0.1, 0.04], [0.04, 0.04], [0.04, 0.1], [0, 0.1]]
[[finger]]
name = "pin"
locator = true
tip_radius = {r}
stiffness = {{ prismatic = [1e4, 1e4] }}
force = [0, -1]
[finger.contact]
point = [{x}, 0.04]
normal = "pi/2"
curvature = 0
mode = "sliding"
"#
        )
    };
    let status = |text: &str| {
        let s = common::scenario(text);
        let mut ev = graspopt::run::point::PointEvaluator::new(&s);
        ev.evaluate(0).status
    };
    assert_eq!(status(&plate(0.045, 0.01)), Status::Collision);
    // One pin alone is not in equilibrium; what matters is that it does not collide.
    assert_eq!(status(&plate(0.08, 0.01)), Status::NotInEquilibrium);
    assert_eq!(status(&plate(0.045, 0.004)), Status::NotInEquilibrium);
}
