//! The simulation worker: owns the settings in force and the [`Simulation`], and turns
//! commands into steps. The UI never keeps a copy of the settings of its own: the
//! worker publishes them ([`RunBatch::settings`]) whenever they change, and the app's
//! run part reads them from there.
//!
//! The same worker runs on a background thread in the app ([`SimLink::spawn`]) or
//! inline with a deterministic clock in tests and headless screenshots
//! ([`SimLink::inline`]). The UI thread only sends [`Command`]s and reads [`Batch`]es.
//!
//! A second run may go beside the first ([`Command::Compare`]): another controller on its
//! own copy of the plant, from the same state, with the same disturbances and pushes,
//! stepped in lockstep and published in the same batches.
//!
//! Back-pressure keeps memory bounded at any speed: the thread publishes into a
//! mailbox the UI empties at its own pace, and it stops simulating while what it has
//! produced and the UI has not yet taken exceeds [`MAX_PENDING`] samples. Commands are
//! handled every few milliseconds whatever the speed.

use pendulab_core::analysis::{inspect, member_path, InspectOptions, Inspection};
use pendulab_core::control::PathNode;
use pendulab_core::disturbance::Disturbance;
use pendulab_core::family::MAX_PARAMS;
use pendulab_core::model::State;
use pendulab_core::preset::{variant_label, ControllerKind, Preset};
use pendulab_core::simulation::{Capture, CapturedDecision, Records, RunStatus, Switch};
use pendulab_core::Simulation;
use pendulab_core::{Controller, SectionPoint};
use std::panic::AssertUnwindSafe;
#[cfg(not(target_arch = "wasm32"))]
use std::sync::mpsc::{self, Receiver, Sender};
use std::sync::{Arc, Mutex};
use std::time::Duration;
use web_time::Instant;

/// Most samples produced and not yet taken by the UI (the simulation waits beyond).
pub const MAX_PENDING: usize = 50_000;

/// Sample buffers the UI has emptied, handed back to the worker: at any speed the same
/// few buffers go round, instead of a fresh allocation of megabytes for every batch
/// (whose churn grew the resident memory of a long run at speed "max").
pub type Pool = Arc<Mutex<Vec<Vec<pendulab_core::TrajectorySample>>>>;

/// Buffers kept in the pool.
const POOL_SIZE: usize = 4;

/// Give an emptied buffer back.
pub fn recycle(pool: &Pool, mut v: Vec<pendulab_core::TrajectorySample>) {
    v.clear();
    let mut p = pool.lock().unwrap_or_else(|e| e.into_inner());
    if p.len() < POOL_SIZE && v.capacity() > 0 {
        p.push(v);
    }
}

fn fresh(pool: &Pool) -> Vec<pendulab_core::TrajectorySample> {
    pool.lock()
        .unwrap_or_else(|e| e.into_inner())
        .pop()
        .unwrap_or_default()
}

/// How fast simulated time runs against the wall clock.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Speed {
    /// A multiple of real time (0.1 to 10).
    Times(f64),
    /// As fast as the machine allows (and the UI can draw).
    Max,
}

impl Speed {
    /// The speeds offered in the top bar.
    pub const CHOICES: [Speed; 7] = [
        Speed::Times(0.1),
        Speed::Times(0.25),
        Speed::Times(0.5),
        Speed::Times(1.0),
        Speed::Times(2.0),
        Speed::Times(10.0),
        Speed::Max,
    ];

    /// Label for the speed menu.
    pub fn label(&self) -> String {
        match self {
            Speed::Times(x) => format!("{x}x"),
            Speed::Max => "max".into(),
        }
    }
}

/// What the UI asks of the simulation.
#[derive(Clone, Debug)]
pub enum Command {
    /// Run.
    Play,
    /// Hold.
    Pause,
    /// Advance exactly one `tau_c` of simulated time, then hold.
    Step,
    /// Start again from the initial state, with the settings in force (`None`) or with
    /// new ones (a preset loaded): a comparison follows with its own overrides.
    Reset(Option<Box<Preset>>),
    /// Continue from a moment of the run: a fresh run with the settings in force from
    /// this state and time (held). Unlike Reset, the UI keeps the history before it.
    Continue {
        /// The state then.
        state: State,
        /// The time then (s).
        t: f64,
    },
    /// A new initial state and start time for the next Reset (a pasted state, the
    /// Parameters panel's initial state).
    Initial {
        /// The state.
        state: State,
        /// The start time (s).
        t: f64,
    },
    /// Change the speed.
    Speed(Speed),
    /// New plant values (`[plant]`, description order): they act at once.
    Plant(Vec<f64>),
    /// New controller settings and controller model: they act at the next `t_k`.
    Controller(Box<Preset>),
    /// New disturbance list (noise levels): acts at once.
    Disturbances(Vec<Disturbance>),
    /// New sensors, actuator and estimator: fitted at once, at the state now.
    Sensing(Box<Preset>),
    /// Run a second controller beside the first (the settings in force with these
    /// overrides of `controller.*` or `model.*`; both runs restart from the first's
    /// initial state), or stop doing so (the first run goes on).
    Compare(Option<Vec<String>>),
    /// A torque impulse on the first unactuated joint, now.
    Kick {
        /// N m.
        magnitude: f64,
        /// s.
        length: f64,
    },
    /// The torque of a mouse drag (0 when released).
    UserTorque(f64),
    /// Play as fast as possible to simulated time `t`, then hold there (a link's
    /// `until`).
    RunUntil(f64),
    /// Look inside decisions (the inspector), or stop (`None`).
    Inspect(Option<Box<InspectRequest>>),
    /// The prediction of the inspected decision for other parameters `p`.
    InspectMember([f64; MAX_PARAMS]),
    /// Panic inside the worker (to test that the app survives it).
    #[doc(hidden)]
    Crash,
}

