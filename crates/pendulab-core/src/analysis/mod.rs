//! Stability and robustness studies on the real closed loop (plant and tracking
//! included), on every machine: the contraction test of Proposition 1, the one-step
//! return map, basins of attraction, parameter-uncertainty maps and disturbance margins.
//!
//! Every study is a set of independent closed-loop runs spread over all cores with
//! rayon. Results are collected in case order, so they do not depend on the number of
//! threads; noise and Monte-Carlo samples are drawn from seeds before the parallel part.
//! Studies can be cancelled between runs through [`Progress::cancel`].

mod basin;
mod contraction;
mod disturbance;
mod inspect;
mod return_map;
mod robustness;

pub use basin::{basin, basin_case, BasinOptions};
pub use contraction::{
    auto_r_max, contraction, section_map, section_map_or_why, ContractionOptions,
    ContractionResult, ContractionRow, DirectionSample,
};
pub use disturbance::{disturbance, DisturbanceMargin, DisturbanceOptions, MAX_IMPULSE};
pub use inspect::{
    inspect, inspect_run, member_path, InspectOptions, Inspection, Landscape, Member, WhatHappened,
    MAX_GRID, MAX_GRID_2D, MAX_MEMBERS, MIN_GRID,
};
pub use return_map::{return_map, ReturnPoint};
pub use robustness::{
    monte_carlo, parameters, perturbed, robustness_grid, RobustnessGridOptions, Sample,
};

use crate::preset::{ControllerKind, Preset, PresetError};
use crate::simulation::{Records, RunStatus, Simulation};
use crate::stats;
#[cfg(not(target_arch = "wasm32"))]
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
    /// Not finished within this slice of time ([`Slices`]): call again to go on.
    #[error("not finished yet")]
    Pending,
}

pub(crate) fn invalid(option: &str, value: impl ToString, rule: &str) -> AnalysisError {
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
    /// Run in slices of time on the calling thread (the browser, which has no threads)
    /// instead of on all cores.
    pub slices: Option<&'a Slices>,
}

impl<'a> Progress<'a> {
    /// Progress on all cores, reported to `report`, stopped by `cancel`.
    pub fn new(cancel: &'a AtomicBool, report: &'a (dyn Fn(usize, usize) + Sync)) -> Self {
        Self {
            cancel,
            report,
            slices: None,
        }
    }
}

/// A study run in slices of time on one thread: each call of the study computes the
/// cases that fit before the slice's deadline and keeps them; the study returns
/// [`AnalysisError::Pending`] until a call finds every case done, and a later call with
/// the same `Slices` goes on where the last stopped (the study's own steps between its
/// batches of cases are cheap, and are simply done again). The browser calls it once a
/// frame, so the page stays responsive with no thread.
#[derive(Default)]
pub struct Slices {
    memo: std::sync::Mutex<Vec<Box<dyn std::any::Any + Send>>>,
    call: AtomicUsize,
    deadline: std::sync::Mutex<Option<web_time::Instant>>,
}

impl Slices {
    /// Begin a slice that ends at `deadline` (before each call of the study).
    pub fn begin(&self, deadline: web_time::Instant) {
        *self.deadline.lock().unwrap_or_else(|e| e.into_inner()) = Some(deadline);
        self.call.store(0, Ordering::Relaxed);
    }

    fn deadline(&self) -> Option<web_time::Instant> {
        *self.deadline.lock().unwrap_or_else(|e| e.into_inner())
    }
}

/// Run `n` independent cases, in case order: in parallel, or in slices of time on this
/// thread ([`Slices`]).
pub(crate) fn run_cases<T: Send + Clone + 'static>(
    n: usize,
    progress: &Progress<'_>,
    f: impl Fn(usize) -> T + Sync,
) -> Result<Vec<T>, AnalysisError> {
    if let Some(slices) = progress.slices {
        let k = slices.call.fetch_add(1, Ordering::Relaxed);
        let deadline = slices.deadline();
        let mut memo = slices.memo.lock().unwrap_or_else(|e| e.into_inner());
        if memo.len() <= k {
            memo.push(Box::new(vec![None::<T>; n]));
        }
        let slot = memo[k]
            .downcast_mut::<Vec<Option<T>>>()
            .expect("a study calls its batches in the same order each time");
        let mut done = slot.iter().filter(|v| v.is_some()).count();
        for (i, v) in slot.iter_mut().enumerate() {
            if v.is_some() {
                continue;
            }
            if progress.cancel.load(Ordering::Relaxed) {
                return Err(AnalysisError::Cancelled);
            }
            if deadline.is_some_and(|d| web_time::Instant::now() >= d) {
                return Err(AnalysisError::Pending);
            }
            *v = Some(f(i));
            done += 1;
            (progress.report)(done, n);
        }
        return Ok(slot.iter().map(|v| v.clone().expect("done")).collect());
    }
    let done = AtomicUsize::new(0);
    // Threads on the desktop; the browser's one thread runs the cases in order.
    #[cfg(not(target_arch = "wasm32"))]
    let cases = (0..n).into_par_iter();
    #[cfg(target_arch = "wasm32")]
    let cases = 0..n;
    let out: Vec<Option<T>> = cases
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
    /// An unactuated angle passed the angle limit.
    Fell,
    /// The actuated coordinate reached its limit (stroke, track or speed).
    HitLimit,
    /// The state, a decision or the input stopped being finite.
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
    /// Largest `|q_a|`.
    pub max_abs_qa: f64,
    /// Largest `|u|`.
    pub max_abs_input: f64,
    /// Last section error `||eta - eta_f||_Q` (none if the run recorded no section).
    pub final_error: Option<f64>,
}

