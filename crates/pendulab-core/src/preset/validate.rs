//! Every rule of a preset, each with a physically meaningful range: a value outside it
//! is refused with a message naming the field, the value and the range, so nothing a
//! user can type reaches the simulation as an overflow.

use super::settings::{described, Domain};
use super::{ControllerKind, Preset, PresetError};
use crate::disturbance::DisturbanceKind;
use crate::family::FAMILY_NAMES;
use crate::fmt::{number, short};
use crate::machine::{CoordKind, Param};
use crate::model::{Model, State};
use crate::simulation::BoundKind;

/// Most targets in a sequence.
pub const MAX_TARGETS: usize = 64;
/// Most disturbances in a preset.
pub const MAX_DISTURBANCES: usize = 10_000;
/// Largest `|q_a|` of an actuated coordinate without a stroke (rad for a turning arm).
pub const MAX_FREE_POSITION: f64 = 1e6;

fn invalid(field: &str, value: impl std::fmt::Display, rule: impl Into<String>) -> PresetError {
    // Limits and values are printed with their shortest digits, however extreme.
    PresetError::Invalid {
        field: field.into(),
        value: crate::fmt::compact(&value.to_string()),
        rule: crate::fmt::compact(&rule.into()),
    }
}

/// `lo <= v <= hi` (finite).
fn within(field: &str, v: f64, lo: f64, hi: f64, unit: &str) -> Result<(), PresetError> {
    if v.is_finite() && v >= lo && v <= hi {
        return Ok(());
    }
    let finite = if v.is_finite() {
        ""
    } else {
        "a finite number "
    };
    Err(invalid(
        field,
        number(v),
        format!("must be {finite}in [{}, {}] {unit}", short(lo), short(hi))
            .trim_end()
            .to_string(),
    ))
}

/// `lo < v <= hi` (finite).
fn above(field: &str, v: f64, lo: f64, hi: f64, unit: &str) -> Result<(), PresetError> {
    if v.is_finite() && v > lo && v <= hi {
        return Ok(());
    }
    let finite = if v.is_finite() {
        ""
    } else {
        "a finite number "
    };
    Err(invalid(
        field,
        number(v),
        format!("must be {finite}in ({}, {}] {unit}", short(lo), short(hi))
            .trim_end()
            .to_string(),
    ))
}

fn rule(field: &str, v: f64, ok: bool, why: impl Into<String>) -> Result<(), PresetError> {
    if ok && v.is_finite() {
        Ok(())
    } else if !v.is_finite() {
        Err(invalid(field, number(v), "must be a finite number"))
    } else {
        Err(invalid(field, number(v), why))
    }
}

fn count(field: &str, n: usize, lo: usize, hi: usize) -> Result<(), PresetError> {
    if (lo..=hi).contains(&n) {
        Ok(())
    } else {
        Err(invalid(field, n, format!("must be between {lo} and {hi}")))
    }
}

/// `v` inside the range the settings description gives `key` (its unit on machine `m`).
fn range(m: &crate::machine::MachineSpec, key: &str, v: f64) -> Result<(), PresetError> {
    let s = described(key);
    let unit = s.unit.on(m);
    match s.domain {
        Domain::Number { lo, lo_open, hi }
        | Domain::Numbers {
            lo, lo_open, hi, ..
        } => {
            if lo_open {
                above(key, v, lo, hi, &unit)
            } else {
                within(key, v, lo, hi, &unit)
            }
        }
        Domain::Whole { lo, hi } => count(key, v as usize, lo as usize, hi as usize),
        _ => Ok(()),
    }
}

/// Entry `i` of the list setting `key` inside its described range (named `key[i]`).
fn entry(m: &crate::machine::MachineSpec, key: &str, i: usize, v: f64) -> Result<(), PresetError> {
    let s = described(key);
    let field = format!("{key}[{i}]");
    match s.domain {
        Domain::Numbers {
            lo, lo_open, hi, ..
        } if lo_open => above(&field, v, lo, hi, &s.unit.on(m)),
        Domain::Numbers { lo, hi, .. } => within(&field, v, lo, hi, &s.unit.on(m)),
        _ => Ok(()),
    }
}

