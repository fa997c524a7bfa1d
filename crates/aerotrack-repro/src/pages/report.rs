//! The pages and files of a run: `REPRODUCTION.md` with the figures and CSV beside it (all
//! of them bitwise reproducible for a seed), `RUN.md` (run time, machine, measured speed:
//! never compared), and the README's results block.

use std::fmt::Write as _;
use std::path::Path;

use aerotrack_eval::plot::{cle_boxes, ground_track, image_quality_curves, ro_violins};
use aerotrack_eval::table::{
    image_quality_markdown, ranks_markdown, robustness_markdown, stability_markdown,
};
use aerotrack_eval::{CleUnit, EpisodeRecord, IMAGE_QUALITY_TARGET};
use aerotrack_registry::error::{Result, ToolError, io, write_atomic};

use crate::analysis::Outcome;
use crate::analysis::claims::{
    ALPHA, Analysis, Basis, COUNT_TOL_PCT, Claim, FIG4_RATIO, LARGE_DELTA, Level, P_REL_PARTLY,
    P_REL_TOL, P_STEPS, RO_ABS_TOL, RO_PARTLY_FACTOR, RO_REL_TOL, SeedVerdict, ro_text,
};
use crate::names::LEARNING_CURVES;
use crate::names::{PAGE, README_BEGIN, README_END, RUN_PAGE};
use crate::pages::records;
use crate::pages::text::{interval, interval_text, opt, text_table};
use crate::plan::Kind;
use crate::stages::{Provenance, StageTime};

/// The baselines beside the agent in degrees (the degree table and Fig. 4 in degrees): the
/// PIDs, then the floors of a controller that acts as the agent does, and the ground truth.
const DEGREE_BASELINES: [&str; 6] = [
    "pid",
    "pid-discrete",
    "pid-zoom",
    "predictive",
    "quantized-truth",
    "ground-truth",
];

/// The scenario of the ground-track figure (as `evaluate`).
const TRACK_SCENARIO: &str = "s-curve";
/// Frames between footprints in it.
const TRACK_EVERY: u32 = 40;
/// The paper's speed-up of training with the UE-free simulator over the UE one.
pub const PAPER_SPEEDUP: f64 = 9.0;

fn pvalue(p: Option<f64>) -> String {
    match p {
        None => "—".into(),
        Some(0.0) => "< 1e-300".into(),
        Some(p) => format!("{p:.3e}"),
    }
}

fn verdict(l: Level) -> String {
    match l {
        Level::Reproduced => "**reproduced**".into(),
        Level::Partly => "**partly**".into(),
        Level::NotReproduced => "**not reproduced**".into(),
    }
}

/// The dependency versions that decide the numbers, from `Cargo.lock`.
fn versions(root: &Path) -> Vec<(String, String)> {
    const NAMES: [&str; 7] = [
        "candle-core",
        "candle-nn",
        "libm",
        "rand",
        "rand_pcg",
        "glam",
        "plotters",
    ];
    let Ok(lock) = std::fs::read_to_string(root.join("Cargo.lock")) else {
        return Vec::new();
    };
    let mut found = Vec::new();
    let mut name: Option<&str> = None;
    for line in lock.lines() {
        if let Some(n) = line.strip_prefix("name = ") {
            name = Some(n.trim_matches('"'));
        } else if let (Some(v), Some(n)) = (line.strip_prefix("version = "), name.take())
            && NAMES.contains(&n)
        {
            found.push((n.to_string(), v.trim_matches('"').to_string()));
        }
    }
    found.sort();
    found.dedup();
    found
}

/// Where in the claims map (`cargo xtask sweep`, its summary in the results directory) each
/// claim holds and fails, in sentences; a pointer to the command when the map is not there.
fn claims_map(o: &Outcome) -> String {
    use crate::names::{SUMMARY, SWEEP_DIR, SWEEP_PAGE};
    use crate::pages::map::{parse_summary, sentences};
    let path = o.plan.out.join(SWEEP_DIR).join(SUMMARY);
    let intro = format!(
        "The verdicts above are for one world, the calibrated one. `cargo xtask sweep` judges \
         the claims over the paper's unknowns — the field of view (K = 8, 6, 10, 20), the UAV \
         following the vehicle or hovering, and the cut's length (5 to 160 steps at random \
         start frames) — with an agent of the paper's training (`paper`, one seed) retrained in \
         every world; its page, with a heat map per claim, is [{SWEEP_PAGE}]({SWEEP_PAGE}).\n\n"
    );
    match std::fs::read_to_string(&path) {
        Err(_) => {
            intro
                + "The map has not been made for these results yet: run `cargo xtask sweep`, then this command again.\n"
        }
        Ok(text) => match parse_summary(&text) {
            Ok(v) => {
                intro
                    + &crate::pages::quoted::provenance_of(
                        o,
                        SWEEP_PAGE,
                        "map",
                        "cargo xtask sweep",
                    )
                    + &sentences(&v)
            }
            Err(e) => intro + &format!("The map's summary does not read: {e}.\n"),
        },
    }
}

