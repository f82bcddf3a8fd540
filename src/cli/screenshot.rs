//! `pendulab screenshot`: simulate deterministically to a time and render the whole
//! window offscreen into a PNG.

use super::PresetArgs;
use crate::app::PendulabApp;
use anyhow::Result;
use clap::Args;
use pendulab_lab::input::{
    check_output_file, escape, extension, parse_number, parse_size, BadInput,
};
use std::path::PathBuf;

/// Latest time a screenshot can be taken at (s).
pub const MAX_TIME: f64 = 1e5;

/// Arguments of `pendulab screenshot`.
#[derive(Args, Debug)]
pub struct ScreenshotArgs {
    #[command(flatten)]
    pub preset: PresetArgs,
    #[command(flatten)]
    pub with: super::WithArg,
    /// Simulated time at which the window is rendered (s).
    #[arg(long, value_name = "SECONDS", allow_hyphen_values = true)]
    pub time: String,
    /// The PNG to write.
    #[arg(long, value_name = "FILE.png")]
    pub out: PathBuf,
    /// Window size in pixels, each side 200 to 4096.
    #[arg(
        long,
        default_value = "1280x800",
        value_name = "WIDTHxHEIGHT",
        allow_hyphen_values = true
    )]
    pub size: String,
    /// Render presentation mode (the projector's view: the machine large, its key plots
    /// and the caption beside it), for slides.
    #[arg(long)]
    pub present: bool,
}

/// `pendulab screenshot`.
pub fn run(args: ScreenshotArgs) -> Result<()> {
    let time = parse_number("--time", &args.time, 0.0, MAX_TIME)?;
    let size = parse_size("--size", &args.size)?;
    if extension(&args.out).as_deref() != Some("png") {
        return Err(BadInput(format!(
            "--out {}: the file must end in .png",
            pendulab_lab::input::shown_path(&args.out)
        ))
        .into());
    }
    check_output_file("--out", &args.out)?;
    let preset = args.preset.load(&[])?;
    let name = preset.name.clone();
    let mut app = PendulabApp::headless(preset, &args.preset.preset);
    args.with.apply(&mut app)?;
    app.advance(time);
    if args.present {
        app.present_at_next_frame();
    }
    let image = crate::render::render_app(app, size)?;
    pendulab_lab::output::write_atomic(&args.out, &crate::render::png(&image)?)?;
    eprintln!(
        "{}: wrote {} ({}x{}) at t = {time} s",
        escape(&name),
        args.out.display(),
        size.0,
        size.1
    );
    Ok(())
}
