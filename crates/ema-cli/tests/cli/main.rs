//! Integration tests of the `ema` binary: one test binary, one module per
//! subcommand, with the shared helpers in `util`.

mod faults;
mod monitor;
mod montecarlo;
mod readme;
mod reproduce;
mod simulate;
mod untrusted;
mod util;
