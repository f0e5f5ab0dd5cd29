//! # result-files
//!
//! Result files for command-line front ends (the `suspension` command). It owns the process's
//! registries of output files (the inputs no output may overwrite, the temporary files to
//! remove on Ctrl-C) and writes its notes about replaced files on standard error, so only
//! front ends use it (`cargo xtask tidy` checks that no library crate depends on it).
//!
//! Output files: regular files are written atomically (temporary file in the same folder,
//! then rename), so an interrupted run never leaves a truncated JSON, CSV, SVG or PNG behind; a
//! symbolic link is followed and its target replaced; a character device, FIFO or socket
//! (`/dev/null`, a named pipe) is written directly, never replaced by a regular file; and no
//! file this run reads (its config, vehicle, plant or structure file, [`register_input`]) is
//! ever overwritten.
//!
//! A regular file that is replaced keeps its protection: a target without write permission
//! for this user (by its mode bits; for root, a file without any write bit) is refused with an
//! error naming it, the new file gets the old one's mode (and owner and group where the user
//! may set them: always as root), and a note on standard error says when the old file had
//! further hard links (they keep the earlier content) or another owner that could not be kept.
//!
//! Temporary files are named `.NAME.suspension-tmp.PID.N` (`PID` the writing process, `N` a
//! counter) and removed on every error path. A run killed while writing (SIGKILL, power loss)
//! can still leave one behind; the first write of a later run into the same folder removes
//! such debris ([`clean_stale`]): only entries with that tag whose process is gone, or that are
//! older than [`STALE_AFTER`]; a folder only when it is empty or a staging folder (it holds
//! [`STAGING_MARKER`] and no subfolder).
//!
//! A group of files that belong together (a sweep's CSV, JSON and figures) is a
//! [`ResultSet`]: written into a staging folder first and committed as a whole, so an
//! interrupted or failed run leaves the earlier set untouched, under an advisory lock on the
//! folder (`flock`), so concurrent runs into one folder commit one after the other and the
//! files beside a manifest always belong to it.
//!
//! Every CSV table goes through one writer ([`Csv`], the `csv` crate): fields with a comma, a
//! quote or a line break are quoted per RFC 4180, in headers and rows alike.

pub mod outdir;
mod table;

pub use table::{csv_bytes, csv_num, write_csv, Csv};

