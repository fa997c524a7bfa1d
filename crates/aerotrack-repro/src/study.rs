//! `cargo xtask study`: enough seeds to decide the robustness claims. N training seeds
//! (default [`DEFAULT_SEEDS`]) of `ours` and of `paper` are trained, resumed or reused by
//! fingerprint through the pipeline's stages (the reproduction's first five seeds are its own
//! checkpoints), run through the paper's protocols beside the baselines on the same
//! episodes, and written to `docs/results/STUDY.md` and `docs/results/study/study.csv`.
//!
//! The page states its design before its results: the smallest difference in total Ro worth
//! detecting ([`DETECT`] points) and the seeds per recipe it needs at 80 % power and α 0.05,
//! from the per-seed spreads the reproduction measured (its committed
//! `robustness_runs.csv`, or `--ro-ours` / `--ro-paper`), by the t-test's calculation and by
//! simulation; and what the observed ≈ [`OBSERVED`] points would need. The results are
//! per-agent figures, the agent-level comparisons of [`crate::pages::agents`] and the cost.
//! The page is written only once every agent is evaluated, through [`crate::output::folder`]:
//! a killed run rerun resumes from the checkpoints and writes it whole.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use aerotrack_registry::error::{Result, ToolError, write_atomic};
use aerotrack_registry::recipes::{OURS, PAPER, recipe};
use aerotrack_stats::power::{
    PowerOptions, SimulationOptions, pooled_sd, simulated_sample_size, t_test_sample_size,
};

use crate::analysis::claims::Analysis;
use crate::names::{STUDY_CSV, STUDY_CUTS_CSV, STUDY_DIR, STUDY_PAGE};
use crate::pages::text::text_table;
use crate::plan::{self, BASELINES, Plan, ReproduceArgs};
use crate::recovery::{self, CANDIDATE};
use crate::stages::{self, PpoOutcome, Provenance};

/// Seeds per recipe by default.
pub const DEFAULT_SEEDS: u32 = 20;
/// The most seeds per recipe.
pub const MAX_SEEDS: u32 = 200;
/// The smallest difference in total Ro (percentage points) worth detecting.
pub const DETECT: f64 = 25.0;
/// The difference between the recipes' Ro the five-seed reproduction observed (points).
pub const OBSERVED: f64 = 17.0;
/// Where the reproduction's per-run Ro is read from, under the workspace root.
pub const SPREADS_FILE: &str = "docs/results/robustness_runs.csv";

/// The options of `cargo xtask study`.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct StudyArgs {
    /// The reproduction's `--quick` sizes (300 episodes, small protocols), written under
    /// target/, never docs/results.
    #[arg(long)]
    pub quick: bool,
    /// Agents per recipe, training seeds 0 … N − 1 (default 20).
    #[arg(long, value_name = "N")]
    pub seeds: Option<u32>,
    /// PPO training episodes instead of the reproduction's (8,000; --quick: 300); writes
    /// under target/ unless --out is given.
    #[arg(long)]
    pub episodes: Option<u64>,
    /// Results directory (default docs/results; target/aerotrack/study-quick otherwise).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// The per-seed total Ro (%) of `ours` for the power calculation, instead of the
    /// committed robustness_runs.csv's (comma-separated, at least two).
    #[arg(long, value_name = "LIST", value_delimiter = ',')]
    pub ro_ours: Vec<f64>,
    /// As --ro-ours, for `paper`.
    #[arg(long, value_name = "LIST", value_delimiter = ',')]
    pub ro_paper: Vec<f64>,
    /// Train (or reuse) only these agents, `recipe:seed` comma-separated (`srm`: only the
    /// SRM), into the checkpoints the full command reuses, and write no page: one line per
    /// agent, `study agent RECIPE SEED PROVENANCE DIR`. The Ray entry point's tasks.
    #[arg(long, value_name = "LIST", value_delimiter = ',')]
    pub only: Vec<String>,
    /// Checkpoint reuse and the evaluation's threads.
    #[command(flatten)]
    pub run: aerotrack_cli::options::RunOptions,
}

