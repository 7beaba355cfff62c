//! Integration tests of the raw TOML layer through the public API.

mod common;

use graspopt::scenario::raw::*;
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

/// A scenario that uses every key of the format: the shorthand and the general
/// chain, the three stiffness forms, and a sweep with ranges and string values.
const FULL: &str = r#"
name = "full-example_1"
description = "every key"

[object]
pose = [0.1, -0.2, "pi/6"]
mass = 0.5
com = [0, "0.01"]
gravity = [0, -9.81]

[[finger]]
name = "left"
links = [0.1, 0.08]
angles = ["theta", "-pi/4"]
types = ["revolute", "prismatic"]
tip_radius = 0.01
base_angle = "pi/2"
stiffness = [1.5, 2]
force = [1, 0]

[finger.contact]
point = [-0.05, 0]
normal = "pi"
curvature = 20
mode = "rolling"
friction = 0.5

[[finger]]
name = "right"
joints = [
  { type = "revolute", offset = [0, 0, 0], q = 0.3 },
  { type = "prismatic", offset = [0.1, 0, "pi/2"], q = "0.02" },
]
tip = [0.05, 0, 0]
tip_radius = 0.012
base = [0.2, 0, "pi"]
stiffness = [[2, 0.1], [0.1, "3"]]
force = ["-1", 0]
contact = { point = [0.05, 0], normal = 0, radius = -0.5, mode = "m" }

[[finger]]
name = "third"
joints = [{ q = 0 }, { q = 1 }]
tip = [0, 0]
tip_radius = 1
stiffness = { prismatic = [100, "2e3"] }

[finger.contact]
point = [0, 0.05]
normal = "pi/2"
mode = "sliding"

[sweep]
theta = { from = 0, to = "pi/2", steps = 5 }
m = { values = ["sliding", "rolling"] }
k = { values = [1, 2.5] }

[sweep.alpha]
from = -1
to = 1
steps = 3

[select]
objective = "lambda_min"
scale = [0.001, 0.001, "pi/180"]
top = 5

[forces]
assign = "min_norm"
grip = 1
limit = 10

[output]
detail = true
"#;

fn num(v: f64) -> RawNum {
    RawNum::Num(v)
}

fn ex(s: &str) -> RawNum {
    RawNum::Expr(s.to_owned())
}

/// Parses `src`, expecting a schema error; returns (path, line, msg).
fn schema_err(src: &str) -> (String, Option<usize>, String) {
    match parse_raw(src) {
        Err(RawError::Schema { path, line, msg }) => (path, line, msg),
        other => panic!("expected a schema error, got {other:?}"),
    }
}

/// A minimal valid scenario: one finger, one contact.
const MINIMAL: &str = r#"name = "t"

[[finger]]
name = "a"
links = [1, 1]
angles = [0, "pi/2"]
tip_radius = 0.01
stiffness = [1, 2]

[finger.contact]
point = [0, 1]
normal = 0
mode = "rolling"
"#;

/// MINIMAL with `from` replaced by `to` (exactly once).
fn edit(from: &str, to: &str) -> String {
    common::edit(MINIMAL, from, to)
}

