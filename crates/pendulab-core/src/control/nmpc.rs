//! The low-dimensional NMPC (paper, section 3).
//!
//! At each decision instant `t_k` the controller measures `x = (xi, eta)`, predicts
//! `eta(t_{k+1}) = F(eta(t_k), p, xi_f)` by integrating the unactuated dynamics
//! `eta' = (theta', Z(xi_ref, eta, v_ref))` along the family's reference (exact tracking
//! assumed), and picks `p_k = argmin over |p_i| <= p_bound of ||F - eta_f||^2_Q`, with
//! the stroke and force limits added as exact-penalty residuals along the prediction.
//! Over `[t_k, t_{k+1}]` it tracks the chosen reference with
//! `v = s_ref'' + kd (s_ref' - s') + kp (s_ref - s)` and `F = Psi(x, v)` on its own model.
//!
//! The optimiser is a projected Levenberg-Marquardt (Gauss-Newton with damping and an
//! active set on the box) on the residual `Q^(1/2) (F - eta_f)`; the Jacobian `dF/dp`
//! comes from forward sensitivity equations integrated with the prediction, so each
//! iteration costs one prediction. For `np = 1` it is a safeguarded scalar Newton
//! method on the interval. Everything lives in fixed-size arrays: no allocation.

use crate::control::Target;
use crate::family::{RefPoint, TrajectoryFamily, MAX_PARAMS};
use crate::integrate::rk4_step;
use crate::model::{xi, State, UnderactuatedSystem, Vec2};
use nalgebra::{SMatrix, SVector};
use std::time::Instant;

type Vec3 = SVector<f64, MAX_PARAMS>;
type Mat3 = SMatrix<f64, MAX_PARAMS, MAX_PARAMS>;

/// Weight of the stroke-limit residual (per metre of violation).
const STROKE_WEIGHT: f64 = 1e4;
/// The optimiser stops when its next step is below `rtol |p| + STEP_ATOL`. The scalar
/// method (np = 1) uses `STEP_RTOL_SCALAR` on a smooth cost: `J` is then nearly quadratic
/// and an error of 1e-4 in `p` costs 1e-8 of `J`. Levenberg-Marquardt (np >= 2, whose
/// cost reaches 0 in dead-beat use) and any solve with an active limit penalty (whose
/// kinks slow convergence) use `STEP_RTOL`.
const STEP_RTOL_SCALAR: f64 = 1e-4;
/// Relative step tolerance of the general case.
const STEP_RTOL: f64 = 1e-7;
/// Absolute part of the step tolerance (m).
const STEP_ATOL: f64 = 1e-15;
/// Weight of the force-limit residual (per newton of violation).
const FORCE_WEIGHT: f64 = 10.0;

/// The scalar method's relative step tolerance at a prediction.
#[inline]
fn scalar_rtol(pred: &Prediction) -> f64 {
    if pred.penalty > 0.0 {
        STEP_RTOL
    } else {
        STEP_RTOL_SCALAR
    }
}

/// Settings of the NMPC (the `[controller]` table of a preset, resolved).
#[derive(Clone, Debug, PartialEq)]
pub struct NmpcConfig {
    /// Decision period `tau_c` (s).
    pub tau_c: f64,
    /// Number of free trajectory parameters `np`.
    pub n_params: usize,
    /// Half-width of the parameter box: `|p_i| <= p_bound`.
    pub p_bound: f64,
    /// Diagonal of the weight `Q` on `eta - eta_f`.
    pub q: [f64; 2],
    /// Target sequence `(xi_f, eta_f)_1..m`, one per interval, cycled.
    pub targets: Vec<Target>,
    /// Tracking stiffness `kp` (1/s^2).
    pub kp: f64,
    /// Tracking damping `kd` (1/s).
    pub kd: f64,
    /// RK4 steps of each prediction over `tau_c`.
    pub prediction_steps: usize,
    /// Most optimiser iterations per decision.
    pub max_iterations: usize,
    /// Stroke limit the predicted `s_ref` must respect (m).
    pub slide_limit: f64,
    /// Force limit the predicted force must respect, and the saturation of `F` (N).
    pub force_limit: f64,
    /// Room kept between the predicted stroke and `slide_limit` for tracking error (m).
    pub stroke_margin: f64,
}

