//! The run part: the link to the simulation worker, the ordering of the user's clicks
//! against the worker's batches, and what the views read of each run ([`RunView`]: its
//! settings as the worker publishes them, its bounded history, state, status, reference
//! and trail). The main run and the comparison are the same type, taken in and
//! described by the same code.

use super::history::{self, Channel, History};
use super::params::Change;
use super::worker::{Batch, Command, InspectorResult, MemberResult, RunBatch, SimLink, Speed};
use pendulab_core::model::State;
use pendulab_core::preset::{variant_label, Preset};
use pendulab_core::simulation::RunStatus;
use std::collections::VecDeque;
use std::sync::Arc;

/// One run as the views show it.
pub struct RunView {
    preset: Arc<Preset>,
    /// Its bounded history.
    pub history: History,
    /// Its current state.
    pub state: State,
    /// Its status.
    pub status: RunStatus,
    /// Its tracked reference, if any.
    pub reference: Option<f64>,
    /// The state its controller used now (with sensing set).
    pub estimate: Option<State>,
    /// The machine's tip lately (a few hundred points), oldest first.
    pub trail: VecDeque<[f64; 2]>,
    /// Has it run on its settings from its start (no change since its last reset)?
    pub fresh: bool,
}

impl RunView {
    /// A run of `preset` that has not begun, with a history of `capacity` samples.
    fn new(preset: Arc<Preset>, capacity: usize) -> Self {
        Self {
            state: preset.initial,
            history: History::with_capacity(
                preset.machine.dof(),
                capacity,
                history::SECTION_CAPACITY,
            ),
            status: RunStatus::Running,
            reference: None,
            estimate: None,
            trail: VecDeque::new(),
            fresh: true,
            preset,
        }
    }

    /// Its settings, as the worker runs them.
    pub fn preset(&self) -> &Preset {
        &self.preset
    }

    /// Its settings, shared.
    pub fn preset_shared(&self) -> &Arc<Preset> {
        &self.preset
    }

    /// Take in its part of a batch.
    fn take(&mut self, b: &RunBatch, capacity: usize) {
        if let Some(p) = &b.settings {
            if p.machine.id != self.preset.machine.id {
                *self = Self::new(p.clone(), capacity);
            }
            self.preset = p.clone();
        }
        if b.reset {
            self.history.clear();
            self.trail.clear();
            self.fresh = true;
        } else if b.settings.is_some() {
            // Changed while it ran: what it shows is not a run of the settings in force.
            self.fresh = false;
        }
        self.history.extend(&b.samples, &b.seen);
        self.history.extend_section(&b.section);
        self.history.extend_switches(&b.switches);
        // The trail follows the machine's tip (a few hundred points of the latest).
        let n = b.samples.len();
        for s in b.samples.iter().skip(n.saturating_sub(4000)).step_by(10) {
            if s.state.iter().all(|v| v.is_finite()) {
                self.trail
                    .push_back(super::scene::tip(&self.preset, &s.state));
            }
        }
        while self.trail.len() > 200 {
            self.trail.pop_front();
        }
        if let Some(st) = b.status {
            self.status = st;
        }
        if b.state.iter().all(|v| v.is_finite()) {
            self.state = b.state;
        }
        self.reference = b.reference.filter(|v| v.is_finite());
        self.estimate = b.estimate.filter(|x| x.iter().all(|v| v.is_finite()));
    }

    /// Has it converged (the core's rule on its section and state)?
    pub fn converged(&self) -> bool {
        self.preset
            .converged_now(&self.history.section, &self.state)
    }

    /// Its status in a word or a few: `running`, `paused`, `converged`, `fell at t = ...`
    /// (`playing`: are the runs going on?).
    pub fn status_text(&self, playing: bool) -> String {
        match self.status {
            RunStatus::Fell { t } => format!("fell at t = {t:.3} s"),
            RunStatus::Limit { t, name } => format!("{} at t = {t:.3} s", name.replace('_', " ")),
            RunStatus::Diverged { t, .. } => format!("diverged at t = {t:.3} s"),
            _ if self.converged() => "converged".into(),
            _ if playing => "running".into(),
            _ => "paused".into(),
        }
    }
}

/// The comparison as the views show it.
pub struct Comparison {
    /// The overrides that make it.
    pub with: Vec<String>,
    /// Its short name (`lqr`, `tau_c=0.8`).
    pub label: String,
    /// The run.
    pub view: RunView,
}

/// What a batch brought besides the runs (for the inspector and the message line).
#[derive(Default)]
pub struct Taken {
    /// A new inspection.
    pub inspection: Option<Box<InspectorResult>>,
    /// A member's prediction.
    pub member: Option<MemberResult>,
    /// The worker ended the comparison, and why.
    pub compare_ended: Option<String>,
}