/// The described range of list setting `key`, as its rule says it: `[1e-9, 1e9]`.
fn entry_range(key: &str) -> String {
    described(key).domain.text()
}

fn param(field: &str, p: &Param, v: f64) -> Result<(), PresetError> {
    if p.accepts(v) {
        return Ok(());
    }
    if !v.is_finite() {
        return Err(invalid(field, number(v), "must be a finite number"));
    }
    let what = match p.unit {
        "kg" => "a mass ",
        "kg m^2" => "an inertia ",
        "m/s^2" => "gravity ",
        _ if p.name.starts_with("friction") || p.name == "b1" || p.name == "b2" => {
            "a friction coefficient "
        }
        _ if p.name.ends_with("_limit") => "the limit ",
        "m" => "a length ",
        _ => "",
    };
    Err(invalid(
        field,
        number(v),
        format!("{what}must be in {}", p.range_text()),
    ))
}

/// The mass matrix must be positive definite wherever the machine can be: checked on a
/// spread of configurations, so parameters that make no physical machine are refused
/// before they make a singular model.
fn physical(field: &str, model: &dyn Model, stroke: f64) -> Result<(), PresetError> {
    let n = model.dof();
    let angles = [0.0, 0.5, -0.5, 1.0, 1.6, 2.5, 3.1];
    for (i, a) in angles.iter().enumerate() {
        let mut x = State::zeros();
        x[0] = [0.0, stroke, -stroke][i % 3];
        for j in 1..n {
            x[2 * j] = a * if j == 1 { 1.0 } else { -0.7 };
        }
        let m = model.mass_matrix(&x);
        if m.cholesky().is_none() || !m.iter().all(|v| v.is_finite()) {
            return Err(invalid(
                field,
                format!("{:?}", &x.as_slice()[..2 * n]),
                "the mass matrix is not positive definite in this state: the parameters make no physical machine",
            ));
        }
    }
    Ok(())
}