#[test]
fn full_scenario_parses_every_key() {
    let s = parse_raw(FULL).unwrap();
    assert_eq!(s.name, "full-example_1");
    assert_eq!(s.description.as_deref(), Some("every key"));

    let object = s.object.unwrap();
    assert_eq!(object.pose, Some(vec![num(0.1), num(-0.2), ex("pi/6")]));
    assert_eq!(object.mass, Some(num(0.5)));
    assert_eq!(object.com, Some(vec![num(0.0), ex("0.01")]));
    assert_eq!(object.gravity, Some(vec![num(0.0), num(-9.81)]));

    assert_eq!(s.finger.len(), 3);
    let left = &s.finger[0];
    assert_eq!(left.name, "left");
    assert_eq!(left.links, Some(vec![num(0.1), num(0.08)]));
    assert_eq!(left.angles, Some(vec![ex("theta"), ex("-pi/4")]));
    assert_eq!(
        left.types,
        Some(vec!["revolute".to_owned(), "prismatic".to_owned()])
    );
    assert_eq!(left.joints, None);
    assert_eq!(left.tip, None);
    assert_eq!(left.tip_radius, num(0.01));
    assert_eq!(left.base_angle, Some(ex("pi/2")));
    assert_eq!(left.base, None);
    assert_eq!(
        left.stiffness,
        RawStiffness::Diagonal(vec![num(1.5), num(2.0)])
    );
    assert_eq!(left.force, Some(vec![num(1.0), num(0.0)]));
    assert_eq!(
        left.contact,
        RawContact {
            point: Some(vec![num(-0.05), num(0.0)]),
            normal: Some(ex("pi")),
            at: None,
            curvature: Some(num(20.0)),
            radius: None,
            mode: "rolling".into(),
            friction: Some(num(0.5)),
            grip: None,
            limit: None,
            push: None,
        }
    );

    let right = &s.finger[1];
    assert_eq!(right.links, None);
    assert_eq!(
        right.joints,
        Some(vec![
            RawJoint {
                kind: Some("revolute".into()),
                offset: Some(vec![num(0.0), num(0.0), num(0.0)]),
                q: Some(num(0.3)),
            },
            RawJoint {
                kind: Some("prismatic".into()),
                offset: Some(vec![num(0.1), num(0.0), ex("pi/2")]),
                q: Some(ex("0.02")),
            },
        ])
    );
    assert_eq!(right.tip, Some(vec![num(0.05), num(0.0), num(0.0)]));
    assert_eq!(right.base, Some(vec![num(0.2), num(0.0), ex("pi")]));
    assert_eq!(
        right.stiffness,
        RawStiffness::Full(vec![vec![num(2.0), num(0.1)], vec![num(0.1), ex("3")]])
    );
    assert_eq!(right.force, Some(vec![ex("-1"), num(0.0)]));
    assert_eq!(right.contact.radius, Some(num(-0.5)));
    assert_eq!(right.contact.curvature, None);
    assert_eq!(right.contact.mode, "m");
    assert_eq!(right.contact.friction, None);

    let third = &s.finger[2];
    assert_eq!(
        third
            .joints
            .as_ref()
            .map(|j| j.iter().map(|j| j.kind.clone()).collect::<Vec<_>>()),
        Some(vec![None, None])
    );
    assert_eq!(
        third.stiffness,
        RawStiffness::Prismatic(vec![num(100.0), ex("2e3")])
    );

    // Sweep variables come in declaration order, not key order.
    let sweep = s.sweep.unwrap();
    let names: Vec<&str> = sweep.0.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, ["theta", "m", "k", "alpha"]);
    assert_eq!(
        sweep.0[0].1,
        RawSweepVar {
            from: Some(num(0.0)),
            to: Some(ex("pi/2")),
            steps: Some(5),
            values: None,
        }
    );
    assert_eq!(
        sweep.0[1].1.values,
        Some(vec![
            RawValue::Str("sliding".into()),
            RawValue::Str("rolling".into())
        ])
    );
    assert_eq!(
        sweep.0[2].1.values,
        Some(vec![RawValue::Num(1.0), RawValue::Num(2.5)])
    );
    assert_eq!(sweep.0[3].1.from, Some(num(-1.0)));
    assert_eq!(sweep.0[3].1.steps, Some(3));

    let select = s.select.unwrap();
    assert_eq!(select.objective.as_deref(), Some("lambda_min"));
    assert_eq!(
        select.scale,
        Some(vec![num(0.001), num(0.001), ex("pi/180")])
    );
    assert_eq!(select.top, Some(5));

    let forces = s.forces.unwrap();
    assert_eq!(forces.assign.as_deref(), Some("min_norm"));
    assert_eq!(forces.grip, Some(num(1.0)));
    assert_eq!(forces.limit, Some(num(10.0)));

    assert_eq!(s.output.unwrap().detail, Some(true));
}

#[test]
fn minimal_scenario_defaults() {
    let s = parse_raw(MINIMAL).unwrap();
    assert_eq!(s.description, None);
    assert_eq!(s.object, None);
    assert_eq!(s.sweep, None);
    assert_eq!(s.select, None);
    assert_eq!(s.forces, None);
    assert_eq!(s.output, None);
    // No finger at all is the validator's business, not a parse error.
    let s = parse_raw("name = \"x\"").unwrap();
    assert!(s.finger.is_empty());
}

#[test]
fn sweep_order_is_declaration_order() {
    let src = "name = 'x'\n[sweep.zeta]\nvalues = [1]\n[sweep]\nb = { values = [2] }\na = { values = [3] }\n";
    let sweep = parse_raw(src).unwrap().sweep.unwrap();
    let names: Vec<&str> = sweep.0.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, ["zeta", "b", "a"]);
}

