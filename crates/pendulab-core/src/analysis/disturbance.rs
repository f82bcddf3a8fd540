//! Disturbance rejection: the largest torque impulse recovered from, at each time in
//! the decision cycle.

use super::{
    check_count, check_range, ensure_closed_loop, run_case, run_cases, AnalysisError, Outcome,
    Progress, Split,
};
use crate::disturbance::{Disturbance, DisturbanceKind};
use crate::preset::Preset;

/// Largest impulse torque a study may try (N m), as for a preset's disturbances.
pub const MAX_IMPULSE: f64 = 1e4;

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
    ensure_closed_loop(preset)?;
    check_range("max_magnitude", opts.max_magnitude, MAX_IMPULSE, " N m")?;
    check_range("length", opts.length, 100.0, " s")?;
    check_count("magnitudes", opts.magnitudes, 1, 10_000)?;
    check_count("phases", opts.phases, 1, 10_000)?;
    check_count("settle_decisions", opts.settle_decisions, 0, 10_000)?;
    check_count("recover_decisions", opts.recover_decisions, 1, 10_000)?;
    let tau = preset.controller.tau_c;
    let (nm, np) = (opts.magnitudes, opts.phases);
    let magnitude = |i: usize| opts.max_magnitude * (i + 1) as f64 / nm as f64;
    let phase = |j: usize| tau * j as f64 / np as f64;
    let outcomes = run_cases(nm * np, progress, Split::Cases, |c| {
        let (i, j) = (c % nm, c / nm);
        let mut p = preset.clone();
        p.disturbances.clear();
        p.disturbances.push(Disturbance {
            kind: DisturbanceKind::Impulse,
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
