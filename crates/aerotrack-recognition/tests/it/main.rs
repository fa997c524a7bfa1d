//! Integration tests of the SRM crate: the sampling design, tiny training runs (loss falls,
//! beats a constant, bitwise determinism, divergence handling), the frozen forward against
//! candle, checkpoints (round trip and every corrupt-file case) and the whole pipeline.

mod checkpoint;
mod data;
mod frozen;
mod pipeline;
mod training;

use std::path::PathBuf;
use std::sync::OnceLock;

use aerotrack_recognition::{DataConfig, Dataset, SrmSample, TrainConfig, generate};

/// A small data set (2,000 samples, 17 episodes), generated once per test binary.
pub fn tiny_data() -> &'static Dataset {
    static DATA: OnceLock<Dataset> = OnceLock::new();
    DATA.get_or_init(|| {
        generate(
            &DataConfig {
                samples: 2_000,
                seed: 11,
                ..DataConfig::default()
            },
            &aerotrack_sim::World::paper(),
        )
        .expect("the default design is valid")
    })
}

/// The training and validation samples of [`tiny_data`].
pub fn tiny_split() -> (Vec<SrmSample>, Vec<SrmSample>) {
    let d = tiny_data();
    let s = d.split(0.1).expect("17 episodes split");
    (d.select(&s.train), d.select(&s.val))
}

/// A short schedule for tests: 3 epochs of minibatches of 32 (57 steps an epoch).
pub fn tiny_train(seed: u64) -> TrainConfig {
    TrainConfig {
        epochs: 3,
        batch_size: 32,
        seed,
        ..TrainConfig::default()
    }
}

/// A fresh, empty scratch directory for one test, removed when dropped.
pub struct Scratch(PathBuf);

impl std::ops::Deref for Scratch {
    type Target = std::path::Path;
    fn deref(&self) -> &std::path::Path {
        &self.0
    }
}

impl AsRef<std::path::Path> for Scratch {
    fn as_ref(&self) -> &std::path::Path {
        &self.0
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// A [`Scratch`] directory named after the test.
pub fn scratch(name: &str) -> Scratch {
    let dir = std::env::temp_dir().join(format!(
        "aerotrack-recognition-it-{}-{name}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir is writable");
    Scratch(dir)
}
