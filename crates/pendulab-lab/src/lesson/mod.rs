//! Lessons: guided steps through the method, written as plain Markdown files that any
//! teacher can change or add to (`lessons/NN-name.md`).
//!
//! A lesson is a level-1 heading (its title), an introduction, then steps. Each step
//! starts with a level-2 heading, followed by a fenced `toml` block and the step's text:
//!
//! ````markdown
//! ## Shorter intervals ask for more force
//!
//! ```toml
//! preset = "cart-pole-stabilize"
//! set = ["controller.tau_c=0.5"]
//! duration = 6.0
//! expect = "status == \"completed\""
//! solution = ["controller.tau_c=1.3"]
//! ```
//!
//! Text of the step...
//! ````
//!
//! `preset` (a shipped name, or a file beside the lesson) and `set` (exactly `--set`) are
//! the step's starting point; `expect` is a condition on the run's `summary.json`
//! ([`expect`]); `solution`, for steps that ask the student to change something, are
//! overrides that satisfy it. [`check`] runs a step as `pendulab lesson check` does.

pub mod expect;
pub mod figure;

use expect::Expect;
use figure::{Figure, Of};
use pendulab_core::preset::Preset;
use serde::Deserialize;
use serde_json::Value;
use std::fmt;

/// A lesson shipped with pendulab (embedded in the binary).
#[derive(Clone, Copy, Debug)]
pub struct ShippedLesson {
    /// File name, without `.md`.
    pub name: &'static str,
    /// Markdown text.
    pub text: &'static str,
}

macro_rules! lessons {
    ($($name:literal),* $(,)?) => {
        &[$(ShippedLesson { name: $name, text: include_str!(concat!("../../../../lessons/", $name, ".md")) }),*]
    };
}

/// Every shipped lesson, in teaching order (a test checks the folder holds no other).
pub const SHIPPED: &[ShippedLesson] = lessons!(
    "01-feedback-linearisation",
    "02-one-decision",
    "03-tau-c-and-the-input",
    "04-contraction-and-dead-beat",
    "05-model-error",
    "06-limits-and-saturation",
    "07-limit-cycles",
    "08-two-unactuated-links",
    "09-lqr-against-nmpc",
    "10-swing-up-and-catch",
    "11-the-controller-does-not-know-the-state",
);

/// Largest lesson file read.
pub const MAX_LESSON_BYTES: usize = 1 << 20;

/// A lesson file that cannot be used: where and why.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{file}:{line}: {message}")]
pub struct LessonError {
    /// The file (or shipped lesson) it is in.
    pub file: String,
    /// 1-based line.
    pub line: usize,
    /// What is wrong, naming the field and the rule.
    pub message: String,
}

/// A lesson.
#[derive(Clone, Debug, PartialEq)]
pub struct Lesson {
    /// Where it came from (a file name, or the shipped lesson's name).
    pub source: String,
    /// Its title (the level-1 heading, else the file name).
    pub title: String,
    /// Markdown before the first step.
    pub intro: String,
    /// The steps.
    pub steps: Vec<Step>,
}

/// The settings block of a step, as written.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
struct StepToml {
    preset: String,
    #[serde(default)]
    set: Vec<String>,
    duration: Option<f64>,
    expect: String,
    solution: Option<Vec<String>>,
}

/// One step.
#[derive(Clone, Debug, PartialEq)]
pub struct Step {
    /// Its heading.
    pub title: String,
    /// Line of its heading.
    pub line: usize,
    /// The preset it starts from.
    pub preset: String,
    /// Overrides of its starting point (`--set`).
    pub set: Vec<String>,
    /// Simulated duration of its check, if not the preset's.
    pub duration: Option<f64>,
    /// The condition, as written.
    pub expect_text: String,
    /// The condition.
    pub expect: Expect,
    /// Overrides that satisfy `expect`, for steps that ask for a change.
    pub solution: Option<Vec<String>>,
    /// Markdown of the step (after the settings block), each figure shown as its value.
    pub text: String,
    /// The figures its text states about its runs (`{{ended_at ~ 0.88 s}}`).
    pub figures: Vec<Figure>,
    /// Line of the settings block's first line (for messages).
    toml_line: usize,
}

