//! Under-actuated Lagrangian machines `M(q) q'' + h(q, q') = S u + ext`, with
//! `h = N(q, q') q' + G(q) + D q'`.
//!
//! Every machine has one actuated coordinate and one or two unactuated ones, ordered
//! `q = (q_a, q_na)` with `S = e_1` (the collocated convention of the paper). The state
//! is stored with a fixed capacity of three degrees of freedom, interleaved as in the
//! CSV files: `x = (q_a, q_a', q_na1, q_na1', q_na2, q_na2')`, so `xi = x[0..2]` and
//! `eta = x[2..2 dof]`; entries past `2 dof` are zero. Fixed capacity keeps every hot
//! path allocation-free and lets one simulation type run every machine; the NMPC's
//! prediction is still sized at compile time (see `control::nmpc::prediction`).
//!
//! A machine file implements [`UnderactuatedSystem`]: `M` and `h` once, generic over a
//! [`Real`] scalar, and `V`. Energy, accelerations, the partial feedback linearisation
//! and its exact Jacobian (by dual numbers) follow; a machine may override the hot ones
//! with closed forms (tests check they agree). Front ends use the object-safe
//! [`Model`], implemented for every system.

#[allow(unused_imports)]
use crate::prelude::*;
/// Read-only accessors `pub fn name(&self) -> f64` for parameter fields a model keeps
/// private because constants derived from them at construction would go stale if they
/// were changed.
macro_rules! parameter_getters {
    ($($(#[$doc:meta])* $name:ident),* $(,)?) => {
        $($(#[$doc])* #[inline] pub fn $name(&self) -> f64 { self.$name })*
    };
}

// The model files as modules, each re-exported (written by the build script: a machine's
// model is its file, listed nowhere else).
include!(concat!(env!("OUT_DIR"), "/models.rs"));

use crate::math::abs_le;
use crate::real::{Dual, Real};
use crate::store::{own_as, Own};
use nalgebra::{SMatrix, SVector};

/// Most degrees of freedom of any machine.
pub const MAX_DOF: usize = 3;
/// Most unactuated coordinates of any machine.
pub const MAX_UNACTUATED: usize = MAX_DOF - 1;
/// Length of the state vector (fixed capacity).
pub const STATE_LEN: usize = 2 * MAX_DOF;
/// Most entries of `eta`.
pub const MAX_ETA: usize = 2 * MAX_UNACTUATED;

/// Full state `(q_a, q_a', q_na1, q_na1', q_na2, q_na2')`; entries past `2 dof` are zero.
pub type State = SVector<f64, STATE_LEN>;
/// A 2-vector (`xi`, or a 2-D point).
pub type Vec2 = SVector<f64, 2>;
/// Generalised forces or accelerations (entries past `dof` are zero).
pub type Vec3 = SVector<f64, MAX_DOF>;
/// A mass matrix (identity past `dof`).
pub type Mat3 = SMatrix<f64, MAX_DOF, MAX_DOF>;
/// `eta` with fixed capacity (entries past `2 (dof - 1)` are zero).
pub type Eta = SVector<f64, MAX_ETA>;

/// A state from its entries in CSV order (missing ones are zero).
pub fn state(values: &[f64]) -> State {
    let mut x = State::zeros();
    for (d, v) in x.iter_mut().zip(values) {
        *d = *v;
    }
    x
}

/// Actuated sub-state `xi = (q_a, q_a')`.
#[inline]
pub fn xi(x: &State) -> Vec2 {
    Vec2::new(x[0], x[1])
}

/// Unactuated sub-state `eta = (q_na1, q_na1', q_na2, q_na2')` (CSV order).
#[inline]
pub fn eta(x: &State) -> Eta {
    Eta::new(x[2], x[3], x[4], x[5])
}

/// `M(q)` and `h(q, q')` in some scalar (entries past `dof` are ignored).
#[derive(Clone, Copy, Debug)]
pub struct Equations<T> {
    /// The mass matrix.
    pub m: [[T; MAX_DOF]; MAX_DOF],
    /// The bias forces `N q' + G + D q'`.
    pub h: [T; MAX_DOF],
}

impl<T: Real> Equations<T> {
    /// All zero, to fill in.
    pub fn zero() -> Self {
        Self {
            m: [[T::cst(0.0); MAX_DOF]; MAX_DOF],
            h: [T::cst(0.0); MAX_DOF],
        }
    }
}

/// The partial feedback linearisation at a state: `q_na'' = Z(x, v)` and the input
/// `u = Psi(x, v)` that gives `q_a'' = v`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Pfl {
    /// `Z`, one entry per unactuated coordinate.
    pub z: [f64; MAX_UNACTUATED],
    /// `Psi(x, v)`.
    pub u: f64,
}

/// [`Pfl`] with the exact partial derivatives of `Z`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PflJacobian {
    /// `Z`.
    pub z: [f64; MAX_UNACTUATED],
    /// `dZ_i / dx_j` in state (CSV) order.
    pub dz_dx: [[f64; STATE_LEN]; MAX_UNACTUATED],
    /// `dZ_i / dv`.
    pub dz_dv: [f64; MAX_UNACTUATED],
    /// `Psi(x, v)`.
    pub u: f64,
    /// `dPsi / dx_j` in state (CSV) order.
    pub du_dx: [f64; STATE_LEN],
    /// `dPsi / dv`.
    pub du_dv: f64,
}

/// The sine and cosine of one angle carried along a prediction, so that most RK4 stages
/// need no `sin_cos`: an angle near the anchor gets them by the addition formula from
/// a short series of the (small) offset, exact to an ulp. The anchor advances node by
/// node and is re-anchored by an exact `sin_cos` every [`Self::CHAIN`] nodes, so
/// rounding cannot accumulate.
#[derive(Clone, Copy, Debug, Default)]
pub struct TrigAnchor {
    angle: f64,
    sin: f64,
    cos: f64,
    chained: u32,
    valid: bool,
}

impl TrigAnchor {
    /// Largest offset served by the series (its truncation error is below 4e-19 there).
    pub const REACH: f64 = 0.03;
    /// Largest offset served by the short series (truncation below 1e-17 there).
    pub const TINY: f64 = 1e-3;
    /// Nodes advanced by the addition formula before an exact re-anchoring.
    pub const CHAIN: u32 = 8;

    /// Angles of at most this take `sin_cos`, which returns `(angle, 1)` for them in a few
    /// instructions (libm's threshold is `2^-27 sqrt 2`), cheaper than the series.
    pub const EXACT_BELOW: f64 = 1e-8;

    /// `(sin, cos)` of `angle`, from the anchor when it is near.
    #[inline(always)]
    pub fn near(&self, angle: f64) -> (f64, f64) {
        let d = angle - self.angle;
        // The anchor's own angle again (the accelerations of a saturated input at the
        // state whose PFL set it): its values, as the series would give them.
        if self.valid && d.to_bits() == 0 {
            return (self.sin, self.cos);
        }
        if self.valid && abs_le(d, Self::REACH) && !abs_le(angle, Self::EXACT_BELOW) {
            let (sd, cd) = small_sin_cos(d);
            (self.sin * cd + self.cos * sd, self.cos * cd - self.sin * sd)
        } else {
            crate::math::sin_cos(angle)
        }
    }

    /// `(sin, cos)` of `angle`, which becomes the anchor.
    #[inline(always)]
    pub fn advance(&mut self, angle: f64) -> (f64, f64) {
        let d = angle - self.angle;
        let (s, c) = if self.valid && self.chained < Self::CHAIN && abs_le(d, Self::REACH) {
            self.chained += 1;
            self.near(angle)
        } else {
            self.chained = 0;
            crate::math::sin_cos(angle)
        };
        *self = Self {
            angle,
            sin: s,
            cos: c,
            chained: self.chained,
            valid: true,
        };
        (s, c)
    }
}

/// `(sin d, cos d)` for `|d| <= REACH` by their Taylor series: to `d^3` and `d^4` within
/// `TINY` (a plant step's stages; truncation below 1e-17), else to `d^7` and `d^8`
/// (below 4e-19), in Estrin's form to keep the dependency chain short.
#[inline(always)]
fn small_sin_cos(d: f64) -> (f64, f64) {
    let d2 = d * d;
    if abs_le(d, TrigAnchor::TINY) {
        return (
            d - d * d2 * (1.0 / 6.0),
            (1.0 - d2 * 0.5) + d2 * d2 * (1.0 / 24.0),
        );
    }
    let d4 = d2 * d2;
    let s = d * ((1.0 - d2 * (1.0 / 6.0)) + d4 * (1.0 / 120.0 - d2 * (1.0 / 5040.0)));
    let c = (1.0 - d2 * 0.5) + d4 * ((1.0 / 24.0 - d2 * (1.0 / 720.0)) + d4 * (1.0 / 40320.0));
    (s, c)
}

/// Most angles whose sines and cosines a machine's equations take (the double
/// cart-pole's `theta1`, `theta2` and `theta1 - theta2`; a two-link arm's `q1`, `q2` and
/// `q1 + q2`).
pub const MAX_ANGLES: usize = 3;

/// The sines and cosines of a machine's angles (numbered by the machine, at most
/// [`MAX_ANGLES`]) as its equations take them: exactly, or, along an RK4 integration,
/// from one [`TrigAnchor`] per angle, so that most stages need no `sin_cos`. One place
/// for every machine: the plant's steps, the prediction's stages and the input's
/// half-step-ahead evaluation all carry one.
#[derive(Clone, Copy, Debug, Default)]
pub struct Trig {
    // None: `sin_cos` each time (a tag to set, not 100 bytes: most evaluations are exact).
    anchors: Option<Anchors>,
}

/// The anchors of an integration, and whether the next evaluation is a node.
#[derive(Clone, Copy, Debug, Default)]
struct Anchors {
    at: [TrigAnchor; MAX_ANGLES],
    node: bool,
}

impl Trig {
    /// `sin_cos` every time (every evaluation that is not part of an integration).
    #[inline(always)]
    pub fn exact() -> Self {
        Self { anchors: None }
    }

    /// Anchors to carry along an integration, none set yet: the first node's angles are
    /// computed exactly and become the anchors.
    #[inline(always)]
    pub fn anchored() -> Self {
        Self {
            anchors: Some(Anchors {
                node: true,
                ..Anchors::default()
            }),
        }
    }

    /// The next evaluation is an RK4 node (`node`: the angles advance their anchors) or
    /// a later stage (the angles are near them). Ignored by [`Trig::exact`].
    #[inline(always)]
    pub fn at_stage(&mut self, node: bool) -> &mut Self {
        if let Some(a) = &mut self.anchors {
            a.node = node;
        }
        self
    }

    /// `(sin, cos)` of `angle`, the machine's angle number `i`, inlined (a machine's
    /// hand-written closed forms: the ECP 505's).
    #[inline(always)]
    pub fn sin_cos(&mut self, i: usize, angle: f64) -> (f64, f64) {
        match &mut self.anchors {
            None => crate::math::sin_cos(angle),
            Some(a) if a.node => a.at[i].advance(angle),
            Some(a) => a.at[i].near(angle),
        }
    }

    /// [`Trig::sin_cos`] out of line, as the equations written once for every scalar
    /// take it ([`Real::sin_cos_of`]): inlined into each machine's equations at each
    /// lane count it made the predictions slower (up to 60 % on the reaction wheel, on the
    /// desktop) and a board's firmware too large for its flash.
    #[inline(never)]
    pub fn sin_cos_outlined(&mut self, i: usize, angle: f64) -> (f64, f64) {
        self.sin_cos(i, angle)
    }
}

/// Which of the actuated coordinate and its rate a machine's `M(q)` and `h(q, q')` do
/// not depend on ([`UnderactuatedSystem::UNUSED`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Unused {
    /// `q_a` (a cart's position on a level track, a wheel's or a Furuta arm's angle).
    pub q_a: bool,
    /// `q_a'` (no friction on it and no Coriolis term of it).
    pub q_a_rate: bool,
}

/// The equations of one machine: the part a machine file writes.
pub trait UnderactuatedSystem: Clone + Send + Sync + 'static {
    /// Degrees of freedom (2 or 3).
    const DOF: usize;

    /// `M(q)` and `h(q, q')`, in order `(q_a, q_na)`, with the sines and cosines of the
    /// machine's angles from `trig` ([`Real::sin_cos_of`]: angle `i` is the machine's
    /// own numbering, below [`MAX_ANGLES`]).
    fn equations<T: Real>(
        &self,
        q: &[T; MAX_DOF],
        qd: &[T; MAX_DOF],
        trig: &mut Trig,
    ) -> Equations<T>;

    /// Which of `q_a` and `q_a'` the equations leave out: their dual-number Jacobians
    /// seed no lane for those (a third fewer lanes on the double cart-pole), whose
    /// columns are zero. A wrong claim gives a zero column where the derivative is not,
    /// which `tests/machines.rs`'s comparison with central differences finds.
    const UNUSED: Unused = Unused {
        q_a: false,
        q_a_rate: false,
    };

    /// Potential energy `V(q)`.
    fn potential(&self, q: &[f64; MAX_DOF]) -> f64;

    /// Accelerations under input `u` and external generalised forces `ext`.
    fn accelerations(&self, x: &State, u: f64, ext: &Vec3) -> Vec3 {
        generic_acceleration(self, x, u, ext, &mut Trig::exact())
    }

    /// [`Self::accelerations`] at an RK4 stage of a plant step: at its first stage
    /// (`node`) the angles anchor `trig`, at the others they are near it.
    #[inline(always)]
    fn accelerations_along(
        &self,
        x: &State,
        u: f64,
        ext: &Vec3,
        node: bool,
        trig: &mut Trig,
    ) -> Vec3 {
        generic_acceleration(self, x, u, ext, trig.at_stage(node))
    }

    /// The partial feedback linearisation at `x` for `q_a'' = v`.
    fn linearise(&self, x: &State, v: f64) -> Pfl {
        generic_pfl(self, x, v, &mut Trig::exact())
    }

    /// [`Self::linearise`] with the angles of `trig` at an RK4 node (`node`) or near one
    /// (the tracking input half a plant step ahead of the measured state).
    #[inline(always)]
    fn linearise_at_stage(&self, x: &State, v: f64, node: bool, trig: &mut Trig) -> Pfl {
        generic_pfl(self, x, v, trig.at_stage(node))
    }

    /// The PFL's Jacobian with the sines and cosines of `trig`: with `full`, the PFL and
    /// the Jacobians of `Z` and of the input; without, `Z` and its Jacobian only (the
    /// input's fields may be left zero: the prediction's inner RK4 stages need no more).
    /// The one hook for a machine's closed form (`tests/machines.rs` holds each to the
    /// dual numbers); by default the dual numbers' whole Jacobian whatever `full`.
    #[inline(always)]
    fn pfl_jacobian_by(&self, x: &State, v: f64, trig: &mut Trig, full: bool) -> PflJacobian {
        let _ = full;
        generic_pfl_jacobian(self, x, v, trig)
    }
}