use anyhow::{bail, Context, Result};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// The files this run reads (canonical paths), which no output may overwrite.
static INPUTS: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Records `path` as an input of this run: [`write_atomic`] refuses to overwrite it (e.g.
/// `suspension optimize car.toml --json car.toml`). Paths that do not resolve are ignored
/// (reading them fails anyway).
pub fn register_input(path: &Path) {
    if let Ok(c) = std::fs::canonicalize(path) {
        if let Ok(mut v) = INPUTS.lock() {
            v.push(c);
        }
    }
}

/// Where a write to `path` lands: the final target of a symbolic link (also a dangling one),
/// else `path` itself.
fn destination(path: &Path) -> Result<PathBuf> {
    let mut p = path.to_path_buf();
    for _ in 0..40 {
        match std::fs::symlink_metadata(&p) {
            Ok(m) if m.file_type().is_symlink() => {
                let link = std::fs::read_link(&p)
                    .with_context(|| format!("reading the link {}", p.display()))?;
                p = match p.parent() {
                    Some(dir) if link.is_relative() => dir.join(link),
                    _ => link,
                };
            }
            _ => return Ok(p),
        }
    }
    bail!("{}: too many levels of symbolic links", path.display())
}

/// The marker in every temporary name this crate creates (`.NAME.suspension-tmp.PID.N`).
pub const TEMP_TAG: &str = "suspension-tmp";

/// Debris older than this is removed even when its process id is in use again (a reused id).
pub const STALE_AFTER: std::time::Duration = std::time::Duration::from_secs(6 * 3600);

/// Temporary files and staging folders this process has created and not yet renamed or
/// removed (removed by [`remove_pending`] when a second Ctrl-C ends the run at once).
static PENDING: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Folders already cleaned of stale debris by this process.
static CLEANED: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

static COUNTER: AtomicUsize = AtomicUsize::new(0);

fn pending_add(p: &Path) {
    if let Ok(mut v) = PENDING.lock() {
        v.push(p.to_path_buf());
    }
}

fn pending_remove(p: &Path) {
    if let Ok(mut v) = PENDING.lock() {
        v.retain(|q| q != p);
    }
}

/// Removes every temporary file and staging folder of this process that is still in flight
/// (best effort, for an immediate exit on a second Ctrl-C).
pub fn remove_pending() {
    // `try_lock`: never block the signal-handling thread behind a writer.
    if let Ok(v) = PENDING.try_lock() {
        for p in v.iter() {
            remove_entry(p);
        }
    }
}

/// Removes a file, a symbolic link or (recursively) a folder; errors are ignored.
fn remove_entry(p: &Path) {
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

/// A temporary file or folder that is removed when dropped, unless [`Temp::keep`] was called
/// (after it was renamed into place).
struct Temp {
    path: PathBuf,
    armed: bool,
}

impl Temp {
    fn new(path: PathBuf) -> Self {
        pending_add(&path);
        Temp { path, armed: true }
    }
    fn keep(mut self) {
        self.armed = false;
        pending_remove(&self.path);
    }
}

impl Drop for Temp {
    fn drop(&mut self) {
        if self.armed {
            remove_entry(&self.path);
            pending_remove(&self.path);
        }
    }
}

/// Is `pid` a running process? (Unknown, i.e. `true`, where it cannot be told.)
fn process_alive(pid: u32) -> bool {
    if pid == std::process::id() {
        return true;
    }
    #[cfg(unix)]
    {
        match i32::try_from(pid) {
            Ok(p) if p > 0 => !matches!(
                nix::sys::signal::kill(nix::unistd::Pid::from_raw(p), None),
                Err(nix::errno::Errno::ESRCH)
            ),
            _ => false,
        }
    }
    #[cfg(not(unix))]
    {
        true
    }
}

/// The process id in a temporary name this crate creates (`.NAME.suspension-tmp.PID.N`);
/// `None` for any other name (also the `.NAME.PID.tmp.EXT` names of earlier versions: a user's
/// `.notes.txt.123.tmp.txt` is not ours to delete).
pub fn temp_owner(file_name: &str) -> Option<u32> {
    let rest = file_name.strip_prefix('.')?;
    let digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    let parts: Vec<&str> = rest.rsplitn(4, '.').collect();
    if parts.len() != 4 || parts[3].is_empty() {
        return None;
    }
    // parts = [N, PID, TAG, NAME]
    if parts[2] == TEMP_TAG && digits(parts[1]) && digits(parts[0]) {
        return parts[1].parse().ok();
    }
    None
}

/// The file inside every staging folder of a [`ResultSet`]: [`clean_stale`] removes a
/// non-empty folder with a temporary name only when it holds this file (and no subfolder), so a
/// user's folder that happens to match the name pattern is never emptied.
pub const STAGING_MARKER: &str = ".suspension-staging";

/// Removes one piece of debris: a file or link; an empty folder; a staging folder (it holds
/// [`STAGING_MARKER`] and no subfolder; a link inside is removed, not followed). Anything else
/// (a non-empty folder without the marker, one with subfolders) is kept. Returns whether the
/// entry is gone.
fn remove_debris(p: &Path) -> bool {
    let Ok(m) = std::fs::symlink_metadata(p) else {
        return false;
    };
    if !m.is_dir() {
        return std::fs::remove_file(p).is_ok();
    }
    let Ok(entries) = std::fs::read_dir(p) else {
        return false;
    };
    let mut files = Vec::new();
    let mut marked = false;
    for e in entries {
        let Ok(e) = e else { return false };
        let Ok(ft) = e.file_type() else { return false };
        if ft.is_dir() {
            return false;
        }
        marked |= ft.is_file() && e.file_name() == STAGING_MARKER;
        files.push(e.path());
    }
    if !files.is_empty() && !marked {
        return false;
    }
    for f in &files {
        let _ = std::fs::remove_file(f);
    }
    std::fs::remove_dir(p).is_ok()
}

/// Removes debris of earlier runs from `dir`: entries whose name is a temporary name of this
/// crate ([`temp_owner`]) and whose process is no longer running, or that are older than
/// [`STALE_AFTER`] (or that carry this process's id but were not created by it: a reused id).
/// Nothing else is touched: a folder with such a name goes only when it is empty or one of
/// this crate's staging folders ([`STAGING_MARKER`]); a symbolic link is removed, not
/// followed. Returns the number of entries removed.
pub fn clean_stale(dir: &Path) -> usize {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return 0;
    };
    let mut removed = 0;
    for e in entries.flatten() {
        let name = e.file_name();
        let Some(pid) = name.to_str().and_then(temp_owner) else {
            continue;
        };
        let old = e
            .metadata()
            .ok()
            .and_then(|m| m.modified().ok())
            .and_then(|t| t.elapsed().ok())
            .is_some_and(|age| age > STALE_AFTER);
        // Our own id on an entry this process did not create: left by an earlier process
        // that had the same id.
        let ours = pid == std::process::id();
        let in_flight = ours
            && PENDING
                .lock()
                .map(|v| v.iter().any(|p| p == &e.path()))
                .unwrap_or(true);
        if !in_flight && (old || ours || !process_alive(pid)) && remove_debris(&e.path()) {
            removed += 1;
        }
    }
    removed
}

/// [`clean_stale`] once per folder and process, with a note on standard error when something
/// was removed.
fn clean_once(dir: &Path) {
    let key = std::fs::canonicalize(dir).unwrap_or_else(|_| dir.to_path_buf());
    if let Ok(mut v) = CLEANED.lock() {
        if v.contains(&key) {
            return;
        }
        v.push(key);
    }
    let n = clean_stale(dir);
    if n > 0 {
        eprintln!(
            "note: removed {n} stale temporary file(s) of an earlier, interrupted run from {}",
            dir.display()
        );
    }
}

/// Errors when `path` (or the file a link at `path` leads to) is an input of this run.
fn refuse_input(path: &Path, target: &Path) -> Result<()> {
    if let Ok(c) = std::fs::canonicalize(target) {
        if INPUTS.lock().map(|v| v.contains(&c)).unwrap_or(false) {
            bail!(
                "refusing to write {}: it is an input file of this run (choose another output path)",
                path.display()
            );
        }
    }
    Ok(())
}

/// What a replaced regular file passes on to the file that replaces it (see the module docs).
#[derive(Debug, Clone, Copy)]
struct Existing {
    /// Permission bits (`st_mode & 0o7777`).
    #[cfg_attr(not(unix), allow(dead_code))]
    mode: u32,
    /// Owner and group.
    #[cfg_attr(not(unix), allow(dead_code))]
    owner: (u32, u32),
    /// Number of hard links.
    #[cfg_attr(not(unix), allow(dead_code))]
    links: u64,
}

/// May this user replace a file with metadata `m`? By its mode bits, as the kernel decides a
/// write for an unprivileged user: the owner's, the group's or the others' write bit, whichever
/// class the user is in. Root may replace any file that has a write bit at all (a file made
/// read-only, mode 444, is refused for everyone).
#[cfg(unix)]
fn may_replace(m: &std::fs::Metadata) -> bool {
    use nix::unistd::{getegid, geteuid, getgroups};
    use std::os::unix::fs::MetadataExt;
    let mode = m.mode();
    if mode & 0o222 == 0 {
        return false;
    }
    let uid = geteuid().as_raw();
    if uid == 0 {
        return true;
    }
    if m.uid() == uid {
        return mode & 0o200 != 0;
    }
    let in_group = getegid().as_raw() == m.gid()
        || getgroups().is_ok_and(|g| g.iter().any(|g| g.as_raw() == m.gid()));
    if in_group {
        mode & 0o020 != 0
    } else {
        mode & 0o002 != 0
    }
}

/// The protection of the regular file at `target` (shown as `shown` in messages), `None` when
/// there is none (absent, or not a regular file). Errors when this user may not replace it
/// ([`may_replace`]).
fn existing_regular(shown: &Path, target: &Path) -> Result<Option<Existing>> {
    let Ok(m) = std::fs::metadata(target) else {
        return Ok(None);
    };
    if !m.is_file() {
        return Ok(None);
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        if !may_replace(&m) {
            bail!(
                "refusing to replace {}: it is write-protected (mode {:04o}, owner uid {}); \
                 make it writable or choose another output path",
                shown.display(),
                m.mode() & 0o7777,
                m.uid()
            );
        }
        Ok(Some(Existing {
            mode: m.mode() & 0o7777,
            owner: (m.uid(), m.gid()),
            links: m.nlink(),
        }))
    }
    #[cfg(not(unix))]
    {
        if m.permissions().readonly() {
            bail!(
                "refusing to replace {}: it is read-only; make it writable or choose another \
                 output path",
                shown.display()
            );
        }
        Ok(Some(Existing {
            mode: 0,
            owner: (0, 0),
            links: 1,
        }))
    }
}

/// Creates a new file at `p` (it must not exist) with the permission bits of the file it
/// will replace (before the umask; [`pass_on`] sets them exactly), so that the content is
/// never readable by more users than the old file's.
fn create_for(p: &Path, old: Option<Existing>) -> std::io::Result<std::fs::File> {
    let mut o = std::fs::OpenOptions::new();
    o.write(true).create_new(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        if let Some(e) = old {
            o.mode(e.mode & 0o777);
        }
    }
    #[cfg(not(unix))]
    let _ = old;
    o.open(p)
}

/// Gives the new file `f` (about to replace the file `shown`) the old file's owner, group and
/// mode: owner and group with `fchown` (root: both; another user: the group where they are a
/// member), then the mode. Returns the notes for standard error, to print once the rename
/// succeeded: the owner could not be kept, or the old file had further hard links (renaming
/// breaks them: the other names keep the earlier content).
fn pass_on(f: &std::fs::File, shown: &Path, old: Option<Existing>) -> Result<Vec<String>> {
    let mut notes = Vec::new();
    let Some(e) = old else {
        return Ok(notes);
    };
    #[cfg(unix)]
    {
        use std::os::unix::fs::{fchown, MetadataExt, PermissionsExt};
        let m = f
            .metadata()
            .with_context(|| format!("reading the new file for {}", shown.display()))?;
        let (uid, gid) = e.owner;
        if (m.uid(), m.gid()) != (uid, gid) {
            let root = nix::unistd::geteuid().is_root();
            if root {
                fchown(f, Some(uid), Some(gid)).with_context(|| {
                    format!("keeping the owner {uid}:{gid} of {}", shown.display())
                })?;
            } else {
                if m.gid() != gid {
                    // Allowed when this user is a member of the group; else the group changes.
                    let _ = fchown(f, None, Some(gid));
                }
                if m.uid() != uid {
                    notes.push(format!(
                        "note: {} belonged to uid {uid}; the new file belongs to uid {} (only \
                         root can keep another user's ownership)",
                        shown.display(),
                        m.uid()
                    ));
                }
            }
        }
        f.set_permissions(std::fs::Permissions::from_mode(e.mode))
            .with_context(|| format!("keeping the mode {:04o} of {}", e.mode, shown.display()))?;
        if e.links > 1 {
            notes.push(format!(
                "note: {} had {} hard links; it is replaced by a new file and the other {} \
                 name(s) keep the earlier content",
                shown.display(),
                e.links,
                e.links - 1
            ));
        }
    }
    #[cfg(not(unix))]
    let _ = (f, shown, e);
    Ok(notes)
}

/// Writes `bytes` to `path`: `-` is standard output, a special file is written in place, a
/// symbolic link's target is replaced atomically, a regular file (or a new one) atomically,
/// keeping the replaced file's mode and (where allowed) owner.
/// Errors: the path is an input of this run ([`register_input`]), a directory or a file this
/// user may not replace (write-protected), or the write fails (with the path); on every error
/// the temporary file is removed.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    write_atomic_with(path, bytes, &mut |f, b| f.write_all(b))
}

