//! Project chores, run as `cargo xtask <task>`.
use std::process::ExitCode;

fn main() -> ExitCode {
    let task = std::env::args().nth(1);
    eprintln!("usage: cargo xtask <task>\n\ntasks: (none yet; got {task:?})");
    ExitCode::from(2)
}
