//! A study's parts on disk (`pendulab analyze ... --shard I/N`): `part.json` (the study,
//! its command line, its preset, which part) and `cases.bin` (its cases' exact results),
//! bound together by a checksum over both. Reading trusts nothing: each file must be a
//! regular file of bounded size (checked before it is opened), every field is checked
//! before anything is allocated from it, and a part whose files were changed, mixed or
//! written by another format is refused with one line.

use crate::input::BadInput;
use crate::output::ResultSet;
use anyhow::Result;
use pendulab_core::analysis::{ShardBatch, Sharding};
use serde_json::Value;
use std::io::Read;
use std::path::{Path, PathBuf};

/// The format of a part's files (1 had no checksum).
pub const FORMAT: u64 = 2;
/// Most parts a study is split into (as `--shard` takes).
pub const MAX_PARTS: usize = 10_000;
/// Largest `part.json` read (a preset is at most 1 MiB).
pub const MAX_PART_JSON: u64 = 4 << 20;
/// Largest `cases.bin` read.
pub const MAX_CASES_BIN: u64 = 1 << 30;

/// One part, as written and as read.
#[derive(Clone, Debug, PartialEq)]
pub struct Part {
    /// The study's name on the command line (`basin`).
    pub study: String,
    /// Which part, 1 to `parts`.
    pub part: usize,
    /// Of how many.
    pub parts: usize,
    /// The command line's words after `analyze`, without `--shard` and `--out`.
    pub words: Vec<String>,
    /// The preset the study ran on, as TOML.
    pub preset: String,
    /// The cases computed here, batch by batch.
    pub batches: Vec<ShardBatch>,
}

/// FNV-1a (64 bits) of what a part's two files say: a changed byte of either, or
/// `cases.bin` moved under another `part.json`, no longer matches.
fn checksum(part: &Part, cases: &[u8]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |bytes: &[u8]| {
        for b in bytes.iter().chain(&[0xff]) {
            h ^= u64::from(*b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    };
    eat(part.study.as_bytes());
    eat(&(part.part as u64).to_le_bytes());
    eat(&(part.parts as u64).to_le_bytes());
    for w in &part.words {
        eat(w.as_bytes());
    }
    eat(part.preset.as_bytes());
    eat(cases);
    format!("{h:016x}")
}

impl Part {
    /// Cases held, over every batch.
    pub fn cases(&self) -> usize {
        self.batches.iter().map(|b| b.cases.len()).sum()
    }

    /// Write the part into `dir` (its two files, committed together).
    pub fn write(&self, dir: &Path) -> Result<()> {
        let cases = Sharding::encode(&self.batches);
        let v = serde_json::json!({
            "pendulab_part": FORMAT,
            "study": self.study,
            "part": self.part,
            "parts": self.parts,
            "words": self.words,
            "preset": self.preset,
            "cases": self.cases(),
            "checksum": checksum(self, &cases),
        });
        let mut json = serde_json::to_vec_pretty(&v)?;
        json.push(b'\n');
        let mut set = ResultSet::new(dir)?;
        set.write("part.json", &json)?;
        set.write("cases.bin", &cases)?;
        set.commit()
    }

    /// Read the part in `dir`, refusing anything that is not one whole part.
    pub fn read(dir: &Path) -> Result<Self> {
        let not = |why: String| {
            BadInput(format!(
                "{}: not a part of pendulab analyze --shard ({why})",
                crate::input::shown_path(dir)
            ))
        };
        let json = read_bounded(&dir.join("part.json"), MAX_PART_JSON)
            .map_err(|why| not(format!("part.json {why}")))?;
        let v: Value =
            serde_json::from_slice(&json).map_err(|_| not("part.json is not JSON".into()))?;
        let field = |k: &str| {
            v.get(k)
                .ok_or_else(|| not(format!("part.json has no `{k}`")))
        };
        let count = |k: &str, hi: usize| -> Result<usize> {
            match field(k)?.as_u64() {
                Some(n) if (1..=hi as u64).contains(&n) => Ok(n as usize),
                _ => Err(not(format!("`{k}` is not a count from 1 to {hi}")).into()),
            }
        };
        let text = |k: &str| -> Result<String> {
            Ok(field(k)?
                .as_str()
                .ok_or_else(|| not(format!("`{k}` is not text")))?
                .to_string())
        };
        match field("pendulab_part")?.as_u64() {
            Some(FORMAT) => {}
            Some(f) if f < FORMAT => {
                return Err(not(format!(
                    "format {f}, written by an older pendulab: compute the part again"
                ))
                .into())
            }
            _ => return Err(not(format!("not format {FORMAT}")).into()),
        }
        let parts = count("parts", MAX_PARTS)?;
        let part = count("part", parts)?;
        let words: Vec<String> = field("words")?
            .as_array()
            .and_then(|a| a.iter().map(|w| w.as_str().map(String::from)).collect())
            .ok_or_else(|| not("`words` is not a list of words".into()))?;
        let study = text("study")?;
        if words.first() != Some(&study) {
            return Err(not(format!(
                "`study` is {study:?} but its command line is another"
            ))
            .into());
        }
        let sum = text("checksum")?;
        let cases = read_bounded(&dir.join("cases.bin"), MAX_CASES_BIN)
            .map_err(|why| not(format!("cases.bin {why}")))?;
        let mut p = Part {
            study,
            part,
            parts,
            words,
            preset: text("preset")?,
            batches: Vec::new(),
        };
        if checksum(&p, &cases) != sum {
            return Err(not(
                "its files do not match their checksum: changed, or from different parts".into(),
            )
            .into());
        }
        p.batches = Sharding::decode(&cases).map_err(|e| not(format!("cases.bin: {e}")))?;
        if field("cases")?.as_u64() != Some(p.cases() as u64) {
            return Err(not("`cases` is not the number of cases in cases.bin".into()).into());
        }
        Ok(p)
    }
}

/// The bytes of `path`, a regular file of at most `max` bytes: checked before it is
/// opened (a FIFO would block, a device never end) and again once open.
pub fn read_bounded(path: &Path, max: u64) -> std::result::Result<Vec<u8>, String> {
    let meta = std::fs::metadata(path).map_err(|e| format!("cannot be read: {e}"))?;
    if !meta.is_file() {
        return Err("is not a regular file".into());
    }
    if meta.len() > max {
        return Err(format!(
            "is {} bytes, more than a part's file can be ({max})",
            meta.len()
        ));
    }
    let file = std::fs::File::open(path).map_err(|e| format!("cannot be read: {e}"))?;
    let opened = file
        .metadata()
        .map_err(|e| format!("cannot be read: {e}"))?;
    if !opened.is_file() {
        return Err("is not a regular file".into());
    }
    let mut bytes = Vec::with_capacity(opened.len().min(max) as usize);
    file.take(max + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| format!("cannot be read: {e}"))?;
    if bytes.len() as u64 > max {
        return Err(format!("grew past {max} bytes while it was read"));
    }
    Ok(bytes)
}

/// Is `out` one of `parts`, or a folder holding one of them (a merge there would
/// replace a part with the merged study)?
pub fn out_holds_a_part(out: &Path, parts: &[PathBuf]) -> Option<PathBuf> {
    let canon = |p: &Path| std::fs::canonicalize(p).ok();
    let out = canon(out)?;
    parts
        .iter()
        .find(|p| canon(p).is_some_and(|p| p.starts_with(&out)))
        .cloned()
}
