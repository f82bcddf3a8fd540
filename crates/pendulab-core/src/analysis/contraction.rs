//! The contraction test of Proposition 1 on a grid of radii.
//!
//! On every machine: the radii run up to the preset's own scale (by default the
//! Q-ellipse through the state it starts from, at most 0.05), the directions cover the
//! Q-ellipse evenly, and a direction whose closed loop fails (falls, reaches a limit,
//! diverges) is not a hole in the results: `Psi(r)` is then infinite (the section map
//! leaves the region), and the direction's outcome and reason are reported with it.

use super::{
    check_count, check_range, ensure_closed_loop, invalid, run_cases, simulate, AnalysisError,
    Progress, Split,
};
use crate::model::{eta, Eta, MAX_ETA};
use crate::preset::Preset;
use crate::rng::Rng;
use crate::simulation::RunStatus;
use std::sync::atomic::AtomicBool;

/// Options of the contraction test.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContractionOptions {
    /// Decisions per evaluation of the section map `F_cl^k0`.
    pub k0: usize,
    /// Radii on the grid (squared Q-norms `r`, evenly spaced up to `r_max`).
    pub radii: usize,
    /// Largest radius `r = ||eta - eta_f||^2_Q`; `None`: the preset's own scale
    /// ([`auto_r_max`]).
    pub r_max: Option<f64>,
    /// Directions sampled on each Q-ellipse (angles when eta has two entries) before
    /// refining the maximum.
    pub angles: usize,
}

impl Default for ContractionOptions {
    fn default() -> Self {
        Self {
            k0: 2,
            radii: 64,
            r_max: None,
            angles: 256,
        }
    }
}

/// One radius of the contraction test.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ContractionRow {
    /// `r = ||eta - eta_f||^2_Q`.
    pub r: f64,
    /// `Psi(r) = sup ||F_cl^k0(eta) - eta_f||^2_Q` over the ellipse: infinite when a
    /// direction's closed loop failed (the map leaves the region there).
    pub psi: f64,
    /// The sup over the directions whose closed loop completed (`None`: none did).
    pub psi_completed: Option<f64>,
    /// Angle on the ellipse where the sup was found (rad; eta with two entries).
    pub worst_angle: f64,
    /// The unit direction where the sup was found (CSV order of eta): the first failed
    /// direction when one failed.
    pub worst_direction: [f64; MAX_ETA],
    /// Directions tried at this radius (the refinement's included).
    pub directions: usize,
    /// Of them, how many failed.
    pub failed: usize,
    /// The first failure's outcome and reason (`fell at t = 0.84 s`), if any.
    pub failure: Option<String>,
}

impl ContractionRow {
    /// `Psi(r) / r` (infinite when a direction failed).
    pub fn ratio(&self) -> f64 {
        self.psi / self.r
    }
}

/// One direction of one radius: where it started and how it ended.
#[derive(Clone, Debug, PartialEq)]
pub struct DirectionSample {
    /// The radius.
    pub r: f64,
    /// The direction's number on the radius's ellipse.
    pub index: usize,
    /// The unit direction (CSV order of eta).
    pub direction: [f64; MAX_ETA],
    /// `||F_cl^k0(eta) - eta_f||^2_Q` (infinite if the closed loop failed).
    pub psi: f64,
    /// `completed`, or the failure's outcome and reason.
    pub outcome: String,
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
    /// Every sampled direction of every radius, in order.
    pub samples: Vec<DirectionSample>,
    /// The largest radius (given, or the preset's own scale).
    pub r_max: f64,
    /// `max Psi(r)/r` over `(0, rho]`, or the smallest radius's ratio when no `rho` exists.
    pub mu: Option<f64>,
    /// Largest grid radius with `Psi(r) <= mu r < r` on `(0, rho]`.
    pub rho: Option<f64>,
}

/// `F_cl^k0(eta)`: `k0` decisions of the real closed loop from `(xi_f, eta)` (eta in CSV
/// order); `None` if the run fails.
pub fn section_map(preset: &Preset, eta0: &[f64], k0: usize) -> Option<Eta> {
    section_map_or_why(preset, eta0, k0).ok()
}

/// [`section_map`], or how the run failed: `fell at t = 0.840 s`, `track_limit at t =
/// 1.200 s`, `diverged at t = ...: reason`.
pub fn section_map_or_why(preset: &Preset, eta0: &[f64], k0: usize) -> Result<Eta, String> {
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
    match sim.status() {
        RunStatus::Completed => Ok(eta(&sim.state())),
        RunStatus::Fell { t } => Err(format!("fell at t = {t:.3} s")),
        RunStatus::Limit { t, name } => Err(format!("{name} at t = {t:.3} s")),
        RunStatus::Diverged { t, reason } => Err(format!("diverged at t = {t:.3} s: {reason}")),
        RunStatus::Running => Err("did not finish".into()),
    }
}