/// The run part: the worker's link and both runs.
pub struct Run {
    link: SimLink,
    /// The main run.
    pub main: RunView,
    /// The comparison, while one runs.
    pub compare: Option<Comparison>,
    /// Where the settings came from (preset name or file).
    pub label: String,
    /// Simulated time (s).
    pub time: f64,
    /// Running or held.
    pub playing: bool,
    /// The speed.
    pub speed: Speed,
    /// A controller change waits for the next `t_k`.
    pub pending_controller: bool,
    /// The simulation thread's error, if it panicked.
    pub sim_error: Option<String>,
    /// What the settings in force change from the shipped preset they came from
    /// (`key = value`), and the settings and label it was worked out for.
    modified: (Vec<String>, Option<(Arc<Preset>, String)>),
    /// Samples a history holds before it thins.
    capacity: usize,
    /// Commands sent to the simulation.
    sent: u64,
    /// `sent` at the last Play, Pause, Step or Reset: until the worker has handled that
    /// many, the UI's own play state stands (a batch made before the click must not
    /// undo it).
    toggled_at: u64,
    /// Batches the worker made before this many commands belong to a run the user has
    /// branched away from: they are dropped.
    discard_before: u64,
}

impl Run {
    /// The run part over `link`, whose worker runs `preset` (labelled `label`).
    pub fn new(link: SimLink, preset: Preset, label: String, capacity: usize) -> Self {
        Self {
            link,
            main: RunView::new(Arc::new(preset), capacity),
            compare: None,
            label,
            time: 0.0,
            playing: false,
            speed: Speed::Times(1.0),
            pending_controller: false,
            sim_error: None,
            modified: (Vec::new(), None),
            capacity,
            sent: 0,
            toggled_at: 0,
            discard_before: 0,
        }
    }

    /// The settings in force.
    pub fn preset(&self) -> &Preset {
        self.main.preset()
    }

    /// What the settings in force change from the shipped preset they came from, as
    /// `key = value` lines (empty: none, or they came from no shipped preset).
    pub fn modified(&self) -> &[String] {
        &self.modified.0
    }

    /// Work out [`Run::modified`] again if the settings or the label changed.
    fn refresh_modified(&mut self) {
        let now = &self.main.preset;
        let same = self
            .modified
            .1
            .as_ref()
            .is_some_and(|(p, l)| Arc::ptr_eq(p, now) && *l == self.label);
        if !same {
            self.modified = (
                now.modified(&self.label),
                Some((now.clone(), self.label.clone())),
            );
        }
    }

    /// The link (to run the inline worker in tests and headless renders).
    pub fn link(&self) -> &SimLink {
        &self.link
    }

    /// The link, to drive it.
    pub fn link_mut(&mut self) -> &mut SimLink {
        &mut self.link
    }

    /// Send a command, counting it.
    pub fn send(&mut self, cmd: Command) {
        if matches!(
            cmd,
            Command::Play | Command::Pause | Command::Step | Command::Reset(_)
        ) {
            self.toggled_at = self.sent + 1;
        }
        self.sent += 1;
        self.link.send(cmd);
    }

    /// Take in a batch; what it brought for others is returned.
    pub fn take(&mut self, mut b: Batch) -> Taken {
        if b.handled < self.discard_before {
            self.link.recycle(std::mem::take(&mut b.run.samples));
            return Taken::default();
        }
        let mut taken = Taken {
            inspection: b.inspection.take(),
            member: b.member.take(),
            compare_ended: None,
        };
        self.main.take(&b.run, self.capacity);
        if let Some(v) = b.variant.take() {
            match self.compare.as_mut() {
                Some(c) => {
                    c.with = v.with;
                    c.label = v.label;
                }
                None => {
                    self.compare = Some(Comparison {
                        with: v.with,
                        label: v.label,
                        view: RunView::new(v.preset.clone(), self.capacity),
                    })
                }
            }
        }
        if let Some(why) = b.compare_removed.take() {
            self.compare = None;
            taken.compare_ended = why;
        }
        if let (Some(c), Some(rb)) = (self.compare.as_mut(), b.compare.as_ref()) {
            c.view.take(rb, self.capacity);
        }
        self.time = b.time;
        if b.handled >= self.toggled_at {
            self.playing = b.playing;
        }
        self.pending_controller = b.pending_controller;
        self.sim_error = b.error.take();
        self.link.recycle(std::mem::take(&mut b.run.samples));
        self.refresh_modified();
        taken
    }

    /// What the simulation has produced since the last call, if anything.
    pub fn poll(&mut self) -> Option<Taken> {
        self.link.poll().map(|b| self.take(b))
    }

    /// Take in what an inline or sliced worker made at once (a thread's comes with its
    /// next batch).
    pub fn absorb_now(&mut self) -> Option<Taken> {
        if matches!(self.link, SimLink::Inline { .. } | SimLink::Sliced { .. }) {
            self.poll()
        } else {
            None
        }
    }

