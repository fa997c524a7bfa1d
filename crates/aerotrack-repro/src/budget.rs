//! `cargo xtask budget`: the training-budget curve of today's recipe (issue 30). `ours` is
//! trained over a few seeds for each of several training lengths (by default 2,000 to
//! 32,000 episodes, doubling; the reproduction's 8,000 among them, whose agents are the
//! reproduction's and the study's checkpoints, reused), each agent's checkpoint chosen on
//! validation episodes as in the reproduction, every agent run through the paper's
//! protocols on the same episodes, and each length summarised by the interquartile mean
//! over the seeds with its 95 % bootstrap interval. It says whether more training or a
//! better recipe is the lever. Writes `docs/results/BUDGET.md`, its figures, the CSV of
//! every agent and every agent's learning curve.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::ablations::{COLUMNS, Row, cell, chart, estimate, figures_of, mean_curve};
use crate::names::{BUDGET_DIR as DIR, BUDGET_PAGE as PAGE};
use crate::pages::text::text_table;
use crate::plan::{self, Plan, ReproduceArgs};
use crate::stages::{self, Job, PpoOutcome, Provenance};
use aerotrack_registry::error::{Result, ToolError, write_atomic};
use aerotrack_registry::recipes::{OURS, recipe};

/// The default training lengths, episodes.
pub const DEFAULT_BUDGETS: [u64; 5] = [2_000, 4_000, 8_000, 16_000, 32_000];
/// `--quick`'s lengths.
pub const QUICK_BUDGETS: [u64; 2] = [6, 12];
/// Agents per length by default (even, so that two cores stay busy).
pub const DEFAULT_SEEDS: u32 = 4;
/// The longest training length a training config accepts.
const MAX_EPISODES: u64 = 100_000_000;
/// The window of the learning curves at the default lengths, episodes (shorter runs use a
/// tenth of the shortest).
const WINDOW: usize = 200;

/// The options of `cargo xtask budget`.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct BudgetArgs {
    /// Tiny sizes (the reproduction's `--quick` protocols, 2 seeds of 6 and 12 episodes),
    /// written under target/, never docs/results.
    #[arg(long)]
    pub quick: bool,
    /// Agents per training length (default 4, 2 with --quick).
    #[arg(long, value_name = "N")]
    pub seeds: Option<u32>,
    /// The training lengths in episodes, comma-separated, increasing (default
    /// 2000,4000,8000,16000,32000); other lengths or seeds than the default write under
    /// target/ unless --out is given.
    #[arg(long, value_name = "LIST", value_delimiter = ',')]
    pub budgets: Option<Vec<u64>>,
    /// Results directory (default docs/results; target/aerotrack/budget-quick with --quick,
    /// target/aerotrack/budget-trial with other lengths or seeds).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Checkpoint reuse and the evaluation's threads.
    #[command(flatten)]
    pub run: aerotrack_cli::options::RunOptions,
}

/// The lengths and seeds of `args`, checked; whether they are the defaults.
fn sizes(args: &BudgetArgs) -> Result<(Vec<u64>, u32, bool)> {
    let usage = |m: String| ToolError::Usage(m);
    let budgets = args.budgets.clone().unwrap_or_else(|| {
        if args.quick {
            QUICK_BUDGETS.to_vec()
        } else {
            DEFAULT_BUDGETS.to_vec()
        }
    });
    if budgets.is_empty()
        || budgets.iter().any(|&b| !(1..=MAX_EPISODES).contains(&b))
        || budgets.windows(2).any(|w| w[0] >= w[1])
    {
        return Err(usage(format!(
            "--budgets must be training lengths of 1 to {MAX_EPISODES} episodes, strictly increasing, got {budgets:?}"
        )));
    }
    let seeds = args
        .seeds
        .unwrap_or(if args.quick { 2 } else { DEFAULT_SEEDS });
    if !(1..=64).contains(&seeds) {
        return Err(usage(format!("--seeds must be in [1, 64], got {seeds}")));
    }
    let default = !args.quick && budgets == DEFAULT_BUDGETS && seeds == DEFAULT_SEEDS;
    Ok((budgets, seeds, default))
}