impl Preset {
    /// Check every rule; the first broken one is returned.
    pub fn validate(&self) -> Result<(), PresetError> {
        let m = self.machine;
        let fields = m.plant_fields();
        for (p, v) in fields.iter().zip(&self.plant) {
            param(&format!("plant.{}", p.name), p, *v)?;
        }
        (m.check)(self.plant_params()).map_err(|e| invalid("plant", m.id, e))?;
        let limits = self.limits();
        let stroke = limits
            .actuated
            .filter(|b| b.kind == BoundKind::Stroke)
            .map(|b| b.value);
        let speed = limits
            .actuated
            .filter(|b| b.kind == BoundKind::Speed)
            .map(|b| b.value);
        // The actuated limit's field, named in the rules that depend on it.
        let limit_name = limits.actuated.map_or("", |b| b.name);
        physical("plant", self.plant_model().as_ref(), stroke.unwrap_or(0.0))?;
        for (p, v) in m.params.iter().zip(&self.model) {
            if let Some(v) = v {
                param(&format!("model.{}", p.name), p, *v)?;
            }
        }
        if self.model.iter().any(Option::is_some) {
            (m.check)(&self.model_params()).map_err(|e| invalid("model", m.id, e))?;
            physical(
                "model",
                self.controller_model().as_ref(),
                stroke.unwrap_or(0.0),
            )?;
        }

        let s = &self.simulation;
        range(m, "simulation.dt", s.dt)?;
        rule(
            "simulation.dt",
            s.dt,
            s.dt >= 1e-6,
            "the plant step must be at least 1e-6 s",
        )?;
        rule(
            "simulation.duration",
            s.duration,
            s.duration > 0.0,
            "the duration must be positive",
        )?;
        rule(
            "simulation.duration",
            s.duration,
            s.duration / s.dt <= 1e9,
            format!(
                "at most 1e9 plant steps (duration / dt): at most {} s with dt = {} s",
                1e9 * s.dt,
                s.dt
            ),
        )?;
        range(m, "simulation.tolerance", s.tolerance)?;

        let c = &self.controller;
        range(m, "controller.tau_c", c.tau_c)?;
        rule(
            "controller.tau_c",
            c.tau_c,
            c.tau_c > 2.0 * s.dt,
            format!(
                "tau_c must be more than two plant steps (2 dt = {} s)",
                2.0 * s.dt
            ),
        )?;
        let ratio = c.tau_c / s.dt;
        rule(
            "controller.tau_c",
            c.tau_c,
            (ratio - ratio.round()).abs() <= 1e-6 * ratio.max(1.0),
            format!(
                "tau_c must be a whole number of plant steps (dt = {} s)",
                s.dt
            ),
        )?;
        let n_eta = m.n_eta();
        let eta_names = m.eta_names();
        if c.kind == ControllerKind::SwingUp && !m.can_swing_up() {
            return Err(invalid(
                "controller.kind",
                "\"swing-up\"",
                format!(
                    "the {} has no energy swing-up (it is not built to turn through the bottom); machines that can swing up: {}",
                    m.name,
                    crate::machine::MachineSpec::swing_up_ids()
                ),
            ));
        }
        if self.uses_nmpc() {
            if !FAMILY_NAMES.contains(&c.family.as_str()) {
                return Err(invalid(
                    "controller.family",
                    format!("{:?}", c.family),
                    format!(
                        "unknown trajectory family; known: {}",
                        FAMILY_NAMES.join(", ")
                    ),
                ));
            }
            range(m, "controller.n_params", c.n_params as f64)?;
            range(m, "controller.p_bound", c.p_bound)?;
        }
        if c.kind != ControllerKind::None {
            if c.q.len() != 2 && c.q.len() != n_eta {
                return Err(invalid(
                    "controller.q",
                    format!("{:?}", c.q),
                    format!(
                        "give two weights (angles, rates) or one per entry of eta ({})",
                        eta_names.join(", ")
                    ),
                ));
            }
            for (i, q) in c.q.iter().enumerate() {
                entry(m, "controller.q", i, *q).map_err(|e| {
                    with_rule(
                        e,
                        format!(
                            "Q = diag(q) must be positive definite: each entry in {}",
                            entry_range("controller.q")
                        ),
                    )
                })?;
            }
            if c.targets.is_empty() {
                return Err(invalid(
                    "controller.targets",
                    "[]",
                    "at least one target is needed",
                ));
            }
            count("controller.targets", c.targets.len(), 1, MAX_TARGETS)?;
            let qa = m.actuated();
            for (i, t) in c.targets.iter().enumerate() {
                if t.n_eta != n_eta {
                    return Err(invalid(
                        &format!("controller.targets[{i}].eta_f"),
                        format!("{:?}", &t.eta_f[..t.n_eta]),
                        format!(
                            "needs {n_eta} entries on the {}, one per entry of eta ({})",
                            m.name,
                            eta_names.join(", ")
                        ),
                    ));
                }
                let f = |part: &str, j: usize| format!("controller.targets[{i}].{part}[{j}]");
                match stroke {
                    Some(st) => rule(
                        &f("xi_f", 0),
                        t.xi_f[0],
                        t.xi_f[0].abs() < st,
                        format!(
                            "the target {} must lie inside the travel limits (|{}| < plant.{} = {st})",
                            qa.name, qa.name, limit_name
                        ),
                    )?,
                    None => within(
                        &f("xi_f", 0),
                        t.xi_f[0],
                        -MAX_FREE_POSITION,
                        MAX_FREE_POSITION,
                        qa.unit(),
                    )?,
                }
                match speed {
                    Some(sp) => rule(
                        &f("xi_f", 1),
                        t.xi_f[1],
                        t.xi_f[1].abs() < sp,
                        format!(
                            "the target speed must lie inside the speed limit (|{}_dot| < plant.{} = {sp})",
                            qa.name, limit_name
                        ),
                    )?,
                    None => within(
                        &f("xi_f", 1),
                        t.xi_f[1],
                        -qa.max_rate(),
                        qa.max_rate(),
                        qa.rate_unit(),
                    )?,
                }
                for (j, v) in t.eta_f[..n_eta].iter().enumerate() {
                    let coord = &m.unactuated()[j / 2];
                    if j % 2 == 0 {
                        rule(
                            &f("eta_f", j),
                            *v,
                            v.abs() < limits.angle,
                            format!(
                                "the target {} must lie inside the fall angle (|{}| < plant.angle_limit = {})",
                                coord.name, coord.name, limits.angle
                            ),
                        )?;
                    } else {
                        within(
                            &f("eta_f", j),
                            *v,
                            -coord.max_rate(),
                            coord.max_rate(),
                            coord.rate_unit(),
                        )?;
                    }
                }
            }
        }
        if self.uses_nmpc() {
            range(m, "controller.kp", c.kp)?;
            range(m, "controller.kd", c.kd)?;
            range(m, "controller.prediction_steps", c.prediction_steps as f64)?;
            range(m, "controller.max_iterations", c.max_iterations as f64)?;
            let room = stroke.or(speed).unwrap_or(f64::INFINITY);
            rule(
                "controller.stroke_margin",
                c.stroke_margin,
                c.stroke_margin >= 0.0 && c.stroke_margin < room.min(1e3),
                match limits.actuated {
                    Some(b) => format!(
                        "must be at least 0 and smaller than plant.{} = {}",
                        b.name, b.value
                    ),
                    None => "must be at least 0 and below 1000".to_string(),
                },
            )?;
        }
        if self.uses_lqr() {
            self.validate_lqr()?;
        }
        if c.kind == ControllerKind::SwingUp {
            for (key, v) in [
                ("controller.swing_gain", c.swing_gain),
                ("controller.swing_accel", c.swing_accel),
                ("controller.swing_kp", c.swing_kp),
                ("controller.swing_kd", c.swing_kd),
                ("controller.catch_region", c.catch_region),
            ] {
                if let Some(v) = v {
                    range(m, key, v)?;
                }
            }
        }

        within("initial.t", self.start_time, 0.0, 1e9, "s")?;
        let names = m.state_names();
        for (i, name) in names.iter().enumerate() {
            let v = self.initial[i];
            let field = format!("initial.{name}");
            let coord = &m.coordinates[i / 2];
            if i == 0 {
                match stroke {
                    Some(st) => rule(
                        &field,
                        v,
                        v.abs() < st,
                        format!(
                            "the {} must start inside its travel limits (|{name}| < plant.{limit_name} = {st})",
                            coord.label
                        ),
                    )?,
                    None => within(
                        &field,
                        v,
                        -MAX_FREE_POSITION,
                        MAX_FREE_POSITION,
                        coord.unit(),
                    )?,
                }
            } else if i == 1 && speed.is_some() {
                let sp = speed.unwrap_or_default();
                rule(
                    &field,
                    v,
                    v.abs() < sp,
                    format!(
                        "the {} must start below its speed limit (|{name}| < plant.{limit_name} = {sp})",
                        coord.label
                    ),
                )?;
            } else if i % 2 == 1 {
                within(
                    &field,
                    v,
                    -coord.max_rate(),
                    coord.max_rate(),
                    coord.rate_unit(),
                )?;
            } else if coord.kind == CoordKind::Angle && !limits.angles_bounded {
                within(
                    &field,
                    v,
                    -MAX_FREE_POSITION,
                    MAX_FREE_POSITION,
                    coord.unit(),
                )?;
            } else if coord.kind == CoordKind::Angle {
                rule(
                    &field,
                    v,
                    v.abs() <= limits.angle,
                    format!(
                        "the {} must start within the fall angle (|{name}| <= plant.angle_limit = {})",
                        coord.label, limits.angle
                    ),
                )?;
            }
        }

        count("disturbance", self.disturbances.len(), 0, MAX_DISTURBANCES)?;
        for (k, d) in self.disturbances.iter().enumerate() {
            let f = |name: &str| format!("disturbance[{k}].{name}");
            within(&f("at"), d.at, 0.0, 1e9, "s")?;
            within(&f("length"), d.length, 0.0, 1e9, "s")?;
            let input_max = 100.0 * limits.input;
            match d.kind {
                DisturbanceKind::Impulse => {
                    above(&f("length"), d.length, 0.0, 1e9, "s")
                        .map_err(|e| with_rule(e, "an impulse needs a positive length, at most 1e9 s"))?;
                    within(&f("magnitude"), d.magnitude, -1e4, 1e4, "N m")?;
                }
                DisturbanceKind::Step => within(&f("magnitude"), d.magnitude, -1e4, 1e4, "N m")?,
                DisturbanceKind::ForceNoise => within(&f("magnitude"), d.magnitude, 0.0, input_max, m.input.unit)
                    .map_err(|e| with_rule(e, format!("a noise standard deviation must be in [0, {input_max}] {} (100 times the input limit)", m.input.unit)))?,
                DisturbanceKind::SensorNoise => within(&f("magnitude"), d.magnitude, 0.0, 10.0, "")
                    .map_err(|e| with_rule(e, "a sensor noise standard deviation must be in [0, 10] (units of each state entry)"))?,
            }
            if let Some(std) = &d.std {
                if d.kind != DisturbanceKind::SensorNoise {
                    return Err(invalid(
                        &f("std"),
                        format!("{std:?}"),
                        format!("only a sensor_noise disturbance has per-entry standard deviations; this one is {:?}", d.kind).to_lowercase(),
                    ));
                }
                if std.len() != names.len() {
                    return Err(invalid(
                        &f("std"),
                        format!("{std:?}"),
                        format!(
                            "needs {} entries, one per state entry ({})",
                            names.len(),
                            names.join(", ")
                        ),
                    ));
                }
                for (j, v) in std.iter().enumerate() {
                    within(&f(&format!("std[{j}]")), *v, 0.0, 10.0, "").map_err(|e| {
                        with_rule(e, "a sensor noise standard deviation must be in [0, 10]")
                    })?;
                }
            }
        }
        self.validate_sensing()
    }
}

