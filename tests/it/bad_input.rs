//! Bad input: exit status 2 and a message naming the file and the field.

use crate::support::{run, stderr, tempdir, write};

fn fails_naming(cfg_text: &str, name: &str, needles: &[&str]) {
    let dir = tempdir(name);
    let path = write(&dir, "bad.toml", cfg_text);
    let o = run(&["optimize", &path]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "{name}: expected exit 2, stderr: {}",
        stderr(&o)
    );
    let err = stderr(&o);
    assert!(
        err.contains("bad.toml"),
        "{name}: message does not name the file: {err}"
    );
    for n in needles {
        assert!(
            err.contains(n),
            "{name}: message does not mention `{n}`: {err}"
        );
    }
    assert!(o.stdout.is_empty(), "{name}: nothing on stdout on error");
}

#[test]
fn unknown_field_is_rejected() {
    fails_naming("[road]\nspeeed = 30.0\n", "unknown-field", &["speeed"]);
    fails_naming(
        "[vehicle]\npreset = \"quarter-car\"\n[vehicle.body]\nmas = 3.0\n",
        "unknown-vehicle-field",
        &["mas"],
    );
}

#[test]
fn negative_mass_is_rejected() {
    fails_naming(
        "[vehicle]\npreset = \"quarter-car\"\n[vehicle.body]\nmass = -300.0\n",
        "negative-mass",
        &["mass"],
    );
}

#[test]
fn missing_tyre_is_rejected() {
    let cfg = r#"
[vehicle]
name = "no tyre"
[vehicle.body]
mass = 300.0
[[vehicle.corners]]
name = "w"
x = 0.0
y = 0.0
unsprung_mass = 40.0
tyre_stiffness = 0.0
spring = 20000.0
damper = 1500.0
"#;
    fails_naming(cfg, "missing-tyre", &["tyre_stiffness"]);
}

#[test]
fn zero_speed_is_rejected() {
    fails_naming("[road]\nspeed = 0.0\n", "zero-speed", &["speed"]);
}

#[test]
fn unknown_preset_lists_valid_ones() {
    fails_naming(
        "[vehicle]\npreset = \"bicycle\"\n",
        "unknown-preset",
        &["bicycle", "full-car-8dof"],
    );
}

#[test]
fn unstable_start_is_reported() {
    // Searched by default (tests/it/messages.rs); refused on request.
    fails_naming(
        "[start]\nfind_stabilizing = false\n[start.values]\nkf = 0.0\nkr = 0.0\ncf = 0.0\ncr = 0.0\n",
        "unstable-start",
        &["stabiliz"],
    );
}

#[test]
fn bad_pade_order_and_class() {
    fails_naming("[road]\npade_order = 0\n", "pade-zero", &["pade_order"]);
    fails_naming("[road]\nclass = \"Z\"\n", "bad-class", &["class"]);
}

#[test]
fn missing_config_file_and_bad_plant() {
    let o = run(&["optimize", "does-not-exist.toml"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("does-not-exist.toml"));
    let dir = tempdir("bad-plant");
    let p = write(
        &dir,
        "plant.json",
        r#"{"A": [[-1, 0]], "B1": [[1]], "B2": [[1]], "C1": [[1]], "D12": [[0]], "C2": [[1]]}"#,
    );
    let o = run(&["plant", &p, "--structure", "full"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("`A`"), "{}", stderr(&o));
}

/// Standard output that cannot be written is an error (exit 2, a message naming standard
/// output), never a panic; a reader that closes the pipe early gets a quiet exit 141.
#[test]
fn unwritable_and_closed_standard_output() {
    use std::process::{Command, Stdio};
    let bin = env!("CARGO_BIN_EXE_suspension");
    if let Ok(full) = std::fs::OpenOptions::new().write(true).open("/dev/full") {
        for args in [&["presets"][..], &["example-config", "quarter-car"]] {
            let o = Command::new(bin)
                .args(args)
                .stdout(full.try_clone().unwrap())
                .output()
                .unwrap();
            let err = String::from_utf8_lossy(&o.stderr);
            assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
            assert!(
                err.contains("writing to standard output"),
                "{args:?}: {err}"
            );
            assert!(!err.contains("panicked"), "{args:?}: {err}");
        }
    }
    // A pipe whose reader is gone before the table is written (the read end is closed right
    // after the spawn, long before the child has started; a run that still won the race wrote
    // its table normally, so it is retried).
    let closed = (0..50).any(|_| {
        let mut child = Command::new(bin)
            .args(["presets"])
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stdout.take());
        let o = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.is_empty(), "{err}");
        assert!(matches!(o.status.code(), Some(141 | 0)), "{:?}", o.status);
        o.status.code() == Some(141)
    });
    assert!(closed, "never saw the closed pipe");
}

/// `--json` never destroys data: a character device is written in place (not replaced by a
/// regular file), a symbolic link keeps being a link and its target gets the document, and the
/// run's own config file is refused as an output (exit 2, the config unchanged).
#[test]
fn json_output_respects_devices_links_and_inputs() {
    use std::os::unix::fs::FileTypeExt;
    let bin = env!("CARGO_BIN_EXE_suspension");
    let root = crate::support::root();
    let cfg = root.join("examples/quarter_car.toml");
    let run_json = |out: &std::path::Path, config: &std::path::Path| {
        std::process::Command::new(bin)
            .arg("evaluate")
            .arg(config)
            .arg("--json")
            .arg(out)
            .output()
            .unwrap()
    };
    // A character device.
    let o = run_json(std::path::Path::new("/dev/null"), &cfg);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let ft = std::fs::metadata("/dev/null").unwrap().file_type();
    assert!(ft.is_char_device(), "/dev/null is no longer a device");
    // A symbolic link to a file in another folder.
    let dir = crate::support::tempdir("json-outputs");
    std::fs::create_dir_all(dir.join("real")).unwrap();
    let real = dir.join("real/result.json");
    std::fs::write(&real, "old").unwrap();
    let link = dir.join("link.json");
    std::os::unix::fs::symlink("real/result.json", &link).unwrap();
    let o = run_json(&link, &cfg);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(std::fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&real).unwrap()).unwrap();
    assert!(doc["h2_norm"].as_f64().unwrap() > 0.0, "{doc}");
    // The run's own config, directly and through a link.
    let own = dir.join("car.toml");
    std::fs::copy(&cfg, &own).unwrap();
    let before = std::fs::read_to_string(&own).unwrap();
    let own_link = dir.join("car-link.toml");
    std::os::unix::fs::symlink("car.toml", &own_link).unwrap();
    for out in [&own, &own_link] {
        let o = run_json(out, &own);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains("input file of this run"), "{err}");
        assert_eq!(std::fs::read_to_string(&own).unwrap(), before);
    }
    std::fs::remove_dir_all(&dir).ok();
}
