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
use super::agents::{DETECTOR, Rewards, TEACHER};
use super::detector::{BandLine, Judged};
use super::speed::{EXTRAPOLATED_EPISODES, Speed};
use super::versus::{HEADER, SrmOnDetector, StateRow, States, csv_line};
use super::world::{Figures, Worlds};
use crate::pages::text::text_table;
use aerotrack_ppo::run::Provenance;
use aerotrack_registry::recipes::OURS;

/// The detector family's name in the page's provenance.
const DETECTOR_AGENTS: &str = "ours@srm-detector";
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
    /// The SRM trained on `detector_p` (only when every state was read, or `--quick`).
    pub srm: Option<&'a SrmOnDetector>,
    /// The SRM's validation states read in other scenes (with the SRM).
    pub scenes: Option<&'a super::scenes::SceneFloor>,
    /// The agents trained with it beside the reproduction's (with the SRM).
    pub rewards: Option<&'a Rewards>,
    /// Every controller in the rendered world and engine-free.
    pub worlds: Option<&'a Worlds>,
    /// Algorithm 1 timed in both worlds.
    pub speed: Option<&'a Speed>,
    /// The workspace root (paths on the page are relative to it).
    pub root: &'a Path,
    /// The run's wall time, seconds.
    pub seconds: f64,
}

impl Inputs<'_> {
    /// `path` relative to the workspace root when inside it.
    fn show(&self, path: &Path) -> String {
        path.strip_prefix(self.root)
            .unwrap_or(path)
            .display()
            .to_string()
    }
}