/// [`write_atomic`] with the byte-writing step given (the rest, temporary name, checks,
/// rename and cleanup, is the same): a test hook to inject a write error (a full disk after
/// N bytes) into the regular-file path. `write` gets the open temporary file (or the special
/// file) and the bytes.
pub fn write_atomic_with(
    path: &Path,
    bytes: &[u8],
    write: &mut dyn FnMut(&mut std::fs::File, &[u8]) -> std::io::Result<()>,
) -> Result<()> {
    if path.as_os_str() == "-" {
        return print(&String::from_utf8_lossy(bytes));
    }
    let target = destination(path)?;
    refuse_input(path, &target)?;
    if let Ok(m) = std::fs::metadata(&target) {
        if m.is_dir() {
            bail!("cannot write {}: it is a directory", path.display());
        }
        if !m.is_file() {
            // A character device, FIFO or socket: renaming over it would replace it.
            let mut f = std::fs::OpenOptions::new()
                .write(true)
                .open(&target)
                .with_context(|| format!("opening {}", path.display()))?;
            return write(&mut f, bytes)
                .and_then(|()| f.flush())
                .with_context(|| format!("writing {}", path.display()));
        }
    }
    let old = existing_regular(path, &target)?;
    let shown = path;
    let path = target.as_path();
    let tmp = Temp::new(temp_path(path)?);
    let notes = {
        let mut f = create_for(&tmp.path, old)
            .with_context(|| format!("creating {}", tmp.path.display()))?;
        write(&mut f, bytes)
            .and_then(|()| f.sync_all())
            .with_context(|| format!("writing {} (for {})", tmp.path.display(), path.display()))?;
        pass_on(&f, shown, old)?
    };
    std::fs::rename(&tmp.path, path)
        .with_context(|| format!("renaming {} to {}", tmp.path.display(), path.display()))?;
    tmp.keep();
    for n in notes {
        eprintln!("{n}");
    }
    Ok(())
}

