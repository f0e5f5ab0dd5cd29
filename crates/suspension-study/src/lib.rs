//! # suspension-study
//!
//! Design studies of vehicle suspensions by structured H2 optimization, for every front end
//! (the `suspension` command, the Python package, a web page): the config format
//! ([`config`]: parse, load with the list of files read, defaults, validation with line and
//! column and field paths), the resolved study ([`Study`]: vehicle, operating points, gain
//! structure, settings, constraints), designs, evaluation and optimization, speed sweeps,
//! trade-off fronts, frequency responses, time-domain simulations, road comparisons, user
//! plants, isolation networks ([`network`]: mounts, inerters, series elements, tuned mass
//! dampers from a network file), and the result documents.
//!
//! The crate never prints, holds no process-wide state, and reads or writes files only
//! through explicit load functions. Progress, warnings and notes go through an
//! [`Observer`] (every method has a default); cancellation is a
//! [`structured_h2::Interrupt`] the caller owns; errors are [`StudyError`] with their sources.
//!
//! ```
//! // The paper's problem is the default configuration.
//! let loaded = suspension_study::config::parse("", "<inline>")?;
//! let study = suspension_study::Study::from_config(&loaded)?;
//! let nominal = study.evaluate("nominal", &study.theta0)?;
//! assert!((nominal.reports[0].h2_norm - 7.142).abs() < 1e-3);
//! # Ok::<(), suspension_study::StudyError>(())
//! ```

/// `return Err(StudyError::Invalid(format!(…)))`.
macro_rules! bail {
    ($($arg:tt)*) => {
        return Err($crate::error::StudyError::Invalid(format!($($arg)*)))
    };
}

/// `StudyError::Invalid(format!(…))`.
macro_rules! invalid {
    ($($arg:tt)*) => {
        $crate::error::StudyError::Invalid(format!($($arg)*))
    };
}

pub mod bounds;
mod build;
pub mod config;
pub mod document;
pub mod error;
pub mod example;
pub mod freqresp;
pub mod front;
pub mod hardware;
pub mod network;
pub mod observer;
pub mod paper;
pub mod profile_run;
pub mod road;
pub mod simulate;
pub mod study;
pub mod sweep;
pub mod user_plant;

pub use error::{ErrorKind, Result, StudyError};
pub use observer::{Notice, Observer, Silent};
pub use study::{Design, Study};
