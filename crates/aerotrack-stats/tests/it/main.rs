//! The crate's one integration-test binary: every case of `tests/data/stats-vectors.json`
//! (scipy 1.17.1, effsize 0.8.1, ScottKnottESD), the Wilcoxon test with every difference
//! zero (`tests/data/wilcoxon-all-zero.json`, scipy 1.17.1), the JSON line interface, the
//! plot summaries, input errors, and property tests; the agent-level statistics against
//! `tests/data/agent-stats-vectors.json` (rliable 1.2.0, statsmodels 0.15.0, scipy 1.17.1)
//! and their bootstrap's properties.

mod agents_props;
mod agents_reference;
mod all_zero;
mod errors;
mod hardening;
mod json_api;
mod props;
mod reference;
mod summary;
