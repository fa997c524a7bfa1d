//! Tidy checks of the repository's own files, in the manner of rust-analyzer's `tidy.rs`:
//! every Rust file opens with a module doc, no file names a path outside the repository,
//! the examples stay short, and a missing doc on a public item fails CI. Each check lists
//! every offending file and line.
//!
//! The files are the ones git knows (tracked, or new and not ignored); without git, the
//! tree from the workspace root without `target/` and `.git/`.

#[path = "tidy/graph.rs"]
mod graph;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

/// The workspace root (xtask's parent).
fn root() -> &'static Path {
    static ROOT: OnceLock<PathBuf> = OnceLock::new();
    ROOT.get_or_init(|| {
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .parent()
            .expect("xtask lies in the workspace root")
            .to_path_buf()
    })
}

/// The repository's files, relative to the root, with '/' separators, sorted.
fn files() -> &'static [String] {
    static FILES: OnceLock<Vec<String>> = OnceLock::new();
    FILES.get_or_init(|| {
        let mut files = git_files().unwrap_or_else(|| {
            let mut out = Vec::new();
            walk(root(), "", &mut out);
            out
        });
        files.retain(|f| root().join(f).is_file());
        files.sort();
        files.dedup();
        assert!(
            files.iter().any(|f| f == "Cargo.toml"),
            "no Cargo.toml among the files of {}",
            root().display()
        );
        files
    })
}

/// `git ls-files` from the root: tracked files and new ones git does not ignore; `None`
/// without git or outside a repository.
fn git_files() -> Option<Vec<String>> {
    let out = Command::new("git")
        .arg("-C")
        .arg(root())
        .args([
            "ls-files",
            "-z",
            "--cached",
            "--others",
            "--exclude-standard",
        ])
        .output()
        .ok()?;
    if !out.status.success() {
        return None;
    }
    let text = String::from_utf8(out.stdout).ok()?;
    Some(
        text.split('\0')
            .filter(|f| !f.is_empty())
            .map(str::to_owned)
            .collect(),
    )
}

fn walk(dir: &Path, prefix: &str, out: &mut Vec<String>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        let rel = format!("{prefix}{name}");
        let Ok(kind) = entry.file_type() else {
            continue;
        };
        if kind.is_dir() {
            if name != "target" && name != ".git" {
                walk(&entry.path(), &format!("{rel}/"), out);
            }
        } else if kind.is_file() {
            out.push(rel);
        }
    }
}

/// A file's text; `None` for a file that is not UTF-8.
fn read(file: &str) -> Option<String> {
    std::fs::read_to_string(root().join(file)).ok()
}

fn read_required(file: &str) -> String {
    read(file).unwrap_or_else(|| panic!("cannot read {file}"))
}

fn extension(file: &str) -> &str {
    let name = file.rsplit('/').next().unwrap_or(file);
    name.rsplit_once('.').map_or("", |(_, ext)| ext)
}

fn rust_files() -> impl Iterator<Item = &'static String> {
    files().iter().filter(|f| extension(f) == "rs")
}

/// Fails with every offence, one `file:line: message` per line.
fn report(what: &str, offences: &[String]) {
    assert!(
        offences.is_empty(),
        "{what}: {} offence(s)\n  {}\n",
        offences.len(),
        offences.join("\n  ")
    );
}

fn excerpt(line: &str) -> String {
    let line = line.trim();
    match line.char_indices().nth(100) {
        Some((i, _)) => format!("{}…", &line[..i]),
        None => line.to_owned(),
    }
}

// a. Module docs.

#[test]
fn every_rust_file_opens_with_a_module_doc() {
    let mut offences = Vec::new();
    for file in rust_files() {
        let text = read_required(file);
        let first = text.lines().next().unwrap_or("");
        if !first.starts_with("//!") {
            offences.push(format!(
                "{file}:1: opens with {:?}, not a `//!` line",
                excerpt(first)
            ));
        }
    }
    report(
        "Rust files that do not open with a `//!` module doc",
        &offences,
    );
}

// b. Paths outside the repository. The patterns are spelled in pieces so that this file
// does not name them itself.

/// Citations of files outside the repository, anywhere in a line.
const OUTSIDE: [&str; 2] = [concat!("..", "/shared"), concat!("shared", "/DESIGN")];

/// Absolute directories of one machine, where a path starts (see [`starts_a_path`]).
const MACHINE: [&str; 4] = [
    concat!("/", "work/"),
    concat!("/", "home/"),
    concat!("/", "root/"),
    concat!("/", "tmp/"),
];

