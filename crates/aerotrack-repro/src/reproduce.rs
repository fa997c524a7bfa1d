//! `cargo xtask reproduce`: the plan run through every layer — the stages, the analysis,
//! the pages, the results folder replaced as a whole, and `--check`.

use std::time::Instant;

use aerotrack_registry::error::Result;

use crate::analysis::{Family, Outcome};
use crate::plan::{Kind, Plan, recipe_or_err};
use crate::stages::{Stages, measure_speed, remove_dir, stage_eval, stage_families, stage_srm};

/// Runs the plan. `Ok(false)`: `--check` found differences.
pub fn reproduce(plan: &Plan) -> Result<bool> {
    let start = Instant::now();
    // before any work: both output folders must be writable (exit 2 naming the option),
    // and the results folder is locked and staged (replaced as a whole at the end)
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
    let mut stages = Stages {
        total: 6,
        done: Vec::new(),
    };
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
        let ours = Family::new(ours.name, agents, seed_runs)?;
        let paper = Family::new(paper.name, paper_agents, paper_runs)?;
        let a = &ours.analysis;
        let detail = format!(
            "{} seeds of ours and of the paper's training; per seed {} comparisons, Scott-Knott ESD for {} controllers, {} claims",
            ours.per_seed.len(),
            a.comparisons.len(),
            a.ranks.len(),
            a.claims.len()
        );
        Ok(((ours, paper), detail))
    })?;
    let Family {
        agents,
        seed_runs,
        per_seed,
        analysis,
        targets,
        ..
    } = ours;
    let speed = stages.run("simulator speed", || {
        let s = measure_speed(&plan.world, plan.sizes.speed_steps, plan.sizes.speed_reps)?;
        let detail = format!(
            "median {:.0} ns a step ({} × {} steps of whole episodes, in-process; `cargo bench -p aerotrack-sim` for criterion)",
            s.median(),
            s.ns_per_step.len(),
            s.steps
        );
        Ok((s, detail))
    })?;
    let outcome = Outcome {
        plan,
        srm,
        agents,
        seed_runs,
        analysis,
        per_seed,
        targets,
        paper,
        speed,
    };
    let files = stages.run("writing results", || {
        let files = crate::pages::report::write_results(&outcome, folder.path())?;
        let detail = format!("{} files → {}", files.len(), plan.show(&plan.write_dir));
        Ok((files, detail))
    })?;
    let total = start.elapsed().as_secs_f64();
    crate::pages::report::write_run_page(&outcome, &stages.done, total, folder.path())?;
    crate::output::folder::commit(folder, &plan.write_dir)?;
    let readme = plan
        .readme
        .then(|| crate::pages::report::readme_block(&outcome));
    if plan.check {
        let ok = crate::output::check::run(plan, &files, readme.as_deref())?;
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
