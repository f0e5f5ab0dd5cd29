//! Data safety: the stale-temp cleaner only removes its own debris,
//! concurrent runs into one folder never mix their sets, a replaced file keeps its protection,
//! `--json` may not name another output of the run, CSV names are quoted per RFC 4180, and
//! duplicate plant `cost_names` are refused.

#![cfg(unix)]

use crate::support::{root, tempdir};
use std::os::unix::fs::{MetadataExt, PermissionsExt};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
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

/// The pid of a process that has exited.
fn dead_pid() -> u32 {
    let mut c = Command::new("true").spawn().unwrap();
    let pid = c.id();
    c.wait().unwrap();
    pid
}

fn run_in(dir: &Path, args: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap()
}

fn err(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn is_root() -> bool {
    nix::unistd::geteuid().is_root()
}

// ---------------------------------------------------------------------------------------------
// The cleaner deletes only what it created.

/// A user's files and folders that match the old `.NAME.PID.tmp.EXT` pattern with a dead
/// process id, and a user folder with the program's own tag but no staging marker, all survive
/// a run into their folder (the earlier cleaner removed the first three, the folders
/// recursively); a real staging folder of a killed run and an empty tagged folder are removed.
#[test]
fn stale_cleaner_never_deletes_what_it_did_not_create() {
    let d = tempdir("own-debris-only");
    let dead = dead_pid();
    // Files of the user.
    let user_files = [
        format!(".notes.{dead}.tmp.txt"),
        format!(".notes.txt.{dead}.tmp.txt"),
        format!(".draft.{dead}.tmp."),
    ];
    for n in &user_files {
        std::fs::write(d.join(n), "my notes").unwrap();
    }
    // A user folder matching the old pattern (`EXT` the extension of `NAME`), with content.
    let album = d.join(format!(".album.jpg.{dead}.tmp.jpg"));
    std::fs::create_dir_all(album.join("2024")).unwrap();
    std::fs::write(album.join("2024/beach.jpg"), "photo").unwrap();
    std::fs::write(album.join("cover.jpg"), "photo").unwrap();
    // A user folder with this program's tag, content, no marker.
    let backup = d.join(format!(".backup.suspension-tmp.{dead}.1"));
    std::fs::create_dir_all(&backup).unwrap();
    std::fs::write(backup.join("keep.txt"), "mine").unwrap();
    // A marked folder that holds a subfolder is not a staging folder either.
    let nested = d.join(format!(".sweep.suspension-tmp.{dead}.2"));
    std::fs::create_dir_all(nested.join("sub")).unwrap();
    std::fs::write(nested.join(output::STAGING_MARKER), "").unwrap();
    std::fs::write(nested.join("sub/data.txt"), "mine").unwrap();
    // Real debris: a staging folder of a killed run, an empty tagged folder, a temp file.
    let staging = d.join(format!(".sweep.suspension-tmp.{dead}.3"));
    std::fs::create_dir_all(&staging).unwrap();
    std::fs::write(staging.join(output::STAGING_MARKER), "").unwrap();
    std::fs::write(staging.join("sweep.csv"), "half").unwrap();
    std::fs::create_dir_all(d.join(format!(".front.suspension-tmp.{dead}.4"))).unwrap();
    std::fs::write(d.join(format!(".r.json.suspension-tmp.{dead}.5")), "half").unwrap();

    let o = Command::new(BIN)
        .args(["evaluate", "examples/quarter_car.toml", "--json"])
        .arg(d.join("r.json"))
        .current_dir(root())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", err(&o));
    assert!(
        err(&o).contains("removed 3 stale temporary file(s)"),
        "{}",
        err(&o)
    );
    let mut expect: Vec<String> = user_files.to_vec();
    expect.extend(
        [&album, &backup, &nested]
            .iter()
            .map(|p| p.file_name().unwrap().to_string_lossy().into_owned()),
    );
    expect.push("r.json".into());
    expect.sort();
    assert_eq!(names(&d), expect);
    for n in &user_files {
        assert_eq!(std::fs::read_to_string(d.join(n)).unwrap(), "my notes");
    }
    assert_eq!(
        std::fs::read_to_string(album.join("2024/beach.jpg")).unwrap(),
        "photo"
    );
    assert_eq!(
        std::fs::read_to_string(album.join("cover.jpg")).unwrap(),
        "photo"
    );
    assert_eq!(
        std::fs::read_to_string(backup.join("keep.txt")).unwrap(),
        "mine"
    );
    assert_eq!(
        std::fs::read_to_string(nested.join("sub/data.txt")).unwrap(),
        "mine"
    );
    // The old pattern is no longer the program's.
    assert_eq!(
        output::temp_owner(&format!(".notes.txt.{dead}.tmp.txt")),
        None
    );
    assert_eq!(
        output::temp_owner(&format!(".r.json.suspension-tmp.{dead}.5")),
        Some(dead)
    );
    std::fs::remove_dir_all(&d).ok();
}

// ---------------------------------------------------------------------------------------------
// Concurrent runs into one folder.

/// The sweep's files of one complete set, without `sweep.json` (its elapsed time differs).
fn sweep_files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    names(dir)
        .into_iter()
        .filter(|n| n != "sweep.json" && !n.starts_with('.') && n != "partial")
        .map(|n| {
            let b = std::fs::read(dir.join(&n)).unwrap();
            (n, b)
        })
        .collect()
}

