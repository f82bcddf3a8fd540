//! A closed-loop run as plain data: `Simulation::step` advances plant, controller and
//! disturbances by one plant step and hands what happened to a [`RecordSink`] (kept in
//! memory by [`Records`], or streamed to files by a front end).

use crate::control::{q_norm, wrap_angle, Controller, DecisionReport, Mode, NmpcConfig, Target};
use crate::disturbance::{Disturbance, DisturbanceKind, Disturbances};
use crate::family::TrajectoryFamily;
use crate::model::{eta, Model, State, Vec3, MAX_ETA, MAX_UNACTUATED, STATE_LEN};
use crate::onboard::{Act, Reading};
use crate::sensing::{Actuator, Estimator, Seen, Sensors};
use crate::stats;
use std::collections::VecDeque;

pub use crate::limits::{ActuatedBound, BoundKind, Limits};

/// How a run stands or ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RunStatus {
    /// Still going.
    Running,
    /// Reached its duration.
    Completed,
    /// An unactuated angle passed the angle limit at `t`.
    Fell {
        /// Time of the fall (s).
        t: f64,
    },
    /// The actuated coordinate reached its limit at `t` and the drive shut down.
    Limit {
        /// Time the limit was reached (s).
        t: f64,
        /// Which limit (`slide_limit`, `track_limit`, `speed_limit`).
        name: &'static str,
    },
    /// The run could not go on at `t`: the state stopped being finite, or the
    /// controller produced no finite decision or input. The last finite state is kept.
    Diverged {
        /// Time of divergence (s).
        t: f64,
        /// Why.
        reason: &'static str,
    },
}

impl RunStatus {
    /// The status's name as written to `summary.json`.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Running => "running",
            Self::Completed => "completed",
            Self::Fell { .. } => "fell",
            Self::Limit { name, .. } => name,
            Self::Diverged { .. } => "diverged",
        }
    }

    /// Has the run ended?
    pub fn is_finished(&self) -> bool {
        !matches!(self, Self::Running)
    }

    /// Did the run end before its duration?
    pub fn is_failure(&self) -> bool {
        matches!(
            self,
            Self::Fell { .. } | Self::Limit { .. } | Self::Diverged { .. }
        )
    }

    /// When the run ended early, if it did.
    pub fn ended_at(&self) -> Option<f64> {
        match self {
            Self::Fell { t } | Self::Limit { t, .. } | Self::Diverged { t, .. } => Some(*t),
            _ => None,
        }
    }
}

/// One plant step: the state at `t` and the inputs held over `[t, t + dt]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrajectorySample {
    /// Time (s).
    pub t: f64,
    /// State (CSV order).
    pub state: State,
    /// The input applied (N or N m).
    pub input: f64,
    /// The tracked reference for `q_a` (equals `q_a` in open loop).
    pub reference: f64,
    /// External torque on the first unactuated joint (N m).
    pub push: f64,
}

/// One point of the Poincare section: the state at a decision instant `t_k`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SectionPoint {
    /// Decision index `k`.
    pub k: u64,
    /// `t_k` (s).
    pub t: f64,
    /// True state at `t_k`.
    pub state: State,
    /// `||eta(t_k) - eta_f||_Q` for the target the previous interval aimed at.
    pub eta_error_q: f64,
    /// The decision taken at `t_k` (none in open loop).
    pub decision: Option<DecisionReport>,
}

/// A swing-up controller's change of mode.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Switch {
    /// When (s).
    pub t: f64,
    /// The mode it switched to.
    pub to: Mode,
}

/// Most switches a run keeps (a catch that chatters is reported by its count).
pub const MAX_SWITCHES: usize = 4096;

/// Where a run's samples and section points go.
pub trait RecordSink {
    /// Does this sink keep trajectory samples (analyses keep the section only)?
    fn wants_trajectory(&self) -> bool {
        true
    }
    /// One plant step.
    fn sample(&mut self, sample: &TrajectorySample);
    /// One decision instant.
    fn section(&mut self, point: &SectionPoint);
    /// What the controller saw at the plant step just handed to [`Self::sample`] (only
    /// with sensors, an actuator or an estimator set; kept apart so that a sample stays
    /// small for every run without them).
    fn seen(&mut self, _seen: &Seen) {}
}

