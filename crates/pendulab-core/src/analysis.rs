//! Stability and robustness studies on the real closed loop (plant and tracking
//! included): the contraction test of Proposition 1, the one-step return map, basins of
//! attraction, parameter-uncertainty maps and disturbance margins.
//!
//! Every study is a set of independent closed-loop runs spread over all cores with
//! rayon. Results are collected in case order, so they do not depend on the number of
//! threads; noise and Monte-Carlo samples are drawn from seeds before the parallel part.
//! Studies can be cancelled between runs through [`Progress::cancel`].

use crate::model::{Ecp505, State};
use crate::preset::{ControllerKind, Preset, PresetError};
use crate::rng::Rng;
use crate::simulation::{Records, RunStatus};
use crate::Simulation;
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use thiserror::Error;

/// Why a study did not produce a result.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum AnalysisError {
    /// The user cancelled it.
    #[error("cancelled")]
    Cancelled,
    /// An option breaks a rule.
    #[error("`{option}` = {value}: {rule}")]
    Invalid {
        /// The option.
        option: String,
        /// Its value.
        value: String,
        /// The rule.
        rule: String,
    },
    /// The preset is not valid.
    #[error(transparent)]
    Preset(#[from] PresetError),
}

fn invalid(option: &str, value: impl ToString, rule: &str) -> AnalysisError {
    AnalysisError::Invalid {
        option: option.into(),
        value: value.to_string(),
        rule: rule.into(),
    }
}

/// Progress reporting and cancellation for a study.
pub struct Progress<'a> {
    /// Set to stop the study between runs.
    pub cancel: &'a AtomicBool,
    /// Called with `(runs done, runs in all)` from any thread.
    pub report: &'a (dyn Fn(usize, usize) + Sync),
}

/// Run `n` independent cases in parallel, in case order.
fn run_cases<T: Send>(
    n: usize,
    progress: &Progress<'_>,
    f: impl Fn(usize) -> T + Sync,
) -> Result<Vec<T>, AnalysisError> {
    let done = AtomicUsize::new(0);
    let out: Vec<Option<T>> = (0..n)
        .into_par_iter()
        .map(|i| {
            if progress.cancel.load(Ordering::Relaxed) {
                return None;
            }
            let r = f(i);
            let d = done.fetch_add(1, Ordering::Relaxed) + 1;
            (progress.report)(d, n);
            Some(r)
        })
        .collect();
    if progress.cancel.load(Ordering::Relaxed) {
        return Err(AnalysisError::Cancelled);
    }
    Ok(out.into_iter().map(|o| o.expect("not cancelled")).collect())
}

/// How a closed-loop case ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// The section settled on its targets.
    Converged,
    /// It ran to the end without settling.
    NotConverged,
    /// `|theta|` passed the angle limit.
    Fell,
    /// The slide reached its travel limit.
    HitLimit,
    /// The state stopped being finite.
    Diverged,
}

impl Outcome {
    /// Name as written to CSV.
    pub fn name(&self) -> &'static str {
        match self {
            Outcome::Converged => "converged",
            Outcome::NotConverged => "not_converged",
            Outcome::Fell => "fell",
            Outcome::HitLimit => "hit_limit",
            Outcome::Diverged => "diverged",
        }
    }
}

/// The figures of one closed-loop case.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CaseResult {
    /// How it ended.
    pub outcome: Outcome,
    /// First `t_k` from which every section error stays below the tolerance.
    pub settling_time: Option<f64>,
    /// Geometric mean of `e_{k+1} / e_k` along the section while `e_k > 1e-10`.
    pub contraction_rate: Option<f64>,
    /// Largest `|s|` (m).
    pub max_abs_s: f64,
    /// Largest `|F|` (N).
    pub max_abs_force: f64,
    /// Last section error `||eta - eta_f||_Q`.
    pub final_error: f64,
}

/// Run one closed loop of `preset` (not re-validated: analyses place states anywhere)
/// for `duration` and classify it.
pub fn run_case(preset: &Preset, duration: f64) -> CaseResult {
    let (sim, rec) = simulate(preset, duration);
    classify(preset, &sim, &rec)
}

