//! Result sets that are whole or untouched: every file of a set is written to a
//! temporary name in the target folder, then all are renamed together; if one rename
//! fails, the ones already made are undone and the old files restored, so a folder
//! never holds new and old results side by side. Temporary files are removed on every
//! failure, on SIGINT/SIGTERM, and (from earlier killed runs) when a folder is used.

use crate::input::{BadInput, IoFailure};
use anyhow::Result;
use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Mutex, Once};

/// Temporary files of this process, removed by the signal handler.
static TEMPS: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());
static SEQUENCE: AtomicU64 = AtomicU64::new(0);
static HANDLER: Once = Once::new();

/// Install the SIGINT/SIGTERM handler: it removes this process's temporary files and
/// exits with status 130. Idempotent.
pub fn install_interrupt_handler() {
    HANDLER.call_once(|| {
        let _ = ctrlc::set_handler(|| {
            // Holding the lock keeps a file from being created after the sweep.
            let temps = TEMPS.lock().unwrap_or_else(|e| e.into_inner());
            for t in temps.iter() {
                let _ = std::fs::remove_file(t);
            }
            eprintln!("interrupted: temporary files removed, nothing written");
            std::process::exit(crate::input::EXIT_INTERRUPTED as i32);
        });
    });
}

fn register(path: &Path) {
    TEMPS
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .push(path.to_path_buf());
}

fn unregister(path: &Path) {
    TEMPS
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .retain(|p| p != path);
}

/// Is process `pid` alive?
pub fn alive(pid: u32) -> bool {
    if pid == std::process::id() {
        return true;
    }
    #[cfg(unix)]
    {
        // Signal 0 checks existence; EPERM means it exists but is not ours.
        let r = unsafe { libc::kill(pid as libc::pid_t, 0) };
        r == 0 || std::io::Error::last_os_error().raw_os_error() == Some(libc::EPERM)
    }
    #[cfg(not(unix))]
    {
        true
    }
}

/// The process id in a temporary name `.NAME.tmp-PID[-N]` or `.NAME.bak-PID`.
fn temp_owner(name: &str) -> Option<u32> {
    if !name.starts_with('.') {
        return None;
    }
    let (_, rest) = name
        .rsplit_once(".tmp-")
        .or_else(|| name.rsplit_once(".bak-"))?;
    rest.split('-').next()?.parse().ok()
}

/// Remove temporary files that killed runs of pendulab left in `dir`; returns how many.
pub fn clean_stale(dir: &Path) -> usize {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return 0;
    };
    let mut n = 0;
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().to_string();
        if let Some(pid) = temp_owner(&name) {
            if !alive(pid) && e.path().is_file() && std::fs::remove_file(e.path()).is_ok() {
                n += 1;
            }
        }
    }
    n
}

/// Make sure `dir` exists and can take files; nothing is left behind by the check.
pub fn prepare_dir(dir: &Path) -> Result<()> {
    if dir.exists() && !dir.is_dir() {
        return Err(BadInput(format!("{}: exists and is not a folder", dir.display())).into());
    }
    refuse_missing_parent(dir)?;
    std::fs::create_dir_all(dir)
        .map_err(|e| IoFailure::new(dir, "cannot create the output folder", e))?;
    let probe = dir.join(format!(".pendulab-probe.tmp-{}", std::process::id()));
    std::fs::write(&probe, b"")
        .map_err(|e| IoFailure::new(dir, "cannot write into the output folder", e))?;
    let _ = std::fs::remove_file(&probe);
    clean_stale(dir);
    Ok(())
}

/// A set of files written together into one folder (names may have one subfolder,
/// `nmpc/summary.json`: a comparison's set).
pub struct ResultSet {
    dir: PathBuf,
    files: Vec<(String, PathBuf)>,
    committed: bool,
    /// Subfolders this set made (removed again if it is dropped uncommitted and they
    /// are empty).
    made: Vec<PathBuf>,
}

impl ResultSet {
    /// A set in `dir` (created if needed; stale temporary files there are removed).
    pub fn new(dir: &Path) -> Result<Self> {
        install_interrupt_handler();
        prepare_dir(dir)?;
        Ok(Self {
            dir: dir.to_path_buf(),
            files: Vec::new(),
            committed: false,
            made: Vec::new(),
        })
    }

    /// The temporary or backup name of `target` beside it.
    fn beside(target: &Path, tag: &str) -> PathBuf {
        let name = target
            .file_name()
            .map(|n| n.to_string_lossy().to_string())
            .unwrap_or_default();
        crate::input::parent_dir(target).join(format!(".{name}.{tag}"))
    }

