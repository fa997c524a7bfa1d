//! The crate's error type: what was wrong with a configuration, and what was expected.

/// Everything that can go wrong in `aerotrack-dynamics`. Only configuration validation is
/// fallible; stepping the models is not.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum DynamicsError {
    /// A configuration value is out of range, not finite, or inconsistent with another one.
    ///
    /// Displays as `"{field} must be {expected}, got {got}"`, e.g.
    /// `"limits.max_accel_mps2 must be in (0, 20], got -1"`. `field` is a dotted path relative
    /// to the struct whose `validate()` produced the error; callers prefix it with where that
    /// struct lives (see [`DynamicsError::prefixed`]).
    #[error("{field} must be {expected}, got {got}")]
    Invalid {
        /// Dotted path of the offending field, relative to the validated struct.
        field: String,
        /// The allowed range or relation, e.g. `"in (0, 20]"`.
        expected: String,
        /// The value that was given.
        got: String,
    },
}

impl DynamicsError {
    /// The same error with `prefix.` put in front of the field path, for callers that embed a
    /// config in a larger one: `e.prefixed("vehicle")` turns `limits.max_accel_mps2` into
    /// `vehicle.limits.max_accel_mps2`.
    #[must_use]
    pub fn prefixed(self, prefix: &str) -> Self {
        match self {
            Self::Invalid {
                field,
                expected,
                got,
            } => Self::Invalid {
                field: format!("{prefix}.{field}"),
                expected,
                got,
            },
        }
    }

    /// The dotted path of the field the error is about.
    pub fn field(&self) -> &str {
        match self {
            Self::Invalid { field, .. } => field,
        }
    }
}

/// `Result` with [`DynamicsError`].
pub type Result<T> = std::result::Result<T, DynamicsError>;

/// A number as an error message prints it: Rust's `{:?}` less a trailing `.0` (`1e-300`,
/// not three hundred zeros; `-1`, `0.5`, `NaN`). It is the form of every error message of the
/// workspace (`aerotrack_geometry::Num`); dynamics depends on no aerotrack crate, so it holds
/// the same lines.
pub(crate) struct Num<T>(pub(crate) T);

impl<T: std::fmt::Debug> std::fmt::Display for Num<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let debug = format!("{:?}", self.0);
        f.pad(debug.strip_suffix(".0").unwrap_or(&debug))
    }
}