/// Several concurrent `suspension sweep … --out same/` runs with different speeds (one with a
/// single speed, hence no figures): after each round every file beside `sweep.json` is the
/// file a run with that `sweep.json`'s speeds writes alone (byte for byte, figures included),
/// and no staging folder is left.
#[test]
fn concurrent_sweeps_into_one_folder_keep_each_set_whole() {
    let d = tempdir("concurrent-sweeps");
    let cfg = d.join("car.toml");
    std::fs::write(&cfg, "").unwrap();
    let settings = ["10,20", "10,30", "15", "12,20"];
    let sweep = |speeds: &str, out: &Path| {
        Command::new(BIN)
            .arg("sweep")
            .arg(&cfg)
            .args(["--speeds", speeds, "--quiet", "--out"])
            .arg(out)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap()
    };
    // Each setting alone: the reference files.
    let mut reference = Vec::new();
    for (i, s) in settings.iter().enumerate() {
        let out = d.join(format!("ref{i}"));
        assert!(sweep(s, &out).wait().unwrap().success());
        reference.push(sweep_files(&out));
    }
    let same = d.join("same");
    for round in 0..3 {
        let mut children: Vec<_> = settings.iter().map(|s| sweep(s, &same)).collect();
        for c in &mut children {
            assert!(c.wait().unwrap().success(), "round {round}");
        }
        let j: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(same.join("sweep.json")).unwrap())
                .unwrap();
        let speeds: Vec<String> = j["speeds"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| format!("{}", v.as_f64().unwrap()))
            .collect();
        let i = settings
            .iter()
            .position(|s| *s == speeds.join(","))
            .unwrap_or_else(|| panic!("speeds {speeds:?}"));
        let files = sweep_files(&same);
        let got: Vec<&String> = files.iter().map(|(n, _)| n).collect();
        let want: Vec<&String> = reference[i].iter().map(|(n, _)| n).collect();
        assert_eq!(
            got, want,
            "round {round}: files beside sweep.json of {}",
            settings[i]
        );
        for ((n, a), (_, b)) in files.iter().zip(&reference[i]) {
            assert!(
                a == b,
                "round {round}: {n} is not the file of run {}",
                settings[i]
            );
        }
        assert!(
            !names(&same).iter().any(|n| n.contains("suspension-tmp")),
            "{:?}",
            names(&same)
        );
    }
    std::fs::remove_dir_all(&d).ok();
}

// ---------------------------------------------------------------------------------------------
// The replaced file's protection.

/// `evaluate --json FILE` into `dir`.
fn evaluate_json(path: &Path) -> Output {
    Command::new(BIN)
        .args(["evaluate", "examples/quarter_car.toml", "--json"])
        .arg(path)
        .current_dir(root())
        .output()
        .unwrap()
}