/// Run `preset` for `duration`, recording the section only.
fn simulate(preset: &Preset, duration: f64) -> (Simulation<Ecp505>, Records) {
    let mut sim = preset.build();
    sim.set_duration(duration);
    let mut rec = Records {
        skip_trajectory: true,
        ..Records::default()
    };
    sim.run_to_end(&mut rec, |_| {});
    (sim, rec)
}

fn classify(preset: &Preset, sim: &Simulation<Ecp505>, rec: &Records) -> CaseResult {
    let tol = preset.simulation.tolerance;
    let errors: Vec<f64> = rec.section.iter().map(|p| p.eta_error_q).collect();
    let m = preset.controller.targets.len().max(1);
    let outcome = match sim.status() {
        RunStatus::Fell { .. } => Outcome::Fell,
        RunStatus::SlideLimit { .. } => Outcome::HitLimit,
        RunStatus::Diverged { .. } => Outcome::Diverged,
        _ if errors.len() > m && errors[errors.len() - m..].iter().all(|e| *e < tol) => {
            Outcome::Converged
        }
        _ => Outcome::NotConverged,
    };
    let settling_time = (outcome == Outcome::Converged).then(|| {
        let last_bad = errors.iter().rposition(|e| *e >= tol);
        let k = last_bad.map_or(0, |k| k + 1);
        rec.section[k].t
    });
    let useful = errors.iter().take_while(|e| **e > 1e-10).count();
    let contraction_rate = (useful >= 2 && errors[0] > 0.0)
        .then(|| (errors[useful - 1] / errors[0]).powf(1.0 / (useful - 1) as f64));
    let peaks = sim.peaks();
    CaseResult {
        outcome,
        settling_time,
        contraction_rate,
        max_abs_s: peaks.s,
        max_abs_force: peaks.force,
        final_error: errors.last().copied().unwrap_or(f64::NAN),
    }
}

fn ensure_nmpc(preset: &Preset) -> Result<(), AnalysisError> {
    preset.validate()?;
    if preset.controller.kind != ControllerKind::Nmpc {
        return Err(invalid(
            "controller.kind",
            "none",
            "the analyses study the NMPC's closed loop",
        ));
    }
    Ok(())
}

fn check_count(option: &str, n: usize, lo: usize, hi: usize) -> Result<(), AnalysisError> {
    if (lo..=hi).contains(&n) {
        Ok(())
    } else {
        Err(invalid(
            option,
            n,
            &format!("must be between {lo} and {hi}"),
        ))
    }
}

fn check_positive(option: &str, v: f64) -> Result<(), AnalysisError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(invalid(option, v, "must be a positive finite number"))
    }
}

// ---------------------------------------------------------------------------------------
// Contraction test (Proposition 1)

/// Options of the contraction test.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContractionOptions {
    /// Decisions per evaluation of the section map `F_cl^k0`.
    pub k0: usize,
    /// Radii on the grid (squared Q-norms `r`, evenly spaced up to `r_max`).
    pub radii: usize,
    /// Largest radius `r = ||eta - eta_f||^2_Q`.
    pub r_max: f64,
    /// Angles sampled on each Q-ellipse before refining the maximum.
    pub angles: usize,
}

impl Default for ContractionOptions {
    fn default() -> Self {
        Self {
            k0: 1,
            radii: 64,
            r_max: 0.05,
            angles: 256,
        }
    }
}

/// One radius of the contraction test.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContractionRow {
    /// `r = ||eta - eta_f||^2_Q`.
    pub r: f64,
    /// `Psi(r) = sup ||F_cl^k0(eta) - eta_f||^2_Q` over the ellipse (`None`: a run failed).
    pub psi: Option<f64>,
    /// Angle on the ellipse where the sup was found (rad).
    pub worst_angle: f64,
}

impl ContractionRow {
    /// `Psi(r) / r` (`None` if a run failed).
    pub fn ratio(&self) -> Option<f64> {
        self.psi.map(|p| p / self.r)
    }
}

/// The contraction test's result: a sampled estimate, not a proof.
#[derive(Clone, Debug, PartialEq)]
pub struct ContractionResult {
    /// `k0`.
    pub k0: usize,
    /// Every radius.
    pub rows: Vec<ContractionRow>,
    /// `max Psi(r)/r` over `(0, rho]`, or the smallest radius's ratio when no `rho` exists.
    pub mu: Option<f64>,
    /// Largest grid radius with `Psi(r) <= mu r < r` on `(0, rho]`.
    pub rho: Option<f64>,
}