/// Every controller at a glance: the agent per seed and as the IQM over the seeds (with its
/// 95 % interval), and every baseline: mean CLE in degrees over the stability scenarios,
/// p̄ over the last 100 frames, Table 3's outFoV runs and total Ro.
fn controllers_table(o: &Outcome) -> String {
    let runs = o.runs().config.robustness_runs;
    let cle = |a: &Analysis, i: usize| -> Vec<f64> {
        a.cle_deg_means(&a.names[i]).into_iter().flatten().collect()
    };
    let cle_px = |a: &Analysis, i: usize| -> Vec<f64> {
        a.summaries[i]
            .iter()
            .filter_map(|s| s.cle_px.map(|c| c.mean))
            .collect()
    };
    let mean = |v: &[f64]| -> Option<f64> {
        (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
    };
    let row = |name: String, a: &Analysis, i: usize| -> Vec<String> {
        vec![
            name,
            opt(mean(&cle(a, i)), 4),
            opt(mean(&cle_px(a, i)), 2),
            format!("{:.4}", a.iq[i].tail_mean),
            format!("{} of {runs}", a.ro[i].out_fov.runs),
            opt(a.ro[i].total.ro_pct, 2),
        ]
    };
    let mut rows = Vec::new();
    for (name, per_seed, agents) in [
        ("ppo", &o.per_seed, &o.agents),
        ("ppo-paper", &o.paper.per_seed, &o.paper.agents),
    ] {
        let seeds: Vec<&Analysis> = per_seed.iter().collect();
        let one = |f: &dyn Fn(&Analysis) -> Option<f64>| -> Vec<Vec<f64>> {
            vec![seeds.iter().filter_map(|a| f(a)).collect()]
        };
        rows.push(vec![
            format!("**{name}**, IQM of {} seeds [95 % CI]", seeds.len()),
            interval_text(interval(&one(&|a| mean(&cle(a, 0)))), 4),
            interval_text(interval(&one(&|a| mean(&cle_px(a, 0)))), 2),
            interval_text(interval(&one(&|a| Some(a.iq[0].tail_mean))), 4),
            interval_text(interval(&one(&|a| Some(a.ro[0].out_fov.runs as f64))), 1),
            interval_text(interval(&one(&|a| a.ro[0].total.ro_pct)), 2),
        ]);
        for (a, g) in per_seed.iter().zip(agents) {
            rows.push(row(format!("{name}, seed {}", g.seed), a, 0));
        }
    }
    let a = &o.per_seed[0];
    for (i, name) in a.names.iter().enumerate().skip(1) {
        rows.push(row(format!("`{name}`"), a, i));
    }
    text_table(
        &[
            "controller",
            "CLE ° (mean over the 7 scenarios)",
            "CLE px (mean over the 7 scenarios)",
            "p̄ last 100 frames",
            "Table 3: outFoV at frame 120",
            "Ro total %",
        ],
        &rows,
    )
}

/// A claim's verdict over the seeds (each judged on its own), or what fixes it.
fn verdict_cell(c: &Claim, v: &SeedVerdict, n: usize) -> String {
    match c.basis {
        Basis::Calibrated(why) => format!("*fixed by the calibration*: {why}"),
        Basis::Construction(why) => format!("*fixed by construction*: {why}"),
        Basis::Judged if v.split => format!(
            "**partly** (split: {} reproduced, {} partly, {} not, of {n} seeds)",
            v.counts[0], v.counts[1], v.counts[2]
        ),
        Basis::Judged => format!("{} ({} of {n} seeds)", verdict(v.level), v.agreeing()),
    }
}

/// The verdicts: each claim judged on every seed on its own (the verdict a strict majority
/// of the seeds reach; a split is "partly"), the verdict on the interquartile means beside
/// it, for ours and for the paper's training.
fn verdicts_table(o: &Outcome) -> String {
    let ours = SeedVerdict::per_claim(&o.per_seed);
    let p = &o.paper;
    let paper = SeedVerdict::per_claim(&p.per_seed);
    let (n, np) = (o.per_seed.len(), p.per_seed.len());
    let mut rows: Vec<Vec<String>> = o
        .analysis
        .claims
        .iter()
        .zip(&ours)
        .zip(p.analysis.claims.iter().zip(&paper))
        .map(|((c, v), (pc, pv))| {
            vec![
                c.source.to_string(),
                c.claim.clone(),
                c.paper.clone(),
                c.ours.clone(),
                verdict_cell(c, v, n),
                match c.basis {
                    Basis::Judged => verdict(c.level).replace("**", ""),
                    _ => "—".into(),
                },
                verdict_cell(pc, pv, np),
                c.why.clone(),
            ]
        })
        .collect();
    rows.push(speed_row());
    text_table(
        &[
            "source",
            "claim",
            "paper",
            "ours (IQM over seeds)",
            "verdict (each seed judged on its own)",
            "on the IQM",
            "the paper's training: verdict",
            "why",
        ],
        &rows,
    )
}

/// [`crate::pages::targets::section`] for ours and the paper's training, with the cut behaviour of
/// the baselines that see the observation (`predictive`, `pid`) and of the held camera.
fn targets_section(o: &Outcome) -> String {
    let runs = o.runs();
    let cut = aerotrack_sim::SignalCut::PAPER;
    let baselines: Vec<(String, crate::analysis::targets::CutBehaviour)> =
        ["predictive", "pid", "ground-truth-hold"]
            .iter()
            .filter_map(|n| {
                let i = runs.names.iter().position(|x| x == n)?;
                Some((
                    (*n).to_string(),
                    crate::analysis::targets::cut_behaviour(
                        &runs.robustness[i],
                        cut.start_step,
                        cut.end_step,
                    ),
                ))
            })
            .collect();
    let seeds: Vec<u64> = o.agents.iter().map(|g| g.seed).collect();
    crate::pages::targets::section(&o.targets, &o.paper.targets, &seeds, &baselines)
}

/// The mean CLE in degrees of controller `name` in scenario row `k` (the first seed's
/// summary; every baseline is the same in every seed).
fn mean_deg(a: &Analysis, name: &str, k: usize) -> Option<f64> {
    a.cle_deg_means(name).get(k).copied().flatten()
}

/// Fig. 4 in degrees for every controller: the agent (IQM over seeds, with its interval),
/// PID, the two baselines on the agent's own sensor and actions and the ground truth; the
/// PID/PPO ratio in degrees; and the PID CLE that the paper's "2× smaller in pixels" needs.
fn degrees_table(o: &Outcome) -> String {
    let a = &o.analysis;
    let rows: Vec<Vec<String>> = a
        .rows
        .iter()
        .enumerate()
        .map(|(k, r)| {
            let seeds: Vec<f64> = o
                .per_seed
                .iter()
                .filter_map(|x| x.rows[k].mean_deg.0)
                .collect();
            let ppo = interval(&[seeds]);
            let need = ppo.map(|i| 16.0 * i.estimate);
            let mut row = vec![r.scenario.clone(), interval_text(ppo, 4)];
            row.extend(DEGREE_BASELINES.iter().map(|b| opt(mean_deg(a, b, k), 4)));
            row.extend([opt(r.ratio_deg, 2), opt(need, 3)]);
            row
        })
        .collect();
    let mut headers = vec!["scenario", "ppo (IQM [95 % CI])"];
    headers.extend(DEGREE_BASELINES);
    headers.extend(["PID/PPO °", "PID CLE ° the paper's 2× in px needs"]);
    text_table(&headers, &rows)
}

/// Every PPO figure per seed, and its IQM with a 95 % bootstrap interval (the seeds resampled).
fn seeds_section(o: &Outcome) -> String {
    let a = &o.analysis;
    let mut headers: Vec<String> = vec!["figure".into()];
    headers.extend(o.agents.iter().map(|g| format!("seed {}", g.seed)));
    headers.push("IQM [95 % CI]".into());
    let mut rows = Vec::new();
    let mut row = |label: String, f: &dyn Fn(&Analysis) -> Vec<Option<f64>>, digits: usize| {
        let per: Vec<Vec<Option<f64>>> = o.per_seed.iter().map(f).collect();
        let tasks = per.first().map_or(0, Vec::len);
        let scores: Vec<Vec<f64>> = (0..tasks)
            .map(|t| per.iter().filter_map(|s| s[t]).collect())
            .collect();
        let mut r = vec![label];
        for s in &per {
            // The seed's own figure: over several scenarios, the same statistic (the IQM
            // over its scenarios) as the aggregate takes over all of them.
            let v: Vec<f64> = s.iter().flatten().copied().collect();
            r.push(opt(aerotrack_stats::iqm(&v).ok(), digits));
        }
        r.push(interval_text(interval(&scores), digits));
        rows.push(r);
    };
    for (k, r) in a.rows.iter().enumerate() {
        row(
            format!("CLE ° mean, {}", r.scenario),
            &|x| vec![x.rows[k].mean_deg.0],
            4,
        );
    }
    row(
        "CLE ° mean, all scenarios (seeds resampled jointly)".into(),
        &|x| x.rows.iter().map(|r| r.mean_deg.0).collect(),
        4,
    );
    row(
        "PID/PPO CLE ratio °, all scenarios (seeds resampled jointly)".into(),
        &|x| x.rows.iter().map(|r| r.ratio_deg).collect(),
        3,
    );
    row(
        "PID/PPO CLE ratio px, all scenarios (seeds resampled jointly)".into(),
        &|x| x.rows.iter().map(|r| r.ratio_px).collect(),
        3,
    );
    row(
        "p̄ over the last 100 frames".into(),
        &|x| vec![Some(x.iq[0].tail_mean)],
        4,
    );
    row(
        "outFoV runs at frame 120".into(),
        &|x| vec![Some(x.ro[0].out_fov.runs as f64)],
        1,
    );
    row("Ro total %".into(), &|x| vec![x.ro[0].total.ro_pct], 2);
    row("Ro outFoV %".into(), &|x| vec![x.ro[0].out_fov.ro_pct], 2);
    let refs: Vec<&str> = headers.iter().map(String::as_str).collect();
    let mut s = format!(
        "{} agents, trained with the seeds {}; each is evaluated on the same episodes as the \
         baselines. A figure per seed (for \"all scenarios\" the IQM over its scenarios), and \
         the interquartile mean (IQM) over the seeds with a 95 % percentile interval from a \
         bootstrap of the seeds ({} replicates; for \"all scenarios\" the IQM over every \
         (seed, scenario) cell, the seeds resampled jointly so that each seed's scenarios \
         stay together; Agarwal et al., NeurIPS 2021, with joint resampling because the same \
         agents play every scenario). The verdicts above judge each seed on its own figures and take the verdict a \
         strict majority of the seeds reach (no majority: partly, a split); \"on the IQM\" \
         is the verdict of these interquartile means.\n\n",
        o.agents.len(),
        o.agents
            .iter()
            .map(|g| g.seed.to_string())
            .collect::<Vec<_>>()
            .join(", "),
        aerotrack_stats::agents::BOOTSTRAP_REPLICATES
    );
    s += &text_table(&refs, &rows);
    s += "\nEach seed's verdicts:\n\n";
    let mut headers: Vec<String> = vec!["source".into(), "claim".into()];
    headers.extend(o.agents.iter().map(|g| format!("seed {}", g.seed)));
    let rows: Vec<Vec<String>> = a
        .claims
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let mut r = vec![c.source.to_string(), c.claim.clone()];
            r.extend(
                o.per_seed
                    .iter()
                    .map(|x| x.claims.get(i).map_or("—".into(), |c| c.level.to_string())),
            );
            r
        })
        .collect();
    let refs: Vec<&str> = headers.iter().map(String::as_str).collect();
    s += &text_table(&refs, &rows);
    s
}