/// A mode-444 file (of another user, and of our own) is refused with an error naming it and
/// stays as it was; so is a write-protected member of a sweep set, before anything changes.
#[test]
fn write_protected_targets_are_refused() {
    let d = tempdir("protected");
    let f = d.join("theirs.json");
    std::fs::write(&f, "old").unwrap();
    std::fs::set_permissions(&f, std::fs::Permissions::from_mode(0o444)).unwrap();
    if is_root() {
        std::os::unix::fs::chown(&f, Some(12345), Some(12345)).unwrap();
    }
    let mine = d.join("mine.json");
    std::fs::write(&mine, "old").unwrap();
    std::fs::set_permissions(&mine, std::fs::Permissions::from_mode(0o444)).unwrap();
    for p in [&f, &mine] {
        let o = evaluate_json(p);
        assert_eq!(o.status.code(), Some(2), "{}", err(&o));
        let e = err(&o);
        assert!(
            e.contains(&p.display().to_string()) && e.contains("write-protected"),
            "{e}"
        );
        assert_eq!(std::fs::read_to_string(p).unwrap(), "old");
        assert_eq!(std::fs::metadata(p).unwrap().mode() & 0o777, 0o444);
    }
    // A set member: the earlier set stays whole.
    let cfg = d.join("car.toml");
    std::fs::write(&cfg, "").unwrap();
    let out = d.join("sw");
    let sweep = |speeds: &str| {
        Command::new(BIN)
            .arg("sweep")
            .arg(&cfg)
            .args(["--speeds", speeds, "--quiet", "--out"])
            .arg(&out)
            .output()
            .unwrap()
    };
    assert!(sweep("10").status.success());
    let csv = out.join("sweep.csv");
    std::fs::set_permissions(&csv, std::fs::Permissions::from_mode(0o444)).unwrap();
    let before = std::fs::read(out.join("sweep.json")).unwrap();
    let o = sweep("20");
    assert_eq!(o.status.code(), Some(2), "{}", err(&o));
    assert!(err(&o).contains("sweep.csv") && err(&o).contains("write-protected"));
    assert_eq!(std::fs::read(out.join("sweep.json")).unwrap(), before);
    assert_eq!(names(&out), vec!["sweep.csv", "sweep.json"]);
    std::fs::remove_dir_all(&d).ok();
}

/// A replaced file keeps its mode (600 stays 600, also a set member), and as root its owner
/// and group; a file with a second hard link is replaced with a note on stderr, and the other
/// name keeps the earlier content.
#[test]
fn replaced_files_keep_mode_and_owner_and_broken_links_are_reported() {
    let d = tempdir("keep-mode");
    let secret = d.join("secret.json");
    std::fs::write(&secret, "old").unwrap();
    std::fs::set_permissions(&secret, std::fs::Permissions::from_mode(0o600)).unwrap();
    let o = evaluate_json(&secret);
    assert!(o.status.success(), "{}", err(&o));
    let m = std::fs::metadata(&secret).unwrap();
    assert_eq!(m.mode() & 0o7777, 0o600);
    assert!(std::fs::read_to_string(&secret).unwrap().starts_with('{'));
    // Group-writable file of another user (root keeps the owner).
    let shared = d.join("shared.json");
    std::fs::write(&shared, "old").unwrap();
    std::fs::set_permissions(&shared, std::fs::Permissions::from_mode(0o666)).unwrap();
    if is_root() {
        std::os::unix::fs::chown(&shared, Some(12345), Some(23456)).unwrap();
    }
    let o = evaluate_json(&shared);
    assert!(o.status.success(), "{}", err(&o));
    let m = std::fs::metadata(&shared).unwrap();
    assert_eq!(m.mode() & 0o7777, 0o666);
    if is_root() {
        assert_eq!((m.uid(), m.gid()), (12345, 23456));
    }
    assert!(std::fs::read_to_string(&shared).unwrap().starts_with('{'));
    // A hard link.
    let linked = d.join("linked.json");
    let other = d.join("other-name.json");
    std::fs::write(&linked, "old").unwrap();
    std::fs::hard_link(&linked, &other).unwrap();
    let o = evaluate_json(&linked);
    assert!(o.status.success(), "{}", err(&o));
    assert!(
        err(&o).contains("linked.json had 2 hard links")
            && err(&o).contains("keep the earlier content"),
        "{}",
        err(&o)
    );
    assert_eq!(std::fs::read_to_string(&other).unwrap(), "old");
    assert!(std::fs::read_to_string(&linked).unwrap().starts_with('{'));
    // A set member.
    let cfg = d.join("car.toml");
    std::fs::write(&cfg, "").unwrap();
    let out = d.join("sw");
    let sweep = |speeds: &str| {
        Command::new(BIN)
            .arg("sweep")
            .arg(&cfg)
            .args(["--speeds", speeds, "--quiet", "--out"])
            .arg(&out)
            .output()
            .unwrap()
    };
    assert!(sweep("10").status.success());
    std::fs::set_permissions(
        out.join("sweep.csv"),
        std::fs::Permissions::from_mode(0o600),
    )
    .unwrap();
    let o = sweep("20");
    assert!(o.status.success(), "{}", err(&o));
    assert_eq!(
        std::fs::metadata(out.join("sweep.csv")).unwrap().mode() & 0o7777,
        0o600
    );
    assert!(std::fs::read_to_string(out.join("sweep.csv"))
        .unwrap()
        .contains("2.0000000000e1"));
    std::fs::remove_dir_all(&d).ok();
}