/// `F_cl^k0(eta)`: `k0` decisions of the real closed loop from `(xi_f, eta)`; `None` if
/// the run fails.
pub fn section_map(preset: &Preset, eta: [f64; 2], k0: usize) -> Option<[f64; 2]> {
    let m = preset.controller.targets.len();
    let start = preset.controller.targets[m - 1];
    let mut p = preset.clone();
    p.initial.s = start.xi_f[0];
    p.initial.s_dot = start.xi_f[1];
    p.initial.theta = eta[0];
    p.initial.theta_dot = eta[1];
    p.disturbances.clear();
    let (sim, _) = simulate(&p, k0 as f64 * p.controller.tau_c);
    (sim.status() == RunStatus::Completed).then(|| {
        let x: State = sim.state();
        [x[2], x[3]]
    })
}

/// Evaluate `||F_cl^k0(eta_f + sqrt(r) u(a)) - eta_f||^2_Q` on the Q-ellipse of radius `r`.
fn psi_at(preset: &Preset, k0: usize, r: f64, angle: f64) -> Option<f64> {
    let q = preset.controller.q;
    let m = preset.controller.targets.len();
    let start = preset.controller.targets[m - 1].eta_f;
    let end = preset.controller.targets[(k0 + m - 1) % m].eta_f;
    let eta = [
        start[0] + (r / q[0]).sqrt() * angle.cos(),
        start[1] + (r / q[1]).sqrt() * angle.sin(),
    ];
    section_map(preset, eta, k0).map(|e| {
        let d = [e[0] - end[0], e[1] - end[1]];
        q[0] * d[0] * d[0] + q[1] * d[1] * d[1]
    })
}

/// The contraction test of Proposition 1 on a grid of radii.
pub fn contraction(
    preset: &Preset,
    opts: ContractionOptions,
    progress: &Progress<'_>,
) -> Result<ContractionResult, AnalysisError> {
    ensure_nmpc(preset)?;
    check_count("k0", opts.k0, 1, 100)?;
    check_count("radii", opts.radii, 1, 10_000)?;
    check_count("angles", opts.angles, 4, 100_000)?;
    check_positive("r_max", opts.r_max)?;
    let (nr, na) = (opts.radii, opts.angles);
    let radius = |j: usize| opts.r_max * (j + 1) as f64 / nr as f64;
    let angle = |i: usize| i as f64 * std::f64::consts::TAU / na as f64;
    let samples = run_cases(nr * na, progress, |c| {
        psi_at(preset, opts.k0, radius(c / na), angle(c % na))
    })?;
    // Refine each radius's maximum by golden-section search around the best sample.
    let rows = run_cases(nr, progress, |j| {
        let row = &samples[j * na..(j + 1) * na];
        if row.iter().any(Option::is_none) {
            let worst = row.iter().position(Option::is_none).unwrap_or(0);
            return ContractionRow {
                r: radius(j),
                psi: None,
                worst_angle: angle(worst),
            };
        }
        let (best_i, best) = row
            .iter()
            .map(|v| v.expect("checked"))
            .enumerate()
            .fold((0, f64::MIN), |a, (i, v)| if v > a.1 { (i, v) } else { a });
        let step = std::f64::consts::TAU / na as f64;
        let (mut lo, mut hi) = (angle(best_i) - step, angle(best_i) + step);
        let g = 0.5 * (5f64.sqrt() - 1.0);
        let f = |a: f64| psi_at(preset, opts.k0, radius(j), a);
        let (mut a1, mut a2) = (hi - g * (hi - lo), lo + g * (hi - lo));
        let (mut f1, mut f2) = (f(a1), f(a2));
        let mut best = (best, angle(best_i));
        for _ in 0..12 {
            let (Some(v1), Some(v2)) = (f1, f2) else {
                return ContractionRow {
                    r: radius(j),
                    psi: None,
                    worst_angle: a1,
                };
            };
            if v1 > best.0 {
                best = (v1, a1);
            }
            if v2 > best.0 {
                best = (v2, a2);
            }
            if v1 > v2 {
                hi = a2;
                a2 = a1;
                f2 = f1;
                a1 = hi - g * (hi - lo);
                f1 = f(a1);
            } else {
                lo = a1;
                a1 = a2;
                f1 = f2;
                a2 = lo + g * (hi - lo);
                f2 = f(a2);
            }
        }
        ContractionRow {
            r: radius(j),
            psi: Some(best.0),
            worst_angle: best.1.rem_euclid(std::f64::consts::TAU),
        }
    })?;
    let prefix = rows
        .iter()
        .take_while(|row| row.ratio().is_some_and(|x| x < 1.0))
        .count();
    let (mu, rho) = if prefix == 0 {
        (rows[0].ratio(), None)
    } else {
        let mu = rows[..prefix]
            .iter()
            .filter_map(ContractionRow::ratio)
            .fold(0.0, f64::max);
        (Some(mu), Some(rows[prefix - 1].r))
    };
    Ok(ContractionResult {
        k0: opts.k0,
        rows,
        mu,
        rho,
    })
}