/// Split a state into coordinates and velocities.
#[inline]
fn split<T: Real>(x: &State, dof: usize, seed: impl Fn(f64, usize) -> T) -> [[T; MAX_DOF]; 2] {
    let mut q = [T::cst(0.0); MAX_DOF];
    let mut qd = [T::cst(0.0); MAX_DOF];
    for j in 0..dof {
        q[j] = seed(x[2 * j], j);
        qd[j] = seed(x[2 * j + 1], dof + j);
    }
    [q, qd]
}

/// Solve `a y = b` for `n` = 1, 2 or 3 unknowns by Cramer's rule (`a` is SPD).
#[inline]
pub fn solve_small(a: &[[f64; MAX_DOF]; MAX_DOF], b: &[f64; MAX_DOF], n: usize) -> [f64; MAX_DOF] {
    match n {
        1 => [b[0] / a[0][0], 0.0, 0.0],
        2 => {
            let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
            [
                (a[1][1] * b[0] - a[0][1] * b[1]) / det,
                (a[0][0] * b[1] - a[1][0] * b[0]) / det,
                0.0,
            ]
        }
        _ => {
            // LDL^T of the lower triangle, without pivoting: backward stable for an SPD
            // matrix (every mass matrix), and on a board a third of a pivoted LU's
            // instructions. A zero pivot gives infinities and NaNs, as a singular LU did.
            let inv0 = 1.0 / a[0][0];
            let l10 = a[1][0] * inv0;
            let l20 = a[2][0] * inv0;
            let d1 = a[1][1] - l10 * a[1][0];
            let inv1 = 1.0 / d1;
            let l21 = (a[2][1] - l20 * a[1][0]) * inv1;
            let inv2 = 1.0 / (a[2][2] - l20 * a[2][0] - l21 * l21 * d1);
            // L z = b, then D w = z and L^T y = w.
            let z1 = b[1] - l10 * b[0];
            let z2 = b[2] - l20 * b[0] - l21 * z1;
            let y2 = z2 * inv2;
            let y1 = z1 * inv1 - l21 * y2;
            let y0 = b[0] * inv0 - l10 * y1 - l20 * y2;
            [y0, y1, y2]
        }
    }
}

