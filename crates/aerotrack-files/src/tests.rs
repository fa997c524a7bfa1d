//! Unit tests of the file layer: commits and faults at every step, locks, replaced folders,
//! the config read limit.

use super::*;
use std::path::Path;

fn tmp(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("aerotrack-files-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn commit(dir: &Path, files: &[(&str, &str)]) -> std::io::Result<std::path::PathBuf> {
    let stage = Staging::new(dir)?;
    for (name, text) in files {
        write_atomic(&stage.path().join(name), text.as_bytes())?;
    }
    stage.commit()
}

#[test]
fn a_committed_folder_reads_as_its_live_generation_and_keeps_no_other() {
    let dir = tmp("commit");
    assert!(!resolve(&dir).unwrap().is_committed());
    commit(&dir, &[("a.txt", "one"), ("best/b.txt", "two")]).unwrap();
    let r = resolve(&dir).unwrap();
    assert_eq!(r.read("a.txt").unwrap(), b"one");
    assert_eq!(r.read("best/b.txt").unwrap(), b"two");
    // a path inside the folder reads through its pointer
    let inner = resolve(&dir.join("best")).unwrap();
    assert_eq!(inner.read("b.txt").unwrap(), b"two");
    assert!(inner.has("b.txt") && !inner.has("a.txt"));
    let second = commit(&dir, &[("a.txt", "three")]).unwrap();
    let r = resolve(&dir).unwrap();
    assert_eq!(r.dir, second);
    assert_eq!(r.read("a.txt").unwrap(), b"three");
    assert!(!r.has("best/b.txt"));
    let names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names.len(), 2, "the pointer and one generation: {names:?}");
    // an edited file is refused, naming the manifest
    std::fs::write(second.join("a.txt"), "edited").unwrap();
    let e = r.read("a.txt").unwrap_err();
    assert_eq!(e.kind(), std::io::ErrorKind::InvalidData);
    assert!(e.to_string().contains("manifest"), "{e}");
    assert!(r.verify_all().is_err());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_fault_at_any_commit_step_leaves_the_old_content_or_the_new() {
    let dir = tmp("fault");
    commit(&dir, &[("a.txt", "old")]).unwrap();
    for step in 0.. {
        fault::arm(Some(step));
        let r = commit(&dir, &[("a.txt", "new"), ("b.txt", "new")]);
        fault::disarm();
        let live = resolve(&dir).unwrap();
        live.verify_all().unwrap();
        let a = live.read("a.txt").unwrap();
        match r {
            Ok(_) => {
                assert_eq!(a, b"new");
                break;
            }
            Err(_) => assert!(
                a == b"old" && !live.has("b.txt") || a == b"new" && live.has("b.txt"),
                "step {step}"
            ),
        }
        // back to the old content for the next step
        commit(&dir, &[("a.txt", "old")]).unwrap();
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_bad_pointer_is_an_error_not_a_plain_folder() {
    let dir = tmp("pointer");
    std::fs::create_dir_all(&dir).unwrap();
    for text in [
        "garbage",
        "aerotrack-commit 1\ngeneration gen-000001\n",
        "aerotrack-commit 1\ngeneration nope\n",
        "aerotrack-commit 1\ngeneration gen-000000\n0123456789abcdef ../x\n",
    ] {
        std::fs::create_dir_all(dir.join("gen-000000")).unwrap();
        std::fs::write(dir.join(POINTER), text).unwrap();
        let e = resolve(&dir).unwrap_err();
        assert_eq!(e.kind(), std::io::ErrorKind::InvalidData, "{text}: {e}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_locked_folder_refuses_a_second_lock_until_released() {
    let dir = tmp("lock");
    let first = lock_dir(&dir).unwrap();
    let e = lock_dir(&dir).unwrap_err();
    assert_eq!(e.kind(), std::io::ErrorKind::WouldBlock);
    assert!(e.to_string().contains("another run"), "{e}");
    drop(first);
    let again = lock_dir(&dir).unwrap();
    assert_eq!(again.dir(), dir.as_path());
    drop(again);
    // an unwritable place is an error at once
    std::fs::write(dir.join("file"), "x").unwrap();
    assert!(lock_dir(&dir.join("file")).is_err());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_config_file_over_the_limit_is_refused_before_parsing() {
    let dir = tmp("config");
    std::fs::create_dir_all(&dir).unwrap();
    let big = dir.join("big.toml");
    let file = std::fs::File::create(&big).unwrap();
    file.set_len(MAX_CONFIG_BYTES + 1).unwrap();
    let e = read_config(&big).unwrap_err();
    assert_eq!(e.kind(), std::io::ErrorKind::InvalidData);
    assert!(e.to_string().contains("larger than"), "{e}");
    std::fs::write(&big, "a = 1\n").unwrap();
    assert_eq!(read_config(&big).unwrap(), "a = 1\n");
    std::fs::write(&big, [0xff, 0xfe]).unwrap();
    assert!(read_config(&big).unwrap_err().to_string().contains("UTF-8"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[cfg(feature = "replace")]
mod replace {
    use super::*;

    /// Every non-hidden entry under `dir` with its bytes (folders as `name/`).
    fn snapshot(dir: &Path) -> std::collections::BTreeMap<String, Vec<u8>> {
        let mut all = std::collections::BTreeMap::new();
        let Ok(entries) = std::fs::read_dir(dir) else {
            return all;
        };
        for entry in entries {
            let entry = entry.unwrap();
            let name = entry.file_name().to_string_lossy().into_owned();
            if name.starts_with('.') {
                continue;
            }
            if entry.file_type().unwrap().is_dir() {
                for (k, v) in snapshot(&entry.path()) {
                    all.insert(format!("{name}/{k}"), v);
                }
            } else {
                all.insert(name, std::fs::read(entry.path()).unwrap());
            }
        }
        all
    }

    /// The names beside `dir` that start with `.NAME.`: a replace's stale siblings.
    fn siblings(dir: &Path) -> Vec<String> {
        let prefix = format!(".{}.", dir.file_name().unwrap().to_string_lossy());
        std::fs::read_dir(dir.parent().unwrap())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.starts_with(&prefix))
            .collect()
    }

    const LAYOUT: Layout<'static> = Layout {
        owned: &["a.txt", "b.txt", "figs"],
        kept: &["other.md", "theirs"],
    };

    fn replace(dir: &Path, files: &[(&str, &str)]) -> std::io::Result<()> {
        let r = Replace::begin(dir, LAYOUT)?;
        for (name, text) in files {
            write_atomic(&r.path().join(name), text.as_bytes())?;
        }
        r.commit()
    }

    #[test]
    fn a_replaced_folder_holds_its_new_content_whole_beside_the_kept_entries() {
        let root = tmp("replace");
        let dir = root.join("out");
        std::fs::create_dir_all(dir.join("theirs")).unwrap();
        std::fs::write(dir.join("theirs/t.csv"), "kept").unwrap();
        std::fs::write(dir.join("other.md"), "kept too").unwrap();
        replace(&dir, &[("a.txt", "one"), ("figs/f.svg", "<svg/>")]).unwrap();
        let first = snapshot(&dir);
        assert_eq!(
            first.keys().collect::<Vec<_>>(),
            ["a.txt", "figs/f.svg", "other.md", "theirs/t.csv"]
        );
        assert_eq!(first["theirs/t.csv"], b"kept");
        // a second run that writes other entries leaves none of the first run's
        replace(&dir, &[("b.txt", "two")]).unwrap();
        let second = snapshot(&dir);
        assert_eq!(
            second.keys().collect::<Vec<_>>(),
            ["b.txt", "other.md", "theirs/t.csv"]
        );
        assert!(siblings(&dir).is_empty(), "{:?}", siblings(&dir));
        // the lock is the folder's, and free after the run
        let during = Replace::begin(&dir, LAYOUT).unwrap();
        let e = lock_dir(&dir).unwrap_err();
        assert_eq!(e.kind(), std::io::ErrorKind::WouldBlock);
        let e = Replace::begin(&dir, LAYOUT).unwrap_err();
        assert_eq!(e.kind(), std::io::ErrorKind::WouldBlock);
        drop(during);
        assert!(
            siblings(&dir).is_empty(),
            "a dropped replace leaves nothing"
        );
        drop(lock_dir(&dir).unwrap());
        // an entry the layout does not know is refused, and nothing changes
        std::fs::write(dir.join("notes.txt"), "mine").unwrap();
        let e = replace(&dir, &[("a.txt", "three")]).unwrap_err();
        assert_eq!(e.kind(), std::io::ErrorKind::InvalidInput);
        assert!(e.to_string().contains("'notes.txt'"), "{e}");
        assert_eq!(std::fs::read(dir.join("notes.txt")).unwrap(), b"mine");
        std::fs::remove_file(dir.join("notes.txt")).unwrap();
        assert_eq!(snapshot(&dir), second);
        // a tool writing outside its layout is caught at the commit, nothing changes
        let e = replace(&dir, &[("stray.txt", "x")]).unwrap_err();
        assert_eq!(e.kind(), std::io::ErrorKind::InvalidData);
        assert_eq!(snapshot(&dir), second);
        assert!(siblings(&dir).is_empty());
        let _ = std::fs::remove_dir_all(&root);
    }

    #[test]
    fn a_fault_at_any_replace_step_leaves_the_old_content_or_the_new() {
        // the exchange; the fallback's two renames, the next run finding the folder missing
        // or (a run that started between the renames) made anew and empty
        for (exchange, remade) in [(true, false), (false, false), (false, true)] {
            let root = tmp(&format!("replace-fault-{exchange}-{remade}"));
            let dir = root.join("out");
            let old: &[(&str, &str)] = &[("a.txt", "old"), ("figs/f.svg", "old")];
            let new: &[(&str, &str)] = &[("b.txt", "new"), ("figs/g.svg", "new")];
            std::fs::create_dir_all(dir.join("theirs")).unwrap();
            std::fs::write(dir.join("theirs/t.csv"), "kept").unwrap();
            replace(&dir, new).unwrap();
            let want_new = snapshot(&dir);
            replace(&dir, old).unwrap();
            let want_old = snapshot(&dir);
            fault::allow_exchange(exchange);
            let mut seen_new = false;
            for step in 0.. {
                fault::arm(Some(step));
                let r = replace(&dir, new);
                fault::disarm();
                if exchange || r.is_ok() {
                    // what a reader finds right after the kill, with no recovery
                    let now = snapshot(&dir);
                    assert!(now == want_old || now == want_new, "step {step}: {now:?}");
                }
                if remade && !dir.exists() {
                    drop(lock_dir(&dir).unwrap());
                }
                // the next run cleans up (and, after the fallback's first rename, restores)
                drop(Replace::begin(&dir, LAYOUT).unwrap());
                assert!(
                    siblings(&dir).is_empty(),
                    "step {step}: {:?}",
                    siblings(&dir)
                );
                let now = snapshot(&dir);
                assert!(now == want_old || now == want_new, "step {step}: {now:?}");
                seen_new |= now == want_new && r.is_err();
                if r.is_ok() {
                    assert_eq!(now, want_new);
                    assert!(step >= 4, "only {step} fault points");
                    break;
                }
                replace(&dir, old).unwrap();
            }
            fault::allow_exchange(true);
            assert!(seen_new, "a kill after the switch keeps the new content");
            let _ = std::fs::remove_dir_all(&root);
        }
    }
}