/// The reproduction's own plan (its training length is the reference of the page).
fn reproduction_plan(args: &BudgetArgs, root: &Path) -> Result<Plan> {
    Plan::new(
        &ReproduceArgs {
            quick: args.quick,
            run: args.run.clone(),
            ..ReproduceArgs::default()
        },
        root,
    )
}

/// The plan of one training length: the reproduction's with that length and `seeds` (at
/// the reproduction's own length the agents are the reproduction's: an agent's identity is
/// its training config, world and validation, not the plan's kind or its number of seeds).
fn plan_of(args: &BudgetArgs, root: &Path, episodes: u64, seeds: u32) -> Result<Plan> {
    let mut p = Plan::new(
        &ReproduceArgs {
            quick: args.quick,
            run: args.run.clone(),
            episodes: Some(episodes),
            ..ReproduceArgs::default()
        },
        root,
    )?;
    p.sizes.seeds = seeds;
    Ok(p)
}

/// Runs the budget curve for the workspace at `root`.
///
/// # Errors
/// Usage errors name the option; training, evaluation and writing errors as the
/// reproduction's.
pub fn budget(args: &BudgetArgs, root: &Path) -> Result<()> {
    let start = Instant::now();
    let (budgets, seeds, default) = sizes(args)?;
    let reference = reproduction_plan(args, root)?.sizes.train.episodes;
    let plans = budgets
        .iter()
        .map(|&b| plan_of(args, root, b, seeds))
        .collect::<Result<Vec<_>>>()?;
    let base = &plans[0];
    let (quick_dir, key) = match (args.quick, default) {
        (true, _) => ("budget-quick", "quick"),
        (false, true) => ("budget", "default"),
        (false, false) => ("budget-trial", "trial"),
    };
    let out = plan::tool_out_dir(
        &base.root,
        args.out.as_deref(),
        default,
        quick_dir,
        "budget curve",
    )?;
    aerotrack_cli::cli::writable_dir(&base.checkpoints, "--checkpoints")?;
    let folder = crate::output::folder::begin(&out, "--out", crate::output::folder::Tool::Budget)?;
    aerotrack_cli::cli::say(format_args!(
        "cargo xtask budget: {OURS} × {seeds} seeds at {budgets:?} episodes → {}",
        base.show(&out.join(PAGE))
    ));
    let (srm, _) = stages::stage_srm(base)?;
    let ours = recipe(OURS).ok_or_else(|| {
        ToolError::Inconsistent(format!("the recipe {OURS} is not in the registry"))
    })?;
    // every (length, seed) in one pool, the longest first, so that both cores stay busy
    let ours_ref = &ours;
    let jobs: Vec<Job<'_>> = plans
        .iter()
        .flat_map(|p| (0..u64::from(seeds)).map(move |k| (p, ours_ref, p.seed + k)))
        .collect();
    let mut order: Vec<usize> = (0..jobs.len()).collect();
    order.sort_by_key(|&j| std::cmp::Reverse(jobs[j].0.sizes.train.episodes));
    let train_start = Instant::now();
    let mut trained = stages::stage_jobs(&jobs, &order, &srm, base.threads)?.into_iter();
    let train_secs = train_start.elapsed().as_secs_f64();
    let families: Vec<Vec<PpoOutcome>> = budgets
        .iter()
        .map(|_| trained.by_ref().take(seeds as usize).map(|a| a.0).collect())
        .collect();
    // the protocols do not depend on the training length: every family on the same
    // episodes, the baselines once
    let refs: Vec<&[PpoOutcome]> = families.iter().map(Vec::as_slice).collect();
    let (runs, _) = stages::stage_eval(base, &refs)?;
    let mut rows = Vec::new();
    for ((agents, runs), &b) in families.into_iter().zip(runs).zip(&budgets) {
        rows.push(Row {
            label: format!("{} episodes", thousands(b)),
            recipe: ours,
            agents,
            figures: figures_of(&runs)?,
        });
    }
    let total = start.elapsed().as_secs_f64();
    let page = Page {
        key,
        base,
        reference,
        budgets: &budgets,
        rows: &rows,
        train_secs,
        total,
    };
    write_page(folder.path(), &page)?;
    crate::output::folder::commit(folder, &out)?;
    aerotrack_cli::cli::say(format_args!(
        "budget: {} lengths × {seeds} seeds → {} (total {total:.1} s)",
        budgets.len(),
        base.show(&out.join(PAGE))
    ));
    Ok(())
}

