//! Fuzzing the configuration and plant parsers with proptest: no panic, no hang, every
//! rejection an `Err` whose message names the source (`fuzz`).
//!
//! Targets (cases each: `FUZZ_CASES`, default 256; the long run recorded in docs/reliability.md
//! is `FUZZ_CASES=10000 cargo test -p suspension-study --test it fuzz::`):
//! - `config::parse` + `Problem::from_config` on (a) arbitrary strings, (b) structured
//!   mutations of valid configurations (random field names, numbers as TOML literals including
//!   `nan`, `inf`, `-1e308`, 0, negatives, Padé orders 0..=100, random speeds), (c) vehicle
//!   descriptions with random numbers (then the start design is evaluated);
//! - `config::parse_speeds` on arbitrary and speed-like strings;
//! - `plantcmd::parse_plant` / `parse_structure` on random JSON shapes (ragged rows, huge
//!   numbers, NaN tokens), then the evaluator at the start.

use crate::strategies::*;
use proptest::prelude::*;
use suspension_study::config::{parse, parse_speeds};
use suspension_study::user_plant::{parse_plant, parse_structure};
use suspension_study::Study as Problem;

fn cases() -> u32 {
    test_support::cases::fuzz_cases(256)
}

/// Parses and assembles; on success evaluates the start when `evaluate`. Every error must name
/// the source.
fn run_config(text: &str, evaluate: bool) -> Result<(), TestCaseError> {
    let trace = std::env::var_os("FUZZ_TRACE").is_some();
    let loaded = match parse(text, "fuzz") {
        Ok(l) => l,
        Err(e) => {
            let m = e.chain_message();
            prop_assert!(
                m.contains("fuzz"),
                "parse error does not name the source: {m}"
            );
            return Ok(());
        }
    };
    match Problem::from_config(&loaded) {
        Ok(p) => {
            if trace {
                eprintln!("TRACE problem ok");
            }
            prop_assert!(!p.points.is_empty());
            prop_assert!(p
                .points
                .iter()
                .all(|pt| pt.speed() > 0.0 && pt.speed().is_finite()));
            prop_assert_eq!(p.theta0.len(), p.names.len());
            prop_assert!(p.theta0.iter().all(|t| t.is_finite()));
            if evaluate {
                if let Ok(d) = p.evaluate("start", &p.theta0) {
                    prop_assert!(!d.cost.is_nan() && d.cost >= 0.0, "cost {}", d.cost);
                }
            }
        }
        Err(e) => {
            let m = e.chain_message();
            if trace {
                eprintln!("TRACE problem err: {}", m.lines().next().unwrap_or(""));
            }
            prop_assert!(m.contains("fuzz"), "error does not name the source: {m}");
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(cases()))]

    #[test]
    fn config_arbitrary_strings(text in any::<String>()) {
        run_config(&text, false)?;
    }

    #[test]
    fn config_toml_like_strings(text in "[\\[\\]a-z_=.\"0-9 \n-]{0,120}") {
        run_config(&text, false)?;
    }

    #[test]
    fn config_structured_mutations(text in mutated_config()) {
        run_config(&text, false)?;
    }

    #[test]
    fn config_random_vehicles(text in random_vehicle()) {
        run_config(&text, true)?;
    }

    #[test]
    fn speeds_never_panic(s in prop_oneof![any::<String>(), "[0-9:.,e+-]{0,16}".prop_map(String::from)]) {
        match parse_speeds(&s) {
            Ok(v) => {
                prop_assert!(!v.is_empty() && v.len() <= suspension_study::config::MAX_SPEEDS);
                prop_assert!(v.iter().all(|x| x.is_finite() && *x > 0.0));
            }
            Err(e) => prop_assert!(e.to_string().contains("--speeds")),
        }
    }

    #[test]
    fn plant_and_structure_json(plant in plant_json(), structure in structure_json(),
                                theta_scale in prop_oneof![Just(1.0), Just(1e150), Just(0.0)]) {
        let (p, _pf) = match parse_plant(&plant, "fuzz.json") {
            Ok(x) => x,
            Err(e) => {
                let m = e.chain_message();
                prop_assert!(m.contains("fuzz.json"), "{}", m);
                return Ok(());
            }
        };
        match parse_structure(&structure, "s.json", &p) {
            Ok((s, theta)) => {
                use structured_h2::GainStructure;
                prop_assert_eq!(theta.len(), s.n_params());
                let Ok(mut ev) = structured_h2::Evaluator::new(&p, &s) else { return Ok(()); };
                let t: Vec<f64> = theta.iter().map(|v| v * theta_scale).collect();
                let mut g = vec![0.0; t.len()];
                match ev.cost_and_gradient(&t, &mut g) {
                    Ok(j) => prop_assert!(!j.is_nan() && j >= 0.0),
                    Err(e) => prop_assert!(!e.to_string().is_empty()),
                }
            }
            Err(e) => {
                let m = e.chain_message();
                prop_assert!(m.contains("s.json"), "{}", m);
            }
        }
    }
}
