//! One prediction over an interval with its forward sensitivities (the engine).
//!
//! The unactuated state `eta` is integrated with RK4 along the family's reference,
//! `eta' = (q_na', Z(xi_ref, eta, v_ref))`, together with `S = d eta / dp`,
//! `S' = dF/deta S + dF/dxi d xi_ref/dp + dF/dv d v_ref/dp`, so one prediction gives the
//! cost, its gradient and its Gauss-Newton Hessian. `eta` has `NE` entries and `S`
//! `NS = NE NP` for `NP` parameters, sized at compile time, so no lane of the
//! integration is wasted on either machine size.
//!
//! With 8 entries of `S` or more (the double cart-pole from `np = 2`, every machine at
//! `np = 4`) `S` is integrated in single precision ([`Precision`]), `eta`, the cost and
//! the limits in double. `S` only steers the optimiser (the gradient and the Gauss-Newton
//! Hessian, and the inputs' sensitivities at violated limits): an error of a few parts in
//! a million in it moves the minimiser the optimiser stops at by as little, while the
//! prediction it is judged by stays exact. On a board with a single-precision FPU (the
//! Cortex-M4F) that is most of such a decision's f64 arithmetic, which it would otherwise
//! do in software: a third of the double cart-pole's. Fewer entries stay double: there
//! the roundings of the linearisation to single precision would cost the desktop more
//! than the narrower arithmetic saves (a tenth to a fifth of a prediction, measured), and
//! the board's decisions are cheap already.

use super::Nmpc;
use crate::control::Target;
use crate::family::{RefPoint, MAX_PARAMS};
use crate::model::{xi, Eta, Model, PflJacobian, State, Trig, Unused, Vec2, MAX_ETA};
#[allow(unused_imports)]
use crate::prelude::*;
use nalgebra::{SMatrix, SVector};

/// Parameter-space vectors.
pub(super) type PVec = SVector<f64, MAX_PARAMS>;
/// Parameter-space matrices.
pub(super) type PMat = SMatrix<f64, MAX_PARAMS, MAX_PARAMS>;

/// A precision the sensitivities `S = d eta / dp` are integrated in: `f64`, or `f32`
/// for the larger predictions (see the module's documentation).
pub trait Precision: nalgebra::RealField + Copy {
    /// `x` rounded to this precision.
    fn of(x: f64) -> Self;
    /// `self` in double precision (exactly).
    fn wide(self) -> f64;
}

impl Precision for f64 {
    #[inline(always)]
    fn of(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn wide(self) -> f64 {
        self
    }
}

impl Precision for f32 {
    #[inline(always)]
    fn of(x: f64) -> Self {
        x as f32
    }
    #[inline(always)]
    fn wide(self) -> f64 {
        f64::from(self)
    }
}

/// Weight of the stroke and speed residuals, per unit of excess relative to the limit
/// (1e4 per metre on the ECP 505's 0.15 m slide).
const STROKE_WEIGHT: f64 = 1500.0;
/// Weight of the input residual, per unit of excess relative to the limit (10 per
/// newton on the ECP 505's 10 N).
const INPUT_WEIGHT: f64 = 100.0;

/// A prediction over one interval and its derivatives with respect to `p`.
#[derive(Clone, Copy, Debug)]
pub struct Prediction {
    /// Predicted `eta(t_{k+1})` (CSV order; entries past `n_eta` are zero).
    pub eta: Eta,
    /// `d eta(t_{k+1}) / dp` (columns past `n_params` are zero).
    pub sensitivity: SMatrix<f64, MAX_ETA, MAX_PARAMS>,
    /// Total cost (tracking of `eta_f` plus constraint penalties).
    pub cost: f64,
    /// The constraint penalties' part of the cost (0 when no limit is violated).
    pub penalty: f64,
    /// Gradient of the cost.
    pub grad: PVec,
    /// Gauss-Newton approximation of the cost's Hessian.
    pub hess: PMat,
    /// Largest `|q_a_ref|` along the prediction.
    pub max_abs_qa: f64,
    /// Largest `|u|` along the prediction.
    pub max_abs_input: f64,
    /// The penalties' part of `grad`.
    pub(super) penalty_grad: PVec,
    /// The penalties' part of `hess`.
    pub(super) penalty_hess: PMat,
}

impl Prediction {
    /// The same prediction with its penalty weight multiplied by `factor`: every penalty
    /// term is `(factor w e)^2`, so its value, gradient and Hessian scale by `factor^2`
    /// exactly and no new integration is needed.
    pub(super) fn reweighted(&self, factor: f64) -> Self {
        let f2 = factor * factor;
        let mut out = *self;
        out.cost += (f2 - 1.0) * self.penalty;
        out.penalty *= f2;
        out.grad += self.penalty_grad * (f2 - 1.0);
        out.hess += self.penalty_hess * (f2 - 1.0);
        out.penalty_grad *= f2;
        out.penalty_hess *= f2;
        out
    }
}

/// The limit residuals accumulated along one prediction.
struct LimitResiduals {
    penalty: f64,
    grad: PVec,
    hess: PMat,
    max_abs_qa: f64,
    max_abs_input: f64,
}

impl LimitResiduals {
    fn new() -> Self {
        Self {
            penalty: 0.0,
            grad: PVec::zeros(),
            hess: PMat::zeros(),
            max_abs_qa: 0.0,
            max_abs_input: 0.0,
        }
    }

