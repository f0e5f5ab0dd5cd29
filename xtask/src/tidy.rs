//! `cargo xtask tidy`: the layout rules of ARCHITECTURE.md that a program can check, in the
//! manner of rust-analyzer's `xtask/src/tidy.rs` (plain Rust walking the source tree).
//!
//! - **Dependency direction**: no crate under `crates/` depends (normal, dev, build or
//!   target-specific dependencies) on a front end (`suspension-cli`, `structured-h2-python`);
//!   a front end depending on another front end is the same violation. The library crates keep
//!   their layers ([`LAYERS`]: `lti-core` at the bottom, `suspension-study` at the top).
//! - **No printing in libraries**: no `println!`, `eprintln!`, `print!`, `eprint!` or `dbg!` in
//!   `crates/<library>/src/**/*.rs` (every crate but the front ends and their support crates,
//!   [`FRONT_END_SUPPORT`]), outside comments and `#[cfg(test)]` modules (inline
//!   `mod tests { … }`, which this codebase puts at the end of a file, and files declared by
//!   `#[cfg(test)] mod name;`). Examples, benches and tests may print.
//! - **File size**: no `.rs` file under `crates/*/src`, `crates/*/tests`, `tests/` or
//!   `xtask/src`, and no `.py` file under `crates/python`, longer than [`MAX_LINES`] lines.
//! - **No project history**: no `.rs`, `.md`, `.py` or `.toml` file (outside `target/`, hidden
//!   folders and `docs/figures/`) refers to numbered tickets or review rounds; history lives in
//!   git. See [`history_reference`] for the exact patterns.
//!
//! Every check takes the repository root, so the tests below run them on planted trees.

use std::fmt;
use std::path::{Path, PathBuf};

/// The crates that turn the library into a user interface; nothing may depend on them.
pub const FRONT_ENDS: [&str; 2] = ["suspension-cli", "structured-h2-python"];

/// Crates that serve front ends only (they may print and own process-wide registries):
/// no library crate of [`LAYERS`] may depend on them (none lists them), and the printing
/// check skips them.
pub const FRONT_END_SUPPORT: [&str; 1] = ["result-files"];

/// The layers of the library: each crate named here may depend (normal, dev or build) on the
/// workspace crates listed beside it and on no other crate under `crates/`. So `lti-core` knows
/// no road and no vehicle, `structured-h2` no vehicle, and nothing below the study crate
/// knows the study.
pub const LAYERS: [(&str, &[&str]); 7] = [
    ("test-support", &[]),
    ("lti-core", &["test-support"]),
    ("shaping-filters", &["lti-core", "test-support"]),
    ("structured-h2", &["lti-core", "test-support"]),
    (
        "vehicle-models",
        &[
            "lti-core",
            "shaping-filters",
            "structured-h2",
            "test-support",
        ],
    ),
    (
        "isolation-networks",
        &[
            "lti-core",
            "shaping-filters",
            "structured-h2",
            "test-support",
        ],
    ),
    (
        "suspension-study",
        &[
            "lti-core",
            "shaping-filters",
            "structured-h2",
            "vehicle-models",
            "isolation-networks",
            "test-support",
        ],
    ),
];

/// The longest source file allowed, in lines.
pub const MAX_LINES: usize = 900;

/// The macros a library module may not call: a library returns data (or reports through an
/// observer); the front ends decide what reaches the terminal.
const PRINT_MACROS: [&str; 5] = ["println", "eprintln", "print", "eprint", "dbg"];

/// One broken rule, at a file and line (1-based; 0 when the rule concerns a whole file that
/// could not be read).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Violation {
    /// Path relative to the checked root, with `/` separators.
    pub path: String,
    /// 1-based line.
    pub line: usize,
    /// Which check (`deps`, `print`, `size`, `history`) and what is wrong.
    pub message: String,
}

impl fmt::Display for Violation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}: {}", self.path, self.line, self.message)
    }
}

