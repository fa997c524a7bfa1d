//! `cargo xtask reproduce`: the plan run through every layer — the stages, the analysis,
//! the pages, the results folder replaced as a whole, and `--check`.

use std::time::Instant;

use aerotrack_files::Replace;
use aerotrack_registry::error::Result;

use crate::analysis::{Family, Outcome};
use crate::plan::{Kind, Plan, recipe_or_err};
use crate::stages::{
    PpoOutcome, Runs, Speed, Stages, measure_speed, remove_dir, stage_eval, stage_families,
    stage_srm,
};

/// Runs the plan. `Ok(false)`: `--check` found differences.
pub fn reproduce(plan: &Plan) -> Result<bool> {
    let start = Instant::now();
    let folder = open_results(plan)?;
    let mut stages = Stages {
        total: 6,
        done: Vec::new(),
    };
    let outcome = run_stages(plan, &mut stages)?;
    let files = stages.run("writing results", || {
        let files = crate::pages::report::write_results(&outcome, folder.path())?;
        let detail = format!("{} files → {}", files.len(), plan.show(&plan.write_dir));
        Ok((files, detail))
    })?;
    let total = start.elapsed().as_secs_f64();
    crate::pages::report::write_run_page(&outcome, &stages.done, total, folder.path())?;
    crate::output::folder::commit(folder, &plan.write_dir)?;
    finish(plan, &outcome, &files, total)
}

/// Before any work: both output folders must be writable (exit 2 naming the option),
/// and the results folder is locked and staged (replaced as a whole at the end).
fn open_results(plan: &Plan) -> Result<Replace> {
    aerotrack_cli::cli::writable_dir(&plan.checkpoints, "--checkpoints")?;
    if plan.check {
        remove_dir(&plan.write_dir)?;
    }
    aerotrack_cli::cli::writable_dir(&plan.write_dir, "--out")?;
    let folder = crate::output::folder::begin(
        &plan.write_dir,
        "--out",
        crate::output::folder::Tool::Reproduce,
    )?;
    aerotrack_cli::cli::say(format_args!(
        "cargo xtask reproduce: {} (seed {}, {} evaluation threads) → {}",
        plan.kind.describe(),
        plan.seed,
        plan.threads,
        plan.show(&plan.write_dir)
    ));
    Ok(folder)
}

/// The stages before the pages: the SRM, the agents of both recipes, the evaluation, the
/// statistics and the simulator's speed.
fn run_stages<'a>(plan: &'a Plan, stages: &mut Stages) -> Result<Outcome<'a>> {
    let srm = stages.run("state recognition model", || stage_srm(plan))?;
    let ours = recipe_or_err(aerotrack_registry::recipes::OURS)?;
    let paper = recipe_or_err(aerotrack_registry::recipes::PAPER)?;
    let (agents, paper_agents) = stages.run("PPO agents", || {
        let mut f = stage_families(plan, &srm, &[ours, paper])?;
        let (b, db) = f.pop().unwrap_or_default();
        let (a, da) = f.pop().unwrap_or_default();
        Ok(((a, b), format!("{da}; {db}")))
    })?;
    let mut families = stages.run("evaluation", || stage_eval(plan, &[&agents, &paper_agents]))?;
    let paper_runs = families.pop().unwrap_or_default();
    let seed_runs = families.pop().unwrap_or_default();
    let (ours, paper) = stages.run("statistics", || {
        statistics_stage(
            ours.name,
            agents,
            seed_runs,
            paper.name,
            paper_agents,
            paper_runs,
        )
    })?;
    let Family {
        agents,
        seed_runs,
        per_seed,
        analysis,
        targets,
        ..
    } = ours;
    let speed = stages.run("simulator speed", || speed_stage(plan))?;
    Ok(Outcome {
        plan,
        srm,
        agents,
        seed_runs,
        analysis,
        per_seed,
        targets,
        paper,
        speed,
    })
}

/// The statistics stage: both recipes' families over the seeds, with the stage's detail.
fn statistics_stage(
    ours: &'static str,
    agents: Vec<PpoOutcome>,
    seed_runs: Vec<Runs>,
    paper: &'static str,
    paper_agents: Vec<PpoOutcome>,
    paper_runs: Vec<Runs>,
) -> Result<((Family, Family), String)> {
    let ours = Family::new(ours, agents, seed_runs)?;
    let paper = Family::new(paper, paper_agents, paper_runs)?;
    let a = &ours.analysis;
    let detail = format!(
        "{} seeds of ours and of the paper's training; per seed {} comparisons, Scott-Knott ESD for {} controllers, {} claims",
        ours.per_seed.len(),
        a.comparisons.len(),
        a.ranks.len(),
        a.claims.len()
    );
    Ok(((ours, paper), detail))
}

/// The simulator speed stage: the in-process timing, with the stage's detail.
fn speed_stage(plan: &Plan) -> Result<(Speed, String)> {
    let s = measure_speed(&plan.world, plan.sizes.speed_steps, plan.sizes.speed_reps)?;
    let detail = format!(
        "median {:.0} ns a step ({} × {} steps of whole episodes, in-process; `cargo bench -p aerotrack-sim` for criterion)",
        s.median(),
        s.ns_per_step.len(),
        s.steps
    );
    Ok((s, detail))
}

/// After the results folder is committed: `--check` compares it (and the README block),
/// or the README block is updated; `Ok(false)`: `--check` found differences.
fn finish(plan: &Plan, outcome: &Outcome, files: &[String], total: f64) -> Result<bool> {
    let readme = plan
        .readme
        .then(|| crate::pages::report::readme_block(outcome));
    if plan.check {
        let rendered = crate::rendered::judge_committed(&plan.out, plan.world.hash())?;
        let ok = crate::output::check::run(plan, files, readme.as_deref(), rendered)?;
        aerotrack_cli::cli::say(format_args!("total {total:.1} s"));
        return Ok(ok);
    }
    if let Some(block) = readme {
        crate::pages::report::update_readme(&plan.root.join("README.md"), &block)?;
        aerotrack_cli::cli::say(format_args!("updated the results block of README.md"));
    }
    aerotrack_cli::cli::say(format_args!("total {total:.1} s"));
    if plan.kind != Kind::Full {
        aerotrack_cli::cli::say(format_args!(
            "note: {} — not the committed results",
            plan.kind.describe()
        ));
    }
    Ok(true)
}