/// `v` seconds as whole plant steps of `dt`, at most [`crate::sensing::MAX_STEPS`].
fn whole_steps(field: &str, v: f64, dt: f64) -> Result<(), PresetError> {
    let n = v / dt;
    let whole = (n - n.round()).abs() <= 1e-9 * n.abs().max(1.0);
    rule(
        field,
        v,
        whole && n.round() <= crate::sensing::MAX_STEPS as f64,
        format!(
            "must be a whole number of plant steps (simulation.dt = {}), at most {}",
            short(dt),
            crate::sensing::MAX_STEPS
        ),
    )
}

impl Preset {
    /// `[sensors]`, `[actuator]` and `[estimator]`.
    fn validate_sensing(&self) -> Result<(), PresetError> {
        use crate::sensing::EstimatorKind;
        let m = self.machine;
        let dt = self.simulation.dt;
        let names = m.state_names();
        let s = &self.sensing;
        if let Some(c) = &s.sensors {
            if let Some(r) = c.rate {
                range(m, "sensors.rate", r)?;
                whole_steps("sensors.rate", r, dt)?;
                above("sensors.rate", r, 0.0, 1.0, "s")?;
                if r < dt * 0.5 {
                    return Err(invalid(
                        "sensors.rate",
                        number(r),
                        "must be at least one plant step",
                    ));
                }
            }
            range(m, "sensors.delay", c.delay)?;
            whole_steps("sensors.delay", c.delay, dt)?;
            for (i, ch) in c.channels.iter().enumerate() {
                let Some(ch) = ch else { continue };
                let name = &names[i];
                for (f, v) in [("resolution", ch.resolution), ("noise", ch.noise)] {
                    within(&format!("sensors.{name}.{f}"), v, 0.0, 1e3, "")?;
                }
            }
            if c.measured().next().is_none() {
                return Err(invalid(
                    "sensors",
                    "{}",
                    format!(
                        "measures nothing: add a table per measured quantity, e.g. [sensors.{}] with resolution and noise",
                        names.get(2).map_or("x", |n| n)
                    ),
                ));
            }
        }
        if let Some(a) = &s.actuator {
            range(m, "actuator.lag", a.lag)?;
            range(m, "actuator.delay", a.delay)?;
            whole_steps("actuator.delay", a.delay, dt)?;
            range(m, "actuator.resolution", a.resolution)?;
        }
        let kind = s.estimator_kind();
        if let Some(e) = &s.estimator {
            range(m, "estimator.cutoff", e.cutoff)?;
            let n = names.len();
            if !(e.process_noise.len() <= 1 || e.process_noise.len() == n) {
                return Err(invalid(
                    "estimator.process_noise",
                    format!("{:?}", e.process_noise),
                    format!(
                        "needs one number, or {n} (one per state entry: {})",
                        names.join(", ")
                    ),
                ));
            }
            for (i, v) in e.process_noise.iter().enumerate() {
                entry(m, "estimator.process_noise", i, *v)?;
            }
        }
        let word = format!("\"{}\"", kind.name());
        match (kind, &s.sensors) {
            (EstimatorKind::Exact, _) => {}
            (_, None) => {
                return Err(invalid(
                    "estimator.kind",
                    word,
                    "needs [sensors] to estimate from (without them the controller has the exact state)",
                ))
            }
            (EstimatorKind::Difference, Some(c)) => {
                if let Some(i) = (0..m.dof()).find(|&j| !c.measures(2 * j)) {
                    return Err(invalid(
                        "estimator.kind",
                        word,
                        format!(
                            "differences need every position measured; {} has no sensor: add [sensors.{}], or use kalman or ekf",
                            names[2 * i], names[2 * i]
                        ),
                    ));
                }
            }
            (EstimatorKind::Kalman, Some(_)) => {
                let x_f = self.lqr_target_state();
                for (j, c) in m.coordinates.iter().enumerate() {
                    if x_f[2 * j + 1] != 0.0 {
                        return Err(invalid(
                            "estimator.kind",
                            word,
                            format!(
                                "the Kalman filter is linearised at the first target, which moves ({}_dot = {}); use ekf",
                                c.name,
                                x_f[2 * j + 1]
                            ),
                        ));
                    }
                }
                crate::control::equilibrium_input(self.controller_model().as_ref(), &x_f).map_err(
                    |e| invalid("estimator.kind", &word, format!("the Kalman filter is linearised at the first target: {e}; use ekf")),
                )?;
            }
            (EstimatorKind::Ekf, Some(_)) => {}
        }
        Ok(())
    }

