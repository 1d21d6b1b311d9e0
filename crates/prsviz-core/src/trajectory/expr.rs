//! Expressions in t, with exact first and second derivatives by forward-mode automatic
//! differentiation: every value is a [`Jet`] (value, d/dt, d²/dt²).
//!
//! An expression is compiled once into a flat postfix program that a loop runs on a stack of
//! jets: no recursion when it is evaluated or dropped, whatever its length, and faster for dense
//! sampling than walking a tree. Parsing recurses only into nesting, which is bounded
//! ([`MAX_NESTING`]); the text's length is bounded too ([`MAX_EXPR_CHARS`]).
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

/// One instruction of a compiled expression: a stack machine over jets, in postfix order.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Op {
    /// Push a constant.
    Const(f64),
    /// Push t.
    T,
    Neg,
    Add,
    Sub,
    Mul,
    Div,
    /// x^c for a constant exponent c (folded at compile time).
    PowConst(f64),
    /// x^y for an exponent that varies with t: exp(y·ln x).
    Pow,
    Call(Function),
}

/// Limits on what [`Expr::parse`] accepts. Within them every expression evaluates in a loop over
/// its compiled program, with a value stack no deeper than the nesting allows; beyond them the
/// parser refuses with an error that names the limit.
pub const MAX_EXPR_CHARS: usize = 4_000_000;
/// Levels of nesting refused beyond this: each parenthesis, function argument, unary sign and
/// `^` is one level (the whole expression is the first), so 199 nested parentheses are fine.
pub const MAX_NESTING: usize = 200;

/// A parsed expression in t, compiled once into a flat postfix program (no tree, no recursion
/// when it is evaluated or dropped). Sub-expressions that do not depend on t are folded into
/// constants as they are parsed.
#[derive(Clone, Debug, PartialEq)]
pub struct Expr {
    program: Vec<Op>,
    /// The deepest the value stack gets while the program runs.
    max_stack: usize,
}

/// Jets on the machine stack before a heap buffer is used.
const INLINE_STACK: usize = 32;

impl Expr {
    /// Parses and compiles `text`; an error names the character position (1-based) and what is
    /// wrong. Texts over [`MAX_EXPR_CHARS`] characters or nested deeper than [`MAX_NESTING`]
    /// are refused.
    pub fn parse(text: &str) -> Result<Self, ExprError> {
        let chars = text.chars().count();
        if chars > MAX_EXPR_CHARS {
            return Err(ExprError::new(
                MAX_EXPR_CHARS + 1,
                format!(
                    "the expression has {chars} characters; at most {MAX_EXPR_CHARS} are accepted"
                ),
            ));
        }
        let mut p = Parser {
            lexer: Lexer {
                chars: text.chars().collect(),
                pos: 0,
            },
            current: None,
            depth: 0,
            program: Vec::new(),
        };
        p.bump()?;
        p.expr()?;
        if let Some(tok) = &p.current {
            return Err(ExprError::new(
                tok.column,
                format!("unexpected {}", tok.kind),
            ));
        }
        let max_stack = stack_depth(&p.program);
        Ok(Self {
            program: p.program,
            max_stack,
        })
    }

    /// Value and exact first and second derivatives at t (non-finite where the expression is
    /// undefined; callers report that with its t).
    pub fn eval(&self, t: f64) -> Jet {
        if self.max_stack <= INLINE_STACK {
            let mut stack = [Jet::constant(0.0); INLINE_STACK];
            run(&self.program, t, &mut stack)
        } else {
            let mut stack = vec![Jet::constant(0.0); self.max_stack];
            run(&self.program, t, &mut stack)
        }
    }

    /// Instructions in the compiled program (constant parts folded).
    pub fn program_len(&self) -> usize {
        self.program.len()
    }
}

/// The deepest the stack gets running `program`.
fn stack_depth(program: &[Op]) -> usize {
    let (mut depth, mut max) = (0usize, 0usize);
    for op in program {
        match op {
            Op::Const(_) | Op::T => depth += 1,
            Op::Add | Op::Sub | Op::Mul | Op::Div | Op::Pow => depth = depth.saturating_sub(1),
            Op::Neg | Op::PowConst(_) | Op::Call(_) => {}
        }
        max = max.max(depth);
    }
    max
}