/// What a run has produced, held in memory.
#[derive(Clone, Debug, Default)]
pub struct Records {
    /// Every plant step (unless `skip_trajectory`).
    pub trajectory: Vec<TrajectorySample>,
    /// Every decision instant.
    pub section: Vec<SectionPoint>,
    /// What the controller saw at each plant step (with sensing set).
    pub seen: Vec<Seen>,
    /// Record the section only (analyses that run thousands of loops).
    pub skip_trajectory: bool,
}

impl Records {
    /// Empty records with room for `steps` samples.
    pub fn with_capacity(steps: usize, decisions: usize) -> Self {
        Self {
            trajectory: Vec::with_capacity(steps),
            section: Vec::with_capacity(decisions),
            seen: Vec::new(),
            skip_trajectory: false,
        }
    }

    /// Records of the section only.
    pub fn section_only() -> Self {
        Self {
            skip_trajectory: true,
            ..Self::default()
        }
    }

    /// Forget everything recorded (keeping the buffers).
    pub fn clear(&mut self) {
        self.trajectory.clear();
        self.section.clear();
        self.seen.clear();
    }
}

impl RecordSink for Records {
    fn wants_trajectory(&self) -> bool {
        !self.skip_trajectory
    }
    fn sample(&mut self, sample: &TrajectorySample) {
        self.trajectory.push(*sample);
    }
    fn section(&mut self, point: &SectionPoint) {
        self.section.push(*point);
    }
    fn seen(&mut self, seen: &Seen) {
        self.seen.push(*seen);
    }
}

/// A sink that keeps nothing (the run's summary figures are kept by the simulation).
#[derive(Clone, Copy, Debug, Default)]
pub struct Discard;

impl RecordSink for Discard {
    fn wants_trajectory(&self) -> bool {
        false
    }
    fn sample(&mut self, _: &TrajectorySample) {}
    fn section(&mut self, _: &SectionPoint) {}
}

/// Largest magnitudes seen over a run.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Peaks {
    /// Largest `|q_a|`.
    pub actuated: f64,
    /// Largest `|u|`.
    pub input: f64,
    /// Largest `|q_na_i|` of each unactuated coordinate.
    pub unactuated: [f64; MAX_UNACTUATED],
}

/// Figures of a run kept as it goes, so its summary needs no stored records and its
/// memory is bounded whatever the run's length.
#[derive(Clone, Debug, Default)]
struct RunStats {
    solve_us: stats::StreamingMedian,
    recent_errors: VecDeque<f64>,
    last_error: Option<f64>,
    /// The first `t_k` of the current run of errors below the tolerance.
    settled_since: Option<f64>,
    /// `integral u^2 dt` so far.
    input_energy: f64,
}

/// How the section is scored: `||eta - eta_f||_Q` against the target of the interval
/// that ends at each `t_k`.
#[derive(Clone, Debug, PartialEq)]
pub struct SectionRule {
    /// `Q` per entry of eta.
    pub q: [f64; MAX_ETA],
    /// Entries of eta.
    pub n_eta: usize,
    /// The target sequence.
    pub targets: Vec<Target>,
    /// An error below this counts as settled (`simulation.tolerance`).
    pub tolerance: f64,
}

/// Everything a simulation is made of (see [`Simulation::new`]).
pub struct Setup {
    /// The plant as it really is.
    pub plant: Box<dyn Model>,
    /// Its limits.
    pub limits: Limits,
    /// The controller.
    pub controller: Controller,
    /// Scheduled disturbances and noise.
    pub disturbances: Vec<Disturbance>,
    /// Seed of all noise.
    pub seed: u64,
    /// Initial state.
    pub initial: State,
    /// Plant step (s).
    pub dt: f64,
    /// Start time (s): a run may begin at any time, as a branch from a moment does.
    pub start: f64,
    /// Run length (s), from the start.
    pub duration: f64,
    /// How the section is scored.
    pub section: SectionRule,
    /// Sensors, actuator and estimator between plant and controller (none: the
    /// controller sees the exact state and its input reaches the plant as it is).
    pub sensing: Option<SensingLoop>,
}