#[test]
fn non_finite_floats_are_accepted_here() {
    let s = parse_raw(&edit("normal = 0", "normal = nan\ncurvature = -inf")).unwrap();
    assert!(matches!(s.finger[0].contact.normal, Some(RawNum::Num(v)) if v.is_nan()));
    assert_eq!(s.finger[0].contact.curvature, Some(num(f64::NEG_INFINITY)));
}

#[test]
fn syntax_error_has_line_and_column() {
    let src = "name = \"t\"\n\n[object]\nmass = = 3\n";
    match parse_raw(src) {
        Err(RawError::Syntax { line, column, msg }) => {
            assert_eq!(line, 4);
            assert_eq!(column, 8);
            assert!(!msg.is_empty());
        }
        other => panic!("{other:?}"),
    }
    let err = parse_raw("name = \"t\"\nx = [1, 2\n").unwrap_err();
    assert!(
        err.to_string()
            .starts_with("line 2, column 10: TOML syntax error: "),
        "{err}"
    );
}

#[test]
fn duplicate_key_is_a_syntax_error() {
    let err = parse_raw(&edit("normal = 0", "normal = 0\nnormal = 1")).unwrap_err();
    assert_eq!(
        err,
        RawError::Syntax {
            line: 13,
            column: 1,
            msg: "duplicate key `normal`".into()
        }
    );
    // A table defined twice is a duplicate too.
    let err = parse_raw("name = 'x'\n[object]\nmass = 1\n[object]\ncom = [0, 0]\n").unwrap_err();
    assert!(matches!(err, RawError::Syntax { line: 4, .. }), "{err:?}");
}

#[test]
fn unknown_key_in_each_table() {
    let cases: Vec<(String, &str, usize, &str)> = vec![
        // (source, path, line, message)
        (
            edit("name = \"t\"", "name = \"t\"\nnmae = 1"),
            "nmae",
            2,
            "unknown key `nmae` (did you mean `name`?)",
        ),
        (
            format!("{MINIMAL}[object]\nmas = 1\n"),
            "object.mas",
            15,
            "unknown key `mas` (did you mean `mass`?)",
        ),
        (
            edit("tip_radius = 0.01", "tip_radius = 0.01\ntip_radious = 1"),
            "finger[0].tip_radious",
            8,
            "unknown key `tip_radious` (did you mean `tip_radius`?)",
        ),
        (
            edit(
                "links = [1, 1]\nangles = [0, \"pi/2\"]",
                "joints = [{ q = 0 }, { q = 1, ofset = [0, 0, 0] }]\ntip = [1, 0]",
            ),
            "finger[0].joints[1].ofset",
            5,
            "unknown key `ofset` (did you mean `offset`?)",
        ),
        (
            edit("stiffness = [1, 2]", "stiffness = { prismatik = [1, 2] }"),
            "finger[0].stiffness.prismatik",
            8,
            "unknown key `prismatik` (did you mean `prismatic`?)",
        ),
        (
            edit("normal = 0", "normal = 0\ncurvatur = 1"),
            "finger[0].contact.curvatur",
            13,
            "unknown key `curvatur` (did you mean `curvature`?)",
        ),
        (
            format!("{MINIMAL}[sweep.theta]\nfrom = 0\nto = 1\nstep = 3\n"),
            "sweep.theta.step",
            17,
            "unknown key `step` (did you mean `steps`?)",
        ),
        (
            format!("{MINIMAL}[select]\nobjectiv = 'lambda_min'\n"),
            "select.objectiv",
            15,
            "unknown key `objectiv` (did you mean `objective`?)",
        ),
        (
            format!("{MINIMAL}[forces]\ngrap = 1\n"),
            "forces.grap",
            15,
            "unknown key `grap` (did you mean `grip`?)",
        ),
        (
            format!("{MINIMAL}[output]\ndetails = true\n"),
            "output.details",
            15,
            "unknown key `details` (did you mean `detail`?)",
        ),
        // Nothing close: no suggestion.
        (
            format!("{MINIMAL}[output]\nverbose = true\n"),
            "output.verbose",
            15,
            "unknown key `verbose`",
        ),
    ];
    for (src, path, line, msg) in cases {
        assert_eq!(
            schema_err(&src),
            (path.to_owned(), Some(line), msg.to_owned()),
            "{src}"
        );
    }
}

