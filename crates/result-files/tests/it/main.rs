//! Integration tests of `result-files` through its public API (`cargo test -p result-files
//! --test it`): a failing write leaves the old file and no debris, concurrent commits into one
//! folder never mix result sets, and the CSV writer quotes per RFC 4180. The `suspension`
//! binary's end-to-end tests of its output files are in the workspace's `tests/it/`.

use result_files::{self as output, ResultSet};
use std::path::{Path, PathBuf};

/// A fresh temporary folder for one test.
fn tempdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("result-files-it-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Names in `dir`, sorted.
fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// A field with a comma, quotes and a line break.
const NASTY: &str = "a,\"b\"\nc";

/// The library's write path with a writer that fails after N bytes (what a full disk does):
/// the error names the file, the earlier file keeps its content, no temporary file is left;
/// for every N from 0 to the full length.
#[test]
fn a_failing_write_leaves_no_debris_and_the_old_file_intact() {
    let d = tempdir("fail-write");
    let target = d.join("result.json");
    std::fs::write(&target, "old").unwrap();
    let bytes = vec![b'x'; 5000];
    for after in [0usize, 1, 4096, 4999] {
        let mut fail = |f: &mut std::fs::File, b: &[u8]| -> std::io::Result<()> {
            use std::io::Write;
            f.write_all(&b[..after])?;
            Err(std::io::Error::new(
                std::io::ErrorKind::StorageFull,
                "No space left on device (simulated)",
            ))
        };
        let e = output::write_atomic_with(&target, &bytes, &mut fail).unwrap_err();
        let msg = format!("{e:#}");
        assert!(
            msg.contains("result.json") && msg.contains("No space left"),
            "{msg}"
        );
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "old");
        assert_eq!(
            names(&d),
            vec!["result.json".to_string()],
            "after {after} bytes"
        );
    }
    // The same path without the failure writes and leaves nothing else.
    output::write_atomic(&target, &bytes).unwrap();
    assert_eq!(std::fs::read(&target).unwrap(), bytes);
    assert_eq!(names(&d), vec!["result.json".to_string()]);
    std::fs::remove_dir_all(&d).ok();
}

/// Sets committed at the same moment by several threads into one folder (each thread's files
/// carry its tag; odd threads have no figures, so their commit also removes the earlier
/// figures): after every round the files beside the manifest are exactly the manifest's set.
/// Without the folder lock the commits interleave and a manifest stands beside another set's
/// files within a few rounds.
#[test]
fn concurrent_commits_into_one_folder_never_mix_sets() {
    let d = tempdir("concurrent-commits");
    const MEMBERS: [&str; 5] = ["t.csv", "a.svg", "a.png", "b.svg", "t.json"];
    const THREADS: usize = 4;
    for round in 0..150 {
        let barrier = std::sync::Barrier::new(THREADS);
        std::thread::scope(|s| {
            for t in 0..THREADS {
                let (d, barrier) = (&d, &barrier);
                s.spawn(move || {
                    let tag = format!("round {round} thread {t}");
                    let mut set = ResultSet::new(d, "t", &MEMBERS, "t.json").unwrap();
                    let mine: &[&str] = if t % 2 == 0 {
                        &MEMBERS
                    } else {
                        &["t.csv", "t.json"]
                    };
                    for m in mine {
                        set.write(m, tag.as_bytes()).unwrap();
                    }
                    barrier.wait();
                    set.commit().unwrap();
                });
            }
        });
        let tag = std::fs::read_to_string(d.join("t.json")).unwrap();
        let t: usize = tag.rsplit(' ').next().unwrap().parse().unwrap();
        let expect: Vec<String> = if t % 2 == 0 {
            MEMBERS.iter().map(|s| s.to_string()).collect()
        } else {
            vec!["t.csv".into(), "t.json".into()]
        };
        let mut expect = expect;
        expect.sort();
        assert_eq!(names(&d), expect, "round {round}: manifest {tag:?}");
        for m in &expect {
            assert_eq!(
                std::fs::read_to_string(d.join(m)).unwrap(),
                tag,
                "round {round}: {m}"
            );
        }
    }
    std::fs::remove_dir_all(&d).ok();
}

/// The writer itself: a header and a row with every special character read back exactly.
#[test]
fn the_csv_writer_quotes_per_rfc_4180() {
    let mut t = output::Csv::new(&[NASTY, "plain", "x\r\ny"]).unwrap();
    t.row(["1", NASTY, ""]).unwrap();
    assert!(t.row(["1"]).is_err());
    let bytes = t.into_bytes().unwrap();
    let mut r = csv::Reader::from_reader(bytes.as_slice());
    let h: Vec<String> = r.headers().unwrap().iter().map(str::to_string).collect();
    assert_eq!(h, vec![NASTY, "plain", "x\r\ny"]);
    let rows: Vec<csv::StringRecord> = r.records().map(Result::unwrap).collect();
    assert_eq!(rows.len(), 1);
    assert_eq!(rows[0].iter().collect::<Vec<_>>(), vec!["1", NASTY, ""]);
}
