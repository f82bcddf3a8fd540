//! The decision's optimisation over the box `|p_i| <= p_bound`: penalty continuation
//! over stages, and in each stage a safeguarded secant method (`np = 1`) or projected
//! Levenberg-Marquardt with an active set (`np >= 2`). Each iteration costs one
//! prediction; the result carries its status, iterations and predictions.

use super::prediction::{PMat, PVec};
use super::{DecisionReport, Iterate, Nmpc, Prediction, SolveStatus};
use crate::control::Target;
use crate::family::MAX_PARAMS;
use crate::model::{Model, State, MAX_ETA};
#[allow(unused_imports)]
use crate::prelude::*;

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
/// A last Gauss-Newton step this small (relative to `|p|`) is taken without predicting
/// its end: near the solution the step's own error is of its size squared, far below
/// the tolerance, so a prediction would only confirm it. Levenberg-Marquardt uses the
/// square root of its tolerance; the scalar method, on a cost whose Gauss-Newton
/// curvature is not exact, a tenth of that of its own.
const FREE_STEP: f64 = 3e-4;
/// The trust radius a Levenberg-Marquardt stage starts with, relative to `p_bound`.
const TRUST_START: f64 = 0.1;
/// Penalty share of the cost below which a limit barely binds: the continuation jumps
/// to the final weight, and a step models the limit one-sided.
const SKIP_SHARE: f64 = 1e-2;
/// The least Levenberg-Marquardt damping (a step at it counts as undamped).
const LAMBDA_MIN: f64 = 1e-10;
/// Damping beyond which the stage gives up (the step is then vanishingly short).
const LAMBDA_MAX: f64 = 1e10;
/// The scalar method's [`FREE_STEP`].
const FREE_STEP_SCALAR: f64 = 1e-3;

/// Take the Gauss-Newton step `delta` from the prediction `cur` without predicting its
/// end: the cost, gradient and `eta` become the local model's.
fn take_free_step(cur: &mut Prediction, delta: &PVec, np: usize) {
    let mut hd = PVec::zeros();
    for a in 0..np {
        for b in 0..np {
            hd[a] += cur.hess[(a, b)] * delta[b];
        }
    }
    let mut change = 0.0;
    for a in 0..np {
        change += cur.grad[a] * delta[a] + 0.5 * delta[a] * hd[a];
        cur.grad[a] += hd[a];
    }
    cur.cost = (cur.cost + change).max(0.0);
    for k in 0..np {
        cur.eta += cur.sensitivity.column(k) * delta[k];
    }
}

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

/// Where a decision's predictions are recorded (nowhere in a simulation's decisions:
/// the inspector's alone pay for the list).
pub(super) struct Trace<'a>(pub Option<&'a mut dyn FnMut(Iterate)>);

impl Trace<'_> {
    /// Record the prediction at `p` made at penalty weight `weight`, its cost and penalty
    /// restated at the final weight (every penalty term scales by the weight squared).
    #[inline]
    fn record(&mut self, p: &[f64], pred: &Prediction, weight: f64) {
        if let Some(record) = self.0.as_deref_mut() {
            let mut at = [0.0; MAX_PARAMS];
            at[..p.len()].copy_from_slice(p);
            let penalty = pred.penalty / (weight * weight);
            record(Iterate {
                p: at,
                cost: pred.cost - pred.penalty + penalty,
                penalty,
                weight,
            });
        }
    }
}

impl<M: Model> Nmpc<M> {
    /// A prediction of the optimiser's, recorded in `trace`.
    #[inline]
    fn predict_logged(
        &self,
        x: &State,
        target: &Target,
        p: &[f64],
        weight: f64,
        trace: &mut Trace<'_>,
    ) -> Prediction {
        let pred = self.predict_weighted(x, target, p, weight);
        trace.record(p, &pred, weight);
        pred
    }

