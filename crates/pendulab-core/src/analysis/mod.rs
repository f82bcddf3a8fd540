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
    inspect, inspect_run, inspect_run_with, member_path, InspectOptions, Inspection, Landscape,
    Member, WhatHappened, MAX_GRID, MAX_GRID_2D, MAX_MEMBERS, MIN_GRID,
};
pub use return_map::{return_map, ReturnPoint};
pub use robustness::{
    case_seed, monte_carlo, parameters, perturbed, robustness_grid, sensing_parameters,
    RobustnessGridOptions, Sample, MONTE_CARLO_SEED,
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
        value: crate::fmt::compact(&value.to_string()),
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
    /// Compute one part of the study's cases, or replay merged parts (see [`Sharding`]).
    #[cfg(not(target_arch = "wasm32"))]
    pub shard: Option<&'a Sharding>,
}

impl<'a> Progress<'a> {
    /// Progress on all cores, reported to `report`, stopped by `cancel`.
    pub fn new(cancel: &'a AtomicBool, report: &'a (dyn Fn(usize, usize) + Sync)) -> Self {
        Self {
            cancel,
            report,
            slices: None,
            #[cfg(not(target_arch = "wasm32"))]
            shard: None,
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

/// How a batch of a study's cases is split between shards: the unit of the split is a
/// case, or a row of `w` consecutive cases (a later batch reads the row whole), or
/// nothing (a small batch later ones depend on: every shard computes it).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Split {
    /// Every shard computes every case.
    Whole,
    /// Case `c` is unit `c`.
    Cases,
    /// Case `c` is unit `c / w`.
    Rows(usize),
}

#[cfg_attr(target_arch = "wasm32", allow(dead_code))]
impl Split {
    /// The unit case `c` belongs to (`None`: every shard's).
    fn unit(self, c: usize) -> Option<usize> {
        match self {
            Split::Whole => None,
            Split::Cases => Some(c),
            Split::Rows(w) => Some(c / w.max(1)),
        }
    }

    /// Units in a batch of `n` cases.
    fn units(self, n: usize) -> usize {
        match self {
            Split::Whole => 0,
            Split::Cases => n,
            Split::Rows(w) => n.div_ceil(w.max(1)),
        }
    }
}

/// Most cases of one batch of a study (a 2048 x 2048 grid).
#[cfg(not(target_arch = "wasm32"))]
pub const MAX_BATCH_CASES: usize = 1 << 22;

/// The cases of one batch a shard computed: `(case index, its result's exact bytes)`.
#[cfg(not(target_arch = "wasm32"))]
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ShardBatch {
    /// Cases in the whole batch.
    pub n: usize,
    /// Every shard computed this batch whole.
    pub whole: bool,
    /// The cases computed here, in order.
    pub cases: Vec<(usize, Vec<u8>)>,
}

/// A study split across machines: part `index` of `count` computes, of each batch of
/// cases, the units `u` with `u % count == index` (round-robin over the study's case
/// order; a contraction test's unit is a radius) and records them; merged parts are
/// replayed through the same study, which then computes nothing and writes exactly the
/// files an unsharded run writes.
#[cfg(not(target_arch = "wasm32"))]
pub struct Sharding {
    mode: ShardMode,
    batch: AtomicUsize,
    recorded: std::sync::Mutex<Vec<ShardBatch>>,
}

#[cfg(not(target_arch = "wasm32"))]
enum ShardMode {
    Part { index: usize, count: usize },
    Replay(Vec<ShardBatch>),
}

#[cfg(not(target_arch = "wasm32"))]
impl Sharding {
    /// Compute part `index` (0-based) of `count`.
    pub fn part(index: usize, count: usize) -> Self {
        Self {
            mode: ShardMode::Part { index, count },
            batch: AtomicUsize::new(0),
            recorded: Default::default(),
        }
    }

    /// Replay batches merged from every part.
    pub fn replay(batches: Vec<ShardBatch>) -> Self {
        Self {
            mode: ShardMode::Replay(batches),
            batch: AtomicUsize::new(0),
            recorded: Default::default(),
        }
    }

    /// The batches this part computed, in the study's order.
    pub fn recorded(&self) -> Vec<ShardBatch> {
        self.recorded
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clone()
    }

    /// A part's batches as bytes (exact: every float keeps its bits).
    pub fn encode(batches: &[ShardBatch]) -> Vec<u8> {
        bincode::serialize(batches).expect("batches encode")
    }

    /// Batches from [`Self::encode`]'s bytes, checked before anything is taken from
    /// them: no length may claim more than the bytes hold (nothing is allocated for a
    /// corrupt count), every bit must be used, and every batch must be well formed (at
    /// most [`MAX_BATCH_CASES`] cases, each case once, in order, inside its batch).
    pub fn decode(bytes: &[u8]) -> Result<Vec<ShardBatch>, String> {
        use bincode::Options;
        let batches: Vec<ShardBatch> = bincode::DefaultOptions::new()
            .with_fixint_encoding()
            .with_limit(bytes.len() as u64)
            .deserialize(bytes)
            .map_err(|e| e.to_string())?;
        for (k, b) in batches.iter().enumerate() {
            if b.n > MAX_BATCH_CASES {
                return Err(format!(
                    "batch {k} claims {} cases (at most {MAX_BATCH_CASES})",
                    b.n
                ));
            }
            let mut last: Option<usize> = None;
            for (c, _) in &b.cases {
                if *c >= b.n || last.is_some_and(|l| *c <= l) {
                    return Err(format!(
                        "batch {k} of {} cases holds case {c} out of order or out of it",
                        b.n
                    ));
                }
                last = Some(*c);
            }
            if b.whole && b.cases.len() != b.n {
                return Err(format!(
                    "batch {k} is whole but holds {} of its {} cases",
                    b.cases.len(),
                    b.n
                ));
            }
        }
        Ok(batches)
    }

    /// Merge the parts' batches (each part's list, in part order) into whole batches:
    /// `Err` names the first case no part or two parts hold.
    pub fn merge(parts: &[Vec<ShardBatch>]) -> Result<Vec<ShardBatch>, String> {
        let Some(first) = parts.first() else {
            return Err("no parts".into());
        };
        let mut out = Vec::with_capacity(first.len());
        for (k, b) in first.iter().enumerate() {
            if parts.iter().any(|p| p.len() != first.len()) {
                return Err("the parts hold different numbers of batches".into());
            }
            if b.whole {
                out.push(b.clone());
                continue;
            }
            // The parts' cases of this batch, by index: as many as they hold, whatever
            // the batch claims.
            let mut held: std::collections::BTreeMap<usize, &Vec<u8>> = Default::default();
            for (i, part) in parts.iter().enumerate() {
                let pb = &part[k];
                if pb.n != b.n || pb.whole {
                    return Err(format!("part {} has another batch {k}", i + 1));
                }
                for (c, bytes) in &pb.cases {
                    if *c >= b.n {
                        return Err(format!("part {} holds case {c} of {}", i + 1, b.n));
                    }
                    if held.insert(*c, bytes).is_some() {
                        return Err(format!("case {c} of batch {k} is in two parts"));
                    }
                }
            }
            if held.len() != b.n {
                let missing = (0..b.n).find(|c| !held.contains_key(c)).unwrap_or(0);
                return Err(format!(
                    "case {missing} of batch {k} is in no part ({} of its {} cases given)",
                    held.len(),
                    b.n
                ));
            }
            let cases = held.into_iter().map(|(c, v)| (c, v.clone())).collect();
            out.push(ShardBatch {
                n: b.n,
                whole: false,
                cases,
            });
        }
        Ok(out)
    }
}

/// Run `n` independent cases, in case order: in parallel, or in slices of time on this
/// thread ([`Slices`]), or the shard's part of them ([`Sharding`]).
#[cfg(not(target_arch = "wasm32"))]
pub(crate) fn run_cases<T>(
    n: usize,
    progress: &Progress<'_>,
    split: Split,
    f: impl Fn(usize) -> T + Sync,
) -> Result<Vec<T>, AnalysisError>
where
    T: Send + Clone + 'static + serde::Serialize + serde::de::DeserializeOwned,
{
    let Some(sharding) = progress.shard else {
        return run_cases_here(n, progress, |_| true, f)
            .map(|v| v.into_iter().map(|o| o.expect("every case")).collect());
    };
    let k = sharding.batch.fetch_add(1, Ordering::Relaxed);
    let bad = |why: String| AnalysisError::Invalid {
        option: "shard".into(),
        value: String::new(),
        rule: why,
    };
    match &sharding.mode {
        ShardMode::Replay(batches) => {
            let b = batches
                .get(k)
                .filter(|b| b.n == n && b.cases.len() == n)
                .ok_or_else(|| bad(format!("the parts do not hold batch {k} of {n} cases")))?;
            let out: Result<Vec<T>, _> = b
                .cases
                .iter()
                .map(|(_, bytes)| bincode::deserialize(bytes))
                .collect();
            (progress.report)(n, n);
            out.map_err(|e| bad(format!("a part's case does not read back: {e}")))
        }
        ShardMode::Part { index, count } => {
            let units = split.units(n);
            if split != Split::Whole && units < *count {
                return Err(invalid(
                    "shard",
                    format!("{}/{count}", index + 1),
                    &format!(
                        "the study splits into {units} parts (a batch of {n} cases); use at most {units} shards"
                    ),
                ));
            }
            let mine = |c: usize| split.unit(c).is_none_or(|u| u % count == *index);
            let got = run_cases_here(n, progress, mine, f)?;
            let mut batch = ShardBatch {
                n,
                whole: split == Split::Whole,
                cases: Vec::new(),
            };
            for (c, v) in got.iter().enumerate() {
                if let Some(v) = v {
                    let bytes = bincode::serialize(v)
                        .map_err(|e| bad(format!("a case does not encode: {e}")))?;
                    batch.cases.push((c, bytes));
                }
            }
            sharding
                .recorded
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .push(batch);
            // The other parts' cases are not here: later batches of this part read only
            // its own units (the split follows the study's dependencies), and the study's
            // result is not written. Stand-ins keep the study's code unchanged.
            let stand_in = got
                .iter()
                .flatten()
                .next()
                .cloned()
                .expect("a part has cases");
            Ok(got
                .into_iter()
                .map(|v| v.unwrap_or_else(|| stand_in.clone()))
                .collect())
        }
    }
}

/// [`run_cases`] on the browser: in order, or in slices of time.
#[cfg(target_arch = "wasm32")]
pub(crate) fn run_cases<T: Send + Clone + 'static>(
    n: usize,
    progress: &Progress<'_>,
    _split: Split,
    f: impl Fn(usize) -> T + Sync,
) -> Result<Vec<T>, AnalysisError> {
    run_cases_here(n, progress, |_| true, f)
        .map(|v| v.into_iter().map(|o| o.expect("every case")).collect())
}

/// The cases `wanted` of `n` (others `None`), in parallel or in slices of time.
fn run_cases_here<T: Send + Clone + 'static>(
    n: usize,
    progress: &Progress<'_>,
    wanted: impl Fn(usize) -> bool + Sync,
    f: impl Fn(usize) -> T + Sync,
) -> Result<Vec<Option<T>>, AnalysisError> {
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
            if v.is_some() || !wanted(i) {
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
        return Ok(slot.clone());
    }
    let done = AtomicUsize::new(0);
    // Threads on the desktop; the browser's one thread runs the cases in order.
    #[cfg(not(target_arch = "wasm32"))]
    let cases = (0..n).into_par_iter();
    #[cfg(target_arch = "wasm32")]
    let cases = 0..n;
    let total = (0..n).filter(|&i| wanted(i)).count();
    let out: Vec<Option<T>> = cases
        .map(|i| {
            if progress.cancel.load(Ordering::Relaxed) || !wanted(i) {
                return None;
            }
            let r = f(i);
            let d = done.fetch_add(1, Ordering::Relaxed) + 1;
            (progress.report)(d, total);
            Some(r)
        })
        .collect();
    if progress.cancel.load(Ordering::Relaxed) {
        return Err(AnalysisError::Cancelled);
    }
    Ok(out)
}

/// How a closed-loop case ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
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
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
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
/// What a preset's decisions cost, counted in predictions (not timed): the first
/// decision's from its initial state (a cold start), and each decision's along its run.
/// No NMPC: `(0, [])`.
pub fn prediction_counts(preset: &Preset) -> (usize, Vec<usize>) {
    let Some(first) = preset
        .build_controller()
        .nmpc()
        .map(|n| n.decision(&preset.initial, 0).evaluations)
    else {
        return (0, Vec::new());
    };
    let mut sim = preset.build();
    let mut rec = Records::default();
    sim.run_to_end(&mut rec, |_| true);
    let along = rec
        .section
        .iter()
        .filter_map(|s| s.decision.map(|d| d.evaluations))
        .collect();
    (first, along)
}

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
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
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
