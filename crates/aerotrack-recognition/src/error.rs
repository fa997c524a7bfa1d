//! The recognition crate's error type: invalid settings or samples, a diverging training
//! run, unreadable or mismatched checkpoints, and file or figure failures.

/// Everything that can go wrong while generating data, training, saving or loading the SRM.
#[derive(Debug, thiserror::Error)]
pub enum SrmError {
    /// A setting is out of range or non-finite.
    #[error("{field} must be {expected}, got {got}")]
    Invalid {
        /// The setting, e.g. `train.lr0`.
        field: String,
        /// What it accepts, e.g. `finite and > 0`.
        expected: String,
        /// The value found.
        got: String,
    },
    /// A training sample has a non-finite input or a label outside [0, 1].
    #[error("sample {index}: {field} must be {expected}, got {got}")]
    InvalidSample {
        /// Index of the sample in the slice given to training.
        index: usize,
        /// The offending column, e.g. `teacher_p`.
        field: &'static str,
        /// What it accepts.
        expected: &'static str,
        /// The value found.
        got: f64,
    },
    /// Training produced a NaN or infinite loss (or gradient norm) and stopped; the model was
    /// restored to the weights at the end of epoch `restored_epoch` (0 = the initial weights).
    #[error(
        "training diverged: non-finite {what} ({value}) in epoch {epoch}, batch {batch}; \
         the model keeps the last good weights, those after {restored_epoch} epoch(s)"
    )]
    NonFinite {
        /// `loss` or `gradient norm`.
        what: &'static str,
        /// The value (NaN or ±inf).
        value: f64,
        /// The epoch in which it happened (1-based).
        epoch: usize,
        /// The minibatch within the epoch (0-based).
        batch: usize,
        /// Completed epochs whose weights the model now holds.
        restored_epoch: usize,
    },
    /// A checkpoint is missing, corrupt, or does not match this model.
    #[error("checkpoint {path}: {message}")]
    Checkpoint {
        /// The file that failed.
        path: String,
        /// What was wrong and what was expected.
        message: String,
    },
    /// The output folder holds another SRM (other settings, world or code, one that does
    /// not load, or an older layout): the options point at the wrong folder, and nothing is
    /// overwritten.
    #[error("{path} holds another SRM: {message}; choose another folder, or train afresh over it")]
    OtherSrm {
        /// The folder.
        path: String,
        /// How it differs.
        message: String,
    },
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file that failed.
        path: String,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// A figure could not be drawn.
    #[error("figure {path}: {message}")]
    Figure {
        /// The figure's file.
        path: String,
        /// The drawing backend's message.
        message: String,
    },
    /// The simulator rejected a configuration.
    #[error(transparent)]
    Sim(#[from] aerotrack_sim::SimError),
    /// A tensor operation failed (a bug, or a resource failure: the shapes are fixed).
    #[error("tensor operation failed: {0}")]
    Candle(#[from] candle_core::Error),
}

/// The crate's result type.
pub type Result<T> = std::result::Result<T, SrmError>;

/// An [`SrmError::Invalid`] for `field`.
pub(crate) fn invalid(field: &str, expected: &str, got: impl std::fmt::Display) -> SrmError {
    SrmError::Invalid {
        field: field.to_string(),
        expected: expected.to_string(),
        got: got.to_string(),
    }
}

/// An [`SrmError::Io`] for `path`.
pub(crate) fn io(path: &std::path::Path, source: std::io::Error) -> SrmError {
    SrmError::Io {
        path: path.display().to_string(),
        source,
    }
}

/// [`aerotrack_files::write_atomic`], its error naming `path`.
pub(crate) fn write_atomic(path: &std::path::Path, bytes: &[u8]) -> Result<()> {
    aerotrack_files::write_atomic(path, bytes).map_err(|e| io(path, e))
}