/// Runs every check on the tree at `root`.
pub fn check_all(root: &Path) -> Vec<Violation> {
    let mut v = check_dependency_direction(root);
    v.extend(check_no_print_in_libraries(root));
    v.extend(check_file_sizes(root));
    v.extend(check_no_history(root));
    v
}

/// `cargo xtask tidy`: prints each violation and fails when there is any.
pub fn tidy(root: &Path) -> Result<(), String> {
    let violations = check_all(root);
    for v in &violations {
        println!("{v}");
    }
    if violations.is_empty() {
        println!("tidy: dependency direction, printing, file sizes and history references: ok");
        Ok(())
    } else {
        Err(format!("tidy: {} violation(s)", violations.len()))
    }
}

fn rel(root: &Path, path: &Path) -> String {
    let p = path.strip_prefix(root).unwrap_or(path);
    p.components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect::<Vec<_>>()
        .join("/")
}

/// Every file under `dir` (sorted, recursive), skipping `target/`, `__pycache__/` and hidden
/// folders (`.git`, virtual environments such as `benches/.venv`).
fn walk(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    walk_into(dir, &mut out);
    out
}

fn walk_into(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    let mut entries: Vec<PathBuf> = entries.filter_map(|e| e.ok().map(|e| e.path())).collect();
    entries.sort();
    for path in entries {
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        if path.is_dir() {
            if name == "target" || name == "__pycache__" || name.starts_with('.') {
                continue;
            }
            walk_into(&path, out);
        } else {
            out.push(path);
        }
    }
}

fn has_ext(path: &Path, ext: &str) -> bool {
    path.extension().is_some_and(|e| e == ext)
}

fn read(root: &Path, path: &Path, out: &mut Vec<Violation>) -> Option<String> {
    match std::fs::read_to_string(path) {
        Ok(s) => Some(s),
        Err(e) => {
            out.push(Violation {
                path: rel(root, path),
                line: 0,
                message: format!("cannot read: {e}"),
            });
            None
        }
    }
}

/// A crate under `crates/`: its folder and package name.
struct Package {
    dir: PathBuf,
    name: String,
    manifest: PathBuf,
    text: String,
    table: toml::Table,
}

/// The packages under `crates/` whose `Cargo.toml` parses (a manifest that does not is a
/// violation of [`check_dependency_direction`]).
fn packages(root: &Path, out: &mut Vec<Violation>) -> Vec<Package> {
    let mut pkgs = Vec::new();
    let Ok(entries) = std::fs::read_dir(root.join("crates")) else {
        return pkgs;
    };
    let mut dirs: Vec<PathBuf> = entries.filter_map(|e| e.ok().map(|e| e.path())).collect();
    dirs.sort();
    for dir in dirs {
        let manifest = dir.join("Cargo.toml");
        if !manifest.is_file() {
            continue;
        }
        let Some(text) = read(root, &manifest, out) else {
            continue;
        };
        let table: toml::Table = match text.parse() {
            Ok(t) => t,
            Err(e) => {
                out.push(Violation {
                    path: rel(root, &manifest),
                    line: 1,
                    message: format!("deps: cannot parse manifest: {e}"),
                });
                continue;
            }
        };
        let Some(name) = table
            .get("package")
            .and_then(|p| p.get("name"))
            .and_then(|n| n.as_str())
            .map(str::to_owned)
        else {
            continue;
        };
        pkgs.push(Package {
            dir,
            name,
            manifest,
            text,
            table,
        });
    }
    pkgs
}

