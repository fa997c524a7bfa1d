//! The line-oriented JSON interface behind `cargo run --example stats -- json`: one request
//! object per line in, one response object per line out.
//!
//! Requests are tagged by `"test"`; omitted options take the defaults of the Rust API (which
//! are scipy's and R's). Unknown fields are rejected so a misspelt option is an error rather
//! than silently ignored. Any failure — unparsable JSON, a bad option, invalid data — becomes
//! `{"error":"…"}` on that line.
//!
//! A number that is not finite is written as `null`: JSON has no NaN. The Wilcoxon
//! `pvalue` and `z` are NaN (so `null`) for the asymptotic method when every difference is
//! zero under `wilcox` or `pratt`, as scipy's are.
//!
//! ```text
//! {"test":"wilcoxon","x":[..],"y":[..]|null,"zero_method":"wilcox","correction":false,"alternative":"two-sided","method":"auto"}
//!   → {"statistic":..,"pvalue":..|null,"resolved_method":"exact|asymptotic|permutation","r_plus":..,"r_minus":..,"n_zero":..,"z":..|null}
//! {"test":"cliff_delta","x":[..],"y":[..]}   (optional: conf_level, use_unbiased, use_normal, algorithm)
//!   → {"estimate":..,"magnitude":"negligible|small|medium|large","variance":..,"ci_low":..,"ci_high":..}
//! {"test":"cohen_d","x":[..],"y":[..]}
//!   → {"estimate":..,"magnitude":..}
//! {"test":"sk_esd","treatments":{"A":[..],..},"version":"p|np|o","pairs":"endpoints|all"}   (optional: alpha, trace)
//!   → {"ranks":{"A":1,..},"order":[..]}   (plus "trace":[..] when "trace":true)
//! ```

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize, Serializer};

use crate::cliff::{CliffAlgorithm, CliffOptions, cliff_delta};
use crate::cohen::cohen_d;
use crate::magnitude::Magnitude;
use crate::scott_knott::{SkNode, SkOptions, SkPairs, SkVersion, sk_esd};
use crate::wilcoxon::{Alternative, Method, WilcoxonOptions, ZeroMethod, wilcoxon};

/// A JSON object as a map, refusing a key given twice (serde's map keeps the last one).
fn unique_map<'de, D: serde::Deserializer<'de>>(
    d: D,
) -> std::result::Result<BTreeMap<String, Vec<f64>>, D::Error> {
    struct Unique;
    impl<'de> serde::de::Visitor<'de> for Unique {
        type Value = BTreeMap<String, Vec<f64>>;
        fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            f.write_str("an object of treatment name -> array of numbers")
        }
        fn visit_map<A: serde::de::MapAccess<'de>>(
            self,
            mut map: A,
        ) -> std::result::Result<Self::Value, A::Error> {
            let mut out = BTreeMap::new();
            while let Some((name, values)) = map.next_entry::<String, Vec<f64>>()? {
                if out.contains_key(&name) {
                    return Err(serde::de::Error::custom(format!(
                        "treatment {name:?} appears twice"
                    )));
                }
                out.insert(name, values);
            }
            Ok(out)
        }
    }
    d.deserialize_map(Unique)
}