    /// Solve for `p` from state `x` towards `target`, starting from `warm`.
    ///
    /// The constraint penalties are raised in stages (x1e-3, x1e-2, x1e-1, x1) from the
    /// previous stage's solution, so the iterate follows the floor of the valley the
    /// limits make instead of sticking to a steep wall; a stage whose solution violates
    /// no limit is final, so unconstrained decisions pay for one stage only. If no
    /// finite prediction can be had (from the warm start or from `p = 0`), the report's
    /// status is [`SolveStatus::NotFinite`].
    pub fn optimize(&self, x: &State, target: &Target, warm: &[f64]) -> DecisionReport {
        self.optimize_full(x, target, warm, false, &mut Trace(None))
            .0
    }

    /// [`Self::optimize`], with the prediction the answer rests on. With `on_limit` (the
    /// start is a model's minimiser on a limit) and a start just past the limit, the
    /// start is on the floor of the valley the limits make: one solve at the final
    /// weight comes first, and the staged solve only if that one ends on a violated
    /// limit without converging (the better answer is kept). A start inside the limits
    /// is staged: at the final weight its first step would hit a wall it cannot slide
    /// along (on the ECP 505 with a 2 N limit, 11 and 15 predictions instead of 6 and 8).
    pub(super) fn optimize_full(
        &self,
        x: &State,
        target: &Target,
        warm: &[f64],
        on_limit: bool,
        trace: &mut Trace<'_>,
    ) -> (DecisionReport, Prediction) {
        let np = self.family.n_params();
        let bound = self.config.p_bound;
        let mut p = [0.0; MAX_PARAMS];
        for k in 0..np {
            p[k] = warm.get(k).copied().unwrap_or(0.0).clamp(-bound, bound);
        }
        let (mut evaluations, mut iterations) = (1, 0);
        let mut first = self.predict_logged(x, target, &p[..np], 1.0, trace);
        if !first.cost.is_finite() && p.iter().any(|v| *v != 0.0) {
            p = [0.0; MAX_PARAMS];
            first = self.predict_logged(x, target, &p[..np], 1.0, trace);
            evaluations += 1;
        }
        if !first.cost.is_finite() {
            return self.report(p, first, SolveStatus::NotFinite, 0, evaluations);
        }
        let mut direct = None;
        if on_limit && first.penalty > 0.0 {
            let stage = self.solve_stage(x, target, p, first, 1.0, trace);
            iterations += stage.iterations;
            evaluations += stage.evaluations;
            if stage.status == SolveStatus::Converged || stage.prediction.penalty == 0.0 {
                return self.report(
                    stage.p,
                    stage.prediction,
                    stage.status,
                    iterations,
                    evaluations,
                );
            }
            direct = Some(stage);
        }
        // The staged solve; the first prediction, re-weighted exactly, starts it.
        let mut carried = (first, 1.0);
        let mut weight = 1e-3;
        let staged = loop {
            let start = carried.0.reweighted(weight / carried.1);
            let stage = self.solve_stage(x, target, p, start, weight, trace);
            p = stage.p;
            iterations += stage.iterations;
            evaluations += stage.evaluations;
            // Without violation the weight does not matter: this is the final answer.
            if weight == 1.0 || stage.prediction.penalty == 0.0 {
                break stage;
            }
            carried = (stage.prediction, weight);
            // A limit that barely binds (its penalty a small share of the cost) moves the
            // answer little as its weight rises: go straight to the final weight.
            weight = if stage.prediction.penalty <= SKIP_SHARE * stage.prediction.cost {
                1.0
            } else {
                (weight * 10.0).min(1.0)
            };
        };
        let best = match direct {
            Some(d) if d.prediction.cost < staged.prediction.cost => d,
            _ => staged,
        };
        self.report(
            best.p,
            best.prediction,
            best.status,
            iterations,
            evaluations,
        )
    }

    /// The decision's report on its answer `p` and the prediction there.
    fn report(
        &self,
        p: [f64; MAX_PARAMS],
        pred: Prediction,
        status: SolveStatus,
        iterations: usize,
        evaluations: usize,
    ) -> (DecisionReport, Prediction) {
        let np = self.family.n_params();
        let mut predicted_eta = [0.0; MAX_ETA];
        predicted_eta.copy_from_slice(pred.eta.as_slice());
        let report = DecisionReport {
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
        };
        (report, pred)
    }

