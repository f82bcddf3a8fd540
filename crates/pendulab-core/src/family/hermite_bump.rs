//! The default family: a cubic Hermite join plus up to four bumps.
//!
//! With `o = tau / tau_c` and `x = 2 o - 1`:
//!
//! ```text
//! s_ref = h00 s0 + h10 tau_c s0' + h01 s_f + h11 tau_c s_f'
//!         + p1 b(o) + p2 3 b(o) x + p3 b(o) (3 x^2 - 1) + p4 b(o) (5 x^3 - 3 x) / 2
//! b(o)  = 16 o^2 (1 - o)^2
//! ```
//!
//! `b` and its first derivative vanish at both ends, so every `p` gives an admissible
//! trajectory. The third bump is pendulab's own: `b` times the second Legendre
//! polynomial in `x` (scaled to `3x^2 - 1`); the fourth is `b P3(x)` as in the machine
//! notes, so the bumps alternate even and odd with one more sign change each.

use super::{Basis, Polynomial, RefPoint, TrajectoryFamily, MAX_DEGREE, MAX_PARAMS};
use crate::model::Vec2;
#[allow(unused_imports)]
use crate::prelude::*;

/// The Hermite cubics for `(a, b, c, d) = (q0, tau_c q0', qf, tau_c qf')` in
/// `x = 2 o - 1`, coefficients of `x^0` first: `(2 - 3x + x^3) / 4`,
/// `(1 - x - x^2 + x^3) / 8`, `(2 + 3x - x^3) / 4` and `(-1 - x + x^2 + x^3) / 8`.
const JOIN_IN_X: [[f64; MAX_DEGREE + 1]; 4] = [
    [0.5, -0.75, 0.0, 0.25, 0.0, 0.0, 0.0, 0.0],
    [0.125, -0.125, -0.125, 0.125, 0.0, 0.0, 0.0, 0.0],
    [0.5, 0.75, 0.0, -0.25, 0.0, 0.0, 0.0, 0.0],
    [-0.125, -0.125, 0.125, 0.125, 0.0, 0.0, 0.0, 0.0],
];

/// The bumps in `x`: `b = 16 o^2 (1 - o)^2 = (1 - x^2)^2`, so `b`, `3 b x`,
/// `b (3 x^2 - 1) = -1 + 5x^2 - 7x^4 + 3x^6` and `b (5 x^3 - 3 x) / 2 =
/// (-3x + 11x^3 - 13x^5 + 5x^7) / 2`.
const BUMPS_IN_X: [[f64; MAX_DEGREE + 1]; MAX_PARAMS] = [
    [1.0, 0.0, -2.0, 0.0, 1.0, 0.0, 0.0, 0.0],
    [0.0, 3.0, 0.0, -6.0, 0.0, 3.0, 0.0, 0.0],
    [-1.0, 0.0, 5.0, 0.0, -7.0, 0.0, 3.0, 0.0],
    [0.0, -1.5, 0.0, 5.5, 0.0, -6.5, 0.0, 2.5],
];

/// The `hermite-bump` family with `np` in `1..=4`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct HermiteBump {
    n_params: usize,
}

impl HermiteBump {
    /// The family with `n_params` bumps, or `None` outside `1..=4`.
    pub fn new(n_params: usize) -> Option<Self> {
        (1..=MAX_PARAMS)
            .contains(&n_params)
            .then_some(Self { n_params })
    }

    /// The first `n` bumps and their first and second derivatives in `o` at `o`.
    #[inline]
    fn bumps(o: f64, n: usize) -> [[f64; 3]; MAX_PARAMS] {
        let o2 = o * o;
        let b = 16.0 * (o2 - 2.0 * o2 * o + o2 * o2);
        let b1 = 16.0 * (2.0 * o - 6.0 * o2 + 4.0 * o2 * o);
        let b2 = 16.0 * (2.0 - 12.0 * o + 12.0 * o2);
        if n == 1 {
            return [[b, b1, b2], [0.0; 3], [0.0; 3], [0.0; 3]];
        }
        let x = 2.0 * o - 1.0;
        // 3 b x
        let f2 = [
            3.0 * b * x,
            3.0 * (b1 * x + 2.0 * b),
            3.0 * (b2 * x + 4.0 * b1),
        ];
        // b c with c = 3 x^2 - 1, c' = 12 x, c'' = 24 (derivatives in o)
        let (c, c1, c2) = (3.0 * x * x - 1.0, 12.0 * x, 24.0);
        let f3 = [b * c, b1 * c + b * c1, b2 * c + 2.0 * b1 * c1 + b * c2];
        // b P3 with P3 = (5 x^3 - 3 x) / 2, P3' = 15 x^2 - 3, P3'' = 60 x (in o)
        let (c, c1, c2) = (
            0.5 * (5.0 * x * x * x - 3.0 * x),
            15.0 * x * x - 3.0,
            60.0 * x,
        );
        let f4 = [b * c, b1 * c + b * c1, b2 * c + 2.0 * b1 * c1 + b * c2];
        [[b, b1, b2], f2, f3, f4]
    }

