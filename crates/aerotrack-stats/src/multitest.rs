//! Corrections for a family of tests: Holm's step-down adjustment (Holm, S. 1979, "A simple
//! sequentially rejective multiple test procedure", Scand. J. Statist. 6), as R's
//! `p.adjust(p, method = "holm")` and statsmodels' `multipletests(p, method = "holm")`
//! compute it.
//!
//! A page that judges many claims at α = 0.05 each would call about one in twenty true null
//! claims significant; Holm's procedure keeps the chance of any false rejection in the family
//! at α without assuming the tests independent, and rejects at least what Bonferroni does.

use crate::error::{Error, Num, Result};

/// Holm-adjusted p-values and the decisions at the family-wise level α.
#[derive(Clone, Debug, PartialEq)]
pub struct Holm {
    /// The adjusted p-values, in the order of the input.
    pub adjusted: Vec<f64>,
    /// Whether each hypothesis is rejected at α (statsmodels' `reject`).
    pub reject: Vec<bool>,
}

/// Holm's adjustment of `pvalues` at family-wise level `alpha`.
///
/// With the p-values sorted, p₍₁₎ ≤ … ≤ p₍ₘ₎, the i-th adjusted value is
/// min(1, max over j ≤ i of (m − j + 1)·p₍ⱼ₎): step-down, monotone in p, capped at 1. Tied
/// p-values get the same adjusted value whatever their order. Hypothesis (i) is rejected when
/// p₍ⱼ₎ ≤ α / (m − j + 1) for every j ≤ i, compared as statsmodels compares (a division, not
/// the adjusted value, so the two agree bit for bit at the boundary).
///
/// ```
/// use aerotrack_stats::multitest::holm;
///
/// let h = holm(&[0.01, 0.04, 0.03, 0.005], 0.05)?;
/// assert_eq!(h.adjusted, vec![0.03, 0.06, 0.06, 0.02]);
/// assert_eq!(h.reject, vec![true, false, false, true]);
/// # Ok::<(), aerotrack_stats::Error>(())
/// ```
///
/// # Errors
/// [`Error::TooFewSamples`] for no p-value, [`Error::InvalidParameter`] for a p-value outside
/// [0, 1] (NaN included) or α outside (0, 1).
pub fn holm(pvalues: &[f64], alpha: f64) -> Result<Holm> {
    if pvalues.is_empty() {
        return Err(Error::TooFewSamples {
            field: "pvalues".into(),
            needed: 1,
            got: 0,
        });
    }
    if let Some(i) = pvalues.iter().position(|p| !(0.0..=1.0).contains(p)) {
        return Err(Error::InvalidParameter {
            field: format!("pvalues[{i}]"),
            expected: "a probability in [0, 1]".into(),
            got: Num(pvalues[i]).to_string(),
        });
    }
    if !(alpha > 0.0 && alpha < 1.0) {
        return Err(Error::InvalidParameter {
            field: "alpha".into(),
            expected: "in (0, 1)".into(),
            got: Num(alpha).to_string(),
        });
    }
    let m = pvalues.len();
    let mut order: Vec<usize> = (0..m).collect();
    order.sort_by(|&a, &b| pvalues[a].total_cmp(&pvalues[b]));
    let mut adjusted = vec![0.0; m];
    let mut reject = vec![false; m];
    let (mut running, mut rejecting) = (0.0_f64, true);
    for (j, &i) in order.iter().enumerate() {
        let factor = (m - j) as f64;
        running = running.max(factor * pvalues[i]);
        adjusted[i] = running.min(1.0);
        rejecting = rejecting && pvalues[i] <= alpha / factor;
        reject[i] = rejecting;
    }
    Ok(Holm { adjusted, reject })
}
