//! What a run returns: what its recorder kept ([`crate::record`]), the
//! energy ledger, the first flags and the run statistics. The library
//! returns data; the campaign layer decides how to write it.

use ema_plant::EnergyLedger;
use serde::{Deserialize, Serialize};

/// Statistics of one run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct RunStats {
    /// Simulated time, s.
    pub simulated_s: f64,
    /// Wall-clock time of the run, s.
    pub wall_s: f64,
    /// `simulated_s / wall_s`.
    pub real_time_factor: f64,
    /// Number of plant integration steps taken.
    pub plant_steps: u64,
}

/// When a monitor's flag first rose in a run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FirstFlag {
    /// The monitor's name (`olm`).
    pub monitor: &'static str,
    /// Its name as the paper writes it (`OLM`).
    pub label: &'static str,
    /// The time of its first flag, s, if it rose.
    pub time_s: Option<f64>,
}

/// Everything a run returns: what its recorder kept (`R`, the whole
/// [`crate::Timeseries`] by default), the energy ledger, each monitor's
/// first flag and the run statistics.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SimResult<R = crate::Timeseries> {
    /// What the recorder kept.
    pub record: R,
    /// The energy ledger over the whole run.
    pub energy: EnergyLedger,
    /// Each monitor's first flag, in the lane's order.
    pub first_flags: Vec<FirstFlag>,
    /// The MON lane's mode changes, in time order.
    pub mode_changes: Vec<crate::ModeChange>,
    /// Run statistics.
    pub stats: RunStats,
}

impl<R> SimResult<R> {
    /// The time of the first flag of the monitor named `monitor`, s.
    pub fn first_flag_s(&self, monitor: &str) -> Option<f64> {
        self.first_flags
            .iter()
            .find(|f| f.monitor == monitor)
            .and_then(|f| f.time_s)
    }
}
