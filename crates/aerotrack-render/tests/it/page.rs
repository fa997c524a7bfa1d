//! The episode recorder's files, and its HTML page opened in a real headless browser
//! (Chromium, when installed: `scripts/test` installs it; skipped with a note otherwise,
//! failed instead when `AEROTRACK_REQUIRE_CHROMIUM=1`), its screenshot searched for the
//! frame's own pixels.

use std::path::{Path, PathBuf};
use std::process::Command;

use aerotrack_render::RenderSettings;
use aerotrack_render::episode::{RecordOptions, record};
use aerotrack_sim::{Env, GroundTruthController, Scenario, SimConfig};

fn chromium() -> Option<PathBuf> {
    ["chromium", "chromium-browser", "google-chrome"]
        .iter()
        .find_map(|name| {
            let out = Command::new("sh")
                .arg("-c")
                .arg(format!("command -v {name}"))
                .output()
                .ok()?;
            let path = String::from_utf8(out.stdout).ok()?.trim().to_string();
            (!path.is_empty()).then(|| PathBuf::from(path))
        })
}

fn decode(path: &Path) -> (usize, usize, Vec<[u8; 3]>) {
    let dec = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = dec.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    let ch = info.color_type.samples();
    let px = buf[..info.buffer_size()]
        .chunks(ch)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    (info.width as usize, info.height as usize, px)
}

fn recorded(dir: &Path) -> RenderSettings {
    let cfg = Scenario::builtin("robustness")
        .and_then(|s| s.apply(&SimConfig::default()))
        .unwrap();
    let settings = RenderSettings {
        width: 128,
        height: 96,
        ..RenderSettings::for_config(cfg.get())
    };
    let mut env = Env::new(&cfg);
    let mut gt = GroundTruthController::new(cfg.get());
    let options = RecordOptions {
        seed: 4,
        steps: 24,
        every: 10,
        gif_every: 2,
        gif_shrink: 1,
    };
    let r = record(&mut env, &mut gt, &settings, &options, dir).unwrap();
    assert_eq!((r.frames, r.pngs), (25, 3));
    assert!(r.gif_bytes > 1000 && r.apng_bytes > 1000);
    for f in [
        "episode.gif",
        "episode.apng",
        "episode.json",
        "index.html",
        "frames/0020.png",
        "ids/0010.png",
        "truth/0000.json",
    ] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }
    let truth: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("truth/0010.json")).unwrap()).unwrap();
    assert_eq!(truth["step"], 10);
    assert!(truth["truth"]["vehicle_pixels"].as_u64().unwrap() > 0);
    settings
}

#[test]
fn the_page_shows_the_frame_in_a_headless_browser() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("render-page");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let settings = recorded(&dir);
    let Some(browser) = chromium() else {
        assert!(
            std::env::var("AEROTRACK_REQUIRE_CHROMIUM").as_deref() != Ok("1"),
            "chromium is required but not installed"
        );
        eprintln!(
            "chromium not installed: the browser half of this test is skipped (scripts/test installs it)"
        );
        return;
    };
    let shot = dir.join("screenshot.png");
    let profile = dir.join("profile");
    let url = format!("file://{}#f=10", dir.join("index.html").display());
    let status = Command::new(browser)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--hide-scrollbars",
            "--force-device-scale-factor=1",
            "--window-size=1000,700",
            "--virtual-time-budget=5000",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg(format!("--screenshot={}", shot.display()))
        .arg(url)
        .output()
        .unwrap();
    assert!(
        shot.is_file(),
        "no screenshot: {}",
        String::from_utf8_lossy(&status.stderr)
    );
    let (sw, sh, s) = decode(&shot);
    let (fw, fh, f) = decode(&dir.join("frames/0010.png"));
    assert_eq!(
        (fw, fh),
        (settings.width as usize, settings.height as usize)
    );
    // Find the frame in the screenshot: its top-left 24 × 24 pixels within 3 levels.
    let close = |a: [u8; 3], b: [u8; 3]| a.iter().zip(b).all(|(x, y)| x.abs_diff(y) <= 3);
    let found = (0..sh.saturating_sub(fh)).find_map(|y| {
        (0..sw.saturating_sub(fw))
            .find(|&x| {
                (0..24).all(|j| (0..24).all(|i| close(s[(y + j) * sw + x + i], f[j * fw + i])))
            })
            .map(|x| (x, y))
    });
    let (x, y) = found.expect("the frame's pixels are not in the screenshot");
    let same = (0..fh)
        .flat_map(|j| (0..fw).map(move |i| (i, j)))
        .filter(|&(i, j)| close(s[(y + j) * sw + x + i], f[j * fw + i]))
        .count();
    eprintln!(
        "frame found at ({x}, {y}) in the {sw} × {sh} screenshot; {same} of {} pixels within 3 levels",
        fw * fh
    );
    assert!(same as f64 >= 0.99 * (fw * fh) as f64);
}