    /// Add `(w (|value| - bound))^2` where it is positive, with `d value / dp = dv`.
    #[inline]
    fn residual(&mut self, value: f64, bound: f64, w: f64, dv: &[f64; MAX_PARAMS], np: usize) {
        let excess = value.abs() - bound;
        if excess > 0.0 {
            let sign = value.signum();
            self.penalty += w * w * excess * excess;
            for a in 0..np {
                let ga = w * sign * dv[a];
                self.grad[a] += 2.0 * w * excess * ga;
                for b in 0..np {
                    self.hess[(a, b)] += 2.0 * ga * w * sign * dv[b];
                }
            }
        }
    }
}

/// One node of the prediction: the reference, its sensitivities, `eta`, its
/// sensitivities (column `k`'s entries at `NE k..NE (k + 1)`) and the model's
/// linearisation there.
#[derive(Clone, Copy)]
struct Node<'a, const NE: usize, const NS: usize, T: Precision> {
    r: &'a RefPoint,
    d: &'a [RefPoint; MAX_PARAMS],
    eta: &'a SVector<f64, NE>,
    s: &'a SVector<T, NS>,
    j: &'a PflJacobian,
}

impl<M: Model> Nmpc<M> {
    /// Predict `eta(t + tau_c)` and its sensitivities from state `x` for parameters `p`,
    /// with the cost for `target`. Allocates nothing.
    pub fn predict(&self, x: &State, target: &Target, p: &[f64]) -> Prediction {
        self.predict_weighted(x, target, p, 1.0)
    }

    /// [`Self::predict`] with the constraint weights scaled by `weight` (penalty
    /// continuation).
    pub(super) fn predict_weighted(
        &self,
        x: &State,
        target: &Target,
        p: &[f64],
        weight: f64,
    ) -> Prediction {
        self.predict_dispatch(x, target, p, weight, None)
    }

    /// [`Self::predict`], also handing `each` the limited quantities at every node, in
    /// order (`prediction_steps + 1` of them; for the section map's linearisation and the
    /// inspector's path, not a hot path).
    pub(super) fn predict_each(
        &self,
        x: &State,
        target: &Target,
        p: &[f64],
        each: &mut dyn FnMut(&LimitNode),
    ) -> Prediction {
        self.predict_dispatch(x, target, p, 1.0, Some(each))
    }