/// Sensors, actuator and estimator at run time.
#[derive(Clone)]
pub struct SensingLoop {
    /// The sensors (none: the estimator is handed the true state).
    pub sensors: Option<Sensors>,
    /// The actuator (none: the command is the input).
    pub actuator: Option<Actuator>,
    /// The estimator.
    pub estimator: Estimator,
}

/// The estimate's error over a run, kept as it goes.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EstimationStats {
    /// Sum of squared errors per state entry.
    pub sum_sq: [f64; STATE_LEN],
    /// Largest absolute error per state entry.
    pub max: [f64; STATE_LEN],
    /// Plant steps counted.
    pub count: u64,
}

impl EstimationStats {
    fn add(&mut self, estimate: &State, truth: &State) {
        for i in 0..STATE_LEN {
            let e = estimate[i] - truth[i];
            self.sum_sq[i] += e * e;
            self.max[i] = self.max[i].max(e.abs());
        }
        self.count += 1;
    }

    /// Root mean square error of entry `i`.
    pub fn rms(&self, i: usize) -> f64 {
        if self.count == 0 {
            0.0
        } else {
            (self.sum_sq[i] / self.count as f64).sqrt()
        }
    }
}

/// Which NMPC decisions a simulation captures for the inspector (see
/// [`Simulation::set_capture`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Capture {
    /// None (a decision then costs nothing more).
    #[default]
    Off,
    /// The decision at section index `k` only.
    Decision(u64),
    /// Every decision (the latest is kept).
    Every,
}

/// A decision as the controller took it, with the optimiser's predictions.
#[derive(Clone, Debug, PartialEq)]
pub struct CapturedDecision {
    /// Decision (section) index `k`.
    pub k: u64,
    /// `t_k` (s).
    pub t: f64,
    /// The state the controller decided from: the measured one (the true one plus any
    /// sensor noise), as the NMPC sees it (a swing-up's catch takes whole turns off).
    pub measured: State,
    /// The true state.
    pub state: State,
    /// The decision.
    pub report: DecisionReport,
    /// The optimiser's predictions, in order.
    pub iterates: Vec<crate::control::Iterate>,
}

/// A controller elsewhere (a board over a serial link): handed each plant step's
/// reading, it answers what [`Onboard::step`](crate::onboard::Onboard::step) answers.
/// `Err` ends the run (the remote keeps the reason).
pub trait RemoteControl: Send {
    /// The controller's answer to this step's reading.
    fn step(&mut self, reading: &Reading) -> Result<Act, RemoteFailed>;
}

/// A remote controller gave no answer (it keeps the reason).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RemoteFailed;

/// A controller change waiting for the next decision instant.
enum PendingController {
    /// New NMPC settings (its plan and warm start carry over).
    Nmpc {
        model: Option<Vec<f64>>,
        config: NmpcConfig,
        family: Box<dyn TrajectoryFamily>,
    },
    /// A whole new controller (an LQR or swing-up with other settings).
    Replace {
        controller: Controller,
        rule: SectionRule,
    },
}

/// A closed-loop (or open-loop) run.
pub struct Simulation {
    /// The plant as it really is.
    pub plant: Box<dyn Model>,
    /// Its limits.
    pub limits: Limits,
    /// The controller (with its own model of the plant).
    pub controller: Controller,
    /// Scheduled disturbances and noise.
    pub disturbances: Disturbances,
    /// A torque applied by the user (GUI drag), N m, held until changed.
    pub user_torque: f64,
    dt: f64,
    t0: f64,
    duration: f64,
    state: State,
    step_index: u64,
    next_decision: u64,
    section_index: u64,
    status: RunStatus,
    rule: SectionRule,
    pending: Option<PendingController>,
    peaks: Peaks,
    stats: RunStats,
    switches: Vec<Switch>,
    switch_count: u64,
    capture: Capture,
    captured: Option<CapturedDecision>,
    sensing: Option<Box<SensingLoop>>,
    seen: Option<Seen>,
    estimation: EstimationStats,
    remote: Option<Box<dyn RemoteControl>>,
}

