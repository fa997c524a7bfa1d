//! The agent-level comparisons of a run, as rliable recommends (Agarwal et al., NeurIPS
//! 2021): the agent (one training seed) is the unit, each recipe's agents a matrix of
//! agents × scenarios; the interquartile mean of each recipe's scores and the probability
//! of improvement of a recipe over the other and over each baseline, each with a 95 %
//! percentile interval of [`aerotrack_stats::agents::BOOTSTRAP_REPLICATES`] replicates that
//! resample the agents jointly over the scenarios. A baseline is one deterministic
//! controller: a matrix of one row, which resampling leaves as it is.

use aerotrack_stats::agents::{
    BootstrapOptions, ScoreMatrix, aggregate_interval, improvement_interval,
};

use crate::analysis::Outcome;
use crate::analysis::claims::Analysis;
use crate::pages::text::{interval_text, text_table};

/// Which score: the mean CLE in degrees per stability scenario, or the total Ro of the
/// robustness protocol; both lower-is-better.
#[derive(Clone, Copy)]
enum Score {
    Cle,
    Ro,
}

fn options() -> BootstrapOptions {
    crate::pages::text::bootstrap()
}

/// Controller `i`'s scores in `a` (one agent's row), `None` when one is missing.
fn row(a: &Analysis, i: usize, score: Score) -> Option<Vec<f64>> {
    match score {
        Score::Cle => a.summaries[i]
            .iter()
            .map(|s| s.cle_deg.map(|c| c.mean))
            .collect(),
        Score::Ro => a.ro[i].total.ro_pct.map(|v| vec![v]),
    }
}

/// A recipe's agents (each seed's `ppo`) as a matrix, or a baseline's one row; negated
/// when `better_high` (the probability of improvement counts the higher as better).
fn matrix(rows: Vec<Option<Vec<f64>>>, negate: bool) -> Option<ScoreMatrix> {
    let rows: Vec<Vec<f64>> = rows
        .into_iter()
        .collect::<Option<Vec<_>>>()?
        .into_iter()
        .map(|r| {
            if negate {
                r.iter().map(|v| -v).collect()
            } else {
                r
            }
        })
        .collect();
    ScoreMatrix::from_agents("scores", &rows).ok()
}

fn agents(per_seed: &[Analysis], score: Score, negate: bool) -> Option<ScoreMatrix> {
    matrix(per_seed.iter().map(|a| row(a, 0, score)).collect(), negate)
}

/// Baseline `name`'s one row, from any agent's analysis `a` (the baselines are evaluated
/// once and shared by every agent).
fn baseline(a: &Analysis, name: &str, score: Score) -> Option<ScoreMatrix> {
    let i = a.names.iter().position(|n| n == name)?;
    matrix(vec![row(a, i, score)], true)
}

/// `0.74 [0.52, 0.92]`, or — when the scores are missing.
fn improvement(x: Option<ScoreMatrix>, y: Option<ScoreMatrix>) -> String {
    match (x, y) {
        (Some(x), Some(y)) => interval_text(improvement_interval(&x, &y, &options()).ok(), 2),
        _ => "—".into(),
    }
}

/// The IQM of a recipe's scores over agents and scenarios, with its interval.
fn iqm_text(per_seed: &[Analysis], score: Score, digits: usize) -> String {
    let m = agents(per_seed, score, false);
    interval_text(
        m.and_then(|m| {
            aggregate_interval(&m, aerotrack_stats::agents::Aggregate::Iqm, &options()).ok()
        }),
        digits,
    )
}

/// The section: the recipes' IQMs, then the probability that each recipe's agents do better
/// than the other recipe's and than each baseline, in CLE and in Ro.
pub(crate) fn section(o: &Outcome, baselines: &[&str]) -> String {
    let (ours, paper) = (&o.per_seed, &o.paper.per_seed);
    let mut s = format!(
        "The agent (one training seed) is the unit: each recipe's {} agents are a matrix of \
         agents × scenarios (CLE: the mean CLE in degrees in each of the 7 stability \
         scenarios; Ro: the robustness protocol's total). Each interval is a 95 % percentile \
         interval of {} bootstrap replicates that resample the agents jointly, an agent's \
         scores kept together over the scenarios (Agarwal et al., NeurIPS 2021, with joint \
         instead of per-scenario resampling: the same agents play every scenario). A \
         baseline is one deterministic controller, its scores a single row. The frame- and \
         episode-level tests above (Wilcoxon, Cliff's δ, Scott-Knott ESD) are context: they \
         treat the episodes of one agent as the sample.\n\n",
        ours.len(),
        aerotrack_stats::agents::BOOTSTRAP_REPLICATES
    );
    s += &comparisons(
        (o.agents[0].recipe, ours),
        (o.paper.recipe, paper),
        baselines,
    );
    s
}

/// The tables of [`section`] for two recipes' agents `x` and `y` (each its name and its
/// agents' analyses, `ppo` first in each) and the `baselines` (read from `x`'s first
/// agent's analysis): the IQMs, then the probabilities of improvement. Shared with the
/// many-seed study's page.
pub(crate) fn comparisons(
    x: (&str, &[Analysis]),
    y: (&str, &[Analysis]),
    baselines: &[&str],
) -> String {
    let ((x, ours), (y, paper)) = (x, y);
    let mut s = String::new();
    let Some(first) = ours.first() else {
        return s;
    };
    s += &text_table(
        &[
            "recipe",
            "IQM of CLE ° [95 % CI]",
            "IQM of Ro total % [95 % CI]",
        ],
        &[
            vec![
                format!("`{x}`"),
                iqm_text(ours, Score::Cle, 4),
                iqm_text(ours, Score::Ro, 2),
            ],
            vec![
                format!("`{y}`"),
                iqm_text(paper, Score::Cle, 4),
                iqm_text(paper, Score::Ro, 2),
            ],
        ],
    );
    s += "\nProbability of improvement, P(X better than Y) (lower CLE, lower Ro; 0.5 is a \
          tie, per scenario the share of pairs of an agent of X and one of Y where X's is \
          better, ties half, averaged over the scenarios) [95 % CI]:\n\n";
    let mut rows = vec![vec![
        format!("`{y}`"),
        improvement(
            agents(ours, Score::Cle, true),
            agents(paper, Score::Cle, true),
        ),
        improvement(
            agents(ours, Score::Ro, true),
            agents(paper, Score::Ro, true),
        ),
        "—".into(),
        "—".into(),
    ]];
    for b in baselines {
        rows.push(vec![
            format!("`{b}`"),
            improvement(
                agents(ours, Score::Cle, true),
                baseline(first, b, Score::Cle),
            ),
            improvement(agents(ours, Score::Ro, true), baseline(first, b, Score::Ro)),
            improvement(
                agents(paper, Score::Cle, true),
                baseline(first, b, Score::Cle),
            ),
            improvement(
                agents(paper, Score::Ro, true),
                baseline(first, b, Score::Ro),
            ),
        ]);
    }
    let headers = [
        "Y".to_string(),
        format!("P(`{x}` better), CLE"),
        format!("P(`{x}` better), Ro"),
        format!("P(`{y}` better), CLE"),
        format!("P(`{y}` better), Ro"),
    ];
    let refs: Vec<&str> = headers.iter().map(String::as_str).collect();
    s += &text_table(&refs, &rows);
    s
}
