//! `pendulab analyze`: the stability and robustness studies from the command line.
//! Every option is checked before anything is written; the three files are written
//! together when the study is done.

use super::args::{count, seed};
use super::PresetArgs;
use crate::study_plot::write_result;
use anyhow::Result;
use clap::{Args, Subcommand};
use pendulab_core::analysis::{self, Progress};
use pendulab_core::machine::MachineSpec;
use pendulab_core::preset::Preset;
use pendulab_lab::input::{escape, BadInput};
use pendulab_lab::studies::{Study, With};
use pendulab_lab::study::AnalysisResult;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

/// Arguments of `pendulab analyze`.
#[derive(Args, Debug)]
pub struct AnalyzeArgs {
    /// Which study.
    #[command(subcommand)]
    pub kind: AnalyzeKind,
}

/// Output options shared by every study.
#[derive(Args, Debug, Clone)]
pub struct OutArgs {
    /// Output folder (results.csv, plot.png, summary.json).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Compute only part I of N of the study's cases (round-robin in the study's case
    /// order) into a partial result set; `pendulab merge` combines the N parts.
    #[arg(long, value_name = "I/N", allow_hyphen_values = true)]
    pub shard: Option<String>,
}

/// Parse `--shard I/N` (1 <= I <= N <= 10000) into `(I - 1, N)`.
pub fn parse_shard(text: &str) -> Result<(usize, usize)> {
    let bad = |why: &str| BadInput(format!("--shard {}: {why}", escape(text)));
    let (i, n) = text
        .split_once('/')
        .ok_or_else(|| bad("give the part and the number of parts, e.g. 2/8"))?;
    let num = |v: &str| v.trim().parse::<usize>().ok();
    let (Some(i), Some(n)) = (num(i), num(n)) else {
        return Err(bad("give the part and the number of parts as whole numbers, e.g. 2/8").into());
    };
    if !(1..=10_000).contains(&n) || !(1..=n).contains(&i) {
        return Err(bad("the part must be 1 to N, and N 1 to 10000").into());
    }
    Ok((i - 1, n))
}

impl AnalyzeKind {
    /// The study's output options.
    pub fn out(&self) -> &OutArgs {
        match self {
            Self::Contraction { out, .. }
            | Self::ReturnMap { out, .. }
            | Self::Basin { out, .. }
            | Self::Robustness { out, .. }
            | Self::Disturbance { out, .. } => out,
        }
    }

    /// The study's name on the command line.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Contraction { .. } => "contraction",
            Self::ReturnMap { .. } => "return-map",
            Self::Basin { .. } => "basin",
            Self::Robustness { .. } => "robustness",
            Self::Disturbance { .. } => "disturbance",
        }
    }
}

