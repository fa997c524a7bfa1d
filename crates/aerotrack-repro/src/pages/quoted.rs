//! The pages the reproduction quotes but does not make (the claims map of `cargo xtask
//! sweep`, the many-seed study of `cargo xtask study`): where each came from, whether it is
//! this code's, and the study's robustness figures, which five seeds cannot decide.

use std::collections::BTreeMap;

use crate::analysis::Outcome;
use crate::names::{STUDY_CSV, STUDY_PAGE};
use crate::pages::text::{interval_text, text_table};
use crate::provenance::{OLDER, Record, UNRECORDED};

/// Where the quoted page `page` (a file name under the results directory; `what` names it,
/// `command` regenerates it) came from: one that is not this code's (or has no record) is
/// said to be so, before anything of it is quoted.
pub(crate) fn provenance_of(o: &Outcome, page: &str, what: &str, command: &str) -> String {
    let text = std::fs::read_to_string(o.plan.out.join(page)).ok();
    let code = aerotrack_registry::RESULTS_HASH;
    match text.as_deref().and_then(Record::parse) {
        Some(r) if r.status != OLDER && r.is_current(o.plan.world.hash()) => {
            format!("The {what} is this code's. {}\n\n", r.sentence())
        }
        Some(r) if r.code != UNRECORDED => format!(
            "**The {what} is from older code, not this page's:** {} This page is from code \
             `{code}`: the {what}'s figures below are those of the older code (regenerate it \
             with `{command}`).\n\n",
            r.sentence(),
        ),
        _ => format!(
            "**The {what} is from older code, not this page's:** it was made before the pages \
             recorded the code they came from, and this page is from code `{code}`; its figures \
             below are those of the older code (regenerate it with `{command}`).\n\n"
        ),
    }
}

/// The study's total Ro per recipe from its CSV (`recipe,training_seed,cle_deg,ro_pct,…`):
/// the seeds, the IQM with its 95 % interval (the study's own resampling) and the seeds at
/// Ro ≤ 10 %; a pointer to the command when the study has not run.
pub(crate) fn study_section(o: &Outcome) -> String {
    let intro = format!(
        "Five seeds a recipe cannot decide the robustness claims between the recipes: their \
         per-seed total Ro spreads over tens of points. `cargo xtask study` trains and \
         evaluates 20 seeds of each (the first five are these); its page, with its power \
         calculation, every agent and the comparisons against each baseline, is \
         [{STUDY_PAGE}]({STUDY_PAGE}).\n\n"
    );
    let Ok(csv) = std::fs::read_to_string(o.plan.out.join(STUDY_CSV)) else {
        return intro
            + "The study has not been run for these results yet: run `cargo xtask study`, \
               then this command again.\n";
    };
    let ro = match study_ro(&csv) {
        Ok(ro) => ro,
        Err(e) => return intro + &format!("The study's `{STUDY_CSV}` does not read: {e}.\n"),
    };
    let rows = study_rows(&ro);
    intro
        + &provenance_of(o, STUDY_PAGE, "study", "cargo xtask study")
        + &text_table(
            &[
                "recipe",
                "seeds",
                "IQM of Ro total % [95 % CI]",
                "seeds at Ro ≤ 10 %",
            ],
            &rows,
        )
}

/// Each recipe's per-seed total Ro from the study's CSV, in the CSV's order of seeds.
fn study_ro(csv: &str) -> Result<BTreeMap<String, Vec<f64>>, String> {
    let mut lines = csv.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .ok_or_else(|| format!("no `{name}` column"))
    };
    let (r_col, ro_col) = (col("recipe")?, col("ro_pct")?);
    let mut ro: BTreeMap<String, Vec<f64>> = BTreeMap::new();
    for (k, line) in lines.enumerate() {
        let f: Vec<&str> = line.split(',').collect();
        let value = f.get(ro_col).and_then(|v| v.parse::<f64>().ok());
        match (f.get(r_col), value) {
            (Some(r), Some(v)) if v.is_finite() => ro.entry((*r).to_string()).or_default().push(v),
            _ => return Err(format!("row {} has no recipe or no finite `ro_pct`", k + 1)),
        }
    }
    Ok(ro)
}

/// The table's rows: recipe, seeds, IQM of Ro with its interval, seeds at Ro ≤ 10 %.
fn study_rows(ro: &BTreeMap<String, Vec<f64>>) -> Vec<Vec<String>> {
    ro.iter()
        .map(|(recipe, v)| {
            let low = v.iter().filter(|x| **x <= 10.0).count();
            vec![
                format!("`{recipe}`"),
                v.len().to_string(),
                interval_text(crate::pages::text::interval(std::slice::from_ref(v)), 2),
                format!("{low} of {}", v.len()),
            ]
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_study_csv_gives_each_recipe_its_seeds_and_interval() {
        let csv = "# provenance: tool=study\nrecipe,training_seed,cle_deg,ro_pct\n\
                   a,0,0.1,50\na,1,0.1,5\na,2,0.1,20\na,3,0.1,8\nb,0,0.1,0\nb,1,0.1,1\n";
        let ro = study_ro(csv).unwrap();
        assert_eq!(ro["a"], vec![50.0, 5.0, 20.0, 8.0]);
        assert_eq!(ro["b"], vec![0.0, 1.0]);
        let rows = study_rows(&ro);
        assert_eq!(rows[0][0], "`a`");
        assert_eq!(rows[0][1], "4");
        assert_eq!(rows[0][3], "2 of 4");
        // the IQM of 5, 8, 20, 50 is the mean of the middle two, 14
        assert!(rows[0][2].starts_with("14.00 ["), "{}", rows[0][2]);
        assert_eq!(rows[1][3], "2 of 2");
    }

    #[test]
    fn a_study_csv_without_its_columns_or_with_a_bad_value_is_named() {
        let e = study_ro("recipe,seed\na,0\n").unwrap_err();
        assert!(e.contains("`ro_pct`"), "{e}");
        let e = study_ro("recipe,ro_pct\na,1\nb,x\n").unwrap_err();
        assert!(e.contains("row 2"), "{e}");
    }
}
