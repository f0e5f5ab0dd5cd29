//! Ctrl-C: one process-wide [`structured_h2::Interrupt`] shared by every optimization of the
//! run.
//!
//! [`install`] sets the process's one Ctrl-C handler (the `ctrlc` crate allows one per
//! process). The first Ctrl-C (SIGINT) triggers [`global`]: every optimization holding it
//! (its `Settings::interrupt`, put in every study by [`crate::input::open_study`] through
//! `Study::set_interrupt`, and by the `plant` subcommand) ends before its next cost evaluation
//! at the best point so far
//! (`Termination::Interrupted`), a sweep starts no further speed, and the command writes what
//! is consistent and exits with [`EXIT_INTERRUPTED`]. A second Ctrl-C exits at once (status
//! [`EXIT_INTERRUPTED`]) after removing this run's temporary files
//! ([`crate::output::remove_pending`]).

use anyhow::{Context, Result};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::OnceLock;
use structured_h2::Interrupt;

/// Exit status of an interrupted run (128 + SIGINT, as a shell reports it).
pub const EXIT_INTERRUPTED: u8 = 130;

static GLOBAL: OnceLock<Interrupt> = OnceLock::new();
static INSTALLED: OnceLock<std::result::Result<(), String>> = OnceLock::new();
static PRESSES: AtomicUsize = AtomicUsize::new(0);

/// The process-wide interrupt flag (a clone sharing one flag).
pub fn global() -> Interrupt {
    GLOBAL.get_or_init(Interrupt::new).clone()
}

/// `true` once Ctrl-C was pressed (or [`global`] triggered otherwise).
pub fn is_triggered() -> bool {
    GLOBAL.get().is_some_and(Interrupt::is_triggered)
}

/// Installs the Ctrl-C handler (idempotent: later calls return the first call's result).
/// Errors: the handler could not be installed (another handler was set in this process).
pub fn install() -> Result<()> {
    INSTALLED
        .get_or_init(|| {
            let flag = global();
            ctrlc::set_handler(move || {
                if PRESSES.fetch_add(1, Ordering::SeqCst) == 0 {
                    flag.trigger();
                    eprintln!(
                        "\ninterrupted: stopping at the best point so far \
                         (press Ctrl-C again to exit at once)"
                    );
                } else {
                    crate::output::remove_pending();
                    eprintln!("interrupted again: exiting at once");
                    std::process::exit(i32::from(EXIT_INTERRUPTED));
                }
            })
            .map_err(|e| e.to_string())
        })
        .clone()
        .map_err(anyhow::Error::msg)
        .context("installing the Ctrl-C handler")
}
