//! `pendulab inspect`: one decision of a run seen from inside, as files: the cost
//! landscape, the optimiser's iterates, the family's fan, the prediction against what
//! happened, the decision itself and the inspector's picture, committed as one set.

use super::PresetArgs;
use crate::app::inspector::{draw, InspectorView};
use crate::input::{count, escape, parse_size, BadInput};
use crate::output::ResultSet;
use anyhow::Result;
use clap::Args;
use pendulab_core::analysis::{
    inspect_run, AnalysisError, InspectOptions, Inspection, WhatHappened,
};
use pendulab_core::machine::MachineSpec;
use pendulab_core::preset::Preset;
use pendulab_core::simulation::TrajectorySample;
use std::fmt::Write as _;
use std::path::PathBuf;

/// Arguments of `pendulab inspect`.
#[derive(Args, Debug)]
pub struct InspectArgs {
    #[command(flatten)]
    pub preset: PresetArgs,
    /// The decision to look inside: its index k (0 is the decision at the start).
    #[arg(long, value_name = "K", value_parser = count, allow_hyphen_values = true)]
    pub decision: usize,
    /// Points per axis of the landscape: 3 to 256 for one parameter (default 101), 3 to
    /// 64 for a map of two (default 41).
    #[arg(long, value_name = "N", value_parser = count, allow_hyphen_values = true)]
    pub grid: Option<usize>,
    /// With np = 3 or 4, the two parameters the map is a slice over (through the answer).
    #[arg(long, value_name = "I,J", default_value = "1,2")]
    pub slice: String,
    /// Members of the family's fan per parameter, 1 to 16.
    #[arg(long, value_name = "M", default_value = "5", value_parser = count, allow_hyphen_values = true)]
    pub members: usize,
    /// Output folder.
    #[arg(long, default_value = "out", value_name = "DIR")]
    pub out: PathBuf,
    /// Write the landscape's time as 0 so repeated runs give byte-identical files.
    #[arg(long)]
    pub no_timing: bool,
    /// Size of inspect.png in pixels, each side 200 to 4096.
    #[arg(
        long,
        default_value = "1400x820",
        value_name = "WIDTHxHEIGHT",
        allow_hyphen_values = true
    )]
    pub size: String,
}

/// Parse `--slice I,J` (1-based).
fn parse_slice(text: &str) -> Result<[usize; 2]> {
    let bad = || {
        BadInput(format!(
            "--slice {}: two parameter numbers, e.g. 1,2",
            escape(text)
        ))
    };
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    let [a, b] = parts[..] else {
        return Err(bad().into());
    };
    let n = |s: &str| s.parse::<usize>().ok().filter(|v| *v >= 1);
    match (n(a), n(b)) {
        (Some(a), Some(b)) => Ok([a - 1, b - 1]),
        _ => Err(bad().into()),
    }
}

/// The study's refusal as the command line says it.
fn refusal(e: AnalysisError) -> anyhow::Error {
    match e {
        AnalysisError::Invalid {
            option,
            value,
            rule,
        } if !option.contains('.') => BadInput(format!("--{option} {value}: {rule}")).into(),
        AnalysisError::Preset(p) => p.into(),
        other => BadInput(other.to_string()).into(),
    }
}

/// `pendulab inspect`.
pub fn run(args: InspectArgs) -> Result<()> {
    let size = parse_size("--size", &args.size)?;
    let options = InspectOptions {
        grid: args.grid,
        slice: parse_slice(&args.slice)?,
        members: args.members,
    };
    let preset = args.preset.load(&[])?;
    let (ins, happened) = inspect_run(&preset, args.decision as u64, &options).map_err(refusal)?;
    let m = preset.machine;
    let mut set = ResultSet::new(&args.out)?;
    set.write("landscape.csv", landscape_csv(&ins).as_bytes())?;
    set.write("iterates.csv", iterates_csv(&ins).as_bytes())?;
    set.write("family.csv", family_csv(&ins).as_bytes())?;
    set.write(
        "prediction.csv",
        prediction_csv(&ins, &happened, m).as_bytes(),
    )?;
    set.write(
        "decision.json",
        &decision_json(&ins, &happened, &preset, args.no_timing),
    )?;
    let image = picture(&ins, &happened, m, size, !args.no_timing)?;
    set.write("inspect.png", &crate::render::png(&image)?)?;
    set.commit()?;
    let error = happened
        .end
        .map_or("-".into(), |e| format!("{:.3e}", ins.prediction_error(&e)));
    eprintln!(
        "{}: decision {} at t = {} s: p = {:?}, J = {:e} ({} predictions); landscape {} points; prediction error {error}; wrote {}",
        escape(&preset.name),
        ins.decision.k,
        ins.decision.t,
        &ins.answer()[..ins.n_params],
        ins.decision.report.cost,
        ins.decision.iterates.len(),
        ins.landscape.cost.len(),
        args.out.display()
    );
    Ok(())
}

