//! The section map's linearisation at each target, for a first iterate that is nearly
//! optimal: `eta(t_{k+1}) ~ f0 + A (x - x_ref) + B p` around the state the interval
//! starts from once the sequence has settled (the previous target) and `p = 0`.
//!
//! It is computed once per setting (`A` by central differences of predictions, `B` from
//! the prediction's own sensitivities), so a decision pays nothing for it: the least-
//! squares `p` of the linear model is a few multiply-adds, and it competes with the warm
//! start by the linear model's cost, at no prediction.

use super::cache::SettingsCache;
use super::prediction::{PMat, PVec};
use super::Nmpc;
use crate::control::Target;
use crate::family::MAX_PARAMS;
use crate::model::{Eta, Model, State, MAX_ETA, STATE_LEN};
use nalgebra::SMatrix;
use std::sync::Arc;

/// Linearisations computed before, by settings.
pub(super) static CACHE: SettingsCache<Vec<Option<SectionLinear>>> = SettingsCache::new(16);

/// The section map's linearisation for one target.
#[derive(Clone, Debug, PartialEq)]
pub struct SectionLinear {
    /// The state it is taken at.
    pub x_ref: State,
    /// `eta(t_{k+1})` from `x_ref` with `p = 0`.
    pub f0: Eta,
    /// `d eta(t_{k+1}) / d x(t_k)` (columns past `2 dof` are zero).
    pub a: SMatrix<f64, MAX_ETA, STATE_LEN>,
    /// `d eta(t_{k+1}) / dp` at `p = 0`.
    pub b: SMatrix<f64, MAX_ETA, MAX_PARAMS>,
    /// The limited quantities' linearisation at every node of the prediction.
    limits: Arc<[LimitLinear]>,
}

/// The limited quantities of one node of the prediction (`q_a_ref`, `q_a_ref'`, `u`, as
/// in `LimitNode`) linearised at `x_ref` and `p = 0`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct LimitLinear {
    /// Their values there.
    value: [f64; 3],
    /// Their derivatives with respect to the state `x(t_k)`.
    dx: [[f64; STATE_LEN]; 3],
    /// Their derivatives with respect to `p`.
    dp: [[f64; MAX_PARAMS]; 3],
}

/// The state of a target: its `xi_f` and `eta_f`.
fn target_state(t: &Target) -> State {
    let mut x = State::zeros();
    x[0] = t.xi_f[0];
    x[1] = t.xi_f[1];
    for i in 0..t.n_eta {
        x[2 + i] = t.eta_f[i];
    }
    x
}

impl<M: Model> Nmpc<M> {
    /// The linearisation of every target's interval (`None` where a prediction is not
    /// finite there).
    pub(super) fn linearise_targets(&self) -> Vec<Option<SectionLinear>> {
        let targets = &self.config.targets;
        let m = targets.len();
        (0..m)
            .map(|k| {
                let from = target_state(&targets[(k + m - 1) % m]);
                self.linearise_section(&from, &targets[k])
            })
            .collect()
    }

    /// The section map's linearisation from `x_ref` towards `target`.
    fn linearise_section(&self, x_ref: &State, target: &Target) -> Option<SectionLinear> {
        let np = self.family.n_params();
        let zeros = [0.0; MAX_PARAMS];
        let (at, nodes) = self.predict_traced(x_ref, target, &zeros[..np]);
        let mut limits: Vec<LimitLinear> = nodes
            .iter()
            .map(|n| LimitLinear {
                value: n.value,
                dx: [[0.0; STATE_LEN]; 3],
                dp: n.dp,
            })
            .collect();
        let mut a = SMatrix::<f64, MAX_ETA, STATE_LEN>::zeros();
        for j in 0..2 * self.model.dof() {
            let h = 1e-6 * (1.0 + x_ref[j].abs());
            let (mut xp, mut xm) = (*x_ref, *x_ref);
            xp[j] += h;
            xm[j] -= h;
            let (fp, tp) = self.predict_traced(&xp, target, &zeros[..np]);
            let (fm, tm) = self.predict_traced(&xm, target, &zeros[..np]);
            a.set_column(j, &((fp.eta - fm.eta) / (2.0 * h)));
            for (l, (up, um)) in limits.iter_mut().zip(tp.iter().zip(&tm)) {
                for c in 0..3 {
                    l.dx[c][j] = (up.value[c] - um.value[c]) / (2.0 * h);
                }
            }
        }
        let finite = at
            .eta
            .iter()
            .chain(a.iter())
            .chain(at.sensitivity.iter())
            .chain(limits.iter().flat_map(|l| {
                l.value
                    .iter()
                    .chain(l.dx.iter().flatten())
                    .chain(l.dp.iter().flatten())
            }))
            .all(|v| v.is_finite());
        finite.then(|| SectionLinear {
            x_ref: *x_ref,
            f0: at.eta,
            a,
            b: at.sensitivity,
            limits: limits.into(),
        })
    }