/// One agent's figures on the study's page and CSV.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AgentFigures {
    /// Mean CLE in degrees over the stability scenarios.
    pub cle_deg: f64,
    /// Total Ro (%).
    pub ro: f64,
    /// Robustness runs that start out of view.
    pub out_fov: usize,
    /// Mean p̄ over the last frames of the stability episodes.
    pub p_tail: f64,
}

impl AgentFigures {
    /// The figures of an agent's analysis (the agent first, as `ppo`).
    pub fn of(a: &Analysis) -> Self {
        let cle: Vec<f64> = a.cle_deg_means("ppo").into_iter().flatten().collect();
        Self {
            cle_deg: cle.iter().sum::<f64>() / cle.len().max(1) as f64,
            ro: a.ro[0].total.ro_pct.unwrap_or(f64::NAN),
            out_fov: a.ro[0].out_fov.runs,
            p_tail: a.iq[0].tail_mean,
        }
    }
}

/// The per-seed total Ro of each recipe the power calculation starts from, and where they
/// come from.
#[derive(Clone, Debug, PartialEq)]
pub struct Spreads {
    /// `ours`' per-seed total Ro (%).
    pub ours: Vec<f64>,
    /// `paper`'s.
    pub paper: Vec<f64>,
    /// Where they were read.
    pub source: String,
}

/// The per-agent total Ro (%) of `recipe` in a robustness_runs.csv text (the `ppo` rows of
/// each training seed, their runs' mean), in training-seed order; `Err` says what is missing.
pub fn spreads_of_csv(text: &str, recipe: &str) -> std::result::Result<Vec<f64>, String> {
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let head: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    let col = |n: &str| head.iter().position(|h| *h == n);
    let (Some(r), Some(s), Some(c), Some(ro)) = (
        col("recipe"),
        col("training_seed"),
        col("controller"),
        col("ro_pct"),
    ) else {
        return Err("it has no recipe, training_seed, controller and ro_pct columns".into());
    };
    let mut per: std::collections::BTreeMap<u64, (f64, usize)> = Default::default();
    for (k, line) in lines.enumerate() {
        let f: Vec<&str> = line.split(',').collect();
        if f.get(c) != Some(&"ppo") || f.get(r) != Some(&recipe) {
            continue;
        }
        let bad = || format!("row {} does not read (training_seed, ro_pct)", k + 2);
        let seed = f
            .get(s)
            .and_then(|v| v.parse::<u64>().ok())
            .ok_or_else(bad)?;
        let v = f
            .get(ro)
            .and_then(|v| v.parse::<f64>().ok())
            .ok_or_else(bad)?;
        let e = per.entry(seed).or_insert((0.0, 0));
        e.0 += v;
        e.1 += 1;
    }
    if per.len() < 2 {
        return Err(format!(
            "it holds {} `{recipe}` agents, expected at least 2",
            per.len()
        ));
    }
    Ok(per.values().map(|(sum, n)| sum / *n as f64).collect())
}

/// The spreads: given on the command line, else from [`SPREADS_FILE`]; `Err` says why none.
fn spreads(args: &StudyArgs, root: &Path) -> Result<std::result::Result<Spreads, String>> {
    match (args.ro_ours.len(), args.ro_paper.len()) {
        (0, 0) => {}
        (a, b) if a >= 2 && b >= 2 => {
            if let Some(v) = args
                .ro_ours
                .iter()
                .chain(&args.ro_paper)
                .find(|v| !v.is_finite())
            {
                return Err(ToolError::Usage(format!(
                    "--ro-ours/--ro-paper: expected finite percentages, got {v}"
                )));
            }
            return Ok(Ok(Spreads {
                ours: args.ro_ours.clone(),
                paper: args.ro_paper.clone(),
                source: "the command line (`--ro-ours`, `--ro-paper`)".into(),
            }));
        }
        (a, b) => {
            return Err(ToolError::Usage(format!(
                "--ro-ours and --ro-paper: expected at least two values each, got {a} and {b}"
            )));
        }
    }
    let path = root.join(SPREADS_FILE);
    let Ok(text) = std::fs::read_to_string(&path) else {
        return Ok(Err(format!("`{SPREADS_FILE}` is absent")));
    };
    let read = |r: &str| spreads_of_csv(&text, r).map_err(|e| format!("`{SPREADS_FILE}`: {e}"));
    Ok(read(OURS).and_then(|ours| {
        read(PAPER).map(|paper| Spreads {
            ours,
            paper,
            source: format!("the reproduction's `{SPREADS_FILE}` (the `ppo` runs of each agent)"),
        })
    }))
}

