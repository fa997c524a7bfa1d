//! The architecture as a test: the crate graph that `cargo metadata` reports must be the one
//! `docs/ARCHITECTURE.md` writes down (its "Crate graph" table: each crate's aerotrack
//! dependencies, exactly, and the crates it must never reach, even through others), and no
//! crate's top-level modules may import each other in a cycle. A failure names the crate and
//! the edge (or the cycle), so the fix is either the code or, where the design changed on
//! purpose, the table in the same commit.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("xtask lies in the workspace root")
        .to_path_buf()
}

/// A package's short name: `aerotrack-sim` → `sim`; `xtask` stays.
fn short(name: &str) -> &str {
    name.strip_prefix("aerotrack-").unwrap_or(name)
}

/// The workspace's crates as a user of each would build it: its direct aerotrack
/// dependencies and every package it reaches, both through normal dependencies (not dev,
/// not build) with the features that crate alone asks for (`cargo tree -p CRATE`, which
/// resolves per crate, where `cargo metadata` unifies the whole workspace's features).
struct Graph {
    /// Short name → the short names of its direct aerotrack dependencies.
    direct: BTreeMap<String, BTreeSet<String>>,
    /// Short name → every package it reaches (aerotrack ones by short name), each with one
    /// path to it (`sim -> files -> rustix`) for the message.
    reach: BTreeMap<String, BTreeMap<String, String>>,
}