/// The studies.
#[derive(Subcommand, Debug)]
pub enum AnalyzeKind {
    /// Proposition 1: Psi(r) = sup ||F_cl^k0(eta) - eta_f||^2_Q on Q-ellipses of radius r.
    Contraction {
        #[command(flatten)]
        preset: PresetArgs,
        #[command(flatten)]
        out: OutArgs,
        /// Decisions per evaluation of the section map.
        #[arg(long, default_value_t = analysis::ContractionOptions::default().k0, allow_negative_numbers = true, value_parser = count)]
        k0: usize,
        /// Radii on the grid.
        #[arg(long, default_value_t = analysis::ContractionOptions::default().radii, allow_negative_numbers = true, value_parser = count)]
        radii: usize,
        /// Angles sampled per radius.
        #[arg(long, default_value_t = analysis::ContractionOptions::default().angles, allow_negative_numbers = true, value_parser = count)]
        angles: usize,
        /// Largest radius r = ||eta - eta_f||^2_Q (default: the preset's own scale, the
        /// ellipse through the state it starts from, at most 0.05).
        #[arg(long, allow_hyphen_values = true)]
        r_max: Option<f64>,
    },
    /// The one-step return map of the preset's own run.
    ReturnMap {
        #[command(flatten)]
        preset: PresetArgs,
        #[command(flatten)]
        out: OutArgs,
    },
    /// Basin of attraction over the first unactuated angle and its rate.
    Basin {
        #[command(flatten)]
        preset: PresetArgs,
        #[command(flatten)]
        out: OutArgs,
        /// Cells along each axis.
        #[arg(long, default_value_t = analysis::BasinOptions::default().n_theta, allow_negative_numbers = true, value_parser = count)]
        n: usize,
        /// The angle spans +-theta_max (rad), at most plant.angle_limit.
        #[arg(long, default_value_t = analysis::BasinOptions::default().theta_max, allow_hyphen_values = true)]
        theta_max: f64,
        /// Its rate spans +-theta_dot_max (rad/s).
        #[arg(long, default_value_t = analysis::BasinOptions::default().theta_dot_max, allow_hyphen_values = true)]
        theta_dot_max: f64,
        /// Initial actuated coordinate (its unit).
        #[arg(long, default_value_t = analysis::BasinOptions::default().s0, allow_hyphen_values = true)]
        s0: f64,
        /// Decisions per run.
        #[arg(long, default_value_t = analysis::BasinOptions::default().decisions, allow_negative_numbers = true, value_parser = count)]
        decisions: usize,
        #[command(flatten)]
        with: StudyWith,
    },
    /// Plant parameters off the controller's model: a 2-D grid, or Monte-Carlo samples.
    ///
    /// A preset with [sensors] or [actuator] may vary those settings the same way, by
    /// percent of their value (`--x sensors.theta.noise --y sensors.delay`; delays and
    /// sample periods to whole plant steps), each case with its own sensor seed.
    Robustness {
        #[command(flatten)]
        preset: PresetArgs,
        #[command(flatten)]
        out: OutArgs,
        /// First parameter of the grid, or a sensing setting such as sensors.theta.noise
        /// (default: the machine's first robustness axis).
        #[arg(long)]
        x: Option<String>,
        /// Second parameter of the grid (default: its second).
        #[arg(long)]
        y: Option<String>,
        /// Errors span +-span percent.
        #[arg(long, default_value_t = analysis::RobustnessGridOptions::default().span_percent, allow_hyphen_values = true)]
        span: f64,
        /// Cells along each axis of the grid.
        #[arg(long, default_value_t = analysis::RobustnessGridOptions::default().n, allow_negative_numbers = true, value_parser = count)]
        n: usize,
        /// Monte-Carlo samples instead of a grid (with --params).
        #[arg(long, allow_negative_numbers = true, value_parser = count)]
        samples: Option<usize>,
        /// Parameters sampled in Monte-Carlo mode, comma-separated (with --samples;
        /// default: the robustness axes and the first other parameter).
        #[arg(long, value_delimiter = ',')]
        params: Option<Vec<String>>,
        /// Seed of the Monte-Carlo draws.
        #[arg(long, default_value_t = analysis::MONTE_CARLO_SEED, allow_negative_numbers = true, value_parser = seed)]
        seed: u64,
        #[command(flatten)]
        with: StudyWith,
    },
    /// The largest torque impulse recovered from, at each time in the decision cycle.
    Disturbance {
        #[command(flatten)]
        preset: PresetArgs,
        #[command(flatten)]
        out: OutArgs,
        /// Largest impulse tried (N m).
        #[arg(long, default_value_t = analysis::DisturbanceOptions::default().max_magnitude, allow_hyphen_values = true)]
        max_magnitude: f64,
        /// Magnitudes on the grid.
        #[arg(long, default_value_t = analysis::DisturbanceOptions::default().magnitudes, allow_negative_numbers = true, value_parser = count)]
        magnitudes: usize,
        /// Impulse times within one tau_c.
        #[arg(long, default_value_t = analysis::DisturbanceOptions::default().phases, allow_negative_numbers = true, value_parser = count)]
        phases: usize,
    },
}

/// A second controller for a grid study: both grids and their difference are written.
#[derive(Args, Debug, Clone, Default)]
pub struct StudyWith {
    /// Also study a variant of the preset's controller (overrides of `controller.*` or
    /// `model.*`, comma-separated, e.g. `--with controller.kind=lqr`) and write both
    /// grids and where one converges and the other does not.
    #[arg(long = "with", value_name = "KEY=VALUE[,KEY=VALUE]")]
    pub with: Option<String>,
}

impl StudyWith {
    /// The overrides given, as the study takes them.
    fn with(&self) -> With {
        self.with.clone()
    }
}

/// `pendulab analyze`.
pub fn run(args: AnalyzeArgs) -> Result<()> {
    let bar = indicatif::ProgressBar::new(0);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{spinner} {msg} [{bar:40}] {pos}/{len} runs ({eta})",
        )
        .expect("a valid template")
        .progress_chars("=> "),
    );
    let cancel = AtomicBool::new(false);
    let report = |done: usize, total: usize| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    };
    let shard = args
        .kind
        .out()
        .shard
        .as_deref()
        .map(parse_shard)
        .transpose()?;
    if let Some((i, n)) = shard {
        if matches!(args.kind, AnalyzeKind::ReturnMap { .. }) {
            return Err(BadInput(format!(
                "--shard {}/{n}: return-map is one run of the preset; it has no cases to split",
                i + 1
            ))
            .into());
        }
        return run_part(args.kind, i, n, &cancel, &report, &bar);
    }
    let progress = Progress {
        cancel: &cancel,
        report: &report,
        slices: None,
        shard: None,
    };
    let (result, machine, out) = compute(args.kind, &progress, &bar, None)?;
    bar.finish_and_clear();
    write_result(&result, machine, &out)?;
    eprintln!(
        "{}: wrote results.csv, plot.png and summary.json in {}",
        result.kind(),
        out.display()
    );
    Ok(())
}

