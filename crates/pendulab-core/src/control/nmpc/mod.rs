//! The low-dimensional NMPC (paper, section 3).
//!
//! At each decision instant `t_k` the controller measures `x = (xi, eta)`, predicts
//! `eta(t_{k+1}) = F(eta(t_k), p, xi_f)` by integrating the unactuated dynamics along
//! the family's reference (exact tracking assumed: [`prediction`]), and picks
//! `p_k = argmin over |p_i| <= p_bound of ||F - eta_f||^2_Q` with the actuated and input
//! limits as exact-penalty residuals ([`optimizer`]). Over `[t_k, t_{k+1}]` it tracks the
//! chosen reference with `v = q_a_ref'' + kd (q_a_ref' - q_a') + kp (q_a_ref - q_a)` and
//! `u = Psi(x, v)` on its own model.
//!
//! The files follow OpEn's split: this one holds the settings, the plan in force and the
//! decision; `prediction` is one prediction with its sensitivities (the engine);
//! `optimizer` is the loop with its stopping rules and status. Everything lives in
//! fixed-size arrays: a decision allocates nothing.

#[allow(unused_imports)]
use crate::prelude::*;
#[cfg(feature = "std")]
mod cache;
mod linear;
mod optimizer;
mod prediction;

use linear::Anchor;
pub use linear::{FirstIterate, SectionLinear};

pub use prediction::Prediction;

use crate::control::Target;
use crate::family::{Basis, Polynomial, RefPoint, TrajectoryFamily, MAX_PARAMS};
use crate::machine::Rebuild;
use crate::model::{xi, Model, Pfl, State, Trig, Vec2, Vec3, MAX_ETA};
use crate::store::{list_from_fn, seq_of, try_list, List, Own, Seq};
use optimizer::Trace;
#[cfg(feature = "std")]
use web_time::Instant;

/// Most targets a board's NMPC takes (its settings hold them inline; the desktop's take
/// any number). The region's room for their linearisations is the tighter bound.
pub const BOARD_TARGETS: usize = 8;

/// Settings of the NMPC (the `[controller]` table of a preset, resolved on a machine).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct NmpcConfig {
    /// Decision period `tau_c` (s).
    pub tau_c: f64,
    /// Number of free trajectory parameters `np`.
    pub n_params: usize,
    /// Half-width of the parameter box: `|p_i| <= p_bound`.
    pub p_bound: f64,
    /// Diagonal of the weight `Q` on `eta - eta_f`, one entry per entry of eta (CSV order).
    pub q: [f64; MAX_ETA],
    /// Target sequence `(xi_f, eta_f)_1..m`, one per interval, cycled.
    pub targets: Seq<Target, BOARD_TARGETS>,
    /// Tracking stiffness `kp` (1/s^2).
    pub kp: f64,
    /// Tracking damping `kd` (1/s).
    pub kd: f64,
    /// RK4 steps of each prediction over `tau_c`.
    pub prediction_steps: usize,
    /// Most optimiser iterations per decision.
    pub max_iterations: usize,
    /// Stroke limit `|q_a|` the predicted reference must respect, if the machine has one.
    pub stroke_limit: Option<f64>,
    /// Speed limit `|q_a'|` the predicted reference must respect, if the machine has one.
    pub speed_limit: Option<f64>,
    /// Input limit the predicted input must respect, and the saturation of `u`.
    pub input_limit: f64,
    /// Room kept between the predicted reference and the actuated limit for tracking
    /// error (in the limit's unit).
    pub stroke_margin: f64,
    /// The actuated coordinate is cyclic: the family's end position floats.
    pub cyclic: bool,
    /// Compute `v` and `Psi` at the state predicted half a plant step ahead.
    pub zoh_compensation: bool,
    /// The plant step over which the input is held (s).
    pub dt: f64,
}

impl Default for NmpcConfig {
    fn default() -> Self {
        Self {
            tau_c: 0.5,
            n_params: 1,
            p_bound: 0.3,
            q: [1.0, 0.1, 0.0, 0.0],
            targets: seq_of(&[Target::ORIGIN]),
            kp: 400.0,
            kd: 40.0,
            prediction_steps: 40,
            max_iterations: 30,
            stroke_limit: Some(0.15),
            speed_limit: None,
            input_limit: 10.0,
            stroke_margin: 0.005,
            cyclic: false,
            zoh_compensation: false,
            dt: 0.001,
        }
    }
}