    /// The final path of `name`.
    pub fn path(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    /// Open the temporary file that will become `name`.
    pub fn create(&mut self, name: &str) -> Result<File> {
        let seq = SEQUENCE.fetch_add(1, Ordering::Relaxed);
        let target = self.path(name);
        let parent = crate::input::parent_dir(&target).to_path_buf();
        if !parent.exists() {
            std::fs::create_dir_all(&parent)
                .map_err(|e| IoFailure::new(&parent, "cannot create the folder", e))?;
            self.made.push(parent);
        } else if parent != self.dir {
            clean_stale(&parent);
        }
        let temp = Self::beside(&target, &format!("tmp-{}-{seq}", std::process::id()));
        let mut temps = TEMPS.lock().unwrap_or_else(|e| e.into_inner());
        temps.push(temp.clone());
        let file = File::create(&temp).map_err(|e| IoFailure::new(&target, "cannot write", e));
        drop(temps);
        let file = file?;
        self.files.push((name.to_string(), temp));
        Ok(file)
    }

    /// The temporary file that will become `name`, once created.
    pub fn temp_path(&self, name: &str) -> Option<PathBuf> {
        self.files
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, t)| t.clone())
    }

    /// Write `name` whole.
    pub fn write(&mut self, name: &str, bytes: &[u8]) -> Result<()> {
        let target = self.path(name);
        let mut f = self.create(name)?;
        f.write_all(bytes)
            .and_then(|_| f.sync_all())
            .map_err(|e| IoFailure::new(&target, "cannot write", e))?;
        Ok(())
    }

    /// Rename every file to its final name, all or none.
    pub fn commit(mut self) -> Result<()> {
        // Refuse before touching anything if a final name is taken by a folder.
        for (name, _) in &self.files {
            let target = self.path(name);
            if target.is_dir() {
                return Err(IoFailure::new(
                    &target,
                    "cannot replace",
                    std::io::Error::new(std::io::ErrorKind::IsADirectory, "a folder has this name"),
                )
                .into());
            }
        }
        let pid = std::process::id();
        // Old files step aside under backup names, so a failure can put them back.
        let mut backups: Vec<(PathBuf, PathBuf)> = Vec::new();
        let mut done: Vec<(PathBuf, PathBuf)> = Vec::new();
        let mut failure = None;
        for (name, temp) in &self.files {
            let target = self.path(name);
            if target.exists() {
                let backup = Self::beside(&target, &format!("bak-{pid}"));
                register(&backup);
                if let Err(e) = std::fs::rename(&target, &backup) {
                    failure = Some(IoFailure::new(&target, "cannot replace", e));
                    break;
                }
                backups.push((backup, target.clone()));
            }
            if let Err(e) = std::fs::rename(temp, &target) {
                failure = Some(IoFailure::new(&target, "cannot write", e));
                break;
            }
            done.push((target, temp.clone()));
        }
        if let Some(e) = failure {
            for (target, temp) in done.iter().rev() {
                let _ = std::fs::rename(target, temp);
            }
            for (backup, target) in backups.iter().rev() {
                let _ = std::fs::rename(backup, target);
                unregister(backup);
            }
            return Err(e.into());
        }
        for (backup, _) in &backups {
            let _ = std::fs::remove_file(backup);
            unregister(backup);
        }
        for (_, temp) in &self.files {
            unregister(temp);
        }
        self.committed = true;
        Ok(())
    }
}

impl Drop for ResultSet {
    fn drop(&mut self) {
        if !self.committed {
            for (_, temp) in &self.files {
                let _ = std::fs::remove_file(temp);
                unregister(temp);
            }
            for dir in self.made.iter().rev() {
                // Only an empty folder goes: nothing of the user's is removed.
                let _ = std::fs::remove_dir(dir);
            }
        }
    }
}

/// Refuse a path whose folder does not exist: a result folder is made, never the
/// folders above it (a mistyped path must not grow a tree of folders).
pub fn refuse_missing_parent(path: &Path) -> Result<()> {
    let parent = crate::input::parent_dir(path);
    if !parent.is_dir() {
        return Err(BadInput(format!(
            "{}: the folder {} does not exist (pendulab makes no folders above what it writes)",
            path.display(),
            parent.display()
        ))
        .into());
    }
    Ok(())
}

/// Write one file atomically (a set of one), into a folder that exists.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    refuse_missing_parent(path)?;
    let name = path
        .file_name()
        .ok_or_else(|| BadInput(format!("{}: the path has no file name", path.display())))?
        .to_string_lossy()
        .to_string();
    let dir = crate::input::parent_dir(path);
    let mut set = ResultSet {
        dir: dir.to_path_buf(),
        files: Vec::new(),
        committed: false,
        made: Vec::new(),
    };
    install_interrupt_handler();
    set.write(&name, bytes)?;
    set.commit()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn temporary_names_give_their_owner() {
        assert_eq!(temp_owner(".trajectory.csv.tmp-1234-0"), Some(1234));
        assert_eq!(temp_owner(".summary.json.tmp-77"), Some(77));
        assert_eq!(temp_owner(".summary.json.bak-9"), Some(9));
        assert_eq!(temp_owner("trajectory.csv"), None);
        assert_eq!(temp_owner(".hidden"), None);
    }
}