/// Which decision the inspector shows, and how.
#[derive(Clone, Debug, PartialEq)]
pub struct InspectRequest {
    /// Grid, slice and fan.
    pub options: InspectOptions,
    /// `None`: the latest decision, as the run takes them; else this recorded decision,
    /// solved again from its recorded state with the settings in force.
    pub at: Option<SectionPoint>,
}

/// A decision seen from inside, for the inspector.
#[derive(Clone, Debug)]
pub struct InspectorResult {
    /// The inspection, or why there is none.
    pub inspection: Result<Inspection, String>,
    /// Captured as the run took it (else solved again from a recorded state: the
    /// controller starts cold there, so its iterates may differ from the run's).
    pub exact: bool,
}

/// The prediction for a member of the family chosen on the landscape.
#[derive(Clone, Debug, PartialEq)]
pub struct MemberResult {
    /// Its parameters.
    pub p: [f64; MAX_PARAMS],
    /// Its prediction over the interval.
    pub path: Vec<PathNode>,
}

/// Least wall time between two inspections of the latest decision while playing.
const INSPECT_EVERY: Duration = Duration::from_millis(200);

/// A comparison's settings as the UI shows them.
#[derive(Clone, Debug)]
pub struct Variant {
    /// The overrides that make it.
    pub with: Vec<String>,
    /// Its short name (`lqr`, `tau_c=0.8`).
    pub label: String,
    /// Its settings.
    pub preset: Arc<Preset>,
}

/// What one run has done since the last batch (the main run's and the comparison's).
#[derive(Clone, Debug, Default)]
pub struct RunBatch {
    /// The run restarted before these samples: drop its history first.
    pub reset: bool,
    /// Its settings, when they changed since the last batch.
    pub settings: Option<Arc<Preset>>,
    /// New trajectory samples.
    pub samples: Vec<pendulab_core::TrajectorySample>,
    /// What the controller saw at each of them (with sensing set; else empty).
    pub seen: Vec<pendulab_core::sensing::Seen>,
    /// New section points.
    pub section: Vec<pendulab_core::SectionPoint>,
    /// New swing-up switches.
    pub switches: Vec<Switch>,
    /// Run status now.
    pub status: Option<RunStatus>,
    /// Current state.
    pub state: State,
    /// Current reference for `q_a`, if a reference is tracked.
    pub reference: Option<f64>,
    /// The state the controller used now (with sensing set).
    pub estimate: Option<State>,
}

impl RunBatch {
    #[cfg(not(target_arch = "wasm32"))]
    fn merge(&mut self, mut newer: RunBatch, pool: &Pool) {
        if newer.reset {
            recycle(pool, std::mem::take(&mut self.samples));
            let settings = newer.settings.take().or(self.settings.take());
            *self = newer;
            self.settings = settings;
            return;
        }
        if self.seen.len() == self.samples.len() && newer.seen.len() == newer.samples.len() {
            self.seen.extend(newer.seen);
        } else {
            // Sensing fitted or taken off between the two: the rows no longer pair up.
            self.seen.clear();
        }
        if self.samples.is_empty() {
            std::mem::swap(&mut self.samples, &mut newer.samples);
        } else {
            self.samples.extend_from_slice(&newer.samples);
        }
        recycle(pool, std::mem::take(&mut newer.samples));
        self.section.extend(newer.section);
        self.switches.extend(newer.switches);
        if newer.settings.is_some() {
            self.settings = newer.settings;
        }
        self.status = newer.status;
        self.state = newer.state;
        self.reference = newer.reference;
        self.estimate = newer.estimate;
    }
}