fn speed_row() -> Vec<String> {
    vec![
        "§3.3, simulator".into(),
        "the UE-free simulator makes training over 9× faster than the UE one".into(),
        "> 9× (no absolute figure)".into(),
        format!("our simulator's own speed: [{RUN_PAGE}]({RUN_PAGE})"),
        "*not testable here*: the paper's UE simulator is not part of this reproduction, so \
         there is nothing to divide by"
            .into(),
        "—".into(),
        "*not testable here*".into(),
        "A speed-up needs both simulators on one machine; our renderer's analogue is measured \
         separately (docs/PERFORMANCE.md). Timings stay out of the compared files."
            .into(),
    ]
}

fn rules() -> String {
    format!(
        "How the verdicts are computed (from the numbers on this page):\n\n\
         - Fig. 4, per scenario: PID's mean pixel CLE over PPO's ≥ {FIG4_RATIO} → reproduced, \
         > 1 → partly, else not. Wilcoxon, per scenario: Holm's adjusted p (the seven \
         scenarios' tests of one seed one family) < {ALPHA} with the median paired \
         difference PPO − PID below 0 → reproduced, else not. Cliff's δ of PPO against PID, \
         per scenario: δ ≤ −{LARGE_DELTA} (large) → reproduced, δ < 0 → partly, else not. \
         Over the scenarios: all reproduced → reproduced, none reproduced or partly → not, \
         else partly.\n\
         - Tables 1 and 2 (pixels, PPO): the paper's groups exactly → reproduced. Table 1: \
         rectilinear with the smallest mean CLE → partly. Table 2: vibration alone in group 1, \
         or normal alone in the last group → partly.\n\
         - Image quality: a mean p̄ within {:.0} % of the paper's → reproduced, within {:.0} % → \
         partly. PPO: the mean p̄ reaching {IMAGE_QUALITY_TARGET} by frame {P_STEPS} (the \
         paper's ≈ 40 steps with half again as slack) and staying ≥ {IMAGE_QUALITY_TARGET} \
         over the last 100 frames → reproduced, one of the two → partly.\n\
         - Table 3: an Ro within max({RO_ABS_TOL} points, {:.0} % of the paper's) → \
         reproduced; a row (inFoV, outFoV, total) with every cell so → reproduced, with some \
         cell so and the total within {RO_PARTLY_FACTOR}× that band → partly, else not. An \
         outFoV share within {COUNT_TOL_PCT} points of the paper's → reproduced, outFoV the \
         majority → partly. PPO more robust: a lower total Ro (and a lower outFoV Ro when \
         both have outFoV runs) → reproduced, equal totals → partly.\n\
         - Over the seeds: each claim is judged on every seed's own numbers; the verdict is \
         the one a strict majority of the seeds reach, a split (no majority) is partly, and no \
         seed breaks a tie. \"On the IQM\" is the verdict of the interquartile means, for \
         context.\n\
         - A claim that the world's calibration or a baseline's construction fixes is marked \
         so instead of judged: the image quality at the 50× start (calibration target C1) and \
         PID's end value (the paper's PID never zooms). The simulator's > 9× is not testable \
         here.\n",
        100.0 * P_REL_TOL,
        100.0 * P_REL_PARTLY,
        100.0 * RO_REL_TOL
    )
}

fn scenario_table(o: &Outcome) -> String {
    let rows: Vec<Vec<String>> = o
        .analysis
        .rows
        .iter()
        .map(|r| {
            vec![
                r.scenario.clone(),
                format!("{} / {}", opt(r.mean_px.0, 2), opt(r.mean_px.1, 2)),
                format!("{} / {}", opt(r.mean_deg.0, 4), opt(r.mean_deg.1, 4)),
                opt(r.ratio_px, 2),
                opt(r.ratio_deg, 2),
                verdict(r.fig4),
                r.pairs.to_string(),
                match r.p_seeds {
                    Some((k, n)) => format!("{k} of {n} seeds"),
                    None => format!("{} (Holm {})", pvalue(r.p), pvalue(r.p_holm)),
                },
                opt(r.median_diff, 3),
                verdict(r.wilcoxon),
                r.delta.map_or("—".into(), |d| format!("{d:+.3}")),
                verdict(r.cliff),
            ]
        })
        .collect();
    text_table(
        &[
            "scenario",
            "CLE px PPO / PID",
            "CLE ° PPO / PID",
            "PID/PPO px",
            "PID/PPO °",
            "Fig. 4",
            "pairs",
            "Wilcoxon p (px; Holm-adjusted over the 7 scenarios); over seeds: seeds with adjusted p < 0.05, PPO lower",
            "median PPO − PID (px)",
            "Wilcoxon",
            "Cliff's δ (px)",
            "δ",
        ],
        &rows,
    )
}

