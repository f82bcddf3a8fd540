//! A closed-loop run as plain data: `Simulation::step` advances plant, controller and
//! disturbances by one plant step and appends what happened to [`Records`].

use crate::control::{Controller, DecisionReport, NmpcConfig, Target};
use crate::disturbance::{Disturbance, DisturbanceKind, Disturbances};
use crate::family::TrajectoryFamily;
use crate::integrate::rk4_step;
use crate::model::{State, UnderactuatedSystem, Vec2};
use serde::Serialize;

/// Physical limits of the machine.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits {
    /// Slide travel `|s| <= slide_limit` (m): the limit switches end the run there.
    pub slide_limit: f64,
    /// Actuator force `|F| <= force_limit` (N).
    pub force_limit: f64,
    /// The run counts as fallen beyond `|theta| > angle_limit` (rad).
    pub angle_limit: f64,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            slide_limit: 0.15,
            force_limit: 10.0,
            angle_limit: 1.0,
        }
    }
}

/// How a run stands or ended.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(tag = "status", rename_all = "snake_case")]
pub enum RunStatus {
    /// Still going.
    Running,
    /// Reached its duration.
    Completed,
    /// `|theta|` passed the angle limit at `t`.
    Fell {
        /// Time of the fall (s).
        t: f64,
    },
    /// The slide reached its travel limit at `t` and the drive shut down.
    SlideLimit {
        /// Time the limit switch tripped (s).
        t: f64,
    },
    /// The state stopped being finite at `t`; the last finite state is kept.
    Diverged {
        /// Time of divergence (s).
        t: f64,
    },
}

impl RunStatus {
    /// The status's name as written to `summary.json`.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Running => "running",
            Self::Completed => "completed",
            Self::Fell { .. } => "fell",
            Self::SlideLimit { .. } => "slide_limit",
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
            Self::Fell { .. } | Self::SlideLimit { .. } | Self::Diverged { .. }
        )
    }
}

/// One plant step: the state at `t` and the inputs held over `[t, t + dt]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrajectorySample {
    /// Time (s).
    pub t: f64,
    /// State `(s, s', theta, theta')`.
    pub state: State,
    /// Actuator force applied (N).
    pub force: f64,
    /// The tracked reference `s_ref` (equals `s` in open loop).
    pub s_ref: f64,
    /// External torque on the pendulum (N m).
    pub torque: f64,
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

/// What a run has produced so far.
#[derive(Clone, Debug, Default)]
pub struct Records {
    /// Every plant step (unless `skip_trajectory`).
    pub trajectory: Vec<TrajectorySample>,
    /// Every decision instant.
    pub section: Vec<SectionPoint>,
    /// Record the section only (analyses that run thousands of loops).
    pub skip_trajectory: bool,
}

/// Largest magnitudes seen over a run.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Peaks {
    /// Largest `|s|` (m).
    pub s: f64,
    /// Largest `|F|` (N).
    pub force: f64,
    /// Largest `|theta|` (rad).
    pub theta: f64,
}

impl Records {
    /// Empty records with room for `steps` samples.
    pub fn with_capacity(steps: usize, decisions: usize) -> Self {
        Self {
            trajectory: Vec::with_capacity(steps),
            section: Vec::with_capacity(decisions),
            skip_trajectory: false,
        }
    }

    /// Forget everything recorded (keeping the buffers).
    pub fn clear(&mut self) {
        self.trajectory.clear();
        self.section.clear();
    }
}

/// A closed-loop (or open-loop) run of plant `P`.
pub struct Simulation<P: UnderactuatedSystem> {
    /// The plant as it really is.
    pub plant: P,
    /// Its limits.
    pub limits: Limits,
    /// The controller (with its own model of the plant).
    pub controller: Controller<P>,
    /// Scheduled disturbances and noise.
    pub disturbances: Disturbances,
    /// A torque applied by the user (GUI drag), N m, held until changed.
    pub user_torque: f64,
    dt: f64,
    duration: f64,
    state: State,
    step_index: u64,
    next_decision: u64,
    section_index: u64,
    status: RunStatus,
    section_q: [f64; 2],
    section_targets: Vec<Target>,
    pending: Option<PendingController<P>>,
    peaks: Peaks,
}

/// A controller change waiting for the next decision instant.
struct PendingController<P> {
    model: Option<P>,
    config: NmpcConfig,
    family: Box<dyn TrajectoryFamily>,
}

