//! The crate's one error type: every fallible function returns [`Result`], and every
//! message names the offending field and what was expected.

/// Everything that can go wrong in `aerotrack-stats`.
///
/// All variants describe bad or degenerate *input*: the statistics themselves never fail on
/// valid data, and nothing in the crate panics on user input.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// Two inputs that must be paired have different lengths.
    #[error("{left} and {right} must have the same length, got {left_len} and {right_len}")]
    LengthMismatch {
        /// Name of the first input (e.g. `"x"`).
        left: String,
        /// Name of the second input (e.g. `"y"`).
        right: String,
        /// Length of the first input.
        left_len: usize,
        /// Length of the second input.
        right_len: usize,
    },
    /// An input contains NaN or ±∞.
    #[error("{field}[{index}] must be finite, got {}", Num(.value))]
    NonFinite {
        /// Name of the input.
        field: String,
        /// Position of the first non-finite value.
        index: usize,
        /// The value itself.
        value: f64,
    },
    /// An input is too short for the statistic.
    #[error("{field} needs at least {needed} values, got {got}")]
    TooFewSamples {
        /// Name of the input.
        field: String,
        /// The minimum length.
        needed: usize,
        /// The actual length.
        got: usize,
    },
    /// A parameter is out of its domain.
    #[error("{field} must be {expected}, got {got}")]
    InvalidParameter {
        /// Name of the parameter.
        field: String,
        /// What would have been accepted.
        expected: String,
        /// What was given.
        got: String,
    },
    /// The input is valid but the statistic is undefined for it (constant samples, zero
    /// bandwidth, ...). The message says which and why.
    #[error("{field}: {reason}")]
    Degenerate {
        /// Name of the input.
        field: String,
        /// Why the statistic is undefined.
        reason: String,
    },
    /// Two treatments share a name.
    #[error("treatment names must be unique, got {name:?} twice")]
    DuplicateName {
        /// The repeated name.
        name: String,
    },
    /// A wide CSV table could not be read.
    #[error("csv line {line}: {message}")]
    Csv {
        /// 1-based line number.
        line: usize,
        /// What was wrong.
        message: String,
    },
}

/// `Result` with this crate's [`Error`].
pub type Result<T> = std::result::Result<T, Error>;

/// Fails with [`Error::NonFinite`] on the first NaN or ±∞ in `values`.
pub(crate) fn check_finite(field: &str, values: &[f64]) -> Result<()> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(Error::NonFinite {
            field: field.to_owned(),
            index,
            value: values[index],
        }),
        None => Ok(()),
    }
}

/// Fails with [`Error::TooFewSamples`] when `values` has fewer than `needed` elements.
pub(crate) fn check_len(field: &str, values: &[f64], needed: usize) -> Result<()> {
    if values.len() < needed {
        Err(Error::TooFewSamples {
            field: field.to_owned(),
            needed,
            got: values.len(),
        })
    } else {
        Ok(())
    }
}

/// A number as an error message prints it: Rust's `{:?}` less a trailing `.0` (`1e-300`,
/// not three hundred zeros; `-1`, `0.5`, `NaN`). It is the form of every error message of the
/// workspace (`aerotrack_geometry::Num`, which this crate, depending on no aerotrack crate,
/// does not use).
pub(crate) struct Num<T>(pub(crate) T);

impl<T: std::fmt::Debug> std::fmt::Display for Num<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let debug = format!("{:?}", self.0);
        f.pad(debug.strip_suffix(".0").unwrap_or(&debug))
    }
}
