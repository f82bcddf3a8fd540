//! `pendulab app`: the window on a preset, optionally playing, for lectures.

use super::PresetArgs;
use crate::app::{Launch, Speed};
use anyhow::Result;
use clap::Args;
use pendulab_lab::input::BadInput;

/// Arguments of `pendulab app`.
#[derive(Args, Debug)]
pub struct AppArgs {
    /// A shipped preset's name or a TOML file (default: the last session, or the
    /// default preset).
    pub preset: Option<String>,
    /// Override a field by its dotted TOML path, e.g. `--set plant.m2=1.7`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// Start playing at once.
    #[arg(long)]
    pub play: bool,
    /// Speed: a multiple of real time in [0.1, 10], or `max`.
    #[arg(long, value_name = "X", allow_hyphen_values = true)]
    pub speed: Option<String>,
    /// Open in presentation mode: full screen, the machine large beside its key plots, large type
    /// (F5 or Esc leaves it).
    #[arg(long)]
    pub present: bool,
    /// Open this lesson (a shipped lesson's name, `pendulab lesson list`, or a lesson
    /// file) at `--step`, its settings loaded: the preset's place in a lecture.
    #[arg(long, value_name = "NAME")]
    pub lesson: Option<String>,
    /// The lesson's step to open, from 1 (default 1).
    #[arg(long, value_name = "N", requires = "lesson")]
    pub step: Option<usize>,
}

/// Parse `--speed`.
pub fn parse_speed(text: &str) -> Result<Speed> {
    if text.trim().eq_ignore_ascii_case("max") {
        return Ok(Speed::Max);
    }
    let v = pendulab_lab::input::parse_number("--speed", text, 0.1, 10.0).map_err(|_| {
        BadInput(format!(
            "--speed {}: a multiple of real time in [0.1, 10], or max",
            pendulab_lab::input::shown(text)
        ))
    })?;
    Ok(Speed::Times(v))
}

/// `pendulab app`: validate everything, then open the window.
pub fn run(args: AppArgs) -> Result<()> {
    let speed = args.speed.as_deref().map(parse_speed).transpose()?;
    let preset = match &args.preset {
        Some(name) => Some((
            PresetArgs {
                preset: name.clone(),
                sets: args.sets.clone(),
            }
            .load(&[])?,
            name.clone(),
        )),
        None if !args.sets.is_empty() => {
            let name = pendulab_core::preset::SHIPPED[0].name.to_string();
            Some((
                PresetArgs {
                    preset: name.clone(),
                    sets: args.sets.clone(),
                }
                .load(&[])?,
                name,
            ))
        }
        None => None,
    };
    let (lesson, lesson_file) = match &args.lesson {
        Some(name) => {
            let (l, file) = lesson_of(name)?;
            let step = args.step.unwrap_or(1);
            if !(1..=l.steps.len()).contains(&step) {
                return Err(BadInput(format!(
                    "--step {step}: the lesson {} has steps 1 to {}",
                    pendulab_lab::input::shown(name),
                    l.steps.len()
                ))
                .into());
            }
            let key = if file { l.source.clone() } else { name.clone() };
            (Some((key, step)), file.then_some(l))
        }
        None => (None, None),
    };
    crate::app::run_native(Launch {
        preset,
        play: args.play,
        speed,
        present: args.present,
        lesson,
        lesson_file: lesson_file.map(Box::new),
        ..Default::default()
    })
}

/// A lesson by shipped name or file, and whether it is a file.
fn lesson_of(name: &str) -> Result<(pendulab_lab::lesson::Lesson, bool)> {
    use pendulab_lab::lesson::{Lesson, SHIPPED};
    if let Some(l) = SHIPPED.iter().find(|l| l.name == name) {
        return Ok((
            Lesson::shipped(l).map_err(|e| BadInput(e.to_string()))?,
            false,
        ));
    }
    let path = std::path::Path::new(name);
    if path.is_file() {
        return Ok((
            Lesson::load(path).map_err(|e| BadInput(e.to_string()))?,
            true,
        ));
    }
    Err(BadInput(format!(
        "--lesson {}: no shipped lesson or lesson file of that name (pendulab lesson list names them)",
        pendulab_lab::input::shown(name)
    ))
    .into())
}
