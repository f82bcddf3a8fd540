//! `pendulab merge`: the partial result sets of `pendulab analyze ... --shard I/N`
//! combined into exactly the files an unsharded run writes. The parts' cases are
//! replayed through the same study, which then computes nothing new.

use super::analyze::{compute, AnalyzeKind};
use crate::study_plot::write_result;
use anyhow::Result;
use clap::{Args, Parser};
use pendulab_core::analysis::{self, Progress, Sharding};
use pendulab_lab::input::{shown, shown_path, BadInput};
use pendulab_lab::shards::Part;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

/// Arguments of `pendulab merge`.
#[derive(Args, Debug)]
pub struct MergeArgs {
    /// The parts' folders (from `pendulab analyze ... --shard I/N --out DIR`), in any order.
    #[arg(required = true, value_name = "DIR")]
    pub parts: Vec<PathBuf>,
    /// Output folder: the study's files, as an unsharded run writes them.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

/// `pendulab merge`.
pub fn run(args: MergeArgs) -> Result<()> {
    pendulab_lab::output::atomic::check_result_dir(&args.out)?;
    if let Some(p) = pendulab_lab::shards::out_holds_a_part(&args.out, &args.parts) {
        return Err(BadInput(format!(
            "--out {}: holds the part {}; merging there would replace it (give another folder)",
            shown_path(&args.out),
            shown_path(&p)
        ))
        .into());
    }
    let mut parts = args
        .parts
        .iter()
        .map(|d| Part::read(d).map(|p| (d.clone(), p)))
        .collect::<Result<Vec<_>>>()?;
    let (first_dir, first) = &parts[0];
    for (dir, p) in &parts[1..] {
        let what = if p.study != first.study {
            Some(format!("a {} study, not {}", p.study, first.study))
        } else if p.words != first.words {
            Some(format!(
                "other settings: `{}` against `{}`",
                shown(&p.words.join(" ")),
                shown(&first.words.join(" "))
            ))
        } else if p.preset != first.preset {
            Some("another preset (its settings differ)".into())
        } else if p.parts != first.parts {
            Some(format!("one of {} parts, not of {}", p.parts, first.parts))
        } else {
            None
        };
        if let Some(what) = what {
            return Err(BadInput(format!(
                "{} is not a part of the same study as {}: {what}",
                shown_path(dir),
                shown_path(first_dir)
            ))
            .into());
        }
    }
    let n = first.parts;
    parts.sort_by_key(|(_, p)| p.part);
    for w in parts.windows(2) {
        if w[0].1.part == w[1].1.part {
            return Err(BadInput(format!(
                "part {}/{n} is given twice: {} and {}",
                w[0].1.part,
                shown_path(&w[0].0),
                shown_path(&w[1].0)
            ))
            .into());
        }
    }
    if parts.len() != n {
        // The parts are distinct and each within 1..=n: some are missing.
        let missing: Vec<String> = (1..=n)
            .filter(|i| !parts.iter().any(|(_, p)| p.part == *i))
            .take(4)
            .map(|i| format!("{i}/{n}"))
            .collect();
        return Err(BadInput(format!(
            "missing part{} {}{} of the {} study ({} of {n} given)",
            if n - parts.len() > 1 { "s" } else { "" },
            missing.join(", "),
            if n - parts.len() > missing.len() {
                ", ..."
            } else {
                ""
            },
            parts[0].1.study,
            parts.len()
        ))
        .into());
    }
    let lists: Vec<Vec<analysis::ShardBatch>> =
        parts.iter().map(|(_, p)| p.batches.clone()).collect();
    let merged = Sharding::merge(&lists)
        .map_err(|e| BadInput(format!("the parts do not fit together: {e}")))?;

    // The study again, on the parts' preset exactly as they read it.
    let preset =
        pendulab_core::preset::Preset::from_toml(&parts[0].1.preset, "the parts' preset", &[])
            .map_err(|e| BadInput(format!("the parts' preset no longer reads: {e}")))?;
    let mut words = vec!["pendulab".to_string(), "analyze".into()];
    words.extend(parts[0].1.words.iter().cloned());
    words.push("--out".into());
    words.push(args.out.display().to_string());
    let cli = super::Cli::try_parse_from(&words).map_err(|e| {
        BadInput(format!(
            "the parts' command line `{}` no longer reads: {}",
            shown(&parts[0].1.words.join(" ")),
            super::args::clap_line(&e, Some("analyze"))
        ))
    })?;
    let Some(super::Command::Analyze(a)) = cli.command else {
        return Err(BadInput("the parts' command line is not an analysis".into()).into());
    };
    let kind: AnalyzeKind = a.kind;
    let replay = Sharding::replay(merged);
    let cancel = AtomicBool::new(false);
    let report = |_: usize, _: usize| {};
    let progress = Progress {
        cancel: &cancel,
        report: &report,
        slices: None,
        shard: Some(&replay),
    };
    let bar = indicatif::ProgressBar::hidden();
    let (result, machine, out) = compute(kind, &progress, &bar, Some(&preset))?;
    write_result(&result, machine, &out)?;
    eprintln!("{}: merged {n} parts into {}", result.kind(), out.display());
    Ok(())
}
