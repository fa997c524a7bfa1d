//! The integration tests of aerotrack-eval, one binary: each metric on hand-made records with
//! known answers, the CSV contract, short end-to-end runs, determinism across thread
//! counts, the errors a user can provoke, and the output directory replaced as a whole.

mod csv_files;
mod end_to_end;
mod errors;
mod folder;
mod helpers;
mod metrics;
mod pairing;
