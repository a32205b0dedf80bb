//! The campaign logic of the `ema` toolkit: the paper's test cases
//! ([`cases`]), what a monitor is worth on a run ([`metrics`]: Table 2, the
//! margins, the paper's pattern), thresholds replayed offline
//! ([`thresholds`]), the batch runner every campaign runs on ([`batch`]),
//! the paper's campaign run case by case on it ([`campaign`]), the map
//! of a family of designs around it ([`family`]), and Monte Carlo
//! campaigns ([`montecarlo`]: dispersed runs, generated manoeuvres
//! ([`manoeuvre`]), their table ([`records`]) and statistics ([`stats`])), and the threshold tuning on them ([`tune`]); one run as `ema simulate`
//! makes it ([`single`]).
//!
//! It reads and writes through `ema-io`; the figures, tables and report it
//! feeds are `ema-report`'s.

pub mod batch;
pub mod campaign;
pub mod cases;
pub mod family;
pub mod manoeuvre;
pub mod matrix;
pub mod metrics;
pub mod montecarlo;
pub mod records;
pub mod single;
pub mod stats;
pub mod thresholds;
pub mod tune;