impl Default for NmpcConfig {
    fn default() -> Self {
        Self {
            tau_c: 0.5,
            n_params: 1,
            p_bound: 0.3,
            q: [1.0, 0.1],
            targets: vec![Target::ORIGIN],
            kp: 400.0,
            kd: 40.0,
            prediction_steps: 40,
            max_iterations: 30,
            slide_limit: 0.15,
            force_limit: 10.0,
            stroke_margin: 0.005,
        }
    }
}

/// How a decision's optimisation ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SolveStatus {
    /// The step or the projected gradient fell below tolerance.
    Converged,
    /// No damped step decreased the cost further (a minimiser to working precision).
    Stalled,
    /// `max_iterations` was reached.
    MaxIterations,
}

/// What one decision did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DecisionReport {
    /// The chosen parameters `p_k` (entries past `n_params` are zero).
    pub p: [f64; MAX_PARAMS],
    /// Number of parameters in use.
    pub n_params: usize,
    /// Cost `||F - eta_f||^2_Q` plus constraint penalty at `p_k`.
    pub cost: f64,
    /// Optimiser iterations.
    pub iterations: usize,
    /// Predictions evaluated.
    pub evaluations: usize,
    /// How the optimisation ended.
    pub status: SolveStatus,
    /// Predicted `eta(t_{k+1})`.
    pub predicted_eta: [f64; 2],
    /// Index of the target aimed at.
    pub target: usize,
    /// Largest predicted `|s_ref|` (m).
    pub max_abs_s_pred: f64,
    /// Largest predicted `|F|` (N).
    pub max_abs_force_pred: f64,
    /// Wall time of the decision (microseconds).
    pub solve_us: f64,
}

/// A prediction over one interval and its derivatives with respect to `p`.
#[derive(Clone, Copy, Debug)]
pub struct Prediction {
    /// Predicted `eta(t_{k+1})`.
    pub eta: Vec2,
    /// `d eta(t_{k+1}) / dp` (columns past `n_params` are zero).
    pub sensitivity: SMatrix<f64, 2, MAX_PARAMS>,
    /// Total cost (tracking of `eta_f` plus constraint penalties).
    pub cost: f64,
    /// The constraint penalties' part of the cost (0 when no limit is violated).
    pub penalty: f64,
    /// Gradient of the cost.
    pub grad: Vec3,
    /// Gauss-Newton approximation of the cost's Hessian.
    pub hess: Mat3,
    /// Largest `|s_ref|` along the prediction.
    pub max_abs_s: f64,
    /// Largest `|F|` along the prediction.
    pub max_abs_force: f64,
}

/// What one optimiser stage ended with.
struct StageResult {
    p: [f64; MAX_PARAMS],
    prediction: Prediction,
    status: SolveStatus,
    iterations: usize,
    evaluations: usize,
}

/// The limit residuals accumulated along one prediction.
struct LimitResiduals {
    penalty: f64,
    grad: Vec3,
    hess: Mat3,
    max_abs_s: f64,
    max_abs_force: f64,
}

impl LimitResiduals {
    fn new() -> Self {
        Self {
            penalty: 0.0,
            grad: Vec3::zeros(),
            hess: Mat3::zeros(),
            max_abs_s: 0.0,
            max_abs_force: 0.0,
        }
    }
}

/// The plan in force between two decisions.
#[derive(Clone, Copy, Debug)]
struct Plan {
    t0: f64,
    xi0: Vec2,
    xi_f: Vec2,
    p: [f64; MAX_PARAMS],
}

/// The low-dimensional NMPC over a controller model `M`.
pub struct Nmpc<M: UnderactuatedSystem> {
    /// The controller's own model of the plant.
    pub model: M,
    /// The trajectory family.
    pub family: Box<dyn TrajectoryFamily>,
    /// Settings.
    pub config: NmpcConfig,
    plan: Plan,
    decisions: u64,
    warm: [f64; MAX_PARAMS],
}

impl<M: UnderactuatedSystem> Nmpc<M> {
    /// A controller over `model` with `family` and `config` (validated by the preset layer).
    pub fn new(model: M, family: Box<dyn TrajectoryFamily>, config: NmpcConfig) -> Self {
        Self {
            model,
            family,
            config,
            plan: Plan {
                t0: 0.0,
                xi0: Vec2::zeros(),
                xi_f: Vec2::zeros(),
                p: [0.0; MAX_PARAMS],
            },
            decisions: 0,
            warm: [0.0; MAX_PARAMS],
        }
    }

