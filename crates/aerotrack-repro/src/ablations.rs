//! `cargo xtask ablations`: which parts of the method matter (a question the paper leaves
//! open). Every recipe of [`aerotrack_registry::recipes::RECIPES`] — ours, the paper's training, and ours
//! without memory, with the teacher's p, without a p term, without the r_sum stop, with the
//! paper's reward, without the previous action, with the default entropy bonus and with the
//! fixed cut, then the departures of issue 30 and the recovering recipes' ablations — is
//! trained over the reproduction's seeds (the recovering recipe's group,
//! [`aerotrack_registry::recipes::RECOVERY_GROUP`], over the study's) through the pipeline's
//! own stages (so the reproduction's and the study's agents are reused), run
//! through the paper's protocols on the same episodes, and summarised per recipe by the
//! interquartile mean over the seeds with its 95 % bootstrap interval (the seeds resampled): the
//! accumulated reward, the CLE in degrees, the frames to p̄ ≥ 0.9 and Ro; and every agent
//! through the robustness protocol on the study's cuts held out of training
//! ([`crate::recovery::HELD_OUT_CUTS`]), where the recovering agent's parts differ. Writes
//! `docs/results/ABLATIONS.md`, its figure and CSV, and the learning curves of ours and the
//! paper's training.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::analysis::claims::Analysis;
use crate::names::{ABLATIONS_DIR as DIR, ABLATIONS_PAGE as PAGE};
use crate::pages::text::{interval, interval_text, text_table};
use crate::plan::{self, Plan, ReproduceArgs};
use crate::recovery;
use crate::stages::{self, PpoOutcome};
use aerotrack_registry::error::{Result, write_atomic};
use aerotrack_registry::recipes::{OURS, PAPER, RECIPES, RECOVERY_GROUP, Recipe};

/// The frame counted for "never reaches p̄ ≥ 0.9" (the episode's length).
pub const NEVER: f64 = 400.0;

/// The options of `cargo xtask ablations`.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct AblationArgs {
    /// The reproduction's `--quick` sizes (2 seeds, 300 episodes), written under target/,
    /// never docs/results.
    #[arg(long)]
    pub quick: bool,
    /// Agents per recipe (default 5, 2 with --quick), but for the recovering recipe's group.
    #[arg(long, value_name = "N")]
    pub seeds: Option<u32>,
    /// Agents of each recipe of the recovering recipe's group (`recovery`, its ablations and
    /// `ours-demo-filter`): the study's seeds (default 20; with --quick, as --seeds).
    #[arg(long, value_name = "N")]
    pub recovery_seeds: Option<u32>,
    /// PPO training episodes instead of the reproduction's (8,000; --quick: 300), as
    /// `cargo xtask reproduce --episodes N`, whose agents of the same size are reused;
    /// writes under target/ unless --out is given.
    #[arg(long)]
    pub episodes: Option<u64>,
    /// Results directory (default docs/results; target/aerotrack/ablations-quick with
    /// --quick).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Checkpoint reuse and the evaluation's threads.
    #[command(flatten)]
    pub run: aerotrack_cli::options::RunOptions,
}

/// One agent's four figures.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Figures {
    /// Mean accumulated reward (the paper's reward) over the stability scenarios.
    pub ar: f64,
    /// Mean CLE in degrees over the stability scenarios.
    pub cle_deg: f64,
    /// The first frame with the mean p̄ ≥ 0.9 ([`NEVER`] when it never does).
    pub frames_to_target: f64,
    /// Total Ro (%).
    pub ro: f64,
}

impl Figures {
    /// The figures of an agent's analysis (the agent first, as `ppo`).
    pub fn of(a: &Analysis) -> Self {
        let mean = |v: Vec<f64>| v.iter().sum::<f64>() / v.len().max(1) as f64;
        Self {
            ar: mean(
                a.summaries[0]
                    .iter()
                    .map(|s| s.accumulated_reward)
                    .collect(),
            ),
            cle_deg: mean(a.cle_deg_means("ppo").into_iter().flatten().collect()),
            frames_to_target: a.iq[0].step_to_target.map_or(NEVER, f64::from),
            ro: a.ro[0].total.ro_pct.unwrap_or(f64::NAN),
        }
    }

