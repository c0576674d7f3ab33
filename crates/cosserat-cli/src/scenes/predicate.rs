//! A tiny expression language for selecting vertices: `x < 0.01 && y > 0.99`, and its
//! arithmetic part on its own ([`Expr`], e.g. `1.05 * (x - 0.5) + 0.5`, the per-coordinate
//! maps of `initial.position`).
//!
//! Grammar (all numbers are `f64`; precedence from loosest to tightest):
//! ```text
//! or   := and ( "||" and )*
//! and  := not ( "&&" not )*
//! not  := "!" not | cmp
//! cmp  := sum ( ("<" | "<=" | ">" | ">=" | "==" | "!=") sum )?
//! sum  := prod ( ("+" | "-") prod )*
//! prod := unary ( ("*" | "/") unary )*
//! unary:= "-" unary | atom
//! atom := number | variable | "true" | "false" | func "(" or ("," or)* ")" | "(" or ")"
//! ```
//! Variables: `x y z` (rest position, m), `u v` (the sheet's 2-D selection coordinates, see
//! [`super`]), `i` (vertex index). Functions: `abs(a)`, `sqrt(a)`, `sin(a)`, `cos(a)` (radians),
//! `min(a, b)`, `max(a, b)`, `hypot(a, b)`, `rand(i, seed)` (seeded uniform noise in [0, 1), see
//! `rand`). Types are checked at parse time: the whole expression must be a comparison
//! or a boolean combination of comparisons; `&&` on numbers or `<` on booleans is an error.
//! Numbers must be finite (`nan`, `inf` are not literals here).

use std::fmt;

/// A parse or type error, with the 1-based column where it was found.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PredicateError {
    /// 1-based character column in the expression.
    pub column: usize,
    /// What is wrong and how to fix it.
    pub message: String,
}

impl fmt::Display for PredicateError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "column {}: {}", self.column, self.message)
    }
}

/// The variables a predicate can read for one vertex.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Vars {
    /// Rest position.
    pub x: f64,
    /// Rest position.
    pub y: f64,
    /// Rest position.
    pub z: f64,
    /// Selection coordinate.
    pub u: f64,
    /// Selection coordinate.
    pub v: f64,
    /// Vertex index.
    pub i: f64,
}

/// Variable names, in the order of [`Vars`].
pub const VARIABLES: [&str; 6] = ["x", "y", "z", "u", "v", "i"];

#[derive(Debug, Clone, PartialEq)]
enum Num {
    Lit(f64),
    Var(usize),
    Neg(Box<Num>),
    Bin(char, Box<Num>, Box<Num>),
    Call(&'static str, Vec<Num>),
}

#[derive(Debug, Clone, PartialEq)]
enum Bool {
    Lit(bool),
    Cmp(&'static str, Num, Num),
    Not(Box<Bool>),
    And(Box<Bool>, Box<Bool>),
    Or(Box<Bool>, Box<Bool>),
}

#[derive(Debug, Clone, PartialEq)]
enum Typed {
    Num(Num),
    Bool(Bool),
}

/// A parsed, type-checked predicate.
#[derive(Debug, Clone, PartialEq)]
pub struct Predicate(Bool);

impl Predicate {
    /// Parses `text`.
    ///
    /// # Errors
    /// A [`PredicateError`] naming the column: unknown variable or function, bad number,
    /// unbalanced parenthesis, a number where a condition is needed (or the reverse), or
    /// trailing input.
    pub fn parse(text: &str) -> Result<Self, PredicateError> {
        let mut p = parser(text)?;
        let (col, e) = p.or()?;
        p.skip_ws();
        if p.pos < p.chars.len() {
            return Err(p.err(format!(
                "unexpected `{}`; expected an operator or the end",
                p.chars[p.pos]
            )));
        }
        match e {
            Typed::Bool(b) => Ok(Self(b)),
            Typed::Num(_) => Err(PredicateError {
                column: col,
                message: "the expression is a number, not a condition; compare it, e.g. `x < 0.01`"
                    .into(),
            }),
        }
    }

