//! Unit tests of the expression language: literals, precedence, constants, functions and
//! variables, constant folding, the messages of rejected expressions, and a fuzz of no panics.

use super::*;
use std::f64::consts::{E, PI};

fn ev(src: &str) -> f64 {
    ev_vars(src, &[], &[])
}

fn ev_vars(src: &str, names: &[&str], vals: &[f64]) -> f64 {
    let e = Expr::parse(src, names).unwrap_or_else(|e| panic!("{src}: {e}"));
    e.eval(vals).unwrap_or_else(|e| panic!("{src}: {e}"))
}

fn eval_err(src: &str) -> EvalError {
    Expr::parse(src, &["x"]).unwrap().eval(&[0.0]).unwrap_err()
}

fn parse_err(src: &str) -> ExprError {
    Expr::parse(src, &["theta", "x"]).unwrap_err()
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * b.abs().max(1.0)
}

#[test]
fn scenario_details() {
    assert_eq!(ev("-2^2"), -4.0);
    assert_eq!(ev("2^3^2"), 512.0);
    assert_eq!(ev("2^-1"), 0.5);
    assert_eq!(ev("2e-1"), 0.2);
    assert!(close(ev("pi/4"), PI / 4.0));
    assert!(close(ev_vars("pi - 2*theta", &["theta"], &[0.5]), PI - 1.0));
    assert!(close(ev("3*sqrt(2)"), 3.0 * 2f64.sqrt()));
    assert!(close(ev("atan2(1, 0)"), PI / 2.0));
    assert!(close(ev("atan2(0, -1)"), PI));
}

#[test]
fn literals() {
    assert_eq!(ev("3"), 3.0);
    assert_eq!(ev("2.5"), 2.5);
    assert_eq!(ev(".5"), 0.5);
    assert_eq!(ev("5."), 5.0);
    assert_eq!(ev("1.5E3"), 1500.0);
    assert_eq!(ev("1e+2"), 100.0);
    assert_eq!(ev("2.5e-3"), 0.0025);
    assert!(matches!(parse_err("1e999"), ExprError::Syntax { .. }));
    assert!(matches!(parse_err("."), ExprError::Syntax { .. }));
    assert!(matches!(parse_err("1.2.3"), ExprError::Syntax { .. }));
    // `2e` is the number 2 followed by the name `e`: implicit multiplication.
    assert!(matches!(parse_err("2e"), ExprError::Syntax { .. }));
}

#[test]
fn precedence_and_associativity() {
    assert_eq!(ev("1 + 2 * 3"), 7.0);
    assert_eq!(ev("(1 + 2) * 3"), 9.0);
    assert_eq!(ev("10 - 4 - 3"), 3.0);
    assert_eq!(ev("12 / 3 / 2"), 2.0);
    assert_eq!(ev("2 * 3 ^ 2"), 18.0);
    assert_eq!(ev("(-2)^2"), 4.0);
    assert_eq!(ev("-(2)^2"), -4.0);
    assert_eq!(ev("2^-2^2"), 1.0 / 16.0);
    assert_eq!(ev("--3"), 3.0);
    assert_eq!(ev("-3 * -2"), 6.0);
    assert_eq!(ev("2 - -3"), 5.0);
    assert_eq!(ev("(-8)^(1/3*3)"), -8.0);
    assert_eq!(ev("(-2)^3"), -8.0);
    assert_eq!(ev(" \t1\n+ 1 "), 2.0);
    assert_eq!(ev("((((1))))"), 1.0);
}

#[test]
fn constants_and_functions() {
    assert_eq!(ev("pi"), PI);
    assert_eq!(ev("e"), E);
    assert!(close(ev("sin(pi/2)"), 1.0));
    assert!(close(ev("cos(pi)"), -1.0));
    assert!(close(ev("tan(pi/4)"), 1.0));
    assert!(close(ev("asin(1)"), PI / 2.0));
    assert!(close(ev("acos(-1)"), PI));
    assert!(close(ev("atan(1)"), PI / 4.0));
    assert_eq!(ev("sqrt(16)"), 4.0);
    assert_eq!(ev("abs(-3)"), 3.0);
    assert!(close(ev("exp(1)"), E));
    assert!(close(ev("ln(e^2)"), 2.0));
    assert!(close(ev_vars("sin(x)^2 + cos(x)^2", &["x"], &[0.7]), 1.0));
    for name in FUNCTIONS {
        assert!(is_reserved(name));
    }
    for name in CONSTANTS {
        assert!(is_reserved(name));
    }
}