    /// One projected Levenberg-Marquardt solve at a fixed penalty weight.
    fn solve_stage(
        &self,
        x: &State,
        target: &Target,
        mut p: [f64; MAX_PARAMS],
        mut cur: Prediction,
        weight: f64,
        trace: &mut Trace<'_>,
    ) -> StageResult {
        let np = self.family.n_params();
        if np == 1 {
            return self.solve_scalar(x, target, p, cur, weight, trace);
        }
        let bound = self.config.p_bound;
        let mut evaluations = 0;
        let mut iterations = 0;
        // A trust region on the step (max-norm, in p): each iteration takes the least
        // damping (Marquardt's, on the diagonal) whose step fits in the radius, found by
        // Cholesky solves alone, so no prediction is spent on a step known to be too
        // long. The radius grows when the Gauss-Newton model predicted the decrease well
        // and shrinks when it did not.
        let mut radius = TRUST_START * bound;
        // The limit residual's linearisation `(J, p_t, r_t)` from the last trial that
        // entered a limit from outside (see `damped_step`).
        let mut wall: Option<(PVec, [f64; MAX_PARAMS], f64)> = None;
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
            let p_size = (0..np).map(|k| p[k].abs()).fold(0.0, f64::max);
            // The wall's residual here (it only stands in for a penalty `cur` lacks).
            let mut wall_here = match wall {
                Some((j, pt, rt)) if cur.penalty == 0.0 => {
                    let r0 = rt + (0..np).map(|k| j[k] * (p[k] - pt[k])).sum::<f64>();
                    Some((j, r0.min(0.0)))
                }
                _ => None,
            };
            // A limit that barely binds (its penalty a small share of the cost) enters the
            // model one-sided, pooled into one residual like the wall: its Gauss-Newton
            // term would hold the step to the limit from both sides, and on an
            // ill-conditioned problem (the double cart-pole) bar the step that leaves it.
            let mut model_at = cur;
            if cur.penalty > 0.0 && cur.penalty <= SKIP_SHARE * cur.cost {
                let r = cur.penalty.sqrt();
                model_at.grad -= cur.penalty_grad;
                model_at.hess -= cur.penalty_hess;
                wall_here = Some((cur.penalty_grad / (2.0 * r), r));
            }
            let mut accepted = None;
            let mut lambda = LAMBDA_MIN;
            while lambda <= LAMBDA_MAX {
                let Some((step, model)) = self.damped_step(&model_at, &free, lambda, wall_here)
                else {
                    lambda *= 10.0;
                    continue;
                };
                if lambda == LAMBDA_MIN {
                    if step.amax() <= STEP_RTOL * p_size + STEP_ATOL {
                        // An undamped step below tolerance: p is the minimiser to within it.
                        status = SolveStatus::Converged;
                        break;
                    }
                    // A penalty's Gauss-Newton model is as exact as the tracking
                    // part's on the limits' current pieces: the free step holds there too.
                    let inside = (0..np).all(|k| (p[k] + step[k]).abs() <= bound);
                    if inside && step.amax() <= FREE_STEP * p_size {
                        for k in 0..np {
                            p[k] += step[k];
                        }
                        take_free_step(&mut cur, &step, np);
                        status = SolveStatus::Converged;
                        break;
                    }
                }
                if step.amax() > radius && lambda < LAMBDA_MAX {
                    lambda *= 10.0;
                    continue;
                }
                let mut trial = p;
                for k in 0..np {
                    trial[k] = (p[k] + step[k]).clamp(-bound, bound);
                }
                let next = self.predict_logged(x, target, &trial[..np], weight, trace);
                evaluations += 1;
                if cur.penalty == 0.0 && next.penalty > 0.0 && next.penalty.is_finite() {
                    // Pool the trial's residuals into one: r = sqrt(penalty), J = grad / 2r.
                    let rt = next.penalty.sqrt();
                    wall = Some((next.penalty_grad / (2.0 * rt), trial, rt));
                }
                // A non-finite cost never compares below: the step is refused.
                if next.cost < cur.cost {
                    let rho = (cur.cost - next.cost) / model.max(f64::MIN_POSITIVE);
                    if rho >= 0.5 {
                        radius = (2.0 * radius.max(step.amax())).min(2.0 * bound);
                    } else if rho < 0.25 {
                        radius = 0.5 * step.amax();
                    }
                    accepted = Some((trial, next));
                    break;
                }
                radius = 0.5 * step.amax();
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

    /// The Levenberg-Marquardt step on the free parameters at damping `lambda`, with the
    /// decrease the local model predicts for it; `None` if the system is singular.
    ///
    /// `wall`, when given, is a limit residual `r(p + s) ~ r0 + J s`: learned from a
    /// trial that entered the limit (`r0 <= 0`), or the pooled residual of a limit that
    /// barely binds at `cur` (`r0 > 0`; `cur` then holds the tracking part alone). The
    /// model then adds `max(0, r0 + J s)^2`, so the step stops at the limit instead of
    /// being refused there again and again. The model is a convex piecewise quadratic, minimised
    /// exactly: the free step if it respects the wall, else the step with the residual
    /// active if that one lies beyond it, else the free step projected onto it.
    fn damped_step(
        &self,
        cur: &Prediction,
        free: &[bool; MAX_PARAMS],
        lambda: f64,
        wall: Option<(PVec, f64)>,
    ) -> Option<(PVec, f64)> {
        let np = self.family.n_params();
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
        let chol = a.cholesky()?;
        let mut step = chol.solve(&(-g));
        let mut wall_term = 0.0;
        if let Some((mut j, r0)) = wall {
            for i in 0..np {
                if !free[i] {
                    j[i] = 0.0;
                }
            }
            let r_free = r0 + j.dot(&step);
            let aj = chol.solve(&j);
            let jaj = j.dot(&aj);
            if r_free > 0.0 && jaj > 0.0 {
                // Active: (A + 2 J J') s = -(g + 2 r0 J), by Sherman-Morrison from the
                // free step; its residual is r_free / (1 + 2 J'A^-1 J).
                let active = step - aj * (2.0 * r_free / (1.0 + 2.0 * jaj));
                let r_active = r0 + j.dot(&active);
                if r_active >= 0.0 {
                    step = active;
                    wall_term = r_active * r_active;
                } else {
                    // The minimiser sits on the wall: project the free step onto it.
                    step -= aj * (r_free / jaj);
                }
            }
        }
        let mut model = wall.map_or(0.0, |(_, r0)| r0.max(0.0).powi(2)) - wall_term;
        for i in 0..np {
            let mut hs = 0.0;
            for j in 0..np {
                hs += cur.hess[(i, j)] * step[j];
            }
            model -= g[i] * step[i] + 0.5 * step[i] * hs;
        }
        Some((step, model))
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
        trace: &mut Trace<'_>,
    ) -> StageResult {
        let bound = self.config.p_bound;
        let (mut left, mut right) = (-bound, bound);
        let mut prev: Option<(f64, f64)> = None;
        let mut evaluations = 0;
        let mut iterations = 0;
        let mut status = SolveStatus::MaxIterations;
        while iterations < self.config.max_iterations {
            let g = cur.grad[0];
            // A cost underflowing to denormals leaves `J'` no reliable sign for the bracket.
            if cur.cost <= 1e-30
                || g == 0.0
                || (p[0] <= -bound && g > 0.0)
                || (p[0] >= bound && g < 0.0)
            {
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
            } else if cur.penalty == 0.0
                && prev.is_none()
                && (trial - p[0]).abs() <= FREE_STEP_SCALAR * p[0].abs() + STEP_ATOL
            {
                // A small first Gauss-Newton step from a good start: taken unpredicted.
                let mut delta = PVec::zeros();
                delta[0] = trial - p[0];
                take_free_step(&mut cur, &delta, 1);
                p[0] = trial;
                status = SolveStatus::Converged;
                break;
            }
            let next = self.predict_logged(x, target, &[trial], weight, trace);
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
