//! Output files: regular files are written atomically (temporary file in the same folder,
//! then rename), so an interrupted run never leaves a truncated JSON, CSV, SVG or PNG behind; a
//! symbolic link is followed and its target replaced; a character device, FIFO or socket
//! (`/dev/null`, a named pipe) is written directly, never replaced by a regular file; and no
//! file this run reads (its config, vehicle, plant or structure file, [`register_input`]) is
//! ever overwritten.
//!
//! Temporary files are named `.NAME.suspension-tmp.PID.N` (`PID` the writing process, `N` a
//! counter) and removed on every error path. A run killed while writing (SIGKILL, power loss)
//! can still leave one behind; the first write of a later run into the same folder removes
//! such debris ([`clean_stale`]): only entries matching that pattern (or the
//! `.NAME.PID.tmp.EXT` pattern of earlier versions) whose process is gone, or that are older
//! than [`STALE_AFTER`].
//!
//! A group of files that belong together (a sweep's CSV, JSON and figures) is a
//! [`ResultSet`]: written into a staging folder first and committed as a whole, so an
//! interrupted or failed run leaves the earlier set untouched.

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

/// The process id in a temporary name this crate creates (`.NAME.suspension-tmp.PID.N`) or
/// created before (`.NAME.PID.tmp.EXT`, `EXT` the extension of `NAME`); `None` for any other
/// name.
pub fn temp_owner(file_name: &str) -> Option<u32> {
    let rest = file_name.strip_prefix('.')?;
    let digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    let parts: Vec<&str> = rest.rsplitn(4, '.').collect();
    if parts.len() != 4 || parts[3].is_empty() {
        return None;
    }
    // parts = [last, second to last, third to last, NAME]
    if parts[2] == TEMP_TAG && digits(parts[1]) && digits(parts[0]) {
        return parts[1].parse().ok();
    }
    let (ext, tag, pid, name) = (parts[0], parts[1], parts[2], parts[3]);
    let ext_ok = if ext.is_empty() {
        true
    } else {
        name.ends_with(&format!(".{ext}"))
    };
    if tag == "tmp" && digits(pid) && ext_ok {
        return pid.parse().ok();
    }
    None
}

/// Removes debris of earlier runs from `dir`: entries whose name is a temporary name of this
/// crate ([`temp_owner`]) and whose process is no longer running, or that are older than
/// [`STALE_AFTER`] (or that carry this process's id but were not created by it: a reused id). Nothing else is touched; a symbolic link is removed, not followed.
/// Returns the number of entries removed.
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
        if !in_flight && (old || ours || !process_alive(pid)) {
            remove_entry(&e.path());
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

/// Writes `bytes` to `path`: `-` is standard output, a special file is written in place, a
/// symbolic link's target is replaced atomically, a regular file (or a new one) atomically.
/// Errors: the path is an input of this run ([`register_input`]) or a directory, or the write
/// fails (with the path); on every error the temporary file is removed.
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
    let path = target.as_path();
    let tmp = Temp::new(temp_path(path)?);
    {
        let mut f = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp.path)
            .with_context(|| format!("creating {}", tmp.path.display()))?;
        write(&mut f, bytes)
            .and_then(|()| f.sync_all())
            .with_context(|| format!("writing {} (for {})", tmp.path.display(), path.display()))?;
    }
    std::fs::rename(&tmp.path, path)
        .with_context(|| format!("renaming {} to {}", tmp.path.display(), path.display()))?;
    tmp.keep();
    Ok(())
}

/// A CSV table (header + rows) as text, numbers in `{:.10e}`.
pub fn csv_text(header: &[String], rows: &[Vec<f64>]) -> String {
    let mut s = header.join(",");
    s.push('\n');
    for r in rows {
        let line: Vec<String> = r.iter().map(|v| format!("{v:.10e}")).collect();
        s.push_str(&line.join(","));
        s.push('\n');
    }
    s
}

/// Writes a CSV table (header + rows) atomically.
pub fn write_csv(path: &Path, header: &[String], rows: &[Vec<f64>]) -> Result<()> {
    write_atomic(path, csv_text(header, rows).as_bytes())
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

/// A group of output files that replaces an earlier group in one folder as a whole (a
/// sweep's CSV, JSON and figures).
///
/// [`ResultSet::write`] puts each file into a staging folder
/// `DIR/.NAME.suspension-tmp.PID.N`; nothing in `DIR` changes until [`ResultSet::commit`].
/// Dropping an uncommitted set (an error, an interrupt) removes the staging folder and
/// leaves `DIR` as it was. The commit first removes the set's manifest (e.g. `sweep.json`)
/// and the earlier set's members this set does not have (stale figures), then renames the
/// new members in, the manifest last: whenever the manifest is present, the members beside it
/// are the ones written with it. A member that is a symbolic link or a special file is written
/// through [`write_atomic`] (target replaced, device written in place); an input file of the
/// run is refused before anything is written.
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
    /// directory or an input of this run, or the write fails.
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
        let p = self.staging.path.join(name);
        let mut f = std::fs::File::create(&p)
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
        let regular_or_absent = |p: &Path| match std::fs::symlink_metadata(p) {
            Ok(m) => m.is_file(),
            Err(_) => true,
        };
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
                std::fs::rename(&from, &to)
                    .with_context(|| format!("renaming {} to {}", from.display(), to.display()))?;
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
/// once a complete one is committed). Errors are ignored.
pub fn remove_set(dir: &Path, members: &[&str]) {
    for m in members {
        let p = dir.join(m);
        if let Ok(md) = std::fs::symlink_metadata(&p) {
            if md.is_file() || md.file_type().is_symlink() {
                let _ = std::fs::remove_file(&p);
            }
        }
    }
    clean_stale(dir);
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

/// One CSV field: a number in full precision, empty when not finite (a `status` or
/// `termination` column says why). Used by every CSV the commands write.
pub fn csv_num(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.10e}")
    } else {
        String::new()
    }
}

/// A CSV field quoted when it holds a comma, a quote or a line break (RFC 4180).
pub fn csv_field(t: &str) -> String {
    if t.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", t.replace('"', "\"\""))
    } else {
        t.to_string()
    }
}