    fn get(&self, k: usize) -> f64 {
        [self.ar, self.cle_deg, self.frames_to_target, self.ro][k]
    }
}

/// The figures' names and digits, in [`Figures::get`] order.
pub(crate) const COLUMNS: [(&str, usize); 4] = [
    ("AR (paper's reward)", 2),
    ("CLE °", 4),
    ("frames to p̄ ≥ 0.9", 1),
    ("Ro total %", 2),
];

/// One recipe's agents and their figures.
pub struct Row {
    /// What the charts call it (the recipe's name here; the budget page's training length).
    pub label: String,
    /// The recipe.
    pub recipe: Recipe,
    /// Its agents.
    pub agents: Vec<PpoOutcome>,
    /// Their figures, per seed.
    pub figures: Vec<Figures>,
}

/// Each agent's figures from its runs (a family's [`stages::stage_eval`] output).
///
/// # Errors
/// An analysis that fails (as the reproduction's).
pub(crate) fn figures_of(runs: &[crate::stages::Runs]) -> Result<Vec<Figures>> {
    runs.iter()
        .map(|r| Analysis::new(r).map(|a| Figures::of(&a)))
        .collect()
}

/// Runs the ablations for the workspace at `root`.
///
/// # Errors
/// Usage errors name the option; training, evaluation and writing errors as the
/// reproduction's.
pub fn ablations(args: &AblationArgs, root: &Path) -> Result<()> {
    let start = Instant::now();
    let base = Plan::new(
        &ReproduceArgs {
            quick: args.quick,
            run: args.run.clone(),
            seeds: args.seeds,
            episodes: args.episodes,
            ..ReproduceArgs::default()
        },
        root,
    )?;
    let group_seeds = match (args.recovery_seeds, base.kind) {
        (Some(n), _) => n,
        (None, plan::Kind::Quick) => base.sizes.seeds,
        (None, _) => crate::study::DEFAULT_SEEDS,
    };
    if !(1..=crate::study::MAX_SEEDS).contains(&group_seeds) {
        return Err(aerotrack_registry::ToolError::Usage(format!(
            "--recovery-seeds must be in [1, {}], got {group_seeds}",
            crate::study::MAX_SEEDS
        )));
    }
    let mut group = base.clone();
    group.sizes.seeds = group_seeds;
    let out = plan::tool_out_dir(
        &base.root,
        args.out.as_deref(),
        base.kind == plan::Kind::Full,
        "ablations-quick",
        "ablations",
    )?;
    // before any work: the checkpoints writable (exit 2 naming the option), the results
    // folder locked and staged (replaced as a whole at the end)
    aerotrack_cli::cli::writable_dir(&base.checkpoints, "--checkpoints")?;
    let folder =
        crate::output::folder::begin(&out, "--out", crate::output::folder::Tool::Ablations)?;
    aerotrack_cli::cli::say(format_args!(
        "cargo xtask ablations: {} recipes × {} seeds, the recovering recipe's {} × {group_seeds} ({}) → {}",
        RECIPES.len() - RECOVERY_GROUP.len(),
        base.sizes.seeds,
        RECOVERY_GROUP.len(),
        base.kind.describe(),
        base.show(&out.join(PAGE))
    ));
    let (srm, _) = stages::stage_srm(&base)?;
    let train_start = Instant::now();
    // the recovering recipe's group over the study's seeds, every other recipe over the
    // plan's; each family's agents in RECIPES order
    let (wide, narrow): (Vec<Recipe>, Vec<Recipe>) = RECIPES
        .into_iter()
        .partition(|r| RECOVERY_GROUP.contains(&r.name));
    let mut trained = std::collections::HashMap::new();
    for (plan, recipes) in [(&base, &narrow), (&group, &wide)] {
        for (recipe, (agents, detail)) in recipes
            .iter()
            .zip(stages::stage_families(plan, &srm, recipes)?)
        {
            aerotrack_cli::cli::say(format_args!("{detail}"));
            trained.insert(recipe.name, agents);
        }
    }
    let mut families = Vec::new();
    for recipe in RECIPES {
        let agents = trained.remove(recipe.name).ok_or_else(|| {
            aerotrack_registry::ToolError::Inconsistent(format!("{} not trained", recipe.name))
        })?;
        families.push((recipe, agents));
    }
    let train_secs = train_start.elapsed().as_secs_f64();
    let refs: Vec<&[PpoOutcome]> = families.iter().map(|(_, a)| a.as_slice()).collect();
    let (runs, _) = stages::stage_eval(&base, &refs)?;
    let mut rows = Vec::new();
    for ((recipe, agents), runs) in families.into_iter().zip(runs) {
        rows.push(Row {
            label: recipe.name.to_string(),
            recipe,
            agents,
            figures: figures_of(&runs)?,
        });
    }
    let held = held_out(&base, &rows)?;
    let total = start.elapsed().as_secs_f64();
    write_page(folder.path(), &base, &rows, &held, train_secs, total)?;
    crate::output::folder::commit(folder, &out)?;
    aerotrack_cli::cli::say(format_args!(
        "ablations: {} → {} (total {total:.1} s)",
        rows.len(),
        base.show(&out.join(PAGE))
    ));
    Ok(())
}

