//! The error type of `aerotrack-geometry`: invalid camera or vehicle parameters.

/// Everything that can go wrong when building a geometry type from user input.
///
/// The simulator's hot path (projection, hulls, clipping) is infallible; only the
/// constructors of validated types ([`Intrinsics`](crate::Intrinsics),
/// [`VehicleBox`](crate::VehicleBox)) return this error.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum GeometryError {
    /// A parameter is NaN, infinite or outside its allowed range.
    ///
    /// The message names the field and the allowed range, e.g.
    /// `zoom_max must be in (zoom_min = 1, 10000], got 0`.
    #[error("{field} must be {expected}, got {}", crate::Num(.got))]
    OutOfRange {
        /// Name of the offending field, as spelled in the config file.
        field: &'static str,
        /// The allowed range, in words.
        expected: String,
        /// The value that was given.
        got: f64,
    },
}

/// `Result` with [`GeometryError`] as the error type.
pub type Result<T> = std::result::Result<T, GeometryError>;

/// Checks `lo < value <= hi` (`lo_open`) or `lo <= value <= hi`, and finiteness.
pub(crate) fn check_range(
    field: &'static str,
    value: f64,
    lo: f64,
    lo_open: bool,
    hi: f64,
    hi_open: bool,
    expected: impl FnOnce() -> String,
) -> Result<()> {
    let lo_ok = if lo_open { value > lo } else { value >= lo };
    let hi_ok = if hi_open { value < hi } else { value <= hi };
    if value.is_finite() && lo_ok && hi_ok {
        Ok(())
    } else {
        Err(GeometryError::OutOfRange {
            field,
            expected: expected(),
            got: value,
        })
    }
}