impl<P: UnderactuatedSystem> Simulation<P> {
    /// A run from `initial` with plant step `dt` for `duration` seconds.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        plant: P,
        limits: Limits,
        controller: Controller<P>,
        disturbances: Vec<Disturbance>,
        seed: u64,
        initial: State,
        dt: f64,
        duration: f64,
        section_q: [f64; 2],
        section_targets: Vec<Target>,
    ) -> Self {
        Self {
            plant,
            limits,
            controller,
            disturbances: Disturbances::new(disturbances, seed),
            user_torque: 0.0,
            dt,
            duration,
            state: initial,
            step_index: 0,
            next_decision: 0,
            section_index: 0,
            status: RunStatus::Running,
            section_q,
            section_targets: if section_targets.is_empty() {
                vec![Target::ORIGIN]
            } else {
                section_targets
            },
            pending: None,
            peaks: Peaks {
                s: initial[0].abs(),
                force: 0.0,
                theta: initial[2].abs(),
            },
        }
    }

    /// Largest `|s|`, `|F|` and `|theta|` so far.
    pub fn peaks(&self) -> Peaks {
        self.peaks
    }

    /// Current time (s).
    pub fn time(&self) -> f64 {
        self.step_index as f64 * self.dt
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
        if self.status == RunStatus::Completed && self.time() < duration - 0.5 * self.dt {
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

    /// Plant steps between decision instants for the controller in force.
    pub fn steps_per_decision(&self) -> u64 {
        ((self.controller.tau_c() / self.dt).round() as u64).max(1)
    }

    /// Step index of the next decision instant.
    pub fn next_decision_step(&self) -> u64 {
        self.next_decision
    }

    /// Replace the NMPC's settings and family (and its model, if given) at the next
    /// decision instant.
    pub fn set_pending_controller(
        &mut self,
        model: Option<P>,
        config: NmpcConfig,
        family: Box<dyn TrajectoryFamily>,
    ) {
        self.pending = Some(PendingController {
            model,
            config,
            family,
        });
    }

    /// Is a controller change waiting for the next decision instant?
    pub fn has_pending_controller(&self) -> bool {
        self.pending.is_some()
    }

    /// Schedule a torque impulse on the pendulum starting now.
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
        let m = self.section_targets.len() as u64;
        let target = self.section_targets[((k + m - 1) % m) as usize];
        let e = Vec2::new(x[2], x[3]) - target.eta();
        (self.section_q[0] * e[0] * e[0] + self.section_q[1] * e[1] * e[1]).sqrt()
    }

    /// Advance one plant step, appending its sample (and section point) to `out`.
    pub fn step(&mut self, out: &mut Records) {
        if self.status.is_finished() {
            return;
        }
        let t = self.time();
        if t >= self.duration - 0.5 * self.dt {
            self.status = RunStatus::Completed;
            return;
        }
        let measured = self.disturbances.measure(&self.state, t);

        if self.step_index == self.next_decision {
            if let Some(change) = self.pending.take() {
                self.section_q = change.config.q;
                self.section_targets = change.config.targets.clone();
                if let Controller::Nmpc(n) = &mut self.controller {
                    n.config = change.config;
                    n.family = change.family;
                    if let Some(model) = change.model {
                        n.model = model;
                    }
                }
            }
            let decision = self.controller.decide(&measured, t);
            let k = self.section_index;
            out.section.push(SectionPoint {
                k,
                t,
                state: self.state,
                eta_error_q: self.section_error(&self.state, k),
                decision,
            });
            self.section_index += 1;
            self.next_decision = self.step_index + self.steps_per_decision();
        }

        let lim = self.limits.force_limit;
        let force = (self.controller.force(&measured, t) + self.disturbances.force_noise(t))
            .clamp(-lim, lim);
        let torque = self.disturbances.torque(t) + self.user_torque;
        if !out.skip_trajectory {
            let s_ref = self
                .controller
                .reference(t)
                .map_or(self.state[0], |r| r.pos);
            out.trajectory.push(TrajectorySample {
                t,
                state: self.state,
                force,
                s_ref,
                torque,
            });
        }
        self.peaks.force = self.peaks.force.max(force.abs());

        let ext = Vec2::new(0.0, torque);
        let plant = &self.plant;
        let next = rk4_step(&self.state, self.dt, |x| {
            plant.state_derivative(x, force, &ext)
        });
        self.step_index += 1;
        let t_next = self.time();
        if !next.iter().all(|v| v.is_finite()) {
            self.status = RunStatus::Diverged { t: t_next };
            return;
        }
        self.state = next;
        self.peaks.s = self.peaks.s.max(next[0].abs());
        self.peaks.theta = self.peaks.theta.max(next[2].abs());
        if next[2].abs() > self.limits.angle_limit {
            self.status = RunStatus::Fell { t: t_next };
        } else if next[0].abs() >= self.limits.slide_limit {
            self.status = RunStatus::SlideLimit { t: t_next };
        } else if t_next >= self.duration - 0.5 * self.dt {
            self.status = RunStatus::Completed;
        }
    }

    /// Step until `t_end` (or the end of the run), appending to `out`.
    pub fn run_until(&mut self, t_end: f64, out: &mut Records) {
        while !self.status.is_finished() && self.time() < t_end - 0.5 * self.dt {
            self.step(out);
        }
    }

    /// Step to the end of the run, calling `progress(fraction)` now and then.
    pub fn run_to_end(&mut self, out: &mut Records, mut progress: impl FnMut(f64)) {
        let chunk = 1000u64;
        while !self.status.is_finished() {
            for _ in 0..chunk {
                self.step(out);
                if self.status.is_finished() {
                    break;
                }
            }
            progress((self.time() / self.duration).min(1.0));
        }
    }
}