/// `(section, key, package)` of every dependency of a manifest: `[dependencies]`,
/// `[dev-dependencies]`, `[build-dependencies]` and their `[target.'…'.*]` forms. The package
/// is the `package = "…"` of a renamed dependency, else the key.
fn dependencies(table: &toml::Table) -> Vec<(String, String, String)> {
    const KINDS: [&str; 3] = ["dependencies", "dev-dependencies", "build-dependencies"];
    let mut deps = Vec::new();
    let mut add = |section: String, t: &toml::Table| {
        for (key, value) in t {
            let package = value
                .get("package")
                .and_then(|p| p.as_str())
                .unwrap_or(key)
                .to_owned();
            deps.push((section.clone(), key.clone(), package));
        }
    };
    for kind in KINDS {
        if let Some(t) = table.get(kind).and_then(|t| t.as_table()) {
            add(kind.to_owned(), t);
        }
    }
    if let Some(targets) = table.get("target").and_then(|t| t.as_table()) {
        for (cfg, t) in targets {
            for kind in KINDS {
                if let Some(d) = t.get(kind).and_then(|d| d.as_table()) {
                    add(format!("target.'{cfg}'.{kind}"), d);
                }
            }
        }
    }
    deps
}

/// The line of the manifest that declares dependency `key` (1 if not found).
fn line_of_key(text: &str, key: &str) -> usize {
    text.lines()
        .position(|l| {
            let l = l.trim_start();
            l.strip_prefix(key)
                .is_some_and(|rest| rest.starts_with([' ', '=', '.', '\t']))
                || l.strip_prefix(&format!("\"{key}\"")).is_some()
        })
        .map_or(1, |i| i + 1)
}

/// (a) No crate under `crates/` depends on a front end ([`FRONT_ENDS`]), and so no front end
/// depends on another; a library crate of [`LAYERS`] depends only on the workspace crates
/// listed for it.
pub fn check_dependency_direction(root: &Path) -> Vec<Violation> {
    let mut out = Vec::new();
    let pkgs = packages(root, &mut out);
    let workspace: Vec<&str> = pkgs.iter().map(|p| p.name.as_str()).collect();
    for pkg in &pkgs {
        let is_front_end = FRONT_ENDS.contains(&pkg.name.as_str());
        let layer = LAYERS.iter().find(|(n, _)| *n == pkg.name).map(|l| l.1);
        for (section, key, dep) in dependencies(&pkg.table) {
            if !FRONT_ENDS.contains(&dep.as_str()) {
                if let Some(allowed) = layer {
                    if workspace.contains(&dep.as_str()) && !allowed.contains(&dep.as_str()) {
                        out.push(Violation {
                            path: rel(root, &pkg.manifest),
                            line: line_of_key(&pkg.text, &key),
                            message: format!(
                                "deps: `{}` depends on `{dep}` ([{section}]), a crate of a \
                                 higher layer; it may use only {}",
                                pkg.name,
                                if allowed.is_empty() {
                                    "external crates".to_owned()
                                } else {
                                    format!("`{}`", allowed.join("`, `"))
                                }
                            ),
                        });
                    }
                }
                continue;
            }
            let what = if is_front_end {
                format!("front end `{}`", pkg.name)
            } else {
                format!("library crate `{}`", pkg.name)
            };
            out.push(Violation {
                path: rel(root, &pkg.manifest),
                line: line_of_key(&pkg.text, &key),
                message: format!(
                    "deps: {what} depends on the front end `{dep}` ([{section}]); front ends sit \
                     on top of the library crates and nothing depends on them"
                ),
            });
        }
    }
    out
}

/// The position of the first call of a [`PRINT_MACROS`] macro in `code`, with its name.
fn print_macro(code: &str) -> Option<(usize, &'static str)> {
    let bytes = code.as_bytes();
    let ident = |b: u8| b.is_ascii_alphanumeric() || b == b'_';
    let mut i = 0;
    while i < bytes.len() {
        if ident(bytes[i]) && (i == 0 || !ident(bytes[i - 1])) {
            let end = (i..bytes.len())
                .find(|&j| !ident(bytes[j]))
                .unwrap_or(bytes.len());
            let word = &code[i..end];
            if bytes.get(end) == Some(&b'!') {
                if let Some(m) = PRINT_MACROS.iter().find(|m| **m == word) {
                    return Some((i, m));
                }
            }
            i = end;
        } else {
            i += 1;
        }
    }
    None
}

