//! Result sets that are all old or all new at every instant, whatever stops the process.
//!
//! A set (`run`'s three files, `compare`'s folders, a study's three files) is written into
//! a sibling folder of its destination, `.<name>.new-<pid>-<n>`, never into the
//! destination itself. When every file is whole and on disk, anything else the
//! destination holds (files of the user's, or of another command) is carried over into it
//! by hard links, and the two folders are swapped in one step: Linux's
//! `renameat2(RENAME_EXCHANGE)`, or a plain `rename` when the destination does not exist
//! yet. The sibling then holds the old set and is removed. So at any instant the
//! destination is the old set or the new one, never a mixture: a signal, a `SIGKILL` or a
//! power loss at any point leaves either the old folder with a half-built sibling beside
//! it, or the new folder with the old one beside it, and the next command in that folder
//! removes siblings whose process is gone. (Where the exchange is not available, the old
//! folder steps aside as `.<name>.old-<pid>-<n>` and the new one takes its name; the next
//! command puts a stepped-aside folder back if the new one never arrived.)
//!
//! The command line handles SIGINT and SIGTERM for every command through
//! [`on_interrupt`]: it removes this process's temporary files and folders and exits
//! with status 130, saying whether the results had been written. It waits for a swap in
//! progress, so its word is true.
//!
//! Single files (a screenshot, a preset, a recording) are written to `.<name>.tmp-<pid>-<n>`
//! beside the file and renamed over it, which is one step already.

use crate::input::{BadInput, IoFailure};
use anyhow::Result;
use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;

/// Temporary files and folders of this process, removed by the signal handler.
static TEMPS: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());
/// Held while a set's folders are being swapped, and by the signal handler; the
/// destinations swapped in so far.
static SWAPPED: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());
static SEQUENCE: AtomicU64 = AtomicU64::new(0);
/// Child processes of this process (a board's QEMU), killed by the signal handler
/// before the temporary files go (`process::exit` runs no destructor).
static CHILDREN: Mutex<Vec<u32>> = Mutex::new(Vec::new());

/// What an interrupted process does before it exits: removes its temporary files and
/// folders, then hands `exit` the line that says what was written, still holding the
/// locks (a swap in progress finishes first, and none starts after, so the line is
/// true). The command line's SIGINT/SIGTERM handler calls it; library code installs no
/// handler (a Python process keeps its own).
pub fn on_interrupt(exit: impl FnOnce(&str)) {
    let swapped = SWAPPED.lock().unwrap_or_else(|e| e.into_inner());
    // Holding the lock keeps a file from being created after the sweep.
    let temps = TEMPS.lock().unwrap_or_else(|e| e.into_inner());
    #[cfg(unix)]
    for &pid in CHILDREN.lock().unwrap_or_else(|e| e.into_inner()).iter() {
        // SAFETY: a signal to a child this process started and has not reaped.
        unsafe { libc::kill(pid as libc::pid_t, libc::SIGKILL) };
    }
    for t in temps.iter() {
        remove_any(t);
    }
    let line = if swapped.is_empty() {
        "interrupted: nothing was written (temporary files removed)".to_string()
    } else {
        let names: Vec<String> = swapped.iter().map(|p| p.display().to_string()).collect();
        format!(
            "interrupted after the results were written whole in {}",
            names.join(", ")
        )
    };
    exit(&line);
}

fn remove_any(p: &Path) {
    match std::fs::symlink_metadata(p) {
        Ok(m) if m.is_dir() => {
            let _ = std::fs::remove_dir_all(p);
        }
        Ok(_) => {
            let _ = std::fs::remove_file(p);
        }
        Err(_) => {}
    }
}

/// Kill child `pid` if the process is interrupted (until [`unregister_child`]).
pub(crate) fn register_child(pid: u32) {
    CHILDREN.lock().unwrap_or_else(|e| e.into_inner()).push(pid);
}

/// Before the child is reaped: its pid may be another process's after.
pub(crate) fn unregister_child(pid: u32) {
    CHILDREN
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .retain(|&p| p != pid);
}

/// Remove `path` if the process is interrupted (until [`unregister`]).
pub(crate) fn register(path: &Path) {
    TEMPS
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .push(path.to_path_buf());
}