fn ranks_section(o: &Outcome) -> String {
    let mut s = String::new();
    for r in &o.analysis.ranks {
        for (title, result) in [
            ("Table 1 (motions)", &r.motions),
            ("Table 2 (disturbance modes)", &r.modes),
        ] {
            let _ = write!(s, "\n#### {title}: {}\n\n", r.controller);
            match result {
                Ok((px, deg)) => s += &ranks_markdown(px, deg),
                Err(e) => {
                    let _ = writeln!(s, "Not ranked: {e}");
                }
            }
        }
    }
    s
}

fn table3_cells(o: &Outcome) -> String {
    let rows: Vec<Vec<String>> = o
        .analysis
        .table3
        .iter()
        .map(|c| {
            vec![
                if c.method == "Ours" { "PPO" } else { "PID" }.to_string(),
                c.class.to_string(),
                match c.paper.1 {
                    Some(n) => format!("{:.2} % ({n})", c.paper.0),
                    None => format!("{:.2} %", c.paper.0),
                },
                if c.class == "Total" {
                    opt(c.ours.0, 2) + " %"
                } else {
                    ro_text(c.ours.0, c.ours.1)
                },
                verdict(c.level),
            ]
        })
        .collect();
    text_table(&["method", "class", "paper", "ours", "verdict"], &rows)
}

fn metrics_table(o: &Outcome) -> String {
    let a = &o.analysis;
    let n = a.summaries.len().min(3);
    let rows: Vec<Vec<String>> = a.summaries[0]
        .iter()
        .enumerate()
        .map(|(k, s)| {
            let of = |f: &dyn Fn(&aerotrack_eval::ScenarioSummary) -> String| {
                (0..n)
                    .map(|i| a.summaries[i].get(k).map_or("—".into(), f))
                    .collect::<Vec<_>>()
                    .join(" / ")
            };
            vec![
                s.scenario.clone(),
                of(&|x| format!("{:.2}", x.accumulated_reward)),
                of(&|x| format!("{:.1}", x.episode_length)),
                of(&|x| format!("{:.2}", 100.0 * x.success_rate)),
                of(&|x| opt(x.cle_deg.map(|c| c.mean), 4)),
                of(&|x| format!("{:.1}", x.mean_zoom)),
            ]
        })
        .collect();
    let names = a.names[..n].join(" / ");
    text_table(
        &[
            "scenario",
            &format!("AR ({names})"),
            "EL",
            "success %",
            "CLE ° mean",
            "zoom",
        ],
        &rows,
    )
}

fn final_checkpoint(o: &Outcome) -> String {
    // Both checkpoints are the first seed's.
    let a = &o.per_seed[0];
    let Some(k) = a.names.iter().position(|n| n == "ppo-final") else {
        return match o.ppo().best {
            Some(b) => format!(
                "The selected checkpoint is the final one (episode {}).\n",
                b.episode
            ),
            None => "Checkpoint selection is off: `ppo` is the final checkpoint.\n".into(),
        };
    };
    let row = |i: usize| {
        let s = &a.summaries[i];
        let m = |f: &dyn Fn(&aerotrack_eval::ScenarioSummary) -> f64| {
            s.iter().map(f).sum::<f64>() / s.len().max(1) as f64
        };
        vec![
            a.names[i].clone(),
            format!("{:.2}", m(&|x| x.accumulated_reward)),
            format!("{:.4}", m(&|x| x.cle_deg.map_or(f64::NAN, |c| c.mean))),
            format!("{:.4}", a.iq[i].tail_mean),
            ro_text(a.ro[i].total.ro_pct, a.ro[i].total.runs),
            format!("{} / {}", a.ro[i].in_fov.runs, a.ro[i].out_fov.runs),
        ]
    };
    let mut s = format!(
        "`ppo` is the checkpoint at episode {} of {}, the segment end that scored best on \
         held-out validation episodes (`aerotrack_ppo::run`, as `train_ppo` writes to \
         `OUT/best`); `ppo-final` is the last one. Means over the seven stability scenarios:\n\n",
        o.ppo().best.map_or(0, |b| b.episode),
        o.ppo().episodes
    );
    s += &text_table(
        &[
            "agent",
            "AR",
            "CLE °",
            "p̄ last 100",
            "Ro total",
            "inFoV / outFoV",
        ],
        &[row(0), row(k)],
    );
    s
}

fn seeds(o: &Outcome) -> String {
    let p = o.plan;
    let t = &o.ppo().config;
    format!(
        "| what | seed |\n|---|---|\n\
         | root (`--seed`) | {} |\n\
         | SRM data, initialisation and shuffles (`PipelineConfig::paper(seed, ..)`) | {} |\n\
         | PPO weights, scenarios, episodes, actions, minibatches (`TrainConfig::seed`) | {} |\n\
         | checkpoint selection: validation episodes (`quick_eval::VALIDATION_ROOT`) | {:#x} |\n\
         | evaluation episodes (`EvalConfig::root_seed`, `Scenario::episode_seed`) | {} |\n",
        p.seed,
        p.seed,
        t.seed,
        aerotrack_ppo::quick_eval::VALIDATION_ROOT,
        o.runs().config.root_seed
    )
}

fn training(o: &Outcome) -> String {
    let (s, t) = (&o.srm, &o.ppo());
    let c = &t.config;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "SRM (§3.2): {} samples, {} epochs; validation MAE {}, training MAE {}; weights {}.\n",
        s.samples,
        s.epochs,
        opt(s.val_mae, 4),
        opt(s.train_mae, 4),
        s.weights_hash
    );
    let _ = writeln!(out, "![SRM learning curve](srm_learning_curve.svg)\n");
    let _ = writeln!(
        out,
        "PPO (§3.3, Algorithm 1 in its lock-step form, `docs/MODEL.md` §6): {} episodes of at \
         most {} steps, {} environments, h = {}, lr {} / {} (annealed: {}), {} updates a \
         point, minibatch {} in chunks of {}, entropy bonus {}; the SRM as the reward's p_t. \
         {} minibatch updates. Last 100 training episodes: mean return {:.2}, mean p̄ {:.3}. \
         Run {} (`aerotrack_ppo::run::RunSpec::hash`).",
        t.episodes,
        c.max_steps,
        c.envs,
        c.hidden,
        c.lr_actor,
        c.lr_critic,
        c.anneal_lr,
        c.updates_per_point,
        c.minibatch,
        c.seq_len,
        c.entropy_coef,
        t.updates,
        t.last_return,
        t.last_p,
        t.hash
    );
    if let Some(b) = t.best {
        let _ = writeln!(
            out,
            "Checkpoint selection: every {} episodes, {} validation episodes each of the \
             robustness and random scenarios; best mean return {:.3} at episode {}.",
            c.checkpoint_every, o.plan.sizes.validation_episodes, b.score, b.episode
        );
    }
    let _ = writeln!(out, "\n![PPO learning curve](ppo_learning_curve.svg)");
    out
}