/// The power section: the design, then the seeds each difference needs by both methods.
pub fn power_section(spreads: &std::result::Result<Spreads, String>) -> String {
    let mut s = format!(
        "Decided before the results: the smallest difference in total Ro between the recipes \
         worth detecting is {DETECT} points; the test two-sided at α 0.05 with 80 % power. \
         The seeds it needs follow from the spread of the per-seed total Ro measured so far, \
         by the two-sample t-test's calculation (normal scores with the pooled standard \
         deviation) and by simulation (Mann–Whitney on seeds resampled from the measured \
         ones, no distributional assumption; `aerotrack-stats`' `power`). The ≈ {OBSERVED} \
         points the five-seed reproduction observed are shown for scale.\n\n"
    );
    let sp = match spreads {
        Ok(sp) => sp,
        Err(why) => {
            let _ = writeln!(
                s,
                "No measured spreads: {why}, so no sample size is computed here."
            );
            return s;
        }
    };
    let list = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:.2}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let _ = write!(
        s,
        "Spreads from {}: `{OURS}` {} %; `{PAPER}` {} %.\n\n",
        sp.source,
        list(&sp.ours),
        list(&sp.paper)
    );
    let design = PowerOptions::default();
    let sd = pooled_sd(&sp.ours, &sp.paper);
    let mut rows = Vec::new();
    for delta in [DETECT, OBSERVED] {
        let t = sd
            .as_ref()
            .map_err(ToString::to_string)
            .and_then(|&sd| t_test_sample_size(delta, sd, &design).map_err(|e| e.to_string()));
        let sim = simulated_sample_size(
            &sp.ours,
            &sp.paper,
            delta,
            &SimulationOptions {
                design,
                ..SimulationOptions::default()
            },
        );
        rows.push(vec![
            format!("{delta} points"),
            sd.as_ref().map_or("—".into(), |v| format!("{v:.2}")),
            t.map_or_else(
                |e| format!("— ({e})"),
                |t| format!("{} (n = {:.2})", t.seeds, t.n),
            ),
            sim.map_or_else(
                |e| format!("— ({e})"),
                |m| format!("{} (power {:.3})", m.seeds, m.power),
            ),
        ]);
    }
    s += &text_table(
        &[
            "Δ Ro",
            "pooled sd",
            "seeds per recipe, t-test",
            "seeds per recipe, simulated",
        ],
        &rows,
    );
    s
}

