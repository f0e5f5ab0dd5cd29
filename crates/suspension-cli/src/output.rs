//! Output files: regular files are written atomically (temporary file in the same folder,
//! then rename), so an interrupted run never leaves a truncated JSON, CSV or SVG behind; a
//! symbolic link is followed and its target replaced; a character device, FIFO or socket
//! (`/dev/null`, a named pipe) is written directly, never replaced by a regular file; and no
//! file this run reads (its config, vehicle, plant or structure file, [`register_input`]) is
//! ever overwritten.

use anyhow::{bail, Context, Result};
use std::io::Write;
use std::path::{Path, PathBuf};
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

/// Writes `bytes` to `path`: `-` is standard output, a special file is written in place, a
/// symbolic link's target is replaced atomically, a regular file (or a new one) atomically.
/// Errors: the path is an input of this run ([`register_input`]) or a directory, or the write
/// fails (with the path).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    if path.as_os_str() == "-" {
        return print(&String::from_utf8_lossy(bytes));
    }
    let target = destination(path)?;
    if let Ok(c) = std::fs::canonicalize(&target) {
        if INPUTS.lock().map(|v| v.contains(&c)).unwrap_or(false) {
            bail!(
                "refusing to write {}: it is an input file of this run (choose another output path)",
                path.display()
            );
        }
    }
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
            return f
                .write_all(bytes)
                .and_then(|()| f.flush())
                .with_context(|| format!("writing {}", path.display()));
        }
    }
    let path = target.as_path();
    let tmp = temp_path(path)?;
    {
        let mut f =
            std::fs::File::create(&tmp).with_context(|| format!("creating {}", tmp.display()))?;
        f.write_all(bytes)
            .with_context(|| format!("writing {}", tmp.display()))?;
        f.sync_all().ok();
    }
    std::fs::rename(&tmp, path)
        .with_context(|| format!("renaming {} to {}", tmp.display(), path.display()))
}

/// Writes a CSV table (header + rows) atomically.
pub fn write_csv(path: &Path, header: &[String], rows: &[Vec<f64>]) -> Result<()> {
    let mut s = header.join(",");
    s.push('\n');
    for r in rows {
        let line: Vec<String> = r.iter().map(|v| format!("{v:.10e}")).collect();
        s.push_str(&line.join(","));
        s.push('\n');
    }
    write_atomic(path, s.as_bytes())
}

/// A temporary path beside `path` (same folder, so the final rename is atomic); creates the
/// folder if needed.
pub fn temp_path(path: &Path) -> Result<std::path::PathBuf> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => std::path::PathBuf::from("."),
    };
    std::fs::create_dir_all(&dir).with_context(|| format!("creating folder {}", dir.display()))?;
    let name = path
        .file_name()
        .with_context(|| format!("{} is not a file path", path.display()))?;
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().into_owned())
        .unwrap_or_default();
    // Keep the extension last: the bitmap backend picks the encoder from it.
    Ok(dir.join(format!(
        ".{}.{}.tmp.{ext}",
        name.to_string_lossy(),
        std::process::id()
    )))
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