/// Runs a program whose stack fits `stack`. Programs come only from the parser, which emits
/// every operator after its operands, so the stack never underflows.
fn run(program: &[Op], t: f64, stack: &mut [Jet]) -> Jet {
    let mut sp = 0usize;
    for op in program {
        match *op {
            Op::Const(x) => {
                stack[sp] = Jet::constant(x);
                sp += 1;
            }
            Op::T => {
                stack[sp] = Jet::variable(t);
                sp += 1;
            }
            Op::Neg => stack[sp - 1] = stack[sp - 1].neg(),
            Op::PowConst(c) => stack[sp - 1] = stack[sp - 1].powf_const(c),
            Op::Call(f) => stack[sp - 1] = stack[sp - 1].apply(f),
            Op::Add | Op::Sub | Op::Mul | Op::Div | Op::Pow => {
                sp -= 1;
                let (x, y) = (stack[sp - 1], stack[sp]);
                stack[sp - 1] = binary(*op, x, y);
            }
        }
    }
    stack[0]
}

fn binary(op: Op, x: Jet, y: Jet) -> Jet {
    match op {
        Op::Add => x.add(y),
        Op::Sub => x.sub(y),
        Op::Mul => x.mul(y),
        Op::Div => x.mul(y.recip()),
        // a^b = exp(b ln a) when the exponent varies.
        _ => x.apply(Function::Ln).mul(y).apply(Function::Exp),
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

    /// The expression with a caret under the error's column (the part of a long expression
    /// around the column only).
    pub fn pointer(&self, text: &str) -> String {
        const WIDTH: usize = 60;
        let col = self.column.saturating_sub(1);
        let first = col.saturating_sub(WIDTH / 2);
        let shown: String = text.chars().skip(first).take(WIDTH).collect();
        let ellipsis = if first > 0 { "…" } else { "" };
        format!(
            "  {ellipsis}{shown}\n  {}{}^",
            " ".repeat(ellipsis.chars().count()),
            " ".repeat(col - first)
        )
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

/// Tokens one at a time, so a long expression never holds more than one.
struct Lexer {
    chars: Vec<char>,
    pos: usize,
}

impl Lexer {
    fn end_column(&self) -> usize {
        self.chars.len() + 1
    }

    fn next_token(&mut self) -> Result<Option<Token>, ExprError> {
        let chars = &self.chars;
        let mut i = self.pos;
        while i < chars.len() && chars[i].is_whitespace() {
            i += 1;
        }
        let Some(&c) = chars.get(i) else {
            self.pos = i;
            return Ok(None);
        };
        let column = i + 1;
        let kind = if c.is_ascii_digit() || c == '.' {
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
            TokenKind::Number(x)
        } else if c.is_alphabetic() || c == '_' {
            let start = i;
            while i < chars.len() && (chars[i].is_alphanumeric() || chars[i] == '_') {
                i += 1;
            }
            TokenKind::Ident(chars[start..i].iter().collect())
        } else {
            i += 1;
            match c {
                '+' | '-' | '*' | '/' | '^' => TokenKind::Op(c),
                '(' => TokenKind::Open,
                ')' => TokenKind::Close,
                _ => {
                    return Err(ExprError::new(
                        column,
                        format!("unexpected character `{c}`"),
                    ));
                }
            }
        };
        self.pos = i;
        Ok(Some(Token { kind, column }))
    }
}

/// Recursive descent over the grammar above, emitting postfix instructions as it goes. Only
/// nesting recurses, and every recursion passes through [`Parser::enter`] (bounded by
/// [`MAX_NESTING`]); sequences of terms and factors are loops.
struct Parser {
    lexer: Lexer,
    /// The next token, not yet consumed.
    current: Option<Token>,
    depth: usize,
    program: Vec<Op>,
}

impl Parser {
    fn bump(&mut self) -> Result<(), ExprError> {
        self.current = self.lexer.next_token()?;
        Ok(())
    }

    fn current_column(&self) -> usize {
        self.current
            .as_ref()
            .map_or(self.lexer.end_column(), |t| t.column)
    }

    fn next_is_op(&self, ops: &[char]) -> Option<char> {
        match &self.current {
            Some(Token {
                kind: TokenKind::Op(c),
                ..
            }) if ops.contains(c) => Some(*c),
            _ => None,
        }
    }

    fn next_is(&self, kind: &TokenKind) -> bool {
        self.current.as_ref().is_some_and(|t| &t.kind == kind)
    }

    fn enter(&mut self) -> Result<(), ExprError> {
        self.depth += 1;
        if self.depth > MAX_NESTING {
            return Err(ExprError::new(
                self.current_column(),
                format!("nested more than {MAX_NESTING} deep"),
            ));
        }
        Ok(())
    }

    /// The constant on top of the program, if the last operand emitted is one.
    fn top_const(&self, from_top: usize) -> Option<f64> {
        let n = self.program.len();
        match n.checked_sub(from_top + 1).map(|i| self.program[i]) {
            Some(Op::Const(x)) => Some(x),
            _ => None,
        }
    }

    /// Emits a one-operand instruction, folding it into a constant operand.
    fn emit_unary(&mut self, op: Op) {
        if let Some(x) = self.top_const(0) {
            let x = Jet::constant(x);
            let folded = match op {
                Op::Neg => x.neg(),
                Op::PowConst(c) => x.powf_const(c),
                Op::Call(f) => x.apply(f),
                _ => x,
            };
            let n = self.program.len();
            self.program[n - 1] = Op::Const(folded.value);
        } else {
            self.program.push(op);
        }
    }

    /// Emits a two-operand instruction, folding it when both operands are constants. A
    /// constant sub-expression always compiles to one `Const`, so the two instructions on top
    /// are exactly the operands when both are constants.
    fn emit_binary(&mut self, op: Op) {
        match (self.top_const(1), self.top_const(0)) {
            (_, Some(c)) if op == Op::Pow => {
                // A constant exponent: x^c by powf (exact for whole powers), folded when x is
                // constant too.
                self.program.pop();
                self.emit_unary(Op::PowConst(c));
            }
            (Some(x), Some(y)) => {
                let v = binary(op, Jet::constant(x), Jet::constant(y)).value;
                let n = self.program.len();
                self.program.truncate(n - 1);
                self.program[n - 2] = Op::Const(v);
            }
            _ => self.program.push(op),
        }
    }

    fn expr(&mut self) -> Result<(), ExprError> {
        self.enter()?;
        self.term()?;
        while let Some(op) = self.next_is_op(&['+', '-']) {
            self.bump()?;
            self.term()?;
            self.emit_binary(if op == '+' { Op::Add } else { Op::Sub });
        }
        self.depth -= 1;
        Ok(())
    }

    fn term(&mut self) -> Result<(), ExprError> {
        self.unary()?;
        while let Some(op) = self.next_is_op(&['*', '/']) {
            self.bump()?;
            self.unary()?;
            self.emit_binary(if op == '*' { Op::Mul } else { Op::Div });
        }
        Ok(())
    }

    fn unary(&mut self) -> Result<(), ExprError> {
        match self.next_is_op(&['+', '-']) {
            Some(op) => {
                self.enter()?;
                self.bump()?;
                self.unary()?;
                if op == '-' {
                    self.emit_unary(Op::Neg);
                }
                self.depth -= 1;
                Ok(())
            }
            None => self.power(),
        }
    }

    fn power(&mut self) -> Result<(), ExprError> {
        self.atom()?;
        if self.next_is_op(&['^']).is_some() {
            self.enter()?;
            self.bump()?;
            self.unary()?;
            self.emit_binary(Op::Pow);
            self.depth -= 1;
        }
        Ok(())
    }

    fn expect_close(&mut self, open_column: usize) -> Result<(), ExprError> {
        match &self.current {
            Some(Token {
                kind: TokenKind::Close,
                ..
            }) => self.bump(),
            Some(tok) => Err(ExprError::new(
                tok.column,
                format!(
                    "expected `)` to close the `(` at column {open_column}, found {}",
                    tok.kind
                ),
            )),
            None => Err(ExprError::new(
                self.lexer.end_column(),
                format!("missing `)` to close the `(` at column {open_column}"),
            )),
        }
    }

    fn atom(&mut self) -> Result<(), ExprError> {
        let Some(tok) = self.current.take() else {
            return Err(ExprError::new(
                self.lexer.end_column(),
                "expected a number, `t`, `pi`, a function or `(`, found the end".into(),
            ));
        };
        self.bump()?;
        match tok.kind {
            TokenKind::Number(x) => self.program.push(Op::Const(x)),
            TokenKind::Open => {
                self.expr()?;
                self.expect_close(tok.column)?;
            }
            TokenKind::Ident(name) => match name.as_str() {
                "t" => self.program.push(Op::T),
                "pi" => self.program.push(Op::Const(std::f64::consts::PI)),
                _ => {
                    let followed_by_paren = self.next_is(&TokenKind::Open);
                    let Some(f) = Function::by_name(&name) else {
                        let message = if followed_by_paren {
                            format!("unknown function `{name}` (known: {})", Function::names())
                        } else {
                            format!(
                                "unknown variable `{name}` (the only variable is `t`; constants: `pi`)"
                            )
                        };
                        return Err(ExprError::new(tok.column, message));
                    };
                    if !followed_by_paren {
                        return Err(ExprError::new(
                            tok.column,
                            format!("function `{name}` needs its argument in parentheses"),
                        ));
                    }
                    let open = self.current_column();
                    self.bump()?;
                    self.expr()?;
                    self.expect_close(open)?;
                    self.emit_unary(Op::Call(f));
                }
            },
            kind => {
                return Err(ExprError::new(
                    tok.column,
                    format!("expected a number, `t`, `pi`, a function or `(`, found {kind}"),
                ));
            }
        }
        Ok(())
    }
}
