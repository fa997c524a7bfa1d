//! `RENDERED.md` and its CSVs (`rendered/`): the detector's figures by size and zoom band
//! beside the floor, its calibration, `detector_p` against the teacher's p̄ on the SRM's
//! states, and the SRM trained on it.

use std::fmt::Write as _;
use std::path::Path;

use aerotrack_detect::metrics::BandJudged;
use aerotrack_recognition::SampleKind;
use aerotrack_registry::error::{Result, io, write_atomic};
use aerotrack_sim::World;

use super::RenderedSettings;
use super::detector::{BandLine, Judged};
use super::versus::{HEADER, SrmOnDetector, StateRow, States, csv_line};
use crate::names::{RENDERED_DIR, RENDERED_PAGE};
use crate::provenance::Record;

/// What the page is made from.
#[derive(Debug)]
pub struct Inputs<'a> {
    /// The sizes of the run.
    pub settings: &'a RenderedSettings,
    /// The world.
    pub world: &'a World,
    /// The detector and its figures.
    pub judged: &'a Judged,
    /// The SRM's states as the detector read them.
    pub states: &'a States,
    /// The SRM trained on `detector_p` (only when every state was read).
    pub srm: Option<&'a SrmOnDetector>,
    /// The run's wall time, seconds.
    pub seconds: f64,
}

/// The page's provenance: the rendered code fingerprint in place of the results one.
fn record(i: &Inputs<'_>) -> Record {
    let mut r = Record::now("rendered", &i.settings.kind, i.world.hash(), "none".into());
    r.code = super::code_hash();
    r
}

/// Writes the page and its CSVs into `dir` (a results folder's new content).
///
/// # Errors
/// A file that cannot be written.
pub fn write(dir: &Path, i: &Inputs<'_>) -> Result<()> {
    let sub = dir.join(RENDERED_DIR);
    std::fs::create_dir_all(&sub).map_err(|e| io(&sub, e))?;
    let rec = record(i);
    let bands = |lines: &[BandLine], what: &str| {
        let mut out = format!(
            "{}\n{what}_lo,{what}_hi,detector,frames,ap50,fp_per_frame,op_threshold,op_recall\n",
            rec.csv_line()
        );
        for l in lines {
            for (name, j) in [("network", &l.network), ("floor", &l.floor)] {
                let op = |f: fn(&aerotrack_detect::metrics::OperatingPoint) -> f64| {
                    j.operating
                        .map_or(String::new(), |o| format!("{:.4}", f(&o)))
                };
                let _ = writeln!(
                    out,
                    "{},{},{name},{},{:.4},{:.4},{},{}",
                    l.band.0,
                    top(l.band.1),
                    j.frames,
                    j.ap50,
                    j.fp_per_frame,
                    op(|o| o.threshold),
                    op(|o| o.recall)
                );
            }
        }
        out
    };
    let jm = &i.judged.judgement;
    write_atomic(
        &sub.join("sizes.csv"),
        bands(&jm.sizes, "size_px").as_bytes(),
    )?;
    write_atomic(&sub.join("zooms.csv"), bands(&jm.zooms, "zoom").as_bytes())?;
    let mut states = format!("{}\n{HEADER}\n", rec.csv_line());
    for r in &i.states.rows {
        states.push_str(&csv_line(r));
        states.push('\n');
    }
    write_atomic(&sub.join("states.csv"), states.as_bytes())?;
    write_atomic(&dir.join(RENDERED_PAGE), markdown(i, &rec).as_bytes())
}

/// A band's upper bound as printed (the open top band as "max").
fn top(x: f64) -> String {
    if x >= f64::MAX / 2.0 {
        "max".into()
    } else {
        format!("{x}")
    }
}

fn band_text(b: (f64, f64), unit: &str) -> String {
    if b.0 == 0.0 && b.1 >= f64::MAX / 2.0 {
        "all".into()
    } else if b.1 >= f64::MAX / 2.0 {
        format!("{}{unit} and more", b.0)
    } else if b.0 == 0.0 {
        format!("under {}{unit}", b.1)
    } else {
        format!("{}–{}{unit}", b.0, b.1)
    }
}

