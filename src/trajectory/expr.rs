//! Expressions in t, with exact first and second derivatives by forward-mode automatic
//! differentiation: every node evaluates to a [`Jet`] (value, d/dt, d²/dt²).
//!
//! Grammar (precedence low to high; `^` is right-associative and binds tighter than unary minus,
//! so `-t^2` is −(t²) and `2^-t` is 2^(−t)):
//!
//! ```text
//! expr    := term (('+' | '-') term)*
//! term    := unary (('*' | '/') unary)*
//! unary   := ('-' | '+') unary | power
//! power   := atom ('^' unary)?
//! atom    := NUMBER | 't' | 'pi' | FUNCTION '(' expr ')' | '(' expr ')'
//! ```
//!
//! Functions: sin cos tan asin acos atan exp ln sqrt abs, and deg(x) = x·π/180.
//!
//! exmex (the crate the issue names) was read first: its errors carry no position in the string
//! and its symbolic derivative has no rule for `abs`, both of which this format needs, so the
//! small grammar above is parsed here and differentiated by jets.

use std::fmt;

/// A value with its first and second derivative with respect to t.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Jet {
    pub value: f64,
    pub d1: f64,
    pub d2: f64,
}

impl Jet {
    pub const fn constant(value: f64) -> Self {
        Self {
            value,
            d1: 0.0,
            d2: 0.0,
        }
    }

    /// The variable t itself.
    pub const fn variable(t: f64) -> Self {
        Self {
            value: t,
            d1: 1.0,
            d2: 0.0,
        }
    }

    pub fn is_finite(&self) -> bool {
        self.value.is_finite() && self.d1.is_finite() && self.d2.is_finite()
    }

    /// f(self) given f, f' and f'' at self.value (chain rule to second order).
    fn chain(self, f: f64, df: f64, ddf: f64) -> Self {
        Self {
            value: f,
            d1: df * self.d1,
            d2: ddf * self.d1 * self.d1 + df * self.d2,
        }
    }

    fn add(self, o: Self) -> Self {
        Self {
            value: self.value + o.value,
            d1: self.d1 + o.d1,
            d2: self.d2 + o.d2,
        }
    }

    fn sub(self, o: Self) -> Self {
        Self {
            value: self.value - o.value,
            d1: self.d1 - o.d1,
            d2: self.d2 - o.d2,
        }
    }

    fn mul(self, o: Self) -> Self {
        Self {
            value: self.value * o.value,
            d1: self.d1 * o.value + self.value * o.d1,
            d2: self.d2 * o.value + 2.0 * self.d1 * o.d1 + self.value * o.d2,
        }
    }

    fn recip(self) -> Self {
        let x = self.value;
        self.chain(1.0 / x, -1.0 / (x * x), 2.0 / (x * x * x))
    }

    fn neg(self) -> Self {
        Self {
            value: -self.value,
            d1: -self.d1,
            d2: -self.d2,
        }
    }

    fn powf_const(self, c: f64) -> Self {
        let x = self.value;
        if c == 0.0 {
            return Self::constant(1.0);
        }
        let ddf = if c == 1.0 {
            0.0
        } else {
            c * (c - 1.0) * x.powf(c - 2.0)
        };
        self.chain(x.powf(c), c * x.powf(c - 1.0), ddf)
    }

    fn apply(self, f: Function) -> Self {
        let x = self.value;
        match f {
            Function::Sin => self.chain(x.sin(), x.cos(), -x.sin()),
            Function::Cos => self.chain(x.cos(), -x.sin(), -x.cos()),
            Function::Tan => {
                let t = x.tan();
                let sec2 = 1.0 + t * t;
                self.chain(t, sec2, 2.0 * t * sec2)
            }
            Function::Asin => {
                let q = 1.0 - x * x;
                self.chain(x.asin(), 1.0 / q.sqrt(), x / (q * q.sqrt()))
            }
            Function::Acos => {
                let q = 1.0 - x * x;
                self.chain(x.acos(), -1.0 / q.sqrt(), -x / (q * q.sqrt()))
            }
            Function::Atan => {
                let q = 1.0 + x * x;
                self.chain(x.atan(), 1.0 / q, -2.0 * x / (q * q))
            }
            Function::Exp => {
                let e = x.exp();
                self.chain(e, e, e)
            }
            Function::Ln => self.chain(x.ln(), 1.0 / x, -1.0 / (x * x)),
            Function::Sqrt => {
                let s = x.sqrt();
                self.chain(s, 0.5 / s, -0.25 / (x * s))
            }
            // The derivative of |x| is taken as 0 at x = 0 (its subgradient's midpoint).
            Function::Abs => {
                let sign = if x > 0.0 {
                    1.0
                } else if x < 0.0 {
                    -1.0
                } else {
                    0.0
                };
                self.chain(x.abs(), sign, 0.0)
            }
            Function::Deg => {
                let k = std::f64::consts::PI / 180.0;
                self.chain(x * k, k, 0.0)
            }
        }
    }
}