/// Accelerations from `M` and `h` (the default of [`UnderactuatedSystem::accelerations`]).
pub fn generic_acceleration<S: UnderactuatedSystem>(
    s: &S,
    x: &State,
    u: f64,
    ext: &Vec3,
    trig: &mut Trig,
) -> Vec3 {
    let n = S::DOF;
    let [q, qd] = split::<f64>(x, n, |v, _| v);
    let e = s.equations(&q, &qd, trig);
    let mut rhs = [0.0; MAX_DOF];
    for i in 0..n {
        rhs[i] = ext[i] - e.h[i];
    }
    rhs[0] += u;
    let y = solve_small(&e.m, &rhs, n);
    Vec3::new(y[0], y[1], y[2])
}

/// The unactuated block `M_uu` and right-hand side `M_ua v + h_u` of the PFL.
#[inline]
fn unactuated_block(
    m: &[[f64; MAX_DOF]; MAX_DOF],
    h: &[f64; MAX_DOF],
    v: f64,
    n: usize,
) -> ([[f64; MAX_DOF]; MAX_DOF], [f64; MAX_DOF]) {
    let mut muu = [[0.0; MAX_DOF]; MAX_DOF];
    let mut rhs = [0.0; MAX_DOF];
    for i in 1..n {
        for j in 1..n {
            muu[i - 1][j - 1] = m[i][j];
        }
        rhs[i - 1] = m[i][0] * v + h[i];
    }
    (muu, rhs)
}