/// `v` as the run files write it (shortest round-trip digits).
fn num(out: &mut String, v: f64) {
    let _ = write!(out, "{v:?}");
}

fn p_header(ins: &Inspection) -> String {
    (1..=ins.n_params)
        .map(|i| format!("p{i}"))
        .collect::<Vec<_>>()
        .join(",")
}

/// `p1[,p2],cost,penalty`: one row per grid point (the first axis fastest).
fn landscape_csv(ins: &Inspection) -> String {
    let l = &ins.landscape;
    let axes: Vec<String> = l.axes.iter().map(|a| format!("p{}", a + 1)).collect();
    let mut out = format!("{},cost,penalty\n", axes.join(","));
    for i in 0..l.cost.len() {
        let p = l.point(i);
        for a in &l.axes {
            num(&mut out, p[*a]);
            out.push(',');
        }
        num(&mut out, l.cost[i]);
        out.push(',');
        num(&mut out, l.penalty[i]);
        out.push('\n');
    }
    out
}

/// `iteration,p1..,cost,penalty,weight`: the optimiser's predictions in order.
fn iterates_csv(ins: &Inspection) -> String {
    let mut out = format!("iteration,{},cost,penalty,weight\n", p_header(ins));
    for (j, it) in ins.decision.iterates.iter().enumerate() {
        let _ = write!(out, "{}", j + 1);
        for v in &it.p[..ins.n_params] {
            out.push(',');
            num(&mut out, *v);
        }
        for v in [it.cost, it.penalty, it.weight] {
            out.push(',');
            num(&mut out, v);
        }
        out.push('\n');
    }
    out
}

/// `member,p1..,t,q_a_ref`: member 0 is the answer, then each parameter moved.
fn family_csv(ins: &Inspection) -> String {
    let mut out = format!("member,{},t,q_a_ref\n", p_header(ins));
    for (j, m) in ins.family.iter().enumerate() {
        for (node, q) in ins.path.iter().zip(&m.q_a_ref) {
            let _ = write!(out, "{j}");
            for v in &m.p[..ins.n_params] {
                out.push(',');
                num(&mut out, *v);
            }
            out.push(',');
            num(&mut out, ins.decision.t + node.tau);
            out.push(',');
            num(&mut out, *q);
            out.push('\n');
        }
    }
    out
}

/// The measured state at `t`, linear between the plant's samples.
fn measured_at(samples: &[TrajectorySample], t: f64) -> Option<pendulab_core::State> {
    let i = samples.partition_point(|s| s.t < t);
    let b = samples.get(i)?;
    if (b.t - t).abs() < 1e-12 || i == 0 {
        return ((b.t - t).abs() < 1e-9).then_some(b.state);
    }
    let a = &samples[i - 1];
    let f = (t - a.t) / (b.t - a.t);
    Some(a.state + (b.state - a.state) * f)
}

/// `t,<eta>_pred..,<eta>..,<input>_pred,<q_a>_ref`: at the prediction's nodes; the
/// measured columns are the run's state there (linear between plant steps), empty
/// past the end of the run.
fn prediction_csv(ins: &Inspection, happened: &WhatHappened, m: &MachineSpec) -> String {
    let names = m.state_names();
    let eta = &names[2..2 + ins.n_eta];
    let mut out = String::from("t");
    for n in eta {
        let _ = write!(out, ",{n}_pred");
    }
    for n in eta {
        let _ = write!(out, ",{n}");
    }
    let _ = writeln!(out, ",{}_pred,{}_ref", m.input.name, m.actuated().name);
    for node in &ins.path {
        let t = ins.decision.t + node.tau;
        num(&mut out, t);
        for v in &node.eta[..ins.n_eta] {
            out.push(',');
            num(&mut out, *v);
        }
        let x = measured_at(&happened.samples, t);
        for i in 0..ins.n_eta {
            out.push(',');
            if let Some(x) = x {
                num(&mut out, x[2 + i]);
            }
        }
        out.push(',');
        num(&mut out, node.input);
        out.push(',');
        num(&mut out, node.q_a_ref);
        out.push('\n');
    }
    out
}