// ---------------------------------------------------------------------------------------------
// `--json` naming another output of the run.

/// `--json` naming a file of the run's own output set (directly, through `..`, through a
/// symbolic link, in `partial/`, or the folder itself) is refused before anything runs: exit
/// 2, a message naming both, the earlier files unchanged and nothing new written.
#[test]
fn json_naming_another_output_of_the_run_is_refused() {
    let d = tempdir("json-collision");
    let cfg = d.join("car.toml");
    std::fs::write(&cfg, "").unwrap();
    let sw = d.join("sw");
    std::fs::create_dir_all(&sw).unwrap();
    std::fs::write(sw.join("sweep.csv"), "earlier").unwrap();
    std::os::unix::fs::symlink("sw/sweep.csv", d.join("link.json")).unwrap();
    let cases: [(&str, &str, PathBuf); 5] = [
        ("sweep", "sw", PathBuf::from("sw/sweep.csv")),
        ("sweep", "sw", PathBuf::from("sw/../sw/./fig4.png")),
        ("sweep", "sw", PathBuf::from("link.json")),
        ("sweep", "sw", PathBuf::from("sw/partial/sweep.json")),
        ("sweep", "sw", PathBuf::from("sw")),
    ];
    for (cmd, out, json) in &cases {
        let mut args = vec![*cmd, "car.toml", "--out", out, "--json"];
        let j = json.display().to_string();
        args.push(&j);
        if *cmd == "sweep" {
            args.extend(["--speeds", "10", "--quiet"]);
        }
        let o = run_in(&d, &args);
        let e = err(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {e}");
        assert!(
            e.contains("another output of this run") || e.contains("output folder of this run"),
            "{args:?}: {e}"
        );
        assert!(e.contains(&j), "{args:?}: {e}");
        assert_eq!(names(&sw), vec!["sweep.csv"], "{args:?}");
        assert_eq!(
            std::fs::read_to_string(sw.join("sweep.csv")).unwrap(),
            "earlier"
        );
    }
    // `simulate --profile … --json OUT/simulate.csv`.
    let (toml, prof) = (
        root().join("examples/measured_road.toml"),
        root().join("examples/measured_road.csv"),
    );
    let o = Command::new(BIN)
        .arg("simulate")
        .arg(&toml)
        .arg("--profile")
        .arg(&prof)
        .args(["--out", "sim", "--json", "sim/simulate.csv"])
        .current_dir(&d)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", err(&o));
    assert!(
        err(&o).contains("another output of this run"),
        "{}",
        err(&o)
    );
    assert!(!d.join("sim").exists());
    // A path beside the set is fine.
    let o = run_in(
        &d,
        &[
            "sweep",
            "car.toml",
            "--speeds",
            "10",
            "--quiet",
            "--out",
            "sw",
            "--json",
            "sw/mine.json",
        ],
    );
    assert!(o.status.success(), "{}", err(&o));
    assert!(sw.join("mine.json").exists());
    std::fs::remove_dir_all(&d).ok();
}

// ---------------------------------------------------------------------------------------------
// Names with commas, quotes and line breaks in CSV headers.

const NASTY: &str = "a,\"b\"\nc";

/// Reads a CSV file with the `csv` crate: header and rows; every row as long as the header.
fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut r = csv::Reader::from_path(path).unwrap();
    let header: Vec<String> = r.headers().unwrap().iter().map(str::to_string).collect();
    let rows: Vec<Vec<String>> = r
        .records()
        .map(|x| x.unwrap().iter().map(str::to_string).collect())
        .collect();
    assert!(!rows.is_empty(), "{}", path.display());
    for row in &rows {
        assert_eq!(row.len(), header.len(), "{}: {row:?}", path.display());
    }
    (header, rows)
}

