//! A step's `expect`: a condition on the run's `summary.json` fields, such as
//! `status == "completed" and (max_abs_theta < 0.1 or converged == true)`.
//!
//! Comparisons `== != < <= > >=` between a field (dotted for nested values and array
//! elements: `final_state.2`, `lqr.k.0`) and a literal (a number, a string in quotes,
//! `true`, `false`, `null`) or another field, joined by `and` / `or` (`and` binds
//! tighter), with parentheses. A field the summary does not have is an error naming it.

use serde_json::Value;
use std::fmt;

/// A parsed condition.
#[derive(Clone, Debug, PartialEq)]
pub enum Expect {
    /// Both hold.
    And(Box<Expect>, Box<Expect>),
    /// Either holds.
    Or(Box<Expect>, Box<Expect>),
    /// A comparison.
    Compare(Operand, Op, Operand),
}

/// One side of a comparison.
#[derive(Clone, Debug, PartialEq)]
pub enum Operand {
    /// A summary field by its dotted path.
    Field(String),
    /// A literal value.
    Literal(Value),
}

/// A comparison operator.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Op {
    /// `==`
    Eq,
    /// `!=`
    Ne,
    /// `<`
    Lt,
    /// `<=`
    Le,
    /// `>`
    Gt,
    /// `>=`
    Ge,
}

impl fmt::Display for Op {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Op::Eq => "==",
            Op::Ne => "!=",
            Op::Lt => "<",
            Op::Le => "<=",
            Op::Gt => ">",
            Op::Ge => ">=",
        })
    }
}

#[derive(Clone, Debug, PartialEq)]
enum Token {
    Path(String),
    Literal(Value),
    Op(Op),
    And,
    Or,
    Open,
    Close,
}

/// Longest condition read.
const MAX_LEN: usize = 2000;

fn tokens(text: &str) -> Result<Vec<(usize, Token)>, String> {
    if text.len() > MAX_LEN {
        return Err(format!("the condition is longer than {MAX_LEN} characters"));
    }
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        let start = i;
        if c.is_ascii_whitespace() {
            i += 1;
            continue;
        }
        let tok = match c {
            b'(' => {
                i += 1;
                Token::Open
            }
            b')' => {
                i += 1;
                Token::Close
            }
            b'=' | b'!' | b'<' | b'>' => {
                let two = b.get(i + 1) == Some(&b'=');
                let op = match (c, two) {
                    (b'=', true) => Op::Eq,
                    (b'!', true) => Op::Ne,
                    (b'<', true) => Op::Le,
                    (b'>', true) => Op::Ge,
                    (b'<', false) => Op::Lt,
                    (b'>', false) => Op::Gt,
                    _ => {
                        return Err(format!(
                            "at column {}: `{}` is not a comparison (== != < <= > >=)",
                            i + 1,
                            c as char
                        ))
                    }
                };
                i += if two { 2 } else { 1 };
                Token::Op(op)
            }
            b'"' | b'\'' => {
                let end = text[i + 1..]
                    .find(c as char)
                    .ok_or_else(|| format!("at column {}: the string is not closed", start + 1))?;
                let s = &text[i + 1..i + 1 + end];
                i += end + 2;
                Token::Literal(Value::String(s.to_string()))
            }
            b'0'..=b'9' | b'-' | b'+' | b'.' => {
                while i < b.len()
                    && (b[i].is_ascii_alphanumeric() || matches!(b[i], b'.' | b'-' | b'+'))
                {
                    // A sign is part of a number only at its start or after an exponent.
                    if matches!(b[i], b'-' | b'+') && i > start && !matches!(b[i - 1], b'e' | b'E')
                    {
                        break;
                    }
                    i += 1;
                }
                let s = &text[start..i];
                let v: f64 = s
                    .parse()
                    .map_err(|_| format!("at column {}: `{s}` is not a number", start + 1))?;
                if !v.is_finite() {
                    return Err(format!("at column {}: `{s}` is not finite", start + 1));
                }
                Token::Literal(serde_json::json!(v))
            }
            c if c.is_ascii_alphabetic() || c == b'_' => {
                while i < b.len() && (b[i].is_ascii_alphanumeric() || matches!(b[i], b'_' | b'.')) {
                    i += 1;
                }
                match &text[start..i] {
                    "and" => Token::And,
                    "or" => Token::Or,
                    "true" => Token::Literal(Value::Bool(true)),
                    "false" => Token::Literal(Value::Bool(false)),
                    "null" => Token::Literal(Value::Null),
                    p if p.ends_with('.') || p.contains("..") => {
                        return Err(format!("at column {}: `{p}` is not a field", start + 1))
                    }
                    p => Token::Path(p.to_string()),
                }
            }
            _ => {
                let ch = text[i..].chars().next().unwrap_or('?');
                return Err(format!(
                    "at column {}: unexpected `{}`",
                    i + 1,
                    crate::input::escape(&ch.to_string())
                ));
            }
        };
        out.push((start, tok));
    }
    Ok(out)
}