    /// The first iterate of a decision from `x` towards target `index`: the minimiser
    /// over the box of a linear model of the cost, limits included. The model of
    /// `eta(t_{k+1})` is anchored at whichever of the target's linearisation point and
    /// the last decision towards that target (exact there: its prediction and
    /// sensitivities) lies nearer `x`, as measured by the `Q`-norm of `A (x - anchor)`;
    /// both share `A`. The limited quantities (`q_a_ref`, `q_a_ref'`, `u` at every node)
    /// come from the linearisation point. Without a linearisation it is the last
    /// decision's `p` (or zero).
    pub fn first_iterate(&self, x: &State, index: usize) -> FirstIterate {
        let np = self.family.n_params();
        let bound = self.config.p_bound;
        let last = self.anchors.get(index).copied().flatten();
        let mut out = FirstIterate::default();
        if let Some(a) = &last {
            out.p = a.p;
        }
        let (Some(Some(l)), Some(target)) =
            (self.linear.get(index), self.config.targets.get(index))
        else {
            return out;
        };
        let q_norm = |e: &Eta| -> f64 {
            (0..self.n_eta())
                .map(|i| self.config.q[i] * e[i] * e[i])
                .sum()
        };
        // The model eta ~ e0 + B (p - p0) around the nearer anchor.
        let (e0, b, p0) = match &last {
            Some(a) if q_norm(&(l.a * (x - a.x))) < q_norm(&(l.a * (x - l.x_ref))) => {
                (a.eta + l.a * (x - a.x), a.sensitivity, a.p)
            }
            _ => (l.f0 + l.a * (x - l.x_ref), l.b, [0.0; MAX_PARAMS]),
        };
        let model = LinearCost {
            r0: e0 - target.eta(),
            b,
            p0,
            q: self.config.q,
            n_eta: self.n_eta(),
            np,
            dx: x - l.x_ref,
            limits: &l.limits,
            bounds: self.limit_bounds(),
        };
        // The least-squares p of the tracking part alone: the answer when it leaves the
        // box and the limits alone, as it mostly does.
        let Some(step) = model.newton_step(&model.tracking_derivatives(), &[true; MAX_PARAMS])
        else {
            return out;
        };
        let mut clamped = [0.0; MAX_PARAMS];
        let mut cut = false;
        for k in 0..np {
            let v = p0[k] + step[k];
            cut |= v.abs() > bound;
            clamped[k] = v.clamp(-bound, bound);
        }
        let at_clamped = model.derivatives(&clamped);
        if !cut && at_clamped.penalty == 0.0 {
            return FirstIterate {
                p: clamped,
                on_limit: false,
            };
        }
        // Else the model's minimiser over the box: a projected Newton method on its
        // convex piecewise-quadratic cost, from the better of the clamped step and the
        // anchor's own `p` (far from the target the model is poor and `p0` often wins).
        let mut start = p0;
        for v in start.iter_mut() {
            *v = v.clamp(-bound, bound);
        }
        let at_start = model.derivatives(&start);
        let (mut p, mut cur) = if at_clamped.cost <= at_start.cost {
            (clamped, at_clamped)
        } else {
            (start, at_start)
        };
        for _ in 0..MODEL_ITERATIONS {
            let mut free = [false; MAX_PARAMS];
            for k in 0..np {
                let held =
                    (p[k] <= -bound && cur.grad[k] > 0.0) || (p[k] >= bound && cur.grad[k] < 0.0);
                free[k] = !held;
            }
            let Some(step) = model.newton_step(&cur, &free) else {
                break;
            };
            let size = (0..np).map(|k| p[k].abs()).fold(0.0, f64::max);
            if step.amax() <= 1e-12 * (1.0 + size) {
                break;
            }
            // Backtracking: the Newton step of one piece may overshoot into another.
            let mut t = 1.0;
            let mut accepted = None;
            for _ in 0..30 {
                let mut trial = p;
                for k in 0..np {
                    trial[k] = (p[k] + t * step[k]).clamp(-bound, bound);
                }
                let at = model.derivatives(&trial);
                if at.cost < cur.cost {
                    accepted = Some((trial, at));
                    break;
                }
                t *= 0.5;
            }
            let Some((trial, at)) = accepted else {
                break;
            };
            let decrease = cur.cost - at.cost;
            p = trial;
            cur = at;
            if decrease <= 1e-14 * cur.cost {
                break;
            }
        }
        if p.iter().all(|v| v.is_finite()) {
            FirstIterate {
                p,
                on_limit: cur.penalty > 0.0,
            }
        } else {
            out
        }
    }
}

/// Where a decision starts.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FirstIterate {
    /// The parameters (entries past `n_params` are zero).
    pub p: [f64; MAX_PARAMS],
    /// The linear model's minimiser lies on a limit (its penalty is positive there).
    pub on_limit: bool,
}

/// Most projected Newton iterations on the linear model's cost (each costs no
/// prediction; a handful suffice: the pieces the limits make are few).
const MODEL_ITERATIONS: usize = 20;

