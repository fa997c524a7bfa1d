//! Where a results file came from: the results fingerprint of the code that made it
//! ([`aerotrack_registry::RESULTS_HASH`]), the world's hash, the tool and its settings, the
//! recipes and training seeds of the agents it judges, and the date. Every page carries it
//! as a machine-read comment and a line a reader sees; every CSV as a first `#` line.
//!
//! A page from other code either says so at its top ([`label_older`]: its fingerprint beside
//! the current one) or fails `--check` ([`judge`]); a page that quotes another shows the
//! quoted page's provenance ([`Record::sentence`]). The date is the only field that
//! changes from one run of the same code to the next: `--check` compares files with it
//! masked ([`mask_date`]).
//!
//! A layer of its own, below the plan: it looks at nothing of the crate but the names.

use std::path::Path;

use aerotrack_registry::error::{Result, ToolError, io, write_atomic};

/// The marker of the machine-read record (after `<!-- ` in a page, after `# ` in a CSV).
pub const TAG: &str = "provenance:";
/// The status of a page labelled as made by older code.
pub const OLDER: &str = "older";
/// The status of a page made by the code that wrote it (every new page's).
pub const CURRENT: &str = "current";
/// The fingerprint recorded for a page made before pages recorded one.
pub const UNRECORDED: &str = "unrecorded";

/// The fingerprint `build.rs` computes of the render and detector code and of the stages of
/// `cargo xtask rendered` that decide a cached detector or a cached reading.
pub const RENDER_HASH: &str = env!("AEROTRACK_RENDER_HASH");

/// [`RENDER_HASH`] with the rest of the rendered command's module (the page's text).
pub const RENDERED_PAGE_HASH: &str = env!("AEROTRACK_RENDERED_PAGE_HASH");

/// The results fingerprint of the engine-free code combined with `part`.
fn combined(part: &str) -> String {
    let mut h = aerotrack_files::Fnv64::new();
    h.write(aerotrack_registry::RESULTS_HASH.as_bytes());
    h.write(part.as_bytes());
    h.hex()
}

/// The fingerprint the rendered world's caches are filed under: the engine-free results
/// fingerprint with [`RENDER_HASH`].
pub fn rendered_cache_hash() -> String {
    combined(RENDER_HASH)
}

/// The fingerprint the rendered page records: the engine-free results fingerprint with
/// [`RENDERED_PAGE_HASH`]. It lives here, not beside the command, so that labelling the page
/// as older looks only down.
pub fn rendered_code_hash() -> String {
    combined(RENDERED_PAGE_HASH)
}

/// The record of one results file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Record {
    /// The `cargo xtask` command that wrote it (`reproduce`, `sweep`, `ablations`, `study`).
    pub tool: String,
    /// Its settings: `default`, `quick` or `trial`.
    pub settings: String,
    /// The results fingerprint of the code that made it.
    pub code: String,
    /// The hash of the world it ran in.
    pub world: String,
    /// The agents it judges: `recipe:seeds` joined by `,` (seeds as `0-4` or `0+3`), or
    /// `none`.
    pub agents: String,
    /// The day it was written (UTC, `YYYY-MM-DD`).
    pub date: String,
    /// [`CURRENT`], or [`OLDER`] once labelled as made by older code.
    pub status: String,
}

/// The agents field of a record: each recipe with its training seeds, in order.
pub fn agents_field(agents: &[(&str, Vec<u64>)]) -> String {
    if agents.is_empty() {
        return "none".into();
    }
    let seeds = |s: &[u64]| -> String {
        let run = s.windows(2).all(|w| w[1] == w[0] + 1);
        match (s.first(), s.last()) {
            (Some(a), Some(b)) if run && s.len() > 1 => format!("{a}-{b}"),
            _ => s.iter().map(u64::to_string).collect::<Vec<_>>().join("+"),
        }
    };
    agents
        .iter()
        .map(|(r, s)| format!("{r}:{}", seeds(s)))
        .collect::<Vec<_>>()
        .join(",")
}

/// Today's date (UTC), or the one `SOURCE_DATE_EPOCH` gives (the reproducible-builds
/// convention, seconds since 1970), as `YYYY-MM-DD`.
pub fn today() -> String {
    let secs = std::env::var("SOURCE_DATE_EPOCH")
        .ok()
        .and_then(|s| s.trim().parse::<i64>().ok())
        .unwrap_or_else(|| {
            std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_secs() as i64)
        });
    civil_date(secs.div_euclid(86_400))
}

