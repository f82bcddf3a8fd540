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
    sim.run_to_end(&mut rec, |_| {});
    println!("k      t        s         s'        theta       theta'      p1        cost      it  |eta-eta_f|_Q");
    for p in &rec.section {
        let d = p.decision;
        println!(
            "{:3} {:6.2} {:9.5} {:9.5} {:11.3e} {:11.3e} {:9.5} {:9.2e} {:3} {:9.2e}",
            p.k,
            p.t,
            p.state[0],
            p.state[1],
            p.state[2],
            p.state[3],
            d.map_or(0.0, |d| d.p[0]),
            d.map_or(0.0, |d| d.cost),
            d.map_or(0, |d| d.iterations),
            p.eta_error_q
        );
    }
    let s = Summary::new(&sim, &rec, preset.simulation.tolerance);
    println!("{s:?}");
}