fn cargo(args: &[&str]) -> String {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(cargo)
        .current_dir(root())
        .args(args)
        .output()
        .expect("cargo runs");
    assert!(
        out.status.success(),
        "cargo {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("cargo prints UTF-8")
}

fn metadata() -> Graph {
    let json: serde_json::Value = serde_json::from_str(&cargo(&[
        "metadata",
        "--format-version",
        "1",
        "--no-deps",
        "--offline",
    ]))
    .expect("metadata is JSON");
    let members: Vec<String> = json["packages"]
        .as_array()
        .expect("packages")
        .iter()
        .map(|p| p["name"].as_str().expect("name").to_string())
        .collect();
    let mut graph = Graph {
        direct: BTreeMap::new(),
        reach: BTreeMap::new(),
    };
    for package in &members {
        let tree = cargo(&[
            "tree",
            "-p",
            package,
            "-e",
            "normal",
            "--prefix",
            "depth",
            "-f",
            "{p}",
            "--offline",
        ]);
        let me = short(package).to_string();
        let (mut direct, mut reach) = (BTreeSet::new(), BTreeMap::new());
        let mut stack: Vec<String> = Vec::new();
        for line in tree.lines() {
            let digits = line.chars().take_while(char::is_ascii_digit).count();
            let Ok(depth) = line[..digits].parse::<usize>() else {
                continue;
            };
            let name = line[digits..].split(' ').next().unwrap_or("");
            let name = if members.iter().any(|m| m == name) {
                short(name)
            } else {
                name
            };
            stack.truncate(depth);
            stack.push(name.to_string());
            if depth == 1 && members.iter().any(|m| short(m) == name) {
                direct.insert(name.to_string());
            }
            if depth >= 1 {
                reach
                    .entry(name.to_string())
                    .or_insert_with(|| stack.join(" -> "));
            }
        }
        graph.direct.insert(me.clone(), direct);
        graph.reach.insert(me, reach);
    }
    graph
}

/// One row of ARCHITECTURE.md's crate-graph table.
struct Rule {
    line: usize,
    depends: BTreeSet<String>,
    never: BTreeSet<String>,
}

fn names(cell: &str) -> BTreeSet<String> {
    cell.split(',')
        .map(|s| s.trim().trim_matches('`').to_string())
        .filter(|s| !s.is_empty() && s != "—" && s != "-")
        .collect()
}

/// The table after the heading "### Crate graph" of `docs/ARCHITECTURE.md`:
/// `| crate | depends on | never reaches | why |`, crates by short name.
fn rules() -> BTreeMap<String, Rule> {
    let text = std::fs::read_to_string(root().join("docs/ARCHITECTURE.md"))
        .expect("docs/ARCHITECTURE.md reads");
    let start = text
        .find("### Crate graph")
        .expect("docs/ARCHITECTURE.md has a '### Crate graph' section");
    let mut rules = BTreeMap::new();
    let first_line = text[..start].lines().count();
    let mut in_table = false;
    for (i, line) in text[start..].lines().enumerate() {
        let line = line.trim();
        if !line.starts_with('|') {
            if in_table {
                break;
            }
            continue;
        }
        in_table = true;
        let cells: Vec<&str> = line.trim_matches('|').split('|').map(str::trim).collect();
        if cells.len() < 3 || cells[0] == "crate" || cells[0].starts_with("--") {
            continue;
        }
        rules.insert(
            cells[0].trim_matches('`').to_string(),
            Rule {
                line: first_line + i,
                depends: names(cells[1]),
                never: names(cells[2]),
            },
        );
    }
    assert!(!rules.is_empty(), "the crate-graph table has no rows");
    rules
}

/// What the crate graph says of `rules`: every offence, one line each.
fn offences(graph: &Graph, rules: &BTreeMap<String, Rule>) -> Vec<String> {
    let mut out = Vec::new();
    for (member, ours) in &graph.direct {
        let Some(rule) = rules.get(member) else {
            out.push(format!(
                "crate {member} has no row in docs/ARCHITECTURE.md's crate graph: add it with \
                 its dependencies and what it must never reach"
            ));
            continue;
        };
        for extra in ours.difference(&rule.depends) {
            out.push(format!(
                "edge {member} -> {extra}: in Cargo.toml, not in docs/ARCHITECTURE.md:{} \
                 (a forbidden dependency, or a table that is not true)",
                rule.line
            ));
        }
        for missing in rule.depends.difference(ours) {
            out.push(format!(
                "edge {member} -> {missing}: in docs/ARCHITECTURE.md:{}, not in Cargo.toml",
                rule.line
            ));
        }
        for never in &rule.never {
            if let Some(path) = graph.reach[member].get(never) {
                out.push(format!(
                    "edge {path}: {member} must never reach {never} (docs/ARCHITECTURE.md:{})",
                    rule.line
                ));
            }
        }
    }
    for name in rules.keys() {
        if !graph.direct.contains_key(name) {
            out.push(format!(
                "docs/ARCHITECTURE.md's crate graph names {name}, which is no workspace crate"
            ));
        }
    }
    out
}

#[test]
fn the_crate_graph_is_the_one_architecture_md_writes_down() {
    let problems = offences(&metadata(), &rules());
    assert!(
        problems.is_empty(),
        "the crate graph breaks docs/ARCHITECTURE.md:\n  {}",
        problems.join("\n  ")
    );
}

#[test]
fn a_forbidden_edge_is_named() {
    // the table's own check, on a graph with one edge too many: eval -> pid
    let mut graph = metadata();
    graph
        .direct
        .get_mut("eval")
        .expect("eval")
        .insert("pid".into());
    let sim_reach = graph.reach.get_mut("sim").expect("sim");
    sim_reach.insert("candle-core".into(), "sim -> kernels -> candle-core".into());
    let problems = offences(&graph, &rules());
    assert!(
        problems.iter().any(|p| p.starts_with("edge eval -> pid:")),
        "{problems:?}"
    );
    assert!(
        problems
            .iter()
            .any(|p| p.starts_with("edge sim -> kernels -> candle-core: sim must never")),
        "{problems:?}"
    );
}

/// The top-level module of `file` (relative to a crate's `src`): `a.rs` and `a/…` are `a`;
/// `lib.rs` and `main.rs` are the root (`None`).
fn module_of(rel: &str) -> Option<String> {
    let first = rel.split('/').next()?;
    let name = first.strip_suffix(".rs").unwrap_or(first);
    (name != "lib" && name != "main").then(|| name.to_string())
}

/// The top-level modules named after `crate::` in `text` (in paths and in `use crate::{…}`
/// groups, nested or over several lines), comments left out.
fn crate_refs(text: &str) -> BTreeSet<String> {
    let code: String = text
        .lines()
        .map(|l| l.split("//").next().unwrap_or(""))
        .collect::<Vec<_>>()
        .join("\n");
    let ident = |s: &str| -> String {
        s.trim_start()
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect()
    };
    let mut refs = BTreeSet::new();
    let mut rest = code.as_str();
    while let Some(at) = rest.find("crate::") {
        let before = rest[..at].chars().last();
        rest = &rest[at + "crate::".len()..];
        if before.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == '$') {
            continue;
        }
        let Some(group) = rest.strip_prefix('{') else {
            refs.insert(ident(rest));
            continue;
        };
        // the group's top-level items: after its `{` and after each `,` at depth 1
        let mut depth = 1;
        refs.insert(ident(group));
        for (k, c) in group.char_indices() {
            match c {
                '{' => depth += 1,
                '}' => {
                    depth -= 1;
                    if depth == 0 {
                        break;
                    }
                }
                ',' if depth == 1 => {
                    refs.insert(ident(&group[k + 1..]));
                }
                _ => {}
            }
        }
    }
    refs.remove("");
    refs
}