    /// The reference at `tau`, handing each bump's sensitivity to `sensitivity(i, d)`.
    #[inline(always)]
    fn reference(
        &self,
        xi0: &Vec2,
        xi_f: &Vec2,
        p: &[f64],
        tau_c: f64,
        tau: f64,
        mut sensitivity: impl FnMut(usize, RefPoint),
    ) -> RefPoint {
        let o = tau / tau_c;
        let inv = 1.0 / tau_c;
        let [mut pos, mut vel, mut acc] = Self::hermite(xi0, xi_f, tau_c, o);
        let n = self.n_params.min(p.len());
        let bumps = Self::bumps(o, n);
        for i in 0..n {
            let [f, f1, f2] = bumps[i];
            pos += p[i] * f;
            vel += p[i] * f1;
            acc += p[i] * f2;
            sensitivity(
                i,
                RefPoint {
                    pos: f,
                    vel: f1 * inv,
                    acc: f2 * inv * inv,
                },
            );
        }
        RefPoint {
            pos,
            vel: vel * inv,
            acc: acc * inv * inv,
        }
    }

    /// The Hermite join at `o` (value and first two derivatives in `o`).
    #[inline]
    fn hermite(xi0: &Vec2, xi_f: &Vec2, tau_c: f64, o: f64) -> [f64; 3] {
        let o2 = o * o;
        let o3 = o2 * o;
        let (a, b, c, d) = (xi0[0], tau_c * xi0[1], xi_f[0], tau_c * xi_f[1]);
        let pos = (2.0 * o3 - 3.0 * o2 + 1.0) * a
            + (o3 - 2.0 * o2 + o) * b
            + (-2.0 * o3 + 3.0 * o2) * c
            + (o3 - o2) * d;
        let vel = (6.0 * o2 - 6.0 * o) * a
            + (3.0 * o2 - 4.0 * o + 1.0) * b
            + (-6.0 * o2 + 6.0 * o) * c
            + (3.0 * o2 - 2.0 * o) * d;
        let acc = (12.0 * o - 6.0) * a
            + (6.0 * o - 4.0) * b
            + (-12.0 * o + 6.0) * c
            + (6.0 * o - 2.0) * d;
        [pos, vel, acc]
    }
}

impl TrajectoryFamily for HermiteBump {
    fn name(&self) -> &'static str {
        "hermite-bump"
    }

    fn n_params(&self) -> usize {
        self.n_params
    }

    fn eval(&self, xi0: &Vec2, xi_f: &Vec2, p: &[f64], tau_c: f64, tau: f64) -> RefPoint {
        // The tracking law calls this on every plant step: no sensitivities are written.
        self.reference(xi0, xi_f, p, tau_c, tau, |_, _| {})
    }

    fn basis(&self, tau_c: f64, tau: f64) -> Option<Basis> {
        let o = tau / tau_c;
        let inv = 1.0 / tau_c;
        let (o2, o3) = (o * o, o * o * o);
        // The Hermite cubics and their first two derivatives in o, for (a, b, c, d) =
        // (q0, tau_c q0', qf, tau_c qf').
        let h = [
            [
                2.0 * o3 - 3.0 * o2 + 1.0,
                6.0 * o2 - 6.0 * o,
                12.0 * o - 6.0,
            ],
            [o3 - 2.0 * o2 + o, 3.0 * o2 - 4.0 * o + 1.0, 6.0 * o - 4.0],
            [-2.0 * o3 + 3.0 * o2, -6.0 * o2 + 6.0 * o, -12.0 * o + 6.0],
            [o3 - o2, 3.0 * o2 - 2.0 * o, 6.0 * o - 2.0],
        ];
        let scale = [1.0, tau_c, 1.0, tau_c];
        let mut out = Basis::default();
        for i in 0..4 {
            out.join[i] = RefPoint {
                pos: h[i][0] * scale[i],
                vel: h[i][1] * scale[i] * inv,
                acc: h[i][2] * scale[i] * inv * inv,
            };
        }
        let bumps = Self::bumps(o, self.n_params);
        for k in 0..self.n_params {
            let [f, f1, f2] = bumps[k];
            out.bumps[k] = RefPoint {
                pos: f,
                vel: f1 * inv,
                acc: f2 * inv * inv,
            };
        }
        Some(out)
    }

    fn polynomial(&self, xi0: &Vec2, xi_f: &Vec2, p: &[f64], tau_c: f64) -> Option<Polynomial> {
        let ends = [xi0[0], tau_c * xi0[1], xi_f[0], tau_c * xi_f[1]];
        let n = self.n_params.min(p.len());
        let mut pos = [0.0; MAX_DEGREE + 1];
        for (k, c) in pos.iter_mut().enumerate() {
            for (e, join) in ends.iter().zip(&JOIN_IN_X) {
                *c += e * join[k];
            }
            for (pi, bump) in p[..n].iter().zip(&BUMPS_IN_X) {
                *c += pi * bump[k];
            }
        }
        Some(Polynomial::new(tau_c, pos))
    }

    fn eval_with_sensitivity(
        &self,
        xi0: &Vec2,
        xi_f: &Vec2,
        p: &[f64],
        tau_c: f64,
        tau: f64,
        dp: &mut [RefPoint],
    ) -> RefPoint {
        self.reference(xi0, xi_f, p, tau_c, tau, |i, d| dp[i] = d)
    }
}
