#![doc = include_str!("../README.md")]
#![no_std]
#![forbid(unsafe_code)]
// The flight code has no panic path: no indexing that can fail, no unwrap,
// no expect, no panic (the target check confirms it in the emitted code).
#![cfg_attr(
    not(test),
    deny(
        clippy::indexing_slicing,
        clippy::unwrap_used,
        clippy::expect_used,
        clippy::panic
    )
)]

mod coil;
mod cross;
mod fdl;
mod float;
mod ilm;
mod jam;
mod lane;
pub mod mode;
mod olm;
mod params;
mod persist;
mod predictor;
mod psutemp;
mod ptm;
pub mod standard;
mod supply;
mod transducer;
mod vdemand;
mod watchdog;
mod xcurrent;
mod xposition;

pub use coil::{CoilMonitor, CoilParams, CoilState};
pub use fdl::{Fdl, FdlState};
pub use float::Float;
pub use ilm::{Ilm, IlmState};
pub use jam::{JamMonitor, JamParams, JamState};
pub use lane::{
    Input, LaneError, LaneParams, MAX_SIGNALS, MonInputs, MonLane, Monitor, MonitorInfo,
    MonitorList, MonitorOutput, ParamInfo, Role, Signal,
};
pub use mode::{Isolation, Lane, Mode, Sensor, SensorFault};
pub use olm::{Olm, OlmState};
pub use params::{DEFAULT_SUPPLY_MIN_V, ParamError, PredictorParams, SpeedLimitReading, table1};
pub use predictor::Predictor;
pub use psutemp::{PsuTempMonitor, PsuTempParams, PsuTempState};
pub use ptm::{DEMAND_RANGE_FACTOR, Ptm, PtmOutput, PtmParams, PtmState};
pub use standard::{IlmPtm, OlmPtm, PaperLane, StandardLane};
pub use supply::{SupplyMonitor, SupplyParams, SupplyState};
pub use transducer::{TransducerMonitor, TransducerParams, TransducerState};
pub use vdemand::{VdemandMonitor, VdemandParams, VdemandState};
pub use watchdog::{WatchdogMonitor, WatchdogParams, WatchdogState};
pub use xcurrent::{XCurrentMonitor, XCurrentParams, XCurrentState};
pub use xposition::{XPositionMonitor, XPositionParams, XPositionState};