/// The PFL from `M` and `h` (the default of [`UnderactuatedSystem::linearise`]).
pub fn generic_pfl<S: UnderactuatedSystem>(s: &S, x: &State, v: f64, trig: &mut Trig) -> Pfl {
    let n = S::DOF;
    let [q, qd] = split::<f64>(x, n, |v, _| v);
    let e = s.equations(&q, &qd, trig);
    let (muu, rhs) = unactuated_block(&e.m, &e.h, v, n);
    let y = solve_small(&muu, &rhs, n - 1);
    let mut z = [0.0; MAX_UNACTUATED];
    let mut u = e.m[0][0] * v + e.h[0];
    for i in 0..n - 1 {
        z[i] = -y[i];
        u += e.m[0][i + 1] * z[i];
    }
    Pfl { z, u }
}

/// The PFL and the exact Jacobian of `Z` by dual numbers (the default of
/// [`UnderactuatedSystem::pfl_jacobian_by`]).
pub fn generic_pfl_jacobian<S: UnderactuatedSystem>(
    s: &S,
    x: &State,
    v: f64,
    trig: &mut Trig,
) -> PflJacobian {
    // One lane per coordinate and rate the equations use (a constant per machine: one
    // arm survives).
    match 2 * S::DOF - S::UNUSED.q_a as usize - S::UNUSED.q_a_rate as usize {
        2 => pfl_jacobian_lanes::<S, 2>(s, x, v, trig),
        3 => pfl_jacobian_lanes::<S, 3>(s, x, v, trig),
        4 => pfl_jacobian_lanes::<S, 4>(s, x, v, trig),
        5 => pfl_jacobian_lanes::<S, 5>(s, x, v, trig),
        _ => pfl_jacobian_lanes::<S, 6>(s, x, v, trig),
    }
}

/// The state entry of the dual numbers' lane `lane` when the lanes are the coordinates
/// then the rates the equations use (`n` degrees of freedom).
#[inline(always)]
const fn lane_column(lane: usize, n: usize, unused: Unused) -> usize {
    let coords = n - unused.q_a as usize;
    if lane < coords {
        2 * (lane + unused.q_a as usize)
    } else {
        2 * (lane - coords + unused.q_a_rate as usize) + 1
    }
}

