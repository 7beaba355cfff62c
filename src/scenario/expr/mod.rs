//! Arithmetic expressions that may stand wherever a scenario expects a number.
//!
//! The grammar (see `docs/scenario.md#numbers-and-expressions`):
//!
//! ```text
//! expr    := term   (('+' | '-') term)*
//! term    := unary  (('*' | '/') unary)*
//! unary   := '-' unary | power
//! power   := primary ('^' unary)?          // right-associative; `2^-1` is allowed
//! primary := number | name | func '(' expr (',' expr)* ')' | '(' expr ')'
//! ```
//!
//! * `^` binds tighter than unary minus (`-2^2 = -4`) and is right-associative
//!   (`2^3^2 = 512`).
//! * Literals are decimal or scientific: `3`, `2.5`, `.5`, `5.`, `2e-1`, `1.5E3`.
//! * Names are identifiers `[A-Za-z_][A-Za-z0-9_]*`, case-sensitive: the constants
//!   [`CONSTANTS`], the functions [`FUNCTIONS`] (`atan2(y, x)` takes two arguments,
//!   the others one) and the variables passed to [`Expr::parse`].
//! * There is no implicit multiplication: `2pi` and `2(3)` are syntax errors.
//!
//! An expression is compiled once into postfix (RPN) operations, with constant
//! sub-expressions folded, and evaluated with [`Expr::eval`] on a fixed-size stack
//! without heap allocation. Every intermediate value must be finite; a domain error,
//! a division by exactly zero or a non-finite value is an [`EvalError`].
//!
//! This file holds the errors, the operations and the evaluator; the tokenizer and the
//! parser that compiles a source into operations are in `parse.rs`.

use std::fmt;

use crate::scenario::suggest::suggest;

/// Named constants usable in every expression.
pub const CONSTANTS: &[&str] = &["pi", "e"];

/// Function names usable in every expression (`atan2` takes two arguments).
pub const FUNCTIONS: &[&str] = &[
    "sin", "cos", "tan", "asin", "acos", "atan", "atan2", "sqrt", "abs", "exp", "ln",
];

/// Size of the evaluation stack; deeper expressions are rejected by [`Expr::parse`].
pub const MAX_STACK: usize = 32;

/// Maximum nesting of parentheses, unary minus and powers accepted by the parser
/// (protects the recursive-descent parser against stack exhaustion).
const MAX_NESTING: usize = 128;

/// True for the names of constants and functions, which sweep variables may not use.
pub fn is_reserved(name: &str) -> bool {
    CONSTANTS.contains(&name) || FUNCTIONS.contains(&name)
}

/// True when `name` matches `[A-Za-z_][A-Za-z0-9_]*`.
pub fn is_identifier(name: &str) -> bool {
    let mut chars = name.chars();
    match chars.next() {
        Some(c) if c.is_ascii_alphabetic() || c == '_' => {}
        _ => return false,
    }
    chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

/// An error found while parsing an expression. Every variant carries the source text
/// so that its message can quote it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ExprError {
    /// Malformed input. `pos` is the 0-based character offset of the offending token
    /// (the length of the expression for an unexpected end).
    #[error("syntax error in expression \"{expr}\" at character {}: {msg}", .pos + 1)]
    Syntax {
        /// The expression.
        expr: String,
        /// 0-based character offset of the offending token.
        pos: usize,
        /// What is wrong.
        msg: String,
    },
    /// A name that is neither a variable, a constant nor a function.
    #[error("unknown name `{name}` in expression \"{expr}\"{}", did_you_mean(.suggestion))]
    UnknownName {
        /// The expression.
        expr: String,
        /// The unknown name.
        name: String,
        /// The closest known name, if one is close.
        suggestion: Option<String>,
    },
    /// A function called with the wrong number of arguments.
    #[error(
        "function `{func}` takes {expected} argument{} but {found} {} given in expression \"{expr}\"",
        plural(*.expected), if *.found == 1 { "was" } else { "were" }
    )]
    WrongArgCount {
        /// The expression.
        expr: String,
        /// The function.
        func: String,
        /// Arguments it takes.
        expected: usize,
        /// Arguments given.
        found: usize,
    },
    /// The expression nests or needs more evaluation stack than supported.
    #[error("expression \"{expr}\" is too deeply nested (limit {limit})")]
    TooDeep {
        /// The expression.
        expr: String,
        /// The stack size.
        limit: usize,
    },
}