struct Parser {
    toks: Vec<(usize, Token)>,
    at: usize,
    len: usize,
}

impl Parser {
    fn peek(&self) -> Option<&Token> {
        self.toks.get(self.at).map(|t| &t.1)
    }
    fn column(&self) -> usize {
        self.toks.get(self.at).map_or(self.len, |t| t.0) + 1
    }
    fn or(&mut self, depth: usize) -> Result<Expect, String> {
        let mut left = self.and(depth)?;
        while self.peek() == Some(&Token::Or) {
            self.at += 1;
            left = Expect::Or(Box::new(left), Box::new(self.and(depth)?));
        }
        Ok(left)
    }
    fn and(&mut self, depth: usize) -> Result<Expect, String> {
        let mut left = self.atom(depth)?;
        while self.peek() == Some(&Token::And) {
            self.at += 1;
            left = Expect::And(Box::new(left), Box::new(self.atom(depth)?));
        }
        Ok(left)
    }
    fn atom(&mut self, depth: usize) -> Result<Expect, String> {
        if depth > 32 {
            return Err("parentheses nested more than 32 deep".into());
        }
        if self.peek() == Some(&Token::Open) {
            self.at += 1;
            let e = self.or(depth + 1)?;
            if self.peek() != Some(&Token::Close) {
                return Err(format!("at column {}: `)` expected", self.column()));
            }
            self.at += 1;
            return Ok(e);
        }
        let left = self.operand()?;
        let op = match self.peek() {
            Some(Token::Op(op)) => *op,
            _ => {
                return Err(format!(
                    "at column {}: a comparison (== != < <= > >=) expected",
                    self.column()
                ))
            }
        };
        self.at += 1;
        let right = self.operand()?;
        if matches!((&left, &right), (Operand::Literal(_), Operand::Literal(_))) {
            return Err(format!(
                "at column {}: a comparison needs a summary field on one side",
                self.column()
            ));
        }
        Ok(Expect::Compare(left, op, right))
    }
    fn operand(&mut self) -> Result<Operand, String> {
        let col = self.column();
        match self.toks.get(self.at).map(|t| t.1.clone()) {
            Some(Token::Path(p)) => {
                self.at += 1;
                Ok(Operand::Field(p))
            }
            Some(Token::Literal(v)) => {
                self.at += 1;
                Ok(Operand::Literal(v))
            }
            _ => Err(format!(
                "at column {col}: a field or a value (number, \"string\", true, false, null) expected"
            )),
        }
    }
}

impl Expect {
    /// Parse a condition.
    pub fn parse(text: &str) -> Result<Self, String> {
        let toks = tokens(text)?;
        if toks.is_empty() {
            return Err("the condition is empty".into());
        }
        let mut p = Parser {
            toks,
            at: 0,
            len: text.len(),
        };
        let e = p.or(0)?;
        if p.at < p.toks.len() {
            return Err(format!(
                "at column {}: `and`, `or` or the end expected",
                p.column()
            ));
        }
        Ok(e)
    }

    /// Every field the condition reads, in order.
    pub fn fields(&self) -> Vec<&str> {
        let mut out = Vec::new();
        self.collect(&mut out);
        out
    }