/// The results page.
fn reproduction_page(o: &Outcome) -> String {
    let mut s = page_intro(o);
    s += "## Every controller\n\n";
    s += &controllers_table(o);
    s += "\n## Verdicts\n\n";
    s += &verdicts_table(o);
    s += "\n";
    s += &rules();
    s += "\n## The agent's targets\n\n";
    s += &targets_section(o);
    s += &stability_text(o);
    s += "\n## Tables 1 and 2: Scott-Knott ESD ranks\n\nRank 1 is the group with the largest \
          CLE. The paper ranks its own method only. PPO's ranks are those of the first seed \
          whose grouping most seeds share.\n";
    s += &ranks_section(o);
    s += &image_quality_text(o);
    s += &robustness_text(o);
    s += &speed_text();
    s += &additions_text(o);
    s += "\n## Agent-level comparisons\n\n";
    s += &crate::pages::agents::section(o, &crate::plan::BASELINES);
    s += "\n## Seeds\n\n";
    s += &seeds_section(o);
    s += "\n## The many-seed study\n\n";
    s += &crate::pages::quoted::study_section(o);
    s += "\n## The claims map\n\n";
    s += &claims_map(o);
    s += "\n### The selected and the final checkpoint (the first seed)\n\n";
    s += &final_checkpoint(o);
    s += "\n### Training\n\n";
    s += &training(o);
    s += "\n### Seeds of the streams\n\n";
    s += &seeds(o);
    s += "\n### Versions\n\n";
    s += &versions_text(&o.plan.root);
    s += &files_text();
    s
}

/// The page's title, what wrote it, the controllers and protocols, and the kind of run.
fn page_intro(o: &Outcome) -> String {
    let p = o.plan;
    let cfg = &o.runs().config;
    let mut s = String::new();
    let _ = write!(
        s,
        "# Reproduction: *Air-to-Ground Active Object Tracking via Reinforcement Learning*\n\n\
         {}\n\
         Written by `cargo xtask reproduce` with {}, root seed {}. Do not edit: rerun it. \
         `cargo xtask reproduce --check` regenerates every file in this directory and fails \
         if one would change; [{RUN_PAGE}]({RUN_PAGE}) (run time, machine, the simulator's \
         measured speed) is not compared.\n\n\
         Controllers: `ppo` is the paper's agent trained here our way (recipe `ours`: the \
         paper's networks and Algorithm 1 with the previous action among the inputs, the \
         reward's centring term in degrees, a smaller entropy bonus and random signal cuts \
         in training, `docs/MODEL.md` §6, \"Ours\"), {} agents with \
         different training seeds ({} episodes each; the checkpoint chosen on held-out \
         validation episodes, see Additions), every PPO figure the interquartile mean over \
         the seeds (per seed: Seeds); `ppo-paper` the same networks trained by the paper's \
         Algorithm 1 as printed (recipe `paper`: one environment, learning rates 1e-4 and \
         2e-4, two minibatch updates every 50 steps, its inputs and reward; every choice \
         where the paper is silent in `docs/MODEL.md` §6), on the same seeds, reported beside; `pid` the paper's PID baseline (`PidGains::paper()`: the printed \
         magnitudes, zoom held at 50×; the error reads 0 while the signal is lost), with two \
         other readings of the lost state, `pid-reset` (the loop restarts and the camera \
         holds) and `pid-corner` (the lost state read as the image's top-left corner), since \
         the paper does not say which its PID used; two PIDs with the agent's actuator, \
         `pid-discrete` (`pid` with every command rounded to the agent's five levels) and \
         `pid-zoom` (the PID with its gains scheduled by the zoom and a zoom law to 400×, set \
         on episodes of another root seed, `docs/MODEL.md` §4b); two baselines with the agent's own sensor \
         and actions, `predictive` (a Kalman filter on the observation alone, commands \
         rounded to the five action levels, zoom to 400× and a search after a loss) and \
         `quantized-truth` (the true aim rounded to the action levels: the best a discrete \
         agent could do knowing the truth); `ground-truth`, an upper bound that aims at \
         the true centroid with continuous commands and zooms to 400×; and \
         `ground-truth-hold`, the same holding its pose while the observation is lost, the \
         camera of calibration target C5 (`docs/MODEL.md` §1, §4, §4a). Protocols (`aerotrack-eval`, `docs/EVAL.md`): {} episodes per stability scenario, \
         {} robustness runs, {} steps each; every controller sees the same episodes. \
         World: {} (hash {}).\n\n",
        records::record(o, &records::every_agent(o)).header(),
        p.kind.describe(),
        p.seed,
        o.agents.len(),
        o.ppo().episodes,
        cfg.stability_episodes,
        cfg.robustness_runs,
        cfg.steps,
        if p.world.is_paper() {
            "the paper's, `configs/world.toml`"
        } else {
            "another than the paper's (`--world`)"
        },
        p.world.hash()
    );
    match p.kind {
        Kind::Quick => {
            s += "**These are `--quick` results: small sizes for CI, not a reproduction.**\n\n"
        }
        Kind::Trial => {
            s += "**A trial: the agent's training length or the world is not the default, so these are not the reproduction's results.**\n\n"
        }
        Kind::Full => {}
    }
    s
}

/// The stability section: Fig. 4, Wilcoxon, Cliff's δ, Fig. 4 in degrees, every comparison.
fn stability_text(o: &Outcome) -> String {
    let a = &o.analysis;
    let mut s = String::new();
    let _ = write!(
        s,
        "\n## Stability: Fig. 4, Wilcoxon and Cliff's δ\n\n\
         CLE on the frames where the controller sees the vehicle, in pixels (the paper's) and \
         in degrees off the optical axis (comparable across zoom: at 400× a pixel is 8× smaller \
         an angle than at 50×).\n\n\
         ![Fig. 4: CLE in pixels per scenario and controller](fig4_cle_px.svg)\n\n\
         ![CLE in degrees](fig4_cle_deg.svg)\n\n\
         PPO against PID, paired by (episode, frame) where both see the vehicle (each \
         figure the IQM of the seeds' figures):\n\n{}\n\
         ### Fig. 4 in degrees: every controller, and what the paper's claim needs\n\n\
         Mean CLE in degrees off the optical axis (frames where the controller sees the \
         vehicle). `predictive` and `quantized-truth` are what the agent's own sensor and \
         five action levels allow without and with the truth: the floors an agent could \
         reach. The last column is the PID CLE at which the paper's \"PPO's CLE is 2× smaller \
         in pixels\" would hold: at 400× a pixel is 8× smaller an angle than at 50×, so PID \
         would need 16× the agent's angle.\n\n{}\n\
         ### All comparisons (the first seed)\n\n",
        scenario_table(o),
        degrees_table(o)
    );
    for c in &a.comparisons {
        s += &c.to_markdown();
        s += "\n";
    }
    s
}