#[test]
fn variables() {
    let e = Expr::parse("a*b + c", &["a", "b", "c", "unused"]).unwrap();
    assert_eq!(e.eval(&[2.0, 3.0, 4.0, 0.0]).unwrap(), 10.0);
    assert!(!e.is_constant());
    assert!(e.uses_var(0) && e.uses_var(1) && e.uses_var(2));
    assert!(!e.uses_var(3));
    assert_eq!(e.source(), "a*b + c");
    assert_eq!(e.to_string(), "a*b + c");
    // Case-sensitive names.
    assert!(matches!(
        Expr::parse("Theta", &["theta"]),
        Err(ExprError::UnknownName { ref suggestion, .. }) if suggestion.as_deref() == Some("theta")
    ));
    assert!(matches!(parse_err("PI"), ExprError::UnknownName { .. }));
    // Underscores and digits.
    assert_eq!(ev_vars("_a1 + b_2", &["_a1", "b_2"], &[1.0, 2.0]), 3.0);
    // Too few values is an error, not a panic.
    let e = Expr::parse("x", &["x"]).unwrap();
    assert_eq!(e.eval(&[]), Err(EvalError::MissingVar { index: 0 }));
    assert_eq!(e.eval(&[f64::INFINITY]), Err(EvalError::NonFinite));
    assert_eq!(e.eval(&[f64::NAN]), Err(EvalError::NonFinite));
}

#[test]
fn constant_folding() {
    let e = Expr::parse("2*pi/4 + sqrt(4)", &[]).unwrap();
    assert!(e.is_constant());
    assert_eq!(e.ops.len(), 1);
    let e = Expr::parse("x + 2*3", &["x"]).unwrap();
    assert_eq!(&*e.ops, &[Op::Var(0), Op::Num(6.0), Op::Bin(BinOp::Add)]);
    // Undefined constants stay unfolded and fail at eval.
    let e = Expr::parse("1/0", &[]).unwrap();
    assert!(e.is_constant());
    assert_eq!(e.eval(&[]), Err(EvalError::DivisionByZero));
}

#[test]
fn no_implicit_multiplication() {
    for src in [
        "2pi", "2(3)", "(1)(2)", "2 x", "x 2", "pi(2)", "x(2)", "(2)x", "2 3",
    ] {
        let err = parse_err(src);
        assert!(matches!(err, ExprError::Syntax { .. }), "{src}: {err:?}");
    }
    let ExprError::Syntax { pos, msg, .. } = parse_err("2pi") else {
        panic!()
    };
    assert_eq!(pos, 1);
    assert!(msg.contains("implicit multiplication"), "{msg}");
}

#[test]
fn syntax_errors() {
    for src in [
        "",
        "   ",
        "1 +",
        "* 2",
        "(1 + 2",
        "1 + 2)",
        "sin",
        "sin 2",
        "sin(",
        "sin(1",
        "atan2(1,",
        "1 $ 2",
        "2 ** 3",
        "+1",
        "1 ^",
        ",",
        "()",
        "1,2",
        "sin(,1)",
        "atan2(1,,2)",
        "é",
        "x^^2",
    ] {
        let err = parse_err(src);
        assert!(matches!(err, ExprError::Syntax { .. }), "{src:?}: {err:?}");
        assert!(err.to_string().contains(&format!("\"{src}\"")), "{err}");
    }
    let err = parse_err("1 + * 2");
    assert_eq!(
            err.to_string(),
            "syntax error in expression \"1 + * 2\" at character 5: expected a number, a name or `(`, found `*`"
        );
    let ExprError::Syntax { pos, .. } = parse_err("θ + 1") else {
        panic!()
    };
    assert_eq!(pos, 0);
    let ExprError::Syntax { pos, .. } = parse_err("1 + θ") else {
        panic!()
    };
    assert_eq!(pos, 4);
    assert_eq!(
        parse_err("").to_string(),
        "syntax error in expression \"\" at character 1: empty expression"
    );
}

