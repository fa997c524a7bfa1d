//! Numbers in error messages: one form for every message of the workspace.

use std::fmt;

/// A number as an error message prints it: the shortest digits that read back as the same
/// value, positional from 1e-4 to 1e16 in magnitude and with an exponent outside that
/// (`1e-300`, not `0.000…` with three hundred zeros), and without a `.0` on a whole number
/// (`-1`, `20`): Rust's `{:?}` less its trailing `.0`. Between 1e-4 and 1e16 that is what
/// `{}` prints, so ordinary values read as before. `NaN`, `inf` and `-inf` as Rust prints
/// them.
///
/// Every library crate prints an `f64` or `f32` of an error message through it (through
/// `aerotrack_sim::geometry::Num` above the simulator), except `aerotrack-stats`, which
/// depends on no aerotrack crate and holds the same three lines.
///
/// ```
/// use aerotrack_geometry::Num;
/// assert_eq!(Num(1e-300).to_string(), "1e-300");
/// assert_eq!(Num(-1.0).to_string(), "-1");
/// assert_eq!(Num(0.001).to_string(), "0.001");
/// assert_eq!(Num(0.1f32).to_string(), "0.1");
/// assert_eq!(Num(&2.5e20).to_string(), "2.5e20");
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Num<T>(pub T);

impl<T: sealed::Float> fmt::Display for Num<T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let debug = format!("{:?}", self.0);
        f.pad(debug.strip_suffix(".0").unwrap_or(&debug))
    }
}

mod sealed {
    /// The floating-point types (and references to them) that [`super::Num`] prints.
    pub trait Float: std::fmt::Debug {}
    impl Float for f64 {}
    impl Float for f32 {}
    impl<T: Float> Float for &T {}
}
