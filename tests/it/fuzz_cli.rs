//! Fuzzing the `suspension` binary end to end: random configurations
//! and plant JSONs, run by `optimize`, `evaluate`, `plant` and `sweep`, each writing to a random
//! kind of output path (a new file, an existing file, a symbolic link, a dangling link, a
//! folder, the run's own input file, `/dev/null`, a missing folder, `-`), and in two of five
//! cases interrupted by SIGINT (Ctrl-C) or killed by SIGKILL 0-200 ms after the start. Every
//! case checks:
//!
//! - **no panic**: the exit status is 0, 2 or the interruption code, never 101 or a signal,
//!   and standard error has no `panicked at`;
//! - **no data loss**: every file of the case folder that the run was not asked to write is
//!   byte-identical afterwards (the inputs above all); an output target holds either its old
//!   content or a complete, parseable result (never a truncated one), a symbolic link is still
//!   a link, `/dev/null` is still a character device;
//! - **no debris**: no hidden temporary file is left in the case folder (after a SIGKILL, once
//!   the same command has run again: the next run removes a killed run's temporaries).
//!
//! Cases: `FUZZ_CASES` (default 24, each one process start; the long run recorded in
//! docs/reliability.md is `FUZZ_CASES=2000 cargo test -p suspension-cli --test it fuzz_cli::`).

use crate::strategies::{mutated_config, plant_json, structure_json};
use proptest::prelude::*;
use std::collections::BTreeMap;
use std::fs;
use std::os::unix::fs::FileTypeExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

fn cases() -> u32 {
    test_support::cases::fuzz_cases(24)
}

/// What the output argument points at.
#[derive(Debug, Clone, Copy)]
enum Target {
    /// A file that does not exist yet.
    Fresh,
    /// An existing regular file with other content.
    Existing,
    /// A symbolic link to an existing file.
    Link,
    /// A symbolic link to a file that does not exist.
    Dangling,
    /// An existing folder.
    Folder,
    /// The run's own input (configuration or plant).
    Input,
    /// `/dev/null`.
    DevNull,
    /// A path under a folder that does not exist.
    MissingFolder,
    /// Standard output.
    Stdout,
}

/// The command under test.
#[derive(Debug, Clone)]
enum Run {
    Optimize(String),
    Evaluate(String),
    Sweep(String),
    Plant { plant: String, structure: String },
}

/// A signal sent to the run after a delay.
#[derive(Debug, Clone, Copy)]
enum Signal {
    /// Ctrl-C: the run must end cleanly (exit 130 or its normal status), no debris.
    Int,
    /// `kill -9`: nothing can be cleaned up, but nothing may be lost; the next run removes the
    /// debris.
    Kill,
}

fn signal() -> impl Strategy<Value = Option<(Signal, u64)>> {
    prop_oneof![
        3 => Just(None),
        1 => (30u64..200).prop_map(|ms| Some((Signal::Int, ms))),
        1 => (0u64..150).prop_map(|ms| Some((Signal::Kill, ms))),
    ]
}

const SENTINEL: &str = "precious data that no run may destroy\n";

fn target() -> impl Strategy<Value = Target> {
    prop::sample::select(vec![
        Target::Fresh,
        Target::Existing,
        Target::Link,
        Target::Dangling,
        Target::Folder,
        Target::Input,
        Target::DevNull,
        Target::MissingFolder,
        Target::Stdout,
    ])
}

/// A mutated configuration with a small iteration budget, so that a case takes well under a
/// second (a mutation may still override the budget).
fn budgeted(config: String) -> String {
    if config.contains("[optimizer]") {
        config
    } else {
        format!("{config}\n[optimizer]\nmax_iterations = 15\n")
    }
}

/// A shipped example (valid, so that the run gets as far as writing) or a mutated one.
fn config() -> impl Strategy<Value = String> {
    let examples: Vec<String> = [
        "quarter_car.toml",
        "half_car_pitch.toml",
        "paper_full_car.toml",
        "paper_full_car_active.toml",
        "three_axle_truck.toml",
    ]
    .iter()
    .map(|f| fs::read_to_string(crate::support::root().join("examples").join(f)).unwrap())
    .collect();
    prop_oneof![
        1 => prop::sample::select(examples),
        1 => mutated_config(),
    ]
    .prop_map(budgeted)
}

fn plant_case() -> impl Strategy<Value = (String, String)> {
    let example = (
        fs::read_to_string(crate::support::root().join("examples/plant.json")).unwrap(),
        fs::read_to_string(crate::support::root().join("examples/structure.json")).unwrap(),
    );
    prop_oneof![
        1 => Just(example),
        1 => (plant_json(), structure_json()),
    ]
}

