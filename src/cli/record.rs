//! `pendulab record`: simulate deterministically and render one frame per `1/fps` of
//! simulated time with the headless renderer (the same pixels as `screenshot` at that
//! time), streamed to a GIF (encoded in Rust) or an MP4 (through `ffmpeg`).

use super::PresetArgs;
use crate::app::PendulabApp;
use crate::video::{Format, Frame, Recorder};
use anyhow::Result;
use clap::{Args, ValueEnum};
use pendulab_core::fmt::number;
use pendulab_lab::input::{check_output_file, escape, parse_number, parse_size, BadInput};
use std::path::PathBuf;

/// Most frames in one recording.
pub const MAX_FRAMES: u64 = 100_000;

/// What a recording shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum View {
    /// The whole window.
    Window,
    /// The machine alone (for slides).
    Scene,
}

/// Arguments of `pendulab record`.
#[derive(Args, Debug)]
pub struct RecordArgs {
    #[command(flatten)]
    pub preset: PresetArgs,
    #[command(flatten)]
    pub with: super::WithArg,
    /// The recording: FILE.gif (encoded in Rust) or FILE.mp4 (needs ffmpeg on PATH).
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// Simulated time of the first frame (s; default: the preset's start).
    #[arg(long, value_name = "T0", allow_hyphen_values = true)]
    pub from: Option<String>,
    /// Simulated time the recording ends at (s; default: the preset's end).
    #[arg(long, value_name = "T1", allow_hyphen_values = true)]
    pub to: Option<String>,
    /// Frames per second of simulated time, in (0, 120].
    #[arg(
        long,
        value_name = "N",
        default_value = "25",
        allow_hyphen_values = true
    )]
    pub fps: String,
    /// Frame size in pixels, each side 200 to 4096.
    #[arg(
        long,
        default_value = "960x600",
        value_name = "WIDTHxHEIGHT",
        allow_hyphen_values = true
    )]
    pub size: String,
    /// The whole window, or the machine alone.
    #[arg(long, value_enum, default_value = "window")]
    pub view: View,
}

/// The validated plan of a recording.
struct Plan {
    t0: f64,
    frames: u64,
    fps: f64,
    size: (u32, u32),
}

fn plan(args: &RecordArgs, start: f64, end: f64) -> Result<Plan> {
    let fps = parse_number("--fps", &args.fps, 0.0, 120.0)?;
    if fps <= 0.0 {
        return Err(BadInput(format!(
            "--fps {}: must be more than 0 (at most 120)",
            escape(&args.fps)
        ))
        .into());
    }
    let t0 = match &args.from {
        Some(t) => parse_number("--from", t, start, 1e5)?,
        None => start,
    };
    let t1 = match &args.to {
        Some(t) => parse_number("--to", t, 0.0, 1e5 + 1.0)?,
        None => end,
    };
    if t1 <= t0 {
        return Err(BadInput(format!(
            "--to {}: must be after --from {}",
            number(t1),
            number(t0)
        ))
        .into());
    }
    let frames = ((t1 - t0) * fps).round() as u64;
    if !(1..=MAX_FRAMES).contains(&frames) {
        return Err(BadInput(format!(
            "--from {} --to {} at --fps {}: {frames} frames, must be 1 to {MAX_FRAMES}",
            number(t0),
            number(t1),
            number(fps)
        ))
        .into());
    }
    Ok(Plan {
        t0,
        frames,
        fps,
        size: parse_size("--size", &args.size)?,
    })
}

/// `pendulab record`.
pub fn run(args: RecordArgs) -> Result<()> {
    let format = Format::of(&args.out)?;
    check_output_file("--out", &args.out)?;
    crate::video::check_tools(format)?;
    let preset = args.preset.load(&[])?;
    let start = preset.start_time;
    let plan = plan(&args, start, start + preset.simulation.duration)?;
    let name = preset.name.clone();
    let mut app = PendulabApp::headless(preset, &args.preset.preset);
    args.with.apply(&mut app)?;
    app.advance(plan.t0 - start);

    let bar = indicatif::ProgressBar::new(plan.frames);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{spinner} recording [{bar:40}] {pos}/{len} frames ({eta})",
        )
        .expect("a valid template")
        .progress_chars("=> "),
    );
    let mut rec = Recorder::create(&args.out, plan.size, plan.fps)?;
    let dt = 1.0 / plan.fps;
    match args.view {
        View::Window => {
            // The first frame is made exactly as `screenshot` makes its picture.
            let mut h = crate::render::app_harness(app, plan.size)?;
            h.run_steps(4);
            for k in 0..plan.frames {
                if k > 0 {
                    h.state_mut().advance(dt);
                    h.run_steps(2);
                }
                let img = h
                    .render()
                    .map_err(|e| anyhow::anyhow!("rendering failed: {e}"))?;
                rec.push(Frame::new(img))?;
                bar.inc(1);
            }
        }
        View::Scene => {
            crate::render::ensure_adapter()?;
            let mut h = egui_kittest::Harness::builder()
                .with_size(egui::vec2(plan.size.0 as f32, plan.size.1 as f32))
                .with_pixels_per_point(1.0)
                .wgpu()
                .build_ui_state(
                    |ui, app: &mut PendulabApp| {
                        egui::CentralPanel::default().show(ui, |ui| app.scene_only(ui));
                    },
                    app,
                );
            h.run_steps(4);
            for k in 0..plan.frames {
                if k > 0 {
                    h.state_mut().advance(dt);
                    h.run_steps(2);
                }
                let img = h
                    .render()
                    .map_err(|e| anyhow::anyhow!("rendering failed: {e}"))?;
                rec.push(Frame::new(img))?;
                bar.inc(1);
            }
        }
    }
    bar.finish_and_clear();
    let frames = rec.frames();
    rec.finish()?;
    eprintln!(
        "{}: wrote {} ({frames} frames, {}x{} at {} fps of simulated time, from t = {} s)",
        escape(&name),
        args.out.display(),
        plan.size.0,
        plan.size.1,
        plan.fps,
        plan.t0
    );
    Ok(())
}
