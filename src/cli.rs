//! The command line: `pendulab` (the app), `pendulab run`, `pendulab screenshot`,
//! `pendulab presets`.

use crate::output::{self, OutputOptions};
use anyhow::Result;
use clap::{Args, Parser, Subcommand};
use pendulab_core::preset::{ControllerKind, Preset, SHIPPED};
use pendulab_core::simulation::{Records, Summary};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

/// Exit status for bad input (as clap uses for bad arguments).
pub const EXIT_BAD_INPUT: u8 = 2;

/// pendulab: nonlinear predictive control of the ECP 505 inverted pendulum.
#[derive(Parser, Debug)]
#[command(name = "pendulab", version, about, long_about = None)]
pub struct Cli {
    /// With no command, the desktop app opens on the default preset.
    #[command(subcommand)]
    pub command: Option<Command>,
}

/// The commands.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Simulate a preset and write trajectory.csv, section.csv and summary.json.
    Run(RunArgs),
    /// Render the app's window after simulating to a time, into a PNG, without a display.
    Screenshot(ScreenshotArgs),
    /// Stability and robustness studies: contraction, return-map, basin, robustness, disturbance.
    Analyze(crate::analyze::AnalyzeArgs),
    /// List the shipped presets.
    Presets,
}

/// Which preset, with overrides.
#[derive(Args, Debug, Clone)]
pub struct PresetArgs {
    /// A shipped preset's name (see `pendulab presets`) or a TOML file.
    pub preset: String,
    /// Override a field by its dotted TOML path, e.g. `--set plant.m2=1.7`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
}

/// Arguments of `pendulab run`.
#[derive(Args, Debug)]
pub struct RunArgs {
    #[command(flatten)]
    pub preset: PresetArgs,
    /// Simulated duration in seconds (overrides simulation.duration).
    #[arg(long, value_name = "SECONDS", allow_hyphen_values = true)]
    pub duration: Option<String>,
    /// Output folder.
    #[arg(long, default_value = "out", value_name = "DIR")]
    pub out: PathBuf,
    /// Write decision times as 0 so repeated runs give byte-identical files.
    #[arg(long)]
    pub no_timing: bool,
}

/// Arguments of `pendulab screenshot`.
#[derive(Args, Debug)]
pub struct ScreenshotArgs {
    #[command(flatten)]
    pub preset: PresetArgs,
    /// Simulated time at which the window is rendered (s).
    #[arg(long, value_name = "SECONDS", allow_hyphen_values = true)]
    pub time: String,
    /// The PNG to write.
    #[arg(long, value_name = "FILE.png")]
    pub out: PathBuf,
    /// Window size in logical pixels.
    #[arg(long, default_value = "1280x800", value_name = "WIDTHxHEIGHT")]
    pub size: String,
}

/// An error that is the user's input: reported with exit status 2.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct BadInput(pub String);

/// Entry point of the binary.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        None => crate::app::run_native(),
        Some(Command::Run(args)) => run(args),
        Some(Command::Screenshot(args)) => crate::screenshot::run(args),
        Some(Command::Analyze(args)) => crate::analyze::run(args),
        Some(Command::Presets) => {
            for p in SHIPPED {
                let preset =
                    Preset::from_toml(p.text, p.name, &[]).expect("shipped presets are valid");
                println!("{:<22} {}", p.name, preset.name);
            }
            Ok(())
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            let bad = e.downcast_ref::<BadInput>().is_some()
                || e.downcast_ref::<pendulab_core::PresetError>().is_some();
            eprintln!("error: {e:#}");
            ExitCode::from(if bad { EXIT_BAD_INPUT } else { 1 })
        }
    }
}

/// Parse a positive finite number given on the command line.
pub fn parse_positive(flag: &str, text: &str) -> Result<f64> {
    let v: f64 = text
        .trim()
        .parse()
        .map_err(|_| BadInput(format!("{flag} = {text:?}: not a number")))?;
    if !v.is_finite() || v <= 0.0 {
        return Err(BadInput(format!("{flag} = {text}: must be a positive finite number")).into());
    }
    Ok(v)
}

/// Load the preset named by the arguments, with overrides, validated.
pub fn load_preset(args: &PresetArgs, extra: &[String]) -> Result<Preset> {
    let mut sets = args.sets.clone();
    sets.extend_from_slice(extra);
    Ok(Preset::load(&args.preset, &sets)?)
}

/// `pendulab run`.
pub fn run(args: RunArgs) -> Result<()> {
    let mut extra = Vec::new();
    if let Some(d) = &args.duration {
        let d = parse_positive("--duration", d)?;
        extra.push(format!("simulation.duration={d:?}"));
    }
    let preset = load_preset(&args.preset, &extra)?;
    output::prepare_dir(&args.out)
        .map_err(|e| BadInput(format!("--out {}: {e:#}", args.out.display())))?;

    let mut sim = preset.build();
    let steps = (preset.simulation.duration / preset.simulation.dt).round() as usize;
    let decisions = (preset.simulation.duration / preset.controller.tau_c).ceil() as usize;
    let mut records = Records::with_capacity(steps + 1, decisions + 1);

    let bar = indicatif::ProgressBar::hidden();
    bar.set_length(1000);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{spinner} simulating [{bar:40}] {percent}% ({eta})",
        )
        .expect("a valid template")
        .progress_chars("=> "),
    );
    let start = Instant::now();
    let mut shown = false;
    sim.run_to_end(&mut records, |fraction| {
        // Only runs that take more than a moment get a bar.
        if !shown && start.elapsed() > Duration::from_millis(300) {
            bar.set_draw_target(indicatif::ProgressDrawTarget::stderr());
            shown = true;
        }
        bar.set_position((fraction * 1000.0) as u64);
    });
    bar.finish_and_clear();

    let opts = OutputOptions {
        no_timing: args.no_timing,
    };
    let n_params = match preset.controller.kind {
        ControllerKind::Nmpc => preset.controller.n_params,
        ControllerKind::None => 0,
    };
    let summary = Summary::new(&sim, &records, preset.simulation.tolerance);
    output::write_all_atomic(
        &args.out,
        &[
            ("trajectory.csv", output::trajectory_csv(&records)),
            ("section.csv", output::section_csv(&records, n_params, opts)),
            (
                "summary.json",
                output::summary_json(&summary, &preset.name, opts),
            ),
        ],
    )?;
    eprintln!(
        "{}: {} after {:.3} s, {} decisions (median {:.1} us), converged: {}; wrote {}",
        preset.name,
        summary.status,
        summary.final_time,
        summary.decisions,
        summary.decision_us_median,
        summary.converged,
        args.out.display()
    );
    Ok(())
}
