//! The pages of a run, from its [`crate::analysis::Outcome`]: `REPRODUCTION.md` with its
//! figures and CSV files, `RUN.md` and the README's results block ([`report`]), the
//! agent-level comparisons ([`agents`]), every agent's rows and learning curve
//! ([`records`]), the samples CSV ([`samples`]), the section of the agent's targets
//! ([`targets`]), the claims map's verdicts as data ([`map`]), the quoted pages' provenance and
//! the study's figures ([`quoted`]) and the text helpers they share ([`text`]). Above the analysis; below the output folder.

pub mod agents;
pub mod map;
pub mod quoted;
pub mod records;
pub mod report;
pub mod samples;
pub mod targets;
pub mod text;