impl Simulation {
    /// A run from `setup.initial` with plant step `dt` for `duration` seconds.
    pub fn new(setup: Setup) -> Self {
        let x = setup.initial;
        let dof = setup.plant.dof();
        let mut peaks = Peaks {
            actuated: x[0].abs(),
            ..Peaks::default()
        };
        for i in 0..dof - 1 {
            peaks.unactuated[i] = x[2 + 2 * i].abs();
        }
        let tau = setup.controller.tau_c();
        let decisions = if setup.duration.is_finite() {
            ((setup.duration / tau).ceil() as usize + 2).min(1 << 20)
        } else {
            1024
        };
        let swings = setup.controller.swing_up().is_some();
        let mut rule = setup.section;
        if rule.targets.is_empty() {
            rule.targets.push(Target::origin(rule.n_eta));
        }
        Self {
            plant: setup.plant,
            limits: setup.limits,
            controller: setup.controller,
            disturbances: Disturbances::new(setup.disturbances, setup.seed),
            user_torque: 0.0,
            dt: setup.dt,
            t0: setup.start,
            duration: setup.duration,
            state: x,
            step_index: 0,
            next_decision: 0,
            section_index: 0,
            status: RunStatus::Running,
            stats: RunStats {
                solve_us: stats::StreamingMedian::with_capacity(decisions),
                recent_errors: VecDeque::with_capacity(rule.targets.len() + 1),
                last_error: None,
                settled_since: None,
                input_energy: 0.0,
            },
            rule,
            pending: None,
            peaks,
            // Room for every kept switch up front: a swing-up's steps allocate nothing.
            switches: Vec::with_capacity(if swings { MAX_SWITCHES } else { 0 }),
            switch_count: 0,
            capture: Capture::Off,
            captured: None,
            sensing: setup.sensing.map(Box::new),
            seen: None,
            estimation: EstimationStats::default(),
            remote: None,
        }
    }

    /// What the controller saw at the last plant step (with sensing set).
    pub fn seen(&self) -> Option<&Seen> {
        self.seen.as_ref()
    }

    /// The sensors, actuator and estimator, if set.
    pub fn sensing(&self) -> Option<&SensingLoop> {
        self.sensing.as_deref()
    }

    /// Fit other sensors, actuator and estimator now (`None`: the exact state again);
    /// the estimate's error counts on.
    pub fn set_sensing(&mut self, sensing: Option<SensingLoop>) {
        self.sensing = sensing.map(Box::new);
        if self.sensing.is_none() {
            self.seen = None;
        }
    }

    /// Hand the controller's side of every later step to `remote` (a board): this
    /// simulation's own controller then only sets the decision period.
    pub fn set_remote(&mut self, remote: Box<dyn RemoteControl>) {
        self.remote = Some(remote);
    }

    /// The estimate's error so far (with sensing set).
    pub fn estimation(&self) -> Option<&EstimationStats> {
        self.sensing.as_ref().map(|_| &self.estimation)
    }

    /// The swing-up's switches so far (the first [`MAX_SWITCHES`]).
    pub fn switches(&self) -> &[Switch] {
        &self.switches
    }

    /// How many times the swing-up switched.
    pub fn switch_count(&self) -> u64 {
        self.switch_count
    }

    /// Largest magnitudes so far.
    pub fn peaks(&self) -> Peaks {
        self.peaks
    }

    /// Current time (s).
    pub fn time(&self) -> f64 {
        self.t0 + self.step_index as f64 * self.dt
    }

    /// Start time (s).
    pub fn start_time(&self) -> f64 {
        self.t0
    }

    /// The time the run ends at (s).
    fn end_time(&self) -> f64 {
        self.t0 + self.duration
    }

    /// Plant step (s).
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Planned duration (s).
    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// Change the planned duration (a finished run resumes if it only completed).
    pub fn set_duration(&mut self, duration: f64) {
        self.duration = duration;
        if self.status == RunStatus::Completed && self.time() < self.end_time() - 0.5 * self.dt {
            self.status = RunStatus::Running;
        }
    }

    /// Current true state.
    pub fn state(&self) -> State {
        self.state
    }

    /// Plant steps taken.
    pub fn steps(&self) -> u64 {
        self.step_index
    }

    /// Run status.
    pub fn status(&self) -> RunStatus {
        self.status
    }

    /// How the section is scored.
    pub fn section_rule(&self) -> &SectionRule {
        &self.rule
    }