/// What the simulation has done since the last batch.
#[derive(Clone, Debug, Default)]
pub struct Batch {
    /// The main run's part.
    pub run: RunBatch,
    /// Simulated time now.
    pub time: f64,
    /// Running or held.
    pub playing: bool,
    /// A controller change is waiting for the next `t_k`.
    pub pending_controller: bool,
    /// The worker panicked: this is its message (Reset recovers).
    pub error: Option<String>,
    /// Commands handled so far (the UI trusts `playing` once its own are in).
    pub handled: u64,
    /// The comparison run's part, while one runs.
    pub compare: Option<RunBatch>,
    /// The comparison's settings, when it started or they changed.
    pub variant: Option<Variant>,
    /// The comparison was removed, and why when the worker ended it.
    pub compare_removed: Option<Option<String>>,
    /// A new inspection of a decision.
    pub inspection: Option<Box<InspectorResult>>,
    /// A member's prediction asked for.
    pub member: Option<MemberResult>,
}

impl Batch {
    /// Fold a newer batch into this one (the mailbox holds one merged batch); emptied
    /// buffers go back to `pool`.
    #[cfg(not(target_arch = "wasm32"))]
    fn merge(&mut self, newer: Batch, pool: &Pool) {
        self.run.merge(newer.run, pool);
        match (&mut self.compare, newer.compare) {
            (Some(a), Some(b)) => a.merge(b, pool),
            (slot, b) => *slot = b,
        }
        if newer.variant.is_some() {
            self.variant = newer.variant;
        }
        if newer.compare_removed.is_some() {
            self.compare_removed = newer.compare_removed;
        }
        if newer.inspection.is_some() {
            self.inspection = newer.inspection;
        }
        if newer.member.is_some() {
            self.member = newer.member;
        }
        self.time = newer.time;
        self.playing = newer.playing;
        self.pending_controller = newer.pending_controller;
        self.error = newer.error;
        self.handled = newer.handled;
    }
}

/// One run: its settings, its simulation and what it has recorded since the last batch.
struct Run {
    preset: Arc<Preset>,
    sim: Simulation,
    out: Records,
    /// The run restarted: the next batch says so.
    reset: bool,
    /// Its settings changed: the next batch carries them.
    changed: bool,
    switches_sent: usize,
}

impl Run {
    fn new(preset: Arc<Preset>) -> Self {
        let sim = build(&preset);
        Self {
            preset,
            sim,
            out: Records::default(),
            reset: true,
            changed: true,
            switches_sent: 0,
        }
    }

    /// Start again from the settings' initial state (`reset`: the UI drops its history).
    fn restart(&mut self, reset: bool) {
        self.sim = build(&self.preset);
        self.out.clear();
        self.reset |= reset;
        self.switches_sent = 0;
    }

    /// The settings, to change (the next batch carries them).
    fn settings(&mut self) -> &mut Preset {
        self.changed = true;
        Arc::make_mut(&mut self.preset)
    }

    fn take(&mut self, samples: Vec<pendulab_core::TrajectorySample>) -> RunBatch {
        let t = self.sim.time();
        let all = self.sim.switches();
        let switches = all[self.switches_sent.min(all.len())..].to_vec();
        self.switches_sent = all.len();
        RunBatch {
            reset: std::mem::take(&mut self.reset),
            settings: std::mem::take(&mut self.changed).then(|| self.preset.clone()),
            samples: std::mem::replace(&mut self.out.trajectory, samples),
            seen: std::mem::take(&mut self.out.seen),
            section: std::mem::take(&mut self.out.section),
            switches,
            status: Some(self.sim.status()),
            state: self.sim.state(),
            reference: self.sim.controller.reference(t).map(|r| r.pos),
            estimate: self.sim.seen().map(|s| s.estimate),
        }
    }
}

/// A second run beside the first, and the overrides that make it.
struct Comparison {
    with: Vec<String>,
    run: Run,
}

/// The simulation and its play state.
pub struct Worker {
    main: Run,
    playing: bool,
    speed: Speed,
    error: Option<String>,
    handled: u64,
    compare: Option<Comparison>,
    /// The comparison's settings changed (the next batch carries them).
    variant_changed: bool,
    /// The comparison ended (and why, when the worker ended it).
    compare_removed: Option<Option<String>>,
    pool: Pool,
    /// Play to this time as fast as possible, then hold (`RunUntil`).
    until: Option<f64>,
    /// The inspector's request, while it is open.
    inspect: Option<InspectRequest>,
    /// The decision inspected last, and when.
    inspected: Option<(Inspected, Instant)>,
    /// The decision shown and the controller that took it (a recorded one's: built from
    /// the settings in force).
    inspected_decision: Option<(CapturedDecision, Option<Controller>)>,
    /// An inspection for the next batch.
    inspection: Option<Box<InspectorResult>>,
    /// A member's prediction for the next batch.
    member: Option<MemberResult>,
    /// The run's latest section point (the decision shown before any is captured).
    last_point: Option<SectionPoint>,
}

/// Which decision the inspector was last given.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Inspected {
    /// Decision `k` at `t_k`, captured as the run took it.
    Captured(u64, f64),
    /// A recorded decision, solved again (or none could be: the reason was sent).
    Recorded,
}

fn build(preset: &Preset) -> Simulation {
    let mut sim = preset.build();
    // The app runs until the user stops it.
    sim.set_duration(f64::INFINITY);
    sim
}

