//! Numbers in messages: the shortest digits that read back to the same number, in
//! scientific form when very large or very small (`1e300`, `5e-324`), so a message never
//! carries hundreds of digits.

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
