//! Every run file of every shipped preset is what it was before the app and the library
//! were redesigned: `tests/run_files.hashes` holds the size and FNV-1a of each
//! `trajectory.csv`, `section.csv` and `summary.json` of `pendulab run PRESET
//! --no-timing`, made with the binary of main before the redesign (by an independent
//! implementation of the hash) and made again only where numbers were meant to change
//! (issue 30: the swing-up's energy through `libm`; the tracking law's reference from the
//! interval's polynomial, which moves every NMPC run in its last digits; every machine's
//! sines and cosines carried along its integrations and to the state half a step ahead,
//! `model::Trig`, which moves the six machines besides the ECP 505 by at most 4e-10 in
//! their 3 s runs; the 3 x 3 solve by LDL^T instead of a pivoted LU, which moves the
//! double cart-pole's presets by at most 4.3e-10 N of their 80 N; the Furuta pendulum's,
//! the pendubot's and the double cart-pole's PFL Jacobians in closed form, by at most
//! 1.1e-11 and 3.8e-10 N; the double cart-pole's closed form with each product formed
//! once, by at most 4.0e-10 N; the sensitivities of its `np = 4` predictions in single
//! precision, by at most 1.5e-3 N of its 98 N, its status, convergence, settling time
//! and decisions the same). A change of numbers fails here, naming the file.

mod common;

use common::{fnv1a64, pendulab};
use pendulab_core::preset::SHIPPED;
use std::collections::BTreeMap;

#[test]
fn every_shipped_presets_run_files_are_unchanged() {
    let text = include_str!("run_files.hashes");
    let mut want: BTreeMap<(String, String), (usize, String)> = BTreeMap::new();
    for line in text.lines() {
        let f: Vec<&str> = line.split_whitespace().collect();
        want.insert(
            (f[0].to_string(), f[1].to_string()),
            (f[2].parse().unwrap(), f[3].to_string()),
        );
    }
    let named: std::collections::BTreeSet<&str> = want.keys().map(|(p, _)| p.as_str()).collect();
    for p in SHIPPED {
        assert!(
            named.contains(p.name),
            "{} has no recorded hashes: a new preset adds its line to tests/run_files.hashes",
            p.name
        );
    }
    let tmp = tempfile::tempdir().unwrap();
    let mut changed = Vec::new();
    for p in &named {
        let out = tmp.path().join(p);
        let o = pendulab(&["run", p, "--no-timing", "--out", out.to_str().unwrap()]);
        assert!(o.status.success(), "{p}: {}", common::stderr(&o));
        for file in ["trajectory.csv", "section.csv", "summary.json"] {
            let bytes = std::fs::read(out.join(file)).unwrap();
            let (len, hash) = &want[&(p.to_string(), file.to_string())];
            let got = format!("{:016x}", fnv1a64(&bytes));
            if bytes.len() != *len || &got != hash {
                changed.push(format!(
                    "{p}/{file}: {} bytes {got}, was {len} bytes {hash}",
                    bytes.len()
                ));
            }
        }
    }
    assert!(changed.is_empty(), "changed: {changed:#?}");
}