/// A fresh temporary path beside `path` (same folder, so the final rename is atomic),
/// `.NAME.suspension-tmp.PID.N`; creates the folder if needed and removes stale debris of
/// earlier runs from it ([`clean_stale`], once per folder).
pub fn temp_path(path: &Path) -> Result<PathBuf> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    crate::outdir::create(&dir).with_context(|| format!("creating folder {}", dir.display()))?;
    clean_once(&dir);
    let name = path
        .file_name()
        .with_context(|| format!("{} is not a file path", path.display()))?;
    Ok(dir.join(format!(
        ".{}.{TEMP_TAG}.{}.{}",
        name.to_string_lossy(),
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    )))
}

/// An exclusive advisory lock (`flock`) on a folder, held while a [`ResultSet`] is committed
/// to it or removed from it; released when dropped. Concurrent runs of this program into one
/// folder take turns; other programs are not stopped (the lock is advisory).
struct FolderLock {
    #[cfg(unix)]
    _lock: Option<nix::fcntl::Flock<std::fs::File>>,
}

impl FolderLock {
    /// Waits for the lock on `dir`. Where the file system cannot lock (some network file
    /// systems), a warning says so and the commit goes on unlocked.
    fn acquire(dir: &Path) -> FolderLock {
        #[cfg(unix)]
        {
            use nix::fcntl::{Flock, FlockArg};
            let warn = |why: &dyn std::fmt::Display| {
                eprintln!(
                    "warning: cannot lock the output folder {} ({why}); a concurrent run into \
                     it could mix its files with this run's",
                    dir.display()
                );
            };
            let mut file = match std::fs::File::open(dir) {
                Ok(f) => f,
                Err(e) => {
                    warn(&e);
                    return FolderLock { _lock: None };
                }
            };
            loop {
                match Flock::lock(file, FlockArg::LockExclusive) {
                    Ok(l) => return FolderLock { _lock: Some(l) },
                    Err((f, nix::errno::Errno::EINTR)) => file = f,
                    Err((_, e)) => {
                        warn(&e);
                        return FolderLock { _lock: None };
                    }
                }
            }
        }
        #[cfg(not(unix))]
        {
            let _ = dir;
            FolderLock {}
        }
    }
}