    /// Plant steps between decision instants for the controller in force.
    pub fn steps_per_decision(&self) -> u64 {
        ((self.controller.tau_c() / self.dt).round() as u64).max(1)
    }

    /// Step index of the next decision instant.
    pub fn next_decision_step(&self) -> u64 {
        self.next_decision
    }

    /// Replace the NMPC's settings and family (and its model, given its parameters) at
    /// the next decision instant.
    pub fn set_pending_controller(
        &mut self,
        model: Option<Vec<f64>>,
        config: NmpcConfig,
        family: Box<dyn TrajectoryFamily>,
    ) {
        self.pending = Some(PendingController::Nmpc {
            model,
            config,
            family,
        });
    }

    /// Replace the whole controller (and how the section is scored) at the next
    /// decision instant.
    pub fn set_pending_replacement(&mut self, controller: Controller, rule: SectionRule) {
        self.pending = Some(PendingController::Replace { controller, rule });
    }

    /// Capture NMPC decisions for the inspector: the decision is taken once more with its
    /// predictions recorded (the same computation from the same controller state, so
    /// the same answer).
    pub fn set_capture(&mut self, capture: Capture) {
        self.capture = capture;
    }

    /// The last decision captured (see [`Self::set_capture`]).
    pub fn captured(&self) -> Option<&CapturedDecision> {
        self.captured.as_ref()
    }

    /// Take the last decision captured.
    pub fn take_captured(&mut self) -> Option<CapturedDecision> {
        self.captured.take()
    }

    /// Section index of the next decision instant (decisions taken so far).
    pub fn decisions(&self) -> u64 {
        self.section_index
    }

    /// Is a controller change waiting for the next decision instant?
    pub fn has_pending_controller(&self) -> bool {
        self.pending.is_some()
    }

    /// Schedule a torque impulse on the first unactuated joint starting now.
    pub fn kick(&mut self, magnitude: f64, length: f64) {
        self.disturbances.list.push(Disturbance {
            kind: DisturbanceKind::Impulse,
            at: self.time(),
            length,
            magnitude,
            std: None,
        });
    }

    /// `||eta - eta_f||_Q` of the section point `k` (target reached at the end of the
    /// interval before it).
    fn section_error(&self, x: &State, k: u64) -> f64 {
        let m = self.rule.targets.len() as u64;
        let target = self.rule.targets[((k + m - 1) % m) as usize];
        let mut e = eta(x) - target.eta();
        if !self.limits.angles_bounded {
            // The pendulum may have turned through the bottom: whole turns don't count.
            for i in (0..self.rule.n_eta).step_by(2) {
                e[i] = wrap_angle(e[i]);
            }
        }
        q_norm(&self.rule.q, &e, self.rule.n_eta)
    }

    fn end(&mut self, status: RunStatus) {
        self.status = status;
    }

