//! Figures a lesson's text states about a run, written so that `lesson check` checks
//! them: `{{ended_at ~ 0.88 s}}` is shown as `0.88 s` and must be within 5 % of the
//! step's run; `{{max_abs_s ~ 0.072 m ± 0.002}}` gives its own tolerance (`+-` for `±`,
//! `%` after it for a share); `{{solution: settling_time ~ 3 s}}` reads the solution's run,
//! `{{with controller.kind=lqr: settling_time ~ 5.2 s}}` the start's with more overrides.

use serde_json::Value;

/// The share a figure may differ by when it gives no tolerance.
pub const DEFAULT_SHARE: f64 = 0.05;

/// How far the run's value may be from the figure.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Tolerance {
    /// A share of the figure (0.05: 5 %).
    Share(f64),
    /// In the figure's unit.
    Absolute(f64),
}

/// The run a figure reads.
#[derive(Clone, Debug, PartialEq)]
pub enum Of {
    /// The step's start.
    Start,
    /// The step's solution.
    Solution,
    /// The start with these overrides too (`--set`).
    With(Vec<String>),
}

/// One figure of a step's text.
#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    /// Its line in the file.
    pub line: usize,
    /// The summary field it is (`ended_at`, `final_state.2`).
    pub field: String,
    /// The run it reads.
    pub of: Of,
    /// The value written.
    pub value: f64,
    /// The value as written, with its unit: what the text shows.
    pub shown: String,
    /// How far the run may be from it.
    pub tolerance: Tolerance,
}

impl Figure {
    /// The figure as written between the braces, for messages.
    pub fn written(&self) -> String {
        let tol = match self.tolerance {
            Tolerance::Share(s) if s == DEFAULT_SHARE => String::new(),
            Tolerance::Share(s) => format!(" ± {}%", pendulab_core::fmt::number(s * 100.0)),
            Tolerance::Absolute(a) => format!(" ± {}", pendulab_core::fmt::number(a)),
        };
        let of = match &self.of {
            Of::Start => String::new(),
            Of::Solution => "solution: ".into(),
            Of::With(o) => format!("with {}: ", o.join(" ")),
        };
        format!("{of}{} ~ {}{tol}", self.field, self.shown)
    }

    /// Does `run` (the value of the run it reads) agree with it?
    pub fn agrees(&self, run: f64) -> bool {
        let allowed = match self.tolerance {
            Tolerance::Share(s) => s * self.value.abs(),
            Tolerance::Absolute(a) => a,
        };
        // The figure is written rounded: its last digit's half is always allowed too.
        (run - self.value).abs() <= allowed.max(half_last_digit(&self.shown)) * (1.0 + 1e-12)
    }

    /// Check it against a run's summary: `Err` names the figure, its line and the run's
    /// value.
    pub fn check(&self, summary: &Value) -> Result<(), String> {
        let whose = match &self.of {
            Of::Start => "the run".to_string(),
            Of::Solution => "the solution's run".to_string(),
            Of::With(o) => format!("the run with {}", crate::input::shown(&o.join(" "))),
        };
        let got = super::expect::lookup(summary, &self.field)?;
        let Some(run) = got.as_f64() else {
            return Err(format!(
                "figure {{{{{}}}}} (line {}): {whose} gives {}, not a number",
                self.written(),
                self.line,
                super::expect::short(got)
            ));
        };
        if self.agrees(run) {
            return Ok(());
        }
        let off = match self.tolerance {
            Tolerance::Share(s) => {
                format!("more than {} % off", pendulab_core::fmt::number(s * 100.0))
            }
            Tolerance::Absolute(a) => format!("more than {} off", pendulab_core::fmt::number(a)),
        };
        Err(format!(
            "figure {{{{{}}}}} (line {}): {whose} gives {}, {off}",
            self.written(),
            self.line,
            pendulab_core::fmt::number(run)
        ))
    }
}

