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

/// Linearisations computed before, by settings.
pub(super) static CACHE: SettingsCache<Vec<Option<SectionLinear>>> = SettingsCache::new(16);

/// The section map's linearisation for one target.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SectionLinear {
    /// The state it is taken at.
    pub x_ref: State,
    /// `eta(t_{k+1})` from `x_ref` with `p = 0`.
    pub f0: Eta,
    /// `d eta(t_{k+1}) / d x(t_k)` (columns past `2 dof` are zero).
    pub a: SMatrix<f64, MAX_ETA, STATE_LEN>,
    /// `d eta(t_{k+1}) / dp` at `p = 0`.
    pub b: SMatrix<f64, MAX_ETA, MAX_PARAMS>,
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
        let at = self.predict(x_ref, target, &zeros[..np]);
        let mut a = SMatrix::<f64, MAX_ETA, STATE_LEN>::zeros();
        for j in 0..2 * self.model.dof() {
            let h = 1e-6 * (1.0 + x_ref[j].abs());
            let (mut xp, mut xm) = (*x_ref, *x_ref);
            xp[j] += h;
            xm[j] -= h;
            let fp = self.predict(&xp, target, &zeros[..np]).eta;
            let fm = self.predict(&xm, target, &zeros[..np]).eta;
            a.set_column(j, &((fp - fm) / (2.0 * h)));
        }
        let finite = at
            .eta
            .iter()
            .chain(a.iter())
            .chain(at.sensitivity.iter())
            .all(|v| v.is_finite());
        finite.then_some(SectionLinear {
            x_ref: *x_ref,
            f0: at.eta,
            a,
            b: at.sensitivity,
        })
    }

    /// The first iterate of a decision from `x` towards target `index`: the least-squares
    /// `p` of a linear model of the section map. The model is anchored at whichever of
    /// the target's linearisation point and the last decision towards that target
    /// (exact there: its prediction and sensitivities) lies nearer `x`, as measured by
    /// the `Q`-norm of `A (x - anchor)`; both share `A`. Without a linearisation it is
    /// the last decision's `p` (or zero).
    pub fn first_iterate(&self, x: &State, index: usize) -> [f64; MAX_PARAMS] {
        let np = self.family.n_params();
        let bound = self.config.p_bound;
        let last = self.anchors.get(index).copied().flatten();
        let mut out = [0.0; MAX_PARAMS];
        if let Some(a) = &last {
            out = a.p;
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
        // Normal equations of min ||e0 + B (p - p0) - eta_f||^2_Q (a trace-relative ridge
        // keeps them solvable when a bump barely moves eta).
        let r0 = e0 - target.eta();
        let n = self.n_eta();
        let mut h = PMat::identity();
        let mut g = PVec::zeros();
        let mut trace = 0.0;
        for i in 0..np {
            for j in 0..np {
                h[(i, j)] = (0..n)
                    .map(|e| self.config.q[e] * b[(e, i)] * b[(e, j)])
                    .sum();
            }
            g[i] = (0..n).map(|e| self.config.q[e] * b[(e, i)] * r0[e]).sum();
            trace += h[(i, i)];
        }
        for i in 0..np {
            h[(i, i)] += 1e-12 * trace + f64::MIN_POSITIVE;
        }
        let Some(chol) = h.cholesky() else {
            return out;
        };
        let step = chol.solve(&(-g));
        if !step.iter().all(|v| v.is_finite()) {
            return out;
        }
        // Where the box cuts the least-squares step the linear model is being stretched
        // past its reach: the clamped step then competes with the anchor's own `p` by
        // the model's cost (far from the target the model is poor and `p0` often wins).
        let mut clamped = [0.0; MAX_PARAMS];
        let mut cut = false;
        for k in 0..np {
            let v = p0[k] + step[k];
            cut |= v.abs() > bound;
            clamped[k] = v.clamp(-bound, bound);
        }
        if !cut {
            return clamped;
        }
        let cost = |p: &[f64; MAX_PARAMS]| -> f64 {
            let mut e = r0;
            for k in 0..np {
                e += b.column(k) * (p[k] - p0[k]);
            }
            q_norm(&e)
        };
        let mut start = p0;
        for v in start.iter_mut() {
            *v = v.clamp(-bound, bound);
        }
        if cost(&clamped) <= cost(&start) {
            clamped
        } else {
            start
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
