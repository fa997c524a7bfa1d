//! The crate's one integration-test binary: every case of `tests/data/stats-vectors.json`
//! (scipy 1.17.1, effsize 0.8.1, ScottKnottESD), the Wilcoxon test with every difference
//! zero (`tests/data/wilcoxon-all-zero.json`, scipy 1.17.1), the JSON line interface, the
//! plot summaries, input errors, and property tests.

mod all_zero;
mod errors;
mod hardening;
mod json_api;
mod props;
mod reference;
mod summary;
