//! The state recognition model (SRM) of aerotrack: a small network that predicts the
//! object recognition probability p — how recognisable the vehicle is in the image — from
//! the camera state alone, [Δd, ζ, θ, z, f] (range, aspect, tilt, zoom, detector flag).
//!
//! The paper trains it on YOLOv4's confidence over 24,000 rendered images and uses it in the
//! reward so the agent learns to zoom for image quality without running a detector in the
//! loop. Here the simulator's teacher p̄ plays YOLOv4 ([`aerotrack_sim::Teacher`]). This
//! crate holds the whole pipeline: the sampling design that draws labelled camera states
//! from the simulator ([`data`]), the network in candle ([`model`]), its training
//! ([`train`]), safetensors checkpoints ([`checkpoint`]), the figures ([`figures`]), and a
//! candle-free frozen forward pass ([`FrozenSrm`]) that implements
//! [`aerotrack_sim::Recognizer`] for the simulator's hot path.
//!
//! # Example
//! ```
//! use aerotrack_recognition::{FrozenSrm, Normalization, Srm};
//! use aerotrack_sim::SrmInput;
//!
//! // A freshly initialised network (seeded), and its frozen copy.
//! let srm = Srm::init(Normalization::identity(), 7)?;
//! let frozen = FrozenSrm::from_srm(&srm)?;
//! let x = SrmInput { range_m: 0.4, aspect_deg: 0.3, tilt_deg: -0.5, zoom: 1.2, flag: 1.0 };
//! let p_candle = f64::from(srm.predict(&[x])?[0]);
//! let p_frozen = frozen.predict(&x);
//! assert!((0.0..=1.0).contains(&p_frozen));
//! assert!((p_candle - p_frozen).abs() < 1e-5);
//! # Ok::<(), aerotrack_recognition::SrmError>(())
//! ```
//!
//! Training end to end is [`pipeline::run`]; [`pipeline::ensure`] is the one place that
//! decides whether a directory's SRM is reused or trained (the `train_srm` example, `cargo
//! xtask reproduce` and the agent's training call it); loading a trained model for the
//! simulator is [`checkpoint::load_frozen`].
//!
//! # References
//! - The paper, §3.2 (the model, its inputs, L1 loss, Adam, gradient clipping at 0.5,
//!   lr_e = 1/(1 + 0.02·e), 30 epochs, 24,000 samples) and Fig. 2 (the three parts).
//! - `docs/MODEL.md` §5 (the model as built here, its data, training and checkpoints) and §0
//!   (the ≤ 1 µs frozen inference target).
//! - PyTorch `torch.nn.Linear` default initialisation (Kaiming-uniform, a = √5), which our
//!   seeded initialisation reproduces.
//! - Kingma & Ba, *Adam* (2015), via candle-nn's `AdamW` with weight decay 0.

pub mod checkpoint;
pub mod data;
pub mod error;
pub mod figures;
pub mod frozen;
pub mod model;
pub mod pipeline;
pub mod train;

pub use checkpoint::{CheckpointMeta, load, load_frozen, save};
pub use data::{
    DataConfig, Dataset, SampleKind, Split, SrmSample, Visit, generate, generate_visiting,
};
pub use error::{Result, SrmError};
pub use frozen::FrozenSrm;
pub use model::{Architecture, Normalization, Srm};
pub use pipeline::{PipelineConfig, PipelineReport, TARGET_MAE};
pub use train::{EpochLog, TrainConfig, Trainer};
