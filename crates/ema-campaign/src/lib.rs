//! Campaign layer: profiles, cases, metrics, files, figures and reports.

pub mod fsio;