/// Runs the study for the workspace at `root`.
///
/// # Errors
/// Usage errors name the option; training, evaluation and writing errors as the
/// reproduction's.
pub fn study(args: &StudyArgs, root: &Path) -> Result<()> {
    let start = Instant::now();
    let mut base = Plan::new(
        &ReproduceArgs {
            quick: args.quick,
            run: args.run.clone(),
            episodes: args.episodes,
            ..ReproduceArgs::default()
        },
        root,
    )?;
    let n = args.seeds.unwrap_or(DEFAULT_SEEDS);
    if !(2..=MAX_SEEDS).contains(&n) {
        return Err(ToolError::Usage(format!(
            "--seeds must be in [2, {MAX_SEEDS}], got {n}"
        )));
    }
    base.sizes.seeds = n;
    if !args.only.is_empty() {
        return train_only(&base, &args.only);
    }
    let full = base.kind == plan::Kind::Full;
    let out = plan::tool_out_dir(
        &base.root,
        args.out.as_deref(),
        full,
        "study-quick",
        "study",
    )?;
    let spreads = spreads(args, &base.root)?;
    aerotrack_cli::cli::writable_dir(&base.checkpoints, "--checkpoints")?;
    let folder = crate::output::folder::begin(&out, "--out", crate::output::folder::Tool::Study)?;
    aerotrack_cli::cli::say(format_args!(
        "cargo xtask study: {OURS}, {PAPER} and {CANDIDATE} × {n} seeds ({}) → {}",
        base.kind.describe(),
        base.show(&out.join(STUDY_PAGE))
    ));
    let (srm, _) = stages::stage_srm(&base)?;
    let recipes = [
        recipe(OURS).ok_or_else(|| missing(OURS))?,
        recipe(PAPER).ok_or_else(|| missing(PAPER))?,
        recipe(CANDIDATE).ok_or_else(|| missing(CANDIDATE))?,
    ];
    let train_start = Instant::now();
    let families: Vec<Vec<PpoOutcome>> = stages::stage_families(&base, &srm, &recipes)?
        .into_iter()
        .map(|(agents, detail)| {
            aerotrack_cli::cli::say(format_args!("{detail}"));
            agents
        })
        .collect();
    let train_secs = train_start.elapsed().as_secs_f64();
    let refs: Vec<&[PpoOutcome]> = families.iter().map(Vec::as_slice).collect();
    let (runs, _) = stages::stage_eval(&base, &refs)?;
    let analyses = runs
        .iter()
        .map(|f| f.iter().map(Analysis::new).collect::<Result<Vec<_>>>())
        .collect::<Result<Vec<_>>>()?;
    let confirmation = recovery::confirm(
        &base,
        &srm,
        &recipes[2],
        &[(OURS, &families[0]), (CANDIDATE, &families[2])],
    )?;
    let study = Study {
        plan: &base,
        families: &families,
        analyses: &analyses,
        runs: &runs,
        confirmation: &confirmation,
        spreads: &spreads,
        train_secs,
        total: start.elapsed().as_secs_f64(),
    };
    write_page(folder.path(), &study)?;
    crate::output::folder::commit(folder, &out)?;
    aerotrack_cli::cli::say(format_args!(
        "study: {} agents → {}",
        3 * n + recovery::CONFIRM_SEEDS.min(n),
        base.show(&out.join(STUDY_PAGE))
    ));
    Ok(())
}

/// `--only`: the SRM, then each listed agent, trained, resumed or reused; no page.
fn train_only(base: &Plan, only: &[String]) -> Result<()> {
    let mut jobs = Vec::new();
    for item in only.iter().filter(|i| i.as_str() != "srm") {
        let bad = || {
            let names: Vec<&str> = aerotrack_registry::recipes::RECIPES
                .iter()
                .map(|r| r.name)
                .collect();
            ToolError::Usage(format!(
                "--only: expected `srm` or RECIPE:SEED with RECIPE one of {}, got `{item}`",
                names.join(", ")
            ))
        };
        let (r, seed) = item.split_once(':').ok_or_else(bad)?;
        let seed: u64 = seed.parse().map_err(|_| bad())?;
        jobs.push((recipe(r).ok_or_else(bad)?, seed));
    }
    aerotrack_cli::cli::writable_dir(&base.checkpoints, "--checkpoints")?;
    let (srm, _) = stages::stage_srm(base)?;
    println!("study srm {}", srm.dir.display());
    for (r, seed) in jobs {
        let (a, _) = stages::stage_ppo(base, &srm, &r, seed)?;
        println!(
            "study agent {} {} {} {}",
            a.recipe,
            a.seed,
            match a.provenance {
                Provenance::Trained => "trained".to_string(),
                Provenance::Resumed(k) => format!("resumed:{k}"),
                Provenance::Reused => "reused".to_string(),
            },
            a.dir.display()
        );
    }
    Ok(())
}

fn missing(r: &str) -> ToolError {
    ToolError::Inconsistent(format!("the recipe {r} is not in the registry"))
}

/// What the page is written from.
struct Study<'a> {
    plan: &'a Plan,
    families: &'a [Vec<PpoOutcome>],
    analyses: &'a [Vec<Analysis>],
    runs: &'a [Vec<stages::Runs>],
    confirmation: &'a recovery::Confirmation,
    spreads: &'a std::result::Result<Spreads, String>,
    train_secs: f64,
    total: f64,
}

