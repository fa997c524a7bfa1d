//! Every agent on record: the per-episode, per-run and per-frame-mean files of a run hold
//! the rows of every PPO agent (each recipe, each training seed), then the baselines', with
//! a `recipe` and a `training_seed` column (both empty for a baseline); each file opens with
//! its provenance record. The learning curves of every agent are one more file, in windows
//! of [`CURVE_WINDOW`] episodes (`crate::names::LEARNING_CURVES`).

use std::fmt::Write as _;

use aerotrack_eval::csv::{episodes_csv, image_quality_csv, robustness_runs_csv};
use aerotrack_registry::error::{Result, io};

use crate::analysis::Outcome;
use crate::analysis::claims::Analysis;
use crate::provenance::{Record, agents_field};
use crate::stages::{PpoOutcome, Runs};

/// Training episodes per point of the learning-curves file.
pub const CURVE_WINDOW: usize = 100;

/// The run's record for a file about `agents` (each recipe's training seeds).
pub(crate) fn record(o: &Outcome, agents: &[&PpoOutcome]) -> Record {
    let mut by_recipe: Vec<(&str, Vec<u64>)> = Vec::new();
    for a in agents {
        match by_recipe.iter_mut().find(|(r, _)| *r == a.recipe) {
            Some((_, s)) => s.push(a.seed),
            None => by_recipe.push((a.recipe, vec![a.seed])),
        }
    }
    Record::now(
        "reproduce",
        o.plan.kind.key(),
        o.plan.world.hash(),
        agents_field(&by_recipe),
    )
}

/// Every agent of the run: ours' seeds, then the paper's training's.
pub(crate) fn every_agent<'a>(o: &'a Outcome) -> Vec<&'a PpoOutcome> {
    o.agents.iter().chain(&o.paper.agents).collect()
}

/// The first agent alone (the per-frame samples and the first training log).
pub(crate) fn first_agent<'a>(o: &'a Outcome) -> Vec<&'a PpoOutcome> {
    vec![o.ppo()]
}

/// Appends `csv`'s rows to `out`, each led by the recipe and the training seed (empty for a
/// baseline), and its header once when `out` is still empty.
fn splice(out: &mut String, csv: &str, recipe: &str, seed: Option<u64>) {
    let mut lines = csv.lines();
    let head = lines.next().unwrap_or_default();
    if out.is_empty() {
        let _ = writeln!(out, "recipe,training_seed,{head}");
    }
    let seed = seed.map_or(String::new(), |s| s.to_string());
    for l in lines {
        let _ = writeln!(out, "{recipe},{seed},{l}");
    }
}

/// One agent's controller in one seed's runs: ours' `ppo` per seed (and the first seed's
/// `ppo-final`), then the paper's training's `ppo` per seed.
struct Unit<'a> {
    recipe: &'a str,
    seed: u64,
    runs: &'a Runs,
    analysis: &'a Analysis,
    index: usize,
}

fn units<'a>(o: &'a Outcome) -> Vec<Unit<'a>> {
    let mut v = Vec::new();
    let final_at = o.runs().names.iter().position(|n| n == "ppo-final");
    let families = [
        (&o.agents, &o.seed_runs, &o.per_seed),
        (&o.paper.agents, &o.paper.seed_runs, &o.paper.per_seed),
    ];
    for (f, (agents, runs, analyses)) in families.into_iter().enumerate() {
        for (k, a) in agents.iter().enumerate() {
            let unit = |index| Unit {
                recipe: a.recipe,
                seed: a.seed,
                runs: &runs[k],
                analysis: &analyses[k],
                index,
            };
            v.push(unit(0));
            if let (0, 0, Some(i)) = (f, k, final_at) {
                v.push(unit(i));
            }
        }
    }
    v
}

/// The indices of the baselines in the first seed's runs (everything not an agent).
fn baselines(o: &Outcome) -> Vec<usize> {
    o.runs()
        .names
        .iter()
        .enumerate()
        .filter(|(_, n)| !n.starts_with("ppo"))
        .map(|(i, _)| i)
        .collect()
}