/// `path` is gone or kept: no longer the signal handler's to remove.
pub(crate) fn unregister(path: &Path) {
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

/// The process id in a temporary name `.NAME.tmp-PID[-N]`, `.NAME.bak-PID`,
/// `.NAME.new-PID-N` or `.NAME.old-PID-N`.
fn temp_owner(name: &str) -> Option<u32> {
    if !name.starts_with('.') {
        return None;
    }
    let (_, rest) = [".tmp-", ".bak-", ".new-", ".old-"]
        .iter()
        .find_map(|tag| name.rsplit_once(tag))?;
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

/// Bring the siblings of `dir` that dead processes left back to order: a stepped-aside
/// old set whose new one never arrived is put back, everything else goes. Returns how
/// many were dealt with.
pub fn recover(dir: &Path) -> usize {
    let Some(name) = dir.file_name().map(|n| n.to_string_lossy().to_string()) else {
        return 0;
    };
    let parent = crate::input::parent_dir(dir);
    let Ok(entries) = std::fs::read_dir(parent) else {
        return 0;
    };
    let (new, old) = (format!(".{name}.new-"), format!(".{name}.old-"));
    let mut n = 0;
    for e in entries.flatten() {
        let entry = e.file_name().to_string_lossy().to_string();
        let Some(rest) = entry
            .strip_prefix(&new)
            .or_else(|| entry.strip_prefix(&old))
        else {
            continue;
        };
        let Some(pid) = rest.split('-').next().and_then(|p| p.parse::<u32>().ok()) else {
            continue;
        };
        if alive(pid) {
            continue;
        }
        if entry.starts_with(&old) && !dir.exists() {
            if std::fs::rename(e.path(), dir).is_ok() {
                n += 1;
            }
            continue;
        }
        remove_any(&e.path());
        n += 1;
    }
    n
}

/// Refuse a path whose folder does not exist: a result folder is made, never the
/// folders above it (a mistyped path must not grow a tree of folders).
pub fn refuse_missing_parent(path: &Path) -> Result<()> {
    let parent = crate::input::parent_dir(path);
    if !parent.is_dir() {
        let shown = crate::input::shown_path(path);
        // A long path is shown once: its folder is then said, not shown again.
        let why = if parent.exists() || shown == crate::input::escape(&path.display().to_string()) {
            crate::input::missing_folder(parent)
        } else {
            "its folder does not exist".to_string()
        };
        return Err(BadInput(format!(
            "{shown}: {why} (pendulab makes no folders above what it writes)"
        ))
        .into());
    }
    Ok(())
}

/// Check that `dir` can become a result folder (nothing is made): not a file, its
/// parent exists, it is not the folder the command runs in (or one above it), which
/// cannot be swapped for another.
pub fn check_result_dir(dir: &Path) -> Result<()> {
    if dir.exists() && !dir.is_dir() {
        return Err(BadInput(format!(
            "{}: exists and is not a folder",
            crate::input::shown_path(dir)
        ))
        .into());
    }
    refuse_missing_parent(dir)?;
    if dir.file_name().is_none() {
        return Err(BadInput(format!(
            "{}: a result folder needs a name (it is replaced as a whole); give a folder inside it, e.g. {}",
            crate::input::shown_path(dir),
            crate::input::shown_path(&dir.join("out"))
        ))
        .into());
    }
    if let (Ok(here), Ok(d)) = (std::env::current_dir(), dir.canonicalize()) {
        if here.starts_with(&d) {
            return Err(BadInput(format!(
                "{}: the folder the command runs in cannot be replaced as a whole; give a folder inside it, e.g. {}",
                crate::input::shown_path(dir),
                crate::input::shown_path(&dir.join("out"))
            ))
            .into());
        }
    }
    Ok(())
}

/// For tests: `PENDULAB_COMMIT_HOOK=STEP:FILE` makes a commit stop at `STEP` (`staged`:
/// the new set whole in its folder; `carried`: the destination's other entries linked in;
/// `swapped`: the folders swapped, the old one not yet removed), create `FILE`, and wait
/// there for a minute, so that a test can signal the process at that instant.
fn hook(step: &str) {
    let Ok(spec) = std::env::var("PENDULAB_COMMIT_HOOK") else {
        return;
    };
    let Some((at, file)) = spec.split_once(':') else {
        return;
    };
    if at == step {
        let _ = std::fs::write(file, step);
        std::thread::sleep(std::time::Duration::from_secs(60));
    }
}

/// Make everything under `path` durable.
fn sync_tree(path: &Path) -> std::io::Result<()> {
    let meta = std::fs::symlink_metadata(path)?;
    if meta.is_dir() {
        for e in std::fs::read_dir(path)? {
            sync_tree(&e?.path())?;
        }
        File::open(path)?.sync_all()
    } else if meta.is_file() {
        File::open(path)?.sync_all()
    } else {
        Ok(())
    }
}

/// Make `to` hold what `from` holds without copying data: files hard-linked, folders
/// made again with their entries linked, symbolic links made again.
fn link_tree(from: &Path, to: &Path) -> std::io::Result<()> {
    let meta = std::fs::symlink_metadata(from)?;
    if meta.is_dir() {
        std::fs::create_dir(to)?;
        std::fs::set_permissions(to, meta.permissions())?;
        for e in std::fs::read_dir(from)? {
            let e = e?;
            link_tree(&e.path(), &to.join(e.file_name()))?;
        }
        Ok(())
    } else if meta.file_type().is_symlink() {
        #[cfg(unix)]
        {
            std::os::unix::fs::symlink(std::fs::read_link(from)?, to)
        }
        #[cfg(not(unix))]
        {
            std::fs::copy(from, to).map(|_| ())
        }
    } else {
        std::fs::hard_link(from, to).or_else(|_| std::fs::copy(from, to).map(|_| ()))
    }
}

/// Carry what folder `from` holds (below `rel`, a path relative to the set) into `to`
/// by hard links, but the files `skip` says are a set's own, the manifest and temporary
/// files; folders are walked, so a user's file inside a run's folder is kept.
fn carry(
    from: &Path,
    to: &Path,
    rel: &str,
    skip: &dyn Fn(&str) -> bool,
    sets_folder: &dyn Fn(&str) -> bool,
) -> Result<()> {
    let entries =
        std::fs::read_dir(from).map_err(|e| IoFailure::new(from, "cannot read the folder", e))?;
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().to_string();
        if name == MANIFEST || temp_owner(&name).is_some() {
            continue;
        }
        let path = if rel.is_empty() {
            name.clone()
        } else {
            format!("{rel}/{name}")
        };
        if skip(&path) {
            continue;
        }
        let (src, dst) = (e.path(), to.join(&name));
        let kept = |err: std::io::Error| {
            IoFailure::new(
                &src,
                "cannot be kept beside the new results (the folder is replaced as a whole)",
                err,
            )
        };
        let dir = std::fs::symlink_metadata(&src).is_ok_and(|m| m.is_dir());
        if dir && dst.is_dir() {
            // A folder of the new set (a run's): what the user put in it is carried in.
            carry(&src, &dst, &path, skip, sets_folder)?;
        } else if dir {
            std::fs::create_dir(&dst).map_err(kept)?;
            carry(&src, &dst, &path, skip, sets_folder)?;
            let empty = std::fs::read_dir(&dst).is_ok_and(|mut d| d.next().is_none());
            if empty && sets_folder(&path) {
                let _ = std::fs::remove_dir(&dst);
            }
        } else if !dst.exists() {
            link_tree(&src, &dst).map_err(kept)?;
        }
    }
    Ok(())
}

/// Swap folders `a` and `b` in one step; `Ok(false)` when this file system cannot.
fn exchange(a: &Path, b: &Path) -> std::io::Result<bool> {
    #[cfg(target_os = "linux")]
    {
        use std::ffi::CString;
        use std::os::unix::ffi::OsStrExt;
        let ca = CString::new(a.as_os_str().as_bytes())?;
        let cb = CString::new(b.as_os_str().as_bytes())?;
        // SAFETY: both are valid NUL-terminated paths; the call has no other effect.
        let r = unsafe {
            libc::renameat2(
                libc::AT_FDCWD,
                ca.as_ptr(),
                libc::AT_FDCWD,
                cb.as_ptr(),
                libc::RENAME_EXCHANGE,
            )
        };
        if r == 0 {
            return Ok(true);
        }
        let e = std::io::Error::last_os_error();
        match e.raw_os_error() {
            Some(libc::EINVAL) | Some(libc::ENOSYS) | Some(libc::ENOTSUP) => Ok(false),
            _ => Err(e),
        }
    }
    #[cfg(not(target_os = "linux"))]
    {
        let _ = (a, b);
        Ok(false)
    }
}

/// The file in a result folder that lists the set's own entries, one per line: the next
/// set into the folder replaces exactly those, and carries over everything else.
pub const MANIFEST: &str = ".pendulab-set";

/// A set of files written together into one folder (names may have one subfolder,
/// `nmpc/summary.json`: a comparison's set), which replaces the folder's set whole.
pub struct ResultSet {
    dir: PathBuf,
    stage: PathBuf,
    files: Vec<String>,
    committed: bool,
}

impl ResultSet {
    /// A set that will become `dir` (its parent must exist; `dir` is not touched until
    /// the commit). Siblings that killed runs left are dealt with first.
    pub fn new(dir: &Path) -> Result<Self> {
        check_result_dir(dir)?;
        recover(dir);
        clean_stale(dir);
        let name = dir
            .file_name()
            .expect("checked")
            .to_string_lossy()
            .to_string();
        let seq = SEQUENCE.fetch_add(1, Ordering::Relaxed);
        let stage =
            crate::input::parent_dir(dir).join(format!(".{name}.new-{}-{seq}", std::process::id()));
        {
            let mut temps = TEMPS.lock().unwrap_or_else(|e| e.into_inner());
            std::fs::create_dir(&stage)
                .map_err(|e| IoFailure::new(dir, "cannot write the results", e))?;
            temps.push(stage.clone());
        }
        Ok(Self {
            dir: dir.to_path_buf(),
            stage,
            files: Vec::new(),
            committed: false,
        })
    }

    /// The final path of `name`.
    pub fn path(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    /// Open the file that will become `name` (in the set's own folder until the commit).
    pub fn create(&mut self, name: &str) -> Result<File> {
        let temp = self.stage.join(name);
        let target = self.path(name);
        if let Some(sub) = temp.parent().filter(|p| *p != self.stage) {
            std::fs::create_dir_all(sub).map_err(|e| IoFailure::new(&target, "cannot write", e))?;
        }
        let file = File::create(&temp).map_err(|e| IoFailure::new(&target, "cannot write", e))?;
        self.files.push(name.to_string());
        Ok(file)
    }

    /// Where the file that will become `name` is written until the commit.
    pub fn temp_path(&self, name: &str) -> Option<PathBuf> {
        self.files
            .iter()
            .any(|n| n == name)
            .then(|| self.stage.join(name))
    }

    /// The bytes written so far as `name` (before the commit).
    pub fn read(&self, name: &str) -> Result<Vec<u8>> {
        let path = self.temp_path(name).ok_or_else(|| {
            BadInput(format!(
                "{}: not a file of this set",
                self.path(name).display()
            ))
        })?;
        Ok(std::fs::read(&path).map_err(|e| IoFailure::new(&self.path(name), "cannot read", e))?)
    }

    /// Write `name` whole.
    pub fn write(&mut self, name: &str, bytes: &[u8]) -> Result<()> {
        let target = self.path(name);
        let mut f = self.create(name)?;
        f.write_all(bytes)
            .map_err(|e| IoFailure::new(&target, "cannot write", e))?;
        Ok(())
    }

    /// The set's own top-level entries (`nmpc` for `nmpc/summary.json`).
    fn own(&self) -> Vec<String> {
        let mut v: Vec<String> = self
            .files
            .iter()
            .map(|f| f.split(['/', '\\']).next().unwrap_or(f).to_string())
            .collect();
        v.sort();
        v.dedup();
        v
    }

    /// Replace the destination with the set, in one step.
    pub fn commit(mut self) -> Result<()> {
        let fail = |what: &str, e: std::io::Error| IoFailure::new(&self.dir, what, e);
        // The manifest lists the set's files, so that a later set carries over what the
        // user put beside them, in its subfolders too.
        let mut files = self.files.clone();
        files.sort();
        files.dedup();
        std::fs::write(self.stage.join(MANIFEST), format!("{}\n", files.join("\n")))
            .map_err(|e| fail("cannot write the results", e))?;
        sync_tree(&self.stage).map_err(|e| fail("cannot write the results", e))?;
        hook("staged");
        // A file of the set whose name a folder has (or the other way round) is refused
        // before anything changes: that is not an earlier result to replace.
        for name in self.own() {
            let (ours, theirs) = (self.stage.join(&name), self.dir.join(&name));
            if let (Ok(a), Ok(b)) = (
                std::fs::symlink_metadata(&ours),
                std::fs::symlink_metadata(&theirs),
            ) {
                if a.is_dir() != b.is_dir() {
                    let what = if b.is_dir() { "a folder" } else { "a file" };
                    return Err(IoFailure::new(
                        &theirs,
                        "cannot replace",
                        std::io::Error::other(format!("{what} has this name")),
                    )
                    .into());
                }
            }
        }
        // What else the destination holds goes with it into the new folder, in its
        // subfolders too: all but the files the new set writes and the earlier set's own
        // (its manifest lists them: files, or folders in a manifest of an older release).
        if self.dir.is_dir() {
            let earlier: Vec<String> = std::fs::read_to_string(self.dir.join(MANIFEST))
                .map(|t| t.lines().map(str::to_string).collect())
                .unwrap_or_default();
            let theirs = |rel: &str| {
                files.iter().any(|f| f == rel)
                    || earlier
                        .iter()
                        .any(|e| e == rel || rel.starts_with(&format!("{e}/")))
            };
            // A folder only an earlier set had is not made again empty.
            let was_a_sets = |rel: &str| {
                let inside = format!("{rel}/");
                earlier.iter().any(|e| e.starts_with(&inside))
            };
            carry(&self.dir, &self.stage, "", &theirs, &was_a_sets)?;
        }
        hook("carried");
        File::open(&self.stage)
            .and_then(|f| f.sync_all())
            .map_err(|e| fail("cannot write the results", e))?;
        let parent = crate::input::parent_dir(&self.dir).to_path_buf();
        {
            let mut swapped = SWAPPED.lock().unwrap_or_else(|e| e.into_inner());
            if self.dir.exists() {
                if !exchange(&self.stage, &self.dir).map_err(|e| fail("cannot replace", e))? {
                    // No exchange here: the old folder steps aside, the new takes its name.
                    let name = self.dir.file_name().expect("checked").to_string_lossy();
                    let seq = SEQUENCE.fetch_add(1, Ordering::Relaxed);
                    let aside = parent.join(format!(".{name}.old-{}-{seq}", std::process::id()));
                    register(&aside);
                    std::fs::rename(&self.dir, &aside).map_err(|e| fail("cannot replace", e))?;
                    if let Err(e) = std::fs::rename(&self.stage, &self.dir) {
                        let _ = std::fs::rename(&aside, &self.dir);
                        unregister(&aside);
                        return Err(fail("cannot replace", e).into());
                    }
                    std::fs::rename(&aside, &self.stage).ok();
                    unregister(&aside);
                    remove_any(&aside);
                }
            } else {
                std::fs::rename(&self.stage, &self.dir).map_err(|e| fail("cannot write", e))?;
            }
            swapped.push(self.dir.clone());
        }
        self.committed = true;
        let _ = File::open(&parent).and_then(|f| f.sync_all());
        hook("swapped");
        // The sibling now holds the old set (or nothing).
        remove_any(&self.stage);
        unregister(&self.stage);
        Ok(())
    }
}

impl Drop for ResultSet {
    fn drop(&mut self) {
        if !self.committed {
            remove_any(&self.stage);
            unregister(&self.stage);
        }
    }
}

/// One file written whole: to a temporary name beside it, then renamed over it.
pub struct AtomicFile {
    path: PathBuf,
    temp: PathBuf,
    file: Option<File>,
    committed: bool,
}

impl AtomicFile {
    /// Start writing `path` (its folder must exist).
    pub fn create(path: &Path) -> Result<Self> {
        refuse_missing_parent(path)?;
        if path.is_dir() {
            return Err(BadInput(format!("{}: is a folder", path.display())).into());
        }
        let dir = crate::input::parent_dir(path);
        clean_stale(dir);
        let name = path
            .file_name()
            .ok_or_else(|| BadInput(format!("{}: the path has no file name", path.display())))?
            .to_string_lossy()
            .to_string();
        let seq = SEQUENCE.fetch_add(1, Ordering::Relaxed);
        let temp = dir.join(format!(".{name}.tmp-{}-{seq}", std::process::id()));
        let mut temps = TEMPS.lock().unwrap_or_else(|e| e.into_inner());
        let file = File::create(&temp).map_err(|e| IoFailure::new(path, "cannot write", e))?;
        temps.push(temp.clone());
        Ok(Self {
            path: path.to_path_buf(),
            temp,
            file: Some(file),
            committed: false,
        })
    }

    /// The file being written (until the commit).
    pub fn file(&mut self) -> &mut File {
        self.file.as_mut().expect("not committed")
    }

    /// Where it is written until the commit.
    pub fn temp_path(&self) -> &Path {
        &self.temp
    }

    /// Make it whole and put it in place.
    pub fn commit(mut self) -> Result<()> {
        if let Some(f) = self.file.take() {
            f.sync_all()
                .map_err(|e| IoFailure::new(&self.path, "cannot write", e))?;
        } else {
            File::open(&self.temp)
                .and_then(|f| f.sync_all())
                .map_err(|e| IoFailure::new(&self.path, "cannot write", e))?;
        }
        std::fs::rename(&self.temp, &self.path)
            .map_err(|e| IoFailure::new(&self.path, "cannot write", e))?;
        unregister(&self.temp);
        self.committed = true;
        let _ = File::open(crate::input::parent_dir(&self.path)).and_then(|f| f.sync_all());
        Ok(())
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_file(&self.temp);
            unregister(&self.temp);
        }
    }
}

/// Write one file atomically, into a folder that exists.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let mut f = AtomicFile::create(path)?;
    f.file()
        .write_all(bytes)
        .map_err(|e| IoFailure::new(path, "cannot write", e))?;
    f.commit()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn temporary_names_give_their_owner() {
        assert_eq!(temp_owner(".trajectory.csv.tmp-1234-0"), Some(1234));
        assert_eq!(temp_owner(".summary.json.tmp-77"), Some(77));
        assert_eq!(temp_owner(".summary.json.bak-9"), Some(9));
        assert_eq!(temp_owner(".out.new-42-3"), Some(42));
        assert_eq!(temp_owner(".out.old-42-3"), Some(42));
        assert_eq!(temp_owner("trajectory.csv"), None);
        assert_eq!(temp_owner(".hidden"), None);
    }

    #[test]
    fn a_set_replaces_its_files_whole_and_keeps_the_folders_other_entries() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out");
        std::fs::create_dir(&out).unwrap();
        std::fs::write(out.join("summary.json"), b"old").unwrap();
        std::fs::write(out.join("notes.txt"), b"mine").unwrap();
        std::fs::create_dir(out.join("figures")).unwrap();
        std::fs::write(out.join("figures/a.png"), b"png").unwrap();
        let mut set = ResultSet::new(&out).unwrap();
        set.write("summary.json", b"new").unwrap();
        set.write("trajectory.csv", b"t").unwrap();
        assert_eq!(
            std::fs::read(out.join("summary.json")).unwrap(),
            b"old",
            "untouched until the commit"
        );
        set.commit().unwrap();
        assert_eq!(std::fs::read(out.join("summary.json")).unwrap(), b"new");
        assert_eq!(std::fs::read(out.join("trajectory.csv")).unwrap(), b"t");
        assert_eq!(std::fs::read(out.join("notes.txt")).unwrap(), b"mine");
        assert_eq!(std::fs::read(out.join("figures/a.png")).unwrap(), b"png");
        let left: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .flatten()
            .map(|e| e.file_name())
            .collect();
        assert_eq!(
            left,
            vec![std::ffi::OsString::from("out")],
            "no sibling left"
        );
        // Dropped uncommitted: nothing changes, nothing is left.
        let mut set = ResultSet::new(&out).unwrap();
        set.write("summary.json", b"newer").unwrap();
        drop(set);
        assert_eq!(std::fs::read(out.join("summary.json")).unwrap(), b"new");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn siblings_of_dead_processes_are_removed_and_a_stepped_aside_set_put_back() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out");
        let dead = 4_194_305 + 11;
        let half = dir.path().join(format!(".out.new-{dead}-0"));
        std::fs::create_dir(&half).unwrap();
        std::fs::write(half.join("summary.json"), b"half").unwrap();
        let aside = dir.path().join(format!(".out.old-{dead}-1"));
        std::fs::create_dir(&aside).unwrap();
        std::fs::write(aside.join("summary.json"), b"old").unwrap();
        assert_eq!(recover(&out), 2);
        assert_eq!(
            std::fs::read(out.join("summary.json")).unwrap(),
            b"old",
            "put back"
        );
        assert!(!half.exists());
        // A live process's sibling is left alone.
        let live = dir
            .path()
            .join(format!(".out.new-{}-99", std::process::id()));
        std::fs::create_dir(&live).unwrap();
        assert_eq!(recover(&out), 0);
        assert!(live.exists());
    }

    #[test]
    fn the_folder_the_command_runs_in_cannot_be_a_result_folder() {
        let e = check_result_dir(Path::new(".")).unwrap_err().to_string();
        assert!(e.contains("give a folder inside it"), "{e}");
    }
}
