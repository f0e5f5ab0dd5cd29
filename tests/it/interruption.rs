//! Ctrl-C (SIGINT, sent with the `kill` command) and budgets, end to end: an interrupted long
//! optimization (`plant`, `optimize`, the fixed-design phase of `sweep`) ends within moments at
//! its best point, says `interrupted`, reports termination `Interrupted` in its JSON and exits
//! with status 130; an interrupted sweep never replaces a complete earlier result set;
//! `plant --max-iterations/--time-limit`; progress lines on a non-terminal stderr.

#![cfg(unix)]

use crate::support::{root, tempdir};
use serde_json::Value;
use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_suspension");

/// A deterministic pseudo-random number in [-1, 1) (64-bit LCG; no dependency on `rand`'s
/// stream).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
    fn matrix(&mut self, r: usize, c: usize) -> Vec<Vec<f64>> {
        (0..r)
            .map(|_| (0..c).map(|_| self.next()).collect())
            .collect()
    }
}

/// A stable `n`-state generalized plant with 2 disturbances, 4 controls, 6 measurements and
/// `z = [3 outputs; u]`: `A = −(M Mᵀ/(2n) + I) + (S − Sᵀ)/2` has a negative definite symmetric
/// part, so `F = 0` stabilizes it. With `n = 200` a full-gain optimization (24 parameters)
/// takes about 400 evaluations, 15-20 s in the test profile: long enough to interrupt.
fn big_plant(dir: &Path, n: usize) -> PathBuf {
    let (nu, ny) = (4, 6);
    let mut g = Lcg(20261217);
    let m = g.matrix(n, n);
    let s = g.matrix(n, n);
    let mut a = vec![vec![0.0; n]; n];
    for i in 0..n {
        for j in 0..n {
            let mm: f64 = (0..n).map(|k| m[i][k] * m[j][k]).sum();
            a[i][j] =
                -0.5 * mm / n as f64 - f64::from(u8::from(i == j)) + 0.5 * (s[i][j] - s[j][i]);
        }
    }
    let mut c1 = g.matrix(3, n);
    c1.extend((0..nu).map(|_| vec![0.0; n]));
    let mut d12 = vec![vec![0.0; nu]; 3];
    d12.extend((0..nu).map(|i| (0..nu).map(|j| f64::from(u8::from(i == j))).collect()));
    let doc = serde_json::json!({
        "A": a, "B1": g.matrix(n, 2), "B2": g.matrix(n, nu), "C1": c1, "D12": d12,
        "C2": g.matrix(ny, n), "start_gain": vec![vec![0.0; ny]; nu],
    });
    let p = dir.join("plant.json");
    std::fs::write(&p, doc.to_string()).unwrap();
    p
}

/// A full car with 150 extra seats (≈ 330 states): one evaluation takes ~0.15-0.4 s in the
/// test profile, the passive optimization ~200 evaluations (30-70 s): a long optimization to
/// interrupt.
fn slow_config(dir: &Path) -> PathBuf {
    let base = String::from_utf8(
        Command::new(BIN)
            .args(["example-config", "full-car-8dof"])
            .output()
            .unwrap()
            .stdout,
    )
    .unwrap();
    let mut s = base;
    for i in 0..150 {
        s.push_str(&format!(
            "\n[[vehicle.seats]]\nname = \"s{i}\"\nmass = {}.0\nstiffness = {}.0\ndamping = {}.0\nx = {:.3}\ny = {:.2}\n",
            30 + i % 40,
            9000 + 100 * (i % 40),
            700 + 10 * (i % 40),
            -1.0 + 0.02 * i as f64,
            if i % 2 == 0 { 0.3 } else { -0.3 }
        ));
    }
    let p = dir.join("slow.toml");
    std::fs::write(&p, s).unwrap();
    p
}

/// A spawned run whose stderr is read line by line in a thread.
struct Running {
    child: Child,
    lines: mpsc::Receiver<String>,
    reader: std::thread::JoinHandle<()>,
}

fn spawn(args: &[&std::ffi::OsStr]) -> Running {
    let mut child = Command::new(BIN)
        .args(args)
        .current_dir(root())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let err = child.stderr.take().unwrap();
    let (tx, lines) = mpsc::channel();
    let reader = std::thread::spawn(move || {
        for l in BufReader::new(err).lines().map_while(Result::ok) {
            if tx.send(l).is_err() {
                break;
            }
        }
    });
    Running {
        child,
        lines,
        reader,
    }
}