    fn collect<'a>(&'a self, out: &mut Vec<&'a str>) {
        match self {
            Expect::And(a, b) | Expect::Or(a, b) => {
                a.collect(out);
                b.collect(out);
            }
            Expect::Compare(l, _, r) => {
                for o in [l, r] {
                    if let Operand::Field(f) = o {
                        if !out.contains(&f.as_str()) {
                            out.push(f);
                        }
                    }
                }
            }
        }
    }

    /// Every field exists in `summary` (else an error naming the first that does not).
    pub fn check_fields(&self, summary: &Value) -> Result<(), String> {
        for f in self.fields() {
            lookup(summary, f)?;
        }
        Ok(())
    }

    /// Every comparison compares values of one kind in `summary` (numbers with numbers,
    /// words with words, flags by `==` and `!=`; a field that is null there may be any):
    /// else an error with the column of `text` where the comparison's field stands.
    pub fn check_kinds(&self, summary: &Value, text: &str) -> Result<(), String> {
        match self {
            Expect::And(a, b) | Expect::Or(a, b) => {
                a.check_kinds(summary, text)?;
                b.check_kinds(summary, text)
            }
            Expect::Compare(l, op, r) => {
                let (a, b) = (value(summary, l)?, value(summary, r)?);
                let kind = |v: &Value| match v {
                    Value::Number(_) => Some("a number"),
                    Value::String(_) => Some("a word"),
                    Value::Bool(_) => Some("true or false"),
                    Value::Null => None,
                    _ => Some("a list or a table"),
                };
                let (ka, kb) = (kind(a), kind(b));
                let fits = match (ka, kb) {
                    (None, _) | (_, None) => true,
                    (Some(x), Some(y)) if x != y => false,
                    (Some("true or false"), _) => matches!(op, Op::Eq | Op::Ne),
                    (Some("a list or a table"), _) => false,
                    _ => true,
                };
                if fits {
                    return Ok(());
                }
                let name = |o: &Operand| match o {
                    Operand::Field(f) => format!("`{f}`"),
                    Operand::Literal(v) => short(v),
                };
                let at = match (l, r) {
                    (Operand::Field(f), _) | (_, Operand::Field(f)) => text
                        .find(f.as_str())
                        .map_or(1, |i| text[..i].chars().count() + 1),
                    _ => 1,
                };
                Err(format!(
                    "at column {at}: {} ({}) {op} {} ({}) cannot be compared",
                    name(l),
                    ka.unwrap_or("null"),
                    name(r),
                    kb.unwrap_or("null")
                ))
            }
        }
    }

    /// Does it hold for `summary`? An error names a missing field or a comparison of
    /// values of different kinds.
    pub fn holds(&self, summary: &Value) -> Result<bool, String> {
        match self {
            Expect::And(a, b) => Ok(a.holds(summary)? && b.holds(summary)?),
            Expect::Or(a, b) => Ok(a.holds(summary)? || b.holds(summary)?),
            Expect::Compare(l, op, r) => {
                let (a, b) = (value(summary, l)?, value(summary, r)?);
                compare(a, *op, b)
            }
        }
    }
}

fn value<'a>(summary: &'a Value, o: &'a Operand) -> Result<&'a Value, String> {
    match o {
        Operand::Field(f) => lookup(summary, f),
        Operand::Literal(v) => Ok(v),
    }
}

/// The value at a dotted path of `summary`.
pub fn lookup<'a>(summary: &'a Value, path: &str) -> Result<&'a Value, String> {
    let mut v = summary;
    for (k, part) in path.split('.').enumerate() {
        let next = match v {
            Value::Object(m) => m.get(part),
            Value::Array(a) => part.parse::<usize>().ok().and_then(|i| a.get(i)),
            _ => None,
        };
        v = next.ok_or_else(|| {
            let here = path.split('.').take(k).collect::<Vec<_>>().join(".");
            let known = match v {
                Value::Object(m) => format!(
                    "; {} has: {}",
                    if here.is_empty() {
                        "the summary"
                    } else {
                        &here
                    },
                    pendulab_core::fmt::list(&m.keys().collect::<Vec<_>>())
                ),
                Value::Array(a) => format!("; `{here}` has {} elements, from 0", a.len()),
                _ => String::new(),
            };
            format!(
                "`{}` is not a field of summary.json{known}",
                crate::input::escape(path)
            )
        })?;
    }
    Ok(v)
}

