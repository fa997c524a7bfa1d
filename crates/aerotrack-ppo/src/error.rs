//! The one error type of `aerotrack-ppo`.

/// Everything that can go wrong in configuring, training, checkpointing or loading the agent.
#[derive(Debug, thiserror::Error)]
pub enum PpoError {
    /// A config field out of range, unknown or NaN.
    #[error("{field} must be {expected}, got {got}")]
    Invalid {
        /// The dotted field name.
        field: String,
        /// What is allowed.
        expected: String,
        /// What was given.
        got: String,
    },
    /// A config file that does not parse.
    #[error("cannot parse {path}: {message}")]
    Parse {
        /// The file.
        path: String,
        /// The parser's message.
        message: String,
    },
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// A checkpoint that is corrupt, incomplete or does not match this build or config.
    #[error("bad checkpoint {path}: {message}")]
    Checkpoint {
        /// The checkpoint directory or file.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// The output directory holds another run (other options, recogniser, world or code
    /// than the ones asked for, or a checkpoint that does not load): nothing is overwritten.
    #[error(
        "{path} holds another run: {message}; choose another directory, or train afresh over it"
    )]
    OtherRun {
        /// The directory.
        path: String,
        /// How it differs.
        message: String,
    },
    /// A loss or gradient became NaN or infinite; training stopped, the last good checkpoint
    /// is kept.
    #[error(
        "non-finite {what} at update {update} (episode {episode}); the last good checkpoint is kept"
    )]
    NonFinite {
        /// Which quantity.
        what: String,
        /// The update counter.
        update: u64,
        /// Episodes finished.
        episode: u64,
    },
    /// An error from the simulator.
    #[error(transparent)]
    Sim(#[from] aerotrack_sim::SimError),
    /// An error from the state recognition model (loading or training it).
    #[error("SRM: {0}")]
    Srm(#[from] aerotrack_recognition::SrmError),
    /// An error from the evaluation (the quick evaluation and the validation episodes).
    #[error("evaluation: {0}")]
    Eval(#[from] aerotrack_eval::EvalError),
    /// An error from the network kernels (weights of the wrong shape).
    #[error(transparent)]
    Kernel(#[from] aerotrack_kernels::KernelError),
    /// An error from candle.
    #[error("candle: {0}")]
    Candle(#[from] candle_core::Error),
    /// Something else (a figure, a thread pool).
    #[error("{0}")]
    Other(String),
}

/// The crate's result type.
pub type Result<T> = std::result::Result<T, PpoError>;

/// An [`PpoError::Invalid`] for `field`.
pub(crate) fn invalid(
    field: impl Into<String>,
    expected: impl Into<String>,
    got: impl std::fmt::Display,
) -> PpoError {
    PpoError::Invalid {
        field: field.into(),
        expected: expected.into(),
        got: got.to_string(),
    }
}

/// An I/O error for `path`.
pub(crate) fn io(path: &std::path::Path, source: std::io::Error) -> PpoError {
    PpoError::Io {
        path: path.display().to_string(),
        source,
    }
}

/// [`aerotrack_files::write_atomic`], its error naming `path`.
pub(crate) fn write_atomic(path: &std::path::Path, bytes: &[u8]) -> Result<()> {
    aerotrack_files::write_atomic(path, bytes).map_err(|e| io(path, e))
}
