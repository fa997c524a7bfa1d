//! The claims map, `cargo xtask sweep`: the paper's claims judged over the unknowns of its
//! world — the field of view (K ∈ {8, the calibrated value; 6; 10; 20}, each with the
//! recognition and detection thresholds and the exposure rescaled as in the calibration, so
//! C1 holds), the UAV following the vehicle or hovering, and the length of the signal cut
//! ({5, 10, 20, 40, 80, 160} steps, starting at a random frame of each run). The agent is
//! trained again in every world (one seed, the reproduction's first); the cut length needs no
//! retraining. Writes `docs/results/SWEEP.md`, one heat map per claim and `summary.csv`
//! under `docs/results/sweep/`; the reproduction's page reads that CSV for its "claims map"
//! section.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use aerotrack_eval::ControllerFactory;
use aerotrack_sim::dynamics::UavMode;
use aerotrack_sim::geometry::Intrinsics;
use aerotrack_sim::{Env, SignalCut, SimConfig, World};
use rayon::prelude::*;

use crate::analysis::claims::{
    Analysis, COUNT_TOL_PCT, FIG4_RATIO, Level, P_REL_TOL, PAPER_P_PID_END, RO_EQUAL, zoom_level,
};
use crate::names::{SUMMARY, SWEEP_DIR, SWEEP_PAGE};
use crate::pages::map::*;
use crate::plan::{self, Plan, ReproduceArgs, recipe_or_err};
use crate::stages::{self, Provenance, stage_eval, stage_ppo, stage_srm};
use aerotrack_registry as registry;
use aerotrack_registry::error::{Result, ToolError, io, write_atomic};

/// The fields of view of the map (K in tan(hfov/2) = K/z); the first is the calibrated one.
pub const KS: [f64; 4] = [8.0, 6.0, 10.0, 20.0];
/// The UAV's modes.
pub const MODES: [UavMode; 2] = [UavMode::Follow, UavMode::Hover];
/// The signal cut's lengths (steps).
pub const CUTS: [u32; 6] = [5, 10, 20, 40, 80, 160];
/// A cut starts at a frame drawn uniformly from [`CUT_FIRST`, 400 − length − [`CUT_TAIL`]].
pub const CUT_FIRST: u32 = 60;
/// Frames left after the longest cut, so that every run has frames to measure Ro on.
pub const CUT_TAIL: u32 = 40;
/// The controllers the robustness claims compare the agent with.
pub const RIVALS: [&str; 4] = ["pid", "pid-reset", "pid-corner", "predictive"];

/// The options of `cargo xtask sweep`.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct SweepArgs {
    /// The same map at the reproduction's `--quick` sizes (written under target/, never
    /// docs/results).
    #[arg(long)]
    pub quick: bool,
    /// Results directory (default docs/results; target/aerotrack/sweep-quick with --quick).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Checkpoint reuse and the evaluation's threads.
    #[command(flatten)]
    pub run: aerotrack_cli::options::RunOptions,
}

/// One world of the map.
#[derive(Clone, Debug)]
pub struct Cell {
    /// Its K.
    pub k: f64,
    /// Its UAV mode.
    pub mode: UavMode,
    /// The world.
    pub world: World,
}

impl Cell {
    /// `K 8, follow`.
    pub fn label(&self) -> String {
        format!("K {}, {}", self.k, mode_name(self.mode))
    }
}

fn mode_name(m: UavMode) -> &'static str {
    match m {
        UavMode::Follow => "follow",
        UavMode::Hover => "hover",
    }
}

/// The paper's world with field-of-view constant `k` and UAV mode `mode`: the teacher's and
/// the detector's N50 scaled by 8/k and the exposure by k/8 from the calibrated values, as
/// the calibration did (docs/MODEL.md §1, C5), so the vehicle's size against the thresholds,
/// and so C1, stay as they are.
///
/// # Errors
/// A `k` the camera refuses.
pub fn world(k: f64, mode: UavMode) -> Result<World> {
    let d = SimConfig::default();
    let c = d.camera;
    let camera = Intrinsics::new(c.width(), c.height(), c.zoom_min(), c.zoom_max(), k)
        .map_err(|e| ToolError::Usage(format!("K = {k}: {e}")))?;
    let scale = c.k() / k;
    Ok(World::paper().with_base(|b| {
        b.camera = camera;
        b.teacher.n50 = d.teacher.n50 * scale;
        b.sensor.detect_n50 = d.sensor.detect_n50 * scale;
        b.teacher.exposure_s = d.teacher.exposure_s / scale;
        b.uav.mode = mode;
    })?)
}