/// The provenance record of the page and its CSV.
fn record(st: &Study) -> crate::provenance::Record {
    // the confirmation's fresh agents are the candidate's, on the seeds after the study's
    let agents: Vec<(&str, Vec<u64>)> = st
        .families
        .iter()
        .filter_map(|f| {
            let r = f.first()?.recipe;
            let fresh = st.confirmation.fresh.iter().filter(|a| a.recipe == r);
            Some((r, f.iter().chain(fresh).map(|a| a.seed).collect()))
        })
        .collect();
    crate::provenance::Record::now(
        "study",
        st.plan.kind.key(),
        st.plan.world.hash(),
        crate::provenance::agents_field(&agents),
    )
}

/// The per-agent table and CSV.
fn per_agent(st: &Study) -> (String, String) {
    let tail = st
        .analyses
        .iter()
        .flatten()
        .next()
        .map_or(100, |a| a.iq[0].tail_steps);
    let mut csv = format!("recipe,training_seed,cle_deg,ro_pct,outfov_runs,p_last{tail}\n");
    let mut rows = Vec::new();
    for (agents, analyses) in st.families.iter().zip(st.analyses) {
        for (a, an) in agents.iter().zip(analyses) {
            let f = AgentFigures::of(an);
            let _ = writeln!(
                csv,
                "{},{},{:.6},{:.6},{},{:.6}",
                a.recipe, a.seed, f.cle_deg, f.ro, f.out_fov, f.p_tail
            );
            rows.push(vec![
                format!("`{}`", a.recipe),
                a.seed.to_string(),
                format!("{:.4}", f.cle_deg),
                format!("{:.2}", f.ro),
                f.out_fov.to_string(),
                format!("{:.3}", f.p_tail),
                stages::provenance_text(&a.provenance),
            ]);
        }
    }
    let table = text_table(
        &[
            "recipe",
            "training seed",
            "CLE °",
            "Ro total %",
            "outFoV runs",
            &format!("p̄ last {tail} frames"),
            "this run",
        ],
        &rows,
    );
    (table, csv)
}

/// Per recipe and baseline, the seeds whose agent beats the baseline (lower mean CLE, lower
/// total Ro).
fn counts(st: &Study) -> String {
    let mut rows = Vec::new();
    for b in BASELINES {
        let mut row = vec![format!("`{b}`")];
        for analyses in st.analyses {
            let Some(i) = analyses
                .first()
                .and_then(|a| a.names.iter().position(|n| n == b))
            else {
                row.extend(["—".to_string(), "—".to_string()]);
                continue;
            };
            let base = &analyses[0];
            let bc: Vec<f64> = base.cle_deg_means(b).into_iter().flatten().collect();
            let bcle = bc.iter().sum::<f64>() / bc.len().max(1) as f64;
            let bro = base.ro[i].total.ro_pct.unwrap_or(f64::NAN);
            let figs: Vec<AgentFigures> = analyses.iter().map(AgentFigures::of).collect();
            let n = figs.len();
            let cle = figs.iter().filter(|f| f.cle_deg < bcle).count();
            let ro = figs.iter().filter(|f| f.ro < bro).count();
            row.extend([format!("{cle} of {n}"), format!("{ro} of {n}")]);
        }
        rows.push(row);
    }
    let mut head = vec!["baseline".to_string()];
    for f in st.families {
        let r = f.first().map_or("—", |a| a.recipe);
        head.push(format!("`{r}` seeds better, CLE"));
        head.push(format!("`{r}` seeds better, Ro"));
    }
    let head: Vec<&str> = head.iter().map(String::as_str).collect();
    text_table(&head, &rows)
}