#[test]
fn unknown_names() {
    let err = parse_err("pi - 2*thta");
    assert_eq!(
        err,
        ExprError::UnknownName {
            expr: "pi - 2*thta".into(),
            name: "thta".into(),
            suggestion: Some("theta".into()),
        }
    );
    assert_eq!(
        err.to_string(),
        "unknown name `thta` in expression \"pi - 2*thta\" (did you mean `theta`?)"
    );
    let ExprError::UnknownName { suggestion, .. } = parse_err("sqr(2)") else {
        panic!()
    };
    assert_eq!(suggestion.as_deref(), Some("sqrt"));
    let ExprError::UnknownName { suggestion, .. } = parse_err("log(2)") else {
        panic!()
    };
    assert_eq!(suggestion, None);
    let ExprError::UnknownName { suggestion, .. } = parse_err("asn(1)") else {
        panic!()
    };
    assert_eq!(suggestion.as_deref(), Some("asin"));
    let err = parse_err("zzz + 1");
    assert_eq!(
        err.to_string(),
        "unknown name `zzz` in expression \"zzz + 1\""
    );
    let ExprError::UnknownName { suggestion, .. } = parse_err("y") else {
        panic!()
    };
    assert_eq!(suggestion, None);
}

#[test]
fn wrong_arg_counts() {
    for (src, func, expected, found) in [
        ("sin()", "sin", 1, 0),
        ("sin(1, 2)", "sin", 1, 2),
        ("atan2(1)", "atan2", 2, 1),
        ("atan2(1, 2, 3)", "atan2", 2, 3),
    ] {
        assert_eq!(
            parse_err(src),
            ExprError::WrongArgCount {
                expr: src.into(),
                func: func.into(),
                expected,
                found
            }
        );
    }
    assert_eq!(
        parse_err("atan2(1)").to_string(),
        "function `atan2` takes 2 arguments but 1 was given in expression \"atan2(1)\""
    );
}

#[test]
fn too_deep() {
    // A right-associative chain of variables needs one stack slot per operand.
    let names = ["x"];
    let ok = vec!["x"; MAX_STACK].join("^");
    assert!(Expr::parse(&ok, &names).is_ok());
    let deep = vec!["x"; MAX_STACK + 1].join("^");
    assert!(matches!(
        Expr::parse(&deep, &names),
        Err(ExprError::TooDeep { .. })
    ));
    // Constant chains fold away, so depth is not an issue for them.
    let folded = vec!["1"; 100].join("^");
    assert_eq!(Expr::parse(&folded, &[]).unwrap().eval(&[]), Ok(1.0));
    // Deep nesting is rejected without overflowing the parser's own stack.
    let parens = format!("{}1{}", "(".repeat(10_000), ")".repeat(10_000));
    assert!(matches!(
        Expr::parse(&parens, &[]),
        Err(ExprError::TooDeep { .. })
    ));
    let minus = format!("{}1", "-".repeat(10_000));
    assert!(matches!(
        Expr::parse(&minus, &[]),
        Err(ExprError::TooDeep { .. })
    ));
    // Long flat chains are fine (they are parsed iteratively).
    let long = vec!["x"; 10_000].join(" + ");
    assert_eq!(
        Expr::parse(&long, &names).unwrap().eval(&[1.0]),
        Ok(10_000.0)
    );
}