/// One step of the return map of a single trajectory.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReturnPoint {
    /// `k`.
    pub k: u64,
    /// `||eta(t_k) - eta_f||_Q`.
    pub now: f64,
    /// `||eta(t_{k+1}) - eta_f||_Q`.
    pub next: f64,
}

/// The one-step return map of the preset's own run.
pub fn return_map(preset: &Preset) -> Result<Vec<ReturnPoint>, AnalysisError> {
    ensure_nmpc(preset)?;
    let (_, rec) = simulate(preset, preset.simulation.duration);
    Ok(rec
        .section
        .windows(2)
        .map(|w| ReturnPoint {
            k: w[0].k,
            now: w[0].eta_error_q,
            next: w[1].eta_error_q,
        })
        .collect())
}

// ---------------------------------------------------------------------------------------
// Basin of attraction

/// Options of the basin study.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BasinOptions {
    /// Cells along `theta0` (odd keeps 0 on the grid).
    pub n_theta: usize,
    /// Cells along `theta0'`.
    pub n_theta_dot: usize,
    /// `theta0` spans `[-theta_max, theta_max]` (rad).
    pub theta_max: f64,
    /// `theta0'` spans `[-theta_dot_max, theta_dot_max]` (rad/s).
    pub theta_dot_max: f64,
    /// Initial slide position (m).
    pub s0: f64,
    /// Decisions each run lasts.
    pub decisions: usize,
}

impl Default for BasinOptions {
    fn default() -> Self {
        Self {
            n_theta: 41,
            n_theta_dot: 41,
            theta_max: 0.6,
            theta_dot_max: 2.0,
            s0: 0.0,
            decisions: 20,
        }
    }
}

/// One cell of a grid study.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GridCell {
    /// Column (first axis) index.
    pub i: usize,
    /// Row (second axis) index.
    pub j: usize,
    /// First axis value.
    pub x: f64,
    /// Second axis value.
    pub y: f64,
    /// The run's figures.
    pub result: CaseResult,
}

/// A grid study's result, cells ordered with `i` fastest.
#[derive(Clone, Debug, PartialEq)]
pub struct GridResult {
    /// Name of the first axis.
    pub x_name: String,
    /// Name of the second axis.
    pub y_name: String,
    /// Cells along x.
    pub nx: usize,
    /// Cells along y.
    pub ny: usize,
    /// Every cell.
    pub cells: Vec<GridCell>,
}

impl GridResult {
    /// Fraction of cells that converged.
    pub fn converged_fraction(&self) -> f64 {
        let n = self
            .cells
            .iter()
            .filter(|c| c.result.outcome == Outcome::Converged)
            .count();
        n as f64 / self.cells.len().max(1) as f64
    }

    /// The cell at `(i, j)`.
    pub fn cell(&self, i: usize, j: usize) -> &GridCell {
        &self.cells[j * self.nx + i]
    }
}

fn axis(n: usize, half: f64, k: usize) -> f64 {
    if n == 1 {
        0.0
    } else {
        -half + 2.0 * half * k as f64 / (n - 1) as f64
    }
}

/// The preset of the basin cell `(theta0, theta0')`.
pub fn basin_case(preset: &Preset, opts: &BasinOptions, theta0: f64, theta_dot0: f64) -> Preset {
    let mut p = preset.clone();
    p.initial.s = opts.s0;
    p.initial.s_dot = 0.0;
    p.initial.theta = theta0;
    p.initial.theta_dot = theta_dot0;
    p.simulation.duration = opts.decisions as f64 * p.controller.tau_c;
    p
}