/// The lane that `split`'s entry `i` (coordinates `0..n`, then rates) is seeded in, if any.
#[inline(always)]
const fn entry_lane(i: usize, n: usize, unused: Unused) -> Option<usize> {
    // Coordinate or rate `j`; the lanes of the coordinates the equations use come first.
    let (j, skip, before) = if i < n {
        (i, unused.q_a, 0)
    } else {
        (i - n, unused.q_a_rate, n - unused.q_a as usize)
    };
    if skip && j == 0 {
        None
    } else {
        Some(before + j - skip as usize)
    }
}

fn pfl_jacobian_lanes<S: UnderactuatedSystem, const K: usize>(
    s: &S,
    x: &State,
    v: f64,
    trig: &mut Trig,
) -> PflJacobian {
    let n = S::DOF;
    let nu = n - 1;
    let [q, qd] = split::<Dual<K>>(x, n, |v, i| match entry_lane(i, n, S::UNUSED) {
        Some(lane) => Dual::seed(v, lane),
        None => Dual::cst(v),
    });
    let e = s.equations(&q, &qd, trig);
    let m = e.m.map(|row| row.map(|d| d.re));
    let h = e.h.map(|d| d.re);
    let (muu, rhs) = unactuated_block(&m, &h, v, n);
    let y = solve_small(&muu, &rhs, nu);
    let mut out = PflJacobian::default();
    let mut u = m[0][0] * v + h[0];
    for i in 0..nu {
        out.z[i] = -y[i];
        u += m[0][i + 1] * out.z[i];
    }
    out.u = u;
    // d(M_ua v + M_uu Z + h_u)/d lane = 0 gives M_uu dZ = -(dM_ua v + dM_uu Z + dh_u).
    // The columns of the unused entries stay zero.
    for lane in 0..K {
        let mut r = [0.0; MAX_DOF];
        for i in 0..nu {
            let row = &e.m[i + 1];
            let mut acc = row[0].du[lane] * v + e.h[i + 1].du[lane];
            for j in 0..nu {
                acc += row[j + 1].du[lane] * out.z[j];
            }
            r[i] = acc;
        }
        let dz = solve_small(&muu, &r, nu);
        let col = lane_column(lane, n, S::UNUSED);
        for i in 0..nu {
            out.dz_dx[i][col] = -dz[i];
        }
    }
    let mut mua = [0.0; MAX_DOF];
    for i in 0..nu {
        mua[i] = m[i + 1][0];
    }
    let dv = solve_small(&muu, &mua, nu);
    out.du_dv = m[0][0];
    for i in 0..nu {
        out.dz_dv[i] = -dv[i];
        out.du_dv += m[0][i + 1] * out.dz_dv[i];
    }
    // Psi = M_aa v + M_au Z + h_a, differentiated along each lane.
    for lane in 0..K {
        let col = lane_column(lane, n, S::UNUSED);
        let row = &e.m[0];
        let mut acc = row[0].du[lane] * v + e.h[0].du[lane];
        for i in 0..nu {
            acc += row[i + 1].du[lane] * out.z[i] + m[0][i + 1] * out.dz_dx[i][col];
        }
        out.du_dx[col] = acc;
    }
    out
}

/// A machine's model as the simulation, the analyses and the front ends use it.
pub trait Model: Send + Sync {
    /// Degrees of freedom.
    fn dof(&self) -> usize;
    /// `M(q)` (identity past `dof`).
    fn mass_matrix(&self, x: &State) -> Mat3;
    /// `h(q, q')` (zero past `dof`).
    fn bias(&self, x: &State) -> Vec3;
    /// Potential energy `V`.
    fn potential_energy(&self, x: &State) -> f64;
    /// Accelerations under input `u` and external generalised forces `ext`.
    fn acceleration(&self, x: &State, u: f64, ext: &Vec3) -> Vec3;
    /// The PFL at `x` for `q_a'' = v`.
    fn pfl(&self, x: &State, v: f64) -> Pfl;
    /// The PFL with the Jacobian of `Z`.
    fn pfl_jacobian(&self, x: &State, v: f64) -> PflJacobian;
    /// `Z` and its Jacobian; the input's fields may be left zero.
    fn pfl_z_jacobian(&self, x: &State, v: f64) -> PflJacobian {
        self.pfl_jacobian(x, v)
    }
    /// The accelerations at an RK4 node or near one (see
    /// [`UnderactuatedSystem::accelerations_along`]).
    fn acceleration_at_stage(
        &self,
        x: &State,
        u: f64,
        ext: &Vec3,
        node: bool,
        trig: &mut Trig,
    ) -> Vec3 {
        let _ = (node, trig);
        self.acceleration(x, u, ext)
    }
    /// The PFL at an RK4 node or near one (see [`UnderactuatedSystem::linearise_at_stage`]).
    fn pfl_at_stage(&self, x: &State, v: f64, node: bool, trig: &mut Trig) -> Pfl {
        let _ = (node, trig);
        self.pfl(x, v)
    }
    /// The Jacobian of a prediction's RK4 stage: at a node (whose angles advance `trig`)
    /// the whole, elsewhere (near `trig`) `Z`'s (see
    /// [`UnderactuatedSystem::pfl_jacobian_by`]).
    fn pfl_jacobian_along(&self, x: &State, v: f64, node: bool, trig: &mut Trig) -> PflJacobian {
        let _ = trig;
        if node {
            self.pfl_jacobian(x, v)
        } else {
            self.pfl_z_jacobian(x, v)
        }
    }
    /// Which of `q_a` and `q_a'` the equations leave out
    /// ([`UnderactuatedSystem::UNUSED`]): the Jacobians' columns of those are zero.
    fn unused(&self) -> Unused {
        Unused {
            q_a: false,
            q_a_rate: false,
        }
    }
    /// An owned copy.
    fn clone_box(&self) -> Own<dyn Model>;
    /// The exact linearisation `A = d x'/d x`, `B = d x'/d u` at `(x, u)`, from the
    /// equations evaluated in dual numbers (zero past `2 dof`).
    fn linearisation_exact(&self, x: &State, u: f64)
        -> (SMatrix<f64, STATE_LEN, STATE_LEN>, State);

