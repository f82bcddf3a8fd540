//! `pendulab pil`: processor in the loop. The plant (and the sensors) here, the
//! controller on a board: QEMU's `mps2-an386` running `firmware/` (started and stopped
//! here), or a board at a serial port. Writes what `pendulab run` writes, and
//! `summary.json` gains `mcu`.

use super::{PresetArgs, RunOutput};
use anyhow::{Context, Result};
use clap::Args;
use pendulab_core::disturbance::DisturbanceKind;
use pendulab_core::simulation::Discard;
use pendulab_lab::input::{escape, parse_positive, shown_path, BadInput};
use pendulab_lab::output::{OutputOptions, ResultSet};
use pendulab_lab::pil::{
    default_firmware, firmware_path, median_max, share_percent, Board, BoardControl, Line, Qemu,
    Record, BOARDS, REFERENCE_HZ,
};
use pendulab_lab::run::simulate_files_custom;
use serde_json::json;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// Arguments of `pendulab pil`.
#[derive(Args, Debug)]
pub struct PilArgs {
    #[command(flatten)]
    pub preset: PresetArgs,
    #[command(flatten)]
    pub output: RunOutput,
    /// The QEMU to run the firmware in (default: `qemu-system-arm` on the PATH).
    #[arg(long, value_name = "PATH", conflicts_with = "port")]
    pub qemu: Option<PathBuf>,
    /// A board at this serial port (or pseudo-terminal) instead of QEMU.
    #[arg(long, value_name = "PATH")]
    pub port: Option<PathBuf>,
    /// The firmware's ELF for QEMU (default: where `firmware/build.sh BOARD` puts it).
    #[arg(long, value_name = "PATH", conflicts_with = "port")]
    pub firmware: Option<PathBuf>,
    /// QEMU's board: mps2-an386 (Cortex-M4F) or mps2-an500 (Cortex-M7, double-precision FPU).
    #[arg(
        long,
        value_name = "BOARD",
        default_value = "mps2-an386",
        conflicts_with = "port"
    )]
    pub board: String,
    /// The longest wait for any answer of the board, in seconds.
    #[arg(long, value_name = "SECONDS", default_value = "10")]
    pub wait: String,
}

