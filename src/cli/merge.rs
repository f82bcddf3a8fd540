//! `pendulab merge`: the partial result sets of `pendulab analyze ... --shard I/N`
//! combined into exactly the files an unsharded run writes. The parts' cases are
//! replayed through the same study, which then computes nothing new.

use super::analyze::{compute, AnalyzeKind};
use crate::study_plot::write_result;
use anyhow::Result;
use clap::{Args, Parser};
use pendulab_core::analysis::{self, Progress, Sharding};
use pendulab_lab::input::{escape, BadInput};
use std::path::{Path, PathBuf};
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

/// One part as read from its folder.
struct Part {
    dir: PathBuf,
    study: String,
    index: usize,
    count: usize,
    words: Vec<String>,
    preset: String,
    batches: Vec<analysis::ShardBatch>,
}

fn read_part(dir: &Path) -> Result<Part> {
    let not = |why: String| {
        BadInput(format!(
            "{}: not a part of pendulab analyze --shard ({why})",
            dir.display()
        ))
    };
    let text = std::fs::read_to_string(dir.join("part.json"))
        .map_err(|e| not(format!("part.json: {e}")))?;
    let v: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| not(format!("part.json: {e}")))?;
    let field = |k: &str| {
        v.get(k)
            .ok_or_else(|| not(format!("part.json has no `{k}`")))
    };
    let count = |k: &str| -> Result<usize> {
        Ok(field(k)?
            .as_u64()
            .ok_or_else(|| not(format!("`{k}` is not a count")))? as usize)
    };
    let text_of = |k: &str| -> Result<String> {
        Ok(field(k)?
            .as_str()
            .ok_or_else(|| not(format!("`{k}` is not text")))?
            .to_string())
    };
    let words = field("words")?
        .as_array()
        .ok_or_else(|| not("`words` is not a list".into()))?
        .iter()
        .map(|w| w.as_str().map(String::from))
        .collect::<Option<Vec<_>>>()
        .ok_or_else(|| not("`words` is not a list of words".into()))?;
    let bytes = std::fs::read(dir.join("cases.bin")).map_err(|e| not(format!("cases.bin: {e}")))?;
    let batches = Sharding::decode(&bytes).map_err(|e| not(format!("cases.bin: {e}")))?;
    Ok(Part {
        dir: dir.to_path_buf(),
        study: text_of("study")?,
        index: count("part")?,
        count: count("parts")?,
        words,
        preset: text_of("preset")?,
        batches,
    })
}

/// `pendulab merge`.
pub fn run(args: MergeArgs) -> Result<()> {
    pendulab_lab::output::atomic::check_result_dir(&args.out)?;
    let mut parts = args
        .parts
        .iter()
        .map(|d| read_part(d))
        .collect::<Result<Vec<_>>>()?;
    let first = &parts[0];
    for p in &parts[1..] {
        let what = if p.study != first.study {
            Some(format!("a {} study, not {}", p.study, first.study))
        } else if p.words != first.words {
            Some(format!(
                "other settings: `{}` against `{}`",
                p.words.join(" "),
                first.words.join(" ")
            ))
        } else if p.preset != first.preset {
            Some("another preset (its settings differ)".into())
        } else if p.count != first.count {
            Some(format!("one of {} parts, not of {}", p.count, first.count))
        } else {
            None
        };
        if let Some(what) = what {
            return Err(BadInput(format!(
                "{} is not a part of the same study as {}: {what}",
                p.dir.display(),
                first.dir.display()
            ))
            .into());
        }
    }
    let n = first.count;
    parts.sort_by_key(|p| p.index);
    for w in parts.windows(2) {
        if w[0].index == w[1].index {
            return Err(BadInput(format!(
                "part {}/{n} is given twice: {} and {}",
                w[0].index,
                w[0].dir.display(),
                w[1].dir.display()
            ))
            .into());
        }
    }
    let missing: Vec<String> = (1..=n)
        .filter(|i| !parts.iter().any(|p| p.index == *i))
        .map(|i| format!("{i}/{n}"))
        .collect();
    if !missing.is_empty() {
        return Err(BadInput(format!(
            "missing part{} {} of the {} study ({} of {n} given)",
            if missing.len() > 1 { "s" } else { "" },
            missing.join(", "),
            parts[0].study,
            parts.len()
        ))
        .into());
    }
    let lists: Vec<Vec<analysis::ShardBatch>> = parts.iter().map(|p| p.batches.clone()).collect();
    let merged = Sharding::merge(&lists)
        .map_err(|e| BadInput(format!("the parts do not fit together: {e}")))?;

    // The study again, on the parts' preset exactly as they read it.
    let preset =
        pendulab_core::preset::Preset::from_toml(&parts[0].preset, "the parts' preset", &[])
            .map_err(|e| BadInput(format!("the parts' preset no longer reads: {e}")))?;
    let mut words = vec!["pendulab".to_string(), "analyze".into()];
    words.extend(parts[0].words.iter().cloned());
    words.push("--out".into());
    words.push(args.out.display().to_string());
    let cli = super::Cli::try_parse_from(&words).map_err(|e| {
        BadInput(format!(
            "the parts' command line `{}` no longer reads: {}",
            escape(&parts[0].words.join(" ")),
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