/// The page's provenance: the rendered code fingerprint in place of the results one.
fn record(i: &Inputs<'_>) -> Record {
    let agents = i.rewards.map_or("none".into(), |r| {
        let seeds = |a: &[crate::stages::PpoOutcome]| a.iter().map(|x| x.seed).collect();
        let mut agents = vec![
            (OURS, seeds(&r.teacher.1)),
            (DETECTOR_AGENTS, seeds(&r.detector.1)),
        ];
        // the rendered world's other agents: the first seed of each
        if i.worlds.is_some() {
            for name in [
                aerotrack_registry::recipes::PAPER,
                aerotrack_registry::recipes::RECOVERY,
            ] {
                agents.push((name, vec![r.plan.seed]));
            }
        }
        crate::provenance::agents_field(&agents)
    });
    let mut r = Record::now("rendered", &i.settings.kind, i.world.hash(), agents);
    r.code = crate::provenance::rendered_code_hash();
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
    write_atomic(
        &sub.join("disagreement.csv"),
        format!(
            "{}\n{}",
            rec.csv_line(),
            super::findings::map_csv(&i.states.rows)
        )
        .as_bytes(),
    )?;
    if let Some(sc) = i.scenes {
        write_atomic(
            &sub.join("scenes.csv"),
            format!("{}\n{}", rec.csv_line(), super::scenes::csv_rows(sc)).as_bytes(),
        )?;
    }
    if let Some(w) = i.worlds {
        write_atomic(
            &sub.join("world.csv"),
            format!("{}\n{}", rec.csv_line(), world_csv(w)).as_bytes(),
        )?;
    }
    if let Some(sp) = i.speed {
        write_atomic(
            &sub.join("speed.csv"),
            format!("{}\n{}", rec.csv_line(), speed_csv(sp)).as_bytes(),
        )?;
    }
    if let Some(r) = i.rewards {
        write_atomic(
            &sub.join("agents.csv"),
            format!("{}\n{}", rec.csv_line(), agents_csv(r)).as_bytes(),
        )?;
    }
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
    if j.frames == 0 {
        return "0 | — | — | —".into();
    }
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
            crate::provenance::RENDERED_PAGE_HASH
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
    agents_section(&mut p, i);
    world_section(&mut p, i);
    if let Some(sp) = i.speed {
        speed_section(&mut p, sp);
    }
    let _ = writeln!(p, "## Cost\n");
    let _ = write!(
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
    if let Some(w) = i.worlds {
        let _ = write!(
            p,
            " The rendered world's stage took {:.0} s: {} of its {} (controller, scenario) units rendered in it ({:.0} s of rendering, reading and acting, {} episodes at a time), the rest from the cache.",
            w.seconds,
            w.rendered_units.0,
            w.rendered_units.1,
            w.render_seconds,
            w.config.threads.unwrap_or(1)
        );
    }
    if let Some(r) = i.rewards {
        let all: Vec<&crate::stages::PpoOutcome> =
            r.teacher.1.iter().chain(&r.detector.1).collect();
        let trained: Vec<&&crate::stages::PpoOutcome> = all
            .iter()
            .filter(|a| a.provenance != Provenance::Reused)
            .collect();
        let _ = write!(
            p,
            " The agents' stage took {:.0} s: {} of its {} agents trained or resumed in it ({:.0} s of training, side by side on {} threads), the rest reused from matching checkpoints.",
            r.seconds,
            trained.len(),
            all.len(),
            trained.iter().fold(0.0, |sum, a| sum + a.seconds),
            r.plan.threads
        );
    }
    p.push('\n');
    p
}

/// The agents' CSV: one row per agent of each family.
fn agents_csv(r: &Rewards) -> String {
    let [t, d] = r.figures();
    let tail = r.analyses[0].first().map_or(100, |a| a.iq[0].tail_steps);
    let mut csv = format!("reward,recipe,training_seed,cle_deg,ro_pct,outfov_runs,p_last{tail}\n");
    for (name, agents, figures) in [
        ("teacher-srm", &r.teacher.1, &t),
        ("detector-srm", &r.detector.1, &d),
    ] {
        for (a, f) in agents.iter().zip(figures) {
            let _ = writeln!(
                csv,
                "{name},{},{},{:.6},{:.6},{},{:.6}",
                a.recipe, a.seed, f.cle_deg, f.ro, f.out_fov, f.p_tail
            );
        }
    }
    csv
}

fn agents_section(p: &mut String, i: &Inputs<'_>) {
    let _ = writeln!(p, "## Agents trained with the SRM of `detector_p`\n");
    let Some(r) = i.rewards else {
        let _ = writeln!(p, "Not run: there is no SRM on `detector_p` (see above).\n");
        return;
    };
    let plan = &r.plan;
    let sizes = &plan.sizes;
    let _ = writeln!(
        p,
        "The paper's pipeline closed: {} agents of `{OURS}` (training seeds {}–{}, {} episodes, checkpoints chosen on validation episodes) trained engine-free with the SRM above as the reward's recogniser, beside the reproduction's `{OURS}` agents of the same seeds, whose SRM learned the teacher's p̄ (weights `{}` and `{}`); both run through the paper's protocols on the reproduction's episodes ({} per stability scenario, {} robustness runs) beside the baselines, in the simulator with its own sensor ([{RENDERED_DIR}/agents.csv]({RENDERED_DIR}/agents.csv)). CLE: the mean over the stability scenarios in degrees; Ro: the robustness protocol's total; p̄: the teacher's, over the stability episodes' last frames.\n",
        r.detector.1.len(),
        r.detector.1.first().map_or(0, |a| a.seed),
        r.detector.1.last().map_or(0, |a| a.seed),
        sizes.train.episodes,
        r.teacher.0.weights_hash,
        r.detector.0.weights_hash,
        sizes.eval.stability_episodes,
        sizes.eval.robustness_runs,
    );
    let [t, d] = r.figures();
    let mut rows = Vec::new();
    for (label, agents, figures) in [(TEACHER, &r.teacher.1, &t), (DETECTOR, &r.detector.1, &d)] {
        for (a, f) in agents.iter().zip(figures) {
            rows.push(vec![
                format!("`{label}`"),
                a.seed.to_string(),
                format!("{:.4}", f.cle_deg),
                format!("{:.2}", f.ro),
                f.out_fov.to_string(),
                format!("{:.3}", f.p_tail),
            ]);
        }
    }
    let tail = r.analyses[0].first().map_or(100, |a| a.iq[0].tail_steps);
    p.push_str(&text_table(
        &[
            "agents",
            "training seed",
            "CLE °",
            "Ro total %",
            "outFoV runs",
            &format!("p̄ last {tail} frames"),
        ],
        &rows,
    ));
    let _ = writeln!(
        p,
        "\nAgent-level comparisons: each family's agents a matrix of agents × scenarios, each interval a 95 % percentile interval of {} bootstrap replicates resampling the agents jointly over the scenarios; a baseline is one row.\n",
        aerotrack_stats::agents::BOOTSTRAP_REPLICATES
    );
    p.push_str(&crate::pages::agents::comparisons(
        (TEACHER, &r.analyses[0]),
        (DETECTOR, &r.analyses[1]),
        &crate::plan::BASELINES,
    ));
    p.push('\n');
}

fn detector_section(p: &mut String, jm: &super::detector::Judgement) {
    let _ = writeln!(p, "## The detector on held-out frames\n");
    let _ = writeln!(
        p,
        "AP50 and false positives a frame at a score of 0.5, and the recall at the lowest threshold with at most 0.05 false positives a frame, by the vehicle's size at the shot's magnification (√ of the hull area it has with the camera aimed at it at the shot's zoom, at 1024 × 768, which a frame without the vehicle in view has too: every frame counts in the band of the magnification it was taken at; frames with the vehicle less than half visible in none), beside the local-contrast floor ([{RENDERED_DIR}/sizes.csv]({RENDERED_DIR}/sizes.csv)). The bar (issue 29): AP50 ≥ 0.9 with ≤ 0.05 false positives a frame for vehicles of 64 px and more.\n"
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
    let teacher = &i.world.base().teacher;
    super::findings::section(p, rows, teacher.e0, teacher.e1);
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
            "Not run: the SRM needs every state's `detector_p`, and these settings render every {} (the default settings render them all; `--quick` trains it on the states it read, as plumbing).\n",
            ordinal(i.settings.every)
        );
        return;
    };
    let floor = srm.noise_floor.0;
    let bar = 0.05f64.max(1.5 * floor);
    let _ = writeln!(
        p,
        "The paper's §3.2 from pixels: the same data set, split, normalisation, initialisation and training as the reproduction's SRM, each state's label the detector's p̄{}. {} training and {} validation states; weights `{}`, saved as the reward of the agents below (the recogniser `srm:{}`).\n\n| | MAE |\n|---|---:|\n| validation, against `detector_p` | {:.4} |\n| the best constant | {:.4} |\n| validation, against the teacher's p̄ | {:.4} |\n| label noise: `detector_p` of the same state with another noise seed ({} validation states) | {:.4} |\n| the SRM against those other labels | {:.4} |\n\nThe bar (issue 29): held-out MAE ≤ 0.05 or ≤ 1.5× the label-noise floor, whichever is larger, here {bar:.4}: **{}**.\n",
        if srm.every_state {
            ""
        } else {
            " (only the states read: the plumbing, not a finding)"
        },
        srm.sizes.0,
        srm.sizes.1,
        srm.weights_hash,
        i.show(&srm.dir),
        srm.val_mae,
        srm.constant_mae,
        srm.teacher_mae,
        srm.noise_floor.1,
        floor,
        srm.srm_vs_noise,
        if srm.val_mae <= bar { "met" } else { "not met" }
    );
    knn_paragraph(p, i);
    scene_paragraph(p, i, srm, bar);
}

