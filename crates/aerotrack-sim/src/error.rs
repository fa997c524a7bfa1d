//! The simulator's error type: configuration, scenario and file errors.
//!
//! The simulator step itself is infallible; everything a user controls (configs, scenario
//! names, files) is checked up front and reported here with the field and the allowed range.

/// Everything that can go wrong before a simulation starts.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// A configuration value is out of range, non-finite or inconsistent with another.
    #[error("{field} must be {expected}, got {got}")]
    Invalid {
        /// Dotted path of the offending field, e.g. `camera.zoom_max`.
        field: String,
        /// What the field accepts, e.g. `in [1, 400]`.
        expected: String,
        /// The value found.
        got: String,
    },
    /// A scenario name that is not one of the built-in scenarios.
    #[error("unknown scenario '{name}'; expected one of {known}")]
    UnknownScenario {
        /// The name asked for.
        name: String,
        /// The built-in names, comma separated.
        known: String,
    },
    /// A config file could not be parsed.
    #[error("config {path}: {message}")]
    Parse {
        /// The file that failed.
        path: String,
        /// The parser's message (it names the line and the field).
        message: String,
    },
    /// A file could not be read.
    #[error("{path}: {source}")]
    Io {
        /// The file that failed.
        path: String,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// An error from a sub-model's own validation, with the config path prefixed.
    #[error("{0}")]
    Model(String),
}

/// The simulator's result type.
pub type Result<T> = std::result::Result<T, SimError>;

/// Builds an [`SimError::Invalid`] for `field`.
pub(crate) fn invalid(field: &str, expected: &str, got: impl std::fmt::Display) -> SimError {
    SimError::Invalid {
        field: field.to_string(),
        expected: expected.to_string(),
        got: got.to_string(),
    }
}

/// Checks that `value` is finite and within `[lo, hi]`.
pub(crate) fn check_range(field: &str, value: f64, lo: f64, hi: f64) -> Result<()> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(())
    } else {
        Err(invalid(field, &format!("in [{lo}, {hi}]"), value))
    }
}

/// Checks that `value` is finite and within `(lo, hi]`.
pub(crate) fn check_open_closed(field: &str, value: f64, lo: f64, hi: f64) -> Result<()> {
    if value.is_finite() && value > lo && value <= hi {
        Ok(())
    } else {
        Err(invalid(field, &format!("in ({lo}, {hi}]"), value))
    }
}

impl SimError {
    /// The error of reading the file `path` ([`aerotrack_files::read_config`]): a file too large
    /// or not UTF-8 is a [`SimError::Parse`] (a bad file, exit code 2 in the tools), any
    /// other failure a [`SimError::Io`].
    pub(crate) fn read(path: &std::path::Path, source: std::io::Error) -> SimError {
        if source.kind() == std::io::ErrorKind::InvalidData {
            SimError::Parse {
                path: path.display().to_string(),
                message: source.to_string(),
            }
        } else {
            SimError::Io {
                path: path.display().to_string(),
                source,
            }
        }
    }
}
