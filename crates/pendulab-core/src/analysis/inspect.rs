//! Inside one decision (the inspector): the cost landscape `J(p)` over the box with
//! the optimiser's iterates, the family's members around the answer, and the
//! prediction the answer rests on, set beside what the plant then did.
//!
//! Everything is computed from a [`CapturedDecision`] (the state the controller decided
//! from, and its predictions in order) and the controller that took it: a landscape
//! point is one prediction at the final penalty weight, exactly what the optimiser
//! minimised.

use super::{invalid, AnalysisError};
use crate::control::{q_norm, NmpcControl, PathNode, Target};
use crate::family::MAX_PARAMS;
use crate::model::{Eta, State, MAX_ETA};
use crate::preset::{ControllerKind, Preset};
use crate::simulation::{Capture, CapturedDecision, Records, Simulation, TrajectorySample};
use web_time::Instant;

/// Most points along an axis of a landscape.
pub const MAX_GRID: usize = 256;
/// Most predictions of a two-parameter landscape (64 x 64).
pub const MAX_GRID_2D: usize = 64;
/// Least points along an axis.
pub const MIN_GRID: usize = 3;
/// Most members of the family's fan per parameter.
pub const MAX_MEMBERS: usize = 16;
/// Most points of the family's fan (members times the prediction's nodes): what its
/// file and picture hold.
pub const MAX_FAMILY_POINTS: usize = 200_000;
/// Most RK4 steps the landscape may take (its points times the prediction's steps).
pub const MAX_LANDSCAPE_STEPS: usize = 50_000_000;

/// What to compute of a decision.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InspectOptions {
    /// Points per axis of the landscape (`None`: 101 for one parameter, 41 for a map).
    pub grid: Option<usize>,
    /// The two parameters a map of `np >= 3` is a slice over (0-based), through the answer.
    pub slice: [usize; 2],
    /// Members of the fan per parameter, each parameter moved across its box with the
    /// others at the answer.
    pub members: usize,
    /// A map over the whole box; else (the default) over the region around the answer
    /// where the cost varies: where no limit binds, the box's walls only at its edges.
    pub whole_box: bool,
}

/// Points a side of the scans that find a map's region where no limit binds.
const SCAN: usize = 25;
/// Most scans of that search (each a third smaller than the last).
const SCANS: usize = 12;
/// Share of a map's cells free of any binding limit the region aims for.
pub const FREE_SHARE: f64 = 0.4;

impl Default for InspectOptions {
    fn default() -> Self {
        Self {
            grid: None,
            slice: [0, 1],
            members: 5,
            whole_box: false,
        }
    }
}

impl InspectOptions {
    /// Points per axis for `n_params` parameters, checked against the bounds.
    pub fn grid_for(&self, n_params: usize) -> Result<usize, AnalysisError> {
        let two = n_params >= 2;
        let n = self.grid.unwrap_or(if two { 41 } else { 101 });
        let most = if two { MAX_GRID_2D } else { MAX_GRID };
        if !(MIN_GRID..=most).contains(&n) {
            let rule = if two {
                format!("a map of two parameters has {MIN_GRID} to {most} points a side ({most} x {most} predictions at most)")
            } else {
                format!("a curve has {MIN_GRID} to {most} points")
            };
            return Err(invalid("grid", n, &rule));
        }
        Ok(n)
    }

