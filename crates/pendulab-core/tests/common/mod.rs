//! Helpers shared by the NMPC's test files (each uses only some of them).
#![allow(dead_code)]

use pendulab_core::control::{Nmpc, NmpcConfig, Target};
use pendulab_core::family::HermiteBump;
use pendulab_core::model::{Ecp505, State};

/// The nominal ECP 505's NMPC under `config`, with `hermite-bump` of `config.n_params`.
pub fn ecp505_nmpc(config: NmpcConfig) -> Nmpc<Ecp505> {
    let family = HermiteBump::new(config.n_params).expect("n_params in 1..=4");
    Nmpc::new(Ecp505::nominal(), Box::new(family), config)
}

/// The least cost towards the origin over an `n x n` grid of the `np = 2` box.
pub fn box_grid_min_np2(ctl: &Nmpc<Ecp505>, x: &State, n: usize) -> f64 {
    let bound = ctl.config.p_bound;
    let at = |i: usize| -bound + 2.0 * bound * i as f64 / (n - 1) as f64;
    let mut grid_min = f64::INFINITY;
    for i in 0..n {
        for j in 0..n {
            grid_min = grid_min.min(ctl.predict(x, &Target::ORIGIN, &[at(i), at(j)]).cost);
        }
    }
    grid_min
}

/// A shipped preset (or file) with `--set` overrides, as a test names it.
pub fn try_load(
    name: &str,
    sets: &[&str],
) -> Result<pendulab_core::Preset, pendulab_core::PresetError> {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    pendulab_core::Preset::load(name, &sets)
}

/// [`try_load`] of a preset the test knows is valid.
pub fn load(name: &str, sets: &[&str]) -> pendulab_core::Preset {
    try_load(name, sets).unwrap_or_else(|e| panic!("{name} {sets:?}: {e}"))
}

/// The preset run to its end: its simulation and every record.
pub fn run(
    name: &str,
    sets: &[&str],
) -> (
    pendulab_core::Preset,
    pendulab_core::Simulation,
    pendulab_core::Records,
) {
    let preset = load(name, sets);
    let mut sim = preset.build();
    let mut rec = pendulab_core::Records::default();
    sim.run_to_end(&mut rec, |_| true);
    (preset, sim, rec)
}

/// A study's progress that nobody watches and nothing cancels.
pub struct Quiet {
    /// Never set.
    pub cancel: std::sync::atomic::AtomicBool,
}

impl Quiet {
    /// Not cancelled.
    pub fn new() -> Self {
        Self {
            cancel: std::sync::atomic::AtomicBool::new(false),
        }
    }

    /// The progress a study is given.
    pub fn progress(&self) -> pendulab_core::analysis::Progress<'_> {
        pendulab_core::analysis::Progress {
            cancel: &self.cancel,
            report: &|_, _| {},
            slices: None,
            shard: None,
        }
    }
}

/// Every machine's default preset (its `-stabilize` one), one per machine of the
/// catalogue.
pub fn stabilize_presets() -> Vec<&'static str> {
    pendulab_core::machine::MACHINES
        .iter()
        .map(|m| m.default_preset)
        .collect()
}