/// Outcome of the runs of one controller at one cut length.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CutStats {
    /// Runs.
    pub runs: usize,
    /// Runs with the vehicle out of view when the signal returns.
    pub out_fov: usize,
    /// Mean Ro (% of the frames after the return with the vehicle out of view).
    pub ro_pct: f64,
}

/// One world's results.
pub struct CellResult {
    /// The world.
    pub cell: Cell,
    /// The analysis of the paper's protocols (cut [100, 120)).
    pub analysis: Analysis,
    /// Per cut length, per controller (ppo, then [`RIVALS`]).
    pub cuts: Vec<(u32, Vec<(String, CutStats)>)>,
    /// Whether the agent was trained in this run or reused.
    pub provenance: Provenance,
}

/// Runs the map for the workspace at `root`.
///
/// # Errors
/// Usage errors name the option; training, evaluation and writing errors as the
/// reproduction's.
pub fn sweep(args: &SweepArgs, root: &Path) -> Result<()> {
    let start = Instant::now();
    let base_args = ReproduceArgs {
        quick: args.quick,
        run: args.run.clone(),
        seeds: Some(1),
        ..ReproduceArgs::default()
    };
    let base = Plan::new(&base_args, root)?;
    let out = plan::tool_out_dir(
        &base.root,
        args.out.as_deref(),
        !args.quick,
        "sweep-quick",
        "map",
    )?;
    // before any work: the checkpoints writable (exit 2 naming the option), the results
    // folder locked and staged (replaced as a whole at the end)
    aerotrack_cli::cli::writable_dir(&base.checkpoints, "--checkpoints")?;
    let folder = crate::output::folder::begin(&out, "--out", crate::output::folder::Tool::Sweep)?;
    let mut results = Vec::new();
    let cells: Vec<Cell> = MODES
        .iter()
        .flat_map(|&mode| KS.iter().map(move |&k| (k, mode)))
        .map(|(k, mode)| {
            Ok(Cell {
                k,
                mode,
                world: world(k, mode)?,
            })
        })
        .collect::<Result<_>>()?;
    let mut timings = Vec::new();
    for (i, cell) in cells.into_iter().enumerate() {
        let t0 = Instant::now();
        aerotrack_cli::cli::say(format_args!(
            "[{}/{}] {} ...",
            i + 1,
            KS.len() * MODES.len(),
            cell.label()
        ));
        let plan = plan::plan_in_world(&base, cell.world.clone());
        let result = run_cell(&plan, cell)?;
        let secs = t0.elapsed().as_secs_f64();
        aerotrack_cli::cli::say(format_args!(
            "[{}/{}] {}: done ({secs:.1} s)",
            i + 1,
            KS.len() * MODES.len(),
            result.cell.label()
        ));
        let how = stages::provenance_text(&result.provenance);
        timings.push((result.cell.label(), secs, how));
        results.push(result);
    }
    let verdicts = verdicts(&results);
    write_map(
        folder.path(),
        &base,
        &results,
        &verdicts,
        &timings,
        start.elapsed().as_secs_f64(),
    )?;
    crate::output::folder::commit(folder, &out)?;
    aerotrack_cli::cli::say(format_args!(
        "claims map: {} cells × {} cut lengths → {} (total {:.1} s)",
        results.len(),
        CUTS.len(),
        base.show(&out.join(SWEEP_PAGE)),
        start.elapsed().as_secs_f64()
    ));
    Ok(())
}