    /// Kinetic energy `T = q'^T M q' / 2`.
    fn kinetic_energy(&self, x: &State) -> f64 {
        let n = self.dof();
        let m = self.mass_matrix(x);
        let mut t = 0.0;
        for i in 0..n {
            for j in 0..n {
                t += x[2 * i + 1] * m[(i, j)] * x[2 * j + 1];
            }
        }
        0.5 * t
    }

    /// Total mechanical energy `T + V`.
    fn energy(&self, x: &State) -> f64 {
        self.kinetic_energy(x) + self.potential_energy(x)
    }

    /// One RK4 plant step of `dt` under input `u` and external forces `ext` held over
    /// it: one dynamic call per step, its stages statically dispatched. A function of
    /// its arguments alone (a run restarted from a state repeats itself bit for bit).
    fn step(&self, x: &State, u: f64, ext: &Vec3, dt: f64) -> State {
        crate::integrate::rk4_step(x, dt, |y| self.derivative(y, u, ext))
    }

    /// State derivative `x'` under input `u` and external generalised forces `ext`.
    #[inline]
    fn derivative(&self, x: &State, u: f64, ext: &Vec3) -> State {
        let a = self.acceleration(x, u, ext);
        let mut d = State::zeros();
        for j in 0..self.dof() {
            d[2 * j] = x[2 * j + 1];
            d[2 * j + 1] = a[j];
        }
        d
    }

    /// The input `u = Psi(x, v)` that gives `q_a'' = v` exactly.
    fn pfl_input(&self, x: &State, v: f64) -> f64 {
        self.pfl(x, v).u
    }
}

/// A model behind one dynamic call per method, with a way to rebuild it from new
/// parameters: the NMPC over it is one instance of its code for every machine (a
/// board's flash holds one, not seven), with the same bits as over the machine itself.
pub struct DynModel {
    inner: Own<dyn Model>,
    build: fn(&[f64]) -> Own<dyn Model>,
}

impl DynModel {
    /// `build(values)`, remembering `build`.
    pub fn new(build: fn(&[f64]) -> Own<dyn Model>, values: &[f64]) -> Self {
        Self {
            inner: build(values),
            build,
        }
    }

    /// The same machine with other parameters.
    pub fn rebuilt(&self, values: &[f64]) -> Self {
        Self::new(self.build, values)
    }
}

// Every method forwards, the provided ones too: the machine's own overrides are used.
impl Model for DynModel {
    fn dof(&self) -> usize {
        self.inner.dof()
    }
    fn unused(&self) -> Unused {
        self.inner.unused()
    }
    fn mass_matrix(&self, x: &State) -> Mat3 {
        self.inner.mass_matrix(x)
    }
    fn bias(&self, x: &State) -> Vec3 {
        self.inner.bias(x)
    }
    fn potential_energy(&self, x: &State) -> f64 {
        self.inner.potential_energy(x)
    }
    fn acceleration(&self, x: &State, u: f64, ext: &Vec3) -> Vec3 {
        self.inner.acceleration(x, u, ext)
    }
    fn pfl(&self, x: &State, v: f64) -> Pfl {
        self.inner.pfl(x, v)
    }
    fn pfl_jacobian(&self, x: &State, v: f64) -> PflJacobian {
        self.inner.pfl_jacobian(x, v)
    }
    fn pfl_z_jacobian(&self, x: &State, v: f64) -> PflJacobian {
        self.inner.pfl_z_jacobian(x, v)
    }
    fn acceleration_at_stage(
        &self,
        x: &State,
        u: f64,
        ext: &Vec3,
        node: bool,
        trig: &mut Trig,
    ) -> Vec3 {
        self.inner.acceleration_at_stage(x, u, ext, node, trig)
    }
    fn pfl_at_stage(&self, x: &State, v: f64, node: bool, trig: &mut Trig) -> Pfl {
        self.inner.pfl_at_stage(x, v, node, trig)
    }
    fn pfl_jacobian_along(&self, x: &State, v: f64, node: bool, trig: &mut Trig) -> PflJacobian {
        self.inner.pfl_jacobian_along(x, v, node, trig)
    }
    fn clone_box(&self) -> Own<dyn Model> {
        self.inner.clone_box()
    }
    fn linearisation_exact(
        &self,
        x: &State,
        u: f64,
    ) -> (SMatrix<f64, STATE_LEN, STATE_LEN>, State) {
        self.inner.linearisation_exact(x, u)
    }
    fn kinetic_energy(&self, x: &State) -> f64 {
        self.inner.kinetic_energy(x)
    }
    fn energy(&self, x: &State) -> f64 {
        self.inner.energy(x)
    }
    fn step(&self, x: &State, u: f64, ext: &Vec3, dt: f64) -> State {
        self.inner.step(x, u, ext, dt)
    }
    fn derivative(&self, x: &State, u: f64, ext: &Vec3) -> State {
        self.inner.derivative(x, u, ext)
    }
    fn pfl_input(&self, x: &State, v: f64) -> f64 {
        self.inner.pfl_input(x, v)
    }
}