/// Per held-out cut: the cut, and per row each agent's robustness results on it.
pub(crate) type HeldOut = Vec<(
    aerotrack_sim::SignalCut,
    Vec<Vec<aerotrack_eval::Robustness>>,
)>;

/// Every row's agents through the robustness protocol with the cut moved to each of
/// [`recovery::HELD_OUT_CUTS`], as many runs per agent as the study's
/// ([`crate::plan::Sizes::held_out_runs`]: a run out of view at the return is rare for a
/// recovering agent, and the pooled figure needs many), judged at the cut's
/// own return frame (the study's [`recovery::held_out`]; the behaviour around the cut and
/// `predictive`'s runs are not on this page).
fn held_out(base: &Plan, rows: &[Row]) -> Result<HeldOut> {
    let mut held = Vec::new();
    for range in recovery::HELD_OUT_CUTS {
        let (cut, config) = recovery::held_out_config(base, range)?;
        let per_row = rows
            .iter()
            .map(|r| {
                let agents: Vec<&PpoOutcome> = r.agents.iter().collect();
                let result = recovery::held_out(&config, cut, &agents)?;
                Ok(result.into_iter().map(|(_, ro, _)| ro).collect())
            })
            .collect::<Result<Vec<_>>>()?;
        held.push((cut, per_row));
    }
    Ok(held)
}

/// The held-out cuts' section: per recipe and cut, the IQM total Ro with its interval and
/// the pooled Ro of the runs out of view at the return.
fn held_out_section(rows: &[Row], held: &HeldOut) -> String {
    let runs = held
        .first()
        .and_then(|(_, per_row)| per_row.first())
        .and_then(|agents| agents.first())
        .map_or(0, |ro| ro.runs.len());
    let mut s = format!(
        "\n## Held-out cuts\n\nEvery agent through {runs} runs of the robustness protocol \
         with the cut moved to the study's cuts held out of training, as many as the study \
         runs (a run out of view when the signal returns is rare for a recovering agent, and \
         the figure on those runs needs many of them), each judged at its own return frame \
         (`docs/MODEL.md` §6, \"The recovering agent\"): the first {} are the ones the \
         recovery targets judge, longer than ours' training cuts (up to 40 steps) and within \
         the long cuts' (up to 100); the last is longer than any training cut. Per cut, the \
         total Ro's IQM over the seeds [95 % interval] and the Ro of the runs out of view \
         when the signal returns, pooled over the seeds [95 % interval from a bootstrap over \
         the agents and their runs, when two or more agents have such runs] (every figure: \
         [ablations/ablations.csv](ablations/ablations.csv)).\n\n",
        recovery::JUDGED_CUTS
    );
    let mut headers = vec!["recipe".to_string()];
    for (cut, _) in held {
        let c = format!("[{}, {})", cut.start_step, cut.end_step);
        headers.push(format!("{c} Ro total %"));
        headers.push(format!("{c} out of view at the return"));
    }
    let table: Vec<Vec<String>> = rows
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let mut v = vec![format!("`{}`", r.recipe.name)];
            for (_, per_row) in held {
                let ro: Vec<&aerotrack_eval::Robustness> = per_row[i].iter().collect();
                let [total, _, out] = recovery::RecoveryFigures::of(&ro).cells();
                v.push(total);
                v.push(out);
            }
            v
        })
        .collect();
    let refs: Vec<&str> = headers.iter().map(String::as_str).collect();
    s += &text_table(&refs, &table);
    s
}