    /// Evaluates the predicate for one vertex. Comparisons involving NaN are false.
    #[must_use]
    pub fn eval(&self, vars: &Vars) -> bool {
        eval_bool(&self.0, vars)
    }
}

/// A parsed arithmetic expression (the `or` rule of the grammar, which must type as a number),
/// e.g. `0.01 * x * (1 - x)`: the same variables, functions and numbers as a [`Predicate`].
#[derive(Debug, Clone, PartialEq)]
pub struct Expr(Num);

impl Expr {
    /// Parses `text`.
    ///
    /// # Errors
    /// A [`PredicateError`] naming the column, as [`Predicate::parse`], or a condition where a
    /// number is needed.
    pub fn parse(text: &str) -> Result<Self, PredicateError> {
        let mut p = parser(text)?;
        let (col, e) = p.or()?;
        p.skip_ws();
        if p.pos < p.chars.len() {
            return Err(p.err(format!(
                "unexpected `{}`; expected an operator or the end",
                p.chars[p.pos]
            )));
        }
        match e {
            Typed::Num(n) => Ok(Self(n)),
            Typed::Bool(_) => Err(PredicateError {
                column: col,
                message:
                    "the expression is a condition, not a number; write a formula, e.g. `1.05 * x`"
                        .into(),
            }),
        }
    }

    /// Evaluates the expression for one vertex (NaN where a function is undefined, e.g.
    /// `sqrt(-1)`; the caller checks).
    #[must_use]
    pub fn eval(&self, vars: &Vars) -> f64 {
        eval_num(&self.0, vars)
    }
}

fn eval_num(e: &Num, vars: &Vars) -> f64 {
    match e {
        Num::Lit(x) => *x,
        Num::Var(k) => [vars.x, vars.y, vars.z, vars.u, vars.v, vars.i][*k],
        Num::Neg(a) => -eval_num(a, vars),
        Num::Bin(op, a, b) => {
            let (a, b) = (eval_num(a, vars), eval_num(b, vars));
            match op {
                '+' => a + b,
                '-' => a - b,
                '*' => a * b,
                _ => a / b,
            }
        }
        Num::Call(f, args) => {
            let a: Vec<f64> = args.iter().map(|x| eval_num(x, vars)).collect();
            match *f {
                "abs" => a[0].abs(),
                "sqrt" => a[0].sqrt(),
                "sin" => a[0].sin(),
                "cos" => a[0].cos(),
                "min" => a[0].min(a[1]),
                "max" => a[0].max(a[1]),
                "rand" => rand(a[0], a[1]),
                _ => a[0].hypot(a[1]),
            }
        }
    }
}

fn eval_bool(e: &Bool, vars: &Vars) -> bool {
    match e {
        Bool::Lit(b) => *b,
        Bool::Not(a) => !eval_bool(a, vars),
        Bool::And(a, b) => eval_bool(a, vars) && eval_bool(b, vars),
        Bool::Or(a, b) => eval_bool(a, vars) || eval_bool(b, vars),
        Bool::Cmp(op, a, b) => {
            let (a, b) = (eval_num(a, vars), eval_num(b, vars));
            match *op {
                "<" => a < b,
                "<=" => a <= b,
                ">" => a > b,
                ">=" => a >= b,
                "==" => a == b,
                _ => a != b,
            }
        }
    }
}

/// `rand(i, seed)`: uniform in [0, 1), a function of the integer parts of `i` and `seed` only
/// (the first draw of [`cosserat::rng::SplitMix64`] seeded with seed·2³² + i, both truncated
/// to 32 bits): seeded, reproducible noise per vertex, e.g. a symmetry-breaking perturbation
/// `1e-7 * (rand(i, 1) - 0.5)`.
fn rand(i: f64, seed: f64) -> f64 {
    let bits = |x: f64| (x.trunc() as i64 as u64) & 0xFFFF_FFFF;
    cosserat::rng::SplitMix64((bits(seed) << 32) | bits(i)).unit()
}

const FUNCTIONS: [(&str, usize); 8] = [
    ("rand", 2),
    ("abs", 1),
    ("sqrt", 1),
    ("sin", 1),
    ("cos", 1),
    ("min", 2),
    ("max", 2),
    ("hypot", 2),
];

/// Deepest nesting of parentheses, function calls, `!` and unary `-` that a predicate or
/// expression may have (the parser and the evaluator recurse once per level: a bound keeps
/// them far from the stack's end).
pub const MAX_NESTING: usize = 64;

/// Longest predicate or expression (characters): a chain of binary operators becomes a tree
/// as deep as it is long, which the evaluator walks recursively.
pub const MAX_LENGTH: usize = 4096;

struct Parser {
    chars: Vec<char>,
    pos: usize,
    /// Current nesting depth ([`MAX_NESTING`]).
    depth: usize,
}

/// A parser of `text`, or the error of a text longer than [`MAX_LENGTH`].
fn parser(text: &str) -> Result<Parser, PredicateError> {
    let chars: Vec<char> = text.chars().collect();
    if chars.len() > MAX_LENGTH {
        return Err(PredicateError {
            column: MAX_LENGTH + 1,
            message: format!(
                "the expression is {} characters long, more than the {MAX_LENGTH} allowed; split the selection into simpler pin groups",
                chars.len()
            ),
        });
    }
    Ok(Parser {
        chars,
        pos: 0,
        depth: 0,
    })
}

type Parsed = Result<(usize, Typed), PredicateError>;

impl Parser {
    fn err(&self, message: String) -> PredicateError {
        PredicateError {
            column: self.pos + 1,
            message,
        }
    }