/// The basin of attraction over a grid of initial `(theta0, theta0')`.
pub fn basin(
    preset: &Preset,
    opts: BasinOptions,
    progress: &Progress<'_>,
) -> Result<GridResult, AnalysisError> {
    ensure_nmpc(preset)?;
    check_count("n_theta", opts.n_theta, 1, 1000)?;
    check_count("n_theta_dot", opts.n_theta_dot, 1, 1000)?;
    check_count("decisions", opts.decisions, 1, 100_000)?;
    check_positive("theta_max", opts.theta_max)?;
    check_positive("theta_dot_max", opts.theta_dot_max)?;
    if !(opts.s0.is_finite() && opts.s0.abs() < preset.plant.slide_limit) {
        return Err(invalid("s0", opts.s0, "must lie inside the slide travel"));
    }
    let (nx, ny) = (opts.n_theta, opts.n_theta_dot);
    let cells = run_cases(nx * ny, progress, |c| {
        let (i, j) = (c % nx, c / nx);
        let (x, y) = (axis(nx, opts.theta_max, i), axis(ny, opts.theta_dot_max, j));
        let p = basin_case(preset, &opts, x, y);
        GridCell {
            i,
            j,
            x,
            y,
            result: run_case(&p, p.simulation.duration),
        }
    })?;
    Ok(GridResult {
        x_name: "theta0 (rad)".into(),
        y_name: "theta0' (rad/s)".into(),
        nx,
        ny,
        cells,
    })
}

// ---------------------------------------------------------------------------------------
// Robustness to parameter uncertainty

/// Plant parameters a robustness study can vary.
pub const PARAMETERS: &[&str] = &[
    "m1",
    "m2",
    "l0",
    "lc",
    "j1",
    "j2",
    "g",
    "friction_s",
    "friction_theta",
];

fn param_mut<'a>(p: &'a mut crate::preset::PlantConfig, name: &str) -> &'a mut f64 {
    match name {
        "m1" => &mut p.m1,
        "m2" => &mut p.m2,
        "l0" => &mut p.l0,
        "lc" => &mut p.lc,
        "j1" => &mut p.j1,
        "j2" => &mut p.j2,
        "g" => &mut p.g,
        "friction_s" => &mut p.friction_s,
        _ => &mut p.friction_theta,
    }
}

fn check_param(option: &str, name: &str) -> Result<(), AnalysisError> {
    if PARAMETERS.contains(&name) {
        Ok(())
    } else {
        Err(invalid(
            option,
            name,
            &format!("must be one of {}", PARAMETERS.join(", ")),
        ))
    }
}