/// The noise floor's states read in other scenes: what the scene adds to the label noise.
fn scene_paragraph(p: &mut String, i: &Inputs<'_>, srm: &SrmOnDetector, bar: f64) {
    let Some(sc) = i.scenes else {
        return;
    };
    if sc.states == 0 {
        return;
    }
    let floor = srm.noise_floor.0;
    let (lo, hi) = (sc.spread - 2.0 * sc.se.0, sc.loo - 2.0 * sc.se.1);
    let verdict = if lo > bar {
        format!(
            "Both ends lie above the bar's {bar:.4} by more than two standard errors: against this detector's readings, no SRM blind to the scene can be expected to meet it."
        )
    } else if hi > bar {
        format!(
            "The bar's {bar:.4} lies within two standard errors of the low end and below the high end: a predictor blind to the scene could meet it only at its best, and the SRM's {:.4} is {} the high end's {:.4}.",
            srm.val_mae,
            if (srm.val_mae - sc.loo).abs() <= 2.0 * sc.se.1 {
                "within two standard errors of"
            } else if srm.val_mae > sc.loo {
                "above"
            } else {
                "below"
            },
            sc.loo
        )
    } else if srm.val_mae > bar {
        format!(
            "The range lies within the bar's {bar:.4}: the scene alone does not explain the SRM's miss."
        )
    } else {
        format!("The range lies within the bar's {bar:.4}, as the SRM's error does.")
    };
    let ratio = if floor > 0.0 {
        format!("{:.1}× the floor", sc.pair / floor)
    } else {
        "the floor being 0".into()
    };
    let _ = writeln!(
        p,
        "**The scene's part of the label noise** ([rendered/scenes.csv](rendered/scenes.csv): each state's readings, its own scene's as scene 0, and the SRM's prediction). The noise floor's {n} validation states, each rendered again in {k} other scenes (another sun, ground, clutter and confusers, and vehicle colour; the same simulator state, camera, blur and noise seed) and read by the same detector: a state's reading in another scene differs from its reading in its own by {pair:.4} on average — the noise floor's measure with the scene redrawn instead of the noise, {ratio} — and the SRM is off the other scenes' readings by {vs:.4} (by {own:.4} on its own validation labels). The least MAE on these readings of a predictor that gives a state one value whatever its scene lies between two estimates: the mean distance of each state's {all} readings to their median, {spread:.4} ± {se_in:.4} (in-sample: if anything low), and the distance of each reading to the median of the state's other readings, {loo:.4} ± {se_loo:.4} (out of sample from fewer readings: if anything high; ± one standard error over the states); the SRM's against the same readings is {vs_all:.4}. {verdict}\n",
        n = sc.states,
        k = sc.scenes,
        pair = sc.pair,
        vs = sc.srm_vs_scenes,
        own = srm.val_mae,
        all = sc.scenes + 1,
        spread = sc.spread,
        se_in = sc.se.0,
        loo = sc.loo,
        se_loo = sc.se.1,
        vs_all = sc.srm_vs_all,
    );
}