/// Whether `rest` (what follows `#[cfg(test)]`) declares a module: `Some(true)` for an inline
/// `mod name {`, `Some(false)` for a file module `mod name;`.
fn test_module(rest: &str) -> Option<(bool, String)> {
    let rest = rest.trim_start();
    let rest = if let Some(r) = rest.strip_prefix("pub") {
        let r = r.trim_start();
        match r.strip_prefix('(') {
            Some(r) => r.split_once(')')?.1,
            None => r,
        }
    } else {
        rest
    };
    let rest = rest.trim_start().strip_prefix("mod ")?.trim_start();
    let name: String = rest
        .chars()
        .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
        .collect();
    let after = rest[name.len()..].trim_start();
    if after.starts_with(';') {
        Some((false, name))
    } else {
        Some((true, name))
    }
}

/// The lines of `text` that count as library code: everything before the first inline
/// `#[cfg(test)] mod … {` with comments removed, as `(line number, code)`; and the file
/// modules declared `#[cfg(test)] mod name;`.
fn library_lines(text: &str) -> (Vec<(usize, String)>, Vec<String>) {
    let lines: Vec<&str> = text.lines().collect();
    let mut code = Vec::new();
    let mut test_files = Vec::new();
    let mut in_block = false;
    let mut i = 0;
    while i < lines.len() {
        let line = lines[i];
        let trimmed = line.trim_start();
        if let Some(rest) = trimmed.strip_prefix("#[cfg(test)]") {
            // The item it applies to: on the same line, or the next line that is not blank,
            // a comment or another attribute.
            let target = if rest.trim().is_empty() {
                lines[i + 1..]
                    .iter()
                    .map(|l| l.trim_start())
                    .find(|l| !l.is_empty() && !l.starts_with("//") && !l.starts_with("#["))
                    .unwrap_or("")
            } else {
                rest
            };
            match test_module(target) {
                Some((true, _)) => break,
                Some((false, name)) => test_files.push(name),
                None => {}
            }
        }
        let mut s = line.to_owned();
        if in_block {
            match s.find("*/") {
                Some(e) => {
                    s = s[e + 2..].to_owned();
                    in_block = false;
                }
                None => {
                    i += 1;
                    continue;
                }
            }
        }
        if let Some(b) = s.find("/*") {
            match s[b..].find("*/") {
                Some(e) => s = format!("{}{}", &s[..b], &s[b + e + 2..]),
                None => {
                    s.truncate(b);
                    in_block = true;
                }
            }
        }
        if let Some(c) = s.find("//") {
            s.truncate(c);
        }
        code.push((i + 1, s));
        i += 1;
    }
    (code, test_files)
}

/// (b) No printing macro in the `src/` of a library crate (every crate under `crates/` that is
/// not a front end), outside comments and test modules.
pub fn check_no_print_in_libraries(root: &Path) -> Vec<Violation> {
    let mut out = Vec::new();
    for pkg in packages(root, &mut Vec::new()) {
        if FRONT_ENDS.contains(&pkg.name.as_str()) || FRONT_END_SUPPORT.contains(&pkg.name.as_str())
        {
            continue;
        }
        let files: Vec<PathBuf> = walk(&pkg.dir.join("src"))
            .into_iter()
            .filter(|p| has_ext(p, "rs"))
            .collect();
        let mut texts = Vec::new();
        let mut test_only: Vec<PathBuf> = Vec::new();
        for f in &files {
            let Some(text) = read(root, f, &mut out) else {
                continue;
            };
            let (code, test_files) = library_lines(&text);
            // A module's children live beside `lib.rs`/`main.rs`/`mod.rs`, else in a folder
            // named after the file.
            let stem = f.file_stem().map(|s| s.to_string_lossy().into_owned());
            let parent = f.parent().unwrap_or(root).to_path_buf();
            let base = match stem.as_deref() {
                Some("lib" | "main" | "mod") => parent,
                Some(s) => parent.join(s),
                None => parent,
            };
            for name in test_files {
                test_only.push(base.join(format!("{name}.rs")));
                test_only.push(base.join(&name));
            }
            texts.push((f.clone(), code));
        }
        for (f, code) in texts {
            if test_only.iter().any(|t| f.starts_with(t)) {
                continue;
            }
            for (line, s) in code {
                if let Some((_, m)) = print_macro(&s) {
                    out.push(Violation {
                        path: rel(root, &f),
                        line,
                        message: format!(
                            "print: `{m}!` in library crate `{}`: a library returns data or \
                             reports through an observer; printing belongs to the front ends",
                            pkg.name
                        ),
                    });
                }
            }
        }
    }
    out
}

