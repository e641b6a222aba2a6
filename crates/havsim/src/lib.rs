//! havsim's jobs: what the `havsim` command does, as a library.
//!
//! Each job ties the stage crates together in the one direction data flows: a signal source
//! ([`havsim_signal`]) → blocks of handle acceleration → per glove, the discretised model
//! ([`havsim_sim`]) → site accelerations → weighting filters and accumulators ([`havsim_iso`]) →
//! results. The binary (`havsim-cli`) only parses arguments and formats these results.
//!
//! - [`models`]: which models a job runs (bare and gloves, from built-ins or files).
//! - [`response`]: transmissibility sweeps in the frequency domain.

pub mod models;
pub mod response;
