//! Numbers in messages: the shortest digits that read back to the same number, in
//! scientific form when very large or very small (`1e300`, `5e-324`), so a message never
//! carries hundreds of digits.

#[allow(unused_imports)]
use crate::prelude::*;
/// `v` as a person reads it: `0.25`, `-3`, `1.5e300`, `5e-324`, `NaN`, `inf`.
pub fn number(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    if (1e-5..1e16).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// A limit as people write it: the shorter of `v`'s plain and scientific forms
/// (`1e9`, `0.05`, `100`, `1e-9`), both exact.
pub fn short(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let plain = format!("{v}");
    let sci = format!("{v:e}");
    if sci.len() < plain.len() {
        sci
    } else {
        plain
    }
}

/// A list for a message: whole when short, else its first items, its last and how many
/// (`kind, tau_c, family, n_params, ..., swing_kd (21)`), so a message stays one line.
pub fn list<S: AsRef<str>>(items: &[S]) -> String {
    let all: Vec<&str> = items.iter().map(|s| s.as_ref()).collect();
    let whole = all.join(", ");
    if all.len() <= 6 || whole.chars().count() <= 80 {
        return whole;
    }
    format!(
        "{}, ..., {} ({})",
        all[..4].join(", "),
        all[all.len() - 1],
        all.len()
    )
}

/// A message with serde's lists of what a field could be (`expected one of `a`, `b`,
/// ...`) shortened by [`list`], and its long numbers by [`compact`].
pub fn message(text: &str) -> String {
    let text = compact(text);
    let key = "expected one of ";
    let Some(at) = text.find(key) else {
        return text;
    };
    let (head, rest) = text.split_at(at + key.len());
    let items: Vec<&str> = rest.split(", ").collect();
    format!("{head}{}", list(&items))
}

/// `text` with every number of more than 16 characters (a limit printed from `5e-324`,
/// `1e300`) rewritten by [`number`]; all else as it was.
pub fn compact(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let b = text.as_bytes();
    let mut i = 0;
    while i < b.len() {
        let starts =
            b[i].is_ascii_digit() || (b[i] == b'-' && b.get(i + 1).is_some_and(u8::is_ascii_digit));
        let glued =
            i > 0 && (b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_' || b[i - 1] == b'.');
        if starts && !glued {
            let mut j = i + 1;
            while j < b.len() && (b[j].is_ascii_digit() || b[j] == b'.') {
                j += 1;
            }
            // An exponent, if one follows.
            if j < b.len() && (b[j] == b'e' || b[j] == b'E') {
                let mut k = j + 1;
                if k < b.len() && (b[k] == b'-' || b[k] == b'+') {
                    k += 1;
                }
                if k < b.len() && b[k].is_ascii_digit() {
                    while k < b.len() && b[k].is_ascii_digit() {
                        k += 1;
                    }
                    j = k;
                }
            }
            let token = &text[i..j];
            match token.parse::<f64>() {
                Ok(v) if token.len() > 16 => out.push_str(&number(v)),
                _ => out.push_str(token),
            }
            i = j;
        } else {
            let c = text[i..].chars().next().expect("in bounds");
            out.push(c);
            i += c.len_utf8();
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_short_and_read_back_exactly() {
        for (v, s) in [
            (0.25, "0.25"),
            (-3.0, "-3"),
            (1e300, "1e300"),
            (5e-324, "5e-324"),
            (1.5e-7, "1.5e-7"),
            (123456.789, "123456.789"),
            (f64::NAN, "NaN"),
            (f64::INFINITY, "inf"),
            (0.0, "0"),
        ] {
            assert_eq!(number(v), s);
        }
        for (v, s) in [
            (1e9, "1e9"),
            (0.05, "0.05"),
            (100.0, "100"),
            (1e-9, "1e-9"),
            (1e3, "1e3"),
        ] {
            assert_eq!(short(v), s);
            assert_eq!(short(v).parse::<f64>().unwrap(), v);
        }
        for v in [
            1e300,
            5e-324,
            0.1,
            1.0 / 3.0,
            -2.5e-12,
            9.007199254740993e15,
        ] {
            assert_eq!(number(v).parse::<f64>().unwrap(), v, "{v}");
            assert!(number(v).len() <= 24, "{}", number(v));
        }
    }
}