/// The functions an expression may call.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Function {
    Sin,
    Cos,
    Tan,
    Asin,
    Acos,
    Atan,
    Exp,
    Ln,
    Sqrt,
    Abs,
    Deg,
}

impl Function {
    const ALL: &[(&str, Function)] = &[
        ("sin", Function::Sin),
        ("cos", Function::Cos),
        ("tan", Function::Tan),
        ("asin", Function::Asin),
        ("acos", Function::Acos),
        ("atan", Function::Atan),
        ("exp", Function::Exp),
        ("ln", Function::Ln),
        ("sqrt", Function::Sqrt),
        ("abs", Function::Abs),
        ("deg", Function::Deg),
    ];

    fn by_name(name: &str) -> Option<Self> {
        Self::ALL.iter().find(|(n, _)| *n == name).map(|(_, f)| *f)
    }

    /// The names, comma-separated, for error messages.
    pub fn names() -> String {
        Self::ALL
            .iter()
            .map(|(n, _)| *n)
            .collect::<Vec<_>>()
            .join(", ")
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum BinOp {
    Add,
    Sub,
    Mul,
    Div,
    Pow,
}

#[derive(Clone, Debug, PartialEq)]
enum Node {
    Number(f64),
    T,
    Neg(Box<Node>),
    Binary(BinOp, Box<Node>, Box<Node>),
    Call(Function, Box<Node>),
}

impl Node {
    fn depends_on_t(&self) -> bool {
        match self {
            Node::Number(_) => false,
            Node::T => true,
            Node::Neg(a) | Node::Call(_, a) => a.depends_on_t(),
            Node::Binary(_, a, b) => a.depends_on_t() || b.depends_on_t(),
        }
    }

    fn eval(&self, t: f64) -> Jet {
        match self {
            Node::Number(x) => Jet::constant(*x),
            Node::T => Jet::variable(t),
            Node::Neg(a) => a.eval(t).neg(),
            Node::Call(f, a) => a.eval(t).apply(*f),
            Node::Binary(op, a, b) => {
                let x = a.eval(t);
                match op {
                    BinOp::Add => x.add(b.eval(t)),
                    BinOp::Sub => x.sub(b.eval(t)),
                    BinOp::Mul => x.mul(b.eval(t)),
                    BinOp::Div => x.mul(b.eval(t).recip()),
                    BinOp::Pow if !b.depends_on_t() => x.powf_const(b.eval(t).value),
                    // a^b = exp(b ln a) when the exponent varies.
                    BinOp::Pow => x.apply(Function::Ln).mul(b.eval(t)).apply(Function::Exp),
                }
            }
        }
    }
}

/// A parsed expression in t.
#[derive(Clone, Debug, PartialEq)]
pub struct Expr {
    root: Node,
    source: String,
}

impl Expr {
    /// Parses `text`; an error names the character position (1-based) and what is wrong.
    pub fn parse(text: &str) -> Result<Self, ExprError> {
        let tokens = lex(text)?;
        let mut p = Parser {
            tokens: &tokens,
            pos: 0,
            text_len: text.chars().count(),
            depth: 0,
        };
        let root = p.expr()?;
        if let Some(tok) = p.peek() {
            return Err(ExprError::new(
                tok.column,
                format!("unexpected {}", tok.kind),
            ));
        }
        Ok(Self {
            root,
            source: text.to_owned(),
        })
    }

    /// Value and exact first and second derivatives at t (non-finite where the expression is
    /// undefined; callers report that with its t).
    pub fn eval(&self, t: f64) -> Jet {
        self.root.eval(t)
    }

    pub fn source(&self) -> &str {
        &self.source
    }
}

/// A parse error at a character column (1-based) of the expression string.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("at column {column}: {message}")]
pub struct ExprError {
    pub column: usize,
    pub message: String,
}

impl ExprError {
    fn new(column: usize, message: String) -> Self {
        Self { column, message }
    }

    /// The expression with a caret under the error's column.
    pub fn pointer(&self, text: &str) -> String {
        format!("  {text}\n  {}^", " ".repeat(self.column.saturating_sub(1)))
    }
}

#[derive(Clone, Debug, PartialEq)]
enum TokenKind {
    Number(f64),
    Ident(String),
    Op(char),
    Open,
    Close,
}

impl fmt::Display for TokenKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TokenKind::Number(x) => write!(f, "number {x}"),
            TokenKind::Ident(s) => write!(f, "`{s}`"),
            TokenKind::Op(c) => write!(f, "`{c}`"),
            TokenKind::Open => write!(f, "`(`"),
            TokenKind::Close => write!(f, "`)`"),
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
struct Token {
    kind: TokenKind,
    column: usize,
}

fn lex(text: &str) -> Result<Vec<Token>, ExprError> {
    let chars: Vec<char> = text.chars().collect();
    let mut tokens = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        let column = i + 1;
        if c.is_whitespace() {
            i += 1;
        } else if c.is_ascii_digit() || c == '.' {
            let start = i;
            while i < chars.len() && (chars[i].is_ascii_digit() || chars[i] == '.') {
                i += 1;
            }
            // An exponent: e or E, an optional sign, then digits.
            if i < chars.len() && (chars[i] == 'e' || chars[i] == 'E') {
                let mut j = i + 1;
                if j < chars.len() && (chars[j] == '+' || chars[j] == '-') {
                    j += 1;
                }
                if j < chars.len() && chars[j].is_ascii_digit() {
                    while j < chars.len() && chars[j].is_ascii_digit() {
                        j += 1;
                    }
                    i = j;
                }
            }
            let s: String = chars[start..i].iter().collect();
            let x: f64 = s
                .parse()
                .map_err(|_| ExprError::new(column, format!("`{s}` is not a number")))?;
            tokens.push(Token {
                kind: TokenKind::Number(x),
                column,
            });
        } else if c.is_alphabetic() || c == '_' {
            let start = i;
            while i < chars.len() && (chars[i].is_alphanumeric() || chars[i] == '_') {
                i += 1;
            }
            tokens.push(Token {
                kind: TokenKind::Ident(chars[start..i].iter().collect()),
                column,
            });
        } else {
            let kind = match c {
                '+' | '-' | '*' | '/' | '^' => TokenKind::Op(c),
                '(' => TokenKind::Open,
                ')' => TokenKind::Close,
                _ => {
                    return Err(ExprError::new(
                        column,
                        format!("unexpected character `{c}`"),
                    ));
                }
            };
            tokens.push(Token { kind, column });
            i += 1;
        }
    }
    Ok(tokens)
}

/// Nesting deeper than this is refused rather than risking the stack.
const MAX_DEPTH: usize = 200;

struct Parser<'a> {
    tokens: &'a [Token],
    pos: usize,
    text_len: usize,
    depth: usize,
}