/// What any function of the SRM's inputs could reach: the nearest-neighbour estimate on
/// both labels, beside the two SRMs.
fn knn_paragraph(p: &mut String, i: &Inputs<'_>) {
    let data = &i.states.data;
    if i.states.rows.len() != data.samples.len() {
        return;
    }
    let Ok(split) = data.split(aerotrack_recognition::TrainConfig::default().val_fraction) else {
        return;
    };
    let detector: Vec<f64> = i.states.rows.iter().map(|r| r.detector).collect();
    let teacher: Vec<f64> = data.samples.iter().map(|s| s.label).collect();
    let k = super::findings::KNN_K;
    let (Some(d), Some(t)) = (
        super::findings::knn_mae(data, &detector, &split, k),
        super::findings::knn_mae(data, &teacher, &split, k),
    ) else {
        return;
    };
    let Some(teacher_srm) = i
        .rewards
        .and_then(|r| r.teacher.0.val_mae)
        .map(|m| format!("validation MAE {m:.4} (the reproduction's SRM)"))
    else {
        return;
    };
    let _ = writeln!(
        p,
        "The same network on the same states reaches {srm_t} on the teacher's labels; a {k}-nearest-neighbour regression on the same inputs (the four state features z-scored over the training states, and f; each validation state predicted by its neighbours among the training states) reaches {t:.4} on the teacher's labels and {d:.4} on `detector_p`. By either learner the detector's p̄ is several times harder to predict from the SRM's inputs than the teacher's, and the sensor noise alone ({floor:.4}, the floor above) is well under the SRM's error. What the detector's reading depends on and the SRM's inputs do not hold is first of all the scene around the vehicle — its clutter and confusers, the light, the vehicle's colour — which the noise floor keeps as it was; the teacher's p̄ has no scene, which is why the same inputs predict it so well. The next paragraph measures the scene's part.\n",
        srm_t = teacher_srm,
        floor = i.srm.map_or(f64::NAN, |s| s.noise_floor.0)
    );
}