/// The image quality section: the mean p̄ per frame.
fn image_quality_text(o: &Outcome) -> String {
    let a = &o.analysis;
    let cfg = &o.runs().config;
    let mut s = String::new();
    let _ = write!(
        s,
        "\n## Image quality\n\nMean teacher p̄ (the stand-in for YOLOv4's recognition \
         probability) per frame over the {} stability episodes.\n\n\
         ![Mean p̄ per frame](image_quality.svg)\n\n{}",
        cfg.stability_episodes as usize * aerotrack_sim::STABILITY_SCENARIOS.len(),
        image_quality_markdown(&a.iq)
    );
    s
}

/// The robustness section: Table 3 and Fig. 5.
fn robustness_text(o: &Outcome) -> String {
    let a = &o.analysis;
    let mut s = String::new();
    let _ = write!(
        s,
        "\n## Robustness: Table 3 and Fig. 5\n\n\
         The signal is cut for frames 100..=119; at frame 120 a run is inFoV when the vehicle \
         is still in the image. Ro: % of frames 121..=400 with the vehicle out of view.\n\n\
         ![Fig. 5: Ro per class](fig5_ro.svg)\n\n{}\n{}",
        table3_cells(o),
        robustness_markdown(&a.ro)
    );
    s
}

/// The simulator speed section: where the timing is recorded.
fn speed_text() -> String {
    let mut s = String::new();
    let _ = write!(
        s,
        "\n## Simulator speed\n\n\
         The paper's UE-free simulator made training over nine times faster than its UE \
         simulator; it gives no absolute figure. Ours is timed in-process on every run and \
         recorded with its verdict in [{RUN_PAGE}]({RUN_PAGE}), because timings are not \
         reproducible bit for bit. The criterion benchmark: `cargo bench -p aerotrack-sim \
         --bench sim` (`docs/MODEL.md` §1, Speed).\n"
    );
    s
}

/// The additions: AR, EL and success rate per controller, and each one's stability tables.
fn additions_text(o: &Outcome) -> String {
    let a = &o.analysis;
    let mut s = String::new();
    s += "\n## Additions\n\n### The ground-truth upper bound, AR, EL and success rate\n\n\
          AR: accumulated reward of an episode; EL: the step at which Algorithm 1's r_sum \
          rule would stop it (400 if never); success: share of frames in view. Means per \
          episode.\n\n";
    s += &metrics_table(o);
    for (i, sum) in a.summaries.iter().enumerate() {
        let _ = write!(
            s,
            "\n#### Stability: {}\n\n{}",
            a.names[i],
            stability_markdown(sum)
        );
    }
    s
}

/// The versions of aerotrack and of the dependencies that decide the numbers.
fn versions_text(root: &Path) -> String {
    let mut s = String::new();
    let v = versions(root);
    let _ = writeln!(
        s,
        "aerotrack {}; from `Cargo.lock`: {}. The compiler and the machine are in [{RUN_PAGE}]({RUN_PAGE}).",
        env!("CARGO_PKG_VERSION"),
        if v.is_empty() {
            "not found".to_string()
        } else {
            v.iter()
                .map(|(n, v)| format!("{n} {v}"))
                .collect::<Vec<_>>()
                .join(", ")
        }
    );
    s
}

/// The files of the results folder, and the ground-track figure.
fn files_text() -> String {
    let mut s = String::new();
    s += "\n### Files\n\n\
          | file | content |\n|---|---|\n\
          | `cle_samples.csv` | every CLE sample of the stability protocol: one row per (scenario, episode, frame ≥ 1), px and ° per controller, empty where it does not see the vehicle |\n\
          | `stability_episodes.csv` | one row per stability episode and controller: lost share, success, AR, EL, CLE mean and median |\n\
          | `image_quality.csv` | the mean p̄ curve per controller |\n\
          | `robustness_runs.csv` | one row per robustness run and controller: class, Ro, misses, f = 0 share |\n\
          | `ppo_episodes.csv`, `srm_epochs.csv` | the training logs |\n\
          | `fig4_cle_px.svg`, `fig4_cle_deg.svg`, `image_quality.svg`, `fig5_ro.svg`, `ground_track.svg`, `ppo_learning_curve.svg`, `srm_learning_curve.svg` | the figures |\n\n\
          Every frame of every episode (27 columns) is one command away: `cargo run --release \
          --example evaluate -- --controller ppo:DIR --compare pid`.\n";
    let _ = writeln!(
        s,
        "\n![Ground track of the first {TRACK_SCENARIO} episode](ground_track.svg)"
    );
    s
}

/// Copies the file `from`, read through its folder's pointer when the folder is committed
/// (a checkpoint's files live in its live generation, checked against the manifest).
fn copy(from: &Path, to: &Path) -> Result<()> {
    write_atomic(to, &records::read_checkpoint_file(from)?)
}

/// `records` with their controller named `name` (the figures' legend).
fn relabelled(records: &[EpisodeRecord], name: &str) -> Vec<EpisodeRecord> {
    records
        .iter()
        .map(|r| EpisodeRecord {
            controller: name.to_string(),
            ..r.clone()
        })
        .collect()
}

/// The files a run writes, by name, into one directory.
struct Files<'a> {
    dir: &'a Path,
    names: Vec<String>,
}

impl Files<'_> {
    /// The path of `name`, recorded as written.
    fn file(&mut self, name: &str) -> std::path::PathBuf {
        self.names.push(name.to_string());
        self.dir.join(name)
    }
}

/// Writes every compared file into `dir` (the new content of the plan's write directory,
/// [`crate::output::folder::begin`]); returns their names.
pub fn write_results(o: &Outcome, dir: &Path) -> Result<Vec<String>> {
    let mut files = Files {
        dir,
        names: Vec::new(),
    };
    // the figures show the first agent: its legend says which
    let label = format!(
        "ppo ({}, seed {} of {} seeds)",
        o.ppo().recipe,
        o.ppo().seed,
        o.agents.len()
    );
    let first_st = relabelled(&o.runs().stability[0], &label);
    // ppo, pid and the ground truth: Fig. 4 in pixels, the samples, the ground track
    let st: Vec<&[EpisodeRecord]> = std::iter::once(first_st.as_slice())
        .chain(o.runs().stability[1..3].iter().map(|v| v.as_slice()))
        .collect();
    figures(o, &mut files, &label, &st)?;
    data_files(o, &mut files, &st)?;
    write_atomic(&files.file(PAGE), reproduction_page(o).as_bytes())?;
    Ok(files.names)
}

