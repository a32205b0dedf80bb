//! The files of the `ema` toolkit, and nothing else: the configuration file
//! and how it resolves into a run's parameters ([`config`], [`load`]), the
//! command profiles ([`profile`]: the trainer profile and user CSVs), a
//! run's outputs ([`output`]: the time series as Parquet or CSV, and
//! `summary.json`), the monitors replayed on a recorded log
//! ([`monitor_log`]), the checks both CSV readers make of the text
//! ([`csvtext`]), the atomic writes that never leave a half file behind
//! ([`fsio`]), and the output directories that hold one run's complete set
//! of files or the previous one ([`outdir`]; a run's own directory:
//! [`rundir`]).
//!
//! It depends on the simulation's data types, not on the campaign or the
//! report, so `ema simulate` and `ema monitor` need nothing more.

pub mod config;
pub mod csvtext;
pub mod dispersion;
pub mod fsio;
pub mod load;
pub mod monitor_arrays;
pub mod monitor_log;
pub mod outdir;
pub mod output;
pub mod profile;
pub mod rundir;