/// The reason a decision cannot be looked inside, for a controller that takes none.
fn not_nmpc(kind: &str) -> String {
    format!("controller.kind = {kind}: only the NMPC takes decisions to look inside")
}

impl Worker {
    /// A worker on `preset`, held at `t = 0`.
    pub fn new(preset: Preset) -> Self {
        Self {
            main: Run::new(Arc::new(preset)),
            playing: false,
            speed: Speed::Times(1.0),
            error: None,
            handled: 0,
            compare: None,
            variant_changed: false,
            compare_removed: None,
            pool: Pool::default(),
            until: None,
            inspect: None,
            inspected: None,
            inspected_decision: None,
            inspection: None,
            member: None,
            last_point: None,
        }
    }

    /// The pool its sample buffers come from and go back to.
    pub fn pool(&self) -> Pool {
        self.pool.clone()
    }

    /// The comparison run's simulation, if one runs (read only).
    pub fn comparison(&self) -> Option<&Simulation> {
        self.compare.as_ref().map(|c| &c.run.sim)
    }

    /// The comparison of the settings in force with its overrides, restarted with the
    /// main run; one that can no longer be made ends, with the reason.
    fn rebase_comparison(&mut self, reset: bool) {
        let Some(c) = self.compare.as_mut() else {
            return;
        };
        match self.main.preset.variant(&c.with) {
            Ok(p) => {
                c.run.preset = Arc::new(p);
                c.run.changed = true;
                c.run.restart(reset);
                self.variant_changed = true;
            }
            Err(e) => {
                self.compare = None;
                self.compare_removed = Some(Some(format!("the comparison ends: {e}")));
            }
        }
    }

    /// The main run starts again (and a comparison with it): `reset` drops the UI's
    /// history, a branch (`Continue`) keeps what came before.
    fn restart(&mut self, reset: bool) {
        self.main.restart(reset);
        self.inspected = None;
        self.last_point = None;
        self.error = None;
        // A restarted run waits for Play.
        self.playing = false;
        self.rebase_comparison(reset);
    }

    /// Is either run still going (whether playing or held)?
    fn running(&self) -> bool {
        !self.main.sim.status().is_finished()
            || self
                .compare
                .as_ref()
                .is_some_and(|c| !c.run.sim.status().is_finished())
    }

    /// Is the simulation running (either run, while a comparison goes on)?
    pub fn playing(&self) -> bool {
        self.playing && self.error.is_none() && self.running()
    }

    /// The speed setting.
    pub fn speed(&self) -> Speed {
        self.speed
    }

    /// The settings the simulation runs with.
    pub fn preset(&self) -> &Preset {
        &self.main.preset
    }

    /// The simulation (read only).
    pub fn simulation(&self) -> &Simulation {
        &self.main.sim
    }

    /// Samples produced and not yet taken.
    pub fn pending(&self) -> usize {
        self.main.out.trajectory.len()
            + self
                .compare
                .as_ref()
                .map_or(0, |c| c.run.out.trajectory.len())
    }

    /// Step both runs to `t`.
    fn run_until(&mut self, t: f64) {
        self.main.sim.run_until(t, &mut self.main.out);
        if let Some(c) = self.compare.as_mut() {
            c.run.sim.run_until(t, &mut c.run.out);
        }
    }

    /// Inspect the latest decision the run has taken, if it is new (and, while playing,
    /// not within [`INSPECT_EVERY`] of the last).
    fn refresh_inspection(&mut self) {
        let Some(req) = self.inspect.as_ref().filter(|r| r.at.is_none()) else {
            return;
        };
        let options = req.options;
        self.main.sim.set_capture(Capture::Every);
        let Some(c) = self.main.sim.captured().cloned() else {
            if self.inspected.is_some() {
                return;
            }
            // Decisions taken before the inspector opened were not captured: the latest
            // is solved again from its recorded state until the run takes another.
            let recorded = self.last_point.filter(|p| p.decision.is_some());
            if let Some(point) = recorded {
                self.inspected = Some((Inspected::Recorded, Instant::now()));
                self.inspect_recorded(&options, &point);
            } else if self.main.sim.controller.nmpc().is_none() {
                self.inspected = Some((Inspected::Recorded, Instant::now()));
                self.inspection = Some(Box::new(InspectorResult {
                    inspection: Err(not_nmpc(self.main.sim.controller.kind_name())),
                    exact: true,
                }));
            }
            return;
        };
        if let Some((seen, at)) = self.inspected {
            let same = seen == Inspected::Captured(c.k, c.t);
            if same || (self.playing() && at.elapsed() < INSPECT_EVERY) {
                return;
            }
        }
        let Some(nmpc) = self.main.sim.controller.nmpc() else {
            return;
        };
        self.inspected = Some((Inspected::Captured(c.k, c.t), Instant::now()));
        let inspection = inspect(nmpc, c.clone(), &options).map_err(|e| e.to_string());
        let decision = c;
        self.inspected_decision = Some((decision, None));
        self.inspection = Some(Box::new(InspectorResult {
            inspection,
            exact: true,
        }));
    }

