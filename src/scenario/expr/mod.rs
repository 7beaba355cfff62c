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
        let tokens = tokenize(src)?;
        let mut parser = Parser {
            src,
            tokens: &tokens,
            next: 0,
            vars,
            ops: Vec::new(),
            nesting: 0,
        };
        parser.parse_expr()?;
        if let Some(tok) = parser.peek() {
            let msg = match tok.kind {
                TokKind::Num(_) | TokKind::Name(_) | TokKind::LParen => format!(
                    "unexpected {} (implicit multiplication is not supported; write `*`)",
                    tok.kind.describe()
                ),
                _ => format!("unexpected {}", tok.kind.describe()),
            };
            return Err(parser.syntax_at(tok.pos, msg));
        }
        let ops = parser.ops;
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

// ---------------------------------------------------------------------------
// Tokenizer

#[derive(Debug, Clone, Copy, PartialEq)]
enum TokKind<'a> {
    Num(f64),
    Name(&'a str),
    Plus,
    Minus,
    Star,
    Slash,
    Caret,
    LParen,
    RParen,
    Comma,
}

impl TokKind<'_> {
    fn describe(&self) -> String {
        match self {
            TokKind::Num(v) => format!("number `{v}`"),
            TokKind::Name(n) => format!("name `{n}`"),
            TokKind::Plus => "`+`".into(),
            TokKind::Minus => "`-`".into(),
            TokKind::Star => "`*`".into(),
            TokKind::Slash => "`/`".into(),
            TokKind::Caret => "`^`".into(),
            TokKind::LParen => "`(`".into(),
            TokKind::RParen => "`)`".into(),
            TokKind::Comma => "`,`".into(),
        }
    }
}

#[derive(Debug, Clone, Copy)]
struct Token<'a> {
    kind: TokKind<'a>,
    /// Byte offset into the source.
    pos: usize,
}

fn syntax(src: &str, byte_pos: usize, msg: impl Into<String>) -> ExprError {
    let byte_pos = byte_pos.min(src.len());
    // Offsets always fall on character boundaries; fall back to bytes if not.
    let pos = src
        .get(..byte_pos)
        .map_or(byte_pos, |prefix| prefix.chars().count());
    ExprError::Syntax {
        expr: src.to_owned(),
        pos,
        msg: msg.into(),
    }
}

fn tokenize(src: &str) -> Result<Vec<Token<'_>>, ExprError> {
    let bytes = src.as_bytes();
    let mut tokens = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        let c = bytes[i];
        let start = i;
        let kind = match c {
            b' ' | b'\t' | b'\n' | b'\r' => {
                i += 1;
                continue;
            }
            b'+' => TokKind::Plus,
            b'-' => TokKind::Minus,
            b'*' => {
                if bytes.get(i + 1) == Some(&b'*') {
                    return Err(syntax(src, i, "unexpected `**` (write `^` for powers)"));
                }
                TokKind::Star
            }
            b'/' => TokKind::Slash,
            b'^' => TokKind::Caret,
            b'(' => TokKind::LParen,
            b')' => TokKind::RParen,
            b',' => TokKind::Comma,
            b'0'..=b'9' | b'.' => {
                i = scan_number(bytes, i);
                let text = &src[start..i];
                let value: f64 = text
                    .parse()
                    .map_err(|_| syntax(src, start, format!("malformed number `{text}`")))?;
                if !value.is_finite() {
                    return Err(syntax(
                        src,
                        start,
                        format!("number `{text}` is out of range"),
                    ));
                }
                tokens.push(Token {
                    kind: TokKind::Num(value),
                    pos: start,
                });
                continue;
            }
            c if c.is_ascii_alphabetic() || c == b'_' => {
                while i < bytes.len() && (bytes[i].is_ascii_alphanumeric() || bytes[i] == b'_') {
                    i += 1;
                }
                tokens.push(Token {
                    kind: TokKind::Name(&src[start..i]),
                    pos: start,
                });
                continue;
            }
            _ => {
                let ch = src[i..].chars().next().unwrap_or('?');
                return Err(syntax(src, i, format!("unexpected character `{ch}`")));
            }
        };
        i += 1;
        tokens.push(Token { kind, pos: start });
    }
    Ok(tokens)
}

