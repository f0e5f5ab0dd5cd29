//! The study crate's seams as a front end uses them: notices as data, the observer's stages,
//! iterates and steps, the caller's cancellation, and the error kinds a front end maps.

use structured_h2::{Interrupt, IterationInfo};
use suspension_study::config::{load, parse};
use suspension_study::sweep::{self, SweepSpec};
use suspension_study::{ErrorKind, Notice, Observer, Silent, Study};

const QUARTER: &str = "[vehicle]\npreset = \"quarter-car\"\n";

/// Counts what a study reports.
#[derive(Default)]
struct Counter {
    stages: usize,
    iterations: usize,
    steps: usize,
    notices: Vec<Notice>,
}

impl Observer for Counter {
    fn stage(&mut self, _what: &str) {
        self.stages += 1;
    }
    fn iteration(&mut self, _what: &str, _info: &IterationInfo) {
        self.iterations += 1;
    }
    fn step(&mut self) {
        self.steps += 1;
    }
    fn notice(&mut self, notice: &Notice) {
        self.notices.push(notice.clone());
    }
}

#[test]
fn config_warnings_are_notices_not_output() {
    let text = format!("{QUARTER}[optimizer]\nstop = \"paper\"\ngradient_tolerance = 1e-9\n");
    let loaded = parse(&text, "cfg.toml").unwrap();
    assert_eq!(loaded.notices.len(), 1, "{:?}", loaded.notices);
    let n = &loaded.notices[0];
    assert_eq!(n.level, suspension_study::observer::Level::Warning);
    assert!(n.message.starts_with("cfg.toml: "), "{}", n.message);
    assert!(n.to_string().starts_with("warning: cfg.toml: "));
    // A clean config has none.
    assert!(parse(QUARTER, "cfg.toml").unwrap().notices.is_empty());
}

#[test]
fn a_searched_start_is_a_note_to_the_observer() {
    let text =
        format!("{QUARTER}[start]\nfind_stabilizing = true\n[start.values]\nk = 0.0\nc = 0.0\n");
    let study = Study::from_config(&parse(&text, "cfg.toml").unwrap()).unwrap();
    let mut obs = Counter::default();
    let d = study.optimize("opt", &study.theta0, &mut obs).unwrap();
    assert!(d.converged(), "{}", d.termination());
    assert!(obs.iterations > 0);
    assert!(
        obs.notices
            .iter()
            .any(|n| n.message.contains("searched a stabilizing start")),
        "{:?}",
        obs.notices
    );
}

#[test]
fn a_sweep_reports_one_step_per_speed_and_its_rows_as_data() {
    let study = Study::from_config(&parse(QUARTER, "cfg.toml").unwrap()).unwrap();
    let spec = SweepSpec {
        speeds: vec![10.0, 20.0, 30.0],
        fixed_at: 20.0,
        threads: Some(1),
    };
    let mut obs = Counter::default();
    let s = sweep::run(study, &spec, &mut obs).unwrap();
    assert!(s.complete());
    assert_eq!(obs.steps, 3);
    assert!(obs.stages >= 1 && obs.iterations > 0);
    let speeds: Vec<f64> = s.rows.iter().map(|r| r.speed).collect();
    assert_eq!(speeds, [10.0, 20.0, 30.0]);
    // The fixed design's speed is the fixed design itself.
    assert_eq!(s.rows[1].optimal_values, s.fixed.values);
    // Deterministic: the same sweep again gives the same evaluations and parameters.
    let again = sweep::run(
        Study::from_config(&parse(QUARTER, "cfg.toml").unwrap()).unwrap(),
        &spec,
        &mut Silent,
    )
    .unwrap();
    for (a, b) in s.rows.iter().zip(&again.rows) {
        assert_eq!(a.evaluations, b.evaluations);
        assert_eq!(a.optimal_values, b.optimal_values);
    }
    let doc = sweep::document(&s);
    assert_eq!(doc["complete"], serde_json::json!(true));
    assert_eq!(
        doc["points"][0]["optimal"]["evaluations"],
        serde_json::json!(s.rows[0].evaluations)
    );
}

#[test]
fn a_cancelled_sweep_comes_back_incomplete_with_what_it_finished() {
    let mut study = Study::from_config(&parse(QUARTER, "cfg.toml").unwrap()).unwrap();
    let stop = Interrupt::new();
    study.set_interrupt(stop.clone());
    stop.trigger();
    assert!(study.is_interrupted());
    let spec = SweepSpec {
        speeds: vec![10.0, 20.0],
        fixed_at: 20.0,
        threads: Some(1),
    };
    let s = sweep::run(study, &spec, &mut Silent).unwrap();
    assert!(s.interrupted);
    assert!(!s.complete());
    assert!(s.rows.is_empty(), "{} rows", s.rows.len());
    assert!(s.error.is_none());
}

#[test]
fn errors_keep_their_kind_and_chain() {
    // A start the rule refuses, with the search off: numerical, explained in config terms.
    let text =
        format!("{QUARTER}[start]\nfind_stabilizing = false\n[start.values]\nk = 0.0\nc = 0.0\n");
    let study = Study::from_config(&parse(&text, "cfg.toml").unwrap()).unwrap();
    let e = study
        .optimize("opt", &study.theta0, &mut Silent)
        .unwrap_err();
    assert_eq!(e.kind(), ErrorKind::Numerical, "{}", e.chain_message());
    let m = e.chain_message();
    assert!(m.starts_with("cfg.toml: "), "{m}");
    assert!(m.contains("start.find_stabilizing = false"), "{m}");
    // A bad field: input, naming the file and the field.
    let bad = parse("[road]\nspeed = -3\n", "cfg.toml")
        .and_then(|l| Study::from_config(&l))
        .unwrap_err();
    assert_eq!(bad.kind(), ErrorKind::Input);
    assert!(
        bad.chain_message().contains("cfg.toml"),
        "{}",
        bad.chain_message()
    );
    // A file that is not there: I/O.
    let missing = load(std::path::Path::new("/nonexistent/cfg.toml")).unwrap_err();
    assert_eq!(missing.kind(), ErrorKind::Io);
    assert!(
        missing.chain_message().contains("/nonexistent/cfg.toml"),
        "{}",
        missing.chain_message()
    );
}

#[test]
fn input_files_lists_what_a_study_reads() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let loaded = load(&root.join("examples/measured_road.toml")).unwrap();
    let files = loaded.input_files();
    assert_eq!(files[0], root.join("examples/measured_road.toml"));
    assert!(
        files.iter().any(|f| f.ends_with("measured_road.csv")),
        "{files:?}"
    );
}
