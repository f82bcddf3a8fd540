//! Robustness to parameter uncertainty: the plant off the controller's frozen model,
//! over the machine's own physical parameters.

use super::{
    axis, check_count, check_range, ensure_closed_loop, invalid, run_case, run_cases,
    AnalysisError, CaseResult, GridCell, GridResult, Progress, Split,
};
use crate::preset::Preset;
use crate::rng::Rng;

/// The parameters a robustness study of this preset's machine can vary.
pub fn parameters(preset: &Preset) -> Vec<&'static str> {
    preset.machine.params.iter().map(|p| p.name).collect()
}

/// The sensing settings a robustness study of this preset can vary too (by percent of
/// their value, like the parameters): those of its `[sensors]` and `[actuator]`.
pub fn sensing_parameters(preset: &Preset) -> Vec<String> {
    preset.sensing.study_keys(&preset.machine.state_names())
}

fn check_param(preset: &Preset, option: &str, name: &str) -> Result<(), AnalysisError> {
    if preset.machine.param_index(name).is_some()
        || sensing_parameters(preset).iter().any(|k| k == name)
    {
        return Ok(());
    }
    let sensing = sensing_parameters(preset);
    let also = if sensing.is_empty() {
        String::new()
    } else {
        format!(", and of its sensing {}", crate::fmt::list(&sensing))
    };
    Err(invalid(
        option,
        name,
        &format!(
            "not a parameter of machine `{}`; it has {}{also}",
            preset.machine.id,
            parameters(preset).join(", ")
        ),
    ))
}

/// Each case of a study with sensors its own noise: `sensors.seed` moved on by the case's
/// index (the same case, the same draws).
pub fn case_seed(preset: &mut Preset, case: usize) {
    if let Some(s) = &mut preset.sensing.sensors {
        s.seed = s.seed.wrapping_add(case as u64);
    }
}

/// The preset with the plant's `params` off by `errors_percent`, the controller keeping
/// its model (the preset's own, with every field frozen at its nominal value). Unknown
/// names are ignored (the studies check them first).
///
/// A sensing setting (`sensors.theta.noise`, `sensors.delay`) is scaled the same way;
/// delays and sample periods to whole plant steps (a sample period to one at least).
pub fn perturbed(preset: &Preset, params: &[&str], errors_percent: &[f64]) -> Preset {
    let mut p = preset.clone();
    p.model = preset.model_params().into_iter().map(Some).collect();
    let names = preset.machine.state_names();
    let dt = preset.simulation.dt;
    for (name, e) in params.iter().zip(errors_percent) {
        if let Some(i) = preset.machine.param_index(name) {
            p.plant[i] *= 1.0 + e / 100.0;
        } else if let Some(v) = p.sensing.value_mut(name, &names, dt) {
            *v *= 1.0 + e / 100.0;
            if crate::sensing::in_whole_steps(name) {
                let least = if *name == "sensors.rate" { 1.0 } else { 0.0 };
                *v = (*v / dt).round().max(least) * dt;
            }
        }
    }
    p
}

/// Options of a robustness grid over two parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct RobustnessGridOptions {
    /// First parameter (x axis).
    pub x: String,
    /// Second parameter (y axis).
    pub y: String,
    /// Errors span `[-span, span]` percent on both axes.
    pub span_percent: f64,
    /// Cells along each axis (odd keeps 0 % on the grid).
    pub n: usize,
}

impl Default for RobustnessGridOptions {
    /// The machine's robustness axes (empty names), +-30 %, 21 cells a side.
    fn default() -> Self {
        Self {
            x: String::new(),
            y: String::new(),
            span_percent: 30.0,
            n: 21,
        }
    }
}

/// The seed of Monte-Carlo draws when none is given.
pub const MONTE_CARLO_SEED: u64 = 1;

fn check_span(span: f64) -> Result<(), AnalysisError> {
    check_range("span", span, 99.0, " %: parameters keep their sign")
}

/// The plant's parameters varied over a 2-D grid of percent errors.
pub fn robustness_grid(
    preset: &Preset,
    opts: &RobustnessGridOptions,
    progress: &Progress<'_>,
) -> Result<GridResult, AnalysisError> {
    ensure_closed_loop(preset)?;
    check_param(preset, "x", &opts.x)?;
    check_param(preset, "y", &opts.y)?;
    if opts.x == opts.y {
        return Err(invalid(
            "y",
            &opts.y,
            "must differ from x: a grid needs two parameters",
        ));
    }
    check_count("n", opts.n, 1, 1000)?;
    check_span(opts.span_percent)?;
    let n = opts.n;
    let cells = run_cases(n * n, progress, Split::Cases, |c| {
        let (i, j) = (c % n, c / n);
        let (x, y) = (axis(n, opts.span_percent, i), axis(n, opts.span_percent, j));
        let mut p = perturbed(preset, &[&opts.x, &opts.y], &[x, y]);
        case_seed(&mut p, c);
        GridCell {
            i,
            j,
            x,
            y,
            result: run_case(&p, p.simulation.duration),
        }
    })?;
    Ok(GridResult {
        x_name: format!("{} error (%)", opts.x),
        y_name: format!("{} error (%)", opts.y),
        nx: n,
        ny: n,
        cells,
    })
}

/// One Monte-Carlo sample.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Sample {
    /// Percent errors, one per parameter.
    pub errors: Vec<f64>,
    /// The run's figures.
    pub result: CaseResult,
}

/// The plant's `params` drawn uniformly within `+-span` percent, `samples` times.
pub fn monte_carlo(
    preset: &Preset,
    params: &[String],
    span_percent: f64,
    samples: usize,
    seed: u64,
    progress: &Progress<'_>,
) -> Result<Vec<Sample>, AnalysisError> {
    ensure_closed_loop(preset)?;
    if params.is_empty() {
        return Err(invalid("params", "(none)", "name at least one parameter"));
    }
    for (k, p) in params.iter().enumerate() {
        check_param(preset, "params", p)?;
        if params[..k].contains(p) {
            return Err(invalid(
                "params",
                params.join(","),
                &format!("`{p}` is named twice"),
            ));
        }
    }
    check_count("samples", samples, 1, 1_000_000)?;
    check_span(span_percent)?;
    let mut rng = Rng::new(seed);
    let draws: Vec<Vec<f64>> = (0..samples)
        .map(|_| {
            params
                .iter()
                .map(|_| span_percent * (2.0 * rng.uniform() - 1.0))
                .collect()
        })
        .collect();
    let names: Vec<&str> = params.iter().map(String::as_str).collect();
    run_cases(samples, progress, Split::Cases, |c| {
        let mut p = perturbed(preset, &names, &draws[c]);
        case_seed(&mut p, c);
        Sample {
            errors: draws[c].clone(),
            result: run_case(&p, p.simulation.duration),
        }
    })
}
