//! The command line's own edges: its exit statuses, the value parsers of its flags and
//! clap's errors as one line. (The library's errors are typed; only the binary turns
//! them into exit statuses.)

use pendulab_lab::input::{escape, BadInput, Interrupted, IoFailure};

/// Exit status for bad input and I/O failures (as clap uses for bad arguments).
pub const EXIT_BAD_INPUT: u8 = 2;
/// Exit status after SIGINT/SIGTERM (128 + SIGINT).
pub const EXIT_INTERRUPTED: u8 = 130;

/// The exit status for an error: 2 for input and I/O, 130 when interrupted, 1 else.
pub fn exit_code(e: &anyhow::Error) -> u8 {
    if e.downcast_ref::<Interrupted>().is_some() {
        EXIT_INTERRUPTED
    } else if e.downcast_ref::<BadInput>().is_some()
        || e.downcast_ref::<pendulab_core::PresetError>().is_some()
        || e.downcast_ref::<IoFailure>().is_some()
        || e.downcast_ref::<pendulab_core::analysis::AnalysisError>()
            .is_some()
    {
        EXIT_BAD_INPUT
    } else {
        1
    }
}

/// A count given on the command line (`--radii 8`): a whole number, 0 or more; the
/// study then checks its own range.
pub fn count(text: &str) -> std::result::Result<usize, String> {
    text.trim()
        .parse::<usize>()
        .map_err(|_| "not a whole number (a count: 0, 1, 2, ...)".to_string())
}

/// A seed given on the command line: a whole number from 0 to 2^64 - 1.
pub fn seed(text: &str) -> std::result::Result<u64, String> {
    text.trim()
        .parse::<u64>()
        .map_err(|_| "not a seed (a whole number from 0 to 18446744073709551615)".to_string())
}

/// A clap error as one line naming the option, the value and what is wrong (clap's own
/// message is several lines of usage).
pub fn clap_line(e: &clap::Error, command: Option<&str>) -> String {
    use clap::error::{ContextKind, ContextValue, ErrorKind};
    let ctx = |k: ContextKind| match e.get(k) {
        Some(ContextValue::String(s)) => Some(s.clone()),
        Some(ContextValue::Strings(v)) => Some(v.join(", ")),
        _ => None,
    };
    let help = command.map_or("pendulab --help".to_string(), |c| {
        format!("pendulab {c} --help")
    });
    let arg = ctx(ContextKind::InvalidArg).unwrap_or_default();
    // The option's name without clap's placeholder (`--out <DIR>` -> `--out`).
    let name = arg.split_whitespace().next().unwrap_or("").to_string();
    let value = ctx(ContextKind::InvalidValue).unwrap_or_default();
    let text = match e.kind() {
        ErrorKind::MissingRequiredArgument => format!("missing {arg} (see `{help}`)"),
        ErrorKind::ValueValidation | ErrorKind::InvalidValue => {
            let why = std::error::Error::source(e)
                .map(|s| s.to_string())
                .or_else(|| ctx(ContextKind::ValidValue).map(|v| format!("must be one of {v}")))
                .unwrap_or_else(|| "not a valid value".into());
            if value.is_empty() {
                format!("{name}: a value is needed (see `{help}`)")
            } else {
                format!("{name} {}: {why}", escape(&value))
            }
        }
        ErrorKind::UnknownArgument => {
            let hint = ctx(ContextKind::SuggestedArg)
                .map_or(String::new(), |s| format!(" (did you mean {s}?)"));
            format!("unexpected argument {}{hint} (see `{help}`)", escape(&arg))
        }
        ErrorKind::InvalidSubcommand => {
            let hint = ctx(ContextKind::SuggestedSubcommand)
                .map_or(String::new(), |s| format!(" (did you mean {s}?)"));
            let what = ctx(ContextKind::InvalidSubcommand).unwrap_or_default();
            format!("unknown command {}{hint} (see `{help}`)", escape(&what))
        }
        _ => {
            let rendered = e.render().to_string();
            let first = rendered
                .lines()
                .find(|l| !l.trim().is_empty())
                .unwrap_or("bad arguments")
                .trim_start_matches("error: ")
                .to_string();
            format!("{first} (see `{help}`)")
        }
    };
    text
}