    /// Inspect a recorded decision: solved again from its state with the settings in force.
    fn inspect_recorded(&mut self, options: &InspectOptions, point: &SectionPoint) {
        let controller = self.main.preset.build_controller();
        let result = match controller.nmpc() {
            None => Err(not_nmpc(controller.kind_name())),
            Some(nmpc) => {
                let seen = controller.nmpc_view(&point.state);
                let m = nmpc.config().targets.len();
                let target = point
                    .decision
                    .map_or((point.k % m as u64) as usize, |d| d.target);
                let (report, iterates) = nmpc.decision_traced(&seen, target);
                let decision = CapturedDecision {
                    k: point.k,
                    t: point.t,
                    measured: seen,
                    state: point.state,
                    report,
                    iterates,
                };
                let out = inspect(nmpc, decision.clone(), options).map_err(|e| e.to_string());
                self.inspected_decision = Some((decision, None));
                out
            }
        };
        if let Some((_, slot)) = self.inspected_decision.as_mut() {
            *slot = Some(controller);
        }
        self.inspection = Some(Box::new(InspectorResult {
            inspection: result,
            exact: false,
        }));
    }

    /// Carry out one command.
    pub fn handle(&mut self, cmd: Command) {
        self.handled += 1;
        match cmd {
            Command::Inspect(None) => {
                self.inspect = None;
                self.inspected = None;
                self.inspected_decision = None;
                self.main.sim.set_capture(Capture::Off);
            }
            Command::Inspect(Some(req)) => {
                self.inspected = None;
                match &req.at {
                    Some(point) => {
                        self.main.sim.set_capture(Capture::Off);
                        self.inspect_recorded(&req.options, point);
                    }
                    None => self.main.sim.set_capture(Capture::Every),
                }
                self.inspect = Some(*req);
            }
            Command::InspectMember(p) => {
                if let Some((decision, own)) = &self.inspected_decision {
                    let nmpc = match own {
                        Some(c) => c.nmpc(),
                        None => self.main.sim.controller.nmpc(),
                    };
                    if let Some(n) = nmpc {
                        self.member = Some(MemberResult {
                            p,
                            path: member_path(n, decision, &p),
                        });
                    }
                }
            }
            Command::Play => self.playing = true,
            Command::Pause => self.playing = false,
            Command::Step => {
                self.playing = false;
                let t = self.main.sim.time() + self.main.sim.controller.tau_c();
                self.run_until(t);
            }
            Command::Reset(preset) => {
                if let Some(p) = preset {
                    self.main.preset = Arc::new(*p);
                    self.main.changed = true;
                }
                self.restart(true);
            }
            Command::Continue { state, t } => {
                let p = self.main.settings();
                p.initial = state;
                p.start_time = t;
                // The UI keeps both runs' history before the moment.
                self.restart(false);
            }
            Command::Initial { state, t } => {
                let p = self.main.settings();
                p.initial = state;
                p.start_time = t;
            }
            Command::Compare(None) => {
                if self.compare.take().is_some() {
                    self.compare_removed = Some(None);
                }
            }
            Command::Compare(Some(with)) => {
                self.compare = Some(Comparison {
                    with,
                    run: Run::new(self.main.preset.clone()),
                });
                // Both start again together from the first run's initial state.
                self.restart(true);
            }
            Command::Speed(s) => self.speed = s,
            Command::Plant(values) => {
                // The same plant for both runs, each with its own copy of it.
                let runs = std::iter::once(&mut self.main)
                    .chain(self.compare.as_mut().map(|c| &mut c.run));
                for run in runs {
                    let p = run.settings();
                    p.plant = values.clone();
                    let (plant, limits) = (p.plant_model(), p.limits());
                    run.sim.plant = plant;
                    run.sim.limits = limits;
                }
                self.variant_changed |= self.compare.is_some();
            }
            Command::Controller(preset) => {
                let kind_changed = preset.controller.kind != self.main.preset.controller.kind;
                let p = self.main.settings();
                p.controller = preset.controller.clone();
                p.model = preset.model.clone();
                if kind_changed {
                    // Another kind of controller is a new run: it takes effect on Reset.
                    return;
                }
                let sim = &mut self.main.sim;
                match preset.controller.kind {
                    ControllerKind::Nmpc => sim.set_pending_controller(
                        Some(preset.model_params()),
                        preset.nmpc_config(),
                        preset.family(),
                    ),
                    ControllerKind::Lqr | ControllerKind::SwingUp => sim
                        .set_pending_replacement(preset.build_controller(), preset.section_rule()),
                    ControllerKind::None => {}
                }
            }
            Command::Disturbances(list) => {
                let scheduled = self.main.preset.disturbances.len();
                let now = self.main.sim.time();
                // Keep the kicks given since (appended after the scheduled ones).
                let kicks: Vec<Disturbance> = self
                    .main
                    .sim
                    .disturbances
                    .list
                    .iter()
                    .skip(scheduled)
                    .filter(|d| d.at + d.length >= now)
                    .cloned()
                    .collect();
                let runs = std::iter::once(&mut self.main)
                    .chain(self.compare.as_mut().map(|c| &mut c.run));
                for run in runs {
                    run.settings().disturbances = list.clone();
                    run.sim.disturbances.list = list.clone();
                    run.sim.disturbances.list.extend(kicks.iter().cloned());
                }
                self.variant_changed |= self.compare.is_some();
            }
            Command::Sensing(p) => {
                let runs = std::iter::once(&mut self.main)
                    .chain(self.compare.as_mut().map(|c| &mut c.run));
                for run in runs {
                    run.settings().sensing = p.sensing.clone();
                    let (state, step) = (run.sim.state(), run.sim.steps());
                    let fitted = run.settings().sensing_loop_from(&state, step);
                    run.sim.set_sensing(fitted);
                }
                self.variant_changed |= self.compare.is_some();
            }
            Command::Kick { magnitude, length } => {
                self.main.sim.kick(magnitude, length);
                if let Some(c) = self.compare.as_mut() {
                    c.run.sim.kick(magnitude, length);
                }
            }
            Command::UserTorque(t) => {
                self.main.sim.user_torque = t;
                if let Some(c) = self.compare.as_mut() {
                    c.run.sim.user_torque = t;
                }
            }
            Command::RunUntil(t) => {
                self.until = Some(t);
                self.playing = true;
            }
            Command::Crash => panic!("simulated crash of the simulation thread"),
        }
    }

