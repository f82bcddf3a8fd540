//! The simulation worker: owns the [`Simulation`] and turns commands into steps.
//!
//! The same worker runs on a background thread in the app ([`SimLink::spawn`]) or
//! inline with a deterministic clock in tests and headless screenshots
//! ([`SimLink::inline`]). The UI thread only sends [`Command`]s and reads [`Batch`]es.

use pendulab_core::disturbance::Disturbance;
use pendulab_core::model::Ecp505;
use pendulab_core::preset::{ControllerKind, PlantConfig, Preset};
use pendulab_core::simulation::{Records, RunStatus, SectionPoint, TrajectorySample};
use pendulab_core::Simulation;
use std::panic::AssertUnwindSafe;
use std::sync::mpsc::{self, Receiver, Sender};
use std::time::{Duration, Instant};

/// How fast simulated time runs against the wall clock.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Speed {
    /// A multiple of real time (0.1 to 10).
    Times(f64),
    /// As fast as the machine allows.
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
    /// Start again from this preset's initial state (its settings in full).
    Reset(Box<Preset>),
    /// Change the speed.
    Speed(Speed),
    /// New plant parameters and limits: they act at once.
    Plant(PlantConfig),
    /// New controller settings and controller model: they act at the next `t_k`.
    Controller(Box<Preset>),
    /// New disturbance list (noise levels): acts at once.
    Disturbances(Vec<Disturbance>),
    /// A torque impulse on the pendulum, now.
    Kick {
        /// N m.
        magnitude: f64,
        /// s.
        length: f64,
    },
    /// The torque of a mouse drag on the pendulum (0 when released).
    UserTorque(f64),
    /// Panic inside the worker (to test that the app survives it).
    #[doc(hidden)]
    Crash,
}

/// What the simulation has done since the last batch.
#[derive(Clone, Debug, Default)]
pub struct Batch {
    /// The run restarted before these samples: drop the history first.
    pub reset: bool,
    /// New trajectory samples.
    pub samples: Vec<TrajectorySample>,
    /// New section points.
    pub section: Vec<SectionPoint>,
    /// Simulated time now.
    pub time: f64,
    /// Run status now.
    pub status: Option<RunStatus>,
    /// Running or held.
    pub playing: bool,
    /// A controller change is waiting for the next `t_k`.
    pub pending_controller: bool,
    /// Current state `(s, s', theta, theta')`.
    pub state: [f64; 4],
    /// Current `s_ref`, if a reference is tracked.
    pub s_ref: Option<f64>,
    /// The worker panicked: this is its message (Reset recovers).
    pub error: Option<String>,
}

/// The simulation and its play state.
pub struct Worker {
    preset: Preset,
    sim: Simulation<Ecp505>,
    playing: bool,
    speed: Speed,
    out: Records,
    reset: bool,
    error: Option<String>,
}

fn build(preset: &Preset) -> Simulation<Ecp505> {
    let mut sim = preset.build();
    // The app runs until the user stops it.
    sim.set_duration(f64::INFINITY);
    sim
}

impl Worker {
    /// A worker on `preset`, held at `t = 0`.
    pub fn new(preset: Preset) -> Self {
        let sim = build(&preset);
        Self {
            preset,
            sim,
            playing: false,
            speed: Speed::Times(1.0),
            out: Records::default(),
            reset: true,
            error: None,
        }
    }

    /// Is the simulation running?
    pub fn playing(&self) -> bool {
        self.playing && self.error.is_none() && !self.sim.status().is_finished()
    }

    /// The speed setting.
    pub fn speed(&self) -> Speed {
        self.speed
    }

    /// The simulation (read only).
    pub fn simulation(&self) -> &Simulation<Ecp505> {
        &self.sim
    }

    /// Carry out one command.
    pub fn handle(&mut self, cmd: Command) {
        match cmd {
            Command::Play => self.playing = true,
            Command::Pause => self.playing = false,
            Command::Step => {
                self.playing = false;
                let t = self.sim.time() + self.sim.controller.tau_c();
                self.sim.run_until(t, &mut self.out);
            }
            Command::Reset(preset) => {
                self.preset = *preset;
                self.sim = build(&self.preset);
                self.out.clear();
                self.reset = true;
                self.error = None;
                // A reset run waits at t = 0 for Play.
                self.playing = false;
            }
            Command::Speed(s) => self.speed = s,
            Command::Plant(plant) => {
                self.preset.plant = plant;
                self.sim.plant = self.preset.plant_model();
                self.sim.limits = plant.limits();
            }
            Command::Controller(preset) => {
                let preset = *preset;
                let kind_changed = preset.controller.kind != self.preset.controller.kind;
                self.preset.controller = preset.controller.clone();
                self.preset.model = preset.model;
                if kind_changed {
                    // Switching between NMPC and open loop is a new controller: at t_k
                    // semantics would need both; it takes effect on Reset instead.
                    return;
                }
                if preset.controller.kind == ControllerKind::Nmpc {
                    self.sim.set_pending_controller(
                        Some(preset.controller_model()),
                        preset.nmpc_config(),
                        preset.family(),
                    );
                }
            }
            Command::Disturbances(list) => {
                let scheduled = self.preset.disturbances.len();
                let now = self.sim.time();
                // Keep the kicks given since (appended after the scheduled ones).
                let kicks: Vec<Disturbance> = self
                    .sim
                    .disturbances
                    .list
                    .iter()
                    .skip(scheduled)
                    .copied()
                    .filter(|d| d.at + d.length >= now)
                    .collect();
                self.preset.disturbances = list.clone();
                self.sim.disturbances.list = list;
                self.sim.disturbances.list.extend(kicks);
            }
            Command::Kick { magnitude, length } => self.sim.kick(magnitude, length),
            Command::UserTorque(t) => self.sim.user_torque = t,
            Command::Crash => panic!("simulated crash of the simulation thread"),
        }
    }