/// The cost section.
fn cost(st: &Study) -> String {
    let agents: Vec<&PpoOutcome> = st
        .families
        .iter()
        .flatten()
        .chain(&st.confirmation.fresh)
        .collect();
    let trained: Vec<&&PpoOutcome> = agents
        .iter()
        .filter(|a| a.provenance != Provenance::Reused)
        .collect();
    let this_run = if trained.is_empty() {
        // (a sum over no agents is -0.0 in Rust: say it in words instead)
        "none was trained or resumed in the run that wrote it and all".to_string()
    } else {
        let secs: f64 = trained.iter().map(|a| a.seconds).sum();
        format!(
            "{} were trained or resumed in the run that wrote it ({secs:.0} s of training \
             in all, {:.0} s per agent, side by side on {} threads) and {}",
            trained.len(),
            secs / trained.len() as f64,
            st.plan.threads,
            agents.len() - trained.len(),
        )
    };
    format!(
        "On the machine that wrote this page (the only part of it that depends on the \
         machine): of the {} agents (the confirmation's among them), {this_run} \
         reused from matching checkpoints (their training time is not recorded in the \
         checkpoint). The training stage took {:.0} s, the whole run {:.0} s.\n",
        agents.len(),
        st.train_secs,
        st.total
    )
}

fn write_page(out: &Path, st: &Study) -> Result<()> {
    let dir = out.join(STUDY_DIR);
    std::fs::create_dir_all(&dir).map_err(|e| aerotrack_registry::error::io(&dir, e))?;
    let record = record(st);
    let mut page = head(st, &record);
    let (table, csv) = per_agent(st);
    page += &table;
    let _ = write!(
        page,
        "\n## Agent-level comparisons\n\nEach recipe's agents are a matrix of agents × \
         scenarios; each interval a 95 % percentile interval of {} bootstrap replicates \
         resampling the agents jointly over the scenarios; a baseline is one row.\n\n",
        aerotrack_stats::agents::BOOTSTRAP_REPLICATES
    );
    if let [ours, paper, candidate] = st.analyses {
        page += &crate::pages::agents::comparisons((OURS, ours), (PAPER, paper), &BASELINES);
        page += "\n";
        page += &crate::pages::agents::comparisons(
            (CANDIDATE, candidate),
            (OURS, ours),
            &["predictive"],
        );
    }
    page += "\n## Per-seed counts\n\nThe seeds whose agent does better than each baseline \
             (a lower mean CLE; a lower total Ro).\n\n";
    page += &counts(st);
    let (recovery_text, cuts_csv) = recovery_sections(st);
    page += &recovery_text;
    page += "\n## Cost\n\n";
    page += &cost(st);
    write_atomic(
        &out.join(STUDY_CSV),
        format!("{}\n{csv}", record.csv_line()).as_bytes(),
    )?;
    write_atomic(
        &out.join(STUDY_CUTS_CSV),
        format!(
            "{}\n{}\n{cuts_csv}",
            record.csv_line(),
            recovery::BEHAVIOUR_HEADER
        )
        .as_bytes(),
    )?;
    write_atomic(&out.join(STUDY_PAGE), page.as_bytes())?;
    Ok(())
}

/// The page's title, record, design and the per-agent table's heading.
fn head(st: &Study, record: &crate::provenance::Record) -> String {
    let plan = st.plan;
    let n = plan.sizes.seeds;
    format!(
        "# The many-seed study: `{OURS}`, `{PAPER}` and `{CANDIDATE}` over {n} training seeds\n\n{}\n\
         Written by `cargo xtask study` ({}, root seed {}): {n} agents of each recipe \
         (training seeds {}–{}) of {} episodes, each checkpoint chosen on held-out \
         validation episodes as in the reproduction (whose five seeds are the first five \
         here), every agent run through the paper's protocols beside the baselines on the \
         same episodes ({} per stability scenario, {} robustness runs). `{CANDIDATE}` is the \
         recipe chosen for recovery (`docs/MODEL.md` §6, \"The recovering agent\": a warm \
         start from `predictive`'s demonstrations and a filter's line of sight among its \
         inputs, two departures from the paper beside ours' own, the parts of the first \
         recovering recipe its ablations kept); it is \
         confirmed below on seeds and cuts it was not chosen on.\n\n\
         ## Power calculation\n\n{}\n## Per agent\n\n\
         CLE: the mean CLE in degrees over the stability scenarios; Ro: the robustness \
         protocol's total; p̄: the mean p̄ of the stability episodes over their last frames \
         ([{STUDY_CSV}]({STUDY_CSV})).\n\n",
        record.header(),
        plan.kind.describe(),
        plan.seed,
        plan.seed,
        plan.seed + u64::from(n) - 1,
        plan.sizes.train.episodes,
        plan.sizes.eval.stability_episodes,
        plan.sizes.eval.robustness_runs,
        power_section(st.spreads),
    )
}