fn did_you_mean(suggestion: &Option<String>) -> String {
    match suggestion {
        Some(s) => format!(" (did you mean `{s}`?)"),
        None => String::new(),
    }
}

fn plural(n: usize) -> &'static str {
    if n == 1 {
        ""
    } else {
        "s"
    }
}

/// An error found while evaluating an expression.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum EvalError {
    /// An argument outside a function's domain: `sqrt(-1)`, `ln(0)`, `asin(2)`, or a
    /// negative base to a non-integer power (`func` is then `"^"`).
    #[error("argument outside the domain of {func}")]
    Domain {
        /// The function (`"^"` for a power).
        func: &'static str,
    },
    /// Division by exactly zero, or zero to a negative power.
    #[error("division by zero")]
    DivisionByZero,
    /// An infinite or NaN value (overflow, or a non-finite variable).
    #[error("non-finite value")]
    NonFinite,
    /// `eval` was given fewer variable values than the expression uses
    /// (a programming error in the caller).
    #[error("no value for variable #{index}")]
    MissingVar {
        /// Index of the variable.
        index: usize,
    },
}

/// A one-argument function.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Func {
    Sin,
    Cos,
    Tan,
    Asin,
    Acos,
    Atan,
    Sqrt,
    Abs,
    Exp,
    Ln,
}

impl Func {
    fn from_name(name: &str) -> Option<Func> {
        Some(match name {
            "sin" => Func::Sin,
            "cos" => Func::Cos,
            "tan" => Func::Tan,
            "asin" => Func::Asin,
            "acos" => Func::Acos,
            "atan" => Func::Atan,
            "sqrt" => Func::Sqrt,
            "abs" => Func::Abs,
            "exp" => Func::Exp,
            "ln" => Func::Ln,
            _ => return None,
        })
    }

    #[inline]
    fn apply(self, x: f64) -> Result<f64, EvalError> {
        let y = match self {
            Func::Sin => x.sin(),
            Func::Cos => x.cos(),
            Func::Tan => x.tan(),
            Func::Asin if !(-1.0..=1.0).contains(&x) => {
                return Err(EvalError::Domain { func: "asin" })
            }
            Func::Asin => x.asin(),
            Func::Acos if !(-1.0..=1.0).contains(&x) => {
                return Err(EvalError::Domain { func: "acos" })
            }
            Func::Acos => x.acos(),
            Func::Atan => x.atan(),
            Func::Sqrt if x < 0.0 => return Err(EvalError::Domain { func: "sqrt" }),
            Func::Sqrt => x.sqrt(),
            Func::Abs => x.abs(),
            Func::Exp => x.exp(),
            Func::Ln if x <= 0.0 => return Err(EvalError::Domain { func: "ln" }),
            Func::Ln => x.ln(),
        };
        finite(y)
    }
}

/// A binary operator.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum BinOp {
    Add,
    Sub,
    Mul,
    Div,
    Pow,
    Atan2,
}

impl BinOp {
    #[inline]
    fn apply(self, a: f64, b: f64) -> Result<f64, EvalError> {
        let y = match self {
            BinOp::Add => a + b,
            BinOp::Sub => a - b,
            BinOp::Mul => a * b,
            BinOp::Div if b == 0.0 => return Err(EvalError::DivisionByZero),
            BinOp::Div => a / b,
            BinOp::Pow => {
                if a < 0.0 && b.fract() != 0.0 {
                    return Err(EvalError::Domain { func: "^" });
                }
                if a == 0.0 && b < 0.0 {
                    return Err(EvalError::DivisionByZero);
                }
                a.powf(b)
            }
            BinOp::Atan2 => a.atan2(b),
        };
        finite(y)
    }
}