fn opt_step(s: Option<u32>) -> String {
    s.map_or("never".into(), |k| k.to_string())
}

/// The rendered world's CSV: one row per controller and world.
fn world_csv(w: &Worlds) -> String {
    let mut csv = String::from(
        "controller,world,cle_deg,ro_pct,outfov_runs,p_tail,p_reach_step,teacher_p_tail\n",
    );
    for c in &w.controllers {
        for (world, f) in [("engine-free", &c.engine_free), ("rendered", &c.rendered)] {
            let _ = writeln!(
                csv,
                "{},{world},{:.6},{:.6},{},{:.6},{},{}",
                c.name.replace(',', ";"),
                f.cle_deg,
                f.ro,
                f.out_fov,
                f.p_tail,
                f.p_reach.map_or(String::new(), |k| k.to_string()),
                f.teacher_tail.map_or(String::new(), |t| format!("{t:.6}"))
            );
        }
    }
    csv
}

/// A plain sentence on one controller's gap between the worlds.
fn gap_sentence(name: &str, e: &Figures, r: &Figures) -> String {
    let ratio = if e.cle_deg > 0.0 {
        format!(" ({:.2}×)", r.cle_deg / e.cle_deg)
    } else {
        String::new()
    };
    format!(
        "`{name}`: CLE {:.4}° engine-free, {:.4}° through the detector{ratio}; Ro {:.2} % and {:.2} % ({} and {} runs out of view at the signal's return); p̄ over the last frames {:.3} (the teacher's) and {:.3} (`detector_p`).",
        e.cle_deg, r.cle_deg, e.ro, r.ro, e.out_fov, r.out_fov, e.p_tail, r.p_tail
    )
}

fn world_section(p: &mut String, i: &Inputs<'_>) {
    let _ = writeln!(p, "## The agents in the rendered world\n");
    let Some(w) = i.worlds else {
        let _ = writeln!(p, "Not run: it needs the agents above.\n");
        return;
    };
    let c = &w.config;
    let _ = writeln!(
        p,
        "The paper's protocols with every controller seeing through the detector: each simulator frame rendered at {} × {} in its episode's scene and read, the top box the observation, with the simulator sensor's latency and signal cut ([{RENDERED_DIR}/world.csv]({RENDERED_DIR}/world.csv)); beside them the same controllers on the same episodes in the engine-free simulator with its own sensor. A reduced size ({} episodes per stability scenario, {} robustness runs, {} steps, root seed {}; `--full-world` runs the paper's 30 and 50). CLE and Ro are the simulator's truth in both worlds; p̄ is the teacher's engine-free and the detector's `detector_p` in the rendered world (the teacher's p̄ of the same frames beside it), over the last {} frames of the stability episodes (the rendered world's series ends a frame earlier: the frame after the last action is not rendered); \"reaches\" is the first step the mean p̄ is ≥ {}. `quantized-truth` acts on the truth, not on the observation: it is the same controller in both worlds.\n",
        i.settings.width,
        i.settings.width * 3 / 4,
        c.stability_episodes,
        c.robustness_runs,
        c.steps,
        c.root_seed,
        aerotrack_eval::metrics::IMAGE_QUALITY_TAIL,
        aerotrack_eval::metrics::IMAGE_QUALITY_TARGET,
    );
    let rows: Vec<Vec<String>> = w
        .controllers
        .iter()
        .map(|x| {
            let (e, r) = (&x.engine_free, &x.rendered);
            vec![
                format!("`{}`", x.name),
                format!("{:.4}", e.cle_deg),
                format!("{:.4}", r.cle_deg),
                format!("{:.2}", e.ro),
                format!("{:.2}", r.ro),
                format!("{:.3}", e.p_tail),
                format!("{:.3}", r.p_tail),
                r.teacher_tail.map_or("—".into(), |t| format!("{t:.3}")),
                opt_step(e.p_reach),
                opt_step(r.p_reach),
            ]
        })
        .collect();
    p.push_str(&text_table(
        &[
            "controller",
            "CLE ° engine-free",
            "CLE ° rendered",
            "Ro % engine-free",
            "Ro % rendered",
            "p̄ engine-free",
            "`detector_p` rendered",
            "teacher p̄ rendered",
            "reaches, engine-free",
            "reaches, rendered",
        ],
        &rows,
    ));
    p.push('\n');
    for x in &w.controllers {
        let _ = writeln!(
            p,
            "- {}",
            gap_sentence(&x.name, &x.engine_free, &x.rendered)
        );
    }
    p.push('\n');
    verdicts_table(p, w);
}

