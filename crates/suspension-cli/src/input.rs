//! Reading the command's text inputs: a file, or standard input for `-`. Every file read is
//! registered ([`crate::output::register_input`]) so that no result is written over it.

use anyhow::{bail, Context, Result};
use std::path::Path;
use suspension_study::config::{self, is_stdin, Loaded, STDIN_SOURCE};

/// The name in messages and the text of an input: the file at `path`, or standard input when
/// `path` is `-` (read to its end). `what` names a file in errors (`config file`), `what_stdin`
/// the input read from standard input (`config`).
pub fn read(path: &Path, what: &str, what_stdin: &str) -> Result<(String, String)> {
    if is_stdin(path) {
        use std::io::Read;
        let mut text = String::new();
        std::io::stdin()
            .read_to_string(&mut text)
            .with_context(|| format!("cannot read the {what_stdin} from standard input (`-`)"))?;
        if text.trim().is_empty() {
            bail!("the {what_stdin} read from standard input (`-`) is empty");
        }
        return Ok((STDIN_SOURCE.to_string(), text));
    }
    let text = config::read_file(path, what)?;
    crate::output::register_input(path);
    Ok((path.display().to_string(), text))
}

/// Loads a config (a file, or standard input for `-`, whose relative paths are then taken
/// from the current folder), registers every file its study reads and prints the config's
/// warnings.
pub fn load_config(path: &Path) -> Result<Loaded> {
    let loaded = if is_stdin(path) {
        let (source, text) = read(path, "config file", "config")?;
        config::parse(&text, &source)?
    } else {
        config::load(path)?
    };
    for f in loaded.input_files() {
        crate::output::register_input(&f);
    }
    for n in &loaded.notices {
        eprintln!("{n}");
    }
    Ok(loaded)
}

/// What `optimize` and `evaluate` read: a vehicle config, or a network file (a top-level
/// `[network]` table, [`suspension_study::network`]).
pub enum StudyInput {
    /// A vehicle study's config.
    Config(Box<Loaded>),
    /// A network file: its name in messages and its text.
    Network {
        /// Path (or `<stdin>`).
        source: String,
        /// The TOML text.
        text: String,
    },
}

/// Reads a config or a network file ([`StudyInput`]), registering it as an input.
pub fn load_study_input(path: &Path) -> Result<StudyInput> {
    let (source, text) = read(path, "config file", "config")?;
    if suspension_study::network::is_network(&text) {
        return Ok(StudyInput::Network { source, text });
    }
    let loaded = if is_stdin(path) {
        config::parse(&text, &source)?
    } else {
        config::load(path)?
    };
    for f in loaded.input_files() {
        crate::output::register_input(&f);
    }
    for n in &loaded.notices {
        eprintln!("{n}");
    }
    Ok(StudyInput::Config(Box::new(loaded)))
}

/// The study of a loaded config, stopped by Ctrl-C ([`crate::interrupt::global`]), with its
/// notices printed.
pub fn open_study(loaded: &Loaded) -> Result<suspension_study::Study> {
    let mut study = suspension_study::Study::from_config(loaded)?;
    study.set_interrupt(crate::interrupt::global());
    for n in &study.notices {
        eprintln!("{n}");
    }
    Ok(study)
}

/// An observer that prints the notices on standard error (and shows no progress).
pub struct Stderr;

impl suspension_study::Observer for Stderr {
    fn notice(&mut self, notice: &suspension_study::Notice) {
        eprintln!("{notice}");
    }
}