    /// Simulate up to `seconds` more of simulated time (if playing), stopping early when
    /// [`MAX_PENDING`] samples wait for the UI.
    pub fn advance(&mut self, seconds: f64) {
        if !self.playing() {
            return;
        }
        if self.until.is_some() {
            return self.advance_for(Duration::from_millis(8));
        }
        let mut now = self.time();
        let end = now + seconds;
        let dt = self.main.sim.dt();
        while self.playing() && now < end - 0.5 * dt && self.pending() < MAX_PENDING {
            let t = (now + 0.05).min(end);
            self.run_until(t);
            now = t;
        }
    }

    /// Simulate for about `budget` of wall time (speed "max"), within [`MAX_PENDING`];
    /// a `RunUntil` time is reached exactly, and the run holds there.
    pub fn advance_for(&mut self, budget: Duration) {
        let start = Instant::now();
        while self.playing() && start.elapsed() < budget && self.pending() < MAX_PENDING {
            let limit = self.until.unwrap_or(f64::INFINITY);
            let t = (self.time() + 0.05).min(limit);
            self.run_until(t);
            if self.time() >= limit - 0.5 * self.main.sim.dt() {
                self.until = None;
                self.playing = false;
            }
        }
    }

    /// Is it playing to a `RunUntil` time?
    pub fn running_until(&self) -> bool {
        self.until.is_some()
    }

    /// The time both runs have reached (the later of the two: a run that ended early
    /// stays where it ended).
    fn time(&self) -> f64 {
        let t = self.main.sim.time();
        match &self.compare {
            Some(c) if self.main.sim.status().is_finished() => t.max(c.run.sim.time()),
            _ => t,
        }
    }

    /// Everything new since the last batch.
    pub fn take_batch(&mut self) -> Batch {
        if let Some(p) = self.main.out.section.last() {
            self.last_point = Some(*p);
        }
        self.refresh_inspection();
        let variant = std::mem::take(&mut self.variant_changed)
            .then(|| {
                self.compare.as_ref().map(|c| Variant {
                    label: variant_label(&c.with),
                    with: c.with.clone(),
                    preset: c.run.preset.clone(),
                })
            })
            .flatten();
        Batch {
            run: self.main.take(fresh(&self.pool)),
            time: self.time(),
            playing: self.playing(),
            pending_controller: self.main.sim.has_pending_controller(),
            error: self.error.clone(),
            handled: self.handled,
            compare: self.compare.as_mut().map(|c| c.run.take(Vec::new())),
            variant,
            compare_removed: self.compare_removed.take(),
            inspection: self.inspection.take(),
            member: self.member.take(),
        }
    }

    /// Run `f` on the worker, turning a panic into an error the UI shows.
    fn guarded(&mut self, f: impl FnOnce(&mut Self)) {
        let result = std::panic::catch_unwind(AssertUnwindSafe(|| f(self)));
        if let Err(payload) = result {
            let msg = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            self.error = Some(format!(
                "the simulation stopped: {msg}. Reset to start again."
            ));
            self.playing = false;
        }
    }
}

/// The batch the thread has published and the UI has not taken yet.
#[cfg(not(target_arch = "wasm32"))]
type Mailbox = Arc<Mutex<Option<Batch>>>;