impl Running {
    /// Waits (at most 120 s) for a stderr line starting with `prefix`; returns all lines so far.
    fn wait_for(&self, prefix: &str) -> Vec<String> {
        let mut seen = Vec::new();
        let deadline = Instant::now() + Duration::from_secs(120);
        while Instant::now() < deadline {
            match self.lines.recv_timeout(Duration::from_millis(100)) {
                Ok(l) => {
                    let hit = l.starts_with(prefix);
                    seen.push(l);
                    if hit {
                        return seen;
                    }
                }
                Err(mpsc::RecvTimeoutError::Timeout) => {}
                Err(mpsc::RecvTimeoutError::Disconnected) => break,
            }
        }
        panic!("no stderr line starting with `{prefix}`; got {seen:?}");
    }

    /// Sends SIGINT; returns (exit code, seconds from the signal to the exit, stdout, the
    /// remaining stderr lines).
    fn interrupt(mut self) -> (Option<i32>, f64, String, Vec<String>) {
        let t = Instant::now();
        let k = Command::new("kill")
            .args(["-INT", &self.child.id().to_string()])
            .status()
            .unwrap();
        assert!(k.success());
        let status = self.child.wait().unwrap();
        let secs = t.elapsed().as_secs_f64();
        let mut out = String::new();
        self.child
            .stdout
            .take()
            .unwrap()
            .read_to_string(&mut out)
            .unwrap();
        self.reader.join().unwrap();
        let rest: Vec<String> = self.lines.try_iter().collect();
        (status.code(), secs, out, rest)
    }
}

fn os(s: &str) -> &std::ffi::OsStr {
    std::ffi::OsStr::new(s)
}

fn json(p: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

/// Every file below `dir` (relative path → bytes).
fn snapshot(dir: &Path) -> std::collections::BTreeMap<PathBuf, Vec<u8>> {
    let mut m = std::collections::BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                m.insert(
                    p.strip_prefix(dir).unwrap().to_path_buf(),
                    std::fs::read(&p).unwrap(),
                );
            }
        }
    }
    m
}

