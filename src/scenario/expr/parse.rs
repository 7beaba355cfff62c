//! The front end of [`Expr::parse`](super::Expr::parse): a tokenizer and a recursive-descent
//! parser that emits the postfix operations of `mod.rs` with constant sub-expressions
//! folded, reporting syntax errors by character position.

use super::*;

/// The postfix operations of `src` (names resolved against `vars`), before the stack-depth
/// check.
pub(super) fn postfix(src: &str, vars: &[&str]) -> Result<Vec<Op>, ExprError> {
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
    Ok(parser.ops)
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