    /// Number of decisions taken so far.
    pub fn decisions(&self) -> u64 {
        self.decisions
    }

    /// The target the next decision aims at.
    pub fn next_target(&self) -> usize {
        (self.decisions % self.config.targets.len() as u64) as usize
    }

    /// Predict `eta(t + tau_c)` and its sensitivities from state `x` for parameters `p`,
    /// with the cost for `target`. Allocates nothing.
    pub fn predict(&self, x: &State, target: &Target, p: &[f64]) -> Prediction {
        self.predict_weighted(x, target, p, 1.0)
    }

    /// [`Self::predict`] with the constraint weights scaled by `weight` (penalty continuation).
    fn predict_weighted(&self, x: &State, target: &Target, p: &[f64], weight: f64) -> Prediction {
        // The augmented state is sized to np so no lane of the RK4 is wasted.
        match self.family.n_params() {
            1 => self.predict_sized::<4>(x, target, p, weight),
            2 => self.predict_sized::<6>(x, target, p, weight),
            _ => self.predict_sized::<8>(x, target, p, weight),
        }
    }

    /// The prediction with an augmented state of `NA = 2 + 2 np` entries:
    /// `(theta, theta', d theta/dp_1..np, d theta'/dp_1..np)`.
    fn predict_sized<const NA: usize>(
        &self,
        x: &State,
        target: &Target,
        p: &[f64],
        weight: f64,
    ) -> Prediction {
        let cfg = &self.config;
        let np = self.family.n_params();
        let n = cfg.prediction_steps.max(1);
        let h = cfg.tau_c / n as f64;
        let (xi0, xi_f) = (xi(x), target.xi());
        let stroke = cfg.slide_limit - cfg.stroke_margin;

        let mut y = SVector::<f64, NA>::zeros();
        y[0] = x[2];
        y[1] = x[3];

        let mut lim = LimitResiduals::new();

        let mut dref = [RefPoint::default(); MAX_PARAMS];
        let eval_ref = |tau: f64, d: &mut [RefPoint; MAX_PARAMS]| {
            self.family
                .eval_with_sensitivity(&xi0, &xi_f, &p[..np], cfg.tau_c, tau, d)
        };
        let mut r0 = eval_ref(0.0, &mut dref);
        let mut d0 = dref;

        for i in 0..n {
            let tau = i as f64 * h;
            let mut dmid = [RefPoint::default(); MAX_PARAMS];
            let rmid = eval_ref(tau + 0.5 * h, &mut dmid);
            let mut d1 = [RefPoint::default(); MAX_PARAMS];
            let r1 = eval_ref(tau + h, &mut d1);

            let y_node = y;
            let mut u_node = 0.0;
            let mut stage = 0usize;
            y = rk4_step(&y, h, |ys| {
                let (r, d) = match stage {
                    0 => (&r0, &d0),
                    1 | 2 => (&rmid, &dmid),
                    _ => (&r1, &d1),
                };
                let xs = State::new(r.pos, r.vel, ys[0], ys[1]);
                // Stage 1 sits on the node: take the input there from the same evaluation.
                let (z, j) = if stage == 0 {
                    let (z, j, u) = self.model.unactuated_jacobian_and_input(&xs, r.acc);
                    u_node = u;
                    (z, j)
                } else {
                    self.model.unactuated_acceleration_jacobian(&xs, r.acc)
                };
                stage += 1;
                let mut dy = SVector::<f64, NA>::zeros();
                dy[0] = ys[1];
                dy[1] = z;
                for k in 0..np {
                    dy[2 + k] = ys[2 + np + k];
                    dy[2 + np + k] = j[2] * ys[2 + k]
                        + j[3] * ys[2 + np + k]
                        + j[0] * d[k].pos
                        + j[1] * d[k].vel
                        + j[4] * d[k].acc;
                }
                dy
            });
            // Constraints at the node that started this step.
            self.constrain(&mut lim, (&r0, &d0, &y_node, u_node), np, (stroke, weight));
            r0 = r1;
            d0 = d1;
        }
        let (_, _, u_end) = self
            .model
            .unactuated_jacobian_and_input(&State::new(r0.pos, r0.vel, y[0], y[1]), r0.acc);
        self.constrain(&mut lim, (&r0, &d0, &y, u_end), np, (stroke, weight));

        let eta_end = Vec2::new(y[0], y[1]);
        let mut sens = SMatrix::<f64, 2, MAX_PARAMS>::zeros();
        for k in 0..np {
            sens[(0, k)] = y[2 + k];
            sens[(1, k)] = y[2 + np + k];
        }
        let r = eta_end - target.eta();
        let (q0, q1) = (cfg.q[0], cfg.q[1]);
        let LimitResiduals {
            penalty,
            mut grad,
            mut hess,
            max_abs_s,
            max_abs_force,
        } = lim;
        let cost = q0 * r[0] * r[0] + q1 * r[1] * r[1] + penalty;
        for a in 0..np {
            grad[a] += 2.0 * (q0 * r[0] * sens[(0, a)] + q1 * r[1] * sens[(1, a)]);
            for b in 0..np {
                hess[(a, b)] +=
                    2.0 * (q0 * sens[(0, a)] * sens[(0, b)] + q1 * sens[(1, a)] * sens[(1, b)]);
            }
        }
        Prediction {
            eta: eta_end,
            sensitivity: sens,
            cost,
            penalty,
            grad,
            hess,
            max_abs_s,
            max_abs_force,
        }
    }

