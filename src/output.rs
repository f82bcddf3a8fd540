//! Writing run results: `trajectory.csv`, `section.csv` and `summary.json`, each whole
//! or not at all (written to a temporary file in the same folder, then renamed).

use anyhow::{Context, Result};
use pendulab_core::simulation::{Records, Summary};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Options for the files written.
#[derive(Clone, Copy, Debug, Default)]
pub struct OutputOptions {
    /// Write decision wall times as 0 so that repeated runs give byte-identical files.
    pub no_timing: bool,
}

/// Header of `trajectory.csv`.
pub const TRAJECTORY_HEADER: &str = "t,s,s_dot,theta,theta_dot,force,s_ref,torque";

/// `trajectory.csv` as text.
pub fn trajectory_csv(records: &Records) -> Vec<u8> {
    let mut out = Vec::with_capacity(records.trajectory.len() * 96);
    writeln!(out, "{TRAJECTORY_HEADER}").expect("writing to memory");
    for r in &records.trajectory {
        let x = r.state;
        writeln!(
            out,
            "{},{},{},{},{},{},{},{}",
            r.t, x[0], x[1], x[2], x[3], r.force, r.s_ref, r.torque
        )
        .expect("writing to memory");
    }
    out
}

/// `section.csv` as text, with `n_params` parameter columns.
pub fn section_csv(records: &Records, n_params: usize, opts: OutputOptions) -> Vec<u8> {
    let mut out = Vec::with_capacity(records.section.len() * 160);
    let params: Vec<String> = (1..=n_params).map(|i| format!("p{i}")).collect();
    writeln!(
        out,
        "k,t,s,s_dot,theta,theta_dot,{},cost,iterations,solve_us,evaluations,target,eta_error_q",
        params.join(",")
    )
    .expect("writing to memory");
    for p in &records.section {
        let x = p.state;
        write!(out, "{},{},{},{},{},{}", p.k, p.t, x[0], x[1], x[2], x[3]).expect("memory");
        let d = p.decision;
        for i in 0..n_params {
            write!(out, ",{}", d.map_or(0.0, |d| d.p[i])).expect("memory");
        }
        let solve_us = if opts.no_timing {
            0.0
        } else {
            d.map_or(0.0, |d| d.solve_us)
        };
        writeln!(
            out,
            ",{},{},{},{},{},{}",
            d.map_or(0.0, |d| d.cost),
            d.map_or(0, |d| d.iterations),
            solve_us,
            d.map_or(0, |d| d.evaluations),
            d.map_or(0, |d| d.target),
            p.eta_error_q
        )
        .expect("memory");
    }
    out
}

/// `summary.json` as text.
pub fn summary_json(summary: &Summary, preset_name: &str, opts: OutputOptions) -> Vec<u8> {
    let mut s = summary.clone();
    if opts.no_timing {
        s.decision_us_median = 0.0;
        s.decision_us_max = 0.0;
    }
    let mut v = serde_json::to_value(&s).expect("a summary serialises");
    v["preset"] = serde_json::Value::String(preset_name.to_string());
    let mut text = serde_json::to_vec_pretty(&v).expect("a summary serialises");
    text.push(b'\n');
    text
}

/// Make sure `dir` exists and can take files; nothing is left behind by the check.
pub fn prepare_dir(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir)
        .with_context(|| format!("cannot create the output folder {}", dir.display()))?;
    let probe = dir.join(format!(".pendulab-probe-{}", std::process::id()));
    std::fs::write(&probe, b"")
        .with_context(|| format!("cannot write into the output folder {}", dir.display()))?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}

/// Write several files into `dir`: all to temporary names first, then renamed, so a
/// failure leaves no half-written file (and no new file at all if any write fails).
pub fn write_all_atomic(dir: &Path, files: &[(&str, Vec<u8>)]) -> Result<()> {
    let mut temps: Vec<(PathBuf, PathBuf)> = Vec::new();
    let cleanup = |temps: &[(PathBuf, PathBuf)]| {
        for (t, _) in temps {
            let _ = std::fs::remove_file(t);
        }
    };
    for (name, bytes) in files {
        let target = dir.join(name);
        let temp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
        let res = (|| -> std::io::Result<()> {
            let mut f = std::fs::File::create(&temp)?;
            f.write_all(bytes)?;
            f.sync_all()
        })();
        temps.push((temp, target.clone()));
        if let Err(e) = res {
            cleanup(&temps);
            return Err(e).with_context(|| format!("cannot write {}", target.display()));
        }
    }
    for (temp, target) in &temps {
        std::fs::rename(temp, target)
            .with_context(|| format!("cannot write {}", target.display()))?;
    }
    Ok(())
}

/// Write one file atomically (temporary file in the same folder, then rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .context("the path has no file name")?
        .to_string_lossy()
        .to_string();
    write_all_atomic(dir, &[(&name, bytes.to_vec())])
}
