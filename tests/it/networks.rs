//! Network files through the binary: `suspension optimize|evaluate NETWORK.toml` (a top-level
//! `[network]` table), the table beside the reference values, the JSON document, standard
//! input, and a bad network refused with status 2 and the field named.

use crate::support::{run, stderr, stdout};

fn json_of(args: &[&str]) -> serde_json::Value {
    let o = run(args);
    assert!(o.status.success(), "{}", stderr(&o));
    serde_json::from_str(&stdout(&o)).unwrap()
}

#[test]
fn optimize_a_tmd_prints_the_optimum_beside_warburtons_values() {
    let o = run(&["optimize", "examples/tmd_warburton.toml"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(out.contains("Network: tmd_warburton"), "{out}");
    assert!(
        out.contains("reference") && out.contains("Warburton"),
        "{out}"
    );
    assert!(out.contains("primary_displacement"), "{out}");
    let doc = json_of(&["optimize", "examples/tmd_warburton.toml", "--json", "-"]);
    let k = doc["parameters"]["tmd_mount.k"]["value"].as_f64().unwrap();
    let k_ref = doc["reference"]["values"]["tmd_mount.k"].as_f64().unwrap();
    assert!((k - k_ref).abs() <= 1e-6 * k_ref, "{k} vs {k_ref}");
    assert_eq!(doc["optimizer"]["converged"], true);
    assert_eq!(doc["stable"], true);
    // The H2 norm is the root of Σ weight · RMS².
    let j: f64 = doc["outputs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|o| o["weight"].as_f64().unwrap() * o["rms"].as_f64().unwrap().powi(2))
        .sum();
    let h2 = doc["h2_norm"].as_f64().unwrap();
    assert!((h2 - j.sqrt()).abs() <= 1e-12 * h2);
}

#[test]
fn evaluate_a_network_from_standard_input_matches_the_file() {
    use std::io::Write;
    let text = std::fs::read_to_string(crate::support::root().join("examples/base_isolation.toml"))
        .unwrap();
    let from_file = json_of(&["evaluate", "examples/base_isolation.toml", "--json", "-"]);
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_suspension"))
        .args(["evaluate", "-", "--json", "-"])
        .current_dir(crate::support::root())
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(text.as_bytes())
        .unwrap();
    let o = child.wait_with_output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let from_stdin: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(from_file["h2_norm"], from_stdin["h2_norm"]);
    assert_eq!(from_file["outputs"], from_stdin["outputs"]);
    // The start design of the example: c = 200 N s/m on k = 1e4 N/m, m = 100 kg, q = 0.5:
    // σ_acc² = q (k/(2c) + c/(2m)).
    let acc = from_file["outputs"][1]["rms"].as_f64().unwrap();
    let exact = (0.5f64 * (1.0e4 / 400.0 + 200.0 / 200.0)).sqrt();
    assert!((acc - exact).abs() <= 1e-10 * exact, "{acc} vs {exact}");
}

#[test]
fn a_bad_network_exits_2_naming_the_field() {
    let dir = crate::support::tempdir("bad-network");
    let text = std::fs::read_to_string(crate::support::root().join("examples/tmd_warburton.toml"))
        .unwrap()
        .replace("mass = 0.05", "mass = 0.0");
    let path = crate::support::write(&dir, "bad.toml", &text);
    let o = run(&["optimize", &path]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("bodies.tmd.mass") && e.contains("bad.toml"),
        "{e}"
    );
}