fn compare(a: &Value, op: Op, b: &Value) -> Result<bool, String> {
    use std::cmp::Ordering;
    let ord = match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (
                x.as_f64().unwrap_or(f64::NAN),
                y.as_f64().unwrap_or(f64::NAN),
            );
            x.partial_cmp(&y)
        }
        (Value::String(x), Value::String(y)) => Some(x.cmp(y)),
        (Value::Bool(x), Value::Bool(y)) if matches!(op, Op::Eq | Op::Ne) => Some(x.cmp(y)),
        // A value that is absent (null: the run never settled, never caught) equals only
        // null, and is neither below nor above any number.
        (Value::Null, Value::Null) => Some(Ordering::Equal),
        (Value::Null, _) | (_, Value::Null) => {
            return Ok(op == Op::Ne);
        }
        _ => return Err(format!("cannot compare {} {op} {}", short(a), short(b))),
    };
    let Some(o) = ord else {
        return Ok(op == Op::Ne);
    };
    Ok(match op {
        Op::Eq => o == Ordering::Equal,
        Op::Ne => o != Ordering::Equal,
        Op::Lt => o == Ordering::Less,
        Op::Le => o != Ordering::Greater,
        Op::Gt => o == Ordering::Greater,
        Op::Ge => o != Ordering::Less,
    })
}

/// A value as a message shows it.
pub fn short(v: &Value) -> String {
    match v {
        Value::Number(n) => n
            .as_f64()
            .map_or_else(|| n.to_string(), pendulab_core::fmt::number),
        Value::Array(a) => format!("[{} values]", a.len()),
        Value::Object(_) => "{...}".into(),
        other => other.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn summary() -> Value {
        json!({
            "status": "completed", "converged": true, "max_abs_theta": 0.12,
            "settling_time": null, "final_state": [0.0, 1.5, -2e-3, 0.0],
            "lqr": {"k": [1.0, 2.0]}
        })
    }

    #[test]
    fn conditions_read_as_written_and_and_binds_tighter_than_or() {
        let s = summary();
        let holds = |t: &str| Expect::parse(t).unwrap().holds(&s).unwrap();
        assert!(holds("status == \"completed\" and max_abs_theta < 0.2"));
        assert!(!holds("status == 'fell' or max_abs_theta >= 0.2"));
        // false and false or true = (false and false) or true
        assert!(holds(
            "converged == false and status == 'x' or max_abs_theta > 0.1"
        ));
        assert!(!holds(
            "converged == false and (status == 'x' or max_abs_theta > 0.1)"
        ));
        assert!(holds(
            "final_state.2 < -1e-3 and final_state.1 == 1.5 and lqr.k.1 >= 2"
        ));
        assert!(holds("settling_time == null and settling_time != 3"));
        assert!(!holds("settling_time < 3") && !holds("settling_time > 3"));
        assert!(holds("max_abs_theta <= max_abs_theta"));
        assert_eq!(
            Expect::parse("a < 1 or (b == 'x' and a < 2)")
                .unwrap()
                .fields(),
            ["a", "b"]
        );
    }

    #[test]
    fn bad_conditions_name_the_column_and_missing_fields_name_what_there_is() {
        for (text, says) in [
            ("", "empty"),
            ("max_abs_theta", "a comparison"),
            ("max_abs_theta = 1", "column 15"),
            ("(max_abs_theta < 1", "`)` expected"),
            ("max_abs_theta < 1 and", "a field or a value"),
            ("max_abs_theta < 1 xor 2", "`and`, `or` or the end"),
            ("status == \"done", "not closed"),
            ("1 < 2", "a summary field on one side"),
            ("max_abs_theta < 1e999", "not finite"),
            ("max_abs_theta < 1.2.3", "not a number"),
            ("final_state. < 1", "not a field"),
            ("max_abs_theta < 0 ; rm", "unexpected `;`"),
        ] {
            let e = Expect::parse(text).unwrap_err();
            assert!(e.contains(says), "{text}: {e}");
        }
        let s = summary();
        let e = Expect::parse("max_abs_phi < 1")
            .unwrap()
            .holds(&s)
            .unwrap_err();
        assert!(
            e.contains("`max_abs_phi`") && e.contains("max_abs_theta"),
            "{e}"
        );
        let e = Expect::parse("final_state.7 < 1")
            .unwrap()
            .check_fields(&s)
            .unwrap_err();
        assert!(e.contains("4 elements"), "{e}");
        let e = Expect::parse("status < 1").unwrap().holds(&s).unwrap_err();
        assert!(e.contains("cannot compare \"completed\" < 1"), "{e}");
        let deep = format!("{}a < 1{}", "(".repeat(40), ")".repeat(40));
        assert!(Expect::parse(&deep).unwrap_err().contains("32 deep"));
    }
}