    /// The LQR's fields, its equilibrium and its Riccati equation.
    fn validate_lqr(&self) -> Result<(), PresetError> {
        let c = &self.controller;
        let m = self.machine;
        let names = m.state_names();
        if let Some(q) = &c.lqr_q {
            if q.len() != names.len() {
                return Err(invalid(
                    "controller.lqr_q",
                    format!("{q:?}"),
                    format!(
                        "needs {} entries, one per state entry in CSV order ({})",
                        names.len(),
                        names.join(", ")
                    ),
                ));
            }
            for (i, v) in q.iter().enumerate() {
                entry(m, "controller.lqr_q", i, *v).map_err(|e| {
                    with_rule(
                        e,
                        format!(
                            "the weight on {} must be in {} (Q is positive semi-definite)",
                            names[i],
                            entry_range("controller.lqr_q")
                        ),
                    )
                })?;
            }
        }
        if let Some(r) = c.lqr_r {
            range(m, "controller.lqr_r", r).map_err(|e| {
                with_rule(
                    e,
                    format!(
                        "the input weight must be in {} (R is positive definite)",
                        entry_range("controller.lqr_r")
                    ),
                )
            })?;
        }
        self.build_lqr().map(|_| ()).map_err(|(field, why)| {
            let value = match field {
                "controller.lqr_q" => format!("{:?}", self.lqr_weights().0),
                "controller.lqr_r" => crate::fmt::number(self.lqr_weights().1),
                _ => format!(
                    "{:?}",
                    self.lqr_target_state().as_slice()[..names.len()].to_vec()
                ),
            };
            invalid(field, value, why)
        })
    }
}

/// The same error with a clearer rule.
fn with_rule(e: PresetError, rule: impl Into<String>) -> PresetError {
    match e {
        PresetError::Invalid { field, value, .. } => PresetError::Invalid {
            field,
            value,
            rule: rule.into(),
        },
        other => other,
    }
}