fn run_cell(plan: &Plan, cell: Cell) -> Result<CellResult> {
    let (analysis, agent, provenance) =
        train_and_analyse(plan, aerotrack_registry::recipes::PAPER)?;
    let mut factories: Vec<(String, Box<ControllerFactory<'static>>)> = Vec::new();
    factories.push((
        "ppo".into(),
        registry::agent_factory(&agent, &plan.world, false, "ppo")?,
    ));
    for name in RIVALS {
        factories.push((
            name.to_string(),
            registry::controller_factory(name, &plan.world, false)?,
        ));
    }
    let runs = plan.sizes.eval.robustness_runs;
    let scenario = plan.world.scenario("robustness")?.clone();
    let base_cfg = plan.world.config("robustness")?;
    let steps = plan.sizes.eval.steps;
    let mut cuts = Vec::new();
    for &length in &CUTS {
        let mut per = Vec::new();
        for (name, factory) in &factories {
            let outcomes: Vec<(bool, f64)> = (0..runs)
                .into_par_iter()
                .map(|r| -> Result<(bool, f64)> {
                    let first = cut_start(plan.seed, length, r, steps);
                    let mut cfg = base_cfg.get().clone();
                    cfg.signal_cut = Some(SignalCut {
                        start_step: first,
                        end_step: first + length,
                    });
                    let cfg = cfg.validate()?;
                    let mut controller = factory(cfg.get()).map_err(ToolError::Inconsistent)?;
                    let mut env = Env::new(&cfg);
                    let seed = scenario.episode_seed(plan.seed, u64::from(r));
                    let visible: Vec<bool> = env
                        .episode(controller.as_mut(), seed, steps)
                        .map(|f| f.info.visible)
                        .collect();
                    let back = (first + length) as usize;
                    let after = &visible[back + 1..];
                    let lost = after.iter().filter(|v| !**v).count();
                    Ok((
                        !visible[back],
                        100.0 * lost as f64 / after.len().max(1) as f64,
                    ))
                })
                .collect::<Result<_>>()?;
            let n = outcomes.len();
            per.push((
                name.clone(),
                CutStats {
                    runs: n,
                    out_fov: outcomes.iter().filter(|o| o.0).count(),
                    ro_pct: outcomes.iter().map(|o| o.1).sum::<f64>() / n.max(1) as f64,
                },
            ));
        }
        cuts.push((length, per));
    }
    Ok(CellResult {
        cell,
        analysis,
        cuts,
        provenance,
    })
}

/// The first frame of run `r`'s cut of `length` steps: uniform in [`CUT_FIRST`,
/// steps − length − [`CUT_TAIL`]], from the seed's sub-stream `signal-cut`, then the length,
/// then the run ([`aerotrack_sim::seed::derive_seed`], as every other stream of a run).
pub fn cut_start(seed: u64, length: u32, run: u32, steps: u32) -> u32 {
    use aerotrack_sim::seed::{derive_seed, name_hash};
    let stream = derive_seed(seed, name_hash("signal-cut"));
    let z = derive_seed(derive_seed(stream, u64::from(length)), u64::from(run));
    let last = steps.saturating_sub(length + CUT_TAIL).max(CUT_FIRST);
    let span = u64::from(last - CUT_FIRST + 1);
    CUT_FIRST + ((u128::from(z) * u128::from(span)) >> 64) as u32
}

fn level_of_outfov(share: f64) -> Level {
    // The paper's PPO row: 44 of 50 outFoV (88 %).
    if (share - 88.0).abs() <= COUNT_TOL_PCT {
        Level::Reproduced
    } else if share > 50.0 {
        Level::Partly
    } else {
        Level::NotReproduced
    }
}

fn level_of_ro(ppo: f64, rival: f64) -> Level {
    if (ppo - rival).abs() < RO_EQUAL {
        Level::Partly
    } else if ppo < rival {
        Level::Reproduced
    } else {
        Level::NotReproduced
    }
}

fn mean_deg(a: &Analysis, name: &str) -> Vec<f64> {
    a.cle_deg_means(name).into_iter().flatten().collect()
}

fn mean(v: &[f64]) -> f64 {
    if v.is_empty() {
        f64::NAN
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

/// Every claim's verdict in every cell.
pub fn verdicts(results: &[CellResult]) -> Vec<Verdict> {
    let mut out = Vec::new();
    for r in results {
        let ppo_deg = mean(&mean_deg(&r.analysis, "ppo"));
        out.push(fig4_verdict(r, ppo_deg));
        out.extend(cut_verdicts(r));
        out.extend(quality_verdicts(r));
        out.push(predictive_verdict(r, ppo_deg));
        out.extend(fact_verdicts(r, ppo_deg));
    }
    out
}

/// Cell `r`'s verdict on `claim` (at cut length `cut`): `level`, resting on `value`, with
/// `other` beside it.
fn verdict_in(
    r: &CellResult,
    claim: &str,
    cut: Option<u32>,
    level: Level,
    value: f64,
    other: f64,
) -> Verdict {
    Verdict {
        claim: claim.to_string(),
        k: r.cell.k,
        mode: mode_name(r.cell.mode).to_string(),
        cut,
        level,
        value,
        other,
    }
}

/// Fig. 4 in degrees: PID's CLE at least [`FIG4_RATIO`] times PPO's (mean `ppo_deg`) in
/// every scenario.
fn fig4_verdict(r: &CellResult, ppo_deg: f64) -> Verdict {
    let a = &r.analysis;
    let ratios: Vec<f64> = a.rows.iter().filter_map(|x| x.ratio_deg).collect();
    let smallest = ratios.iter().copied().fold(f64::INFINITY, f64::min);
    let levels: Vec<Level> = a
        .rows
        .iter()
        .map(|x| match x.ratio_deg {
            Some(q) if q >= FIG4_RATIO => Level::Reproduced,
            Some(q) if q > 1.0 => Level::Partly,
            _ => Level::NotReproduced,
        })
        .collect();
    let fig4 = if levels.iter().all(|l| *l == Level::Reproduced) {
        Level::Reproduced
    } else if levels.iter().any(|l| *l != Level::NotReproduced) {
        Level::Partly
    } else {
        Level::NotReproduced
    };
    verdict_in(r, "fig4_deg", None, fig4, smallest, ppo_deg)
}

/// Per cut length: Table 3's outFoV share of PPO, and PPO's Ro against each of [`RIVALS`].
fn cut_verdicts(r: &CellResult) -> Vec<Verdict> {
    let mut out = Vec::new();
    for (length, per) in &r.cuts {
        let get = |name: &str| per.iter().find(|(n, _)| n == name).map(|(_, s)| *s);
        let (Some(ppo), Some(pid)) = (get("ppo"), get("pid")) else {
            continue;
        };
        let share = |s: CutStats| 100.0 * s.out_fov as f64 / s.runs.max(1) as f64;
        out.push(verdict_in(
            r,
            "table3_outfov",
            Some(*length),
            level_of_outfov(share(ppo)),
            share(ppo),
            share(pid),
        ));
        for rival in RIVALS {
            if let Some(x) = get(rival) {
                out.push(verdict_in(
                    r,
                    &format!("ro_vs_{rival}"),
                    Some(*length),
                    level_of_ro(ppo.ro_pct, x.ro_pct),
                    ppo.ro_pct,
                    x.ro_pct,
                ));
            }
        }
    }
    out
}

/// The image quality claims: PPO's p̄ reached and held, PID's p̄ at the end.
fn quality_verdicts(r: &CellResult) -> Vec<Verdict> {
    let a = &r.analysis;
    let mut out = Vec::new();
    let q = &a.iq[0];
    out.push(verdict_in(
        r,
        "iq_ppo",
        None,
        zoom_level(q),
        q.tail_mean,
        q.step_to_target.map_or(401.0, f64::from),
    ));
    let pid = a.names.iter().position(|n| n == "pid").map(|i| &a.iq[i]);
    if let Some(p) = pid {
        let rel = (p.tail_mean - PAPER_P_PID_END).abs() / PAPER_P_PID_END;
        out.push(verdict_in(
            r,
            "iq_pid",
            None,
            if rel <= P_REL_TOL {
                Level::Reproduced
            } else if rel <= 0.5 {
                Level::Partly
            } else {
                Level::NotReproduced
            },
            p.tail_mean,
            p.at_start,
        ));
    }
    out
}

/// The addition: the predictive baseline's CLE below PPO's (mean `ppo_deg`) in every
/// scenario.
fn predictive_verdict(r: &CellResult, ppo_deg: f64) -> Verdict {
    let a = &r.analysis;
    let pred = mean_deg(a, "predictive");
    let ppo = mean_deg(a, "ppo");
    let worst = pred
        .iter()
        .zip(&ppo)
        .map(|(x, y)| x / y)
        .fold(f64::NEG_INFINITY, f64::max);
    verdict_in(
        r,
        "predictive_vs_ppo",
        None,
        if worst < 1.0 {
            Level::Reproduced
        } else {
            Level::NotReproduced
        },
        worst,
        ppo_deg,
    )
}

/// Facts behind the sentences (no verdict of their own; `Level::Partly` as a placeholder,
/// never counted): the CLE floors and what a held camera does.
fn fact_verdicts(r: &CellResult, ppo_deg: f64) -> Vec<Verdict> {
    let a = &r.analysis;
    let mut out = Vec::new();
    let idx = |n: &str| a.names.iter().position(|x| x == n);
    for (fact, name) in [
        ("fact_cle_pid", "pid"),
        ("fact_cle_quantized", "quantized-truth"),
        ("fact_cle_predictive", "predictive"),
    ] {
        out.push(verdict_in(
            r,
            fact,
            None,
            Level::Partly,
            mean(&mean_deg(a, name)),
            ppo_deg,
        ));
    }
    if let Some(i) = idx("ground-truth-hold") {
        let h = &a.ro[i];
        out.push(verdict_in(
            r,
            "fact_hold_outfov",
            None,
            Level::Partly,
            100.0 * h.out_fov.runs as f64 / h.total.runs.max(1) as f64,
            100.0 * a.ro[0].out_fov.runs as f64 / a.ro[0].total.runs.max(1) as f64,
        ));
    }
    out
}

/// A heat map of one claim: rows the worlds, columns the cut lengths (or one column), each
/// cell coloured by its verdict with its number in it. Plain SVG.
fn heat_map(
    title: &str,
    rows: &[String],
    cols: &[String],
    cells: &[Vec<(Level, String)>],
) -> String {
    let (cw, ch, left, top) = (96.0, 34.0, 120.0, 64.0);
    let w = left + cw * cols.len() as f64 + 20.0;
    let h = top + ch * rows.len() as f64 + 40.0;
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" font-family=\"sans-serif\">\n\
         <rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n\
         <text x=\"10\" y=\"22\" font-size=\"14\">{}</text>\n",
        escape(title)
    );
    for (j, c) in cols.iter().enumerate() {
        let _ = writeln!(
            s,
            "<text x=\"{}\" y=\"{}\" font-size=\"12\" text-anchor=\"middle\">{}</text>",
            left + cw * (j as f64 + 0.5),
            top - 8.0,
            escape(c)
        );
    }
    for (i, r) in rows.iter().enumerate() {
        let y = top + ch * i as f64;
        let _ = writeln!(
            s,
            "<text x=\"{}\" y=\"{}\" font-size=\"12\" text-anchor=\"end\">{}</text>",
            left - 8.0,
            y + ch * 0.6,
            escape(r)
        );
        for (j, (level, text)) in cells[i].iter().enumerate() {
            let fill = match level {
                Level::Reproduced => "#7fc97f",
                Level::Partly => "#fdc086",
                Level::NotReproduced => "#f0027f",
            };
            let x = left + cw * j as f64;
            let _ = writeln!(
                s,
                "<rect x=\"{x}\" y=\"{y}\" width=\"{cw}\" height=\"{ch}\" fill=\"{fill}\" stroke=\"white\"/>\n\
                 <text x=\"{}\" y=\"{}\" font-size=\"11\" text-anchor=\"middle\">{}</text>",
                x + cw * 0.5,
                y + ch * 0.6,
                escape(text)
            );
        }
    }
    let _ = writeln!(
        s,
        "<text x=\"10\" y=\"{}\" font-size=\"11\">green: holds · orange: partly · pink: fails</text>\n</svg>",
        h - 12.0
    );
    s
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// Writes `SWEEP.md` into `out`, and the summary and one heat map per claim under its
/// sweep folder.
fn write_map(
    out: &Path,
    base: &Plan,
    results: &[CellResult],
    verdicts: &[Verdict],
    timings: &[(String, f64, String)],
    total: f64,
) -> Result<()> {
    let dir = out.join(SWEEP_DIR);
    std::fs::create_dir_all(&dir).map_err(|e| io(&dir, e))?;
    // the map trains one agent per world on its default settings, so its base plan reads as
    // a trial (one seed, not the reproduction's five); its settings are `--quick` or not
    let settings = if base.kind == plan::Kind::Quick {
        plan::Kind::Quick.key()
    } else {
        plan::Kind::Full.key()
    };
    let record = crate::provenance::Record::now(
        "sweep",
        settings,
        base.world.hash(),
        crate::provenance::agents_field(&[(aerotrack_registry::recipes::PAPER, vec![base.seed])]),
    );
    write_atomic(
        &dir.join(SUMMARY),
        format!("{}\n{}", record.csv_line(), summary_csv(verdicts)).as_bytes(),
    )?;
    let worlds: Vec<String> = results.iter().map(|r| r.cell.label()).collect();
    let mut page = map_intro(base, &record);
    page += &sentences(verdicts);
    page += "\n## Per claim\n";
    for (key, title, meaning) in CLAIMS {
        page += &claim_section(&dir, &worlds, verdicts, key, title, meaning)?;
    }
    page += &world_table(results);
    page += &cost_table(timings, total);
    write_atomic(&out.join(SWEEP_PAGE), page.as_bytes())?;
    Ok(())
}

/// The page's title and what the map varies, with its rules.
fn map_intro(base: &Plan, record: &crate::provenance::Record) -> String {
    format!(
        "# The claims map\n\n{}\nWritten by `cargo xtask sweep`{}. Each of the paper's claims judged \
         over the unknowns of its world: the field of view (K in tan(hfov/2) = K/z: 8, the \
         value calibrated to the paper's Table 3, and 6, 10 and 20; the recognition and \
         detection thresholds and the exposure rescaled with K as in the calibration, so the \
         recognition probability at the start stays ≈ 0.123), the UAV following the vehicle \
         or hovering where the episode starts, and the signal cut's length ({} steps, starting \
         at a random frame in [{CUT_FIRST}, 400 − length − {CUT_TAIL}] of each run). The agent \
         is trained again in every world ({} episodes, training seed {}, the reproduction's \
         first; the K = 8 follow world is the reproduction's, so its agent is the \
         reproduction's first); the cut length needs no retraining. {} episodes per stability \
         scenario and {} robustness runs per cell. Rules: docs/results/REPRODUCTION.md; the \
         outFoV claim counts the paper's PPO row (88 %) within {COUNT_TOL_PCT} points as \
         holding and a majority as partly; \"more robust\" is a lower mean Ro than the rival's \
         (equal within {RO_EQUAL} points: partly).\n\n## Where each claim holds\n\n",
        record.header(),
        if base.kind == plan::Kind::Quick {
            " with `--quick` (small sizes, not the committed map)"
        } else {
            ""
        },
        CUTS.map(|c| c.to_string()).join(", "),
        base.sizes.train.episodes,
        base.seed,
        base.sizes.eval.stability_episodes,
        base.sizes.eval.robustness_runs,
    )
}

/// The section of claim `key` (`title`; `meaning`: what its numbers are): its heat map,
/// written into `dir`, and its table over the `worlds`; empty when no cell judged it.
fn claim_section(
    dir: &Path,
    worlds: &[String],
    verdicts: &[Verdict],
    key: &str,
    title: &str,
    meaning: &str,
) -> Result<String> {
    let rows: Vec<&Verdict> = verdicts.iter().filter(|v| v.claim == key).collect();
    if rows.is_empty() {
        return Ok(String::new());
    }
    let mut page = String::new();
    let by_cut = rows[0].cut.is_some();
    let cols: Vec<String> = if by_cut {
        CUTS.iter().map(|c| format!("cut {c}")).collect()
    } else {
        vec!["all".into()]
    };
    let cells: Vec<Vec<(Level, String)>> = worlds
        .iter()
        .map(|w| {
            rows.iter()
                .filter(|v| &cell_name(v) == w)
                .map(|v| (v.level, format!("{:.3} / {:.3}", v.value, v.other)))
                .collect()
        })
        .collect();
    let svg = format!("{key}.svg");
    write_atomic(
        &dir.join(&svg),
        heat_map(title, worlds, &cols, &cells).as_bytes(),
    )?;
    let _ = write!(
        page,
        "\n### {title}\n\nEach cell: verdict, then {meaning}.\n\n![{title}]({SWEEP_DIR}/{svg})\n\n| world | {} |\n|---|{}\n",
        cols.join(" | "),
        "---|".repeat(cols.len())
    );
    for (w, row) in worlds.iter().zip(&cells) {
        let _ = writeln!(
            page,
            "| {w} | {} |",
            row.iter()
                .map(|(l, t)| format!("{} {t}", level_key(*l)))
                .collect::<Vec<_>>()
                .join(" | ")
        );
    }
    Ok(page)
}

/// The per-world table: the mean CLEs, p̄ and the paper's protocol's Table 3.
fn world_table(results: &[CellResult]) -> String {
    let mut page = String::new();
    page += "\n## Per world\n\nMean CLE in degrees over the stability scenarios, p̄ over the last 100 frames, and the paper's protocol's Table 3 (cut [100, 120)).\n\n\
             | world | CLE ° ppo | pid | predictive | quantized-truth | ground-truth | p̄ ppo | p̄ pid | outFoV ppo / pid / pid-reset / pid-corner / predictive | Ro total % ppo / pid / pid-reset / pid-corner / predictive |\n|---|---|---|---|---|---|---|---|---|---|\n";
    for r in results {
        let a = &r.analysis;
        let deg = |n: &str| format!("{:.4}", mean(&mean_deg(a, n)));
        let idx = |n: &str| a.names.iter().position(|x| x == n);
        let list = |f: &dyn Fn(usize) -> String| {
            ["ppo", "pid", "pid-reset", "pid-corner", "predictive"]
                .iter()
                .map(|n| idx(n).map_or("—".into(), f))
                .collect::<Vec<_>>()
                .join(" / ")
        };
        let iq = |n: &str| idx(n).map_or("—".into(), |i| format!("{:.3}", a.iq[i].tail_mean));
        let _ = writeln!(
            page,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            r.cell.label(),
            deg("ppo"),
            deg("pid"),
            deg("predictive"),
            deg("quantized-truth"),
            deg("ground-truth"),
            iq("ppo"),
            iq("pid"),
            list(&|i| a.ro[i].out_fov.runs.to_string()),
            list(&|i| a.ro[i]
                .total
                .ro_pct
                .map_or("—".into(), |v| format!("{v:.1}")))
        );
    }
    page
}

/// The wall time per world, and in total.
fn cost_table(timings: &[(String, f64, String)], total: f64) -> String {
    let mut page = String::new();
    page += "\n## Cost\n\nWall time per world (the SRM and the agent, trained or reused from a matching checkpoint, and every evaluation), on the machine that wrote this page (the only part of it that depends on the machine):\n\n| world | agent | seconds |\n|---|---|---|\n";
    for (w, t, how) in timings {
        let _ = writeln!(page, "| {w} | {how} | {t:.0} |");
    }
    let _ = writeln!(page, "| total | | {total:.0} |");
    page
}

/// The SRM and one agent of `recipe` (training seed `plan.seed`) of `plan`'s world,
/// trained or reused, every protocol for it and every baseline, and the analysis; with the
/// agent's selected checkpoint. The claims map's per-world step (with the paper's
/// training).
pub(crate) fn train_and_analyse(
    plan: &Plan,
    recipe: &str,
) -> Result<(Analysis, PathBuf, Provenance)> {
    let recipe = recipe_or_err(recipe)?;
    let (srm, _) = stage_srm(plan)?;
    let (agent, detail) = stage_ppo(plan, &srm, &recipe, plan.seed)?;
    aerotrack_cli::cli::say(format_args!("  {detail}"));
    let (mut runs, _) = stage_eval(plan, &[std::slice::from_ref(&agent)])?;
    let runs = runs
        .pop()
        .and_then(|mut r| r.pop())
        .ok_or_else(|| ToolError::Inconsistent("the evaluation returned no records".into()))?;
    Ok((Analysis::new(&runs)?, agent.selected, agent.provenance))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_worlds_keep_c1_and_change_only_what_they_say() {
        let start_p = |w: &World| {
            let (mut sum, mut n) = (0.0, 0.0);
            for name in aerotrack_sim::STABILITY_SCENARIOS {
                let cfg = w.config(name).unwrap();
                let s = w.scenario(name).unwrap();
                let mut env = Env::new(&cfg);
                for e in 0..29 {
                    env.reset(s.episode_seed(2026, e));
                    sum += env.info().teacher_p;
                    n += 1.0;
                }
            }
            sum / n
        };
        let calibrated = world(8.0, UavMode::Follow).unwrap();
        assert!(calibrated.is_paper(), "K 8, follow is the paper's world");
        let wide = World::load(
            &Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/worlds/wide-fov.toml"),
        )
        .unwrap();
        assert_eq!(
            world(20.0, UavMode::Follow).unwrap().hash(),
            wide.hash(),
            "K 20 is wide-fov"
        );
        for k in KS {
            for mode in MODES {
                let w = world(k, mode).unwrap();
                assert_eq!(w.base().camera.k(), k);
                assert_eq!(w.base().uav.mode, mode);
                let p = start_p(&w);
                assert!(
                    (0.123 * 0.8..=0.123 * 1.2).contains(&p),
                    "K {k} {mode:?}: C1 {p}"
                );
            }
        }
    }

    #[test]
    fn cut_starts_are_in_range_deterministic_and_spread() {
        for length in CUTS {
            let starts: Vec<u32> = (0..200).map(|r| cut_start(0, length, r, 400)).collect();
            assert!(
                starts
                    .iter()
                    .all(|&s| (CUT_FIRST..=400 - length - CUT_TAIL).contains(&s))
            );
            assert_eq!(
                starts,
                (0..200)
                    .map(|r| cut_start(0, length, r, 400))
                    .collect::<Vec<_>>()
            );
            let distinct: std::collections::BTreeSet<u32> = starts.iter().copied().collect();
            assert!(
                distinct.len() > 20.min((400 - length - CUT_TAIL - CUT_FIRST) as usize / 2),
                "{length}: {}",
                distinct.len()
            );
        }
        assert_ne!(cut_start(0, 20, 3, 400), cut_start(1, 20, 3, 400));
    }

    #[test]
    fn the_summary_round_trips_and_reads_as_sentences() {
        let v = |claim: &str, k: f64, cut: Option<u32>, level, value| Verdict {
            claim: claim.into(),
            k,
            mode: "follow".into(),
            cut,
            level,
            value,
            other: 0.5,
        };
        let verdicts = vec![
            v("fig4_deg", 8.0, None, Level::NotReproduced, 0.4),
            v("fig4_deg", 20.0, None, Level::Reproduced, 1.7),
            v("ro_vs_pid", 8.0, Some(20), Level::Reproduced, 2.0),
            v("ro_vs_pid", 8.0, Some(40), Level::NotReproduced, 60.0),
        ];
        let back = parse_summary(&summary_csv(&verdicts)).unwrap();
        assert_eq!(back, verdicts);
        let s = sentences(&back);
        assert!(s.contains("Holds in 1 of 2 worlds"), "{s}");
        assert!(s.contains("It holds in K 20, follow."), "{s}");
        assert!(s.contains("It fails in K 8, follow (cuts 40)."), "{s}");
        assert!(parse_summary("claim,k\nfig4_deg,8").is_err());
        assert!(parse_summary("h\nfig4_deg,8,follow,,sometimes,1,2").is_err());
    }

    #[test]
    fn verdict_rules() {
        assert_eq!(level_of_outfov(88.0), Level::Reproduced);
        assert_eq!(level_of_outfov(70.0), Level::Partly);
        assert_eq!(level_of_outfov(10.0), Level::NotReproduced);
        assert_eq!(level_of_ro(2.0, 80.0), Level::Reproduced);
        assert_eq!(level_of_ro(80.0, 2.0), Level::NotReproduced);
        assert_eq!(level_of_ro(0.0, 0.0), Level::Partly);
    }

    #[test]
    fn the_heat_map_is_an_svg_with_every_cell() {
        let svg = heat_map(
            "a <claim>",
            &["K 8, follow".into(), "K 6, hover".into()],
            &["cut 5".into(), "cut 10".into()],
            &[
                vec![(Level::Reproduced, "1".into()), (Level::Partly, "2".into())],
                vec![
                    (Level::NotReproduced, "3".into()),
                    (Level::Reproduced, "4".into()),
                ],
            ],
        );
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
        assert_eq!(svg.matches("<rect x=").count(), 4);
        assert!(svg.contains("a &lt;claim&gt;"));
    }
}