/// `pendulab pil`.
pub fn run(args: PilArgs) -> Result<()> {
    let extra = args.output.sets()?;
    let wait = parse_positive("--wait", &args.wait)?;
    if wait > 3600.0 {
        return Err(BadInput(format!("--wait {wait}: at most 3600 seconds")).into());
    }
    let wait = Duration::from_secs_f64(wait);
    if !BOARDS.contains(&args.board.as_str()) {
        return Err(BadInput(format!(
            "--board {}: one of {}",
            escape(&args.board),
            BOARDS.join(", ")
        ))
        .into());
    }
    let preset = args.preset.load(&extra)?;
    if preset
        .disturbances
        .iter()
        .any(|d| d.kind == DisturbanceKind::SensorNoise)
    {
        return Err(BadInput(format!(
            "{}: a sensor_noise disturbance is drawn between the estimator and the controller, which run on the board; give the noise to [sensors] instead (sensors.<quantity>.noise)",
            escape(&preset.name)
        ))
        .into());
    }
    // A board holds its settings in fixed-capacity values: say which field is too long
    // before any board is started.
    if let Err(why) = preset.onboard_settings().fits_board() {
        return Err(BadInput(format!("{}: {why}", escape(&preset.name))).into());
    }
    for w in preset.target_warnings() {
        eprintln!("warning: {}", escape(&w));
    }

    // The board: QEMU started here (stopped when `_qemu` drops), or a serial port.
    let (_qemu, line) = match &args.port {
        Some(port) => (None, Line::port(port)?),
        None => {
            let firmware = match args
                .firmware
                .clone()
                .or_else(|| default_firmware(&args.board))
            {
                Some(f) if f.is_file() => f,
                Some(f) => {
                    // Named by the flag, or else by the environment.
                    let source = if args.firmware.is_some() {
                        "--firmware"
                    } else {
                        "PENDULAB_FIRMWARE ="
                    };
                    return Err(BadInput(format!(
                        "{source} {}: no such file; build it with firmware/build.sh {}",
                        shown_path(&f),
                        args.board
                    ))
                    .into())
                }
                None => {
                    return Err(BadInput(format!(
                        "no firmware for {} found at {}: build it with firmware/build.sh {} (or name it with --firmware PATH)",
                        args.board,
                        firmware_path(&args.board).display(),
                        args.board
                    ))
                    .into())
                }
            };
            let qemu = args
                .qemu
                .clone()
                .unwrap_or_else(|| PathBuf::from("qemu-system-arm"));
            let (q, line) = Qemu::start(&qemu, &args.board, &firmware, wait)?;
            (Some(q), line)
        }
    };
    let mut board = Board::connect(line, wait).context("pil: greeting the board")?;
    if args.port.is_none() && board.name != args.board {
        return Err(BadInput(format!(
            "--board {}: the firmware was built for {}; build it with firmware/build.sh {} (or give --board {})",
            args.board,
            escape(&board.name),
            args.board,
            escape(&board.name)
        ))
        .into());
    }
    board
        .start(preset.onboard_settings())
        .context("pil: sending the settings")?;
    let name = board.name.clone();
    let shared = Arc::new(Mutex::new((board, Record::default())));
    let control = BoardControl {
        shared: Arc::clone(&shared),
    };

    let opts = OutputOptions {
        no_timing: args.output.no_timing,
        every: 1,
    };
    let mut set = ResultSet::new(&args.output.out)?;
    let mut failure = None;
    // The medians and maxima, for the summary and the terminal.
    let mut counts = ((0, 0), (0, 0));
    let mut besides = 0;
    let summary = simulate_files_custom(
        &mut set,
        "",
        &preset,
        |sim| sim.set_remote(Box::new(control)),
        |_| {
            let mut guard = shared.lock().unwrap_or_else(|e| e.into_inner());
            let (board, record) = &mut *guard;
            let memory = match record.error.take() {
                Some(e) => {
                    failure = Some(e);
                    None
                }
                None => Some(board.finish()?),
            };
            counts = (median_max(&record.steps), median_max(&record.decisions));
            besides = median_max(&record.besides_decisions).1;
            let ((step_med, step_max), (dec_med, dec_max)) = counts;
            let mut mcu = json!({
                "board": name,
                "instructions_per_step": {
                    "median": step_med,
                    "max": step_max,
                    "max_besides_decision": besides,
                },
                "instructions_per_decision": {"median": dec_med, "max": dec_max},
                "reference_hz": REFERENCE_HZ,
            });
            if let Some(m) = memory {
                let o = mcu.as_object_mut().expect("an object");
                o.insert("flash_bytes".into(), json!(m.flash_bytes));
                o.insert("ram_bytes".into(), json!(m.ram_bytes));
                o.insert("stack_bytes".into(), json!(m.stack_bytes));
                o.insert("region_bytes".into(), json!(m.region_bytes));
            }
            Ok(vec![("mcu".to_string(), mcu)])
        },
        opts,
        &mut Discard,
        |_| true,
    )?;
    set.commit()?;
    if let Some(e) = failure {
        return Err(anyhow::anyhow!(
            "pil: {e}; the run stopped at t = {:.3} s and the files in {} hold it up to there",
            summary.final_time,
            args.output.out.display()
        ));
    }
    let ((step_med, _), (dec_med, dec_max)) = counts;
    eprintln!(
        "{} on {}: {} after {:.3} s, {} decisions; wrote {}",
        escape(&preset.name),
        name,
        summary.status,
        summary.final_time,
        summary.decisions,
        args.output.out.display()
    );
    let (dt, tau_c) = (preset.simulation.dt, preset.controller.tau_c);
    eprintln!(
        "  per plant step: {step_med} instructions (median), {:.1} % of dt = {dt} s at {} MHz, one cycle per instruction",
        share_percent(step_med, dt),
        REFERENCE_HZ / 1e6
    );
    eprintln!(
        "  the most a plant step took besides its decision: {besides} instructions, {:.1} % of dt",
        share_percent(besides, dt)
    );
    if summary.decisions > 0 {
        eprintln!(
            "  per decision: {dec_med} instructions (median) and {dec_max} (max), {:.1} % and {:.1} % of tau_c = {tau_c} s",
            share_percent(dec_med, tau_c),
            share_percent(dec_max, tau_c)
        );
    }
    Ok(())
}