/// How a decision's optimisation ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum SolveStatus {
    /// The step or the projected gradient fell below tolerance.
    Converged,
    /// No damped step decreased the cost further (a minimiser to working precision).
    Stalled,
    /// `max_iterations` was reached.
    MaxIterations,
    /// No parameter in the box gave a finite prediction: there is no decision.
    NotFinite,
}

/// What one decision did.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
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
    /// Predicted `eta(t_{k+1})` (CSV order).
    pub predicted_eta: [f64; MAX_ETA],
    /// Index of the target aimed at.
    pub target: usize,
    /// Largest predicted `|q_a_ref|`.
    pub max_abs_qa_pred: f64,
    /// Largest predicted `|u|`.
    pub max_abs_input_pred: f64,
    /// Wall time of the decision (microseconds).
    pub solve_us: f64,
}

/// One prediction the optimiser made during a decision, in the order it made them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Iterate {
    /// The parameters predicted at (entries past `n_params` are zero).
    pub p: [f64; MAX_PARAMS],
    /// Cost there with the limits' penalty at its final weight (as the landscape shows).
    pub cost: f64,
    /// The penalty's part of `cost`.
    pub penalty: f64,
    /// The penalty weight of the optimiser's stage (1 in the final stage).
    pub weight: f64,
}

/// One node of a prediction over `[t_k, t_k + tau_c]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathNode {
    /// Time since `t_k` (s).
    pub tau: f64,
    /// The reference `q_a_ref`.
    pub q_a_ref: f64,
    /// Its speed `q_a_ref'`.
    pub q_a_ref_vel: f64,
    /// The input the controller's model needs to follow it (before saturation).
    pub input: f64,
    /// The predicted `eta` (CSV order; entries past `n_eta` are zero).
    pub eta: [f64; MAX_ETA],
}

impl DecisionReport {
    /// Did the decision produce a usable, finite `p`?
    pub fn is_finite(&self) -> bool {
        self.status != SolveStatus::NotFinite
            && self.cost.is_finite()
            && self.p.iter().all(|v| v.is_finite())
    }
}

/// The plan in force between two decisions.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Plan {
    t0: f64,
    xi0: Vec2,
    xi_f: Vec2,
    p: [f64; MAX_PARAMS],
    /// The interval's length when it was decided (settings changed live apply from the
    /// next decision: the reference in force keeps its own end).
    tau_c: f64,
    /// The reference over the interval, if the family is a polynomial (the tracking law
    /// reads it on every plant step; else it evaluates the family).
    polynomial: Option<Polynomial>,
}

/// The low-dimensional NMPC over a controller model `M`.
pub struct Nmpc<M: Model> {
    /// The controller's own model of the plant.
    pub model: M,
    /// The trajectory family.
    pub family: Own<dyn TrajectoryFamily>,
    /// Settings.
    pub config: NmpcConfig,
    plan: Plan,
    decisions: u64,
    /// The last decision towards each target (a limit cycle's decisions repeat per
    /// target, not from one interval to the next).
    anchors: List<Option<Anchor>>,
    /// The family's basis at the prediction's `2 prediction_steps + 1` RK4 times
    /// (`tau = j h / 2`), tabulated once per setting; empty when the family has no
    /// linear structure or the table would be large.
    pub(crate) grid: List<Basis>,
    /// Entries the grid has, stored or not (without `std` it is stored only when
    /// [`NmpcControl::keep_prediction_table`] finds the room).
    #[cfg(not(feature = "std"))]
    grid_len: usize,
    /// The section map's linearisation at each target (see [`SectionLinear`]).
    linear: List<Option<SectionLinear>>,
}

/// Most entries of the tabulated family basis (4097: 2048 prediction steps).
const MAX_GRID: usize = 4097;

/// Without `std` (a board's RAM) no table: [`grid_len`] says whether there would be.
#[cfg(not(feature = "std"))]
fn tabulate(_family: &dyn TrajectoryFamily, _config: &NmpcConfig) -> List<Basis> {
    List::new()
}

/// The family's basis at the prediction's RK4 times, if it has one.
#[cfg(feature = "std")]
fn tabulate(family: &dyn TrajectoryFamily, config: &NmpcConfig) -> List<Basis> {
    basis_table(family, config).unwrap_or_default()
}