    /// Add the stroke and force residuals of one node `(s_ref, d s_ref / dp, y, F)` of
    /// the prediction.
    #[inline]
    fn constrain<const NA: usize>(
        &self,
        lim: &mut LimitResiduals,
        (r, d, y, force): (&RefPoint, &[RefPoint; MAX_PARAMS], &SVector<f64, NA>, f64),
        np: usize,
        (stroke, weight): (f64, f64),
    ) {
        let LimitResiduals {
            penalty,
            grad,
            hess,
            max_abs_s,
            max_abs_force,
        } = lim;
        *max_abs_s = max_abs_s.max(r.pos.abs());
        let excess = r.pos.abs() - stroke;
        if excess > 0.0 {
            let sign = r.pos.signum();
            let w = STROKE_WEIGHT * weight;
            *penalty += w * w * excess * excess;
            for a in 0..np {
                let ga = w * sign * d[a].pos;
                grad[a] += 2.0 * w * excess * ga;
                for b in 0..np {
                    hess[(a, b)] += 2.0 * ga * w * sign * d[b].pos;
                }
            }
        }
        let x = State::new(r.pos, r.vel, y[0], y[1]);
        *max_abs_force = max_abs_force.max(force.abs());
        let excess = force.abs() - self.config.force_limit;
        if excess > 0.0 {
            // Rare: the force's gradient by central differences on the model.
            let sign = force.signum();
            let w = FORCE_WEIGHT * weight;
            *penalty += w * w * excess * excess;
            let mut dpsi = [0.0; 5];
            for (i, dd) in dpsi.iter_mut().enumerate() {
                let hh = 1e-6 * (1.0 + if i < 4 { x[i].abs() } else { r.acc.abs() });
                let (mut xp, mut xm, mut vp, mut vm) = (x, x, r.acc, r.acc);
                if i < 4 {
                    xp[i] += hh;
                    xm[i] -= hh;
                } else {
                    vp += hh;
                    vm -= hh;
                }
                *dd = (self.model.pfl_input(&xp, vp) - self.model.pfl_input(&xm, vm)) / (2.0 * hh);
            }
            let mut g = [0.0; MAX_PARAMS];
            for (a, ga) in g.iter_mut().enumerate().take(np) {
                *ga = w
                    * sign
                    * (dpsi[0] * d[a].pos
                        + dpsi[1] * d[a].vel
                        + dpsi[2] * y[2 + a]
                        + dpsi[3] * y[2 + np + a]
                        + dpsi[4] * d[a].acc);
            }
            for a in 0..np {
                grad[a] += 2.0 * w * excess * g[a];
                for b in 0..np {
                    hess[(a, b)] += 2.0 * g[a] * g[b];
                }
            }
        }
    }