#[inline]
fn finite(x: f64) -> Result<f64, EvalError> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(EvalError::NonFinite)
    }
}

/// One postfix operation.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Op {
    Num(f64),
    Var(usize),
    Neg,
    Func(Func),
    Bin(BinOp),
}

/// A compiled expression: postfix operations plus the source text.
#[derive(Debug, Clone, PartialEq)]
pub struct Expr {
    ops: Box<[Op]>,
    source: Box<str>,
}

impl Expr {
    /// Parses `src`; names are resolved to indices into `vars` (the values later passed
    /// to [`Expr::eval`] follow the same order). Constant sub-expressions are folded
    /// where their value is defined; those that are not (`1/0`) are left for `eval` to
    /// report.
    pub fn parse(src: &str, vars: &[&str]) -> Result<Expr, ExprError> {
        let ops = parse::postfix(src, vars)?;
        if max_stack_depth(&ops) > MAX_STACK {
            return Err(ExprError::TooDeep {
                expr: src.to_owned(),
                limit: MAX_STACK,
            });
        }
        Ok(Expr {
            ops: ops.into_boxed_slice(),
            source: src.into(),
        })
    }

    /// Evaluates the expression with `vars[i]` as the value of variable `i`.
    /// Does not allocate.
    pub fn eval(&self, vars: &[f64]) -> Result<f64, EvalError> {
        // A fully folded constant needs no stack.
        if let [Op::Num(v)] = *self.ops {
            return Ok(v);
        }
        // A bare variable (the commonest swept value) needs none either.
        match *self.ops {
            [Op::Var(index)] => {
                return finite(*vars.get(index).ok_or(EvalError::MissingVar { index })?)
            }
            [Op::Var(index), Op::Neg] => {
                return finite(-*vars.get(index).ok_or(EvalError::MissingVar { index })?)
            }
            _ => {}
        }
        let mut stack = [0.0_f64; MAX_STACK];
        // `sp` is the number of values on the stack. `parse` guarantees that it stays
        // within 1..=MAX_STACK wherever an operation reads or writes.
        let mut sp = 0_usize;
        for op in self.ops.iter() {
            match *op {
                Op::Num(v) => {
                    stack[sp] = v;
                    sp += 1;
                }
                Op::Var(index) => {
                    let v = *vars.get(index).ok_or(EvalError::MissingVar { index })?;
                    stack[sp] = finite(v)?;
                    sp += 1;
                }
                Op::Neg => stack[sp - 1] = -stack[sp - 1],
                Op::Func(f) => stack[sp - 1] = f.apply(stack[sp - 1])?,
                Op::Bin(b) => {
                    sp -= 1;
                    stack[sp - 1] = b.apply(stack[sp - 1], stack[sp])?;
                }
            }
        }
        debug_assert_eq!(sp, 1);
        finite(stack[0])
    }

    /// True when the expression uses no variable.
    pub fn is_constant(&self) -> bool {
        !self.ops.iter().any(|op| matches!(op, Op::Var(_)))
    }

    /// True when the expression uses variable `index`.
    pub fn uses_var(&self, index: usize) -> bool {
        self.ops.contains(&Op::Var(index))
    }

    /// The source text the expression was parsed from.
    pub fn source(&self) -> &str {
        &self.source
    }
}

impl fmt::Display for Expr {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.source)
    }
}

/// The largest number of values on the stack while running `ops`, or `usize::MAX`
/// when the program is malformed (underflow, or not exactly one result).
fn max_stack_depth(ops: &[Op]) -> usize {
    let mut sp = 0_usize;
    let mut max = 0_usize;
    for op in ops {
        let (pops, pushes) = match op {
            Op::Num(_) | Op::Var(_) => (0, 1),
            Op::Neg | Op::Func(_) => (1, 1),
            Op::Bin(_) => (2, 1),
        };
        if sp < pops {
            return usize::MAX;
        }
        sp = sp - pops + pushes;
        max = max.max(sp);
    }
    if sp == 1 {
        max
    } else {
        usize::MAX
    }
}

mod parse;

#[cfg(test)]
mod tests;