fn run_strategy() -> impl Strategy<Value = Run> {
    prop_oneof![
        3 => config().prop_map(Run::Optimize),
        2 => config().prop_map(Run::Evaluate),
        1 => config().prop_map(Run::Sweep),
        2 => plant_case().prop_map(|(plant, structure)| Run::Plant { plant, structure }),
    ]
}

/// Every regular file and link under `dir` with its content (links: their target path).
fn snapshot(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(rd) = fs::read_dir(&d) else { continue };
        for e in rd.flatten() {
            let p = e.path();
            let Ok(ft) = e.file_type() else { continue };
            if ft.is_symlink() {
                let t = fs::read_link(&p).unwrap_or_default();
                out.insert(p, t.into_os_string().into_encoded_bytes());
            } else if ft.is_dir() {
                stack.push(p);
            } else {
                out.insert(p.clone(), fs::read(&p).unwrap_or_default());
            }
        }
    }
    out
}

/// `true` when `bytes` is a complete result: parseable JSON.
fn complete_json(bytes: &[u8]) -> bool {
    serde_json::from_slice::<serde_json::Value>(bytes).is_ok()
}

static CASE: AtomicUsize = AtomicUsize::new(0);

fn one_case(run: &Run, target: Target, signal: Option<(Signal, u64)>) -> Result<(), TestCaseError> {
    let n = CASE.fetch_add(1, Ordering::SeqCst);
    let dir = crate::support::tempdir(&format!("fuzz-cli-{n}"));
    // Inputs.
    let (args_in, input): (Vec<String>, PathBuf) = match run {
        Run::Optimize(c) | Run::Evaluate(c) | Run::Sweep(c) => {
            let p = dir.join("config.toml");
            fs::write(&p, c).unwrap();
            let cmd = match run {
                Run::Optimize(_) => "optimize",
                Run::Evaluate(_) => "evaluate",
                _ => "sweep",
            };
            (vec![cmd.into(), p.display().to_string()], p)
        }
        Run::Plant { plant, structure } => {
            let p = dir.join("plant.json");
            let s = dir.join("structure.json");
            fs::write(&p, plant).unwrap();
            fs::write(&s, structure).unwrap();
            (
                vec![
                    "plant".into(),
                    p.display().to_string(),
                    "--structure".into(),
                    s.display().to_string(),
                ],
                p,
            )
        }
    };
    // Bystanders: files the run must never touch.
    fs::write(dir.join("notes.txt"), SENTINEL).unwrap();
    let out_path: String = match target {
        Target::Fresh => dir.join("result.json").display().to_string(),
        Target::Existing => {
            let p = dir.join("result.json");
            fs::write(&p, SENTINEL).unwrap();
            p.display().to_string()
        }
        Target::Link => {
            let real = dir.join("real.json");
            fs::write(&real, SENTINEL).unwrap();
            let l = dir.join("link.json");
            std::os::unix::fs::symlink(&real, &l).unwrap();
            l.display().to_string()
        }
        Target::Dangling => {
            let l = dir.join("dangling.json");
            std::os::unix::fs::symlink(dir.join("nowhere.json"), &l).unwrap();
            l.display().to_string()
        }
        Target::Folder => {
            let d = dir.join("folder");
            fs::create_dir_all(&d).unwrap();
            fs::write(d.join("inside.txt"), SENTINEL).unwrap();
            d.display().to_string()
        }
        Target::Input => input.display().to_string(),
        Target::DevNull => "/dev/null".into(),
        Target::MissingFolder => dir.join("missing/result.json").display().to_string(),
        Target::Stdout => "-".into(),
    };
    let mut args = args_in;
    let sweep = matches!(run, Run::Sweep(_));
    if sweep {
        // The folder option gets the target; the JSON goes into it.
        args.extend(["--speeds".into(), "10,20".into(), "--quiet".into()]);
        args.extend(["--threads".into(), "1".into()]);
        args.extend(["--out".into(), out_path.clone()]);
    } else {
        args.extend(["--json".into(), out_path.clone()]);
    }
    let before = snapshot(&dir);

    let started = Instant::now();
    let spawn = || {
        Command::new(env!("CARGO_BIN_EXE_suspension"))
            .args(&args)
            .current_dir(&dir)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("the suspension binary runs")
    };
    let mut child = spawn();
    if let Some((sig, ms)) = signal {
        std::thread::sleep(Duration::from_millis(ms));
        let name = match sig {
            Signal::Int => "-INT",
            Signal::Kill => "-KILL",
        };
        let _ = Command::new("kill")
            .args([name, &child.id().to_string()])
            .status();
    }
    let killed = matches!(signal, Some((Signal::Kill, _)));
    // A case that hangs is a failure; give it 120 s (debug build, loaded machine).
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if started.elapsed() > Duration::from_secs(120) {
            let _ = child.kill();
            let _ = child.wait();
            return Err(TestCaseError::fail(format!("hang: {args:?}")));
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    let output = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    let code = status.code();
    prop_assert!(
        code.is_some() || killed,
        "killed by a signal: {args:?}\n{stderr}"
    );
    prop_assert!(
        !stderr.contains("panicked at") && code != Some(101),
        "panic: {args:?}\n{stderr}"
    );
    prop_assert!(
        matches!(code, Some(0) | Some(1) | Some(2) | Some(130)) || code.is_none(),
        "unexpected exit status {code:?}: {args:?}\n{stderr}"
    );
    let ok = code == Some(0);
    if std::env::var_os("FUZZ_TRACE").is_some() {
        let first = stderr.lines().next().unwrap_or("");
        eprintln!("TRACE {} {target:?} exit {code:?}: {first}", args[0]);
    }

    // No data loss.
    let after = snapshot(&dir);
    let targeted: Vec<PathBuf> = match target {
        Target::Fresh | Target::Existing => vec![dir.join("result.json")],
        Target::Link => vec![dir.join("real.json")],
        Target::Dangling => vec![dir.join("nowhere.json")],
        _ => vec![],
    };
    for (path, old) in &before {
        // A sweep writes its own files into the folder; anything else there must stay.
        let name = path.file_name().unwrap_or_default().to_string_lossy();
        let written_here = sweep
            && path.parent() == Some(dir.join("folder").as_path())
            && (name.starts_with("sweep") || name.starts_with("fig"));
        if targeted.contains(path) || written_here {
            continue;
        }
        prop_assert_eq!(
            after.get(path),
            Some(old),
            "{} changed or vanished: {:?}\n{}",
            path.display(),
            args,
            stderr
        );
    }
    if !sweep {
        for t in &targeted {
            match (before.get(t), after.get(t)) {
                (Some(_), None) => {
                    return Err(TestCaseError::fail(format!(
                        "{} vanished: {args:?}\n{stderr}",
                        t.display()
                    )))
                }
                (_, Some(bytes)) => prop_assert!(
                    bytes == SENTINEL.as_bytes() || complete_json(bytes),
                    "{} holds neither its old content nor a complete result: {:?}",
                    t.display(),
                    args
                ),
                (None, None) => {}
            }
        }
        if ok {
            for t in &targeted {
                let bytes = after.get(t);
                prop_assert!(
                    bytes.is_some_and(|b| complete_json(b)),
                    "exit 0 but {} is not a complete result: {args:?}",
                    t.display()
                );
            }
        }
        if matches!(target, Target::Link) {
            prop_assert!(fs::symlink_metadata(dir.join("link.json"))
                .unwrap()
                .file_type()
                .is_symlink());
        }
        if matches!(target, Target::Stdout) && ok {
            prop_assert!(complete_json(&output.stdout), "stdout JSON: {args:?}");
        }
    } else if ok && matches!(target, Target::Fresh | Target::Folder) {
        let json = fs::read(Path::new(&out_path).join("sweep.json")).unwrap_or_default();
        prop_assert!(complete_json(&json), "sweep.json incomplete: {args:?}");
    }
    let dev_null = fs::metadata("/dev/null").unwrap().file_type();
    prop_assert!(dev_null.is_char_device(), "/dev/null is no longer a device");
    // No debris: hidden temporary files. A killed run cannot clean up; the next run of the same
    // command must remove what it left.
    let after = if code.is_none() {
        let rerun = spawn().wait_with_output().unwrap();
        prop_assert!(rerun.status.code().is_some(), "rerun: {args:?}");
        snapshot(&dir)
    } else {
        after
    };
    for path in after.keys() {
        let name = path.file_name().unwrap_or_default().to_string_lossy();
        prop_assert!(
            !(name.starts_with('.') && name.contains("tmp")),
            "debris {} left by {args:?}",
            path.display()
        );
    }
    let _ = fs::remove_dir_all(&dir);
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(cases()))]

    #[test]
    fn the_binary_neither_panics_nor_loses_data(
        run in run_strategy(), target in target(), signal in signal()
    ) {
        one_case(&run, target, signal)?;
    }
}