/// The table of the family's basis at the prediction's RK4 times: `None` if the family
/// has no basis there, the table would pass [`MAX_GRID`] entries, or (on a board) the
/// region has no room for it, which leaves the region as it was.
fn basis_table(family: &dyn TrajectoryFamily, config: &NmpcConfig) -> Option<List<Basis>> {
    let mut taus = grid_taus(config)?;
    try_list(taus.len(), |_| family.basis(config.tau_c, taus.next()?))
}

/// The number of entries the table of the family's basis would have.
#[cfg(not(feature = "std"))]
fn grid_len(family: &dyn TrajectoryFamily, config: &NmpcConfig) -> usize {
    let Some(mut taus) = grid_taus(config) else {
        return 0;
    };
    let len = taus.len();
    if taus.all(|tau| family.basis(config.tau_c, tau).is_some()) {
        len
    } else {
        0
    }
}

/// The prediction's RK4 times the table of the family's basis is taken at (`None` if
/// it would pass [`MAX_GRID`] entries).
fn grid_taus(config: &NmpcConfig) -> Option<impl ExactSizeIterator<Item = f64>> {
    let n = config.prediction_steps.max(1);
    let h = config.tau_c / n as f64;
    (2 * n < MAX_GRID).then(|| (0..2 * n + 1).map(move |j| grid_tau(j, h)))
}

/// The prediction's RK4 time `j` (step `h`), exactly as the prediction forms it: step
/// `i`'s middle is `i h + h / 2` and its end `i h + h`.
#[inline]
fn grid_tau(j: usize, h: f64) -> f64 {
    let i = (j.max(1) - 1) / 2;
    match j {
        0 => 0.0,
        _ if j % 2 == 1 => i as f64 * h + 0.5 * h,
        _ => i as f64 * h + h,
    }
}

impl<M: Model> Nmpc<M> {
    /// A controller over `model` with `family` and `config` (validated by the preset layer).
    pub fn new(model: M, family: Own<dyn TrajectoryFamily>, config: NmpcConfig) -> Self {
        let mut nmpc = Self::unlinearised(model, family, config);
        nmpc.linear = nmpc.linearise_targets();
        nmpc
    }

    /// [`Self::new`], taking the section map's linearisation from a process-wide cache
    /// when controllers with the same settings (`key` names the model, its parameters,
    /// the family and the config) were built before.
    #[cfg(feature = "std")]
    pub fn with_cached_linearisation(
        model: M,
        family: Own<dyn TrajectoryFamily>,
        config: NmpcConfig,
        key: String,
    ) -> Self {
        let mut nmpc = Self::unlinearised(model, family, config);
        nmpc.linear = linear::CACHE.get_or_compute(key, || nmpc.linearise_targets());
        nmpc
    }

