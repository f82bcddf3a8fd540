//! `pendulab lesson check FILE...`: run every step of lessons headless, so their text and
//! the behaviour they describe cannot drift apart.

use clap::{Args, Subcommand};
use pendulab_lab::input::shown;
use pendulab_lab::input::BadInput;
use pendulab_lab::lesson::{check_with, Lesson};

/// `pendulab lesson ...`.
#[derive(Args, Debug)]
pub struct LessonArgs {
    #[command(subcommand)]
    pub command: LessonCommand,
}

/// What to do with lessons.
#[derive(Subcommand, Debug)]
pub enum LessonCommand {
    /// Run every step: with a solution the start must not satisfy `expect` and the solution
    /// must; without one the start must. Exit 1 naming each step that fails.
    Check {
        /// Lesson files (Markdown), or shipped lessons by name (see `pendulab lesson list`).
        #[arg(required = true, value_name = "FILE")]
        files: Vec<String>,
    },
    /// List the shipped lessons.
    List,
}

/// A file, or a shipped lesson by name.
fn open(name: &str) -> anyhow::Result<Lesson> {
    let path = std::path::Path::new(name);
    let lesson = if path.exists() {
        Lesson::load(path)
    } else if let Some(l) = pendulab_lab::lesson::SHIPPED
        .iter()
        .find(|l| l.name == name || format!("{}.md", l.name) == name)
    {
        Lesson::shipped(l)
    } else {
        return Err(BadInput(format!(
            "{}: no such file, and not a shipped lesson (see `pendulab lesson list`)",
            pendulab_lab::input::escape(name)
        ))
        .into());
    };
    lesson.map_err(|e| BadInput(e.to_string()).into())
}

/// Run the command: a failed step is an error (exit 1), a file that cannot be read is bad
/// input (exit 2).
pub fn run(args: LessonArgs) -> anyhow::Result<()> {
    match args.command {
        LessonCommand::List => {
            for l in pendulab_lab::lesson::SHIPPED {
                let title = Lesson::shipped(l).map(|l| l.title).unwrap_or_default();
                println!("{:<32} {}", l.name, shown(&title));
            }
            Ok(())
        }
        LessonCommand::Check { files } => {
            let lessons = files
                .iter()
                .map(|f| open(f))
                .collect::<anyhow::Result<Vec<_>>>()?;
            let mut failed = 0;
            let mut steps = 0;
            // A bar on a terminal while a step's runs go (hidden elsewhere).
            let bar = super::run::progress_bar();
            let shown_at = std::time::Instant::now();
            for l in &lessons {
                for (i, s) in l.steps.iter().enumerate() {
                    steps += 1;
                    let at = format!(
                        "{}:{}: step {} `{}`",
                        shown(&l.source),
                        s.line,
                        i + 1,
                        shown(&s.title)
                    );
                    let result = check_with(s, &mut |f| {
                        if shown_at.elapsed() > std::time::Duration::from_millis(300)
                            && bar.is_hidden()
                        {
                            bar.set_draw_target(indicatif::ProgressDrawTarget::stderr());
                        }
                        bar.set_position((f * 1000.0) as u64);
                    });
                    bar.set_position(0);
                    match result {
                        Ok(c) => match c.failure {
                            None => {
                                let what = match &c.solution {
                                    Some(v) => {
                                        format!("start not yet ({}); solution holds ({v})", c.start)
                                    }
                                    None => format!("holds ({})", c.start),
                                };
                                let figures = match c.figures {
                                    0 => String::new(),
                                    1 => "; its figure agrees".into(),
                                    n => format!("; its {n} figures agree"),
                                };
                                println!("ok   {at}: {what}{figures}");
                            }
                            Some(f) => {
                                failed += 1;
                                println!("FAIL {at}: {f}");
                            }
                        },
                        Err(e) => {
                            failed += 1;
                            println!("FAIL {at}: {e}");
                        }
                    }
                }
            }
            bar.finish_and_clear();
            println!(
                "{} lesson(s), {steps} step(s): {} passed, {failed} failed",
                lessons.len(),
                steps - failed
            );
            if failed > 0 {
                anyhow::bail!("{failed} of {steps} step(s) failed their check");
            }
            Ok(())
        }
    }
}