/// The recovering agent's sections: its targets per recipe, the precision beside the
/// baselines with the agent's actuator, the behaviour around the cut per seed and the
/// confirmation; and the rows of [`STUDY_CUTS_CSV`].
fn recovery_sections(st: &Study) -> (String, String) {
    let names: Vec<&str> = st
        .families
        .iter()
        .map(|f| f.first().map_or("—", |a| a.recipe))
        .collect();
    let mut s = format!(
        "\n## The recovering agent's targets\n\nPer recipe over its {} seeds, the targets \
         `docs/MODEL.md` §6 states for an agent that finds the vehicle again: the IQM of the \
         per-seed total Ro, the share of seeds that recover, the Ro of the runs out of view \
         when the signal returns pooled over the seeds, each stability scenario's IQM CLE \
         over `predictive`'s (the same sensor and action levels), p̄ on every seed, and the \
         training time per agent.\n\n",
        st.plan.sizes.seeds
    );
    s += &recovery::targets_section(&names, st.families, st.analyses);
    s += "\nThe CLE beside the baselines with the agent's actuator (first seed's episodes for \
          the baselines), in degrees and in pixels:\n\n";
    s += &recovery::precision_section(&names, st.analyses);
    s += &format!(
        "\n## During and after the cut, per seed\n\nEach agent over its robustness runs: its \
         mean zoom during the cut and at the return, how far it turns in the cut (pan and \
         tilt), its CLE at the return, how many of the runs out of view at the return it \
         finds again, and the frames from the return to the first frame with the vehicle \
         detected within a quarter of the image of its centre ([{STUDY_CUTS_CSV}]({STUDY_CUTS_CSV})).\n\n"
    );
    let (table, mut csv) =
        recovery::behaviour_section(st.plan, st.families, st.runs, &[OURS, CANDIDATE]);
    s += &table;
    s += "\n## Confirmation\n\n";
    let (conf, conf_csv) = recovery::confirmation_section(st.confirmation, st.plan.sizes.seeds);
    s += &conf;
    csv += &conf_csv;
    (s, csv)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spreads_are_each_agents_mean_ro_and_missing_columns_are_named() {
        let csv = "# provenance: x\nrecipe,training_seed,controller,run,ro_pct\n\
                   ours,0,ppo,0,10.0\nours,0,ppo,1,30.0\nours,1,ppo,0,50.0\nours,1,pid,0,0.0\n\
                   paper,0,ppo,0,1.0\n";
        assert_eq!(spreads_of_csv(csv, OURS).unwrap(), vec![20.0, 50.0]);
        assert!(
            spreads_of_csv(csv, PAPER)
                .unwrap_err()
                .contains("at least 2")
        );
        let old = "controller,run,seed,ro_pct\nppo,0,1,0.0\n";
        assert!(
            spreads_of_csv(old, OURS)
                .unwrap_err()
                .contains("training_seed")
        );
    }

    #[test]
    fn the_power_section_gives_both_methods_or_says_why_not() {
        let sp = Ok(Spreads {
            ours: vec![7.7, 20.7, 31.6, 40.0, 54.0],
            paper: vec![0.55, 15.0, 39.0, 70.0, 92.6],
            source: "a test".into(),
        });
        let s = power_section(&sp);
        assert!(s.contains("25 points") && s.contains("17 points"), "{s}");
        assert!(s.contains("(n = ") && s.contains("(power "), "{s}");
        let none = power_section(&Err("`x` is absent".into()));
        assert!(none.contains("`x` is absent") && !none.contains("(n = "));
    }
}