/// `32000` as `32,000`.
fn thousands(n: u64) -> String {
    let s = n.to_string();
    let mut out = String::new();
    for (i, c) in s.chars().enumerate() {
        if i > 0 && (s.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    out
}

/// What the page is written from.
struct Page<'a> {
    key: &'static str,
    base: &'a Plan,
    /// The reproduction's training length.
    reference: u64,
    budgets: &'a [u64],
    rows: &'a [Row],
    train_secs: f64,
    total: f64,
}

/// The provenance record of the page and its CSV files.
fn record(p: &Page) -> crate::provenance::Record {
    let seeds: Vec<u64> = p
        .rows
        .first()
        .map(|r| r.agents.iter().map(|a| a.seed).collect())
        .unwrap_or_default();
    crate::provenance::Record::now(
        "budget",
        p.key,
        p.base.world.hash(),
        crate::provenance::agents_field(&[(OURS, seeds)]),
    )
}

/// The mean training time of the agents this run trained (or resumed), seconds, and how
/// many; `None` when every one was reused.
fn trained_seconds(row: &Row) -> Option<(f64, usize)> {
    let t: Vec<f64> = row
        .agents
        .iter()
        .filter(|a| a.provenance != Provenance::Reused)
        .map(|a| a.seconds)
        .collect();
    (!t.is_empty()).then(|| (t.iter().sum::<f64>() / t.len() as f64, t.len()))
}

/// The summary table: per length, the figures' IQM and interval, the seeds at Ro ≤ 10 %,
/// the median selected checkpoint and the training time.
fn summary(p: &Page) -> String {
    let mut headers = vec!["episodes", "checkpoint chosen (median episode)"];
    headers.extend(COLUMNS.iter().map(|c| c.0));
    headers.extend(["seeds at Ro ≤ 10 %", "training s an agent (this run)"]);
    let table: Vec<Vec<String>> = p
        .rows
        .iter()
        .zip(p.budgets)
        .map(|(r, &b)| {
            let mut chosen: Vec<u64> = r
                .agents
                .iter()
                .map(|a| a.best.map_or(a.episodes, |x| x.episode))
                .collect();
            chosen.sort_unstable();
            let n = chosen.len();
            let median = (chosen[(n - 1) / 2] + chosen[n / 2]) / 2;
            let mut v = vec![thousands(b), thousands(median)];
            v.extend((0..COLUMNS.len()).map(|k| cell(r, k)));
            let low = r.figures.iter().filter(|f| f.ro <= 10.0).count();
            v.push(format!("{low} of {}", r.figures.len()));
            v.push(
                trained_seconds(r)
                    .map_or("reused".into(), |(s, n)| format!("{s:.0} ({n} trained)")),
            );
            v
        })
        .collect();
    text_table(&headers, &table)
}

/// Each length's IQM of figure `k` against the reproduction's length: the intervals
/// disjoint or not, in one sentence a length.
fn against_default(p: &Page, k: usize) -> String {
    let Some(r) = p
        .budgets
        .iter()
        .position(|&b| b == p.reference)
        .and_then(|i| estimate(&p.rows[i], k))
    else {
        return String::new();
    };
    let mut out = String::new();
    for (row, &b) in p.rows.iter().zip(p.budgets) {
        let Some(e) = estimate(row, k) else { continue };
        if b == p.reference {
            continue;
        }
        let verdict = if e.hi < r.lo {
            "below the interval"
        } else if e.lo > r.hi {
            "above the interval"
        } else {
            "within reach of the interval (the two overlap)"
        };
        let _ = write!(
            out,
            "{} at {} episodes {:.prec$} [{:.prec$}, {:.prec$}], {verdict} at {} ({:.prec$} [{:.prec$}, {:.prec$}]). ",
            COLUMNS[k].0,
            thousands(b),
            e.estimate,
            e.lo,
            e.hi,
            thousands(p.reference),
            r.estimate,
            r.lo,
            r.hi,
            prec = COLUMNS[k].1
        );
    }
    out
}

/// The per-seed table and the CSV of every agent.
fn per_seed(p: &Page) -> (String, String) {
    let mut headers: Vec<String> = vec!["episodes".into()];
    if let Some(r) = p.rows.first() {
        for name in ["CLE °", "Ro %"] {
            headers.extend(r.agents.iter().map(|a| format!("{name}, seed {}", a.seed)));
        }
    }
    let mut table = Vec::new();
    let mut csv = String::from(
        "episodes,seed,episodes_done,chosen_episode,provenance,train_seconds,ar,cle_deg,frames_to_target,ro_pct\n",
    );
    for (r, &b) in p.rows.iter().zip(p.budgets) {
        let mut v = vec![thousands(b)];
        v.extend(r.figures.iter().map(|f| format!("{:.4}", f.cle_deg)));
        v.extend(r.figures.iter().map(|f| format!("{:.2}", f.ro)));
        table.push(v);
        for (a, f) in r.agents.iter().zip(&r.figures) {
            let _ = writeln!(
                csv,
                "{b},{},{},{},{},{:.1},{:.6},{:.6},{},{:.6}",
                a.seed,
                a.episodes,
                a.best.map_or(a.episodes, |x| x.episode),
                stages::provenance_text(&a.provenance),
                a.seconds,
                f.ar,
                f.cle_deg,
                f.frames_to_target,
                f.ro
            );
        }
    }
    let refs: Vec<&str> = headers.iter().map(String::as_str).collect();
    (text_table(&refs, &table), csv)
}

/// The learning curves' window: [`WINDOW`], or a tenth of the shortest length when that is
/// less.
fn window(p: &Page) -> usize {
    let shortest = p.budgets.first().copied().unwrap_or(1) / 10;
    usize::try_from(shortest).map_or(WINDOW, |s| s.clamp(1, WINDOW))
}

/// Every agent's learning curve (mean training return per [`window`] episodes) as CSV
/// rows, and per length the curves.
fn learning_curves(p: &Page) -> Result<(String, Vec<Vec<Vec<f64>>>)> {
    let window = window(p);
    let mut csv = String::from("episodes,seed,window_end,mean_return\n");
    let mut all = Vec::new();
    for (r, &b) in p.rows.iter().zip(p.budgets) {
        let mut per = Vec::new();
        for a in &r.agents {
            let st = aerotrack_ppo::checkpoint::load_state(&a.dir)?;
            let log: Vec<f64> = st.train.log.iter().map(|e| e.ret).collect();
            let curve = mean_curve(&[log], window);
            for (i, v) in curve.iter().enumerate() {
                let _ = writeln!(csv, "{b},{},{},{v:.6}", a.seed, (i + 1) * window);
            }
            per.push(curve);
        }
        all.push(per);
    }
    Ok((csv, all))
}

/// The learning curves of every agent, one colour a length, as SVG.
fn curves_svg(p: &Page, curves: &[Vec<Vec<f64>>]) -> String {
    let window = window(p);
    let (w, h, left, bottom, right) = (720.0, 360.0, 60.0, 40.0, 130.0);
    let longest = p.budgets.last().copied().unwrap_or(1).max(1) as f64;
    let values = || curves.iter().flatten().flatten().copied();
    let lo = values().fold(f64::INFINITY, f64::min).min(0.0);
    let hi = values().fold(f64::NEG_INFINITY, f64::max).max(lo + 1e-9);
    let x = |e: f64| left + (w - left - right) * e / longest;
    let y = |v: f64| (h - bottom) - (h - bottom - 40.0) * (v - lo) / (hi - lo);
    let digits = if hi - lo < 10.0 { 2 } else { 0 };
    const COLOURS: [&str; 6] = [
        "#fdae61", "#f46d43", "#1b7837", "#4575b4", "#313695", "#762a83",
    ];
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" font-family=\"sans-serif\">\n\
         <rect width=\"{w}\" height=\"{h}\" fill=\"white\"/>\n\
         <text x=\"10\" y=\"20\" font-size=\"13\">{OURS}: training return per episode (mean of {window} episodes), every seed, one colour a training length</text>\n\
         <line x1=\"{left}\" y1=\"{:.1}\" x2=\"{:.1}\" y2=\"{:.1}\" stroke=\"black\"/>\n\
         <line x1=\"{left}\" y1=\"40\" x2=\"{left}\" y2=\"{:.1}\" stroke=\"black\"/>\n\
         <text x=\"{left}\" y=\"{:.1}\" font-size=\"10\">0</text>\n\
         <text x=\"{:.1}\" y=\"{:.1}\" font-size=\"10\" text-anchor=\"end\">{} episodes</text>\n\
         <text x=\"{:.1}\" y=\"{:.1}\" font-size=\"10\" text-anchor=\"end\">{hi:.digits$}</text>\n\
         <text x=\"{:.1}\" y=\"{:.1}\" font-size=\"10\" text-anchor=\"end\">{lo:.digits$}</text>\n",
        h - bottom,
        w - right,
        h - bottom,
        h - bottom,
        h - bottom + 14.0,
        w - right,
        h - bottom + 14.0,
        thousands(longest as u64),
        left - 4.0,
        y(hi) + 4.0,
        left - 4.0,
        y(lo)
    );
    for (j, (per, &b)) in curves.iter().zip(p.budgets).enumerate() {
        let colour = COLOURS[j % COLOURS.len()];
        for c in per {
            let pts: Vec<String> = c
                .iter()
                .enumerate()
                .map(|(i, v)| format!("{:.1},{:.1}", x(((i + 1) * window) as f64), y(*v)))
                .collect();
            let _ = writeln!(
                s,
                "<polyline fill=\"none\" stroke=\"{colour}\" stroke-width=\"1.2\" opacity=\"0.8\" points=\"{}\"/>",
                pts.join(" ")
            );
        }
        let _ = writeln!(
            s,
            "<text x=\"{:.1}\" y=\"{:.1}\" font-size=\"11\" fill=\"{colour}\">{} episodes</text>",
            w - right + 10.0,
            50.0 + 16.0 * j as f64,
            thousands(b)
        );
    }
    s += "</svg>\n";
    s
}

