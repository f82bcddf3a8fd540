//! Writing results: sets of files that are whole or untouched ([`atomic`]), and the
//! files of a run ([`run_files`]). The commands and the app both write through here.

pub mod atomic;
pub mod run_files;

pub use atomic::{write_atomic, ResultSet};
pub use run_files::{section_header, summary_json, trajectory_header, OutputOptions};