/// Half of the last written digit of the number that starts `shown` (`0.88 s`: 0.005).
fn half_last_digit(shown: &str) -> f64 {
    let number: String = shown
        .trim_start_matches(['-', '+'])
        .chars()
        .take_while(|c| c.is_ascii_digit() || *c == '.')
        .collect();
    let decimals = number.split_once('.').map_or(0, |(_, d)| d.len());
    0.5 * 10f64.powi(-(decimals as i32))
}

/// Read one figure from what stands between `{{` and `}}`.
fn parse_one(inner: &str, line: usize) -> Result<Figure, String> {
    let usage = "a figure is {{FIELD ~ VALUE [UNIT] [± TOLERANCE[%]]}}, e.g. {{ended_at ~ 0.88 s}}";
    let t = inner.trim();
    let (of, rest) = if let Some(r) = t.strip_prefix("solution:") {
        (Of::Solution, r)
    } else if let Some((w, r)) = t.strip_prefix("with ").and_then(|r| r.split_once(':')) {
        let o: Vec<String> = w.split_whitespace().map(str::to_string).collect();
        if o.is_empty() || o.iter().any(|x| !x.contains('=')) {
            return Err(format!(
                "`{{{{{}}}}}`: `with` takes KEY=VALUE overrides before its `:`",
                crate::input::shown(t)
            ));
        }
        (Of::With(o), r)
    } else {
        (Of::Start, t)
    };
    let Some((field, rest)) = rest.split_once('~') else {
        return Err(format!(
            "`{{{{{}}}}}`: no `~`; {usage}",
            crate::input::shown(inner.trim())
        ));
    };
    let field = field.trim();
    if field.is_empty()
        || !field
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '.')
    {
        return Err(format!(
            "`{{{{{}}}}}`: `{}` is no field name; {usage}",
            crate::input::shown(inner.trim()),
            crate::input::shown(field)
        ));
    }
    let (shown, tol) = match rest.split_once('±').or_else(|| rest.split_once("+-")) {
        Some((v, t)) => (v.trim(), Some(t.trim())),
        None => (rest.trim(), None),
    };
    let number = shown.split_whitespace().next().unwrap_or("");
    let value: f64 = number
        .parse()
        .ok()
        .filter(|v: &f64| v.is_finite())
        .ok_or_else(|| {
            format!(
                "`{{{{{}}}}}`: `{}` is not a number; {usage}",
                crate::input::shown(inner.trim()),
                crate::input::shown(number)
            )
        })?;
    let tolerance = match tol {
        None => Tolerance::Share(DEFAULT_SHARE),
        Some(t) => {
            let (t, share) = match t.strip_suffix('%') {
                Some(t) => (t.trim(), true),
                None => (t, false),
            };
            let v: f64 = t
                .parse()
                .ok()
                .filter(|v: &f64| v.is_finite() && *v >= 0.0)
                .ok_or_else(|| {
                    format!(
                        "`{{{{{}}}}}`: the tolerance `{}` is not a number of at least 0",
                        crate::input::shown(inner.trim()),
                        crate::input::shown(t)
                    )
                })?;
            if share {
                Tolerance::Share(v / 100.0)
            } else {
                Tolerance::Absolute(v)
            }
        }
    };
    Ok(Figure {
        line,
        field: field.to_string(),
        of,
        value,
        shown: shown.to_string(),
        tolerance,
    })
}