impl Step {
    /// The overrides of the starting point, `duration` included.
    pub fn start_overrides(&self) -> Vec<String> {
        let mut s = self.set.clone();
        if let Some(d) = self.duration {
            s.push(format!("simulation.duration={d:?}"));
        }
        s
    }

    /// The overrides of the solution: the start's, then the solution's.
    pub fn solution_overrides(&self) -> Option<Vec<String>> {
        let sol = self.solution.as_ref()?;
        let mut s = self.start_overrides();
        s.extend(sol.iter().cloned());
        Some(s)
    }
}

/// A step as read: its heading's line, its title, and its numbered lines.
type RawStep = (usize, String, Vec<(usize, String)>);

fn heading(line: &str, level: usize) -> Option<&str> {
    let hashes = "#".repeat(level);
    let rest = line.strip_prefix(&hashes)?;
    if rest.starts_with('#') {
        return None;
    }
    let t = rest.strip_prefix(' ')?.trim();
    Some(t.trim_end_matches('#').trim())
}

/// Most plant steps a step's run may take (its duration over its `dt`): the work a
/// check asks, whatever the seconds say.
pub const MAX_STEP_WORK: f64 = 1e7;

/// Does `line` close a fenced block opened with `marker` (the same fence character, at
/// least as many, and nothing after but spaces)? A line such as ```` ```python ```` in a
/// `toml` block is text of the block, not its end.
fn closes(line: &str, marker: &str) -> bool {
    let t = line.trim();
    let Some(c) = marker.chars().next() else {
        return false;
    };
    !t.is_empty() && t.chars().all(|x| x == c) && t.chars().count() >= marker.chars().count()
}

/// A step's run within [`MAX_STEP_WORK`] plant steps, or why not.
pub fn work(preset: &Preset, duration: Option<f64>) -> Result<(), String> {
    let d = duration.unwrap_or(preset.simulation.duration);
    let steps = d / preset.simulation.dt;
    if steps > MAX_STEP_WORK {
        return Err(format!(
            "{} plant steps (duration {} s at dt = {} s): more than a step may take ({}); shorten it or take a longer dt",
            pendulab_core::fmt::short(steps.round()),
            pendulab_core::fmt::short(d),
            pendulab_core::fmt::short(preset.simulation.dt),
            pendulab_core::fmt::short(MAX_STEP_WORK)
        ));
    }
    Ok(())
}

impl Lesson {
    /// Read a lesson from its text; `source` names it in messages, `dir` is where files
    /// its steps name are looked for. Every step's preset and overrides are validated as
    /// `--set` validates them, and its condition's fields against the summary of a run.
    pub fn parse(
        text: &str,
        source: &str,
        dir: Option<&std::path::Path>,
    ) -> Result<Self, LessonError> {
        let err = |line: usize, message: String| LessonError {
            file: source.to_string(),
            line,
            message,
        };
        if text.len() > MAX_LESSON_BYTES {
            return Err(err(
                1,
                format!("the file is larger than {MAX_LESSON_BYTES} bytes"),
            ));
        }
        let mut title = None;
        let mut intro = String::new();
        let mut raw: Vec<RawStep> = Vec::new();
        let mut fence: Option<String> = None;
        for (i, line) in text.lines().enumerate() {
            let n = i + 1;
            let trimmed = line.trim_start();
            if let Some(f) = &fence {
                if closes(line, f) {
                    fence = None;
                }
            } else if trimmed.starts_with("```") || trimmed.starts_with("~~~") {
                let marker: String = trimmed
                    .chars()
                    .take_while(|c| *c == '`' || *c == '~')
                    .collect();
                fence = Some(marker);
            } else if let Some(t) = heading(line, 2) {
                // A title is printed on terminals and drawn: its control characters are
                // shown escaped.
                raw.push((n, crate::input::escape(t), Vec::new()));
                continue;
            } else if let (Some(t), None, true) = (heading(line, 1), &title, raw.is_empty()) {
                title = Some(crate::input::escape(t));
                continue;
            }
            match raw.last_mut() {
                Some((_, _, lines)) => lines.push((n, line.to_string())),
                None => {
                    intro.push_str(line);
                    intro.push('\n');
                }
            }
        }
        if fence.is_some() {
            return Err(err(
                text.lines().count(),
                "a fenced block is not closed".into(),
            ));
        }
        if raw.is_empty() {
            return Err(err(
                1,
                "the lesson has no steps (a step starts with a `## ` heading)".into(),
            ));
        }
        let mut steps = Vec::new();
        for (line, title, lines) in raw {
            steps.push(step(source, dir, line, title, &lines)?);
        }
        let title = title.unwrap_or_else(|| source.trim_end_matches(".md").to_string());
        Ok(Lesson {
            source: source.to_string(),
            title,
            intro: intro.trim().to_string(),
            steps,
        })
    }

