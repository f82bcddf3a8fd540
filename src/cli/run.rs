//! `pendulab run`: simulate a preset, streaming `trajectory.csv` and `section.csv` to
//! their temporary files while it goes, then `summary.json`, and commit the three
//! together.

use super::{PresetArgs, RunOutput};
use anyhow::Result;
use clap::Args;
use pendulab_core::simulation::Discard;
use pendulab_lab::input::{escape, BadInput};
use pendulab_lab::output::run_files::{estimate_bytes, free_space, human};
use pendulab_lab::output::{OutputOptions, ResultSet};
use pendulab_lab::run::simulate_files;
use std::time::{Duration, Instant};

/// Arguments of `pendulab run`.
#[derive(Args, Debug)]
pub struct RunArgs {
    #[command(flatten)]
    pub preset: PresetArgs,
    #[command(flatten)]
    pub output: RunOutput,
    /// Write every Nth plant step of the trajectory (the section is always whole).
    #[arg(long, value_name = "N", allow_hyphen_values = true)]
    pub every: Option<String>,
}

/// Parse `--every`.
fn parse_every(text: &str) -> Result<u64> {
    let bad = || {
        BadInput(format!(
            "--every {}: a whole number of plant steps, 1 to 1000000000",
            escape(text)
        ))
    };
    let n: u64 = text.trim().parse().map_err(|_| bad())?;
    if !(1..=1_000_000_000).contains(&n) {
        return Err(bad().into());
    }
    Ok(n)
}

/// A hidden progress bar over 1000 steps (shown once a run takes a moment).
pub fn progress_bar() -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::hidden();
    bar.set_length(1000);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{spinner} simulating [{bar:40}] {percent}% ({eta})",
        )
        .expect("a valid template")
        .progress_chars("=> "),
    );
    bar
}

/// `pendulab run`.
pub fn run(args: RunArgs) -> Result<()> {
    let every = args
        .every
        .as_deref()
        .map(parse_every)
        .transpose()?
        .unwrap_or(1);
    let extra = args.output.sets()?;
    let preset = args.preset.load(&extra)?;
    for w in preset.target_warnings() {
        eprintln!("warning: {}", escape(&w));
    }
    let m = preset.machine;
    let np = preset.output_params();
    let steps = (preset.simulation.duration / preset.simulation.dt).round() as u64;
    let decisions = (preset.simulation.duration / preset.controller.tau_c).ceil() as u64;
    let need = estimate_bytes(steps, decisions, m, np, every);
    if let Some(free) = free_space(&args.output.out) {
        if need > free {
            let suggest = (need / (free / 2).max(1)).max(2) * every;
            return Err(BadInput(format!(
                "--out {}: the run would write about {} but the folder has {} free; write fewer trajectory rows with --every N (e.g. --every {suggest})",
                pendulab_lab::input::shown_path(&args.output.out),
                human(need),
                human(free)
            ))
            .into());
        }
    }

    let opts = OutputOptions {
        no_timing: args.output.no_timing,
        every,
    };
    let mut set = ResultSet::new(&args.output.out)?;
    let bar = progress_bar();
    let start = Instant::now();
    let mut shown = false;
    let summary = simulate_files(&mut set, "", &preset, opts, &mut Discard, |fraction| {
        // Only runs that take more than a moment get a bar.
        if !shown && start.elapsed() > Duration::from_millis(300) {
            bar.set_draw_target(indicatif::ProgressDrawTarget::stderr());
            shown = true;
        }
        bar.set_position((fraction * 1000.0) as u64);
        true
    })?;
    bar.finish_and_clear();
    set.commit()?;
    eprintln!(
        "{}: {}{} after {:.3} s, {} decisions (median {:.1} us), converged: {}; wrote {}",
        escape(&preset.name),
        summary.status,
        summary
            .reason
            .map(|r| format!(" ({r})"))
            .unwrap_or_default(),
        summary.final_time,
        summary.decisions,
        if args.output.no_timing {
            0.0
        } else {
            summary.decision_us_median
        },
        summary.converged,
        args.output.out.display()
    );
    Ok(())
}
