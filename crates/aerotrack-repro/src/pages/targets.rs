//! The page section of the agent's own targets: per seed and aggregated, with what the agent
//! and the baselines do while the signal is cut.

use std::fmt::Write as _;

use crate::analysis::claims::ALPHA;
use crate::analysis::targets::*;
use crate::pages::text::{interval, interval_text, opt, text_table};

fn iqm_of(v: &[f64]) -> Option<f64> {
    let v: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    aerotrack_stats::iqm(&v).ok()
}

fn mark(b: bool) -> &'static str {
    if b { "yes" } else { "no" }
}

/// The page section: each target per seed and over the seeds for ours and for the paper's
/// training (`seeds` their training seeds), the stability cells and the robustness figures
/// per seed, and what ours, the paper's training and the `baselines` do during the cut.
pub fn section(
    ours: &[SeedTargets],
    paper: &[SeedTargets],
    seeds: &[u64],
    baselines: &[(String, CutBehaviour)],
) -> String {
    let mut s = intro(ours);
    s += &targets_table(ours, paper, seeds);
    s += &stability_table(ours, paper);
    s += &robustness_table(ours, paper, seeds);
    s += &cut_table(ours, paper, baselines);
    s
}

/// The section's opening: when a target is met, and what the per-episode means are.
fn intro(ours: &[SeedTargets]) -> String {
    let n = ours.len();
    let need = seeds_needed(n);
    let pairs = ours
        .first()
        .and_then(|t| t.stability.first())
        .map_or(0, |c| c.pairs);
    format!(
        "Beyond the paper's verdicts, our agent (recipe `ours`) must meet these targets; each \
         is met when at least {need} of the {n} seeds meet it on their own. The per-episode \
         means are each episode's mean CLE in degrees over its frames with the vehicle in \
         view ({pairs} paired episodes per scenario).\n\n"
    )
}

/// Each target per seed of ours, and how many seeds of ours and of the paper's training
/// meet it.
fn targets_table(ours: &[SeedTargets], paper: &[SeedTargets], seeds: &[u64]) -> String {
    let n = ours.len();
    let need = seeds_needed(n);
    let mut s = String::new();
    let (mo, mp) = (seeds_meeting(ours), seeds_meeting(paper));
    let mut headers: Vec<String> = vec!["target".into()];
    headers.extend(seeds.iter().map(|k| format!("ours, seed {k}")));
    headers.push("ours: seeds meeting it".into());
    headers.push("met (ours)".into());
    headers.push("the paper's training: seeds meeting it".into());
    let rows: Vec<Vec<String>> = TARGETS
        .iter()
        .enumerate()
        .map(|(k, t)| {
            let mut r = vec![(*t).to_string()];
            r.extend(ours.iter().map(|x| mark(x.met()[k]).to_string()));
            r.push(format!("{} of {n}", mo[k]));
            r.push(format!("**{}**", mark(mo[k] >= need)));
            r.push(format!("{} of {}", mp[k], paper.len()));
            r
        })
        .collect();
    let refs: Vec<&str> = headers.iter().map(String::as_str).collect();
    s += &text_table(&refs, &rows);
    s
}

/// The stability cells per scenario: ours over the seeds, the paper's training, the
/// baselines.
fn stability_table(ours: &[SeedTargets], paper: &[SeedTargets]) -> String {
    let n = ours.len();
    let mut s = String::new();
    s += "\nStability per scenario (ours as the IQM over the seeds with its 95 % interval; the \
          paper's training as the IQM; per-episode means):\n\n";
    let cells = ours.first().map_or(0, |t| t.stability.len());
    let rows: Vec<Vec<String>> = (0..cells)
        .map(|c| {
            let col = |ts: &[SeedTargets], f: &dyn Fn(&StabilityCell) -> f64| -> Vec<f64> {
                ts.iter().map(|t| f(&t.stability[c])).collect()
            };
            let o = col(ours, &|x| x.means.0);
            let first = &ours[0].stability[c];
            let below = ours.iter().filter(|t| t.stability[c].below_pid()).count();
            let within = ours
                .iter()
                .filter(|t| t.stability[c].within_predictive())
                .count();
            let ratio = iqm_of(&o).map(|v| v / first.means.2);
            let significant = ours
                .iter()
                .filter(|t| t.stability[c].p.is_some_and(|p| p < ALPHA))
                .count();
            let d = col(ours, &|x| x.delta.unwrap_or(f64::NAN));
            vec![
                first.scenario.clone(),
                interval_text(interval(std::slice::from_ref(&o)), 4),
                opt(iqm_of(&col(paper, &|x| x.means.0)), 4),
                format!("{:.4}", first.means.1),
                format!("{:.4}", first.means.2),
                opt(ratio, 2),
                format!("{significant} of {}", ours.len()),
                opt(iqm_of(&d), 3),
                format!("{below} of {n}"),
                format!("{within} of {n}"),
            ]
        })
        .collect();
    s += &text_table(
        &[
            "scenario",
            "ours",
            "paper's training",
            "pid",
            "predictive",
            "ours / predictive",
            "seeds with Wilcoxon p < 0.05, ours vs pid",
            "Cliff's δ, ours vs pid (IQM)",
            "seeds below pid",
            "seeds within 1.5× predictive",
        ],
        &rows,
    );
    s
}