    /// A shipped lesson.
    pub fn shipped(l: &ShippedLesson) -> Result<Self, LessonError> {
        Self::parse(l.text, &format!("lessons/{}.md", l.name), None)
    }

    /// Read a lesson file.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn load(path: &std::path::Path) -> Result<Self, LessonError> {
        let name = path.display().to_string();
        let err = |message: String| LessonError {
            file: name.clone(),
            line: 1,
            message,
        };
        let meta = std::fs::metadata(path).map_err(|e| err(format!("cannot read: {e}")))?;
        if !meta.is_file() || meta.len() > MAX_LESSON_BYTES as u64 {
            return Err(err(format!(
                "not a lesson: a lesson is a Markdown file of at most {MAX_LESSON_BYTES} bytes"
            )));
        }
        let bytes = std::fs::read(path).map_err(|e| err(format!("cannot read: {e}")))?;
        let text = String::from_utf8(bytes).map_err(|_| err("not UTF-8 text".into()))?;
        Self::parse(&text, &name, path.parent())
    }
}

/// The step whose heading is at `line`, from the lines under it.
fn step(
    source: &str,
    dir: Option<&std::path::Path>,
    line: usize,
    title: String,
    lines: &[(usize, String)],
) -> Result<Step, LessonError> {
    let err = |line: usize, message: String| LessonError {
        file: source.to_string(),
        line,
        message,
    };
    // The first fenced block, which must be `toml`, before any other text but blank lines.
    let first = lines.iter().position(|(_, l)| !l.trim().is_empty());
    let Some(first) = first.filter(|&i| {
        let t = lines[i].1.trim();
        t.starts_with("```") || t.starts_with("~~~")
    }) else {
        return Err(err(
            line,
            format!(
                "step `{title}`: its heading must be followed by a ```toml block of its settings"
            ),
        ));
    };
    let open = lines[first].1.trim();
    let marker: String = open
        .chars()
        .take_while(|c| *c == '`' || *c == '~')
        .collect();
    let info = open[marker.len()..].trim();
    if info != "toml" {
        return Err(err(
            lines[first].0,
            format!("step `{title}`: its settings block must be ```toml, not ```{info}"),
        ));
    }
    let close = lines[first + 1..]
        .iter()
        .position(|(_, l)| closes(l, &marker))
        .map(|k| first + 1 + k)
        .expect("fences were matched");
    let toml_line = lines[first].0 + 1;
    let body: String = lines[first + 1..close]
        .iter()
        .map(|(_, l)| format!("{l}\n"))
        .collect();
    let (figures, text) = figure::parse(&lines[close + 1..])
        .map_err(|(n, e)| err(n, format!("step `{title}`: {e}")))?;
    // The line of `key = ...` in the block, for messages about that key.
    let key_line = |key: &str| {
        lines[first + 1..close]
            .iter()
            .find(|(_, l)| {
                l.trim_start()
                    .strip_prefix(key)
                    .is_some_and(|r| r.trim_start().starts_with('='))
            })
            .map_or(toml_line, |(n, _)| *n)
    };
    let parsed: StepToml = toml::from_str(&body).map_err(|e| {
        let at = e
            .span()
            .map(|s| body[..s.start.min(body.len())].matches('\n').count())
            .unwrap_or(0);
        err(
            toml_line + at,
            format!("step `{title}`: {}", e.message().trim()),
        )
    })?;
    let expect = Expect::parse(&parsed.expect)
        .map_err(|e| err(key_line("expect"), format!("step `{title}`: expect: {e}")))?;
    if let Some(d) = parsed.duration {
        if !(d.is_finite() && d > 0.0 && d <= 600.0) {
            return Err(err(
                key_line("duration"),
                format!(
                    "step `{title}`: duration = {}: must be in (0, 600] s (a step is a few minutes of a student's time)",
                    pendulab_core::fmt::number(d)
                ),
            ));
        }
    }
    let preset = match dir.map(|d| d.join(&parsed.preset)).filter(|p| p.is_file()) {
        Some(p) => p.display().to_string(),
        None => parsed.preset.clone(),
    };
    let s = Step {
        title: title.clone(),
        line,
        preset,
        set: parsed.set,
        duration: parsed.duration,
        expect_text: parsed.expect,
        expect,
        solution: parsed.solution,
        text: text.trim().to_string(),
        figures,
        toml_line,
    };
    // The starting point and the solution load as `--set` would; the condition names
    // fields a summary has (that of the start at t = 0, which has every field its runs do).
    let at = |key: &str| key_line(key);
    Preset::load(&s.preset, &[]).map_err(|e| err(at("preset"), format!("step `{title}`: {e}")))?;
    let start = Preset::load(&s.preset, &s.start_overrides())
        .map_err(|e| err(at("set"), format!("step `{title}`: {e}")))?;
    let work_line = if parsed.duration.is_some() {
        at("duration")
    } else {
        at("set")
    };
    work(&start, None).map_err(|e| err(work_line, format!("step `{title}`: {e}")))?;
    if let Some(sol) = s.solution_overrides() {
        let p = Preset::load(&s.preset, &sol)
            .map_err(|e| err(at("solution"), format!("step `{title}`: solution: {e}")))?;
        work(&p, None)
            .map_err(|e| err(at("solution"), format!("step `{title}`: solution: {e}")))?;
    }
    let summary = summary_of(&start, Some(0.0));
    s.expect
        .check_fields(&summary)
        .and_then(|_| s.expect.check_kinds(&summary, &s.expect_text))
        .map_err(|e| err(at("expect"), format!("step `{title}`: expect: {e}")))?;
    for f in &s.figures {
        expect::lookup(&summary, &f.field)
            .map_err(|e| err(f.line, format!("step `{title}`: figure: {e}")))?;
        match &f.of {
            Of::Solution if s.solution.is_none() => {
                return Err(err(
                    f.line,
                    format!(
                        "step `{title}`: figure {{{{{}}}}} reads the solution's run, and the step has no solution",
                        f.written()
                    ),
                ));
            }
            Of::With(o) => {
                let mut all = s.start_overrides();
                all.extend(o.iter().cloned());
                let p = Preset::load(&s.preset, &all)
                    .map_err(|e| err(f.line, format!("step `{title}`: figure: {e}")))?;
                work(&p, None).map_err(|e| err(f.line, format!("step `{title}`: figure: {e}")))?;
            }
            _ => {}
        }
    }
    Ok(s)
}

