//! Unit tests of the raw file types: numbers and expressions as values, the forms of
//! `stiffness`, sweep variables, and the rewritten TOML messages with their lines, columns and
//! suggestions.

use super::*;

/// Deserializes `value` as the right-hand side of `v = ...`.
fn value<T: for<'de> Deserialize<'de>>(value: &str) -> Result<T, RawError> {
    #[derive(Deserialize)]
    struct Wrap<T> {
        v: T,
    }
    let src = format!("v = {value}");
    let root = toml::de::DeTable::parse(&src).map_err(|e| RawError::Syntax {
        line: 0,
        column: 0,
        msg: e.message().to_owned(),
    })?;
    serde_path_to_error::deserialize(toml::Deserializer::from(root))
        .map(|w: Wrap<T>| w.v)
        .map_err(|e| schema_error(&src, &e))
}

fn msg_of(err: RawError) -> String {
    match err {
        RawError::Schema { msg, .. } | RawError::Syntax { msg, .. } => msg,
        e @ (RawError::NotUtf8 { .. } | RawError::TooLarge) => e.to_string(),
    }
}

#[test]
fn raw_num_accepts_numbers_and_strings() {
    assert_eq!(value::<RawNum>("3").unwrap(), RawNum::Num(3.0));
    assert_eq!(value::<RawNum>("-2.5e-1").unwrap(), RawNum::Num(-0.25));
    assert_eq!(value::<RawNum>("0x10").unwrap(), RawNum::Num(16.0));
    assert_eq!(value::<RawNum>("inf").unwrap(), RawNum::Num(f64::INFINITY));
    assert!(matches!(value::<RawNum>("nan").unwrap(), RawNum::Num(v) if v.is_nan()));
    assert_eq!(
        value::<RawNum>("'pi/4'").unwrap(),
        RawNum::Expr("pi/4".into())
    );
    assert_eq!(
        value::<RawNum>("\"\"").unwrap(),
        RawNum::Expr(String::new())
    );
    assert_eq!(
        msg_of(value::<RawNum>("true").unwrap_err()),
        "expected a number or an expression string, found boolean `true`"
    );
    assert_eq!(
        msg_of(value::<RawNum>("{}").unwrap_err()),
        "expected a number or an expression string, found a table"
    );
}

#[test]
fn raw_value_accepts_numbers_and_strings() {
    assert_eq!(value::<RawValue>("1").unwrap(), RawValue::Num(1.0));
    assert_eq!(value::<RawValue>("1.5").unwrap(), RawValue::Num(1.5));
    assert_eq!(
        value::<RawValue>("'rolling'").unwrap(),
        RawValue::Str("rolling".into())
    );
    assert_eq!(
        msg_of(value::<RawValue>("[1]").unwrap_err()),
        "expected a number or a string, found an array"
    );
}

#[test]
fn stiffness_forms() {
    use RawNum::{Expr as E, Num as N};
    assert_eq!(
        value::<RawStiffness>("[1, '2']").unwrap(),
        RawStiffness::Diagonal(vec![N(1.0), E("2".into())])
    );
    assert_eq!(
        value::<RawStiffness>("[[1, 0], [0, 1]]").unwrap(),
        RawStiffness::Full(vec![vec![N(1.0), N(0.0)], vec![N(0.0), N(1.0)]])
    );
    assert_eq!(
        value::<RawStiffness>("{ prismatic = [3, 4] }").unwrap(),
        RawStiffness::Prismatic(vec![N(3.0), N(4.0)])
    );
    // Lengths are the validator's business.
    assert_eq!(
        value::<RawStiffness>("[]").unwrap(),
        RawStiffness::Diagonal(vec![])
    );
    assert_eq!(
        value::<RawStiffness>("[[1], []]").unwrap(),
        RawStiffness::Full(vec![vec![N(1.0)], vec![]])
    );
    let err = value::<RawStiffness>("[[1, 0], 2]").unwrap_err();
    assert!(
        matches!(err, RawError::Schema { ref path, .. } if path == "v"),
        "{err:?}"
    );
    let err = value::<RawStiffness>("{ prismatic = [1, 2], extra = 1 }").unwrap_err();
    assert!(
        matches!(err, RawError::Schema { ref path, ref msg, .. }
                if path == "v.extra" && msg == "unknown key `extra`"),
        "{err:?}"
    );
    let err = value::<RawStiffness>("'diag'").unwrap_err();
    assert!(msg_of(err).starts_with("expected a diagonal `[s1, s2]`"));
    let err = value::<RawStiffness>("[[1, [2]]]").unwrap_err();
    assert!(
        matches!(err, RawError::Schema { ref path, .. } if path == "v[0][1]"),
        "{err:?}"
    );
}

#[test]
fn sweep_collects_variables() {
    let sweep =
        value::<RawSweep>("{ a = { values = [1] }, b = { from = 0, to = 1, steps = 2 } }").unwrap();
    assert_eq!(sweep.0.len(), 2);
    assert_eq!(sweep.0[1].0, "b");
    assert_eq!(sweep.0[1].1.steps, Some(2));
    assert_eq!(value::<RawSweep>("{}").unwrap(), RawSweep::default());
    let err = value::<RawSweep>("{ a = { values = [1], form = 0 } }").unwrap_err();
    assert!(
        matches!(err, RawError::Schema { ref path, ref msg, .. }
                if path == "v.a.form" && msg == "unknown key `form` (did you mean `from`?)"),
        "{err:?}"
    );
    assert_eq!(
        msg_of(value::<RawSweep>("[1]").unwrap_err()),
        "expected a table of sweep variables, found an array"
    );
}

