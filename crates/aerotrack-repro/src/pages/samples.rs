//! `cle_samples.csv`: every CLE sample of the stability protocol, one row per (scenario,
//! episode, frame), a pixel and a degree column per controller.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use aerotrack_eval::EpisodeRecord;
use aerotrack_eval::csv::{number_field, text_field};
use aerotrack_registry::error::{Result, ToolError};

/// The CSV of frames 1..=N of every stability episode of `sets` (one controller each, all
/// with the same episodes): `scenario,episode,seed,frame`, then `NAME_cle_px,NAME_cle_deg`
/// per controller, empty where that controller does not see the vehicle (not a sample).
/// Floats in the shortest form that reads back to the same bits.
pub fn cle_samples_csv(names: &[&str], sets: &[&[EpisodeRecord]]) -> Result<String> {
    let Some(first) = sets.first() else {
        return Err(ToolError::Inconsistent("no records".into()));
    };
    let mut out = String::from("scenario,episode,seed,frame");
    for n in names {
        let _ = write!(out, ",{n}_cle_px,{n}_cle_deg");
    }
    out.push('\n');
    let index: Vec<BTreeMap<(&str, u32), &EpisodeRecord>> = sets
        .iter()
        .map(|s| {
            s.iter()
                .map(|e| ((e.scenario.as_str(), e.episode), e))
                .collect()
        })
        .collect();
    for e in first.iter() {
        let others: Vec<&EpisodeRecord> = index
            .iter()
            .map(|m| m.get(&(e.scenario.as_str(), e.episode)).copied())
            .collect::<Option<Vec<_>>>()
            .filter(|v| {
                v.iter()
                    .all(|o| o.seed == e.seed && o.steps.len() == e.steps.len())
            })
            .ok_or_else(|| {
                ToolError::Inconsistent(format!(
                    "episode {} of '{}' is not the same for every controller",
                    e.episode, e.scenario
                ))
            })?;
        let scenario = text_field(&e.scenario);
        for (t, s) in e.steps.iter().enumerate().skip(1) {
            let _ = write!(out, "{scenario},{},{},{}", e.episode, e.seed, s.step);
            for o in &others {
                let f = &o.steps[t];
                let _ = write!(
                    out,
                    ",{},{}",
                    number_field(f.visible.then_some(f.cle_px).flatten()),
                    number_field(f.visible.then_some(f.cle_deg).flatten())
                );
            }
            out.push('\n');
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use aerotrack_eval::StepRecord;

    fn episode(name: &str, cle: &[Option<f64>]) -> EpisodeRecord {
        EpisodeRecord {
            controller: name.into(),
            scenario: "s-curve".into(),
            episode: 0,
            seed: 9,
            steps: cle
                .iter()
                .enumerate()
                .map(|(t, c)| StepRecord {
                    step: t as u32,
                    visible: c.is_some(),
                    cle_px: Some(c.unwrap_or(500.0)),
                    cle_deg: c.map(|v| v / 100.0),
                    ..StepRecord::default()
                })
                .collect(),
        }
    }

    #[test]
    fn one_row_per_frame_after_the_reset_frame() {
        let a = [episode("a", &[Some(0.0), Some(1.5), None])];
        let b = [episode("b", &[Some(0.0), Some(0.25), Some(0.5)])];
        let csv = cle_samples_csv(&["a", "b"], &[&a, &b]).unwrap();
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(
            lines[0],
            "scenario,episode,seed,frame,a_cle_px,a_cle_deg,b_cle_px,b_cle_deg"
        );
        assert_eq!(lines[1], "s-curve,0,9,1,1.5,0.015,0.25,0.0025");
        assert_eq!(
            lines[2], "s-curve,0,9,2,,,0.5,0.005",
            "not visible: no sample"
        );
        assert_eq!(lines.len(), 3);
        let mut c = b.clone();
        c[0].seed = 1;
        assert!(cle_samples_csv(&["a", "c"], &[&a, &c]).is_err());
    }
}
