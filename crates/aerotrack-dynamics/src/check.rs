//! Range checks shared by the configs' `validate()` methods.

use crate::error::Num;

use crate::error::{DynamicsError, Result};

/// A real interval with open or closed ends; rejects NaN and (for finite ends) infinities.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Interval {
    lo: f64,
    lo_closed: bool,
    hi: f64,
    hi_closed: bool,
}

impl Interval {
    /// `[lo, hi]`.
    pub(crate) fn closed(lo: f64, hi: f64) -> Self {
        Self {
            lo,
            lo_closed: true,
            hi,
            hi_closed: true,
        }
    }

    /// `(lo, hi]`.
    pub(crate) fn open_closed(lo: f64, hi: f64) -> Self {
        Self {
            lo,
            lo_closed: false,
            hi,
            hi_closed: true,
        }
    }

    fn contains(&self, v: f64) -> bool {
        let above = if self.lo_closed {
            v >= self.lo
        } else {
            v > self.lo
        };
        let below = if self.hi_closed {
            v <= self.hi
        } else {
            v < self.hi
        };
        above && below && v.is_finite()
    }

    /// `Ok` when `value` lies in the interval, else an [`DynamicsError::Invalid`] naming
    /// `field`; `note` (e.g. which other fields bound the interval) is appended to the
    /// expected range.
    pub(crate) fn check(&self, field: &str, value: f64, note: Option<&str>) -> Result<()> {
        if self.contains(value) {
            return Ok(());
        }
        let open = if self.lo_closed { '[' } else { '(' };
        let close = if self.hi_closed { ']' } else { ')' };
        let mut expected = format!("in {open}{}, {}{close}", Num(self.lo), Num(self.hi));
        if let Some(note) = note {
            expected.push_str(" (");
            expected.push_str(note);
            expected.push(')');
        }
        Err(DynamicsError::Invalid {
            field: field.to_owned(),
            expected,
            got: Num(value).to_string(),
        })
    }
}