/// A long `plant` run: the first progress line appears after about a second (stderr is a
/// pipe here), then SIGINT ends the run within moments at the best point so far, reported in
/// the table and the JSON with termination `Interrupted`; status 130.
#[test]
fn interrupted_plant_run_returns_the_best_point_at_once() {
    let d = tempdir("int-plant");
    let plant = big_plant(&d, 200);
    let out = d.join("r.json");
    // The start's H2 norm, for comparison.
    let start = d.join("start.json");
    let o = Command::new(BIN)
        .args([
            os("plant"),
            plant.as_os_str(),
            os("--structure"),
            os("full"),
        ])
        .args([os("--evaluate"), os("--json"), start.as_os_str()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let h2_start = json(&start)["h2_norm"].as_f64().unwrap();

    let r = spawn(&[
        os("plant"),
        plant.as_os_str(),
        os("--structure"),
        os("full"),
        os("--json"),
        out.as_os_str(),
    ]);
    let seen = r.wait_for("plant: ");
    // The plain progress line: `plant: iteration N, J = …, M evaluations (1 s)`.
    let line = seen.last().unwrap();
    assert!(
        line.contains("iteration") && line.contains("J = ") && line.ends_with(" s)"),
        "{line}"
    );
    let (code, secs, stdout, rest) = r.interrupt();
    let err = rest.join("\n");
    assert_eq!(code, Some(130), "stderr: {err}");
    assert!(err.contains("interrupted"), "{err}");
    // Each evaluation is ~15 ms of CPU time here (measured: 60 ms from the signal to the exit
    // on an idle machine); the bound leaves room for a loaded one. The whole uninterrupted
    // run takes 15-20 s.
    assert!(secs < 3.0, "the interrupted run took {secs:.2} s to end");
    let doc = json(&out);
    assert_eq!(doc["termination"], "Interrupted", "{doc}");
    assert_eq!(doc["converged"], false);
    let h2 = doc["h2_norm"].as_f64().unwrap();
    assert!(h2.is_finite() && h2 <= h2_start, "{h2} vs start {h2_start}");
    // Cut short: the uninterrupted run needs about 400 evaluations.
    assert!(doc["evaluations"].as_u64().unwrap() < 300, "{doc}");
    assert!(stdout.contains("Optimizer: Interrupted"), "{stdout}");
    std::fs::remove_dir_all(&d).ok();
}

/// The same for `optimize` on a config: Ctrl-C ends the one long optimization (no need to
/// wait for it), the JSON carries the best point and `Interrupted`.
#[test]
fn interrupted_optimize_run_returns_the_best_point() {
    let d = tempdir("int-optimize");
    let cfg = slow_config(&d);
    let out = d.join("r.json");
    let start = d.join("start.json");
    let o = Command::new(BIN)
        .args([
            os("evaluate"),
            cfg.as_os_str(),
            os("--json"),
            start.as_os_str(),
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let h2_start = json(&start)["h2_norm"].as_f64().unwrap();
    let r = spawn(&[
        os("optimize"),
        cfg.as_os_str(),
        os("--json"),
        out.as_os_str(),
    ]);
    r.wait_for("optimize: ");
    let (code, secs, _, rest) = r.interrupt();
    let err = rest.join("\n");
    assert_eq!(code, Some(130), "stderr: {err}");
    assert!(err.contains("interrupted"), "{err}");
    // After the signal the run finishes the evaluation in flight and evaluates the report at
    // the best point: for 330 states about 0.2 s of CPU time each, 0.5-1 s in all on an idle
    // machine; the bound leaves room for a heavily loaded one (measured 3.9 s at a load
    // average of 16 on 2 cores). The uninterrupted run takes about 200 evaluations, 30-70 s.
    assert!(secs < 15.0, "the interrupted run took {secs:.2} s to end");
    let doc = json(&out);
    assert_eq!(doc["termination"], "Interrupted", "{doc}");
    assert_eq!(doc["converged"], false);
    let h2 = doc["h2_norm"].as_f64().unwrap();
    assert!(h2.is_finite() && h2 <= h2_start, "{h2} vs start {h2_start}");
    assert!(doc["evaluations"].as_u64().unwrap() < 150, "{doc}");
    std::fs::remove_dir_all(&d).ok();
}

/// A complete sweep folder stays byte for byte as it was when a later sweep into it is
/// interrupted during its fixed-design optimization (before its first speed): no empty
/// files (no empty CSV and JSON beside the earlier figures), no partial set, no temporary
/// files.
#[test]
fn interrupted_sweep_leaves_a_complete_earlier_set_intact() {
    let d = tempdir("int-sweep");
    let quick = d.join("quick.toml");
    std::fs::write(&quick, "").unwrap();
    let out = d.join("out");
    let o = Command::new(BIN)
        .args([os("sweep"), quick.as_os_str(), os("--speeds"), os("10,20")])
        .args([os("--quiet"), os("--out"), out.as_os_str()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let before = snapshot(&out);
    assert!(before.contains_key(Path::new("fig4.png")) && before.len() == 10);
    assert_eq!(json(&out.join("sweep.json"))["complete"], true);

    let slow = slow_config(&d);
    let r = spawn(&[
        os("sweep"),
        slow.as_os_str(),
        os("--speeds"),
        os("10,20"),
        os("--threads"),
        os("1"),
        os("--out"),
        out.as_os_str(),
    ]);
    // Progress: `sweep: 0/2 fixed design at 30 m/s: …` while the fixed design runs.
    let seen = r.wait_for("sweep: ");
    assert!(
        seen.last().unwrap().contains("0/2 fixed design at 30 m/s"),
        "{seen:?}"
    );
    let (code, secs, _, rest) = r.interrupt();
    let err = rest.join("\n");
    assert_eq!(code, Some(130), "stderr: {err}");
    assert!(err.contains("interrupted"), "{err}");
    assert!(err.contains("nothing written"), "{err}");
    // As for `optimize`: the evaluation in flight and the report at the best point.
    assert!(secs < 15.0, "the interrupted sweep took {secs:.2} s to end");
    assert_eq!(snapshot(&out), before, "the earlier complete set changed");
    std::fs::remove_dir_all(&d).ok();
}

/// `plant --max-iterations` and `--time-limit` map onto the optimizer's budgets and end on
/// the matching termination with the best point; bad values are exit 2 naming the flag.
#[test]
fn plant_budgets() {
    let d = tempdir("plant-budgets");
    let plant = big_plant(&d, 200);
    let run = |extra: &[&str]| {
        let out = d.join("r.json");
        let _ = std::fs::remove_file(&out);
        let o = Command::new(BIN)
            .args([
                os("plant"),
                plant.as_os_str(),
                os("--structure"),
                os("full"),
            ])
            .args(extra)
            .arg("--json")
            .arg(&out)
            .output()
            .unwrap();
        (o, out)
    };
    let (o, out) = run(&["--max-iterations", "3"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let doc = json(&out);
    assert_eq!(doc["termination"], "MaxIterations", "{doc}");
    assert_eq!(doc["iterations"], 3, "{doc}");
    let (o, out) = run(&["--time-limit", "1"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let doc = json(&out);
    assert_eq!(doc["termination"], "TimeLimit", "{doc}");
    assert!(doc["h2_norm"].as_f64().unwrap().is_finite());
    for bad in [
        &["--time-limit", "0"][..],
        &["--time-limit=-1"],
        &["--time-limit", "nan"],
        &["--time-limit", "1e300"],
        &["--max-iterations", "0"],
    ] {
        let (o, _) = run(bad);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{bad:?}: {err}");
        let flag = bad[0].split('=').next().unwrap();
        assert!(err.contains(flag), "{bad:?}: {err}");
    }
    std::fs::remove_dir_all(&d).ok();
}

/// A second Ctrl-C exits at once: status 130, `exiting at once` on stderr, no JSON written
/// (the first Ctrl-C alone writes it, above) and no temporary file left in the folder.
#[test]
fn a_second_ctrl_c_exits_at_once() {
    let d = tempdir("int-twice");
    let cfg = slow_config(&d);
    let out = d.join("r.json");
    let mut r = spawn(&[
        os("optimize"),
        cfg.as_os_str(),
        os("--json"),
        out.as_os_str(),
    ]);
    r.wait_for("optimize: ");
    let pid = r.child.id().to_string();
    let int = || {
        let k = Command::new("kill").args(["-INT", &pid]).status().unwrap();
        assert!(k.success());
    };
    int();
    // The first Ctrl-C's message proves its handler ran; the run then still needs the
    // evaluation in flight and the report at the best point (~0.2 s of CPU time each).
    let seen = r.wait_for("interrupted: stopping");
    int();
    let status = r.child.wait().unwrap();
    r.reader.join().unwrap();
    let mut err: Vec<String> = seen;
    err.extend(r.lines.try_iter());
    let err = err.join("\n");
    assert_eq!(status.code(), Some(130), "{err}");
    assert!(err.contains("exiting at once"), "{err}");
    assert!(
        !out.exists(),
        "the JSON was written: the run did not exit at once\n{err}"
    );
    let left: Vec<String> = std::fs::read_dir(&d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains("suspension-tmp"))
        .collect();
    assert!(left.is_empty(), "{left:?}");
    std::fs::remove_dir_all(&d).ok();
}

/// Ctrl-C during `freqresp` on the 40-corner bus (100 000 frequencies, a count on stderr) ends
/// it at once with the frequencies done written to OUT/partial/, flagged partial, OUT
/// untouched, exit status 130.
#[test]
fn interrupted_freqresp_writes_the_frequencies_done() {
    let d = tempdir("int-freqresp");
    let out = d.join("out");
    let r = spawn(&[
        os("freqresp"),
        os("examples/bus_40_corners.toml"),
        os("--points"),
        os("100000"),
        os("--out"),
        out.as_os_str(),
    ]);
    let seen = r.wait_for("freqresp: ");
    assert!(
        seen.iter().any(|l| l.contains("/100000")),
        "a count of the frequencies: {seen:?}"
    );
    let (code, secs, stdout, rest) = r.interrupt();
    let err = rest.join("\n");
    assert_eq!(code, Some(130), "stderr: {err}");
    assert!(secs < 15.0, "took {secs:.2} s to end");
    assert!(stdout.contains("partial, interrupted"), "{stdout}");
    assert!(err.contains("(partial)"), "{err}");
    assert!(!out.join("freqresp.csv").exists());
    let text = std::fs::read_to_string(out.join("partial/freqresp.csv")).unwrap();
    let rows = text.lines().count() - 1;
    assert!(rows > 0 && rows < 100_000, "{rows} rows");
    std::fs::remove_dir_all(&d).ok();
}
