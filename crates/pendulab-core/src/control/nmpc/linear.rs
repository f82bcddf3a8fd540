//! The section map's linearisation at each target, for a first iterate that is nearly
//! optimal: `eta(t_{k+1}) ~ f0 + A (x - x_ref) + B p` around the state the interval
//! starts from once the sequence has settled (the previous target) and `p = 0`.
//!
//! It is computed once per setting (`A` by central differences of predictions, `B` from
//! the prediction's own sensitivities), together with the limited quantities at every
//! node of the prediction, so a decision pays nothing for it: the model's minimiser with
//! the limits held is a least-squares solve, and where a limit binds a few steps of an
//! active-set method, at no prediction.

#[cfg(feature = "std")]
use super::cache::SettingsCache;
use super::prediction::{PMat, PVec};
use super::Nmpc;
use crate::control::Target;
use crate::family::MAX_PARAMS;
use crate::model::{Eta, Model, State, MAX_ETA, STATE_LEN};
#[allow(unused_imports)]
use crate::prelude::*;
use crate::store::{list_from_fn, List};
use nalgebra::SMatrix;
#[cfg(feature = "std")]
use std::sync::Arc;

/// Linearisations computed before, by settings.
#[cfg(feature = "std")]
pub(super) static CACHE: SettingsCache<List<Option<SectionLinear>>> = SettingsCache::new(16);

/// The nodes' linearisations: shared by the controllers a cache entry serves (with
/// `std`), a table of the board's region (without).
#[cfg(feature = "std")]
type Nodes = Arc<[LimitLinear]>;
#[cfg(not(feature = "std"))]
type Nodes = List<LimitLinear>;

/// `count` zero nodes, and the same to fill in.
#[cfg(feature = "std")]
fn zero_nodes(count: usize) -> Nodes {
    (0..count).map(|_| LimitLinear::ZERO).collect()
}
#[cfg(not(feature = "std"))]
fn zero_nodes(count: usize) -> Nodes {
    list_from_fn(count, |_| LimitLinear::ZERO)
}
#[cfg(feature = "std")]
fn nodes_mut(n: &mut Nodes) -> &mut [LimitLinear] {
    Arc::get_mut(n).expect("a slice just collected has no other owner")
}
#[cfg(not(feature = "std"))]
fn nodes_mut(n: &mut Nodes) -> &mut [LimitLinear] {
    n
}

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
    limits: Nodes,
    /// Per limited quantity, the largest `|value|`, `|dx_j|` and `|dp_k|` over the nodes:
    /// a bound on the quantity's model that settles most decisions without visiting
    /// every node.
    envelope: LimitLinear,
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

impl LimitLinear {
    /// All zeros.
    const ZERO: Self = Self {
        value: [0.0; 3],
        dx: [[0.0; STATE_LEN]; 3],
        dp: [[0.0; MAX_PARAMS]; 3],
    };
}

impl crate::control::NmpcConfig {
    /// Bytes one node of a target's linearisation keeps.
    pub const LINEARISATION_NODE_BYTES: usize = core::mem::size_of::<LimitLinear>();

    /// Bytes the section map's linearisations keep: a slice of `prediction_steps + 1`
    /// nodes per target (what a board's region must hold beside the rest).
    pub fn linearisation_bytes(&self) -> usize {
        self.targets.len() * self.linearisation_nodes() * Self::LINEARISATION_NODE_BYTES
    }

    /// Nodes of one target's linearisation: the prediction's `prediction_steps + 1`.
    pub fn linearisation_nodes(&self) -> usize {
        self.prediction_steps.max(1) + 1
    }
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
    pub(super) fn linearise_targets(&self) -> List<Option<SectionLinear>> {
        let targets = &self.config.targets;
        let m = targets.len();
        list_from_fn(m, |k| {
            let from = target_state(&targets[(k + m - 1) % m]);
            self.linearise_section(&from, &targets[k])
        })
    }

