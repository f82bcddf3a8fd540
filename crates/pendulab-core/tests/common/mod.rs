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
