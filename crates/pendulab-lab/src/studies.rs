//! A study from typed options: what `pendulab analyze` parses from its flags and Python
//! from its keywords, computed on a preset the same way for both.

use crate::input::{escape, BadInput, Interrupted};
use crate::study::{AnalysisResult, ComparedGrids};
use anyhow::Result;
use pendulab_core::analysis::{self, AnalysisError, Progress};
use pendulab_core::preset::{split_list, variant_label, Preset};

/// A second controller beside a grid study's (`--with`): overrides of `controller.*`
/// or `model.*`, comma-separated.
pub type With = Option<String>;

/// How a robustness study samples the plant's parameters.
#[derive(Clone, Debug, PartialEq)]
pub enum Sampling {
    /// A grid over two parameters (default: the machine's robustness axes).
    Grid {
        /// First parameter.
        x: Option<String>,
        /// Second parameter.
        y: Option<String>,
        /// Cells along each axis.
        n: usize,
        /// A second controller beside it.
        with: With,
    },
    /// Monte-Carlo samples of several parameters.
    MonteCarlo {
        /// Parameters sampled (default: the robustness axes and the first other one).
        params: Option<Vec<String>>,
        /// How many samples.
        samples: usize,
        /// Seed of the draws.
        seed: u64,
    },
}

/// A study and its options.
#[derive(Clone, Debug, PartialEq)]
pub enum Study {
    /// Proposition 1's contraction test.
    Contraction(analysis::ContractionOptions),
    /// The one-step return map of the preset's own run.
    ReturnMap,
    /// The basin of attraction over the first unactuated angle and its rate.
    Basin {
        /// Its grid and runs.
        options: analysis::BasinOptions,
        /// A second controller beside it.
        with: With,
    },
    /// Plant parameters off the controller's model.
    Robustness {
        /// Errors span +-span percent.
        span: f64,
        /// A grid or Monte-Carlo samples.
        sampling: Sampling,
    },
    /// The largest impulse recovered from at each time of the decision cycle.
    Disturbance(analysis::DisturbanceOptions),
}

impl Study {
    /// The study's name as on the command line.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Contraction(_) => "contraction",
            Self::ReturnMap => "return-map",
            Self::Basin { .. } => "basin",
            Self::Robustness { .. } => "robustness",
            Self::Disturbance(_) => "disturbance",
        }
    }

    /// A robustness study from the command line's options, refusing those that do not
    /// go together (a grid's axes with Monte-Carlo samples, `--with` with samples).
    #[allow(clippy::too_many_arguments)]
    pub fn robustness(
        x: Option<String>,
        y: Option<String>,
        span: f64,
        n: usize,
        samples: Option<usize>,
        params: Option<Vec<String>>,
        seed: u64,
        with: With,
    ) -> Result<Self> {
        let sampling = match samples {
            Some(samples) => {
                if with.is_some() {
                    return Err(BadInput(
                        "--with compares grids: it cannot be used with --samples (Monte-Carlo mode)"
                            .into(),
                    )
                    .into());
                }
                if x.is_some() || y.is_some() {
                    return Err(BadInput(
                        "--x and --y name a grid's axes; Monte-Carlo mode (--samples) takes --params"
                            .into(),
                    )
                    .into());
                }
                Sampling::MonteCarlo {
                    params,
                    samples,
                    seed,
                }
            }
            None => {
                if params.is_some() {
                    return Err(BadInput(
                        "--params is for Monte-Carlo mode: give --samples N too (a grid takes --x and --y)"
                            .into(),
                    )
                    .into());
                }
                Sampling::Grid { x, y, n, with }
            }
        };
        Ok(Self::Robustness { span, sampling })
    }
}

/// Why a study gives no result.
#[derive(Debug)]
pub enum StudyError {
    /// The study's own refusal, a cancel, or (sliced) not done yet.
    Analysis(AnalysisError),
    /// A variant (`with`) that cannot be.
    Input(BadInput),
}

impl From<AnalysisError> for StudyError {
    fn from(e: AnalysisError) -> Self {
        Self::Analysis(e)
    }
}

impl From<StudyError> for anyhow::Error {
    fn from(e: StudyError) -> Self {
        match e {
            StudyError::Analysis(e) => refusal(e),
            StudyError::Input(e) => e.into(),
        }
    }
}

