//! A trial of the paper's SRM pipeline from pixels (issue 29, item 4): `cargo run --release
//! -p aerotrack-detect --example srm_on_detector -- LABELS_CSV [NOISE_CSV] [OUT_DIR]` draws
//! the SRM's default data set (root seed 0, the reproduction's 24,000 states), replaces
//! each state's teacher p̄ by the detector's `detector_p` from LABELS_CSV (written by
//! `versus_teacher DIR 1`, every state), splits by episode and trains the SRM exactly as
//! `aerotrack_recognition::pipeline` does, and prints its validation MAE against the
//! detector's labels beside the best constant's and against the teacher. NOISE_CSV (the same
//! states, or some of them, rendered with another noise seed) gives the label-noise floor:
//! the mean |detector_p − detector_p'| of the validation states it holds, and the SRM's MAE
//! against those other labels. With OUT_DIR the SRM is saved there as a checkpoint (its
//! metadata's data settings are the design's; its labels were the detector's).

use std::collections::HashMap;
use std::error::Error;

use aerotrack_recognition::train::{TrainConfig, Trainer, constant_baseline_mae, inputs, mae};
use aerotrack_recognition::{CheckpointMeta, DataConfig, Normalization, Srm, generate};
use aerotrack_sim::World;

/// `detector_p` by data-set index from a `versus_teacher` CSV.
fn labels(path: &str) -> Result<HashMap<usize, f64>, Box<dyn Error>> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{path}: {e}"))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines
        .next()
        .ok_or(format!("{path}: empty"))?
        .split(',')
        .collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .ok_or(format!("{path}: no column {name}"))
    };
    let (index, p) = (col("index")?, col("detector_p")?);
    let mut out = HashMap::new();
    for (n, line) in lines.enumerate() {
        let f: Vec<&str> = line.split(',').collect();
        let bad = || format!("{path}: line {}: bad row", n + 2);
        let i: usize = f.get(index).ok_or_else(bad)?.parse().map_err(|_| bad())?;
        let v: f64 = f.get(p).ok_or_else(bad)?.parse().map_err(|_| bad())?;
        out.insert(i, v);
    }
    Ok(out)
}

fn main() -> Result<(), Box<dyn Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let path = args
        .first()
        .ok_or("usage: srm_on_detector LABELS_CSV [NOISE_CSV] [OUT_DIR]")?;
    let world = World::paper();
    let data_config = DataConfig::default();
    let mut data = generate(&data_config, &world)?;
    let detector = labels(path)?;
    if let Some(missing) = (0..data.samples.len()).find(|i| !detector.contains_key(i)) {
        return Err(format!(
            "{path}: no label for state {missing} (run versus_teacher with EVERY 1)"
        )
        .into());
    }
    let teacher: Vec<f64> = data.samples.iter().map(|s| s.label).collect();
    for (i, s) in data.samples.iter_mut().enumerate() {
        s.label = detector[&i];
    }
    let train_config = TrainConfig::default();
    let split = data.split(train_config.val_fraction)?;
    let (train, val) = (data.select(&split.train), data.select(&split.val));
    let norm = Normalization::fit(train.iter().map(|s| &s.input))?;
    let srm = Srm::init(norm, train_config.init_seed())?;
    let mut trainer = Trainer::new(srm, train_config.clone())?;
    let t0 = std::time::Instant::now();
    trainer.fit(&train, &val, |log| {
        println!("epoch {:2}: validation MAE {:.4}", log.epoch, log.val_mae);
    })?;
    let pred = trainer.srm().predict(&inputs(&val))?;
    println!(
        "{} training, {} validation states; trained in {:.1} s",
        train.len(),
        val.len(),
        t0.elapsed().as_secs_f64()
    );
    let n = val.len() as f64;
    let against_teacher: f64 = split
        .val
        .iter()
        .zip(&pred)
        .map(|(&i, &q)| (f64::from(q) - teacher[i]).abs())
        .sum::<f64>()
        / n;
    println!(
        "validation MAE against the detector's labels {:.4} (best constant {:.4}); against the teacher's p̄ {against_teacher:.4}",
        mae(&pred, &val),
        constant_baseline_mae(&train, &val)
    );
    if let Some(noise_path) = args.get(1).filter(|s| !s.is_empty()) {
        let other = labels(noise_path)?;
        let (mut floor, mut srm_other, mut count) = (0.0, 0.0, 0usize);
        for (&i, &q) in split.val.iter().zip(&pred) {
            if let Some(&p2) = other.get(&i) {
                floor += (detector[&i] - p2).abs();
                srm_other += (f64::from(q) - p2).abs();
                count += 1;
            }
        }
        let c = count.max(1) as f64;
        println!(
            "label noise over {count} validation states: mean |p - p'| {:.4}; the SRM against p' {:.4}",
            floor / c,
            srm_other / c
        );
    }
    let log = trainer.log().to_vec();
    let meta = CheckpointMeta::new(
        trainer.srm(),
        &data_config,
        &train_config,
        &log,
        world.hash(),
        "",
    )?;
    println!("weights {}", meta.weights_hash);
    if let Some(dir) = args.get(2) {
        let dir = std::path::Path::new(dir);
        aerotrack_recognition::save(dir, trainer.srm(), &meta)?;
        println!("saved the SRM to {}", dir.display());
    }
    Ok(())
}