/// The IQM and 95 % interval of figure `k` over a row's seeds.
pub(crate) fn estimate(row: &Row, k: usize) -> Option<aerotrack_stats::Interval> {
    let v: Vec<f64> = row
        .figures
        .iter()
        .map(|f| f.get(k))
        .filter(|x| x.is_finite())
        .collect();
    interval(&[v])
}

/// The IQM [95 % CI] of figure `k` over a row's seeds.
pub(crate) fn cell(row: &Row, k: usize) -> String {
    interval_text(estimate(row, k), COLUMNS[k].1)
}

/// A dot-and-whisker chart of figure `k` (IQM and interval) per recipe, as SVG.
pub(crate) fn chart(rows: &[Row], k: usize, title: &str) -> String {
    let (w, row_h, left, right) = (640.0, 26.0, 150.0, 30.0);
    let h = 50.0 + row_h * rows.len() as f64 + 30.0;
    let est: Vec<Option<aerotrack_stats::Interval>> = rows.iter().map(|r| estimate(r, k)).collect();
    let hi = est
        .iter()
        .flatten()
        .map(|i| i.hi)
        .fold(0.0f64, f64::max)
        .max(1e-9)
        * 1.1;
    let x = |v: f64| left + (w - left - right) * (v / hi).clamp(0.0, 1.0);
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" font-family=\"sans-serif\">\n\
         <rect width=\"{w}\" height=\"{h}\" fill=\"white\"/>\n\
         <text x=\"10\" y=\"22\" font-size=\"14\">{title}: IQM over seeds and 95 % interval</text>\n"
    );
    let base_y = 50.0 + row_h * rows.len() as f64;
    let _ = writeln!(
        s,
        "<line x1=\"{left}\" y1=\"{base_y}\" x2=\"{}\" y2=\"{base_y}\" stroke=\"black\"/>",
        w - right
    );
    for t in 0..=4 {
        let v = hi * f64::from(t) / 4.0;
        let _ = writeln!(
            s,
            "<text x=\"{:.1}\" y=\"{:.1}\" font-size=\"10\" text-anchor=\"middle\">{v:.3}</text>",
            x(v),
            base_y + 14.0
        );
    }
    for (i, (r, e)) in rows.iter().zip(&est).enumerate() {
        let y = 50.0 + row_h * (i as f64 + 0.5);
        let _ = writeln!(
            s,
            "<text x=\"{:.1}\" y=\"{:.1}\" font-size=\"12\" text-anchor=\"end\">{}</text>",
            left - 8.0,
            y + 4.0,
            r.label
        );
        if let Some(e) = e {
            let colour = match r.recipe.name {
                OURS => "#1b7837",
                PAPER => "#762a83",
                _ => "#444444",
            };
            let _ = writeln!(
                s,
                "<line x1=\"{:.1}\" y1=\"{y:.1}\" x2=\"{:.1}\" y2=\"{y:.1}\" stroke=\"{colour}\" stroke-width=\"2\"/>\n\
                 <circle cx=\"{:.1}\" cy=\"{y:.1}\" r=\"4\" fill=\"{colour}\"/>",
                x(e.lo),
                x(e.hi),
                x(e.estimate)
            );
        }
    }
    s += "</svg>\n";
    s
}

/// The training return per window of `window` episodes, averaged over the seeds' logs.
pub(crate) fn mean_curve(logs: &[Vec<f64>], window: usize) -> Vec<f64> {
    let n = logs.iter().map(Vec::len).min().unwrap_or(0) / window.max(1);
    (0..n)
        .map(|b| {
            let per: Vec<f64> = logs
                .iter()
                .map(|l| l[b * window..(b + 1) * window].iter().sum::<f64>() / window as f64)
                .collect();
            per.iter().sum::<f64>() / per.len().max(1) as f64
        })
        .collect()
}

