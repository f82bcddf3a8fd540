//! The one-step return map of a single trajectory's section.

use super::{ensure_closed_loop, simulate, AnalysisError};
use crate::preset::Preset;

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
    ensure_closed_loop(preset)?;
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