/// Directions of the coarse ring [`auto_r_max`] probes a radius with.
const PROBE_DIRECTIONS: usize = 8;
/// Most halvings of the radius while probing.
const PROBE_HALVINGS: usize = 6;

/// The preset's own scale of radii for `k0` decisions: the squared Q-norm of the state
/// it starts from (the ellipse through it; at most 0.05, and 1 % of the largest ellipse
/// inside the fall angle for a preset starting on its target), halved while a coarse
/// ring of directions there does not all hold, and then doubled once, so that the grid
/// reaches past where the closed loop holds and its failures show (a weak machine such as
/// the acrobot holds a far smaller ellipse than the one through its start, whose rates
/// are large under `Q`). Always below the largest ellipse inside the fall angle.
pub fn auto_r_max(preset: &Preset, k0: usize) -> f64 {
    let quiet = AtomicBool::new(false);
    let progress = Progress::new(&quiet, &|_, _| {});
    probe_r_max(preset, k0, &progress).unwrap_or_else(|_| start_scale(preset))
}

/// [`auto_r_max`], its closed loops run as the study's are (in parallel, or in slices).
fn probe_r_max(preset: &Preset, k0: usize, progress: &Progress<'_>) -> Result<f64, AnalysisError> {
    let start = start_scale(preset);
    let n = preset.machine.n_eta();
    let level = |l: usize| start * 0.5f64.powi(l as i32);
    let holds = run_cases(
        PROBE_HALVINGS * PROBE_DIRECTIONS,
        progress,
        Split::Whole,
        |c| {
            let (l, i) = (c / PROBE_DIRECTIONS, c % PROBE_DIRECTIONS);
            let a = i as f64 * std::f64::consts::TAU / PROBE_DIRECTIONS as f64;
            psi_at(preset, k0, level(l), &direction(n, PROBE_DIRECTIONS, i, a)).is_ok()
        },
    )?;
    let first = (0..PROBE_HALVINGS)
        .find(|&l| {
            holds[l * PROBE_DIRECTIONS..(l + 1) * PROBE_DIRECTIONS]
                .iter()
                .all(|h| *h)
        })
        .unwrap_or(PROBE_HALVINGS - 1);
    let mut r = level(first);
    if r < start {
        r = (2.0 * r).min(start);
    }
    Ok(r.min(0.9 * r_cap(preset)))
}

/// The squared Q-norm of the preset's start (at most 0.05), or 1 % of the largest
/// ellipse inside the fall angle when it starts on its target.
fn start_scale(preset: &Preset) -> f64 {
    let q = preset.eta_q();
    let n = preset.machine.n_eta();
    let targets = preset.targets();
    let start = targets[targets.len() - 1].eta_f;
    let x = eta(&preset.initial);
    let r0: f64 = (0..n).map(|i| q[i] * (x[i] - start[i]).powi(2)).sum();
    let cap = r_cap(preset);
    let r = if r0 > 1e-12 { r0.min(0.05) } else { 0.01 * cap };
    r.min(0.9 * cap)
}

/// The largest ellipse whose angles all stay inside the fall angle.
fn r_cap(preset: &Preset) -> f64 {
    let q = preset.eta_q();
    let n = preset.machine.n_eta();
    let angle_limit = preset.limits().angle;
    (0..n)
        .step_by(2)
        .map(|i| q[i] * angle_limit * angle_limit)
        .fold(f64::INFINITY, f64::min)
}

