//! Campaign layer: profiles, cases, metrics, files, figures and reports.