/// Returns the end of the numeric literal starting at `i`: digits, an optional
/// fraction and an optional exponent (`e`/`E`, optional sign, at least one digit; an
/// `e` not followed by digits is not part of the number).
fn scan_number(bytes: &[u8], mut i: usize) -> usize {
    while i < bytes.len() && bytes[i].is_ascii_digit() {
        i += 1;
    }
    if i < bytes.len() && bytes[i] == b'.' {
        i += 1;
        while i < bytes.len() && bytes[i].is_ascii_digit() {
            i += 1;
        }
    }
    if i < bytes.len() && (bytes[i] == b'e' || bytes[i] == b'E') {
        let mut j = i + 1;
        if j < bytes.len() && (bytes[j] == b'+' || bytes[j] == b'-') {
            j += 1;
        }
        if j < bytes.len() && bytes[j].is_ascii_digit() {
            while j < bytes.len() && bytes[j].is_ascii_digit() {
                j += 1;
            }
            i = j;
        }
    }
    i
}

// ---------------------------------------------------------------------------
// Parser: recursive descent emitting postfix operations, folding constants.

struct Parser<'s, 't> {
    src: &'s str,
    tokens: &'t [Token<'s>],
    next: usize,
    vars: &'t [&'t str],
    ops: Vec<Op>,
    nesting: usize,
}