impl<S: UnderactuatedSystem> Model for S {
    // Always inlined: a constant, so code sized by it (the prediction's dispatch) keeps
    // only this machine's arms, also where the build optimises for size (a board).
    #[inline(always)]
    fn dof(&self) -> usize {
        S::DOF
    }

    #[inline(always)]
    fn unused(&self) -> Unused {
        S::UNUSED
    }

    fn mass_matrix(&self, x: &State) -> Mat3 {
        let [q, qd] = split::<f64>(x, S::DOF, |v, _| v);
        let e = self.equations(&q, &qd, &mut Trig::exact());
        Mat3::from_fn(|i, j| {
            if i < S::DOF && j < S::DOF {
                e.m[i][j]
            } else if i == j {
                1.0
            } else {
                0.0
            }
        })
    }

    fn bias(&self, x: &State) -> Vec3 {
        let [q, qd] = split::<f64>(x, S::DOF, |v, _| v);
        let e = self.equations(&q, &qd, &mut Trig::exact());
        Vec3::from_fn(|i, _| if i < S::DOF { e.h[i] } else { 0.0 })
    }

    fn potential_energy(&self, x: &State) -> f64 {
        let [q, _] = split::<f64>(x, S::DOF, |v, _| v);
        self.potential(&q)
    }

    #[inline]
    fn acceleration(&self, x: &State, u: f64, ext: &Vec3) -> Vec3 {
        self.accelerations(x, u, ext)
    }

    fn step(&self, x: &State, u: f64, ext: &Vec3, dt: f64) -> State {
        // The first stage anchors the angle's sine and cosine exactly; the others are
        // within dt |angle'| of it.
        let mut trig = Trig::anchored();
        let mut first = true;
        crate::integrate::rk4_step(x, dt, |y| {
            let a = self.accelerations_along(y, u, ext, first, &mut trig);
            first = false;
            let mut d = State::zeros();
            for j in 0..S::DOF {
                d[2 * j] = y[2 * j + 1];
                d[2 * j + 1] = a[j];
            }
            d
        })
    }

    #[inline]
    fn pfl(&self, x: &State, v: f64) -> Pfl {
        self.linearise(x, v)
    }

    #[inline]
    fn pfl_jacobian(&self, x: &State, v: f64) -> PflJacobian {
        self.pfl_jacobian_by(x, v, &mut Trig::exact(), true)
    }

    #[inline]
    fn pfl_z_jacobian(&self, x: &State, v: f64) -> PflJacobian {
        self.pfl_jacobian_by(x, v, &mut Trig::exact(), false)
    }

    #[inline]
    fn acceleration_at_stage(
        &self,
        x: &State,
        u: f64,
        ext: &Vec3,
        node: bool,
        trig: &mut Trig,
    ) -> Vec3 {
        self.accelerations_along(x, u, ext, node, trig)
    }

    #[inline]
    fn pfl_at_stage(&self, x: &State, v: f64, node: bool, trig: &mut Trig) -> Pfl {
        self.linearise_at_stage(x, v, node, trig)
    }

    #[inline(always)]
    fn pfl_jacobian_along(&self, x: &State, v: f64, node: bool, trig: &mut Trig) -> PflJacobian {
        // At a node the whole Jacobian (the input is constrained there), `Z`'s elsewhere.
        self.pfl_jacobian_by(x, v, trig.at_stage(node), node)
    }

    fn linearisation_exact(
        &self,
        x: &State,
        u: f64,
    ) -> (SMatrix<f64, STATE_LEN, STATE_LEN>, State) {
        exact_linearisation(self, x, u)
    }

    fn clone_box(&self) -> Own<dyn Model> {
        own_as!(self.clone(), dyn Model)
    }
}

impl Clone for Own<dyn Model> {
    fn clone(&self) -> Self {
        self.clone_box()
    }
}