/// One request line.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(tag = "test", rename_all = "snake_case", deny_unknown_fields)]
pub enum Request {
    /// `scipy.stats.wilcoxon`.
    Wilcoxon {
        /// First sample, or the differences when `y` is null.
        x: Vec<f64>,
        /// Second sample.
        #[serde(default)]
        y: Option<Vec<f64>>,
        /// wilcox | pratt | zsplit.
        #[serde(default)]
        zero_method: ZeroMethod,
        /// Continuity correction.
        #[serde(default)]
        correction: bool,
        /// two-sided | less | greater.
        #[serde(default)]
        alternative: Alternative,
        /// auto | exact | asymptotic | permutation.
        #[serde(default)]
        method: Method,
    },
    /// `effsize::cliff.delta`.
    CliffDelta {
        /// Treatment sample.
        x: Vec<f64>,
        /// Control sample.
        y: Vec<f64>,
        /// Confidence level (0.95).
        #[serde(default = "default_conf_level")]
        conf_level: f64,
        /// Unbiased variance (true).
        #[serde(default = "default_true")]
        use_unbiased: bool,
        /// Normal instead of Student-t quantile (false).
        #[serde(default)]
        use_normal: bool,
        /// naive | effsize_default.
        #[serde(default)]
        algorithm: CliffAlgorithm,
    },
    /// `effsize::cohen.d`.
    CohenD {
        /// First sample.
        x: Vec<f64>,
        /// Second sample.
        y: Vec<f64>,
    },
    /// `ScottKnottESD::sk_esd`.
    SkEsd {
        /// Treatment name → values (a name given twice is an error, not the last one).
        #[serde(deserialize_with = "unique_map")]
        treatments: BTreeMap<String, Vec<f64>>,
        /// p | np | o.
        #[serde(default)]
        version: SkVersion,
        /// endpoints | all.
        #[serde(default)]
        pairs: SkPairs,
        /// Significance level for version "o" (0.05).
        #[serde(default = "default_alpha")]
        alpha: f64,
        /// Include the decision trace in the response.
        #[serde(default)]
        trace: bool,
    },
}

fn default_conf_level() -> f64 {
    0.95
}
fn default_true() -> bool {
    true
}
fn default_alpha() -> f64 {
    0.05
}

/// One response line; serialised without a tag (the caller knows what it asked).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Response {
    /// Wilcoxon signed-rank result.
    Wilcoxon {
        /// min(W⁺, W⁻) two-sided, W⁺ otherwise.
        #[serde(serialize_with = "finite_or_null")]
        statistic: f64,
        /// p-value; `null` when NaN (see the module documentation).
        #[serde(serialize_with = "finite_or_null")]
        pvalue: f64,
        /// exact | asymptotic | permutation.
        resolved_method: String,
        /// W⁺.
        #[serde(serialize_with = "finite_or_null")]
        r_plus: f64,
        /// W⁻.
        #[serde(serialize_with = "finite_or_null")]
        r_minus: f64,
        /// Number of zero differences.
        n_zero: usize,
        /// Standardised statistic (asymptotic only), positive when W⁺ exceeds its mean;
        /// `null` for the other methods and when NaN.
        #[serde(serialize_with = "optional_finite_or_null")]
        z: Option<f64>,
    },
    /// Cliff's delta result.
    CliffDelta {
        /// δ.
        estimate: f64,
        /// Romano magnitude.
        magnitude: Magnitude,
        /// Variance of δ.
        variance: f64,
        /// Interval lower end.
        ci_low: f64,
        /// Interval upper end.
        ci_high: f64,
    },
    /// Cohen's d result.
    CohenD {
        /// d.
        estimate: f64,
        /// Cohen magnitude.
        magnitude: Magnitude,
    },
    /// Scott-Knott ESD result.
    SkEsd {
        /// Treatment → rank (1 = best).
        ranks: BTreeMap<String, usize>,
        /// Treatments as sorted by the algorithm.
        order: Vec<String>,
        /// Decision trace, when requested.
        #[serde(skip_serializing_if = "Option::is_none")]
        trace: Option<Vec<SkNode>>,
    },
    /// The request could not be served.
    Error {
        /// What went wrong.
        error: String,
    },
}

/// Writes a finite number as itself and NaN or ±∞ as `null`. serde_json already does this
/// when it writes text, but not every serializer does (and a NaN must never reach a reader
/// as a number), so the protocol states it here rather than rely on that.
fn finite_or_null<S: Serializer>(value: &f64, serializer: S) -> Result<S::Ok, S::Error> {
    if value.is_finite() {
        serializer.serialize_f64(*value)
    } else {
        serializer.serialize_none()
    }
}

/// [`finite_or_null`] for an optional number: `None` is `null` too.
fn optional_finite_or_null<S: Serializer>(
    value: &Option<f64>,
    serializer: S,
) -> Result<S::Ok, S::Error> {
    match value {
        Some(v) => finite_or_null(v, serializer),
        None => serializer.serialize_none(),
    }
}

impl Response {
    fn error(e: impl std::fmt::Display) -> Response {
        Response::Error {
            error: e.to_string(),
        }
    }
}