    /// Check the options for a controller of `n_params` parameters whose predictions
    /// take `steps` RK4 steps: the grid, the slice, the fan, and the work and size they
    /// make together.
    fn check(&self, n_params: usize, steps: usize) -> Result<(), AnalysisError> {
        let grid = self.grid_for(n_params)?;
        if n_params >= 3 {
            let [a, b] = self.slice;
            if a == b || a >= n_params || b >= n_params {
                return Err(invalid(
                    "slice",
                    format!("{},{}", a + 1, b + 1),
                    &format!("two different parameters between 1 and {n_params}"),
                ));
            }
        }
        if !(1..=MAX_MEMBERS).contains(&self.members) {
            return Err(invalid(
                "members",
                self.members,
                &format!("1 to {MAX_MEMBERS} members per parameter"),
            ));
        }
        let mut points = if n_params >= 2 { grid * grid } else { grid };
        let searched = n_params >= 2 && !self.whole_box;
        if searched {
            // The search for the region where the cost varies scans the map too.
            points += SCANS * SCAN * SCAN;
        }
        if points.saturating_mul(steps.max(1)) > MAX_LANDSCAPE_STEPS {
            return Err(invalid(
                "grid",
                grid,
                &format!(
                    "{points} predictions{} of {steps} RK4 steps is more than an inspection takes ({MAX_LANDSCAPE_STEPS} steps): a smaller --grid{}, or fewer controller.prediction_steps",
                    if searched { " (search included)" } else { "" },
                    if searched { ", --whole-box" } else { "" }
                ),
            ));
        }
        let members = 1 + n_params * self.members;
        if members.saturating_mul(steps.max(1) + 1) > MAX_FAMILY_POINTS {
            return Err(invalid(
                "members",
                self.members,
                &format!(
                    "{members} members of {} nodes is more than the family holds ({MAX_FAMILY_POINTS} points): fewer --members, or fewer controller.prediction_steps",
                    steps.max(1) + 1
                ),
            ));
        }
        Ok(())
    }
}

/// The cost over the box (a curve for one parameter, a map or a slice of one for more).
#[derive(Clone, Debug, PartialEq)]
pub struct Landscape {
    /// The parameters along the axes (0-based; one or two).
    pub axes: Vec<usize>,
    /// The grid's values along each axis (one list per axis, the same length): the box
    /// `-p_bound` to `p_bound`, or for a map the region around the answer where the cost
    /// varies.
    pub values: Vec<Vec<f64>>,
    /// Does the grid span the whole box?
    pub whole_box: bool,
    /// `J(p)` (tracking plus penalty) at every point: `i + n j` for value `i` of the
    /// first axis and `j` of the second.
    pub cost: Vec<f64>,
    /// The limits' penalty at every point (0 where no limit binds).
    pub penalty: Vec<f64>,
    /// The point the grid goes through: the other parameters stay at the answer.
    pub through: [f64; MAX_PARAMS],
    /// Wall time of the grid (s).
    pub seconds: f64,
}

impl Landscape {
    /// Points along an axis.
    pub fn n(&self) -> usize {
        self.values[0].len()
    }

    /// The parameters at grid point `index`.
    pub fn point(&self, index: usize) -> [f64; MAX_PARAMS] {
        let n = self.n();
        let mut p = self.through;
        p[self.axes[0]] = self.values[0][index % n];
        if let Some(&b) = self.axes.get(1) {
            p[b] = self.values[1][index / n];
        }
        p
    }

    /// The share of grid points where no limit binds.
    pub fn free_share(&self) -> f64 {
        let free = self.penalty.iter().filter(|p| **p == 0.0).count();
        free as f64 / self.penalty.len().max(1) as f64
    }

    /// The grid point of least cost (the first of equals), if any cost is finite.
    pub fn min(&self) -> Option<(usize, f64)> {
        self.cost
            .iter()
            .copied()
            .enumerate()
            .filter(|(_, c)| c.is_finite())
            .fold(None, |best: Option<(usize, f64)>, (i, c)| match best {
                Some((_, b)) if b <= c => best,
                _ => Some((i, c)),
            })
    }
}

/// A member of the family's fan: a reference over the interval.
#[derive(Clone, Debug, PartialEq)]
pub struct Member {
    /// Its parameters.
    pub p: [f64; MAX_PARAMS],
    /// The parameter moved from the answer (`None` for the answer itself).
    pub moved: Option<usize>,
    /// `q_a_ref` at the path's times.
    pub q_a_ref: Vec<f64>,
}

