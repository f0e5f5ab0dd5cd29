//! Output files under failure: a failing write (full disk) leaves no temporary file and the
//! earlier file intact, stale temporary files of a killed run are removed by the next run (and
//! nothing else is), a sweep's files are replaced as one set (no stale figures beside a new
//! CSV), and plots follow the output rules (links followed, inputs refused).

#![cfg(unix)]

use crate::support::{root, tempdir};
use std::path::Path;
use std::process::Command;
use suspension_cli::output;

const BIN: &str = env!("CARGO_BIN_EXE_suspension");

/// Names in `dir`, sorted.
fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// `--json /dev/full` (a device, written in place): exit 2 with a message naming it, no
/// panic, and the device is still a device.
#[test]
fn json_to_dev_full_is_an_error_not_debris() {
    use std::os::unix::fs::FileTypeExt;
    if !Path::new("/dev/full").exists() {
        eprintln!("no /dev/full here; skipped");
        return;
    }
    let o = Command::new(BIN)
        .args([
            "evaluate",
            "examples/quarter_car.toml",
            "--json",
            "/dev/full",
        ])
        .current_dir(root())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("/dev/full"), "{err}");
    let ft = std::fs::metadata("/dev/full").unwrap().file_type();
    assert!(ft.is_char_device());
}

/// A real full disk, end to end: inside a user namespace (`unshare -rm`, no root needed where
/// unprivileged user namespaces are enabled) a 1 MiB tmpfs holds an earlier `r.json` and an
/// earlier complete sweep set, then a filler file takes the rest of the space. A new
/// `optimize --json` and a new `sweep` into that folder fail with exit 2 naming the full disk;
/// the earlier files are unchanged and no temporary file or staging folder is left. Skipped
/// (with a note) where `unshare` cannot mount a tmpfs.
#[test]
fn full_disk_end_to_end_leaves_earlier_results_and_no_debris() {
    let probe = Command::new("unshare")
        .args([
            "-rm",
            "sh",
            "-c",
            "mount -t tmpfs -o size=64k none /tmp && echo ok",
        ])
        .output();
    if !probe.is_ok_and(|o| String::from_utf8_lossy(&o.stdout).contains("ok")) {
        eprintln!("unshare -rm cannot mount a tmpfs here; full-disk test skipped");
        return;
    }
    let d = tempdir("full-disk");
    let mnt = d.join("mnt");
    std::fs::create_dir_all(&mnt).unwrap();
    let empty = d.join("empty.toml");
    std::fs::write(&empty, "").unwrap();
    // The earlier sweep set of one speed (CSV + JSON, no figures: small enough for the tmpfs).
    let script = format!(
        r#"set -u
M={mnt}
D={dir}
mount -t tmpfs -o size=1m none "$M" || exit 90
printf old > "$M/r.json"
{bin} sweep {empty} --speeds 10 --quiet --out "$M/out" > /dev/null 2>&1 || exit 91
cp "$M/out/sweep.json" "$M/sweep.json.before"
head -c 2000000 /dev/zero > "$M/fill" 2>/dev/null
{bin} optimize examples/quarter_car.toml --json "$M/r.json" > /dev/null 2> "$D/err1" || echo "rc1=$?"
{bin} sweep {empty} --speeds 10,20 --quiet --out "$M/out" > /dev/null 2> "$D/err2" || echo "rc2=$?"
echo "err1: $(cat "$D/err1" | tr '\n' ' ')"
echo "err2: $(cat "$D/err2" | tr '\n' ' ')"
echo "top: $(ls -A "$M" | tr '\n' ' ')"
echo "out: $(ls -A "$M/out" | tr '\n' ' ')"
echo "r.json: $(cat "$M/r.json")"
cmp -s "$M/out/sweep.json" "$M/sweep.json.before" && echo "sweep.json unchanged"
"#,
        mnt = mnt.display(),
        dir = d.display(),
        bin = BIN,
        empty = empty.display(),
    );
    let o = Command::new("unshare")
        .args(["-rm", "sh", "-c", &script])
        .current_dir(root())
        .output()
        .unwrap();
    let log = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(
        o.status.success(),
        "{log}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(log.contains("rc1=2") && log.contains("rc2=2"), "{log}");
    let err1 = log.lines().find(|l| l.starts_with("err1:")).unwrap();
    assert!(
        err1.contains("r.json") && err1.contains("No space left"),
        "{log}"
    );
    let err2 = log.lines().find(|l| l.starts_with("err2:")).unwrap();
    assert!(err2.contains("No space left"), "{log}");
    assert!(
        log.contains("top: fill out r.json sweep.json.before \n"),
        "{log}"
    );
    assert!(log.contains("out: sweep.csv sweep.json \n"), "{log}");
    assert!(log.contains("r.json: old\n"), "{log}");
    assert!(log.contains("sweep.json unchanged"), "{log}");
    std::fs::remove_dir_all(&d).ok();
}

/// The pid of a process that has exited.
fn dead_pid() -> u32 {
    let mut c = Command::new("true").spawn().unwrap();
    let pid = c.id();
    c.wait().unwrap();
    pid
}

/// Temporary files and staging folders left by a killed run (its process gone) are removed
/// by the next run that writes into the folder; a live process's temporary file, the
/// files named like `.NAME.PID.tmp.EXT` (the program does not use that pattern, so they may be
/// a user's) and every other file stay.
#[test]
fn stale_debris_of_a_killed_run_is_removed_by_the_next_run() {
    let d = tempdir("stale-debris");
    let dead = dead_pid();
    let live = std::process::id();
    let stale = [format!(".r.json.suspension-tmp.{dead}.0")];
    let keep = [
        format!(".r.json.suspension-tmp.{live}.7"),
        ".r.json.suspension-tmp.x1.0".to_string(),
        ".hidden".to_string(),
        "notes.txt".to_string(),
        format!("r.json.suspension-tmp.{dead}.0"),
        format!(".fig4.png.{dead}.tmp.svg"),
        format!(".fig4.png.{dead}.tmp.png"),
        format!(".sweep.json.{dead}.tmp.json"),
    ];
    for n in stale.iter().chain(&keep) {
        std::fs::write(d.join(n), "debris?").unwrap();
    }
    // A staging folder of a killed sweep (marked as this program's).
    let staging = d.join(format!(".sweep.suspension-tmp.{dead}.3"));
    std::fs::create_dir_all(&staging).unwrap();
    std::fs::write(staging.join(output::STAGING_MARKER), "").unwrap();
    std::fs::write(staging.join("sweep.csv"), "half").unwrap();
    let o = Command::new(BIN)
        .args(["evaluate", "examples/quarter_car.toml", "--json"])
        .arg(d.join("r.json"))
        .current_dir(root())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("removed 2 stale temporary file(s)"), "{err}");
    let mut expect: Vec<String> = keep.to_vec();
    expect.push("r.json".into());
    expect.sort();
    assert_eq!(names(&d), expect);
    // The library's pattern: exactly the names this crate creates.
    assert_eq!(
        output::temp_owner(&format!(".a.b.suspension-tmp.{dead}.12")),
        Some(dead)
    );
    assert_eq!(output::temp_owner(".suspension-tmp.1.2"), None);
    assert_eq!(output::temp_owner(".a.suspension-tmp.1.2.png"), None);
    assert_eq!(output::temp_owner(&format!(".a.png.{dead}.tmp.png")), None);
    std::fs::remove_dir_all(&d).ok();
}

