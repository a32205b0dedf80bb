//! The campaign logic of the `ema` toolkit: the paper's test cases
//! ([`cases`]), what a monitor is worth on a run ([`metrics`]: Table 2, the
//! margins, the paper's pattern), thresholds replayed offline
//! ([`thresholds`]), the batch runner every campaign runs on ([`batch`]),
//! the paper's campaign run case by case on it ([`campaign`]), and the map
//! of a family of designs around it ([`family`]).
//!
//! It reads and writes through `ema-io`; the figures, tables and report it
//! feeds are `ema-report`'s.

pub mod batch;
pub mod campaign;
pub mod cases;
pub mod family;
pub mod matrix;
pub mod metrics;
pub mod thresholds;
