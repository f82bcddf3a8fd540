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
    /// Open in presentation mode: full screen, the scene and two plots, large type
    /// (F5 or Esc leaves it).
    #[arg(long)]
    pub present: bool,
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
    crate::app::run_native(Launch {
        preset,
        play: args.play,
        speed,
        present: args.present,
        ..Default::default()
    })
}