/// (c) No source file longer than [`MAX_LINES`] lines.
pub fn check_file_sizes(root: &Path) -> Vec<Violation> {
    let mut files: Vec<PathBuf> = Vec::new();
    let rs = |dir: PathBuf| walk(&dir).into_iter().filter(|p| has_ext(p, "rs"));
    if let Ok(entries) = std::fs::read_dir(root.join("crates")) {
        let mut dirs: Vec<PathBuf> = entries.filter_map(|e| e.ok().map(|e| e.path())).collect();
        dirs.sort();
        for dir in dirs {
            files.extend(rs(dir.join("src")));
            files.extend(rs(dir.join("tests")));
        }
    }
    files.extend(rs(root.join("tests")));
    files.extend(rs(root.join("xtask").join("src")));
    files.extend(
        walk(&root.join("crates").join("python"))
            .into_iter()
            .filter(|p| has_ext(p, "py")),
    );
    files.sort();
    files.dedup();
    let mut out = Vec::new();
    for f in files {
        let Some(text) = read(root, &f, &mut out) else {
            continue;
        };
        let n = text.lines().count();
        if n > MAX_LINES {
            out.push(Violation {
                path: rel(root, &f),
                line: MAX_LINES + 1,
                message: format!("size: {n} lines, more than {MAX_LINES}: split the file by job"),
            });
        }
    }
    out
}

/// The word at `i` of `s` (ASCII-lowercased) starts at a word boundary.
fn boundary_before(s: &[u8], i: usize) -> bool {
    i == 0 || !(s[i - 1].is_ascii_alphanumeric() || s[i - 1] == b'_')
}

fn boundary_after(s: &[u8], i: usize) -> bool {
    i >= s.len() || !(s[i].is_ascii_alphanumeric() || s[i] == b'_')
}

/// Other projects whose tickets the docs may cite ("nalgebra issues …"): a fact about a
/// dependency, not this project's history.
const EXTERNAL_TRACKERS: [&str; 8] = [
    "nalgebra",
    "faer",
    "pyo3",
    "numpy",
    "scipy",
    "maturin",
    "criterion",
    "rust",
];

/// Whether the word before a ticket reference (the end of `before`) names another project.
fn external_tracker(before: &str) -> bool {
    let word = before
        .trim_end()
        .rsplit(|c: char| !(c.is_ascii_alphanumeric() || c == '_' || c == '-'))
        .next()
        .unwrap_or("");
    EXTERNAL_TRACKERS.contains(&word)
}