    fn skip_ws(&mut self) {
        while self.pos < self.chars.len() && self.chars[self.pos].is_whitespace() {
            self.pos += 1;
        }
    }

    /// Consumes `tok` (after whitespace) when it is next.
    fn eat(&mut self, tok: &str) -> bool {
        self.skip_ws();
        let t: Vec<char> = tok.chars().collect();
        if self.chars[self.pos..].starts_with(&t) {
            self.pos += t.len();
            true
        } else {
            false
        }
    }

    fn need_bool(col: usize, e: Typed, op: &str) -> Result<Bool, PredicateError> {
        match e {
            Typed::Bool(b) => Ok(b),
            Typed::Num(_) => Err(PredicateError {
                column: col,
                message: format!("`{op}` needs conditions on both sides, found a number"),
            }),
        }
    }

    fn need_num(col: usize, e: Typed, op: &str) -> Result<Num, PredicateError> {
        match e {
            Typed::Num(n) => Ok(n),
            Typed::Bool(_) => Err(PredicateError {
                column: col,
                message: format!("`{op}` needs numbers, found a condition"),
            }),
        }
    }

    /// Enters one nesting level; the error when it would exceed [`MAX_NESTING`].
    fn enter(&mut self) -> Result<(), PredicateError> {
        self.depth += 1;
        if self.depth > MAX_NESTING {
            return Err(self.err(format!(
                "nested more than {MAX_NESTING} levels deep (parentheses, functions, `!`, `-`); write it flatter"
            )));
        }
        Ok(())
    }

    /// `f` one nesting level down.
    fn nested(&mut self, f: fn(&mut Self) -> Parsed) -> Parsed {
        self.enter()?;
        let r = f(self);
        self.depth -= 1;
        r
    }

    fn or(&mut self) -> Parsed {
        let (col, mut left) = self.and()?;
        loop {
            self.skip_ws();
            let c = self.pos + 1;
            if !self.eat("||") {
                return Ok((col, left));
            }
            let a = Self::need_bool(col, left, "||")?;
            let (c2, right) = self.and()?;
            let b = Self::need_bool(c2.max(c), right, "||")?;
            left = Typed::Bool(Bool::Or(Box::new(a), Box::new(b)));
        }
    }

    fn and(&mut self) -> Parsed {
        let (col, mut left) = self.not()?;
        loop {
            if !self.eat("&&") {
                return Ok((col, left));
            }
            let a = Self::need_bool(col, left, "&&")?;
            let (c2, right) = self.not()?;
            let b = Self::need_bool(c2, right, "&&")?;
            left = Typed::Bool(Bool::And(Box::new(a), Box::new(b)));
        }
    }

    fn not(&mut self) -> Parsed {
        self.skip_ws();
        let col = self.pos + 1;
        if self.chars.get(self.pos) == Some(&'!') && self.chars.get(self.pos + 1) != Some(&'=') {
            self.pos += 1;
            let (c2, e) = self.nested(Self::not)?;
            let b = Self::need_bool(c2, e, "!")?;
            return Ok((col, Typed::Bool(Bool::Not(Box::new(b)))));
        }
        self.cmp()
    }

    fn cmp(&mut self) -> Parsed {
        let (col, left) = self.sum()?;
        for op in ["<=", ">=", "==", "!=", "<", ">"] {
            if self.eat(op) {
                let a = Self::need_num(col, left, op)?;
                let (c2, right) = self.sum()?;
                let b = Self::need_num(c2, right, op)?;
                return Ok((col, Typed::Bool(Bool::Cmp(op, a, b))));
            }
        }
        Ok((col, left))
    }

    fn sum(&mut self) -> Parsed {
        self.chain(['+', '-'], Self::prod)
    }

    fn prod(&mut self) -> Parsed {
        self.chain(['*', '/'], Self::unary)
    }