    /// The section map's linearisation from `x_ref` towards `target`.
    fn linearise_section(&self, x_ref: &State, target: &Target) -> Option<SectionLinear> {
        let np = self.family.n_params();
        let zeros = [0.0; MAX_PARAMS];
        // Memory is a board's (its region holds the limit cycle's two targets): the
        // nodes go straight into their slice, and the differenced predictions write their
        // values into it (the plus side, then the difference with the minus side).
        let count = self.config.linearisation_nodes();
        let mut limits = zero_nodes(count);
        let nodes = nodes_mut(&mut limits);
        let mut filled = 0;
        let at = self.predict_each(x_ref, target, &zeros[..np], &mut |n| {
            if let Some(l) = nodes.get_mut(filled) {
                l.value = n.value;
                l.dp = n.dp;
            }
            filled += 1;
        });
        debug_assert_eq!(filled, count, "a prediction has prediction_steps + 1 nodes");
        let mut a = SMatrix::<f64, MAX_ETA, STATE_LEN>::zeros();
        for j in 0..2 * self.model.dof() {
            let h = 1e-6 * (1.0 + x_ref[j].abs());
            let (mut xp, mut xm) = (*x_ref, *x_ref);
            xp[j] += h;
            xm[j] -= h;
            let mut i = 0;
            let fp = self.predict_each(&xp, target, &zeros[..np], &mut |n| {
                if let Some(l) = nodes.get_mut(i) {
                    for c in 0..3 {
                        l.dx[c][j] = n.value[c];
                    }
                }
                i += 1;
            });
            let mut i = 0;
            let fm = self.predict_each(&xm, target, &zeros[..np], &mut |n| {
                if let Some(l) = nodes.get_mut(i) {
                    for c in 0..3 {
                        l.dx[c][j] = (l.dx[c][j] - n.value[c]) / (2.0 * h);
                    }
                }
                i += 1;
            });
            a.set_column(j, &((fp.eta - fm.eta) / (2.0 * h)));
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
        let envelope = envelope(&limits);
        finite.then_some(SectionLinear {
            x_ref: *x_ref,
            f0: at.eta,
            a,
            b: at.sensitivity,
            limits,
            envelope,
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
            envelope: &l.envelope,
            bounds: self.limit_bounds(),
        };
        match model.minimise(bound) {
            Some((p, on_limit)) => FirstIterate { p, on_limit },
            None => out,
        }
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

/// Where a decision starts.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FirstIterate {
    /// The parameters (entries past `n_params` are zero).
    pub p: [f64; MAX_PARAMS],
    /// The linear model's minimiser lies on a limit (one is active there).
    pub on_limit: bool,
}

/// Per limited quantity, the largest `|value|`, `|dx_j|` and `|dp_k|` over `nodes`.
fn envelope(nodes: &[LimitLinear]) -> LimitLinear {
    let mut e = LimitLinear::ZERO;
    for l in nodes {
        for c in 0..3 {
            e.value[c] = e.value[c].max(l.value[c].abs());
            for (m, d) in e.dx[c].iter_mut().zip(&l.dx[c]) {
                *m = m.max(d.abs());
            }
            for (m, d) in e.dp[c].iter_mut().zip(&l.dp[c]) {
                *m = m.max(d.abs());
            }
        }
    }
    e
}

/// Most constraints the active-set method adds (each costs a pass over the prediction's
/// nodes, no prediction; a handful suffice).
const QP_ITERATIONS: usize = 12;

/// A limit, or a side of the box, crossed by the linear model: `a . p <= b`.
#[derive(Clone, Copy, Debug, Default)]
struct Constraint {
    a: PVec,
    b: f64,
    /// A limit (not a side of the box).
    limit: bool,
}

/// The linear model of one decision: `eta(t_{k+1}) - eta_f ~ r0 + B (p - p0)` for the
/// tracking cost `||.||^2_Q`, and the limited quantities `c + D p` (`c` at `x` with
/// `p = 0`) held within their bounds.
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
    envelope: &'a LimitLinear,
    bounds: [Option<(f64, f64)>; 3],
}

/// The tracking cost's quadratic: its Hessian's factor and unconstrained minimiser.
struct TrackingQp {
    chol: nalgebra::Cholesky<f64, nalgebra::Const<MAX_PARAMS>>,
    unconstrained: PVec,
}

impl LinearCost<'_> {
    /// The model's minimiser over the box `|p_k| <= bound` with the limits held, and
    /// whether a limit is active there. The least-squares p of the tracking part alone
    /// is the answer when it stays in the box and off the limits, as it mostly does;
    /// else a dual active-set method from it adds the most violated constraint and
    /// drops one whose multiplier turns negative (at most `np` are active at once).
    /// `None` if the tracking part's normal equations cannot be solved.
    fn minimise(&self, bound: f64) -> Option<([f64; MAX_PARAMS], bool)> {
        let np = self.np;
        let qp = self.tracking_qp()?;
        let mut p = [0.0; MAX_PARAMS];
        for k in 0..np {
            p[k] = qp.unconstrained[k];
        }
        let mut working = [Constraint::default(); MAX_PARAMS];
        let mut active = 0;
        for _ in 0..QP_ITERATIONS {
            let Some(violated) = self.most_violated(&p, bound) else {
                break;
            };
            if active == np {
                break;
            }
            working[active] = violated;
            active += 1;
            let mut dependent = false;
            loop {
                let Some((next, lambda)) = qp.solve_on(&working[..active], np) else {
                    // The new constraint depends on the others: keep the last answer.
                    active -= 1;
                    dependent = true;
                    break;
                };
                let (worst, least) = (0..active).map(|i| (i, lambda[i])).fold((0, 0.0), |m, c| {
                    if c.1 < m.1 {
                        c
                    } else {
                        m
                    }
                });
                if least < 0.0 {
                    working.copy_within(worst + 1..active, worst);
                    active -= 1;
                    continue;
                }
                p = next;
                break;
            }
            if dependent {
                break;
            }
        }
        for v in p.iter_mut().take(np) {
            *v = v.clamp(-bound, bound);
        }
        p.iter()
            .all(|v| v.is_finite())
            .then(|| (p, working[..active].iter().any(|c| c.limit)))
    }

    /// The tracking part's normal equations (a trace-relative ridge keeps them solvable
    /// when a bump barely moves eta); `None` if they are not.
    fn tracking_qp(&self) -> Option<TrackingQp> {
        let (n, np) = (self.n_eta, self.np);
        let mut h = PMat::identity();
        let mut g = PVec::zeros();
        for i in 0..np {
            for j in 0..np {
                h[(i, j)] = (0..n)
                    .map(|e| self.q[e] * self.b[(e, i)] * self.b[(e, j)])
                    .sum::<f64>();
            }
            g[i] = (0..n)
                .map(|e| self.q[e] * self.b[(e, i)] * self.r0[e])
                .sum::<f64>();
        }
        let trace: f64 = (0..np).map(|i| h[(i, i)]).sum();
        for i in 0..np {
            h[(i, i)] += 1e-12 * trace + f64::MIN_POSITIVE;
        }
        let chol = h.cholesky()?;
        let mut unconstrained = chol.solve(&(-g));
        for k in 0..np {
            unconstrained[k] += self.p0[k];
        }
        unconstrained
            .iter()
            .all(|v| v.is_finite())
            .then_some(TrackingQp {
                chol,
                unconstrained,
            })
    }

    /// The constraint the model at `p` violates most (relative to its bound), if any.
    fn most_violated(&self, p: &[f64; MAX_PARAMS], bound: f64) -> Option<Constraint> {
        let np = self.np;
        let mut worst: Option<(f64, Constraint)> = None;
        let mut consider = |excess: f64, c: Constraint| {
            if excess > 1e-9 && worst.as_ref().is_none_or(|(e, _)| excess > *e) {
                worst = Some((excess, c));
            }
        };
        for k in 0..np {
            let mut a = PVec::zeros();
            a[k] = p[k].signum();
            consider(
                (p[k].abs() - bound) / bound,
                Constraint {
                    a,
                    b: bound,
                    limit: false,
                },
            );
        }
        // The quantities whose envelope may pass their bound.
        let mut open = [false; 3];
        for (c, limit) in self.bounds.iter().enumerate() {
            let Some((bound, _)) = *limit else {
                continue;
            };
            let e = self.envelope;
            let mut reach = e.value[c];
            for (s, d) in self.dx.iter().zip(&e.dx[c]) {
                reach += d * s.abs();
            }
            for k in 0..np {
                reach += e.dp[c][k] * p[k].abs();
            }
            open[c] = reach > bound;
        }
        if !open.iter().any(|o| *o) {
            return worst.map(|(_, c)| c);
        }
        for node in self.limits {
            for (c, limit) in self.bounds.iter().enumerate() {
                let Some((bound, _)) = *limit else {
                    continue;
                };
                if !open[c] {
                    continue;
                }
                let dp = &node.dp[c];
                let mut at_zero = node.value[c];
                for (s, d) in self.dx.iter().zip(&node.dx[c]) {
                    at_zero += d * s;
                }
                let mut value = at_zero;
                for k in 0..np {
                    value += dp[k] * p[k];
                }
                let excess = (value.abs() - bound) / bound;
                if excess > 1e-9 {
                    // sign (c0 + D p) <= bound.
                    let sign = value.signum();
                    let mut a = PVec::zeros();
                    for k in 0..np {
                        a[k] = sign * dp[k];
                    }
                    let b = bound - sign * at_zero;
                    consider(excess, Constraint { a, b, limit: true });
                }
            }
        }
        worst.map(|(_, c)| c)
    }
}

impl TrackingQp {
    /// The tracking cost's minimiser with `working` held as equalities, and their
    /// multipliers; `None` if the constraints are dependent.
    fn solve_on(&self, working: &[Constraint], np: usize) -> Option<([f64; MAX_PARAMS], PVec)> {
        let m = working.len();
        let mut y = [PVec::zeros(); MAX_PARAMS];
        for (yi, c) in y.iter_mut().zip(working) {
            *yi = self.chol.solve(&c.a);
        }
        let mut s = PMat::identity();
        let mut rhs = PVec::zeros();
        let mut trace = 0.0;
        for i in 0..m {
            for j in 0..m {
                s[(i, j)] = working[i].a.dot(&y[j]);
            }
            rhs[i] = working[i].a.dot(&self.unconstrained) - working[i].b;
            trace += s[(i, i)];
        }
        for i in 0..m {
            s[(i, i)] += 1e-12 * trace;
        }
        let lambda = s.cholesky()?.solve(&rhs);
        let mut p = [0.0; MAX_PARAMS];
        for k in 0..np {
            p[k] = self.unconstrained[k] - (0..m).map(|i| lambda[i] * y[i][k]).sum::<f64>();
        }
        (p.iter().all(|v| v.is_finite()) && lambda.iter().all(|v| v.is_finite()))
            .then_some((p, lambda))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A two-parameter model with limits in several directions.
    fn nodes() -> Vec<LimitLinear> {
        let mut dx = [[0.0; STATE_LEN]; 3];
        dx[2][2] = 0.5;
        [
            (0.05, [1.0, 0.3]),
            (-0.02, [0.2, 1.0]),
            (0.0, [1.0, -1.0]),
            (0.1, [0.7, 0.7]),
        ]
        .iter()
        .map(|&(v, d)| LimitLinear {
            value: [0.0, 0.0, v],
            dx,
            dp: [[0.0; MAX_PARAMS], [0.0; MAX_PARAMS], [d[0], d[1], 0.0, 0.0]],
        })
        .collect()
    }

    #[test]
    fn the_model_minimiser_is_the_constrained_minimum_of_a_dense_grid() {
        // The active-set answer must be feasible and no feasible grid point may be
        // lower (within the grid's resolution), for targets that put the unconstrained
        // minimiser inside, beyond one limit, beyond two, and beyond the box.
        let nodes = nodes();
        let env = envelope(&nodes);
        let mut b = SMatrix::<f64, MAX_ETA, MAX_PARAMS>::zeros();
        b[(0, 0)] = 1.0;
        b[(0, 1)] = 0.4;
        b[(1, 0)] = -0.3;
        b[(1, 1)] = 1.2;
        let (bound, limit) = (1.0, 0.4);
        let mut dx = State::zeros();
        dx[2] = 0.1;
        for r in [
            [0.05, -0.02],
            [-0.6, -0.1],
            [-0.7, -0.9],
            [3.0, -2.5],
            [0.2, 0.9],
        ] {
            let model = LinearCost {
                r0: Eta::new(r[0], r[1], 0.0, 0.0),
                b,
                p0: [0.0; MAX_PARAMS],
                q: [1.0, 0.5, 0.0, 0.0],
                n_eta: 2,
                np: 2,
                dx,
                limits: &nodes,
                envelope: &env,
                bounds: [None, None, Some((limit, 1.0))],
            };
            let cost = |p: &[f64; MAX_PARAMS]| {
                let e = model.r0 + b.column(0) * p[0] + b.column(1) * p[1];
                e[0] * e[0] + 0.5 * e[1] * e[1]
            };
            let feasible = |p: &[f64; MAX_PARAMS], slack: f64| {
                p.iter().all(|v| v.abs() <= bound + slack)
                    && nodes.iter().all(|n| {
                        let v =
                            n.value[2] + n.dx[2][2] * dx[2] + n.dp[2][0] * p[0] + n.dp[2][1] * p[1];
                        v.abs() <= limit + slack
                    })
            };
            let (p, on_limit) = model.minimise(bound).expect("solvable");
            assert!(feasible(&p, 1e-9), "{r:?}: {p:?} infeasible");
            let n = 801;
            let mut grid_min = f64::INFINITY;
            for i in 0..n {
                for j in 0..n {
                    let at = |k: usize| -bound + 2.0 * bound * k as f64 / (n - 1) as f64;
                    let g = [at(i), at(j), 0.0, 0.0];
                    if feasible(&g, 0.0) {
                        grid_min = grid_min.min(cost(&g));
                    }
                }
            }
            assert!(
                cost(&p) <= grid_min + 1e-9,
                "{r:?}: {} vs grid {grid_min}",
                cost(&p)
            );
            // A limit is reported active exactly when the unconstrained answer breaks one.
            let free = model.tracking_qp().unwrap().unconstrained;
            let free = [free[0], free[1], 0.0, 0.0];
            let breaks = nodes.iter().any(|n| {
                let v =
                    n.value[2] + n.dx[2][2] * dx[2] + n.dp[2][0] * free[0] + n.dp[2][1] * free[1];
                v.abs() > limit
            });
            if !breaks {
                assert!(!on_limit, "{r:?}");
            }
        }
    }
}