/// The UI's handle on the simulation.
pub enum SimLink {
    /// A background thread owns the worker.
    #[cfg(not(target_arch = "wasm32"))]
    Thread {
        /// Commands to the thread.
        tx: Sender<Command>,
        /// What the thread has published.
        mailbox: Mailbox,
        /// Where emptied sample buffers go back.
        pool: Pool,
    },
    /// The worker runs on the UI thread against the wall clock, a slice of at most
    /// [`SLICE`] each frame (the browser, which has no threads).
    Sliced {
        /// The worker.
        worker: Box<Worker>,
        /// When the last slice ran.
        last: Instant,
    },
    /// The worker runs in the UI thread, advanced by `frame_dt` of simulated time per
    /// frame while playing: a deterministic clock for tests and screenshots.
    Inline {
        /// The worker.
        worker: Box<Worker>,
        /// Simulated seconds per frame at 1x.
        frame_dt: f64,
    },
}

/// Wall time the browser's worker takes of each frame at least (at speed max).
pub const SLICE: Duration = Duration::from_millis(8);

/// Wall time the browser's worker takes of a frame at most.
pub const MAX_SLICE: Duration = Duration::from_millis(50);

/// The most wall time one frame of the page advances a run playing at a multiple of real
/// time: a page hidden for minutes comes back a second later, not minutes.
pub const CATCH_UP: Duration = Duration::from_secs(1);

impl SimLink {
    /// The worker on the UI thread against the wall clock, in slices (the browser).
    pub fn sliced(preset: Preset) -> Self {
        Self::Sliced {
            worker: Box::new(Worker::new(preset)),
            last: Instant::now(),
        }
    }

    /// The worker, when it runs on this thread.
    pub fn local_worker(&self) -> Option<&Worker> {
        match self {
            Self::Inline { worker, .. } | Self::Sliced { worker, .. } => Some(worker),
            #[cfg(not(target_arch = "wasm32"))]
            Self::Thread { .. } => None,
        }
    }

    /// Start the simulation thread on `preset`; it wakes the UI through `wake`.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn spawn(preset: Preset, wake: impl Fn() + Send + 'static) -> Self {
        let (tx, rx) = mpsc::channel::<Command>();
        let mailbox: Mailbox = Arc::new(Mutex::new(None));
        let m = mailbox.clone();
        let worker = Worker::new(preset);
        let pool = worker.pool();
        std::thread::Builder::new()
            .name("pendulab-simulation".into())
            .spawn(move || thread_main(worker, rx, m, wake))
            .expect("the simulation thread starts");
        Self::Thread { tx, mailbox, pool }
    }

    /// An inline worker with a deterministic clock.
    pub fn inline(preset: Preset) -> Self {
        Self::Inline {
            worker: Box::new(Worker::new(preset)),
            frame_dt: 1.0 / 60.0,
        }
    }

    /// Give a batch's emptied sample buffer back to the worker.
    pub fn recycle(&self, samples: Vec<pendulab_core::TrajectorySample>) {
        match self {
            #[cfg(not(target_arch = "wasm32"))]
            Self::Thread { pool, .. } => recycle(pool, samples),
            Self::Inline { worker, .. } | Self::Sliced { worker, .. } => {
                recycle(&worker.pool, samples)
            }
        }
    }

    /// Send a command.
    pub fn send(&mut self, cmd: Command) {
        match self {
            #[cfg(not(target_arch = "wasm32"))]
            Self::Thread { tx, .. } => {
                let _ = tx.send(cmd);
            }
            Self::Inline { worker, .. } | Self::Sliced { worker, .. } => {
                worker.guarded(|w| w.handle(cmd))
            }
        }
    }

    /// Collect what the simulation produced (one frame's worth for the inline clock).
    pub fn poll(&mut self) -> Option<Batch> {
        match self {
            #[cfg(not(target_arch = "wasm32"))]
            Self::Thread { mailbox, .. } => {
                mailbox.lock().unwrap_or_else(|e| e.into_inner()).take()
            }
            Self::Sliced { worker, last } => {
                let now = Instant::now();
                // Real time at any frame rate: a slow frame (a software renderer at 5
                // frames a second) advances by its whole wall time; only a page that
                // was hidden (no frames for seconds) is held to CATCH_UP.
                let wall = now.duration_since(*last).min(CATCH_UP);
                *last = now;
                // At speed max (or playing to a time) the simulation takes 60 % of the
                // page's time, between SLICE and MAX_SLICE a frame: where drawing is
                // slow (a software rasteriser) it still gets most of the thread, and a
                // click is answered within a frame.
                let budget = wall.mul_f64(0.6).clamp(SLICE, MAX_SLICE);
                worker.guarded(|w| match w.speed() {
                    Speed::Times(x) if !w.running_until() => w.advance(wall.as_secs_f64() * x),
                    _ => w.advance_for(budget),
                });
                Some(worker.take_batch())
            }
            Self::Inline { worker, frame_dt } => {
                let dt = *frame_dt;
                worker.guarded(|w| match w.speed() {
                    Speed::Times(x) => w.advance(dt * x),
                    Speed::Max => w.advance(dt * 10.0),
                });
                Some(worker.take_batch())
            }
        }
    }

    /// Simulate `seconds` more at once (inline only), handing each chunk to `absorb` so
    /// that nothing but the bounded history holds the run.
    pub fn advance_inline(&mut self, seconds: f64, mut absorb: impl FnMut(Batch)) {
        if let Self::Inline { worker, .. } = self {
            let end = worker.time() + seconds;
            loop {
                let before = worker.time();
                let left = end - before;
                if left <= 0.5 * worker.simulation().dt() {
                    break;
                }
                worker.guarded(|w| {
                    let was = w.playing;
                    w.playing = true;
                    w.advance(left);
                    w.playing = was;
                });
                absorb(worker.take_batch());
                if worker.time() <= before || !worker.running() {
                    break;
                }
            }
        }
    }
}

