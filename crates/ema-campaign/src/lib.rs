//! Campaign layer: profiles, cases, metrics, files, figures and reports.

pub mod faults;
pub mod fsio;
pub mod metrics;
pub mod output;
pub mod profile;