    /// Solve for `p` from state `x` towards `target`, starting from `warm`.
    ///
    /// The constraint penalties are raised in stages (x1e-3, x1e-2, x1e-1, x1) from the
    /// previous stage's solution, so the iterate follows the floor of the valley the
    /// limits make instead of sticking to a steep wall; a stage whose solution violates
    /// no limit is final, so unconstrained decisions pay for one stage only.
    pub fn optimize(&self, x: &State, target: &Target, warm: &[f64]) -> DecisionReport {
        let np = self.family.n_params();
        let bound = self.config.p_bound;
        let mut p = [0.0; MAX_PARAMS];
        for k in 0..np {
            p[k] = warm.get(k).copied().unwrap_or(0.0).clamp(-bound, bound);
        }
        let (mut evaluations, mut iterations) = (0, 0);
        let mut result = None;
        for weight in [1e-3, 1e-2, 1e-1, 1.0] {
            let start = self.predict_weighted(x, target, &p[..np], weight);
            let stage = self.solve_stage(x, target, p, start, weight);
            p = stage.p;
            iterations += stage.iterations;
            evaluations += stage.evaluations + 1;
            // Without violation the weight does not matter: this is the final answer.
            if weight == 1.0 || stage.prediction.penalty == 0.0 {
                result = Some((stage.prediction, stage.status));
                break;
            }
        }
        let (final_pred, status) = result.expect("the last stage always ends the loop");
        DecisionReport {
            p,
            n_params: np,
            cost: final_pred.cost,
            iterations,
            evaluations,
            status,
            predicted_eta: [final_pred.eta[0], final_pred.eta[1]],
            target: 0,
            max_abs_s_pred: final_pred.max_abs_s,
            max_abs_force_pred: final_pred.max_abs_force,
            solve_us: 0.0,
        }
    }

    /// One projected Levenberg-Marquardt solve at a fixed penalty weight.
    fn solve_stage(
        &self,
        x: &State,
        target: &Target,
        mut p: [f64; MAX_PARAMS],
        mut cur: Prediction,
        weight: f64,
    ) -> StageResult {
        let np = self.family.n_params();
        if np == 1 {
            return self.solve_scalar(x, target, p, cur, weight);
        }
        let bound = self.config.p_bound;
        let mut evaluations = 0;
        let mut iterations = 0;
        let mut lambda = 1e-6;
        let mut status = SolveStatus::MaxIterations;
        while iterations < self.config.max_iterations {
            iterations += 1;
            // Active set: a bound is held when the gradient pushes outward.
            let mut free = [false; MAX_PARAMS];
            let mut pg: f64 = 0.0;
            for k in 0..np {
                let at_lo = p[k] <= -bound && cur.grad[k] > 0.0;
                let at_hi = p[k] >= bound && cur.grad[k] < 0.0;
                free[k] = !(at_lo || at_hi);
                if free[k] {
                    pg = pg.max(cur.grad[k].abs());
                }
            }
            if pg <= 1e-15 || cur.cost <= 1e-30 {
                status = SolveStatus::Converged;
                break;
            }
            let mut accepted = None;
            while lambda <= 1e10 {
                let mut a = Mat3::identity();
                let mut g = Vec3::zeros();
                for i in 0..np {
                    if !free[i] {
                        continue;
                    }
                    g[i] = cur.grad[i];
                    for j in 0..np {
                        if free[j] {
                            a[(i, j)] = cur.hess[(i, j)];
                        }
                    }
                    a[(i, i)] = cur.hess[(i, i)] * (1.0 + lambda) + 1e-12 * (1.0 + lambda);
                }
                let Some(chol) = a.cholesky() else {
                    lambda *= 10.0;
                    continue;
                };
                let step = chol.solve(&(-g));
                let p_size = (0..np).map(|k| p[k].abs()).fold(0.0, f64::max);
                if lambda <= 1e-6 && step.amax() <= STEP_RTOL * p_size + STEP_ATOL {
                    // An undamped step below tolerance: p is the minimiser to within it.
                    status = SolveStatus::Converged;
                    break;
                }
                let mut trial = p;
                for k in 0..np {
                    trial[k] = (p[k] + step[k]).clamp(-bound, bound);
                }
                let next = self.predict_weighted(x, target, &trial[..np], weight);
                evaluations += 1;
                if next.cost < cur.cost {
                    lambda = (lambda * 0.2).max(1e-9);
                    accepted = Some((trial, next));
                    break;
                }
                lambda *= 10.0;
            }
            if status == SolveStatus::Converged {
                break;
            }
            let Some((trial, next)) = accepted else {
                status = SolveStatus::Stalled;
                break;
            };
            let moved = (0..np).map(|k| (trial[k] - p[k]).abs()).fold(0.0, f64::max);
            let decrease = cur.cost - next.cost;
            p = trial;
            cur = next;
            let p_size = (0..np).map(|k| p[k].abs()).fold(0.0, f64::max);
            if moved <= STEP_RTOL * p_size + STEP_ATOL || decrease <= 1e-15 * cur.cost {
                status = SolveStatus::Converged;
                break;
            }
        }
        StageResult {
            p,
            prediction: cur,
            status,
            iterations,
            evaluations,
        }
    }

