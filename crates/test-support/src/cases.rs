//! Case counts of the property tests and fuzz targets, scaled by one environment variable each
//! for a soak run.

/// Reads a case count from the environment variable `var`, or `default` when it is unset or not
/// a number.
fn from_env(var: &str, default: u32) -> u32 {
    std::env::var(var)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// Property-test case count: `default`, or `PROPTEST_CASES` when it is set, so that one
/// variable scales every property test for a soak run (`PROPTEST_CASES=2000 cargo test
/// --release`; proptest itself lets an explicit count win over the variable).
pub fn proptest_cases(default: u32) -> u32 {
    from_env("PROPTEST_CASES", default)
}

/// Fuzz-target case count: `default`, or `FUZZ_CASES` when it is set (the long run recorded in
/// docs/reliability.md is `FUZZ_CASES=10000 cargo test -p <crate> --test it fuzz::`).
pub fn fuzz_cases(default: u32) -> u32 {
    from_env("FUZZ_CASES", default)
}