fn judged_cells(j: &BandJudged) -> String {
    let op = match j.operating {
        None => "—".to_string(),
        Some(o) if o.threshold > 1.0 => "0 (no box at that rate)".to_string(),
        Some(o) => format!("{:.3} at {:.3}", o.recall, o.threshold),
    };
    format!(
        "{} | {:.3} | {:.3} | {op}",
        j.frames, j.ap50, j.fp_per_frame
    )
}

fn markdown(i: &Inputs<'_>, rec: &Record) -> String {
    let s = i.settings;
    let jm = &i.judged.judgement;
    let mut p = String::new();
    let _ = writeln!(
        p,
        "# The rendered world: a detector that learns from its images\n"
    );
    let header = rec.header().replace(
        "(results fingerprint)",
        &format!(
            "(the rendered code fingerprint: the results fingerprint `{}` with the render, detector and page code `{}`)",
            aerotrack_registry::RESULTS_HASH,
            super::PAGE_HASH
        ),
    );
    let _ = writeln!(p, "{header}");
    if s.kind == "quick" {
        let _ = writeln!(
            p,
            "> **Toy sizes** (`--quick`): every number below is the plumbing's, not a finding.\n"
        );
    }
    let _ = writeln!(
        p,
        "Written by `cargo xtask rendered` ({} settings): a detector trained on {} rendered frames at {} × {} (root seed 0, zooms 20–400×, {} steps of 16 crops, hard negatives mined every {} steps), its zoom calibration fitted on {} frames of root seed 2 and every figure judged on {} frames of root seed 1 (zooms 1–400× in both). Labels come from the renderer's truth buffer only, never from the teacher's p̄. Weights `{}`. The design and every choice: `docs/MODEL.md` §8.\n",
        s.kind,
        jm.frames.0,
        s.width,
        s.width * 3 / 4,
        s.steps,
        s.mine_every,
        jm.frames.1,
        jm.frames.2,
        jm.weights_hash
    );
    detector_section(&mut p, jm);
    versus_section(&mut p, i);
    srm_section(&mut p, i);
    let _ = writeln!(p, "## Not yet on this page\n");
    let _ = writeln!(
        p,
        "The agents in the rendered world with the detector in the loop (issue 29, item 5), the engine-free simulator's speed against the rendered world's (item 6), and agents trained on the SRM of `detector_p` (item 4's second half) are not run by this command yet.\n"
    );
    let _ = writeln!(p, "## Cost\n");
    let _ = writeln!(
        p,
        "On the machine that wrote this page (the only part of it that depends on the machine): the detector {} ({:.0} s when it was trained, calibrated and judged); the network takes {:.1} ms a held-out frame and the floor {:.1} ms, one thread; {} states rendered and read by this run ({:.0} s); the whole run {:.0} s.",
        if i.judged.trained {
            "was trained by this run"
        } else {
            "came from the cache"
        },
        jm.seconds,
        jm.latency_ms,
        jm.floor_latency_ms,
        i.states.rendered,
        i.states.seconds,
        i.seconds
    );
    p
}