/// Each agent's verdicts on the paper's claims, engine-free → rendered, judged by the
/// reproduction's rules with the agent as `ppo` beside `pid` and `ground-truth` of the
/// same world.
fn verdicts_table(p: &mut String, w: &Worlds) {
    let _ = writeln!(
        p,
        "Each agent's verdicts on the paper's claims in both worlds (engine-free → rendered), by the reproduction's rules with the agent beside `pid` and `ground-truth` of the same world, on these episodes (one agent each, not the reproduction's seeds; the image-quality claims read `detector_p` in the rendered world):\n"
    );
    let Some(first) = w.verdicts.iter().find_map(|v| v.engine_free.as_ref().ok()) else {
        for v in &w.verdicts {
            if let Err(e) = &v.engine_free {
                let _ = writeln!(p, "- `{}`: no verdicts ({e})", v.agent);
            }
        }
        p.push('\n');
        return;
    };
    let mut headers = vec!["source".to_string(), "claim".into(), "paper".into()];
    headers.extend(w.verdicts.iter().map(|v| format!("`{}`", v.agent)));
    let level = |r: &std::result::Result<Vec<crate::analysis::claims::Claim>, String>, i: usize| {
        r.as_ref()
            .ok()
            .and_then(|c| c.get(i))
            .map_or("—".to_string(), |c| c.level.to_string())
    };
    let mut changed = Vec::new();
    let rows: Vec<Vec<String>> = first
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let mut r = vec![c.source.to_string(), c.claim.clone(), c.paper.clone()];
            for v in &w.verdicts {
                let (e, x) = (level(&v.engine_free, i), level(&v.rendered, i));
                if e != x {
                    changed.push(format!("`{}` on “{}” ({e} → {x})", v.agent, c.claim));
                }
                r.push(format!("{e} → {x}"));
            }
            r
        })
        .collect();
    let refs: Vec<&str> = headers.iter().map(String::as_str).collect();
    p.push_str(&text_table(&refs, &rows));
    p.push('\n');
    if changed.is_empty() {
        let _ = writeln!(p, "No verdict changes between the worlds.\n");
    } else {
        let _ = writeln!(
            p,
            "The verdicts the detector changes: {}.\n",
            changed.join("; ")
        );
    }
    for v in &w.verdicts {
        for (world, r) in [("engine-free", &v.engine_free), ("rendered", &v.rendered)] {
            if let Err(e) = r {
                let _ = writeln!(p, "- `{}`, {world}: no verdicts ({e})", v.agent);
            }
        }
    }
}

