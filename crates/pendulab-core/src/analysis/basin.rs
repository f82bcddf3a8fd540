//! Basins of attraction over the first unactuated angle and its rate.

use super::{
    axis, check_count, check_range, ensure_closed_loop, invalid, run_case, run_cases,
    AnalysisError, GridCell, GridResult, Progress, Split,
};
use crate::preset::Preset;

/// Options of the basin study.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BasinOptions {
    /// Cells along the angle (odd keeps 0 on the grid).
    pub n_theta: usize,
    /// Cells along the rate.
    pub n_theta_dot: usize,
    /// The angle spans `[-theta_max, theta_max]` (rad).
    pub theta_max: f64,
    /// The rate spans `[-theta_dot_max, theta_dot_max]` (rad/s).
    pub theta_dot_max: f64,
    /// Initial actuated coordinate `q_a` (its unit).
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

/// The preset of the basin cell `(angle, rate)` of the first unactuated coordinate
/// (the others start upright at rest).
pub fn basin_case(preset: &Preset, opts: &BasinOptions, theta0: f64, theta_dot0: f64) -> Preset {
    let mut p = preset.clone();
    p.initial.fill(0.0);
    p.initial[0] = opts.s0;
    p.initial[2] = theta0;
    p.initial[3] = theta_dot0;
    p.simulation.duration = opts.decisions as f64 * p.controller.tau_c;
    p
}

/// The basin of attraction over a grid of initial `(q_na1, q_na1')`.
pub fn basin(
    preset: &Preset,
    opts: BasinOptions,
    progress: &Progress<'_>,
) -> Result<GridResult, AnalysisError> {
    ensure_closed_loop(preset)?;
    check_count("n_theta", opts.n_theta, 1, 1000)?;
    check_count("n_theta_dot", opts.n_theta_dot, 1, 1000)?;
    check_count("decisions", opts.decisions, 1, 100_000)?;
    let m = preset.machine;
    let limits = preset.limits();
    let coord = &m.unactuated()[0];
    check_range(
        "theta_max",
        opts.theta_max,
        limits.angle,
        &format!(
            " rad: the grid must start inside plant.angle_limit = {}",
            limits.angle
        ),
    )?;
    check_range(
        "theta_dot_max",
        opts.theta_dot_max,
        coord.max_rate(),
        " rad/s",
    )?;
    let qa = m.actuated();
    let ok = opts.s0.is_finite()
        && match limits.actuated {
            Some(b) if b.kind == crate::simulation::BoundKind::Stroke => opts.s0.abs() < b.value,
            _ => opts.s0.abs() <= 1e6,
        };
    if !ok {
        return Err(invalid(
            "s0",
            opts.s0,
            &format!("the initial {} must lie inside its travel", qa.name),
        ));
    }
    let (nx, ny) = (opts.n_theta, opts.n_theta_dot);
    let cells = run_cases(nx * ny, progress, Split::Cases, |c| {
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
        x_name: format!("{}0 ({})", coord.name, coord.unit()),
        y_name: format!("{}0' ({})", coord.name, coord.rate_unit()),
        nx,
        ny,
        cells,
    })
}