/// The total Ro per seed of ours and of the paper's training, and the baselines' Ro.
fn robustness_table(ours: &[SeedTargets], paper: &[SeedTargets], seeds: &[u64]) -> String {
    let mut s = String::new();
    s += "\nRobustness, total Ro (%) per seed:\n\n";
    let mut rows = Vec::new();
    for (name, ts) in [("ours", ours), ("the paper's training", paper)] {
        let mut r = vec![name.to_string()];
        r.extend(ts.iter().map(|t| format!("{:.2}", t.ro)));
        let v: Vec<f64> = ts.iter().map(|t| t.ro).collect();
        r.push(interval_text(interval(&[v]), 2));
        rows.push(r);
    }
    let mut headers: Vec<String> = vec!["agent".into()];
    headers.extend(seeds.iter().map(|k| format!("seed {k}")));
    headers.push("IQM [95 % CI]".into());
    let refs: Vec<&str> = headers.iter().map(String::as_str).collect();
    s += &text_table(&refs, &rows);
    if let Some(t) = ours.first() {
        let _ = write!(
            s,
            "\nThe baselines' total Ro: {}; `predictive` {:.2} %. The target asks for an Ro \
             below every PID variant's, which no agent can meet where a PID variant's is 0.\n",
            PID_VARIANTS
                .iter()
                .zip(&t.pid_ro)
                .map(|(n, r)| format!("`{n}` {r:.2} %"))
                .collect::<Vec<_>>()
                .join(", "),
            t.predictive_ro
        );
    }
    s
}

/// What the agents and the baselines do during the cut.
fn cut_table(
    ours: &[SeedTargets],
    paper: &[SeedTargets],
    baselines: &[(String, CutBehaviour)],
) -> String {
    let runs = ours.first().map_or(0, |t| t.cut.runs);
    let mut s = String::new();
    let _ = write!(
        s,
        "\nDuring the cut (frames 100–119; means over the {runs} robustness runs; the agents \
         as the IQM over the seeds): the zoom before and at the end of the cut, how far the optical \
          axis turned, the CLE at the cut's last frame, and the runs with the vehicle out of \
         view when the signal returns. A camera that holds turns 0°; one that follows the \
         drift keeps the CLE near its value before the cut.\n\n"
    );
    let mut rows = Vec::new();
    for (name, ts) in [("ours", ours), ("the paper's training", paper)] {
        let q = |f: &dyn Fn(&CutBehaviour) -> f64| -> Option<f64> {
            iqm_of(&ts.iter().map(|t| f(&t.cut)).collect::<Vec<_>>())
        };
        rows.push(vec![
            name.to_string(),
            opt(q(&|c| c.zoom_before), 1),
            opt(q(&|c| c.zoom_end), 1),
            opt(q(&|c| c.turn_deg), 3),
            opt(q(&|c| c.cle_end_deg), 3),
            opt(q(&|c| c.out_fov_pct), 1),
        ]);
    }
    for (name, c) in baselines {
        rows.push(vec![
            format!("`{name}`"),
            format!("{:.1}", c.zoom_before),
            format!("{:.1}", c.zoom_end),
            format!("{:.3}", c.turn_deg),
            format!("{:.3}", c.cle_end_deg),
            format!("{:.1}", c.out_fov_pct),
        ]);
    }
    s += &text_table(
        &[
            "controller",
            "zoom at frame 99",
            "zoom at frame 119",
            "axis turned (°)",
            "CLE ° at frame 119",
            "outFoV at frame 120 (%)",
        ],
        &rows,
    );
    s
}