/// `A = d x'/d x` and `B = d x'/d u` of `x' = (q', M(q)^-1 (u e_a - h(q, q')))` at
/// `(x, u)`, exactly: `M` and `h` in dual numbers seeded on the state (CSV order), then
/// `d q''/d x_j = M^-1 (-d h/d x_j - d M/d x_j q'')` and `d q''/d u = M^-1 e_a`.
pub fn exact_linearisation<S: UnderactuatedSystem>(
    s: &S,
    x: &State,
    u: f64,
) -> (SMatrix<f64, STATE_LEN, STATE_LEN>, State) {
    let n = S::DOF;
    // Seeds in CSV order: q_i is state 2 i, q_i' is 2 i + 1.
    let mut q = [Dual::<STATE_LEN>::cst(0.0); MAX_DOF];
    let mut qd = q;
    for j in 0..n {
        q[j] = Dual::seed(x[2 * j], 2 * j);
        qd[j] = Dual::seed(x[2 * j + 1], 2 * j + 1);
    }
    let e = s.equations(&q, &qd, &mut Trig::exact());
    let mut m = [[0.0; MAX_DOF]; MAX_DOF];
    let mut rhs = [0.0; MAX_DOF];
    for i in 0..n {
        for k in 0..n {
            m[i][k] = e.m[i][k].re;
        }
        rhs[i] = -e.h[i].re;
    }
    rhs[0] += u;
    let acc = solve_small(&m, &rhs, n);
    let mut a = SMatrix::<f64, STATE_LEN, STATE_LEN>::zeros();
    for i in 0..n {
        a[(2 * i, 2 * i + 1)] = 1.0;
    }
    for col in 0..2 * n {
        let mut r = [0.0; MAX_DOF];
        for i in 0..n {
            r[i] = -e.h[i].du[col];
            for k in 0..n {
                r[i] -= e.m[i][k].du[col] * acc[k];
            }
        }
        let d = solve_small(&m, &r, n);
        for i in 0..n {
            a[(2 * i + 1, col)] = d[i];
        }
    }
    let mut e0 = [0.0; MAX_DOF];
    e0[0] = 1.0;
    let d = solve_small(&m, &e0, n);
    let mut b = State::zeros();
    for i in 0..n {
        b[2 * i + 1] = d[i];
    }
    (a, b)
}

/// The linearisation `A = d x'/d x`, `B = d x'/d u` at `x` with `u = 0`.
pub fn linearisation(model: &dyn Model, x: &State) -> (SMatrix<f64, STATE_LEN, STATE_LEN>, State) {
    linearisation_at(model, x, 0.0)
}

/// The linearisation `A = d x'/d x`, `B = d x'/d u` at `(x, u)` (central differences on
/// the full model; used for eigenvalues and LQR, not in hot paths).
pub fn linearisation_at(
    model: &dyn Model,
    x: &State,
    u: f64,
) -> (SMatrix<f64, STATE_LEN, STATE_LEN>, State) {
    let n = 2 * model.dof();
    let mut a = SMatrix::<f64, STATE_LEN, STATE_LEN>::zeros();
    let ext = Vec3::zeros();
    for j in 0..n {
        let h = 1e-6 * (1.0 + x[j].abs());
        let (mut xp, mut xm) = (*x, *x);
        xp[j] += h;
        xm[j] -= h;
        let col = (model.derivative(&xp, u, &ext) - model.derivative(&xm, u, &ext)) / (2.0 * h);
        a.set_column(j, &col);
    }
    let h = 1e-6 * (1.0 + u.abs());
    let b = (model.derivative(x, u + h, &ext) - model.derivative(x, u - h, &ext)) / (2.0 * h);
    (a, b)
}

#[cfg(test)]
mod tests {
    use super::{entry_lane, lane_column, solve_small, Mat3, Unused, Vec3, MAX_DOF};

    proptest::proptest! {
        #[test]
        fn the_three_by_three_solve_is_the_pivoted_lus_on_spd_matrices(
            g in proptest::array::uniform9(-1.0..1.0f64),
            shift in 1e-3..10.0f64,
            b in proptest::array::uniform3(-100.0..100.0f64),
        ) {
            // A = G G^T + shift I is SPD, with condition numbers up to about 1e4.
            let gm = Mat3::from_row_slice(&g);
            let a = gm * gm.transpose() + Mat3::identity() * shift;
            let mut rows = [[0.0; MAX_DOF]; MAX_DOF];
            for (i, row) in rows.iter_mut().enumerate() {
                for (j, v) in row.iter_mut().enumerate() {
                    *v = a[(i, j)];
                }
            }
            let y = solve_small(&rows, &b, 3);
            let want = a.lu().solve(&Vec3::from_column_slice(&b)).unwrap();
            let scale = want.norm().max(1e-300);
            for i in 0..3 {
                proptest::prop_assert!((y[i] - want[i]).abs() <= 1e-10 * scale, "{:?} vs {:?}", y, want);
            }
            // And its residual is at rounding level.
            let r = a * Vec3::from_column_slice(&y) - Vec3::from_column_slice(&b);
            proptest::prop_assert!(r.norm() <= 1e-12 * (a.norm() * scale + Vec3::from_column_slice(&b).norm()));
        }
    }

    #[test]
    fn the_lanes_are_the_used_entries_in_order_and_name_their_columns() {
        for n in [2, 3] {
            for (q_a, q_a_rate) in [(false, false), (true, false), (false, true), (true, true)] {
                let unused = Unused { q_a, q_a_rate };
                // split's entries: coordinates 0..n (state column 2j), then rates (2j + 1).
                let column = |i: usize| if i < n { 2 * i } else { 2 * (i - n) + 1 };
                let mut lanes = 0;
                for i in 0..2 * n {
                    let skipped = (i == 0 && q_a) || (i == n && q_a_rate);
                    match entry_lane(i, n, unused) {
                        None => assert!(skipped, "n {n}, {unused:?}: entry {i}"),
                        Some(lane) => {
                            assert!(!skipped, "n {n}, {unused:?}: entry {i}");
                            assert_eq!(lane, lanes, "n {n}, {unused:?}: lanes in entry order");
                            assert_eq!(lane_column(lane, n, unused), column(i));
                            lanes += 1;
                        }
                    }
                }
                assert_eq!(lanes, 2 * n - q_a as usize - q_a_rate as usize);
            }
        }
    }
}