/// The `summary.json` of `preset` run for `duration` (its own when `None`), as `pendulab
/// run --no-timing` writes it.
pub fn summary_of(preset: &Preset, duration: Option<f64>) -> Value {
    summary_with(preset, duration, &mut |_| {})
}

/// [`summary_of`], telling `progress` the fraction of the run done as it goes.
pub fn summary_with(
    preset: &Preset,
    duration: Option<f64>,
    progress: &mut dyn FnMut(f64),
) -> Value {
    let mut p = preset.clone();
    if let Some(d) = duration {
        p.simulation.duration = d;
    }
    let mut sim = p.build();
    sim.run_to_end(&mut pendulab_core::simulation::Discard, |f| {
        progress(f);
        true
    });
    let summary = pendulab_core::simulation::Summary::new(&sim, p.simulation.tolerance);
    let text = crate::records::summary_json(
        &summary,
        p.machine,
        &p.name,
        &p.target_warnings(),
        crate::records::OutputOptions {
            no_timing: true,
            ..Default::default()
        },
    );
    serde_json::from_slice(&text).expect("a summary is JSON")
}

/// What a step's check found.
#[derive(Clone, Debug, PartialEq)]
pub struct Verdict {
    /// Does `expect` hold?
    pub holds: bool,
    /// The fields it reads and their values (for messages: what the student sees).
    pub values: Vec<(String, String)>,
}

impl fmt::Display for Verdict {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let v: Vec<String> = self
            .values
            .iter()
            .map(|(k, v)| format!("{k} = {v}"))
            .collect();
        f.write_str(&v.join(", "))
    }
}