/// A file of every agent's rows, then every baseline's, from `rows_of` (one controller of
/// one seed's runs and analysis), led by the run's record.
fn every_row(o: &Outcome, rows_of: impl Fn(&Runs, &Analysis, usize) -> String) -> String {
    let mut out = String::new();
    for u in units(o) {
        splice(
            &mut out,
            &rows_of(u.runs, u.analysis, u.index),
            u.recipe,
            Some(u.seed),
        );
    }
    for i in baselines(o) {
        splice(&mut out, &rows_of(o.runs(), &o.per_seed[0], i), "", None);
    }
    format!("{}\n{out}", record(o, &every_agent(o)).csv_line())
}

/// `stability_episodes.csv`: every stability episode of every agent and baseline.
pub(crate) fn stability_csv(o: &Outcome) -> String {
    every_row(o, |r, _, i| episodes_csv(&r.stability[i]))
}

/// `robustness_runs.csv`: every robustness run of every agent and baseline.
pub(crate) fn robustness_csv(o: &Outcome) -> String {
    every_row(o, |_, a, i| {
        robustness_runs_csv(std::slice::from_ref(&a.ro[i]))
    })
}

/// `image_quality.csv`: every agent's and baseline's mean p̄ per frame.
pub(crate) fn image_quality_file(o: &Outcome) -> String {
    every_row(o, |_, a, i| {
        image_quality_csv(std::slice::from_ref(&a.iq[i]))
    })
}

/// The mean of the `column` of a training log's rows `rows` (NaN-free rows only).
fn window_mean(rows: &[Vec<&str>], column: usize) -> Option<f64> {
    let v: Vec<f64> = rows
        .iter()
        .filter_map(|r| r.get(column).and_then(|x| x.parse::<f64>().ok()))
        .filter(|x| x.is_finite())
        .collect();
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

/// `ppo_learning_curves.csv`: every agent's training log in windows of [`CURVE_WINDOW`]
/// episodes (in the order the episodes finished): the mean return, p̄, share of frames in
/// view and share of r_sum stops.
pub(crate) fn learning_curves_csv(o: &Outcome) -> Result<String> {
    let mut out = String::from(
        "recipe,training_seed,episodes,mean_return,mean_p,visible_share,rsum_stop_share\n",
    );
    for a in every_agent(o) {
        let path = a.dir.join(aerotrack_ppo::checkpoint::CSV);
        let text = String::from_utf8_lossy(&read_checkpoint_file(&path)?).into_owned();
        let mut lines = text.lines();
        let head: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
        let col = |name: &str| head.iter().position(|h| *h == name).unwrap_or(usize::MAX);
        let (ret, p, vis, stop) = (
            col("return"),
            col("mean_p"),
            col("visible"),
            col("rsum_stop"),
        );
        let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
        for (w, chunk) in rows.chunks(CURVE_WINDOW).enumerate() {
            let f = |c| window_mean(chunk, c).map_or("NaN".into(), |x| format!("{x:.6}"));
            let _ = writeln!(
                out,
                "{},{},{},{},{},{},{}",
                a.recipe,
                a.seed,
                w * CURVE_WINDOW + chunk.len(),
                f(ret),
                f(p),
                f(vis),
                f(stop)
            );
        }
    }
    Ok(format!("{}\n{out}", record(o, &every_agent(o)).csv_line()))
}

/// The bytes of a file of a checkpoint or SRM folder (through its pointer, its hash
/// checked: `aerotrack_files::resolve`).
pub(crate) fn read_checkpoint_file(from: &std::path::Path) -> Result<Vec<u8>> {
    let (dir, name) = match (from.parent(), from.file_name()) {
        (Some(d), Some(n)) => (d, n.to_string_lossy()),
        _ => return Err(io(from, std::io::Error::other("not a file path"))),
    };
    aerotrack_files::resolve(dir)
        .and_then(|r| r.read(&name))
        .map_err(|e| io(from, e))
}

/// A copied CSV file of the first agent (its training log) or of the SRM, led by the
/// run's record for `agents`.
pub(crate) fn labelled_copy(o: &Outcome, agents: &[&PpoOutcome], text: &str) -> String {
    format!("{}\n{text}", record(o, agents).csv_line())
}
