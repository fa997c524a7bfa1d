//! Fault injection against the example binaries, as an unkind operator would try them:
//! `kill -9` of a tiny training at chosen instants and a rerun that must give the bits of
//! the uninterrupted run; two runs into one folder; a killed parent leaving no run behind;
//! edited checkpoint files; a closed and a full standard output; an unwritable `--out`;
//! `evaluate`'s folder replaced as a whole (two protocols never mixed, `kill -9` leaving the
//! old set or the new); an `--out` holding another SRM as a usage error. (Every step of a
//! commit is covered in-process by `aerotrack-ppo`'s, `aerotrack-recognition`'s and
//! `aerotrack-eval`'s tests with `aerotrack_files::fault`.)

use std::collections::BTreeMap;
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use aerotrack_files::{lock_dir, resolve};

/// The example binary `name` (built beside this test by `cargo test`).
fn bin(name: &str) -> Command {
    let exe = std::env::current_exe().unwrap();
    let debug = exe.parent().and_then(Path::parent).unwrap();
    let mut cmd = Command::new(debug.join("examples").join(name));
    cmd.env("CANDLE_NUM_THREADS", "1")
        .env("RAYON_NUM_THREADS", "1");
    cmd
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("aerotrack-faults-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A training of a few seconds: 2-episode segments of 30 steps, tiny networks.
fn tiny_config(dir: &Path) -> PathBuf {
    let path = dir.join("tiny.toml");
    std::fs::write(
        &path,
        "max_steps = 30\nenvs = 2\nhidden = 8\nminibatch = 16\nseq_len = 8\nupdate_every = 10\n\
         checkpoint_every = 2\nanneal_lr = false\n",
    )
    .unwrap();
    path
}

fn train(config: &Path, out: &Path, episodes: u64) -> Command {
    let mut cmd = bin("train_ppo");
    cmd.args([
        "--recognizer",
        "teacher",
        "--episodes",
        &episodes.to_string(),
        "--config",
    ])
    .arg(config)
    .arg("--out")
    .arg(out)
    .stdout(Stdio::null())
    .stderr(Stdio::piped());
    cmd
}

fn run(mut cmd: Command) -> Output {
    cmd.output().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Every file of the run's live content with its bytes.
fn content(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    resolve(dir).and_then(|r| r.read_all()).unwrap()
}

/// Whether some process holds the folder's lock.
fn locked(dir: &Path) -> bool {
    lock_dir(dir).is_err_and(|e| e.kind() == std::io::ErrorKind::WouldBlock)
}

fn wait_until(what: &str, limit: Duration, mut ok: impl FnMut() -> bool) {
    let t0 = Instant::now();
    while !ok() {
        assert!(t0.elapsed() < limit, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(5));
    }
}

#[test]
fn a_training_killed_at_any_instant_resumes_to_the_uninterrupted_bits() {
    let root = tmp("kill");
    let config = tiny_config(&root);
    let episodes = 6;
    let full = root.join("full");
    let t0 = Instant::now();
    let o = run(train(&config, &full, episodes));
    assert!(o.status.success(), "{}", stderr(&o));
    let took = t0.elapsed();
    let want = content(&full);
    // kill -9 right after each commit (polling for the pointer's changes) and at instants
    // spread over the run
    let mut kills = Vec::new();
    for k in 0..6u32 {
        let part = root.join(format!("part{k}"));
        let mut child = train(&config, &part, episodes).spawn().unwrap();
        if k < 3 {
            let pointer = part.join(aerotrack_files::POINTER);
            let commits = k + 1;
            let mut seen = 0;
            let mut last = Vec::new();
            let t = Instant::now();
            while seen < commits && t.elapsed() < took * 4 + Duration::from_secs(5) {
                if let Ok(now) = std::fs::read(&pointer)
                    && now != last
                {
                    seen += 1;
                    last = now;
                }
                if child.try_wait().unwrap().is_some() {
                    break;
                }
                std::thread::sleep(Duration::from_millis(1));
            }
        } else {
            std::thread::sleep(took.mul_f64(f64::from(k - 2) * 0.25));
        }
        child.kill().unwrap();
        let status = child.wait().unwrap();
        kills.push(status.success());
        // whatever the kill left, the folder is the old or the new content, whole
        if aerotrack_files::is_committed(&part) {
            resolve(&part).unwrap().verify_all().unwrap();
        }
        let o = run(train(&config, &part, episodes));
        assert!(o.status.success(), "kill {k}: {}", stderr(&o));
        assert!(
            content(&part) == want,
            "kill {k}: the resumed run's bits differ"
        );
    }
    assert!(
        kills.iter().any(|finished| !finished),
        "no kill landed mid-run"
    );
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn a_second_run_into_one_folder_fails_at_once_and_the_first_is_untouched() {
    let root = tmp("two");
    let config = tiny_config(&root);
    let out = root.join("out");
    let mut first = train(&config, &out, 40).spawn().unwrap();
    // its first commit: it holds the lock from before its first episode
    wait_until("the first run's commit", Duration::from_secs(120), || {
        aerotrack_files::is_committed(&out)
    });
    let t0 = Instant::now();
    let mut second = train(&config, &out, 40);
    second.arg("--seed").arg("7");
    let o = run(second);
    assert!(t0.elapsed() < Duration::from_secs(10));
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("another run is writing") && e.lines().count() == 1,
        "{e}"
    );
    first.kill().unwrap();
    first.wait().unwrap();
    // a killed run's lock is released by the operating system
    assert!(!locked(&out));
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn killing_the_process_started_stops_the_run() {
    // without the thread variables the binary sets them by re-executing itself in place:
    // the process started is the run, so killing it leaves nothing writing
    let root = tmp("parent");
    let config = tiny_config(&root);
    let out = root.join("out");
    let mut cmd = train(&config, &out, 400);
    cmd.env_remove("CANDLE_NUM_THREADS")
        .env_remove("RAYON_NUM_THREADS");
    let mut child = cmd.spawn().unwrap();
    wait_until("the run's first commit", Duration::from_secs(120), || {
        aerotrack_files::is_committed(&out)
    });
    child.kill().unwrap();
    child.wait().unwrap();
    wait_until("the lock's release", Duration::from_secs(5), || {
        !locked(&out)
    });
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn edited_files_and_contradicting_options_are_refused_on_a_rerun() {
    let root = tmp("edit");
    let config = tiny_config(&root);
    let out = root.join("out");
    let o = run(train(&config, &out, 2));
    assert!(o.status.success(), "{}", stderr(&o));
    // another seed or envs than the folder's run: exit 2, naming the field
    for (flag, value, field) in [("--seed", "7", "seed"), ("--envs", "1", "envs")] {
        let mut cmd = train(&config, &out, 2);
        cmd.arg(flag).arg(value);
        let o = run(cmd);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{e}");
        assert!(
            e.contains("holds another run") && e.contains(&format!("{field}: ")),
            "{e}"
        );
    }
    // an edited config.toml (obs_scale) in the live checkpoint
    let live = resolve(&out).unwrap().dir;
    let path = live.join("config.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    std::fs::write(
        &path,
        text.replacen("obs_scale = [", "obs_scale = [2.0, ", 1),
    )
    .unwrap();
    let o = run(train(&config, &out, 2));
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("manifest"), "{e}");
    let o = run({
        let mut c = bin("evaluate");
        c.args(["--controller"])
            .arg(format!("ppo:{}", out.display()))
            .args(["--episodes", "1", "--out"])
            .arg(root.join("eval"));
        c
    });
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("manifest"), "{}", stderr(&o));
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn a_closed_pipe_ends_quietly_and_a_full_stdout_is_an_error() {
    // a closed pipe after the first line: exit 0, nothing on stderr
    let mut child = bin("trace")
        .args(["--steps", "3000"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut first)
        .unwrap();
    assert!(first.starts_with('{'));
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(o.stderr.is_empty(), "{}", stderr(&o));

    let root = tmp("pipe");
    let csv = root.join("wide.csv");
    std::fs::write(&csv, "a,b,c\n1,5,9\n2,6,10\n3,7,11\n4,8,12\n").unwrap();
    let mut child = bin("stats")
        .arg("sk-esd")
        .arg(&csv)
        .arg("--trace")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(!stderr(&o).contains("panicked"), "{}", stderr(&o));

    // a full stdout: exit 1 and one line
    if Path::new("/dev/full").exists() {
        let full = || {
            std::fs::OpenOptions::new()
                .write(true)
                .open("/dev/full")
                .unwrap()
        };
        for mut cmd in [
            {
                let mut c = bin("trace");
                c.args(["--steps", "50"]);
                c
            },
            {
                let mut c = bin("stats");
                c.arg("sk-esd").arg(&csv);
                c
            },
            {
                let mut c = bin("stats");
                c.arg("json");
                c
            },
        ] {
            let mut child = cmd
                .stdin(Stdio::piped())
                .stdout(full())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap();
            if let Some(mut i) = child.stdin.take() {
                let _ = writeln!(i, r#"{{"test":"cohen_d","x":[1,2],"y":[2,4]}}"#);
            }
            let o = child.wait_with_output().unwrap();
            let e = stderr(&o);
            assert_eq!(o.status.code(), Some(1), "{cmd:?}: {e}");
            assert!(
                e.contains("stdout") && e.lines().count() == 1,
                "{cmd:?}: {e}"
            );
        }
    }
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn an_unwritable_out_is_refused_before_any_work() {
    let root = tmp("unwritable");
    let config = tiny_config(&root);
    let file = root.join("a-file");
    std::fs::write(&file, "x").unwrap();
    for out in [file.clone(), file.join("below")] {
        let t0 = Instant::now();
        let o = run(train(&config, &out, 400));
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{e}");
        assert!(e.contains("--out") && e.lines().count() == 1, "{e}");
        assert!(t0.elapsed() < Duration::from_secs(10));
    }
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn a_huge_config_is_refused_quickly_with_a_short_message() {
    let root = tmp("huge");
    let big = root.join("big.toml");
    // one 50 MB line: refused before parsing, the message is one short line
    std::fs::write(&big, format!("seed = \"{}\"\n", "x".repeat(50 << 20))).unwrap();
    let t0 = Instant::now();
    let o = run(train(&big, &root.join("out"), 2));
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{}", &e[..e.len().min(300)]);
    assert!(
        e.contains("--config") && e.contains("larger than"),
        "{}",
        &e[..e.len().min(300)]
    );
    assert!(
        e.len() < 3_000 && e.lines().count() == 1,
        "{} bytes",
        e.len()
    );
    assert!(t0.elapsed() < Duration::from_secs(10));
    let _ = std::fs::remove_dir_all(&root);
}

/// `evaluate` of the hold controller, one episode per scenario, into `out`.
fn evaluate(protocol: &str, out: &Path) -> Command {
    let mut cmd = bin("evaluate");
    cmd.args([
        "--controller",
        "hold",
        "--episodes",
        "1",
        "--protocol",
        protocol,
    ])
    .arg("--out")
    .arg(out)
    .stdout(Stdio::null())
    .stderr(Stdio::piped());
    cmd
}

/// The visible files of a plain folder with their bytes.
fn files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap())
        .filter(|e| !e.file_name().to_string_lossy().starts_with('.'))
        .map(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            (name, std::fs::read(e.path()).unwrap())
        })
        .collect()
}

#[test]
fn an_evaluate_folder_holds_one_run_whole_after_reruns_and_kills() {
    let root = tmp("evaluate");
    // what each protocol writes into an empty folder
    let (all, robust) = (root.join("all"), root.join("robust"));
    let t0 = Instant::now();
    let o = run(evaluate("all", &all));
    assert!(o.status.success(), "{}", stderr(&o));
    // the shortest `all` run seen sets the kill instants: a first run slowed by a cold cache
    // or a busy machine would put every kill after the end
    let mut took = t0.elapsed();
    let o = run(evaluate("robustness", &robust));
    assert!(o.status.success(), "{}", stderr(&o));
    let (want_all, want_robust) = (files(&all), files(&robust));
    assert!(
        want_all.len() > want_robust.len() + 5,
        "{:?}",
        want_all.keys()
    );
    // a robustness run after an `all` run leaves only its own files, and back
    let out = root.join("out");
    for (protocol, want) in [
        ("all", &want_all),
        ("robustness", &want_robust),
        ("all", &want_all),
    ] {
        let t = Instant::now();
        let o = run(evaluate(protocol, &out));
        if protocol == "all" {
            took = took.min(t.elapsed());
        }
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(files(&out) == *want, "{protocol}: {:?}", files(&out).keys());
    }
    // kill -9 at instants spread over a run: the folder is the old set or the new, whole.
    // A kill that came after the run's end halves the instants, so that on any machine
    // several kills land mid-run
    let (mut killed, mut tries) = (0, 0u32);
    while killed < 4 && tries < 12 {
        let o = run(evaluate("robustness", &out));
        assert!(o.status.success(), "kill {tries}: {}", stderr(&o));
        let mut child = evaluate("all", &out).spawn().unwrap();
        std::thread::sleep(took.mul_f64(0.15 + f64::from(tries % 4) * 0.2));
        child.kill().unwrap();
        if child.wait().unwrap().success() {
            took = took.mul_f64(0.5);
        } else {
            killed += 1;
        }
        let now = files(&out);
        assert!(
            now == want_all || now == want_robust,
            "kill {tries}: {:?}",
            now.keys()
        );
        tries += 1;
    }
    assert!(killed > 0, "no kill landed mid-run in {tries} tries");
    // a folder holding a file evaluate does not write: refused before any work, untouched
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    let o = run(evaluate("robustness", &out));
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(
        e.contains("--out") && e.contains("'notes.txt'") && e.lines().count() == 1,
        "{e}"
    );
    assert_eq!(std::fs::read(out.join("notes.txt")).unwrap(), b"mine");
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn an_out_holding_another_srm_is_a_usage_error_naming_the_option() {
    let root = tmp("srm");
    let out = root.join("srm");
    let srm = |seed: &str, out: &Path| {
        let mut cmd = bin("train_srm");
        cmd.args(["--samples", "600", "--epochs", "1", "--seed", seed, "--out"])
            .arg(out)
            .stdout(Stdio::null())
            .stderr(Stdio::piped());
        cmd
    };
    let o = run(srm("0", &out));
    assert!(o.status.success(), "{}", stderr(&o));
    let o = run(srm("1", &out));
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(
        e.starts_with("error: --out") && e.contains("holds another SRM") && e.lines().count() == 1,
        "{e}"
    );
    // the same for an older layout's files, found before any work
    let old = root.join("old");
    std::fs::create_dir_all(&old).unwrap();
    std::fs::write(old.join("srm.json"), "{}").unwrap();
    let o = run(srm("0", &old));
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("--out") && e.contains("older layout"), "{e}");
    let _ = std::fs::remove_dir_all(&root);
}
