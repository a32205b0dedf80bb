//! The simulation loop of the actuator system.
//!
//! It owns time: the CON-lane and MON-lane sample rates, the computational
//! delay, the PWM carrier and its edges, and the fault schedule. Each step it
//! samples the sensors, runs the CON lane ([`ema_control`]), drives the plant
//! ([`ema_plant`]) through the bridges, and runs the MON lane's two PTMs
//! ([`ema_monitor`]) at `t_m` on RVDT2 and the supply-voltage sensor.
//!
//! The public types of this file are the interface the campaign layer is
//! built against: add to them, do not rename or remove.

mod config;
pub mod design;
mod faults;
pub mod interrupt;
mod profile;
mod pwm;
pub mod record;
mod result;
mod run;
mod sensors;

pub use config::{MonitorSetup, SimConfig, SimError};
pub use ema_plant::EnergyLedger;
pub use faults::{
    Fault, FaultKind, FaultMessage, FaultSchedule, FaultSpecError, KindInfo, Phase, SensorId,
};
pub use profile::CommandProfile;
pub use record::{
    FullSeries, ModeChange, MonitorSeries, PeakRecord, Recorder, SampleRow, SampleSeries,
    Timeseries, WindowPeaks, isolation_spec,
};
pub use result::{FirstFlag, RunStats, SimResult};
pub use run::{MAX_RECORDED_ROWS, run_periods, simulate, simulate_with};

/// How the drive's bridges are resolved in time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Fidelity {
    /// Every PWM edge of every bridge is resolved.
    Switching,
    /// Each bridge applies its duty-cycle average over the PWM period.
    Averaged,
}

impl Fidelity {
    /// The lower-case name used on the command line and in files.
    pub fn as_str(self) -> &'static str {
        match self {
            Fidelity::Switching => "switching",
            Fidelity::Averaged => "averaged",
        }
    }
}