/// Whether a machine prefix at byte `at` starts an absolute path rather than continuing a
/// word, a URL (`host.org/home/`), a relative path (`target/tmp/`, `./tmp/`) or a
/// variable (`$DIR/tmp/`, `${DIR}/tmp/`, `~/work/`).
fn starts_a_path(line: &str, at: usize) -> bool {
    match line[..at].chars().next_back() {
        None => true,
        Some(c) => !(c.is_alphanumeric() || matches!(c, '.' | '_' | '-' | '$' | '}' | ')' | '~')),
    }
}

/// A citation of the design note that lies outside the repository: its file name, or its
/// name followed by a section sign (both spelled in pieces below).
fn cites_design(line: &str) -> bool {
    let design = concat!("DES", "IGN");
    line.match_indices(design).any(|(i, _)| {
        let rest = &line[i + design.len()..];
        rest.starts_with(".md") || rest.trim_start().starts_with('§')
    })
}

/// A script without an extension, by its `#!` line.
fn is_shell_script(file: &str) -> bool {
    extension(file).is_empty()
        && read(file).is_some_and(|t| {
            t.lines()
                .next()
                .is_some_and(|l| l.starts_with("#!") && l.contains("sh"))
        })
}

#[test]
fn no_file_names_a_path_outside_the_repository() {
    let mut offences = Vec::new();
    let checked = files().iter().filter(|f| {
        matches!(extension(f), "rs" | "md" | "toml" | "py" | "sh") || is_shell_script(f)
    });
    for file in checked {
        let Some(text) = read(file) else {
            continue;
        };
        for (n, line) in text.lines().enumerate() {
            let mut found: Vec<&str> = OUTSIDE.into_iter().filter(|p| line.contains(p)).collect();
            if cites_design(line) {
                found.push("a DESIGN citation");
            }
            for prefix in MACHINE {
                if line
                    .match_indices(prefix)
                    .any(|(i, _)| starts_a_path(line, i))
                {
                    found.push(prefix);
                }
            }
            if !found.is_empty() {
                offences.push(format!(
                    "{file}:{}: names {}: {}",
                    n + 1,
                    found.join(", "),
                    excerpt(line)
                ));
            }
        }
    }
    report("files that name a path outside the repository", &offences);
}

// c. Short examples.

const EXAMPLE_MAX_LINES: usize = 100;

#[test]
fn no_example_is_over_100_lines() {
    let mut offences = Vec::new();
    let mut examples = 0;
    for file in rust_files().filter(|f| f.starts_with("examples/examples/")) {
        examples += 1;
        let lines = read_required(file).lines().count();
        if lines > EXAMPLE_MAX_LINES {
            offences.push(format!(
                "{file}:{}: {lines} lines, more than {EXAMPLE_MAX_LINES}",
                EXAMPLE_MAX_LINES + 1
            ));
        }
    }
    assert!(examples > 0, "no examples found under examples/examples/");
    report(
        "examples over 100 lines (an example is a thin shell over aerotrack-repro)",
        &offences,
    );
}

// d. Documented public items.

/// A manifest, parsed.
fn manifest(file: &str) -> toml::Table {
    read_required(file)
        .parse()
        .unwrap_or_else(|e| panic!("{file}: not TOML: {e}"))
}

/// The value at a dotted path of tables (`["workspace", "lints", "rust"]`).
fn lookup<'a>(table: &'a toml::Table, path: &[&str]) -> Option<&'a toml::Value> {
    let (last, tables) = path.split_last()?;
    let mut t = table;
    for key in tables {
        t = t.get(*key)?.as_table()?;
    }
    t.get(*last)
}

/// The level of a lint value: `"warn"` or `{ level = "warn", priority = 1 }`.
fn lint_level(value: &toml::Value) -> Option<&str> {
    match value {
        toml::Value::Table(t) => t.get("level")?.as_str(),
        v => v.as_str(),
    }
}

/// The line (1-based) of byte `index` of `text`.
fn line_at(text: &str, index: usize) -> usize {
    text[..index].matches('\n').count() + 1
}