/// The figures of a step's text lines, and the text with each shown as its value.
pub fn parse(lines: &[(usize, String)]) -> Result<(Vec<Figure>, String), (usize, String)> {
    let mut figures = Vec::new();
    let mut text = String::new();
    for (n, l) in lines {
        let mut rest = l.as_str();
        while let Some(start) = rest.find("{{") {
            text.push_str(&rest[..start]);
            let after = &rest[start + 2..];
            let Some(end) = after.find("}}") else {
                return Err((
                    *n,
                    "a figure's `{{` is not closed by `}}` on its line".into(),
                ));
            };
            let f = parse_one(&after[..end], *n).map_err(|e| (*n, e))?;
            text.push_str(&f.shown);
            figures.push(f);
            rest = &after[end + 2..];
        }
        text.push_str(rest);
        text.push('\n');
    }
    Ok((figures, text))
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn one(s: &str) -> Figure {
        let (f, _) = parse(&[(3, s.to_string())]).unwrap();
        f.into_iter().next().unwrap()
    }

    #[test]
    fn a_figure_is_shown_as_its_value_and_read_with_its_tolerance() {
        let (f, text) = parse(&[(
            4,
            "stops after {{ended_at ~ 0.88 s}}, at most {{solution: max_abs_s ~ 0.072 m ± 0.002}}."
                .to_string(),
        )])
        .unwrap();
        assert_eq!(text, "stops after 0.88 s, at most 0.072 m.\n");
        assert_eq!(
            (f[0].field.as_str(), f[0].value, &f[0].of),
            ("ended_at", 0.88, &Of::Start)
        );
        assert_eq!(f[0].tolerance, Tolerance::Share(0.05));
        assert_eq!(f[1].tolerance, Tolerance::Absolute(0.002));
        assert!(f[1].of == Of::Solution && f[1].line == 4);
        let w = one("{{with controller.kind=lqr plant.m2=1: settling_time ~ 5.2 s}}");
        assert_eq!(
            w.of,
            Of::With(vec!["controller.kind=lqr".into(), "plant.m2=1".into()])
        );
        assert_eq!(
            w.written(),
            "with controller.kind=lqr plant.m2=1: settling_time ~ 5.2 s"
        );
        assert_eq!(one("{{t ~ 2 +- 10%}}").tolerance, Tolerance::Share(0.1));
    }

    #[test]
    fn a_figure_holds_within_its_tolerance_and_fails_past_it_naming_itself() {
        let f = one("{{ended_at ~ 0.88 s}}");
        let s = |v: f64| json!({ "ended_at": v, "settling_time": null });
        assert!(f.check(&s(0.88)).is_ok());
        assert!(f.check(&s(0.88 * 1.049)).is_ok() && f.check(&s(0.88 * 0.951)).is_ok());
        let e = f.check(&s(0.88 * 1.5)).unwrap_err();
        assert!(
            e.contains("{{ended_at ~ 0.88 s}}")
                && e.contains("line 3")
                && e.contains("1.32")
                && e.contains("5 % off"),
            "{e}"
        );
        assert!(f.check(&s(0.88 * 0.94)).is_err());
        // Written rounded: within half its last digit always holds (0 ± 0.0005).
        assert!(one("{{ended_at ~ 0.000}}").check(&s(0.0004)).is_ok());
        assert!(one("{{ended_at ~ 0.000}}").check(&s(0.0006)).is_err());
        let e = one("{{settling_time ~ 3 s}}").check(&s(1.0)).unwrap_err();
        assert!(e.contains("null, not a number"), "{e}");
        let e = one("{{nope ~ 3 s}}").check(&s(1.0)).unwrap_err();
        assert!(e.contains("`nope` is not a field"), "{e}");
    }

    #[test]
    fn a_badly_written_figure_is_refused_with_its_line_and_the_form() {
        for (s, says) in [
            ("{{ended_at 0.88}}", "no `~`"),
            ("{{ ~ 0.88}}", "no field name"),
            ("{{ended_at ~ about}}", "`about` is not a number"),
            ("{{ended_at ~ 1 ± -2}}", "tolerance `-2`"),
            ("{{ended_at ~ 1", "not closed"),
            ("{{with : t ~ 1}}", "KEY=VALUE"),
        ] {
            let (line, e) = parse(&[(9, s.to_string())]).unwrap_err();
            assert_eq!(line, 9);
            assert!(e.contains(says), "{s}: {e}");
        }
    }
}