/// Refuses an output path (`flag`, e.g. `--json`, naming `path`) that is one of the files
/// another output of the same run writes: `members` in each of `dirs` (e.g. a sweep's set in
/// `--out` and in `--out/partial`). Links are followed and paths that do not exist yet are
/// compared by their folder's canonical path, so `--json sw/sweep.csv`, `--json
/// ./sw/../sw/sweep.csv` and a link to it are all refused before anything runs. `-` (standard
/// output) is never refused.
pub fn refuse_other_outputs(
    flag: &str,
    path: &Path,
    dirs: &[&Path],
    members: &[&str],
) -> Result<()> {
    if path.as_os_str() == "-" {
        return Ok(());
    }
    let mine = resolved(path);
    for d in dirs {
        for m in members {
            let other = d.join(m);
            if resolved(&other) == mine {
                bail!(
                    "refusing to write {flag} {}: it is {}, another output of this run \
                     (choose another path)",
                    path.display(),
                    other.display()
                );
            }
        }
        if resolved(d) == mine {
            bail!(
                "refusing to write {flag} {}: it is the output folder of this run",
                path.display()
            );
        }
    }
    Ok(())
}

/// `path` as a write would reach it, for comparing two output paths: links followed
/// ([`destination`]), then the longest existing ancestor canonicalized and the rest appended
/// (`.` dropped, `..` applied).
fn resolved(path: &Path) -> PathBuf {
    let p = destination(path).unwrap_or_else(|_| path.to_path_buf());
    if let Ok(c) = std::fs::canonicalize(&p) {
        return c;
    }
    let mut rest = Vec::new();
    let mut base = p.as_path();
    let root = loop {
        match base.file_name() {
            Some(n) if !base.exists() => {
                rest.push(n.to_os_string());
                match base.parent() {
                    Some(q) => base = q,
                    None => break PathBuf::new(),
                }
            }
            _ => {
                let b = if base.as_os_str().is_empty() {
                    Path::new(".")
                } else {
                    base
                };
                break std::fs::canonicalize(b).unwrap_or_else(|_| b.to_path_buf());
            }
        }
    };
    let mut out = root;
    for n in rest.iter().rev() {
        out.push(n);
    }
    // `..` and `.` components left in the missing part.
    let mut norm = PathBuf::new();
    for c in out.components() {
        match c {
            std::path::Component::CurDir => {}
            std::path::Component::ParentDir => {
                norm.pop();
            }
            c => norm.push(c),
        }
    }
    norm
}

