//! The error type of `aerotrack-render`: render settings out of range, a terrain the
//! renderer cannot draw, and failed writes.

/// Everything that can go wrong when building a renderer or writing its outputs.
///
/// Rendering a frame itself is infallible: every value a user controls is checked when the
/// [`Renderer`](crate::Renderer) or [`Scene`](crate::Scene) is built.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RenderError {
    /// A setting is NaN, infinite or outside its allowed range; the message names the field
    /// as spelled in [`RenderSettings`](crate::RenderSettings) and the allowed range.
    #[error("{field} must be {expected}, got {got}")]
    OutOfRange {
        /// The offending field.
        field: &'static str,
        /// The allowed range, in words.
        expected: String,
        /// The value that was given.
        got: f64,
    },
    /// A geometry type (camera intrinsics, terrain) refused its parameters.
    #[error(transparent)]
    Geometry(#[from] aerotrack_geometry::GeometryError),
    /// Writing an image, a page or a JSON file failed.
    #[error("writing {path}: {source}")]
    Io {
        /// The file being written.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// The PNG or GIF encoder refused the data.
    #[error("encoding {what}: {message}")]
    Encode {
        /// What was being encoded.
        what: &'static str,
        /// The encoder's message.
        message: String,
    },
    /// A SIMD build this CPU cannot run was asked for.
    #[error("the {} build of the renderer needs a CPU with AVX2; this CPU runs {available}", build.name())]
    Simd {
        /// The build asked for.
        build: crate::SimdBuild,
        /// The builds this CPU can run, in words.
        available: String,
    },
    /// The thread pool could not be started.
    #[error("starting {threads} render threads: {message}")]
    Threads {
        /// The thread count asked for.
        threads: usize,
        /// The cause.
        message: String,
    },
}

/// `Result` with [`RenderError`] as the error type.
pub type Result<T> = std::result::Result<T, RenderError>;

/// Checks `lo <= value <= hi` and finiteness, naming `field` otherwise.
pub(crate) fn check(field: &'static str, value: f64, lo: f64, hi: f64) -> Result<()> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(())
    } else {
        Err(RenderError::OutOfRange {
            field,
            expected: format!("in [{lo}, {hi}]"),
            got: value,
        })
    }
}