/// `text` with its `//` comments blanked (same length, so byte offsets keep their lines).
fn without_line_comments(text: &str) -> String {
    text.split('\n')
        .map(|l| match l.find("//") {
            Some(i) => format!("{}{}", &l[..i], " ".repeat(l.len() - i)),
            None => l.to_owned(),
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// The byte offsets of every `allow(…missing_docs…)` or `expect(…)` attribute in `text`,
/// inner or outer, on one line or several, under `cfg_attr` too.
fn missing_docs_allowances(text: &str) -> Vec<usize> {
    let code = without_line_comments(text);
    code.match_indices("missing_docs")
        .filter(|&(i, _)| {
            let before = &code[..i];
            before
                .rfind("#[")
                .into_iter()
                .chain(before.rfind("#!["))
                .max()
                .is_some_and(|start| {
                    let attribute = &before[start..];
                    !attribute.contains(']')
                        && (attribute.contains("allow") || attribute.contains("expect"))
                })
        })
        .map(|(i, _)| i)
        .collect()
}

#[test]
fn every_public_item_of_a_library_crate_is_documented() {
    let mut offences = Vec::new();

    // The root turns missing docs on for every member that inherits the workspace lints.
    let root = manifest("Cargo.toml");
    match lookup(&root, &["workspace", "lints", "rust", "missing_docs"]) {
        Some(v) if matches!(lint_level(v), Some("warn" | "deny" | "forbid")) => {}
        Some(v) => offences.push(format!(
            "Cargo.toml: [workspace.lints.rust] missing_docs = {v}, expected \"warn\""
        )),
        None => offences
            .push("Cargo.toml: [workspace.lints.rust] has no missing_docs = \"warn\"".to_owned()),
    }
    let members: Vec<&str> = lookup(&root, &["workspace", "members"])
        .and_then(toml::Value::as_array)
        .map_or(Vec::new(), |m| {
            m.iter().filter_map(toml::Value::as_str).collect()
        });

    // Every crate under crates/ is a member and inherits the workspace lints.
    let crates: Vec<&String> = files()
        .iter()
        .filter(|f| {
            let parts: Vec<&str> = f.split('/').collect();
            parts.len() == 3 && parts[0] == "crates" && parts[2] == "Cargo.toml"
        })
        .collect();
    assert!(!crates.is_empty(), "no crates found under crates/");
    for file in crates {
        let dir = file.trim_end_matches("/Cargo.toml");
        if !members.contains(&"crates/*") && !members.contains(&dir) {
            offences.push(format!(
                "Cargo.toml: [workspace] members = {members:?} does not include {dir}"
            ));
        }
        match lookup(&manifest(file), &["lints", "workspace"]) {
            Some(toml::Value::Boolean(true)) => {}
            Some(v) => offences.push(format!("{file}: [lints] workspace = {v}, expected true")),
            None => offences.push(format!(
                "{file}: no `[lints]` with `workspace = true` (the crate escapes missing_docs)"
            )),
        }
    }

    // CI turns the warning into a failure: clippy over the workspace with -D warnings, in a
    // script that stops at the first failing command.
    let ci = ".ci/run";
    match read(ci) {
        None => offences.push(format!("{ci}: missing")),
        Some(text) => {
            let code: Vec<(usize, &str)> = text
                .lines()
                .enumerate()
                .map(|(n, l)| (n + 1, l.trim()))
                .filter(|(_, l)| !l.starts_with('#'))
                .collect();
            let stops = code.iter().any(|(_, l)| {
                l.strip_prefix("set -")
                    .and_then(|flags| flags.split_whitespace().next())
                    .is_some_and(|flags| flags.contains('e'))
            });
            if !stops {
                offences.push(format!(
                    "{ci}: no `set -e`, so a failing clippy does not fail CI"
                ));
            }
            let clippy = code.iter().find(|(_, l)| {
                l.contains("cargo clippy")
                    && l.contains("--workspace")
                    && (l.contains("-D warnings")
                        || l.contains("-Dwarnings")
                        || l.contains("--deny warnings"))
            });
            if clippy.is_none() {
                let lines: Vec<String> = code
                    .iter()
                    .filter(|(_, l)| l.contains("clippy"))
                    .map(|(n, l)| format!("line {n}: {l}"))
                    .collect();
                offences.push(format!(
                    "{ci}: no `cargo clippy --workspace … -- -D warnings` (clippy lines: {})",
                    if lines.is_empty() {
                        "none".to_owned()
                    } else {
                        lines.join("; ")
                    }
                ));
            }
        }
    }

    // No library source opts out (benches may: criterion's macros generate undocumented
    // items).
    for file in rust_files().filter(|f| {
        let parts: Vec<&str> = f.split('/').collect();
        parts.len() >= 4 && parts[0] == "crates" && parts[2] == "src"
    }) {
        let text = read_required(file);
        for i in missing_docs_allowances(&text) {
            let n = line_at(&text, i);
            offences.push(format!(
                "{file}:{n}: allows missing_docs: {}",
                excerpt(text.lines().nth(n - 1).unwrap_or(""))
            ));
        }
    }

    report(
        "ways a public item could go undocumented without failing CI",
        &offences,
    );
}