fn write_page(out: &Path, p: &Page) -> Result<()> {
    let dir = out.join(DIR);
    std::fs::create_dir_all(&dir).map_err(|e| aerotrack_registry::error::io(&dir, e))?;
    let record = record(p);
    let b = p.base;
    let lengths: Vec<String> = p.budgets.iter().map(|&x| thousands(x)).collect();
    let mut page = format!(
        "# The training-budget curve of `{OURS}`\n\n{}\n\
         Written by `cargo xtask budget` ({} settings, root seed {}): today's `{OURS}` recipe \
         (`docs/MODEL.md` §6) trained with training seeds {}–{} for each of {} episodes, \
         everything else as the reproduction trains it (its learning rates anneal to 0 over \
         each run's own length, so an agent of one length is not a checkpoint of a longer \
         one), each agent's checkpoint chosen on held-out validation episodes as in the \
         reproduction, every agent run through the paper's protocols on the same episodes \
         ({} per stability scenario, {} robustness runs).{} Each figure is the \
         interquartile mean over the seeds with its 95 % bootstrap interval (the seeds \
         resampled, {} resamples); the columns are the ablations' \
         ([ABLATIONS.md](ABLATIONS.md)). The question it answers (issue 30): is more \
         training or a better recipe the lever?\n\n",
        record.header(),
        p.key,
        b.seed,
        b.seed,
        b.seed + u64::from(b.sizes.seeds) - 1,
        lengths.join(", "),
        b.sizes.eval.stability_episodes,
        b.sizes.eval.robustness_runs,
        if p.budgets.contains(&p.reference) {
            format!(
                " The agents of the reproduction's length ({}) are the reproduction's and the study's checkpoints, reused where they are here.",
                thousands(p.reference)
            )
        } else {
            String::new()
        },
        aerotrack_stats::agents::BOOTSTRAP_REPLICATES,
    );
    page += &summary(p);
    page += "\n![CLE per training length](budget/cle.svg)\n\n![Ro per training length](budget/ro.svg)\n\n";
    let reading = [1, 3].map(|k| against_default(p, k)).join("");
    if !reading.is_empty() {
        let _ = writeln!(
            page,
            "Against the reproduction's length: {}\n",
            reading.trim_end()
        );
    }
    let (table, csv) = per_seed(p);
    page += "## Per seed\n\nCLE in degrees and total Ro (%) of each agent (every figure of every agent: [budget/budget.csv](budget/budget.csv)).\n\n";
    page += &table;
    let (curves_csv, curves) = learning_curves(p)?;
    let _ = write!(
        page,
        "\n## Learning curves\n\nEvery agent's training return (the reward `{OURS}` trains on), in windows of {} episodes: [budget/learning_curves.csv](budget/learning_curves.csv).\n\n![Learning curves per training length](budget/learning_curves.svg)\n\n",
        window(p)
    );
    let trained = p
        .rows
        .iter()
        .flat_map(|r| &r.agents)
        .filter(|a| a.provenance != Provenance::Reused)
        .count();
    let _ = write!(
        page,
        "## Cost\n\nOn the machine that wrote this page (the only part of it that depends on the machine): {trained} agents trained (or resumed) in the run that wrote it, the rest reused from matching checkpoints, {} at a time; training or loading them took {:.0} s, the whole run {:.0} s. An agent's training time grows with its length (the table's last column).\n",
        b.threads.clamp(
            1,
            p.rows.iter().map(|r| r.agents.len()).sum::<usize>().max(1)
        ),
        p.train_secs,
        p.total
    );
    write_atomic(
        &dir.join("cle.svg"),
        chart(p.rows, 1, "CLE in degrees").as_bytes(),
    )?;
    write_atomic(
        &dir.join("ro.svg"),
        chart(p.rows, 3, "Ro total (%)").as_bytes(),
    )?;
    write_atomic(
        &dir.join("learning_curves.svg"),
        curves_svg(p, &curves).as_bytes(),
    )?;
    let line = record.csv_line();
    write_atomic(&dir.join("budget.csv"), format!("{line}\n{csv}").as_bytes())?;
    write_atomic(
        &dir.join("learning_curves.csv"),
        format!("{line}\n{curves_csv}").as_bytes(),
    )?;
    write_atomic(&out.join(PAGE), page.as_bytes())?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thousands_are_separated() {
        assert_eq!(thousands(32_000), "32,000");
        assert_eq!(thousands(800), "800");
        assert_eq!(thousands(1_234_567), "1,234,567");
    }

    #[test]
    fn lengths_must_increase_and_seeds_be_in_range() {
        let args = |b: Vec<u64>, s: Option<u32>| BudgetArgs {
            budgets: Some(b),
            seeds: s,
            ..BudgetArgs::default()
        };
        let msg = |a: &BudgetArgs| match sizes(a) {
            Err(ToolError::Usage(m)) => m,
            other => panic!("expected a usage error, got {other:?}"),
        };
        assert!(msg(&args(vec![4000, 2000], None)).contains("--budgets"));
        assert!(msg(&args(vec![0, 2000], None)).contains("--budgets"));
        assert!(msg(&args(vec![], None)).contains("--budgets"));
        assert!(msg(&args(vec![2000], Some(0))).contains("--seeds"));
        let (b, s, default) = sizes(&BudgetArgs::default()).unwrap();
        assert_eq!((b, s, default), (DEFAULT_BUDGETS.to_vec(), 4, true));
        let (_, s, default) = sizes(&args(vec![2000, 4000], None)).unwrap();
        assert_eq!((s, default), (4, false));
    }
}