/// Evaluate a step's condition on a summary.
pub fn verdict(step: &Step, summary: &Value) -> Result<Verdict, String> {
    let holds = step.expect.holds(summary)?;
    let values = step
        .expect
        .fields()
        .into_iter()
        .map(|f| {
            let v = expect::lookup(summary, f)
                .map(expect::short)
                .unwrap_or_default();
            (f.to_string(), v)
        })
        .collect();
    Ok(Verdict { holds, values })
}

/// The result of checking one step headless.
#[derive(Clone, Debug, PartialEq)]
pub struct StepCheck {
    /// The start's verdict.
    pub start: Verdict,
    /// The solution's verdict, for steps that have one.
    pub solution: Option<Verdict>,
    /// Why the step fails `lesson check`, if it does.
    pub failure: Option<String>,
    /// The figures of its text checked.
    pub figures: usize,
}

/// Run a step as `pendulab lesson check` does: with a solution, the start must not satisfy
/// `expect` and the solution must; without, the start must.
pub fn check(step: &Step) -> Result<StepCheck, String> {
    check_with(step, &mut |_| {})
}

/// [`check`], telling `progress` how far its runs are (0 to 1 over both).
pub fn check_with(step: &Step, progress: &mut dyn FnMut(f64)) -> Result<StepCheck, String> {
    let load = |o: &[String]| {
        let p = Preset::load(&step.preset, o).map_err(|e| e.to_string())?;
        work(&p, None)?;
        Ok::<_, String>(p)
    };
    let solved = step.solution_overrides();
    let share = if solved.is_some() { 0.5 } else { 1.0 };
    let start_summary = {
        let p = load(&step.start_overrides())?;
        summary_with(&p, None, &mut |f| progress(f * share))
    };
    let start = verdict(step, &start_summary)?;
    let solution_summary = match solved {
        Some(o) => {
            let p = load(&o)?;
            Some(summary_with(&p, None, &mut |f| progress(0.5 + f * 0.5)))
        }
        None => None,
    };
    let solution = match &solution_summary {
        Some(s) => Some(verdict(step, s)?),
        None => None,
    };
    // The figures the text states, each against the run it reads (the runs `with`
    // figures name, each once).
    let mut variants: Vec<(Vec<String>, Value)> = Vec::new();
    let mut figures: Vec<String> = Vec::new();
    for f in &step.figures {
        let summary = match (&f.of, &solution_summary) {
            (Of::Solution, Some(s)) => s,
            (Of::With(o), _) => {
                let i = match variants.iter().position(|(w, _)| w == o) {
                    Some(i) => i,
                    None => {
                        let mut all = step.start_overrides();
                        all.extend(o.iter().cloned());
                        let p = load(&all)?;
                        variants.push((o.clone(), summary_of(&p, None)));
                        variants.len() - 1
                    }
                };
                &variants[i].1
            }
            _ => &start_summary,
        };
        if let Err(e) = f.check(summary) {
            figures.push(e);
        }
    }
    let failure = match &solution {
        Some(_) if start.holds => Some(format!(
            "the starting point already satisfies `{}` ({start}): the step asks for nothing",
            step.expect_text
        )),
        Some(s) if !s.holds => Some(format!(
            "the solution does not satisfy `{}` ({s})",
            step.expect_text
        )),
        None if !start.holds => Some(format!(
            "the starting point does not satisfy `{}` ({start}), and the step has no solution",
            step.expect_text
        )),
        _ => None,
    };
    let failure = failure.or_else(|| match figures.len() {
        0 => None,
        1 => Some(figures[0].clone()),
        n => Some(format!("{} (and {} more figures off)", figures[0], n - 1)),
    });
    Ok(StepCheck {
        start,
        solution,
        failure,
        figures: step.figures.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = r#"# A lesson

Intro *text*.

## First step

```toml
preset = "cart-pole-stabilize"
set = ["controller.tau_c=0.5"]
duration = 4.0
expect = "status == \"completed\""
solution = ["controller.tau_c=1.3"]
```

Text with code:

```text
## not a heading
```

## Look only

```toml
preset = "ecp505-stabilize"
duration = 6.0
expect = "converged == true"
```

More.
"#;

    #[test]
    fn a_lesson_reads_into_its_steps_with_their_lines() {
        let l = Lesson::parse(GOOD, "good.md", None).unwrap();
        assert_eq!(l.title, "A lesson");
        assert_eq!(l.intro, "Intro *text*.");
        assert_eq!(l.steps.len(), 2, "a heading inside a fenced block is text");
        let s = &l.steps[0];
        assert_eq!(
            (s.title.as_str(), s.line, s.toml_line),
            ("First step", 5, 8)
        );
        assert_eq!(s.set, ["controller.tau_c=0.5"]);
        assert!(s.text.starts_with("Text with code:") && s.text.contains("## not a heading"));
        assert_eq!(
            s.solution_overrides().unwrap(),
            [
                "controller.tau_c=0.5",
                "simulation.duration=4.0",
                "controller.tau_c=1.3"
            ]
        );
        assert_eq!(l.steps[1].solution, None);
    }

    fn error(text: &str) -> LessonError {
        Lesson::parse(text, "bad.md", None).unwrap_err()
    }

    #[test]
    fn every_failure_of_a_lesson_file_names_its_line_and_rule() {
        let step = |toml: &str| format!("# L\n\n## S\n\n```toml\n{toml}\n```\n\ntext\n");
        for (text, line, says) in [
            ("# L\n\nno steps\n".to_string(), 1, "no steps"),
            ("## S\n\ntext first\n".to_string(), 1, "followed by a ```toml block"),
            ("## S\n\n```json\n{}\n```\n".to_string(), 3, "must be ```toml"),
            ("## S\n\n```toml\npreset = \"x\"\n".to_string(), 4, "not closed"),
            (step("preset = \"ecp505-stabilize\"\nexpect = \"converged == true\"\nexpect = \"x\""), 8, "duplicate key"),
            (step("preset = \"ecp505-stabilize\"\nexpect = \"converged == true\"\ncolour = 1"), 8, "unknown field `colour`"),
            (step("preset = \"ecp505-stabilize\""), 6, "missing field `expect`"),
            (step("preset = \"ecp505-stabilize\"\n\nexpect = \"max_abs_phi < 1\""), 8, "`max_abs_phi` is not a field"),
            (step("preset = \"ecp505-stabilize\"\nexpect = \"converged = true\""), 7, "expect: at column 11"),
            (step("preset = \"ecp505-stabilize\"\nset = [\"controller.tau_c=-1\"]\nexpect = \"converged == true\""), 7, "controller.tau_c"),
            (step("preset = \"no-such-preset\"\nexpect = \"converged == true\""), 6, "unknown preset"),
            (step("preset = \"ecp505-stabilize\"\nexpect = \"converged == true\"\nsolution = [\"plant.m9=1\"]"), 8, "solution: "),
            (step("preset = \"ecp505-stabilize\"\nduration = -1.0\nexpect = \"converged == true\""), 7, "duration = -1"),
        ] {
            let e = error(&text);
            assert_eq!(e.line, line, "{text}\n{e}");
            assert!(e.message.contains(says), "{text}\n{e}");
            assert!(e.to_string().starts_with(&format!("bad.md:{line}: ")), "{e}");
        }
    }

    #[test]
    fn a_step_whose_solution_fails_its_check_is_reported_with_the_values() {
        let l = Lesson::parse(GOOD, "good.md", None).unwrap();
        let c = check(&l.steps[0]).unwrap();
        assert!(c.failure.is_none(), "{:?}", c.failure);
        assert!(!c.start.holds && c.solution.as_ref().unwrap().holds);
        // A broken copy: the "solution" is the failing start itself.
        let broken = GOOD.replace(
            "solution = [\"controller.tau_c=1.3\"]",
            "solution = [\"controller.tau_c=0.45\"]",
        );
        let l = Lesson::parse(&broken, "broken.md", None).unwrap();
        let c = check(&l.steps[0]).unwrap();
        let f = c.failure.unwrap();
        assert!(
            f.contains("the solution does not satisfy") && f.contains("status = \""),
            "{f}"
        );
        // A look-only step that does not hold as it starts.
        let look = GOOD.replace(
            "expect = \"converged == true\"",
            "expect = \"converged == false\"",
        );
        let l = Lesson::parse(&look, "look.md", None).unwrap();
        let f = check(&l.steps[1]).unwrap().failure.unwrap();
        assert!(
            f.contains("has no solution") && f.contains("converged = true"),
            "{f}"
        );
    }
}