/// Fig. 4 (pixels and degrees), the ground track, the image-quality curves, Fig. 5 and the
/// learning curves; `label` names the first agent, `st` the records of Fig. 4 in pixels.
fn figures(o: &Outcome, files: &mut Files, label: &str, st: &[&[EpisodeRecord]]) -> Result<()> {
    let a = &o.analysis;
    let pick = |names: &[&str]| -> Vec<usize> {
        names
            .iter()
            .filter_map(|n| a.names.iter().position(|x| x == n))
            .collect()
    };
    // Fig. 4 in degrees: ppo beside the PIDs and the floors
    let deg: Vec<&[EpisodeRecord]> = std::iter::once(st[0])
        .chain(
            pick(&DEGREE_BASELINES)
                .into_iter()
                .map(|i| o.runs().stability[i].as_slice()),
        )
        .collect();
    let mut robust: Vec<aerotrack_eval::Robustness> = pick(&[
        "ppo",
        "pid",
        "pid-discrete",
        "pid-zoom",
        "pid-reset",
        "pid-corner",
        "predictive",
        "ground-truth-hold",
    ])
    .into_iter()
    .map(|i| a.ro[i].clone())
    .collect();
    robust[0].controller = label.to_string();
    // Fig. 4 in pixels: ppo, pid and the ground truth (the paper's), with the fair PIDs
    let px: Vec<&[EpisodeRecord]> = st
        .iter()
        .copied()
        .chain(
            pick(&["pid-discrete", "pid-zoom"])
                .into_iter()
                .map(|i| o.runs().stability[i].as_slice()),
        )
        .collect();
    cle_boxes(&files.file("fig4_cle_px.svg"), &px, CleUnit::Px)?;
    cle_boxes(&files.file("fig4_cle_deg.svg"), &deg, CleUnit::Deg)?;
    let track: Vec<&EpisodeRecord> = st
        .iter()
        .filter_map(|r| {
            r.iter()
                .find(|e| e.scenario == TRACK_SCENARIO)
                .or(r.first())
        })
        .collect();
    ground_track(
        &files.file("ground_track.svg"),
        &track,
        &o.runs().config.world.base().camera,
        TRACK_EVERY,
    )?;
    let mut iq = a.iq[..3].to_vec();
    iq[0].controller = label.to_string();
    image_quality_curves(&files.file("image_quality.svg"), &iq)?;
    ro_violins(&files.file("fig5_ro.svg"), &robust)?;
    copy(
        &o.ppo().dir.join(aerotrack_ppo::checkpoint::CURVE),
        &files.file("ppo_learning_curve.svg"),
    )?;
    copy(
        &o.srm.dir.join("learning_curve.svg"),
        &files.file("srm_learning_curve.svg"),
    )
}

/// The CSV files, each led by its provenance record: every agent's episodes, runs, p̄
/// curves and learning curves; the first agent's training log and per-frame samples; the
/// SRM's epochs.
fn data_files(o: &Outcome, files: &mut Files, st: &[&[EpisodeRecord]]) -> Result<()> {
    let read = |p: std::path::PathBuf| {
        records::read_checkpoint_file(&p).map(|b| String::from_utf8_lossy(&b).into_owned())
    };
    let first = records::first_agent(o);
    let log = read(o.ppo().dir.join(aerotrack_ppo::checkpoint::CSV))?;
    let names3: Vec<&str> = o
        .analysis
        .names
        .iter()
        .take(3)
        .map(String::as_str)
        .collect();
    let samples = crate::pages::samples::cle_samples_csv(&names3, st)?;
    let epochs = read(o.srm.dir.join("epochs.csv"))?;
    let texts = [
        ("ppo_episodes.csv", records::labelled_copy(o, &first, &log)),
        (LEARNING_CURVES, records::learning_curves_csv(o)?),
        ("srm_epochs.csv", records::labelled_copy(o, &[], &epochs)),
        (
            "cle_samples.csv",
            records::labelled_copy(o, &first, &samples),
        ),
        ("stability_episodes.csv", records::stability_csv(o)),
        ("image_quality.csv", records::image_quality_file(o)),
        ("robustness_runs.csv", records::robustness_csv(o)),
    ];
    for (name, text) in texts {
        write_atomic(&files.file(name), text.as_bytes())?;
    }
    Ok(())
}

fn first_line(path: &str, key: &str) -> Option<String> {
    let text = std::fs::read_to_string(path).ok()?;
    text.lines()
        .find(|l| l.starts_with(key))
        .and_then(|l| l.split(':').nth(1))
        .map(|v| v.trim().to_string())
}