/// A sweep's files are one set: a later complete run with one speed (no figures) removes the
/// earlier run's figures instead of leaving them beside the new CSV and JSON; a figure that is
/// a symbolic link has its target replaced and stays a link; the folder's other files stay.
#[test]
fn a_sweep_set_is_replaced_as_a_whole() {
    let d = tempdir("sweep-set");
    let cfg = d.join("car.toml");
    std::fs::write(&cfg, "").unwrap();
    let out = d.join("out");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("mine.txt"), "user file").unwrap();
    std::fs::write(d.join("fig5-target.svg"), "old").unwrap();
    std::os::unix::fs::symlink("../fig5-target.svg", out.join("fig5.svg")).unwrap();
    let sweep = |speeds: &str| {
        let o = Command::new(BIN)
            .arg("sweep")
            .arg(&cfg)
            .args(["--speeds", speeds, "--quiet", "--out"])
            .arg(&out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    sweep("10,20");
    let all: Vec<&str> = suspension_cli::sweep::SET.to_vec();
    let mut expect: Vec<String> = all.iter().map(|s| s.to_string()).collect();
    expect.push("mine.txt".into());
    expect.sort();
    assert_eq!(names(&out), expect);
    assert!(std::fs::symlink_metadata(out.join("fig5.svg"))
        .unwrap()
        .file_type()
        .is_symlink());
    let svg = std::fs::read_to_string(d.join("fig5-target.svg")).unwrap();
    assert!(svg.starts_with("<svg"), "{}", &svg[..svg.len().min(40)]);
    sweep("15");
    assert_eq!(names(&out), vec!["mine.txt", "sweep.csv", "sweep.json"]);
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("sweep.json")).unwrap()).unwrap();
    assert_eq!(j["speeds"], serde_json::json!([15.0]));
    std::fs::remove_dir_all(&d).ok();
}

/// Plots go through the same output rules as JSON: a PNG that is a symbolic link has its
/// target replaced (a PNG now), and an input file of the run is refused as a plot path (here
/// the config itself is named `fig8.svg` inside `--out`).
#[test]
fn plots_follow_links_and_refuse_inputs() {
    let d = tempdir("plot-rules");
    let out = d.join("out");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(d.join("target.png"), "old").unwrap();
    std::os::unix::fs::symlink("../target.png", out.join("fig8.png")).unwrap();
    let cfg = d.join("car.toml");
    std::fs::write(&cfg, "").unwrap();
    let o = Command::new(BIN)
        .arg("freqresp")
        .arg(&cfg)
        .args(["--points", "20", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(std::fs::symlink_metadata(out.join("fig8.png"))
        .unwrap()
        .file_type()
        .is_symlink());
    let png = std::fs::read(d.join("target.png")).unwrap();
    assert_eq!(&png[..4], b"\x89PNG");
    // The config as a plot path.
    let own = out.join("fig8.svg");
    std::fs::write(&own, "").unwrap();
    let o = Command::new(BIN)
        .arg("freqresp")
        .arg(&own)
        .args(["--points", "20", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("input file of this run"), "{err}");
    assert_eq!(std::fs::read_to_string(&own).unwrap(), "");
    assert!(!names(&out).iter().any(|n| n.contains("suspension-tmp")));
    std::fs::remove_dir_all(&d).ok();
}
