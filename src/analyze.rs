//! `pendulab analyze`: the stability and robustness studies from the command line.

use crate::app::analysis::{plot_png, AnalysisResult};
use crate::cli::{load_preset, BadInput, PresetArgs};
use anyhow::Result;
use clap::{Args, Subcommand};
use pendulab_core::analysis::{self, AnalysisError, Progress};
use pendulab_core::preset::Preset;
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
        #[arg(long, default_value_t = 2)]
        k0: usize,
        /// Radii on the grid.
        #[arg(long, default_value_t = 64)]
        radii: usize,
        /// Angles sampled per radius.
        #[arg(long, default_value_t = 256)]
        angles: usize,
        /// Largest radius r = ||eta - eta_f||^2_Q.
        #[arg(long, default_value_t = 0.05, allow_hyphen_values = true)]
        r_max: f64,
    },
    /// The one-step return map of the preset's own run.
    ReturnMap {
        #[command(flatten)]
        preset: PresetArgs,
        #[command(flatten)]
        out: OutArgs,
    },
    /// Basin of attraction over initial (theta0, theta0').
    Basin {
        #[command(flatten)]
        preset: PresetArgs,
        #[command(flatten)]
        out: OutArgs,
        /// Cells along each axis.
        #[arg(long, default_value_t = 41)]
        n: usize,
        /// theta0 spans +-theta_max (rad).
        #[arg(long, default_value_t = 0.6, allow_hyphen_values = true)]
        theta_max: f64,
        /// theta0' spans +-theta_dot_max (rad/s).
        #[arg(long, default_value_t = 2.0, allow_hyphen_values = true)]
        theta_dot_max: f64,
        /// Initial slide position (m).
        #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
        s0: f64,
        /// Decisions per run.
        #[arg(long, default_value_t = 20)]
        decisions: usize,
    },
    /// Plant parameters off the controller's model: a 2-D grid, or Monte-Carlo samples.
    Robustness {
        #[command(flatten)]
        preset: PresetArgs,
        #[command(flatten)]
        out: OutArgs,
        /// First parameter of the grid.
        #[arg(long, default_value = "m2")]
        x: String,
        /// Second parameter of the grid.
        #[arg(long, default_value = "lc")]
        y: String,
        /// Errors span +-span percent.
        #[arg(long, default_value_t = 30.0, allow_hyphen_values = true)]
        span: f64,
        /// Cells along each axis of the grid.
        #[arg(long, default_value_t = 21)]
        n: usize,
        /// Monte-Carlo samples instead of a grid (with --params).
        #[arg(long)]
        samples: Option<usize>,
        /// Parameters sampled in Monte-Carlo mode, comma-separated.
        #[arg(long, value_delimiter = ',', default_value = "m1,m2,lc")]
        params: Vec<String>,
        /// Seed of the Monte-Carlo draws.
        #[arg(long, default_value_t = 1)]
        seed: u64,
    },
    /// The largest torque impulse recovered from, at each time in the decision cycle.
    Disturbance {
        #[command(flatten)]
        preset: PresetArgs,
        #[command(flatten)]
        out: OutArgs,
        /// Largest impulse tried (N m).
        #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
        max_magnitude: f64,
        /// Magnitudes on the grid.
        #[arg(long, default_value_t = 20)]
        magnitudes: usize,
        /// Impulse times within one tau_c.
        #[arg(long, default_value_t = 10)]
        phases: usize,
    },
}