fn command_line(cmd: &str, args: &[&str], dir: &Path) -> Option<String> {
    let out = std::process::Command::new(cmd)
        .args(args)
        .current_dir(dir)
        .output()
        .ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

/// `RUN.md` into `dir` (as [`write_results`]): what the run cost and where it ran (never
/// compared by `--check`).
pub fn write_run_page(o: &Outcome, stages: &[StageTime], total: f64, dir: &Path) -> Result<()> {
    let mut s = stages_text(o, stages, total);
    s += &machine_text(o);
    s += &checkpoints_text(o);
    s += &speed_record(o);
    s += &training_time(o, stages);
    write_atomic(&dir.join(RUN_PAGE), s.as_bytes())?;
    Ok(())
}

/// The record's title and each stage's wall time, with the total.
fn stages_text(o: &Outcome, stages: &[StageTime], total: f64) -> String {
    let p = o.plan;
    let mut s = format!(
        "# Run record\n\n{}\nThe machine-dependent facts of the `cargo xtask reproduce` run \
         that wrote this directory (with {}, seed {}). `--check` does not compare this file.\n\n",
        records::record(o, &records::every_agent(o)).header(),
        p.kind.describe(),
        p.seed
    );
    let mut rows: Vec<Vec<String>> = stages
        .iter()
        .enumerate()
        .map(|(i, t)| {
            vec![
                format!("{}. {}", i + 1, t.name),
                t.detail.clone(),
                format!("{:.1} s", t.seconds),
            ]
        })
        .collect();
    rows.push(vec!["total".into(), String::new(), format!("{total:.1} s")]);
    s += &text_table(&["stage", "what", "wall time"], &rows);
    s
}

/// The machine section: CPU, cores, memory, OS, compiler, threads, commit, fingerprint.
fn machine_text(o: &Outcome) -> String {
    let p = o.plan;
    let mut s = String::new();
    let cores = std::thread::available_parallelism().map_or(0, |n| n.get());
    let commit = command_line("git", &["rev-parse", "--short", "HEAD"], &p.root);
    let dirty = command_line("git", &["status", "--porcelain"], &p.root).map(|s| !s.is_empty());
    let _ = write!(
        s,
        "\n## Machine\n\n| what | value |\n|---|---|\n\
         | CPU | {} |\n| logical cores | {cores} |\n| memory | {} |\n| OS | {} {} |\n\
         | compiler | {} |\n| evaluation threads | {} |\n| network threads | {} |\n\
         | commit | {}{} |\n| code fingerprint (checkpoint reuse) | {} |\n",
        first_line("/proc/cpuinfo", "model name").unwrap_or_else(|| "unknown".into()),
        first_line("/proc/meminfo", "MemTotal").unwrap_or_else(|| "unknown".into()),
        std::env::consts::OS,
        std::fs::read_to_string("/proc/sys/kernel/osrelease")
            .map(|v| v.trim().to_string())
            .unwrap_or_default(),
        aerotrack_registry::RUSTC_VERSION,
        p.threads,
        o.ppo().config.threads,
        commit.unwrap_or_else(|| "unknown".into()),
        if dirty == Some(true) {
            " (with uncommitted changes)"
        } else {
            ""
        },
        aerotrack_registry::CODE_HASH
    );
    s
}

/// Where the SRM and the PPO agent came from: trained, resumed or reused.
fn checkpoints_text(o: &Outcome) -> String {
    let p = o.plan;
    let mut s = String::new();
    let how = |pr: &Provenance| match pr {
        Provenance::Trained => "trained in this run".to_string(),
        Provenance::Resumed(k) => format!("resumed after {k} episodes"),
        Provenance::Reused => "reused from an earlier run".to_string(),
    };
    let _ = write!(
        s,
        "\nSRM: {} ({}). PPO: {} ({}).\n",
        how(&o.srm.provenance),
        p.show(&o.srm.dir),
        how(&o.ppo().provenance),
        p.show(&o.ppo().dir)
    );
    s
}

/// The simulator speed section: the in-process timing, and why the paper's speed-up is not
/// judged from it.
fn speed_record(o: &Outcome) -> String {
    let mut s = String::new();
    let sp = &o.speed;
    let median = sp.median();
    let _ = write!(
        s,
        "\n## Simulator speed\n\n\
         An in-process timing of `Env::step` (random scenario, teacher p̄ included, one \
         thread, a fixed cycle of actions): {} repetitions of {} steps, median {median:.0} ns \
         a step (range {:.0}–{:.0} ns), {:.2} M steps/s. This is a short timing, not a \
         benchmark: `cargo bench -p aerotrack-sim --bench sim` gives the criterion figure.\n\n\
         | claim | paper | ours | verdict |\n|---|---|---|---|\n\
         | the UE-free simulator makes training over 9× faster than the UE one | > {PAPER_SPEEDUP}× | \
         {:.2} M steps/s, engine-free | *not testable here* |\n\n\
         Why: a speed-up needs both simulators timed on one machine, and the paper's UE \
         simulator is not part of this reproduction; an assumed rendering rate would make the \
         ratio whatever the assumption makes it. [{PAGE}]({PAGE}) gives the same verdict.\n",
        sp.ns_per_step.len(),
        sp.steps,
        sp.ns_per_step.first().copied().unwrap_or(f64::NAN),
        sp.ns_per_step.last().copied().unwrap_or(f64::NAN),
        1e3 / median,
        1e3 / median,
    );
    s
}

/// How long training took, in simulator steps a second (empty when every agent was reused).
fn training_time(o: &Outcome, stages: &[StageTime]) -> String {
    let mut s = String::new();
    let agents = records::every_agent(o);
    let trained: Vec<_> = agents
        .iter()
        .filter(|a| a.provenance != Provenance::Reused)
        .collect();
    if let Some(t) = stages.iter().find(|t| t.name == "PPO agents")
        && !trained.is_empty()
    {
        let steps: u64 = trained.iter().map(|a| a.steps).sum();
        let _ = write!(
            s,
            "\nTraining took {:.0} s of wall time for {} of the {} agents ({steps} simulator \
             steps, {:.0} steps/s of wall time, rollouts and updates together).\n",
            t.seconds,
            trained.len(),
            agents.len(),
            steps as f64 / t.seconds.max(f64::MIN_POSITIVE)
        );
    }
    s
}

/// The README's results block (the summary table and Fig. 4), markers included.
pub fn readme_block(o: &Outcome) -> String {
    let per = SeedVerdict::per_claim(&o.per_seed);
    let n = o.per_seed.len();
    let claims: Vec<Vec<String>> = o
        .analysis
        .claims
        .iter()
        .zip(&per)
        .map(|(c, v)| {
            vec![
                c.source.to_string(),
                c.claim.clone(),
                c.paper.clone(),
                c.ours.clone(),
                verdict_cell(c, v, n),
            ]
        })
        .collect();
    format!(
        "{README_BEGIN}\n\
         Every claim of the paper beside ours, from `cargo xtask reproduce` (root seed {}; {} \
         PPO agents of {} episodes trained our way (`ppo`, recipe `ours`) and as many by the \
         paper's Algorithm 1 as printed (`ppo-paper`, recipe `paper`), training seeds {}–{}, each PPO figure the interquartile \
         mean over them; {} episodes per stability scenario, {} robustness runs). Why each \
         verdict, the rules, the agent's own targets, every table and figure, per seed and for \
         every baseline: [docs/results/{PAGE}](docs/results/{PAGE}); where each claim holds \
         over the paper's unknowns: [docs/results/SWEEP.md](docs/results/SWEEP.md); which \
         parts of the method matter: [docs/results/ABLATIONS.md](docs/results/ABLATIONS.md); \
         run time and the simulator's speed: [docs/results/{RUN_PAGE}](docs/results/{RUN_PAGE}).\n\n{}\n\
         ![Fig. 4 in degrees: CLE per scenario of the first agent (ours, training seed 0, not the IQM of the table), PID, the PID on the agent's five levels and the zooming PID, the predictive and quantized-truth baselines and the ground truth](docs/results/fig4_cle_deg.svg)\n\
         *The figure shows one agent, the first seed's (its legend says which); every seed's figures are in the tables of REPRODUCTION.md.*\n\
         {README_END}",
        o.plan.seed,
        o.agents.len(),
        o.ppo().episodes,
        o.agents.first().map_or(0, |a| a.seed),
        o.agents.last().map_or(0, |a| a.seed),
        o.runs().config.stability_episodes,
        o.runs().config.robustness_runs,
        text_table(
            &[
                "source",
                "claim",
                "paper",
                "ours (IQM over seeds)",
                "verdict (each seed judged on its own)"
            ],
            &claims
        ) + "\n"
            + &controllers_table(o)
    )
}

/// Replaces the README's results block with `block`.
pub fn update_readme(path: &Path, block: &str) -> Result<()> {
    let text = std::fs::read_to_string(path).map_err(|e| io(path, e))?;
    let Some(old) = crate::names::readme_block_of(&text) else {
        return Err(ToolError::Inconsistent(format!(
            "{} has no results block: add the lines {README_BEGIN} and {README_END} where it \
             should go",
            path.display()
        )));
    };
    let new = text.replacen(old, block, 1);
    if new != text {
        write_atomic(path, new.as_bytes())?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn versions_come_from_the_lock_file() {
        let v = versions(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../.."));
        assert!(v.iter().any(|(n, _)| n == "candle-core"), "{v:?}");
    }

    #[test]
    fn the_readme_block_is_replaced_between_its_markers() {
        let dir = std::env::temp_dir().join(format!("xtask-readme-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("README.md");
        std::fs::write(
            &path,
            format!("# t\n\n{README_BEGIN}\nold\n{README_END}\n\nrest\n"),
        )
        .unwrap();
        let block = format!("{README_BEGIN}\nnew | table\n{README_END}");
        update_readme(&path, &block).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(text, format!("# t\n\n{block}\n\nrest\n"));
        std::fs::write(&path, "no markers\n").unwrap();
        assert!(update_readme(&path, &block).is_err());
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn text_tables_escape_pipes() {
        let t = text_table(&["a", "b"], &[vec!["x|y".into(), "z".into()]]);
        assert_eq!(t, "| a | b |\n|---|---|\n| x\\|y | z |\n");
    }
}