#[test]
fn messages_are_rewritten() {
    assert_eq!(
        rewrite_message("unknown field `curvatur`, expected one of `point`, `normal`, `curvature`"),
        "unknown key `curvatur` (did you mean `curvature`?)"
    );
    assert_eq!(
        rewrite_message("unknown field `prismatik`, expected `prismatic`"),
        "unknown key `prismatik` (did you mean `prismatic`?)"
    );
    assert_eq!(
        rewrite_message("unknown field `tu`, expected `from` or `to`"),
        "unknown key `tu` (did you mean `to`?)"
    );
    assert_eq!(
        rewrite_message("unknown field `x`, there are no fields"),
        "unknown key `x`"
    );
    assert_eq!(rewrite_message("missing field `q`"), "missing key `q`");
    assert_eq!(
        rewrite_message("invalid type: sequence, expected i64"),
        "expected an integer, found an array"
    );
    assert_eq!(
        rewrite_message("invalid type: map, expected a sequence"),
        "expected an array, found a table"
    );
    assert_eq!(
        rewrite_message("invalid type: string \"a, expected b\", expected a boolean"),
        "expected a boolean, found string \"a, expected b\""
    );
    assert_eq!(rewrite_message("something else"), "something else");
}

#[test]
fn display() {
    let e = RawError::Syntax {
        line: 3,
        column: 7,
        msg: "invalid key".into(),
    };
    assert_eq!(
        e.to_string(),
        "line 3, column 7: TOML syntax error: invalid key"
    );
    let e = RawError::Schema {
        path: "finger[1].contact.curvatur".into(),
        line: Some(14),
        msg: "unknown key `curvatur` (did you mean `curvature`?)".into(),
    };
    assert_eq!(
        e.to_string(),
        "finger[1].contact: unknown key `curvatur` (did you mean `curvature`?) (line 14)"
    );
    let e = RawError::Schema {
        path: "object.pose[2]".into(),
        line: None,
        msg: "expected a number or an expression string, found boolean `true`".into(),
    };
    assert_eq!(
        e.to_string(),
        "object.pose[2]: expected a number or an expression string, found boolean `true`"
    );
    let e = RawError::Schema {
        path: String::new(),
        line: None,
        msg: "missing key `name`".into(),
    };
    assert_eq!(e.to_string(), "missing key `name`");
}

#[test]
fn lines_and_columns() {
    assert_eq!(line_col("abc", 0), (1, 1));
    assert_eq!(line_col("abc", 2), (1, 3));
    assert_eq!(line_col("a\nbc", 2), (2, 1));
    assert_eq!(line_col("a\nbc", 3), (2, 2));
    assert_eq!(line_col("a\r\nbc", 4), (2, 2));
    // Columns count characters, not bytes.
    assert_eq!(line_col("x = \"θθ\" y", 11), (1, 10));
    // Out of range offsets are clamped.
    assert_eq!(line_col("ab", 99), (1, 3));
    let err = parse_raw("name = \"θ\"\nname2 = ="); // syntax error on line 2
    assert!(
        matches!(
            err,
            Err(RawError::Syntax {
                line: 2,
                column: 9,
                ..
            })
        ),
        "{err:?}"
    );
    let err = parse_raw("s = 'θθ' x");
    assert!(
        matches!(
            err,
            Err(RawError::Syntax {
                line: 1,
                column: 10,
                ..
            })
        ),
        "{err:?}"
    );
}

#[test]
fn suggestions() {
    let keys = ["point", "normal", "curvature", "radius", "mode", "friction"];
    assert_eq!(
        suggest("curvatur", keys.into_iter()).as_deref(),
        Some("curvature")
    );
    assert_eq!(
        suggest("radus", keys.into_iter()).as_deref(),
        Some("radius")
    );
    assert_eq!(suggest("Mode", keys.into_iter()).as_deref(), Some("mode"));
    assert_eq!(
        suggest("frction", keys.into_iter()).as_deref(),
        Some("friction")
    );
    assert_eq!(suggest("xyz", keys.into_iter()), None);
    assert_eq!(suggest("", keys.into_iter()), None);
    assert_eq!(
        suggest("to", ["from", "tu"].into_iter()).as_deref(),
        Some("tu")
    );
    assert_eq!(suggest("x", ["y", "z"].into_iter()), None);
}

#[test]
fn date_times_are_named() {
    let err = value::<RawStiffness>("1979-05-27").unwrap_err();
    assert_eq!(msg_of(err), "a date-time is not allowed here");
    let err = value::<String>("07:32:00").unwrap_err();
    assert_eq!(msg_of(err), "expected a string, found a date-time");
    let err = parse_raw("name = 'x'\nobject = 1979-05-27T07:32:00Z\n").unwrap_err();
    assert_eq!(
        err.to_string(),
        "object: a date-time is not allowed here (line 2)"
    );
}

#[test]
fn a_duplicate_key_or_table_is_named() {
    let e = parse_raw("name = \"x\"\n[object]\nmass = 0\nmass = 1\n").unwrap_err();
    assert_eq!(
        e.to_string(),
        "line 4, column 1: TOML syntax error: duplicate key `mass`"
    );
    let e = parse_raw("name = \"x\"\n[object]\nmass = 0\n[object]\nmass = 1\n").unwrap_err();
    assert!(e.to_string().contains("`object`"), "{e}");
}
