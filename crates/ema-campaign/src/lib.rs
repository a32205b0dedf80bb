//! Campaign layer: profiles, cases, metrics, files, figures and reports.

pub mod campaign;
pub mod config;
pub mod faults;
pub mod figures;
pub mod fsio;
pub mod metrics;
pub mod monitor_log;
pub mod output;
pub mod profile;
pub mod report;
pub mod setup;
pub mod thresholds;