/// The learning curves (mean training return per 200 episodes, averaged over the seeds, each
/// on the reward its recipe trains on, so the two differ in scale) of
/// ours and the paper's training, as SVG.
fn curves(rows: &[Row]) -> Result<String> {
    let (w, h, left, bottom) = (640.0, 320.0, 50.0, 40.0);
    let mut series = Vec::new();
    for r in rows
        .iter()
        .filter(|r| [OURS, PAPER].contains(&r.recipe.name))
    {
        let mut logs = Vec::new();
        for a in &r.agents {
            let st = aerotrack_ppo::checkpoint::load_state(&a.dir)?;
            logs.push(st.train.log.iter().map(|e| e.ret).collect::<Vec<f64>>());
        }
        series.push((r.recipe.name, mean_curve(&logs, 200)));
    }
    let len = series
        .iter()
        .map(|(_, c)| c.len())
        .max()
        .unwrap_or(0)
        .max(2);
    let lo = series
        .iter()
        .flat_map(|(_, c)| c.iter().copied())
        .fold(0.0f64, f64::min);
    let hi = series
        .iter()
        .flat_map(|(_, c)| c.iter().copied())
        .fold(1.0f64, f64::max);
    let x = |i: usize| left + (w - left - 20.0) * i as f64 / (len - 1) as f64;
    let y = |v: f64| (h - bottom) - (h - bottom - 30.0) * (v - lo) / (hi - lo).max(1e-9);
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" font-family=\"sans-serif\">\n\
         <rect width=\"{w}\" height=\"{h}\" fill=\"white\"/>\n\
         <text x=\"10\" y=\"20\" font-size=\"13\">Training return per episode, each recipe on its own reward (mean of 200 episodes and of the seeds)</text>\n\
         <line x1=\"{left}\" y1=\"{:.1}\" x2=\"{:.1}\" y2=\"{:.1}\" stroke=\"black\"/>\n\
         <text x=\"{:.1}\" y=\"{:.1}\" font-size=\"10\" text-anchor=\"end\">episodes: {}</text>\n\
         <text x=\"{left}\" y=\"{:.1}\" font-size=\"10\">{lo:.1} to {hi:.1}</text>\n",
        h - bottom,
        w - 20.0,
        h - bottom,
        w - 20.0,
        h - bottom + 16.0,
        len * 200,
        h - bottom + 16.0
    );
    for (j, (name, c)) in series.iter().enumerate() {
        let colour = if *name == OURS { "#1b7837" } else { "#762a83" };
        let pts: Vec<String> = c
            .iter()
            .enumerate()
            .map(|(i, v)| format!("{:.1},{:.1}", x(i), y(*v)))
            .collect();
        let _ = writeln!(
            s,
            "<polyline fill=\"none\" stroke=\"{colour}\" stroke-width=\"2\" points=\"{}\"/>\n\
             <text x=\"{:.1}\" y=\"{:.1}\" font-size=\"12\" fill=\"{colour}\">{name}</text>",
            pts.join(" "),
            left + 10.0,
            45.0 + 16.0 * j as f64
        );
    }
    s += "</svg>\n";
    Ok(s)
}

/// The provenance record of the page and its CSV: every recipe's agents.
fn record(base: &Plan, rows: &[Row]) -> crate::provenance::Record {
    let agents: Vec<(&str, Vec<u64>)> = rows
        .iter()
        .map(|r| (r.recipe.name, r.agents.iter().map(|a| a.seed).collect()))
        .collect();
    crate::provenance::Record::now(
        "ablations",
        base.kind.key(),
        base.world.hash(),
        crate::provenance::agents_field(&agents),
    )
}

