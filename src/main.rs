//! The `pendulab` binary: the desktop app with no arguments, the CLI otherwise.

fn main() -> std::process::ExitCode {
    pendulab::cli::main()
}
