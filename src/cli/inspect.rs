//! `pendulab inspect`: one decision of a run seen from inside, as files: the cost
//! landscape, the optimiser's iterates, the family's fan, the prediction against what
//! happened, the decision itself and the inspector's picture, committed as one set.

use super::args::count;
use super::PresetArgs;
use crate::app::inspector::{draw, InspectorView};
use anyhow::Result;
use clap::Args;
use pendulab_core::analysis::{
    inspect_run_with, AnalysisError, InspectOptions, Inspection, WhatHappened,
};
use pendulab_core::machine::MachineSpec;
use pendulab_lab::input::{escape, parse_size, BadInput};
use pendulab_lab::output::ResultSet;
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
    #[arg(
        long,
        value_name = "I,J",
        default_value = "1,2",
        allow_hyphen_values = true
    )]
    pub slice: String,
    /// A map over the whole box of p (by default the map spans the region around the
    /// answer where the cost varies: where no limit binds, the box's edges drawn where
    /// they fall inside it).
    #[arg(long)]
    pub whole_box: bool,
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
        whole_box: args.whole_box,
    };
    let preset = args.preset.load(&[])?;
    // A bar on a terminal while it runs to the decision (hidden elsewhere, and for a
    // moment's run).
    let bar = super::run::progress_bar();
    let start = std::time::Instant::now();
    let (ins, happened) = inspect_run_with(&preset, args.decision as u64, &options, &mut |f| {
        if bar.is_hidden() && start.elapsed() > std::time::Duration::from_millis(300) {
            bar.set_draw_target(indicatif::ProgressDrawTarget::stderr());
        }
        bar.set_position((f * 1000.0) as u64);
    })
    .map_err(refusal)?;
    bar.finish_and_clear();
    let m = preset.machine;
    let mut set = ResultSet::new(&args.out)?;
    for (name, bytes) in pendulab_lab::inspect::files(&ins, &happened, &preset, args.no_timing) {
        set.write(name, &bytes)?;
    }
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