    /// The `np = 1` solve: a safeguarded secant method on `J'(p) = 0`, whose first step is
    /// Gauss-Newton, kept inside a bracket that always holds a minimiser of `J` on the
    /// interval (`J' < 0` at its left end, `> 0` at its right end), bisecting whenever
    /// the secant step would leave it. Converges superlinearly.
    fn solve_scalar(
        &self,
        x: &State,
        target: &Target,
        mut p: [f64; MAX_PARAMS],
        mut cur: Prediction,
        weight: f64,
    ) -> StageResult {
        let bound = self.config.p_bound;
        let (mut left, mut right) = (-bound, bound);
        let mut prev: Option<(f64, f64)> = None;
        let mut evaluations = 0;
        let mut iterations = 0;
        let mut status = SolveStatus::MaxIterations;
        while iterations < self.config.max_iterations {
            let g = cur.grad[0];
            if g == 0.0 || (p[0] <= -bound && g > 0.0) || (p[0] >= bound && g < 0.0) {
                status = SolveStatus::Converged;
                break;
            }
            if g < 0.0 {
                left = p[0];
            } else {
                right = p[0];
            }
            if right - left <= scalar_rtol(&cur) * p[0].abs() + STEP_ATOL {
                status = SolveStatus::Converged;
                break;
            }
            iterations += 1;
            let curvature = match prev {
                Some((pp, gp)) if pp != p[0] && (g - gp) / (p[0] - pp) > 0.0 => {
                    (g - gp) / (p[0] - pp)
                }
                _ => cur.hess[(0, 0)],
            };
            let mut trial = if curvature > 0.0 {
                p[0] - g / curvature
            } else {
                f64::NAN
            };
            if !(trial > left && trial < right) {
                trial = 0.5 * (left + right);
            } else if (trial - p[0]).abs() <= scalar_rtol(&cur) * p[0].abs() + STEP_ATOL {
                // The next step is below tolerance: p is the minimiser to within it.
                status = SolveStatus::Converged;
                break;
            }
            let next = self.predict_weighted(x, target, &[trial], weight);
            evaluations += 1;
            let moved = (trial - p[0]).abs();
            prev = Some((p[0], g));
            p[0] = trial;
            cur = next;
            if moved <= scalar_rtol(&cur) * p[0].abs() + STEP_ATOL {
                status = SolveStatus::Converged;
                break;
            }
        }
        StageResult {
            p,
            prediction: cur,
            status,
            iterations,
            evaluations,
        }
    }

    /// Take the decision at `t_k = t` from the measured state `x` and start tracking it.
    pub fn decide(&mut self, x: &State, t: f64) -> DecisionReport {
        let start = Instant::now();
        let target_index = self.next_target();
        let target = self.config.targets[target_index];
        let mut report = self.optimize(x, &target, &self.warm);
        report.target = target_index;
        report.solve_us = start.elapsed().as_secs_f64() * 1e6;
        self.warm = report.p;
        self.plan = Plan {
            t0: t,
            xi0: xi(x),
            xi_f: target.xi(),
            p: report.p,
        };
        self.decisions += 1;
        report
    }

    /// The reference in force at time `t` (held at its end past `t_k + tau_c`).
    pub fn reference(&self, t: f64) -> RefPoint {
        let np = self.family.n_params();
        let tau = (t - self.plan.t0).clamp(0.0, self.config.tau_c);
        self.family.eval(
            &self.plan.xi0,
            &self.plan.xi_f,
            &self.plan.p[..np],
            self.config.tau_c,
            tau,
        )
    }

    /// Tracking force at `t` for the measured state `x`, saturated at `force_limit`.
    pub fn force(&self, x: &State, t: f64) -> f64 {
        let r = self.reference(t);
        let v = r.acc + self.config.kd * (r.vel - x[1]) + self.config.kp * (r.pos - x[0]);
        let f = self.model.pfl_input(x, v);
        let lim = self.config.force_limit;
        if f.is_finite() {
            f.clamp(-lim, lim)
        } else {
            0.0
        }
    }
}
