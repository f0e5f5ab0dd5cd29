//! Fuzzing network studies with proptest: the shipped network examples with random numbers
//! (0, negatives, `nan`, `inf`, huge and tiny values) in random places, random names in place
//! of names, and truncated texts — no panic, every rejection an `Err` naming the source, and
//! every accepted study evaluates its start to a cost that is never NaN (`+∞` for an unstable
//! or ill-posed loop). Cases: `FUZZ_CASES` (default 256).

use proptest::prelude::*;
use suspension_study::network::NetworkStudy;

const EXAMPLES: [&str; 7] = [
    "tmd_warburton.toml",
    "base_isolation.toml",
    "quarter_car_inerter.toml",
    "quarter_car_series_inerter.toml",
    "powertrain_mounts.toml",
    "powertrain_active_mount.toml",
    "seat.toml",
];

fn texts() -> Vec<String> {
    EXAMPLES
        .iter()
        .map(|n| std::fs::read_to_string(crate::root().join("examples").join(n)).unwrap())
        .collect()
}

const NUMBERS: [&str; 12] = [
    "0.0", "-1.0", "nan", "inf", "-inf", "1e308", "1e-300", "-1e-12", "3.5", "1e9", "2", "-0.0",
];
const NAMES: [&str; 6] = [
    "\"ground\"",
    "\"nothing\"",
    "\"\"",
    "\"tmd\"",
    "\"road\"",
    "\"body\"",
];

/// Replaces the `k`-th number token (or quoted string) of `text` with `with`.
fn replace_token(text: &str, k: usize, strings: bool, with: &str) -> String {
    let bytes = text.as_bytes();
    let mut spans = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        let c = bytes[i];
        if c == b'#' {
            while i < bytes.len() && bytes[i] != b'\n' {
                i += 1;
            }
        } else if strings && c == b'"' {
            let s = i;
            i += 1;
            while i < bytes.len() && bytes[i] != b'"' {
                i += 1;
            }
            spans.push((s, (i + 1).min(bytes.len())));
            i += 1;
        } else if !strings && (c.is_ascii_digit() || c == b'-') {
            let s = i;
            while i < bytes.len()
                && (bytes[i].is_ascii_alphanumeric() || matches!(bytes[i], b'.' | b'-' | b'+'))
            {
                i += 1;
            }
            spans.push((s, i));
        } else {
            i += 1;
        }
    }
    if spans.is_empty() {
        return text.to_string();
    }
    let (s, e) = spans[k % spans.len()];
    format!("{}{}{}", &text[..s], with, &text[e..])
}

fn check(text: &str) -> Result<(), TestCaseError> {
    match NetworkStudy::parse(text, "fuzz") {
        Ok(s) => {
            let d = s.evaluate("start", &s.plant.theta0);
            if let Ok(d) = d {
                prop_assert!(!d.cost.is_nan(), "cost NaN");
                prop_assert!(d.outputs.iter().all(|o| !o.rms.is_nan()), "RMS NaN");
            }
        }
        Err(e) => {
            let m = e.chain_message();
            prop_assert!(m.contains("fuzz"), "error does not name the source: {m}");
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: test_support::cases::fuzz_cases(256),
        ..ProptestConfig::default()
    })]

    #[test]
    fn random_numbers_in_network_examples(ex in 0usize..7, edits in proptest::collection::vec((any::<usize>(), 0usize..12), 1..4)) {
        let mut text = texts()[ex].clone();
        for (k, v) in edits {
            text = replace_token(&text, k, false, NUMBERS[v]);
        }
        check(&text)?;
    }

    #[test]
    fn random_names_in_network_examples(ex in 0usize..7, k in any::<usize>(), v in 0usize..6) {
        let text = replace_token(&texts()[ex], k, true, NAMES[v]);
        check(&text)?;
    }

    #[test]
    fn truncated_network_examples(ex in 0usize..7, cut in any::<usize>()) {
        let t = &texts()[ex];
        let mut n = cut % t.len();
        while !t.is_char_boundary(n) {
            n -= 1;
        }
        check(&t[..n])?;
    }
}