impl Parser<'_> {
    fn peek(&self) -> Option<&Token> {
        self.tokens.get(self.pos)
    }

    fn end_column(&self) -> usize {
        self.text_len + 1
    }

    fn next_is_op(&self, ops: &[char]) -> Option<char> {
        match self.peek() {
            Some(Token {
                kind: TokenKind::Op(c),
                ..
            }) if ops.contains(c) => Some(*c),
            _ => None,
        }
    }

    fn enter(&mut self) -> Result<(), ExprError> {
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            let column = self.peek().map_or(self.end_column(), |t| t.column);
            return Err(ExprError::new(
                column,
                format!("nested more than {MAX_DEPTH} deep"),
            ));
        }
        Ok(())
    }

    fn expr(&mut self) -> Result<Node, ExprError> {
        self.enter()?;
        let mut left = self.term()?;
        while let Some(op) = self.next_is_op(&['+', '-']) {
            self.pos += 1;
            let right = self.term()?;
            let op = if op == '+' { BinOp::Add } else { BinOp::Sub };
            left = Node::Binary(op, Box::new(left), Box::new(right));
        }
        self.depth -= 1;
        Ok(left)
    }

    fn term(&mut self) -> Result<Node, ExprError> {
        let mut left = self.unary()?;
        while let Some(op) = self.next_is_op(&['*', '/']) {
            self.pos += 1;
            let right = self.unary()?;
            let op = if op == '*' { BinOp::Mul } else { BinOp::Div };
            left = Node::Binary(op, Box::new(left), Box::new(right));
        }
        Ok(left)
    }

    fn unary(&mut self) -> Result<Node, ExprError> {
        self.enter()?;
        let node = match self.next_is_op(&['+', '-']) {
            Some(op) => {
                self.pos += 1;
                let inner = self.unary()?;
                if op == '-' {
                    Node::Neg(Box::new(inner))
                } else {
                    inner
                }
            }
            None => self.power()?,
        };
        self.depth -= 1;
        Ok(node)
    }

    fn power(&mut self) -> Result<Node, ExprError> {
        let base = self.atom()?;
        if self.next_is_op(&['^']).is_some() {
            self.pos += 1;
            let exponent = self.unary()?;
            return Ok(Node::Binary(BinOp::Pow, Box::new(base), Box::new(exponent)));
        }
        Ok(base)
    }

    fn expect_close(&mut self, open_column: usize) -> Result<(), ExprError> {
        match self.peek() {
            Some(Token {
                kind: TokenKind::Close,
                ..
            }) => {
                self.pos += 1;
                Ok(())
            }
            Some(tok) => Err(ExprError::new(
                tok.column,
                format!(
                    "expected `)` to close the `(` at column {open_column}, found {}",
                    tok.kind
                ),
            )),
            None => Err(ExprError::new(
                self.end_column(),
                format!("missing `)` to close the `(` at column {open_column}"),
            )),
        }
    }

    fn atom(&mut self) -> Result<Node, ExprError> {
        let Some(tok) = self.peek().cloned() else {
            return Err(ExprError::new(
                self.end_column(),
                "expected a number, `t`, `pi`, a function or `(`, found the end".into(),
            ));
        };
        self.pos += 1;
        match tok.kind {
            TokenKind::Number(x) => Ok(Node::Number(x)),
            TokenKind::Open => {
                let inner = self.expr()?;
                self.expect_close(tok.column)?;
                Ok(inner)
            }
            TokenKind::Ident(name) => match name.as_str() {
                "t" => Ok(Node::T),
                "pi" => Ok(Node::Number(std::f64::consts::PI)),
                _ => {
                    let Some(f) = Function::by_name(&name) else {
                        let followed_by_paren = matches!(
                            self.peek(),
                            Some(Token {
                                kind: TokenKind::Open,
                                ..
                            })
                        );
                        let message = if followed_by_paren {
                            format!("unknown function `{name}` (known: {})", Function::names())
                        } else {
                            format!(
                                "unknown variable `{name}` (the only variable is `t`; constants: `pi`)"
                            )
                        };
                        return Err(ExprError::new(tok.column, message));
                    };
                    match self.peek() {
                        Some(Token {
                            kind: TokenKind::Open,
                            column,
                        }) => {
                            let open = *column;
                            self.pos += 1;
                            let arg = self.expr()?;
                            self.expect_close(open)?;
                            Ok(Node::Call(f, Box::new(arg)))
                        }
                        _ => Err(ExprError::new(
                            tok.column,
                            format!("function `{name}` needs its argument in parentheses"),
                        )),
                    }
                }
            },
            kind => Err(ExprError::new(
                tok.column,
                format!("expected a number, `t`, `pi`, a function or `(`, found {kind}"),
            )),
        }
    }
}
