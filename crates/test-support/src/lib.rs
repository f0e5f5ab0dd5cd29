//! Test support shared by the workspace's test suites (a dev-dependency only, never published):
//!
//! - [`cases`]: the case-count knobs of the property tests and fuzz targets
//!   (`PROPTEST_CASES`, `FUZZ_CASES`);
//! - [`random`]: seeded matrix generators (uniform, stable of several kinds, PSD);
//! - [`paper`]: the reference values printed in Zuo & Nayfeh (2003): Table 2's nominal
//!   parameters, Table 3 and eq. (39), with one set of keys, labels and units.
//!
//! It depends on no workspace crate (only nalgebra and the seeded RNG), so that every crate,
//! lti-core included, can use it without a dependency cycle.

pub mod cases;
pub mod paper;
pub mod random;