/// One decision, seen from inside.
#[derive(Clone, Debug, PartialEq)]
pub struct Inspection {
    /// The decision and the optimiser's predictions.
    pub decision: CapturedDecision,
    /// Parameters in use `np`.
    pub n_params: usize,
    /// Entries of eta.
    pub n_eta: usize,
    /// Half-width of the box.
    pub p_bound: f64,
    /// `tau_c` (s).
    pub tau_c: f64,
    /// The target aimed at.
    pub target: Target,
    /// The weight `Q` (diagonal).
    pub q: [f64; MAX_ETA],
    /// The input limit the prediction is held to.
    pub input_limit: f64,
    /// The stroke limit, if any.
    pub stroke_limit: Option<f64>,
    /// A fresh prediction's cost at the answer (final penalty weight).
    pub answer_cost: f64,
    /// Its penalty part.
    pub answer_penalty: f64,
    /// The optimiser predicted at the answer itself at the final weight (else its last
    /// step was a Gauss-Newton step taken unpredicted, and the decision's cost is that
    /// step's estimate).
    pub answer_predicted: bool,
    /// The answer's prediction over the interval.
    pub path: Vec<PathNode>,
    /// The same plan predicted from the true state, when the controller decided from
    /// another one (an estimate): what the estimate's error cost this decision.
    pub true_path: Option<Vec<PathNode>>,
    /// The cost over the box.
    pub landscape: Landscape,
    /// The answer (first) and the fan around it.
    pub family: Vec<Member>,
}

impl Inspection {
    /// The answer `p_k` (entries past `n_params` are zero).
    pub fn answer(&self) -> [f64; MAX_PARAMS] {
        self.decision.report.p
    }

    /// The predicted `eta(t_{k+1})`.
    pub fn predicted_end(&self) -> Eta {
        Eta::from(self.decision.report.predicted_eta)
    }

    /// `||F(eta_k, p_k) - eta(t_{k+1})||_Q`: how far the prediction was from what the
    /// plant did, given the state reached at `t_{k+1}`.
    pub fn prediction_error(&self, end: &State) -> f64 {
        let mut e = self.predicted_end();
        for i in 0..self.n_eta {
            e[i] -= end[2 + i];
        }
        q_norm(&self.q, &e, self.n_eta)
    }
}

/// The prediction for `p` from the decision's state: what would have happened with that
/// member (a click on the landscape).
pub fn member_path(
    nmpc: &dyn NmpcControl,
    decision: &CapturedDecision,
    p: &[f64; MAX_PARAMS],
) -> Vec<PathNode> {
    let target = nmpc.config().targets[decision.report.target % nmpc.config().targets.len()];
    nmpc.prediction_path(&decision.measured, &target, &p[..nmpc.config().n_params])
        .1
}