/// The speed CSV: one row per timed run.
fn speed_csv(sp: &Speed) -> String {
    let mut out = String::from(
        "world,rsum_stop,episodes,rsum_stopped,env_steps,total_s,step_s,act_s,collect_s,update_s,render_s,detect_s,sight_s\n",
    );
    for r in &sp.runs {
        let t = &r.timings;
        let _ = writeln!(
            out,
            "{},{},{},{},{},{:.3},{:.3},{:.3},{:.3},{:.3},{:.3},{:.3},{:.3}",
            r.world,
            r.rsum_stop,
            r.episodes,
            r.stopped,
            t.env_steps,
            t.total,
            t.step,
            t.act,
            t.collect,
            t.update,
            r.sight_part("render"),
            r.sight_part("detect"),
            t.sight
        );
    }
    out
}

/// Item 6: Algorithm 1 timed in both worlds, its breakdown and the ratios.
fn speed_section(p: &mut String, sp: &Speed) {
    let _ = writeln!(
        p,
        "## Training speed: the engine-free simulator against the rendered world\n\nAn analogue of the paper's \"training in the engine takes more than 9× as long\", measured against our own renderer and detector, not against Unreal Engine. Algorithm 1 (the `paper` recipe, seed 0, its SRM as the reward's recogniser) trained for the same {} episodes twice: once seeing through the simulator's own sensor, once through the rendered camera and the detector (every frame rendered and read, {} rendering threads); each with the r_sum early stop on (Algorithm 1) and off, since the paper's figure mixes the simulator with its training strategy. The simulator moves the vehicle in both; the observation, and every part of the training reward that reads it (the paper's −m·p counts only when the vehicle is reported found) with the r_sum stop, are the detector's in the rendered world, so the two runs' policies and episode lengths differ after the first update: the time per environment step is the fair ratio, the time per episode the one a user pays. Times are this machine's ({} logical cores); the extrapolation multiplies the time per episode of these first episodes by {} (with the stop on, episodes lengthen as training goes on, so that figure is a floor; with it off every episode is 400 steps). \"collect\" is the training reward, the r_sum rule and an episode's end (its critic values: Algorithm 1's one environment values its steps when its episode ends); \"scene\" the rest of the sight's time (building each episode's scene).\n",
        sp.episodes, sp.render_threads, sp.cores, EXTRAPOLATED_EPISODES
    );
    let mut rows = Vec::new();
    for r in &sp.runs {
        let t = &r.timings;
        let pct = |x: f64| format!("{:.0} %", 100.0 * x / t.total.max(1e-12));
        rows.push(vec![
            r.world.clone(),
            if r.rsum_stop { "on" } else { "off" }.into(),
            format!("{} ({} stopped)", r.episodes, r.stopped),
            t.env_steps.to_string(),
            format!("{:.0}", r.steps_per_second()),
            format!("{:.3}", r.per_episode()),
            format!(
                "{:.2}",
                r.per_episode() * EXTRAPOLATED_EPISODES as f64 / 3600.0
            ),
            pct(t.step),
            pct(t.act),
            pct(t.collect),
            pct(t.update),
            pct(r.sight_part("render")),
            pct(r.sight_part("detect")),
            pct((t.sight - r.sight_part("render") - r.sight_part("detect")).max(0.0)),
        ]);
    }
    let _ = writeln!(
        p,
        "{}",
        text_table(
            &[
                "world",
                "r_sum stop",
                "episodes",
                "env-steps",
                "env-steps / s",
                "s / episode",
                "8,000 episodes (h)",
                "step",
                "act",
                "collect",
                "update",
                "render",
                "detect",
                "scene",
            ],
            &rows
        )
    );
    for stop in [true, false] {
        if let (Some(e), Some(r)) = (sp.run("engine-free", stop), sp.run("rendered", stop)) {
            let _ = writeln!(
                p,
                "With the r_sum stop {}: a training episode takes {:.0}× as long in the rendered world as engine-free, and an environment step {:.0}× as long.",
                if stop { "on" } else { "off" },
                r.per_episode() / e.per_episode().max(1e-12),
                e.steps_per_second() / r.steps_per_second().max(1e-12)
            );
        }
    }
    p.push('\n');
}