fn detector_section(p: &mut String, jm: &super::detector::Judgement) {
    let _ = writeln!(p, "## The detector on held-out frames\n");
    let _ = writeln!(
        p,
        "AP50 and false positives a frame at a score of 0.5, and the recall at the lowest threshold with at most 0.05 false positives a frame, by the vehicle's size (√ of its hull area at 1024 × 768; frames without the vehicle count in every band, frames with it less than half visible in none), beside the local-contrast floor ([{RENDERED_DIR}/sizes.csv]({RENDERED_DIR}/sizes.csv)). The bar (issue 29): AP50 ≥ 0.9 with ≤ 0.05 false positives a frame for vehicles of 64 px and more.\n"
    );
    let _ = writeln!(
        p,
        "| size | frames | AP50 | FP/frame | recall at ≤ 0.05 FP/frame (threshold) | floor: frames | AP50 | FP/frame | recall |\n|---|---:|---:|---:|---|---:|---:|---:|---|"
    );
    for l in &jm.sizes {
        let _ = writeln!(
            p,
            "| {} | {} | {} |",
            band_text(l.band, " px"),
            judged_cells(&l.network),
            judged_cells(&l.floor)
        );
    }
    let _ = writeln!(
        p,
        "\nBy the camera's zoom ([{RENDERED_DIR}/zooms.csv]({RENDERED_DIR}/zooms.csv)):\n"
    );
    let _ = writeln!(
        p,
        "| zoom | frames | AP50 | FP/frame | recall at ≤ 0.05 FP/frame (threshold) |\n|---|---:|---:|---:|---|"
    );
    for l in &jm.zooms {
        let _ = writeln!(
            p,
            "| {} | {} |",
            band_text(l.band, "×"),
            judged_cells(&l.network)
        );
    }
    let c = &jm.calibration;
    let _ = writeln!(
        p,
        "\n**`detector_p`**: the top box's probability of being the vehicle, from its score and the zoom (the zoom calibration). On the {} held-out frames with a box the top box is the vehicle in {} and a confuser in {} ({:.1} %); the expected calibration error over 10 bins is {:.3} for the raw score, {:.3} for one Platt scaling over all zooms and {:.3} for the zoom calibration.\n",
        c.counts.1,
        c.vehicle_confuser.0,
        c.vehicle_confuser.1,
        100.0 * c.vehicle_confuser.1 as f64 / c.counts.1.max(1) as f64,
        c.ece[0],
        c.ece[1],
        c.ece[2]
    );
    let _ = writeln!(
        p,
        "| zoom | frames | the top box is the vehicle | raw score | one Platt scaling | zoom calibration |\n|---|---:|---:|---:|---:|---:|"
    );
    for b in &c.bands {
        let _ = writeln!(
            p,
            "| {} | {} | {:.3} | {:.3} | {:.3} | {:.3} |",
            band_text(b.band, "×"),
            b.frames,
            b.vehicle_share,
            b.mean[0],
            b.mean[1],
            b.mean[2]
        );
    }
    p.push('\n');
}

/// Ranks from 1, ties given their mean rank.
fn ranks(x: &[f64]) -> Vec<f64> {
    let mut idx: Vec<usize> = (0..x.len()).collect();
    idx.sort_by(|&a, &b| x[a].total_cmp(&x[b]));
    let mut r = vec![0.0; x.len()];
    let mut i = 0;
    while i < idx.len() {
        let mut j = i;
        while j + 1 < idx.len() && x[idx[j + 1]] == x[idx[i]] {
            j += 1;
        }
        for &k in &idx[i..=j] {
            r[k] = (i + j) as f64 / 2.0 + 1.0;
        }
        i = j + 1;
    }
    r
}

/// Spearman's ρ: Pearson's correlation of the (mid)ranks.
pub fn spearman(a: &[f64], b: &[f64]) -> f64 {
    let (ra, rb) = (ranks(a), ranks(b));
    let n = ra.len().max(1) as f64;
    let (ma, mb) = (ra.iter().sum::<f64>() / n, rb.iter().sum::<f64>() / n);
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in ra.iter().zip(&rb) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma) * (x - ma);
        sbb += (y - mb) * (y - mb);
    }
    sab / (saa * sbb).sqrt()
}

fn summary_row(p: &mut String, label: &str, rows: &[&StateRow]) {
    if rows.is_empty() {
        let _ = writeln!(p, "| {label} | 0 | — | — | — |");
        return;
    }
    let n = rows.len() as f64;
    let mean = |f: fn(&StateRow) -> f64| rows.iter().map(|r| f(r)).sum::<f64>() / n;
    let _ = writeln!(
        p,
        "| {label} | {} | {:.3} | {:.3} | {:.3} |",
        rows.len(),
        mean(|r| r.teacher),
        mean(|r| r.detector),
        mean(|r| f64::from(u8::from(r.top_is_vehicle)))
    );
}