fn bad(e: AnalysisError) -> anyhow::Error {
    match e {
        AnalysisError::Preset(p) => p.into(),
        AnalysisError::Invalid { .. } => BadInput(format!("analysis option {e}")).into(),
        AnalysisError::Cancelled => anyhow::anyhow!("cancelled"),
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
    let progress = Progress {
        cancel: &cancel,
        report: &report,
    };
    let (result, out) = compute(args.kind, &progress, &bar)?;
    bar.finish_and_clear();
    write_result(&result, &out)?;
    eprintln!(
        "{}: wrote results.csv, plot.png and summary.json in {}",
        result.kind(),
        out.display()
    );
    Ok(())
}

fn prepare(
    preset: &PresetArgs,
    out: &OutArgs,
    bar: &indicatif::ProgressBar,
    name: &str,
) -> Result<(Preset, PathBuf)> {
    let p = load_preset(preset, &[])?;
    crate::output::prepare_dir(&out.out)
        .map_err(|e| BadInput(format!("--out {}: {e:#}", out.out.display())))?;
    bar.set_message(name.to_string());
    Ok((p, out.out.clone()))
}

fn compute(
    kind: AnalyzeKind,
    progress: &Progress<'_>,
    bar: &indicatif::ProgressBar,
) -> Result<(AnalysisResult, PathBuf)> {
    Ok(match kind {
        AnalyzeKind::Contraction {
            preset,
            out,
            k0,
            radii,
            angles,
            r_max,
        } => {
            let (p, dir) = prepare(&preset, &out, bar, "contraction")?;
            let opts = analysis::ContractionOptions {
                k0,
                radii,
                angles,
                r_max,
            };
            (
                AnalysisResult::Contraction(
                    analysis::contraction(&p, opts, progress).map_err(bad)?,
                ),
                dir,
            )
        }
        AnalyzeKind::ReturnMap { preset, out } => {
            let (p, dir) = prepare(&preset, &out, bar, "return map")?;
            (
                AnalysisResult::ReturnMap(analysis::return_map(&p).map_err(bad)?),
                dir,
            )
        }
        AnalyzeKind::Basin {
            preset,
            out,
            n,
            theta_max,
            theta_dot_max,
            s0,
            decisions,
        } => {
            let (p, dir) = prepare(&preset, &out, bar, "basin")?;
            let opts = analysis::BasinOptions {
                n_theta: n,
                n_theta_dot: n,
                theta_max,
                theta_dot_max,
                s0,
                decisions,
            };
            (
                AnalysisResult::Basin(analysis::basin(&p, opts, progress).map_err(bad)?),
                dir,
            )
        }
        AnalyzeKind::Robustness {
            preset,
            out,
            x,
            y,
            span,
            n,
            samples,
            params,
            seed,
        } => {
            let (p, dir) = prepare(&preset, &out, bar, "robustness")?;
            match samples {
                Some(samples) => (
                    AnalysisResult::MonteCarlo(
                        params.clone(),
                        analysis::monte_carlo(&p, &params, span, samples, seed, progress)
                            .map_err(bad)?,
                    ),
                    dir,
                ),
                None => {
                    let opts = analysis::RobustnessGridOptions {
                        x,
                        y,
                        span_percent: span,
                        n,
                    };
                    (
                        AnalysisResult::Robustness(
                            analysis::robustness_grid(&p, &opts, progress).map_err(bad)?,
                        ),
                        dir,
                    )
                }
            }
        }
        AnalyzeKind::Disturbance {
            preset,
            out,
            max_magnitude,
            magnitudes,
            phases,
        } => {
            let (p, dir) = prepare(&preset, &out, bar, "disturbance")?;
            let opts = analysis::DisturbanceOptions {
                max_magnitude,
                magnitudes,
                phases,
                ..Default::default()
            };
            (
                AnalysisResult::Disturbance(
                    analysis::disturbance(&p, opts, progress).map_err(bad)?,
                ),
                dir,
            )
        }
    })
}

/// Write `results.csv`, `plot.png` and `summary.json` into `dir`, all or nothing.
pub fn write_result(result: &AnalysisResult, dir: &std::path::Path) -> Result<()> {
    let png = plot_png(result, 900, 640)?;
    let mut summary = serde_json::to_vec_pretty(&result.summary())?;
    summary.push(b'\n');
    crate::output::write_all_atomic(
        dir,
        &[
            ("results.csv", result.csv()),
            ("plot.png", png),
            ("summary.json", summary),
        ],
    )
}