    /// The prediction sized for this machine and family.
    fn predict_dispatch(
        &self,
        x: &State,
        target: &Target,
        p: &[f64],
        weight: f64,
        trace: Option<&mut dyn FnMut(&LimitNode)>,
    ) -> Prediction {
        match (self.n_eta(), self.family.n_params()) {
            (2, 1) => self.predict_sized::<2, 1, 2, f64>(x, target, p, weight, trace),
            (2, 2) => self.predict_sized::<2, 2, 4, f64>(x, target, p, weight, trace),
            (2, 3) => self.predict_sized::<2, 3, 6, f64>(x, target, p, weight, trace),
            (2, _) => self.predict_sized::<2, 4, 8, f32>(x, target, p, weight, trace),
            (_, 1) => self.predict_sized::<4, 1, 4, f64>(x, target, p, weight, trace),
            (_, 2) => self.predict_sized::<4, 2, 8, f32>(x, target, p, weight, trace),
            (_, 3) => self.predict_sized::<4, 3, 12, f32>(x, target, p, weight, trace),
            (_, _) => self.predict_sized::<4, 4, 16, f32>(x, target, p, weight, trace),
        }
    }

    /// The prediction of `eta` (`NE` entries) with its sensitivities (`NS = NE NP`: column
    /// `k`'s entries at `NE k..NE (k + 1)`) in precision `T`. Never inlined: each size
    /// keeps its own frame, so the dispatch's stack is one size's, not all eight's (a
    /// board's 64 KiB).
    #[inline(never)]
    fn predict_sized<const NE: usize, const NP: usize, const NS: usize, T: Precision>(
        &self,
        x: &State,
        target: &Target,
        p: &[f64],
        weight: f64,
        mut trace: Option<&mut dyn FnMut(&LimitNode)>,
    ) -> Prediction {
        let cfg = &self.config;
        let n = cfg.prediction_steps.max(1);
        let h = cfg.tau_c / n as f64;
        // The sensitivities' steps, each rounded once from the double one.
        let (h_s, half_h_s, sixth_h_s) = (T::of(h), T::of(0.5 * h), T::of(h / 6.0));
        let two = T::of(2.0);
        let xi0 = xi(x);
        let xi_f = self.end_of_interval(&xi0, target);

        let mut eta = SVector::<f64, NE>::zeros();
        for i in 0..NE {
            eta[i] = x[2 + i];
        }
        let mut s = SVector::<T, NS>::zeros();
        // Once per prediction: on a board the model is behind a dynamic call.
        let unused = self.model.unused();
        let mut lim = LimitResiduals::new();
        let limits = self.limit_bounds();
        let p = &p[..NP];
        let at = |r: &RefPoint, e: &SVector<f64, NE>| {
            let mut xs = State::zeros();
            xs[0] = r.pos;
            xs[1] = r.vel;
            for i in 0..NE {
                xs[2 + i] = e[i];
            }
            xs
        };
        let mut d0 = [RefPoint::default(); MAX_PARAMS];
        let mut r0 = self.reference_at(0, 0.0, &xi0, &xi_f, p, &mut d0);
        // Sines and cosines carried from node to stage (see `Trig`).
        let mut trig = Trig::anchored();

        for i in 0..n {
            let tau = i as f64 * h;
            let mut dmid = [RefPoint::default(); MAX_PARAMS];
            let rmid = self.reference_at(2 * i + 1, tau + 0.5 * h, &xi0, &xi_f, p, &mut dmid);
            let mut d1 = [RefPoint::default(); MAX_PARAMS];
            let r1 = self.reference_at(2 * i + 2, tau + h, &xi0, &xi_f, p, &mut d1);

            // RK4 with its node stage (which also gives the input for the limits) apart
            // from a loop over the three inner ones.
            let (eta_node, s_node) = (eta, s);
            let (k1, ks1, j_node) = self.stage::<NE, NP, NS, T>(
                &at(&r0, &eta),
                &eta,
                &s,
                &r0,
                &d0,
                unused,
                true,
                &mut trig,
            );
            let (mut sum, mut sum_s) = (k1, ks1);
            let mut eta_s = eta + k1 * (0.5 * h);
            let mut s_s = s + ks1 * half_h_s;
            for st in 1..4 {
                let (r, d) = if st < 3 { (&rmid, &dmid) } else { (&r1, &d1) };
                let (k, ks, _) = self.stage::<NE, NP, NS, T>(
                    &at(r, &eta_s),
                    &eta_s,
                    &s_s,
                    r,
                    d,
                    unused,
                    false,
                    &mut trig,
                );
                if st < 3 {
                    sum += k * 2.0;
                    sum_s += ks * two;
                    let (f, f_s) = if st == 1 {
                        (0.5 * h, half_h_s)
                    } else {
                        (h, h_s)
                    };
                    eta_s = eta + k * f;
                    s_s = s + ks * f_s;
                } else {
                    sum += k;
                    sum_s += ks;
                }
            }
            eta += sum * (h / 6.0);
            s += sum_s * sixth_h_s;
            let node = Node {
                r: &r0,
                d: &d0,
                eta: &eta_node,
                s: &s_node,
                j: &j_node,
            };
            Self::constrain::<NE, NP, NS, T>(&mut lim, node, &limits, weight, trace.as_deref_mut());
            r0 = r1;
            d0 = d1;
        }
        let j_end = self
            .model
            .pfl_jacobian_along(&at(&r0, &eta), r0.acc, true, &mut trig);
        let node = Node {
            r: &r0,
            d: &d0,
            eta: &eta,
            s: &s,
            j: &j_end,
        };
        Self::constrain::<NE, NP, NS, T>(&mut lim, node, &limits, weight, trace);

        let mut eta_end = Eta::zeros();
        let mut sens = SMatrix::<f64, MAX_ETA, MAX_PARAMS>::zeros();
        for i in 0..NE {
            eta_end[i] = eta[i];
            for k in 0..NP {
                sens[(i, k)] = s[k * NE + i].wide();
            }
        }
        let r = eta_end - target.eta();
        let LimitResiduals {
            penalty,
            grad: penalty_grad,
            hess: penalty_hess,
            max_abs_qa,
            max_abs_input,
        } = lim;
        let (mut grad, mut hess) = (penalty_grad, penalty_hess);
        let q = &cfg.q;
        let mut cost = 0.0;
        for i in 0..NE {
            cost += q[i] * r[i] * r[i];
        }
        cost += penalty;
        for a in 0..NP {
            let mut g = 0.0;
            for i in 0..NE {
                g += q[i] * r[i] * sens[(i, a)];
            }
            grad[a] += 2.0 * g;
            for b in 0..NP {
                let mut hh = 0.0;
                for i in 0..NE {
                    hh += q[i] * sens[(i, a)] * sens[(i, b)];
                }
                hess[(a, b)] += 2.0 * hh;
            }
        }
        Prediction {
            eta: eta_end,
            sensitivity: sens,
            cost,
            penalty,
            grad,
            hess,
            max_abs_qa,
            max_abs_input,
            penalty_grad,
            penalty_hess,
        }
    }

