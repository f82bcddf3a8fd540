//! P-families of admissible trajectories (paper, Definition 1).
//!
//! A family maps `(xi0, p, tau)` to a reference for the actuated coordinate that starts
//! at the measured `xi0` at `tau = 0` and reaches the target `xi_f` at `tau = tau_c`,
//! for every `p` in the parameter box. Its second derivative is the reference input
//! `v_ref` of the linearised actuated dynamics `q_a'' = v`.

#[allow(unused_imports)]
use crate::prelude::*;
mod hermite_bump;

pub use hermite_bump::HermiteBump;

use crate::model::Vec2;

/// Most free parameters any family here has (buffers are sized by it).
pub const MAX_PARAMS: usize = 4;

/// The reference at one instant: position, velocity and acceleration of `q_a`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RefPoint {
    /// `s_ref`.
    pub pos: f64,
    /// `s_ref'`.
    pub vel: f64,
    /// `s_ref''` (= `v_ref`).
    pub acc: f64,
}

/// A family's linear structure at one instant: the reference is
/// `join[0] q_a0 + join[1] q_a0' + join[2] q_af + join[3] q_af' + sum_k p_k bumps[k]`
/// (each a [`RefPoint`] of position, velocity and acceleration in physical units), so
/// `d ref / dp_k = bumps[k]`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Basis {
    /// The join's basis for `q_a0`, `q_a0'`, `q_af`, `q_af'`.
    pub join: [RefPoint; 4],
    /// The bumps' basis, one per parameter (past `np`: zero).
    pub bumps: [RefPoint; MAX_PARAMS],
}

impl Basis {
    /// The reference from `xi0` to `xi_f` with parameters `p`, and its sensitivities.
    #[inline(always)]
    pub fn eval(
        &self,
        xi0: &Vec2,
        xi_f: &Vec2,
        p: &[f64],
        dp: &mut [RefPoint; MAX_PARAMS],
    ) -> RefPoint {
        dp[..p.len()].copy_from_slice(&self.bumps[..p.len()]);
        self.value(xi0, xi_f, p)
    }

    /// The reference from `xi0` to `xi_f` with parameters `p`.
    #[inline(always)]
    pub fn value(&self, xi0: &Vec2, xi_f: &Vec2, p: &[f64]) -> RefPoint {
        let c = [xi0[0], xi0[1], xi_f[0], xi_f[1]];
        let mut r = RefPoint::default();
        for i in 0..4 {
            r.pos += self.join[i].pos * c[i];
            r.vel += self.join[i].vel * c[i];
            r.acc += self.join[i].acc * c[i];
        }
        for (k, pk) in p.iter().enumerate() {
            let b = self.bumps[k];
            r.pos += pk * b.pos;
            r.vel += pk * b.vel;
            r.acc += pk * b.acc;
        }
        r
    }
}

/// Highest power of a family's [`Polynomial`] (degree 7: the fourth bump of
/// [`HermiteBump`]).
pub const MAX_DEGREE: usize = 7;

/// One interval's reference as polynomials in `x = 2 tau / tau_c - 1` (the interval
/// mapped to `[-1, 1]`): the tracking law reads it on every plant step, and three Horner
/// sums with no division cost a board a fifth of what the family's own evaluation does.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Polynomial {
    /// `2 / tau_c`: `x = tau scale - 1`.
    scale: f64,
    /// `s_ref`'s coefficients, of `x^0` first.
    pos: [f64; MAX_DEGREE + 1],
    /// `s_ref'`'s (per second: each derivative in `tau` is one in `x` times `scale`).
    vel: [f64; MAX_DEGREE],
    /// `s_ref''`'s.
    acc: [f64; MAX_DEGREE - 1],
}