#[test]
fn unknown_key_display_names_the_table() {
    let src = format!(
        "{MINIMAL}\n[[finger]]\nname = 'b'\nlinks = [1, 1]\nangles = [0, 0]\ntip_radius = 1\nstiffness = [1, 1]\n[finger.contact]\npoint = [0, 0]\nnormal = 0\nmode = 'sliding'\ncurvatur = 2\n"
    );
    let err = parse_raw(&src).unwrap_err();
    assert_eq!(
        err.to_string(),
        "finger[1].contact: unknown key `curvatur` (did you mean `curvature`?) (line 25)"
    );
    let err = parse_raw(&edit("name = \"t\"", "name = \"t\"\nnmae = 1")).unwrap_err();
    assert_eq!(
        err.to_string(),
        "unknown key `nmae` (did you mean `name`?) (line 2)"
    );
}

#[test]
fn missing_required_key() {
    assert_eq!(
        schema_err(&edit("tip_radius = 0.01\n", "")),
        (
            "finger[0]".into(),
            Some(3),
            "missing key `tip_radius`".into()
        )
    );
    assert_eq!(
        schema_err(&edit("mode = \"rolling\"\n", "")),
        (
            "finger[0].contact".into(),
            Some(10),
            "missing key `mode`".into()
        )
    );
    assert_eq!(
        schema_err(&edit("name = \"t\"\n", "")),
        (String::new(), None, "missing key `name`".into())
    );
    let err = parse_raw(&edit("stiffness = [1, 2]\n", "")).unwrap_err();
    assert_eq!(
        err.to_string(),
        "finger[0]: missing key `stiffness` (line 3)"
    );
    // A joint without `q` is valid raw input since fixed hands may leave joint values to
    // inverse kinematics; a `q` given for some joints only is a validation error
    // (tests/plan_hands.rs).
    let raw = parse_raw(&edit(
        "links = [1, 1]\nangles = [0, \"pi/2\"]",
        "joints = [{ q = 0 }, { type = 'revolute' }]\ntip = [1, 0]",
    ))
    .unwrap();
    assert_eq!(raw.finger[0].joints.as_ref().unwrap()[1].q, None);
    // An empty prismatic table.
    let (path, _, msg) = schema_err(&edit("stiffness = [1, 2]", "stiffness = {}"));
    assert_eq!(
        (path.as_str(), msg.as_str()),
        ("finger[0].stiffness", "missing key `prismatic`")
    );
}

#[test]
fn wrong_type() {
    let cases: Vec<(String, &str, usize, &str)> = vec![
        (
            edit("name = \"t\"", "name = 3"),
            "name",
            1,
            "expected a string, found integer `3`",
        ),
        (
            edit("mode = \"rolling\"", "mode = true"),
            "finger[0].contact.mode",
            13,
            "expected a string, found boolean `true`",
        ),
        (
            edit("normal = 0", "normal = [0]"),
            "finger[0].contact.normal",
            12,
            "expected a number or an expression string, found an array",
        ),
        (
            edit("links = [1, 1]", "links = 1"),
            "finger[0].links",
            5,
            "expected an array, found integer `1`",
        ),
        (
            format!("{MINIMAL}[object]\npose = {{ x = 1 }}\n"),
            "object.pose",
            15,
            "expected an array, found a table",
        ),
        (
            format!("{MINIMAL}[sweep]\nx = {{ from = 0, to = 1, steps = 2.5 }}\n"),
            "sweep.x.steps",
            15,
            "expected an integer, found float `2.5`",
        ),
        (
            format!("{MINIMAL}[sweep]\nx = 3\n"),
            "sweep.x",
            15,
            "expected a table `{ from, to, steps }` or `{ values = [...] }`, found integer `3`",
        ),
        (
            format!("{MINIMAL}[select]\ntop = '10'\n"),
            "select.top",
            15,
            "expected an integer, found string \"10\"",
        ),
        (
            format!("{MINIMAL}[output]\ndetail = 'yes'\n"),
            "output.detail",
            15,
            "expected a boolean, found string \"yes\"",
        ),
        (
            edit("stiffness = [1, 2]", "stiffness = 5"),
            "finger[0].stiffness",
            8,
            "expected a diagonal `[s1, s2]`, a matrix `[[s11, s12], [s21, s22]]` or a table `{ prismatic = [sx, sy] }`, found integer `5`",
        ),
        (
            edit("stiffness = [1, 2]", "stiffness = [1, [2, 0]]"),
            "finger[0].stiffness",
            8,
            "a stiffness array mixes numbers and rows: write a diagonal `[s1, s2]` or a matrix `[[s11, s12], [s21, s22]]`",
        ),
        (
            edit("normal = 0", "normal = 1979-05-27"),
            "finger[0].contact.normal",
            12,
            "expected a number or an expression string, found a date-time",
        ),
        (
            "name = 'x'\nfinger = { name = 'a' }\n".to_owned(),
            "finger",
            2,
            "expected an array, found a table",
        ),
    ];
    for (src, path, line, msg) in cases {
        assert_eq!(
            schema_err(&src),
            (path.to_owned(), Some(line), msg.to_owned()),
            "{src}"
        );
    }
    let err = parse_raw(&edit("mode = \"rolling\"", "mode = true")).unwrap_err();
    assert_eq!(
        err.to_string(),
        "finger[0].contact.mode: expected a string, found boolean `true` (line 13)"
    );
}