/// Unit direction `d` of `n` entries: an angle for two, a seeded draw for four.
fn direction(n: usize, count: usize, i: usize, angle: f64) -> [f64; MAX_ETA] {
    let mut u = [0.0; MAX_ETA];
    if n == 2 {
        let (s, c) = crate::math::sin_cos(angle);
        u[0] = c;
        u[1] = s;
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

/// `||F_cl^k0(eta_f + sqrt(r/q) d) - eta_f||^2_Q` on the Q-ellipse of radius `r`, or how
/// the closed loop failed.
fn psi_at(preset: &Preset, k0: usize, r: f64, d: &[f64; MAX_ETA]) -> Result<f64, String> {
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
    section_map_or_why(preset, &e0[..n], k0)
        .map(|e| (0..n).map(|i| q[i] * (e[i] - end[i]).powi(2)).sum())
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
    let n = preset.machine.n_eta();
    let cap = r_cap(preset);
    let r_max = match opts.r_max {
        Some(r) => {
            check_range("r_max", r, 1e6, "")?;
            if r >= cap {
                return Err(invalid(
                    "r_max",
                    r,
                    &format!(
                        "must be below Q_angle angle_limit^2 = {}: larger ellipses start beyond the fall angle",
                        crate::fmt::number(cap)
                    ),
                ));
            }
            r
        }
        None => probe_r_max(preset, opts.k0, progress)?,
    };
    let (nr, na) = (opts.radii, opts.angles);
    let radius = |j: usize| r_max * (j + 1) as f64 / nr as f64;
    let angle = |i: usize| i as f64 * std::f64::consts::TAU / na as f64;
    let dir = |i: usize| direction(n, na, i, angle(i));
    let evaluated = run_cases(nr * na, progress, Split::Rows(na), |c| {
        psi_at(preset, opts.k0, radius(c / na), &dir(c % na))
    })?;
    let samples: Vec<DirectionSample> = evaluated
        .iter()
        .enumerate()
        .map(|(c, v)| DirectionSample {
            r: radius(c / na),
            index: c % na,
            direction: dir(c % na),
            psi: *v.as_ref().unwrap_or(&f64::INFINITY),
            outcome: match v {
                Ok(_) => "completed".into(),
                Err(why) => why.clone(),
            },
        })
        .collect();
    // Refine each radius's maximum by golden-section search around the best sample
    // (on the circle of angles when eta has two entries); a radius where a direction
    // failed has Psi infinite, worst at its first failure.
    let rows = run_cases(nr, progress, Split::Cases, |j| {
        let row = &evaluated[j * na..(j + 1) * na];
        let failed = row.iter().filter(|v| v.is_err()).count();
        let completed = row
            .iter()
            .filter_map(|v| v.as_ref().ok().copied())
            .fold(None, |m: Option<f64>, v| Some(m.map_or(v, |m| m.max(v))));
        if let Some(i) = row.iter().position(Result::is_err) {
            return ContractionRow {
                r: radius(j),
                psi: f64::INFINITY,
                psi_completed: completed,
                worst_angle: if n == 2 { angle(i) } else { 0.0 },
                worst_direction: dir(i),
                directions: na,
                failed,
                failure: row[i].as_ref().err().cloned(),
            };
        }
        let (best_i, best) = row
            .iter()
            .map(|v| *v.as_ref().expect("checked"))
            .enumerate()
            .fold((0, f64::MIN), |a, (i, v)| if v > a.1 { (i, v) } else { a });
        let done =
            |psi: f64, a: f64, d: [f64; MAX_ETA], tried: usize, fail: Option<(usize, String)>| {
                let (failed, failure) = match fail {
                    Some((k, why)) => (k, Some(why)),
                    None => (0, None),
                };
                ContractionRow {
                    r: radius(j),
                    psi: if failure.is_some() {
                        f64::INFINITY
                    } else {
                        psi
                    },
                    psi_completed: Some(psi),
                    worst_angle: a,
                    worst_direction: d,
                    directions: tried,
                    failed,
                    failure,
                }
            };
        if n != 2 {
            return done(best, 0.0, dir(best_i), na, None);
        }
        let step = std::f64::consts::TAU / na as f64;
        let (mut lo, mut hi) = (angle(best_i) - step, angle(best_i) + step);
        let g = 0.5 * (5f64.sqrt() - 1.0);
        let f = |a: f64| psi_at(preset, opts.k0, radius(j), &direction(2, na, 0, a));
        let (mut a1, mut a2) = (hi - g * (hi - lo), lo + g * (hi - lo));
        let (mut f1, mut f2) = (f(a1), f(a2));
        let mut tried = na + 2;
        let mut best = (best, angle(best_i));
        for _ in 0..12 {
            let (v1, v2) = match (&f1, &f2) {
                (Ok(v1), Ok(v2)) => (*v1, *v2),
                (Err(why), _) | (_, Err(why)) => {
                    // A direction between two that held failed: Psi is infinite there.
                    let a = if f1.is_err() { a1 } else { a2 };
                    let mut row = done(
                        best.0,
                        a,
                        direction(2, na, 0, a),
                        tried,
                        Some((1, why.clone())),
                    );
                    row.worst_angle = a.rem_euclid(std::f64::consts::TAU);
                    return row;
                }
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
            tried += 1;
        }
        let a = best.1.rem_euclid(std::f64::consts::TAU);
        done(best.0, a, direction(2, na, 0, a), tried, None)
    })?;
    let prefix = rows.iter().take_while(|row| row.ratio() < 1.0).count();
    let (mu, rho) = if prefix == 0 {
        (Some(rows[0].ratio()).filter(|v| v.is_finite()), None)
    } else {
        let mu = rows[..prefix]
            .iter()
            .map(ContractionRow::ratio)
            .fold(0.0, f64::max);
        (Some(mu), Some(rows[prefix - 1].r))
    };
    Ok(ContractionResult {
        k0: opts.k0,
        n_eta: n,
        rows,
        samples,
        r_max,
        mu,
        rho,
    })
}