    /// Advance one plant step, handing its sample (and section point) to `out`.
    pub fn step<S: RecordSink + ?Sized>(&mut self, out: &mut S) {
        if self.status.is_finished() {
            return;
        }
        let t = self.time();
        if t >= self.end_time() - 0.5 * self.dt {
            self.end(RunStatus::Completed);
            return;
        }
        let step = self.step_index;
        let arrived = self
            .sensing
            .as_deref_mut()
            .and_then(|s| s.sensors.as_mut())
            .is_some_and(|x| x.step(step, &self.state));
        // A remote controller does the controller's side of this step at once.
        let remote = match self.remote.as_mut() {
            None => None,
            Some(r) => {
                let sample = self.sensing.as_deref().and_then(|s| s.sensors.as_ref());
                let mut x = [0.0; STATE_LEN];
                x.copy_from_slice(sample.map_or(&self.state, |s| s.measurement()).as_slice());
                let reading = Reading {
                    k: step,
                    t,
                    x,
                    instant: sample.map_or(step, |s| s.instant()),
                    sampled: sample.is_some(),
                    arrived,
                    due: step == self.next_decision,
                };
                match r.step(&reading) {
                    Ok(act) => Some(act),
                    Err(RemoteFailed) => {
                        self.end(RunStatus::Diverged {
                            t,
                            reason: "the link to the controller's board failed",
                        });
                        return;
                    }
                }
            }
        };
        let believed = match self.sensing.as_deref_mut() {
            None => self.state,
            Some(s) => {
                let est = match &remote {
                    Some(a) => State::from(a.estimate),
                    None => s
                        .estimator
                        .estimate(step, &self.state, s.sensors.as_ref(), arrived),
                };
                self.estimation.add(&est, &self.state);
                est
            }
        };
        let measured = self
            .disturbances
            .measure(&believed, t, 2 * self.plant.dof());

        let switched = match &remote {
            Some(a) => a.switched,
            None => self.controller.update(&measured),
        };
        if let Some(to) = switched {
            self.switch_count += 1;
            if self.switches.len() < MAX_SWITCHES {
                self.switches.push(Switch { t, to });
            }
            if to == Mode::Catch {
                // The catch controller decides at once: its first interval starts here.
                self.next_decision = self.step_index;
            }
        }
        if self.step_index == self.next_decision {
            match self.pending.take() {
                Some(PendingController::Nmpc {
                    model,
                    config,
                    family,
                }) => {
                    self.rule.q = config.q;
                    self.rule.targets = config.targets.clone();
                    if let Some(n) = self.controller.nmpc_mut() {
                        n.replace(model.as_deref(), config, family);
                    }
                }
                Some(PendingController::Replace { controller, rule }) => {
                    self.controller = controller;
                    self.rule = rule;
                    if self.rule.targets.is_empty() {
                        self.rule.targets.push(Target::origin(self.rule.n_eta));
                    }
                    // A new swing-up looks at the state at once: it may catch right here.
                    if let Some(to) = self.controller.update(&measured) {
                        self.switch_count += 1;
                        if self.switches.len() < MAX_SWITCHES {
                            self.switches.push(Switch { t, to });
                        }
                    }
                }
                None => {}
            }
            let k = self.section_index;
            let wanted = match self.capture {
                Capture::Off => false,
                Capture::Decision(j) => j == k,
                Capture::Every => true,
            };
            // Before the decision: its controller state (warm starts) is the decision's.
            let seen = self.controller.nmpc_view(&measured);
            let traced = self.controller.nmpc().filter(|_| wanted).map(|n| {
                let index = (n.decisions() % n.config().targets.len() as u64) as usize;
                n.decision_traced(&seen, index)
            });
            let decision = match &remote {
                Some(a) => a.decision,
                None => self.controller.decide(&measured, t),
            };
            if let (Some((report, iterates)), Some(_)) = (traced, decision) {
                self.captured = Some(CapturedDecision {
                    k,
                    t,
                    measured: seen,
                    state: self.state,
                    report,
                    iterates,
                });
            }
            if decision.is_some_and(|d| !d.is_finite()) {
                self.end(RunStatus::Diverged {
                    t,
                    reason: "the NMPC found no finite decision: every prediction overflowed",
                });
                return;
            }
            let error = self.section_error(&self.state, k);
            out.section(&SectionPoint {
                k,
                t,
                state: self.state,
                eta_error_q: error,
                decision,
            });
            if let Some(d) = decision {
                self.stats.solve_us.push(d.solve_us);
            }
            let errs = &mut self.stats.recent_errors;
            if errs.len() > self.rule.targets.len() {
                errs.pop_front();
            }
            errs.push_back(error);
            self.stats.last_error = Some(error);
            if error >= self.rule.tolerance || !error.is_finite() {
                self.stats.settled_since = None;
            } else if self.stats.settled_since.is_none() {
                self.stats.settled_since = Some(t);
            }
            self.section_index += 1;
            self.next_decision = self.step_index + self.steps_per_decision();
        }

        let demand = match &remote {
            Some(a) => a.demand,
            None => self.controller.input(&measured, t),
        };
        if !demand.is_finite() {
            self.end(RunStatus::Diverged {
                t,
                reason: "the controller's input is not finite",
            });
            return;
        }
        let lim = self.limits.input;
        let applied = match self.sensing.as_deref_mut() {
            None => demand,
            Some(s) => {
                let command = match &remote {
                    Some(a) => a.command,
                    None => {
                        let dac = s.actuator.as_ref().map(|a| a.resolution());
                        let c = crate::onboard::command(demand, lim, dac);
                        s.estimator.applied(c);
                        c
                    }
                };
                let u = s.actuator.as_mut().map_or(command, |a| a.step(command));
                self.seen = Some(Seen {
                    measured: s.sensors.as_ref().map_or(self.state, |x| *x.measurement()),
                    estimate: believed,
                    command,
                });
                u
            }
        };
        let input = (applied + self.disturbances.force_noise(t)).clamp(-lim, lim);
        let push = self.disturbances.torque(t) + self.user_torque;
        if out.wants_trajectory() {
            let reference = match &remote {
                Some(a) => a.reference,
                None => self.controller.reference(t).map(|r| r.pos),
            }
            .unwrap_or(self.state[0]);
            out.sample(&TrajectorySample {
                t,
                state: self.state,
                input,
                reference,
                push,
            });
            if let Some(seen) = &self.seen {
                out.seen(seen);
            }
        }
        self.peaks.input = self.peaks.input.max(input.abs());
        self.stats.input_energy += input * input * self.dt;

        let ext = Vec3::new(0.0, push, 0.0);
        let plant = &self.plant;
        let next = plant.step(&self.state, input, &ext, self.dt);
        self.step_index += 1;
        let t_next = self.time();
        if !next.iter().all(|v| v.is_finite()) {
            self.end(RunStatus::Diverged {
                t: t_next,
                reason: "the plant's state stopped being finite",
            });
            return;
        }
        self.state = next;
        self.peaks.actuated = self.peaks.actuated.max(next[0].abs());
        let n_u = self.plant.dof() - 1;
        let mut fell = false;
        for i in 0..n_u {
            let a = next[2 + 2 * i].abs();
            self.peaks.unactuated[i] = self.peaks.unactuated[i].max(a);
            fell |= a > self.limits.angle;
        }
        let hit = self.limits.actuated.filter(|b| match b.kind {
            BoundKind::Stroke => next[0].abs() >= b.value,
            BoundKind::Speed => next[1].abs() >= b.value,
        });
        if fell && self.limits.angles_bounded {
            self.end(RunStatus::Fell { t: t_next });
        } else if let Some(b) = hit {
            self.end(RunStatus::Limit {
                t: t_next,
                name: b.name,
            });
        } else if t_next >= self.end_time() - 0.5 * self.dt {
            self.end(RunStatus::Completed);
        }
    }