    /// The reference and its sensitivities at RK4 time `j` (`tau = j h / 2`): from the
    /// tabulated basis when the family has one, else from the family itself.
    #[inline(always)]
    fn reference_at(
        &self,
        j: usize,
        tau: f64,
        xi0: &Vec2,
        xi_f: &Vec2,
        p: &[f64],
        d: &mut [RefPoint; MAX_PARAMS],
    ) -> RefPoint {
        let _ = j;
        #[cfg(feature = "std")]
        let basis = self.grid.get(j).copied();
        // A board keeps the table only where its memory allows: else the entry is
        // computed here, as `tabulate` would have.
        #[cfg(not(feature = "std"))]
        let basis = match self.grid.get(j) {
            Some(b) => Some(*b),
            None if self.grid_len > 0 => self.family.basis(self.config.tau_c, tau),
            None => None,
        };
        match basis {
            Some(b) => b.eval(xi0, xi_f, p, d),
            None => self
                .family
                .eval_with_sensitivity(xi0, xi_f, p, self.config.tau_c, tau, d),
        }
    }

    /// The derivatives at one RK4 stage: `eta' = (q_na', Z)` and the sensitivity columns'
    /// `S' = dF/deta S + dF/dxi d xi_ref/dp + dF/dv d v_ref/dp`, the latter in `T`.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn stage<const NE: usize, const NP: usize, const NS: usize, T: Precision>(
        &self,
        xs: &State,
        eta: &SVector<f64, NE>,
        s: &SVector<T, NS>,
        r: &RefPoint,
        d: &[RefPoint; MAX_PARAMS],
        unused: Unused,
        node: bool,
        trig: &mut Trig,
    ) -> (SVector<f64, NE>, SVector<T, NS>, PflJacobian) {
        let j = self.model.pfl_jacobian_along(xs, r.acc, node, trig);
        let mut de = SVector::<f64, NE>::zeros();
        for c in 0..NE / 2 {
            de[2 * c] = eta[2 * c + 1];
            de[2 * c + 1] = j.z[c];
        }
        // The linearisation's rows, each entry rounded once to `T`. A coordinate the
        // equations leave out has a zero column: it is skipped, its products would add a
        // zero to a sum that is never -0 (it starts at +0), so the bits are the same (on a
        // board each f64 operation and each rounding is a call into software).
        let mut a = [[T::zero(); 6]; 2];
        let mut a_v = [T::zero(); 2];
        for c in 0..NE / 2 {
            for e in 0..NE {
                a[c][2 + e] = T::of(j.dz_dx[c][2 + e]);
            }
            if !unused.q_a {
                a[c][0] = T::of(j.dz_dx[c][0]);
            }
            if !unused.q_a_rate {
                a[c][1] = T::of(j.dz_dx[c][1]);
            }
            a_v[c] = T::of(j.dz_dv[c]);
        }
        let mut ds = SVector::<T, NS>::zeros();
        for k in 0..NP {
            let base = k * NE;
            let (d_pos, d_vel, d_acc) = (T::of(d[k].pos), T::of(d[k].vel), T::of(d[k].acc));
            for c in 0..NE / 2 {
                ds[base + 2 * c] = s[base + 2 * c + 1];
                let mut acc = T::zero();
                for e in 0..NE {
                    acc += a[c][2 + e] * s[base + e];
                }
                if !unused.q_a {
                    acc += a[c][0] * d_pos;
                }
                if !unused.q_a_rate {
                    acc += a[c][1] * d_vel;
                }
                ds[base + 2 * c + 1] = acc + a_v[c] * d_acc;
            }
        }
        (de, ds, j)
    }

    /// Add the actuated-limit and input residuals of one node of the prediction (and,
    /// with `trace`, record its limited quantities).
    #[inline]
    fn constrain<'s, const NE: usize, const NP: usize, const NS: usize, T: Precision>(
        lim: &mut LimitResiduals,
        node: Node<'_, NE, NS, T>,
        limits: &[Option<(f64, f64)>; 3],
        weight: f64,
        trace: Option<&mut (dyn FnMut(&LimitNode) + 's)>,
    ) {
        if let Some(t) = trace {
            t(&limit_node::<NE, NP, NS, T>(&node));
        }
        let Node { r, d, s, j, .. } = node;
        lim.max_abs_qa = lim.max_abs_qa.max(r.pos.abs());
        if let Some((bound, w)) = limits[0] {
            lim.residual(r.pos, bound, w * weight, &d.map(|dk| dk.pos), NP);
        }
        if let Some((bound, w)) = limits[1] {
            lim.residual(r.vel, bound, w * weight, &d.map(|dk| dk.vel), NP);
        }
        lim.max_abs_input = lim.max_abs_input.max(j.u.abs());
        if let Some((bound, w)) = limits[2] {
            if j.u.abs() > bound {
                let du = input_sensitivity::<NE, NP, NS, T>(j, d, s);
                lim.residual(j.u, bound, w * weight, &du, NP);
            }
        }
    }

    /// The limits a prediction is held to, as `(bound, weight)` per [`LimitNode`]
    /// quantity (`None` for a quantity without a limit), at penalty weight 1.
    pub(super) fn limit_bounds(&self) -> [Option<(f64, f64)>; 3] {
        let cfg = &self.config;
        [
            cfg.stroke_limit
                .map(|l| (l - cfg.stroke_margin, STROKE_WEIGHT / l)),
            cfg.speed_limit
                .map(|l| (l - cfg.stroke_margin, STROKE_WEIGHT / l)),
            Some((cfg.input_limit, INPUT_WEIGHT / cfg.input_limit)),
        ]
    }
}