/// Run one closed loop of `preset` (not re-validated: analyses place states anywhere)
/// for `duration` and classify it.
pub fn run_case(preset: &Preset, duration: f64) -> CaseResult {
    let (sim, rec) = simulate(preset, duration);
    classify(preset, &sim, &rec)
}

/// Run `preset` for `duration`, recording the section only.
pub(crate) fn simulate(preset: &Preset, duration: f64) -> (Simulation, Records) {
    let mut sim = preset.build();
    sim.set_duration(duration);
    let mut rec = Records::section_only();
    sim.run_to_end(&mut rec, |_| true);
    (sim, rec)
}

fn classify(preset: &Preset, sim: &Simulation, rec: &Records) -> CaseResult {
    let tol = preset.simulation.tolerance;
    let errors: Vec<f64> = rec.section.iter().map(|p| p.eta_error_q).collect();
    let m = preset.targets().len().max(1);
    let settling = stats::settling_index(&errors, m, tol);
    let outcome = match sim.status() {
        RunStatus::Fell { .. } => Outcome::Fell,
        RunStatus::Limit { .. } => Outcome::HitLimit,
        RunStatus::Diverged { .. } => Outcome::Diverged,
        _ if settling.is_some() => Outcome::Converged,
        _ => Outcome::NotConverged,
    };
    let settling_time = settling
        .filter(|_| outcome == Outcome::Converged)
        .map(|k| rec.section[k].t);
    let useful = errors.iter().take_while(|e| **e > 1e-10).count();
    let contraction_rate = (useful >= 2 && errors[0] > 0.0)
        .then(|| crate::math::powf(errors[useful - 1] / errors[0], 1.0 / (useful - 1) as f64));
    let peaks = sim.peaks();
    CaseResult {
        outcome,
        settling_time,
        contraction_rate,
        max_abs_qa: peaks.actuated,
        max_abs_input: peaks.input,
        final_error: errors.last().copied(),
    }
}

/// The analyses study a closed loop: the NMPC, the LQR or a swing-up, not `none`.
pub(crate) fn ensure_closed_loop(preset: &Preset) -> Result<(), AnalysisError> {
    preset.validate()?;
    if preset.controller.kind == ControllerKind::None {
        return Err(invalid(
            "controller.kind",
            "none",
            "the analyses study a closed loop (nmpc, lqr or swing-up); open loop has none",
        ));
    }
    Ok(())
}

/// How two grids of the same study compare in one cell.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Difference {
    /// Both converge.
    Both,
    /// Only the first converges.
    OnlyFirst,
    /// Only the second converges.
    OnlySecond,
    /// Neither converges.
    Neither,
}

impl Difference {
    /// Name as written to CSV.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Both => "both",
            Self::OnlyFirst => "only_first",
            Self::OnlySecond => "only_second",
            Self::Neither => "neither",
        }
    }
}

/// Cell by cell, where one grid converges and the other does not; `Err` if the grids
/// are not over the same cells.
pub fn difference(a: &GridResult, b: &GridResult) -> Result<Vec<Difference>, AnalysisError> {
    if a.nx != b.nx
        || a.ny != b.ny
        || a.cells
            .iter()
            .zip(&b.cells)
            .any(|(p, q)| p.x != q.x || p.y != q.y)
    {
        return Err(invalid(
            "grid",
            format!("{}x{} vs {}x{}", a.nx, a.ny, b.nx, b.ny),
            "two grids compare only over the same cells",
        ));
    }
    Ok(a.cells
        .iter()
        .zip(&b.cells)
        .map(|(p, q)| {
            match (
                p.result.outcome == Outcome::Converged,
                q.result.outcome == Outcome::Converged,
            ) {
                (true, true) => Difference::Both,
                (true, false) => Difference::OnlyFirst,
                (false, true) => Difference::OnlySecond,
                (false, false) => Difference::Neither,
            }
        })
        .collect())
}

pub(crate) fn check_count(
    option: &str,
    n: usize,
    lo: usize,
    hi: usize,
) -> Result<(), AnalysisError> {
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

/// `0 < v <= hi`.
pub(crate) fn check_range(option: &str, v: f64, hi: f64, what: &str) -> Result<(), AnalysisError> {
    if v.is_finite() && v > 0.0 && v <= hi {
        Ok(())
    } else {
        Err(invalid(option, v, &format!("must be in (0, {hi}]{what}")))
    }
}

/// Evenly spaced grid coordinate `k` of `n` over `[-half, half]`.
pub(crate) fn axis(n: usize, half: f64, k: usize) -> f64 {
    if n == 1 {
        0.0
    } else {
        -half + 2.0 * half * k as f64 / (n - 1) as f64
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
