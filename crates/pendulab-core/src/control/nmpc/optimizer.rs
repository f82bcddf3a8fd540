//! The decision's optimisation over the box `|p_i| <= p_bound`: penalty continuation
//! over stages, and in each stage a safeguarded secant method (`np = 1`) or projected
//! Levenberg-Marquardt with an active set (`np >= 2`). Each iteration costs one
//! prediction; the result carries its status, iterations and predictions.

use super::prediction::{PMat, PVec};
use super::{DecisionReport, Nmpc, Prediction, SolveStatus};
use crate::control::Target;
use crate::family::MAX_PARAMS;
use crate::model::{Model, State, MAX_ETA};

/// The optimiser stops when its next step is below `rtol |p| + STEP_ATOL`. The scalar
/// method (np = 1) uses `STEP_RTOL_SCALAR` on a smooth cost: `J` is then nearly quadratic
/// and an error of 1e-4 in `p` costs 1e-8 of `J`. Levenberg-Marquardt (np >= 2, whose
/// cost reaches 0 in dead-beat use) and any solve with an active limit penalty (whose
/// kinks slow convergence) use `STEP_RTOL`.
const STEP_RTOL_SCALAR: f64 = 1e-4;
/// Relative step tolerance of the general case.
const STEP_RTOL: f64 = 1e-7;
/// Absolute part of the step tolerance.
const STEP_ATOL: f64 = 1e-15;

/// The scalar method's relative step tolerance at a prediction.
#[inline]
fn scalar_rtol(pred: &Prediction) -> f64 {
    if pred.penalty > 0.0 {
        STEP_RTOL
    } else {
        STEP_RTOL_SCALAR
    }
}

/// What one optimiser stage ended with.
struct StageResult {
    p: [f64; MAX_PARAMS],
    prediction: Prediction,
    status: SolveStatus,
    iterations: usize,
    evaluations: usize,
}

impl<M: Model> Nmpc<M> {
    /// Solve for `p` from state `x` towards `target`, starting from `warm`.
    ///
    /// The constraint penalties are raised in stages (x1e-3, x1e-2, x1e-1, x1) from the
    /// previous stage's solution, so the iterate follows the floor of the valley the
    /// limits make instead of sticking to a steep wall; a stage whose solution violates
    /// no limit is final, so unconstrained decisions pay for one stage only. If no
    /// finite prediction can be had (from the warm start or from `p = 0`), the report's
    /// status is [`SolveStatus::NotFinite`].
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
            let mut start = self.predict_weighted(x, target, &p[..np], weight);
            evaluations += 1;
            if !start.cost.is_finite() && p.iter().any(|v| *v != 0.0) {
                p = [0.0; MAX_PARAMS];
                start = self.predict_weighted(x, target, &p[..np], weight);
                evaluations += 1;
            }
            if !start.cost.is_finite() {
                result = Some((start, SolveStatus::NotFinite));
                break;
            }
            let stage = self.solve_stage(x, target, p, start, weight);
            p = stage.p;
            iterations += stage.iterations;
            evaluations += stage.evaluations;
            // Without violation the weight does not matter: this is the final answer.
            if weight == 1.0 || stage.prediction.penalty == 0.0 {
                result = Some((stage.prediction, stage.status));
                break;
            }
        }
        let (pred, status) = result.expect("the last stage always ends the loop");
        let mut predicted_eta = [0.0; MAX_ETA];
        predicted_eta.copy_from_slice(pred.eta.as_slice());
        DecisionReport {
            p,
            n_params: np,
            cost: pred.cost,
            iterations,
            evaluations,
            status,
            predicted_eta,
            target: 0,
            max_abs_qa_pred: pred.max_abs_qa,
            max_abs_input_pred: pred.max_abs_input,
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
                let mut a = PMat::identity();
                let mut g = PVec::zeros();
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
                // A non-finite cost never compares below: the step is refused.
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
    /// the secant step would leave it. Converges superlinearly. A trial whose prediction
    /// is not finite shrinks the bracket from that side.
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
            if !next.cost.is_finite() {
                if trial > p[0] {
                    right = trial;
                } else {
                    left = trial;
                }
                continue;
            }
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
}