/// A half car whose comfort point is named `a,"b"<newline>c` (outputs `comfort[a,"b"…]`):
/// `sweep.csv`, `simulate.csv`,
/// `freqresp.csv` and `front.csv` read back through the `csv` crate with every row as long as
/// the header and the exact names in the header.
#[test]
fn names_with_commas_quotes_and_newlines_round_trip_through_csv() {
    let d = tempdir("csv-names");
    let name_toml = "\"a,\\\"b\\\"\\nc\"";
    let cfg = format!(
        r#"[vehicle]
preset = "half-car-pitch"

[[vehicle.comfort_points]]
name = {name_toml}
x = 0.3

[road]
class = "B"
speed = 20.0

[structure]
kind = "passive"
"#
    );
    std::fs::write(d.join("car.toml"), &cfg).unwrap();
    let ok = |args: &[&str]| {
        let o = run_in(&d, args);
        assert!(o.status.success(), "{args:?}: {}", err(&o));
    };
    let point = format!("comfort[{NASTY}]");
    ok(&[
        "sweep", "car.toml", "--speeds", "20", "--quiet", "--out", "sw",
    ]);
    let (h, _) = read_csv(&d.join("sw/sweep.csv"));
    assert!(
        h.iter()
            .any(|c| c.starts_with(&format!("optimal_{point} "))),
        "{h:?}"
    );
    ok(&["simulate", "car.toml", "--duration", "2", "--out", "sim"]);
    let (h, _) = read_csv(&d.join("sim/simulate.csv"));
    assert!(
        h.iter().any(|c| c.starts_with(&format!("{point} "))),
        "{h:?}"
    );
    ok(&["freqresp", "car.toml", "--points", "20", "--out", "fr"]);
    let (h, _) = read_csv(&d.join("fr/freqresp.csv"));
    assert!(h.len() > 1, "{h:?}");
    ok(&[
        "front", "car.toml", "--y", &point, "--points", "3", "--quiet", "--out", "fo",
    ]);
    let (h, _) = read_csv(&d.join("fo/front.csv"));
    assert!(h.iter().any(|c| c.contains(&point)), "{h:?}");
    std::fs::remove_dir_all(&d).ok();
}

// ---------------------------------------------------------------------------------------------
// Duplicate plant `cost_names`.

/// A plant whose `cost_names` repeat a name is refused (exit 2, naming `cost_names` and both
/// entries), as a repeated parameter name is; distinct names pass.
#[test]
fn duplicate_plant_cost_names_are_refused() {
    let d = tempdir("cost-names");
    let text = std::fs::read_to_string(root().join("examples/plant.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let with = |names: serde_json::Value| {
        let mut v = v.clone();
        v["cost_names"] = names;
        let p = d.join("plant.json");
        std::fs::write(&p, serde_json::to_string(&v).unwrap()).unwrap();
        Command::new(BIN)
            .arg("plant")
            .arg(&p)
            .args([
                "--structure",
                "examples/structure.json",
                "--evaluate",
                "--json",
                "-",
            ])
            .current_dir(root())
            .output()
            .unwrap()
    };
    let o = with(serde_json::json!(["acc", "defl", "acc"]));
    let e = err(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(
        e.contains("cost_names") && e.contains("entry 2 `acc` repeats entry 0"),
        "{e}"
    );
    let o = with(serde_json::json!(["acc", "defl", "tyre"]));
    assert!(o.status.success(), "{}", err(&o));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let s = j.to_string();
    for n in ["acc", "defl", "tyre"] {
        assert!(s.contains(&format!("\"{n}\"")), "{s}");
    }
    std::fs::remove_dir_all(&d).ok();
}