    /// Step until `t_end` (or the end of the run), handing records to `out`.
    pub fn run_until<S: RecordSink + ?Sized>(&mut self, t_end: f64, out: &mut S) {
        while !self.status.is_finished() && self.time() < t_end - 0.5 * self.dt {
            self.step(out);
        }
    }

    /// Step to the end of the run, calling `progress(fraction)` now and then; the
    /// callback returns `false` to stop early (the run stays `Running`).
    pub fn run_to_end<S: RecordSink + ?Sized>(
        &mut self,
        out: &mut S,
        mut progress: impl FnMut(f64) -> bool,
    ) {
        let chunk = 1000u64;
        while !self.status.is_finished() {
            for _ in 0..chunk {
                self.step(out);
                if self.status.is_finished() {
                    break;
                }
            }
            if !progress(((self.time() - self.t0) / self.duration).min(1.0)) {
                return;
            }
        }
    }

    /// The section errors of the last `m + 1` decision instants, oldest first.
    fn recent_errors(&self) -> Vec<f64> {
        self.stats.recent_errors.iter().copied().collect()
    }
}

/// The key figures of a run (`summary.json`).
#[derive(Clone, Debug, PartialEq)]
pub struct Summary {
    /// "completed", "fell", the limit's name, or "diverged".
    pub status: &'static str,
    /// The controller's kind (`controller.kind`).
    pub controller: &'static str,
    /// Why a diverged run stopped.
    pub reason: Option<&'static str>,
    /// Time the run ended early, if it did (s).
    pub ended_at: Option<f64>,
    /// Did the section settle on its targets ([`stats::settled`])?
    pub converged: bool,
    /// The tolerance used for `converged` on `||eta - eta_f||_Q`.
    pub tolerance: f64,
    /// Decisions taken.
    pub decisions: usize,
    /// Simulated time (s).
    pub final_time: f64,
    /// Final state (CSV order, `2 dof` entries).
    pub final_state: Vec<f64>,
    /// Largest magnitudes.
    pub peaks: Peaks,
    /// Median wall time of a decision (microseconds).
    pub decision_us_median: f64,
    /// Longest decision (microseconds).
    pub decision_us_max: f64,
    /// Final `||eta(t_k) - eta_f||_Q` (none if no section point was recorded).
    pub final_eta_error_q: Option<f64>,
    /// The first decision instant from which every section error stayed below the
    /// section rule's tolerance, in seconds from the start (if the run converged).
    pub settling_time: Option<f64>,
    /// The input's energy `integral u^2 dt` over the run.
    pub input_energy: f64,
    /// The first time a swing-up handed over to its catch controller (s).
    pub catch_at: Option<f64>,
    /// The swing-up's switches (the first [`MAX_SWITCHES`]).
    pub switches: Vec<Switch>,
    /// How many times the swing-up switched.
    pub switch_count: u64,
    /// The LQR in force, if one runs: its gain and closed-loop eigenvalues.
    pub lqr: Option<LqrSummary>,
    /// The estimate's errors, with sensing set.
    pub estimation: Option<EstimationSummary>,
}