/// A reference to the project's history in `line`, if any: a ticket number (the word `issue`
/// or `issues`, then optional blanks, `-` or `#`, then a digit: the regex
/// `(?i)\bissues?[\s-]*#?\d`, unless the word before it is one of [`EXTERNAL_TRACKERS`]), or
/// a review round (`(?i)\bround\s+(one|two|three|four|\d+)\b`). Returns the matched text.
pub fn history_reference(line: &str) -> Option<String> {
    let lower = line.to_ascii_lowercase();
    let s = lower.as_bytes();
    let skip_blanks = |mut j: usize| {
        while j < s.len() && (s[j] == b' ' || s[j] == b'\t') {
            j += 1;
        }
        j
    };
    for (i, _) in lower.match_indices("issue") {
        if !boundary_before(s, i) || external_tracker(&lower[..i]) {
            continue;
        }
        let mut j = i + "issue".len();
        if s.get(j) == Some(&b's') {
            j += 1;
        }
        while j < s.len() && matches!(s[j], b' ' | b'\t' | b'-') {
            j += 1;
        }
        if s.get(j) == Some(&b'#') {
            j += 1;
        }
        if s.get(j).is_some_and(u8::is_ascii_digit) {
            let end = (j..s.len())
                .find(|&k| !s[k].is_ascii_digit())
                .unwrap_or(s.len());
            return Some(line[i..end].to_owned());
        }
    }
    for (i, _) in lower.match_indices("round") {
        let after = i + "round".len();
        if !boundary_before(s, i) || !s.get(after).is_some_and(|b| *b == b' ' || *b == b'\t') {
            continue;
        }
        let j = skip_blanks(after);
        for word in ["one", "two", "three", "four"] {
            if lower[j..].starts_with(word) && boundary_after(s, j + word.len()) {
                return Some(line[i..j + word.len()].to_owned());
            }
        }
        let end = (j..s.len())
            .find(|&k| !s[k].is_ascii_digit())
            .unwrap_or(s.len());
        if end > j && boundary_after(s, end) {
            return Some(line[i..end].to_owned());
        }
    }
    None
}