#[cfg(not(target_arch = "wasm32"))]
fn thread_main(mut worker: Worker, rx: Receiver<Command>, mailbox: Mailbox, wake: impl Fn()) {
    let tick = Duration::from_millis(8);
    let mut last = Instant::now();
    let mut dirty = false;
    loop {
        // Hold on the command channel while idle: a paused simulation costs nothing. At
        // speed "max" there is no wait: the slices of simulation are the only pause.
        let wait = if worker.playing() && worker.speed() == Speed::Max {
            Duration::ZERO
        } else if worker.playing() || dirty {
            tick
        } else {
            Duration::from_millis(250)
        };
        let mut changed = false;
        match rx.recv_timeout(wait) {
            Ok(cmd) => {
                worker.guarded(|w| w.handle(cmd));
                changed = true;
            }
            Err(mpsc::RecvTimeoutError::Disconnected) => return,
            Err(mpsc::RecvTimeoutError::Timeout) => {}
        }
        for cmd in rx.try_iter() {
            worker.guarded(|w| w.handle(cmd));
            changed = true;
        }
        let now = Instant::now();
        let wall = now.duration_since(last).min(Duration::from_millis(100));
        last = now;
        if worker.playing() {
            worker.guarded(|w| match w.speed() {
                Speed::Times(x) => w.advance(wall.as_secs_f64() * x),
                Speed::Max => w.advance_for(tick),
            });
            changed = true;
        }
        dirty |= changed;
        if dirty {
            let mut slot = mailbox.lock().unwrap_or_else(|e| e.into_inner());
            let held = slot.as_ref().map_or(0, |b| b.run.samples.len());
            // Publish only while the UI keeps up; otherwise the samples wait here (and the
            // simulation waits once MAX_PENDING of them do).
            if held + worker.pending() <= MAX_PENDING || slot.is_none() || worker.main.reset {
                let batch = worker.take_batch();
                match slot.as_mut() {
                    Some(b) => b.merge(batch, &worker.pool),
                    None => *slot = Some(batch),
                }
                drop(slot);
                dirty = false;
                wake();
            }
        }
    }
}

#[cfg(all(test, not(target_arch = "wasm32")))]
mod tests {
    use super::*;

    fn preset() -> Preset {
        Preset::load("ecp505-stabilize", &["initial.theta=0.0".into()]).unwrap()
    }

    #[test]
    fn a_slow_consumer_bounds_what_waits_and_commands_still_act() {
        let link = SimLink::spawn(preset(), || {});
        let SimLink::Thread { tx, mailbox, .. } = &link else {
            unreachable!()
        };
        tx.send(Command::Speed(Speed::Max)).unwrap();
        tx.send(Command::Play).unwrap();
        // Nobody takes the batches for a while: the thread must stop at the bound.
        std::thread::sleep(Duration::from_millis(600));
        let held = mailbox
            .lock()
            .unwrap()
            .as_ref()
            .map_or(0, |b| b.run.samples.len());
        assert!(held > 0, "the simulation ran");
        assert!(
            held <= MAX_PENDING + 5_000,
            "{held} samples wait for the UI"
        );
        std::thread::sleep(Duration::from_millis(300));
        let later = mailbox
            .lock()
            .unwrap()
            .as_ref()
            .map_or(0, |b| b.run.samples.len());
        assert_eq!(
            later, held,
            "no more is produced while the UI does not keep up"
        );
        // Pause is handled although the UI is behind, and the consumer drains at its pace.
        tx.send(Command::Pause).unwrap();
        std::thread::sleep(Duration::from_millis(50));
        let drained = mailbox.lock().unwrap().take().unwrap();
        assert_eq!(drained.run.samples.len(), held);
        std::thread::sleep(Duration::from_millis(300));
        let after = mailbox
            .lock()
            .unwrap()
            .take()
            .expect("the paused state is published");
        assert!(!after.playing);
        std::thread::sleep(Duration::from_millis(300));
        assert!(mailbox.lock().unwrap().is_none(), "paused: nothing new");
    }
}