/// The estimate's errors over a run (estimate minus truth, every plant step).
#[derive(Clone, Debug, PartialEq)]
pub struct EstimationSummary {
    /// The estimator's kind.
    pub kind: &'static str,
    /// Root mean square error per state entry (CSV order, `2 dof` entries).
    pub rms: Vec<f64>,
    /// Largest absolute error per state entry.
    pub max: Vec<f64>,
}

/// The LQR's figures in a summary.
#[derive(Clone, Debug, PartialEq)]
pub struct LqrSummary {
    /// The gain `K` (CSV order, `2 dof` entries).
    pub k: Vec<f64>,
    /// The input that holds the target.
    pub u_f: f64,
    /// Closed-loop eigenvalues of the linearisation `(re, im)`, sorted by real part.
    pub eigenvalues: Vec<(f64, f64)>,
    /// Relative residual of the Riccati equation.
    pub residual: f64,
}

impl LqrSummary {
    /// The figures of `lqr`.
    pub fn of(lqr: &crate::control::Lqr) -> Self {
        Self {
            k: lqr.k[..lqr.n].to_vec(),
            u_f: lqr.u_f,
            eigenvalues: lqr.eigenvalues.clone(),
            residual: lqr.residual,
        }
    }
}

impl Summary {
    /// Summarise a run from the figures the simulation kept.
    pub fn new(sim: &Simulation, tolerance: f64) -> Self {
        let status = sim.status();
        let m = sim.rule.targets.len().max(1);
        let converged = !status.is_failure() && stats::settled(&sim.recent_errors(), m, tolerance);
        let times = &sim.stats.solve_us;
        let fs = sim.state();
        Self {
            status: status.name(),
            controller: sim.controller.kind_name(),
            reason: match status {
                RunStatus::Diverged { reason, .. } => Some(reason),
                _ => None,
            },
            ended_at: status.ended_at(),
            converged,
            tolerance,
            decisions: times.count() as usize,
            final_time: sim.time(),
            final_state: fs.as_slice()[..2 * sim.plant.dof()].to_vec(),
            peaks: sim.peaks,
            decision_us_median: times.median(),
            decision_us_max: times.max(),
            final_eta_error_q: sim.stats.last_error,
            settling_time: sim
                .stats
                .settled_since
                .filter(|_| converged)
                .map(|t| t - sim.t0),
            input_energy: sim.stats.input_energy,
            catch_at: sim
                .switches
                .iter()
                .find(|s| s.to == Mode::Catch)
                .map(|s| s.t),
            switches: sim.switches.clone(),
            switch_count: sim.switch_count,
            lqr: sim.controller.lqr().map(LqrSummary::of),
            estimation: sim.sensing.as_ref().map(|s| {
                let n = 2 * sim.plant.dof();
                let e = &sim.estimation;
                EstimationSummary {
                    kind: s.estimator.kind().name(),
                    rms: (0..n).map(|i| e.rms(i)).collect(),
                    max: e.max[..n].to_vec(),
                }
            }),
        }
    }
}