    /// Simulate `seconds` more of simulated time (if playing).
    pub fn advance(&mut self, seconds: f64) {
        if !self.playing() {
            return;
        }
        let t = self.sim.time() + seconds;
        self.sim.run_until(t, &mut self.out);
    }

    /// Simulate for about `budget` of wall time (speed "max").
    pub fn advance_for(&mut self, budget: Duration) {
        let start = Instant::now();
        while self.playing() && start.elapsed() < budget {
            let t = self.sim.time() + 0.05;
            self.sim.run_until(t, &mut self.out);
        }
    }

    /// Everything new since the last batch.
    pub fn take_batch(&mut self) -> Batch {
        let state = self.sim.state();
        let t = self.sim.time();
        Batch {
            reset: std::mem::take(&mut self.reset),
            samples: std::mem::take(&mut self.out.trajectory),
            section: std::mem::take(&mut self.out.section),
            time: t,
            status: Some(self.sim.status()),
            playing: self.playing(),
            pending_controller: self.sim.has_pending_controller(),
            state: [state[0], state[1], state[2], state[3]],
            s_ref: self.sim.controller.reference(t).map(|r| r.pos),
            error: self.error.clone(),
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

/// The UI's handle on the simulation.
pub enum SimLink {
    /// A background thread owns the worker.
    Thread {
        /// Commands to the thread.
        tx: Sender<Command>,
        /// Batches from the thread.
        rx: Receiver<Batch>,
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

impl SimLink {
    /// Start the simulation thread on `preset`; it wakes the UI through `ctx`.
    pub fn spawn(preset: Preset, ctx: egui::Context) -> Self {
        let (tx, cmd_rx) = mpsc::channel::<Command>();
        let (batch_tx, rx) = mpsc::channel::<Batch>();
        std::thread::Builder::new()
            .name("pendulab-simulation".into())
            .spawn(move || thread_main(Worker::new(preset), cmd_rx, batch_tx, ctx))
            .expect("the simulation thread starts");
        Self::Thread { tx, rx }
    }

    /// An inline worker with a deterministic clock.
    pub fn inline(preset: Preset) -> Self {
        Self::Inline {
            worker: Box::new(Worker::new(preset)),
            frame_dt: 1.0 / 60.0,
        }
    }

    /// Send a command.
    pub fn send(&mut self, cmd: Command) {
        match self {
            Self::Thread { tx, .. } => {
                let _ = tx.send(cmd);
            }
            Self::Inline { worker, .. } => worker.guarded(|w| w.handle(cmd)),
        }
    }

    /// Collect what the simulation produced (one frame's worth for the inline clock).
    pub fn poll(&mut self) -> Vec<Batch> {
        match self {
            Self::Thread { rx, .. } => rx.try_iter().collect(),
            Self::Inline { worker, frame_dt } => {
                let dt = *frame_dt;
                worker.guarded(|w| match w.speed() {
                    Speed::Times(x) => w.advance(dt * x),
                    Speed::Max => w.advance(dt * 10.0),
                });
                vec![worker.take_batch()]
            }
        }
    }

    /// Simulate `seconds` more at once (inline only; used by headless screenshots).
    pub fn advance_inline(&mut self, seconds: f64) {
        if let Self::Inline { worker, .. } = self {
            worker.guarded(|w| {
                let was = w.playing;
                w.playing = true;
                w.advance(seconds);
                w.playing = was;
            });
        }
    }
}

fn thread_main(mut worker: Worker, rx: Receiver<Command>, tx: Sender<Batch>, ctx: egui::Context) {
    let tick = Duration::from_millis(8);
    let mut last = Instant::now();
    loop {
        // Hold on the command channel while idle: a paused simulation costs nothing.
        let first = if worker.playing() {
            rx.recv_timeout(tick)
        } else {
            rx.recv_timeout(Duration::from_millis(250))
        };
        let mut changed = false;
        match first {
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
        if changed {
            if tx.send(worker.take_batch()).is_err() {
                return;
            }
            ctx.request_repaint();
        }
    }
}