/// The cost of the linear model of one decision: `||r0 + B (p - p0)||^2_Q` plus the
/// limits' penalties `(w (|c + D p| - bound))^2` where positive, `c` the limited
/// quantities at `x` with `p = 0`, at the final penalty weight.
struct LinearCost<'a> {
    r0: Eta,
    b: SMatrix<f64, MAX_ETA, MAX_PARAMS>,
    p0: [f64; MAX_PARAMS],
    q: [f64; MAX_ETA],
    n_eta: usize,
    np: usize,
    /// `x - x_ref`.
    dx: State,
    limits: &'a [LimitLinear],
    bounds: [Option<(f64, f64)>; 3],
}

/// The linear model's cost at one `p`, with its gradient and (exact) Hessian.
#[derive(Clone, Copy)]
struct ModelPoint {
    cost: f64,
    grad: PVec,
    hess: PMat,
    /// The limits' part of `cost`.
    penalty: f64,
}

impl LinearCost<'_> {
    /// The tracking part's derivatives at `p0` (the limits left out).
    fn tracking_derivatives(&self) -> ModelPoint {
        let (n, np) = (self.n_eta, self.np);
        let mut hess = PMat::zeros();
        let mut grad = PVec::zeros();
        for i in 0..np {
            for j in 0..np {
                hess[(i, j)] = 2.0
                    * (0..n)
                        .map(|e| self.q[e] * self.b[(e, i)] * self.b[(e, j)])
                        .sum::<f64>();
            }
            grad[i] = 2.0
                * (0..n)
                    .map(|e| self.q[e] * self.b[(e, i)] * self.r0[e])
                    .sum::<f64>();
        }
        let cost = (0..n).map(|e| self.q[e] * self.r0[e] * self.r0[e]).sum();
        ModelPoint {
            cost,
            grad,
            hess,
            penalty: 0.0,
        }
    }

    /// The model's cost, gradient and Hessian at `p`.
    fn derivatives(&self, p: &[f64; MAX_PARAMS]) -> ModelPoint {
        let (n, np) = (self.n_eta, self.np);
        let mut e = self.r0;
        for k in 0..np {
            e += self.b.column(k) * (p[k] - self.p0[k]);
        }
        let mut out = ModelPoint {
            cost: (0..n).map(|i| self.q[i] * e[i] * e[i]).sum(),
            grad: PVec::zeros(),
            hess: PMat::zeros(),
            penalty: 0.0,
        };
        for i in 0..np {
            out.grad[i] = 2.0
                * (0..n)
                    .map(|k| self.q[k] * self.b[(k, i)] * e[k])
                    .sum::<f64>();
            for j in 0..np {
                out.hess[(i, j)] = 2.0
                    * (0..n)
                        .map(|k| self.q[k] * self.b[(k, i)] * self.b[(k, j)])
                        .sum::<f64>();
            }
        }
        for node in self.limits {
            for (c, limit) in self.bounds.iter().enumerate() {
                let Some((bound, w)) = *limit else {
                    continue;
                };
                let dp = &node.dp[c];
                let mut value = node.value[c];
                for (s, d) in self.dx.iter().zip(&node.dx[c]) {
                    value += d * s;
                }
                for k in 0..np {
                    value += dp[k] * p[k];
                }
                let excess = value.abs() - bound;
                if excess <= 0.0 {
                    continue;
                }
                let sign = value.signum();
                out.penalty += w * w * excess * excess;
                for a in 0..np {
                    out.grad[a] += 2.0 * w * w * excess * sign * dp[a];
                    for b in 0..np {
                        out.hess[(a, b)] += 2.0 * w * w * dp[a] * dp[b];
                    }
                }
            }
        }
        out.cost += out.penalty;
        out
    }

    /// The Newton step on the free parameters at `at` (a trace-relative ridge keeps the
    /// system solvable when a bump barely moves eta); `None` if it is not finite.
    fn newton_step(&self, at: &ModelPoint, free: &[bool; MAX_PARAMS]) -> Option<PVec> {
        let np = self.np;
        let mut h = PMat::identity();
        let mut g = PVec::zeros();
        let trace: f64 = (0..np).map(|i| at.hess[(i, i)]).sum();
        for i in 0..np {
            if !free[i] {
                continue;
            }
            g[i] = at.grad[i];
            for j in 0..np {
                if free[j] {
                    h[(i, j)] = at.hess[(i, j)];
                }
            }
            h[(i, i)] += 1e-12 * trace + f64::MIN_POSITIVE;
        }
        let step = h.cholesky()?.solve(&(-g));
        step.iter().all(|v| v.is_finite()).then_some(step)
    }
}

/// The last decision towards a target: where the section map is known exactly.
#[derive(Clone, Copy, Debug)]
pub(super) struct Anchor {
    /// The state it was taken from.
    pub x: State,
    /// Its answer.
    pub p: [f64; MAX_PARAMS],
    /// The predicted `eta(t_{k+1})` at that answer.
    pub eta: Eta,
    /// `d eta(t_{k+1}) / dp` there.
    pub sensitivity: SMatrix<f64, MAX_ETA, MAX_PARAMS>,
}
