//! Output folders: created when missing, with a note on standard error naming each folder the
//! run created, so that a typo in `--out` does not go unnoticed.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The folders this run created (each noted once).
static CREATED: Mutex<BTreeSet<PathBuf>> = Mutex::new(BTreeSet::new());

/// `std::fs::create_dir_all(dir)`, printing `note: created output folder DIR` on standard
/// error when `dir` did not exist (once per folder and run).
pub fn create(dir: &Path) -> std::io::Result<()> {
    let existed = dir.exists();
    std::fs::create_dir_all(dir)?;
    if !existed {
        let fresh = CREATED
            .lock()
            .map(|mut s| s.insert(dir.to_path_buf()))
            .unwrap_or(true);
        if fresh {
            eprintln!(
                "note: created output folder {} (it did not exist)",
                dir.display()
            );
        }
    }
    Ok(())
}
