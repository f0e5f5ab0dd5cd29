//! Helpers: run the binary, write temporary files.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The workspace root (examples live there).
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Runs `suspension` with `args` from the workspace root.
pub fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_suspension"))
        .args(args)
        .current_dir(root())
        .output()
        .expect("the suspension binary runs")
}

/// Standard output as text.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Standard error as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A `[[designs]]` entry named `eq39` holding the paper's optimal passive parameters (eq. 39,
/// `test_support::paper::EQ39`).
pub fn eq39_design() -> String {
    let values: Vec<String> = test_support::paper::EQ39
        .iter()
        .map(|p| format!("{} = {:?}", p.name, p.value))
        .collect();
    format!(
        "[[designs]]\nname = \"eq39\"\nvalues = {{ {} }}\n",
        values.join(", ")
    )
}

/// A fresh temporary folder for one test.
pub fn tempdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("suspension-it-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Writes `text` to `dir/name` and returns the path as a string.
pub fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}