    /// The controller before its linearisation is known.
    fn unlinearised(model: M, family: Own<dyn TrajectoryFamily>, config: NmpcConfig) -> Self {
        let tau_c = config.tau_c;
        Self {
            grid: tabulate(family.as_ref(), &config),
            #[cfg(not(feature = "std"))]
            grid_len: grid_len(family.as_ref(), &config),
            linear: List::new(),
            anchors: list_from_fn(config.targets.len(), |_| None),
            model,
            family,
            config,
            plan: Plan {
                t0: 0.0,
                xi0: Vec2::zeros(),
                xi_f: Vec2::zeros(),
                p: [0.0; MAX_PARAMS],
                tau_c,
                polynomial: None,
            },
            decisions: 0,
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

    /// Entries of `eta` on this controller's model.
    #[inline(always)]
    pub fn n_eta(&self) -> usize {
        2 * (self.model.dof() - 1)
    }

    /// The `xi_f` the family ends on from `xi0`: the target's, or for a cyclic
    /// coordinate the position reached by a constant acceleration from `q_a'(t_k)` to the
    /// target speed, `q_a(t_k) + (q_a'(t_k) + q_a_f') tau_c / 2`.
    pub fn end_of_interval(&self, xi0: &Vec2, target: &Target) -> Vec2 {
        if self.config.cyclic {
            let v_f = target.xi_f[1];
            Vec2::new(xi0[0] + 0.5 * (xi0[1] + v_f) * self.config.tau_c, v_f)
        } else {
            target.xi()
        }
    }

    /// The decision [`Self::decide`] would take from `x` towards target `index`, without
    /// taking it (its `solve_us` is left at zero).
    pub fn decision(&self, x: &State, index: usize) -> DecisionReport {
        self.solve(x, index).0
    }

    /// The decision from `x` towards target `index`, with the prediction it rests on:
    /// the first iterate, then the optimiser.
    fn solve(&self, x: &State, index: usize) -> (DecisionReport, Prediction) {
        self.solve_traced(x, index, &mut Trace(None))
    }

    /// [`Self::solve`], recording the optimiser's predictions in `trace`.
    fn solve_traced(
        &self,
        x: &State,
        index: usize,
        trace: &mut Trace<'_>,
    ) -> (DecisionReport, Prediction) {
        let index = index % self.config.targets.len();
        let target = self.config.targets[index];
        let first = self.first_iterate(x, index);
        let (mut report, pred) = self.optimize_full(x, &target, &first.p, first.on_limit, trace);
        report.target = index;
        (report, pred)
    }

    /// [`Self::decision`] with every prediction the optimiser made, in order (as many
    /// as the report's `evaluations`).
    #[cfg(feature = "std")]
    pub fn decision_traced(&self, x: &State, index: usize) -> (DecisionReport, Vec<Iterate>) {
        let mut list = Vec::with_capacity(2 * self.config.max_iterations + 2);
        let report = self
            .solve_traced(x, index, &mut Trace(Some(&mut |i| list.push(i))))
            .0;
        (report, list)
    }

    /// The prediction from `x` towards `target` for `p`, with its path: the reference,
    /// the model's input and `eta` at every RK4 node (`prediction_steps + 1` of them).
    #[cfg(feature = "std")]
    pub fn prediction_path(
        &self,
        x: &State,
        target: &Target,
        p: &[f64],
    ) -> (Prediction, Vec<PathNode>) {
        let h = self.config.tau_c / self.config.prediction_steps.max(1) as f64;
        let mut path = Vec::with_capacity(self.config.prediction_steps.max(1) + 1);
        let pred = self.predict_each(x, target, p, &mut |n| {
            path.push(PathNode {
                tau: path.len() as f64 * h,
                q_a_ref: n.value[0],
                q_a_ref_vel: n.value[1],
                input: n.value[2],
                eta: n.eta,
            })
        });
        (pred, path)
    }

    /// The family member `p`'s reference from `x` towards `target` at `tau` into the
    /// interval.
    pub fn member_reference(&self, x: &State, target: &Target, p: &[f64], tau: f64) -> RefPoint {
        let xi0 = xi(x);
        let xi_f = self.end_of_interval(&xi0, target);
        let np = self.family.n_params();
        self.family
            .eval(&xi0, &xi_f, &p[..np], self.config.tau_c, tau)
    }

    /// Take the decision at `t_k = t` from the measured state `x` and start tracking it.
    pub fn decide(&mut self, x: &State, t: f64) -> DecisionReport {
        #[cfg(feature = "std")]
        let start = Instant::now();
        let target_index = self.next_target();
        let target = self.config.targets[target_index];
        #[cfg_attr(not(feature = "std"), allow(unused_mut))]
        let (mut report, pred) = self.solve(x, target_index);
        // A board times its decisions itself (instructions, not a clock).
        #[cfg(feature = "std")]
        {
            report.solve_us = start.elapsed().as_secs_f64() * 1e6;
        }
        if report.is_finite() && pred.sensitivity.iter().all(|v| v.is_finite()) {
            self.anchors[target_index] = Some(Anchor {
                x: *x,
                p: report.p,
                eta: pred.eta,
                sensitivity: pred.sensitivity,
            });
        }
        let xi0 = xi(x);
        let xi_f = self.end_of_interval(&xi0, &target);
        let np = self.family.n_params();
        self.plan = Plan {
            t0: t,
            xi0,
            xi_f,
            p: report.p,
            tau_c: self.config.tau_c,
            polynomial: self
                .family
                .polynomial(&xi0, &xi_f, &report.p[..np], self.config.tau_c),
        };
        self.decisions += 1;
        report
    }

    /// The reference in force at time `t` (held at its end past `t_k + tau_c`).
    pub fn reference(&self, t: f64) -> RefPoint {
        let tau = (t - self.plan.t0).clamp(0.0, self.plan.tau_c);
        if let Some(poly) = &self.plan.polynomial {
            return poly.at(tau);
        }
        let np = self.family.n_params();
        self.family.eval(
            &self.plan.xi0,
            &self.plan.xi_f,
            &self.plan.p[..np],
            self.plan.tau_c,
            tau,
        )
    }

    /// The PFL that tracks the reference from `x` at `t`, with the actuated acceleration
    /// `v` it asks for.
    /// The angles' sines and cosines come from `trig` at an RK4 node (`node`) or near one.
    #[inline]
    fn tracking(&self, x: &State, t: f64, node: bool, trig: &mut Trig) -> (Pfl, f64, RefPoint) {
        let r = self.reference(t);
        let c = &self.config;
        let v = r.acc + c.kd * (r.vel - x[1]) + c.kp * (r.pos - x[0]);
        (self.model.pfl_at_stage(x, v, node, trig), v, r)
    }

    /// The tracking input at `t` for the measured state `x`, before saturation. With
    /// zero-order-hold compensation it is computed at the state the model predicts half
    /// a plant step ahead, the middle of the step it is held over.
    pub fn input(&self, x: &State, t: f64) -> f64 {
        self.input_tracking(x, t).0
    }

    /// [`Nmpc::input`] and the reference at `t` it tracks ([`Nmpc::reference`]`(t)`,
    /// computed once: a board pays for each evaluation of the family).
    pub fn input_tracking(&self, x: &State, t: f64) -> (f64, RefPoint) {
        // The measured state's angles (exact) anchor those of the state half a step
        // ahead, which are within dt |angle'| / 2 of them.
        let mut trig = Trig::anchored();
        let (pfl, v, r) = self.tracking(x, t, true, &mut trig);
        let u = pfl.u;
        if !self.config.zoh_compensation || !u.is_finite() {
            return (u, r);
        }
        let half = 0.5 * self.config.dt;
        let lim = self.config.input_limit;
        // Unsaturated, the PFL's input gives q_a'' = v and q_na'' = Z by construction:
        // the model's accelerations are already known.
        let a = if u.abs() <= lim {
            let mut a = Vec3::zeros();
            a[0] = v;
            for (i, z) in pfl.z.iter().enumerate().take(self.model.dof() - 1) {
                a[1 + i] = *z;
            }
            a
        } else {
            // At x again: the anchors' own angles.
            self.model.acceleration_at_stage(
                x,
                u.clamp(-lim, lim),
                &Vec3::zeros(),
                false,
                &mut trig,
            )
        };
        let mut mid = *x;
        for j in 0..self.model.dof() {
            mid[2 * j] += half * x[2 * j + 1];
            mid[2 * j + 1] += half * a[j];
        }
        (self.tracking(&mid, t + half, false, &mut trig).0.u, r)
    }
}

/// The NMPC as the simulation holds it, whatever its model's type.
pub trait NmpcControl: Send {
    /// The settings in force.
    fn config(&self) -> &NmpcConfig;
    /// The family's name.
    fn family_name(&self) -> &'static str;
    /// Take the decision at `t_k = t`.
    fn decide(&mut self, x: &State, t: f64) -> DecisionReport;
    /// The reference in force at `t`.
    fn reference(&self, t: f64) -> RefPoint;
    /// The tracking input at `t` (before saturation).
    fn input(&self, x: &State, t: f64) -> f64;
    /// The tracking input at `t` and the reference it tracks (see [`Nmpc::input_tracking`]).
    fn input_tracking(&self, x: &State, t: f64) -> (f64, RefPoint);
    /// One prediction (see [`Nmpc::predict`]).
    fn predict(&self, x: &State, target: &Target, p: &[f64]) -> Prediction;
    /// One optimisation (see [`Nmpc::optimize`]).
    fn optimize(&self, x: &State, target: &Target, warm: &[f64]) -> DecisionReport;
    /// The first iterate a decision towards target `index` would start from (see
    /// [`Nmpc::first_iterate`]).
    fn first_iterate(&self, x: &State, index: usize) -> FirstIterate;
    /// The decision `decide` would take, without taking it (see [`Nmpc::decision`]).
    fn decision(&self, x: &State, index: usize) -> DecisionReport;
    /// The same with the optimiser's predictions (see [`Nmpc::decision_traced`]).
    #[cfg(feature = "std")]
    fn decision_traced(&self, x: &State, index: usize) -> (DecisionReport, Vec<Iterate>);
    /// One prediction with its path (see [`Nmpc::prediction_path`]).
    #[cfg(feature = "std")]
    fn prediction_path(&self, x: &State, target: &Target, p: &[f64])
        -> (Prediction, Vec<PathNode>);
    /// A family member's reference (see [`Nmpc::member_reference`]).
    fn member_reference(&self, x: &State, target: &Target, p: &[f64], tau: f64) -> RefPoint;
    /// The section map's linearisation at each target (see [`SectionLinear`]).
    fn linearisation(&self) -> &[Option<SectionLinear>];
    /// Decisions taken so far.
    fn decisions(&self) -> u64;
    /// Replace the settings, the family and (given its parameters) the model.
    fn replace(
        &mut self,
        model_params: Option<&[f64]>,
        config: NmpcConfig,
        family: Own<dyn TrajectoryFamily>,
    );
    /// Keep the family's basis on the prediction's grid if memory allows, and say whether
    /// it is kept. With `std` it always is; a board computes it for every prediction
    /// unless its region has room left (the same bits either way).
    fn keep_prediction_table(&mut self) -> bool;
}

impl<M: Model + Rebuild> NmpcControl for Nmpc<M> {
    fn config(&self) -> &NmpcConfig {
        &self.config
    }
    fn family_name(&self) -> &'static str {
        self.family.name()
    }
    fn decide(&mut self, x: &State, t: f64) -> DecisionReport {
        Nmpc::decide(self, x, t)
    }
    fn reference(&self, t: f64) -> RefPoint {
        Nmpc::reference(self, t)
    }
    fn input(&self, x: &State, t: f64) -> f64 {
        Nmpc::input(self, x, t)
    }
    fn input_tracking(&self, x: &State, t: f64) -> (f64, RefPoint) {
        Nmpc::input_tracking(self, x, t)
    }
    fn predict(&self, x: &State, target: &Target, p: &[f64]) -> Prediction {
        Nmpc::predict(self, x, target, p)
    }
    fn optimize(&self, x: &State, target: &Target, warm: &[f64]) -> DecisionReport {
        Nmpc::optimize(self, x, target, warm)
    }
    fn first_iterate(&self, x: &State, index: usize) -> FirstIterate {
        Nmpc::first_iterate(self, x, index)
    }
    fn decision(&self, x: &State, index: usize) -> DecisionReport {
        Nmpc::decision(self, x, index)
    }
    #[cfg(feature = "std")]
    fn decision_traced(&self, x: &State, index: usize) -> (DecisionReport, Vec<Iterate>) {
        Nmpc::decision_traced(self, x, index)
    }
    #[cfg(feature = "std")]
    fn prediction_path(
        &self,
        x: &State,
        target: &Target,
        p: &[f64],
    ) -> (Prediction, Vec<PathNode>) {
        Nmpc::prediction_path(self, x, target, p)
    }
    fn member_reference(&self, x: &State, target: &Target, p: &[f64], tau: f64) -> RefPoint {
        Nmpc::member_reference(self, x, target, p, tau)
    }
    fn linearisation(&self) -> &[Option<SectionLinear>] {
        &self.linear
    }
    fn decisions(&self) -> u64 {
        self.decisions
    }
    fn replace(
        &mut self,
        model_params: Option<&[f64]>,
        config: NmpcConfig,
        family: Own<dyn TrajectoryFamily>,
    ) {
        if let Some(v) = model_params {
            self.model = self.model.rebuilt(v);
        }
        self.grid = tabulate(family.as_ref(), &config);
        #[cfg(not(feature = "std"))]
        {
            self.grid_len = grid_len(family.as_ref(), &config);
        }
        // Past decisions describe the old settings' section map: forget them.
        self.anchors = list_from_fn(config.targets.len(), |_| None);
        self.config = config;
        self.family = family;
        self.linear = self.linearise_targets();
    }
    #[cfg(feature = "std")]
    fn keep_prediction_table(&mut self) -> bool {
        !self.grid.is_empty()
    }
    #[cfg(not(feature = "std"))]
    fn keep_prediction_table(&mut self) -> bool {
        if self.grid.len() == self.grid_len {
            return self.grid_len > 0;
        }
        match basis_table(self.family.as_ref(), &self.config) {
            Some(grid) => {
                self.grid = grid;
                self.grid.len() == self.grid_len
            }
            None => false,
        }
    }
}
