//! The command line: `pendulab` (the app), `pendulab app`, `run`, `compare`,
//! `screenshot`, `record`, `analyze`, `inspect`, `link`, `lesson`, `presets`. Each command lives in its own file; they share input
//! parsing ([`pendulab_lab::input`]), writing ([`pendulab_lab::output`]) and rendering
//! ([`crate::render`]) with the app.

pub mod analyze;
pub mod app;
pub mod args;
pub mod compare;
pub mod inspect;
pub mod lesson;
pub mod link;
pub mod merge;
#[cfg(unix)]
pub mod pil;
pub mod record;
pub mod run;
pub mod screenshot;

use args::exit_code;
use clap::{Args, Parser, Subcommand};
use pendulab_core::machine::MACHINES;
use pendulab_core::preset::{Preset, SHIPPED};
use pendulab_lab::input::escape;
use std::process::ExitCode;

/// pendulab: nonlinear predictive control of under-actuated mechanical systems.
#[derive(Parser, Debug)]
#[command(name = "pendulab", version, about, long_about = None)]
pub struct Cli {
    /// With no command, the desktop app opens on the default preset.
    #[command(subcommand)]
    pub command: Option<Command>,
}

/// The commands.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Open the desktop app on a preset, optionally playing (for lectures).
    App(app::AppArgs),
    /// Simulate a preset and write trajectory.csv, section.csv and summary.json.
    Run(run::RunArgs),
    /// Render the app's window after simulating to a time, into a PNG, without a display.
    Screenshot(screenshot::ScreenshotArgs),
    /// Record a GIF or MP4 of a run, one frame per 1/fps of simulated time, without a display.
    Record(record::RecordArgs),
    /// Run the preset's controller and variants of it (`--with`) side by side: one folder each, comparison.csv and plot.png.
    Compare(compare::CompareArgs),
    /// Stability and robustness studies: contraction, return-map, basin, robustness, disturbance.
    Analyze(analyze::AnalyzeArgs),
    /// Look inside one NMPC decision: landscape, iterates, family, prediction, picture.
    Inspect(inspect::InspectArgs),
    /// Lessons: `pendulab lesson check FILE...` runs every step headless; `lesson list`.
    Lesson(lesson::LessonArgs),
    /// Combine the parts of a study computed with `analyze ... --shard I/N` into its files.
    Merge(merge::MergeArgs),
    /// Processor in the loop: the plant here, the controller on a board (QEMU's mps2-an386, or a serial port); writes what `run` writes.
    #[cfg(unix)]
    Pil(pil::PilArgs),
    /// Print the web app's link that opens a preset with overrides (as the app's Copy link).
    Link(link::LinkArgs),
    /// List the shipped presets, by machine.
    Presets,
}

/// Which preset, with overrides.
#[derive(Args, Debug, Clone)]
pub struct PresetArgs {
    /// A shipped preset's name (see `pendulab presets`) or a TOML file.
    pub preset: String,
    /// Override a field by its dotted TOML path, e.g. `--set plant.m2=1.7`.
    #[arg(long = "set", value_name = "KEY=VALUE", long_help = set_help())]
    pub sets: Vec<String>,
}

/// `--set`'s long help: the plant's fields by machine, then every setting of
/// `[controller]` and `[simulation]` from their one description.
fn set_help() -> String {
    let machines: Vec<String> = MACHINES
        .iter()
        .map(|m| {
            let fields: Vec<&str> = m.plant_fields().iter().map(|p| p.name).collect();
            format!("  {}: plant.{}", m.id, fields.join(", plant."))
        })
        .collect();
    format!(
        "Override a field by its dotted TOML path, e.g. `--set plant.m2=1.7` (repeat for \
         several). The plant's fields are its machine's (also `model.<parameter>`, the \
         controller's own value, and `initial.<state>`):\n{}\n\nThe controller's and the \
         simulation's fields:\n{}",
        machines.join("\n"),
        pendulab_core::preset::settings::help()
    )
}

impl PresetArgs {
    /// Load the preset with its overrides and `extra` ones, validated.
    pub fn load(&self, extra: &[String]) -> anyhow::Result<Preset> {
        let mut sets = self.sets.clone();
        sets.extend_from_slice(extra);
        pendulab_lab::input::load_preset(&self.preset, &sets)
    }
}

/// How long a run is and where its files go (`run`, `compare`, `pil`).
#[derive(Args, Debug, Clone)]
pub struct RunOutput {
    /// Simulated duration in seconds (overrides simulation.duration).
    #[arg(long, value_name = "SECONDS", allow_hyphen_values = true)]
    pub duration: Option<String>,
    /// Output folder.
    #[arg(long, default_value = "out", value_name = "DIR")]
    pub out: std::path::PathBuf,
    /// Write decision times as 0 so repeated runs give byte-identical files.
    #[arg(long)]
    pub no_timing: bool,
}