/// The limited quantities at one node of a prediction, with their sensitivities.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(super) struct LimitNode {
    /// `q_a_ref`, `q_a_ref'` and `u`.
    pub value: [f64; 3],
    /// The predicted `eta` at the node (CSV order).
    pub eta: [f64; MAX_ETA],
    /// Their derivatives with respect to `p`.
    pub dp: [[f64; MAX_PARAMS]; 3],
}

/// A node's limited quantities.
fn limit_node<const NE: usize, const NP: usize, const NS: usize, T: Precision>(
    node: &Node<'_, NE, NS, T>,
) -> LimitNode {
    let Node { r, d, eta: e, s, j } = *node;
    let mut eta = [0.0; MAX_ETA];
    eta[..NE].copy_from_slice(e.as_slice());
    LimitNode {
        value: [r.pos, r.vel, j.u],
        eta,
        dp: [
            d.map(|dk| dk.pos),
            d.map(|dk| dk.vel),
            input_sensitivity::<NE, NP, NS, T>(j, d, s),
        ],
    }
}

/// `du/dp` at a node: through the reference (`q_a`, `q_a'`, `v`) and through eta's
/// sensitivities.
#[inline]
fn input_sensitivity<const NE: usize, const NP: usize, const NS: usize, T: Precision>(
    j: &PflJacobian,
    d: &[RefPoint; MAX_PARAMS],
    s: &SVector<T, NS>,
) -> [f64; MAX_PARAMS] {
    let mut du = [0.0; MAX_PARAMS];
    for (k, duk) in du.iter_mut().enumerate().take(NP) {
        let mut acc = j.du_dx[0] * d[k].pos + j.du_dx[1] * d[k].vel + j.du_dv * d[k].acc;
        for e in 0..NE {
            acc += j.du_dx[2 + e] * s[k * NE + e].wide();
        }
        *duk = acc;
    }
    du
}

