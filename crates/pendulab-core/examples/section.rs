//! Run a shipped preset (or a file) and print its Poincare section.
//!
//! `cargo run -p pendulab-core --example section -- ecp505-stabilize [KEY=VALUE ...]`

use pendulab_core::preset::Preset;
use pendulab_core::simulation::{Records, Summary};

fn main() {
    let mut args = std::env::args().skip(1);
    let name = args.next().unwrap_or_else(|| "ecp505-stabilize".into());
    let sets: Vec<String> = args.collect();
    let preset = match Preset::load(&name, &sets) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(2);
        }
    };
    let mut sim = preset.build();
    let mut rec = Records::default();
    sim.run_to_end(&mut rec, |_| true);
    let names = preset.machine.state_names();
    println!(
        "  k      t  {}  p  cost  predictions  max|u|_pred  |eta-eta_f|_Q",
        names.join("  ")
    );
    for p in &rec.section {
        let d = p.decision;
        let x: Vec<String> = p.state.as_slice()[..names.len()]
            .iter()
            .map(|v| format!("{v:+.3e}"))
            .collect();
        let ps: Vec<String> = d
            .map(|d| {
                d.p[..d.n_params]
                    .iter()
                    .map(|v| format!("{v:+.4}"))
                    .collect()
            })
            .unwrap_or_default();
        println!(
            "{:3} {:6.2}  {}  [{}]  {:8.2e}  {:2}  {:8.3}  {:9.2e}",
            p.k,
            p.t,
            x.join(" "),
            ps.join(" "),
            d.map_or(0.0, |d| d.cost),
            d.map_or(0, |d| d.evaluations),
            d.map_or(0.0, |d| d.max_abs_input_pred),
            p.eta_error_q
        );
    }
    let s = Summary::new(&sim, preset.simulation.tolerance);
    println!("{s:?}");
}