/// Look inside `decision`, taken by `nmpc` (whose settings must be the decision's).
pub fn inspect(
    nmpc: &dyn NmpcControl,
    decision: CapturedDecision,
    options: &InspectOptions,
) -> Result<Inspection, AnalysisError> {
    let cfg = nmpc.config();
    let np = cfg.n_params;
    options.check(np, cfg.prediction_steps)?;
    let n = options.grid_for(np)?;
    let target = cfg.targets[decision.report.target % cfg.targets.len()];
    let x = decision.measured;
    let answer = decision.report.p;
    let (at_answer, path) = nmpc.prediction_path(&x, &target, &answer[..np]);
    // The true state as the NMPC views it: whole turns a swing-up's view took off stay
    // off; what remains is the estimate's error.
    let mut truth = decision.state;
    for i in (0..truth.len()).step_by(2) {
        let turn = std::f64::consts::TAU;
        truth[i] += turn * ((x[i] - truth[i]) / turn).round();
    }
    let true_path = (truth != x).then(|| nmpc.prediction_path(&truth, &target, &answer[..np]).1);

    let start = Instant::now();
    let bound = cfg.p_bound;
    let axes = match np {
        1 => vec![0],
        2 => vec![0, 1],
        _ => options.slice.to_vec(),
    };
    let spaced = |(lo, hi): (f64, f64), n: usize| -> Vec<f64> {
        (0..n)
            .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
            .collect()
    };
    let whole = [(-bound, bound), (-bound, bound)];
    let ranges = if axes.len() == 2 && !options.whole_box {
        let free_at = |r: [(f64, f64); 2]| {
            let (xs, ys) = (spaced(r[0], SCAN), spaced(r[1], SCAN));
            let mut free = 0;
            for py in &ys {
                for px in &xs {
                    let mut p = answer;
                    p[axes[0]] = *px;
                    p[axes[1]] = *py;
                    free += usize::from(nmpc.predict(&x, &target, &p[..np]).penalty == 0.0);
                }
            }
            free as f64 / (SCAN * SCAN) as f64
        };
        free_region(&answer, &axes, bound, free_at)
    } else {
        whole
    };
    let values: Vec<Vec<f64>> = axes.iter().zip(ranges).map(|(_, r)| spaced(r, n)).collect();
    let points = n.pow(axes.len() as u32);
    let mut landscape = Landscape {
        whole_box: ranges == whole,
        axes,
        values,
        cost: Vec::with_capacity(points),
        penalty: Vec::with_capacity(points),
        through: answer,
        seconds: 0.0,
    };
    for i in 0..points {
        let p = landscape.point(i);
        let pred = nmpc.predict(&x, &target, &p[..np]);
        landscape.cost.push(pred.cost);
        landscape.penalty.push(pred.penalty);
    }
    landscape.seconds = start.elapsed().as_secs_f64();

    let taus: Vec<f64> = path.iter().map(|node| node.tau).collect();
    let member = |p: [f64; MAX_PARAMS], moved| Member {
        p,
        moved,
        q_a_ref: taus
            .iter()
            .map(|&tau| nmpc.member_reference(&x, &target, &p[..np], tau).pos)
            .collect(),
    };
    let mut family = vec![member(answer, None)];
    let m = options.members;
    for k in 0..np {
        for j in 0..m {
            let mut p = answer;
            p[k] = if m == 1 {
                0.0
            } else {
                -bound + 2.0 * bound * j as f64 / (m - 1) as f64
            };
            family.push(member(p, Some(k)));
        }
    }

    Ok(Inspection {
        n_params: np,
        n_eta: target.n_eta,
        p_bound: bound,
        tau_c: cfg.tau_c,
        target,
        q: cfg.q,
        input_limit: cfg.input_limit,
        stroke_limit: cfg.stroke_limit,
        answer_cost: at_answer.cost,
        answer_penalty: at_answer.penalty,
        answer_predicted: decision
            .iterates
            .iter()
            // A stage's weight changes nothing where no limit binds.
            .any(|it| it.p == answer && (it.weight == 1.0 || it.penalty == 0.0)),
        path,
        true_path,
        landscape,
        family,
        decision,
    })
}

/// The region of a map around `answer` where the cost varies: the whole box when at
/// least [`FREE_SHARE`] of it is free of any binding limit (`free_at` measures a
/// region's share), else a square around the answer, a third smaller at each scan and
/// kept inside the box, until that share is reached (at most [`SCANS`] scans; the best
/// one seen otherwise).
fn free_region(
    answer: &[f64; MAX_PARAMS],
    axes: &[usize],
    bound: f64,
    mut free_at: impl FnMut([(f64, f64); 2]) -> f64,
) -> [(f64, f64); 2] {
    let whole = [(-bound, bound), (-bound, bound)];
    let mut best = (free_at(whole), whole);
    if best.0 >= FREE_SHARE || best.0 == 0.0 {
        // Nothing free anywhere: the walls are all there is to see.
        return whole;
    }
    let mut half = bound;
    for _ in 1..SCANS {
        half /= 1.5;
        let around = |c: f64| {
            let lo = (c - half).clamp(-bound, bound - 2.0 * half);
            (lo, lo + 2.0 * half)
        };
        let r = [around(answer[axes[0]]), around(answer[axes[1]])];
        let share = free_at(r);
        if share > best.0 {
            best = (share, r);
        }
        if share >= FREE_SHARE {
            return r;
        }
    }
    best.1
}

/// What the plant did over the inspected interval.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct WhatHappened {
    /// Every plant step from `t_k` to `t_{k+1}` (the state as the NMPC sees it).
    pub samples: Vec<TrajectorySample>,
    /// The state at `t_{k+1}` (`None` if the run ended first).
    pub end: Option<State>,
}