    /// The status badge's text.
    pub fn status_text(&self) -> String {
        if self.sim_error.is_some() {
            return "error".into();
        }
        self.main.status_text(self.playing)
    }

    /// Play or pause.
    pub fn toggle_play(&mut self) {
        self.send(if self.playing {
            Command::Pause
        } else {
            Command::Play
        });
        self.playing = !self.playing;
    }

    /// Start playing (`until`: to that time, then hold).
    pub fn play(&mut self, until: Option<f64>) {
        self.send(match until {
            Some(t) => Command::RunUntil(t),
            None => Command::Play,
        });
        self.playing = true;
    }

    /// Pause, if playing.
    pub fn pause(&mut self) {
        if self.playing {
            self.send(Command::Pause);
            self.playing = false;
        }
    }

    /// Change the speed.
    pub fn set_speed(&mut self, s: Speed) {
        self.speed = s;
        self.send(Command::Speed(s));
    }

    /// Start again: with the settings in force (`None`) or new ones, labelled `label`.
    /// The history starts afresh; a comparison follows with its own overrides.
    pub fn reset(&mut self, to: Option<(Preset, String)>) -> Option<Taken> {
        self.main.history.clear();
        self.main.trail.clear();
        let preset = to.map(|(p, label)| {
            self.label = label;
            Box::new(p)
        });
        self.send(Command::Reset(preset));
        self.absorb_now()
    }

    /// Run a second controller beside the first (the settings in force with `with`);
    /// both restart. A variant that cannot be is refused with the reason.
    pub fn compare_with(&mut self, with: &[String]) -> Result<String, String> {
        if with.is_empty() {
            return Err("give at least one KEY=VALUE, e.g. controller.kind=lqr".into());
        }
        self.preset().variant(with).map_err(|e| e.to_string())?;
        self.main.history.clear();
        self.main.trail.clear();
        self.time = self.preset().start_time;
        self.main.state = self.preset().initial;
        self.send(Command::Compare(Some(with.to_vec())));
        self.absorb_now();
        Ok(variant_label(with))
    }

    /// Stop the comparison (the first run goes on).
    pub fn stop_comparing(&mut self) {
        if self.compare.take().is_some() {
            self.send(Command::Compare(None));
            self.absorb_now();
        }
    }

    /// Branch: a fresh run from `state` at `t` with the settings in force; both runs'
    /// history after `t` is dropped.
    pub fn continue_from(&mut self, state: State, t: f64) {
        self.main.history.truncate_from(t);
        if let Some(c) = self.compare.as_mut() {
            c.view.history.truncate_from(t);
        }
        self.main.trail.clear();
        self.time = t;
        self.main.state = state;
        self.discard_before = self.sent + 1;
        self.send(Command::Continue { state, t });
        self.absorb_now();
    }

    /// Carry out the Parameters panel's changes.
    pub fn apply(&mut self, changes: Vec<Change>) {
        for c in changes {
            self.send(match c {
                Change::Plant(values) => Command::Plant(values),
                Change::Controller(p) => Command::Controller(p),
                Change::Disturbances(list) => Command::Disturbances(list),
                Change::Sensing(p) => Command::Sensing(p),
                Change::Initial(p) => Command::Initial {
                    state: p.initial,
                    t: p.start_time,
                },
            });
        }
        self.absorb_now();
    }

    /// The history as the text of `trajectory.csv` and `section.csv`.
    pub fn csv_files(&self) -> (Vec<u8>, Vec<u8>) {
        use pendulab_lab::records::{section_header, section_row, trajectory_header, Row};
        let p = self.preset();
        let m = p.machine;
        let h = &self.main.history;
        let mut traj = Row::default();
        // With sensing, the measured, estimated and command columns of `pendulab run`'s.
        let layout = pendulab_lab::records::TrajectoryLayout::of(p);
        let seen = h.has_seen() && layout.estimate;
        let mut text = if seen {
            layout.header().into_bytes()
        } else {
            trajectory_header(m).into_bytes()
        };
        text.push(b'\n');
        for (i, (t, values)) in h.samples().enumerate() {
            traj.clear();
            traj.float(t);
            for v in values {
                traj.sep();
                traj.float(v);
            }
            if seen {
                let measured = layout.measured.iter().map(|&j| Channel::Measured(j));
                let estimate = (0..layout.n_state).map(Channel::Estimate);
                let command = layout.command.then_some(Channel::Command);
                for c in measured.chain(estimate).chain(command) {
                    traj.sep();
                    traj.float(h.value(c, i));
                }
            }
            traj.end();
            text.extend_from_slice(traj.bytes());
        }
        let np = p.output_params();
        let mut section = section_header(m, np).into_bytes();
        section.push(b'\n');
        let mut row = Row::default();
        for point in &h.section {
            row.clear();
            section_row(&mut row, point, 2 * m.dof(), np, false);
            section.extend_from_slice(row.bytes());
        }
        (text, section)
    }
}
