//! One decision seen from inside, as files: the cost landscape, the optimiser's
//! iterates, the family's fan, the prediction against what happened, and the decision
//! itself (`pendulab inspect` adds the inspector's picture).

use pendulab_core::analysis::{Inspection, WhatHappened};
use pendulab_core::machine::MachineSpec;
use pendulab_core::preset::Preset;
use pendulab_core::simulation::TrajectorySample;
use std::fmt::Write as _;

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
pub fn landscape_csv(ins: &Inspection) -> String {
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
pub fn iterates_csv(ins: &Inspection) -> String {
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
pub fn family_csv(ins: &Inspection) -> String {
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
pub fn prediction_csv(ins: &Inspection, happened: &WhatHappened, m: &MachineSpec) -> String {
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
pub fn decision_json(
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
            "whole_box": ins.landscape.whole_box,
            "range": ins.landscape.values.iter().map(|v| [v[0], v[v.len() - 1]]).collect::<Vec<_>>(),
            "free_share": ins.landscape.free_share(),
            "grid_min_p": min_p[..np].to_vec(),
            "grid_min_cost": finite(min_cost),
            "ms": if no_timing { 0.0 } else { ins.landscape.seconds * 1e3 },
        },
    });
    let mut v = v;
    if let (Some(path), Some(o)) = (&ins.true_path, v.as_object_mut()) {
        // The decision came from an estimate: the same plan from the true state.
        if let Some(end) = path.last() {
            o.insert(
                "predicted_eta_from_true_state".into(),
                named(&end.eta[..ins.n_eta], 2),
            );
        }
    }
    let mut bytes = serde_json::to_vec_pretty(&v).unwrap_or_default();
    bytes.push(b'\n');
    bytes
}

/// Every file of an inspection but the picture, by name (`no_timing`: the landscape's
/// time written as 0).
pub fn files(
    ins: &Inspection,
    happened: &WhatHappened,
    preset: &Preset,
    no_timing: bool,
) -> Vec<(&'static str, Vec<u8>)> {
    vec![
        ("landscape.csv", landscape_csv(ins).into_bytes()),
        ("iterates.csv", iterates_csv(ins).into_bytes()),
        ("family.csv", family_csv(ins).into_bytes()),
        (
            "prediction.csv",
            prediction_csv(ins, happened, preset.machine).into_bytes(),
        ),
        (
            "decision.json",
            decision_json(ins, happened, preset, no_timing),
        ),
    ]
}