    /// A left-associative chain `next ( op next )*` of the numeric operators `ops`.
    fn chain(&mut self, ops: [char; 2], next: fn(&mut Self) -> Parsed) -> Parsed {
        let (col, mut left) = next(self)?;
        loop {
            let Some(op) = ops.into_iter().find(|op| self.eat(&op.to_string())) else {
                return Ok((col, left));
            };
            let a = Self::need_num(col, left, &op.to_string())?;
            let (c2, right) = next(self)?;
            let b = Self::need_num(c2, right, &op.to_string())?;
            left = Typed::Num(Num::Bin(op, Box::new(a), Box::new(b)));
        }
    }

    fn unary(&mut self) -> Parsed {
        self.skip_ws();
        let col = self.pos + 1;
        if self.eat("-") {
            let (c2, e) = self.nested(Self::unary)?;
            let n = Self::need_num(c2, e, "-")?;
            return Ok((col, Typed::Num(Num::Neg(Box::new(n)))));
        }
        self.atom()
    }

    fn atom(&mut self) -> Parsed {
        self.skip_ws();
        let col = self.pos + 1;
        let Some(&c) = self.chars.get(self.pos) else {
            return Err(self.err("unexpected end of the expression; expected a value".into()));
        };
        if c == '(' {
            self.pos += 1;
            let (_, e) = self.nested(Self::or)?;
            if !self.eat(")") {
                return Err(self.err("expected `)`".into()));
            }
            return Ok((col, e));
        }
        if c.is_ascii_digit() || c == '.' {
            let start = self.pos;
            while self.pos < self.chars.len() {
                let d = self.chars[self.pos];
                let exp_sign = (d == '+' || d == '-')
                    && matches!(self.chars.get(self.pos - 1), Some('e' | 'E'));
                if d.is_ascii_digit() || d == '.' || d == 'e' || d == 'E' || exp_sign {
                    self.pos += 1;
                } else {
                    break;
                }
            }
            let s: String = self.chars[start..self.pos].iter().collect();
            return match s.parse::<f64>() {
                Ok(x) if x.is_finite() => Ok((col, Typed::Num(Num::Lit(x)))),
                _ => Err(PredicateError {
                    column: col,
                    message: format!("`{s}` is not a finite number"),
                }),
            };
        }
        if c.is_ascii_alphabetic() || c == '_' {
            let start = self.pos;
            while self.pos < self.chars.len()
                && (self.chars[self.pos].is_ascii_alphanumeric() || self.chars[self.pos] == '_')
            {
                self.pos += 1;
            }
            let name: String = self.chars[start..self.pos].iter().collect();
            match name.as_str() {
                "true" => return Ok((col, Typed::Bool(Bool::Lit(true)))),
                "false" => return Ok((col, Typed::Bool(Bool::Lit(false)))),
                _ => {}
            }
            if let Some(k) = VARIABLES.iter().position(|v| *v == name) {
                return Ok((col, Typed::Num(Num::Var(k))));
            }
            if let Some(&(f, arity)) = FUNCTIONS.iter().find(|(f, _)| *f == name) {
                if !self.eat("(") {
                    return Err(self.err(format!("expected `(` after function `{f}`")));
                }
                let mut args = Vec::new();
                loop {
                    let (c2, e) = self.nested(Self::or)?;
                    args.push(Self::need_num(c2, e, f)?);
                    if self.eat(",") {
                        continue;
                    }
                    if self.eat(")") {
                        break;
                    }
                    return Err(self.err("expected `,` or `)`".into()));
                }
                if args.len() != arity {
                    return Err(PredicateError {
                        column: col,
                        message: format!("`{f}` takes {arity} argument(s), got {}", args.len()),
                    });
                }
                return Ok((col, Typed::Num(Num::Call(f, args))));
            }
            return Err(PredicateError {
                column: col,
                message: format!(
                    "unknown name `{name}`; variables are {}, functions {}",
                    VARIABLES.join(", "),
                    FUNCTIONS.map(|(f, _)| f).join(", ")
                ),
            });
        }
        Err(self.err(format!(
            "unexpected `{c}`; expected a number, variable or `(`"
        )))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(x: f64, y: f64) -> Vars {
        Vars {
            x,
            y,
            u: x,
            v: y,
            ..Vars::default()
        }
    }

    #[test]
    fn evaluates_comparisons_and_logic() {
        let p = Predicate::parse("x < 0.01 && y > 0.99").unwrap();
        assert!(p.eval(&at(0.0, 1.0)));
        assert!(!p.eval(&at(0.5, 1.0)));
        assert!(!p.eval(&at(0.0, 0.5)));
        let p = Predicate::parse("!(x <= 0.5) || hypot(u - 0.5, v - 0.5) < 1e-1").unwrap();
        assert!(p.eval(&at(0.6, 0.0)));
        assert!(p.eval(&at(0.5, 0.55)));
        assert!(!p.eval(&at(0.2, 0.9)));
        let p = Predicate::parse("-x*2 + 3/2 == 1.5 - 2*x").unwrap();
        assert!(p.eval(&at(0.25, 0.0)));
        let p = Predicate::parse("i != 3 && max(x, y) >= 2.5e0").unwrap();
        assert!(p.eval(&at(3.0, 0.0)));
    }

    #[test]
    fn arithmetic_expressions_evaluate_and_refuse_conditions() {
        let e = Expr::parse("1.05 * (x - 0.5) + 0.5").unwrap();
        assert_eq!(e.eval(&at(0.0, 0.0)), 1.05 * (0.0 - 0.5) + 0.5);
        let e = Expr::parse("hypot(x, y) - i").unwrap();
        assert_eq!(e.eval(&at(3.0, 4.0)), 5.0);
        let e = Expr::parse("0.5 * sin(2 * x) + cos(y)").unwrap();
        assert_eq!(
            e.eval(&at(0.3, 0.7)),
            0.5 * (2.0 * 0.3_f64).sin() + 0.7_f64.cos()
        );
        // rand(i, seed): SplitMix64's first draw seeded with seed·2³² + i, per vertex.
        let e = Expr::parse("rand(i, 3)").unwrap();
        let draws: Vec<f64> = (0..100)
            .map(|i| {
                e.eval(&Vars {
                    i: f64::from(i),
                    ..Vars::default()
                })
            })
            .collect();
        assert_eq!(draws[7], cosserat::rng::SplitMix64((3 << 32) | 7).unit());
        assert!(draws.iter().all(|d| (0.0..1.0).contains(d)));
        let mean = draws.iter().sum::<f64>() / 100.0;
        assert!((mean - 0.5).abs() < 0.1, "mean of 100 draws {mean}");
        assert_ne!(
            draws[7],
            Expr::parse("rand(i, 4)").unwrap().eval(&Vars {
                i: 7.0,
                ..Vars::default()
            })
        );
        let err = Expr::parse("x < 1").unwrap_err();
        assert!(err.message.contains("not a number"), "{err}");
        assert_eq!(Expr::parse("x + ").unwrap_err().column, 5);
    }

    #[test]
    fn rejects_with_columns() {
        let e = Predicate::parse("x < 0.1 && q > 2").unwrap_err();
        assert_eq!(e.column, 12);
        assert!(e.message.contains("unknown name `q`"), "{e}");
        assert_eq!(Predicate::parse("x + 1").unwrap_err().column, 1);
        assert!(Predicate::parse("x && y < 1")
            .unwrap_err()
            .message
            .contains("`&&`"));
        assert!(Predicate::parse("(x < 1")
            .unwrap_err()
            .message
            .contains("`)`"));
        assert_eq!(Predicate::parse("x < 1 )").unwrap_err().column, 7);
        assert!(Predicate::parse("x < 1e999")
            .unwrap_err()
            .message
            .contains("finite"));
        assert!(Predicate::parse("abs(x, y) < 1")
            .unwrap_err()
            .message
            .contains("1 argument"));
        assert!(Predicate::parse("").is_err());
    }

    #[test]
    fn deep_nesting_is_refused_not_a_stack_overflow() {
        for (open, close) in [("(", ")"), ("!(", ")"), ("abs(", ")"), ("-", "")] {
            let deep = format!("{}x{} < 1", open.repeat(2500), close.repeat(2500));
            let deep = if open == "!(" {
                format!("{}x < 1{}", open.repeat(2500), close.repeat(2500))
            } else {
                deep
            };
            let e = Predicate::parse(&deep).unwrap_err();
            assert!(
                e.message.contains("nested more than") || e.message.contains("characters long"),
                "{open}: {e}"
            );
        }
        let e =
            Predicate::parse(&format!("{}x{} < 1", "(".repeat(65), ")".repeat(65))).unwrap_err();
        assert!(e.message.contains("nested more than 64"), "{e}");
        let ok = format!("{}x{} < 1", "(".repeat(60), ")".repeat(60));
        assert!(Predicate::parse(&ok).unwrap().eval(&at(0.5, 0.5)));
        // A long flat chain (the evaluator's deepest tree) within the length limit evaluates.
        let chain = format!("{}x < 1e9", "x + ".repeat(1000));
        assert!(Predicate::parse(&chain).unwrap().eval(&at(0.5, 0.5)));
        let long = format!("{}x < 1", "x + ".repeat(2000));
        assert!(Predicate::parse(&long)
            .unwrap_err()
            .message
            .contains("characters long"));
    }
}