/// (d) No reference to the project's history ([`history_reference`]) in the `.rs`, `.md`, `.py`
/// and `.toml` files of the repository (outside `target/`, hidden folders and `docs/figures/`).
pub fn check_no_history(root: &Path) -> Vec<Violation> {
    let figures = root.join("docs").join("figures");
    let mut out = Vec::new();
    for f in walk(root) {
        if f.starts_with(&figures) || !["rs", "md", "py", "toml"].iter().any(|e| has_ext(&f, e)) {
            continue;
        }
        let Some(text) = read(root, &f, &mut out) else {
            continue;
        };
        for (i, line) in text.lines().enumerate() {
            if let Some(m) = history_reference(line) {
                out.push(Violation {
                    path: rel(root, &f),
                    line: i + 1,
                    message: format!(
                        "history: `{m}` refers to the project's history; state the fact \
                         (history lives in git)"
                    ),
                });
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A planted repository in its own temporary folder, removed on drop.
    struct Tree(PathBuf);

    impl Tree {
        fn new(tag: &str) -> Tree {
            use std::sync::atomic::{AtomicUsize, Ordering};
            static N: AtomicUsize = AtomicUsize::new(0);
            let dir = std::env::temp_dir().join(format!(
                "xtask-tidy-{}-{}-{tag}",
                std::process::id(),
                N.fetch_add(1, Ordering::Relaxed)
            ));
            let _ = std::fs::remove_dir_all(&dir);
            let t = Tree(dir);
            // A clean workspace: two libraries, the two front ends on top of them.
            t.file("Cargo.toml", "[workspace]\nmembers = [\"crates/*\"]\n");
            t.manifest(
                "lti-core",
                "lti-core",
                "[dependencies]\nnalgebra = \"0.35\"\n",
            );
            t.manifest(
                "vehicle-models",
                "vehicle-models",
                "[dependencies]\nlti-core.workspace = true\n\n[dev-dependencies]\ntest-support = { path = \"../test-support\" }\n",
            );
            t.manifest(
                "suspension-cli",
                "suspension-cli",
                "[dependencies]\nvehicle-models.workspace = true\n",
            );
            t.manifest(
                "python",
                "structured-h2-python",
                "[dependencies]\nvehicle-models.workspace = true\n",
            );
            t.file(
                "crates/lti-core/src/lib.rs",
                "//! Docs may say println!(\"x\").\n\
                 /// Returns one.\npub fn one() -> f64 {\n    1.0 // no dbg!(x) here\n}\n\
                 /* a block comment: eprintln!(\"no\") */\n\
                 #[cfg(test)]\nmod testutil;\n\n\
                 #[cfg(test)]\nmod tests {\n    #[test]\n    fn t() {\n        println!(\"tests may print\");\n    }\n}\n",
            );
            t.file(
                "crates/lti-core/src/testutil.rs",
                "pub fn show() {\n    eprintln!(\"test-only module\");\n}\n",
            );
            t.file(
                "crates/lti-core/examples/demo.rs",
                "fn main() {\n    println!(\"examples may print\");\n}\n",
            );
            t.file(
                "crates/suspension-cli/src/main.rs",
                "fn main() {\n    println!(\"front ends print\");\n}\n",
            );
            t.file("tests/it/main.rs", &"// a line\n".repeat(MAX_LINES));
            t.file(
                "docs/guide.md",
                "# Guide\n\nAround 12 m/s the sweep rounds up; the tissue 3 layer.\n",
            );
            t.file(
                "docs/figures/fig1.svg.md",
                &format!("{} 1 (figures are skipped)\n", "issue"),
            );
            t
        }

        fn file(&self, path: &str, text: &str) {
            let p = self.0.join(path);
            std::fs::create_dir_all(p.parent().unwrap()).unwrap();
            std::fs::write(p, text).unwrap();
        }

        fn manifest(&self, dir: &str, name: &str, deps: &str) {
            self.file(
                &format!("crates/{dir}/Cargo.toml"),
                &format!("[package]\nname = \"{name}\"\nversion = \"0.1.0\"\n\n{deps}"),
            );
            self.file(&format!("crates/{dir}/src/lib.rs"), "//! A crate.\n");
        }
    }

    impl Drop for Tree {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }

    fn messages(v: &[Violation]) -> Vec<String> {
        v.iter().map(ToString::to_string).collect()
    }

    #[test]
    fn clean_tree_passes() {
        let t = Tree::new("clean");
        assert_eq!(messages(&check_all(&t.0)), Vec::<String>::new());
    }

    #[test]
    fn library_depending_on_a_front_end() {
        let t = Tree::new("deps");
        t.manifest(
            "shaping-filters",
            "shaping-filters",
            "[dependencies]\nlti-core.workspace = true\n\n[dev-dependencies]\nsuspension-cli = { path = \"../suspension-cli\" }\n",
        );
        let v = check_dependency_direction(&t.0);
        assert_eq!(v.len(), 1, "{:?}", messages(&v));
        assert_eq!(v[0].path, "crates/shaping-filters/Cargo.toml");
        assert_eq!(v[0].line, 9);
        assert!(v[0].message.contains("library crate `shaping-filters`"));
        assert!(v[0]
            .message
            .contains("`suspension-cli` ([dev-dependencies])"));
    }

    #[test]
    fn lower_layer_depending_on_a_higher_one() {
        let t = Tree::new("layers");
        t.manifest(
            "lti-core",
            "lti-core",
            "[dependencies]\nnalgebra = \"0.35\"\n\n[dev-dependencies]\nvehicle-models.workspace = true\n",
        );
        let v = check_dependency_direction(&t.0);
        assert_eq!(
            messages(&v),
            ["crates/lti-core/Cargo.toml:9: deps: `lti-core` depends on `vehicle-models` ([dev-dependencies]), a crate of a higher layer; it may use only `test-support`"]
        );
    }

    #[test]
    fn front_end_depending_on_a_front_end() {
        let t = Tree::new("front");
        t.manifest(
            "python",
            "structured-h2-python",
            "[dependencies]\nvehicle-models.workspace = true\ncli = { package = \"suspension-cli\", path = \"../suspension-cli\" }\n\n[target.'cfg(unix)'.build-dependencies]\nsuspension-cli.workspace = true\n",
        );
        let v = check_dependency_direction(&t.0);
        assert_eq!(v.len(), 2, "{:?}", messages(&v));
        assert!(v.iter().all(|v| v.path == "crates/python/Cargo.toml"));
        assert_eq!((v[0].line, v[1].line), (7, 10));
        assert!(v[0].message.contains("front end `structured-h2-python`"));
        assert!(v[1]
            .message
            .contains("target.'cfg(unix)'.build-dependencies"));
    }

    #[test]
    fn printing_in_a_library() {
        let t = Tree::new("print");
        t.file(
            "crates/vehicle-models/src/report/table.rs",
            "//! Tables.\n\npub fn show(x: f64) {\n    let s = format!(\"{x}\");\n    eprintln!(\"{s}\");\n}\n",
        );
        t.file(
            "crates/vehicle-models/src/lib.rs",
            "pub mod report;\npub fn f(x: f64) -> f64 { dbg!(x) }\n",
        );
        let v = check_no_print_in_libraries(&t.0);
        assert_eq!(
            messages(&v),
            [
                "crates/vehicle-models/src/lib.rs:2: print: `dbg!` in library crate `vehicle-models`: a library returns data or reports through an observer; printing belongs to the front ends",
                "crates/vehicle-models/src/report/table.rs:5: print: `eprintln!` in library crate `vehicle-models`: a library returns data or reports through an observer; printing belongs to the front ends",
            ]
        );
    }

    #[test]
    fn print_macro_names() {
        assert_eq!(print_macro("    print!(\"a\")").map(|m| m.1), Some("print"));
        assert_eq!(
            print_macro("x; eprint!(\"a\")").map(|m| m.1),
            Some("eprint")
        );
        assert_eq!(print_macro("std::println!()").map(|m| m.1), Some("println"));
        assert_eq!(print_macro("sprintln!(x); fingerprint(y); dbg(z)"), None);
        assert_eq!(print_macro("writeln!(out, \"x\")"), None);
    }

    #[test]
    fn file_over_the_limit() {
        let t = Tree::new("size");
        t.file("tests/it/main.rs", &"// a line\n".repeat(MAX_LINES + 1));
        t.file(
            "crates/python/python/pkg/mod.py",
            &"# a line\n".repeat(MAX_LINES + 5),
        );
        t.file("crates/python/notes.txt", &"x\n".repeat(MAX_LINES + 5));
        let v = check_file_sizes(&t.0);
        assert_eq!(
            messages(&v),
            [
                "crates/python/python/pkg/mod.py:901: size: 905 lines, more than 900: split the file by job",
                "tests/it/main.rs:901: size: 901 lines, more than 900: split the file by job",
            ]
        );
    }

    #[test]
    fn history_in_a_comment() {
        let t = Tree::new("history");
        t.file(
            "crates/lti-core/src/lib.rs",
            &format!(
                "//! A crate.\n\n// fixed in {} 12\npub fn f() {{}}\n",
                "issue"
            ),
        );
        let v = check_no_history(&t.0);
        assert_eq!(v.len(), 1, "{:?}", messages(&v));
        assert_eq!(v[0].path, "crates/lti-core/src/lib.rs");
        assert_eq!(v[0].line, 3);
        let hit = format!("`{} 12`", "issue");
        assert!(v[0].message.contains(&hit), "{}", v[0].message);
    }

    #[test]
    fn history_patterns() {
        let issue = "Issue";
        let round = "round";
        for (line, hit) in [
            (format!("see {issue} #7."), Some(format!("{issue} #7"))),
            (format!("({issue}s 8-13)"), Some(format!("{issue}s 8"))),
            (format!("the {issue}-14 floor"), Some(format!("{issue}-14"))),
            (format!("{issue}22"), Some(format!("{issue}22"))),
            (format!("in {round} two we"), Some(format!("{round} two"))),
            (format!("{round}  3 of review"), Some(format!("{round}  3"))),
            (format!("an {issue} with 3 parts"), None),
            (format!("loops (nalgebra {issue}s 611, 764)"), None),
            (format!("faer {issue} #12"), None),
            (
                format!("{round}ed to 3 digits; {round} 3rd; {round} twofold"),
                None,
            ),
            ("a 150-round test; round(x)".to_owned(), None),
        ] {
            assert_eq!(history_reference(&line), hit, "{line}");
        }
    }
}