/// The per-seed table (CLE and Ro of each agent) and the CSV of every figure of every agent,
/// the held-out cuts' Ro included.
fn per_seed_section(rows: &[Row], held: &HeldOut) -> (String, String) {
    let mut page = String::from(
        "## Per seed\n\nCLE in degrees and total Ro (%) of each agent (every figure of every agent: [ablations/ablations.csv](ablations/ablations.csv)), a table per set of training seeds.\n",
    );
    // one table per seed list, in the order the lists first appear
    let seeds_of = |r: &Row| r.agents.iter().map(|a| a.seed).collect::<Vec<u64>>();
    let mut lists: Vec<Vec<u64>> = Vec::new();
    for r in rows {
        let l = seeds_of(r);
        if !lists.contains(&l) {
            lists.push(l);
        }
    }
    for list in &lists {
        let mut headers: Vec<String> = vec!["recipe".into()];
        for name in ["CLE °", "Ro %"] {
            headers.extend(list.iter().map(|seed| format!("{name}, seed {seed}")));
        }
        let table: Vec<Vec<String>> = rows
            .iter()
            .filter(|r| &seeds_of(r) == list)
            .map(|r| {
                let mut v = vec![format!("`{}`", r.recipe.name)];
                v.extend(r.figures.iter().map(|f| format!("{:.4}", f.cle_deg)));
                v.extend(r.figures.iter().map(|f| format!("{:.2}", f.ro)));
                v
            })
            .collect();
        let refs: Vec<&str> = headers.iter().map(String::as_str).collect();
        page.push('\n');
        page += &text_table(&refs, &table);
    }
    let mut csv = String::from("recipe,seed,ar,cle_deg,frames_to_target,ro_pct");
    for (cut, _) in held {
        let _ = write!(csv, ",ro_pct_cut_{}_{}", cut.start_step, cut.end_step);
    }
    csv.push('\n');
    for (i, r) in rows.iter().enumerate() {
        for (j, (a, f)) in r.agents.iter().zip(&r.figures).enumerate() {
            let _ = write!(
                csv,
                "{},{},{:.6},{:.6},{},{:.6}",
                r.recipe.name, a.seed, f.ar, f.cle_deg, f.frames_to_target, f.ro
            );
            for (_, per_row) in held {
                let ro = per_row[i][j].total.ro_pct.unwrap_or(f64::NAN);
                let _ = write!(csv, ",{ro:.6}");
            }
            csv.push('\n');
        }
    }
    (page, csv)
}

/// The cost section: how many agents the run trained and reused, its seconds, and how many
/// agents a run after the reproduction and the study trains, against the reproduction's ten
/// (`m`: the agents of each recipe of the recovering recipe's group; the study's are `m` of
/// [`aerotrack_registry::recipes::RECOVERY`]).
fn cost_section(rows: &[Row], m: usize, train_secs: f64, total: f64) -> String {
    let agents: Vec<&PpoOutcome> = rows.iter().flat_map(|r| &r.agents).collect();
    let trained = agents
        .iter()
        .filter(|a| a.provenance != stages::Provenance::Reused)
        .count();
    format!(
        "## Cost\n\nOn the machine that wrote this page (the only part of it that depends on \
         the machine): of the {} agents, {trained} were trained (or resumed) in the run that \
         wrote it and {} reused from matching checkpoints; training or loading them took \
         {train_secs:.0} s, the whole run {total:.0} s. An agent costs about what one of the \
         reproduction's costs ([RUN.md](RUN.md)), so a run that trains every agent but the \
         reproduction's ten and the study's (its `{}` agents) trains about {:.1} times as \
         many agents as the reproduction.\n",
        agents.len(),
        agents.len() - trained,
        aerotrack_registry::recipes::RECOVERY,
        agents.len().saturating_sub(10 + m) as f64 / 10.0,
    )
}

