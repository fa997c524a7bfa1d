//! The one error type of `aerotrack-kernels`.

/// What can go wrong building a frozen network or stepping an optimiser.
#[derive(Debug, thiserror::Error)]
pub enum KernelError {
    /// Weights of the wrong count or size.
    #[error("{field} must be {expected}, got {got}")]
    Shape {
        /// The parameter (or `weights` for the whole set).
        field: String,
        /// What is expected.
        expected: String,
        /// What was given.
        got: String,
    },
    /// A tensor that is not a contiguous `f32` CPU tensor.
    #[error("{0}")]
    Layout(String),
    /// An error from candle.
    #[error("candle: {0}")]
    Candle(#[from] candle_core::Error),
}

/// The crate's result type.
pub type Result<T> = std::result::Result<T, KernelError>;

/// A [`KernelError::Shape`] for `field`.
pub(crate) fn shape(
    field: impl Into<String>,
    expected: impl Into<String>,
    got: impl std::fmt::Display,
) -> KernelError {
    KernelError::Shape {
        field: field.into(),
        expected: expected.into(),
        got: got.to_string(),
    }
}