/// A group of output files that replaces an earlier group in one folder as a whole (a
/// sweep's CSV, JSON and figures).
///
/// [`ResultSet::write`] puts each file into a staging folder
/// `DIR/.NAME.suspension-tmp.PID.N` (marked by [`STAGING_MARKER`]); nothing in `DIR` changes
/// until [`ResultSet::commit`]. Dropping an uncommitted set (an error, an interrupt) removes
/// the staging folder and leaves `DIR` as it was. The commit holds an advisory lock on `DIR`
/// (concurrent runs commit one after the other), first removes the set's manifest (e.g.
/// `sweep.json`) and the earlier set's members this set does not have (stale figures), then
/// renames the new members in, the manifest last: whenever the manifest is present, the members
/// beside it are the ones written with it. A member that is a symbolic link or a special file
/// is written through [`write_atomic`] (target replaced, device written in place); an input
/// file of the run and a write-protected member are refused before anything is written; a
/// replaced member keeps its mode and (where allowed) owner, as with [`write_atomic`].
pub struct ResultSet {
    dir: PathBuf,
    staging: Temp,
    members: Vec<String>,
    manifest: String,
    written: Vec<String>,
}

impl ResultSet {
    /// A set in folder `dir` (created if needed) whose files may be `members`, with
    /// `manifest` (one of them) renamed in last; `name` names the staging folder.
    pub fn new(dir: &Path, name: &str, members: &[&str], manifest: &str) -> Result<Self> {
        crate::outdir::create(dir)
            .with_context(|| format!("creating output folder {}", dir.display()))?;
        if !std::fs::metadata(dir).is_ok_and(|m| m.is_dir()) {
            bail!("output folder {} is not a folder", dir.display());
        }
        clean_once(dir);
        let staging = Temp::new(dir.join(format!(
            ".{name}.{TEMP_TAG}.{}.{}",
            std::process::id(),
            COUNTER.fetch_add(1, Ordering::Relaxed)
        )));
        std::fs::create_dir(&staging.path)
            .with_context(|| format!("creating {}", staging.path.display()))?;
        let marker = staging.path.join(STAGING_MARKER);
        std::fs::write(&marker, b"").with_context(|| format!("creating {}", marker.display()))?;
        Ok(ResultSet {
            dir: dir.to_path_buf(),
            staging,
            members: members.iter().map(|s| s.to_string()).collect(),
            manifest: manifest.to_string(),
            written: Vec::new(),
        })
    }

    /// The folder the set is committed to.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Stages member `name` with `bytes`. Errors: `name` is not a member, its final path is a
    /// directory, an input of this run or a file this user may not replace, or the write fails.
    pub fn write(&mut self, name: &str, bytes: &[u8]) -> Result<()> {
        if !self.members.iter().any(|m| m == name) {
            bail!("internal: `{name}` is not a member of the output set");
        }
        let final_path = self.dir.join(name);
        let target = destination(&final_path)?;
        refuse_input(&final_path, &target)?;
        if std::fs::metadata(&target).is_ok_and(|m| m.is_dir()) {
            bail!("cannot write {}: it is a directory", final_path.display());
        }
        let old = existing_regular(&final_path, &target)?;
        let p = self.staging.path.join(name);
        let _ = std::fs::remove_file(&p);
        let mut f = create_for(&p, old)
            .with_context(|| format!("creating {} (for {})", p.display(), final_path.display()))?;
        f.write_all(bytes)
            .and_then(|()| f.sync_all())
            .with_context(|| format!("writing {} (for {})", p.display(), final_path.display()))?;
        if !self.written.iter().any(|w| w == name) {
            self.written.push(name.to_string());
        }
        Ok(())
    }