impl Polynomial {
    /// The reference over `[0, tau_c]` whose position is `sum_k pos[k] x^k`.
    pub fn new(tau_c: f64, pos: [f64; MAX_DEGREE + 1]) -> Self {
        let scale = 2.0 / tau_c;
        let mut vel = [0.0; MAX_DEGREE];
        for (k, v) in vel.iter_mut().enumerate() {
            *v = (k + 1) as f64 * scale * pos[k + 1];
        }
        let mut acc = [0.0; MAX_DEGREE - 1];
        for (k, a) in acc.iter_mut().enumerate() {
            *a = (k + 1) as f64 * scale * vel[k + 1];
        }
        Self {
            scale,
            pos,
            vel,
            acc,
        }
    }

    /// The reference at `tau` into the interval.
    #[inline]
    pub fn at(&self, tau: f64) -> RefPoint {
        let x = tau * self.scale - 1.0;
        RefPoint {
            pos: horner(&self.pos, x),
            vel: horner(&self.vel, x),
            acc: horner(&self.acc, x),
        }
    }
}

/// `sum_k c[k] x^k`.
#[inline(always)]
fn horner(c: &[f64], x: f64) -> f64 {
    c.iter().rev().fold(0.0, |acc, ck| acc * x + ck)
}

/// A P-family of admissible trajectories for a one-actuator system.
pub trait TrajectoryFamily: Send + Sync {
    /// The family's name as used in presets, e.g. "hermite-bump".
    fn name(&self) -> &'static str;

    /// Number of free parameters `np` (at most [`MAX_PARAMS`]).
    fn n_params(&self) -> usize;

    /// The reference at `tau` in `[0, tau_c]` joining `xi0` to `xi_f` with parameters `p`.
    fn eval(&self, xi0: &Vec2, xi_f: &Vec2, p: &[f64], tau_c: f64, tau: f64) -> RefPoint;

    /// The family's linear structure at `tau`, if it is linear in the end points and
    /// in `p` (then the NMPC tabulates it once per setting and its predictions call no
    /// family at all). `None` by default.
    fn basis(&self, _tau_c: f64, _tau: f64) -> Option<Basis> {
        None
    }

    /// The reference from `xi0` to `xi_f` with parameters `p` over the whole interval as
    /// a [`Polynomial`], if it is one. `None` by default (the tracking law then calls
    /// [`TrajectoryFamily::eval`] on every plant step).
    fn polynomial(&self, _xi0: &Vec2, _xi_f: &Vec2, _p: &[f64], _tau_c: f64) -> Option<Polynomial> {
        None
    }

    /// The reference and its derivative with respect to each `p_i` (written to `dp`).
    ///
    /// The default uses central differences; families linear in `p` override it.
    fn eval_with_sensitivity(
        &self,
        xi0: &Vec2,
        xi_f: &Vec2,
        p: &[f64],
        tau_c: f64,
        tau: f64,
        dp: &mut [RefPoint],
    ) -> RefPoint {
        let mut pp = [0.0; MAX_PARAMS];
        let n = p.len();
        pp[..n].copy_from_slice(p);
        for i in 0..n {
            let h = 1e-6 * (1.0 + p[i].abs());
            pp[i] = p[i] + h;
            let a = self.eval(xi0, xi_f, &pp[..n], tau_c, tau);
            pp[i] = p[i] - h;
            let b = self.eval(xi0, xi_f, &pp[..n], tau_c, tau);
            pp[i] = p[i];
            dp[i] = RefPoint {
                pos: (a.pos - b.pos) / (2.0 * h),
                vel: (a.vel - b.vel) / (2.0 * h),
                acc: (a.acc - b.acc) / (2.0 * h),
            };
        }
        self.eval(xi0, xi_f, p, tau_c, tau)
    }
}

use crate::store::{own_as, Own};

/// The families a preset can name.
pub const FAMILY_NAMES: &[&str] = &["hermite-bump"];

/// The family of the given name with `n_params` free parameters, if it exists.
pub fn by_name(name: &str, n_params: usize) -> Option<Own<dyn TrajectoryFamily>> {
    match name {
        "hermite-bump" => HermiteBump::new(n_params).map(|f| own_as!(f, dyn TrajectoryFamily)),
        _ => None,
    }
}