#[test]
fn eval_errors() {
    assert_eq!(eval_err("sqrt(x - 1)"), EvalError::Domain { func: "sqrt" });
    assert_eq!(eval_err("sqrt(-1)"), EvalError::Domain { func: "sqrt" });
    assert_eq!(eval_err("ln(0)"), EvalError::Domain { func: "ln" });
    assert_eq!(eval_err("ln(x)"), EvalError::Domain { func: "ln" });
    assert_eq!(eval_err("ln(-1)"), EvalError::Domain { func: "ln" });
    assert_eq!(eval_err("asin(2)"), EvalError::Domain { func: "asin" });
    assert_eq!(
        eval_err("acos(x - 1.5)"),
        EvalError::Domain { func: "acos" }
    );
    assert_eq!(eval_err("(-8)^(1/3)"), EvalError::Domain { func: "^" });
    assert_eq!(eval_err("(x-2)^0.5"), EvalError::Domain { func: "^" });
    assert_eq!(eval_err("1/0"), EvalError::DivisionByZero);
    assert_eq!(eval_err("1/x"), EvalError::DivisionByZero);
    assert_eq!(eval_err("1/(-x)"), EvalError::DivisionByZero);
    assert_eq!(eval_err("0^-1"), EvalError::DivisionByZero);
    assert_eq!(eval_err("x^-1"), EvalError::DivisionByZero);
    assert_eq!(eval_err("exp(1000)"), EvalError::NonFinite);
    assert_eq!(eval_err("10^400"), EvalError::NonFinite);
    assert_eq!(eval_err("1e308 * 10"), EvalError::NonFinite);
    assert_eq!(eval_err("exp(1000) - exp(1000)"), EvalError::NonFinite);
    // An intermediate overflow is an error even if the final value would be finite.
    assert_eq!(eval_err("1 / exp(1000)"), EvalError::NonFinite);
    // Edge values inside the domain.
    assert_eq!(ev("sqrt(0)"), 0.0);
    assert!(close(ev("asin(-1)"), -PI / 2.0));
    assert_eq!(ev("0^0"), 1.0);
    assert_eq!(ev("0^2"), 0.0);
    assert_eq!(
        EvalError::Domain { func: "sqrt" }.to_string(),
        "argument outside the domain of sqrt"
    );
}

#[test]
fn identifiers_and_reserved() {
    assert!(is_identifier("theta"));
    assert!(is_identifier("_x1"));
    assert!(is_identifier("A"));
    assert!(!is_identifier(""));
    assert!(!is_identifier("1x"));
    assert!(!is_identifier("a-b"));
    assert!(!is_identifier("a b"));
    assert!(!is_identifier("θ"));
    assert!(is_reserved("pi") && is_reserved("atan2") && is_reserved("ln"));
    assert!(!is_reserved("theta") && !is_reserved("Pi") && !is_reserved("log"));
}

/// Parsing and evaluating arbitrary input never panics: 20,000 strings of up to 23 bytes,
/// each byte from the expression alphabet or (one in eight) any byte, on a fixed seed.
#[test]
fn fuzz_no_panics() {
    use proptest::prelude::*;
    use proptest::test_runner::{RngSeed, TestRunner};
    use std::cell::Cell;
    const ALPHABET: &[u8] = b"0123456789.eE+-*/^(),  xpisnqrtalgbco_\t\xce\xb8";
    let byte = prop_oneof![7 => prop::sample::select(ALPHABET), 1 => any::<u8>()];
    let mut runner = TestRunner::new(ProptestConfig {
        cases: 20_000,
        rng_seed: RngSeed::Fixed(0x9E37_79B9_7F4A_7C15),
        failure_persistence: None,
        ..ProptestConfig::default()
    });
    let parsed = Cell::new(0);
    let result = runner.run(&prop::collection::vec(byte, 0..24), |bytes| {
        let src = String::from_utf8_lossy(&bytes);
        if let Ok(e) = Expr::parse(&src, &["x", "pi2"]) {
            parsed.set(parsed.get() + 1);
            let _ = e.eval(&[0.5, -1.0]);
            let _ = e.eval(&[]);
            let _ = e.is_constant();
        } else if let Err(err) = Expr::parse(&src, &["x"]) {
            prop_assert!(!err.to_string().is_empty());
        }
        Ok(())
    });
    if let Err(e) = result {
        panic!("{e}");
    }
    let parsed = parsed.get();
    assert!(
        parsed > 100,
        "fuzz produced too few valid expressions: {parsed}"
    );
}