#[cfg(test)]
mod tests {
    use crate::control::{Nmpc, NmpcConfig, Target};
    use crate::family::HermiteBump;
    use crate::model::{state, Ecp505};

    #[test]
    fn reweighting_a_prediction_equals_predicting_at_the_new_weight() {
        let ctl = Nmpc::new(
            Ecp505::nominal(),
            Box::new(HermiteBump::new(2).unwrap()),
            NmpcConfig {
                n_params: 2,
                input_limit: 2.0,
                stroke_limit: Some(0.05),
                ..NmpcConfig::default()
            },
        );
        let x = state(&[0.03, 0.1, 0.12, -0.2]);
        let p = [0.2, -0.1];
        let low = ctl.predict_weighted(&x, &Target::ORIGIN, &p, 1e-2);
        assert!(low.penalty > 0.0, "the limits must be violated here");
        for factor in [10.0, 100.0, 0.5] {
            let re = low.reweighted(factor);
            let direct = ctl.predict_weighted(&x, &Target::ORIGIN, &p, 1e-2 * factor);
            let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * (1.0 + a.abs().max(b.abs()));
            assert!(
                close(re.cost, direct.cost),
                "{} vs {}",
                re.cost,
                direct.cost
            );
            assert!(close(re.penalty, direct.penalty));
            for a in 0..2 {
                assert!(close(re.grad[a], direct.grad[a]));
                for b in 0..2 {
                    assert!(close(re.hess[(a, b)], direct.hess[(a, b)]));
                }
            }
        }
    }
}