/// Run `preset` to its decision `k` and look inside it; then run on over the interval
/// to see what the plant did.
pub fn inspect_run(
    preset: &Preset,
    k: u64,
    options: &InspectOptions,
) -> Result<(Inspection, WhatHappened), AnalysisError> {
    inspect_run_with(preset, k, options, &mut |_| {})
}

/// [`inspect_run`], telling `progress` how far the run to decision `k` has come (0 to 1).
pub fn inspect_run_with(
    preset: &Preset,
    k: u64,
    options: &InspectOptions,
    progress: &mut dyn FnMut(f64),
) -> Result<(Inspection, WhatHappened), AnalysisError> {
    let mut sim = preset.build();
    if sim.controller.nmpc().is_none() {
        let c = &preset.controller;
        return Err(if c.kind == ControllerKind::SwingUp {
            invalid(
                "controller.catch",
                c.catch.name(),
                "a swing-up takes NMPC decisions only when it catches with the NMPC (catch = \"nmpc\")",
            )
        } else {
            invalid(
                "controller.kind",
                c.kind.name(),
                "only the NMPC (or a swing-up that catches with it) takes decisions to inspect",
            )
        });
    }
    let (np, steps) = sim.controller.nmpc().map_or((1, 1), |n| {
        (n.config().n_params, n.config().prediction_steps)
    });
    options.check(np, steps)?;
    sim.set_capture(Capture::Decision(k));
    let mut records = Records::default();
    let mut n = 0u64;
    while !sim.status().is_finished() && sim.decisions() <= k {
        // Only the last step's sample is kept: the one at t_k.
        records.trajectory.clear();
        sim.step(&mut records);
        n += 1;
        if n % 4096 == 0 {
            progress((sim.decisions() as f64 / (k + 1) as f64).min(1.0));
        }
    }
    let Some(decision) = sim.take_captured() else {
        let count = sim.decisions();
        let rule = if k < count {
            format!("decision {k} was not the NMPC's (a swing-up was swinging then)")
        } else {
            match count {
                0 => "the run takes no decision".to_string(),
                1 => "the run has 1 decision (0)".to_string(),
                _ => format!("the run has {count} decisions (0 to {})", count - 1),
            }
        };
        return Err(invalid("decision", k, &rule));
    };
    let nmpc = sim
        .controller
        .nmpc()
        .expect("the controller that took the decision");
    let inspection = inspect(nmpc, decision, options)?;

    records.section.clear();
    let mut outcome = WhatHappened::default();
    let view = |sim: &Simulation, s: &TrajectorySample| TrajectorySample {
        state: sim.controller.nmpc_view(&s.state),
        ..*s
    };
    for s in records.trajectory.drain(..) {
        outcome.samples.push(view(&sim, &s));
    }
    while !sim.status().is_finished() && sim.decisions() <= k + 1 {
        sim.step(&mut records);
        if let Some(point) = records.section.drain(..).next() {
            outcome.end = Some(sim.controller.nmpc_view(&point.state));
            // The sample at t_{k+1} belongs to the next interval, but shows its start.
            for s in records.trajectory.drain(..) {
                outcome.samples.push(view(&sim, &s));
            }
            break;
        }
        for s in records.trajectory.drain(..) {
            outcome.samples.push(view(&sim, &s));
        }
    }
    // A run that completes at `t_{k+1}` takes no decision there, but its state is known.
    let t_end = inspection.decision.t + inspection.tau_c;
    if outcome.end.is_none() && (sim.time() - t_end).abs() < 0.5 * sim.dt() {
        let x = sim.controller.nmpc_view(&sim.state());
        let last = outcome.samples.last().copied();
        outcome.samples.push(TrajectorySample {
            t: sim.time(),
            state: x,
            ..last.unwrap_or(TrajectorySample {
                t: 0.0,
                state: x,
                input: 0.0,
                reference: x[0],
                push: 0.0,
            })
        });
        outcome.end = Some(x);
    }
    Ok((inspection, outcome))
}