impl<'s> Parser<'s, '_> {
    fn peek(&self) -> Option<Token<'s>> {
        self.tokens.get(self.next).copied()
    }

    fn eat(&mut self, kind: TokKind<'_>) -> bool {
        match self.peek() {
            Some(t) if t.kind == kind => {
                self.next += 1;
                true
            }
            _ => false,
        }
    }

    fn syntax_at(&self, byte_pos: usize, msg: impl Into<String>) -> ExprError {
        syntax(self.src, byte_pos, msg)
    }

    fn unexpected(&self, wanted: &str) -> ExprError {
        match self.peek() {
            Some(t) => self.syntax_at(
                t.pos,
                format!("expected {wanted}, found {}", t.kind.describe()),
            ),
            None if self.src.trim().is_empty() => {
                self.syntax_at(self.src.len(), "empty expression")
            }
            None => self.syntax_at(
                self.src.len(),
                format!("expected {wanted}, found end of expression"),
            ),
        }
    }

    fn enter(&mut self) -> Result<(), ExprError> {
        self.nesting += 1;
        if self.nesting > MAX_NESTING {
            return Err(ExprError::TooDeep {
                expr: self.src.to_owned(),
                limit: MAX_NESTING,
            });
        }
        Ok(())
    }

    fn leave(&mut self) {
        self.nesting -= 1;
    }

    fn parse_expr(&mut self) -> Result<(), ExprError> {
        self.parse_term()?;
        loop {
            let op = if self.eat(TokKind::Plus) {
                BinOp::Add
            } else if self.eat(TokKind::Minus) {
                BinOp::Sub
            } else {
                return Ok(());
            };
            self.parse_term()?;
            self.emit_bin(op);
        }
    }

    fn parse_term(&mut self) -> Result<(), ExprError> {
        self.parse_unary()?;
        loop {
            let op = if self.eat(TokKind::Star) {
                BinOp::Mul
            } else if self.eat(TokKind::Slash) {
                BinOp::Div
            } else {
                return Ok(());
            };
            self.parse_unary()?;
            self.emit_bin(op);
        }
    }

    fn parse_unary(&mut self) -> Result<(), ExprError> {
        self.enter()?;
        if self.eat(TokKind::Minus) {
            self.parse_unary()?;
            self.emit_neg();
        } else {
            self.parse_power()?;
        }
        self.leave();
        Ok(())
    }

    fn parse_power(&mut self) -> Result<(), ExprError> {
        self.parse_primary()?;
        if self.eat(TokKind::Caret) {
            // The exponent may carry a unary minus and is itself a power: right-assoc.
            self.parse_unary()?;
            self.emit_bin(BinOp::Pow);
        }
        Ok(())
    }

    fn parse_primary(&mut self) -> Result<(), ExprError> {
        let Some(tok) = self.peek() else {
            return Err(self.unexpected("a number, a name or `(`"));
        };
        match tok.kind {
            TokKind::Num(v) => {
                self.next += 1;
                self.ops.push(Op::Num(v));
                Ok(())
            }
            TokKind::LParen => {
                self.next += 1;
                self.enter()?;
                self.parse_expr()?;
                self.leave();
                if !self.eat(TokKind::RParen) {
                    return Err(self.unexpected("`)`"));
                }
                Ok(())
            }
            TokKind::Name(name) => {
                self.next += 1;
                self.parse_name(name, tok.pos)
            }
            _ => Err(self.unexpected("a number, a name or `(`")),
        }
    }

    fn parse_name(&mut self, name: &'s str, pos: usize) -> Result<(), ExprError> {
        let is_call = matches!(self.peek(), Some(t) if t.kind == TokKind::LParen);
        if FUNCTIONS.contains(&name) {
            if !is_call {
                return Err(self.syntax_at(
                    pos,
                    format!("function `{name}` must be called with parentheses, e.g. `{name}(x)`"),
                ));
            }
            return self.parse_call(name);
        }
        if is_call {
            if self.resolve(name).is_some() {
                return Err(self.syntax_at(pos, format!("`{name}` is not a function (implicit multiplication is not supported; write `*`)")));
            }
            return Err(self.unknown_name(name));
        }
        match self.resolve(name) {
            Some(op) => {
                self.ops.push(op);
                Ok(())
            }
            None => Err(self.unknown_name(name)),
        }
    }

    /// A constant or a variable.
    fn resolve(&self, name: &str) -> Option<Op> {
        match name {
            "pi" => Some(Op::Num(std::f64::consts::PI)),
            "e" => Some(Op::Num(std::f64::consts::E)),
            _ => self.vars.iter().position(|v| *v == name).map(Op::Var),
        }
    }

    fn unknown_name(&self, name: &str) -> ExprError {
        let candidates = self
            .vars
            .iter()
            .copied()
            .chain(CONSTANTS.iter().copied())
            .chain(FUNCTIONS.iter().copied());
        ExprError::UnknownName {
            expr: self.src.to_owned(),
            name: name.to_owned(),
            suggestion: suggest(name, candidates),
        }
    }

    /// Parses `( args )` after a function name (the current token is `(`).
    fn parse_call(&mut self, name: &str) -> Result<(), ExprError> {
        self.next += 1; // `(`
        self.enter()?;
        let mut found = 0;
        if !self.eat(TokKind::RParen) {
            loop {
                self.parse_expr()?;
                found += 1;
                if self.eat(TokKind::Comma) {
                    continue;
                }
                if self.eat(TokKind::RParen) {
                    break;
                }
                return Err(self.unexpected("`,` or `)`"));
            }
        }
        self.leave();
        let expected = if name == "atan2" { 2 } else { 1 };
        if found != expected {
            return Err(ExprError::WrongArgCount {
                expr: self.src.to_owned(),
                func: name.to_owned(),
                expected,
                found,
            });
        }
        match Func::from_name(name) {
            Some(f) => self.emit_func(f),
            None => self.emit_bin(BinOp::Atan2),
        }
        Ok(())
    }

    // Emitters with constant folding: in postfix, an operator's operands are the most
    // recent complete sub-expressions, so trailing literals are exactly its operands.
    // A fold that would fail is not done, so that `eval` reports the error.

    fn emit_neg(&mut self) {
        match self.ops.last_mut() {
            Some(Op::Num(v)) => *v = -*v,
            _ => self.ops.push(Op::Neg),
        }
    }

    fn emit_func(&mut self, f: Func) {
        if let Some(Op::Num(v)) = self.ops.last_mut() {
            if let Ok(y) = f.apply(*v) {
                *v = y;
                return;
            }
        }
        self.ops.push(Op::Func(f));
    }

    fn emit_bin(&mut self, op: BinOp) {
        if let [.., Op::Num(a), Op::Num(b)] = self.ops[..] {
            if let Ok(y) = op.apply(a, b) {
                self.ops.pop();
                if let Some(last) = self.ops.last_mut() {
                    *last = Op::Num(y);
                }
                return;
            }
        }
        self.ops.push(Op::Bin(op));
    }
}

#[cfg(test)]
mod tests;