/// The preset with the plant's `params` off by `errors_percent`, the controller keeping
/// its model (the preset's own, with every field frozen at its nominal value).
pub fn perturbed(preset: &Preset, params: &[&str], errors_percent: &[f64]) -> Preset {
    let mut p = preset.clone();
    let model = preset.model.resolve(&preset.plant.params());
    p.model = crate::preset::ModelConfig {
        m1: Some(model.m1),
        m2: Some(model.m2),
        l0: Some(model.l0),
        lc: Some(model.lc),
        j1: Some(model.j1),
        j2: Some(model.j2),
        g: Some(model.g),
        friction_s: Some(model.friction_s),
        friction_theta: Some(model.friction_theta),
    };
    for (name, e) in params.iter().zip(errors_percent) {
        let v = param_mut(&mut p.plant, name);
        *v *= 1.0 + e / 100.0;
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

/// The plant's parameters varied over a 2-D grid of percent errors.
pub fn robustness_grid(
    preset: &Preset,
    opts: &RobustnessGridOptions,
    progress: &Progress<'_>,
) -> Result<GridResult, AnalysisError> {
    ensure_nmpc(preset)?;
    check_param("x", &opts.x)?;
    check_param("y", &opts.y)?;
    check_count("n", opts.n, 1, 1000)?;
    check_positive("span", opts.span_percent)?;
    if opts.span_percent >= 100.0 {
        return Err(invalid(
            "span",
            opts.span_percent,
            "must be below 100 % (parameters keep their sign)",
        ));
    }
    let n = opts.n;
    let cells = run_cases(n * n, progress, |c| {
        let (i, j) = (c % n, c / n);
        let (x, y) = (axis(n, opts.span_percent, i), axis(n, opts.span_percent, j));
        let p = perturbed(preset, &[&opts.x, &opts.y], &[x, y]);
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
#[derive(Clone, Debug, PartialEq)]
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
    ensure_nmpc(preset)?;
    if params.is_empty() {
        return Err(invalid("params", "(none)", "name at least one parameter"));
    }
    for p in params {
        check_param("params", p)?;
    }
    check_count("samples", samples, 1, 1_000_000)?;
    check_positive("span", span_percent)?;
    if span_percent >= 100.0 {
        return Err(invalid("span", span_percent, "must be below 100 %"));
    }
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
    run_cases(samples, progress, |c| {
        let p = perturbed(preset, &names, &draws[c]);
        Sample {
            errors: draws[c].clone(),
            result: run_case(&p, p.simulation.duration),
        }
    })
}

// ---------------------------------------------------------------------------------------
// Disturbance rejection

/// Options of the disturbance study.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DisturbanceOptions {
    /// Largest impulse torque tried (N m).
    pub max_magnitude: f64,
    /// Magnitudes on the grid, evenly spaced in `(0, max_magnitude]`.
    pub magnitudes: usize,
    /// Impulse times within one decision period, evenly spaced in `[0, tau_c)`.
    pub phases: usize,
    /// Impulse length (s).
    pub length: f64,
    /// Decisions of balancing before the impulse.
    pub settle_decisions: usize,
    /// Decisions allowed to recover after it.
    pub recover_decisions: usize,
}

impl Default for DisturbanceOptions {
    fn default() -> Self {
        Self {
            max_magnitude: 1.0,
            magnitudes: 20,
            phases: 10,
            length: 0.05,
            settle_decisions: 4,
            recover_decisions: 12,
        }
    }
}

/// The margin at one impulse time.
#[derive(Clone, Debug, PartialEq)]
pub struct DisturbanceMargin {
    /// Time of the impulse after the last decision instant (s).
    pub phase: f64,
    /// Largest magnitude from which it recovers, with every smaller one on the grid (N m).
    pub max_recovered: f64,
    /// Outcome at each magnitude on the grid.
    pub outcomes: Vec<(f64, Outcome)>,
}

/// The largest torque impulse the closed loop recovers from, at each time in the cycle.
pub fn disturbance(
    preset: &Preset,
    opts: DisturbanceOptions,
    progress: &Progress<'_>,
) -> Result<Vec<DisturbanceMargin>, AnalysisError> {
    ensure_nmpc(preset)?;
    check_positive("max_magnitude", opts.max_magnitude)?;
    check_positive("length", opts.length)?;
    check_count("magnitudes", opts.magnitudes, 1, 10_000)?;
    check_count("phases", opts.phases, 1, 10_000)?;
    check_count("recover_decisions", opts.recover_decisions, 1, 10_000)?;
    let tau = preset.controller.tau_c;
    let (nm, np) = (opts.magnitudes, opts.phases);
    let magnitude = |i: usize| opts.max_magnitude * (i + 1) as f64 / nm as f64;
    let phase = |j: usize| tau * j as f64 / np as f64;
    let outcomes = run_cases(nm * np, progress, |c| {
        let (i, j) = (c % nm, c / nm);
        let mut p = preset.clone();
        p.disturbances.clear();
        p.disturbances.push(crate::disturbance::Disturbance {
            kind: crate::disturbance::DisturbanceKind::Impulse,
            at: opts.settle_decisions as f64 * tau + phase(j),
            length: opts.length,
            magnitude: magnitude(i),
            std: None,
        });
        let duration = (opts.settle_decisions + opts.recover_decisions + 1) as f64 * tau;
        run_case(&p, duration).outcome
    })?;
    Ok((0..np)
        .map(|j| {
            let row: Vec<(f64, Outcome)> = (0..nm)
                .map(|i| (magnitude(i), outcomes[j * nm + i]))
                .collect();
            let ok = row
                .iter()
                .take_while(|(_, o)| *o == Outcome::Converged)
                .count();
            DisturbanceMargin {
                phase: phase(j),
                max_recovered: if ok == 0 { 0.0 } else { row[ok - 1].0 },
                outcomes: row,
            }
        })
        .collect())
}