fn versus_section(p: &mut String, i: &Inputs<'_>) {
    let rows = &i.states.rows;
    let t: Vec<f64> = rows.iter().map(|r| r.teacher).collect();
    let d: Vec<f64> = rows.iter().map(|r| r.detector).collect();
    let _ = writeln!(p, "## The detector against the teacher\n");
    let _ = writeln!(
        p,
        "The SRM's own {} states (the default design, root seed 0: the reproduction's), every {} rendered in its episode's scene as the simulator left it, `detector_p` (0 without a box) beside the teacher's p̄ ([{RENDERED_DIR}/states.csv]({RENDERED_DIR}/states.csv)): {} states, Spearman's ρ {:.3}. The paper's anchors for its detector: p̄ ≈ 0.123 at the 50× start, ≈ 1 at 400×.\n",
        i.states.data.samples.len(),
        ordinal(i.settings.every),
        rows.len(),
        spearman(&t, &d)
    );
    let _ = writeln!(
        p,
        "| states | n | teacher p̄ | detector p̄ | the top box is the vehicle |\n|---|---:|---:|---:|---:|"
    );
    summary_row(p, "all", &rows.iter().collect::<Vec<_>>());
    for kind in SampleKind::ALL {
        let of: Vec<&StateRow> = rows.iter().filter(|r| r.kind == kind).collect();
        summary_row(p, kind.as_str(), &of);
    }
    for (lo, hi) in [
        (0.0, 25.0),
        (25.0, 45.0),
        (45.0, 55.0),
        (55.0, 100.0),
        (100.0, 200.0),
        (200.0, 350.0),
        (350.0, 401.0),
    ] {
        let of: Vec<&StateRow> = rows
            .iter()
            .filter(|r| r.kind == SampleKind::Tracking && r.zoom >= lo && r.zoom < hi)
            .collect();
        summary_row(p, &format!("tracking, zoom {lo}–{hi}×"), &of);
    }
    p.push('\n');
}

fn ordinal(k: usize) -> String {
    match k {
        1 => "one".into(),
        k => format!("{k}th"),
    }
}

fn srm_section(p: &mut String, i: &Inputs<'_>) {
    let _ = writeln!(p, "## The SRM trained on `detector_p`\n");
    let Some(srm) = i.srm else {
        let _ = writeln!(
            p,
            "Not run: the SRM needs every state's `detector_p`, and these settings render every {} (the default settings render them all).\n",
            ordinal(i.settings.every)
        );
        return;
    };
    let floor = srm.noise_floor.0;
    let bar = 0.05f64.max(1.5 * floor);
    let _ = writeln!(
        p,
        "The paper's §3.2 from pixels: the same data set, split, normalisation, initialisation and training as the reproduction's SRM, each state's label the detector's p̄. {} training and {} validation states; weights `{}`.\n\n| | MAE |\n|---|---:|\n| validation, against `detector_p` | {:.4} |\n| the best constant | {:.4} |\n| validation, against the teacher's p̄ | {:.4} |\n| label noise: `detector_p` of the same state with another noise seed ({} validation states) | {:.4} |\n| the SRM against those other labels | {:.4} |\n\nThe bar (issue 29): held-out MAE ≤ 0.05 or ≤ 1.5× the label-noise floor, whichever is larger, here {bar:.4}: **{}**.\n",
        srm.sizes.0,
        srm.sizes.1,
        srm.weights_hash,
        srm.val_mae,
        srm.constant_mae,
        srm.teacher_mae,
        srm.noise_floor.1,
        floor,
        srm.srm_vs_noise,
        if srm.val_mae <= bar { "met" } else { "not met" }
    );
}
