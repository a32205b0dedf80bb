//! Campaign layer: profiles, cases, metrics, files, figures and reports.

pub mod config;
pub mod fsio;
pub mod monitor_log;
