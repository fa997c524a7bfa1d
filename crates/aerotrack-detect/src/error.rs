//! The detector's error type.

/// What can go wrong making the detector's data, training it or running it.
#[derive(Debug, thiserror::Error)]
pub enum DetectError {
    /// The world (a scenario missing, a config that does not validate).
    #[error(transparent)]
    Sim(#[from] aerotrack_sim::SimError),
    /// The render settings.
    #[error(transparent)]
    Render(#[from] aerotrack_render::RenderError),
    /// A network operation.
    #[error(transparent)]
    Candle(#[from] candle_core::Error),
    /// The optimiser.
    #[error(transparent)]
    Kernel(#[from] aerotrack_kernels::KernelError),
    /// Settings that cannot work (the message names them).
    #[error("{0}")]
    Settings(String),
    /// A checkpoint that cannot be written or read (the message names the file and what).
    #[error("detector checkpoint {0}")]
    Checkpoint(String),
}

/// The crate's result.
pub type Result<T> = std::result::Result<T, DetectError>;