fn rust_files(dir: &Path, prefix: &str, out: &mut Vec<(String, PathBuf)>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        let name = e.file_name().to_string_lossy().into_owned();
        let rel = if prefix.is_empty() {
            name.clone()
        } else {
            format!("{prefix}/{name}")
        };
        if p.is_dir() {
            rust_files(&p, &rel, out);
        } else if name.ends_with(".rs") {
            out.push((rel, p));
        }
    }
}

/// The module graph of the crate whose sources are `src`: top-level module → the
/// top-level modules it names through `crate::` (itself left out).
fn module_graph(src: &Path) -> BTreeMap<String, BTreeSet<String>> {
    let mut files = Vec::new();
    rust_files(src, "", &mut files);
    let mut modules: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for (rel, _) in &files {
        if let Some(m) = module_of(rel) {
            modules.entry(m).or_default();
        }
    }
    for (rel, path) in &files {
        let Some(m) = module_of(rel) else { continue };
        let text = std::fs::read_to_string(path).expect("source reads");
        // unit tests may reach anywhere in their crate
        let text = match text.find("#[cfg(test)]\nmod tests") {
            Some(at) => &text[..at],
            None => &text[..],
        };
        let refs = crate_refs(text);
        let known: Vec<String> = refs
            .into_iter()
            .filter(|r| *r != m && modules.contains_key(r))
            .collect();
        modules.get_mut(&m).expect("listed").extend(known);
    }
    modules
}

/// One cycle of `graph`, as `a -> b -> a`, if any.
fn find_cycle(graph: &BTreeMap<String, BTreeSet<String>>) -> Option<String> {
    fn visit(
        n: &str,
        graph: &BTreeMap<String, BTreeSet<String>>,
        state: &mut BTreeMap<String, u8>,
        stack: &mut Vec<String>,
    ) -> Option<String> {
        state.insert(n.to_string(), 1);
        stack.push(n.to_string());
        for d in graph.get(n).into_iter().flatten() {
            match state.get(d.as_str()).copied().unwrap_or(0) {
                1 => {
                    let from = stack.iter().position(|s| s == d).expect("on the stack");
                    let mut path = stack[from..].to_vec();
                    path.push(d.clone());
                    return Some(path.join(" -> "));
                }
                0 => {
                    if let Some(c) = visit(d, graph, state, stack) {
                        return Some(c);
                    }
                }
                _ => {}
            }
        }
        stack.pop();
        state.insert(n.to_string(), 2);
        None
    }
    let mut state = BTreeMap::new();
    for n in graph.keys() {
        if state.get(n.as_str()).copied().unwrap_or(0) == 0 {
            let mut stack = Vec::new();
            if let Some(c) = visit(n, graph, &mut state, &mut stack) {
                return Some(c);
            }
        }
    }
    None
}

/// Every workspace crate's `src`, by short name.
fn crate_sources() -> Vec<(String, PathBuf)> {
    let mut out = Vec::new();
    for dir in ["crates", "."] {
        let Ok(entries) = std::fs::read_dir(root().join(dir)) else {
            continue;
        };
        for e in entries.flatten() {
            let src = e.path().join("src");
            if e.path().join("Cargo.toml").is_file() && src.is_dir() {
                let name = e.file_name().to_string_lossy().into_owned();
                out.push((short(&name).to_string(), src));
            }
        }
    }
    out.sort();
    out
}

#[test]
fn no_crate_has_a_module_cycle() {
    let mut cycles = Vec::new();
    for (name, src) in crate_sources() {
        if let Some(c) = find_cycle(&module_graph(&src)) {
            cycles.push(format!("{name}: {c}"));
        }
    }
    assert!(
        cycles.is_empty(),
        "modules that import each other (a layer must only look down):\n  {}",
        cycles.join("\n  ")
    );
}

#[test]
fn a_module_cycle_is_named() {
    let graph: BTreeMap<String, BTreeSet<String>> = [
        ("plan", vec![]),
        ("stages", vec!["plan"]),
        ("pages", vec!["stages", "output"]),
        ("output", vec!["pages"]),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v.into_iter().map(String::from).collect()))
    .collect();
    assert_eq!(
        find_cycle(&graph).as_deref(),
        Some("output -> pages -> output")
    );
    let refs = crate_refs(
        "use crate::{plan::{Plan, Sizes}, stages,\n    names};\nlet x = crate::pages::f(); // crate::no\n",
    );
    assert_eq!(
        refs.into_iter().collect::<Vec<_>>(),
        ["names", "pages", "plan", "stages"]
    );
}