/// Serves one parsed request.
pub fn handle(request: Request) -> Response {
    match request {
        Request::Wilcoxon {
            x,
            y,
            zero_method,
            correction,
            alternative,
            method,
        } => {
            let options = WilcoxonOptions {
                zero_method,
                correction,
                alternative,
                method,
            };
            match wilcoxon(&x, y.as_deref(), &options) {
                Ok(r) => Response::Wilcoxon {
                    statistic: r.statistic,
                    pvalue: r.pvalue,
                    resolved_method: r.method.as_str().to_owned(),
                    r_plus: r.r_plus,
                    r_minus: r.r_minus,
                    n_zero: r.n_zero,
                    z: r.z,
                },
                Err(e) => Response::error(e),
            }
        }
        Request::CliffDelta {
            x,
            y,
            conf_level,
            use_unbiased,
            use_normal,
            algorithm,
        } => {
            let options = CliffOptions {
                conf_level,
                use_unbiased,
                use_normal,
                algorithm,
            };
            match cliff_delta(&x, &y, &options) {
                Ok(r) => Response::CliffDelta {
                    estimate: r.estimate,
                    magnitude: r.magnitude,
                    variance: r.variance,
                    ci_low: r.ci_low,
                    ci_high: r.ci_high,
                },
                Err(e) => Response::error(e),
            }
        }
        Request::CohenD { x, y } => match cohen_d(&x, &y) {
            Ok(r) => Response::CohenD {
                estimate: r.estimate,
                magnitude: r.magnitude,
            },
            Err(e) => Response::error(e),
        },
        Request::SkEsd {
            treatments,
            version,
            pairs,
            alpha,
            trace,
        } => {
            let columns: Vec<(String, Vec<f64>)> = treatments.into_iter().collect();
            let options = SkOptions {
                version,
                pairs,
                alpha,
            };
            match sk_esd(&columns, &options) {
                Ok(r) => Response::SkEsd {
                    ranks: r.ranks,
                    order: r.order,
                    trace: trace.then_some(r.trace),
                },
                Err(e) => Response::error(e),
            }
        }
    }
}

/// Serves one request line and returns the response line (without a newline). Never fails:
/// unparsable input becomes `{"error":"…"}`.
pub fn handle_line(line: &str) -> String {
    let response = match serde_json::from_str::<Request>(line) {
        Ok(request) => handle(request),
        Err(e) => Response::error(capped(&format!("bad request: {e}"))),
    };
    serde_json::to_string(&response)
        .unwrap_or_else(|e| format!("{{\"error\":\"cannot encode response: {e}\"}}"))
}

/// The longest error message a response carries: a parser's message that echoes a huge
/// value (an unknown 100 MB `"test"`) is cut there, saying how much was left out.
pub const MAX_ERROR: usize = 500;

fn capped(message: &str) -> String {
    if message.len() <= MAX_ERROR {
        return message.to_string();
    }
    let mut cut = MAX_ERROR;
    while !message.is_char_boundary(cut) {
        cut -= 1;
    }
    format!("{} … ({} more bytes)", &message[..cut], message.len() - cut)
}

/// Serves every line of `input` (blank lines are skipped) and writes one response line per
/// request to `output`, flushing after each so the loop works interactively. A line that
/// is not UTF-8 gets an error response and the service goes on.
///
/// # Errors
/// Only I/O errors of `input` or `output`; bad requests become `{"error":"…"}` lines.
pub fn serve(
    mut input: impl std::io::BufRead,
    mut output: impl std::io::Write,
) -> std::io::Result<()> {
    let mut bytes = Vec::new();
    for number in 1u64.. {
        bytes.clear();
        if input.read_until(b'\n', &mut bytes)? == 0 {
            break;
        }
        let response = match std::str::from_utf8(&bytes) {
            Ok(line) if line.trim().is_empty() => continue,
            Ok(line) => handle_line(line),
            Err(e) => serde_json::to_string(&Response::error(format!(
                "bad request: line {number} is not UTF-8 ({e})"
            )))
            .unwrap_or_else(|_| "{\"error\":\"bad request: not UTF-8\"}".to_string()),
        };
        writeln!(output, "{response}")?;
        output.flush()?;
    }
    Ok(())
}