/// The variant `with` names of `base`, if one was asked for.
fn variant(
    with: &With,
    base: &Preset,
) -> std::result::Result<Option<(Vec<String>, Preset)>, StudyError> {
    let Some(spec) = with else {
        return Ok(None);
    };
    let overrides = split_list(spec);
    if overrides.is_empty() {
        return Err(StudyError::Input(BadInput(format!(
            "--with {}: give KEY=VALUE overrides, e.g. --with controller.kind=lqr",
            escape(spec)
        ))));
    }
    let p = base
        .variant(&overrides)
        .map_err(|e| StudyError::Input(BadInput(format!("--with {}: {e}", escape(spec)))))?;
    Ok(Some((overrides, p)))
}

/// A study's error as the user's (a bad option, a preset) or an interruption.
pub fn refusal(e: AnalysisError) -> anyhow::Error {
    match e {
        AnalysisError::Preset(p) => p.into(),
        AnalysisError::Invalid { .. } => BadInput(format!("analysis option {e}")).into(),
        AnalysisError::Cancelled | AnalysisError::Pending => Interrupted.into(),
    }
}

/// Run a grid study on the preset and, with a variant, on it too, and compare.
fn grid_pair(
    kind: &'static str,
    p: &Preset,
    variant: Option<(Vec<String>, Preset)>,
    study: impl Fn(&Preset) -> std::result::Result<analysis::GridResult, AnalysisError>,
    single: fn(analysis::GridResult) -> AnalysisResult,
) -> std::result::Result<AnalysisResult, StudyError> {
    let first = study(p)?;
    let Some((with, q)) = variant else {
        return Ok(single(first));
    };
    let second = study(&q)?;
    let labels = [p.controller.kind.name().to_string(), variant_label(&with)];
    let c = ComparedGrids::new(kind, labels, with, first, second)?;
    Ok(AnalysisResult::Compared(Box::new(c)))
}

/// Compute `study` on `p` (its part, or its replay, as `progress` says), with the
/// command line's and Python's errors.
pub fn compute(study: &Study, p: &Preset, progress: &Progress<'_>) -> Result<AnalysisResult> {
    Ok(study_of(study, p, progress)?)
}

/// Compute `study` on `p`; a sliced study that is not done yet says
/// `AnalysisError::Pending` (the app's driver goes on in the next slice).
pub fn study_of(
    study: &Study,
    p: &Preset,
    progress: &Progress<'_>,
) -> std::result::Result<AnalysisResult, StudyError> {
    Ok(match study {
        Study::Contraction(opts) => {
            AnalysisResult::Contraction(analysis::contraction(p, *opts, progress)?)
        }
        Study::ReturnMap => AnalysisResult::ReturnMap(analysis::return_map(p)?),
        Study::Basin { options, with } => {
            let v = variant(with, p)?;
            grid_pair(
                "basin",
                p,
                v,
                |q| analysis::basin(q, *options, progress),
                AnalysisResult::Basin,
            )?
        }
        Study::Robustness { span, sampling } => {
            let axes = p.machine.robustness_axes;
            match sampling {
                Sampling::MonteCarlo {
                    params,
                    samples,
                    seed,
                } => {
                    let params = params.clone().unwrap_or_else(|| {
                        let mut v: Vec<String> = axes.iter().map(|s| s.to_string()).collect();
                        if let Some(extra) =
                            p.machine.params.iter().find(|q| !axes.contains(&q.name))
                        {
                            v.push(extra.name.to_string());
                        }
                        v
                    });
                    let r = analysis::monte_carlo(p, &params, *span, *samples, *seed, progress)?;
                    AnalysisResult::MonteCarlo(params, r)
                }
                Sampling::Grid { x, y, n, with } => {
                    let v = variant(with, p)?;
                    let opts = analysis::RobustnessGridOptions {
                        x: x.clone().unwrap_or_else(|| axes[0].to_string()),
                        y: y.clone().unwrap_or_else(|| axes[1].to_string()),
                        span_percent: *span,
                        n: *n,
                    };
                    grid_pair(
                        "robustness",
                        p,
                        v,
                        |q| analysis::robustness_grid(q, &opts, progress),
                        AnalysisResult::Robustness,
                    )?
                }
            }
        }
        Study::Disturbance(opts) => {
            AnalysisResult::Disturbance(analysis::disturbance(p, *opts, progress)?)
        }
    })
}
