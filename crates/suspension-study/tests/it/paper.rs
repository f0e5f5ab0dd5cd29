//! The study crate's copy of the paper's values (Zuo & Nayfeh 2003, Table 3 and eq. 39) against
//! the tests' reference, `test_support::paper`.

use test_support::paper::{Column, EQ39, TABLE3};

/// The study crate keeps its own copy of the paper's values (the CLI prints them, and
/// `suspension paper --json` hands them to `cargo xtask reproduce`): it must equal the tests'
/// reference, key by key, label, unit and value.
#[test]
fn the_studys_paper_values_are_the_reference_values() {
    let study: Vec<_> = suspension_study::paper::TABLE3
        .iter()
        .map(|&(key, label, unit, a, p, n)| (key, label, unit, [a, p, n]))
        .collect();
    let reference: Vec<_> = TABLE3
        .iter()
        .map(|r| (r.key, r.label, r.unit, Column::ALL.map(|c| r.value(c))))
        .collect();
    assert_eq!(study, reference);
    let study: Vec<_> = suspension_study::paper::EQ39.to_vec();
    let reference: Vec<_> = EQ39.iter().map(|p| (p.name, p.value, p.unit)).collect();
    assert_eq!(study, reference);
}
