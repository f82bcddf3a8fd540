//! The contraction test of Proposition 1 on a grid of radii.

use super::{
    check_count, check_range, ensure_closed_loop, invalid, run_cases, simulate, AnalysisError,
    Progress,
};
use crate::model::{eta, Eta, MAX_ETA};
use crate::preset::Preset;
use crate::rng::Rng;
use crate::simulation::RunStatus;

/// Options of the contraction test.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContractionOptions {
    /// Decisions per evaluation of the section map `F_cl^k0`.
    pub k0: usize,
    /// Radii on the grid (squared Q-norms `r`, evenly spaced up to `r_max`).
    pub radii: usize,
    /// Largest radius `r = ||eta - eta_f||^2_Q`.
    pub r_max: f64,
    /// Directions sampled on each Q-ellipse (angles when eta has two entries) before
    /// refining the maximum.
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
    /// Angle on the ellipse where the sup was found (rad; eta with two entries).
    pub worst_angle: f64,
    /// The unit direction where the sup was found (CSV order of eta).
    pub worst_direction: [f64; MAX_ETA],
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
    /// Entries of eta.
    pub n_eta: usize,
    /// Every radius.
    pub rows: Vec<ContractionRow>,
    /// `max Psi(r)/r` over `(0, rho]`, or the smallest radius's ratio when no `rho` exists.
    pub mu: Option<f64>,
    /// Largest grid radius with `Psi(r) <= mu r < r` on `(0, rho]`.
    pub rho: Option<f64>,
}

/// `F_cl^k0(eta)`: `k0` decisions of the real closed loop from `(xi_f, eta)` (eta in CSV
/// order); `None` if the run fails.
pub fn section_map(preset: &Preset, eta0: &[f64], k0: usize) -> Option<Eta> {
    let targets = preset.targets();
    let start = targets[targets.len() - 1];
    let mut p = preset.clone();
    p.initial[0] = start.xi_f[0];
    p.initial[1] = start.xi_f[1];
    for (i, v) in eta0.iter().enumerate().take(preset.machine.n_eta()) {
        p.initial[2 + i] = *v;
    }
    p.disturbances.clear();
    let (sim, _) = simulate(&p, k0 as f64 * p.controller.tau_c);
    (sim.status() == RunStatus::Completed).then(|| eta(&sim.state()))
}

/// Unit direction `d` of `n` entries: an angle for two, a seeded draw for four.
fn direction(n: usize, count: usize, i: usize, angle: f64) -> [f64; MAX_ETA] {
    let mut u = [0.0; MAX_ETA];
    if n == 2 {
        u[0] = angle.cos();
        u[1] = angle.sin();
        return u;
    }
    let mut rng = Rng::new(0x5eed_0000 + (i as u64) * 7919 + count as u64);
    let mut norm = 0.0;
    for v in u.iter_mut().take(n) {
        *v = rng.normal();
        norm += *v * *v;
    }
    let norm = norm.sqrt().max(1e-300);
    for v in u.iter_mut().take(n) {
        *v /= norm;
    }
    u
}

/// `||F_cl^k0(eta_f + sqrt(r/q) d) - eta_f||^2_Q` on the Q-ellipse of radius `r`.
fn psi_at(preset: &Preset, k0: usize, r: f64, d: &[f64; MAX_ETA]) -> Option<f64> {
    let q = preset.eta_q();
    let n = preset.machine.n_eta();
    let targets = preset.targets();
    let m = targets.len();
    let start = targets[m - 1].eta_f;
    let end = targets[(k0 + m - 1) % m].eta_f;
    let mut e0 = [0.0; MAX_ETA];
    for i in 0..n {
        e0[i] = start[i] + (r / q[i]).sqrt() * d[i];
    }
    section_map(preset, &e0[..n], k0).map(|e| (0..n).map(|i| q[i] * (e[i] - end[i]).powi(2)).sum())
}

/// The contraction test of Proposition 1 on a grid of radii.
pub fn contraction(
    preset: &Preset,
    opts: ContractionOptions,
    progress: &Progress<'_>,
) -> Result<ContractionResult, AnalysisError> {
    ensure_closed_loop(preset)?;
    check_count("k0", opts.k0, 1, 100)?;
    check_count("radii", opts.radii, 1, 10_000)?;
    check_count("angles", opts.angles, 4, 100_000)?;
    let q = preset.eta_q();
    let n = preset.machine.n_eta();
    let angle_limit = preset.limits().angle;
    // The largest ellipse whose angles all stay inside the fall angle.
    let r_cap = (0..n)
        .step_by(2)
        .map(|i| q[i] * angle_limit * angle_limit)
        .fold(f64::INFINITY, f64::min);
    check_range("r_max", opts.r_max, 1e6, "")?;
    if opts.r_max >= r_cap {
        return Err(invalid(
            "r_max",
            opts.r_max,
            &format!(
                "must be below Q_angle angle_limit^2 = {r_cap}: larger ellipses start beyond the fall angle"
            ),
        ));
    }
    let (nr, na) = (opts.radii, opts.angles);
    let radius = |j: usize| opts.r_max * (j + 1) as f64 / nr as f64;
    let angle = |i: usize| i as f64 * std::f64::consts::TAU / na as f64;
    let dir = |i: usize| direction(n, na, i, angle(i));
    let samples = run_cases(nr * na, progress, |c| {
        psi_at(preset, opts.k0, radius(c / na), &dir(c % na))
    })?;
    // Refine each radius's maximum by golden-section search around the best sample
    // (on the circle of angles when eta has two entries).
    let rows = run_cases(nr, progress, |j| {
        let row = &samples[j * na..(j + 1) * na];
        let failed = |i: usize| ContractionRow {
            r: radius(j),
            psi: None,
            worst_angle: angle(i),
            worst_direction: dir(i),
        };
        if let Some(i) = row.iter().position(Option::is_none) {
            return failed(i);
        }
        let (best_i, best) = row
            .iter()
            .map(|v| v.expect("checked"))
            .enumerate()
            .fold((0, f64::MIN), |a, (i, v)| if v > a.1 { (i, v) } else { a });
        if n != 2 {
            return ContractionRow {
                r: radius(j),
                psi: Some(best),
                worst_angle: 0.0,
                worst_direction: dir(best_i),
            };
        }
        let step = std::f64::consts::TAU / na as f64;
        let (mut lo, mut hi) = (angle(best_i) - step, angle(best_i) + step);
        let g = 0.5 * (5f64.sqrt() - 1.0);
        let f = |a: f64| psi_at(preset, opts.k0, radius(j), &direction(2, na, 0, a));
        let (mut a1, mut a2) = (hi - g * (hi - lo), lo + g * (hi - lo));
        let (mut f1, mut f2) = (f(a1), f(a2));
        let mut best = (best, angle(best_i));
        for _ in 0..12 {
            let (Some(v1), Some(v2)) = (f1, f2) else {
                let mut row = failed(0);
                row.worst_angle = a1;
                row.worst_direction = direction(2, na, 0, a1);
                return row;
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
        let a = best.1.rem_euclid(std::f64::consts::TAU);
        ContractionRow {
            r: radius(j),
            psi: Some(best.0),
            worst_angle: a,
            worst_direction: direction(2, na, 0, a),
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
        n_eta: n,
        rows,
        mu,
        rho,
    })
}