fn write_page(
    out: &Path,
    base: &Plan,
    rows: &[Row],
    held: &HeldOut,
    train_secs: f64,
    total: f64,
) -> Result<()> {
    let dir = out.join(DIR);
    std::fs::create_dir_all(&dir).map_err(|e| aerotrack_registry::error::io(&dir, e))?;
    let n = base.sizes.seeds;
    let group: Vec<&Row> = rows
        .iter()
        .filter(|r| RECOVERY_GROUP.contains(&r.recipe.name))
        .collect();
    let m = group.first().map_or(n as usize, |r| r.agents.len());
    let record = record(base, rows);
    let mut page = format!(
        "# Ablations: which parts of the method matter\n\n{}\n\
         Written by `cargo xtask ablations` ({}, root seed {}): {} recipes × {n} training \
         seeds and the recovering recipe's group ({}) × {m}, the study's seeds, each of {} \
         episodes, each agent's checkpoint chosen on held-out validation episodes \
         as in the reproduction, every agent run through the paper's protocols on the same \
         episodes ({} per stability scenario, {} robustness runs). Each figure is the \
         interquartile mean over the seeds with its 95 % bootstrap interval (the seeds resampled) \
         ({} resamples). `ours` and `paper` are the reproduction's agents \
         ([REPRODUCTION.md](REPRODUCTION.md)); every other recipe is ours with one part \
         taken away or changed back, ours with departures added as they were tried, the first \
         recovering recipe (`{}`) with one of its parts undone or changed back, or the \
         recipe its ablations leave (`{}`, the study's) with one of its parts undone \
         (`docs/MODEL.md` §6, \"Ablations\").\n\n\
         AR is the paper's accumulated reward per episode (whatever the recipe trained on), \
         averaged over the seven stability scenarios; CLE the mean CLE in degrees over the \
         same scenarios; \"frames to p̄ ≥ 0.9\" the first frame at which the mean p̄ of the \
         stability episodes reaches 0.9 ({NEVER} when it never does); Ro the robustness \
         protocol's total Ro.\n\n",
        record.header(),
        base.kind.describe(),
        base.seed,
        rows.len() - group.len(),
        group
            .iter()
            .map(|r| format!("`{}`", r.recipe.name))
            .collect::<Vec<_>>()
            .join(", "),
        base.sizes.train.episodes,
        base.sizes.eval.stability_episodes,
        base.sizes.eval.robustness_runs,
        aerotrack_stats::agents::BOOTSTRAP_REPLICATES,
        aerotrack_registry::recipes::DEMO_FILTER,
        aerotrack_registry::recipes::RECOVERY,
    );
    let mut headers = vec!["recipe", "what"];
    headers.extend(COLUMNS.iter().map(|c| c.0));
    let table: Vec<Vec<String>> = rows
        .iter()
        .map(|r| {
            let mut v = vec![format!("`{}`", r.recipe.name), r.recipe.what.to_string()];
            v.extend((0..COLUMNS.len()).map(|k| cell(r, k)));
            v
        })
        .collect();
    page += &text_table(&headers, &table);
    page += "\n![CLE per recipe](ablations/cle.svg)\n\n![Ro per recipe](ablations/ro.svg)\n\n";
    let (per_seed, csv) = per_seed_section(rows, held);
    page += &per_seed;
    page += &held_out_section(rows, held);
    page += "\n## Learning curves\n\nEach curve is the return of the reward its recipe trains on (ours: the centring term in degrees; the paper's: in pixels), so their levels are not comparable, only their shapes; the paper's reward of every agent is the AR column above.\n\n![Learning curves of ours and the paper's training](ablations/learning_curves.svg)\n\n";
    page += &cost_section(rows, m, train_secs, total);
    write_atomic(
        &dir.join("cle.svg"),
        chart(rows, 1, "CLE in degrees").as_bytes(),
    )?;
    write_atomic(
        &dir.join("ro.svg"),
        chart(rows, 3, "Ro total (%)").as_bytes(),
    )?;
    write_atomic(&dir.join("learning_curves.svg"), curves(rows)?.as_bytes())?;
    write_atomic(
        &dir.join("ablations.csv"),
        format!("{}\n{csv}", record.csv_line()).as_bytes(),
    )?;
    write_atomic(&out.join(PAGE), page.as_bytes())?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_mean_curve_averages_windows_then_seeds() {
        let logs = vec![vec![1.0, 3.0, 5.0, 7.0, 9.0], vec![3.0, 5.0, 7.0, 9.0]];
        assert_eq!(mean_curve(&logs, 2), vec![3.0, 7.0]);
        assert!(mean_curve(&[], 2).is_empty());
    }
}