/// `decision.json`: the state, the settings, the answer and its cost, the predictions,
/// the end predicted and measured.
fn decision_json(
    ins: &Inspection,
    happened: &WhatHappened,
    preset: &Preset,
    no_timing: bool,
) -> Vec<u8> {
    use serde_json::{json, Map, Value};
    let m = preset.machine;
    let names = m.state_names();
    let finite = |v: f64| if v.is_finite() { json!(v) } else { Value::Null };
    let named = |x: &[f64], from: usize| -> Value {
        let mut o = Map::new();
        for (i, v) in x.iter().enumerate() {
            o.insert(names[from + i].clone(), finite(*v));
        }
        Value::Object(o)
    };
    let d = &ins.decision;
    let r = &d.report;
    let np = ins.n_params;
    let (min_at, min_cost) = ins.landscape.min().unwrap_or((0, f64::NAN));
    let min_p = ins.landscape.point(min_at);
    let cfg = json!({
        "tau_c": ins.tau_c,
        "n_params": np,
        "p_bound": ins.p_bound,
        "q": ins.q[..ins.n_eta].to_vec(),
        "target": {
            "index": r.target,
            "xi_f": ins.target.xi_f.to_vec(),
            "eta_f": ins.target.eta_f[..ins.n_eta].to_vec(),
        },
        "prediction_steps": preset.controller.prediction_steps,
        "input_limit": ins.input_limit,
        "stroke_limit": ins.stroke_limit,
    });
    let v = json!({
        "preset": preset.name,
        "machine": m.name,
        "k": d.k,
        "t": d.t,
        "state": named(d.state.as_slice().get(..2 * m.dof()).unwrap_or(&[]), 0),
        "measured_state": named(d.measured.as_slice().get(..2 * m.dof()).unwrap_or(&[]), 0),
        "settings": cfg,
        "answer": {
            "p": r.p[..np].to_vec(),
            "cost": finite(r.cost),
            "cost_fresh_prediction": finite(ins.answer_cost),
            "penalty": finite(ins.answer_penalty),
            "predicted_at_answer": ins.answer_predicted,
            "status": format!("{:?}", r.status).to_lowercase(),
            "iterations": r.iterations,
            "predictions": r.evaluations,
        },
        "predicted_eta": named(&r.predicted_eta[..ins.n_eta], 2),
        "measured_eta": happened.end.map(|e| named(&e.as_slice()[2..2 + ins.n_eta], 2)),
        "prediction_error_q": happened.end.map(|e| finite(ins.prediction_error(&e))),
        "max_abs_input_pred": finite(r.max_abs_input_pred),
        "landscape": {
            "axes": ins.landscape.axes.iter().map(|a| format!("p{}", a + 1)).collect::<Vec<_>>(),
            "points": ins.landscape.cost.len(),
            "grid_min_p": min_p[..np].to_vec(),
            "grid_min_cost": finite(min_cost),
            "ms": if no_timing { 0.0 } else { ins.landscape.seconds * 1e3 },
        },
    });
    let mut bytes = serde_json::to_vec_pretty(&v).unwrap_or_default();
    bytes.push(b'\n');
    bytes
}

/// The inspector's picture of the decision, rendered offscreen.
fn picture(
    ins: &Inspection,
    happened: &WhatHappened,
    machine: &'static MachineSpec,
    size: (u32, u32),
    timing: bool,
) -> Result<image::RgbaImage> {
    let ins = ins.clone();
    let happened = happened.clone();
    crate::render::render_ui(size, move |ui| {
        let view = InspectorView {
            inspection: &ins,
            exact: true,
            measured: &happened.samples,
            end: happened.end,
            member: None,
            previous_error: None,
            machine,
            timing,
        };
        draw(ui, &view);
    })
}