    /// Replaces the folder's earlier set by this one (see the type's docs).
    pub fn commit(self) -> Result<()> {
        let dir = &self.dir;
        let _lock = FolderLock::acquire(dir);
        let regular_or_absent = |p: &Path| match std::fs::symlink_metadata(p) {
            Ok(m) => m.is_file(),
            Err(_) => true,
        };
        // 0. Nothing changes when a file to be replaced or removed is write-protected.
        for m in &self.members {
            let p = dir.join(m);
            if std::fs::symlink_metadata(&p).is_ok_and(|md| md.is_file()) {
                existing_regular(&p, &p)?;
            }
        }
        // 1. Invalidate: no manifest while members change.
        let manifest = dir.join(&self.manifest);
        if self.written.contains(&self.manifest) && regular_or_absent(&manifest) {
            match std::fs::remove_file(&manifest) {
                Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                    return Err(anyhow::Error::new(e)
                        .context(format!("removing the earlier {}", manifest.display())))
                }
                _ => {}
            }
        }
        // 2. Stale members of the earlier set (regular files and links only).
        for m in self.members.iter().filter(|m| !self.written.contains(m)) {
            let p = dir.join(m);
            if let Ok(md) = std::fs::symlink_metadata(&p) {
                if md.is_file() || md.file_type().is_symlink() {
                    std::fs::remove_file(&p)
                        .with_context(|| format!("removing the stale {}", p.display()))?;
                }
            }
        }
        // 3. New members, the manifest last.
        let mut order: Vec<&String> = self
            .written
            .iter()
            .filter(|w| **w != self.manifest)
            .collect();
        order.extend(self.written.iter().filter(|w| **w == self.manifest));
        for m in order {
            let from = self.staging.path.join(m);
            let to = dir.join(m);
            if regular_or_absent(&to) {
                let old = existing_regular(&to, &to)?;
                let notes = match old {
                    Some(_) => {
                        let f = std::fs::File::open(&from)
                            .with_context(|| format!("opening {}", from.display()))?;
                        pass_on(&f, &to, old)?
                    }
                    None => Vec::new(),
                };
                std::fs::rename(&from, &to)
                    .with_context(|| format!("renaming {} to {}", from.display(), to.display()))?;
                for n in notes {
                    eprintln!("{n}");
                }
            } else {
                let bytes =
                    std::fs::read(&from).with_context(|| format!("reading {}", from.display()))?;
                write_atomic(&to, &bytes)?;
            }
        }
        // 4. The staging folder goes when `self.staging` is dropped.
        Ok(())
    }
}

/// Removes the members of an earlier set from `dir` (regular files and links only), then
/// `dir` itself if that left it empty; used to retire a superseded set (e.g. a partial sweep
/// once a complete one is committed). Holds the folder's lock like [`ResultSet::commit`].
/// Errors are ignored.
pub fn remove_set(dir: &Path, members: &[&str]) {
    if !dir.is_dir() {
        return;
    }
    {
        let _lock = FolderLock::acquire(dir);
        for m in members {
            let p = dir.join(m);
            if let Ok(md) = std::fs::symlink_metadata(&p) {
                if md.is_file() || md.file_type().is_symlink() {
                    let _ = std::fs::remove_file(&p);
                }
            }
        }
        clean_stale(dir);
    }
    let _ = std::fs::remove_dir(dir);
}

/// Standard output was closed early by its reader (`suspension … | head`): `main` exits
/// quietly with status 141, as a shell does for SIGPIPE.
#[derive(Debug)]
pub struct StdoutClosed;

impl std::fmt::Display for StdoutClosed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("standard output was closed")
    }
}

impl std::error::Error for StdoutClosed {}

/// Writes `text` to standard output and flushes it. A closed pipe
/// ([`std::io::ErrorKind::BrokenPipe`]) is [`StdoutClosed`]; any other failure (e.g. a full
/// disk behind a redirection, `> /dev/full`) is an error naming standard output, never a panic.
pub fn print(text: &str) -> Result<()> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Err(StdoutClosed.into()),
        Err(e) => Err(anyhow::Error::new(e).context("writing to standard output")),
    }
}