impl RunOutput {
    /// The overrides `--duration` stands for (validated).
    pub fn sets(&self) -> anyhow::Result<Vec<String>> {
        let mut extra = Vec::new();
        if let Some(d) = &self.duration {
            let d = pendulab_lab::input::parse_positive("--duration", d)?;
            extra.push(format!("simulation.duration={d:?}"));
        }
        Ok(extra)
    }
}

/// A second controller beside the preset's (the app's *Compare with...*).
#[derive(Args, Debug, Clone, Default)]
pub struct WithArg {
    /// Run a second controller beside the preset's, as the app's Compare with... does:
    /// overrides of `controller.*` or `model.*`, comma-separated, e.g. `--with controller.kind=lqr`.
    #[arg(long = "with", value_name = "KEY=VALUE[,KEY=VALUE]")]
    pub with: Option<String>,
}

impl WithArg {
    /// Start the comparison in `app`, if one was asked for.
    pub fn apply(&self, app: &mut crate::app::PendulabApp) -> anyhow::Result<()> {
        if let Some(spec) = &self.with {
            let overrides = pendulab_core::preset::split_list(spec);
            app.compare_with(&overrides).map_err(|e| {
                pendulab_lab::input::BadInput(format!("--with {}: {e}", escape(spec)))
            })?;
        }
        Ok(())
    }
}

/// `pendulab presets`: the shipped presets grouped by machine.
fn presets() {
    for m in MACHINES {
        println!("{} ({}):", m.id, m.name);
        for p in SHIPPED {
            let preset = Preset::from_toml(p.text, p.name, &[]).expect("shipped presets are valid");
            if preset.machine.id == m.id {
                println!("  {:<28} {}", p.name, escape(&preset.name));
            }
        }
    }
}

/// The command named on the command line (`run`, `analyze basin`), for the help hint.
fn command_words(args: &[String]) -> Option<String> {
    let first = args.get(1)?;
    let known = [
        "app",
        "run",
        "screenshot",
        "record",
        "compare",
        "analyze",
        "link",
        "lesson",
        "presets",
    ];
    if !known.contains(&first.as_str()) {
        return None;
    }
    if first == "analyze" {
        if let Some(kind) = args.get(2).filter(|k| !k.starts_with('-')) {
            return Some(format!("analyze {kind}"));
        }
    }
    Some(first.clone())
}

/// Keep large blocks in the heap instead of mapping and unmapping them: the window's
/// renderer and the simulation's batches allocate megabytes every frame, and glibc's
/// default (a fresh `mmap`, zeroed by the kernel, for each) was measured to spend a
/// third of the UI thread in page faults under a software rasteriser.
fn tune_allocator() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: mallopt only sets allocator parameters; called before any other thread.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, 64 << 20);
        libc::mallopt(libc::M_TRIM_THRESHOLD, 256 << 20);
    }
}

/// SIGINT and SIGTERM: this process's temporary files are removed, one line says what
/// was written, and the process exits with status 130. Only the binary installs it.
fn install_interrupt_handler() {
    let _ = ctrlc::set_handler(|| {
        pendulab_lab::output::atomic::on_interrupt(|line| {
            eprintln!("{line}");
            std::process::exit(i32::from(args::EXIT_INTERRUPTED));
        });
    });
}

/// Entry point of the binary.
pub fn main() -> ExitCode {
    // Before any thread: the renderer's runtime folder, if the session has none, and
    // the allocator's thresholds.
    crate::render::ensure_runtime_dir();
    tune_allocator();
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(
                e.kind(),
                ErrorKind::DisplayHelp
                    | ErrorKind::DisplayVersion
                    | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
            ) {
                let _ = e.print();
                return ExitCode::from(if e.use_stderr() { 2 } else { 0 });
            }
            let args: Vec<String> = std::env::args().collect();
            let command = command_words(&args);
            eprintln!("error: {}", args::clap_line(&e, command.as_deref()));
            return ExitCode::from(args::EXIT_BAD_INPUT);
        }
    };
    // SIGINT and SIGTERM end every command the same way: temporary files removed, one
    // line, exit status 130 (the app's window included, when started from a terminal).
    install_interrupt_handler();
    let result = match cli.command {
        None => crate::app::run_native(crate::app::Launch::default()),
        Some(Command::App(args)) => app::run(args),
        Some(Command::Run(args)) => run::run(args),
        Some(Command::Screenshot(args)) => screenshot::run(args),
        Some(Command::Record(args)) => record::run(args),
        Some(Command::Analyze(args)) => analyze::run(args),
        Some(Command::Compare(args)) => compare::run(args),
        Some(Command::Link(args)) => link::run(args),
        Some(Command::Lesson(args)) => lesson::run(args),
        Some(Command::Inspect(args)) => inspect::run(args),
        Some(Command::Merge(args)) => merge::run(args),
        #[cfg(unix)]
        Some(Command::Pil(args)) => pil::run(args),
        Some(Command::Presets) => {
            presets();
            Ok(())
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", escape(&pendulab_lab::input::message(&e)));
            ExitCode::from(exit_code(&e))
        }
    }
}