/// The command line's words after `analyze`, without `--shard` and `--out` (what every
/// part of one study shares).
fn study_words() -> Vec<String> {
    let all: Vec<String> = std::env::args().collect();
    let from = all
        .iter()
        .position(|a| a == "analyze")
        .map_or(all.len(), |i| i + 1);
    let mut words = Vec::new();
    let mut skip = false;
    for a in &all[from..] {
        if skip {
            skip = false;
            continue;
        }
        if a == "--shard" || a == "--out" {
            skip = true;
            continue;
        }
        if a.starts_with("--shard=") || a.starts_with("--out=") {
            continue;
        }
        words.push(a.clone());
    }
    words
}

/// Compute part `i` of `n` of the study and write it as a partial result set:
/// `part.json` (the study, its settings, which part) and `cases.bin` (its cases' exact
/// results).
fn run_part(
    kind: AnalyzeKind,
    i: usize,
    n: usize,
    cancel: &AtomicBool,
    report: &(dyn Fn(usize, usize) + Sync),
    bar: &indicatif::ProgressBar,
) -> Result<()> {
    let sharding = analysis::Sharding::part(i, n);
    let progress = Progress {
        cancel,
        report,
        slices: None,
        shard: Some(&sharding),
    };
    let study = kind.name();
    let preset = match &kind {
        AnalyzeKind::Contraction { preset, .. }
        | AnalyzeKind::ReturnMap { preset, .. }
        | AnalyzeKind::Basin { preset, .. }
        | AnalyzeKind::Robustness { preset, .. }
        | AnalyzeKind::Disturbance { preset, .. } => preset.load(&[])?,
    };
    let (_, _, out) = compute(kind, &progress, bar, Some(&preset))?;
    bar.finish_and_clear();
    let part = pendulab_lab::shards::Part {
        study: study.to_string(),
        part: i + 1,
        parts: n,
        words: study_words(),
        preset: preset.to_toml(),
        batches: sharding.recorded(),
    };
    let cases = part.cases();
    part.write(&out)?;
    eprintln!(
        "{study}: part {}/{n} ({cases} cases) written to {}; pendulab merge combines the {n} parts",
        i + 1,
        out.display()
    );
    Ok(())
}

/// Refuse an output folder that could not take the files, without creating it.
fn check_out(out: &std::path::Path) -> Result<()> {
    pendulab_lab::output::atomic::check_result_dir(out)
}

/// The preset a study runs on: `given`, or the one its flags name.
fn prepare(
    preset: &PresetArgs,
    out: &OutArgs,
    bar: &indicatif::ProgressBar,
    name: &str,
    given: Option<&Preset>,
) -> Result<Preset> {
    let p = match given {
        Some(p) => p.clone(),
        None => preset.load(&[])?,
    };
    check_out(&out.out)?;
    bar.set_message(name.to_string());
    Ok(p)
}

impl AnalyzeKind {
    /// The study the flags ask for, its preset's flags and its output folder.
    pub fn study(self) -> Result<(Study, PresetArgs, OutArgs)> {
        Ok(match self {
            Self::Contraction {
                preset,
                out,
                k0,
                radii,
                angles,
                r_max,
            } => (
                Study::Contraction(analysis::ContractionOptions {
                    k0,
                    radii,
                    angles,
                    r_max,
                }),
                preset,
                out,
            ),
            Self::ReturnMap { preset, out } => (Study::ReturnMap, preset, out),
            Self::Basin {
                preset,
                out,
                n,
                theta_max,
                theta_dot_max,
                s0,
                decisions,
                with,
            } => (
                Study::Basin {
                    options: analysis::BasinOptions {
                        n_theta: n,
                        n_theta_dot: n,
                        theta_max,
                        theta_dot_max,
                        s0,
                        decisions,
                    },
                    with: with.with(),
                },
                preset,
                out,
            ),
            Self::Robustness {
                preset,
                out,
                x,
                y,
                span,
                n,
                samples,
                params,
                seed,
                with,
            } => (
                Study::robustness(x, y, span, n, samples, params, seed, with.with())?,
                preset,
                out,
            ),
            Self::Disturbance {
                preset,
                out,
                max_magnitude,
                magnitudes,
                phases,
            } => (
                Study::Disturbance(analysis::DisturbanceOptions {
                    max_magnitude,
                    magnitudes,
                    phases,
                    ..Default::default()
                }),
                preset,
                out,
            ),
        })
    }
}

/// Run the study `kind` asks for (its part, or its replay, as `progress` says), on
/// `given` instead of the preset it names if given.
pub fn compute(
    kind: AnalyzeKind,
    progress: &Progress<'_>,
    bar: &indicatif::ProgressBar,
    given: Option<&Preset>,
) -> Result<(AnalysisResult, &'static MachineSpec, PathBuf)> {
    let label = match &kind {
        AnalyzeKind::ReturnMap { .. } => "return map",
        k => k.name(),
    };
    let (study, preset, out) = kind.study()?;
    let p = prepare(&preset, &out, bar, label, given)?;
    let result = pendulab_lab::studies::compute(&study, &p, progress)?;
    Ok((result, p.machine, out.out))
}