#[test]
fn wrong_type_inside_an_array_element() {
    let cases: Vec<(String, &str, usize)> = vec![
        (
            edit("angles = [0, \"pi/2\"]", "angles = [0, true]"),
            "finger[0].angles[1]",
            6,
        ),
        (
            format!("{MINIMAL}[object]\npose = [0, 0, [1]]\n"),
            "object.pose[2]",
            15,
        ),
        (
            edit("stiffness = [1, 2]", "stiffness = [[1, 2], [3, false]]"),
            "finger[0].stiffness[1][1]",
            8,
        ),
        (
            edit("stiffness = [1, 2]", "stiffness = { prismatic = [1, {}] }"),
            "finger[0].stiffness.prismatic[1]",
            8,
        ),
        (
            format!("{MINIMAL}[sweep]\nm = {{ values = ['a', true] }}\n"),
            "sweep.m.values[1]",
            15,
        ),
        (
            edit("links = [1, 1]", "links = [1, 1]\ntypes = ['revolute', 1]"),
            "finger[0].types[1]",
            6,
        ),
    ];
    for (src, want_path, want_line) in cases {
        let (path, line, msg) = schema_err(&src);
        assert_eq!((path.as_str(), line), (want_path, Some(want_line)), "{src}");
        assert!(msg.starts_with("expected "), "{msg}");
        assert!(msg.contains(", found "), "{msg}");
    }
    // Indices count [[finger]] tables from 0.
    let second = format!(
        "{MINIMAL}\n[[finger]]\nname = 'b'\nlinks = [1, 1]\nangles = [0, 0]\ntip_radius = 1\nstiffness = [1, 1]\n[finger.contact]\npoint = [0, 'x', false]\nnormal = 0\nmode = 'sliding'\n"
    );
    let (path, line, _) = schema_err(&second);
    assert_eq!(
        (path.as_str(), line),
        ("finger[1].contact.point[2]", Some(22))
    );
}

/// The bytes that [`no_panics_on_mangled_input`] writes into the full scenario.
const REPLACEMENTS: &[u8] = b" =[]{}\"'.,#\n0x-";

/// One edit of the full scenario: truncate it at a byte, overwrite a byte, or remove one.
#[derive(Clone, Copy, Debug)]
enum Mangle {
    Truncate(usize),
    Overwrite(usize, u8),
    Remove(usize),
}

fn mangle() -> impl Strategy<Value = Mangle> {
    let at = 0..FULL.len();
    prop_oneof![
        at.clone().prop_map(Mangle::Truncate),
        (at.clone(), prop::sample::select(REPLACEMENTS))
            .prop_map(|(at, b)| Mangle::Overwrite(at, b)),
        at.prop_map(Mangle::Remove),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 1500, rng_seed: RngSeed::Fixed(12345), ..ProptestConfig::default() })]

    /// Truncations and single-byte edits of a full scenario never panic, and every error
    /// they give has a message.
    #[test]
    fn no_panics_on_mangled_input(edit in mangle()) {
        let mut mangled = FULL.as_bytes().to_vec();
        match edit {
            Mangle::Truncate(at) => mangled.truncate(at),
            Mangle::Overwrite(at, b) => mangled[at] = b,
            Mangle::Remove(at) => {
                mangled.remove(at);
            }
        }
        let text = String::from_utf8_lossy(&mangled);
        if let Err(err) = parse_raw(&text) {
            prop_assert!(!err.to_string().is_empty(), "an error without a message");
        }
    }
}