/// The proleptic Gregorian date of `days` since 1970-01-01 (the era arithmetic of the
/// civil calendar: 400-year eras of 146,097 days, years starting in March).
fn civil_date(days: i64) -> String {
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1_460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!("{year:04}-{month:02}-{day:02}")
}

impl Record {
    /// A record of the code that stands, written today.
    pub fn now(tool: &str, settings: &str, world: &str, agents: String) -> Self {
        Self {
            tool: tool.into(),
            settings: settings.into(),
            code: aerotrack_registry::RESULTS_HASH.into(),
            world: world.into(),
            agents,
            date: today(),
            status: CURRENT.into(),
        }
    }

    fn fields(&self) -> String {
        format!(
            "{TAG} tool={} settings={} code={} world={} agents={} date={} status={}",
            self.tool, self.settings, self.code, self.world, self.agents, self.date, self.status
        )
    }

    /// The machine-read line of a page (an HTML comment, invisible when rendered).
    pub fn comment(&self) -> String {
        format!("<!-- {} -->", self.fields())
    }

    /// The first line of a CSV file.
    pub fn csv_line(&self) -> String {
        format!("# {}", self.fields())
    }

    /// What a reader sees: one sentence naming the code, the world, the agents and the day.
    pub fn sentence(&self) -> String {
        let agents = if self.agents == "none" {
            "no agents".to_string()
        } else {
            format!(
                "agents {}",
                self.agents
                    .split(',')
                    .map(|a| match a.split_once(':') {
                        Some((r, s)) => format!("`{r}` (training seeds {})", s.replace('-', "–")),
                        None => a.to_string(),
                    })
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        };
        format!(
            "Provenance: written {} by `cargo xtask {}` ({} settings) from code `{}` (results \
             fingerprint) in world `{}`; {agents}.",
            self.date, self.tool, self.settings, self.code, self.world
        )
    }

    /// The header of a page under its title: the comment, then the sentence in italics.
    pub fn header(&self) -> String {
        format!("{}\n*{}*\n", self.comment(), self.sentence())
    }

    /// Reads the record of a page or CSV: the first line holding [`TAG`]; `None` when the
    /// text has none or it does not read.
    pub fn parse(text: &str) -> Option<Self> {
        let line = text.lines().find(|l| l.contains(TAG))?;
        let rest = line
            .split_once(TAG)?
            .1
            .trim()
            .trim_end_matches("-->")
            .trim();
        let mut p = Self {
            tool: String::new(),
            settings: String::new(),
            code: String::new(),
            world: String::new(),
            agents: String::new(),
            date: String::new(),
            status: CURRENT.into(),
        };
        for kv in rest.split_whitespace() {
            let (k, v) = kv.split_once('=')?;
            let slot = match k {
                "tool" => &mut p.tool,
                "settings" => &mut p.settings,
                "code" => &mut p.code,
                "world" => &mut p.world,
                "agents" => &mut p.agents,
                "date" => &mut p.date,
                "status" => &mut p.status,
                _ => continue,
            };
            *slot = v.to_string();
        }
        (!p.tool.is_empty() && !p.code.is_empty()).then_some(p)
    }

    /// Whether this record is of the code that stands in `world`.
    pub fn is_current(&self, world: &str) -> bool {
        self.is_current_for(aerotrack_registry::RESULTS_HASH, world)
    }

    /// Whether this record is of the code fingerprinted `code` in `world` (the rendered
    /// page records a fingerprint of its own).
    pub fn is_current_for(&self, code: &str, world: &str) -> bool {
        self.code == code && self.world == world
    }
}

/// `text` with the record's date replaced by a fixed token, for `--check`'s comparison.
pub fn mask_date(text: &str) -> String {
    text.lines()
        .map(|l| {
            if l.contains(TAG) || l.starts_with("*Provenance: written ") {
                let mut out = String::with_capacity(l.len());
                let mut rest = l;
                while let Some(i) = rest.find(|c: char| c.is_ascii_digit()) {
                    let cand = &rest[i..];
                    let is_date = cand.len() >= 10
                        && cand.as_bytes()[4] == b'-'
                        && cand.as_bytes()[7] == b'-'
                        && cand[..10]
                            .bytes()
                            .enumerate()
                            .all(|(k, b)| k == 4 || k == 7 || b.is_ascii_digit());
                    if is_date {
                        out.push_str(&rest[..i]);
                        out.push_str("YYYY-MM-DD");
                        rest = &cand[10..];
                    } else {
                        let n = i + cand.chars().next().map_or(1, char::len_utf8);
                        out.push_str(&rest[..n]);
                        rest = &rest[n..];
                    }
                }
                out.push_str(rest);
                out
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// What `--check` says of a page the reproduction quotes but does not regenerate (the map,
/// the ablations, the study): `None` when it is of the code that stands or is labelled as
/// older; otherwise the problem, naming the page and both fingerprints.
pub fn judge(name: &str, text: &str, world: &str) -> Option<String> {
    judge_against(name, text, world, aerotrack_registry::RESULTS_HASH)
}

/// [`judge`] against the fingerprint `current` (the rendered page's own,
/// [`rendered_code_hash`]).
pub fn judge_against(name: &str, text: &str, world: &str, current: &str) -> Option<String> {
    match Record::parse(text) {
        None => Some(format!(
            "  {name}: records no provenance; regenerate it, or label it as older code \
             (`cargo xtask label-older {name}`)"
        )),
        Some(p) if p.status == OLDER => None,
        Some(p) if p.is_current_for(current, world) => None,
        Some(p) => Some(format!(
            "  {name}: claims to be current but was made by code {} in world {}; the code \
             that stands is {current} in world {world}: regenerate it (`cargo xtask {}`) or \
             label it as older code (`cargo xtask label-older {name}`)",
            p.code, p.world, p.tool
        )),
    }
}

/// The warning under the title of a page labelled as made by older code.
fn older_warning(p: &Record, current: &str) -> String {
    // the rendered page records a fingerprint of its own (`rendered_code_hash`)
    let kind = if p.tool == "rendered" {
        "rendered code fingerprint"
    } else {
        "results fingerprint"
    };
    let made = if p.code == UNRECORDED {
        "was made before the pages recorded the code they came from".to_string()
    } else {
        format!("comes from code `{}` ({kind})", p.code)
    };
    format!(
        "> **Made by older code.** This page {made}; it was labelled so under code `{current}`. \
         Its numbers are kept for the record and are not the current code's: regenerate it \
         with `cargo xtask {}`.\n",
        p.tool
    )
}

/// Labels the page at `path` as made by older code, in place: its record (status
/// [`OLDER`]; a page without one gets [`UNRECORDED`] as its fingerprint and `tool` as its
/// command) and a warning at its top naming both fingerprints. A page already labelled is
/// left as it is; a page of the code that stands is refused.
///
/// # Errors
/// A page that cannot be read or written, or one that is of the current code.
pub fn label_older(path: &Path, tool: &str, world: &str) -> Result<bool> {
    label_older_against(path, tool, world, aerotrack_registry::RESULTS_HASH)
}

/// [`label_older`] against the fingerprint `current` (the rendered page's own).
fn label_older_against(path: &Path, tool: &str, world: &str, current: &str) -> Result<bool> {
    let text = std::fs::read_to_string(path).map_err(|e| io(path, e))?;
    let mut p = Record::parse(&text).unwrap_or_else(|| Record {
        tool: tool.into(),
        settings: "default".into(),
        code: UNRECORDED.into(),
        world: UNRECORDED.into(),
        agents: UNRECORDED.into(),
        date: UNRECORDED.into(),
        status: CURRENT.into(),
    });
    if p.status == OLDER {
        return Ok(false);
    }
    if p.is_current_for(current, world) {
        return Err(ToolError::Usage(format!(
            "{}: was made by the code that stands ({}); nothing to label",
            path.display(),
            p.code
        )));
    }
    p.status = OLDER.into();
    // drop any old record and its sentence; the title stays first
    let kept: Vec<&str> = text
        .lines()
        .filter(|l| !l.contains(TAG) && !l.starts_with("*Provenance: written "))
        .collect();
    let (title, rest) = match kept.split_first() {
        Some((t, r)) if t.starts_with('#') => (format!("{t}\n\n"), r.to_vec()),
        _ => (String::new(), kept),
    };
    let body = rest.join("\n");
    let out = format!(
        "{title}{}\n{}\n{}\n",
        p.comment(),
        older_warning(&p, current),
        body.trim_start_matches('\n').trim_end()
    );
    write_atomic(path, out.as_bytes())?;
    Ok(true)
}

/// `cargo xtask label-older PAGE`: labels one of the quoted pages of the paper's world
/// ([`crate::names::QUOTED`]) or the rendered page as made by older code.
///
/// The page's folder is locked while it is labelled, as a tool's run locks it: a run
/// switches in, at its end, the copy of the folder it took at its start, so a label made
/// while it runs would be lost; it is refused instead.
///
/// # Errors
/// A usage error for a page that is not one of them (or is of the code that stands); an
/// I/O error when a run holds the page's folder; the page's own read and write errors.
pub fn label_older_page(page: &Path) -> Result<()> {
    let name = page.file_name().and_then(|n| n.to_str()).unwrap_or("");
    let rendered = name == crate::names::RENDERED_PAGE;
    let quoted = crate::names::QUOTED.iter().find(|(p, _, _)| *p == name);
    let tool = match (quoted, rendered) {
        (Some((_, _, tool)), _) => *tool,
        (None, true) => "rendered",
        (None, false) => {
            let mut known: Vec<&str> = crate::names::QUOTED.iter().map(|(p, _, _)| *p).collect();
            known.push(crate::names::RENDERED_PAGE);
            return Err(ToolError::Usage(format!(
                "PAGE must be one of {}, got {}",
                known.join(", "),
                page.display()
            )));
        }
    };
    if !page.is_file() {
        return Err(ToolError::Usage(format!(
            "PAGE {} is not a file",
            page.display()
        )));
    }
    let folder = match page.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let _lock = aerotrack_files::lock_dir(folder).map_err(|e| io(folder, e))?;
    let world = aerotrack_sim::World::paper();
    // the rendered page records a fingerprint of its own
    let current = if rendered {
        rendered_code_hash()
    } else {
        aerotrack_registry::RESULTS_HASH.to_string()
    };
    let done = label_older_against(page, tool, world.hash(), &current)?;
    aerotrack_cli::cli::say(format_args!(
        "{}: {}",
        page.display(),
        if done {
            "labelled as made by older code"
        } else {
            "already labelled as made by older code"
        }
    ));
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// FNV-1a over each file's path relative to `root` (`/`-separated), then its bytes, in
    /// path order (by components, as `build.rs` sorts): the rendered fingerprints'
    /// definition, restated from the files.
    fn relative_fingerprint(root: &Path, mut files: Vec<String>) -> String {
        files.sort_by(|a, b| Path::new(a).cmp(Path::new(b)));
        let mut h = aerotrack_files::Fnv64::new();
        for rel in &files {
            h.write(rel.as_bytes());
            h.write(&std::fs::read(root.join(rel)).unwrap());
        }
        h.hex()
    }

    fn under(root: &Path, dir: &str, out: &mut Vec<String>) {
        for entry in std::fs::read_dir(root.join(dir)).unwrap().flatten() {
            let name = format!("{dir}/{}", entry.file_name().to_string_lossy());
            if entry.path().is_dir() {
                under(root, &name, out);
            } else {
                out.push(name);
            }
        }
    }

    #[test]
    fn the_rendered_fingerprints_name_files_relative_to_the_checkout() {
        // recomputed here from relative paths, so a fingerprint that took in where the
        // checkout lives (an absolute path) differs from this and fails on every machine
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let mut cached = Vec::new();
        for name in ["aerotrack-render", "aerotrack-detect"] {
            cached.push(format!("crates/{name}/Cargo.toml"));
            under(&root, &format!("crates/{name}/src"), &mut cached);
        }
        for stage in ["detector", "speed", "versus", "world"] {
            cached.push(format!("crates/aerotrack-repro/src/rendered/{stage}.rs"));
        }
        cached.push("Cargo.lock".into());
        let mut page = cached.clone();
        under(&root, "crates/aerotrack-repro/src/rendered", &mut page);
        page.sort();
        page.dedup();
        assert!(page.len() > cached.len(), "the page's own module files");
        assert_eq!(relative_fingerprint(&root, cached), RENDER_HASH);
        assert_eq!(relative_fingerprint(&root, page), RENDERED_PAGE_HASH);
    }

    #[test]
    fn civil_dates_are_the_calendars() {
        assert_eq!(civil_date(0), "1970-01-01");
        assert_eq!(civil_date(-1), "1969-12-31");
        // 2000-02-29 (a leap day of a century divisible by 400) and the day after
        assert_eq!(civil_date(11_016), "2000-02-29");
        assert_eq!(civil_date(11_017), "2000-03-01");
        assert_eq!(civil_date(20_810), "2026-12-23");
    }

    #[test]
    fn a_record_reads_back_and_its_date_is_masked() {
        let p = Record::now(
            "reproduce",
            "default",
            "32a2c628d8ab1dbf",
            agents_field(&[("ours", vec![0, 1, 2, 3, 4]), ("paper", vec![7])]),
        );
        assert_eq!(p.agents, "ours:0-4,paper:7");
        assert_eq!(Record::parse(&p.header()), Some(p.clone()));
        assert_eq!(Record::parse(&p.csv_line()), Some(p.clone()));
        assert!(p.sentence().contains("`ours` (training seeds 0–4)"));
        assert!(p.is_current("32a2c628d8ab1dbf") && !p.is_current("other"));
        let other = Record {
            date: "1999-01-02".into(),
            ..p.clone()
        };
        assert_ne!(p.header(), other.header());
        assert_eq!(mask_date(&p.header()), mask_date(&other.header()));
        // a date anywhere else is not masked
        assert_eq!(mask_date("a 1999-01-02 b"), "a 1999-01-02 b");
    }

    #[test]
    fn judging_names_the_page_and_both_fingerprints() {
        let world = "32a2c628d8ab1dbf";
        let mut p = Record::now("sweep", "default", world, "paper:0".into());
        assert_eq!(judge("SWEEP.md", &p.header(), world), None);
        p.code = "0123456789abcdef".into();
        let e = judge("SWEEP.md", &p.header(), world).unwrap();
        assert!(e.contains("SWEEP.md") && e.contains("0123456789abcdef"));
        assert!(e.contains(aerotrack_registry::RESULTS_HASH));
        assert!(judge("SWEEP.md", "# no record\n", world).is_some());
        p.status = OLDER.into();
        assert_eq!(judge("SWEEP.md", &p.header(), world), None);
    }

    #[test]
    fn labelling_marks_the_page_once_and_keeps_its_body() {
        let dir = std::env::temp_dir().join(format!("aerotrack-label-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let page = dir.join("SWEEP.md");
        std::fs::write(&page, "# The map\n\nBody line.\n").unwrap();
        assert!(label_older(&page, "sweep", "w").unwrap());
        let text = std::fs::read_to_string(&page).unwrap();
        assert!(text.starts_with("# The map\n"));
        assert!(text.contains("Made by older code") && text.contains("Body line."));
        let p = Record::parse(&text).unwrap();
        assert_eq!((p.status.as_str(), p.code.as_str()), (OLDER, UNRECORDED));
        assert_eq!(judge("SWEEP.md", &text, "w"), None);
        assert!(!label_older(&page, "sweep", "w").unwrap(), "labelled once");
        // a page of the code that stands is not labelled
        let cur = Record::now("sweep", "default", "w", "none".into());
        std::fs::write(&page, format!("# The map\n{}\nBody\n", cur.header())).unwrap();
        assert!(label_older(&page, "sweep", "w").is_err());
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn the_rendered_page_is_labelled_against_its_own_fingerprint() {
        let dir = std::env::temp_dir().join(format!("aerotrack-label-r-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let page = dir.join(crate::names::RENDERED_PAGE);
        let world = aerotrack_sim::World::paper();
        // a page of the rendered code that stands is refused, though its fingerprint is not
        // the results fingerprint
        let mut cur = Record::now("rendered", "default", world.hash(), "none".into());
        cur.code = rendered_code_hash();
        std::fs::write(&page, format!("# R\n{}\nBody\n", cur.header())).unwrap();
        assert!(label_older_page(&page).is_err());
        // one of other code is labelled, once
        cur.code = "0123456789abcdef".into();
        std::fs::write(&page, format!("# R\n{}\nBody\n", cur.header())).unwrap();
        label_older_page(&page).unwrap();
        let text = std::fs::read_to_string(&page).unwrap();
        assert!(
            text.contains("cargo xtask rendered") && text.contains("Body"),
            "{text}"
        );
        // the warning names the rendered fingerprint, both the page's and the current one
        let warning = format!(
            "code `0123456789abcdef` (rendered code fingerprint); it was labelled so under \
             code `{}`",
            rendered_code_hash()
        );
        assert!(text.contains(&warning), "{text}");
        assert_eq!(Record::parse(&text).unwrap().status, OLDER);
        // a run holding the folder refuses the label: its commit would revert it
        cur.code = "fedcba9876543210".into();
        std::fs::write(&page, format!("# R\n{}\nBody\n", cur.header())).unwrap();
        let held = aerotrack_files::lock_dir(&dir).unwrap();
        let e = label_older_page(&page).unwrap_err().to_string();
        assert!(e.contains(&dir.display().to_string()), "{e}");
        assert_eq!(
            Record::parse(&std::fs::read_to_string(&page).unwrap())
                .unwrap()
                .status,
            CURRENT
        );
        drop(held);
        label_older_page(&page).unwrap();
        // any other name is a usage error naming the pages it takes
        let e = label_older_page(&dir.join("OTHER.md"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("RENDERED.md") && e.contains("STUDY.md"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
