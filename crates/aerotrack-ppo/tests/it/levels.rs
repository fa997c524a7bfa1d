//! The same bits at every SIMD level: a child process trains a tiny SRM on simulator data,
//! then a tiny agent rewarded by that SRM, and prints a hash of every weight and logged
//! figure; the parent runs it once per level this CPU has (`AEROTRACK_SIMD`), the baseline
//! also with glibc's FMA and AVX code paths switched off (`GLIBC_TUNABLES`), and compares.

use std::process::Command;
use std::sync::Arc;

use aerotrack_kernels::SimdLevel;
use aerotrack_kernels::cpu::LEVEL_VARIABLE;
use aerotrack_ppo::{RewardModel, TrainConfig, Trainer};
use aerotrack_recognition as srm;

use crate::{tiny, weight_bits};

const CHILD: &str = "levels::child_trains_a_tiny_srm_and_agent";
const MARK: &str = "AEROTRACK-BITS";

/// What glibc reads to leave out its FMA, AVX2 and AVX-512 variants of the maths
/// functions, as on a CPU without them.
const NO_FMA: &str = "glibc.cpu.hwcaps=-AVX2,-FMA,-AVX,-FMA4,-AVX512F";

fn fnv(h: &mut u64, bits: impl IntoIterator<Item = u64>) {
    for b in bits {
        for byte in b.to_le_bytes() {
            *h ^= u64::from(byte);
            *h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
}

#[test]
#[ignore = "run by every_simd_level_trains_the_same_bits, in a child process per level"]
fn child_trains_a_tiny_srm_and_agent() {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let world = aerotrack_sim::World::paper();
    let data = srm::generate(
        &srm::DataConfig {
            samples: 600,
            seed: 3,
            ..srm::DataConfig::default()
        },
        &world,
    )
    .unwrap();
    let split = data.split(0.2).unwrap();
    let (train, val) = (data.select(&split.train), data.select(&split.val));
    let cfg = srm::TrainConfig {
        epochs: 2,
        batch_size: 32,
        seed: 4,
        ..srm::TrainConfig::default()
    };
    let norm = srm::Normalization::fit(train.iter().map(|s| &s.input)).unwrap();
    let model = srm::Srm::init(norm, cfg.init_seed()).unwrap();
    let mut t = srm::Trainer::new(model, cfg).unwrap();
    t.fit(&train, &val, |_| {}).unwrap();
    for r in t.log() {
        fnv(
            &mut h,
            [
                r.train_mae.to_bits(),
                r.val_mae.to_bits(),
                r.train_loss.to_bits(),
            ],
        );
    }
    let model = t.into_srm();
    fnv(
        &mut h,
        model
            .weights()
            .unwrap()
            .iter()
            .flatten()
            .map(|v| u64::from(v.to_bits())),
    );
    let frozen = srm::FrozenSrm::from_srm(&model).unwrap();
    let reward = RewardModel::new(Arc::new(frozen), model.weights_hash().unwrap());
    let mut agent = Trainer::new(
        TrainConfig {
            seed: 9,
            // 3h = 120 outputs: the edges of every level's register tile
            hidden: 40,
            // rollout batches of 9 rows, at and past the frozen forward's PRODUCT_ROWS:
            // the matrix-product path, and the row updates once episodes end
            envs: 9,
            episodes: 18,
            ..tiny()
        },
        reward,
        &world,
    )
    .unwrap();
    agent.train(&mut |_| {}, &mut |_| Ok(())).unwrap();
    fnv(&mut h, weight_bits(&agent).into_iter().map(u64::from));
    for r in agent.log() {
        fnv(&mut h, [r.mean_p.to_bits(), r.steps as u64]);
    }
    println!("{MARK} {h:016x}");
}

#[test]
fn every_simd_level_trains_the_same_bits() {
    if !cfg!(all(target_arch = "x86_64", target_os = "linux")) {
        println!("skipped: the forced levels are x86-64 builds");
        return;
    }
    let exe = std::env::current_exe().unwrap();
    let mut seen = Vec::new();
    for level in SimdLevel::available() {
        let mut runs = vec![(level, false)];
        if level == SimdLevel::Baseline {
            runs.push((level, true));
        }
        for (level, no_fma) in runs {
            let mut cmd = Command::new(&exe);
            cmd.args([
                CHILD,
                "--exact",
                "--ignored",
                "--nocapture",
                "--test-threads",
                "1",
            ])
            .env(LEVEL_VARIABLE, level.name());
            if no_fma {
                cmd.env("GLIBC_TUNABLES", NO_FMA);
            }
            let out = cmd.output().unwrap();
            let stdout = String::from_utf8_lossy(&out.stdout);
            assert!(
                out.status.success(),
                "{level} (glibc without FMA: {no_fma}): {stdout}\n{}",
                String::from_utf8_lossy(&out.stderr)
            );
            // the harness prints the test's name on the same line first
            let hash = stdout
                .split_whitespace()
                .skip_while(|w| *w != MARK)
                .nth(1)
                .unwrap_or_else(|| panic!("no {MARK} line from {level}: {stdout}"))
                .to_string();
            seen.push((level, no_fma, hash));
        }
    }
    println!("{seen:?}");
    assert!(seen.len() >= 2, "at least the baseline twice");
    assert!(
        seen.iter().all(|s| s.2 == seen[0].2),
        "the levels trained different bits: {seen:?}"
    );
}