/// The key figures of a run (`summary.json`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    /// "completed", "fell", "slide_limit" or "diverged".
    pub status: String,
    /// Time the run ended early, if it did (s).
    pub ended_at: Option<f64>,
    /// Did the section settle on its targets (each of the last `m` points within `tolerance`)?
    pub converged: bool,
    /// The tolerance used for `converged` on `||eta - eta_f||_Q`.
    pub tolerance: f64,
    /// Decisions taken.
    pub decisions: usize,
    /// Simulated time (s).
    pub final_time: f64,
    /// Final state `[s, s_dot, theta, theta_dot]`.
    pub final_state: [f64; 4],
    /// Largest `|s|` (m).
    pub max_abs_s: f64,
    /// Largest `|F|` (N).
    pub max_abs_force: f64,
    /// Largest `|theta|` (rad).
    pub max_abs_theta: f64,
    /// Median wall time of a decision (microseconds).
    pub decision_us_median: f64,
    /// Longest decision (microseconds).
    pub decision_us_max: f64,
    /// Final `||eta(t_k) - eta_f||_Q` (none if no section point was recorded).
    pub final_eta_error_q: Option<f64>,
}

impl Summary {
    /// Summarise a run from its records.
    pub fn new<P: UnderactuatedSystem>(
        sim: &Simulation<P>,
        records: &Records,
        tolerance: f64,
    ) -> Self {
        let status = sim.status();
        let ended_at = match status {
            RunStatus::Fell { t } | RunStatus::SlideLimit { t } | RunStatus::Diverged { t } => {
                Some(t)
            }
            _ => None,
        };
        let m = sim.section_targets.len().max(1);
        let sec = &records.section;
        let converged = !status.is_failure()
            && sec.len() > m
            && sec[sec.len() - m..]
                .iter()
                .all(|p| p.eta_error_q < tolerance);
        let mut times: Vec<f64> = sec
            .iter()
            .filter_map(|p| p.decision.map(|d| d.solve_us))
            .collect();
        times.sort_by(f64::total_cmp);
        let median = if times.is_empty() {
            0.0
        } else if times.len() % 2 == 1 {
            times[times.len() / 2]
        } else {
            0.5 * (times[times.len() / 2 - 1] + times[times.len() / 2])
        };
        let fs = sim.state();
        let final_state = [fs[0], fs[1], fs[2], fs[3]];
        Self {
            status: status.name().to_string(),
            ended_at,
            converged,
            tolerance,
            decisions: times.len(),
            final_time: sim.time(),
            final_state,
            max_abs_s: sim.peaks.s,
            max_abs_force: sim.peaks.force,
            max_abs_theta: sim.peaks.theta,
            decision_us_median: median,
            decision_us_max: times.last().copied().unwrap_or(0.0),
            final_eta_error_q: sec.last().map(|p| p.eta_error_q),
        }
    }
}
